"""Rigid-body vectors, participation factors, effective masses, MAC and mode pairing.

Reference: completeness of the modal basis, ``Phi Phi^T = M^-1`` for mass-normalised modes, so
the effective masses of ALL modes sum to ``diag(R^T M R)`` (total mass in x, y, z and the mass
moments of inertia about the reference axes; Chopra, Dynamics of Structures, sec. 13.2).
"""

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from hullvib.analyses.modal_quantities import (effective_modal_mass, effective_modal_mass_fractions,
                                           modal_assurance, pair_modes, participation_factors,
                                           rigid_body_mass, rigid_body_vectors, subspace_mac)


def point_mass_spring_model(nn=7, seed=5, lumped=True):
    """3-D nodes with 6 DOFs: point masses + rotary inertia, random SPD springs in all 6 DOFs."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (nn, 3))
    ndof = 6 * nn
    G = rng.normal(size=(ndof, ndof))
    K = G @ G.T + ndof * np.eye(ndof)  # SPD, couples every DOF
    mass = rng.uniform(1.0, 4.0, nn)
    inertia = rng.uniform(0.01, 0.1, (nn, 3))
    M = np.diag(np.column_stack([mass, mass, mass, inertia]).ravel())
    if not lumped:  # a rigid-link-like coupling makes M non-diagonal but still SPD
        T = np.eye(ndof) + 0.1 * np.triu(rng.normal(size=(ndof, ndof)), 1)
        M = T.T @ M @ T
    return K, sp.csr_matrix(M), X, mass, inertia


def test_rigid_body_vectors_small_rotation_kinematics():
    X = np.array([[1.0, 0.0, 0.0], [0.0, 2.0, 3.0]])
    ref = np.array([0.0, 0.0, 1.0])
    R = rigid_body_vectors(X, ref).reshape(2, 6, 6)
    # rotation about z at node (1, 0, 0): u = e_z x (1, 0, -1) = (0, 1, 0), rz = 1
    np.testing.assert_allclose(R[0, :, 5], [0, 1, 0, 0, 0, 1])
    # rotation about x at node (0, 2, 3): u = e_x x (0, 2, 2) = (0, -2, 2), rx = 1
    np.testing.assert_allclose(R[1, :, 3], [0, -2, 2, 1, 0, 0])
    # rotation about y at node (1, 0, 0): u = e_y x (1, 0, -1) = (-1, 0, -1)
    np.testing.assert_allclose(R[0, :, 4], [-1, 0, -1, 0, 1, 0])
    np.testing.assert_allclose(R[:, :3, :3], np.broadcast_to(np.eye(3), (2, 3, 3)))
    assert rigid_body_vectors(X, ref, ndof_per_node=3).shape == (6, 6)


def test_rigid_body_mass_is_total_mass_and_inertia():
    K, M, X, mass, inertia = point_mass_spring_model()
    ref = np.array([0.1, -0.2, 0.3])
    R = rigid_body_vectors(X, ref)
    total = rigid_body_mass(M, R)
    d = X - ref
    Ixx = np.sum(mass * (d[:, 1] ** 2 + d[:, 2] ** 2) + inertia[:, 0])
    Iyy = np.sum(mass * (d[:, 0] ** 2 + d[:, 2] ** 2) + inertia[:, 1])
    Izz = np.sum(mass * (d[:, 0] ** 2 + d[:, 1] ** 2) + inertia[:, 2])
    np.testing.assert_allclose(total, [mass.sum()] * 3 + [Ixx, Iyy, Izz], rtol=1e-12)


@pytest.mark.parametrize("lumped", [True, False])
def test_effective_masses_of_all_modes_sum_to_rigid_body_mass(lumped):
    K, M, X, mass, _ = point_mass_spring_model(lumped=lumped)
    _, phi = sla.eigh(K, M.toarray())  # all modes, mass-normalised by LAPACK
    R = rigid_body_vectors(X, X.mean(axis=0))
    meff = effective_modal_mass(phi, M, R)
    assert meff.shape == (K.shape[0], 6)
    total = rigid_body_mass(M, R)
    np.testing.assert_allclose(meff.sum(axis=0), total, rtol=1e-9)
    if lumped:
        np.testing.assert_allclose(meff[:, :3].sum(axis=0), mass.sum(), rtol=1e-9)
    np.testing.assert_allclose(effective_modal_mass_fractions(phi, M, R).sum(axis=0), 1.0, rtol=1e-9)
    np.testing.assert_allclose(participation_factors(phi, M, R) ** 2, meff)


def test_mac_of_basis_with_itself_is_identity():
    K, M, *_ = point_mass_spring_model()
    _, phi = sla.eigh(K, M.toarray())
    np.testing.assert_allclose(modal_assurance(phi, phi, M), np.eye(phi.shape[1]), atol=1e-10)
    unweighted = modal_assurance(phi[:, :5], phi[:, :5])
    np.testing.assert_allclose(np.diag(unweighted), 1.0, rtol=1e-12)
    assert np.all((unweighted >= 0.0) & (unweighted <= 1.0 + 1e-12))


def test_pair_modes_compares_repeated_roots_as_subspaces():
    rng = np.random.default_rng(0)
    Q, _ = np.linalg.qr(rng.normal(size=(30, 6)))
    freq = np.array([0.0, 0.0, 5.0, 7.0, 7.0, 9.0])
    # set b: the double roots (0, 0) and (7, 7) in a basis rotated by 45 degrees
    c = np.sqrt(0.5)
    rot = np.eye(6)
    rot[np.ix_([0, 1], [0, 1])] = [[c, -c], [c, c]]
    rot[np.ix_([3, 4], [3, 4])] = [[c, c], [-c, c]]
    phi_b = Q @ rot
    freq_b = freq * (1 + 1e-9) + np.array([1e-7, -1e-7, 0, 0, 0, 0])
    mode_by_mode = np.diag(modal_assurance(Q, phi_b))
    assert mode_by_mode[3] == pytest.approx(0.5)  # one-by-one pairing would fail
    pairs = pair_modes(freq, Q, freq_b, phi_b)
    assert [list(p["a"]) for p in pairs] == [[0, 1], [2], [3, 4], [5]]
    for p in pairs:
        assert p["mac"] == pytest.approx(1.0, abs=1e-12)
        assert p["mac_sum"] == pytest.approx(len(p["a"]), abs=1e-12)
        assert p["rel_diff"] < 1e-6
    # a genuinely different mode in the cluster is caught
    phi_c = phi_b.copy()
    phi_c[:, 4] = np.linalg.qr(np.column_stack([Q, rng.normal(size=30)]))[0][:, 6]
    bad = pair_modes(freq, Q, freq_b, phi_c)
    assert bad[2]["mac"] < 0.01


def test_subspace_mac_of_rotated_basis():
    rng = np.random.default_rng(2)
    A = rng.normal(size=(20, 3))
    B = A @ rng.normal(size=(3, 3))  # same span, different basis
    np.testing.assert_allclose(subspace_mac(A, B), 1.0, atol=1e-12)
