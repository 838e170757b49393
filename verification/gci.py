"""Grid-convergence arithmetic (Roache 1994, J. Fluids Eng. 116:405; Roache 1998).

For solutions f1 (fine), f2, f3 (coarse) on grids refined by a constant ratio r:

* observed order  p = ln((f3 - f2) / (f2 - f1)) / ln r,
* Richardson extrapolation  f_ext = f1 + (f1 - f2) / (r^p - 1),
* grid convergence index of the fine grid  GCI = Fs |(f2 - f1) / f1| / (r^p - 1), Fs = 1.25 for
  three or more grids -- an error band that should contain the exact value.
"""

from __future__ import annotations

import math

__all__ = ["observed_order", "richardson", "gci_fine", "slope"]


def observed_order(f1: float, f2: float, f3: float, r: float = 2.0) -> float:
    d21, d32 = f2 - f1, f3 - f2
    if d21 == 0 or d32 == 0 or d32 / d21 <= 0:
        raise ValueError(f"no monotone convergence: f1, f2, f3 = {f1!r}, {f2!r}, {f3!r}")
    return math.log(d32 / d21) / math.log(r)


def richardson(f1: float, f2: float, p: float, r: float = 2.0) -> float:
    return f1 + (f1 - f2) / (r**p - 1.0)


def gci_fine(f1: float, f2: float, p: float, r: float = 2.0, Fs: float = 1.25) -> float:
    """Relative GCI of the fine-grid value."""
    return Fs * abs((f2 - f1) / f1) / (r**p - 1.0)


def slope(x, e) -> float:
    """Least-squares slope of log e against log x (an observed order from errors)."""
    import numpy as np

    return float(np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(e, float)), 1)[0])
