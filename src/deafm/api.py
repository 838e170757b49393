"""The contract shared by the reduced-order model and the finite-element model: ``CantileverModel``.

``deafm_rom.ROM`` (the paper's extended-Galerkin model, Eq. 21-28) and ``deafm_fe.BeamFE``
(Hermite-beam FE of Eq. 19-20) both satisfy this :class:`typing.Protocol`; the verification suite
and the CLIs call them through it. Every argument after the first positional one is keyword-only.
A model that cannot honour an argument raises ``ValueError`` saying so (never swallows it).

Units: times, frequencies, states and deflections nondimensional as in Eq. 18; the lengths in the
result objects (``Equilibrium.tip``/``gap``, ``StaticCurve``, ``Trajectory.tip``/``gap``) and the
``contact_gap`` arguments are metres. A *state vector* ``u`` is the model's generalised coordinates:
the modal amplitudes W (shape ``(n_modes,)``, Eq. 21) for the ROM, the free coefficient vector
(``(n_dof,)``: w and w' at the nodes) for the FE.

Attributes
----------
params : deafm.Params
    SI parameters. ``formulation`` : str, ``"paper"`` (Eq. 19-20 as printed) or ``"variational"``.
    ``n_dof`` : int, number of generalised coordinates (ROM: n_modes; FE: free DOFs).

Verbs
-----
``equilibrium(guess=None, *, tol=1e-12, max_iter=50) -> Equilibrium``
    Static equilibrium under the DC voltage (Eq. 19-20 / Eq. 27 at rest) by Newton's method with the
    exact tangent, from ``guess`` (a state vector; default the undeflected beam, u = 0).
    **tol** has one meaning for both models (:data:`TOL_MEANING`): Newton stops at the first iterate
    whose residual satisfies ``||R||_inf <= tol * F + 64 eps * F_round``, where ``F`` is the size
    (inf-norm) of the largest force in play at that iterate (ROM: the largest of the summed terms
    of R in Eq. 27; FE: the bending force eta K_b u, the tip force eta3 / gap^2 and applied loads)
    and ``F_round`` the size of the summands that cancel in it, its round-off floor (ROM: F itself,
    each term being evaluated to a few eps; FE: || |eta K_b| |u| ||, which exceeds F by the
    cancellation in the bending force: at presets.paper() 64 eps F_round / F is 8.4e-10 with 16
    elements, 7.0e-9 with 32, 5.7e-8 with 64, growing as h^-3; a smaller tol is met at that floor).
    So ``tol`` is a *relative force residual*. ``info['relative_residuals']`` records ||R||_inf / F per
    iterate. Raises RuntimeError when Newton does not converge in ``max_iter`` iterations.
``frequencies(k=1, *, about=None) -> ndarray``
    The ``k`` lowest linearised undamped circular frequencies (nondimensional, Eq. 18 time),
    ascending by real part, about the state ``about`` (default the static equilibrium). Real
    (float) when the spectrum is real and positive, complex otherwise (a complex pair: flutter;
    imaginary: divergence).
``static_curve(Z, *, contact_gap=CONTACT_GAP, ds=0.02, ds_max=0.1, tol=1e-12, max_steps=2000) -> StaticCurve``
    Equilibrium gap Delta versus separation Z (Section 7, Fig. 12; metres), traced from max(Z)
    down through the jump-to-contact fold by pseudo-arclength continuation (:mod:`deafm.continuation`).
``simulate(t_end, *, W0=None, Wdot0=0.0, contact_gap=CONTACT_GAP, **options) -> Trajectory``
    Time history to nondimensional ``t_end`` from the paper's first-mode amplitude ``W0`` and
    velocity ``Wdot0`` (w(x, 0) = phi_1 W0 + f g, Eq. 21-26; the ROM also takes (n_modes,) arrays).
    ``W0=None``: start at rest at the static equilibrium (then ``Wdot0`` must be 0). The run stops
    at ``contact_gap`` metres (status 1, an Event). Model-specific ``options`` are keyword-only;
    an option the model does not have raises ValueError. Both take ``max_steps``, a budget of time
    steps (ROM 10^6, FE 2 x 10^6 by default): a run that would exceed it is refused up front where
    its step count is known (fixed steps) or ends at it with status -1 and a message naming it
    (adaptive steps).
``deflection(x, *, u=None, k=0) -> ndarray``
    k-th x-derivative (k = 0, 1, 2) of the nondimensional deflection w at positions x in [0, 1]
    (x / L) for the state ``u`` (default the static equilibrium); shape of ``np.atleast_1d(x)``.
``tip(u) -> float or ndarray``
    Nondimensional tip deflection w(1) of a state (vectorised over the columns of an
    (n_dof, m) array). ``tip(eq.u) * params.L == eq.tip``.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from .constants import CONTACT_GAP
from .params import Params
from .results import Equilibrium, StaticCurve, Trajectory

__all__ = ["CantileverModel", "TOL_MEANING", "ROUND_OFF_FACTOR"]

#: The one meaning of ``equilibrium(tol=...)`` (module docstring).
TOL_MEANING = "||R||_inf <= tol * F + 64 eps * F_round (relative force residual)"
#: Multiple of machine epsilon in the round-off floor of the equilibrium criterion.
ROUND_OFF_FACTOR = 64.0


@runtime_checkable
class CantileverModel(Protocol):
    """A DE-AFM cantilever model (ROM or FE) with the shared verbs of the module docstring."""

    params: Params
    formulation: str
    n_dof: int

    def equilibrium(self, guess=None, *, tol: float = 1e-12, max_iter: int = 50) -> Equilibrium: ...

    def frequencies(self, k: int = 1, *, about=None) -> np.ndarray: ...

    def static_curve(self, Z, *, contact_gap: float = CONTACT_GAP, ds: float = 0.02, ds_max: float = 0.1,
                     tol: float = 1e-12, max_steps: int = 2000) -> StaticCurve: ...

    def simulate(self, t_end, *, W0=None, Wdot0=0.0, contact_gap: float = CONTACT_GAP,
                 **options) -> Trajectory: ...

    def deflection(self, x, *, u=None, k: int = 0) -> np.ndarray: ...

    def tip(self, u): ...
