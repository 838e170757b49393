"""The verification report: ``results.json`` (machine-readable) and ``index.html`` (for a person).

``index.html`` is self-contained apart from the PNG figures written beside it by the cases; it
opens offline. At the top, the verdict with the checks counted by basis (independent, cross-model,
consistency: only the first two verify anything), any module that failed to import, and a
headline table (case, checks passed / total, checks per basis, time); then every
departure from the printed paper (docs/reference.md#errata, E1-E10, and docs/reference.md#weak-forms) with
what the cases' numbers say about it; then one section per case with its checks (each with its
basis), declared checks it did not produce, tables, text and figures. Both files are written atomically.
"""

from __future__ import annotations

import datetime as _dt
import html
import platform
import sys
from pathlib import Path

from deafm.io import atomic_write_text, dump_json

from .checks import BASES

__all__ = ["SCHEMA", "DEPARTURES", "BASIS_TEXT", "build_results", "write_report", "render_html", "summary",
           "headline", "failed"]

SCHEMA = "deafm-verify/2"  # 2: every check has a basis; summary counts per basis, missing/undeclared

#: What each basis of a check means, for the page.
BASIS_TEXT = {
    "independent": "the reference does not come from the code under test: a closed form, a printed value, "
                   "a separate implementation, a manufactured solution. The rule: the reference would not move "
                   "if any single function in src/ were wrong (a reference fed the code's own coefficients, force "
                   "law or modal stiffness is cross-model at best); such references are written in "
                   "verification/references.py from the paper's equations and the Params fields alone",
    "cross-model": "one model or solver against another (ROM vs FE, shooting vs multiple scales, BDF vs the "
                   "cubic model): an error both share goes unseen",
    "consistency": "a sanity property, a trend, a property of the code's own output: it can fail, but it "
                   "verifies no number",
}

#: The departures from the printed paper that the project makes (docs/reference.md#errata), in our words.
DEPARTURES = {
    "E1": "Eq. 4: the (1/2) a3 (w'')^2 energy lacks the area A; Eq. 7 has it (mu A ell^2). The code "
          "uses Eq. 7, i.e. eta2 = 2 A ell^2 / I of Eq. 18. A typographical slip: no number depends on it "
          "once Eq. 7 is used.",
    "E2": "Section 3 calls K_nc the quadratic and K_nq the cubic coefficient; Eq. 33 (which the code "
          "uses) defines K_nq as quadratic and K_nc as cubic. Naming only.",
    "E3": "Eq. 32-36 drop the constant terms Y3 A + Y4 A^3 (static van der Waals load) and A V Y11: the "
          "free vibration is expanded about W = 0, not about the static equilibrium. The code keeps the "
          "paper's form and reports the dropped terms.",
    "E4": "Eq. 46 prints (9 alpha_q omega0^2 - 10 alpha_q^2); Eq. 39 and the multiple-scales derivation "
          "require (9 alpha_c omega0^2 - 10 alpha_q^2). The corrected form is the default; the printed "
          "one is kept as an option.",
    "E5": "Eq. 46 damping: for W'' + C W' + ... first-order multiple scales gives (C/2)^2, the printed "
          "C^2 belongs to an equation written with 2C.",
    "E6": "Eq. 44-46 keep only F1 (proportional to the tiny tip force A); the parametric terms "
          "(F2 + F3) cos(Omega t) W are ignored by the resonance formula.",
    "E7": "Fig. 10 caption: 'Phi_ac = 100 Volt, Phi_ac = 20' means Phi_dc = 100 V, Phi_ac = 20 V. "
          "Typographical; the cases use Phi_dc = 100 V, Phi_ac = 20 V.",
    "E8": "Eq. 42 (time domain) keeps the full square V_DC (1 + V_AC cos Omega t)^2; Eq. 43 drops "
          "V_AC^2 only for the multiple-scales analysis. Time integrations here use the full square.",
    "E9": "Section 7 (Fig. 12): the reference is a classical Euler-Bernoulli cantilever, so the bending "
          "stiffness is E I (the ref42 preset sets mu = E/52), not 52 mu I with mu = E/3.",
    "E10": "Fig. 11's 'instability' is the tip reaching the sample, where the van der Waals law is "
           "singular; solvers stop at a stated contact distance and report a contact event.",
    "BC": "Free-end condition (Eq. 17/20): the paper prints only the tip force; Hamilton's principle also "
          "gives (beta1/3) w'(1)^3 - beta2 V w'(1). 'paper' keeps the printed condition (voltage acts as "
          "a follower load), 'variational' the derived one (conservative compressive load).",
}


def _versions() -> dict:
    import numpy
    import scipy

    from deafm import __version__ as pkg

    out = {"deafm": pkg, "python": sys.version.split()[0], "numpy": numpy.__version__,
           "scipy": scipy.__version__, "platform": platform.platform()}
    for name in ("skfem", "matplotlib"):
        try:
            out[name] = __import__(name).__version__
        except Exception:  # pragma: no cover
            out[name] = None
    return out


def _case_ok(c: dict) -> bool:
    return (c["status"] == "ok" and bool(c["n_checks"]) and c["n_passed"] == c["n_checks"]
            and not c.get("missing") and not c.get("undeclared"))


def summary(cases: list[dict], import_errors: dict | None = None) -> dict:
    """Counts over the cases: checks by basis (independent, cross-model, consistency), passed,
    failed, declared checks missing or produced undeclared, errors, modules that failed to import."""
    n_checks = sum(c["n_checks"] for c in cases)
    n_passed = sum(c["n_passed"] for c in cases)
    by_basis = {b: sum(k.get("basis") == b for c in cases for k in c["checks"]) for b in BASES}
    return {
        "n_cases": len(cases),
        "n_ok": sum(1 for c in cases if _case_ok(c)),
        "n_errors": sum(1 for c in cases if c["status"] == "error"),
        "n_skipped": sum(1 for c in cases if c["status"] == "skipped"),
        "n_checks": n_checks, "n_passed": n_passed, "n_failed": n_checks - n_passed,
        "n_by_basis": by_basis,
        "n_missing": sum(len(c.get("missing", [])) for c in cases),
        "n_undeclared": sum(len(c.get("undeclared", [])) for c in cases),
        "import_errors": dict(import_errors or {}),
        "elapsed": sum(c["elapsed"] for c in cases),
    }


def headline(s: dict) -> str:
    """'141 checks: 80 independent, 26 cross-model, 35 consistency; all passed' (or what failed)."""
    b = s["n_by_basis"]
    head = f"{s['n_checks']} checks: " + ", ".join(f"{b[k]} {k}" for k in BASES)
    bad = []
    if s["n_failed"]:
        bad.append(f"{s['n_failed']} failed")
    if s["n_missing"]:
        bad.append(f"{s['n_missing']} declared but not produced")
    if s["n_undeclared"]:
        bad.append(f"{s['n_undeclared']} produced but not declared")
    if s["n_errors"]:
        bad.append(f"{s['n_errors']} case(s) raised")
    if s["n_skipped"]:
        bad.append(f"{s['n_skipped']} case(s) skipped")
    if s["import_errors"]:
        bad.append(f"{len(s['import_errors'])} module(s) failed to import")
    return head + ("; " + ", ".join(bad) if bad else "; all passed")


def build_results(cases: list[dict], *, quick: bool, wall_time: float, jobs: int = 1,
                  baseline: dict | None = None, import_errors: dict | None = None) -> dict:
    """The results.json document."""
    from deafm import presets

    s = summary(cases, import_errors)
    s["wall_time"] = wall_time
    return {
        "schema": SCHEMA,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "versions": _versions(),
        "quick": bool(quick),
        "jobs": int(jobs),
        "parameters": {name: f().as_dict() for name, f in presets.PRESETS.items()},
        "summary": s,
        "departures": dict(DEPARTURES),
        "cases": cases,
        "baseline": baseline,
    }


def failed(results: dict) -> bool:
    """True when a check failed, a case raised or was skipped, a case did not produce a check it
    declares (or produced one it does not declare), a module of deafm_* failed to import, or the
    baseline comparison flagged a drift or a check that disappeared from a case."""
    s = results["summary"]
    b = results.get("baseline") or {}
    drift = bool(b.get("flagged") or b.get("missing"))
    incomplete = bool(s.get("n_missing") or s.get("n_undeclared") or s.get("n_skipped") or s.get("import_errors"))
    return s["n_failed"] > 0 or s["n_errors"] > 0 or incomplete or drift


# ------------------------------------------------------------------------------------------ HTML
_CSS = """
body{font-family:sans-serif;max-width:72em;margin:1em auto;padding:0 1em;line-height:1.4}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;padding:.2em .5em;
text-align:left;vertical-align:top;font-size:90%}th{background:#eee}.pass{color:#070}
.fail{color:#b00;font-weight:bold}.skip{color:#a60}img{max-width:100%;border:1px solid #ddd}
pre{background:#f6f6f6;padding:.5em;overflow:auto;font-size:85%}code{font-size:95%}
"""


def _e(x) -> str:
    return html.escape(str(x))


def _fmt(x) -> str:
    if isinstance(x, bool) or x is None:
        return str(x)
    if isinstance(x, float):
        return f"{x:.6g}"
    if isinstance(x, list):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    return str(x)


def _status_cell(c: dict) -> str:
    if c["status"] == "error":
        return '<span class="fail">ERROR</span>'
    if c["status"] == "skipped":
        return '<span class="skip">skipped</span>'
    cls = "pass" if _case_ok(c) else "fail"
    extra = "".join(f", {len(c.get(k, []))} {w}" for k, w in (("missing", "missing"), ("undeclared", "undeclared"))
                    if c.get(k))
    return f'<span class="{cls}">{c["n_passed"]}/{c["n_checks"]}{extra}</span>'


def _basis_cell(c: dict) -> str:
    n = {b: sum(k.get("basis") == b for k in c["checks"]) for b in BASES}
    return " / ".join(str(n[b]) for b in BASES)


def _baseline_html(b: dict) -> list[str]:
    """The baseline-comparison section."""
    out = []
    out.append(f"<h2>Baseline comparison</h2><p>{b['compared']} checks compared with "
               f"{_e(b.get('file', ''))}; {len(b['flagged'])} drifts beyond tolerance; "
               f"{len(b.get('missing', []))} checks of the baseline missing from this run.</p>")
    if not b.get("baseline_has_basis", True):
        out.append("<p>The baseline predates the check bases (schema deafm-verify/1): values compared only.</p>")
    if b.get("basis_changed"):
        out.append("<p>Reclassified since the baseline: " + ", ".join(_e(m) for m in b["basis_changed"]) + "</p>")
    if b.get("missing"):
        out.append("<p class='fail'>Missing (renamed or dropped): " + ", ".join(_e(m) for m in b["missing"]) + "</p>")
    if b["flagged"]:
        out.append("<table><tr><th>case</th><th>check</th><th>value</th><th>baseline</th><th>drift</th>"
                   "<th>allowed</th></tr>")
        for r in b["flagged"]:
            out.append(f"<tr><td>{_e(r['case'])}</td><td>{_e(r['check'])}</td><td>{_fmt(r['value'])}</td>"
                       f"<td>{_fmt(r['baseline'])}</td><td>{_fmt(r['drift'])}</td><td>{_fmt(r['allowed'])}</td></tr>")
        out.append("</table>")
    return out


def _case_html(c: dict) -> list[str]:
    """One case: status, error, missing checks, text, checks with their basis, tables, figures."""
    out = []
    out.append(f"<h2 id='{_e(c['id'])}'>{_e(c['id'])}: {_e(c['title'])}</h2>")
    out.append(f"<p>Status: {_status_cell(c)}; {c['elapsed']:.2f} s"
               + (", quick variant" if c["quick"] else "") + ".</p>")
    if c["error"]:
        out.append(f"<pre>{_e(c['error'])}</pre>")
    for key, what in (("missing", "Declared but not produced (the case skipped part of itself)"),
                      ("undeclared", "Produced but not declared in the case's CHECKS")):
        if c.get(key):
            out.append(f"<p class='fail'>{what}: " + ", ".join(_e(n) for n in c[key]) + "</p>")
    for para in c["text"]:
        out.append(f"<p>{_e(para)}</p>")
    if c["checks"]:
        out.append("<table><tr><th>check</th><th>value</th><th>reference</th><th>kind / tol</th>"
                   "<th>error</th><th>units</th><th>result</th><th>basis</th><th>reference from</th><th>why this tolerance</th></tr>")
        for k in c["checks"]:
            res = "<span class='pass'>pass</span>" if k["passed"] else "<span class='fail'>FAIL</span>"
            tol = k["kind"] + (f" {k['tolerance']:.2g}" if k["kind"] in ("rel", "abs") else "")
            out.append(f"<tr><td>{_e(k['name'])}</td><td>{_fmt(k['value'])}</td><td>{_fmt(k['reference'])}</td>"
                       f"<td>{_e(tol)}</td><td>{_fmt(k['error'])}</td><td>{_e(k['units'])}</td><td>{res}</td>"
                       f"<td>{_e(k.get('basis'))}</td><td>{_e(k['source'])}</td><td>{_e(k['note'])}</td></tr>")
        out.append("</table>")
    for t in c["tables"]:
        cols = t.get("columns", [])
        out.append(f"<p><b>{_e(t.get('title', ''))}</b></p><table><tr>"
                   + "".join(f"<th>{_e(h)}</th>" for h in cols) + "</tr>")
        for row in t.get("rows", []):
            out.append("<tr>" + "".join(f"<td>{_e(_fmt(x))}</td>" for x in row) + "</tr>")
        out.append("</table>")
    if c["timings"]:
        out.append("<p>Timings: " + ", ".join(f"{_e(k)} {t:.3f} s" for k, t in c["timings"].items()) + "</p>")
    for f in c["figures"]:
        out.append(f"<p><img src='{_e(f)}' alt='{_e(f)}'></p>")
    return out


def render_html(results: dict) -> str:
    s, cases = results["summary"], results["cases"]
    v = results["versions"]
    out = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>deafm verification report</title>"
           f"<style>{_CSS}</style></head><body>",
           "<h1>deafm verification report</h1>",
           f"<p>deafm {_e(v['deafm'])}, Python {_e(v['python'])}, numpy {_e(v['numpy'])}, scipy "
           f"{_e(v['scipy'])}, scikit-fem {_e(v.get('skfem'))}; {_e(v['platform'])}. Created "
           f"{_e(results['created'])}. Variant: {'quick' if results['quick'] else 'full'}, jobs = "
           f"{results['jobs']}, wall time {s['wall_time']:.1f} s.</p>"]
    verdict = "FAILED" if failed(results) else "PASSED"
    cls = "fail" if verdict == "FAILED" else "pass"
    b = results.get("baseline") or {}
    drift = (f"; against the baseline {len(b.get('flagged', []))} drifts beyond tolerance and "
             f"{len(b.get('missing', []))} missing checks") if b else ""
    out.append(f"<p class='{cls}'>{verdict}: {_e(headline(s))}, in {s['n_cases']} cases{drift}.</p>")
    out.append("<p>Only the independent and cross-model checks verify anything. What the classes mean:</p><ul>"
               + "".join(f"<li><b>{_e(b)}</b>: {_e(t)}.</li>" for b, t in BASIS_TEXT.items()) + "</ul>")
    if s.get("import_errors"):
        out.append("<p class='fail'>Modules that failed to import (the run fails): "
                   + "; ".join(f"{_e(m)}: {_e(e)}" for m, e in s["import_errors"].items()) + "</p>")
    out.append("<h2>Headline</h2><table><tr><th>case</th><th>title</th><th>checks passed</th>"
               "<th>independent / cross-model / consistency</th><th>time (s)</th></tr>")
    for c in cases:
        out.append(f"<tr><td><a href='#{_e(c['id'])}'>{_e(c['id'])}</a></td><td>{_e(c['title'])}</td>"
                   f"<td>{_status_cell(c)}</td><td>{_basis_cell(c)}</td><td>{c['elapsed']:.2f}</td></tr>")
    out.append("</table>")
    # departures
    out.append("<h2>Departures from the printed paper</h2><p>Each entry: what the paper prints and what "
               "the code does (docs/reference.md#errata), then what the numbers of this run say about it.</p><table>"
               "<tr><th>id</th><th>departure</th><th>what the numbers say</th></tr>")
    for key, text in results["departures"].items():
        said = [f"<b>{_e(c['id'])}</b>: {_e(c['departures'][key])}" for c in cases if key in c["departures"]]
        said_html = "<br>".join(said) or "(no case in this run computes a number for it)"
        out.append(f"<tr><td>{_e(key)}</td><td>{_e(text)}</td><td>{said_html}</td></tr>")
    out.append("</table>")
    if results.get("baseline"):
        out += _baseline_html(results["baseline"])
    for c in cases:
        out += _case_html(c)
    out.append("</body></html>")
    return "\n".join(out)


def write_report(results: dict, out_dir) -> tuple[Path, Path]:
    """Write ``results.json`` and ``index.html`` into ``out_dir`` (atomically); return their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    js = out_dir / "results.json"
    dump_json(results, js)
    page = atomic_write_text(out_dir / "index.html", render_html(results))
    return js, page
