"""Zero-phase Butterworth low pass against the closed-form Butterworth magnitude."""

import numpy as np
import pytest

from hullvib.post.filters import lowpass, lowpass_gain


def butterworth_squared(f, fc, n, dt):
    # Pre-warped bilinear Butterworth, |H|^2 = 1 / (1 + (tan(pi f dt) / tan(pi fc dt))^(2n))
    # (Oppenheim & Schafer, Discrete-Time Signal Processing, 3rd ed., sec. 7.2); the
    # forward-backward pass applies |H| twice.
    return 1.0 / (1.0 + (np.tan(np.pi * f * dt) / np.tan(np.pi * fc * dt)) ** (2 * n))


@pytest.mark.parametrize("f", [2.0, 15.0, 25.0, 30.0, 36.0, 50.0])
def test_sine_gain_matches_squared_butterworth(f):
    dt, fc, n = 1e-3, 30.0, 4
    t = np.arange(0.0, 4.0, dt)
    x = np.sin(2 * np.pi * f * t)
    y = lowpass(x, dt, fc, n)
    mid = slice(1000, 3000)  # away from the record ends
    # least-squares amplitude and phase of the output in the middle of the record
    basis = np.column_stack([np.sin(2 * np.pi * f * t[mid]), np.cos(2 * np.pi * f * t[mid])])
    (a, b), *_ = np.linalg.lstsq(basis, y[mid], rcond=None)
    expected = butterworth_squared(f, fc, n, dt)
    assert np.hypot(a, b) == pytest.approx(expected, rel=1e-4, abs=1e-6)
    assert abs(b) < 1e-5  # zero phase: no cosine component
    assert lowpass_gain(f, dt, fc, n) == pytest.approx(expected, rel=1e-12)


def test_minus_six_db_at_cutoff_and_analogue_limit():
    # at the cutoff the forward-backward gain is exactly 1/2 (-6 dB)
    assert lowpass_gain(30.0, 1e-3, 30.0, 4) == pytest.approx(0.5, rel=1e-12)
    # far below Nyquist the digital filter tends to the analogue 1/(1 + (f/fc)^(2n))
    f = np.array([10.0, 30.0, 45.0])
    analogue = 1.0 / (1.0 + (f / 30.0) ** 8)
    np.testing.assert_allclose(lowpass_gain(f, 1e-5, 30.0, 4), analogue, rtol=1e-3)


def test_multichannel_axis_and_bad_input():
    dt = 2e-3
    t = np.arange(0.0, 2.0, dt)
    x = np.column_stack([np.sin(2 * np.pi * 3 * t), np.sin(2 * np.pi * 80 * t)])
    y = lowpass(x, dt, 30.0)
    np.testing.assert_allclose(y[:, 0], lowpass(x[:, 0], dt, 30.0), atol=1e-14)
    np.testing.assert_allclose(lowpass(x.T, dt, 30.0, axis=1), y.T, atol=1e-14)
    with pytest.raises(ValueError, match="cutoff_hz"):
        lowpass(x, dt, 300.0)
    with pytest.raises(ValueError, match="order"):
        lowpass(x, dt, 30.0, order=0)
