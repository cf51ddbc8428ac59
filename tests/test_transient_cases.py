"""Transient analyses through the case-file path: a plate on springs over a bump, the hull bump case.

Reference for the plate: made rigid (E x 1e4), it is a heave and a pitch oscillator on the four
corner springs, integrated by the independent Newmark recursion of ``conftest.reference_newmark``
(Chopra, *Dynamics of Structures*, Table 5.4.2) with masses and inertias summed by hand from the
lumped masses (``rho t A / 4`` per element node, the equal share of the point mass).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import meshio
import numpy as np
import pytest

from conftest import reference_newmark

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


PLATE_E, PLATE_RHO, PLATE_T, PLATE_MASS, SPRING_KZ = 210e9, 7850.0, 0.01, 400.0, 1e5
BUMP_H, BUMP_L, BUMP_START, SPEED = 0.02, 0.5, 0.5, 10.0 / 3.6
DT, DURATION = 0.002, 1.5


def _plate_on_springs(folder, method: str, modes: int = 0, E: float = PLATE_E) -> str:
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
    path = os.path.join(folder, f"plate_{method}_{E:g}.toml")
    with open(path, "w") as fh:
        fh.write(f"""
title = "plate on springs over a bump ({method})"
[mesh]
file = "plate.inp"
[materials.steel]
E = {E!r}
nu = 0.3
rho = {PLATE_RHO}
[[shells]]
set = "plate"
material = "steel"
thickness = {PLATE_T}
[[springs]]
set = "legs"
stiffness = [2e5, 2e5, {SPRING_KZ}, 0.0, 0.0, 0.0]
[[masses]]
nodes = "plate"
mass = {PLATE_MASS}
distribute = "equal"
[[supports]]
nodes = "ground"
fix = ["ux", "uy", "uz"]
driven = "terrain"
[terrain]
profile = "haversine"
height = {BUMP_H}
length = {BUMP_L}
start = {BUMP_START}
[motion]
speed_kmh = {SPEED * 3.6!r}
[[probes]]
name = "centre"
nodes = "centre"
[[probes]]
name = "edge"
nodes = "edge"
[analysis]
type = "transient"
method = "{method}"
dt = {DT}
duration = {DURATION}
""" + (f"modes = {modes}\n" if modes else ""))
    return path


def _rigid_plate_inertia():
    """(mass, pitch inertia about y through x = 1) of the plate's lumped masses (see below)."""
    x = np.linspace(0.0, 2.0, 9)
    wx = np.full(9, 0.25)
    wx[[0, -1]] = 0.125
    plate_mass = PLATE_RHO * PLATE_T * 1.5 * 2.0
    m_heave = plate_mass + PLATE_MASS
    I_pitch = (PLATE_RHO * PLATE_T * 1.5 * np.sum(wx * (x - 1.0) ** 2) + PLATE_MASS / 63 * 7 * np.sum((x - 1.0) ** 2)
               + PLATE_RHO * PLATE_T**3 / 12 * 3.0)
    return m_heave, I_pitch


def _rigid_plate_reference():
    """Heave z and pitch p (uz = z + p (x - 1)) of the rigid plate; returns t, uz/vz/az at x = 1 and x = 2.

    Lumped masses on the 8 x 6 grid of 0.25 m squares: rho t A / 4 per element node (trapezoidal
    weights 1/2 at the edges in x and y), the point mass shared equally by the 63 nodes, the rotary
    inertia rho t^3 / 12 per area about y. Corner springs kz at x = 0 and x = 2 (x - 1 = -+1), so
    heave and pitch decouple: m z'' + 4 kz z = kz sum(zg), I p'' + 4 kz p = kz sum((x - 1) zg).
    """
    m_heave, I_pitch = _rigid_plate_inertia()
    nsteps = int(round(DURATION / DT))
    t = DT * np.arange(nsteps + 1)

    def ground(s):  # haversine footprint [0, L]
        return np.where((s >= 0) & (s <= BUMP_L), 0.5 * BUMP_H * (1 - np.cos(2 * np.pi * s / BUMP_L)), 0.0)

    s_front = SPEED * t - BUMP_START  # front corners (x = 2) meet the bump first, the rear ones 2 m later
    z_front, z_rear = ground(s_front), ground(s_front - 2.0)
    heave_load = SPRING_KZ * 2.0 * (z_front + z_rear)
    pitch_load = SPRING_KZ * 2.0 * (z_front - z_rear)
    K = np.diag([4 * SPRING_KZ, 4 * SPRING_KZ])
    M = np.diag([m_heave, I_pitch])
    u, v, a = reference_newmark(K, np.zeros((2, 2)), M, DT, nsteps, lambda i: np.array([heave_load[i], pitch_load[i]]),
                                beta=0.3025, gamma=0.6)  # the case defaults
    centre = {"uz": u[:, 0], "vz": v[:, 0], "az": a[:, 0]}
    edge = {"uz": u[:, 0] + u[:, 1], "vz": v[:, 0] + v[:, 1], "az": a[:, 0] + a[:, 1]}
    return t, {"centre": centre, "edge": edge}


@pytest.mark.parametrize("method, modes", [("direct", 0), ("modal", 12)])
def test_rigid_plate_on_springs_matches_heave_pitch_oscillators(tmp_path, method, modes):
    # E x 1e4 puts the first plate-bending mode ~100 x above pitch (6.4 Hz) and heave (4.0 Hz):
    # the flexible part of the response is quasi-static, (f_rigid / f_flex)^2 ~ 1e-4 of it
    case = _plate_on_springs(tmp_path, method, modes=modes, E=PLATE_E * 1e4)
    _run(case, tmp_path / "out")
    h = _history(tmp_path / "out")
    t, ref = _rigid_plate_reference()
    np.testing.assert_allclose(h["time_s"], t, rtol=0, atol=1e-12)
    for probe in ("centre", "edge"):
        for comp in ("uz", "vz", "az"):
            expected = ref[probe][comp]
            scale = np.abs(expected).max()
            assert scale > 0
            err = np.abs(h[f"{probe}.{comp}"] - expected).max() / scale
            assert err < 2e-3, (probe, comp, err)
    if method == "modal":
        # summary.json names the superposed modes; among them are the rigid plate's heave and pitch
        # on the four corner springs, sqrt(4 kz / m) and sqrt(4 kz / I) (the plate's own flexibility
        # lowers them by ~(f_rigid / f_flex)^2 / 2 ~ 1e-4)
        with open(tmp_path / "out" / "summary.json") as fh:
            f = np.array(json.load(fh)["modal_frequencies_hz"])
        m_heave, I_pitch = _rigid_plate_inertia()
        assert f.shape == (modes,) and np.all(np.diff(f) >= 0)
        for omega in (np.sqrt(4 * SPRING_KZ / m_heave), np.sqrt(4 * SPRING_KZ / I_pitch)):
            assert np.abs(f / (omega / (2 * np.pi)) - 1).min() < 1e-3, (omega / (2 * np.pi), f[:4])


def test_direct_and_modal_superposition_agree_on_a_plate(tmp_path):
    """Cross-check of the two methods of the code on the flexible plate (the independent reference
    is the rigid-plate test above): modes up to ~10x the excitation's frequency content reproduce
    the direct solution."""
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
    # model.toml includes hull.toml (which names the mesh and includes hull_structure.toml) and tyres.toml
    for name in ("hull.toml", "hull_structure.toml", "model.toml", "tyres.toml"):
        text = open(os.path.join(ROOT, "cases", "tracked_hull", name)).read()
        (tmp / name).write_text(re.sub(r'file = ".*tracked_hull.msh"', 'file = "hull.msh"', text))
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
        # and then follows the haversine profile H/2 (1 - cos(2 pi s / L)) of the case (H = 0.1 m,
        # L = 0.2 m) at s = v (t - arrival), exactly: the prescribed motion is not integrated
        s = v * (t - arrival)
        profile = np.where((s >= 0) & (s <= 0.2), 0.05 * (1 - np.cos(2 * np.pi * s / 0.2)), 0.0)
        np.testing.assert_allclose(uz, profile, rtol=0, atol=1e-9, err_msg=name)
        if arrival + 0.01 < t[-1]:
            assert uz[(t > arrival + 0.005) & (t < arrival + 0.015)].max() > 0.01, name
    assert summary["first_arrival_s"] == pytest.approx(first)
