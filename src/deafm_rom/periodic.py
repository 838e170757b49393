"""The ROM as a second-order system for the periodic engine (:mod:`deafm.periodic.protocol`).

``model="full"`` (default, as in :func:`deafm_rom.integrate.simulate`): Eq. 27 (Eq. 35/42 for one
mode) with f(W) of Eq. 22 exact and V(t) of Eq. 40 exact, in residual form with exact tangents.
The equations and their tangents are :class:`deafm_rom.equations.FullModel` (base excitation
y_b = Y cos(Omega t) and any law of :mod:`deafm.laws` included): this adapter evaluates them on the
engine's samples. At a kink of the law (:attr:`deafm.laws.TipLaw.kinks`, e.g. the DMT onset
g = a0) f'' jumps or is unbounded: Newton on an orbit that crosses one converges only as the time
samples allow, not quadratically.

``model="cubic"``: Eq. 45 (one mode), as :func:`deafm_rom.integrate.simulate` integrates it by
default (V_AC^2 term and constant load dropped):
W'' + C_bar W' + omega0^2 W + alpha_q W^2 + alpha_c W^3 = F1 cos(Omega t) + (F2 + F3) cos(Omega t) W.
"""

from __future__ import annotations

import numpy as np

from deafm.params import Params

from .equations import CubicModel, FullModel, OneModeFullModel

__all__ = ["ROMSystem", "MODELS"]

MODELS = ("full", "cubic")


class ROMSystem:
    """Protocol adapter of a :class:`deafm_rom.ROM` at the parameters ``params`` (default the ROM's).

    The Galerkin tensors do not depend on Omega, the voltages, Z or c, so the full model reuses
    the ROM's; the cubic model's scalars of Eq. 37/45 are rebuilt when those parameters change.
    States are rows here ((n,) or (N, n)), columns in :mod:`deafm_rom.equations`.
    """

    def __init__(self, rom, model: str = "full", params: Params | None = None, _rom=None):
        if model not in MODELS:
            raise ValueError(f"model must be one of {MODELS}, got {model!r}")
        if model == "cubic" and rom.n_modes != 1:
            raise ValueError(f"model='cubic' (Eq. 37/45) is single-mode; this ROM has n_modes={rom.n_modes}")
        chk = rom.params if params is None else params
        if model == "cubic" and chk.y_base != 0:
            raise ValueError(f"model='cubic' (Eq. 45) has no base excitation: y_base = {chk.y_base!r} m; "
                             "use model='full'")
        if model == "cubic" and chk.nondim.law.kinks:
            raise ValueError(f"model='cubic' (Eq. 45) expands the lift about W = 0 (Eq. 30) and cannot "
                             f"represent contact: force_law = {chk.force_law!r} has kinks; use model='full'")
        self.base = rom
        self.model = model
        self.params = chk
        self.nd = nd = chk.nondim
        self.n = rom.n_modes
        self.p = rom.p
        self.Omega = chk.Omega
        self.singular = nd.law.singular
        # a ROM at these parameters, for static_state and the cubic scalars (neither depends on Omega)
        self._rom = _rom if _rom is not None else (rom if chk == rom.params else None)
        self.equations = (FullModel(rom, nd) if model == "full"
                          else CubicModel(self.rom.coefficients, nd))
        # one sample of one mode (shooting's steps): the float specialisation of the same formulas
        self._one = OneModeFullModel(rom, nd) if model == "full" and self.n == 1 else None

    @property
    def rom(self):
        """A ROM at this adapter's parameters (built on first use, of the base ROM's class)."""
        if self._rom is None:
            b = self.base
            self._rom = type(b)(self.params, b.n_modes, b.formulation, b.coefficients.n_quad)
        return self._rom

    def at(self, **changes) -> "ROMSystem":
        """The adapter at ``params.replace(**changes)`` (Omega, phi_ac, phi_dc, Z, c, ...)."""
        return ROMSystem(self.base, self.model, self.params.replace(**changes),
                         _rom=self._rom if set(changes) <= {"Omega"} else None)

    def tip_value(self, W) -> float:
        return float(self.p @ np.asarray(W, dtype=float))

    def gap(self, W, t: float = 0.0) -> float:
        """Z - y_b(t) - w1 (nondimensional); ValueError at g <= 0 under a singular law."""
        g = self.nd.Z - float(self.nd.base(t)) * (not self.nd.steady_base) - self.tip_value(W)
        if self.singular and not g > 0:
            raise ValueError(f"tip-sample gap must be > 0, got Z - y_b - w(1) = {g!r} (nondimensional); "
                             f"the {self.nd.law.name!r} law is singular at contact")
        return g

    def static_state(self) -> np.ndarray:
        if self.model == "cubic":
            return np.zeros(1)  # Eq. 45 drops the constant load: W = 0 is the static state
        return np.asarray(self.rom.equilibrium().u, dtype=float)

    # -- the residual form: rows here, columns in the equations ----------------------------------
    def residual_batch(self, U, Ut, Utt, t):
        """r at N samples: U, Ut, Utt (N, n), t (N,) -> (N, n)."""
        return self.equations.residual(U.T, Ut.T, Utt.T, np.asarray(t, dtype=float)).T

    def tangents_batch(self, U, Ut, Utt, t):
        """(K, C, M), each (N, n, n), at N samples."""
        return self.equations.tangents(U.T, Ut.T, Utt.T, np.asarray(t, dtype=float))

    def residual_Omega_batch(self, U, Ut, Utt, t):
        """dr/dOmega at N samples (N, n); zero for the cubic model (no base drive)."""
        if self.model == "cubic":
            return np.zeros(np.shape(U))
        return self.equations.residual_Omega(U.T, Ut.T, Utt.T, np.asarray(t, dtype=float)).T

    def residual_dZ_batch(self, U, Ut, Utt, t):
        """dr/dZ (Z nondimensional) at N samples, (N, n): the tracer's exact column in Z."""
        if self.model == "cubic":
            raise ValueError("model='cubic' (Eq. 45) has Z inside its coefficients: continue the full model in Z")
        return self.equations.residual_dZ(U.T, Ut.T, Utt.T, np.asarray(t, dtype=float)).T

    def residual(self, W, W_t, W_tt, t: float = 0.0):
        if self._one is not None:
            return np.array([self._one.residual(float(W[0]), float(W_t[0]), float(W_tt[0]), float(t))])
        return self.equations.residual(*_col(W, W_t, W_tt), float(t))[:, 0]

    def tangents(self, W, W_t, W_tt, t: float = 0.0):
        if self._one is not None:
            return tuple(np.array([[X]]) for X in self._one.tangents(float(W[0]), float(W_t[0]),
                                                                      float(W_tt[0]), float(t)))
        return tuple(X[0] for X in self.equations.tangents(*_col(W, W_t, W_tt), float(t)))

    def residual_Omega(self, W, W_t, W_tt, t: float = 0.0):
        return self.residual_Omega_batch(*(c.T for c in _col(W, W_t, W_tt)), float(t))[0]

    def residual_dZ(self, W, W_t, W_tt, t: float = 0.0):
        return self.residual_dZ_batch(*(c.T for c in _col(W, W_t, W_tt)), float(t))[0]


def _col(*arrays):
    """One state (n,) as a column (n, 1)."""
    return tuple(np.asarray(a, dtype=float).reshape(-1, 1) for a in arrays)


# -- Eq. 46 as a branch (ROM.multiple_scales_branch) ---------------------------------------------

def multiple_scales_branch(rom, Omega_range, *, printed=False, n=400):
    """Eq. 46 as a :class:`deafm.periodic.Branch`: the lower and upper solutions sigma(a) joined at
    the peak, in Omega = omega0 + sigma, clipped to ``Omega_range``; tip amplitude |phi_1(1)| a L;
    the jump points of Eq. 46 as folds."""
    from deafm.periodic.api import _check_range
    from deafm.periodic.results import Bifurcation, Branch

    from .multiple_scales import frequency_response as eq46

    lo, hi = _check_range("Omega_range", Omega_range)
    c = rom.coefficients
    fr = eq46(c.omega0, c.alpha_q, c.alpha_c, c.C_bar, c.F1, n=n, printed=printed)
    Om = np.concatenate([fr.Omega[0], fr.Omega[1][::-1]])
    a = np.concatenate([fr.a, fr.a[::-1]])
    st = np.concatenate([fr.stable[0], fr.stable[1][::-1]])
    keep = (Om >= lo) & (Om <= hi)
    if not keep.any():
        raise ValueError(f"Omega_range {Omega_range!r} misses the Eq. 46 curve "
                         f"(omega0 = {c.omega0!r}, peak at a = {fr.a.max()!r})")
    scale = abs(float(rom.p[0])) * rom.params.L
    Ok, ak = Om[keep], a[keep]

    def bracket(Oj, aj):
        """The point i of the kept curve with the jump between i and i + 1: the curve is a
        function of a on each half, so a brackets aj there; of those, the one nearest in Omega."""
        i = np.flatnonzero((np.minimum(ak[:-1], ak[1:]) <= aj) & (aj <= np.maximum(ak[:-1], ak[1:])))
        if i.size == 0:
            return int(np.argmin(np.abs(ak - aj)))
        return int(i[np.argmin(np.abs(0.5 * (Ok[i] + Ok[i + 1]) - Oj))])

    bifs = [Bifurcation("fold", float(Oj), float(aj) * scale, float(Oj), 1.0 + 0j, bracket(Oj, aj))
            for Oj, aj in fr.jumps if lo <= Oj <= hi]
    return Branch(parameter="Omega", values=Om[keep], Omega=Om[keep], amplitude=a[keep] * scale,
                  stable=st[keep], bifurcations=bifs, end_reason="range done", orbits=[],
                  info={"method": "multiple-scales", "printed": printed, "omega0": c.omega0})
