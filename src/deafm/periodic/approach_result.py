"""Result types of amplitude-modulation approach curves: ``ApproachCurve`` and ``ApproachPath``.

Units: Z, amplitudes, gaps and deflections in metres (``params.L`` times the nondimensional values
of Eq. 18; unit 1 for a system without params), phases in degrees, Omega nondimensional (Eq. 41).
The amplitude is the first-harmonic tip amplitude |X_1| (what a lock-in amplifier reports), the
phase the lag of that harmonic behind the drive cos(Omega t) (docs/reference.md#base-excitation).
No result holds NaN or inf (the constructors raise :class:`deafm.errors.NonFiniteResult`).
"""

from __future__ import annotations

import csv
import io as _io
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from deafm.errors import check_finite
from deafm.io import atomic_write_text, dump_json

from .results import END_REASONS

__all__ = ["ApproachCurve", "ApproachPath", "Jump", "PATH_ENDS", "CSV_COLUMNS"]

#: Why a slow approach or retract stopped: it reached the end of the Z range; the orbit reached
#: the contact distance ("vdw", Eq. 9 is singular there); it left a stable state with no other
#: stable state of the branch at that Z (a jump off the computed branch, e.g. to contact); or the
#: branch itself ended (loss of convergence, point limit) before the path did.
PATH_ENDS = ("range done", "contact", "no stable state", "branch ended")
CSV_COLUMNS = ("curve", "Z_m", "amplitude_m", "phase_deg", "min_gap_m", "mean_deflection_m", "stable",
               "jump")


@dataclass(frozen=True)
class Jump:
    """A jump of a slow sweep at separation ``Z`` (m) from amplitude ``amplitude_from`` to
    ``amplitude_to`` (m), caused by ``cause`` ("fold", or the kind of the stability loss)."""

    Z: float
    amplitude_from: float
    amplitude_to: float
    cause: str

    def __post_init__(self):
        check_finite("Jump", Z=self.Z, amplitude_from=self.amplitude_from, amplitude_to=self.amplitude_to)


@dataclass
class ApproachPath:
    """The states a slow approach (Z falling) or retract (Z rising) follows: stable points of the
    branch, with the jump's departure and landing states inserted (both at the jump's Z, so ``Z``
    is monotone, equal across a jump). ``stable`` per point (a departure at a fold is marginal:
    False); ``jump`` marks the landing point of each jump; ``jumps`` the :class:`Jump` list;
    ``end`` one of PATH_ENDS."""

    direction: str
    Z: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    min_gap: np.ndarray
    mean_deflection: np.ndarray
    stable: np.ndarray
    jump: np.ndarray
    jumps: list
    end: str

    def __post_init__(self):
        if self.direction not in ("approach", "retract"):
            raise ValueError(f"direction must be 'approach' or 'retract', got {self.direction!r}")
        if self.end not in PATH_ENDS:
            raise ValueError(f"end must be one of {PATH_ENDS}, got {self.end!r}")
        for name in ("Z", "amplitude", "phase", "min_gap", "mean_deflection"):
            setattr(self, name, np.asarray(getattr(self, name), dtype=float))
        self.stable = np.asarray(self.stable, dtype=bool)
        self.jump = np.asarray(self.jump, dtype=bool)
        check_finite("ApproachPath", Z=self.Z, amplitude=self.amplitude, phase=self.phase,
                     min_gap=self.min_gap, mean_deflection=self.mean_deflection)

    def __len__(self) -> int:
        return int(self.Z.size)

    def to_dict(self) -> dict:
        return {"direction": self.direction, "Z_m": self.Z, "amplitude_m": self.amplitude,
                "phase_deg": self.phase, "min_gap_m": self.min_gap,
                "mean_deflection_m": self.mean_deflection, "stable": self.stable, "jump": self.jump,
                "jumps": [dict(Z_m=j.Z, amplitude_from_m=j.amplitude_from, amplitude_to_m=j.amplitude_to,
                               cause=j.cause) for j in self.jumps],
                "end": self.end}

    @classmethod
    def from_dict(cls, d) -> "ApproachPath":
        jumps = [Jump(float(j["Z_m"]), float(j["amplitude_from_m"]), float(j["amplitude_to_m"]),
                      str(j["cause"])) for j in d["jumps"]]
        return cls(d["direction"], d["Z_m"], d["amplitude_m"], d["phase_deg"], d["min_gap_m"],
                   d["mean_deflection_m"], d["stable"], d["jump"], jumps, d["end"])


@dataclass
class ApproachCurve:
    """An amplitude-modulation approach curve: the periodic orbit at fixed drive and ``Omega``
    continued in the separation Z from Z_far down to Z_near (``Z`` in continuation order).

    Per branch point: ``Z`` (m), ``amplitude`` (m, first harmonic), ``phase`` (deg, lag behind
    the drive), ``min_gap`` (m), ``mean_deflection`` (m, the zeroth harmonic of the tip),
    ``stable`` (Floquet), ``branch`` the traced branch it belongs to (0: down from Z_far; 1: up
    from Z_near, when the approach jumped off branch 0, :func:`deafm.periodic.approach.approach_curve`;
    consecutive points of one branch are neighbours on it). ``folds`` the turning points in Z as
    (Z, amplitude) pairs (m);
    ``bifurcations`` every located point as (kind, Z, amplitude); ``approach``/``retract`` the
    :class:`ApproachPath` of a slow sweep each way; ``end_reason`` why the branch ended (one of
    :data:`deafm.periodic.results.END_REASONS`: "contact" for "vdw" when an orbit reaches the
    contact distance -- a stated end, not an error); ``orbits`` the PeriodicOrbits (not
    serialised); ``info`` harmonics, force law, Omega, drive and solver counters.
    """

    Omega: float
    Z: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    min_gap: np.ndarray
    mean_deflection: np.ndarray
    stable: np.ndarray
    folds: list
    bifurcations: list
    approach: ApproachPath
    retract: ApproachPath
    end_reason: str
    orbits: list = field(default_factory=list)
    branch: np.ndarray | None = None
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.end_reason not in END_REASONS:
            raise ValueError(f"end_reason must be one of {END_REASONS}, got {self.end_reason!r}")
        for name in ("Z", "amplitude", "phase", "min_gap", "mean_deflection"):
            setattr(self, name, np.asarray(getattr(self, name), dtype=float))
        self.stable = np.asarray(self.stable, dtype=bool)
        self.branch = np.zeros(self.Z.shape, int) if self.branch is None else np.asarray(self.branch, int)
        if self.branch.shape != self.Z.shape:
            raise ValueError(f"branch must have the shape of Z {self.Z.shape}, got {self.branch.shape}")
        self.folds = [(float(z), float(a)) for z, a in self.folds]
        self.bifurcations = [(str(k), float(z), float(a)) for k, z, a in self.bifurcations]
        check_finite("ApproachCurve", Omega=self.Omega, Z=self.Z, amplitude=self.amplitude,
                     phase=self.phase, min_gap=self.min_gap, mean_deflection=self.mean_deflection,
                     folds=np.array(self.folds, float).reshape(-1, 2))

    def __len__(self) -> int:
        return int(self.Z.size)

    @property
    def bistable(self) -> bool:
        """Two or more folds: a Z window with two stable states (attractive and repulsive)."""
        return len(self.folds) >= 2

    # -- serialisation ----------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"Omega": self.Omega, "Z_m": self.Z, "amplitude_m": self.amplitude, "phase_deg": self.phase,
                "min_gap_m": self.min_gap, "mean_deflection_m": self.mean_deflection,
                "stable": self.stable, "branch": self.branch,
                "folds": [dict(Z_m=z, amplitude_m=a) for z, a in self.folds],
                "bifurcations": [dict(kind=k, Z_m=z, amplitude_m=a) for k, z, a in self.bifurcations],
                "approach": self.approach.to_dict(), "retract": self.retract.to_dict(),
                "end_reason": self.end_reason,
                "info": {k: v for k, v in self.info.items() if isinstance(v, (int, float, str, bool))}}

    @classmethod
    def from_dict(cls, d) -> "ApproachCurve":
        return cls(Omega=float(d["Omega"]), Z=d["Z_m"], amplitude=d["amplitude_m"], phase=d["phase_deg"],
                   min_gap=d["min_gap_m"], mean_deflection=d["mean_deflection_m"], stable=d["stable"],
                   branch=d.get("branch"),
                   folds=[(f["Z_m"], f["amplitude_m"]) for f in d["folds"]],
                   bifurcations=[(b["kind"], b["Z_m"], b["amplitude_m"]) for b in d["bifurcations"]],
                   approach=ApproachPath.from_dict(d["approach"]),
                   retract=ApproachPath.from_dict(d["retract"]), end_reason=d["end_reason"],
                   info=dict(d.get("info", {})))

    def to_json(self, path=None) -> str:
        """JSON text of :meth:`to_dict` (orbits left out); written atomically when ``path`` is given."""
        return dump_json(self.to_dict(), path)

    @classmethod
    def from_json(cls, source) -> "ApproachCurve":
        """From JSON text or a path to a file written by :meth:`to_json`."""
        text = Path(source).read_text() if isinstance(source, Path) or (
            isinstance(source, str) and not source.lstrip().startswith("{")) else source
        return cls.from_dict(json.loads(text))

    def table(self) -> dict:
        """The columns :data:`CSV_COLUMNS`: the branch rows (``curve`` = branch), then the approach
        and retract paths, then the folds (``curve`` = fold; Z and amplitude, the rest None)."""
        cols = {k: [] for k in CSV_COLUMNS}
        for name, c in (("branch", self), ("approach", self.approach), ("retract", self.retract)):
            n = len(c)
            cols["curve"] += [name] * n
            for k, v in zip(CSV_COLUMNS[1:6], (c.Z, c.amplitude, c.phase, c.min_gap, c.mean_deflection)):
                cols[k] += [float(x) for x in v]
            cols["stable"] += [int(bool(x)) for x in c.stable]
            cols["jump"] += [int(bool(x)) for x in getattr(c, "jump", np.zeros(n, bool))]
        for z, a in self.folds:
            for k, v in zip(CSV_COLUMNS, ("fold", z, a, None, None, None, None, None)):
                cols[k].append(v)
        return cols

    def to_csv(self, path=None) -> str:
        """CSV of :meth:`table` (floats exact by repr; empty cells for None); atomic write to
        ``path``. Path ends and jump causes are in the JSON only."""
        buf = _io.StringIO()
        wr = csv.writer(buf, lineterminator="\n")
        wr.writerow(CSV_COLUMNS)
        t = self.table()
        for row in zip(*t.values()):
            wr.writerow(["" if v is None else repr(v) if isinstance(v, float) else v for v in row])
        text = buf.getvalue()
        if path is not None:
            atomic_write_text(path, text)
        return text

    @staticmethod
    def read_csv(source) -> dict:
        """The tables of :meth:`to_csv` (text or a path): {curve: {column: ndarray}} (folds: Z_m and
        amplitude_m)."""
        text = Path(source).read_text() if "\n" not in str(source) else source
        rows = list(csv.DictReader(_io.StringIO(text)))
        out = {}
        for r in rows:
            t = out.setdefault(r["curve"], {k: [] for k in CSV_COLUMNS[1:]})
            for k in CSV_COLUMNS[1:]:
                if r[k] != "":
                    t[k].append(float(r[k]) if k not in ("stable", "jump") else bool(int(r[k])))
        return {name: {k: np.array(v) for k, v in t.items() if v} for name, t in out.items()}

    # -- plot -------------------------------------------------------------------------------
    def plot(self, axes=None, *, label=None, paths: bool = True, **line_kw):
        """Amplitude (nm) and phase (deg) against Z (nm) on two axes (created when None):
        stable solid, unstable dashed, folds marked; with ``paths`` the approach (down arrows)
        and retract (up arrows) jumps as thin vertical lines. Returns the two axes."""
        from deafm.plots import _split_plot, new_figure

        if axes is None:
            _, axes = new_figure(2, 1, figsize=(6.0, 6.0), sharex=True)
        ax_a, ax_p = axes
        color = line_kw.pop("color", None)
        for b in np.unique(self.branch):
            m = self.branch == b
            z = self.Z[m] * 1e9
            (ln,) = ax_a.plot([], [], color=color)
            color = ln.get_color()
            _split_plot(ax_a, z, self.amplitude[m] * 1e9, self.stable[m], label=label if b == 0 else None,
                        color=color, **line_kw)
            _split_plot(ax_p, z, self.phase[m], self.stable[m], color=color, **line_kw)
        for zf, af in self.folds:
            ax_a.plot([zf * 1e9], [af * 1e9], "o", mfc="none", color="k")
        if paths:
            for p in (self.approach, self.retract):
                for j in p.jumps:
                    ax_a.annotate("", xy=(j.Z * 1e9, j.amplitude_to * 1e9),
                                  xytext=(j.Z * 1e9, j.amplitude_from * 1e9),
                                  arrowprops=dict(arrowstyle="->", color="0.4", lw=0.8))
        ax_p.set_xlabel("separation Z (nm)")
        ax_a.set_ylabel("amplitude (nm)")
        ax_p.set_ylabel("phase lag (deg)")
        return ax_a, ax_p
