"""All modes of a small model by dense LAPACK ``eigh``, massless DOFs condensed statically.

Used by :func:`hullvib.analyses.modal.run_modal` when the model is small
(:data:`DENSE_MAX_DOFS` free DOFs or fewer, default method) or when the modes asked for reach
the number of DOFs with mass, where Lanczos (ARPACK needs ``k < n``) and subspace iteration
(``q > p`` vectors) cannot run.

With ``M = [[M_mm, 0], [0, 0]]`` (``m``: DOFs with mass, ``s``: massless) the eigenproblem
``K phi = omega^2 M phi`` has ``K_sm phi_m + K_ss phi_s = 0`` in its massless rows, so
``phi_s = -K_ss^-1 K_sm phi_m`` and ``(K_mm - K_ms K_ss^-1 K_sm) phi_m = omega^2 M_mm phi_m``
exactly (static condensation, Guyan 1965, exact here because the condensed DOFs carry no
mass). The condensed pencil is solved by LAPACK's symmetric-definite driver
(``scipy.linalg.eigh``, Golub & Van Loan, *Matrix Computations*, 4th ed., sec. 8.7).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from threadpoolctl import threadpool_limits

from ..errors import ModelError

#: free DOFs up to which the default method (ARPACK) is replaced by dense eigh: measured
#: 0.04 s at 300, 0.2 s at 600 and 0.8 s at 1000 DOFs on one core (generalised eigh, 10 modes)
DENSE_MAX_DOFS = 800


def massless_dofs(M) -> np.ndarray:
    """(n,) True on DOFs whose row and column of M are zero."""
    if hasattr(M, "zero_rows"):  # hullvib.linalg.SparsePlusLowRank (symmetric)
        return M.zero_rows()
    M = sp.csr_matrix(M)
    row = np.asarray(abs(M).sum(axis=1)).ravel()
    col = np.asarray(abs(M).sum(axis=0)).ravel()
    return (row == 0) & (col == 0)


def dense_modes(K, M, nmodes: int, dof_name=None):
    """Lowest ``nmodes`` eigenpairs of ``K phi = omega^2 M phi`` (dense, massless DOFs condensed).

    Parameters
    ----------
    K, M : (n, n) symmetric, sparse or dense; M positive definite on the DOFs with mass
    nmodes : int, 1 <= nmodes <= number of DOFs with mass
    dof_name : callable(j) -> str, optional; names DOFs in error messages

    Returns
    -------
    omega2 : (nmodes,) ascending [rad^2/s^2]
    phi : (n, nmodes) mass-normalised, ``phi^T M phi = I``
    info : dict with ``condensed_dofs`` (the massless DOFs condensed out)
    """
    with threadpool_limits(limits=1):  # small dense problems: BLAS threads only contend on shared cores
        return _dense_modes(K, M, nmodes, dof_name)


def _dense_modes(K, M, nmodes, dof_name):
    import scipy.linalg as sla  # 50-70 ms to import: only models small enough for the dense path use it

    Kd = K.toarray() if sp.issparse(K) else np.asarray(K, float)
    Md = M.toarray() if sp.issparse(M) else np.asarray(M, float)
    Kd = 0.5 * (Kd + Kd.T)
    Md = 0.5 * (Md + Md.T)
    n = Kd.shape[0]
    s = massless_dofs(sp.csr_matrix(Md))
    m = ~s
    nm = int(m.sum())
    if not 1 <= nmodes <= nm:
        raise ValueError(f"nmodes = {nmodes} must be between 1 and the number of DOFs with mass ({nm})")
    name = dof_name or (lambda j: f"DOF {j}")
    Kmm = Kd[np.ix_(m, m)]
    if s.any():
        Kss = Kd[np.ix_(s, s)]
        Ksm = Kd[np.ix_(s, m)]
        try:
            cho = sla.cho_factor(Kss)
        except np.linalg.LinAlgError:
            w, v = np.linalg.eigh(Kss)
            null = np.flatnonzero(s)[np.abs(v[:, 0]) > 0.1 * np.abs(v[:, 0]).max()]
            raise ModelError("mechanism: the DOFs without mass are not held by any stiffness: "
                             + ", ".join(name(int(j)) for j in null[:8])
                             + (f" and {len(null) - 8} more" if len(null) > 8 else "")) from None
        X = sla.cho_solve(cho, Ksm)          # K_ss^-1 K_sm
        Kc = Kmm - Ksm.T @ X
        Kc = 0.5 * (Kc + Kc.T)
    else:
        Kc, X = Kmm, None
    Mmm = Md[np.ix_(m, m)]
    try:
        omega2, phi_m = sla.eigh(Kc, Mmm, subset_by_index=[0, nmodes - 1])
    except np.linalg.LinAlgError:
        raise ModelError("the mass matrix is not positive definite on the DOFs that carry mass "
                         "(a negative or singular lumped inertia?)") from None
    omega2, phi_m = _shift_invert_refined(Kc, Mmm, phi_m, omega2)
    phi = np.zeros((n, nmodes))
    phi[m] = phi_m
    if X is not None:
        phi[s] = -X @ phi_m
    return omega2, phi, {"condensed_dofs": int(s.sum())}


def _shift_invert_refined(K, M, X, omega2):
    """Eigenpairs of ``K, M`` in the span of X through the shift-inverted operator ``(K - s M)^-1 M``.

    LAPACK's eigenvalues carry an absolute error of about ``eps * omega2_max`` of the whole model,
    so rigid-body roots come out as small numbers of either sign rather than zero. The Galerkin
    projection of ``(K - s M)^-1 M`` (the operator of shift-invert Lanczos; Ericsson & Ruhe, Math.
    Comp. 35 (1980) 1251-1268) on the computed vectors gives ``theta = 1 / (omega2 - s)`` to relative
    precision, so ``omega2 = s + 1 / theta`` is accurate to ``eps |s|`` near the shift ``s``, the small
    negative default of :func:`hullvib.analyses.eigen.default_shift`. Unchanged if ``K - s M`` is not
    positive definite (a negative linearised stiffness).
    """
    import scipy.linalg as sla

    from .eigen import default_shift

    s = default_shift(K, M)
    try:
        cho = sla.cho_factor(K - s * M)
    except (np.linalg.LinAlgError, ValueError):
        return omega2, X
    MX = M @ X
    G = MX.T @ sla.cho_solve(cho, MX)
    H = X.T @ MX
    theta, Q = sla.eigh(0.5 * (G + G.T), 0.5 * (H + H.T))
    order = np.argsort(-theta)  # largest theta = lowest omega2
    theta, Q = theta[order], Q[:, order]
    if not (theta > 0).all():
        return omega2, X
    return s + 1.0 / theta, X @ Q


__all__ = ["DENSE_MAX_DOFS", "dense_modes", "massless_dofs"]
