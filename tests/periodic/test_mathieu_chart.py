"""Stability chart of the damped Mathieu equation against the undamped transition curves of
scipy.special.mathieu_a / mathieu_b (c -> 0): the period-doubling boundaries of the principal
tongue (a_1, b_1) and the +1 boundaries of the first tongue (a_2, b_2)."""

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import mathieu_a, mathieu_b

from deafm.periodic.chart import stability_chart
from deafm.periodic.examples import Oscillator


def _transition(eps, r, fn, lo, hi):
    """u'' + (1 + eps cos W t) u = 0 -> z = W t / 2: u'' + (a - 2 q cos 2z) u = 0 with
    a = 4 / W^2, |q| = 2 eps / W^2 (the pair a_r, b_r is the same set for q and -q when r is odd,
    and a_r(q) = a_r(-q), b_r(q) = b_r(-q) for even r)."""
    return brentq(lambda W: 4.0 / W**2 - fn(r, 2.0 * eps / W**2), lo, hi, xtol=1e-14)


def test_mathieu_boundaries_match_transition_curves():
    eps = np.array([0.1, 0.25])
    ch = stability_chart(Oscillator(c=1e-6, k=1.0), np.linspace(0.8, 2.4, 33), eps, parameter="eps",
                         n_steps=128, stages=3)
    kinds = ch.info["kinds"]
    assert sorted(kinds) == ["fold", "fold", "period-doubling", "period-doubling"]
    pd = sorted([b for b, k in zip(ch.boundaries, kinds) if k == "period-doubling"], key=lambda b: b[0, 0])
    fo = sorted([b for b, k in zip(ch.boundaries, kinds) if k == "fold"], key=lambda b: b[0, 0])
    for r, e in enumerate(eps):
        ref_pd = sorted([_transition(e, 1, mathieu_a, 1.5, 2.4), _transition(e, 1, mathieu_b, 1.5, 2.4)])
        ref_fo = sorted([_transition(e, 2, mathieu_a, 0.8, 1.3), _transition(e, 2, mathieu_b, 0.8, 1.3)])
        got_pd = sorted([pd[0][r, 0], pd[1][r, 0]])
        got_fo = sorted([fo[0][r, 0], fo[1][r, 0]])
        assert np.max(np.abs(np.subtract(got_pd, ref_pd))) < 1e-6
        assert np.max(np.abs(np.subtract(got_fo, ref_fo))) < 1e-6
        # inside the tongues unstable, between them stable
        row = ch.unstable[r]
        assert row[np.argmin(np.abs(ch.Omega - 2.0))] and not row[np.argmin(np.abs(ch.Omega - 1.5))]


def test_damping_closes_the_principal_tongue():
    """Damped Mathieu: the principal tongue needs eps > about 2 c omega0 (first-order averaging:
    (eps / (4 omega0))^2 > c^2 / 4 at Omega = 2 omega0)."""
    c = 0.05
    ch = stability_chart(Oscillator(c=c, k=1.0), np.array([1.99, 2.0, 2.01]),
                         np.array([0.8 * 2 * c, 1.2 * 2 * c]), parameter="eps", n_steps=96, stages=3)
    assert not ch.unstable[0].any() and ch.unstable[1, 1]


def test_chart_rejects_bad_grids():
    with pytest.raises(ValueError, match="Omega"):
        stability_chart(Oscillator(), [2.0, 1.0], [0.1, 0.2], parameter="eps")
    with pytest.raises(ValueError, match="eps"):
        stability_chart(Oscillator(), [1.0, 2.0], [0.2, 0.1], parameter="eps")
    with pytest.raises(ValueError, match="eps"):
        stability_chart(Oscillator(), [1.0, 2.0], [], parameter="eps")
    with pytest.raises(ValueError, match="Omega"):
        stability_chart(Oscillator(), [1.0], [0.1], parameter="eps")  # the edges lie between columns


def test_one_row_is_the_row_of_a_larger_chart():
    # rows are independent (a sweep's stability_chart task computes one row a point)
    Om = np.linspace(1.6, 2.4, 9)
    two = stability_chart(Oscillator(), Om, [0.1, 0.4], parameter="eps")
    one = stability_chart(Oscillator(), Om, [0.4], parameter="eps")
    assert np.array_equal(one.max_multiplier[0], two.max_multiplier[1])
