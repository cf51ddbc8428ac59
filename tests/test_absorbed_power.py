"""Absorbed power: time-domain filter against the weighting K(f) on sines, and the
weighting against the digital filter published in Project Chrono."""

import math

import numpy as np
import pytest
from scipy.signal import freqz

from hullvib.post.absorbed_power import (
    RIDE_LIMIT_W,
    absorbed_power,
    absorbed_power_weighting,
)

FT = 0.3048  # m per ft


def chrono_absorbed_power_filter(T):
    """Bilinear coefficients of Project Chrono's ChAbsorbed_Power_Vertical::Config
    (chrono/utils/ChFilters.cpp), input in ft/s^2, for step T."""
    b = np.array([29 * T * (22 * T + 1), 29 * T * (22 * T - 1), -29 * T * (22 * T + 1), -29 * T * (22 * T - 1)])
    a = np.array([
        (63 * T + 2) * (375 * T * T + 24 * T + 2),
        (63 * T - 2) * (375 * T * T + 24 * T + 2) + (63 * T + 2) * (750 * T * T - 4),
        (63 * T + 2) * (375 * T * T - 24 * T + 2) + (63 * T - 2) * (750 * T * T - 4),
        (63 * T - 2) * (375 * T * T - 24 * T + 2),
    ])
    return b / a[0], a / a[0]


@pytest.mark.parametrize("f", [0.5, 1.0, 2.0, 4.5, 8.0, 16.0, 40.0])
def test_weighting_is_the_chrono_filter_unwarped(f):
    # a bilinear filter's response at f equals the analogue one at the pre-warped
    # frequency f_a = tan(pi f T) / (pi T); Chrono's output^2 is in W for ft/s^2 input
    T = 1e-3
    b, a = chrono_absorbed_power_filter(T)
    _, h = freqz(b, a, worN=[f], fs=1.0 / T)
    f_a = math.tan(math.pi * f * T) / (math.pi * T)
    K_chrono_si = abs(h[0]) ** 2 / FT**2  # W per (m/s^2)^2
    assert absorbed_power_weighting(f_a) == pytest.approx(K_chrono_si, rel=1e-9)


@pytest.mark.parametrize("f", [1.0, 2.0, 4.5, 8.0, 20.0])
@pytest.mark.parametrize("method", ["fft", "iir"])
def test_sine_absorbs_K_times_rms_squared(f, method):
    dt = 1e-3
    A = 1.5  # amplitude (m/s^2)
    t = np.arange(0.0, 3.0 + 20.0, dt)  # 3 s start-up (poles decay by e^-36), 20 s averaged
    a = A * np.sin(2 * np.pi * f * t)
    P = absorbed_power(a, dt, method=method, skip=3.0)
    # reference: K(f) from the closed-form transfer function evaluated in the test,
    # H(s) = 14.5 s (s + 44) / ((s + 63)(s^2 + 24 s + 750)) for ft/s^2
    s = 2j * np.pi * f
    K = abs(14.5 * s * (s + 44) / ((s + 63) * (s * s + 24 * s + 750))) ** 2 / FT**2
    rel = 2e-3 if method == "fft" else 2e-3 + (np.pi * f * dt) ** 2  # bilinear warping
    assert P == pytest.approx(K * A * A / 2, rel=rel)


def test_superposition_of_two_sines_and_ride_limit():
    # absorbed power is additive over frequency: P = K1 A1^2/2 + K2 A2^2/2
    dt = 2e-3
    t = np.arange(0.0, 43.0, dt)
    a = 2.0 * np.sin(2 * np.pi * 2.0 * t) + 1.0 * np.sin(2 * np.pi * 5.0 * t + 0.3)
    P = absorbed_power(a, dt, skip=3.0)
    K2, K5 = absorbed_power_weighting([2.0, 5.0])
    assert P == pytest.approx(K2 * 2.0 + K5 * 0.5, rel=2e-3)
    assert RIDE_LIMIT_W == 6.0
    with pytest.raises(ValueError):
        absorbed_power(a, dt, skip=100.0)
