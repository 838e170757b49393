"""AFM observables (:mod:`deafm.observables`) on prescribed loops with closed-form values.

Nothing is integrated: the tip motion is prescribed, w(t) = m + a cos(Omega t - phi) + a2 cos(2
Omega t) (metres), sampled uniformly over K = 3 drive periods, and the observables computed from
it are compared with closed forms written in :mod:`verification.references` from the Params fields
(the force laws in SI, the loop integrals of Gradshteyn & Ryzhik 3.613.2):

* first harmonic: amplitude a, mean m and phase lag phi (lag positive: w ~ cos(Omega t - phi));
  the second harmonic a2 must not leak in;
* the van der Waals virial <F w> against (H R / 6)(Z <1/g^2> - <1/g>), and the peak attractive
  force H R / (6 (Z - m - a)^2), no repulsion;
* E_ts on the physical loop (gap = Z - w): 0 for the conservative laws, to quadrature (vdW:
  spectral; DMT through contact: the kink at a0 leaves an algebraic remainder);
* E_ts on a loop in which the gap and the absolute tip position are out of phase by psi (a moving
  sample surface): the closed form -2 pi a_x sin(psi) (H R / 6) a / (D^2 - a^2)^(3/2), whose sign
  says which way the loop runs;
* the loop work of :func:`deafm.observables.loop_work` for a viscous force (pi b a^2 Omega) and a
  hysteretic one (pi a d), both > 0 for dissipation;
* E_damp from a prescribed damping power c w_t^2: pi c a^2 Omega per cycle;
* DMT through contact (the tapping preset's law): the peak attraction H R / (6 a0^2) at D = a0 and
  the peak repulsion (4/3) E* sqrt(R) delta^(3/2) - H R / (6 a0^2) at the deepest indentation delta;
* one computed orbit through :meth:`PeriodicOrbit.observables` (the HB states and the system's
  damping matrix): the one-mode linear beam driven at the holder, whose amplitude, phase lag and
  damping energy per cycle follow from the modal closed form
  :func:`verification.references.one_mode_base_response`.
"""

from __future__ import annotations

import math

import numpy as np

from deafm import presets

from .. import references as ref
from ..checks import at_most, close

ID = "observables-loops"
TITLE = "Observables on prescribed loops: phase lag, virial, peak forces, E_ts (with its sign), E_damp"
ORDER = 123
COST = 0.3
K = 3
N_PER = 512
PHI = 2.0 * math.pi * 57 / N_PER  # 40.08 deg, on the sample grid: a sample sits at th = 0 (the extremes)
CHECKS = ("first-harmonic amplitude", "mean deflection", "phase lag", "virial (vdW)",
          "peak attractive force (vdW)", "peak repulsive force (vdW)", "E_ts, conservative loop (vdW)",
          "E_ts, phase-shifted loop (vdW)", "loop work, viscous force", "loop work, hysteretic force",
          "E_damp, prescribed damping power", "peak attractive force (DMT)", "peak repulsive force (DMT)",
          "E_ts, conservative loop through contact (DMT)", "orbit observables: amplitude (linear ROM, base drive)",
          "orbit observables: phase lag (linear ROM, base drive)", "orbit observables: E_damp (linear ROM, base drive)")


def run(ctx):
    from deafm.observables import loop_work, observables_from_samples

    res = ctx.result
    p = presets.paper(Omega=40.0, y_base=0.0)  # no holder motion: gap = Z - w
    ctx.record_params("vdW", p)
    L, Om = p.L, p.Omega
    t = np.arange(K * N_PER) * (2.0 * math.pi / Om) / N_PER  # nondimensional, endpoint excluded
    th = Om * t - PHI
    m, a, a2 = 4e-9, 20e-9, 3e-9  # m; tip from -19 to 27 nm against Z = 60 nm
    tip = m + a * np.cos(th) + a2 * np.cos(2.0 * Om * t)
    gap = p.Z - tip
    c_d = 0.2
    wt = (-a * Om * np.sin(th) - 2.0 * a2 * Om * np.sin(2.0 * Om * t)) / L  # nondimensional w_t
    ob = observables_from_samples(p, Om, t, tip, gap, damping_power=c_d * wt**2)
    res.add(close("first-harmonic amplitude", ob.amplitude_m, a, rtol=1e-12, units="m", basis="independent",
                  source="the prescribed loop", note="DFT over whole periods: exact to round-off (measured 1e-15)"))
    res.add(close("mean deflection", ob.mean_m, m, rtol=1e-12, units="m", basis="independent",
                  source="the prescribed loop", note="measured 1e-15"))
    res.add(close("phase lag", ob.phase_deg, math.degrees(PHI), atol=1e-9, units="deg", basis="independent",
                  source="w ~ cos(Omega t - phi), phi = 40.08 deg (lag positive)",
                  note="measured 2e-14 deg; a reversed sign gives 319.9"))
    # the vdW loop with the second harmonic: the closed forms take the pure cosine, so use a2 = 0 here
    tip1 = m + a * np.cos(th)
    ob1 = observables_from_samples(p, Om, t, tip1, p.Z - tip1)
    vir = ref.vdw_loop_virial_SI(p, p.Z, m, a)
    res.add(close("virial (vdW)", ob1.virial_J, vir, rtol=1e-10, units="J", basis="independent",
                  source="(H R / 6)(Z <1/g^2> - <1/g>), Gradshteyn & Ryzhik 3.613.2",
                  note="trapezoid rule on a smooth periodic integrand: spectral (measured 2e-15)"))
    Fmax = float(ref.tip_force_SI(p, p.Z - m - a))
    res.add(close("peak attractive force (vdW)", ob1.f_peak_att_N, Fmax, rtol=1e-12, units="N",
                  basis="independent", source="H R / (6 (Z - m - a)^2) at the closest approach",
                  note="the sampled minimum gap is the exact one (a sample at th = 0); measured 1e-16"))
    res.add(close("peak repulsive force (vdW)", ob1.f_peak_rep_N, 0.0, atol=1e-30, units="N", basis="independent",
                  source="van der Waals attracts at every gap", note="exactly 0"))
    # a loop without time-reversal symmetry (a sin 2th term): on a symmetric one the trapezoid sum
    # of F x' cancels pairwise for any F(g), conservative or not, and E_ts = 0 would prove nothing
    tip3 = m + a * np.cos(th) + a2 * np.sin(2.0 * th)
    ob3 = observables_from_samples(p, Om, t, tip3, p.Z - tip3)
    scale = math.pi * a * float(ref.tip_force_SI(p, p.Z - np.max(tip3)))  # a loop integral's size
    res.add(at_most("E_ts, conservative loop (vdW)", abs(ob3.E_ts_J) / scale, 1e-12, basis="independent",
                    source="oint F dx = U(end) - U(start) = 0 for F = dU/dD on a closed loop",
                    note="|E_ts| / (pi a F_max) on an asymmetric loop; measured 3e-17 (spectral derivative, "
                         "trapezoid rule)"))
    psi = math.radians(30.0)
    a_x = 15e-9
    D = p.Z - m
    ob2 = observables_from_samples(p, Om, t, tip1, D - a * np.cos(th), tip_abs=a_x * np.cos(th - psi))
    res.add(close("E_ts, phase-shifted loop (vdW)", ob2.E_ts_J, ref.vdw_phase_shifted_loop_work_SI(p, D, a, a_x, psi),
                  rtol=1e-10, units="J", basis="independent",
                  source="-2 pi a_x sin(psi) (H R / 6) a / (D^2 - a^2)^(3/2) (references)",
                  note="E_ts = -(1/K) oint F d(tip_abs) per cycle; measured 1e-15; a reversed sign fails by 2"))
    span = K * 2.0 * math.pi / Om
    x = np.cos(th)  # unit amplitude, nondimensional loop
    b = 0.7
    res.add(close("loop work, viscous force", loop_work(-b * (-Om * np.sin(th)), x, span) / K,
                  ref.viscous_loop_work(b, 1.0, Om), rtol=1e-12, basis="independent",
                  source="pi b a^2 Omega", note="measured 1e-15"))
    dh = 0.3
    res.add(close("loop work, hysteretic force", loop_work(2.0 * x + dh * np.sin(th), x, span) / K,
                  ref.hysteretic_loop_work(dh, 1.0), rtol=1e-12, basis="independent",
                  source="pi a d (the ellipse's area)", note="measured 1e-15"))
    # E_damp: c <w_t^2> over a period, w_t of both harmonics: pi c Omega (a^2 + 4 a2^2) / L^2
    Ed = math.pi * c_d * Om * (a * a + 4.0 * a2 * a2) / L**2
    res.add(close("E_damp, prescribed damping power", ob.E_damp, Ed, rtol=1e-12, basis="independent",
                  source="pi c Omega (a^2 + (2 a2)^2) per cycle (orthogonal harmonics)", note="measured 1e-15"))
    # DMT through contact
    q = presets.tapping(y_base=0.0)
    ctx.record_params("DMT", q)
    delta = 3e-9  # deepest indentation: net repulsion 5.5e-8 N
    aD = 12e-9
    mD = q.Z + delta - q.a0 - aD  # gap from a0 - delta to a0 - delta + 2 aD
    tipD = mD + aD * np.cos(th)
    obD = observables_from_samples(q, Om, t, tipD, q.Z - tipD)
    tipD3 = tipD + 0.1 * aD * np.sin(2.0 * th)  # asymmetric (see the vdW loop); same deepest point
    obD3 = observables_from_samples(q, Om, t, tipD3, q.Z - tipD3)
    res.add(close("peak attractive force (DMT)", obD.f_peak_att_N, float(ref.tip_force_SI(q, q.a0)), rtol=1e-12,
                  units="N", basis="independent", source="H R / (6 a0^2): the DMT force is largest at D = a0",
                  note="measured 1e-16"))
    rep = (4.0 / 3.0) * q.E_star * math.sqrt(q.R) * delta**1.5 - q.H * q.R / (6.0 * q.a0**2)
    res.add(close("peak repulsive force (DMT)", obD.f_peak_rep_N, rep, rtol=1e-10, units="N", basis="independent",
                  source="(4/3) E* sqrt(R) delta^(3/2) - H R / (6 a0^2) (Johnson 1985, Eq. 4.23)",
                  note="the deepest sample is at th = 0 exactly; measured 1e-15"))
    FmaxD = float(abs(ref.tip_force_SI(q, q.a0 - delta)))
    eD = abs(obD3.E_ts_J) / (math.pi * aD * FmaxD)
    res.add(at_most("E_ts, conservative loop through contact (DMT)", eD, 2e-4, basis="independent",
                    source="oint F dx = 0 for the conservative DMT law",
                    note="|E_ts| / (pi a F_rep) on an asymmetric loop; the kink of F' at a0 leaves an "
                         "algebraic quadrature remainder: measured 5.4e-5 at 512 samples per period "
                         "(1.3e-4, 1.7e-5, 3.3e-6 at 256, 1024, 2048)"))
    # a computed orbit through PeriodicOrbit.observables (orbit_observables: HB states, the system's C):
    # the one-mode linear beam driven at the holder, against the modal closed form
    lin = presets.paper(H=0.0, stretching=False, phi_dc=0.0, c=0.4, Omega=38.0, y_base=1e-10)
    ctx.record_params("linear ROM, base drive", lin)
    orb = ctx.rom_class()(lin, n_modes=1).periodic_orbit(lin.Omega, harmonics=3)
    obo = orb.observables()
    Wc, tipc = ref.one_mode_base_response(lin, lin.Omega)
    res.add(close("orbit observables: amplitude (linear ROM, base drive)", obo.amplitude, abs(tipc), rtol=1e-10,
                  basis="independent", source="|phi_1(1) Omega^2 Y Y0 / (eta b1^4 - Omega^2 + i c Omega)| (references)",
                  note="HB of a linear system is exact at H >= 1; measured 2e-15"))
    res.add(close("orbit observables: phase lag (linear ROM, base drive)", obo.phase_deg,
                  math.degrees(-np.angle(tipc)) % 360.0, atol=1e-8, units="deg", basis="independent",
                  source="-arg(phi_1(1) W): below omega1 the relative tip follows the holder y_b = Y cos(Omega t) "
                         "with a small lag, 4.14 deg at Omega = 38 (phi_1(1) Y0 > 0)",
                  note="measured 2e-14 deg; a reversed sign gives 355.9"))
    res.add(close("orbit observables: E_damp (linear ROM, base drive)", obo.E_damp, math.pi * lin.c * lin.Omega * abs(Wc) ** 2,
                  rtol=1e-10, basis="independent", source="int_0^T c W'^2 dt = pi c Omega |W|^2 per cycle",
                  note="from the orbit's HB states and the system's C = dR/dW'; measured 4e-15"))
    res.tables.append({"title": "Prescribed-loop observables", "columns": ["quantity", "value", "closed form"],
                       "rows": [["phase (deg)", ob.phase_deg, math.degrees(PHI)], ["virial (J)", ob1.virial_J, vir],
                                ["E_ts phase-shifted (J)", ob2.E_ts_J,
                                 ref.vdw_phase_shifted_loop_work_SI(p, D, a, a_x, psi)],
                                ["F_rep DMT (N)", obD.f_peak_rep_N, rep]]})
    return res
