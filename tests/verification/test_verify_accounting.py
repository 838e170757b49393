"""Honest accounting: every check has a basis, every case produces the checks it declares, and a
broken import in deafm_* fails `deafm verify` instead of quietly dropping checks."""

import json
import os
import sys
import textwrap
import types

import pytest

from deafm_verify import registry
from deafm_verify.checks import BASES, CaseResult, Check, close, holds
from deafm_verify.report import build_results, failed, headline, render_html

SHIM = textwrap.dedent('''
    """Test shim: make one module of deafm_fe fail to import, as a broken module would."""
    import importlib.abc
    import os
    import sys

    _BROKEN = os.environ["DEAFM_TEST_BROKEN_MODULE"]


    class _Broken(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name == _BROKEN:
                raise ImportError(f"{name} deliberately broken by the test shim")
            return None


    sys.meta_path.insert(0, _Broken())
''')


def _env_with_broken(tmp_path, module):
    shim = tmp_path / "shim"
    shim.mkdir()
    (shim / "sitecustomize.py").write_text(SHIM)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(shim)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env["DEAFM_TEST_BROKEN_MODULE"] = module
    return env


def test_broken_lazy_fe_import_fails_verify(tmp_path, run_in_session):
    # deafm_fe.transient is imported only when the FE simulates: the old Context.optional turned
    # exactly this into a note ("FE comparison omitted") and the case stayed green
    out = tmp_path / "out"
    env = _env_with_broken(tmp_path, "deafm_fe.transient")
    cmd = [sys.executable, "-c", "import sys; from deafm.cli import main; sys.exit(main())",
           "verify", "--quick", "--only", "fig04", "--jobs", "1", "--out", str(out)]
    proc = run_in_session(cmd, env=env, timeout=300)
    assert proc.returncode == 1, proc.stderr[-2000:]
    data = json.loads((out / "results.json").read_text())
    s = data["summary"]
    assert "deafm_fe.transient" in s["import_errors"]
    assert "deliberately broken" in s["import_errors"]["deafm_fe.transient"]
    case = data["cases"][0]
    assert case["status"] == "error" and "deliberately broken" in case["error"]
    assert failed(data)
    assert "FAILED" in proc.stderr and "import of deafm_fe.transient failed" in proc.stderr
    page = (out / "index.html").read_text()
    assert "FAILED" in page and "failed to import" in page


def test_broken_fe_beam_import_fails_verify(tmp_path, run_in_session):
    # deafm_fe.beam is imported by deafm_fe itself: the dispatcher refuses to start (non-zero), and
    # the verify command reached directly reports the import failure and the case error
    env = _env_with_broken(tmp_path, "deafm_fe.beam")
    direct = ("import argparse, sys\nfrom deafm_verify import cli\np = argparse.ArgumentParser()\n"
              "cli.register(p.add_subparsers())\nsys.exit(cli.main(p.parse_args(sys.argv[1:])))")
    out = tmp_path / "out"
    proc = run_in_session([sys.executable, "-c", direct, "verify", "--quick", "--only", "fig12", "--jobs", "1",
                           "--out", str(out)], env=env, timeout=300)
    assert proc.returncode == 1, proc.stderr[-2000:]
    data = json.loads((out / "results.json").read_text())
    # the package itself fails (its __init__ imports beam); the message names the broken module
    assert "deafm_fe.beam deliberately broken" in data["summary"]["import_errors"]["deafm_fe"]
    assert data["cases"][0]["status"] == "error"
    full = run_in_session([sys.executable, "-c", "import sys; from deafm.cli import main; sys.exit(main())",
                           "verify", "--list"], env=env, timeout=120)
    assert full.returncode != 0 and "deliberately broken" in full.stderr


def test_import_failures_clean_here():
    assert registry.import_failures() == {}


def test_basis_is_required_and_validated():
    with pytest.raises(TypeError):
        close("x", 1.0, 1.0, rtol=1e-6)  # basis is a required keyword
    with pytest.raises(ValueError, match="basis must be one of"):
        Check("x", 1.0, 1.0, basis="trust-me")
    with pytest.raises(ValueError, match="basis must be one of"):
        Check("x", 1.0, 1.0)
    assert close("x", 1.0, 1.0, rtol=1e-6, basis="cross-model").as_dict()["basis"] == "cross-model"


def _case(mod_checks, produced, quick=False):
    mod = types.SimpleNamespace(ID="t", CHECKS=mod_checks)
    res = CaseResult(id="t", checks=[holds(n, True, basis="consistency", source="s", note="n") for n in produced])
    registry._account(res, mod, quick)
    return res


def test_missing_and_undeclared_checks_fail_the_case():
    ok = _case(("a", "b"), ["a", "b"])
    assert ok.ok and ok.missing == [] and ok.undeclared == []
    skipped_part = _case(("a", "b"), ["a"])
    assert skipped_part.missing == ["b"] and not skipped_part.ok
    extra = _case(lambda quick: ("a",) if quick else ("a", "b"), ["a", "b"], quick=True)
    assert extra.undeclared == ["b"] and not extra.ok
    for res, bad in ((ok, False), (skipped_part, True), (extra, True)):
        results = build_results([res.as_dict()], quick=True, wall_time=0.1)
        assert failed(results) is bad
    page = render_html(build_results([skipped_part.as_dict()], quick=True, wall_time=0.1))
    assert "Declared but not produced" in page and "FAILED" in page
    with pytest.raises(ValueError, match="declares no CHECKS"):
        registry.expected_checks(types.SimpleNamespace(ID="t"), False)


def test_every_case_declares_unique_checks():
    for cid in registry.case_ids():
        mod = registry.load_case(cid)
        for quick in (True, False):
            names = registry.expected_checks(mod, quick)
            assert names, (cid, quick)


def test_headline_counts_each_basis():
    checks = [close("i", 1.0, 1.0, rtol=1e-9, basis="independent"), close("c", 1.0, 1.0, rtol=1e-9, basis="cross-model"),
              holds("s1", True, basis="consistency"), holds("s2", False, basis="consistency")]
    res = build_results([CaseResult(id="a", checks=checks).as_dict()], quick=True, wall_time=0.1)
    s = res["summary"]
    assert s["n_by_basis"] == {"independent": 1, "cross-model": 1, "consistency": 2}
    assert headline(s) == "4 checks: 1 independent, 1 cross-model, 2 consistency; 1 failed"
    assert "Only the independent and cross-model checks verify anything" in render_html(res)
    s2 = build_results([CaseResult(id="a", checks=checks[:3]).as_dict()], quick=True, wall_time=0.1)["summary"]
    assert headline(s2) == "3 checks: 1 independent, 1 cross-model, 1 consistency; all passed"
    assert set(BASES) == set(s["n_by_basis"])
