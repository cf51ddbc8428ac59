"""Fill-reducing orderings kept on disk by sparsity pattern (hullvib.ordering_cache): a kept ordering
is only a speed-up, so a factor that uses one must solve as SciPy's SuperLU does (an independent
solver), and anything in the store that is not a permutation of the unknowns must be ignored."""

from __future__ import annotations

import os

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from hullvib import ordering_cache
from hullvib.linalg import available_solvers, factorize


@pytest.fixture
def store(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("HULLVIB_ORDERING_CACHE", raising=False)
    return tmp_path / "hullvib" / "orderings"


def test_round_trip_and_what_is_ignored(store):
    n = ordering_cache.MIN_SIZE + 7
    perm = np.random.default_rng(1).permutation(n).astype(np.int32)
    ordering_cache.store("abc", perm)
    assert np.array_equal(ordering_cache.load("abc", n), perm)
    assert ordering_cache.load("abc", n + 1) is None        # another size: another file
    assert ordering_cache.load("other", n) is None
    path = store / f"{n}-abc.npy"
    bad = perm.copy()
    bad[0] = bad[1]                                           # a repeated index: not a permutation
    np.save(path, bad)
    assert ordering_cache.load("abc", n) is None
    np.save(path, perm.astype(np.int64))                     # another dtype
    assert ordering_cache.load("abc", n) is None
    path.write_bytes(b"not an array")
    assert ordering_cache.load("abc", n) is None
    ordering_cache.store("abc", perm)                         # overwritten whole
    assert np.array_equal(ordering_cache.load("abc", n), perm)
    assert not [f for f in os.listdir(store) if f.endswith(".tmp")]


def test_small_patterns_and_the_switch(store, monkeypatch):
    small = np.arange(ordering_cache.MIN_SIZE - 1, dtype=np.int32)
    ordering_cache.store("small", small)
    assert not store.exists()
    monkeypatch.setenv("HULLVIB_ORDERING_CACHE", "0")
    ordering_cache.store("off", np.arange(ordering_cache.MIN_SIZE, dtype=np.int32))
    assert ordering_cache.folder() is None and not store.exists()


def test_only_the_newest_files_are_kept(store):
    n = ordering_cache.MIN_SIZE
    for i in range(ordering_cache.FILES_KEPT + 3):
        ordering_cache.store(f"k{i}", np.arange(n, dtype=np.int32))
        os.utime(store / f"{n}-k{i}.npy", (1e9 + i, 1e9 + i))   # strictly increasing ages
    kept = sorted(os.listdir(store))
    assert len(kept) == ordering_cache.FILES_KEPT
    assert f"{n}-k0.npy" not in kept and f"{n}-k{ordering_cache.FILES_KEPT + 2}.npy" in kept


@pytest.mark.skipif("pardiso" not in available_solvers(), reason="PARDISO (pypardiso/mkl) not installed")
def test_pardiso_with_a_kept_ordering_solves_like_superlu(store):
    from hullvib.linalg import _MKLPardiso

    m = 80                                                    # 6400 unknowns: stored
    lap = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(m, m))
    A = (sp.kron(lap, sp.eye(m)) + sp.kron(sp.eye(m), lap) - 0.3 * sp.eye(m * m)).tocsr()  # indefinite
    b = np.random.default_rng(2).standard_normal((m * m, 3))
    reference = spla.splu(A.tocsc()).solve(b)
    # eigenvalues of the 1-D second difference: 2 - 2 cos(k pi / (m + 1)), k = 1 ... m; of A the
    # pairwise sums minus 0.3 (Kronecker sum)
    mu = 2.0 - 2.0 * np.cos(np.arange(1, m + 1) * np.pi / (m + 1))
    negative_reference = int(np.sum(mu[:, None] + mu[None, :] - 0.3 < 0))
    _MKLPardiso._orderings.clear()
    first = factorize(A, solver="pardiso", positive_definite=False)
    files = os.listdir(store)
    assert len(files) == 1                                    # METIS's ordering was kept
    # a valid ordering METIS would not give (the unknowns in reverse), put in the store: a new
    # process must use it as it is
    reverse = np.arange(m * m, dtype=np.int32)[::-1].copy()
    np.save(store / files[0], reverse)
    _MKLPardiso._orderings.clear()                            # as in a new process
    second = factorize(A, solver="pardiso", positive_definite=False)
    assert np.array_equal(second._h._perm, reverse)
    scale = np.abs(reference).max()
    for fact in (first, second):
        # two backward-stable direct solvers: eps * cond(A) apart; cond(A) here is below 1e3
        assert np.abs(fact.solve(b) - reference).max() <= 1e-10 * scale
        assert fact.negative_pivot_count() == negative_reference
    # a damaged file: METIS runs again and the factor is still right
    (store / files[0]).write_bytes(b"\x93NUMPY broken")
    _MKLPardiso._orderings.clear()
    third = factorize(A, solver="pardiso", positive_definite=False)
    assert np.abs(third.solve(b) - reference).max() <= 1e-10 * scale
    key = files[0][:-len(".npy")].split("-", 1)[1]
    assert ordering_cache.load(key, m * m) is not None        # and the new ordering replaced it


@pytest.mark.skipif("pardiso" not in available_solvers(), reason="PARDISO (pypardiso/mkl) not installed")
def test_a_factor_for_fast_solves_orders_afresh(store):
    from hullvib.linalg import _MKLPardiso

    m = 80                                                    # 6400 unknowns, positive definite
    lap = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(m, m))
    A = (sp.kron(lap, sp.eye(m)) + sp.kron(sp.eye(m), lap) + 0.1 * sp.eye(m * m)).tocsr()
    b = np.random.default_rng(3).standard_normal(m * m)
    reference = spla.splu(A.tocsc()).solve(b)                 # SciPy's SuperLU, an independent solver
    _MKLPardiso._orderings.clear()
    fast = factorize(A, solver="auto", positive_definite=True, reproducible=False)
    assert fast.name == "pardiso"
    assert not store.exists() or not os.listdir(store)        # no ordering kept for it
    # a kept ordering of the same pattern (the unknowns in reverse, which METIS would not give),
    # as a reproducible factor of an earlier run would leave it: the fast factor does not take it
    reverse = np.arange(m * m, dtype=np.int32)[::-1].copy()
    key = factorize(A, solver="pardiso", positive_definite=False)._h._key[1]
    ordering_cache.store(key, reverse)
    _MKLPardiso._orderings.clear()                            # as in a new process
    again = factorize(A, solver="auto", positive_definite=True, reproducible=False)
    assert not np.array_equal(again._h._perm, reverse)
    for fact in (fast, again):
        # two backward-stable direct solvers on a matrix of condition number below 1e4
        assert np.abs(fact.solve(b) - reference).max() <= 1e-10 * np.abs(reference).max()
