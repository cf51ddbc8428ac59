"""Scale ladder: the tracked hull at about 15k, 150k and 1M DOFs, 25 modes with the Sturm check and
100 steps of the bump, through the real command line.

For each size the hull mesh is written with ``hullvib mesh tracked-hull --size`` (the default mesh
for ``15k``) next to copies of the case files (``bench/hull_modal.py``), then

* ``modal.toml`` (25 modes, Sturm check on) and
* ``bump_40kmh.toml`` cut to 100 steps (``duration = 100 dt``, no field output)

run each in a child process. Wall time is the child's, peak memory its maximum resident set
size (``getrusage(RUSAGE_CHILDREN)`` of a wrapper that runs only that child); the step timings
come from the run's ``summary.json``.

Usage::

    python bench/scale_ladder.py                       # 15k and 146k
    python bench/scale_ladder.py --sizes 1M            # ~1M DOFs (check free memory first)
    python bench/scale_ladder.py --sizes 146k --only modal --solvers auto superlu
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

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hull_modal import TIMED_CHILD, prepare_case  # noqa: E402
import machine_speed  # noqa: E402

SIZES = {"15k": None, "146k": 0.06, "1M": 0.022}
BUMP_STEPS = 100


def _run(case: str, out: str) -> dict:
    cmd = [sys.executable, "-c", TIMED_CHILD, sys.executable, "-m", "hullvib.cli", "run", case, "--out", out, "-q"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    head, _, _ = res.stdout.partition("\n")
    _, wall, peak_kb, rc = head.split()
    if int(rc) != 0:
        return {"error": res.stderr.strip()[-1500:], "wall_s": float(wall), "peak_rss_mb": int(peak_kb) / 1024.0}
    with open(os.path.join(out, "summary.json")) as fh:
        summary = json.load(fh)
    return {"wall_s": float(wall), "peak_rss_mb": int(peak_kb) / 1024.0, "summary": summary}


def _bump_case(case_dir: str, solver: str | None) -> str:
    with open(os.path.join(case_dir, "bump_40kmh.toml")) as fh:
        text = fh.read()
    dt = float(re.search(r"^dt\s*=\s*([0-9.eE+-]+)", text, re.M).group(1))
    text = re.sub(r"^duration\s*=.*$", f"duration = {BUMP_STEPS * dt!r}", text, flags=re.M)
    text = re.sub(r"^pvd_every\s*=.*$", f"pvd_every = {10 * BUMP_STEPS}", text, flags=re.M)
    if solver is not None:
        text = text.rstrip("\n") + f"\nsolver = {json.dumps(solver)}\n"
    path = os.path.join(case_dir, "bump_100_steps.toml")
    with open(path, "w") as fh:
        fh.write(text)
    return path


def _uptime() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "?"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", nargs="+", default=["15k", "146k"], help="labels (15k, 146k, 1M) or element sizes in m")
    p.add_argument("--only", choices=["modal", "bump"], default=None)
    p.add_argument("--solvers", nargs="+", default=["auto"], help="analysis.solver values")
    p.add_argument("--json", default=None, help="append the rows to this JSON-lines file")
    args = p.parse_args(argv)
    print(machine_speed.line(), flush=True)
    print(f"{'size':>6} {'solver':>8} {'run':>6} {'DOFs':>9} {'wall s':>7} {'eigen s':>8} {'sturm s':>8} "
          f"{'integr. s':>9} {'peak RSS':>9}  sturm / notes   [load average]")
    for label in args.sizes:
        size = SIZES[label] if label in SIZES else float(label)
        for solver in args.solvers:
            with tempfile.TemporaryDirectory(prefix="hull_ladder_") as tmp:
                t0 = time.perf_counter()
                case, info = prepare_case(tmp, size, None if solver == "auto" else solver)
                mesh_s = time.perf_counter() - t0
                runs = []
                if args.only in (None, "modal"):
                    runs.append(("modal", case))
                if args.only in (None, "bump"):
                    runs.append(("bump", _bump_case(os.path.dirname(case), None if solver == "auto" else solver)))
                for kind, path in runs:
                    load = _uptime()
                    r = _run(path, os.path.join(tmp, "out_" + kind))
                    row = {"label": label, "size_m": info["size"], "dofs": info["dofs"], "solver": solver,
                           "run": kind, "mesh_s": mesh_s, "load_before": load, "load_after": _uptime(), **r}
                    if "error" in r:
                        print(f"{label:>6} {solver:>8} {kind:>6} {info['dofs']:>9} {r['wall_s']:>7.1f} failed: "
                              f"{r['error'][-300:]}", flush=True)
                    else:
                        s = r["summary"]
                        t = s.get("timings_s", {})
                        sc = s.get("sturm_check") or {}
                        note = sc.get("message", "") if kind == "modal" else f"{s.get('steps', '')} steps"
                        print(f"{label:>6} {solver:>8} {kind:>6} {s.get('free_dofs', info['dofs']):>9} "
                              f"{r['wall_s']:>7.1f} {t.get('eigen', float('nan')):>8.2f} "
                              f"{t.get('sturm_check', float('nan')):>8.2f} {t.get('integration', float('nan')):>9.2f} "
                              f"{r['peak_rss_mb'] / 1024:>7.2f} G  {note}   [{load} -> {row['load_after']}]",
                              flush=True)
                        row["timings_s"] = t
                        row.pop("summary")
                    if args.json:
                        with open(args.json, "a") as fh:
                            fh.write(json.dumps(row) + "\n")
    print(machine_speed.line())
    return 0


if __name__ == "__main__":
    sys.exit(main())
