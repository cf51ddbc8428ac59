"""Condensed Newton step solver: the linear structure factorised once, Newton-Raphson on the
few deflections the nonlinear springs and dampers act on.

The equation of a step at ``t_{n+1}`` (Newmark, total form; Bathe, *Finite Element
Procedures*, 1996, Table 9.3, constants ``c0 .. c7`` of
:func:`hullvib.analyses.newmark_core.newmark_coefficients`)::

    A u_{n+1} = b_{n+1} - E^T g(E u_{n+1})
    A = K + c0 M + c1 C,   b = f - coupling + M (c0 u + c2 v + c3 a) + C (c1 u + c4 v + c5 a)

with ``E = [D_f; Dd_f]`` (m, n) the stacked spring-deflection and damper-velocity operators and
``g = [F(delta); F_d(vel)]`` the element forces. ``A`` is linear and is factorised ONCE; with
``G = A^{-1} E^T`` (n, m) and ``S = E G`` (m, m) (the flexibility of the linear structure seen
by the nonlinear elements: a Schur complement, equivalently the Sherman-Morrison-Woodbury
update of ``A`` by ``E^T diag(g') E``), each step is

1. ``u_lin = A^{-1} b`` (one pair of triangular solves), ``y_lin = E u_lin``;
2. Newton on the m unknowns ``y = E u_{n+1}``::

       R(y) = y - y_lin + S g(y) = 0,    J = I + S diag(g'),
       delta = y_s + D_p u_p,   vel = c1 y_d + Dd_f (-c1 u - c4 v - c5 a) + Dd_p v_p,
       g'_s = dF/ddelta,   g'_d = c1 dF_d/dvel;

3. ``u_{n+1} = u_lin - G g(y)``, then the Newmark corrector.

This is exact (not an approximation of the tangent): the converged step satisfies the full
equation of motion, so this path gives the answer of full Newton on all DOFs at the cost of
the linear direct path plus an (m, m) problem. Newton on ``R`` is semi-smooth at the kink of
a compression-only contact; a backtracking line search on ``||R||`` keeps it monotone.

Convergence (the tolerance of every nonlinear path, see
:mod:`hullvib.analyses.nonlinear_newmark`): after at least one correction,
``||R|| <= tol_disp * max(||delta||, ||vel|| dt, ref_u)`` with ``ref_u`` the largest element
deflection so far, or ``R = 0`` exactly. ``R`` is the mismatch of the element deflections, so
a wheel resting exactly at its contact kink converges like any other.

The linear part is any object with ``solve(b)``: a sparse factorisation of the full hull
(:func:`hullvib.linalg.factorize`) or a dense factor of a reduced (Craig-Bampton) model.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from hullvib.compiled import njit

from hullvib.elements.nonlinear_spring import damper_eval, law_buffers, spring_eval
from hullvib.errors import ModelError

from .dense_lu import lu_factor, lu_solve, norm2
from .newmark_core import NewmarkState, SampleBlock, StepSolver, TransientProblem, newmark_corrector, record_sample
from .nonlinear_system import NonlinearSystem

__all__ = ["CondensedNewtonStep", "condensed_newton", "condensed_static", "DenseFactor"]

STATUS_OK, STATUS_NO_CONVERGENCE, STATUS_OUT_OF_RANGE, STATUS_SINGULAR = 0, 1, 2, 3


@njit(cache=True)
def condensed_newton(y_lin, S, dp, w0, c1, ns, skind, soff, spar, dkind, doff, dpar, tol, ref_u, max_iter,
                     y, g, gp, status, kref):
    """Solve ``y - y_lin + S g(y) = 0`` by Newton with backtracking (see the module docstring).

    ``g_s = F(dp_s + y_s) - kref_s y_s`` for the springs: ``kref`` is a rate already put into
    the factorised linear part (zero in the dynamic steps; the springs' typical rates in the
    static solve, where the structure may hang on the springs alone).

    ``y`` holds the start value and receives the solution; ``g``, ``gp`` the element forces and
    their derivatives with respect to ``y``. ``status[0]``: 0 converged, 1 not converged,
    2 spring out of range (``status[2]`` its index), 3 singular Jacobian; ``status[1]`` the
    iterations. Returns the final ``||R||``.
    """
    m = y_lin.shape[0]
    nd = m - ns
    delta, Fs, ks, vel, Fd, cd = law_buffers(ns, nd)
    R = np.empty(m)
    J = np.empty((m, m))
    LU = np.empty((m, m))
    piv = np.empty(m, dtype=np.int64)
    dy = np.zeros(m)
    y_try = np.empty(m)
    rn_old = np.inf
    status[0] = STATUS_NO_CONVERGENCE
    status[2] = -1
    it = 0
    step_len = 1.0
    while True:
        # evaluate the laws at y (halving the last correction while a law is out of range or,
        # after a correction, the residual grows)
        tries = 0
        while True:
            for s in range(ns):
                delta[s] = dp[s] + y[s]
            bad = spring_eval(skind, soff, spar, delta, Fs, ks)
            if bad >= 0:
                if it == 0 or tries >= 30:
                    status[0] = STATUS_OUT_OF_RANGE
                    status[1] = it
                    status[2] = bad
                    return np.inf
                step_len *= 0.5
                for i in range(m):
                    y[i] -= step_len * dy[i]
                tries += 1
                continue
            for d in range(nd):
                vel[d] = w0[d] + c1 * y[ns + d]
            damper_eval(dkind, doff, dpar, vel, Fd, cd)
            for s in range(ns):
                g[s] = Fs[s] - kref[s] * y[s]
                gp[s] = ks[s] - kref[s]
            for d in range(nd):
                g[ns + d] = Fd[d]
                gp[ns + d] = c1 * cd[d]
            for i in range(m):
                acc = y[i] - y_lin[i]
                for j in range(m):
                    acc += S[i, j] * g[j]
                R[i] = acc
            rn = norm2(R)
            if it > 0 and rn > rn_old and tries < 8:
                step_len *= 0.5
                for i in range(m):
                    y[i] -= step_len * dy[i]
                tries += 1
                continue
            break
        scale = max(ref_u, norm2(delta))
        if nd > 0:
            scale = max(scale, norm2(vel) / c1)
        if rn == 0.0 or (it > 0 and rn <= tol * scale):
            status[0] = STATUS_OK
            status[1] = it
            return rn
        if it >= max_iter:
            status[1] = it
            worst = 0
            for i in range(m):
                if abs(R[i]) > abs(R[worst]):
                    worst = i
            status[2] = worst
            return rn
        for i in range(m):
            for j in range(m):
                J[i, j] = S[i, j] * gp[j]
            J[i, i] += 1.0
        if not lu_factor(J, LU, piv):
            status[0] = STATUS_SINGULAR
            status[1] = it
            return rn
        lu_solve(LU, piv, R, dy)
        for i in range(m):
            dy[i] = -dy[i]
            y_try[i] = y[i] + dy[i]
        y[:] = y_try
        step_len = 1.0
        rn_old = rn
        it += 1


@njit(cache=True)
def dense_condensed_steps(Ainv, M, C, has_C, E, Dd, G, S, loads, DP, DVP, u, v, a, coef, ns, skind, soff, spar,
                          dkind, doff, dpar, tol, ref, max_iter, y, g, gp, status, kref, s0, iters, every, first_el,
                          EDel, EF, EV, EFd, Qu, Qv, Qa, field_every, UF):
    """A block of condensed steps of a small dense (reduced) model in one compiled loop.

    The same step as :meth:`CondensedNewtonStep.advance` (module docstring) with the linear
    part given by its inverse ``Ainv``; at the steps that are multiples of ``every`` the element
    samples go to rows ``step // every - first_el`` of ``EDel, EF, EV, EFd`` and the states to the
    same rows of ``Qu, Qv, Qa`` (the caller turns them into probe rows with one matrix product
    per block), every ``field_every`` steps (0 = never) ``u`` to ``UF[step // field_every]``.
    Returns -1, or the step that failed (``status`` as :func:`condensed_newton` leaves it).
    """
    n = u.shape[0]
    m = E.shape[0]
    nd = m - ns
    c0, c1, c2, c3, c4, c5 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5]
    hm = np.empty(n)
    hc = np.empty(n)
    du = np.empty(n)
    w0 = np.empty(nd)
    for j in range(loads.shape[0]):
        step = s0 + 1 + j
        for i in range(n):
            hm[i] = c0 * u[i] + c2 * v[i] + c3 * a[i]
            hc[i] = c1 * u[i] + c4 * v[i] + c5 * a[i]
        b = loads[j] + M @ hm
        if has_C:
            b = b + C @ hc
        u_lin = Ainv @ b
        y_lin = E @ u_lin
        if nd > 0:
            w = Dd @ hc
            for d in range(nd):
                w0[d] = DVP[j, d] - w[d]
        y[:] = y_lin - S @ g
        condensed_newton(y_lin, S, DP[j], w0, c1, ns, skind, soff, spar, dkind, doff, dpar, tol, ref[0], max_iter,
                         y, g, gp, status, kref)
        if status[0] != 0:
            return step
        iters[step] = status[1]
        u_new = u_lin - G @ g
        for i in range(n):
            du[i] = u_new[i] - u[i]
        newmark_corrector(u, v, a, du, coef, u, v, a)
        sq = 0.0
        for s_ in range(ns):
            dd = y[s_] + DP[j, s_]
            sq += dd * dd
        ref[0] = max(ref[0], np.sqrt(sq))
        if field_every > 0 and step % field_every == 0:
            UF[step // field_every] = u
        if step % every == 0:
            k = step // every - first_el
            for i in range(n):
                Qu[k, i] = u[i]
                Qv[k, i] = v[i]
                Qa[k, i] = a[i]
            for s_ in range(ns):
                EDel[k, s_] = y[s_] + DP[j, s_]
                EF[k, s_] = g[s_]
            for d in range(nd):
                EV[k, d] = c1 * y[ns + d] + w0[d]
                EFd[k, d] = g[ns + d]
    return -1


class DenseFactor:
    """``solve(b)`` for a small symmetric matrix by its explicit inverse (Cholesky-based when
    positive definite): one dense mat-vec per solve, the cheapest form for the few hundred
    unknowns of a reduced model solved every step."""

    def __init__(self, A):
        import scipy.linalg as sla  # noqa: PLC0415

        A = A.toarray() if sp.issparse(A) else np.asarray(A, dtype=float)
        try:
            cho = sla.cho_factor(A)
            self.inverse = sla.cho_solve(cho, np.eye(A.shape[0]))
        except np.linalg.LinAlgError:
            self.inverse = np.linalg.inv(A)

    def solve(self, b):
        return self.inverse @ b


class CondensedNewtonStep(StepSolver):
    """Newmark steps with the linear part factorised once and Newton on the nonlinear elements.

    Parameters
    ----------
    K, M, C : (n, n) sparse or dense linear matrices in the solver's coordinates
    sysc : NonlinearSystem in the same coordinates (``D_f``, ``Dd_f`` (ns|nd, n))
    problem : TransientProblem (loads given to :meth:`advance` in the same coordinates)
    coef : Newmark constants
    factor : object with ``solve(b)`` for ``A = K + c0 M + c1 C`` (made here when None)
    solver : linear backend for the sparse factorisation (:func:`hullvib.linalg.factorize`)
    tol_disp, max_iter : Newton tolerance and most corrections per step
    every : record the element deflections/forces every ``every`` steps (the probe sampling)
    """

    def __init__(self, K, M, C, sysc: NonlinearSystem, problem: TransientProblem, coef, *, factor=None,
                 solver: str = "auto", tol_disp: float = 1e-10, max_iter: int = 30, every: int = 1):
        self.n = n = K.shape[0]
        self.problem, self.sysc, self.coef = problem, sysc, np.asarray(coef, dtype=float)
        c0, c1 = self.coef[0], self.coef[1]
        dense = not sp.issparse(K)
        self.K, self.M, self.C = K, M, C
        self.has_C = C is not None and (np.any(C) if dense else C.nnz > 0)
        if factor is None:
            A = K + c0 * M + (c1 * C if self.has_C else 0.0)
            if dense:
                factor = DenseFactor(A)
            else:
                from hullvib.linalg import factorize  # noqa: PLC0415

                factor = factorize(sp.csr_matrix(A), solver=solver)
        self.factor = factor
        els = sysc.elements
        self.ns, self.nd = els.n_springs, els.n_dampers
        Df = sysc.D_f if sysc.D_f is not None else sp.csr_matrix((0, n))
        Dd = sysc.Dd_f if sysc.Dd_f is not None else sp.csr_matrix((0, n))
        self.E = sp.vstack([sp.csr_matrix(Df), sp.csr_matrix(Dd)], format="csr")
        self.Dd = sp.csr_matrix(Dd)
        m = self.E.shape[0]
        ET = self.E.T.toarray()
        self.G = np.asarray(factor.solve(ET)).reshape(n, m) if m else np.zeros((n, 0))
        self.S = np.ascontiguousarray(self.E @ self.G)
        self.springs, self.dampers = els.packed()
        self.tol, self.max_iter = float(tol_disp), int(max_iter)
        self.every = int(every)
        self.status = np.zeros(3, dtype=np.int64)
        self.ref_u = 0.0
        self.g = np.zeros(m)
        self.gp = np.zeros(m)
        self.iterations = np.zeros(problem.nsteps + 1, dtype=np.int64)
        self.samples: list = []
        self.y = np.zeros(m)
        self.kref = np.zeros(self.ns)
        self.ref = np.zeros(1)
        self.compiled = isinstance(factor, DenseFactor)
        self._probe_dense = None  # (val array it was made from, dense probe matrix)
        if self.compiled:
            self.dense = tuple(np.ascontiguousarray(X, dtype=float) for X in (
                factor.inverse, M, C if self.has_C else np.zeros((1, 1)), self.E.toarray(), self.Dd.toarray(), self.G))

    def start(self, u, v, F0, Fd0, dp0, dvp0) -> None:
        """Initial element forces (the first step's start value) and the step-0 element sample."""
        self.g[: self.ns] = F0
        self.g[self.ns:] = Fd0
        delta0 = (self.sysc.D_f @ u + dp0) if self.ns else np.zeros(0)
        vel0 = (self.Dd @ v + dvp0) if self.nd else np.zeros(0)
        self.ref_u = float(np.linalg.norm(delta0))
        self.ref[0] = self.ref_u
        self.samples = [tuple(np.atleast_2d(np.asarray(x, dtype=float)).reshape(1, -1)
                              for x in (delta0, F0, vel0, Fd0))]

    def advance(self, s0: int, loads: np.ndarray, state: NewmarkState, samples: SampleBlock) -> None:
        p, sysc = self.problem, self.sysc
        ns, nd = self.ns, self.nd
        coef = state.coef
        c0, c1, c2, c3, c4, c5 = coef[:6]
        u, v, a = state.u, state.v, state.a
        s1 = s0 + 1 + loads.shape[0]
        # C-contiguous rows, so that the compiled kernels see one memory layout (one specialisation)
        DP = np.ascontiguousarray(p.prescribed_rows(sysc.D_p, 0, s0 + 1, s1, ns))
        DVP = np.ascontiguousarray(p.prescribed_rows(sysc.Dd_p, 1, s0 + 1, s1, nd))
        M, C, E, G, S, Dd = self.M, self.C, self.E, self.G, self.S, self.Dd
        du = np.empty(self.n)
        status = self.status
        y, g, gp = self.y, self.g, self.gp
        if self.compiled:
            every = self.every
            first_el = s0 // every + 1
            count = (s1 - 1) // every - s0 // every
            blocks = [np.zeros((count, k)) for k in (ns, ns, nd, nd)]
            states = [np.empty((count, self.n)) for _ in range(3)]
            r_every, field_every, ptr, ind, val, Yu, Yv, Ya, UF = samples.args
            if r_every != every:
                raise ValueError(f"probe sampling every {r_every} steps, element sampling every {every}")
            Ainv, Md, Cd, Ed, Ddd, Gd = self.dense
            failed = dense_condensed_steps(Ainv, Md, Cd, self.has_C, Ed, Ddd, Gd, S, np.ascontiguousarray(loads),
                                           np.ascontiguousarray(DP), np.ascontiguousarray(DVP), u, v, a, coef, ns,
                                           *self.springs, *self.dampers, self.tol, self.ref, self.max_iter, y, g, gp,
                                           status, self.kref, s0, self.iterations, every, first_el, *blocks,
                                           *states, field_every, UF)
            if failed >= 0:
                self._fail(int(failed))
            self.samples.append(tuple(blocks))
            if count and Yu.shape[1]:
                # the probes of the block's sampled states: one dense product each (a reduced
                # model's probe rows are dense, and a compiled sparse row loop cost a quarter of a step)
                P = self._probe_matrix(ptr, ind, val)
                for Y, X in zip((Yu, Yv, Ya), states):
                    Y[first_el:first_el + count] = X @ P.T
            return
        for j in range(loads.shape[0]):
            step = s0 + 1 + j
            b = loads[j] + M @ (c0 * u + c2 * v + c3 * a)
            if self.has_C:
                b = b + C @ (c1 * u + c4 * v + c5 * a)
            u_lin = np.asarray(self.factor.solve(b)).ravel()
            y_lin = E @ u_lin
            w0 = (Dd @ (-c1 * u - c4 * v - c5 * a) + DVP[j]) if nd else np.zeros(0)
            y[:] = y_lin - S @ g  # start: the previous step's element forces on the new linear state
            condensed_newton(y_lin, S, DP[j], w0, c1, ns, *self.springs, *self.dampers, self.tol, self.ref_u,
                             self.max_iter, y, g, gp, status, self.kref)
            if status[0] != STATUS_OK:
                self._fail(step)
            self.iterations[step] = status[1]
            u_new = u_lin - G @ g
            du[:] = u_new - u
            newmark_corrector(u, v, a, du, coef, u, v, a)
            delta = y[:ns] + DP[j]
            self.ref_u = max(self.ref_u, float(np.linalg.norm(delta)))
            record_sample(step, u, v, a, *samples.args)
            if step % self.every == 0:
                vel = c1 * y[ns:] + w0
                self.samples.append((delta[None].copy(), g[None, :ns].copy(), vel[None].copy(), g[None, ns:].copy()))

    def _probe_matrix(self, ptr, ind, val) -> np.ndarray:
        """The recorder's probe matrix (CSR arrays) as a dense (nrec, n) array, made once."""
        if self._probe_dense is None or self._probe_dense[0] is not val:
            P = sp.csr_matrix((val, ind, ptr), shape=(ptr.size - 1, self.n)).toarray()
            self._probe_dense = (val, P)
        return self._probe_dense[1]

    def _fail(self, step: int) -> None:
        st, it, spring = int(self.status[0]), int(self.status[1]), int(self.status[2])
        t = self.problem.times[step]
        names = self.sysc.elements.names_springs
        if st == STATUS_OUT_OF_RANGE:
            name = names[spring] if 0 <= spring < len(names) else "?"
            raise ModelError(f"nonlinear Newmark step {step} (t = {t:.6g} s): spring {name} left the range of its "
                             "law (e.g. hydro-gas compression beyond V0/A)")
        what = "the condensed Jacobian I + S diag(g') is singular" if st == STATUS_SINGULAR else \
            f"did not converge in {self.max_iter} Newton iterations"
        els = self.sysc.elements
        worst = ""
        if st == STATUS_NO_CONVERGENCE and 0 <= spring < len(names):
            worst = f"; element with the largest residual: spring {names[spring]}"
        elif st == STATUS_NO_CONVERGENCE and spring >= len(names):
            worst = f"; element with the largest residual: damper {els.names_dampers[spring - len(names)]}"
        raise ModelError(f"nonlinear Newmark step {step} (t = {t:.6g} s): {what}{worst}; reduce dt or check the "
                         "force-deflection laws")

    def element_histories(self):
        """Sampled element deflections, forces, damper velocities and forces: four (nout, k) arrays."""
        if not self.samples:
            return None
        return tuple(np.concatenate([smp[i] for smp in self.samples], axis=0) for i in range(4))

    def info(self):
        it = self.iterations[1:]
        return dict(solver="condensed", condensed_size=int(self.E.shape[0]),
                    iterations_mean=float(it.mean()) if it.size else 0.0,
                    iterations_max=int(it.max()) if it.size else 0)


def condensed_static(K, sysc: NonlinearSystem, rhs, dp, *, tol: float = 1e-10, max_iter: int = 50,
                     solver: str = "auto"):
    """Static equilibrium ``K u + D_f^T F(D_f u + dp) = rhs`` with ONE factorisation.

    The springs' typical rates ``k_ref`` are put into the linear part,
    ``K_ref = K + D_f^T diag(k_ref) D_f`` (regular even when the structure stands on
    compression-only contacts alone), which is factorised once; Newton then runs on the
    deflections ``y = D_f u`` with ``g = F(y + dp) - k_ref y`` (:func:`condensed_newton`) and
    ``u = K_ref^{-1} rhs - G g``. Exact; the tolerance is the deflection tolerance of the
    transient paths. Returns ``(u, status, iterations)``.
    """
    from hullvib.linalg import factorize  # noqa: PLC0415

    els = sysc.elements
    Df = sp.csr_matrix(sysc.D_f)
    ns, n = Df.shape
    kref = np.asarray(els.typical_stiffness(), dtype=float).reshape(ns).copy()
    kref[~(kref > 0)] = 1.0
    factor = factorize(sp.csr_matrix(K + Df.T @ sp.diags(kref) @ Df), solver=solver)
    G = np.asarray(factor.solve(Df.T.toarray())).reshape(n, ns)
    S = np.ascontiguousarray(Df @ G)
    u_lin = np.asarray(factor.solve(np.asarray(rhs, dtype=float))).ravel()
    y_lin = Df @ u_lin
    y = y_lin.copy()
    g, gp = np.zeros(ns), np.zeros(ns)
    status = np.zeros(3, dtype=np.int64)
    springs, dampers = els.packed()
    empty_i, empty_f = np.zeros(0, dtype=np.int64), np.zeros(0)
    ref_u = float(np.linalg.norm(np.asarray(dp, dtype=float)))
    condensed_newton(y_lin, S, np.ascontiguousarray(dp, dtype=float), empty_f, 1.0, ns, *springs, empty_i, empty_i, empty_f,
                     tol, ref_u, max_iter, y, g, gp, status, kref)
    return u_lin - G @ g, int(status[0]), int(status[1])
