"""h- and n_modes-convergence of omega1, the static tip and the Fig. 11 contact time, run through
the sweep engine (:mod:`deafm.sweeps`, issue 10), with observed orders.

FE (paper formulation, 100 V, paper parameters): n_elements = 2, 4, 8, 16 (and 32 in the full
variant). ROM: n_modes = 1..5 (1..6). Fig. 11 (100 V DC, 20 V AC, Omega = 5, W0 = 0.000498, contact
at 0.165 nm, docs/reference.md#e10): the first contact, at t ~ 0.075, FE at dt = 1e-4, ROM BDF.
Each grid is one ``deafm.sweep`` call, so the case also exercises the engine end to end.

Orders: the three-grid observed order (Roache, :mod:`verification.gci`) for the FE against the
theory of cubic Hermite elements (order 4 in frequency and static tip); the log-log slope of the
ROM's error against n_modes, with the finest FE value as the reference (no printed rate exists).
"""

from __future__ import annotations

import numpy as np

from deafm.constants import CONTACT_GAP
from deafm.sweeps import sweep

from .. import gci
from ..checks import at_most, close, within
from ._common import paper

ID = "convergence-sweep"
TITLE = "h- and n_modes-convergence of omega1, static tip, Fig. 11 contact time, through the sweep engine"
ORDER = 135
COST = lambda quick: 3.6 if quick else 8.0  # rough run time (s), quick / full: long cases start first (registry.case_cost)
FIG11 = dict(phi_dc=100.0, phi_ac=20.0, Omega=5.0, c=0.0)
CONTACT = CONTACT_GAP
W0 = 0.0004980
_MESHES = {True: [2, 4, 8, 16], False: [2, 4, 8, 16, 32]}
_MODES = {True: [1, 2, 3, 4, 5], False: [1, 2, 3, 4, 5, 6]}
# FE three-grid orders: 4 +- 5x the larger measured deviation (omega1 3.969 quick / 3.981 full:
# 0.031; static tip 3.982 / 4.005: 0.018); was 3.5-4.5 for both
_ORDER_WINDOW = {"omega1 (nondim.)": (3.85, 4.15, "3.969 (quick), 3.981 (full)"),
                 "static tip (m)": (3.9, 4.1, "3.982 (quick), 4.005 (full)")}


def CHECKS(quick):  # noqa: N802 -- the registry's name for the declared checks
    m, k = _MESHES[quick], _MODES[quick]
    grid = f"(n = {m[-3]}, {m[-2]}, {m[-1]})"
    return (f"FE omega1 (nondim.): three-grid observed order {grid}", f"FE static tip (m): three-grid observed order {grid}",
            "FE Fig. 11 contact time: spread of the three finest meshes (relative)",
            "ROM omega1: observed order in n_modes against the finest FE",
            f"ROM omega1 at n_modes = {k[-1]} vs FE at n = {m[-1]}", f"ROM static tip at n_modes = {k[-1]} vs FE at n = {m[-1]}",
            f"ROM Fig. 11 contact time at n_modes = {k[-1]} vs FE at n = {m[-1]}")


def _order3(v):
    """Three-grid observed order of the three finest values, or None when not monotone."""
    try:
        return gci.observed_order(v[-1], v[-2], v[-3])
    except ValueError:
        return None


def run(ctx):
    res = ctx.result
    ctx.fe_class(), ctx.rom_class()  # a missing model fails the case (ImportError)
    p = paper(ctx)
    p11 = paper(ctx, "paper, Fig. 11", **FIG11)
    meshes, modes = _MESHES[ctx.quick], _MODES[ctx.quick]
    sim = {"t_end": 0.1, "W0": W0, "contact_gap": CONTACT}
    with ctx.timer("FE sweeps"):
        fe_f = sweep("frequencies", {"n_elements": meshes}, model="fe", base=p, progress=None)
        fe_e = sweep("equilibrium", {"n_elements": meshes}, model="fe", base=p, progress=None)
        fe_s = sweep("simulate", {"n_elements": meshes[-3:]}, model="fe", base=p11, options=dict(sim, dt=1e-4),
                     progress=None)
    with ctx.timer("ROM sweeps"):
        rom_f = sweep("frequencies", {"n_modes": modes}, model="rom", base=p, progress=None)
        rom_e = sweep("equilibrium", {"n_modes": modes}, model="rom", base=p, progress=None)
        rom_s = sweep("simulate", {"n_modes": modes[-1:] if ctx.quick else modes[2:]}, model="rom", base=p11,
                      options=dict(sim, rtol=1e-8 if ctx.quick else 1e-10, atol=1e-15), progress=None)
    for ds in (fe_f, fe_e, fe_s, rom_f, rom_e, rom_s):
        bad = ds.status.values[ds.status.values != "ok"]
        if bad.size:
            raise RuntimeError(f"sweep points failed: {ds.message.values[ds.status.values != 'ok'].tolist()}")
    om_fe = fe_f.omega_re.sel(mode=1).values
    tip_fe = fe_e.tip.values
    ct_fe = fe_s.contact_time.values
    om_rom = rom_f.omega_re.sel(mode=1).values
    tip_rom = rom_e.tip.values
    ct_rom = rom_s.contact_time.values
    rows = []
    for name, v in (("omega1 (nondim.)", om_fe), ("static tip (m)", tip_fe)):
        p3 = _order3(v)
        # the model refined against itself (the 4 is the theory's, but no exact value is used)
        lo, hi, measured = _ORDER_WINDOW[name]
        res.add(within(f"FE {name}: three-grid observed order (n = {meshes[-3]}, {meshes[-2]}, {meshes[-1]})",
                       np.nan if p3 is None else p3, lo, hi,
                       basis="consistency", source="theory: cubic Hermite elements converge at order 4 in these quantities",
                       note=f"three-grid order: measured {measured}; 4 +- {hi - 4:.2g}, about 5x the larger "
                            "deviation from 4 (was +-0.5)"))
        rows.append([f"FE {name}", *v.tolist(), p3])
    # FE contact time, three finest meshes at the common dt
    spread = float(np.max(np.abs(ct_fe[-3:] / ct_fe[-1] - 1)))
    res.add(at_most("FE Fig. 11 contact time: spread of the three finest meshes (relative)", spread, 1e-4,
                    basis="consistency", source="h-convergence at fixed dt = 1e-4: the time error is common to all meshes",
                    note="measured 4.1e-5 (quick, 4-16 el.), 1.5e-5 (full, 8-32 el.); the order itself is not "
                         "asymptotic, see the text"))
    rows.append(["FE contact time (Fig. 11)", *[None] * (len(meshes) - 3), *ct_fe.tolist(), _order3(ct_fe)])
    # ROM: error against the finest FE value, log-log slope in n_modes
    e_om = np.abs(om_rom / om_fe[-1] - 1)
    e_tip = np.abs(tip_rom / tip_fe[-1] - 1)
    s_om = -gci.slope(np.array(modes[1:], float), e_om[1:])
    # ROM truncation error measured against the converged FE
    res.add(within("ROM omega1: observed order in n_modes against the finest FE", s_om, 3.3, 3.8,
                   basis="cross-model", source="finest FE mesh as reference; algebraic decay of the modal truncation error",
                   note=f"log-log slope over n_modes = {modes[1]}..{modes[-1]}; measured 3.52 (quick), 3.56 "
                        f"(full): a window of +-0.25 about them (was 2.5-5)"))
    res.add(close(f"ROM omega1 at n_modes = {modes[-1]} vs FE at n = {meshes[-1]}", om_rom[-1], om_fe[-1],
                  rtol=1e-5, basis="cross-model", source="the FE of the same PDE (Eq. 19-20), h-converged to ~1e-7",
                  note="measured 1.5e-6 (quick, 5 modes vs 16 el.), 7.5e-7 (full, 6 modes vs 32 el.)"),
                    close(f"ROM static tip at n_modes = {modes[-1]} vs FE at n = {meshes[-1]}", tip_rom[-1], tip_fe[-1],
                  rtol=1e-4, units="m", basis="cross-model", source="the FE of the same PDE, h-converged to ~1e-8",
                  note="measured 3.2e-5 at 5 modes; the ROM tip series is not monotone in n_modes"),
                    close(f"ROM Fig. 11 contact time at n_modes = {modes[-1]} vs FE at n = {meshes[-1]}", ct_rom[-1],
                  ct_fe[-1], rtol=1e-3, basis="cross-model", source="the FE run at dt = 1e-4",
                  note="the FE's dt = 1e-4 time error and the modal truncation: measured 8.2e-5 (quick, 5 modes vs "
                       "16 el.), 1.7e-4 (full, 6 modes vs 32 el.); 1e-3 is 6x the larger (was 2e-3)"))
    rows.append(["ROM omega1 error vs FE", *e_om.tolist(), s_om])
    rows.append(["ROM static tip error vs FE", *e_tip.tolist(), None])
    rows.append(["ROM contact time", *[None] * (len(modes) - len(ct_rom)), *ct_rom.tolist(), None])
    res.tables.append({"title": "FE h-refinement (n_elements) and ROM n_modes, through deafm.sweep",
                       "columns": ["quantity", *[f"#{i + 1}" for i in range(max(len(meshes), len(modes)))],
                                   "observed order"],
                       "rows": rows})
    res.text.append(
        f"FE meshes {meshes}, ROM modes {modes}. The FE contact time at dt = 1e-4 changes by "
        f"{abs(ct_fe[-1] - ct_fe[-2]):.2e} between the two finest meshes; its three-grid order "
        f"({_order3(ct_fe)}) is not asymptotic because the event location inside a step and the time error, "
        "common to all meshes, are of the same size as the spatial error. The single-mode ROM "
        "(n_modes = 1) misses this first approach (it reaches contact later, near t = 0.55): the contact "
        "time is computed from n_modes = 3 on.")
    return res
