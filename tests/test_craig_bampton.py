"""Craig-Bampton reduction (hullvib.analyses.craig_bampton) against independent references.

References:
* closed-form frequencies of uniform spring-mass chains (derived in :func:`fixed_free_chain`
  and :func:`free_free_chain`);
* the full static solution by scipy's SuperLU (``scipy.sparse.linalg.spsolve``) and the full
  spectrum by LAPACK (``scipy.linalg.eigh``), neither of which goes through hullvib;
* theorems: the static response to boundary loads lies in the span of the constraint modes
  (R.R. Craig, M.C.C. Bampton, AIAA J. 6 (1968) 1313-1319); Ritz values are upper bounds of
  the eigenvalues and do not increase when the subspace grows (Courant-Fischer minimax;
  Bathe, *Finite Element Procedures*, 2nd ed., sec. 10.3.2).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from conftest import line_mesh
from hullvib.analyses.craig_bampton import CraigBamptonBasis, craig_bampton
from hullvib.errors import ModelError

N_CHAIN = 200
K_SPRING = 1.0e4  # N/m
MASS = 2.0        # kg


def fixed_free_chain(n=N_CHAIN, k=K_SPRING, m=MASS):
    """n masses m in a line, spring k to the ground at mass 1 and between neighbours; mass n free.

    Closed form: ``u_p = sin(p theta)`` solves ``-k u_(p-1) + 2k u_p - k u_(p+1) = m w^2 u_p`` with
    ``m w^2 = 2k (1 - cos theta) = 4k sin^2(theta / 2)`` and ``u_0 = 0`` (ground); the free end
    needs ``u_(n+1) = u_n``, i.e. ``cos((n + 1/2) theta) = 0``, ``theta_j = (2j - 1) pi / (2n + 1)``:
    ``w_j = 2 sqrt(k/m) sin((2j - 1) pi / (2 (2n + 1)))``, j = 1..n.
    """
    diag = np.full(n, 2.0 * k)
    diag[-1] = k
    K = sp.diags([diag, np.full(n - 1, -k), np.full(n - 1, -k)], [0, 1, -1], format="csr")
    M = sp.identity(n, format="csr") * m
    j = np.arange(1, n + 1)
    omega = 2.0 * np.sqrt(k / m) * np.sin((2 * j - 1) * np.pi / (2 * (2 * n + 1)))
    return K, M, omega


def free_free_chain(n=N_CHAIN, k=K_SPRING, m=MASS):
    """n masses m joined by n - 1 springs k, both ends free.

    Closed form: ``u_p = cos((p - 1/2) theta)`` satisfies both free-end conditions
    (``u_0 = u_1``, ``u_(n+1) = u_n``) when ``sin(n theta) = 0``, ``theta_j = j pi / n``:
    ``w_j = 2 sqrt(k/m) sin(j pi / (2n))``, j = 0..n-1 (j = 0: the rigid translation).
    """
    diag = np.full(n, 2.0 * k)
    diag[[0, -1]] = k
    K = sp.diags([diag, np.full(n - 1, -k), np.full(n - 1, -k)], [0, 1, -1], format="csr")
    M = sp.identity(n, format="csr") * m
    omega = 2.0 * np.sqrt(k / m) * np.sin(np.arange(n) * np.pi / (2 * n))
    return K, M, omega


@pytest.fixture(scope="module")
def cantilever(tmp_path_factory):
    """3-D steel cantilever, 2 m, 40 beam elements, through hullvib's public API (K_ff, M_ff, gravity load)."""
    from hullvib import api

    folder = tmp_path_factory.mktemp("cb_beam")
    line_mesh(folder / "beam.msh", 40, 2.0)
    case = {
        "title": "cantilever",
        "mesh": {"file": str(folder / "beam.msh")},
        "materials": {"steel": {"E": 210e9, "nu": 0.3, "rho": 7850.0}},
        "beams": [{"set": "members", "material": "steel",
                   "section": {"shape": "rect", "b": 0.05, "h": 0.02}, "orientation": [0.0, 0.0, 1.0]}],
        "supports": [{"nodes": "start", "fix": "all"}],
        "analysis": {"type": "modal", "modes": 6},
    }
    prep = api.prepare(api.load(case))
    K = prep.reduction.ff(prep.K)
    M = prep.reduction.ff(prep.M)
    free = prep.reduction.free

    def dof(node, comp):
        return int(np.searchsorted(free, 6 * node + comp))

    # gravity along -z on the free DOFs: f = -g M e_z
    ez = (free % 6 == 2).astype(float)
    gravity = -9.81 * (M @ ez)
    return K, M, dof, gravity


def static_reduced(cb: CraigBamptonBasis, F):
    """Static response of the reduced model, u = T diag(1/w^2) T^T F (T^T K T = diag(w^2))."""
    return cb.expand(cb.reduce_vector(F) / cb.omega2[:, None])


def rel_err(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


# ---- orthonormality --------------------------------------------------------------------------


@pytest.mark.parametrize("inertia", [False, True])
def test_basis_is_mass_orthonormal_and_stiffness_diagonal(cantilever, inertia):
    K, M, dof, gravity = cantilever
    tip = 40
    boundary = [dof(tip, 1), dof(tip, 2), dof(tip, 3), dof(20, 2), dof(20, 4)]
    cb = craig_bampton(K, M, boundary, 12, extra_loads=gravity[:, None], boundary_inertia=inertia)
    assert cb.T.shape == (K.shape[0], cb.r) and cb.T.dtype == np.float64
    assert cb.r == 12 + 5 + 1 + (5 if inertia else 0) - cb.n_dropped
    assert np.all(np.diff(cb.omega2) >= 0.0)
    I = cb.T.T @ (M @ cb.T)
    Kr = cb.T.T @ (K @ cb.T)
    assert np.abs(I - np.eye(cb.r)).max() < 1e-10
    # dense symmetric eigensolvers have backward error O(eps ||A||) (Golub & Van Loan, 4th ed., sec. 8.3)
    assert np.abs(Kr - np.diag(cb.omega2)).max() < 1e-10 * cb.omega2.max()
    # the helpers: reduce_matrix is the same projection
    assert np.abs(cb.reduce_matrix(K) - np.diag(cb.omega2)).max() < 1e-10 * cb.omega2.max()


def test_basis_arrays_are_read_only():
    K, M, _ = fixed_free_chain()
    cb = craig_bampton(K, M, [199], 5)
    with pytest.raises(ValueError):
        cb.T[0, 0] = 1.0
    with pytest.raises(ValueError):
        cb.omega2[0] = 1.0


# ---- static exactness ------------------------------------------------------------------------


def test_static_response_to_boundary_loads_is_exact_chain():
    K, M, _ = fixed_free_chain()
    boundary = np.array([0, 60, 130, 199])
    cb = craig_bampton(K, M, boundary, 10)
    rng = np.random.default_rng(1)
    F = np.zeros((N_CHAIN, 3))
    F[boundary] = rng.uniform(-1.0, 1.0, (boundary.size, 3)) * 1e3
    u_full = spla.spsolve(K.tocsc(), F)
    assert rel_err(static_reduced(cb, F), u_full) < 1e-10
    # an interior load not given as an extra load is not reproduced exactly: the check can fail
    f = np.zeros(N_CHAIN)
    f[95] = 1e3
    u_int = spla.spsolve(K.tocsc(), f)
    assert rel_err(static_reduced(cb, f[:, None])[:, 0], u_int) > 1e-4


def test_static_response_to_boundary_loads_is_exact_beam(cantilever):
    K, M, dof, _ = cantilever
    boundary = np.array([dof(40, 1), dof(40, 2), dof(40, 3), dof(40, 5), dof(25, 2)])
    cb = craig_bampton(K, M, boundary, 8)
    F = np.zeros((K.shape[0], 2))
    F[boundary, 0] = [100.0, -250.0, 0.0, 0.0, 40.0]      # forces (N)
    F[boundary, 1] = [0.0, 0.0, 30.0, -15.0, 0.0]          # moments (N m) at the tip
    u_full = spla.spsolve(K.tocsc(), F)
    assert rel_err(static_reduced(cb, F), u_full) < 1e-10


def test_static_response_to_extra_loads_is_exact(cantilever):
    K, M, dof, gravity = cantilever
    boundary = [dof(40, 2), dof(40, 1)]
    rng = np.random.default_rng(2)
    random_load = rng.uniform(-1.0, 1.0, K.shape[0]) * 50.0
    F = np.column_stack([gravity, random_load])
    u_full = spla.spsolve(K.tocsc(), F)
    cb = craig_bampton(K, M, boundary, 6, extra_loads=F)
    assert cb.n_residual == 2
    assert rel_err(static_reduced(cb, F[:, :1]), u_full[:, :1]) < 1e-10
    assert rel_err(static_reduced(cb, F[:, 1:]), u_full[:, 1:]) < 1e-10
    # without the residual vectors the gravity preload is not reproduced exactly
    cb0 = craig_bampton(K, M, boundary, 6)
    assert rel_err(static_reduced(cb0, F[:, :1]), u_full[:, :1]) > 1e-6


def test_dependent_extra_loads_are_dropped():
    K, M, _ = fixed_free_chain()
    boundary = np.array([0, 199])
    interior = np.setdiff1d(np.arange(N_CHAIN), boundary)
    # first fixed-interface mode by LAPACK: K_ii^-1 M_ii phi_1 = phi_1 / w_1^2 lies in span(Phi)
    Kd, Md = K.toarray(), M.toarray()
    _, V = sla.eigh(Kd[np.ix_(interior, interior)], Md[np.ix_(interior, interior)])
    in_span = np.zeros(N_CHAIN)
    in_span[interior] = Md[np.ix_(interior, interior)] @ V[:, 0]
    f = np.random.default_rng(3).uniform(-1.0, 1.0, N_CHAIN)
    on_boundary = np.zeros(N_CHAIN)
    on_boundary[boundary] = [1.0, -2.0]
    F = np.column_stack([f, 2.0 * f, in_span, on_boundary, f + 3.0 * in_span])
    cb = craig_bampton(K, M, boundary, 5, extra_loads=F)
    assert cb.n_residual == 1
    assert cb.r == 5 + 2 + 1
    u_full = spla.spsolve(K.tocsc(), F)
    assert rel_err(static_reduced(cb, F), u_full) < 1e-10


# ---- eigenvalue accuracy ---------------------------------------------------------------------


def test_frequencies_are_upper_bounds_and_converge_with_n_modes():
    K, M, omega = fixed_free_chain()
    boundary = [0, 60, 130, 199]
    previous = None
    first_errors = []
    for n_modes in (5, 10, 20, 40):
        cb = craig_bampton(K, M, boundary, n_modes)
        w = np.sqrt(cb.omega2)
        # Rayleigh-Ritz upper bounds, to the rounding of the dense eigensolver
        assert np.all(w >= omega[:cb.r] * (1.0 - 1e-10))
        if previous is not None:
            # nested subspaces (the same constraint modes, more fixed-interface modes):
            # each Ritz value cannot increase (Courant-Fischer)
            m = previous.size
            assert np.all(w[:m] <= previous * (1.0 + 1e-10))
        previous = w
        first_errors.append(np.max(w[:3] / omega[:3] - 1.0))
    assert np.all(np.diff(first_errors) < 0.0)


@pytest.mark.parametrize("boundary", [[199], [100], [0, 60, 130, 199]])
@pytest.mark.parametrize("n_modes", [10, 20, 40])
def test_boundary_inertia_residuals_reach_0p1_percent_below_cutoff(boundary, n_modes):
    K, M, omega = fixed_free_chain()
    plain = craig_bampton(K, M, boundary, n_modes)
    cb = craig_bampton(K, M, boundary, n_modes, boundary_inertia=True)
    cutoff = 2.0 * np.pi * cb.fixed_interface_hz[-1] / 1.5
    below = omega < cutoff
    assert below.sum() >= n_modes // 2
    w = np.sqrt(cb.omega2[:below.sum()])
    assert np.all(w >= omega[below] * (1.0 - 1e-10))
    assert np.max(w / omega[below] - 1.0) < 1e-3
    # the plain basis is a subspace of the enriched one: its Ritz values are not lower
    w_plain = np.sqrt(plain.omega2[:below.sum()])
    assert np.all(w <= w_plain * (1.0 + 1e-10))


def test_fixed_interface_frequencies_against_lapack():
    K, M, _ = fixed_free_chain()
    boundary = np.array([0, 60, 130, 199])
    interior = np.setdiff1d(np.arange(N_CHAIN), boundary)
    Kd, Md = K.toarray(), M.toarray()
    w2 = sla.eigh(Kd[np.ix_(interior, interior)], Md[np.ix_(interior, interior)], eigvals_only=True)
    cb = craig_bampton(K, M, boundary, 12)
    assert cb.fixed_interface_hz.shape == (12,)
    np.testing.assert_allclose(cb.fixed_interface_hz, np.sqrt(w2[:12]) / (2.0 * np.pi), rtol=1e-10)


def test_beam_frequencies_against_full_lapack(cantilever):
    K, M, dof, _ = cantilever
    boundary = [dof(40, 1), dof(40, 2), dof(20, 2)]
    w_full = np.sqrt(sla.eigh(K.toarray(), M.toarray(), eigvals_only=True))
    cb = craig_bampton(K, M, boundary, 15, boundary_inertia=True)
    below = w_full < 2.0 * np.pi * cb.fixed_interface_hz[-1] / 1.5
    w = np.sqrt(cb.omega2[:below.sum()])
    assert below.sum() >= 5
    assert np.all(w >= w_full[below] * (1.0 - 1e-10))
    assert np.max(w / w_full[below] - 1.0) < 1e-3


# ---- free rigid-body motion ------------------------------------------------------------------


@pytest.mark.parametrize("boundary", [[0, 199], [100]])
def test_free_free_chain_keeps_the_rigid_body_mode(boundary):
    K, M, omega = free_free_chain()
    with pytest.raises(Exception):  # K itself is singular (rigid translation)
        sla.cholesky(K.toarray())
    cb = craig_bampton(K, M, boundary, 20, boundary_inertia=True)
    assert abs(cb.omega2[0]) < 1e-10 * cb.omega2.max()
    rigid = cb.T[:, 0] * np.sqrt(N_CHAIN * MASS)  # unit translation, mass-normalised
    assert np.abs(np.abs(rigid) - 1.0).max() < 1e-8
    cutoff = 2.0 * np.pi * cb.fixed_interface_hz[-1] / 1.5
    below = np.flatnonzero((omega < cutoff) & (omega > 0.0))
    w = np.sqrt(cb.omega2[below])
    assert np.all(w >= omega[below] * (1.0 - 1e-10))
    assert np.max(w / omega[below] - 1.0) < 1e-3


# ---- helpers ---------------------------------------------------------------------------------


def test_reduce_operator_and_expand():
    K, M, _ = fixed_free_chain()
    cb = craig_bampton(K, M, [0, 120], 6)
    # spring deflection operator between masses 0 and 120 and to the ground at 199
    D = sp.csr_matrix(([1.0, -1.0, 1.0], ([0, 0, 1], [0, 120, 199])), shape=(2, N_CHAIN))
    np.testing.assert_allclose(cb.reduce_operator(D), D.toarray() @ cb.T, rtol=0, atol=1e-14)
    q = np.random.default_rng(4).uniform(-1.0, 1.0, (cb.r, 7))
    assert cb.expand(q).shape == (N_CHAIN, 7)
    assert cb.expand(q[:, 0]).shape == (N_CHAIN,)
    assert cb.reduce_vector(np.ones(N_CHAIN)).shape == (cb.r,)


# ---- bad input -------------------------------------------------------------------------------


def test_unrestrained_interior_is_a_model_error():
    K, M, _ = free_free_chain()
    with pytest.raises(ModelError, match="K_ii"):
        craig_bampton(K, M, [], 5)
    # two chains not joined: holding one end leaves the other chain free
    half, _, _ = free_free_chain(100)
    K2 = sp.block_diag([half, half], format="csr")
    with pytest.raises(ModelError, match="K_ii .*singular at DOF index 1[0-9][0-9]"):
        craig_bampton(K2, sp.identity(200, format="csr"), [0], 5)


@pytest.mark.parametrize("kwargs, match", [
    (dict(boundary=[0, 0], n_modes=3), "distinct"),
    (dict(boundary=[200], n_modes=3), "0..199"),
    (dict(boundary=[0], n_modes=200), "n_modes"),
    (dict(boundary=[0], n_modes=3, extra_loads=np.ones((10, 1))), "extra_loads"),
])
def test_bad_arguments(kwargs, match):
    K, M, _ = fixed_free_chain()
    with pytest.raises(ValueError, match=match):
        craig_bampton(K, M, **kwargs)


def test_unsymmetric_stiffness_is_refused():
    K, M, _ = fixed_free_chain()
    K = K.tolil()
    K[0, 1] = -2.0 * K_SPRING
    with pytest.raises(ValueError, match="not symmetric"):
        craig_bampton(K.tocsr(), M, [199], 3)


def test_indefinite_interior_is_a_model_error():
    K, M, _ = fixed_free_chain()
    interior = np.arange(N_CHAIN - 1)
    # a shift between the first two fixed-interface eigenvalues (LAPACK) makes K_ii indefinite
    w2 = sla.eigh(K.toarray()[np.ix_(interior, interior)], M.toarray()[np.ix_(interior, interior)],
                  eigvals_only=True)
    shifted = (K - 0.5 * (w2[0] + w2[1]) * M).tocsr()
    with pytest.raises(ModelError, match="not positive definite"):
        craig_bampton(shifted, M, [N_CHAIN - 1], 3)
