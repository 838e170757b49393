"""Continuation through the folds of a Duffing frequency response (against the closed-form
one-harmonic balance), stability between the folds, recovery of the branch beyond them."""

import numpy as np
from scipy.optimize import fsolve

from deafm.periodic.branches import trace_orbits
from deafm.periodic.examples import Oscillator
from deafm.periodic.fourier import real_basis
from deafm.periodic.hb import embed_static, solve_hb

C, K, G, F = 0.05, 1.0, 0.3, 0.1


def _closed_form(W, A):
    """One-harmonic balance of u'' + C u' + K u + G u^3 = F cos(W t) for u = a cos(W t - phase),
    A = a^2: g = (K - W^2 + 3/4 G A)^2 A + (C W)^2 A - F^2, and dg/dA (zero at a fold in W)."""
    d = K - W * W + 0.75 * G * A
    return np.array([d * d * A + (C * W) ** 2 * A - F * F, 1.5 * G * d * A + d * d + (C * W) ** 2])


def test_duffing_branch_through_two_folds():
    s = Oscillator(c=C, k=K, gamma=G, F=F, Omega=0.5)
    b = real_basis(1, 16)  # one harmonic: the closed form above is exact for it (N = 16 > 4 H)
    x0, _ = solve_hb(s, b, 1, embed_static(np.zeros(1), b) + 1e-3)
    br = trace_orbits(s, "Omega", (0.5, 2.0), x0, 0.5, b, 1)
    assert br.end_reason == "range done" and br.values[-1] == 2.0
    folds = [f for f in br.bifurcations if f.kind == "fold"]
    assert len(folds) == 2
    # every point satisfies the closed-form relation
    a = br.amplitude
    resid = ((K - br.Omega**2 + 0.75 * G * a**2) ** 2 * a**2 + (C * br.Omega * a) ** 2) / F**2 - 1
    assert np.max(np.abs(resid)) < 1e-9
    # folds: g = dg/dA = 0, solved from starts 2 % off the computed folds
    for f in folds:
        W, A = fsolve(lambda v: _closed_form(*v), [1.02 * f.Omega, 0.98 * f.amplitude**2], xtol=1e-12)
        assert abs(f.Omega - W) < 1e-8 and abs(f.amplitude - np.sqrt(A)) < 1e-6
    assert len({round(f.Omega, 3) for f in folds}) == 2
    # beyond the folds: the lower branch, as a direct solve from rest at Omega = 2 finds it
    xd, _ = solve_hb(s.at(Omega=2.0), b, 1, embed_static(np.zeros(1), b))
    assert abs(np.hypot(xd[1], xd[2]) / br.amplitude[-1] - 1) < 1e-9


def test_duffing_stability_changes_exactly_at_the_folds():
    """With H = 7 (converged orbits) the multipliers leave the unit circle at the folds, through +1,
    and nowhere else: the middle branch unstable, the outer two stable (Hill's method)."""
    s = Oscillator(c=C, k=K, gamma=G, F=F, Omega=0.5)
    b = real_basis(7)
    x0, _ = solve_hb(s, b, 1, embed_static(np.zeros(1), b) + 1e-3)
    br = trace_orbits(s, "Omega", (0.5, 2.0), x0, 0.5, b, 1)
    assert [f.kind for f in br.bifurcations] == ["fold", "fold"]
    i1, i2 = (f.index for f in br.bifurcations)
    assert np.all(br.stable[: i1 + 1]) and np.all(~br.stable[i1 + 1: i2 + 1]) and np.all(br.stable[i2 + 1:])
    for i in (i1 + 1, i2):  # a real multiplier > 1 on the middle branch
        mu = br.orbits[i].multipliers
        assert mu[0].real > 1 and abs(mu[0].imag) < 1e-12


def test_branch_outputs(tmp_path):
    s = Oscillator(c=C, k=K, gamma=G, F=F, Omega=0.8)
    b = real_basis(3)
    x0, _ = solve_hb(s, b, 1, embed_static(np.zeros(1), b) + 1e-3)
    br = trace_orbits(s, "Omega", (0.8, 1.0), x0, 0.8, b, 1, max_points=5)
    assert br.end_reason == "point limit" and len(br) == 5
    text = br.to_csv(tmp_path / "b.csv")
    assert text.splitlines()[0] == "Omega,Omega,amplitude_m,stable" and len(text.splitlines()) == 6
    import json
    d = json.loads(br.to_json(tmp_path / "b.json"))
    assert d["end_reason"] == "point limit" and len(d["amplitude_m"]) == 5
    br.plot()
