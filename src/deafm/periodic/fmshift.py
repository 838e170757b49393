"""FM-AFM frequency shift: the backbone with the tip force, against the first-order formula.

In frequency-modulation AFM the cantilever oscillates on its undamped, unforced first-mode orbit
(a self-excitation loop cancels the damping and keeps the amplitude fixed) and the observable is
the shift of its frequency as the sample approaches. Here, at each separation Z, the free periodic
orbit at tip amplitude A (half peak-to-peak) is computed about that Z's static state by harmonic
balance (:func:`.backbone.backbone_orbits`, c = 0, phi_ac = 0, y_base = 0 imposed) and compared
with the orbit of the same amplitude with the sample far away (no tip force: H = 0):
Delta omega(Z, A) = omega(Z, A) - omega_far(A).

First-order perturbation formula (the averaging result of F. J. Giessibl, "Forces and frequency
shifts in atomic-resolution dynamic-force microscopy", Phys. Rev. B 56, 16010 (1997), derived here
for our nondimensional single-mode oscillator). Take the tip deflection q = w(1) (Eq. 21, positive
towards the sample) as the coordinate of the first mode phi (scaled to phi(1) = 1). Its undamped,
unforced equation is

    m1 q'' + k1 (q - q_s) + N(q) = F(Z - q) - F(Z - q_s),

with k1 = omega0^2 m1 the modal stiffness referred to the tip, m1 the modal mass, N the
cantilever's own (stretching, voltage) nonlinearity and F(g) the tip force of
docs/reference.md#tip-sample-laws, positive towards the sample (Eq. 20: eta3 / g^2 for "vdw").
For a non-symmetric stiffness (the paper's follower-load formulation) the first-order eigenvalue
change of a tip stiffness k e e^T is k (psi.e)(e.phi) / (psi^T M phi) with psi the left mode, so
m1 = psi^T M phi / ((psi.e)(e.phi)) and k1 = omega0^2 m1 (:func:`tip_modal_stiffness`).
Put q = q0 + A cos(theta), theta = omega t, and balance the cos(theta) harmonic over one period
(Krylov-Bogoliubov averaging, N dropped):

    (k1 - m1 omega^2) A = (1/pi) I(A),    I(A) = int_0^{2 pi} F(Z - q0 - A cos theta) cos theta dtheta,

so omega^2 = omega0^2 - I / (pi m1 A) and, to first order in F,

    Delta omega / omega0 = -I(A) / (2 pi k1 A).                         (first_order_relative)

cos(theta) = 1 is the closest approach; an attractive force (F larger there) lowers the
frequency. q0 is the static tip deflection at Z (the orbit's mean to zeroth order). Two closed
forms check the factors:

* a linear law F = F0 + k_ts (g - g0) (k_ts = dF/dg) gives I = -pi k_ts A, hence
  Delta omega / omega0 = k_ts / (2 k1): the first-order term of the exact
  omega^2 = omega0^2 + k_ts / m1 (the tip stiffness adds to k1), omega/omega0 = sqrt(1 + k_ts/k1);
* van der Waals, F = eta3 / g^2: int cos / (g0 - A cos)^2 = 2 pi A / (g0^2 - A^2)^(3/2), so
  Delta omega / omega0 = -eta3 / (k1 (g0^2 - A^2)^(3/2)), g0 = Z - q0 (:func:`vdw_first_order_relative`).

Where and why it fails as the gap closes (the ``frequency-shift`` verification case measures it):

* second order in the force gradient: even for the linear law the first-order term misses
  -(k_ts / k1)^2 / 8, a relative error k_ts / (4 k1); over an orbit the gradient that matters is
  the one near the closest approach, reported as ``gradient_ratio`` = |F'(g_min)| / k1. Past the
  static snap-in (the fold of Delta(Z), Fig. 12) neither the static state nor the orbit exists;
* the mean deflection: the orbit's mean moves from q0 by about (<F> - F(q0)) / k1 towards the
  sample (``mean_shift``), which the formula ignores, and the steep law amplifies it through the
  closest gap Z - q_mean - A;
* harmonics and higher modes: near contact the force acts as an impulse at the closest approach;
  the orbit is no longer a cosine and the impulse loads the second mode (k2 ~ 39 k1 for a
  clamped-free beam), which the single-mode formula has not;
* the cantilever's own nonlinearity N: the formula uses the linear k1, omega0, while both orbits
  are those of the nonlinear beam at amplitude A. At large gaps this leaves a relative error that
  does not fall with the gap, of order (A / L)^2 times the beam's nonlinear coefficients;
* with "dmt" the repulsive gradient (3/2) kappa (a0 - g)^(1/2) inside a0 is orders of magnitude
  above k1: in contact the formula is qualitative only (the HB orbit is then also non-smooth).

Where the orbit itself is lost: the tip's potential k1 q^2 / 2 + U(Z - q) has a barrier (a
separatrix) where the attraction F(Z - q) reaches the restoring force k1 (q - q_s); orbits whose
closest approach nears it slow down without bound and the harmonic balance stops converging
(SolverError; ``on_failure="stop"`` keeps the Z values done). With k1 A below the largest
attraction (H R / (6 a0^2) at the contact distance) the orbit cannot reach contact at all --
the stability condition k A > max(-F_ts) of F. J. Giessibl, Rev. Mod. Phys. 75, 949 (2003). At
presets.paper() k1 A = 4.5 nN at A = 10 nm against 18 nN, so under "dmt" too the free orbits end
in the attractive regime; orbits that enclose both wells and tap the repulsive wall are not
reached by the amplitude continuation about the static state used here.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg as sla
from scipy.integrate import IntegrationWarning, quad

from deafm.errors import SolverError
from deafm.laws import VanDerWaals
from deafm.params import Params
from deafm.threads import single_threaded_call

from .backbone import backbone_orbits
from .fmresult import FrequencyShift
from .protocol import dense

__all__ = ["frequency_shift", "first_order_relative", "vdw_first_order_relative", "tip_modal_stiffness",
           "fm_params", "far_params", "ON_FAILURE"]

ON_FAILURE = ("raise", "stop")


def _lengths(name, value):
    try:
        a = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or a 1-D array of numbers (metres), got {value!r}") from None
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise ValueError(f"{name} must be finite and > 0 (metres), a number or a non-empty 1-D array, "
                         f"got {value!r}")
    if np.unique(a).size != a.size:
        raise ValueError(f"{name} must hold distinct values, got {value!r}")
    return a


def fm_params(params: Params, Z: float) -> Params:
    """The FM-AFM state at separation Z (m): undamped and unforced (c = 0, phi_ac = 0, y_base = 0)."""
    return params.replace(Z=float(Z), c=0.0, phi_ac=0.0, y_base=0.0)


def far_params(params: Params, Z: float) -> Params:
    """The same cantilever with the sample far away: no tip force (H = 0, and the "vdw" law so no
    DMT repulsion either), undamped and unforced."""
    return fm_params(params, Z).replace(H=0.0, force_law="vdw")


def tip_modal_stiffness(system):
    """(k1, omega0, m1) of the lowest linear mode about ``system``'s static state, referred to the
    tip (module docstring): m1 = psi^T M phi / ((psi.e)(e.phi)), k1 = omega0^2 m1, nondimensional."""
    n = system.n
    u = system.static_state()
    K, _, M = (dense(X) for X in system.tangents(u, np.zeros(n), np.zeros(n), 0.0))
    lam, VL, VR = sla.eig(K, M, left=True, right=True)
    ok = np.isfinite(lam) & (lam.real > 0) & (np.abs(lam.imag) <= 1e-8 * np.abs(lam))
    if not ok.any():
        raise SolverError("no real positive linear eigenvalue about the far static state (diverged or flutter)")
    i = np.nonzero(ok)[0][np.argmin(lam.real[ok])]
    phi, psi = VR[:, i].real, VL[:, i].real
    e = np.array([system.tip_value(v) for v in np.eye(n)])
    den = (psi @ e) * (e @ phi)
    if den == 0:
        raise SolverError("the lowest linear mode has no tip motion")
    m1 = float(psi @ M @ phi / den)
    w0 = float(np.sqrt(lam[i].real))
    return w0 * w0 * m1, w0, m1


def vdw_first_order_relative(eta3, g0, A, k1):
    """Delta omega / omega0 = -eta3 / (k1 (g0^2 - A^2)^(3/2)) for F = eta3 / g^2 (module docstring);
    g0 = Z - q0 and A nondimensional, g0 > A (the orbit stays out of contact)."""
    g0, A = np.asarray(g0, dtype=float), np.asarray(A, dtype=float)
    if np.any(~(g0 > A)) or np.any(~(A > 0)):
        raise ValueError(f"need g0 > A > 0 (the orbit may not reach the sample under 'vdw'), got "
                         f"g0 = {g0!r}, A = {A!r}")
    return -eta3 / (k1 * (g0 * g0 - A * A) ** 1.5)


def first_order_relative(force, g0, A, k1, kink=None):
    """-I(A) / (2 pi k1 A) of the module docstring by adaptive quadrature, for a tip force
    ``force(g)`` (nondimensional, positive towards the sample) about the mean gap g0 = Z - q0;
    ``kink`` a gap where the law is not smooth (a0 of "dmt"), given to the quadrature as a break.
    The integrand is (F(g0 - A cos) - F(g0)) cos over [0, pi], doubled (the same integral; the
    constant taken out avoids the cancellation of a nearly constant force)."""
    g0, A = float(g0), float(A)
    if not (np.isfinite(g0) and np.isfinite(A) and A > 0):
        raise ValueError(f"need finite g0 and A > 0, got g0 = {g0!r}, A = {A!r}")
    F0 = float(force(g0))
    pts = None
    if kink is not None and abs((g0 - kink) / A) < 1.0:
        pts = [float(np.arccos((g0 - kink) / A))]
    with warnings.catch_warnings():
        warnings.simplefilter("error", IntegrationWarning)
        try:
            val, err = quad(lambda th: (float(force(g0 - A * np.cos(th))) - F0) * np.cos(th), 0.0, np.pi,
                            epsabs=0.0, epsrel=1e-11, limit=400, points=pts)
        except IntegrationWarning as exc:
            raise SolverError(f"first-order formula: the quadrature did not converge at g0 = {g0!r}, "
                              f"A = {A!r}: {exc}") from None
    return -2.0 * val / (2.0 * np.pi * k1 * A)


def _orbit_extremes(X, n=512):
    """(mean, max) of the tip series tip(th) = Re sum X_k exp(i k th) (metres)."""
    th = 2.0 * np.pi * np.arange(n) / n
    k = np.arange(X.size)
    tip = np.real(np.exp(1j * np.outer(th, k)) @ X)
    return float(X[0].real), float(np.max(tip))


@single_threaded_call  # small dense LU/eig: BLAS threads cost 5-50x here (deafm.threads)
def frequency_shift(build, params: Params, Z, amplitude, *, harmonics=5, n_samples=None, on_failure="raise",
                    force=None, model=""):
    """The FM-AFM frequency shift on the grid Z (m) x amplitude (m); returns a FrequencyShift.

    ``build(params)`` returns a periodic-protocol system (:mod:`.protocol`) for those parameters;
    it is called with :func:`fm_params` at each Z and once with :func:`far_params`.
    ``harmonics``/``n_samples`` of the balance. ``on_failure``: "raise" (a SolverError naming the
    Z) or "stop": keep the Z values already done (computed from far to near) and record why in
    ``info["stopped"]`` -- the free orbit ceases to exist near the sample (snap-in, or contact
    under "vdw"). ``force(g, k)`` overrides the law used by the formula (default
    the law ``nd.law.force`` of the parameters; the k = 1 derivative gives gradient_ratio).
    """
    if not isinstance(params, Params):
        raise ValueError(f"params must be a deafm.params.Params, got {type(params).__name__}")
    Zs = _lengths("Z", Z)
    As = _lengths("amplitude", amplitude)
    if on_failure not in ON_FAILURE:
        raise ValueError(f"on_failure must be one of {ON_FAILURE}, got {on_failure!r}")
    if isinstance(harmonics, bool) or not isinstance(harmonics, (int, np.integer)) or harmonics < 1:
        raise ValueError(f"harmonics must be an integer >= 1 (the free orbit needs its first harmonic), "
                         f"got {harmonics!r}")
    if force is not None and not callable(force):
        raise ValueError(f"force must be None or a callable force(g, k), got {force!r}")
    L = params.L
    far = build(far_params(params, Zs.max() + 2.0 * As.max()))
    k1, omega0, _ = tip_modal_stiffness(far)
    omega_far, far_orbits = backbone_orbits(far, As / L, harmonics=harmonics, n_samples=n_samples)
    far_q0 = far.tip_value(far.static_state()) * L
    far_mean = np.array([_orbit_extremes(o["harmonics"])[0] for o in far_orbits]) - far_q0
    rows, stopped = [], ""
    for z in np.sort(Zs)[::-1]:
        p = fm_params(params, z)
        nd = p.nondim
        law = force if force is not None else nd.law.force
        try:
            s = build(p)
            q0 = s.tip_value(s.static_state())
            om, orbits = backbone_orbits(s, As / L, harmonics=harmonics, n_samples=n_samples)
            if force is None and isinstance(nd.law, VanDerWaals):  # its closed form
                fo = vdw_first_order_relative(nd.eta3, nd.Z - q0, As / L, k1)
            else:
                kink = nd.law.kinks[0] if (force is None and nd.law.kinks) else None
                fo = np.array([first_order_relative(lambda g: law(g, 0), nd.Z - q0, a, k1, kink) for a in As / L])
        except (SolverError, ValueError, np.linalg.LinAlgError) as exc:
            msg = f"no free orbit (or static state) at Z = {float(z)!r} m, amplitudes {As.tolist()!r} m: {exc}"
            if on_failure == "raise" or not rows:
                raise SolverError(msg, Z=float(z), cause=type(exc).__name__) from exc
            stopped = msg
            break
        ext = [_orbit_extremes(o["harmonics"]) for o in orbits]
        mean = np.array([m for m, _ in ext])
        gmin = z - np.array([t for _, t in ext])
        grad = np.array([abs(float(law(g / L, 1))) for g in gmin]) / k1
        rows.append((z, q0 * L, om, fo, mean - q0 * L - far_mean, gmin, grad))
    rows.reverse()  # ascending Z
    Zo = np.array([r[0] for r in rows])
    om = np.array([r[2] for r in rows])
    fo = np.array([r[3] for r in rows])
    d = om - omega_far[None, :]
    rel = d / omega_far[None, :]
    if np.any(rel == 0):
        raise SolverError("the frequency shift is exactly 0 at some grid point (no tip force?): the formula's "
                          "relative error is undefined there")
    info = {"model": model, "harmonics": int(harmonics), "force_law": params.force_law,
            "rho_kg_m3": float(params.rho)}
    if stopped:
        info["stopped"] = stopped
    return FrequencyShift(
        Z=Zo, amplitude=As, omega=om, omega_far=omega_far, delta_omega=d, relative=rel,
        delta_f_hz=params.to_hz(d), first_order_relative=fo,
        first_order_delta_f_hz=params.to_hz(fo * omega_far[None, :]), formula_error=fo / rel - 1.0,
        q0=np.array([r[1] for r in rows]), mean_shift=np.array([r[4] for r in rows]),
        min_gap=np.array([r[5] for r in rows]), gradient_ratio=np.array([r[6] for r in rows]),
        k1=k1, k1_n_per_m=float(params.stiffness_to_si(k1)), omega0=omega0, info=info)
