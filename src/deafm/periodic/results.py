"""Result types of the periodic engine: ``PeriodicOrbit``, ``Bifurcation``, ``Branch``, ``StabilityChart``.

Conventions: Omega and times nondimensional (Eq. 18, 41); tip, gap and amplitudes in metres. No
result holds NaN or inf (the constructors raise :class:`deafm.errors.NonFiniteResult`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from deafm.errors import check_finite
from deafm.io import csv_text, dump_json

__all__ = ["PeriodicOrbit", "Bifurcation", "Branch", "StabilityChart", "BIFURCATION_KINDS",
           "END_REASONS"]

BIFURCATION_KINDS = ("fold", "period-doubling", "neimark-sacker", "branch-point")
END_REASONS = ("range done", "contact", "loss of convergence", "point limit")


@dataclass
class PeriodicOrbit:
    """One periodic response over one period ``period`` = 2 pi nu / Omega.

    ``t`` (nondimensional) the sample times, ``tip``/``gap`` (m) the tip deflection and gap there;
    ``amplitude`` half the peak-to-peak tip deflection (m); ``harmonics`` the complex Fourier
    coefficients X_k of the tip, tip(t) = Re sum_k X_k exp(i k (Omega/nu) t), k = 0..H (m);
    ``multipliers`` the Floquet multipliers; ``stable`` all |mu| < 1 (to 1e-9);
    ``residual`` the final ||residual||_inf of the solver; ``info`` method, Newton history, state;
    ``tip_abs`` (m) the absolute tip position w(L) + y_b(t) L at ``t``, so that gap = Z - tip_abs
    (docs/reference.md#base-excitation; ``tip`` when not given); ``params`` the Params of the
    system (None for a system without them); ``system`` the system the orbit solves (for
    :meth:`observables`: the damping power u_t^T C u_t).
    """

    Omega: float
    period: float
    t: np.ndarray
    tip: np.ndarray
    gap: np.ndarray
    amplitude: float
    harmonics: np.ndarray
    multipliers: np.ndarray
    stable: bool
    residual: float
    info: dict = field(default_factory=dict)
    tip_abs: np.ndarray | None = None
    params: object = field(default=None, repr=False, compare=False)
    system: object = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        if self.tip_abs is None:
            self.tip_abs = np.array(self.tip, dtype=float)
        check_finite("PeriodicOrbit", Omega=self.Omega, period=self.period, t=self.t, tip=self.tip,
                     gap=self.gap, amplitude=self.amplitude, harmonics=self.harmonics,
                     multipliers=self.multipliers, residual=self.residual, tip_abs=self.tip_abs)

    def observables(self, params=None):
        """The AFM observables of this orbit (:class:`deafm.observables.Observables`): amplitude and
        phase against the drive cos(Omega t), mean deflection, minimum gap, peak forces, energies
        per cycle and the virial. ``params`` overrides the stored Params (required if none)."""
        from deafm.observables import orbit_observables

        return orbit_observables(self, params)

    @property
    def min_gap(self) -> float:
        return float(np.min(self.gap))


@dataclass(frozen=True)
class Bifurcation:
    """A located bifurcation on a branch: ``kind`` in BIFURCATION_KINDS, at ``Omega`` (or the
    continuation parameter ``value``) with tip ``amplitude`` (m); ``multiplier`` the critical one."""

    kind: str
    Omega: float
    amplitude: float
    value: float
    multiplier: complex
    index: int

    def __post_init__(self):
        if self.kind not in BIFURCATION_KINDS:
            raise ValueError(f"kind must be one of {BIFURCATION_KINDS}, got {self.kind!r}")
        check_finite("Bifurcation", Omega=self.Omega, amplitude=self.amplitude, value=self.value,
                     multiplier=self.multiplier)


@dataclass
class Branch:
    """A continued branch of periodic orbits (or the Eq. 46 curve of ``ROM.multiple_scales_branch``).

    ``parameter`` names the continuation parameter, ``values`` its values (equal to ``Omega`` for a
    frequency response); ``Omega``, ``amplitude`` (m) and ``stable`` per point in continuation
    order; ``bifurcations`` the located points; ``end_reason`` one of END_REASONS (``info`` has
    the details, e.g. the residual history on loss of convergence); ``orbits`` the PeriodicOrbits;
    ``children`` the branches switched onto at its bifurcations (period doubling: sub-harmonic 2).
    """

    parameter: str
    values: np.ndarray
    Omega: np.ndarray
    amplitude: np.ndarray
    stable: np.ndarray
    bifurcations: list
    end_reason: str
    orbits: list
    info: dict = field(default_factory=dict)
    children: list = field(default_factory=list)

    def __post_init__(self):
        if self.end_reason not in END_REASONS:
            raise ValueError(f"end_reason must be one of {END_REASONS}, got {self.end_reason!r}")
        check_finite("Branch", values=self.values, Omega=self.Omega, amplitude=self.amplitude)

    def __len__(self) -> int:
        return int(np.size(self.values))

    def to_dict(self) -> dict:
        return {"parameter": self.parameter, "values": self.values, "Omega": self.Omega,
                "amplitude_m": self.amplitude, "stable": self.stable,
                "bifurcations": [dict(kind=b.kind, Omega=b.Omega, amplitude_m=b.amplitude, value=b.value,
                                      multiplier=complex(b.multiplier)) for b in self.bifurcations],
                "end_reason": self.end_reason,
                "info": {k: v for k, v in self.info.items() if isinstance(v, (int, float, str, bool))}}

    def to_json(self, path=None) -> str:
        """JSON text of :meth:`to_dict` (orbits left out); written atomically when ``path`` is given."""
        return dump_json(self.to_dict(), path)

    def to_csv(self, path=None) -> str:
        """CSV with columns parameter value, Omega, amplitude_m, stable; atomic write to ``path``."""
        rows = ([repr(float(v)), repr(float(om)), repr(float(a)), int(bool(s))]
                for v, om, a, s in zip(self.values, self.Omega, self.amplitude, self.stable))
        return csv_text([self.parameter, "Omega", "amplitude_m", "stable"], rows, path)

    def plot(self, ax=None, *, label=None, **line_kw):
        """Amplitude (nm) against the parameter: stable solid, unstable dashed, bifurcations marked."""
        from deafm.plots import _split_plot, new_figure

        if ax is None:
            _, ax = new_figure()
        x = np.asarray(self.values, dtype=float)
        _split_plot(ax, x, np.asarray(self.amplitude) * 1e9, self.stable, label=label, **line_kw)
        marks = {"fold": "o", "period-doubling": "s", "neimark-sacker": "D", "branch-point": "^"}
        for b in self.bifurcations:
            ax.plot([b.value], [b.amplitude * 1e9], marks[b.kind], mfc="none", color="k")
        ax.set_xlabel(f"{self.parameter} (-)" if self.parameter == "Omega" else self.parameter)
        ax.set_ylabel("tip amplitude (nm)")
        return ax


@dataclass
class StabilityChart:
    """Floquet stability of the static equilibrium in the plane of Omega and ``parameter``
    (phi_ac by default: the Ince-Strutt chart), whose row values are ``values``.

    ``max_multiplier`` (len(values), len(Omega)) the largest |mu|; ``unstable`` where it exceeds 1;
    ``boundaries`` a list of curves, each an (k, 2) array of (Omega, value) points where
    max |mu| = 1, located by bisection in Omega on each row; ``info["kinds"]`` per curve
    "period-doubling" (mu = -1) or "fold" (mu = +1) where known.
    """

    Omega: np.ndarray
    values: np.ndarray
    max_multiplier: np.ndarray
    unstable: np.ndarray
    boundaries: list
    parameter: str = "phi_ac"
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        check_finite("StabilityChart", Omega=self.Omega, values=self.values,
                     max_multiplier=self.max_multiplier)
        for b in self.boundaries:
            check_finite("StabilityChart", boundary=b)

    def plot(self, ax=None, *, label=None, color="k"):
        from deafm.plots import new_figure

        if ax is None:
            _, ax = new_figure()
        ax.contourf(self.Omega, self.values, self.unstable.astype(float), levels=[0.5, 1.5],
                    colors=["0.85"])
        for i, b in enumerate(self.boundaries):
            ax.plot(b[:, 0], b[:, 1], "-", color=color, label=label if i == 0 else None)
        ax.set_xlabel("Omega (-)")
        ax.set_ylabel(f"{self.parameter} (V)" if self.parameter.startswith("phi_") else self.parameter)
        return ax
