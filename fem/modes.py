"""Energy of mode shapes per element set: strain energy (from the element stiffness kernels)
and kinetic energy (from the assembled mass matrix), used to name the set a mode lives in
(:mod:`hullvib.mode_classification`).
"""

from __future__ import annotations

import numpy as np

from .assembly import element_dof_map


def strain_energy_by_set(model, phi: np.ndarray, K_full=None, chunk: int = 100_000) -> np.ndarray:
    """(nsets, n) strain energy 1/2 phi^T K_e phi summed per element set, for each mode."""
    from .elements import beam, mitc4, spring, tria

    nmodes = phi.shape[1]
    energy = np.zeros((len(model.element_sets), nmodes))
    P = model.points
    for kind, g in model.groups.items():
        p = g.props
        for s in range(0, g.n, chunk):
            sl = slice(s, min(s + chunk, g.n))
            conn = g.conn[sl]
            if kind == "beam":
                ke = beam.beam_stiffness(P[conn], p["orientation"][sl], p["E"][sl], p["G"][sl], p["A"][sl],
                                         p["Iy"][sl], p["Iz"][sl], p["J"][sl], p["Asy"][sl], p["Asz"][sl])
            elif kind == "quad":
                ke = mitc4.shell_mitc4_stiffness(P[conn], p["thickness"][sl], p["E"][sl], p["nu"][sl], p["offset"][sl])
            elif kind == "tria":
                ke = tria.shell_tria3_stiffness(P[conn], p["thickness"][sl], p["E"][sl], p["nu"][sl], p["offset"][sl])
            elif kind == "spring":
                ke = spring.spring_stiffness(p["k"][sl], p["axes"][sl] if "axes" in p else None)
            elif kind == "ground_spring":
                ke = spring.spring_to_ground_stiffness(p["k"][sl], None)
            else:
                continue
            ue = phi[element_dof_map(conn)]              # (ne, nd, n)
            e = 0.5 * np.einsum("ein,eij,ejn->en", ue, ke, ue)
            np.add.at(energy, g.set_id[sl], e)
    return energy


def node_owner_set(model) -> np.ndarray:
    """(nn,) index of the element set each node is attributed to (-1: none).

    Shells win over beams over springs where sets share nodes; reference nodes of
    distributing links and slaves of rigid links take their partner's set.
    """
    owner = np.full(model.n_nodes, -1, dtype=np.int64)
    for kind in ("ground_spring", "spring", "beam", "tria", "quad"):
        g = model.groups.get(kind)
        if g is not None:
            owner[g.conn] = g.set_id[:, None]
    for link in model.distributing_links:
        owner[link.reference] = owner[link.nodes].max()
    for link in model.rigid_links:
        if owner[link.master] < 0 and len(link.slaves):
            owner[link.master] = owner[link.slaves].max()
        fill = owner[link.slaves] < 0
        owner[link.slaves[fill]] = owner[link.master]
    return owner


def kinetic_energy_by_set(model, phi: np.ndarray, M) -> np.ndarray:
    """(nsets, n) kinetic-energy shares phi_i (M phi)_i summed over the nodes attributed to each set."""
    nsets = len(model.element_sets)
    if nsets == 0:
        return np.zeros((0, phi.shape[1]))
    nodal = (phi * (M @ phi)).reshape(model.n_nodes, 6, -1).sum(axis=1)   # (nn, n)
    owner = node_owner_set(model)
    keep = owner >= 0
    out = np.zeros((nsets, phi.shape[1]))
    np.add.at(out, owner[keep], nodal[keep])
    return out
