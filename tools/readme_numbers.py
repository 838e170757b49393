"""README numbers from stored measurements (no number in README's generated blocks is typed by hand).

README.md has blocks between ``<!-- generated:NAME -->`` and ``<!-- /generated:NAME -->``. Their
text is rendered from three committed files in ``docs/numbers/``:

* ``verify-full.json``  -- a trimmed ``results.json`` of a full ``deafm verify`` run,
* ``verify-quick.json`` -- the same for ``deafm verify --quick`` (what the default test suite reruns),
* ``benchmarks.json``   -- the medians of a ``pytest tests/benchmarks --benchmark-only`` run,

each with the date and the machine it was measured on. Commands::

    python tools/readme_numbers.py refresh [--no-bench]   # run everything, store, rewrite README
    python tools/readme_numbers.py collect --full R.json [--quick R.json] [--bench B.json]
    python tools/readme_numbers.py render [--check]       # README from the stored files

``tests/test_readme_numbers.py`` checks README == render(stored files); the verification tests
check that the stored summaries still match fresh runs (counts exactly, values to each check's
tolerance).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
NUMBERS = ROOT / "docs" / "numbers"
FILES = {"full": "verify-full.json", "quick": "verify-quick.json", "bench": "benchmarks.json"}
BLOCK = re.compile(r"(<!-- generated:(?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- /generated:(?P=name) -->)", re.S)
CHECK_KEYS = ("name", "value", "reference", "kind", "tolerance", "units", "passed", "basis")


# ---------------------------------------------------------------- collecting real runs

def machine() -> dict:
    """The machine a measurement is made on: CPU model, logical CPUs, OS, Python."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu or platform.machine(), "n_cpus": os.cpu_count() or 1,
            "system": f"{platform.system()} {platform.release()}", "python": platform.python_version()}


def summarise_verify(results: dict) -> dict:
    """The part of a results.json the README and the staleness tests use (checks and tables)."""
    if results.get("schema") != "deafm-verify/2":
        raise ValueError(f"results: expected a deafm verify results.json (schema 'deafm-verify/2'), "
                         f"got schema {results.get('schema')!r}")
    cases = [{"id": c["id"], "status": c["status"], "elapsed": c["elapsed"], "tables": c["tables"],
              "checks": [{k: ck[k] for k in CHECK_KEYS} for ck in c["checks"]]} for c in results["cases"]]
    return {"schema": results["schema"], "created": results["created"], "quick": results["quick"],
            "jobs": results["jobs"], "versions": results["versions"], "machine": machine(),
            "summary": results["summary"], "cases": cases}


def summarise_bench(data: dict) -> dict:
    """Median, minimum and rounds of each benchmark of a pytest-benchmark JSON file."""
    if "benchmarks" not in data or "machine_info" not in data:
        raise ValueError("bench: expected a pytest-benchmark JSON file (keys 'benchmarks', 'machine_info')")
    mi = data["machine_info"]
    cpu = mi.get("cpu", {})
    return {"datetime": data["datetime"],
            "machine": {"cpu": cpu.get("brand_raw", mi.get("processor", "")), "n_cpus": cpu.get("count"),
                        "system": f"{mi.get('system', '')} {mi.get('release', '')}",
                        "python": mi.get("python_version", "")},
            "benchmarks": {b["name"]: {"median": b["stats"]["median"], "min": b["stats"]["min"],
                                       "rounds": b["stats"]["rounds"], "extra_info": b["extra_info"]}
                           for b in data["benchmarks"]}}


def _write_json(path: Path, obj) -> None:
    sys.path.insert(0, str(ROOT / "src"))
    from deafm.io import atomic_write_text

    atomic_write_text(path, json.dumps(obj, indent=1, sort_keys=True) + "\n")


def collect(full=None, quick=None, bench=None, out: Path = NUMBERS) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for key, src, fn in (("full", full, summarise_verify), ("quick", quick, summarise_verify),
                         ("bench", bench, summarise_bench)):
        if src is not None:
            s = fn(json.loads(Path(src).read_text(encoding="utf-8")))
            if key in ("full", "quick") and s["quick"] != (key == "quick"):
                raise ValueError(f"--{key}: {src} is a {'quick' if s['quick'] else 'full'} run")
            _write_json(out / FILES[key], s)


def load(folder: Path = NUMBERS) -> dict:
    return {k: json.loads((folder / f).read_text(encoding="utf-8")) for k, f in FILES.items()}


# ---------------------------------------------------------------- accessors

def check(run: dict, case: str, name: str) -> dict:
    for c in run["cases"]:
        if c["id"] == case:
            for k in c["checks"]:
                if k["name"] == name:
                    return k
            raise KeyError(f"case {case!r} has no check {name!r}: rerun `tools/readme_numbers.py refresh` "
                           f"and update the README renderer if the check was renamed")
    raise KeyError(f"no case {case!r} in the stored run")


def value(run, case, name) -> float:
    return check(run, case, name)["value"]


def table(run: dict, case: str, title: str) -> list:
    for c in run["cases"]:
        if c["id"] == case:
            for t in c["tables"]:
                if t["title"] == title:
                    return [dict(zip(t["columns"], r)) for r in t["rows"]]
    raise KeyError(f"case {case!r} has no table {title!r}")


def _date(iso: str) -> str:
    return _dt.datetime.fromisoformat(iso).strftime("%Y-%m-%d")


def _where(m: dict) -> str:
    return f"{m['cpu']}, {m['n_cpus']} CPUs, {m['system']}, Python {m['python']}"


def _e(x: float, digits: int = 1) -> str:
    """Scientific notation without exponent padding: 8.6e-6, -1.349e8."""
    s = f"{x:.{digits}e}"
    return re.sub(r"e([+-])0*(\d)", lambda m: "e" + ("-" if m.group(1) == "-" else "") + m.group(2), s)


def _span(lo: str, hi: str) -> str:
    return lo if lo == hi else f"{lo} to {hi}"


def _t(seconds: float) -> str:
    """A time in the unit that reads best."""
    if seconds < 1e-3:
        return f"{seconds * 1e6:.3g} us"
    if seconds < 1.0:
        return f"{seconds * 1e3:.3g} ms"
    return f"{seconds:.3g} s"


# ---------------------------------------------------------------- blocks

def render_verdict(n: dict) -> str:
    f = n["full"]
    s = f["summary"]
    state = "all passing" if s["n_failed"] == 0 and s["n_errors"] == 0 else \
        f"{s['n_failed']} failing, {s['n_errors']} case errors"
    b = s["n_by_basis"]
    return (f"## Results at a glance (from `deafm verify`: {s['n_checks']} checks -- {b['independent']} independent, "
            f"{b['cross-model']} cross-model, {b['consistency']} consistency; {state})\n\n"
            f"Only the independent and cross-model checks verify anything; the consistency checks are sanity\n"
            f"and trend checks of the code's own output.\n")


def render_formulations(n: dict) -> str:
    f = n["full"]
    lf = "linear-frequencies"
    vp = value(f, lf, "FE critical voltage (paper)")
    vv = value(f, lf, "FE critical voltage (variational)")
    om_p, om_v = value(f, "sec5-coefficients", "omega0 (paper)"), value(f, "sec5-coefficients", "omega0 (variational)")
    ac_p, ac_v = value(f, "sec5-coefficients", "alpha_c (paper)"), value(f, "sec5-coefficients", "alpha_c (variational)")
    word = lambda a: "softening" if a < 0 else "hardening"
    return (f"What the free-end condition does (measured by `deafm verify`, sections `formulations` and\n"
            f"`linear-frequencies`): with the printed condition the voltage acts as a tangential follower load and\n"
            f"the cantilever loses stability by **flutter** at {vp:.1f} V (Beck's column, P L^2/EI = 20.05, Beck 1952); "
            f"with the\nvariational condition it is a conservative compressive load and the cantilever **diverges** at\n"
            f"{vv:.1f} V (Euler, P L^2/EI = pi^2/4). At 100 V the single-mode omega0 is {om_p:.2f} (paper) vs "
            f"{om_v:.2f}\n(variational), and the single-mode cubic coefficient is alpha_c = {_e(ac_p, 3)} ({word(ac_p)}) "
            f"vs {'+' if ac_v > 0 else ''}{_e(ac_v, 2)}\n({word(ac_v)}). The paper's \"softening-type\" verdict therefore rests on the printed "
            f"boundary condition.\n")


def render_results(n: dict) -> str:
    f = n["full"]
    s5 = "sec5-coefficients"
    aq, ac = check(f, s5, "alpha_q vs printed"), check(f, s5, "alpha_c vs printed")
    rq, rc = (abs(k["value"] / k["reference"] - 1) for k in (aq, ac))
    rounded = float(f"{_e(ac['value'], 5)}")
    digit = ("" if rounded == ac["reference"] else
             f";\n  at the printed precision alpha_c would read {_e(rounded, 5)}, printed {_e(ac['reference'], 5)}")
    om0 = value(f, s5, "omega0 (paper)")
    w_run = value(f, "fig02", "frequency from BDF run vs exact cubic-oscillator frequency")
    w_39 = value(f, "fig02", "Eq. 39 frequency vs exact cubic-oscillator frequency")
    frc = [value(f, c, "ROM.frequency_response (Eq. 46) vs shooting of Eq. 45 without (F2+F3) cos W, worst rel. error")
           for c in ("fig06", "fig07", "fig08", "fig09")]
    par = [value(f, c, "ROM.frequency_response (Eq. 46) vs shooting of the full Eq. 45, worst rel. error")
           for c in ("fig06", "fig07", "fig08", "fig09")]
    ev = table(f, "fig11", "Contact events")
    thr = table(f, "fig11", "ROM contact threshold (t <= 1)")[0]
    d0 = ev[0]["contact distance (m)"]
    rom = [r for r in ev if r["model"] == "ROM" and r["contact distance (m)"] == d0]
    fe = [r for r in ev if r["model"].startswith("FE") and r["contact distance (m)"] == d0]
    by_gap = sorted({(r["contact distance (m)"], r["t (nondim.)"]) for r in ev
                     if r["model"] == "ROM" and r["W0"] == rom[0]["W0"]}, reverse=True)
    folds = {m: table(f, "fig12", f"ROM {m} mode(s) fold")[0]["rel. error Z*"] for m in (1, 4)}
    mms = [value(f, "mms", f"static {k} order (paper)") for k in ("L2", "H1", "H2")]
    mms_t = [value(f, "mms", f"transient tip order in dt ({k})") for k in ("paper", "variational")]
    h_order = value(f, "convergence-h", "first frequency: observed order against the exact value")
    cvp = check(f, "linear-frequencies", "FE critical voltage (paper)")
    cvv = check(f, "linear-frequencies", "FE critical voltage (variational)")
    lines = [
        f"- Section 5: alpha_q = {aq['value']:.7g} and alpha_c = {_e(ac['value'], 7)} from `presets.paper()`, "
        f"{_e(rq, 1)} and\n  {_e(rc, 1)} from the printed values{digit}.",
        f"- Fig. 2: the full single-mode model (BDF) and Eq. 38 differ by at most "
        f"{_e(value(f, 'fig02', 'max |W_BDF - W_Eq38| / a0'), 1)} a0 over 10 time\n  units; the frequency of the run "
        f"agrees with Eq. 39 to {abs(w_39 - w_run) / abs(om0 - w_run) * 100:.2f} % of the nonlinear shift.",
        f"- Fig. 6-9: the corrected Eq. 46 (`ROM.multiple_scales_response`) is within {_span(_e(min(frc), 1), _e(max(frc), 1))} "
        f"of steady states of Eq. 45\n  (without the parametric term) computed by shooting, "
        f"{_span(_e(min(par), 1), _e(max(par), 1))} with it; the printed C^2 of\n  Eq. 46 halves the damped "
        f"resonant amplitude (algebra: C^2 = 4 (C/2)^2).",
        f"- Fig. 11: at the {d0 * 1e9:.3g} nm contact distance **both** of the paper's initial conditions reach the\n"
        f"  sample in the ROM (t = {rom[0]['t (nondim.)']:.4f} and {rom[1]['t (nondim.)']:.4f}) and in the FE "
        f"(first approach, t = {fe[0]['t (nondim.)']:.4f} and {fe[1]['t (nondim.)']:.4f});\n"
        f"  the ROM threshold for contact within t = 1 is W0* = {thr['W0 contact']:.8f}. The contact time depends "
        f"strongly\n  on the chosen distance ("
        + " / ".join(f"{g * 1e9:.3g}" for g, _ in by_gap) + " nm give t = "
        + " / ".join(f"{t:.3g}" for _, t in by_gap) + f" for W0 = {rom[0]['W0']:g}).",
        f"- Fig. 12: the FE reproduces the closed form Z = Delta + eta3 / (3 eta Delta^2) and its fold\n"
        f"  Z* = {value(f, 'fig12', 'FE fold Z*') * 1e9:.4f} nm (max deviation along the curve "
        f"{value(f, 'fig12', 'FE curve: max |Z - Z_exact(Delta)| / Z*'):.0e} Z*); the one-mode ROM's fold is "
        f"{folds[1] * 100:.1f} % off,\n  4 modes {_e(folds[4], 1)}.",
        f"- FE code verification: manufactured solutions give orders {mms[0]:.2f} / {mms[1]:.2f} / {mms[2]:.2f} "
        f"(L2 / H1 / H2) in\n  space and {_span(f'{min(mms_t):.2f}', f'{max(mms_t):.2f}')} in time (generalized-alpha); the first "
        f"frequency converges with order {h_order:.2f} to\n  the exact characteristic equation; the critical voltages "
        f"agree with the exact loads to "
        f"{_e(abs(cvp['value'] / cvp['reference'] - 1), 0)} (flutter)\n  and {_e(abs(cvv['value'] / cvv['reference'] - 1), 0)} "
        f"(divergence).",
        f"- ROM vs exact: the single-mode omega0 agrees to "
        f"{_e(value(f, 'linear-frequencies', 'ROM omega0 (1 mode) vs exact first frequency, worst for phi_dc <= 100 V (paper)'), 1)}"
        f" (paper formulation) and "
        f"{_e(value(f, 'linear-frequencies', 'ROM omega0 (1 mode) vs exact first frequency, worst for phi_dc <= 100 V (variational)'), 1)}"
        f" (variational)\n  with the exact first frequency of the PDE, for phi_dc up to 100 V.",
        "",
        f"Stored run: full variant, {f['summary']['n_cases']} cases, {f['jobs']} jobs, {_date(f['created'])},\n"
        f"{_where(f['machine'])} (`docs/numbers/verify-full.json`).",
    ]
    return "\n".join(lines) + "\n"


def render_performance(n: dict) -> str:
    b, f, q = n["bench"], n["full"], n["quick"]
    bm = b["benchmarks"]
    med = lambda name: bm[name]["median"]
    def sizes(stem, variant=None):
        """Sizes n of the parametrised benchmarks stem[n] (variant None) or stem[n-variant]."""
        out = []
        for k in bm:
            if k.startswith(stem + "["):
                n, _, var = k[len(stem) + 1:-1].partition("-")
                if (var or None) == variant:
                    out.append(int(n))
        return sorted(out)

    def row(stem, ns, variant=None):
        return " / ".join(_t(med(f"{stem}[{k}{'-' + variant if variant else ''}]")) for k in ns)

    fe_n = sizes("test_nonlinear_step", "compiled")
    np_n = sizes("test_nonlinear_step", "numpy")
    lines = [
        f"Medians of one pytest-benchmark run on {_date(b['datetime'])},\n{_where(b['machine'])} "
        f"(`docs/numbers/benchmarks.json`);\nother processes may have shared the machine.\n",
        "| what | time |",
        "|---|---|",
        f"| ROM coefficients, 1 mode / 4 modes | {_t(med('test_bench_coefficients[1]'))} / "
        f"{_t(med('test_bench_coefficients[4]'))} |",
        f"| ROM, 10 time units of Fig. 2, full model, BDF / LSODA | {_t(med('test_bench_simulate_fig2'))} / "
        f"{_t(med('test_bench_simulate_fig2_lsoda'))} |",
        f"| Eq. 46 frequency-response curve, 1000 points | {_t(med('test_bench_frequency_response'))} |",
        f"| FE nonlinear generalized-alpha step (exact Newton), compiled, {' / '.join(map(str, fe_n))} elements | "
        f"{row('test_nonlinear_step', fe_n, 'compiled')} |",
        f"| same step, numpy path, {' / '.join(map(str, np_n))} elements | "
        f"{row('test_nonlinear_step', np_n, 'numpy')} |",
    ]
    ref_n = sizes("test_nonlinear_step_reference")
    if ref_n:
        lines.append(f"| same step, readable reference implementation, {' / '.join(map(str, ref_n))} elements | "
                     f"{row('test_nonlinear_step_reference', ref_n)} |")
    os_n = sizes("test_opensees_linear_newmark")
    if os_n:
        lines.append(f"| same run: OpenSees linear Newmark step, {' / '.join(map(str, os_n))} elements | "
                     f"{row('test_opensees_linear_newmark', os_n)} |")
    lin_n = [k for k in sizes("test_linear_newmark_baseline") if k in (32, 256)]
    lines.append(f"| same run: our linear Newmark baseline, {' / '.join(map(str, lin_n))} elements | "
                 f"{row('test_linear_newmark_baseline', lin_n)} |")
    if "test_simulate_step_32[compiled]" in bm and "test_opensees_linear_newmark_200_steps" in bm:
        lines.append(f"| 200 steps at 32 elements: `simulate` (compiled step) / OpenSees `analyze(200)` | "
                     f"{_t(med('test_simulate_step_32[compiled]'))} / "
                     f"{_t(med('test_opensees_linear_newmark_200_steps'))} |")
    sw = bm.get("test_fe_sweep_two_workers", {}).get("extra_info", {})
    if sw:
        lines.append(f"| 64-point FE sweep, 1 / 2 local workers (speed-up {sw['speedup']:.2f}; two independent "
                     f"processes measured {sw['machine_ceiling']:.2f}x at that moment) | "
                     f"{_t(sw['seconds_1_worker'])} / {_t(sw['seconds_2_workers'])} |")
    dk = bm.get("test_dask_overhead_per_point", {}).get("extra_info", {})
    if dk:
        lines.append(f"| Dask LocalCluster overhead per task, trivial / 16-element FE point (2 workers) | "
                     f"{_t(dk['dask_overhead_per_point_trivial'])} / {_t(dk['dask_overhead_per_point_real'])} |")
    th = bm.get("test_hb_dense_solves_on_threads", {}).get("extra_info", {})
    if th:
        lines.append(f"| FE periodic orbit, 64 elements, H = 7 ({th['unknowns']} HB unknowns): dense solves on "
                     f"{th['blas_threads']} BLAS threads / one thread for everything | {_t(th['seconds_threads'])} / "
                     f"{_t(th['seconds_one_thread'])} |")
    lines.append(f"| `deafm verify` full / `--quick` (wall time, {f['jobs']} / {q['jobs']} jobs; "
                 f"{_date(f['created'])}) | {_t(f['summary']['wall_time'])} / {_t(q['summary']['wall_time'])} |")
    lin = bm.get("test_step_cost_grows_linearly", {}).get("extra_info", {})
    if lin:
        ns, ts = lin["n_elements"], lin["seconds_per_step"]
        lines.append(f"\nThe FE step cost grows linearly with the number of elements: log-log slope "
                     f"{lin['loglog_slope']:.2f} from {ns[0]} to {ns[-1]}\nelements with single-threaded BLAS "
                     f"({_t(ts[-1])} per step at {ns[-1]}; the in-process table row uses the default BLAS threads).")
    if not os_n:
        lines.append("OpenSees (`openseespy`) was not installed for this measurement, so the anchor rows are absent.")
    return "\n".join(lines) + "\n"


RENDERERS = {"verdict": render_verdict, "formulations": render_formulations, "results": render_results,
             "performance": render_performance}


def render(text: str, numbers: dict) -> str:
    """``text`` with every generated block replaced by its rendering; unknown or missing blocks fail."""
    seen = set()

    def sub(m):
        name = m.group("name")
        if name not in RENDERERS:
            raise ValueError(f"README block {name!r} has no renderer (known: {sorted(RENDERERS)})")
        seen.add(name)
        return m.group(1) + RENDERERS[name](numbers) + m.group(4)

    out = BLOCK.sub(sub, text)
    if seen != set(RENDERERS):
        raise ValueError(f"README lacks the generated blocks {sorted(set(RENDERERS) - seen)}")
    return out


# ---------------------------------------------------------------- commands

def refresh(bench: bool = True) -> None:
    """Run the full and quick verification (and the benchmarks), store the summaries, rewrite README."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for variant in ("full", "quick"):
            cmd = [sys.executable, "-c", "import sys; from deafm.cli import main; sys.exit(main(sys.argv[1:]))", "verify", "--out", str(tmp / variant), "--jobs", "2"]
            subprocess.run(cmd + (["--quick"] if variant == "quick" else []), check=True, cwd=ROOT)
        bjson = None
        if bench:
            bjson = tmp / "bench.json"
            subprocess.run([sys.executable, "-m", "pytest", "tests/benchmarks", "--benchmark-only", "-q",
                            "--benchmark-json", str(bjson)], check=True, cwd=ROOT)
        collect(tmp / "full" / "results.json", tmp / "quick" / "results.json", bjson)
    _write_readme()


def _write_readme() -> None:
    _write_text(README, render(README.read_text(encoding="utf-8"), load()))


def _write_text(path, text):
    sys.path.insert(0, str(ROOT / "src"))
    from deafm.io import atomic_write_text

    atomic_write_text(path, text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="readme_numbers", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("refresh", help="run verify (full, quick) and the benchmarks, store, rewrite README")
    r.add_argument("--no-bench", action="store_true", help="keep the stored benchmark numbers")
    c = sub.add_parser("collect", help="store summaries of existing runs")
    c.add_argument("--full", metavar="RESULTS_JSON")
    c.add_argument("--quick", metavar="RESULTS_JSON")
    c.add_argument("--bench", metavar="BENCHMARK_JSON")
    p = sub.add_parser("render", help="rewrite README's generated blocks from docs/numbers/")
    p.add_argument("--check", action="store_true", help="only report (exit 1) if README is stale")
    a = ap.parse_args(argv)
    if a.cmd == "refresh":
        refresh(bench=not a.no_bench)
    elif a.cmd == "collect":
        collect(a.full, a.quick, a.bench)
        _write_readme()
    else:
        text = README.read_text(encoding="utf-8")
        new = render(text, load())
        if a.check:
            if new != text:
                print("README.md is stale: run `python tools/readme_numbers.py render`", file=sys.stderr)
                return 1
            return 0
        _write_text(README, new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
