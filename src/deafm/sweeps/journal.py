"""The per-point journal of a sweep: every finished point is on disk as soon as it arrives.

For ``--out chart.nc`` the journal is the folder ``chart.nc.points/``:

* ``manifest.json`` -- the sweep's identity (task, model, base parameters, model keys, options,
  grid, package versions) and its hash (``key``). A rerun with the same identity resumes; a
  different one is refused (ValueError), so that points of two different sweeps never mix.
* ``p00000042.npy`` -- point 42: its status, message, outputs and wall time as one record of a
  structured array (one field per item; read without pickle), written atomically (temporary file,
  fsync, rename), so a killed sweep leaves only whole points behind. (One .npy rather than an
  .npz of one array per item: the zip container cost ~1.7 ms of the main process per point,
  which competes with the workers for the CPUs; the .npy costs ~0.1 ms.)
* ``.lock`` -- the lock of the sweep that writes the journal: ``fcntl.flock`` on this file, held
  from the opening of the journal to the end of the sweep. The kernel releases it when its holder
  dies (however it dies), so a stale lock is taken over at once and no pid written anywhere can
  block a sweep; the file holds the holder's pid, host and start time for the message of a
  refused sweep. A second sweep on a journal in use -- of the same grid or another -- is refused.

Integrity. Every record carries ``digest``: SHA-256 of the manifest's key, the point's index and
assignment and every other field of the record (name, dtype, shape, bytes). A record is read only
if its digest matches (a record of another sweep, of another point, or edited after it was written
is refused), it is a 0-d structured array with exactly the fields of its task's outputs, each of
its declared dtype and shape, its status is "ok" or "failed", and the outputs that must be finite
in an "ok" record are (:data:`deafm.sweeps.tasks.FINITE`). The header is parsed before any data is
read, so no damaged file can make the reader allocate more than the file holds. A folder, a
manifest or a record owned by another user, or a world-writable folder, is refused: a journal is
reused only by the user who wrote it (the digest is not a secret, the ownership is). A folder that
holds records but no manifest is not a journal and is never reused. Every refusal is a
:class:`JournalError` (a ValueError: exit 2) naming the file and what to do.

The netCDF file is assembled from the journal when every point is done; the journal is kept (it is
what a later rerun reuses) and may be deleted once the file is written.
"""

from __future__ import annotations

import errno
import hashlib
import io
import json
import os
import re
import socket
import stat
import sys
import time
from pathlib import Path

import numpy as np

from ..io import atomic_write_bytes, atomic_write_text

__all__ = ["Journal", "JournalError", "journal_dir", "identity_hash", "LOCK_NAME", "MANIFEST"]

_NAME = re.compile(r"^p(\d{8})\.npy$")
_TMP = re.compile(r"^\.p\d{8}\.npy\..*\.tmp$")  # deafm.io.atomic_write_bytes's temporary names
LOCK_NAME = ".lock"
MANIFEST = "manifest.json"
_FIXED = ("status", "message", "elapsed", "digest")
_KINDS = {"f8": "f", "i8": "i", "bool": "b", "str": "U"}
_MAX_RECORD = 1 << 28  # bytes: far above any task's record (a 100000-point branch is ~5 MB)


class JournalError(ValueError):
    """A journal that cannot be used: in use, foreign, damaged; the message names the file."""


def journal_dir(out) -> Path:
    out = Path(out)
    return out.with_name(out.name + ".points")


def identity_hash(identity: dict) -> str:
    text = json.dumps(identity, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _delete_hint(folder) -> str:
    return f"delete the folder {str(folder)!r} to start the sweep afresh, or give another --out"


def _check_owner(path: Path, st=None, folder=None) -> None:
    """``path`` belongs to this user (POSIX; nothing to check elsewhere)."""
    if not hasattr(os, "geteuid"):
        return
    st = st if st is not None else path.lstat()
    me = os.geteuid()
    if st.st_uid != me:
        raise JournalError(f"{path} is owned by uid {st.st_uid}, not by this user (uid {me}): a sweep journal "
                           f"is reused only by the user who wrote it; {_delete_hint(folder or path)}")


def _record_digest(key: str, index: int, point: dict, rec) -> str:
    h = hashlib.sha256()
    h.update(f"deafm-sweep-record\0{key}\0{int(index)}\0".encode())
    h.update(json.dumps(point, sort_keys=True, separators=(",", ":")).encode())
    for name in rec.dtype.names:
        if name == "digest":
            continue
        a = np.ascontiguousarray(rec[name])
        h.update(f"\0{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _describe_holder(text: str) -> str:
    try:
        info = json.loads(text)
        pid, host = int(info["pid"]), str(info["host"])
        since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(float(info["started"])))
    except (ValueError, KeyError, TypeError, OverflowError, OSError):
        return "holder unknown"
    return f"held by pid {pid} on host {host} since {since}"


class Journal:
    """Point records of one sweep in ``folder`` (see the module docstring).

    ``Journal(folder, identity)`` opens it to write: the lock taken (:class:`JournalError` when
    another sweep holds it), the manifest checked or written, what a killed writer left removed.
    :meth:`close` (or the end of a ``with`` block) releases the lock. :meth:`open` opens a journal
    to read, without the lock: it changes nothing on disk."""

    def __init__(self, folder, identity: dict, *, lock: bool = True):
        self.folder = Path(folder)
        self.identity = identity
        self.key = identity_hash(identity)
        self._lock_fh = None
        self._check_folder(create=lock)
        try:
            if lock:
                self._acquire()
            self._check_manifest(write=lock)
            if lock:  # the lock is ours: a temporary file here is a killed writer's, not a running one's
                for p in self.folder.iterdir():
                    if _TMP.match(p.name):
                        p.unlink(missing_ok=True)
        except OSError as exc:
            self.close()
            if exc.errno == errno.ENOSPC:
                raise OSError(errno.ENOSPC, "No space left on device (disk full) opening the sweep journal",
                              str(exc.filename or self.folder)) from None
            if exc.filename is None:
                raise OSError(exc.errno, exc.strerror or str(exc), str(self.folder)) from None
            raise
        except BaseException:
            self.close()
            raise

    # -- opening -----------------------------------------------------------------------------------
    def _check_folder(self, create: bool) -> None:
        f = self.folder
        if f.is_symlink() or (f.exists() and not f.is_dir()):
            raise JournalError(f"{f} exists and is not a folder: it cannot be the journal of a sweep; "
                               "give another --out or remove it")
        if not f.exists():
            if not create:
                raise JournalError(f"{f}: no such sweep journal")
            f.mkdir(parents=True, exist_ok=True, mode=0o755)  # never world-writable, whatever the umask
        st = f.lstat()
        _check_owner(f, st, f)
        if st.st_mode & stat.S_IWOTH:
            raise JournalError(f"{f} is writable by every user (mode {stat.filemode(st.st_mode)}): its records "
                               f"cannot be trusted; {_delete_hint(f)}")

    def _acquire(self) -> None:
        try:
            import fcntl
        except ImportError:  # not POSIX: no lock (documented limitation)
            return
        path = self.folder / LOCK_NAME
        fh = open(path, "a+", encoding="utf-8")
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                # a file system without locks (some NFS mounts): the sweep runs, unprotected, and says so
                import warnings

                fh.close()
                warnings.warn(f"sweep journal {self.folder}: the file system does not lock files ({exc.strerror}); "
                              "do not start two sweeps on this --out at once", UserWarning, stacklevel=3)
                return
            fh.seek(0)
            holder = _describe_holder(fh.read(4096))
            fh.close()
            raise JournalError(f"sweep journal {self.folder} is in use by another sweep ({holder}; lock "
                               f"{path}); wait for it to end, or give another --out") from None
        fh.seek(0)
        fh.truncate()
        fh.write(json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "started": time.time(),
                             "argv": sys.argv[:8]}) + "\n")
        fh.flush()
        self._lock_fh = fh

    def _check_manifest(self, write: bool) -> None:
        manifest = self.folder / MANIFEST
        if not os.path.lexists(manifest):
            strays = [p.name for p in self.folder.iterdir() if p.name != LOCK_NAME and not _TMP.match(p.name)]
            if strays:
                raise JournalError(f"{self.folder} holds {len(strays)} file(s) ({', '.join(sorted(strays)[:3])}"
                                   f"{', ...' if len(strays) > 3 else ''}) but no {MANIFEST}: it is not the journal "
                                   f"of this sweep (nor of any other) and is not reused; {_delete_hint(self.folder)}")
            if not write:
                raise JournalError(f"{self.folder} is not a sweep journal (no {MANIFEST})")
            atomic_write_text(manifest, json.dumps({"key": self.key, "identity": self.identity}, indent=1) + "\n")
            return
        _check_owner(manifest, folder=self.folder)
        old = self._read_manifest(manifest)
        if old["key"] != self.key:
            diff = sorted(k for k in set(old["identity"]) | set(self.identity)
                          if old["identity"].get(k) != self.identity.get(k))
            raise JournalError(f"journal {self.folder} belongs to a different sweep (differs in: "
                               f"{', '.join(diff) or 'identity'}); give another --out or delete the folder")

    def _read_manifest(self, manifest: Path) -> dict:
        try:
            st = manifest.lstat()
            if not stat.S_ISREG(st.st_mode):
                raise ValueError("not a regular file")
            if st.st_size > _MAX_RECORD:
                raise ValueError(f"{st.st_size} bytes")
            old = json.loads(manifest.read_text(encoding="utf-8"))
        except (OSError, ValueError, RecursionError) as exc:
            raise JournalError(f"{manifest} is unreadable ({exc}); {_delete_hint(self.folder)}") from None
        if not (isinstance(old, dict) and isinstance(old.get("key"), str) and isinstance(old.get("identity"), dict)):
            raise JournalError(f"{manifest} is not a sweep manifest (a JSON object with 'key' and 'identity' "
                               f"expected); {_delete_hint(self.folder)}")
        if identity_hash(old["identity"]) != old["key"]:
            raise JournalError(f"{manifest} is damaged (its key is not the hash of its identity); "
                               f"{_delete_hint(self.folder)}")
        return old

    @classmethod
    def open(cls, folder) -> "Journal":
        """The journal in ``folder`` under its own manifest's identity, to read (no lock taken,
        nothing on disk changed: a running sweep's files are left alone)."""
        folder = Path(folder)
        manifest = folder / MANIFEST
        if not manifest.is_file():
            raise JournalError(f"{folder} is not a sweep journal (no {MANIFEST})")
        self = cls.__new__(cls)
        self.folder, self._lock_fh = folder, None
        identity = self._read_manifest(manifest)["identity"]
        return cls(folder, identity, lock=False)

    def close(self) -> None:
        """Release the lock (the lock file stays: removing it would let two sweeps lock two files)."""
        fh, self._lock_fh = self._lock_fh, None
        if fh is not None:
            fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- records -----------------------------------------------------------------------------------
    def path(self, index: int) -> Path:
        return self.folder / f"p{index:08d}.npy"

    def indices(self) -> set:
        """Indices of the points on disk."""
        out = set()
        for p in self.folder.iterdir():
            m = _NAME.match(p.name)
            if m:
                out.add(int(m.group(1)))
        return out

    def write(self, record: dict, point: dict) -> None:
        """Store ``record`` (index, status, message, elapsed, values) of the point whose assignment
        is ``point``, with its digest."""
        items = [("status", np.str_(record["status"])), ("message", np.str_(record["message"])),
                 ("elapsed", np.float64(record.get("elapsed", 0.0)))]
        items += [(f"v_{k}", np.asarray(v)) for k, v in record["values"].items()]
        # an empty string is '<U0', which a structured field cannot hold: one character, read back as ''
        items = [(name, np.asarray(a)) for name, a in items]
        items = [(name, a.astype("U1") if a.dtype.kind == "U" and a.dtype.itemsize == 0 else a) for name, a in items]
        items.append(("digest", np.str_("0" * 64)))
        dtype = np.dtype([(name, a.dtype, a.shape) for name, a in items])
        rec = np.empty((), dtype=dtype)
        for name, a in items:
            rec[name] = a
        rec["digest"] = _record_digest(self.key, record["index"], point, rec)
        buf = io.BytesIO()
        np.save(buf, rec, allow_pickle=False)
        path = self.path(record["index"])
        try:
            atomic_write_bytes(path, buf.getvalue())
        except OSError as exc:  # name the file (a failed write() carries no file name)
            if exc.errno == errno.ENOSPC:
                raise OSError(errno.ENOSPC, "No space left on device (disk full) writing the sweep journal; free "
                                            "some space and rerun: the points done are kept", str(path)) from None
            if exc.filename is None:
                raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None
            raise

    def _damaged(self, path, why) -> JournalError:
        return JournalError(f"sweep journal record {path} {why}; delete this file to compute the point again, "
                            f"or {_delete_hint(self.folder)}")

    def _load(self, path: Path):
        """The 0-d structured record of ``path``, its header checked before any data is read."""
        fmt = np.lib.format
        try:
            st = path.lstat()
        except OSError as exc:
            raise self._damaged(path, f"cannot be read ({exc.strerror})") from None
        if not stat.S_ISREG(st.st_mode):
            raise self._damaged(path, "is not a regular file")
        _check_owner(path, st, self.folder)
        if st.st_size > _MAX_RECORD:
            raise self._damaged(path, f"is {st.st_size} bytes, more than any record")
        try:
            with open(path, "rb") as fh:
                data = fh.read(_MAX_RECORD + 1)
        except OSError as exc:
            raise self._damaged(path, f"cannot be read ({exc.strerror})") from None
        buf = io.BytesIO(data)
        try:
            major, minor = fmt.read_magic(buf)
            if (major, minor) == (1, 0):
                shape, fortran, dtype = fmt.read_array_header_1_0(buf)
            elif (major, minor) == (2, 0):
                shape, fortran, dtype = fmt.read_array_header_2_0(buf)
            else:
                raise ValueError(f"unsupported .npy version {major}.{minor}")
        except Exception as exc:  # noqa: BLE001 - numpy raises ValueError, EOFError, SyntaxError ... here
            first = str(exc).split(". ")[0]
            raise self._damaged(path, f"is not a sweep record (.npy header: {first})") from None
        if shape != () or dtype.names is None or dtype.hasobject:
            raise self._damaged(path, f"is not a sweep record (a 0-d structured array expected, got shape {shape} "
                                      f"and dtype {'object' if dtype.hasobject else dtype.str})")
        body = data[buf.tell():]
        if len(body) != dtype.itemsize:
            raise self._damaged(path, f"is truncated or padded ({len(body)} data bytes, {dtype.itemsize} expected)")
        return np.frombuffer(body, dtype=dtype).reshape(())

    def point(self, index: int) -> dict:
        """The assignment of point ``index`` from the manifest's grid (C order over the axes)."""
        grid = self.identity.get("grid")
        try:
            grid = json.loads(grid) if isinstance(grid, str) else grid
            if grid and "point" in grid[0]:
                return {k: v for k, v in grid[index].items() if k != "point"}
            shape = tuple(len(ax["values"]) for ax in grid)
            idx = np.unravel_index(index, shape)
            return {ax["key"]: ax["values"][i] for ax, i in zip(grid, idx)}
        except (ValueError, TypeError, KeyError, IndexError) as exc:
            raise JournalError(f"{self.folder / MANIFEST}: no point {index} in its grid ({exc})") from None

    def read(self, index: int, point: dict | None = None, outputs: dict | None = None, finite=()) -> dict:
        """The record of point ``index`` (assignment ``point``, default: from the manifest's grid),
        checked against the sweep's identity and the task's ``outputs`` {name: (dims, shape,
        dtype, attrs)} when given; ``finite``: the outputs that may not be NaN in an "ok" record.
        :class:`JournalError` naming the file."""
        if point is None:
            point = self.point(index)
        path = self.path(index)
        rec = self._load(path)
        names = rec.dtype.names
        missing = [n for n in _FIXED if n not in names]
        if missing:
            raise self._damaged(path, f"lacks the field(s) {', '.join(missing)}")
        for n, kind in (("status", "U"), ("message", "U"), ("elapsed", "f"), ("digest", "U")):
            if rec.dtype[n].kind != kind or rec.dtype[n].shape != ():
                raise self._damaged(path, f"has a field {n} of dtype {rec.dtype[n].str}")
        if str(rec["digest"]) != _record_digest(self.key, index, point, rec):
            raise self._damaged(path, "does not belong to this sweep or was altered after it was written (its "
                                      "digest does not match the manifest, the point and the values)")
        status = str(rec["status"])
        if status not in ("ok", "failed"):
            raise self._damaged(path, f"has status {status!r} (ok or failed expected)")
        values = {}
        if status == "ok" and outputs is None:
            values = {n[2:]: np.array(rec[n]) for n in names if n.startswith("v_")}
        elif status == "ok":
            have = {n[2:] for n in names if n.startswith("v_")}
            extra = [n for n in names if n not in _FIXED and not n.startswith("v_")]
            if have != set(outputs) or extra:
                raise self._damaged(path, f"holds the outputs {sorted(have)}, not the task's {sorted(outputs)}")
            for name, (_, shape, dtype, _) in outputs.items():
                a = np.array(rec[f"v_{name}"])
                if a.shape != tuple(shape) or a.dtype.kind != _KINDS[dtype]:
                    raise self._damaged(path, f"holds {name} of shape {a.shape} and dtype {a.dtype.str}, expected "
                                              f"shape {tuple(shape)} and kind {_KINDS[dtype]!r}")
                if name in finite and np.isnan(a).any():
                    raise self._damaged(path, f"is an 'ok' record with {name} = NaN")
                values[name] = a
        return {"index": index, "status": status, "message": str(rec["message"]),
                "elapsed": float(rec["elapsed"]), "values": values}
