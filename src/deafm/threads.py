"""Single-threaded BLAS/OpenMP kernels, whatever the environment (issue 10).

The FE's banded products and solves (kl = ku = 3) and the 5 x 16 element products are far too
thin to gain from BLAS threads: with OpenBLAS threads left on, a generalized-alpha step at 8192
elements costs ~4x more than single-threaded. :func:`single_threaded` limits every BLAS and
OpenMP pool loaded in the process to one thread for the duration of a block, through
``threadpoolctl``, and restores the previous limits afterwards.

It is cheap enough to wrap one time step: the ``ThreadpoolController`` (which scans the loaded
libraries, ~0.6 ms) is built once and reused, a block costs a few microseconds (the pools' own
get/set calls), and nested blocks in the same thread cost nothing (only the outermost one changes
the limits). :func:`pin_threads` sets the limit
for good, for worker processes that only run kernels.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager

__all__ = ["single_threaded", "single_threaded_call", "pin_threads", "blas_threads", "refresh"]

_state = threading.local()
_controller = None
_lock = threading.Lock()


def _get_controller():
    """The shared controller; rebuilt when a BLAS/OpenMP library was loaded after it was made."""
    global _controller
    from threadpoolctl import ThreadpoolController

    with _lock:
        if _controller is None:
            _controller = ThreadpoolController()
        return _controller


def refresh() -> None:
    """Forget the cached controller (call after importing a module that loads another BLAS)."""
    global _controller
    with _lock:
        _controller = None


@contextmanager
def single_threaded():
    """Limit BLAS and OpenMP pools to one thread inside the block (re-entrant, per thread)."""
    depth = getattr(_state, "depth", 0)
    if depth:
        _state.depth = depth + 1
        try:
            yield
        finally:
            _state.depth -= 1
        return
    # the pools' own get/set calls (~1 us each) rather than ThreadpoolController.limit (~12 us):
    # only the pools not already at one thread are changed, and only they are restored
    changed = []
    for lib in _get_controller().lib_controllers:
        n = lib.get_num_threads()
        if n is not None and n != 1:
            lib.set_num_threads(1)
            changed.append((lib, n))
    _state.depth = 1
    try:
        yield
    finally:
        _state.depth = 0
        for lib, n in reversed(changed):
            lib.set_num_threads(n)


def pin_threads() -> None:
    """Limit every loaded BLAS/OpenMP pool to one thread for the rest of the process (sweep and
    verification workers). Libraries loaded later are limited by :func:`single_threaded` blocks."""
    refresh()
    _get_controller().limit(limits=1)


def blas_threads() -> int:
    """The largest thread count of the loaded BLAS/OpenMP pools (1 inside :func:`single_threaded`)."""
    info = _get_controller().info()
    return max((int(i["num_threads"]) for i in info), default=1)


def single_threaded_call(fun):
    """Decorator: run ``fun`` inside :func:`single_threaded`."""
    import functools

    @functools.wraps(fun)
    def wrapper(*args, **kwargs):
        with single_threaded():
            return fun(*args, **kwargs)

    return wrapper
