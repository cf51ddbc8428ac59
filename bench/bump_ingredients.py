"""The paper's bump on the flexible hull, one running-gear ingredient at a time.

Rows: the paper's linear case (cases/tracked_hull/bump_40kmh.toml), then lift-off tyres (contact
law, gravity preload), the road-wheel envelope, station dampers, track bridging and bump stops
and dampers at every station (the last row is cases/tracked_hull/bump_40kmh_liftoff.toml). Prints raw and low-passed
(30 Hz, zero-phase Butterworth) vertical acceleration peaks at the three probes, in g, as a
Markdown table, and the wheel lift-offs.

    python bench/bump_ingredients.py [--dt 0.001] [--cutoff 30]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HULL = os.path.join(ROOT, "cases", "tracked_hull")
PROBES = ("slewing_ring", "torsion_bar_4", "powerpack_mount")
PAPER_G = {"slewing_ring": 0.511, "torsion_bar_4": 2.29, "powerpack_mount": 2.34}
DAMPER = {"type": "blow_off", "jounce": 8.9e3, "rebound": 17.8e3, "knee_velocity": 0.3, "jounce_after": 1.8e3,
          "rebound_after": 8.9e3}


def base(dt):
    return {
        "include": "hull.toml", "title": "bump ingredients",
        "springs": [{"set": "tyres", "axes": "global", "stiffness": [0.0, 8e6, 0.0, 0.0, 0.0, 0.0]},
                    {"set": "tyres", "dof": "uz", "law": {"type": "contact", "k": 8e6}}],
        "loads": [{"gravity": [0.0, 0.0, -9.81]}],
        "supports": [{"nodes": "wheel_ground", "fix": ["ux", "uy", "uz"], "driven": "terrain"}],
        "terrain": {"profile": "haversine", "height": 0.1, "length": 0.2, "start": 1.5, "tracks": "both"},
        "motion": {"speed_kmh": 40.0},
        "probes": [{"name": p, "nodes": p} for p in PROBES],
        "analysis": {"type": "transient", "dt": dt, "duration": 1.8, "beta": 0.25, "gamma": 0.5},
        "output": {"plots": False, "vtk": False},
    }


def variants(dt):
    rows = []
    c = base(dt)
    rows.append(("+ lift-off (compression-only tyres, gravity preload)", c))
    c = {**c, "terrain": {**c["terrain"], "wheel_radius": 0.32}}
    rows.append(("+ road-wheel envelope (R = 0.32 m)", c))
    c = {**c, "dampers": [{"set": f"struts_station_{i}", "dof": "uz", "law": DAMPER} for i in (1, 2, 6, 7)]}
    rows.append(("+ blow-off dampers at stations 1, 2, 6, 7", c))
    c = {**c, "terrain": {**c["terrain"], "track_bridging": 0.15}}
    rows.append(("+ track bridging (0.15 m)", c))
    c = {**c, "springs": c["springs"] + [{"set": "struts", "dof": "uz",
                                          "law": {"type": "stops", "k": 2e7, "jounce": 0.40, "rebound": 0.05}}]}
    rows.append(("+ bump and rebound stops", c))
    c = {**c, "dampers": [{"set": f"struts_station_{i}", "dof": "uz", "law": DAMPER} for i in range(1, 8)]}
    rows.append(("+ dampers at all seven stations (= bump_40kmh_liftoff.toml)", c))
    return rows


def peaks(result, cutoff):
    from hullvib.post.filters import lowpass

    t = result.time
    dt = float(t[1] - t[0])
    out = {}
    for p in PROBES:
        a = np.asarray(result.columns[f"{p}.az"])
        out[p] = (np.abs(a).max() / 9.80665, np.abs(lowpass(a, dt, cutoff)).max() / 9.80665)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=0.001)
    ap.add_argument("--cutoff", type=float, default=30.0)
    args = ap.parse_args()
    from hullvib.api import run_case

    rows = [("paper's case: linear tyres, no damping (bump_40kmh.toml, beta 0.3025, gamma 0.6, dt 1.5 ms)",
             os.path.join(HULL, "bump_40kmh.toml"))] + variants(args.dt)
    print(f"| run | " + " | ".join(f"{p} raw / {args.cutoff:g} Hz (g)" for p in PROBES) + " | lift-offs | wall (s) |")
    print("| --- | " + " | ".join("---" for _ in PROBES) + " | --- | --- |")
    print("| paper | " + " | ".join(f"{PAPER_G[p]:.3g}" for p in PROBES) + " | | |")
    for label, case in rows:
        t0 = time.perf_counter()
        res = run_case(case, base_dir=HULL) if isinstance(case, dict) else run_case(case)
        wall = time.perf_counter() - t0
        pk = peaks(res, args.cutoff)
        lift = "—"
        if res.elements is not None:
            from hullvib.post.suspension import wheel_statistics

            kinds = np.array(res.elements.spring_kinds)
            cols = np.flatnonzero(kinds == "contact")
            ws = wheel_statistics(res.time, res.elements.force[:, cols], [res.elements.spring_names[i] for i in cols])
            lift = f"{ws['total_liftoffs']} (longest {1e3 * (ws['max_airborne_time'] or 0):.0f} ms)"
        print(f"| {label} | " + " | ".join(f"{pk[p][0]:.3g} / {pk[p][1]:.3g}" for p in PROBES)
              + f" | {lift} | {wall:.0f} |", flush=True)


if __name__ == "__main__":
    main()
