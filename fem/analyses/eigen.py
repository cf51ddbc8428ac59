"""Generalised symmetric eigenproblem ``K phi = omega^2 M phi`` for the lowest modes.

Three solvers sharing the factorisation backends of :mod:`hullvib.linalg`:

* :func:`eigen_lanczos` -- block shift-invert Lanczos at two shifts with the Sturm count from the
  upper shift's own ``L D L^T`` (Grimes, Lewis & Simon, SIAM J. Matrix Anal. Appl. 15 (1994)
  228-272); the modal default.
* :func:`eigen_arpack` -- implicitly restarted Lanczos (ARPACK, via
  :func:`scipy.sparse.linalg.eigsh`) in shift-invert mode.
* :func:`eigen_subspace` -- Bathe's subspace iteration with shifting (K.J. Bathe, *Finite
  Element Procedures*, 2nd ed., 2014, sec. 11.6; K.J. Bathe, S. Ramaswamy, "An accelerated
  subspace iteration method", CMAME 23 (1980) 313-331; K.J. Bathe, "The subspace iteration
  method - revisited", Computers & Structures 126 (2013) 177-183).

:func:`sturm_check` verifies that no eigenvalue is missing below the highest one found, by
counting the negative pivots of ``K - sigma M`` (Sturm sequence property).

Both solvers start from a small negative shift (:func:`default_shift`) so that free-free models
(``K`` singular, rigid-body roots ``omega^2 = 0``) work. Outputs are sorted ascending and
mass-normalised, ``phi^T M phi = I``; the last step of each solver is a Rayleigh-Ritz projection
on the computed vectors, so repeated roots come out M-orthonormal.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np
import scipy.sparse as sp
from threadpoolctl import threadpool_limits

from hullvib.errors import ModelError
from hullvib.linalg import (POSITIVE_DEFINITE_ONLY, BlockProduct, LowRankShiftedFactorization, ShiftedPencil,
                            SparsePlusLowRank, assembled, available_solvers, factorize, factorize_shifted,
                            negative_eigenvalue_count)

log = logging.getLogger(__name__)

#: default shift = -DEFAULT_SHIFT_FACTOR * trace(K) / trace(M); trace(K)/trace(M) is of the order
#: of the highest eigenvalue, so the shift sits far below the lowest flexible roots of a
#: structure while keeping K - sigma M comfortably non-singular for its rigid-body roots
DEFAULT_SHIFT_FACTOR = 1e-9


def _check_matrices(K, M, nmodes: int, keep_low_rank: bool = False):
    K = sp.csr_matrix(K, dtype=float)
    if not (keep_low_rank and isinstance(M, SparsePlusLowRank)):
        M = sp.csr_matrix(assembled(M), dtype=float)
    n = K.shape[0]
    if K.shape != (n, n) or M.shape != (n, n):
        raise ValueError(f"K {K.shape} and M {M.shape} must be square and of the same size")
    if not 1 <= nmodes <= n:
        raise ValueError(f"nmodes = {nmodes} must be between 1 and the number of DOFs ({n})")
    return K, M


def default_shift(K, M) -> float:
    """Negative starting shift ``-1e-9 trace(K) / trace(M)`` used by both solvers.

    Raises
    ------
    ModelError
        The mass matrix has a zero trace.
    """
    trace_m = float(np.abs(M.diagonal()).sum())
    trace_k = float(np.abs(K.diagonal()).sum())
    if trace_m <= 0.0:
        raise ModelError("mass matrix is zero: no eigenvalue problem to solve")
    scale = trace_k / trace_m if trace_k > 0.0 else 1.0
    return -DEFAULT_SHIFT_FACTOR * scale


def _shifted(K, M, mu: float):
    return (K - mu * M).tocsc() if mu != 0.0 else K.tocsc()


def _rayleigh_ritz(K, M, V: np.ndarray):
    """Eigenpairs of ``K`` and ``M`` projected on the columns of V, ascending, M-orthonormal."""
    Kr = V.T @ (K @ V)
    Mr = V.T @ (M @ V)
    theta, Q = _projected_eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T))
    return theta, V @ Q


def _projected_eigh(Ks: np.ndarray, Ms: np.ndarray, rank_tol: float = 1e-12):
    """Solve ``Ks q = theta Ms q`` (q x q) robustly.

    ``Ms`` is scaled to a unit diagonal, decomposed, and directions with relative Gram eigenvalue
    below ``rank_tol`` are dropped (linearly dependent iteration vectors).

    Returns
    -------
    theta : (r,) ascending, r <= q
    Q : (q, r), ``Q^T Ms Q = I``
    """
    d = np.sqrt(np.abs(np.diag(Ms)))
    d[d == 0.0] = 1.0
    Md = Ms / np.outer(d, d)
    Kd = Ks / np.outer(d, d)
    w, V = np.linalg.eigh(Md)
    keep = w > rank_tol * w.max()
    T = V[:, keep] / np.sqrt(w[keep])
    Kt = T.T @ Kd @ T
    theta, Z = np.linalg.eigh(0.5 * (Kt + Kt.T))
    return theta, (T @ Z) / d[:, None]


def _m_orthonormalise(X, MX, M, q, rng, Bl=None, MBl=None, drop_tol=1e-13):
    """M-orthonormal basis B (n, q) of the columns of X, M-orthogonal to Bl; with MB = M B.

    The columns are first projected out of the locked basis ``Bl`` (M-orthonormal, ``MBl = M Bl``)
    twice. Then Cholesky QR twice in the M inner product on column-scaled X (two GEMMs; valid
    up to cond(X) ~ 1e8, Yamamoto et al., ETNA 44 (2015) 306-326), accepted when the result is
    M-orthonormal to 1e-12. Otherwise classical Gram-Schmidt with one re-orthogonalisation
    ("twice is enough"; Giraud et al., Numer. Math. 101 (2005) 87-100), where a column whose
    M-norm falls below ``drop_tol`` of its original norm is dependent and replaced by a random
    vector.
    """
    n, k = X.shape
    nl = 0 if Bl is None else Bl.shape[1]
    X, MX = X.copy(), MX.copy()
    for _ in range(2 if nl else 0):
        c = MBl.T @ X
        X -= Bl @ c
        MX -= MBl @ c
    if k == q:
        d = np.sqrt(np.abs(np.einsum("ij,ij->j", X, MX)))
        if np.all(d > 0.0) and np.all(np.isfinite(d)):
            B, MB = X / d, MX / d
            try:
                for _ in range(2):
                    G = B.T @ MB
                    Linv = np.linalg.inv(np.linalg.cholesky(0.5 * (G + G.T)))
                    B = B @ Linv.T
                    MB = MB @ Linv.T
                ok = np.abs(B.T @ MB - np.eye(q)).max() < 1e-12
                if ok and nl:
                    ok = np.abs(MBl.T @ B).max() < 1e-12
                if ok:
                    return B, MB
            except (np.linalg.LinAlgError, ValueError):
                pass
    B = np.empty((n, nl + q))
    MB = np.empty((n, nl + q))
    if nl:
        B[:, :nl], MB[:, :nl] = Bl, MBl
    m = nl
    j = 0
    while m < nl + q:
        if j < k:
            x, mx = X[:, j].copy(), MX[:, j].copy()
        else:
            x = rng.uniform(-1.0, 1.0, n)
            mx = M @ x
        j += 1
        nrm0 = math.sqrt(max(float(x @ mx), 0.0))
        if nrm0 == 0.0:
            continue
        for _ in range(2):
            if m:
                c = MB[:, :m].T @ x
                x -= B[:, :m] @ c
                mx -= MB[:, :m] @ c
        nrm = math.sqrt(max(float(x @ mx), 0.0))
        if nrm <= drop_tol * nrm0:
            continue
        B[:, m] = x / nrm
        MB[:, m] = mx / nrm
        m += 1
        if j > k + 10 * q:
            raise ModelError("subspace iteration: cannot build an M-orthonormal basis "
                             "(mass matrix singular on the iteration space)")
    return B[:, nl:], MB[:, nl:]


def _dense_lowest(K, M, p: int):
    """(all eigenvalues ascending, the ``p`` lowest mass-normalised modes) of a tiny model by LAPACK's
    dense generalised solver."""
    import scipy.linalg as sla  # 50-75 ms to import: only tiny models take this path

    w, V = sla.eigh(K.toarray(), M.toarray())
    return w, _mass_normalise(M, V[:, :p])


def _mass_normalise(M, phi: np.ndarray) -> np.ndarray:
    norms = np.sqrt(np.einsum("ij,ij->j", phi, M @ phi))
    return phi / norms


#: backend that ``eigen_arpack(solver="auto")`` factorises ``K - sigma M`` with. cholespy (CHOLMOD
#: supernodal Cholesky, for a shift below the spectrum) is about 2-3x faster on the 14k-DOF hull,
#: but any change of backend moves that hull's second frequency by ~1.3e-10 relative: the
#: rounding of the double-precision Rayleigh quotient (eps * lambda_max / lambda ~ 6e-9 for the
#: suspension modes), which only the extended-precision projection of ``precise=True`` removes.
ARPACK_AUTO_SOLVER = "superlu"


def eigen_arpack(K, M, nmodes: int, shift: float | None = None, solver: str = "auto",
                 tol: float = 0.0, ncv: int | None = None, seed: int = 0, precise: bool = False):
    """Lowest ``nmodes`` eigenpairs by ARPACK Lanczos in shift-invert mode.

    ``OPinv = (K - shift M)^-1`` is a LinearOperator over :func:`hullvib.linalg.factorize`, so the
    factorisation backend is shared with the other solvers. BLAS is limited to one thread
    around ``eigsh`` (threadpoolctl): the Lanczos vectors are thin, threads only add overhead.
    When ``nmodes >= n - 1`` (ARPACK needs ``k < n - 1``) a dense solve is used instead.

    Parameters
    ----------
    K, M : (n, n) sparse symmetric
        Stiffness and mass; ``K`` may be singular (free-free model).
    nmodes : int
    shift : float, optional
        Spectral shift sigma (rad^2/s^2); default :func:`default_shift`.
    solver : str
        Factorisation backend, see :func:`hullvib.linalg.factorize`; ``"auto"`` means
        :data:`ARPACK_AUTO_SOLVER`. With a shift <= 0 (below the spectrum of a positive
        semi-definite ``K``) ``K - sigma M`` is positive definite and ``"cholespy"`` applies.
    tol : float
        ARPACK relative tolerance (0 = machine precision).
    ncv : int, optional
        Number of Lanczos vectors (default ``max(2 nmodes + 1, 20)``, or ``2 nmodes + 10`` with a
        Cholesky-only backend, whose cheaper solves favour fewer restarts; capped at n).
    seed : int
        Seed of the random start vector (reproducible results).
    precise : bool
        Form the final Rayleigh-Ritz projection ``V^T K V``, ``V^T M V`` in extended precision
        (``numpy.longdouble``), so that the eigenvalues no longer carry the rounding of ``K V``
        (relative ``eps |V|^T |K| |V| / lambda``); they then agree across backends to ~1e-12.

    Returns
    -------
    omega2 : (nmodes,) ascending eigenvalues omega^2 [rad^2/s^2]
    phi : (n, nmodes) mass-normalised mode shapes
    """
    K, M = _check_matrices(K, M, nmodes)
    n = K.shape[0]
    if nmodes >= n - 1:
        w, phi = _dense_lowest(K, M, nmodes)
        return w[:nmodes], phi
    sigma = default_shift(K, M) if shift is None else float(shift)
    name = ARPACK_AUTO_SOLVER if solver == "auto" else solver
    # a shift <= 0 lies below the spectrum of K >= 0: K - sigma M is positive definite
    fact = factorize(_shifted(K, M, sigma), solver=name, check_singular=False,
                     positive_definite=True if sigma <= 0.0 else None)
    v0 = np.random.default_rng(seed).uniform(-1.0, 1.0, n)
    if ncv is None:
        ncv = 2 * nmodes + 10 if fact.name in POSITIVE_DEFINITE_ONLY else max(2 * nmodes + 1, 20)
        ncv = min(n, ncv)
    with threadpool_limits(limits=1, user_api="blas"):
        import scipy.sparse.linalg as spla  # ARPACK (only this solver needs it)

        _, vecs = spla.eigsh(K, k=nmodes, M=M, sigma=sigma, which="LM", OPinv=fact.as_operator(),
                             tol=tol, ncv=ncv, v0=v0)
    if precise:
        return _rayleigh_ritz_extended(K, M, vecs)
    omega2, phi = _rayleigh_ritz(K, M, vecs)
    return omega2, phi


def _rayleigh_ritz_extended(K, M, V: np.ndarray):
    """:func:`_rayleigh_ritz` with ``V^T K V`` and ``V^T M V`` accumulated in ``numpy.longdouble``.

    The projected matrices are exact to ~1e-19 |V|^T |K| |V| on x86 (80-bit long double) before
    they are rounded once to double; the small q x q problem is then well conditioned.
    """
    Vl = V.astype(np.longdouble)
    Kr = np.asarray(Vl.T @ (K.astype(np.longdouble) @ Vl), dtype=float)
    Mr = np.asarray(Vl.T @ (M.astype(np.longdouble) @ Vl), dtype=float)
    theta, Q = _projected_eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T))
    return theta, V @ Q


def _bathe_start_vectors(K, M, q: int, rng: np.random.Generator) -> np.ndarray:
    """Starting block ``Y_1 = M X_1`` (n x q) after Bathe (FEP 2nd ed. sec. 11.6.3).

    Column 0 is the diagonal of M; columns 1..q-2 are unit vectors at the DOFs with the largest
    ``m_ii / k_ii``; the last column is random.
    """
    n = K.shape[0]
    mdiag = M.diagonal()
    kdiag = K.diagonal()
    Y = np.zeros((n, q))
    Y[:, 0] = mdiag if np.any(mdiag != 0.0) else 1.0
    nunit = max(q - 2, 0)
    if nunit:
        ratio = np.full(n, np.inf)
        np.divide(np.abs(mdiag), np.abs(kdiag), out=ratio, where=kdiag != 0.0)
        ratio[mdiag == 0.0] = 0.0
        dofs = np.argsort(-ratio, kind="stable")[:nunit]
        Y[dofs, 1 + np.arange(nunit)] = 1.0
    if q >= 2:
        Y[:, -1] = M @ rng.uniform(-1.0, 1.0, n)
    return Y


def eigen_subspace(K, M, nmodes: int, tol: float = 1e-8, shift: float | None = None,
                   max_iter: int = 200, solver: str = "auto", q: int | None = None, seed: int = 0,
                   accelerate: bool = True):
    """Lowest ``nmodes`` eigenpairs by Bathe's accelerated subspace iteration.

    Each iteration (Bathe, FEP 2nd ed. eq. 11.99-11.104, with shift mu)::

        (K - mu M) Xb = Y            # one block solve with the current factorisation
        B = M-orthonormal basis of Xb (classical Gram-Schmidt, twice)
        (B^T K B) Z = Z Lambda        # q x q Rayleigh-Ritz
        Y = (M B) Z

    The explicit M-orthonormalisation (instead of Bathe's ``Xb^T M Xb`` projection) keeps the
    iteration vectors independent when a root close to the shift dominates them by many orders
    of magnitude, as rigid-body roots do under a tiny negative shift. BLAS runs on one thread
    (threadpoolctl): the blocks are thin (q columns) and threads only add overhead.

    Convergence (shift-safe): for each of the first p Ritz values,
    ``|lam_k - lam_(k-1)| * max(1, r / (1 - r)) <= tol * max(|lam|, |lam - mu|)`` where
    ``r = ((lam - mu) / (lam_q - mu))^2`` is the predicted per-iteration error reduction; the
    ``|lam - mu|`` scale keeps the test meaningful for rigid-body roots (lam ~ 0). A (near-)zero
    root is also converged once its change is below its rounding level
    ``100 eps |x|^T |K| |x|`` (its value cannot be resolved further).

    Shifting (Bathe & Ramaswamy 1980): when the leading eigenvalues have converged, a new shift
    mu is placed midway between the last converged Ritz value and the next one (kept below
    ``(lam_1 + lam_q) / 2`` so that all wanted vectors still converge) and ``K - mu M`` is
    re-factorised if the predicted iterations saved are worth more than the cost of a
    factorisation (operation counts of the factors when the backend gives them, else measured
    times). Each new factorisation also gives a Sturm count, checked against the number
    of converged values below mu. The leading converged vectors are locked: they stay in the
    Rayleigh-Ritz basis but are no longer iterated, which saves their solves.

    Parameters
    ----------
    K, M : (n, n) sparse symmetric
    nmodes : int
        p, number of wanted modes.
    tol : float
        Relative eigenvalue tolerance.
    shift : float, optional
        Initial shift (default :func:`default_shift`, negative, so free-free models work).
    max_iter : int
    solver : str
        Factorisation backend.
    q : int, optional
        Subspace size, default ``min(2p, p + 8)`` (capped at n).
    seed : int
        Seed of the random starting vector.
    accelerate : bool
        Allow shifting (False: keep the initial shift throughout).

    Returns
    -------
    omega2 : (p,) ascending
    phi : (n, p) mass-normalised
    info : dict
        ``iterations``, ``shifts`` (list of the shifts used), ``factorizations``, ``converged``
        (bool), ``sturm_mismatch`` (list of (mu, count, expected) where a shift's Sturm count
        disagreed), ``q``.
    """
    with threadpool_limits(limits=1, user_api="blas"):
        return _eigen_subspace(K, M, nmodes, tol, shift, max_iter, solver, q, seed, accelerate)


def _eigen_subspace(K, M, nmodes, tol, shift, max_iter, solver, q, seed, accelerate):
    K, M = _check_matrices(K, M, nmodes)
    n = K.shape[0]
    p = nmodes
    if q is None:
        q = min(2 * p, p + 8)
    q = int(min(max(q, p), n))
    rng = np.random.default_rng(seed)
    mu = default_shift(K, M) if shift is None else float(shift)

    t0 = time.perf_counter()
    fact = factorize(_shifted(K, M, mu), solver=solver, check_singular=False,
                     positive_definite=None if mu <= 0.0 else False)
    t_fact = time.perf_counter() - t0
    shifts = [mu]
    sturm_mismatch = []
    absK = abs(K)
    Y = _bathe_start_vectors(K, M, q, rng)
    X = MX = np.empty((n, 0))
    nlock = 0
    lam_old = None
    converged = False
    it = 0
    for it in range(1, max_iter + 1):
        t_it = time.perf_counter()
        Xa = fact.solve(Y[:, nlock:])
        Ba, MBa = _m_orthonormalise(Xa, M @ Xa, M, q - nlock, rng, X[:, :nlock], MX[:, :nlock])
        B = np.hstack([X[:, :nlock], Ba])
        MB = np.hstack([MX[:, :nlock], MBa])
        Kp = B.T @ (K @ B)
        lam, Z = np.linalg.eigh(0.5 * (Kp + Kp.T))
        X, MX = B @ Z, MB @ Z
        Y = MX
        t_iter = time.perf_counter() - t_it
        if q == n:  # the subspace is the whole space: Rayleigh-Ritz is exact
            converged = True
            break
        if lam_old is not None:
            err = _relative_errors(lam, lam_old, mu, p)
            conv = err <= tol
            tiny = np.flatnonzero(~conv & (np.abs(lam[:p]) < 1e-4 * abs(lam[-1] - mu)))
            if tiny.size:  # (near-)zero roots: converged once the change is at rounding level
                At = np.abs(X[:, tiny])
                noise = 100.0 * np.finfo(float).eps * np.einsum("ij,ij->j", At, absK @ At)
                conv[tiny] = np.abs(lam[tiny] - lam_old[tiny]) <= noise
            conv[:nlock] = True  # locked vectors are no longer iterated: keep them converged
            err[:nlock] = 0.0
            if conv.all():
                converged = True
                break
            # lock the leading converged vectors: no more solves for them (their Ritz values
            # are still refined by every Rayleigh-Ritz step)
            nlock = int(np.argmin(conv))
            counts = fact.operation_counts()
            if counts is not None:  # deterministic cost model: factorisation vs q - nlock solves
                c_fact = counts[0]
                c_iter = counts[1] * (q - nlock) + 6.0 * n * q * q + 2.0 * K.nnz * q
            else:
                c_fact, c_iter = t_fact, t_iter
            new_mu = _choose_shift(lam, err, conv, mu, tol, p, c_fact, c_iter) if accelerate else None
            if new_mu is not None:
                t0 = time.perf_counter()
                try:
                    new_fact = factorize(_shifted(K, M, new_mu), solver=solver, check_singular=False,
                                         positive_definite=False)  # a shift inside the spectrum
                except ModelError:  # the shift hit an eigenvalue exactly
                    new_fact = None
                if new_fact is not None:
                    fact, mu = new_fact, new_mu
                    t_fact = time.perf_counter() - t0
                    shifts.append(mu)
                    count = fact.negative_pivot_count()
                    expected = int(np.count_nonzero(lam[:p][conv] < mu))
                    if count is not None and count != expected:
                        sturm_mismatch.append((mu, count, expected))
                        log.warning("subspace iteration: %d eigenvalues below shift %.6g but %d "
                                    "converged there", count, mu, expected)
        lam_old = lam
    if not converged:
        log.warning("subspace iteration did not converge in %d iterations (tol %.1e)", max_iter, tol)
    phi = X[:, :p]
    info = {"iterations": it, "shifts": shifts, "factorizations": len(shifts),
            "converged": bool(converged), "sturm_mismatch": sturm_mismatch, "q": q}
    return lam[:p].copy(), phi, info


def _relative_errors(lam, lam_old, mu, p):
    """Shift-safe, rate-aware relative eigenvalue error estimate of the first p Ritz values."""
    dl = np.abs(lam[:p] - lam_old[:p])
    scale = np.maximum(np.abs(lam[:p]), np.abs(lam[:p] - mu))
    scale[scale == 0.0] = 1.0
    r = _rates(lam, mu, p)
    return dl * np.maximum(1.0, r / (1.0 - r)) / scale


def _rates(lam, mu, p, mu_new=None):
    """Predicted per-iteration eigenvalue error reduction ((lam_i - mu) / (lam_q - mu))^2."""
    m = mu if mu_new is None else mu_new
    far = abs(lam[-1] - m)
    r = (np.abs(lam[:p] - m) / far) ** 2 if far > 0 else np.ones(p)
    return np.clip(r, 1e-300, 1.0 - 1e-12)


def _choose_shift(lam, err, conv, mu, tol, p, t_fact, t_iter):
    """New shift (Bathe & Ramaswamy 1980) or None when shifting does not pay off."""
    lead = int(np.argmin(conv)) if not conv.all() else p  # number of leading converged values
    if lead == 0:
        return None
    # midway between a converged value and the next one, skipping (near-)repeated roots
    j = lead - 1
    while j >= 0 and lam[j + 1] - lam[j] <= 1e-3 * max(abs(lam[j + 1]), abs(lam[j])):
        j -= 1
    if j < 0:
        return None
    new_mu = 0.5 * (lam[j] + lam[j + 1])
    new_mu = min(new_mu, lam[0] + 0.45 * (lam[-1] - lam[0]))
    if new_mu <= mu + 1e-3 * abs(lam[j + 1] - mu):
        return None

    def iterations(m):
        r = _rates(lam, mu, p, mu_new=m)[~conv]
        e = err[~conv]
        return float(np.max(np.log(tol / np.maximum(e, tol)) / np.log(r)))

    n_old, n_new = iterations(mu), iterations(new_mu)
    if not math.isfinite(n_old):
        return new_mu
    if t_fact + n_new * t_iter < 0.8 * n_old * t_iter:
        return new_mu
    return None


def _hz(omega2: float) -> float:
    return math.sqrt(max(omega2, 0.0)) / (2.0 * math.pi)


def sturm_check(K, M, omega2, solver: str = "auto", rel_gap: float = 1e-6, locate: bool = True) -> dict:
    """Check that no eigenvalue is missing below the highest reported one.

    Counts the negative pivots of ``K - sigma M`` with ``sigma = omega2[-1] (1 + rel_gap) + eps0``
    (``eps0 = rel_gap * max(|omega2|)``, plus ``1e-12 trace(K)/trace(M)`` so that rigid-body
    roots computed as tiny numbers of either sign fall below it). By the Sturm sequence property
    (Bathe, FEP 2nd ed. sec. 8.2.5) this is the number of eigenvalues below sigma. When the
    count exceeds the number reported, the gap is located by bisection over the reported values
    (one extra factorisation per step, about log2(n) of them).

    Parameters
    ----------
    K, M : (n, n) sparse symmetric
    omega2 : (p,) reported eigenvalues [rad^2/s^2], ascending
    solver : str
    rel_gap : float
    locate : bool
        Locate the first missing mode when the count disagrees.

    Returns
    -------
    dict
        ``sigma_hz``, ``count_below``, ``reported``, ``ok`` (bool), ``message`` (str) and, when a
        gap was located, ``missing_between_hz`` = (low, high).
    """
    K = sp.csr_matrix(K, dtype=float)
    M = sp.csr_matrix(M, dtype=float)
    lam = np.sort(np.asarray(omega2, dtype=float))
    if lam.size == 0:
        raise ValueError("sturm_check needs at least one reported eigenvalue")
    trace_m = float(np.abs(M.diagonal()).sum())
    trace_k = float(np.abs(K.diagonal()).sum())
    eps0 = rel_gap * float(np.max(np.abs(lam))) + 1e-12 * (trace_k / trace_m if trace_m > 0 else 1.0)

    def above(x):
        return x + rel_gap * abs(x) + eps0

    def count(x):
        for attempt in range(3):
            try:
                return negative_eigenvalue_count(_shifted(K, M, x), solver=solver)
            except np.linalg.LinAlgError:  # shift hit an eigenvalue exactly: move it a little
                x = x + (10.0 ** attempt) * rel_gap * max(abs(x), eps0)
        raise np.linalg.LinAlgError(f"Sturm count failed near shift {x:.6g}")

    sigma = above(lam[-1])
    n_below = count(sigma)
    reported = int(lam.size)
    result = {"sigma_hz": _hz(sigma), "count_below": int(n_below), "reported": reported,
              "ok": n_below == reported}
    if n_below == reported:
        result["message"] = (f"Sturm check: {n_below} eigenvalues below {_hz(sigma):.6g} Hz, "
                             f"{reported} reported: complete")
        return result
    if n_below < reported:
        result["message"] = (f"Sturm check: {n_below} eigenvalues below {_hz(sigma):.6g} Hz but "
                             f"{reported} reported: some reported values are spurious or repeated")
        return result
    head = (f"Sturm check: {n_below} eigenvalues below {_hz(sigma):.6g} Hz but {reported} "
            f"reported: ")
    if not locate:
        result["message"] = head + f"{n_below - reported} mode(s) missing below {_hz(sigma):.6g} Hz"
        return result
    # smallest i with count(above(lam[i])) > i + 1: a mode is missing between lam[i-1] and lam[i]
    lo, hi = -1, reported - 1  # invariant: no deficit at lo (lo = -1: none), deficit at hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if count(above(lam[mid])) > mid + 1:
            hi = mid
        else:
            lo = mid
    if hi == 0:
        low_hz, high_hz = 0.0, _hz(lam[0])
        where = f"a mode is missing below {high_hz:.6g} Hz (the lowest reported)"
    else:
        low_hz, high_hz = _hz(lam[hi - 1]), _hz(lam[hi])
        where = (f"a mode is missing between {low_hz:.6g} and {high_hz:.6g} Hz "
                 f"(reported modes {hi} and {hi + 1}, 1-based)")
    result["missing_between_hz"] = (low_hz, high_hz)
    result["message"] = head + where
    return result




# ------------------------------------------------------------------ block shifted Lanczos with Sturm counts
#: relative residual at which the Ritz pairs of the first (low) shift are taken as good enough to
#: place the upper shift; the pairs not yet at ``tol`` are then finished at the upper shift, where
#: the modes at the top of the band (the slow ones at the low shift) converge fast
MOVE_TOL = 1e-4

#: runs at the upper shift, each deflated against all modes found before (repeated eigenvalues)
MAX_UPPER_RUNS = 4

#: relative residual ``||Op y - theta y||_M / |theta|`` of a converged Ritz pair (SLEPc's default
#: tolerance). The eigenvalue's error is of the order of the residual's square over the relative gap
#: (Kato-Temple inequality), the vector's angle of the residual over the gap: on the tracked hull,
#: whose torsion-bar modes lie within 1e-4 of one another, the 25 frequencies moved by at most
#: 2.0e-13 against a 1e-10 tolerance and every vector's M-overlap with the 1e-10 one was 1 to nine
#: digits, for 204 solves instead of 228 (docs/performance.md)
LANCZOS_TOL = 1e-8


def _cholesky_qr(W: np.ndarray, MW: np.ndarray, G: np.ndarray | None = None, Q_out: np.ndarray | None = None,
                 MQ_out: np.ndarray | None = None):
    """M-orthonormal ``Q``, ``MQ`` and the upper triangular ``R`` of ``W = Q R`` by Cholesky QR twice,
    or None if W is (numerically) rank deficient (Yamamoto et al., ETNA 44 (2015) 306-326).

    ``G = W^T M W`` may be given. Both sweeps' triangular factors (with the column scaling of each) are
    multiplied on the b x b level and applied to W and M W once; the second sweep's Gram matrix is
    ``Q_1^T M W L_1^-T``, which carries the rounding of ``Q_1``. ``Q_out``, ``MQ_out``: column-major
    arrays shaped like W (not W's or MW's memory) to hold Q and MQ.
    """
    b = W.shape[1]
    eye = np.eye(b)
    try:
        if G is None:
            G = W.T @ MW
        Rinv = eye
        Q = W
        for sweep in range(2):
            d = np.sqrt(np.abs(np.diag(G)))
            if not (np.all(d > 0.0) and np.all(np.isfinite(d))):
                return None
            L = np.linalg.cholesky(0.5 * (G + G.T) / np.outer(d, d))
            if np.diag(L).min() < 1e-7 * np.diag(L).max():
                return None
            step_inv = np.linalg.inv(L).T / d[:, None]   # D^-1 L^-T
            Rinv = Rinv @ step_inv
            if sweep == 0:
                Q = _gemm(W, Rinv, Q_out)
                G = (Q.T @ MW) @ Rinv
        Q = _gemm(W, Rinv, Q_out)
        MQ = _gemm(MW, Rinv, MQ_out)
    except (np.linalg.LinAlgError, ValueError):
        return None
    return Q, MQ, np.linalg.inv(Rinv)


class _PhaseClock:
    """Wall and CPU seconds (``time.process_time``: all threads of the process) per named phase."""

    def __init__(self):
        self.seconds: dict[str, list[float]] = {}
        self._open: dict[str, tuple[float, float]] = {}

    def start(self, name: str) -> None:
        self._open[name] = (time.perf_counter(), time.process_time())

    def stop(self, name: str) -> None:
        w0, c0 = self._open.pop(name)
        acc = self.seconds.setdefault(name, [0.0, 0.0])
        acc[0] += time.perf_counter() - w0
        acc[1] += time.process_time() - c0

    def __call__(self, name: str):
        clock = self

        class _Span:
            def __enter__(self):
                clock.start(name)

            def __exit__(self, *exc):
                clock.stop(name)
                return False

        return _Span()

    def merge(self, other: "_PhaseClock") -> None:
        for name, (w, c) in other.seconds.items():
            acc = self.seconds.setdefault(name, [0.0, 0.0])
            acc[0] += w
            acc[1] += c


class _LanczosRun:
    """Block Lanczos for ``Op = (K - sigma M)^-1 M`` (self-adjoint in the M inner product) with full
    re-orthogonalisation, deflated against ``locked`` (M-orthonormal) vectors.

    With the basis ``Q`` (M-orthonormal) the projection ``T = Q^T M Op Q`` is formed column block by
    column block; its eigenpairs ``(theta, s)`` give Ritz pairs ``(sigma + 1/theta, Q s)`` whose
    residual ``||Op y - theta y||_M`` is ``||R_j s_j||``, ``R_j`` the last block's coefficient on
    the next block (Golub & Van Loan, *Matrix Computations*, 4th ed., sec. 10.3.6; Grimes, Lewis &
    Simon, SIAM J. Matrix Anal. Appl. 15 (1994) 228-272).

    Each step takes the three-term recurrence's coefficients on the newest two blocks first, then
    one re-orthogonalisation pass against the whole basis in the M inner product, ``W -= Q (Q^T M W)``
    (a second pass only when that pass cancels more than 30 % of a column: "twice is enough",
    Giraud et al., Numer. Math. 101 (2005) 87-100). The basis is stored once, ``M Q`` is not: the
    products with ``M`` are taken of the new block only.
    """

    def __init__(self, M, M_times, fact, V0, locked, max_basis, rng, storage=None):
        n = M.shape[0]
        self.M, self.fact, self.rng = M, fact, rng
        #: ``M @ X`` for blocks (:class:`hullvib.linalg.BlockProduct`, set up once per solve)
        self.M_times = M_times
        self.nl = nl = 0 if locked is None else locked.shape[1]
        self.b = b = V0.shape[1]
        cap = nl + max_basis + b
        # column-major: every block of columns is one contiguous array (solves, GEMMs). ``storage``
        # (an earlier run's basis, no longer needed) is reused when it is large enough, and each step
        # works in the same three n x b arrays: memory touched for the first time costs far more
        # than memory in use (docs/performance.md, "Memory reused")
        fits = storage is not None and storage.shape[0] == n and storage.shape[1] >= cap and storage.flags.f_contiguous
        self.Q = (storage if fits else np.empty((n, cap), order="F"))[:, :cap]
        self._W = np.empty((n, b), order="F")      # Op applied to the newest block
        self._MW = np.empty((n, b), order="F")     # M times it
        self._QH = np.empty((n, b), order="F")     # a product Q H that is subtracted from it
        Mlocked = None
        if nl:
            self.Q[:, :nl] = locked
            Mlocked = self.M_times(locked)
        Q0, MQ0 = _m_orthonormalise(V0, self.M_times(V0), M, b, rng, locked, Mlocked)
        del Mlocked
        self.Q[:, nl:nl + b] = Q0
        self.MQj = np.array(MQ0, order="F")  # M times the newest block (overwritten by each step)
        self.m = 0                           # Lanczos vectors whose image Op q has been taken
        self.T = np.zeros((max_basis + b, max_basis + b))
        self.R = np.zeros((b, b))
        self.max_basis = max_basis
        self.solves = 0
        self.clock = _PhaseClock()

    @property
    def full(self) -> bool:
        return self.m + self.b > self.max_basis

    def _reorthogonalise(self, W, MW, top):
        """One pass ``W -= Q (Q^T M W)`` against the first ``top`` basis columns; returns (W, Q^T M W)."""
        Q = self.Q[:, :top]
        H = Q.T @ MW
        return _gemm_update(W, Q, H, self._QH), H

    def step(self):
        """Apply Op to the newest block, orthogonalise, append the next block."""
        nl, m, b = self.nl, self.m, self.b
        j0 = nl + m
        top = j0 + b                         # columns in the basis (locked + Lanczos)
        M, M_times = self.M, self.M_times
        with self.clock("solves"):
            W = self.fact.solve_columns(self.MQj, out=self._W)
        self.solves += b
        self.clock.start("orthogonalisation")
        # three-term recurrence: the coefficients on the newest block and on the one before
        A = self.MQj.T @ W
        A = 0.5 * (A + A.T)
        W = _gemm_update(W, self.Q[:, j0:top], A, self._QH)
        if m:
            W = _gemm_update(W, self.Q[:, j0 - b:j0], self.R.T, self._QH)
        MW = M_times(W, out=self._MW)
        G0 = W.T @ MW
        W, H = self._reorthogonalise(W, MW, top)
        # Gram matrix after the pass, W^T M W - H^T H (Q M-orthonormal): a column that lost more than
        # half its M-norm squared (0.7 of the norm) gets a second pass ("twice is enough")
        G1 = G0 - H.T @ H
        if np.any(np.diag(G1) < 0.49 * np.diag(G0)):
            MW = M_times(W, out=self._MW)
            W, H2 = self._reorthogonalise(W, MW, top)
            H += H2
        MW = M_times(W, out=self._MW)
        # the block column of T (the locked rows are dropped: Op is deflated against them)
        Hl = H[nl:, :]
        Hl[m:m + b] += A
        if m:
            Hl[m - b:m] += self.R.T
        self.T[:m + b, m:m + b] = Hl
        self.T[m:m + b, :m + b] = Hl.T
        room = m + 2 * b <= self.max_basis
        # the next block goes straight into its columns of the basis, and M times it into the array
        # that held M times the newest block (which the solve and the recurrence have used)
        Q_next = self.Q[:, top:top + b] if room else None
        qr = _cholesky_qr(W, MW, Q_out=Q_next, MQ_out=self.MQj)
        if qr is None:
            Qb = self.Q[:, :top]
            Qn, MQn = _m_orthonormalise(W, MW, M, b, self.rng, Qb, M_times(Qb))
            self.R = MQn.T @ W
        else:
            Qn, MQn, self.R = qr             # Op Q_j = ... + Q_(j+1) R
        if room:
            if Qn is not Q_next:
                self.Q[:, top:top + b] = Qn
            if MQn is not self.MQj:
                self.MQj[...] = MQn
            self.T[m + b:m + 2 * b, m:m + b] = self.R
            self.T[m:m + b, m + b:m + 2 * b] = self.R.T
        self.m = m + b
        self.clock.stop("orthogonalisation")

    def ritz(self):
        """(theta ascending, S, residual norms) of the current projection."""
        m, b = self.m, self.b
        with self.clock("orthogonalisation"):
            T = self.T[:m, :m]
            theta, S = np.linalg.eigh(0.5 * (T + T.T))
            res = np.linalg.norm(self.R @ S[m - b:m, :], axis=0)
        return theta, S, res

    def vectors(self, S):
        return self.Q[:, self.nl:self.nl + self.m] @ S


def _gemm_update(W: np.ndarray, Q: np.ndarray, H: np.ndarray, work: np.ndarray) -> np.ndarray:
    """``W - Q H`` in place (``work``: an array of W's shape and layout to hold ``Q H``)."""
    return np.subtract(W, np.matmul(Q, H, out=work), out=W)


def _gemm(W: np.ndarray, S: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``W S`` for a thin W, column-major (into ``out`` when given: a column-major float array of the
    result's shape that is not W's memory)."""
    if out is not None:
        return np.matmul(W, S, out=out)
    return np.asfortranarray(W @ S)


def _lanczos_block_size(p: int, n: int) -> int:
    return int(max(1, min(n // 4, max(4, min(12, (p + 1) // 2)))))


def eigen_lanczos(K, M, nmodes: int, shift: float | None = None, solver: str = "auto", tol: float = LANCZOS_TOL,
                  block: int | None = None, max_basis: int | None = None, seed: int = 0,
                  precise: bool = False, move_tol: float = MOVE_TOL, rel_gap: float = 1e-6, sturm: bool = True,
                  factor=None):
    """Lowest ``nmodes`` eigenpairs by block shift-invert Lanczos with the Sturm check from its own factors.

    After Grimes, Lewis & Simon (SIAM J. Matrix Anal. Appl. 15 (1994) 228-272):

    1. ``K - sigma_1 M`` is factorised at the starting shift (default :func:`default_shift`, below the
       spectrum; with PARDISO as an ``L D L^T``, like the upper shift) and block Lanczos runs until
       every wanted Ritz pair has a relative residual below ``move_tol``; the pairs already at
       ``tol`` are locked.
    2. The second shift ``sigma_2`` is placed just above the highest wanted Ritz value (Ritz values
       bound the eigenvalues from above, so all wanted eigenvalues lie below it) and factorised with
       an ``L D L^T`` (PARDISO: the first factor's ordering and symbolic analysis). Its
       inertia is the number ``c`` of eigenvalues below ``sigma_2`` (Sturm sequence property).
    3. Block Lanczos at ``sigma_2``, deflated against the locked vectors and started from the
       unfinished ones, converges the ``c - locked`` eigenvalues below ``sigma_2`` that are still
       wanted (they lie nearest ``sigma_2``, where shift-invert separates them fastest). Missing modes
       show up here as extra negative Ritz values and are computed too.
    4. Rayleigh-Ritz with ``K`` and ``M`` on all converged vectors (in long double with ``precise``).

    The modes are complete when the ``c`` eigenvalues below ``sigma_2`` have all been found; the
    lowest ``nmodes`` are returned. BLAS runs on one thread (thin blocks, shared cores).

    Parameters
    ----------
    K, M : (n, n) sparse symmetric
        ``M`` may be a :class:`hullvib.linalg.SparsePlusLowRank` ``S + W W^T`` (distributed masses):
        the shifts then factorise ``K - sigma S`` and apply the low-rank update
        (:class:`hullvib.linalg.LowRankShiftedFactorization`), which also gives the inertia.
    nmodes : int
    shift : float, optional
        Starting shift sigma_1 [rad^2/s^2].
    solver : str
        Factorisation backend (:func:`hullvib.linalg.factorize`); the upper shift needs an
        ``L D L^T`` (inertia): a Cholesky-only backend gives way there.
    tol : float
        Relative residual ``||Op y - theta y||_M <= tol |theta|`` of a converged pair.
    block : int, optional
        Block size (default ``min(12, (nmodes + 1) // 2)``, at least 4).
    max_basis : int, optional
        Lanczos vectors per shift (default ``max(6 nmodes, 120)``, capped at n).
    seed : int
    precise : bool
        Final Rayleigh-Ritz in extended precision (see :func:`eigen_arpack`).
    move_tol : float
        Relative residual of all wanted pairs at which the upper shift is placed.
    rel_gap : float
        ``sigma_2 = lambda_p (1 + rel_gap) + rel_gap max|lambda| + 1e-12 trace(K)/trace(M)``.
    sturm : bool
        False: no completeness check wanted (e.g. the modes of a reduction basis). The run at the
        starting shift goes on until every wanted pair is at ``tol`` and the modes are returned
        from it, with no upper shift (``info["sturm_check"]`` is None); if its basis fills up
        first, the upper shift is used as usual.
    factor : object with ``solve``, optional
        A factorisation of ``K - shift M`` the caller already has (``shift`` given), used for the
        starting shift instead of a new one (e.g. ``K`` itself with ``shift = 0`` when ``K`` is
        positive definite).

    Returns
    -------
    omega2 : (nmodes,) ascending
    phi : (n, nmodes) mass-normalised
    info : dict
        ``shifts``, ``factorizations``, ``solves``, ``basis`` (Lanczos vectors per shift), ``backend``,
        ``phases_s`` ([wall, CPU] seconds of: ``pencil``, ``factor_low_shift``, ``factor_upper_shift``,
        ``solves``, ``orthogonalisation`` (with the Ritz steps), ``rayleigh_ritz``; ``analysis_wall``: the
        ordering and symbolic analysis inside the first factorisation) and ``sturm_check`` (the fields of :func:`sturm_check`: ``sigma_hz``, ``count_below``,
        ``reported``, ``ok``, ``message``).
    """
    K, M = _check_matrices(K, M, nmodes, keep_low_rank=True)
    if factor is not None and shift is None:
        raise ValueError("a given factor needs the shift it was made at")
    n = K.shape[0]
    p = nmodes
    if n <= 4 * p + 20 or nmodes >= n - 1:  # tiny model: dense, then the count at the upper shift
        M = M.tocsr()
        w, phi = _dense_lowest(K, M, p)
        omega2 = w[:p]
        sigma2 = _upper_shift(K, M, omega2, rel_gap)
        fact = factorize(_shifted(K, M, sigma2), solver=solver, check_singular=False, positive_definite=False)
        info = {"shifts": [sigma2], "factorizations": 1, "solves": 0, "basis": [], "backend": fact.name}
        info["sturm_check"] = _sturm_result(fact.negative_pivot_count(), omega2, sigma2, int(np.sum(w < sigma2)))
        return omega2, phi, info
    with threadpool_limits(limits=1, user_api="blas"):
        return _eigen_lanczos(K, M, p, shift, solver, tol, block, max_basis, seed, precise,
                              move_tol if sturm else tol, rel_gap, sturm, factor)


def _low_rank_of(fact) -> int:
    """Rank of the mass update a factor applies (0 for a factor of the assembled pencil)."""
    return fact.rank if isinstance(fact, LowRankShiftedFactorization) else 0


def _upper_shift(K, M, omega2, rel_gap):
    trace_m = float(np.abs(M.diagonal()).sum())
    trace_k = float(np.abs(K.diagonal()).sum())
    lam = np.asarray(omega2, dtype=float)
    eps0 = rel_gap * float(np.max(np.abs(lam))) + 1e-12 * (trace_k / trace_m if trace_m > 0 else 1.0)
    top = float(lam.max())
    return top + rel_gap * abs(top) + eps0


def _sturm_result(count, omega2, sigma, found_below) -> dict:
    """The fields of :func:`sturm_check` for a count ``count`` of eigenvalues below ``sigma``, of which
    ``found_below`` were computed and the lowest ``len(omega2)`` reported."""
    reported = int(len(omega2))
    res = {"sigma_hz": _hz(sigma), "count_below": None if count is None else int(count), "reported": reported}
    if count is None:
        res["ok"] = None
        res["message"] = (f"Sturm check: the factor at {_hz(sigma):.6g} Hz gave no inertia "
                          "(off-diagonal pivots); completeness not proven")
        return res
    res["ok"] = bool(found_below == count and reported <= count)
    if res["ok"]:
        extra = "" if count == reported else f" (all {count} found, the lowest {reported} reported)"
        res["message"] = (f"Sturm check: {count} eigenvalues below {_hz(sigma):.6g} Hz, {reported} reported"
                          f"{extra}: complete")
    elif found_below < count:
        res["message"] = (f"Sturm check: {count} eigenvalues below {_hz(sigma):.6g} Hz but {found_below} found: "
                          f"{count - found_below} mode(s) missing below {_hz(sigma):.6g} Hz")
    else:
        res["message"] = (f"Sturm check: {count} eigenvalues below {_hz(sigma):.6g} Hz but {found_below} "
                          "found there: some computed values are spurious or repeated")
    return res


def _eigen_lanczos(K, M, p, shift, solver, tol, block, max_basis, seed, precise, move_tol, rel_gap, sturm=True,
                   factor=None):
    n = K.shape[0]
    rng = np.random.default_rng(seed)
    b = int(block) if block else _lanczos_block_size(p, n)
    max_basis = int(min(n - b, max_basis or max(10 * p, 200)))
    sigma1 = default_shift(K, M) if shift is None else float(shift)
    if solver == "auto" and "pardiso" in available_solvers():
        solver = "pardiso"  # one ordering and symbolic analysis for both shifts, block solves
    clock = _PhaseClock()
    with clock("pencil"):
        pencil = ShiftedPencil(K, M)
    # PARDISO with the Sturm check: the low shift gets an L D L^T like the upper one, whose factorisation
    # then reuses its symbolic analysis (phase 22 only); a Cholesky factor hands on its ordering only.
    # 146k-DOF hull: 7.8-8.2 s against 8.4-8.9 s for the whole solve (docs/performance.md)
    low_positive_definite = True if sigma1 <= 0.0 and not (solver == "pardiso" and sturm) else None
    with clock("factor_low_shift"):
        fact = factor if factor is not None else factorize_shifted(
            pencil, sigma1, solver=solver, positive_definite=low_positive_definite)
    analysis = getattr(fact, "analysis_seconds", None)
    backends = [fact.name]
    # --- run A at the low shift: until all p wanted pairs are within move_tol
    # the basis storage has room for the locked modes too: the runs at the upper shift reuse it
    storage = np.empty((n, max_basis + b + p), order="F")
    M_times = BlockProduct(M)
    run = _LanczosRun(M, M_times, fact, rng.uniform(-1.0, 1.0, (n, b)), None, max_basis, rng, storage)
    basis = []
    while True:
        run.step()
        theta, S, res = run.ritz()
        if run.m < p:
            continue
        order = np.argsort(-np.abs(theta))[:p]          # nearest sigma_1
        rel = res[order] / np.abs(theta[order])
        if np.all(rel <= move_tol) or run.full:
            break
    basis.append(run.m)
    solves = run.solves
    clock.merge(run.clock)
    clock.start("rayleigh_ritz")
    Y = run.vectors(S[:, order])
    lam_a = sigma1 + 1.0 / theta[order]
    done = rel <= tol
    if not sturm and np.all(done):  # every wanted pair converged at the first shift
        omega2, phi = (_rayleigh_ritz_extended if precise else _rayleigh_ritz)(K, M, Y)
        clock.stop("rayleigh_ritz")
        phases = {name: [round(w, 4), round(c, 4)] for name, (w, c) in clock.seconds.items()}
        return omega2[:p], phi[:, :p], {"shifts": [sigma1], "factorizations": 1, "solves": int(solves),
                                        "basis": basis, "upper_runs": 0, "backend": backends,
                                        "phases_s": phases, "sturm_check": None}
    # Rayleigh-Ritz on K, M: the Ritz values bound the eigenvalues from above
    lam_rr, _ = _rayleigh_ritz(K, M, Y)
    clock.stop("rayleigh_ritz")
    sigma2 = _upper_shift(K, M, [lam_rr.max(), lam_a.max()], rel_gap)
    locked = _mass_normalise(M, Y[:, done])
    unfinished = Y[:, ~done]
    del run
    # --- the upper shift: L D L^T, inertia
    count = None
    clock.start("factor_upper_shift")
    for attempt in range(3):
        try:
            # a Cholesky-only backend cannot give the inertia: "auto" picks the next one
            solver2 = "auto" if fact.name in POSITIVE_DEFINITE_ONLY else fact.name
            # a caller's factor stays the caller's (its handle is not taken over)
            fact = factorize_shifted(pencil, sigma2, solver=solver2, positive_definite=False,
                                     previous=fact if factor is None else None)
            count = fact.negative_pivot_count()
            break
        except ModelError:  # the shift hit an eigenvalue: move it a little
            sigma2 += (10.0 ** attempt) * rel_gap * abs(sigma2)
    clock.stop("factor_upper_shift")
    backends.append(fact.name)
    if count is None:  # no inertia from this factor: finish as well as possible, report it
        count_wanted = p
    else:
        count_wanted = int(count)
    # --- run B at the upper shift: the eigenvalues below sigma_2 not locked yet. Block Krylov
    # spaces hold at most ``block`` copies of a repeated eigenvalue, so while the count shows more
    # than have been found, run again deflated against all found ("add modes")
    vecs = [locked]
    start = unfinished
    for _ in range(MAX_UPPER_RUNS):
        found = np.hstack(vecs)
        need = count_wanted - found.shape[1]
        if need <= 0:
            break
        # start block: the unfinished vectors of the low shift, topped up with random ones
        V0 = start[:, :max(b, need)]
        if V0.shape[1] < b:
            V0 = np.hstack([V0, rng.uniform(-1.0, 1.0, (n, b - V0.shape[1]))])
        bmax = int(min(n - found.shape[1] - V0.shape[1], max_basis))
        if bmax < V0.shape[1]:
            break
        run = _LanczosRun(M, M_times, fact, V0, found, bmax, rng, storage)
        while True:
            run.step()
            theta, S, res = run.ritz()
            neg = np.flatnonzero(theta < 0.0)[:need]    # most negative first: nearest below sigma_2
            if neg.size == need and np.all(res[neg] <= tol * np.abs(theta[neg])):
                break
            if run.full:
                break
        basis.append(run.m)
        solves += run.solves
        clock.merge(run.clock)
        conv = neg[res[neg] <= tol * np.abs(theta[neg])]
        if conv.size == 0:
            break
        vecs.append(run.vectors(S[:, conv]))
        start = np.empty((n, 0))
        del run
    del storage  # the basis is not needed for the final Rayleigh-Ritz step (a lower peak of memory)
    with clock("rayleigh_ritz"):
        Y = np.hstack(vecs)
        omega2, phi = (_rayleigh_ritz_extended if precise else _rayleigh_ritz)(K, M, Y)
    found_below = int(np.count_nonzero(omega2 < sigma2))
    phases = {name: [round(w, 4), round(c, 4)] for name, (w, c) in clock.seconds.items()}
    if analysis is not None:
        phases["analysis_wall"] = round(analysis, 4)  # ordering + symbolic, inside factor_low_shift
    info = {"shifts": [sigma1, sigma2], "factorizations": 2, "solves": int(solves), "basis": basis,
            "upper_runs": len(basis) - 1,
            "backend": backends, "phases_s": phases, "low_rank_mass": _low_rank_of(fact)}
    info["sturm_check"] = _sturm_result(count, omega2[:p], sigma2, found_below)
    if omega2.size < p:
        raise ModelError(f"block Lanczos found only {omega2.size} of {p} modes below {_hz(sigma2):.6g} Hz "
                         "(raise max_basis)")
    return omega2[:p], phi[:, :p], info


__all__ = ["default_shift", "eigen_arpack", "eigen_lanczos", "eigen_subspace", "sturm_check"]
