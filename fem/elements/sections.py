"""Cross-section properties of beam members.

Local axes: beam axis x, section width ``b`` along local y, height ``h`` along
local z.  ``Iy = integral z^2 dA`` (bending in the x-z plane, stiffness against
``uz``), ``Iz = integral y^2 dA`` (bending in the x-y plane).

Torsion constants
    circle, tube : exact polar moment ``J = Iy + Iz``.
    rect         : Roark's series approximation, ``J = a c^3 [1/3 - 0.21 (c/a)
                   (1 - c^4 / (12 a^4))]`` with ``a = max(b, h)``, ``c = min(b, h)``
                   (Young & Budynas, *Roark's Formulas for Stress and Strain*,
                   7th ed., Table 10.7 case 4).
    box          : Bredt-Batho thin-walled closed section on the wall mid-line,
                   ``J = 4 Am^2 / (perimeter / t) = 2 t (b-t)^2 (h-t)^2 / (b+h-2t)``.

Shear areas ``As = k A`` use Cowper's Poisson-ratio dependent shear coefficients
(G. R. Cowper, "The shear coefficient in Timoshenko's beam theory", J. Appl.
Mech. 33 (1966) 335-340), with ``nu`` an optional keyword (default 0.3):
    circle : ``k = 6 (1+nu) / (7 + 6 nu)``
    tube   : ``k = 6 (1+nu)(1+m^2)^2 / ((7+6nu)(1+m^2)^2 + (20+12nu) m^2)``,
             ``m = d_inner / d``  (tends to ``2(1+nu)/(4+3nu)`` for a thin tube)
    rect   : ``k = 10 (1+nu) / (12 + 11 nu)``
    box    : thin-walled web areas, ``Asz = 2 h t`` (the two webs parallel to z)
             and ``Asy = 2 b t`` (the two flanges parallel to y).
An ``explicit`` section without ``Asy``/``Asz`` (or with 0 / inf) gets
``inf``, i.e. no shear deformation (Euler-Bernoulli).
"""

from __future__ import annotations

import numpy as np


def _shear_area(value) -> np.ndarray:
    """An explicit shear area; absent, 0 or inf: no shear deformation (inf)."""
    if value is None:
        return np.asarray(np.inf)
    arr = np.asarray(value, dtype=float)
    return np.where(arr == 0.0, np.inf, arr)


def section_properties(shape: str, **dims) -> dict:
    """Area, second moments, torsion constant and shear areas of a beam section.

    Parameters
    ----------
    shape : {"circle", "tube", "rect", "box", "explicit"}
    **dims
        circle: ``d``; tube: ``d`` (outer diameter), ``t`` (wall, ``t < d/2``);
        rect: ``b``, ``h``; box: ``b``, ``h`` (outer), ``t`` (wall, ``2t < min(b, h)``);
        explicit: ``A``, ``Iy``, ``Iz``, ``J`` and optional ``Asy``, ``Asz``.
        Optional ``nu`` (Poisson ratio for Cowper's coefficients, default 0.3).
        Scalars or broadcastable arrays, metres.

    Returns
    -------
    dict
        ``A``, ``Iy``, ``Iz``, ``J``, ``Asy``, ``Asz`` (m^2, m^4); floats for
        scalar input, arrays otherwise.

    Raises
    ------
    ValueError
        A Poisson ratio ``nu`` outside (-1, 0.5]. The shape, the dimensions and the wall
        thickness are checked by the case schema (:class:`hullvib.schema.Section`) when the
        case is loaded; this function computes.
    """
    dims = dict(dims)
    nu = float(dims.pop("nu", 0.3))
    if not -1.0 < nu <= 0.5:
        raise ValueError(f"section '{shape}': Poisson ratio 'nu' must lie in (-1, 0.5], got {nu}")
    v = {name: np.asarray(value, dtype=float) for name, value in dims.items()}

    if shape == "circle":
        d = v["d"]
        A = np.pi * d**2 / 4.0
        Iy = Iz = np.pi * d**4 / 64.0
        J = 2.0 * Iy
        Asy = Asz = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu) * A
    elif shape == "tube":
        d, t = v["d"], v["t"]
        di = d - 2.0 * t
        A = np.pi * (d**2 - di**2) / 4.0
        Iy = Iz = np.pi * (d**4 - di**4) / 64.0
        J = 2.0 * Iy
        m2 = (di / d) ** 2
        k = 6.0 * (1.0 + nu) * (1.0 + m2) ** 2 / ((7.0 + 6.0 * nu) * (1.0 + m2) ** 2 + (20.0 + 12.0 * nu) * m2)
        Asy = Asz = k * A
    elif shape == "rect":
        b, h = v["b"], v["h"]
        A = b * h
        Iy = b * h**3 / 12.0
        Iz = h * b**3 / 12.0
        a, c = np.maximum(b, h), np.minimum(b, h)
        J = a * c**3 * (1.0 / 3.0 - 0.21 * (c / a) * (1.0 - c**4 / (12.0 * a**4)))
        Asy = Asz = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu) * A
    elif shape == "box":
        b, h, t = v["b"], v["h"], v["t"]
        bi, hi = b - 2.0 * t, h - 2.0 * t
        A = b * h - bi * hi
        Iy = (b * h**3 - bi * hi**3) / 12.0
        Iz = (h * b**3 - hi * bi**3) / 12.0
        J = 2.0 * t * (b - t) ** 2 * (h - t) ** 2 / (b + h - 2.0 * t)
        Asz = 2.0 * h * t
        Asy = 2.0 * b * t
    else:  # explicit
        A, Iy, Iz, J = v["A"], v["Iy"], v["Iz"], v["J"]
        Asy = _shear_area(dims.get("Asy"))
        Asz = _shear_area(dims.get("Asz"))

    out = {"A": A, "Iy": Iy, "Iz": Iz, "J": J, "Asy": Asy, "Asz": Asz}
    shape_out = np.broadcast_shapes(*(np.shape(x) for x in out.values()))
    if shape_out == ():
        return {key: float(val) for key, val in out.items()}
    return {key: np.broadcast_to(np.asarray(val, float), shape_out).copy() for key, val in out.items()}
