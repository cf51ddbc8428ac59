"""Seat on a vibrating floor: transmissibility against the closed form, metrics of the
seat acceleration."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hullvib.post.absorbed_power import absorbed_power_weighting
from hullvib.post.crew import crew_comfort, seat_acceleration, seat_transmissibility
from hullvib.post.iso2631 import weighting_response

M, K, C = 100.0, 25.0e3, 100.0  # driver seat of the 18-DOF ride model (Procedia Eng. 144, 2016, parameter table)


def closed_form_transmissibility(f):
    # |H| = sqrt((k^2 + (c w)^2) / ((k - m w^2)^2 + (c w)^2)) (base-excited SDOF,
    # Rao, Mechanical Vibrations, 5th ed., base excitation of a damped SDOF)
    w = 2 * np.pi * f
    return np.sqrt((K**2 + (C * w) ** 2) / ((K - M * w * w) ** 2 + (C * w) ** 2))


@pytest.mark.parametrize("f", [0.5, 1.5, 2.3, 2.516, 3.0, 6.0, 15.0])
def test_seat_transmissibility_on_sines(f):
    dt = 1e-3
    zeta = C / (2 * np.sqrt(K * M))
    settle = 40.0 / (zeta * np.sqrt(K / M))  # transients decay by e^-40
    t = np.arange(0.0, settle + 10.0, dt)
    seat = seat_acceleration(np.sin(2 * np.pi * f * t), dt)
    tail = t > settle
    basis = np.column_stack([np.sin(2 * np.pi * f * t[tail]), np.cos(2 * np.pi * f * t[tail])])
    coef, *_ = np.linalg.lstsq(basis, seat[tail], rcond=None)
    # ramp-invariant discretisation of a sampled sine: error ~ (w dt)^2 / 12 of the amplitude
    rel = 1e-4 + (2 * np.pi * f * dt) ** 2 / 12
    assert np.hypot(*coef) == pytest.approx(closed_form_transmissibility(f), rel=rel)
    assert abs(seat_transmissibility(f, M, K, C)) == pytest.approx(closed_form_transmissibility(f), rel=1e-12)


def test_seat_against_ode_on_a_bump_pulse():
    # independent integration of m x'' = -c (x' - v_f) - k (x - z_f) for a floor
    # acceleration that is linear between samples (then the recursion is exact)
    dt = 2e-3
    t = np.arange(0.0, 3.0, dt)
    a_f = np.where(t < 0.1, 30.0 * np.sin(np.pi * t / 0.1) ** 2, 0.0)

    def rhs(tt, y):
        x, v, zf, vf = y
        return [v, (-C * (v - vf) - K * (x - zf)) / M, vf, np.interp(tt, t, a_f)]

    sol = solve_ivp(rhs, (0, t[-1]), [0, 0, 0, 0], t_eval=t, rtol=1e-11, atol=1e-13, max_step=dt / 2)
    x, v, zf, vf = sol.y
    ref = (-C * (v - vf) - K * (x - zf)) / M
    np.testing.assert_allclose(seat_acceleration(a_f, dt), ref, atol=1e-6 * np.abs(ref).max())


def test_crew_comfort_metrics_on_a_sine():
    # steady sine of r.m.s. A on the floor: the seat r.m.s. is |H| A, its weighted r.m.s.
    # |Wk| |H| A (ISO 2631-1 Wk from hullvib.post.iso2631) and its absorbed power
    # K(f) |H|^2 A^2
    dt, f, amp = 2e-3, 4.0, 1.0
    t = np.arange(0.0, 40.0 + 20.0, dt)
    out = crew_comfort(amp * np.sin(2 * np.pi * f * t), dt, skip=40.0)
    H = closed_form_transmissibility(f)
    A_rms = amp / np.sqrt(2)
    assert out["seat"]["rms"] == pytest.approx(H * A_rms, rel=2e-3)
    assert out["seat"]["a_w"] == pytest.approx(abs(weighting_response(f, "k")) * H * A_rms, rel=3e-3)
    assert out["floor"]["a_w"] == pytest.approx(abs(weighting_response(f, "k")) * A_rms, rel=3e-3)
    assert out["absorbed_power"] == pytest.approx(absorbed_power_weighting(f) * (H * A_rms) ** 2, rel=3e-3)
    assert out["seat"]["vdv"] > 0 and out["seat"]["mtvv"] >= out["seat"]["a_w"] * 0.99
    assert out["seat_frequency"] == pytest.approx(np.sqrt(K / M) / (2 * np.pi))
    assert out["ride_limited"] == (out["absorbed_power"] >= 6.0)
    with pytest.raises(ValueError):
        seat_acceleration(np.zeros(10), dt, c=1e6)
