"""Workers die with their parent (issue 18, Reliability: "Orphaned workers"): a pool of
:class:`deafm.sweeps.ProcessExecutor` -- the executor of ``deafm verify --jobs N`` and of
``deafm sweep --jobs N`` -- whose parent is killed by SIGKILL, and a ``--jobs 2`` sweep sent
SIGTERM, leave no worker process and no multiprocessing resource tracker alive.

Every subprocess is killed (its whole session) when a test fails; the waits are bounded."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")

# a verify-like parent: a started pool (no model preload: fast), its pids on stdout, two long tasks
_POOL = """
import json, sys, time
import multiprocessing.resource_tracker as rt
from deafm.sweeps.executors import ProcessExecutor
ex = ProcessExecutor(2, preload=()).start()
tracker = rt._resource_tracker._pid
print(json.dumps({"workers": ex.worker_pids(), "tracker": tracker}), flush=True)
for _ in ex.imap(time.sleep, [(120,), (120,)]):
    pass
"""


def _readline(proc, timeout=120.0) -> str:
    """A line of the child's stdout, waiting at most ``timeout`` s (a child that hangs fails the test)."""
    import select

    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    assert ready, f"no output from the child in {timeout} s"
    return proc.stdout.readline()


def _alive(pid: int) -> bool:
    """The process exists and is not a zombie (a dead orphan may wait unreaped under pid 1)."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return False
    state = text.rsplit(")", 1)[1].split()[0]
    return state not in ("Z", "X")


def _children(pid: int) -> list:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] not in ("Z", "X"):
                out.append(int(d.name))
    return out


def _wait_gone(pids, timeout=10.0) -> list:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        left = [p for p in pids if _alive(p)]
        if not left:
            return []
        time.sleep(0.05)
    return [p for p in pids if _alive(p)]


def _kill_all(proc, pids):
    for p in [proc.pid, *pids]:
        try:
            os.kill(p, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        pass


def test_a_pool_whose_parent_is_killed_leaves_no_worker_nor_tracker():
    proc = subprocess.Popen([sys.executable, "-c", _POOL], stdout=subprocess.PIPE, text=True,
                            start_new_session=True)
    pids = []
    try:
        info = json.loads(_readline(proc))
        pids = [*info["workers"], info["tracker"]]
        assert len(info["workers"]) == 2 and all(_alive(p) for p in pids)
        time.sleep(0.3)  # the tasks are running
        os.kill(proc.pid, signal.SIGKILL)  # the parent alone (what the OOM killer or kill -9 does)
        proc.wait(10)
        left = _wait_gone(pids)
        assert not left, f"still alive after the parent's SIGKILL: {left}"
    finally:
        _kill_all(proc, pids)
        proc.stdout.close()


def test_a_jobs_sweep_sent_sigterm_ends_with_its_workers(tmp_path):
    out = tmp_path / "t.nc"
    cmd = [sys.executable, "-m", "deafm.cli", "sweep", "simulate", "--model", "rom", "--grid", "phi_dc=0:90:40",
           "--option", "t_end=200", "--jobs", "2", "--out", str(out), "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    kids = []
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(kids) < 3:  # two workers and the resource tracker
            assert proc.poll() is None, proc.stderr.read()
            kids = _children(proc.pid)
            time.sleep(0.05)
        assert len(kids) >= 3, kids
        os.kill(proc.pid, signal.SIGTERM)  # what `timeout` and `kill` send, to the command alone
        code = proc.wait(20)
        err = proc.stderr.read()
        assert code == 128 + signal.SIGTERM, err
        assert "terminated" in err
        left = _wait_gone(kids)
        assert not left, f"still alive after the sweep's SIGTERM: {left}"
    finally:
        _kill_all(proc, kids)
        proc.stderr.close()
    # the lock went with the sweep: a rerun may go on (a different grid is refused as a different sweep,
    # not as a journal in use)
    from deafm.sweeps import sweep

    with pytest.raises(ValueError, match="different sweep"):
        sweep("equilibrium", {"phi_dc": [0.0]}, model="rom", out=out, progress=None)


def test_the_watchdog_ends_an_orphaned_process():
    # the mechanism alone, without a pool: a child whose parent exits is gone within a few intervals
    code = ("import os, sys, time\n"
            "from deafm.sweeps.executors import start_watchdog\n"
            "pid = os.fork()\n"
            "if pid == 0:\n"
            "    start_watchdog(os.getppid(), 0.05)\n"
            "    time.sleep(60)\n"
            "    os._exit(0)\n"
            "print(pid, flush=True)\n"
            "time.sleep(0.3)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, start_new_session=True)
    child = None
    try:
        child = int(_readline(proc))
        assert _alive(child)
        proc.wait(10)
        assert not _wait_gone([child], 5.0)
    finally:
        _kill_all(proc, [child] if child else [])
        proc.stdout.close()
