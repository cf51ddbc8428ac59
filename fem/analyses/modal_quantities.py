"""Modal quantities: rigid-body vectors, participation factors, effective masses, MAC, mode pairing.

Definitions (mass-normalised modes, ``phi^T M phi = I``; e.g. Chopra, *Dynamics of Structures*,
4th ed., sec. 13.2; MSC Nastran Dynamic Analysis User's Guide, "modal effective mass"):

* rigid-body matrix ``R`` (ndof, 6): unit translations x, y, z and unit small rotations about
  axes through ``ref_point``; for a rotation ``theta`` the node at ``X`` moves
  ``u = theta x (X - ref)`` and its rotation DOFs equal ``theta``.
* participation factors ``Gamma = phi^T M R`` (n, 6).
* effective modal masses ``Gamma^2``; summed over all modes they give ``diag(R^T M R)``: the
  total mass in x, y, z and the mass moments of inertia about the reference axes.
* modal assurance criterion ``MAC_ij = (a_i^T W b_j)^2 / ((a_i^T W a_i)(b_j^T W b_j))``,
  ``W = M`` or ``I`` (Allemang & Brown, 1982).
"""

from __future__ import annotations

import numpy as np


def frequencies_hz(omega2) -> np.ndarray:
    """Frequencies ``sqrt(omega^2) / (2 pi)`` [Hz] of eigenvalues ``omega^2`` [(rad/s)^2]; negative
    round-off roots give 0."""
    return np.sqrt(np.clip(np.asarray(omega2, dtype=float), 0.0, None)) / (2.0 * np.pi)


def rigid_body_vectors(coords, ref_point, ndof_per_node: int = 6) -> np.ndarray:
    """Rigid-body displacement vectors of a node set.

    Parameters
    ----------
    coords : (nn, 3) node coordinates [m]
    ref_point : (3,) point the rotations are about [m]
    ndof_per_node : {6, 3}
        6: DOFs ux uy uz rx ry rz; 3: translations only.

    Returns
    -------
    R : (ndof_per_node * nn, 6)
        Columns: translation x, y, z; rotation about x, y, z (1 rad, small rotation).
    """
    X = np.asarray(coords, dtype=float)
    if X.ndim != 2 or X.shape[1] != 3:
        raise ValueError(f"coords must have shape (nn, 3), got {X.shape}")
    if ndof_per_node not in (3, 6):
        raise ValueError(f"ndof_per_node must be 3 or 6, got {ndof_per_node}")
    d = X - np.asarray(ref_point, dtype=float).reshape(1, 3)
    nn = X.shape[0]
    R = np.zeros((nn, ndof_per_node, 6))
    R[:, 0, 0] = R[:, 1, 1] = R[:, 2, 2] = 1.0
    # u = e_k x d
    R[:, 1, 3], R[:, 2, 3] = -d[:, 2], d[:, 1]   # about x: (0, -dz, dy)
    R[:, 0, 4], R[:, 2, 4] = d[:, 2], -d[:, 0]   # about y: (dz, 0, -dx)
    R[:, 0, 5], R[:, 1, 5] = -d[:, 1], d[:, 0]   # about z: (-dy, dx, 0)
    if ndof_per_node == 6:
        R[:, 3, 3] = R[:, 4, 4] = R[:, 5, 5] = 1.0
    return R.reshape(nn * ndof_per_node, 6)


def participation_factors(phi, M, R) -> np.ndarray:
    """Modal participation factors ``Gamma = phi^T M R``.

    Parameters
    ----------
    phi : (ndof, n) mass-normalised modes
    M : (ndof, ndof) mass matrix (sparse or dense)
    R : (ndof, 6) rigid-body vectors (:func:`rigid_body_vectors`)

    Returns
    -------
    (n, 6) [kg^0.5, or kg^0.5 m for rotations]
    """
    return np.asarray(phi).T @ np.asarray(M @ np.asarray(R))


def effective_modal_mass(phi, M, R) -> np.ndarray:
    """Effective modal masses ``Gamma^2`` (n, 6): kg for x, y, z; kg m^2 for the rotations."""
    return participation_factors(phi, M, R) ** 2


def rigid_body_mass(M, R) -> np.ndarray:
    """``diag(R^T M R)`` (6,): total mass in x, y, z and moments of inertia about the ref axes."""
    R = np.asarray(R)
    return np.einsum("ij,ij->j", R, np.asarray(M @ R))


def effective_modal_mass_fractions(phi, M, R) -> np.ndarray:
    """Effective masses as fractions of :func:`rigid_body_mass` (n, 6); each column sums to <= 1."""
    total = rigid_body_mass(M, R)
    return effective_modal_mass(phi, M, R) / np.where(total > 0.0, total, np.inf)


def _weighted(phi, M):
    phi = np.asarray(phi, dtype=float)
    return phi if M is None else np.asarray(M @ phi)


def modal_assurance(phi_a, phi_b, M=None) -> np.ndarray:
    """Modal assurance criterion matrix (na, nb), entries in [0, 1].

    Parameters
    ----------
    phi_a : (ndof, na)
    phi_b : (ndof, nb)
    M : (ndof, ndof), optional
        Weighting; identity when None.
    """
    a = np.asarray(phi_a, dtype=float)
    b = np.asarray(phi_b, dtype=float)
    Wb = _weighted(b, M)
    cross = a.T @ Wb
    na = np.einsum("ij,ij->j", a, _weighted(a, M))
    nb = np.einsum("ij,ij->j", b, Wb)
    return cross**2 / np.outer(na, nb)


def _clusters(freq, rel_tol, zero_tol):
    """Groups of consecutive (sorted) near-equal frequencies, as index arrays."""
    order = np.argsort(freq, kind="stable")
    f = np.abs(np.asarray(freq, dtype=float)[order])
    groups, start = [], 0
    for i in range(1, f.size + 1):
        if i == f.size or not (f[i] - f[i - 1] <= rel_tol * max(f[i], f[i - 1]) or max(f[i], f[i - 1]) <= zero_tol):
            groups.append(order[start:i])
            start = i
    return groups


def _m_orthonormal_basis(V, M):
    """Orthonormal basis (in the M or Euclidean inner product) of the columns of V."""
    G = V.T @ _weighted(V, M)
    w, U = np.linalg.eigh(0.5 * (G + G.T))
    keep = w > 1e-12 * max(w.max(), 1e-300)
    return V @ (U[:, keep] / np.sqrt(w[keep]))


def subspace_mac(phi_a, phi_b, M=None) -> np.ndarray:
    """Squared cosines of the principal angles between two mode subspaces, descending.

    With M-orthonormal bases ``A``, ``B`` these are the squared singular values of ``A^T M B``
    (Bjorck & Golub, Math. Comp. 27 (1973) 579-594); their sum is the sum of the MAC matrix
    over the group, and all equal 1 when the two subspaces coincide.
    """
    A = _m_orthonormal_basis(np.asarray(phi_a, dtype=float), M)
    B = _m_orthonormal_basis(np.asarray(phi_b, dtype=float), M)
    s = np.linalg.svd(A.T @ _weighted(B, M), compute_uv=False)
    return np.clip(s, 0.0, 1.0) ** 2


def pair_modes(freq_a, phi_a, freq_b, phi_b, M=None, rel_tol: float = 1e-6,
               zero_tol: float | None = None) -> list[dict]:
    """Pair two mode sets, repeated roots as subspaces.

    Each set is split into clusters of near-equal frequencies (consecutive sorted values within
    ``rel_tol`` relative, or both below ``zero_tol``, default ``1e-3 max(|freq|)``, so that
    rigid-body roots computed as noise form one cluster). Clusters are matched in frequency
    order; when two matched clusters differ in size the smaller side absorbs its next cluster
    until the sizes agree (a root split in one set, repeated in the other). Each pair is
    compared through the principal angles of the two subspaces (:func:`subspace_mac`), so the
    arbitrary basis one solver picks inside a repeated root does not matter.

    Parameters
    ----------
    freq_a : (na,) frequencies (any unit, same for both sets)
    phi_a : (ndof, na)
    freq_b : (nb,)
    phi_b : (ndof, nb)
    M : (ndof, ndof), optional
        Inner product weighting (identity when None).
    rel_tol : float
    zero_tol : float, optional

    Returns
    -------
    list of dict, one per pair of clusters, with keys ``a``, ``b`` (index arrays into the two
    sets, sorted by frequency), ``freq_a``, ``freq_b`` (sorted frequencies), ``rel_diff`` (max
    |fa - fb| / |fa| over the cluster; 0 for roots that are both below ``zero_tol``), ``mac`` (smallest squared cosine of the
    principal angles: 1 = same subspace) and ``mac_sum`` (sum of the MAC matrix over the
    cluster). Clusters left over at the end of the longer set are not returned.
    """
    fa = np.asarray(freq_a, dtype=float)
    fb = np.asarray(freq_b, dtype=float)
    phi_a = np.asarray(phi_a, dtype=float)
    phi_b = np.asarray(phi_b, dtype=float)
    if zero_tol is None:
        zero_tol = 1e-3 * max(np.abs(fa).max(initial=0.0), np.abs(fb).max(initial=0.0))
    ca = _clusters(fa, rel_tol, zero_tol)
    cb = _clusters(fb, rel_tol, zero_tol)
    pairs = []
    ia = ib = 0
    while ia < len(ca) and ib < len(cb):
        A, B = ca[ia], cb[ib]
        ia += 1
        ib += 1
        while A.size != B.size:
            if A.size < B.size and ia < len(ca):
                A = np.concatenate([A, ca[ia]])
                ia += 1
            elif B.size < A.size and ib < len(cb):
                B = np.concatenate([B, cb[ib]])
                ib += 1
            else:
                break
        if A.size != B.size:
            break
        A = A[np.argsort(fa[A], kind="stable")]
        B = B[np.argsort(fb[B], kind="stable")]
        cos2 = subspace_mac(phi_a[:, A], phi_b[:, B], M)
        both_zero = np.maximum(np.abs(fa[A]), np.abs(fb[B])) <= zero_tol
        denom = np.where(both_zero, 1.0, np.abs(fa[A]))
        rel = np.where(both_zero, 0.0, np.abs(fa[A] - fb[B]) / np.where(denom > 0, denom, 1.0))
        pairs.append({
            "a": A, "b": B, "freq_a": fa[A], "freq_b": fb[B],
            "rel_diff": float(rel.max()),
            "mac": float(cos2.min()) if cos2.size == A.size else 0.0,
            "mac_sum": float(modal_assurance(phi_a[:, A], phi_b[:, B], M).sum()),
        })
    return pairs


__all__ = [
    "effective_modal_mass",
    "effective_modal_mass_fractions",
    "frequencies_hz",
    "modal_assurance",
    "pair_modes",
    "participation_factors",
    "rigid_body_mass",
    "rigid_body_vectors",
    "subspace_mac",
]
