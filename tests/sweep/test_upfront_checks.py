"""A sweep is checked before its first point (issue 18, Reliability): the simulate task runs the
checks of ``rom simulate`` / ``fe simulate`` (shared code, the same numbers in the message),
model-dependent options, enormous grids, worker counts, ``--out``, the scheduler, a full disk, the
global ``--quiet`` and the Python API's argument types. Each refusal is exit 2 with a message
naming the option, written before any point runs (no record in the journal)."""

from __future__ import annotations

import errno
import os
import tracemalloc
import socket
import threading
import time

import pytest

from deafm.sweeps import ProcessExecutor, sweep
from deafm.sweeps.journal import journal_dir


def _cli(capsys, *argv):
    from deafm.cli import main

    code = main(list(argv))
    cap = capsys.readouterr()
    return code, cap.err


def _sweep(capsys, tmp_path, task, *extra, model="rom", name="s.nc"):
    out = tmp_path / name
    code, err = _cli(capsys, "sweep", task, "--model", model, "--out", str(out), *extra)
    return code, err, out


def _peak_mib(fun):
    """fun() and the peak of the memory Python and numpy allocated meanwhile, in MiB (tracemalloc)."""
    tracemalloc.start()
    try:
        res = fun()
        return res, tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def _no_point_ran(out):
    return not out.exists() and not list(journal_dir(out).glob("p*.npy"))


# -- the simulate task runs the command line's checks -------------------------------------------------
def test_fe_dt_refused_by_the_sweep_as_by_fe_simulate(tmp_path, capsys):
    code, err, out = _sweep(capsys, tmp_path, "simulate", "--set", "n_elements=2", "--grid", "phi_dc=0,10",
                            "--option", "dt=0.5", "--option", "t_end=0.05", model="fe")
    assert code == 2 and "option dt 0.5" in err and "Nyquist limit pi/dt = 6.28319" in err, err
    assert _no_point_ran(out)
    code, cli_err = _cli(capsys, "fe", "simulate", "--set", "n_elements=2", "--set", "phi_dc=0", "--dt", "0.5",
                         "--t-end", "0.05")
    assert code == 2 and "--dt 0.5" in cli_err and "Nyquist limit pi/dt = 6.28319" in cli_err, cli_err
    # the same omega in both messages: one check, not two copies
    om = cli_err.split("the motion holds omega = ")[1].split(";")[0]
    assert f"the motion holds omega = {om};" in err


@pytest.mark.parametrize("model, cli", [("rom", ["rom", "simulate"]), ("fe", ["fe", "simulate", "--set", "n_elements=2"])])
def test_a_t_end_the_command_line_refuses_is_refused_by_the_sweep(tmp_path, capsys, model, cli):
    extra = ["--set", "n_elements=2"] if model == "fe" else []
    code, err, out = _sweep(capsys, tmp_path, "simulate", *extra, "--grid", "phi_dc=0,10", "--option", "t_end=1e6",
                            model=model)
    assert code == 2 and "option t_end 1000000" in err and "more than 2000000" in err, err
    assert _no_point_ran(out)
    code, cli_err = _cli(capsys, *cli, "--t-end", "1e6")
    # the CLI names its own budget option (--max-steps, default 2000000 on both)
    assert code == 2 and "--t-end 1000000" in cli_err and "2000000" in cli_err and "more than" in cli_err, cli_err


def test_dt_on_the_rom_is_refused(tmp_path, capsys):
    code, err, out = _sweep(capsys, tmp_path, "simulate", "--grid", "phi_dc=0,10", "--option", "dt=1e-3")
    assert code == 2 and "option dt" in err and "leave dt out" in err and _no_point_ran(out), err


# -- model-dependent options, before any point and under --quiet -----------------------------------------
@pytest.mark.parametrize("task, extra, words", [
    ("frequencies", ["--set", "formulation=bogus"], ["formulation", "bogus", "before any point"]),
    ("frequencies", ["--set", "n_modes=1", "--option", "k=3"], ["option k", "[1, 1]", "got 3"]),
    ("frequencies", ["--set", "n_modes=1", "--option", "k=1e9"], ["option k", "got 1000000000"]),
    ("static_curve", ["--option", "Z_min=2e-7", "--option", "Z_max=1e-7"], ["Z_min < Z_max", "Z_min = 2e-07"]),
    ("static_curve", ["--option", "Z_min=1e-6"], ["Z_min < Z_max", "the point's Z"]),
])
def test_a_bad_option_is_refused_before_any_point_even_quiet(tmp_path, capsys, task, extra, words):
    (code, err, out), peak = _peak_mib(lambda: _sweep(capsys, tmp_path, task, "--quiet", "--grid", "phi_dc=0:100:11",
                                                      *extra))
    assert code == 2, err
    for w in words:
        assert w in err, err
    assert _no_point_ran(out)
    assert peak < 64  # k = 1e9 allocates nothing sized by k (8 GB per output array), only the checks


def test_a_failure_at_some_models_only_is_left_to_those_points(tmp_path):
    # k = 2 needs n_modes >= 2: the sweep runs, the n_modes = 1 point fails with its message
    ds = sweep("frequencies", {"n_modes": [1, 2]}, model="rom", options={"k": 2}, progress=None)
    assert ds.status.values.tolist() == ["failed", "ok"] and "n_modes" in ds.message.values[0]


def test_a_key_both_set_and_swept_is_refused(tmp_path, capsys):
    code, err, out = _sweep(capsys, tmp_path, "equilibrium", "--set", "phi_dc=3", "--grid", "phi_dc=1,2")
    assert code == 2 and "phi_dc" in err and "also set" in err and _no_point_ran(out), err


# -- sizes -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("axes, count", [
    (["phi_dc=0:100:1000000", "Z=1e-8:1e-7:1000000"], "1,000,000,000,000"),
    (["phi_dc=0:100:1000", "Z=1e-8:1e-7:1000"], "1,000,000"),
    (["phi_dc=0:100:1000000000000"], "1,000,000,000,000"),
])
def test_an_enormous_grid_is_refused_at_once_with_its_size(tmp_path, capsys, axes, count):
    grid = [a for ax in axes for a in ("--grid", ax)]
    (code, err, out), peak = _peak_mib(lambda: _sweep(capsys, tmp_path, "frequencies", *grid))
    assert code == 2 and count in err and "max_points = 100,000" in err and "--max-points" in err, err
    assert _no_point_ran(out) and not journal_dir(out).exists()
    assert peak < 64  # counted from the specs: no axis of 10^6 values (8 MB each) or 10^12 built


def test_max_points_is_the_users_to_raise(tmp_path, capsys):
    code, err, _ = _sweep(capsys, tmp_path, "equilibrium", "--quiet", "--grid", "phi_dc=0:30:4", "--max-points", "3")
    assert code == 2 and "4 points" in err and "max_points = 3" in err, err
    code, err, out = _sweep(capsys, tmp_path, "equilibrium", "--quiet", "--grid", "phi_dc=0:30:4", "--max-points", "4")
    assert code == 0 and out.exists(), err
    with pytest.raises(ValueError, match="max_points"):
        sweep("equilibrium", {"phi_dc": [0.0]}, model="rom", max_points=0, progress=None)


def test_results_too_large_for_memory_are_refused(tmp_path):
    with pytest.raises(ValueError, match="GiB"):
        sweep("frequency_response", {"phi_dc": list(range(2000))}, model="rom",  # ~2.4 MB a point
              options={"Omega_lo": 30.0, "Omega_hi": 50.0, "max_points": 100000, "harmonics": 1}, progress=None)


def test_too_many_jobs_are_refused_with_the_reason(tmp_path, capsys):
    code, err, out = _sweep(capsys, tmp_path, "equilibrium", "--grid", "phi_dc=0,1", "--jobs", "10000")
    assert code == 2 and "--jobs 10000" in err and "per CPU" in err and _no_point_ran(out), err


def test_the_process_pool_keeps_a_bounded_window_of_tasks():
    consumed = []

    def jobs():
        for k in range(1000):
            consumed.append(k)
            yield (0.0,)

    with ProcessExecutor(1, preload=()) as ex:
        it = ex.imap(time.sleep, jobs())
        next(it)
        assert len(consumed) <= ex.WINDOW_PER_WORKER + 1  # not 1000 futures before the first result
        assert sum(1 for _ in it) == 999


# -- --out -----------------------------------------------------------------------------------------------
def test_an_existing_folder_or_device_as_out_is_refused_up_front(tmp_path, capsys):
    folder = tmp_path / "res"
    folder.mkdir()
    code, err = _cli(capsys, "sweep", "equilibrium", "--model", "rom", "--grid", "phi_dc=0,1", "--out", str(folder))
    assert code == 2 and "existing folder" in err and not journal_dir(folder).exists(), err
    code, err = _cli(capsys, "sweep", "equilibrium", "--model", "rom", "--grid", "phi_dc=0,1", "--out", "/dev/null")
    assert code == 2 and "not a regular file" in err and os.path.exists("/dev/null"), err
    assert not os.path.isfile("/dev/null")


def test_a_folder_that_is_not_a_journal_is_refused(tmp_path, capsys):
    out = tmp_path / "n.nc"
    journal_dir(out).mkdir()
    (journal_dir(out) / "notes.txt").write_text("mine")
    code, err = _cli(capsys, "sweep", "equilibrium", "--model", "rom", "--grid", "phi_dc=0,1", "--out", str(out))
    assert code == 2 and "no manifest.json" in err and (journal_dir(out) / "notes.txt").read_text() == "mine", err


def test_a_full_disk_is_reported_as_a_full_disk(tmp_path, capsys, monkeypatch):
    import xarray

    def full(self, *a, **k):  # what netCDF-C/HDF5 says on ENOSPC
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(xarray.Dataset, "to_netcdf", full)
    monkeypatch.setattr("deafm.sweeps.dataset.free_bytes", lambda folder: 0)
    code, err, out = _sweep(capsys, tmp_path, "equilibrium", "--quiet", "--grid", "phi_dc=0,1")
    assert code == 2 and "No space left on device" in err and "disk full" in err and str(out) in err, err
    assert "Permission denied" not in err


def test_a_full_disk_in_the_journal_names_the_journal(tmp_path, capsys, monkeypatch):
    def full(path, data):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr("deafm.sweeps.journal.atomic_write_bytes", full)
    code, err, out = _sweep(capsys, tmp_path, "equilibrium", "--quiet", "--grid", "phi_dc=0,1")
    assert code == 2 and "disk full" in err and str(journal_dir(out)) in err, err


# -- the scheduler ---------------------------------------------------------------------------------------------
def test_an_empty_scheduler_address_is_refused(tmp_path, capsys):
    code, err, out = _sweep(capsys, tmp_path, "equilibrium", "--grid", "phi_dc=0,1", "--scheduler", "")
    assert code == 2 and "--scheduler" in err and "--dask local" in err and _no_point_ran(out), err


def test_a_server_that_is_not_a_dask_scheduler_is_named_as_such(tmp_path, capsys):
    pytest.importorskip("distributed")
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    srv.settimeout(0.1)  # accept() wakes up to see `stop`
    stop = threading.Event()

    def serve():  # an HTTP-ish server: its reply read as a Dask frame length is exabytes
        while not stop.is_set():
            try:
                conn, _ = srv.accept()
            except socket.timeout:
                continue
            except OSError:
                return
            with conn:
                try:
                    conn.recv(64)
                    conn.sendall(b"HTTP/1.0 400 Bad Request\r\n\r\n" * 3)
                except OSError:
                    pass

    th = threading.Thread(target=serve, daemon=True)
    th.start()
    try:
        addr = f"tcp://127.0.0.1:{srv.getsockname()[1]}"
        code, err, out = _sweep(capsys, tmp_path, "equilibrium", "--grid", "phi_dc=0,1", "--scheduler", addr)
    finally:
        stop.set()
        th.join(10)
        srv.close()
    assert code == 2 and "is not a Dask scheduler" in err and "out of memory" not in err, err


# -- the global --quiet and the API's arguments -------------------------------------------------------------
def test_the_global_quiet_silences_the_sweep(tmp_path, capsys):
    out = tmp_path / "q.nc"
    code, err = _cli(capsys, "--quiet", "sweep", "equilibrium", "--model", "rom", "--grid", "phi_dc=0,1",
                     "--out", str(out))
    assert code == 0 and err == "", err
    code, err = _cli(capsys, "sweep", "equilibrium", "--model", "rom", "--grid", "phi_dc=0,1", "--out", str(out))
    assert code == 0 and "2 points" in err  # without it the summary is printed: the test can fail


@pytest.mark.parametrize("kw, words", [
    ({"executor": "serial"}, ["executor", "'serial'", "SerialExecutor"]),
    ({"out": 5}, ["out", "5", "file path"]),
])
def test_the_api_names_a_bad_argument(kw, words):
    with pytest.raises(ValueError) as exc:
        sweep("equilibrium", {"phi_dc": [0.0]}, model="rom", progress=None, **kw)
    for w in words:
        assert w in str(exc.value)
