"""The FE beam as a second-order system for the periodic engine (:mod:`deafm.periodic.protocol`).

:class:`deafm_fe.system.BeamSystem` already has the residual R = M u_tt + c M u_t + f(u, t) - F(t)
of the weak forms of Eq. 19-20 and its exact tangents; this adapter adds the excitation frequency,
``at(**changes)`` (a parameter change without reassembly) and the static state. The load hooks
(``load``, ``tip_load``) may depend on t in any way, which the harmonic-balance Omega-derivative
does not allow (it assumes a dependence through Omega t only), so a beam with hooks is refused.
The base drive (docs/reference.md#base-excitation) is carried by the system's residual: the gap
Z - y_b(t) - w(1) and the inertial load Omega^2 Y cos(Omega t) int v dx depend on t through Omega t;
the load's amplitude also depends on Omega itself (:meth:`FESystem.residual_Omega`).
"""

from __future__ import annotations

import numpy as np

from deafm.params import Params

from .static import solve_static
from .system import BeamSystem

__all__ = ["FESystem"]


class FESystem:
    """Protocol adapter of a :class:`BeamSystem` (its params give Omega, voltages, Z, c)."""

    def __init__(self, system: BeamSystem):
        if not isinstance(system, BeamSystem):
            raise ValueError(f"system must be a BeamSystem, got {type(system).__name__}")
        if system.has_loads:
            raise ValueError("a BeamSystem with load/tip_load hooks cannot be used for periodic "
                             "responses (their time dependence is not through Omega t)")
        self.system = system
        self.params: Params = system.params
        self.n = system.n
        self.Omega = self.params.Omega
        self._u_static = None

    def at(self, **changes) -> "FESystem":
        other = FESystem(self.system.with_params(self.params.replace(**changes)))
        if set(changes) <= {"Omega"}:
            other._u_static = self._u_static
        return other

    def residual(self, u, u_t, u_tt, t: float = 0.0):
        return self.system.residual(u, u_t, u_tt, t)

    def tangents(self, u, u_t=None, u_tt=None, t: float = 0.0):
        s = self.system
        K, C = s.stiffness_tangent(u, t, fmt="dense"), s.c * self._M
        if s.dissipative:  # the tip entries of a gap-rate dependent law
            _, dw, dv = s.tip_rate_terms(u, u_t, t)
            K[s.tip, s.tip] -= dw
            C = C.copy()
            C[s.tip, s.tip] -= dv
        return K, C, self._M

    def residual_batch(self, U, Ut, Utt, t):
        """R at N samples at once (:meth:`BeamSystem.residual_batch`)."""
        return self.system.residual_batch(U, Ut, Utt, t)

    def tangents_batch(self, U, Ut, Utt, t):
        """(K, C, M), each (N, n, n), at N samples: the dense tangents of :meth:`tangents` at once."""
        N = len(t)
        s = self.system
        K = s.stiffness_tangent_batch(U, t)
        M = self._M
        shape = (N,) + M.shape
        C = np.broadcast_to(s.c * M, shape)
        if s.dissipative:  # the tip entries of a gap-rate dependent law
            _, dw, dv = s.tip_rate_batch(U, Ut, t)
            K[:, s.tip, s.tip] -= dw
            C = C.copy()
            C[:, s.tip, s.tip] -= dv
        return K, C, np.broadcast_to(M, shape)

    @property
    def _M(self):
        M = getattr(self.system, "_periodic_M_dense", None)
        if M is None:
            M = self.system.M.toarray()
            self.system._periodic_M_dense = M
        return M

    def tip_value(self, u) -> float:
        return float(u[self.system.tip])

    def gap(self, u, t: float = 0.0) -> float:
        """Z - y_b(t) - w(1) (nondimensional); ValueError at g <= 0 only under "vdw"."""
        return self.system.gap(u, t)

    def residual_Omega(self, u, u_t, u_tt, t: float = 0.0):
        """d R / d Omega at fixed phase Omega t: the base load Omega^2 Y cos(Omega t) depends on Omega
        beyond its phase, by -2 Omega Y cos(Omega t) int v dx (zero without a base drive)."""
        s = self.system
        if not s.has_base:
            return np.zeros(s.n)
        return -(2.0 * s.Omega * s.base(t)) * s.base_vector

    def static_state(self) -> np.ndarray:
        """The equilibrium at rest: the DC voltage alone (V = V_DC; BeamSystem.voltage(0) would add
        the AC amplitude) and the holder at its mean position (no base displacement or inertial
        load), as :meth:`BeamFE.equilibrium` and the ROM's."""
        if self._u_static is None:
            dc = self.system.with_params(self.params.replace(phi_ac=0.0, y_base=0.0))
            self._u_static, _ = solve_static(dc)
        return self._u_static.copy()


def _residual_dZ(self, u, u_t=None, u_tt=None, t: float = 0.0):
    """dR/dZ (Z nondimensional) at fixed u: Z enters only the tip force F(g), g = Z - y_b(t) - w(1),
    subtracted at the tip DOF, so dR/dZ = -F'(g) e_tip = (dF/dw1) e_tip (:meth:`BeamSystem.tip_terms`)."""
    r = np.zeros(self.n)
    if self.system.has_tip:
        r[self.system.tip] = self.system.tip_terms(np.asarray(u, dtype=float), float(t))[2]
    return r


FESystem.residual_dZ = _residual_dZ
