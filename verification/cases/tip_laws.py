"""The tip-sample laws beyond the paper (deafm.laws), each through both models: Hertz, Lennard-Jones
and DMT with a Kelvin-Voigt viscous term (the JKR law is not built yet).

References:

* independent -- the exact beam of derivation 4 (no stretching, no voltage: the tip stiffness
  k = 3 EI / L^3 carries the tip force, Z = D + F(D) / k) with each law written in SI from its source
  in :mod:`verification.references` (derivation 9), from the Params fields alone:
  Hertz's indentation delta = (3 P / (4 E* sqrt(R)))^(2/3) of the load P = k (D - Z) the lever
  carries when pressed past contact; the Lennard-Jones equilibria, the roots of Z = D + F(D) / k; the
  static curves against the closed form Z(D) point by point;
* cross-model -- on a periodic orbit through contact under the viscoelastic law (the soft paper
  lever, driven at the holder, stuck in contact), E_ts of the observables against the loop integral
  -oint F d(tip_abs) of the SI law on the orbit's own samples (Fourier derivative);
* consistency -- the energy balance of the same orbit: the work of the drives per cycle against
  E_damp + E_ts (to the HB truncation);
* cross-model -- ROM (4 modes) against the FE (16 elements) on the orbit's E_ts;
* independent -- the Lennard-Jones wall's first frequency against the clamped beam with the tip
  spring of the law's slope at the root (the characteristic equation of derivation 1); Newton's
  observed order 2 in a generalized-alpha step in Kelvin-Voigt contact (the exact tangent with the
  rate terms); each law's array form and scalar fast path against its SI formula.
"""

from __future__ import annotations

import math

import numpy as np

from deafm import presets

from .. import references as ref
from ..checks import at_most, close, within

ID = "tip-laws"
TITLE = "Tip-sample laws beyond the paper: Hertz indentation, Lennard-Jones equilibria, Kelvin-Voigt dissipation (ROM, FE)"
ORDER = 62
COST = 2.0  # rough run time (s), measured 1.8 s in both variants
Z_RANGE = np.array([0.5e-9, 30e-9])
HERTZ_A0 = 5e-9  # Hertz: the surface (contact onset) 5 nm from the undeflected tip, so that
PRESS = (0.5e-9, 2e-9)  # the holder can be this far past contact with Z = a0 - press > 0
LJ_Z = (5e-9, 0.3e-9)
KV = dict(force_law="dmt_kv", eta_v=50.0, Z=1.5e-9)
CHECKS = (
    "Hertz, exact beam (FE): indentation vs (3 P / (4 E* sqrt R))^(2/3), P = k (D - Z)",
    "Hertz, exact beam (ROM, 4 modes): indentation vs (3 P / (4 E* sqrt R))^(2/3)",
    "Hertz, exact beam (FE): static curve, max |Z - Z_closed(D)| / Z",
    "Lennard-Jones, exact beam (FE): equilibrium gap vs the root of Z = D + F(D) / k",
    "Lennard-Jones, exact beam (ROM, 4 modes): equilibrium gap vs the root of Z = D + F(D) / k",
    "Lennard-Jones, exact beam (FE): static curve, max |Z - Z_closed(D)| / Z",
    "Lennard-Jones wall, exact beam (FE, 16 elements): first frequency vs the beam with the tip spring F'(D)",
    "Lennard-Jones wall, exact beam (ROM, 4 modes): first frequency vs the beam with the tip spring F'(D)",
    "Kelvin-Voigt orbit (FE): E_ts vs -oint F d(tip_abs) of the SI law",
    "Kelvin-Voigt orbit (ROM, 4 modes): E_ts vs -oint F d(tip_abs) of the SI law",
    "Kelvin-Voigt orbit (FE): drive work vs E_damp + E_ts per cycle",
    "Kelvin-Voigt orbit: ROM (4 modes) vs FE E_ts",
    "Kelvin-Voigt contact (FE step): Newton's observed order with the rate terms in the tangent",
    "law formulas: Hertz, scalar and array forms (F, F') vs the SI formula",
    "law formulas: Lennard-Jones, scalar and array forms (F, F') vs the SI formula",
    "law formulas: Kelvin-Voigt rate part, scalar and array forms vs the SI formula",
)


def exact_beam(law, **changes):
    base = dict(stretching=False, phi_dc=0.0, phi_ac=0.0, force_law=law, E_star=1e9, Z=30e-9)
    base.update(changes)
    return presets.paper(**base)


def _hertz(ctx, res):
    p0 = exact_beam("hertz", a0=HERTZ_A0)
    ctx.record_params("Hertz exact beam (no stretching, no voltage, E* = 1 GPa, surface at a0 = 5 nm)", p0)
    k = ref.exact_beam_stiffness_si(p0)
    errs = {"FE": 0.0, "ROM": 0.0}
    rows = []
    for press in PRESS:
        p = p0.replace(Z=p0.a0 - press)
        for label, model in (("FE", ctx.fe_class()(p, n_elements=4)), ("ROM", ctx.rom_class()(p, n_modes=4))):
            eq = model.equilibrium()
            D = eq.gap
            delta = ref.hertz_indentation(k * (D - p.Z), p)
            errs[label] = max(errs[label], abs((p.a0 - D) - delta) / delta)
            rows.append([label, press, p.a0 - D, delta])
    src = "Hertz (Johnson 1985, Eq. 4.23) with k = 3 EI / L^3 from the Params fields (references, derivation 9)"
    res.add(at_most(CHECKS[0], errs["FE"], 1e-12, basis="independent", source=src,
                    note="Hermite cubics are exact for a tip point load; measured 9.6e-15"),
            at_most(CHECKS[1], errs["ROM"], 3e-4, basis="independent", source=src,
                    note="the ROM's static tip compliance with 4 modes and the lift (modal truncation of "
                         "a point load, ~n^-3); measured 1.1e-4"))
    with ctx.timer("FE Hertz static curve"):
        sc = ctx.fe_class()(p0.replace(Z=Z_RANGE[1]), n_elements=4).static_curve(Z_RANGE)
    zc = ref.exact_beam_Z_law(sc.delta, p0, lambda D: hertz_force_si(D, p0))
    res.add(at_most(CHECKS[2], float(np.max(np.abs(sc.Z - zc) / sc.Z)), 1e-12, basis="independent", source=src,
                    note="exact elements; corrector tolerance 1e-12 (scaled); measured 5.2e-14"))
    res.tables.append({"title": "Hertz: indentation of the exact beam pressed past contact (m)",
                       "columns": ["model", "Z below a0", "a0 - D", "Hertz delta"], "rows": rows})


def hertz_force_si(D, p):
    return -(4.0 / 3.0) * p.E_star * math.sqrt(p.R) * np.maximum(p.a0 - np.asarray(D, dtype=float), 0.0) ** 1.5


def _lj(ctx, res):
    p0 = exact_beam("lj")
    ctx.record_params("Lennard-Jones exact beam (no stretching, no voltage)", p0)
    errs = {"FE": 0.0, "ROM": 0.0}
    rows = []
    for Z in LJ_Z:
        p = p0.replace(Z=Z)
        roots = ref.exact_beam_equilibria(Z, p, lambda D: ref.lj_force_si(D, p), lambda D: ref.lj_force_si(D, p, 1),
                                          D_lo=0.3 * p.a0)
        for label, model in (("FE", ctx.fe_class()(p, n_elements=4)), ("ROM", ctx.rom_class()(p, n_modes=4))):
            D = model.equilibrium().gap
            stable = [r for r, s in roots if s]
            near = min(stable, key=lambda r: abs(r - D))
            errs[label] = max(errs[label], abs(D - near) / near)
            rows.append([label, Z, D, near, len(roots)])
    src = "Lennard-Jones sphere-plane (Israelachvili Ch. 13) on the exact beam, roots by Brent (references, derivation 9)"
    res.add(at_most(CHECKS[3], errs["FE"], 1e-12, basis="independent", source=src,
                    note="exact elements; measured 1.7e-16"),
            at_most(CHECKS[4], errs["ROM"], 1e-5, basis="independent", source=src,
                    note="the ROM's static tip compliance with 4 modes and the lift; measured 1.6e-6"))
    with ctx.timer("FE Lennard-Jones static curve"):
        sc = ctx.fe_class()(p0, n_elements=4).static_curve(Z_RANGE)
    zc = ref.exact_beam_Z_law(sc.delta, p0, lambda D: ref.lj_force_si(D, p0))
    res.add(at_most(CHECKS[5], float(np.max(np.abs(sc.Z - zc) / sc.Z)), 1e-12, basis="independent", source=src,
                    note="exact elements; the curve runs through the jump-in fold, back to the pull-off fold "
                         "and onto the repulsive wall; measured 2.3e-13"))
    # the wall equilibrium's first frequency: the exact beam with the tip spring of the law's slope
    # there (references derivation 1: k = -F'(D) L^3 / (mu I) in its sign, < 0 a stiffening wall)
    pw = p0.replace(Z=LJ_Z[1])
    roots = ref.exact_beam_equilibria(pw.Z, pw, lambda D: ref.lj_force_si(D, pw), lambda D: ref.lj_force_si(D, pw, 1),
                                      D_lo=0.3 * pw.a0)
    D_wall = min(r for r, s in roots if s)
    k_nd = -float(ref.lj_force_si(D_wall, pw, 1)) * pw.L**3 / (pw.mu * pw.b * pw.d**3 / 12.0)
    om = float(ref.beam_frequencies(1, 0.0, ref.groups(pw).eta, k_nd)[0])
    om_fe = float(np.real(ctx.fe_class()(pw, n_elements=16).frequencies(1)[0]))
    om_rom = float(np.real(ctx.rom_class()(pw, n_modes=4).frequencies(1)[0]))
    fsrc = "characteristic equation of the clamped beam with a tip spring (references derivation 1) at the LJ root"
    res.add(close(CHECKS[6], om_fe, om, rtol=1e-5, basis="independent", source=fsrc,
                  note="FE h^4: measured 4.0e-5 (8 elements), 2.5e-6 (16), 1.6e-7 (32)"),
            close(CHECKS[7], om_rom, om, rtol=2e-3, basis="independent", source=fsrc,
                  note="the wall's spring is stiff (omega1 = 178 against 25.7 free): modal truncation, measured "
                       "8.0e-4 (4 modes), 1.5e-2 (2 modes)"))
    res.tables.append({"title": "Lennard-Jones: equilibrium gaps of the exact beam (m)",
                       "columns": ["model", "Z", "D (model)", "D (nearest stable root)", "roots"], "rows": rows})


def _loop_work_si(orbit, p):
    """-oint F d(tip_abs) (J) of the SI law on the orbit's samples; nondimensional time scaled."""
    L = p.L
    gap = orbit.gap * (L if orbit.params is None else 1.0)
    tip_abs = orbit.tip_abs * (L if orbit.params is None else 1.0)
    N = gap.size
    # the gap rate (m/s) from the Fourier series of the gap over the period (s)
    k = np.fft.rfftfreq(N, 1.0 / N)
    G = np.fft.rfft(gap) * 1j * k
    if N % 2 == 0:
        G[-1] = 0.0
    period_s = orbit.period * p.time_scale
    Ddot = np.fft.irfft(G, N) * (2 * math.pi / period_s)
    F = ref.kv_dmt_force_si(gap, Ddot, p)
    return ref.periodic_loop_work(F, tip_abs) / orbit.subharmonic if hasattr(orbit, "subharmonic") else \
        ref.periodic_loop_work(F, tip_abs)


def _kv(ctx, res, quick):
    p = presets.tapping(**KV)
    ctx.record_params("tapping preset with the Kelvin-Voigt law, stuck in contact at Z = 1.5 nm", p)
    out = {}
    # the variational formulation: its internal forces derive from a potential (in the paper's the
    # voltage is a follower load and the drive work would not balance; docs/reference.md#energy)
    for label, make in (("FE", lambda: ctx.fe_class()(p, n_elements=16, formulation="variational")),
                        ("ROM", lambda: ctx.rom_class()(p, n_modes=4, formulation="variational"))):
        with ctx.timer(f"{label} Kelvin-Voigt orbit"):
            o = make().periodic_orbit(p.Omega, harmonics=7 if quick else 11, n_samples=256)
        ob = o.observables()
        out[label] = (o, ob)
    EJ = ref.joules_per_unit_energy(p)
    e = {lab: abs(ob.E_ts_J - _loop_work_si(o, p)) / abs(_loop_work_si(o, p)) for lab, (o, ob) in out.items()}
    src = "DMT + Kelvin-Voigt in SI (Garcia et al. 2006; references, derivation 9), Fourier loop integral"
    o_fe, ob_fe = out["FE"]
    drive = _drive_work(o_fe) * EJ
    # cross-model, not independent: the reference integrates the SI law over the orbit's own samples,
    # so it would move with a wrong orbit solver (it checks the observables and the law's rate part)
    res.add(at_most(CHECKS[8], e["FE"], 1e-11, basis="cross-model", source=src,
                    note="the same samples, a separate law and loop integral: round-off of the conservative "
                         "part (10^10 x E_ts in F dx) cancelling; measured 2.3e-13"),
            at_most(CHECKS[9], e["ROM"], 1e-11, basis="cross-model", source=src,
                    note="as the FE; measured 8.5e-13"),
            close(CHECKS[10], drive, ob_fe.E_damp_J + ob_fe.E_ts_J, rtol=1e-9, units="J", basis="consistency",
                  source="the FE's own base load and tip force on the HB orbit (variational: conservative "
                         "internal forces)", note="the balance holds to the HB truncation; measured 7.6e-11 (7 harmonics)"),
            close(CHECKS[11], out["ROM"][1].E_ts_J, ob_fe.E_ts_J, rtol=2e-4, units="J", basis="cross-model",
                  source="FE, 16 elements", note="modal truncation in contact; measured 1.9e-5"))
    res.tables.append({"title": "Kelvin-Voigt orbit in contact (J per cycle)",
                       "columns": ["model", "E_ts", "E_damp", "amplitude (m)"],
                       "rows": [[lab, ob.E_ts_J, ob.E_damp_J, ob.amplitude_m] for lab, (o, ob) in out.items()]})


def _newton_order(ctx, res):
    """One generalized-alpha step in Kelvin-Voigt contact from a far first iterate: the observed
    order log(r3/r2) / log(r2/r1) of the residual history, 2 for the exact tangent (its rate terms
    gamma / (beta dt) dFv/dv1 and dFv/dg included), 1 without them."""
    from deafm_fe.alpha import GeneralizedAlpha
    from deafm_fe.banded import BandedLU

    p = presets.tapping(**KV)
    fe = ctx.fe_class()(p, n_elements=8, formulation="variational")
    s = fe.system
    u = fe.equilibrium().u
    v = np.zeros(s.n)
    v[s.tip] = 1e-2  # the tip moving in contact: a far first iterate for the step's Newton
    a = BandedLU(s.M_band).solve(s.applied_force(0.0) - s.internal_force(u))
    ga = GeneralizedAlpha(s, 0.8, newton_tol=1e-15)
    ga.step(0.0, u, v, a, 5e-3)
    r = np.array(ga.last_residuals) / ga.last_residuals[0]
    r = r[r > 1e-13]  # above the round-off floor (measured 7.6e-16 relative)
    # in the asymptotic range only (the previous residual below 1e-2 of the first)
    orders = [math.log(r[k + 1] / r[k]) / math.log(r[k] / r[k - 1]) for k in range(1, len(r) - 1) if r[k - 1] < 1e-2]
    res.add(within(CHECKS[12], min(orders) if orders else float("nan"), 1.8, 2.3,
                   basis="independent", source="Newton's method with the exact Jacobian converges quadratically",
                   note="residuals " + ", ".join(f"{x:.1e}" for x in r) + "; measured order 1.98 (residuals 1, 4.5e-3, 6.2e-5, 1.3e-8) "
                        "(a tangent without the rate terms converges linearly: order ~1)"))


def _formulas(ctx, res):
    """Each law's two forms in the code (the array form: observables, HB batches; the scalar fast
    path: the FE's tip terms and step, the ROM's lift) against its SI formula (references
    derivation 9), in newtons, over gaps on both sides of the onset."""
    ph = exact_beam("hertz", a0=HERTZ_A0)
    pl = exact_beam("lj")
    pk = presets.tapping(**KV)
    F_nd = lambda p: float(ref.force_to_nondim(p, 1.0))  # noqa: E731 -- nondimensional force per newton

    def err(p, si, si1, Ds):
        law, L, u = p.nondim.law, p.L, F_nd(p)
        e = 0.0
        for D in Ds:
            g = D / L
            for F, dF in ((law.force(g, 0), law.force(g, 1)), law.scalar(g)[:2]):
                ref0, ref1 = float(si(D)), float(si1(D))
                e = max(e, abs(F / u - ref0) / max(abs(ref0), 1e-30), abs(dF / u / L - ref1) / max(abs(ref1), 1e-30))
        return e

    Dh = HERTZ_A0 - np.array([1e-10, 0.5e-9, 2e-9])
    e_h = err(ph, lambda D: hertz_force_si(D, ph),
              lambda D: 1.5 * (4.0 / 3.0) * ph.E_star * math.sqrt(ph.R) * math.sqrt(ph.a0 - D), Dh)
    Dl = pl.a0 * np.array([0.6, 0.9, 1.3, 3.0, 20.0])
    e_l = err(pl, lambda D: ref.lj_force_si(D, pl), lambda D: ref.lj_force_si(D, pl, 1), Dl)
    law, L, T, u = pk.nondim.law, pk.L, pk.time_scale, F_nd(pk)
    e_k = 0.0
    for D, Dd in ((0.5 * pk.a0, 2e-3), (-0.5e-9, -1e-2), (2 * pk.a0, 1e-3)):
        want = float(ref.kv_dmt_force_si(D, Dd, pk) - ref.kv_dmt_force_si(D, 0.0, pk))
        gd = Dd * T / L
        for got in (law.rate_scalar(D / L, gd)[0], float(law.rate_force(D / L, gd)[0])):
            e_k = max(e_k, abs(got / u - want) / max(abs(want), 1e-30) if want else abs(got))
    src = "the laws in SI from their sources (references, derivation 9)"
    res.add(at_most(CHECKS[13], e_h, 1e-12, basis="independent", source=src, note="round-off; measured ~1e-15"),
            at_most(CHECKS[14], e_l, 1e-12, basis="independent", source=src, note="round-off; measured ~1e-15"),
            at_most(CHECKS[15], e_k, 1e-12, basis="independent", source=src,
                    note="out of contact both are 0; round-off; measured ~1e-15"))


def _drive_work(orbit):
    """Work per cycle of the drives on the FE orbit (nondimensional): the inertial base load
    Omega^2 y_b (int v dx) . u_t in the holder frame plus the holder's work through the tip force,
    -oint F_ts dy_b (the tip force pulls the moving holder frame): from R = 0 times u_t,
    oint f_base . u_t = E_damp + E_ts + oint F_ts dy_b."""
    from deafm.observables import _orbit_states

    s = orbit.system.system
    U, Ut, _ = _orbit_states(orbit)
    t = np.asarray(orbit.t, dtype=float)
    N = t.size
    dt = orbit.period / N
    yb = s.Y * np.cos(s.Omega * t)
    ybd = -s.Omega * s.Y * np.sin(s.Omega * t)
    base = (s.Omega**2 * yb) * (Ut @ s.base_vector)
    F = np.array([s.tip_terms(U[j], t[j])[1] + s.tip_rate_terms(U[j], Ut[j], t[j])[0] for j in range(N)])
    return float(np.sum(base) * dt - np.sum(F * ybd) * dt)


def run(ctx):
    res = ctx.result
    quick = getattr(ctx, "quick", False)
    _hertz(ctx, res)
    _lj(ctx, res)
    _kv(ctx, res, quick)
    _newton_order(ctx, res)
    _formulas(ctx, res)
    return res
