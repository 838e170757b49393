"""Review: every public ROM verb refuses bad input with a ValueError that names the argument."""

import numpy as np
import pytest

from deafm import presets

from deafm_rom import ROM
from deafm_rom.multiple_scales import backbone, free_vibration, kappa


@pytest.fixture(scope="module")
def rom():
    return ROM(presets.paper())


@pytest.fixture(scope="module")
def rom3():
    return ROM(presets.paper(), n_modes=3)


@pytest.mark.parametrize("t_end", [0.0, -1.0, float("inf"), float("nan"), True, "1", None])
def test_simulate_rejects_bad_t_end(rom, t_end):
    with pytest.raises(ValueError, match="t_end"):
        rom.simulate(t_end, W0=1e-4)


@pytest.mark.parametrize("kw, name", [
    (dict(W0="abc"), "W0"), (dict(W0=float("nan")), "W0"), (dict(W0=[[1e-4]]), "W0"),
    (dict(Wdot0=[0.0, 1.0]), "Wdot0"), (dict(Wdot0=float("-inf")), "Wdot0"),
    (dict(method="bdf"), "method"), (dict(method=None), "method"), (dict(model="Full"), "model"),
    (dict(rtol=1e-16), "rtol"), (dict(rtol=float("nan")), "rtol"), (dict(atol=float("inf")), "atol"),
    (dict(t_eval=[0.0, float("nan")]), "t_eval"), (dict(t_eval=[]), "t_eval"),
    (dict(t_eval=[0.0, 2.0]), "t_eval"), (dict(t_eval=[-0.1, 0.5]), "t_eval"), (dict(t_eval="x"), "t_eval"),
    (dict(max_step=True), "max_step"), (dict(max_step=float("nan")), "max_step"),
    (dict(contact_gap=True), "contact_gap"), (dict(contact_gap=float("nan")), "contact_gap"),
    (dict(model="cubic", keep_vac2="yes"), "keep_vac2"), (dict(keep_constant=True), "keep_constant"),
])
def test_simulate_rejects_bad_options(rom, kw, name):
    args = dict(W0=1e-4)
    args.update(kw)
    with pytest.raises(ValueError, match=name):
        rom.simulate(1.0, **args)


@pytest.mark.parametrize("W0, Wdot0, name", [
    ([1e-4, 0.0], 0.0, "W0"), ([1e-4, 0.0, 0.0, 0.0], 0.0, "W0"), (np.zeros((3, 1)), 0.0, "W0"),
    (1e-4, [0.0, 0.0], "Wdot0"), (1e-4, np.zeros(4), "Wdot0"),
])
def test_simulate_rejects_modal_arrays_of_the_wrong_size(rom3, W0, Wdot0, name):
    with pytest.raises(ValueError, match=rf"{name} must be .* 3 modal values"):
        rom3.simulate(1.0, W0=W0, Wdot0=Wdot0)


def test_simulate_scalar_initial_state_sets_mode_one(rom3):
    # documented convenience: a scalar W0 is mode 1, the others start at rest at 0
    tr = rom3.simulate(0.01, W0=1e-4, t_eval=3, method="LSODA", rtol=1e-8)
    np.testing.assert_array_equal(tr.Q[:, 0], [1e-4, 0.0, 0.0])


@pytest.mark.parametrize("kw, name", [
    (dict(n=0), "n"), (dict(n=1), "n"), (dict(n=1.5), "n"), (dict(n=True), "n"),
    (dict(a=[]), "a"), (dict(a=[[1e-6]]), "a"), (dict(a=[0.0, 1e-6]), "a"), (dict(a=[float("nan")]), "a"),
    (dict(a=[1.0]), "peak amplitude"), (dict(a="x"), "a"), (dict(printed="yes"), "printed"),
])
def test_frequency_response_rejects_bad_ranges(kw, name):
    rom = ROM(presets.paper(phi_ac=20.0, c=0.1))
    with pytest.raises(ValueError, match=name):
        rom.multiple_scales_response(**kw)


def test_undamped_frequency_response_has_no_infinite_peak():
    fr = ROM(presets.paper(phi_ac=20.0, c=0.0)).multiple_scales_response(n=20)
    assert fr.info["a_max"] is None and np.all(np.isfinite(fr.sigma)) and np.all(np.isfinite(fr.a))


@pytest.mark.parametrize("Z", [[], [5e-9], 5e-9, [[1e-9, 5e-9]], [0.0, 5e-9], [-1e-9, 5e-9],
                               [1e-9, float("inf")], [float("nan"), 5e-9], ["a", "b"], None])
def test_static_curve_rejects_bad_Z(Z):
    with pytest.raises(ValueError, match="Z must be"):
        ROM(presets.ref42()).static_curve(Z)


@pytest.mark.parametrize("gap", [True, 0.0, -1e-10, float("nan"), 6e-9])
def test_static_curve_rejects_bad_contact_gap(gap):
    with pytest.raises(ValueError, match="contact_gap"):
        ROM(presets.ref42()).static_curve([1e-9, 5e-9], contact_gap=gap)


def test_equilibrium_and_frequencies_reject_bad_arguments(rom):
    for kw, name in ((dict(tol=0.0), "tol"), (dict(tol=float("nan")), "tol"), (dict(max_iter=0), "max_iter"),
                     (dict(max_iter=2.5), "max_iter"), (dict(guess="x"), "guess"), (dict(guess=[0.0, 0.0]), "guess")):
        with pytest.raises(ValueError, match=name):
            rom.equilibrium(**kw)
    with pytest.raises(ValueError, match="about must be"):
        rom.frequencies(about=[0.0, 0.0])
    with pytest.raises(ValueError, match="sample"):
        rom.frequencies(about=[rom.nd.Z / rom.p[0]])  # tip = phi_1(1) W = Z: on the sample


def test_multiple_scales_refuse_non_finite_input():
    with pytest.raises(ValueError, match="a must be finite"):
        backbone([1e-4, float("nan")], 41.0, 0.04, -1e8)
    with pytest.raises(ValueError, match="t must be finite"):
        free_vibration([0.0, float("inf")], 1e-4, 0.0, 41.0, 0.04, -1e8)
    with pytest.raises(ValueError, match="a0"):
        free_vibration([0.0], float("nan"), 0.0, 41.0, 0.04, -1e8)
    with pytest.raises(ValueError, match="alpha_q"):
        kappa(41.0, float("nan"), -1e8)


def test_deflection_checks_and_tip_value(rom):
    # g(1) = 0 (Eq. 23), so w(1) is phi_1(1) W = -2 W exactly (docs/reference.md#mode-shapes)
    assert rom.deflection([1.0], u=[1e-4])[0] == pytest.approx(-2e-4, rel=1e-12)
    for x, W, name in (([0.5], [1e-4, 0.0], "u"), ([0.5], ["a"], "u"), ([1.5], [1e-4], "x"),
                       ([float("nan")], [1e-4], "x"), (["a"], [1e-4], "x")):
        with pytest.raises(ValueError, match=name):
            rom.deflection(x, u=W)


def test_static_curve_without_a_starting_equilibrium():
    # paper preset, one mode: the jump-to-contact fold is at Z* = 1.94 nm; from Z <= 1 nm there is
    # no equilibrium to start from -> ValueError naming Z (not a ContinuationError from deep inside)
    with pytest.raises(ValueError, match="Z: no equilibrium"):
        ROM(presets.paper()).static_curve([0.5e-9, 1e-9])
