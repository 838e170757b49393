"""Progress of long runs on stderr: a callback the models' loops call with the fraction done.

``simulate`` (ROM and FE), the static-curve continuation and the convergence studies take an
optional ``progress=`` callable, called as ``progress(fraction)`` with ``fraction`` in [0, 1] (time
reached / t_end, steps taken / max_steps, ...). :class:`Progress` is such a callable: it stays
silent for the first ``delay`` seconds (runs shorter than about 2 s print nothing), then rewrites
one line ``label: 42% (12.3 s)`` at most every ``interval`` seconds, and ends it with ``label: done``
or, when the run was interrupted or failed, ``label: stopped at 42.0%`` (before the caller's
"interrupted" or error line). A call costs one clock read
and a comparison (measured in tests/benchmarks/test_progress_overhead.py), so the models can call
it from their hot loops; ``progress=None`` costs nothing at all.

Loops whose length is not known in advance (the pseudo-arclength continuation of
:mod:`deafm.continuation`, which turns at folds) report a count instead, ``progress(None, "17
points")``, to the callback made *active* by the caller (:func:`active` / :func:`current`), so no
model signature has to carry it.
"""

from __future__ import annotations

import contextlib
import contextvars
import sys
import time

__all__ = ["Progress", "for_run", "run_progress", "active", "current", "DELAY"]

_ACTIVE = contextvars.ContextVar("deafm_progress", default=None)

#: Seconds of silence before the first status line of a CLI run (:func:`for_run`).
DELAY = 2.0


class Progress:
    """Callable ``progress(fraction)`` writing a throttled status line to ``stream``."""

    def __init__(self, label: str, stream=None, delay: float = 2.0, interval: float = 0.5, clock=time.monotonic):
        self.label = str(label)
        self.stream = sys.stderr if stream is None else stream
        self.delay, self.interval, self.clock = float(delay), float(interval), clock
        self.t0 = clock()
        self._next = self.t0 + self.delay
        self.shown = False
        self.fraction = None  # the last fraction shown (None: a count, or nothing shown)

    def __call__(self, fraction, detail: str | None = None) -> None:
        now = self.clock()
        if now < self._next:
            return
        self._next = now + self.interval
        if fraction is None:  # a loop of unknown length: what it has done so far
            status = detail or "working"
        else:
            f = min(max(float(fraction), 0.0), 1.0)
            self.fraction = f
            status = f"{100.0 * f:5.1f}%" + (f", {detail}" if detail else "")
        self.shown = True
        self.stream.write(f"\r{self.label}: {status} ({now - self.t0:.1f} s)\x1b[K")
        self.stream.flush()

    def close(self, stopped: bool = False) -> None:
        """End the status line (only if one was written): ``label: done (t s)``, or with
        ``stopped`` (the run was interrupted or failed) ``label: stopped at 42.0% (t s)`` -- never
        "done" for a run that did not finish."""
        if self.shown:
            if stopped:
                at = f" at {100.0 * self.fraction:.1f}%" if self.fraction is not None else ""
                status = f"stopped{at}"
            else:
                status = "done"
            self.stream.write(f"\r{self.label}: {status} ({self.clock() - self.t0:.1f} s)\n")
            self.stream.flush()
            self.shown = False

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc):
        self.close(stopped=exc_type is not None)
        return False


def for_run(args, label: str, stream=None):
    """The Progress for a CLI run, or None: off with ``--quiet`` and when stderr is not a terminal,
    unless ``--progress`` asks for it."""
    stream = sys.stderr if stream is None else stream
    if getattr(args, "quiet", False):
        return None
    if not getattr(args, "progress", False):
        isatty = getattr(stream, "isatty", None)
        if not (isatty and isatty()):
            return None
    return Progress(label, stream=stream, delay=DELAY)


@contextlib.contextmanager
def active(progress):
    """Make ``progress`` (a callable or None) the one :func:`current` returns inside the block."""
    token = _ACTIVE.set(progress)
    try:
        yield progress
    finally:
        _ACTIVE.reset(token)


def current():
    """The active progress callback (:func:`active`), or None."""
    return _ACTIVE.get()


@contextlib.contextmanager
def run_progress(args, label: str, stream=None):
    """``with run_progress(args, label) as prog:`` -- :func:`for_run`'s Progress (or None), active
    inside the block and its line ended afterwards."""
    prog = for_run(args, label, stream)
    with active(prog):
        try:
            yield prog
        except BaseException:  # Ctrl-C or an error: the line says "stopped", the caller says why
            if prog is not None:
                prog.close(stopped=True)
            raise
        if prog is not None:
            prog.close()
