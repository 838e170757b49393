"""README's generated blocks are the rendering of the stored measurements in docs/numbers/.

That the stored verification summaries still describe the code is checked against fresh runs in
tests/verification/test_verify_quick.py (quick variant, default run) and
tests/verification/test_verify_full_numbers.py (full variant, ``--runslow``).
"""

import copy
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tool():
    spec = importlib.util.spec_from_file_location("readme_numbers", ROOT / "tools" / "readme_numbers.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


rn = _tool()


@pytest.fixture(scope="module")
def numbers():
    return rn.load()


def test_readme_is_the_rendering_of_the_stored_numbers(numbers):
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert rn.render(text, numbers) == text, "README is stale: run `python tools/readme_numbers.py render`"


def test_stored_summaries_are_consistent(numbers):
    from deafm_verify.checks import Check

    for variant in ("full", "quick"):
        run = numbers[variant]
        assert run["quick"] is (variant == "quick")
        s = run["summary"]
        checks = [k for c in run["cases"] for k in c["checks"]]
        assert s["n_checks"] == len(checks) and s["n_cases"] == len(run["cases"])
        assert s["n_passed"] == sum(k["passed"] for k in checks)
        for k in checks:  # the stored verdicts follow from the stored numbers
            again = Check(k["name"], k["value"], k["reference"], k["kind"], k["tolerance"], basis=k["basis"])
            assert again.passed == k["passed"], k["name"]
    assert numbers["bench"]["benchmarks"] and numbers["bench"]["machine"]["cpu"]


def test_blocks_follow_the_numbers(numbers):
    """A changed measurement changes the README text, and a missing block is an error."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    n = copy.deepcopy(numbers)
    n["full"]["summary"]["n_checks"] += 1
    for c in n["full"]["cases"]:
        if c["id"] == "linear-frequencies":
            for k in c["checks"]:
                if k["name"] == "FE critical voltage (paper)":
                    k["value"] += 10.0
    n["bench"]["benchmarks"]["test_bench_coefficients[1]"]["median"] *= 3
    new = rn.render(text, n)
    for old in ("consistency; all passing", f"**flutter** at {rn.value(numbers['full'], 'linear-frequencies', 'FE critical voltage (paper)'):.1f} V"):
        assert old in text
    assert f"{numbers['full']['summary']['n_checks'] + 1} checks --" in new
    assert new != text and new.count("\n") == text.count("\n")
    with pytest.raises(ValueError, match="lacks the generated blocks"):
        rn.render(text.replace("<!-- generated:performance -->", ""), numbers)
    with pytest.raises(KeyError, match="no check"):
        rn.value(numbers["full"], "fig02", "no such check")


def test_summaries_reject_other_files():
    with pytest.raises(ValueError, match="schema"):
        rn.summarise_verify({"schema": "other"})
    with pytest.raises(ValueError, match="pytest-benchmark"):
        rn.summarise_bench({"x": 1})
