"""The full ``deafm verify`` run still matches docs/numbers/verify-full.json, from which README's
numbers are rendered (slow: run with ``--runslow``; the quick variant is compared in the default run)."""

import json
from pathlib import Path

import pytest

from deafm.cli import main
from verification.baseline import compare

STORED = Path(__file__).resolve().parents[2] / "docs" / "numbers" / "verify-full.json"


@pytest.mark.slow
def test_stored_full_summary_matches_a_fresh_full_run(tmp_path):
    assert main(["verify", "--out", str(tmp_path), "--jobs", "2"]) == 0
    data = json.loads((tmp_path / "results.json").read_text())
    stored = json.loads(STORED.read_text(encoding="utf-8"))
    key = lambda run: sorted((c["id"], k["name"]) for c in run["cases"] for k in c["checks"])
    hint = "stale docs/numbers: run `python tools/readme_numbers.py refresh`"
    assert key(data) == key(stored), hint
    assert data["summary"]["n_checks"] == stored["summary"]["n_checks"], hint
    cmp = compare(data, stored)
    assert cmp["compared"] > 0 and not cmp["missing"], hint
    assert not cmp["flagged"], (hint, [(r["case"], r["check"], r["value"], r["baseline"]) for r in cmp["flagged"]])
