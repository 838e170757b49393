"""``deafm sweep``: a parameter sweep from the command line (entry point ``deafm.commands``).

    deafm sweep TASK --model rom|fe [--preset P] [--params FILE] [--set key=value ...]
                (--grid key=lo:hi:n | --grid key=v1,v2,... [...] | --points FILE.json)
                [--option key=value ...] --out FILE.nc
                [--jobs N | --dask local [--jobs N] | --scheduler ADDRESS] [--retry-failed]
                [--max-points N] [--quiet | --progress] [--traceback]

``--preset``, ``--params`` and ``--set`` are those of the model commands (:mod:`deafm.cli_common`):
``--set`` takes Params fields and the model keys n_elements, n_modes, formulation, spelled as in
``deafm rom|fe`` and in ``--grid``. ``--points`` reads a JSON list of {key: value} objects. The
points done and the ETA are shown on a terminal or with ``--progress``; the closing summary unless
``--quiet``. Rerunning the same command resumes from the journal
``FILE.nc.points/``. Everything is checked before the first point (:mod:`.engine`); SIGTERM
ends the sweep with exit 143 after its workers (the points done stay in the journal).
"""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["register", "main"]


def register(subparsers) -> None:
    from ..cli_common import add_input_args
    from .executors import MAX_JOBS_PER_CPU
    from .grid import MAX_POINTS, MODEL_KEYS
    from .tasks import TASKS, UNAVAILABLE

    p = subparsers.add_parser(
        "sweep", help="parameter sweep over a grid, on local processes or Dask",
        description="Run a task at every point of a parameter grid; results to a netCDF Dataset.",
        epilog="tasks: " + ", ".join(TASKS) + ". Not sweep tasks: "
               + "; ".join(f"{k} ({v})" for k, v in UNAVAILABLE.items()),
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("task", metavar="TASK", help="one of: " + ", ".join(TASKS))
    p.add_argument("--model", required=True, help="model name (entry points deafm.models: rom, fe)")
    add_input_args(p, model_keys=dict.fromkeys(MODEL_KEYS))  # --preset --params --set, the run options
    p.add_argument("--grid", action="append", default=[], metavar="KEY=LO:HI:N|KEY=V1,V2",
                   help="a swept axis (repeatable; the Dataset has one dimension per axis)")
    p.add_argument("--points", metavar="FILE.json", help="a JSON list of points {key: value} instead of --grid")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="task option, e.g. k=3 (frequencies), t_end=10 (simulate)")
    p.add_argument("--out", required=True, metavar="FILE.nc", help="netCDF output (journal beside it)")
    ex = p.add_mutually_exclusive_group()
    ex.add_argument("--dask", metavar="local", help="run on a Dask LocalCluster (--jobs workers)")
    ex.add_argument("--scheduler", metavar="ADDRESS", help="run on a running Dask cluster, e.g. tcp://host:8786")
    p.add_argument("--jobs", type=int, default=None,
                   help=f"local worker processes (default 1; at most {MAX_JOBS_PER_CPU} per CPU)")
    p.add_argument("--max-points", type=int, default=MAX_POINTS, metavar="N",
                   help=f"refuse a grid of more than N points (default {MAX_POINTS})")
    p.add_argument("--retry-failed", action="store_true", help="recompute points that failed before")
    p.set_defaults(func=main)


def _options(items):
    out = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"--option expects KEY=VALUE, got {item!r}")
        k, v = (s.strip() for s in item.split("=", 1))
        out[k] = v
    return out


class Terminated(SystemExit):
    """SIGTERM during a sweep: raised in the main thread so that the executor's and the journal's
    clean-up run (workers killed, lock released); exit code 128 + SIGTERM."""


def _on_sigterm(signum, frame):
    raise Terminated(128 + signum)


def _sigterm_handler():
    """Install :func:`_on_sigterm` (main thread only); returns the handler to restore, or None."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _on_sigterm)


def main(args) -> int:
    from ..cli_common import model_options, params_from_args, parse_set, progress_wanted
    from .engine import run_sweep
    from .executors import make_executor
    from .grid import axis_values

    model_kw = {}
    for k, v in model_options(args).items():  # typed and checked as a grid axis is (integers >= 1, a formulation)
        values = axis_values(k, [v] if k == "formulation" else v, "--set").tolist()
        if len(values) != 1:
            raise ValueError(f"--set {k}={v}: a fixed key takes one value, got {len(values)}; sweep it with --grid")
        model_kw[k] = values[0]
    pset = parse_set(args.set, args.model_key_defaults)
    base = params_from_args(args)
    if args.points and args.grid:
        raise ValueError("give either --grid axes or --points FILE, not both")
    if args.points:
        try:
            with open(args.points) as fh:
                grid = json.load(fh)
        except (OSError, ValueError) as exc:
            raise ValueError(f"--points {args.points!r}: cannot read a JSON list of points ({exc})") from None
        if not isinstance(grid, list) or not grid:
            raise ValueError(f"--points {args.points!r} must hold a non-empty JSON list of {{key: value}} objects")
    elif args.grid:
        grid = list(args.grid)
    else:
        raise ValueError("give at least one --grid key=lo:hi:n (or key=v1,v2,...) or --points FILE")
    import signal

    from .engine import _ExecutorFactory
    from .executors import check_executor_args

    check_executor_args(args.jobs, args.dask, args.scheduler)
    previous = _sigterm_handler()
    quiet = getattr(args, "quiet", False)
    try:
        # the executor (a Dask cluster, a process pool) is made once every check has passed
        _, stats = run_sweep(args.task, grid, base=base, model=args.model,
                             executor=_ExecutorFactory(lambda: make_executor(args.jobs, args.dask, args.scheduler)),
                             options=_options(args.option), model_options=model_kw, out=args.out,
                             retry_failed=args.retry_failed,
                             progress=sys.stderr if progress_wanted(args) else None,
                             max_points=args.max_points, set_keys=tuple(pset))
    except Terminated:
        print("deafm: terminated (SIGTERM); the points done are in the journal, rerun to resume", file=sys.stderr)
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    if not quiet and not progress_wanted(args):  # the engine printed it with the progress otherwise
        wrote = f"; wrote {stats.out}" if stats.out is not None else ""
        print(f"deafm sweep: {stats.n_points} points: {stats.computed} computed, {stats.reused} reused from an "
              f"earlier run, {stats.failed} failed{wrote}", file=sys.stderr)
    return 0 if stats.failed == 0 else 1
