"""`deafm verify --quick` end to end: exit code, results.json schema, every check passes."""

import json

import pytest

from deafm.cli import main
from deafm_verify.checks import BASES, KINDS
from deafm_verify.registry import case_ids


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("verify")
    mp = pytest.MonkeyPatch()
    mp.setenv("DEAFM_VERIFY_STRICT_FP", "1")  # the spawned workers raise on floating-point trouble too
    try:
        code = main(["verify", "--quick", "--out", str(out), "--jobs", "2"])
    finally:
        mp.undo()
    return code, out, json.loads((out / "results.json").read_text())


def test_quick_exit_code_and_files(quick_run):
    code, out, data = quick_run
    failed = [(c["id"], k["name"]) for c in data["cases"] for k in c["checks"] if not k["passed"]]
    errors = [(c["id"], c["error"][-300:]) for c in data["cases"] if c["status"] == "error"]
    assert not errors
    assert not failed
    assert code == 0
    html = (out / "index.html").read_text()
    assert "Headline" in html and "Departures from the printed paper" in html
    for c in data["cases"]:
        for f in c["figures"]:
            assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_results_schema(quick_run):
    """Every field a regression user (``--baseline``, scripts reading results.json) relies on."""
    import datetime

    from deafm import Params
    from deafm.presets import PRESETS
    from deafm_verify.checks import Check

    _, out, data = quick_run
    assert data["schema"] == "deafm-verify/2"
    assert data["quick"] is True and data["jobs"] == 2
    datetime.datetime.fromisoformat(data["created"])
    v = data["versions"]
    assert {"deafm", "python", "numpy", "scipy", "skfem", "matplotlib", "platform"} <= set(v)
    assert all(isinstance(v[k], str) and v[k] for k in ("deafm", "python", "numpy", "scipy"))
    # the parameters of every preset, complete enough to rebuild it
    assert {"paper", "ref42"} <= set(data["parameters"])
    for name, par in data["parameters"].items():
        assert Params(**par) == PRESETS[name](), name  # the preset is rebuilt exactly from the JSON
        assert {"L", "b", "d", "mu", "ell", "eps", "H", "R", "Z", "phi_dc", "phi_ac", "Omega"} <= set(par)
    assert set(data["departures"]) == {f"E{i}" for i in range(1, 11)} | {"BC"}
    assert [c["id"] for c in data["cases"]] == case_ids()
    s = data["summary"]
    assert s["n_checks"] == sum(len(c["checks"]) for c in data["cases"]) > 0
    assert s["n_passed"] == sum(k["passed"] for c in data["cases"] for k in c["checks"])
    assert s["n_failed"] == s["n_checks"] - s["n_passed"]
    # the counts per basis: each class counted from the checks themselves, adding up to the total
    assert set(s["n_by_basis"]) == set(BASES)
    for b in BASES:
        assert s["n_by_basis"][b] == sum(k["basis"] == b for c in data["cases"] for k in c["checks"]), b
    assert sum(s["n_by_basis"].values()) == s["n_checks"]
    assert s["n_by_basis"]["independent"] > 0 and s["n_by_basis"]["cross-model"] > 0
    assert s["n_missing"] == 0 and s["n_undeclared"] == 0 and s["import_errors"] == {}
    assert 0 < s["wall_time"] and s["n_cases"] == len(data["cases"])
    for c in data["cases"]:
        assert set(c) >= {"id", "title", "status", "error", "elapsed", "quick", "checks", "figures", "text",
                          "departures", "tables", "timings", "params", "n_by_basis", "missing",
                          "undeclared"}, c["id"]
        assert c["missing"] == [] and c["undeclared"] == [], c["id"]
        assert sum(c["n_by_basis"].values()) == len(c["checks"]), c["id"]
        assert c["status"] in ("ok", "error", "skipped")
        assert c["title"] and c["quick"] is True
        assert isinstance(c["elapsed"], float) and c["elapsed"] >= 0
        assert c["status"] != "ok" or c["checks"], f"{c['id']} ran but made no check"
        assert all(isinstance(t, float) and t >= 0 for t in c["timings"].values()), c["id"]
        assert set(c["departures"]) <= set(data["departures"]), c["id"]
        for label, par in c["params"].items():  # the parameters this case ran with
            Params(**par)
        for f in c["figures"]:
            assert (out / f).is_file()
        names = [k["name"] for k in c["checks"]]
        assert len(set(names)) == len(names), f"{c['id']}: check names must be unique (baseline key)"
        for k in c["checks"]:
            assert set(k) >= {"name", "value", "reference", "kind", "tolerance", "units", "passed",
                              "error", "source", "note", "basis"}
            assert k["basis"] in BASES, (c["id"], k["name"])
            assert k["kind"] in KINDS and k["source"] and k["note"], (c["id"], k["name"])
            assert isinstance(k["passed"], bool) and isinstance(k["units"], str)
            assert isinstance(k["tolerance"], float) and k["tolerance"] >= 0
            # the verdict stored in the file follows from the stored numbers (nothing given by hand)
            again = Check(k["name"], k["value"], k["reference"], k["kind"], k["tolerance"], basis=k["basis"])
            assert again.passed == k["passed"], (c["id"], k["name"])


def test_every_check_declared_and_classified(quick_run):
    """What each case produced is what it declares (its CHECKS), each with a valid basis; the page
    and the verdict line state the counts per basis."""
    from deafm_verify.registry import expected_checks, load_case
    from deafm_verify.report import headline

    _, out, data = quick_run
    for c in data["cases"]:
        assert sorted(k["name"] for k in c["checks"]) == sorted(expected_checks(load_case(c["id"]), True)), c["id"]
        assert all(k["basis"] in BASES for k in c["checks"]), c["id"]
    line = headline(data["summary"])
    assert line.endswith("; all passed") and line.startswith(f"{data['summary']['n_checks']} checks: ")
    assert line in (out / "index.html").read_text()


def test_stored_quick_summary_matches_this_run(quick_run):
    """docs/numbers/verify-quick.json (from which README's counts come, via the full run stored beside
    it) still describes the code: the same cases and checks, each value within its own tolerance."""
    from verify_stored import assert_matches_stored, load

    _, _, data = quick_run
    assert_matches_stored(data, load("quick"))
