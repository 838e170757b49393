"""Linear operators and quadrature maps of the clamped-free Hermite beam, built once per mesh.

Nondimensional beam x in [0, 1]; DOFs (w, w') at every node (scikit-fem ``ElementLineHermite`` on a
``MeshLine``), interleaved, so that node i carries global DOFs 2i and 2i+1. The clamp at x = 0
(w = w' = 0, Eq. 20) removes the first two; the remaining ``n = 2 n_elements`` are the *free* DOFs
and the tip value w(1) is the free DOF ``n - 2``.

The bilinear forms read like the weak forms of NOTES.md (unit coefficients; the groups of Eq. 18
multiply them in :mod:`deafm_fe.system`):

* ``mass``            int u v
* ``bending``         int u'' v''                     (times eta = eta1 + eta2)
* ``voltage_paper``   int u'' v          (row v)      (times beta2 V, "paper": non-symmetric)
* ``voltage_var``     -int u' v'                      (times beta2 V, "variational")

Nonlinear terms are evaluated without reassembly, element by element: ``B0, B1, B2`` hold the local
shape functions and their first/second x-derivatives at the quadrature points (n_el, 4, n_q) and
``dx`` the quadrature weights times the Jacobian (n_el, n_q). ``D0, D1, D2`` are the same maps as
sparse matrices (all quadrature points x free DOFs) for users who want w, w', w'' at the points.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from skfem import Basis, BilinearForm, ElementLineHermite, MeshLine
from skfem.helpers import dd, grad

from .banded import BandLayout

__all__ = ["Operators", "make_nodes"]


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


def make_nodes(n_elements=32, mesh=None) -> np.ndarray:
    """Node coordinates on [0, 1]: uniform with ``n_elements``, or the given ``mesh`` array.

    A given mesh must start at 0, end at 1 and be strictly increasing (graded meshes allowed).
    """
    if mesh is None:
        if isinstance(n_elements, bool) or int(n_elements) != n_elements or n_elements < 1:
            raise ValueError(f"n_elements must be an integer >= 1, got {n_elements!r}")
        return np.linspace(0.0, 1.0, int(n_elements) + 1)
    x = np.asarray(mesh, dtype=float).ravel()
    if x.size < 2 or not np.all(np.isfinite(x)):
        raise ValueError(f"mesh must hold >= 2 finite node coordinates, got {mesh!r}")
    if x[0] != 0.0 or x[-1] != 1.0 or np.any(np.diff(x) <= 0):
        raise ValueError(
            f"mesh must be strictly increasing from 0 to 1 (nondimensional x), got first={x[0]!r}, "
            f"last={x[-1]!r}, min spacing={np.min(np.diff(x))!r}"
        )
    return x


class Operators:
    """Mass, bending and voltage matrices plus quadrature maps on one mesh (see module docstring)."""

    def __init__(self, nodes: np.ndarray, intorder: int = 8):
        # intorder 8 (5 Gauss points) integrates w'^2 w'' v and w'^3 v' (degree 8) exactly.
        self.nodes = np.asarray(nodes, dtype=float)
        self.n_elements = len(self.nodes) - 1
        self.mesh = MeshLine(self.nodes)
        self.basis = Basis(self.mesh, ElementLineHermite(), intorder=intorder)
        N = self.basis.N
        self.n = N - 2  # free DOFs
        self.free = np.arange(2, N)
        self.tip = self.n - 2  # index of w(1) among the free DOFs
        self.tip_slope = self.n - 1

        def free_part(A):
            return A.tocsr()[2:, :][:, 2:].tocsr()

        self.M = free_part(mass.assemble(self.basis))
        self.Kb = free_part(bending.assemble(self.basis))
        self.KV = {
            "paper": free_part(voltage_paper.assemble(self.basis)),
            "variational": free_part(voltage_var.assemble(self.basis)),
        }

        # element-level quadrature data
        b = self.basis
        self.B0 = np.stack([b.basis[a][0].value for a in range(4)], axis=1)  # (ne, 4, nq)
        self.B1 = np.stack([b.basis[a][0].grad[0] for a in range(4)], axis=1)
        self.B2 = np.stack([b.basis[a][0].hess[0, 0] for a in range(4)], axis=1)
        self.dx = np.asarray(b.dx)  # (ne, nq)
        self.xq = np.asarray(b.global_coordinates().value[0])  # (ne, nq)
        # local -> free index, -1 for the clamped DOFs; gather from a padded vector
        self.edofs = b.element_dofs.T - 2  # (ne, 4)
        self._gather = b.element_dofs.T  # index into [0, 0, u]
        self.layout = BandLayout(self.n, self.edofs)

        ne, nq = self.dx.shape
        rows = (np.arange(ne)[:, None, None] * nq + np.arange(nq)[None, None, :]) * np.ones((1, 4, 1), int)
        cols = np.broadcast_to(self.edofs[:, :, None], rows.shape)
        keep = cols >= 0
        shape = (ne * nq, self.n)

        def qmap(B):
            return sp.csr_matrix((B[keep], (rows[keep], cols[keep])), shape=shape)

        self.D0, self.D1, self.D2 = qmap(self.B0), qmap(self.B1), qmap(self.B2)
        self.weights = self.dx.ravel()

        self.M_band = self.layout.from_sparse(self.M)
        self.Kb_band = self.layout.from_sparse(self.Kb)
        self.KV_band = {k: self.layout.from_sparse(v) for k, v in self.KV.items()}

    # -- element gather / scatter ---------------------------------------------------------------
    def local(self, u: np.ndarray) -> np.ndarray:
        """Element coefficient arrays (ne, 4) of the free vector u (clamped DOFs are zero)."""
        padded = np.concatenate(([0.0, 0.0], u))
        return padded[self._gather]

    def at_points(self, u: np.ndarray, k: int = 0) -> np.ndarray:
        """k-th x-derivative (k = 0, 1, 2) of the FE field at the quadrature points, (ne, nq)."""
        B = (self.B0, self.B1, self.B2)[k]
        return np.einsum("ea,eaq->eq", self.local(u), B)

    def scatter_vector(self, fe: np.ndarray) -> np.ndarray:
        """Sum element vectors (ne, 4) into a free vector."""
        padded = np.bincount(self._gather.ravel(), weights=fe.ravel(), minlength=self.n + 2)
        return padded[2:]

    def evaluate(self, u: np.ndarray, x, k: int = 0) -> np.ndarray:
        """k-th derivative of the FE field at arbitrary points x in [0, 1] (k = 0, 1, 2)."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if np.any((x < 0) | (x > 1)):
            raise ValueError(f"x must lie in [0, 1], got min {x.min()!r}, max {x.max()!r}")
        e = np.clip(np.searchsorted(self.nodes, x, side="right") - 1, 0, self.n_elements - 1)
        x0, h = self.nodes[e], np.diff(self.nodes)[e]
        s = (x - x0) / h
        # cubic Hermite shape functions on the reference interval, and their derivatives
        if k == 0:
            N = np.stack([1 - 3 * s**2 + 2 * s**3, h * (s - 2 * s**2 + s**3), 3 * s**2 - 2 * s**3, h * (-s**2 + s**3)])
        elif k == 1:
            N = np.stack([(-6 * s + 6 * s**2) / h, 1 - 4 * s + 3 * s**2, (6 * s - 6 * s**2) / h, -2 * s + 3 * s**2])
        elif k == 2:
            N = np.stack([(-6 + 12 * s) / h**2, (-4 + 6 * s) / h, (6 - 12 * s) / h**2, (-2 + 6 * s) / h])
        else:
            raise ValueError(f"k must be 0, 1 or 2, got {k!r}")
        ue = self.local(u)[e]  # (npts, 4)
        return np.einsum("pa,ap->p", ue, N)

    def interpolate(self, w, wx) -> np.ndarray:
        """Free coefficient vector of the Hermite interpolant of w(x) with slope wx(x)."""
        x = self.nodes[1:]
        out = np.empty(self.n)
        out[0::2] = np.broadcast_to(np.asarray(w(x), dtype=float), x.shape)
        out[1::2] = np.broadcast_to(np.asarray(wx(x), dtype=float), x.shape)
        return out
