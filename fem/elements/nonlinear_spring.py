"""Nonlinear scalar spring and damper laws, vectorised over springs.

A nonlinear element acts on one scalar *deflection* ``delta`` (springs) or relative
velocity ``ddelta/dt`` (dampers). Sign convention:

* a 2-node element ``(a, b)`` along global DOF ``d`` has ``delta = u_b[d] - u_a[d]``;
  a node-to-ground element on node ``a`` has ``delta = u_a[d] - u_ground``. The caller
  writes this as ``delta = D_f u_f + D_p u_p`` with sparse operators ``D``.
* ``F(delta) = dV/ddelta`` (V the stored energy), so the internal force on the DOFs is
  ``D^T F(delta)`` and the tangent stiffness ``D^T diag(dF/ddelta) D``.
* The suspension cells are written (hull point, wheel) in z, so ``delta > 0`` is
  compression and ``F > 0`` pushes the hull up and the wheel down.

Laws (``make_spring_law(spec)`` with ``spec`` the TOML inline table ``law = {...}``):

``{type = "table", deflection = [...], force = [...], interpolation = "pchip" | "linear", preload = 0}``
    Force-deflection table, strictly increasing deflection. ``"pchip"`` (default) is the
    monotone piecewise-cubic Hermite interpolant of Fritsch & Carlson (SIAM J. Numer.
    Anal. 17, 1980) with the slopes of Fritsch & Butland (SIAM J. Sci. Stat. Comput. 5,
    1984: weighted harmonic mean of the secants, zero at local extrema) and the
    shape-preserving three-point end slopes of Moler, *Numerical Computing with MATLAB*
    (2004), sec. 3.4 (the same interpolant as MATLAB ``pchip`` and SciPy
    ``PchipInterpolator``); it is C1 and monotone where the data are. ``"linear"`` is
    piecewise linear. Beyond the table the force is extrapolated linearly with the end
    slopes. ``preload`` is added to the force.
``{type = "polynomial", coefficients = [c0, c1, ...]}``
    ``F = sum_i c_i delta^i``.
``{type = "hydrogas", p0 = Pa, area = m^2, volume = m^3, n = 1.4}``
    Polytropic gas spring (Solomon & Padmanabhan, J. Terramechanics 48, 2011):
    ``F = p0 A (V0 / (V0 - A delta))^n``, ``dF/ddelta = n A F / (V0 - A delta)``.
    The static gas force ``p0 A`` at ``delta = 0`` IS included (``delta`` is measured
    from the charge state p0, V0), so the law carries the weight by itself and the
    static deflection is where ``F`` equals the station load. Compression must stay
    below ``V0 / A``; beyond it :class:`SpringRangeError` is raised (the element group
    turns it into a ModelError naming the spring).
``{type = "linear", k = N/m}``
    ``F = k delta``.

Dampers (``make_damper_law``): ``{type = "linear", c = N s/m}`` (``F = c v``) and
``{type = "quadratic", c = N s^2/m^2}`` (``F = c |v| v``, the turbulent orifice law of
hydro-gas units).

Every law packs itself as ``(kind, params)`` (:meth:`SpringLaw.packed`). The laws are
evaluated by ONE implementation, the compiled :func:`spring_eval` / :func:`damper_eval` over
packed parameters: the step kernels of :mod:`hullvib.analyses.newton_steps` call them
directly, and :meth:`SpringLaw.evaluate` / :meth:`DamperLaw.evaluate` call the same
functions, so what the law tests check is what the integrators run.
"""

from __future__ import annotations

import abc

import numpy as np
from hullvib.compiled import njit

from hullvib.errors import ModelError

__all__ = [
    "SpringLaw",
    "TableLaw",
    "PolynomialLaw",
    "HydrogasLaw",
    "DamperLaw",
    "SpringRangeError",
    "SpringOutOfRange",
    "make_spring_law",
    "make_damper_law",
    "SPRING_LAW_CLASSES",
    "DAMPER_PARAMETERS",
    "pchip_slopes",
    "NonlinearElements",
    "LAW_TABLE",
    "LAW_POLYNOMIAL",
    "LAW_HYDROGAS",
    "LAW_CONTACT",
    "LAW_STOPS",
    "ContactLaw",
    "StopsLaw",
    "DAMPER_LINEAR",
    "DAMPER_QUADRATIC",
    "spring_eval",
    "damper_eval",
    "law_buffers",
]

LAW_TABLE, LAW_POLYNOMIAL, LAW_HYDROGAS, LAW_CONTACT, LAW_STOPS = 0, 1, 2, 3, 4
DAMPER_LINEAR, DAMPER_QUADRATIC, DAMPER_BILINEAR, DAMPER_BLOW_OFF = 0, 1, 2, 3


# ------------------------------------------------------- compiled evaluation


@njit(cache=True)
def spring_eval(kinds, offs, params, delta, F, k):
    """Forces ``F`` and tangents ``k`` of springs ``i`` with law ``kinds[i]`` at ``params[offs[i]:]``.

    Layouts (see the ``packed`` methods): table ``[n, slope_before, slope_after, x (n),
    y (n), d_right (n-1), d_left (n-1)]`` in Hermite form; polynomial ``[nc, c_0 .. c_{nc-1}]``
    (Horner); hydro-gas ``[p0, A, V0, n]``; contact ``[k, gap]``; stops ``[k, jounce, rebound]``.
    At a kink the one-sided rate of the loaded side is taken only strictly beyond it (a
    contact exactly at ``gap`` has rate 0). Returns -1, or the index of the first spring
    outside its law's range (hydro-gas gas volume ``V0 - A delta <= 0``).
    """
    for i in range(delta.shape[0]):
        z = delta[i]
        o = offs[i]
        kind = kinds[i]
        if kind == LAW_TABLE:
            n = int(params[o])
            xo = o + 3
            yo = xo + n
            dro = yo + n
            dlo = dro + n - 1
            if z < params[xo]:
                F[i] = params[yo] + params[o + 1] * (z - params[xo])
                k[i] = params[o + 1]
            elif z > params[xo + n - 1]:
                F[i] = params[yo + n - 1] + params[o + 2] * (z - params[xo + n - 1])
                k[i] = params[o + 2]
            else:
                lo = 0
                hi = n - 1
                while hi - lo > 1:
                    mid = (lo + hi) // 2
                    if params[xo + mid] <= z:
                        lo = mid
                    else:
                        hi = mid
                x0 = params[xo + lo]
                h = params[xo + lo + 1] - x0
                t = (z - x0) / h
                t2 = t * t
                t3 = t2 * t
                y0 = params[yo + lo]
                y1 = params[yo + lo + 1]
                dr = params[dro + lo]
                dl = params[dlo + lo]
                F[i] = (2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * h * dr + (3 * t2 - 2 * t3) * y1 \
                    + (t3 - t2) * h * dl
                k[i] = (6 * t2 - 6 * t) * (y0 - y1) / h + (3 * t2 - 4 * t + 1) * dr + (3 * t2 - 2 * t) * dl
        elif kind == LAW_POLYNOMIAL:
            nc = int(params[o])
            f = params[o + nc]
            g = 0.0
            for j in range(nc - 2, -1, -1):
                g = g * z + f
                f = f * z + params[o + 1 + j]
            F[i] = f
            k[i] = g
        elif kind == LAW_CONTACT:
            kc = params[o]
            pen = z - params[o + 1]
            if pen > 0.0:
                F[i] = kc * pen
                k[i] = kc
            else:
                F[i] = 0.0
                k[i] = 0.0
        elif kind == LAW_STOPS:
            kc = params[o]
            up = z - params[o + 1]
            down = z + params[o + 2]
            if up > 0.0:
                F[i] = kc * up
                k[i] = kc
            elif down < 0.0:
                F[i] = kc * down
                k[i] = kc
            else:
                F[i] = 0.0
                k[i] = 0.0
        else:
            p0 = params[o]
            A = params[o + 1]
            V0 = params[o + 2]
            ne = params[o + 3]
            gas = V0 - A * z
            if not gas > 0.0:
                return i
            f = p0 * A * (V0 / gas) ** ne
            F[i] = f
            k[i] = ne * A * f / gas
    return -1


@njit(cache=True)
def law_buffers(ns, nd):
    """Work arrays of the compiled Newton kernels: spring deflections, forces and rates (ns,),
    damper velocities, forces and rates (nd,)."""
    return np.zeros(ns), np.zeros(ns), np.zeros(ns), np.zeros(nd), np.zeros(nd), np.zeros(nd)


@njit(cache=True)
def damper_eval(kinds, offs, params, vel, F, c):
    """Forces ``F`` and tangents ``c = dF/dv`` of dampers.

    Layouts: linear ``[c]`` (``c v``); quadratic ``[c]`` (``c |v| v``); bilinear
    ``[c_jounce, c_rebound]`` (``c v`` with the coefficient of the direction, ``v > 0``
    compression); blow-off ``[c_j, c_r, v_knee, c_j_after, c_r_after]`` (bilinear up to
    ``|v| = v_knee``, then the after-knee slopes: a continuous, piecewise-linear force).
    """
    for i in range(vel.shape[0]):
        o = offs[i]
        cc = params[o]
        kind = kinds[i]
        w = vel[i]
        if kind == DAMPER_LINEAR:
            F[i] = cc * w
            c[i] = cc
        elif kind == DAMPER_BILINEAR or kind == DAMPER_BLOW_OFF:
            cj = params[o]
            cr = params[o + 1]
            cw = cj if w > 0.0 else cr
            F[i] = cw * w
            c[i] = cw
            if kind == DAMPER_BLOW_OFF:
                vk = params[o + 2]
                if w > vk:
                    F[i] = cj * vk + params[o + 3] * (w - vk)
                    c[i] = params[o + 3]
                elif w < -vk:
                    F[i] = -cr * vk + params[o + 4] * (w + vk)
                    c[i] = params[o + 4]
        else:
            av = abs(vel[i])
            F[i] = cc * av * vel[i]
            c[i] = 2.0 * cc * av


def _evaluate_one_law(evaluator, law, x):
    """Evaluate one law on an array through the compiled evaluator; returns (F, dF, bad)."""
    z = np.asarray(x, dtype=float)
    flat = np.ascontiguousarray(z.ravel())
    n = flat.size
    F = np.empty(n)
    d = np.empty(n)
    bad = evaluator(np.full(n, law.kind, dtype=np.int64), np.zeros(n, dtype=np.int64), law.packed(), flat, F, d)
    return F.reshape(z.shape), d.reshape(z.shape), bad


class SpringRangeError(ValueError):
    """A deflection outside a law's admissible range; ``index`` are the offending entries."""

    def __init__(self, message: str, index: np.ndarray):
        super().__init__(message)
        self.index = np.asarray(index, dtype=np.int64)


class SpringOutOfRange(ModelError):
    """A spring of a :class:`NonlinearElements` group left its law's range; ``spring`` is its index."""

    def __init__(self, message: str, spring: int):
        super().__init__(message)
        self.spring = int(spring)


# ----------------------------------------------------------------------- helpers


def pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Knot slopes of the monotone piecewise-cubic Hermite interpolant.

    Interior: ``d_k = 0`` where the secants ``m_{k-1}, m_k`` differ in sign or one is
    zero, else ``(w1 + w2) / (w1 / m_{k-1} + w2 / m_k)`` with ``w1 = 2 h_k + h_{k-1}``,
    ``w2 = h_k + 2 h_{k-1}`` (Fritsch & Butland 1984). Ends: the three-point estimate
    ``((2 h0 + h1) m0 - h0 m1) / (h0 + h1)``, set to 0 if its sign differs from m0's and
    limited to ``3 m0`` if m0, m1 differ in sign (Moler 2004, sec. 3.4). Two knots: the
    secant at both.

    Parameters
    ----------
    x : (n,) strictly increasing; y : (n,)

    Returns
    -------
    d : (n,)
    """
    h = np.diff(x)
    m = np.diff(y) / h
    n = x.size
    if n == 2:
        return np.array([m[0], m[0]])
    d = np.zeros(n)
    m0, m1 = m[:-1], m[1:]
    w1 = 2.0 * h[1:] + h[:-1]
    w2 = h[1:] + 2.0 * h[:-1]
    ok = (np.sign(m0) == np.sign(m1)) & (m0 != 0.0) & (m1 != 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        d[1:-1] = np.where(ok, (w1 + w2) / (w1 / np.where(ok, m0, 1.0) + w2 / np.where(ok, m1, 1.0)), 0.0)

    def edge(h0, h1, ma, mb):
        e = ((2.0 * h0 + h1) * ma - h0 * mb) / (h0 + h1)
        if np.sign(e) != np.sign(ma):
            return 0.0
        if np.sign(ma) != np.sign(mb) and abs(e) > 3.0 * abs(ma):
            return 3.0 * ma
        return e

    d[0] = edge(h[0], h[1], m[0], m[1])
    d[-1] = edge(h[-1], h[-2], m[-1], m[-2])
    return d


# ------------------------------------------------------------------------- laws


class SpringLaw(abc.ABC):
    """A scalar force-deflection law ``F(delta)``; subclasses implement :meth:`evaluate`."""

    kind: int = -1
    law_type: str = ""             # the case-file ``type``
    description: str = ""

    @abc.abstractmethod
    def evaluate(self, delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Force (N) and tangent ``dF/ddelta`` (N/m) at deflections ``delta (n,)`` (m)."""

    @abc.abstractmethod
    def packed(self) -> np.ndarray:
        """Parameters as one float array for the compiled kernel (layout per kind)."""

    @abc.abstractmethod
    def typical_stiffness(self) -> float:
        """A representative rate (N/m) of the law, used to regularise singular starts."""


class TableLaw(SpringLaw):
    """Tabulated force-deflection curve (pchip or linear), linear extrapolation, preload.

    Stored in Hermite form per segment: ``F = y_i H00 + h d^R_i H10 + y_{i+1} H01 + h d^L_i H11``
    with ``d^R_i`` the slope at the left end and ``d^L_i`` at the right end of segment i
    (equal to the secant for linear interpolation).
    """

    law_type = "table"
    kind = LAW_TABLE

    def __init__(self, deflection, force, interpolation: str = "pchip", preload: float = 0.0):
        x = np.asarray(deflection, dtype=float).ravel()
        y = np.asarray(force, dtype=float).ravel()
        if x.size < 2:
            raise ValueError(f"law.deflection: a table needs at least 2 points, got {x.size}")
        if y.size != x.size:
            raise ValueError(f"law.force: has {y.size} entries but deflection has {x.size}")
        bad = np.flatnonzero(np.diff(x) <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            raise ValueError(f"law.deflection: must be strictly increasing; entry {i} ({x[i]:g}) is not greater "
                             f"than entry {i - 1} ({x[i - 1]:g})")
        if interpolation not in ("pchip", "linear"):
            raise ValueError(f"law.interpolation: must be 'pchip' or 'linear', got {interpolation!r}")
        self.x = x
        self.y = y + float(preload)
        self.preload = float(preload)
        self.interpolation = interpolation
        secant = np.diff(y) / np.diff(x)
        if interpolation == "pchip":
            d = pchip_slopes(x, y)
            self.d_right, self.d_left = d[:-1].copy(), d[1:].copy()
        else:
            self.d_right, self.d_left = secant.copy(), secant.copy()
        self.slope_before = float(self.d_right[0])
        self.slope_after = float(self.d_left[-1])
        self.description = f"table ({interpolation}, {x.size} points, preload {preload:g} N)"

    def evaluate(self, delta):
        F, k, _ = _evaluate_one_law(spring_eval, self, delta)
        return F, k

    def typical_stiffness(self):
        return float(np.max(np.abs(np.diff(self.y) / np.diff(self.x))))

    def packed(self):
        n = self.x.size
        return np.concatenate(([float(n), self.slope_before, self.slope_after], self.x, self.y,
                               self.d_right, self.d_left))


class PolynomialLaw(SpringLaw):
    """``F = sum_i c_i delta^i`` (Horner)."""

    law_type = "polynomial"
    kind = LAW_POLYNOMIAL

    def __init__(self, coefficients):
        self.c = np.asarray(coefficients, dtype=float).ravel()
        self.description = "polynomial " + str(self.c.tolist())

    def evaluate(self, delta):
        F, k, _ = _evaluate_one_law(spring_eval, self, delta)
        return F, k

    def typical_stiffness(self):
        return float(abs(self.c[1])) if self.c.size > 1 and self.c[1] != 0 else float(np.max(np.abs(self.c)))

    def packed(self):
        return np.concatenate(([float(self.c.size)], self.c))


class HydrogasLaw(SpringLaw):
    """Polytropic gas spring ``F = p0 A (V0 / (V0 - A delta))^n`` (static gas force included)."""

    law_type = "hydrogas"
    kind = LAW_HYDROGAS

    def __init__(self, p0: float, area: float, volume: float, n: float = 1.4):
        self.p0, self.area, self.volume, self.n = float(p0), float(area), float(volume), float(n)
        self.max_compression = self.volume / self.area
        self.description = f"hydrogas p0 {p0:g} Pa, A {area:g} m^2, V0 {volume:g} m^3, n {n:g}"

    def evaluate(self, delta):
        F, k, bad = _evaluate_one_law(spring_eval, self, delta)
        if bad >= 0:
            z = np.asarray(delta, dtype=float)
            out = np.flatnonzero(~(self.volume - self.area * z.ravel() > 0.0))
            raise SpringRangeError(
                f"hydro-gas compression {float(np.max(z.ravel()[out])):.6g} m reaches the gas column length "
                f"V0/A = {self.max_compression:.6g} m", out)
        return F, k

    def typical_stiffness(self):
        return self.n * self.area * self.p0 * self.area / self.volume

    def packed(self):
        return np.array([self.p0, self.area, self.volume, self.n])


class ContactLaw(SpringLaw):
    """Compression-only contact ``F = k max(delta - gap, 0)`` (tyre / track pad on the ground).

    Potential ``V = k max(delta - gap, 0)^2 / 2``.
    """

    law_type = "contact"
    kind = LAW_CONTACT

    def __init__(self, k: float, gap: float = 0.0):
        self.k, self.gap = float(k), float(gap)
        self.description = f"contact k {self.k:g} N/m, gap {self.gap:g} m"

    def evaluate(self, delta):
        F, k, _ = _evaluate_one_law(spring_eval, self, delta)
        return F, k

    def potential(self, delta):
        """Stored energy (J) at ``delta``."""
        pen = np.maximum(np.asarray(delta, dtype=float) - self.gap, 0.0)
        return 0.5 * self.k * pen * pen

    def typical_stiffness(self):
        return self.k

    def packed(self):
        return np.array([self.k, self.gap])


class StopsLaw(SpringLaw):
    """Bump and rebound stops: ``k (delta - jounce)`` above ``jounce``, ``k (delta + rebound)``
    below ``-rebound``, zero between (free travel). Potential ``k e^2 / 2`` of the overtravel e."""

    law_type = "stops"
    kind = LAW_STOPS

    def __init__(self, k: float, jounce: float, rebound: float):
        self.k, self.jounce, self.rebound = float(k), float(jounce), float(rebound)
        self.description = f"stops k {self.k:g} N/m, free travel +{self.jounce:g} / -{self.rebound:g} m"

    def evaluate(self, delta):
        F, k, _ = _evaluate_one_law(spring_eval, self, delta)
        return F, k

    def potential(self, delta):
        z = np.asarray(delta, dtype=float)
        e = np.maximum(z - self.jounce, 0.0) + np.minimum(z + self.rebound, 0.0)
        return 0.5 * self.k * e * e

    def typical_stiffness(self):
        return self.k

    def packed(self):
        return np.array([self.k, self.jounce, self.rebound])


#: the law class of each spring ``type`` except ``"linear"`` (a degree-1 polynomial)
SPRING_LAW_CLASSES = {"table": TableLaw, "polynomial": PolynomialLaw, "hydrogas": HydrogasLaw, "contact": ContactLaw,
                      "stops": StopsLaw}


def make_spring_law(spec: dict) -> SpringLaw:
    """The spring law of a ``law = {type = ..., ...}`` table (see the module docstring).

    The keys, their ranges and defaults are checked and filled by the case schema
    (:data:`hullvib.schema.SPRING_LAWS`) when a case is loaded; a key missing here takes the
    law class's default, and the classes keep their own invariants (a table's ordering).
    """
    params = dict(spec)
    kind = params.pop("type")
    if kind == "linear":
        law = PolynomialLaw([0.0, params["k"]])
        law.description = f"linear k {law.c[1]:g} N/m"
        return law
    return SPRING_LAW_CLASSES[kind](**params)


DAMPER_KINDS = {"linear": DAMPER_LINEAR, "quadratic": DAMPER_QUADRATIC, "bilinear": DAMPER_BILINEAR,
                "blow_off": DAMPER_BLOW_OFF}


class DamperLaw:
    """Scalar damper law ``F(v)``: linear ``c v``, quadratic ``c |v| v``, bilinear (jounce /
    rebound coefficients) or blow-off (bilinear with a knee); see :func:`damper_eval`.

    ``c`` is one coefficient, or the parameter list of the bilinear / blow-off layouts.
    """

    def __init__(self, kind: str, c):
        if kind not in DAMPER_KINDS:
            raise ValueError(f"law.type: must be one of {', '.join(DAMPER_KINDS)}, got {kind!r}")
        self.kind_name = kind
        self.kind = DAMPER_KINDS[kind]
        self.params = np.atleast_1d(np.asarray(c, dtype=float)).copy()
        self.c = float(self.params[0])
        self.description = f"{kind} damper " + ", ".join(f"{x:g}" for x in self.params)

    def evaluate(self, velocity):
        """Force (N) and ``dF/dv`` (N s/m) at relative velocities ``velocity (n,)`` (m/s)."""
        F, c, _ = _evaluate_one_law(damper_eval, self, velocity)
        return F, c

    def packed(self):
        return self.params.copy()

    def dissipated_power(self, velocity):
        """``F(v) v`` (W), the power the damper takes out."""
        F, _ = self.evaluate(velocity)
        return F * np.asarray(velocity, dtype=float)


#: parameters of each damper law, in the order :class:`DamperLaw` packs them
DAMPER_PARAMETERS = {"linear": ("c",), "quadratic": ("c",), "bilinear": ("jounce", "rebound"),
                     "blow_off": ("jounce", "rebound", "knee_velocity", "jounce_after", "rebound_after")}


def make_damper_law(spec: dict) -> DamperLaw:
    """The damper law of a ``law = {type = ..., ...}`` table (keys and ranges checked by the case
    schema, :data:`hullvib.schema.DAMPER_LAWS`, when a case is loaded)."""
    return DamperLaw(spec["type"], [spec[name] for name in DAMPER_PARAMETERS[spec["type"]]])


# ------------------------------------------------------------------ element group


def _group_by_object(laws: list) -> list[tuple[object, np.ndarray]]:
    groups: dict[int, tuple[object, list[int]]] = {}
    for i, law in enumerate(laws):
        groups.setdefault(id(law), (law, []))[1].append(i)
    return [(law, np.asarray(idx, dtype=np.int64)) for law, idx in groups.values()]


class NonlinearElements:
    """A group of scalar nonlinear springs and/or dampers acting on scalar deflections.

    Parameters
    ----------
    springs : list of SpringLaw, one per spring (objects may be shared)
    dampers : list of DamperLaw, one per damper
    names_springs, names_dampers : list of str
        Labels used in error messages (e.g. ``"suspension cell 3 (node 17 - node 31)"``).
    """

    def __init__(self, springs, dampers, names_springs, names_dampers):
        self.springs = list(springs)
        self.dampers = list(dampers)
        if len(names_springs) != len(self.springs):
            raise ValueError(f"{len(names_springs)} spring names for {len(self.springs)} springs")
        if len(names_dampers) != len(self.dampers):
            raise ValueError(f"{len(names_dampers)} damper names for {len(self.dampers)} dampers")
        self.names_springs = list(names_springs)
        self.names_dampers = list(names_dampers)
        self._spring_groups = _group_by_object(self.springs)
        self._damper_groups = _group_by_object(self.dampers)
        self._packed = self.packed()

    @property
    def n_springs(self) -> int:
        return len(self.springs)

    @property
    def n_dampers(self) -> int:
        return len(self.dampers)

    def spring_forces(self, delta):
        """Forces ``F (ns,)`` and tangents ``k_t (ns,)`` at deflections ``delta (ns,)``.

        Raises
        ------
        SpringOutOfRange (a ModelError)
            A deflection outside a law's range (hydro-gas bottoming), naming the spring.
        """
        delta = np.ascontiguousarray(delta, dtype=float)
        F = np.empty(self.n_springs)
        k = np.empty(self.n_springs)
        kinds, offs, params = self._packed[0]
        if spring_eval(kinds, offs, params, delta, F, k) >= 0:
            for law, idx in self._spring_groups:  # name the spring as the laws report it
                try:
                    law.evaluate(delta[idx])
                except SpringRangeError as exc:
                    j = int(idx[exc.index[0]])
                    raise SpringOutOfRange(f"spring {self.names_springs[j]}: {exc} (deflection {delta[j]:.6g} m)",
                                           j) from None
        return F, k

    def typical_stiffness(self) -> np.ndarray:
        """(ns,) representative rates of the springs' laws (N/m)."""
        out = np.empty(self.n_springs)
        for law, idx in self._spring_groups:
            out[idx] = law.typical_stiffness()
        return out

    def damper_forces(self, vel):
        """Forces ``F (nd,)`` and tangents ``c_t (nd,)`` at relative velocities ``vel (nd,)``."""
        vel = np.ascontiguousarray(vel, dtype=float)
        F = np.empty(self.n_dampers)
        c = np.empty(self.n_dampers)
        kinds, offs, params = self._packed[1]
        damper_eval(kinds, offs, params, vel, F, c)
        return F, c

    def packed(self):
        """Compiled-kernel form: for springs and dampers ``(kind (n,), offset (n,), params (p,))``.

        Each element's law parameters are ``params[offset[i]:]``; shared law objects are
        stored once.
        """
        def pack(laws, groups):
            kinds = np.empty(len(laws), dtype=np.int64)
            offs = np.empty(len(laws), dtype=np.int64)
            chunks, pos = [], 0
            for law, idx in groups:
                p = law.packed()
                kinds[idx] = law.kind
                offs[idx] = pos
                chunks.append(p)
                pos += p.size
            params = np.concatenate(chunks) if chunks else np.zeros(1)
            return kinds, offs, params

        return pack(self.springs, self._spring_groups), pack(self.dampers, self._damper_groups)
