"""The tip-sample laws beyond the paper (deafm.laws), each through both models: Hertz, Lennard-Jones
and DMT with a Kelvin-Voigt viscous term (the JKR law is not built yet).

References:

* independent -- the exact beam of derivation 4 (no stretching, no voltage: the tip stiffness
  k = 3 EI / L^3 carries the tip force, Z = D + F(D) / k) with each law written in SI from its source
  in :mod:`verification.references` (derivation 9), from the Params fields alone:
  Hertz's indentation delta = (3 P / (4 E* sqrt(R)))^(2/3) of the load P = k (D - Z) the lever
  carries when pressed past contact; the Lennard-Jones equilibria, the roots of Z = D + F(D) / k; the
  static curves against the closed form Z(D) point by point;
* independent -- on a periodic orbit through contact under the viscoelastic law (the soft paper
  lever, driven at the holder, stuck in contact), E_ts of the observables against the loop integral
  -oint F d(tip_abs) of the SI law on the orbit's own samples (Fourier derivative);
* consistency -- the energy balance of the same orbit: the work of the drives per cycle against
  E_damp + E_ts (to the HB truncation);
* cross-model -- ROM (4 modes) against the FE (16 elements) on the orbit's E_ts.
"""

from __future__ import annotations

import math

import numpy as np

from deafm import presets

from .. import references as ref
from ..checks import at_most, close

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
    "Kelvin-Voigt orbit (FE): E_ts vs -oint F d(tip_abs) of the SI law",
    "Kelvin-Voigt orbit (ROM, 4 modes): E_ts vs -oint F d(tip_abs) of the SI law",
    "Kelvin-Voigt orbit (FE): drive work vs E_damp + E_ts per cycle",
    "Kelvin-Voigt orbit: ROM (4 modes) vs FE E_ts",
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
    res.add(at_most(CHECKS[6], e["FE"], 1e-11, basis="independent", source=src,
                    note="the same samples, a separate law and loop integral: round-off of the conservative "
                         "part (10^10 x E_ts in F dx) cancelling; measured 2.3e-13"),
            at_most(CHECKS[7], e["ROM"], 1e-11, basis="independent", source=src,
                    note="as the FE; measured 8.5e-13"),
            close(CHECKS[8], drive, ob_fe.E_damp_J + ob_fe.E_ts_J, rtol=1e-9, units="J", basis="consistency",
                  source="the FE's own base load and tip force on the HB orbit (variational: conservative "
                         "internal forces)", note="the balance holds to the HB truncation; measured 7.6e-11 (7 harmonics)"),
            close(CHECKS[9], out["ROM"][1].E_ts_J, ob_fe.E_ts_J, rtol=2e-4, units="J", basis="cross-model",
                  source="FE, 16 elements", note="modal truncation in contact; measured 1.9e-5"))
    res.tables.append({"title": "Kelvin-Voigt orbit in contact (J per cycle)",
                       "columns": ["model", "E_ts", "E_damp", "amplitude (m)"],
                       "rows": [[lab, ob.E_ts_J, ob.E_damp_J, ob.amplitude_m] for lab, (o, ob) in out.items()]})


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
    return res
