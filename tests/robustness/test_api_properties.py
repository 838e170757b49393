"""Property tests over the public entry points of ROM and BeamFE (issue 9): every call ends in a
clean ValueError naming what is wrong, a SolverError carrying diagnostics, or a finite result that
satisfies the basic invariants (gap > 0 until a contact event, a run that reports status 0 reached
t_end, frequencies real where the equilibrium is reported stable).

Tiny meshes and short runs; ``--hypothesis-profile=thorough`` tries more examples."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from deafm import presets
from deafm.errors import SolverError
from deafm.results import Equilibrium, Trajectory
from deafm_fe import BeamFE
from deafm_rom import ROM

BASE = presets.paper()

# odd values a careless or hostile caller passes: numbers of every size and sign, NaN, inf, wrong types
odd = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-10**6, 10**6),
    st.sampled_from([None, "1", "x", True, [], [1.0, 2.0], {}]),
)
small_positive = st.floats(1e-3, 3.0)
# physical variations of the preset that keep it a valid Params most of the time
params = st.builds(
    lambda z, phi, h: BASE.replace(Z=z, phi_dc=phi, H=h * BASE.H),
    z=st.floats(0.5e-9, 200e-9), phi=st.one_of(st.just(0.0), st.floats(1e-3, 2000.0)), h=st.sampled_from([0.0, 1.0, 10.0]))


def short_or_invalid(t_end, limit) -> bool:
    """A t_end worth running here: anything the entry point must refuse (NaN, inf, <= 0, wrong
    types) or a valid one up to ``limit``. A valid long run is a cost, not a robustness question:
    odd values such as 108, 1957 or 6e16 kept the ROM's BDF/Radau/LSODA busy for minutes to
    forever (one hung the default run for 17 minutes)."""
    return not isinstance(t_end, (int, float)) or isinstance(t_end, bool) or not t_end > limit


def outcome(call):
    """Run ``call``; return the result, or None for an acceptable failure (asserted clean).
    Underflow to zero is benign and allowed here; overflow, invalid and divide still raise."""
    try:
        with np.errstate(under="ignore"):
            return call()
    except ValueError as exc:
        msg = str(exc)
        assert msg and ("must" in msg or "got" in msg or "exceeds" in msg or "cannot" in msg), msg
        return None
    except SolverError as exc:
        assert str(exc) and isinstance(exc.diagnostics, dict), exc
        return None


def check_equilibrium(model, eq):
    assert isinstance(eq, Equilibrium)
    assert np.all(np.isfinite(eq.u)) and math.isfinite(eq.tip) and math.isfinite(eq.gap)
    if model.params.H > 0:
        assert eq.gap > 0
    if eq.stable:
        om = model.frequencies(1, about=eq.u)
        assert not np.iscomplexobj(om) and om[0] > 0, om


def check_trajectory(tr, t_end, contact_gap):
    assert isinstance(tr, Trajectory)
    assert tr.status in (-1, 0, 1)
    assert np.all(np.isfinite(tr.t)) and np.all(np.diff(tr.t) >= 0)
    if tr.status == 0:
        assert tr.t[-1] == pytest.approx(t_end, rel=1e-12)
    if tr.status == 1:
        assert tr.event is not None and tr.event.kind in ("contact", "divergence") and tr.message
    if tr.event is None or tr.event.kind != "contact":
        assert np.all(tr.gap > contact_gap * (1 - 1e-9)), tr.gap.min()
    else:
        # the run stops at the event with a positive gap. (Its location is to solver precision
        # for sane starts -- 1e-6 relative in tests/rom -- but not for absurd ones: Wdot0 = -1e12
        # gave the event at a gap of 1.0e-8 m instead of 1.65e-10 m, BDF's dense output at steps
        # of 1e-18; not asserted here.)
        assert np.all(tr.gap > 0) and tr.event.gap > 0


# -- ROM ----------------------------------------------------------------------------------------

@given(p=params, n_modes=st.one_of(st.integers(1, 3), odd), formulation=st.sampled_from(["paper", "variational", "x"]))
def test_rom_construction_and_statics(p, n_modes, formulation):
    rom = outcome(lambda: ROM(p, n_modes=n_modes, formulation=formulation))
    if rom is None:
        return
    eq = outcome(rom.equilibrium)
    if eq is not None:
        check_equilibrium(rom, eq)
    om = outcome(lambda: rom.frequencies(1))
    if om is not None:
        assert np.all(np.isfinite(om))


@given(p=params, W0=st.one_of(st.floats(-2e-3, 2e-3), odd), Wdot0=st.one_of(st.just(0.0), st.floats(-1e-2, 1e-2), odd),
       t_end=st.one_of(small_positive, odd), method=st.sampled_from(["BDF", "Radau", "LSODA", "RK45"]),
       rtol=st.one_of(st.just(1e-8), odd))
def test_rom_simulate(p, W0, Wdot0, t_end, method, rtol):
    assume(short_or_invalid(t_end, 3.0))  # small_positive's range
    rom = outcome(lambda: ROM(p))
    if rom is None:
        return
    tr = outcome(lambda: rom.simulate(t_end, W0=W0, Wdot0=Wdot0, method=method, rtol=rtol))
    if tr is not None:
        check_trajectory(tr, float(t_end), 1.65e-10)


@given(a=st.one_of(st.lists(st.floats(0.0, 1e-3), min_size=1, max_size=4), odd), a0=st.one_of(st.floats(0, 1e-3), odd),
       printed=st.one_of(st.booleans(), odd))
def test_rom_multiple_scales(a, a0, printed):
    rom = ROM(BASE)
    om = outcome(lambda: rom.backbone(a))
    if om is not None:
        assert np.all(np.isfinite(om)) and np.all(np.asarray(om) > 0)
    fv = outcome(lambda: rom.free_vibration(np.linspace(0.0, 1.0, 5), a0))
    if fv is not None:
        assert np.all(np.isfinite(fv))
    fr = outcome(lambda: rom.multiple_scales_response(printed=printed))
    if fr is not None:
        assert all(np.all(np.isfinite(np.asarray(v, dtype=float))) for k, v in vars(fr).items()
                   if isinstance(v, np.ndarray) and v.dtype.kind == "f")


# -- FE -----------------------------------------------------------------------------------------

@given(p=params, n=st.one_of(st.integers(1, 6), odd), formulation=st.sampled_from(["paper", "variational"]),
       k=st.one_of(st.integers(1, 4), odd), x=st.one_of(st.floats(-0.5, 1.5), odd))
def test_fe_construction_statics_modes(p, n, formulation, k, x):
    fe = outcome(lambda: BeamFE(p, n_elements=n, formulation=formulation))
    if fe is None:
        return
    eq = outcome(fe.equilibrium)
    if eq is None:
        return
    check_equilibrium(fe, eq)
    om = outcome(lambda: fe.frequencies(k, about=eq.u))
    if om is not None:
        assert np.all(np.isfinite(om)) and len(om) == k
        if eq.stable:
            assert not np.iscomplexobj(om)
    w = outcome(lambda: fe.deflection(x, u=eq.u))
    if w is not None:
        assert np.all(np.isfinite(w))


@given(p=params, W0=st.one_of(st.floats(-2e-3, 2e-3), odd), t_end=st.one_of(st.floats(1e-3, 0.3), odd),
       scheme=st.sampled_from(["generalized-alpha", "Radau", "BDF"]),
       dt=st.one_of(st.none(), st.floats(1e-4, 0.05), odd), rho_inf=st.one_of(st.just(1.0), st.floats(0, 1), odd))
def test_fe_simulate(p, W0, t_end, scheme, dt, rho_inf):
    # Radau/BDF resolve the top modes of the 2-element mesh to rtol: about 4e4 steps per unit time
    # (measured), so a valid t_end of 92 is a run of hours -- a cost, not a robustness question
    assume(scheme == "generalized-alpha" or short_or_invalid(t_end, 0.5))
    fe = outcome(lambda: BeamFE(p, n_elements=2))
    if fe is None:
        return
    tr = outcome(lambda: fe.simulate(t_end, W0=W0, scheme=scheme, dt=dt, rho_inf=rho_inf, energy=False))
    if tr is not None:
        check_trajectory(tr, float(t_end), 1.65e-10)
