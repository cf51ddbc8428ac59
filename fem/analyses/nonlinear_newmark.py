"""Newton-Raphson Newmark-beta integration with nonlinear scalar springs and dampers.

Equation of motion over the free DOFs ``f`` (prescribed DOFs ``p`` as in
:mod:`hullvib.analyses.newmark`)::

    M a + C v + K u + D_f^T F(D_f u + D_p u_p) + Dd_f^T F_d(Dd_f v + Dd_p v_p)
        = f(t) - M_fp a_p - C_fp v_p - K_fp u_p

``F``/``F_d`` are the laws of :class:`hullvib.elements.nonlinear_spring.NonlinearElements`
evaluated on the deflections (relative velocities) given by the sparse operators
``D`` (``Dd``); see that module for the sign convention.

Each step solves the residual of the equation at ``t_{n+1}`` with the Newmark relations
(Bathe, *Finite Element Procedures*, 1996, sec. 9.2.4 and 8.4 with Table 9.3)::

    a_{n+1} = c0 Du - c2 v_n - c3 a_n,   v_{n+1} = v_n + c6 a_n + c7 a_{n+1},   Du = u_{n+1} - u_n

by Newton-Raphson on the increment ``Du`` (predictor ``Du = 0``) with the consistent tangent

    K_T = K + D_f^T diag(k_t) D_f + c0 M + c1 (C + Dd_f^T diag(c_t) Dd_f).

Convergence (both must hold after at least one correction ``du``)::

    ||r||  <= tol_force * max(||f(t) - coupling||, ||M a||, ||K u + C v + D^T F + Dd^T F_d||, ref_f)
    ||du|| <= tol_disp  * max(||u_{n+1}||, ref_u)

with ``ref_f`` and ``ref_u`` the largest of these force and displacement norms over the
steps done so far (so a system coming to rest is not asked for digits below the run's
own scale). Euclidean norms over the free DOFs.

``newton = "full"`` refactorises the tangent every iteration (quadratic convergence);
``"modified"`` keeps the last factorised tangent (the initial state's, refreshed at the
start of a step after a step that needed more than ``refactor_after`` iterations, and
switched to full Newton within a step that has not converged after ``refactor_after``
iterations). Safeguard: if a trial iterate leaves a law's range (hydro-gas bottoming) the
last correction is halved (up to 30 times); if a correction increases ``||r||`` it is
halved (up to 8 times, a backtracking line search) and the rest of the step uses full
Newton.

Small systems (``nf <= DENSE_LIMIT``, or ``solver = "dense"``) run the whole step loop in
a compiled (numba) kernel on dense matrices with a dense LU with partial pivoting, so
the 18-DOF ride model costs a few microseconds per step; larger ones use sparse
factorisations from :mod:`hullvib.linalg` in a Python loop. Both implement the same
iteration and criteria.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit

from hullvib.elements.nonlinear_spring import (
    LAW_HYDROGAS,
    LAW_POLYNOMIAL,
    LAW_TABLE,
    NonlinearElements,
    SpringOutOfRange,
)
from hullvib.errors import InputError, ModelError

from .newmark import (
    NewmarkOptions,
    TransientResult,
    _as_sparse,
    _check_mass_rows,
    _ForceHistory,
    _n_prescribed,
    _output_operators,
    _prescribed_history,
    _progress_every,
    check_stability,
    newmark_coefficients,
)

__all__ = ["NonlinearSystem", "static_equilibrium", "newmark_nonlinear", "DENSE_LIMIT"]

DENSE_LIMIT = 200
_CHUNK = 4096


@dataclass
class NonlinearSystem:
    """Nonlinear elements and the operators that give their deflections and velocities.

    Attributes
    ----------
    elements : NonlinearElements
    D_f : (ns, nf) sparse
        Spring deflections ``delta = D_f u_f + D_p u_p``.
    D_p : (ns, np) sparse or None
    Dd_f : (nd, nf) sparse or None
        Damper relative velocities ``Dd_f v_f + Dd_p v_p`` (None when there are no dampers).
    Dd_p : (nd, np) sparse or None
    """

    elements: NonlinearElements
    D_f: object
    D_p: object = None
    Dd_f: object = None
    Dd_p: object = None

    def checked(self, nf: int, npres: int) -> "NonlinearSystem":
        """Copy with CSR operators of checked shapes (empty (0, n) operators where absent)."""
        ns, nd = self.elements.n_springs, self.elements.n_dampers
        D_f = _op(self.D_f, (ns, nf), "D_f")
        D_p = _op(self.D_p, (ns, npres), "D_p") if self.D_p is not None else None
        Dd_f = _op(self.Dd_f, (nd, nf), "Dd_f") if self.Dd_f is not None else sp.csr_matrix((nd, nf))
        Dd_p = _op(self.Dd_p, (nd, npres), "Dd_p") if self.Dd_p is not None else None
        return NonlinearSystem(self.elements, D_f, D_p, Dd_f, Dd_p)


def _op(A, shape, name):
    if A is None:
        return sp.csr_matrix(shape)
    A = sp.csr_matrix(A, dtype=float)
    if A.shape != shape:
        raise InputError(f"{name} has shape {A.shape}, expected {shape}")
    return A


# ------------------------------------------------------------- compiled kernels


@njit(cache=True)
def _spring_eval(kinds, offs, params, delta, F, k):
    """Evaluate all spring laws; returns -1, or the index of a spring out of range."""
    for i in range(delta.shape[0]):
        z = delta[i]
        o = offs[i]
        kind = kinds[i]
        if kind == 0:  # table, Hermite form
            n = int(params[o])
            xo = o + 3
            yo = xo + n
            dro = yo + n
            dlo = dro + n - 1
            if z < params[xo]:
                F[i] = params[yo] + params[o + 1] * (z - params[xo])
                k[i] = params[o + 1]
            elif z > params[xo + n - 1]:
                F[i] = params[yo + n - 1] + params[o + 2] * (z - params[xo + n - 1])
                k[i] = params[o + 2]
            else:
                lo = 0
                hi = n - 1
                while hi - lo > 1:
                    mid = (lo + hi) // 2
                    if params[xo + mid] <= z:
                        lo = mid
                    else:
                        hi = mid
                x0 = params[xo + lo]
                h = params[xo + lo + 1] - x0
                t = (z - x0) / h
                t2 = t * t
                t3 = t2 * t
                y0 = params[yo + lo]
                y1 = params[yo + lo + 1]
                dr = params[dro + lo]
                dl = params[dlo + lo]
                F[i] = (2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * h * dr + (3 * t2 - 2 * t3) * y1 \
                    + (t3 - t2) * h * dl
                k[i] = (6 * t2 - 6 * t) * (y0 - y1) / h + (3 * t2 - 4 * t + 1) * dr + (3 * t2 - 2 * t) * dl
        elif kind == 1:  # polynomial, Horner
            nc = int(params[o])
            f = params[o + nc]
            g = 0.0
            for j in range(nc - 2, -1, -1):
                g = g * z + f
                f = f * z + params[o + 1 + j]
            F[i] = f
            k[i] = g
        else:  # hydrogas
            p0 = params[o]
            A = params[o + 1]
            V0 = params[o + 2]
            ne = params[o + 3]
            gas = V0 - A * z
            if not gas > 0.0:
                return i
            f = p0 * A * (V0 / gas) ** ne
            F[i] = f
            k[i] = ne * A * f / gas
    return -1


@njit(cache=True)
def _damper_eval(kinds, params_c, vel, F, c):
    for i in range(vel.shape[0]):
        cc = params_c[i]
        if kinds[i] == 0:
            F[i] = cc * vel[i]
            c[i] = cc
        else:
            av = abs(vel[i])
            F[i] = cc * av * vel[i]
            c[i] = 2.0 * cc * av


@njit(cache=True)
def _lu_factor(A, LU, piv):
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
def _lu_solve(LU, piv, b, x):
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
def _norm(x):
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i] * x[i]
    return math.sqrt(s)


@njit(cache=True)
def _dense_steps(K, M, C, Df, Dd, ext, dp, dvp, u, v, a, coef, skind, soff, spar, dkind, dc,
                 tol_f, tol_d, max_iter, mode, refactor_after, s0, oe, fe, Uo, Vo, Ao, Uf,
                 iters, hist, refs, LU, piv, flags, info):
    """Advance ``ext.shape[0]`` steps from global step ``s0`` (state u, v, a updated in place).

    flags[0]: a factorised tangent is in LU; flags[1]: refactorise at the next step start.
    info: [status, step, iteration, spring, best_iters]; status 0 ok, 1 no convergence,
    2 spring out of range, 3 singular tangent. refs: [ref_f, ref_u].
    """
    nf = K.shape[0]
    ns = Df.shape[0]
    nd = Dd.shape[0]
    c0, c1, c2, c3, c6, c7 = coef[0], coef[1], coef[2], coef[3], coef[6], coef[7]
    Du = np.zeros(nf)
    du = np.zeros(nf)
    un = np.zeros(nf)
    an = np.zeros(nf)
    vn = np.zeros(nf)
    r = np.zeros(nf)
    fint = np.zeros(nf)
    fin = np.zeros(nf)
    delta = np.zeros(ns)
    Fs = np.zeros(ns)
    ks = np.zeros(ns)
    vel = np.zeros(nd)
    Fd = np.zeros(nd)
    cd = np.zeros(nd)
    T = np.zeros((nf, nf))
    base = K + c0 * M + c1 * C
    hk = np.zeros(max_iter + 1)
    for j in range(ext.shape[0]):
        step = s0 + 1 + j
        Du[:] = 0.0
        full = mode == 0
        if mode == 1 and flags[1] == 1:
            flags[0] = 0
            flags[1] = 0
        converged = False
        it = 0
        while True:
            # state of the iterate; the last correction is halved while the iterate leaves a
            # law's range or (after a correction) the residual grows
            tries = 0
            rn = 0.0
            scale = 0.0
            while True:
                for q in range(nf):
                    an[q] = c0 * Du[q] - c2 * v[q] - c3 * a[q]
                    vn[q] = v[q] + c6 * a[q] + c7 * an[q]
                    un[q] = u[q] + Du[q]
                for s in range(ns):
                    acc = dp[j, s]
                    for q in range(nf):
                        acc += Df[s, q] * un[q]
                    delta[s] = acc
                bad = _spring_eval(skind, soff, spar, delta, Fs, ks)
                if bad >= 0:
                    if it == 0 or tries >= 30:
                        info[0] = 2
                        info[1] = step
                        info[2] = it
                        info[3] = bad
                        u[:] = un
                        return
                    for q in range(nf):
                        du[q] *= 0.5
                        Du[q] -= du[q]
                    tries += 1
                    continue
                for s in range(nd):
                    acc = dvp[j, s]
                    for q in range(nf):
                        acc += Dd[s, q] * vn[q]
                    vel[s] = acc
                _damper_eval(dkind, dc, vel, Fd, cd)
                for q in range(nf):
                    acc = 0.0
                    acm = 0.0
                    for m in range(nf):
                        acc += K[q, m] * un[m] + C[q, m] * vn[m]
                        acm += M[q, m] * an[m]
                    fint[q] = acc
                    fin[q] = acm
                for s in range(ns):
                    f = Fs[s]
                    for q in range(nf):
                        fint[q] += Df[s, q] * f
                for s in range(nd):
                    f = Fd[s]
                    for q in range(nf):
                        fint[q] += Dd[s, q] * f
                for q in range(nf):
                    r[q] = ext[j, q] - fint[q] - fin[q]
                rn = _norm(r)
                scale = max(max(_norm(ext[j]), _norm(fin)), max(_norm(fint), refs[0]))
                if it > 0 and rn > hk[it - 1] and rn > tol_f * scale and tries < 8:
                    for q in range(nf):
                        du[q] *= 0.5
                        Du[q] -= du[q]
                    tries += 1
                    full = True
                    continue
                break
            hk[it] = rn
            if it > 0 and rn <= tol_f * scale and _norm(du) <= tol_d * max(_norm(un), refs[1]):
                converged = True
                break
            if it >= max_iter:
                break
            if mode == 1 and it >= refactor_after:
                full = True
            if full or flags[0] == 0:
                for q in range(nf):
                    for m in range(nf):
                        T[q, m] = base[q, m]
                for s in range(ns):
                    kk = ks[s]
                    if kk != 0.0:
                        for q in range(nf):
                            dq = Df[s, q]
                            if dq != 0.0:
                                for m in range(nf):
                                    T[q, m] += kk * dq * Df[s, m]
                for s in range(nd):
                    cc = c1 * cd[s]
                    if cc != 0.0:
                        for q in range(nf):
                            dq = Dd[s, q]
                            if dq != 0.0:
                                for m in range(nf):
                                    T[q, m] += cc * dq * Dd[s, m]
                if not _lu_factor(T, LU, piv):
                    info[0] = 3
                    info[1] = step
                    info[2] = it
                    u[:] = un
                    return
                flags[0] = 1
            _lu_solve(LU, piv, r, du)
            for q in range(nf):
                Du[q] += du[q]
            it += 1
        if not converged:
            info[0] = 1
            info[1] = step
            info[2] = it
            u[:] = un
            return
        iters[step] = it
        if it > info[4]:
            info[4] = it
            hist[:] = np.nan
            hist[: it + 1] = hk[: it + 1]
            info[5] = step
        if mode == 1 and it > refactor_after:
            flags[1] = 1
        u[:] = un
        v[:] = vn
        a[:] = an
        refs[0] = max(refs[0], max(_norm(ext[j]), max(_norm(fin), _norm(fint))))
        refs[1] = max(refs[1], _norm(u))
        if step % oe == 0:
            k = step // oe
            Uo[k] = u
            Vo[k] = v
            Ao[k] = a
        if fe > 0 and step % fe == 0:
            Uf[step // fe] = u


# ------------------------------------------------------------------ static solve


def _dense_or_sparse(nf: int, solver: str) -> bool:
    return solver == "dense" or (solver == "auto" and nf <= DENSE_LIMIT)


class _Tangent:
    """Factorise and solve with a dense LU (small systems) or hullvib.linalg (sparse)."""

    def __init__(self, dense: bool, solver: str):
        self.dense = dense
        self.solver = "auto" if solver == "dense" else solver
        self.lu = None

    def factor(self, A):
        if self.dense:
            import scipy.linalg as sla

            import warnings

            Ad = A.toarray() if sp.issparse(A) else np.asarray(A)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", sla.LinAlgWarning)
                lu, piv = sla.lu_factor(Ad, check_finite=False)
            d = np.abs(np.diag(lu))
            if not np.all(np.isfinite(lu)) or d.min() <= 1e-14 * max(d.max(), 1e-300):
                raise ModelError("tangent stiffness is singular")
            self.lu = ("dense", lu, piv)
        else:
            from hullvib.linalg import factorize

            try:
                self.lu = ("sparse", factorize(sp.csr_matrix(A), solver=self.solver, check_singular=False), None)
            except RuntimeError as exc:
                raise ModelError(f"tangent stiffness is singular ({exc})") from None

    def solve(self, b):
        if self.lu[0] == "dense":
            import scipy.linalg as sla

            return sla.lu_solve(self.lu[1:], b, check_finite=False)
        return self.lu[1].solve(b)


def _worst_spring(system: NonlinearSystem, r: np.ndarray, delta: np.ndarray, F: np.ndarray) -> str:
    """Label of the spring with the largest residual on its DOFs (ties: largest |deflection|)."""
    els = system.elements
    if els.n_springs == 0:
        return "(no nonlinear springs)"
    score = abs(system.D_f) @ np.abs(r)
    j = int(np.lexsort((np.abs(delta), score))[-1])
    return f"{els.names_springs[j]} (deflection {delta[j]:.6g} m, force {F[j]:.6g} N)"


def static_equilibrium(K, system: NonlinearSystem, f, *, u_p=None, K_fp=None, tol: float = 1e-10,
                       max_iter: int = 50, solver: str = "auto") -> np.ndarray:
    """Static equilibrium ``K u + K_fp u_p + D_f^T F(D_f u + D_p u_p) = f`` by Newton-Raphson.

    Newton from ``u = 0`` with a backtracking line search on ``||r||`` (halving, at most 12
    times); where the tangent is singular (springs starting at zero rate) the spring rates
    are floored at 0.1 x their law's typical rate (largest table secant, linear coefficient,
    hydro-gas rate at the charge state) for that iteration; if
    the full load does not converge, load stepping: the load is applied in increments
    (4, 16, 64 of them) each solved by the same Newton iteration. Converged when
    ``||r|| <= tol * max(||f - K_fp u_p||, ||K u||, ||D^T F||)`` and the last correction
    ``||du|| <= tol * max(||u||, tiny)``.

    Parameters
    ----------
    K : (nf, nf) sparse linear stiffness of the free DOFs
    system : NonlinearSystem (its dampers are ignored)
    f : (nf,) load
    u_p : (np,) prescribed displacements or None (= at rest); K_fp : (nf, np) or None
    tol, max_iter, solver : see above (``solver`` as for :func:`newmark_nonlinear`)

    Returns
    -------
    u : (nf,)

    Raises
    ------
    ModelError
        No convergence (or a singular tangent): names the worst spring.
    """
    K = sp.csr_matrix(K, dtype=float)
    nf = K.shape[0]
    f = np.asarray(f, dtype=float).ravel()
    if u_p is not None:
        npres = np.size(u_p)
    else:  # prescribed DOFs at rest
        npres = system.D_p.shape[1] if system.D_p is not None else 0
    sysc = system.checked(nf, npres)
    els = sysc.elements
    rhs = f.copy()
    dp = np.zeros(els.n_springs)
    if u_p is not None:
        u_p = np.asarray(u_p, dtype=float).ravel()
        if K_fp is not None:
            rhs -= sp.csr_matrix(K_fp) @ u_p
        if sysc.D_p is not None:
            dp = sysc.D_p @ u_p
    tang = _Tangent(_dense_or_sparse(nf, solver), solver)
    Df = sysc.D_f

    def state(u, lam):
        delta = Df @ u + dp
        F, k = els.spring_forces(delta)
        fi = K @ u + Df.T @ F
        return lam * rhs - fi, fi, delta, F, k

    k_floor = 0.1 * els.typical_stiffness()

    def newton(u, lam):
        r, fi, delta, F, k = state(u, lam)
        for _ in range(max_iter):
            try:
                tang.factor(K + Df.T @ sp.diags(k) @ Df)
            except ModelError:
                # singular tangent (e.g. springs starting where dF/ddelta = 0): a stiffness
                # floor on the springs gives a descent direction; the true tangent takes
                # over once the springs are loaded
                tang.factor(K + Df.T @ sp.diags(np.maximum(k, k_floor)) @ Df)
            du = tang.solve(r)
            rn0 = np.linalg.norm(r)
            alpha = 1.0
            for _ls in range(13):
                try:
                    trial = state(u + alpha * du, lam)
                except SpringOutOfRange:
                    alpha *= 0.5
                    continue
                if np.linalg.norm(trial[0]) <= (1.0 - 1e-4 * alpha) * rn0 or rn0 == 0.0:
                    break
                alpha *= 0.5
            else:
                return u, False, (r, delta, F)
            u = u + alpha * du
            r, fi, delta, F, k = trial
            scale = max(np.linalg.norm(lam * rhs), np.linalg.norm(K @ u), np.linalg.norm(Df.T @ F), 1e-300)
            if np.linalg.norm(r) <= tol * scale and alpha * np.linalg.norm(du) <= tol * max(np.linalg.norm(u), 1e-300):
                return u, True, (r, delta, F)
            if np.linalg.norm(r) == 0.0:
                return u, True, (r, delta, F)
        return u, False, (r, delta, F)

    u0 = np.zeros(nf)
    try:
        u, ok, last = newton(u0, 1.0)
        for nsub in (4, 16, 64):
            if ok:
                break
            u = u0.copy()
            for i in range(1, nsub + 1):
                u, ok, last = newton(u, i / nsub)
                if not ok:
                    break
    except ModelError as exc:
        if isinstance(exc, SpringOutOfRange):
            raise ModelError(f"static equilibrium: {exc}") from None
        raise ModelError(f"static equilibrium: {exc.message} (springs may carry no load at the start point)") from None
    if not ok:
        r, delta, F = last
        raise ModelError(f"static equilibrium did not converge in {max_iter} Newton iterations with load stepping "
                         f"(residual {np.linalg.norm(r):.3g} N); worst spring: {_worst_spring(sysc, r, delta, F)}")
    return u


# ---------------------------------------------------------------- time stepping


def newmark_nonlinear(K, M, C, options: NewmarkOptions, system: NonlinearSystem, *, force=None, prescribed=None,
                      K_fp=None, C_fp=None, M_fp=None, output_matrix=None, output_matrix_p=None, u0=None, v0=None,
                      tol_force: float = 1e-8, tol_disp: float = 1e-10, max_iter: int = 30, newton: str = "full",
                      solver: str = "auto", progress=None, refactor_after: int = 4) -> TransientResult:
    """Newmark-beta with Newton-Raphson on nonlinear springs/dampers (see the module docstring).

    Parameters
    ----------
    K, M, C, options, force, prescribed, K_fp, C_fp, M_fp, output_matrix, output_matrix_p, u0, v0, progress
        As for :func:`hullvib.analyses.newmark.newmark_direct` (``K``, ``C`` the linear parts).
    system : NonlinearSystem
    tol_force, tol_disp : float
        Convergence tolerances (module docstring).
    max_iter : int
        Newton corrections allowed per step.
    newton : {"full", "modified"}
    solver : str
        "auto" (dense compiled kernel for ``nf <= 200``, else sparse), "dense", or a
        :func:`hullvib.linalg.factorize` backend name (sparse Python loop).
    refactor_after : int
        Modified Newton: iterations after which the tangent is refreshed (see above).

    Returns
    -------
    TransientResult
        ``info`` adds ``iterations_mean``, ``iterations_max``, ``iterations`` (nsteps + 1,)
        per step, ``residual_history`` (``||r_k||`` of the step with the most iterations)
        and ``residual_history_step``.

    Raises
    ------
    ModelError
        A step that does not converge, a spring out of range or a singular tangent: the
        message names the step, its time and the worst spring.
    """
    check_stability(options, None)
    if newton not in ("full", "modified"):
        raise InputError(f"newton must be 'full' or 'modified', got {newton!r}", key="analysis.newton")
    if not (max_iter >= 1):
        raise InputError(f"max_iter must be >= 1, got {max_iter!r}", key="analysis.max_iterations")
    K = _as_sparse(K, None, "K")
    nf = K.shape[0]
    M = _as_sparse(M, (nf, nf), "M")
    C = _as_sparse(C, (nf, nf), "C")
    C = sp.csr_matrix((nf, nf)) if C is None else C
    npres = _n_prescribed(K_fp, C_fp, M_fp, output_matrix_p)
    if npres == 0:
        for A in (system.D_p, system.Dd_p):
            if A is not None:
                npres = A.shape[1]
    K_fp = _as_sparse(K_fp, (nf, npres), "K_fp")
    C_fp = _as_sparse(C_fp, (nf, npres), "C_fp")
    M_fp = _as_sparse(M_fp, (nf, npres), "M_fp")
    _check_mass_rows(M)
    sysc = system.checked(nf, npres)
    els = sysc.elements
    ns, nd = els.n_springs, els.n_dampers

    nsteps = options.nsteps
    dt, beta, gamma = float(options.dt), float(options.beta), float(options.gamma)
    times = dt * np.arange(nsteps + 1)
    loads = _ForceHistory(force, nf)
    hist = _prescribed_history(prescribed, times, npres)
    blocks = [(B, j) for j, B in enumerate((K_fp, C_fp, M_fp)) if B is not None and B.nnz]
    W = sp.hstack([B for B, _ in blocks], format="csr") if (hist is not None and blocks) else None

    def ext_rows(s0: int, s1: int) -> np.ndarray:
        """(s1 - s0, nf) external load minus coupling at steps s0..s1-1."""
        out = np.zeros((s1 - s0, nf))
        if loads.kind == "constant":
            out += loads.const
        elif loads.kind != "none":
            for i in range(s0, s1):
                out[i - s0] = loads.at(times[i])
        if W is not None:
            P = np.hstack([hist[j][s0:s1] for _, j in blocks])
            out -= (W @ P.T).T
        return out

    def p_rows(D, which, s0, s1, n):
        if D is None or hist is None:
            return np.zeros((s1 - s0, n))
        return np.asarray((D @ hist[which][s0:s1].T).T)

    B, Bp, nrec = _output_operators(output_matrix, output_matrix_p, nf, npres)
    u = np.zeros(nf) if u0 is None else np.array(u0, dtype=float).ravel()
    v = np.zeros(nf) if v0 is None else np.array(v0, dtype=float).ravel()
    if u.shape != (nf,) or v.shape != (nf,):
        raise InputError(f"u0/v0 must have shape ({nf},)", key="initial_conditions")

    # consistent initial acceleration
    Df, Ddf = sysc.D_f, sysc.Dd_f
    dp0 = p_rows(sysc.D_p, 0, 0, 1, ns)[0]
    dvp0 = p_rows(sysc.Dd_p, 1, 0, 1, nd)[0]
    try:
        F0, _ = els.spring_forces(Df @ u + dp0)
    except SpringOutOfRange as exc:
        raise ModelError(f"initial state: {exc}") from None
    Fd0, _ = els.damper_forces(Ddf @ v + dvp0)
    ext0 = ext_rows(0, 1)[0]
    rhs0 = ext0 - K @ u - C @ v - Df.T @ F0 - Ddf.T @ Fd0
    from .newmark import _solve_mass

    a = _solve_mass(M, rhs0, "auto" if solver == "dense" else solver) if np.any(rhs0) else np.zeros(nf)

    coef = np.array(newmark_coefficients(dt, beta, gamma))
    oe, fe = int(options.output_every), int(options.field_every)
    nout = nsteps // oe + 1
    iters = np.zeros(nsteps + 1, dtype=np.int64)
    hist_best = np.full(max_iter + 1, np.nan)
    refs = np.array([max(np.linalg.norm(ext0), np.linalg.norm(M @ a), np.linalg.norm(rhs0 - ext0)),
                     np.linalg.norm(u)])
    dense = _dense_or_sparse(nf, solver)
    pevery = _progress_every(nsteps)
    t_loop = _time.perf_counter()
    info_fail = None
    if dense:
        Kd, Md, Cd = K.toarray(), M.toarray(), C.toarray()
        Dfd, Ddd = Df.toarray(), Ddf.toarray()
        (skind, soff, spar), (dkind, doff, dpar) = els.packed()
        dc = dpar[doff] if nd else np.zeros(0)
        dkind = dkind if nd else np.zeros(0, np.int64)
        if ns == 0:
            skind, soff, spar = np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(1)
        Uo = np.zeros((nout, nf))
        Vo = np.zeros((nout, nf))
        Ao = np.zeros((nout, nf))
        Uf = np.zeros((nsteps // fe + 1 if fe else 1, nf))
        Uo[0], Vo[0], Ao[0] = u, v, a
        if fe:
            Uf[0] = u
        LU = np.zeros((nf, nf))
        piv = np.zeros(nf, dtype=np.int64)
        flags = np.zeros(2, dtype=np.int64)
        info = np.zeros(6, dtype=np.int64)
        mode = 0 if newton == "full" else 1
        s0 = 0
        next_progress = pevery
        while s0 < nsteps:
            s1 = min(nsteps, s0 + _CHUNK)
            _dense_steps(Kd, Md, Cd, Dfd, Ddd, ext_rows(s0 + 1, s1 + 1), p_rows(sysc.D_p, 0, s0 + 1, s1 + 1, ns),
                         p_rows(sysc.Dd_p, 1, s0 + 1, s1 + 1, nd), u, v, a, coef, skind, soff, spar, dkind, dc,
                         float(tol_force), float(tol_disp), int(max_iter), mode, int(refactor_after), s0, oe, fe,
                         Uo, Vo, Ao, Uf, iters, hist_best, refs, LU, piv, flags, info)
            if info[0] != 0:
                info_fail = (int(info[0]), int(info[1]), int(info[2]), int(info[3]))
                break
            s0 = s1
            if progress is not None and (s0 >= next_progress or s0 == nsteps):
                progress(s0, nsteps)
                next_progress = (s0 // pevery + 1) * pevery
        best_step = int(info[5])
        if B is not None:
            Yu, Yv, Ya = (B @ Uo.T).T, (B @ Vo.T).T, (B @ Ao.T).T
        else:
            Yu, Yv, Ya = np.zeros((nout, nrec)), np.zeros((nout, nrec)), np.zeros((nout, nrec))
        fields = [(times[k * fe], Uf[k].copy()) for k in range(nsteps // fe + 1)] if fe else []
        solver_name = "dense-lu (compiled)"
    else:
        Yu, Yv, Ya, fields, info_fail, best_step = _sparse_loop(
            K, M, C, sysc, times, ext_rows, p_rows, u, v, a, coef, tol_force, tol_disp, max_iter, newton,
            refactor_after, oe, fe, nout, nrec, B, iters, hist_best, refs, solver, progress, pevery)
        solver_name = solver
    loop_seconds = _time.perf_counter() - t_loop
    if info_fail is not None:
        _raise_step_failure(info_fail, u, times, sysc, K, C, ext_rows, p_rows, max_iter)

    rec_steps = np.arange(nout) * oe
    if Bp is not None and hist is not None:
        Yu = Yu + (Bp @ hist[0][rec_steps].T).T
        Yv = Yv + (Bp @ hist[1][rec_steps].T).T
        Ya = Ya + (Bp @ hist[2][rec_steps].T).T
    it = iters[1:]
    info_d = dict(
        method="newmark_nonlinear", newton=newton, nsteps=nsteps, dt=dt, beta=beta, gamma=gamma, nfree=nf,
        nprescribed=npres, nrec=nrec, n_springs=ns, n_dampers=nd, loop_seconds=loop_seconds, solver=solver_name,
        force_kind=loads.kind, tol_force=tol_force, tol_disp=tol_disp,
        iterations_mean=float(it.mean()) if it.size else 0.0, iterations_max=int(it.max()) if it.size else 0,
        iterations=iters, residual_history=[float(x) for x in hist_best if np.isfinite(x)],
        residual_history_step=best_step,
    )
    return TransientResult(time=times[rec_steps], outputs={"u": Yu, "v": Yv, "a": Ya}, fields=fields,
                           steps_per_second=nsteps / loop_seconds if loop_seconds > 0 else math.inf, info=info_d)


class _TangentPattern:
    """``T(k, c) = base + D^T diag(k) D + c1 Dd^T diag(c) Dd`` on one fixed CSR pattern.

    The data array is ``base_data + P k + c1 Pd c`` with sparse maps P, Pd built once, so
    no sparse-sparse product is formed per iteration.
    """

    def __init__(self, base, D, Dd, c1):
        pat = (abs(base) + abs(D.T) @ abs(D) + abs(Dd.T) @ abs(Dd)).tocsr()
        pat.sum_duplicates()
        pat.sort_indices()
        self.pattern = pat
        nf = base.shape[0]
        rows = np.repeat(np.arange(nf), np.diff(pat.indptr))
        flat = rows.astype(np.int64) * nf + pat.indices
        order = np.argsort(flat)
        self._flat_sorted = flat[order]
        self._order = order
        self.base_data = self._scatter_matrix(base.tocoo())
        self.P = self._outer_map(D)
        self.Pd = self._outer_map(Dd) * c1

    def _index(self, r, c):
        nf = self.pattern.shape[0]
        pos = np.searchsorted(self._flat_sorted, r.astype(np.int64) * nf + c)
        return self._order[pos]

    def _scatter_matrix(self, A):
        out = np.zeros(self.pattern.nnz)
        np.add.at(out, self._index(A.row, A.col), A.data)
        return out

    def _outer_map(self, D):
        D = D.tocsr()
        rows_i, cols_i, vals, elem = [], [], [], []
        for s in range(D.shape[0]):
            j = D.indices[D.indptr[s]:D.indptr[s + 1]]
            d = D.data[D.indptr[s]:D.indptr[s + 1]]
            rows_i.append(np.repeat(j, j.size))
            cols_i.append(np.tile(j, j.size))
            vals.append(np.outer(d, d).ravel())
            elem.append(np.full(j.size * j.size, s))
        if not rows_i:
            return sp.csr_matrix((self.pattern.nnz, D.shape[0]))
        idx = self._index(np.concatenate(rows_i), np.concatenate(cols_i))
        return sp.csr_matrix((np.concatenate(vals), (idx, np.concatenate(elem))), shape=(self.pattern.nnz, D.shape[0]))

    def matrix(self, k, c):
        data = self.base_data + self.P @ k
        if c.size:
            data += self.Pd @ c
        return sp.csr_matrix((data, self.pattern.indices, self.pattern.indptr), shape=self.pattern.shape)


def _sparse_loop(K, M, C, sysc, times, ext_rows, p_rows, u, v, a, coef, tol_force, tol_disp, max_iter, newton,
                 refactor_after, oe, fe, nout, nrec, B, iters, hist_best, refs, solver, progress, pevery):
    """Python/sparse version of :func:`_dense_steps` (same iteration and criteria)."""
    els = sysc.elements
    ns, nd = els.n_springs, els.n_dampers
    nf = K.shape[0]
    nsteps = times.size - 1
    c0, c1, c2, c3, _, _, c6, c7 = coef
    Df, Ddf = sysc.D_f, sysc.Dd_f
    DfT, DdT = Df.T.tocsr(), Ddf.T.tocsr()
    pattern = _TangentPattern((K + c0 * M + c1 * C).tocsr(), Df, Ddf, c1)
    tang = _Tangent(False, solver)
    have = False
    refresh = False
    Yu = np.zeros((nout, nrec))
    Yv = np.zeros((nout, nrec))
    Ya = np.zeros((nout, nrec))
    fields = []

    def record(step):
        if step % oe == 0 and B is not None:
            k = step // oe
            Yu[k], Yv[k], Ya[k] = B @ u, B @ v, B @ a
        if fe and step % fe == 0:
            fields.append((times[step], u.copy()))

    record(0)
    best, best_step = 0, 0
    chunk_end = 0
    for step in range(1, nsteps + 1):
        if step >= chunk_end:
            chunk_start, chunk_end = step, min(nsteps + 1, step + _CHUNK)
            EXT = ext_rows(chunk_start, chunk_end)
            DP = p_rows(sysc.D_p, 0, chunk_start, chunk_end, ns)
            DVP = p_rows(sysc.Dd_p, 1, chunk_start, chunk_end, nd)
        ext, dp, dvp = EXT[step - chunk_start], DP[step - chunk_start], DVP[step - chunk_start]
        Du = np.zeros(nf)
        du = np.zeros(nf)
        full = newton == "full"
        if newton == "modified" and refresh:
            have, refresh = False, False
        hk = []
        it = 0
        converged = False
        while True:
            tries = 0
            while True:
                an = c0 * Du - c2 * v - c3 * a
                vn = v + c6 * a + c7 * an
                un = u + Du
                try:
                    Fs, ks = els.spring_forces(Df @ un + dp)
                except SpringOutOfRange as exc:
                    if it == 0 or tries >= 30:
                        u[:] = un
                        return Yu, Yv, Ya, fields, (2, step, it, exc.spring), best_step
                    du *= 0.5
                    Du -= du
                    tries += 1
                    continue
                Fd, cd = els.damper_forces(Ddf @ vn + dvp)
                fint = K @ un + C @ vn + DfT @ Fs + DdT @ Fd
                fin = M @ an
                r = ext - fint - fin
                rn = np.linalg.norm(r)
                scale = max(np.linalg.norm(ext), np.linalg.norm(fin), np.linalg.norm(fint), refs[0])
                if it > 0 and rn > hk[-1] and rn > tol_force * scale and tries < 8:
                    du *= 0.5
                    Du -= du
                    tries += 1
                    full = True
                    continue
                break
            hk.append(rn)
            if it > 0 and rn <= tol_force * scale and np.linalg.norm(du) <= tol_disp * max(np.linalg.norm(un), refs[1]):
                converged = True
                break
            if it >= max_iter:
                break
            if newton == "modified" and it >= refactor_after:
                full = True
            if full or not have:
                try:
                    tang.factor(pattern.matrix(ks, cd))
                except ModelError:
                    u[:] = un
                    return Yu, Yv, Ya, fields, (3, step, it, -1), best_step
                have = True
            du = tang.solve(r)
            Du += du
            it += 1
        if not converged:
            u[:] = un
            return Yu, Yv, Ya, fields, (1, step, it, -1), best_step
        iters[step] = it
        if it > best:
            best, best_step = it, step
            hist_best[:] = np.nan
            hist_best[: it + 1] = hk
        if newton == "modified" and it > refactor_after:
            refresh = True
        u[:], v[:], a[:] = un, vn, an
        refs[0] = max(refs[0], np.linalg.norm(ext), np.linalg.norm(fin), np.linalg.norm(fint))
        refs[1] = max(refs[1], np.linalg.norm(u))
        record(step)
        if progress is not None and (step % pevery == 0 or step == nsteps):
            progress(step, nsteps)
    return Yu, Yv, Ya, fields, None, best_step


def _raise_step_failure(fail, u_fail, times, sysc, K, C, ext_rows, p_rows, max_iter):
    status, step, it, spring = fail
    els = sysc.elements
    t = times[step]
    if status == 2:
        name = els.names_springs[spring] if 0 <= spring < els.n_springs else "?"
        raise ModelError(f"nonlinear Newmark step {step} (t = {t:.6g} s): spring {name} left the range of its law "
                         f"(e.g. hydro-gas compression beyond V0/A) and halving the correction did not help")
    ns = els.n_springs
    dp = p_rows(sysc.D_p, 0, step, step + 1, ns)[0]
    delta = sysc.D_f @ u_fail + dp
    try:
        F, _ = els.spring_forces(delta)
    except SpringOutOfRange:
        F = np.full(ns, np.nan)
    r = ext_rows(step, step + 1)[0] - K @ u_fail - sysc.D_f.T @ np.nan_to_num(F)
    worst = _worst_spring(sysc, r, delta, F)
    if status == 3:
        raise ModelError(f"nonlinear Newmark step {step} (t = {t:.6g} s): the tangent K + D^T k_t D + c0 M + c1 C "
                         f"is singular at iteration {it}; worst spring: {worst}")
    raise ModelError(f"nonlinear Newmark step {step} (t = {t:.6g} s) did not converge in {max_iter} Newton "
                     f"iterations; spring with the largest residual/deflection: {worst}. Reduce dt or check the "
                     "force-deflection law")
