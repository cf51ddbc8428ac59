"""Tracked-vehicle hull model: mesh facts, mesh quality, reproducibility, modal and static runs.

Reference values: the paper "Dynamic analysis of a military-tracked vehicle"
(section 2 and Fig. 2): 2506 nodes / 14,966 DOFs, about 20 t,
bounce 1.2449 Hz (Table 2), track tension 88,000 N. Mass and CG figures are those documented
in docs/vehicle.md for this model.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from hullvib.vehicles import tracked_hull as th
from hullvib.vehicles.mesh_quality import quality_violations, shell_quality

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = os.path.join(ROOT, "cases", "tracked_hull")
SHELL_SETS = ("belly", "roof", "side_left", "side_right", "rear_plate", "bulkhead", "upper_glacis", "lower_glacis")
LINE_SETS = ("torsion_bars", "road_arms", "bushes", "tyres", "brackets", "belly_stiffeners", "roof_stiffeners",
             "frames", "slewing_ring_beams", "track_springs")
NODE_SETS = ("wheel_centres", "wheel_ground", "slewing_ring", "torsion_bar_4", "powerpack_mount", "powerpack_mounts",
             "slewing_ring_nodes", "sprocket_hub_left", "sprocket_hub_right", "sprocket_plate_left",
             "sprocket_plate_right", "track_anchors", "station_1_left", "station_7_right")


@pytest.fixture(scope="module")
def hull():
    return th.build_tracked_hull()


def _hullvib(*args):
    cmd = [sys.executable, "-m", "hullvib.cli", *args]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)


def test_default_mesh_counts_and_sets(hull):
    mesh, info = hull
    # paper: 2506 nodes, 14,966 DOFs; the default mesh size aims at that count, +-20 % accepted
    assert 0.8 * 2500 <= info["nodes"] <= 1.2 * 2500
    assert info["dofs"] == 6 * info["nodes"] == 6 * mesh.n_nodes
    for name in SHELL_SETS:
        assert len(mesh.cells_of(name, "quad")) > 0, name
    for name in LINE_SETS:
        assert len(mesh.cells_of(name, "line")) > 0, name
    for name in NODE_SETS:
        assert len(mesh.node_sets[name]) > 0, name
    for name in ("slewing_ring", "torsion_bar_4", "powerpack_mount", "sprocket_hub_left"):
        assert len(mesh.node_sets[name]) == 1, name
    assert len(mesh.node_sets["wheel_ground"]) == 14
    assert len(mesh.cells_of("torsion_bars", "line")) == 14 * th.BAR_ELEMENTS
    assert set(mesh.cells) == {"quad", "line"}      # quads only, no triangles


def test_suspension_geometry(hull):
    mesh, _ = hull
    P = mesh.points
    stations = th.X_CG_NOMINAL + np.array(th.STATION_OFFSETS)
    for i, xs in enumerate(stations, start=1):
        gl = P[mesh.node_sets[f"station_{i}_left"][0]]
        gr = P[mesh.node_sets[f"station_{i}_right"][0]]
        assert gl[1] == pytest.approx(1.5) and gr[1] == pytest.approx(-1.5)
        assert gr[0] - gl[0] == pytest.approx(th.BAR_SPACING)          # left/right bars offset along x
        assert 0.5 * (gl[0] + gr[0]) == pytest.approx(xs - th.ARM_LENGTH * np.cos(np.radians(th.ARM_ANGLE_DEG)))
    tb4 = P[mesh.node_sets["torsion_bar_4"][0]]
    assert tb4 == pytest.approx([stations[3] - th.BAR_SPACING / 2, 0.0, th.BAR_Z])
    wc = P[mesh.node_sets["wheel_centres"]]
    assert (wc[:, 2] < 0).all()                     # wheel centres below the belly (z = 0)
    assert (wc[:, 0] >= 0).all() and (wc[:, 0] <= th.LENGTH).all()
    ring = P[mesh.node_sets["slewing_ring_nodes"]]
    assert np.hypot(ring[:, 0] - th.TURRET_X, ring[:, 1]) == pytest.approx(th.RING_RADIUS)


def _edge_counts(quads):
    e = np.concatenate([quads[:, [0, 1]], quads[:, [1, 2]], quads[:, [2, 3]], quads[:, [3, 0]]])
    e = np.sort(e, axis=1)
    uniq, count = np.unique(e, axis=0, return_counts=True)
    return uniq, count


def test_mesh_is_conforming(hull):
    """Free shell edges lie only on the openings (turret ring, hatches): no cracks between plates."""
    mesh, _ = hull
    P = mesh.points
    edges, count = _edge_counts(mesh.cells["quad"])
    free = edges[count == 1]
    mid = P[free].mean(axis=1)
    on_ring = np.isclose(mid[:, 2], th.HEIGHT) & (np.hypot(mid[:, 0] - th.TURRET_X, mid[:, 1]) < th.RING_RADIUS + 1e-9)
    (hx0, hx1), (hy0, hy1) = th.DRIVER_HATCH
    on_driver = np.isclose(mid[:, 2], th.HEIGHT) & (mid[:, 0] > hx0 - 1e-9) & (mid[:, 0] < hx1 + 1e-9) \
        & (mid[:, 1] > hy0 - 1e-9) & (mid[:, 1] < hy1 + 1e-9)
    glacis = mesh.nodes_of("upper_glacis")
    on_engine = np.isin(free, glacis).all(axis=1) & (np.abs(mid[:, 1]) < 0.45 + 1e-9) & (mid[:, 2] < th.HEIGHT - 1e-9)
    assert len(free) > 0
    assert (on_ring | on_driver | on_engine).all(), mid[~(on_ring | on_driver | on_engine)][:5]
    assert on_ring.sum() == len(mesh.node_sets["slewing_ring_nodes"])
    # every node of the shells is used; no duplicate (unmerged) hull nodes
    shell_nodes = np.unique(mesh.cells["quad"])
    key = np.round(P[shell_nodes] * 1e6).astype(np.int64)
    assert len(np.unique(key, axis=0)) == len(shell_nodes)


@pytest.mark.parametrize("size", [th.DEFAULT_SIZE, 0.15, 0.1, 0.06])
def test_mesh_quality_limits(size):
    mesh, _ = th.build_tracked_hull(size)
    for name in SHELL_SETS:
        quads = mesh.cells["quad"][mesh.cells_of(name, "quad")]
        q = shell_quality(mesh.points, quads)
        bad = quality_violations(q)
        assert not any(bad.values()), (name, size, bad, {k: (q[k].min(), q[k].max()) for k in q})


def test_shell_quality_reference_shapes():
    # unit square, 2:1 rectangle, 60-degree rhombus, warped square, non-convex quad
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                    [2, 0, 0], [2, 1, 0],
                    [0.5, np.sqrt(3) / 2, 0], [1.5, np.sqrt(3) / 2, 0],
                    [1, 1, 0.2],
                    [0.3, 0.3, 0]], float)
    quads = np.array([[0, 1, 2, 3], [0, 4, 5, 3], [0, 1, 7, 6], [0, 1, 8, 3], [0, 1, 9, 3]])
    q = shell_quality(pts, quads)
    assert q["aspect_ratio"][:3] == pytest.approx([1.0, 2.0, 1.0])
    assert q["min_angle_deg"][:3] == pytest.approx([90.0, 90.0, 60.0])
    assert q["max_angle_deg"][2] == pytest.approx(120.0)
    assert q["jacobian_ratio"][:3] == pytest.approx([1.0, 1.0, 1.0])
    assert q["warping"][:3] == pytest.approx([0.0, 0.0, 0.0], abs=1e-9)
    assert q["warping"][3] > 5.0                # one corner lifted by 0.2 of the side
    assert q["jacobian_ratio"][4] < 0.0             # re-entrant corner at node 9


def test_committed_mesh_is_reproduced(tmp_path):
    out = tmp_path / "tracked_hull.msh"
    info = th.write_tracked_hull_mesh(str(out))
    with open(os.path.join(ROOT, "meshes", "tracked_hull.msh"), "rb") as fh:
        committed = fh.read()
    assert out.read_bytes() == committed
    assert info["nodes"] == th.build_tracked_hull()[1]["nodes"]


def test_mass_and_cg():
    from hullvib.case import load_case
    from hullvib.prepare import prepare

    prep = prepare(load_case(os.path.join(CASES, "modal.toml")))
    mp = prep.massprops
    # docs/vehicle.md: 20,085 kg, CG (3.157, 0.000, 1.022) m; the paper: "about 20 tons"
    assert mp.mass == pytest.approx(20085.0, rel=2e-3)
    assert mp.cg[0] == pytest.approx(th.X_CG_NOMINAL, abs=0.03)
    assert mp.cg == pytest.approx([3.157, 0.0, 1.022], abs=5e-3)
    items = {m["name"]: m["mass"] for m in prep.model.mass_items}
    # paper, Table 1 (kg)
    assert items["turret equipment"] == 2000 and items["turret mechanisms"] == 3000 and items["powerpack"] == 1255
    assert sum(v for k, v in items.items() if k.startswith("track")) == pytest.approx(722.0)
    assert sum(v for k, v in items.items() if k.startswith("fuel")) == pytest.approx(500.0)


@pytest.fixture(scope="module")
def modal_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("hull_modal")
    t0 = time.perf_counter()
    res = _hullvib("run", os.path.join(CASES, "modal.toml"), "--out", str(out), "--quiet")
    wall = time.perf_counter() - t0
    assert res.returncode == 0, res.stderr
    with open(out / "summary.json") as fh:
        summary = json.load(fh)
    with open(out / "modes.csv") as fh:
        rows = list(csv.DictReader(fh))
    return summary, rows, wall


def test_modal_cli(modal_run):
    summary, rows, wall = modal_run
    f = np.array([float(r["frequency_hz"]) for r in rows])
    assert len(f) == 25
    assert (f > 0.1).all()                          # supported model: no zero-frequency mode
    assert np.all(np.diff(f) >= 0)
    kinds = [r["kind"] for r in rows]
    # the first three modes are the suspension (rigid-hull) modes; order in this model: roll, pitch, bounce
    assert set(kinds[:3]) == {"bounce", "pitch", "roll"}
    bounce = f[kinds.index("bounce")]
    assert bounce == pytest.approx(1.2449, rel=0.03)    # paper, Table 2, mode 1
    assert all(r["dominant_set"] for r in rows)
    assert wall < 120.0


def test_static_cli(tmp_path):
    res = _hullvib("run", os.path.join(CASES, "static.toml"), "--out", str(tmp_path), "--quiet")
    assert res.returncode == 0, res.stderr
    with open(tmp_path / "summary.json") as fh:
        s = json.load(fh)
    weight = s["total_mass_kg"] * 9.81
    reaction = np.array(s["total_reaction_force_N"])
    applied = np.array(s["total_applied_force_N"])
    assert reaction[2] == pytest.approx(weight, rel=1e-9)
    assert applied[2] == pytest.approx(-weight, rel=1e-9)
    # track tension 88,000 N on each of the two sprocket hubs, rearward: reacted along +x
    assert reaction[0] == pytest.approx(2 * 88000.0, rel=1e-9)
    assert abs(reaction[1]) < 1e-6 * weight
    # no bound on max_von_mises_Pa: the peak stress sits at a load introduction point (a hub, a
    # lumped-mass link) and has no independent reference; it is not asserted
    # static sag: a mass on springs settles by g / omega^2 (SDOF statics), omega the hull's bounce
    # frequency 1.2475 Hz (modal run of this model): 0.160 m of heave. The largest displacement (the
    # nose) adds the pitch under the track-tension moment and the hull's own bending; the hull is
    # much stiffer than its suspension (its flexibility lowers the bounce frequency by 1.6 % against
    # the rigid-hull estimate, docs/vehicle.md), so both are small against the heave: from the
    # heave to 10 % above it
    heave = 9.81 / (2 * np.pi * 1.2475) ** 2
    assert heave <= s["peak_displacement_m"] <= 1.10 * heave


@pytest.mark.slow
def test_million_dof_mesh_is_fast_and_valid():
    t0 = time.perf_counter()
    mesh, info = th.build_tracked_hull(0.022)
    dt = time.perf_counter() - t0
    assert info["dofs"] > 1_000_000
    assert dt < 30.0
    q = shell_quality(mesh.points, mesh.cells["quad"])
    assert not any(quality_violations(q).values())
    edges, count = _edge_counts(mesh.cells["quad"])
    assert (count <= 4).all()
