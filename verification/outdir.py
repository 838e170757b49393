"""The output folder of ``deafm verify``: a lock against concurrent runs, a staging folder, a swap.

A run never writes into the real folder ``DIR`` while it runs. It

1. takes the lock ``DIR/../.DIR.lock``: an exclusive ``flock`` on that file (which holds the pid),
   kept for the whole run and released by the kernel when the run ends, however it ends. A second
   run into the same folder is refused at once while the first holds it (never waits), naming the
   first's pid; a lock file nobody holds a lock on (a killed run's, or one copied from elsewhere,
   whatever pid it names -- pid 1 included) is stale and taken over, with that run's staging
   folder removed;
2. builds the whole report (figures, results.json, index.html) in the sibling staging folder
   ``DIR/../.DIR.staging-<pid>`` -- the workers write their figures there;
3. at the end swaps it in: ``DIR`` -> ``.DIR.old-<pid>``, staging -> ``DIR`` (two renames with
   SIGINT blocked), then removes the old one. Interrupted before the swap, the staging folder is
   removed and ``DIR`` is exactly as it was (or still absent).

Because the swap replaces the folder, ``DIR`` must be new, empty or an earlier report (a
``results.json`` of deafm verify in it); any other folder -- the working directory, a home folder --
is refused before anything runs, so no file that is not ours is ever removed.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import signal
from pathlib import Path

__all__ = ["OutputFolder"]

_OURS = {"index.html", "results.json"}


def _read_pid(fd: int) -> int:
    """The pid written in the lock file (0 when none can be read)."""
    try:
        return int(os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "0")
    except (OSError, ValueError):
        return 0


def _is_report(folder: Path) -> bool:
    try:
        data = json.loads((folder / "results.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and str(data.get("schema", "")).startswith("deafm-verify/")


class OutputFolder:
    """Lock, staging folder and swap for one run into ``out`` (module docstring). Use as a context
    manager; :attr:`staging` is where to write; :meth:`commit` swaps it in. Leaving the block
    without a commit (an exception, KeyboardInterrupt) removes the staging folder."""

    def __init__(self, out):
        self.out = Path(out)
        out_abs = self.out.resolve()
        cwd = Path.cwd().resolve()
        if out_abs == cwd or out_abs in cwd.parents:
            raise ValueError(f"--out {str(self.out)!r} is the working directory or one of its parents; "
                             "the report folder is replaced as a whole: give a new or report folder")
        if self.out.exists():
            if not self.out.is_dir():
                raise ValueError(f"--out {str(self.out)!r} exists and is not a folder")
            if any(self.out.iterdir()) and not _is_report(self.out):
                raise ValueError(f"--out {str(self.out)!r} is a folder with files that are not a deafm "
                                 "verify report (no results.json of ours); the report folder is replaced "
                                 "as a whole: give a new, empty or earlier report folder")
        self.parent = out_abs.parent
        name = out_abs.name
        self.pid = os.getpid()
        self.lock = self.parent / f".{name}.lock"
        self.staging = self.parent / f".{name}.staging-{self.pid}"
        self._old = self.parent / f".{name}.old-{self.pid}"
        self._name = name
        self._locked = False
        self._fd = -1
        self.committed = False

    # -- lock -------------------------------------------------------------------------------
    def _acquire(self) -> None:
        """Take the lock: an exclusive ``flock`` on the lock file, held by the open descriptor for
        the whole run (the kernel releases it when the holder exits, even by SIGKILL). Never waits:
        a lock held by a live run is refused at once, naming the pid written in the file; a file
        with no lock on it (its run was killed, or it was copied from elsewhere -- whatever pid it
        names) is stale and taken over, with that run's staging folder removed."""
        self.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(5):
            fd = os.open(self.lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                other = _read_pid(fd)
                os.close(fd)
                who = f"pid {other}" if other else "a process"
                raise ValueError(f"--out {str(self.out)!r}: another deafm verify ({who}) is writing this folder "
                                 f"(it holds the lock {self.lock}); wait for it to end, or give another "
                                 "--out") from None
            except BaseException:
                os.close(fd)
                raise
            # the lock is ours, unless the file was removed (by its previous holder's release) between
            # our open and our flock: then retry on the file now at the path
            try:
                same = os.stat(self.lock, follow_symlinks=False).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
            other = _read_pid(fd)
            if other and other != self.pid:  # a stale lock: its run was killed
                shutil.rmtree(self.parent / f".{self._name}.staging-{other}", ignore_errors=True)
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{self.pid}\n".encode(), 0)
            self._fd = fd
            self._locked = True
            return
        raise ValueError(f"--out {str(self.out)!r}: could not take the lock {self.lock} (it was replaced "
                         "repeatedly while being taken)")

    def _release(self) -> None:
        if self._locked:
            self.lock.unlink(missing_ok=True)  # first: a run that opened it before retries (inode check)
            os.close(self._fd)
            self._locked = False

    # -- staging and swap ---------------------------------------------------------------------
    def __enter__(self) -> "OutputFolder":
        self._acquire()
        try:
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging.mkdir()
        except BaseException:
            self._release()
            raise
        return self

    def commit(self) -> None:
        """Swap the staging folder in as ``out`` (SIGINT held off during the two renames)."""
        blocked = hasattr(signal, "pthread_sigmask")
        if blocked:
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            had = self.out.exists()
            if had:
                os.replace(self.out, self._old)
            os.replace(self.staging, self.out)
            self.committed = True
        finally:
            if blocked:
                signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        shutil.rmtree(self._old, ignore_errors=True)

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if not self.committed:
                shutil.rmtree(self.staging, ignore_errors=True)
        finally:
            self._release()
