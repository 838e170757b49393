"""The full ``deafm verify`` run still matches docs/numbers/verify-full.json, from which README's
numbers are rendered (slow: run with ``--runslow``; the quick variant is compared in the default run)."""

import json

import pytest
from verify_stored import assert_matches_stored, load

from deafm.cli import main


@pytest.mark.slow
def test_stored_full_summary_matches_a_fresh_full_run(tmp_path):
    assert main(["verify", "--out", str(tmp_path), "--jobs", "2"]) == 0
    data = json.loads((tmp_path / "results.json").read_text())
    assert_matches_stored(data, load("full"))
