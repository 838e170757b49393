"""Approach curves (deafm.periodic.approach) on the TipOscillator toy: the continued S-curve
against time-domain Z ramps integrated independently (scipy DOP853), the approach/retract paths
against the stability flags, JSON/CSV round trips and bad input."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from deafm.periodic.approach import approach_curve, z_range
from deafm.periodic.approach_result import ApproachCurve
from deafm.periodic.examples import TipOscillator
from deafm.periodic.ramp import per_period, ramp_jumps

# Q = 20, driven 3 % below resonance: the attraction pulls the resonance towards the drive (the
# amplitude rises on approach) until the orbit reaches the repulsive core; the two meet in an S.
TOY = TipOscillator(h=3e-3, s=0.05, c=0.05, F=0.05, Omega=0.97, Z=1.25)
RANGE = (1.25, 0.95)


@pytest.fixture(scope="module")
def curve():
    return approach_curve(TOY, RANGE, harmonics=9)


def _ramp(Z0, Z1, n_periods, y0):
    """DOP853 under Z(t) = Z0 + (Z1 - Z0) t / t_end, 16 samples per period; per-period fit."""
    Om = TOY.Omega
    t_end = n_periods * 2.0 * math.pi / Om
    rate = (Z1 - Z0) / t_end

    def f(t, y):
        return [y[1], TOY.F * math.cos(Om * t) - TOY.c * y[1] - TOY.k * y[0] + TOY.force(Z0 + rate * t - y[0])]

    with np.errstate(under="ignore"):  # scipy's nextafter(0) at the first step
        sol = solve_ivp(f, (0.0, t_end), y0, method="DOP853", rtol=1e-8, atol=1e-10,
                        t_eval=np.linspace(0.0, t_end, 16 * n_periods + 1))
    assert sol.status == 0
    return per_period(sol.t, sol.y[0], Om, Z0 + rate * sol.t), sol.y[:, -1]


def _state_near(c, z, segment):
    """(Z, state0) of the branch point nearest z on the stable segment before the unstable one
    (segment 0: the attractive state) or after it (segment -1: the repulsive state)."""
    cut = np.nonzero(~c.stable)[0][[0, -1]]
    pool = [i for i in range(len(c)) if (i < cut[0] if segment == 0 else i > cut[1])]
    i = min(pool, key=lambda i: abs(c.Z[i] - z))
    return float(c.Z[i]), c.orbits[i].info["state0"]


def test_toy_curve_is_an_s_with_two_folds(curve):
    c = curve
    assert c.end_reason == "range done" and c.bistable and len(c.folds) == 2
    (zA, aA), (zB, aB) = c.folds
    assert zA < zB  # the approach fold (a Z minimum of the attractive branch) below the retract one
    # one unstable middle segment, lying between the folds in Z
    assert np.count_nonzero(np.diff(c.stable.astype(int))) == 2 and c.stable[0] and c.stable[-1]
    assert np.all((c.Z[~c.stable] > zA) & (c.Z[~c.stable] < zB))
    # approach: one jump at the first fold, up; retract: one at the second, down
    assert [j.Z for j in c.approach.jumps] == [zA] and [j.Z for j in c.retract.jumps] == [zB]
    assert c.approach.jumps[0].amplitude_to > aA and c.retract.jumps[0].amplitude_to < aB


def test_paths_follow_stable_states_monotonically(curve):
    for p, sign in ((curve.approach, -1), (curve.retract, 1)):
        assert p.end == "range done" and len(p) > 10
        assert np.all(np.diff(p.Z) * sign >= 0)  # monotone in Z; equal only across a jump
        eq = np.nonzero(np.diff(p.Z) == 0)[0]
        assert np.array_equal(eq + 1, np.nonzero(p.jump)[0])
        # every point is a stable branch state except the jump departures (marginal at a fold)
        assert np.array_equal(~p.stable, np.roll(p.jump, -1))
        assert np.all(p.stable[p.jump])
        for z, a in zip(p.Z[p.stable & ~p.jump], p.amplitude[p.stable & ~p.jump]):
            i = np.nonzero((curve.Z == z) & (curve.amplitude == a))[0]
            assert i.size == 1 and curve.stable[i[0]]
    assert curve.approach.Z[0] == RANGE[0] and curve.approach.Z[-1] == pytest.approx(RANGE[1], abs=1e-12)
    assert curve.retract.Z[0] == curve.approach.Z[-1] and curve.retract.Z[-1] == curve.approach.Z[0]


def test_ramps_bracket_the_folds_and_close_in_as_the_ramp_slows(curve):
    """Time-domain approach and retract at two ramp rates: the jumps lag the folds on the side the
    sweep moves to (approach below Z_A, retract above Z_B), and the lag shrinks at the slower ramp
    like the slow passage through a saddle-node, rate^(2/3): a factor 2^(-2/3) = 0.63 per halving
    (accepted 0.45 .. 0.8, the exponent between 0.32 and 1.15)."""
    (zA, aA), (zB, aB) = curve.folds
    jA = curve.approach.jumps[0]
    step = 0.5 * abs(jA.amplitude_to - jA.amplitude_from) / 10  # half the jump spread over 10 periods
    lags = {}
    for n in (60, 120):
        z0, y0 = _state_near(curve, zA + 0.05, 0)
        pa, _ = _ramp(z0, z0 - 0.12, n, y0)
        ja = ramp_jumps(pa["Z"], pa["amplitude"], step)
        z1, y1 = _state_near(curve, zB - 0.05, -1)
        pr, _ = _ramp(z1, z1 + 0.12, n, y1)
        jr = ramp_jumps(pr["Z"][3:], pr["amplitude"][3:], step)
        assert len(ja) == 1 and len(jr) == 1
        assert ja[0].Z < zA and ja[0].amplitude_to > ja[0].amplitude_from
        assert jr[0].Z > zB and jr[0].amplitude_to < jr[0].amplitude_from
        lags[n] = (zA - ja[0].Z, jr[0].Z - zB)
    for k in range(2):
        assert 0.45 < lags[120][k] / lags[60][k] < 0.8


def test_json_and_csv_round_trip(curve, tmp_path):
    c = curve
    path = tmp_path / "ac.json"
    c.to_json(path)
    b = ApproachCurve.from_json(path)
    for name in ("Z", "amplitude", "phase", "min_gap", "mean_deflection", "stable"):
        assert np.array_equal(getattr(b, name), getattr(c, name))
    assert b.folds == c.folds and b.bifurcations == c.bifurcations and b.end_reason == c.end_reason
    for p, q in ((b.approach, c.approach), (b.retract, c.retract)):
        assert p.jumps == q.jumps and p.end == q.end and np.array_equal(p.Z, q.Z)
        assert np.array_equal(p.amplitude, q.amplitude) and np.array_equal(p.jump, q.jump)
    c.to_csv(tmp_path / "ac.csv")
    t = ApproachCurve.read_csv(tmp_path / "ac.csv")
    assert np.array_equal(t["branch"]["Z_m"], c.Z) and np.array_equal(t["branch"]["phase_deg"], c.phase)
    assert np.array_equal(t["approach"]["jump"], c.approach.jump)
    assert np.array_equal(t["retract"]["amplitude_m"], c.retract.amplitude)
    assert [tuple(r) for r in np.column_stack([t["fold"]["Z_m"], t["fold"]["amplitude_m"]])] == c.folds


def test_array_of_separations_caps_the_step():
    z = np.linspace(1.25, 1.15, 41)
    c = approach_curve(TOY, z, harmonics=5)
    assert c.Z[0] == 1.25 and c.Z[-1] == pytest.approx(1.15, abs=1e-12)
    assert np.max(np.abs(np.diff(c.Z))) <= (z[0] - z[1]) * (1 + 1e-9)


def test_far_from_the_sample_the_linear_response():
    """At Z far away the tip force is negligible: |X_1| and the lag of the linear oscillator."""
    far = TOY.at(h=1e-12)
    c = approach_curve(far, (40.0, 39.0), harmonics=3)
    k, cc, Om = TOY.k, TOY.c, TOY.Omega
    assert c.amplitude[0] == pytest.approx(TOY.F / math.hypot(k - Om**2, cc * Om), rel=1e-9)
    assert c.phase[0] == pytest.approx(math.degrees(math.atan2(cc * Om, k - Om**2)), abs=1e-7)
    assert np.all((c.phase > 0) & (c.phase < 90))  # below resonance: a lag under 90 degrees


@pytest.mark.parametrize("Z, match", [((1.0, 1.2), "Z_far > Z_near"), ((1.0,), "at least two"),
                                      ((1.0, -1.0), "at least two"), ([1.2, 1.0, 1.1], "monotone"),
                                      ("far", "pair"), ((1.0, float("nan")), "finite")])
def test_bad_z(Z, match):
    with pytest.raises(ValueError, match=match):
        z_range(Z)


def test_bad_options():
    with pytest.raises(ValueError, match="method must be 'hb'"):
        approach_curve(TOY, RANGE, method="shooting")
    with pytest.raises(ValueError, match="max_points"):
        approach_curve(TOY, RANGE, max_points=2)
    with pytest.raises(ValueError, match="Omega"):
        approach_curve(TOY.at(Omega=0.0), RANGE)
    with pytest.raises(ValueError, match="min_step"):
        ramp_jumps([1.0, 2.0], [1.0, 2.0], 0.0)
    with pytest.raises(ValueError, match="holds no full drive period"):
        per_period(np.linspace(0, 1, 20), np.zeros(20), 2 * math.pi * 19 / 32, np.ones(20))
    with pytest.raises(ValueError, match="whole number"):
        per_period(np.linspace(0, 10, 101), np.zeros(101), 1.0, np.ones(101))
    with pytest.raises(ValueError, match="uniformly"):
        per_period(np.array([0.0, 1.0, 3.0]), np.zeros(3), 1.0, np.ones(3))


def test_exact_dz_column_against_a_central_difference(curve):
    """The tracer's dRhat/dZ from the system's residual_dZ against differencing the HB residual."""
    from deafm.periodic.branches import hb_residual_dZ
    from deafm.periodic.fourier import real_basis
    from deafm.periodic.hb import hb_residual

    basis = real_basis(9)
    o = curve.orbits[len(curve) // 2]  # on the unstable middle branch, where the force is strong
    z = float(curve.Z[len(curve) // 2])
    x = o.info["x"]
    exact = hb_residual_dZ(TOY.at(Z=z), basis, 1, x)
    h = 1e-6
    fd = (hb_residual(TOY.at(Z=z + h), basis, 1, x, jacobian=False)[0]
          - hb_residual(TOY.at(Z=z - h), basis, 1, x, jacobian=False)[0]) / (2 * h)
    assert np.max(np.abs(exact - fd)) <= 1e-7 * np.max(np.abs(exact))
