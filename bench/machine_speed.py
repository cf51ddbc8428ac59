"""The machine's speed at the time of a benchmark: memory bandwidth, one core's matrix-product rate
and the cost of touching a new page of memory.

On a shared virtual machine these change by 2-3x within an hour while the load average stays below
one: the host's other tenants share its memory bus, caches and cores, which the guest's load average
does not see. The benchmarks print these figures beside their own at the start and at the end, so
that runs taken at different hours can be compared.

:func:`reference` times two operations whose duration the aims of ``docs/performance.md`` were set
against, on the default hull (``cases/tracked_hull/modal.toml``): cholespy's factorisation of
``K + |sigma| M`` (0.44 s then) and one SuperLU solve with that matrix, symmetric mode with
``MMD_AT_PLUS_A`` (6 ms then). Their ratio to those figures says how much slower or faster the
machine runs than when the aims were set.

Usage::

    python bench/machine_speed.py              # one line
    python bench/machine_speed.py --reference  # and the two reference operations (about 5 s)
"""

from __future__ import annotations

import mmap
import time

import numpy as np

#: sizes of the probes: large enough to leave the caches (copy), short enough to take ~0.2 s in all
COPY_BYTES = 64 * 2**20
GEMM_N = 800
PAGE_BYTES = 32 * 2**20


def _best(f, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def measure() -> dict:
    """``copy_gb_s``: read plus write bandwidth of a 64 MiB array copy (both arrays touched before);
    ``gemm_gflop_s``: a 800 x 800 double-precision matrix product on one BLAS thread;
    ``new_page_us``: wall time per 4 KiB page of the first write to fresh anonymous memory (an
    ``mmap``, so no transparent huge pages unless the system gives them to all memory). Best of
    several runs each."""
    from threadpoolctl import threadpool_limits

    a = np.ones(COPY_BYTES // 8)
    b = np.zeros_like(a)
    t_copy = _best(lambda: np.copyto(b, a), 5)
    x = np.random.default_rng(0).standard_normal((GEMM_N, GEMM_N))
    with threadpool_limits(limits=1, user_api="blas"):
        x @ x
        t_gemm = _best(lambda: x @ x, 3)
    page = mmap.PAGESIZE
    costs = []
    for _ in range(3):
        buf = mmap.mmap(-1, PAGE_BYTES)
        view = np.frombuffer(buf, dtype=np.uint8)
        t0 = time.perf_counter()
        view[::page] = 1                      # one write per page: the first touch of each
        costs.append((time.perf_counter() - t0) / (PAGE_BYTES // page))
        del view
        buf.close()
    return {"copy_gb_s": 2 * COPY_BYTES / t_copy / 1e9, "gemm_gflop_s": 2 * GEMM_N**3 / t_gemm / 1e9,
            "new_page_us": 1e6 * min(costs)}


def line(speed: dict | None = None) -> str:
    """One line for a benchmark's output."""
    s = measure() if speed is None else speed
    return (f"machine now: memory copy {s['copy_gb_s']:.1f} GB/s, matrix product (1 thread) "
            f"{s['gemm_gflop_s']:.1f} GFLOP/s, new 4 KiB page {s['new_page_us']:.2f} us")


#: the reference operations' durations when the aims were set (seconds)
REFERENCE_S = {"cholespy_factor": 0.44, "superlu_solve": 6e-3}


def reference() -> dict:
    """Best-of-five seconds of cholespy's factorisation of the default hull's ``K + |sigma| M``
    and the best of 20 SuperLU solves with it (one BLAS thread), and their ratios to
    :data:`REFERENCE_S` (``slowdown``: their geometric mean; 1 is the speed the aims were set at)."""
    import os
    import sys

    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    from threadpoolctl import threadpool_limits

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    sys.path.insert(0, root)
    import cholespy

    from hullvib.analyses.eigen import default_shift
    from hullvib.case import load_case
    from hullvib.prepare import prepare

    prep = prepare(load_case(os.path.join(root, "cases", "tracked_hull", "modal.toml")))
    K, M = prep.reduction.ff(prep.K), prep.reduction.ff(prep.M)
    A = (K + abs(default_shift(K, M)) * M).tocsc()
    lower = sp.tril(A, format="csc")
    lower.sort_indices()
    indptr, indices = lower.indptr.astype(np.int32), lower.indices.astype(np.int32)
    data = np.ascontiguousarray(lower.data)
    t_chol = _best(lambda: cholespy.CholeskySolverD(A.shape[0], indptr, indices, data, cholespy.MatrixType.CSC), 5)
    with threadpool_limits(limits=1, user_api="blas"):
        lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        b = np.ones(A.shape[0])
        t_solve = _best(lambda: lu.solve(b), 20)
    ratios = [t_chol / REFERENCE_S["cholespy_factor"], t_solve / REFERENCE_S["superlu_solve"]]
    return {"cholespy_factor_s": t_chol, "superlu_solve_s": t_solve, "slowdown": float(np.sqrt(ratios[0] * ratios[1]))}


def reference_line(ref: dict | None = None) -> str:
    r = reference() if ref is None else ref
    return (f"reference operations: cholespy factor {r['cholespy_factor_s']:.2f} s (0.44 s when the aims were set), "
            f"SuperLU solve {1e3 * r['superlu_solve_s']:.1f} ms (6 ms): {r['slowdown']:.1f}x the time then")


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", action="store_true", help="also time the reference operations")
    print(line(), flush=True)
    if ap.parse_args().reference:
        print(reference_line())
