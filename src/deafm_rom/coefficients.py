"""Galerkin coefficients of the extended-Galerkin ROM (Eq. 21-28) and the Taylor groups (Eq. 30-45).

The deflection is w(x, t) = sum_n phi_n(x) W_n(t) + f(t) g(x) (Eq. 21, 26), f of Eq. 22, g of
Eq. 23, and the equation for mode m is the projection on phi_m (Eq. 27 for one mode):

    W_m'' + c W_m' + Y1_m (f'' + c f') + Y2_mn W_n + Y3_m f + Y4_m f^3 + (Y5 + Y6)_mn f^2 W_n
        + (Y7 + Y8)_mnk f W_n W_k + Y9_mnkl W_n W_k W_l + V (Y10_mn W_n + Y11_m f) = 0   (sum over n, k, l)

The tensors are built from the weak form of each formulation directly (docs/reference.md#weak-forms):

* ``"paper"`` -- the strong-form projection of Eq. 28 as printed (int phi_m x [Eq. 19]),
  e.g. Y9_mnkl = -beta1 int phi_m phi_n' phi_k' phi_l'' and Y10_mn = beta2 int phi_m phi_n''.
* ``"variational"`` -- the weak form of Hamilton's principle,
  eta int w'' v'' + (beta1/3) int w'^3 v' - beta2 V int w' v' - eta3 v(1)/(Z - w(1))^2, so e.g.
  Y9_mnkl = (beta1/3) int phi_m' phi_n' phi_k' phi_l', Y10_mn = -beta2 int phi_m' phi_n'.
  Only the sums Y5 + Y6 and Y7 + Y8 are defined by that weak form; they are stored in Y5 and Y7,
  with Y6 = Y8 = 0.

Integration by parts shows that the two differ only by the end terms -(beta1/3) phi_m(1) w'(1)^3 and
+beta2 V phi_m(1) w'(1), and because g'(1) = 0 only Y9 and Y10 change. The tests check that
independently of this module.

All integrals use one fixed Gauss-Legendre rule (no adaptive quadrature): every integrand is a
product of at most four modes and polynomials of degree <= 5, and the default number of points
(``default_n_quad``) resolves them to round-off (checked in the tests by doubling it).

For one mode the scalars of Eq. 31-45 follow: A, B (Eq. 31), M, C, K, Knq, Knc, Gamma, K1 (Eq. 33),
omega0, alpha_q, alpha_c (Eq. 37) and F1, F2, F3 (Eq. 44-45). With several modes they are reported
for the first mode alone (the single-mode truncation), since the paper defines them for one mode.
The constant terms the paper drops (erratum 3: Y3 A + Y4 A^3, and K1 = A V Y11 in Eq. 36) are
reported as ``K0_vdw`` and ``K1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from deafm import validate
from deafm.model import lift_f
from deafm.params import Params
from deafm.shapes import Modes, gauss_legendre, lifting_function

__all__ = ["Coefficients", "build_coefficients", "default_n_quad", "FORMULATIONS"]

FORMULATIONS = ("paper", "variational")


def default_n_quad(n_modes: int) -> int:
    """Gauss-Legendre points for ``n_modes``: the highest integrand frequency is about 4 beta_n."""
    return max(64, 24 * int(n_modes) + 40)


@dataclass(frozen=True)
class Coefficients:
    """Galerkin tensors (Eq. 28) and the single-mode groups of Eq. 31-45.

    Tensors: ``Y1[m]``, ``Y2[m, n]``, ``Y3[m]``, ``Y4[m]``, ``Y5[m, n]``, ``Y6[m, n]``,
    ``Y7[m, n, k]``, ``Y8[m, n, k]``, ``Y9[m, n, k, l]``, ``Y10[m, n]``, ``Y11[m]``.
    ``Y`` is a dict ``{"Y1": ..., "Y11": ...}``: floats for one mode, the tensors otherwise.
    ``phi_tip[n]`` = phi_n(1), ``dphi_tip[n]`` = phi_n'(1).
    Symmetrised forms used by the dynamics: ``Y56 = Y5 + Y6``, ``Y78s`` (Y7 + Y8 symmetrised in
    its last two indices) and ``Y9s`` (symmetrised in its last three).

    ``omega0_squared`` = (K + Gamma)/M (Eq. 37) is always reported. ``omega0`` is its square root and
    exists only when it is positive: otherwise the linearisation about W = 0 is unstable and
    reading ``omega0`` raises ValueError (``info['note']`` says why; ``summary()`` gives None).
    """

    formulation: str
    n_modes: int
    n_quad: int
    phi_tip: np.ndarray
    dphi_tip: np.ndarray
    Y1: np.ndarray
    Y2: np.ndarray
    Y3: np.ndarray
    Y4: np.ndarray
    Y5: np.ndarray
    Y6: np.ndarray
    Y7: np.ndarray
    Y8: np.ndarray
    Y9: np.ndarray
    Y10: np.ndarray
    Y11: np.ndarray
    Y56: np.ndarray
    Y78s: np.ndarray
    Y9s: np.ndarray
    # Eq. 31, 33, 37, 44-45 (first mode)
    A: float
    B: float
    M: float
    C: float
    K: float
    Knq: float
    Knc: float
    Gamma: float
    K1: float
    K0_vdw: float
    omega0_squared: float
    alpha_q: float
    alpha_c: float
    C_bar: float
    F1: float
    F2: float
    F3: float
    F1_bar: float
    F2_bar: float
    F3_bar: float
    info: dict = field(default_factory=dict, compare=False)

    @property
    def Y(self) -> dict:
        """Y1..Y11 of Eq. 28 by name: floats for one mode, the tensors otherwise."""
        names = [f"Y{i}" for i in range(1, 12)]
        if self.n_modes == 1:
            return {k: float(np.ravel(getattr(self, k))[0]) for k in names}
        return {k: getattr(self, k) for k in names}

    @property
    def omega0_defined(self) -> bool:
        """True when (K + Gamma)/M > 0, i.e. W = 0 is a centre of Eq. 37 and omega0 exists."""
        return self.omega0_squared > 0

    @property
    def omega0(self) -> float:
        """Linear circular frequency sqrt((K + Gamma)/M) of Eq. 37 (nondimensional).

        Raises ValueError when (K + Gamma)/M <= 0 (``info['note']`` gives the value and the cause).
        """
        if not self.omega0_squared > 0:
            raise ValueError(self.info["note"])
        return math.sqrt(self.omega0_squared)

    def summary(self) -> dict:
        """Plain dict of the single-mode groups of Eq. 31-45 (for JSON/CLI output).

        ``omega0`` is None when the linearisation about W = 0 is unstable; ``omega0_squared`` is
        always given, and ``note`` (only then) explains it.
        """
        keys = ("A", "B", "M", "C", "K", "Knq", "Knc", "Gamma", "K1", "K0_vdw", "omega0_squared",
                "alpha_q", "alpha_c", "C_bar", "F1", "F2", "F3", "F1_bar", "F2_bar", "F3_bar")
        out = {k: float(getattr(self, k)) for k in keys}
        out["omega0"] = self.omega0 if self.omega0_defined else None
        if not self.omega0_defined:
            out["note"] = self.info["note"]
        return out


def _unstable_note(omega0_sq, K, Gamma, M, params, G1) -> str:
    """Why omega0 is undefined: the value of (K + Gamma)/M and the likely cause.

    ``G1`` = Y10 + B Y11, so Gamma = V_DC G1 (Eq. 33) and K + Gamma vanishes at the single-mode
    divergence voltage V_cr = -K / G1 (K does not depend on the voltage)."""
    head = (f"omega0^2 = (K + Gamma)/M = {omega0_sq:.6g} <= 0 (K = {K:.6g}, Gamma = {Gamma:.6g}, "
            f"M = {M:.6g}): the linearisation of Eq. 37 about W = 0 is unstable, so omega0 and the "
            "multiple-scales results (Eq. 38, 39, 46) are undefined")
    if not M > 0:
        cause = "the modal mass M = 1 + B Y1 is not positive (tip force too large for Eq. 30)"
    elif K > 0 and Gamma < 0:
        V_cr = -K / G1
        phi_cr = params.d * math.sqrt(V_cr * params.mu / params.eps)  # Eq. 40 inverted
        cause = ("the compressive voltage term Gamma = V_DC (Y10 + B Y11) outweighs the stiffness K: "
                 f"phi_dc = {params.phi_dc:.6g} V is beyond this model's divergence voltage "
                 f"phi_cr = {phi_cr:.6g} V (V_cr = -K/(Y10 + B Y11) = {V_cr:.6g})")
    elif not K > 0:
        cause = ("the stiffness K (with the van der Waals terms B Y3 + ...) is not positive: the tip "
                 f"force gradient exceeds the beam stiffness (the separation Z = {params.Z:.6g} m is below "
                 "the jump-to-contact distance)")
    else:
        cause = "K + Gamma <= 0"
    return f"{head}; likely cause: {cause}"


@lru_cache(maxsize=32)
def _rule(n_quad: int):
    """Cached Gauss-Legendre rule on [0, 1] (numpy's leggauss costs an eigensolve per call)."""
    x, w = gauss_legendre(n_quad)
    x.flags.writeable = False
    w.flags.writeable = False
    return x, w


@lru_cache(maxsize=32)
def cached_modes(n_modes: int) -> Modes:
    """A shared :class:`Modes` instance per mode count (its construction needs a quadrature)."""
    return Modes(n_modes)


def _sym2(T):
    return 0.5 * (T + T.transpose(0, 2, 1))


def _sym3(T):
    perms = [(0, 1, 2, 3), (0, 1, 3, 2), (0, 2, 1, 3), (0, 2, 3, 1), (0, 3, 1, 2), (0, 3, 2, 1)]
    return sum(T.transpose(p) for p in perms) / 6.0


def _paper_tensors(P, G, wq, nd):
    """Strong-form projection, Eq. 28: int phi_m x (terms of Eq. 19 after Eq. 21)."""
    eta, b1, b2 = nd.eta, nd.beta1, nd.beta2
    P0w = P[0] * wq
    return dict(
        Y2=eta * P0w @ P[4].T,
        Y3=eta * P0w @ G[4],
        Y4=-b1 * P0w @ (G[1] ** 2 * G[2]),
        Y5=-2.0 * b1 * (P0w * G[1] * G[2]) @ P[1].T,
        Y6=-b1 * (P0w * G[1] ** 2) @ P[2].T,
        Y7=-b1 * np.einsum("mq,nq,kq->mnk", P0w * G[2], P[1], P[1]),
        Y8=-2.0 * b1 * np.einsum("mq,nq,kq->mnk", P0w * G[1], P[1], P[2]),
        Y9=-b1 * np.einsum("mq,nq,kq,lq->mnkl", P0w, P[1], P[1], P[2], optimize=True),
        Y10=b2 * P0w @ P[2].T,
        Y11=b2 * P0w @ G[2],
    )


def _variational_tensors(P, G, wq, nd, phi_tip):
    """Weak form of Hamilton's principle (docs/reference.md#variational): eta int w''v'' + beta1/3 int w'^3 v' - beta2 V int w'v'."""
    eta, b1, b2 = nd.eta, nd.beta1, nd.beta2
    P1w = P[1] * wq
    n = P.shape[1]
    # eta int w'' v'' with w = f g: eta int g'' phi_m'' ; the tip load -eta3 v(1)/(Z-w1)^2 = eta f v(1)
    return dict(
        Y2=eta * (P[2] * wq) @ P[2].T,
        Y3=eta * ((P[2] * wq) @ G[2] + phi_tip),
        Y4=(b1 / 3.0) * P1w @ G[1] ** 3,
        Y5=b1 * (P1w * G[1] ** 2) @ P[1].T,
        Y6=np.zeros((n, n)),
        Y7=b1 * np.einsum("mq,nq,kq->mnk", P1w * G[1], P[1], P[1]),
        Y8=np.zeros((n, n, n)),
        Y9=(b1 / 3.0) * np.einsum("mq,nq,kq,lq->mnkl", P1w, P[1], P[1], P[1], optimize=True),
        Y10=-b2 * P1w @ P[1].T,
        Y11=-b2 * P1w @ G[1],
    )


def build_coefficients(params: Params, n_modes: int = 1, formulation: str = "paper",
                       n_quad: int | None = None, modes: Modes | None = None) -> Coefficients:
    """Assemble the Galerkin tensors of Eq. 28 and the groups of Eq. 31-45 for ``params``.

    Arguments are validated by :class:`deafm_rom.rom.ROM`; this function also checks them.
    """
    validate.one_of("formulation", formulation, FORMULATIONS)
    n_modes = validate.integer_at_least("n_modes", n_modes, 1)
    n_quad = validate.integer_at_least("n_quad", default_n_quad(n_modes) if n_quad is None else n_quad, 16)

    nd = params.nondim
    modes = modes if modes is not None else cached_modes(n_modes)
    x, wq = _rule(n_quad)
    P = np.stack([modes(x, k) for k in range(5)])  # (5, n, q)
    G = [lifting_function(x, k) for k in range(5)]
    phi_tip, dphi_tip = modes.tip(0), modes.tip(1)

    Y1 = (P[0] * wq) @ G[0]
    if formulation == "paper":
        T = _paper_tensors(P, G, wq, nd)
    else:
        T = _variational_tensors(P, G, wq, nd, phi_tip)

    Y56 = T["Y5"] + T["Y6"]
    Y78s = _sym2(T["Y7"] + T["Y8"])
    Y9s = _sym3(T["Y9"])

    # Eq. 31 (first mode), Eq. 33, Eq. 37, Eq. 44-45
    eta, eta3, Z, V = nd.eta, nd.eta3, nd.Z, nd.V_DC
    p1 = phi_tip[0]
    y = {k: float(np.ravel(v)[0]) for k, v in T.items()}
    y1 = float(Y1[0])
    # f and df/dW1 at W = 0 (gap Z, outside contact under "dmt": a0 < Z): -eta3/(eta Z^2), -2 eta3 p1/(eta Z^3)
    A = float(lift_f(nd, 0.0, 0))
    B = float(lift_f(nd, 0.0, 1)) * p1
    y56, y78 = y["Y5"] + y["Y6"], y["Y7"] + y["Y8"]
    M = 1.0 + B * y1
    C = nd.c * (1.0 + B * y1)
    K = y["Y2"] + B * y["Y3"] + 3.0 * A**2 * B * y["Y4"] + A**2 * y56
    Knq = 3.0 * A * B**2 * y["Y4"] + 2.0 * A * B * y56 + A * y78
    Knc = B**3 * y["Y4"] + B**2 * y56 + B * y78 + y["Y9"]
    Gamma = V * y["Y10"] + B * V * y["Y11"]
    K1 = A * V * y["Y11"]
    K0_vdw = y["Y3"] * A + y["Y4"] * A**3
    omega0_sq = (K + Gamma) / M
    info = {"omega0_squared": float(omega0_sq)}
    if not omega0_sq > 0:
        # reported, not hidden: Coefficients.omega0 raises with this note
        info["note"] = _unstable_note(omega0_sq, K, Gamma, M, params, y["Y10"] + B * y["Y11"])
    VdVa = (params.eps / params.mu) / params.d**2 * params.phi_dc * params.phi_ac  # V_DC V_AC
    F1b = -2.0 * VdVa * y["Y11"] * A + 0.0  # + 0.0: no negative zero when phi_ac = 0
    F2b = -2.0 * VdVa * y["Y10"] + 0.0
    F3b = -2.0 * VdVa * y["Y11"] * B + 0.0

    return Coefficients(
        formulation=formulation, n_modes=n_modes, n_quad=n_quad,
        phi_tip=phi_tip, dphi_tip=dphi_tip, Y1=Y1, Y56=Y56, Y78s=Y78s, Y9s=Y9s, **T,
        A=A, B=B, M=M, C=C, K=K, Knq=Knq, Knc=Knc, Gamma=Gamma, K1=K1, K0_vdw=K0_vdw,
        omega0_squared=float(omega0_sq), alpha_q=Knq / M, alpha_c=Knc / M, C_bar=C / M,
        F1=F1b / M, F2=F2b / M, F3=F3b / M, F1_bar=F1b, F2_bar=F2b, F3_bar=F3b,
        info=info,
    )
