"""Nonlinear springs and dampers of a model as operators on the reduced DOFs.

Each nonlinear spring/damper acts along one global DOF d: a 2-node element (a, b) has
deflection delta = u_b[d] - u_a[d], one to ground delta = u_a[d]. In full DOFs this is a
sparse row D (ns, ndof); after constraint elimination delta = D_f u_f + D_p u_p with
D_f = D T_f and D_p = D T_p, and the internal force is D_f^T F(delta)
(hullvib.analyses.nonlinear_newmark).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def deflection_operator(group, ndof: int) -> sp.csr_matrix:
    a, b = group.conn[:, 0], group.conn[:, 1]
    d = group.props["dof"]
    ground = group.props["ground"]
    n = group.n
    rows = np.concatenate([np.arange(n)[~ground], np.arange(n)[~ground], np.arange(n)[ground]])
    cols = np.concatenate([6 * a[~ground] + d[~ground], 6 * b[~ground] + d[~ground], 6 * a[ground] + d[ground]])
    vals = np.concatenate([-np.ones(int((~ground).sum())), np.ones(int((~ground).sum())), np.ones(int(ground.sum()))])
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, ndof))


def element_names(model, group) -> list[str]:
    names = []
    for i in range(group.n):
        s = model.element_sets[group.set_id[i]]
        a, b = group.conn[i]
        names.append(f"{s} #{i + 1} ({model.node_name(a)}" + ("" if group.props["ground"][i] else f" - {model.node_name(b)}") + ")")
    return names


def has_nonlinear(model) -> bool:
    return "nl_spring" in model.groups or "nl_damper" in model.groups


def nonlinear_system(model, red):
    """NonlinearSystem over the free/supported partitions, or None if the model has no nonlinear element."""
    if not has_nonlinear(model):
        return None
    from .analyses.nonlinear_system import NonlinearSystem
    from .elements.nonlinear_spring import NonlinearElements

    gs, gd = model.groups.get("nl_spring"), model.groups.get("nl_damper")
    springs = [gs.laws[j] for j in gs.props["law"]] if gs is not None else []
    dampers = [gd.laws[j] for j in gd.props["law"]] if gd is not None else []
    elements = NonlinearElements(springs, dampers, element_names(model, gs) if gs is not None else [],
                                 element_names(model, gd) if gd is not None else [])

    def parts(g):
        if g is None:
            return None, None
        D = deflection_operator(g, model.ndof)
        Dp = (D @ red.T_p).tocsr() if len(red.supported) else None
        return (D @ red.T_f).tocsr(), Dp

    D_f, D_p = parts(gs)
    Dd_f, Dd_p = parts(gd)
    if D_f is None:
        D_f = sp.csr_matrix((0, red.nf))
        D_p = sp.csr_matrix((0, len(red.supported))) if len(red.supported) else None
    return NonlinearSystem(elements=elements, D_f=D_f, D_p=D_p, Dd_f=Dd_f, Dd_p=Dd_p)


def tangent_stiffness(system, u_f: np.ndarray, u_p: np.ndarray | None = None) -> sp.csr_matrix:
    """D_f^T diag(k_t(delta)) D_f at the state (u_f, u_p): the nonlinear springs' tangent."""
    delta = system.D_f @ u_f
    if system.D_p is not None and u_p is not None:
        delta = delta + system.D_p @ u_p
    _, kt = system.elements.spring_forces(delta)
    return (system.D_f.T @ sp.diags(kt) @ system.D_f).tocsr()
