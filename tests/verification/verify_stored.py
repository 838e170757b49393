"""The comparison a fresh verify run must pass against a stored run in docs/numbers/."""

from __future__ import annotations

import json
from pathlib import Path

from deafm_verify.baseline import compare

NUMBERS = Path(__file__).resolve().parents[2] / "docs" / "numbers"
HINT = "stale docs/numbers: run `python tools/readme_numbers.py refresh`"


def load(variant: str) -> dict:
    return json.loads((NUMBERS / f"verify-{variant}.json").read_text(encoding="utf-8"))


def assert_matches_stored(data: dict, stored: dict) -> None:
    """Same cases and checks, each value within its own tolerance of the stored one."""
    key = lambda run: sorted((c["id"], k["name"]) for c in run["cases"] for k in c["checks"])
    assert key(data) == key(stored), HINT
    assert data["summary"]["n_checks"] == stored["summary"]["n_checks"], HINT
    cmp = compare(data, stored)
    assert cmp["compared"] > 0 and not cmp["missing"], HINT
    assert not cmp["flagged"], (HINT, [(r["case"], r["check"], r["value"], r["baseline"]) for r in cmp["flagged"]])
