"""Wall time of the 25 s APG runs of the 18-DOF ride model (target: well under 1 s of
stepping per simulated 10 s at dt = 1 ms). Run: python bench/ride18.py"""

import os
import time

from hullvib.case import load_case
from hullvib.prepare import prepare
from hullvib.transient import build_transient_setup, run_transient

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def timed_transient(case):
    """(prep, setup, result, prepare seconds, run seconds) of a transient case."""
    t0 = time.perf_counter()
    prep = prepare(case)
    setup = build_transient_setup(prep)
    t1 = time.perf_counter()
    res = run_transient(prep, setup)
    return prep, setup, res, t1 - t0, time.perf_counter() - t1


def main():
    for v in (20, 40):
        case = load_case(os.path.join(ROOT, "cases", "ride18", f"apg_{v}kmh.toml"))
        prep, setup, res, t_prep, t_run = timed_transient(case)
        info = res.summary["solver_info"]
        T = res.summary["duration"]
        loop = info["loop_seconds"]
        print(f"apg {v} km/h: {info['nsteps']} steps of {info['dt']:g} s, {T:g} s simulated; "
              f"Newton iterations mean {info['iterations_mean']:.2f} max {info['iterations_max']}")
        print(f"  stepping loop {loop:.3f} s = {10 * loop / T:.3f} s per simulated 10 s "
              f"({info['nsteps'] / loop:.0f} steps/s)")
        print(f"  integration incl. terrain and setup {res.timings.get('integration', t_run):.2f} s, "
              f"prepare {t_prep:.2f} s, total {t_prep + t_run:.2f} s")


if __name__ == "__main__":
    main()
