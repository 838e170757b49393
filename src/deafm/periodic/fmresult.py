"""``FrequencyShift``: the FM-AFM frequency shift on a (Z, amplitude) grid (:mod:`.fmshift`).

Conventions: Z, amplitudes, deflections and gaps in metres; omega nondimensional (Eq. 18, 41);
``delta_f_hz`` with the parameters' time scale (it uses rho, docs/reference.md#mass-density).
Arrays over the grid have shape (len(Z), len(amplitude)), Z ascending. No field holds NaN or inf.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields

import numpy as np

from deafm.errors import check_finite
from deafm.io import csv_text, dump_json

__all__ = ["FrequencyShift", "GRID_FIELDS"]

#: The (Z, amplitude) arrays of a FrequencyShift, in CSV column order (the unit ends the name).
GRID_FIELDS = ("omega", "delta_omega", "relative", "delta_f_hz", "first_order_relative",
               "first_order_delta_f_hz", "formula_error", "mean_shift", "min_gap", "gradient_ratio")
_CSV_UNITS = {"mean_shift": "mean_shift_m", "min_gap": "min_gap_m"}


@dataclass
class FrequencyShift:
    """Frequency of the undamped, unforced first-mode orbit at tip amplitude ``amplitude`` (half
    peak-to-peak, m) and separation ``Z`` (m), against the same orbit with the sample far away.

    ``omega`` (nZ, nA) the orbit's frequency, ``omega_far`` (nA,) without the tip force (H = 0);
    ``delta_omega`` = omega - omega_far, ``relative`` = delta_omega / omega_far, ``delta_f_hz``;
    ``first_order_relative`` the first-order perturbation formula (:func:`.fmshift.first_order_relative`)
    and ``first_order_delta_f_hz``; ``formula_error`` = first_order_relative / relative - 1;
    ``q0`` (nZ,) the static tip deflection at Z (m), ``mean_shift`` the orbit's mean deflection minus
    q0, less the same for the far orbit (the mean shift the tip force causes, m), ``min_gap`` its closest approach Z - max w(L) (m), ``gradient_ratio`` |dF/dg| / k1 at the
    closest approach (the force-gradient measure of where the formula fails); ``k1`` the first
    mode's stiffness referred to the tip (nondimensional; ``k1_n_per_m``), ``omega0`` its linear
    frequency, both of the far system. ``info``: model, harmonics, ``stopped`` (on_failure="stop").
    """

    Z: np.ndarray
    amplitude: np.ndarray
    omega: np.ndarray
    omega_far: np.ndarray
    delta_omega: np.ndarray
    relative: np.ndarray
    delta_f_hz: np.ndarray
    first_order_relative: np.ndarray
    first_order_delta_f_hz: np.ndarray
    formula_error: np.ndarray
    q0: np.ndarray
    mean_shift: np.ndarray
    min_gap: np.ndarray
    gradient_ratio: np.ndarray
    k1: float
    k1_n_per_m: float
    omega0: float
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        for f in fields(self):
            if f.name in ("k1", "k1_n_per_m", "omega0"):
                setattr(self, f.name, float(getattr(self, f.name)))
            elif f.name in GRID_FIELDS:
                setattr(self, f.name, np.asarray(getattr(self, f.name), dtype=float))
            elif f.name != "info":
                setattr(self, f.name, np.atleast_1d(np.asarray(getattr(self, f.name), dtype=float)))
        if self.omega_far.shape != self.amplitude.shape or self.q0.shape != self.Z.shape:
            raise ValueError("FrequencyShift: omega_far must match amplitude and q0 must match Z in shape")
        shape = (self.Z.size, self.amplitude.size)
        for name in GRID_FIELDS:
            if getattr(self, name).shape != shape:
                raise ValueError(f"FrequencyShift.{name} must have shape {shape}, got {getattr(self, name).shape}")
        check_finite("FrequencyShift", **{f.name: getattr(self, f.name) for f in fields(self) if f.name != "info"})

    # -- where the formula fails ----------------------------------------------------------------
    def formula_fails_at(self, level: float) -> list:
        """Per amplitude, the Z (m) at which |formula_error| first reaches ``level`` coming from
        far away (linear interpolation of log|error| in Z between grid points), the farthest Z if
        it is already there, or None if it stays below on the whole grid."""
        if not (isinstance(level, (int, float)) and np.isfinite(level) and level > 0):
            raise ValueError(f"level must be a finite number > 0, got {level!r}")
        out = []
        for j in range(self.amplitude.size):
            e = np.abs(self.formula_error[::-1, j])
            z = self.Z[::-1]
            hit = np.nonzero(e >= level)[0]
            if hit.size == 0:
                out.append(None)
                continue
            i = int(hit[0])
            if i == 0:
                out.append(float(z[0]))
                continue
            le = np.log(np.maximum(e[i - 1:i + 1], 1e-300))
            w = (np.log(level) - le[0]) / (le[1] - le[0])
            out.append(float(z[i - 1] + w * (z[i] - z[i - 1])))
        return out

    # -- output ------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "info"}
        d["info"] = {k: v for k, v in self.info.items() if isinstance(v, (int, float, str, bool))}
        return d

    def to_json(self, path=None) -> str:
        """JSON text of :meth:`to_dict`; written atomically when ``path`` is given."""
        return dump_json(self.to_dict(), path)

    @classmethod
    def from_dict(cls, d: dict) -> "FrequencyShift":
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})

    @classmethod
    def from_json(cls, text: str) -> "FrequencyShift":
        return cls.from_dict(json.loads(text))

    def table(self) -> dict:
        """Columns, one row per (Z, amplitude): Z_m, amplitude_m, omega_far and the grid fields."""
        i, j = np.meshgrid(np.arange(self.Z.size), np.arange(self.amplitude.size), indexing="ij")
        i, j = i.ravel(), j.ravel()
        cols = {"Z_m": self.Z[i], "amplitude_m": self.amplitude[j], "omega_far": self.omega_far[j]}
        for n in GRID_FIELDS:
            cols[_CSV_UNITS.get(n, n)] = getattr(self, n)[i, j]
        return cols

    def to_csv(self, path=None) -> str:
        """CSV of :meth:`table` (floats written exactly); atomic write to ``path``."""
        cols = self.table()
        return csv_text(cols, ([repr(float(v)) for v in row] for row in zip(*cols.values())), path)

    def plot(self, ax=None, *, label=None, **line_kw):
        """|Delta f| (Hz) against Z (nm), log-log: computed (markers) and first-order formula (dashed)."""
        from deafm.plots import new_figure

        if ax is None:
            _, ax = new_figure()
        for j, a in enumerate(self.amplitude):
            tag = f"{label + ', ' if label else ''}A = {a * 1e9:.3g} nm"
            ln, = ax.loglog(self.Z * 1e9, np.abs(self.delta_f_hz[:, j]), "o-", ms=3, label=tag, **line_kw)
            ax.loglog(self.Z * 1e9, np.abs(self.first_order_delta_f_hz[:, j]), "--", color=ln.get_color(),
                      lw=0.8, label=f"{tag}, first order")
        ax.set_xlabel("Z (nm)")
        ax.set_ylabel("|Δf| (Hz)")
        return ax
