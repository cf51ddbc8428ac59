"""Beam section properties against closed forms."""

import numpy as np
import pytest

from hullvib.elements.sections import section_properties
from hullvib.schema import SchemaError, validate_case


def test_circle():
    # A = pi d^2/4, I = pi d^4/64, J = pi d^4/32; Cowper (1966) k = 6(1+nu)/(7+6nu)
    d = 0.08
    p = section_properties("circle", d=d)
    assert p["A"] == pytest.approx(np.pi * d**2 / 4, rel=1e-14)
    assert p["Iy"] == pytest.approx(np.pi * d**4 / 64, rel=1e-14)
    assert p["Iz"] == pytest.approx(np.pi * d**4 / 64, rel=1e-14)
    assert p["J"] == pytest.approx(np.pi * d**4 / 32, rel=1e-14)
    assert p["Asy"] == pytest.approx(7.8 / 8.8 * p["A"], rel=1e-14)
    assert section_properties("circle", d=d, nu=0.0)["Asz"] == pytest.approx(6 / 7 * p["A"], rel=1e-14)


def test_tube():
    # A = pi (d^2 - di^2)/4, I = pi (d^4 - di^4)/64, J = 2 I (exact for an annulus).
    d, t = 0.2, 0.01
    di = d - 2 * t
    p = section_properties("tube", d=d, t=t)
    assert p["A"] == pytest.approx(np.pi * (d**2 - di**2) / 4, rel=1e-14)
    assert p["Iy"] == pytest.approx(np.pi * (d**4 - di**4) / 64, rel=1e-14)
    assert p["J"] == pytest.approx(np.pi * (d**4 - di**4) / 32, rel=1e-14)
    # thin-wall limits: J -> 2 pi r^3 t on the mid radius; Cowper k -> 2(1+nu)/(4+3nu)
    thin = section_properties("tube", d=1.0, t=1e-4, nu=0.3)
    r = 0.5 - 0.5e-4
    assert thin["J"] == pytest.approx(2 * np.pi * r**3 * 1e-4, rel=1e-7)
    assert thin["Asy"] / thin["A"] == pytest.approx(2 * 1.3 / 4.9, rel=1e-3)
    # Cowper's tube formula reduces to the solid circle as the bore closes
    nearly_solid = section_properties("tube", d=d, t=d / 2 * (1 - 1e-6))
    assert nearly_solid["Asz"] / nearly_solid["A"] == pytest.approx(7.8 / 8.8, rel=1e-6)


def test_rect():
    # Iy = b h^3/12 (about local y, h along z), Iz = h b^3/12;
    # Roark 7th ed. Table 10.7: J = a c^3 [1/3 - 0.21 (c/a)(1 - c^4/(12 a^4))];
    # Cowper (1966) k = 10(1+nu)/(12+11nu) (= 5/6 at nu = 0).
    b, h = 0.04, 0.1
    p = section_properties("rect", b=b, h=h)
    assert p["A"] == pytest.approx(b * h, rel=1e-14)
    assert p["Iy"] == pytest.approx(b * h**3 / 12, rel=1e-14)
    assert p["Iz"] == pytest.approx(h * b**3 / 12, rel=1e-14)
    a, c = h, b
    assert p["J"] == pytest.approx(a * c**3 * (1 / 3 - 0.21 * c / a * (1 - c**4 / (12 * a**4))), rel=1e-14)
    assert section_properties("rect", b=h, h=b)["J"] == pytest.approx(p["J"], rel=1e-14)
    assert p["Asy"] == pytest.approx(13.0 / 15.3 * b * h, rel=1e-14)
    assert section_properties("rect", b=b, h=h, nu=0.0)["Asz"] == pytest.approx(5 / 6 * b * h, rel=1e-14)


@pytest.mark.parametrize("ratio, beta", [(1.0, 0.1406), (2.0, 0.2287), (4.0, 0.2808), (10.0, 0.3123)])
def test_rect_torsion_against_saint_venant_series(ratio, beta):
    # Exact Saint-Venant values J = beta a c^3 (Timoshenko & Goodier, Theory of Elasticity, sec. 109).
    p = section_properties("rect", b=1.0, h=ratio)
    assert p["J"] == pytest.approx(beta * ratio, rel=3e-3)


def test_box():
    # Outer b x h, wall t: A, I by subtracting the hollow; Bredt-Batho J = 4 Am^2 t / perimeter_m;
    # shear areas of the webs 2 h t (along z) and flanges 2 b t (along y).
    b, h, t = 0.2, 0.3, 0.01
    p = section_properties("box", b=b, h=h, t=t)
    bi, hi = b - 2 * t, h - 2 * t
    assert p["A"] == pytest.approx(b * h - bi * hi, rel=1e-14)
    assert p["Iy"] == pytest.approx((b * h**3 - bi * hi**3) / 12, rel=1e-14)
    assert p["Iz"] == pytest.approx((h * b**3 - hi * bi**3) / 12, rel=1e-14)
    am, perimeter = (b - t) * (h - t), 2 * ((b - t) + (h - t))
    assert p["J"] == pytest.approx(4 * am**2 * t / perimeter, rel=1e-14)
    assert p["Asz"] == pytest.approx(2 * h * t, rel=1e-14)
    assert p["Asy"] == pytest.approx(2 * b * t, rel=1e-14)
    # square thin-walled box of mid-line side s: J = s^3 t
    s = section_properties("box", b=1.0 + 1e-3, h=1.0 + 1e-3, t=1e-3)
    assert s["J"] == pytest.approx(1e-3, rel=1e-12)


def test_explicit_and_arrays():
    p = section_properties("explicit", A=0.01, Iy=1e-5, Iz=2e-5, J=3e-5, Asy=0.008)
    assert (p["A"], p["Iy"], p["Iz"], p["J"], p["Asy"]) == (0.01, 1e-5, 2e-5, 3e-5, 0.008)
    assert p["Asz"] == np.inf
    assert section_properties("explicit", A=1, Iy=1, Iz=1, J=1, Asz=0.0)["Asz"] == np.inf
    d = np.array([0.1, 0.2, 0.3])
    arr = section_properties("circle", d=d)
    assert arr["A"].shape == (3,) and arr["Asz"].shape == (3,)
    assert np.allclose(arr["Iy"], np.pi * d**4 / 64, rtol=1e-14)


@pytest.mark.parametrize("shape, dims, key, word", [
    ("circle", {}, "d", "'d'"),
    ("circle", {"d": 0.0}, "d", "'d'"),
    ("circle", {"d": -1.0}, "d", "'d'"),
    ("circle", {"d": np.nan}, "d", "finite"),
    ("tube", {"d": 0.1}, "t", "'t'"),
    ("tube", {"d": 0.1, "t": 0.05}, "t", "'t'"),
    ("tube", {"d": 0.1, "t": 0.06}, "t", "'t'"),
    ("rect", {"b": 0.1, "h": -0.2}, "h", "'h'"),
    ("rect", {"b": 0.1, "h": 0.2, "t": 0.01}, "t", "'t'"),
    ("box", {"b": 0.1, "h": 0.2, "t": 0.05}, "t", "'t'"),
    ("box", {"b": 0.1, "h": 0.2}, "t", "'t'"),
    ("explicit", {"A": 1.0, "Iy": 1.0, "Iz": 1.0}, "J", "'J'"),
    ("explicit", {"A": 1.0, "Iy": 1.0, "Iz": 1.0, "J": 1.0, "Asy": -1.0}, "Asy", "'Asy'"),
    ("hexagon", {"d": 1.0}, "shape", "hexagon"),
    ("circle", {"d": 1.0, "nu": 0.7}, "nu", "unknown key"),
])
def test_bad_sections_are_rejected_by_the_case_schema(shape, dims, key, word):
    # section_properties computes; the shape, dimensions and wall thickness are checked once, at load
    case = {"mesh": {"file": "frame.inp"}, "materials": {"steel": {"E": 210e9, "nu": 0.3}},
            "beams": [{"set": "frame", "material": "steel", "section": {"shape": shape, **dims}}],
            "analysis": {"type": "static"}}
    with pytest.raises(SchemaError, match=word) as err:
        validate_case(case)
    assert err.value.key == f"beams[0].section.{key}"


def test_poisson_ratio_of_the_shear_coefficient_is_checked():
    with pytest.raises(ValueError, match="nu"):
        section_properties("circle", d=1.0, nu=0.7)
