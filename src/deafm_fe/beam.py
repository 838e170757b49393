"""``BeamFE``: the finite-element model of the DE-AFM cantilever, with the ROM's verbs.

The full nonlinear PDE Eq. 19 with the tip condition Eq. 20 (``formulation="paper"``) or the
natural condition of Hamilton's principle (``"variational"``, docs/reference.md#variational), on cubic Hermite elements;
no Taylor expansion, no modal truncation. Verbs and result types match :class:`deafm_rom.ROM`:
``equilibrium``, ``frequencies``, ``static_curve``, ``simulate``, ``deflection``, ``tip`` (the contract
:class:`deafm.api.CantileverModel`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deafm.continuation import trace_branch
from deafm.constants import CONTACT_GAP
from deafm.params import Params
from deafm.periodic.verbs import PeriodicVerbs
from deafm.results import Equilibrium, StaticCurve

from .modal import eigen, omega_from_lambda
from .stability import classify, critical_voltage
from .static import solve_static
from .system import BeamSystem

__all__ = ["BeamFE", "ModalResult", "MAX_ELEMENTS"]

#: Largest mesh accepted without ``force=True``: the round-off limit of double precision. The
#: bending operator's condition number grows as h^-4 (eps * cond(K_t) measured 3.5e-10 (N/16)^4 at
#: presets.paper(): 8.5e-8 at 64 elements, 3.4e-4 at 512) and the round-off floor of the static
#: residual, 64 eps |eta K_b| |u| / F, as h^-3 (5.7e-8 at 64, 1.9e-3 at 2048, 0.13 at 8192). The static
#: tip deflection at presets.paper() then differs from its 64-element value by 1.2e-5 (relative) at
#: 2048 elements, 1.3e-3 at 4096 and 5 % at 8192; at 32768 Newton "converges" in one iteration to a
#: meaningless state. 2048 keeps every quantity to better than 1e-4.
MAX_ELEMENTS = 2048


@dataclass
class ModalResult:
    """Linearised modes about an equilibrium: omega (ascending by Re omega^2), lambda = omega^2,
    coefficient vectors (n_dof, k), and the deflection shapes w(x) at ``x`` (k, len(x)), each
    scaled to int w^2 dx = 1 (the consistent mass) with a positive tip value where it is real."""

    omega: np.ndarray
    lam: np.ndarray
    vectors: np.ndarray
    x: np.ndarray
    shapes: np.ndarray


class BeamFE(PeriodicVerbs):
    """FE model of the DE-AFM cantilever (Eq. 19-20) on ``n_elements`` cubic Hermite elements.

    Parameters
    ----------
    params : deafm_rom.Params (SI; nondimensionalised by Eq. 18)
    n_elements : int, uniform mesh (default 32); ignored if ``mesh`` is given
    formulation : "paper" (Eq. 19-20 as printed) or "variational" (docs/reference.md#variational)
    mesh : node coordinates in [0, 1] (graded meshes)
    load : s(x, t), distributed load (nondimensional, positive towards the sample) -- MMS hook
    tip_load : P(t), extra tip force (positive towards the sample) -- MMS hook. With it the natural
        condition reads (eta1 + eta2) w'''(1) = ... - eta3/(Z - w(1))^2 - P(t) (:mod:`deafm_fe.system`).
    force : build a mesh finer than :data:`MAX_ELEMENTS` (the round-off limit) anyway.

    ``fe.system`` is the semi-discrete :class:`~deafm_fe.system.BeamSystem` (residual and exact
    tangents as functions of (u, u_t, u_tt, t)) on which every analysis here is built.
    """

    def __init__(self, params: Params, n_elements=32, formulation: str = "paper", mesh=None,
                 load=None, tip_load=None, *, force: bool = False):
        if not isinstance(force, (bool, np.bool_)):
            raise ValueError(f"force must be True or False, got {force!r}")
        if mesh is None:
            if isinstance(n_elements, (bool, np.bool_)) or not isinstance(n_elements, (int, np.integer)) \
                    or n_elements < 1:
                raise ValueError(f"n_elements must be an integer >= 1 (uniform mesh), got {n_elements!r}")
            count = int(n_elements)
        else:
            count = int(np.size(mesh)) - 1
        if count > MAX_ELEMENTS and not force:
            raise ValueError(
                f"n_elements = {count} exceeds the round-off limit MAX_ELEMENTS = {MAX_ELEMENTS}: the bending "
                f"operator's condition number grows as h^-4 (about {3.5e-10 * (count / 16) ** 4:.1e} / eps "
                f"here), so static tip deflections lose digits (1.3e-3 relative at 4096 elements, 5 % at 8192) "
                f"and Newton's residual test loses its meaning; pass force=True to build it anyway")
        self.system = BeamSystem(params, n_elements, formulation, mesh, load, tip_load)
        self.params = params
        self.formulation = formulation

    def __repr__(self) -> str:
        return (f"BeamFE(n_elements={self.n_elements}, formulation={self.formulation!r}, "
                f"n_dof={self.system.n})")

    @property
    def n_elements(self) -> int:
        return self.system.ops.n_elements

    @property
    def nodes(self) -> np.ndarray:
        return self.system.nodes

    @property
    def n_dof(self) -> int:
        """Number of generalised coordinates: the free FE DOFs (w, w' at the nodes but the clamp)."""
        return int(self.system.n)

    def _state(self, name, u):
        """A finite (n_dof,) coefficient vector, or ValueError naming ``name``."""
        try:
            arr = np.array(u, dtype=float)
        except (TypeError, ValueError):
            arr = None
        if arr is None or arr.shape != (self.n_dof,) or not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be a finite coefficient vector of length n_dof = {self.n_dof}, "
                             f"got {u!r}")
        return arr

    def tip(self, u):
        """Nondimensional tip deflection w(1) of the coefficient vector ``u``: (n_dof,) gives a float,
        (n_dof, m) an array over the columns."""
        a = np.asarray(u, dtype=float)
        if a.ndim not in (1, 2) or a.shape[0] != self.n_dof:
            raise ValueError(f"u must have shape (n_dof,) or (n_dof, m) with n_dof = {self.n_dof}, "
                             f"got shape {a.shape}")
        return float(a[self.system.tip]) if a.ndim == 1 else a[self.system.tip].copy()

    def deflection(self, x, *, u=None, k: int = 0) -> np.ndarray:
        """k-th x-derivative (k = 0, 1, 2) of the nondimensional deflection w at x in [0, 1] for the
        coefficient vector ``u`` (default the static equilibrium)."""
        if isinstance(k, bool) or k not in (0, 1, 2):
            raise ValueError(f"k (derivative order) must be 0, 1 or 2, got {k!r}")
        u = self.equilibrium().u if u is None else self._state("u", u)
        try:
            xa = np.atleast_1d(np.asarray(x, dtype=float))
        except (TypeError, ValueError):
            xa = None
        if xa is None or not np.all(np.isfinite(xa)) or np.any(xa < 0) or np.any(xa > 1):
            raise ValueError(f"x must be finite positions in [0, 1] (x/L), got {x!r}")
        return self.system.field(u, xa, k)

    # -- static ---------------------------------------------------------------------------------
    def equilibrium(self, guess=None, *, tol: float = 1e-12, max_iter: int = 50, t: float | None = None) -> Equilibrium:
        """Static equilibrium by line-search Newton from ``guess`` (a coefficient vector, default the
        undeflected beam). ``tol`` is the relative force residual of :mod:`deafm.api`
        (:func:`deafm_fe.static.solve_static`).

        By default (``t=None``) the equilibrium at rest, as the ROM's: with Omega > 0 the DC voltage
        alone (Eq. 34) and the holder at its mean position, without the AC part of V(t) or the base
        drive's displacement and inertial load; with Omega = 0 every load is static and acts as it
        is (the holder held at y_base). ``t`` (nondimensional time) gives instead the quasi-static
        snapshot with every load as it is at t (V(t), y_b(t), -y_b''(t)).

        Returns :class:`deafm.results.Equilibrium` with ``u`` the free coefficient vector,
        ``tip``/``gap`` in metres, ``stable`` from the linearised spectrum, and ``info`` holding
        the Newton residual history, the lowest eigenvalues and the stability verdict.
        """
        if guess is not None:
            guess = self._state("guess", guess)
        if t is None and self.params.Omega != 0.0:
            s, t = self.system.with_params(self.params.replace(phi_ac=0.0, y_base=0.0)), 0.0
        elif t is None:
            s, t = self.system, 0.0
        else:
            s, t = self.system, float(t)
        u, info = solve_static(s, guess, t, tol, max_iter)
        verdict, lam = classify(s, u)
        L = self.params.L
        w1 = float(u[s.tip])
        info.update(stability=verdict, lam=lam)
        return Equilibrium(u=u, tip=w1 * L, gap=s.tip_gap(u, t) * L, stable=verdict == "stable", info=info)

    def static_curve(self, Z, *, contact_gap: float = CONTACT_GAP, ds: float = 0.02, ds_max: float = 0.1,
                     tol: float = 1e-12, max_steps: int = 2000) -> StaticCurve:
        """Delta(Z): equilibrium gap versus initial separation, by pseudo-arclength continuation.

        ``Z`` (metres): the separations to cover -- an array or (Z_min, Z_max); the branch is
        traced from max(Z) downward through the jump-to-contact fold and ends where it leaves
        [min(Z), max(Z)] or the gap reaches ``contact_gap`` (m). Under "dmt" the gap has no such
        stop: the branch crosses the contact onset g = a0, where the tip stiffness jumps (a kink of
        :func:`deafm.continuation.trace_branch`, listed in ``info['kinks']``; where Z turns there
        it is the pull-off fold, kind "kink"), and follows the contact branch until Z leaves the
        range or falls to a0 (below which :class:`~deafm.params.Params` admits no DMT separation,
        and the point's stability could not be classified). Stability at each point from the
        spectrum of the exact tangent (:func:`deafm_fe.stability.classify`); folds located by
        :func:`deafm.continuation.trace_branch`. Result in metres.
        """
        Z = np.asarray(Z, dtype=float).ravel()
        L = self.params.L
        if Z.size < 2 or not np.all(np.isfinite(Z)) or Z.min() <= 0 or Z.min() == Z.max():
            raise ValueError(f"Z must hold >= 2 distinct positive separations in metres, got {Z!r}")
        if not contact_gap > 0:
            raise ValueError(f"contact_gap must be > 0 (metres), got {contact_gap!r}")
        s = self.system
        lo, hi = Z.min() / L, Z.max() / L
        g_c = contact_gap / L
        F = s.external_force(0.0) if s.has_loads else 0.0
        tip = s.tip

        def residual(u, z):
            return s.force_and_tangent_band(u, 0.0, z)[0] - F

        def jac_u(u, z):
            return s.layout.to_sparse(s.force_and_tangent_band(u, 0.0, z)[1])

        def jac_lam(u, z):
            r = np.zeros(s.n)
            r[tip] = s.tip_terms(u, 0.0, z)[2]  # d/dZ of -F(Z - y_b - w1) = dF/dw1
            return r

        law, a0 = s.law, self.params.nondim.a0

        def stop(u, z):  # at the contact distance of a contact-event law; at Z = a0 if Params need Z > a0
            return z - u[tip] <= g_c if law.contact_event else (law.Z_above_onset and z <= a0)

        e_tip = np.zeros(s.n)
        e_tip[tip] = -1.0

        def kink(u, z):  # prod (g - k_i) over the law's kinks, g = Z - w(1)
            v, dv = law.kink_function(z - u[tip])
            return v, dv * e_tip, dv

        def stability(u, z, J):
            return classify(s.with_params(self.params.replace(Z=z * L)), u)[0] == "stable"

        u0, _ = solve_static(s.with_params(self.params.replace(Z=hi * L)))
        br = trace_branch(residual, jac_u, jac_lam, u0, hi, lam_bounds=(lo, hi), ds=ds, ds_max=ds_max,
                          direction=-1, max_steps=max_steps, tol=tol, stop=stop, stability=stability,
                          kink=kink if law.kinks else None)
        Zb = br.lam * L
        delta = (br.lam - br.u[:, tip]) * L
        folds = [(f.lam * L, (f.lam - f.u[tip]) * L) for f in br.folds]
        return StaticCurve(Z=Zb, delta=delta, stable=np.asarray(br.stable, bool), folds=folds,
                           info=dict(br.info, formulation=self.formulation, n_elements=self.n_elements,
                                     contact_gap=contact_gap, fold_kinds=[f.kind for f in br.folds]))

    # -- modal ----------------------------------------------------------------------------------
    def _about(self, about):
        return self.equilibrium().u if about is None else self._state("about", about)

    def frequencies(self, k: int = 1, *, about=None) -> np.ndarray:
        """First k nondimensional circular frequencies about the state ``about`` (default the static
        equilibrium), ascending.

        Complex where lambda = omega^2 is (flutter, "paper" formulation) or negative (divergence).
        """
        self._check_k(k)
        lam, _ = eigen(self.system, self._about(about), k)
        return omega_from_lambda(lam)

    def _check_k(self, k):
        if isinstance(k, (bool, np.bool_)) or not isinstance(k, (int, np.integer)) or not 1 <= k <= self.n_dof:
            raise ValueError(f"k must be an integer in [1, n_dof = {self.n_dof}] (number of frequencies), got {k!r}")

    def modes(self, k: int = 1, *, about=None, x=None) -> ModalResult:
        """First k linearised modes: frequencies and mode shapes (see :class:`ModalResult`)."""
        self._check_k(k)
        lam, Q = eigen(self.system, self._about(about), k, vectors=True)
        x = self.nodes if x is None else np.asarray(x, dtype=float)
        shapes = []
        for j in range(Q.shape[1]):
            q = Q[:, j]
            if np.iscomplexobj(q):
                q = q / (q[self.system.tip] / abs(q[self.system.tip])) if q[self.system.tip] != 0 else q
                if np.all(np.abs(q.imag) <= 1e-12 * np.max(np.abs(q))):
                    q = q.real
            elif q[self.system.tip] < 0:
                q = -q
            Q[:, j] = q if np.iscomplexobj(Q) else q.real
            if np.iscomplexobj(q):
                shapes.append(self.system.field(q.real, x) + 1j * self.system.field(q.imag, x))
            else:
                shapes.append(self.system.field(q, x))
        return ModalResult(omega=omega_from_lambda(lam), lam=lam, vectors=Q, x=x, shapes=np.array(shapes))

    def critical_voltage(self, **options):
        """DC voltage at which the linearised system loses stability; see
        :func:`deafm_fe.stability.critical_voltage` (kind "divergence" or "flutter")."""
        return critical_voltage(self.system, **options)

    # -- transient ------------------------------------------------------------------------------
    def simulate(self, t_end, *, W0=None, Wdot0=0.0, contact_gap: float = CONTACT_GAP, **options):
        """Time history from the ROM amplitude W0 (+ Wdot0), or at rest at the equilibrium
        (``W0=None``); FE ``options``: dt, scheme, rho_inf, w0, w0dot, state0, rtol, atol, energy,
        snapshots, store_states, newton_tol, max_newton, max_step. Returns a
        :class:`deafm.results.Trajectory`. See :func:`deafm_fe.transient.simulate`."""
        from .transient import simulate

        return simulate(self, t_end, W0=W0, Wdot0=Wdot0, contact_gap=contact_gap, **options)

    #: the keys a sweep may set on the constructor (deafm.sweeps), with their types
    construction_keys = {"n_elements": int, "formulation": str}

    # -- periodic responses: the verbs of deafm.periodic.verbs.PeriodicVerbs on this system ------
    #: the assembled matrices do not depend on these (BeamSystem.with_params does not reassemble)
    continuation_parameters = ("Omega", "phi_ac", "phi_dc", "Z", "c")

    def periodic_system(self, params=None):
        """The beam as a system of :mod:`deafm.periodic.protocol` (:class:`deafm_fe.periodic.FESystem`)
        at ``params`` (default the beam's; re-parametrised without reassembly)."""
        from .periodic import FESystem

        return FESystem(self.system if params is None else self.system.with_params(params))

    @property
    def periodic_label(self) -> str:
        return f"FE ({self.n_elements} elements, {self.formulation})"

    backbone = PeriodicVerbs.nnm_backbone
