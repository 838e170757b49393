"""Parameter sweeps over the models: grids or lists of points, on local processes or Dask.

``deafm.sweep(task, grid, base=params, model="fe", executor=...)`` (:func:`.engine.sweep`) runs a
task (:mod:`.tasks`) at every point of a grid (:mod:`.grid`) on an executor (:mod:`.executors`),
journals each point as it arrives (:mod:`.journal`) and returns an ``xarray.Dataset`` written to
netCDF (:mod:`.dataset`). ``deafm sweep`` is the command (:mod:`.cli`). Models are found by name in
the entry-point group ``deafm.models`` (:mod:`.models`); nothing here imports a model package.
"""

from .dataset import load
from .engine import SweepStats, run_sweep, sweep
from .executors import DaskExecutor, ProcessExecutor, SerialExecutor, make_executor
from .grid import Grid, make_grid
from .tasks import TASKS, UNAVAILABLE

__all__ = ["sweep", "run_sweep", "SweepStats", "load", "Grid", "make_grid", "TASKS", "UNAVAILABLE",
           "SerialExecutor", "ProcessExecutor", "DaskExecutor", "make_executor"]
