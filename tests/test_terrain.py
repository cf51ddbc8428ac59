"""Terrain profiles, exact derivatives and support time lags."""

import numpy as np
import pytest

from hullvib.errors import InputError
from hullvib.terrain import (
    Obstacle,
    ObstacleSequence,
    TableProfile,
    load_table_profile,
    FlatProfile,
    kmh_to_ms,
)
from hullvib.transient import TransientSetup, arrival_times, prescribed_motion


def _fd_check(profile, s, h=1e-5):
    """Central differences of height/slope vs the analytic slope/curvature."""
    fd1 = (profile.height(s + h) - profile.height(s - h)) / (2 * h)
    fd2 = (profile.slope(s + h) - profile.slope(s - h)) / (2 * h)
    scale1 = np.max(np.abs(profile.slope(s)))
    scale2 = np.max(np.abs(profile.curvature(s)))
    np.testing.assert_allclose(profile.slope(s), fd1, rtol=0, atol=1e-6 * scale1)
    np.testing.assert_allclose(profile.curvature(s), fd2, rtol=0, atol=1e-6 * scale2)


@pytest.mark.parametrize(
    "ob",
    [
        Obstacle("sine", 0.2, 2.0, at=1.0),
        Obstacle("haversine", -0.15, 3.0, at=-0.5),
        Obstacle("trapezoid", 0.3, 1.2, at=0.4, ramp=0.3, rounding=0.2),
    ],
)
def test_derivatives_match_finite_differences(ob):
    a, b = ob.extent
    # interior points away from the ends, where the shapes are smooth
    s = np.linspace(a + 1e-3, b - 1e-3, 997)
    _fd_check(ObstacleSequence([ob]), s)


def test_table_derivatives_match_finite_differences():
    d = np.linspace(0.0, 5.0, 26)
    prof = TableProfile(d, 0.1 * np.sin(1.3 * d) + 0.02 * d)
    s = np.linspace(0.01, 4.99, 501)
    _fd_check(prof, s)
    # flat outside the table, clamped ends: slope zero at the ends
    assert prof.height(-1.0) == pytest.approx(prof.height(0.0))
    assert prof.height(7.0) == pytest.approx(prof.height(5.0))
    assert prof.slope(np.array([-1.0, 0.0, 5.0, 7.0])) == pytest.approx([0, 0, 0, 0], abs=1e-12)
    assert np.all(np.isfinite(prof.curvature(np.linspace(-1, 6, 100))))


@pytest.mark.parametrize("kind", ["sine", "haversine"])
def test_bump_peak_is_height_at_midpoint(kind):
    H, L, at = 0.25, 1.6, 2.0
    ob = ObstacleSequence([Obstacle(kind, H, L, at=at)])
    s = np.linspace(at - 1, at + L + 1, 20001)
    h = ob.height(s)
    # both shapes peak at mid-length with h = H (closed form)
    assert h.max() == pytest.approx(H, rel=1e-8)
    assert s[np.argmax(h)] == pytest.approx(at + L / 2, abs=2 * (s[1] - s[0]))
    assert ob.height(at + L / 2) == pytest.approx(H)
    assert ob.height(at - 0.1) == 0.0 and ob.height(at + L + 0.1) == 0.0


def test_trapezoid_shape_and_bounded_acceleration():
    H, L, r, rnd = 0.1, 0.6, 0.15, 0.1
    ob = ObstacleSequence([Obstacle("trapezoid", H, L, ramp=r, rounding=rnd)])
    s = np.linspace(-0.1, 0.7, 80001)
    c = rnd * r
    m = H / (r - c)
    assert ob.height(np.array([r, L / 2, L - r])) == pytest.approx([H, H, H])
    assert ob.height(np.array([-0.05, L + 0.05])) == pytest.approx([0, 0])
    assert np.max(np.abs(ob.slope(s))) == pytest.approx(m, rel=1e-6)
    k = ob.curvature(s)
    assert np.all(np.isfinite(k))
    # quintic blend: max |h''| = (30/16) m / c
    assert np.max(np.abs(k)) == pytest.approx(1.875 * m / c, rel=1e-3)
    # the height is continuous (no jumps) and the slope integrates back to it
    assert np.max(np.abs(np.diff(ob.height(s)))) < 1.1 * m * (s[1] - s[0])
    # default ramp is L/4
    assert Obstacle("trapezoid", H, L).ramp == pytest.approx(L / 4)


def test_obstacle_validation():
    with pytest.raises(ValueError):
        Obstacle("square", 0.1, 1.0)
    with pytest.raises(ValueError):
        Obstacle("sine", 0.1, 0.0)
    with pytest.raises(ValueError):
        Obstacle("trapezoid", 0.1, 1.0, ramp=0.6)


def test_sequence_sum_and_overlap():
    a = Obstacle("haversine", 0.1, 1.0, at=0.0)
    b = Obstacle("sine", 0.2, 1.0, at=1.0)  # touching is allowed
    seq = ObstacleSequence([b, a])
    s = np.linspace(-0.5, 2.5, 301)
    np.testing.assert_allclose(seq.height(s), a.evaluate(s)[0] + b.evaluate(s)[0])
    np.testing.assert_allclose(seq.curvature(s), a.evaluate(s)[2] + b.evaluate(s)[2])
    assert seq.extent == (0.0, 2.0)
    with pytest.raises(ValueError, match="overlaps"):
        ObstacleSequence([a, Obstacle("sine", 0.1, 1.0, at=0.9)])
    with pytest.raises(InputError):  # also the project's user-facing error type
        ObstacleSequence([a, Obstacle("sine", 0.1, 1.0, at=0.5)])


def test_sequence_of_blocks():
    seq = ObstacleSequence.blocks(heights=[0.1, 0.15, 0.1], lengths=0.4, gaps=[1.0, 2.0], start=5.0, ramp=0.08)
    starts = [ob.at for ob in seq.obstacles]
    assert starts == pytest.approx([5.0, 6.4, 8.8])
    assert seq.height(np.array([5.2, 6.6, 9.0, 6.0])) == pytest.approx([0.1, 0.15, 0.1, 0.0])
    assert seq.extent == pytest.approx((5.0, 9.2))


def test_table_not_monotone_names_row():
    with pytest.raises(ValueError, match="row 4"):
        TableProfile([0.0, 1.0, 2.0, 1.5, 3.0], [0, 0, 0.1, 0, 0])
    with pytest.raises(ValueError, match="row 3"):
        TableProfile([0.0, 1.0, 1.0], [0, 0, 0])


def test_load_table_profile(tmp_path):
    good = tmp_path / "p.csv"
    good.write_text("distance,height\n# comment\n0,0\n1,0.05\n2,0.0\n3,0\n")
    prof = load_table_profile(good)
    assert prof.height(1.0) == pytest.approx(0.05)
    bad = tmp_path / "bad.csv"
    bad.write_text("distance,height\n0,0\n1,0.05\n0.5,0.0\n3,0\n")
    with pytest.raises(ValueError, match="line 4") as err:
        load_table_profile(bad)
    assert err.value.file == str(bad)
    junk = tmp_path / "junk.csv"
    junk.write_text("distance,height\n0,0\n1,abc\n")
    with pytest.raises(ValueError, match="line 3.*height"):
        load_table_profile(junk)
    nohead = tmp_path / "nohead.csv"
    nohead.write_text("x,z\n0,0\n1,0\n")
    with pytest.raises(ValueError, match="distance"):
        load_table_profile(nohead)


def test_arrival_times_and_motion():
    # three supports on the left track run over a haversine bump, one on the right over flat
    # ground; columns 0 and 2 of the supported DOFs are not driven
    x = np.array([3.25, 0.25, -2.75, 1.0])
    track = np.array([1, 1, 1, -1])
    start, v, H, L = 1.5, kmh_to_ms(40.0), 0.1, 1.0
    assert v == pytest.approx(40 / 3.6)
    t_arr = arrival_times(x, start, v)
    # closed form: support i reaches s = 0 after travelling start + x_front - x_i
    np.testing.assert_allclose(t_arr, (start + 3.25 - x) / v, rtol=1e-15)
    driven = np.array([1, 3, 4, 5])
    setup = TransientSetup(probes=(), profile_left=ObstacleSequence([Obstacle("haversine", H, L)]),
                           profile_right=FlatProfile(), start=start, speed=v, driven_dofs=driven,
                           driven_x=x, driven_track=track, arrival_s=t_arr)
    # grid offset so no sample sits (up to rounding) on the curvature jump at the bump ends
    t = np.linspace(0.0, 1.5, 1501) + 1.234e-4
    z, zd, zdd = prescribed_motion(setup, 6)(t)
    assert z.shape == (1501, 6)
    for out in (z, zd, zdd):
        assert not out[:, [0, 2]].any() and not out[:, driven[3]].any()
    w = 2 * np.pi / L
    for i in range(3):
        # haversine h(u) = H/2 (1 - cos(w u)) on 0 <= u < L, u = v (t - t_i); chain rule v h', v^2 h''
        u = v * (t - t_arr[i])
        on = (u >= 0) & (u < L)
        np.testing.assert_allclose(z[:, driven[i]], np.where(on, 0.5 * H * (1 - np.cos(w * u)), 0.0), atol=1e-12)
        np.testing.assert_allclose(zd[:, driven[i]], np.where(on, v * 0.5 * H * w * np.sin(w * u), 0.0), atol=1e-10)
        np.testing.assert_allclose(zdd[:, driven[i]], np.where(on, v**2 * 0.5 * H * w**2 * np.cos(w * u), 0.0),
                                   atol=1e-8)
        # peak passes each support at its lag + L/(2 v)
        assert t[np.argmax(z[:, driven[i]])] == pytest.approx(t_arr[i] + 0.5 / v, abs=1e-3)
