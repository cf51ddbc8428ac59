"""Flat-facet shell helpers shared by the MITC4 quad and the DKT/Allman triangle.

* Local frame and mean-plane geometry of 3- and 4-node facets (:func:`shell_local_frame`,
  :func:`flat_element_geometry`): quad ``e3`` along the cross product of the diagonals,
  ``e1`` the projected mean edge direction; triangle ``e1`` along edge 1-2.
* Warping / offset correction: the flat element sits on the mean plane (plus the offset
  along ``e3``) and is joined to the real nodes by rigid links along the normal (MacNeal,
  Finite Elements: Their Design and Performance, 1994, ch. 6); :func:`rigid_link_and_rotate`
  and :func:`global_to_flat` apply that link and the rotation to global axes.
* Plane-stress material matrix, lumped mass (translational ``rho t A / nn``, isotropic
  rotary ``rho t^3 / 12 A / nn`` per node), surface von Mises stress.
* Input checks and the batched drivers that run an element's numba kernels.

Node DOFs are ux, uy, uz, rx, ry, rz in global axes, element DOF ``6*a + j``. Local
membrane DOFs per node are (u, v, theta_z), plate DOFs (w, rx, ry).
"""

from __future__ import annotations

import numpy as np
from hullvib.compiled import njit

from hullvib.errors import InputError

#: Drilling penalty gamma = DRILL_PENALTY_RATIO * G (Hughes & Brezzi 1989 and
#: Ibrahimbegovic et al. 1990 recommend gamma = G; results are insensitive to it).
DRILL_PENALTY_RATIO = 1.0
#: Elements per task of the parallel element loops (one set of work arrays per task).
ELEMENTS_PER_CHUNK = 512


# ----------------------------------------------------------------------------------
# input checks
# ----------------------------------------------------------------------------------
def per_element_property(value, ne: int, name: str, positive: bool = True) -> np.ndarray:
    """A scalar or (ne,) property as a finite (ne,) float array (> 0 unless ``positive`` is False)."""
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=float), (ne,)).copy()
    except (ValueError, TypeError):
        raise InputError(f"{name} must be a scalar or have shape ({ne},)", key=name) from None
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite", key=name)
    if positive and np.any(arr <= 0.0):
        raise InputError(f"{name} must be > 0", key=name)
    return arr


def check_shell_material(ne, thickness, E, nu, offset):
    """Checked (ne,) thickness, E, nu (in (-1, 0.5)) and offset (0 if None)."""
    t = per_element_property(thickness, ne, "thickness")
    E = per_element_property(E, ne, "E")
    nu = per_element_property(nu, ne, "nu", positive=False)
    if np.any(nu <= -1.0) or np.any(nu >= 0.5):
        raise InputError("nu must lie in (-1, 0.5)", key="nu")
    off = np.zeros(ne) if offset is None else per_element_property(offset, ne, "offset", positive=False)
    return t, E, nu, off


def check_element_coordinates(xyz, nn: int) -> np.ndarray:
    """Finite, C-contiguous float element coordinates of shape (ne, nn, 3)."""
    xyz = np.ascontiguousarray(xyz, dtype=float)
    if xyz.ndim != 3 or xyz.shape[1:] != (nn, 3):
        raise InputError(f"element coordinates must have shape (ne, {nn}, 3), got {xyz.shape}")
    if not np.all(np.isfinite(xyz)):
        raise InputError("element coordinates must be finite")
    return xyz


# ----------------------------------------------------------------------------------
# geometry
# ----------------------------------------------------------------------------------
_GEOMETRY_ERRORS = {
    1: "zero area (the normal is undefined)",
    2: "collapsed edges (the local e1 direction is undefined)",
    3: "not convex (or has collinear edges) in its mean plane",
}


@njit(cache=True)
def _frame_from(ax, ay, az, nx, ny, nz, R):
    """R rows e1, e2, e3 from a normal n and an in-plane direction a; returns a status code."""
    nn = np.sqrt(nx * nx + ny * ny + nz * nz)
    scale = max(abs(ax), abs(ay), abs(az))
    if not nn > 0.0:
        return 1
    nx /= nn
    ny /= nn
    nz /= nn
    d = ax * nx + ay * ny + az * nz
    ax -= d * nx
    ay -= d * ny
    az -= d * nz
    na = np.sqrt(ax * ax + ay * ay + az * az)
    if not na > 1e-12 * scale:
        return 2
    ax /= na
    ay /= na
    az /= na
    R[0, 0], R[0, 1], R[0, 2] = ax, ay, az
    R[1, 0] = ny * az - nz * ay
    R[1, 1] = nz * ax - nx * az
    R[1, 2] = nx * ay - ny * ax
    R[2, 0], R[2, 1], R[2, 2] = nx, ny, nz
    return 0


@njit(cache=True)
def _element_geometry_kernel(xyz, offset, R, xl, z, area, status):
    """Frame, mean-plane coordinates about the centroid, link lengths, area, status (nn = 3 or 4)."""
    ne = xyz.shape[0]
    nn = xyz.shape[1]
    for e in range(ne):
        x = xyz[e]
        if nn == 4:
            d1x, d1y, d1z = x[2, 0] - x[0, 0], x[2, 1] - x[0, 1], x[2, 2] - x[0, 2]
            d2x, d2y, d2z = x[3, 0] - x[1, 0], x[3, 1] - x[1, 1], x[3, 2] - x[1, 2]
            ax = x[1, 0] - x[0, 0] + x[2, 0] - x[3, 0]
            ay = x[1, 1] - x[0, 1] + x[2, 1] - x[3, 1]
            az = x[1, 2] - x[0, 2] + x[2, 2] - x[3, 2]
        else:
            d1x, d1y, d1z = x[1, 0] - x[0, 0], x[1, 1] - x[0, 1], x[1, 2] - x[0, 2]
            d2x, d2y, d2z = x[2, 0] - x[0, 0], x[2, 1] - x[0, 1], x[2, 2] - x[0, 2]
            ax, ay, az = d1x, d1y, d1z
        nx = d1y * d2z - d1z * d2y
        ny = d1z * d2x - d1x * d2z
        nz = d1x * d2y - d1y * d2x
        area[e] = 0.5 * np.sqrt(nx * nx + ny * ny + nz * nz)
        scale = 0.0
        for a in range(nn):
            for i in range(3):
                scale = max(scale, abs(x[a, i] - x[0, i]))
        if not area[e] > 1e-14 * scale * scale:
            status[e] = 1
            continue
        st = _frame_from(ax, ay, az, nx, ny, nz, R[e])
        status[e] = st
        if st != 0:
            continue
        cx = 0.0
        cy = 0.0
        cz = 0.0
        for a in range(nn):
            cx += x[a, 0] / nn
            cy += x[a, 1] / nn
            cz += x[a, 2] / nn
        for a in range(nn):
            px, py, pz = x[a, 0] - cx, x[a, 1] - cy, x[a, 2] - cz
            xl[e, a, 0] = R[e, 0, 0] * px + R[e, 0, 1] * py + R[e, 0, 2] * pz
            xl[e, a, 1] = R[e, 1, 0] * px + R[e, 1, 1] * py + R[e, 1, 2] * pz
            # flat element nodes sit at (projection + offset e3): link vector (offset - h_a) e3
            z[e, a] = offset[e] - (R[e, 2, 0] * px + R[e, 2, 1] * py + R[e, 2, 2] * pz)
        if nn == 4:
            # the bilinear map is invertible iff the corner Jacobians are positive
            cmax = 0.0
            cmin = np.inf
            for a in range(4):
                b = (a + 1) % 4
                c = (a + 3) % 4
                cr = ((xl[e, b, 0] - xl[e, a, 0]) * (xl[e, c, 1] - xl[e, a, 1])
                      - (xl[e, b, 1] - xl[e, a, 1]) * (xl[e, c, 0] - xl[e, a, 0]))
                cmax = max(cmax, cr)
                cmin = min(cmin, cr)
            if not cmin > 1e-12 * cmax:
                status[e] = 3


def flat_element_geometry(xyz, offset=None):
    """Frame R (ne,3,3), mean-plane coordinates xl (ne,nn,2), link lengths z (ne,nn), area (ne,).

    Raises InputError for degenerate or (quad) non-convex elements.
    """
    ne, nn = xyz.shape[:2]
    off = np.zeros(ne) if offset is None else offset
    R = np.zeros((ne, 3, 3))
    xl = np.zeros((ne, nn, 2))
    z = np.zeros((ne, nn))
    area = np.zeros(ne)
    status = np.zeros(ne, dtype=np.int64)
    if ne:
        _element_geometry_kernel(xyz, off, R, xl, z, area, status)
    bad = np.flatnonzero(status)
    if bad.size:
        kind = "quad" if nn == 4 else "triangle"
        raise InputError(f"{bad.size} degenerate {kind} element(s), first {bad[:10].tolist()}: "
                         f"{_GEOMETRY_ERRORS[int(status[bad[0]])]}")
    return R, xl, z, area


def shell_local_frame(xyz: np.ndarray) -> np.ndarray:
    """Local element frame of 4-node (quad) or 3-node (triangle) shell elements.

    Quad: ``e3`` is the unit normal along the cross product of the diagonals
    ``(x3 - x1) x (x4 - x2)``; ``e1`` is the mean edge direction
    ``x2 - x1 + x3 - x4`` projected onto the mean plane (normal ``e3``);
    ``e2 = e3 x e1``.  Triangle: ``e1`` along edge 1-2, ``e3`` along
    ``(x2 - x1) x (x3 - x1)``, ``e2 = e3 x e1``.  Nodes are counter-clockwise
    about ``e3`` by construction.

    Parameters
    ----------
    xyz : (ne, 4, 3) or (ne, 3, 3) float
        Global node coordinates.

    Returns
    -------
    (ne, 3, 3) float
        Rows are e1, e2, e3 in global components (local = R @ global).
    """
    xyz = np.ascontiguousarray(xyz, dtype=float)
    if xyz.ndim != 3 or xyz.shape[2] != 3 or xyz.shape[1] not in (3, 4):
        raise InputError(f"element coordinates must have shape (ne, 4, 3) or (ne, 3, 3), got {xyz.shape}")
    return flat_element_geometry(xyz)[0]



# ----------------------------------------------------------------------------------
# numba kernels: rigid link + rotation, material
# ----------------------------------------------------------------------------------
@njit(cache=True)
def rigid_link_and_rotate(Kf, z, R, nn, out):
    """out = T^T W^T Kf W T for nn nodes.

    W is the rigid link flat <- node (u_f = u + z ry, v_f = v - z rx, local axes),
    T = blockdiag(R) (local = R @ global).
    """
    nd = 6 * nn
    for a in range(nn):
        za = z[a]
        if za != 0.0:
            for r in range(nd):
                Kf[r, 6 * a + 4] += za * Kf[r, 6 * a]
                Kf[r, 6 * a + 3] -= za * Kf[r, 6 * a + 1]
            for c in range(nd):
                Kf[6 * a + 4, c] += za * Kf[6 * a, c]
                Kf[6 * a + 3, c] -= za * Kf[6 * a + 1, c]
    nb = 2 * nn
    for I in range(nb):
        for J in range(I, nb):
            r0 = 3 * I
            c0 = 3 * J
            # tmp = Kblock @ R
            t00 = Kf[r0, c0] * R[0, 0] + Kf[r0, c0 + 1] * R[1, 0] + Kf[r0, c0 + 2] * R[2, 0]
            t01 = Kf[r0, c0] * R[0, 1] + Kf[r0, c0 + 1] * R[1, 1] + Kf[r0, c0 + 2] * R[2, 1]
            t02 = Kf[r0, c0] * R[0, 2] + Kf[r0, c0 + 1] * R[1, 2] + Kf[r0, c0 + 2] * R[2, 2]
            t10 = Kf[r0 + 1, c0] * R[0, 0] + Kf[r0 + 1, c0 + 1] * R[1, 0] + Kf[r0 + 1, c0 + 2] * R[2, 0]
            t11 = Kf[r0 + 1, c0] * R[0, 1] + Kf[r0 + 1, c0 + 1] * R[1, 1] + Kf[r0 + 1, c0 + 2] * R[2, 1]
            t12 = Kf[r0 + 1, c0] * R[0, 2] + Kf[r0 + 1, c0 + 1] * R[1, 2] + Kf[r0 + 1, c0 + 2] * R[2, 2]
            t20 = Kf[r0 + 2, c0] * R[0, 0] + Kf[r0 + 2, c0 + 1] * R[1, 0] + Kf[r0 + 2, c0 + 2] * R[2, 0]
            t21 = Kf[r0 + 2, c0] * R[0, 1] + Kf[r0 + 2, c0 + 1] * R[1, 1] + Kf[r0 + 2, c0 + 2] * R[2, 1]
            t22 = Kf[r0 + 2, c0] * R[0, 2] + Kf[r0 + 2, c0 + 1] * R[1, 2] + Kf[r0 + 2, c0 + 2] * R[2, 2]
            for i in range(3):
                out[r0 + i, c0] = R[0, i] * t00 + R[1, i] * t10 + R[2, i] * t20
                out[r0 + i, c0 + 1] = R[0, i] * t01 + R[1, i] * t11 + R[2, i] * t21
                out[r0 + i, c0 + 2] = R[0, i] * t02 + R[1, i] * t12 + R[2, i] * t22
            if J > I:
                for i in range(3):
                    for j in range(3):
                        out[c0 + j, r0 + i] = out[r0 + i, c0 + j]


@njit(cache=True)
def global_to_flat(u, z, R, nn, d):
    """d = W T u: global element displacements -> flat-element local displacements."""
    for a in range(nn):
        for blk in range(2):
            b = 6 * a + 3 * blk
            for i in range(3):
                d[b + i] = R[i, 0] * u[b] + R[i, 1] * u[b + 1] + R[i, 2] * u[b + 2]
        d[6 * a] += z[a] * d[6 * a + 4]
        d[6 * a + 1] -= z[a] * d[6 * a + 3]


@njit(cache=True)
def plane_stress_matrix(E, nu, fac, D):
    """D (3, 3) = fac * isotropic plane-stress matrix E / (1 - nu^2) [[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]]."""
    c = fac * E / (1.0 - nu * nu)
    D[0, 0] = c
    D[0, 1] = c * nu
    D[0, 2] = 0.0
    D[1, 0] = c * nu
    D[1, 1] = c
    D[1, 2] = 0.0
    D[2, 0] = 0.0
    D[2, 1] = 0.0
    D[2, 2] = c * 0.5 * (1.0 - nu)


def membrane_plate_dof_maps(nn: int) -> tuple[np.ndarray, np.ndarray]:
    """Element DOFs of the local membrane (u, v, theta_z) and plate (w, rx, ry) DOFs, each (3 nn,)."""
    mmap = np.array([6 * a + j for a in range(nn) for j in (0, 1, 5)], dtype=np.int64)
    pmap = np.array([6 * a + j for a in range(nn) for j in (2, 3, 4)], dtype=np.int64)
    return mmap, pmap


def lumped_shell_mass(area, thickness, rho, nn):
    """(ne, 6 nn) diagonal lumped mass: ``rho t A / nn`` on each translation and the isotropic
    ``rho t^3 / 12 * A / nn`` on each rotation of every node."""
    m_t = rho * thickness * area / nn
    m_r = rho * thickness ** 3 / 12.0 * area / nn
    per_node = np.concatenate([np.repeat(m_t[:, None], 3, 1), np.repeat(m_r[:, None], 3, 1)], axis=1)
    return np.tile(per_node, (1, nn))


@njit(cache=True)
def _consistent_mass_kernel(R, xl, z, t, rho, out):
    """out[e] = T^T W^T M_flat W T with M_flat the consistent mass of the flat element (nn = 3 or 4).

    M_flat = rho t int N_a N_b dA on each translation and rho t^3/12 int N_a N_b dA on each rotation
    (N linear / bilinear; quad: 2x2 Gauss, exact). W, T: the rigid link and rotation of the stiffness.
    """
    ne = xl.shape[0]
    nn = xl.shape[1]
    nd = 6 * nn
    Mf = np.empty((nd, nd))
    S = np.empty((nn, nn))
    g = 1.0 / np.sqrt(3.0)
    for e in range(ne):
        x = xl[e]
        S[:, :] = 0.0
        if nn == 3:
            area = 0.5 * ((x[1, 0] - x[0, 0]) * (x[2, 1] - x[0, 1]) - (x[2, 0] - x[0, 0]) * (x[1, 1] - x[0, 1]))
            for a in range(3):
                for b in range(3):
                    S[a, b] = area / 12.0 * (2.0 if a == b else 1.0)
        else:
            for ig in range(4):
                xi = g if ig == 1 or ig == 2 else -g
                eta = g if ig >= 2 else -g
                x_xi = 0.0
                y_xi = 0.0
                x_eta = 0.0
                y_eta = 0.0
                N = np.empty(4)
                for a in range(4):
                    sa = -1.0 if a == 0 or a == 3 else 1.0
                    ta = -1.0 if a < 2 else 1.0
                    N[a] = 0.25 * (1.0 + sa * xi) * (1.0 + ta * eta)
                    x_xi += 0.25 * sa * (1.0 + ta * eta) * x[a, 0]
                    y_xi += 0.25 * sa * (1.0 + ta * eta) * x[a, 1]
                    x_eta += 0.25 * ta * (1.0 + sa * xi) * x[a, 0]
                    y_eta += 0.25 * ta * (1.0 + sa * xi) * x[a, 1]
                det = x_xi * y_eta - y_xi * x_eta
                for a in range(4):
                    for b in range(4):
                        S[a, b] += N[a] * N[b] * det
        mt = rho[e] * t[e]
        mr = rho[e] * t[e] ** 3 / 12.0
        Mf[:, :] = 0.0
        for a in range(nn):
            for b in range(nn):
                for i in range(3):
                    Mf[6 * a + i, 6 * b + i] = mt * S[a, b]
                    Mf[6 * a + 3 + i, 6 * b + 3 + i] = mr * S[a, b]
        rigid_link_and_rotate(Mf, z[e], R[e], nn, out[e])


def flat_shell_consistent_mass(xyz, nn, thickness, rho, offset) -> np.ndarray:
    """(ne, 6 nn, 6 nn) consistent mass in global DOFs (:func:`_consistent_mass_kernel`): the element's
    linear / bilinear interpolation of the translations and of all three rotations (isotropic rotary
    inertia ``rho t^3 / 12``, on the drilling rotation too), on the flat element joined to the nodes by
    the same rigid links (warping, offset) as the stiffness."""
    xyz = check_element_coordinates(xyz, nn)
    ne = xyz.shape[0]
    t = per_element_property(thickness, ne, "thickness")
    rho = per_element_property(rho, ne, "rho")
    off = np.zeros(ne) if offset is None else per_element_property(offset, ne, "offset", positive=False)
    out = np.empty((ne, 6 * nn, 6 * nn))
    if ne == 0:
        return out
    R, xl, z, _ = flat_element_geometry(xyz, off)
    _consistent_mass_kernel(R, xl, z, t, rho, out)
    return out


def surface_von_mises(N, M, t, sign):
    """Plane-stress von Mises stress of ``N/t + sign 6 M / t^2`` (sign +1: top surface, -1: bottom)."""
    s = N / t[:, None] + sign * 6.0 * M / (t[:, None] ** 2)
    return np.sqrt(s[:, 0] ** 2 - s[:, 0] * s[:, 1] + s[:, 1] ** 2 + 3.0 * s[:, 2] ** 2)


# ----------------------------------------------------------------------------------
# batched drivers: checks, geometry, then one element kernel over all elements
# ----------------------------------------------------------------------------------
def flat_shell_stiffness(xyz, nn, thickness, E, nu, offset, kernel) -> np.ndarray:
    """(ne, 6 nn, 6 nn) global stiffness from ``kernel(R, xl, z, t, E, nu, mmap, pmap, out)``."""
    xyz = check_element_coordinates(xyz, nn)
    ne = xyz.shape[0]
    t, E, nu, off = check_shell_material(ne, thickness, E, nu, offset)
    out = np.empty((ne, 6 * nn, 6 * nn))
    if ne == 0:
        return out
    R, xl, z, _ = flat_element_geometry(xyz, off)
    mmap, pmap = membrane_plate_dof_maps(nn)
    kernel(R, xl, z, t, E, nu, mmap, pmap, out)
    return out


def flat_shell_lumped_mass(xyz, nn, thickness, rho, offset) -> np.ndarray:
    """(ne, 6 nn) lumped mass (:func:`lumped_shell_mass`) on the area projected on the mean plane."""
    xyz = check_element_coordinates(xyz, nn)
    ne = xyz.shape[0]
    t = per_element_property(thickness, ne, "thickness")
    rho = per_element_property(rho, ne, "rho")
    off = np.zeros(ne) if offset is None else per_element_property(offset, ne, "offset", positive=False)
    if ne == 0:
        return np.empty((0, 6 * nn))
    _, _, _, area = flat_element_geometry(xyz, off)
    return lumped_shell_mass(area, t, rho, nn)


def flat_shell_resultants(xyz, nn, thickness, E, nu, u_e, offset, kernel) -> dict:
    """Resultants ``N``, ``M``, ``Q``, surface von Mises and ``axes`` from
    ``kernel(R, xl, z, t, E, nu, u, mmap, pmap, N, M, Q)`` (see the elements' resultant functions)."""
    xyz = check_element_coordinates(xyz, nn)
    ne = xyz.shape[0]
    t, E, nu, off = check_shell_material(ne, thickness, E, nu, offset)
    u = np.ascontiguousarray(u_e, dtype=float)
    if u.shape != (ne, 6 * nn):
        raise InputError(f"element displacements must have shape ({ne}, {6 * nn}), got {u.shape}")
    Nr, Mr, Qr = np.zeros((ne, 3)), np.zeros((ne, 3)), np.zeros((ne, 2))
    R = np.zeros((ne, 3, 3))
    if ne:
        R, xl, z, _ = flat_element_geometry(xyz, off)
        mmap, pmap = membrane_plate_dof_maps(nn)
        kernel(R, xl, z, t, E, nu, u, mmap, pmap, Nr, Mr, Qr)
    return {"N": Nr, "M": Mr, "Q": Qr,
            "von_mises_top": surface_von_mises(Nr, Mr, t, 1.0),
            "von_mises_bottom": surface_von_mises(Nr, Mr, t, -1.0),
            "axes": R}


@njit(cache=True)
def discrete_kirchhoff_curvatures(dNx, dNy, H, Bb):
    """Curvature rows ``Bb`` (3, ndof) = beta_x,x, beta_y,y, beta_x,y + beta_y,x of a discrete
    Kirchhoff rotation field ``beta_i = sum_a N_a H[a, i, :] u`` (Batoz, Bathe & Ho 1980 for the
    triangle, Batoz & Ben Tahar 1982 for the quadrilateral), from the Cartesian derivatives
    ``dNx, dNy`` of its ``H.shape[0]`` shape functions at one point."""
    for c in range(Bb.shape[1]):
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for a in range(H.shape[0]):
            s0 += dNx[a] * H[a, 0, c]
            s1 += dNy[a] * H[a, 1, c]
            s2 += dNy[a] * H[a, 0, c] + dNx[a] * H[a, 1, c]
        Bb[0, c] = s0
        Bb[1, c] = s1
        Bb[2, c] = s2
