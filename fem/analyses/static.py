"""Linear static analysis: K_ff u_f = f_f - K_fp u_p, reactions at the supported DOFs."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import ModelError


def solve_static(K_ff: sp.spmatrix, f_f: np.ndarray, solver: str = "auto", dof_name=None) -> np.ndarray:
    """Solve the reduced static system; a singular K (mechanism) raises ModelError naming DOFs.

    Parameters
    ----------
    K_ff : (nf, nf) sparse symmetric stiffness of the free DOFs
    f_f : (nf,) or (nf, k) loads
    dof_name : callable free-DOF index -> label, used in the error message
    """
    from ..linalg import factorize, find_singular_dofs

    if K_ff.shape[0] == 0:
        return np.zeros_like(f_f)
    try:
        fac = factorize(K_ff, solver=solver)
        u = fac.solve(f_f)
    except ModelError as exc:
        raise _with_names(exc, dof_name) from None
    except RuntimeError:
        raise _singular_error(K_ff, dof_name, find_singular_dofs) from None
    # a nearly singular K factorises but returns garbage: check the residual
    r = K_ff @ u - f_f
    scale = np.linalg.norm(f_f) + 1e-300
    if not np.all(np.isfinite(u)) or np.linalg.norm(r) > 1e-6 * scale:
        raise _singular_error(K_ff, dof_name, find_singular_dofs)
    return u


def _singular_error(K_ff, dof_name, finder) -> ModelError:
    dofs = np.asarray(finder(K_ff), dtype=np.int64)
    if len(dofs) and dof_name is not None:
        names = ", ".join(dof_name(int(d)) for d in dofs[:8])
        more = f" and {len(dofs) - 8} more" if len(dofs) > 8 else ""
        return ModelError(f"stiffness matrix is singular (mechanism or missing supports) at {names}{more}")
    return ModelError("stiffness matrix is singular: the model is a mechanism or is not supported "
                      "against rigid-body motion (add supports)")


def _with_names(exc: ModelError, dof_name) -> ModelError:
    dofs = getattr(exc, "dofs", None)
    if dofs is not None and len(dofs) and dof_name is not None:
        names = ", ".join(dof_name(int(d)) for d in list(dofs)[:8])
        return ModelError(f"stiffness matrix is singular (mechanism or missing supports) at {names}")
    return exc


def run_static(prep) -> "StaticResult":
    """Static analysis of a prepared model: displacements, reactions, element results.

    Parameters
    ----------
    prep : hullvib.prepare.PreparedModel

    Returns
    -------
    hullvib.results.StaticResult
    """
    import time

    from ..elements.stress_recovery import element_results
    from ..errors import InputError
    from ..prepare import case_info, model_geometry
    from ..results import StaticResult, frozen_mapping

    case, model, red = prep.case, prep.model, prep.reduction
    if len(red.supported) == 0 and "ground_spring" not in model.groups:
        raise InputError("static analysis of a model without supports: add [[supports]] or springs to ground "
                         "(a free body has no static solution)", file=case.path, key="supports")
    t0 = time.perf_counter()
    f_full = prep.load()
    K_ff = red.ff(prep.K)
    f_f = red.free_part(f_full)
    if not np.any(f_f) and not np.any(f_full):
        raise InputError("static analysis without loads: add [[loads]] with force, moment or gravity",
                         file=case.path, key="loads")
    u_f = solve_static(K_ff, f_f, solver=prep.case.data["analysis"]["solver"], dof_name=prep.free_dof_name)
    t1 = time.perf_counter()
    u = red.expand(u_f)
    reaction = np.zeros(model.ndof)
    if len(red.supported):
        reaction[red.supported] = red.supported_part(prep.K @ u - f_full)
    U = u.reshape(-1, 6)
    cell_data = element_results(model, U)
    disp_mag = np.linalg.norm(U[:, :3], axis=1)
    imax = int(np.argmax(disp_mag))
    R6 = reaction.reshape(model.n_nodes, 6)
    F6 = f_full.reshape(model.n_nodes, 6)
    summary = {
        "peak_displacement_m": float(disp_mag[imax]),
        "peak_displacement_node": model.node_name(imax),
        "peak_displacement_at_m": model.points[imax].tolist(),
        "total_reaction_force_N": R6[:, :3].sum(axis=0).tolist(),
        "total_applied_force_N": F6[:, :3].sum(axis=0).tolist(),
    }
    vm = [np.max(d[k]) for d in cell_data.values() for k in ("von_mises_top", "von_mises_bottom") if k in d]
    if vm:
        summary["max_von_mises_Pa"] = float(max(vm))
    timings = dict(prep.timings, solve=t1 - t0, recovery=time.perf_counter() - t1)
    return StaticResult(displacement=U, reaction=R6, load=F6, supported_nodes=np.unique(red.supported // 6),
                        cell_data=frozen_mapping(cell_data), summary=frozen_mapping(summary),
                        case=case_info(prep), geometry=model_geometry(model), timings=frozen_mapping(timings))
