"""Wheel, suspension, probe, crew-station and SRS outputs against closed forms.

References are written here: crossing times of lines and sines, the time a sine spends
above a level, the zero-phase Butterworth gain formula, the base-excited SDOF
transmissibility, the ISO 2631-1 Wk weighting and the absorbed-power filter written out
from their published definitions, and the steady resonant response of the SRS
oscillator. Comparisons with hullvib.post.crew and hullvib.post.shock on the same input
are declared cross-checks only.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from hullvib.post.crew import crew_comfort
from hullvib.post.shock import shock_response_spectrum
from hullvib.post.plots import save_figure
from hullvib.post.suspension import (
    STANDARD_GRAVITY,
    airborne_timeline_figure,
    crew_seat_figure,
    crew_station_metrics,
    element_columns,
    probe_acceleration_figure,
    probe_peaks,
    seat_accelerations,
    shock_spectra,
    srs_figure,
    travel_figure,
    travel_statistics,
    tyre_force_figure,
    wheel_statistics,
)

M_SEAT, K_SEAT, C_SEAT = 100.0, 25.0e3, 100.0  # driver seat of the 18-DOF ride model (Procedia Eng. 144, 2016)


def interpolation_bound(amplitude, omega, dt, level):
    """Largest crossing-time error of linear interpolation on ``amplitude sin(omega t)`` at
    ``level``: the remainder |x''| dt^2 / 8 divided by the slope |x'| at the crossing."""
    s = level / amplitude
    slope = amplitude * omega * math.sqrt(1.0 - s * s)
    return amplitude * omega**2 * abs(s) * dt**2 / 8.0 / slope + 1e-12


# --------------------------------------------------------------------------- wheels

def test_airborne_intervals_of_a_piecewise_linear_force_are_exact():
    # force linear between knots on the sample grid, crossing zero between samples: the
    # airborne intervals are the zeros of each line, ta + (tb - ta) fa / (fa - fb)
    dt = 0.01
    t = np.round(np.arange(0.0, 2.0 + dt / 2, dt), 12)
    knots_t = np.array([0.0, 0.30, 0.50, 0.90, 1.20, 1.40, 2.0])
    knots_f = np.array([1000.0, 1000.0, -300.0, -300.0, 700.0, -100.0, 600.0])
    f = np.interp(t, knots_t, knots_f)

    def zero(i):
        ta, tb, fa, fb = knots_t[i], knots_t[i + 1], knots_f[i], knots_f[i + 1]
        return ta + (tb - ta) * fa / (fa - fb)

    flights = [(zero(1), zero(3)), (zero(4), zero(5))]
    wheels = np.column_stack([f, np.full_like(t, 2000.0), -f])  # second never airborne, third mirrored
    r = wheel_statistics(t, wheels, ["w1", "w2", "w3"])
    w1 = r["wheels"]["w1"]
    np.testing.assert_allclose(w1["flights"], flights, atol=1e-12)
    assert w1["airborne_count"] == 2 and not w1["airborne_at_start"]
    assert w1["airborne_time"] == pytest.approx(sum(b - a for a, b in flights), abs=1e-12)
    assert w1["first_liftoff"] == pytest.approx(zero(1), abs=1e-12)
    assert w1["first_landing"] == pytest.approx(zero(3), abs=1e-12)
    assert w1["longest_flight"] == pytest.approx(zero(3) - zero(1), abs=1e-12)
    assert w1["peak_force"] == 1000.0 and w1["min_force"] == -300.0 and w1["static_force"] == 1000.0
    w2 = r["wheels"]["w2"]
    assert w2["airborne_time"] == 0.0 and w2["airborne_count"] == 0
    assert w2["first_liftoff"] is None and w2["first_landing"] is None and w2["flights"] == []
    # the mirror is airborne from the start (not a lift-off) and at the end (no landing)
    w3 = r["wheels"]["w3"]
    assert w3["airborne_at_start"]
    assert w3["airborne_count"] == 2  # lift-offs at zero(3) and zero(5)
    assert w3["first_liftoff"] == pytest.approx(zero(3), abs=1e-12)
    assert w3["first_landing"] == pytest.approx(zero(4), abs=1e-12)
    assert w3["airborne_time"] == pytest.approx(2.0 - w1["airborne_time"], abs=1e-12)
    assert r["total_liftoffs"] == 4 and r["any_airborne"]
    json.dumps(r, allow_nan=False)


@pytest.mark.parametrize("threshold", [0.0, 150.0])
def test_airborne_time_of_a_cosine_force(threshold):
    # f = F0 + F1 cos(w t + phase), F1 > F0 - threshold: airborne while
    # cos(.) <= -(F0 - thr)/F1, i.e. (T/pi) acos((F0 - thr)/F1) per period, one lift-off per period
    F0, F1, T, n_per = 800.0, 1000.0, 0.25, 6
    w = 2 * np.pi / T
    dt = 1e-3
    t = np.arange(0.0, n_per * T + dt / 2, dt)
    phases = np.array([0.0, 0.7])
    f = F0 + F1 * np.cos(w * t[:, None] + phases)
    r = wheel_statistics(t, f, ["a", "b"], threshold=threshold)
    s = (F0 - threshold) / F1
    per_flight = T / np.pi * math.acos(s)
    tol = 2 * n_per * interpolation_bound(F1, w, dt, F0 - threshold)
    for name, ph in zip(("a", "b"), phases):
        st = r["wheels"][name]
        assert st["airborne_count"] == n_per
        assert st["airborne_time"] == pytest.approx(n_per * per_flight, abs=tol)
        assert st["longest_flight"] == pytest.approx(per_flight, abs=2 * tol / n_per)
        # first lift-off: w t + ph = acos(-s)
        assert st["first_liftoff"] == pytest.approx((math.acos(-s) - ph) / w, abs=tol / n_per)
        assert st["first_landing"] == pytest.approx((2 * np.pi - math.acos(-s) - ph) / w, abs=tol / n_per)


def test_clipped_contact_force_locates_liftoff_within_one_step():
    # compression-only force max(0, F0 + F1 sin w t): exact airborne time per period
    # (T/pi) acos(F0/F1); the sampled clip can shift each lift-off and landing by < dt
    F0, F1, T, n_per, dt = 300.0, 1000.0, 0.2, 5, 1e-3
    w = 2 * np.pi / T
    t = np.arange(0.0, n_per * T, dt)
    f = np.maximum(F0 + F1 * np.sin(w * t), 0.0)
    st = wheel_statistics(t, f, ["w"])["wheels"]["w"]
    assert st["airborne_count"] == n_per
    exact = n_per * T / np.pi * math.acos(F0 / F1)
    assert exact - 2 * n_per * dt <= st["airborne_time"] <= exact + 1e-9


def test_element_columns_by_set():
    names = ["tyres #1 (node 3 - node 4)", "bump_stops #1 (node 5 - node 6)", "tyres #2 (node 7)"]
    np.testing.assert_array_equal(element_columns(names, "tyres"), [0, 2])
    np.testing.assert_array_equal(element_columns(names, "bump_stops"), [1])
    np.testing.assert_array_equal(element_columns(["a", "b", "c"], "x", set_names=["x", "y", "x"]), [0, 2])


# --------------------------------------------------------------------------- travel

def test_travel_and_bump_stop_time_on_a_sine():
    # travel A sin(w t) about the static deflection: time above a level L per period is
    # (T/pi) acos(L/A); one entry per period; margins limit - A
    A, T, n_per, dt = 0.12, 0.5, 8, 1e-3   # T / dt a multiple of 4: the peaks are samples
    w = 2 * np.pi / T
    t = np.arange(0.0, n_per * T + dt / 2, dt)
    static = np.array([0.05, -0.02])
    d = static + A * np.sin(w * t)[:, None] * np.array([1.0, 0.5])
    jl, rl = np.array([0.09, 0.10]), np.array([0.10, 0.05])
    r = travel_statistics(t, d, ["s1", "s2"], jounce_limit=jl, rebound_limit=rl)
    for i, name in enumerate(("s1", "s2")):
        amp = A * (1.0, 0.5)[i]
        st = r["stations"][name]
        assert st["static_deflection"] == pytest.approx(static[i], abs=1e-15)
        assert st["max_travel"] == pytest.approx(amp, rel=1e-12)
        assert st["min_travel"] == pytest.approx(-amp, rel=1e-12)
        assert st["jounce_margin"] == pytest.approx(jl[i] - amp, abs=1e-12)
        assert st["rebound_margin"] == pytest.approx(rl[i] - amp, abs=1e-12)
        for side, limit in (("jounce", jl[i]), ("rebound", rl[i])):
            if limit < amp:
                expected = n_per * T / np.pi * math.acos(limit / amp)
                tol = 2 * n_per * interpolation_bound(amp, w, dt, limit)
                assert st[f"{side}_contact_time"] == pytest.approx(expected, abs=tol)
                assert st[f"{side}_hits"] == n_per
            else:
                assert st[f"{side}_contact_time"] == 0.0 and st[f"{side}_hits"] == 0
        assert st["bump_stop_hits"] == st["jounce_hits"] + st["rebound_hits"]
    # s1 hits both stops; s2 (amplitude 0.06) only the rebound stop at 0.05
    assert r["stations"]["s2"]["jounce_hits"] == 0 and r["stations"]["s2"]["rebound_hits"] == n_per
    assert r["total_bump_stop_hits"] == 3 * n_per
    assert r["min_jounce_margin"] == pytest.approx(0.09 - A)
    json.dumps(r, allow_nan=False)


def test_travel_limits_must_be_positive():
    t = np.arange(5) * 0.1
    with pytest.raises(ValueError):
        travel_statistics(t, np.zeros((5, 1)), ["s"], jounce_limit=-0.1, rebound_limit=0.1)


# --------------------------------------------------------------------------- probes

def zero_phase_butterworth_gain(f, dt, fc, order):
    # forward-backward pre-warped bilinear Butterworth: |H|^2 =
    # 1 / (1 + (tan(pi f dt) / tan(pi fc dt))^(2 n)) (Oppenheim & Schafer, 3rd ed., 7.1-7.2)
    return 1.0 / (1.0 + (math.tan(math.pi * f * dt) / math.tan(math.pi * fc * dt)) ** (2 * order))


def test_probe_peaks_of_a_low_and_a_high_sine():
    # a = A1 sin(2 pi 25 t) + A2 sin(2 pi 125 t): both peak at t = 10 ms (a sample), so the raw
    # peak is A1 + A2; low-passed at 30 Hz the signal is G(25) A1 sin + G(125) A2 sin
    dt, f1, f2, A1, A2 = 1e-3, 25.0, 125.0, 1.5, 4.0
    t = np.round(np.arange(0.0, 2.0 + dt / 2, dt), 12)
    a = A1 * np.sin(2 * np.pi * f1 * t) + A2 * np.sin(2 * np.pi * f2 * t)
    # leave out 0.2 s at each end: the forward-backward filter's edge transients (~ 2 / f_c)
    skip = 0.2
    r = probe_peaks(t, {"p": a}, cutoff_hz=30.0, skip=skip, skip_end=skip)["probes"]["p"]
    g1, g2 = (zero_phase_butterworth_gain(f, dt, 30.0, 4) for f in (f1, f2))
    assert 0.7 < g1 < 0.9 and g2 < 1e-5   # the test exercises the roll-off
    n_eval = t.size - 2 * int(round(skip / dt))  # 40 periods of 25 Hz and one final zero sample
    scale = (n_eval - 1) / n_eval
    assert r["peak"] == pytest.approx(A1 + A2, rel=1e-12)
    assert r["peak_g"] == pytest.approx((A1 + A2) / 9.80665, rel=1e-12)
    assert r["rms"] == pytest.approx(math.sqrt(scale * (A1**2 + A2**2) / 2), rel=1e-9)
    # filtered peak within the 125 Hz leak G(125) A2 (and the tiny end-edge effect)
    assert r["filtered_peak"] == pytest.approx(g1 * A1, abs=g2 * A2 + 1e-5 * A1)
    assert r["filtered_peak_g"] == pytest.approx(r["filtered_peak"] / STANDARD_GRAVITY, rel=1e-12)
    assert r["filtered_rms"] == pytest.approx(math.sqrt(scale * ((g1 * A1) ** 2 + (g2 * A2) ** 2) / 2), rel=1e-5)


# --------------------------------------------------------------------------- crew

def seat_transmissibility_closed_form(f):
    # base-excited SDOF, absolute acceleration (Rao, Mechanical Vibrations, 5th ed.)
    w = 2 * np.pi * f
    return math.sqrt((K_SEAT**2 + (C_SEAT * w) ** 2) / ((K_SEAT - M_SEAT * w * w) ** 2 + (C_SEAT * w) ** 2))


def wk_closed_form(f):
    # ISO 2631-1:1997 Annex A, Table A.2, Wk: f1 0.4, f2 100, f3 = f4 12.5 (Q4 0.63),
    # f5 2.37 (Q5 0.91), f6 3.35 (Q6 0.91), K = 1; Q1 = Q2 = 1/sqrt 2
    p = 2j * math.pi * f
    w1, w2, w3, w4, w5, w6 = (2 * math.pi * x for x in (0.4, 100.0, 12.5, 12.5, 2.37, 3.35))
    hh = 1 / (1 + math.sqrt(2) * w1 / p + (w1 / p) ** 2)
    hl = 1 / (1 + math.sqrt(2) * p / w2 + (p / w2) ** 2)
    ht = (1 + p / w3) / (1 + p / (0.63 * w4) + (p / w4) ** 2)
    hs = (1 + p / (0.91 * w5) + (p / w5) ** 2) / (1 + p / (0.91 * w6) + (p / w6) ** 2) * (w5 / w6) ** 2
    return abs(hh * hl * ht * hs)


def absorbed_power_k(f):
    # K(f) = |14.5 s (s + 44) / ((s + 63)(s^2 + 24 s + 750))|^2 / 0.3048^2 W/(m/s^2)^2,
    # the vertical absorbed-power filter (acceleration in ft/s^2) of Project Chrono's ChFilters
    s = 2j * math.pi * f
    return abs(14.5 * s * (s + 44) / ((s + 63) * (s * s + 24 * s + 750))) ** 2 / 0.3048**2


@pytest.mark.parametrize("amp", [1.0, 3.0])
def test_crew_station_on_a_floor_sine_against_closed_forms(amp):
    # steady 4 Hz floor sine of amplitude amp: seat amplitude |H| amp; a_w = |Wk| |H| amp / sqrt2;
    # VDV = |Wk| |H| amp (3 T / 8)^(1/4) over an integer number of periods; MTVV = a_w;
    # absorbed power K(f) (|H| amp)^2 / 2
    dt, f = 2e-3, 4.0
    settle = 30.0   # seat transient e^(-zeta w_n t) = e^-15 by then; Wk high pass far sooner
    t = np.arange(0.0, settle + 20.0, dt)
    r = crew_station_metrics(t, {"driver": amp * np.sin(2 * np.pi * f * t)}, m=M_SEAT, k=K_SEAT, c=C_SEAT,
                             skip=settle)
    st = r["stations"]["driver"]
    seat_amp = seat_transmissibility_closed_form(f) * amp
    aw_amp = wk_closed_form(f) * seat_amp
    duration = (t.size - int(round(settle / dt))) * dt
    # ramp-invariant seat recursion on a sampled sine: amplitude error ~ (w dt)^2 / 12 (post.crew)
    rel = 2e-4 + (2 * math.pi * f * dt) ** 2 / 12
    assert st["rms"] == pytest.approx(seat_amp / math.sqrt(2), rel=rel)
    assert st["a_w"] == pytest.approx(aw_amp / math.sqrt(2), rel=rel)
    assert st["mtvv"] == pytest.approx(aw_amp / math.sqrt(2), rel=rel)
    assert st["vdv"] == pytest.approx(aw_amp * (3 * duration / 8) ** 0.25, rel=rel)
    assert st["floor_a_w"] == pytest.approx(wk_closed_form(f) * amp / math.sqrt(2), rel=2e-4)
    power = absorbed_power_k(f) * seat_amp**2 / 2
    assert st["absorbed_power"] == pytest.approx(power, rel=2 * rel)
    assert st["ride_limited"] == (power >= 6.0)
    assert r["seat"]["frequency"] == pytest.approx(math.sqrt(K_SEAT / M_SEAT) / (2 * math.pi), rel=1e-12)
    json.dumps(r, allow_nan=False)


def test_ride_limit_flag_switches_at_six_watts():
    # closed-form power K(f) (|H| amp)^2 / 2 = 3 W and 12 W on a 4 Hz floor sine
    dt, f, settle = 2e-3, 4.0, 30.0
    t = np.arange(0.0, settle + 10.0, dt)
    per_unit = absorbed_power_k(f) * seat_transmissibility_closed_form(f) ** 2 / 2
    floors = {name: math.sqrt(p / per_unit) * np.sin(2 * np.pi * f * t) for name, p in (("3W", 3.0), ("12W", 12.0))}
    r = crew_station_metrics(t, floors, skip=settle)
    assert not r["stations"]["3W"]["ride_limited"] and r["stations"]["12W"]["ride_limited"]
    assert r["ride_limit_w"] == 6.0


def test_crew_station_metrics_match_crew_comfort():
    # declared cross-check: the same input through hullvib.post.crew.crew_comfort
    dt = 2e-3
    t = np.arange(0.0, 12.0, dt)
    rng = np.random.default_rng(3)
    floor = {"driver": np.convolve(rng.standard_normal(t.size), np.ones(25) / 25, "same"),
             "commander": np.where(t < 0.2, 20 * np.sin(np.pi * t / 0.2) ** 2, 0.0)}
    r = crew_station_metrics(t, floor, m=90.0, k=30e3, c=300.0, weighting="k", skip=1.0)
    for name, a in floor.items():
        ref = crew_comfort(a, dt, m=90.0, k=30e3, c=300.0, weighting="k", skip=1.0)
        st = r["stations"][name]
        for key in ("a_w", "vdv", "mtvv", "peak", "rms", "crest_factor"):
            assert st[key] == pytest.approx(ref["seat"][key], rel=1e-12)
        assert st["absorbed_power"] == pytest.approx(ref["absorbed_power"], rel=1e-12)
        assert st["ride_limited"] == ref["ride_limited"]
        assert st["floor_a_w"] == pytest.approx(ref["floor"]["a_w"], rel=1e-12)
        np.testing.assert_allclose(seat_accelerations(t, {name: a}, m=90.0, k=30e3, c=300.0)[name],
                                   ref["seat_accel"], rtol=0, atol=0)


# --------------------------------------------------------------------------- SRS

def test_srs_of_a_half_sine_matches_post_shock():
    # declared cross-check: the maximax is hullvib.post.shock's on the same frequencies
    dt = 1e-4
    t = np.arange(0.0, 0.1, dt)
    pulse = np.where(t < 0.011, 100.0 * np.sin(np.pi * t / 0.011), 0.0)
    r = shock_spectra(t, {"floor": pulse}, f_min=5.0, Q=10.0, fraction=6)
    f = np.asarray(r["frequencies"])
    ref = shock_response_spectrum(pulse, dt, f, 10.0)
    np.testing.assert_allclose(r["probes"]["floor"]["maximax"], ref.maximax, rtol=1e-13)
    # the upper frequency: min(f_mode_max, 1 / (10 dt)) = 1000 Hz here (no f_mode_max)
    assert r["f_upper_limit"] == pytest.approx(0.1 / dt) and f.max() <= 1000.0 * (1 + 1e-12)
    assert f.max() > 1000.0 / 2 ** (1 / 6) * (1 - 1e-9)


def test_srs_of_a_long_sine_at_resonance_is_q_times_amplitude():
    # steady absolute-acceleration response at r = 1: |H| = sqrt(1 + (2 zeta)^2) / (2 zeta)
    # = Q sqrt(1 + 1/Q^2) times the input amplitude (base-excited SDOF, Rao 5th ed.)
    Q, A, f0, dt = 10.0, 2.0, 62.5, 1e-4          # 62.5 Hz = 1000 * 2^(-4): on the 1/12 series
    n_cycles = 60                                  # build-up 1 - exp(-pi n / Q) = 1 - 7e-9
    t = np.arange(0.0, n_cycles / f0, dt)
    r = shock_spectra(t, {"p": A * np.sin(2 * np.pi * f0 * t)}, f_min=50.0, f_max=5000.0, Q=Q,
                      f_mode_max=80.0)
    f = np.asarray(r["frequencies"])
    assert r["f_upper"] == pytest.approx(min(80.0, 0.1 / dt)) and r["f_max_requested"] == 5000.0
    assert f.max() <= 80.0
    k = int(np.argmin(np.abs(f - f0)))
    assert f[k] == pytest.approx(f0, rel=1e-12)
    steady = A * Q * math.sqrt(1 + 1 / Q**2)
    # sampled peak within 1 - cos(pi f0 dt) = 2e-4; recursion error ~ (f0 dt)^2 = 4e-5
    maximax = r["probes"]["p"]["maximax"][k]
    assert maximax == pytest.approx(steady, rel=5e-4)
    assert r["probes"]["p"]["peak_frequency"] == pytest.approx(f0)
    assert maximax / A == pytest.approx(Q, rel=1 / Q**2)   # "Q times the amplitude"


# --------------------------------------------------------------------------- figures

@pytest.fixture
def run():
    dt = 2e-3
    t = np.arange(0.0, 3.0, dt)
    nw = 4
    phase = np.arange(nw)[None, :]
    force = np.maximum(0.0, 20e3 + 25e3 * np.sin(2 * np.pi * 1.5 * t[:, None] - phase))
    deflection = 0.1 + 0.12 * np.sin(2 * np.pi * 1.5 * t[:, None] - phase)
    names = [f"tyres #{i + 1} (node {i + 1})" for i in range(nw)]
    accel = {"cg": 3 * np.sin(2 * np.pi * 2 * t) + np.sin(2 * np.pi * 80 * t),
             "turret": 2 * np.sin(2 * np.pi * 3 * t)}
    return t, force, deflection, names, accel


def n_lines(ax):
    return len(ax.get_lines())


def test_figures_have_expected_axes_and_lines(run, tmp_path):
    t, force, deflection, names, accel = run
    sides = ["left", "right", "left", "right"]
    fig = tyre_force_figure(t, force, names, sides=sides)
    assert len(fig.axes) == 2 and [n_lines(ax) for ax in fig.axes] == [2, 2]
    assert len(tyre_force_figure(t, force, names).axes) == 1
    assert len(tyre_force_figure(t, force, names, sides=[1.2, -1.2, 1.2, -1.2]).axes) == 2

    stats = wheel_statistics(t, force, names)
    fig = airborne_timeline_figure(t, force, names)
    (ax,) = fig.axes
    assert len(ax.collections) == len(names)
    # the bars of each wheel are its flights
    for i, name in enumerate(names):
        paths = ax.collections[i].get_paths()
        starts = sorted(p.vertices[:, 0].min() for p in paths)
        np.testing.assert_allclose(starts, [a for a, _ in stats["wheels"][name]["flights"]], atol=1e-12)

    fig = travel_figure(t, deflection, names, jounce_limit=0.1, rebound_limit=0.08, sides=sides)
    assert len(fig.axes) == 2 and [n_lines(ax) for ax in fig.axes] == [2 + 2, 2 + 2]

    fig = probe_acceleration_figure(t, accel)
    assert len(fig.axes) == 2 and [n_lines(ax) for ax in fig.axes] == [2, 2]

    fig = srs_figure(shock_spectra(t, accel, f_mode_max=60.0))
    (ax,) = fig.axes
    assert n_lines(ax) == 2 and ax.get_xscale() == "log" and ax.get_yscale() == "log"

    metrics = crew_station_metrics(t, accel, skip=0.5)
    fig = crew_seat_figure(t, seat_accelerations(t, accel), metrics)
    (ax,) = fig.axes
    assert n_lines(ax) == 2
    labels = [txt.get_text() for txt in ax.get_legend().get_texts()]
    assert all("a_w = " in s and "VDV = " in s for s in labels)

    path = str(tmp_path / "seat.png")
    assert save_figure(fig, path) == path
    with open(path, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    assert os.listdir(tmp_path) == ["seat.png"]   # no temporary file left beside it


# --------------------------------------------------------------------------- bad input

def test_bad_input_is_rejected():
    t = np.arange(10) * 0.01
    with pytest.raises(ValueError, match="uniformly"):
        wheel_statistics(np.r_[t[:5], t[5:] + 0.003], np.ones((10, 1)), ["w"])
    with pytest.raises(ValueError, match="shape"):
        wheel_statistics(t, np.ones((10, 2)), ["w"])
    with pytest.raises(ValueError, match="NaN"):
        probe_peaks(t, {"p": np.r_[np.ones(9), np.nan]}, cutoff_hz=10.0)
    with pytest.raises(ValueError, match="skip"):
        probe_peaks(t, {"p": np.ones(10)}, cutoff_hz=10.0, skip=1.0)
