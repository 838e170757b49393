"""The continuation engine itself on a manufactured two-unknown branch with its default stability.

:func:`deafm.continuation.trace_branch` serves both models' static curves, but each model passes
its own stability test (the ROM its modal criterion, the FE its classifier), so the engine's
default test, :func:`deafm.continuation.default_stability` (stable iff no eigenvalue of dR/du has
a negative real part), is exercised by no model case. Here it runs on

    R(x, y; lam) = (x^3 - x - lam,  y - x^2),

whose branch is the S-curve lam = x^3 - x, y = x^2, with dR/du = [[3x^2 - 1, 0], [-2x, 1]]:
eigenvalues 3x^2 - 1 and 1, so a point is stable exactly when |x| > 1/sqrt(3), and the folds sit
at x = -+1/sqrt(3), lam = +-2/(3 sqrt 3). One eigenvalue stays +1 everywhere: a test that asks for
any instead of all eigenvalues non-negative flags the whole curve stable. The references are
these closed forms (independent); the trace starts at x = -1.5 and runs to lam = 1.5.
"""

from __future__ import annotations

import math

import numpy as np

from ..checks import at_most, holds

ID = "continuation-manufactured"
TITLE = "Continuation engine on the manufactured S-curve lam = x^3 - x: default stability flags and folds vs closed form"
ORDER = 157
COST = 0.3
CHECKS = ("default stability flags vs closed form |x| > 1/sqrt(3) (wrong flags)",
          "fold lam vs +-2 / (3 sqrt 3), largest error",
          "each fold index brackets its closed-form x",
          "two folds found, the curve traced to lam = 1.5")
X_FOLD = 1.0 / math.sqrt(3.0)
LAM_FOLD = 2.0 / (3.0 * math.sqrt(3.0))


def _R(u, lam):
    x, y = u
    return np.array([x ** 3 - x - lam, y - x * x])


def _J(u, lam):
    x = u[0]
    return np.array([[3 * x * x - 1.0, 0.0], [-2.0 * x, 1.0]])


def _Jl(u, lam):
    return np.array([-1.0, 0.0])


def run(ctx):
    from deafm.continuation import trace_branch

    res = ctx.result
    with ctx.timer("trace"):
        br = trace_branch(_R, _J, _Jl, np.array([-1.5, 2.25]), -1.5 ** 3 + 1.5, lam_bounds=(-2.0, 1.5),
                          direction=+1, ds=0.05, ds_max=0.1, tol=1e-12)
    x = br.u[:, 0]
    # points within 1e-6 of a fold have a zero eigenvalue up to the corrector's error: not judged
    judged = np.abs(np.abs(x) - X_FOLD) > 1e-6
    wrong = int(np.sum((br.stable != (np.abs(x) > X_FOLD))[judged]))
    res.add(at_most("default stability flags vs closed form |x| > 1/sqrt(3) (wrong flags)", wrong, 0,
                    basis="independent", source="eigenvalues 3x^2 - 1 and 1 of dR/du (closed form)",
                    note=f"{int(judged.sum())} of {x.size} points judged (|x| more than 1e-6 from a fold)"))
    lams = sorted(f.lam for f in br.folds)
    err = max((abs(a - b) for a, b in zip(lams, (-LAM_FOLD, LAM_FOLD))), default=math.inf) \
        if len(lams) == 2 else math.inf
    res.add(at_most("fold lam vs +-2 / (3 sqrt 3), largest error", err, 1e-11, basis="independent",
                    source="d lam / dx = 3x^2 - 1 = 0 (closed form)",
                    note="fold refinement to the corrector tolerance 1e-12; measured below 1e-14"))
    ok = len(br.folds) == 2
    for f in br.folds:
        i = f.index
        ok &= 0 <= i < x.size - 1 and min(x[i], x[i + 1]) <= math.copysign(X_FOLD, f.u[0]) <= max(x[i], x[i + 1])
    res.add(holds("each fold index brackets its closed-form x", ok, basis="independent",
                  source="x = -+1/sqrt(3)", note="the fold lies between branch points index and index + 1"))
    res.add(holds("two folds found, the curve traced to lam = 1.5", len(br.folds) == 2 and
                  abs(br.lam[-1] - 1.5) < 1e-12 and br.info.get("reason") == "lam_bounds", basis="consistency",
                  source="the trace's own end", note=f"reason {br.info.get('reason')!r}, {x.size} points"))
    res.tables.append({"title": "Folds of the manufactured S-curve", "columns": ["x", "lam", "index", "closed-form lam"],
                       "rows": [[float(f.u[0]), f.lam, f.index, math.copysign(LAM_FOLD, -f.u[0])] for f in br.folds]})
    res.text.append(f"{x.size} points, {len(br.folds)} folds, {int(np.sum(~br.stable))} points flagged unstable "
                    f"(closed form: the middle arc |x| < 1/sqrt(3)).")
    return res
