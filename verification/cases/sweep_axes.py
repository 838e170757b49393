"""Two-axis sweeps read back by label against direct calls at the same points.

:func:`deafm.sweep` runs a task over the outer product of its axes, one flat point index per run,
and assembles the records into an ``xarray.Dataset`` whose dimensions are the axes. A point
unravelled in the wrong order (C against Fortran order, axes transposed) still fills every cell
with a plausible number -- the sweep "works" -- but labels it with another point's parameters.
Here two small grids of different shapes, 2 x 3 (phi_dc, Z) and 3 x 2 (Z, phi_dc), run serially
(the tasks ``frequencies`` and ``equilibrium`` of the one-mode ROM), and every cell read back with
``ds.sel(phi_dc=..., Z=...)`` is compared with the ROM called directly at that point. The axes
were chosen so that every point differs from every other one (omega1 by 1e-5 .. 1e-2 relative,
the static tip by 2 .. 8x). Same arithmetic on both sides: the comparison is exact but for the
order of operations (bound 1e-12).

Basis: cross-model (the sweep machinery -- grid, executor, journal-free assembly -- against the
model's own verbs; the numbers themselves are verified elsewhere).
"""

from __future__ import annotations

import numpy as np

from deafm import presets

from ..checks import at_most, holds

ID = "sweep-axes"
TITLE = "Two-axis sweeps (2 x 3 and 3 x 2) read back with .sel() against direct ROM calls"
ORDER = 125
COST = 2.0
PHI = [50.0, 100.0]
ZS = [30e-9, 60e-9, 90e-9]
CHECKS = ("frequencies sweep (phi_dc x Z): .sel() vs direct omega1",
          "equilibrium sweep (Z x phi_dc): .sel() vs direct tip", "equilibrium sweep (Z x phi_dc): .sel() vs direct gap",
          "equilibrium sweep (Z x phi_dc): .sel() vs direct stable", "every point ok, dims in the grid's order",
          "range axis 'lo:hi:n': coordinates vs lo + k (hi - lo) / (n - 1)")
#: the range syntax of the sweep grid (deafm sweep --grid phi_dc=0:140:8): n values from lo to hi,
#: both ends included (README, "Sweeps")
RANGE = ("phi_dc", 20.0, 140.0, 7)


def run(ctx):
    import deafm

    res = ctx.result
    ROM = ctx.rom_class()
    base = presets.paper()
    ctx.record_params("base", base)
    with ctx.timer("sweeps"):
        ds1 = deafm.sweep("frequencies", {"phi_dc": PHI, "Z": ZS}, model="rom", options={"k": 1}, progress=None)
        ds2 = deafm.sweep("equilibrium", {"Z": ZS, "phi_dc": PHI}, model="rom", progress=None)
        key, lo, hi, n = RANGE
        ds3 = deafm.sweep("equilibrium", {key: f"{lo:g}:{hi:g}:{n}"}, model="rom", progress=None)
    e_om = e_tip = e_gap = 0.0
    same_stable = True
    rows = []
    with ctx.timer("direct calls"):
        for phi in PHI:
            for Z in ZS:
                rom = ROM(base.replace(phi_dc=phi, Z=Z), n_modes=1)
                om = float(np.real(rom.frequencies(1)[0]))
                eq = rom.equilibrium()
                om_s = float(ds1["omega_re"].sel(phi_dc=phi, Z=Z, mode=1))
                cell = ds2.sel(Z=Z, phi_dc=phi)
                e_om = max(e_om, abs(om_s - om) / abs(om))
                e_tip = max(e_tip, abs(float(cell["tip"]) - eq.tip) / abs(eq.tip))
                e_gap = max(e_gap, abs(float(cell["gap"]) - eq.gap) / abs(eq.gap))
                same_stable &= bool(cell["stable"]) == bool(eq.stable)
                rows.append([phi, Z, om_s, om, float(cell["tip"]), eq.tip])
    note = "same computation on both sides; a mislabelled point is off by >= 1e-5 (omega1) or 2x (tip)"
    res.add(at_most("frequencies sweep (phi_dc x Z): .sel() vs direct omega1", e_om, 1e-12, basis="cross-model",
                    source="ROM(params at the point).frequencies(1)", note=note + "; measured 0"))
    res.add(at_most("equilibrium sweep (Z x phi_dc): .sel() vs direct tip", e_tip, 1e-12, basis="cross-model",
                    source="ROM(params at the point).equilibrium().tip", note=note + "; measured 0"))
    res.add(at_most("equilibrium sweep (Z x phi_dc): .sel() vs direct gap", e_gap, 1e-12, basis="cross-model",
                    source="ROM(params at the point).equilibrium().gap", note="measured 0"))
    res.add(holds("equilibrium sweep (Z x phi_dc): .sel() vs direct stable", same_stable, basis="cross-model",
                  source="ROM(params at the point).equilibrium().stable", note="every cell"))
    ok = (bool(np.all(ds1["status"].values == "ok")) and bool(np.all(ds2["status"].values == "ok"))
          and ds1["omega_re"].dims[:2] == ("phi_dc", "Z") and ds2["tip"].dims == ("Z", "phi_dc")
          and np.array_equal(ds1["Z"].values, ZS) and np.array_equal(ds2["phi_dc"].values, PHI))
    res.add(holds("every point ok, dims in the grid's order", ok, basis="consistency",
                  source="the grids given", note="status 'ok' everywhere; dims and coordinates as given"))
    # the range axis against its closed form (computed here, not by numpy.linspace); its tips against
    # direct calls too, so a coordinate and its value cannot drift apart unseen
    want = [lo + k * (hi - lo) / (n - 1) for k in range(n)]
    got = ds3[key].values
    e_axis = float(np.max(np.abs(got - np.array(want)))) / hi if got.shape == (n,) else float("inf")
    if got.shape == (n,):
        for phi in got[[0, -1]]:
            eq = ROM(base.replace(phi_dc=float(phi)), n_modes=1).equilibrium()
            e_axis = max(e_axis, abs(float(ds3["tip"].sel({key: phi})) - eq.tip) / abs(eq.tip))
    res.add(at_most("range axis 'lo:hi:n': coordinates vs lo + k (hi - lo) / (n - 1)", e_axis, 1e-14,
                    basis="independent", source=f"the grid syntax ({key}={lo:g}:{hi:g}:{n}: n values, both ends "
                                                "included), written out here",
                    note="largest coordinate difference / hi, and the end points' tips against direct calls; "
                         "measured 0 (a dropped end point moves them by (hi - lo)/n)"))
    res.tables.append({"title": "Sweep cells against direct calls",
                       "columns": ["phi_dc (V)", "Z (m)", "omega1 sweep", "omega1 direct", "tip sweep (m)",
                                   "tip direct (m)"], "rows": rows})
    return res
