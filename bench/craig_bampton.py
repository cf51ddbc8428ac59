"""Craig-Bampton reduction of the default tracked hull against its full modal solution.

The free-DOF matrices ``K_ff``, ``M_ff`` of cases/tracked_hull/modal.toml come from the public
stage objects (``hullvib.api.prepare``). Boundary DOFs: the free ``uy``, ``uz`` of the nodes of
set ``wheel_centres`` (where the tyres couple the hull to the ground) and the free ``uz`` of
the strut hull ends ``station_{i}_{left|right}_hull`` (where dampers and bump stops act).

Printed: build time, basis size r, and the frequencies of the reduced system against the
first 40 of the full model (ARPACK shift-invert on ``K_ff``, ``M_ff``), with the modes below
(highest fixed-interface frequency) / 1.5 marked; once for the plain basis and once with the
boundary-inertia residual vectors.

Usage::

    python bench/craig_bampton.py [--modes 25] [--full 40]
"""

from __future__ import annotations

import argparse
import os
import re
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASE = os.path.join(ROOT, "cases", "tracked_hull", "modal.toml")


def hull_boundary(prep) -> tuple[np.ndarray, list[str]]:
    """Free-DOF indices of the wheel centres (uy, uz) and strut hull ends (uz), with their names."""
    sets = prep.mesh.node_sets
    full = [6 * sets["wheel_centres"][:, None] + np.array([1, 2])[None, :]]
    hull_ends = sorted(name for name in sets if re.fullmatch(r"station_\d+_(left|right)_hull", name))
    full.append(np.concatenate([6 * sets[name] + 2 for name in hull_ends]))
    full_dofs = np.unique(np.concatenate([f.ravel() for f in full]))
    free = prep.reduction.free
    pos = np.searchsorted(free, full_dofs)
    is_free = (pos < free.size) & (free[np.minimum(pos, free.size - 1)] == full_dofs)
    return pos[is_free], [prep.model.dof_name(int(d)) for d in full_dofs[~is_free]]


def report(label: str, cb, f_full: np.ndarray, seconds: float) -> None:
    f_red = cb.frequencies_hz
    f_cut = cb.fixed_interface_hz[-1] / 1.5
    n = min(f_full.size, f_red.size)
    err = (f_red[:n] - f_full[:n]) / np.where(f_full[:n] > 0.0, f_full[:n], 1.0)
    below = f_full[:n] < f_cut
    print(f"\n{label}: build {seconds:.2f} s, r = {cb.r} ({cb.n_modes} fixed-interface modes, "
          f"{cb.boundary.size} boundary DOFs, {cb.n_residual} residual vectors, {cb.n_dropped} dropped)")
    print(f"  highest fixed-interface frequency {cb.fixed_interface_hz[-1]:.3f} Hz, / 1.5 = {f_cut:.3f} Hz")
    print("  mode   full Hz    reduced Hz   rel. error   below cut-off/1.5")
    for j in range(n):
        print(f"  {j + 1:4d} {f_full[j]:10.4f} {f_red[j]:12.4f} {err[j]:12.3e}   {'yes' if below[j] else ''}")
    if below.any():
        print(f"  modes below cut-off/1.5: {int(below.sum())}, max rel. error {np.abs(err[below]).max():.3e}, "
              f"min signed error {err[below].min():.3e} (Rayleigh-Ritz: >= 0)")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modes", type=int, default=25, help="fixed-interface modes (default 25)")
    ap.add_argument("--full", type=int, default=40, help="full-model modes to compare (default 40)")
    args = ap.parse_args(argv)

    from hullvib import api
    from hullvib.analyses.craig_bampton import craig_bampton
    from hullvib.analyses.eigen import eigen_arpack

    t0 = time.perf_counter()
    prep = api.prepare(api.load(CASE))
    K = prep.reduction.ff(prep.K)
    M = prep.reduction.ff(prep.M)
    print(f"tracked hull: {K.shape[0]} free DOFs, prepared in {time.perf_counter() - t0:.1f} s")
    boundary, not_free = hull_boundary(prep)
    print(f"boundary: {boundary.size} free DOFs" + (f" (not free, left out: {', '.join(not_free)})" if not_free else ""))

    t0 = time.perf_counter()
    w2_full, _ = eigen_arpack(K, M, args.full)
    print(f"full model: {args.full} modes by ARPACK in {time.perf_counter() - t0:.2f} s")
    f_full = np.sqrt(np.maximum(w2_full, 0.0)) / (2.0 * np.pi)

    for label, inertia in (("Craig-Bampton", False), ("Craig-Bampton + boundary-inertia residual vectors", True)):
        t0 = time.perf_counter()
        cb = craig_bampton(K, M, boundary, args.modes, boundary_inertia=inertia)
        seconds = time.perf_counter() - t0
        report(label, cb, f_full, seconds)
        mb = cb.T.nbytes / 2**20
        print(f"  basis T: {cb.T.shape[0]} x {cb.T.shape[1]} float64 = {mb:.1f} MiB")


if __name__ == "__main__":
    main()
