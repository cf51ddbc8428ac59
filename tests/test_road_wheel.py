"""Rigid road-wheel envelope and track-bridging filter against closed forms and brute force."""

import numpy as np
import pytest

from hullvib.road_wheel import WheelCentrePath, bridged_profile, wheel_contact
from hullvib.terrain import FlatProfile, Obstacle, ObstacleSequence, Profile, TableProfile


def brute_force_centre(profile, s, R, n=20001):
    """Independent reference: max over n equally spaced rim offsets of h(s+u) + sqrt(R^2-u^2) - R.
    Sampling can only miss the maximum, so the exact path is >= this and exceeds it by at
    most max|F''| (du)^2 / 8 away from the rim."""
    u = np.linspace(-R, R, n)
    out = np.empty(s.size)
    for i0 in range(0, s.size, 200):
        sb = s[i0:i0 + 200]
        out[i0:i0 + 200] = np.max(profile.height(sb[:, None] + u) + np.sqrt(R * R - u * u), axis=1) - R
    return out


class CircularCap(Profile):
    """Cap of a circle of radius r centred at (0, H - r): h = sqrt(r^2 - x^2) - (r - H), |x| < a."""

    def __init__(self, r, H):
        self.r, self.H = r, H
        self.a = np.sqrt(r * r - (r - H) ** 2)

    def _in(self, s):
        s = np.asarray(s, dtype=float)
        return s, np.abs(s) < self.a

    def height(self, s):
        s, m = self._in(s)
        return np.where(m, np.sqrt(np.maximum(self.r**2 - s * s, 0)) - (self.r - self.H), 0.0)

    def slope(self, s):
        s, m = self._in(s)
        return np.where(m, -s / np.sqrt(np.maximum(self.r**2 - s * s, 1e-300)), 0.0)

    def curvature(self, s):
        s, m = self._in(s)
        return np.where(m, -self.r**2 / np.maximum(self.r**2 - s * s, 1e-12) ** 1.5, 0.0)

    @property
    def extent(self):
        return (-self.a, self.a)


def test_flat_ground_is_zero():
    path = WheelCentrePath(FlatProfile(), 0.3)
    s = np.linspace(-2, 2, 101)
    assert np.all(path.height(s) == 0) and np.all(path.slope(s) == 0) and np.all(path.curvature(s) == 0)


def test_circular_cap_gives_circle_of_radius_R_plus_r():
    # Closed form: while the wheel touches the cap, its centre is at distance R + r from the
    # cap's centre (0, H - r): z_c + R = (H - r) + sqrt((R + r)^2 - s^2).
    R, r, H = 0.3, 0.5, 0.1
    cap = CircularCap(r, H)
    path = WheelCentrePath(cap, R)
    s = np.linspace(-0.6, 0.6, 1201)
    closed = (H - r) + np.sqrt((R + r) ** 2 - s * s) - R
    on_cap = (np.abs(s) * r / (R + r) < cap.a) & (closed > 1e-3)
    got = path.contact(s)
    np.testing.assert_allclose(got["z"][on_cap], closed[on_cap], atol=1e-12)
    d1 = -s / np.sqrt((R + r) ** 2 - s * s)
    d2 = -((R + r) ** 2) / ((R + r) ** 2 - s * s) ** 1.5
    np.testing.assert_allclose(got["slope"][on_cap], d1[on_cap], atol=1e-9)
    np.testing.assert_allclose(got["curvature"][on_cap], d2[on_cap], rtol=1e-7)
    # contact point on the line through the cap centre and the wheel centre
    np.testing.assert_allclose(got["xi"][on_cap], s[on_cap] * r / (R + r), atol=1e-9)
    # off the cap the path is the flat ground or the two-point (ground + cap) max: >= 0
    assert np.all(got["z"] >= -1e-15)


@pytest.mark.parametrize("kind", ["sine", "haversine"])
@pytest.mark.parametrize("R", [0.30, 0.35])
def test_paper_bump_against_brute_force_and_lift_spread(kind, R):
    # the 100 mm x 200 mm bump of the hull paper; reference: brute-force max over 20001 rim points
    bump = ObstacleSequence([Obstacle(kind, 0.1, 0.2, 0.0)])
    path = WheelCentrePath(bump, R)
    s = np.linspace(-0.5, 0.7, 1201)
    z = path.height(s)
    ref = brute_force_centre(bump, s, R)
    assert np.all(z >= ref - 1e-12)          # the refined max is never below a sampled one
    assert np.max(z - ref) < 1e-7            # and exceeds it only by the sampling error
    lifted = s[z > 1e-9]
    lifted_ref = s[ref > 1e-9]
    spread = lifted.max() - lifted.min()
    assert spread == pytest.approx(lifted_ref.max() - lifted_ref.min(), abs=2 * (s[1] - s[0]))
    # the lift spreads over L + 2 d, d = horizontal offset of the first contact: 0.47-0.53 m
    assert 0.46 < spread < 0.54
    assert z.max() == pytest.approx(0.1, abs=1e-12)


def test_small_radius_tends_to_profile():
    bump = ObstacleSequence([Obstacle("haversine", 0.05, 1.0, 0.0)])
    s = np.linspace(-0.2, 1.2, 1401)
    h = bump.height(s)
    m = np.abs(bump.slope(s)).max()
    errs = []
    for R in (0.04, 0.01, 0.0025):
        z = WheelCentrePath(bump, R).height(s)
        err = np.abs(z - h).max()
        # a disc on a slope m sits R (sqrt(1+m^2) - 1) above the ground, plus O(R^2 h'')
        assert err <= R * (np.sqrt(1 + m * m) - 1) + R * R * np.abs(bump.curvature(s)).max() + 1e-12
        errs.append(err)
    assert errs[0] > errs[1] > errs[2]


def test_gentle_haversine_first_contact_has_no_kink_steep_one_has():
    R = 0.3
    ds = 1e-4
    s = np.arange(-0.6, 0.0, ds)
    # foot curvature 2 pi^2 H / L^2 = 0.99 /m < 1/R: contact rolls smoothly onto the bump
    gentle = WheelCentrePath(ObstacleSequence([Obstacle("haversine", 0.05, 1.0, 0.0)]), R)
    sl = gentle.slope(s)
    assert np.max(np.abs(np.diff(sl))) < 2 * ds * np.abs(gentle.curvature(s)).max() + 1e-12
    assert np.max(np.abs(np.diff(gentle.height(s)))) <= 1.01 * ds * np.abs(sl).max()
    # paper bump: foot curvature 49 /m > 1/R: the wheel touches flat ground and the bump at once
    steep = WheelCentrePath(ObstacleSequence([Obstacle("haversine", 0.1, 0.2, 0.0)]), R)
    sl = steep.slope(s)
    jump = np.max(np.diff(sl))
    assert jump > 0.5                                  # slope jump (concave kink) ...
    assert np.max(np.abs(np.diff(steep.height(s)))) <= 1.01 * ds * np.abs(sl).max()  # height continuous


def _smooth_mask(xi, s, gap):
    """Drop positions next to a contact jump (two-point contact) where derivatives jump."""
    jump = np.abs(np.diff(xi)) > 50 * (s[1] - s[0])
    bad = np.zeros(s.size, dtype=bool)
    for j in np.flatnonzero(jump):
        bad[max(0, j - gap): j + gap + 2] = True
    return ~bad


@pytest.mark.parametrize("profile", [
    ObstacleSequence([Obstacle("haversine", 0.1, 0.2, 0.0)]),
    ObstacleSequence([Obstacle("trapezoid", 0.15, 0.8, 0.0, ramp=0.2)]),
    ObstacleSequence([Obstacle("sine", -0.08, 0.5, 0.0)]),  # pothole: convex corners
    TableProfile(np.linspace(0, 3, 31), 0.05 * np.sin(np.linspace(0, 3, 31) * 4.1)
                 + 0.02 * np.cos(np.linspace(0, 3, 31) * 9.3)),
], ids=["haversine", "trapezoid", "pothole", "table"])
def test_slope_and_curvature_match_finite_differences(profile):
    R = 0.32
    e0, e1 = profile.extent
    ds = 2e-4
    s = np.arange(e0 - 0.5, e1 + 0.5, ds)
    path = WheelCentrePath(profile, R)
    got = path.contact(s)
    keep = _smooth_mask(got["xi"], s, 3)[1:-1]
    fd1 = (got["z"][2:] - got["z"][:-2]) / (2 * ds)
    fd2 = (got["slope"][2:] - got["slope"][:-2]) / (2 * ds)
    # central differences: error ~ ds^2/6 |z'''|; kinks of z'' (curvature jumps at the
    # obstacle ends) spoil fd2 over one step only, so compare a robust 99.5 % quantile too
    err1 = np.abs(fd1 - got["slope"][1:-1])[keep]
    err2 = np.abs(fd2 - got["curvature"][1:-1])[keep]
    assert err1.max() < 1e-3 * max(1.0, np.abs(got["slope"]).max())
    assert np.quantile(err2, 0.995) < 1e-2 * max(1.0, np.abs(got["curvature"]).max())


def test_pothole_corner_contact_is_arc_about_the_corner():
    # a wheel bridging a pothole rests on its rim corners: centre on a circle of radius R
    # around (corner, 0) (contact on a convex corner)
    R = 0.3
    hole = ObstacleSequence([Obstacle("sine", -0.1, 0.3, 0.0)])
    path = WheelCentrePath(hole, R)
    s = np.array([0.1, 0.15, 0.2])  # centre over the hole, touching the far or near rim
    got = path.contact(s)
    assert np.all(got["corner"])
    u = got["xi"] - s
    np.testing.assert_allclose(got["z"], np.sqrt(R * R - u * u) - R, atol=1e-13)
    np.testing.assert_allclose(got["curvature"], -R * R / (R * R - u * u) ** 1.5, rtol=1e-12)
    # F at the rim corners beats the hole floor here (hand check: at s = 0.1 the near rim
    # gives sqrt(0.09 - 0.01) = 0.283 > floor -0.0866 + 0.3 = 0.213): near rim, either, far rim
    assert got["xi"][0] == 0.0 and got["xi"][2] == 0.3 and got["xi"][1] in (0.0, 0.3)


def test_is_a_profile_on_support_arrays():
    # terrain-motion code evaluates a Profile on (nt, n_supports) arrays of s = v t - lag
    path = WheelCentrePath(ObstacleSequence([Obstacle("haversine", 0.1, 0.2, 1.0)]), 0.3)
    assert isinstance(path, Profile)
    v = 40 / 3.6
    t = np.linspace(0.0, 0.5, 501)
    s = v * t[:, None] - 0.5 - np.array([1.0, 0.0])[None, :]
    z, zd, zdd = path.height(s), v * path.slope(s), v * v * path.curvature(s)
    assert z.shape == zd.shape == zdd.shape == (501, 2) and np.all(np.isfinite(zdd))
    assert z.max() == pytest.approx(0.1, abs=1e-12)
    np.testing.assert_allclose(z[:, 0], path.height(s[:, 0]), rtol=0, atol=1e-15)


def test_bridged_profile_is_moving_average():
    bump = ObstacleSequence([Obstacle("sine", 0.1, 0.2, 0.0)])
    L = 0.15
    b = bridged_profile(bump, L)
    s = np.linspace(-0.3, 0.5, 161) + 1.234e-4  # off the slope breaks at s +- L/2 = 0, 0.2
    # closed form: (1/L) integral of H sin(pi x / 0.2) over [s-L/2, s+L/2] clipped to [0, 0.2]
    a = np.clip(s - L / 2, 0, 0.2)
    c = np.clip(s + L / 2, 0, 0.2)
    closed = 0.1 * 0.2 / np.pi * (np.cos(np.pi * a / 0.2) - np.cos(np.pi * c / 0.2)) / L
    np.testing.assert_allclose(b.height(s), closed, atol=1e-12)
    ds = 1e-5
    fd = (b.height(s + ds) - b.height(s - ds)) / (2 * ds)
    np.testing.assert_allclose(b.slope(s), fd, atol=1e-6)
    # bridging then rolling: still a Profile the wheel envelope accepts
    z = WheelCentrePath(b, 0.3).height(s)
    assert np.all(z >= b.height(s) - 1e-12)
    assert bridged_profile(FlatProfile(), 0.2).height(np.zeros(3)).tolist() == [0, 0, 0]


def test_quintic_hermite_reproduces_a_quintic():
    # two-point Hermite interpolation with value, slope and curvature at both ends is exact
    # for polynomials of degree <= 5 (Burden & Faires, Numerical Analysis, sec. 3.4)
    from hullvib.road_wheel import quintic_hermite_coefficients, quintic_hermite_eval

    c = np.array([0.3, -1.2, 0.7, 2.1, -0.4, 0.9])
    f = np.polynomial.Polynomial(c)
    a, b = 0.2, 0.65
    coef = quintic_hermite_coefficients(b - a, f(a), f.deriv()(a), f.deriv(2)(a), f(b), f.deriv()(b), f.deriv(2)(b))
    x = np.linspace(a, b, 41)
    p, dp, d2p = quintic_hermite_eval(coef, b - a, (x - a) / (b - a))
    np.testing.assert_allclose(p, f(x), atol=1e-13)
    np.testing.assert_allclose(dp, f.deriv()(x), atol=1e-12)
    np.testing.assert_allclose(d2p, f.deriv(2)(x), atol=1e-11)


@pytest.mark.parametrize("profile, bridging", [
    (ObstacleSequence([Obstacle("haversine", 0.1, 0.2, 0.0), Obstacle("sine", -0.08, 0.5, 1.5)]), None),
    (ObstacleSequence([Obstacle("trapezoid", 0.095, 1.4, 0.0, ramp=0.35, rounding=0.25),
                       Obstacle("trapezoid", 0.04, 0.8, 5.0, ramp=0.2, rounding=0.25)]), 0.15),
], ids=["bump-and-pothole", "bridged-blocks"])
def test_tabulated_path_within_its_tolerance_of_the_exact_search(profile, bridging):
    # reference: the exact contact search at every position (tolerance=None); the table promises
    # tol in height, 100 tol /m in slope and 1e4 tol /m^2 in curvature, kinks included
    tol = 1e-9
    if bridging:
        profile = bridged_profile(profile, bridging)
    exact = WheelCentrePath(profile, 0.32)
    fast = WheelCentrePath(profile, 0.32, tolerance=tol)
    e0, e1 = profile.extent
    s = np.sort(np.random.default_rng(7).uniform(e0 - 1.0, e1 + 1.0, 6000))
    ref = exact.contact(s)
    np.testing.assert_allclose(fast.height(s), ref["z"], rtol=0, atol=tol)
    np.testing.assert_allclose(fast.slope(s), ref["slope"], rtol=0, atol=100 * tol)
    np.testing.assert_allclose(fast.curvature(s), ref["curvature"], rtol=0, atol=1e4 * tol)
    # the table is built once: far fewer exact searches than positions on a long record
    s_long = np.linspace(e0 - 1.0, e1 + 1.0, 200_000)
    fast.height(s_long)
    assert fast.table.exact_evaluations < 0.5 * s_long.size
