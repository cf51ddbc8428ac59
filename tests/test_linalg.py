"""Factorisation backends: solve, inertia (Sylvester), singular-matrix reporting.

Reference for every inertia count: dense ``scipy.linalg.eigvalsh`` of the same matrix.
"""

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from hullvib.errors import ModelError
from hullvib.linalg import (available_solvers, factorize, find_singular_dofs,
                        negative_eigenvalue_count)


def random_symmetric(n, density, seed):
    """Sparse symmetric indefinite matrix with a random diagonal of both signs."""
    rng = np.random.default_rng(seed)
    A = sp.random(n, n, density=density, random_state=seed)
    return (A + A.T + sp.diags(rng.normal(size=n))).tocsc()


def spring_chain(n, fixed=True, seed=0):
    """n masses in a line joined by springs; the first mass grounded by a spring if fixed."""
    rng = np.random.default_rng(seed)
    k = rng.uniform(1.0, 3.0, n)
    main = np.zeros(n)
    main[:-1] += k[1:]
    main[1:] += k[1:]
    if fixed:
        main[0] += k[0]
    K = sp.diags([-k[1:], main, -k[1:]], [-1, 0, 1]).tocsc()
    M = sp.diags(rng.uniform(0.5, 2.0, n)).tocsc()
    return K, M


def dense_negative_count(A):
    return int(np.count_nonzero(sla.eigvalsh(A.toarray()) < 0.0))


def test_superlu_always_available():
    assert "superlu" in available_solvers()
    assert factorize(sp.eye(3).tocsc(), solver="auto").name in available_solvers()


@pytest.mark.parametrize("seed", range(8))
def test_inertia_random_indefinite(seed):
    A = random_symmetric(80, 0.06, seed)
    assert negative_eigenvalue_count(A, solver="superlu") == dense_negative_count(A)


def test_inertia_zero_diagonal_needs_off_diagonal_pivot():
    # [[0,1,0],[1,0,1],[0,1,2]]: zero diagonal forces SuperLU off the diagonal; the count must
    # still be right (eigenvalues -1.17, 0.69, 2.48 -> one negative)
    A = sp.csc_matrix(np.array([[0.0, 1, 0], [1, 0, 1], [0, 1, 2]]))
    assert negative_eigenvalue_count(A) == 1


def test_inertia_shifted_spring_chain_including_near_singular_shifts():
    K, M = spring_chain(40)
    lam = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    shifts = [-1.0, 0.5 * lam[0], 0.5 * (lam[9] + lam[10]), lam[-1] * 1.1]
    # within 1e-9 relative of an eigenvalue, on both sides
    shifts += [lam[5] * (1 - 1e-9), lam[5] * (1 + 1e-9), lam[20] * (1 - 1e-9), lam[20] * (1 + 1e-9)]
    for sigma in shifts:
        A = (K - sigma * M).tocsc()
        expected = int(np.count_nonzero(lam < sigma))
        assert negative_eigenvalue_count(A) == expected == dense_negative_count(A), sigma


@pytest.mark.parametrize("shift", [0.0, 2.7])
def test_solve_vector_and_block(shift):
    K, M = spring_chain(60, seed=3)
    A = (K - shift * M).tocsc()
    f = factorize(A, check_singular=False)
    assert f.n == 60
    rng = np.random.default_rng(1)
    b = rng.normal(size=60)
    B = rng.normal(size=(60, 4))
    x = f.solve(b)
    X = f.solve(B)
    assert x.shape == (60,) and X.shape == (60, 4)
    np.testing.assert_allclose(x, np.linalg.solve(A.toarray(), b), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(X, np.linalg.solve(A.toarray(), B), rtol=1e-9, atol=1e-12)


def test_singular_free_chain_raises_model_error_naming_dof():
    K, _ = spring_chain(6, fixed=False)  # floating chain: one rigid-body mode
    with pytest.raises(ModelError, match=r"DOF index \d+"):
        factorize(K)
    dofs = find_singular_dofs(K)
    assert dofs.size == 1 and 0 <= dofs[0] < 6


def test_singular_dof_without_stiffness_is_named():
    K, _ = spring_chain(8)
    K = K.tolil()
    K[5, :] = 0.0
    K[:, 5] = 0.0
    K = K.tocsc()
    K.eliminate_zeros()
    with pytest.raises(ModelError, match=r"DOF index 5\b"):
        factorize(K)
    np.testing.assert_array_equal(find_singular_dofs(K), [5])


def test_two_floating_parts_named():
    # block-diagonal: two free chains -> two independent mechanisms, one DOF named for each
    K1, _ = spring_chain(4, fixed=False, seed=1)
    K2, _ = spring_chain(5, fixed=False, seed=2)
    K = sp.block_diag([K1, K2]).tocsc()
    dofs = find_singular_dofs(K)
    assert dofs.size == 2
    assert (dofs < 4).sum() == 1 and (dofs >= 4).sum() == 1


def test_unknown_solver_rejected():
    with pytest.raises(ValueError, match="unknown solver"):
        factorize(sp.eye(2).tocsc(), solver="mumps")


@pytest.mark.parametrize("name, module", [("cholmod", "sksparse.cholmod"), ("pardiso", "pypardiso")])
def test_optional_backend_inertia_and_solve(name, module):
    pytest.importorskip(module, reason=f"optional backend {name} ({module}) is not installed")
    A = random_symmetric(80, 0.06, 11) + sp.diags(np.full(80, 0.5))
    A = A.tocsc()
    f = factorize(A, solver=name, check_singular=False)
    assert f.name == name
    b = np.arange(80.0)
    np.testing.assert_allclose(A @ f.solve(b), b, rtol=1e-8, atol=1e-8)
    assert negative_eigenvalue_count(A, solver=name) == dense_negative_count(A)


@pytest.mark.parametrize("solver,module", [("superlu", None), ("cholmod", "sksparse.cholmod"), ("pardiso", "pypardiso")])
def test_block_right_hand_sides(solver, module):
    # every backend solves an (n, k) block of right-hand sides column by column (a 2-D RHS laid out
    # row-major once came back scrambled from PARDISO and broke subspace iteration)
    if module is not None:
        pytest.importorskip(module, reason=f"optional backend {solver} ({module}) is not installed")
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from hullvib.linalg import factorize

    n = 200
    rng = np.random.default_rng(3)
    A = sp.diags([np.full(n - 1, -1.0), np.full(n, 2.5), np.full(n - 1, -1.0)], [-1, 0, 1], format="csc")
    A = A - 0.3 * sp.identity(n)                      # still positive definite
    B = rng.standard_normal((n, 5))
    X = factorize(A, solver=solver).solve(B)
    assert X.shape == B.shape
    np.testing.assert_allclose(X, spla.spsolve(A, B), rtol=1e-10, atol=1e-12)


# ------------------------------------------------------------------ cholespy and the "auto" fallback
def stiff_soft_chain(n=40, seed=5):
    """Grounded spring chain, positive definite, with springs spread over three decades (stiff
    parts on soft ones): cond(A) ~ 1e5, so backward-stable solves agree to ~1e-11."""
    rng = np.random.default_rng(seed)
    k = 10.0 ** rng.uniform(0.0, 3.0, n)
    main = np.zeros(n)
    main[:-1] += k[1:]
    main[1:] += k[1:]
    main[0] += k[0]
    return sp.diags([-k[1:], main, -k[1:]], [-1, 0, 1]).tocsc()


@pytest.mark.parametrize("name", ["cholespy", "cholmod", "pardiso"])
def test_every_installed_backend_matches_superlu_and_dense_inertia(name):
    # reference: SuperLU's solution (and numpy's dense LAPACK solve), dense eigvalsh for the inertia
    if name not in available_solvers():
        pytest.skip(f"optional backend {name} is not installed")
    A = stiff_soft_chain()
    rng = np.random.default_rng(2)
    B = rng.normal(size=(A.shape[0], 3))
    X = factorize(A, solver=name).solve(B)
    X_slu = factorize(A, solver="superlu").solve(B)
    # both are backward stable: they agree to cond(A) * eps, below 1e-10 here
    cond = np.linalg.cond(A.toarray())
    assert cond * np.finfo(float).eps < 1e-10
    np.testing.assert_allclose(X, X_slu, rtol=1e-10, atol=1e-10 * np.abs(X_slu).max())
    np.testing.assert_allclose(X, np.linalg.solve(A.toarray(), B), rtol=1e-10, atol=1e-10 * np.abs(X_slu).max())
    # indefinite model: K - sigma M between two eigenvalues; a Cholesky-only backend gives way to SuperLU
    K, M = spring_chain(30, seed=4)
    lam = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    A = (K - 0.5 * (lam[6] + lam[7]) * M).tocsc()
    b = rng.normal(size=30)
    f = factorize(A, solver=name, check_singular=False)
    np.testing.assert_allclose(f.solve(b), factorize(A, solver="superlu", check_singular=False).solve(b),
                               rtol=1e-10, atol=1e-12)
    assert negative_eigenvalue_count(A, solver=name) == negative_eigenvalue_count(A, solver="superlu") == 7
    assert dense_negative_count(A) == 7


def test_cholespy_positive_definite_factor_has_no_negative_pivot():
    pytest.importorskip("cholespy")
    K, M = spring_chain(30, seed=4)
    lam = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    A = (K - 0.5 * lam[0] * M).tocsc()  # shift below the spectrum: positive definite
    f = factorize(A, solver="auto")
    assert f.name == "cholespy"
    assert f.negative_pivot_count() == 0 == dense_negative_count(A)
    b = np.linspace(-1.0, 2.0, 30)
    np.testing.assert_allclose(f.solve(b), np.linalg.solve(A.toarray(), b), rtol=1e-10)


def test_cholespy_hands_numerically_singular_matrix_to_superlu():
    # a floating chain plus 1e-14 of its diagonal is positive definite in exact arithmetic, so
    # Cholesky may succeed, but its pivot ratio (~1e-14 / n) is below the 1e-10 singularity limit
    pytest.importorskip("cholespy")
    K, _ = spring_chain(12, fixed=False, seed=6)
    A = (K + sp.diags(1e-14 * K.diagonal())).tocsc()
    with pytest.raises(ModelError, match=r"DOF index \d+"):
        factorize(A, solver="auto")
    with pytest.raises(ModelError, match=r"DOF index \d+"):
        factorize(A, solver="cholespy")


def test_positive_definite_false_skips_cholesky_only_backends():
    A = stiff_soft_chain(10)
    assert factorize(A, solver="auto", positive_definite=False).name != "cholespy"


@pytest.fixture
def linalg_without_cholespy(monkeypatch):
    """hullvib.linalg re-imported as on a machine where the cholespy package is absent."""
    import importlib
    import importlib.util

    import hullvib.linalg as linalg

    real_find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a, **k: None if name == "cholespy" else real_find_spec(name, *a, **k))
    # a reload re-runs the module in its own namespace: keep the original objects to put back, so
    # that classes other modules imported before (isinstance checks) stay the module's own
    saved = dict(vars(linalg))
    yield importlib.reload(linalg)
    monkeypatch.undo()
    vars(linalg).clear()
    vars(linalg).update(saved)


def test_auto_falls_back_when_cholespy_is_absent(linalg_without_cholespy):
    linalg = linalg_without_cholespy
    assert "cholespy" not in linalg.available_solvers()
    A = stiff_soft_chain(20)
    f = linalg.factorize(A, solver="auto")
    assert f.name in ("superlu", "cholmod", "pardiso")
    b = np.arange(20.0)
    np.testing.assert_allclose(f.solve(b), np.linalg.solve(A.toarray(), b), rtol=1e-10)
    with pytest.raises(ValueError, match="not installed"):
        linalg.factorize(A, solver="cholespy")


# ------------------------------------------------------------------ PARDISO: refactorisation, absence
def test_refactor_new_shift_same_inertia_and_solution_as_superlu():
    # every installed backend: K - sigma M at a second shift through refactor() (PARDISO reuses its
    # ordering and symbolic analysis) solves like SuperLU to 1e-10 and counts like dense eigvalsh
    K, M = spring_chain(40, seed=7)
    lam = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    b = np.random.default_rng(4).normal(size=40)
    for name in available_solvers():
        f = factorize((K - 0.5 * lam[0] * M).tocsc(), solver=name, check_singular=False)
        A2 = (K - 0.5 * (lam[11] + lam[12]) * M).tocsc()
        g = f.refactor(A2, positive_definite=False)
        ref = factorize(A2, solver="superlu", check_singular=False)
        np.testing.assert_allclose(g.solve(b), ref.solve(b), rtol=1e-10, atol=1e-12)
        assert g.negative_pivot_count() == ref.negative_pivot_count() == dense_negative_count(A2) == 12, name


@pytest.fixture
def linalg_without_pardiso(monkeypatch):
    """hullvib.linalg as on a machine without MKL's runtime (no pypardiso / mkl wheel)."""
    import hullvib.linalg as linalg

    monkeypatch.setattr(linalg, "_mkl_runtime_path", lambda: None)
    yield linalg


def test_auto_falls_back_when_pardiso_is_absent(linalg_without_pardiso):
    linalg = linalg_without_pardiso
    assert "pardiso" not in linalg.available_solvers()
    K, M = spring_chain(30, seed=4)
    lam = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    A = (K - 0.5 * (lam[6] + lam[7]) * M).tocsc()
    f = linalg.factorize(A, solver="auto", check_singular=False, positive_definite=False)
    assert f.name in ("superlu", "cholmod")
    assert linalg.negative_eigenvalue_count(A) == dense_negative_count(A) == 7
    b = np.arange(30.0)
    np.testing.assert_allclose(f.solve(b), np.linalg.solve(A.toarray(), b), rtol=1e-10)
    with pytest.raises(ValueError, match="not installed"):
        linalg.factorize(A, solver="pardiso")
    # the block Lanczos modal solver still counts on its own (SuperLU) factor
    from hullvib.analyses.eigen import eigen_lanczos

    K2, M2 = spring_chain(400, seed=5)
    w, _, info = eigen_lanczos(K2, M2, 10)
    ref = sla.eigh(K2.toarray(), M2.toarray(), eigvals_only=True)
    np.testing.assert_allclose(w, ref[:10], rtol=1e-9)
    assert info["sturm_check"]["ok"] and "pardiso" not in info["backend"]


# ------------------------------------------------------------------ a plate-sized indefinite model, every backend
def biharmonic_plate(nx, shift):
    """``L^2 - shift I`` with L the 5-point Dirichlet Laplacian on an nx x nx grid, and the count of its
    negative eigenvalues in closed form: L has the eigenvalues ``mu_i + mu_j``,
    ``mu_k = 2 - 2 cos(k pi / (nx + 1))`` (separable second differences), so ``L^2 - shift I`` has
    ``(mu_i + mu_j)^2 - shift``."""
    T = sp.diags([-np.ones(nx - 1), 2.0 * np.ones(nx), -np.ones(nx - 1)], [-1, 0, 1])
    eye = sp.identity(nx)
    L = (sp.kron(T, eye) + sp.kron(eye, T)).tocsc()
    mu = 2.0 - 2.0 * np.cos(np.arange(1, nx + 1) * np.pi / (nx + 1))
    lam = (mu[:, None] + mu[None, :]) ** 2 - shift
    return (L @ L - shift * sp.identity(nx * nx)).tocsc(), int(np.count_nonzero(lam < 0.0)), np.abs(lam).min()


@pytest.mark.parametrize("name", ["superlu", "cholespy", "cholmod", "pardiso"])
def test_every_backend_solves_and_counts_a_1600_dof_indefinite_plate(name):
    # 1600 DOFs is where PARDISO's two-level factorisation runs on two threads: its solves on another
    # thread count came back wrong (relative error ~1); reference: SuperLU's solution, closed-form count
    if name not in available_solvers():
        pytest.skip(f"optional backend {name} is not installed")
    A, negatives, gap = biharmonic_plate(40, 0.05)
    assert negatives == 24
    rng = np.random.default_rng(8)
    b = rng.standard_normal(A.shape[0])
    B = rng.standard_normal((A.shape[0], 7))
    ref = factorize(A, solver="superlu", check_singular=False)
    f = factorize(A, solver=name, check_singular=False, positive_definite=False)
    # both backward stable: the solutions agree to cond(A) eps = (64 / gap) eps ~ 4e-12 relative
    assert 64.0 / gap * np.finfo(float).eps < 1e-11
    x_ref, X_ref = ref.solve(b), ref.solve(B)
    np.testing.assert_allclose(f.solve(b), x_ref, rtol=0, atol=1e-10 * np.abs(x_ref).max())
    np.testing.assert_allclose(f.solve(B), X_ref, rtol=0, atol=1e-10 * np.abs(X_ref).max())
    X = f.solve_columns(B)
    assert X.flags.f_contiguous
    np.testing.assert_allclose(X, X_ref, rtol=0, atol=1e-10 * np.abs(X_ref).max())
    out = np.full(B.shape, np.nan, order="F")  # solved into a given array: the same solution
    assert f.solve_columns(np.asfortranarray(B), out=out) is out
    np.testing.assert_array_equal(out, X)
    if f.name in ("superlu", "cholmod", "pardiso"):
        assert f.negative_pivot_count() == negatives
    assert negative_eigenvalue_count(A, solver=name) == negatives


def test_shifted_pencil_factor_per_backend_matches_superlu_and_counts():
    # K - sigma M of a spring chain from ShiftedPencil at three shifts, each installed backend, PARDISO
    # reusing the previous factor's analysis; reference: SuperLU on the assembled matrix, dense count
    from hullvib.linalg import ShiftedPencil, factorize_shifted

    K, M = spring_chain(60, seed=9)
    M = (M + sp.diags([np.full(59, 0.1)], [1]) + sp.diags([np.full(59, 0.1)], [-1])).tocsc()  # coupled mass
    lam = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    pencil = ShiftedPencil(K, M)
    b = np.random.default_rng(5).normal(size=60)
    for name in available_solvers():
        prev = None
        for k, sigma in ((0, -0.5 * lam[0]), (5, 0.5 * (lam[4] + lam[5])), (31, 0.5 * (lam[30] + lam[31]))):
            A = (K - sigma * M).tocsc()
            assert abs(pencil.full(sigma) - A).max() == 0.0
            f = factorize_shifted(pencil, sigma, solver=name, positive_definite=k == 0, previous=prev)
            ref = factorize(A, solver="superlu", check_singular=False)
            np.testing.assert_allclose(f.solve(b), ref.solve(b), rtol=1e-10, atol=1e-12)
            if k or f.name != "cholespy":
                assert f.negative_pivot_count() == k == dense_negative_count(A), (name, sigma)
            prev = f


# ------------------------------------------------------------------ PARDISO's Cholesky factor (fast solves)
@pytest.mark.parametrize("reproducible", [True, False])
def test_pardiso_cholesky_of_a_positive_definite_plate_matches_superlu(reproducible):
    # L^2 + 0.05 I on the 40 x 40 grid: positive definite (closed-form spectrum, biharmonic_plate);
    # PARDISO's L L^T (solves on the factor's threads when not reproducible) against SuperLU's
    # solution, single and block right-hand sides; no negative pivot
    if "pardiso" not in available_solvers():
        pytest.skip("optional backend pardiso is not installed")
    A, negatives, gap = biharmonic_plate(40, -0.05)
    assert negatives == 0
    f = factorize(A, solver="auto", positive_definite=True, reproducible=reproducible)
    g = factorize(A, solver="pardiso", positive_definite=True)
    assert f.name == "pardiso" if not reproducible else f.name in ("cholespy", "pardiso")
    assert g._h.mtype == 2 and (reproducible or f._h.mtype == 2)
    ref = factorize(A, solver="superlu")
    rng = np.random.default_rng(9)
    b, B = rng.standard_normal(A.shape[0]), rng.standard_normal((A.shape[0], 6))
    for fact in (f, g):
        for x, x_ref in ((fact.solve(b), ref.solve(b)), (fact.solve_columns(B), ref.solve(B))):
            np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-10 * np.abs(x_ref).max())
        assert fact.negative_pivot_count() == 0


def test_pardiso_cholesky_gives_way_on_indefinite_and_singular_matrices():
    # declared positive definite but not: the L D L^T decides (count from dense eigvalsh); a
    # numerically singular one (floating chain + 1e-14 of its diagonal) is named, as with cholespy
    if "pardiso" not in available_solvers():
        pytest.skip("optional backend pardiso is not installed")
    A, negatives, _ = biharmonic_plate(20, 0.05)
    f = factorize(A, solver="auto", positive_definite=True, reproducible=False, check_singular=False)
    assert f.negative_pivot_count() == negatives == dense_negative_count(A) > 0
    K, _ = spring_chain(12, fixed=False, seed=6)
    S = (K + sp.diags(1e-14 * K.diagonal())).tocsc()
    with pytest.raises(ModelError, match=r"DOF index \d+"):
        factorize(S, solver="auto", positive_definite=True, reproducible=False)
    # refactor of a Cholesky factor: a positive definite shift keeps L L^T, an indefinite one does not
    K, M = spring_chain(40, seed=7)
    lam = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    c = factorize((K - 0.5 * lam[0] * M).tocsc(), solver="pardiso", positive_definite=True)
    A2 = (K - 0.5 * (lam[4] + lam[5]) * M).tocsc()
    c2 = c.refactor(A2, positive_definite=None)
    assert c2.negative_pivot_count() == dense_negative_count(A2) == 5
    bb = np.arange(40.0)
    np.testing.assert_allclose(c2.solve(bb), np.linalg.solve(A2.toarray(), bb), rtol=1e-9)


@pytest.mark.parametrize("threshold", ["PARALLEL_PRODUCT_MIN_NNZ", "PARALLEL_PRODUCT_MIN_ROWS"])
def test_csr_times_block_matches_scipy_and_dense(monkeypatch, threshold):
    # the compiled parallel product (taken by either size threshold) against scipy's (same summation
    # order: equal to the bit) and a dense product (1e-14 of the entries' scale); non-CSR inputs and
    # single vectors take scipy's path
    import hullvib.linalg
    from hullvib.linalg import csr_times_block

    monkeypatch.setattr(hullvib.linalg, threshold, 0)  # the compiled kernel at this size
    kernel, calls = hullvib.linalg._csr_times_rows, []

    def counted(*args):
        calls.append(1)
        return kernel(*args)

    monkeypatch.setattr(hullvib.linalg, "_csr_times_rows", counted)

    A = random_symmetric(300, 0.05, 3).tocsr()
    X = np.asfortranarray(np.random.default_rng(2).standard_normal((300, 7)))
    Y = csr_times_block(A, X)
    assert calls == [1]
    assert Y.flags.f_contiguous and Y.shape == (300, 7)
    np.testing.assert_array_equal(Y, A @ X)
    np.testing.assert_allclose(Y, A.toarray() @ X, rtol=0, atol=1e-14 * (abs(A).toarray() @ abs(X)).max())
    np.testing.assert_array_equal(csr_times_block(A.tocsc(), X), A @ X)
    np.testing.assert_array_equal(csr_times_block(A, X[:, :1]), A @ X[:, :1])
    # into a given column-major array, on either path (it is the array returned); a row-major or
    # overlapping one is not written into
    for B in (A, A.tocsc()):
        out = np.full((300, 7), np.nan, order="F")
        assert csr_times_block(B, X, out=out) is out
        np.testing.assert_array_equal(out, A @ X)
    for B in (A, A.tocsc()):
        row_major = np.zeros((300, 7))
        np.testing.assert_array_equal(csr_times_block(B, X, out=row_major), A @ X)
        assert not row_major.any()


def test_block_product_of_a_nearly_diagonal_matrix():
    # BlockProduct splits a lumped-mass-like matrix (diagonal but for a few coupled rows) into its
    # diagonal and the coupled block; reference: the dense product (1e-14 of the entries' scale)
    from hullvib.linalg import BlockProduct, SparsePlusLowRank

    rng = np.random.default_rng(11)
    n = 400
    coupled = np.sort(rng.choice(n, 30, replace=False))
    C = rng.standard_normal((30, 30))
    dense = np.diag(rng.uniform(1.0, 2.0, n))
    dense[np.ix_(coupled, coupled)] += C @ C.T          # a symmetric block on 30 rows and columns
    A = sp.csr_matrix(dense)
    W = sp.csc_matrix(rng.standard_normal((n, 2)) * (rng.uniform(size=(n, 1)) < 0.05))
    X = np.asfortranarray(rng.standard_normal((n, 9)))
    scale = (np.abs(dense) @ np.abs(X)).max()
    product = BlockProduct(A)
    assert product._split is not None and product._split[1].size == 30
    out = np.full((n, 9), np.nan, order="F")
    assert product(X, out=out) is out
    np.testing.assert_allclose(out, dense @ X, rtol=0, atol=1e-14 * scale)
    np.testing.assert_allclose(product(X[:, 0]), dense @ X[:, 0], rtol=0, atol=1e-14 * scale)
    with_low_rank = BlockProduct(SparsePlusLowRank(A, W))
    full = dense + (W @ W.T).toarray()
    np.testing.assert_allclose(with_low_rank(X), full @ X, rtol=0, atol=1e-14 * (np.abs(full) @ np.abs(X)).max())
    # a matrix coupled on most rows keeps the plain product
    B = random_symmetric(n, 0.05, 4).tocsr()
    plain = BlockProduct(B)
    assert plain._split is None
    np.testing.assert_array_equal(plain(X), B @ X)


def test_csr_times_block_in_a_forked_child(monkeypatch):
    # a child forked after the parent ran the parallel product (numba's GNU OpenMP layer aborts such
    # a child if it uses OpenMP again) still multiplies, serially, to scipy's result
    import multiprocessing

    import hullvib.linalg
    from hullvib.linalg import csr_times_block

    monkeypatch.setattr(hullvib.linalg, "PARALLEL_PRODUCT_MIN_NNZ", 0)

    A = random_symmetric(200, 0.05, 4).tocsr()
    X = np.asfortranarray(np.random.default_rng(5).standard_normal((200, 4)))
    csr_times_block(A, X)
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(1) as pool:
        Y = pool.apply_async(csr_times_block, (A, X)).get(timeout=60)
    np.testing.assert_array_equal(Y, A @ X)


@pytest.mark.parametrize("chunk", [1, 7, 1 << 20])
def test_abs_row_sums_match_the_dense_row_sums(monkeypatch, chunk):
    # reference: numpy's sums of |A_ij| over the rows of the dense matrix; chunks smaller than a
    # row, across rows and holding the whole matrix, and empty rows at the start, middle and end
    import hullvib.linalg as linalg

    monkeypatch.setattr(linalg, "_ROW_SUM_CHUNK", chunk)
    rng = np.random.default_rng(3)
    D = rng.standard_normal((40, 30)) * (rng.random((40, 30)) < 0.3)
    D[[0, 17, 18, 39]] = 0.0
    D[5] = rng.standard_normal(30)                  # a full row, longer than the small chunks
    got = linalg.abs_row_sums(sp.csr_matrix(D))
    np.testing.assert_allclose(got, np.abs(D).sum(axis=1), rtol=1e-14, atol=0.0)
