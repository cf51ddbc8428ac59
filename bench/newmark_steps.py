"""Benchmark: Newmark time stepping, direct vs modal superposition.

Model: scalar 7-point stencil on an ``n x n x n`` grid with Dirichlet faces (SPD stiffness),
lumped unit mass, Rayleigh damping 2 % at f1 and 10 f1 (f1 = 5 Hz by scaling K), a 0.2 s
haversine pulse of a smooth body load ``sin(pi x) sin(pi y) (1 - z)`` (separable ``S @ g(t)``),
20 random probe DOFs.
Time step 1.5 ms (the hull transient analysis of the project) for 1300 steps.

Each (size, path) runs in its own subprocess so that the peak resident memory
(``ru_maxrss``) is that path's alone. The modal path includes the 25-mode shift-invert
Lanczos solve (reported separately from the stepping rate).

Usage::

    python bench/newmark_steps.py                 # 15k and 150k DOFs
    python bench/newmark_steps.py --sizes 15k --steps 300
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np
import scipy.sparse as sp

GRID = {"15k": 25, "150k": 53}  # 25^3 = 15,625 and 53^3 = 148,877 DOFs
F1_HZ = 5.0
DT = 1.5e-3


def grid_model(n: int):
    """K (7-point stencil, f1 = 5 Hz), M = I, damping, separable load and probe matrix."""
    T = sp.diags([-np.ones(n - 1), 2.0 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1])
    I = sp.identity(n)
    L = (sp.kron(sp.kron(T, I), I) + sp.kron(sp.kron(I, T), I) + sp.kron(sp.kron(I, I), T)).tocsr()
    lam_min = 3.0 * (2.0 - 2.0 * math.cos(math.pi / (n + 1)))  # lowest Dirichlet eigenvalue
    K = L * ((2.0 * math.pi * F1_HZ) ** 2 / lam_min)
    nf = n**3
    M = sp.identity(nf, format="csr")
    idx = np.arange(nf).reshape(n, n, n)
    # smooth body load sin(pi x) sin(pi y) (1 - z), total 1 kN (not a single mode)
    s = np.arange(1, n + 1) / (n + 1)
    w = np.einsum("i,j,k->ijk", np.sin(np.pi * s), np.sin(np.pi * s), 1.0 - s).ravel()
    S = sp.csr_matrix((1.0e3 * w / w.sum())[:, None])
    probes = np.random.default_rng(0).choice(nf, 20, replace=False)
    B = sp.csr_matrix((np.ones(20), (np.arange(20), probes)), shape=(20, nf))
    return K, M, S, B


def pulse(t: float) -> np.ndarray:
    Tp = 0.2
    return np.array([0.5 * (1.0 - math.cos(2.0 * math.pi * t / Tp)) if t <= Tp else 0.0])


def child(size: str, path: str, steps: int, nmodes: int, outdir: str) -> dict:
    from hullvib.analyses.damping import rayleigh_damping
    from hullvib.analyses.newmark import newmark_direct
    from hullvib.analyses.newmark_core import NewmarkOptions

    t0 = time.perf_counter()
    K, M, S, B = grid_model(GRID[size])
    C, alpha, beta = rayleigh_damping(K, M, freqs_hz=(F1_HZ, 10 * F1_HZ), ratio=0.02)
    opts = NewmarkOptions(dt=DT, duration=steps * DT)
    rec = dict(size=size, path=path, nfree=K.shape[0], nsteps=steps, build_seconds=time.perf_counter() - t0)
    if path == "direct":
        res = newmark_direct(K, M, C, opts, force=(S, pulse), output_matrix=B)
        rec.update(factor_seconds=res.info["factor_seconds"], solver=res.info["solver"])
    else:
        import scipy.sparse.linalg as spla
        from hullvib.analyses.damping import rayleigh_modal_damping
        from hullvib.analyses.modal_superposition import modal_superposition
        from hullvib.linalg import factorize

        t1 = time.perf_counter()
        lu = factorize(K)  # shift sigma = 0 (K is SPD: Dirichlet faces)
        op = spla.LinearOperator(K.shape, matvec=lu.solve, dtype=float)
        omega2, phi = spla.eigsh(K, k=nmodes, M=M, sigma=0.0, OPinv=op, which="LM")
        rec["eigen_seconds"] = time.perf_counter() - t1
        del lu, op
        # warm-up: load the numba kernel (cache) outside the timed stepping loop
        modal_superposition(np.ones(1), np.ones((1, 1)), NewmarkOptions(dt=DT, duration=2 * DT), M=sp.identity(1))
        res = modal_superposition(omega2, phi, opts, M=M, force=(S, pulse), output_matrix=B,
                                  modal_damping=rayleigh_modal_damping(omega2, alpha, beta))
        rec.update(nmodes=nmodes, f_max_hz=float(np.sqrt(omega2.max()) / (2 * math.pi)),
                   precompute_seconds=res.info["precompute_seconds"])
    rec.update(steps_per_second=res.steps_per_second, loop_seconds=res.info["loop_seconds"],
               total_seconds=time.perf_counter() - t0,
               peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
    np.save(os.path.join(outdir, f"{size}_{path}.npy"), res.outputs["u"])
    return rec


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="15k,150k")
    ap.add_argument("--steps", type=int, default=1300)
    ap.add_argument("--modes", type=int, default=25)
    ap.add_argument("--child", nargs=3, metavar=("SIZE", "PATH", "OUTDIR"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(child(args.child[0], args.child[1], args.steps, args.modes, args.child[2])))
        return
    rows = []
    with tempfile.TemporaryDirectory() as outdir:
        for size in args.sizes.split(","):
            for path in ("direct", "modal"):
                cmd = [sys.executable, __file__, "--child", size, path, outdir,
                       "--steps", str(args.steps), "--modes", str(args.modes)]
                out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
                rec = json.loads(out.strip().splitlines()[-1])
                rows.append(rec)
                print(json.dumps(rec), flush=True)
            ud = np.load(os.path.join(outdir, f"{size}_direct.npy"))
            um = np.load(os.path.join(outdir, f"{size}_modal.npy"))
            d, m = rows[-2], rows[-1]
            print(f"{size}: {d['nfree']} DOFs, {args.steps} steps | direct {d['steps_per_second']:.1f} steps/s "
                  f"(factor {d['factor_seconds']:.1f} s, peak {d['peak_rss_mb']:.0f} MB) | modal "
                  f"{m['nmodes']} modes {m['steps_per_second']:.0f} steps/s (eigen {m['eigen_seconds']:.1f} s, "
                  f"peak {m['peak_rss_mb']:.0f} MB) | stepping ratio modal/direct "
                  f"{m['steps_per_second'] / d['steps_per_second']:.0f}x | end-to-end ratio "
                  f"{d['total_seconds'] / m['total_seconds']:.2f}x | probe RMS diff modal vs direct "
                  f"{np.sqrt(np.mean((um - ud) ** 2)) / np.sqrt(np.mean(ud ** 2)):.2%}", flush=True)


if __name__ == "__main__":
    main()
