"""The check/report machinery: passed is computed, bad input is refused, baseline drift is flagged."""

import json
import math

import pytest

from deafm.cli import main
from deafm_verify import baseline
from deafm_verify.checks import Check, at_least, at_most, close, holds, within


def test_check_kinds_compute_passed():
    assert close("a", 1.0 + 1e-7, 1.0, rtol=1e-6, basis="independent").passed
    assert not close("a", 1.0 + 1e-5, 1.0, rtol=1e-6, basis="independent").passed
    assert close("b", 0.1, 0.0, atol=0.2, basis="independent").passed and not close("b", 0.3, 0.0, atol=0.2, basis="independent").passed
    assert within("o", 4.0, 3.7, 4.3, basis="independent").passed and not within("o", 3.6, 3.7, 4.3, basis="independent").passed
    assert at_most("m", 1.0, 2.0, basis="independent").passed and not at_most("m", 3.0, 2.0, basis="independent").passed
    assert at_least("m", 3.0, 2.0, basis="independent").passed and not at_least("m", 1.0, 2.0, basis="independent").passed
    assert holds("h", True, basis="independent").passed and not holds("h", False, basis="independent").passed
    assert not close("nan", math.nan, 1.0, rtol=1.0, basis="independent").passed
    assert not close("inf", math.inf, math.inf, rtol=1.0, basis="independent").passed


def test_check_refuses_bad_input():
    with pytest.raises(ValueError, match="kind"):
        Check("x", 1.0, 1.0, kind="nearly")
    with pytest.raises(ValueError, match="tolerance"):
        Check("x", 1.0, 1.0, tolerance=-1.0)
    with pytest.raises(ValueError, match="exactly one of rtol, atol"):
        close("x", 1.0, 1.0, basis="independent")


def test_unknown_case_and_bad_jobs(tmp_path, capsys):
    assert main(["verify", "--only", "no-such-case", "--out", str(tmp_path)]) == 2
    assert "unknown case id 'no-such-case'" in capsys.readouterr().err
    assert main(["verify", "--jobs", "0", "--out", str(tmp_path)]) == 2


def test_baseline_drift_flagged(tmp_path):
    out = tmp_path / "a"
    assert main(["verify", "--only", "sec5-coefficients", "--out", str(out)]) == 0
    data = json.loads((out / "results.json").read_text())
    # a baseline whose alpha_q differs by 10x the check's tolerance must be flagged
    case = next(c for c in data["cases"] if c["id"] == "sec5-coefficients")
    chk = next(k for k in case["checks"] if k["name"] == "alpha_q vs printed")
    chk["value"] = chk["value"] * (1 + 10 * chk["tolerance"])
    base = tmp_path / "base.json"
    base.write_text(json.dumps(data))
    code = main(["verify", "--only", "sec5-coefficients", "--out", str(tmp_path / "b"),
                 "--baseline", str(base)])
    assert code == 1
    new = json.loads((tmp_path / "b" / "results.json").read_text())
    assert [r["check"] for r in new["baseline"]["flagged"]] == ["alpha_q vs printed"]
    # and an unchanged baseline flags nothing
    clean = json.loads((out / "results.json").read_text())
    assert baseline.compare(clean, clean)["flagged"] == []
    with pytest.raises(ValueError, match="does not exist"):
        baseline.load_baseline(tmp_path / "missing.json")


def test_failures_reach_the_verdict_and_the_page():
    from deafm_verify.checks import CaseResult
    from deafm_verify.report import build_results, failed, render_html

    good = CaseResult(id="a", title="ok case", checks=[close("x", 1.0, 1.0, rtol=1e-9, source="s", note="n", basis="independent")])
    bad = CaseResult(id="b", title="bad case", checks=[close("y", 2.0, 1.0, rtol=1e-9, source="s", note="n", basis="independent")])
    err = CaseResult(id="c", title="raising case", status="error", error="Traceback ...\nRuntimeError: boom")
    for cases, verdict in (([good], False), ([good, bad], True), ([good, err], True)):
        res = build_results([c.as_dict() for c in cases], quick=True, wall_time=0.1)
        assert failed(res) is verdict
        page = render_html(res)
        assert ("FAILED" in page) is verdict
    assert "RuntimeError: boom" in page  # the traceback of a raising case is shown


def test_list_cases(capsys):
    assert main(["verify", "--list"]) == 0
    out = capsys.readouterr().out
    for cid in ("sec5-coefficients", "fig02", "fig12", "linear-frequencies", "formulations", "mms",
                "convergence-h", "convergence-modes"):
        assert cid in out


def _results(*checks, case="c", status="ok"):
    """A minimal results.json document holding ``checks`` in one case."""
    return {"cases": [{"id": case, "status": status, "checks": [k.as_dict() for k in checks]}]}


def test_baseline_compare_uses_each_checks_own_tolerance():
    # rel: allowed drift = tolerance * |reference| = 1e-3 * 2 = 2e-3; abs: allowed = tolerance
    base = _results(close("r", 2.0, 2.0, rtol=1e-3, basis="independent"), close("a", 0.0, 0.0, atol=1e-2, basis="independent"))
    inside = _results(close("r", 2.0 + 1.9e-3, 2.0, rtol=1e-3, basis="independent"), close("a", -0.9e-2, 0.0, atol=1e-2, basis="independent"))
    cmp = baseline.compare(inside, base)
    assert cmp["compared"] == 2 and cmp["flagged"] == [] and cmp["missing"] == []
    outside = _results(close("r", 2.0 - 2.1e-3, 2.0, rtol=1e-3, basis="independent"), close("a", 1.1e-2, 0.0, atol=1e-2, basis="independent"))
    flagged = baseline.compare(outside, base)["flagged"]
    assert [r["check"] for r in flagged] == ["a", "r"]
    r = next(r for r in flagged if r["check"] == "r")
    assert r["drift"] == pytest.approx(2.1e-3) and r["allowed"] == pytest.approx(2e-3)
    # a drift between two runs that both fail is still a drift (the baseline need not be passing)
    both_bad = baseline.compare(_results(close("r", 5.0, 2.0, rtol=1e-3, basis="independent")), _results(close("r", 3.0, 2.0, rtol=1e-3, basis="independent")))
    assert [r["check"] for r in both_bad["flagged"]] == ["r"]


def test_baseline_range_checks_flag_a_flip_only():
    base = _results(within("o", 4.0, 3.7, 4.3, basis="independent"))
    assert baseline.compare(_results(within("o", 4.25, 3.7, 4.3, basis="independent")), base)["flagged"] == []
    flip = baseline.compare(_results(within("o", 4.35, 3.7, 4.3, basis="independent")), base)["flagged"]
    assert [r["check"] for r in flip] == ["o"] and flip[0]["allowed"] is None


def test_baseline_missing_check_fails_the_run():
    from deafm_verify.report import failed

    base = _results(close("x", 1.0, 1.0, rtol=1e-6, basis="independent"), close("y", 1.0, 1.0, rtol=1e-6, basis="independent"))
    now = _results(close("x", 1.0, 1.0, rtol=1e-6, basis="independent"), close("y renamed", 1.0, 1.0, rtol=1e-6, basis="independent"))
    cmp = baseline.compare(now, base)
    assert cmp["missing"] == ["c/y"] and cmp["flagged"] == []
    ok_summary = {"n_failed": 0, "n_errors": 0}
    assert failed({"summary": ok_summary, "baseline": cmp})
    assert not failed({"summary": ok_summary, "baseline": baseline.compare(base, base)})
    # a case that did not run this time (--only) is not reported missing
    other = _results(close("z", 1.0, 1.0, rtol=1e-6, basis="independent"), case="d")
    assert baseline.compare(other, base)["missing"] == []


def test_worst_keeps_a_nan():
    # the builtin max(0.0, nan) is 0.0: a failed computation would pass an upper-bound check
    from deafm_verify.cases._common import worst

    assert worst(0.0, 3.0, 2.0) == 3.0
    assert math.isnan(worst(0.0, math.nan, 2.0))
    assert not at_most("bound", worst(0.0, math.nan), 1.0, basis="independent").passed


def test_baseline_of_schema_1_without_basis_is_read(tmp_path):
    # a results.json written before checks had a basis: compared by value, reclassifications listed
    old = _results(close("r", 2.0, 2.0, rtol=1e-3, basis="independent"))
    for k in old["cases"][0]["checks"]:
        del k["basis"]
    old["schema"] = "deafm-verify/1"
    f = tmp_path / "old.json"
    f.write_text(json.dumps(old))
    data = baseline.load_baseline(f)
    now = _results(close("r", 2.0 + 5e-3, 2.0, rtol=1e-3, basis="cross-model"))
    cmp = baseline.compare(now, data)
    assert [r["check"] for r in cmp["flagged"]] == ["r"] and cmp["flagged"][0]["basis"] == "cross-model"
    assert cmp["baseline_has_basis"] is False and cmp["basis_changed"] == []
    # a baseline that has a basis reports a reclassification (not a failure)
    new = _results(close("r", 2.0, 2.0, rtol=1e-3, basis="independent"))
    moved = baseline.compare(_results(close("r", 2.0, 2.0, rtol=1e-3, basis="consistency")), new)
    assert moved["basis_changed"] == ["c/r: independent -> consistency"] and moved["flagged"] == []
    old["schema"] = "something-else/7"
    f.write_text(json.dumps(old))
    with pytest.raises(ValueError, match="has schema 'something-else/7'; readable schemas"):
        baseline.load_baseline(f)


def test_long_cases_start_first():
    """run_cases submits by descending COST (list scheduling); the result order stays the given one."""
    from deafm_verify.registry import case_cost

    assert case_cost("periodic-solvers", True) > case_cost("sec5-coefficients", True) == 1.0
    assert case_cost("periodic-solvers", False) > case_cost("periodic-solvers", True)
