"""Assembly benchmark: K and M of beam/spring models of 1e5 and 1e6 elements.

Builds a grid of beams (with every 10th element a 2-node spring) through the real
model path (Case -> Model -> assemble_model), times model building and assembly of K and M,
and reports the peak resident memory of each run (each size in its own process).

Run: python bench/assembly.py [n_elements ...]
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time

import numpy as np


def run_one(n_elem: int) -> dict:
    from hullvib.assembly import assemble_model
    from hullvib.case import load_case
    from hullvib.mesh import Mesh
    from hullvib.model import build_model

    nx = int(np.sqrt(n_elem / 2))
    ny = max(int(n_elem / (2 * nx)), 1)
    X, Y = np.meshgrid(np.linspace(0, 10, nx + 1), np.linspace(0, 10, ny + 1), indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    idx = np.arange(X.size).reshape(nx + 1, ny + 1)
    hx = np.column_stack([idx[:-1, :].ravel(), idx[1:, :].ravel()])
    hy = np.column_stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()])
    lines = np.vstack([hx, hy])
    is_spring = np.zeros(len(lines), bool)
    is_spring[::10] = True
    mesh = Mesh(points=pts, cells={"line": lines},
                cell_sets={"beams": {"line": np.flatnonzero(~is_spring)}, "springs": {"line": np.flatnonzero(is_spring)}},
                node_sets={"corner": np.array([0])})
    data = {"mesh": {"file": "in-memory"},
            "materials": {"steel": {"E": 210e9, "nu": 0.3, "rho": 7850.0}},
            "beams": [{"set": "beams", "material": "steel", "section": {"shape": "tube", "d": 0.05, "t": 0.005}}],
            "springs": [{"set": "springs", "stiffness": [1e7] * 6}],
            "analysis": {"type": "modal"}}
    case = load_case(data, name="bench.toml")  # validated, defaults filled
    t0 = time.perf_counter()
    model = build_model(case, mesh)
    t1 = time.perf_counter()
    K, M = assemble_model(model)
    t2 = time.perf_counter()
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2
    return {"elements": int(len(lines)), "nodes": int(len(pts)), "dofs": int(6 * len(pts)), "nnz_K": int(K.nnz),
            "model_s": t1 - t0, "assembly_K_M_s": t2 - t1, "peak_rss_GiB": peak}


def main(argv: list[str]) -> None:
    if len(argv) > 1 and argv[1] == "--one":
        run_one(1000)  # compile / load the numba caches outside the timing
        print(json.dumps(run_one(int(float(argv[2])))))
        return
    sizes = [int(float(a)) for a in argv[1:]] or [100_000, 1_000_000]
    print(f"{'elements':>10} {'DOFs':>10} {'nnz(K)':>12} {'model s':>8} {'K+M s':>8} {'peak GiB':>9}")
    for n in sizes:
        out = subprocess.run([sys.executable, __file__, "--one", str(n)], capture_output=True, text=True, check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        print(f"{r['elements']:>10} {r['dofs']:>10} {r['nnz_K']:>12} {r['model_s']:>8.2f} {r['assembly_K_M_s']:>8.2f} "
              f"{r['peak_rss_GiB']:>9.2f}")


if __name__ == "__main__":
    main(sys.argv)
