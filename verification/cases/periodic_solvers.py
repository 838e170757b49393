"""Periodic orbits by two solvers, Floquet multipliers by two methods, and a brute-force check.

* Harmonic balance (HB, alternating frequency/time, exact nonlinear terms) converging in the number
  of harmonics H, against shooting (Gauss collocation with the monodromy matrix) on the same orbit:
  the ROM (one mode, full model) and the FE (both in the variational formulation).
* Floquet multipliers: Hill's method on the HB orbit against the monodromy matrix of shooting.
* Brute force: stepped frequency sweeps integrated in time to steady state (ROM: LSODA,
  ``ROM.simulate``; FE: generalized-alpha, ``BeamFE.simulate``), each station started from the
  previous one's final state at phase 0. The case is the principal parametric tongue of the
  variational formulation (hardening) with c = 1 and phi_ac = 40 V: a stable period-doubled branch
  grows from the tongue's lower edge and ends at a fold next to the sample, after which the only
  attractor is contact. The sweeps' steady states must land on the stable HB branch, and the runs
  must jump (to contact) between the stations that bracket the continued fold (up) and the tongue's
  upper period-doubling edge (down from above the tongue).

References: the other solver (HB vs shooting), the other stability method (Hill vs monodromy), time
integration by a different integrator (LSODA / generalized-alpha vs HB continuation).
"""

from __future__ import annotations

import math

import numpy as np

from ..checks import close, holds, within
from ._common import finish, paper
from ._periodic import BRUTE, fe_station, hb_coefficients, pd_child, rom_station

ID = "periodic-solvers"
TITLE = "Periodic orbits: HB vs shooting, Hill vs monodromy, brute-force sweeps vs continuation (ROM and FE)"
ORDER = 150
COST = lambda quick: 5.0 if quick else 74.0  # rough run time (s), quick / full: long cases start first (registry.case_cost)
FORM = "variational"
SEED = 2e-5  # modal perturbation of the static state at the first station (tip ~1 nm)


def _H(quick):
    return [5, 9, 13] if quick else [5, 7, 9, 11, 13, 15]


def _stations(quick, model="ROM"):
    """Omega of the stations of each sweep: up (from the perturbed static state, then each from the
    previous), down (from the last up station on the branch), from above (ROM: at rest at the static
    state above the tongue, then from the perturbed static state just inside it)."""
    if quick:
        return {"up": [74.8, 75.6], "down": [], "from-above": []}
    if model == "FE":
        return {"up": [74.8, 75.2, 75.6], "down": [74.5], "from-above": []}
    return {"up": [74.3, 74.8, 75.2, 75.6], "down": [74.7, 74.2], "from-above": [78.0, 77.4]}


def _fe_n(quick):
    return 8 if quick else 16


def CHECKS(quick):
    H = _H(quick)
    out = ["ROM HB converges in H (successive amplitude changes fall)",
           f"ROM HB (H = {H[-1]}) vs shooting: tip amplitude",
           "ROM Hill (HB orbit) vs shooting monodromy: multipliers",
           f"FE HB vs shooting: tip amplitude ({_fe_n(quick)} elements)",
           "FE Hill vs monodromy: first-mode multipliers near -1"]
    models = ("ROM",) if quick else ("ROM", "FE")
    for m in models:
        st = _stations(quick, m)
        for Om in st["up"][:-1] + st["down"]:
            out.append(f"{m} time-domain sweep, Omega = {Om:g}: steady amplitude vs stable HB orbit")
        out.append(f"{m} up sweep: the jump to contact brackets the continued fold")
        if st["from-above"] and m == "ROM":
            out.append(f"{m} sweep from above: trivial, then the jump at the tongue's upper edge")
    return tuple(out)


def solvers(ctx, res, rom, orbit_guess):
    """HB in H vs shooting and Hill vs monodromy for the ROM orbit near ``orbit_guess``."""
    Om = orbit_guess.Omega
    Hs = _H(ctx.quick)
    amps, orbits = [], []
    with ctx.timer("ROM HB in H and shooting"):
        for H in Hs:
            o = rom.periodic_orbit(Om, harmonics=H, subharmonic=2, guess=orbit_guess, stability="hill")
            amps.append(o.amplitude)
            orbits.append(o)
        sh = rom.periodic_orbit(Om, subharmonic=2, method="shooting", guess=orbits[-1], n_steps=256)
    d = np.abs(np.diff(amps))
    res.add(holds("ROM HB converges in H (successive amplitude changes fall)",
                  bool(np.all(d[1:] <= d[:-1]) and d[-1] < 1e-9 * amps[-1]), basis="consistency",
                  source="spectral convergence of HB for an analytic orbit",
                  note="changes " + ", ".join(f"{x:.2e}" for x in d / amps[-1]) + " (relative)"))
    res.add(close(f"ROM HB (H = {Hs[-1]}) vs shooting: tip amplitude", orbits[-1].amplitude, sh.amplitude,
                  rtol=1e-10, basis="cross-model", units="m",
                  source="shooting (3-stage Gauss, 256 steps per 2T, Newton on the period map)",
                  note="measured 1.6e-11 (quick, H = 13: HB truncation) and 2.7e-12 (full, H = 15); 1e-10 is "
                       "6x the larger (was the issue 8 bar 1e-8)"))
    mh = np.sort_complex(orbits[-1].multipliers)
    ms = np.sort_complex(sh.multipliers)
    # measured 2.7e-14..3.0e-14 (quick), 1.7e-14..4.1e-14 (full, run to run) on multipliers of modulus 0.92: 1e-12 is
    # kept as the round-off floor of two eigenvalue problems (a LAPACK build may move the last
    # digits of the Hill exponents, which exp(lambda 2T) passes on); was 1e-6
    res.add(close("ROM Hill (HB orbit) vs shooting monodromy: multipliers", float(np.max(np.abs(mh - ms))), 0.0,
                  atol=1e-12, basis="cross-model",
                  source="eigenvalues of the shooting monodromy matrix",
                  note=f"Hill |mu| = {np.abs(mh).round(8).tolist()}; stable orbit (|mu| < 1); measured 3e-14 "
                       "(quick), 4.1e-14 (full): 1e-12 is a round-off floor (was 1e-6)"))
    res.tables.append({"title": f"ROM orbit at Omega = {Om:.6g} (subharmonic 2): HB in H vs shooting",
                       "columns": ["solver", "tip amplitude (m)", "|mu|max"],
                       "rows": [[f"HB H = {H}", a, float(np.max(np.abs(o.multipliers)))]
                                for H, a, o in zip(Hs, amps, orbits)]
                               + [["shooting (256 steps)", sh.amplitude, float(np.max(np.abs(sh.multipliers)))]]})


def fe_solvers(ctx, res, fe, fe_orbit):
    """FE: HB vs shooting on ``fe_orbit``; Hill vs monodromy at Omega = 2 omega1 (c = 0.1, 20 V)."""
    n = fe.n_elements
    with ctx.timer("FE HB and shooting"):
        sh = fe.periodic_orbit(fe_orbit.Omega, subharmonic=fe_orbit.info["subharmonic"], method="shooting",
                               guess=fe_orbit, n_steps=128)
    # two different checks (the name carries the mesh): quick, the trivial orbit at H = 5 (measured
    # 1.2e-10); full, the period-doubled orbit at H = 7 (1.0e-7, its HB truncation). The quick
    # orbit's amplitude (4.4e-12 m) rides on a static deflection ~300x larger, to which both Newton
    # solvers converge (1e-11 of |x|): its last ~3e-9 are solver precision, and the value itself
    # moved by 4.8e-9 between numpy 2.0.2 / scipy 1.13.1 and numpy 2.4.6 / scipy 1.17.1. rtol 2e-8
    # (quick: 4x that floor) and 5e-7 (full: 5x its truncation)
    res.add(close(f"FE HB vs shooting: tip amplitude ({n} elements)", fe_orbit.amplitude, sh.amplitude,
                  rtol=2e-8 if ctx.quick else 5e-7,
                  basis="cross-model", units="m", source="FE shooting (3-stage Gauss, 128 steps per period)",
                  note=f"HB with H = {fe_orbit.info['harmonics']}, orbit at Omega = {fe_orbit.Omega:.6g}, amplitude "
                       f"{fe_orbit.amplitude:.4g} m; measured 1.2e-10 (quick: trivial orbit, H = 5) and 1.0e-7 (full: "
                       "period-doubled orbit, H = 7 truncation); rtol 2e-8 (quick: 4x the Newton floor of an amplitude "
                       "300x below the static deflection; the value moves 4.8e-9 across numpy/scipy versions) and "
                       "5e-7 (full), was the issue 8 bar 1e-6 in both"))
    p = paper(ctx, "periodic-solvers Floquet", c=0.1, phi_ac=20.0)
    BeamFE = ctx.fe_class()
    # paper BC here: in the variational one a Hill exponent of an unresolved high mode also falls
    # near -1 and the pair is not the first mode's
    f2 = BeamFE(p, n_elements=n, formulation="paper")
    Om = 2.0 * float(BeamFE(p.replace(phi_ac=0.0), n_elements=n, formulation="paper").frequencies(1)[0].real)
    with ctx.timer("FE Hill vs monodromy"):
        hill = f2.periodic_orbit(Om, harmonics=3, stability="hill")
        mono = f2.periodic_orbit(Om, harmonics=3, stability="monodromy", n_steps=256)
    mh = np.sort_complex(hill.multipliers[np.argsort(np.abs(hill.multipliers + 1))[:2]])
    mm = np.sort_complex(mono.multipliers[np.argsort(np.abs(mono.multipliers + 1))[:2]])
    res.add(close("FE Hill vs monodromy: first-mode multipliers near -1", float(np.max(np.abs(mh - mm))), 0.0,
                  atol=3e-9, basis="cross-model",
                  source="monodromy of the variational equation (Gauss, 256 steps) along the same HB orbit",
                  note=f"paper BC, trivial orbit at Omega = 2 omega1 = {Om:.6g} inside the tongue (c = 0.1, 20 V): "
                       f"mu = {np.round(mh, 6).tolist()}; the mesh's unresolved high modes are left out; measured "
                       "2.8e-11..4.2e-11 (quick, 8 el.), 2.9e-10..3.6e-10 (full, 16 el.; it varies from run to run at "
                       "round-off): 3e-9 is 8x the largest (was 1e-6)"))


def sweep(ctx, res, label, station, hb_at, fold, pd_hi, stations, first_state, next_state, static_state):
    """Run the stations; compare steady amplitudes with the HB orbit there; check the jumps."""
    rows = []
    st = first_state
    last_on = None
    jump_at = None
    for Om in stations["up"]:
        with ctx.timer(f"{label} brute force"):
            r = station(Om, st)
        rows.append(["up", Om, r["amplitude"], r["periods"], r["contact"]])
        if r["contact"]:
            jump_at = Om
            break
        orb = hb_at(Om, r)
        last_orbit = orb
        rows[-1].append(orb.amplitude)
        res.add(close(f"{label} time-domain sweep, Omega = {Om:g}: steady amplitude vs stable HB orbit",
                      r["amplitude"], orb.amplitude, rtol=_STATION_RTOL[label], basis="cross-model",
                      units="m", source=f"HB orbit (subharmonic 2) at this Omega, stable = {orb.stable}",
                      note=_note(label, r)))
        last_on = Om
        st = next_state(r)
        up_state = st
    if callable(fold):  # continued from the last orbit on the branch
        fold = fold(last_orbit)
    res.add(holds(f"{label} up sweep: the jump to contact brackets the continued fold",
                  last_on is not None and jump_at is not None and last_on < fold < jump_at, basis="cross-model",
                  source="fold of the continued HB branch",
                  note=f"last station on the branch {last_on}, contact at {jump_at}, fold at Omega = {fold:.6g}"))
    st = up_state
    for Om in stations["down"]:
        with ctx.timer(f"{label} brute force"):
            r = station(Om, st)
        orb = hb_at(Om, r) if not r["contact"] else None
        rows.append(["down", Om, r["amplitude"], r["periods"], r["contact"], orb.amplitude if orb else None])
        res.add(close(f"{label} time-domain sweep, Omega = {Om:g}: steady amplitude vs stable HB orbit",
                      r["amplitude"], orb.amplitude if orb else float("nan"), rtol=_STATION_RTOL[label],
                      basis="cross-model", units="m", source="HB orbit (subharmonic 2) at this Omega",
                      note=_note(label, r)))
        if r["contact"]:
            break
        st = next_state(r)
    if stations["from-above"] and label == "ROM":
        Om0, Om1 = stations["from-above"]
        with ctx.timer(f"{label} brute force"):
            # at rest at the static state: the trivial response (amplitude 2e-16 in units of L), run
            # with atol 1e-22 (the stations' 1e-14 is 50x that amplitude: it was resolved by luck,
            # 2.1e-5 then 7.2e-4 from HB when the integrator's steps moved) until a chunk changes it
            # by < 1e-6
            r0 = station(Om0, static_state, change=1e-6, atol=1e-22)
            # restarted from the perturbed static state: the trivial state of the previous station
            # carries no period-2T content to grow from
            r1 = station(Om1, first_state) if not r0["contact"] else None
        triv = hb_at(Om0, None)
        rows.append(["from above", Om0, r0["amplitude"], r0["periods"], r0["contact"], triv.amplitude])
        if r1 is not None:
            rows.append(["from above", Om1, r1["amplitude"], r1["periods"], r1["contact"], None])
        ok = (not r0["contact"] and abs(r0["amplitude"] / triv.amplitude - 1) < _FROM_ABOVE_RTOL and r1 is not None
              and r1["contact"] and Om1 < pd_hi < Om0)
        res.add(holds(f"{label} sweep from above: trivial, then the jump at the tongue's upper edge", ok,
                      basis="cross-model", source="trivial HB orbit (period T) and the period-doubling point "
                                                  "of the continued trivial branch",
                      note=f"Omega = {Om0:g}: amplitude {r0['amplitude']:.4g} m vs trivial HB {triv.amplitude:.4g} m "
                           f"(rel. {abs(r0['amplitude'] / triv.amplitude - 1):.1e}, within {_FROM_ABOVE_RTOL:g}: the "
                           f"transient from rest decays at c/2 over the station's periods); Omega = {Om1:g}: "
                           f"contact = {r1['contact'] if r1 else None}; upper edge at {pd_hi:.6g}"))
    res.tables.append({"title": f"{label} stepped sweeps (time integration to steady state)",
                       "columns": ["sweep", "Omega", "steady amplitude (m)", "periods", "contact",
                                   "HB amplitude (m)"], "rows": rows})
    return fold


# steady amplitude vs HB: measured (full) ROM 1.9e-5..1.6e-3 (the largest at 74.7, down sweep, where
# the slow flow decays slowest), quick 8.5e-5; FE 5.2e-4..1.3e-3 (74.5): 5e-3 is 3x the ROM's and 4x the
# FE's worst (the FE's was 1e-2, 7.8x; its predicted step error alone is up to 2.5e-3)
_STATION_RTOL = {"ROM": 5e-3, "FE": 5e-3}
# the trivial response above the tongue, reached from rest (400 periods at most, until a chunk of 25
# changes it by < 1e-6): the station's amplitude is the half peak-to-peak of 200 samples a period,
# which reads a peak that falls between samples low by up to (pi / 200)^2 / 2 = 1.2e-4; measured
# 1.06e-4 below the trivial HB orbit with LSODA, BDF and Radau at rtol 1e-10..1e-12 (agreeing to
# 1e-8 among themselves), so 2.5e-4 is twice the sampling bound (1e-4 was below it; it passed at
# 2.1e-5 after 275 periods before the ROM's equations were rewritten, and failed at 7.2e-4 after
# 200 periods with the stations' 2e-4 chunk criterion afterwards)
_FROM_ABOVE_RTOL = 2.5e-4


def _note(label, r):
    rom = ("LSODA rtol 1e-10, chunks of 25 periods until the amplitude changes < 2e-4; slow-flow decay "
           "at c/2 is oscillatory, so the last chunk is within ~1e-3 (measured 1.9e-5..1.6e-3)")
    fe = ("generalized-alpha at T/200: period error (omega h)^2 / 12 = 2e-5 shifts the response by "
          "dA/dOmega * 0.0015, up to 2.5e-3 of the amplitude near the tongue's edge (measured 5.2e-4..1.3e-3; "
          "7.5e-3..1e-2 at T/100); chunks as for the ROM; rtol 5e-3 (was 1e-2)")
    return f"{rom if label == 'ROM' else fe}; {r['periods']} periods"


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    BeamFE = ctx.fe_class()
    p = paper(ctx, "brute force (variational, c = 1, phi_ac = 40 V)", **BRUTE)
    rom = ROM(p, n_modes=1, formulation=FORM)
    with ctx.timer("ROM continuation"):
        # H = 9: near the fold the orbit passes within ~1 nm of the sample, and with H = 7 the branch
        # misses the fold altogether (it runs on past 75.8)
        # quick: twice the arclength step (28 + 89 points instead of 52 + 141; the bifurcation and the
        # child's fold land on the same Omega to 1e-8, both being located by bisection, not by the step)
        br = rom.frequency_response((73.8, 75.8 if ctx.quick else 78.2), harmonics=9, max_points=400,
                                    ds_max=0.04 if ctx.quick else 0.02)
    pds = [b.Omega for b in br.bifurcations if b.kind == "period-doubling"]
    child = pd_child(br)
    fold = min(b.Omega for b in child.bifurcations if b.kind == "fold")
    stations = _stations(ctx.quick)

    def hb_rom(Om, r):
        if r is None:  # trivial orbit
            return rom.periodic_orbit(Om, harmonics=5)
        i = int(np.argmin(np.where(child.stable, np.abs(child.Omega - Om), np.inf)))
        return rom.periodic_orbit(Om, harmonics=9, subharmonic=2, guess=child.orbits[i])

    roms = {}

    def rom_at(Om):
        if Om not in roms:
            roms[Om] = ROM(p.replace(Omega=Om), n_modes=1, formulation=FORM)
        return roms[Om]

    W_s = rom.equilibrium().u
    # LSODA (ODEPACK's Adams/BDF switch): the same steady states as scipy's BDF to 2e-6 (BDF at
    # rtol 1e-7 against LSODA at 1e-10, at 74.8), five times as fast per station here
    sweep(ctx, res, "ROM", lambda Om, s, **kw: rom_station(rom_at, Om, *s, rtol=1e-10, method="LSODA", **kw),
          hb_rom, fold, pds[-1],
          stations, (W_s + SEED, np.zeros(1)), lambda r: (r["W"] + 0.0, r["Wd"]), (W_s, np.zeros(1)))
    # ROM solvers on the orbit at 74.8
    g = hb_rom(74.8, True)
    solvers(ctx, res, rom, g)
    n = _fe_n(ctx.quick)
    fe = BeamFE(p, n_elements=n, formulation=FORM)
    fe_fold = None
    if not ctx.quick:
        fes = {}

        def fe_at(Om):
            if Om not in fes:
                fes[Om] = BeamFE(p.replace(Omega=Om), n_elements=n, formulation=FORM)
            return fes[Om]

        fe_orbits = {}

        def hb_fe(Om, r):
            if r is None:
                return fe.periodic_orbit(Om, harmonics=3)
            o = fe.periodic_orbit(Om, harmonics=7, subharmonic=2, guess=hb_coefficients(r["U2"], 7))
            fe_orbits[Om] = o
            return o

        s0 = float(W_s[0] + SEED)
        fe_pd_hi = float("nan")  # the sweep from above is run on the ROM only

        def station_fe(Om, s):
            return fe_station(fe_at, Om, s, steps=200)

        def fe_fold_from(o):
            with ctx.timer("FE continuation to the fold"):
                fb = fe.frequency_response((o.Omega - 0.02, o.Omega + 0.6), harmonics=7, subharmonic=2, start=o,
                                           max_points=30, ds_max=0.05, switch=False)
            folds = [b.Omega for b in fb.bifurcations if b.kind == "fold"]
            return folds[0] if folds else float("nan")

        fe_fold = sweep(ctx, res, "FE", station_fe, hb_fe, fe_fold_from, fe_pd_hi, _stations(False, "FE"), s0,
                        lambda r: r["state"], None)
        fe_orbit = fe_orbits[74.8]
    else:
        Om1 = float(BeamFE(p.replace(phi_ac=0.0, c=0.1), n_elements=n, formulation=FORM).frequencies(1)[0].real)
        fe_orbit = BeamFE(p.replace(c=0.1, phi_ac=20.0), n_elements=n, formulation=FORM).periodic_orbit(
            Om1, harmonics=5)
        fe = BeamFE(p.replace(c=0.1, phi_ac=20.0), n_elements=n, formulation=FORM)
    fe_solvers(ctx, res, fe, fe_orbit)
    # figure: branch, stable solid / unstable dashed, sweep stations
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    br.plot(ax, label="ROM trivial branch (HB, H = 9)")
    child.plot(ax, label="ROM period-doubled branch")
    for t in res.tables:
        if "stepped sweeps" not in t["title"]:
            continue
        lab = t["title"].split()[0]
        for row in t["rows"]:
            sweep_kind, Om, a, _, contact = row[:5]
            mk = {"up": ">", "down": "<", "from above": "v"}[sweep_kind]
            y = 60.0 if contact else a * 1e9
            ax.plot([Om], [y], mk, color="C3" if lab == "ROM" else "C2", ms=7,
                    mfc="none" if contact else None)
    ax.axhline(p.Z * 1e9, color="0.5", lw=0.6, ls=":")
    ax.text(ax.get_xlim()[0], p.Z * 1e9, " sample (Z)", fontsize=7, va="bottom")
    ax.legend(fontsize=7, loc="center right")
    finish(ctx, fig, "sweeps", "Variational BC, c = 1, 40 V: HB continuation (solid stable, dashed unstable);\n"
                               "time-domain sweep stations (ROM red, FE green; open markers at Z: contact)")
    res.text.append(f"ROM (one mode, {FORM}): tongue edges (period doubling) at Omega = "
                    + ", ".join(f"{x:.6g}" for x in pds) + f"; the period-doubled branch is stable up to the fold "
                    f"at Omega = {fold:.6g} ({[b.amplitude for b in child.bifurcations if b.kind == 'fold'][0] * 1e9:.3g} nm)"
                    + (f"; FE fold at {fe_fold:.6g}" if fe_fold is not None else "")
                    + ". Past the fold the response runs to the sample: the jump of an up sweep is to contact.")
    return res
