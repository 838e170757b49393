"""FM-AFM frequency shift (deafm.periodic.fmshift): the first-order formula against exact cases,
the computed shift against the formula at large gaps, ROM against FE, output round trips, inputs."""

import csv
import io
import json
import math

import numpy as np
import pytest

from deafm import presets
from deafm.errors import SolverError
from deafm.periodic.fmresult import GRID_FIELDS, FrequencyShift
from deafm.periodic.fmshift import (first_order_relative, frequency_shift, tip_modal_stiffness,
                                    vdw_first_order_relative)
from deafm_fe import BeamFE
from deafm_rom import ROM

P = presets.paper()


class LinearTipOscillator:
    """m u'' + k u = F(Z - u) with the linear law F(g) = F0 + k_ts (g - g_ref) (on when H > 0):
    exactly omega^2 = (k + k_ts) / m about its static state, at every amplitude."""

    def __init__(self, params, m=0.3, k=120.0, F0=0.5, k_ts=-1.5, g_ref=1e-3):
        self.params, self.n, self.Omega = params, 1, params.Omega
        self.m, self.k = m, k
        on = params.H > 0
        self.F0, self.k_ts, self.g_ref = (F0, k_ts, g_ref) if on else (0.0, 0.0, g_ref)
        self.Z = params.nondim.Z

    def force(self, g, k=0):
        return self.F0 + self.k_ts * (g - self.g_ref) if k == 0 else self.k_ts

    def at(self, **changes):
        import copy

        other = copy.copy(self)
        other.Omega = changes.get("Omega", self.Omega)
        return other

    def residual(self, u, u_t, u_tt, t=0.0):
        return np.array([self.m * u_tt[0] + self.k * u[0] - self.force(self.Z - u[0])])

    def tangents(self, u, u_t=None, u_tt=None, t=0.0):
        return np.array([[self.k + self.k_ts]]), np.array([[0.0]]), np.array([[self.m]])

    def tip_value(self, u):
        return float(u[0])

    def gap(self, u):
        return self.Z - float(u[0])

    def static_state(self):
        return np.array([(self.F0 + self.k_ts * (self.Z - self.g_ref)) / (self.k + self.k_ts)])


def test_formula_exact_for_a_linear_law():
    """F = F0 + k_ts (g - g0): the first-order formula is k_ts / (2 k1) exactly, the first-order
    term of the exact sqrt(1 + k_ts / k1) - 1, whose remainder is -(k_ts / k1)^2 / 8."""
    k1 = 40.0
    for x in (1e-2, 1e-3, -1e-3, -1e-2):
        kts = x * k1
        fo = first_order_relative(lambda g: 0.7 + kts * (g - 0.01), 0.012, 0.004, k1)
        assert fo == pytest.approx(x / 2, rel=1e-12)
        exact = math.sqrt(1 + x) - 1
        assert (exact - fo) / x**2 == pytest.approx(-1 / 8, rel=0.02)  # the second-order term


def test_pipeline_on_the_exactly_solvable_oscillator():
    """frequency_shift on m u'' + k u = F0 + k_ts (g - g_ref): the computed omega is the exact
    sqrt((k + k_ts) / m), the modal stiffness k1 = k, the formula k_ts / (2 k) and its error
    against the exact shift -k_ts / (4 k) to first order."""
    osc = LinearTipOscillator(P)
    build = lambda p: LinearTipOscillator(p)  # noqa: E731
    r = frequency_shift(build, P, [40e-9, 60e-9], [1e-9, 8e-9], force=osc.force)
    k1, w0, m1 = tip_modal_stiffness(LinearTipOscillator(P.replace(H=0.0)))
    assert (k1, m1) == pytest.approx((osc.k, osc.m), rel=1e-12)
    exact = math.sqrt((osc.k + osc.k_ts) / osc.m)
    assert np.allclose(r.omega, exact, rtol=1e-11, atol=0)
    assert np.allclose(r.omega_far, math.sqrt(osc.k / osc.m), rtol=1e-11, atol=0)
    assert np.allclose(r.first_order_relative, osc.k_ts / (2 * osc.k), rtol=1e-10, atol=0)
    x = osc.k_ts / osc.k
    assert np.allclose(r.formula_error, x / 4, rtol=0.03, atol=0)
    assert np.allclose(r.gradient_ratio, abs(x), rtol=1e-12)


@pytest.mark.parametrize("g0, A", [(0.01, 1e-4), (0.01, 5e-3), (0.01, 9e-3), (2e-4, 1.5e-4)])
def test_vdw_closed_form_against_quadrature(g0, A):
    """int cos / (g0 - A cos)^2 = 2 pi A / (g0^2 - A^2)^(3/2): the closed form against adaptive
    quadrature of the general formula."""
    eta3, k1 = 1e-7, 400.0
    q = first_order_relative(lambda g: eta3 / g**2, g0, A, k1)
    assert q == pytest.approx(float(vdw_first_order_relative(eta3, g0, A, k1)), rel=1e-9)


def test_dmt_quadrature_through_the_kink():
    """Under "dmt" with the orbit into contact, the kinked integrand: adaptive quadrature with the
    break at a0 against a dense midpoint rule (an independent, slowly converging method)."""

    p = presets.tapping(Z=8e-9)
    nd = p.nondim
    g0, A = 5e-9 / p.L, 5.1e-9 / p.L  # closest gap -0.1 nm: inside a0
    q = first_order_relative(lambda g: nd.law.force(g), g0, A, 400.0, kink=nd.a0)
    n = 400_000
    th = (np.arange(n) + 0.5) * np.pi / n
    ref = -2 * np.sum(nd.law.force(g0 - A * np.cos(th)) * np.cos(th)) * (np.pi / n) / (2 * np.pi * 400.0 * A)
    assert q == pytest.approx(ref, rel=1e-6)


def test_fe_formula_error_falls_with_the_gap():
    """FE (8 elements), A = 1 nm: the formula's error less its large-gap limit (the beam's own
    nonlinearity) falls as the gap grows like the second-order term k_ts / (4 k1) ~ Z^-3."""
    fe = BeamFE(P, n_elements=8)
    r = fe.frequency_shift([20e-9, 28e-9, 40e-9, 200e-9], 1e-9)
    e = r.formula_error[:, 0]
    floor = e[-1]
    assert abs(floor) < 2e-5  # measured -8e-6 at 1 nm (~7e-6 (A / nm)^2)
    d = np.abs(e[:3] - floor)
    slope = np.polyfit(np.log(r.Z[:3]), np.log(d), 1)[0]
    assert -3.6 < slope < -2.4, slope
    # the leading term itself: the static gradient ratio over 4
    kts = 2 * P.nondim.eta3 / ((r.Z[:3] / P.L - r.q0[:3] / P.L) ** 3 * r.k1)
    assert np.allclose(d, kts / 4, rtol=0.25)


def test_rom_against_fe():
    """Delta f of the ROM (4 modes) and the FE (16 elements) at 20 and 40 nm, two amplitudes."""
    Z, A = [20e-9, 40e-9], [2e-9, 8e-9]
    rf = BeamFE(P, n_elements=16).frequency_shift(Z, A)
    rr = ROM(P, n_modes=4).frequency_shift(Z, A)
    assert np.allclose(rr.delta_f_hz, rf.delta_f_hz, rtol=2e-3, atol=0)
    assert np.all(rf.delta_f_hz < 0)  # van der Waals attraction lowers the frequency
    assert np.all(np.abs(rf.delta_f_hz[0]) > np.abs(rf.delta_f_hz[1]))  # and more so nearer


def test_round_trip_json_csv(tmp_path):
    r = ROM(P).frequency_shift([15e-9, 30e-9], [2e-9, 6e-9])
    path = tmp_path / "fm.json"
    text = r.to_json(path)
    assert path.read_text().strip() == text
    back = FrequencyShift.from_json(text)
    for name in ("Z", "amplitude", "omega_far", "q0") + GRID_FIELDS:
        assert np.array_equal(getattr(back, name), getattr(r, name)), name
    assert (back.k1, back.omega0) == (r.k1, r.omega0)
    assert json.loads(text)["info"]["model"].startswith("ROM")
    rows = list(csv.DictReader(io.StringIO(r.to_csv(tmp_path / "fm.csv"))))
    assert len(rows) == 4 and (tmp_path / "fm.csv").exists()
    for row in rows:
        i = int(np.nonzero(r.Z == float(row["Z_m"]))[0][0])
        j = int(np.nonzero(r.amplitude == float(row["amplitude_m"]))[0][0])
        assert float(row["delta_f_hz"]) == r.delta_f_hz[i, j]
        assert float(row["min_gap_m"]) == r.min_gap[i, j]


def test_stop_near_contact_and_raise():
    rom = ROM(P)
    Z = [9e-9, 12e-9, 20e-9]  # a 10 nm orbit reaches the sample at 9 nm
    r = rom.frequency_shift(Z, 10e-9, on_failure="stop")
    assert list(r.Z) == [12e-9, 20e-9] and "Z = 9e-09" in r.info["stopped"]
    with pytest.raises(SolverError, match="Z = 9e-09"):
        rom.frequency_shift(Z, 10e-9)
    assert r.formula_fails_at(1e-2)[0] is not None and r.formula_fails_at(0.5)[0] is None


@pytest.mark.parametrize("kw, match", [
    (dict(Z=-1e-9, amplitude=1e-9), "Z must be finite and > 0"),
    (dict(Z=[], amplitude=1e-9), "Z must be finite"),
    (dict(Z=[2e-8, 2e-8], amplitude=1e-9), "Z must hold distinct"),
    (dict(Z=2e-8, amplitude=np.nan), "amplitude must be finite"),
    (dict(Z=2e-8, amplitude="x"), "amplitude must be a number"),
    (dict(Z=2e-8, amplitude=1e-9, on_failure="ignore"), "on_failure must be one of"),
    (dict(Z=2e-8, amplitude=1e-9, harmonics=0), "harmonics must be an integer >= 1"),
    (dict(Z=2e-8, amplitude=1e-9, force=3.0), "force must be None or a callable"),
])
def test_bad_input(kw, match):
    with pytest.raises(ValueError, match=match):
        ROM(P).frequency_shift(**kw)
    with pytest.raises(ValueError, match="level must be"):
        ROM(P).frequency_shift(30e-9, 1e-9).formula_fails_at(-1)


def test_dmt_out_of_contact_equals_vdw():
    """With "dmt" and the orbit out of contact the law is van der Waals: the shift and the formula
    (by quadrature with the kink) equal the "vdw" ones (closed form)."""
    rom = ROM(P, n_modes=2)
    dmt = ROM(presets.tapping(), n_modes=2)
    Z, A = [14e-9, 30e-9], [3e-9, 8e-9]
    rv, rd = rom.frequency_shift(Z, A), dmt.frequency_shift(Z, A)
    assert rd.info["force_law"] == "dmt" and np.all(rd.min_gap > presets.tapping().a0)
    assert np.allclose(rd.delta_f_hz, rv.delta_f_hz, rtol=1e-9, atol=0)
    assert np.allclose(rd.first_order_relative, rv.first_order_relative, rtol=1e-8, atol=0)
