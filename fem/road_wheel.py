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
from hullvib.compiled import njit

from hullvib.terrain import FlatProfile, ObstacleSequence, Profile, TableProfile, TerrainError

__all__ = ["WheelCentrePath", "PathTable", "BridgedProfile", "bridged_profile", "profile_corners", "wheel_contact",
           "nonflat_intervals", "quintic_hermite_coefficients", "quintic_hermite_eval"]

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


def nonflat_intervals(profile: Profile) -> np.ndarray:
    """(n, 2) sorted, disjoint intervals outside which the profile is flat (constant
    height, zero slope and curvature): the obstacle footprints of a sequence, widened by
    half the contact length for a bridged profile, widened by the radius for a wheel
    path, else the profile's extent."""
    if isinstance(profile, FlatProfile):
        return np.zeros((0, 2))
    if isinstance(profile, ObstacleSequence):
        iv = np.array([ob.extent for ob in profile.obstacles], dtype=float).reshape(-1, 2)
    elif isinstance(profile, BridgedProfile):
        iv = nonflat_intervals(profile.profile) + np.array([-0.5, 0.5]) * profile.length
    elif isinstance(profile, WheelCentrePath):
        iv = nonflat_intervals(profile.profile) + np.array([-1.0, 1.0]) * profile.radius
    else:
        iv = np.array([profile.extent], dtype=float)
    return _merge_intervals(iv)


def _merge_intervals(iv: np.ndarray) -> np.ndarray:
    """Union of closed intervals (n, 2) as sorted disjoint intervals."""
    if iv.size == 0:
        return np.zeros((0, 2))
    iv = iv[np.argsort(iv[:, 0], kind="stable")]
    reach = np.maximum.accumulate(iv[:, 1])
    new = np.concatenate(([True], iv[1:, 0] > reach[:-1]))
    first = np.flatnonzero(new)
    last = np.concatenate((first[1:] - 1, [iv.shape[0] - 1]))
    return np.column_stack((iv[first, 0], reach[last]))


def _in_intervals(x: np.ndarray, iv: np.ndarray) -> np.ndarray:
    """Index of the interval of ``iv`` (sorted, disjoint, closed) holding each x, or -1."""
    if iv.shape[0] == 0:
        return np.full(x.shape, -1, dtype=np.intp)
    k = np.searchsorted(iv[:, 0], x, side="right") - 1
    ok = (k >= 0) & (x <= iv[np.maximum(k, 0), 1])
    return np.where(ok, k, -1)


def quintic_hermite_coefficients(h, f0, d0, c0, f1, d1, c1):
    """Coefficients a0..a5 of p(t) = sum a_j t^j, t = (x - x0) / h on [x0, x0 + h], matching
    value, slope and curvature at both ends (two-point Hermite interpolation,
    e.g. Burden & Faires, Numerical Analysis, sec. 3.4). Arrays broadcast; returns (6, ...)."""
    a0, a1, a2 = f0, h * d0, 0.5 * h * h * c0
    A = f1 - (a0 + a1 + a2)
    B = h * d1 - (a1 + 2.0 * a2)
    C = h * h * c1 - 2.0 * a2
    a3 = 10.0 * A - 4.0 * B + 0.5 * C
    a4 = -15.0 * A + 7.0 * B - C
    a5 = 6.0 * A - 3.0 * B + 0.5 * C
    return np.stack(np.broadcast_arrays(a0, a1, a2, a3, a4, a5))


def quintic_hermite_eval(coef, h, t):
    """p, dp/dx, d2p/dx2 of :func:`quintic_hermite_coefficients` at local t (Horner)."""
    a0, a1, a2, a3, a4, a5 = coef
    p = a0 + t * (a1 + t * (a2 + t * (a3 + t * (a4 + t * a5))))
    dp = a1 + t * (2.0 * a2 + t * (3.0 * a3 + t * (4.0 * a4 + t * 5.0 * a5)))
    d2p = 2.0 * a2 + t * (6.0 * a3 + t * (12.0 * a4 + t * 20.0 * a5))
    return p, dp / h, d2p / (h * h)


@njit(cache=True)
def _locate(nodes, x, guess):
    """Cell a with nodes[a] <= x < nodes[a+1] (x inside [nodes[0], nodes[-1]], nodes strictly
    increasing; the last cell for x = nodes[-1]): a check of the guess and its successor
    (queries in increasing order land there), else a galloping search from the guess (steps
    doubling away from it until the cell is bracketed) closed by bisection, so a query near the
    previous one costs the logarithm of the distance, not of the table size."""
    n = nodes.size
    if 0 <= guess < n - 1 and nodes[guess] <= x:
        if x < nodes[guess + 1] or guess == n - 2:
            return guess
        if guess + 2 < n and x < nodes[guess + 2]:
            return guess + 1
        a = guess + 1  # nodes[a] <= x
        step = 2
        b = a + step
        while b < n - 1 and nodes[b] <= x:
            a = b
            step *= 2
            b = a + step
        if b > n - 1:
            b = n - 1
    elif 0 < guess < n:  # nodes[guess] > x (or guess is the last node): gallop down
        b = guess
        step = 1
        a = b - step
        while a > 0 and nodes[a] > x:
            b = a
            step *= 2
            a = b - step
        if a < 0:
            a = 0
    else:
        a, b = 0, n - 1
    while b - a > 1:  # nodes[a] <= x and (x < nodes[b] or b = n - 1)
        m = (a + b) >> 1
        if nodes[m] <= x:
            a = m
        else:
            b = m
    return a


@njit(cache=True, inline="always")
def _cell_poly(c, w, t, order):
    """Derivative ``order`` (0, 1, 2) of the quintic with coefficients ``c`` (six, in the local
    ``t`` of a cell of width ``w``) at ``t``."""
    if order == 0:
        return c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))))
    if order == 1:
        return (c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])))) / w
    return (2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]))) / (w * w)


@njit(cache=True, inline="always")
def _in_cell(nodes, rows, x, order, a):
    """Derivative ``order`` at x of the table's quintic on cell ``a`` (which holds x)."""
    w = nodes[a + 1] - nodes[a]
    return _cell_poly(rows[a], w, (x - nodes[a]) / w, order)


@njit(cache=True)
def _quintic_at(nodes, rows, x, lo, hi, order, left, right, a):
    """Derivative ``order`` (0, 1, 2) at x of the piecewise quintic with coefficients
    ``rows[k]`` (local t on [nodes[k], nodes[k+1]]; one row per cell, so an evaluation reads one
    cache line) continued beyond [lo, hi] as straight lines of slope ``left`` / ``right`` (value
    continuous at lo, hi); ``a`` is the cell guess. Returns (value, cell)."""
    if x < lo or x > hi:
        if order == 0:
            if x < lo:
                return rows[0, 0] + left * (x - lo), a
            c = rows[nodes.size - 2]
            return c[0] + c[1] + c[2] + c[3] + c[4] + c[5] + right * (x - hi), a
        return ((left if x < lo else right) if order == 1 else 0.0), a
    a = _locate(nodes, x, a)
    return _in_cell(nodes, rows, x, order, a), a


@njit(cache=True)
def _centred_difference(nodes, rows, s, half, lo, hi, order, left, right):
    """(P^(order)(s + half) - P^(order)(s - half)) / (2 half) for the piecewise quintic P of
    :func:`_quintic_at`, at every s (one pass, cell guesses carried along). Points whose two
    ends lie inside [lo, hi] take the inlined in-table evaluation (about three times faster
    than the general routine, which takes the rest)."""
    out = np.empty(s.size)
    a, b = 0, 0
    for i in range(s.size):
        x1 = s[i] + half
        x0 = s[i] - half
        if lo <= x0 and x1 <= hi:
            a = _locate(nodes, x1, a)
            b = _locate(nodes, x0, b)
            p = _in_cell(nodes, rows, x1, order, a)
            q = _in_cell(nodes, rows, x0, order, b)
        else:
            p, a = _quintic_at(nodes, rows, x1, lo, hi, order, left, right, a)
            q, b = _quintic_at(nodes, rows, x0, lo, hi, order, left, right, b)
        out[i] = (p - q) / (2.0 * half)
    return out


def _refine(profile, s, lo, hi, u0, R, iters=60, corners=None):
    """Safeguarded Newton for dF/du = h'(s+u) - u/w = 0 inside [lo, hi] (arrays), iterating
    only on the positions whose step still exceeds 1e-12 R (F is stationary there, so its
    value is then exact to round-off).  A bracket narrower than 1e-9 R around a
    slope-break point (``corners``) stops: it is closing on that kink, which the caller
    evaluates as a corner candidate.  Returns the offset, F there and the residual dF/du."""
    u, lo, hi = u0.copy(), np.array(lo, dtype=float), np.array(hi, dtype=float)
    act = np.arange(u.size)
    corners = np.zeros(0) if corners is None else corners
    for _ in range(iters):
        ua, sa = u[act], s[act]
        w = np.sqrt(np.maximum(R * R - ua * ua, 1e-300))
        g = profile.slope(sa + ua) - ua / w
        gp = profile.curvature(sa + ua) - R * R / w**3
        # a maximum has g > 0 on its left, g < 0 on its right: shrink the bracket
        la = np.where(g > 0.0, ua, lo[act])
        ha = np.where(g < 0.0, ua, hi[act])
        lo[act], hi[act] = la, ha
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = ua - g / gp
        ok = np.isfinite(newton) & (newton > la) & (newton < ha) & (gp < 0.0)
        u_new = np.where(ok, newton, 0.5 * (la + ha))
        moving = np.abs(u_new - ua) > 1e-12 * R
        if corners.size:
            k = np.searchsorted(corners, sa + la, side="left")
            on_kink = (k < corners.size) & (corners[np.minimum(k, corners.size - 1)] <= sa + ha)
            moving &= ~(on_kink & (ha - la < 1e-9 * R))
        u[act] = u_new
        act = act[moving]
        if act.size == 0:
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
    xi = flat.copy()
    z = profile.height(flat)
    slope = np.zeros_like(flat)
    curv = np.zeros_like(flat)
    at_corner = np.zeros(flat.shape, dtype=bool)
    # the window [s - R, s + R] lies on a flat stretch: the wheel rests at xi = s
    reach = _merge_intervals(nonflat_intervals(profile) + np.array([-R, R]))
    busy = np.flatnonzero(_in_intervals(flat, reach) >= 0)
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
            # refine the sampled maxima only (the other picks are not peaks)
            u = grid[jj].copy()
            val = np.full(sb.size, -np.inf)
            vi = np.flatnonzero(valid)
            if vi.size:
                u[vi], val[vi], _ = _refine(profile, sb[vi], lo[vi], hi[vi], grid[jj][vi], R, corners=corners)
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
    formulas.  Where the wheel's reach ``[s - R, s + R]`` lies on a flat stretch of the
    profile (:func:`nonflat_intervals`) the path is that flat ground, without a search.

    ``tolerance=None``: ``height``, ``slope`` and ``curvature`` are the exact contact
    search (:func:`wheel_contact`; the last evaluation is cached, so the three at the same
    positions search once).  ``tolerance`` (m) given: they come from a :class:`PathTable`
    built once over the queried range, within ``tolerance`` in height, ``100 tolerance`` /m
    in slope and ``1e4 tolerance`` /m^2 in curvature of the exact search.
    :meth:`contact` and :meth:`contact_point` always search.
    """

    def __init__(self, profile: Profile, radius: float, samples: int = 401, corners=None,
                 tolerance: float | None = None):
        if not isinstance(profile, Profile):
            raise TerrainError(f"profile must be a Profile, got {type(profile).__name__}")
        self.profile = profile
        self.radius = float(radius)
        if not (np.isfinite(self.radius) and self.radius > 0.0):
            raise TerrainError(f"wheel radius must be > 0 m, got {radius}", key="radius")
        if tolerance is not None and not (np.isfinite(tolerance) and tolerance > 0.0):
            raise TerrainError(f"path tolerance must be > 0 m, got {tolerance}", key="tolerance")
        self.samples = int(samples)
        self.tolerance = None if tolerance is None else float(tolerance)
        self.corners = profile_corners(profile) if corners is None else np.unique(np.asarray(corners, float))
        self._cache_key = None
        self._cache = None
        self.table = None
        self._table_key = None
        self._table_values = None

    def contact(self, s) -> dict:
        """:func:`wheel_contact` at ``s`` (cached for the last ``s``)."""
        s = np.asarray(s, dtype=float)
        key = (s.shape, s.tobytes())
        if key != self._cache_key:
            self._cache = wheel_contact(self.profile, s, self.radius, self.samples, self.corners)
            self._cache_key = key
        return self._cache

    def _tabulated(self, s, which):
        s = np.asarray(s, dtype=float)
        if s.size == 0:
            return np.zeros(s.shape)
        lo, hi = float(s.min()), float(s.max())
        if self.table is None or lo < self.table.lo or hi > self.table.hi:
            if self.table is not None:
                lo, hi = min(lo, self.table.lo), max(hi, self.table.hi)
            self.table = PathTable(self, lo, hi, self.tolerance)
            self._table_key = None
        key = (s.shape, s.tobytes())
        if key != self._table_key:
            self._table_values = self.table.evaluate(s)
            self._table_key = key
        return self._table_values[which]

    def height(self, s):
        return self.contact(s)["z"] if self.tolerance is None else self._tabulated(s, 0)

    def slope(self, s):
        return self.contact(s)["slope"] if self.tolerance is None else self._tabulated(s, 1)

    def curvature(self, s):
        return self.contact(s)["curvature"] if self.tolerance is None else self._tabulated(s, 2)

    def contact_point(self, s):
        """Ground position xi*(s) touched by the wheel (m)."""
        return self.contact(s)["xi"]

    @property
    def extent(self) -> tuple[float, float]:
        e0, e1 = self.profile.extent
        lo = min(e0, self.corners.min()) if self.corners.size else e0
        hi = max(e1, self.corners.max()) if self.corners.size else e1
        return (lo - self.radius, hi + self.radius)


class PathTable:
    """A wheel-centre path tabulated once for fast evaluation on long courses.

    Nodes cover the reach of the non-flat stretches ``[a - R, b + R]`` inside ``[lo, hi]``
    (elsewhere the path is the flat ground), first ``initial_step`` apart.  At every node
    the exact search (:func:`wheel_contact`) gives z, z', z''; between two nodes the path
    is their quintic Hermite interpolant.  A cell is accepted when, at its midpoint, the
    interpolant is within ``tol/4`` of the exact height and ``1e4 tol/4`` of the exact
    curvature, ``w/2`` times the curvature error is within ``100 tol/4`` (the slope error:
    it vanishes at both ends, so it is at most w/2 times the largest curvature error), and
    the contact is regular across it (same kind, smooth or on one corner, no slope break
    of the profile crossed, the contact point moving linearly to 10 %); otherwise it is
    halved, down to ``kink_step`` for an irregular cell and ``min_step`` for the others.
    For a path that is C^6 on the cell the interpolation error is
    ``f^(6)(x) (x - a)^3 (x - b)^3 / 720`` (Burden & Faires, Numerical Analysis,
    sec. 3.4), whose value and second derivative peak at the midpoint, so the midpoint
    check bounds the error to leading order.  Cells still failing at that size (they hold
    a kink of the path: a contact jump, a corner touch-down, a curvature jump of the
    profile under the contact) are evaluated by the exact search.
    """

    def __init__(self, path: WheelCentrePath, lo: float, hi: float, tol: float,
                 initial_step: float | None = None, min_step: float = 1e-5, kink_step: float = 1e-3):
        R = path.radius
        self.path, self.lo, self.hi, self.tol = path, float(lo), float(hi), float(tol)
        step = R / 16.0 if initial_step is None else float(initial_step)
        reach = _merge_intervals(nonflat_intervals(path.profile) + np.array([-R, R]))
        reach = np.column_stack((np.maximum(reach[:, 0], lo), np.minimum(reach[:, 1], hi))) if reach.size else reach
        self.reach = reach[reach[:, 1] >= reach[:, 0]] if reach.size else reach
        self.exact_evaluations = 0
        if self.reach.shape[0] == 0:
            self.nodes = np.zeros(0)
            return
        pieces, starts = [], []
        for a, b in self.reach:
            n = max(1, int(np.ceil((b - a) / step)))
            pieces.append(np.linspace(a, b, n + 1))
        x = np.concatenate(pieces)
        first = np.cumsum([0] + [p.size for p in pieces])
        store = {k: v for k, v in self._exact(x).items()}
        # pending cells: index pairs into the node store (cells inside one reach interval)
        left = np.concatenate([np.arange(first[i], first[i + 1] - 1) for i in range(len(pieces))])
        right = left + 1
        exact_cells = []
        corners = path.corners
        while left.size:
            xa, xb = store["s"][left], store["s"][right]
            xm = 0.5 * (xa + xb)
            mid = self._exact(xm)
            w = xb - xa
            coef = quintic_hermite_coefficients(w, store["z"][left], store["slope"][left], store["curvature"][left],
                                                store["z"][right], store["slope"][right], store["curvature"][right])
            pz, _, pc = quintic_hermite_eval(coef, w, 0.5)
            ez, ec = np.abs(pz - mid["z"]), np.abs(pc - mid["curvature"])
            ka, kb, km = store["corner"][left], store["corner"][right], mid["corner"]
            ia, ib = store["xi"][left], store["xi"][right]
            same_kind = (ka == kb) & (kb == km) & (~ka | (ia == ib))
            lin = np.abs(mid["xi"] - 0.5 * (ia + ib)) <= 0.1 * np.abs(ib - ia) + 1e-12 * R
            if corners.size:
                crossed = (np.searchsorted(corners, np.minimum(ia, ib), side="right")
                           < np.searchsorted(corners, np.maximum(ia, ib), side="left"))
            else:
                crossed = np.zeros(left.shape, dtype=bool)
            regular = same_kind & lin & ~crossed
            # checked at a quarter of the promised bounds: the midpoint error is the leading term
            q = 0.25 * tol
            ok = regular & (ez <= q) & (ec <= 1e4 * q) & (0.5 * w * ec <= 1e2 * q)
            bad = ~ok
            small = bad & ((0.5 * w < min_step) | (~regular & (0.5 * w < kink_step)))
            exact_cells.append(np.column_stack((xa[small], xb[small])))
            split = bad & ~small
            n0 = store["s"].size
            new_idx = n0 + np.arange(int(split.sum()))
            for key in store:
                store[key] = np.concatenate((store[key], mid[key][split]))
            left, right = (np.concatenate((left[split], new_idx)), np.concatenate((new_idx, right[split])))
        order = np.argsort(store["s"], kind="stable")
        for key in store:
            store[key] = store[key][order]
        self.nodes = store["s"]
        w = np.diff(self.nodes)
        w_safe = np.where(w > 0.0, w, 1.0)
        self._coef = quintic_hermite_coefficients(w_safe, store["z"][:-1], store["slope"][:-1], store["curvature"][:-1],
                                                  store["z"][1:], store["slope"][1:], store["curvature"][1:])
        self._width = w_safe
        exact_cells = np.concatenate(exact_cells) if exact_cells else np.zeros((0, 2))
        self.exact_cells = exact_cells
        self._exact_flag = np.zeros(max(self.nodes.size - 1, 0), dtype=bool)
        if exact_cells.size:
            k = np.searchsorted(self.nodes, 0.5 * exact_cells.sum(axis=1), side="right") - 1
            self._exact_flag[k] = True

    def _exact(self, x):
        self.exact_evaluations += x.size
        c = wheel_contact(self.path.profile, x, self.path.radius, self.path.samples, self.path.corners)
        return {"s": x, "z": c["z"], "slope": c["slope"], "curvature": c["curvature"], "xi": c["xi"],
                "corner": c["corner"]}

    def evaluate(self, s):
        """(height, slope, curvature) at ``s`` (any shape inside [lo, hi])."""
        s = np.asarray(s, dtype=float)
        flat = s.ravel()
        z = self.path.profile.height(flat) if flat.size else np.zeros(0)
        slope = np.zeros(flat.shape)
        curv = np.zeros(flat.shape)
        inside = np.flatnonzero(_in_intervals(flat, self.reach) >= 0) if self.nodes.size > 1 else np.zeros(0, int)
        if inside.size:
            x = flat[inside]
            k = np.clip(np.searchsorted(self.nodes, x, side="right") - 1, 0, self.nodes.size - 2)
            w = self._width[k]
            p, dp, d2p = quintic_hermite_eval(self._coef[:, k], w, (x - self.nodes[k]) / w)
            z[inside], slope[inside], curv[inside] = p, dp, d2p
            ex = self._exact_flag[k]
            if np.any(ex):
                sel = inside[ex]
                c = self._exact(flat[sel])
                z[sel], slope[sel], curv[sel] = c["z"], c["slope"], c["curvature"]
        return z.reshape(s.shape), slope.reshape(s.shape), curv.reshape(s.shape)


class BridgedProfile(Profile):
    """Profile averaged over a contact length ``length`` (the fixed-footprint model;
    see the module docstring).

    The primitive ``P(x) = integral of h`` is exact at nodes ``panel`` apart on the
    non-flat stretches (Gauss-Legendre, 8 points, on panels that never straddle a slope
    break) and a single panel across each flat stretch (where ``P`` is linear); between
    nodes it is the quintic Hermite interpolant of ``P, P' = h, P'' = h'``, whose error is
    at most ``panel^6 / 46080 max|h^(5)|`` (Burden & Faires, sec. 3.4): below 1e-15 m for
    the obstacle shapes of :mod:`hullvib.terrain` at the default ``panel = 1 mm``. The slope
    and curvature are the same differences of the interpolant's first and second derivatives
    (the interpolated h and h', errors O(panel^5) and O(panel^4) times max|h^(5)|: 8e-11 and
    6e-7 /m on the rounded blocks of cases/apg_blocks.toml), one compiled pass instead of
    evaluating every obstacle of the course."""

    def __init__(self, profile: Profile, length: float, panel: float = 1e-3):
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
        pieces = [np.array([e0, e1], dtype=float), breaks]
        for a, b in nonflat_intervals(profile):
            a, b = max(a, e0), min(b, e1)
            if b > a:
                pieces.append(np.linspace(a, b, max(1, int(np.ceil((b - a) / panel))) + 1))
        nodes = np.unique(np.concatenate(pieces))
        self._nodes = nodes
        self._gx, self._gw = np.polynomial.legendre.leggauss(8)
        if nodes.size > 1:
            seg = self._integrate(nodes[:-1], nodes[1:])
            self._cum = np.concatenate(([0.0], np.cumsum(seg)))
            h, dh = profile.height(nodes), profile.slope(nodes)
            w = np.diff(nodes)
            # one row of six coefficients per cell (the compiled evaluation reads one cache line)
            self._rows = np.ascontiguousarray(quintic_hermite_coefficients(w, self._cum[:-1], h[:-1], dh[:-1],
                                                                           self._cum[1:], h[1:], dh[1:]).T)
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

    def _difference(self, s, order: int):
        """(P^(order)(s + L/2) - P^(order)(s - L/2)) / L of the interpolated primitive P
        (continued as h_left (x - e0) before the extent and linearly with h_right after it)."""
        s = np.asarray(s, dtype=float)
        if self._nodes.size < 2:
            return np.full(s.shape, self._h_left if order == 0 else 0.0)
        out = _centred_difference(self._nodes, self._rows, s.ravel(), 0.5 * self.length, self._nodes[0],
                                  self._nodes[-1], order, self._h_left, self._h_right)
        return out.reshape(s.shape)

    def height(self, s):
        return self._difference(s, 0)

    def slope(self, s):
        return self._difference(s, 1)

    def curvature(self, s):
        return self._difference(s, 2)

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
