"""Mode classification: effective modal masses, rigid-body content, kind labels, dominant set.

For mode phi (mass-normalised, full DOFs) and the rigid-body modes R about the model's CG:
- participation Gamma = phi^T M R and effective mass Gamma^2 per direction (fractions of the
  total mass / rotary inertia diag(R^T M R));
- rigid content rho = |P phi|_M^2 with P the M-orthogonal projector onto span(R): the share of
  the mode's kinetic energy that is rigid-body motion of the whole model;
- kind: ``rigid`` for zero-frequency modes of a free model; a suspension (rigid-body) mode when
  rho >= 0.5 and the structural set carrying most kinetic energy does not also carry most of
  the strain energy (the body moves without deforming: a bending mode of a cantilever is
  structural, the bounce of a hull on torsion bars is not), named by the rigid direction with
  most kinetic energy in the rigid fit: surge (x), sway (y), bounce (z), roll (rx), pitch (ry),
  yaw (rz); ``structural`` otherwise;
- dominant_set: the element set with the largest share of the mode's strain energy.
"""

from __future__ import annotations

import numpy as np

from .assembly import element_dof_map
from .elements.kinds import ELEMENT_KINDS
from .massprops import rigid_body_modes

RIGID_NAMES = ("surge", "sway", "bounce", "roll", "pitch", "yaw")
EFF_MASS_COLUMNS = ("eff_mass_x", "eff_mass_y", "eff_mass_z", "eff_mass_rx", "eff_mass_ry", "eff_mass_rz")


def classify_modes(prep, phi_f: np.ndarray, omega2: np.ndarray, K_ff, M_ff, rigid_threshold: float = 0.5):
    model, red, M = prep.model, prep.reduction, prep.M
    phi = red.expand(phi_f)                              # (ndof, n)
    R = rigid_body_modes(model.points, prep.massprops.cg)
    MR = M @ R
    gamma = phi.T @ MR                                   # (n, 6) participation factors
    total = np.diag(R.T @ MR)
    eff = gamma**2 / np.where(total > 0, total, 1.0)
    # rigid fit a = (R^T M R)^-1 R^T M phi; kinetic energy of the fit per direction
    Mrr = R.T @ MR
    a = np.linalg.lstsq(Mrr, gamma.T, rcond=None)[0]     # (6, n)
    fit_energy = np.einsum("in,ij,jn->n", a, Mrr, a)
    mode_energy = np.einsum("in,in->n", phi, M @ phi)
    rho = fit_energy / np.where(mode_energy > 0, mode_energy, 1.0)
    share = (a**2) * np.diag(Mrr)[:, None]
    direction = np.argmax(share, axis=0)
    fmax = np.sqrt(np.abs(omega2).max()) if len(omega2) else 1.0
    zero = np.sqrt(np.abs(omega2)) <= max(1e-6 * fmax, 2 * np.pi * 1e-4)
    strain = strain_energy_by_set(model, phi) if model.element_sets else np.zeros((0, len(omega2)))
    kinetic = kinetic_energy_by_set(model, phi, M)
    structural = {int(s) for kind in ("beam", "quad", "tria") if kind in model.groups
                  for s in np.unique(model.groups[kind].set_id)}
    kinds = []
    for i in range(len(omega2)):
        moving = int(np.argmax(kinetic[:, i])) if len(kinetic) and kinetic[:, i].max() > 0 else -1
        se_total = strain[:, i].sum() if len(strain) else 0.0
        body_deforms = (moving >= 0 and moving in structural and se_total > 0
                        and strain[moving, i] >= 0.5 * se_total)
        if zero[i]:
            kinds.append("rigid")
        elif rho[i] >= rigid_threshold and not body_deforms:
            kinds.append(RIGID_NAMES[direction[i]])
        else:
            kinds.append("structural")
    dominant = ([model.element_sets[int(j)] for j in np.argmax(strain, axis=0)] if len(strain)
                else [""] * len(omega2))
    table = {"kind": kinds, "dominant_set": dominant}
    for j, name in enumerate(EFF_MASS_COLUMNS):
        table[name] = eff[:, j]
    for j, name in enumerate(EFF_MASS_COLUMNS):
        table["cum_" + name] = np.cumsum(eff[:, j])
    table["rigid_content"] = rho
    return table


def strain_energy_by_set(model, phi: np.ndarray, chunk: int = 100_000) -> np.ndarray:
    """(nsets, n) strain energy 1/2 phi^T K_e phi summed per element set, for each mode.

    Element stiffnesses from the kinds with strain energy in :data:`hullvib.elements.kinds.ELEMENT_KINDS`,
    ``chunk`` elements at a time.
    """
    nmodes = phi.shape[1]
    energy = np.zeros((len(model.element_sets), nmodes))
    P = model.points
    for kind, g in model.groups.items():
        spec = ELEMENT_KINDS.get(kind)
        if spec is None or not spec.strain_energy:
            continue
        for s in range(0, g.n, chunk):
            sl = slice(s, min(s + chunk, g.n))
            conn = g.conn[sl]
            ke = spec.stiffness(P[conn], {k: v[sl] for k, v in g.props.items()})
            ue = phi[element_dof_map(conn)]              # (ne, nd, n)
            e = 0.5 * np.einsum("ein,eij,ejn->en", ue, ke, ue)
            np.add.at(energy, g.set_id[sl], e)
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
