"""Modal superposition with Newmark-beta integration of the decoupled modal equations.

With mass-normalised modes ``phi (nf, n)`` (``phi^T M phi = I``, ``phi^T K phi = diag(w^2)``)
and ``u_f = phi q``, the equation of :func:`hullvib.analyses.newmark.newmark_direct` becomes
(Chopra, *Dynamics of Structures*, ch. 12; Bathe 1996, sec. 9.3)::

    q'' + 2 zeta w q' + w^2 q = phi^T (f - M_fp a_p - C_fp v_p - K_fp u_p)

Each equation is integrated by the same Newmark recurrence (same beta, gamma, dt), so with
all modes and a damping matrix diagonalised by the modes (``C = alpha M + beta K`` and
``zeta_i = alpha / (2 w_i) + beta w_i / 2``) the result reproduces the direct integration
to round-off. With the first few modes it is the fast path: ``phi^T M_fp``,
``phi^T C_fp``, ``phi^T K_fp``, ``phi^T S`` and ``output_matrix @ phi`` are formed once;
the time loop (numba) costs ``O(n)`` per step independently of ``nf``. Only a general
callable load ``f(t) -> (nf,)`` costs ``O(nf n)`` per step (its projection).

Truncation: the response is confined to the span of ``phi``; no static correction of the
omitted modes is added (mode-displacement method).
"""

from __future__ import annotations

import time as _time

import numpy as np
import scipy.sparse as sp
from hullvib.compiled import njit

from hullvib.errors import InputError, ModelError

from . import newmark_core as core
from .damping import rayleigh_modal_damping
from .newmark_core import NewmarkOptions, TransientResult, newmark_corrector, newmark_predictor, record_sample
from .newmark_stability import check_stability

__all__ = ["modal_superposition", "ModalStep", "rayleigh_modal_damping"]


@njit(cache=True)
def modal_steps(q, qd, qdd, P, omega2, cdamp, kinv, coef, s0, every, field_every, ptr, ind, val, Yu, Yv, Ya, UF):
    """Advance the decoupled modal equations over the modal loads ``P (nb, n)`` of steps
    ``s0 + 1 .. s0 + nb``: ``dq_i = (P_i - w_i^2 q_i + (c2 qd + c3 qdd)_i + 2 zeta_i w_i
    (c4 qd + c5 qdd)_i) / (w_i^2 + c1 2 zeta_i w_i + c0)``, then the Newmark update."""
    n = q.shape[0]
    hm = np.empty(n)
    hc = np.empty(n)
    dq = np.empty(n)
    for s in range(P.shape[0]):
        newmark_predictor(qd, qdd, coef, hm, hc)
        for i in range(n):
            dq[i] = (P[s, i] - omega2[i] * q[i] + hm[i] + cdamp[i] * hc[i]) * kinv[i]
        newmark_corrector(q, qd, qdd, dq, coef, q, qd, qdd)
        record_sample(s0 + 1 + s, q, qd, qdd, every, field_every, ptr, ind, val, Yu, Yv, Ya, UF)


class ModalStep(core.StepSolver):
    """Diagonal modal step: ``q'' + 2 zeta w q' + w^2 q = phi^T R`` mode by mode (compiled)."""

    def __init__(self, omega2, cdamp, coef):
        self.omega2 = np.ascontiguousarray(omega2, dtype=float)
        self.cdamp = np.ascontiguousarray(cdamp, dtype=float)
        self.kinv = 1.0 / (self.omega2 + coef[1] * self.cdamp + coef[0])
        self.n = self.omega2.shape[0]

    def advance(self, s0: int, loads: np.ndarray, state: core.NewmarkState, samples: core.SampleBlock) -> None:
        modal_steps(state.u, state.v, state.a, loads, self.omega2, self.cdamp, self.kinv, state.coef, s0,
                    *samples.args)


def _normalise_modes(phi: np.ndarray, M) -> tuple[np.ndarray, np.ndarray]:
    """Mass-normalise ``phi``; ModelError unless the modes are M-orthogonal. Returns (phi_n, M phi_n)."""
    Mphi = np.asarray(M @ phi)
    mm = phi.T @ Mphi
    d = np.diag(mm).copy()
    if np.any(~(d > 0)):
        raise ModelError(f"modes {np.flatnonzero(~(d > 0)).tolist()} have non-positive modal mass")
    s = 1.0 / np.sqrt(d)
    off = mm * s[:, None] * s[None, :] - np.eye(len(d))
    if off.size and np.max(np.abs(off)) > 1e-6:
        raise ModelError(f"modes are not M-orthogonal (max |phi_i^T M phi_j| / m = {np.max(np.abs(off)):.3g})")
    return phi * s, Mphi * s


def modal_superposition(
    omega2,
    phi,
    options: NewmarkOptions,
    *,
    M,
    force=None,
    prescribed=None,
    K_fp=None,
    C_fp=None,
    M_fp=None,
    output_matrix=None,
    output_matrix_p=None,
    modal_damping=0.0,
    u0=None,
    v0=None,
    progress=None,
) -> TransientResult:
    """Transient response by Newmark integration of the decoupled modal equations.

    Parameters
    ----------
    omega2 : (n,) ndarray
        Squared circular frequencies (rad^2/s^2) of the modes.
    phi : (nf, n) ndarray
        Mode shapes over the free DOFs (any scaling; mass-normalised here, M-orthogonality
        checked).
    options : NewmarkOptions
        Same parameters as the direct path; the stability check uses ``max(omega2)``.
    M : (nf, nf) sparse
        Mass over the free DOFs (normalisation, initial-condition projection).
    force, prescribed, K_fp, C_fp, M_fp, output_matrix, output_matrix_p
        As in :func:`hullvib.analyses.newmark.newmark_direct`.
    modal_damping : float or (n,)
        Modal damping ratios ``zeta`` (see :func:`rayleigh_modal_damping`).
    u0, v0 : (nf,) or None
        Initial total displacement/velocity, projected on the modes
        (``q0 = phi^T M u0``); a part outside the span of ``phi`` is lost.
    progress : callable(step, nsteps) or None

    Returns
    -------
    TransientResult
        ``outputs`` as in the direct path; ``fields`` hold ``phi q`` every
        ``field_every`` steps.
    """
    omega2 = np.asarray(omega2, dtype=float).ravel()
    phi = np.asarray(phi, dtype=float)
    if phi.ndim != 2 or phi.shape[1] != omega2.shape[0]:
        raise InputError(f"phi has shape {phi.shape}, expected (nf, {omega2.shape[0]})", key="modes")
    nf, n = phi.shape
    w = np.sqrt(np.maximum(omega2, 0.0))
    check_stability(options, float(w.max()) if n else 0.0)
    M = sp.csr_matrix(M, dtype=float)
    if M.shape != (nf, nf):
        raise InputError(f"M has shape {M.shape}, expected ({nf}, {nf})", key="M")
    try:
        zeta = np.broadcast_to(np.asarray(modal_damping, dtype=float), (n,)).copy()
    except ValueError:
        raise InputError(f"modal_damping must be a scalar or ({n},), got shape {np.shape(modal_damping)}",
                         key="analysis.modal_damping") from None

    t_pre = _time.perf_counter()
    phi_n, Mphi_n = _normalise_modes(phi, M)
    problem = core.TransientProblem(options, nf, force=force, prescribed=prescribed, K_fp=K_fp, C_fp=C_fp, M_fp=M_fp,
                               output_matrix=output_matrix, output_matrix_p=output_matrix_p, u0=u0, v0=v0)
    problem.project_on(phi_n)
    B = problem.B
    recorder = core.OutputRecorder(problem, n, np.asarray(B @ phi_n) if B is not None else None,
                              to_field=lambda q: phi_n @ q, keep_states=True)

    q = Mphi_n.T @ problem.u0
    qd = Mphi_n.T @ problem.v0
    cdamp = 2.0 * zeta * w
    qdd = problem.external_rows(0, 1)[0] - cdamp * qd - omega2 * q

    dt, beta, gamma = float(options.dt), float(options.beta), float(options.gamma)
    coef = np.array(core.newmark_coefficients(dt, beta, gamma))
    step = ModalStep(omega2, cdamp, coef)
    state = core.NewmarkState(q, qd, qdd, coef)
    recorder.record_initial(q, qd, qdd)
    pre_seconds = _time.perf_counter() - t_pre
    loop_seconds = core.integrate(problem, step, state, recorder, progress)

    Q = recorder.states()
    info = dict(
        method="modal_superposition", nsteps=problem.nsteps, dt=dt, beta=beta, gamma=gamma, nfree=nf, nmodes=n,
        nprescribed=problem.npres, nrec=problem.nrec, precompute_seconds=pre_seconds, loop_seconds=loop_seconds,
        force_kind=problem.loads.kind, modal_states={"q": Q["u"], "qd": Q["v"], "qdd": Q["a"]},
    )
    return core.transient_result(recorder, loop_seconds, info)
