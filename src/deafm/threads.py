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

Where threads pay: a dense LU of many unknowns. :func:`dense_threads` gives a solve of n >=
:func:`dense_threads_min` unknowns (1024 by default, ``DEAFM_DENSE_THREADS_MIN`` to change it) the
thread counts the caller had before the enclosing :func:`single_threaded` block; the Newton solves
of harmonic balance (``n (2H + 1)`` unknowns) and the bordered solves of the continuation use it.
Measured on a 2-core AMD EPYC (OpenBLAS, ``numpy.linalg.solve``, 2 threads against 1): 0.61x at
n = 128, 0.76x at 353 (the FE at 16 elements, H = 5), 0.90x at 512, 0.94x at 768, 1.10x at 1024,
1.44x at 1536, 1.47x at 2048, 1.56x at 3072. Everything else in those solvers (the AFT samples, the
monodromy's 2n x 2n steps, eigenvalues of small matrices) stays on one thread: a whole FE orbit at
1216 unknowns with every call threaded took 0.60 s against 0.35 s single-threaded. With only the
dense solves threaded, an FE orbit at 64 elements, H = 7 (1920 unknowns) took 0.53 s against 0.86 s
(stability off; 0.92 against 1.37 s with the monodromy) and at 128 elements (3840) 4.5 against
5.4 s (``tests/benchmarks/test_bench_threads.py``). Sweep workers
and ``single_threaded(strict=True)`` blocks keep one thread for everything: their cores belong to
the other workers.
"""

from __future__ import annotations

import os
import threading
from contextlib import contextmanager

__all__ = ["single_threaded", "single_threaded_call", "pin_threads", "blas_threads", "refresh",
           "dense_threads", "dense_threads_min", "DENSE_THREADS_MIN"]

#: unknowns from which a dense LU gets the caller's BLAS threads back (module docstring)
DENSE_THREADS_MIN = 1024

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
def single_threaded(strict: bool = False):
    """Limit BLAS and OpenMP pools to one thread inside the block (re-entrant, per thread).
    ``strict``: no :func:`dense_threads` exception inside it either (a sweep point)."""
    depth = getattr(_state, "depth", 0)
    if depth:
        was = getattr(_state, "strict", False)
        _state.depth = depth + 1
        _state.strict = was or bool(strict)
        try:
            yield
        finally:
            _state.depth -= 1
            _state.strict = was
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
    _state.saved = changed
    _state.strict = bool(strict)
    try:
        yield
    finally:
        _state.depth = 0
        _state.saved = []
        _state.strict = False
        for lib, n in reversed(changed):
            lib.set_num_threads(n)


def dense_threads_min() -> int:
    """The unknowns from which :func:`dense_threads` restores the threads: ``DEAFM_DENSE_THREADS_MIN``
    (an integer >= 1) or :data:`DENSE_THREADS_MIN`."""
    raw = os.environ.get("DEAFM_DENSE_THREADS_MIN")
    if raw is None:
        return DENSE_THREADS_MIN
    try:
        n = int(raw)
    except ValueError:
        n = 0
    if n < 1:
        raise ValueError(f"DEAFM_DENSE_THREADS_MIN must be an integer >= 1 (unknowns of a dense solve "
                         f"from which BLAS threads are used), got {raw!r}")
    return n


@contextmanager
def dense_threads(n_unknowns: int):
    """Inside a :func:`single_threaded` block, give a dense solve of ``n_unknowns`` >=
    :func:`dense_threads_min` the BLAS threads the block took away (nothing to do outside such a
    block, below the size, or in a strict block)."""
    saved = getattr(_state, "saved", None)
    if not saved or getattr(_state, "strict", False) or n_unknowns < dense_threads_min():
        yield
        return
    for lib, n in saved:
        lib.set_num_threads(n)
    try:
        yield
    finally:
        for lib, _ in saved:
            lib.set_num_threads(1)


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
