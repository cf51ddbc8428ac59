"""Benchmark: start-up of the command line on the default hull modal case.

Prints, for ``hullvib run cases/tracked_hull/modal.toml`` (whole process, results into a
temporary folder):

* warm: the median wall time (and CPU time) of ``--repeat`` runs with the kernel cache filled,
  and the stage timings the run reports;
* imports: the wall time of ``import hullvib.cli`` and the import time a modal run spends
  (``python -X importtime``: the sum over top-level imports), with the largest imports;
* ``--first-run``: a run with an empty numba cache (``NUMBA_CACHE_DIR`` set to a new folder:
  every kernel compiled), then ``hullvib warmup`` into that cache and the modal run after it;
* ``--venv``: a fresh virtual environment set up as the README says (``python -m venv``,
  ``pip install -e .``, ``hullvib warmup``; needs the package index, takes minutes), then the
  first and second modal runs in it.

The load average and the machine's speed (:mod:`machine_speed`: memory bandwidth, one core's
matrix-product rate, the cost of a new page) are printed with the figures: on a shared machine
wall times follow them.

Usage::

    python bench/startup.py [--repeat 3] [--first-run] [--venv]
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import machine_speed  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASE = os.path.join(ROOT, "cases", "tracked_hull", "modal.toml")


def timed(cmd: list[str], env: dict | None = None) -> tuple[float, float, str, str]:
    """(wall s, CPU s of the child, stdout, stderr) of one process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc.stdout, proc.stderr


def run_modal(python: str, out: str, env: dict | None = None, quiet: bool = False):
    cmd = [python, "-m", "hullvib.cli", "run", CASE, "--out", out] + (["--quiet"] if quiet else [])
    return timed(cmd, env)


def import_profile(python: str, out: str) -> tuple[float, list[tuple[float, str]]]:
    """Total top-level import time of a modal run (s) and the largest top-level imports."""
    proc = subprocess.run([python, "-X", "importtime", "-m", "hullvib.cli", "run", CASE, "--out", out, "--quiet"],
                          capture_output=True, text=True)
    tops = []
    for line in proc.stderr.splitlines():
        m = re.match(r"import time:\s+\d+ \|\s+(\d+) \|( *)(\S+)", line)
        if m and len(m.group(2)) <= 1:
            tops.append((int(m.group(1)) / 1e6, m.group(3)))
    return sum(t for t, _ in tops), sorted(tops, reverse=True)[:8]


def stage_line(stdout: str) -> str:
    return next((ln for ln in stdout.splitlines() if ln.startswith("timings:")), "")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--first-run", action="store_true", help="also time a run with an empty kernel cache")
    ap.add_argument("--venv", action="store_true", help="also time the first run in a fresh virtual environment")
    args = ap.parse_args()
    py = sys.executable
    print(f"load average at start {os.getloadavg()[0]:.2f}")
    print(machine_speed.line(), flush=True)
    with tempfile.TemporaryDirectory(prefix="hullvib-startup-") as tmp:
        out = os.path.join(tmp, "modal")
        run_modal(py, out, quiet=True)                       # fill caches (kernels, .pyc, page cache)
        walls, cpus, stdout = [], [], ""
        for _ in range(args.repeat):
            wall, cpu, stdout, _ = run_modal(py, out)
            walls.append(wall)
            cpus.append(cpu)
        print(f"warm `hullvib run modal.toml`: median {statistics.median(walls):.2f} s wall "
              f"(runs {', '.join(f'{w:.2f}' for w in walls)}), {statistics.median(cpus):.2f} s CPU")
        print(f"  {stage_line(stdout)}")
        wall, cpu, _, _ = timed([py, "-c", "import hullvib.cli"])
        print(f"`import hullvib.cli` (whole process): {wall:.2f} s wall, {cpu:.2f} s CPU")
        total, largest = import_profile(py, out)
        print(f"imports of a modal run (python -X importtime, top level): {total:.2f} s")
        for seconds, name in largest:
            print(f"  {seconds:6.3f} s  {name}")
        print(f"load average {os.getloadavg()[0]:.2f}")
        print(machine_speed.line(), flush=True)
        if args.first_run:
            env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "numba-cache"))
            wall, cpu, _, err = run_modal(py, out, env=env, quiet=True)
            notice = next((ln for ln in err.splitlines() if "compiling" in ln), "(no notice)")
            print(f"first run, empty kernel cache: {wall:.1f} s wall, {cpu:.1f} s CPU; stderr: {notice}")
            fresh = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "numba-cache-2"))
            wall, cpu, _, _ = timed([py, "-m", "hullvib.cli", "warmup", "--quiet"], env=fresh)
            print(f"`hullvib warmup` into an empty cache: {wall:.1f} s wall, {cpu:.1f} s CPU")
            wall, cpu, _, err = run_modal(py, out, env=fresh, quiet=True)
            print(f"first modal run after warmup: {wall:.2f} s wall, {cpu:.2f} s CPU"
                  f"{'; recompiled: ' + err.strip() if 'compiling' in err else ''}")
            print(f"load average {os.getloadavg()[0]:.2f}")
        if args.venv:
            venv = os.path.join(tmp, "venv")
            subprocess.run([py, "-m", "venv", venv], check=True)
            vpy = os.path.join(venv, "bin", "python")
            t0 = time.perf_counter()
            subprocess.run([vpy, "-m", "pip", "install", "-q", "-e", ROOT], check=True)
            print(f"fresh venv: pip install -e . {time.perf_counter() - t0:.0f} s")
            # the venv runs the same source tree: a cache of its own, so that its kernels are compiled anew
            venv_env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "numba-cache-venv"))
            wall, cpu, _, _ = timed([vpy, "-m", "hullvib.cli", "warmup", "--quiet"], env=venv_env)
            print(f"fresh venv: hullvib warmup {wall:.1f} s wall, {cpu:.1f} s CPU")
            wall, cpu, _, _ = run_modal(vpy, out, env=venv_env, quiet=True)
            print(f"fresh venv, first run: {wall:.1f} s wall, {cpu:.1f} s CPU")
            wall, cpu, _, _ = run_modal(vpy, out, env=venv_env, quiet=True)
            print(f"fresh venv, second run: {wall:.2f} s wall, {cpu:.2f} s CPU")


if __name__ == "__main__":
    main()
