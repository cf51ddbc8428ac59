"""Nonlinear spring and damper laws: values, tangents, extrapolation, errors."""

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from hullvib.elements.nonlinear_spring import (
    NonlinearElements,
    SpringOutOfRange,
    TableLaw,
    make_damper_law,
    make_spring_law,
)
from hullvib.schema import SchemaError, validate_case

X = [0.0, 0.03, 0.045, 0.06, 0.09, 0.12, 0.15]
Y = [0.0, 2845.0, 11845.0, 21400.0, 40510.0, 66760.0, 135760.0]


def _fd(law, z, h=1e-7):
    return (law.evaluate(z + h)[0] - law.evaluate(z - h)[0]) / (2 * h)


def test_table_linear_values_and_slopes():
    law = make_spring_law({"type": "table", "deflection": X, "force": Y, "interpolation": "linear"})
    z = np.linspace(0.001, 0.149, 97)
    F, k = law.evaluate(z)
    np.testing.assert_allclose(F, np.interp(z, X, Y), rtol=1e-12, atol=1e-9)  # piecewise linear (closed form)
    inner = np.min(np.abs(z[:, None] - np.array(X)[None, :]), axis=1) > 1e-6
    np.testing.assert_allclose(k[inner], _fd(law, z[inner]), rtol=1e-6)


def test_table_pchip_matches_fritsch_carlson_and_fd():
    # reference: SciPy's PchipInterpolator implements the same Fritsch-Butland/Moler interpolant
    law = make_spring_law({"type": "table", "deflection": X, "force": Y})
    ref = PchipInterpolator(X, Y)
    z = np.linspace(0.0, 0.15, 301)
    F, k = law.evaluate(z)
    np.testing.assert_allclose(F, ref(z), rtol=1e-12, atol=1e-8)
    np.testing.assert_allclose(k, ref(z, 1), rtol=1e-10, atol=1e-6)
    zi = z[1:-1]
    np.testing.assert_allclose(k[1:-1], _fd(law, zi), rtol=1e-5, atol=1.0)


def test_pchip_is_monotone_on_monotone_data():
    # a step-like table where a natural cubic spline overshoots; pchip must not (Fritsch & Carlson 1980)
    law = make_spring_law({"type": "table", "deflection": [0, 1, 2, 3, 4], "force": [0, 0, 10, 10, 10]})
    z = np.linspace(-0.5, 4.5, 2001)
    F, k = law.evaluate(z)
    assert np.all(np.diff(F) >= -1e-12)
    assert np.all(k >= -1e-12)
    assert F.max() <= 10 + 1e-12 and F.min() >= -1e-12


def test_linear_extrapolation_with_end_slopes_and_preload():
    law = make_spring_law({"type": "table", "deflection": X, "force": Y, "preload": 500.0})
    d = PchipInterpolator(X, Y)
    s0, s1 = float(d(X[0], 1)), float(d(X[-1], 1))
    F, k = law.evaluate(np.array([-0.02, 0.2]))
    np.testing.assert_allclose(F, [500.0 + Y[0] - 0.02 * s0, 500.0 + Y[-1] + 0.05 * s1], rtol=1e-12)
    np.testing.assert_allclose(k, [s0, s1], rtol=1e-12)
    F0, _ = law.evaluate(np.array(X))
    np.testing.assert_allclose(F0, np.array(Y) + 500.0, rtol=1e-14)


def test_polynomial_and_linear():
    law = make_spring_law({"type": "polynomial", "coefficients": [10.0, 2e4, -3e5, 4e7]})
    z = np.array([-0.01, 0.0, 0.02, 0.05])
    F, k = law.evaluate(z)
    np.testing.assert_allclose(F, 10 + 2e4 * z - 3e5 * z**2 + 4e7 * z**3, rtol=1e-14)
    np.testing.assert_allclose(k, 2e4 - 6e5 * z + 1.2e8 * z**2, rtol=1e-14)
    lin = make_spring_law({"type": "linear", "k": 637e3})
    F, k = lin.evaluate(z)
    np.testing.assert_allclose(F, 637e3 * z)
    np.testing.assert_allclose(k, 637e3)


def test_hydrogas_closed_form_and_bottoming():
    p0, A, V0, n = 3e6, 0.008, 0.0012, 1.4  # F = p0 A (V0 / (V0 - A x))^n (Solomon & Padmanabhan 2011)
    law = make_spring_law({"type": "hydrogas", "p0": p0, "area": A, "volume": V0, "n": n})
    z = np.array([-0.02, 0.0, 0.05, 0.1])
    F, k = law.evaluate(z)
    np.testing.assert_allclose(F, p0 * A * (V0 / (V0 - A * z)) ** n, rtol=1e-14)
    np.testing.assert_allclose(F[1], p0 * A)  # static gas force included
    np.testing.assert_allclose(k, _fd(law, z, 1e-8), rtol=1e-6)
    els = NonlinearElements([law, law], [], ["front", "rear"], [])
    with pytest.raises(SpringOutOfRange, match="rear"):
        els.spring_forces(np.array([0.05, V0 / A + 1e-3]))


def test_dampers():
    lin = make_damper_law({"type": "linear", "c": 2167.0})
    quad = make_damper_law({"type": "quadratic", "c": 500.0})
    v = np.array([-0.3, 0.0, 0.2])
    np.testing.assert_allclose(lin.evaluate(v)[0], 2167 * v)
    F, c = quad.evaluate(v)
    np.testing.assert_allclose(F, 500 * np.abs(v) * v)
    np.testing.assert_allclose(c, 1000 * np.abs(v))


def test_group_shares_law_objects():
    a = make_spring_law({"type": "linear", "k": 1.0})
    b = make_spring_law({"type": "linear", "k": 3.0})
    els = NonlinearElements([a, b, a, b], [], list("wxyz"), [])
    F, k = els.spring_forces(np.array([1.0, 1.0, 2.0, 2.0]))
    np.testing.assert_allclose(F, [1, 3, 2, 6])
    np.testing.assert_allclose(k, [1, 3, 1, 3])
    kinds, offsets, params = els.packed()[0]
    assert offsets[0] == offsets[2] and offsets[1] == offsets[3] and offsets[0] != offsets[1]
    assert params.size == a.packed().size + b.packed().size  # each shared law stored once


def _law_case(table: str, law: dict) -> dict:
    """A minimal case with one nonlinear spring or damper carrying ``law``."""
    return {"mesh": {"file": "frame.inp"}, table: [{"set": "suspension", "law": law, "dof": "uz"}],
            "analysis": {"type": "static"}}


@pytest.mark.parametrize("spec, key", [
    ({"deflection": [0, 1], "force": [0, 1]}, "law.type"),
    ({"type": "tabel"}, "law.type"),
    ({"type": "table", "deflection": [0, 1, 1], "force": [0, 1, 2]}, "law.deflection"),
    ({"type": "table", "deflection": [0, 1], "force": [0, 1, 2]}, "law.force"),
    ({"type": "table", "deflection": [0, 1], "force": [0, 1], "interpolation": "cubic"}, "law.interpolation"),
    ({"type": "table", "deflection": [0, 1], "force": [0, 1], "preload": "a"}, "law.preload"),
    ({"type": "table", "deflection": [0, 1], "force": [0, 1], "stiffnes": 1}, "law.stiffnes"),
    ({"type": "table", "force": [0, 1]}, "law.deflection"),
    ({"type": "polynomial", "coefficients": []}, "law.coefficients"),
    ({"type": "hydrogas", "p0": 1e6, "area": -1.0, "volume": 1e-3}, "law.area"),
    ({"type": "hydrogas", "p0": 1e6, "area": 0.01}, "law.volume"),
    ({"type": "linear"}, "law.k"),
])
def test_bad_spring_laws_are_rejected_at_load_naming_the_key(spec, key):
    # the law keys are checked once, by the case schema; make_spring_law builds from a checked table
    with pytest.raises(SchemaError) as err:
        validate_case(_law_case("springs", spec))
    assert err.value.key == f"springs[0].{key}"


@pytest.mark.parametrize("spec, key", [
    ({"c": 1.0}, "law.type"),
    ({"type": "cubic", "c": 1.0}, "law.type"),
    ({"type": "linear", "c": -1.0}, "law.c"),
    ({"type": "linear"}, "law.c"),
])
def test_bad_damper_laws_are_rejected_at_load_naming_the_key(spec, key):
    with pytest.raises(SchemaError) as err:
        validate_case(_law_case("dampers", spec))
    assert err.value.key == f"dampers[0].{key}"


@pytest.mark.parametrize("deflection, force, interpolation, word", [
    ([0.0], [0.0], "pchip", "at least 2"),
    ([0.0, 1.0, 1.0], [0.0, 1.0, 2.0], "pchip", "strictly increasing"),
    ([0.0, 1.0], [0.0, 1.0, 2.0], "pchip", "entries"),
    ([0.0, 1.0], [0.0, 1.0], "cubic", "pchip"),
])
def test_table_law_keeps_its_own_invariants(deflection, force, interpolation, word):
    with pytest.raises(ValueError, match=word):
        TableLaw(deflection, force, interpolation)
