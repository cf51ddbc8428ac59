"""Modal benchmark: 25 modes of simply supported steel plates of ~15k, ~150k (and ~1M) DOF.

For each size, method (ARPACK shift-invert, subspace iteration) and available
factorisation backend, runs the real pipeline (mesh file -> case -> assembly -> eigen ->
Sturm check) in a fresh process and prints seconds per stage, peak memory and the
subspace/ARPACK time ratio.

Run: python bench/modal.py [--sizes 15000,150000,1000000] [--methods arpack,subspace]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np


def plate_case(folder: str, ndof: int) -> str:
    import meshio

    n = max(int(np.sqrt(ndof / 6.0)) - 1, 4)
    x = np.linspace(0.0, 10.0, n + 1)
    X, Y = np.meshgrid(x, 0.7 * x, indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    idx = np.arange(X.size).reshape(n + 1, n + 1)
    quads = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()])
    edge = np.unique(np.concatenate([idx[0], idx[-1], idx[:, 0], idx[:, -1]]))
    meshio.Mesh(pts, [("quad", quads)], cell_sets={"plate": [np.arange(len(quads))]},
                point_sets={"edges": edge}).write(os.path.join(folder, "plate.inp"))
    path = os.path.join(folder, "plate.toml")
    with open(path, "w") as fh:
        fh.write("""[mesh]
file = "plate.inp"
[materials.steel]
E = 210e9
nu = 0.3
rho = 7850.0
[[shells]]
set = "plate"
material = "steel"
thickness = 0.02
[[supports]]
nodes = "edges"
fix = ["ux", "uy", "uz", "rz"]
[analysis]
type = "modal"
modes = 25
""")
    return path


def run_one(path: str, method: str, solver: str) -> dict:
    from hullvib.case import load_case
    from hullvib.analyses.modal import run_modal
    from hullvib.prepare import prepare

    case = load_case(path)
    case.data["analysis"]["method"] = method
    case.data["analysis"]["solver"] = solver
    t0 = time.perf_counter()
    prep = prepare(case)
    res = run_modal(prep)
    total = time.perf_counter() - t0
    return {"dofs": prep.model.ndof, "free": prep.reduction.nf, "method": method, "solver": solver,
            "total_s": total, "timings": dict(res.timings), "f1_hz": float(res.frequencies_hz[0]),
            "f25_hz": float(res.frequencies_hz[-1]), "sturm_ok": res.summary["sturm_check"]["ok"],
            "peak_rss_GiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="15000,150000")
    ap.add_argument("--methods", default="arpack,subspace")
    ap.add_argument("--one", nargs=3, metavar=("CASE", "METHOD", "SOLVER"))
    a = ap.parse_args()
    if a.one:
        print(json.dumps(run_one(*a.one)))
        return
    from hullvib.linalg import available_solvers

    print(f"{'DOFs':>9} {'method':>9} {'solver':>8} {'assembly':>9} {'eigen':>8} {'sturm':>7} {'total':>8} "
          f"{'peak GiB':>8} {'f1 Hz':>9} {'f25 Hz':>9}")
    with tempfile.TemporaryDirectory() as tmp:
        for size in [int(float(s)) for s in a.sizes.split(",")]:
            folder = os.path.join(tmp, str(size))
            os.makedirs(folder)
            path = plate_case(folder, size)
            times = {}
            for solver in available_solvers():
                for method in a.methods.split(","):
                    out = subprocess.run([sys.executable, __file__, "--one", path, method, solver],
                                         capture_output=True, text=True)
                    if out.returncode != 0:
                        print(f"{size:>9} {method:>9} {solver:>8} failed: {out.stderr.strip().splitlines()[-1]}")
                        continue
                    r = json.loads(out.stdout.strip().splitlines()[-1])
                    t = r["timings"]
                    times[(method, solver)] = t["eigen"]
                    print(f"{r['dofs']:>9} {method:>9} {solver:>8} {t['assembly']:>9.2f} {t['eigen']:>8.2f} "
                          f"{t.get('sturm_check', 0):>7.2f} {r['total_s']:>8.2f} {r['peak_rss_GiB']:>8.2f} "
                          f"{r['f1_hz']:>9.4f} {r['f25_hz']:>9.4f}")
            for solver in available_solvers():
                if ("arpack", solver) in times and ("subspace", solver) in times:
                    print(f"{'':>9} subspace/ARPACK eigen time ratio ({solver}): "
                          f"{times[('subspace', solver)] / times[('arpack', solver)]:.2f}")


if __name__ == "__main__":
    main()
