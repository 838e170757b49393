"""Result types shared by the ROM and the FE, so that the verification suite compares them as they are.

Conventions: times and modal amplitudes nondimensional (the paper's), lengths in metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import check_finite
from .params import Params

__all__ = ["Event", "Trajectory", "StaticCurve", "Equilibrium"]


@dataclass(frozen=True)
class Event:
    """Something that ended a run early. ``kind`` is 'contact' (gap fell to the contact distance),
    'divergence' (the tip deflection grew to the beam length: an unbounded motion) or, for the ROM,
    'singular-mass' (its mass matrix I + f' Y1 p^T became singular near the sample)."""

    kind: str
    t: float  # nondimensional time
    gap: float  # metres, at the event
    message: str


@dataclass
class Trajectory:
    """A time history: ROM (``simulate``) and FE (``simulate``) both return this.

    ``t`` nondimensional; ``W``/``Wdot`` the first-mode amplitude in the paper's coordinate
    (w = phi_1 W + f g for the ROM; the projection of w - f g on phi_1 for the FE); ``tip`` the tip
    deflection w(L) and ``gap`` = Z - w(L), both in metres. ``status``: 0 reached ``t_end``,
    1 stopped by ``event``, -1 solver failure (``message`` says why; arrays hold what was computed).
    ``tip_abs`` the absolute tip position y_b(t) + w(L) (m; equal to ``tip`` without a base drive,
    docs/reference.md#base-excitation), so that ``gap`` = Z - ``tip_abs``.
    ``Q``/``Qdot``: all generalised coordinates (n_dof, n_t), where the model has more than W.
    ``info``: solver counters (nfev, njev, nlu, n_steps, newton_iterations, ...).
    """

    t: np.ndarray
    W: np.ndarray
    Wdot: np.ndarray
    tip: np.ndarray
    gap: np.ndarray
    event: Event | None
    params: Params
    status: int = 0
    message: str = ""
    info: dict = field(default_factory=dict)
    Q: np.ndarray | None = None
    Qdot: np.ndarray | None = None
    energy: dict[str, np.ndarray] | None = None
    snapshots: Any = None
    tip_abs: np.ndarray | None = None

    def __post_init__(self):
        if self.tip_abs is None:
            # y_b(t) L + w(L): the holder position added to the relative tip deflection
            self.tip_abs = np.asarray(self.tip, dtype=float) + self.params.to_metres(
                self.params.nondim.base(self.t))
        check_finite("Trajectory", t=self.t, W=self.W, Wdot=self.Wdot, tip=self.tip, gap=self.gap,
                     Q=self.Q, Qdot=self.Qdot, tip_abs=self.tip_abs)

    @property
    def success(self) -> bool:
        return self.status >= 0

    @property
    def t_seconds(self) -> np.ndarray:
        return self.params.to_seconds(self.t)

    def observables(self, periods: int = 1, samples_per_period: int = 256):
        """AFM observables (:class:`deafm.observables.Observables`) of the steady state: the last
        ``periods`` whole drive periods 2 pi / Omega, interpolated onto a uniform grid.
        ValueError if the run is shorter, ended early or has no drive frequency."""
        from .observables import trajectory_observables

        return trajectory_observables(self, periods, samples_per_period)


@dataclass
class StaticCurve:
    """Equilibrium gap Delta versus initial separation Z (Section 7, Fig. 12), metres.

    Points are ordered along the traced branch (continuation order, so Z is not monotone past a
    fold). ``stable`` flags each point; ``folds`` lists (Z, Delta) where the branch turns
    (jump to contact; under "dmt" also the pull-off at the contact onset g = a0, a point of
    ``info['kinks']``), located to solver precision; ``info['fold_kinds']`` says which is which
    ("fold": a smooth turn, the jump to contact; "kink": the turn at the contact onset, the pull-off).
    """

    Z: np.ndarray
    delta: np.ndarray
    stable: np.ndarray
    folds: list[tuple[float, float]]
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        check_finite("StaticCurve", Z=self.Z, delta=self.delta)

    @property
    def tip(self) -> np.ndarray:
        """Tip deflection Z - Delta (m)."""
        return self.Z - self.delta


@dataclass
class Equilibrium:
    """One static equilibrium: ``W`` (ROM modal amplitudes or FE coefficient vector), tip (m), gap (m)."""

    u: np.ndarray
    tip: float
    gap: float
    stable: bool
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        check_finite("Equilibrium", u=self.u, tip=self.tip, gap=self.gap)
