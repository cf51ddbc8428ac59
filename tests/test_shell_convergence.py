"""Mesh convergence of the MITC4 shell toward published / closed-form references.

The problems are defined once, in bench/shell_benchmarks.py (which also writes the tables
of docs/elements.md); the roof and the plates run through the case-file path.
"""

import importlib.util
import os

import numpy as np
import pytest

_PATH = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "bench", "shell_benchmarks.py")
_spec = importlib.util.spec_from_file_location("shell_benchmarks", _PATH)
sb = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(sb)


def test_mindlin_reference_matches_published_nondimensional_values():
    # Mindlin (kappa = 5/6) SS square plate, t/a = 0.1, nu = 0.3: omega t sqrt(rho/G) =
    # 0.0930, 0.2219, 0.3406, 0.4149 for (1,1), (1,2), (2,2), (1,3) (Srinivas, Rao & Rao,
    # J. Sound Vib. 12, 1970, Mindlin column); the Kirchhoff limit for t -> 0.
    t = 1.0
    f, mn = sb.mindlin_ss_plate(t, 6)
    G = sb.PLATE["E"] / (2 * (1 + sb.PLATE["nu"]))
    nondim = 2 * np.pi * np.array(f) * t * np.sqrt(sb.PLATE["rho"] / G)
    assert mn[:6] == [(1, 1), (1, 2), (2, 1), (2, 2), (1, 3), (3, 1)]
    assert np.allclose(nondim[[0, 1, 3, 4]], [0.0930, 0.2219, 0.3406, 0.4149], atol=6e-5)
    thin, _ = sb.mindlin_ss_plate(1e-4, 6)
    kirchhoff, _ = sb.kirchhoff_ss_plate(1e-4, 6)
    assert np.allclose(thin, kirchhoff, rtol=1e-6)


def _thick_plate_errors(meshes):
    ref, _ = sb.mindlin_ss_plate(1.0, 6)
    return {n: np.abs(sb.ss_plate_frequencies(n, 1.0, 6, hard=True) / ref - 1) for n in meshes}


def test_thick_plate_converges_to_mindlin():
    # a = 10, t = 1 (t/a = 0.1), hard simple support, case path. Tolerance: every one of the
    # first 6 modes within 1.2 % of Mindlin on 16x16 (measured: worst (2,2) -1.08 %), and the
    # error shrinks at least 2.5x from 8x8 (MITC4 frequency errors are O(h^2), i.e. ~4x).
    err = _thick_plate_errors((8, 16))
    assert np.all(err[16] < 0.012), err[16]
    assert np.all(err[16] < err[8] / 2.5)


def test_thick_plate_converges_to_mindlin_32():
    # 32x32: every one of the first 6 modes within 0.5 % (measured: worst (2,2) -0.27 %), error
    # again at least 2.5x smaller than on 16x16 (under 1 s: no slow mark needed).
    err = _thick_plate_errors((16, 32))
    assert np.all(err[32] < 0.005), err[32]
    assert np.all(err[32] < err[16] / 2.5)


def test_thick_plate_is_not_kirchhoff():
    # transverse shear matters at t/a = 0.1: the Kirchhoff (1,1) frequency is 3.5 % higher than
    # Mindlin's and the element must follow Mindlin (16x16: -0.23 % from Mindlin).
    f = sb.ss_plate_frequencies(16, 1.0, 1, hard=True)[0]
    mindlin = sb.mindlin_ss_plate(1.0, 1)[0][0]
    kirchhoff = sb.kirchhoff_ss_plate(1.0, 1)[0][0]
    assert abs(f / mindlin - 1) < 0.005
    assert kirchhoff / f > 1.03


def test_pinched_cylinder_error_decreases_with_refinement():
    # rigid diaphragms, reference 1.8248e-5 (Belytschko et al. 1985); measured ratios
    # 0.367, 0.738, 0.929, 0.989 on 4, 8, 16, 32 octant meshes: monotone from below.
    vals = np.array([sb.pinched_cylinder(n) for n in (4, 8, 16, 32)])
    err = np.abs(vals / sb.PINCHED_REF - 1)
    assert np.all(np.diff(err) < 0), err
    assert np.all(vals < sb.PINCHED_REF)          # MITC4 is stiff here: converges from below
    assert err[-1] < 0.02


def test_scordelis_lo_converges():
    # reference 0.3024 (MacNeal & Harder 1985); measured 1.0467, 1.0053, 0.9974, 0.9960 on
    # 4, 8, 16, 32 quarter meshes (case path). 32x32 within 2 %, the
    # fine meshes within 1 % and much closer than the 4x4 mesh.
    vals = np.array([sb.scordelis_lo(n) for n in (4, 16, 32)])
    err = np.abs(vals / sb.SCORDELIS_REF - 1)
    assert err[2] < 0.02
    assert err[1] < 0.01 and err[2] < 0.01
    assert err[0] > 4 * max(err[1], err[2])
    assert abs(vals[2] / vals[1] - 1) < 0.003     # 16 -> 32 changes the result by < 0.3 %


def test_twisted_beam_converges():
    # MacNeal & Harder (1985): 5.424e-3 (out-of-plane), 1.754e-3 (in-plane); every element
    # warped. Measured 0.9963 / 0.9973 on 12x2, 0.9985 / 0.9990 on 48x8.
    for d in (2, 1):
        coarse, fine = sb.twisted_beam(12, 2, d), sb.twisted_beam(48, 8, d)
        ref = sb.TWISTED_REF[d]
        assert abs(fine / ref - 1) < abs(coarse / ref - 1) < 0.02
        assert abs(fine / ref - 1) < 0.002


@pytest.mark.parametrize("kind, n, tol", [("quad", 16, 0.005), ("tria", 16, 0.01)])
def test_clamped_plate_refined_no_locking(kind, n, tol):
    # Kirchhoff 0.00126532 q a^4 / D (Timoshenko & Woinowsky-Krieger, table 35); refining to
    # 16x16 brings MITC4 to 0.997 and DKT to 1.008 for every t/a down to 1e-4 (no locking).
    vals = np.array([sb.clamped_plate(n, r, kind) for r in (1e-2, 1e-3, 1e-4)])
    assert np.all(np.abs(vals - 1) < tol), vals
    assert np.ptp(vals[1:]) < 1e-3
