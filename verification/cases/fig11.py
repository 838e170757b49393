"""Fig. 11: the two initial conditions W(0) = 0.0004980 and 0.0004982 (Phi_dc = 100 V, Phi_ac = 20 V,
Omega = 5, c = 0): the paper's 'instability' is the tip reaching the sample (docs/reference.md#e10).

Every run stops at a stated contact distance (default 0.165 nm, docs/reference.md#e10) with a contact event.
Checks (all of basis 'consistency': no independent reference exists for the contact times): each
run ends in a contact event; smaller contact distances give later contacts (the attraction is
singular at zero gap, so the last approach is a fall); the FE beside the ROM. (The event's gap is
not checked against the contact distance: the solvers set it to that distance, an identity.) The threshold amplitude between 'no
contact within the window' and 'contact' is located by bisection for the ROM (full variant).
"""

from __future__ import annotations

import numpy as np

from deafm import presets

from ..checks import holds

ID = "fig11"
TITLE = "Fig. 11: two initial conditions, the contact event and the contact distance used"
ORDER = 110
W0S = (0.0004980, 0.0004982)
CONTACT = 0.165e-9


def _gaps(quick):
    return (0.3e-9, CONTACT) if quick else (0.3e-9, CONTACT, 0.1e-9)


def CHECKS(quick):
    return (tuple(f"{m} W0 = {W0}: run ends in a contact event" for m in ("ROM", "FE") for W0 in W0S)
            + ("ROM: contact time increases as the contact distance decreases ("
               + ", ".join(f"{g * 1e9:g}" for g in _gaps(quick)) + " nm)",))


def _contact(tr) -> bool:
    return tr.status == 1 and tr.event is not None and tr.event.kind == "contact"


def compute_rom(ctx, p, rom):
    """ROM runs: the paper's two W0 at the stated contact distance, and W0S[0] at other distances."""
    rtol = 1e-8 if ctx.quick else 1e-10
    runs, rows, times = {}, [], []
    for W0 in W0S:
        with ctx.timer("ROM runs"):
            runs[W0] = tr = rom.simulate(10.0, W0=W0, Wdot0=0.0, rtol=rtol, atol=1e-15, contact_gap=CONTACT)
        if tr.event is not None:
            rows.append(["ROM", W0, CONTACT, tr.event.t, p.to_seconds(tr.event.t)])
    for cg in _gaps(ctx.quick):
        with ctx.timer("ROM runs"):
            tr = rom.simulate(10.0, W0=W0S[0], Wdot0=0.0, rtol=rtol, atol=1e-15, contact_gap=cg)
        times.append(tr.event.t if tr.event is not None else np.inf)
        rows.append(["ROM", W0S[0], cg, times[-1], p.to_seconds(times[-1])])
    return runs, rows, times


def threshold(ctx, res, rom):
    """Full variant: the ROM's threshold W0 for contact within t = 1 (about 6.5 periods), by bisection."""
    lo, hi = 3e-4, W0S[0]
    with ctx.timer("ROM threshold bisection"):
        for _ in range(14):
            mid = 0.5 * (lo + hi)
            tr = rom.simulate(1.0, W0=mid, Wdot0=0.0, rtol=1e-9, atol=1e-15, contact_gap=CONTACT)
            lo, hi = (lo, mid) if tr.status == 1 else (mid, hi)
    res.text.append(f"ROM threshold for contact within t = 1 (bisection, 14 steps): W0* in [{lo:.9f}, {hi:.9f}], "
                    "below both of the paper's values.")
    res.tables.append({"title": "ROM contact threshold (t <= 1)", "columns": ["W0 no contact", "W0 contact"],
                       "rows": [[lo, hi]]})


def compute_fe(ctx, p, rows):
    fe = ctx.fe_class()(p, n_elements=8)
    fe_runs = {}
    for W0 in W0S:
        with ctx.timer("FE runs"):
            # default dt (T1/100): the step that crosses the contact distance is cut and the event
            # located inside it (event time within 1.4e-3 relative of dt = 1e-4, tests/fe)
            fe_runs[W0] = tf = fe.simulate(1.0, W0=W0, contact_gap=CONTACT)
        if tf.event is not None:
            rows.append([f"FE (8 el., dt {tf.info['dt']:.3g})", W0, CONTACT, tf.event.t, p.to_seconds(tf.event.t)])
    return fe_runs


def add_checks(res, ctx, runs, fe_runs, times):
    for W0, tr in runs.items():
        res.add(holds(f"ROM W0 = {W0}: run ends in a contact event", _contact(tr), basis="consistency",
                      source="docs/reference.md#e10 (the instability is contact)", note="status 1 and Event(kind='contact')"))
    for W0, tf in fe_runs.items():
        res.add(holds(f"FE W0 = {W0}: run ends in a contact event", _contact(tf), basis="consistency",
                      source="docs/reference.md#e10",
                      note=f"status {tf.status}: {tf.message or (tf.event.message if tf.event else '')}"))
    res.add(holds(CHECKS(ctx.quick)[-1], bool(np.all(np.diff(times) > 0)), basis="consistency",
                  source="monotonicity of the approach (gap decreasing to contact)",
                  note=f"contact times {', '.join(f'{x:.6f}' for x in times)}"))


def plot(ctx, runs, fe_runs):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
    for ax, log in zip(axes, (False, True)):
        for W0, tr in runs.items():
            ax.plot(tr.t, tr.gap * 1e9, lw=0.8, label=f"ROM, W0 = {W0}")
        for W0, tf in fe_runs.items():
            ax.plot(tf.t, tf.gap * 1e9, lw=0.8, ls=":", label=f"FE (8 el.), W0 = {W0}")
        ax.axhline(CONTACT * 1e9, color="r", lw=0.6, ls="--", label=f"contact distance {CONTACT * 1e9:g} nm")
        ax.set_xlabel("t (nondimensional)")
        ax.set_ylabel("gap Z - w(L) (nm)")
        if log:
            ax.set_yscale("log")
            ax.set_title("log scale: the closest approaches", fontsize=9)
        else:
            ax.set_title("gap until the contact event", fontsize=9)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="lower center", ncol=5, fontsize=7, frameon=False)
    fig.suptitle("Fig. 11: tip-sample gap for the paper's two initial conditions "
                 "(Phi_dc = 100 V, Phi_ac = 20 V, Omega = 5, c = 0); runs end at contact", fontsize=9)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    ctx.save_figure(fig, "gap")


def describe(res, ctx, runs, fe_runs, times):
    fe_t = [tf.event.t for tf in fe_runs.values() if tf.event is not None]
    gaps = _gaps(ctx.quick)
    t1, t2 = (runs[w].event.t if runs[w].event else np.nan for w in W0S)
    fe_txt = (f" The FE (8 elements, default dt = T1/100) reaches contact already at t = {min(fe_t):.5f}, on the first "
              f"approach (about half a period), while the single-mode ROM's first approach stays above "
              f"{CONTACT * 1e9:.3f} nm (it passes 0.3 nm at t = {times[0]:.5f}): the PDE's tip comes closer "
              "than one mode allows, so the single-mode ROM overstates the margin to contact." if fe_t else "")
    res.text.append(
        f"Contact distance used: {CONTACT * 1e9:.3f} nm (gap Z - w(L)). Both of the paper's initial conditions reach "
        f"it in the single-mode ROM, at t = {t1:.6f} and {t2:.6f}: the 'instability' is the tip falling onto the "
        f"sample, and in this model it occurs for both values, which the paper separates.{fe_txt}")
    res.departures["E10"] = (
        f"Contact at {CONTACT * 1e9:.3f} nm: ROM W0 = 0.0004980 at t = {t1:.6f}, W0 = 0.0004982 at t = {t2:.6f}"
        + (f"; FE at t = {min(fe_t):.5f} (first approach)" if fe_t else "")
        + ". Changing the contact distance to " + " / ".join(f"{g * 1e9:g}" for g in gaps) + " nm gives ROM "
        "contact times " + " / ".join(f"{x:.6f}" for x in times) + ": the closest approaches of successive swings lie between 0.1 and 0.3 nm, "
        "so which swing counts as 'the instability' depends on the distance chosen -- it must be stated.")


def run(ctx):
    res = ctx.result
    p = presets.paper(phi_dc=100.0, phi_ac=20.0, Omega=5.0, c=0.0)
    ctx.record_params("paper, Fig. 11", p)
    rom = ctx.rom_class()(p)
    runs, rows, times = compute_rom(ctx, p, rom)
    if not ctx.quick:
        threshold(ctx, res, rom)
    fe_runs = compute_fe(ctx, p, rows)
    add_checks(res, ctx, runs, fe_runs, times)
    res.tables.append({"title": "Contact events", "columns": ["model", "W0", "contact distance (m)", "t (nondim.)",
                                                            "t (s, rho = 1000 kg/m^3)"], "rows": rows})
    plot(ctx, runs, fe_runs)
    describe(res, ctx, runs, fe_runs, times)
    return res
