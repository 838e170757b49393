"""Exception types shared by both models.

User errors (a bad argument or parameter) are ``ValueError`` with a message naming the argument,
its value and what is allowed. Solver failures are :class:`SolverError` subclasses (a
``RuntimeError``): they carry ``diagnostics`` (a dict: residual history, last good state, likely
cause) so that a caller -- or the CLI, which prints them as one paragraph and exits 1 -- can say
what went wrong without a traceback.
"""

from __future__ import annotations

__all__ = ["SolverError", "NonFiniteResult", "StaticSolveError", "check_finite"]

import numpy as np


class SolverError(RuntimeError):
    """A computation that could not produce a result; ``diagnostics`` says why."""

    def __init__(self, message: str, **diagnostics):
        super().__init__(message)
        self.diagnostics = diagnostics


class StaticSolveError(SolverError):
    """No static equilibrium was found (either model). ``diagnostics['cause']`` names why:
    ``"fold"`` (a limit point of the load path was located: the evidence that none exists past it),
    ``"round-off"`` (Newton stalled at the round-off floor of the residual), ``"contact"`` (every
    step reaches the sample), ``"max_iter"`` or ``"stall"``; plus ``residual_norms`` and the last
    good state ``u_last`` (and, after a load continuation, ``load_fraction`` reached)."""


class NonFiniteResult(SolverError):
    """A result would have held NaN or inf: refused at the result constructor."""


def check_finite(owner: str, **arrays) -> None:
    """Raise :class:`NonFiniteResult` naming ``owner.field`` when any value is NaN or inf."""
    for name, value in arrays.items():
        if value is None:
            continue
        a = np.asarray(value)
        if a.dtype.kind in "fc" and not np.all(np.isfinite(a)):
            bad = int(np.size(a) - np.count_nonzero(np.isfinite(a)))
            raise NonFiniteResult(f"{owner}.{name} holds {bad} non-finite value(s): the computation "
                                  "diverged or failed without being caught; no result is returned",
                                  field=f"{owner}.{name}")
