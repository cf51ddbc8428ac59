"""Sparse assembly: element matrices (ne, nd, nd) -> global CSR in one COO step.

DOF numbering: node ``i`` (0-based) owns global DOFs ``6*i + j`` with ``j`` in
ux, uy, uz, rx, ry, rz order.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from hullvib import compiled
from hullvib.compiled import njit

from .elements.kinds import ELEMENT_KINDS

DOFS_PER_NODE = 6


def element_dof_map(connectivity: np.ndarray) -> np.ndarray:
    """Global DOF indices of each element, shape (ne, 6 * nodes_per_element).

    Parameters
    ----------
    connectivity : (ne, nn) int
        0-based node indices of each element.
    """
    conn = np.asarray(connectivity, dtype=np.int64)
    return (DOFS_PER_NODE * conn[:, :, None] + np.arange(DOFS_PER_NODE)).reshape(conn.shape[0], -1)


def assemble_csr(dof_map: np.ndarray, element_matrices: np.ndarray, ndof: int) -> sp.csr_matrix:
    """Sum element matrices into a global CSR matrix.

    Parameters
    ----------
    dof_map : (ne, nd) int
        Global DOF of each element DOF.
    element_matrices : (ne, nd, nd) float
    ndof : int
        Size of the global matrix.
    """
    dof_map = np.asarray(dof_map, dtype=np.int64)
    ke = np.asarray(element_matrices, dtype=float)
    ne, nd = dof_map.shape
    if ne == 0:
        return sp.csr_matrix((ndof, ndof))
    rows = np.broadcast_to(dof_map[:, :, None], (ne, nd, nd)).ravel()
    cols = np.broadcast_to(dof_map[:, None, :], (ne, nd, nd)).ravel()
    mat = sp.coo_matrix((ke.ravel(), (rows, cols)), shape=(ndof, ndof)).tocsr()
    mat.sum_duplicates()
    return mat


def assemble_diagonal(dof_map: np.ndarray, element_diagonals: np.ndarray, ndof: int) -> np.ndarray:
    """Sum element diagonal (lumped) matrices (ne, nd) into a global vector (ndof,)."""
    return np.bincount(np.asarray(dof_map, dtype=np.int64).ravel(),
                       weights=np.asarray(element_diagonals, float).ravel(), minlength=ndof)


def assemble_model(model) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Global stiffness K and mass M (both CSR, full DOF numbering) of a Model.

    One batched kernel call per element kind (:data:`hullvib.elements.kinds.ELEMENT_KINDS`),
    one block-pattern -> CSR step for K; point masses and element lumped masses on the diagonal of M.
    Elements whose ``props["consistent_mass"]`` is true (``mass = "consistent"`` in the case file)
    add their consistent mass matrices through the same block assembly, so M is diagonal only
    when no element uses a consistent mass.
    """
    ndof = model.ndof
    P = model.points
    kd_maps, ke_list = [], []
    md_maps, me_list = [], []
    mass_diag = np.zeros(ndof)
    mass_diag += model.point_mass.ravel()
    for kind, g in model.groups.items():
        spec = ELEMENT_KINDS.get(kind)
        if spec is None or spec.stiffness is None:
            continue
        xyz = P[g.conn]
        dm = element_dof_map(g.conn)
        kd_maps.append(dm)
        ke_list.append(spec.assembly_stiffness(xyz, g.props))
        if spec.lumped_mass is None:
            continue
        consistent = np.asarray(g.props.get("consistent_mass", np.zeros(len(dm), bool)), bool)
        if spec.consistent_mass is None or not consistent.any():
            mass_diag += assemble_diagonal(dm, spec.lumped_mass(xyz, g.props), ndof)
            continue
        for sel, lumped in ((np.flatnonzero(~consistent), True), (np.flatnonzero(consistent), False)):
            if sel.size == 0:
                continue
            props = {k: v[sel] for k, v in g.props.items()}
            if lumped:
                mass_diag += assemble_diagonal(dm[sel], spec.lumped_mass(xyz[sel], props), ndof)
            else:
                md_maps.append(dm[sel])
                me_list.append(spec.consistent_mass(xyz[sel], props))
    K = assemble_node_blocks(kd_maps, ke_list, ndof)
    M = sp.diags(mass_diag, format="csr")
    if md_maps:
        M = (assemble_node_blocks(md_maps, me_list, ndof) + M).tocsr()
        M.sort_indices()
    return K, M


@njit(cache=True)
def _scatter_blocks(ke, inverse, data):
    """data[inverse[e, i, j]] += 6x6 block (i, j) of ke[e] (serial scatter-add)."""
    ne, nd, _ = ke.shape
    k = nd // 6
    for e in range(ne):
        for i in range(k):
            for j in range(k):
                b = inverse[e, i, j]
                for a in range(6):
                    for c in range(6):
                        data[b, a, c] += ke[e, 6 * i + a, 6 * j + c]


def assemble_damping(model) -> sp.csr_matrix | None:
    """Viscous damping matrix of the linear dampers (the kinds with a damping kernel), or None."""
    maps, mats = [], []
    for kind, spec in ELEMENT_KINDS.items():
        g = model.groups.get(kind)
        if g is None or spec.damping is None:
            continue
        maps.append(element_dof_map(g.conn))
        mats.append(spec.damping(model.points[g.conn], g.props))
    return assemble_node_blocks(maps, mats, model.ndof) if maps else None


def block_pattern(dof_maps, n_nodes: int):
    """Unique (node_i, node_j) pairs of all elements (sorted keys i * n_nodes + j) and, per element
    node pair, its index among them: the 6x6-block sparsity pattern of the global matrix."""
    keys = []
    for dm in dof_maps:
        nodes = dm[:, ::DOFS_PER_NODE] // DOFS_PER_NODE                  # (ne, k)
        keys.append((nodes[:, :, None] * n_nodes + nodes[:, None, :]).ravel())
    return np.unique(np.concatenate(keys), return_inverse=True)


def fill_blocks(dof_maps, matrices, n_blocks: int, inverse) -> np.ndarray:
    """(n_blocks, 6, 6) block values: every element's 6x6 blocks added at their pattern index.

    ``matrices`` holds (ne, nd, nd) arrays or fused kernels ``fill(inverse (ne, k, k), data)``
    that compute their element matrices and add them in place.
    """
    data = np.zeros((n_blocks, DOFS_PER_NODE, DOFS_PER_NODE))
    offset = 0
    for dm, ke in zip(dof_maps, matrices):
        ne, nd = dm.shape
        k = nd // DOFS_PER_NODE
        inv = inverse[offset: offset + ne * k * k].reshape(ne, k, k)
        if callable(ke):
            ke(inv, data)
        else:
            _scatter_blocks(np.ascontiguousarray(ke, dtype=np.float64), inv, data)
        offset += ne * k * k
    return data


def blocks_to_csr(keys, data, ndof: int) -> sp.csr_matrix:
    """CSR matrix (sorted indices) from sorted block keys and their (nb, 6, 6) values.

    Exact zeros are left out, but not on the diagonal: the 6x6 blocks hold zeros wherever two DOFs
    do not couple (a plate along the axes couples no membrane to bending DOFs: 46 % of the tracked
    hull's entries; the 1M-DOF hull's K 28.7M entries instead of 54.5M), and PARDISO wants every
    diagonal entry of a symmetric matrix stored.
    """
    nn = ndof // DOFS_PER_NODE
    block_ptr = np.zeros(nn + 1, dtype=np.int64)
    np.cumsum(np.bincount(keys // nn, minlength=nn), out=block_ptr[1:])
    block_col = keys % nn
    counts = np.empty(ndof, dtype=np.int64)
    _csr_row_counts(block_ptr, block_col, data, counts)
    nnz = int(counts.sum())
    itype = np.int32 if max(nnz, ndof) < 2**31 - 1 else np.int64
    indptr = np.zeros(ndof + 1, dtype=itype)
    np.cumsum(counts, out=indptr[1:])
    indices = np.empty(nnz, dtype=itype)
    values = np.empty(nnz)
    _blocks_to_csr(block_ptr, block_col, data, indptr, indices, values)
    K = sp.csr_matrix((values, indices, indptr), shape=(ndof, ndof), copy=False)
    K.has_sorted_indices = True
    return K


def assemble_node_blocks(dof_maps, matrices, ndof) -> sp.csr_matrix:
    """Assemble element groups (any node count, 6 DOFs a node) in one step via 6x6 node blocks.

    ``matrices`` holds one (ne, nd, nd) array or fused kernel per DOF map (see :func:`fill_blocks`).

    Unique (node_i, node_j) pairs give the block sparsity pattern; a compiled loop adds each
    element's 6x6 blocks into it. Sorting node pairs instead of DOF pairs is 36x less work than
    a COO -> CSR conversion of the expanded element matrices.
    """
    if not dof_maps:
        return sp.csr_matrix((ndof, ndof))
    keys, inverse = block_pattern(dof_maps, ndof // DOFS_PER_NODE)
    return blocks_to_csr(keys, fill_blocks(dof_maps, matrices, len(keys), inverse), ndof)


@njit(cache=True)
def _kept(value, diagonal_block, a, c):
    """Whether entry (a, c) of a 6x6 block goes into the CSR matrix: a non-zero, or a diagonal entry."""
    return value != 0.0 or (diagonal_block and c == a)


@njit(cache=True, parallel=True)
def _csr_row_counts(block_ptr, block_col, data, counts):
    """Entries of each CSR row that :func:`_blocks_to_csr` keeps (:func:`_kept`; numpy's count of the
    same took 0.3 s at 1M DOFs, this 0.06-0.19 s)."""
    nbr = block_ptr.shape[0] - 1
    for r in compiled.prange(nbr):
        for a in range(6):
            c = 0
            for b in range(block_ptr[r], block_ptr[r + 1]):
                diagonal_block = block_col[b] == r
                for j in range(6):
                    if _kept(data[b, a, j], diagonal_block, a, j):
                        c += 1
            counts[6 * r + a] = c


@njit(cache=True, parallel=True)
def _blocks_to_csr(block_ptr, block_col, data, indptr, indices, values):
    """Expand a 6x6-block row structure (sorted block columns per block row) into CSR arrays (in place),
    the entries :func:`_kept` only.

    ``indptr`` holds the row starts (from :func:`_csr_row_counts`): every block row is filled
    independently.
    """
    nbr = block_ptr.shape[0] - 1
    for r in compiled.prange(nbr):
        b0, b1 = block_ptr[r], block_ptr[r + 1]
        for a in range(6):
            pos = indptr[6 * r + a]
            for b in range(b0, b1):
                c0 = 6 * block_col[b]
                diagonal_block = block_col[b] == r
                for c in range(6):
                    v = data[b, a, c]
                    if _kept(v, diagonal_block, a, c):
                        indices[pos] = c0 + c
                        values[pos] = v
                        pos += 1
