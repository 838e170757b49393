"""Fused kernels of the stretching term for the time step: N(u) and its exact tangent band.

The stretching term of the weak forms (docs/reference.md#weak-forms; :mod:`deafm_fe.system`)

* ``"paper"``:       N(u)_a = -beta1 int w'^2 w'' v_a,   dN/du = -beta1 int (2 w' w'' du' + w'^2 du'') v
* ``"variational"``: N(u)_a = (beta1/3) int w'^3 v_a',   dN/du =  beta1 int w'^2 du' v'

is the only part of the semi-discrete balance that changes inside a Newton iteration of
generalized-alpha; the linear part is a fixed band matrix. :class:`StretchKernel` evaluates N and
dN/du with a handful of numpy calls whatever the mesh size, for the hot loop of
:class:`deafm_fe.alpha.GeneralizedAlpha`:

* the element coefficients are a strided *view* of a zero-padded copy of u (no gather);
* w' and w'' at all quadrature points come from one product with the reference Hermite
  derivatives, the h- and slope-scalings folded in on uniform meshes (graded meshes: two scalings);
* the element vectors are one product with the weighted test functions, summed node by node by
  two slice additions;
* the tangent's element matrices are one product of [w' w'', w'^2] with a table that also places
  each entry in its band position, so that assembling the band is one slice addition.

The results equal :meth:`BeamSystem.element_forces` / :meth:`BeamSystem.element_tangent` assembled
(tests/fe check it to round-off); the band comes in LAPACK storage (``banded.py``) but transposed,
as an (n, 10) C array whose ``.T`` is the Fortran-ordered (10, n) array that ``dgbsv`` takes in place.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import as_strided
from scipy.linalg import blas

from .banded import KL, KU

__all__ = ["StretchKernel"]

_LDAB = 2 * KL + KU + 1  # 10 rows of LAPACK band storage
_DIAG = KL + KU  # row of the main diagonal


def _placement():
    """(16, 40) 0/1 table: element entry (a, b) -> position in the transposed band of its nodes.

    Free node j collects the b = 2, 3 columns of element j ("right", slots 0..19) and the b = 0, 1
    columns of element j + 1 ("left", slots 20..39); slot = b' * 10 + band row, row = 6 + a - b.
    """
    P = np.zeros((16, 40))
    for a in range(4):
        for b in range(4):
            row = _DIAG + a - b
            if b >= 2:
                P[4 * a + b, (b - 2) * _LDAB + row] = 1.0
            else:
                P[4 * a + b, 20 + b * _LDAB + row] = 1.0
    return P


class StretchKernel:
    """N(u) and dN/du of the stretching term on one mesh (module docstring).

    ``tangent_factor`` multiplies the tangent (generalized-alpha: d u_mid / d u_{n+1} = 1 - alpha_f).
    :meth:`force` evaluates at u; :meth:`tangent_band_T` is the tangent at the same u. Fields are
    kept quadrature-point-major, (nq, n_el), so that the elementwise products run on contiguous rows.
    Meshes uniform to 1e-10 relative (``linspace`` round-off) use one element length for all.
    """

    def __init__(self, system, tangent_factor: float = 1.0):
        ops = system.ops
        self.n, ne, nq = ops.n, ops.n_elements, len(ops.wq)
        self.ne, self.nq = ne, nq
        self.paper = system.formulation == "paper"
        b1, h, sa, wq = system.beta1, ops.h, ops.sa, ops.wq
        R0, R1, R2 = ops.R
        it = np.dtype(float).itemsize
        self._pad = np.zeros(self.n + 2)  # [0, 0, u]: element e holds pad[2e : 2e + 4]
        self._ueT = as_strided(self._pad, shape=(4, ne), strides=(it, 2 * it), writeable=False)
        self.uniform = uniform = bool(np.ptp(h) <= 1e-10 * h.max())
        pair = lambda k, l: np.einsum("aq,bq->qab", ops.R[k], ops.R[l]).reshape(nq, 16)  # noqa: E731
        if self.paper:
            R = np.hstack([R1, R2])  # fields [w', w'']
            Sf = np.hstack([np.repeat(1 / h[:, None], nq, 1), np.repeat(1 / h[:, None] ** 2, nq, 1)])
            Q = wq[:, None] * R0.T  # test functions v (k = 0)
            Sq = -b1 * h[:, None] * sa
            # tangent terms: X1 = w' w'' on (v, du'), X2 = w'^2 on (v, du''), weights h^(1-k-l)
            T = np.vstack([-2.0 * b1 * wq[:, None] * pair(0, 1), -b1 * wq[:, None] * pair(0, 2)])
            Sx = np.hstack([np.ones((ne, nq)), np.repeat(1 / h[:, None], nq, 1)])
        else:
            R = R1
            Sf = np.repeat(1 / h[:, None], nq, 1)
            Q = wq[:, None] * R1.T  # test functions v' (k = 1); h * (1/h) = 1
            Sq = (b1 / 3.0) * sa
            T = b1 * wq[:, None] * pair(1, 1)
            Sx = np.repeat(1 / h[:, None], nq, 1)
        T = tangent_factor * T
        SS = (sa[:, :, None] * sa[:, None, :]).reshape(ne, 16)
        place = _placement()
        nx = T.shape[0]
        if uniform:  # every scaling is the same for all elements: fold it into the tables
            hm = float(np.mean(h))
            sa0 = np.array([1.0, hm, 1.0, hm])
            scale = lambda A: A.mean(axis=0)  # noqa: E731 - rows equal to 1e-10
            self._Rt = np.ascontiguousarray((sa0[:, None] * R * scale(Sf)[None, :]).T)
            self._Qt = np.ascontiguousarray((Q * scale(Sq)[None, :]).T)
            Tp = (scale(Sx)[:, None] * T * scale(SS)[None, :]) @ place  # (nx, 40): right | left
            # node j = right part of element j + left part of element j + 1: one product with the
            # overlapping window [X_j, X_{j+1}] of the element-major coefficients
            self._Tw = np.vstack([Tp[:, :20], Tp[:, 20:]])
            self._Tr = np.ascontiguousarray(Tp[:, :20])
            self._Xe = np.empty((ne, nx))
            self._W = as_strided(self._Xe, shape=(ne - 1, 2 * nx), strides=(nx * it, it), writeable=False)
        else:
            self._Rt, self._SfT = np.ascontiguousarray(R.T), np.ascontiguousarray(Sf.T)
            self._Qt, self._SqT, self._saT = np.ascontiguousarray(Q.T), np.ascontiguousarray(Sq.T), sa.T.copy()
            self._T, self._Sx, self._SS, self._place = T, Sx, SS, place
        self._X = np.empty((nx, ne))  # tangent coefficients at the points, (terms x nq, n_el)
        self._BT = np.zeros((self.n, _LDAB))  # transposed band of the tangent
        self._BT3 = self._BT.reshape(ne, 2 * _LDAB)
        # band positions of node 0 outside the matrix (rows of the clamped test functions): zero
        self._mask0 = np.ones(2 * _LDAB)
        for jj in range(2):
            for d in range(jj + 1, KU + 1):
                self._mask0[jj * _LDAB + _DIAG - d] = 0.0

    def force(self, u: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Add N(u) to ``out`` (n,) in place and return it; keeps what the tangent needs."""
        self._pad[2:] = u
        self._force(out)
        return out

    @property
    def mid(self) -> np.ndarray:
        """The evaluation point (a view of the kernel's padded buffer) for :meth:`force_mid`."""
        return self._pad[2:]

    def force_mid(self, out: np.ndarray) -> np.ndarray:
        """Add N(``self.mid``) to ``out`` in place (the caller updates ``mid`` itself)."""
        self._force(out)
        return out

    def _force(self, out):
        nq, X = self.nq, self._X
        if self.uniform:
            G = self._Rt @ self._ueT
        else:
            G = self._Rt @ (self._ueT * self._saT)
            G *= self._SfT
        if self.paper:
            w1, w2 = G[:nq], G[nq:]
            np.multiply(w1, w2, out=X[:nq])
            np.multiply(w1, w1, out=X[nq:])
            Y = X[nq:] * w2
        else:
            np.multiply(G, G, out=X)
            Y = X * G
        fe = self._Qt @ Y  # (4, n_el)
        if not self.uniform:
            fe *= self._SqT
        self._fe = fe
        o = out.reshape(self.ne, 2)
        o += fe[2:].T
        o[:-1] += fe[:2, 1:].T

    def last_size(self) -> float:
        """max |element vector entry| of the last :meth:`force`: the size of N, for tolerances."""
        fe = self._fe.ravel()
        return float(abs(fe[blas.idamax(fe)]))

    def tangent_band_T(self) -> np.ndarray:
        """Transposed band (n, 10) of dN/du (times ``tangent_factor``) at the last :meth:`force`."""
        BT3 = self._BT3
        if self.uniform:
            Xe = self._Xe
            Xe[...] = self._X.T
            if self.ne > 1:
                np.matmul(self._W, self._Tw, out=BT3[:-1])
            np.matmul(Xe[-1], self._Tr, out=BT3[-1])
        else:
            K = ((self._X.T * self._Sx) @ self._T * self._SS) @ self._place
            np.add(K[:-1, :20], K[1:, 20:], out=BT3[:-1])
            BT3[-1] = K[-1, :20]
        BT3[0] *= self._mask0
        return self._BT
