"""Figures in the paper's forms: time histories and phase planes (Fig. 2-4, 9-11), Poincaré maps
and FFTs (Fig. 9-11), the backbone of Eq. 39 (Fig. 5), frequency-response curves of Eq. 46
(Fig. 6-8) and the static gap curve of Section 7 (Fig. 12).

Every ``plot_*`` function draws on a given matplotlib ``Axes`` and returns it, with axis labels
that carry units ("(-)" for the paper's nondimensional quantities). Nothing here calls
``pyplot.show``; :func:`new_figure` makes a pyplot-free Figure and :func:`save_figure` writes it
atomically. Inputs are either a :class:`~deafm.results.Trajectory` / ``StaticCurve`` or raw arrays.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from . import signals, validate
from .io import atomic_write_bytes

__all__ = ["new_figure", "render", "save_figure", "response_figure", "plot_time_history", "plot_phase", "plot_poincare", "plot_fft",
           "plot_backbone", "plot_frc", "plot_static_curve"]

NM = 1e9  # metres -> nanometres

_QUANTITIES = {  # Trajectory attribute, axis label, factor
    "W": ("W", "W (-)", 1.0),
    "Wdot": ("Wdot", "dW/dt (-)", 1.0),
    "tip": ("tip", "tip deflection w(L) (nm)", NM),
    "gap": ("gap", "gap Z - w(L) (nm)", NM),
}
_ONE_OF_QUANTITIES = f"one of {sorted(_QUANTITIES)}"


def new_figure(nrows: int = 1, ncols: int = 1, figsize=(6.0, 4.0), **subplot_kw):
    """A Figure (Agg canvas, outside pyplot's global state) and its axes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, **subplot_kw)


def render(fig, fmt: str = "png", dpi: int = 150, **savefig_kw) -> bytes:
    """``fig`` rendered in memory as ``fmt`` bytes, drawn once.

    ``Figure.tight_layout`` leaves a placeholder layout engine behind, and ``savefig`` then draws
    the figure twice (a layout pass, then the rendering) although the placeholder moves nothing.
    It is dropped here, so the image is the same and costs one draw; a real engine (constrained,
    tight) is kept."""
    from matplotlib.layout_engine import PlaceHolderLayoutEngine

    if isinstance(fig.get_layout_engine(), PlaceHolderLayoutEngine):
        fig.set_layout_engine(None)
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi, **savefig_kw)
    return buf.getvalue()


def save_figure(fig, path, dpi: int = 150, **savefig_kw) -> Path:
    """Render ``fig`` in memory (:func:`render`) and write it to ``path`` atomically (temporary
    file in the same folder, then ``os.replace``); the format follows the suffix (.png, .pdf, .svg)."""
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    if fmt not in ("png", "pdf", "svg"):
        raise ValueError(f"path must end in .png, .pdf or .svg, got {str(path)!r}")
    return atomic_write_bytes(path, render(fig, fmt, dpi, **savefig_kw))


def _is_traj(obj) -> bool:
    return hasattr(obj, "t") and hasattr(obj, "W") and hasattr(obj, "Wdot")


def _check_xy(x, y, xname, yname):
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.ndim != 1 or x.shape != y.shape:
        raise ValueError(f"{xname} and {yname} must be 1-d arrays of equal length, got {x.shape} and {y.shape}")
    return x, y


def plot_time_history(ax, traj, y=None, *, quantity: str = "W", seconds: bool = False,
                      xlabel=None, ylabel=None, **line_kw):
    """y(t) (Fig. 2-4, 9-11 a). ``traj``: a Trajectory -- then ``quantity`` picks 'W', 'Wdot', 'tip'
    (nm) or 'gap' (nm) and ``seconds`` the time axis in s -- or the time array t with ``y``."""
    if _is_traj(traj):
        attr, lab, fac = _QUANTITIES[validate.one_of("quantity", quantity, _QUANTITIES, _ONE_OF_QUANTITIES)]
        t = traj.t_seconds if seconds else traj.t
        yv = np.asarray(getattr(traj, attr)) * fac
        ylabel = ylabel or lab
        xlabel = xlabel or ("t (s)" if seconds else "t (-)")
    else:
        if y is None:
            raise ValueError("y is required when traj is a time array")
        t, yv = traj, y
        xlabel, ylabel = xlabel or "t (-)", ylabel or "y (-)"
    t, yv = _check_xy(t, yv, "t", "y")
    ax.plot(t, yv, **line_kw)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return ax


def plot_phase(ax, traj, ydot=None, *, t_min=None, xlabel="W (-)", ylabel="dW/dt (-)", **line_kw):
    """Phase plane (y, dy/dt) (Fig. 3b, 9-11 b): a Trajectory (W, Wdot for t >= t_min) or arrays y, ydot."""
    if _is_traj(traj):
        yv, vv = signals.phase_portrait(traj, t_min=t_min)
    else:
        if ydot is None:
            raise ValueError("ydot is required when traj is an array y")
        yv, vv = traj, ydot
    yv, vv = _check_xy(yv, vv, "y", "ydot")
    ax.plot(yv, vv, **line_kw)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return ax


def plot_poincare(ax, traj, ydot=None, *, period=None, t_min=None, xlabel="W (-)", ylabel="dW/dt (-)",
                  **scatter_kw):
    """Poincaré map as points. ``traj`` a Trajectory with ``period`` (stroboscopic, e.g. 2 pi / Omega
    of Eq. 41), or the section points y with ``ydot`` (e.g. from :mod:`deafm.signals`)."""
    if _is_traj(traj):
        if period is None:
            raise ValueError("period is required to take a stroboscopic section of a Trajectory")
        _, yv, vv = signals.poincare_stroboscopic(traj.t, traj.W, traj.Wdot, period, t_min=t_min)
    else:
        if ydot is None:
            raise ValueError("ydot is required when traj is an array of section points")
        yv, vv = traj, ydot
    yv, vv = _check_xy(yv, vv, "y", "ydot")
    scatter_kw.setdefault("s", 6)
    ax.scatter(yv, vv, **scatter_kw)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return ax


def plot_fft(ax, traj, y=None, *, t_min=None, quantity: str = "W", log: bool = True,
             xlabel="frequency ω (-)", ylabel=None, **line_kw):
    """Amplitude spectrum (Fig. 9-11 d) via :func:`deafm.signals.spectrum` (Hann window,
    amplitudes normalised to a sinusoid's), against circular frequency in nondimensional units."""
    if _is_traj(traj):
        attr, lab, fac = _QUANTITIES[validate.one_of("quantity", quantity, _QUANTITIES, _ONE_OF_QUANTITIES)]
        t, yv = traj.t, np.asarray(getattr(traj, attr)) * fac
        ylabel = ylabel or f"amplitude of {lab}"
    else:
        if y is None:
            raise ValueError("y is required when traj is a time array")
        t, yv = traj, y
        ylabel = ylabel or "amplitude (-)"
    om, amp = signals.spectrum(t, yv, t_min=t_min)
    if log:
        pos = amp > 0
        ax.semilogy(om[pos], amp[pos], **line_kw)
    else:
        ax.plot(om, amp, **line_kw)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return ax


def _split_plot(ax, x, y, stable, label=None, **line_kw):
    """Draw x, y with solid stable and dashed unstable runs, adjacent runs sharing a point."""
    if stable is None:
        ax.plot(x, y, label=label, **line_kw)
        return
    stable = np.asarray(stable, dtype=bool)
    if stable.shape != x.shape:
        raise ValueError(f"stable must have the shape of the curve {x.shape}, got {stable.shape}")
    edges = np.nonzero(np.diff(stable.astype(int)))[0] + 1
    starts = np.concatenate([[0], edges])
    ends = np.concatenate([edges, [x.size]])
    color = line_kw.pop("color", None)
    for i, (a, b) in enumerate(zip(starts, ends)):
        b1 = min(b + 1, x.size)
        ls = "-" if stable[a] else "--"
        (ln,) = ax.plot(x[a:b1], y[a:b1], linestyle=ls, color=color,
                        label=label if i == 0 else None, **line_kw)
        color = ln.get_color()


def plot_backbone(ax, a0, omega, *, label=None, xlabel="amplitude a0 (-)", ylabel="frequency ω (-)",
                  **line_kw):
    """Backbone: free-vibration frequency versus amplitude (Eq. 39, Fig. 5), both nondimensional."""
    a0, omega = _check_xy(a0, omega, "a0", "omega")
    ax.plot(a0, omega, label=label, **line_kw)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return ax


def plot_frc(ax, x, a, stable=None, *, label=None, xlabel="detuning σ (-)", ylabel="amplitude a (-)",
             **line_kw):
    """Frequency-response curve (Eq. 46, Fig. 6-8): amplitude a against detuning sigma (or Omega,
    then pass ``xlabel``); stable parts solid, unstable dashed when ``stable`` is given."""
    x, a = _check_xy(x, a, "x", "a")
    _split_plot(ax, x, a, stable, label=label, **line_kw)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return ax


def plot_static_curve(ax, curve, *, label=None, mark_folds: bool = True, xlabel="separation Z (nm)",
                      ylabel="equilibrium gap Δ (nm)", **line_kw):
    """Equilibrium gap against separation (Section 7, Fig. 12) in nm from a
    :class:`~deafm.results.StaticCurve`: stable solid, unstable dashed, folds (jump to contact)
    marked."""
    Z, d = _check_xy(curve.Z, curve.delta, "curve.Z", "curve.delta")
    _split_plot(ax, Z * NM, d * NM, curve.stable, label=label, **line_kw)
    if mark_folds and curve.folds:
        fz, fd = np.array(curve.folds, dtype=float).reshape(-1, 2).T
        ax.plot(fz * NM, fd * NM, "o", mfc="none", color="k", label="fold" if label else None)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return ax


def response_figure(traj, *, period=None, t_min=None, seconds: bool = False, title=None):
    """The paper's four-panel view of a response (Fig. 9-11): (a) time history of W, (b) phase plane,
    (c) stroboscopic Poincaré map at ``period`` (e.g. 2 pi / Omega; panel left out when None),
    (d) amplitude spectrum; panels (b)-(d) use t >= ``t_min`` (drop the transient). Returns the Figure."""
    n = 4 if period is not None else 3
    fig, axs = new_figure(1, n, figsize=(3.2 * n, 3.0))
    plot_time_history(axs[0], traj, seconds=seconds, lw=0.8)
    plot_phase(axs[1], traj, t_min=t_min, lw=0.6)
    if period is not None:
        plot_poincare(axs[2], traj, period=period, t_min=t_min)
    plot_fft(axs[-1], traj, t_min=t_min, lw=0.8)
    for ax, tag in zip(axs, "abcd"):
        ax.set_title(f"({tag})", loc="left", fontsize=9)
    if title:
        fig.suptitle(title)
    return fig
