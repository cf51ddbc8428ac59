"""Decimal text of float tables, as C's ``printf("%.10g")`` writes each number, compiled.

A 25 s history at 1 ms is 25,001 rows of about 110 numbers; Python's ``%`` formatting (what
``numpy.savetxt`` does row by row) takes about 0.55 us a number, 1.5 s for that table. Here each
number is split into a sign, a 10-digit integer ``D`` and a decimal exponent ``E`` with
``|x| ~ D 10^(E - 9)``, and the text is written from them by a compiled kernel:

* ``D`` is ``|x| 10^(9 - E)`` rounded to the nearest integer in double precision. Its relative
  error (two roundings, each at most half an ulp, and the power of ten's) can move the rounding
  of ``D`` only when the scaled value lies within ``TIE_BAND`` of a half-integer; those few
  numbers (about 1 in 10^5) are formatted by Python instead, so every number is the correctly
  rounded ``%.10g`` text (C99 7.19.6.1: ``%g`` uses style ``e`` when ``E < -4`` or ``E >= P``,
  else style ``f`` with ``P - 1 - E`` decimals, trailing zeros and a trailing point removed).
* NaN and infinities are written ``nan``, ``inf`` and ``-inf``, and ``-0.0`` as ``-0``, as C does.
"""

from __future__ import annotations

import numpy as np
from hullvib.compiled import njit

PRECISION = 10
#: half-width of the band around a half-integer in which double-precision scaling may round
#: ``D`` the wrong way (the scaled value is below 1e10, where an ulp is 2e-6; 1e-4 leaves room)
TIE_BAND = 1e-4


@njit(cache=True)
def _split(values, D, E, fallback):
    """Sign-free digits ``D`` (10^9 <= D < 10^10) and exponents ``E`` of each finite non-zero
    value; ``fallback`` marks those to be formatted exactly elsewhere."""
    n = values.size
    for i in range(n):
        x = values[i]
        if not np.isfinite(x) or x == 0.0:
            D[i] = 0
            E[i] = 0
            continue
        a = abs(x)
        e = int(np.floor(np.log10(a)))
        for _ in range(3):  # log10 may be off by one near powers of ten
            p = PRECISION - 1 - e
            if p >= 0:
                t = a * 10.0 ** min(p, 300) * (10.0 ** (p - 300) if p > 300 else 1.0)
            else:
                t = a / 10.0 ** (-p)
            if t >= 10.0 ** PRECISION - 0.5:
                e += 1
            elif t < 10.0 ** (PRECISION - 1) - 0.5:
                e -= 1
            else:
                break
        r = np.floor(t)
        frac = t - r
        if abs(frac - 0.5) < TIE_BAND or p > 300 or p < -300:
            fallback[i] = True
        d = np.int64(r) + (1 if frac >= 0.5 else 0)
        if d >= np.int64(10) ** PRECISION:
            d //= 10
            e += 1
        D[i] = d
        E[i] = e


@njit(cache=True, inline="always")
def _write_number(out, pos, x, d, e, digits):
    """Write one number at ``out[pos:]`` (``digits``: a 10-byte work array); returns the new position."""
    if np.isnan(x):
        out[pos] = 110; out[pos + 1] = 97; out[pos + 2] = 110  # noqa: E702  (nan)
        return pos + 3
    if x < 0.0 or (x == 0.0 and np.signbit(x)):
        out[pos] = 45  # '-'
        pos += 1
    if np.isinf(x):
        out[pos] = 105; out[pos + 1] = 110; out[pos + 2] = 102  # noqa: E702  (inf)
        return pos + 3
    if x == 0.0:
        out[pos] = 48
        return pos + 1
    v = d
    for k in range(PRECISION - 1, -1, -1):
        digits[k] = 48 + v % 10
        v //= 10
    last = PRECISION - 1  # last significant digit after removing trailing zeros
    while last > 0 and digits[last] == 48:
        last -= 1
    if -4 <= e < PRECISION:  # style f
        if e >= 0:
            for k in range(e + 1):
                out[pos] = digits[k]
                pos += 1
            if last > e:
                out[pos] = 46
                pos += 1
                for k in range(e + 1, last + 1):
                    out[pos] = digits[k]
                    pos += 1
        else:
            out[pos] = 48
            out[pos + 1] = 46
            pos += 2
            for _ in range(-e - 1):
                out[pos] = 48
                pos += 1
            for k in range(last + 1):
                out[pos] = digits[k]
                pos += 1
        return pos
    out[pos] = digits[0]  # style e
    pos += 1
    if last > 0:
        out[pos] = 46
        pos += 1
        for k in range(1, last + 1):
            out[pos] = digits[k]
            pos += 1
    out[pos] = 101
    out[pos + 1] = 45 if e < 0 else 43
    pos += 2
    ae = abs(e)
    nd = 3 if ae >= 100 else 2
    for k in range(nd - 1, -1, -1):
        out[pos + k] = 48 + ae % 10
        ae //= 10
    return pos + nd


@njit(cache=True)
def _write_table(values, D, E):
    rows, cols = values.shape
    out = np.empty(rows * cols * 17 + rows, np.uint8)  # at most 16 characters a number, plus separators
    digits = np.empty(PRECISION, np.uint8)
    pos = 0
    for i in range(rows):
        for j in range(cols):
            if j:
                out[pos] = 44
                pos += 1
            pos = _write_number(out, pos, values[i, j], D[i, j], E[i, j], digits)
        out[pos] = 10
        pos += 1
    return out[:pos]


def format_table(values: np.ndarray) -> str:
    """Rows of ``values`` (2-D float) as CSV lines, each number as ``"%.10g" % x`` writes it."""
    return format_table_bytes(values).decode("ascii")


def format_table_bytes(values: np.ndarray) -> bytes:
    """:func:`format_table` as ASCII bytes (for writing to a binary file)."""
    values = np.ascontiguousarray(values, dtype=float)
    if values.ndim != 2:
        raise ValueError(f"values must be 2-D, got shape {values.shape}")
    if values.size == 0:
        return b"\n" * values.shape[0]
    flat = values.ravel()
    D = np.zeros(flat.size, np.int64)
    E = np.zeros(flat.size, np.int64)
    fallback = np.zeros(flat.size, np.bool_)
    _split(flat, D, E, fallback)
    for i in np.flatnonzero(fallback):  # near a rounding tie: the exact digits from C's printf
        mantissa, exponent = ("%.9e" % abs(float(flat[i]))).split("e")
        D[i] = int(mantissa.replace(".", ""))
        E[i] = int(exponent)
    return _write_table(values, D.reshape(values.shape), E.reshape(values.shape)).tobytes()
