"""Newton-Raphson step solvers of the nonlinear Newmark path (dense compiled and sparse).

Both plug into :func:`hullvib.analyses.newmark_core.integrate` as
:class:`~hullvib.analyses.newmark_core.StepSolver` and implement the same iteration and
criteria (see :mod:`hullvib.analyses.nonlinear_newmark`): :class:`DenseNewtonStep` runs a
whole block of steps in one compiled kernel on dense matrices (small systems, e.g. the
18-DOF ride model, a few microseconds per step); :class:`SparseNewtonStep` iterates in
Python with sparse factorisations from :mod:`hullvib.linalg` (large systems).
"""

from __future__ import annotations

import numpy as np
from hullvib.compiled import njit

from hullvib.elements.nonlinear_spring import SpringOutOfRange, damper_eval, law_buffers, spring_eval
from hullvib.errors import ModelError

from .dense_lu import add_weighted_gram, lu_factor, lu_solve, norm2
from .newmark_core import NewmarkState, SampleBlock, StepSolver, TransientProblem, newmark_corrector, record_sample
from .nonlinear_system import NonlinearSystem, TangentFactor, TangentPattern, worst_spring

__all__ = ["NewtonSettings", "DenseNewtonStep", "SparseNewtonStep", "dense_newton_steps"]

STATUS_OK, STATUS_NO_CONVERGENCE, STATUS_OUT_OF_RANGE, STATUS_SINGULAR = 0, 1, 2, 3


class NewtonSettings:
    """Tolerances and Newton variant shared by the step solvers.

    ``iters (nsteps + 1,)`` receives the iterations per step, ``hist_best`` the residual
    norms of the step with the most iterations, ``refs = [ref_f, ref_u]`` the running force
    and displacement scales of the convergence test.
    """

    def __init__(self, tol_force, tol_disp, max_iter, newton, refactor_after, nsteps, refs):
        self.tol_force, self.tol_disp = float(tol_force), float(tol_disp)
        self.max_iter, self.newton, self.refactor_after = int(max_iter), newton, int(refactor_after)
        self.iters = np.zeros(nsteps + 1, dtype=np.int64)
        self.hist_best = np.full(self.max_iter + 1, np.nan)
        self.refs = np.asarray(refs, dtype=float)
        self.best_step = 0


def raise_step_failure(fail, u_fail, problem: TransientProblem, sysc: NonlinearSystem, K, max_iter):
    """ModelError naming the step, its time and the worst spring of a failed step."""
    status, step, it, spring = fail
    els = sysc.elements
    t = problem.times[step]
    if status == STATUS_OUT_OF_RANGE:
        name = els.names_springs[spring] if 0 <= spring < els.n_springs else "?"
        raise ModelError(f"nonlinear Newmark step {step} (t = {t:.6g} s): spring {name} left the range of its law "
                         f"(e.g. hydro-gas compression beyond V0/A) and halving the correction did not help")
    ns = els.n_springs
    dp = problem.prescribed_rows(sysc.D_p, 0, step, step + 1, ns)[0]
    delta = sysc.D_f @ u_fail + dp
    try:
        F, _ = els.spring_forces(delta)
    except SpringOutOfRange:
        F = np.full(ns, np.nan)
    r = problem.external_rows(step, step + 1)[0] - K @ u_fail - sysc.D_f.T @ np.nan_to_num(F)
    worst = worst_spring(sysc, r, delta, F)
    if status == STATUS_SINGULAR:
        raise ModelError(f"nonlinear Newmark step {step} (t = {t:.6g} s): the tangent K + D^T k_t D + c0 M + c1 C "
                         f"is singular at iteration {it}; worst spring: {worst}")
    raise ModelError(f"nonlinear Newmark step {step} (t = {t:.6g} s) did not converge in {max_iter} Newton "
                     f"iterations; spring with the largest residual/deflection: {worst}. Reduce dt or check the "
                     "force-deflection law")


@njit(cache=True)
def dense_newton_steps(K, M, C, Df, Dd, ext, dp, dvp, u, v, a, coef, skind, soff, spar, dkind, doff, dpar,
                       tol_f, tol_d, max_iter, mode, refactor_after, s0, iters, hist, refs, LU, piv, flags, info,
                       every, field_every, ptr, ind, val, Yu, Yv, Ya, UF):
    """Advance ``ext.shape[0]`` steps from global step ``s0`` (state u, v, a updated in place).

    Newton-Raphson on the increment with the iteration and criteria of
    :mod:`hullvib.analyses.nonlinear_newmark`, on dense matrices; the laws are evaluated by
    :func:`~hullvib.elements.nonlinear_spring.spring_eval` / ``damper_eval``, the Newmark
    update by :func:`~hullvib.analyses.newmark_core.newmark_corrector`, the samples stored by
    :func:`~hullvib.analyses.newmark_core.record_sample`.

    flags[0]: a factorised tangent is in LU; flags[1]: refactorise at the next step start.
    info: [status, step, iteration, spring, best_iters]; status 0 ok, 1 no convergence,
    2 spring out of range, 3 singular tangent. refs: [ref_f, ref_u].
    """
    nf = K.shape[0]
    ns = Df.shape[0]
    nd = Dd.shape[0]
    c0, c1 = coef[0], coef[1]
    Du = np.zeros(nf)
    du = np.zeros(nf)
    un = np.zeros(nf)
    an = np.zeros(nf)
    vn = np.zeros(nf)
    r = np.zeros(nf)
    fint = np.zeros(nf)
    fin = np.zeros(nf)
    delta, Fs, ks, vel, Fd, cd = law_buffers(ns, nd)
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
                newmark_corrector(u, v, a, Du, coef, un, vn, an)
                for s in range(ns):
                    acc = dp[j, s]
                    for q in range(nf):
                        acc += Df[s, q] * un[q]
                    delta[s] = acc
                bad = spring_eval(skind, soff, spar, delta, Fs, ks)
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
                damper_eval(dkind, doff, dpar, vel, Fd, cd)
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
                rn = norm2(r)
                scale = max(max(norm2(ext[j]), norm2(fin)), max(norm2(fint), refs[0]))
                if it > 0 and rn > hk[it - 1] and rn > tol_f * scale and tries < 8:
                    for q in range(nf):
                        du[q] *= 0.5
                        Du[q] -= du[q]
                    tries += 1
                    full = True
                    continue
                break
            hk[it] = rn
            if it > 0 and rn <= tol_f * scale and norm2(du) <= tol_d * max(norm2(un), refs[1]):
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
                add_weighted_gram(T, Df, ks)
                add_weighted_gram(T, Dd, c1 * cd)
                if not lu_factor(T, LU, piv):
                    info[0] = 3
                    info[1] = step
                    info[2] = it
                    u[:] = un
                    return
                flags[0] = 1
            lu_solve(LU, piv, r, du)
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
        refs[0] = max(refs[0], max(norm2(ext[j]), max(norm2(fin), norm2(fint))))
        refs[1] = max(refs[1], norm2(u))
        record_sample(step, u, v, a, every, field_every, ptr, ind, val, Yu, Yv, Ya, UF)


class DenseNewtonStep(StepSolver):
    """Newton steps on dense matrices in one compiled kernel per block (small systems)."""

    def __init__(self, K, M, C, sysc: NonlinearSystem, problem: TransientProblem, settings: NewtonSettings):
        self.n = nf = K.shape[0]
        self.problem, self.sysc, self.settings, self.K_sparse = problem, sysc, settings, K
        self.K, self.M, self.C = K.toarray(), M.toarray(), C.toarray()
        self.Df, self.Dd = sysc.D_f.toarray(), sysc.Dd_f.toarray()
        self.springs, self.dampers = sysc.elements.packed()
        self.LU = np.zeros((nf, nf))
        self.piv = np.zeros(nf, dtype=np.int64)
        self.flags = np.zeros(2, dtype=np.int64)
        self.status = np.zeros(6, dtype=np.int64)
        self.mode = 0 if settings.newton == "full" else 1

    def advance(self, s0: int, loads: np.ndarray, state: NewmarkState, samples: SampleBlock) -> None:
        p, sysc, st = self.problem, self.sysc, self.settings
        s1 = s0 + 1 + loads.shape[0]
        dp = p.prescribed_rows(sysc.D_p, 0, s0 + 1, s1, self.Df.shape[0])
        dvp = p.prescribed_rows(sysc.Dd_p, 1, s0 + 1, s1, self.Dd.shape[0])
        info = self.status
        dense_newton_steps(self.K, self.M, self.C, self.Df, self.Dd, loads, dp, dvp, state.u, state.v, state.a,
                           state.coef, *self.springs, *self.dampers, st.tol_force, st.tol_disp, st.max_iter,
                           self.mode, st.refactor_after, s0, st.iters, st.hist_best, st.refs, self.LU, self.piv,
                           self.flags, info, *samples.args)
        st.best_step = int(info[5])
        if info[0] != STATUS_OK:
            raise_step_failure((int(info[0]), int(info[1]), int(info[2]), int(info[3])), state.u, p, sysc,
                               self.K_sparse, st.max_iter)

    def info(self):
        return dict(solver="dense-lu (compiled)")


class SparseNewtonStep(StepSolver):
    """Newton steps with sparse tangents on a fixed pattern (Python loop over the iterations)."""

    def __init__(self, K, M, C, sysc: NonlinearSystem, problem: TransientProblem, settings: NewtonSettings,
                 coef, solver: str):
        self.n = K.shape[0]
        self.K, self.M, self.C, self.sysc, self.problem, self.settings = K, M, C, sysc, problem, settings
        self.solver = solver
        c0, c1 = coef[0], coef[1]
        self.DfT, self.DdT = sysc.D_f.T.tocsr(), sysc.Dd_f.T.tocsr()
        self.pattern = TangentPattern((K + c0 * M + c1 * C).tocsr(), sysc.D_f, sysc.Dd_f, c1)
        self.tangent = TangentFactor(False, solver)
        self.have = False
        self.refresh = False
        self.best = 0

    def advance(self, s0: int, loads: np.ndarray, state: NewmarkState, samples: SampleBlock) -> None:
        p, sysc, st = self.problem, self.sysc, self.settings
        els = sysc.elements
        ns, nd = els.n_springs, els.n_dampers
        K, M, C, DfT, DdT = self.K, self.M, self.C, self.DfT, self.DdT
        Df, Ddf = sysc.D_f, sysc.Dd_f
        u, v, a, coef = state.u, state.v, state.a, state.coef
        nf = self.n
        refs, newton, tol_force, tol_disp = st.refs, st.newton, st.tol_force, st.tol_disp
        s1 = s0 + 1 + loads.shape[0]
        DP = p.prescribed_rows(sysc.D_p, 0, s0 + 1, s1, ns)
        DVP = p.prescribed_rows(sysc.Dd_p, 1, s0 + 1, s1, nd)
        un, vn, an = np.empty(nf), np.empty(nf), np.empty(nf)
        for j in range(loads.shape[0]):
            step = s0 + 1 + j
            ext, dp, dvp = loads[j], DP[j], DVP[j]
            Du = np.zeros(nf)
            du = np.zeros(nf)
            full = newton == "full"
            if newton == "modified" and self.refresh:
                self.have, self.refresh = False, False
            hk = []
            it = 0
            converged = False
            fail = None
            while True:
                tries = 0
                while True:
                    newmark_corrector(u, v, a, Du, coef, un, vn, an)
                    try:
                        Fs, ks = els.spring_forces(Df @ un + dp)
                    except SpringOutOfRange as exc:
                        if it == 0 or tries >= 30:
                            fail = (STATUS_OUT_OF_RANGE, step, it, exc.spring)
                            break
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
                if fail is not None:
                    break
                hk.append(rn)
                if it > 0 and rn <= tol_force * scale and \
                        np.linalg.norm(du) <= tol_disp * max(np.linalg.norm(un), refs[1]):
                    converged = True
                    break
                if it >= st.max_iter:
                    break
                if newton == "modified" and it >= st.refactor_after:
                    full = True
                if full or not self.have:
                    try:
                        self.tangent.factor(self.pattern.matrix(ks, cd))
                    except ModelError:
                        fail = (STATUS_SINGULAR, step, it, -1)
                        break
                    self.have = True
                du = self.tangent.solve(r)
                Du += du
                it += 1
            if fail is None and not converged:
                fail = (STATUS_NO_CONVERGENCE, step, it, -1)
            if fail is not None:
                u[:] = un
                raise_step_failure(fail, u, p, sysc, K, st.max_iter)
            st.iters[step] = it
            if it > self.best:
                self.best, st.best_step = it, step
                st.hist_best[:] = np.nan
                st.hist_best[: it + 1] = hk
            if newton == "modified" and it > st.refactor_after:
                self.refresh = True
            u[:], v[:], a[:] = un, vn, an
            refs[0] = max(refs[0], np.linalg.norm(ext), np.linalg.norm(fin), np.linalg.norm(fint))
            refs[1] = max(refs[1], np.linalg.norm(u))
            record_sample(step, u, v, a, *samples.args)

    def info(self):
        return dict(solver=self.solver)
