"""The 6x6 node-block assembly (:func:`hullvib.assembly.assemble_node_blocks`).

Reference: scipy's COO -> CSR conversion of the expanded element matrices, which sums duplicate
entries on its own (independent of the block pattern and the compiled scatter).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from hullvib.assembly import assemble_node_blocks, element_dof_map


def _elements(rng, n_nodes=9, n_elements=14, nodes_per_element=4):
    conn = np.array([rng.choice(n_nodes, nodes_per_element, replace=False) for _ in range(n_elements)])
    dm = element_dof_map(conn)
    nd = dm.shape[1]
    ke = rng.standard_normal((n_elements, nd, nd))
    ke = ke + ke.transpose(0, 2, 1)
    # DOF couplings that vanish, as in a plate along the axes (exact zeros)
    ke[:, 0::6, 1::6] = 0.0
    ke[:, 1::6, 0::6] = 0.0
    return conn, dm, ke


def test_node_blocks_match_the_summed_element_matrices_without_stored_zeros():
    rng = np.random.default_rng(5)
    conn, dm, ke = _elements(rng)
    ndof = 6 * 9
    ke[:, :, 3::6] = 0.0
    ke[:, 3::6, :] = 0.0  # rx of every node unstiffened: zero rows, columns and diagonal entries
    A = assemble_node_blocks([dm], [ke], ndof)
    rows = np.broadcast_to(dm[:, :, None], ke.shape).ravel()
    cols = np.broadcast_to(dm[:, None, :], ke.shape).ravel()
    ref = sp.coo_matrix((ke.ravel(), (rows, cols)), shape=(ndof, ndof)).toarray()
    np.testing.assert_allclose(A.toarray(), ref, rtol=1e-14, atol=1e-14)
    assert A.has_sorted_indices
    check = A.copy()
    check.sort_indices()
    assert np.array_equal(check.indices, A.indices)
    row_of = np.repeat(np.arange(ndof), np.diff(A.indptr))
    off_diagonal = row_of != A.indices
    # no stored zero off the diagonal; every DOF of a node with elements keeps its diagonal entry
    assert not np.any(A.data[off_diagonal] == 0.0)
    used = np.unique(dm)
    diagonal = {int(r) for r in row_of[~off_diagonal]}
    assert diagonal == {int(d) for d in used}
    assert np.any(np.diag(ref)[used] == 0.0)  # the test holds a zero diagonal entry
    assert A.nnz == np.count_nonzero(ref) + int(np.sum(np.diag(ref)[used] == 0.0))
