#!/usr/bin/env python3
"""Mutation testing of ``deafm verify --quick`` (issue 18): does the verification see a real bug?

Each mutant in ``tools/mutants/*.toml`` is one small patch: an exact ``anchor`` string that occurs
once in its ``target`` file and its ``replacement``, with the physical ``effect`` stated and a
``class`` (model-term, law, integrator, periodic, continuation, observable, sweep, ...). For each
mutant this runner

1. copies the repository's ``src/``, ``verification/``, ``tests/``, ``tools/``, ``docs/``,
   ``pyproject.toml`` and ``README.md`` (not ``.git``, no virtual environment, no egg-info) to a
   temporary folder, mtimes kept (numba's on-disk cache of :mod:`deafm_fe.compiled` stays valid);
2. applies the patch there, refusing with a clear message when the anchor is missing or not unique;
3. runs ``python -m deafm.cli verify --quick --out TMP/report`` in a child with
   ``PYTHONPATH=COPY/src:COPY/.packages`` (ahead of any installed deafm; ``COPY/.packages/deafm_verify``
   is a link to ``COPY/verification``, the name the folder installs under; the child prints the files
   of ``deafm``, ``deafm_rom``, ``deafm_fe`` and ``deafm_verify`` it imported, and the runner refuses
   to go on when one is not the copy's), in its own process group, killed at ``--timeout``;
4. reads the copy's ``results.json`` and classifies the mutant by the strongest basis among the
   checks that failed: ``independent``, else ``cross-model``, else ``consistency``; else ``crash``
   (a case raised, a declared check is missing or undeclared, a module failed to import, no
   results.json); ``timeout`` (a hang); or ``missed``.

The unmutated copy runs first (the baseline); the runner refuses to score when it does not pass,
since every mutant would then look caught. ``--unit [PYTEST ARGS]`` runs pytest in the copy
instead of verify (without arguments: each mutant's recorded ``unit_tests``), to show that the
unit tests see the mutant.

    python tools/mutate.py                     # all mutants, one at a time
    python tools/mutate.py --only ga-alpha-swap dmt-kappa-no-4-3 --jobs 2 --json out.json
    python tools/mutate.py --list
    python tools/mutate.py --unit              # the unit tests each mutant records

Exit codes: 0 scored (whatever the score), 2 usage error or refused (bad mutant, failing
baseline, copy not imported).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MUTANT_DIR = ROOT / "tools" / "mutants"
#: what a mutant file must hold
FIELDS = ("id", "class", "target", "anchor", "replacement", "effect")
#: every one of these classes is represented (tests/test_mutants.py checks it)
CLASSES = ("model-term", "law", "integrator", "periodic", "continuation", "observable", "sweep")
#: copied into the temporary tree (relative to the repository root)
COPY = ("src", "verification", "tests", "tools", "docs", "pyproject.toml", "README.md")
_IGNORE = shutil.ignore_patterns("*.egg-info", ".pytest_cache", ".hypothesis", ".benchmarks")
#: the packages whose files must come from the copy
PACKAGES = ("deafm", "deafm_rom", "deafm_fe", "deafm_verify")
#: in the copy: the folder of the links that give packages their installed names (pyproject.toml's package-dir)
LINKS = ".packages"
#: classification, strongest first
VERDICTS = ("independent", "cross-model", "consistency", "crash", "timeout", "missed")
_PROBE = ("import sys, importlib\n"
          "for _m in {pk!r}:\n"
          "    print('MUTATE-IMPORT', _m, importlib.import_module(_m).__file__, file=sys.stderr, flush=True)\n")


class Refused(Exception):
    """A mutant, the baseline or the copy is not fit to score (exit 2)."""


@dataclass
class Mutant:
    id: str
    klass: str
    target: str
    anchor: str
    replacement: str
    effect: str
    unit_tests: list = field(default_factory=list)
    path: Path | None = None

    @property
    def digest(self) -> str:
        """Of the patch itself (target, anchor, replacement): a result is stale when it changes."""
        import hashlib

        return hashlib.sha256("\0".join((self.target, self.anchor, self.replacement)).encode()).hexdigest()[:16]


def load_mutant(path: Path) -> Mutant:
    """One mutant file; ValueError naming the file and the field when it is malformed."""
    try:
        d = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"{path}: not a readable TOML mutant ({exc})") from None
    for k in FIELDS:
        if not isinstance(d.get(k), str) or not d[k]:
            raise ValueError(f"{path}: field {k!r} must be a non-empty string, got {d.get(k)!r}")
    if d["anchor"] == d["replacement"]:
        raise ValueError(f"{path}: replacement equals the anchor (no mutation)")
    ut = d.get("unit_tests", [])
    if not isinstance(ut, list) or not all(isinstance(s, str) for s in ut):
        raise ValueError(f"{path}: unit_tests must be a list of pytest arguments, got {ut!r}")
    return Mutant(d["id"], d["class"], d["target"], d["anchor"], d["replacement"], d["effect"], ut, path)


def load_mutants(directory: Path = MUTANT_DIR) -> list[Mutant]:
    """Every ``*.toml`` of ``directory``; ValueError on a malformed file or a repeated id."""
    if not Path(directory).is_dir():
        raise ValueError(f"mutant folder {directory} does not exist")
    ms = [load_mutant(p) for p in sorted(Path(directory).glob("*.toml"))]
    if not ms:
        raise ValueError(f"no mutant files (*.toml) in {directory}")
    seen = {}
    for m in ms:
        if m.id in seen:
            raise ValueError(f"mutant id {m.id!r} is used by {seen[m.id]} and {m.path}")
        seen[m.id] = m.path
    return ms


def check_anchor(m: Mutant, root: Path) -> str:
    """The text of ``root/m.target``; Refused when the file is missing or the anchor does not occur
    exactly once in it."""
    f = root / m.target
    if not f.is_file():
        raise Refused(f"mutant {m.id}: target {m.target} does not exist")
    text = f.read_text()
    n = text.count(m.anchor)
    if n != 1:
        raise Refused(f"mutant {m.id}: anchor occurs {n} times in {m.target} (must be exactly once): "
                      f"{m.anchor!r}")
    return text


def apply(m: Mutant, root: Path) -> None:
    """Patch ``root/m.target`` in place (:func:`check_anchor` first)."""
    text = check_anchor(m, root)
    (root / m.target).write_text(text.replace(m.anchor, m.replacement))


def make_copy(dest: Path) -> Path:
    dest.mkdir(parents=True)
    for name in COPY:
        s = ROOT / name
        if s.is_dir():
            shutil.copytree(s, dest / name, symlinks=True, ignore=_IGNORE)
        elif s.exists():
            shutil.copy2(s, dest / name)
    (dest / LINKS).mkdir()
    (dest / LINKS / "deafm_verify").symlink_to(Path("..") / "verification", target_is_directory=True)
    return dest


def child_env(copy: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = f"{copy / 'src'}{os.pathsep}{copy / LINKS}"
    env.setdefault("MPLBACKEND", "Agg")
    env["PYTHONHASHSEED"] = "0"
    return env


_RUNNING: set = set()  # the children now running (their process groups are killed on exit)
_STOPPING = []  # non-empty once the run is being ended: no new child starts


def kill_running() -> None:
    _STOPPING.append(True)
    for proc in list(_RUNNING):
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass


def run_child(argv, copy: Path, timeout: float, log: Path):
    """(return code or None on timeout, seconds, stderr text); the child and its process group are
    killed at the timeout."""
    if _STOPPING:
        raise Refused("the run is ending: no new child is started")
    t0 = time.monotonic()
    with open(log, "w") as fh:
        proc = subprocess.Popen(argv, cwd=copy, env=child_env(copy), stdout=fh, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True)
        _RUNNING.add(proc)
        try:
            rc = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            rc = None
        finally:
            try:  # the verify workers share the child's session: end them with it
                os.killpg(proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            proc.wait()
            _RUNNING.discard(proc)
    return rc, time.monotonic() - t0, log.read_text(errors="replace")


def installed_commands_missing() -> list:
    """The entry points verify needs that this interpreter's installed metadata lacks (the copy's
    modules are imported by name, but the commands and models are found through entry points)."""
    from importlib.metadata import entry_points

    need = {"deafm.commands": "verify", "deafm.models": "fe"}
    return [f"{g}:{n}" for g, n in need.items() if n not in {ep.name for ep in entry_points(group=g)}]


def check_imports(text: str, copy: Path) -> None:
    found = {}
    for line in text.splitlines():
        if line.startswith("MUTATE-IMPORT "):
            _, mod, path = line.split(" ", 2)
            found[mod] = path
    for mod in PACKAGES:
        p = found.get(mod)
        if p is None or not Path(p).resolve().is_relative_to(copy.resolve()):
            raise Refused(f"the child imported {mod} from {p!r}, not from the copy {copy}: "
                          "an installed deafm shadows PYTHONPATH")


def verify_argv(report: Path, verify_jobs: int):
    code = _PROBE.format(pk=PACKAGES) + (
        "from deafm.cli import main\n"
        "sys.exit(main(sys.argv[1:]))\n")
    return [sys.executable, "-c", code, "verify", "--quick", "--out", str(report), "--jobs", str(verify_jobs)]


def unit_argv(args):
    code = _PROBE.format(pk=PACKAGES) + "import pytest\nsys.exit(pytest.main(sys.argv[1:]))\n"
    return [sys.executable, "-c", code, "-q", "-x", "-p", "no:cacheprovider", "-o", "addopts=", *args]


def classify(results: dict | None):
    """(verdict, [(case, check, basis)] failed checks, [crash notes]) from a results.json."""
    if results is None:
        return "crash", [], ["no results.json"]
    failed, crash = [], []
    for c in results.get("cases", []):
        cid = c.get("id", "?")
        for ch in c.get("checks", []):
            if not ch.get("passed", False):
                failed.append((cid, ch.get("name", "?"), ch.get("basis", "?")))
        if c.get("status") != "ok":
            msg = str(c.get("error") or c.get("message") or "").strip().splitlines()
            crash.append(f"{cid}: {c.get('status')}" + (f" ({msg[-1][:160]})" if msg else ""))
        for k in ("missing", "undeclared"):
            for name in c.get(k, []) or []:
                crash.append(f"{cid}: {k} check {name!r}")
    for mod, err in (results.get("summary", {}).get("import_errors") or {}).items():
        crash.append(f"import error in {mod}: {str(err)[:160]}")
    bases = {b for _, _, b in failed}
    for v in ("independent", "cross-model", "consistency"):
        if v in bases:
            return v, failed, crash
    return ("crash" if crash else "missed"), failed, crash


def run_one(m: Mutant | None, work: Path, opts) -> dict:
    """Run verify (or the unit tests) on a fresh copy with mutant ``m`` applied (None: the baseline)."""
    name = "baseline" if m is None else m.id
    copy = make_copy(work / name / "tree")
    if m is not None:
        apply(m, copy)
    log = work / name / "log.txt"
    if opts.unit is not None:
        targs = shlex.split(opts.unit) if opts.unit else (m.unit_tests if m is not None else
                                                          sorted({t for x in opts.mutants for t in x.unit_tests}))
        if not targs:
            raise Refused(f"mutant {name}: no unit_tests recorded and no --unit selection given")
        rc, secs, text = run_child(unit_argv(targs), copy, opts.timeout, log)
        check_imports(text, copy)
        tail = [ln for ln in text.splitlines() if ln.startswith(("FAILED", "ERROR"))][:6]
        if rc is None:
            verdict = "timeout"
        elif rc == 0:
            verdict = "missed"
        elif rc == 1:
            verdict = "unit"
        else:
            verdict = "crash"
            tail = tail or text.strip().splitlines()[-3:]
        return {"id": name, "verdict": verdict, "rc": rc, "seconds": round(secs, 1), "failed": tail,
                "crash": [], "selection": targs}
    report = work / name / "report"
    rc, secs, text = run_child(verify_argv(report, opts.verify_jobs), copy, opts.timeout, log)
    check_imports(text, copy)
    res = None
    if rc is not None and (report / "results.json").is_file():
        try:
            res = json.loads((report / "results.json").read_text())
        except ValueError:
            res = None
    if rc is None:
        verdict, failed, crash = "timeout", [], [f"no verdict within {opts.timeout:g} s"]
    else:
        verdict, failed, crash = classify(res)
        if res is None:
            crash = [f"exit {rc}: " + " | ".join(text.strip().splitlines()[-2:])[:300]]
        elif verdict == "missed" and rc != 0:
            verdict, crash = "crash", [f"exit {rc} with every check passed: "
                                       + " | ".join(text.strip().splitlines()[-1:])[:200]]
    out = {"id": name, "verdict": verdict, "rc": rc, "seconds": round(secs, 1),
           "failed": [{"case": c, "check": k, "basis": b} for c, k, b in failed], "crash": crash}
    if res is not None:
        out["n_checks"] = res.get("summary", {}).get("n_checks")
    return out


def _fmt_failed(r) -> str:
    if "selection" in r:  # unit mode: the FAILED/ERROR lines of pytest
        return "\n      ".join(r["failed"])
    by = {}
    for f in r["failed"]:
        by.setdefault(f["basis"], []).append(f"{f['case']}/{f['check']}")
    parts = [f"[{b}] " + ", ".join(v[:6]) + (f" (+{len(v) - 6})" if len(v) > 6 else "")
             for b, v in sorted(by.items(), key=lambda kv: VERDICTS.index(kv[0]) if kv[0] in VERDICTS else 9)]
    if r["crash"]:
        parts.append("[crash] " + "; ".join(r["crash"][:4]) + (f" (+{len(r['crash']) - 4})" if len(r["crash"]) > 4 else ""))
    return "\n      ".join(parts)


def report(results: list[dict], mutants: dict, baseline: dict, unit: bool, wall: float) -> str:
    lines = []
    n = len(results)
    if unit:
        caught = sum(r["verdict"] in ("unit", "crash", "timeout") for r in results)
        lines.append(f"unit-test score: {caught}/{n} mutants make the selected tests fail "
                     f"(baseline passed in {baseline['seconds']} s; wall {wall:.0f} s)")
    else:
        counts = {v: sum(r["verdict"] == v for r in results) for v in VERDICTS}
        caught = n - counts["missed"]
        strong = counts["independent"] + counts["cross-model"]
        lines.append(f"mutation score: {caught}/{n} caught by verify --quick; {strong}/{n} by an "
                     f"independent or cross-model check ({counts['independent']} independent, "
                     f"{counts['cross-model']} only cross-model, {counts['consistency']} only consistency, "
                     f"{counts['crash']} only by a crash/error/missing check, {counts['timeout']} by timeout, "
                     f"{counts['missed']} missed)")
        lines.append(f"baseline: {baseline.get('n_checks')} checks, all passed, {baseline['seconds']} s; "
                     f"wall {wall:.0f} s for {n} mutants")
    lines.append("")
    lines.append("by class:")
    classes = sorted({mutants[r["id"]].klass for r in results})
    for k in classes:
        rs = [r for r in results if mutants[r["id"]].klass == k]
        tally = ", ".join(f"{v} {sum(r['verdict'] == v for r in rs)}" for v in (("unit", "crash", "timeout", "missed")
                          if unit else VERDICTS) if sum(r["verdict"] == v for r in rs))
        lines.append(f"  {k:<13s} {len(rs):2d} mutants: {tally}")
    lines.append("")
    lines.append("mutants:")
    for r in results:
        m = mutants[r["id"]]
        lines.append(f"  {r['id']:<28s} {r['verdict']:<12s} {r['seconds']:6.1f} s  [{m.klass}] {m.target}")
        detail = _fmt_failed(r)
        if detail:
            lines.append("      " + detail)
    for title, sel in (("caught only by consistency checks", "consistency"),
                       ("caught only by a crash / error / missing check", "crash"),
                       ("caught only by timeout (a hang)", "timeout"), ("MISSED", "missed")):
        rs = [r for r in results if r["verdict"] == sel]
        if rs and not (unit and sel == "consistency"):
            lines.append("")
            lines.append(f"{title} ({len(rs)}):")
            for r in rs:
                lines.append(f"  {r['id']}: {mutants[r['id']].effect}")
    return "\n".join(lines)


def merge(opts, mutants, by_id) -> int:
    """The report of earlier --json outputs of one mode (later files override), for the mutants of
    the current set; the baseline and the wall time are the first file's (the others' are summed)."""
    runs = []
    for f in opts.merge:
        try:
            runs.append(json.loads(Path(f).read_text()))
        except (OSError, ValueError) as exc:
            print(f"mutate: error: --merge {f}: not a readable mutate JSON ({exc})", file=sys.stderr)
            return 2
    modes = {r.get("mode") for r in runs}
    if len(modes) != 1:
        print(f"mutate: error: --merge needs outputs of one mode, got {sorted(map(str, modes))}", file=sys.stderr)
        return 2
    res, stale = {}, set()
    for r in runs:
        for m in r["mutants"]:
            cur = by_id.get(m["id"])
            if cur is None:
                continue
            same = m["digest"] == cur.digest if "digest" in m else m.get("effect") == cur.effect
            if not same:  # the patch changed since that run (a run without digests: its stated effect)
                stale.add(m["id"])
                continue
            res[m["id"]] = m
            stale.discard(m["id"])
    ordered = [res[m.id] for m in mutants if m.id in res]
    absent = [m.id for m in mutants if m.id not in res]
    wall = sum(float(r.get("wall_time", 0.0)) for r in runs)
    print(report(ordered, by_id, runs[0]["baseline"], runs[0]["mode"] == "unit", wall))
    print(f"\n(merged from {len(runs)} runs: {', '.join(opts.merge)}; wall time summed)")
    if absent:
        print(f"not run (or run with an older patch: {', '.join(sorted(stale & set(absent))) or 'none'}): "
              f"{', '.join(absent)}")
    if opts.json:
        _write_json_atomic(Path(opts.json), {"mode": runs[0]["mode"], "baseline": runs[0]["baseline"],
                                             "wall_time": round(wall, 1), "merged_from": list(opts.merge),
                                             "mutants": ordered})
    return 0


def _write_json_atomic(path: Path, obj) -> None:
    """``obj`` as indented JSON, written atomically by deafm's own writer (deafm is installed
    wherever the runner runs: it refuses otherwise)."""
    from deafm.io import atomic_write_text

    atomic_write_text(Path(path), json.dumps(obj, indent=1) + "\n")


def parse(argv=None):
    p = argparse.ArgumentParser(prog="tools/mutate.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--only", nargs="+", metavar="ID", help="run only these mutants")
    p.add_argument("--jobs", type=int, default=1, metavar="N", help="mutants run in parallel (default 1)")
    p.add_argument("--verify-jobs", type=int, default=None, metavar="N",
                   help="verify --jobs of each run (default: max(1, 2 // --jobs))")
    p.add_argument("--timeout", type=float, default=900.0, metavar="S",
                   help="seconds per mutant before it counts as a hang (default 900)")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON (atomically)")
    p.add_argument("--list", action="store_true", help="list the mutants and exit")
    p.add_argument("--unit", nargs="?", const="", default=None, metavar="PYTEST_ARGS",
                   help="run pytest in the copy instead of verify: these arguments (one quoted string), "
                        "or without a value each mutant's recorded unit_tests")
    p.add_argument("--mutants", metavar="DIR", default=str(MUTANT_DIR),
                   help="folder of the mutant files (default: tools/mutants)")
    p.add_argument("--merge", nargs="+", metavar="JSON", help="print the report of earlier --json outputs "
                   "(a later file's result for a mutant replaces an earlier one; mutants no longer in the "
                   "set are dropped) and exit: no run")
    p.add_argument("--keep", action="store_true", help="keep the temporary trees (their path is printed)")
    a = p.parse_args(argv)
    if a.jobs < 1:
        p.error(f"--jobs must be an integer >= 1, got {a.jobs}")
    if a.verify_jobs is None:
        a.verify_jobs = max(1, 2 // a.jobs)
    if a.verify_jobs < 1:
        p.error(f"--verify-jobs must be an integer >= 1, got {a.verify_jobs}")
    if not a.timeout > 0:
        p.error(f"--timeout must be > 0 seconds, got {a.timeout}")
    if a.json and not Path(a.json).resolve().parent.is_dir():
        p.error(f"--json: the folder of {a.json!r} does not exist")
    return a


def main(argv=None) -> int:
    opts = parse(argv)
    try:
        mutants = load_mutants(Path(opts.mutants))
    except ValueError as exc:
        print(f"mutate: error: {exc}", file=sys.stderr)
        return 2
    by_id = {m.id: m for m in mutants}
    if opts.only:
        unknown = [i for i in opts.only if i not in by_id]
        if unknown:
            print(f"mutate: error: unknown mutant id(s) {unknown}; known: {sorted(by_id)}", file=sys.stderr)
            return 2
        mutants = [by_id[i] for i in dict.fromkeys(opts.only)]
    if opts.merge:
        return merge(opts, mutants, by_id)
    if opts.list:
        for m in mutants:
            print(f"{m.id:<28s} {m.klass:<13s} {m.target}\n    {m.effect}")
        print(f"{len(mutants)} mutants")
        return 0
    opts.mutants = mutants
    missing = installed_commands_missing()
    if missing:
        print(f"mutate: refused: this interpreter ({sys.executable}) does not have deafm installed "
              f"(no entry points {missing}); verify finds its commands and models through them. "
              "Activate the environment where `pip install -e .` was run.", file=sys.stderr)
        return 2
    try:  # every anchor applies to the current tree before anything runs
        for m in mutants:
            check_anchor(m, ROOT)
    except Refused as exc:
        print(f"mutate: refused: {exc}", file=sys.stderr)
        return 2
    t0 = time.monotonic()
    work = Path(tempfile.mkdtemp(prefix="deafm-mutate-"))
    mode = "unit tests" if opts.unit is not None else "verify --quick"
    try:
        print(f"mutate: {len(mutants)} mutants, {mode}, {opts.jobs} at a time (verify --jobs "
              f"{opts.verify_jobs}), timeout {opts.timeout:g} s, work in {work}", file=sys.stderr, flush=True)
        try:
            base = run_one(None, work, opts)
        except Refused as exc:
            print(f"mutate: refused: {exc}", file=sys.stderr)
            return 2
        if base["verdict"] != "missed":
            opts.keep = True
            why = _fmt_failed(base) or f"exit {base['rc']}"
            print(f"mutate: refused: the unmutated copy does not pass ({base['verdict']}, exit {base['rc']}): "
                  f"{why}\n  log: {work / 'baseline' / 'log.txt'}", file=sys.stderr)
            opts.keep = True
            return 2
        print(f"mutate: baseline passed ({base.get('n_checks', '-')} checks, {base['seconds']} s); "
              "imports from the copy confirmed", file=sys.stderr, flush=True)
        results = {}
        ex = cf.ThreadPoolExecutor(max_workers=opts.jobs)
        futs = {ex.submit(run_one, m, work, opts): m for m in mutants}
        done = 0
        try:
            for fut in cf.as_completed(futs):
                m = futs[fut]
                r = fut.result()
                results[m.id] = r
                done += 1
                print(f"[{done}/{len(mutants)}] {m.id:<28s} {r['verdict']:<12s} {r['seconds']:.1f} s",
                      file=sys.stderr, flush=True)
                if not opts.keep:
                    shutil.rmtree(work / m.id, ignore_errors=True)
        except (Refused, KeyboardInterrupt) as exc:
            ex.shutdown(wait=False, cancel_futures=True)
            kill_running()  # the running children end, so their threads return
            ex.shutdown(wait=True)
            if isinstance(exc, KeyboardInterrupt):
                raise
            print(f"mutate: refused: {exc}", file=sys.stderr)
            return 2
        ex.shutdown(wait=True)
        ordered = [results[m.id] for m in mutants]
        wall = time.monotonic() - t0
        print(report(ordered, by_id, base, opts.unit is not None, wall))
        if opts.json:
            _write_json_atomic(Path(opts.json), {
                "mode": "unit" if opts.unit is not None else "verify-quick", "baseline": base,
                "wall_time": round(wall, 1), "mutants": [
                    dict(r, **{"class": by_id[r["id"]].klass, "target": by_id[r["id"]].target,
                               "effect": by_id[r["id"]].effect, "digest": by_id[r["id"]].digest})
                    for r in ordered]})
        return 0
    except KeyboardInterrupt:
        print("mutate: interrupted", file=sys.stderr)
        return 130
    finally:
        kill_running()
        if opts.keep:
            print(f"mutate: trees kept in {work}", file=sys.stderr)
        else:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
