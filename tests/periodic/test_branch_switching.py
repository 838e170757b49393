"""A sweep started on the trivial solution of a Mathieu-Duffing oscillator crosses the principal
tongue: period doublings are detected and the doubled-period branch is reached by switching; its
orbits agree with shooting and with brute-force time integration to steady state."""

import numpy as np
import pytest

from deafm.periodic.api import frequency_response, periodic_orbit
from deafm.periodic.examples import Oscillator
from deafm.periodic.gauss import integrate

S = Oscillator(c=0.05, k=1.0, gamma=0.5, eps=0.3, Omega=1.7)


@pytest.fixture(scope="module")
def sweep():
    return frequency_response(S, (1.7, 2.3), harmonics=5)


def test_trivial_branch_loses_stability_by_period_doubling(sweep):
    kinds = [b.kind for b in sweep.bifurcations]
    assert kinds == ["period-doubling", "period-doubling"]
    for b in sweep.bifurcations:
        assert abs(b.multiplier + 1) < 1e-6  # located where the multiplier is -1
    lo, hi = (b.Omega for b in sweep.bifurcations)
    inside = (sweep.Omega > lo + 1e-3) & (sweep.Omega < hi - 1e-3)
    assert inside.any() and not sweep.stable[inside].any()
    assert np.all(np.abs(sweep.amplitude) < 1e-12)  # the trivial response u = 0


def test_switched_branch_is_the_stable_subharmonic_response(sweep):
    (child,) = sweep.children
    assert child.orbits[0].info["subharmonic"] == 2 and child.end_reason == "range done"
    assert child.values[0] > sweep.bifurcations[0].Omega  # supercritical: it grows into the tongue
    assert np.all(child.stable) and child.amplitude[-1] > 0.5
    # one orbit on it, against shooting (period 2T) and brute force from near rest
    i = int(np.argmin(np.abs(child.Omega - 2.0)))
    orb = child.orbits[i]
    sh = periodic_orbit(S, orb.Omega, subharmonic=2, method="shooting", guess=orb, n_steps=256)
    assert abs(sh.amplitude / orb.amplitude - 1) < 1e-5  # H = 10 harmonics of Omega/2 vs converged
    s = S.at(Omega=orb.Omega)
    T = 2 * np.pi / orb.Omega
    u, v, _, _ = integrate(s, [1e-3], [0.0], 0.0, 200 * T, 200 * 32)
    _, _, _, info = integrate(s, u, v, 200 * T, 204 * T, 4 * 128, record=True)
    tip = info["u_steps"][:, 0]
    assert abs((tip.max() - tip.min()) / 2 / orb.amplitude - 1) < 1e-3


def test_branch_points_of_the_first_tongue_and_switching():
    """First tongue (Omega near omega0 = 1) of the Mathieu-Duffing oscillator: the trivial solution
    loses stability through +1 without a fold -- branch points, at the chart's boundaries -- and
    switching lands on the bifurcating T-periodic branch, whose orbits time integration confirms."""
    from deafm.periodic.chart import stability_chart

    s = Oscillator(c=0.01, k=1.0, gamma=0.5, eps=0.3, Omega=0.9)
    br = frequency_response(s, (0.9, 1.1), harmonics=5)
    bps = [b for b in br.bifurcations if b.kind == "branch-point"]
    assert len(bps) == 2 and len(br.bifurcations) == 2
    assert all(abs(b.multiplier - 1) < 1e-9 for b in bps)
    ch = stability_chart(s, np.linspace(0.95, 1.03, 9), np.array([0.29, 0.3, 0.31]), parameter="eps",
                         n_steps=128, stages=3)
    edges = sorted(b[1, 0] for b, k in zip(ch.boundaries, ch.info["kinds"]) if k == "fold")
    assert np.max(np.abs(np.subtract(sorted(b.Omega for b in bps), edges))) < 1e-6
    (child,) = br.children
    assert child.orbits[0].info["subharmonic"] == 1 and child.stable.all()
    i = int(np.argmin(np.abs(child.Omega - 1.0)))
    orb = child.orbits[i]
    T = 2 * np.pi / orb.Omega
    so = s.at(Omega=orb.Omega)
    y0 = orb.info["state0"] * 1.01  # near the orbit: the transient decays at the rate c/2
    u, v, _, _ = integrate(so, y0[:1], y0[1:], 0.0, 100 * T, 100 * 24)
    _, _, _, info = integrate(so, u, v, 100 * T, 101 * T, 256, record=True)
    tip = info["u_steps"][:, 0]
    assert abs((tip.max() - tip.min()) / 2 / orb.amplitude - 1) < 1e-3
