"""Signal analysis against signals whose frequencies, sections and crossings are known exactly."""

import numpy as np
import pytest

from deafm import presets, signals
from deafm.results import Trajectory
from deafm.signals import (closed_curve_residual, dominant_frequency, fit_sinusoids,
                               integer_combination, phase_portrait, poincare_crossing, poincare_stroboscopic,
                               quasiperiodicity, spectral_peaks, spectrum, uniform_samples,
                               zero_crossing_frequency)

SQRT2 = np.sqrt(2.0)


def _grid(omega, periods=20, per_period=40):
    T = 2 * np.pi / omega
    return np.linspace(0.0, periods * T, periods * per_period + 1)


def test_pure_sinusoid_frequency_sub_bin():
    w = 1.2345
    t = _grid(w)
    y = 0.7 * np.cos(w * t + 0.3) + 0.2
    bin_w = 2 * np.pi / t[-1]  # = w / 20
    est = dominant_frequency(t, y)
    # brief: < 1e-4 relative with 20 periods (= 2e-3 of a bin); the Hann leakage of the image at -w
    # (40 bins away) is what limits it
    assert abs(est / w - 1) < 1e-4
    assert abs(est - w) / bin_w < 2e-3
    om, amp = spectral_peaks(t, y, n=1)
    # amplitude at the refined peak: the window's coherent gain is normalised away; 1e-3 allows
    # the leakage of the image line
    assert abs(amp[0] - 0.7) < 1e-3


def test_non_uniform_samples_are_resampled():
    w = 2.0
    rng = np.random.default_rng(1)
    t = np.sort(np.concatenate([[0.0], rng.uniform(0, 20 * np.pi, 1200), [20 * np.pi]]))
    y = np.sin(w * t)
    tu, yu, dt = uniform_samples(t, y)
    assert np.allclose(np.diff(tu), dt, rtol=1e-12)
    # spline resampling error O(h^4) with h <= ~0.1: 1e-4 relative still holds
    assert abs(dominant_frequency(t, y) / w - 1) < 1e-4


def test_two_tone_peaks_and_amplitudes():
    w1, w2 = 1.0, np.e
    t = _grid(w1, periods=20, per_period=60)
    y = np.cos(w1 * t) + 0.3 * np.sin(w2 * t + 1.0)
    om, amp = spectral_peaks(t, y, n=2)
    # lines 34 bins apart: mutual leakage tiny; 1e-4 relative is the brief's bound
    assert abs(om[0] / w1 - 1) < 1e-4 and abs(om[1] / w2 - 1) < 1e-4
    assert abs(amp[0] - 1.0) < 2e-3 and abs(amp[1] - 0.3) < 2e-3
    # the spectrum itself peaks at the bins nearest the two lines
    omega, a = spectrum(t, y)
    k = np.argsort(a)[::-1][:1]
    assert abs(omega[k[0]] - w1) <= 0.5 * (omega[1] - omega[0])


def test_close_lines_resolved_by_least_squares():
    # two lines 3 bins apart: the windowed peaks leak into each other (bias ~1e-4 .. 1e-3 of w);
    # the joint least-squares fit of the sum of sinusoids is exact for this signal up to rounding
    t = np.linspace(0, 40 * np.pi, 1201)
    w = np.array([1.0, 1.15])
    y = 0.1 + np.cos(w[0] * t + 0.4) + 0.5 * np.cos(w[1] * t - 1.0)
    om, _ = spectral_peaks(t, y, n=2)
    assert np.max(np.abs(om - w)) > 1e-5  # leakage is visible (this could be false)
    wf, amp, ph, rms = fit_sinusoids(t, y, om)
    np.testing.assert_allclose(wf, w, rtol=1e-10)  # rounding-level fit; 1e-10 leaves margin
    np.testing.assert_allclose(amp, [1.0, 0.5], rtol=1e-10)
    np.testing.assert_allclose(ph, [0.4, -1.0], atol=1e-9)
    assert rms < 1e-12


def test_quasiperiodic_combination_lines():
    # (1 + 0.3 cos(sqrt2 t)) cos t = cos t + 0.15 cos((1+sqrt2) t) + 0.15 cos((sqrt2-1) t):
    # lines at 1, sqrt2-1, sqrt2+1, all integer combinations of the bases 1 and sqrt2 - 1 or sqrt2 + 1
    t = np.linspace(0, 400 * np.pi, 40001)
    y = (1 + 0.3 * np.cos(SQRT2 * t)) * np.cos(t)
    yd = -0.3 * SQRT2 * np.sin(SQRT2 * t) * np.cos(t) - (1 + 0.3 * np.cos(SQRT2 * t)) * np.sin(t)
    q = quasiperiodicity(t, y, yd, period=2 * np.pi, n_peaks=3)
    om = np.sort(q["peaks"][0])
    np.testing.assert_allclose(om, [SQRT2 - 1, 1.0, SQRT2 + 1], rtol=1e-5)  # 200 periods: tiny bins
    assert q["omega_second"] is not None
    assert abs(q["omega_second"] - (SQRT2 - 1)) < 1e-4 or abs(q["omega_second"] - (SQRT2 + 1)) < 1e-4
    # every line is an integer combination to a small fraction of a bin
    assert q["max_combination_error_bins"] < 0.05
    # stroboscopic section at 2 pi: y = 1 + 0.3 cos(2 pi sqrt2 k) -- a closed curve (segment-ellipse)
    assert q["curve_residual"] is not None and q["curve_residual"] < 1e-3
    assert q["section_spread"] > 0.1


def test_periodic_and_irregular_contrast():
    t = np.linspace(0, 100 * np.pi, 20001)
    y = np.cos(t) + 0.2 * np.cos(3 * t)
    yd = -np.sin(t) - 0.6 * np.sin(3 * t)
    q = quasiperiodicity(t, y, yd, period=2 * np.pi)
    # locked to the forcing: the section is one point up to interpolation error (h^4 ~ 1e-9)
    assert q["section_spread"] < 1e-6 and q["curve_residual"] is None
    assert q["omega_second"] is None
    # random points are not on a closed curve
    rng = np.random.default_rng(3)
    assert closed_curve_residual(rng.standard_normal(300), rng.standard_normal(300))[0] > 0.2


def test_stroboscopic_section_lies_on_ellipse():
    # x = cos t + 0.3 cos(sqrt2 t) at t_k = p + 2 pi k: x - cos p = 0.3 cos(sqrt2 t_k),
    # xdot + sin p = -0.3 sqrt2 sin(sqrt2 t_k) -> an ellipse. p = 0.5 puts the instants between
    # samples, so the interpolation is what is tested (observed error 3e-9).
    p = 0.5
    t = np.linspace(0, 200 * np.pi, 20001)
    x = np.cos(t) + 0.3 * np.cos(SQRT2 * t)
    xd = -np.sin(t) - 0.3 * SQRT2 * np.sin(SQRT2 * t)
    tk, xk, xdk = poincare_stroboscopic(t, x, xd, 2 * np.pi, phase=p)
    assert tk.size == 100 and np.all(np.abs(np.diff(tk) - 2 * np.pi) < 1e-9)
    e = ((xk - np.cos(p)) / 0.3) ** 2 + ((xdk + np.sin(p)) / (0.3 * SQRT2)) ** 2 - 1
    # cubic Hermite/spline interpolation with h = 0.031: error ~ h^4 max|x''''| / 384 ~ 1e-8 in x,
    # divided by 0.3 and doubled in the quadratic form: 1e-6 is a safe bound
    assert np.max(np.abs(e)) < 1e-6
    # the points fill the ellipse (irrational rotation): not one cluster
    assert np.ptp(xk) > 0.5
    assert closed_curve_residual(xk, xdk)[0] < 1e-3


def test_crossing_section_of_harmonic_oscillator():
    A, w = 0.37, 3.1
    t = np.linspace(0, 10.0, 501)
    y, yd = A * np.cos(w * t), -A * w * np.sin(w * t)
    tc, vc = poincare_crossing(t, y, yd, level=0.0, direction=+1)
    k = np.arange(tc.size)
    t_exact = (1.5 * np.pi + 2 * np.pi * k) / w
    t_exact = t_exact[t_exact <= t[-1]]
    assert tc.size == t_exact.size >= 4
    # Hermite root: O(h^4) ~ (0.02)^4 * w^4 / 384 ~ 4e-8 of a radian-time; spline velocity: O(h^4)
    np.testing.assert_allclose(tc, t_exact, rtol=0, atol=1e-7)
    np.testing.assert_allclose(vc, A * w, rtol=1e-6)
    tc2, vc2 = poincare_crossing(t, y, yd, level=0.0, direction=-1)
    np.testing.assert_allclose(vc2, -A * w, rtol=1e-6)


def test_zero_crossing_frequency():
    w = 0.9
    t = np.linspace(0, 60, 3001)
    y = 0.1 + np.sin(w * t + 0.2)
    # spline roots accurate to ~h^4: the frequency from 8 crossings to ~1e-8; 1e-6 is generous
    # (level 0.1 is the true mean; the sample mean differs, so pass it)
    assert abs(zero_crossing_frequency(t, y, level=0.1) / w - 1) < 1e-6


def test_phase_portrait_from_trajectory():
    t = np.linspace(0, 10, 101)
    W, Wd = np.cos(t), -np.sin(t)
    traj = Trajectory(t=t, W=W, Wdot=Wd, tip=-2 * W, gap=1 - W, event=None, params=presets.paper())
    y, v = phase_portrait(traj, t_min=5.0)
    assert y.size == np.sum(t >= 5.0) and np.allclose(y**2 + v**2, 1.0)
    y2, v2 = phase_portrait((t, W, Wd))
    assert y2.size == t.size


def test_integer_combination():
    m1, m2, e = integer_combination(2 * 1.0 - 3 * 0.37, 1.0, 0.37)
    assert (m1, m2) == (2, -3) and e < 1e-12


def test_bad_input():
    t = np.linspace(0, 1, 50)
    y = np.sin(t)
    with pytest.raises(ValueError, match="at least"):
        dominant_frequency(t[:3], y[:3])
    with pytest.raises(ValueError, match="non-finite"):
        dominant_frequency(t, np.where(t > 0.5, np.nan, y))
    with pytest.raises(ValueError, match="increasing"):
        dominant_frequency(t[::-1], y)
    with pytest.raises(ValueError, match="shape"):
        spectrum(t, y[:-1])
    with pytest.raises(ValueError, match="window"):
        spectrum(t, y, window="kaiser")
    with pytest.raises(ValueError, match="period"):
        poincare_stroboscopic(t, y, np.cos(t), period=-1.0)
    with pytest.raises(ValueError, match="direction"):
        poincare_crossing(t, y, np.cos(t), direction=0)
    with pytest.raises(ValueError, match="t_min"):
        spectrum(t, y, t_min=0.99)
    with pytest.raises(ValueError, match="constant"):
        spectral_peaks(t, np.ones_like(t))
    with pytest.raises(ValueError, match="omega0"):
        fit_sinusoids(t, y, [-1.0])


def test_bad_input_non_finite_parameters():
    # review: non-finite scalars are refused by name instead of giving NaN results
    t = np.linspace(0, 20, 400)
    y, yd = np.sin(t), np.cos(t)
    with pytest.raises(ValueError, match="phase"):
        poincare_stroboscopic(t, y, yd, period=2 * np.pi, phase=float("nan"))
    with pytest.raises(ValueError, match="level"):
        poincare_crossing(t, y, yd, level=float("inf"))
    with pytest.raises(ValueError, match="level"):
        zero_crossing_frequency(t, y, level=float("nan"))
    with pytest.raises(ValueError, match="omega"):
        integer_combination(float("nan"), 1.0, 0.37)
    with pytest.raises(ValueError, match="max_order"):
        integer_combination(1.0, 1.0, 0.37, max_order=0)
    with pytest.raises(ValueError, match="non-finite"):
        closed_curve_residual(np.r_[np.nan, np.ones(20)], np.arange(21.0))
    with pytest.raises(ValueError, match="min_rel_amplitude"):
        spectral_peaks(t, y, min_rel_amplitude=float("nan"))


# -- sampling that cannot lie (issue 9, item 1) -----------------------------------------------

@pytest.mark.parametrize("n", [201, 501, 2001, 8001])
def test_planted_frequency_is_found_or_refused(n):
    """A line at omega = 41.12 over t in [0, 50]: with enough samples dominant_frequency finds it
    to 1e-6; with too few (the old CLI default aliased it to 9.158) it raises, naming the limit."""
    omega = 41.12
    t = np.linspace(0.0, 50.0, n)
    y = 1e-4 * np.cos(omega * t + 0.3)
    nyquist = np.pi / (t[1] - t[0])
    if nyquist > omega:
        assert signals.dominant_frequency(t, y, omega_max=omega) == pytest.approx(omega, rel=1e-6)
    else:
        with pytest.raises(ValueError, match="Nyquist limit"):
            signals.dominant_frequency(t, y, omega_max=omega)
        # without the guard the same samples report an alias well away from omega: the reason for it
        assert abs(signals.dominant_frequency(t, y) - omega) > 1.0


def test_samples_for_resolves_and_t_min_must_be_finite():
    n = signals.samples_for(500.0, 41.12)
    t = np.linspace(0, 500.0, n)
    assert signals.check_sampling(t, 41.12) > 41.12 * signals.SAMPLES_PER_PERIOD / 2 * 0.99
    with pytest.raises(ValueError, match="t_min must be a finite"):
        signals.dominant_frequency(t, np.cos(41.12 * t), t_min=float("nan"))
