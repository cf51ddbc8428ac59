"""Transient benchmark: the hull bump case (40 km/h) on the default mesh and a finer one.

Runs `hullvib run` on a copy of cases/tracked_hull/bump_40kmh.toml, direct Newmark and modal
superposition (25 modes), for the default mesh (~15k DOF, 1200 steps) and a generated finer
mesh (--size, default 0.075 m ~ 150k DOF), and prints wall time, integration steps per second,
peak memory and the direct/modal speed ratio. Each run is a fresh process.

Run: python bench/transient.py [--sizes default,0.075] [--solver auto]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="default,0.075")
    ap.add_argument("--solver", default="auto")
    ap.add_argument("--modes", type=int, default=25)
    a = ap.parse_args()
    hull_dir = os.path.join(ROOT, "cases", "tracked_hull")
    hull = open(os.path.join(hull_dir, "hull.toml")).read()
    bump = open(os.path.join(hull_dir, "bump_40kmh.toml")).read()
    bump = bump.replace("pvd_every = 20", "pvd_every = 0")
    print(f"{'mesh':>8} {'DOFs':>8} {'method':>7} {'wall s':>7} {'integr s':>8} {'steps/s':>8} {'peak GiB':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        for size in a.sizes.split(","):
            if size == "default":
                mesh = os.path.join(ROOT, "meshes", "tracked_hull.msh")
            else:
                mesh = os.path.join(tmp, f"hull_{size}.msh")
                subprocess.run([sys.executable, "-m", "hullvib.cli", "mesh", "tracked-hull", "--size", size, "--out", mesh,
                                "--quiet"], check=True)
            # model.toml includes hull.toml (its mesh pointed at this size), hull_structure.toml, tyres.toml
            for name in ("model.toml", "hull_structure.toml", "tyres.toml"):
                shutil.copy(os.path.join(hull_dir, name), tmp)
            with open(os.path.join(tmp, "hull.toml"), "w") as fh:
                fh.write(re.sub(r'file = ".*tracked_hull.msh"', f'file = "{mesh}"', hull))
            times = {}
            for method in ("direct", "modal"):
                text = bump.replace('type = "transient"', f'type = "transient"\nmethod = "{method}"\nsolver = "{a.solver}"'
                                    + (f"\nmodes = {a.modes}" if method == "modal" else ""))
                path = os.path.join(tmp, f"bump_{method}.toml")
                with open(path, "w") as fh:
                    fh.write(text)
                out = os.path.join(tmp, f"out_{size}_{method}")
                t0 = time.perf_counter()
                proc = subprocess.run([sys.executable, "-c",
                                       "import resource, sys; from hullvib.cli import main; rc = main(sys.argv[1:]); "
                                       "print('PEAK', resource.getrusage(resource.RUSAGE_SELF).ru_maxrss); sys.exit(rc)",
                                       "run", path, "--out", out, "--quiet"], capture_output=True, text=True)
                wall = time.perf_counter() - t0
                if proc.returncode != 0:
                    print(f"{size:>8} failed: {proc.stderr.strip()}")
                    continue
                peak = int(proc.stdout.split("PEAK")[-1]) / 1024**2
                s = json.load(open(os.path.join(out, "summary.json")))
                integ = s["timings_s"]["integration"]
                times[method] = integ
                print(f"{size:>8} {s['dofs']:>8} {method:>7} {wall:>7.1f} {integ:>8.2f} {s['steps_per_second']:>8.0f} "
                      f"{peak:>8.2f}")
            if len(times) == 2:
                print(f"{'':>8} direct/modal integration time ratio: {times['direct'] / times['modal']:.1f}")
    print(f"load average at the end: {os.getloadavg()[0]:.1f} (2 cores)")


if __name__ == "__main__":
    main()
