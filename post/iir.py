"""Recursive (IIR) digital filters: design by the bilinear transform and filtering in
transposed direct form II, compiled.

* :func:`bilinear` maps an analogue transfer function ``b(s) / a(s)`` to the z-domain with
  ``s = 2 fs (z - 1) / (z + 1)`` (Oppenheim & Schafer, *Discrete-Time Signal Processing*,
  3rd ed., section 7.1.2).
* :func:`butter_lowpass_sos` is the digital Butterworth low pass as second-order sections:
  the analogue poles ``wc exp(j pi (2k + N - 1) / (2N))`` with the pre-warped cutoff
  ``wc = 2 fs tan(pi fc / fs)`` (so the digital -3 dB point is exactly ``fc``), each mapped by the
  bilinear transform, every zero at ``z = -1`` (ibid., section 7.2).
* :func:`lfilter` and :func:`sosfilt` run the recursion of transposed direct form II
  (ibid., section 6.4.2) from a given or a zero state.
* :func:`sosfiltfilt` runs a cascade forward and backward over the record extended at both ends by
  its odd reflection, each pass started from the steady state of a constant input scaled to the
  first sample it meets (Gustafsson, IEEE Trans. Signal Processing 44 (1996) 988-992, for the
  edge transients): zero phase, squared magnitude.
* :func:`srs_peaks` runs one second-order recursion per natural frequency and keeps only the
  peaks the shock response spectrum needs.
"""

from __future__ import annotations

import math

import numpy as np
from hullvib.compiled import njit

__all__ = ["bilinear", "butter_lowpass_sos", "lfilter", "sosfilt", "sosfilt_steady_state", "sosfiltfilt",
           "sos_response", "srs_peaks"]


def _polynomial_power(root_sign: float, k: int) -> np.ndarray:
    """Coefficients (highest power first) of ``(z + root_sign)**k``."""
    out = np.ones(1)
    for _ in range(k):
        out = np.convolve(out, [1.0, root_sign])
    return out


def bilinear(b, a, fs: float):
    """Digital ``(bz, az)`` (highest power of z first, ``az[0] = 1``) of the analogue
    ``b(s) / a(s)`` (highest power of s first) by ``s = 2 fs (z - 1) / (z + 1)``.

    Multiplying through by ``(z + 1)**D``, ``D`` the larger degree, each term ``c_k s**k`` becomes
    ``c_k (2 fs)**k (z - 1)**k (z + 1)**(D - k)``.
    """
    b = np.atleast_1d(np.asarray(b, dtype=float))
    a = np.atleast_1d(np.asarray(a, dtype=float))
    if not (np.isfinite(fs) and fs > 0.0):
        raise ValueError(f"fs must be > 0, got {fs}")
    degree = max(b.size, a.size) - 1

    def mapped(p):
        out = np.zeros(degree + 1)
        top = p.size - 1
        for i, c in enumerate(p):
            k = top - i
            out += c * (2.0 * fs) ** k * np.convolve(_polynomial_power(-1.0, k), _polynomial_power(1.0, degree - k))
        return out

    bz, az = mapped(b), mapped(a)
    if az[0] == 0.0:
        raise ValueError("the analogue denominator maps to a zero leading coefficient")
    return bz / az[0], az / az[0]


def butter_lowpass_sos(order: int, cutoff_hz: float, fs: float) -> np.ndarray:
    """Digital Butterworth low pass of ``order`` as (n_sections, 6) rows ``[b0 b1 b2 1 a1 a2]``.

    Conjugate pole pairs make the second-order sections, ordered from the pole farthest from the
    unit circle to the nearest; an odd order adds one first-order section (``b2 = a2 = 0``) first.
    The gain makes the response 1 at f = 0 and is carried by the first section.
    """
    order = int(order)
    if order < 1:
        raise ValueError(f"order must be >= 1, got {order}")
    if not (0.0 < cutoff_hz < 0.5 * fs):
        raise ValueError(f"cutoff must be in (0, {0.5 * fs:g}) Hz, got {cutoff_hz}")
    wc = 2.0 * fs * math.tan(math.pi * cutoff_hz / fs)
    k = np.arange(order)
    poles_s = wc * np.exp(1j * math.pi * (2 * k + order + 1) / (2 * order))
    poles_z = (2.0 * fs + poles_s) / (2.0 * fs - poles_s)
    rows = []
    upper = poles_z[poles_z.imag > 1e-14 * abs(poles_z).max()]
    upper = upper[np.argsort(np.abs(upper))]  # farthest from the unit circle first
    if order % 2:
        p = float(poles_z[np.argmin(np.abs(poles_z.imag))].real)
        rows.append([1.0, 1.0, 0.0, 1.0, -p, 0.0])
    for p in upper:
        rows.append([1.0, 2.0, 1.0, 1.0, -2.0 * p.real, abs(p) ** 2])
    sos = np.array(rows)
    dc = np.prod(sos[:, :3].sum(axis=1) / sos[:, 3:].sum(axis=1))
    sos[0, :3] /= dc
    return sos


def sos_response(sos, f_hz, fs: float) -> np.ndarray:
    """Complex frequency response of the cascade at ``f_hz`` (each section's polynomials in
    ``z**-1`` evaluated at ``z = exp(j 2 pi f / fs)``)."""
    zi = np.exp(-2j * math.pi * np.asarray(f_hz, dtype=float) / fs)
    h = np.ones_like(zi)
    for b0, b1, b2, a0, a1, a2 in np.asarray(sos, dtype=float):
        h *= (b0 + b1 * zi + b2 * zi * zi) / (a0 + a1 * zi + a2 * zi * zi)
    return h


@njit(cache=True)
def _df2t(b, a, x, state, y):
    """Transposed direct form II over the columns of ``x`` (n, m) with ``a[0] = 1``:
    ``y = b0 x + s0``, ``s_k = b_(k+1) x - a_(k+1) y + s_(k+1)``; ``state`` (order, m) is updated."""
    n, m = x.shape
    order = b.size - 1
    for j in range(m):
        for i in range(n):
            xi = x[i, j]
            if order == 0:
                y[i, j] = b[0] * xi
                continue
            yi = b[0] * xi + state[0, j]
            for k in range(order - 1):
                state[k, j] = b[k + 1] * xi - a[k + 1] * yi + state[k + 1, j]
            state[order - 1, j] = b[order] * xi - a[order] * yi
            y[i, j] = yi


@njit(cache=True)
def _sos_df2t(sos, x, state, y):
    """A cascade of second-order sections, each in transposed direct form II, over the columns
    of ``x`` (n, m); ``state`` (n_sections, 2, m) is updated."""
    n, m = x.shape
    ns = sos.shape[0]
    for j in range(m):
        for i in range(n):
            v = x[i, j]
            for s in range(ns):
                w = sos[s, 0] * v + state[s, 0, j]
                state[s, 0, j] = sos[s, 1] * v - sos[s, 4] * w + state[s, 1, j]
                state[s, 1, j] = sos[s, 2] * v - sos[s, 5] * w
                v = w
            y[i, j] = v


def _columns(x, axis: int):
    """``x`` as a C-contiguous (n, m) float array along ``axis`` and the way back."""
    x = np.asarray(x, dtype=float)
    moved = np.moveaxis(x, axis, 0)
    shape = moved.shape
    flat = np.ascontiguousarray(moved.reshape(shape[0], -1))
    return flat, lambda y: np.moveaxis(y.reshape(shape), 0, axis)


def lfilter(b, a, x, axis: int = -1):
    """``y`` of ``a(z) y = b(z) x`` (coefficients of ``z**-k``, ``a[0] != 0``) along ``axis``
    from a zero state."""
    b = np.atleast_1d(np.asarray(b, dtype=float))
    a = np.atleast_1d(np.asarray(a, dtype=float))
    if a[0] == 0.0:
        raise ValueError("a[0] must not be zero")
    size = max(a.size, b.size)
    bn = np.zeros(size)
    an = np.zeros(size)
    bn[:b.size] = b / a[0]
    an[:a.size] = a / a[0]
    flat, back = _columns(x, axis)
    y = np.empty_like(flat)
    _df2t(bn, an, flat, np.zeros((size - 1, flat.shape[1])), y)
    return back(y)


def _check_sos(sos) -> np.ndarray:
    sos = np.ascontiguousarray(np.atleast_2d(np.asarray(sos, dtype=float)))
    if sos.ndim != 2 or sos.shape[1] != 6:
        raise ValueError(f"sos must be (n_sections, 6), got shape {sos.shape}")
    if np.any(sos[:, 3] == 0.0):
        raise ValueError("every section needs a0 != 0")
    return np.ascontiguousarray(np.column_stack((sos[:, :3] / sos[:, 3:4], np.ones(len(sos)), sos[:, 4:] / sos[:, 3:4])))


def sosfilt(sos, x, axis: int = -1):
    """Cascade of second-order sections (rows ``[b0 b1 b2 a0 a1 a2]``) along ``axis`` from a
    zero state."""
    sos = _check_sos(sos)
    flat, back = _columns(x, axis)
    y = np.empty_like(flat)
    _sos_df2t(sos, flat, np.zeros((len(sos), 2, flat.shape[1])), y)
    return back(y)


def sosfilt_steady_state(sos) -> np.ndarray:
    """(n_sections, 2) states of the cascade after a constant unit input forever.

    A section with input level ``u`` settles at ``y = u H_s(1)``, ``H_s(1) = sum(b) / sum(a)``,
    and its state equations give ``s_1 = u b2 - a2 y`` and ``s_0 = u b1 - a1 y + s_1``; each section's
    input is the previous one's output.
    """
    sos = _check_sos(sos)
    out = np.empty((len(sos), 2))
    u = 1.0
    for s, (b0, b1, b2, _, a1, a2) in enumerate(sos):
        y = u * (b0 + b1 + b2) / (1.0 + a1 + a2)
        out[s, 1] = u * b2 - a2 * y
        out[s, 0] = u * b1 - a1 * y + out[s, 1]
        u = y
    return out


def default_padding(sos) -> int:
    """Samples of odd extension at each end: three times the number of coefficients of the
    cascade, less the trailing zeros of first-order sections (the usual choice)."""
    sos = np.atleast_2d(np.asarray(sos, dtype=float))
    return 3 * (2 * len(sos) + 1 - min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum())))


def sosfiltfilt(sos, x, axis: int = -1, padlen: int | None = None):
    """Zero-phase forward-backward filtering of ``x`` along ``axis`` by the cascade ``sos``.

    The record is extended by ``padlen`` samples at each end by odd reflection about its end
    values (``2 x[0] - x[k]``); each pass starts from the steady state of a constant input equal
    to the first sample it meets, so a constant record passes unchanged; the extension is
    removed afterwards.
    """
    sos = _check_sos(sos)
    flat, back = _columns(x, axis)
    n, m = flat.shape
    pad = default_padding(sos) if padlen is None else int(padlen)
    if pad < 0 or pad >= max(n, 1):
        raise ValueError(f"padlen must be in [0, {n - 1}] for {n} samples, got {pad}")
    if pad:
        ext = np.concatenate((2.0 * flat[:1] - flat[pad:0:-1], flat, 2.0 * flat[-1:] - flat[-2:-pad - 2:-1]))
    else:
        ext = flat
    ext = np.ascontiguousarray(ext)
    steady = sosfilt_steady_state(sos)
    forward = np.empty_like(ext)
    _sos_df2t(sos, ext, steady[:, :, None] * ext[0][None, None, :], forward)
    reverse = np.ascontiguousarray(forward[::-1])
    backward = np.empty_like(reverse)
    _sos_df2t(sos, reverse, steady[:, :, None] * reverse[0][None, None, :], backward)
    y = backward[::-1]
    return back(np.ascontiguousarray(y[pad:pad + n]))


@njit(cache=True)
def _srs_kernel(b, a, x, tail, out):
    """Per natural frequency k: the recursion ``y_i = b0 x_i + b1 x_(i-1) + b2 x_(i-2)
    - a1 y_(i-1) - a2 y_(i-2)`` over ``x`` then ``tail`` zeros; ``out[k]`` = (max |y| over the
    record, max |y| over the tail, max(y, 0), max(-y, 0))."""
    n = x.size
    for k in range(b.shape[0]):
        b0, b1, b2 = b[k, 0], b[k, 1], b[k, 2]
        a1, a2 = a[k, 1], a[k, 2]
        s0 = 0.0
        s1 = 0.0
        prim = 0.0
        resid = 0.0
        hi = 0.0
        lo = 0.0
        for i in range(n + tail):
            xi = x[i] if i < n else 0.0
            y = b0 * xi + s0
            s0 = b1 * xi - a1 * y + s1
            s1 = b2 * xi - a2 * y
            if i < n:
                if abs(y) > prim:
                    prim = abs(y)
            elif abs(y) > resid:
                resid = abs(y)
            if y > hi:
                hi = y
            if -y > lo:
                lo = -y
        out[k, 0] = prim
        out[k, 1] = resid
        out[k, 2] = hi
        out[k, 3] = lo


def srs_peaks(b, a, x, tail: int) -> np.ndarray:
    """(nf, 4) peaks of the second-order recursions ``b[k] / a[k]`` (rows of 3, ``a[k, 0] = 1``)
    driven by ``x`` and then ``tail`` zeros: max |y| over the record (primary), max |y| over the
    tail (residual), the largest positive and the largest negative value."""
    b = np.ascontiguousarray(np.atleast_2d(np.asarray(b, dtype=float)))
    a = np.ascontiguousarray(np.atleast_2d(np.asarray(a, dtype=float)))
    if b.shape != a.shape or b.shape[1] != 3 or np.any(a[:, 0] != 1.0):
        raise ValueError("b and a must be (nf, 3) with a[:, 0] = 1")
    out = np.empty((b.shape[0], 4))
    _srs_kernel(b, a, np.ascontiguousarray(np.asarray(x, dtype=float)), int(tail), out)
    return out
