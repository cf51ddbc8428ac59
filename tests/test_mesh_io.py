"""Mesh input: Abaqus .inp (*NSET / *ELSET), Gmsh 2.2 (hullvib.mesh.write_gmsh) and hand-written Gmsh 4.1 files
with named sets; node sets taken as the nodes of a cell set; duplicate cells merged."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import MESHES, STEEL, write_case, write_mesh
from hullvib.case import load_case
from hullvib.errors import InputError
from hullvib.mesh import Mesh, read_mesh, write_gmsh
from hullvib.analyses.static import run_static
from hullvib.prepare import prepare

ABAQUS = """*HEADING
two beams and a quad, hand written
*NODE
1, 0.0, 0.0, 0.0
2, 1.0, 0.0, 0.0
3, 2.0, 0.0, 0.0
4, 2.0, 1.0, 0.0
5, 1.0, 1.0, 0.0
*ELEMENT, TYPE=B31, ELSET=beams
1, 1, 2
2, 2, 3
*ELEMENT, TYPE=S4, ELSET=plate
3, 2, 3, 4, 5
*ELSET, ELSET=first_beam
1
*NSET, NSET=root
1
*NSET, NSET=corners
3, 4
"""


def test_abaqus_sets(tmp_path):
    path = tmp_path / "m.inp"
    path.write_text(ABAQUS)
    mesh = read_mesh(str(path))
    assert mesh.n_nodes == 5
    np.testing.assert_array_equal(mesh.points[3], [2.0, 1.0, 0.0])
    np.testing.assert_array_equal(mesh.cells["line"], [[0, 1], [1, 2]])
    np.testing.assert_array_equal(mesh.cells["quad"], [[1, 2, 3, 4]])
    np.testing.assert_array_equal(mesh.cells_of("beams", "line"), [0, 1])
    np.testing.assert_array_equal(mesh.cells_of("first_beam", "line"), [0])
    np.testing.assert_array_equal(mesh.cells_of("plate", "quad"), [0])
    np.testing.assert_array_equal(mesh.nodes_of("root"), [0])
    np.testing.assert_array_equal(mesh.nodes_of("corners"), [2, 3])
    # a cell set used where nodes are asked for gives the nodes of its cells
    np.testing.assert_array_equal(mesh.nodes_of("beams"), [0, 1, 2])
    np.testing.assert_array_equal(mesh.nodes_of("plate"), [1, 2, 3, 4])
    assert {"beams", "first_beam", "plate", "root", "corners"} <= set(mesh.set_names())
    with pytest.raises(KeyError):
        mesh.nodes_of("nowhere")


def test_example_meshes_have_their_sets():
    cant = read_mesh(str(MESHES / "cantilever.inp"))
    assert cant.n_nodes == 21 and len(cant.cells_of("members", "line")) == 20
    np.testing.assert_array_equal(cant.nodes_of("clamped"), [0])
    frame = read_mesh(str(MESHES / "portal_frame.msh"))  # Gmsh 2.2, named physical groups
    assert len(frame.cells_of("columns", "line")) == 32 and len(frame.cells_of("beams", "line")) == 32
    base = frame.nodes_of("base")
    assert len(base) == 4 and np.all(frame.points[base, 2] == 0.0)
    np.testing.assert_array_equal(frame.points[frame.nodes_of("load_point")], [[0.0, 0.0, 3.0]])


def _sample_mesh() -> Mesh:
    pts = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [0, 1, 0.5]], float)
    cells = {"line": np.array([[0, 1], [1, 2]]), "quad": np.array([[1, 2, 3, 4]]), "triangle": np.array([[0, 1, 5]]),
             "vertex": np.zeros((0, 1), np.int64)}
    sets = {"beams": {"line": np.array([0, 1])}, "left": {"line": np.array([0])},  # line 0 is in two sets
            "skin": {"quad": np.array([0]), "triangle": np.array([0])}}
    return Mesh(points=pts, cells=cells, cell_sets=sets, node_sets={"root": np.array([0]), "tips": np.array([3, 5])})


def test_write_gmsh_round_trip(tmp_path):
    mesh = _sample_mesh()
    path = tmp_path / "m.msh"
    write_gmsh(str(path), mesh)
    text = path.read_text()
    assert text.startswith("$MeshFormat\n2.2 0 8\n") and "$PhysicalNames" in text
    back = read_mesh(str(path))
    np.testing.assert_allclose(back.points, mesh.points)
    for kind in ("line", "quad", "triangle"):
        np.testing.assert_array_equal(back.cells[kind], mesh.cells[kind])  # line 0 (in two groups) merged
    np.testing.assert_array_equal(back.cells_of("beams", "line"), [0, 1])
    np.testing.assert_array_equal(back.cells_of("left", "line"), [0])
    np.testing.assert_array_equal(back.cells_of("skin", "quad"), [0])
    np.testing.assert_array_equal(back.cells_of("skin", "triangle"), [0])
    np.testing.assert_array_equal(back.nodes_of("root"), [0])
    np.testing.assert_array_equal(back.nodes_of("tips"), [3, 5])
    np.testing.assert_array_equal(back.nodes_of("skin"), [0, 1, 2, 3, 4, 5])
    # deterministic bytes
    write_gmsh(str(tmp_path / "again.msh"), mesh)
    assert (tmp_path / "again.msh").read_text() == text
    # a second round trip keeps every set
    write_gmsh(str(tmp_path / "twice.msh"), back)
    twice = read_mesh(str(tmp_path / "twice.msh"))
    for name in back.set_names():
        np.testing.assert_array_equal(twice.nodes_of(name), back.nodes_of(name))


def _physical_names(text: str) -> list[tuple[int, str]]:
    block = text.split("$PhysicalNames\n")[1].split("$EndPhysicalNames")[0].splitlines()[1:]
    return [(int(line.split()[0]), line.split()[2]) for line in block]


def test_write_gmsh_names_each_physical_group_once(tmp_path):
    # A mesh read back from Gmsh holds each node set twice: as a node set and as a set of vertex cells.
    # Written again, each (dimension, name) must still be one physical group (Gmsh reference manual,
    # $PhysicalNames: a name identifies one physical group per dimension).
    write_gmsh(str(tmp_path / "m.msh"), _sample_mesh())
    back = read_mesh(str(tmp_path / "m.msh"))
    write_gmsh(str(tmp_path / "again.msh"), back)
    names = _physical_names((tmp_path / "again.msh").read_text())
    assert len(names) == len(set(names)), names


# Gmsh 4.1 ASCII, as Gmsh writes it: curve 1 (nodes 1-2-3 on x) belongs to the physical groups
# "beam" and "left_half" at once; point 1 is the physical point "root"; surface 1 the quad "panel".
GMSH41 = """$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
4
0 1 "root"
1 2 "beam"
1 3 "left_half"
2 4 "panel"
$EndPhysicalNames
$Entities
2 1 1 0
1 0 0 0 1 1
2 2 0 0 0
1 0 0 0 2 0 0 2 2 3 2 1 -2
1 1 0 0 2 1 0 1 4 0
$EndEntities
$Nodes
4 5 1 5
0 1 0 1
1
0 0 0
0 2 0 1
3
2 0 0
1 1 0 1
2
1 0 0
2 1 0 2
4
5
2 1 0
1 1 0
$EndNodes
$Elements
3 4 1 4
0 1 15 1
1 1
1 1 1 2
2 1 2
3 2 3
2 1 3 1
4 2 3 4 5
$EndElements
"""


def test_gmsh41_physical_names_and_entities(tmp_path):
    path = tmp_path / "m41.msh"
    path.write_text(GMSH41)
    mesh = read_mesh(str(path))
    assert mesh.n_nodes == 5
    x = mesh.points
    line_nodes = mesh.cells["line"]
    assert len(line_nodes) == 2  # the two curve elements, once each despite two physical groups
    np.testing.assert_array_equal(mesh.cells_of("beam", "line"), [0, 1])
    np.testing.assert_array_equal(mesh.cells_of("left_half", "line"), [0, 1])
    np.testing.assert_array_equal(mesh.cells_of("panel", "quad"), [0])
    root = mesh.nodes_of("root")
    np.testing.assert_array_equal(x[root], [[0.0, 0.0, 0.0]])
    np.testing.assert_allclose(np.sort(x[mesh.nodes_of("beam"), 0]), [0.0, 1.0, 2.0])
    np.testing.assert_allclose(x[mesh.nodes_of("panel")][:, 1].sum(), 2.0)  # (1,0) (2,0) (2,1) (1,1)


def test_cell_in_two_groups_is_assembled_once(tmp_path):
    # Cantilever of 4 elements; write_gmsh writes every element of 'members' and again of 'tip_part'
    # (Gmsh 2.2 stores an element once per physical group). Assembled once, the tip deflection is the
    # Euler-Bernoulli P L^3 / (3 E I) and the mass rho A L; assembled twice both would be off by 2.
    n, length, d, P = 4, 2.0, 0.05, 500.0
    pts = np.column_stack([np.linspace(0, length, n + 1), np.zeros(n + 1), np.zeros(n + 1)])
    conn = np.column_stack([np.arange(n), np.arange(1, n + 1)])
    path = write_mesh(tmp_path / "beam.msh", pts, {"line": conn},
                      {"members": {"line": np.arange(n)}, "tip_part": {"line": [n - 2, n - 1]}},
                      {"root": [0], "tip": [n]})
    records = path.read_text().split("$Elements\n")[1].splitlines()[1:-1]
    assert sum(r.split()[1] == "1" for r in records) == n + 2  # 6 line records for 4 elements
    mesh = read_mesh(str(path))
    assert len(mesh.cells["line"]) == n
    case = write_case(tmp_path / "case.toml", """
[mesh]
file = "beam.msh"
""" + STEEL + f"""
[[beams]]
set = "members"
material = "steel"
section = {{ shape = "circle", d = {d} }}
shear = false

[[supports]]
nodes = "root"

[[loads]]
nodes = "tip"
force = [0.0, 0.0, {-P}]

[analysis]
type = "static"
""")
    prep = prepare(load_case(str(case)))
    inertia, area = np.pi * d**4 / 64, np.pi * d**2 / 4
    assert prep.massprops.mass == pytest.approx(7850.0 * area * length, rel=1e-12)
    res = run_static(prep)
    np.testing.assert_allclose(res.displacement[n, 2], -P * length**3 / (3 * 210e9 * inertia), rtol=1e-10)


def test_unreadable_mesh_is_an_input_error(tmp_path):
    path = tmp_path / "broken.msh"
    path.write_text("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0\n")
    with pytest.raises(InputError) as err:
        read_mesh(str(path))
    assert err.value.file == str(path)
    with pytest.raises(InputError, match="not found"):
        read_mesh(str(tmp_path / "none.inp"))
