"""ISO 2631-1:1997 frequency weightings and ride metrics."""

import math

import numpy as np
import pytest

from hullvib.post.iso2631 import (
    comfort_bands,
    comfort_label,
    ride_metrics,
    weighted_acceleration,
    weighting_response,
)

# ISO 2631-1:1997 Table 3, principal frequency weightings (factor x 1000), one-third-octave
# bands at the nominal centre frequencies 0.1 .. 400 Hz (band numbers -10 .. 26).
TABLE3_FREQ = [0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5,
               3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0,
               100.0, 125.0, 160.0, 200.0, 250.0, 315.0, 400.0]
TABLE3_WK = ["31.2", "48.6", "79.0", "121", "182", "263", "352", "418", "459", "477", "482", "484",
             "494", "531", "631", "804", "967", "1039", "1054", "1036", "988", "902", "768", "636",
             "513", "405", "314", "246", "186", "132", "88.7", "54.0", "28.5", "15.2", "7.90", "3.98",
             "1.95"]
TABLE3_WD = ["62.4", "97.3", "158", "243", "365", "530", "713", "853", "944", "992", "1011", "1008",
             "968", "890", "776", "642", "512", "409", "323", "253", "212", "161", "125", "100", "80.0",
             "63.2", "49.4", "38.8", "29.5", "21.1", "14.1", "8.63", "4.55", "2.43", "1.26", "0.64",
             "0.31"]


def _count(entry: str) -> float:
    """One unit of the last printed digit of a table entry."""
    return 10.0 ** -(len(entry.split(".")[1]) if "." in entry else 0)


def _check_table(weighting, table, skip=()):
    computed = 1000.0 * np.abs(weighting_response(np.array(TABLE3_FREQ), weighting))
    for f, c, entry in zip(TABLE3_FREQ, computed, table):
        if f in skip:
            continue
        # Table 3 prints 3 significant figures (4 above 1000).  Several entries are one count
        # off correct rounding of the Annex A filter (e.g. Wk 1.25 Hz: 484.55 printed 484), so
        # the tightest bound the table supports is one count of its last digit (0.1 % .. 1.6 %).
        assert abs(c - float(entry)) <= _count(entry) + 1e-9, (weighting, f, c, entry)


def test_wk_matches_iso2631_table3():
    _check_table("k", TABLE3_WK)


def test_wd_matches_iso2631_table3():
    # The transcribed Wd value "212" at 10 Hz contradicts Annex A (201.7) and its own
    # neighbours (Wd ~ 1/f above 2 Hz: 8 Hz 253, 12.5 Hz 161); checked separately below.
    _check_table("d", TABLE3_WD, skip=(10.0,))


def test_wd_10hz_consistent_with_table_neighbours():
    # log-log interpolation between the 8 Hz (253) and 12.5 Hz (161) entries of Table 3
    expected = 253.0 * (161.0 / 253.0) ** (math.log(10 / 8) / math.log(12.5 / 8))
    assert 1000 * abs(weighting_response(10.0, "d")) == pytest.approx(expected, abs=1.0)


def test_weighting_names_and_limits():
    assert weighting_response([0.0], "Wk")[0] == 0  # high pass: no DC
    assert abs(weighting_response(5.0, "Wk")) == pytest.approx(abs(weighting_response(5.0, "k")))
    with pytest.raises(ValueError):
        weighting_response(1.0, "z")


def _sine(f, amplitude=1.3, duration=40.0, dt=1.5e-3):
    t = np.arange(int(round(duration / dt))) * dt
    return amplitude * np.sin(2 * np.pi * f * t), dt


@pytest.mark.parametrize("method", ["fft", "iir"])
@pytest.mark.parametrize("f", [1.0, 4.0, 10.0])
def test_sine_weighted_rms(f, method):
    a, dt = _sine(f)
    aw = weighted_acceleration(a, dt, "k", method)[int(10 / dt):]  # after the filter transient
    # closed form: steady sine of amplitude A |W(f)| has r.m.s. A |W| / sqrt(2)
    expected = 1.3 * abs(weighting_response(f, "k")) / math.sqrt(2)
    assert np.sqrt(np.mean(aw**2)) == pytest.approx(expected, rel=5e-3)


@pytest.mark.parametrize("method, tol", [("fft", 1e-4), ("iir", 1e-2)])
def test_steady_state_amplitude_and_phase(method, tol):
    dt = 1.5e-3
    t = np.arange(20000) * dt
    freqs, amps = (1.1, 3.3, 7.7, 15.0), (1.0, 0.7, 0.4, 0.2)
    a = sum(A * np.sin(2 * np.pi * f * t) for f, A in zip(freqs, amps))
    y = weighted_acceleration(a, dt, "k", method)[8000:]
    # closed form steady state of the analogue filter: A |W| sin(w t + arg W)
    W = weighting_response(np.array(freqs), "k")
    y_ref = sum(A * abs(w) * np.sin(2 * np.pi * f * t[8000:] + np.angle(w)) for f, A, w in zip(freqs, amps, W))
    # iir: per-factor pre-warping shifts the phase of the 100 Hz low pass (~0.01 rad at 8 Hz)
    assert np.max(np.abs(y - y_ref)) < tol * np.max(np.abs(y_ref))


def test_iir_refuses_coarse_sampling():
    with pytest.raises(ValueError, match="fft"):
        weighted_acceleration(np.ones(100), 1 / 150.0, "k", "iir")


@pytest.mark.parametrize("f", [1.0, 4.0, 10.0])
def test_sine_metrics_closed_form(f):
    A = 1.3
    a, dt = _sine(f, A)
    m = ride_metrics(a, dt, "k", skip=10.0)
    W = abs(weighting_response(f, "k"))
    T = m["duration"]
    assert T == pytest.approx(30.0, abs=dt)
    assert m["a_w"] == pytest.approx(A * W / math.sqrt(2), rel=5e-3)
    # VDV of a steady sine: (integral (A W sin)^4 dt)^(1/4) = (A^4 W^4 3/8 T)^(1/4)
    assert m["vdv"] == pytest.approx((A**4 * W**4 * 3 / 8 * T) ** 0.25, rel=5e-3)
    assert m["crest_factor"] == pytest.approx(math.sqrt(2), rel=5e-3)
    assert m["mtvv"] == pytest.approx(m["a_w"], rel=5e-3)
    assert m["peak"] == pytest.approx(A, rel=1e-4)
    assert m["rms"] == pytest.approx(A / math.sqrt(2), rel=1e-3)
    assert m["vdv_ratio"] == pytest.approx((3 / 8) ** 0.25 * math.sqrt(2), rel=5e-3)


def test_mtvv_sees_a_short_burst():
    dt = 1e-3
    t = np.arange(20000) * dt
    a = np.where((t > 10) & (t < 11), 2.0 * np.sin(2 * np.pi * 5 * t), 0.0)
    m = ride_metrics(a, dt, "k")
    W = abs(weighting_response(5.0, "k"))
    # 1 s burst inside a 20 s record: a_w = burst r.m.s. / sqrt(20), MTVV ~ burst r.m.s.
    assert m["mtvv"] == pytest.approx(2.0 * W / math.sqrt(2), rel=0.03)
    assert m["a_w"] == pytest.approx(2.0 * W / math.sqrt(2) / math.sqrt(20), rel=0.03)
    assert m["mtvv_ratio"] > 4.0


def test_comfort_labels():
    # ISO 2631-1:1997 Annex C ranges; rule: most severe band whose lower limit is reached
    assert comfort_label(0.2) == "not uncomfortable"
    assert comfort_label(0.315) == "a little uncomfortable"
    assert comfort_label(0.55) == "fairly uncomfortable"
    assert comfort_label(0.9) == "uncomfortable"
    assert comfort_label(1.3) == "very uncomfortable"
    assert comfort_label(2.0) == "extremely uncomfortable"
    assert comfort_bands(0.55) == ("a little uncomfortable", "fairly uncomfortable")
    assert comfort_bands(0.1) == ("not uncomfortable",)
    a, dt = _sine(4.0, 1.0, duration=5.0)
    m = ride_metrics(a, dt)
    assert m["comfort"] == comfort_label(m["a_w"])
