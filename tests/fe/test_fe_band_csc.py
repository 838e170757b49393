"""Band storage to CSC: the cached pattern gives the band matrix itself, in canonical CSC form."""

import numpy as np
import pytest

from deafm import presets
from deafm_fe import BeamFE


@pytest.mark.parametrize("n_elements", [1, 2, 3, 16])
def test_to_sparse_is_the_band_matrix(n_elements):
    fe = BeamFE(presets.paper(), n_elements=n_elements)
    s = fe.system
    u = fe.equilibrium().u
    ab = s.force_and_tangent_band(u, 0.0, s.params.nondim.Z)[1]
    A = s.layout.to_sparse(ab)
    D = s.layout.to_dense(ab)
    assert A.format == "csc" and A.shape == (s.n, s.n)
    assert np.array_equal(A.toarray(), D)  # every entry, bit for bit
    assert A.has_sorted_indices
    # the whole band is stored (explicit zeros included): 7 diagonals clipped to the matrix
    n = s.n
    assert A.nnz == sum(n - abs(k) for k in range(-3, 4) if abs(k) < n)
    # a second call reuses the pattern and sees the new values
    B = s.layout.to_sparse(2.0 * ab)
    assert np.array_equal(B.toarray(), 2.0 * D)
