"""Pseudo-arclength continuation (Keller) of equilibria R(u, lam) = 0, with fold location.

Used for the static curves of Section 7 (Fig. 12, the gap Delta versus the separation Z of
Eq. 10, with the tip force of Eq. 9/20) by both the ROM (a few unknowns, dense Jacobians) and the
FE (hundreds to thousands of unknowns, ``scipy.sparse`` Jacobians).

The branch is parametrised by the arclength s of the curve in *scaled* coordinates
ũ = u / scale_u, λ̃ = lam / scale_lam, so that unknowns of very different size (FE coefficients of
order 1e-8 next to lam of order 1e-3) weigh alike. Each step:

1. predictor  x_p = x_k + ds τ_k, τ_k the unit tangent, oriented like the previous one;
2. corrector  Newton on the bordered system ::

       [ J_u · S_u   J_lam · s_lam ] [dũ]     [ R(u, lam)                 ]
       [ τ_u^T       τ_λ           ] [dλ̃] = - [ τ_k · (x̃ - x̃_k) - ds     ]

   with the caller's exact Jacobians (so convergence is quadratic);
3. step control on the number of Newton iterations; halving on failure down to ``ds_min``.

A kink is where R is continuous but its Jacobian jumps across a smooth surface k(u, lam) = 0 (the
DMT contact onset g = a0: the tip stiffness jumps from the van der Waals H R / (3 a0^3) to the
contact's 0). Newton cannot cross it (its iterates hop between the two Jacobians), so with
``kink`` given the trace stops the smooth steps at the surface instead: when a predictor would
cross it, or a step has crossed it, the point on the surface is found by Newton on
{R = 0, k = 0}; the branch goes on from there along the tangent of the far side's Jacobian,
oriented into the far side. A crossing where d lam / ds changes sign is a fold of kind "kink"
(the DMT pull-off point).

A fold is a point where d lam / ds changes sign between two accepted points. It is located by
root finding (Brent) on the lam-component of the tangent as a function of the arclength from the
point before it, each evaluation a fully converged corrector; the result is accurate to the
corrector tolerance (lam to ~1e-12 relative: lam is quadratic in s at a fold).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.optimize import brentq

from .progress import current as current_progress
from .errors import SolverError
from .threads import dense_threads

__all__ = ["trace_branch", "Tracer", "TraceOptions", "TracedBranch", "FoldPoint", "default_stability", "solve_at",
           "ContinuationError", "StartError"]

_EPS = np.finfo(float).eps


class ContinuationError(SolverError):
    """A corrector or tangent solve failed (singular matrix, non-finite values, no convergence)."""


class StartError(ContinuationError):
    """No solution could be found at the starting parameter lam0 from u0 (nothing was traced)."""


@dataclass(frozen=True)
class FoldPoint:
    """A turning point of the branch: ``u`` and ``lam`` to solver precision. ``index``: the fold
    lies between branch points ``index`` and ``index + 1``."""

    u: np.ndarray
    lam: float
    index: int
    #: "smooth" (d lam/ds passes through zero) or "kink" (d lam/ds changes sign across a kink, the
    #: fold is the crossing point itself)
    kind: str = "smooth"


@dataclass
class TracedBranch:
    """A traced branch of R(u, lam) = 0 (the periodic one is :class:`deafm.periodic.results.Branch`).
    ``u`` (n_pts, n), ``lam`` (n_pts,), ``stable`` (n_pts,) in continuation order; ``folds`` the
    turning points found; ``info``: ``n_steps`` (accepted), ``n_rejected``, ``newton_iterations`` (total), ``reason`` (why the trace ended), ``residual_history`` (per
    accepted step, the list of ||R||_inf over the corrector iterations), ``scale_u``, ``scale_lam``,
    ``unrefined_folds`` (sign changes of d lam/ds whose refinement failed: their lam interval),
    ``kinks`` (the crossings of the kink surface: branch index and lam)."""

    u: np.ndarray
    lam: np.ndarray
    stable: np.ndarray
    folds: list[FoldPoint]
    info: dict = field(default_factory=dict)


def default_stability(u, lam, J) -> bool:
    """Stable when no eigenvalue of J = dR/du has a negative real part.

    This is the static test for R = (internal force) - (load): J must be positive (semi)definite.
    A negative real part is counted only beyond rounding, Re(mu) < -1e-12 max|mu|, so the
    zero eigenvalue at a fold itself does not flip the flag at random. Dense J: all eigenvalues
    (``numpy.linalg.eigvals``). Sparse J with more than 400 unknowns: the 6 eigenvalues nearest 0
    (shift-invert ``scipy.sparse.linalg.eigs``) -- the ones that cross at a fold; pass your own
    ``stability`` when a different criterion is needed (e.g. flutter of a follower load, which a
    static Jacobian cannot show).
    """
    if sp.issparse(J):
        n = J.shape[0]
        if n > 400:
            try:
                mu = spla.eigs(sp.csc_matrix(J, dtype=float), k=min(6, n - 2), sigma=0.0, which="LM",
                               return_eigenvectors=False)
                return bool(np.all(mu.real >= -1e-12 * abs(spla.norm(J, ord=np.inf))))
            except (RuntimeError, spla.ArpackError):  # J exactly singular at the shift: dense below
                pass
        J = J.toarray()
    mu = np.linalg.eigvals(np.atleast_2d(np.asarray(J, dtype=float)))
    scale = np.max(np.abs(mu)) if mu.size else 0.0
    return bool(np.all(mu.real >= -1e-12 * scale))


# --------------------------------------------------------------------------------------------
# linear algebra of the bordered system

#: A sparse J_u of at most this many unknowns is bordered and solved dense: below it LAPACK's LU
#: beats SuperLU's setup (measured on the FE tangent, bordered: 73 against 293 us at 32 unknowns,
#: 321 against 427 us at 128; at 256 the sparse LU is the faster, 0.7 against 2.6 ms).
DENSE_BORDERED_MAX = 128


def _bordered_solve(Ju, Jl, row_u, row_l, rhs_top, rhs_bot, su, sl):
    """Solve [[Ju diag(su), Jl sl], [row_u^T, row_l]] [a; b] = [rhs_top; rhs_bot] (a sparse Ju of
    at most :data:`DENSE_BORDERED_MAX` unknowns as a dense matrix)."""
    n = Jl.shape[0]
    if sp.issparse(Ju) and n <= DENSE_BORDERED_MAX:
        Ju = Ju.toarray()
    if sp.issparse(Ju):
        M = _bordered_csc(Ju, Jl, row_u, row_l, su, sl)
        try:
            lu = spla.splu(M)
        except RuntimeError as exc:  # "Factor is exactly singular"
            raise ContinuationError(f"bordered matrix is singular ({exc})") from exc
        x = lu.solve(np.concatenate([rhs_top, [rhs_bot]]))
    else:
        Ju = np.asarray(Ju, dtype=float).reshape(n, n)
        M = np.empty((n + 1, n + 1))
        M[:n, :n] = Ju * su
        M[:n, n] = Jl * sl
        M[n, :n] = row_u
        M[n, n] = row_l
        try:
            with dense_threads(M.shape[0]):  # BLAS threads pay from ~1000 unknowns (deafm.threads)
                x = np.linalg.solve(M, np.concatenate([rhs_top, [rhs_bot]]))
        except np.linalg.LinAlgError as exc:
            raise ContinuationError(f"bordered matrix is singular ({exc})") from exc
    if not np.all(np.isfinite(x)):
        raise ContinuationError("bordered solve gave non-finite values")
    return x[:n], x[n]


def _bordered_csc(Ju, Jl, row_u, row_l, su, sl):
    """The bordered matrix in CSC form, built from J_u's CSC arrays (each column gains its border-row
    entry at row n; the last column is [J_lam sl; row_l])."""
    n = Jl.shape[0]
    A = sp.csc_matrix(Ju, dtype=float)
    A.sum_duplicates()
    A.sort_indices()
    counts = np.diff(A.indptr)
    data = A.data * np.repeat(np.broadcast_to(np.asarray(su, dtype=float), (n,)), counts)
    ends = A.indptr[1:]
    indices = np.concatenate([np.insert(A.indices, ends, n), np.arange(n + 1)])
    data = np.concatenate([np.insert(data, ends, np.asarray(row_u, dtype=float)), Jl * sl, [row_l]])
    indptr = np.concatenate([A.indptr + np.arange(n + 1), [A.indptr[-1] + n + n + 1]])
    return sp.csc_matrix((data, indices.astype(np.int64), indptr.astype(np.int64)), shape=(n + 1, n + 1))


class _Problem:
    """The caller's functions with shape checks and failures turned into ContinuationError."""

    def __init__(self, residual, jac_u, jac_lam, n):
        self._r, self._ju, self._jl, self.n = residual, jac_u, jac_lam, n
        self.nfev = self.njev = 0

    def _call(self, f, *args):
        try:
            with np.errstate(all="raise"):
                return f(*args)
        except (ValueError, FloatingPointError, ZeroDivisionError, OverflowError) as exc:
            raise ContinuationError(f"{getattr(f, '__name__', 'callback')} failed: {exc}") from exc

    def R(self, u, lam):
        self.nfev += 1
        r = np.asarray(self._call(self._r, u, lam), dtype=float).reshape(-1)
        if r.shape != (self.n,):
            raise ValueError(f"residual must return shape ({self.n},), got {r.shape}")
        if not np.all(np.isfinite(r)):
            raise ContinuationError(f"residual is not finite at lam={lam!r}")
        return r

    def J(self, u, lam):
        self.njev += 1
        Ju = self._call(self._ju, u, lam)
        if not sp.issparse(Ju):
            Ju = np.atleast_2d(np.asarray(Ju, dtype=float))
        if Ju.shape != (self.n, self.n):
            raise ValueError(f"jac_u must return shape ({self.n}, {self.n}), got {Ju.shape}")
        Jl = np.asarray(self._call(self._jl, u, lam), dtype=float).reshape(-1)
        if Jl.shape != (self.n,):
            raise ValueError(f"jac_lam must return shape ({self.n},), got {Jl.shape}")
        return Ju, Jl


def _corrector(prob, u, lam, *, su, sl, row, target, anchor, tol, max_iter, wu=1.0):
    """Newton on R = 0 plus the linear constraint ``row`` · (x̃ - anchor~) = target, ``row`` = (row_u,
    row_l) in scaled coordinates and ``anchor`` = (u_a, lam_a).

    Returns (u, lam, n_iter, residual_norms), n_iter the number of linear solves. Raises
    ContinuationError on failure. Converged when the scaled Newton update ||dx̃||_inf <= tol. In
    ill-conditioned systems (fine FE meshes) rounding can keep the updates above tol: updates that
    stop halving (after the third) while below sqrt(tol) are accepted as the rounding floor.
    (A residual test such as |R| <= eps |J||u| is not used: with the cancellation in K u it
    accepts iterates far less accurate than Newton can reach.)
    """
    row_u, row_l = row
    ua, la = anchor

    def border(u, lam):
        return row_u @ ((u - ua) / su) + row_l * (lam - la) / sl - target, row_u, row_l

    return _bordered_newton(prob, u, lam, border, su=su, sl=sl, tol=tol, max_iter=max_iter, wu=wu,
                            what="corrector")


def rounding_floor(step, prev, it, tol) -> bool:
    """Newton's rounding-floor acceptance shared by the solvers of the project: from the third
    update on, an update that did not halve (``step > prev / 2``) while below sqrt(tol) is the
    floor that rounding keeps the iterates on (fine FE meshes: cond ~ n_elements^4)."""
    return it > 2 and step > 0.5 * prev and step <= np.sqrt(tol)


def _bordered_newton(prob, u, lam, border, *, su, sl, tol, max_iter, wu, what):
    """Newton on {R(u, lam) = 0, b(u, lam) = 0}, ``border(u, lam)`` -> (b, db/du~, db/dlam~) in
    scaled coordinates; converged when the scaled update <= tol or at the rounding floor
    (:func:`rounding_floor`). Returns (u, lam, n_iter, residual_norms)."""
    hist = []
    prev = step = np.inf
    for it in range(1, max_iter + 1):
        r = prob.R(u, lam)
        hist.append(float(np.max(np.abs(r))))
        c, row_u, row_l = border(u, lam)
        Ju, Jl = prob.J(u, lam)
        du, dl = _bordered_solve(Ju, Jl, row_u, row_l, -r, -c, su, sl)
        u = u + du * su
        lam = lam + dl * sl
        step = max(wu * float(np.max(np.abs(du))) if du.size else 0.0, abs(dl))
        if step <= tol or rounding_floor(step, prev, it, tol):
            hist.append(float(np.max(np.abs(prob.R(u, lam)))))
            return u, lam, it, hist
        prev = step
    raise ContinuationError(f"{what} did not converge in {max_iter} iterations "
                            f"(last scaled update {step:.3e}, tol {tol:.1e})")


def _tangent(prob, u, lam, su, sl, ref):
    """Unit tangent in scaled coordinates, oriented so that ref · τ > 0 (``ref`` = (ref_u, ref_l))."""
    Ju, Jl = prob.J(u, lam)
    tu, tl = _bordered_solve(Ju, Jl, ref[0], ref[1], np.zeros(prob.n), 1.0, su, sl)
    nrm = np.sqrt(tu @ tu + tl * tl)
    return tu / nrm, tl / nrm, Ju


def solve_at(residual, jac_u, u0, lam, *, tol=1e-12, max_iter=30, scale_u=None):
    """Newton for R(u, lam) = 0 at fixed ``lam`` (a single equilibrium), exact Jacobian ``jac_u``.

    Returns ``(u, info)``; ``info`` holds ``iterations`` and ``residual_norms`` (||R||_inf per
    iteration, for convergence checks). Converged when the update is below ``tol`` in the units of
    ``scale_u`` (default max(|u0|_inf, tiny)). Raises :class:`ContinuationError` on failure.
    """
    u0 = np.atleast_1d(np.asarray(u0, dtype=float))
    n = u0.size
    su = _default_scale_u(u0, scale_u)
    prob = _Problem(residual, jac_u, lambda u, lam: np.zeros(n), n)
    # the constraint row fixes lam: [0 ... 0, 1] (dλ̃ = 0)
    u, lam_out, it, hist = _corrector(prob, u0.copy(), float(lam), su=su, sl=1.0, row=(np.zeros(n), 1.0),
                                      target=0.0, anchor=(u0, float(lam)), tol=tol, max_iter=max_iter)
    return u, {"iterations": it, "residual_norms": hist, "nfev": prob.nfev, "njev": prob.njev}


def _default_scale_u(u0, scale_u):
    if scale_u is None:
        m = float(np.max(np.abs(u0))) if u0.size else 0.0
        return m if m > 0 else 1.0
    su = np.asarray(scale_u, dtype=float)
    if not (su.ndim == 0 or su.shape == u0.shape) or not np.all(np.isfinite(su)) or np.any(su <= 0):
        raise ValueError(f"scale_u must be a positive finite scalar or an array of shape {u0.shape}, "
                         f"got {scale_u!r}")
    return su if su.ndim else float(su)


# --------------------------------------------------------------------------------------------
# the options and the tracer

def _real(name, value) -> float:
    """A real number (not a bool, a string or None), or ValueError naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    return float(value)


def _count(name, value, what) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer, float, np.floating)) \
            or not np.isfinite(value) or int(value) != value or value < 1:
        raise ValueError(f"{name} must be a positive integer ({what}), got {value!r}")
    return int(value)


@dataclass(frozen=True, eq=False)
class TraceOptions:
    """How a branch is traced: one validated object passed from the verbs down to :class:`Tracer`
    (the static curves, the periodic branches of :mod:`deafm.periodic.branches`). Each default is
    documented here only; a layer with other defaults keeps one instance of its own
    (e.g. :data:`deafm.periodic.branches.HB_TRACE`) and changes it with :meth:`replace`.
    """

    #: initial step in scaled arclength (the u-part the RMS of u / scale_u, the lam-part lam / scale_lam)
    ds: float = 0.02
    #: smallest step: a corrector that fails below it ends the trace ("ds_min: ...")
    ds_min: float = 1e-9
    #: largest step
    ds_max: float = 0.2
    #: +1 or -1, the initial sign of d lam
    direction: int = -1
    #: continuation steps at most (the branch has at most max_steps + 1 points)
    max_steps: int = 2000
    #: the corrector has converged when the scaled Newton update ||dx~||_inf <= tol
    tol: float = 1e-12
    #: corrector iterations per step at most (4 x for the start point)
    max_newton: int = 12
    #: the step grows or shrinks (by at most 2) towards this many corrector iterations
    newton_target: int = 4
    #: refine each fold (a sign change of d lam/ds) by Brent's method
    locate_folds: bool = True
    #: scalar or (n,) array; None: adaptive, max(|u|_inf, |u_start|_inf) at each point (or, when the
    #: start is u = 0, the size of the initial tangent du/dlam times scale_lam)
    scale_u: object = None
    #: None: |lam0| (1 when lam0 = 0)
    scale_lam: float | None = None

    def __post_init__(self):
        put = object.__setattr__
        if isinstance(self.direction, (bool, np.bool_)) or self.direction not in (-1, 1):
            raise ValueError(f"direction must be +1 or -1, got {self.direction!r}")
        ds, ds_min, ds_max = _real("ds", self.ds), _real("ds_min", self.ds_min), _real("ds_max", self.ds_max)
        if not (0 < ds_min <= ds <= ds_max) or not np.isfinite(ds_max):
            raise ValueError(f"need 0 < ds_min <= ds <= ds_max < inf, got ds_min={ds_min!r}, ds={ds!r}, "
                             f"ds_max={ds_max!r}")
        put(self, "ds", ds), put(self, "ds_min", ds_min), put(self, "ds_max", ds_max)
        if not (0 < _real("tol", self.tol) < 1e-2):
            raise ValueError(f"tol must be in (0, 1e-2), got {self.tol!r}")
        put(self, "max_steps", _count("max_steps", self.max_steps, "continuation steps"))
        put(self, "max_newton", _count("max_newton", self.max_newton, "corrector iterations per step"))
        put(self, "newton_target", _count("newton_target", self.newton_target, "corrector iterations aimed at"))
        if not isinstance(self.locate_folds, (bool, np.bool_)):
            raise ValueError(f"locate_folds must be True or False, got {self.locate_folds!r}")
        if self.scale_lam is not None and not (np.isfinite(_real("scale_lam", self.scale_lam)) and self.scale_lam > 0):
            raise ValueError(f"scale_lam must be positive and finite, got {self.scale_lam!r}")

    def replace(self, **changes) -> "TraceOptions":
        """These options with ``changes`` (validated again); ValueError naming an unknown option."""
        unknown = sorted(set(changes) - {f.name for f in fields(self)})
        if unknown:
            raise ValueError(f"unknown trace option(s) {unknown}; the options are "
                             f"{[f.name for f in fields(self)]}")
        return dataclasses.replace(self, **changes)


def _check_start(u0, lam0, lam_bounds):
    """Validated (u0, lam0, lo, hi) of a trace; ValueError naming the bad one."""
    try:
        u0 = np.atleast_1d(np.asarray(u0, dtype=float)).copy()
    except (TypeError, ValueError):
        raise ValueError(f"u0 must be a non-empty finite 1-d array, got {u0!r}") from None
    if u0.ndim != 1 or u0.size == 0 or not np.all(np.isfinite(u0)):
        raise ValueError(f"u0 must be a non-empty finite 1-d array, got {u0!r}")
    lam0 = _real("lam0", lam0)
    try:
        lo, hi = (_real("lam_bounds", b) for b in lam_bounds)
    except (TypeError, ValueError):
        raise ValueError(f"lam_bounds must be a pair (lo, hi) of numbers, got {lam_bounds!r}") from None
    if not np.isfinite(lam0) or not lo <= lam0 <= hi or not lo < hi:
        raise ValueError(f"lam0 = {lam0!r} must be finite and inside lam_bounds = {lam_bounds!r} (lo < hi)")
    return u0, lam0, lo, hi


class Tracer:
    """Pseudo-arclength continuation of R(u, lam) = 0 (module docstring) as an object with state.

    Built at the corrected start point; each :meth:`step` adds one point (or ends the trace, with
    the reason in :attr:`reason`); :meth:`branch` returns what was traced. The state: the last
    accepted point (``u``, ``lam``), the unit tangent there in scaled coordinates (``tu``, ``tl``),
    the scales (``su`` -- sqrt(n) times the u-scale -- and ``sl``), the next step ``h``, the side
    of the kink surface (``side``: 0 without a kink), and the branch so far.
    """

    def __init__(self, residual: Callable, jac_u: Callable, jac_lam: Callable, u0, lam0: float, *,
                 lam_bounds=(-np.inf, np.inf), options: TraceOptions | None = None,
                 stop: Callable | None = None, stability: Callable | None = None, kink: Callable | None = None):
        opts = TraceOptions() if options is None else options
        if not isinstance(opts, TraceOptions):
            raise ValueError(f"options must be a deafm.continuation.TraceOptions, got {type(opts).__name__}")
        u0, lam0, self.lo, self.hi = _check_start(u0, lam0, lam_bounds)
        self.options, self.stop, self.kink = opts, stop, kink
        self.stability = default_stability if stability is None else stability
        self.sl = abs(lam0) if opts.scale_lam is None and lam0 != 0 else \
            (1.0 if opts.scale_lam is None else float(opts.scale_lam))
        self.prob = _Problem(residual, jac_u, jac_lam, u0.size)
        self.adaptive = opts.scale_u is None

        u, lam = self._start_point(u0, lam0)
        Ju, _ = self.prob.J(u, lam)
        self.tu, self.tl, self.su, self.floor_u, self.rn = self._initial_tangent(u, lam)
        self.u, self.lam = u, lam
        self.U, self.LAM, self.STAB = [u.copy()], [lam], [bool(self.stability(u, lam, Ju))]
        # the folds, the unrefined fold brackets, the kink crossings, the corrector residuals per step
        self.folds, self.unrefined, self.kinks, self.residual_history = [], [], [], []
        self.n_newton = self.n_rejected = 0
        self.reason: str | None = None  # why the trace ended; None while it goes on
        self.h = float(opts.ds)
        self.side = 0.0  # the sign of kink(u, lam) on the present piece (0: no kink, or not yet known)
        if kink is not None:
            k0, ku, kl = _kink_eval(self.prob, kink, u, lam)
            rate = float(ku @ (self.tu * self.su) + kl * self.tl * self.sl)
            self.side = float(np.sign(k0))
            if rate != 0.0 and abs(k0 / rate) <= 1e-9 * self.h:
                self.side = float(np.sign(rate))  # a start on the surface (to round-off): the piece the tangent enters

    # -- the start ------------------------------------------------------------------------------
    def _start_point(self, u0, lam0):
        """The first point: u0 corrected at fixed lam0 (:class:`StartError` if Newton fails)."""
        opts, n, sl = self.options, u0.size, self.sl
        fixed = dict(sl=sl, row=(np.zeros(n), 1.0), target=0.0, tol=opts.tol, max_iter=4 * opts.max_newton)
        su0 = _default_scale_u(u0, opts.scale_u)
        try:
            u, lam, _, _ = _corrector(self.prob, u0, lam0, su=su0, anchor=(u0, lam0), **fixed)
            if opts.scale_u is None and np.max(np.abs(u)) > 0 and not np.max(np.abs(u0)) > 0:
                # u0 = 0 gave the unit scale: polish with the scale of the solution itself
                u, lam, _, _ = _corrector(self.prob, u, lam0, su=float(np.max(np.abs(u))), anchor=(u, lam0), **fixed)
        except ContinuationError as exc:
            raise StartError(f"could not correct the starting point at lam0 = {lam0!r}: {exc}") from exc
        return u, lam

    def _initial_tangent(self, u, lam):
        """Unit tangent (tu, tl) in scaled variables at the first point, with su, floor_u and sqrt(n).

        du/dlam from J_u du = -J_lam, the sign of d lam from ``direction``. The u-part of the arclength
        is the RMS (not the 2-norm) of u / scale_u, so that step sizes do not depend on the number of
        unknowns (FE mesh): internally su = scale_u * sqrt(n). ``floor_u`` (adaptive scaling only) is
        the smallest u-scale the trace will use.
        """
        n, sl, scale_u, direction = u.size, self.sl, self.options.scale_u, self.options.direction
        tu, tl, _ = _tangent(self.prob, u, lam, 1.0, 1.0, (np.zeros(n), 1.0))  # unscaled, tl > 0
        dudl = tu / tl
        rn = np.sqrt(n)
        if scale_u is None:
            floor_u = float(np.max(np.abs(u)))
            if floor_u == 0.0:
                floor_u = float(np.max(np.abs(dudl))) * sl or 1.0
            su = rn * max(floor_u, float(np.max(np.abs(u))))
        else:
            floor_u = None
            su = rn * _default_scale_u(u, scale_u)
        tu = direction * dudl * sl / su
        tl = float(direction)
        nrm = np.sqrt(tu @ tu + tl * tl)
        return tu / nrm, tl / nrm, su, floor_u, rn

    # -- one step -------------------------------------------------------------------------------
    def _on_arc(self, s):
        """The point corrected on the hyperplane normal to the tangent at arclength ``s`` ahead."""
        u, lam, tu, tl, su, sl = self.u, self.lam, self.tu, self.tl, self.su, self.sl
        return _corrector(self.prob, u + s * tu * su, lam + s * tl * sl, su=su, sl=sl, row=(tu, tl), target=s,
                          anchor=(u, lam), tol=self.options.tol, max_iter=self.options.max_newton, wu=self.rn)

    def _predict_correct(self, h):
        """One arclength step of length ``h`` with halving on failure: ``(step, h, n_rejected)``.

        ``step`` is ``(un, ln, iterations, residual_history, tun, tln, J_u)`` on success, or the
        'ds_min: ...' reason string when the step fell below ``ds_min``.
        """
        u, lam, tu, tl, su, sl = self.u, self.lam, self.tu, self.tl, self.su, self.sl
        rejected = 0
        while True:
            try:
                un, ln, it, hist = self._on_arc(h)
                # the corrector moves within the hyperplane normal to the tangent; a landing farther from
                # the predictor than the step itself is another branch (seen at the DMT contact onset,
                # where F'' is unbounded): the step was too long
                du_s = (un - (u + h * tu * su)) / su
                dl_s = (ln - (lam + h * tl * sl)) / sl
                if np.sqrt(du_s @ du_s + dl_s * dl_s) > h:
                    raise ContinuationError("the corrector landed farther from the predictor than the step length")
                tun, tln, Jn = _tangent(self.prob, un, ln, su, sl, (tu, tl))
                if tun @ tu + tln * tl < 0.8:  # turned by > ~37 degrees: the step was too long
                    raise ContinuationError("tangent turned too much in one step")
                return (un, ln, it, hist, tun, tln, Jn), h, rejected
            except ContinuationError as exc:
                rejected += 1
                h *= 0.5
                if h < self.options.ds_min:
                    return (f"ds_min: step fell below ds_min = {self.options.ds_min:g} at lam = {lam!r} ({exc})",
                            h, rejected)

    def _end(self, reason) -> bool:
        self.reason = reason
        return False

    def step(self) -> bool:
        """One step: predictor, corrector with step halving, a kink crossing, fold location, the
        bounds and ``stop``. True when a point was added; False when the trace has ended
        (:attr:`reason`: 'lam_bounds', 'stop', 'ds_min: ...' or 'kink: ...')."""
        if self.reason is not None:
            return False
        opts, prob, kink = self.options, self.prob, self.kink
        u, lam, tu, tl, su, sl, h, side = self.u, self.lam, self.tu, self.tl, self.su, self.sl, self.h, self.side
        crossed = None
        if side and _kink_side(prob, kink, u + h * tu * su, lam + h * tl * sl) == -side:
            crossed = "predictor"  # this step would cross the kink: go to it instead
        else:
            step, h, rejected = self._predict_correct(h)
            self.h = h
            self.n_rejected += rejected
            if isinstance(step, str):
                if not side:
                    return self._end(step)
                crossed = step  # the step failed: is the kink just ahead?
            elif side and _kink_side(prob, kink, step[0], step[1]) == -side:
                crossed = "step"
        if crossed is not None:
            # the kink ahead within the step tried, or within ds_max when the step failed
            reach = h if crossed in ("predictor", "step") else opts.ds_max
            out = self._cross_kink(reach)
            if isinstance(out, str):
                return self._end(f"kink: {out}" if crossed in ("predictor", "step") else f"{crossed} (kink: {out})")
            un, ln, it, hist, tl_end, tun, tln, Jn = out
            step_len = _scaled_distance(u, lam, un, ln, su, sl)
        else:
            un, ln, it, hist, tun, tln, Jn = step
            step_len, tl_end = h, tln  # tl_end: d lam/ds at the end of the smooth piece
        self.n_newton += it

        # fold between (u, lam) and (un, ln)? (kept if inside lam_bounds, even when the step ends the trace)
        if opts.locate_folds and tl * tl_end < 0:
            self._record_fold(step_len, ln, len(self.U) - 1)

        if not self.lo <= ln <= self.hi:  # land exactly on the bound and end
            self.n_newton += self._land_on_bound(un, ln, self.lo if ln < self.lo else self.hi)
            return self._end("lam_bounds")
        if self.stop is not None and self.stop(un, ln):
            return self._end("stop")

        self.u, self.lam, self.tu, self.tl = u, lam, tu, tl = un, ln, tun, tln
        self.U.append(u.copy())
        self.LAM.append(lam)
        self.STAB.append(bool(self.stability(u, lam, Jn)))
        self.residual_history.append(hist)

        if crossed is not None:  # a point on the kink: the far side from here, with the first step
            self.kinks.append({"index": len(self.U) - 1, "lam": float(lam)})
            if opts.locate_folds and tl_end * tl < 0:
                self.folds.append(FoldPoint(u=u.copy(), lam=float(lam), index=len(self.U) - 1, kind="kink"))
            self.side = -side
            self.h = float(np.clip(opts.ds, opts.ds_min, opts.ds_max))
            return True

        # step control on Newton iterations
        self.h = float(np.clip(h * np.clip(opts.newton_target / max(it, 1), 0.5, 2.0), opts.ds_min, opts.ds_max))
        if self.adaptive:  # the unit tangent in the new u-scale, keeping its physical direction
            self.su = self.rn * max(self.floor_u, float(np.max(np.abs(u))))
            tu = tu * su / self.su
            nrm = np.sqrt(tu @ tu + tl * tl)
            self.tu, self.tl = tu / nrm, tl / nrm
        return True

    def branch(self) -> TracedBranch:
        """The branch traced so far (``info`` as in :class:`TracedBranch`)."""
        info = {"n_steps": len(self.U) - 1, "n_rejected": self.n_rejected, "newton_iterations": self.n_newton,
                "reason": self.reason if self.reason is not None else "max_steps",
                "residual_history": self.residual_history, "scale_u": self.su / self.rn, "scale_lam": self.sl,
                "ds_final": self.h, "nfev": self.prob.nfev, "njev": self.prob.njev,
                "unrefined_folds": self.unrefined, "kinks": self.kinks}
        return TracedBranch(u=np.array(self.U), lam=np.array(self.LAM), stable=np.array(self.STAB, dtype=bool),
                      folds=self.folds, info=info)

    # -- the bound, the folds -------------------------------------------------------------------
    def _land_on_bound(self, un, ln, bound):
        """Correct the point at lam = bound (linear guess between the last two) and append it unless
        ``stop`` rejects it or Newton fails there; returns the Newton iterations spent."""
        u, lam = self.u, self.lam
        try:
            ub, lb, it2, _ = _corrector(self.prob, u + (un - u) * (bound - lam) / (ln - lam), bound, su=self.su,
                                        sl=self.sl, row=(np.zeros(u.size), 1.0), target=0.0, anchor=(u, bound),
                                        tol=self.options.tol, max_iter=self.options.max_newton, wu=self.rn)
            if self.stop is None or not self.stop(ub, lb):
                self.U.append(ub)
                self.LAM.append(lb)
                self.STAB.append(bool(self.stability(ub, lb, self.prob.J(ub, lb)[0])))
            return it2
        except ContinuationError:
            return 0

    def _record_fold(self, h, ln, index):
        """Refine the fold bracketed by the step of length ``h`` to lam = ln; append it to ``folds``
        if it lies inside the bounds, or its bracket to ``unrefined`` when the refinement fails (no
        rough value is reported)."""
        try:
            fp = self._locate_fold(h, index)
            if self.lo <= fp.lam <= self.hi:
                self.folds.append(fp)
        except ContinuationError as exc:
            self.unrefined.append({"lam": (self.lam, ln), "index": index, "message": str(exc)})

    def _locate_fold(self, h, index):
        """Arclength s* in (0, h) along the chord of τ where the tangent's lam-component vanishes,
        by Brent's method; each evaluation is a converged corrector."""
        cache = {}

        def point(s):
            if s not in cache:
                us, ls, _, _ = self._on_arc(s)
                t_u, t_l, _ = _tangent(self.prob, us, ls, self.su, self.sl, (self.tu, self.tl))
                cache[s] = (us, ls, t_l)
            return cache[s]

        f = lambda s: self.tl if s == 0.0 else point(s)[2]
        if f(0.0) * f(h) > 0:
            raise ContinuationError("fold not bracketed")
        s_star = brentq(f, 0.0, h, xtol=1e-15 * max(h, 1e-300), rtol=4 * _EPS, maxiter=200)
        us, ls, _ = point(s_star)
        return FoldPoint(u=us, lam=float(ls), index=index)

    # -- crossing a kink surface k(u, lam) = 0 --------------------------------------------------
    def _on_kink(self, u, lam):
        """Newton on {R(u, lam) = 0, k(u, lam) = 0} from (u, lam): the branch's point on the surface.
        Near the surface the iterates may use either side's Jacobian; both are exact there up to the
        jump, which the k-row makes harmless once the iterate is on the surface (semismooth Newton)."""
        prob, kink, su, sl = self.prob, self.kink, self.su, self.sl

        def border(u, lam):
            k, ku, kl = _kink_eval(prob, kink, u, lam)
            return k, ku * su, kl * sl

        return _bordered_newton(prob, u, lam, border, su=su, sl=sl, tol=self.options.tol,
                                max_iter=4 * self.options.max_newton, wu=self.rn, what="the point on the kink surface")

    def _cross_kink(self, reach):
        """From the present point on the side ``side``: the point on the kink surface ahead along the
        tangent (within the scaled arclength ``reach``) and the far side's unit tangent there. Returns
        (u*, lam*, iterations, residual history, the near side's d lam/ds, the far side's tangent
        (tu, tl) and J_u) or a message saying why not."""
        prob, kink = self.prob, self.kink
        u, lam, tu, tl, su, sl, side = self.u, self.lam, self.tu, self.tl, self.su, self.sl, self.side
        k, ku, kl = _kink_eval(prob, kink, u, lam)
        rate = float(ku @ (tu * su) + kl * tl * sl)  # dk/ds along the tangent
        if not rate * side < 0:
            return "the tangent does not point towards the kink surface"
        s_star = -k / rate
        if s_star > reach:
            return f"the kink surface is {s_star:.3g} ahead along the tangent, beyond the reach {reach:.3g}"
        try:
            uk, lk, it, hist = self._on_kink(u + s_star * tu * su, lam + s_star * tl * sl)
            d = max(_scaled_distance(u, lam, uk, lk, su, sl), 1e-300)
            if d > 2.0 * max(reach, s_star):  # Newton found another branch's crossing
                return f"the point on the kink surface is {d:.3g} away, more than twice the reach {reach:.3g}"
            # one-sided Jacobians at the crossing: a step of 1e-7 of the way to it, either side
            eps = 1e-7 * d
            tdir_u, tdir_l = (uk - u) / su / d, (lk - lam) / sl / d
            near = (uk - eps * tdir_u * su, lk - eps * tdir_l * sl)
            far = (uk + eps * tdir_u * su, lk + eps * tdir_l * sl)
            _, tl_n, _ = _tangent(prob, near[0], near[1], su, sl, (tu, tl))
            tu_f, tl_f, Jf = _tangent(prob, far[0], far[1], su, sl, (tu, tl))
        except ContinuationError as exc:
            return str(exc)
        # into the far side: dk/ds of the new tangent has the sign of the approach's
        rate_f = float(ku @ (tu_f * su) + kl * tl_f * sl)
        if rate_f * rate < 0:
            tu_f, tl_f = -tu_f, -tl_f
        elif rate_f == 0.0:
            return "the far side's tangent runs along the kink surface"
        if _kink_side(prob, kink, uk + tu_f * su * eps, lk + tl_f * sl * eps) == side:
            return "the far side's tangent leads back to the near side"
        return uk, lk, it, hist, tl_n, tu_f, tl_f, Jf


def _kink_eval(prob, kink, u, lam):
    k, ku, kl = prob._call(kink, u, lam)
    ku = np.asarray(ku, dtype=float).reshape(-1)
    if ku.shape != (prob.n,) or not np.all(np.isfinite(ku)) or not np.isfinite(k) or not np.isfinite(kl):
        raise ValueError(f"kink must return a finite (k, dk/du of shape ({prob.n},), dk/dlam), got k = {k!r}")
    return float(k), ku, float(kl)


def _kink_side(prob, kink, u, lam) -> float:
    if kink is None:
        return 0.0
    return float(np.sign(_kink_eval(prob, kink, u, lam)[0]))


def _scaled_distance(u, lam, u2, lam2, su, sl):
    du, dl = (u2 - u) / su, (lam2 - lam) / sl
    return float(np.sqrt(du @ du + dl * dl))


def trace_branch(residual: Callable, jac_u: Callable, jac_lam: Callable, u0, lam0: float, *,
                 lam_bounds=(-np.inf, np.inf), stop: Callable | None = None, stability: Callable | None = None,
                 kink: Callable | None = None, options: TraceOptions | None = None, **option_values) -> TracedBranch:
    """Trace the equilibrium branch R(u, lam) = 0 from (u0, lam0) by pseudo-arclength continuation
    (a :class:`Tracer` stepped until it ends or has made ``max_steps`` steps).

    Parameters
    ----------
    residual, jac_u, jac_lam : callables ``(u, lam)`` returning R (n,), dR/du ((n, n) ndarray or
        scipy.sparse) and dR/dlam (n,). Exact Jacobians: the corrector relies on them. A callback
        that raises ``ValueError`` (e.g. gap <= 0 in :mod:`deafm.model`) counts as a failed step.
    u0, lam0 : starting guess; u0 is first corrected at fixed lam0.
    lam_bounds : the trace ends when lam leaves (lo, hi); the last point is put exactly on the bound.
    stop : ``stop(u, lam) -> bool``; True ends the trace (that point is not kept).
    stability : ``stability(u, lam, J) -> bool``; default :func:`default_stability`.
    kink : ``kink(u, lam) -> (k, dk/du (n,), dk/dlam)``, a smooth function whose zero set is where
        R's Jacobian jumps (module docstring); the trace crosses it at a point it puts on it.
    options : a :class:`TraceOptions` (default ``TraceOptions()``), changed by ``option_values``
        (ds, ds_min, ds_max, direction, max_steps, tol, max_newton, newton_target, locate_folds,
        scale_u, scale_lam: their meaning and defaults are :class:`TraceOptions`').

    Raises :class:`StartError` (a :class:`ContinuationError`) when u0 cannot be corrected at lam0.

    Returns
    -------
    TracedBranch. ``info['reason']`` says why it ended: 'lam_bounds', 'stop', 'max_steps' or
    'ds_min: ...' (the corrector failed at the smallest step; the message gives the cause).
    """
    opts = TraceOptions() if options is None else options
    if option_values:
        opts = opts.replace(**option_values)
    tracer = Tracer(residual, jac_u, jac_lam, u0, lam0, lam_bounds=lam_bounds, options=opts, stop=stop,
                    stability=stability, kink=kink)
    report = current_progress()  # the caller's deafm.progress callback, if any (a count: the length is unknown)
    for _ in range(opts.max_steps):
        if report is not None:
            report(None, f"{len(tracer.U)} points, lam = {tracer.lam:.6g}")
        if not tracer.step():
            break
    return tracer.branch()
