"""Exact Jacobians against central finite differences: ROM, FE and harmonic balance.

Newton is used throughout (static curves, BDF's Jacobian, generalized-alpha, harmonic balance,
shooting), and each Newton needs the exact derivative of its residual. Each Jacobian here is
compared with the central difference (f(x + h e_j) - f(x - h e_j)) / (2 h) of the function it
differentiates, column by column, at states chosen so that every term is active (near the sample,
with velocity, voltage, stretching, damping and the base drive on):

* ROM (2 modes): the right-hand side of the full model and its Jacobian as BDF gets them
  (:func:`deafm_rom.integrate._ode` of :class:`deafm_rom.equations.FullModel`, van der Waals with a
  base drive; DMT in contact), the one-mode float specialisation and the cubic Eq. 45 system, the
  static residual's Jacobian, and the periodic adapter's (K, C, M) = dR/d(W, W', W'')
  (:class:`deafm_rom.periodic.ROMSystem`), per sample and batched;
* FE (4 elements, both formulations): the stiffness tangent df/du of
  :class:`deafm_fe.system.BeamSystem` (stretching, 100 V, van der Waals; DMT in contact) and the
  batched one of the periodic engine;
* HB (H = 3): dRhat/dx and dRhat/dOmega of :func:`deafm.periodic.hb.hb_residual` on both
  models with the base drive;
* the FE's per-sample residuals (time integration, shooting; also M a + c M v + f - F(t) with the
  integrator's applied load) against the batched ones of the frequency-domain engine, and the ROM
  residual r(W, W', W'') at the acceleration W'' the integrator solves for (Sherman-Morrison).

Step and tolerance. The central difference errs by h^2 |f'''| / 6 (truncation) plus
eps |f| / h (round-off); h = eps^(1/3) s balances the two at about eps^(2/3) ~ 4e-11, s the size
over which the function changes in that variable: |x_j| (at least |x|_inf / 100); in contact the
indentation 2 a0 (the Hertz term varies over it, not over |W|); for the FE one |u|_inf for every
DOF. In variables the residual is at most quadratic in (W', W'' of the ROM) central differences
are exact but for round-off, and a relative step 1e-2 is used. For the FE only the nonlinear
part N(u) = f(u) - K_lin u is differenced against J - K_lin (K_lin the code's constant bending +
voltage band; subtracting the same constant matrix on both sides leaves the identity J = df/du
intact), because the bending term is 10^3..10^6 larger and would hide a wrong stretching or tip
tangent in the comparison. Each check is the largest |J_fd - J| relative to the largest |J| of
that block; tolerances are a few times the measured value (noted per check).

Basis: cross-model (the analytic Jacobian against a second evaluation of the derivative through
the residual, a different code path); a term wrong in both the residual and the Jacobian would
not be seen here -- that is for the independent cases.
"""

from __future__ import annotations

import numpy as np

from deafm import presets

from ..checks import at_most

ID = "tangents"
TITLE = "Exact Jacobians (ROM, FE, harmonic balance) against central finite differences"
ORDER = 122
COST = 0.5
EPS3 = np.finfo(float).eps ** (1.0 / 3.0)
QUAD = 1e-2  # relative step in variables the residual is at most quadratic in (fd_jacobian)

#: check name: (bound, measured): the bound about 5x the measured relative error (quick = full;
#: the values are round-off and truncation of the differences, deterministic for a given build)
BOUNDS = {
    "ROM full-system Jacobian (vdw, base drive)": (3e-11, 4.2e-12),
    "ROM full-system Jacobian (DMT in contact)": (2e-8, 3.1e-9),
    "ROM one-mode system Jacobian (vdw)": (3e-11, 5.3e-12),
    "ROM cubic Eq. 45 Jacobian": (1e-10, 1.8e-11),
    "ROM static Jacobian (vdw)": (1e-11, 1.8e-12),
    "ROM periodic tangents K, C, M (vdw, base drive)": (1e-10, 1.6e-11),
    "ROM periodic tangents K, C, M (DMT in contact)": (2e-8, 3.1e-9),
    "ROM batched periodic tangents (vdw, base drive)": (1e-10, 1.6e-11),
    "ROM batched periodic tangents (DMT in contact)": (2e-8, 3.1e-9),
    "FE stiffness tangent, nonlinear part (paper)": (2e-8, 3.9e-9),
    "FE stiffness tangent, nonlinear part (variational)": (2e-8, 3.9e-9),
    "FE stiffness tangent, nonlinear part (DMT in contact)": (8e-8, 1.6e-8),
    "FE batched stiffness tangent (paper)": (2e-11, 3.7e-12),
    "HB Jacobian dRhat/dx (ROM)": (1.5e-9, 2.5e-10),
    "HB dRhat/dOmega (ROM, base drive)": (5e-11, 5.0e-12),
    "HB Jacobian dRhat/dx (FE)": (1.5e-9, 3.2e-10),
    "HB dRhat/dOmega (FE, base drive)": (5e-11, 7.9e-12),
    "ROM residual at the integrator's acceleration (vdw, base drive)": (1e-13, 0.0),
    "ROM residual at the integrator's acceleration (DMT in contact)": (1e-13, 0.0),
    "FE residual and applied load: per sample vs batched (base drive)": (1e-13, 0.0),
}
CHECKS = tuple(BOUNDS)


def fd_jacobian(fun, x, sizes=None, factor=EPS3):
    """Central-difference Jacobian of fun at x, the step of column j eps^(1/3) times the size over
    which the function changes in x_j: ``sizes[j]`` if given (in contact: the indentation, far below
    |x|), else max(|x_j|, |x|_inf / 100) (positions, velocities and accelerations differ by Omega
    and Omega^2, so each variable gets its own). ``factor`` replaces eps^(1/3) where the function is
    at most quadratic in x (the ROM residual in W' and W''): central differences are then exact but
    for round-off, which a larger step lowers."""
    x = np.asarray(x, dtype=float)
    floor = max(1e-2 * float(np.max(np.abs(x))), 1e-300)
    cols = []
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h = factor * (max(abs(float(x[j])), floor) if sizes is None else float(sizes[j]))
        cols.append((np.asarray(fun(x + e)) - np.asarray(fun(x - e))) / (2.0 * h))
    return np.array(cols).T


def rel_err(J_fd, J):
    J_fd, J = np.atleast_2d(J_fd), np.atleast_2d(J)
    return float(np.max(np.abs(J_fd - J)) / np.max(np.abs(J)))


def _batch_errors(sys_, X, Xd, Xdd, t, sz, K, C, M):
    """FD errors of one sample's batched (K, C, M) against the batched residual."""
    def R(a, b, c):
        return sys_.residual_batch(a[None], b[None], c[None], t)[0]

    return (rel_err(fd_jacobian(lambda z: R(z, Xd, Xdd), X, sz), K),
            rel_err(fd_jacobian(lambda z: R(X, z, Xdd), Xd, factor=QUAD), C),
            rel_err(fd_jacobian(lambda z: R(X, Xd, z), Xdd, factor=QUAD), M))


def _rom_states(rom, near):
    """A 2-mode state (W, W') with the tip at ``near`` times Z and a tip velocity of order Omega w1."""
    Z = rom.nd.Z
    p = rom.p
    W = np.array([1.0, 0.3])
    W *= near * Z / (p @ W)
    Wd = np.array([-0.8, 0.5]) * 40.0 * near * Z / abs(p[0])
    return W, Wd


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    BeamFE = ctx.fe_class()
    from deafm.periodic.fourier import real_basis
    from deafm.periodic.hb import hb_residual
    from deafm_fe.periodic import FESystem
    from deafm_rom.equations import CubicModel, FullModel, OneModeFullModel
    from deafm_rom.integrate import _ode
    from deafm_rom.periodic import ROMSystem

    measured = {}
    # -- parameter sets: vdw with every term and a base drive; DMT (tapping) ----------------------
    p_vdw = presets.paper(c=0.2, phi_ac=20.0, Omega=40.0, y_base=2e-11)
    p_dmt = presets.tapping(phi_ac=20.0)
    ctx.record_params("vdw, base drive", p_vdw)
    ctx.record_params("DMT (tapping)", p_dmt)
    t0 = 0.37  # a time where cos and sin of the drive are both O(1)
    with ctx.timer("ROM"):
        rom = ROM(p_vdw, n_modes=2)
        W, Wd = _rom_states(rom, 0.5)
        fun, jac = _ode(FullModel(rom))
        y = np.concatenate([W, Wd])
        measured["ROM full-system Jacobian (vdw, base drive)"] = rel_err(
            fd_jacobian(lambda z: fun(t0, z), y), jac(t0, y))
        rom_d = ROM(p_dmt, n_modes=2)
        Zd, a0 = rom_d.nd.Z, rom_d.nd.a0
        Wc = np.array([1.0, 0.3])
        Wc *= (Zd + 0.5 * a0 + 2.0 * a0) / (rom_d.p @ Wc)  # indentation 2 a0 at t0 (|y_b| < a0/2)
        Wcd = np.array([-0.8, 0.5]) * 40.0 * Zd / abs(rom_d.p[0])
        fun_d, jac_d = _ode(FullModel(rom_d))
        yc = np.concatenate([Wc, Wcd])
        # the Hertz term varies over the indentation (2 a0), not over |W|: modal steps of that size
        sz_c = np.concatenate([2.0 * a0 / np.abs(rom_d.p), np.abs(Wcd)])
        measured["ROM full-system Jacobian (DMT in contact)"] = rel_err(
            fd_jacobian(lambda z: fun_d(t0, z), yc, sz_c), jac_d(t0, yc))
        rom1 = ROM(p_vdw.replace(y_base=0.0), n_modes=1)
        f1, j1 = _ode(OneModeFullModel(rom1))
        y1 = np.array([0.5 * rom1.nd.Z / rom1.p[0], 40.0 * 0.5 * rom1.nd.Z])
        measured["ROM one-mode system Jacobian (vdw)"] = rel_err(fd_jacobian(lambda z: f1(t0, z), y1), j1(t0, y1))
        fc, jc = _ode(CubicModel(rom1.coefficients, rom1.nd))
        measured["ROM cubic Eq. 45 Jacobian"] = rel_err(fd_jacobian(lambda z: fc(t0, z), y1), jc(t0, y1))
        measured["ROM static Jacobian (vdw)"] = rel_err(
            fd_jacobian(lambda z: rom.static_residual(z)[0], W), rom.static_residual(W)[1])
        Wdd = np.array([0.7, -0.4]) * 1600.0 * 0.5 * rom.nd.Z / abs(rom.p[0])
        for label, sys_, (X, Xd), sz in (("vdw, base drive", ROMSystem(rom), (W, Wd), None),
                                         ("DMT in contact", ROMSystem(rom_d), (Wc, Wcd), sz_c[:2])):
            K, C, M = sys_.tangents(X, Xd, Wdd, t0)
            e = max(rel_err(fd_jacobian(lambda z: sys_.residual(z, Xd, Wdd, t0), X, sz), K),
                    rel_err(fd_jacobian(lambda z: sys_.residual(X, z, Wdd, t0), Xd, factor=QUAD), C),
                    rel_err(fd_jacobian(lambda z: sys_.residual(X, Xd, z, t0), Wdd, factor=QUAD), M))
            measured[f"ROM periodic tangents K, C, M ({label})"] = e
        tb = np.array([t0, 1.1])
        for label, sys_, (W0, Wd0), sz in (("vdw, base drive", ROMSystem(rom), (W, Wd), None),
                                           ("DMT in contact", ROMSystem(rom_d), (Wc, Wcd), sz_c[:2])):
            # the second sample: the vdw state halved, the contact state at the other time
            pairs = ((W0, Wd0), (0.5 * W0 if sz is None else W0, -Wd0))
            Kb, Cb, Mb = sys_.tangents_batch(np.array([q[0] for q in pairs]), np.array([q[1] for q in pairs]),
                                             np.array([Wdd, Wdd]), tb)
            e = 0.0
            for j, (X, Xd) in enumerate(pairs):
                e = max(e, *_batch_errors(sys_, X, Xd, Wdd, tb[j:j + 1], sz, Kb[j], Cb[j], Mb[j]))
            measured[f"ROM batched periodic tangents ({label})"] = e

        # the residual form at the acceleration the integrator solves for (M^-1 by Sherman-Morrison),
        # relative to its largest term, the inertia M W'', at two samples
        for label, r_, (X, Xd) in (("vdw, base drive", rom, (W, Wd)), ("DMT in contact", rom_d, (Wc, Wcd))):
            eq = FullModel(r_)
            Xs, Xds = np.array([X, X]).T, np.array([Xd, -Xd]).T
            a = eq.acceleration(Xs, Xds, tb)
            r = eq.residual(Xs, Xds, a, tb)
            measured[f"ROM residual at the integrator's acceleration ({label})"] = float(
                np.max(np.abs(r)) / np.max(np.abs(np.einsum("Nab,bN->aN", eq.tangents(Xs, Xds, a, tb)[2], a))))
    # -- FE ------------------------------------------------------------------------------------
    with ctx.timer("FE"):
        for form in ("paper", "variational"):
            fe = BeamFE(p_vdw, n_elements=4, formulation=form)
            s = fe.system
            x = np.asarray(fe.nodes)[1:]
            u = np.zeros(s.n)
            u[0::2] = 0.5 * s.Z * (x / x[-1]) ** 2  # tip at half the gap, a smooth shape
            u[1::2] = 0.5 * s.Z * 2.0 * x / x[-1] ** 2
            Kl = s.layout.to_dense(s.linear_band(s.voltage(t0)))
            J = s.stiffness_tangent(u, t0, fmt="dense")
            # one step size for every DOF (|u|_inf): the slopes near the clamp are small but the
            # stretching term couples them to the tip (measured 3.9e-9 against 2.7e-8 per-DOF)
            same = np.full(s.n, float(np.max(np.abs(u))))
            measured[f"FE stiffness tangent, nonlinear part ({form})"] = rel_err(
                fd_jacobian(lambda z: s.internal_force(z, t0) - Kl @ z, u, same), J - Kl)
            if form == "paper":
                Kb = s.stiffness_tangent_batch(np.array([u, 0.5 * u]), np.array([t0, 1.1]))
                e = 0.0
                for j, (uu, tt) in enumerate(((u, t0), (0.5 * u, 1.1))):
                    e = max(e, rel_err(fd_jacobian(lambda z: s.internal_force(z, tt), uu, same), Kb[j]))
                measured["FE batched stiffness tangent (paper)"] = e
        # the time integrator's applied load (base_force) and residual against the batched residual
        s = BeamFE(p_vdw, n_elements=4).system
        x = np.asarray(s.nodes)[1:]
        u = np.zeros(s.n)
        u[0::2] = 0.5 * s.Z * (x / x[-1]) ** 2
        ut, utt = 40.0 * u[::-1].copy(), -1600.0 * u
        Rb = s.residual_batch(np.array([u, u]), np.array([ut, ut]), np.array([utt, utt]), tb)
        Rs = np.array([s.residual(u, ut, utt, tt) for tt in tb])
        Ra = np.array([s.M @ (utt + s.c * ut) + s.internal_force(u, tt) - s.applied_force(tt) for tt in tb])
        measured["FE residual and applied load: per sample vs batched (base drive)"] = max(rel_err(Rs, Rb),
                                                                                          rel_err(Ra, Rb))
        fe = BeamFE(p_dmt, n_elements=4, formulation="paper")
        s = fe.system
        x = np.asarray(fe.nodes)[1:]
        tip = s.Z + 2.5 * s.a0  # indentation about 2 a0 over the holder's |y_b| < a0/2
        u = np.zeros(s.n)
        u[0::2] = tip * (x / x[-1]) ** 2
        u[1::2] = tip * 2.0 * x / x[-1] ** 2
        Kl = s.layout.to_dense(s.linear_band(s.voltage(t0)))
        # steps of the indentation's size (2 a0) at every DOF, as for the ROM in contact
        measured["FE stiffness tangent, nonlinear part (DMT in contact)"] = rel_err(
            fd_jacobian(lambda z: s.internal_force(z, t0) - Kl @ z, u, np.full(s.n, 2.0 * s.a0)),
            s.stiffness_tangent(u, t0, fmt="dense") - Kl)
    # -- harmonic balance ------------------------------------------------------------------------
    basis = real_basis(3)
    with ctx.timer("HB"):
        for label, sys_ in (("ROM", ROMSystem(rom)), ("FE", FESystem(BeamFE(p_vdw, n_elements=4).system))):
            n = sys_.n
            u_s = np.asarray(sys_.static_state(), dtype=float)
            c = np.zeros((7, n))
            c[0] = u_s
            rng = np.random.default_rng(18)
            amp = 0.2 * sys_.nd.Z if label == "ROM" else 0.2 * sys_.system.Z
            # harmonics with a tip amplitude of about 0.3 Z: shapes proportional to the static one
            shape = u_s / (sys_.tip_value(u_s) if sys_.tip_value(u_s) != 0 else 1.0)
            for k in range(1, 7):
                c[k] = shape * amp * rng.uniform(-1, 1) / k
            xh = c.ravel()
            R, J, dOm = hb_residual(sys_, basis, 1, xh)
            measured[f"HB Jacobian dRhat/dx ({label})"] = rel_err(
                fd_jacobian(lambda z: hb_residual(sys_, basis, 1, z, jacobian=False)[0], xh), J)
            Om = float(sys_.Omega)
            dO = EPS3 * Om
            fd = (hb_residual(sys_.at(Omega=Om + dO), basis, 1, xh, jacobian=False)[0]
                  - hb_residual(sys_.at(Omega=Om - dO), basis, 1, xh, jacobian=False)[0]) / (2.0 * dO)
            measured[f"HB dRhat/dOmega ({label}, base drive)"] = rel_err(fd[:, None], dOm[:, None])
    for name, (bound, typical) in BOUNDS.items():
        if "per sample vs batched" in name:
            res.add(at_most(name, measured[name], bound, basis="cross-model",
                            source="the batched residual (harmonic balance, Hill) at the same samples",
                            note=f"max |R_sample - R_batch| / max |R|; measured {typical:.2g} (the same equations "
                                 "summed in another order; a sign or term differing between the time-domain "
                                 "and the frequency-domain paths is O(1))"))
            continue
        if "integrator's acceleration" in name:
            res.add(at_most(name, measured[name], bound, basis="consistency",
                            source="the residual form r(W, W', W'') of deafm_rom.equations at the W'' its "
                                   "Sherman-Morrison solve returns",
                            note=f"max |r| / max |M W''|; measured {typical:.2g} (round-off; a wrong term in "
                                 "the solve for W'' that the residual form does not share is O(1))"))
            continue
        res.add(at_most(name, measured[name], bound, basis="cross-model",
                        source="central finite differences of the residual the Jacobian differentiates",
                        note=f"max |J_fd - J| / max |J|; measured {typical:.2g} (truncation and round-off of "
                             "the differences), bound about 5x that"))
    res.tables.append({"title": "Finite-difference errors of the exact Jacobians (relative to max |J|)",
                       "columns": ["Jacobian", "max |J_fd - J| / max |J|", "bound"],
                       "rows": [[k, measured[k], BOUNDS[k][0]] for k in BOUNDS]})
    return res
