"""Fig. 11: the two initial conditions W(0) = 0.0004980 and 0.0004982 (Phi_dc = 100 V, Phi_ac = 20 V,
Omega = 5, c = 0): the paper's 'instability' is the tip reaching the sample (NOTES.md erratum 10).

Every run stops at a stated contact distance (default 0.165 nm, NOTES.md 10) with a contact event.
Checks: the event is a contact at that distance (the solver contract, against the definition of the
gap Z - w(L)); smaller contact distances give later contacts (the attraction is singular at zero
gap, so the last approach is a fall); the FE beside the ROM. The threshold amplitude between 'no
contact within the window' and 'contact' is located by bisection for the ROM (full variant).
"""

from __future__ import annotations

import numpy as np

from deafm import presets

from ..checks import close, holds

ID = "fig11"
TITLE = "Fig. 11: two initial conditions, the contact event and the contact distance used"
ORDER = 110
W0S = (0.0004980, 0.0004982)
CONTACT = 0.165e-9


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    p = presets.paper(phi_dc=100.0, phi_ac=20.0, Omega=5.0, c=0.0)
    ctx.record_params("paper, Fig. 11", p)
    rom = ROM(p)
    t_end = 10.0
    rtol = 1e-8 if ctx.quick else 1e-10
    runs, rows = {}, []
    for W0 in W0S:
        with ctx.timer("ROM runs"):
            tr = rom.simulate(t_end, W0=W0, Wdot0=0.0, rtol=rtol, atol=1e-15, contact_gap=CONTACT)
        runs[W0] = tr
        ev = tr.event
        res.add(holds(f"ROM W0 = {W0}: run ends in a contact event", tr.status == 1 and ev is not None
                      and ev.kind == "contact", source="NOTES.md erratum 10 (the instability is contact)",
                      note="status 1 and Event(kind='contact')"))
        if ev is not None:
            res.add(close(f"ROM W0 = {W0}: gap at the event = contact distance", ev.gap, CONTACT, rtol=1e-6,
                          units="m", source="definition of the event: gap Z - w(L) = contact distance",
                          note="event located by root finding on the dense output (~1e-12 relative)"))
            rows.append(["ROM", W0, CONTACT, ev.t, p.to_seconds(ev.t)])
    # sensitivity to the contact distance
    times = []
    gaps = (0.3e-9, CONTACT) if ctx.quick else (0.3e-9, CONTACT, 0.1e-9)
    for cg in gaps:
        with ctx.timer("ROM runs"):
            tr = rom.simulate(t_end, W0=W0S[0], Wdot0=0.0, rtol=rtol, atol=1e-15, contact_gap=cg)
        times.append(tr.event.t if tr.event is not None else np.inf)
        rows.append(["ROM", W0S[0], cg, times[-1], p.to_seconds(times[-1])])
    res.add(holds("ROM: contact time increases as the contact distance decreases ("
                  + ", ".join(f"{g * 1e9:g}" for g in gaps) + " nm)",
                  bool(np.all(np.diff(times) > 0)), source="monotonicity of the approach (gap decreasing to contact)",
                  note=f"contact times {', '.join(f'{x:.6f}' for x in times)}"))
    if not ctx.quick:
        # threshold amplitude for contact within the first time unit (about 6.5 periods)
        lo, hi = 3e-4, W0S[0]
        with ctx.timer("ROM threshold bisection"):
            for _ in range(14):
                mid = 0.5 * (lo + hi)
                tr = rom.simulate(1.0, W0=mid, Wdot0=0.0, rtol=1e-9, atol=1e-15, contact_gap=CONTACT)
                lo, hi = (lo, mid) if tr.status == 1 else (mid, hi)
        res.text.append(f"ROM threshold for contact within t = 1 (bisection, 14 steps): W0* in [{lo:.9f}, {hi:.9f}], below both of the paper's values.")
        res.tables.append({"title": "ROM contact threshold (t <= 1)", "columns": ["W0 no contact", "W0 contact"],
                           "rows": [[lo, hi]]})
    fe_rows, fe_runs = [], {}
    with ctx.optional("FE comparison"):
        fe = ctx.fe_class()(p, n_elements=8)
        for W0 in W0S:
            with ctx.timer("FE runs"):
                # default dt (T1/100): the step that crosses the contact distance is cut and the event
                # located inside it (event time within 1.4e-3 relative of dt = 1e-4, tests/fe)
                tf = fe.simulate(1.0, W0=W0, contact_gap=CONTACT)
            fe_runs[W0] = tf
            ev = tf.event
            res.add(holds(f"FE W0 = {W0}: run ends in a contact event", tf.status == 1 and ev is not None
                          and ev.kind == "contact", source="NOTES.md erratum 10",
                          note=f"status {tf.status}: {tf.message or (ev.message if ev else '')}"))
            if ev is not None:
                res.add(close(f"FE W0 = {W0}: gap at the event = contact distance", ev.gap, CONTACT, rtol=1e-6,
                              units="m", source="definition of the event", note="located within the step"))
                rows.append([f"FE (8 el., dt {tf.info['dt']:.3g})", W0, CONTACT, ev.t, p.to_seconds(ev.t)])
                fe_rows.append(ev.t)
    res.tables.append({"title": "Contact events", "columns": ["model", "W0", "contact distance (m)", "t (nondim.)",
                                                            "t (s, rho = 1000 kg/m^3)"], "rows": rows})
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
    t1, t2 = (runs[w].event.t if runs[w].event else np.nan for w in W0S)
    fe_txt = (f" The FE (8 elements, default dt = T1/100) reaches contact already at t = {min(fe_rows):.5f}, on the first "
              f"approach (about half a period), while the single-mode ROM's first approach stays above "
              f"{CONTACT * 1e9:.3f} nm (it passes 0.3 nm at t = {times[0]:.5f}): the PDE's tip comes closer "
              "than one mode allows, so the single-mode ROM overstates the margin to contact."
              if fe_rows else "")
    res.text.append(
        f"Contact distance used: {CONTACT * 1e9:.3f} nm (gap Z - w(L)). Both of the paper's initial conditions reach "
        f"it in the single-mode ROM, at t = {t1:.6f} and {t2:.6f}: the 'instability' is the tip falling onto the "
        f"sample, and in this model it occurs for both values, which the paper separates.{fe_txt}")
    res.departures["E10"] = (
        f"Contact at {CONTACT * 1e9:.3f} nm: ROM W0 = 0.0004980 at t = {t1:.6f}, W0 = 0.0004982 at t = {t2:.6f}"
        + (f"; FE at t = {min(fe_rows):.5f} (first approach)" if fe_rows else "")
        + ". Changing the contact distance to " + " / ".join(f"{g * 1e9:g}" for g in gaps) + " nm gives ROM "
        "contact times " + " / ".join(f"{x:.6f}" for x in times) + ": the closest approaches of successive swings lie between 0.1 and 0.3 nm, "
        "so which swing counts as 'the instability' depends on the distance chosen -- it must be stated.")
    return res
