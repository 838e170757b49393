"""Fig. 7: influence of the DC voltage Phi_dc on the frequency-amplitude curve (Eq. 46, C = 0 and 0.1),
corrected and as printed, checked against steady states of Eq. 45 by shooting (see :mod:`._frc`).

Values: the paper does not print its Phi_dc values; 50, 100, 150 V with Phi_ac = 20 V are used.
"""

import numpy as np

from deafm import presets

from ..checks import holds
from ._frc import FRC_CHECKS, frc_case, trend

ID = "fig07"
TITLE = "Fig. 7: frequency response vs DC voltage Phi_dc (Eq. 46 corrected and printed vs shooting)"
VALUES = "Values: the paper does not print its Phi_dc values; 50, 100, 150 V with Phi_ac = 20 V are used."
ORDER = 91
TRENDS = ("softening weakens as Phi_dc grows (|kappa| decreases)", "damped peak amplitude grows with Phi_dc")
CHECKS = FRC_CHECKS + TRENDS


def run(ctx):
    variants = [(f"Phi_dc={v:g} V", presets.paper(phi_dc=v, phi_ac=20.0)) for v in (50.0, 100.0, 150.0)]
    res = frc_case(ctx, variants, "Fig. 7", values=VALUES)
    kap = trend(ctx, "kappa", absolute=True)
    peak = trend(ctx, "peak C=0.1")
    res.add(holds(TRENDS[0], all(np.diff(kap) < 0), basis="consistency",
                  source="paper, Section 6 on Fig. 7: 'increasing the DC voltage makes softening weaker'",
                  note="|kappa| = " + ", ".join(f"{x:.4g}" for x in kap)),
            holds(TRENDS[1], all(np.diff(peak) > 0), basis="consistency",
                  source="paper, Section 6 on Fig. 7: 'the response amplitude increases with the DC voltage'",
                  note="F1 is proportional to V_DC V_AC, i.e. to Phi_dc Phi_ac"))
    return res
