"""Fig. 08: influence of the AC voltage Phi_ac on the frequency-amplitude curve (Eq. 46, C = 0 and 0.1),
corrected and as printed, checked against steady states of Eq. 45 by shooting (see :mod:`._frc`).

Values: the paper does not print its Phi_ac values; 10, 20, 30 V with Phi_dc = 100 V are used.
"""

from deafm_rom import presets

from ._frc import frc_case

ID = "fig08"
TITLE = "Fig. 08: frequency response vs AC voltage Phi_ac (Eq. 46 corrected and printed vs shooting)"
ORDER = 92


def run(ctx):
    variants = [(f"Phi_ac={v:g} V", presets.paper(phi_dc=100.0, phi_ac=v)) for v in (10.0, 20.0, 30.0)]
    res = frc_case(ctx, variants, "", "Fig. 08")
    res.text.append("Values: the paper does not print its Phi_ac values; 10, 20, 30 V with Phi_dc = 100 V are used.")
    return res
