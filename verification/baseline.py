"""Regression against an earlier results.json (``deafm verify --baseline FILE``).

For every check present in both runs (same case id and check name, numeric value) the drift
|value - value_baseline| is compared with the check's own tolerance expressed absolutely
(``rel``: tolerance * |reference|; ``abs``: tolerance). A drift beyond it is flagged. Range and
bound checks have no tolerance of their own; their drift is reported, and flagged only when the
check flipped from passed to failed. A check of the baseline that is absent from a case that ran
in both (renamed or dropped) is listed under ``missing`` and fails the run too: otherwise a renamed
check would silently leave the regression comparison. Cases not run this time (``--only``) are not
compared.

Baselines of schema ``deafm-verify/1`` (before checks had a ``basis``) are read as they are: the
comparison uses value, reference, kind, tolerance and passed only. Each row carries the current
check's basis, and ``basis_changed`` lists the checks whose basis differs from a baseline that
has one (a reclassification, reported, not a failure). Another schema is refused.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

__all__ = ["SCHEMAS", "load_baseline", "compare", "structure_problem"]

#: results.json schemas a baseline may have (1: no ``basis`` on the checks).
SCHEMAS = ("deafm-verify/1", "deafm-verify/2")


def load_baseline(path) -> dict:
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"--baseline: file {str(path)!r} does not exist") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"--baseline: {str(path)!r} is not JSON ({exc})") from None
    if not isinstance(data, dict) or "cases" not in data:
        raise ValueError(f"--baseline: {str(path)!r} is not a deafm verify results.json (no 'cases')")
    schema = data.get("schema")
    if schema not in SCHEMAS:
        raise ValueError(f"--baseline: {str(path)!r} has schema {schema!r}; readable schemas are {SCHEMAS}")
    problem = structure_problem(data)
    if problem:
        raise ValueError(f"--baseline: {str(path)!r} has schema {schema!r} but not its structure: {problem}")
    return data


def structure_problem(data) -> str | None:
    """What :func:`compare` would trip over in a baseline document (None when it can be compared):
    ``cases`` a list of objects with a string ``id`` and a list ``checks`` of objects with a string
    ``name``, a boolean ``passed`` (if present), ``basis`` a string or null (if present)."""
    cases = data.get("cases")
    if not isinstance(cases, list):
        return f"'cases' must be a list, got {type(cases).__name__}"
    for i, case in enumerate(cases):
        where = f"cases[{i}]"
        if not isinstance(case, dict):
            return f"{where} must be an object, got {type(case).__name__}"
        if not isinstance(case.get("id"), str):
            return f"{where}.id must be a string, got {case.get('id')!r}"
        checks = case.get("checks", [])
        if not isinstance(checks, list):
            return f"{where}.checks must be a list, got {type(checks).__name__}"
        for j, c in enumerate(checks):
            w = f"{where}.checks[{j}]"
            if not isinstance(c, dict):
                return f"{w} must be an object, got {type(c).__name__}"
            if not isinstance(c.get("name"), str):
                return f"{w}.name must be a string, got {c.get('name')!r}"
            if "passed" in c and not isinstance(c["passed"], bool):
                return f"{w}.passed must be true or false, got {c['passed']!r}"
            if c.get("basis") is not None and not isinstance(c["basis"], str):
                return f"{w}.basis must be a string or null, got {c['basis']!r}"
        if "status" in case and not isinstance(case["status"], str):
            return f"{where}.status must be a string, got {case['status']!r}"
    return None


def _checks(data) -> dict:
    out = {}
    for case in data.get("cases", []):
        for c in case.get("checks", []):
            out[(case["id"], c["name"])] = c
    return out


def compare(current: dict, baseline: dict) -> dict:
    """Drift table ``{"compared": n, "flagged": [...], "rows": [...]}`` of current vs baseline."""
    now, old = _checks(current), _checks(baseline)
    rows, flagged, basis_changed = [], [], []
    for key in sorted(set(now) & set(old)):
        c, b = now[key], old[key]
        if b.get("basis") is not None and b.get("basis") != c.get("basis"):
            basis_changed.append(f"{key[0]}/{key[1]}: {b['basis']} -> {c.get('basis')}")
        v, vb = c.get("value"), b.get("value")
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (v, vb)):
            continue
        drift = abs(v - vb)
        if c["kind"] == "rel" and isinstance(c["reference"], (int, float)):
            allowed = c["tolerance"] * abs(c["reference"])
        elif c["kind"] == "abs":
            allowed = c["tolerance"]
        else:
            allowed = math.inf
        bad = drift > allowed or (b.get("passed") and not c.get("passed"))
        row = {"case": key[0], "check": key[1], "basis": c.get("basis"), "value": v, "baseline": vb, "drift": drift,
               "allowed": allowed if math.isfinite(allowed) else None, "flagged": bool(bad)}
        rows.append(row)
        if bad:
            flagged.append(row)
    ran = {c["id"] for c in current.get("cases", []) if c.get("status") == "ok"}
    missing = sorted(f"{k[0]}/{k[1]}" for k in set(old) - set(now) if k[0] in ran)
    has_basis = all("basis" in c for c in old.values())
    return {"compared": len(rows), "flagged": flagged, "rows": rows, "missing": missing,
            "basis_changed": basis_changed, "baseline_has_basis": has_basis}
