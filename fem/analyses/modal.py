"""Modal analysis of a prepared model: lowest modes, Sturm check, mode classification.

Eigenproblem ``K_ff phi = omega^2 M_ff phi`` on the free DOFs (:mod:`hullvib.analyses.eigen`);
nonlinear springs enter through their tangent stiffness at the static equilibrium under the
case's loads (at zero deflection without loads). Small models (at most
:data:`~hullvib.analyses.dense_modes.DENSE_MAX_DOFS` free DOFs, default method, no shift) and
models asked for as many modes as they have DOFs with mass are solved densely
(:mod:`hullvib.analyses.dense_modes`), with the same result columns and Sturm check.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp

from .. import progress
from ..errors import InputError
from .modal_quantities import frequencies_hz


def solve_modes(K_ff, M_ff, nmodes, method="arpack", solver="auto", shift=None, tol=None):
    """Lowest ``nmodes`` eigenpairs of K phi = omega^2 M phi by ARPACK or subspace iteration.

    Returns ``(omega2 (n,), phi (nf, n), info)``; ``info`` holds the subspace iteration's
    statistics (empty for ARPACK).
    """
    from .eigen import LANCZOS_TOL, eigen_arpack, eigen_lanczos, eigen_subspace

    info = {}
    if method == "lanczos":  # block shifted Lanczos; info["sturm_check"] from its own L D L^T
        omega2, phi, info = eigen_lanczos(K_ff, M_ff, nmodes, shift=shift, solver=solver, tol=tol or LANCZOS_TOL)
    elif method == "subspace":
        omega2, phi, info = eigen_subspace(K_ff, M_ff, nmodes, tol=tol or 1e-8, shift=shift, solver=solver)
    else:
        omega2, phi = eigen_arpack(K_ff, M_ff, nmodes, shift=shift, solver=solver, tol=tol or 0.0)
    return omega2, phi, info


def modal_options(analysis: dict) -> dict:
    """Eigen-solver options of an ``[analysis]`` table (defaults filled in by the case schema;
    ``shift`` and ``tol`` stay None for the solver's own choice)."""
    an = analysis
    return dict(modes=int(an["modes"]), method=an["method"], solver=an["solver"], shift=an.get("shift"),
                tol=an.get("tol"), sturm=an["sturm_check"])


def linearised_stiffness(prep):
    """(K_t (nf, nf), where) tangent stiffness of the nonlinear springs (zero matrix if none).

    Taken at the static equilibrium under the case's loads (gravity settles the
    suspension) when there are loads, otherwise at zero deflection; ``where`` says which
    (None without nonlinear springs).
    """
    from ..nonlinear import nonlinear_system, tangent_stiffness

    red = prep.reduction
    system = nonlinear_system(prep.model, red)
    if system is None:
        return sp.csr_matrix((red.nf, red.nf)), None
    u0 = np.zeros(red.nf)
    f_f = red.free_part(prep.load())
    if np.any(f_f):
        from .nonlinear_newmark import static_equilibrium

        u0 = static_equilibrium(red.ff(prep.K), system, f_f, solver=prep.case.data["analysis"]["solver"])
    where = "static equilibrium under the case loads" if np.any(f_f) else "zero deflection"
    return tangent_stiffness(system, u0), where


def backend_name(solver: str) -> str:
    """The factorisation backend reported for ``solver``: itself, or for ``"auto"`` the first installed
    general (not Cholesky-only) backend of :data:`hullvib.linalg.AUTO_ORDER`."""
    from ..linalg import POSITIVE_DEFINITE_ONLY, available_solvers

    if solver != "auto":
        return solver
    return next(name for name in available_solvers() if name not in POSITIVE_DEFINITE_ONLY)


def run_modal(prep):
    """Modal analysis of a :class:`hullvib.prepare.PreparedModel` -> :class:`hullvib.results.ModalResult`."""
    from ..mode_classification import classify_modes
    from ..prepare import case_info, model_geometry
    from ..results import ModalResult, frozen_mapping
    from ..linalg import assembled
    from .eigen import sturm_check

    case, model, red = prep.case, prep.model, prep.reduction
    opt = modal_options(case.data["analysis"])
    K_ff = red.ff(prep.K)
    # block Lanczos keeps the distributed masses as a low-rank term (factors of K - sigma S)
    M_ff = red.ff_split(prep.M) if opt["method"] == "lanczos" else red.ff(prep.M)
    K_t, linearised_at = linearised_stiffness(prep)
    K_ff = K_ff + K_t
    from .dense_modes import DENSE_MAX_DOFS, dense_modes, massless_dofs

    n_mass = int(np.count_nonzero(~massless_dofs(M_ff)))
    if n_mass == 0:
        raise InputError("modal analysis of a massless model: give materials a density rho or add [[masses]]",
                         file=case.path, key="materials")
    nmodes = opt["modes"]
    if nmodes > n_mass:
        raise InputError(f"asks for {nmodes} modes but the model has only {n_mass} free DOFs with mass",
                         file=case.file_of("analysis"), key="analysis.modes")
    dense_reason = None
    if nmodes >= n_mass:
        dense_reason = (f"{nmodes} modes of {red.nf} free DOFs ({n_mass} with mass): all of them, more than an "
                        "iterative solver returns; dense eigh")
    elif opt["method"] in ("arpack", "lanczos") and opt["shift"] is None and red.nf <= DENSE_MAX_DOFS:
        dense_reason = f"{red.nf} free DOFs <= {DENSE_MAX_DOFS}: dense eigh"
    timings = dict(prep.timings)
    t0 = time.perf_counter()
    with progress.phase("eigen solution"):
        if dense_reason:
            M_ff = assembled(M_ff)
            omega2, phi, info = dense_modes(K_ff, M_ff, nmodes, dof_name=prep.free_dof_name)
            opt["method"] = "dense"
        else:
            omega2, phi, info = solve_modes(K_ff, M_ff, nmodes, opt["method"], opt["solver"], opt["shift"],
                                            opt["tol"])
    timings["eigen"] = time.perf_counter() - t0
    omega2 = np.where(np.abs(omega2) < 1e-12 * max(np.abs(omega2).max(), 1.0), 0.0, omega2)
    freq = frequencies_hz(omega2)
    phi_full = red.expand(phi)                                     # (ndof, n)
    shapes = phi_full.T.reshape(nmodes, model.n_nodes, 6)
    solver_name = "lapack" if dense_reason else backend_name(opt["solver"])
    summary = {"frequencies_hz": freq.tolist(), "method": opt["method"], "solver": solver_name}
    if dense_reason:
        summary["dense"] = {"reason": dense_reason, "condensed_massless_dofs": info["condensed_dofs"]}
    elif info:
        summary[opt["method"]] = {k: v for k, v in info.items() if isinstance(v, (int, float, bool, str))}
    if linearised_at:
        summary["nonlinear_springs_linearised_at"] = linearised_at
    if opt["sturm"] and "sturm_check" in info:  # counted on the eigensolver's own factor
        timings["sturm_check"] = 0.0
        summary["sturm_check"] = info["sturm_check"]
    elif opt["sturm"]:
        t2 = time.perf_counter()
        try:
            with progress.phase("Sturm check"):
                sc = sturm_check(K_ff, assembled(M_ff), omega2, solver=opt["solver"])
        except MemoryError:  # the modes are valid; only their completeness proof is missing
            sc = {"ok": None, "skipped": True,
                  "message": f"Sturm check skipped: not enough memory to factorise K - sigma M ({red.nf} DOFs); "
                             "install scikit-sparse (CHOLMOD) or set sturm_check = false"}
        timings["sturm_check"] = time.perf_counter() - t2
        summary["sturm_check"] = sc
    t3 = time.perf_counter()
    table = classify_modes(model, prep.M, phi_full, omega2, prep.massprops.cg, K=prep.K)
    timings["classification"] = time.perf_counter() - t3
    summary["kinds"] = list(table["kind"])
    return ModalResult(frequencies_hz=freq, omega2=omega2, shapes=shapes, method=opt["method"], solver=solver_name,
                       table=frozen_mapping(table), summary=frozen_mapping(summary), case=case_info(prep),
                       geometry=model_geometry(model), timings=frozen_mapping(timings))
