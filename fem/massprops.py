"""Mass properties of a model from its mass matrix: total mass, centre of gravity, inertia tensor.

With R the (ndof, 6) rigid-body vectors about the origin
(:func:`hullvib.analyses.modal_quantities.rigid_body_vectors`) (unit translations, unit small
rotations), R^T M R = [[m I, -m skew(c)], [m skew(c), J_O]] for a rigid body; the CG c and
the inertia J_G = J_O - m (|c|^2 I - c c^T) follow. This holds for any mass matrix that
represents rigid motion exactly, including rotary inertia and masses tied by links.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .analyses.modal_quantities import rigid_body_vectors


@dataclass(frozen=True)
class MassProperties:
    mass: float
    cg: np.ndarray             # (3,)
    inertia_cg: np.ndarray     # (3, 3) about the CG, global axes
    rigid_mass: np.ndarray     # (6, 6) R^T M R about the origin

    def as_dict(self) -> dict:
        return {"total_mass_kg": self.mass, "cg_m": self.cg.tolist(), "inertia_cg_kg_m2": self.inertia_cg.tolist()}


def mass_properties(M: sp.spmatrix, points: np.ndarray) -> MassProperties:
    R = rigid_body_vectors(points, (0.0, 0.0, 0.0))
    MR = R.T @ (M @ R)
    MR = 0.5 * (MR + MR.T)
    m = float(np.mean(np.diag(MR)[:3]))
    if m <= 0:
        return MassProperties(0.0, np.zeros(3), np.zeros((3, 3)), MR)
    # MR[3:, :3] = m skew(c)
    S = MR[3:, :3] / m
    c = np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2.0
    J_O = MR[3:, 3:]
    J_G = J_O - m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
    return MassProperties(m, c, J_G, MR)
