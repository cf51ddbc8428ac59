"""Spring and damper kernels: chains of point masses against closed-form eigenvalues, closed-form matrices."""

import numpy as np
import pytest
import scipy.linalg as sla

from hullvib.assembly import assemble_csr, element_dof_map
from hullvib.elements.spring import (
    ground_damper_damping,
    ground_spring_stiffness,
    two_node_damper_damping,
    two_node_spring_stiffness,
)


def random_rotation(seed):
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


def chain_stiffness(k_ground, k_links, axes, nnode):
    """Global K (dense) of a chain: ground spring at node 0, node i -- node i+1 links."""
    ndof = 6 * nnode
    kg = ground_spring_stiffness(k_ground[None], None if axes is None else axes[None])
    K = assemble_csr(element_dof_map(np.array([[0]])), kg, ndof)
    links = np.c_[np.arange(nnode - 1), np.arange(1, nnode)]
    kl = two_node_spring_stiffness(k_links, None if axes is None else np.broadcast_to(axes, (nnode - 1, 3, 3)))
    K = K + assemble_csr(element_dof_map(links), kl, ndof)
    return K.toarray()


@pytest.mark.parametrize("axes", [None, random_rotation(0)], ids=["global", "rotated"])
def test_two_mass_chain(axes):
    # ground -k1- m1 -k2- m2 for each DOF d: lambda = (s -+ sqrt(s^2 - 4 k1 k2/(m1 m2)))/2,
    # s = (k1 + k2)/m1 + k2/m2 (eigenvalues of M^-1 K for K = [[k1+k2, -k2], [-k2, k2]]).
    k1 = np.array([1e6, 2e6, 3e6, 4e4, 5e4, 6e4])
    k2 = np.array([7e5, 1.1e6, 9e5, 2e4, 8e4, 3e4])
    m1 = np.array([10.0] * 3 + [0.4] * 3)  # isotropic point mass and rotary inertia per node
    m2 = np.array([4.0] * 3 + [0.1] * 3)
    K = chain_stiffness(k1, k2[None], axes, 2)
    lam = sla.eigh(K, np.diag(np.r_[m1, m2]), eigvals_only=True)
    s = (k1 + k2) / m1 + k2 / m2
    root = np.sqrt(s**2 - 4 * k1 * k2 / (m1 * m2))
    exact = np.sort(np.r_[(s - root) / 2, (s + root) / 2])
    assert np.allclose(lam, exact, rtol=1e-8, atol=0)


@pytest.mark.parametrize("axes", [None, random_rotation(1)], ids=["global", "rotated"])
def test_three_mass_fixed_free_chain(axes):
    # n equal masses, n equal springs, first spring to ground, last mass free:
    # lambda_j = 4 k/m sin^2((2j - 1) pi / (2 (2n + 1))), j = 1..n.
    n = 3
    k = np.array([2e6, 3e6, 5e6, 1e4, 2e4, 3e4])
    m = np.array([2.0] * 3 + [0.05] * 3)
    K = chain_stiffness(k, np.tile(k, (n - 1, 1)), axes, n)
    lam = sla.eigh(K, np.diag(np.tile(m, n)), eigvals_only=True)
    j = np.arange(1, n + 1)
    exact = np.sort((4 * (k / m)[:, None] * np.sin((2 * j - 1) * np.pi / (2 * (2 * n + 1))) ** 2).ravel())
    assert np.allclose(lam, exact, rtol=1e-8, atol=0)


def test_spring_along_its_axes_and_rotation_invariance():
    # Displacing node 2 along local axis a gives force k_a along that axis; rotating
    # the frame by Q gives K' = T K T^T with T = diag(Q, Q, Q, Q).
    axes = random_rotation(2)
    k = np.array([[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]])
    K = two_node_spring_stiffness(k, axes[None])[0]
    for a in range(6):
        u = np.zeros(12)
        u[6 + 3 * (a // 3):6 + 3 * (a // 3) + 3] = axes[a % 3]
        f = K @ u
        expected = np.zeros(12)
        expected[6 + 3 * (a // 3):9 + 3 * (a // 3)] = k[0, a] * axes[a % 3]
        expected[:6] = -expected[6:]
        assert np.allclose(f, expected, atol=1e-14)
    q = random_rotation(3)
    t = np.kron(np.eye(4), q)
    assert np.allclose(two_node_spring_stiffness(k, (axes @ q.T)[None])[0], t @ K @ t.T, atol=1e-13)
    ground = ground_spring_stiffness(k, axes[None])[0]
    assert np.allclose(ground, K[6:, 6:])
    assert np.allclose(ground_spring_stiffness(k)[0], np.diag(k[0]))
    assert np.allclose(two_node_spring_stiffness(k)[0], np.kron([[1, -1], [-1, 1]], np.diag(k[0])))


def test_bad_input_raises():
    with pytest.raises(ValueError, match="shape"):
        two_node_spring_stiffness(np.ones((2, 3)))
    with pytest.raises(ValueError, match="orthonormal"):
        ground_spring_stiffness(np.ones((1, 6)), 2 * np.eye(3)[None])


def test_damper_matrices_closed_form():
    # a dashpot c between the same DOF of two nodes: f = c (v1 - v2) on node 1, the opposite on
    # node 2, i.e. C = [[diag(c), -diag(c)], [-diag(c), diag(c)]]; to ground C = diag(c)
    c = np.array([[1.0e3, 2.0e3, 3.0e3, 10.0, 20.0, 30.0], [4.0, 5.0, 6.0, 7.0, 8.0, 9.0]])
    C2 = two_node_damper_damping(c)
    Cg = ground_damper_damping(c)
    for e in range(2):
        assert np.array_equal(C2[e], np.kron([[1, -1], [-1, 1]], np.diag(c[e])))
        assert np.array_equal(Cg[e], np.diag(c[e]))
    with pytest.raises(ValueError, match="damping must have shape"):
        two_node_damper_damping(np.ones((1, 5)))
