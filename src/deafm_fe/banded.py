"""Band storage for the Hermite beam matrices and LAPACK banded LU (dgbsv / dgbtrf / dgbtrs).

With DOFs (w, w') interleaved node by node, an element couples free DOFs i, j with |i - j| <= 3,
so every matrix here (mass, bending, both voltage operators, the nonlinear tangent) has
``kl = ku = 3``. Storage follows LAPACK's ``dgbtrf``: ``ab`` has ``2 kl + ku + 1 = 10`` rows and
A[i, j] sits at ``ab[kl + ku + i - j, j]``; the top ``kl`` rows are workspace for the LU fill-in.
Element matrices are summed into that array through precomputed flat indices and ``np.bincount``,
so an assembly is one vectorised call whatever the mesh size.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.linalg import blas, lapack

__all__ = ["BandLayout", "banded_solve", "BandedLU", "BandMatVec"]

KL = KU = 3


class BandLayout:
    """Flat band-storage indices for element matrices on ``n`` free DOFs.

    ``edofs`` (n_el, 4) maps local to free DOFs, with -1 for DOFs removed by the clamp.
    """

    def __init__(self, n: int, edofs: np.ndarray):
        self.n = int(n)
        self.kl, self.ku = KL, KU
        self.ldab = 2 * KL + KU + 1
        gi = edofs[:, :, None]
        gj = edofs[:, None, :]
        keep = (gi >= 0) & (gj >= 0)
        keep = np.broadcast_to(keep, (edofs.shape[0], 4, 4))
        self._size = self.ldab * self.n
        flat = np.broadcast_to((KL + KU + gi - gj) * self.n + gj, keep.shape)
        # entries of clamped DOFs go to one dummy slot past the end, dropped after the sum
        self._flat = np.where(keep, flat, self._size).reshape(-1)

    def zeros(self) -> np.ndarray:
        return np.zeros((self.ldab, self.n))

    def from_elements(self, Ke: np.ndarray) -> np.ndarray:
        """Band array of the sum of element matrices ``Ke`` (n_el, 4, 4) (row = test function)."""
        out = np.bincount(self._flat, weights=Ke.reshape(-1), minlength=self._size + 1)
        return out[:self._size].reshape(self.ldab, self.n)

    def from_sparse(self, A) -> np.ndarray:
        """Band array of a sparse (n, n) matrix whose bandwidth is at most 3."""
        A = sp.coo_matrix(A)
        if A.nnz and np.max(np.abs(A.row - A.col)) > KL:
            raise ValueError("matrix bandwidth exceeds 3; not a Hermite beam matrix on this layout")
        ab = self.zeros()
        np.add.at(ab, (KL + KU + A.row - A.col, A.col), A.data)
        return ab

    def to_dense(self, ab: np.ndarray) -> np.ndarray:
        """Dense (n, n) matrix of a band array (for eigenvalue problems on small meshes)."""
        n = self.n
        A = np.zeros((n, n))
        for off in range(-KU, KL + 1):  # off = i - j
            j = np.arange(max(0, -off), min(n, n - off))
            A[j + off, j] = ab[KL + KU + off, j]
        return A

    def to_sparse(self, ab: np.ndarray) -> sp.csc_matrix:
        """CSC matrix of a band array: every entry of the band (|i - j| <= 3), explicit zeros
        included, columns in order and rows sorted in each -- one gather through a pattern built
        once per layout (:meth:`_csc_pattern`)."""
        indptr, indices, gather = self._csc_pattern()
        data = np.ascontiguousarray(ab, dtype=float).reshape(-1)[gather]
        return sp.csc_matrix((data, indices, indptr), shape=(self.n, self.n))

    def _csc_pattern(self):
        """(indptr, indices, gather) of the band in CSC order: column j holds rows
        max(0, j - 3) .. min(n - 1, j + 3), and A[i, j] = ab.ravel()[gather] at ab[kl + ku + i - j, j]."""
        pat = getattr(self, "_csc", None)
        if pat is None:
            n = self.n
            j = np.repeat(np.arange(n), 2 * KL + 1)
            i = j + np.tile(np.arange(-KU, KL + 1), n)
            keep = (i >= 0) & (i < n)
            i, j = i[keep], j[keep]
            indptr = np.concatenate([[0], np.cumsum(np.bincount(j, minlength=n))])
            pat = self._csc = (indptr.astype(np.int32), i.astype(np.int32), (KL + KU + i - j) * n + j)
        return pat


def banded_solve(ab: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve A x = b with LAPACK dgbsv (LU with partial pivoting); ``ab`` is not modified."""
    _, _, x, info = lapack.dgbsv(KL, KU, ab, b, overwrite_ab=False, overwrite_b=False)
    if info != 0:
        raise np.linalg.LinAlgError(f"banded LU failed: matrix singular (dgbsv info = {info})")
    return x


class BandedLU:
    """A banded LU factorisation kept for repeated solves (dgbtrf once, dgbtrs per right-hand side)."""

    def __init__(self, ab: np.ndarray):
        self.lu, self.piv, info = lapack.dgbtrf(ab, KL, KU, overwrite_ab=False)
        if info != 0:
            raise np.linalg.LinAlgError(f"banded LU failed: matrix singular (dgbtrf info = {info})")

    def solve(self, b: np.ndarray) -> np.ndarray:
        x, info = lapack.dgbtrs(self.lu, KL, KU, b, self.piv)
        if info != 0:  # pragma: no cover - only for malformed input
            raise np.linalg.LinAlgError(f"dgbtrs failed (info = {info})")
        return x


class BandMatVec:
    """y = alpha A x (+ y) for a band matrix given by its *transposed* storage ``abT`` (n, 10), a C
    array whose ``.T`` is the Fortran-ordered LAPACK band array: BLAS ``dgbmv`` reads it in place,
    the kl empty workspace rows on top acting as zero superdiagonals (ku + kl = 6). scipy's wrapper
    needs n >= 10; smaller systems use a dense product. The array is referenced, not copied."""

    def __init__(self, abT: np.ndarray, layout: "BandLayout"):
        self.n = abT.shape[0]
        self.F = abT.T
        self._dense = layout.to_dense(np.ascontiguousarray(self.F)) if self.n < 2 * KL + KU + 1 else None

    def __call__(self, x: np.ndarray, alpha: float = 1.0, y: np.ndarray | None = None) -> np.ndarray:
        if self._dense is not None:
            out = alpha * (self._dense @ x)
            return out if y is None else np.add(y, out, out=y)
        n = self.n
        if y is None:
            return blas.dgbmv(n, n, KL, KL + KU, alpha, self.F, x)
        # positional (incx, offx, beta, y, incy, offy, trans, overwrite_y): f2py parses keywords
        # slowly (0.4 us of a 1.1 us call at n = 64)
        return blas.dgbmv(n, n, KL, KL + KU, alpha, self.F, x, 1, 0, 1.0, y, 1, 0, 0, 1)
