"""Fig. 6: frequency-amplitude curve (Eq. 46) at Phi_dc = 100 V, Phi_ac = 20 V for C = 0 and C = 0.1,
corrected and as printed, checked against steady states of Eq. 45 by shooting (see :mod:`._frc`)."""

from deafm import presets

from ._frc import FRC_CHECKS, frc_case

ID = "fig06"
TITLE = "Fig. 6: frequency response, damping C = 0 and 0.1 (Eq. 46 corrected and printed vs shooting)"
ORDER = 90
CHECKS = FRC_CHECKS


def run(ctx):
    p = presets.paper(phi_dc=100.0, phi_ac=20.0)
    return frc_case(ctx, [("Phi_dc=100 V, Phi_ac=20 V", p)], "Fig. 6")
