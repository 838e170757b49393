"""``deafm verify`` on the sweep executors (issue 10): the report is the same, but for its timing
fields, whatever the executor (this process, local worker processes, a Dask LocalCluster) and the
job count -- results.json, the figures byte for byte, index.html -- and long cases start first."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from deafm.cli import main

CASES = ["sec5-coefficients", "linear-frequencies", "convergence-modes", "fig03"]  # cheap, 3 with figures


def _timing_free(data: dict) -> dict:
    """results.json without the fields that say when and how long (and with how many jobs)."""
    d = json.loads(json.dumps(data))
    for k in ("created", "jobs"):
        d.pop(k)
    for k in ("wall_time", "elapsed"):
        d["summary"].pop(k)
    for c in d["cases"]:
        c.pop("elapsed")
        c.pop("timings")
    return d


def _html_without_timings(folder: Path, data: dict) -> str:
    """index.html with exactly the strings that render the timing fields taken out (each built
    from this run's own values, so nothing else on the page is touched)."""
    html = (folder / "index.html").read_text()
    s = data["summary"]
    cuts = [f"Created {data['created']}.", f"jobs = {data['jobs']}, wall time {s['wall_time']:.1f} s."]
    for c in data["cases"]:
        cuts += [f"; {c['elapsed']:.2f} s", f"<td>{c['elapsed']:.2f}</td></tr>"]
        if c["timings"]:
            cuts.append("<p>Timings: " + ", ".join(f"{k} {t:.3f} s" for k, t in c["timings"].items()) + "</p>")
    for cut in cuts:
        assert cut in html, cut  # the page renders what results.json says
        html = html.replace(cut, "", 1)  # once: two cases may show the same elapsed time
    return html


def _report(folder: Path):
    data = json.loads((folder / "results.json").read_text())
    figures = {p.name: p.read_bytes() for p in sorted(folder.glob("*.png"))}
    return _timing_free(data), figures, _html_without_timings(folder, data), data


def _serial(out: Path):
    """The same cases in this process, one after the other (no worker anywhere)."""
    from deafm_verify.registry import run_cases
    from deafm_verify.report import build_results, write_report

    out.mkdir()
    cases = run_cases(CASES, out, quick=True, isolate=False, progress=lambda *a: None)
    write_report(build_results(cases, quick=True, wall_time=1.0, jobs=1, import_errors={}), out)


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    root = tmp_path_factory.mktemp("verify-executors")
    runs = {"jobs3": ["--jobs", "3"]}
    try:
        import distributed  # noqa: F401

        runs["dask2"] = ["--dask", "local", "--jobs", "2"]
    except ModuleNotFoundError:
        pass
    out = {}
    for name, opts in runs.items():
        folder = root / name
        assert main(["verify", "--quick", "--only", *CASES, "--out", str(folder), *opts]) == 0, name
        out[name] = _report(folder)
    _serial(root / "serial")
    out["serial"] = _report(root / "serial")
    return out


def test_the_report_does_not_depend_on_the_executor_or_the_job_count(reports):
    ref, ref_png, ref_html, ref_data = reports["serial"]
    assert [c["id"] for c in ref["cases"]] == CASES and len(ref_png) == 3
    assert all(c["status"] == "ok" and c["checks"] for c in ref["cases"])
    assert sorted(ref_png) == sorted(f for c in ref["cases"] for f in c["figures"])
    assert all(b[:8] == b"\x89PNG\r\n\x1a\n" for b in ref_png.values())
    for name, (data, png, html, raw) in reports.items():
        assert data == ref, name  # every value, check, table and text: JSON floats are exact
        assert png == ref_png, name  # the figures byte for byte
        assert html == ref_html, name
        assert raw["jobs"] == (3 if name == "jobs3" else 2 if name == "dask2" else 1)
    # the timing fields are there (and are what was taken out), not zeros
    assert all(c["elapsed"] > 0 for c in ref_data["cases"]) and ref_data["summary"]["wall_time"] > 0


def test_longest_cases_are_started_first_on_the_executor():
    """run_cases hands the executor the cases by descending COST; the results come back in the
    order asked for, whatever the order they finished in."""
    from deafm.sweeps.executors import SerialExecutor
    from deafm_verify import registry

    class Recording(SerialExecutor):
        def imap(self, fn, jobs):
            jobs = list(jobs)
            self.started = [a[0] for a in jobs]
            for k in reversed(range(len(jobs))):  # finish in the reverse order
                yield k, fn(*jobs[k])

    ids = ["sec5-coefficients", "stability-chart", "linear-frequencies", "periodic-solvers"]
    rec = Recording()
    orig = registry.case_task
    try:
        registry.case_task = lambda cid, quick, strict: ({"id": cid, "status": "ok"}, {})
        res = registry.run_cases(ids, "unused", quick=True, executor=rec, progress=lambda *a: None)
    finally:
        registry.case_task = orig
    costs = [registry.case_cost(c, True) for c in rec.started]
    assert rec.started[:2] == ["periodic-solvers", "stability-chart"] and costs == sorted(costs, reverse=True)
    assert [r["id"] for r in res] == ids


def test_bad_executor_options_are_refused(tmp_path, capsys):
    assert main(["verify", "--only", "sec5-coefficients", "--dask", "remote", "--out", str(tmp_path / "r")]) == 2
    assert "--dask takes 'local'" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
