"""``deafm verify [--quick] [--only ID ...] [--out DIR] [--jobs N | --dask local [--jobs N] |
--scheduler ADDRESS] [--baseline FILE] [--quiet | --progress] [--traceback]``.

Runs the verification cases, writes ``DIR/index.html``, ``DIR/results.json`` and the figures, prints
on stderr an opening line (not with ``--quiet``), a line per case (on a terminal or with
``--progress``, never with ``--quiet``) and the verdict, and returns a non-zero exit code when a check fails, a case raises, a case does
not produce a check it declares, a module of deafm / deafm_rom / deafm_fe fails to import, or (with
``--baseline``) a value drifted beyond its tolerance from the earlier results.json. The verdict
line counts the checks by basis (independent, cross-model, consistency). The cases run on the
executors of the sweeps (:mod:`deafm.sweeps.executors`): ``--jobs N`` local worker processes, or
Dask; the report is the same, but for its timings, whatever the executor and the job count.

Under faults (:mod:`verification.outdir`): the baseline is read and its structure checked before
anything runs; the report is built in a sibling staging folder and swapped in at the end, so
Ctrl-C (the workers are killed at once; exit 130) leaves DIR exactly as it was; a second run into
the same DIR is refused while the first holds its lock.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from deafm.cli_common import add_run_args, input_file, output_dir, progress_wanted

__all__ = ["register", "main"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "verify", help="run the verification suite and write an HTML/JSON report",
        description="Reproduce the paper's results with the ROM and the FE, check them against "
                    "independent references, and write DIR/index.html and DIR/results.json.")
    p.add_argument("--quick", action="store_true", help="fast variant (coarser meshes, shorter runs)")
    p.add_argument("--only", nargs="+", metavar="ID", default=None, help="run only these case ids")
    p.add_argument("--out", metavar="DIR", default="verification-report", type=output_dir("report folder"), help="output folder "
                   "(default: ./verification-report)")
    p.add_argument("--jobs", type=int, default=min(os.cpu_count() or 1, 4), metavar="N",
                   help="run cases in N worker processes (default: the number of CPUs, at most 4)")
    ex = p.add_mutually_exclusive_group()
    ex.add_argument("--dask", metavar="local", help="run the cases on a Dask LocalCluster of --jobs workers")
    ex.add_argument("--scheduler", metavar="ADDRESS", help="run the cases on a running Dask cluster, "
                    "e.g. tcp://host:8786 (its workers need deafm installed)")
    p.add_argument("--baseline", metavar="FILE", default=None, type=input_file("baseline results.json"),
                   help="earlier results.json: flag checks whose value drifted beyond tolerance")
    p.add_argument("--list", action="store_true", help="list the case ids and exit")
    add_run_args(p, suppress=True)  # --quiet, --progress, --traceback: here or before the subcommand
    p.set_defaults(func=main)


_PROBE = (f"import json, sys; from {__package__}.registry import import_failures; "
          "json.dump(import_failures(), sys.stdout)")


def _start_import_probe() -> subprocess.Popen:
    """A child that imports every module of deafm, deafm_rom and deafm_fe, with this process's
    ``sys.path`` (the same modules: an installed package, a checkout or a mutated copy)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    return subprocess.Popen([sys.executable, "-c", _PROBE], stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)


def _import_probe_result(probe: subprocess.Popen, timeout: float = 300.0) -> dict:
    """``{module: error}`` from the probe; a probe that crashes or hangs is itself a failure."""
    try:
        out, err = probe.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        probe.kill()
        probe.communicate()
        return {"<import probe>": f"did not finish within {timeout:.0f} s"}
    if probe.returncode != 0:
        last = (err or "").strip().splitlines()[-1:] or [f"exit code {probe.returncode}"]
        return {"<import probe>": last[0]}
    try:
        return dict(json.loads(out))
    except ValueError as exc:
        return {"<import probe>": f"unreadable answer ({exc})"}


def main(args) -> int:
    from . import baseline as bl
    from .registry import case_executor, case_ids, load_case, run_cases
    from .outdir import OutputFolder
    from .report import build_results, failed, headline, write_report

    if args.list:
        for cid in case_ids():
            print(f"{cid:<20s} {getattr(load_case(cid), 'TITLE', '')}")
        return 0
    if args.jobs < 1:
        raise ValueError(f"--jobs must be an integer >= 1, got {args.jobs}")
    ids = case_ids() if not args.only else list(dict.fromkeys(args.only))
    for cid in ids:
        load_case(cid)  # ValueError naming the unknown id and the known ones
    base = bl.load_baseline(args.baseline, ids) if args.baseline else None  # schema, structure, values, now
    out = Path(args.out)
    dask, scheduler = getattr(args, "dask", None), getattr(args, "scheduler", None)
    executor = probe = None
    late: list = []  # a Ctrl-C after the new report is in place: reported, and the verdict still printed
    previous = None
    try:
        with OutputFolder(out) as folder:
            executor = case_executor(args.jobs, len(ids), dask, scheduler)
            where = f"{executor.n_workers} job(s)" if executor.name == "processes" else \
                f"{executor.n_workers} Dask worker(s)"
            if not getattr(args, "quiet", False):
                print(f"deafm verify: {len(ids)} cases, {'quick' if args.quick else 'full'} variant, "
                      f"{where}, output in {out}", file=sys.stderr, flush=True)
            t0 = time.perf_counter()
            # a module of deafm_* that fails to import fails the run; checked meanwhile in a child
            # process of its own (not a thread: imports racing the main thread's under Ctrl-C
            # deadlocked on an import lock), killed with the run
            probe = _start_import_probe()
            # a line per case on a terminal or with --progress (None: run_cases's own line)
            cases = run_cases(ids, folder.staging, quick=args.quick, executor=executor,
                              progress=None if progress_wanted(args) else lambda i, n, r: None)
            broken = _import_probe_result(probe)
            wall = time.perf_counter() - t0
            results = build_results(cases, quick=args.quick, wall_time=wall, jobs=args.jobs,
                                    import_errors=broken)
            if base is not None:
                cmp = bl.compare(results, base)
                cmp["file"] = str(args.baseline)
                results["baseline"] = cmp
            write_report(results, folder.staging)
            folder.commit()
            if threading.current_thread() is threading.main_thread():
                previous = signal.signal(signal.SIGINT, lambda signum, frame: late.append(signum))
    except KeyboardInterrupt:
        print(f"deafm verify: interrupted; {out} is left as it was before the run", file=sys.stderr)
        return 130
    finally:
        if executor is not None:
            executor.close()
        if probe is not None and probe.poll() is None:
            probe.kill()
            probe.wait()
    page = out / "index.html"
    s = results["summary"]
    b = results.get("baseline") or {}
    drift = "; the baseline comparison failed (below)" if b.get("flagged") or b.get("missing") else ""
    print(f"deafm verify: {'FAILED' if failed(results) else 'PASSED'}: {headline(s)}{drift} "
          f"(only independent and cross-model checks verify anything); {wall:.1f} s; report {page}",
          file=sys.stderr)
    for m, e in s["import_errors"].items():
        print(f"  import of {m} failed: {e}", file=sys.stderr)
    if results.get("baseline"):
        b = results["baseline"]
        print(f"deafm verify: baseline {b['file']}: {b['compared']} checks compared, {len(b['flagged'])} drifts "
              f"beyond tolerance, {len(b['missing'])} missing", file=sys.stderr)
    for c in cases:
        if c["status"] == "error":
            print(f"  {c['id']}: ERROR {c['error'].strip().splitlines()[-1]}", file=sys.stderr)
        if c["status"] == "skipped":
            print(f"  {c['id']}: skipped ({c['error']})", file=sys.stderr)
        for k in c["checks"]:
            if not k["passed"]:
                print(f"  {c['id']}: FAILED {k['name']}", file=sys.stderr)
        for n in c.get("missing", []):
            print(f"  {c['id']}: MISSING {n} (declared in CHECKS, not produced)", file=sys.stderr)
        for n in c.get("undeclared", []):
            print(f"  {c['id']}: UNDECLARED {n} (produced, not in CHECKS)", file=sys.stderr)
    if results.get("baseline"):
        for r in results["baseline"]["flagged"]:
            why = (f"allowed {r['allowed']:.2g}" if r["allowed"] is not None
                   else "the check flipped from passed to failed")
            print(f"  drift {r['case']}/{r['check']}: {r['value']:.6g} vs baseline {r['baseline']:.6g} ({why})",
                  file=sys.stderr)
        for m in results["baseline"]["missing"]:
            print(f"  missing {m}: in the baseline, not in this run (renamed or dropped)", file=sys.stderr)
    if previous is not None:
        signal.signal(signal.SIGINT, previous)
    if late:
        print(f"deafm verify: interrupted after the report was complete; {out} holds the new report",
              file=sys.stderr)
        return 130
    return 1 if failed(results) else 0
