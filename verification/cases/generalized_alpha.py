"""The FE time integrator (generalized-alpha, Chung & Hulbert 1993) at rho_inf = 0.5, 0.8 and 1.

(a) One-step amplification. On the linear beam (no stretching, no voltage, no tip force: H = 0)
the FE's semi-discrete system is M u'' + c M u' + K u = 0, and one step of
:class:`deafm_fe.alpha.GeneralizedAlpha` maps the span of a mode phi (K phi = w^2 M phi,
phi^T M phi = 1) onto itself. Stepping the three states (phi, 0, 0), (0, phi, 0), (0, 0, phi)
and projecting with phi^T M gives the FE's 3 x 3 amplification matrix on that mode (both the
compiled step and the numpy one, the larger error counts); its spectral
radius and its characteristic-polynomial invariants (trace, principal minors, determinant) are
compared with the closed form of :func:`verification.references.generalized_alpha_amplification`
(Chung & Hulbert 1993, derived there from the balance and Newmark's updates) at the same
Omega h = w dt, from the resolved Omega h = 0.1 to the unresolved 1e4 (rho -> rho_inf). The
closed form depends on the mode only through w dt, so an FE stiffness error cannot move the
comparison: the check sees the integrator alone. Undamped (c = 0) and damped (xi = c / (2 w) = 0.05).

(b) Manufactured solution (the transient MMS of :mod:`verification.cases.mms`: every nonlinear
term active, load and tip-load hooks) at rho_inf = 0.5 and 0.8: the observed order in dt, a log-log
fit over dt = 0.01, 0.005, 0.0025 (quick) or down to 0.00125 (full), is 2 for every rho_inf.

alpha_m and alpha_f swapped is invisible at rho_inf = 1 (both 1/2) but not at 0.5 or 0.8: gamma and
beta follow the swapped pair, the scheme leaves the stable region alpha_m <= alpha_f <= 1/2 and the
spectral radius exceeds 1 (2.0 at rho_inf = 0.5, Omega h = 1e4; the MMS order falls to 0.2).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sl

from deafm import presets

from .. import references as ref
from ..checks import at_most, within
from .mms import NU, loads, w_m

ID = "generalized-alpha"
TITLE = "Generalized-alpha at rho_inf = 0.5, 0.8, 1: amplification matrix against Chung & Hulbert, MMS order in dt"
ORDER = 121
COST = 2.0
RHOS = (0.5, 0.8, 1.0)
MMS_RHOS = (0.5, 0.8)
OMEGA_H = (0.1, 1.0, 3.0, 30.0, 1e4)
XI = 0.05
CHECKS = tuple(f"{what} (rho_inf = {r}, {d})" for r in RHOS for d in ("undamped", f"xi = {XI}")
               for what in ("spectral radius", "amplification invariants")) + tuple(
    f"MMS tip order in dt (rho_inf = {r})" for r in MMS_RHOS) + (
    "compiled vs numpy step under the AC voltage, 200 steps (rho_inf = 0.8)",)


def first_mode(fe):
    """(phi, w, M): the first mode of the FE's linear system K phi = w^2 M phi, phi^T M phi = 1."""
    s = fe.system
    M = s.M.toarray()
    K = s.layout.to_dense(s.linear_band(0.0))
    w2, Phi = sl.eigh(K, M)
    return Phi[:, 0], math.sqrt(w2[0]), M


def fe_amplification(fe, rho_inf, omega_h, compiled=None):
    """{Omega h: (A, w, dt)}: the FE integrator's 3 x 3 amplification matrix on the first mode at
    each w dt = Omega h in ``omega_h``, in the state (x, v, a) of the modal coordinate
    x = phi^T M u; ``compiled`` False selects the numpy step, None the default (the compiled one
    where numba is present). One integrator object serves every step size."""
    from deafm_fe.alpha import GeneralizedAlpha

    s = fe.system
    phi, w, M = first_mode(fe)
    ga = GeneralizedAlpha(s, rho_inf, newton_tol=1e-13)
    if compiled is not None:
        ga.compiled = ga.compiled and compiled
    z = np.zeros(s.n)
    out = {}
    for Oh in omega_h:
        dt = Oh / w
        A = np.empty((3, 3))
        for j in range(3):
            state = [phi if k == j else z for k in range(3)]
            A[:, j] = [phi @ (M @ x) for x in ga.step(0.0, *state, dt)[:3]]
        out[Oh] = (A, w, dt)
    return out


def compiled_vs_numpy(fe, rho_inf=0.8, n_steps=200, dt=2e-3):
    """(compiled used, max |du| / max |u|, max |dv| / max |v|) after ``n_steps`` steps of the FE's
    generalized-alpha from the same deflected state (0.1 mm of the first mode's shape) by the
    compiled step and by the numpy step. The MMS above checks the numpy step's order with load
    hooks, which the compiled step does not take; this holds the compiled step to it on the
    full nonlinear system under the AC voltage (the stretching, the vdW tip, V(t))."""
    from deafm_fe.alpha import GeneralizedAlpha

    s = fe.system
    phi, _, _ = first_mode(fe)
    phi = phi / np.max(np.abs(phi))
    out = []
    for compiled in (True, False):
        ga = GeneralizedAlpha(s, rho_inf, newton_tol=1e-13)
        ga.compiled = ga.compiled and compiled
        used = ga.compiled
        u, v, a = 1e-4 * phi, np.zeros(s.n), np.zeros(s.n)
        for k in range(n_steps):
            u, v, a = ga.step(k * dt, u, v, a, dt)[:3]
        out.append((used, u, v))
    (used, u1, v1), (_, u0, v0) = out
    return used, float(np.max(np.abs(u1 - u0)) / np.max(np.abs(u0))), \
        float(np.max(np.abs(v1 - v0)) / np.max(np.abs(v0)))


def run(ctx):
    res = ctx.result
    BeamFE = ctx.fe_class()
    rows = []
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
    for damped in (False, True):
        label = f"xi = {XI}" if damped else "undamped"
        p0 = presets.paper(H=0.0, stretching=False, phi_dc=0.0, c=0.0)
        fe0 = BeamFE(p0, n_elements=4)
        if damped:  # c = 2 xi w on the first mode
            w1 = first_mode(fe0)[1]
            p = presets.paper(H=0.0, stretching=False, phi_dc=0.0, c=2.0 * XI * w1)
            fe = BeamFE(p, n_elements=4)
        else:
            p, fe = p0, fe0
        ctx.record_params(f"linear beam ({label})", p)
        for r in RHOS:
            rad_err, inv_err = 0.0, 0.0
            for path in (None, False):
                with ctx.timer("amplification matrices"):
                    mats = fe_amplification(fe, r, OMEGA_H, compiled=path)
                for Oh, (A, w, dt) in mats.items():
                    xi = p.nondim.c / (2.0 * w)
                    # the FE matrix in the scaled state (x, dt v, dt^2 a) of the closed form
                    S = np.diag([1.0, dt, dt * dt])
                    A_fe = S @ A @ np.linalg.inv(S)
                    A_ref = ref.generalized_alpha_amplification(r, Oh, xi)
                    rho_fe = float(max(abs(np.linalg.eigvals(A_fe))))
                    rho_ref = float(max(abs(np.linalg.eigvals(A_ref))))
                    rad_err = max(rad_err, abs(rho_fe - rho_ref) / rho_ref)
                    inv_err = max(inv_err, float(np.max(np.abs(ref.amplification_invariants(A_fe)
                                                               - ref.amplification_invariants(A_ref)))))
                    if path is None:
                        rows.append([r, label, Oh, rho_fe, rho_ref])
            res.add(at_most(f"spectral radius (rho_inf = {r}, {label})", rad_err, 5e-9, basis="independent",
                            source="Chung & Hulbert (1993): eigenvalues of the amplification matrix "
                                   "(references.generalized_alpha_amplification)",
                            note="largest relative error over Omega h = 0.1 .. 1e4; measured <= 9.1e-10, at "
                                 "Omega h = 1e4 where the three roots nearly coincide (a triple root at "
                                 "-rho_inf in the limit) and amplify the 1e-12 round-off of the projection"))
            res.add(at_most(f"amplification invariants (rho_inf = {r}, {label})", inv_err, 1e-11,
                            basis="independent",
                            source="trace, principal minors and determinant of the closed-form matrix",
                            note="largest absolute difference over Omega h = 0.1 .. 1e4 (invariants O(1)); "
                                 "measured <= 1.1e-12"))
        sub = [row for row in rows if row[1] == label]
        for r in RHOS:
            o = [row[2] for row in sub if row[0] == r]
            axes[0].semilogx(o, [row[3] for row in sub if row[0] == r], "o" if not damped else "s",
                             mfc="none", label=f"FE, rho_inf = {r}, {label}")
    grid = np.logspace(-1, 4, 120)
    for r in RHOS:
        axes[0].semilogx(grid, [max(abs(np.linalg.eigvals(ref.generalized_alpha_amplification(r, o))))
                                for o in grid], "k-", lw=0.6)
    axes[0].set_xlabel("Omega h = w dt")
    axes[0].set_ylabel("spectral radius")
    axes[0].set_title("one-step spectral radius (lines: Chung & Hulbert)", fontsize=9)
    axes[0].legend(fontsize=6)
    res.tables.append({"title": "Spectral radius of one step on the first mode",
                       "columns": ["rho_inf", "damping", "Omega h", "FE", "closed form"], "rows": rows})
    # (b) manufactured solution
    pt = presets.paper(c=0.1, phi_ac=20.0, Omega=5.0)
    ctx.record_params("MMS", pt)
    ndt = pt.nondim
    dts = [0.01, 0.005, 0.0025] if ctx.quick else [0.01, 0.005, 0.0025, 0.00125]
    t_end = 0.5
    s, P = loads(ndt, "paper", lambda t: float(ndt.voltage(t)), lambda t: math.cos(NU * t),
                 lambda t: -NU**2 * math.cos(NU * t), lambda t: -NU * math.sin(NU * t))
    fe = BeamFE(pt, n_elements=8, formulation="paper", load=s, tip_load=P)
    for r in MMS_RHOS:
        et = []
        for dt in dts:
            with ctx.timer("MMS runs"):
                tr = fe.simulate(t_end, dt=dt, rho_inf=r, w0=lambda x: w_m(x), w0dot=lambda x: 0.0 * x,
                                 energy=False)
            if tr.status != 0 or tr.info.get("dt_min", dt) != dt:
                # a run that stops early (event, step cuts) has no error to fit: the order check
                # fails (non-finite value) and the text says why
                res.text.append(f"MMS run at rho_inf = {r}, dt = {dt} ended with status {tr.status} "
                                f"(dt_min {tr.info.get('dt_min')}): {tr.message}")
                et.append(math.nan)
                continue
            tip_exact = float(w_m(1.0)) * np.cos(NU * tr.t) * pt.L
            et.append(float(np.max(np.abs(tr.tip - tip_exact))))
        order = float(np.polyfit(np.log(dts), np.log(et), 1)[0]) if np.all(np.isfinite(et)) else math.nan
        res.add(within(f"MMS tip order in dt (rho_inf = {r})", order, 1.9, 2.1, basis="independent",
                       source="generalized-alpha is second order for every rho_inf (Chung & Hulbert 1993)",
                       note="log-log fit over every dt; measured 2.04 (0.5) and 2.06 (0.8) in quick mode; "
                            "8 elements keep the spatial error (1e-12 m) below the temporal one (6e-11 m)"))
        res.tables.append({"title": f"MMS max tip error, rho_inf = {r} (m)", "columns": ["dt", "error"],
                           "rows": [[d, e] for d, e in zip(dts, et)]})
        axes[1].loglog(dts, et, "o-", label=f"rho_inf = {r}")
    d = np.array(dts)
    axes[1].loglog(d, et[0] * (d / d[0]) ** 2, "k--", lw=0.6, label="slope 2")
    axes[1].set_xlabel("dt")
    axes[1].set_ylabel("max tip error (m)")
    axes[1].set_title("transient MMS", fontsize=9)
    axes[1].legend(fontsize=7)
    # (c) the compiled step against the numpy step under the AC voltage (near resonance)
    pc = presets.paper(c=0.1, phi_ac=20.0, Omega=41.0)
    ctx.record_params("compiled vs numpy", pc)
    with ctx.timer("compiled vs numpy"):
        used, du, dv = compiled_vs_numpy(BeamFE(pc, n_elements=8))
    res.add(at_most("compiled vs numpy step under the AC voltage, 200 steps (rho_inf = 0.8)", max(du, dv), 3e-11,
                    basis="cross-model",
                    source="the numpy step of deafm_fe.alpha (second order by the MMS above): one algorithm, "
                           "two implementations",
                    note=f"largest relative state difference after 200 steps of dt = 2e-3 at 20 V AC, Omega = 41; "
                         f"measured 1.2e-12 (u), 5.4e-12 (v): Newton's 1e-13 tolerance carried over 200 steps "
                         f"(the AC voltage read at the step's start instead of t_(n+1-alpha_f) gives 1.4e-4); "
                         f"compiled step {'used' if used else 'not available (numba absent): numpy against itself'}"))
    fig.tight_layout()
    ctx.save_figure(fig, "amplification")
    res.text.append("The amplification matrix is measured on the FE's own first mode, so the comparison "
                    "with the closed form depends only on the integrator: at rho_inf = 1 it is the "
                    "trapezoidal rule (unit modulus), below 1 the high-frequency limit is rho_inf.")
    return res
