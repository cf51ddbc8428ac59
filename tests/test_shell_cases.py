"""Shell benchmarks through the real case-file path (mesh file + TOML + `hullvib run`)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import meshio
import numpy as np
import pytest


def _run(case, out):
    proc = subprocess.run([sys.executable, "-m", "hullvib.cli", "run", str(case), "--out", str(out), "--quiet"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return json.load(open(out / "summary.json"))


def _grid(nx, ny):
    idx = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
    quads = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()])
    return idx, quads


# simply supported square plate (Leissa, Vibration of Plates, NASA SP-160, 1969): a = 10, t = 0.05, E = 200e9, nu = 0.3, rho = 8000
A_PLATE, T_PLATE, E_PLATE, NU_PLATE, RHO_PLATE, N_PLATE = 10.0, 0.05, 200e9, 0.3, 8000.0, 16


def _ss_plate_case(folder, name, cells, cell_set, modes):
    """Write the SS plate mesh (given cells on the 16 x 16 grid's points) and its modal case; return the case path."""
    idx, _ = _grid(N_PLATE, N_PLATE)
    x = np.linspace(0, A_PLATE, N_PLATE + 1)
    X, Y = np.meshgrid(x, x, indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    edge = np.unique(np.concatenate([idx[0], idx[-1], idx[:, 0], idx[:, -1]]))
    meshio.Mesh(pts, cells, cell_sets={"plate": cell_set}, point_sets={"edges": edge}).write(folder / f"{name}.inp")
    path = folder / f"{name}.toml"
    path.write_text(f"""
[mesh]
file = "{name}.inp"
[materials.steel]
E = {E_PLATE}
nu = {NU_PLATE}
rho = {RHO_PLATE}
[[shells]]
set = "plate"
material = "steel"
thickness = {T_PLATE}
[[supports]]
nodes = "edges"
fix = ["ux", "uy", "uz", "rz"]
[analysis]
type = "modal"
modes = {modes}
""")
    return path


def _kirchhoff_hz(count):
    """Kirchhoff closed form f_mn = pi^2 ((m/a)^2 + (n/a)^2) sqrt(D / (rho t)) / (2 pi), lowest ``count``."""
    D = E_PLATE * T_PLATE**3 / (12 * (1 - NU_PLATE**2))
    return sorted(np.pi**2 * ((m / A_PLATE) ** 2 + (k / A_PLATE) ** 2) * np.sqrt(D / (RHO_PLATE * T_PLATE))
                  / (2 * np.pi) for m in range(1, 5) for k in range(1, 5))[:count]


def test_simply_supported_plate_frequencies_via_cli(tmp_path):
    # Kirchhoff closed form (Leissa, Vibration of Plates, NASA SP-160, 1969), 16 x 16 MITC4 mesh
    _, quads = _grid(N_PLATE, N_PLATE)
    case = _ss_plate_case(tmp_path, "plate", [("quad", quads)], [np.arange(len(quads))], 8)
    s = _run(case, tmp_path / "out")
    ref = _kirchhoff_hz(8)
    got = np.array(s["frequencies_hz"])
    assert np.allclose(got, ref, rtol=0.01), (got, ref)
    # multiplicities: (1,2)/(2,1), (1,3)/(3,1), (2,3)/(3,2) are double roots
    for i, j in ((1, 2), (4, 5), (6, 7)):
        assert got[j] == pytest.approx(got[i], rel=1e-6)
    assert s["sturm_check"]["ok"]


def test_scordelis_lo_roof_via_cli(tmp_path):
    # Scordelis-Lo roof (MacNeal & Harder 1985): R = 25, L = 50, 40 deg, t = 0.25, E = 4.32e8, nu = 0,
    # self-weight 90 per unit area, rigid diaphragms; free-edge midside vertical displacement 0.3024.
    # Quarter model 16 x 16: x along the axis (0 = mid-span symmetry, L/2 = diaphragm), phi from the crown.
    R, L, t, n = 25.0, 50.0, 0.25, 16
    idx, quads = _grid(n, n)
    xs = np.linspace(0, L / 2, n + 1)
    ph = np.linspace(0, np.radians(40.0), n + 1)
    Xg, P = np.meshgrid(xs, ph, indexing="ij")
    pts = np.column_stack([Xg.ravel(), R * np.sin(P).ravel(), R * np.cos(P).ravel()])
    sets = {"sym_x": idx[0], "crown": idx[:, 0], "diaphragm": idx[-1], "probe": np.array([idx[0, -1]])}
    meshio.Mesh(pts, [("quad", quads)], cell_sets={"roof": [np.arange(len(quads))]}, point_sets=sets).write(
        tmp_path / "roof.inp")
    g = 9.81
    (tmp_path / "roof.toml").write_text(f"""
[mesh]
file = "roof.inp"
[materials.roof]
E = 4.32e8
nu = 0.0
rho = {90.0 / (t * g)!r}
[[shells]]
set = "roof"
material = "roof"
thickness = {t}
[[supports]]
nodes = "sym_x"
fix = ["ux", "ry", "rz"]
[[supports]]
nodes = "crown"
fix = ["uy", "rx", "rz"]
[[supports]]
nodes = "diaphragm"
fix = ["uy", "uz", "rx"]
[[loads]]
gravity = [0.0, 0.0, {-g}]
[analysis]
type = "static"
""")
    summary = _run(tmp_path / "roof.toml", tmp_path / "out")
    mesh = meshio.read(tmp_path / "out" / "static.vtu")
    w = mesh.point_data["displacement"][idx[0, -1], 2]
    assert -w == pytest.approx(0.3024, rel=0.02)
    # static outputs carry the shell stress resultants as cell data
    assert "von_mises_top" in mesh.cell_data and "M" in mesh.cell_data
    rows = list(csv.DictReader(open(tmp_path / "out" / "reactions.csv")))
    fz = sum(float(r["fz_N"]) for r in rows)
    assert fz == pytest.approx(summary["total_mass_kg"] * g, rel=1e-9)  # reactions balance the self-weight
    # the faceted mesh's area is the arc's area times the chord/arc ratio sin(h/2)/(h/2), h = 40 deg / 16
    h = np.radians(40.0) / n
    assert summary["total_mass_kg"] * g == pytest.approx(90.0 * (L / 2) * R * np.radians(40.0) * np.sin(h / 2) / (h / 2),
                                                         rel=1e-9)


def test_mixed_quad_triangle_plate_via_cli(tmp_path):
    # a Gmsh-style mixed mesh: the simply supported plate above with every second quad split
    # into two DKT triangles; the first 4 Kirchhoff frequencies within 1.5 % (DKT alone is within 1.25 %)
    _, quads = _grid(N_PLATE, N_PLATE)
    split = np.arange(len(quads)) % 2 == 1
    tri = np.vstack([quads[split][:, [0, 1, 2]], quads[split][:, [0, 2, 3]]])
    case = _ss_plate_case(tmp_path, "mixed", [("quad", quads[~split]), ("triangle", tri)],
                          [np.arange((~split).sum()), np.arange(len(tri))], 4)
    s = _run(case, tmp_path / "out")
    assert s["elements"] == {"quad": int((~split).sum()), "tria": len(tri)}
    assert np.allclose(s["frequencies_hz"], _kirchhoff_hz(4), rtol=0.015), (s["frequencies_hz"], _kirchhoff_hz(4))
