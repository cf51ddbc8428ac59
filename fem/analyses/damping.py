"""Viscous damping models: Rayleigh damping matrices and the modal ratios they give."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from hullvib.errors import InputError

__all__ = ["rayleigh_damping", "rayleigh_modal_damping"]


def rayleigh_damping(K, M, alpha: float | None = None, beta: float | None = None, *, freqs_hz=None, ratio=None):
    """Rayleigh damping ``C = alpha M + beta K``.

    Either explicit ``alpha``/``beta`` (a missing one is 0), or ``freqs_hz = (f1, f2)``
    with ``ratio`` (a scalar damping ratio at both, or ``(zeta1, zeta2)``), solving
    ``zeta_i = alpha / (2 w_i) + beta w_i / 2`` (Chopra, *Dynamics of Structures*, eq. 11.4.9).
    Being linear, it applies to coupling blocks as well: ``C_fp = alpha M_fp + beta K_fp``.

    Returns
    -------
    C : sparse CSR (shape of K), alpha : float (1/s), beta : float (s)
    """
    if freqs_hz is not None:
        if alpha is not None or beta is not None:
            raise InputError("give either alpha/beta or freqs_hz with ratio, not both", key="analysis.damping")
        if ratio is None:
            raise InputError("freqs_hz needs a damping ratio", key="analysis.damping.ratio")
        f1, f2 = (float(x) for x in freqs_hz)
        if not (f1 > 0 and f2 > 0 and f1 != f2):
            raise InputError(f"freqs_hz must be two distinct positive frequencies, got {freqs_hz!r}",
                             key="analysis.damping.freqs_hz")
        z = np.broadcast_to(np.asarray(ratio, dtype=float), (2,))
        w = 2.0 * np.pi * np.array([f1, f2])
        A = np.column_stack([0.5 / w, 0.5 * w])
        alpha, beta = (float(x) for x in np.linalg.solve(A, z))
    else:
        if alpha is None and beta is None:
            raise InputError("Rayleigh damping needs alpha/beta or freqs_hz and ratio", key="analysis.damping")
        alpha = float(alpha or 0.0)
        beta = float(beta or 0.0)
    C = (alpha * sp.csr_matrix(M) + beta * sp.csr_matrix(K)).tocsr()
    return C, alpha, beta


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
