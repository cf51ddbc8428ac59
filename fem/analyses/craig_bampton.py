"""Craig-Bampton reduction: fixed-interface modes, constraint modes and load-dependent residual vectors.

The DOFs of a structure are split into boundary DOFs ``b`` (where nonlinear springs and dampers
act, or that couple to prescribed ground DOFs) and interior DOFs ``i``. The reduction basis is
(R.R. Craig, M.C.C. Bampton, "Coupling of substructures for dynamic analyses", AIAA J. 6 (1968)
1313-1319)::

        [ Phi   Psi   R ]   interior rows
    T = [  0     I    0 ]   boundary rows

* ``Phi`` (n_i, m): the lowest ``m`` fixed-interface normal modes, ``K_ii phi = w^2 M_ii phi``;
* ``Psi = -K_ii^-1 K_ib`` (n_i, n_b): the constraint modes, the static shapes of the interior
  when one boundary DOF moves by one and the others are held. With ``Phi = 0`` they span the
  exact static response to any load on the boundary DOFs;
* ``R`` (n_i, k): load-dependent residual vectors ``K_ii^-1 f_i`` for given loads ``f``,
  M-orthogonalised against ``Phi`` and against each other, dropped when linearly dependent
  (the load-dependent Ritz vectors of E.L. Wilson, M.-W. Yuan, J.M. Dickens, "Dynamic analysis by
  direct superposition of Ritz vectors", Earthq. Eng. Struct. Dyn. 10 (1982) 813-821). With
  them the static response to those loads, applied anywhere, is also exact: the exact solution is
  ``u_i = Psi u_b + K_ii^-1 f_i`` (static condensation).

The basis is then orthonormalised as multibody codes do with a flexible body's modes (the MSC
Adams MNF "orthonormalised Craig-Bampton modes"; Exudyn's ``ObjectFFRFreducedOrder``): the
Rayleigh-Ritz problem ``(T^T K T) q = w^2 (T^T M T) q`` is solved densely and ``T Q`` is
returned, so that ``T^T M T = I`` and ``T^T K T = diag(w^2)``. Its eigenvalues are upper bounds
of the full system's (Rayleigh-Ritz; Bathe, *Finite Element Procedures*, 2nd ed., sec. 10.3.2),
and the rigid-body motions, which the constraint modes contain exactly, keep ``w^2 = 0``.

Numerically dependent columns are dropped by a rank check of ``T^T M T`` scaled to a unit
diagonal: a direction is kept when its Gram eigenvalue exceeds ``rank_tol^2`` times the largest
(``rank_tol`` = 1e-6 on the singular values by default). A direction that carries no mass is
dropped by the same test, so the boundary DOFs' constraint modes must move some mass.

Cost: one factorisation of ``K_ii`` and one block solve with ``n_b + k`` right-hand sides (a
second one with ``n_b`` for the optional boundary-inertia residual vectors), the shifted
factorisations of the block Lanczos solve for ``Phi`` (two: the start shift and the upper
shift of its Sturm count), sparse-times-dense products with the
(n, r) basis and dense (r, r) eigenproblems; no dense (n, n) array. Memory beyond the factors is
a few (n, r) arrays: for n = 14,000 and r = 80, 9 MB each.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from threadpoolctl import threadpool_limits

from hullvib.analyses.eigen import eigen_lanczos
from hullvib.analyses.modal_quantities import frequencies_hz
from hullvib.errors import ModelError
from hullvib.linalg import factorize, find_singular_dofs

#: default relative singular-value threshold of the mass-matrix rank check
RANK_TOL = 1e-6

#: relative asymmetry ``max |A - A^T| / max |A|`` above which K or M is refused
SYMMETRY_TOL = 1e-10


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class CraigBamptonBasis:
    """An orthonormalised Craig-Bampton basis of ``n`` DOFs by ``r`` generalised coordinates.

    Attributes
    ----------
    T : (n, r) float64
        Basis, ``T^T M T = I``, ``T^T K T = diag(omega2)``; physical DOFs ``u = T q``.
    omega2 : (r,)
        Ascending eigenvalues of the reduced system [rad^2/s^2] (Rayleigh-Ritz upper bounds).
    fixed_interface_hz : (n_modes,)
        Frequencies of the fixed-interface modes used [Hz].
    boundary : (n_b,) int
        Boundary DOF indices, as given.
    n_modes : int
        Number of fixed-interface modes used.
    n_residual : int
        Number of load-dependent residual vectors kept (after the dependence check).
    n_dropped : int
        Columns of ``[Phi | Psi | R]`` dropped by the mass-matrix rank check.
    """

    T: np.ndarray
    omega2: np.ndarray
    fixed_interface_hz: np.ndarray
    boundary: np.ndarray
    n_modes: int
    n_residual: int
    n_dropped: int

    @property
    def n(self) -> int:
        """Number of physical DOFs."""
        return self.T.shape[0]

    @property
    def r(self) -> int:
        """Number of generalised coordinates."""
        return self.T.shape[1]

    @property
    def frequencies_hz(self) -> np.ndarray:
        """(r,) frequencies of the reduced system [Hz] (negative round-off roots give 0)."""
        return frequencies_hz(self.omega2)

    def reduce_matrix(self, A) -> np.ndarray:
        """``T^T A T`` (r, r) dense, for a sparse or dense (n, n) ``A`` (e.g. a damping matrix)."""
        return self.T.T @ np.asarray(A @ self.T)

    def reduce_vector(self, f) -> np.ndarray:
        """``T^T f``: (r,) for (n,) or (r, k) for (n, k) loads."""
        return self.T.T @ np.asarray(f, dtype=float)

    def reduce_operator(self, D) -> np.ndarray:
        """``D T`` (m, r) dense, for a sparse (m, n) operator (e.g. spring deflections, probe rows)."""
        return np.asarray(D @ self.T)

    def expand(self, q) -> np.ndarray:
        """Physical DOFs ``T q``: (n,) for (r,) or (n, nt) for (r, nt)."""
        return self.T @ np.asarray(q, dtype=float)


def craig_bampton(K, M, boundary, n_modes: int, *, extra_loads=None, boundary_inertia: bool = False,
                  solver: str = "auto", shift: float | None = None,
                  rank_tol: float = RANK_TOL) -> CraigBamptonBasis:
    """Orthonormalised Craig-Bampton basis of ``(K, M)`` with the given boundary DOFs.

    Parameters
    ----------
    K, M : (n, n) sparse symmetric
        Stiffness and mass of the free DOFs. ``K`` may be singular (free rigid-body motions) as
        long as ``K_ii``, the stiffness with the boundary DOFs held, is positive definite.
    boundary : (n_b,) int array
        Boundary DOF indices (distinct, in ``0 .. n-1``); may be empty.
    n_modes : int
        Number of fixed-interface normal modes (0: static condensation, Guyan with residuals).
    extra_loads : (n, k) array, optional
        Loads whose static response the reduced model must reproduce exactly (e.g. gravity
        ``M g``); their interior parts give the residual vectors ``K_ii^-1 f_i``.
    boundary_inertia : bool
        Also add the residual vectors of the boundary inertia loads, ``K_ii^-1 (M_ii Psi + M_ib)``:
        the static response of the held interior to the inertia of a unit acceleration of each
        boundary DOF (n_b more columns). They make the basis a block Krylov sequence in
        ``K_ii^-1 M`` started from the constraint modes; measured on spring-mass chains and on
        the tracked hull, they cut the frequency error of the modes below the fixed-interface
        cut-off / 1.5 by a factor of 50 to 300.
    solver : str
        Factorisation backend of :func:`hullvib.linalg.factorize` (for ``K_ii`` and the
        eigensolver).
    shift : float, optional
        Spectral shift of the fixed-interface eigensolve, see
        :func:`hullvib.analyses.eigen.eigen_lanczos`.
    rank_tol : float
        Relative singular-value threshold of the dependence checks (mass-matrix rank).

    Returns
    -------
    CraigBamptonBasis

    Raises
    ------
    ModelError
        ``K_ii`` is singular or not positive definite (the boundary does not hold all
        rigid-body motions or mechanisms of the interior).
    ValueError
        Bad shapes, boundary indices out of range or repeated, ``n_modes`` out of range,
        ``K`` or ``M`` not symmetric.
    """
    K = sp.csr_matrix(K, dtype=float)
    M = sp.csr_matrix(M, dtype=float)
    n = K.shape[0]
    if K.shape != (n, n) or M.shape != (n, n):
        raise ValueError(f"K {K.shape} and M {M.shape} must be square and of the same size")
    for name, A in (("K", K), ("M", M)):
        scale = abs(A).max() if A.nnz else 0.0
        if A.nnz and abs(A - A.T).max() > SYMMETRY_TOL * scale:
            raise ValueError(f"{name} is not symmetric")
    boundary = np.asarray(boundary, dtype=np.int64).ravel()
    if boundary.size and (boundary.min() < 0 or boundary.max() >= n):
        raise ValueError(f"boundary DOF indices must lie in 0..{n - 1}")
    if np.unique(boundary).size != boundary.size:
        raise ValueError("boundary DOF indices must be distinct")
    is_boundary = np.zeros(n, bool)
    is_boundary[boundary] = True
    interior = np.flatnonzero(~is_boundary)
    ni, nb = interior.size, boundary.size
    n_modes = int(n_modes)
    if ni == 0:
        raise ValueError("every DOF is a boundary DOF: nothing to reduce")
    if not 0 <= n_modes <= ni:
        raise ValueError(f"n_modes = {n_modes} must be between 0 and the number of interior DOFs ({ni})")
    if extra_loads is None:
        F = np.zeros((n, 0))
    else:
        F = np.asarray(extra_loads, dtype=float)
        F = F.reshape(n, -1) if F.ndim == 1 and F.size == n else F
        if F.ndim != 2 or F.shape[0] != n:
            raise ValueError(f"extra_loads must have shape ({n}, k), got {np.shape(extra_loads)}")
    if not 0.0 < rank_tol < 1.0:
        raise ValueError(f"rank_tol = {rank_tol} must lie in (0, 1)")

    with threadpool_limits(limits=1, user_api="blas"):  # thin dense blocks: threads only contend
        return _craig_bampton(K, M, F, boundary, interior, n_modes, boundary_inertia, solver, shift, rank_tol)


def _craig_bampton(K, M, F, boundary, interior, n_modes, boundary_inertia, solver, shift, rank_tol):
    n, ni, nb = K.shape[0], interior.size, boundary.size
    K_ii = K[interior][:, interior].tocsc()
    M_ii = M[interior][:, interior].tocsr()
    K_ib = K[interior][:, boundary]

    # constraint modes and residual vectors: one factorisation, one block solve (two with the
    # boundary-inertia residuals, whose loads need Psi)
    fact = _factorize_interior(K_ii, interior, solver)
    rhs = np.hstack([K_ib.toarray(), F[interior]])
    X = fact.solve(rhs) if rhs.shape[1] else np.zeros((ni, 0))
    Psi = -X[:, :nb]
    R = X[:, nb:]
    if boundary_inertia and nb:
        M_ib = M[interior][:, boundary]
        R = np.hstack([R, fact.solve(M_ii @ Psi + M_ib.toarray())])

    if n_modes:
        # block shifted Lanczos (one factor serves blocks of solves); no Sturm count: the basis
        # needs these modes accurate, not proven complete
        # (without a shift asked for: from the factor of K_ii above, which is positive definite)
        w2_fixed, Phi, _ = eigen_lanczos(K_ii, M_ii, n_modes, shift=0.0 if shift is None else shift, solver=solver,
                                         sturm=False, factor=fact if shift is None else None)
        if w2_fixed[0] <= 0.0:
            raise ModelError(f"K_ii (boundary DOFs held) is not positive definite: fixed-interface "
                             f"eigenvalue {w2_fixed[0]:.6g} <= 0")
    else:
        w2_fixed, Phi = np.zeros(0), np.zeros((ni, 0))
    R = _residual_vectors(R, Phi, M_ii, rank_tol)

    T0 = np.zeros((n, n_modes + nb + R.shape[1]))
    T0[interior, :n_modes] = Phi
    T0[interior, n_modes:n_modes + nb] = Psi
    T0[boundary, n_modes + np.arange(nb)] = 1.0
    T0[interior, n_modes + nb:] = R
    T, omega2 = _orthonormal_ritz_basis(K, M, T0, rank_tol)

    return CraigBamptonBasis(
        T=_readonly(T), omega2=_readonly(omega2),
        fixed_interface_hz=_readonly(np.sqrt(w2_fixed) / (2.0 * np.pi)),
        boundary=_readonly(boundary.copy()), n_modes=n_modes, n_residual=int(R.shape[1]),
        n_dropped=int(T0.shape[1] - T.shape[1]))


def _factorize_interior(K_ii, interior: np.ndarray, solver: str):
    """Factorise ``K_ii``; a singular or indefinite one is a ModelError naming the DOFs."""
    try:
        fact = factorize(K_ii, solver=solver)
    except ModelError:
        bad = interior[find_singular_dofs(K_ii)]
        shown = ", ".join(str(int(d)) for d in bad[:20])
        more = f" (and {bad.size - 20} more)" if bad.size > 20 else ""
        where = f" at DOF index {shown}{more}" if bad.size else ""
        raise ModelError("K_ii (boundary DOFs held) is singular" + where + ": the boundary does not "
                         "restrain every rigid-body motion or mechanism of the interior") from None
    neg = fact.negative_pivot_count()
    if neg:
        raise ModelError(f"K_ii (boundary DOFs held) is not positive definite: {neg} negative pivots")
    return fact


def _residual_vectors(R: np.ndarray, Phi: np.ndarray, M_ii, rank_tol: float) -> np.ndarray:
    """Columns of R M-orthonormalised against Phi and each other (classical Gram-Schmidt twice:
    against Phi for all columns at once, then against the columns kept before each one).

    A column whose M-norm falls below ``rank_tol`` times its norm before the projections lies
    (numerically) in the span of ``Phi`` and the columns kept before it and is dropped; so is a
    zero column (e.g. a load on boundary DOFs only, which the constraint modes already carry).
    """
    ni = R.shape[0]
    Y = np.zeros((ni, R.shape[1]))
    MY = np.zeros_like(Y)
    MPhi = M_ii @ Phi
    nrm0 = np.sqrt(np.maximum(np.einsum("ij,ij->j", R, np.asarray(M_ii @ R)), 0.0))
    # against Phi: all columns at once, twice; against the kept columns: one by one, twice
    X = R.copy()
    for _ in range(2):
        X -= Phi @ (MPhi.T @ X)
    m = 0
    for j in range(R.shape[1]):
        if nrm0[j] == 0.0:
            continue
        x = X[:, j].copy()
        for _ in range(2):
            x -= Y[:, :m] @ (MY[:, :m].T @ x)
        mx = M_ii @ x
        nrm = np.sqrt(max(float(x @ mx), 0.0))
        if nrm > rank_tol * nrm0[j]:
            Y[:, m], MY[:, m] = x / nrm, mx / nrm
            m += 1
    return Y[:, :m]


def _orthonormal_ritz_basis(K, M, T0: np.ndarray, rank_tol: float):
    """``T0 Q`` with ``Q^T T0^T M T0 Q = I`` and ``Q^T T0^T K T0 Q = diag(omega2)``, ascending.

    First pass: ``T0^T M T0`` scaled to a unit diagonal is decomposed; directions with Gram
    eigenvalue at most ``rank_tol^2`` times the largest (numerically dependent or massless)
    are dropped, and the projected stiffness is diagonalised (scipy.linalg.eigh). Second pass:
    the same on the result, whose Gram matrix is the identity to rounding, restores
    orthonormality lost to the conditioning of ``T0`` ("twice is enough": L. Giraud et al.,
    Numer. Math. 101 (2005) 87-100).
    """
    def sym(A):
        return 0.5 * (A + A.T)

    Mr = sym(T0.T @ (M @ T0))
    Kr = sym(T0.T @ (K @ T0))
    d = np.sqrt(np.maximum(np.diag(Mr), 0.0))
    cols = np.flatnonzero(d > 0.0)
    d = d[cols]
    Ms = Mr[np.ix_(cols, cols)] / np.outer(d, d)
    w, V = sla.eigh(Ms)
    keep = w > rank_tol ** 2 * w[-1]
    G = np.zeros((T0.shape[1], int(keep.sum())))
    G[cols] = V[:, keep] / np.sqrt(w[keep]) / d[:, None]
    _, Z = sla.eigh(sym(G.T @ Kr @ G))
    T1 = T0 @ (G @ Z)
    # second pass on an (almost) orthonormal basis: a plain generalised eigh is well conditioned
    omega2, Z2 = sla.eigh(sym(T1.T @ (K @ T1)), sym(T1.T @ (M @ T1)))
    return T1 @ Z2, omega2
