"""MITC4 four-node shell element with a drilling rotation (flat facet + warping correction).

Formulation (see docs/elements.md for the full description):

* Bending and transverse shear: Reissner-Mindlin plate with the MITC4 assumed
  covariant transverse shear strain tied at the edge midpoints (Dvorkin & Bathe,
  Eng. Comput. 1, 1984; Bathe & Dvorkin, IJNME 21, 1985), 2x2 Gauss.
* Membrane with a true drilling rotation: Allman-type quadratic in-plane field
  driven by the drilling rotations plus the Hughes-Brezzi skew-symmetric
  penalty term (Hughes & Brezzi, CMAME 72, 1989; Ibrahimbegovic, Taylor &
  Wilson, IJNME 30, 1990). 3x3 Gauss for the strain energy (2x2 leaves a
  spurious mode on rectangles), 1-point for the penalty term.
* Warped quads: the element is formed on its mean plane and connected to the
  real nodes (and to the offset mid-surface) by rigid links along the normal
  (Taylor's / MacNeal's rigid-link warping correction, MacNeal, Finite Elements:
  Their Design and Performance, 1994, ch. 6), which keeps rigid-body motion
  exactly stress free.

Node DOFs are ux, uy, uz, rx, ry, rz in global axes, element DOF ``6*a + j``.
``shell_mitc4_assemble_blocks`` adds the same matrices straight into the 6x6 node
blocks of a global pattern (no (ne, 24, 24) array).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from hullvib.errors import InputError

#: Reissner-Mindlin shear correction factor.
SHEAR_CORRECTION = 5.0 / 6.0
#: Drilling penalty gamma = DRILL_PENALTY_RATIO * G (Hughes & Brezzi 1989 and
#: Ibrahimbegovic et al. 1990 recommend gamma = G; results are insensitive to it).
DRILL_PENALTY_RATIO = 1.0

_GP = 1.0 / np.sqrt(3.0)
_XI_NODE = np.array([-1.0, 1.0, 1.0, -1.0])
_ETA_NODE = np.array([-1.0, -1.0, 1.0, 1.0])
_CHUNK = 512
_G3_POINT = np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)])
_G3_WEIGHT = np.array([5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0])


# ----------------------------------------------------------------------------------
# geometry (numpy, vectorised)
# ----------------------------------------------------------------------------------
def _as_property(value, ne: int, name: str, positive: bool = True) -> np.ndarray:
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=float), (ne,)).copy()
    except (ValueError, TypeError):
        raise InputError(f"{name} must be a scalar or have shape ({ne},)", key=name) from None
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite", key=name)
    if positive and np.any(arr <= 0.0):
        raise InputError(f"{name} must be > 0", key=name)
    return arr


def _check_material(ne, thickness, E, nu, offset):
    t = _as_property(thickness, ne, "thickness")
    E = _as_property(E, ne, "E")
    nu = _as_property(nu, ne, "nu", positive=False)
    if np.any(nu <= -1.0) or np.any(nu >= 0.5):
        raise InputError("nu must lie in (-1, 0.5)", key="nu")
    off = np.zeros(ne) if offset is None else _as_property(offset, ne, "offset", positive=False)
    return t, E, nu, off


def _check_xyz(xyz, nn: int) -> np.ndarray:
    xyz = np.ascontiguousarray(xyz, dtype=float)
    if xyz.ndim != 3 or xyz.shape[1:] != (nn, 3):
        raise InputError(f"element coordinates must have shape (ne, {nn}, 3), got {xyz.shape}")
    if not np.all(np.isfinite(xyz)):
        raise InputError("element coordinates must be finite")
    return xyz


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


def _element_geometry(xyz, offset=None):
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
    return _element_geometry(xyz)[0]


# ----------------------------------------------------------------------------------
# numba kernels shared with the triangle
# ----------------------------------------------------------------------------------
@njit(cache=True)
def _rigid_link_and_rotate(Kf, z, R, nn, out):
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
def _global_to_flat(u, z, R, nn, d):
    """d = W T u: global element displacements -> flat-element local displacements."""
    for a in range(nn):
        for blk in range(2):
            b = 6 * a + 3 * blk
            for i in range(3):
                d[b + i] = R[i, 0] * u[b] + R[i, 1] * u[b + 1] + R[i, 2] * u[b + 2]
        d[6 * a] += z[a] * d[6 * a + 4]
        d[6 * a + 1] -= z[a] * d[6 * a + 3]


@njit(cache=True)
def _add_btdb(K, B, D, map_, nrow, ncol, w, BD):
    """K[map, map] += w * B^T D B (B: nrow x ncol, D: nrow x nrow)."""
    for i in range(nrow):
        for c in range(ncol):
            s = 0.0
            for k in range(nrow):
                s += D[i, k] * B[k, c]
            BD[i, c] = s * w
    for r in range(ncol):
        for c in range(ncol):
            s = 0.0
            for k in range(nrow):
                s += B[k, r] * BD[k, c]
            K[map_[r], map_[c]] += s


@njit(cache=True)
def _add_btdb_iso(K, B, d11, d12, d33, map_, ncol, w):
    """Upper triangle of K[map, map] += w B^T D B for D = [[d11, d12, 0], [d12, d11, 0], [0, 0, d33]]."""
    for c in range(ncol):
        b0 = B[0, c]
        b1 = B[1, c]
        b2 = B[2, c]
        e0 = w * (d11 * b0 + d12 * b1)
        e1 = w * (d12 * b0 + d11 * b1)
        e2 = w * d33 * b2
        mc = map_[c]
        for r in range(c + 1):
            K[map_[r], mc] += B[0, r] * e0 + B[1, r] * e1 + B[2, r] * e2


@njit(cache=True)
def _add_btb2(K, B, w, map_, ncol):
    """Upper triangle of K[map, map] += w B^T B for a 2-row B."""
    for c in range(ncol):
        e0 = w * B[0, c]
        e1 = w * B[1, c]
        mc = map_[c]
        for r in range(c + 1):
            K[map_[r], mc] += B[0, r] * e0 + B[1, r] * e1


@njit(cache=True)
def _symmetrize_from_upper(K, nd):
    for c in range(nd):
        for r in range(c + 1, nd):
            K[r, c] = K[c, r]


@njit(cache=True)
def _plane_stress(E, nu, fac, D):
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


# ----------------------------------------------------------------------------------
# MITC4 flat element kernels
# ----------------------------------------------------------------------------------
@njit(cache=True, inline='always')
def _q4_point(xi, eta, xl, N, dx, dy, jac):
    """Bilinear shape functions, Cartesian derivatives; jac = [x_xi, y_xi, x_eta, y_eta, det]."""
    x_xi = 0.0
    y_xi = 0.0
    x_eta = 0.0
    y_eta = 0.0
    for a in range(4):
        sa = _XI_NODE[a]
        ta = _ETA_NODE[a]
        N[a] = 0.25 * (1.0 + sa * xi) * (1.0 + ta * eta)
        dxi = 0.25 * sa * (1.0 + ta * eta)
        deta = 0.25 * ta * (1.0 + sa * xi)
        dx[a] = dxi
        dy[a] = deta
        x_xi += dxi * xl[a, 0]
        y_xi += dxi * xl[a, 1]
        x_eta += deta * xl[a, 0]
        y_eta += deta * xl[a, 1]
    det = x_xi * y_eta - y_xi * x_eta
    for a in range(4):
        dxi = dx[a]
        deta = dy[a]
        dx[a] = (y_eta * dxi - y_xi * deta) / det
        dy[a] = (-x_eta * dxi + x_xi * deta) / det
    jac[0] = x_xi
    jac[1] = y_xi
    jac[2] = x_eta
    jac[3] = y_eta
    jac[4] = det


@njit(cache=True, inline='always')
def _q4_drill(xi, eta, xl, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy):
    """Allman-type drilling shape functions (Ibrahimbegovic et al. 1990, eq. 7).

    u += sum_k M_k l_k/8 (th_j - th_i) n_k over the edges k = (i, j), M_k the
    serendipity mid-side functions, n_k the outward edge normal.
    """
    x_xi, y_xi, x_eta, y_eta, det = jac[0], jac[1], jac[2], jac[3], jac[4]
    for a in range(4):
        Nu[a] = 0.0
        Nv[a] = 0.0
        Nux[a] = 0.0
        Nuy[a] = 0.0
        Nvx[a] = 0.0
        Nvy[a] = 0.0
    for k in range(4):
        if k == 0:
            M = 0.5 * (1.0 - xi * xi) * (1.0 - eta)
            Mxi = -xi * (1.0 - eta)
            Meta = -0.5 * (1.0 - xi * xi)
        elif k == 1:
            M = 0.5 * (1.0 + xi) * (1.0 - eta * eta)
            Mxi = 0.5 * (1.0 - eta * eta)
            Meta = -(1.0 + xi) * eta
        elif k == 2:
            M = 0.5 * (1.0 - xi * xi) * (1.0 + eta)
            Mxi = -xi * (1.0 + eta)
            Meta = 0.5 * (1.0 - xi * xi)
        else:
            M = 0.5 * (1.0 - xi) * (1.0 - eta * eta)
            Mxi = -0.5 * (1.0 - eta * eta)
            Meta = -(1.0 - xi) * eta
        Mx = (y_eta * Mxi - y_xi * Meta) / det
        My = (-x_eta * Mxi + x_xi * Meta) / det
        i = k
        j = (k + 1) % 4
        cu = (xl[j, 1] - xl[i, 1]) * 0.125
        cv = (xl[i, 0] - xl[j, 0]) * 0.125
        Nu[j] += M * cu
        Nu[i] -= M * cu
        Nv[j] += M * cv
        Nv[i] -= M * cv
        Nux[j] += Mx * cu
        Nux[i] -= Mx * cu
        Nuy[j] += My * cu
        Nuy[i] -= My * cu
        Nvx[j] += Mx * cv
        Nvx[i] -= Mx * cv
        Nvy[j] += My * cv
        Nvy[i] -= My * cv


@njit(cache=True, inline='always')
def _q4_membrane_B(N, dx, dy, Nux, Nuy, Nvx, Nvy, Bm, g):
    """Membrane strain rows Bm (3, 12) and penalty row g (12,) = skew(grad u) - theta.

    Local membrane DOF order per node: u, v, theta_z.
    """
    for a in range(4):
        c = 3 * a
        Bm[0, c] = dx[a]
        Bm[0, c + 1] = 0.0
        Bm[0, c + 2] = Nux[a]
        Bm[1, c] = 0.0
        Bm[1, c + 1] = dy[a]
        Bm[1, c + 2] = Nvy[a]
        Bm[2, c] = dy[a]
        Bm[2, c + 1] = dx[a]
        Bm[2, c + 2] = Nuy[a] + Nvx[a]
        g[c] = -0.5 * dy[a]
        g[c + 1] = 0.5 * dx[a]
        g[c + 2] = 0.5 * (Nvx[a] - Nuy[a]) - N[a]


@njit(cache=True, inline='always')
def _q4_covariant_shear(xi, eta, xl, N, dx, dy, jac, row_xi, row_eta):
    """Covariant transverse shear strains gamma_xi, gamma_eta (12,) at one point.

    Local plate DOF order per node: w, rx, ry; beta_x = ry, beta_y = -rx.
    gamma_xi = w_,xi + beta . x_,xi (Dvorkin & Bathe 1984, eq. 6).
    """
    _q4_point(xi, eta, xl, N, dx, dy, jac)
    for a in range(4):
        sa = _XI_NODE[a]
        ta = _ETA_NODE[a]
        dxi = 0.25 * sa * (1.0 + ta * eta)
        deta = 0.25 * ta * (1.0 + sa * xi)
        c = 3 * a
        row_xi[c] = dxi
        row_xi[c + 1] = -N[a] * jac[1]
        row_xi[c + 2] = N[a] * jac[0]
        row_eta[c] = deta
        row_eta[c + 1] = -N[a] * jac[3]
        row_eta[c + 2] = N[a] * jac[2]


@njit(cache=True, inline='always')
def _q4_plate_B(xi, eta, dx, dy, jac, tie, Bb, Bs):
    """Bending rows Bb (3, 12) and MITC4 assumed shear rows Bs (2, 12) at (xi, eta).

    tie rows: gamma_xi at (0,-1), (0,+1); gamma_eta at (-1,0), (+1,0).
    """
    for a in range(4):
        c = 3 * a
        Bb[0, c] = 0.0
        Bb[0, c + 1] = 0.0
        Bb[0, c + 2] = dx[a]
        Bb[1, c] = 0.0
        Bb[1, c + 1] = -dy[a]
        Bb[1, c + 2] = 0.0
        Bb[2, c] = 0.0
        Bb[2, c + 1] = -dx[a]
        Bb[2, c + 2] = dy[a]
    x_xi, y_xi, x_eta, y_eta, det = jac[0], jac[1], jac[2], jac[3], jac[4]
    for c in range(12):
        gxi = 0.5 * (1.0 - eta) * tie[0, c] + 0.5 * (1.0 + eta) * tie[1, c]
        geta = 0.5 * (1.0 - xi) * tie[2, c] + 0.5 * (1.0 + xi) * tie[3, c]
        Bs[0, c] = (y_eta * gxi - y_xi * geta) / det
        Bs[1, c] = (-x_eta * gxi + x_xi * geta) / det


@njit(cache=True)
def _q4_tying(xl, N, dx, dy, jac, tie):
    _q4_covariant_shear(0.0, -1.0, xl, N, dx, dy, jac, tie[0], tie[4])
    _q4_covariant_shear(0.0, 1.0, xl, N, dx, dy, jac, tie[1], tie[4])
    _q4_covariant_shear(-1.0, 0.0, xl, N, dx, dy, jac, tie[4], tie[2])
    _q4_covariant_shear(1.0, 0.0, xl, N, dx, dy, jac, tie[4], tie[3])


@njit(cache=True, inline='always')
def _lower_btdb_iso(K, B, d11, d12, d33, w):
    """Lower triangle of K += w B^T D B, B (3, 12), K (12, 12), D isotropic (see _add_btdb_iso)."""
    for c in range(12):
        e0 = w * (d11 * B[0, c] + d12 * B[1, c])
        e1 = w * (d12 * B[0, c] + d11 * B[1, c])
        e2 = w * d33 * B[2, c]
        for r in range(c + 1):
            K[c, r] += B[0, r] * e0 + B[1, r] * e1 + B[2, r] * e2


@njit(cache=True)
def _q4_flat_stiffness(xl, t, E, nu, K, work):
    """Local 24x24 stiffness of the flat MITC4 element with drilling (every entry overwritten).

    Membrane (u, v, theta_z) and plate (w, rx, ry) parts are accumulated in dense
    12x12 lower triangles, then placed into K with mmap / pmap (uncoupled in the flat element).
    """
    (N, dx, dy, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy, g, Bm, Bb, Bs, BD, Dm, Db, Ds, tie, mmap, pmap,
     Km, Kp) = work
    c = E / (1.0 - nu * nu)
    cb = t * t * t / 12.0
    G = 0.5 * E / (1.0 + nu)
    ks = SHEAR_CORRECTION * G * t
    Km[:, :] = 0.0
    Kp[:, :] = 0.0
    _q4_tying(xl, N, dx, dy, jac, tie)
    # membrane: 3x3 Gauss (2x2 leaves a spurious mode of the Allman field on rectangles)
    for ig in range(9):
        xi = _G3_POINT[ig % 3]
        eta = _G3_POINT[ig // 3]
        _q4_point(xi, eta, xl, N, dx, dy, jac)
        _q4_drill(xi, eta, xl, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy)
        _q4_membrane_B(N, dx, dy, Nux, Nuy, Nvx, Nvy, Bm, g)
        w = jac[4] * _G3_WEIGHT[ig % 3] * _G3_WEIGHT[ig // 3] * t
        _lower_btdb_iso(Km, Bm, c, c * nu, c * 0.5 * (1.0 - nu), w)
    # bending + MITC4 shear: 2x2 Gauss
    for ig in range(4):
        xi = _GP * _XI_NODE[ig]
        eta = _GP * _ETA_NODE[ig]
        _q4_point(xi, eta, xl, N, dx, dy, jac)
        _q4_plate_B(xi, eta, dx, dy, jac, tie, Bb, Bs)
        _lower_btdb_iso(Kp, Bb, c, c * nu, c * 0.5 * (1.0 - nu), jac[4] * cb)
        w = jac[4] * ks
        for cc in range(12):
            e0 = w * Bs[0, cc]
            e1 = w * Bs[1, cc]
            for r in range(cc + 1):
                Kp[cc, r] += Bs[0, r] * e0 + Bs[1, r] * e1
    # drilling penalty, 1-point (Ibrahimbegovic et al. 1990)
    _q4_point(0.0, 0.0, xl, N, dx, dy, jac)
    _q4_drill(0.0, 0.0, xl, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy)
    _q4_membrane_B(N, dx, dy, Nux, Nuy, Nvx, Nvy, Bm, g)
    gam = DRILL_PENALTY_RATIO * G * t * 4.0 * jac[4]
    for cc in range(12):
        e = gam * g[cc]
        for r in range(cc + 1):
            Km[cc, r] += g[r] * e
    K[:, :] = 0.0
    for cc in range(12):
        mc = mmap[cc]
        pc = pmap[cc]
        for r in range(cc + 1):
            K[mc, mmap[r]] = Km[cc, r]
            K[mmap[r], mc] = Km[cc, r]
            K[pc, pmap[r]] = Kp[cc, r]
            K[pmap[r], pc] = Kp[cc, r]


def _q4_work():
    mmap = np.array([6 * a + j for a in range(4) for j in (0, 1, 5)], dtype=np.int64)
    pmap = np.array([6 * a + j for a in range(4) for j in (2, 3, 4)], dtype=np.int64)
    return mmap, pmap


@njit(cache=True)
def _make_work(mmap, pmap):
    return (np.empty(4), np.empty(4), np.empty(4), np.empty(5),
            np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4),
            np.empty(12), np.empty((3, 12)), np.empty((3, 12)), np.empty((2, 12)), np.empty((3, 12)),
            np.empty((3, 3)), np.empty((3, 3)), np.empty((2, 2)), np.empty((5, 12)), mmap, pmap,
            np.empty((12, 12)), np.empty((12, 12)))


@njit(cache=True, parallel=True)
def _mitc4_stiffness_kernel(R, xl, z, t, E, nu, mmap, pmap, out):
    ne = xl.shape[0]
    nchunk = (ne + _CHUNK - 1) // _CHUNK
    for ic in prange(nchunk):
        work = _make_work(mmap, pmap)
        Kf = np.empty((24, 24))
        for e in range(ic * _CHUNK, min(ne, (ic + 1) * _CHUNK)):
            _q4_flat_stiffness(xl[e], t[e], E[e], nu[e], Kf, work)
            _rigid_link_and_rotate(Kf, z[e], R[e], 4, out[e])


# ----------------------------------------------------------------------------------
# fused stiffness + scatter into the 6x6 node blocks of a global pattern
# ----------------------------------------------------------------------------------
#: colour given to elements left over when 62 colours are not enough (added serially)
_SERIAL_COLOUR = 62


@njit(cache=True)
def _block_colours(inverse):
    """Greedy element colouring: elements of one colour share no node.

    The diagonal block index ``inverse[e, a, a]`` identifies node ``a`` of element ``e``
    (one diagonal block per node), so no connectivity is needed. Each node keeps a bit
    mask of the colours of its elements; an element takes the lowest free colour.
    Elements that find all 62 colours taken get ``_SERIAL_COLOUR``.
    """
    ne, k = inverse.shape[0], inverse.shape[1]
    nmax = -1
    for e in range(ne):
        for a in range(k):
            nmax = max(nmax, inverse[e, a, a])
    used = np.zeros(nmax + 1, np.int64)
    colour = np.empty(ne, np.int64)
    for e in range(ne):
        m = 0
        for a in range(k):
            m |= used[inverse[e, a, a]]
        c = 0
        while c < _SERIAL_COLOUR and (m >> c) & 1:
            c += 1
        colour[e] = c
        if c < _SERIAL_COLOUR:
            for a in range(k):
                used[inverse[e, a, a]] |= 1 << c
    return colour


def _colour_order(inverse):
    """Elements sorted by colour, colour pointer (ncolour + 1,), index of the serial colour or -1."""
    colour = _block_colours(inverse)
    order = np.argsort(colour, kind="stable")
    counts = np.bincount(colour, minlength=_SERIAL_COLOUR + 1)
    present = np.flatnonzero(counts)
    ptr = np.zeros(len(present) + 1, np.int64)
    np.cumsum(counts[present], out=ptr[1:])
    serial = int(np.searchsorted(present, _SERIAL_COLOUR)) if counts[_SERIAL_COLOUR] else -1
    return order.astype(np.int64), ptr, serial


@njit(cache=True)
def _add_blocks(Ke, nn, inv_e, data):
    for a in range(nn):
        for b in range(nn):
            blk = data[inv_e[a, b]]
            for i in range(6):
                for j in range(6):
                    blk[i, j] += Ke[6 * a + i, 6 * b + j]


@njit(cache=True, parallel=True)
def _mitc4_blocks_kernel(R, xl, z, t, E, nu, mmap, pmap, inverse, order, ptr, serial, data):
    for c in range(ptr.shape[0] - 1):
        e0 = ptr[c]
        n = ptr[c + 1] - e0
        chunk = n if c == serial else _CHUNK
        nchunk = (n + chunk - 1) // chunk
        for ic in prange(nchunk):
            work = _make_work(mmap, pmap)
            Kf = np.empty((24, 24))
            Ke = np.empty((24, 24))
            for i in range(e0 + ic * chunk, e0 + min(n, (ic + 1) * chunk)):
                e = order[i]
                _q4_flat_stiffness(xl[e], t[e], E[e], nu[e], Kf, work)
                _rigid_link_and_rotate(Kf, z[e], R[e], 4, Ke)
                _add_blocks(Ke, 4, inverse[e], data)


def _check_blocks(inverse, data, ne, nn):
    inverse = np.ascontiguousarray(inverse, dtype=np.int64)
    if inverse.shape != (ne, nn, nn):
        raise InputError(f"block indices must have shape ({ne}, {nn}, {nn}), got {inverse.shape}")
    if not (isinstance(data, np.ndarray) and data.dtype == np.float64 and data.ndim == 3
            and data.shape[1:] == (6, 6) and data.flags.c_contiguous and data.flags.writeable):
        raise InputError("block data must be a writeable C-contiguous float64 array of shape (nb, 6, 6)")
    if ne and (inverse.min() < 0 or inverse.max() >= data.shape[0]):
        raise InputError("block indices out of range of the block data")
    return inverse


def shell_mitc4_assemble_blocks(xyz, thickness, E, nu, offset, inverse, data) -> None:
    """Add MITC4 stiffness matrices straight into the 6x6 node blocks of a global pattern.

    Same element matrices as :func:`shell_mitc4_stiffness`, without materialising the
    (ne, 24, 24) array (4.6 GB at 10^6 elements): each element matrix is computed in
    a per-thread work array and added to its 16 node blocks. Elements are coloured so
    that no two elements of one colour share a node (greedy, from the diagonal block
    indices); the colours are processed one after the other, the elements of a colour
    in parallel (``prange``), so no two threads add into the same block.

    Parameters
    ----------
    xyz : (ne, 4, 3) float
    thickness, E, nu : (ne,) float (or scalars)
    offset : (ne,) float or None
    inverse : (ne, 4, 4) int
        ``inverse[e, a, b]`` = index in ``data`` of the block of global node pair
        (node a of e, node b of e); the diagonal blocks ``inverse[e, a, a]`` must be
        distinct per node (they identify the nodes).
    data : (nb, 6, 6) float64, C-contiguous
        Block values, modified in place (``data[inverse[e, a, b]] += K_e[6a:6a+6, 6b:6b+6]``).
    """
    xyz = _check_xyz(xyz, 4)
    ne = xyz.shape[0]
    t, E, nu, off = _check_material(ne, thickness, E, nu, offset)
    inverse = _check_blocks(inverse, data, ne, 4)
    if ne == 0:
        return
    R, xl, z, _ = _element_geometry(xyz, off)
    mmap, pmap = _q4_work()
    order, ptr, serial = _colour_order(inverse)
    _mitc4_blocks_kernel(R, xl, z, t, E, nu, mmap, pmap, inverse, order, ptr, serial, data)


@njit(cache=True)
def _mitc4_resultant_kernel(R, xl, z, t, E, nu, u, mmap, pmap, Nout, Mout, Qout):
    ne = xl.shape[0]
    nchunk = (ne + _CHUNK - 1) // _CHUNK
    for ic in range(nchunk):
        N, dx, dy, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy, g, Bm, Bb, Bs, BD, Dm, Db, Ds, tie, mm, pm, _, _ = _make_work(mmap, pmap)
        d = np.empty(24)
        for e in range(ic * _CHUNK, min(ne, (ic + 1) * _CHUNK)):
            _global_to_flat(u[e], z[e], R[e], 4, d)
            _plane_stress(E[e], nu[e], t[e], Dm)
            _plane_stress(E[e], nu[e], t[e] ** 3 / 12.0, Db)
            ks = SHEAR_CORRECTION * 0.5 * E[e] / (1.0 + nu[e]) * t[e]
            xe = xl[e]
            _q4_tying(xe, N, dx, dy, jac, tie)
            _q4_point(0.0, 0.0, xe, N, dx, dy, jac)
            _q4_drill(0.0, 0.0, xe, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy)
            _q4_membrane_B(N, dx, dy, Nux, Nuy, Nvx, Nvy, Bm, g)
            _q4_plate_B(0.0, 0.0, dx, dy, jac, tie, Bb, Bs)
            eps = np.zeros(3)
            kap = np.zeros(3)
            gam = np.zeros(2)
            for c in range(12):
                dm = d[mmap[c]]
                dp = d[pmap[c]]
                for i in range(3):
                    eps[i] += Bm[i, c] * dm
                    kap[i] += Bb[i, c] * dp
                gam[0] += Bs[0, c] * dp
                gam[1] += Bs[1, c] * dp
            for i in range(3):
                Nout[e, i] = Dm[i, 0] * eps[0] + Dm[i, 1] * eps[1] + Dm[i, 2] * eps[2]
                Mout[e, i] = Db[i, 0] * kap[0] + Db[i, 1] * kap[1] + Db[i, 2] * kap[2]
            Qout[e, 0] = ks * gam[0]
            Qout[e, 1] = ks * gam[1]


# ----------------------------------------------------------------------------------
# public API
# ----------------------------------------------------------------------------------
def shell_mitc4_stiffness(xyz, thickness, E, nu, offset=None) -> np.ndarray:
    """Stiffness matrices of MITC4 shell elements with drilling rotations.

    Parameters
    ----------
    xyz : (ne, 4, 3) float
        Global node coordinates, nodes in cyclic order.
    thickness, E, nu : (ne,) float (or scalars)
        Shell thickness, Young's modulus, Poisson ratio (isotropic).
    offset : (ne,) float, optional
        Mid-surface offset along e3 from the node (mean) plane, default 0.

    Returns
    -------
    (ne, 24, 24) float
        Global stiffness, DOF ``6*a + j`` (ux, uy, uz, rx, ry, rz).

    Notes
    -----
    MITC4 bending/shear (Dvorkin & Bathe 1984), Hughes-Brezzi / Ibrahimbegovic-
    Taylor-Wilson (1990) drilling membrane, rigid-link warping correction.
    """
    xyz = _check_xyz(xyz, 4)
    ne = xyz.shape[0]
    t, E, nu, off = _check_material(ne, thickness, E, nu, offset)
    out = np.empty((ne, 24, 24))
    if ne == 0:
        return out
    R, xl, z, _ = _element_geometry(xyz, off)
    mmap, pmap = _q4_work()
    _mitc4_stiffness_kernel(R, xl, z, t, E, nu, mmap, pmap, out)
    return out


def _lumped(area, thickness, rho, nn):
    m_t = rho * thickness * area / nn
    m_r = rho * thickness ** 3 / 12.0 * area / nn
    per_node = np.concatenate([np.repeat(m_t[:, None], 3, 1), np.repeat(m_r[:, None], 3, 1)], axis=1)
    return np.tile(per_node, (1, nn))


def shell_mitc4_lumped_mass(xyz, thickness, rho, offset=None) -> np.ndarray:
    """Diagonal lumped mass of MITC4 shell elements in global DOFs.

    Translational ``rho t A / 4`` per node; rotary ``rho t^3 / 12 * A / 4`` per
    node on all three rotations (the isotropic value, so the diagonal is the same
    in any frame; this includes a small drilling inertia that keeps the mass
    positive definite on every DOF). ``A`` is the area of the element projected
    on its mean plane. The offset's translation-rotation mass coupling is
    neglected (the offset is validated only).

    Parameters
    ----------
    xyz : (ne, 4, 3) float
    thickness, rho : (ne,) float
    offset : (ne,) float, optional

    Returns
    -------
    (ne, 24) float
    """
    xyz = _check_xyz(xyz, 4)
    ne = xyz.shape[0]
    t = _as_property(thickness, ne, "thickness")
    rho = _as_property(rho, ne, "rho")
    off = np.zeros(ne) if offset is None else _as_property(offset, ne, "offset", positive=False)
    if ne == 0:
        return np.empty((0, 24))
    _, _, _, area = _element_geometry(xyz, off)
    return _lumped(area, t, rho, 4)


def _von_mises(N, M, t, sign):
    s = N / t[:, None] + sign * 6.0 * M / (t[:, None] ** 2)
    return np.sqrt(s[:, 0] ** 2 - s[:, 0] * s[:, 1] + s[:, 1] ** 2 + 3.0 * s[:, 2] ** 2)


def shell_mitc4_resultants(xyz, thickness, E, nu, u_e, offset=None) -> dict:
    """Stress resultants at the centre of MITC4 shell elements.

    Parameters
    ----------
    xyz : (ne, 4, 3) float
    thickness, E, nu : (ne,) float
    u_e : (ne, 24) float
        Global element displacements (DOF ``6*a + j``).
    offset : (ne,) float, optional

    Returns
    -------
    dict
        ``N`` (ne, 3) [Nxx, Nyy, Nxy] N/m; ``M`` (ne, 3) [Mxx, Myy, Mxy] N m/m
        with ``M = int sigma z dz`` (z along e3 from the mid-surface); ``Q`` (ne, 2)
        [Qx, Qy] N/m (MITC4 assumed shear strain at the centre);
        ``von_mises_top`` / ``von_mises_bottom`` (ne,) Pa, plane-stress von Mises of
        ``N/t + 6M/t^2`` (z = +t/2) / ``N/t - 6M/t^2`` (z = -t/2);
        ``axes`` (ne, 3, 3), rows e1, e2, e3 of the local frame.
    """
    xyz = _check_xyz(xyz, 4)
    ne = xyz.shape[0]
    t, E, nu, off = _check_material(ne, thickness, E, nu, offset)
    u = np.ascontiguousarray(u_e, dtype=float)
    if u.shape != (ne, 24):
        raise InputError(f"element displacements must have shape ({ne}, 24), got {u.shape}")
    Nr, Mr, Qr = np.zeros((ne, 3)), np.zeros((ne, 3)), np.zeros((ne, 2))
    R = np.zeros((ne, 3, 3))
    if ne:
        R, xl, z, _ = _element_geometry(xyz, off)
        mmap, pmap = _q4_work()
        _mitc4_resultant_kernel(R, xl, z, t, E, nu, u, mmap, pmap, Nr, Mr, Qr)
    return {"N": Nr, "M": Mr, "Q": Qr,
            "von_mises_top": _von_mises(Nr, Mr, t, 1.0),
            "von_mises_bottom": _von_mises(Nr, Mr, t, -1.0),
            "axes": R}
