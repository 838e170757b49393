"""The tip-sample laws, their derivatives and potentials against the dimensional closed forms, the
potentials against the integral of the force, and the energy balance of a run through contact.

* the law objects' ``nd.law.force`` (k = 0..3) and ``nd.law.potential`` (:mod:`deafm.laws`), and the ROM's
  lift :meth:`deafm_rom.rom.ROM.lift` (f = -F / eta and its w1-derivatives, Eq. 22), are
  converted to SI and compared with :func:`verification.references.tip_force_SI`,
  :func:`~verification.references.tip_force_derivative_SI` and
  :func:`~verification.references.tip_potential_SI` -- van der Waals H R / (6 D^2) and DMT with
  the Hertz repulsion (4/3) E* sqrt(R) delta^(3/2), written from the Params fields H, R, E_star,
  a0 (independent) -- at gaps from 0.3 a0 inside contact to 200 a0.
* U(g2) - U(g1) of the code's potential against a 40-point Gauss-Legendre quadrature of the
  code's force, split at the DMT kink a0 (cross-model: two functions of the code against each
  other; a potential and force wrong in the same way would pass, the closed forms catch that).
* The FE (4 elements, variational formulation, DMT of the tapping preset, no damping, no drive)
  released 6 nm inside contact runs one period in and out of contact; its energy balance
  H(t) - H(0) (:mod:`deafm_fe.energy`, potentials from nd.law.potential, the motion from nd.law.force)
  stays at the integrator's error (cross-model).
"""

from __future__ import annotations

import math

import numpy as np

from deafm import presets

from .. import references as ref
from ..checks import at_most

ID = "potentials"
TITLE = "Tip-sample laws: forces, derivatives, potentials (SI closed forms), dU = F dg, energy through contact"
ORDER = 126
COST = 1.0
CHECKS = tuple(f"{what} ({law})" for law in ("vdW", "DMT") for what in (
    "force vs closed form", "force derivatives k = 1..3 vs closed form", "potential vs closed form",
    "ROM lift f and derivatives vs closed form", "potential difference vs quadrature of the force")) + (
    "FE energy balance through DMT contact",)


def _eta(p):
    """eta = eta1 + eta2 = 52 + 2 (A / I) ell^2 = 52 + 24 ell^2 / d^2 (Eq. 16, 18)."""
    return 52.0 + 24.0 * p.ell**2 / p.d**2


def run(ctx):
    from deafm_rom.rom import ROM

    res = ctx.result
    xg, wg = np.polynomial.legendre.leggauss(40)
    for law, p in (("vdW", presets.paper()), ("DMT", presets.tapping())):
        ctx.record_params(law, p)
        nd = p.nondim
        rom = ROM(p, 1)
        L = p.L
        a0 = p.a0
        D = np.concatenate([a0 * np.array([0.3, 0.6, 0.9, 0.999]), a0 * np.geomspace(1.0, 200.0, 9)])
        if law == "vdW":
            D = D[D >= a0 * 0.6]
        F_unit = float(ref.force_to_nondim(p, 1.0))  # nondimensional force per newton
        g = D / L
        errF = float(np.max(np.abs(nd.law.force(g, 0) / F_unit - ref.tip_force_SI(p, D))
                            / np.abs(ref.tip_force_SI(p, D))))
        res.add(at_most(f"force vs closed form ({law})", errF, 3e-15, basis="independent",
                        source="H R / (6 D^2); DMT: H R / (6 a0^2) - (4/3) E* sqrt(R) (a0 - D)^(3/2)",
                        note="max relative error over 0.3 a0 .. 200 a0, converted to N; measured 5.5e-16"))
        errd = 0.0
        for k in (1, 2, 3):
            num = np.asarray(nd.law.force(g, k)) / F_unit / L**k
            exact = ref.tip_force_derivative_SI(p, D, k)
            errd = max(errd, float(np.max(np.abs(num - exact) / np.abs(exact))))
        res.add(at_most(f"force derivatives k = 1..3 vs closed form ({law})", errd, 3e-15 if law == "vdW" else 6e-13,
                        basis="independent",
                        source="d^k F / dD^k by hand (references.tip_force_derivative_SI)",
                        note="measured 4e-16 (vdW); 1.1e-13 (DMT) at D = 0.999 a0, where a0 - D loses 3 digits "
                             "(formed in metres here, in units of L in the code)"))
        U = np.asarray(nd.law.potential(g)) * ref.joules_per_unit_energy(p)
        Uex = ref.tip_potential_SI(p, D)
        errU = float(np.max(np.abs(U - Uex) / np.abs(Uex)))
        res.add(at_most(f"potential vs closed form ({law})", errU, 3e-15, basis="independent",
                        source="-H R / (6 D); DMT inside: U(a0) + H R (D - a0)/(6 a0^2) + (8/15) E* sqrt(R) delta^(5/2)",
                        note="measured 3.9e-16"))
        eta = _eta(p)
        errl = 0.0
        for Dj in D:
            f = rom.lift(0.0, Z=Dj / L)  # the gap Dj / L itself, no cancellation against Z
            for k in range(4):
                exact = -(-1) ** k * float(ref.tip_force_derivative_SI(p, Dj, k)) * F_unit * L**k / eta
                errl = max(errl, abs(f[k] - exact) / abs(exact))
        res.add(at_most(f"ROM lift f and derivatives vs closed form ({law})", errl, 4e-15 if law == "vdW" else 6e-13,
                        basis="independent",
                        source="f = -F / eta (Eq. 22), d^k f / dw1^k = -(-1)^k F^(k)(g) / eta, eta = 52 + 24 ell^2/d^2",
                        note="k = 0..3 at every gap; measured 8e-16 (vdW), 1.1e-13 (DMT, a0 - D at 0.999 a0)"))
        # dU = F dg by quadrature, split at a0 (the DMT kink)
        edges = a0 * np.geomspace(1.0, 200.0, 6)  # ratio 2.9 per piece: 1/g^2 resolved to round-off
        pieces = ([(0.3 * a0, a0)] if law == "DMT" else []) + list(zip(edges[:-1], edges[1:]))
        errq = 0.0
        for lo, hi in pieces:
            glo, ghi = lo / L, hi / L
            if hi <= a0:  # inside contact: g = a0 - u^2 makes (a0 - g)^(3/2) = u^3 polynomial
                a0n = a0 / L
                ulo, uhi = math.sqrt(a0n - ghi), math.sqrt(a0n - glo)
                uu = 0.5 * (uhi + ulo) + 0.5 * (uhi - ulo) * xg
                quad = 0.5 * (uhi - ulo) * float(np.sum(wg * 2.0 * uu * np.asarray(nd.law.force(a0n - uu * uu, 0))))
            else:
                gg = 0.5 * (ghi + glo) + 0.5 * (ghi - glo) * xg
                quad = 0.5 * (ghi - glo) * float(np.sum(wg * np.asarray(nd.law.force(gg, 0))))
            dU = float(nd.law.potential(ghi)) - float(nd.law.potential(glo))
            errq = max(errq, abs(dU - quad) / abs(quad))
        res.add(at_most(f"potential difference vs quadrature of the force ({law})", errq, 1.5e-14,
                        basis="cross-model", source="40-point Gauss-Legendre of nd.law.force on pieces split at a0 "
                                                    "(inside: in u with g = a0 - u^2)",
                        note="measured 2.5e-15 (both laws)"))
    # energy balance of a run through contact
    q = presets.tapping(c=0.0, y_base=0.0, phi_ac=0.0)
    ctx.record_params("FE run", q)
    fe = ctx.fe_class()(q, n_elements=4, formulation="variational")
    T1 = 2.0 * math.pi / 41.1
    with ctx.timer("FE run"):
        tr = fe.simulate(T1, W0=-0.55 * q.Z / q.L, dt=T1 / 200)  # tip 6 nm inside contact at rest
    if tr.status != 0:
        raise RuntimeError(f"FE run through contact ended early: {tr.message}")
    E = tr.energy
    defect = float(np.max(np.abs(E["defect"])) / np.max(E["kinetic"]))
    res.add(at_most("FE energy balance through DMT contact", defect, 5e-3, basis="cross-model",
                    source="H = T + U_b + U_s + U_e + U_tip conserved (variational, c = 0, no drive)",
                    note=f"max |H - H0| / max T over one period ({tr.info.get('kinks')} kink crossings); measured "
                         "1.8e-3 at 200 steps per period (3.6e-3, 4.4e-4, 2.2e-4 at 100, 400, 800: first order, "
                         "from the kink of F' at a0)"))
    res.text.append(f"Deepest indentation of the FE run: {-float(np.min(tr.gap)) * 1e9:.2f} nm (a0 = {q.a0 * 1e9:.3f} nm).")
    return res
