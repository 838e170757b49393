"""The FE's nonlinear normal mode (free undamped periodic orbits continued in amplitude,
``BeamFE.backbone``) against Eq. 39 (``ROM.backbone``, one mode, multiple scales) and the ROM's own
HB backbone with 1 to 4 modes, at tip amplitudes of 1 to 20 nm, both formulations, at the paper's
DC voltage (c = 0, phi_ac = 0 imposed).

References: the ROM with 4 modes by the same backbone solver on another discretisation
(cross-model); Eq. 39, a closed form, against the one-mode HB backbone where the multiple-scales
expansion is exact, a -> 0 (independent: Eq. 39 with our own quadrature's coefficients,
:mod:`verification.references`); the a^2 law of Eq. 39 on the FE's output (consistency: it holds
for any stretching coefficient); the sign of the
shift (softening with the paper's free-end condition, hardening with the variational one) on the
full PDE against the ROM's verdict (cross-model).
"""

from __future__ import annotations

import numpy as np

from ..checks import close, holds
from ..references import lindstedt_backbone, single_mode_coefficients
from ._common import finish, paper

ID = "backbone-fe"
TITLE = "FE backbone (nonlinear normal mode) vs Eq. 39 and the ROM (1-4 modes), both formulations"
ORDER = 154
FORMS = ("paper", "variational")


def _amps(quick):
    return np.array([1e-9, 10e-9, 20e-9]) if quick else np.array([1e-9, 2e-9, 5e-9, 10e-9, 20e-9])


def _modes(quick):
    return (1, 4) if quick else (1, 2, 3, 4)


def CHECKS(quick):
    out = []
    for f in FORMS:
        out += [f"FE vs ROM (4 modes) HB backbone: frequency shift, {f}",
                f"Eq. 39 vs the one-mode HB backbone at 1 nm (multiple-scales limit), {f}",
                f"FE shift quadratic in the amplitude: shift(20 nm) / shift(10 nm), {f}",
                f"FE verdict = Eq. 39 verdict ({'softening' if f == 'paper' else 'hardening'}), {f}"]
    return tuple(out)


def run(ctx):
    from deafm.periodic.backbone import backbone_orbits
    from deafm_rom.periodic import ROMSystem

    res = ctx.result
    ROM = ctx.rom_class()
    BeamFE = ctx.fe_class()
    p = paper(ctx, "backbone (paper DC voltage, c = 0, phi_ac = 0)", c=0.0, phi_ac=0.0)
    A = _amps(ctx.quick)
    n = 8 if ctx.quick else 16
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for ax, form in zip(axes, FORMS):
        fe = BeamFE(p, n_elements=n, formulation=form)
        with ctx.timer("FE backbones"):
            om = fe.backbone(np.concatenate([[1e-12], A]))
        fe_shift = om[1:] - om[0]
        rom_shift = {}
        for m in _modes(ctx.quick):
            with ctx.timer("ROM HB backbones"):
                w, _ = backbone_orbits(ROMSystem(ROM(p, n_modes=m, formulation=form)),
                                       np.concatenate([[1e-12], A]) / p.L)
            rom_shift[m] = w[1:] - w[0]
        # Eq. 39 with omega0, alpha_q, alpha_c and phi_1(1) of our own quadrature (verification.references),
        # not ROM.backbone / ROM.coefficients
        own = single_mode_coefficients(p, form)
        eq39 = lindstedt_backbone(own["omega0"], own["alpha_q"], own["alpha_c"],
                                  A / (abs(own["phi_tip"]) * p.L)) - own["omega0"]
        r4 = float(np.max(np.abs(fe_shift / rom_shift[4] - 1)))
        res.add(close(f"FE vs ROM (4 modes) HB backbone: frequency shift, {form}", r4, 0.0, atol=1.5e-3,
                      basis="cross-model", source=f"ROM with 4 modes (Eq. 27), HB backbone; FE at {n} elements",
                      note="largest relative difference of the shift omega(a) - omega(0) over 1..20 nm (measured "
                           "3.7e-4..4.6e-4; 1.5e-3 is ~3x that, was 5e-3); the "
                           "ROM's modal truncation of the stretching term (1 -> 4 modes: "
                           + ", ".join(f"{m}: {np.max(np.abs(fe_shift / s - 1)):.2e}" for m, s in rom_shift.items())
                           + ")"))
        res.add(close(f"Eq. 39 vs the one-mode HB backbone at 1 nm (multiple-scales limit), {form}",
                      float(eq39[0]), float(rom_shift[1][0]), rtol=2e-3, basis="independent",
                      source="Eq. 39 (closed form) with omega0, alpha_q, alpha_c, phi_1(1) of our own quadrature "
                             "(verification.references.single_mode_coefficients)",
                      note="measured 1.0e-3 (paper) and 4.6e-4 (variational): this residual does not fall with the amplitude "
                           "as the O(a^4) term would; likely the amplitude definitions (Eq. 39: first-harmonic modal "
                           "amplitude; HB: half the tip's peak-to-peak with the alpha_q second harmonic) -- not resolved"))
        i10, i20 = int(np.argmin(np.abs(A - 10e-9))), int(np.argmin(np.abs(A - 20e-9)))
        ratio = float(fe_shift[i20] / fe_shift[i10])
        res.add(close(f"FE shift quadratic in the amplitude: shift(20 nm) / shift(10 nm), {form}", ratio, 4.0,
                      rtol=6e-3, basis="consistency", source="Eq. 39's form omega = omega0 + kappa a^2",
                      note="a property of the FE's own output: the a^2 scaling holds for any stretching "
                           "coefficient, so it verifies no number (was labelled independent). The O(a^4) term: "
                           "measured 4.2e-4 (paper), 1.9e-3 (variational); 6e-3 is 3x that (was 2e-2)"))
        sign = -1 if form == "paper" else 1
        res.add(holds(f"FE verdict = Eq. 39 verdict ({'softening' if sign < 0 else 'hardening'}), {form}",
                      bool(np.all(np.sign(fe_shift) == np.sign(eq39)) and np.all(np.sign(eq39) == sign)),
                      basis="cross-model", source="Eq. 39 with alpha_c, alpha_q of our own quadrature (Section 5)",
                      note="the full PDE (FE) confirms the single-mode verdict at every amplitude"))
        res.tables.append({"title": f"Frequency shift omega(a) - omega(0) (nondimensional), {form}",
                           "columns": ["tip amplitude (nm)", "FE", "Eq. 39"] + [f"ROM {m} mode(s)" for m in rom_shift],
                           "rows": [[a * 1e9, fe_shift[k], eq39[k]] + [rom_shift[m][k] for m in rom_shift]
                                    for k, a in enumerate(A)]})
        ax.plot(A * 1e9, fe_shift, "o-", label=f"FE ({n} elements)")
        ax.plot(A * 1e9, eq39, "k--", label="Eq. 39")
        for m in rom_shift:
            ax.plot(A * 1e9, rom_shift[m], ":", marker=".", label=f"ROM {m} mode(s), HB")
        ax.set_xlabel("tip amplitude (nm)")
        ax.set_ylabel("omega - omega(0)")
        ax.set_title(f"{form} BC", fontsize=9)
        ax.legend(fontsize=7)
        res.text.append(f"{form}: FE shift at 20 nm {fe_shift[i20]:.5g} (relative {fe_shift[i20] / om[0]:.3e}), "
                        f"Eq. 39 {eq39[i20]:.5g} ({eq39[i20] / fe_shift[i20] - 1:+.2%}), ROM 4 modes "
                        f"{rom_shift[4][i20]:.5g}; {'softening' if fe_shift[i20] < 0 else 'hardening'} on the PDE.")
    finish(ctx, fig, "backbone", "Backbone of the first bending mode: FE, Eq. 39 and the ROM (HB), c = 0")
    return res
