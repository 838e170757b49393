"""The reduced-order model: ``ROM(params, n_modes=1, formulation="paper")``.

The n-mode extended-Galerkin model (Eq. 21-28, Eq. 27/35/42 for one mode) is written once in
:mod:`.equations` (:attr:`ROM.equations`): M(W) W'' + c M(W) W' + Y1 f''(w1) (p . W')^2 + R(W, V(t))
= 0 with the state-dependent mass M(W) = I + f'(w1) Y1 p^T, the lift f of Eq. 22 exact for any law
of :mod:`deafm.laws` (docs/reference.md#tip-sample-laws), and with a base drive y_b(t) the gap
Z - y_b - w1 and the modal load s(t) Y0 (derivation in :mod:`.integrate`).

The verbs delegate to one module each: :mod:`.integrate` (``simulate``), :mod:`.static`
(``equilibrium``, ``frequencies``, ``static_curve``), :mod:`.multiple_scales` (``free_vibration``,
``backbone``, ``multiple_scales_response``); the periodic verbs are :class:`deafm.periodic.verbs.PeriodicVerbs`
on ``periodic_system()``. Coefficients (:mod:`.coefficients`) are built once here.
"""

from __future__ import annotations

import math

import numpy as np

from .coefficients import FORMULATIONS, Coefficients, build_coefficients, cached_modes
from .equations import FullModel
from .integrate import simulate
from .static import _modal_vector, equilibrium, frequencies, static_curve
from deafm.constants import CONTACT_GAP
from deafm.params import Params
from deafm.periodic.verbs import PeriodicVerbs
from deafm.shapes import Modes, lifting_function

__all__ = ["ROM", "MAX_MODES", "coefficient_memory"]

#: Largest ``n_modes`` accepted without ``force=True``: the memory of the Galerkin tensors. Y9
#: (Eq. 28) has n^4 entries and is symmetrised over its last three indices, so building the
#: coefficients holds about 3.5 such arrays at once (tracemalloc peak measured 3.2 x 8 n^4 bytes at
#: n = 32, 2.4 x at 24); every right-hand side of ``simulate`` then costs n^4 operations. 64 modes
#: need about 0.47 GB; 200 modes about 45 GB.
MAX_MODES = 64


def coefficient_memory(n_modes: int) -> float:
    """Estimated peak bytes to build the n-mode coefficients (:data:`MAX_MODES`)."""
    return 3.5 * 8.0 * float(n_modes) ** 4


def _physical_memory():
    try:
        import os

        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX
        return None


class ROM(PeriodicVerbs):
    """Extended-Galerkin reduced-order model of the DE-AFM cantilever (Sections 2.7-6).

    Parameters
    ----------
    params : Params
        SI parameters (see :mod:`deafm.presets`).
    n_modes : int
        Number of cantilever modes (the paper uses 1).
    formulation : {"paper", "variational"}
        "paper": Galerkin on the strong form Eq. 19-20 as printed (Eq. 28); "variational": Galerkin
        on the weak form of Hamilton's principle (docs/reference.md#variational).
    n_quad : int, optional
        Gauss-Legendre points for the coefficients (default
        :func:`deafm_rom.coefficients.default_n_quad`).
    force : bool
        Accept ``n_modes`` above :data:`MAX_MODES` (never above the machine's memory).
    """

    def __init__(self, params: Params, n_modes: int = 1, formulation: str = "paper",
                 n_quad: int | None = None, *, force: bool = False):
        if not isinstance(params, Params):
            raise ValueError(f"params must be a deafm_rom.Params, got {type(params).__name__}")
        if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
            raise ValueError(f"n_modes must be an integer >= 1, got {n_modes!r}")
        if not isinstance(force, (bool, np.bool_)):
            raise ValueError(f"force must be True or False, got {force!r}")
        need = coefficient_memory(n_modes)
        if n_modes > MAX_MODES and not force:
            raise ValueError(f"n_modes = {n_modes} exceeds MAX_MODES = {MAX_MODES}: the order-4 Galerkin "
                             f"tensor Y9 (Eq. 28) needs about {need / 1e9:.3g} GB to build "
                             f"({coefficient_memory(MAX_MODES) / 1e9:.2g} GB at the limit) and every "
                             "right-hand side n^4 operations; pass force=True to try anyway")
        phys = _physical_memory()
        if phys is not None and need > phys:
            raise ValueError(f"n_modes = {n_modes} needs about {need / 1e9:.3g} GB for the Galerkin "
                             f"tensors, more than this machine's {phys / 1e9:.3g} GB of memory "
                             "(refused even with force=True)")
        if formulation not in FORMULATIONS:
            raise ValueError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
        if n_quad is not None and (isinstance(n_quad, bool) or not isinstance(n_quad, (int, np.integer))
                                   or n_quad < 16):
            raise ValueError(f"n_quad must be None or an integer >= 16, got {n_quad!r}")
        self.params = params
        self.nd = params.nondim
        self.n_modes = int(n_modes)
        self.formulation = formulation
        self.modes: Modes = cached_modes(self.n_modes)
        self.coefficients: Coefficients = build_coefficients(
            params, self.n_modes, formulation, n_quad, modes=self.modes)
        self.p = self.coefficients.phi_tip

    def __repr__(self) -> str:
        return f"ROM(n_modes={self.n_modes}, formulation={self.formulation!r})"

    @property
    def n_dof(self) -> int:
        """Number of generalised coordinates (the modal amplitudes W): n_modes (:mod:`deafm.api`)."""
        return self.n_modes

    # -- kinematics ---------------------------------------------------------------------------
    def tip(self, u):
        """Nondimensional tip deflection w(1) = sum_n phi_n(1) W_n (g(1) = 0, Eq. 24) of the modal
        amplitudes ``u``: (n,) gives a float, (n, m) an array over the columns."""
        a = np.asarray(u, dtype=float)
        if a.ndim not in (1, 2) or a.shape[0] != self.n_modes:
            raise ValueError(f"u must have shape (n_modes,) or (n_modes, m) with n_modes = {self.n_modes}, "
                             f"got shape {a.shape}")
        w1 = self.p @ a
        return float(w1) if np.ndim(w1) == 0 else w1

    def deflection(self, x, *, u=None, k=0):
        """k-th x-derivative (k = 0, 1, 2) of w(x) = sum phi_n(x) W_n + f(w(1)) g(x) (Eq. 21, 26),
        nondimensional; x in [0, 1], ``u`` the modal amplitudes W (default the static equilibrium)."""
        if isinstance(k, bool) or k not in (0, 1, 2):
            raise ValueError(f"k (derivative order) must be 0, 1 or 2, got {k!r}")
        W = self.equilibrium().u if u is None else _modal_vector("u", u, self.n_modes)
        try:
            xa = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            xa = None
        if xa is None or not np.all(np.isfinite(xa)) or np.any(xa < 0) or np.any(xa > 1):
            raise ValueError(f"x must be finite positions in [0, 1] (x/L), got {x!r}")
        f = self.lift(self.tip(W))[0]
        return W @ self.modes(xa, k) + f * lifting_function(np.atleast_1d(xa), k)

    def lift(self, w1, Z=None, floor=None):
        """f(w1) of Eq. 22 and its first three w1-derivatives, as floats.

        f = -F(g) / eta with g = Z - w1 and F the tip force of ``params.force_law``
        (:mod:`deafm.laws`, docs/reference.md#tip-sample-laws): -eta3 / (eta g^2) under "vdw". ``Z`` (nondimensional) defaults to the parameter's; with a moving base pass
        Z - y_b(t) (the lift then depends on the absolute tip w1 + y_b, docs/reference.md#base-excitation).
        With ``floor`` (singular laws only) the gap is clipped at ``floor`` (derivatives then 0):
        used inside the time integrator only, where the contact event stops the run first. Without
        it a gap <= 0 raises ValueError under a singular law; the others are defined at every gap.
        """
        Z = self.nd.Z if Z is None else Z
        z = Z - float(w1)
        law = self.nd.law
        if law.singular:
            if floor is not None and z < floor:
                return -law.scalar(floor)[0] / self.nd.eta, 0.0, 0.0, 0.0
            if not z > 0:
                raise ValueError(f"tip-sample gap must be > 0, got Z - w(1) = {z!r} (nondimensional); "
                                 f"the {law.name!r} law is singular at contact")
        if not math.isfinite(z):
            raise ValueError(f"tip-sample gap must be finite, got Z - w(1) = {z!r} (nondimensional)")
        ie = 1.0 / self.nd.eta
        F, F1, F2, F3 = law.scalar(z)  # d^k f / dw1^k = -(-1)^k F^(k)(g) / eta (Eq. 22)
        return -F * ie, F1 * ie, -F2 * ie, F3 * ie

    @property
    def base_load(self) -> np.ndarray:
        """Y0_n = int_0^1 phi_n dx: the projection (Eq. 25) of the uniform inertial load
        s(t) = -y_b''(t) = Omega^2 Y cos(Omega t) of the moving base (docs/reference.md#base-excitation);
        the modal load is s(t) Y0 (derivation in :mod:`deafm_rom.integrate`)."""
        if getattr(self, "_Y0", None) is None:
            from deafm.shapes import gauss_legendre

            xq, wq = gauss_legendre(self.coefficients.n_quad)
            self._Y0 = self.modes(xq, 0) @ wq
        return self._Y0

    # -- the equations of motion (deafm_rom.equations) -----------------------------------------
    @property
    def equations(self) -> FullModel:
        """The full model (Eq. 27/35/42) at this ROM's parameters: R, the residual form and their
        exact tangents on batches of states (:class:`deafm_rom.equations.FullModel`)."""
        if getattr(self, "_equations", None) is None:
            self._equations = FullModel(self)
        return self._equations

    def static_residual(self, W, V=None, Z=None):
        """Static residual R(W, V) with f = f(p.W) (Eq. 27 at rest) and its exact Jacobian K_t."""
        V = self.nd.V_DC if V is None else V
        W = np.asarray(W, dtype=float)
        f, f1, _, _ = self.lift(self.tip(W), Z)
        eq, Wc = self.equations, W[:, None]
        T = eq.contractions(Wc)
        return eq.restoring(Wc, V, f, *T)[:, 0], eq.static_tangent(Wc, V, f, f1, *T)[0]

    # -- verbs (the contract of deafm.api.CantileverModel) ------------------------------------
    def simulate(self, t_end, *, W0=None, Wdot0=0.0, contact_gap=CONTACT_GAP, Z_ramp=None, **options):
        """Time integration of the full (Eq. 27/35/42) or cubic (Eq. 37/45) model from W0, Wdot0
        (``W0=None``: at rest at the static equilibrium); see :func:`deafm_rom.integrate.simulate`
        for ``options`` (model, method, rtol, atol, t_eval, max_step, keep_constant, keep_vac2) and
        ``Z_ramp`` (approach/retract); base drive (``y_base``) and ``force_law`` come from the params."""
        return simulate(self, t_end, W0=W0, Wdot0=Wdot0, contact_gap=contact_gap, Z_ramp=Z_ramp, **options)

    def equilibrium(self, guess=None, *, tol=1e-12, max_iter=50):
        """Static equilibrium of Eq. 27 under the DC voltage (Newton, relative residual ``tol``);
        see :func:`deafm_rom.static.equilibrium`."""
        return equilibrium(self, guess, tol=tol, max_iter=max_iter)

    def frequencies(self, k=1, *, about=None):
        """The k lowest linearised circular frequencies of Eq. 27 about ``about`` (default the static
        equilibrium; omega0 of Eq. 37 for one mode at W = 0); see :func:`deafm_rom.static.frequencies`."""
        return frequencies(self, k, about=about)

    def static_curve(self, Z, *, contact_gap=CONTACT_GAP, ds=0.02, ds_max=0.1, tol=1e-12, max_steps=2000):
        """Delta(Z) of Section 7 (Fig. 12) by continuation through the fold; see
        :func:`deafm_rom.static.static_curve`."""
        return static_curve(self, Z, contact_gap=contact_gap, ds=ds, ds_max=ds_max, tol=tol,
                            max_steps=max_steps)

    def free_vibration(self, t, a0, beta0=0.0):
        """Eq. 38 with this model's omega0, alpha_q (first mode). Raises ValueError when omega0 is
        undefined (omega0^2 <= 0, see :attr:`Coefficients.omega0`)."""
        from .multiple_scales import _check_real, free_vibration

        _check_real("a0", a0)
        self._check_amplitude("a0", a0)
        c = self.coefficients
        return free_vibration(t, a0, beta0, c.omega0, c.alpha_q, c.alpha_c)

    def backbone(self, a):
        """Eq. 39: omega(a) with this model's omega0, alpha_q, alpha_c; ``a`` amplitudes >= 0."""
        from .multiple_scales import backbone

        c = self.coefficients
        self._check_amplitude("a", a)
        return backbone(a, c.omega0, c.alpha_q, c.alpha_c)

    def _check_amplitude(self, name, a):
        """Amplitudes >= 0 inside the range of Eq. 39: omega(a) = omega0 + kappa a^2 > 0."""
        from .multiple_scales import _finite_array, kappa

        arr = _finite_array(name, a)
        if np.any(arr < 0):
            raise ValueError(f"{name} (the amplitude of Eq. 38) must be >= 0, got {a!r}")
        c = self.coefficients
        k = kappa(c.omega0, c.alpha_q, c.alpha_c)
        a_max = math.sqrt(c.omega0 / abs(k)) if k != 0 else math.inf
        if np.any(arr >= a_max):
            raise ValueError(f"{name} must be < {a_max:.6g} = sqrt(omega0 / |kappa|): there the correction "
                             f"kappa a^2 of the backbone Eq. 39 reaches omega0 itself (a frequency <= 0 or "
                             f"doubled), far outside the small-amplitude expansion; got {a!r}")

    def multiple_scales_response(self, a=None, printed=False, **options):
        """Eq. 46 (corrected, or as printed) of the method of multiple scales, over amplitudes ``a``
        (``options``: n); see :func:`deafm_rom.multiple_scales.frequency_response`. The continued
        periodic orbits are :meth:`frequency_response`."""
        from .multiple_scales import frequency_response

        c = self.coefficients
        return frequency_response(c.omega0, c.alpha_q, c.alpha_c, c.C_bar, c.F1, a=a,
                                  printed=printed, **options)

    def multiple_scales_branch(self, Omega_range, *, printed=False, n=400):
        """Eq. 46 as a :class:`deafm.periodic.results.Branch` over ``Omega_range``; see
        :func:`deafm_rom.periodic.multiple_scales_branch`."""
        from .periodic import multiple_scales_branch

        return multiple_scales_branch(self, Omega_range, printed=printed, n=n)

    #: the keys a sweep may set on the constructor (deafm.sweeps), with their types
    construction_keys = {"n_modes": int, "formulation": str}

    # -- periodic responses: the verbs of deafm.periodic.verbs.PeriodicVerbs on this system ------
    periodic_options = ("model",)
    #: the Galerkin tensors do not depend on these (deafm_rom.periodic.ROMSystem reuses them)
    continuation_parameters = ("Omega", "phi_ac", "phi_dc", "Z", "c")

    def periodic_system(self, params=None, *, model="full"):
        """The ROM as a system of :mod:`deafm.periodic.protocol` (``model`` "full" Eq. 27 or "cubic"
        Eq. 45) at ``params`` (default the ROM's; else a ROM of the same modes and formulation)."""
        from .periodic import ROMSystem

        rom = self if params is None or params == self.params else \
            ROM(params, self.n_modes, self.formulation, self.coefficients.n_quad)
        return ROMSystem(rom, model)

    @property
    def periodic_label(self) -> str:
        return f"ROM ({self.n_modes} mode(s), {self.formulation})"
