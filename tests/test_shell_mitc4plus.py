"""The quad's ``formulation = "mitc4+"``: the MITC4+ shell element (Ko, Lee & Bathe, Comput. Struct. 182,
2017, 404-418) with the 2D-MITC4 in-plane field (C&S 192, 2017, 34-49) and nodal directors, against
closed forms, rigid-body motion and published references.

Problems and meshes are defined once in bench/shell_benchmarks.py (which writes the tables of
docs/elements.md).
"""

import importlib.util
import os

import meshio
import numpy as np
import pytest

from hullvib.assembly import assemble_csr, element_dof_map
from hullvib.case import load_case
from hullvib.elements.mitc4 import shell_mitc4_resultants, shell_mitc4_stiffness, shell_nodal_directors
from hullvib.errors import InputError
from hullvib.prepare import prepare
from conftest import SHELL_ROTATION, quad_rigid_modes

_PATH = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "bench", "shell_benchmarks.py")
_spec = importlib.util.spec_from_file_location("shell_benchmarks", _PATH)
sb = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(sb)

E, NU, T = 2.0e11, 0.3, 0.05
ROTATION = SHELL_ROTATION
QUAD = np.array([[0.0, 0.0], [2.0, 0.1], [2.2, 1.7], [-0.1, 1.5]])


def warped(quad2d, warp):
    """A quad with the heights warp * (1, -1, 1, -1) above its (x, y) plane, rotated and moved."""
    X = np.c_[quad2d, warp * np.array([1.0, -1.0, 1.0, -1.0])]
    return X @ ROTATION.T + np.array([0.3, -1.2, 2.0])


def reduced_shear_plane_stress_rectangle(x, t, E, nu):
    """(8, 8) bilinear plane-stress rectangle with the normal strains at 2x2 Gauss points and the shear
    strain at the centre only (DOFs (u, v) per node), written here from the textbook Q4."""
    D = E / (1 - nu * nu) * np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]])
    xi_n, eta_n = np.array([-1, 1, 1, -1]), np.array([-1, -1, 1, 1])
    g = 1 / np.sqrt(3)

    def B_at(xi, eta):
        dN = np.array([xi_n * (1 + eta_n * eta), eta_n * (1 + xi_n * xi)]) / 4
        J = dN @ x
        dxy = np.linalg.solve(J, dN)
        B = np.zeros((3, 8))
        B[0, 0::2], B[1, 1::2] = dxy[0], dxy[1]
        B[2, 0::2], B[2, 1::2] = dxy[1], dxy[0]
        return B, np.linalg.det(J)

    Bc, _ = B_at(0.0, 0.0)
    K = np.zeros((8, 8))
    for xi, eta in ((-g, -g), (g, -g), (g, g), (-g, g)):
        B, det = B_at(xi, eta)
        B[2] = Bc[2]
        K += B.T @ D @ B * det * t
    return K


def test_flat_mitc4_plus_membrane_on_a_rectangle_ties_the_shear_at_the_centre():
    # The 2D-MITC4 in-plane field (Ko, Lee & Bathe, C&S 192, 2017) on a rectangle: e_rr and e_ss are
    # the displacement-based ones, e_rs its value at the centre, so the in-plane block is the bilinear
    # quad with the shear strain taken at the centre (written above); the drilling penalty (G t^3, the
    # bending scale) adds (t/L)^2 ~ 1e-7 of it.
    t = 1e-3
    rect = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.2], [0.0, 1.2]])
    K = shell_mitc4_stiffness(np.c_[rect, np.zeros(4)][None], t, E, NU, formulation="mitc4+")[0]
    uv = np.array([6 * a + j for a in range(4) for j in (0, 1)])
    ref = reduced_shear_plane_stress_rectangle(rect, t, E, NU)
    assert np.abs(K[np.ix_(uv, uv)] - ref).max() < 1e-5 * np.abs(ref).max()


def _strip(nx, L, h):
    """Nodes (2 (nx + 1), 3) and quads of a one-element-deep rectangular strip in the x-y plane."""
    x = np.linspace(0.0, L, nx + 1)
    pts = np.r_[np.c_[x, np.zeros(nx + 1), np.zeros(nx + 1)], np.c_[x, np.full(nx + 1, h), np.zeros(nx + 1)]]
    quads = np.array([[i, i + 1, nx + 2 + i, nx + 1 + i] for i in range(nx)])
    return pts, quads


def test_in_plane_bending_of_a_one_element_deep_cantilever_is_exact():
    # Pure in-plane bending, nu = 0, one element over the depth: the exact field u = -k x y, v = k x^2/2
    # gives nodal values with zero centre shear and the exact linear e_xx, so an element without
    # parasitic shear reproduces the beam-theory tip deflection M L^2 / (2 E I) (Euler-Bernoulli, exact
    # for pure bending) at the nodes. The couple M is applied as the consistent nodal forces +-M/h of
    # the linear end traction. The drilling penalty (G t^3 over each element, the bending scale) adds
    # an energy of relative order (t/h)^2 = 2.5e-5: the tolerance. The displacement-based bilinear quad
    # gives a fraction of the deflection.
    L, h, t, E0 = 10.0, 1.0, 0.005, 1.0e7
    pts, quads = _strip(5, L, h)
    K = assemble_csr(element_dof_map(quads), shell_mitc4_stiffness(pts[quads], t, E0, 0.0, formulation="mitc4+",
                                                                   directors=shell_nodal_directors(pts, quads)),
                     6 * len(pts))
    fixed = np.zeros((len(pts), 6), bool)
    fixed[np.isclose(pts[:, 0], 0.0)] = True
    fixed[:, 2:5] = True                       # out-of-plane DOFs play no part
    M = 1.0
    f = np.zeros((len(pts), 6))
    f[np.isclose(pts[:, 0], L) & np.isclose(pts[:, 1], h), 0] = M / h
    f[np.isclose(pts[:, 0], L) & np.isclose(pts[:, 1], 0.0), 0] = -M / h
    U = sb.solve(K, fixed, f)
    v_tip = U[np.isclose(pts[:, 0], L), 1]
    exact = M * L ** 2 / (2.0 * E0 * t * h ** 3 / 12.0)
    assert np.allclose(v_tip, -exact, rtol=1e-4)


def test_flat_mitc4_plus_plate_is_the_mitc4_plate():
    # With straight directors on a flat element the continuum-mechanics-based shell reduces to the
    # Reissner-Mindlin plate with the MITC4 shear of Dvorkin & Bathe (1984), the plate part of the
    # "mitc4" element (its patch and closed-form tests are in test_shell_patch): the (w, rx, ry) blocks
    # agree to round-off (a cross-check of the two implementations), and they are uncoupled from the
    # in-plane DOFs.
    xyz = warped(QUAD, 0.0)[None]
    K0 = shell_mitc4_stiffness(xyz, T, E, NU)[0]
    K1 = shell_mitc4_stiffness(xyz, T, E, NU, formulation="mitc4+")[0]
    n = ROTATION[:, 2]
    P = np.zeros((12, 24))                      # w = u.n, rotations about the in-plane axes
    e1, e2 = ROTATION[:, 0], ROTATION[:, 1]
    for a in range(4):
        P[3 * a, 6 * a:6 * a + 3] = n
        P[3 * a + 1, 6 * a + 3:6 * a + 6] = e1
        P[3 * a + 2, 6 * a + 3:6 * a + 6] = e2
    k0, k1 = P @ K0 @ P.T, P @ K1 @ P.T
    assert np.abs(k1 - k0).max() < 1e-10 * np.abs(k0).max()


def test_warped_mitc4_plus_tends_to_the_flat_element():
    # As the warp h -> 0 the element on the warped mid-surface must tend to the flat one (which passes
    # the patch tests), the difference linear in h.
    K_flat = shell_mitc4_stiffness(warped(QUAD, 0.0)[None], T, E, NU, formulation="mitc4+")[0]
    scale = np.abs(K_flat).max()
    d = [np.abs(shell_mitc4_stiffness(warped(QUAD, h)[None], T, E, NU, formulation="mitc4+")[0] - K_flat).max()
         / scale for h in (1e-6, 1e-5)]
    assert d[1] < 1e-3
    assert 5.0 < d[1] / d[0] < 20.0


@pytest.mark.parametrize("formulation", ["mitc4", "mitc4+"])
@pytest.mark.parametrize("warp", [0.05, 0.3])
def test_single_warped_element_has_six_zero_energy_modes(formulation, warp):
    # Zero energy mode test (Ko, Lee & Bathe 2017, section 4): an unsupported warped element has exactly
    # six zero eigenvalues, spanned by the six rigid-body modes (which carry no energy), with and
    # without a mid-surface offset.
    X = warped(QUAD, warp)
    for offset in (0.0, 0.02):
        K = shell_mitc4_stiffness(X[None], T, E, NU, offset=[offset], formulation=formulation)[0]
        assert np.abs(K - K.T).max() <= 1e-13 * np.abs(K).max()
        ev = np.linalg.eigvalsh(K)
        assert np.sum(ev < 1e-9 * ev[-1]) == 6
        assert ev[6] > 1e-7 * ev[-1]
        R = quad_rigid_modes(X)
        assert np.abs(R @ K @ R.T).max() <= 1e-12 * np.abs(K).max()


def test_warped_mitc4_plus_differs_from_the_rigid_link_facet():
    # The option selects another element: a single twisted quad's stiffness changes by more than round-off.
    X = warped(QUAD, 0.3)
    K0 = shell_mitc4_stiffness(X[None], T, E, NU)[0]
    K1 = shell_mitc4_stiffness(X[None], T, E, NU, formulation="mitc4+")[0]
    assert np.abs(K1 - K0).max() > 1e-3 * np.abs(K0).max()


def test_resultants_of_a_rigid_motion_vanish():
    X = warped(QUAD, 0.3)
    u = np.array([0.1, -0.2, 0.3, 0.01, -0.02, 0.03]) @ quad_rigid_modes(X)
    r = shell_mitc4_resultants(X[None], T, E, NU, u[None], formulation="mitc4+")
    assert np.abs(r["N"]).max() < 1e-6 * E * T * 0.03
    assert np.abs(r["M"]).max() < 1e-6 * E * T ** 3 * 0.03


@pytest.mark.parametrize("kind", ["quad", "mitc4+"])
def test_pinched_cylinder_8x8_and_16x16(kind):
    # Pinched cylinder with rigid diaphragms, radial deflection under the load against 1.8248e-5
    # (Belytschko et al., CMAME 51, 1985; MacNeal & Harder, FEAD 1, 1985). The regular octant mesh
    # consists of flat rectangles, on which the MITC4+ membrane is the displacement-based one (Ko, Lee
    # & Bathe 2017, sections 3.2 and 5.2): both elements converge from below at the h^2 rate of the
    # bilinear element, error 26 % at 8x8 and 7 % at 16x16 (ratio of the errors 3.6; h^2 gives 4).
    w8 = sb.pinched_cylinder(8, kind=kind) / sb.PINCHED_REF
    w16 = sb.pinched_cylinder(16, kind=kind) / sb.PINCHED_REF
    assert 0.70 < w8 < w16 < 1.0
    assert 3.0 < (1.0 - w8) / (1.0 - w16) < 4.5


def test_twisted_beam_with_warped_mitc4_plus_elements():
    # MacNeal & Harder (1985) twisted beam, 12x2 mesh, every element warped: tip deflection 5.424e-3
    # (out-of-plane load) within 2 %; in-plane 1.754e-3, where the tip bends the strip in its own
    # plane: the 2D-MITC4 in-plane field has no parasitic shear there, so 12x2 is within 2.5 % and near
    # the published MITC4+ values of Ko, Lee, Lee & Bathe, C&S 193 (2017), Table 13: 0.9832 at N = 2
    # (12x2) and 0.9936 at N = 4 (24x4). The bilinear membrane gave 0.918 at 12x2.
    assert abs(sb.twisted_beam(12, 2, 2, "mitc4+") / sb.TWISTED_REF[2] - 1.0) < 0.02
    coarse = sb.twisted_beam(12, 2, 1, "mitc4+") / sb.TWISTED_REF[1]
    fine = sb.twisted_beam(24, 4, 1, "mitc4+") / sb.TWISTED_REF[1]
    assert abs(coarse - 1.0) < 0.025
    assert abs(coarse - 0.9832) < 0.005 and abs(fine - 0.9936) < 0.005
    assert abs(fine - 1.0) < abs(coarse - 1.0)


def test_free_hyperboloid_does_not_lock_with_mitc4_plus():
    # Locking test (Chapelle & Bathe, The Finite Element Analysis of Shells, 2011, ch. 7): on the free
    # (bending-dominated) hyperboloid of Ko, Lee & Bathe 2017 the strain energy of a fixed coarse mesh
    # relative to a fine one must not depend on the thickness. With mitc4+ E(8x8)/E(32x32) is the same
    # for t/L = 1/1000 and 1/10000 (measured 1.033 both); the flat "mitc4" facets lock (0.13 and 0.005).
    ratios = [sb.hyperboloid(8, t, False, kind="mitc4+") / sb.hyperboloid(32, t, False, kind="mitc4+")
              for t in (1e-3, 1e-4)]
    assert abs(ratios[1] / ratios[0] - 1.0) < 0.01
    assert abs(ratios[0] - 1.0) < 0.1
    facet = [sb.hyperboloid(8, t, False) / sb.hyperboloid(32, t, False) for t in (1e-3, 1e-4)]
    assert facet[1] < 0.1 * facet[0]


def test_graded_distorted_clamped_plate_16_with_mitc4_plus():
    # Clamped plate on the distorted mesh of the MITC papers (edges divided 1 : 2 : ... : N), centre
    # deflection against the Kirchhoff value 0.00126532 q a^4 / D (Timoshenko & Woinowsky-Krieger,
    # table 35): within 2 % of the reference at 16x16, and the same with either formulation (a flat
    # plate's bending problem is the MITC4 plate in both).
    plus = sb.clamped_plate(16, 1e-3, kind="mitc4+", distorted=True)
    assert abs(plus - 1.0) < 0.02
    assert abs(plus - sb.clamped_plate(16, 1e-3, distorted=True)) < 1e-8


def _case(tmp_path, formulation):
    """A 2x2 patch of warped quads (a twisted square) through the case path."""
    x, y = np.meshgrid(np.linspace(0, 1, 3), np.linspace(0, 1, 3), indexing="ij")
    pts = np.c_[x.ravel(), y.ravel(), (0.2 * (x - 0.5) * (y - 0.5)).ravel()]
    idx = np.arange(9).reshape(3, 3)
    quads = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()])
    meshio.Mesh(pts, [("quad", quads)], cell_sets={"plate": [np.arange(4)]},
                point_sets={"edge": idx[0]}).write(tmp_path / "m.inp")
    line = "" if formulation is None else f'formulation = "{formulation}"\n'
    (tmp_path / "c.toml").write_text(f"""[mesh]
file = "m.inp"
[materials.steel]
E = {E}
nu = {NU}
rho = 7850.0
[[shells]]
set = "plate"
material = "steel"
thickness = {T}
{line}[[supports]]
nodes = "edge"
fix = ["ux", "uy", "uz", "rx", "ry", "rz"]
[analysis]
type = "static"
""")
    return pts, quads, tmp_path / "c.toml"


@pytest.mark.parametrize("formulation", [None, "mitc4", "mitc4+"])
def test_case_key_selects_the_formulation(tmp_path, formulation):
    pts, quads, path = _case(tmp_path, formulation)
    K = prepare(load_case(str(path))).K
    directors = shell_nodal_directors(pts, quads) if formulation == "mitc4+" else None
    ref = assemble_csr(element_dof_map(quads), shell_mitc4_stiffness(pts[quads], T, E, NU, formulation=formulation
                                                                     or "mitc4", directors=directors), 6 * len(pts))
    assert abs(K - ref).max() <= 1e-9 * abs(ref).max()
    if formulation == "mitc4+":      # the patch's quads are warped: the key made a difference
        other = assemble_csr(element_dof_map(quads), shell_mitc4_stiffness(pts[quads], T, E, NU), 6 * len(pts))
        assert abs(K - other).max() > 1e-6 * abs(ref).max()


def test_case_key_rejects_an_unknown_formulation(tmp_path):
    _, _, path = _case(tmp_path, "mitc9")
    with pytest.raises(InputError, match="formulation"):
        load_case(str(path))


def _covariant_strains(X, u, r, s):
    """Displacement-based covariant membrane strains of the bilinear mid-surface (Ko, Lee & Bathe
    2017, eq. 7b), written here: e_ij = (x_,i . u_,j + x_,j . u_,i) / 2."""
    xi, eta = np.array([-1.0, 1.0, 1.0, -1.0]), np.array([-1.0, -1.0, 1.0, 1.0])
    dr, ds = 0.25 * xi * (1 + eta * s), 0.25 * eta * (1 + xi * r)
    gr, gs, ur, us = dr @ X, ds @ X, dr @ u, ds @ u
    return np.array([gr @ ur, gs @ us, 0.5 * (gr @ us + gs @ ur)])


def test_mitc4_plus_assumed_strains_reproduce_the_modes_they_must():
    # (i) On a flat rectangle the 2D-MITC4 in-plane field (Ko, Lee & Bathe, C&S 192, 2017) keeps the
    # displacement-based e_rr and e_ss and ties e_rs at the centre, for any displacement; Ko, Lee &
    # Bathe, C&S 182 (2017): (ii) on a distorted flat and on a warped element it equals the
    # displacement-based one for every linear field of constant in-plane strain plus a rigid rotation
    # (the membrane patch test condition), and (iii) it differs from it for the warped twist mode that
    # causes membrane locking (u_d along the normal, eq. 20).
    from hullvib.elements.mitc4 import mitc4_plus_membrane_strains

    rng = np.random.default_rng(7)
    xi, eta = np.array([-1.0, 1.0, 1.0, -1.0]), np.array([-1.0, -1.0, 1.0, 1.0])
    flat = np.c_[QUAD - QUAD.mean(0), np.zeros(4)]
    warped_x = flat + np.c_[np.zeros((4, 2)), 0.3 * xi * eta]
    rect = np.array([[-1.0, -0.6, 0.0], [1.0, -0.6, 0.0], [1.0, 0.6, 0.0], [-1.0, 0.6, 0.0]])
    for _ in range(5):
        r, s = rng.uniform(-1, 1, 2)
        u = rng.normal(size=(4, 3))
        want = _covariant_strains(rect, u, r, s)
        want[2] = _covariant_strains(rect, u, 0.0, 0.0)[2]
        assert np.allclose(mitc4_plus_membrane_strains(rect, u, r, s), want, rtol=0, atol=1e-12)
        A = np.zeros((3, 3))
        A[:2, :2] = rng.normal(size=(2, 2))              # constant in-plane strain ...
        w = rng.normal(size=3)
        A += np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])   # ... and a rigid rotation
        for X in (flat, warped_x):
            u_lin = X @ A.T + rng.normal(size=3)
            assert np.allclose(mitc4_plus_membrane_strains(X, u_lin, r, s), _covariant_strains(X, u_lin, r, s),
                               rtol=0, atol=1e-12)
    twist = np.outer(xi * eta, [0.0, 0.0, 1.0])
    d = mitc4_plus_membrane_strains(warped_x, twist, 0.5, 0.5) - _covariant_strains(warped_x, twist, 0.5, 0.5)
    assert np.abs(d).max() > 1e-2


def test_nodal_directors_are_the_sphere_normal_at_interior_nodes_of_a_distorted_mesh():
    # Max (J. Graphics Tools 4, 1999): with the corner vectors (e1 x e2) / (|e1|^2 |e2|^2) the discrete
    # normal at a vertex whose neighbours lie on a sphere through it is the sphere's normal, whatever
    # the element sizes (inversion about the vertex maps the sphere to a plane). Graded quads on a
    # sphere of radius 3: the interior nodes' directors are X / |X - c| to round-off; the plain mean of
    # the quads' unit normals is not.
    n = 6
    f = np.cumsum(np.r_[0.0, np.arange(1, n + 1)]) / np.sum(np.arange(1, n + 1))
    lon, lat = np.meshgrid(0.2 + 0.9 * f, 0.1 + 0.8 * f[::-1] ** 1.3, indexing="ij")
    R, c = 3.0, np.array([0.5, -1.0, 2.0])
    pts = c + R * np.c_[(np.cos(lat) * np.cos(lon)).ravel(), (np.cos(lat) * np.sin(lon)).ravel(), np.sin(lat).ravel()]
    idx, quads = sb.grid(n, n)
    V = shell_nodal_directors(pts, quads)
    interior = np.zeros(len(pts), bool)
    interior[idx[1:-1, 1:-1].ravel()] = True
    exact = (pts - c) / R
    e, a = np.nonzero(interior[quads])
    err = np.abs(np.abs(np.sum(V[e, a] * exact[quads[e, a]], axis=1)) - 1.0).max()
    assert err < 1e-12
    from hullvib.elements.flat_shell import shell_local_frame

    unit = shell_local_frame(pts[quads])[:, 2, :]
    mean = np.zeros_like(pts)
    np.add.at(mean, quads.ravel(), np.repeat(unit, 4, axis=0) * np.sign(unit @ unit[0])[:, None].repeat(4, 0))
    mean /= np.linalg.norm(mean, axis=1, keepdims=True)
    assert np.abs(np.abs(np.sum(mean[interior] * exact[interior], axis=1)) - 1.0).max() > 1e-6


def test_nodal_directors_at_free_edges_converge_at_second_order():
    # Where the quads do not close around a node (free edges, symmetry planes, creases) the director is
    # the normal of a quadric height function fitted to two rings of quads: exact for a quadric
    # surface patch seen from the node's tangent plane up to the O(h^2) of the frame's first estimate,
    # so the largest angle against the exact normal falls like h^2 or faster on halving h. A quarter
    # cylinder x along the axis (closed form: the radial direction); the plain one-sided normal at
    # such a node is off by half an element's angle (first order: 5.6 and 2.8 degrees on 8 and 16).
    def worst(n):
        idx, quads = sb.grid(n, n)
        u, v = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1), indexing="ij")
        th = 0.5 * np.pi * v
        pts = np.c_[2.0 * u.ravel(), np.sin(th).ravel(), np.cos(th).ravel()]
        V = shell_nodal_directors(pts, quads)
        exact = np.c_[np.zeros(len(pts)), pts[:, 1], pts[:, 2]][quads]
        return np.degrees(np.arccos(np.clip(np.abs(np.sum(V * exact, axis=2)), 0.0, 1.0))).max()

    w8, w16 = worst(8), worst(16)
    assert w16 < 0.1 and w8 / w16 > 3.5


# ------------------------------------------------------------------ crease angle (case key mesh.crease_angle)
def _folded_plate(kink_deg: float):
    """Two flat 2x1-quad plates meeting along x = 0 (the line of nodes 2, 7) at ``kink_deg``:
    z = 0 for x <= 0, the x > 0 half turned about the y axis."""
    a = np.radians(kink_deg)
    xs = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
    pts = []
    for y in (0.0, 1.0):
        for x in xs:
            pts.append([x * np.cos(a), y, x * np.sin(a)] if x > 0 else [x, y, 0.0])
    conn = np.array([[i, i + 1, i + 6, i + 5] for i in range(4)])
    right_normal = np.array([-np.sin(a), 0.0, np.cos(a)])
    return np.array(pts), conn, right_normal


def test_crease_angle_decides_whether_a_fold_shares_its_directors():
    # a 35-degree fold: below a 40-degree crease angle the quads on both sides share one director at
    # the fold's nodes; above a 30-degree one each side keeps its own plane's normal (exactly: the
    # quadric fit of a flat side is the plane)
    X, conn, right = _folded_plate(35.0)
    kept = shell_nodal_directors(X, conn, crease_angle=30.0)
    shared = shell_nodal_directors(X, conn, crease_angle=40.0)
    # element 1 (left of the fold) has the fold's nodes 2 and 7 as corners 1 and 2; element 2 as 0 and 3
    for left_corner, right_corner in ((1, 0), (2, 3)):
        np.testing.assert_allclose(kept[1, left_corner], [0.0, 0.0, 1.0], atol=1e-12)
        np.testing.assert_allclose(kept[2, right_corner], right, atol=1e-12)
        d_left, d_right = shared[1, left_corner], shared[2, right_corner]
        np.testing.assert_allclose(d_left, d_right, atol=1e-12)
        # strictly between the two planes' normals
        assert d_left @ [0.0, 0.0, 1.0] < 1.0 - 1e-3 and d_left @ right < 1.0 - 1e-3
    # away from the fold both give each plate's normal
    np.testing.assert_allclose(shared[0, 0], [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(shared[3, 1], right, atol=1e-12)


def test_crease_angle_case_key_reaches_the_directors_and_is_checked(tmp_path):
    from conftest import run_cli, write_case, write_mesh
    from hullvib.mesh import read_mesh
    from hullvib.model import build_model

    X, conn, _ = _folded_plate(35.0)
    write_mesh(tmp_path / "fold.msh", X, {"quad": conn}, cell_sets={"plate": {"quad": np.arange(4)}},
               node_sets={"edge": np.array([0, 5])})
    text = """[mesh]
file = "fold.msh"
{crease}
[materials.steel]
E = 210e9
nu = 0.3
rho = 7850.0

[[shells]]
set = "plate"
material = "steel"
thickness = 0.01
formulation = "mitc4+"

[[supports]]
nodes = "edge"
fix = "all"

[analysis]
type = "modal"
modes = 2
"""
    directors = {}
    for angle in (30.0, 40.0):
        path = write_case(tmp_path / f"fold_{angle:.0f}.toml", text.format(crease=f"crease_angle = {angle}"))
        case = load_case(path)
        model = build_model(case, read_mesh(case.resolve("mesh.file", case.data["mesh"]["file"])))
        directors[angle] = model.groups["quad"].props["directors"]
    np.testing.assert_allclose(directors[30.0], shell_nodal_directors(X, conn, crease_angle=30.0), atol=1e-14)
    np.testing.assert_allclose(directors[40.0], shell_nodal_directors(X, conn, crease_angle=40.0), atol=1e-14)
    assert load_case(write_case(tmp_path / "default.toml", text.format(crease=""))).data["mesh"]["crease_angle"] == 30.0
    bad = write_case(tmp_path / "bad.toml", text.format(crease="crease_angle = 180"))
    proc = run_cli("run", bad, "--out", tmp_path / "out")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "mesh.crease_angle" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()
