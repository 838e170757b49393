"""Helpers shared by the cases (not a case: the registry skips modules starting with '_')."""

from __future__ import annotations

import numpy as np

from ..references import beam_frequencies, tip_spring, trapezoidal_frequency


def paper(ctx, label="paper", **changes):
    """The paper's parameters (Section 4) with ``changes``, recorded in the case's results as ``label``."""
    from deafm import presets

    p = presets.paper(**changes)
    ctx.record_params(label, p)
    return p


def worst(*values) -> float:
    """The largest of ``values``, NaN if any is NaN (the builtin max drops a NaN after the first
    argument, which would let a failed computation pass an upper-bound check)."""
    v = np.asarray(values, dtype=float)
    return float("nan") if np.isnan(v).any() else float(v.max())


def linear_loads(nd):
    """(P, k, F0) of the linearised beam of :mod:`verification.references` (derivation 1): the
    compressive voltage load P = beta2 V_DC, the tip spring k = 2 eta3 / Z^3 and the static tip
    force F0 = eta3 / Z^2 of the van der Waals law at w(1) = 0 (Eq. 18-20)."""
    return nd.beta2 * nd.V_DC, tip_spring(nd.eta3, nd.Z), nd.eta3 / nd.Z**2


def fe_run_frequency(nd, w_rom, om_rom, dt, load_factor=1.0, formulation="paper") -> float:
    """The frequency an FE run at the fixed step ``dt`` should show, given the ROM run's ``w_rom``.

    The ROM's linear frequency ``om_rom`` is replaced by the exact beam's (characteristic equation with
    the load ``load_factor * P``, :func:`linear_loads`), which removes the single-mode truncation, and
    the result is seen through the trapezoidal rule's period elongation (generalized-alpha at
    rho_inf = 1, :func:`~verification.references.trapezoidal_frequency`). What remains between this and
    the FE is the single-mode error of the nonlinear frequency shift."""
    P, k, _ = linear_loads(nd)
    om1 = beam_frequencies(1, load_factor * P, nd.eta, k, formulation)[0]
    return trapezoidal_frequency(w_rom * om1 / om_rom, dt)


def kappa(co) -> float:
    """Backbone coefficient of Eq. 39, omega = omega0 + kappa a^2:
    kappa = (9 alpha_c omega0^2 - 10 alpha_q^2) / (24 omega0^3), from the ROM's coefficients ``co``."""
    return (9 * co.alpha_c * co.omega0**2 - 10 * co.alpha_q**2) / (24 * co.omega0**3)


def sci(*axes, axis="both"):
    """Scientific tick labels with the power of ten as an offset (1e-4 rather than 0.00010)."""
    for ax in axes:
        ax.ticklabel_format(axis=axis, style="sci", scilimits=(-3, 4), useOffset=False)


def finish(ctx, fig, name, title=""):
    """Title the figure (what it shows), lay it out and save it as ``<case>-<name>.png``."""
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return ctx.save_figure(fig, name)


def free_run(ctx, rom, a0, t_end, n_points, label="ROM full model BDF", **kw):
    """The full single-mode ROM released from rest at W = a0 (Eq. 35), sampled uniformly."""
    t = np.linspace(0.0, t_end, n_points)
    options = dict(method="BDF", rtol=1e-8 if ctx.quick else 1e-10, atol=1e-14, t_eval=t)
    options.update(kw)
    with ctx.timer(label):
        return rom.simulate(t_end, W0=a0, Wdot0=0.0, **options)


def phase_figure(ctx, name, runs, title="", zoom=None):
    """Time history and phase plane side by side; ``runs`` = [(label, t, W, Wdot), ...], drawn in
    that order (put the run that should stay visible last). ``zoom`` = (t0, t1) limits the time axis."""
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.4))
    for label, t, W, Wd in runs:
        a1.plot(t, W, label=label, lw=0.9)
        a2.plot(W, Wd, lw=0.7, label=label)
    if zoom is not None:
        a1.set_xlim(*zoom)
    a1.set_xlabel("t (nondimensional, Eq. 18)")
    a1.set_ylabel("W (modal amplitude)")
    a1.set_title("time history" + (f", t in [{zoom[0]:g}, {zoom[1]:g}]" if zoom else ""), fontsize=8)
    a2.set_xlabel("W")
    a2.set_ylabel("dW/dt")
    a2.set_title("phase plane, whole run", fontsize=8)
    sci(a1, a2)
    a1.legend(fontsize=7, loc="upper right")
    return finish(ctx, fig, name, title)
