"""Named checks and case results: what every verification case returns.

A :class:`Check` compares a computed ``value`` with a ``reference`` that comes from somewhere else
(a closed form derived in :mod:`verification.references`, a number printed in the paper, or the
other model) and *computes* ``passed`` from the comparison -- it is never given. The comparison
kinds are

=========  ==================================================================
``rel``    |value - reference| <= tolerance * |reference|
``abs``    |value - reference| <= tolerance
``range``  reference[0] <= value <= reference[1] (tolerance unused, e.g. an observed order)
``max``    value <= reference (an upper bound; tolerance unused)
``min``    value >= reference (a lower bound)
``true``   bool(value) is True (a qualitative fact stated by a number elsewhere)
=========  ==================================================================

A non-finite value never passes. Every check carries ``source`` (where the reference comes from)
and ``note`` (why this tolerance), and a required ``basis``, what the comparison can prove:

=================  ==========================================================================
``independent``    the reference does not come from the code under test: a closed form, a value
                   printed in the paper or a textbook, a separate implementation, a manufactured
                   solution
``cross-model``    one model or solver against another (ROM vs FE, shooting vs multiple scales,
                   BDF vs the cubic model's run): a shared error would go unseen, a differing one not
``consistency``    a sanity property, a trend or a property of the code's own output: it can fail,
                   but it does not verify a number
=================  ==========================================================================

Only the first two verify anything; the report counts each class separately.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Check", "CaseResult", "KINDS", "BASES", "close", "within", "at_most", "at_least", "holds"]

KINDS = ("rel", "abs", "range", "max", "min", "true")
BASES = ("independent", "cross-model", "consistency")


def _num(x):
    """Plain float (or bool / list of floats) for JSON; numpy scalars converted."""
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_num(v) for v in x]
    if x is None:
        return None
    return float(x)


@dataclass
class Check:
    """One named comparison; ``passed`` and ``error`` are computed in ``__post_init__``."""

    name: str
    value: Any
    reference: Any
    kind: str = "rel"
    tolerance: float = 0.0
    units: str = ""
    source: str = ""
    note: str = ""
    basis: str = field(default=None, kw_only=True)
    passed: bool = field(init=False)
    error: float | None = field(init=False)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")
        if not (isinstance(self.tolerance, (int, float)) and self.tolerance >= 0):
            raise ValueError(f"tolerance must be a number >= 0, got {self.tolerance!r}")
        if self.basis not in BASES:
            raise ValueError(f"check {self.name!r}: basis must be one of {BASES}, got {self.basis!r}")
        self.value = _num(self.value)
        self.reference = _num(self.reference)
        self.passed, self.error = self._evaluate()

    def _evaluate(self):
        v, r, k = self.value, self.reference, self.kind
        if k == "true":
            return bool(v), None
        if isinstance(v, list) or v is None or not math.isfinite(v):
            return False, None
        if k == "range":
            lo, hi = r
            return bool(lo <= v <= hi), None
        if not math.isfinite(r):
            return False, None
        if k == "max":
            return bool(v <= r), v - r
        if k == "min":
            return bool(v >= r), r - v
        diff = abs(v - r)
        if k == "abs":
            return bool(diff <= self.tolerance), diff
        rel = diff / abs(r) if r != 0 else (0.0 if diff == 0 else math.inf)
        return bool(rel <= self.tolerance), rel

    def as_dict(self) -> dict:
        return {
            "name": self.name, "value": self.value, "reference": self.reference, "kind": self.kind,
            "tolerance": self.tolerance, "units": self.units, "passed": self.passed,
            "error": self.error, "source": self.source, "note": self.note, "basis": self.basis,
        }

    def describe(self) -> str:
        """'value vs reference (kind tol)' as one readable line."""
        def fmt(x):
            if isinstance(x, list):
                return "[" + ", ".join(fmt(y) for y in x) + "]"
            if isinstance(x, bool) or x is None:
                return str(x)
            return f"{x:.6g}"
        tol = {"rel": f"rel. tol {self.tolerance:.2g}", "abs": f"abs. tol {self.tolerance:.2g}",
               "range": "in range", "max": "upper bound", "min": "lower bound", "true": "holds"}[self.kind]
        return f"{fmt(self.value)} vs {fmt(self.reference)} {self.units} ({tol})".replace("  ", " ")


def close(name, value, reference, *, basis, rtol=None, atol=None, units="", source="", note="") -> Check:
    """A ``rel`` check (``rtol``) or an ``abs`` check (``atol``); exactly one must be given."""
    if (rtol is None) == (atol is None):
        raise ValueError(f"close({name!r}): give exactly one of rtol, atol")
    kind, tol = ("rel", rtol) if rtol is not None else ("abs", atol)
    return Check(name, value, reference, kind, float(tol), units, source, note, basis=basis)


def within(name, value, lo, hi, *, basis, units="", source="", note="") -> Check:
    return Check(name, value, [lo, hi], "range", 0.0, units, source, note, basis=basis)


def at_most(name, value, bound, *, basis, units="", source="", note="") -> Check:
    return Check(name, value, bound, "max", 0.0, units, source, note, basis=basis)


def at_least(name, value, bound, *, basis, units="", source="", note="") -> Check:
    return Check(name, value, bound, "min", 0.0, units, source, note, basis=basis)


def holds(name, condition, *, basis, source="", note="") -> Check:
    return Check(name, bool(condition), True, "true", 0.0, "", source, note, basis=basis)


@dataclass
class CaseResult:
    """What a case returns: its checks, figures (file names beside index.html), explanatory text,
    departures from the printed paper keyed by erratum ('E1'..'E10', 'BC'), tables, timings.

    ``status``: 'ok' (ran; see the checks), 'error' (raised: ``error`` holds the traceback).
    ``missing``: checks the case declares (its ``CHECKS``) but did not produce; ``undeclared``:
    checks it produced without declaring them. Either makes the case fail.
    """

    id: str
    title: str = ""
    checks: list[Check] = field(default_factory=list)
    figures: list[str] = field(default_factory=list)
    text: list[str] = field(default_factory=list)
    departures: dict[str, str] = field(default_factory=dict)
    tables: list[dict] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    params: dict[str, dict] = field(default_factory=dict)
    status: str = "ok"
    error: str = ""
    elapsed: float = 0.0
    quick: bool = False
    missing: list[str] = field(default_factory=list)
    undeclared: list[str] = field(default_factory=list)

    def add(self, *checks: Check) -> None:
        self.checks.extend(checks)

    @property
    def n_passed(self) -> int:
        return sum(c.passed for c in self.checks)

    @property
    def ok(self) -> bool:
        """True when the case ran and every check passed (a case with no check is not ok)."""
        return (self.status == "ok" and bool(self.checks) and all(c.passed for c in self.checks)
                and not self.missing and not self.undeclared)

    def counts(self) -> dict[str, int]:
        """Number of checks of each basis (:data:`BASES`)."""
        return {b: sum(c.basis == b for c in self.checks) for b in BASES}

    def as_dict(self) -> dict:
        return {
            "id": self.id, "title": self.title, "status": self.status, "error": self.error,
            "elapsed": self.elapsed, "quick": self.quick, "n_checks": len(self.checks),
            "n_passed": self.n_passed, "n_by_basis": self.counts(),
            "missing": list(self.missing), "undeclared": list(self.undeclared),
            "checks": [c.as_dict() for c in self.checks],
            "figures": list(self.figures), "text": list(self.text), "departures": dict(self.departures),
            "tables": self.tables, "timings": dict(self.timings), "params": self.params,
        }
