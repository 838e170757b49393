"""simulate's compiled run of uncut steps (deafm_fe.compiled.ga_run) against the same run taken
step by step (one compiled ga_step call per step through _advance): the same states bit for bit,
whatever makes the run leave the compiled loop (chunk ends, Newton failures and cuts, contact,
divergence, an AC voltage, recorders that need every state)."""

import numpy as np
import pytest

from deafm import presets
from deafm_fe import BeamFE, compiled, transient
from deafm_fe.alpha import GeneralizedAlpha

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="numba not installed: no compiled run")

CASES = {
    # free vibration about the DC equilibrium, chunks of 7 steps: 29 chunk joins
    "paper": (lambda: BeamFE(presets.paper(), 8, "paper"), 0.3, dict(W0=1e-4, dt=1.5e-3)),
    "variational": (lambda: BeamFE(presets.paper(), 8, "variational"), 0.3, dict(W0=1e-4, dt=1.5e-3)),
    # V(t) changes every step: beta2 V(t_mid) is passed per step
    "ac+damping": (lambda: BeamFE(presets.paper(c=0.3, phi_ac=20.0, Omega=5.0), 8), 0.3,
                   dict(W0=1e-4, dt=1.5e-3)),
    # one Newton iteration allowed: steps fail in the loop and _advance cuts them
    "cuts": (lambda: BeamFE(presets.paper(), 8, "paper"), 0.1, dict(W0=3e-4, dt=6e-3, max_newton=1)),
    # below the fold separation: the step that reaches the contact distance leaves the loop
    "contact": (lambda: BeamFE(presets.ref42(Z=1.2e-9), 4), 5.0, dict(W0=0.0)),
    # above the divergence voltage: the loop stops after the step that passes one beam length
    "divergence": (lambda: BeamFE(presets.paper(H=0.0, stretching=False, phi_dc=300.0), 8, "variational"),
                   20.0, dict(W0=1e-3)),
}


def _pair(monkeypatch, case, **extra):
    make, t_end, kw = CASES[case]
    fe = make()
    assert GeneralizedAlpha(fe.system).compiled
    kw = dict(kw, **extra)
    monkeypatch.setattr(transient, "_CHUNK_STEPS", 7)
    fast = fe.simulate(t_end, **kw)
    monkeypatch.setattr(transient, "_CHUNK_STEPS", 0)  # 0: every step through _advance
    slow = fe.simulate(t_end, **kw)
    return fast, slow


@pytest.mark.parametrize("case", sorted(CASES))
def test_compiled_run_equals_the_run_step_by_step(monkeypatch, case):
    fast, slow = _pair(monkeypatch, case, energy=False)
    assert fast.status == slow.status and fast.message == slow.message
    assert (fast.event is None) == (slow.event is None)
    if fast.event is not None:
        assert fast.event.kind == slow.event.kind and fast.event.t == slow.event.t
    for key in ("n_steps", "n_step_cuts", "dt_min", "newton_iterations", "max_newton_iterations"):
        assert fast.info[key] == slow.info[key], key
    # the states: the same compiled step with the same inputs
    for name in ("t", "tip", "gap", "tip_abs"):
        assert np.array_equal(getattr(fast, name), getattr(slow, name)), name
    # W = p1 . u - f Y1: p1 . u summed in a loop against BLAS ddot, round-off apart (64 terms:
    # a few eps of sum |p1_i u_i| <= |p1|_2 |u|_2)
    for name in ("W", "Wdot"):
        a, b = getattr(fast, name), getattr(slow, name)
        assert np.max(np.abs(a - b)) <= 1e-13 * np.max(np.abs(b)), name
    expected = {"paper": 0, "variational": 0, "ac+damping": 0, "cuts": 0, "contact": 1, "divergence": 1}[case]
    assert fast.status == expected
    if case == "cuts":
        assert fast.info["n_step_cuts"] > 0  # the failures really happened inside the loop


def test_compiled_run_with_recorders_of_every_state(monkeypatch):
    # energy, snapshots and stored states: the loop hands every state to the recorder, which
    # takes the energies of a block at once (energy_block)
    fast, slow = _pair(monkeypatch, "ac+damping", energy=True, snapshots=4, store_states=True)
    assert np.array_equal(fast.Q, slow.Q) and np.array_equal(fast.Qdot, slow.Qdot)
    assert np.array_equal(fast.snapshots["u"], slow.snapshots["u"])
    assert np.array_equal(fast.snapshots["t"], slow.snapshots["t"])
    scale = np.max(np.abs(slow.energy["total"]))
    for key in ("kinetic", "bending", "stretching", "electric", "tip", "total", "defect", "damping_work",
                "voltage_work", "load_work"):
        # block sums against state-by-state ones: round-off of the energies (1e-12 of the largest)
        assert np.max(np.abs(fast.energy[key] - slow.energy[key])) <= 1e-12 * scale, key


BLOCK_CASES = {
    "paper": dict(p={}),
    "ac+damping": dict(p=dict(c=0.3, phi_ac=20.0, Omega=5.0)),
    "base+dmt": dict(p=dict(y_base=2e-9, Omega=3.0, force_law="dmt", E_star=1e9, Z=3e-9)),
    "hooks": dict(p={}, load=lambda x, t: 1e-3 * np.sin(3 * x) * np.cos(7 * t), tip_load=lambda t: 1e-4 * t),
    "no-tip": dict(p=dict(H=0.0, stretching=False)),
    "ramp": dict(p={}, ramp=(60e-9, 40e-9)),
}


@pytest.mark.parametrize("case", sorted(BLOCK_CASES))
def test_energy_block_against_the_energies_written_out_state_by_state(case):
    # the reference: each term of deafm_fe.energy's docstring from the system's own operators at
    # one state (sparse M and K_b, the field's slope at the Gauss points, the tip law through
    # tip_terms / tip_energy, the hooks' and base's applied force)
    from deafm_fe.energy import energy_block

    c = dict(BLOCK_CASES[case])
    fe = BeamFE(presets.paper(**c.pop("p")), 6, **{k: v for k, v in c.items() if k != "ramp"})
    s = fe.system
    if "ramp" in c:
        s = transient._ramped(s, c["ramp"], 2.0, 0.165e-9 / s.params.L)  # gc nondimensional
    rng = np.random.default_rng(3)
    m = 9
    U = 1e-5 * rng.standard_normal((m, s.n))
    V = 1e-3 * rng.standard_normal((m, s.n))
    t = np.linspace(0.0, 2.0, m)
    blk = energy_block(s, t, U, V)
    ops = s.ops
    for i in range(m):
        u, v, ti = U[i], V[i], t[i]
        w1q = ops.at_points(u, 1)
        int_w1sq = float(np.sum(ops.dx * w1q * w1q))
        rate = s.separation_rate() - s.base_rate(ti)
        load = float(s.applied_force(ti) @ v) if s.has_applied else 0.0
        if s.has_tip and rate != 0.0:
            load += s.tip_terms(u, ti)[1] * rate
        ref = {"kinetic": 0.5 * float(v @ (s.M @ v)), "bending": 0.5 * float(u @ (s.K_bend @ u)),
               "stretching": s.beta1 / 12.0 * float(np.sum(ops.dx * w1q**4)),
               "electric": -0.5 * s.beta2 * s.voltage(ti) * int_w1sq, "tip": s.tip_energy(u, ti),
               "_int_w1sq": int_w1sq, "power_damping": s.c * float(v @ (s.M @ v)),
               "power_voltage": -0.5 * s.beta2 * float(s.nd.voltage_rate(ti)) * int_w1sq, "power_load": load}
        for key, val in ref.items():
            # the same formula summed in another order: a few eps of the summands' size
            assert blk[key][i] == pytest.approx(val, rel=1e-12, abs=1e-300), (key, i)


def test_progress_is_reported_through_the_compiled_run(monkeypatch):
    make, t_end, kw = CASES["paper"]
    seen = []
    monkeypatch.setattr(transient, "_CHUNK_STEPS", 16)
    tr = make().simulate(t_end, energy=False, progress=seen.append, **kw)
    assert tr.status == 0
    assert seen == sorted(seen) and seen[-1] == pytest.approx(1.0) and len(seen) >= tr.info["n_steps"] // 16


def test_run_compiled_refuses_what_it_does_not_cover():
    fe = BeamFE(presets.paper(), 4, load=lambda x, t: 0.0 * x)
    ga = GeneralizedAlpha(fe.system)
    z = np.zeros(fe.system.n)
    with pytest.raises(ValueError, match="no load hooks"):
        ga.run_compiled(z, z, z, 0, 3, 1e-3, 1.0, [0.0], 1e-3, z)

@pytest.mark.parametrize("n, pivoting", [(4, True), (13, True), (64, True), (64, False), (201, True)])
def test_band_solve_against_dense_lu(n, pivoting):
    # the hand-written banded LU (kl = ku = 3, partial pivoting) against numpy's dense solve: random
    # bands, diagonally dominant (no interchange) or with small diagonals (interchanges at most steps)
    from deafm_fe.compiled import _band_solve

    rng = np.random.default_rng(n + pivoting)
    A = np.zeros((n, n))
    for d in range(-3, 4):
        A += np.diag(rng.standard_normal(n - abs(d)), d)
    if pivoting:
        A[np.arange(n), np.arange(n)] *= 1e-3
    else:
        A += np.diag(10.0 + np.abs(A).sum(axis=1))
    JT = np.zeros((n, 10))
    for i in range(n):
        for j in range(max(0, i - 3), min(n, i + 4)):
            JT[j, 6 + i - j] = A[i, j]
    # the fill-in columns are never read before the first interchange, which zeroes them (and
    # without one the back substitution uses bandwidth ku = 3): NaN there must not reach x
    JT[:, :3] = np.nan
    b = rng.standard_normal(n)
    x = b.copy()
    piv = np.empty(n, dtype=np.int64)
    assert _band_solve(JT, x, piv) == 0
    ref = np.linalg.solve(A, b)
    # backward-stable both: the difference is round-off times the condition number
    assert np.max(np.abs(x - ref)) <= 1e-12 * np.linalg.cond(A) * np.max(np.abs(ref))
    assert (np.any(piv != np.arange(n))) == pivoting


def test_band_solve_reports_a_zero_pivot():
    from deafm_fe.compiled import _band_solve

    JT = np.zeros((5, 10))
    JT[:, 6] = [1.0, 2.0, 0.0, 1.0, 1.0]
    x = np.ones(5)
    assert _band_solve(JT, x, np.empty(5, dtype=np.int64)) == 3  # the third pivot (k = 2) is zero
