"""Rigid road wheel rolling over a ground profile: the wheel-centre path, and a
track-bridging (footprint-averaging) filter.

Wheel-centre path
-----------------
A rigid disc of radius ``R`` whose centre is at horizontal position ``s`` rests on
the profile ``h`` at the highest point it can reach without penetrating it:

    z_c(s) = max over xi in [s - R, s + R] of  F(xi; s) - R,
    F(xi; s) = h(xi) + sqrt(R^2 - (xi - s)^2),

so on level ground ``z_c = h``.  (The geometric "rigid tread band" wheel model of
Captain, Boghani & Wormley, "Analytical tire models for dynamic vehicle
simulation", Vehicle System Dynamics 8 (1979) 1-32.)

Evaluation: ``F`` is sampled at ``samples`` offsets ``u = xi - s = R sin(phi)``
(phi uniform, so the rim is sampled finely), the few best local maxima are refined by
a bracketed (safeguarded) Newton iteration on ``dF/dxi = h'(xi) - u / w = 0``,
``w = sqrt(R^2 - u^2)``, and the profile's slope-break points (obstacle ends, table
ends: :func:`profile_corners`) inside the window are added as candidates.

Derivatives, with ``xi*`` the contact point, ``u = xi* - s``, ``c = R^2 / w^3`` (the
curvature-like second derivative of the wheel rim), ``kappa = h''(xi*)``:

* slope (envelope theorem, ``dF/ds`` at fixed ``xi``): ``z_c' = u / w``, which equals
  ``h'(xi*)`` at a smooth contact;
* curvature, smooth contact: differentiate ``h'(xi*) = u / w`` implicitly,
  ``dxi*/ds = c / (c - kappa)``, hence ``z_c'' = kappa dxi*/ds = c kappa / (c - kappa)``
  (-> ``kappa`` as ``R -> 0``; contact requires ``kappa < c``);
* curvature, contact on a convex corner (``xi*`` fixed): the centre moves on a circle
  of radius ``R`` around the corner, ``z_c'' = -c``.

Where the contact jumps (two-point contact: the wheel bridges a hollow or starts to
climb a bump whose foot is more sharply concave than the wheel, ``h'' > 1/R``) the path
is continuous but its slope jumps (a concave kink); :attr:`WheelCentrePath.height` is
exact there and ``slope`` takes the value on the side the samples fall.  First contact
with a haversine bump of height H and length L is therefore smooth only when
``2 pi^2 H / L^2 <= 1 / R`` (foot curvature below the wheel's).

Track bridging
--------------
:func:`bridged_profile` is the "fixed footprint" model of Captain, Boghani & Wormley
(1979): the ground input is the profile averaged over a contact length ``l``,

    h_l(s) = (1/l) integral_{s - l/2}^{s + l/2} h(x) dx,
    h_l' = (h(s + l/2) - h(s - l/2)) / l,   h_l'' = (h'(s + l/2) - h'(s - l/2)) / l,

used for the road-wheel/track contact of tracked vehicles by Dhir & Sankar,
"Analytical wheel models for ride dynamic simulation of off-road tracked vehicles",
Vehicle System Dynamics 27 (1997) 37-63, with ``l`` the track-pad/wheel contact
length.  Apply it before (or instead of) the wheel envelope.
"""

from __future__ import annotations

import numpy as np

from hullvib.terrain import FlatProfile, ObstacleSequence, Profile, TableProfile, TerrainError

__all__ = ["WheelCentrePath", "BridgedProfile", "bridged_profile", "profile_corners", "wheel_contact"]

_CHUNK = 2_000_000  # candidate evaluations per block (memory bound)


def profile_corners(profile: Profile) -> np.ndarray:
    """Points where the profile's slope may jump: obstacle ends (sequence), table ends,
    and the extent ends of any profile (sorted, unique)."""
    pts = [float(v) for v in profile.extent]
    if isinstance(profile, ObstacleSequence):
        for ob in profile.obstacles:
            pts.extend(ob.extent)
    if isinstance(profile, TableProfile):
        pts.extend((float(profile.distance[0]), float(profile.distance[-1])))
    if isinstance(profile, BridgedProfile):
        pts.extend(profile.corners)
    return np.unique(np.asarray(pts, dtype=float))


def _refine(profile, s, lo, hi, u0, R, iters=60):
    """Safeguarded Newton for dF/du = h'(s+u) - u/w = 0 inside [lo, hi] (arrays).
    Returns the offset, F there and the residual dF/du."""
    u = u0.copy()
    for _ in range(iters):
        w = np.sqrt(np.maximum(R * R - u * u, 1e-300))
        g = profile.slope(s + u) - u / w
        gp = profile.curvature(s + u) - R * R / w**3
        # a maximum has g > 0 on its left, g < 0 on its right: shrink the bracket
        lo = np.where(g > 0.0, u, lo)
        hi = np.where(g < 0.0, u, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = u - g / gp
        ok = np.isfinite(newton) & (newton > lo) & (newton < hi) & (gp < 0.0)
        u_new = np.where(ok, newton, 0.5 * (lo + hi))
        done = np.all(np.abs(u_new - u) <= 1e-15 * R)
        u = u_new
        if done:
            break
    w = np.sqrt(np.maximum(R * R - u * u, 0.0))
    return u, profile.height(s + u) + w, profile.slope(s + u) - u / np.maximum(w, 1e-300)


def wheel_contact(profile: Profile, s, radius: float, samples: int = 401, corners=None, n_refine: int = 3):
    """Contact point, centre height and its derivatives for a rigid wheel.

    Parameters
    ----------
    profile : Profile
    s : array (any shape)
        Horizontal positions of the wheel centre (m).
    radius : float
        Wheel radius R (m), > 0.
    samples : int
        Offsets sampled across the wheel's width before refinement.
    corners : array or None
        Slope-break points of the profile (default :func:`profile_corners`).
    n_refine : int
        Number of sampled local maxima refined per position.

    Returns
    -------
    dict of arrays of the shape of ``s``: ``xi`` contact point (m), ``z`` centre height
    minus R (m), ``slope`` (-), ``curvature`` (1/m), ``corner`` (bool, contact on a
    slope-break point).
    """
    R = float(radius)
    if not (np.isfinite(R) and R > 0.0):
        raise TerrainError(f"wheel radius must be > 0 m, got {radius}", key="radius")
    s_in = np.asarray(s, dtype=float)
    flat = s_in.ravel()
    corners = profile_corners(profile) if corners is None else np.unique(np.asarray(corners, dtype=float))
    e0, e1 = profile.extent
    xi = flat.copy()
    z = profile.height(flat)
    slope = np.zeros_like(flat)
    curv = np.zeros_like(flat)
    at_corner = np.zeros(flat.shape, dtype=bool)
    # the window misses the non-flat part (and every corner): the wheel rests at xi = s
    lo_c = min(e0, corners.min()) if corners.size else e0
    hi_c = max(e1, corners.max()) if corners.size else e1
    busy = np.flatnonzero((flat + R >= lo_c) & (flat - R <= hi_c))
    phi = np.linspace(-0.5 * np.pi, 0.5 * np.pi, int(samples))
    grid = R * np.sin(phi)
    block = max(1, _CHUNK // grid.size)
    for start in range(0, busy.size, block):
        idx = busy[start: start + block]
        sb = flat[idx]
        F = profile.height(sb[:, None] + grid[None, :]) + np.sqrt(np.maximum(R * R - grid * grid, 0.0))[None, :]
        # sampled local maxima (plateaus included), best n_refine of them
        left = np.concatenate((np.full((sb.size, 1), -np.inf), F[:, :-1]), axis=1)
        right = np.concatenate((F[:, 1:], np.full((sb.size, 1), -np.inf)), axis=1)
        peaks = np.where((F >= left) & (F >= right), F, -np.inf)
        k = min(int(n_refine), grid.size)
        top = np.argpartition(-peaks, k - 1, axis=1)[:, :k]
        best_val = np.full(sb.size, -np.inf)
        best_u = np.zeros(sb.size)
        best_smooth = np.zeros(sb.size, dtype=bool)
        best_xi = sb.copy()
        for j in range(k):
            jj = top[:, j]
            valid = np.isfinite(peaks[np.arange(sb.size), jj])
            lo = grid[np.maximum(jj - 1, 0)]
            hi = grid[np.minimum(jj + 1, grid.size - 1)]
            u, val, _ = _refine(profile, sb, lo, hi, grid[jj], R)
            val = np.where(valid, val, -np.inf)
            # fall back to the sample itself if the refinement did not improve it
            sampled = peaks[np.arange(sb.size), jj]
            use_sample = valid & (sampled > val + 1e-13 * R)
            u = np.where(use_sample, grid[jj], u)
            val = np.where(use_sample, sampled, val)
            w_u = np.sqrt(np.maximum(R * R - u * u, 1e-300))
            h_u = profile.slope(sb + u)
            stationary = np.abs(h_u - u / w_u) <= 1e-7 * (1.0 + np.abs(h_u))
            better = val > best_val + 1e-13 * R
            tie = (np.abs(val - best_val) <= 1e-13 * R) & stationary
            take = better | tie
            best_val = np.where(take, val, best_val)
            best_u = np.where(take, u, best_u)
            best_xi = np.where(take, sb + u, best_xi)
            best_smooth = np.where(take, stationary, best_smooth)
        # slope-break points inside the window
        if corners.size:
            c_lo = np.searchsorted(corners, sb - R, side="left")
            c_hi = np.searchsorted(corners, sb + R, side="right")
            m = int((c_hi - c_lo).max(initial=0))
            for q in range(m):
                ci = c_lo + q
                has = ci < c_hi
                xc = corners[np.minimum(ci, corners.size - 1)]
                uc = xc - sb
                wc = np.sqrt(np.maximum(R * R - uc * uc, 0.0))
                val = np.where(has, profile.height(xc) + wc, -np.inf)
                # ties: a stationary smooth contact keeps priority, a non-stationary one
                # (the refinement converged onto this kink) yields to the exact corner
                take = (val > best_val + 1e-13 * R) | ((val >= best_val - 1e-13 * R) & ~best_smooth)
                best_val = np.where(take, np.maximum(val, best_val), best_val)
                best_u = np.where(take, uc, best_u)
                best_xi = np.where(take, xc, best_xi)
                best_smooth = np.where(take, False, best_smooth)
        u = best_u
        w = np.sqrt(np.maximum(R * R - u * u, 1e-300))
        c = R * R / w**3
        kappa = profile.curvature(sb + u)
        with np.errstate(divide="ignore", invalid="ignore"):
            smooth_curv = c * kappa / (c - kappa)
        # a non-stationary maximum sits on a slope break: circular arc about it
        xi[idx] = best_xi
        z[idx] = best_val - R
        slope[idx] = u / w
        curv[idx] = np.where(best_smooth, smooth_curv, -c)
        at_corner[idx] = ~best_smooth
    shape = s_in.shape
    return {"xi": xi.reshape(shape), "z": z.reshape(shape), "slope": slope.reshape(shape),
            "curvature": curv.reshape(shape), "corner": at_corner.reshape(shape)}


class WheelCentrePath(Profile):
    """Path of the centre of a rigid wheel of radius ``radius`` over ``profile``,
    shifted down by R so that it equals the ground on level ground.

    A :class:`~hullvib.terrain.Profile`: pass it wherever a ground profile is used
    (e.g. :func:`hullvib.transient.prescribed_motion`).  See the module docstring for the
    formulas.  The last evaluation is cached, so ``height``, ``slope`` and
    ``curvature`` at the same positions search for the contact once.
    """

    def __init__(self, profile: Profile, radius: float, samples: int = 401, corners=None):
        if not isinstance(profile, Profile):
            raise TerrainError(f"profile must be a Profile, got {type(profile).__name__}")
        self.profile = profile
        self.radius = float(radius)
        if not (np.isfinite(self.radius) and self.radius > 0.0):
            raise TerrainError(f"wheel radius must be > 0 m, got {radius}", key="radius")
        self.samples = int(samples)
        self.corners = profile_corners(profile) if corners is None else np.unique(np.asarray(corners, float))
        self._cache_key = None
        self._cache = None

    def contact(self, s) -> dict:
        """:func:`wheel_contact` at ``s`` (cached for the last ``s``)."""
        s = np.asarray(s, dtype=float)
        key = (s.shape, s.tobytes())
        if key != self._cache_key:
            self._cache = wheel_contact(self.profile, s, self.radius, self.samples, self.corners)
            self._cache_key = key
        return self._cache

    def height(self, s):
        return self.contact(s)["z"]

    def slope(self, s):
        return self.contact(s)["slope"]

    def curvature(self, s):
        return self.contact(s)["curvature"]

    def contact_point(self, s):
        """Ground position xi*(s) touched by the wheel (m)."""
        return self.contact(s)["xi"]

    @property
    def extent(self) -> tuple[float, float]:
        e0, e1 = self.profile.extent
        lo = min(e0, self.corners.min()) if self.corners.size else e0
        hi = max(e1, self.corners.max()) if self.corners.size else e1
        return (lo - self.radius, hi + self.radius)


class BridgedProfile(Profile):
    """Profile averaged over a contact length ``length`` (the fixed-footprint model;
    see the module docstring).  The height integral is exact to round-off: Gauss-Legendre
    (8 points) on sub-intervals that never straddle a slope break of the profile."""

    def __init__(self, profile: Profile, length: float, panels_per_metre: float = 2000.0):
        if not isinstance(profile, Profile):
            raise TerrainError(f"profile must be a Profile, got {type(profile).__name__}")
        L = float(length)
        if not (np.isfinite(L) and L > 0.0):
            raise TerrainError(f"bridging length must be > 0 m, got {length}", key="length")
        self.profile = profile
        self.length = L
        e0, e1 = profile.extent
        breaks = profile_corners(profile)
        breaks = breaks[(breaks >= e0) & (breaks <= e1)]
        n = max(1, int(np.ceil((e1 - e0) * panels_per_metre)))
        nodes = np.unique(np.concatenate((np.linspace(e0, e1, n + 1), breaks)))
        self._nodes = nodes
        self._gx, self._gw = np.polynomial.legendre.leggauss(8)
        if nodes.size > 1:
            seg = self._integrate(nodes[:-1], nodes[1:])
            self._cum = np.concatenate(([0.0], np.cumsum(seg)))
        else:
            self._cum = np.zeros(1)
        # constant heights beyond the extent
        self._h_left = float(profile.height(np.array([e0 - 1.0]))[0])
        self._h_right = float(profile.height(np.array([e1 + 1.0]))[0])
        self.corners = np.unique(np.concatenate((breaks - 0.5 * L, breaks + 0.5 * L)))

    def _integrate(self, a, b):
        mid, half = 0.5 * (a + b), 0.5 * (b - a)
        x = mid[..., None] + half[..., None] * self._gx
        return half * np.sum(self._gw * self.profile.height(x), axis=-1)

    def _primitive(self, x):
        """Integral of h from extent[0] to x (any x)."""
        x = np.asarray(x, dtype=float)
        e0, e1 = self.profile.extent
        nodes = self._nodes
        xc = np.clip(x, e0, e1)
        k = np.clip(np.searchsorted(nodes, xc, side="right") - 1, 0, max(nodes.size - 2, 0))
        inner = self._cum[k] + (self._integrate(nodes[k], xc) if nodes.size > 1 else 0.0)
        return (inner + np.where(x < e0, self._h_left * (x - e0), 0.0)
                + np.where(x > e1, self._h_right * (x - e1), 0.0))

    def height(self, s):
        s = np.asarray(s, dtype=float)
        half = 0.5 * self.length
        return (self._primitive(s + half) - self._primitive(s - half)) / self.length

    def slope(self, s):
        s = np.asarray(s, dtype=float)
        half = 0.5 * self.length
        return (self.profile.height(s + half) - self.profile.height(s - half)) / self.length

    def curvature(self, s):
        s = np.asarray(s, dtype=float)
        half = 0.5 * self.length
        return (self.profile.slope(s + half) - self.profile.slope(s - half)) / self.length

    @property
    def extent(self) -> tuple[float, float]:
        e0, e1 = self.profile.extent
        return (e0 - 0.5 * self.length, e1 + 0.5 * self.length)


def bridged_profile(profile: Profile, length: float) -> Profile:
    """Profile averaged over the contact length ``length`` (m): the fixed-footprint
    track/wheel model (Captain, Boghani & Wormley 1979; Dhir & Sankar 1997).  Flat
    ground is returned unchanged."""
    if isinstance(profile, FlatProfile):
        return profile
    return BridgedProfile(profile, length)
