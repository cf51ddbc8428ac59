"""18-DOF ride model of a tracked vehicle (Venkatasubramanian, Banerjee & Balamurugan,
Procedia Engineering 144, 2016, 1086-1093, Table 1) as a mesh with named sets.

Frame: origin on the ground directly below the sprung-mass CG, x forward, y to the left,
z up (right-handed); the left track is y > 0 (as :mod:`hullvib.transient` assigns tracks).

Nodes
-----
* ``cg``: the sprung-mass CG at (0, 0, CG_HEIGHT) (bounce uz, roll rx, pitch ry).
* ``stations``: 14 hull points, slaves of a rigid link from ``cg``, at x = STATION_X
  (3.25 ... -2.75 m: Table 1 gives the magnitudes 0.75, 1.75, 2.75 for stations 5-7,
  which lie behind the CG), y = +1.5 m (stations 1-7, left) and -1.5 m (8-14, right),
  at the CG height so the links are horizontal (the vertical station motion
  ``uz_cg + y rx - x ry`` does not depend on the link's z offset).
* ``wheels``: 14 road-wheel (unsprung) nodes below the stations at z = WHEEL_Z = 0.35 m.
* ``ground``: 14 ground points at z = 0 under the wheels, driven by the terrain in uz.
* ``seat_attachment``: hull point (slave of ``cg``) at SEAT_XY, CG height; ``seat``: the
  seat mass SEAT_HEIGHT above it. The paper's eq. (8) places the driver seat behind the
  CG without giving the distances: x = -1.0 m, y = +0.6 m are our choice.

Line cells (2-node): ``suspension`` (station, wheel) so that compression
``u_wheel - u_station > 0`` is positive; ``tyres`` (wheel, ground); ``seat_spring``
(seat_attachment, seat). Node sets: cg, stations, wheels, ground, seat,
seat_attachment, left_wheels, right_wheels, hull_points (stations + seat attachment).
"""

from __future__ import annotations

import numpy as np

from hullvib.mesh import Mesh, write_gmsh

__all__ = ["write_ride18_mesh", "ride18_mesh", "STATION_X", "TRACK_Y", "SEAT_XY", "CG_HEIGHT"]

STATION_X = np.array([3.25, 2.25, 1.25, 0.25, -0.75, -1.75, -2.75])
TRACK_Y = 1.5
CG_HEIGHT = 1.0
WHEEL_Z = 0.35
SEAT_XY = (-1.0, 0.6)
SEAT_HEIGHT = 0.5


def ride18_mesh() -> Mesh:
    """The 18-DOF ride model mesh (see the module docstring); node numbers are fixed.

    Node order (0-based): 0 cg; 1-14 stations (1-7 left front to rear, 8-14 right);
    15-28 wheels; 29-42 ground; 43 seat attachment; 44 seat.
    """
    xs = np.concatenate([STATION_X, STATION_X])
    ys = np.concatenate([np.full(7, TRACK_Y), np.full(7, -TRACK_Y)])
    cg = np.array([[0.0, 0.0, CG_HEIGHT]])
    stations = np.column_stack([xs, ys, np.full(14, CG_HEIGHT)])
    wheels = np.column_stack([xs, ys, np.full(14, WHEEL_Z)])
    ground = np.column_stack([xs, ys, np.zeros(14)])
    att = np.array([[SEAT_XY[0], SEAT_XY[1], CG_HEIGHT]])
    seat = np.array([[SEAT_XY[0], SEAT_XY[1], CG_HEIGHT + SEAT_HEIGHT]])
    points = np.vstack([cg, stations, wheels, ground, att, seat])
    st = np.arange(1, 15)
    wh = np.arange(15, 29)
    gr = np.arange(29, 43)
    lines = np.vstack([np.column_stack([st, wh]), np.column_stack([wh, gr]), [[43, 44]]])
    cell_sets = {
        "suspension": {"line": np.arange(0, 14)},
        "tyres": {"line": np.arange(14, 28)},
        "seat_spring": {"line": np.array([28])},
    }
    node_sets = {
        "cg": np.array([0]),
        "stations": st,
        "wheels": wh,
        "left_wheels": wh[:7],
        "right_wheels": wh[7:],
        "ground": gr,
        "seat_attachment": np.array([43]),
        "seat": np.array([44]),
        "hull_points": np.concatenate([st, [43]]),
    }
    return Mesh(points=points, cells={"line": lines}, cell_sets=cell_sets, node_sets=node_sets)


def write_ride18_mesh(path: str) -> dict:
    """Write the 18-DOF ride model as Gmsh 2.2 with named sets (deterministic bytes).

    Returns
    -------
    dict(nodes=45, elements=29 line cells)
    """
    mesh = ride18_mesh()
    write_gmsh(path, mesh)
    return {"nodes": mesh.n_nodes, "elements": int(len(mesh.cells["line"]))}
