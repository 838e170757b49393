"""Wall time of ``deafm verify --quick`` (``pytest tests/benchmarks --benchmark-only -k verify``).

The budget (30 s on this project's 2-core machine, idle) was once asserted in the default suite; a
default run's verdict must not depend on the machine's speed or load (188 s at a load of 12), so
the budget lives here, beside the other timings. One round: the run itself is the measurement
(its cases already run in parallel on 2 jobs), and ``extra_info`` says where the time went.
"""

import json

import pytest

from deafm.cli import main

BUDGET_S = 30.0  # issue 18: the quick variant on 2 idle cores


def test_quick_verify_budget(benchmark, tmp_path, monkeypatch):
    monkeypatch.setenv("DEAFM_VERIFY_STRICT_FP", "1")
    out = tmp_path / "verify"

    def run():
        return main(["verify", "--quick", "--out", str(out), "--jobs", "2"])

    code = benchmark.pedantic(run, rounds=1, iterations=1)
    assert code == 0
    data = json.loads((out / "results.json").read_text())
    slow = sorted(data["cases"], key=lambda c: -c["elapsed"])[:5]
    benchmark.extra_info.update(
        wall_time_s=data["summary"]["wall_time"],
        case_time_s=sum(c["elapsed"] for c in data["cases"]),
        slowest={c["id"]: round(c["elapsed"], 2) for c in slow})
    where = "; ".join(f"{c['id']} {c['elapsed']:.1f} s " + str({k: round(v, 2) for k, v in c["timings"].items()})
                      for c in slow)
    assert data["summary"]["wall_time"] < BUDGET_S, (
        f"quick verify took {data['summary']['wall_time']:.1f} s on {data['jobs']} jobs; slowest: {where}")
