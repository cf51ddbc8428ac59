"""Wall time and peak memory of ``hullvib run cases/tracked_hull/modal.toml`` at three mesh sizes.

For each size the hull mesh is generated with ``hullvib.vehicles.tracked_hull`` into a temporary
folder, next to a copy of cases/tracked_hull/model.toml whose mesh file points at it, and the
modal case (25 modes) is run through the real command line in a child process. Peak memory is
the child's maximum resident set size.

Usage::

    python bench/hull_modal.py                 # default mesh, ~150k DOFs, ~1M DOFs
    python bench/hull_modal.py --sizes default 0.06
    python bench/hull_modal.py --sizes default --solvers auto cholespy   # time ratio per backend
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASE_DIR = os.path.join(ROOT, "cases", "tracked_hull")
SIZES = {"default": None, "146k": 0.06, "1M": 0.022}

#: wrapper that runs one command and prints "@@ wall peak_kb returncode" before its output
TIMED_CHILD = r"""
import resource, subprocess, sys, time
t0 = time.perf_counter()
r = subprocess.run(sys.argv[1:], capture_output=True, text=True)
wall = time.perf_counter() - t0
peak_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
sys.stdout.write(f"@@ {wall} {peak_kb} {r.returncode}\n")
sys.stdout.write(r.stdout)
sys.stderr.write(r.stderr)
"""


def copy_hull_cases(folder: str, mesh_path: str, transform=None) -> str:
    """Copy the tracked hull's case files into ``folder`` with every ``[mesh] file`` pointing at
    ``mesh_path``; returns the copy of ``cases/tracked_hull``. The case files include one another
    (modal -> model -> hull; ../apg_blocks.toml), so all are copied with the same layout.
    ``transform(name, text) -> text``, if given, rewrites each file on the way."""
    cases = os.path.dirname(CASE_DIR)
    case_dir = os.path.join(folder, "tracked_hull")
    os.makedirs(case_dir, exist_ok=True)
    for src, dst in [(cases, folder), (CASE_DIR, case_dir)]:
        for name in os.listdir(src):
            if not name.endswith(".toml"):
                continue
            with open(os.path.join(src, name)) as fh:
                text = fh.read()
            text = re.sub(r'(\[mesh\]\s*\nfile\s*=\s*)"[^"]*"', lambda m: m.group(1) + json.dumps(mesh_path), text)
            if transform is not None:
                text = transform(name, text)
            with open(os.path.join(dst, name), "w") as fh:
                fh.write(text)
    return case_dir


def prepare_case(folder: str, size: float | None, solver: str | None = None) -> tuple[str, dict]:
    """Write mesh, model.toml and modal.toml into ``folder``; return the modal case path and mesh counts."""
    from hullvib.vehicles.tracked_hull import DEFAULT_SIZE, write_tracked_hull_mesh

    mesh_path = os.path.join(folder, "tracked_hull.msh")
    t0 = time.perf_counter()
    info = write_tracked_hull_mesh(mesh_path, size=size or DEFAULT_SIZE)
    info["mesh_time_s"] = time.perf_counter() - t0
    case_dir = copy_hull_cases(folder, mesh_path)
    with open(os.path.join(case_dir, "modal.toml")) as fh:
        modal = fh.read()
    if solver is not None:  # [analysis] is the last table of modal.toml
        modal = modal.rstrip("\n") + f"\nsolver = {json.dumps(solver)}\n"
    case = os.path.join(case_dir, "modal.toml")
    with open(case, "w") as fh:
        fh.write(modal)
    return case, info


def run_case(case: str, out: str) -> dict:
    cmd = [sys.executable, "-c", TIMED_CHILD, sys.executable, "-m", "hullvib.cli", "run", case, "--out", out]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    head, _, rest = res.stdout.partition("\n")
    _, wall, peak_kb, rc = head.split()
    if int(rc) != 0:
        raise RuntimeError(f"hullvib failed ({rc}): {res.stderr.strip()[-2000:]}")
    with open(os.path.join(out, "summary.json")) as fh:
        summary = json.load(fh)
    return {"wall_s": float(wall), "peak_rss_mb": int(peak_kb) / 1024.0, "summary": summary, "stdout": rest}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", nargs="+", default=list(SIZES),
                   help="labels (default, 150k, 1M) or element sizes in m")
    p.add_argument("--solvers", nargs="+", default=["auto"], help="analysis.solver values to compare")
    p.add_argument("--json", default=None, help="write the figures to this JSON file")
    args = p.parse_args(argv)
    rows = []
    for label, solver in [(lab, sol) for lab in args.sizes for sol in args.solvers]:
        size = SIZES[label] if label in SIZES else float(label)
        with tempfile.TemporaryDirectory(prefix="hull_bench_") as tmp:
            case, info = prepare_case(tmp, size, None if solver == "auto" else solver)
            r = run_case(case, os.path.join(tmp, "out"))
        s = r["summary"]
        f = s["frequencies_hz"]
        kinds = s.get("kinds", [])
        bounce = f[kinds.index("bounce")] if "bounce" in kinds else float("nan")
        row = {"label": label, "size_m": info["size"], "nodes": info["nodes"], "dofs": s["dofs"],
               "free_dofs": s["free_dofs"], "mesh_time_s": info["mesh_time_s"], "wall_s": r["wall_s"],
               "peak_rss_mb": r["peak_rss_mb"], "timings_s": s.get("timings_s", {}), "bounce_hz": bounce,
               "f1_f25_hz": [f[0], f[-1]], "solver": s.get("solver"), "requested_solver": solver}
        rows.append(row)
        t = row["timings_s"]
        print(f"{label:>8} [{solver}]: size {row['size_m']:.3f} m, {row['nodes']} nodes, {row['dofs']} DOFs "
              f"({row['free_dofs']} free); mesh {row['mesh_time_s']:.1f} s; run {row['wall_s']:.1f} s wall "
              f"(assembly {t.get('assembly', 0):.1f} s, eigen {t.get('eigen', 0):.1f} s, "
              f"sturm {t.get('sturm_check', 0):.1f} s), peak RSS {row['peak_rss_mb']:.0f} MB; "
              f"bounce {bounce:.4f} Hz, f1..f25 {f[0]:.3f}..{f[-1]:.3f} Hz", flush=True)
    base = {r["label"]: r for r in rows if r["requested_solver"] == args.solvers[0]}
    for r in rows:
        if r["requested_solver"] != args.solvers[0]:
            b = base[r["label"]]
            te, tb = r["timings_s"], b["timings_s"]
            print(f"{r['label']:>8}: {r['requested_solver']} / {args.solvers[0]}: wall {r['wall_s'] / b['wall_s']:.2f}, "
                  f"eigen {te.get('eigen', 0) / max(tb.get('eigen', 0), 1e-12):.2f}; max rel frequency difference "
                  f"{max(abs(x / y - 1) for x, y in zip(r['f1_f25_hz'], b['f1_f25_hz'])):.1e} (f1, f25)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
