"""The curated mutant set of tools/mutants and its runner tools/mutate.py (issue 18).

Fast: every mutant file parses, names its target and class, and its anchor occurs exactly once in
its target on the current tree (a mutant that no longer applies is refused by the runner, so this
keeps the set in step with the code); the runner refuses a missing or repeated anchor before it runs
anything. Slow (--runslow): the runner end to end on two mutants, baseline included.
"""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TOOL = ROOT / "tools" / "mutate.py"


def _tool():
    spec = importlib.util.spec_from_file_location("deafm_mutate_tool", TOOL)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


mutate = _tool()
MUTANTS = mutate.load_mutants()


def test_there_are_at_least_30_mutants_with_unique_ids():
    ids = [m.id for m in MUTANTS]
    assert len(ids) >= 30, f"only {len(ids)} mutants"
    assert len(set(ids)) == len(ids)


@pytest.mark.parametrize("m", MUTANTS, ids=lambda m: m.id)
def test_mutant_is_well_formed_and_applies_once(m):
    assert m.path.stem == m.id, f"{m.path.name}: file name and id {m.id!r} differ"
    assert m.klass in mutate.CLASSES, m.klass
    assert m.target.startswith("src/") and (ROOT / m.target).is_file(), m.target
    text = (ROOT / m.target).read_text()
    assert text.count(m.anchor) == 1, f"anchor occurs {text.count(m.anchor)} times in {m.target}"
    assert m.anchor != m.replacement
    assert len(m.effect) > 20, "state the physical effect in a sentence"
    for sel in m.unit_tests:  # the unit tests recorded as catching it exist
        assert (ROOT / sel.split("::")[0]).is_file(), sel


def test_every_required_class_is_represented():
    have = {m.klass for m in MUTANTS}
    assert set(mutate.CLASSES) <= have, f"missing classes: {set(mutate.CLASSES) - have}"


def test_every_eq28_term_has_a_mutant():
    """Each Y_k of Eq. 28 (coefficients.py) is mutated at least once."""
    coeff = [m for m in MUTANTS if m.target == "src/deafm_rom/coefficients.py"]
    for k in range(1, 12):
        assert any(re.match(rf"\s*Y{k}\s*=", m.anchor) for m in coeff), f"no mutant of Y{k}"


def _write(tmp_path, name, **fields):
    body = "\n".join(f"{k} = {json.dumps(v)}" for k, v in fields.items())
    (tmp_path / f"{name}.toml").write_text(body + "\n")


def _run(*args, timeout=60):
    return subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


@pytest.mark.parametrize("anchor,count", [("this string is not in the file", 0), ("import", None)])
def test_runner_refuses_a_missing_or_repeated_anchor(tmp_path, anchor, count):
    _write(tmp_path, "bad", id="bad", target="src/deafm/model.py", anchor=anchor,
           replacement="x", effect="a mutant whose anchor is not unique", **{"class": "law"})
    r = _run("--mutants", str(tmp_path))
    assert r.returncode == 2
    assert "mutant bad: anchor occurs" in r.stderr and "must be exactly once" in r.stderr
    if count == 0:
        assert "occurs 0 times" in r.stderr


def test_runner_refuses_a_repeated_id(tmp_path):
    for name in ("a", "b"):
        _write(tmp_path, name, id="same", target="src/deafm/model.py", anchor="def lift_f(",
               replacement="def lift_g(", effect="a duplicate id, refused", **{"class": "law"})
    r = _run("--mutants", str(tmp_path), "--list")
    assert r.returncode == 2 and "mutant id 'same' is used by" in r.stderr


def test_classify_takes_the_strongest_basis():
    def res(*checks, status="ok", missing=()):
        return {"cases": [{"id": "c", "status": status, "missing": list(missing),
                           "checks": [{"name": n, "basis": b, "passed": p} for n, b, p in checks]}],
                "summary": {"import_errors": {}}}

    assert mutate.classify(res(("a", "consistency", False), ("b", "cross-model", False)))[0] == "cross-model"
    assert mutate.classify(res(("a", "consistency", False), ("b", "independent", False)))[0] == "independent"
    assert mutate.classify(res(("a", "consistency", False)))[0] == "consistency"
    assert mutate.classify(res(("a", "independent", True), status="error"))[0] == "crash"
    assert mutate.classify(res(("a", "independent", True), missing=["x"]))[0] == "crash"
    assert mutate.classify(res(("a", "independent", True)))[0] == "missed"
    assert mutate.classify(None)[0] == "crash"


@pytest.mark.slow
def test_runner_end_to_end(tmp_path):
    """Baseline, then two mutants: one every Y2 check sees, one the quick run is known to miss
    (the sign of E_ts: no quick check reads it, mutation-baseline)."""
    out = tmp_path / "m.json"
    r = _run("--only", "rom-Y2-paper-phi3", "obs-ets-sign", "--jobs", "2", "--json", str(out), timeout=1800)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "imports from the copy confirmed" in r.stderr
    d = json.loads(out.read_text())
    assert d["baseline"]["verdict"] == "missed" and d["baseline"]["rc"] == 0
    v = {m["id"]: m for m in d["mutants"]}
    assert v["rom-Y2-paper-phi3"]["verdict"] == "independent"
    assert any(f["basis"] == "independent" for f in v["rom-Y2-paper-phi3"]["failed"])
    assert v["obs-ets-sign"]["verdict"] in mutate.VERDICTS
    assert "mutation score:" in r.stdout
