"""The ROM validity atlas (deafm.atlas, ``deafm atlas``) on tiny grids: the map's layout, its values
against the direct model calls and the exact beam, resume after a kill, --grid, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

import deafm
from deafm import presets
from deafm.atlas.maps import MAPS, resolve_axes
from deafm.sweeps.executors import SerialExecutor
from deafm.sweeps.models import build_model

# phi_dc and Z given in SI: no critical-voltage and no jump-in sweeps, 4 physical points
TINY = ["formulation=paper,variational", "phi_dc=0,100", "Z=60e-9,120e-9", "n_modes=1,2"]
MESHES = (4, 8)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("atlas") / "tiny"
    with np.errstate(all="raise"):
        res = deafm.atlas(out, only="linear", grid=TINY, meshes=MESHES, max_elements=MESHES[1], report=False,
                          progress=None)
    return out, res


def test_linear_dims_variables_units(tiny):
    out, res = tiny
    ds = deafm.sweeps.load(out / "linear.nc")
    assert dict(ds.sizes) == {"formulation": 2, "phi_dc": 2, "Z": 2, "n_modes": 2}
    phys = ("formulation", "phi_dc", "Z")
    for q in ("omega1", "omega2"):
        assert ds[f"fe_{q}"].dims == phys and ds[f"fe_err_est_{q}"].dims == phys
        assert ds[f"rom_{q}"].dims == phys + ("n_modes",) and ds[f"rel_err_{q}"].dims == phys + ("n_modes",)
        assert ds[f"fe_{q}"].attrs["units"] == "1"
    assert ds.fe_tip_m.attrs["units"] == "m" and ds.rom_tip_m.attrs["units"] == "m"
    assert ds.fe_f1_Hz.attrs["units"] == "Hz"
    assert ds.Z.attrs["units"] == "m" and ds.phi_dc.attrs["units"] == "V"
    assert ds.attrs["fe_meshes"].tolist() == list(MESHES) and ds.attrs["tol"] == 0.01
    assert (ds.fe_status.values == "ok").all() and (ds.rom_status.values == "ok").all()
    # one mode has no second frequency: NaN there and nowhere else, with the flag beside it
    assert ds.rom_has_omega2.values.tolist() == [False, True]
    assert np.isnan(ds.rom_omega2.sel(n_modes=1)).all() and np.isfinite(ds.rom_omega2.sel(n_modes=2)).all()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["maps"]["linear"]["dims"] == {"formulation": 2, "phi_dc": 2, "Z": 2, "n_modes": 2}
    assert summary["maps"]["linear"]["findings"]["omega2"]["n_modes_first"] == 2


def test_values_equal_the_direct_model_calls(tiny):
    ds = tiny[1].maps["linear"]
    p = presets.paper(phi_dc=100.0, Z=120e-9)
    fe = build_model("fe", p, n_elements=MESHES[1], formulation="variational")
    rom = build_model("rom", p, n_modes=2, formulation="variational")
    pt = ds.sel(formulation="variational", phi_dc=100.0, Z=120e-9)
    om_fe, om_rom = fe.frequencies(2), rom.frequencies(2)
    assert float(pt.fe_omega1) == om_fe[0] and float(pt.fe_omega2) == om_fe[1]
    assert float(pt.rom_omega1.sel(n_modes=2)) == om_rom[0]
    assert float(pt.fe_tip_m) == fe.equilibrium().tip
    assert float(pt.rom_tip_m.sel(n_modes=2)) == rom.equilibrium().tip
    assert float(pt.rel_err_omega1.sel(n_modes=2)) == om_rom[0] / om_fe[0] - 1.0


def test_fe_error_estimate_against_the_exact_beam(tiny):
    """The exact beam-column characteristic equation (verification.references, derivation 1) with
    the linearised tip spring: at 4/8 elements the Richardson estimate is the FE's true error to
    2-11 % (measured ratios 1.020-1.024 for omega1, 1.105 for omega2 at every point)."""
    from deafm_verify.cases._common import linear_loads
    from deafm_verify.references import beam_frequencies

    ds = tiny[1].maps["linear"]
    for form in ("paper", "variational"):
        for phi in (0.0, 100.0):
            for Z in (60e-9, 120e-9):
                nd = presets.paper(phi_dc=phi, Z=Z).nondim
                P, k, _ = linear_loads(nd)
                exact = beam_frequencies(2, P, nd.eta, k, form)
                pt = ds.sel(formulation=form, phi_dc=phi, Z=Z)
                for q, ex in (("omega1", exact[0]), ("omega2", exact[1])):
                    ratio = abs(float(pt[f"fe_{q}"]) / ex - 1.0) / float(pt[f"fe_err_est_{q}"])
                    assert 0.95 <= ratio <= 1.2, (form, phi, Z, q, ratio)
    # the two-mode ROM of the unloaded beam is its exact first mode up to the tip spring's
    # coupling: 8.6e-11 measured at Z = 60 nm (1.4e-12 at 120 nm)
    nd = presets.paper(phi_dc=0.0, Z=60e-9).nondim
    P, k, _ = linear_loads(nd)
    rom = float(ds.rom_omega1.sel(formulation="paper", phi_dc=0.0, Z=60e-9, n_modes=2))
    assert abs(rom / beam_frequencies(1, P, nd.eta, k, "paper")[0] - 1.0) < 5e-10


def test_trust_region_and_modes_needed(tiny):
    ds = tiny[1].maps["linear"]
    err = np.abs(ds.rel_err_omega1.values)
    need = ds.modes_needed_omega1.values
    first = np.where(err[..., 0] <= 0.01, 1, np.where(err[..., 1] <= 0.01, 2, 0))
    assert (need == first).all()
    res = deafm.atlas(None, grid=TINY, meshes=MESHES, tol=1e-5, report=False, progress=None,
                      only="linear").maps["linear"]
    # at 100 V the one-mode omega1 error is 3.6e-5 to 4.0e-5 (> 1e-5): one mode is not enough there
    assert (res.modes_needed_omega1.sel(phi_dc=100.0).values != 1).all()


class _KilledAfter(SerialExecutor):
    """An executor whose process 'dies' (KeyboardInterrupt) after ``n`` points in all."""

    def __init__(self, n):
        self.left = n

    def imap(self, fn, jobs):
        for k, args in enumerate(jobs):
            if self.left == 0:
                raise KeyboardInterrupt("simulated kill")
            self.left -= 1
            yield k, fn(*args)


def test_resume_after_a_kill_recomputes_only_the_missing_points(tmp_path):
    grid = ["formulation=variational", "phi_dc=0,100", "Z=60e-9", "n_modes=1,2"]
    with pytest.raises(KeyboardInterrupt):
        deafm.atlas(tmp_path, only="linear", grid=grid, meshes=MESHES, report=False, progress=None,
                    executor=_KilledAfter(5))
    assert not (tmp_path / "linear.nc").exists()
    res = deafm.atlas(tmp_path, only="linear", grid=grid, meshes=MESHES, report=False, progress=None)
    stages = res.summary["maps"]["linear"]["sweeps"]
    total = sum(s["n_points"] for s in stages)
    assert sum(s["reused"] for s in stages) == 5
    assert sum(s["computed"] for s in stages) == total - 5
    again = deafm.atlas(tmp_path, only="linear", grid=grid, meshes=MESHES, report=False, progress=None)
    assert sum(s["computed"] for s in again.summary["maps"]["linear"]["sweeps"]) == 0
    assert again.maps["linear"].equals(res.maps["linear"])


def test_grid_override_replaces_and_adds_axes():
    base = presets.paper()
    axes, modes = resolve_axes(MAPS["linear"], base, True, ["phi_dc=0:100:3", "H=1e-19,3e-19", "n_modes=1,8"])
    keys = [k for k, _ in axes]
    assert keys == ["formulation", "phi_dc", "H", "Z"] and modes == (1, 8)
    assert dict(axes)["phi_dc"].tolist() == [0.0, 50.0, 100.0]
    axes, _ = resolve_axes(MAPS["linear"], base, False, ["phi_frac=0,0.5", "formulation=paper"])
    assert dict(axes)["phi_frac"].tolist() == [0.0, 0.5] and dict(axes)["formulation"].tolist() == ["paper"]
    assert dict(axes)["Z"] is None  # still the map's own: from the jump-in to 10 Z


@pytest.mark.parametrize("kwargs, name", [
    ({"tol": 0.0}, "--tol"), ({"tol": float("nan")}, "--tol"), ({"only": "nonlinear"}, "--only"),
    ({"meshes": (8, 8)}, "--meshes"), ({"meshes": "8"}, "--meshes"), ({"max_elements": 16}, "--max-elements"),
    ({"grid": ["Zeta=1,2"]}, "--grid key 'Zeta'"), ({"grid": ["phi_frac=0,1"]}, "--grid phi_frac"),
    ({"grid": ["n_elements=4,8"]}, "--meshes"), ({"grid": ["Z=-1,2"]}, "Z"),
    ({"grid": ["Z=1e-8", "Z=2e-8"]}, "given twice"), ({"grid": ["formulation=exact"]}, "formulation"),
])
def test_bad_input_names_the_option(tmp_path, kwargs, name):
    with pytest.raises(ValueError, match=name):
        deafm.atlas(tmp_path / "never", progress=None, report=False, **kwargs)
    assert not (tmp_path / "never").exists()


def test_command_line_writes_the_report(tmp_path):
    from deafm.cli import main

    out = tmp_path / "cli"
    rc = main(["atlas", "--out", str(out), "--only", "linear", "--grid", "formulation=variational", "--grid", "phi_dc=0,100",
               "--grid", "Z=60e-9", "--grid", "n_modes=1,2", "--meshes", "4,8", "--quiet"])
    assert rc == 0
    assert {p.name for p in out.iterdir()} >= {"linear.nc", "summary.json", "index.html", "linear_omega1.png"}
    html = (out / "index.html").read_text()
    assert "linear_omega1.png" in html and "http" not in html.replace("http-equiv", "")  # offline
    assert main(["atlas", "--out", str(out), "--tol", "1.5"]) == 2


def test_static_jump_in_against_the_closed_form():
    """Without stretching the beam is linear up to the tip force: the jump to contact is the
    closed form of references.ref42_fold, Z* = 1.5 (2 eta3 / (3 eta))^(1/3) L (Section 7).
    Measured: FE at 8 elements 1.8e-14 (Z*) and 1.2e-13 (gap) off, with an estimate of 1e-15
    (cubic Hermite elements hold the cubic static solution exactly); the one-mode ROM -1.3077e-2
    (the 1.3 % of Fig. 12)."""
    from deafm_verify.references import ref42_fold

    base = presets.paper(stretching=False)
    with np.errstate(all="raise"):
        res = deafm.atlas(None, base=base, only="static", quick=True, meshes=MESHES, report=False, progress=None,
                          grid=["formulation=variational", "phi_dc=0", "H=2.96e-19", "n_modes=1,2"])
    ds = res.maps["static"]
    assert set(ds.sizes) == {"formulation", "phi_dc", "H", "ell", "n_modes"}
    assert ds.fe_jump_in_Z_m.attrs["units"] == "m" and ds.rel_err_jump_in_Z.dims[-1] == "n_modes"
    nd = base.nondim
    z_star, gap_star = (v * base.L for v in ref42_fold(nd.eta, nd.eta3))
    pt = ds.isel(formulation=0, phi_dc=0, H=0, ell=0)
    assert abs(float(pt.fe_jump_in_Z_m) / z_star - 1.0) < 1e-12
    assert abs(float(pt.fe_jump_in_gap_m) / gap_star - 1.0) < 1e-12
    assert float(pt.fe_err_est_jump_in_Z) < 1e-13
    assert -0.0132 < float(pt.rom_jump_in_Z_m.sel(n_modes=1)) / z_star - 1.0 < -0.0129
    assert int(pt.modes_needed_jump_in_Z) == 2


def test_another_grid_in_the_same_folder_and_another_tol(tmp_path):
    grid = ["formulation=variational", "phi_dc=0,100", "Z=60e-9", "n_modes=1"]
    deafm.atlas(tmp_path, only="linear", grid=grid, meshes=MESHES, report=False, progress=None)
    other = deafm.atlas(tmp_path, only="linear", grid=grid[:-1] + ["n_modes=2"], meshes=MESHES, report=False,
                        progress=None)
    assert sum(s["reused"] for s in other.summary["maps"]["linear"]["sweeps"]) == 0
    # no refinement (max_elements = the finer mesh): a new tol only rereads the journals
    deafm.atlas(tmp_path, only="linear", grid=grid, meshes=MESHES, max_elements=8, report=False, progress=None)
    retol = deafm.atlas(tmp_path, only="linear", grid=grid, meshes=MESHES, max_elements=8, tol=1e-6, report=False,
                        progress=None)
    assert sum(s["computed"] for s in retol.summary["maps"]["linear"]["sweeps"]) == 0
    assert retol.maps["linear"].modes_needed_omega1.attrs["tol"] == 1e-6
    assert len(list((tmp_path / "work").iterdir())) == 3


def test_fe_refinement_stops_at_the_round_off_floor():
    """From 4/8 elements a point is refined (doubling) while its FE estimate does not resolve the
    ROM error it judges. At 0 V the FE's omega1 error against the exact beam is 9.2e-9 at 32
    elements and 1.5e-7 at 64 (round-off, growing as h^-4): the 32 -> 64 step does not converge and
    the point keeps 32 elements, marked; at 100 V 32 elements resolve what they judge."""
    grid = ["formulation=variational", "phi_dc=0,100", "Z=60e-9", "n_modes=1,2"]
    ds = deafm.atlas(None, only="linear", grid=grid, meshes=MESHES, max_elements=128, report=False,
                     progress=None).maps["linear"]
    assert ds.fe_n_elements.values.ravel().tolist() == [32, 32]
    assert ds.fe_round_off_floor.values.ravel().tolist() == [True, False]
    fe = build_model("fe", presets.paper(phi_dc=100.0), n_elements=32, formulation="variational")
    assert float(ds.fe_omega1.sel(phi_dc=100.0).squeeze()) == fe.frequencies(2)[0]
    assert ds.fe_resolved_omega1.values.all()
    # omega2 at 32 elements (estimate 3.2e-7) cannot judge the 2-mode ROM's 2.7e-8 at 0 V: marked, not hidden
    assert not bool(ds.fe_resolved_omega2.sel(phi_dc=0.0, n_modes=2).squeeze())


def test_a_point_inside_the_jump_to_contact_is_marked_with_its_reason():
    """Z = 1.5 nm is inside the jump to contact at 0 V (Z* = 1.99 nm): no equilibrium on either
    model, NaN values, the status and the model's message kept; the other point is computed."""
    grid = ["formulation=variational", "phi_dc=0", "Z=1.5e-9,60e-9", "n_modes=1"]
    ds = deafm.atlas(None, only="linear", grid=grid, meshes=MESHES, max_elements=8, report=False,
                     progress=None).maps["linear"]
    inside = ds.sel(Z=1.5e-9).squeeze()
    assert str(inside.fe_status.values) == "no_equilibrium" and "fold" in str(inside.fe_message.values)
    assert str(inside.rom_status.values) == "no_equilibrium"
    assert np.isnan(float(inside.fe_omega1)) and np.isnan(float(inside.rel_err_omega1))
    assert int(inside.modes_needed_omega1) == -1
    outside = ds.sel(Z=60e-9).squeeze()
    assert str(outside.fe_status.values) == "ok" and np.isfinite(float(outside.rel_err_omega1))


@pytest.mark.slow
def test_local_processes_and_dask_give_the_bitwise_same_maps():
    """The atlas on 2 spawned processes and on a 2-worker Dask LocalCluster equals the serial one
    bitwise (slow: the workers' start-up is 2-5 s)."""
    from deafm.sweeps.executors import DaskExecutor, ProcessExecutor

    kw = dict(only="linear", grid=["formulation=paper,variational", "phi_dc=0,300", "Z=5e-9,60e-9", "n_modes=1,2"],
              meshes=MESHES, report=False, progress=None)
    serial = deafm.atlas(None, **kw).maps["linear"]
    with ProcessExecutor(2) as ex:
        procs = deafm.atlas(None, executor=ex, **kw).maps["linear"]
    ex = DaskExecutor(n_workers=2)
    try:
        dask = deafm.atlas(None, executor=ex, **kw).maps["linear"]
    finally:
        ex.close()
    assert serial.identical(procs) and serial.identical(dask)
