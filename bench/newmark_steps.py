"""Benchmark: Newmark time stepping, direct vs modal superposition.

Model: scalar 7-point stencil on an ``n x n x n`` grid with Dirichlet faces (SPD stiffness),
lumped unit mass, Rayleigh damping 2 % at f1 and 10 f1 (f1 = 5 Hz by scaling K), a 0.2 s
haversine pulse of a smooth body load ``sin(pi x) sin(pi y) (1 - z)`` (separable ``S @ g(t)``),
20 random probe DOFs.
Time step 1.5 ms (the hull transient analysis of the project) for 1300 steps.

Each (size, path) runs in its own subprocess so that the peak resident memory
(``ru_maxrss``) is that path's alone. The modal path includes the 25-mode shift-invert
Lanczos solve (reported separately from the stepping rate).

``--hull`` instead measures the tracked-hull bump (cases/tracked_hull/bump_40kmh.toml): the
solve of its effective matrix ``K_eff = K + M / (beta dt^2)`` with each installed backend
(cholespy = CHOLMOD supernodal Cholesky, PARDISO's solve phase on its METIS-ordered L D L^T, SuperLU
in symmetric mode), a single-precision
Cholesky factor with 0-3 steps of iterative refinement in double (error against the double
solve), the whole direct integration with each backend (probe histories against the
cholespy run, relative to their peak), and the modal path (25 modes, or each count of
``--hull-modes``: eigen time, stepping time, displacement and acceleration history error against
the direct run). CPU and wall times are both printed: on a shared
machine the CPU time is the steadier figure.

``--hull-repeat N`` runs only the direct integration with ``method``/``solver`` left to their
defaults, as a user run would, ``N`` times, each in its own process, with the machine probe
(:mod:`machine_speed`) just before each run; it prints each run, then the median and range of the
integration times and their correlation with the probe's memory copy bandwidth. The direct step
is one forward and back substitution with a factor of 2.37M entries (19 MB, read twice a step),
so on a VM whose memory speed changes with its host's other tenants that correlation is the
figure to read beside the median.

Usage::

    python bench/newmark_steps.py                 # 15k and 150k DOFs
    python bench/newmark_steps.py --sizes 15k --steps 300
    python bench/newmark_steps.py --hull [--hull-steps 1000] [--hull-modes 25 100 300 600]
    python bench/newmark_steps.py --hull-repeat 8 [--hull-steps 1000] [--pause 20]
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

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import machine_speed  # noqa: E402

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


ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HULL_BUMP = os.path.join(ROOT, "cases", "tracked_hull", "bump_40kmh.toml")


def _timed(fn, reps: int):
    """(CPU ms, wall ms) per call of ``fn(i)`` over ``reps`` calls, after 20 untimed calls (PARDISO's
    first solves of a factor on two threads are up to twice as slow as the later ones)."""
    for i in range(20):
        fn(i)
    c0, w0 = time.process_time(), time.perf_counter()
    for i in range(reps):
        fn(i)
    return 1e3 * (time.process_time() - c0) / reps, 1e3 * (time.perf_counter() - w0) / reps


def _hull_case(steps: int, **analysis) -> dict:
    import tomllib

    with open(HULL_BUMP, "rb") as fh:
        data = tomllib.load(fh)
    data["include"] = os.path.join(os.path.dirname(HULL_BUMP), data["include"])
    data["analysis"].update(duration=steps * data["analysis"]["dt"], pvd_every=0, **analysis)
    return data


def _run_hull_case(steps: int, **analysis):
    """The hull bump cut to ``steps`` steps with ``analysis`` keys set, run through ``hullvib.api``."""
    from hullvib import api

    return api.run(api.prepare(api.load(_hull_case(steps, **analysis), base_dir=os.path.dirname(HULL_BUMP))))


DISPLACEMENTS = ("ux", "uy", "uz")
ACCELERATIONS = ("ax", "ay", "az")


def _history_error(a: dict, b: dict, quantities=DISPLACEMENTS + ACCELERATIONS) -> float:
    """Largest |a - b| over the probe histories of ``quantities``, relative to each one's peak."""
    worst = 0.0
    for name, x in a.items():
        if name.rsplit(".", 1)[1] in quantities:
            peak = float(np.abs(x).max())
            if peak > 0:
                worst = max(worst, float(np.abs(np.asarray(b[name]) - x).max()) / peak)
    return worst


def hull(steps: int, reps: int = 200, modes=(25,)) -> None:
    """The tracked-hull bump: solves of K_eff by backend and precision, direct runs, the modal path."""
    import cholespy
    import scipy.sparse.linalg as spla

    import hullvib.analyses.newmark as newmark
    from hullvib.linalg import available_solvers, factorize

    captured = {}
    original = newmark.factorize

    def capture(A, solver="auto", **kw):
        captured["K_eff"] = A.tocsc()
        return original(A, solver=solver, **kw)

    newmark.factorize = capture
    runs = {}
    for solver in ["auto"] + [s for s in ("cholespy", "superlu") if s in available_solvers()]:
        c0 = time.process_time()
        res = _run_hull_case(steps, solver=solver)
        runs[solver] = res
        info = res.summary["solver_info"]
        name = f"{solver} ({info['solver']})" if solver == "auto" else solver
        print(f"direct, {name:<16}: {steps} steps, integration {res.timings['integration']:.2f} s wall "
              f"({1e3 * info['loop_seconds'] / steps:.2f} ms/step, factor {info['factor_seconds']:.2f} s); "
              f"run CPU {time.process_time() - c0:.1f} s", flush=True)
    newmark.factorize = original
    A = captured["K_eff"]
    n = A.shape[0]
    rhs = np.random.default_rng(0).standard_normal((8, n))
    print(f"K_eff: {n} DOFs, {A.nnz} non-zeros")
    rows = []
    exact = factorize(A, solver="cholespy" if "cholespy" in available_solvers() else "superlu")
    x_ref = [exact.solve(r) for r in rhs]

    def error(f):
        return max(np.linalg.norm(f.solve(r) - x) / np.linalg.norm(x) for r, x in zip(rhs, x_ref))

    for name in [s for s in ("cholespy", "pardiso", "superlu") if s in available_solvers()]:
        t0 = time.process_time()
        f = factorize(A, solver=name)
        fcpu = time.process_time() - t0
        cpu, wall = _timed(lambda i: f.solve(rhs[i % 8]), reps)
        rows.append((f"{name} (double)", fcpu, cpu, wall, error(f)))
        if name == "pardiso":     # the direct path's factor: Cholesky, solves on both cores
            t0 = time.process_time()
            f = factorize(A, solver="auto", positive_definite=True, reproducible=False)
            fcpu = time.process_time() - t0
            cpu, wall = _timed(lambda i: f.solve(rhs[i % 8]), reps)
            rows.append(("pardiso Cholesky, fast solves (double)", fcpu, cpu, wall, error(f)))
    lower = sp.tril(A, format="csc")
    lower.sort_indices()
    t0 = time.process_time()
    single = cholespy.CholeskySolverF(n, lower.indptr.astype(np.int32), lower.indices.astype(np.int32),
                                      lower.data.astype(np.float32), cholespy.MatrixType.CSC)
    fcpu = time.process_time() - t0

    def solve32(b):
        b32 = np.ascontiguousarray(b, dtype=np.float32)
        x = np.empty_like(b32)
        single.solve(b32, x)
        return x.astype(float)

    for refinements in range(4):
        def refined(b, k=refinements):
            x = solve32(b)
            for _ in range(k):
                x += solve32(b - A @ x)
            return x
        err = max(np.linalg.norm(refined(r) - x) / np.linalg.norm(x) for r, x in zip(rhs, x_ref))
        cpu, wall = _timed(lambda i: refined(rhs[i % 8]), reps)
        rows.append((f"cholespy float32 + {refinements} refinements", fcpu, cpu, wall, err))
    cpu, wall = _timed(lambda i: A @ rhs[i % 8], reps)
    rows.append(("K_eff mat-vec (for scale)", 0.0, cpu, wall, 0.0))
    print(f"{'solve of K_eff':<40} {'factor CPU s':>12} {'CPU ms':>8} {'wall ms':>8} {'rel. error':>10}")
    for name, fcpu, cpu, wall, err in rows:
        print(f"{name:<40} {fcpu:>12.2f} {cpu:>8.2f} {wall:>8.2f} {err:>10.1e}")
    for other in ("auto", "superlu"):
        if other in runs and "cholespy" in runs:
            print(f"direct {other} vs cholespy histories: "
                  f"{_history_error(runs['cholespy'].columns, runs[other].columns):.1e} of peak")
    ref = next(iter(runs.values()))
    for n in modes:
        c0 = time.process_time()
        modal = _run_hull_case(steps, method="modal", modes=n)
        info = modal.summary["solver_info"]
        print(f"modal, {n} modes up to {max(modal.summary['modal_frequencies_hz']):.1f} Hz: eigen "
              f"{modal.timings.get('eigen', float('nan')):.2f} s, stepping {info.get('loop_seconds', float('nan')):.2f} s "
              f"wall, run CPU {time.process_time() - c0:.1f} s; probe histories vs direct (largest difference over "
              f"each one's peak): displacements {_history_error(ref.columns, modal.columns, DISPLACEMENTS):.1e}, "
              f"accelerations {_history_error(ref.columns, modal.columns, ACCELERATIONS):.1e}", flush=True)
    print(f"load average {os.getloadavg()[0]:.2f}")


def hull_direct_once(steps: int) -> dict:
    """One direct integration of the hull bump with the default method and solver (a child process)."""
    res = _run_hull_case(steps)
    info = res.summary["solver_info"]
    return {"integration_s": res.timings["integration"], "solver": info["solver"],
            "factor_s": info["factor_seconds"]}


def hull_repeat(steps: int, repeat: int, pause: float) -> None:
    """``repeat`` direct runs of the hull bump, each in its own process after a machine probe."""
    rows = []
    for i in range(repeat):
        speed = machine_speed.measure()
        out = subprocess.run([sys.executable, __file__, "--hull-once", "--hull-steps", str(steps)],
                             check=True, capture_output=True, text=True).stdout
        rec = json.loads(out.strip().splitlines()[-1])
        rec.update(speed)
        rows.append(rec)
        print(f"run {i + 1}/{repeat}: {steps} steps integrated in {rec['integration_s']:.2f} s "
              f"({rec['solver']}, factor {rec['factor_s']:.2f} s); before it {machine_speed.line(speed)}",
              flush=True)
        if pause and i + 1 < repeat:
            time.sleep(pause)
    t = np.array([r["integration_s"] for r in rows])
    bw = np.array([r["copy_gb_s"] for r in rows])
    corr = float(np.corrcoef(t, bw)[0, 1]) if repeat > 2 and t.std() > 0 and bw.std() > 0 else float("nan")
    under = int(np.count_nonzero(t < 4e-3 * steps))
    print(f"integration of {steps} steps: median {np.median(t):.2f} s, range {t.min():.2f}-{t.max():.2f} s over "
          f"{repeat} runs; under 4 ms a step (4 s for 1000 steps) in {under}; correlation with the probe's "
          f"memory copy bandwidth {corr:+.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hull", action="store_true", help="the tracked-hull bump instead of the grid model")
    ap.add_argument("--hull-steps", type=int, default=1000)
    ap.add_argument("--hull-modes", type=int, nargs="+", default=[25],
                    help="mode counts of the modal runs compared with the direct one")
    ap.add_argument("--hull-repeat", type=int, default=0, metavar="N",
                    help="only the direct integration of the hull bump, N runs in their own processes")
    ap.add_argument("--pause", type=float, default=0.0, help="seconds between the runs of --hull-repeat")
    ap.add_argument("--hull-once", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--sizes", default="15k,150k")
    ap.add_argument("--steps", type=int, default=1300)
    ap.add_argument("--modes", type=int, default=25)
    ap.add_argument("--child", nargs=3, metavar=("SIZE", "PATH", "OUTDIR"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.hull_once:
        print(json.dumps(hull_direct_once(args.hull_steps)))
        return
    if args.hull_repeat:
        hull_repeat(args.hull_steps, args.hull_repeat, args.pause)
        return
    if args.hull:
        print(machine_speed.line(), flush=True)
        hull(args.hull_steps, modes=args.hull_modes)
        print(machine_speed.line())
        return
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
