"""Shock response spectrum: Smallwood recursion against an independent ODE integration
and the classic half-sine values."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hullvib.post.shock import (
    shock_response_spectrum,
    srs_coefficients,
    srs_frequencies,
    srs_upper_frequency,
)


def sdof_absolute_acceleration(base, f_n, Q, t_end, t_eval):
    """Absolute acceleration of a base-excited SDOF by solve_ivp (DOP853, rtol 1e-11).

    Relative coordinate z: z'' + 2 zeta w z' + w^2 z = -a(t); absolute acceleration
    x'' = -(2 zeta w z' + w^2 z) (Harris' Shock and Vibration Handbook, 5th ed., ch. 8).
    """
    w = 2 * math.pi * f_n
    zeta = 0.5 / Q

    def rhs(t, y):
        return [y[1], -base(t) - 2 * zeta * w * y[1] - w * w * y[0]]

    sol = solve_ivp(rhs, (0.0, t_end), [0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-14,
                    t_eval=t_eval, max_step=1.0 / (40 * f_n))
    z, zd = sol.y
    return -(2 * zeta * w * zd + w * w * z)


T_PULSE = 0.01  # half-sine duration (s)


def half_sine(t):
    return np.where((t >= 0) & (t <= T_PULSE), np.sin(np.pi * np.clip(t, 0, T_PULSE) / T_PULSE), 0.0)


@pytest.mark.parametrize("f_n", [20.0, 80.0, 150.0, 400.0])
def test_recursion_is_exact_for_linear_interpolated_input(f_n):
    # ramp invariance: for the piecewise-linear interpolant of the samples the recursion
    # is exact at the sample instants, so it must match a tight ODE integration to ~1e-7.
    dt = T_PULSE / 40
    t = np.arange(0.0, T_PULSE + dt / 2, dt)
    a = half_sine(t)
    n_tot = t.size + int(1.0 / (f_n * dt)) + 2
    t_all = np.arange(n_tot) * dt
    base = lambda tt: np.interp(tt, t, a, right=0.0)  # noqa: E731
    ref = sdof_absolute_acceleration(base, f_n, 10.0, t_all[-1], t_all)
    b, a_coef = srs_coefficients(f_n, dt, 10.0)
    from scipy.signal import lfilter
    y = lfilter(b[0], a_coef[0], np.concatenate((a, np.zeros(n_tot - t.size))))
    np.testing.assert_allclose(y, ref, atol=2e-7 * np.abs(ref).max())
    srs = shock_response_spectrum(a, dt, [f_n], Q=10.0)
    assert srs.maximax[0] == pytest.approx(np.abs(ref).max(), rel=1e-6)


def test_against_continuous_half_sine_within_sampling_error():
    # Continuous half-sine, dense ODE maximum; the sampled recursion misses the peak
    # between samples by at most 1 - cos(pi f dt) and the ramp approximation of the pulse
    # adds O((dt/T)^2): below 1.5 % for >= 20 samples per natural period.
    dt = T_PULSE / 100
    t = np.arange(0.0, T_PULSE + dt / 2, dt)
    f_n = np.array([10.0, 40.0, 80.0, 120.0, 200.0, 500.0])
    srs = shock_response_spectrum(half_sine(t), dt, f_n, Q=10.0)
    for k, f in enumerate(f_n):
        t_end = T_PULSE + 1.5 / f
        dense = np.linspace(0.0, t_end, 40001)
        ref = np.abs(sdof_absolute_acceleration(half_sine, f, 10.0, t_end, dense)).max()
        assert f * dt <= 0.05
        assert srs.maximax[k] == pytest.approx(ref, rel=0.015), f


def test_undamped_half_sine_classic_values():
    # Harris' Shock and Vibration Handbook (5th ed., ch. 8, half-sine pulse spectra):
    # undamped maximax peaks at about 1.77 x the input peak near f T = 0.8; the
    # residual spectrum A_res/A = |2 r cos(pi r / 2) / (1 - r^2)|, r = 2 f T (undamped
    # free vibration after a half-sine, closed form), peaks at about 1.7.
    dt = T_PULSE / 400
    t = np.arange(0.0, T_PULSE + dt / 2, dt)
    fT = np.linspace(0.3, 1.5, 241)
    srs = shock_response_spectrum(half_sine(t), dt, fT / T_PULSE, Q=1e7)
    i = np.argmax(srs.maximax)
    assert srs.maximax[i] == pytest.approx(1.77, abs=0.01)
    assert fT[i] == pytest.approx(0.8, abs=0.03)
    r = 2 * fT
    with np.errstate(divide="ignore", invalid="ignore"):
        closed = np.abs(2 * r * np.cos(np.pi * r / 2) / (1 - r * r))
    closed = np.where(np.isclose(r, 1.0), np.pi / 2, closed)
    np.testing.assert_allclose(srs.residual, closed, rtol=2e-3, atol=2e-3)
    assert srs.residual.max() == pytest.approx(closed.max(), rel=2e-3)  # the closed form peaks near 1.7


def test_high_frequency_limit_is_peak_input_and_low_frequency_small():
    dt = T_PULSE / 1000
    t = np.arange(0.0, T_PULSE + dt / 2, dt)
    a = 50.0 * half_sine(t)
    srs = shock_response_spectrum(a, dt, [1.0, 5000.0, 10000.0], Q=10.0)
    # far above 1/T the mass follows the base (SRS -> peak input)
    assert srs.maximax[2] == pytest.approx(50.0, rel=0.01)
    assert srs.maximax[1] == pytest.approx(50.0, rel=0.02)
    # far below 1/T the pulse acts as an impulse of velocity change V = 2 A T / pi: the
    # closed-form damped impulse response z = -(V / w_d) exp(-zeta w t) sin(w_d t) gives
    # the absolute acceleration -(w^2 z + 2 zeta w z'); its peak, sampled densely:
    w, zeta = 2 * np.pi * 1.0, 0.05
    wd = w * np.sqrt(1 - zeta**2)
    V = 2 * 50.0 * T_PULSE / np.pi
    tt = np.linspace(0.0, 1.0, 200001)
    z = -(V / wd) * np.exp(-zeta * w * tt) * np.sin(wd * tt)
    zd = -(V / wd) * np.exp(-zeta * w * tt) * (wd * np.cos(wd * tt) - zeta * w * np.sin(wd * tt))
    impulse_peak = np.abs(w * w * z + 2 * zeta * w * zd).max()
    assert srs.maximax[0] == pytest.approx(impulse_peak, rel=2e-3)  # pulse/period = 0.01


def test_frequencies_and_upper_rule():
    f = srs_frequencies(10.0, 1000.0, 12)
    np.testing.assert_allclose(np.diff(np.log2(f)), 1 / 12, rtol=1e-12)
    assert f[-1] == pytest.approx(1000.0) and f[0] >= 10.0 and f[0] < 10.0 * 2 ** (1 / 12)
    assert srs_upper_frequency(1e-3) == pytest.approx(100.0)
    assert srs_upper_frequency(1e-3, f_mode_max=60.0) == pytest.approx(60.0)
    with pytest.raises(ValueError):
        srs_frequencies(0.0, 10.0)
    with pytest.raises(ValueError):
        shock_response_spectrum(np.zeros(10), 1e-3, [10.0], Q=0.4)
