"""The ROM's equations written once (deafm_rom.equations): exact tangents of the batched residual,
the time integrator's Jacobian built from them, and Newton on the residual converging quadratically.

States are chosen so that every term is active: the tip at 60 % of the gap (van der Waals) or 2 a0
inside the DMT onset, velocities and accelerations of order Omega and Omega^2 times the tip, a
base drive and an AC voltage on.
"""

import numpy as np
import pytest

from deafm import presets
from deafm_rom import ROM
from deafm_rom.equations import FullModel, OneModeFullModel
from deafm_rom.integrate import _Lift, _ode

T = np.array([0.37, 1.1])  # two samples, cos and sin of the drive both O(1)


def _model(law):
    if law == "vdw":
        rom = ROM(presets.paper(c=0.2, phi_ac=20.0, Omega=40.0, y_base=2e-11), n_modes=2)
        frac = 0.6
    else:  # "dmt", or "dmt_kv" with the Kelvin-Voigt rate force inside contact (a point load at the tip)
        rom = ROM(presets.tapping(phi_ac=20.0, force_law=law, eta_v=5.0 if law == "dmt_kv" else 0.0), n_modes=2)
        frac = (rom.nd.Z + 2.5 * rom.nd.a0) / rom.nd.Z  # 2 a0 inside the onset (|y_b| < a0 / 2)
    W = np.array([1.0, 0.3])
    W = W * frac * rom.nd.Z / (rom.p @ W)
    X = np.column_stack([W, 0.9 * W])
    Xd = np.column_stack([np.array([-0.8, 0.5]), np.array([0.6, -0.2])]) * 40.0 * rom.nd.Z / abs(rom.p[0])
    Xdd = np.column_stack([np.array([0.7, -0.4]), np.array([-0.3, 0.9])]) * 1600.0 * rom.nd.Z / abs(rom.p[0])
    # the step over which the residual changes: |W| far from contact, the indentation inside it
    size = np.abs(X) if law == "vdw" else np.full(X.shape, 2.0 * rom.nd.a0) / np.abs(rom.p)[:, None]
    return rom, FullModel(rom), X, Xd, Xdd, size


def _fd(fun, x, h):
    """Central differences of fun (columns (n, N) -> (n, N)) in each row of x: (N, n, n)."""
    n, N = x.shape
    J = np.zeros((N, n, n))
    for j in range(n):
        e = np.zeros_like(x)
        e[j] = h[j]
        J[:, :, j] = ((fun(x + e) - fun(x - e)) / (2.0 * h[j])).T
    return J


def _rel(A, B):
    return float(np.max(np.abs(A - B)) / np.max(np.abs(B)))


@pytest.mark.parametrize("law", ["vdw", "dmt", "dmt_kv"])
def test_tangents_against_central_differences(law):
    rom, eq, X, Xd, Xdd, size = _model(law)
    K, C, M = eq.tangents(X, Xd, Xdd, T)
    h = 6e-6 * size  # eps^(1/3) of the scale: truncation and round-off balanced
    errs = (_rel(_fd(lambda z: eq.residual(z, Xd, Xdd, T), X, h), K),
            # r is quadratic in W' and linear in W'': central differences are exact but for round-off
            _rel(_fd(lambda z: eq.residual(X, z, Xdd, T), Xd, 1e-2 * np.abs(Xd)), C),
            _rel(_fd(lambda z: eq.residual(X, Xd, z, T), Xdd, 1e-2 * np.abs(Xdd)), M))
    # measured (vdw / dmt / dmt_kv): K 6.4e-12 / 2.6e-9 / 2.6e-9, C 2.1e-11 / 7e-15 / 7.7e-15, M 1.1e-13
    # / 2.2e-13 / 2.2e-13 (truncation and round-off); a factor 2 or a sign wrong in any term of K, C or
    # M is O(1e-3) of the block at least
    assert max(errs) < (1e-10 if law == "vdw" else 1e-8), errs


@pytest.mark.parametrize("law", ["vdw", "dmt", "dmt_kv"])
def test_dr_dZ_and_dr_dOmega_against_central_differences(law):
    rom, eq, X, Xd, Xdd, _ = _model(law)
    prm = rom.params

    def richardson(r, x, dx):
        """(4 D(dx/2) - D(dx)) / 3 of the central difference D: truncation O(dx^4)."""
        d = [(r(x + s) - r(x - s)) / (2 * s) for s in (dx, dx / 2)]
        return (4 * d[1] - d[0]) / 3

    # steps of 1e-3 of the scale the law varies over (the gap, or a0 in contact): the residual is
    # 10^3..10^6 times its Z-derivative, so small steps drown in round-off
    dZ = 1e-3 * (rom.nd.a0 if law != "vdw" else rom.nd.Z) * prm.L
    fdZ = richardson(lambda z: FullModel(rom, prm.replace(Z=z).nondim).residual(X, Xd, Xdd, T), prm.Z, dZ)
    e_Z = _rel(fdZ * prm.L, eq.residual_dZ(X, Xd, Xdd, T))
    Om = prm.Omega  # at a fixed phase Omega t
    fdO = richardson(lambda o: FullModel(rom, prm.replace(Omega=o).nondim).residual(X, Xd, Xdd, T * Om / o), Om, 1e-3 * Om)
    e_O = _rel(fdO, eq.residual_Omega(X, Xd, Xdd, T))
    # measured (vdw / dmt): dZ 4.8e-9 / 7.9e-11, dOmega 1.4e-10 / 2.1e-10; a missing term is O(1e-3)
    assert e_Z < 2e-8 and e_O < 2e-8, (e_Z, e_O)


@pytest.mark.parametrize("n_modes", [1, 2])
def test_integrator_jacobian_with_its_lift_is_exact(n_modes):
    """The right-hand side and Jacobian simulate integrates (with the integrator's floored lift,
    floats per sample) against central differences of that right-hand side."""
    rom = ROM(presets.paper(c=0.2, phi_ac=20.0, Omega=40.0, y_base=2e-11), n_modes=n_modes)
    eq = OneModeFullModel(rom) if n_modes == 1 else FullModel(rom)
    eq.lift = _Lift(rom.nd, 1e-12)
    fun, jac = _ode(eq)
    W = np.array([1.0, 0.3])[:n_modes]
    W = W * 0.6 * rom.nd.Z / (rom.p @ W)
    y = np.concatenate([W, np.array([-0.8, 0.5])[:n_modes] * 40.0 * rom.nd.Z / abs(rom.p[0])])
    h = 6e-6 * np.abs(y)
    Jfd = np.column_stack([(fun(0.37, y + h[j] * e) - fun(0.37, y - h[j] * e)) / (2 * h[j])
                           for j, e in enumerate(np.eye(y.size))])
    # measured 1.2e-11 (1 mode) / 3.0e-11 (2 modes); a wrong block (e.g. C of one row) is O(1)
    assert _rel(Jfd, jac(0.37, y)) < 1.5e-10


@pytest.mark.parametrize("law", ["vdw", "dmt"])
def test_newton_on_the_residual_converges_quadratically(law):
    """One backward-Euler step of the residual form, G(W) = r(W, (W - W0)/h, (W - W0 - h V0)/h^2)
    = 0 with G' = K + C/h + M/h^2 from the tangents: the Newton corrections fall quadratically
    (observed order log(e_k+1 / e_k) / log(e_k / e_k-1) about 2 on the last triple above round-off,
    e in units of |W|) down to round-off; a Jacobian wrong by a relative delta gives order 1."""
    rom, eq, X, Xd, _, _ = _model(law)
    W0, V0 = X[:, :1], 0.1 * Xd[:, :1]
    h, t = 0.01, T[:1]
    W = W0 + h * V0
    errs = []
    for _ in range(10):
        Wd, Wdd = (W - W0) / h, (W - W0 - h * V0) / h**2
        G = eq.residual(W, Wd, Wdd, t)
        K, C, M = eq.tangents(W, Wd, Wdd, t)
        dW = -np.linalg.solve(K[0] + C[0] / h + M[0] / h**2, G[:, 0])
        W = W + dW[:, None]
        errs.append(float(np.max(np.abs(dW)) / np.max(np.abs(W))))
        if errs[-1] < 1e-15:
            break
    # measured (vdw) 0.27, 1.0e-3, 1.4e-8, 7e-17: order 2.0; (dmt) 0.31, 1.2e-3, 2.8e-5, 6.5e-9, 3e-16:
    # order 2.2 on the last triple (the first is pre-asymptotic: f'' ~ (a0 - g)^(-1/2) in contact)
    above = [e for e in errs if e > 1e-14]
    assert errs[0] > 1e-3 and len(above) >= 3, errs
    e0, e1, e2 = above[-3:]
    assert 1.8 < np.log(e2 / e1) / np.log(e1 / e0) < 3.0, errs
    assert errs[-1] < 1e-15, errs
