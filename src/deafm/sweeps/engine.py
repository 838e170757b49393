"""The sweep engine: ``sweep(task, grid, base=params, model="rom", executor=...)`` -> Dataset.

1. validate everything up front: task, options, model and its keys, grid (ValueError naming the
   bad key or value), its size (at most ``max_points``, counted before any axis is built), the
   task's model-dependent options on the grid's models (:meth:`Task.precheck`: the same checks as
   ``rom simulate`` / ``fe simulate``, ``k`` against the degrees of freedom ...), the size of the
   results, ``out`` (a file, not a folder or a device) and the executor;
2. open the journal (``out`` given; locked for the whole sweep): points already on disk are
   reused, not recomputed, each one checked against the sweep's identity (:mod:`.journal`);
3. send the missing points to the executor and store each result as it arrives (a failure is a
   record with its message; the sweep goes on);
4. assemble the Dataset in point order and write it atomically to ``out``.

Progress goes to ``progress`` (stderr by default): points done, failed, ETA; the last line says
how many points were computed and how many reused from an earlier run.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from dataclasses import dataclass

from ..params import Params
from . import dataset as _ds
from .grid import MAX_POINTS, MODEL_KEYS, make_grid
from .journal import Journal, journal_dir
from .models import check_model_keys, load_model
from .point import run_point
from .tasks import check_options, get_task

__all__ = ["sweep", "run_sweep", "sweep_identity", "SweepStats"]

FORMAT = 4  # journal and Dataset layout version (2: one .npy record per point; 3: static_curve pull-off;
#            4: a digest in every record, binding it to the manifest and its point)


@dataclass
class SweepStats:
    n_points: int
    computed: int
    reused: int
    failed: int
    elapsed: float
    out: str | None


class _Progress:
    def __init__(self, stream, total, todo, interval=1.0):
        self.stream, self.total, self.todo, self.interval = stream, total, todo, interval
        self.t0 = time.monotonic()
        self.last = -1e9
        self.done = 0
        self.failed = 0

    def update(self, failed: bool, force=False):
        self.done += 1
        self.failed += bool(failed)
        now = time.monotonic()
        if self.stream is None or not (force or now - self.last >= self.interval or self.done == self.todo):
            return
        self.last = now
        rate = (now - self.t0) / self.done
        eta = rate * (self.todo - self.done)
        self.stream.write(f"deafm sweep: {self.done}/{self.todo} points done, {self.failed} failed, "
                          f"ETA {_hms(eta)}\n")
        self.stream.flush()


def _hms(s: float) -> str:
    s = int(round(s))
    return f"{s // 3600:d}:{s // 60 % 60:02d}:{s % 60:02d}"


#: bytes of the assembled Dataset at most (the task's outputs at every point): beyond it a sweep is
#: refused before anything is allocated (a task option such as k or max_points sizes the outputs)
MAX_DATASET_BYTES = 4 << 30


def _check_size(t, opts, g) -> None:
    per_point = 0
    for name, (_, shape, dtype, _) in t.outputs(opts).items():
        per_point += math.prod(int(n) for n in shape) * (8 if dtype != "str" else 64)
    total = per_point * g.size
    if total > MAX_DATASET_BYTES:
        raise ValueError(f"the sweep's results would take {total / 2**30:.3g} GiB ({g.size} points x "
                         f"{per_point} bytes, sized by the options {opts}), more than {MAX_DATASET_BYTES >> 30} GiB: "
                         "refused before anything is allocated; reduce the grid or the option that sizes the outputs")


def _model_combos(g, limit=256):
    """Assignments that cover the grid's model keys: point 0 with each model-key axis's values in
    turn (a list of points: its distinct model-key combinations, at most ``limit``)."""
    first = g.point(0)
    if g.is_list:
        out, seen = [], set()
        for p in g.points:
            key = tuple((k, p[k]) for k in MODEL_KEYS if k in p)
            if key not in seen:
                seen.add(key)
                out.append(dict(p))
            if len(out) >= limit:
                break
        return out
    out = [first]
    for key, values in g.axes:
        if key in MODEL_KEYS:
            out += [dict(first, **{key: v}) for v in values[1:limit].tolist()]
    return out


def _precheck(t, opts, g, job) -> None:
    """The task's model-dependent checks (:meth:`Task.precheck`, the model's own construction
    checks) on the models of the grid, before any point runs: refused (ValueError) when they fail
    on every model checked -- then every point would fail the same way -- and left to the points
    (each one a failure with its message) when only some do."""
    from .models import build_model
    from .tasks import static_range

    if t.name == "static_curve":
        if "Z" in g.keys:
            zs = [p["Z"] for p in g.points] if g.is_list else dict(g.axes)["Z"].tolist()
        else:
            zs = [job["base"]["Z"]]
        errors = []
        for z in zs:
            try:
                static_range(z, opts)
                return
            except ValueError as exc:
                errors.append(exc)
        raise ValueError(f"checked before any point ran: {errors[0]}")
    first_error, passed = None, False
    for assign in _model_combos(g):
        try:
            pkw = {k: v for k, v in assign.items() if k not in MODEL_KEYS}
            mkw = dict(job["model_keys"])
            mkw.update({k: v for k, v in assign.items() if k in MODEL_KEYS})
            params = Params(**job["base"]).replace(**pkw)
            t.precheck(build_model(job["model"], params, **mkw), opts)
            passed = True
            break
        except ValueError as exc:
            first_error = first_error or (assign, exc)
        except Exception:  # noqa: BLE001 - a solver failure is the point's to report, not a refusal
            passed = True
            break
    if not passed and first_error is not None:
        assign, exc = first_error
        raise ValueError(f"checked before any point ran (at {assign}): {exc}") from None


def _is_executor(obj) -> bool:
    return all(callable(getattr(obj, m, None)) for m in ("submit_all", "imap", "close"))


def _check_executor(executor) -> None:
    if executor is None or isinstance(executor, _ExecutorFactory):
        return
    if not _is_executor(executor):
        raise ValueError(f"executor must be an executor object (deafm.sweeps.SerialExecutor(), ProcessExecutor(n), "
                         f"DaskExecutor(...)) or None (this process), got {executor!r}")


class _ExecutorFactory:
    """``run_sweep(executor=_ExecutorFactory(make))``: the executor made by ``make()`` once every
    check has passed and there are points to compute (the command line: no Dask cluster is started
    for a sweep that is refused), and closed by the sweep."""

    def __init__(self, make):
        self.make = make


def _prepare(task, grid, base, model, options, model_options, set_keys=(), max_points=MAX_POINTS):
    t = get_task(task)
    opts = check_options(t, options)
    if base is None:
        from ..presets import paper

        base = paper()
    if not isinstance(base, Params):
        raise ValueError(f"base must be a deafm.Params, got {type(base).__name__}")
    cls = load_model(model)
    if not hasattr(cls, t.method):
        raise ValueError(f"task {task!r} is not available for model {model!r} ({cls.__name__} has no {t.method}())")
    model_options = dict(model_options or {})
    bad = sorted(set(model_options) - set(MODEL_KEYS))
    if bad:
        raise ValueError(f"model_options key {bad[0]!r} is not one of {', '.join(MODEL_KEYS)}")
    check_model_keys(model, model_options)
    for k, v in model_options.items():
        from .grid import axis_values

        model_options[k] = axis_values(k, [v], "model option").tolist()[0]
    g = make_grid(grid, base, fixed=tuple(model_options) + tuple(set_keys), max_points=max_points)
    check_model_keys(model, [k for k in g.keys if k in MODEL_KEYS])
    job = {"task": t.name, "options": opts, "model": model, "base": dataclasses.asdict(base),
           "model_keys": model_options}
    return t, opts, g, job, cls


def _attrs(job, grid, cls):
    attrs = {"title": f"deafm sweep: {job['task']} ({job['model']})", "task": job["task"], "model": job["model"],
             "model_class": f"{cls.__module__}.{cls.__qualname__}", "format": FORMAT,
             "params": _ds.json_attr(job["base"]), "model_keys": _ds.json_attr(job["model_keys"]),
             "options": _ds.json_attr(job["options"]), "grid": _ds.json_attr(grid.describe()),
             "swept": _ds.json_attr(list(grid.keys))}
    for k, v in job["base"].items():
        attrs[f"param_{k}"] = int(v) if isinstance(v, bool) else v
    for k, v in _ds.versions().items():
        attrs[f"version_{k}"] = v
    return attrs


def sweep_identity(task, grid, base=None, model="rom", options=None, model_options=None, max_points=MAX_POINTS) -> dict:
    """The identity of a sweep (what its journal's manifest holds and its records are bound to)."""
    t, opts, g, job, cls = _prepare(task, grid, base, model, options, model_options, max_points=max_points)
    return _identity(_attrs(job, g, cls))


def _identity(attrs) -> dict:
    identity = {k: attrs[k] for k in ("task", "model", "params", "model_keys", "options", "grid", "format")}
    identity.update({k: v for k, v in attrs.items() if k.startswith("version_")})
    return identity


def _check_out(out):
    """``out``: a path (str or os.PathLike) that is not an existing folder or device."""
    import os
    import stat
    from pathlib import Path

    if out is None:
        return None
    if isinstance(out, bool) or not isinstance(out, (str, os.PathLike)) or str(out) == "":
        raise ValueError(f"out must be a file path (str or os.PathLike) for the netCDF file, got {out!r}")
    path = Path(out)
    try:
        st = path.stat()
    except FileNotFoundError:
        return path
    except OSError as exc:
        raise ValueError(f"out {str(path)!r}: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise ValueError(f"out {str(path)!r} is an existing folder; give a file name for the netCDF file, "
                         f"e.g. {str(path / 'sweep.nc')!r}")
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"out {str(path)!r} exists and is not a regular file (a device, FIFO or socket); "
                         "the netCDF file is written by rename, which would replace it: give a file name")
    return path


def run_sweep(task, grid, base=None, model="rom", executor=None, options=None, model_options=None,
              out=None, retry_failed=False, progress=sys.stderr, max_points=MAX_POINTS, set_keys=()):
    """:func:`sweep` returning ``(Dataset, SweepStats)``; ``set_keys``: Params fields the caller set
    in ``base`` on purpose (``--set``), which the grid may not sweep too."""
    out = _check_out(out)
    _check_executor(executor)
    t, opts, g, job, cls = _prepare(task, grid, base, model, options, model_options, set_keys, max_points)
    _precheck(t, opts, g, job)  # first: its messages name the option (k > n_modes ...)
    _check_size(t, opts, g)
    outputs = t.outputs(opts)
    finite = t.finite(opts)
    attrs = _attrs(job, g, cls)
    identity = _identity(attrs)
    t0 = time.monotonic()
    journal = Journal(journal_dir(out), identity) if out is not None else None
    try:
        return _run(t, opts, g, job, outputs, finite, attrs, journal, executor, out, retry_failed, progress, t0)
    finally:
        if journal is not None:
            journal.close()


def _run(t, opts, g, job, outputs, finite, attrs, journal, executor, out, retry_failed, progress, t0):
    records = {}
    if journal is not None:
        for i in sorted(journal.indices()):
            if i >= g.size:
                raise journal._damaged(journal.path(i), f"is point {i} of a sweep of {g.size} points: not a "
                                                        "record of this sweep")
            rec = journal.read(i, g.point(i), outputs, finite)
            if rec["status"] == "ok" or not retry_failed:
                records[i] = rec
    reused = len(records)
    todo = [i for i in range(g.size) if i not in records]
    prog = _Progress(progress, g.size, len(todo))
    if progress is not None and reused:
        progress.write(f"deafm sweep: {reused} of {g.size} points reused from {journal.folder}\n")
    own = executor is None or isinstance(executor, _ExecutorFactory)
    ex = executor
    if executor is None:
        from .executors import SerialExecutor

        ex = SerialExecutor()
    elif isinstance(executor, _ExecutorFactory):
        ex = executor.make() if todo else None
    computed = failed = 0
    warm = None
    from .executors import SerialExecutor

    # the file writer's imports while the points run, not after them -- only when the points run
    # in other processes: an extension module's dlopen in this thread while a point in the main
    # thread builds threadpoolctl's controller (dl_iterate_phdr with a Python callback) deadlocks
    # on the loader lock and the GIL (seen in CI's floors stage: an in-process sweep hung)
    if out is not None and todo and not isinstance(ex, SerialExecutor):
        import threading

        warm = threading.Thread(target=_ds.warm_writer, name="deafm-sweep-warm-writer", daemon=True)
        warm.start()
    try:
        if todo:
            for rec in ex.submit_all(run_point, ((job, i, g.point(i)) for i in todo)):
                if journal is not None:
                    journal.write(rec, g.point(rec["index"]))
                records[rec["index"]] = rec
                computed += 1
                failed += rec["status"] != "ok"
                prog.update(rec["status"] != "ok")
    finally:
        if own and ex is not None:
            ex.close()
    if warm is not None:
        warm.join()
    ds = _ds.assemble(g, outputs, records, attrs, t.coords(opts))
    if out is not None:
        _ds.write(ds, out)
    n_failed = sum(r["status"] != "ok" for r in records.values())
    stats = SweepStats(g.size, computed, reused, n_failed, time.monotonic() - t0, None if out is None else str(out))
    if progress is not None:
        wrote = f"; wrote {out}" if out is not None else ""
        progress.write(f"deafm sweep: {g.size} points: {computed} computed, {reused} reused from an earlier run, "
                       f"{n_failed} failed{wrote}\n")
        progress.flush()
    return ds, stats


def sweep(task, grid, base=None, model="rom", executor=None, options=None, model_options=None, out=None,
          retry_failed=False, progress=sys.stderr, max_points=MAX_POINTS):
    """Run ``task`` at every point of ``grid`` and return the labelled results (``xarray.Dataset``).

    Parameters
    ----------
    task : "frequencies", "equilibrium", "critical_voltage", "static_curve" or "simulate"
        (:mod:`deafm.sweeps.tasks`); ``options`` are its keyword options (e.g. ``{"k": 3}``).
    grid : {key: values}, [(key, values), ...] or ["key=lo:hi:n", ...] for the outer product, or a
        list of point dicts. Keys: Params fields, ``n_elements``, ``n_modes``, ``formulation``.
    base : Params (default :func:`deafm.presets.paper`); ``model_options``: fixed model keys,
        e.g. ``{"n_elements": 16}``.
    model : a name of the ``deafm.models`` entry-point group ("rom", "fe").
    executor : :class:`~deafm.sweeps.executors.SerialExecutor` (default),
        :class:`~deafm.sweeps.executors.ProcessExecutor` or :class:`~deafm.sweeps.executors.DaskExecutor`.
    out : netCDF file to write; its journal ``<out>.points/`` makes the sweep resumable.
    retry_failed : recompute points that failed in an earlier run (default: reuse them).
    max_points : the largest grid accepted (default :data:`deafm.sweeps.grid.MAX_POINTS`, 100000);
        a larger one is refused before anything runs.

    Everything is checked before the first point: the options, the grid, the task's
    model-dependent options on the grid's models (e.g. ``k`` against the ROM's ``n_modes``, the
    CLI's sampling checks of ``simulate``), the size of the results, ``out`` and the journal.
    """
    return run_sweep(task, grid, base, model, executor, options, model_options, out, retry_failed, progress,
                     max_points)[0]
