"""Fig. 8: influence of the AC voltage Phi_ac on the frequency-amplitude curve (Eq. 46, C = 0 and 0.1),
corrected and as printed, checked against steady states of Eq. 45 by shooting (see :mod:`._frc`).

Values: the paper does not print its Phi_ac values; 10, 20, 30 V with Phi_dc = 100 V are used.
"""

import numpy as np

from deafm import presets

from ..checks import holds
from ._frc import FRC_CHECKS, frc_case, trend

ID = "fig08"
TITLE = "Fig. 8: frequency response vs AC voltage Phi_ac (Eq. 46 corrected and printed vs shooting)"
VALUES = "Values: the paper does not print its Phi_ac values; 10, 20, 30 V with Phi_dc = 100 V are used."
ORDER = 92
# the former trend "kappa spread across Phi_ac" is dropped: kappa of Eq. 46 contains no V_AC, so
# the spread is 0 by construction and the check could not fail (issue 18)
TRENDS = ("damped peak amplitude grows with Phi_ac",)
CHECKS = FRC_CHECKS + TRENDS


def run(ctx):
    variants = [(f"Phi_ac={v:g} V", presets.paper(phi_dc=100.0, phi_ac=v)) for v in (10.0, 20.0, 30.0)]
    res = frc_case(ctx, variants, "Fig. 8", values=VALUES)
    peak = trend(ctx, "peak C=0.1")
    res.add(holds(TRENDS[0], all(np.diff(peak) > 0), basis="consistency",
                  source="paper, Section 6 on Fig. 8: 'the amplitude of the dynamic voltage increases the "
                         "response amplitude'", note="F1 is proportional to V_AC"))
    kap = trend(ctx, "kappa")
    res.text.append("kappa of Eq. 46 contains no V_AC (the AC amplitude does not affect the softening, as the paper "
                    "says): " + ", ".join(f"{x:.6g}" for x in kap) + ".")
    return res
