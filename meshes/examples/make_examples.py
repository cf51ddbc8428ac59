"""Write the small example meshes used by cases/examples and the tests (deterministic).

Run: python meshes/examples/make_examples.py
"""

from __future__ import annotations

import os

import meshio
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def cantilever(n: int = 20, length: float = 2.0) -> meshio.Mesh:
    """Straight cantilever along x: 'members' lines, 'clamped' root node, 'tip' node (Abaqus .inp)."""
    x = np.linspace(0.0, length, n + 1)
    pts = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    lines = np.column_stack([np.arange(n), np.arange(1, n + 1)])
    return meshio.Mesh(pts, [("line", lines)], cell_sets={"members": [np.arange(n)]},
                       point_sets={"clamped": np.array([0]), "tip": np.array([n])})


def portal_frame(n: int = 8, width: float = 4.0, depth: float = 3.0, height: float = 3.0) -> meshio.Mesh:
    """3-D portal: four columns, two beams along x and two along y at the top; n elements per member."""
    corners = np.array([[0, 0], [width, 0], [width, depth], [0, depth]], float)
    pts, lines, col_cells, beam_cells = [], [], [], []
    index = {}

    def node(p):
        key = tuple(np.round(p, 9))
        if key not in index:
            index[key] = len(pts)
            pts.append(p)
        return index[key]

    def member(a, b, bucket):
        ids = [node(a + (b - a) * k / n) for k in range(n + 1)]
        for i in range(n):
            bucket.append(len(lines))
            lines.append((ids[i], ids[i + 1]))

    for c in corners:
        member(np.array([c[0], c[1], 0.0]), np.array([c[0], c[1], height]), col_cells)
    for i in range(4):
        a, b = corners[i], corners[(i + 1) % 4]
        member(np.array([a[0], a[1], height]), np.array([b[0], b[1], height]), beam_cells)
    pts = np.array(pts)
    base = np.flatnonzero(pts[:, 2] == 0.0)
    load = [index[(0.0, 0.0, height)]]
    return pts, np.array(lines), np.array(col_cells), np.array(beam_cells), base, np.array(load)


def spring_chain() -> meshio.Mesh:
    """Three masses on springs in series along x, the first to ground ('ground' node fixed)."""
    pts = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]], float)
    lines = np.array([[0, 1], [1, 2], [2, 3]])
    return meshio.Mesh(pts, [("line", lines)], cell_sets={"chain": [np.arange(3)]},
                       point_sets={"ground": np.array([0]), "m1": np.array([1]), "m2": np.array([2]),
                                   "m3": np.array([3]), "masses": np.array([1, 2, 3])})


def bicycle() -> meshio.Mesh:
    """A 4 m steel tube on two vertical springs to ground nodes at x = 0 and 4 m (pitch-plane ride model)."""
    n = 8
    x = np.linspace(0.0, 4.0, n + 1)
    body = np.column_stack([x, np.zeros_like(x), np.full_like(x, 0.5)])
    ground = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0]])
    pts = np.vstack([body, ground])
    beams = np.column_stack([np.arange(n), np.arange(1, n + 1)])
    springs = np.array([[n + 1, 0], [n + 2, n]])
    return meshio.Mesh(pts, [("line", np.vstack([beams, springs]))],
                       cell_sets={"body": [np.arange(n)], "suspension": [np.arange(n, n + 2)]},
                       point_sets={"ground": np.array([n + 1, n + 2]), "centre": np.array([n // 2]),
                                   "front": np.array([n]), "body_nodes": np.arange(n + 1)})


def square_plate(n: int = 16, a: float = 10.0) -> meshio.Mesh:
    """Square plate a x a in the x-y plane, n x n quads; 'edges' node set (the simply supported plate benchmark)."""
    x = np.linspace(0.0, a, n + 1)
    X, Y = np.meshgrid(x, x, indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    idx = np.arange(X.size).reshape(n + 1, n + 1)
    quads = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()])
    edge = np.unique(np.concatenate([idx[0], idx[-1], idx[:, 0], idx[:, -1]]))
    return meshio.Mesh(pts, [("quad", quads)], cell_sets={"plate": [np.arange(len(quads))]},
                       point_sets={"edges": edge})


def main() -> None:
    from hullvib.mesh import Mesh, write_gmsh

    cantilever().write(os.path.join(HERE, "cantilever.inp"))
    spring_chain().write(os.path.join(HERE, "spring_chain.inp"))
    bicycle().write(os.path.join(HERE, "bicycle.inp"))
    square_plate().write(os.path.join(HERE, "square_plate.inp"))
    pts, lines, cols, beams, base, load = portal_frame()
    mesh = Mesh(points=pts, cells={"line": lines},
                cell_sets={"columns": {"line": cols}, "beams": {"line": beams}},
                node_sets={"base": base, "load_point": load})
    write_gmsh(os.path.join(HERE, "portal_frame.msh"), mesh)


if __name__ == "__main__":
    main()
