"""Terrain profiles under a vehicle moving at constant speed, with exact derivatives.

A profile is a height ``h(s)`` (m) along the ground distance ``s`` (m).  The vehicle
moves in +x at constant speed ``v``; support (wheel) ``i`` sits at body position
``x_i`` and the front-most support (largest x, ``x_front``) starts a distance
``start`` before ``s = 0`` (the beginning of the obstacle course), so that

    s_i(t) = v t - start - (x_front - x_i)
    z_i(t) = h(s_i),   dz_i/dt = v h'(s_i),   d2z_i/dt2 = v**2 h''(s_i).

Derivatives are analytic (chain rule), never finite differences. The support motion itself
is :func:`hullvib.transient.prescribed_motion`.

Obstacle shapes (``s`` measured from the obstacle's start ``at``, ``0 <= u < L``):

* ``"sine"``: half-sine bump ``h = H sin(pi u / L)``.  Its slope jumps from 0 to
  ``pi H / L`` at both ends, so the support velocity steps there and the true
  acceleration has impulses at the ends; :meth:`Obstacle.evaluate` returns the
  finite interior part only.
* ``"haversine"``: ``h = H/2 (1 - cos(2 pi u / L))``; slope is continuous (C1),
  curvature jumps (finite) at the ends.
* ``"trapezoid"``: rise over ``ramp``, flat top of length ``L - 2 ramp``, fall over
  ``ramp``.  A piecewise-linear trapezoid would have Dirac accelerations at its four
  corners, so each slope change is blended over ``c = rounding * ramp`` with the
  quintic smoothstep ``S(w) = 10 w^3 - 15 w^4 + 6 w^5`` (C2 slope, so the height is
  C3).  The blends lie inside the ramps, the footprint stays exactly ``[0, L]`` and
  the top is exactly ``H``; the ramp slope is ``m = H / (ramp - c)`` and the largest
  curvature is ``|h''| = 1.875 m / c`` (``max S' = 30/16``).
"""

from __future__ import annotations

import abc

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
from scipy.interpolate import CubicSpline, make_smoothing_spline

from hullvib.errors import InputError

__all__ = [
    "TerrainError",
    "Profile",
    "FlatProfile",
    "Obstacle",
    "ObstacleSequence",
    "TableProfile",
    "load_table_profile",
    "kmh_to_ms",
]

OBSTACLE_KINDS = ("sine", "haversine", "trapezoid")


class TerrainError(InputError, ValueError):
    """Bad terrain input; an :class:`InputError` that is also a ``ValueError``."""


def kmh_to_ms(v):
    """Convert a speed from km/h to m/s (``v / 3.6``)."""
    return np.asarray(v, dtype=float) / 3.6 if np.ndim(v) else float(v) / 3.6


class Profile(abc.ABC):
    """Ground height ``h(s)`` with analytic slope ``h'(s)`` and curvature ``h''(s)``.

    All three methods take ``s`` of any shape (m) and return float arrays of that
    shape (m, -, 1/m).  :attr:`extent` is the ``(s_min, s_max)`` range outside which
    the profile is flat.
    """

    @abc.abstractmethod
    def height(self, s):
        """h(s) (m)."""

    @abc.abstractmethod
    def slope(self, s):
        """h'(s) (-)."""

    @abc.abstractmethod
    def curvature(self, s):
        """h''(s) (1/m)."""

    @property
    @abc.abstractmethod
    def extent(self) -> tuple[float, float]:
        """(s_min, s_max) outside which the profile is flat."""


class FlatProfile(Profile):
    """Level ground at height 0."""

    def height(self, s):
        return np.zeros(np.shape(s))

    slope = height
    curvature = height

    @property
    def extent(self) -> tuple[float, float]:
        return (0.0, 0.0)


def _smoothstep5(w):
    """Quintic smoothstep S(w), S'(w), S''(w) clipped to [0, 1] (S(0)=0, S(1)=1)."""
    w = np.clip(w, 0.0, 1.0)
    s = w**3 * (10.0 - 15.0 * w + 6.0 * w**2)
    ds = 30.0 * w**2 * (1.0 - w) ** 2
    d2s = 60.0 * w * (1.0 - w) * (1.0 - 2.0 * w)
    return s, ds, d2s


def _ramp_primitive(u, c):
    """Integral of S(w) from w=0 to w=u/c, times c: the height of a blended slope
    change that goes from slope 0 to slope 1 over [0, c].  Exact for u >= c:
    ``u - c/2``.  Returns (value, first, second derivative in u)."""
    w = np.clip(u / c, 0.0, 1.0)
    inside = w**4 * (2.5 - 3.0 * w + w**2)  # integral of S from 0 to w
    val = np.where(u >= c, u - 0.5 * c, c * inside)
    val = np.where(u <= 0.0, 0.0, val)
    s, ds, _ = _smoothstep5(u / c)
    return val, s, ds / c


@dataclass(frozen=True)
class Obstacle:
    """One obstacle on otherwise level ground (a shape; wrap it in
    :class:`ObstacleSequence` to get a :class:`Profile`).

    Parameters
    ----------
    kind : {"sine", "haversine", "trapezoid"}
    height : float
        Peak height H (m); negative for a pothole.
    length : float
        Footprint length L along s (m), > 0.
    at : float
        Distance s at which the obstacle begins (m).
    ramp : float or None
        Trapezoid only: horizontal length of the rise and of the fall (m),
        ``0 < ramp <= L/2``; default ``L/4``.
    rounding : float
        Trapezoid only: corner blend length as a fraction of ``ramp``,
        ``0 < rounding <= 0.5`` (default 0.1).
    """

    kind: str
    height: float
    length: float
    at: float = 0.0
    ramp: float | None = None
    rounding: float = 0.1

    def __post_init__(self):
        if self.kind not in OBSTACLE_KINDS:
            raise TerrainError(f"obstacle kind {self.kind!r} is not one of {OBSTACLE_KINDS}", key="kind")
        for name in ("height", "length", "at", "rounding"):
            if not np.isfinite(getattr(self, name)):
                raise TerrainError(f"obstacle {name} must be finite, got {getattr(self, name)!r}", key=name)
        if self.length <= 0.0:
            raise TerrainError(f"obstacle length must be > 0, got {self.length}", key="length")
        if self.kind == "trapezoid":
            ramp = 0.25 * self.length if self.ramp is None else float(self.ramp)
            if not (0.0 < ramp <= 0.5 * self.length):
                raise TerrainError(
                    f"trapezoid ramp must be in (0, length/2] = (0, {0.5 * self.length}], got {ramp}", key="ramp"
                )
            if not (0.0 < self.rounding <= 0.5):
                raise TerrainError(f"trapezoid rounding must be in (0, 0.5], got {self.rounding}", key="rounding")
            object.__setattr__(self, "ramp", ramp)

    @property
    def extent(self) -> tuple[float, float]:
        return (float(self.at), float(self.at + self.length))

    def evaluate(self, s):
        """Height (m), slope (-) and curvature (1/m) at ``s`` (any shape), zero outside
        the footprint ``[at, at + length)``."""
        u = np.asarray(s, dtype=float) - self.at
        H, L = float(self.height), float(self.length)
        inside = (u >= 0.0) & (u < L)
        if self.kind == "sine":
            k = np.pi / L
            h = H * np.sin(k * u)
            dh = H * k * np.cos(k * u)
            d2h = -H * k * k * np.sin(k * u)
        elif self.kind == "haversine":
            k = 2.0 * np.pi / L
            h = 0.5 * H * (1.0 - np.cos(k * u))
            dh = 0.5 * H * k * np.sin(k * u)
            d2h = 0.5 * H * k * k * np.cos(k * u)
        else:
            r = self.ramp
            c = self.rounding * r
            m = H / (r - c)
            # slope = m [B(u) - B(u - (r - c)) - B(u - (L - r)) + B(u - (L - c))], B a blended unit step
            h = np.zeros_like(u)
            dh = np.zeros_like(u)
            d2h = np.zeros_like(u)
            for sign, u0 in ((1.0, 0.0), (-1.0, r - c), (-1.0, L - r), (1.0, L - c)):
                v, dv, d2v = _ramp_primitive(u - u0, c)
                h += sign * m * v
                dh += sign * m * dv
                d2h += sign * m * d2v
        zero = np.zeros_like(u)
        return (np.where(inside, h, zero), np.where(inside, dh, zero), np.where(inside, d2h, zero))


class ObstacleSequence(Profile):
    """Sum of non-overlapping obstacles on level ground.

    Parameters
    ----------
    obstacles : sequence of Obstacle
        Footprints ``[at, at + length)`` must not overlap (touching is allowed).

    Raises
    ------
    TerrainError (a ValueError)
        If two footprints overlap; the message names both (by input index).
    """

    def __init__(self, obstacles: Sequence[Obstacle]):
        obstacles = tuple(obstacles)
        for i, ob in enumerate(obstacles):
            if not isinstance(ob, Obstacle):
                raise TerrainError(f"obstacle {i} is a {type(ob).__name__}, not an Obstacle")
        order = sorted(range(len(obstacles)), key=lambda i: obstacles[i].at)
        for a, b in zip(order[:-1], order[1:]):
            end_a = obstacles[a].at + obstacles[a].length
            tol = 1e-12 * max(1.0, abs(end_a))
            if obstacles[b].at < end_a - tol:
                raise TerrainError(
                    f"obstacle {b} (starts at s = {obstacles[b].at:g} m) overlaps obstacle {a} "
                    f"(occupies s = {obstacles[a].at:g} .. {end_a:g} m)"
                )
        self.obstacles = tuple(obstacles[i] for i in order)

    @classmethod
    def blocks(cls, heights, lengths, gaps, start: float = 0.0, kind: str = "trapezoid",
               ramp=None, rounding: float = 0.1) -> "ObstacleSequence":
        """A row of obstacles ("blocks") one after another.

        Parameters
        ----------
        heights, lengths : float or array (n,)
            Block heights and footprint lengths (m); scalars are broadcast.
        gaps : float or array (n-1,)
            Clear distance between the end of block i and the start of block i+1 (m), >= 0.
        start : float
            s at which the first block begins (m).
        kind, ramp, rounding
            As for :class:`Obstacle` (``ramp`` may be an array (n,)).
        """
        heights = np.atleast_1d(np.asarray(heights, dtype=float))
        n = max(heights.size, np.size(lengths), np.size(gaps) + 1, np.size(ramp) if ramp is not None else 1)
        heights = np.broadcast_to(heights, (n,))
        lengths = np.broadcast_to(np.asarray(lengths, dtype=float), (n,))
        gaps = np.broadcast_to(np.asarray(gaps, dtype=float), (n - 1,)) if n > 1 else np.zeros(0)
        if np.any(gaps < 0.0):
            raise TerrainError(f"block gaps must be >= 0, got {gaps.tolist()}", key="gaps")
        ramps = [None] * n if ramp is None else list(np.broadcast_to(np.asarray(ramp, dtype=float), (n,)))
        starts = start + np.concatenate(([0.0], np.cumsum(lengths[:-1] + gaps)))
        obs = [
            Obstacle(kind, float(h), float(L), float(a), None if r is None else float(r), rounding)
            for h, L, a, r in zip(heights, lengths, starts, ramps)
        ]
        return cls(obs)

    @property
    def extent(self) -> tuple[float, float]:
        if not self.obstacles:
            return (0.0, 0.0)
        return (self.obstacles[0].extent[0], max(ob.extent[1] for ob in self.obstacles))

    def _sum(self, s, which):
        """Evaluate each obstacle only on the samples inside its footprint (sorted, non-overlapping)."""
        s = np.asarray(s, dtype=float)
        flat = s.ravel()
        out = np.zeros(flat.shape)
        if not self.obstacles or flat.size == 0:
            return out.reshape(s.shape)
        starts = np.array([ob.at for ob in self.obstacles])
        ends = np.array([ob.at + ob.length for ob in self.obstacles])
        owner = np.searchsorted(starts, flat, side="right") - 1
        inside = owner >= 0
        inside[inside] = flat[inside] < ends[owner[inside]]
        hit = np.flatnonzero(inside)
        order = hit[np.argsort(owner[hit], kind="stable")]
        bounds = np.searchsorted(owner[order], np.arange(len(self.obstacles) + 1))
        for k, ob in enumerate(self.obstacles):
            sel = order[bounds[k]: bounds[k + 1]]
            if len(sel):
                out[sel] = ob.evaluate(flat[sel])[which]
        return out.reshape(s.shape)

    def height(self, s):
        return self._sum(s, 0)

    def slope(self, s):
        return self._sum(s, 1)

    def curvature(self, s):
        return self._sum(s, 2)


def _first_nonincreasing(distance: np.ndarray) -> int | None:
    """Index i (>= 1) of the first distance[i] <= distance[i-1], or None."""
    bad = np.nonzero(np.diff(distance) <= 0.0)[0]
    return int(bad[0]) + 1 if bad.size else None


class TableProfile(Profile):
    """Profile interpolated from a table of (distance, height) with a C2 cubic spline.

    Parameters
    ----------
    distance, height : array (n,)
        Ground distance (m), strictly increasing, and height (m); n >= 2.
    smoothing : float or None
        If given, the heights are first replaced by a penalised smoothing spline
        (``scipy.interpolate.make_smoothing_spline`` with ``lam = smoothing``)
        evaluated at the table distances; the clamped spline then interpolates those.
    end_condition : {"clamped", "natural"}
        "clamped" (default): zero slope at both ends, so the flat continuation
        outside the table is C1.  "natural": zero curvature at the ends (the slope may
        jump where the table ends).

    Outside ``[distance[0], distance[-1]]`` the height is the end value and slope and
    curvature are zero.
    """

    def __init__(self, distance, height, smoothing: float | None = None, end_condition: str = "clamped"):
        d = np.asarray(distance, dtype=float).ravel()
        h = np.asarray(height, dtype=float).ravel()
        if d.size != h.size:
            raise TerrainError(f"distance has {d.size} rows but height has {h.size}")
        if d.size < 2:
            raise TerrainError(f"a profile table needs at least 2 rows, got {d.size}")
        for name, arr in (("distance", d), ("height", h)):
            bad = np.nonzero(~np.isfinite(arr))[0]
            if bad.size:
                raise TerrainError(f"{name} in row {bad[0] + 1} is not finite ({arr[bad[0]]})", key=name)
        i = _first_nonincreasing(d)
        if i is not None:
            raise TerrainError(
                f"distance must be strictly increasing: row {i + 1} (distance {d[i]:g}) "
                f"is not greater than row {i} (distance {d[i - 1]:g})",
                key="distance",
            )
        if end_condition not in ("clamped", "natural"):
            raise TerrainError(f"end_condition must be 'clamped' or 'natural', got {end_condition!r}")
        if smoothing is not None:
            if d.size < 5:
                raise TerrainError("smoothing needs at least 5 rows")
            h = make_smoothing_spline(d, h, lam=float(smoothing))(d)
        self.distance = d
        self.table_height = h
        self._spline = CubicSpline(d, h, bc_type=end_condition, extrapolate=False)
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)

    @property
    def extent(self) -> tuple[float, float]:
        return (float(self.distance[0]), float(self.distance[-1]))

    def _inside(self, s):
        s = np.asarray(s, dtype=float)
        return s, (s >= self.distance[0]) & (s <= self.distance[-1])

    def height(self, s):
        s, inside = self._inside(s)
        outside = np.where(s < self.distance[0], self.table_height[0], self.table_height[-1])
        sc = np.clip(s, self.distance[0], self.distance[-1])
        return np.where(inside, self._spline(sc), outside)

    def slope(self, s):
        s, inside = self._inside(s)
        sc = np.clip(s, self.distance[0], self.distance[-1])
        return np.where(inside, self._d1(sc), 0.0)

    def curvature(self, s):
        s, inside = self._inside(s)
        sc = np.clip(s, self.distance[0], self.distance[-1])
        return np.where(inside, self._d2(sc), 0.0)


def load_table_profile(path, smoothing: float | None = None, end_condition: str = "clamped") -> TableProfile:
    """Read a CSV profile with header columns ``distance,height`` (m).

    Blank lines and lines starting with ``#`` are skipped; extra columns are ignored.
    Errors name the file and its 1-based line number.

    Returns
    -------
    TableProfile
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise TerrainError(f"cannot read profile file: {exc.strerror or exc}", file=str(path)) from exc
    rows = [(n, r) for n, r in enumerate(csv.reader(text.splitlines()), start=1)
            if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    if not rows:
        raise TerrainError("profile file is empty (expected a header 'distance,height')", file=str(path))
    header_line, header = rows[0]
    names = [c.strip().lower() for c in header]
    for col in ("distance", "height"):
        if col not in names:
            raise TerrainError(
                f"line {header_line}: header {header!r} has no column {col!r} (expected 'distance,height')",
                file=str(path),
            )
    i_d, i_h = names.index("distance"), names.index("height")
    lines, dist, hgt = [], [], []
    for line, r in rows[1:]:
        vals = []
        for col, idx in (("distance", i_d), ("height", i_h)):
            try:
                v = float(r[idx])
            except (IndexError, ValueError):
                cell = r[idx].strip() if idx < len(r) else "<missing>"
                raise TerrainError(f"line {line}: {col} {cell!r} is not a number", file=str(path)) from None
            if not np.isfinite(v):
                raise TerrainError(f"line {line}: {col} {v} is not finite", file=str(path))
            vals.append(v)
        lines.append(line)
        dist.append(vals[0])
        hgt.append(vals[1])
    if len(dist) < 2:
        raise TerrainError(f"a profile table needs at least 2 data rows, got {len(dist)}", file=str(path))
    i = _first_nonincreasing(np.asarray(dist))
    if i is not None:
        raise TerrainError(
            f"line {lines[i]}: distance {dist[i]:g} is not greater than the previous row's "
            f"{dist[i - 1]:g} (line {lines[i - 1]}); distance must be strictly increasing",
            file=str(path),
        )
    try:
        return TableProfile(dist, hgt, smoothing=smoothing, end_condition=end_condition)
    except TerrainError as exc:
        raise TerrainError(exc.message, file=str(path), key=exc.key) from None
