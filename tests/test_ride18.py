"""18-DOF ride model (Venkatasubramanian, Banerjee & Balamurugan, Procedia Eng. 144, 2016):
the case files against the paper's equations of motion written out here by hand."""

import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import PchipInterpolator
from scipy.linalg import eigh
from scipy.optimize import fsolve

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = os.path.join(ROOT, "cases", "ride18")

# Table 1 of the paper; the seat position (x = -1.0 m behind the CG, y = 0.6 m) and the
# suspension table are this project's choices (fem/vehicles/ride18.py, cases/ride18/model.toml)
MS, IXX, IYY, MW, MSEAT = 30000.0, 95000.0, 85000.0, 216.0, 100.0
X = np.array([3.25, 2.25, 1.25, 0.25, -0.75, -1.75, -2.75] * 2)
Y = np.array([1.5] * 7 + [-1.5] * 7)
XS, YS = -1.0, 0.6
KT, CS, KSEAT, CSEAT, G = 8e6, 2167.0, 25000.0, 100.0, 9.81
TABLE_D = [0.0, 0.03, 0.045, 0.0525, 0.06, 0.0675, 0.075, 0.09, 0.105, 0.12, 0.135, 0.15]
TABLE_F = [0.0, 2845.0, 11845.0, 16622.5, 21400.0, 26177.5, 30955.0, 40510.0, 51760.0, 66760.0, 90760.0, 135760.0]


def hand_operators():
    """q = [z, phi (roll), theta (pitch), z_w1..z_w14, z_seat]; station i moves z + y_i phi - x_i theta.

    Returns the mass matrix, the suspension deflection rows b_i (delta_i = b_i . q =
    z_wi - z_si, compression positive) and the seat deflection row.
    """
    M = np.diag([MS, IXX, IYY] + [MW] * 14 + [MSEAT])
    B = np.zeros((14, 18))
    for i in range(14):
        B[i, 3 + i] = 1.0
        B[i, :3] = [-1.0, -Y[i], X[i]]
    c = np.zeros(18)
    c[17] = 1.0
    c[:3] = [-1.0, -YS, XS]
    return M, B, c


def hand_matrices(ks):
    M, B, c = hand_operators()
    K = ks * B.T @ B + KSEAT * np.outer(c, c)
    K[3:17, 3:17] += KT * np.eye(14)
    C = CS * B.T @ B + CSEAT * np.outer(c, c)
    return M, K, C


def run_cli(case, out):
    proc = subprocess.run([sys.executable, "-m", "hullvib.cli", "run", case, "--out", str(out), "-q"],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    return out


def test_mesh_is_deterministic(tmp_path):
    from hullvib.vehicles.ride18 import write_ride18_mesh

    stats = write_ride18_mesh(str(tmp_path / "a.msh"))
    assert stats == {"nodes": 45, "elements": 29}
    with open(tmp_path / "a.msh", "rb") as fa, open(os.path.join(ROOT, "meshes", "ride18.msh"), "rb") as fb:
        assert fa.read() == fb.read()


@pytest.mark.parametrize("case", ["linear_check.toml", "modal.toml"])
def test_linearised_frequencies_equal_hand_matrices(case, tmp_path):
    # modal.toml linearises the table at the static point, which lies in its 637 kN/m band
    out = run_cli(os.path.join(CASES, case), tmp_path / "out")
    with open(out / "summary.json") as fh:
        s = json.load(fh)
    assert s["free_dofs"] == 18
    f = np.array(s["frequencies_hz"])
    M, K, _ = hand_matrices(637e3)
    ref = np.sqrt(eigh(K, M, eigvals_only=True)) / (2 * np.pi)
    np.testing.assert_allclose(f, ref[: len(f)], rtol=1e-7)
    # the paper's spectral peaks: roll 2.27, bounce 2.64, pitch 3.23 Hz (sec. 4)
    assert abs(ref[0] - 2.27) < 0.06 and abs(ref[2] - 2.64) < 0.01 and abs(ref[3] - 3.23) < 0.03


def _read_history(path):
    with open(path) as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    data = np.array(rows[1:], float)
    return {h: data[:, j] for j, h in enumerate(head)}


SHORT_COURSE = """
include = "{model}"
title = "ride18 short course"

[terrain]
start = {start}
left = {{ profile = "haversine", height = 0.08, length = 2.0, at = 0.0 }}
right = {{ profile = "haversine", height = 0.05, length = 1.5, at = 1.0 }}

[motion]
speed_kmh = 20.0

[analysis]
type = "transient"
dt = 0.0005
duration = 3.0
beta = 0.25
gamma = 0.5

[output]
plots = false
vtk = false
"""


def test_short_course_matches_rk45_of_the_equations(tmp_path):
    v = 20.0 / 3.6
    start = 0.5 * v  # first station on the bumps at t = 0.5 s
    case = tmp_path / "short.toml"
    case.write_text(SHORT_COURSE.format(model=os.path.join(CASES, "model.toml").replace("\\", "/"), start=start))
    hist = _read_history(run_cli(str(case), tmp_path / "out") / "history.csv")
    t = hist["time_s"]

    M, B, c = hand_operators()
    Minv = 1.0 / np.diag(M)
    table = PchipInterpolator(TABLE_D, TABLE_F)
    d0, d1 = float(table(TABLE_D[0], 1)), float(table(TABLE_D[-1], 1))

    def suspension(delta):  # pchip, linear extrapolation with the end slopes
        F = table(np.clip(delta, TABLE_D[0], TABLE_D[-1]))
        return F + np.where(delta < TABLE_D[0], d0 * (delta - TABLE_D[0]), 0.0) \
            + np.where(delta > TABLE_D[-1], d1 * (delta - TABLE_D[-1]), 0.0)

    def ground(tt):  # haversine bumps h = H/2 (1 - cos(2 pi u / L)) under each wheel
        s = v * tt - start - (X.max() - X)
        z, zd = np.zeros(14), np.zeros(14)
        for track, (H, L, at) in ((Y > 0, (0.08, 2.0, 0.0)), (Y < 0, (0.05, 1.5, 1.0))):
            u = s[track] - at
            inside = (u >= 0) & (u < L)
            w = 2 * np.pi / L
            z[track] = np.where(inside, 0.5 * H * (1 - np.cos(w * u)), 0.0)
            zd[track] = np.where(inside, 0.5 * H * w * np.sin(w * u) * v, 0.0)
        return z, zd

    weight = -G * np.diag(M).copy()
    weight[1:3] = 0.0

    def accel(tt, q, qd):
        zg, _ = ground(tt)
        delta, ddelta = B @ q, B @ qd
        f = weight - B.T @ (suspension(delta) + CS * ddelta) - c * (KSEAT * (c @ q) + CSEAT * (c @ qd))
        f[3:17] -= KT * (q[3:17] - zg)
        return Minv * f

    q0 = fsolve(lambda q: accel(0.0, q, np.zeros(18)) / Minv, np.full(18, -0.05), xtol=1e-13)
    sol = solve_ivp(lambda tt, y: np.concatenate([y[18:], accel(tt, y[:18], y[18:])]), (0.0, t[-1]),
                    np.concatenate([q0, np.zeros(18)]), method="RK45", rtol=1e-8, atol=1e-11, t_eval=t)
    assert sol.success
    acc = np.array([accel(tt, y[:18], y[18:]) for tt, y in zip(sol.t, sol.y.T)])
    ref = {"cg.az": acc[:, 0], "cg.arx": acc[:, 1], "cg.ary": acc[:, 2], "seat.az": acc[:, 17]}
    for col, a_ref in ref.items():
        a = hist[col]
        peak, peak_ref = np.abs(a).max(), np.abs(a_ref).max()
        rms, rms_ref = np.sqrt(np.mean(a**2)), np.sqrt(np.mean(a_ref**2))
        assert abs(peak - peak_ref) <= 0.02 * peak_ref, (col, peak, peak_ref)
        assert abs(rms - rms_ref) <= 0.02 * rms_ref, (col, rms, rms_ref)
    np.testing.assert_allclose(hist["cg.uz"] - hist["cg.uz"][0], sol.y[0] - q0[0], atol=2e-4)


# both 25 s APG runs through the CLI (~10 s each: stepping ~1 s, outputs and plots the rest)
def test_apg_cases_run_and_faster_is_rougher(tmp_path):
    rms = {}
    for v in (20, 40):
        out = run_cli(os.path.join(CASES, f"apg_{v}kmh.toml"), tmp_path / f"apg{v}")
        for name in ("history.csv", "summary.json", "ride_accelerations.png", "ride_spectra.png"):
            assert (out / name).is_file(), name
        with open(out / "summary.json") as fh:
            s = json.load(fh)
        ride = s["ride"]
        for sig in ("bounce", "pitch", "roll", "seat"):
            for key in ("peak", "rms", "a_w", "crest_factor", "vdv", "mtvv", "comfort", "peak_frequency_hz"):
                assert key in ride[sig], (sig, key)
        assert s["solver_info"]["method"] == "newmark_nonlinear"
        rms[v] = ride["seat"]["rms"]
    # paper, Fig. 10: seat RMS 2.07 (20 km/h) < 2.37 m/s^2 (40 km/h)
    assert rms[40] > rms[20]
