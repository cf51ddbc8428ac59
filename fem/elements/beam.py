"""Two-node 3-D Timoshenko beam: stiffness, lumped mass and end forces.

Element DOFs: ``[ux1 uy1 uz1 rx1 ry1 rz1, ux2 uy2 uz2 rx2 ry2 rz2]``.

Local axes (:func:`beam_local_axes`): ``e_x`` from node 1 to node 2; the
orientation vector ``v`` lies in the local x-z plane, ``e_y = (v x e_x) /
|v x e_x|`` and ``e_z = e_x x e_y``, which is the unit component of ``v``
normal to the axis, so ``e_z . v > 0``.  ``Iy`` resists bending in the x-z
plane (``uz``, ``ry``), ``Iz`` in the x-y plane (``uy``, ``rz``).

Stiffness
    Shear-deformable (Timoshenko) beam, exact for end loads: J. S. Przemieniecki,
    *Theory of Matrix Structural Analysis* (1968), eq. 5.116, with
    ``phi_y = 12 E Iz / (G Asy L^2)`` and ``phi_z = 12 E Iy / (G Asz L^2)``; a shear
    area that is None, 0 or inf gives ``phi = 0`` (Euler-Bernoulli).  The local
    matrix has only four distinct 3x3 blocks, each a combination of the dyads
    ``e_x e_x, e_y e_y, e_z e_z, e_y e_z, e_z e_y``, so the global matrix
    ``T^T K_local T`` is written entry by entry from those dyads in one numba
    pass over the elements (no 12x12 triple product, no temporaries): about
    12x faster than the best numpy formulation tried (batched matmul on the
    dyads plus one gather), which matters for 10^6-element models.

Lumped mass
    Translation: ``rho A L / 2`` per node and direction.
    Rotation, in local axes per node:
    torsion ``rho (Iy + Iz) L / 2``; bending about y ``rho A L^3 / 78 + rho Iy L / 2``,
    about z ``rho A L^3 / 78 + rho Iz L / 2``.
    The ``L^3 / 78`` term is the HRZ lumping of the consistent mass matrix
    (Hinton, Rock & Zienkiewicz, Earthquake Eng. Struct. Dyn. 4 (1976) 245-249:
    diagonal ``(156, 4 L^2) rho A L / 420`` scaled so the translational entries sum
    to ``rho A L``); the ``rho I L / 2`` terms are the section's own rotary
    inertia (Rayleigh beam).  HRZ was chosen over the half-segment value
    ``rho A L^3 / 24`` because it converges faster for bending modes (first three
    modes of a slender 20-element cantilever: HRZ -0.13 %, -0.50 %, -0.90 %;
    ``L^3/24`` -0.16 %, -0.73 %, -1.44 %; no bending rotary mass at all -0.12 %,
    -0.40 %, -0.66 %), and unlike zero rotary mass it keeps every rotational DOF
    massive, which an explicit time integrator and a positive-definite M need.
    Frame invariance: the matrix must be diagonal in global axes, so the local
    rotary tensor ``R^T diag(m_x, m_y, m_z) R`` is reduced to its diagonal
    (``sum_k m_k R_ki^2``).  This is exact for members along a global axis,
    preserves the trace (total rotary inertia) for any orientation and is
    invariant under rotations that permute or flip global axes; for skew members
    the rotary cross terms are dropped (the translational part is isotropic and
    exactly invariant).
"""

from __future__ import annotations

import numpy as np
from hullvib.compiled import njit

HRZ_ROTARY_FACTOR = 1.0 / 78.0
"""Bending rotary lumped mass ``HRZ_ROTARY_FACTOR * rho A L^3`` per node."""

_ZERO_LENGTH_RTOL = 1e-10
_PARALLEL_SINE_TOL = 1e-6


def _kernel_array(x) -> np.ndarray:
    """C-contiguous, writeable float64 (one numba specialisation per kernel)."""
    return np.require(x, dtype=np.float64, requirements="CAW")


def _as_elements(xyz, orientation):
    xyz = _kernel_array(xyz)
    if xyz.ndim != 3 or xyz.shape[1:] != (2, 3):
        raise ValueError(f"xyz must have shape (ne, 2, 3), got {xyz.shape}")
    v = _kernel_array(np.broadcast_to(np.asarray(orientation, dtype=float), (xyz.shape[0], 3)))
    return xyz, v


def _per_element(value, ne: int) -> np.ndarray:
    return _kernel_array(np.broadcast_to(np.asarray(value, dtype=float), (ne,)))


def _inverse_shear_area(As, ne: int) -> np.ndarray:
    if As is None:
        return np.zeros(ne)
    As = _per_element(As, ne)
    with np.errstate(divide="ignore"):
        return np.where(np.isfinite(As) & (As > 0.0), 1.0 / np.where(As > 0.0, As, 1.0), 0.0)


# The beam kernels run serially: a model has thousands of beams, not hundreds of thousands (3,606
# on the 1M-DOF hull), and serial kernels compile in 0.9 s instead of 2.2 s (parfor lowering)
# A zero length, or an orientation vector along the axis, gives NaN axes (the model rejects both first)
@njit(cache=True)
def _axes_kernel(xyz, v, axes, length):
    for e in range(xyz.shape[0]):
        dx = xyz[e, 1, 0] - xyz[e, 0, 0]
        dy = xyz[e, 1, 1] - xyz[e, 0, 1]
        dz = xyz[e, 1, 2] - xyz[e, 0, 2]
        L = np.sqrt(dx * dx + dy * dy + dz * dz)
        d = L if L > 0.0 else np.nan
        x0, x1, x2 = dx / d, dy / d, dz / d
        y0 = v[e, 1] * x2 - v[e, 2] * x1
        y1 = v[e, 2] * x0 - v[e, 0] * x2
        y2 = v[e, 0] * x1 - v[e, 1] * x0
        n = np.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
        n = n if n > 0.0 else np.nan
        y0, y1, y2 = y0 / n, y1 / n, y2 / n
        axes[e, 0, 0], axes[e, 0, 1], axes[e, 0, 2] = x0, x1, x2
        axes[e, 1, 0], axes[e, 1, 1], axes[e, 1, 2] = y0, y1, y2
        axes[e, 2, 0] = x1 * y2 - x2 * y1
        axes[e, 2, 1] = x2 * y0 - x0 * y2
        axes[e, 2, 2] = x0 * y1 - x1 * y0
        length[e] = L


def _axes_and_length(xyz, v):
    ne = xyz.shape[0]
    axes = np.empty((ne, 3, 3))
    length = np.empty(ne)
    _axes_kernel(xyz, v, axes, length)
    return axes, length


@njit(cache=True)
def _stiffness_kernel(axes, L, E, G, A, Iy, Iz, J, inv_asy, inv_asz, out):
    # Global blocks (T, S, R11, R12 of the module docstring) laid out as
    #   [  T    S   -T    S  ]
    #   [  S'  R11 -S'   R12 ]
    #   [ -T   -S    T   -S  ]
    #   [  S'  R12 -S'   R11 ]
    for e in range(axes.shape[0]):
        l = L[e]
        l2 = l * l
        phi_y = 12.0 * E[e] * Iz[e] * inv_asy[e] / (G[e] * l2)
        phi_z = 12.0 * E[e] * Iy[e] * inv_asz[e] / (G[e] * l2)
        cz = E[e] * Iz[e] / ((1.0 + phi_y) * l2 * l)  # x-y plane bending (uy, rz)
        cy = E[e] * Iy[e] / ((1.0 + phi_z) * l2 * l)  # x-z plane bending (uz, ry)
        axial = E[e] * A[e] / l
        torsion = G[e] * J[e] / l
        t_y, t_z = 12.0 * cz, 12.0 * cy
        s_z, s_y = 6.0 * l * cz, 6.0 * l * cy
        r11_y, r11_z = (4.0 + phi_z) * l2 * cy, (4.0 + phi_y) * l2 * cz
        r12_y, r12_z = (2.0 - phi_z) * l2 * cy, (2.0 - phi_y) * l2 * cz
        o = out[e]
        for i in range(3):
            xi, yi, zi = axes[e, 0, i], axes[e, 1, i], axes[e, 2, i]
            for j in range(3):
                xj, yj, zj = axes[e, 0, j], axes[e, 1, j], axes[e, 2, j]
                xx, yy, zz, yz, zy = xi * xj, yi * yj, zi * zj, yi * zj, zi * yj
                t = axial * xx + t_y * yy + t_z * zz
                s = s_z * yz - s_y * zy
                st = s_z * zy - s_y * yz
                r11 = torsion * xx + r11_y * yy + r11_z * zz
                r12 = -torsion * xx + r12_y * yy + r12_z * zz
                o[i, j] = t
                o[i, 3 + j] = s
                o[i, 6 + j] = -t
                o[i, 9 + j] = s
                o[3 + i, j] = st
                o[3 + i, 3 + j] = r11
                o[3 + i, 6 + j] = -st
                o[3 + i, 9 + j] = r12
                o[6 + i, j] = -t
                o[6 + i, 3 + j] = -s
                o[6 + i, 6 + j] = t
                o[6 + i, 9 + j] = -s
                o[9 + i, j] = st
                o[9 + i, 3 + j] = r12
                o[9 + i, 6 + j] = -st
                o[9 + i, 9 + j] = r11


def _stiffness(axes, length, E, G, A, Iy, Iz, J, Asy, Asz):
    ne = axes.shape[0]
    out = np.empty((ne, 12, 12))
    props = [_per_element(x, ne) for x in (E, G, A, Iy, Iz, J)]
    _stiffness_kernel(axes, length, *props, _inverse_shear_area(Asy, ne), _inverse_shear_area(Asz, ne), out)
    return out


@njit(cache=True)
def _lumped_mass_kernel(axes, L, rho, A, Iy, Iz, bending_factor, out):
    for e in range(axes.shape[0]):
        half = 0.5 * rho[e] * L[e]
        bending = bending_factor * rho[e] * A[e] * L[e] ** 3
        m_x = half * (Iy[e] + Iz[e])
        m_y = bending + half * Iy[e]
        m_z = bending + half * Iz[e]
        for i in range(3):
            rot = m_x * axes[e, 0, i] ** 2 + m_y * axes[e, 1, i] ** 2 + m_z * axes[e, 2, i] ** 2
            out[e, i] = half * A[e]
            out[e, 6 + i] = half * A[e]
            out[e, 3 + i] = rot
            out[e, 9 + i] = rot


def _offsets(offset, ne: int):
    """(ne, 2, 3) end offsets (node -> beam axis, global components) or None when all are zero.

    ``offset`` is None, (3,) (both ends, every element), (ne, 3) (both ends) or (ne, 2, 3).
    """
    if offset is None:
        return None
    w = np.asarray(offset, dtype=float)
    if w.shape == (3,):
        w = np.broadcast_to(w, (ne, 2, 3))
    elif w.shape == (ne, 3):
        w = np.broadcast_to(w[:, None, :], (ne, 2, 3))
    elif w.shape != (ne, 2, 3):
        raise ValueError(f"beam offsets must have shape (3,), ({ne}, 3) or ({ne}, 2, 3), got {w.shape}")
    if not np.any(w):
        return None
    return np.ascontiguousarray(w)


def beam_offset_transform(offset) -> np.ndarray:
    """(ne, 12, 12) rigid-offset transformation ``u_axis = T u_node`` of eccentric beams.

    The beam axis end ``a`` lies at ``x_node + w_a`` and is tied rigidly to the node (Nastran
    CBAR/CBEAM WA, WB; Abaqus beam section offset): ``u_axis = u + theta x w_a``,
    ``theta_axis = theta``, i.e. ``T_a = [[I, -[w_a]x], [0, I]]`` per end. Element matrices on the
    axis become ``T^T K T`` on the nodes (and the same for the mass).

    Parameters
    ----------
    offset : (ne, 2, 3) float
        End offsets ``w_a``, global components.
    """
    w = np.asarray(offset, dtype=float)
    ne = w.shape[0]
    T = np.zeros((ne, 12, 12))
    T[:, np.arange(12), np.arange(12)] = 1.0
    for a in range(2):
        wx, wy, wz = w[:, a, 0], w[:, a, 1], w[:, a, 2]
        r = 6 * a
        # -[w]x : theta -> -(w x theta)
        T[:, r + 0, r + 4], T[:, r + 0, r + 5] = wz, -wy
        T[:, r + 1, r + 3], T[:, r + 1, r + 5] = -wz, wx
        T[:, r + 2, r + 3], T[:, r + 2, r + 4] = wy, -wx
    return T


def _on_nodes(matrices, T):
    """T^T A T for (ne, 12, 12) element matrices on the offset axis."""
    return np.einsum("eki,ekl,elj->eij", T, matrices, T)


def beam_local_axes(xyz, orientation) -> np.ndarray:
    """Local axes of each beam element.

    Parameters
    ----------
    xyz : (ne, 2, 3)
        Node coordinates.
    orientation : (ne, 3) or (3,)
        Vector in the local x-z plane, not parallel to the axis.

    Returns
    -------
    (ne, 3, 3)
        Rows ``e_x, e_y, e_z``: ``e_x`` along the axis, ``e_y = v x e_x / |.|``,
        ``e_z = e_x x e_y`` (so ``e_z . v > 0``).  NaN rows for elements flagged
        by :func:`beam_geometry_problems`.
    """
    xyz, v = _as_elements(xyz, orientation)
    return _axes_and_length(xyz, v)[0]


def beam_geometry_problems(xyz, orientation) -> tuple[np.ndarray, np.ndarray]:
    """Flag elements whose local axes are undefined.

    Returns
    -------
    zero_length : (ne,) bool
        ``L <= 1e-10 * (|x1| + |x2|)`` (or exactly zero).
    parallel : (ne,) bool
        Orientation vector zero or within ``1e-6`` rad of the element axis
        (False where ``zero_length``).
    """
    xyz, v = _as_elements(xyz, orientation)
    axis = xyz[:, 1] - xyz[:, 0]
    length = np.linalg.norm(axis, axis=1)
    scale = np.linalg.norm(xyz[:, 0], axis=1) + np.linalg.norm(xyz[:, 1], axis=1)
    zero_length = (length == 0.0) | (length <= _ZERO_LENGTH_RTOL * scale)
    vnorm = np.linalg.norm(v, axis=1)
    sine_times_norms = np.linalg.norm(np.cross(v, axis), axis=1)
    parallel = ~zero_length & ((vnorm == 0.0) | (sine_times_norms <= _PARALLEL_SINE_TOL * vnorm * length))
    return zero_length, parallel


def beam_stiffness(xyz, orientation, E, G, A, Iy, Iz, J, Asy=None, Asz=None, offset=None) -> np.ndarray:
    """Global stiffness matrices of 3-D Timoshenko beams.

    Parameters
    ----------
    xyz : (ne, 2, 3)
        Node coordinates.
    orientation : (ne, 3) or (3,)
        Vector in the local x-z plane (see :func:`beam_local_axes`).
    E, G, A, Iy, Iz, J : scalar or (ne,)
        Young's and shear moduli, area, second moments (``Iy`` about local y),
        torsion constant.
    Asy, Asz : None, scalar or (ne,)
        Shear areas for shear along local y / z; None, 0 or inf: no shear
        deformation.
    offset : None, (3,), (ne, 3) or (ne, 2, 3)
        Eccentricity: vector from each node to its end of the beam axis (global components),
        the axis tied rigidly to the nodes (:func:`beam_offset_transform`). None: axis on the nodes.

    Returns
    -------
    (ne, 12, 12)
        Symmetric, in global DOFs (Przemieniecki 1968, eq. 5.116).
    """
    xyz, v = _as_elements(xyz, orientation)
    w = _offsets(offset, xyz.shape[0])
    if w is not None:
        xyz = _kernel_array(xyz + w)
    axes, length = _axes_and_length(xyz, v)
    K = _stiffness(axes, length, E, G, A, Iy, Iz, J, Asy, Asz)
    return K if w is None else _on_nodes(K, beam_offset_transform(w))


def beam_lumped_mass(xyz, orientation, rho, A, Iy, Iz) -> np.ndarray:
    """Diagonal lumped mass of 3-D beams in global DOFs (scheme: module docstring).

    Parameters
    ----------
    xyz : (ne, 2, 3)
    orientation : (ne, 3) or (3,)
    rho, A, Iy, Iz : scalar or (ne,)
        Density, area, second moments.

    Returns
    -------
    (ne, 12)
        Diagonal of the element mass matrix.
    """
    xyz, v = _as_elements(xyz, orientation)
    ne = xyz.shape[0]
    axes, length = _axes_and_length(xyz, v)
    out = np.empty((ne, 12))
    _lumped_mass_kernel(axes, length, *(_per_element(x, ne) for x in (rho, A, Iy, Iz)), HRZ_ROTARY_FACTOR, out)
    return out


def beam_consistent_mass(xyz, orientation, rho, A, Iy, Iz, offset=None) -> np.ndarray:
    """Consistent mass of 3-D beams in global DOFs, shape (ne, 12, 12).

    Local matrix (Przemieniecki, *Theory of Matrix Structural Analysis*, 1968, eq. 11.x, the
    Euler-Bernoulli interpolation: linear axial and torsion, cubic Hermite bending), with the
    section's rotary inertia (Rayleigh beam):

    * axial ``rho A L / 6 [[2, 1], [1, 2]]``, torsion ``rho (Iy + Iz) L / 6 [[2, 1], [1, 2]]``;
    * bending in x-y (``uy``, ``rz``): ``rho A L / 420 [[156, 22L, 54, -13L], [22L, 4L^2, 13L, -3L^2],
      [54, 13L, 156, -22L], [-13L, -3L^2, -22L, 4L^2]]`` plus ``rho Iz / (30 L) [[36, 3L, -36, 3L],
      [3L, 4L^2, -3L, -L^2], [-36, -3L, 36, -3L], [3L, -L^2, -3L, 4L^2]]``;
    * bending in x-z (``uz``, ``ry``, with ``ry = -dw/dx``): the same with the signs of the ``L``
      (odd) coupling terms reversed and ``Iy``.

    The shear-deformable (Timoshenko) stiffness is paired with this Euler-Bernoulli mass (no
    ``phi`` terms), which is accurate while ``phi`` is small (slender members). Global
    ``T^T M_local T``, ``T = blockdiag(R, R, R, R)`` with ``R`` the local axes.

    With an ``offset`` (as in :func:`beam_stiffness`) the matrix is built on the offset axis
    and transformed to the nodes by the rigid offset (``T^T M T``): the mass then couples the
    nodes' translations and rotations (parallel-axis terms included).

    Parameters
    ----------
    xyz : (ne, 2, 3)
    orientation : (ne, 3) or (3,)
    rho, A, Iy, Iz : scalar or (ne,)
    offset : None, (3,), (ne, 3) or (ne, 2, 3)
    """
    xyz, v = _as_elements(xyz, orientation)
    ne = xyz.shape[0]
    w = _offsets(offset, ne)
    if w is not None:
        xyz = _kernel_array(xyz + w)
    axes, L = _axes_and_length(xyz, v)
    rho, A, Iy, Iz = (_per_element(x, ne) for x in (rho, A, Iy, Iz))
    m = np.zeros((ne, 12, 12))
    mA = rho * A * L
    ax = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0
    for k, mk in ((0, mA), (3, rho * (Iy + Iz) * L)):
        m[:, k::6, k::6] += mk[:, None, None] * ax
    one = np.ones(ne)

    def hermite(sign):
        Ls = sign * L
        return np.stack([np.stack([156 * one, 22 * Ls, 54 * one, -13 * Ls], -1),
                         np.stack([22 * Ls, 4 * L * L, 13 * Ls, -3 * L * L], -1),
                         np.stack([54 * one, 13 * Ls, 156 * one, -22 * Ls], -1),
                         np.stack([-13 * Ls, -3 * L * L, -22 * Ls, 4 * L * L], -1)], -2)

    def rotary(sign):
        Ls = sign * L
        return np.stack([np.stack([36 * one, 3 * Ls, -36 * one, 3 * Ls], -1),
                         np.stack([3 * Ls, 4 * L * L, -3 * Ls, -L * L], -1),
                         np.stack([-36 * one, -3 * Ls, 36 * one, -3 * Ls], -1),
                         np.stack([3 * Ls, -L * L, -3 * Ls, 4 * L * L], -1)], -2)

    for dofs, sign, I in (([1, 5, 7, 11], 1.0, Iz), ([2, 4, 8, 10], -1.0, Iy)):
        blk = (mA / 420.0)[:, None, None] * hermite(sign) + (rho * I / (30.0 * L))[:, None, None] * rotary(sign)
        m[:, np.array(dofs)[:, None], np.array(dofs)[None, :]] += blk
    T = np.zeros((ne, 12, 12))
    for b in range(4):
        T[:, 3 * b:3 * b + 3, 3 * b:3 * b + 3] = axes
    M = _on_nodes(m, T)
    return M if w is None else _on_nodes(M, beam_offset_transform(w))


def beam_end_forces(xyz, orientation, E, G, A, Iy, Iz, J, Asy, Asz, u_e, offset=None) -> np.ndarray:
    """Section forces at both ends of each beam, in local axes.

    Parameters
    ----------
    xyz, orientation, E, G, A, Iy, Iz, J, Asy, Asz
        As :func:`beam_stiffness`.
    u_e : (ne, 12)
        Element displacements in global DOFs.
    offset : as in :func:`beam_stiffness`; the forces are those of the offset axis.

    Returns
    -------
    (ne, 12)
        ``[N, Vy, Vz, T, My, Mz]`` at node 1 then node 2: stress resultants on
        the cross-section face whose outward normal is ``+e_x`` (N > 0 in
        tension; moments as right-hand vectors along the local axes).  With
        ``f = K_local u_local`` the nodal forces on the element, the values are
        ``-f`` at node 1 and ``+f`` at node 2.
    """
    xyz, v = _as_elements(xyz, orientation)
    ne = xyz.shape[0]
    u_e = np.asarray(u_e, dtype=float)
    w = _offsets(offset, ne)
    if w is not None:
        xyz = _kernel_array(xyz + w)
        u_e = np.einsum("eij,ej->ei", beam_offset_transform(w), u_e)
    axes, length = _axes_and_length(xyz, v)
    u_local = np.einsum("eij,eaj->eai", axes, u_e.reshape(ne, 4, 3)).reshape(ne, 12)
    k_local = _stiffness(_kernel_array(np.broadcast_to(np.eye(3), (ne, 3, 3))), length,
                         E, G, A, Iy, Iz, J, Asy, Asz)
    f = np.einsum("eij,ej->ei", k_local, u_local)
    f[:, :6] *= -1.0
    return f
