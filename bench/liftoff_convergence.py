"""Time-step convergence of the lift-off bump case: 30 Hz low-passed probe peaks at dt, dt/2, dt/4.

Runs ``cases/tracked_hull/bump_40kmh_liftoff.toml`` (the hull on its running gear over the
100 x 200 mm bump at 40 km/h, trapezoidal rule) at each time step and prints, for the
slewing_ring, torsion_bar_4 and powerpack_mount vertical accelerations, the peak after the
zero-phase 30 Hz low pass (:func:`hullvib.post.filters.lowpass`, the last 2 / cutoff seconds,
the filter's end transient, left out) and its change when dt is halved. The criterion of the
ride studies is a change under 3 %.

Too slow for the test suite (the default hull: ~1.5 min per run at 1 ms on 2 cores); ``--size``
runs a generated mesh instead (0.4 m: ~15 s at 1 ms).

Run: python bench/liftoff_convergence.py [--size 0.4] [--dt 0.001 0.0005 0.00025]
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
HULL = REPO / "cases" / "tracked_hull"
PROBES = ("slewing_ring", "torsion_bar_4", "powerpack_mount")
CUTOFF_HZ = 30.0


def case_folder(size: float | None, folder: Path) -> Path:
    """The case files, on a generated mesh of ``size`` when given (else the repository's hull)."""
    if size is None:
        return HULL
    mesh = folder / "hull.msh"
    subprocess.run([sys.executable, "-m", "hullvib.cli", "mesh", "tracked-hull", "--size", str(size), "--out",
                    str(mesh), "--quiet"], check=True)
    (folder / "hull.toml").write_text(re.sub(r'file = ".*tracked_hull.msh"', 'file = "hull.msh"',
                                             (HULL / "hull.toml").read_text()))
    for name in ("hull_structure.toml", "suspension.toml", "bump_40kmh_liftoff.toml"):
        (folder / name).write_text((HULL / name).read_text())
    return folder


def low_passed_peaks(folder: Path, dt: float) -> tuple[dict, float]:
    from hullvib import api
    from hullvib.post.filters import lowpass

    t0 = time.perf_counter()
    res = api.run_case({"include": "bump_40kmh_liftoff.toml", "analysis": {"dt": dt, "pvd_every": 0}},
                       base_dir=folder)
    seconds = time.perf_counter() - t0
    keep = res.time <= res.time[-1] - 2.0 / CUTOFF_HZ
    peaks = {p: float(np.abs(lowpass(np.asarray(res.columns[f"{p}.az"]), dt, CUTOFF_HZ))[keep].max())
             for p in PROBES}
    return peaks, seconds


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=float, default=None, help="generated hull mesh size (m); default: the case's mesh")
    ap.add_argument("--dt", type=float, nargs="+", default=[1e-3, 5e-4, 2.5e-4])
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = case_folder(args.size, Path(tmp))
        rows = []
        for dt in args.dt:
            peaks, seconds = low_passed_peaks(folder, dt)
            rows.append((dt, peaks))
            print(f"dt = {dt:g} s ({seconds:.0f} s): " + ", ".join(f"{p} {v:.2f}" for p, v in peaks.items()) +
                  " m/s^2", flush=True)
    for (dt_a, a), (dt_b, b) in zip(rows[:-1], rows[1:]):
        change = {p: a[p] / b[p] - 1.0 for p in PROBES}
        verdict = "under 3 %" if all(abs(c) < 0.03 for c in change.values()) else "NOT under 3 %"
        print(f"{dt_a:g} -> {dt_b:g} s: " + ", ".join(f"{p} {100 * c:+.1f} %" for p, c in change.items()) +
              f"  ({verdict})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
