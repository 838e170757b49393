"""Linear operators and quadrature kernels of the clamped-free Hermite beam, built once per mesh.

Nondimensional beam x in [0, 1]; DOFs (w, w') at every node, interleaved as in scikit-fem's
``ElementLineHermite`` on a ``MeshLine`` (node i carries global DOFs 2i and 2i+1). The clamp at
x = 0 (w = w' = 0, Eq. 20) removes the first two; the remaining ``n = 2 n_elements`` are the
*free* DOFs and the tip value w(1) is the free DOF ``n - 2``.

The unit-coefficient bilinear forms (the groups of Eq. 18 multiply them in :mod:`deafm_fe.system`)
are written as scikit-fem forms that read like docs/reference.md#weak-forms:

* ``mass``            int u v
* ``bending``         int u'' v''                     (times eta = eta1 + eta2)
* ``voltage_paper``   int u'' v          (row v)      (times beta2 V, "paper": non-symmetric)
* ``voltage_var``     -int u' v'                      (times beta2 V, "variational")

**Why the working matrices are not skfem's assembly.** scikit-fem builds ``ElementLineHermite``
(an ``ElementGlobal``) by inverting a Vandermonde matrix in *global* coordinates on each element;
its conditioning grows like h^-3, and the shape-function values lose digits as the mesh is refined
(measured: max error 2e-8 at 256 elements, 1e-6 at 1024, 2e-3 at 10^4). So the kernels here use
the exact cubic Hermite polynomials on the reference element, mapped affinely:
B_k[e, a, q] = s[e, a] R_k[a, q] / h_e^k with s = (1, h, 1, h) and dx = h_e w_q (5-point Gauss,
exact for the degree-8 integrands w'^2 w'' v and w'^3 v'). :meth:`Operators.skfem_matrices`
assembles the four forms with scikit-fem on the same mesh; tests check both agree on coarse meshes,
where skfem's basis is accurate.

Fields at the quadrature points, element force vectors and element tangents are then small dense
products over all elements at once (BLAS), and gather/scatter are strided views: no assembly, no
Python loop over elements inside Newton or a time step. ``D0, D1, D2`` are the same maps as sparse
matrices (all quadrature points x free DOFs), ``weights`` the matching quadrature weights.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from deafm import validate

from .banded import BandLayout

__all__ = ["Operators", "make_nodes", "hermite_reference"]


def make_nodes(n_elements=32, mesh=None) -> np.ndarray:
    """Node coordinates on [0, 1]: uniform with ``n_elements``, or the given ``mesh`` array.

    A given mesh must start at 0, end at 1 and be strictly increasing (graded meshes allowed).
    """
    if mesh is None:
        return np.linspace(0.0, 1.0, validate.integer_at_least("n_elements", n_elements, 1) + 1)
    x = np.asarray(mesh, dtype=float).ravel()
    if x.size < 2 or not np.all(np.isfinite(x)):
        raise ValueError(f"mesh must hold >= 2 finite node coordinates, got {mesh!r}")
    if x[0] != 0.0 or x[-1] != 1.0 or np.any(np.diff(x) <= 0):
        raise ValueError(
            f"mesh must be strictly increasing from 0 to 1 (nondimensional x), got first={x[0]!r}, "
            f"last={x[-1]!r}, min spacing={np.min(np.diff(x))!r}"
        )
    return x


def hermite_reference(s: np.ndarray, k: int) -> np.ndarray:
    """k-th s-derivative (k = 0, 1, 2) of the cubic Hermite functions on [0, 1], (4, len(s)), in
    the DOF order (w_0, w'_0, w_1, w'_1); the slope functions here are without their factor h."""
    s = np.asarray(s, dtype=float)
    if k == 0:
        return np.stack([1 - 3 * s**2 + 2 * s**3, s - 2 * s**2 + s**3, 3 * s**2 - 2 * s**3, -s**2 + s**3])
    if k == 1:
        return np.stack([-6 * s + 6 * s**2, 1 - 4 * s + 3 * s**2, 6 * s - 6 * s**2, -2 * s + 3 * s**2])
    if k == 2:
        return np.stack([-6 + 12 * s, -4 + 6 * s, 6 - 12 * s, -2 + 6 * s])
    raise ValueError(f"k must be 0, 1 or 2, got {k!r}")


class Operators:
    """Mass, bending and voltage matrices plus quadrature kernels on one mesh (module docstring)."""

    N_QUAD = 5

    def __init__(self, nodes: np.ndarray):
        self.nodes = np.asarray(nodes, dtype=float)
        ne = self.n_elements = len(self.nodes) - 1
        self.n = 2 * ne  # free DOFs
        self.tip = self.n - 2  # index of w(1) among the free DOFs
        self.tip_slope = self.n - 1
        h = self.h = np.diff(self.nodes)
        self.sa = np.stack([np.ones_like(h), h, np.ones_like(h), h], axis=1)  # (ne, 4)

        g, w = np.polynomial.legendre.leggauss(self.N_QUAD)
        self.sq, self.wq = 0.5 * (g + 1.0), 0.5 * w  # reference points and weights on [0, 1]
        self.R = [hermite_reference(self.sq, k) for k in range(3)]  # (4, nq) each
        self.xq = self.nodes[:-1, None] + h[:, None] * self.sq[None, :]  # (ne, nq)
        self.dx = h[:, None] * self.wq[None, :]
        self.weights = self.dx.ravel()
        self.B0, self.B1, self.B2 = (self.sa[:, :, None] * R[None] / (h**k)[:, None, None]
                                     for k, R in enumerate(self.R))

        # element DOFs 2e .. 2e+3 (full numbering); free index = full - 2, -1/-2 for the clamp
        self.edofs = 2 * np.arange(ne)[:, None] + np.arange(4)[None, :] - 2
        self._ss = (self.sa[:, :, None] * self.sa[:, None, :]).reshape(ne, 16)
        self._gidx = self.edofs + 2  # into the padded vector [0, 0, u]
        self.layout = BandLayout(self.n, self.edofs)
        self._P = {}

        W = lambda k, l: np.einsum("q,aq,bq->ab", self.wq, self.R[k], self.R[l])  # noqa: E731
        # linear element matrices: K_e = (s s^T) h^(1-k-l) W(k, l); stored transposed for (u s) @ W^T
        self.Kb_ref_T = W(2, 2).T
        self.KV_ref_T = {"paper": W(0, 2).T, "variational": -W(1, 1).T}
        self.M_ref_T = W(0, 0).T
        self._abs_T = {"Kb": np.abs(self.Kb_ref_T), "M": np.abs(self.M_ref_T),
                       "paper": np.abs(self.KV_ref_T["paper"]),
                       "variational": np.abs(self.KV_ref_T["variational"])}
        # largest |row| sums of the reference matrices, times the h scaling: bounds of |K_e| |u_e|
        self.absrow = {k: float(np.max(np.abs(v).sum(axis=0))) for k, v in self._abs_T.items()}

        ss = self.sa[:, :, None] * self.sa[:, None, :]
        self.M_e = ss * h[:, None, None] * W(0, 0)
        self.Kb_e = ss * (h**-3)[:, None, None] * W(2, 2)
        self.KV_e = {"paper": ss * (1 / h)[:, None, None] * W(0, 2),
                     "variational": -ss * (1 / h)[:, None, None] * W(1, 1)}
        self.M_band = self.layout.from_elements(self.M_e)
        self.Kb_band = self.layout.from_elements(self.Kb_e)
        self.KV_band = {k: self.layout.from_elements(v) for k, v in self.KV_e.items()}
        self.M = self.layout.to_sparse(self.M_band).tocsr()
        self.Kb = self.layout.to_sparse(self.Kb_band).tocsr()
        self.KV = {k: self.layout.to_sparse(v).tocsr() for k, v in self.KV_band.items()}

    # -- sparse maps to the quadrature points ----------------------------------------------------
    def _qmap(self, B):
        ne, nq = self.dx.shape
        rows = np.broadcast_to((np.arange(ne)[:, None] * nq + np.arange(nq)[None, :])[:, None, :], B.shape)
        cols = np.broadcast_to(self.edofs[:, :, None], B.shape)
        keep = cols >= 0
        return sp.csr_matrix((B[keep], (rows[keep], cols[keep])), shape=(ne * nq, self.n))

    @property
    def D0(self):
        """Sparse map u -> w at all quadrature points (row e * nq + q)."""
        return self._qmap(self.B0)

    @property
    def D1(self):
        """Sparse map u -> w' at all quadrature points."""
        return self._qmap(self.B1)

    @property
    def D2(self):
        """Sparse map u -> w'' at all quadrature points."""
        return self._qmap(self.B2)

    # -- the same forms in scikit-fem (independent cross-check) ----------------------------------
    def skfem_matrices(self) -> dict:
        """Mass, bending and both voltage matrices assembled by scikit-fem on this mesh, free DOFs.

        Accurate on coarse meshes only (module docstring); used to check the working matrices.
        """
        from skfem import Basis, BilinearForm, ElementLineHermite, MeshLine
        from skfem.helpers import dd, grad

        @BilinearForm
        def mass(u, v, w):
            return u * v

        @BilinearForm
        def bending(u, v, w):
            return dd(u)[0, 0] * dd(v)[0, 0]

        @BilinearForm
        def voltage_paper(u, v, w):
            return dd(u)[0, 0] * v

        @BilinearForm
        def voltage_var(u, v, w):
            return -grad(u)[0] * grad(v)[0]

        basis = Basis(MeshLine(self.nodes), ElementLineHermite(), intorder=8)

        def free(A):
            return A.tocsr()[2:, :][:, 2:].tocsr()

        return {"M": free(mass.assemble(basis)), "Kb": free(bending.assemble(basis)),
                "paper": free(voltage_paper.assemble(basis)), "variational": free(voltage_var.assemble(basis))}

    # -- element kernels -------------------------------------------------------------------------
    def pair_table(self, k: int, l: int) -> np.ndarray:
        """(nq, 16) table R_k[a, q] R_l[b, q] for :meth:`element_matrices`."""
        key = (k, l)
        if key not in self._P:
            self._P[key] = np.einsum("aq,bq->qab", self.R[k], self.R[l]).reshape(len(self.wq), 16)
        return self._P[key]

    def fields(self, ue: np.ndarray, k: int) -> np.ndarray:
        """k-th derivative at the quadrature points, (ne, nq), from element coefficients ue."""
        out = (ue * self.sa) @ self.R[k]
        if k:
            out /= (self.h**k)[:, None]
        return out

    def element_vectors(self, Y: np.ndarray, k: int) -> np.ndarray:
        """fe[e, a] = int Y B_k[a] dx (Y given at the quadrature points), (ne, 4)."""
        out = (Y * self.wq) @ self.R[k].T
        out *= self.sa * (self.h ** (1 - k))[:, None]
        return out

    def _pair_weights(self, k: int, l: int) -> np.ndarray:
        """(ne, nq) quadrature weights times h^(1-k-l) (cached)."""
        key = ("w", k, l)
        if key not in self._P:
            self._P[key] = self.wq[None, :] * (self.h ** (1 - k - l))[:, None]
        return self._P[key]

    def element_matrices(self, X: np.ndarray, k: int, l: int) -> np.ndarray:
        """Ke[e, a, b] = int X B_k[a] B_l[b] dx, (ne, 4, 4), for X at the quadrature points."""
        return self.element_matrices_sum([(X, k, l)])

    def element_matrices_sum(self, terms) -> np.ndarray:
        """sum_i int X_i B_k_i[a] B_l_i[b] dx for ``terms`` = [(X_i, k_i, l_i), ...]."""
        Ke = None
        for X, k, l in terms:
            part = (X * self._pair_weights(k, l)) @ self.pair_table(k, l)
            if Ke is None:
                Ke = part
            else:
                Ke += part
        Ke *= self._ss
        return Ke.reshape(-1, 4, 4)

    def mass_apply(self, me: np.ndarray, absolute: bool = False) -> np.ndarray:
        """Element products M_e @ me, (ne, 4) (|M_e| |me| when ``absolute``)."""
        if absolute:
            return (np.abs(me) * self.sa) @ self._abs_T["M"] * (self.sa * self.h[:, None])
        return (me * self.sa) @ self.M_ref_T * (self.sa * self.h[:, None])

    # -- element gather / scatter ---------------------------------------------------------------
    def local(self, u: np.ndarray) -> np.ndarray:
        """Element coefficient arrays (ne, 4) of the free vector u (clamped DOFs are zero)."""
        padded = np.empty(self.n + 2)
        padded[:2] = 0.0
        padded[2:] = u
        return padded[self._gidx]

    def at_points(self, u: np.ndarray, k: int = 0) -> np.ndarray:
        """k-th x-derivative (k = 0, 1, 2) of the FE field at the quadrature points, (ne, nq)."""
        return self.fields(self.local(u), k)

    def scatter_vector(self, fe: np.ndarray) -> np.ndarray:
        """Sum element vectors (ne, 4) into a free vector."""
        padded = np.zeros(self.n + 2)
        padded[:-2].reshape(-1, 2)[...] = fe[:, :2]
        padded[2:].reshape(-1, 2)[...] += fe[:, 2:]
        return padded[2:]

    def load_vector(self, s_q: np.ndarray) -> np.ndarray:
        """int s v dx for s given at the quadrature points (ne, nq)."""
        return self.scatter_vector(self.element_vectors(s_q, 0))

    # -- point evaluation -----------------------------------------------------------------------
    def evaluate(self, u: np.ndarray, x, k: int = 0) -> np.ndarray:
        """k-th derivative of the FE field at arbitrary points x in [0, 1] (k = 0, 1, 2)."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if np.any((x < 0) | (x > 1)):
            raise ValueError(f"x must lie in [0, 1], got min {x.min()!r}, max {x.max()!r}")
        if k not in (0, 1, 2):
            raise ValueError(f"k must be 0, 1 or 2, got {k!r}")
        e = np.clip(np.searchsorted(self.nodes, x, side="right") - 1, 0, self.n_elements - 1)
        h = self.h[e]
        N = hermite_reference((x - self.nodes[e]) / h, k) * self.sa[e].T / h**k
        return np.einsum("pa,ap->p", self.local(u)[e], N)

    def interpolate(self, w, wx) -> np.ndarray:
        """Free coefficient vector of the Hermite interpolant of w(x) with slope wx(x)."""
        x = self.nodes[1:]
        out = np.empty(self.n)
        out[0::2] = np.broadcast_to(np.asarray(w(x), dtype=float), x.shape)
        out[1::2] = np.broadcast_to(np.asarray(wx(x), dtype=float), x.shape)
        return out
