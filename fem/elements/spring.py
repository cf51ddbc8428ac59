"""Linear springs and viscous dampers: two-node (between the same DOFs of two nodes) and node-to-ground.

Each element has six coefficients ``[x, y, z, rx, ry, rz]``: stiffnesses (N/m for
translations, N m/rad for rotations) of a spring or damping coefficients (N s/m,
N m s/rad) of a damper, acting along the axes of a frame ``R`` (rows = unit local axes
in global coordinates; identity if omitted; dampers act in global axes).  The global
3x3 blocks are ``R^T diag(c_t) R`` and ``R^T diag(c_r) R``; a two-node element has
``[[D, -D], [-D, D]]`` with ``D`` the 6x6 block-diagonal of both (the usual
CBUSH/COMBIN14-type zero-length spring or dashpot without offsets).

DOF order ux uy uz rx ry rz; a two-node element's global DOFs are ``[node 1 (6), node 2 (6)]``.
"""

from __future__ import annotations

import numpy as np


def _check_coefficients(values, what: str) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    if values.ndim != 2 or values.shape[1] != 6:
        raise ValueError(f"{what} must have shape (ne, 6), got {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{what} must be finite")
    return values


def _node_blocks(values: np.ndarray, axes) -> np.ndarray:
    """(ne, 6, 6) per-node matrix ``blockdiag(R^T diag(c_t) R, R^T diag(c_r) R)`` in global axes."""
    ne = values.shape[0]
    out = np.zeros((ne, 6, 6))
    if axes is None:
        idx = np.arange(6)
        out[:, idx, idx] = values
        return out
    R = np.broadcast_to(np.asarray(axes, dtype=float), (ne, 3, 3))
    gram = np.einsum("eik,ejk->eij", R, R)
    if not np.allclose(gram, np.eye(3), atol=1e-8):
        raise ValueError("spring axes must be orthonormal (rows = unit local axes)")
    out[:, :3, :3] = np.einsum("eki,ek,ekj->eij", R, values[:, :3], R)
    out[:, 3:, 3:] = np.einsum("eki,ek,ekj->eij", R, values[:, 3:], R)
    return out


def _two_node(D: np.ndarray) -> np.ndarray:
    """(ne, 12, 12) ``[[D, -D], [-D, D]]`` from per-node blocks D (ne, 6, 6)."""
    out = np.empty((D.shape[0], 2, 6, 2, 6))
    out[:, 0, :, 0, :] = D
    out[:, 1, :, 1, :] = D
    np.negative(D, out=out[:, 0, :, 1, :])
    out[:, 1, :, 0, :] = out[:, 0, :, 1, :]
    return out.reshape(D.shape[0], 12, 12)


def ground_spring_stiffness(k, axes=None) -> np.ndarray:
    """(ne, 6, 6) global stiffness of springs from a node to ground.

    ``k`` (ne, 6): stiffnesses along/about the spring axes; ``axes`` (ne, 3, 3), (3, 3)
    or None (global axes): rows = local spring axes in global coordinates.
    """
    return _node_blocks(_check_coefficients(k, "spring stiffness"), axes)


def two_node_spring_stiffness(k, axes=None) -> np.ndarray:
    """(ne, 12, 12) global stiffness ``[[D, -D], [-D, D]]`` of springs coupling the same DOFs of
    two nodes; ``k`` and ``axes`` as for :func:`ground_spring_stiffness`."""
    return _two_node(_node_blocks(_check_coefficients(k, "spring stiffness"), axes))


def ground_damper_damping(c) -> np.ndarray:
    """(ne, 6, 6) viscous damping ``diag(c)`` of dampers from a node to ground (global axes)."""
    return _node_blocks(_check_coefficients(c, "damping"), None)


def two_node_damper_damping(c) -> np.ndarray:
    """(ne, 12, 12) viscous damping ``[[diag(c), -diag(c)], [-diag(c), diag(c)]]`` of dampers
    between the same DOFs of two nodes (global axes)."""
    return _two_node(_node_blocks(_check_coefficients(c, "damping"), None))
