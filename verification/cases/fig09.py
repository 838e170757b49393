"""Fig. 9: influence of the length scale ell on the frequency-amplitude curve (Eq. 46, C = 0 and 0.1),
corrected and as printed, checked against steady states of Eq. 45 by shooting (see :mod:`._frc`).

Values: the paper does not print its ell values; 0.01 L, 0.02 L (the default), 0.04 L at Phi_dc = 100 V, Phi_ac = 20 V are used.
"""

import numpy as np

from deafm import presets

from ..checks import holds
from ._frc import FRC_CHECKS, frc_case, trend

ID = "fig09"
TITLE = "Fig. 9: frequency response vs length scale ell (Eq. 46 corrected and printed vs shooting)"
VALUES = "Values: the paper does not print its ell values; 0.01 L, 0.02 L (the default), 0.04 L at Phi_dc = 100 V, Phi_ac = 20 V are used."
ORDER = 93
TRENDS = ("softening weakens as ell grows (|kappa| decreases)", "damped peak amplitude falls as ell grows")
CHECKS = FRC_CHECKS + TRENDS


def run(ctx):
    variants = [(f"ell={v:g} L", presets.paper(phi_dc=100.0, phi_ac=20.0, ell=v * 60e-6)) for v in (0.01, 0.02, 0.04)]
    res = frc_case(ctx, variants, "Fig. 9", values=VALUES)
    kap = trend(ctx, "kappa", absolute=True)
    peak = trend(ctx, "peak C=0.1")
    und = trend(ctx, "a(sigma=0.1) C=0")
    res.add(holds(TRENDS[0], all(np.diff(kap) < 0), basis="consistency",
                  source="paper, Section 6 on Fig. 9: 'the size decreases the softening nonlinearity'",
                  note="|kappa| = " + ", ".join(f"{x:.4g}" for x in kap)),
            holds(TRENDS[1], all(np.diff(peak) < 0), basis="consistency",
                  source="paper, Section 6 on Fig. 9: 'for the damped AFM, increasing the size effects "
                         "decrease the response amplitude'", note="peak G/mu, G = F1/(2 omega0), F1 ~ A ~ 1/eta"))
    if all(u is not None for u in und):
        res.text.append("Undamped panel: the paper says the length scale 'increases the response amplitude'; at "
                        "a fixed detuning sigma = 0.1 the steady-state amplitudes are " + ", ".join(
                            f"{u:.3e}" for u in und) + " for " + ", ".join(ctx.frc_trend) + (
                            " -- they fall, because F1 ~ A ~ 1/eta falls as eta2 grows; only the peak's position "
                            "moves with omega0." if und[-1] < und[0] else "."))
    return res
