"""Code verification of the FE by the method of manufactured solutions, both formulations.

Static: w_m(x) = a (1 - cos(pi x / 2)) + b (1 - cos(3 pi x / 2)) satisfies w(0) = w'(0) = 0 and
w''(1) = 0 (cos(pi/2) = cos(3 pi/2) = 0), so the natural moment condition holds without a hook. The
distributed load follows from the strong form (docs/reference.md#manufactured-solutions, both formulations share it)

    s = eta w'''' - beta1 w'^2 w'' + beta2 V w''

and the tip load P from each formulation's natural shear condition (the FE hook adds P to the
right-hand side of (eta1 + eta2) w'''(1) = ...):

    paper:        P = -eta w'''(1) - eta3 / (Z - w(1))^2
    variational:  P = -eta w'''(1) + (beta1/3) w'(1)^3 - beta2 V w'(1) - eta3 / (Z - w(1))^2.

Every nonlinear term is active (stretching, voltage at 100 V, van der Waals). Errors in L2, H1 and
H2 (semi)norms by composite Gauss quadrature per element, and at the tip, on meshes of 4..32
elements; observed orders are log-log slopes between the finest meshes. Theory for cubic Hermite
elements: 4, 3, 2, and >= 4 at the nodes (the tip).

Transient: w_m(x, t) = w_m(x) cos(nu t) with the load s + w_tt + c w_t (c = 0.1) and a varying
voltage (Phi_ac = 20 V, Omega = 5); generalized-alpha with rho_inf = 1 is second order in dt.
"""

from __future__ import annotations

import math

import numpy as np

from deafm import presets
from deafm.shapes import gauss_legendre

from ..checks import at_least, within

ID = "mms"
TITLE = "Manufactured solutions: FE observed orders in space (L2, H1, H2, tip) and time, both formulations"
ORDER = 120
A, B = 2e-4, 0.5e-4
K1, K3 = math.pi / 2, 3 * math.pi / 2
NU = 30.0
CHECKS = tuple(c.format(f) for f in ("paper", "variational") for c in (
    "static L2 order ({})", "static H1 order ({})", "static H2 order ({})", "static tip-value order ({})")) + (
    "transient tip order in dt (paper)", "transient tip order in dt (variational)")


def w_m(x, k=0):
    """k-th derivative of the manufactured static shape."""
    x = np.asarray(x, dtype=float)
    if k == 0:
        return A * (1 - np.cos(K1 * x)) + B * (1 - np.cos(K3 * x))
    # d^k/dx^k of -cos(K x) is -K^k cos(K x + k pi/2)
    return -(A * K1**k * np.cos(K1 * x + k * math.pi / 2) + B * K3**k * np.cos(K3 * x + k * math.pi / 2))


def loads(nd, formulation, V_of_t, time_factor=lambda t: 1.0, time_dd=lambda t: 0.0, time_d=lambda t: 0.0):
    """(s(x, t), P(t)) for w = w_m(x) T(t): strong form and natural condition of the formulation."""
    eta, b1, b2, e3, Z, c = nd.eta, nd.beta1, nd.beta2, nd.eta3, nd.Z, nd.c

    def s(x, t):
        T = time_factor(t)
        w1, w2, w4 = T * w_m(x, 1), T * w_m(x, 2), T * w_m(x, 4)
        return (eta * w4 - b1 * w1**2 * w2 + b2 * V_of_t(t) * w2
                + (time_dd(t) + c * time_d(t)) * w_m(x))

    def P(t):
        T = time_factor(t)
        tip, d1, d3 = T * w_m(1.0), T * w_m(1.0, 1), T * w_m(1.0, 3)
        out = -eta * d3 - e3 / (Z - tip) ** 2
        if formulation == "variational":
            out += b1 / 3 * d1**3 - b2 * V_of_t(t) * d1
        return float(out)

    return s, P


def errors(fe, u, scale_t=1.0):
    """(L2, H1, H2, tip) errors of the FE field against T * w_m."""
    nodes = np.asarray(fe.nodes)
    xg, wg = gauss_legendre(6)
    x = (nodes[:-1, None] + np.diff(nodes)[:, None] * xg[None, :]).ravel()
    w = (np.diff(nodes)[:, None] * wg[None, :]).ravel()
    out = []
    for k in range(3):
        e = fe.deflection(x, u=u, k=k) - scale_t * w_m(x, k)
        out.append(math.sqrt(np.sum(w * e * e)))
    out.append(abs(float(fe.deflection(np.array([1.0]), u=u)[0]) - scale_t * float(w_m(1.0))))
    return out


def slope(h, e):
    return float(np.polyfit(np.log(h[-2:]), np.log(e[-2:]), 1)[0])


def run(ctx):
    res = ctx.result
    BeamFE = ctx.fe_class()
    p = presets.paper()
    ctx.record_params("paper", p)
    nd = p.nondim
    meshes = [4, 8, 16] if ctx.quick else [4, 8, 16, 32]
    # theory +- 0.04: measured 3.9935 / 2.9947 / 1.9946 (quick, 8-16 el.) and 3.9984 / 2.9987 / 1.9987
    # (full, 16-32 el.), both formulations; the pre-asymptotic deficit 6.5e-3 (quick) is the larger,
    # the window 6x it (was +-0.3)
    windows = {"L2": (3.96, 4.04), "H1": (2.96, 3.04), "H2": (1.96, 2.04)}
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    for ia, form in enumerate(("paper", "variational")):
        s, P = loads(nd, form, lambda t: nd.V_DC)
        errs = []
        for n in meshes:
            with ctx.timer("static MMS solves"):
                fe = BeamFE(p, n_elements=n, formulation=form, load=s, tip_load=P)
                eq = fe.equilibrium(tol=1e-15)  # default 1e-12 leaves a ~1e-11 floor in the tip
            errs.append(errors(fe, eq.u))
        errs = np.array(errs)
        h = 1.0 / np.array(meshes, dtype=float)
        for j, name in enumerate(("L2", "H1", "H2")):
            res.add(within(f"static {name} order ({form})", slope(h, errs[:, j]), *windows[name], basis="independent",
                           source=f"cubic Hermite interpolation theory: order {4 - j} in {name}",
                           note="slope between the two finest meshes; measured within 6.5e-3 (quick) and 1.6e-3 "
                                "(full) of the theory: +-0.04 (was +-0.3)"))
        tip_order = slope(h, errs[:, 3])
        res.add(at_least(f"static tip-value order ({form})", tip_order, 3.95, basis="independent",
                         source="Hermite cubics: nodal values converge at least at order 4",
                         note="Newton to 1e-15 so that the tip error (1e-13 at 32 elements) stays above round-off; "
                              "measured 3.9998 / 3.9946 (quick, paper / variational), 4.0003 / 4.0016 (full): "
                              "3.95 allows 9x the largest deficit, 5.4e-3 (was 3.7)"))
        res.tables.append({"title": f"Static MMS errors ({form})", "columns": ["n_elements", "L2", "H1", "H2", "tip"],
                           "rows": [[n, *e] for n, e in zip(meshes, errs)]})
        for j, name in enumerate(("L2", "H1", "H2", "tip")):
            line, = axes[ia].loglog(h, errs[:, j], "o-", label=name)
            order = (4, 3, 2, 4)[j]  # theoretical slope, drawn through the coarsest point
            axes[ia].loglog(h, errs[0, j] * (h / h[0]) ** order, ls="--", lw=0.6, color=line.get_color())
        axes[ia].set_title(f"static MMS, {form} (dashed: slopes 4, 3, 2, 4)", fontsize=9)
        axes[ia].set_xlabel("h = 1 / n_elements")
        axes[ia].set_ylabel("error norm (nondimensional)")
        axes[ia].set_xticks(h, [f"1/{n}" for n in meshes])
        axes[ia].minorticks_off()
        axes[ia].legend(fontsize=7)
    # transient MMS
    pt = presets.paper(c=0.1, phi_ac=20.0, Omega=5.0)
    ndt = pt.nondim
    dts = [0.01, 0.005, 0.0025] if ctx.quick else [0.01, 0.005, 0.0025, 0.00125]
    t_end = 0.5
    for form in ("paper", "variational"):
        s, P = loads(ndt, form, lambda t: float(ndt.voltage(t)), lambda t: math.cos(NU * t),
                     lambda t: -NU**2 * math.cos(NU * t), lambda t: -NU * math.sin(NU * t))
        fe = BeamFE(pt, n_elements=16, formulation=form, load=s, tip_load=P)
        et = []
        for dt in dts:
            with ctx.timer("transient MMS runs"):
                tr = fe.simulate(t_end, dt=dt, w0=lambda x: w_m(x), w0dot=lambda x: 0.0 * x, energy=False)
            if tr.status != 0:
                raise RuntimeError(f"transient MMS run ({form}, dt = {dt}) ended with status {tr.status}: {tr.message}")
            if tr.info.get("dt_min", dt) != dt:
                raise RuntimeError(f"transient MMS run ({form}, dt = {dt}) cut its steps down to {tr.info['dt_min']}")
            tip_exact = float(w_m(1.0)) * np.cos(NU * tr.t) * pt.L
            et.append(float(np.max(np.abs(tr.tip - tip_exact))))
        order = float(np.polyfit(np.log(dts), np.log(et), 1)[0])  # fit over every dt, 0.01 included
        res.add(within(f"transient tip order in dt ({form})", order, 1.9, 2.1, basis="independent",
                       source="generalized-alpha (Chung & Hulbert 1993): second order",
                       note="16 elements keep the spatial error (~1e-13 m at the tip) far below the temporal one; "
                            "fit over every dt: measured 2.019 / 2.027 (quick, paper / variational), 1.998 / 2.036 "
                            "(full): +-0.1 is 2.8x the largest deviation (was +-0.2)"))
        res.tables.append({"title": f"Transient MMS: max tip error over 0 <= t <= {t_end} ({form}), metres",
                           "columns": ["dt", "error"], "rows": [[d, e] for d, e in zip(dts, et)]})
        line, = axes[2].loglog(dts, et, "o-", label=form)
        d = np.array(dts)
        axes[2].loglog(d, et[0] * (d / d[0]) ** 2, ls="--", lw=0.6, color=line.get_color())
    axes[2].set_title("transient MMS tip error (dashed: slope 2)", fontsize=9)
    axes[2].set_xlabel("dt (nondimensional)")
    axes[2].set_ylabel("max tip error (m)")
    axes[2].set_xticks(dts, [f"{d:g}" for d in dts])
    axes[2].minorticks_off()
    axes[2].legend(fontsize=7)
    fig.tight_layout()
    ctx.save_figure(fig, "orders")
    res.text.append("Manufactured solutions exercise every term of both weak forms (stretching, voltage, van der "
                    "Waals tip force, damping, time-varying voltage) through the FE's load and tip-load hooks.")
    return res
