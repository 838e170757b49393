"""Stability (Ince-Strutt) chart of the static equilibrium: Floquet multipliers of the linear
variational equation M d'' + C d' + K(t) d = 0 about the DC equilibrium u_s, K(t) = dR/du at
(u_s, 0, 0, t) periodic through V(t) of Eq. 40, over a grid of (Omega, amplitude parameter).

The monodromy over one forcing period T = 2 pi / Omega is that of the Gauss method
(:mod:`.gauss`, ``n_steps`` steps). Because the tangents depend on t only through the phase
Omega t, they are sampled once per row at the stage phases and every Omega of the row is
integrated at once (batched linear solves). Boundaries (max |mu| = 1) are located by bisection in
Omega on every row between grid points of different verdict, then joined row to row into curves (a tongue narrower than the Omega grid step
is missed: refine the grid there);
each is labelled by its crossing multiplier: -1 (period doubling: the principal tongue near
2 omega0, ...) or +1 (the first tongue near omega0, ...).
"""

from __future__ import annotations

import numpy as np

from deafm.threads import single_threaded_call

from .gauss import tableau
from .protocol import base_at, dense
from .results import StabilityChart

__all__ = ["stability_chart", "row_monodromies"]

_BATCH_BYTES = 64e6  # the step matrices of a batch of Omegas (FE, 16 elements: ~13 Omegas a batch)
#: Grid points (len(Omega) x len(values)) of a chart at most, unless ``max_points`` says otherwise:
#: each is one monodromy (measured about 1 ms for the one-mode ROM and 20 ms for 8 FE elements at
#: n_steps = 64, so the default is minutes for the ROM); a larger grid is refused before it starts.
MAX_POINTS = 100_000
#: Memory of one row's tangents and one Omega's step matrices at most (bytes): bounds n_steps.
_ROW_BYTES = 2 << 30


def _check_grid(name, a, positive=False, min_size=2):
    try:
        a = np.asarray(a, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers, got {a!r}") from None
    if a.size < min_size or not np.all(np.isfinite(a)) or np.any(np.diff(a) <= 0) or (positive and a[0] <= 0):
        raise ValueError(f"{name} must be a strictly increasing finite array of >= {min_size} value"
                         f"{'s' if min_size > 1 else ''}{' > 0' if positive else ''}, got {a!r}")
    return a


class _Row:
    """The linear periodic system of one row: tangents at the stage phases."""

    def __init__(self, system, u_s, n_steps, stages):
        self.n, self.n_steps, self.stages = system.n, n_steps, stages
        a, b, c = tableau(stages)
        self.a, self.b, self.c = a, b, c
        zero = np.zeros(system.n)
        s1 = system.at(Omega=1.0)  # phase = t at Omega = 1
        ph = 2.0 * np.pi * (np.arange(n_steps)[:, None] + c[None, :]) / n_steps
        self.K = np.empty((n_steps, stages, self.n, self.n))
        self.C = np.empty_like(self.K)
        self.M = np.empty_like(self.K)
        for k in range(n_steps):
            for i in range(stages):
                Kt, Ct, Mt = system_tangents(s1, u_s, zero, ph[k, i])
                self.K[k, i], self.C[k, i], self.M[k, i] = Kt, Ct, Mt

    def multipliers(self, Omegas):
        """Eigenvalues of the monodromy, (len(Omegas), 2n), for each Omega: every step of every
        Omega in one batched solve (in chunks of at most ~:data:`_BATCH_BYTES` of step matrices),
        then the product of the step matrices in step order."""
        Om = np.asarray(Omegas, dtype=float).ravel()
        n, s, N = self.n, self.stages, self.n_steps
        per = 8 * N * (s * n) * (s * n + 2 * n) * 2  # G, rhs and their solve, bytes per Omega
        chunk = max(1, int(_BATCH_BYTES // per))
        out = [self._multipliers(Om[i:i + chunk]) for i in range(0, Om.size, chunk)]
        return np.concatenate(out) if out else np.zeros((0, 2 * n), complex)

    def _multipliers(self, Om):
        n, s, N, a, b, c = self.n, self.stages, self.n_steps, self.a, self.b, self.c
        m = Om.size
        h = (2.0 * np.pi / Om) / N  # (m,)
        a2 = a @ a
        K, C, M = self.K[None], self.C[None], self.M[None]  # (1, N, s, n, n)
        # G[m, k, i, :, j, :] = h^2 (a a)_ij K_ki + h a_ij C_ki + delta_ij M_ki (module docstring of .gauss)
        hh = (h * h)[:, None, None, None, None, None]
        h1 = h[:, None, None, None, None, None]
        G = hh * a2[None, None, :, None, :, None] * K[:, :, :, :, None, :] \
            + h1 * a[None, None, :, None, :, None] * C[:, :, :, :, None, :]
        for i in range(s):
            G[:, :, i, :, i, :] += M[:, :, i]
        rhs = np.empty((m, N, s, n, 2 * n))
        rhs[..., :n] = K
        rhs[..., n:] = (h[:, None] * c[None, :])[:, None, :, None, None] * K + C
        X = -np.linalg.solve(G.reshape(m, N, s * n, s * n), rhs.reshape(m, N, s * n, 2 * n))
        X = X.reshape(m, N, s, n, 2 * n)
        S = np.zeros((m, N, 2 * n, 2 * n))
        beta = (b @ a)[None, :] * (h * h)[:, None]  # (m, s)
        S[:, :, :n] = np.einsum("ms,mksab->mkab", beta, X)
        S[:, :, n:] = h[:, None, None, None] * np.einsum("s,mksab->mkab", b, X)
        eye = np.eye(n)
        S[:, :, :n, :n] += eye
        S[:, :, :n, n:] += h[:, None, None, None] * eye
        S[:, :, n:, n:] += eye
        Phi = S[:, 0]
        for k in range(1, N):
            Phi = S[:, k] @ Phi
        return np.linalg.eigvals(Phi)


def system_tangents(system, u, v, t):
    K, C, M = system.tangents(u, v, np.zeros_like(u), t)
    return dense(K), dense(C), dense(M)


def row_monodromies(system, u_s, Omegas, n_steps=64, stages=2):
    """Multipliers (len(Omegas), 2n) of the static state u_s of ``system`` (one row)."""
    return _Row(system, u_s, n_steps, stages).multipliers(Omegas)


def _locate_edges(row, lo, hi, max_iter):
    """Boundaries max |mu| = 1 in the brackets [lo, hi] (all at once) by bisection. Bisection,
    not a secant: outside a lightly damped tongue max |mu| - 1 is flat at about -c T / 2, and it
    rises steeply inside, which defeats interpolation. ``max_iter`` = 36 halvings take a grid step
    of O(1) to 1e-11. Returns (edges, a point on the unstable side of each)."""
    ulo = np.max(np.abs(row.multipliers(lo)), axis=1) > 1.0
    for _ in range(max_iter):
        mid = 0.5 * (lo + hi)
        um = np.max(np.abs(row.multipliers(mid)), axis=1) > 1.0
        same = um == ulo
        lo = np.where(same, mid, lo)
        hi = np.where(same, hi, mid)
    return 0.5 * (lo + hi), np.where(ulo, lo, hi)


def _link(points, dOm):
    """Join per-row crossings [(row, Omega, kind)] into curves: a crossing continues the curve of
    the previous row whose last point is nearest in Omega (within 3 grid steps) and of its kind."""
    curves = []
    by_row = {}
    for p in points:
        by_row.setdefault(p[0], []).append(p)
    open_curves = []
    for r in sorted(by_row):
        new_open = []
        for (_, om, kind, val) in sorted(by_row[r], key=lambda q: q[1]):
            best = None
            for cv in open_curves:
                if cv["kind"] == kind and cv["row"] == r - 1 and abs(cv["pts"][-1][0] - om) <= 3 * dOm \
                        and (best is None or abs(cv["pts"][-1][0] - om) < abs(best["pts"][-1][0] - om)):
                    best = cv
            if best is not None:
                open_curves.remove(best)
            else:
                best = {"kind": kind, "pts": []}
                curves.append(best)
            best["pts"].append((om, val))
            best["row"] = r
            new_open.append(best)
        open_curves = new_open
    return curves


@single_threaded_call  # small dense LU/eig: BLAS threads cost 5-50x here (deafm.threads)
def stability_chart(system, Omega, values, *, parameter="phi_ac", n_steps=64, stages=2,
                    bisection_iterations=36, progress=False, max_points=MAX_POINTS) -> StabilityChart:
    """The chart over ``Omega`` (columns) and ``values`` of ``parameter`` (rows; phi_ac by default).
    The static state is the DC equilibrium of each row (``system.at(parameter=value).static_state()``).
    ``max_points``: the budget of grid points (:data:`MAX_POINTS`); a larger grid, or ``n_steps``
    whose matrices would not fit in :data:`_ROW_BYTES`, is refused (ValueError) before anything runs."""
    if isinstance(max_points, (bool, np.bool_)) or not isinstance(max_points, (int, np.integer)) or max_points < 1:
        raise ValueError(f"max_points must be an integer >= 1 (grid points of the chart), got {max_points!r}")
    sizes = [np.size(a) if isinstance(a, np.ndarray) else (len(a) if hasattr(a, "__len__") else 1)
             for a in (Omega, values)]
    if sizes[0] * sizes[1] > max_points:  # before the grids are converted or anything allocated
        raise ValueError(f"the chart has {sizes[0]} x {sizes[1]} = {sizes[0] * sizes[1]} grid points (Omega x "
                         f"{parameter}), more than max_points = {max_points} (each point is one monodromy); "
                         "give a coarser grid or raise max_points")
    Omega = _check_grid("Omega", Omega, positive=True)  # >= 2 columns: the edges lie between them
    values = _check_grid(parameter, values, min_size=1)  # rows are independent: one is a chart row
    if np.any(base_at(system.at(Omega=1.0), np.linspace(0.0, 2.0 * np.pi, 8)) != 0.0):
        # a moving holder forces the beam directly: there is no static trivial response to chart
        raise ValueError("stability_chart needs a fixed holder (y_base = 0): with a base drive the "
                         "static state is not a response (docs/reference.md#base-excitation)")
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 8:
        raise ValueError(f"n_steps must be an integer >= 8, got {n_steps!r}")
    n, s_ = int(system.n), (int(stages) if isinstance(stages, (int, np.integer)) else 3)
    per_step = 8 * s_ * n * (3 * n + 2 * (s_ * n + 2 * n))  # the row's K, C, M and one Omega's G, rhs
    if n_steps * per_step > _ROW_BYTES:
        raise ValueError(f"n_steps = {n_steps!r} needs {n_steps * per_step / 2 ** 30:.3g} GiB of step matrices for "
                         f"this system of n = {n} coordinates, more than {_ROW_BYTES / 2 ** 30:g} GiB; use at most "
                         f"n_steps = {_ROW_BYTES // per_step}")
    nr, nc = values.size, Omega.size
    maxmu = np.empty((nr, nc))
    points = []
    for r, val in enumerate(values):
        srow = system.at(**{parameter: float(val)})
        row = _Row(srow, srow.static_state(), int(n_steps), stages)
        mu = row.multipliers(Omega)
        maxmu[r] = np.max(np.abs(mu), axis=1)
        uns = maxmu[r] > 1.0
        idx = np.nonzero(uns[1:] != uns[:-1])[0]
        if idx.size:
            edge, side = _locate_edges(row, Omega[idx].copy(), Omega[idx + 1].copy(), bisection_iterations)
            # the kind from the unstable side
            mus = row.multipliers(side)
            for e, m in zip(edge, mus):
                crit = m[np.argmax(np.abs(m))]
                points.append((r, float(e), "period-doubling" if crit.real < 0 else "fold", float(val)))
        if progress:
            import sys

            print(f"  {parameter} = {val:.6g}: {int(np.sum(uns))} unstable of {nc}", file=sys.stderr)
    dOm = float(np.max(np.diff(Omega)))
    curves = _link(points, dOm)
    boundaries = [np.array(c["pts"]) for c in curves]
    return StabilityChart(Omega=Omega, values=values, max_multiplier=maxmu, unstable=maxmu > 1.0,
                          boundaries=boundaries, parameter=parameter,
                          info={"kinds": [c["kind"] for c in curves],
                                "n_steps": n_steps, "stages": stages})
