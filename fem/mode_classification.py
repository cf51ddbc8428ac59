"""Mode classification: effective modal masses, rigid-body content, kind labels, dominant set.

For mode phi (mass-normalised, full DOFs) and the rigid-body vectors R about the model's CG
(:func:`hullvib.analyses.modal_quantities.rigid_body_vectors`):

- effective mass fractions Gamma^2 / diag(R^T M R) per direction, Gamma = phi^T M R
  (:func:`hullvib.analyses.modal_quantities.effective_modal_mass_fractions`);
- rigid content rho = |P phi|_M^2 with P the M-orthogonal projector onto span(R): the share of
  the mode's kinetic energy that is rigid-body motion of the whole model;
- kind: ``rigid`` for zero-frequency modes of a free model; a suspension (rigid-body) mode when
  rho >= 0.5 and the structural set carrying most kinetic energy does not also carry most of
  the strain energy (the body moves without deforming: a bending mode of a cantilever is
  structural, the bounce of a hull on torsion bars is not), named by the rigid direction with
  most kinetic energy in the rigid fit: surge (x), sway (y), bounce (z), roll (rx), pitch (ry),
  yaw (rz); ``structural`` otherwise;
- dominant_set: the element set with the largest share of the mode's strain energy
  (:func:`hullvib.modes.strain_energy_by_set`).
"""

from __future__ import annotations

import numpy as np

from .analyses.modal_quantities import participation_factors, rigid_body_mass, rigid_body_vectors
from .modes import kinetic_energy_by_set, strain_energy_by_set

RIGID_NAMES = ("surge", "sway", "bounce", "roll", "pitch", "yaw")
EFF_MASS_COLUMNS = ("eff_mass_x", "eff_mass_y", "eff_mass_z", "eff_mass_rx", "eff_mass_ry", "eff_mass_rz")


def classify_modes(model, M, phi: np.ndarray, omega2: np.ndarray, cg, rigid_threshold: float = 0.5,
                   K=None) -> dict:
    """Per-mode columns of modes.csv.

    Parameters
    ----------
    model : hullvib.model.Model
    M : (ndof, ndof) full mass matrix
    phi : (ndof, n) mass-normalised modes on the full DOFs
    omega2 : (n,) eigenvalues (rad/s)^2
    cg : (3,) centre of gravity the rotations are taken about (m)
    K : (ndof, ndof) full assembled stiffness, optional: spares recomputing one set's element
        matrices (:func:`hullvib.modes.strain_energy_by_set`)

    Returns
    -------
    dict with ``kind``, ``dominant_set``, ``eff_mass_*`` and ``cum_eff_mass_*`` (fractions),
    ``rigid_content``.
    """
    R = rigid_body_vectors(model.points, cg)
    gamma = participation_factors(phi, M, R)             # (n, 6)
    total = rigid_body_mass(M, R)
    eff = gamma**2 / np.where(total > 0, total, np.inf)
    # rigid fit a = (R^T M R)^-1 R^T M phi; kinetic energy of the fit per direction
    Mrr = R.T @ (M @ R)
    a = np.linalg.lstsq(Mrr, gamma.T, rcond=None)[0]     # (6, n)
    fit_energy = np.einsum("in,ij,jn->n", a, Mrr, a)
    M_phi = M @ phi
    mode_energy = np.einsum("in,in->n", phi, M_phi)
    rho = fit_energy / np.where(mode_energy > 0, mode_energy, 1.0)
    share = (a**2) * np.diag(Mrr)[:, None]
    direction = np.argmax(share, axis=0)
    fmax = np.sqrt(np.abs(omega2).max()) if len(omega2) else 1.0
    zero = np.sqrt(np.abs(omega2)) <= max(1e-6 * fmax, 2 * np.pi * 1e-4)
    strain = strain_energy_by_set(model, phi, K=K) if model.element_sets else np.zeros((0, len(omega2)))
    kinetic = kinetic_energy_by_set(model, phi, M, M_phi)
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
