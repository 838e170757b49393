"""``deafm verify`` under faults (issue 9): a baseline with the wrong structure is refused before the
run; Ctrl-C at a random moment leaves the output folder exactly as it was and ends within ~1 s;
concurrent runs into one folder are refused by a lock, a stale lock is taken over."""

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from deafm.cli import main

FAST = ["sec5-coefficients", "fig12"]  # one case without figures, one with (quick: ~2 s together)


def snapshot(folder: Path) -> dict:
    """File names and bytes of a folder (recursively); {} when it does not exist."""
    if not folder.exists():
        return {}
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def siblings(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.parent.iterdir() if p.name != folder.name)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """A finished quick report of FAST (the 'before' state of the interrupt test)."""
    out = tmp_path_factory.mktemp("verify") / "report"
    assert main(["verify", "--quick", "--only", *FAST, "--out", str(out)]) == 0
    return out


def test_baseline_with_the_wrong_structure_is_refused_before_the_run(tmp_path, capsys, report):
    data = json.loads((report / "results.json").read_text())
    data["cases"][0]["checks"] = {"not": "a list"}
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    out = tmp_path / "out"
    from deafm_verify import registry

    ran = []
    mp = pytest.MonkeyPatch()
    mp.setattr(registry, "run_cases", lambda *a, **k: ran.append(a) or [])
    try:
        assert main(["verify", "--quick", "--only", "fig12", "--out", str(out), "--baseline", str(bad)]) == 2
    finally:
        mp.undo()
    assert ran == []  # refused before any case ran (no wall-clock bound: the run is never started)
    err = capsys.readouterr().err
    assert "cases[0].checks must be a list" in err and "not its structure" in err
    assert not out.exists()
    data["cases"][0]["checks"] = [{"name": 3}]
    bad.write_text(json.dumps(data))
    assert main(["verify", "--only", "fig12", "--out", str(out), "--baseline", str(bad)]) == 2
    assert "cases[0].checks[0].name must be a string, got 3" in capsys.readouterr().err


def test_a_live_lock_refuses_a_second_run_and_a_stale_one_is_taken_over(tmp_path, capsys):
    out = tmp_path / "rep"
    lock = tmp_path / ".rep.lock"
    # a live run holds an flock on the lock file (verification.outdir) and has written its pid there
    hold = ("import fcntl, os, sys, time; fd = os.open(sys.argv[1], os.O_RDWR | os.O_CREAT, 0o644); "
            "fcntl.flock(fd, fcntl.LOCK_EX); os.write(fd, b'%d\\n' % os.getpid()); print('held', flush=True); "
            "time.sleep(60)")
    holder = subprocess.Popen([sys.executable, "-c", hold, str(lock)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert main(["verify", "--only", "sec5-coefficients", "--out", str(out)]) == 2
        assert f"another deafm verify (pid {holder.pid})" in capsys.readouterr().err
        assert not out.exists() and lock.read_text() == f"{holder.pid}\n"
    finally:
        holder.kill()
        holder.wait()
    # the holder is gone: its lock (and staging folder) are stale
    (tmp_path / f".rep.staging-{holder.pid}").mkdir()
    assert main(["verify", "--only", "sec5-coefficients", "--out", str(out)]) == 0
    assert (out / "results.json").exists()
    assert siblings(out) == []  # lock released, staging folders gone


def test_a_folder_that_is_not_a_report_is_refused(tmp_path, capsys):
    other = tmp_path / "notes"
    other.mkdir()
    (other / "thesis.tex").write_text("mine")
    assert main(["verify", "--only", "sec5-coefficients", "--out", str(other)]) == 2
    assert "not a deafm verify report" in capsys.readouterr().err
    assert snapshot(other) == {"thesis.tex": b"mine"}


def _interrupt(proc, delay, out):
    """Wait until the run has started (its first stderr line), then ``delay`` s, then SIGINT; record
    the return code, stderr, the time from the signal to the run's "interrupted" line (workers
    killed, staging folder removed) and to the end of the process (plus interpreter shutdown)."""
    first = proc.stderr.readline()
    time.sleep(delay)
    sent = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    lines, said = [first], None
    for line in proc.stderr:
        lines.append(line)
        if said is None and "interrupted;" in line:
            said = time.perf_counter() - sent
    proc.wait(timeout=30)
    out.update(code=proc.returncode, err="".join(lines), said=said, lag=time.perf_counter() - sent)


def _kill_group(proc):
    """SIGKILL the process group of ``proc`` (started with ``start_new_session``): the run and any
    worker or probe it left behind; then reap ``proc``."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass  # the whole group has already ended
    try:
        proc.wait(timeout=30)
    finally:
        if proc.stderr is not None:
            proc.stderr.close()


def _interrupted_runs(report, tmp_path, n_batches, seed):
    """``4 n_batches`` runs, 4 at a time, each into its own copy of a finished report, interrupted
    at a random moment of the run (0 to 2.5 s after it started; FAST takes ~2-4 s: the worker's
    start-up, the cases, the report, the swap). Checks each folder; returns (codes, said, lags)."""
    import shutil
    import threading

    rng = random.Random(seed)
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    codes, said, lags = [], [], []
    for batch in range(n_batches):
        folders = [tmp_path / f"b{batch}-{k}" / "report" for k in range(4)]
        for f in folders:
            shutil.copytree(report, f)
        before = [snapshot(f) for f in folders]
        assert all("results.json" in b and any(k.endswith(".png") for k in b) for b in before)
        runs, procs = [], []
        try:
            for f in folders:
                # a session of its own: the run and every process it starts are one group, killed
                # together below whatever happens (an orphaned worker holding the stderr pipe hung
                # the suite after its summary once)
                proc = subprocess.Popen([sys.executable, "-c", "import sys; from deafm.cli import main; "
                                         "sys.exit(main(sys.argv[1:]))", "verify", "--quick", "--only", *FAST,
                                         "--jobs", "1", "--out", str(f)],
                                        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env,
                                        start_new_session=True)
                procs.append(proc)
                res = {}
                th = threading.Thread(target=_interrupt, args=(proc, rng.uniform(0.0, 2.5), res), daemon=True)
                th.start()
                runs.append((th, res))
            for th, _ in runs:
                th.join(90)
        finally:
            for proc in procs:
                _kill_group(proc)
        for (th, res), f, b in zip(runs, folders, before):
            assert not th.is_alive() and "code" in res, f"run into {f} did not end within 90 s of its start"
            codes.append(res["code"])
            lags.append(res["lag"])
            # finished before the signal (exit 0), or the signal came after the swap -- the verdict
            # line is printed after it -- and ended the process on its way out (-SIGINT): either way
            # the new report is in place, complete, and nothing is left beside it
            if res["code"] == 0 or "deafm verify: PASSED" in res["err"]:
                assert set(snapshot(f)) == set(b) and siblings(f) == [], res["err"]
                continue
            assert res["code"] == 130 and "left as it was before the run" in res["err"], res["err"]
            said.append(res["said"])
            assert snapshot(f) == b, res["err"]  # names and bytes
            assert siblings(f) == [], res["err"]  # no staging folder or lock left behind
    print("return codes", codes, "signal -> 'interrupted' max", max(said, default=None),
          "signal -> exit max", max(lags))
    return codes, said, lags


def _check_timing(said, lags):
    # the run stops within a second of the signal (measured 0.01 s on an idle machine); the
    # interpreter's shutdown after it (numpy, scipy, matplotlib unloaded: 0.2-0.3 s idle, up to
    # 2.4 s at load average 7 on 2 cores) is not the run's and is bounded loosely
    assert max(said) < 1.0, said
    assert max(lags) < 5.0, lags


def test_sigint_at_random_moments_leaves_the_folder_exactly_as_before(report, tmp_path):
    codes, said, lags = _interrupted_runs(report, tmp_path, 1, seed=9)
    assert codes.count(130) >= 3, codes
    # every interrupted run reached its own "interrupted" line (workers killed, staging removed) and
    # ended; how fast is timed in the slow variant only (no wall-clock bound in the default run)
    assert all(s is not None for s in said), said


@pytest.mark.slow
def test_sigint_twenty_times_leaves_the_folder_exactly_as_before(report, tmp_path):
    codes, said, lags = _interrupted_runs(report, tmp_path, 5, seed=20261216)
    assert codes.count(130) >= 15, codes
    _check_timing(said, lags)
