"""Transient analyses through the case-file path (issue 6): direct vs modal, the hull bump case."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import meshio
import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _run(case, out, *extra):
    proc = subprocess.run([sys.executable, "-m", "hullvib.cli", "run", str(case), "--out", str(out), "--quiet", *extra],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return json.load(open(os.path.join(out, "summary.json")))


def _history(out):
    with open(os.path.join(out, "history.csv")) as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(os.path.join(out, "history.csv"), delimiter=",", skiprows=1)
    return {h: data[:, i] for i, h in enumerate(header)}


def _plate_on_springs(folder, method: str, modes: int = 0) -> str:
    """A 2 m x 1.5 m steel plate on four corner springs whose ground ends cross a haversine bump."""
    n, m = 8, 6
    x = np.linspace(0, 2.0, n + 1)
    y = np.linspace(-0.75, 0.75, m + 1)
    X, Y = np.meshgrid(x, y, indexing="ij")
    plate = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, 0.3)])
    idx = np.arange(X.size).reshape(n + 1, m + 1)
    quads = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()])
    corners = np.array([idx[0, 0], idx[0, -1], idx[-1, 0], idx[-1, -1]])
    ground = plate[corners] - [0, 0, 0.3]
    pts = np.vstack([plate, ground])
    gids = np.arange(len(plate), len(plate) + 4)
    springs = np.column_stack([gids, corners])
    meshio.Mesh(pts, [("quad", quads), ("line", springs)],
                cell_sets={"plate": [np.arange(len(quads)), np.array([], int)],
                           "legs": [np.array([], int), np.arange(4)]},
                point_sets={"ground": gids, "centre": np.array([idx[n // 2, m // 2]]),
                            "edge": np.array([idx[-1, m // 2]])}).write(os.path.join(folder, "plate.inp"))
    path = os.path.join(folder, f"plate_{method}.toml")
    with open(path, "w") as fh:
        fh.write(f"""
title = "plate on springs over a bump ({method})"
[mesh]
file = "plate.inp"
[materials.steel]
E = 210e9
nu = 0.3
rho = 7850.0
[[shells]]
set = "plate"
material = "steel"
thickness = 0.01
[[springs]]
set = "legs"
stiffness = [2e5, 2e5, 1e5, 0.0, 0.0, 0.0]
[[masses]]
nodes = "plate"
mass = 400.0
distribute = "equal"
[[supports]]
nodes = "ground"
fix = ["ux", "uy", "uz"]
driven = "terrain"
[terrain]
profile = "haversine"
height = 0.02
length = 0.5
start = 0.5
[motion]
speed_kmh = 10.0
[[probes]]
name = "centre"
nodes = "centre"
[[probes]]
name = "edge"
nodes = "edge"
[analysis]
type = "transient"
method = "{method}"
dt = 0.002
duration = 1.5
""" + (f"modes = {modes}\n" if modes else ""))
    return path


def test_direct_and_modal_superposition_agree_on_a_plate(tmp_path):
    # enough modes (all below ~10x the excitation's frequency content) reproduce the direct solution
    direct = _plate_on_springs(tmp_path, "direct")
    modal = _plate_on_springs(tmp_path, "modal", modes=60)
    _run(direct, tmp_path / "d")
    _run(modal, tmp_path / "m")
    hd, hm = _history(tmp_path / "d"), _history(tmp_path / "m")
    for probe in ("centre", "edge"):
        for comp in ("uz", "vz", "az"):
            a, b = hd[f"{probe}.{comp}"], hm[f"{probe}.{comp}"]
            rms = np.sqrt(np.mean(a**2))
            assert rms > 0
            assert np.sqrt(np.mean((a - b) ** 2)) / rms < 0.01, (probe, comp)


@pytest.fixture(scope="module")
def coarse_bump(tmp_path_factory):
    """The hull bump case on a coarser generated mesh (size 0.4 m), run through the CLI."""
    tmp = tmp_path_factory.mktemp("bump")
    mesh = tmp / "hull.msh"
    subprocess.run([sys.executable, "-m", "hullvib.cli", "mesh", "tracked-hull", "--size", "0.4", "--out", str(mesh),
                    "--quiet"], check=True)
    model = open(os.path.join(ROOT, "cases", "tracked_hull", "model.toml")).read()
    model = re.sub(r'file = ".*tracked_hull.msh"', 'file = "hull.msh"', model)
    (tmp / "model.toml").write_text(model)
    bump = open(os.path.join(ROOT, "cases", "tracked_hull", "bump_40kmh.toml")).read()
    bump = bump.replace("duration = 1.8", "duration = 0.9").replace("pvd_every = 20", "pvd_every = 100")
    # one extra probe on each wheel-ground node: its uz must start exactly at its own arrival time
    m = meshio.read(mesh)
    from hullvib.mesh import mesh_from_meshio

    hull = mesh_from_meshio(m)
    ground = hull.nodes_of("wheel_ground")
    for g in ground:
        bump += f'\n[[probes]]\nname = "ground_{g + 1}"\nnode = {g + 1}\n'
    (tmp / "bump.toml").write_text(bump)
    out = tmp / "out"
    summary = _run(tmp / "bump.toml", out)
    return out, summary, hull.points[ground], [f"ground_{g + 1}" for g in ground]


def test_bump_case_writes_all_outputs(coarse_bump):
    out, summary, _, _ = coarse_bump
    for name in ("history.csv", "summary.json", "transient.pvd"):
        assert (out / name).is_file(), name
    for probe in ("slewing_ring", "torsion_bar_4", "powerpack_mount"):
        for q in ("displacement", "acceleration"):
            assert (out / f"{probe}_{q}.png").stat().st_size > 10_000
            assert (out / f"{probe}_{q}_spectrum.png").stat().st_size > 10_000
        st = summary["probe_statistics"][probe]["az"]
        assert st["peak"] > 0 and st["rms"] > 0 and "peak_g" in st and "dominant_frequency_hz" in st
    h = _history(out)
    assert list(h)[:7] == ["time_s", "slewing_ring.ux", "slewing_ring.uy", "slewing_ring.uz", "slewing_ring.rx",
                           "slewing_ring.ry", "slewing_ring.rz"]
    assert "powerpack_mount.arz" in h
    assert summary["nsteps"] == 600 and summary["beta"] == 0.3025 and summary["gamma"] == 0.6


def test_response_starts_at_arrival_times(coarse_bump):
    out, summary, xyz, names = coarse_bump
    h = _history(out)
    t = h["time_s"]
    v = 40.0 / 3.6
    x_front = xyz[:, 0].max()
    first = 1.5 / v
    # nothing moves before the front station reaches the bump
    for probe in ("slewing_ring", "torsion_bar_4", "powerpack_mount"):
        assert np.all(h[f"{probe}.uz"][t < first - 1e-9] == 0.0)
        assert np.abs(h[f"{probe}.uz"][t > first + 0.02]).max() > 1e-5
    # each driven ground node rises exactly when its own station arrives: (start + x_front - x_i) / v
    for (x, _, _), name in zip(xyz, names):
        arrival = (1.5 + x_front - x) / v
        uz = h[f"{name}.uz"]
        assert np.all(uz[t <= arrival - 1e-9] == 0.0), name
        if arrival + 0.01 < t[-1]:
            assert uz[(t > arrival + 0.005) & (t < arrival + 0.015)].max() > 0.01, name
    assert summary["first_arrival_s"] == pytest.approx(first)
