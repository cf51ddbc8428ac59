"""Energy of mode shapes per element set: strain energy (from the element stiffness kernels)
and kinetic energy (from the assembled mass matrix), used to name the set a mode lives in
(:mod:`hullvib.mode_classification`).
"""

from __future__ import annotations

import numpy as np

from .assembly import element_dof_map
from .elements.kinds import ELEMENT_KINDS


#: bytes of the largest temporary a chunk of elements makes in :func:`strain_energy_by_set`: under
#: glibc's 32 MB ceiling for blocks it maps afresh, so every chunk reuses the memory of the one
#: before (new memory costs this VM 1-4 s a GiB: docs/performance.md, "Memory reused"). At 1M
#: DOFs and 25 modes 4,000-element chunks took 2.0-2.5 s against 5.7-6.1 s for 50,000
ENERGY_CHUNK_BYTES = 16 * 2**20


def strain_energy_by_set(model, phi: np.ndarray, chunk: int | None = None, K=None) -> np.ndarray:
    """(nsets, n) strain energy 1/2 phi^T K_e phi summed per element set, for each mode.

    Element stiffnesses from the kinds with strain energy in :data:`hullvib.elements.kinds.ELEMENT_KINDS`,
    ``chunk`` elements at a time (default: as many as keep each temporary within
    :data:`ENERGY_CHUNK_BYTES`). With ``K``, the model's assembled stiffness
    (:func:`hullvib.assembly.assemble_model`: the sum of those element matrices), the set whose
    element matrices cost the most is not recomputed: its energy is ``1/2 phi^T K phi`` less the
    other sets' (a model of one set makes no element matrices at all).
    """
    nmodes = phi.shape[1]
    energy = np.zeros((len(model.element_sets), nmodes))
    P = model.points
    groups = [(kind, g, ELEMENT_KINDS[kind]) for kind, g in model.groups.items()
              if kind in ELEMENT_KINDS and ELEMENT_KINDS[kind].strain_energy]
    remainder = -1
    if K is not None and groups:
        work = np.zeros(len(model.element_sets))
        for _, g, _ in groups:
            np.add.at(work, g.set_id, (6.0 * g.conn.shape[1]) ** 2)
        remainder = int(np.argmax(work))
    for kind, g, spec in groups:
        nd = 6 * g.conn.shape[1]
        step = chunk or max(1, ENERGY_CHUNK_BYTES // (8 * nd * max(nd, nmodes)))
        todo = np.flatnonzero(g.set_id != remainder)
        for s in range(0, todo.size, step):
            sl = todo[s:s + step]
            conn = g.conn[sl]
            ke = spec.stiffness(P[conn], {k: v[sl] for k, v in g.props.items()})
            ue = phi[element_dof_map(conn)]              # (ne, nd, n)
            # (ue * (ke @ ue)).sum over the element DOFs: the batched product runs in BLAS; the
            # three-operand einsum it replaces took 5x longer on 20,000 elements (2.9 s at 1M DOFs)
            e = 0.5 * (ue * np.matmul(ke, ue)).sum(axis=1)
            np.add.at(energy, g.set_id[sl], e)
    if remainder >= 0:
        total = 0.5 * np.einsum("in,in->n", phi, K @ phi)
        energy[remainder] = total - energy.sum(axis=0)
    return energy


def node_owner_set(model) -> np.ndarray:
    """(nn,) index of the element set each node is attributed to (-1: none).

    Where sets share nodes the kind of highest ``node_owner_rank`` wins (shells over beams
    over springs); reference nodes of distributing links and slaves of rigid links take their
    partner's set.
    """
    owner = np.full(model.n_nodes, -1, dtype=np.int64)
    ranked = sorted((spec.node_owner_rank, kind) for kind, spec in ELEMENT_KINDS.items()
                    if spec.node_owner_rank is not None and kind in model.groups)
    for _, kind in ranked:
        g = model.groups[kind]
        owner[g.conn] = g.set_id[:, None]
    for link in model.distributing_links:
        owner[link.reference] = owner[link.nodes].max()
    for link in model.rigid_links:
        if owner[link.master] < 0 and len(link.slaves):
            owner[link.master] = owner[link.slaves].max()
        fill = owner[link.slaves] < 0
        owner[link.slaves[fill]] = owner[link.master]
    return owner


def kinetic_energy_by_set(model, phi: np.ndarray, M, M_phi: np.ndarray | None = None) -> np.ndarray:
    """(nsets, n) kinetic-energy shares phi_i (M phi)_i summed over the nodes attributed to each set
    (``M_phi``: ``M @ phi`` when the caller has it)."""
    nsets = len(model.element_sets)
    if nsets == 0:
        return np.zeros((0, phi.shape[1]))
    nodal = (phi * (M @ phi if M_phi is None else M_phi)).reshape(model.n_nodes, 6, -1).sum(axis=1)   # (nn, n)
    owner = node_owner_set(model)
    keep = owner >= 0
    out = np.zeros((nsets, phi.shape[1]))
    np.add.at(out, owner[keep], nodal[keep])
    return out
