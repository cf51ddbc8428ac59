"""Amplitude spectra, dominant frequency, signal statistics."""

import math

import numpy as np
import pytest

from hullvib.post.spectra import amplitude_spectrum, dominant_frequency, signal_statistics

DT = 1.5e-3
N = 4000  # 6 s record, bin spacing 1/6 Hz


@pytest.mark.parametrize("window", ["hann", None, "hamming"])
def test_bin_sine_gives_its_amplitude(window):
    t = np.arange(N) * DT
    f0 = 60 / (N * DT)  # bin 60: 10 Hz
    A = 2.5
    x = 0.8 + A * np.sin(2 * np.pi * f0 * t + 0.3)
    freq, amp = amplitude_spectrum(x, DT, window)
    k = np.argmax(amp)
    # coherent-gain correction: a bin-centred sine of amplitude A peaks at A (Harris 1978)
    assert freq[k] == pytest.approx(f0)
    assert amp[k] == pytest.approx(A, rel=1e-2)
    assert amp[0] < 1e-9  # mean removed
    assert freq.shape == (N // 2 + 1,) and freq[-1] == pytest.approx(0.5 / DT)


def test_two_channels():
    t = np.arange(N) * DT
    f1, f2 = 30 / (N * DT), 90 / (N * DT)
    x = np.column_stack((1.0 * np.sin(2 * np.pi * f1 * t), 0.5 * np.cos(2 * np.pi * f2 * t)))
    freq, amp = amplitude_spectrum(x, DT)
    assert amp.shape == (N // 2 + 1, 2)
    assert amp[30, 0] == pytest.approx(1.0, rel=1e-6)
    assert amp[90, 1] == pytest.approx(0.5, rel=1e-6)
    fd = dominant_frequency(x, DT)
    assert fd == pytest.approx([f1, f2], rel=1e-9)


def test_dominant_frequency_fmin_and_interpolation():
    t = np.arange(N) * DT
    x = 3.0 * np.sin(2 * np.pi * 2.0 * t) + 1.0 * np.sin(2 * np.pi * 13.37 * t)
    assert dominant_frequency(x, DT) == pytest.approx(2.0, abs=0.01)
    # off-bin 13.37 Hz: the log-parabola refinement lands well inside one bin (1/6 Hz)
    f = dominant_frequency(x, DT, fmin=5.0)
    assert f == pytest.approx(13.37, abs=0.01)
    f_raw = dominant_frequency(x, DT, fmin=5.0, interpolate=False)
    assert abs(f_raw - 13.37) <= 0.5 / (N * DT) + 1e-12
    with pytest.raises(ValueError):
        dominant_frequency(x, DT, fmin=1000.0)


def test_signal_statistics():
    t = np.linspace(0.0, 2.0, 2001)
    x = np.sin(2 * np.pi * 1.0 * t) * np.exp(-t)
    st = signal_statistics(-x, t)
    i = np.argmax(np.abs(x))
    assert st["peak_abs"] == pytest.approx(abs(x[i]))
    assert st["time_of_peak"] == pytest.approx(t[i])
    # closed form: r.m.s. of a sine over whole periods is A/sqrt(2)
    st2 = signal_statistics(3.0 * np.sin(2 * np.pi * 1.0 * t), t)
    assert st2["rms"] == pytest.approx(3.0 / math.sqrt(2), rel=1e-6)
    with pytest.raises(ValueError):
        signal_statistics(x, t[::-1])
