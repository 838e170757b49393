"""Fig. 09: influence of the length scale ell on the frequency-amplitude curve (Eq. 46, C = 0 and 0.1),
corrected and as printed, checked against steady states of Eq. 45 by shooting (see :mod:`._frc`).

Values: the paper does not print its ell values; 0.01 L, 0.02 L (the default), 0.04 L at Phi_dc = 100 V, Phi_ac = 20 V are used.
"""

from deafm_rom import presets

from ._frc import frc_case

ID = "fig09"
TITLE = "Fig. 09: frequency response vs length scale ell (Eq. 46 corrected and printed vs shooting)"
ORDER = 93


def run(ctx):
    variants = [(f"ell={v:g} L", presets.paper(phi_dc=100.0, phi_ac=20.0, ell=v * 60e-6)) for v in (0.01, 0.02, 0.04)]
    res = frc_case(ctx, variants, "", "Fig. 09")
    res.text.append("Values: the paper does not print its ell values; 0.01 L, 0.02 L (the default), 0.04 L at Phi_dc = 100 V, Phi_ac = 20 V are used.")
    return res
