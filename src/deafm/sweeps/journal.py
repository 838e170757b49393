"""The per-point journal of a sweep: every finished point is on disk as soon as it arrives.

For ``--out chart.nc`` the journal is the folder ``chart.nc.points/``:

* ``manifest.json`` -- the sweep's identity (task, model, base parameters, model keys, options,
  grid, package versions) and its hash. A rerun with the same identity resumes; a different one
  is refused (ValueError), so that points of two different sweeps never mix.
* ``p00000042.npy`` -- point 42: its status, message, outputs and wall time as one record of a
  structured array (one field per item; ``np.load`` reads it without pickle), written atomically
  (temporary file, fsync, rename), so a killed sweep leaves only whole points behind. (One .npy
  rather than an .npz of one array per item: the zip container cost ~1.7 ms of the main process per
  point, which competes with the workers for the CPUs; the .npy costs ~0.1 ms.)

The netCDF file is assembled from the journal when every point is done; the journal is kept (it is
what a later rerun reuses) and may be deleted once the file is written.
"""

from __future__ import annotations

import hashlib
import io
import json
import re
from pathlib import Path

import numpy as np

from ..io import atomic_write_bytes, atomic_write_text

__all__ = ["Journal", "journal_dir"]

_NAME = re.compile(r"^p(\d{8})\.npy$")


def journal_dir(out) -> Path:
    out = Path(out)
    return out.with_name(out.name + ".points")


def identity_hash(identity: dict) -> str:
    text = json.dumps(identity, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


class Journal:
    """Point records of one sweep in ``folder`` (see the module docstring)."""

    def __init__(self, folder, identity: dict):
        self.folder = Path(folder)
        self.identity = identity
        self.key = identity_hash(identity)
        manifest = self.folder / "manifest.json"
        if manifest.exists():
            try:
                old = json.loads(manifest.read_text())
            except (OSError, ValueError) as exc:
                raise ValueError(f"journal {self.folder} has an unreadable manifest.json ({exc}); "
                                 "delete the folder to start the sweep afresh") from None
            if old.get("key") != self.key:
                diff = sorted(k for k in set(old.get("identity", {})) | set(identity)
                              if old.get("identity", {}).get(k) != identity.get(k))
                raise ValueError(f"journal {self.folder} belongs to a different sweep (differs in: "
                                 f"{', '.join(diff) or 'identity'}); give another --out or delete the folder")
        else:
            self.folder.mkdir(parents=True, exist_ok=True)
            atomic_write_text(manifest, json.dumps({"key": self.key, "identity": identity}, indent=1) + "\n")
        for tmp in self.folder.glob(".p*.tmp"):  # leftovers of a write cut by a kill
            tmp.unlink(missing_ok=True)

    @classmethod
    def open(cls, folder) -> "Journal":
        """The journal in ``folder`` under its own manifest's identity (to read its records)."""
        manifest = Path(folder) / "manifest.json"
        try:
            identity = json.loads(manifest.read_text())["identity"]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ValueError(f"{folder} is not a sweep journal (manifest.json: {exc})") from None
        return cls(folder, identity)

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

    def write(self, record: dict) -> None:
        items = [("status", np.str_(record["status"])), ("message", np.str_(record["message"])),
                 ("elapsed", np.float64(record.get("elapsed", 0.0)))]
        items += [(f"v_{k}", np.asarray(v)) for k, v in record["values"].items()]
        # an empty string is '<U0', which a structured field cannot hold: one character, read back as ''
        items = [(name, np.asarray(a)) for name, a in items]
        items = [(name, a.astype("U1") if a.dtype.kind == "U" and a.dtype.itemsize == 0 else a) for name, a in items]
        dtype = np.dtype([(name, a.dtype, a.shape) for name, a in items])
        rec = np.empty((), dtype=dtype)
        for name, a in items:
            rec[name] = a
        buf = io.BytesIO()
        np.save(buf, rec, allow_pickle=False)
        atomic_write_bytes(self.path(record["index"]), buf.getvalue())

    def read(self, index: int) -> dict:
        rec = np.load(self.path(index), allow_pickle=False)
        names = rec.dtype.names
        values = {k[2:]: np.array(rec[k]) for k in names if k.startswith("v_")}
        return {"index": index, "status": str(rec["status"]), "message": str(rec["message"]),
                "elapsed": float(rec["elapsed"]), "values": values}
