"""Static equilibrium of a linear structure with nonlinear springs (Newton-Raphson)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from hullvib.elements.nonlinear_spring import SpringOutOfRange
from hullvib.errors import ModelError

from .nonlinear_system import NonlinearSystem, TangentFactor, use_dense, worst_spring

__all__ = ["static_equilibrium"]


def static_equilibrium(K, system: NonlinearSystem, f, *, u_p=None, K_fp=None, tol: float = 1e-10,
                       max_iter: int = 50, solver: str = "auto") -> np.ndarray:
    """Static equilibrium ``K u + K_fp u_p + D_f^T F(D_f u + D_p u_p) = f`` by Newton-Raphson.

    Large systems (above the dense limit): the condensed solve of
    :func:`hullvib.analyses.condensed_newton.condensed_static` (one factorisation, Newton on
    the spring deflections, converged when their mismatch is below ``tol`` times their scale).
    Small ones: Newton from ``u = 0`` with a backtracking line search on ``||r||`` (halving, at most 12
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
    if not use_dense(nf, solver):
        return _condensed_equilibrium(K, sysc, rhs, dp, tol, max_iter, solver)
    try:
        return _full_newton_equilibrium(K, sysc, rhs, dp, tol, max_iter, solver)
    except ModelError as first:
        # the full Newton can stall where springs sit at a kink (compression-only contacts
        # at zero load); the condensed solve converges there
        try:
            return _condensed_equilibrium(K, sysc, rhs, dp, tol, max_iter, "auto")
        except ModelError:
            raise first from None


def _condensed_equilibrium(K, sysc, rhs, dp, tol, max_iter, solver):
    from .condensed_newton import STATUS_OK, STATUS_OUT_OF_RANGE, condensed_static  # noqa: PLC0415

    els = sysc.elements
    u, status, it = condensed_static(K, sysc, rhs, dp, tol=tol, max_iter=max_iter,
                                     solver="auto" if solver == "dense" else solver)
    if status == STATUS_OK:
        return u
    delta = sysc.D_f @ u + dp
    if status == STATUS_OUT_OF_RANGE:
        raise ModelError("static equilibrium: a spring left the range of its law (e.g. hydro-gas compression "
                         "beyond V0/A)")
    try:
        F, _ = els.spring_forces(delta)
    except SpringOutOfRange:
        F = np.full(els.n_springs, np.nan)
    r = rhs - K @ u - sysc.D_f.T @ np.nan_to_num(F)
    raise ModelError(f"static equilibrium did not converge in {max_iter} Newton iterations on the spring "
                     f"deflections (residual {np.linalg.norm(r):.3g} N); worst spring: "
                     f"{worst_spring(sysc, r, delta, F)}")


def _full_newton_equilibrium(K, sysc, rhs, dp, tol, max_iter, solver):
    els = sysc.elements
    nf = K.shape[0]
    tang = TangentFactor(use_dense(nf, solver), solver)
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
                         f"(residual {np.linalg.norm(r):.3g} N); worst spring: {worst_spring(sysc, r, delta, F)}")
    return u
