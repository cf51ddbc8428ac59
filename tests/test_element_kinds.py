"""The element-kind table: it covers every kind a model builds, its cell types are VTK's, and the
assembly, strain energy and stress recovery that read it obey rigid-body invariance."""

import numpy as np
import pytest

from hullvib.assembly import assemble_model
from hullvib.case import load_case
from hullvib.elements.kinds import ELEMENT_KINDS, VTK_CELL_BY_NODE_COUNT
from hullvib.elements.stress_recovery import element_results
from hullvib.mesh import Mesh
from hullvib.model import build_model
from hullvib.modes import strain_energy_by_set


def mixed_model():
    """Free plate of quads and triangles, edge beams, 2-node springs, springs and dampers to ground."""
    n = 3
    x, y = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0), indexing="ij")
    pts = np.c_[x.ravel(), y.ravel(), 0.03 * np.sin(x.ravel() + 2 * y.ravel())]
    idx = np.arange(len(pts)).reshape(n + 1, n + 1)
    q = np.c_[idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()]
    tris = np.vstack([q[4:, [0, 1, 2]], q[4:, [0, 2, 3]]])
    lines = np.vstack([np.c_[idx[:-1, 0], idx[1:, 0]], np.c_[idx[:-1, -1], idx[1:, -1]],
                       np.c_[idx[-1, :-1], idx[-1, 1:]]])
    mesh = Mesh(points=pts, cells={"quad": q[:4], "triangle": tris, "line": lines},
                cell_sets={"plate": {"quad": np.arange(4), "triangle": np.arange(len(tris))},
                           "beams": {"line": np.arange(3)}, "springs": {"line": np.arange(3, 6)},
                           "dampers": {"line": np.arange(6, 9)}},
                node_sets={"corner": np.array([0])})
    data = {"mesh": {"file": "in-memory"},
            "materials": {"steel": {"E": 210e9, "nu": 0.3, "rho": 7850.0}},
            "beams": [{"set": "beams", "material": "steel", "section": {"shape": "tube", "d": 0.05, "t": 0.005}}],
            "shells": [{"set": "plate", "material": "steel", "thickness": 0.01}],
            "springs": [{"set": "springs", "stiffness": [1e7, 2e7, 3e7, 1e5, 2e5, 3e5], "axes": "element"}],
            "dampers": [{"set": "dampers", "damping": [1e3] * 6}, {"nodes": "corner", "damping": [5e2] * 6},
                        {"nodes": "corner", "law": {"type": "quadratic", "c": 100.0}, "dof": "uz"}],
            "analysis": {"type": "modal"}}
    return build_model(load_case(data, name="kinds.toml"), mesh)


def rigid_body_modes(points):
    """(6 nn, 6) small rigid motions: translations x, y, z and rotations about the centroid
    (u = theta x (p - c), nodal rotations theta)."""
    d = points - points.mean(axis=0)
    R = np.zeros((len(points), 6, 6))
    R[:, :3, :3] = np.eye(3)
    R[:, 3:, 3:] = np.eye(3)
    for j in range(3):
        theta = np.eye(3)[j]
        R[:, :3, 3 + j] = np.cross(theta, d)
    return R.reshape(-1, 6)


def test_every_kind_a_model_builds_is_in_the_table():
    model = mixed_model()
    assert {"beam", "quad", "tria", "spring", "damper", "ground_damper", "nl_damper"} <= set(model.groups)
    for kind, g in model.groups.items():
        assert kind in ELEMENT_KINDS
        assert g.conn.shape[1] == ELEMENT_KINDS[kind].nodes


def test_vtk_cell_codes_are_vtks():
    # VTK file format cell types (vtkCellType.h), as pyvista exposes them
    pv = pytest.importorskip("pyvista")
    expected = {"vertex": pv.CellType.VERTEX, "line": pv.CellType.LINE, "triangle": pv.CellType.TRIANGLE,
                "quad": pv.CellType.QUAD}
    for spec in ELEMENT_KINDS.values():
        if spec.mesh_cell is not None:
            assert spec.vtk_cell == int(expected[spec.mesh_cell])
    assert VTK_CELL_BY_NODE_COUNT == {1: 1, 2: 3, 3: 5, 4: 9}


def test_rigid_motion_has_no_strain_energy_and_no_element_forces():
    # a rigid-body motion of a free structure strains nothing: K u = 0, no strain energy, zero
    # resultants and beam end forces. Two-node springs without offsets couple the same DOFs of
    # two separated nodes, so they resist rigid rotation (not translation): rotations are
    # checked on the shell and beam sets only.
    model = mixed_model()
    K, M = assemble_model(model)
    R = rigid_body_modes(model.points)
    scale = np.abs(K).max()
    assert np.abs(K @ R[:, :3]).max() < 1e-8 * scale
    structural = [model.element_sets.index(name) for name in ("plate", "beams")]
    for a, check_sets in ((np.array([1e-3, -2e-3, 3e-3, 0, 0, 0]), slice(None)),
                          (np.array([0, 0, 0, 1e-3, 2e-3, -1e-3]), structural)):
        u = R @ a
        umax = np.abs(u).max()
        # round-off bounds: eps |K| |u|^2 (energy) and eps |K| |u| (forces), with a wide margin
        energy = strain_energy_by_set(model, u[:, None])
        assert np.abs(energy[check_sets]).max() < 1e-12 * scale * umax**2
        cells = element_results(model, u.reshape(-1, 6))
        kinds = cells if check_sets == slice(None) else ("quad", "tria", "beam")
        for kind in kinds:
            for name, arr in cells[kind].items():
                assert np.abs(arr).max() < 1e-10 * scale * umax, (kind, name)
    # cross-check (the code against itself): the per-set energies add up to 1/2 u^T K u
    v = np.random.default_rng(0).normal(size=(model.ndof, 2))
    for chunk in (None, 1, 3):  # the default memory-sized chunks, one element and three at a time
        assert np.allclose(strain_energy_by_set(model, v, chunk=chunk).sum(axis=0),
                           0.5 * np.einsum("in,in->n", v, K @ v), rtol=1e-10)
    # with K the costliest set (here the plate) comes from 1/2 v^T K v less the others; the other
    # sets are the element kernels' (cross-check of the two ways, 1e-10 of the total energy)
    by_kernels = strain_energy_by_set(model, v)
    with_K = strain_energy_by_set(model, v, K=K)
    total = 0.5 * np.einsum("in,in->n", v, K @ v)
    np.testing.assert_allclose(with_K, by_kernels, rtol=0, atol=1e-10 * np.abs(total).max())
