"""``deafm atlas``: the ROM validity atlas from the command line (entry point ``deafm.commands``).

    deafm atlas [--out DIR] [--only MAP[,MAP]] [--quick] [--tol 0.01] [--grid key=lo:hi:n | key=v1,v2 ...]
                [--meshes N_COARSE,N_FINE] [--max-elements N] [--preset P] [--jobs N | --dask local [--jobs N] | --scheduler ADDRESS]
                [--no-report] [--quiet]

Rerunning the same command resumes a killed atlas: the points already in the journals under
``DIR/work/`` are reused. Everything is checked before the first point (exit 2, naming the option).
"""

from __future__ import annotations

import sys

__all__ = ["register", "main"]


def register(subparsers) -> None:
    from .. import presets
    from ..cli_common import add_run_args
    from .maps import MAPS
    from .runner import DEFAULT_TOL

    p = subparsers.add_parser(
        "atlas", help="ROM validity atlas: ROM(n_modes) against the converged FE over parameter maps",
        description="Map the ROM's error against the FE (two meshes, Richardson estimate) over the parameters: "
                    "one netCDF file per map, summary.json and index.html in --out.",
        epilog="maps: " + "; ".join(f"{k} ({m.title})" for k, m in MAPS.items())
               + ". Axis keys: Params fields, formulation, n_modes, and phi_frac (phi_dc / phi_cr of the "
                 "formulation); phi_dc replaces phi_frac.")
    p.add_argument("--out", default="atlas", metavar="DIR", help="output folder (default ./atlas)")
    p.add_argument("--only", action="append", default=None, metavar="MAP", help="only these maps (repeatable)")
    p.add_argument("--quick", action="store_true", help="coarse grids and meshes")
    p.add_argument("--tol", type=float, default=DEFAULT_TOL, help="the trust contour (relative error; default 0.01)")
    p.add_argument("--grid", action="append", default=[], metavar="KEY=LO:HI:N|KEY=V1,V2",
                   help="replace a map's axis (the sweep's grid syntax; a new key adds an axis)")
    p.add_argument("--meshes", default=None, metavar="N_COARSE,N_FINE", help="FE element counts (default 16,32)")
    p.add_argument("--max-elements", type=int, default=None, metavar="N",
                   help="refine a point's FE mesh (doubling) up to N elements while its estimate does not resolve "
                        "the ROM error (default 32, the FE's round-off floor for omega1)")
    p.add_argument("--preset", default="paper", choices=sorted(presets.PRESETS), help="base parameters")
    ex = p.add_mutually_exclusive_group()
    ex.add_argument("--dask", metavar="local", help="run on a Dask LocalCluster (--jobs workers)")
    ex.add_argument("--scheduler", metavar="ADDRESS", help="run on a running Dask cluster, e.g. tcp://host:8786")
    p.add_argument("--jobs", type=int, default=None, help="local worker processes (default 1)")
    p.add_argument("--no-report", action="store_true", help="no index.html and PNGs (the netCDF files and summary only)")
    add_run_args(p, suppress=True)
    p.set_defaults(func=main)


def main(args) -> int:
    from .. import presets
    from ..sweeps.cli import Terminated, _sigterm_handler
    from ..sweeps.executors import check_executor_args, make_executor
    from .maps import check_map_names
    from .runner import _check_grid, _check_meshes, _check_tol, run_atlas

    names = check_map_names(args.only)
    _check_tol(args.tol)
    _check_meshes(args.meshes)
    grid = _check_grid(args.grid)
    base = presets.get(args.preset)
    from .runner import _specs

    _specs(names, base, args.quick, args.tol, grid, _check_meshes(args.meshes), None, args.max_elements)
    check_executor_args(args.jobs, args.dask, args.scheduler)
    import signal

    previous = _sigterm_handler()
    ex = make_executor(args.jobs, args.dask, args.scheduler)
    try:
        res = run_atlas(args.out, only=names, quick=args.quick, tol=args.tol, grid=grid, base=base,
                        meshes=args.meshes, max_elements=args.max_elements, executor=ex, report=not args.no_report,
                        progress=None if getattr(args, "quiet", False) else sys.stderr)
    except Terminated:
        print("deafm: terminated (SIGTERM); the points done are in the journals, rerun to resume", file=sys.stderr)
        raise
    finally:
        ex.close()
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    if not getattr(args, "quiet", False):
        print(f"deafm atlas: {', '.join(res.maps)} in {res.summary['elapsed_s']:.1f} s; wrote {res.out}/summary.json",
              file=sys.stderr)
    return 0
