"""Stress recovery: element results from nodal displacements, per element kind as cell arrays.

Shells: stress resultants N, M, Q and surface von Mises stress at the element centre; beams:
end forces and axial force; linear springs: force on the first node. Each kind's result
kernel comes from :data:`hullvib.elements.kinds.ELEMENT_KINDS`.
"""

from __future__ import annotations

import numpy as np

from ..assembly import element_dof_map
from .kinds import ELEMENT_KINDS


def element_results(model, U: np.ndarray, chunk: int = 200_000) -> dict[str, dict[str, np.ndarray]]:
    """Cell data for every element group of ``model`` given full displacements ``U`` (nn, 6).

    Returns ``{kind: {name: (ne, ...) array}}`` in the order of the model's element groups,
    for the kinds with a result kernel; element frames (``axes``) are left out.
    """
    u = U.ravel()
    P = model.points
    out: dict[str, dict[str, np.ndarray]] = {}
    for kind, g in model.groups.items():
        spec = ELEMENT_KINDS.get(kind)
        if spec is None or spec.results is None:
            continue
        parts = []
        for s in range(0, g.n, chunk):
            sl = slice(s, min(s + chunk, g.n))
            conn = g.conn[sl]
            r = spec.results(P[conn], {k: v[sl] for k, v in g.props.items()}, u[element_dof_map(conn)])
            parts.append({k: v for k, v in r.items() if k != "axes"})
        if parts:
            out[kind] = {k: np.concatenate([q[k] for q in parts]) for k in parts[0]}
    return out
