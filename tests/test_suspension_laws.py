"""Suspension laws: compression-only contact, bump/rebound stops, bilinear and blow-off dampers,
against their defining formulas evaluated here by hand (piecewise-linear closed forms)."""

import numpy as np
import pytest

from hullvib.elements.nonlinear_spring import make_damper_law, make_spring_law


def test_contact_carries_no_tension_and_is_linear_in_compression():
    law = make_spring_law({"type": "contact", "k": 8e6, "gap": 0.002})
    z = np.array([-0.1, 0.0, 0.002, 0.0021, 0.05])
    F, k = law.evaluate(z)
    np.testing.assert_allclose(F, [0.0, 0.0, 0.0, 8e6 * 1e-4, 8e6 * 0.048], rtol=1e-14, atol=1e-9)
    np.testing.assert_array_equal(k, [0.0, 0.0, 0.0, 8e6, 8e6])
    # the potential's derivative is the force (central differences, exact for a quadratic)
    h = 1e-7
    zz = np.array([0.003, 0.02])
    dV = (law.potential(zz + h) - law.potential(zz - h)) / (2 * h)
    np.testing.assert_allclose(dV, law.evaluate(zz)[0], rtol=1e-6)


def test_stops_are_free_between_the_limits():
    law = make_spring_law({"type": "stops", "k": 2e7, "jounce": 0.15, "rebound": 0.10})
    F, k = law.evaluate(np.array([-0.12, -0.1, 0.0, 0.15, 0.16]))
    np.testing.assert_allclose(F, [2e7 * -0.02, 0.0, 0.0, 0.0, 2e7 * 0.01], atol=1e-6)
    np.testing.assert_array_equal(k, [2e7, 0.0, 0.0, 0.0, 2e7])


def test_bilinear_damper_coefficient_by_direction():
    law = make_damper_law({"type": "bilinear", "jounce": 8.9e3, "rebound": 17.8e3})
    F, c = law.evaluate(np.array([-0.4, 0.0, 0.4]))
    np.testing.assert_allclose(F, [-0.4 * 17.8e3, 0.0, 0.4 * 8.9e3])
    np.testing.assert_allclose(c, [17.8e3, 17.8e3, 8.9e3])


@pytest.mark.parametrize("v", [-1.2, -0.3, -0.1, 0.1, 0.3, 1.2])
def test_blow_off_damper_is_continuous_with_the_after_knee_slope(v):
    cj, cr, vk, cja, cra = 9e3, 18e3, 0.3, 1.5e3, 3e3
    law = make_damper_law({"type": "blow_off", "jounce": cj, "rebound": cr, "knee_velocity": vk,
                           "jounce_after": cja, "rebound_after": cra})
    if v > vk:
        ref = cj * vk + cja * (v - vk)
    elif v > 0:
        ref = cj * v
    elif v >= -vk:
        ref = cr * v
    else:
        ref = -cr * vk + cra * (v + vk)
    F, _ = law.evaluate(np.array([v]))
    assert F[0] == pytest.approx(ref, rel=1e-14)
    # continuity at the knee from both sides
    eps = 1e-9
    Fk, _ = law.evaluate(np.array([vk - eps, vk + eps, -vk + eps, -vk - eps]))
    assert abs(Fk[0] - Fk[1]) < 1e-4 and abs(Fk[2] - Fk[3]) < 1e-4
