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

import math
import time as _time

import numpy as np
import scipy.sparse as sp
from numba import njit

from hullvib.errors import InputError, ModelError
from hullvib.analyses.newmark import (
    NewmarkOptions,
    TransientResult,
    _ForceHistory,
    _n_prescribed,
    _output_operators,
    _prescribed_history,
    _progress_every,
    check_stability,
    newmark_coefficients,
)

__all__ = ["modal_superposition", "rayleigh_modal_damping"]

_CHUNK = 4096  # time steps per block of precomputed modal loads (bounds memory)


def rayleigh_modal_damping(omega2, alpha: float, beta: float) -> np.ndarray:
    """Modal damping ratios of ``C = alpha M + beta K``: ``zeta_i = alpha/(2 w_i) + beta w_i/2``.

    Parameters
    ----------
    omega2 : (n,) squared circular frequencies (rad^2/s^2); rigid modes (w = 0) get zeta = 0
        (their damping ``2 zeta w = alpha`` is then lost: use explicit modal damping instead).
    """
    w = np.sqrt(np.maximum(np.asarray(omega2, dtype=float), 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(w > 0, 0.5 * alpha / w + 0.5 * beta * w, 0.0)
    return z


@njit(cache=True)
def _modal_newmark_block(q, qd, qdd, P, cdamp, kinv, coef, step0, oe, fe, Q, Qd, Qdd, QF):
    """Advance the modal states over the loads ``P (ns, n)`` of steps ``step0+1 .. step0+ns``.

    ``q, qd, qdd (n,)`` are updated in place; states are written into ``Q, Qd, Qdd`` at
    steps multiple of ``oe`` (row ``step // oe``) and into ``QF`` at multiples of ``fe``.
    """
    c0, c1, c2, c3, c4, c5, c6, c7 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5], coef[6], coef[7]
    ns, n = P.shape
    for s in range(ns):
        step = step0 + s + 1
        for i in range(n):
            r = P[s, i] + (c0 * q[i] + c2 * qd[i] + c3 * qdd[i]) + cdamp[i] * (c1 * q[i] + c4 * qd[i] + c5 * qdd[i])
            qn = r * kinv[i]
            an = c0 * (qn - q[i]) - c2 * qd[i] - c3 * qdd[i]
            qd[i] += c6 * qdd[i] + c7 * an
            q[i] = qn
            qdd[i] = an
        if step % oe == 0:
            k = step // oe
            for i in range(n):
                Q[k, i] = q[i]
                Qd[k, i] = qd[i]
                Qdd[k, i] = qdd[i]
        if fe > 0 and step % fe == 0:
            k = step // fe
            for i in range(n):
                QF[k, i] = q[i]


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
    npres = _n_prescribed(K_fp, C_fp, M_fp, output_matrix_p)
    nsteps = options.nsteps
    dt, beta, gamma = float(options.dt), float(options.beta), float(options.gamma)
    times = dt * np.arange(nsteps + 1)
    loads = _ForceHistory(force, nf)
    hist = _prescribed_history(prescribed, times, npres)

    # modal coupling operators (n, np): phi^T K_fp, phi^T C_fp, phi^T M_fp
    cpl = []
    if hist is not None:
        for j, Bk in enumerate((K_fp, C_fp, M_fp)):
            if Bk is not None:
                Bk = sp.csr_matrix(Bk, dtype=float)
                if Bk.shape != (nf, npres):
                    raise InputError(f"coupling block has shape {Bk.shape}, expected ({nf}, {npres})")
                cpl.append((np.asarray((Bk.T @ phi_n).T), j))
    phiT_S = None
    if loads.kind == "separable":
        S = loads.S
        phiT_S = np.asarray((S.T @ phi_n).T) if sp.issparse(S) else phi_n.T @ S
    elif loads.kind == "constant":
        p_const = phi_n.T @ loads.const

    def modal_loads(s0: int, s1: int) -> np.ndarray:
        """Modal loads (s1 - s0, n) at steps s0 .. s1 - 1."""
        P = np.zeros((s1 - s0, n))
        if loads.kind == "constant":
            P += p_const
        elif loads.kind == "separable":
            G = np.array([loads.amplitudes(t) for t in times[s0:s1]])
            P += G @ phiT_S.T
        elif loads.kind == "callable":
            for r, t in enumerate(times[s0:s1]):
                P[r] = phi_n.T @ loads.at(t)
        for Bm, j in cpl:
            P -= hist[j][s0:s1] @ Bm.T
        return P

    B, Bp, nrec = _output_operators(output_matrix, output_matrix_p, nf, npres)
    Bphi = np.asarray(B @ phi_n) if B is not None else None

    q = np.zeros(n) if u0 is None else Mphi_n.T @ np.asarray(u0, dtype=float).ravel()
    qd = np.zeros(n) if v0 is None else Mphi_n.T @ np.asarray(v0, dtype=float).ravel()
    cdamp = 2.0 * zeta * w
    p0 = modal_loads(0, 1)[0]
    qdd = p0 - cdamp * qd - omega2 * q

    coef = np.array(newmark_coefficients(dt, beta, gamma))
    kinv = 1.0 / (omega2 + coef[1] * cdamp + coef[0])
    oe, fe = int(options.output_every), int(options.field_every)
    nout = nsteps // oe + 1
    Q, Qd, Qdd = np.empty((nout, n)), np.empty((nout, n)), np.empty((nout, n))
    QF = np.empty((nsteps // fe + 1 if fe else 0, n))
    Q[0], Qd[0], Qdd[0] = q, qd, qdd
    if fe:
        QF[0] = q
    pre_seconds = _time.perf_counter() - t_pre

    pevery = _progress_every(nsteps)
    t_loop = _time.perf_counter()
    step = 0
    while step < nsteps:
        s1 = min(nsteps, step + _CHUNK)
        if progress is not None:  # keep ~1 % granularity of the progress calls
            s1 = min(s1, (step // pevery + 1) * pevery)
        P = modal_loads(step + 1, s1 + 1)
        _modal_newmark_block(q, qd, qdd, P, cdamp, kinv, coef, step, oe, fe, Q, Qd, Qdd, QF)
        step = s1
        if progress is not None:
            progress(step, nsteps)
    loop_seconds = _time.perf_counter() - t_loop

    rec_steps = np.arange(nout) * oe
    if Bphi is not None:
        Yu, Yv, Ya = Q @ Bphi.T, Qd @ Bphi.T, Qdd @ Bphi.T
    else:
        Yu, Yv, Ya = np.zeros((nout, nrec)), np.zeros((nout, nrec)), np.zeros((nout, nrec))
    if Bp is not None and hist is not None:
        Yu += (Bp @ hist[0][rec_steps].T).T
        Yv += (Bp @ hist[1][rec_steps].T).T
        Ya += (Bp @ hist[2][rec_steps].T).T
    fields = [(times[k * fe], phi_n @ QF[k]) for k in range(QF.shape[0])] if fe else []

    info = dict(
        method="modal_superposition", nsteps=nsteps, dt=dt, beta=beta, gamma=gamma, nfree=nf, nmodes=n,
        nprescribed=npres, nrec=nrec, precompute_seconds=pre_seconds, loop_seconds=loop_seconds,
        force_kind=loads.kind, modal_states={"q": Q, "qd": Qd, "qdd": Qdd},
    )
    return TransientResult(
        time=times[rec_steps], outputs={"u": Yu, "v": Yv, "a": Ya}, fields=fields,
        steps_per_second=nsteps / loop_seconds if loop_seconds > 0 else math.inf, info=info,
    )
