"""Compiled dense linear algebra for the small-system Newton kernels.

LU factorisation with partial pivoting (Golub & Van Loan, *Matrix Computations*, 4th ed.,
alg. 3.4.1) and the triangular solves, written for numba so that a step kernel factorises
and solves without leaving compiled code.
"""

from __future__ import annotations

import math

from hullvib.compiled import njit

__all__ = ["lu_factor", "lu_solve", "norm2", "add_weighted_gram"]


@njit(cache=True)
def lu_factor(A, LU, piv):
    """Dense LU with partial pivoting in place of LU; returns False on a zero pivot."""
    n = A.shape[0]
    LU[:, :] = A
    scale = 0.0
    for i in range(n):
        scale = max(scale, abs(A[i, i]))
    tiny = 1e-14 * scale if scale > 0 else 1e-300
    for j in range(n):
        p = j
        best = abs(LU[j, j])
        for i in range(j + 1, n):
            if abs(LU[i, j]) > best:
                best = abs(LU[i, j])
                p = i
        piv[j] = p
        if best <= tiny:
            return False
        if p != j:
            for m in range(n):
                tmp = LU[j, m]
                LU[j, m] = LU[p, m]
                LU[p, m] = tmp
        inv = 1.0 / LU[j, j]
        for i in range(j + 1, n):
            LU[i, j] *= inv
            lij = LU[i, j]
            if lij != 0.0:
                for m in range(j + 1, n):
                    LU[i, m] -= lij * LU[j, m]
    return True


@njit(cache=True)
def lu_solve(LU, piv, b, x):
    """Solve ``A x = b`` with the factors of :func:`lu_factor` (``x`` written in place)."""
    n = LU.shape[0]
    x[:] = b
    for j in range(n):
        p = piv[j]
        if p != j:
            tmp = x[j]
            x[j] = x[p]
            x[p] = tmp
    for i in range(n):
        s = x[i]
        for m in range(i):
            s -= LU[i, m] * x[m]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i]
        for m in range(i + 1, n):
            s -= LU[i, m] * x[m]
        x[i] = s / LU[i, i]


@njit(cache=True)
def norm2(x):
    """Euclidean norm of a 1-D array."""
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i] * x[i]
    return math.sqrt(s)


@njit(cache=True)
def add_weighted_gram(T, D, w):
    """``T += D^T diag(w) D`` for a dense ``D (m, n)`` (rows with ``w = 0`` or zero entries skipped)."""
    n = T.shape[0]
    for s in range(D.shape[0]):
        ws = w[s]
        if ws != 0.0:
            for q in range(n):
                dq = D[s, q]
                if dq != 0.0:
                    f = ws * dq
                    for m in range(n):
                        T[q, m] += f * D[s, m]
