"""Linear frequencies versus DC voltage, and the critical voltage of each formulation.

References (derived in :mod:`verification.references`): the exact characteristic equation of the
clamped-free beam eta w'''' + P w'' = omega^2 w, P = beta2 V, with the linearised van der Waals
tip spring k = 2 eta3 / Z^3 and each formulation's end conditions; Euler's divergence load and
Beck's flutter load of that beam (and the printed 20.05 of Beck 1952 / Timoshenko & Gere 1961).
Compared: the FE (both formulations, first three frequencies), the single-mode ROM omega0 (Eq. 37),
and the FE's critical voltage with its kind. (The references themselves -- Euler's pi^2/4, Beck's
printed 20.05 -- are tested in tests/verification/test_verify_references.py: checks of the suite's
own code, which cannot catch a bug in src/, are not counted here.)
"""

from __future__ import annotations

import math

import numpy as np

from ..checks import close, holds
from ..references import beam_frequencies, beck_flutter_load, euler_critical_load
from ._common import finish, linear_loads, paper
from ._common import worst as _worst

ID = "linear-frequencies"
TITLE = "Linear frequencies vs DC voltage: FE and ROM against the exact characteristic equations"
ORDER = 70
FORMS = ("paper", "variational")


def _n_el(quick):
    return 16 if quick else 32


def CHECKS(quick):
    n = _n_el(quick)
    return (tuple(f"FE first 3 frequencies, worst rel. error ({f}, {n} el.)" for f in FORMS)
            + tuple(f"ROM omega0 (1 mode) vs exact first frequency, worst for phi_dc <= 100 V ({f})" for f in FORMS)
            + tuple(c.format(f, k) for f, k in (("variational", "divergence"), ("paper", "flutter"))
                    for c in ("FE critical voltage ({})", "FE instability kind ({}) is {}")))


def _phi_for_load(P, p):
    """DC voltage (V) at which beta2 V_DC = P, since V_DC is proportional to phi_dc^2."""
    nd = p.nondim
    return p.phi_dc * math.sqrt(P / (nd.beta2 * nd.V_DC))


def compute_frequencies(ctx, p0, k):
    """Exact, ROM and FE frequencies for both formulations over the voltages; the table rows and the
    worst relative errors."""
    ROM, BeamFE = ctx.rom_class(), ctx.fe_class()
    voltages = [0.0, 100.0, 250.0] if ctx.quick else [0.0, 50.0, 100.0, 150.0, 200.0, 250.0]
    n_el = _n_el(ctx.quick)
    rows, worst = [], {}
    for form in FORMS:
        for phi in voltages:
            p = p0.replace(phi_dc=phi)
            nd = p.nondim
            with ctx.timer("exact characteristic equation"):
                ex = beam_frequencies(3, nd.beta2 * nd.V_DC, nd.eta, k, form)
            om_rom = ROM(p, formulation=form).coefficients.omega0
            if phi <= 100.0:  # the paper's operating range
                worst[(form, "rom")] = _worst(worst.get((form, "rom"), 0.0), abs(om_rom / ex[0] - 1))
            with ctx.timer("FE frequencies"):
                om = np.real(np.real_if_close(BeamFE(p, n_elements=n_el, formulation=form).frequencies(3)))
            worst[(form, "fe")] = _worst(worst.get((form, "fe"), 0.0), float(np.max(np.abs(om / ex - 1))))
            rows.append([form, phi, *ex, om_rom, *om])
    return rows, worst


def add_frequency_checks(res, n_el, worst):
    # FE at n elements: cubic Hermite frequency error ~ C (beta_n h)^4, measured 4e-5 for the third
    # mode at 16 elements (2.5e-6 at 32): the tolerance follows that order with a factor ~2 margin
    fe_tol = 1e-4 if n_el == 16 else 6e-6
    for form in FORMS:
        res.add(close(f"FE first 3 frequencies, worst rel. error ({form}, {n_el} el.)", worst[(form, "fe")],
                      0.0, atol=fe_tol, basis="independent",
                      source="exact characteristic equation (references.beam_frequencies)",
                      note="Hermite cubics: O(h^4) frequency error, ~4e-5 (mode 3, 16 el.), ~2.5e-6 (32 el.)"))
    for form in FORMS:
        res.add(close(f"ROM omega0 (1 mode) vs exact first frequency, worst for phi_dc <= 100 V ({form})",
                      worst[(form, "rom")], 0.0, atol=1e-3, basis="independent", source="exact characteristic equation",
                      note="single-mode Galerkin truncation: 1.5e-4 (paper) and 5.6e-4 (variational) at 100 V; "
                           "it grows towards the critical load (table), where one clamped-free mode is a poor "
                           "buckling shape"))


def critical(ctx, res, p0, k):
    """Exact critical loads (Euler, Beck) and the FE's critical voltage and kind against them."""
    nd0 = p0.nondim
    with ctx.timer("exact critical loads"):
        Pe = euler_critical_load(nd0.eta, k)
        Pb, _ = beck_flutter_load(nd0.eta, k)
    phi_e, phi_b = _phi_for_load(Pe, p0), _phi_for_load(Pb, p0)
    crit_rows = [["variational", "divergence (Euler)", Pe / nd0.eta, phi_e],
                 ["paper", "flutter (Beck)", Pb / nd0.eta, phi_b]]
    for form, phi_ref, kind, tol, why in (
            ("variational", phi_e, "divergence", 1e-3,
             "the FE follows the deflected equilibrium (van der Waals preload amplified near the "
             "critical load, with stretching); the reference linearises about w = 0; measured 2e-4"),
            ("paper", phi_b, "flutter", 2e-5,
             "FE bisection to 1e-6 plus O(h^4) discretisation; measured 4.9e-7 (full, 32 el.), 5.3e-6 (quick, "
             "16 el.): 2e-5 is 4x the larger (was 1e-4)")):
        with ctx.timer("FE critical voltage"):
            cv = ctx.fe_class()(p0, n_elements=_n_el(ctx.quick), formulation=form).critical_voltage()
        res.add(close(f"FE critical voltage ({form})", cv.phi_dc, phi_ref, rtol=tol, units="V", basis="independent",
                      source="exact critical load of the linear beam with tip spring (references)", note=why),
                holds(f"FE instability kind ({form}) is {kind}", cv.kind == kind, basis="independent",
                      source="Euler (conservative) vs Beck (follower load) theory",
                      note="qualitative: a frequency to zero vs two frequencies merging"))
        crit_rows.append([form, f"FE: {cv.kind}", None, float(cv.phi_dc)])
    res.tables.append({"title": "Critical DC voltage", "columns": ["formulation", "kind", "P/eta", "phi_dc (V)"],
                       "rows": crit_rows})
    res.departures["BC"] = (
        f"Exact beam: the paper's end condition makes the voltage a follower load -- no divergence, flutter "
        f"at P/eta = {Pb / nd0.eta:.4f} (phi_dc = {phi_b:.1f} V); the variational one an Euler load -- "
        f"divergence at P/eta = {Pe / nd0.eta:.5f} (phi_dc = {phi_e:.1f} V). At 100 V the first frequency "
        f"rises with voltage in the paper formulation and falls in the variational one (table).")
    return phi_e, phi_b


def plot(ctx, p0, k, rows, phi_e, phi_b):
    import matplotlib.pyplot as plt

    nd0 = p0.nondim
    phis = np.linspace(0.0, 0.97 * phi_e, 25 if ctx.quick else 60)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for form, style in (("paper", "-"), ("variational", "--")):
        om1 = [beam_frequencies(1, p0.replace(phi_dc=v).nondim.beta2 * p0.replace(phi_dc=v).nondim.V_DC,
                                nd0.eta, k, form)[0] for v in phis]
        ax.plot(phis, om1, style, label=f"exact, {form}")
    for form, mk in (("paper", "o"), ("variational", "s")):
        sel = [r for r in rows if r[0] == form]
        ax.plot([r[1] for r in sel], [r[5] for r in sel], mk, mfc="none", label=f"ROM omega0, {form}")
        ax.plot([r[1] for r in sel], [r[6] for r in sel], "x", label=f"FE, {form}")
    ax.set_xlabel("Phi_dc (V)")
    ax.set_ylabel("omega1 (nondimensional)")
    ax.legend(fontsize=7)
    finish(ctx, fig, "omega1-vs-voltage", f"First frequency vs DC voltage (FE: {_n_el(ctx.quick)} elements)\n"
                                          f"variational BC: divergence at {phi_e:.0f} V; paper BC: flutter at {phi_b:.0f} V")


def run(ctx):
    res = ctx.result
    p0 = paper(ctx)
    _, k, _ = linear_loads(p0.nondim)
    n_el = _n_el(ctx.quick)
    rows, worst = compute_frequencies(ctx, p0, k)
    add_frequency_checks(res, n_el, worst)
    res.tables.append({"title": f"Nondimensional frequencies (FE with {n_el} elements)",
                       "columns": ["formulation", "phi_dc (V)", "exact omega1", "exact omega2", "exact omega3",
                                   "ROM omega0", "FE omega1", "FE omega2", "FE omega3"], "rows": rows})
    phi_e, phi_b = critical(ctx, res, p0, k)
    plot(ctx, p0, k, rows, phi_e, phi_b)
    return res
