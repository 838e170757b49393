"""The n-mode Galerkin tensors (Eq. 28), the forcing groups F1..F3 (Eq. 44-45) and the base-drive
transmissibility, against references built here.

* Y1..Y11 by a 160-point Gauss-Legendre rule of their own, with the cantilever modes from the
  characteristic equation cos b cosh b = -1 (:func:`verification.references.cantilever_mode`) and
  g(x) of Eq. 23 differentiated by hand (:func:`~verification.references.lifting_g`), the
  nondimensional groups of Eq. 18 formed from the Params fields
  (:func:`~verification.references.galerkin_tensors`), at 2 and 4 modes, both formulations,
  against :func:`deafm_rom.coefficients.build_coefficients`; compared are the forms the equations
  of motion use (Y1, Y2, Y3, Y4, Y10, Y11, Y5 + Y6, Y7 + Y8 symmetrised, Y9 symmetrised).
* F1, F2, F3 of Eq. 44-45 (first mode) from those tensors (:func:`~verification.references.forcing_groups`).
* The tip transmissibility W(1)/Y of the linear beam (no tip force, stretching or voltage; c = 0.4)
  driven at the holder, as a complex number (amplitude and phase against the holder's cos(Omega t)),
  against the exact solution :func:`~verification.references.base_excited_tip`, for the FE
  (16 elements, harmonic balance with H = 1) and the 4-mode ROM, at Omega = 20, 41 (resonance),
  100 and 300 (above the second mode): a reversed inertial base load keeps |W(1)| and turns the
  phase by 180 degrees (a relative complex error of 2).
"""

from __future__ import annotations

import numpy as np

from deafm import presets

from .. import references as ref
from ..checks import at_most

ID = "galerkin-tensors"
TITLE = "Galerkin tensors Y1..Y11 and F1..F3 by own quadrature (2, 4 modes); complex base-drive transmissibility"
ORDER = 127
COST = 1.0
KEYS = ("Y1", "Y2", "Y3", "Y4", "Y56", "Y78s", "Y9s", "Y10", "Y11")
OMEGAS = (20.0, 41.0, 100.0, 300.0)
CHECKS = tuple(f"Y1..Y11, {n} modes ({form})" for form in ("paper", "variational") for n in (2, 4)) + tuple(
    f"F1, F2, F3, 4 modes ({form})" for form in ("paper", "variational")) + (
    "transmissibility W(1)/Y, FE 16 elements (complex)", "transmissibility W(1)/Y, ROM 4 modes (complex)")


def run(ctx):
    from deafm_rom.coefficients import build_coefficients

    res = ctx.result
    p = presets.paper(phi_ac=20.0)
    ctx.record_params("tensors", p)
    rows = []
    for form in ("paper", "variational"):
        for n in (2, 4):
            with ctx.timer("reference tensors"):
                Y = ref.galerkin_tensors(p, n, form)
            c = build_coefficients(p, n, form)
            errs = {k: float(np.max(np.abs(np.asarray(getattr(c, k)) - Y[k])) / np.max(np.abs(Y[k]))) for k in KEYS}
            worst = max(errs, key=errs.get)
            rows.append([form, n, worst, errs[worst]])
            res.add(at_most(f"Y1..Y11, {n} modes ({form})", errs[worst], 5e-13, basis="independent",
                            source="own Gauss-Legendre (160 points) of Eq. 28 with own modes and g (references)",
                            note=f"max |dY| / max |Y| per tensor, worst {worst}; measured <= 2.9e-14 (paper) and "
                                 "1.1e-13 (variational Y3 at 4 modes: eta (int phi'' g'' + phi(1)) cancels a digit)"))
            if n == 4:
                F = ref.forcing_groups(p, Y)
                eF = max(abs(float(getattr(c, k)) - F[k]) / abs(F[k]) for k in F)
                res.add(at_most(f"F1, F2, F3, 4 modes ({form})", eF, 1e-13, basis="independent",
                                source="Eq. 44-45: F1 = -2 V_DC V_AC Y11 A / M, F2 = -2 V_DC V_AC Y10 / M, "
                                       "F3 = -2 V_DC V_AC Y11 B / M", note="measured 4e-14"))
    res.tables.append({"title": "Galerkin tensors: worst relative difference", "columns": ["formulation", "modes",
                       "tensor", "max |dY| / max |Y|"], "rows": rows})
    # base-drive transmissibility, complex
    trows = []
    e_fe = e_rom = 0.0
    for Om in OMEGAS:
        q = presets.paper(H=0.0, stretching=False, phi_dc=0.0, c=0.4, Omega=Om, y_base=1e-10)
        nd = ref.nondim_groups(q)
        exact = ref.base_excited_tip(Om, 0.0, nd["eta"], q.c)
        with ctx.timer("FE HB"):
            Xfe = complex(ctx.fe_class()(q, n_elements=16).periodic_orbit(Om, harmonics=1).harmonics[1]) / q.y_base
        with ctx.timer("ROM HB"):
            Xr = complex(ctx.rom_class()(q, n_modes=4).periodic_orbit(Om, harmonics=1).harmonics[1]) / q.y_base
        e_fe = max(e_fe, abs(Xfe - exact) / abs(exact))
        e_rom = max(e_rom, abs(Xr - exact) / abs(exact))
        trows.append([Om, abs(exact), float(np.degrees(np.angle(exact))), abs(Xfe), float(np.degrees(np.angle(Xfe))),
                      abs(Xr), float(np.degrees(np.angle(Xr)))])
    res.add(at_most("transmissibility W(1)/Y, FE 16 elements (complex)", e_fe, 3e-4, basis="independent",
                    source="exact linear beam under base motion (references.base_excited_tip)",
                    note=f"max |X - X_exact| / |X_exact| over Omega = {OMEGAS}; measured 6.9e-5 at Omega = 300 (h^4 discretisation, "
                         "2.2e-4 at 8 elements)"))
    res.add(at_most("transmissibility W(1)/Y, ROM 4 modes (complex)", e_rom, 5e-3, basis="independent",
                    source="exact linear beam under base motion (references.base_excited_tip)",
                    note=f"max over Omega = {OMEGAS}; measured 2.2e-3 at Omega = 300 (modal truncation: the static "
                         "correction of the 5th and higher modes is missing)"))
    res.tables.append({"title": "Tip transmissibility W(1)/Y (relative to the holder)",
                       "columns": ["Omega", "|exact|", "arg exact (deg)", "|FE|", "arg FE", "|ROM|", "arg ROM"],
                       "rows": trows})
    return res

