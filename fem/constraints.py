"""Constraints by elimination: rigid links (RBE2), distributing links (RBE3), supports.

The full DOF vector is ``u = T_f u_f + T_p u_p`` where ``u_f`` are the free DOFs and
``u_p`` the supported (fixed or prescribed) ones. Dependent DOFs of links are rows of
``T`` written in terms of independent DOFs (chains of links are resolved), so
``K_ff = T_f^T K T_f`` etc. is exact master-slave elimination, not a penalty.

DOFs that no element, spring or link stiffens are dropped when they carry no mass and
no load; otherwise the model is a mechanism and :class:`ModelError` names them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .errors import ModelError
from .model import Model, gravity_load


def _skew(d: np.ndarray) -> np.ndarray:
    """(n, 3) -> (n, 3, 3) cross-product matrices, skew(d) @ x = d x x."""
    z = np.zeros(len(d))
    return np.stack([np.stack([z, -d[:, 2], d[:, 1]], -1),
                     np.stack([d[:, 2], z, -d[:, 0]], -1),
                     np.stack([-d[:, 1], d[:, 0], z], -1)], axis=1)


def rigid_link_rows(points: np.ndarray, master: int, slaves: np.ndarray):
    """RBE2 rows: u_s = u_m + theta_m x (x_s - x_m), theta_s = theta_m.

    Returns (rows, cols, vals) of the dependency matrix entries for the slave DOFs.
    """
    d = points[slaves] - points[master]
    ns = len(slaves)
    block = np.zeros((ns, 6, 6))
    block[:, :3, :3] = np.eye(3)
    block[:, 3:, 3:] = np.eye(3)
    block[:, :3, 3:] = -_skew(d)          # theta x d = -d x theta
    rows = np.broadcast_to((6 * slaves[:, None] + np.arange(6))[:, :, None], (ns, 6, 6))
    cols = np.broadcast_to((6 * master + np.arange(6))[None, None, :], (ns, 6, 6))
    return rows.ravel(), cols.ravel(), block.ravel()


def distributing_link_rows(points: np.ndarray, reference: int, nodes: np.ndarray, weights: np.ndarray):
    """RBE3 rows: the reference node's 6 DOFs as the weighted least-squares rigid fit of the nodes' translations.

    Minimise sum_i w_i |u_i - (u_r + theta_r x d_i)|^2 with d_i = x_i - x_r; the normal
    equations give [u_r, theta_r] = A^+ sum_i w_i S_i^T u_i with S_i = [I, -skew(d_i)].
    Rotations about a line through collinear nodes are undetermined and set to zero
    (minimum-norm solution).
    """
    d = points[nodes] - points[reference]
    n = len(nodes)
    S = np.zeros((n, 3, 6))
    S[:, :, :3] = np.eye(3)
    S[:, :, 3:] = -_skew(d)
    A = np.einsum("i,iab,iac->bc", weights, S, S)
    Ainv = np.linalg.pinv(A, rcond=1e-10, hermitian=True)
    G = np.einsum("bc,i,iac->bia", Ainv, weights, S)  # (6, n, 3)
    rows = np.broadcast_to((6 * reference + np.arange(6))[:, None, None], (6, n, 3))
    cols = np.broadcast_to((6 * nodes[:, None] + np.arange(3))[None, :, :], (6, n, 3))
    return rows.ravel(), cols.ravel(), G.ravel()


#: a mass on a dependent DOF whose row of ``T_f`` has more entries than this is kept out of the
#: sparse ``M_ff`` as a rank-one term (:meth:`Reduction.ff_split`)
LOW_RANK_MIN_TERMS = 48

#: ... and only when those terms' blocks would add more entries per free DOF than this (a shell
#: mesh's stiffness has 27-29 per row). On the tracked hull: 25 per DOF at 14k DOFs, where the
#: low-rank update cost 0.03-0.05 s more per shift than it saved; 65 at 146k (even); 388 at 1M
#: (the eigen solve took 120.6 s against 180.6 s) (docs/performance.md)
LOW_RANK_MIN_FILL = 36


@dataclass(frozen=True)
class Reduction:
    """Map between full DOFs and the free / supported partitions."""

    ndof: int
    free: np.ndarray          # (nf,) full DOF id of each free reduced DOF (an independent DOF)
    supported: np.ndarray     # (np,) full DOF id of each supported DOF
    T_f: sp.csr_matrix        # (ndof, nf)
    T_p: sp.csr_matrix        # (ndof, np)
    dependent: np.ndarray     # full DOF ids eliminated by links
    removed: np.ndarray       # full DOF ids dropped as unstiffened, massless and unloaded
    simple: bool              # True when T is a plain selection (no links)

    @property
    def nf(self) -> int:
        return len(self.free)

    def ff(self, A: sp.spmatrix) -> sp.csr_matrix:
        """Free-free block ``T_f^T A T_f`` (e.g. K_ff, M_ff)."""
        return self._block(A, self.free, self.T_f, self.free, self.T_f)

    def ff_split(self, M: sp.spmatrix, min_terms: int = LOW_RANK_MIN_TERMS):
        """``T_f^T M T_f`` with the masses of dependent DOFs spread over many DOFs kept as a low-rank term.

        A dependent DOF ``d`` whose row of ``M`` holds only its diagonal ``m_d`` (a point mass on an
        RBE3 reference node) adds ``m_d t_d t_d^T`` to ``M_ff``, ``t_d`` being its row of ``T_f``. When
        ``t_d`` has more than ``min_terms`` entries that block is dense (a distributed mass couples
        every node it is spread over); such terms are returned as the ``W W^T`` of a
        :class:`hullvib.linalg.SparsePlusLowRank`, ``W`` holding the columns ``sqrt(m_d) t_d``. With
        no such DOF, or when their blocks would add fewer than :data:`LOW_RANK_MIN_FILL` entries
        per free DOF (too few to slow a factorisation down), the result is :meth:`ff`'s sparse matrix.
        """
        from .linalg import SparsePlusLowRank

        if self.simple or len(self.dependent) == 0:
            return self.ff(M)
        M = sp.csr_matrix(M, dtype=float)
        n = M.shape[0]
        row = np.repeat(np.arange(n), np.diff(M.indptr))
        off = np.bincount(row[(M.indices != row) & (M.data != 0.0)], minlength=n)
        diag = M.diagonal()
        dep = self.dependent
        terms = np.diff(self.T_f.indptr)[dep]
        keep = (off[dep] == 0) & (diag[dep] > 0.0) & (terms > min_terms)
        chosen = dep[keep]
        # the dense blocks these terms would put in M_ff (an upper estimate: overlaps counted twice),
        # per free DOF, against what a shell mesh's stiffness has per row
        if chosen.size == 0 or np.sum(terms[keep].astype(float) ** 2) <= LOW_RANK_MIN_FILL * self.nf:
            return self.ff(M)
        spread = np.zeros(n)
        spread[chosen] = diag[chosen]
        rest = (M - sp.diags(spread, format="csr")).tocsr()
        rest.eliminate_zeros()
        W = (self.T_f[chosen].T @ sp.diags(np.sqrt(diag[chosen]))).tocsc()
        return SparsePlusLowRank(self.ff(rest), W)

    def fp(self, A: sp.spmatrix) -> sp.csr_matrix:
        """Free-supported coupling block ``T_f^T A T_p`` (e.g. K_fp)."""
        return self._block(A, self.free, self.T_f, self.supported, self.T_p)

    def pp(self, A: sp.spmatrix) -> sp.csr_matrix:
        """Supported-supported block ``T_p^T A T_p``."""
        return self._block(A, self.supported, self.T_p, self.supported, self.T_p)

    def _block(self, A, rows, T_rows, cols, T_cols) -> sp.csr_matrix:
        if self.simple:  # T is a plain selection: slice instead of multiplying
            return A.tocsr()[rows][:, cols].tocsr()
        return (T_rows.T @ (A @ T_cols)).tocsr()

    def free_part(self, f: np.ndarray) -> np.ndarray:
        """``T_f^T f``: a full load vector (or its columns) on the free DOFs."""
        return self.T_f.T @ f

    def supported_part(self, f: np.ndarray) -> np.ndarray:
        """``T_p^T f``: a full vector (or its columns) on the supported DOFs."""
        return self.T_p.T @ f

    def expand(self, u_f: np.ndarray, u_p: np.ndarray | None = None) -> np.ndarray:
        """Full DOF vector(s) from free (and supported) values; works on (nf,) or (nf, k)."""
        u = self.T_f @ u_f
        if u_p is not None and len(self.supported):
            u = u + self.T_p @ u_p
        return u


def build_reduction(model: Model, K: sp.spmatrix, M: sp.spmatrix, extra_loaded: np.ndarray | None = None,
                    extra_stiffened: np.ndarray | None = None) -> Reduction:
    """Eliminate links and supports; drop or report DOFs no element stiffens."""
    ndof = model.ndof
    rows, cols, vals = [], [], []
    owner: dict[int, str] = {}

    def claim(dofs: np.ndarray, what: str):
        for d in np.unique(dofs):
            if int(d) in owner:
                raise ModelError(f"{model.dof_name(int(d))} is dependent in two links ({owner[int(d)]} and {what})")
            owner[int(d)] = what

    for i, link in enumerate(model.rigid_links):
        r, c, v = rigid_link_rows(model.points, link.master, link.slaves)
        claim(r, link.name or f"rigid link {i}")
        rows.append(r), cols.append(c), vals.append(v)
    for i, link in enumerate(model.distributing_links):
        r, c, v = distributing_link_rows(model.points, link.reference, link.nodes, link.weights)
        claim(r, f"distributing link {i} ({model.node_name(link.reference)})")
        rows.append(r), cols.append(c), vals.append(v)
    dependent = np.array(sorted(owner), dtype=np.int64)
    fixed = model.fixed_dofs()
    bad = np.intersect1d(fixed, dependent)
    if len(bad):
        dof = int(bad[0])
        raise ModelError(f"support on a DOF that {owner[dof]} makes dependent: {model.dof_name(dof)} (support "
                         "the link's master or independent nodes instead; the nodes of a rigid mass may include "
                         "one supported node)")

    # (sorted, unique arrays: assume_unique skips a hash-based unique of 1M ids, 0.86 s each at 1M DOFs)
    independent = np.setdiff1d(np.arange(ndof), dependent, assume_unique=True)
    simple = len(dependent) == 0
    if simple:
        T_ind = sp.identity(ndof, format="csr")
    else:
        is_dep = np.zeros(ndof, bool)
        is_dep[dependent] = True
        r = np.concatenate(rows + [independent])
        c = np.concatenate(cols + [independent])
        v = np.concatenate(vals + [np.ones(len(independent))])
        C = sp.csr_matrix((v, (r, c)), shape=(ndof, ndof))
        C.eliminate_zeros()
        T_ind = C
        for _ in range(50):
            Tc = T_ind.tocsc()
            if Tc[:, dependent].nnz == 0:
                break
            T_ind = (C @ T_ind).tocsr()
        else:
            raise ModelError("circular chain of rigid/distributing links")
        T_ind.eliminate_zeros()

    # stiffness and mass seen by each independent DOF after elimination
    if simple:
        kd = K.diagonal()
        md = M.diagonal()
    else:
        Tcol = T_ind.tocsc()
        kd = np.asarray((Tcol.multiply(K @ Tcol)).sum(axis=0)).ravel()
        md = np.asarray((Tcol.multiply(M @ Tcol)).sum(axis=0)).ravel()
    candidates = np.setdiff1d(independent, fixed, assume_unique=True)
    kmax = np.abs(kd[candidates]).max() if len(candidates) else 0.0
    unstiff_mask = np.abs(kd) <= 1e-14 * max(kmax, 1e-300)
    if extra_stiffened is not None:  # e.g. DOFs held by nonlinear springs, which are not in K
        es = extra_stiffened.astype(float)
        unstiff_mask &= ~((np.abs(T_ind.T @ es) > 0) if not simple else extra_stiffened)
    unstiff = candidates[unstiff_mask[candidates]]
    loaded = np.abs(model.force) > 0
    if model.gravity.any():
        loaded = loaded | (gravity_load(model, M) != 0)
    if extra_loaded is not None:
        loaded = loaded | extra_loaded
    if not simple:
        loaded = np.abs(T_ind.T @ loaded.astype(float)) > 0
    massive = np.abs(md[unstiff]) > 0
    at_fault = unstiff[massive | loaded[unstiff]]
    if len(at_fault):
        names = ", ".join(model.dof_name(int(d)) for d in at_fault[:8])
        more = f" and {len(at_fault) - 8} more" if len(at_fault) > 8 else ""
        raise ModelError(f"mechanism: no element stiffens {names}{more}, but they carry mass or load "
                         "(add a support, a spring or a link there)")
    removed = unstiff
    free = np.setdiff1d(candidates, removed, assume_unique=True)
    T_f = T_ind[:, free].tocsr()
    T_p = T_ind[:, fixed].tocsr()
    return Reduction(ndof=ndof, free=free, supported=fixed, T_f=T_f, T_p=T_p,
                     dependent=dependent, removed=removed, simple=simple)

