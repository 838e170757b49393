"""One sweep point, as a worker runs it: build the model, run the task, return a record.

:func:`run_point` is a top-level function of plain arguments so that any executor (a local
process pool, a Dask worker on another machine) can run it; it pins BLAS/OpenMP to one thread
(:mod:`deafm.threads`) and never raises for a failure of the computation: the record says
``status = "failed"`` and carries the message. ``elapsed`` (wall seconds) stays in the journal
and out of the Dataset, which must not depend on timing.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

__all__ = ["run_point", "PointJob"]


def _as_output(name, value, spec):
    dims, shape, dtype, _ = spec
    if dtype == "str":
        arr = np.asarray(value, dtype=str)
    else:
        arr = np.asarray(value, dtype=dtype)
    if arr.shape != tuple(shape):
        raise RuntimeError(f"output {name} has shape {arr.shape}, expected {tuple(shape)}")
    return arr


def run_point(job: dict, index: int, assignment: dict) -> dict:
    """Compute point ``index`` with the point's ``assignment`` {key: value} applied to the job's
    base parameters; ``job`` = {task, options, model, base (Params fields), model_keys}."""
    from ..params import Params
    from ..threads import single_threaded
    from .grid import MODEL_KEYS
    from .models import build_model
    from .tasks import get_task

    t0 = time.perf_counter()
    task = get_task(job["task"])
    record = {"index": int(index), "status": "ok", "message": "", "values": {}}
    try:
        # the same floating-point settings in every executor (numpy's defaults), whatever the caller set
        with single_threaded(strict=True), np.errstate(divide="warn", over="warn", invalid="warn", under="ignore"), \
                warnings.catch_warnings():
            warnings.simplefilter("default", RuntimeWarning)
            pkw = {k: v for k, v in assignment.items() if k not in MODEL_KEYS}
            mkw = dict(job["model_keys"])
            mkw.update({k: v for k, v in assignment.items() if k in MODEL_KEYS})
            params = Params(**job["base"]).replace(**pkw)
            model = build_model(job["model"], params, **mkw)
            values = task.run(model, job["options"])
            outs = task.outputs(job["options"])
            record["values"] = {k: _as_output(k, values[k], outs[k]) for k in outs}
            nan = [k for k in task.finite(job["options"]) if np.isnan(record["values"][k]).any()]
            if nan:  # never a silent NaN: the point failed, and says which output
                raise RuntimeError(f"the task returned NaN for {', '.join(nan)}")
    except Exception as exc:  # noqa: BLE001 - a failed point is data, the sweep goes on
        record.update(status="failed", message=f"{type(exc).__name__}: {exc}", values={})
    record["elapsed"] = time.perf_counter() - t0
    return record


class PointJob:
    """Picklable callable bound to one job: ``PointJob(job)(index, assignment)``."""

    def __init__(self, job: dict):
        self.job = job

    def __call__(self, index, assignment):
        return run_point(self.job, index, assignment)
