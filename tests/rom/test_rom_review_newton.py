"""Review: the Jacobians handed to BDF/Radau/LSODA are exact in the sense Newton needs.

One backward-Euler step G(y) = y - y_n - h F(t, y) = 0 solved by Newton with dG/dy = I - h J: with
the exact J the error falls quadratically, e_{k+1} ~ C e_k^2; with a Jacobian wrong by a relative
delta it falls only linearly, e_{k+1} ~ delta e_k. Step and state are chosen so that the problem is
far from linear (tip within 30 % of the sample, where f of Eq. 22 varies fast; h near a tenth of
a period), which makes the first iterates large enough to show the rate.
"""

import numpy as np
import pytest

from deafm import presets

from deafm_rom import ROM
from deafm_rom.equations import CubicModel, FullModel, OneModeFullModel
from deafm_rom.integrate import _ode


def _newton_errors(fun, jac, t, y_n, h, n_iter=8):
    """Newton updates relative to the size of each half of the state (W, then W')."""
    y = y_n.copy()
    n = y.size // 2
    hist = []
    for _ in range(n_iter):
        G = y - y_n - h * fun(t, y)
        dy = -np.linalg.solve(np.eye(y.size) - h * jac(t, y), G)
        y = y + dy
        hist.append(max(np.max(np.abs(dy[:n])) / np.max(np.abs(y[:n])),
                        np.max(np.abs(dy[n:])) / np.max(np.abs(y[n:]))))
        if hist[-1] < 1e-15:
            break
    return np.array(hist)


def _assert_quadratic(e):
    # pairs in the asymptotic range (e_k < 0.1) above the rounding floor 1e-14
    pairs = [(a, b) for a, b in zip(e[:-1], e[1:]) if a < 0.1 and b > 1e-14]
    assert len(pairs) >= 1, e
    # C = 10 in relative units: an exact Jacobian gives O(1) ratios; a linear rate ~ delta / e_k
    # would exceed it by orders of magnitude for e_k ~ 1e-4..1e-7
    assert all(b <= 10 * a * a for a, b in pairs), e
    assert e[-1] < 1e-13, e  # and it reaches rounding within n_iter


def _state(rom, frac_gap=0.3, velocity=5e-3):
    """Mode-1 state with the tip at frac_gap of Z from the sample (tip = p1 W)."""
    n = rom.n_modes
    W = np.zeros(n)
    W[0] = (1 - frac_gap) * rom.nd.Z / rom.p[0]
    if n > 1:
        W[1:] = 1e-6
    Wd = np.full(n, velocity / n)
    return np.concatenate([W, Wd])


@pytest.mark.parametrize("form", ["paper", "variational"])
@pytest.mark.parametrize("n_modes", [1, 3])
def test_backward_euler_newton_is_quadratic_full_model(form, n_modes):
    rom = ROM(presets.paper(phi_ac=20.0, Omega=5.0, c=0.1), n_modes=n_modes, formulation=form)
    fun, jac = _ode(OneModeFullModel(rom) if n_modes == 1 else FullModel(rom))
    # measured (one mode, paper): updates 1.4, 7.6e-3, 1.2e-7, 2e-16 -- e_{k+1}/e_k^2 = 2e-3
    e = _newton_errors(fun, jac, 0.37, _state(rom), 0.02)
    assert e[0] > 1e-3  # the step is nonlinear enough for the rate to be visible
    _assert_quadratic(e)


def test_backward_euler_newton_is_quadratic_cubic_model():
    rom = ROM(presets.paper(phi_ac=20.0, Omega=5.0, c=0.1))
    for keep in (False, True):
        fun, jac = _ode(CubicModel(rom.coefficients, rom.nd, keep, keep))
        # the cubic model's nonlinearity is weak at W ~ Z: a large amplitude (alpha_c W^2 / omega0^2
        # ~ 0.08) makes it show; measured updates 3.0, 3.0e-2, 3.3e-5, 4.0e-11 (ratios 0.04)
        y_n = np.array([1e-3, 0.05])
        e = _newton_errors(fun, jac, 0.37, y_n, 0.02)
        assert e[0] > 1e-3
        _assert_quadratic(e)


def test_a_perturbed_jacobian_fails_the_check():
    # the check above can be false: scale one Jacobian entry by 1 + 1e-3 and the rate turns linear
    rom = ROM(presets.paper(phi_ac=20.0, Omega=5.0, c=0.1))
    fun, jac = _ode(OneModeFullModel(rom))

    def bad_jac(t, y):
        J = jac(t, y)
        J[1, 0] *= 1 + 1e-3
        return J

    e = _newton_errors(fun, bad_jac, 0.37, _state(rom), 0.02)
    with pytest.raises(AssertionError):
        _assert_quadratic(e)


@pytest.mark.parametrize("preset, n_modes, Z", [
    ("ref42", 2, np.linspace(0.5e-9, 20e-9, 5)), ("paper", 1, np.array([1e-9, 60e-9])),
    ("paper", 3, np.array([1e-9, 60e-9])),
])
def test_static_curve_corrector_order_is_two(preset, n_modes, Z):
    """The arclength corrector on the ROM's own residual, Jacobian and dR/dZ (static.py): the
    observed order log(r_{k+2}/r_{k+1}) / log(r_{k+1}/r_k) of the corrector runs is 2.

    Only triples above the rounding floor count. The floor is 100x the largest final residual on
    the curve (the rounding level the corrector reaches there, 1.6e-16..4.7e-14 measured): a single
    run's own final residual is no floor, since a lucky run ends at 3e-18 after an iterate at
    4.4e-16 = 2 eps, whose "order" (1.05 with numpy 2.4 / scipy 1.17) measures rounding, not Newton.
    The verdict is a windowed median and a 95 % band, as the convergence tests elsewhere: measured
    medians 1.997-1.999, 5-95 % within 1.997-2.007 over 106-166 triples; an inexact dR/dZ or K_t
    gives order 1 (median near 1)."""
    rom = ROM(presets.get(preset), n_modes=n_modes)
    cur = rom.static_curve(Z)
    hists = [np.array(h) for h in cur.info["residual_history"]]
    floor = 100 * max(h[-1] for h in hists)
    orders = []
    for h in hists:
        for k in range(len(h) - 2):
            if h[k + 2] > floor and h[k + 1] < 0.1 * h[k]:
                orders.append(np.log(h[k + 2] / h[k + 1]) / np.log(h[k + 1] / h[k]))
    orders = np.array(orders)
    assert orders.size >= 50
    assert 1.95 < np.median(orders) < 2.05, np.median(orders)
    lo, hi = np.percentile(orders, [5, 95])
    assert 1.9 < lo and hi < 2.1, (lo, hi)


def test_static_dR_dZ_matches_finite_differences():
    # the continuation parameter derivative used by static_curve: -dR/df f'(w1) (f depends on Z - w1)
    rom = ROM(presets.ref42(), n_modes=3)
    W = np.array([-2e-6, 1e-7, -3e-8]) * 1e-3
    Z = 4e-9 / rom.params.L
    f, f1, _, _ = rom.lift(rom.tip(W), Z)
    exact = -rom.equations.restoring_tangents(W[:, None], rom.nd.V_DC, f)[1][:, 0] * f1
    h = 1e-6 * Z
    fd = (rom.static_residual(W, Z=Z + h)[0] - rom.static_residual(W, Z=Z - h)[0]) / (2 * h)
    # central difference: relative error ~ (h / gap)^2 ~ 1e-12 plus rounding ~1e-10 of |R|/h
    np.testing.assert_allclose(fd, exact, rtol=1e-6, atol=1e-9 * np.abs(exact).max())
