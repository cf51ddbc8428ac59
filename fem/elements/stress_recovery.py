"""Element results from nodal displacements: shell stress resultants, beam end forces, spring forces.

Returned per element kind as cell arrays in the order of the model's element groups.
"""

from __future__ import annotations

import numpy as np

from ..assembly import element_dof_map


def element_results(model, U: np.ndarray, chunk: int = 200_000) -> dict[str, dict[str, np.ndarray]]:
    """Cell data for every element group of ``model`` given full displacements ``U`` (nn, 6)."""
    from . import beam, mitc4, spring, tria

    u = U.ravel()
    P = model.points
    out: dict[str, dict[str, np.ndarray]] = {}
    for kind, g in model.groups.items():
        p = g.props
        parts = []
        for s in range(0, g.n, chunk):
            sl = slice(s, min(s + chunk, g.n))
            ue = u[element_dof_map(g.conn[sl])]
            if kind == "quad":
                r = mitc4.shell_mitc4_resultants(P[g.conn[sl]], p["thickness"][sl], p["E"][sl], p["nu"][sl], ue,
                                                 p["offset"][sl])
            elif kind == "tria":
                r = tria.shell_tria3_resultants(P[g.conn[sl]], p["thickness"][sl], p["E"][sl], p["nu"][sl], ue,
                                                p["offset"][sl])
            elif kind == "beam":
                f = beam.beam_end_forces(P[g.conn[sl]], p["orientation"][sl], p["E"][sl], p["G"][sl], p["A"][sl],
                                         p["Iy"][sl], p["Iz"][sl], p["J"][sl], p["Asy"][sl], p["Asz"][sl], ue)
                r = {"end_forces": f, "axial_force": -f[:, 0]}
            elif kind in ("spring", "ground_spring"):
                ke = (spring.spring_stiffness(p["k"][sl], p["axes"][sl] if "axes" in p else None) if kind == "spring"
                      else spring.spring_to_ground_stiffness(p["k"][sl], None))
                fe = np.einsum("eij,ej->ei", ke, ue)
                r = {"force": fe[:, :6]}
            else:
                continue
            parts.append({k: v for k, v in r.items() if k != "axes"})
        if parts:
            out[kind] = {k: np.concatenate([q[k] for q in parts]) for k in parts[0]}
    return out
