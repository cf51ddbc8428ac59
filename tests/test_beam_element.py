"""3-D Timoshenko beam kernels against closed-form beam theory."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from hullvib.assembly import assemble_csr, assemble_diagonal, element_dof_map
from hullvib.elements.beam import (
    HRZ_ROTARY_FACTOR,
    beam_end_forces,
    beam_geometry_problems,
    beam_local_axes,
    beam_lumped_mass,
    beam_stiffness,
)

STEEL = dict(E=2.1e11, G=8.1e10)
SECTION = dict(A=0.012, Iy=2.0e-5, Iz=3.5e-5, J=4.0e-5)
SHEAR = dict(Asy=0.009, Asz=0.008)


def random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


def random_elements(rng, ne):
    xyz = rng.normal(size=(ne, 2, 3)) * 2.0
    orientation = rng.normal(size=(ne, 3))
    return xyz, orientation


def przemieniecki_local(L, E, G, A, Iy, Iz, J, Asy=None, Asz=None):
    """Local 12x12 Timoshenko beam matrix, Przemieniecki (1968) eq. 5.116, entry by entry."""
    phi_y = 12 * E * Iz / (G * Asy * L**2) if Asy else 0.0
    phi_z = 12 * E * Iy / (G * Asz * L**2) if Asz else 0.0
    k = np.zeros((12, 12))

    def add(dofs, m):
        k[np.ix_(dofs, dofs)] += m

    add([0, 6], E * A / L * np.array([[1, -1], [-1, 1]]))
    add([3, 9], G * J / L * np.array([[1, -1], [-1, 1]]))
    c = E * Iz / ((1 + phi_y) * L**3)
    add([1, 5, 7, 11], c * np.array([
        [12, 6 * L, -12, 6 * L],
        [6 * L, (4 + phi_y) * L**2, -6 * L, (2 - phi_y) * L**2],
        [-12, -6 * L, 12, -6 * L],
        [6 * L, (2 - phi_y) * L**2, -6 * L, (4 + phi_y) * L**2]]))
    c = E * Iy / ((1 + phi_z) * L**3)
    add([2, 4, 8, 10], c * np.array([
        [12, -6 * L, -12, -6 * L],
        [-6 * L, (4 + phi_z) * L**2, 6 * L, (2 - phi_z) * L**2],
        [-12, 6 * L, 12, 6 * L],
        [-6 * L, (2 - phi_z) * L**2, 6 * L, (4 + phi_z) * L**2]]))
    return k


def rigid_body_modes(xyz, point):
    """(6, 12) nodal displacements of 3 translations and 3 rotations about `point`."""
    modes = []
    for d in range(3):
        u = np.zeros((2, 6))
        u[:, d] = 1.0
        modes.append(u.ravel())
    for d in range(3):
        theta = np.zeros(3)
        theta[d] = 1.0
        u = np.zeros((2, 6))
        u[:, :3] = np.cross(theta, xyz - point)
        u[:, 3:] = theta
        modes.append(u.ravel())
    return np.array(modes)


@pytest.mark.parametrize("shear", [{}, SHEAR])
def test_stiffness_equals_transformed_local_matrix(shear):
    # T^T K_local T with Przemieniecki's local matrix built entry by entry.
    rng = np.random.default_rng(0)
    xyz, v = random_elements(rng, 5)
    k = beam_stiffness(xyz, v, **STEEL, **SECTION, **shear)
    axes = beam_local_axes(xyz, v)
    for e in range(5):
        L = np.linalg.norm(xyz[e, 1] - xyz[e, 0])
        t = np.kron(np.eye(4), axes[e])
        ref = t.T @ przemieniecki_local(L, **STEEL, **SECTION, **shear) @ t
        assert np.allclose(k[e], ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    assert np.allclose(k, k.transpose(0, 2, 1), rtol=0, atol=1e-14 * np.abs(k).max())


def test_local_axes_convention():
    rng = np.random.default_rng(1)
    xyz, v = random_elements(rng, 20)
    axes = beam_local_axes(xyz, v)
    assert np.allclose(np.einsum("eik,ejk->eij", axes, axes), np.eye(3), atol=1e-13)
    assert np.allclose(np.linalg.det(axes), 1.0)
    axis = xyz[:, 1] - xyz[:, 0]
    assert np.allclose(axes[:, 0], axis / np.linalg.norm(axis, axis=1, keepdims=True))
    # e_z lies in the plane of e_x and v, on the side of v; e_y normal to v
    assert np.all(np.einsum("ei,ei->e", axes[:, 2], v) > 0)
    assert np.allclose(np.einsum("ei,ei->e", axes[:, 1], v), 0.0, atol=1e-12)
    ex, ez = beam_local_axes(np.array([[[0, 0, 0], [3.0, 0, 0]]]), [0.5, 0.0, 2.0])[0][[0, 2]]
    assert np.allclose(ex, [1, 0, 0]) and np.allclose(ez, [0, 0, 1])


def test_geometry_problems():
    xyz = np.array([[[0, 0, 0], [1, 0, 0]],
                    [[5, 5, 5], [5, 5, 5]],
                    [[0, 0, 0], [0, 2, 0]],
                    [[1, 1, 1], [2, 2, 2]],
                    [[0, 0, 0], [0, 0, 1]]], float)
    v = np.array([[0, 0, 1], [0, 0, 1], [0, -3, 0], [1, 1, 1 + 1e-9], [0, 0, 0]], float)
    zero_length, parallel = beam_geometry_problems(xyz, v)
    assert zero_length.tolist() == [False, True, False, False, False]
    assert parallel.tolist() == [False, False, True, True, True]


@pytest.mark.parametrize("shear", [{}, SHEAR])
def test_rigid_body_motion_gives_no_force(shear):
    rng = np.random.default_rng(2)
    xyz, v = random_elements(rng, 10)
    k = beam_stiffness(xyz, v, **STEEL, **SECTION, **shear)
    for e in range(10):
        modes = rigid_body_modes(xyz[e], point=rng.normal(size=3) * 3.0)
        forces = modes @ k[e].T
        scale = np.abs(k[e]).max() * np.abs(modes).max(axis=1, keepdims=True)
        assert np.all(np.abs(forces) <= 1e-9 * scale)
        ends = beam_end_forces(xyz[e:e + 1].repeat(6, 0), v[e:e + 1].repeat(6, 0), **STEEL, **SECTION,
                               Asy=shear.get("Asy"), Asz=shear.get("Asz"), u_e=modes)
        assert np.all(np.abs(ends) <= 1e-9 * scale)


@pytest.mark.parametrize("shear", [{}, SHEAR])
def test_free_element_has_six_zero_eigenvalues(shear):
    rng = np.random.default_rng(3)
    xyz, v = random_elements(rng, 4)
    for k in beam_stiffness(xyz, v, **STEEL, **SECTION, **shear):
        lam = np.linalg.eigvalsh(k)
        small = np.abs(lam) <= 1e-10 * lam.max()
        assert small.sum() == 6
        assert np.sort(np.abs(lam))[6] > 1e-6 * lam.max()


def cantilever_tip(xyz, v, load, **props):
    """Tip displacement/rotation (6,) of one element clamped at node 1, tip load (6,) at node 2."""
    k = beam_stiffness(xyz[None], v[None], **props)[0]
    return np.linalg.solve(k[6:, 6:], load)


SKEW_XYZ = np.array([[0.3, -1.2, 0.7], [2.1, 0.4, 2.6]])
SKEW_V = np.array([0.4, -2.0, 1.3])


@pytest.mark.parametrize("xyz, v", [(np.array([[0.0, 0, 0], [2.5, 0, 0]]), np.array([0.0, 0, 1])),
                                    (SKEW_XYZ, SKEW_V)], ids=["along-x", "skew"])
@pytest.mark.parametrize("shear", [{}, SHEAR], ids=["euler-bernoulli", "timoshenko"])
def test_one_element_cantilever_closed_forms(xyz, v, shear):
    # Euler-Bernoulli cantilever, end load: w = P L^3/(3EI), theta = P L^2/(2EI); twist T L/(GJ);
    # extension P L/(EA).  Timoshenko adds the shear deflection P L/(G As) (the section
    # rotation is unchanged); the shear-deformable element reproduces both exactly.
    E, G = STEEL["E"], STEEL["G"]
    A, Iy, Iz, J = SECTION["A"], SECTION["Iy"], SECTION["Iz"], SECTION["J"]
    ex, ey, ez = beam_local_axes(xyz[None], v[None])[0]
    L = np.linalg.norm(xyz[1] - xyz[0])
    inv_asy = 1 / shear["Asy"] if shear else 0.0
    inv_asz = 1 / shear["Asz"] if shear else 0.0
    P, T = 3.0e4, 1.7e4
    cases = [
        # load (force, moment) -> expected (displacement, rotation)
        ((P * ez, 0 * ez), (P * L**3 / (3 * E * Iy) + P * L * inv_asz / G) * ez, -P * L**2 / (2 * E * Iy) * ey),
        ((P * ey, 0 * ey), (P * L**3 / (3 * E * Iz) + P * L * inv_asy / G) * ey, P * L**2 / (2 * E * Iz) * ez),
        ((0 * ex, T * ex), 0 * ex, T * L / (G * J) * ex),
        ((P * ex, 0 * ex), P * L / (E * A) * ex, 0 * ex),
    ]
    for (force, moment), disp, rot in cases:
        tip = cantilever_tip(xyz, v, np.r_[force, moment], **STEEL, **SECTION, **shear)
        expected = np.r_[disp, rot]
        assert np.allclose(tip, expected, rtol=0, atol=1e-9 * np.abs(expected).max())


def test_end_forces_of_cantilever():
    # Tip load P e_z on a cantilever: shear Vz = P along the member, bending moment
    # My(x) = -P (L - x) (moment of P e_z about the section), zero at the tip.
    xyz, v = SKEW_XYZ, SKEW_V
    ex, ey, ez = beam_local_axes(xyz[None], v[None])[0]
    L = np.linalg.norm(xyz[1] - xyz[0])
    P = 2.0e3
    tip = cantilever_tip(xyz, v, np.r_[P * ez, 0, 0, 0], **STEEL, **SECTION, **SHEAR)
    ends = beam_end_forces(xyz[None], v[None], **STEEL, **SECTION, **SHEAR, u_e=np.r_[np.zeros(6), tip][None])[0]
    expected = np.array([0, 0, P, 0, -P * L, 0, 0, 0, P, 0, 0, 0])
    assert np.allclose(ends, expected, rtol=0, atol=1e-9 * P * L)
    # uniform extension d: N = E A d / L (> 0 in tension) at both ends
    d = 1e-4
    u = np.r_[np.zeros(6), d * ex, np.zeros(3)]
    ends = beam_end_forces(xyz[None], v[None], **STEEL, **SECTION, **SHEAR, u_e=u[None])[0]
    N = STEEL["E"] * SECTION["A"] * d / L
    assert np.allclose(ends, [N, 0, 0, 0, 0, 0, N, 0, 0, 0, 0, 0], rtol=0, atol=1e-9 * N)


def test_shear_area_none_zero_inf_is_euler_bernoulli():
    rng = np.random.default_rng(4)
    xyz, v = random_elements(rng, 3)
    ref = beam_stiffness(xyz, v, **STEEL, **SECTION)
    for As in (0.0, np.inf, np.array([0.0, np.inf, 0.0])):
        assert np.array_equal(beam_stiffness(xyz, v, **STEEL, **SECTION, Asy=As, Asz=As), ref)


def test_matrices_invariant_under_rotation():
    # K(Q x, Q v) = T K(x, v) T^T with T = diag(Q, Q, Q, Q).
    rng = np.random.default_rng(5)
    xyz, v = random_elements(rng, 6)
    q = random_rotation(rng)
    t = np.kron(np.eye(4), q)
    k = beam_stiffness(xyz, v, **STEEL, **SECTION, **SHEAR)
    k_rot = beam_stiffness(xyz @ q.T, v @ q.T, **STEEL, **SECTION, **SHEAR)
    assert np.allclose(k_rot, t @ k @ t.T, rtol=0, atol=1e-12 * np.abs(k).max())
    # lumped mass: translational part exactly invariant, rotary trace per node invariant
    m = beam_lumped_mass(xyz, v, 7850.0, SECTION["A"], SECTION["Iy"], SECTION["Iz"]).reshape(-1, 4, 3)
    m_rot = beam_lumped_mass(xyz @ q.T, v @ q.T, 7850.0, SECTION["A"], SECTION["Iy"], SECTION["Iz"]).reshape(-1, 4, 3)
    assert np.allclose(m_rot[:, 0::2], m[:, 0::2], rtol=1e-13)
    assert np.allclose(m_rot[:, 1::2].sum(-1), m[:, 1::2].sum(-1), rtol=1e-13)
    # rotations that permute global axes leave the whole diagonal consistent
    perm = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], float)
    m_perm = beam_lumped_mass(xyz @ perm.T, v @ perm.T, 7850.0, SECTION["A"], SECTION["Iy"], SECTION["Iz"])
    assert np.allclose(m_perm.reshape(-1, 4, 3), m @ perm.T, rtol=1e-13)


def test_lumped_mass_values_for_axis_aligned_beam():
    # rho A L / 2 per node; rotary: torsion rho (Iy+Iz) L/2, bending rho A L^3/78 + rho I L/2 (HRZ).
    rho, A, Iy, Iz, L = 7850.0, SECTION["A"], SECTION["Iy"], SECTION["Iz"], 1.6
    xyz = np.array([[[0, 0, 0], [0, L, 0]]])
    m = beam_lumped_mass(xyz, [1.0, 0, 0], rho, A, Iy, Iz)[0]
    # local axes: e_x = +Y, e_z = +X, e_y = -Z
    assert HRZ_ROTARY_FACTOR == pytest.approx(1 / 78)
    node = [rho * A * L / 2] * 3 + [rho * A * L**3 / 78 + rho * Iz * L / 2,
                                    rho * (Iy + Iz) * L / 2,
                                    rho * A * L**3 / 78 + rho * Iy * L / 2]
    assert np.allclose(m, node * 2, rtol=1e-14)
    # skew member: rotary diagonal = diag(R^T diag(m_x, m_y, m_z) R), R rows = local axes
    axes = beam_local_axes(SKEW_XYZ[None], SKEW_V[None])[0]
    Ls = np.linalg.norm(SKEW_XYZ[1] - SKEW_XYZ[0])
    local = np.diag([rho * (Iy + Iz) * Ls / 2, rho * A * Ls**3 / 78 + rho * Iy * Ls / 2,
                     rho * A * Ls**3 / 78 + rho * Iz * Ls / 2])
    m = beam_lumped_mass(SKEW_XYZ[None], SKEW_V[None], rho, A, Iy, Iz)[0]
    assert np.allclose(m[3:6], np.diag(axes.T @ local @ axes), rtol=1e-13)
    assert np.allclose(m[[0, 1, 2, 6, 7, 8]], rho * A * Ls / 2, rtol=1e-14)


def assembled_beam(n, length, direction, orientation, E, G, rho, A, Iy, Iz, J):
    s = np.linspace(0.0, length, n + 1)
    nodes = s[:, None] * np.asarray(direction, float)
    conn = np.c_[np.arange(n), np.arange(1, n + 1)]
    xyz = nodes[conn]
    dofs = element_dof_map(conn)
    ndof = 6 * (n + 1)
    k = assemble_csr(dofs, beam_stiffness(xyz, orientation, E, G, A, Iy, Iz, J), ndof)
    m = assemble_diagonal(dofs, beam_lumped_mass(xyz, orientation, rho, A, Iy, Iz), ndof)
    return k, m


BAR = dict(E=2.1e11, G=8.1e10, rho=7850.0)
B, H = 0.1, 0.05  # rectangular bar, b along local y, h along local z
RECT = dict(A=B * H, Iy=B * H**3 / 12, Iz=H * B**3 / 12, J=2.86e-6)


def test_cantilever_bending_frequencies():
    # Euler-Bernoulli cantilever: omega_n = (beta_n L)^2 sqrt(E I / (rho A L^4)),
    # beta_n L = 1.87510, 4.69409, 7.85476 (e.g. Blevins, Formulas for Natural Frequency, Table 8-1).
    L = 10.0
    k, m = assembled_beam(20, L, [1, 0, 0], [0, 0, 1], **BAR, **RECT)
    free = np.arange(6, k.shape[0])
    k = k[free][:, free]
    m = m[free]
    lam, modes = sla.eigsh(k.tocsc(), 12, sp.diags(m).tocsc(), sigma=-1.0)
    omega = np.sqrt(lam)
    in_xz = np.abs(modes[2::6]).sum(0) > np.abs(modes[1::6]).sum(0)  # uz-dominated
    beta_l = np.array([1.87510, 4.69409, 7.85476])
    for plane, inertia in ((in_xz, RECT["Iy"]), (~in_xz, RECT["Iz"])):
        exact = beta_l**2 * np.sqrt(BAR["E"] * inertia / (BAR["rho"] * RECT["A"] * L**4))
        assert np.all(np.abs(omega[plane][:3] / exact - 1) < 0.01)


def test_free_free_beam_frequencies():
    # Free-free Euler-Bernoulli beam: 6 rigid-body modes, then beta_1 L = 4.73004 in the
    # softer (x-z, Iy) plane (Blevins, Table 8-1).  Torsion/axial are far higher.
    L = 10.0
    k, m = assembled_beam(20, L, [0, 0, 1], [1, 0, 0], **BAR, **RECT)
    lam = sla.eigsh(k.tocsc(), 8, sp.diags(m).tocsc(), sigma=-0.5, return_eigenvectors=False)
    freq = np.sqrt(np.abs(np.sort(lam))) / (2 * np.pi)
    assert np.all(freq[:6] < 1e-3)
    exact = 4.73004**2 * np.sqrt(BAR["E"] * RECT["Iy"] / (BAR["rho"] * RECT["A"] * L**4)) / (2 * np.pi)
    assert abs(freq[6] / exact - 1) < 0.01


def test_scalar_and_array_properties_broadcast():
    rng = np.random.default_rng(6)
    xyz, v = random_elements(rng, 4)
    k_scalar = beam_stiffness(xyz, v, **STEEL, **SECTION, **SHEAR)
    arrays = {key: np.full(4, val) for key, val in {**STEEL, **SECTION, **SHEAR}.items()}
    assert np.allclose(beam_stiffness(xyz, v, **arrays), k_scalar, rtol=1e-15)
    k_one = beam_stiffness(xyz, v[0], **STEEL, **SECTION)
    assert np.allclose(k_one, beam_stiffness(xyz, np.broadcast_to(v[0], (4, 3)), **STEEL, **SECTION))
