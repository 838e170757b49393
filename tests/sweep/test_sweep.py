"""The sweep engine (deafm.sweeps, issue 10): grids, labelling, failures, file round trip, journal
resume after a SIGKILL, and bitwise-identical Datasets across executors (serial, local processes,
a Dask LocalCluster with worker processes)."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from deafm import presets
from deafm.sweeps import ProcessExecutor, SerialExecutor, load, run_sweep, sweep
from deafm.sweeps.journal import journal_dir


def bitwise_equal(a, b) -> bool:
    """Same variables, coordinates, dims, attributes and bytes (NaN compares by its bit pattern)."""
    if set(a.variables) != set(b.variables) or a.attrs != b.attrs:
        return False
    for name in a.variables:
        x, y = a[name], b[name]
        if x.dims != y.dims or x.attrs != y.attrs:
            return False
        vx, vy = x.values, y.values
        if vx.dtype.kind in "OU" or vy.dtype.kind in "OU":
            if vx.astype(str).tolist() != vy.astype(str).tolist():
                return False
        elif vx.dtype != vy.dtype or vx.tobytes() != vy.tobytes():
            return False
    return True


# -- grids and bad input -----------------------------------------------------------------------
@pytest.mark.parametrize("grid, words", [
    ({"phi_dcc": [1.0]}, ["phi_dcc", "allowed"]),
    (["Z=1e-9:2e-9"], ["Z", "lo:hi:n"]),
    (["Z=1e-9:2e-9:1"], ["Z", "n must be"]),
    ({"Z": [-1.0, 1e-9]}, ["Z=-1.0", "> 0"]),
    ({"phi_dc": [1.0, 1.0]}, ["phi_dc", "repeat"]),
    ({"n_modes": [1, 1.5]}, ["n_modes", "integers"]),
    ({"n_elements": [4, 8]}, ["n_elements", "rom"]),
    ({}, ["at least one axis"]),
    ([{"Z": 1e-8}, {"phi_dc": 2.0}], ["point 1", "same keys"]),
])
def test_bad_grid_is_a_valueerror_naming_it(grid, words):
    with pytest.raises(ValueError) as exc:
        sweep("frequencies", grid, model="rom", progress=None)
    for w in words:
        assert w in str(exc.value)


@pytest.mark.parametrize("task, options, model, words", [
    ("frequencies", {"kk": 2}, "rom", ["'kk'", "allowed: k"]),
    ("frequencies", {"k": 0}, "rom", ["option k", ">= 1"]),
    ("simulate", {"t_end": -1}, "rom", ["t_end", "> 0"]),
    ("verify", {}, "rom", ["verify", "not available"]),
    ("critical_voltage", {}, "rom", ["critical_voltage", "rom"]),
    ("frequencies", {}, "nosuch", ["model", "nosuch", "rom"]),
])
def test_bad_task_option_or_model_is_a_valueerror(task, options, model, words):
    with pytest.raises(ValueError) as exc:
        sweep(task, {"phi_dc": [0.0]}, model=model, options=options, progress=None)
    for w in words:
        assert w in str(exc.value)


def test_values_sit_at_their_coordinates():
    # the Dataset's (phi_dc, Z) cell holds the model evaluated at those parameters (every cell
    # checked against a direct call: a transposed or shifted assembly would fail)
    from deafm_rom import ROM

    ds = sweep("frequencies", {"phi_dc": "0:150:4", "Z": [40e-9, 80e-9]}, model="rom", progress=None)
    assert ds.omega_re.dims == ("phi_dc", "Z", "mode")
    assert ds.phi_dc.values.tolist() == [0.0, 50.0, 100.0, 150.0]
    direct = ROM(presets.paper(phi_dc=100.0, Z=80e-9)).frequencies(1)[0]
    assert ds.omega_re.sel(phi_dc=100.0, Z=80e-9, mode=1).item() == direct
    for phi in ds.phi_dc.values:
        for Z in ds.Z.values:
            om = ROM(presets.paper(phi_dc=float(phi), Z=float(Z))).frequencies(1)[0]
            assert ds.omega_re.sel(phi_dc=phi, Z=Z, mode=1).item() == om
    assert len(set(ds.omega_re.values.ravel().tolist())) == 8  # the cells differ: the test can fail
    assert (ds.status == "ok").all()


def test_list_of_points_and_model_keys():
    pts = [{"n_modes": 1, "phi_dc": 0.0}, {"n_modes": 2, "phi_dc": 50.0}, {"n_modes": 3, "phi_dc": 0.0}]
    ds = sweep("equilibrium", pts, model="rom", progress=None)
    assert ds.tip.dims == ("point",)
    assert ds.n_modes.values.tolist() == [1, 2, 3]
    assert ds.tip.values[0] == 0.0 or ds.tip.values[0] > 0  # attraction pulls the tip towards the sample
    assert ds.tip.values[1] > ds.tip.values[0]  # the voltage adds compliance: a larger deflection


def test_failing_points_are_recorded_and_the_sweep_goes_on(tmp_path):
    # k = 2 frequencies need n_modes >= 2: the n_modes = 1 point fails, the others are computed
    out = tmp_path / "f.nc"
    ds, stats = run_sweep("frequencies", {"n_modes": [1, 2, 3]}, model="rom", options={"k": 2}, out=out,
                          progress=None)
    assert ds.status.values.tolist() == ["failed", "ok", "ok"]
    assert "ValueError" in ds.message.values[0] and "n_modes" in ds.message.values[0]
    assert np.all(np.isnan(ds.omega_re.values[0])) and np.all(np.isfinite(ds.omega_re.values[1:]))
    assert stats.failed == 1 and stats.computed == 3
    # a rerun reuses the failure; --retry-failed computes it again
    _, st2 = run_sweep("frequencies", {"n_modes": [1, 2, 3]}, model="rom", options={"k": 2}, out=out, progress=None)
    assert (st2.computed, st2.reused) == (0, 3)
    _, st3 = run_sweep("frequencies", {"n_modes": [1, 2, 3]}, model="rom", options={"k": 2}, out=out,
                       retry_failed=True, progress=None)
    assert (st3.computed, st3.reused) == (1, 2)


def test_dataset_round_trips_through_its_file(tmp_path):
    out = tmp_path / "rt.nc"
    ds = sweep("frequencies", {"formulation": ["paper", "variational"], "n_modes": [1, 2]}, model="rom",
               base=presets.paper(phi_dc=60.0), out=out, progress=None)
    back = load(out)
    assert back.identical(ds) and bitwise_equal(back, ds)
    assert back.formulation.values.tolist() == ["paper", "variational"]
    assert back.attrs["param_phi_dc"] == 60.0 and json.loads(back.attrs["params"])["phi_dc"] == 60.0
    assert back.attrs["version_deafm"] and back.attrs["task"] == "frequencies"
    assert back.omega_re.attrs["long_name"].startswith("linearised circular frequency")


def test_a_different_sweep_into_the_same_journal_is_refused(tmp_path):
    out = tmp_path / "j.nc"
    sweep("equilibrium", {"phi_dc": [0.0, 10.0]}, model="rom", out=out, progress=None)
    with pytest.raises(ValueError, match="different sweep"):
        sweep("equilibrium", {"phi_dc": [0.0, 20.0]}, model="rom", out=out, progress=None)


def test_local_processes_equal_serial_bitwise():
    grid = {"phi_dc": [0.0, 80.0], "n_elements": [2, 4]}
    ser = sweep("frequencies", grid, model="fe", options={"k": 2}, executor=SerialExecutor(), progress=None)
    ex = ProcessExecutor(2)
    try:
        par = sweep("frequencies", grid, model="fe", options={"k": 2}, executor=ex, progress=None)
    finally:
        ex.close()
    assert bitwise_equal(ser, par)


def test_dask_localcluster_equals_local_processes_bitwise():
    pytest.importorskip("distributed")
    from deafm.sweeps import DaskExecutor

    grid = {"Z": [50e-9, 70e-9], "n_elements": [2, 4]}
    ex = ProcessExecutor(2)
    try:
        loc = sweep("equilibrium", grid, model="fe", executor=ex, progress=None)
    finally:
        ex.close()
    dx = DaskExecutor(n_workers=2)
    try:
        assert dx.n_workers == 2
        pids = dx.client.run(os.getpid)
        assert len(set(pids.values())) == 2 and os.getpid() not in pids.values()  # real worker processes
        das = sweep("equilibrium", grid, model="fe", executor=dx, progress=None)
        # the executor layer itself: (position, result) pairs, a task's error raised, BLAS pinned
        import operator

        assert dict(dx.imap(operator.add, [(k, 10 * k) for k in range(6)])) == {k: 11 * k for k in range(6)}
        with pytest.raises(ZeroDivisionError):
            list(dx.imap(operator.truediv, [(1.0, 1.0), (1.0, 0.0)]))
        assert set(dx.client.run(os.environ.get, "OPENBLAS_NUM_THREADS").values()) == {"1"}
    finally:
        dx.close()
    assert bitwise_equal(loc, das)


_SUMMARY = re.compile(r"(\d+) points: (\d+) computed, (\d+) reused from an earlier run, (\d+) failed")


def test_a_killed_sweep_resumes_without_recomputing_or_losing_points(tmp_path):
    out = tmp_path / "k.nc"
    cmd = [sys.executable, "-m", "deafm.cli", "sweep", "simulate", "--model", "rom",
           "--grid", "phi_dc=0:90:10", "--option", "t_end=0.1", "--out", str(out), "--jobs", "2"]
    jdir = journal_dir(out)
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if jdir.exists() and len(list(jdir.glob("p*.npy"))) >= 3:
                break
            assert proc.poll() is None, "the sweep ended before it could be killed"
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGKILL)  # the command and its workers, mid-sweep
    finally:
        proc.wait()
    before = {p.name: p.read_bytes() for p in jdir.glob("p*.npy")}
    assert 3 <= len(before) < 10 and not out.exists()
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    n, computed, reused, failed = map(int, _SUMMARY.search(res.stderr).groups())
    assert (n, reused, computed, failed) == (10, len(before), 10 - len(before), 0)
    for name, data in before.items():  # what was stored is kept as it was: not computed again
        assert (jdir / name).read_bytes() == data
    assert len(list(jdir.glob("p*.npy"))) == 10
    ds = load(out)
    assert (ds.status == "ok").all() and ds.phi_dc.size == 10
    fresh = sweep("simulate", {"phi_dc": "0:90:10"}, model="rom", options={"t_end": 0.1}, progress=None)
    assert bitwise_equal(ds, fresh)


def test_command_line_sweep_gives_the_issue_dims(tmp_path, capsys):
    from deafm.cli import main

    out = tmp_path / "chart.nc"
    code = main(["sweep", "frequencies", "--model", "fe", "--set", "n_elements=2", "--grid", "phi_dc=0:200:3",
                 "--grid", "Z=40e-9:80e-9:2", "--option", "k=2", "--out", str(out), "--progress"])
    assert code == 0
    err = capsys.readouterr().err  # captured, not a terminal: the ETA lines by --progress
    assert "6 points: 6 computed, 0 reused from an earlier run, 0 failed" in err and "ETA" in err
    ds = load(out)
    assert ds.omega_re.dims == ("phi_dc", "Z", "mode") and ds.omega_re.shape == (3, 2, 2)
    assert json.loads(ds.attrs["model_keys"]) == {"n_elements": 2}
    assert main(["sweep", "frequencies", "--model", "fe", "--set", "n_elements=2", "--grid", "phi_dc=0:200:3",
                 "--grid", "Z=40e-9:80e-9:2", "--option", "k=2", "--out", str(out)]) == 0
    assert "0 computed, 6 reused" in capsys.readouterr().err


def test_command_line_points_file_and_errors(tmp_path, capsys):
    from deafm.cli import main

    pts = tmp_path / "pts.json"
    pts.write_text(json.dumps([{"phi_dc": 10.0, "Z": 50e-9}, {"phi_dc": 30.0, "Z": 70e-9}]))
    out = tmp_path / "p.nc"
    assert main(["sweep", "equilibrium", "--model", "rom", "--points", str(pts), "--out", str(out), "--quiet"]) == 0
    ds = load(out)
    assert ds.tip.dims == ("point",) and ds.Z.values.tolist() == [50e-9, 70e-9]
    assert main(["sweep", "equilibrium", "--model", "rom", "--out", str(out)]) == 2
    assert "--grid" in capsys.readouterr().err
    assert main(["sweep", "equilibrium", "--model", "rom", "--grid", "phi_dc=1,2", "--dask", "remote",
                 "--out", str(tmp_path / "q.nc")]) == 2
    assert "--dask takes 'local'" in capsys.readouterr().err


def test_static_curve_fold_against_the_closed_form():
    # Section 7 (Fig. 12): the jump-to-contact fold of the linear cantilever sits at
    # Z* = 1.5 (2 eta3 / (3 eta))^(1/3) L whatever the separation the trace starts from
    p = presets.ref42()
    nd = p.nondim
    z_star = 1.5 * (2 * nd.eta3 / (3 * nd.eta)) ** (1 / 3) * p.L
    ds = sweep("static_curve", {"Z": [8e-9, 10e-9]}, model="fe", base=p, model_options={"n_elements": 4},
               options={"Z_min": 1e-9}, progress=None)
    assert ds.n_folds.values.tolist() == [1, 1]
    assert np.allclose(ds.fold_Z.values, z_star, rtol=1e-8, atol=0)


@pytest.mark.slow
def test_command_line_on_a_running_scheduler(tmp_path, capsys):
    # --scheduler ADDRESS: an existing cluster (here a LocalCluster started beside the command)
    distributed = pytest.importorskip("distributed")
    from deafm.cli import main

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        out = tmp_path / "s.nc"
        code = main(["sweep", "equilibrium", "--model", "rom", "--grid", "phi_dc=0:90:4",
                     "--scheduler", cluster.scheduler_address, "--out", str(out), "--quiet"])
    assert code == 0
    ref = sweep("equilibrium", {"phi_dc": "0:90:4"}, model="rom", progress=None)
    assert bitwise_equal(load(out), ref)


def test_static_curve_pulloff_against_the_closed_form():
    # under "dmt" the branch turns at the contact onset g = a0: for the linear beam with a tip load
    # only (no stretching, no voltage; 4 Hermite elements are exact for it) the pull-off separation
    # is Z* = a0 + F(a0) / (3 eta), F the DMT force at a0 (the last free point)

    p = presets.paper(stretching=False, phi_dc=0.0, phi_ac=0.0, force_law="dmt", E_star=1e9)
    nd = p.nondim
    z_pull = (nd.a0 + nd.law.force(nd.a0) / (3 * nd.eta)) * p.L
    ds = sweep("static_curve", {"Z": [60e-9, 70e-9]}, model="fe", base=p, model_options={"n_elements": 4},
               options={"Z_min": 0.5e-9}, progress=None)
    assert ds.has_pulloff.values.all() and (ds.n_folds == 2).all()
    assert np.allclose(ds.pulloff_Z.values, z_pull, rtol=1e-10, atol=0)
    assert np.allclose(ds.pulloff_delta.values, p.a0, rtol=1e-10, atol=0)
    vdw = sweep("static_curve", {"Z": [10e-9]}, model="fe", base=presets.ref42(), model_options={"n_elements": 4},
                options={"Z_min": 1e-9}, progress=None)
    assert not vdw.has_pulloff.item() and np.isnan(vdw.pulloff_Z.item())  # no contact onset under vdW
