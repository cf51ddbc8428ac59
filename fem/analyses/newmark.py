"""Implicit Newmark-beta integration of linear structural dynamics, factorised once.

The unknowns are the total (absolute) displacements of the free DOFs; the prescribed DOFs
(moving supports) enter through the coupling blocks (see :mod:`hullvib.analyses.newmark_core`
for the equation, the load and support-motion specification and the Newmark relations).
``K_eff = K + gamma/(beta dt) C + 1/(beta dt^2) M`` is factorised once; a step is one
back-substitution and three sparse mat-vecs (K, M, C). The step is solved for the increment
``du = u_{n+1} - u_n`` from the residual of the equation at ``t_{n+1}`` (algebraically the
total form of Bathe 1996, Table 9.3), so the accelerations do not lose digits to
``(u_{n+1} - u_n) / (beta dt^2)`` when the displacements are large.

The defaults ``beta = 0.3025, gamma = 0.6`` (``gamma = 1/2 + alpha, beta = (1 + alpha)^2 / 4``
with ``alpha = 0.1``) are unconditionally stable with numerical damping of the high modes
(spectral radius 0.8182 at ``omega dt -> inf``, :mod:`hullvib.analyses.newmark_stability`).
``gamma = 1/2, beta = 1/4`` (trapezoidal rule) is second-order accurate and conserves energy;
any ``gamma != 1/2`` is first order.
"""

from __future__ import annotations

import time as _time
from typing import Callable

import numpy as np

from hullvib.errors import ModelError
from hullvib.linalg import factorize

from . import newmark_core as core
from .damping import rayleigh_damping
from .newmark_core import NewmarkOptions, TransientResult
from .newmark_stability import check_stability

__all__ = ["newmark_direct", "FactorisedLinearStep", "NewmarkOptions", "TransientResult", "rayleigh_damping"]


class FactorisedLinearStep(core.StepSolver):
    """Linear step ``K_eff du = R_{n+1} - K u_n + M (c2 v + c3 a) + C (c4 v + c5 a)``, ``K_eff`` factorised once."""

    def __init__(self, K, M, C, coef: np.ndarray, solver: str = "auto"):
        self.K, self.M, self.C = K, M, C
        self.n = K.shape[0]
        c0, c1 = coef[0], coef[1]
        K_eff = K + c0 * M if C is None else K + c1 * C + c0 * M
        t0 = _time.perf_counter()
        try:
            # positive definite (positive mass); many single solves of a linear recurrence, which
            # does not amplify rounding-level differences between runs (linalg.factorize)
            self.lu = factorize(K_eff.tocsr(), solver=solver, positive_definite=True, reproducible=False)
        except (RuntimeError, ModelError) as exc:
            raise ModelError(f"effective stiffness K + gamma/(beta dt) C + M/(beta dt^2) is singular ({exc})") from exc
        self.factor_seconds = _time.perf_counter() - t0
        self.solver_name = getattr(self.lu, "name", "superlu")
        self._hm = np.empty(self.n)
        self._hc = np.empty(self.n)

    def advance(self, s0: int, loads: np.ndarray, state: core.NewmarkState, samples: core.SampleBlock) -> None:
        K, M, C, hm, hc = self.K, self.M, self.C, self._hm, self._hc
        u, v, a, coef = state.u, state.v, state.a, state.coef
        for j in range(loads.shape[0]):
            core.newmark_predictor(v, a, coef, hm, hc)
            rhs = loads[j] - K @ u
            rhs += M @ hm
            if C is not None:
                rhs += C @ hc
            du = self.lu.solve(rhs)
            core.newmark_corrector(u, v, a, du, coef, u, v, a)
            core.record_sample(s0 + 1 + j, u, v, a, *samples.args)

    def info(self):
        return dict(factor_seconds=self.factor_seconds, solver=self.solver_name)


def newmark_direct(
    K,
    M,
    C,
    options: NewmarkOptions,
    *,
    force=None,
    prescribed: Callable | None = None,
    K_fp=None,
    C_fp=None,
    M_fp=None,
    output_matrix=None,
    output_matrix_p=None,
    u0=None,
    v0=None,
    solver: str = "auto",
    progress: Callable[[int, int], None] | None = None,
    omega_max: float | None = None,
) -> TransientResult:
    """Direct Newmark-beta integration of ``M a + C v + K u = f - M_fp a_p - C_fp v_p - K_fp u_p``.

    Parameters
    ----------
    K, M : (nf, nf) sparse
        Stiffness and mass over the free DOFs. M may be non-diagonal (rigid links) but must
        have mass on every free DOF: a zero row raises :class:`ModelError` naming the DOFs
        (remove or condense massless DOFs first).
    C : (nf, nf) sparse or None
        Viscous damping (None = undamped); see :func:`hullvib.analyses.damping.rayleigh_damping`.
    options : NewmarkOptions
    force : None, (nf,), (S (nf, k), g: t -> (k,)) or callable t -> (nf,)
        Applied load (see :mod:`hullvib.analyses.newmark_core`).
    prescribed : callable or None
        ``prescribed(t (nt,)) -> (u_p, v_p, a_p)``, each (nt, np); called once.
    K_fp, C_fp, M_fp : (nf, np) sparse or None
        Free-prescribed coupling blocks.
    output_matrix : (nrec, nf) sparse/dense or None
        Probe selection on the free DOFs (None = no free-DOF contribution; pass
        ``scipy.sparse.identity(nf)`` for all).
    output_matrix_p : (nrec, np) or None
        Probe contribution of the prescribed DOFs.
    u0, v0 : (nf,) or None
        Initial total displacement and velocity (default 0). ``a0`` is the consistent
        ``M^{-1}(f0 - C v0 - K u0 - coupling0)``.
    solver : str
        Passed to :func:`hullvib.linalg.factorize`.
    progress : callable(step, nsteps) or None
        Called about every 1 % of the steps and at the end.
    omega_max : float or None
        Highest natural frequency (rad/s); needed only for conditionally stable
        parameters (``2 beta < gamma``).

    Returns
    -------
    TransientResult
    """
    check_stability(options, omega_max)
    K = core.as_sparse(K, None, "K")
    nf = K.shape[0]
    M = core.as_sparse(M, (nf, nf), "M")
    C = core.as_sparse(C, (nf, nf), "C")
    if C is not None and C.nnz == 0:
        C = None
    problem = core.TransientProblem(options, nf, force=force, prescribed=prescribed, K_fp=K_fp, C_fp=C_fp, M_fp=M_fp,
                               output_matrix=output_matrix, output_matrix_p=output_matrix_p, u0=u0, v0=v0)
    core.check_mass_rows(M)

    u, v = problem.u0, problem.v0
    rhs0 = problem.external_rows(0, 1)[0] - K @ u
    if C is not None:
        rhs0 -= C @ v
    a = core.solve_mass(M, rhs0, solver)

    dt, beta, gamma = float(options.dt), float(options.beta), float(options.gamma)
    coef = np.array(core.newmark_coefficients(dt, beta, gamma))
    step = FactorisedLinearStep(K, M, C, coef, solver)
    state = core.NewmarkState(u, v, a, coef)
    recorder = core.OutputRecorder(problem, nf, problem.B)
    recorder.record_initial(u, v, a)
    loop_seconds = core.integrate(problem, step, state, recorder, progress)

    info = dict(
        method="newmark_direct", nsteps=problem.nsteps, dt=dt, beta=beta, gamma=gamma, nfree=nf,
        nprescribed=problem.npres, nrec=problem.nrec, factor_seconds=step.factor_seconds,
        loop_seconds=loop_seconds, solver=step.solver_name, force_kind=problem.loads.kind, damped=C is not None,
    )
    return core.transient_result(recorder, loop_seconds, info)
