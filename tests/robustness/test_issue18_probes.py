"""Issue 18, reliability probes of the command line, its files and the model APIs: each probe of the
issue as a test, written before its fix. Of the first 57, 47 failed on 8f278ab; 7 passed there
(max_steps refused only as an unknown option, a resolved frequency kept, harmonics = -1 refused
already) and 3 were not run there (a 10^8-point chart and dt = 1e-12 would have run for days).
The continuation, full-disk and out-of-memory probes came later and failed before their fixes
too; require_regular_target and output_kind of /dev paths test helpers the fixes added.

Fast and deterministic: explicit cases, no random examples; a probe that could hang or eat memory
when the fix regresses (a FIFO, /dev/zero) runs under a watchdog or in a subprocess with a
timeout and a memory limit, killed on failure. Nothing under /dev is written: the devices are
reached through symlinks in tmp_path.
"""

from __future__ import annotations

import fcntl
import io
import json
import math
import os
import socket
import stat
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from deafm import presets
from deafm.cli import main
from deafm.io import atomic_write_text

PAPER = presets.paper()


def _error_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.startswith("deafm: error:")]
    assert lines, err
    return lines[-1]


# -- 1. devices as output ---------------------------------------------------------------------

def test_a_symlink_to_a_character_device_is_written_through_not_replaced(tmp_path, capsys):
    link = tmp_path / "null.csv"
    link.symlink_to("/dev/null")
    atomic_write_text(link, "a,b\n1,2\n")  # the API
    assert link.is_symlink() and os.readlink(link) == "/dev/null"
    assert main(["rom", "coefficients", "--csv", str(link)]) == 0  # the command line
    assert link.is_symlink() and os.readlink(link) == "/dev/null"
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["null.csv"]  # no temporary left


def test_a_fifo_nobody_reads_is_refused_at_once_and_stays_a_fifo(tmp_path, capsys):
    fifo = tmp_path / "out.csv"
    os.mkfifo(fifo)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="FIFO.*no process reads it"):
        atomic_write_text(fifo, "x\n")
    assert main(["rom", "coefficients", "--csv", str(fifo)]) == 2
    msg = _error_line(capsys.readouterr().err)
    assert "--csv" in msg and "FIFO" in msg, msg
    assert time.perf_counter() - t0 < 5.0  # no blocking open (measured 0.3 s, the command's run)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_a_fifo_with_a_reader_receives_the_text(tmp_path):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    got = []
    fd = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # a reader is there before the write
    try:
        atomic_write_text(fifo, "a,b\n")
        got.append(os.read(fd, 100))
    finally:
        os.close(fd)
    assert got == [b"a,b\n"] and stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_a_socket_as_output_is_refused_naming_the_option(tmp_path, capsys):
    path = tmp_path / "s.csv"
    sock = socket.socket(socket.AF_UNIX)
    try:
        sock.bind(str(path))
        with pytest.raises(ValueError, match="socket"):
            atomic_write_text(path, "x")
        assert main(["rom", "coefficients", "--csv", str(path)]) == 2
        msg = _error_line(capsys.readouterr().err)
        assert "--csv" in msg and "socket" in msg, msg
        assert stat.S_ISSOCK(os.lstat(path).st_mode)
    finally:
        sock.close()


# -- 2. --params that block or crash ---------------------------------------------------------

def test_params_from_a_fifo_is_refused_without_blocking(tmp_path, capsys):
    fifo = tmp_path / "p.json"
    os.mkfifo(fifo)

    def unblock():  # only a regression blocks: give its open() a writer and an EOF
        try:
            fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
            os.close(fd)
        except OSError:
            pass

    guard = threading.Timer(5.0, unblock)
    guard.start()
    t0 = time.perf_counter()
    try:
        rc = main(["rom", "coefficients", "--params", str(fifo)])
    finally:
        guard.cancel()
    assert time.perf_counter() - t0 < 3.0
    msg = _error_line(capsys.readouterr().err)
    assert rc == 2 and "--params" in msg and "FIFO" in msg, msg


def test_params_from_dev_zero_is_refused_before_reading(tmp_path):
    """Through a symlink named .json (the suffix check passes): refused as not a regular file, at
    parse time (a stat, nothing opened) and by the reader itself -- the latter in a subprocess
    with 2 GB of address space and a timeout, so a regression ends in a MemoryError there."""
    import argparse

    from deafm.cli_common import input_file

    link = tmp_path / "zero.json"
    link.symlink_to("/dev/zero")
    with pytest.raises(argparse.ArgumentTypeError, match="character device"):
        input_file("parameter file")(str(link))
    code = ("import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30)); "
            "from deafm.cli_common import read_params_file; read_params_file(sys.argv[1])")
    proc = subprocess.Popen([sys.executable, "-c", code, str(link)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    try:
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 1 and "ValueError: --params" in err and "character device" in err, err
    assert "MemoryError" not in err


@pytest.mark.parametrize("suffix,text", [
    (".json", "[" * 100_000 + "]" * 100_000),
    (".json", '{"params": ' + '{"a": ' * 100_000 + "1" + "}" * 100_001),
    (".toml", "a = " + "[" * 100_000 + "]" * 100_000 + "\n"),
])
def test_params_nested_too_deeply_is_a_usage_error_naming_the_file(tmp_path, capsys, suffix, text):
    path = tmp_path / f"deep{suffix}"
    path.write_text(text)
    assert main(["rom", "coefficients", "--params", str(path)]) == 2
    err = capsys.readouterr().err
    msg = _error_line(err)
    assert "--params" in msg and str(path) in msg and "nested" in msg, msg
    assert "solver failure" not in err and "RecursionError" not in err


def test_params_file_larger_than_the_limit_is_refused(tmp_path, capsys, monkeypatch):
    from deafm import cli_common

    monkeypatch.setattr(cli_common, "MAX_PARAMS_BYTES", 1000)  # 64 MiB by default
    path = tmp_path / "big.json"
    path.write_text('{"phi_dc": 50.0' + " " * 1000 + "}")
    assert main(["rom", "coefficients", "--params", str(path)]) == 2
    msg = _error_line(capsys.readouterr().err)
    assert "--params" in msg and "larger than" in msg, msg


# -- 3. verify --baseline full of NaN or strings ---------------------------------------------

def _baseline(tmp_path, value, name="b.json", case="sec5-coefficients", raw=False):
    check = {"name": "omega0 (Section 5)", "kind": "rel", "value": value, "reference": 41.0,
             "tolerance": 1e-6, "passed": True, "basis": "independent", "units": ""}
    doc = {"schema": "deafm-verify/2", "cases": [{"id": case, "status": "ok", "checks": [check, dict(check, name="x")]}]}
    path = tmp_path / name
    path.write_text(json.dumps(doc) if not raw else json.dumps(doc).replace('"@NAN@"', "NaN"))
    return path


@pytest.mark.parametrize("value,raw,expect", [
    ("@NAN@", True, "not a finite number"),  # JSON NaN tokens: deafm never writes them
    ("forty-one", False, "must be a number"),
    ("nan", False, "no check with a finite value"),  # our own encoding of NaN: nothing to compare
])
def test_a_baseline_full_of_nan_or_strings_is_refused(tmp_path, value, raw, expect):
    from deafm_verify.baseline import load_baseline

    with pytest.raises(ValueError, match=expect):
        load_baseline(_baseline(tmp_path, value, raw=raw))


def test_a_baseline_that_compares_no_check_of_the_run_is_refused_before_it(tmp_path, capsys):
    path = _baseline(tmp_path, 41.0, case="fig12")  # a valid baseline, of another case
    t0 = time.perf_counter()
    rc = main(["verify", "--quick", "--only", "sec5-coefficients", "--out", str(tmp_path / "out"),
               "--baseline", str(path)])
    msg = _error_line(capsys.readouterr().err)
    assert rc == 2 and "--baseline" in msg and "sec5-coefficients" in msg, msg
    assert time.perf_counter() - t0 < 1.0 and not (tmp_path / "out").exists()  # nothing ran


def test_a_nan_drift_is_flagged():
    from deafm_verify.baseline import compare

    def doc(v):
        return {"cases": [{"id": "c", "status": "ok", "checks": [
            {"name": "k", "kind": "rel", "value": v, "reference": 1.0, "tolerance": 1e-3, "passed": True}]}]}

    cmp = compare(doc(float("nan")), doc(1.0))
    assert cmp["compared"] == 1 and len(cmp["flagged"]) == 1


# -- 4. argument errors named -------------------------------------------------------------------

@pytest.mark.parametrize("argv,option", [
    (["rom", "frc", "--method", "hb", "--harmonics", "0"], "--harmonics"),
    (["rom", "frc", "--method", "hb", "--max-points", "0"], "--max-points"),
    (["rom", "backbone", "--a-max", "1e308"], "--a-max"),
    (["rom", "stability-chart", "--n-omega", "0"], "--n-omega"),
    (["rom", "stability-chart", "--n-steps", "2"], "--n-steps"),
    (["rom", "approach", "--harmonics", "-1"], "--harmonics"),
    (["rom", "frequency-shift", "--harmonics", "0"], "--harmonics"),
    (["fe", "frc", "--set", "n_elements=2", "--harmonics", "0"], "--harmonics"),
])
def test_cli_errors_name_the_option(capsys, argv, option):
    assert main(argv) == 2
    msg = _error_line(capsys.readouterr().err)
    assert option in msg and "array(" not in msg, msg


@pytest.fixture(scope="module")
def rom_ac():
    from deafm_rom import ROM

    return ROM(presets.paper(phi_ac=20.0))


def test_frequency_response_with_a_scalar_is_a_named_error(rom_ac):
    with pytest.raises(ValueError, match=r"Omega_range must be a pair \(lo, hi\).*41\.0"):
        rom_ac.frequency_response(41.0, harmonics=3)


@pytest.mark.parametrize("verb", ["continuation", "frequency_response"])
def test_start_that_is_not_an_orbit_is_a_named_error(rom_ac, verb):
    with pytest.raises(ValueError, match=r"start must be None or a PeriodicOrbit, got str"):
        if verb == "continuation":
            rom_ac.continuation("phi_ac", (0.0, 30.0), start="x")
        else:
            rom_ac.frequency_response((40.0, 42.0), start="x")


@pytest.mark.parametrize("bad", [0, 1, -3, 2.5, True])
def test_max_points_is_reported_as_max_points(rom_ac, bad):
    with pytest.raises(ValueError) as info:
        rom_ac.frequency_response((40.0, 42.0), harmonics=3, max_points=bad)
    assert "max_points" in str(info.value) and "max_steps" not in str(info.value), info.value


@pytest.mark.parametrize("H", [0, -1, 10**9])
def test_harmonics_out_of_range_are_refused_before_allocation(rom_ac, H):
    with pytest.raises(ValueError, match="harmonics"):
        rom_ac.frequency_response((40.0, 42.0), harmonics=H)
    with pytest.raises(ValueError, match="harmonics"):
        rom_ac.periodic_orbit(41.0, harmonics=H)


# -- 5. a dominant frequency that means nothing is not reported -------------------------------

def _simulate_json(capsys, argv):
    rc = main(argv + ["--json"])
    out = capsys.readouterr().out
    return rc, json.loads(out)


def test_dominant_frequency_of_an_overdamped_run_is_undetermined(capsys):
    # c = 2000 (nondimensional) against omega0 = 41: overdamped, W decays without a period
    rc, js = _simulate_json(capsys, ["rom", "simulate", "--t-end", "0.5", "--set", "c=2000"])
    ana = js["analysis"]
    assert rc == 0 and ana["dominant_omega"] is None and ana["dominant_hz"] is None, ana
    assert "periods" in ana["dominant_reason"], ana


def test_dominant_frequency_of_a_run_stopped_by_contact_at_once_is_undetermined(capsys):
    # H = 1e-10: the tip snaps to the sample at t ~ 0.005 (the probe gave 1166 > omega_max 117)
    rc, js = _simulate_json(capsys, ["rom", "simulate", "--t-end", "1", "--set", "H=1e-10"])
    ana = js["analysis"]
    assert js["event"]["kind"] == "contact" and ana["dominant_omega"] is None, ana
    assert ana["dominant_reason"], ana


def test_dominant_frequency_of_a_resolved_run_is_kept(capsys):
    rc, js = _simulate_json(capsys, ["rom", "simulate", "--t-end", "1", "--rtol", "1e-8"])  # 6.6 periods
    om = js["analysis"]["dominant_omega"]
    assert rc == 0 and om is not None and abs(om / 41.4 - 1) < 0.02, js["analysis"]  # omega0 = 41.39 (Section 5)


def test_dominant_frequency_helper_rules():
    from deafm.cli_common import dominant_frequency_report

    t = np.linspace(0.0, 10.0, 4001)
    om, why = dominant_frequency_report(t, np.cos(3.0 * t), omega_max=50.0)
    assert abs(om - 3.0) < 5e-5 and why is None  # 4.8 periods; measured 1.3e-5 (the Hann window's image line)
    om, why = dominant_frequency_report(t, np.cos(1.2 * t), omega_max=50.0)
    assert om is None and "periods" in why  # 1.9 periods in the record
    om, why = dominant_frequency_report(t, np.cos(80.0 * t), omega_max=50.0)
    assert om is None and "omega_max" in why  # above the highest frequency the sampling is made for
    om, why = dominant_frequency_report(t, np.exp(-t), omega_max=50.0)
    assert om is None and why


def test_fe_dominant_frequency_of_an_overdamped_run_is_undetermined(capsys):
    rc, js = _simulate_json(capsys, ["fe", "simulate", "--set", "n_elements=4", "--t-end", "0.3", "--set", "c=2000",
                                     "--no-energy"])
    assert js["analysis"]["dominant_omega"] is None and "periods" in js["analysis"]["dominant_reason"]


# -- 6. budgets --------------------------------------------------------------------------------

def test_rom_simulate_stops_at_its_step_budget_with_a_message_naming_it():
    from deafm_rom import ROM

    t0 = time.perf_counter()
    tr = ROM(PAPER).simulate(1e6, W0=1e-4, max_steps=300)
    assert time.perf_counter() - t0 < 5.0
    assert tr.status == -1 and "max_steps" in tr.message and "300" in tr.message, tr.message
    assert 0 < tr.t[-1] < 1.0 and np.all(np.isfinite(tr.W))
    assert tr.info["max_steps"] == 300 and tr.info["n_steps"] == 301  # the start and 300 steps
    assert tr.info["budget_used_up"]
    full = ROM(PAPER).simulate(0.05, W0=1e-4)  # a run of exactly its budget reaches t_end: no stop
    again = ROM(PAPER).simulate(0.05, W0=1e-4, max_steps=full.info["n_steps"] - 1)
    assert again.status == 0 and np.array_equal(again.W, full.W) and not again.info["budget_used_up"]


def test_rom_simulate_budget_under_dmt_and_a_t_eval_grid():
    from deafm_rom import ROM

    p = presets.tapping()
    tr = ROM(p).simulate(1e6, max_steps=200, t_eval=np.linspace(0.0, 1.0, 51))
    assert tr.status == -1 and "max_steps" in tr.message


@pytest.mark.parametrize("bad", [0, -1, 2.5, True, "10"])
def test_rom_max_steps_is_checked(bad):
    from deafm_rom import ROM

    with pytest.raises(ValueError, match="max_steps"):
        ROM(PAPER).simulate(1.0, W0=1e-4, max_steps=bad)


def test_rom_t_eval_count_is_checked_before_allocation():
    from deafm_rom import ROM

    with pytest.raises(ValueError, match="t_eval"):
        ROM(PAPER).simulate(1.0, W0=1e-4, t_eval=10**12)


def test_rom_cli_budget_names_the_option(capsys):
    rc = main(["rom", "simulate", "--t-end", "1000", "--max-steps", "300", "--n-points", "300000"])
    err = capsys.readouterr().err
    assert rc == 1 and "--max-steps" in err, err


def test_fe_simulate_refuses_a_run_over_its_step_budget_before_it_starts():
    from deafm_fe import BeamFE

    fe = BeamFE(PAPER, 4)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=r"max_steps.*1e\+12|1e\+12.*max_steps"):
        fe.simulate(1.0, dt=1e-12)
    assert time.perf_counter() - t0 < 2.0
    with pytest.raises(ValueError, match="max_steps"):
        fe.simulate(1.0, dt=1e-3, max_steps=10)
    tr = fe.simulate(0.05, dt=1e-3, max_steps=50, energy=False)  # exactly the budget: runs
    assert tr.status == 0 and tr.info["n_steps"] == 50


def test_fe_method_of_lines_stops_at_its_budget():
    from deafm_fe import BeamFE

    tr = BeamFE(PAPER, 3).simulate(1e4, W0=1e-4, scheme="Radau", max_steps=20, energy=False)
    assert tr.info["budget_used_up"] and 0 < tr.t[-1] < 1e4 and tr.info["n_steps"] == 20
    assert tr.status == -1 and "max_steps" in tr.message


def test_fe_cli_budget_names_the_option(capsys):
    assert main(["fe", "simulate", "--set", "n_elements=3", "--dt", "1e-9"]) == 2
    msg = _error_line(capsys.readouterr().err)
    assert "--max-steps" in msg and "--dt" in msg, msg


def test_stability_chart_refuses_a_grid_over_its_point_budget_before_it_starts(rom_ac):
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="max_points"):
        rom_ac.stability_chart(Omega=np.linspace(30, 90, 10_000), phi_ac=np.linspace(0, 40, 10_000))
    with pytest.raises(ValueError, match="n_steps"):
        rom_ac.stability_chart(Omega=np.linspace(30, 90, 4), phi_ac=[1.0], n_steps=10**9)
    assert time.perf_counter() - t0 < 1.0


def test_stability_chart_cli_budget_names_the_option(capsys):
    assert main(["rom", "stability-chart", "--n-omega", "1000", "--n-phi", "1000"]) == 2
    msg = _error_line(capsys.readouterr().err)
    assert "--max-points" in msg, msg


# -- 7. Ctrl-C order; the verify lock ----------------------------------------------------------

def test_ctrl_c_under_progress_does_not_print_done(monkeypatch, capsys):
    from deafm import progress as pg
    from deafm_rom import rom as rom_module

    monkeypatch.setattr(pg, "DELAY", 0.0)

    def interrupted(self, t_end, **kw):
        kw["progress"](0.4)
        raise KeyboardInterrupt

    monkeypatch.setattr(rom_module.ROM, "simulate", interrupted)
    assert main(["rom", "simulate", "--progress", "--t-end", "1"]) == 130
    err = capsys.readouterr().err
    assert "done" not in err and "interrupted" in err, err
    assert err.rstrip().endswith("deafm: interrupted"), err


def test_progress_line_ends_as_stopped_on_an_error():
    from deafm import progress as pg

    out = io.StringIO()
    p = pg.Progress("run", stream=out, delay=0.0)
    p(0.25)
    p.close(stopped=True)
    assert "done" not in out.getvalue() and out.getvalue().endswith("run: stopped at 25.0% (0.0 s)\n")


def test_a_lock_file_naming_a_live_pid_without_a_lock_is_taken_over(tmp_path):
    from deafm_verify.outdir import OutputFolder

    out = tmp_path / "rep"
    (tmp_path / ".rep.lock").write_text("1\n")  # pid 1 is alive, and holds no lock: copied, stale
    with OutputFolder(out) as folder:
        assert folder.staging.is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_held_lock_is_refused_at_once_naming_its_holder(tmp_path):
    from deafm_verify.outdir import OutputFolder

    out = tmp_path / "rep"
    lock = tmp_path / ".rep.lock"
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        os.write(fd, b"4242\n")
        t0 = time.perf_counter()
        with pytest.raises(ValueError, match=r"pid 4242"):
            with OutputFolder(out):
                pass
        assert time.perf_counter() - t0 < 0.5
    finally:
        os.close(fd)  # the holder ends: its lock goes with it
    with OutputFolder(out) as folder:
        assert folder.staging.is_dir()


@pytest.mark.parametrize("kw,name", [
    (dict(max_steps="x"), "max_steps"), (dict(max_steps=None), "max_steps"), (dict(max_steps=math.inf), "max_steps"),
    (dict(max_steps=True), "max_steps"), (dict(ds="a"), "ds"), (dict(lam_bounds=5), "lam_bounds"),
    (dict(tol=None), "tol"), (dict(direction=True), "direction"),
])
def test_continuation_arguments_are_named_value_errors(kw, name):
    """Before: TypeError or int()'s 'invalid literal' for strings and None, True taken as a direction."""
    from deafm.continuation import trace_branch

    kw.setdefault("lam_bounds", (-1.0, 1.0))
    with pytest.raises(ValueError, match=name):
        trace_branch(lambda u, lam: u - lam, lambda u, lam: np.eye(1), lambda u, lam: -np.ones(1), [0.0], 0.0, **kw)


def test_require_regular_target_refuses_devices_and_fifos(tmp_path):
    from deafm.io import require_regular_target

    link, fifo = tmp_path / "null.nc", tmp_path / "f.nc"
    link.symlink_to("/dev/null")
    os.mkfifo(fifo)
    for path, kind in ((link, "character device"), (fifo, "FIFO")):
        with pytest.raises(ValueError, match=rf"--out .*{kind}"):
            require_regular_target(path, "--out")
    (tmp_path / "ok.nc").write_text("x")
    assert require_regular_target(tmp_path / "ok.nc") == tmp_path / "ok.nc"
    assert require_regular_target(tmp_path / "new.nc") == tmp_path / "new.nc"


def test_a_full_disk_is_reported_as_such_not_as_permission(tmp_path, capsys, monkeypatch):
    """The parse-time probe of an output folder reports the system's reason (it said "not
    writable" for any failure, so a full disk read as a permission problem)."""
    import errno
    import tempfile

    real = tempfile.TemporaryFile

    def full(*a, **k):  # the probe only: numba's cache uses temporary files too
        if k.get("prefix") == ".deafm-probe-":
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(*a, **k)

    monkeypatch.setattr(tempfile, "TemporaryFile", full)
    assert main(["rom", "coefficients", "--csv", str(tmp_path / "x.csv")]) == 2
    msg = _error_line(capsys.readouterr().err)
    assert "--csv" in msg and os.strerror(errno.ENOSPC) in msg, msg


def test_out_of_memory_says_how_much_was_asked_for():
    from deafm.cli import solver_paragraph

    try:
        np.empty(2**62, dtype=np.uint8)
    except MemoryError as exc:
        text = solver_paragraph(exc)
    assert "out of memory: Unable to allocate" in text and "--n-modes" not in text, text


def test_dev_stdout_is_never_a_rename_target():
    """/dev/stdout redirected to a regular file resolves to that file: it is written through the
    descriptor, never renamed over (as root that would replace the /dev/stdout link itself)."""
    from deafm.io import output_kind

    assert output_kind("/dev/null") == "direct"
    try:  # what /dev/stdout is depends on the runner (a file, a pipe, a tty, closed under xdist)
        assert output_kind("/dev/stdout") == "direct"
    except ValueError as exc:
        assert "/dev/stdout" in str(exc)
    r, w = os.pipe()
    os.close(r), os.close(w)
    with pytest.raises(ValueError, match="names nothing that can be written"):
        output_kind(f"/proc/self/fd/{w}")  # a closed descriptor: never a temporary file in /proc
