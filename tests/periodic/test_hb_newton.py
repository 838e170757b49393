"""Harmonic balance: exact Jacobians (against central differences), quadratic Newton, convergence in H."""

import numpy as np
import pytest

from deafm import presets
from deafm.periodic.examples import Oscillator
from deafm.periodic.fourier import real_basis
from deafm.periodic.hb import hb_residual, solve_hb, embed_static
from deafm_rom import ROM
from deafm_rom.periodic import ROMSystem


def _fd_jacobian(system, basis, nu, x, h):
    J = np.zeros((x.size, x.size))
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = h
        J[:, i] = (hb_residual(system, basis, nu, x + e, False)[0]
                   - hb_residual(system, basis, nu, x - e, False)[0]) / (2 * h)
    return J


@pytest.fixture(scope="module")
def rom2():
    return ROMSystem(ROM(presets.paper().replace(c=0.1, phi_ac=20.0, Omega=41.0), n_modes=2))


def test_jacobian_duffing_matches_differences():
    s = Oscillator(c=0.1, k=1.0, gamma=0.3, alpha=0.2, F=0.1, Omega=1.3)
    b = real_basis(4)
    x = np.random.default_rng(1).standard_normal(9) * 0.2
    for nu in (1, 2, 3):
        R, J, dO = hb_residual(s, b, nu, x)
        assert np.max(np.abs(J - _fd_jacobian(s, b, nu, x, 1e-6))) < 1e-8 * np.max(np.abs(J))
        h = 1e-6
        fd = (hb_residual(s.at(Omega=1.3 + h), b, nu, x, False)[0]
              - hb_residual(s.at(Omega=1.3 - h), b, nu, x, False)[0]) / (2 * h)
        assert np.max(np.abs(dO - fd)) < 1e-7 * np.max(np.abs(dO))


def test_jacobian_full_rom_matches_differences(rom2):
    b = real_basis(3)
    u0 = rom2.static_state()
    rng = np.random.default_rng(2)
    x = embed_static(u0, b) + 1e-4 * rng.standard_normal(b.E.shape[1] * 2) * np.abs(u0).max()
    R, J, dO = hb_residual(rom2, b, 1, x)
    Jfd = _fd_jacobian(rom2, b, 1, x, 1e-6 * np.abs(u0).max())
    assert np.max(np.abs(J - Jfd)) < 1e-6 * np.max(np.abs(J))


def _newton_errors(s, b, x_star, x, floor=1e-14):
    scale = np.max(np.abs(x_star))
    errs = []
    for _ in range(10):
        errs.append(np.max(np.abs(x - x_star)) / scale)
        if errs[-1] < floor:
            break
        R, J, _ = hb_residual(s, b, 1, x)
        x = x - np.linalg.solve(J, R)
    return np.array(errs)


def test_newton_is_quadratic_duffing():
    """Strongly nonlinear Duffing orbit: errors against the converged solution fall with observed
    order log(e_{k+1}/e_k) / log(e_k/e_{k-1}) about 2 and e_{k+1} / e_k^2 bounded."""
    s = Oscillator(c=0.05, k=1.0, gamma=0.5, F=0.2, Omega=1.4)
    b = real_basis(7)
    x0 = np.zeros(15)
    x0[1] = 0.3
    x_star, _ = solve_hb(s, b, 1, x0)
    x = x_star.copy()
    x[1] *= 1.6
    x[3] += 0.05
    e = _newton_errors(s, b, x_star, x)
    assert e[-1] < 1e-13 and e[0] > 0.1
    e = e[e > 1e-13]
    orders = np.log(e[2:] / e[1:-1]) / np.log(e[1:-1] / e[:-2])
    assert len(orders) >= 2 and orders[-1] > 1.8, (e, orders)
    assert np.all(e[1:] / e[:-1] ** 2 < 10.0), e


def test_newton_full_rom_converges_quadratically(rom2):
    b = real_basis(5)
    s = rom2.at(Omega=41.1)
    x_star, info = solve_hb(s, b, 1, embed_static(s.static_state(), b))
    x = x_star * (1.0 + 0.5 * np.random.default_rng(3).standard_normal(x_star.size))
    e = _newton_errors(s, b, x_star, x, floor=1e-12)  # rounding floor of the ROM about 3e-14
    assert e[0] > 0.1 and e[-1] < 1e-12 and len(e) <= 5
    # from 26 % the first step lands at ~1e-8 (C e0^2 with C ~ 0.2), the second at rounding
    assert e[1] < e[0] ** 2 and e[2] < 1e-12, e


def test_hb_converges_in_H_duffing_against_high_H():
    s = Oscillator(c=0.05, k=1.0, gamma=0.5, F=0.2, Omega=1.4)
    amps = []
    for H in (1, 3, 5, 21):
        b = real_basis(H)
        x0 = np.zeros(2 * H + 1)
        x0[1] = 0.3
        x, _ = solve_hb(s, b, 1, x0)
        amps.append(np.sqrt(x[1] ** 2 + x[2] ** 2))
    d = np.abs(np.array(amps[:-1]) - amps[-1])
    assert d[0] > 1e-7 and d[1] < 1e-4 * d[0] and d[2] < 1e-13  # spectral convergence in H
