"""Grid (h) and time-step (dt) convergence studies of a scalar quantity.

For a quantity q computed on a sequence of grids with sizes h_1 > h_2 > ... (h = 1/n_elements, or
the time step), the table gives the value, the error (against ``reference``, or else against the
Richardson-extrapolated value of the three finest grids), the observed order of each refinement,
the Richardson extrapolation and Roache's grid convergence index

    GCI_fine = Fs |(q_fine - q_coarse) / q_fine| / (r^p - 1),

with the safety factor Fs = 1.25 when three or more grids are used and Fs = 3 with two (Roache 1994,
J. Fluids Eng. 116:405). With three grids and no reference, p comes from the three finest values,
for any refinement ratios, by the fixed-point iteration of Celik et al. (2008, J. Fluids Eng.
130:078001): p = |ln|e32/e21| + ln((r21^p - s)/(r32^p - s))| / ln r21, s = sign(e32/e21).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["ConvergenceTable", "study", "h_study", "dt_study", "loglog_slope"]


@dataclass
class ConvergenceTable:
    """Rows ordered from coarse to fine. ``order[i]`` is the observed order between rows i-1 and
    i (None for the first row, or where the two errors are equal or zero)."""

    size: np.ndarray  # h or dt
    n: np.ndarray | None  # n_elements for an h-study
    value: np.ndarray
    error: np.ndarray
    order: list
    extrapolated: float | None
    observed_order: float | None
    gci: float | None
    safety_factor: float
    reference: float | None
    info: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"size": self.size.tolist(), "n": None if self.n is None else self.n.tolist(),
                "value": self.value.tolist(), "error": self.error.tolist(), "order": self.order,
                "extrapolated": self.extrapolated, "observed_order": self.observed_order, "gci": self.gci,
                "safety_factor": self.safety_factor, "reference": self.reference}

    def to_text(self) -> str:
        head = f"{'n' if self.n is not None else 'dt':>10} {'value':>22} {'error':>12} {'order':>7}"
        lines = [head]
        for i in range(len(self.value)):
            label = f"{int(self.n[i]):>10d}" if self.n is not None else f"{self.size[i]:>10.3e}"
            o = "" if self.order[i] is None else f"{self.order[i]:.3f}"
            lines.append(f"{label} {self.value[i]:>22.15g} {self.error[i]:>12.3e} {o:>7}")
        if self.extrapolated is not None:
            lines.append(f"Richardson extrapolation {self.extrapolated:.15g} (observed order {self.observed_order:.3f})")
        if self.gci is not None:
            lines.append(f"GCI (fine grid, Fs = {self.safety_factor}) = {self.gci:.3e}")
        return "\n".join(lines)


def loglog_slope(x, y) -> float:
    """Least-squares slope of log y against log x."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if np.any(x <= 0) or np.any(y <= 0):
        raise ValueError("loglog_slope needs positive x and y")
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def _order_three(f1, f2, f3, r21, r32, max_iter=200):
    """Observed order from fine f1, medium f2, coarse f3 (Celik et al. 2008 notation: r21 = h2/h1,
    r32 = h3/h2), None if undefined (oscillatory with no solution, or a zero difference)."""
    e21, e32 = f2 - f1, f3 - f2
    if e21 == 0 or e32 == 0:
        return None
    s = math.copysign(1.0, e32 / e21)
    lr = math.log(abs(e32 / e21))
    p = abs(lr) / math.log(r21)
    for _ in range(max_iter):
        num, den = r21**p - s, r32**p - s
        if num <= 0 or den <= 0:
            return None
        p_new = abs(lr + math.log(num / den)) / math.log(r21)
        if abs(p_new - p) <= 1e-13 * max(1.0, p):
            return p_new
        p = p_new
    return p


def study(size, value, reference=None, n=None) -> ConvergenceTable:
    """Convergence table of ``value`` computed at the decreasing sizes ``size`` (module docstring)."""
    h = np.asarray(size, dtype=float).ravel()
    q = np.asarray(value, dtype=float).ravel()
    if h.size != q.size or h.size < 2:
        raise ValueError(f"size and value must have the same length >= 2, got {h.size} and {q.size}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"value must be finite, got {q!r}")
    if np.any(h <= 0) or np.any(np.diff(h) >= 0):
        raise ValueError(f"size must be positive and strictly decreasing (coarse to fine), got {h!r}")
    Fs = 1.25 if h.size >= 3 else 3.0
    p_obs, q_ext = None, None
    if h.size >= 3:
        p_obs = _order_three(q[-1], q[-2], q[-3], h[-2] / h[-1], h[-3] / h[-2])
    r = h[-2] / h[-1]
    if p_obs is None and reference is not None:
        e1, e2 = abs(q[-2] - reference), abs(q[-1] - reference)
        p_obs = math.log(e1 / e2) / math.log(r) if e1 > 0 and e2 > 0 and e1 != e2 else None
    if p_obs is not None and p_obs > 0:
        q_ext = float(q[-1] + (q[-1] - q[-2]) / (r**p_obs - 1.0))
    ref = float(reference) if reference is not None else q_ext
    if ref is None:
        err = np.abs(np.diff(q, prepend=q[0]))  # change from the previous grid
    else:
        err = np.abs(q - ref)
    order = [None]
    for i in range(1, h.size):
        if err[i - 1] > 0 and err[i] > 0 and err[i - 1] != err[i]:
            order.append(math.log(err[i - 1] / err[i]) / math.log(h[i - 1] / h[i]))
        else:
            order.append(None)
    gci = None
    if p_obs is not None and p_obs > 0 and q[-1] != 0:
        gci = Fs * abs((q[-1] - q[-2]) / q[-1]) / (r**p_obs - 1.0)
    return ConvergenceTable(size=h, n=None if n is None else np.asarray(n), value=q, error=err, order=order,
                            extrapolated=q_ext, observed_order=p_obs, gci=gci, safety_factor=Fs,
                            reference=None if reference is None else float(reference),
                            info={"error_against": "reference" if reference is not None else
                                  ("richardson" if q_ext is not None else "previous grid")})


def h_study(quantity_fn, n_elements_list, reference=None) -> ConvergenceTable:
    """h-refinement study: ``quantity_fn(n_elements) -> float`` on increasing ``n_elements_list``."""
    ns = [int(k) for k in n_elements_list]
    if any(k < 1 for k in ns) or any(b <= a for a, b in zip(ns, ns[1:])):
        raise ValueError(f"n_elements_list must be increasing positive integers, got {n_elements_list!r}")
    vals = [float(quantity_fn(k)) for k in ns]
    return study(1.0 / np.array(ns, dtype=float), vals, reference, n=np.array(ns))


def dt_study(quantity_fn, dt_list, reference=None) -> ConvergenceTable:
    """Time-step study: ``quantity_fn(dt) -> float`` on decreasing ``dt_list``."""
    dts = np.asarray(dt_list, dtype=float)
    vals = [float(quantity_fn(float(d))) for d in dts]
    return study(dts, vals, reference)
