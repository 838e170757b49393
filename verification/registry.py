"""The case registry and the runner.

A case is a module in :mod:`verification.cases` with

* ``ID`` -- the stable case id (``"sec5-coefficients"``, ``"fig02"``, ...); the module name is the
  id with ``-`` replaced by ``_`` (Python module names cannot hold hyphens);
* ``TITLE`` -- one line;
* ``ORDER`` -- an integer, the position in the report (optional, default 100);
* ``run(ctx) -> CaseResult`` -- the full computation; ``ctx.quick`` asks for the fast variant
  (coarser meshes, shorter runs, fewer points), or the module defines ``quick(ctx)`` for it;
* ``CHECKS`` -- the names of the checks the case must produce: a tuple, or a function of ``quick``
  returning one. A declared check the run did not produce is listed under ``missing``, a produced
  one the case did not declare under ``undeclared``; either fails the run (a case cannot skip part
  of itself unseen).

Adding a case is adding a file. With ``DEAFM_VERIFY_STRICT_FP=1`` in the environment the cases run
under ``np.errstate(all="raise")`` with RuntimeWarning as an error (what the test suite does). :func:`run_cases` runs the selection in ``jobs`` spawned worker processes
(spawned, single-threaded BLAS, SIGINT left to the parent, which kills them at once), catches what a case raises (status 'error', traceback kept) and times each case.
"""

from __future__ import annotations

import importlib
import multiprocessing as mp
import os
import pkgutil
import sys
import time
import traceback
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .checks import CaseResult

_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

__all__ = ["Context", "case_ids", "load_case", "expected_checks", "import_failures", "run_case", "run_cases"]


class Context:
    """What a case gets: the output folder, the quick flag, figure saving and timers.

    The models are imported plainly: a model that fails to import makes the case raise (status
    'error'), it never turns part of a case into a note."""

    def __init__(self, case_id: str, out_dir, quick: bool = False):
        self.case_id = case_id
        self.out_dir = Path(out_dir)
        self.quick = bool(quick)
        self.result = CaseResult(id=case_id, quick=self.quick)

    def rom_class(self):
        from deafm_rom.rom import ROM

        return ROM

    def fe_class(self):
        from deafm_fe import BeamFE

        return BeamFE

    def save_figure(self, fig, name: str) -> str:
        """Save ``fig`` as ``<case>-<name>.png`` in the output folder (atomically) and record it."""
        import io

        import matplotlib.pyplot as plt

        from deafm.io import atomic_write_bytes

        fname = f"{self.case_id}-{name}.png"
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=90)
        plt.close(fig)
        atomic_write_bytes(self.out_dir / fname, buf.getvalue())
        self.result.figures.append(fname)
        return fname

    @contextmanager
    def timer(self, label: str):
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.result.timings[label] = self.result.timings.get(label, 0.0) + time.perf_counter() - t0

    def record_params(self, label: str, params) -> None:
        from deafm.io import to_jsonable

        self.result.params[label] = to_jsonable(params.as_dict())


def _cases_package():
    from . import cases

    return cases


def _all_modules():
    pkg = _cases_package()
    mods = []
    for info in pkgutil.iter_modules(pkg.__path__):
        if info.name.startswith("_"):
            continue
        mods.append(importlib.import_module(f"{pkg.__name__}.{info.name}"))
    return mods


def case_ids() -> list[str]:
    """Every registered case id, in report order."""
    mods = [m for m in _all_modules() if hasattr(m, "ID") and hasattr(m, "run")]
    mods.sort(key=lambda m: (getattr(m, "ORDER", 100), m.ID))
    return [m.ID for m in mods]


def load_case(case_id: str):
    """The module of case ``case_id``; ValueError listing the known ids when it does not exist."""
    name = case_id.replace("-", "_")
    try:
        mod = importlib.import_module(f"{_cases_package().__name__}.{name}")
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.endswith(name):
            raise ValueError(f"unknown case id {case_id!r}; known: {', '.join(case_ids())}") from None
        raise
    if getattr(mod, "ID", None) != case_id:
        raise ValueError(f"unknown case id {case_id!r}; known: {', '.join(case_ids())}")
    return mod


def expected_checks(mod, quick: bool) -> list[str]:
    """The check names case module ``mod`` declares for the variant ``quick`` (its ``CHECKS``)."""
    decl = getattr(mod, "CHECKS", None)
    if decl is None:
        raise ValueError(f"case {getattr(mod, 'ID', None) or mod.__name__!r} declares no CHECKS")
    names = list(decl(bool(quick)) if callable(decl) else decl)
    if len(set(names)) != len(names):
        raise ValueError(f"case {mod.ID!r}: CHECKS repeats a name")
    return names


def _account(res: CaseResult, mod, quick: bool) -> None:
    """Compare the checks a case produced with those it declared (``missing``, ``undeclared``)."""
    want = expected_checks(mod, quick)
    got = [c.name for c in res.checks]
    res.missing = [n for n in want if n not in got]
    res.undeclared = [n for n in got if n not in want]


def import_failures(packages=("deafm", "deafm_rom", "deafm_fe")) -> dict[str, str]:
    """Import every module of ``packages``; ``{module: 'ExceptionType: message'}`` for those that fail.

    A module that fails to import fails the run even if no case happens to use it."""
    out = {}
    for name in packages:
        try:
            pkg = importlib.import_module(name)
        except Exception as exc:  # noqa: BLE001 - any failure to import is reported
            out[name] = f"{type(exc).__name__}: {exc}"
            continue
        for info in pkgutil.walk_packages(pkg.__path__, prefix=f"{name}."):
            try:
                importlib.import_module(info.name)
            except Exception as exc:  # noqa: BLE001
                out[info.name] = f"{type(exc).__name__}: {exc}"
    return out


def run_case(case_id: str, out_dir, quick: bool = False) -> dict:
    """Run one case and return its CaseResult as a dict (picklable, for the process pool)."""
    import matplotlib

    matplotlib.use("Agg")
    mod = load_case(case_id)
    ctx = Context(case_id, out_dir, quick)
    strict = os.environ.get("DEAFM_VERIFY_STRICT_FP") == "1"
    ctx.result.title = getattr(mod, "TITLE", "")
    t0 = time.perf_counter()
    try:
        fn = getattr(mod, "quick", None) if quick else None
        with np.errstate(**({"all": "raise"} if strict else {})), warnings.catch_warnings():
            if strict:  # the test suite's floating-point discipline (tests/conftest.py), in the workers too
                warnings.simplefilter("error", RuntimeWarning)
            res = (fn or mod.run)(ctx)
        if res is None:
            res = ctx.result
        if not isinstance(res, CaseResult):
            raise TypeError(f"case {case_id!r}: run() must return a CaseResult, got {type(res).__name__}")
    except Exception:  # a failing case is a result, not the end of the suite
        res = ctx.result
        res.status, res.error = "error", traceback.format_exc()
    res.elapsed = time.perf_counter() - t0
    res.quick = bool(quick)
    if res.status == "ok":
        try:
            _account(res, mod, quick)
        except ValueError as exc:
            res.status, res.error = "error", str(exc)
    if not res.title:
        res.title = getattr(mod, "TITLE", "")
    return res.as_dict()


def case_cost(case_id: str, quick: bool) -> float:
    """The case module's ``COST`` -- a number, or a function of ``quick`` -- its rough run time in
    seconds on the reference machine, used only to start long cases first (default 1)."""
    cost = getattr(load_case(case_id), "COST", 1.0)
    return float(cost(quick) if callable(cost) else cost)


def _worker_init() -> None:
    """Workers ignore SIGINT: the parent decides (Ctrl-C reaches the whole process group) and
    kills them (:func:`_kill_pool`), so no worker finishes its case and writes after an interrupt."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _kill_pool(pool) -> None:
    """Kill the pool's worker processes at once and wait (briefly) until they are gone."""
    procs = list((getattr(pool, "_processes", None) or {}).values())  # no public handle on them
    for proc in procs:
        try:
            proc.kill()
        except (OSError, ValueError):
            pass
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        try:
            proc.join(1.0)
        except (OSError, ValueError, AssertionError):
            pass


def run_cases(ids, out_dir, quick: bool = False, jobs: int = 1, progress=None, isolate: bool = True) -> list[dict]:
    """Run the cases ``ids`` (in that order in the result), ``jobs`` worker processes at a time
    (``isolate=False``: all in this process, one after the other).

    ``progress(i, n, result_dict)`` is called as each case finishes (default: a line on stderr).
    """
    ids = list(ids)
    for cid in ids:
        load_case(cid)  # unknown ids fail before anything runs
    if progress is None:
        def progress(i, n, r):
            ok = f"{r['n_passed']}/{r['n_checks']} checks" if r["status"] == "ok" else r["status"].upper()
            print(f"[{i}/{n}] {r['id']:<20s} {ok:<16s} {r['elapsed']:6.2f} s", file=sys.stderr, flush=True)
    results: dict[str, dict] = {}
    n = len(ids)
    if jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    if not isolate:
        for i, cid in enumerate(ids, 1):
            results[cid] = run_case(cid, out_dir, quick)
            progress(i, n, results[cid])
        return [results[cid] for cid in ids]
    # Worker processes are spawned with single-threaded BLAS: the models make many tiny dense
    # solves, for which OpenBLAS threads only contend (a FE static curve: 4.9 s threaded vs
    # 0.65 s single-threaded on this 2-core machine under load).
    saved = {k: os.environ.get(k) for k in _THREAD_VARS}
    os.environ.update({k: "1" for k in _THREAD_VARS})  # inherited by the workers (started lazily)
    try:

        pool = ProcessPoolExecutor(max_workers=min(int(jobs), n) or 1, mp_context=mp.get_context("spawn"),
                                   initializer=_worker_init)
        try:
            # longest first (a case's COST, its rough run time in seconds): the pool then ends with
            # the short cases instead of waiting on a long one started last (list scheduling)
            order = sorted(ids, key=lambda cid: -case_cost(cid, quick))
            futures = {pool.submit(run_case, cid, str(out_dir), quick): cid for cid in order}
            for i, fut in enumerate(as_completed(futures), 1):
                cid = futures[fut]
                results[cid] = fut.result()
                progress(i, n, results[cid])
        except BaseException:  # KeyboardInterrupt above all: stop the workers now, not after their case
            _kill_pool(pool)
            raise
        pool.shutdown()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return [results[cid] for cid in ids]
