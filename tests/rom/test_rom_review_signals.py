"""Review: the signal tools on ROM output, against the exact period and energy of the cubic model.

Eq. 37 with C = 0 is conservative: E = W'^2/2 + U(W), U = omega0^2 W^2/2 + alpha_q W^3/3 + alpha_c W^4/4.
From W(0) = a0, W'(0) = 0 the exact period is T = 2 int_b^a0 dW / sqrt(2 (E - U(W))) (b the other
turning point) and every upward crossing of W = 0 has W' = sqrt(2 E). Both are computed here by
quadrature, independently of the integrator, of multiple scales and of the signal tools.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from deafm import presets

from deafm_rom import ROM
from deafm.shapes import gauss_legendre
from deafm.signals import (dominant_frequency, fit_sinusoids, poincare_crossing, poincare_stroboscopic, spectral_peaks,
                               zero_crossing_frequency)

A0 = 1e-4


@pytest.fixture(scope="module")
def cubic_free():
    rom = ROM(presets.paper())
    c = rom.coefficients
    w2, aq, ac = c.omega0**2, c.alpha_q, c.alpha_c

    def U(W):
        return 0.5 * w2 * W**2 + aq * W**3 / 3 + ac * W**4 / 4

    E = U(A0)
    b = brentq(lambda W: U(W) - E, -2 * A0, -0.5 * A0, xtol=1e-22, rtol=1e-15)
    m, h = 0.5 * (A0 + b), 0.5 * (A0 - b)
    # W = m + h sin(theta) removes the endpoint singularities: the integrand is smooth and periodic
    # in theta, so 200 Gauss points give the period to rounding
    th, wq = gauss_legendre(200, -np.pi / 2, np.pi / 2)
    T = 2 * np.sum(wq * h * np.cos(th) / np.sqrt(2 * (E - U(m + h * np.sin(th)))))
    # LSODA at rtol 1e-12: global error over 65 periods ~1e-10 of a0 (far below the checks below)
    tr = rom.simulate(10.0, W0=A0, model="cubic", t_eval=4001, method="LSODA", rtol=1e-12, atol=1e-18)
    return rom, tr, T, E


def test_fft_frequency_of_rom_output_is_the_exact_period(cubic_free):
    rom, tr, T, _ = cubic_free
    om = 2 * np.pi / T
    # sub-bin peak (bin = 0.63, 65 periods): measured 4e-9 relative; 1e-6 is 1e-4 of a bin
    assert abs(dominant_frequency(tr.t, tr.W) / om - 1) < 1e-6
    # spline zero crossings: measured 8e-12
    assert abs(zero_crossing_frequency(tr.t, tr.W) / om - 1) < 1e-9
    # Eq. 39 is within its O(eps^2) error of it (measured 5e-8), and the linear omega0 is not
    assert abs(rom.backbone(A0) / om - 1) < 1e-6 < abs(rom.coefficients.omega0 / om - 1)
    # the next line is the third harmonic of the cubic term, amplitude alpha_c a0^3 / (32 omega0^2)
    # (Lindstedt; the 2 omega line of alpha_q, ~4e-10 of a0, is far weaker)
    w, amp = spectral_peaks(tr.t, tr.W, n=2, min_rel_amplitude=1e-6)
    c = rom.coefficients
    # a line 4e4 times weaker than the fundamental: the fundamental's Hann sidelobe 130 bins away
    # (~5e-7 of it, 2 % of this line) biases its windowed peak by ~1 % of a bin = 6e-5 relative
    assert w[1] == pytest.approx(3 * w[0], rel=2e-4)
    # the joint least-squares fit removes the mutual leakage (the signal is a sum of sinusoids
    # up to harmonics 1e-9 of a0 and smaller)
    wf, af, _, _ = fit_sinusoids(tr.t, tr.W, w)
    assert wf[1] == pytest.approx(3 * wf[0], rel=1e-7)
    # amplitude ratio: Lindstedt leading order, relative corrections O(eps) = 8e-4 (measured 5.7e-4)
    assert af[1] / af[0] == pytest.approx(abs(c.alpha_c) * A0**2 / (32 * c.omega0**2), rel=1e-2)


def test_crossing_section_of_rom_output_conserves_energy(cubic_free):
    _, tr, T, E = cubic_free
    tc, vc = poincare_crossing(tr.t, tr.W, tr.Wdot, level=0.0, direction=+1)
    assert tc.size == 65  # 10 / T = 65.4 periods
    # Hermite roots: intervals equal the exact period to 1e-9 (measured 7e-12)
    np.testing.assert_allclose(np.diff(tc), T, rtol=1e-9)
    # spline velocity at the crossings, error O((omega h)^4) with omega h = 0.1: measured 3e-7
    np.testing.assert_allclose(vc, np.sqrt(2 * E), rtol=2e-6)


def test_stroboscopic_section_of_a_free_run_at_its_own_period_is_one_point(cubic_free):
    _, tr, T, _ = cubic_free
    tk, yk, vk = poincare_stroboscopic(tr.t, tr.W, tr.Wdot, T)
    assert tk.size == 66  # t = k T, k = 0..65
    # a periodic orbit sampled at its period: W repeats a0 (interpolation error ~1e-8 of a0)
    np.testing.assert_allclose(yk, A0, rtol=1e-6)
    assert np.max(np.abs(vk)) < 1e-5 * A0 * 2 * np.pi / T
