"""The finite-element hull path in the rigid-hull limit reproduces the 18-DOF ride model.

Model: the tracked hull's shell mesh (:func:`hullvib.vehicles.tracked_hull.build_tracked_hull`,
plates only) made massless (rho = 1e-9 kg/m^3: 1e-9 kg of plates) and rigid: every hull node
is a slave of ONE rigid link to a CG node, which carries the sprung mass and inertia of the
18-DOF model at its CG. The 14 suspension stations and the seat attachment (the 18-DOF
model's x, y) are slaves of the same link; road wheels, tyres, ground points, the seat and every
law, damper, support and load are those of ``cases/ride18/model.toml`` (the CG keeps its ux, uy,
rz supports, so the free DOFs are the same 18). Run over the ``apg_20kmh`` course with the same integrator settings (trapezoidal
rule, dt = 1 ms), shortened to 5 s (the first station reaches the course at 2 s), with Newton on
the condensed element deflections (the 18-DOF run takes the dense full-Newton kernel) and
through the Craig-Bampton path (one interior DOF, the seat: one fixed-interface mode spans it).

This is a declared cross-check of two paths of the code against each other (the hull mesh,
rigid links, condensed and reduced Newton vs the 18-DOF mesh and dense Newton); the 18-DOF
model's own reference is the RK45 integration of its equations in ``tests/test_ride18.py``.
The histories agree to the Newton tolerance (1e-10 relative deflections) and the rounding of
the rigid-link transformation: 1e-6 relative is a wide margin.

Static preload: both models start from the static equilibrium under gravity; the rigid-hull
case solves it with the condensed static solve (``solver = "superlu"``), because the dense
static Newton of small systems stops at a residual of 4.6 kN on this model (its K differs from
the 18-DOF model's by 7e-4 N/m of plate stiffness and its DOFs are numbered differently), while
it converges on the 18-DOF mesh. Both solves are exact to their tolerance (1e-10).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from conftest import write_case, write_mesh

REPO = Path(__file__).resolve().parents[1]
RIDE18 = REPO / "cases" / "ride18"
DURATION = 5.0
COLUMNS = [f"{p}.{q}" for p in ("cg",) for q in ("uz", "rx", "ry", "vz", "az", "arx", "ary")] + \
          ["seat.uz", "seat.vz", "seat.az"]


def rigid_hull_mesh(path):
    """Hull plates (nodes used by the quads, shifted so the hull's middle is under the CG) + the
    18-DOF model's nodes and line cells; 'hull_points' = every hull node, stations, seat attachment."""
    from hullvib.vehicles.ride18 import ride18_mesh
    from hullvib.vehicles.tracked_hull import build_tracked_hull

    hull, _ = build_tracked_hull()
    quads = hull.cells["quad"]
    used = np.unique(quads)
    renum = np.full(hull.points.shape[0], -1)
    renum[used] = np.arange(used.size)
    pts_h = hull.points[used] - np.array([0.5 * (hull.points[:, 0].min() + hull.points[:, 0].max()), 0.0, 0.0])
    nh = used.size
    r18 = ride18_mesh()
    points = np.vstack([pts_h, r18.points])
    lines = r18.cells["line"] + nh
    cell_sets = {"hull_plates": {"quad": np.arange(len(quads))}}
    cell_sets.update({name: {"line": s["line"]} for name, s in r18.cell_sets.items()})
    node_sets = {name: idx + nh for name, idx in r18.node_sets.items()}
    node_sets["hull_points"] = np.concatenate([np.arange(nh), r18.node_sets["hull_points"] + nh])
    write_mesh(path, points, {"quad": renum[quads], "line": lines}, cell_sets, node_sets)
    return nh


def rigid_hull_case(folder, **analysis):
    """model.toml of the 18-DOF model on the rigid-hull mesh, and the apg_20kmh course over DURATION."""
    rigid_hull_mesh(folder / "rigid_hull.msh")
    model = (RIDE18 / "model.toml").read_text()
    model = model.replace('file = "../../meshes/ride18.msh"', 'file = "rigid_hull.msh"')
    assert 'file = "rigid_hull.msh"' in model
    course_file = (RIDE18.parent / "apg_blocks.toml").as_posix()
    model = model.replace('include = "../apg_blocks.toml"', f'include = "{course_file}"')
    assert course_file in model
    model += """
# the hull plates: (nearly) massless and, all their nodes being slaves of the CG's rigid link, rigid.
# rho = 1e-9 kg/m^3 (the plates weigh ~1e-9 kg): the shell kernels refuse rho = 0
[materials.massless_steel]
E = 210e9
nu = 0.3
rho = 1e-9

[[shells]]
set = "hull_plates"
material = "massless_steel"
thickness = 0.02
"""
    write_case(folder / "model.toml", model)
    course = (RIDE18 / "apg_20kmh.toml").read_text()
    assert "duration = 25.0" in course
    course = course.replace("duration = 25.0", f"duration = {DURATION}")
    course += "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in analysis.items())
    return write_case(folder / "apg.toml", course)


@pytest.fixture(scope="module")
def ride18_run():
    from hullvib import api

    res = api.run_case({"include": os.fspath(RIDE18 / "apg_20kmh.toml"), "analysis": {"duration": DURATION}})
    assert res.summary["solver_info"]["nfree"] == 18
    return res


# solver = "superlu": the static preload takes the condensed solve (one factorisation, Newton on the
# spring deflections); the dense static Newton does not converge on this model from the suspension's
# zero-rate start (the 18-DOF mesh converges with it), see the note in the module docstring
@pytest.mark.parametrize("analysis", [dict(newton_space="condensed", solver="superlu"),
                                      dict(method="craig-bampton", modes=1, solver="superlu")],
                         ids=["condensed", "craig-bampton"])
def test_rigid_fe_hull_reproduces_the_18_dof_ride_model(tmp_path, ride18_run, analysis):
    from hullvib import api

    res = api.run_case(rigid_hull_case(tmp_path, **analysis))
    info = res.summary["solver_info"]
    assert info["nfree"] == 18, info  # every hull node is slaved: the same free DOFs as the 18-DOF model
    assert "condensed" in info["solver"], info
    ref = ride18_run
    assert np.array_equal(res.time, ref.time)
    for name in COLUMNS:
        a, b = np.asarray(res.columns[name]), np.asarray(ref.columns[name])
        scale = np.abs(b).max()
        assert scale > 0, name
        err = np.abs(a - b).max() / scale
        assert err <= 1e-6, (name, err)
