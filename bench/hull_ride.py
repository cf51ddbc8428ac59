"""The tracked hull on its running gear: wall times of the nonlinear paths.

(a) direct path (condensed Newton): the lift-off bump case against the linear bump case,
    integration time, per step and their ratio;
(b) Craig-Bampton: the 25 s APG course at 40 km/h (25 000 steps of 1 ms) end to end, split
    into reduction, terrain (wheel-centre paths of all supports at all step times), stepping
    and outputs; model sizes and peak RSS.

Run: python bench/hull_ride.py [--skip-bump] [--skip-apg] [--duration T] [--profile]
"""

import argparse
import cProfile
import os
import pstats
import resource
import tempfile
import time

import numpy as np

from hullvib.case import load_case
from hullvib.post.report import write_transient_outputs
from hullvib.transient import build_transient_setup, prescribed_motion
from ride18 import timed_transient

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run(name, overrides=None):
    case = load_case(os.path.join(ROOT, "cases", "tracked_hull", name))
    if overrides:
        case.data["analysis"].update(overrides)
    prep, setup, res, t_prep, t_run = timed_transient(case)
    return case, prep, setup, res, t_prep, t_run


def bump():
    rows = {}
    for name in ("bump_40kmh.toml", "bump_40kmh_liftoff.toml"):
        _, prep, _, res, t_prep, t_run = run(name)
        integ = res.timings["integration"]
        n = res.summary["nsteps"]
        rows[name] = integ / n
        print(f"{name}: {res.summary['solver_info'].get('nfree')} free DOFs, {n} steps, integration "
              f"{integ:.2f} s = {1e3 * integ / n:.3f} ms/step, prepare {t_prep:.2f} s")
    ratio = rows["bump_40kmh_liftoff.toml"] / rows["bump_40kmh.toml"]
    print(f"lift-off / linear, per step: {ratio:.2f}")


def apg(duration=None, profile=False):
    t0 = time.perf_counter()
    over = {"duration": duration} if duration else None
    prof = cProfile.Profile() if profile else None
    if prof:
        prof.enable()
    case, prep, setup, res, t_prep, t_run = run("apg_40kmh.toml", over)
    # terrain alone: a fresh setup evaluates the wheel paths of all supports at all step times
    fresh = build_transient_setup(prep)
    nt = res.summary["nsteps"] + 1
    t_ter = time.perf_counter()
    motion = prescribed_motion(fresh, int(fresh.driven_dofs.max()) + 1)
    motion(res.summary["dt"] * np.arange(nt))
    t_ter = time.perf_counter() - t_ter
    with tempfile.TemporaryDirectory() as out:
        t_out = time.perf_counter()
        write_transient_outputs(out, res)
        t_out = time.perf_counter() - t_out
    if prof:
        prof.disable()
    total = time.perf_counter() - t0
    tim = res.timings
    info = res.summary["solver_info"]
    cb = res.summary.get("craig_bampton", {})
    print(f"apg 40 km/h, craig-bampton: {res.summary['nsteps']} steps of {res.summary['dt']:g} s")
    print(f"  sizes: {info.get('nfree')} free DOFs, interface "
          f"{cb.get('boundary_dofs')}, modes {cb.get('fixed_interface_modes')}, residual vectors "
          f"{cb.get('residual_vectors')}, reduced {cb.get('reduced_size')}")
    print(f"  prepare {t_prep:.2f} s, reduction {tim.get('reduction', 0):.2f} s, terrain {t_ter:.2f} s, "
          f"integration {tim['integration']:.2f} s (stepping loop {info.get('loop_seconds', float('nan')):.2f} s), "
          f"outputs {t_out:.2f} s")
    print(f"  end to end {total:.2f} s (the terrain is evaluated twice here: once inside the run); "
          f"peak RSS {peak_rss_mb():.0f} MB")
    if prof:
        pstats.Stats(prof).sort_stats("cumulative").print_stats(25)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--skip-bump", action="store_true")
    ap.add_argument("--skip-apg", action="store_true")
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args()
    if not args.skip_bump:
        bump()
    if not args.skip_apg:
        apg(args.duration, args.profile)


if __name__ == "__main__":
    main()
