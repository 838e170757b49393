"""Helpers shared by the cases (not a case: the registry skips modules starting with '_')."""

from __future__ import annotations

import numpy as np


def free_run(ctx, rom, a0, t_end, n_points, label="ROM full model BDF", **kw):
    """The full single-mode ROM released from rest at W = a0 (Eq. 35), sampled uniformly."""
    t = np.linspace(0.0, t_end, n_points)
    options = dict(method="BDF", rtol=1e-8 if ctx.quick else 1e-10, atol=1e-14, t_eval=t)
    options.update(kw)
    with ctx.timer(label):
        return rom.simulate(t_end, a0, 0.0, **options)


def phase_figure(ctx, name, runs, title=""):
    """Time history and phase plane side by side; ``runs`` = [(label, t, W, Wdot), ...]."""
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.2))
    for label, t, W, Wd in runs:
        a1.plot(t, W, label=label, lw=0.9)
        a2.plot(W, Wd, lw=0.7, label=label)
    a1.set_xlabel("t (nondimensional)")
    a1.set_ylabel("W")
    a2.set_xlabel("W")
    a2.set_ylabel("dW/dt")
    a1.legend(fontsize=7, loc="upper right")
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return ctx.save_figure(fig, name)
