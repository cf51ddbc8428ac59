"""Distributed masses as a low-rank term: ``M = S + W W^T``, factors of ``K - sigma S`` with the
Sherman-Morrison-Woodbury update, and the inertia from Haynsworth's identity.

References are independent of the code under test: dense LAPACK (numpy / scipy.linalg) on the
assembled matrices, and the closed-form rigid-body mass matrix of a point mass.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from conftest import write_case, write_mesh
from hullvib.analyses.eigen import eigen_lanczos
from hullvib.analyses.modal_quantities import rigid_body_vectors
from hullvib.case import load_case
from hullvib.errors import ModelError
from hullvib.linalg import (LowRankShiftedFactorization, ShiftedPencil, SparsePlusLowRank, available_solvers,
                            csr_times_block, factorize_shifted)
from hullvib.prepare import prepare


def _chain_stiffness(n: int, rng) -> sp.csr_matrix:
    """A free-free spring chain with random springs plus a few long-range springs: symmetric, positive
    semi-definite, null vector (1, ..., 1)."""
    k = rng.uniform(1.0, 3.0, n - 1)
    K = sp.diags([np.r_[k, 0.0] + np.r_[0.0, k], -k, -k], [0, 1, -1], format="lil")
    for i, j in rng.integers(0, n, (n // 4, 2)):
        if i != j:
            c = rng.uniform(0.1, 0.5)
            K[i, i] += c
            K[j, j] += c
            K[i, j] -= c
            K[j, i] -= c
    return K.tocsr()


def _problem(n=120, r=7, seed=3):
    rng = np.random.default_rng(seed)
    K = _chain_stiffness(n, rng)
    S = sp.diags(rng.uniform(0.5, 1.5, n), format="csr")
    # each column spread over a third of the DOFs, as a mass on an RBE3 reference node is
    W = sp.random(n, r, density=0.33, random_state=seed, data_rvs=lambda k: rng.uniform(0.2, 1.0, k), format="csc")
    return K, S, W


def test_sparse_plus_low_rank_algebra_matches_the_dense_sum():
    K, S, W = _problem()
    A = SparsePlusLowRank(S, W)
    dense = S.toarray() + W.toarray() @ W.toarray().T  # reference: the sum written out
    rng = np.random.default_rng(0)
    x, X = rng.standard_normal(A.shape[0]), rng.standard_normal((A.shape[0], 5))
    np.testing.assert_allclose(A @ x, dense @ x, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(A @ X, dense @ X, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(X.T @ A, X.T @ dense, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(csr_times_block(A, X), dense @ X, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(A.diagonal(), np.diag(dense), rtol=1e-14)
    np.testing.assert_allclose(A.tocsr().toarray(), dense, rtol=1e-14, atol=1e-15)
    idx = np.arange(10, 80, 3)
    np.testing.assert_allclose(A.submatrix(idx).toarray(), dense[np.ix_(idx, idx)], rtol=1e-14, atol=1e-15)
    # a row zero in both terms is massless
    S2 = S.tolil()
    S2[5, 5] = 0.0
    W2 = W.tolil()
    W2[5, :] = 0.0
    W2[6, :] = 0.0
    massless = SparsePlusLowRank(S2.tocsr(), W2.tocsc()).zero_rows()
    assert np.flatnonzero(massless).tolist() == [5]


SOLVERS = [s for s in ("superlu", "pardiso", "cholmod") if s in available_solvers()]


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("where", ["below the spectrum", "inside the spectrum"])
def test_updated_factor_solves_and_counts_like_dense_lapack(solver, where):
    K, S, W = _problem()
    M = S + W @ W.T
    lam = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)  # reference: LAPACK
    # between two eigenvalues (inside), or below the lowest (a zero one: the chain is free)
    sigma = -0.05 * lam[1] if where == "below the spectrum" else 0.5 * (lam[9] + lam[10])
    pencil = ShiftedPencil(K, SparsePlusLowRank(S, W))
    fact = factorize_shifted(pencil, sigma, solver=solver, positive_definite=sigma < 0 or None)
    assert isinstance(fact, LowRankShiftedFactorization)
    assert fact.backward_error < 1e-13
    A = (K - sigma * M).toarray()
    B = np.random.default_rng(1).standard_normal((K.shape[0], 4))
    x_ref = np.linalg.solve(A, B)
    # forward error bound of a backward-stable solve: a few eps times cond(A)
    tol = 100 * np.finfo(float).eps * np.linalg.cond(A)
    np.testing.assert_allclose(fact.solve_columns(B), x_ref, rtol=0, atol=tol * np.abs(x_ref).max())
    out = np.full(B.shape, np.nan, order="F")  # into a given column-major array
    assert fact.solve_columns(np.asfortranarray(B), out=out) is out
    np.testing.assert_allclose(out, x_ref, rtol=0, atol=tol * np.abs(x_ref).max())
    np.testing.assert_allclose(fact.solve(B[:, 0]), x_ref[:, 0], rtol=0, atol=tol * np.abs(x_ref).max())
    np.testing.assert_allclose(fact.solve_columns(B[:, 1]), x_ref[:, 1], rtol=0, atol=tol * np.abs(x_ref).max())
    count = fact.negative_pivot_count()
    if count is not None or solver != "superlu":
        assert count == int(np.count_nonzero(lam < sigma))


@pytest.mark.parametrize("solver", SOLVERS)
def test_factor_at_a_second_shift_from_the_first_solves_and_counts_like_dense_lapack(solver):
    # the eigensolver's path: the factor at the upper shift made from (and replacing) the lower one
    K, S, W = _problem()
    M = S + W @ W.T
    lam = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)  # reference: LAPACK
    pencil = ShiftedPencil(K, SparsePlusLowRank(S, W))
    first = factorize_shifted(pencil, -0.05 * lam[1], solver=solver, positive_definite=True)
    first_block = first._block
    sigma = 0.5 * (lam[12] + lam[13])
    fact = factorize_shifted(pencil, sigma, solver=solver, positive_definite=False, previous=first)
    assert isinstance(fact, LowRankShiftedFactorization)
    assert fact.backward_error < 1e-13
    if solver == "pardiso":  # the first factor was handed on, its block with it
        assert np.shares_memory(fact._block, first_block)
    A = (K - sigma * M).toarray()
    B = np.random.default_rng(2).standard_normal((K.shape[0], 3))
    x_ref = np.linalg.solve(A, B)
    tol = 100 * np.finfo(float).eps * np.linalg.cond(A)
    np.testing.assert_allclose(fact.solve_columns(B), x_ref, rtol=0, atol=tol * np.abs(x_ref).max())
    count = fact.negative_pivot_count()
    if count is not None or solver != "superlu":
        assert count == 13


@pytest.mark.parametrize("solver", SOLVERS)
def test_singular_sparse_part_falls_back_to_the_assembled_pencil(solver):
    # DOFs 0-9: a chain of unit springs with no mass of its own and no other support (null vector
    # (1, ..., 1) of K), whose whole mass is in W. K - sigma S is singular for sigma < 0, K - sigma M
    # is positive definite.
    n = 40
    rng = np.random.default_rng(7)
    chain = sp.diags([np.r_[1.0, 2.0 * np.ones(8), 1.0], -np.ones(9), -np.ones(9)], [0, 1, -1])
    K = sp.block_diag([chain, sp.diags(rng.uniform(1.0, 2.0, n - 10))]).tocsr()
    S = sp.diags(np.r_[np.zeros(10), np.ones(n - 10)], format="csr")
    w = np.zeros((n, 1))
    w[:10, 0] = 1.0
    W = sp.csc_matrix(w)
    sigma = -0.1
    fact = factorize_shifted(ShiftedPencil(K, SparsePlusLowRank(S, W)), sigma, solver=solver,
                             positive_definite=True)
    assert not isinstance(fact, LowRankShiftedFactorization)
    b = rng.standard_normal(n)
    A = (K - sigma * (S + W @ W.T)).toarray()   # reference: the assembled matrix
    np.testing.assert_allclose(A @ fact.solve(b), b, rtol=0, atol=1e-10 * np.abs(b).max())


def _ring_case(tmp_path, n=40, radius=0.6):
    """A steel ring on two ground springs carrying an 80 kg unit spread over all its nodes (RBE3)."""
    a = 2 * np.pi * np.arange(n) / n
    pts = np.array([0.3, -0.2, 1.0]) + radius * np.column_stack([np.cos(a), np.sin(a), 0.1 * np.sin(3 * a)])
    conn = np.column_stack([np.arange(n), (np.arange(n) + 1) % n])
    write_mesh(tmp_path / "ring.msh", pts, {"line": conn}, {"ring": {"line": np.arange(n)}},
               {"ring_nodes": np.arange(n), "foot": np.array([0, n // 2])})
    case = write_case(tmp_path / "case.toml", """
[mesh]
file = "ring.msh"

[materials.steel]
E = 210e9
nu = 0.3
rho = 7850.0

[[beams]]
set = "ring"
material = "steel"
section = { shape = "tube", d = 0.04, t = 0.004 }

[[masses]]
nodes = "ring_nodes"
mass = 80.0
distribute = "rbe3"
at = [0.35, -0.1, 1.2]
inertia = [3.0, 4.0, 6.0]
name = "unit"

[[springs]]
nodes = "foot"
stiffness = [1e6, 1e6, 1e6, 0.0, 0.0, 0.0]

[analysis]
type = "modal"
modes = 12
""")
    return prepare(load_case(str(case)))


def test_split_mass_of_a_distributed_mass_and_its_modes(tmp_path):
    prep = _ring_case(tmp_path)
    red = prep.reduction
    M_split = red.ff_split(prep.M)
    assert isinstance(M_split, SparsePlusLowRank)
    assert M_split.rank == 6  # m, m, m and the three inertias of the one reference node
    # rigid-body mass matrix: the ring's own (beam masses) plus the point mass's closed form
    # (translation block m I, coupling m skew(c), parallel-axis theorem)
    R = rigid_body_vectors(prep.model.points, (0.0, 0.0, 0.0))[red.free]
    m, c, inertia = 80.0, np.array([0.35, -0.1, 1.2]), np.array([3.0, 4.0, 6.0])
    sk = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
    closed = np.zeros((6, 6))
    closed[:3, :3] = m * np.eye(3)
    closed[:3, 3:] = -m * sk
    closed[3:, :3] = m * sk
    closed[3:, 3:] = np.diag(inertia) + m * (c @ c * np.eye(3) - np.outer(c, c))
    np.testing.assert_allclose(R.T @ (M_split.W @ (M_split.W.T @ R)), closed, rtol=0, atol=1e-10 * np.abs(closed).max())
    # cross-check: the split sums to the assembled reduction
    M_ff = red.ff(prep.M)
    np.testing.assert_allclose(M_split.tocsr().toarray(), M_ff.toarray(), rtol=0, atol=1e-12 * abs(M_ff).max())
    # below min_terms (a ring of 40 nodes has 120 translations per reference row) nothing is split
    assert sp.issparse(red.ff_split(prep.M, min_terms=500))
    # block Lanczos on the split mass against LAPACK's dense generalized eigh of the assembled matrices
    K_ff = red.ff(prep.K)
    w_ref = sla.eigh(K_ff.toarray(), M_ff.toarray(), eigvals_only=True)[:12]
    w, phi, info = eigen_lanczos(K_ff, M_split, 12, block=4)
    assert info["low_rank_mass"] == 6
    assert info["sturm_check"]["ok"], info["sturm_check"]["message"]
    np.testing.assert_allclose(w, w_ref, rtol=1e-9, atol=1e-9 * w_ref[-1])
    np.testing.assert_allclose(phi.T @ (M_ff @ phi), np.eye(12), rtol=0, atol=1e-9)


def test_modal_run_keeps_the_distributed_masses_low_rank(tmp_path):
    from hullvib.analyses.modal import run_modal

    prep = _ring_case(tmp_path, n=150)   # 900 DOFs: above the dense-eigh limit, so block Lanczos runs
    res = run_modal(prep)
    assert res.summary["lanczos"]["low_rank_mass"] == 6
    K_ff, M_ff = prep.reduction.ff(prep.K), prep.reduction.ff(prep.M)
    w_all = sla.eigh(K_ff.toarray(), M_ff.toarray(), eigvals_only=True)
    # the ring turns freely about the line through its two feet: a zero eigenvalue, which both
    # solvers resolve only to rounding of the largest one (eps lambda_max)
    np.testing.assert_allclose(res.omega2, w_all[:12], rtol=1e-9, atol=1e3 * np.finfo(float).eps * w_all[-1])
