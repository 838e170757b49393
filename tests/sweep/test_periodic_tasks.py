"""The periodic sweep tasks (deafm.sweeps.periodic_tasks): each point is the model's own verb at the
point's parameters, branches padded with their length beside them, a chart row is the chart's row;
and where a closed form exists, the numbers against it."""

import math

import numpy as np
import pytest

from deafm import presets
from deafm.sweeps import ProcessExecutor, load, run_sweep, sweep
from deafm_fe import BeamFE
from deafm_rom import ROM

P = presets.paper().replace(c=0.1, phi_dc=100.0, phi_ac=20.0)


def _w1(p=P):
    return float(ROM(p, n_modes=1).frequencies(1)[0].real)


def test_periodic_orbit_points_are_the_models_orbits_at_the_points_omega():
    Om = [30.0, 41.0, 45.0, 0.0]
    ds = sweep("periodic_orbit", {"Omega": Om}, base=P, model="rom", options={"harmonics": 5}, progress=None)
    for k, om in enumerate(Om[:3]):
        o = ROM(P.replace(Omega=om), n_modes=1).periodic_orbit(om, harmonics=5)
        ob = o.observables()
        cell = ds.isel(Omega=k)
        assert cell.status == "ok"
        assert cell.amplitude == o.amplitude and cell.phase_deg == ob.phase_deg and cell.mean_deflection == ob.mean_m
        assert cell.max_multiplier == np.max(np.abs(o.multipliers)) and bool(cell.stable) == o.stable
        assert np.array_equal(cell.harmonic_amplitude, np.abs(o.harmonics))
    assert ds.harmonic_amplitude.sizes["harmonic"] == 6
    # Omega = 0 is no drive frequency: the point fails with the model's message, the others stand
    bad = ds.isel(Omega=3)
    assert bad.status == "failed" and "Omega must be" in str(bad.message.values) and np.isnan(bad.amplitude)


def test_fe_periodic_orbit_point():
    om = 41.0
    ds = sweep("periodic_orbit", {"Omega": [om]}, base=P, model="fe", model_options={"n_elements": 6},
               options={"harmonics": 3}, progress=None)
    o = BeamFE(P.replace(Omega=om), 6).periodic_orbit(om, harmonics=3)
    assert ds.status.item() == "ok" and ds.amplitude.item() == o.amplitude


def test_frequency_response_row_pads_the_branch_and_peaks_at_the_linear_resonance():
    opts = {"Omega_lo": 38.0, "Omega_hi": 44.0, "harmonics": 5, "max_points": 150}
    ds = sweep("frequency_response", {"phi_ac": [2.0, 20.0]}, base=P, model="rom", options=opts, progress=None)
    w1 = _w1()
    for k, phi in enumerate((2.0, 20.0)):
        cell = ds.isel(phi_ac=k)
        br = ROM(P.replace(phi_ac=phi), n_modes=1).frequency_response((38.0, 44.0), harmonics=5, max_points=150,
                                                                      switch=False)
        n = int(cell.n_points)
        assert n == len(br) and str(cell.end_reason.values) == br.end_reason
        assert np.array_equal(cell.Omega_branch[:n], br.Omega) and np.array_equal(cell.amplitude[:n], br.amplitude)
        assert np.isnan(cell.amplitude[n:]).all() and not cell.stable[n:].any()
        assert cell.peak_amplitude == np.max(br.amplitude)
        # a weak drive peaks at the linear frequency about the equilibrium: within the half-power
        # half-width c/2 of the damped resonance (c = 0.1 against Omega ~ 41; the branch's own
        # spacing, ds_max 0.02 of the range = 0.12, bounds the sampled peak's distance too)
        assert abs(float(cell.peak_Omega) - w1) <= 0.5 * P.c + 0.12
    assert (ds.n_folds == 0).all() and np.isnan(ds.fold_Omega).all()


def test_stability_chart_rows_are_the_charts_rows_and_the_undriven_row_decays_as_exp_of_minus_c_T_over_2():
    w1 = _w1()
    Om = np.linspace(1.5 * w1, 2.5 * w1, 24)
    rows = [0.0, 40.0, 80.0]
    opts = {"Omega_lo": float(Om[0]), "Omega_hi": float(Om[-1]), "n_Omega": 24}
    ds = sweep("stability_chart", {"phi_ac": rows}, base=P, model="rom", options=opts, progress=None)
    ch = ROM(P, n_modes=1).stability_chart(Omega=Om, phi_ac=rows)
    assert np.array_equal(ds.chart_Omega.values, Om)
    assert np.array_equal(ds.max_multiplier.values, ch.max_multiplier)  # rows are independent: bitwise
    assert np.array_equal(ds.unstable.values, ch.unstable)
    edges = sorted(float(pt[0]) for b in ch.boundaries for pt in b if pt[1] == 80.0)
    n = int(ds.n_edges.sel(phi_ac=80.0))
    assert n == len(edges) >= 2 and np.array_equal(ds.edge_Omega.sel(phi_ac=80.0)[:n], edges)
    assert set(ds.edge_kind.sel(phi_ac=80.0).values[:n]) == {"period-doubling"}  # near 2 w1
    # no AC drive: M q'' + c M q' + K q = 0 about the equilibrium, |mu| = exp(-c T / 2), T = 2 pi / Omega
    # (one mode, underdamped); the monodromy (Gauss, 64 steps, order 4) to ~1e-7
    closed = np.exp(-P.c * np.pi / Om)
    assert np.abs(ds.max_multiplier.sel(phi_ac=0.0).values - closed).max() <= 1e-6
    assert int(ds.n_edges.sel(phi_ac=0.0)) == 0


def test_approach_curve_point_has_the_curves_jump():
    p = presets.tapping()
    opts = {"Z_far": 3e-9, "Z_near": 1.5e-9, "harmonics": 7, "ds_max": 0.1, "max_points": 150}
    ds = sweep("approach_curve", {"force_law": ["dmt"]}, base=p, model="rom", options=opts, progress=None)
    ac = ROM(p).approach_curve((3e-9, 1.5e-9), harmonics=7, ds_max=0.1, max_points=150)
    cell = ds.isel(force_law=0)
    n = int(cell.n_points)
    assert n == len(ac) and ds.Z_branch.sizes["branch_point"] == 300
    assert np.array_equal(cell.Z_branch[:n], ac.Z) and np.array_equal(cell.amplitude[:n], ac.amplitude)
    assert (cell.branch[n:] == -1).all()
    assert int(cell.n_approach_jumps) == len(ac.approach.jumps) >= 1
    assert float(cell.approach_jump_Z) == ac.approach.jumps[0].Z
    assert int(cell.n_folds) == len(ac.folds)


@pytest.mark.parametrize("task, options, words", [
    ("frequency_response", {"Omega_hi": 44.0}, ["Omega_lo", "> 0", "None"]),
    ("frequency_response", {"Omega_lo": 44.0, "Omega_hi": 38.0}, ["Omega_lo < Omega_hi", "44.0"]),
    ("stability_chart", {"Omega_lo": 1.0, "Omega_hi": 2.0, "n_Omega": 1}, ["n_Omega", "[2, 100000]"]),
    ("approach_curve", {"Z_far": 1e-9, "Z_near": 2e-9}, ["Z_far > Z_near"]),
    ("periodic_orbit", {"method": "euler"}, ["method", "'hb' or 'shooting'", "euler"]),
    ("periodic_orbit", {"method": 3}, ["method", "3"]),
    ("verify", {}, ["verify", "not available", "deafm verify"]),
])
def test_bad_periodic_options_are_refused_before_any_point_runs(task, options, words, tmp_path):
    out = tmp_path / "x.nc"
    with pytest.raises(ValueError) as exc:
        sweep(task, {"phi_ac": [1.0]}, base=P, model="rom", options=options, out=out, progress=None)
    for w in words:
        assert w in str(exc.value)
    assert not out.exists() and not (tmp_path / "x.nc.points").exists()  # nothing half-written


def test_chart_rows_on_two_processes_equal_serial_and_round_trip_through_the_file(tmp_path):
    w1 = _w1()
    opts = {"Omega_lo": 1.8 * w1, "Omega_hi": 2.2 * w1, "n_Omega": 12}
    grid = {"phi_ac": [0.0, 60.0, 90.0]}
    serial = sweep("stability_chart", grid, base=P, model="rom", options=opts, progress=None)
    out = tmp_path / "chart.nc"
    with ProcessExecutor(2) as ex:
        ds, stats = run_sweep("stability_chart", grid, base=P, model="rom", options=opts, executor=ex, out=out,
                              progress=None)
    assert stats.computed == 3 and ds.identical(serial)
    back = load(out)
    assert back.identical(serial)
    assert back.chart_Omega.attrs["units"] == "1" and back.edge_kind.dtype.kind == "U"
    assert math.isclose(float(back.chart_Omega[0]), 1.8 * w1, rel_tol=0, abs_tol=0)


def test_command_line_chart_rows_with_a_string_option(tmp_path, capsys):
    from deafm.cli import main

    out = tmp_path / "rows.nc"
    code = main(["sweep", "stability_chart", "--model", "rom", "--set", "phi_dc=100", "--set", "c=0.1",
                 "--grid", "phi_ac=0,80", "--option", "Omega_lo=70", "--option", "Omega_hi=95",
                 "--option", "n_Omega=6", "--out", str(out)])
    assert code == 0 and "2 points: 2 computed" in capsys.readouterr().err
    ds = load(out)
    assert ds.max_multiplier.dims == ("phi_ac", "chart_Omega") and ds.max_multiplier.shape == (2, 6)
    code = main(["sweep", "periodic_orbit", "--model", "rom", "--set", "phi_dc=100", "--set", "Omega=41",
                 "--grid", "phi_ac=10,20", "--option", "method=shooting", "--option", "harmonics=3",
                 "--out", str(tmp_path / "orbits.nc")])
    assert code == 0
    ds = load(tmp_path / "orbits.nc")
    assert (ds.status == "ok").all() and ds.attrs["options"].count("shooting") == 1
