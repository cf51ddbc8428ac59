"""Whole-model checks against closed forms.

Every model is written as a mesh + case file in ``tmp_path`` and solved through the public
pipeline ``hullvib.case.load_case -> hullvib.prepare.prepare -> run_modal / run_static`` (or the CLI where
the numbers checked are the CLI's output).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import STEEL, line_mesh, run_cli, write_case, write_mesh
from hullvib.case import load_case
from hullvib.analyses.modal import run_modal
from hullvib.analyses.modal_quantities import rigid_body_vectors
from hullvib.analyses.static import run_static
from hullvib.prepare import model_summary, prepare

E_STEEL, RHO_STEEL = 210e9, 7850.0


def _prepare(tmp_path, text: str, name: str = "case.toml"):
    return prepare(load_case(str(write_case(tmp_path / name, text))))


def _skew(r):
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


# --------------------------------------------------------------------------- beams, modal
SLENDER_BEAM = """
[mesh]
file = "beam.msh"
""" + STEEL + """
[[beams]]
set = "members"
material = "steel"
section = { shape = "circle", d = 0.01 }
shear = false
"""


def _bending_frequency(beta_l, length, d):
    """Euler-Bernoulli: f = (beta L)^2 / (2 pi L^2) sqrt(E I / (rho A)) (Blevins, Formulas for Natural
    Frequency and Mode Shape, Table 8-1)."""
    inertia, area = np.pi * d**4 / 64.0, np.pi * d**2 / 4.0
    return beta_l**2 / (2.0 * np.pi * length**2) * np.sqrt(E_STEEL * inertia / (RHO_STEEL * area))


def test_cantilever_first_three_bending_frequencies(tmp_path):
    # 2 m steel rod, d = 10 mm (L/d = 200, so shear and rotary inertia are below 0.02 %), 20 beam elements,
    # HRZ lumped mass. Clamped-free beta_n L = 1.87510, 4.69409, 7.85476 (Blevins Table 8-1).
    line_mesh(tmp_path / "beam.msh", 20, 2.0)
    prep = _prepare(tmp_path, SLENDER_BEAM + """
[[supports]]
nodes = "start"
fix = "all"

[analysis]
type = "modal"
modes = 8
""")
    f = run_modal(prep).frequencies_hz
    # the circular section bends alike in x-y and x-z: every frequency comes as a pair
    np.testing.assert_allclose(f[0::2], f[1::2], rtol=1e-9)
    bending = f[[0, 2, 4]]
    expected = _bending_frequency(np.array([1.87510, 4.69409, 7.85476]), 2.0, 0.01)
    np.testing.assert_allclose(bending, expected, rtol=0.01)
    # lumped mass lowers the frequencies, increasingly with the mode number
    err = bending / expected - 1.0
    assert np.all(err < 0) and np.all(np.diff(err) < 0)


def test_free_free_beam_six_rigid_modes_then_first_bending(tmp_path):
    # Same rod without supports: 6 rigid-body modes (f ~ 0), then free-free bending beta L = 4.73004
    # (Blevins Table 8-1), a pair (y and z bending).
    line_mesh(tmp_path / "beam.msh", 20, 2.0)
    prep = _prepare(tmp_path, SLENDER_BEAM + """
[analysis]
type = "modal"
modes = 8
""")
    f = run_modal(prep).frequencies_hz
    assert np.all(np.abs(f[:6]) < 1e-3), f[:6]
    expected = _bending_frequency(4.73004, 2.0, 0.01)
    np.testing.assert_allclose(f[6:8], expected, rtol=0.01)


# --------------------------------------------------------------------------- spring chains
def _chain_case(tmp_path, stiffness, masses, factors):
    """Masses in series on springs along x from a fixed ground node.

    Spring i joins node i and i+1; its stiffness is ``k_i`` along x and ``factors[j] k_i`` along the
    other translations (so each direction is an independent chain with the same mode shapes and
    eigenvalues scaled by the factor). Returns the prepared model.
    """
    n = len(masses)
    pts = np.column_stack([np.arange(n + 1, dtype=float), np.zeros(n + 1), np.zeros(n + 1)])
    conn = np.column_stack([np.arange(n), np.arange(1, n + 1)])
    cell_sets = {f"k{i + 1}": {"line": [i]} for i in range(n)}
    node_sets = {"ground": [0], "masses": np.arange(1, n + 1)}
    node_sets.update({f"m{i + 1}": [i + 1] for i in range(n)})
    write_mesh(tmp_path / "chain.msh", pts, {"line": conn}, cell_sets, node_sets)
    text = '[mesh]\nfile = "chain.msh"\n'
    for i, k in enumerate(stiffness):
        kk = [k, factors[0] * k, factors[1] * k, 0.0, 0.0, 0.0]
        text += f'\n[[springs]]\nset = "k{i + 1}"\nstiffness = {kk}\n'
    for i, m in enumerate(masses):
        text += f'\n[[masses]]\nnodes = "m{i + 1}"\nmass = {m}\n'
    fixed = [name for name, f in zip(("uy", "uz"), factors) if f == 0.0]
    text += '\n[[supports]]\nnodes = "ground"\nfix = "all"\n'
    if fixed:
        text += f'\n[[supports]]\nnodes = "masses"\nfix = {json.dumps(fixed)}\n'
    ndir = 1 + sum(f > 0 for f in factors)
    text += f'\n[analysis]\ntype = "modal"\nmodes = {ndir * n - 1}\n'
    return _prepare(tmp_path, text)


def _chain_matrices(stiffness, masses):
    """Hand-written K (ground spring k_1, then k_i between masses i-1 and i) and M = diag(m)."""
    n = len(masses)
    K = np.zeros((n, n))
    for i, k in enumerate(stiffness):
        K[i, i] += k
        if i > 0:
            K[i - 1, i - 1] += k
            K[i - 1, i] -= k
            K[i, i - 1] -= k
    return K, np.diag(masses)


def test_two_mass_chain_closed_form(tmp_path):
    k1, k2, m1, m2 = 1.0e5, 2.0e5, 10.0, 4.0
    # det(K - w^2 M) = 0: m1 m2 w^4 - (m1 k2 + m2 (k1 + k2)) w^2 + k1 k2 = 0
    b = m1 * k2 + m2 * (k1 + k2)
    disc = np.sqrt(b * b - 4.0 * m1 * m2 * k1 * k2)
    w2 = np.array([(b - disc) / (2 * m1 * m2), (b + disc) / (2 * m1 * m2)])
    factor = 1.7  # the y chain: eigenvalues 1.7 w2
    expected = np.sort(np.concatenate([w2, factor * w2]))[:3]
    prep = _chain_case(tmp_path, [k1, k2], [m1, m2], [factor, 0.0])
    res = run_modal(prep)
    np.testing.assert_allclose(res.omega2, expected, rtol=1e-8)
    np.testing.assert_allclose(res.frequencies_hz, np.sqrt(expected) / (2 * np.pi), rtol=1e-8)


def test_three_mass_chain_closed_form(tmp_path):
    stiffness, masses = [1.0e5, 1.0e5, 1.0e5], [10.0, 10.0, 5.0]  # cases/examples/spring_mass.toml
    K, M = _chain_matrices(stiffness, masses)
    w2 = np.linalg.eigvals(np.linalg.solve(M, K)).real  # generalized eigenproblem K phi = w^2 M phi
    factors = [1.3, 1.9]
    expected = np.sort(np.concatenate([w2, factors[0] * w2, factors[1] * w2]))[:8]
    prep = _chain_case(tmp_path, stiffness, masses, factors)
    res = run_modal(prep)
    np.testing.assert_allclose(res.omega2, expected, rtol=1e-8)


def test_three_mass_example_case_closed_form():
    # The shipped example: x-only chain, 2 modes asked
    from conftest import EXAMPLES

    K, M = _chain_matrices([1.0e5] * 3, [10.0, 10.0, 5.0])
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    res = run_modal(prepare(load_case(str(EXAMPLES / "spring_mass.toml"))))
    np.testing.assert_allclose(res.omega2, w2[:2], rtol=1e-8)


# --------------------------------------------------------------------------- portal frame, static
def _portal_frame(tmp_path, n_per_column=4, width=4.0, depth=3.0, height=3.0, rho=0.0):
    """Four columns (n elements each) at the corners of width x depth, a closed ring of top girders."""
    corners = np.array([[0, 0], [width, 0], [width, depth], [0, depth]], float)
    pts, lines, cols, girders = [], [], [], []
    tops = []
    for cx, cy in corners:
        base = len(pts)
        for k in range(n_per_column + 1):
            pts.append([cx, cy, height * k / n_per_column])
        for k in range(n_per_column):
            cols.append(len(lines))
            lines.append([base + k, base + k + 1])
        tops.append(base + n_per_column)
    for i in range(4):
        girders.append(len(lines))
        lines.append([tops[i], tops[(i + 1) % 4]])
    pts = np.array(pts)
    write_mesh(tmp_path / "frame.msh", pts, {"line": lines},
               {"columns": {"line": cols}, "girders": {"line": girders}},
               {"base": np.flatnonzero(pts[:, 2] == 0.0), "top": tops, "corner": [tops[0]]})
    return pts, tops


COLUMN_I = 2.0e-5      # m^4, both axes
COLUMN_J = 4.0e-5


def _frame_text(load: str, rho: float = 0.0) -> str:
    return f"""
[mesh]
file = "frame.msh"

[materials.steel]
E = {E_STEEL}
nu = 0.3
rho = {rho}

# explicit section without shear areas: Euler-Bernoulli columns; area large so axial shortening
# (which would tilt the girder) is negligible
[[beams]]
set = "columns"
material = "steel"
section = {{ shape = "explicit", A = 1000.0, Iy = {COLUMN_I}, Iz = {COLUMN_I}, J = {COLUMN_J} }}

# the girders: 1e7 times stiffer than the columns (a rigid top)
[[beams]]
set = "girders"
material = "steel"
section = {{ shape = "explicit", A = 10.0, Iy = 200.0, Iz = 200.0, J = 400.0 }}

[[supports]]
nodes = "base"
fix = "all"
{load}
[analysis]
type = "static"
"""


def test_portal_frame_sway_equals_hand_calculation(tmp_path):
    # Hand calculation: n fixed-fixed columns joined by a rigid girder, lateral load P shared:
    # each column is clamped at the base and guided (no rotation) at the top, so
    # sway = P h^3 / (12 E I n) (e.g. Hibbeler, Structural Analysis, portal frames; column stiffness
    # 12 E I / h^3). Euler-Bernoulli beam elements are exact for end loads, so the mesh is exact too.
    P, h, n = 40.0e3, 3.0, 4
    _, tops = _portal_frame(tmp_path, height=h)
    prep = _prepare(tmp_path, _frame_text(f"""
[[loads]]
nodes = "top"
force = [{P}, 0.0, 0.0]
total = true
"""))
    res = run_static(prep)
    sway = P * h**3 / (12.0 * E_STEEL * COLUMN_I * n)
    U = res.displacement
    np.testing.assert_allclose(U[tops, 0], sway, rtol=1e-6)
    # the rigid top translates without rotating, twisting or lifting
    assert np.abs(U[tops, 1]).max() < 1e-9 * sway
    assert np.abs(U[tops, 2]).max() < 1e-5 * sway
    assert np.abs(U[tops, 3:]).max() < 1e-5 * sway / h
    # each column base: shear P/n and moment P h / (2 n) (inflection point at mid-height)
    base = np.flatnonzero(prep.model.points[:, 2] == 0.0)
    np.testing.assert_allclose(res.reaction[base, 0], -P / n, rtol=1e-6)
    np.testing.assert_allclose(np.abs(res.reaction[base, 4]), P * h / (2 * n), rtol=1e-5)


def test_portal_frame_total_reaction_balances_load(tmp_path):
    # Equilibrium: sum of support reactions + applied loads (point force and self-weight) = 0.
    _portal_frame(tmp_path)
    prep = _prepare(tmp_path, _frame_text("""
[[loads]]
nodes = "corner"
force = [10000.0, -3000.0, 2000.0]

[[loads]]
gravity = [0.0, 0.0, -9.81]
""", rho=RHO_STEEL))
    res = run_static(prep)
    applied = res.load[:, :3].sum(axis=0)
    weight = prep.massprops.mass * 9.81
    np.testing.assert_allclose(applied, [10000.0, -3000.0, 2000.0 - weight], rtol=1e-12)
    reaction = np.array(res.summary["total_reaction_force_N"])
    np.testing.assert_allclose(reaction + applied, 0.0, atol=1e-9 * np.abs(applied).max())
    np.testing.assert_allclose(res.summary["total_applied_force_N"], applied, rtol=1e-12)
    # moment balance about the origin as well
    x = prep.model.points
    moment = (np.cross(x, res.reaction[:, :3]) + res.reaction[:, 3:] + np.cross(x, res.load[:, :3])
              + res.load[:, 3:]).sum(axis=0)
    assert np.abs(moment).max() < 1e-9 * np.abs(applied).max() * 5.0


# --------------------------------------------------------------------------- RBE2
def test_rigid_link_star_moves_rigidly(tmp_path):
    # Master at the centre, 6 slaves around it, held by 6 springs to ground at the master only and
    # loaded there: u_m = F / k, theta_m = M / k_r; every slave must follow u_s = u_m + theta_m x r_s,
    # theta_s = theta_m (RBE2 definition, linear kinematics) to rounding.
    centre = np.array([0.4, -0.3, 1.2])
    rng = np.random.default_rng(7)
    slaves = centre + rng.uniform(-1.0, 1.0, (6, 3))
    pts = np.vstack([centre, slaves])
    write_mesh(tmp_path / "star.msh", pts, {"vertex": np.arange(7)[:, None]}, {},
               {"master": [0], "slaves": np.arange(1, 7)})
    k, kr = 2.0e6, 5.0e5
    F, Mo = np.array([100.0, -250.0, 40.0]), np.array([30.0, 12.0, -45.0])
    prep = _prepare(tmp_path, f"""
[mesh]
file = "star.msh"

[[springs]]
nodes = "master"
stiffness = [{k}, {k}, {k}, {kr}, {kr}, {kr}]

[[rigid_links]]
master = "master"
slaves = "slaves"

[[loads]]
nodes = "master"
force = {F.tolist()}
moment = {Mo.tolist()}

[analysis]
type = "static"
""")
    U = run_static(prep).displacement
    u_m, th_m = F / k, Mo / kr
    np.testing.assert_allclose(U[0, :3], u_m, rtol=1e-10)
    np.testing.assert_allclose(U[0, 3:], th_m, rtol=1e-10)
    # kinematics against the master's computed motion (isolates the link from the solve's rounding)
    x = prep.model.points  # as read back (the Gmsh file holds 12 significant digits)
    expected = U[0, :3] + np.cross(U[0, 3:], x[1:] - x[0])
    scale = np.abs(U).max()
    assert np.abs(U[1:, :3] - expected).max() <= 1e-12 * scale
    assert np.abs(U[1:, 3:] - U[0, 3:]).max() <= 1e-12 * scale


# --------------------------------------------------------------------------- RBE3 and mass properties
def _ring_arrays(radius=0.5, n=8, centre=(0.0, 0.0, 0.0)):
    """(points, cells) of a ring of ``n`` 2-node cells in a plane z = const."""
    a = 2 * np.pi * np.arange(n) / n
    pts = np.asarray(centre, float) + radius * np.column_stack([np.cos(a), np.sin(a), np.zeros(n)])
    return pts, {"line": np.column_stack([np.arange(n), (np.arange(n) + 1) % n])}


def _ring(tmp_path, centre, radius=0.5, n=8):
    pts, cells = _ring_arrays(radius, n, centre)
    write_mesh(tmp_path / "ring.msh", pts, cells, {"ring": {"line": np.arange(n)}}, {"ring_nodes": np.arange(n)})
    return pts


#: massless light-alloy beams on the cell set 'ring' of ring.msh
LIGHT_RING = """
[mesh]
file = "ring.msh"

[materials.light]
E = 70e9
nu = 0.3

[[beams]]
set = "ring"
material = "light"
section = { shape = "circle", d = 0.02 }
"""


@pytest.mark.parametrize("distribute", ["rbe3", "rigid"])
@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (0.1, -0.2, 0.35)], ids=["at centre", "off centre"])
def test_rbe3_mass_on_a_ring(tmp_path, offset, distribute):
    # A 50 kg mass with its own inertia diag(2, 3, 4) kg m^2, spread by an RBE3 (or carried by an RBE2)
    # over a ring of massless beams. Closed form: total mass m, CG = the mass point, inertia about the
    # CG = its own inertia.
    centre = np.array([1.0, 2.0, 3.0])
    _ring(tmp_path, centre)
    at = centre + np.array(offset)
    m, inertia = 50.0, np.array([2.0, 3.0, 4.0])
    case = write_case(tmp_path / "case.toml", LIGHT_RING + f"""
[[masses]]
nodes = "ring_nodes"
mass = {m}
distribute = "{distribute}"
at = {at.tolist()}
inertia = {inertia.tolist()}
name = "engine"

[analysis]
type = "modal"
""")
    prep = prepare(load_case(str(case)))
    info = model_summary(prep)
    if offset == (0.0, 0.0, 0.0) and distribute == "rbe3":  # the CLI prints exactly this summary (one run)
        proc = run_cli("info", "--json", case)
        assert proc.returncode == 0, proc.stderr
        cli = json.loads(proc.stdout)
        for key in ("total_mass_kg", "cg_m", "inertia_cg_kg_m2", "reference_nodes"):
            np.testing.assert_allclose(cli[key], info[key], rtol=1e-12, atol=1e-300)
    assert info["total_mass_kg"] == pytest.approx(m, rel=1e-9)
    np.testing.assert_allclose(info["cg_m"], at, rtol=0, atol=1e-9 * np.linalg.norm(at))
    np.testing.assert_allclose(info["inertia_cg_kg_m2"], np.diag(inertia), rtol=0, atol=1e-9 * inertia.max())
    assert info["reference_nodes"] == 1
    assert info["lumped_masses"][0]["attached"] == distribute
    # the same through the reduced model: rigid motion of the ring drives the reference node rigidly
    # (T_f R_f = R), so the reduced mass matrix carries exactly the mass's rigid-body mass matrix
    red = prep.reduction
    R = rigid_body_vectors(prep.model.points, (0.0, 0.0, 0.0))
    R_f = R[red.free]
    np.testing.assert_allclose(red.T_f @ R_f, R, rtol=0, atol=1e-12 * np.abs(R).max())
    M_ff = red.ff(prep.M)
    MR = R_f.T @ (M_ff @ R_f)
    c = at
    closed = np.zeros((6, 6))
    closed[:3, :3] = m * np.eye(3)
    closed[:3, 3:] = -m * _skew(c)
    closed[3:, :3] = m * _skew(c)
    closed[3:, 3:] = np.diag(inertia) + m * (c @ c * np.eye(3) - np.outer(c, c))  # parallel-axis theorem
    np.testing.assert_allclose(MR, closed, rtol=0, atol=1e-9 * np.abs(closed).max())
    if distribute == "rigid":  # the ring and the mass are one rigid body: six free DOFs in all
        assert red.nf == 6


def test_rigid_masses_on_overlapping_sets_are_one_body(tmp_path):
    # Two rigid masses on node sets that share a node: an RBE2 ties all six DOFs, so the two bodies are
    # welded at that node and the massless ring with both masses has the six DOFs of one rigid body.
    write_mesh(tmp_path / "ring.msh", *_ring_arrays(), {"ring": {"line": np.arange(8)}},
               {"front": [0, 1, 2, 3, 4], "back": [4, 5, 6, 7]})
    prep = _prepare(tmp_path, LIGHT_RING + """
[[masses]]
nodes = "front"
mass = 10.0
distribute = "rigid"
at = [0.2, 0.0, 0.1]

[[masses]]
nodes = "back"
mass = 20.0
distribute = "rigid"
at = [-0.2, 0.0, 0.1]

[analysis]
type = "modal"
""")
    assert len(prep.model.rigid_links) == 1
    assert prep.reduction.nf == 6
    assert prep.M.diagonal().sum() == pytest.approx(3 * 30.0, rel=1e-12)  # translations of the two masses


def _massless_beam(dia: float) -> str:
    """Case text of massless Euler-Bernoulli beams of circular section on the cell set 'members' of beam.msh."""
    return f"""
[mesh]
file = "beam.msh"

[materials.massless]
E = {E_STEEL}
nu = 0.3

[[beams]]
set = "members"
material = "massless"
section = {{ shape = "circle", d = {dia} }}
shear = false
"""


def test_rigid_mass_with_a_supported_node_holds_its_set(tmp_path):
    # A massless Euler-Bernoulli beam 0-1-2-3 along x (1 m elements), clamped at node 0; a rigid 5 kg mass on
    # nodes {0, 1} welds node 1 to the clamp (the supported node is the link's master), and a 2 kg point
    # mass sits at node 3. Reference: a cantilever of length L = 2 m clamped at node 1 with a tip mass m,
    # omega^2 = 3 E I / (m L^3) in both bending planes (Blevins, Table 6-2, massless beam).
    dia, m, L = 0.02, 2.0, 2.0
    pts = np.column_stack([np.arange(4.0), np.zeros(4), np.zeros(4)])
    write_mesh(tmp_path / "beam.msh", pts, {"line": np.array([[0, 1], [1, 2], [2, 3]])},
               {"members": {"line": np.arange(3)}}, {"clamp": [0], "welded": [0, 1], "tip": [3]})
    prep = _prepare(tmp_path, _massless_beam(dia) + f"""
[[masses]]
nodes = "welded"
mass = 5.0
distribute = "rigid"
at = [0.5, 0.0, 0.2]

[[masses]]
nodes = "tip"
mass = {m}

[[supports]]
nodes = "clamp"
fix = "all"

[analysis]
type = "modal"
modes = 2
""")
    link = prep.model.rigid_links[0]
    assert link.master == 0 and 1 in link.slaves
    res = run_modal(prep)
    inertia = np.pi * dia**4 / 64
    f_ref = np.sqrt(3 * E_STEEL * inertia / (m * L**3)) / (2 * np.pi)
    np.testing.assert_allclose(res.frequencies_hz, [f_ref, f_ref], rtol=1e-8)


def test_rigid_offset_mass_on_a_cantilever_tip(tmp_path):
    # A massless Euler-Bernoulli cantilever (x, length L, clamped at x = 0) carries a 5 kg mass with its own
    # inertia at a rigid offset r = (d, 0, 0) from its tip. Reference (written here, independent of the
    # code): the tip's exact flexibility, axial L/EA, torsion L/GJ, [[L^3/3, L^2/2], [L^2/2, L]]/EI for
    # (v, theta_z) and the same with -L^2/2 off the diagonal for (w, theta_y) (theta_y = -w'), and the
    # offset mass's rigid-body mass matrix S^T diag(m, m, m, J) S with u_cg = u + theta x r.
    L, n, d = 1.0, 4, 0.3
    dia = 0.02
    line_mesh(tmp_path / "beam.msh", n, L)
    m, J = 5.0, np.array([0.01, 0.02, 0.03])
    prep = _prepare(tmp_path, _massless_beam(dia) + f"""
[[masses]]
nodes = "end"
mass = {m}
distribute = "rigid"
at = [{L + d}, 0.0, 0.0]
inertia = {J.tolist()}

[[supports]]
nodes = "start"
fix = "all"

[analysis]
type = "modal"
modes = 6
""")
    res = run_modal(prep)
    E, G = E_STEEL, E_STEEL / 2.6
    area, inertia = np.pi * dia**2 / 4, np.pi * dia**4 / 64
    flex = np.zeros((6, 6))
    flex[0, 0] = L / (E * area)
    flex[3, 3] = L / (G * 2 * inertia)
    for (a, b), sign in (((1, 5), 1.0), ((2, 4), -1.0)):
        flex[a, a] = L**3 / (3 * E * inertia)
        flex[b, b] = L / (E * inertia)
        flex[a, b] = flex[b, a] = sign * L**2 / (2 * E * inertia)
    S = np.eye(6)
    S[:3, 3:] = -_skew(np.array([d, 0.0, 0.0]))
    M_tip = S.T @ np.diag(np.r_[m, m, m, J]) @ S
    omega2 = np.sort(np.linalg.eigvals(np.linalg.solve(flex @ M_tip, np.eye(6))).real)
    np.testing.assert_allclose(res.frequencies_hz, np.sqrt(omega2) / (2 * np.pi), rtol=1e-8)


def _beam_lumped_inertia(points, conn, rho, area, inertia_y, inertia_z):
    """Hand formula of the HRZ lumped beam mass (fem/elements/beam.py docstring) for members along a
    global axis: rho A L / 2 per node, rotary rho (Iy+Iz) L / 2 about the axis and
    rho A L^3 / 78 + rho I L / 2 about the two others. Returns (nodal masses (nn,), rotary (nn, 3))."""
    mass = np.zeros(len(points))
    rot = np.zeros((len(points), 3))
    for a, b in conn:
        d = points[b] - points[a]
        length = np.linalg.norm(d)
        axis = int(np.argmax(np.abs(d)))
        r = np.full(3, rho * area * length**3 / 78.0 + rho * inertia_y * length / 2.0)  # Iy = Iz (circle)
        r[axis] = rho * (inertia_y + inertia_z) * length / 2.0
        for node in (a, b):
            mass[node] += rho * area * length / 2.0
            rot[node] += r
    return mass, rot


def test_info_mass_properties_of_a_known_model(tmp_path):
    # An L-shaped steel frame (4 elements along x, 2 along y, off the origin) plus two point masses with
    # their own inertia at two nodes. Closed form: sum of nodal point masses m_i at x_i,
    # CG = sum m_i x_i / m, J_G = sum (J_i + m_i (|r_i|^2 I - r_i r_i^T)) with r_i = x_i - CG.
    origin = np.array([0.3, -0.4, 0.7])
    pts = origin + np.array([[0.5 * i, 0, 0] for i in range(5)] + [[2.0, 0.5, 0.0], [2.0, 1.0, 0.0]])
    conn = np.array([[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 6]])
    write_mesh(tmp_path / "frame.msh", pts, {"line": conn}, {"frame": {"line": np.arange(6)}},
               {"fixed": [0], "p1": [2], "p2": [6]})
    m1, J1 = 12.0, np.array([0.5, 0.7, 0.9])
    m2, J2 = 30.0, np.array([2.0, 1.0, 3.0])
    case = write_case(tmp_path / "case.toml", """
[mesh]
file = "frame.msh"
""" + STEEL + f"""
[[beams]]
set = "frame"
material = "steel"
section = {{ shape = "circle", d = 0.04 }}

[[masses]]
nodes = "p1"
mass = {m1}
inertia = {J1.tolist()}

[[masses]]
nodes = "p2"
mass = {m2}
inertia = {J2.tolist()}

[[supports]]
nodes = "fixed"

[analysis]
type = "modal"
modes = 3
""")
    d = 0.04
    area, inertia = np.pi * d**2 / 4, np.pi * d**4 / 64
    mass, rot = _beam_lumped_inertia(pts, conn, RHO_STEEL, area, inertia, inertia)
    mass[2] += m1
    mass[6] += m2
    rot[2] += J1
    rot[6] += J2
    total = mass.sum()
    cg = (mass[:, None] * pts).sum(axis=0) / total
    r = pts - cg
    J = np.diag(rot.sum(axis=0)) + sum(mi * (ri @ ri * np.eye(3) - np.outer(ri, ri)) for mi, ri in zip(mass, r))
    # the beam's mass is rho A L whatever the lumping
    assert mass.sum() - m1 - m2 == pytest.approx(RHO_STEEL * area * 3.0, rel=1e-12)

    proc = run_cli("info", "--json", case)
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)
    assert info["total_mass_kg"] == pytest.approx(total, rel=1e-9)
    np.testing.assert_allclose(info["cg_m"], cg, rtol=1e-9)
    np.testing.assert_allclose(info["inertia_cg_kg_m2"], J, rtol=0, atol=1e-9 * np.abs(J).max())
    assert [it["mass"] for it in info["lumped_masses"]] == [m1, m2]



def test_model_summary_counts_dofs(tmp_path):
    # 7 mesh nodes x 6 DOFs; one clamped node; every DOF is stiffened by the frame
    line_mesh(tmp_path / "beam.msh", 6, 3.0)
    prep = _prepare(tmp_path, SLENDER_BEAM + '\n[[supports]]\nnodes = "start"\n\n[analysis]\ntype = "modal"\n')
    s = model_summary(prep)
    assert (s["nodes"], s["dofs"], s["supported_dofs"], s["free_dofs"], s["removed_dofs"]) == (7, 42, 6, 36, 0)
