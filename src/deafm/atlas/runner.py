"""The atlas runner: every map's sweeps on one executor, the map files, ``summary.json``.

``run_atlas(out, only=..., quick=..., tol=..., grid=[...], executor=...)`` writes into the folder
``out``:

* ``<map>.nc`` -- one netCDF file per map (written atomically: :func:`deafm.sweeps.dataset.write`);
* ``summary.json`` -- per map: its dims, counts of point statuses, the trust findings at ``tol``,
  each sweep's points computed / reused / failed and the wall times (:func:`deafm.io.dump_json`);
* ``index.html`` and ``<map>_*.png`` -- the report (:mod:`deafm.atlas.report`), unless ``report=False``;
* ``work/<map>-<key>/<sweep>.nc`` and its journal ``<sweep>.nc.points/`` -- the sweeps the maps
  are made of, ``key`` a hash of the map's grid, modes, meshes and base parameters. A killed atlas
  rerun with the same arguments reuses every point in these journals and computes only the missing
  ones (the sweep engine's resume, :mod:`deafm.sweeps.journal`); another grid in the same folder
  gets journals of its own; another ``tol`` recomputes nothing but the FE refinement of the points
  it changes (:func:`deafm.atlas.maps.build_linear`).

Every argument is checked before the first point runs (ValueError naming the option).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from .maps import MAPS, MapSpec, check_map_names, resolve_axes

__all__ = ["run_atlas", "Context", "AtlasResult", "DEFAULT_TOL"]

DEFAULT_TOL = 0.01
#: the finest FE mesh of the refinement by default: the FE's first frequency reaches its round-off
#: floor there (error 9.2e-9 at 32 elements, 1.5e-7 at 64 against the exact beam at 0 V)
MAX_ELEMENTS = 32
#: the contour always drawn beside the trust contour at tol
CONTOUR_5PC = 0.05


@dataclass
class AtlasResult:
    """What :func:`run_atlas` returns: the maps' Datasets, the summary and the output folder."""

    maps: dict
    summary: dict
    out: Path | None


@dataclass
class StageStats:
    name: str
    task: str
    model: str
    n_points: int
    computed: int
    reused: int
    failed: int
    elapsed: float


class Context:
    """What a map builder runs its sweeps through: one executor for the whole atlas, one journal
    per sweep under ``work`` (None: in memory, no resume), the stats of every sweep."""

    def __init__(self, work, executor, progress, max_points):
        self.work, self.executor, self.progress, self.max_points = work, executor, progress, max_points
        self.stages: list[StageStats] = []

    def sweep(self, name, task, points, model, base, options=None, model_options=None):
        from ..sweeps.engine import run_sweep

        out = None if self.work is None else self.work / f"{name}.nc"
        ds, st = run_sweep(task, list(points), base=base, model=model, executor=self.executor, options=options,
                           model_options=model_options, out=out, progress=self.progress, max_points=self.max_points)
        self.stages.append(StageStats(name, task, model, st.n_points, st.computed, st.reused, st.failed, st.elapsed))
        if self.progress is not None:
            self.progress.write(f"deafm atlas: {name} ({task}, {model}): {st.n_points} points, {st.computed} "
                                f"computed, {st.reused} reused, {st.failed} failed, {st.elapsed:.2f} s\n")
            self.progress.flush()
        return ds


def _check_tol(tol) -> float:
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not math.isfinite(tol) or not 0 < tol < 1:
        raise ValueError(f"--tol (tol) must be a relative error in (0, 1), e.g. 0.01, got {tol!r}")
    return float(tol)


def _check_meshes(meshes):
    if meshes is None:
        return None
    if isinstance(meshes, str):
        try:
            meshes = [int(s) for s in meshes.split(",")]
        except ValueError:
            raise ValueError(f"--meshes must be two element counts N_COARSE,N_FINE, got {meshes!r}") from None
    meshes = tuple(meshes)
    if (len(meshes) != 2 or not all(isinstance(n, int) and not isinstance(n, bool) for n in meshes)
            or not 1 <= meshes[0] < meshes[1]):
        raise ValueError(f"--meshes (meshes) must be two element counts 1 <= N_COARSE < N_FINE, got {meshes!r}")
    return meshes


def _check_grid(grid):
    if grid is None:
        return []
    if isinstance(grid, str):
        grid = [grid]
    grid = list(grid)
    if not all(isinstance(g, str) for g in grid):
        raise ValueError(f"--grid (grid) must be 'key=lo:hi:n' or 'key=v1,v2' strings, got {grid!r}")
    keys = [g.split("=", 1)[0].strip() for g in grid]
    dup = [k for k in keys if keys.count(k) > 1]
    if dup:
        raise ValueError(f"--grid key {dup[0]!r} is given twice")
    return grid


def _specs(names, base, quick, tol, grid, meshes, max_points, max_elements=None):
    from ..sweeps.grid import MAX_POINTS

    specs = []
    for name in names:
        mdef = MAPS[name]
        axes, n_modes = resolve_axes(mdef, base, quick, grid, max_points or MAX_POINTS)
        m = meshes or (mdef.quick_meshes if quick else mdef.meshes)
        top = (max(MAX_ELEMENTS, m[1]) if max_elements is None else max_elements) if mdef.refine else m[1]
        if top < m[1]:
            raise ValueError(f"--max-elements (max_elements) must be >= the finer mesh {m[1]}, got {top}")
        specs.append(MapSpec(mdef, axes, n_modes, m, tol, base, quick, top))
    return specs


def run_atlas(out=None, only=None, quick=False, tol=DEFAULT_TOL, grid=None, base=None, meshes=None,
              executor=None, report=True, progress=sys.stderr, max_points=None, max_elements=None) -> AtlasResult:
    """Compute the maps ``only`` (default: all of :data:`deafm.atlas.maps.MAPS`) into the folder
    ``out`` (None: nothing written, no resume) and return an :class:`AtlasResult`.

    ``quick``: the coarse grids and meshes; ``tol``: the trust contour (the 5 % contour is drawn
    too); ``grid``: ``["key=lo:hi:n", "key=v1,v2", ...]`` replacing the maps' default axes
    (:func:`deafm.atlas.maps.resolve_axes`); ``base``: Params (default ``presets.paper()``);
    ``meshes``: the FE's (coarse, fine) element counts; ``max_elements``: the finest mesh a point's
    FE reference is refined to (doubling) until its estimate resolves the ROM error it judges
    (default :data:`MAX_ELEMENTS` = 32, where the FE's first frequency reaches its round-off floor;
    the finer mesh itself: no refinement); ``executor``: a sweep executor
    (:func:`deafm.sweeps.make_executor`; default this process), kept open for every map.
    """
    from ..params import Params
    from ..sweeps.engine import _check_executor

    names = check_map_names(only)
    tol = _check_tol(tol)
    meshes = _check_meshes(meshes)
    grid = _check_grid(grid)
    if base is None:
        from ..presets import paper

        base = paper()
    if not isinstance(base, Params):
        raise ValueError(f"base must be a deafm.Params, got {type(base).__name__}")
    _check_executor(executor)
    outdir = None
    if out is not None:
        from ..io import output_kind

        outdir = Path(out)
        if outdir.exists() and not outdir.is_dir():
            raise ValueError(f"--out {str(outdir)!r} exists and is not a folder: the atlas writes a folder of files")
        output_kind(outdir / "summary.json")
    if max_elements is not None and (isinstance(max_elements, bool) or not isinstance(max_elements, int)):
        raise ValueError(f"--max-elements (max_elements) must be an integer, got {max_elements!r}")
    specs = _specs(names, base, quick, tol, grid, meshes, max_points, max_elements)
    t0 = time.monotonic()
    maps, per_map = {}, {}
    from ..sweeps.dataset import versions, write

    for spec in specs:
        name = spec.mdef.name
        work = None if outdir is None else outdir / "work" / f"{name}-{_spec_key(spec)}"
        ctx = Context(work, executor, progress, max_points or 100_000)
        tm = time.monotonic()
        ds = spec.mdef.build(ctx, spec)
        ds.attrs.update(_attrs(spec, versions()))
        elapsed = time.monotonic() - tm
        maps[name] = ds
        if outdir is not None:
            write(ds, outdir / f"{name}.nc")
        per_map[name] = _map_summary(spec, ds, ctx.stages, elapsed)
    summary = {"title": "deafm ROM validity atlas", "tol": tol, "contours": [tol, CONTOUR_5PC], "quick": bool(quick),
               "grid_overrides": grid, "maps": per_map, "elapsed_s": time.monotonic() - t0,
               "executor": getattr(executor, "name", "serial"), "versions": versions()}
    if outdir is not None:
        from ..io import dump_json

        if report:
            from .report import write_report

            t_rep = time.monotonic()
            write_report(outdir, maps, summary)
            summary["report_elapsed_s"] = time.monotonic() - t_rep
        dump_json(summary, outdir / "summary.json")
    return AtlasResult(maps, summary, outdir)


def _spec_key(spec) -> str:
    """12 hex digits naming a map's sweeps: its axes, modes, meshes and base parameters (not tol,
    which only reads the results): a rerun of the same map resumes in the same journals, another
    grid gets its own."""
    import dataclasses
    import hashlib
    import json

    ident = {"max_elements": spec.max_elements, "axes": [[k, None if v is None else [x if isinstance(x, str) else repr(x) for x in v.tolist()]]
                      for k, v in spec.axes],
             "n_modes": list(spec.n_modes), "meshes": list(spec.meshes), "quick": bool(spec.quick),
             "base": {k: repr(v) for k, v in dataclasses.asdict(spec.base).items()}}
    return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:12]


def _attrs(spec, vers) -> dict:
    import dataclasses
    import json

    attrs = {"title": f"deafm atlas: {spec.mdef.title}", "map": spec.mdef.name, "tol": spec.tol,
             "contour_5pc": CONTOUR_5PC, "fe_meshes": list(spec.meshes), "fe_max_elements": spec.max_elements,
             "richardson_order": 4.0,
             "quick": int(spec.quick), "params": json.dumps(dataclasses.asdict(spec.base), sort_keys=True),
             "paper_phi_dc": float(spec.base.phi_dc), "paper_Z": float(spec.base.Z)}
    for k, v in spec.extra.items():
        attrs[k] = json.dumps(v, sort_keys=True) if isinstance(v, dict) else v
    for k, v in vers.items():
        attrs[f"version_{k}"] = v
    return attrs


def _map_summary(spec, ds, stages, elapsed) -> dict:
    import numpy as np

    out = {"file": f"{spec.mdef.name}.nc", "dims": {d: int(n) for d, n in ds.sizes.items()},
           "n_modes": list(spec.n_modes), "fe_meshes": list(spec.meshes), "elapsed_s": elapsed,
           "sweeps": [vars(s) for s in stages], "status": {}, "findings": {}}
    for var in ("fe_n_elements", "fe_round_off_floor"):
        if var in ds:
            vals, counts = np.unique(ds[var].values, return_counts=True)
            out[var] = {str(_jsonable(v)): int(c) for v, c in zip(vals, counts)}
    for var in ("fe_status", "rom_status"):
        if var in ds:
            vals, counts = np.unique(ds[var].values, return_counts=True)
            out["status"][var] = {str(v): int(c) for v, c in zip(vals, counts)}
    for q, _, _ in spec.mdef.quantities:
        rel = ds[f"rel_err_{q}"]
        err = np.abs(rel.values)
        # the fewest modes that have the quantity (omega2: n_modes >= 2)
        j0 = next((j for j in range(err.shape[-1]) if np.isfinite(err[..., j]).any()), 0)
        one = err[..., j0]
        fin = np.isfinite(one)
        f = {"n_modes_first": int(spec.n_modes[j0]), "points_computed": int(fin.sum()),
             "first_holds_to_tol": int((one[fin] <= spec.tol).sum())}
        if fin.any():
            idx = np.unravel_index(np.nanargmax(np.where(fin, one, -1.0)), one.shape)
            f["max_abs_rel_err_first"] = float(one[idx])
            f["at"] = {d: _jsonable(ds[d].values[i]) for d, i in zip(rel.dims[:-1], idx)}
        need = ds[f"modes_needed_{q}"].values
        f["modes_needed_counts"] = {str(int(v)): int(c) for v, c in zip(*np.unique(need, return_counts=True))}
        est = ds[f"fe_err_est_{q}"].values
        f["fe_err_est_max"] = float(np.nanmax(est)) if np.isfinite(est).any() else None
        f["fe_resolved_fraction"] = float(ds[f"fe_resolved_{q}"].values[np.isfinite(err)].mean()) \
            if np.isfinite(err).any() else None
        f["line"] = _finding_line(q, f, spec.tol)
        out["findings"][q] = f
    return out


def _finding_line(q, f, tol) -> str:
    """One sentence of a finding: where the fewest modes hold q to tol, the worst error, the modes needed."""
    n0 = f["n_modes_first"]
    need = f["modes_needed_counts"]
    words = {"-1": "not computed", "0": "none of the modes tested"}
    rest = ", ".join(f"{words.get(k, k + ' modes')} at {v}" for k, v in sorted(need.items(), key=lambda kv: int(kv[0]))
                     if k != str(n0))
    line = (f"{q}: {n0} mode{'s' if n0 > 1 else ''} hold{'' if n0 > 1 else 's'} to {tol:g} at "
            f"{f['first_holds_to_tol']} of {f['points_computed']} points")
    if "max_abs_rel_err_first" in f:
        at = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}" for k, v in f["at"].items())
        line += f"; worst |rel_err| {f['max_abs_rel_err_first']:.3g} at {at}"
    return line + (f"; elsewhere: {rest}" if rest else "")


def _jsonable(v):
    import numpy as np

    return v.item() if isinstance(v, np.generic) else v
