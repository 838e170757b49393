"""The sweep's result as an ``xarray.Dataset``, and its file (netCDF-4 through netCDF4, the
Unidata library).

Dimensions: one per swept key, in the order given (or ``point`` for a list of points), then the
task's own (``mode`` for frequencies). Coordinates: the swept values (SI units, as in
:class:`deafm.params.Params`). Variables: the task's outputs (:mod:`deafm.sweeps.tasks`), plus
``status`` ("ok", "failed", "missing") and ``message`` per point. Attributes: task, model, the base
parameters (``param_<field>`` and ``params`` as JSON), model keys, options, grid and the versions of
deafm, Python, numpy, scipy and xarray. No timing: the same inputs give a bitwise-identical Dataset
whatever the executor and the worker count.

Why netCDF and not zarr: one self-describing file that every tool in the field opens (ncdump,
MATLAB, ParaView, xarray, netCDF4); the per-point incremental writes and resume that zarr's chunk
store would give are done by the journal (:mod:`deafm.sweeps.journal`), from which the file is
assembled once and written atomically, so a reader never sees a half-written file.
"""

from __future__ import annotations

import json
import os
import platform
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["assemble", "write", "load", "warm_writer", "ENGINE", "versions"]

# the Unidata netCDF-C library's binding, not h5netcdf (pure Python over h5py): a 64-point sweep's
# file is written in ~12 ms of CPU against ~80 ms, the part of a sweep that runs after its last point
ENGINE = "netcdf4"

_UNITS = {"L": "m", "b": "m", "d": "m", "mu": "Pa", "ell": "m", "eps": "F/m", "H": "J", "R": "m", "Z": "m",
          "rho": "kg/m^3", "c": "1", "phi_dc": "V", "phi_ac": "V", "Omega": "1"}


def versions() -> dict:
    import scipy
    import xarray

    from .._version import __version__

    return {"deafm": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "xarray": xarray.__version__}


def _fill(dtype: str):
    return {"f8": np.nan, "i8": -1, "bool": False, "str": ""}[dtype]


def _np_dtype(dtype: str):
    return {"f8": np.float64, "i8": np.int64, "bool": np.bool_, "str": object}[dtype]


def assemble(grid, outputs: dict, records: dict, attrs: dict, task_coords=None):
    """The Dataset from ``records`` {index: record} (missing indices: status 'missing');
    ``task_coords`` {dim: (values, attrs)} of the task's own dimensions (default 1, 2, ...)."""
    import xarray as xr

    shape, dims = grid.shape, grid.dims
    n = grid.size
    status = np.full(n, "missing", dtype=object)
    message = np.full(n, "", dtype=object)
    data = {}
    for name, (xdims, xshape, dtype, _) in outputs.items():
        data[name] = np.full((n, *xshape), _fill(dtype), dtype=_np_dtype(dtype))
    for i in sorted(records):
        rec = records[i]
        status[i], message[i] = rec["status"], rec["message"]
        if rec["status"] == "ok":
            for name in outputs:
                v = rec["values"][name]
                data[name][i] = v.item() if v.dtype.kind == "U" and v.ndim == 0 else v
    # fixed-width unicode, not object arrays: every xarray the floors admit writes those to netCDF-4
    status, message = status.astype(str), message.astype(str)
    for name, (_, _, dtype, _) in outputs.items():
        if dtype == "str":
            data[name] = data[name].astype(str)
    coords = {}
    if grid.is_list:
        for k in grid.keys:
            vals = [p[k] for p in grid.points]
            coords[k] = (("point",), np.array(vals, dtype=str if k in ("formulation", "force_law") else None),
                         {"units": _UNITS.get(k, "1")} if k in _UNITS else {})
        coords["point"] = (("point",), np.arange(n, dtype=np.int64))
    else:
        for k, v in grid.axes:
            coords[k] = ((k,), v.astype(str) if v.dtype.kind == "U" else v,
                         {"units": _UNITS[k]} if k in _UNITS else {})
    variables = {
        "status": (dims, status.reshape(shape), {"long_name": "point status: ok, failed or missing"}),
        "message": (dims, message.reshape(shape), {"long_name": "failure message (empty when ok)"}),
    }
    for name, (xdims, xshape, dtype, vattrs) in outputs.items():
        variables[name] = (dims + tuple(xdims), data[name].reshape(shape + tuple(xshape)), dict(vattrs))
        for d, size in zip(xdims, xshape):
            if d not in coords:
                if d in (task_coords or {}):
                    values, cattrs = task_coords[d]
                    coords[d] = ((d,), np.asarray(values, dtype=float), dict(cattrs))
                else:
                    coords[d] = ((d,), np.arange(1, size + 1, dtype=np.int64))
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def _import_engine() -> None:
    """Import netCDF4 (the file engine) with Cython's binary-compatibility warning "numpy.ndarray
    size changed" silenced: its wheels are built against a newer numpy than the oldest one it runs
    on (1.7.x with numpy 2.0.2), whose ndarray struct is larger than the compiled-in size -- a
    harmless difference, and the warning numpy itself silences for its dtype and ufunc types.
    Everything else about the import, including its failure, is left as it is."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="numpy.ndarray size changed", category=RuntimeWarning)
        import netCDF4  # noqa: F401


def warm_writer() -> None:
    """Import what the first :func:`write` of a process needs -- netCDF4, and
    ``dask.distributed`` where dask is installed (xarray's writer asks dask which scheduler is
    active, which imports it: ~0.4 s of a 2-core machine when idle, 0.9 s loaded) -- so that a
    sweep can do it while its points run instead of after the last one."""
    import importlib

    for name in ("xarray", "netCDF4", "dask.distributed"):
        try:
            _import_engine() if name == "netCDF4" else importlib.import_module(name)
        except Exception:  # noqa: BLE001 - a warm-up only: write() reports what is missing
            pass


def free_bytes(folder) -> int | None:
    """Bytes an unprivileged user may still write in ``folder``'s file system (None: unknown)."""
    try:
        st = os.statvfs(folder)
    except (OSError, AttributeError):
        return None
    return st.f_bavail * st.f_frsize


def disk_full_error(path, need: int = 0) -> OSError | None:
    """An ``OSError(ENOSPC)`` naming ``path`` when its file system has less than ``need`` bytes
    (and 64 KiB) free, else None: the netCDF-C/HDF5 libraries report a full disk as "Permission
    denied" or "HDF error", which would send the user looking in the wrong place."""
    import errno

    free = free_bytes(Path(path).parent)
    if free is not None and free < max(int(need), 1 << 16):
        return OSError(errno.ENOSPC, f"No space left on device (disk full: {free} bytes free, about {int(need)} "
                                     "needed); free some space and rerun: the points done are kept in the journal",
                       str(path))
    return None


def write(ds, path) -> Path:
    """Write ``ds`` to the netCDF file ``path`` atomically (temporary file in the folder, rename).
    A failure of the writer is an OSError naming the file (ENOSPC when the disk is full)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        _import_engine()
        try:
            ds.to_netcdf(tmp, engine=ENGINE)
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
        except (OSError, RuntimeError) as exc:
            full = disk_full_error(path, ds.nbytes)
            if full is not None:
                raise full from None
            if isinstance(exc, OSError):
                raise
            raise OSError(f"the netCDF writer failed ({exc})", str(path)) from None
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def load(path):
    """The Dataset of a sweep file, loaded into memory (the file is closed on return)."""
    import xarray as xr

    path = Path(path)
    if not path.exists():
        raise ValueError(f"sweep file {str(path)!r} does not exist")
    _import_engine()
    return xr.load_dataset(path, engine=ENGINE)


def json_attr(obj) -> str:
    return json.dumps(obj, sort_keys=True)
