"""Wheel lift-off and landing: a quarter car whose wheel leaves the ground over a bump, against an
event-located ODE integration written here.

Model (vertical only): ground point g(t) driven by the terrain; wheel m_w on a compression-only
tyre of rate k_t (no tension: the wheel flies when the tyre would be pulled); body m_b on a
linear spring k_s and damper c_s to the wheel; gravity; start at static equilibrium.

Reference: scipy's solve_ivp (DOP853, rtol 1e-10) on the two smooth regimes (in contact, airborne)
with the switch located by its event function, the tyre deflection g - z_w = 0. Lift-off and
landing times are event roots, so the reference has no step-size error at the switches.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import run_cli, write_case, write_mesh

MW, MB = 50.0, 400.0            # kg
KT, KS, CS = 2.0e5, 2.0e4, 1.0e3  # N/m, N/m, N s/m
G = 9.81
H, L, X0, V = 0.08, 0.5, 1.0, 36.0 / 3.6   # haversine bump: height, length, start, speed (m/s)
Z_W0, Z_B0 = 0.3, 0.6           # wheel and body node heights in the mesh


def ground(t):
    """Haversine bump h = H/2 (1 - cos(2 pi s / L)) on [0, L] at s = V t - X0; height, velocity."""
    s = V * t - X0
    inside = (s > 0) & (s < L)
    w = 2 * np.pi / L
    h = np.where(inside, 0.5 * H * (1 - np.cos(w * s)), 0.0)
    hd = np.where(inside, 0.5 * H * w * V * np.sin(w * s), 0.0)
    return h, hd


def reference(t_end):
    """Event-located integration; returns a dense solution and the switch times."""
    # static equilibrium (displacements from the mesh position, z up)
    zb_s = -(MB + MW) * G / KT - MB * G / KS
    zw_s = -(MB + MW) * G / KT

    def rhs(t, y, contact):
        zw, zb, vw, vb = y
        h, _ = ground(t)
        ft = KT * (h - zw) if contact else 0.0
        fs = KS * (zb - zw) + CS * (vb - vw)
        return [vw, vb, (ft + fs) / MW - G, -fs / MB - G]

    def tyre_deflection(t, y, contact):
        return ground(t)[0] - y[0]

    t0, y0, contact = 0.0, [zw_s, zb_s, 0.0, 0.0], True
    pieces, switches = [], []
    while t0 < t_end:
        def ev(t, y, contact):
            return tyre_deflection(t, y, contact)

        ev.terminal = True
        ev.direction = -1 if contact else 1
        sol = solve_ivp(rhs, (t0, t_end), y0, method="DOP853", rtol=1e-10, atol=1e-12, args=(contact,),
                        events=ev, dense_output=True, max_step=1e-3)
        pieces.append((t0, sol.t[-1], sol.sol))
        if sol.status == 1:
            t0, y0 = sol.t_events[0][0], sol.y_events[0][0]
            switches.append(t0)
            contact = not contact
            t0 += 1e-12
        else:
            break

    def evaluate(t):
        out = np.empty((4, len(t)))
        for a, b, f in pieces:
            sel = (t >= a - 1e-12) & (t <= b + 1e-12)
            out[:, sel] = f(t[sel])
        return out

    return evaluate, switches


def quarter_car_case(folder, dt):
    # tyre cell (wheel, ground): deflection = u_ground - u_wheel, compression positive
    pts = [[0, 0, 0.0], [0, 0, Z_W0], [0, 0, Z_B0]]
    mesh = write_mesh(folder / "qc.msh", pts, {"line": [[1, 0], [2, 1]]},
                      {"tyre": {"line": [0]}, "suspension": {"line": [1]}},
                      {"ground": [0], "wheel": [1], "body": [2]})
    return write_case(folder / "qc.toml", f"""
title = "quarter car, compression-only tyre"
[mesh]
file = "{mesh.name}"
[[masses]]
nodes = "wheel"
mass = {MW}
[[masses]]
nodes = "body"
mass = {MB}
[[springs]]
set = "tyre"
dof = "uz"
law = {{ type = "table", interpolation = "linear", deflection = [-1.0, 0.0, 1.0], force = [0.0, 0.0, {KT}] }}
[[springs]]
set = "suspension"
stiffness = [0, 0, {KS}, 0, 0, 0]
[[dampers]]
set = "suspension"
damping = [0, 0, {CS}, 0, 0, 0]
[[supports]]
nodes = "wheel"
fix = ["ux", "uy", "rx", "ry", "rz"]
[[supports]]
nodes = "body"
fix = ["ux", "uy", "rx", "ry", "rz"]
[[supports]]
nodes = "ground"
fix = "all"
driven = "terrain"
[[loads]]
gravity = [0.0, 0.0, -9.81]
[terrain]
profile = "haversine"
height = {H}
length = {L}
start = {X0}
[motion]
speed_kmh = {V * 3.6}
[[probes]]
name = "wheel"
nodes = "wheel"
[[probes]]
name = "body"
nodes = "body"
[analysis]
type = "transient"
dt = {dt}
duration = 0.6
beta = 0.25
gamma = 0.5
static_preload = true
""")


def read_history(folder):
    with open(folder / "history.csv") as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    data = np.array(rows[1:], float)
    return {h: data[:, j] for j, h in enumerate(head)}


@pytest.fixture(scope="module")
def liftoff_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("qc")
    dt = 2.5e-4
    case = quarter_car_case(folder, dt)
    proc = run_cli("run", case, "--out", folder / "out", "-q")
    assert proc.returncode == 0, proc.stderr
    return dt, read_history(folder / "out")


def test_quarter_car_lifts_off_and_lands_as_the_event_located_reference(liftoff_run):
    dt, h = liftoff_run
    t = h["time_s"]
    ref, switches = reference(t[-1])
    assert len(switches) >= 2, "the reference wheel must leave the ground and land again"
    y = ref(t)
    zw, zb = h["wheel.uz"], h["body.uz"]
    # peaks of the response about the static position, to 1 % (trapezoidal rule, O(dt^2) error;
    # at 40 steps across the shortest contact period it is far below 1 %)
    for name, sim, r in (("wheel", zw, y[0]), ("body", zb, y[1])):
        r0, s0 = r - r[0], sim - sim[0]
        assert abs(np.abs(s0).max() - np.abs(r0).max()) <= 0.01 * np.abs(r0).max(), name
    # lift-off and landing: the tyre deflection changes sign within one step of the event roots
    gh, _ = ground(t)
    in_contact = gh - zw >= 0.0
    changes = t[1:][in_contact[1:] != in_contact[:-1]]
    assert len(changes) == len(switches), (changes, switches)
    assert np.all(np.abs(changes - np.asarray(switches)) <= dt * 1.0001), (changes, switches)
