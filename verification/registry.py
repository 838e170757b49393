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
under ``np.errstate(all="raise")`` with RuntimeWarning as an error (what the test suite does).
:func:`run_cases` runs the selection on an executor of :mod:`deafm.sweeps.executors` -- the one the
sweeps use: ``jobs`` spawned worker processes by default (single-threaded BLAS, SIGINT left to the
parent, which kills them at once), or a Dask cluster -- longest first, catches what a case raises
(status 'error', traceback kept) and times each case. The workers send their figures back with
their results and only this process writes files, so that the report is the same wherever the
cases ran and no worker writes after an interrupt.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import sys
import time
import traceback
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .checks import CaseResult

__all__ = ["Context", "case_ids", "load_case", "expected_checks", "import_failures", "run_case", "case_task",
           "case_executor", "run_cases"]


class Context:
    """What a case gets: the output folder, the quick flag, figure saving and timers.

    The models are imported plainly: a model that fails to import makes the case raise (status
    'error'), it never turns part of a case into a note. With ``out_dir=None`` the figures are kept
    in :attr:`files` ({name: PNG bytes}) for the caller to write (what the workers do)."""

    def __init__(self, case_id: str, out_dir, quick: bool = False):
        self.case_id = case_id
        self.out_dir = None if out_dir is None else Path(out_dir)
        self.quick = bool(quick)
        self.result = CaseResult(id=case_id, quick=self.quick)
        self.files: dict[str, bytes] = {}

    def rom_class(self):
        from deafm_rom.rom import ROM

        return ROM

    def fe_class(self):
        from deafm_fe import BeamFE

        return BeamFE

    def save_figure(self, fig, name: str) -> str:
        """Save ``fig`` as ``<case>-<name>.png`` in the output folder (atomically; or in
        :attr:`files` when there is none) and record it."""
        import matplotlib.pyplot as plt

        from deafm.plots import render

        fname = f"{self.case_id}-{name}.png"
        png = render(fig, "png", dpi=90)
        plt.close(fig)
        if self.out_dir is None:
            self.files[fname] = png
        else:
            from deafm.io import atomic_write_bytes

            atomic_write_bytes(self.out_dir / fname, png)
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


def _strict_from_env() -> bool:
    return os.environ.get("DEAFM_VERIFY_STRICT_FP") == "1"


def run_case(case_id: str, out_dir, quick: bool = False, strict: bool | None = None) -> dict:
    """Run one case, write its figures into ``out_dir`` and return its CaseResult as a dict.
    ``strict``: the floating-point discipline (default: ``DEAFM_VERIFY_STRICT_FP=1``)."""
    from deafm.io import atomic_write_bytes

    res, files = case_task(case_id, quick, _strict_from_env() if strict is None else strict)
    for fname, data in files.items():
        atomic_write_bytes(Path(out_dir) / fname, data)
    return res


def case_task(case_id: str, quick: bool, strict: bool) -> tuple[dict, dict]:
    """One case as an executor task: ``(CaseResult as a dict, {figure name: PNG bytes})``, all
    picklable; nothing is written (the caller writes the figures)."""
    import matplotlib

    matplotlib.use("Agg")
    mod = load_case(case_id)
    ctx = Context(case_id, None, quick)
    ctx.result.title = getattr(mod, "TITLE", "")
    t0 = time.perf_counter()
    try:
        fn = getattr(mod, "quick", None) if quick else None
        # strict: the test suite's floating-point discipline (tests/conftest.py), in the workers too;
        # otherwise numpy's defaults, whatever the calling process set: the same in every executor
        fp = {"all": "raise"} if strict else {"divide": "warn", "over": "warn", "invalid": "warn", "under": "ignore"}
        with np.errstate(**fp), warnings.catch_warnings():
            warnings.simplefilter("error" if strict else "default", RuntimeWarning)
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
    return res.as_dict(), {f: ctx.files[f] for f in res.figures if f in ctx.files}


def case_cost(case_id: str, quick: bool) -> float:
    """The case module's ``COST`` -- a number, or a function of ``quick`` -- its rough run time in
    seconds on the reference machine, used only to start long cases first (default 1)."""
    cost = getattr(load_case(case_id), "COST", 1.0)
    return float(cost(quick) if callable(cost) else cost)


def case_executor(jobs: int, n_cases: int | None = None, dask: str | None = None,
                  scheduler: str | None = None):
    """The executor for ``deafm verify``: ``jobs`` local worker processes (at most one per case;
    isolated even for one job), or a Dask ``LocalCluster`` (``dask="local"``, ``jobs`` workers) or
    running scheduler (``scheduler=ADDRESS``) -- :func:`deafm.sweeps.executors.make_executor`."""
    from deafm.sweeps.executors import MODELS, make_executor

    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    n = jobs if n_cases is None else max(1, min(jobs, n_cases))
    return make_executor(n, dask, scheduler, serial_for_one=False, preload=(MODELS, __name__))


def run_cases(ids, out_dir, quick: bool = False, jobs: int = 1, progress=None, isolate: bool = True,
              executor=None) -> list[dict]:
    """Run the cases ``ids`` (in that order in the result) on ``executor`` (any executor of
    :mod:`deafm.sweeps.executors`; the caller closes it), or by default on ``jobs`` worker
    processes (``isolate=False``: all in this process, one after the other). The figures are
    written into ``out_dir`` here, as each case's result arrives.

    ``progress(i, n, result_dict)`` is called as each case finishes (default: a line on stderr).
    """
    from deafm.io import atomic_write_bytes
    from deafm.sweeps.executors import SerialExecutor

    ids = list(ids)
    for cid in ids:
        load_case(cid)  # unknown ids fail before anything runs
    if progress is None:
        def progress(i, n, r):
            ok = f"{r['n_passed']}/{r['n_checks']} checks" if r["status"] == "ok" else r["status"].upper()
            print(f"[{i}/{n}] {r['id']:<20s} {ok:<16s} {r['elapsed']:6.2f} s", file=sys.stderr, flush=True)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    n = len(ids)
    own = executor is None
    if own:
        # worker processes run single-threaded BLAS: the models make many tiny dense solves, for
        # which OpenBLAS threads only contend (a FE static curve: 4.9 s threaded vs 0.65 s
        # single-threaded on this 2-core machine under load)
        executor = case_executor(jobs, n) if isolate else SerialExecutor()
    # longest first (a case's COST, its rough run time in seconds): the workers then end with the
    # short cases instead of waiting on a long one started last (list scheduling)
    order = sorted(ids, key=lambda cid: -case_cost(cid, quick))
    strict = _strict_from_env()
    results: dict[str, dict] = {}
    try:
        it = executor.imap(case_task, [(cid, bool(quick), strict) for cid in order])
        for i, (k, (res, files)) in enumerate(it, 1):
            for fname, data in files.items():
                atomic_write_bytes(Path(out_dir) / fname, data)
            results[order[k]] = res
            progress(i, n, res)
    except BaseException:  # KeyboardInterrupt above all: stop the workers now, not after their case
        executor.kill()
        raise
    finally:
        if own:
            executor.close()
    return [results[cid] for cid in ids]
