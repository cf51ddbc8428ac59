"""The machine's speed at the time of a benchmark: memory bandwidth, one core's matrix-product rate
and the cost of touching a new page of memory.

On a shared virtual machine these change by 2-3x within an hour while the load average stays below
one: the host's other tenants share its memory bus, caches and cores, which the guest's load average
does not see. The benchmarks print these figures beside their own at the start and at the end, so
that runs taken at different hours can be compared.

Usage::

    python bench/machine_speed.py          # one line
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


if __name__ == "__main__":
    print(line())
