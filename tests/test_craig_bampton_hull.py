"""Craig-Bampton reduced hull on its nonlinear running gear against the full hull (condensed Newton).

The hull of ``cases/tracked_hull/suspension.toml`` on a coarse generated mesh
(``hullvib mesh tracked-hull --size 0.4``) over the haversine bump of
``bump_40kmh_liftoff.toml`` lowered to BUMP_HEIGHT, which softens the lift-offs (some tyres still
leave the ground), so that the comparison measures the reduction more than the timing of
landings (through a lift-off and landing two nearly equal runs part: the landing instant moves
by a step and excites a different high-frequency response; on the 100 mm bump 60 modes gave
1.8-2.7 % r.m.s. and 120 modes 4-10 %). Blow-off dampers, stops and contacts act on the reduced
model.

Checks, each against the full model (``method = "direct"``, the structure factorised once,
Newton on the element deflections: exact up to the Newton tolerance):

* system frequencies (springs at their start-state tangent): the Rayleigh-Ritz values of the
  reduced model are upper bounds of the full ones (Bathe, *Finite Element Procedures*, 1996,
  sec. 10.3.2) and, with the boundary-inertia residual vectors, within 0.1 % of them for every
  mode below (highest kept fixed-interface frequency) / 1.5;
* probe accelerations (slewing_ring, torsion_bar_4, powerpack_mount, az) after the 30 Hz low
  pass of :func:`hullvib.post.filters.lowpass`: within 2 % r.m.s. and 5 % peak. The low-passed
  content reaches ~45 Hz (gain 1e-2 at 1.5 x the cut-off of the order-4 forward-backward
  filter), so the kept fixed-interface modes must reach above it: N_MODES modes on this mesh
  (25 modes end at 22 Hz: on the 100 mm bump 5-13 % on the peaks, 20-90 % r.m.s.; 60 end at 41.6 Hz).
The last 2 / cutoff seconds (the forward-backward filter's end transient) are left out.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hullvib.post.filters import lowpass

REPO = Path(__file__).resolve().parents[1]
HULL = REPO / "cases" / "tracked_hull"
PROBES = ("slewing_ring", "torsion_bar_4", "powerpack_mount")
BUMP_HEIGHT = 0.03     # m
DURATION = 1.2         # s: the rear station passes the bump at 0.68 s
N_MODES = 80
CUTOFF_HZ = 30.0


def coarse_suspension_folder(folder: Path) -> Path:
    """hull.toml on a size-0.4 mesh, hull_structure.toml, suspension.toml and bump_40kmh_liftoff.toml copied beside it."""
    mesh = folder / "hull.msh"
    subprocess.run([sys.executable, "-m", "hullvib.cli", "mesh", "tracked-hull", "--size", "0.4", "--out", str(mesh),
                    "--quiet"], check=True)
    hull = re.sub(r'file = ".*tracked_hull.msh"', 'file = "hull.msh"', (HULL / "hull.toml").read_text())
    assert 'file = "hull.msh"' in hull
    (folder / "hull.toml").write_text(hull)
    for name in ("hull_structure.toml", "suspension.toml", "bump_40kmh_liftoff.toml"):
        (folder / name).write_text((HULL / name).read_text())
    return folder


def run_bump(folder: Path, **analysis):
    from hullvib import api

    an = dict(duration=DURATION, pvd_every=0, **analysis)
    return api.run_case({"include": "bump_40kmh_liftoff.toml", "terrain": {"height": BUMP_HEIGHT}, "analysis": an},
                        base_dir=folder)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return coarse_suspension_folder(tmp_path_factory.mktemp("cb_hull"))


@pytest.fixture(scope="module")
def runs(folder):
    return run_bump(folder, method="direct"), run_bump(folder, method="craig-bampton", modes=N_MODES)


def test_kept_basis_and_preload_give_the_same_run(folder, runs):
    """Cross-check of the stage memo of ``run_transient`` (a study worker's): a second run that
    takes the basis, the reduced preload and the system-mode report from the memo computes none
    of them, and both reproduce the run without a memo bit for bit; a run at another speed
    reuses the basis."""
    from hullvib import api
    from hullvib.prepare import prepare
    from hullvib.transient import build_transient_setup, run_transient

    kept, computed = {}, []

    def memo(key, compute):
        if key not in kept:
            computed.append(key[0] if len(key) <= 6 else key[6])
            kept[key] = compute()
        return kept[key]

    def case(speed=None):
        an = dict(duration=DURATION, pvd_every=0, method="craig-bampton", modes=N_MODES)
        tables = {"include": "bump_40kmh_liftoff.toml", "terrain": {"height": BUMP_HEIGHT}, "analysis": an}
        if speed is not None:
            tables["motion"] = {"speed_kmh": speed}
        return api.load(tables, base_dir=folder)

    prep = prepare(case())
    first = run_transient(prep, build_transient_setup(prep), memo=memo)
    assert computed == ["craig_bampton_basis", "reduced_static_preload", "system_modes"]
    again = run_transient(prep, build_transient_setup(prep), memo=memo)
    assert len(computed) == 3
    reference = runs[1]
    for probe in PROBES:
        # the same basis, taken from the memo: the same run to the last bit
        np.testing.assert_array_equal(again.columns[f"{probe}.az"], first.columns[f"{probe}.az"])
        # a basis computed again in the process is the same basis (the factorisation keeps the
        # fill-reducing ordering of each sparsity pattern), so the run without a memo is too
        np.testing.assert_array_equal(first.columns[f"{probe}.az"], reference.columns[f"{probe}.az"])
    assert again.summary["craig_bampton"] == first.summary["craig_bampton"]
    faster = prepare(case(speed=30.0))
    run_transient(faster, build_transient_setup(faster), memo=memo)
    assert "craig_bampton_basis" not in computed[3:]


def test_reduced_system_frequencies_within_0p1_percent_below_the_cutoff(runs):
    _, cb = runs
    info = cb.summary["craig_bampton"]
    assert info["fixed_interface_modes"] == N_MODES
    top = max(info["fixed_interface_hz"])
    assert top > 1.5 * CUTOFF_HZ, top  # the kept modes reach above the low-passed band
    cutoff = info["cutoff_hz"]
    assert cutoff == pytest.approx(top / 1.5)
    red, full = np.asarray(info["system_hz_reduced"]), np.asarray(info["system_hz_full"])
    below = full < cutoff
    assert below.sum() >= 10
    assert np.all(red[below] >= full[below] * (1 - 1e-9))   # Rayleigh-Ritz upper bounds
    assert np.all(np.abs(red[below] / full[below] - 1) <= 1e-3), red[below] / full[below] - 1
    assert info["system_hz_max_difference_below_cutoff"] <= 1e-3


def test_reduced_effective_masses_match_the_full_model_below_the_cutoff(runs):
    """Effective masses (phi^T M r)^2 / (phi^T M phi) of the system modes for unit ground motion
    (r the rigid fields: a rigid motion of the supports moves the vehicle rigidly). Below the
    cutoff the reduced modes are the full ones (frequencies to 0.1 %), so their effective masses
    agree to 1 % of the vehicle mass mode by mode, and the vertical ones together hold the
    vehicle's mass: sum_i m_eff,z,i = r_z^T M r_z over all modes (modal completeness), nearly all
    of it in the suspension modes far below the cutoff."""
    _, cb = runs
    info = cb.summary["craig_bampton"]
    assert info["effective_mass_components"][2] == "z_kg"
    full_hz = np.asarray(info["system_hz_full"])
    below = full_hz < info["cutoff_hz"]
    red = np.asarray(info["effective_mass_reduced"])[below]
    full = np.asarray(info["effective_mass_full"])[below]
    mass = cb.case.model["total_mass_kg"]
    assert np.all(np.abs(red[:, :3] - full[:, :3]) <= 1e-2 * mass)
    assert 0.95 * mass <= full[:, 2].sum() <= mass * (1 + 1e-9)
    assert abs(red[:, 2].sum() - full[:, 2].sum()) <= 1e-2 * mass


@pytest.mark.parametrize("probe", PROBES)
def test_low_passed_probe_histories_match_the_full_hull(runs, probe):
    full, cb = runs
    assert np.array_equal(full.time, cb.time)
    dt = float(full.time[1] - full.time[0])
    keep = full.time <= full.time[-1] - 2.0 / CUTOFF_HZ
    a = lowpass(np.asarray(cb.columns[f"{probe}.az"]), dt, CUTOFF_HZ)[keep]
    b = lowpass(np.asarray(full.columns[f"{probe}.az"]), dt, CUTOFF_HZ)[keep]
    rms = np.sqrt(np.mean(b * b))
    assert rms > 0
    assert np.sqrt(np.mean((a - b) ** 2)) <= 0.02 * rms
    assert abs(np.abs(a).max() - np.abs(b).max()) <= 0.05 * np.abs(b).max()


@pytest.mark.slow
def test_default_hull_paper_bump_reduced_against_full():
    """The same checks on the default hull over the paper's 100 x 200 mm bump with lift-off
    (``bump_40kmh_liftoff.toml`` as shipped, 80 fixed-interface modes): a few minutes, so run
    with ``-m slow`` (bench/cb_vs_full_bump.py prints the figures)."""
    from hullvib import api

    def run(**an):
        return api.run_case({"include": "bump_40kmh_liftoff.toml", "analysis": dict(pvd_every=0, **an)},
                            base_dir=HULL)

    full, cb = run(method="direct"), run(method="craig-bampton", modes=80)
    info = cb.summary["craig_bampton"]
    assert info["system_hz_max_difference_below_cutoff"] <= 1e-3
    dt = float(full.time[1] - full.time[0])
    keep = full.time <= full.time[-1] - 2.0 / CUTOFF_HZ
    for probe in PROBES:
        a = lowpass(np.asarray(cb.columns[f"{probe}.az"]), dt, CUTOFF_HZ)[keep]
        b = lowpass(np.asarray(full.columns[f"{probe}.az"]), dt, CUTOFF_HZ)[keep]
        assert np.sqrt(np.mean((a - b) ** 2)) <= 0.02 * np.sqrt(np.mean(b * b)), probe
        assert abs(np.abs(a).max() - np.abs(b).max()) <= 0.05 * np.abs(b).max(), probe
