"""Atomic file output and JSON conversion of numpy values.

Where output goes (:func:`atomic_write_bytes`, used for every file deafm writes):

* a new path or an existing **regular file** (or a symlink to one: the link is replaced, never
  followed into another folder): written to a temporary file in the same folder, flushed, then
  renamed onto the path -- a reader sees the old file or the new one, never half of one;
* an existing **character device** (``/dev/null``, ``/dev/stdout`` on a terminal, a symlink to
  one) or **FIFO** (``/dev/stdout`` piped into another command, a named pipe): written to
  directly, in place -- a rename would replace the device node or the pipe by a regular file;
  so is a regular file named through /dev or /proc (``/dev/stdout`` redirected to a file, appended to);
  A FIFO is opened without blocking: one that no process reads is refused at once (ValueError)
  instead of waiting for a reader forever;
* anything else that exists (a folder, a socket, a block device): refused with a ValueError
  naming the path and what it is; nothing is written.

:func:`output_kind` tells which of the three a path is, for the command line's parse-time checks;
:func:`require_regular_target` refuses any existing non-regular path, for writers that can only
rename a finished file into place (netCDF).
"""

from __future__ import annotations

import errno
import json
import math
import os
import stat
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["atomic_write_bytes", "atomic_write_text", "to_jsonable", "dump_json", "csv_text", "output_kind",
           "file_kind", "require_regular_target"]


def file_kind(mode: int) -> str:
    """What an ``st_mode`` is, in words: "regular file", "folder", "FIFO (named pipe)", ..."""
    for test, name in ((stat.S_ISREG, "regular file"), (stat.S_ISDIR, "folder"), (stat.S_ISCHR, "character device"),
                       (stat.S_ISBLK, "block device"), (stat.S_ISFIFO, "FIFO (named pipe)"),
                       (stat.S_ISSOCK, "socket")):
        if test(mode):
            return name
    return "special file"


def output_kind(path) -> str:
    """How :func:`atomic_write_bytes` treats ``path`` (module docstring): "atomic" (new or a regular
    file), "direct" (a character device or a FIFO: written in place); ValueError for anything else."""
    try:
        st = os.stat(path)  # follows symlinks: a link to /dev/null is a character device
    except FileNotFoundError:
        return "atomic"
    except OSError:
        return "atomic"  # e.g. a dangling link or a missing folder: the rename path reports it
    if stat.S_ISREG(st.st_mode) and _system_folder(path):
        return "direct"  # /dev/stdout redirected to a file: never rename a file over /dev/stdout
    if stat.S_ISREG(st.st_mode):
        return "atomic"
    if stat.S_ISCHR(st.st_mode) or stat.S_ISFIFO(st.st_mode):
        return "direct"
    raise ValueError(f"{str(path)!r} is a {file_kind(st.st_mode)}, not a regular file: output is written to a "
                     "new or regular file (atomically) or to a character device or FIFO such as /dev/null; "
                     "give a file path")


def _system_folder(path) -> bool:
    """``path`` lies in /dev or /proc (its folder resolved): names of open files, devices and
    processes, never a place to create a temporary file and rename it."""
    parent = os.path.realpath(os.path.dirname(os.path.abspath(path)))
    return any(parent == top or parent.startswith(top + os.sep) for top in ("/dev", "/proc"))


def require_regular_target(path, what: str = "output") -> Path:
    """For writers that must rename a finished temporary file onto ``path`` (a netCDF file cannot be
    streamed to a device): ValueError naming ``what`` unless ``path`` is new or a regular file."""
    try:
        st = os.stat(path)
    except OSError:
        return Path(path)
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{what} {str(path)!r} is a {file_kind(st.st_mode)}, not a regular file: it would be "
                         "replaced by the file written; give a new or regular file path")
    return Path(path)


def _write_direct(path, data: bytes) -> Path:
    """``data`` written in place to a character device or FIFO (never created, never renamed)."""
    flags = os.O_WRONLY | os.O_NONBLOCK | os.O_NOCTTY
    try:
        if stat.S_ISREG(os.stat(path).st_mode):
            flags |= os.O_APPEND  # a file behind /dev/stdout: after what was written to it already
    except OSError:
        pass
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        if exc.errno == errno.ENXIO:  # a FIFO without a reader
            raise ValueError(f"{str(path)!r} is a FIFO (named pipe) and no process reads it: nothing was "
                             "written; start its reader first, or give a file path") from None
        raise
    try:
        os.set_blocking(fd, True)  # the reader is there: wait for it as a pipe does
        view = memoryview(data)
        while view:
            n = os.write(fd, view)
            view = view[n:]
    finally:
        os.close(fd)
    return Path(path)


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder, then rename; to a
    character device or FIFO directly; anything else refused (module docstring)."""
    path = Path(path)
    if output_kind(path) == "direct":
        return _write_direct(path, data)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file ordinary permissions
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def to_jsonable(obj):
    """Recursively convert numpy scalars/arrays, dataclasses and tuples to JSON types.
    Non-finite floats become strings ('inf', '-inf', 'nan') so the JSON stays standard."""
    import dataclasses

    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {k: to_jsonable(v) for k, v in dataclasses.asdict(obj).items() if not k.startswith("_")}
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else str(v)
    if isinstance(obj, complex) or isinstance(obj, np.complexfloating):
        return {"re": to_jsonable(obj.real), "im": to_jsonable(obj.imag)}
    return obj


def dump_json(obj, path=None, indent: int = 2) -> str:
    text = json.dumps(to_jsonable(obj), indent=indent, allow_nan=False)
    if path is not None:
        atomic_write_text(path, text + "\n")
    return text


def csv_text(header, rows, path=None) -> str:
    """CSV text of ``header`` and ``rows`` (cells already formatted, e.g. repr of floats); written
    atomically to ``path`` when given."""
    import csv
    import io

    buf = io.StringIO()
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(list(header))
    wr.writerows(rows)
    text = buf.getvalue()
    if path is not None:
        atomic_write_text(path, text)
    return text
