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

Values are checked on reading: a check's value is a finite number, true/false, null or one of the
strings 'nan', 'inf', '-inf' (how deafm writes a non-finite value); JSON NaN / Infinity tokens and
other strings are refused, and so is a baseline with no finite value in the cases to run -- it
would compare nothing and pass. A drift that is NaN (a value turned non-finite) is flagged.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

__all__ = ["SCHEMAS", "load_baseline", "compare", "structure_problem"]

#: results.json schemas a baseline may have (1: no ``basis`` on the checks).
SCHEMAS = ("deafm-verify/1", "deafm-verify/2")


#: Strings a check value may be in a results.json: deafm.io writes non-finite floats so.
NON_FINITE = ("nan", "inf", "-inf")


def _no_constant(token):
    raise ValueError(f"a JSON {token} token: not a finite number (deafm verify writes non-finite values "
                     f"as the strings {', '.join(map(repr, NON_FINITE))})")


def load_baseline(path, ids=None) -> dict:
    """The baseline document, checked: schema, structure (:func:`structure_problem`, values
    included), and at least one check with a finite numeric value to compare -- in the cases
    ``ids`` when given (the cases about to run), so a baseline that would compare nothing is
    refused before the run instead of passing with "0 checks compared"."""
    from deafm.cli_common import read_regular_file

    path = Path(path)
    if not path.exists():
        raise ValueError(f"--baseline: file {str(path)!r} does not exist")
    raw = read_regular_file(path, f"--baseline {str(path)!r}")
    try:
        data = json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
    except RecursionError:
        raise ValueError(f"--baseline: {str(path)!r} is nested too deeply to be a results.json") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"--baseline: {str(path)!r} is not JSON ({exc})") from None
    except ValueError as exc:  # _no_constant
        raise ValueError(f"--baseline: {str(path)!r} holds {exc}") from None
    if not isinstance(data, dict) or "cases" not in data:
        raise ValueError(f"--baseline: {str(path)!r} is not a deafm verify results.json (no 'cases')")
    schema = data.get("schema")
    if schema not in SCHEMAS:
        raise ValueError(f"--baseline: {str(path)!r} has schema {schema!r}; readable schemas are {SCHEMAS}")
    problem = structure_problem(data)
    if problem:
        raise ValueError(f"--baseline: {str(path)!r} has schema {schema!r} but not its structure: {problem}")
    wanted = None if ids is None else set(ids)
    usable = [k for k, c in _checks(data).items() if (wanted is None or k[0] in wanted) and _finite_number(c.get("value"))]
    if not usable:
        where = "" if wanted is None else f" of the cases run ({', '.join(sorted(wanted))})"
        raise ValueError(f"--baseline: {str(path)!r} has no check with a finite value{where}: it would compare "
                         "nothing; give the results.json of a run of these cases")
    return data


def _finite_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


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
            v = c.get("value")
            if not (v is None or isinstance(v, bool) or _finite_number(v) or v in NON_FINITE):
                return (f"{w}.value must be a number, true/false, null or one of {NON_FINITE} (a non-finite "
                        f"value), got {v!r}")
            tol = c.get("tolerance")
            if tol is not None and not (_finite_number(tol) and tol >= 0):
                return f"{w}.tolerance must be a finite number >= 0 or null, got {tol!r}"
            if "kind" in c and not isinstance(c["kind"], str):
                return f"{w}.kind must be a string, got {c['kind']!r}"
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
        bad = not drift <= allowed or (b.get("passed") and not c.get("passed"))  # a NaN drift is one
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
