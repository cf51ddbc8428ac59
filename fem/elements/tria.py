"""Three-node flat shell triangle: DKT bending + Allman drilling membrane.

Formulation (see docs/elements.md):

* Bending: Discrete Kirchhoff Triangle (Batoz, Bathe & Ho, IJNME 15, 1980):
  quadratic rotation field, Kirchhoff constraints at the corners and edge
  midpoints (cubic w along each edge, linear normal rotation). Thin-plate
  (no transverse shear flexibility); ``Q`` is recovered from equilibrium
  ``Qx = Mxx,x + Mxy,y``, ``Qy = Mxy,x + Myy,y`` of the linear moment field.
* Membrane: Allman (Comput. Struct. 19, 1984) quadratic in-plane field driven by
  the drilling rotations, with the Hughes-Brezzi (CMAME 72, 1989) skew-symmetric
  penalty term ``gamma t int (skew grad u - theta)^2`` (gamma = G, 1-point),
  the triangle counterpart of Ibrahimbegovic, Taylor & Wilson (1990).
* Offset: rigid link along e3 from the node plane to the mid-surface.

Frame, rigid links, material and lumping come from :mod:`hullvib.elements.flat_shell`.

Node DOFs ux, uy, uz, rx, ry, rz (global), element DOF ``6*a + j``.
"""

from __future__ import annotations

import numpy as np
from hullvib import compiled
from hullvib.compiled import njit

from hullvib.elements.flat_shell import (DRILL_PENALTY_RATIO, ELEMENTS_PER_CHUNK, discrete_kirchhoff_curvatures,
                                         flat_shell_consistent_mass,
                                         flat_shell_lumped_mass,
                                         flat_shell_resultants, flat_shell_stiffness, global_to_flat,
                                         plane_stress_matrix, rigid_link_and_rotate)

# 3-point mid-side rule (exact for quadratics), area coordinates
_MID = np.array([[0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5]])
_EDGE_I = np.array([0, 1, 2])
_EDGE_J = np.array([1, 2, 0])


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
def _t3_linear(xl, Lx, Ly):
    """Constant area-coordinate gradients; returns the area."""
    twoA = (xl[1, 0] - xl[0, 0]) * (xl[2, 1] - xl[0, 1]) - (xl[2, 0] - xl[0, 0]) * (xl[1, 1] - xl[0, 1])
    for i in range(3):
        j = (i + 1) % 3
        k = (i + 2) % 3
        Lx[i] = (xl[j, 1] - xl[k, 1]) / twoA
        Ly[i] = (xl[k, 0] - xl[j, 0]) / twoA
    return 0.5 * twoA


@njit(cache=True)
def _t3_membrane_B(L, xl, Lx, Ly, Bm, g):
    """Allman membrane strain rows Bm (3, 9) and penalty row g (9,) at area coords L.

    Local membrane DOF order per node: u, v, theta_z. Edge bubble 4 L_i L_j
    carries l/8 (theta_j - theta_i) along the outward normal (Allman 1984).
    """
    for a in range(3):
        c = 3 * a
        Bm[0, c] = Lx[a]
        Bm[0, c + 1] = 0.0
        Bm[0, c + 2] = 0.0
        Bm[1, c] = 0.0
        Bm[1, c + 1] = Ly[a]
        Bm[1, c + 2] = 0.0
        Bm[2, c] = Ly[a]
        Bm[2, c + 1] = Lx[a]
        Bm[2, c + 2] = 0.0
        g[c] = -0.5 * Ly[a]
        g[c + 1] = 0.5 * Lx[a]
        g[c + 2] = -L[a]
    for k in range(3):
        i = _EDGE_I[k]
        j = _EDGE_J[k]
        Mx = 4.0 * (Lx[i] * L[j] + L[i] * Lx[j])
        My = 4.0 * (Ly[i] * L[j] + L[i] * Ly[j])
        cu = (xl[j, 1] - xl[i, 1]) * 0.125
        cv = (xl[i, 0] - xl[j, 0]) * 0.125
        for a, sgn in ((j, 1.0), (i, -1.0)):
            c = 3 * a + 2
            Bm[0, c] += sgn * Mx * cu
            Bm[1, c] += sgn * My * cv
            Bm[2, c] += sgn * (My * cu + Mx * cv)
            g[c] += sgn * 0.5 * (Mx * cv - My * cu)


@njit(cache=True)
def _t3_dkt_H(xl, H):
    """DKT rotation coefficients H (6, 2, 9): beta at the 6 quadratic nodes.

    Plate DOF order per node: w, rx, ry; beta_x = ry, beta_y = -rx.
    Mid-side k of edge (i, j), tangent s, normal n, length l (Batoz et al. 1980):
    beta_s = 3/(2l) (w_i - w_j) - (beta_s,i + beta_s,j)/4, beta_n = (beta_n,i + beta_n,j)/2.
    """
    H[:, :, :] = 0.0
    for a in range(3):
        H[a, 0, 3 * a + 2] = 1.0
        H[a, 1, 3 * a + 1] = -1.0
    for k in range(3):
        i = _EDGE_I[k]
        j = _EDGE_J[k]
        dx = xl[j, 0] - xl[i, 0]
        dy = xl[j, 1] - xl[i, 1]
        l = np.sqrt(dx * dx + dy * dy)
        sx = dx / l
        sy = dy / l
        nx = sy
        ny = -sx
        p00 = -0.25 * sx * sx + 0.5 * nx * nx
        p01 = -0.25 * sx * sy + 0.5 * nx * ny
        p11 = -0.25 * sy * sy + 0.5 * ny * ny
        m = 3 + k
        c = 1.5 / l
        H[m, 0, 3 * i] += c * sx
        H[m, 1, 3 * i] += c * sy
        H[m, 0, 3 * j] -= c * sx
        H[m, 1, 3 * j] -= c * sy
        for a in (i, j):
            H[m, 0, 3 * a + 2] += p00
            H[m, 1, 3 * a + 2] += p01
            H[m, 0, 3 * a + 1] -= p01
            H[m, 1, 3 * a + 1] -= p11


@njit(cache=True)
def _t3_quadratic_derivs(L, Lx, Ly, dNx, dNy):
    for a in range(3):
        dNx[a] = (4.0 * L[a] - 1.0) * Lx[a]
        dNy[a] = (4.0 * L[a] - 1.0) * Ly[a]
    for k in range(3):
        i = _EDGE_I[k]
        j = _EDGE_J[k]
        dNx[3 + k] = 4.0 * (Lx[i] * L[j] + L[i] * Lx[j])
        dNy[3 + k] = 4.0 * (Ly[i] * L[j] + L[i] * Ly[j])


@njit(cache=True)
def tria3_work_arrays():
    """Scratch arrays of :func:`tria3_flat_stiffness` (one set per thread)."""
    return (np.empty(3), np.empty(3), np.empty(3), np.empty(6), np.empty(6), np.empty((6, 2, 9)),
            np.empty((3, 9)), np.empty(9), np.empty((3, 9)), np.empty((3, 9)),
            np.empty((3, 3)), np.empty((3, 3)))


@njit(cache=True)
def tria3_flat_stiffness(xl, t, E, nu, K, work, mmap, pmap):
    """K += local 18x18 stiffness of the flat DKT + Allman triangle (K zeroed by the caller);
    mmap, pmap from :func:`hullvib.elements.flat_shell.membrane_plate_dof_maps` (3)."""
    L, Lx, Ly, dNx, dNy, H, Bm, g, Bb, BD, Dm, Db = work
    plane_stress_matrix(E, nu, t, Dm)
    plane_stress_matrix(E, nu, t * t * t / 12.0, Db)
    A = _t3_linear(xl, Lx, Ly)
    _t3_dkt_H(xl, H)
    w = A / 3.0
    for ip in range(3):
        for a in range(3):
            L[a] = _MID[ip, a]
        _t3_membrane_B(L, xl, Lx, Ly, Bm, g)
        _add_btdb(K, Bm, Dm, mmap, 3, 9, w, BD)
        _t3_quadratic_derivs(L, Lx, Ly, dNx, dNy)
        discrete_kirchhoff_curvatures(dNx, dNy, H, Bb)
        _add_btdb(K, Bb, Db, pmap, 3, 9, w, BD)
    for a in range(3):
        L[a] = 1.0 / 3.0
    _t3_membrane_B(L, xl, Lx, Ly, Bm, g)
    gam = DRILL_PENALTY_RATIO * 0.5 * E / (1.0 + nu) * t * A
    for r in range(9):
        for c in range(9):
            K[mmap[r], mmap[c]] += gam * g[r] * g[c]


@njit(cache=True, parallel=True)
def _t3_stiffness_kernel(R, xl, z, t, E, nu, mmap, pmap, out):
    ne = xl.shape[0]
    nchunk = (ne + ELEMENTS_PER_CHUNK - 1) // ELEMENTS_PER_CHUNK
    for ic in compiled.prange(nchunk):
        work = tria3_work_arrays()
        Kf = np.empty((18, 18))
        for e in range(ic * ELEMENTS_PER_CHUNK, min(ne, (ic + 1) * ELEMENTS_PER_CHUNK)):
            Kf[:, :] = 0.0
            tria3_flat_stiffness(xl[e], t[e], E[e], nu[e], Kf, work, mmap, pmap)
            rigid_link_and_rotate(Kf, z[e], R[e], 3, out[e])


@njit(cache=True)
def _t3_resultant_kernel(R, xl, z, t, E, nu, u, mmap, pmap, Nout, Mout, Qout):
    ne = xl.shape[0]
    nchunk = (ne + ELEMENTS_PER_CHUNK - 1) // ELEMENTS_PER_CHUNK
    for ic in range(nchunk):
        L, Lx, Ly, dNx, dNy, H, Bm, g, Bb, BD, Dm, Db = tria3_work_arrays()
        d = np.empty(18)
        dm = np.empty(9)
        dp = np.empty(9)
        for e in range(ic * ELEMENTS_PER_CHUNK, min(ne, (ic + 1) * ELEMENTS_PER_CHUNK)):
            global_to_flat(u[e], z[e], R[e], 3, d)
            for c in range(9):
                dm[c] = d[mmap[c]]
                dp[c] = d[pmap[c]]
            xe = xl[e]
            plane_stress_matrix(E[e], nu[e], t[e], Dm)
            plane_stress_matrix(E[e], nu[e], t[e] ** 3 / 12.0, Db)
            _t3_linear(xe, Lx, Ly)
            _t3_dkt_H(xe, H)
            for a in range(3):
                L[a] = 1.0 / 3.0
            _t3_membrane_B(L, xe, Lx, Ly, Bm, g)
            _t3_quadratic_derivs(L, Lx, Ly, dNx, dNy)
            discrete_kirchhoff_curvatures(dNx, dNy, H, Bb)
            eps = Bm @ dm
            kap = Bb @ dp
            Nout[e] = Dm @ eps
            Mout[e] = Db @ kap
            # constant curvature gradients from second derivatives of the quadratic field
            kx = np.zeros(3)
            ky = np.zeros(3)
            for a in range(6):
                if a < 3:
                    nxx = 4.0 * Lx[a] * Lx[a]
                    nxy = 4.0 * Lx[a] * Ly[a]
                    nyy = 4.0 * Ly[a] * Ly[a]
                else:
                    i = _EDGE_I[a - 3]
                    j = _EDGE_J[a - 3]
                    nxx = 8.0 * Lx[i] * Lx[j]
                    nxy = 4.0 * (Lx[i] * Ly[j] + Ly[i] * Lx[j])
                    nyy = 8.0 * Ly[i] * Ly[j]
                bx = 0.0
                by = 0.0
                for c in range(9):
                    bx += H[a, 0, c] * dp[c]
                    by += H[a, 1, c] * dp[c]
                kx[0] += nxx * bx
                kx[1] += nxy * by
                kx[2] += nxy * bx + nxx * by
                ky[0] += nxy * bx
                ky[1] += nyy * by
                ky[2] += nyy * bx + nxy * by
            Mx = Db @ kx
            My = Db @ ky
            Qout[e, 0] = Mx[0] + My[2]
            Qout[e, 1] = Mx[2] + My[1]


def shell_tria3_stiffness(xyz, thickness, E, nu, offset=None) -> np.ndarray:
    """Stiffness matrices of 3-node flat shell triangles (DKT + Allman drilling membrane).

    Parameters
    ----------
    xyz : (ne, 3, 3) float
        Global node coordinates.
    thickness, E, nu : (ne,) float (or scalars)
    offset : (ne,) float, optional
        Mid-surface offset along e3 from the node plane, default 0.

    Returns
    -------
    (ne, 18, 18) float
        Global stiffness, DOF ``6*a + j`` (ux, uy, uz, rx, ry, rz).
    """
    return flat_shell_stiffness(xyz, 3, thickness, E, nu, offset, _t3_stiffness_kernel)


def shell_tria3_lumped_mass(xyz, thickness, rho, offset=None) -> np.ndarray:
    """Diagonal lumped mass of shell triangles in global DOFs, shape (ne, 18).

    Translational ``rho t A / 3`` per node, rotary ``rho t^3 / 12 * A / 3`` on all
    three rotations (isotropic, frame invariant, includes the drilling inertia).
    The offset's mass coupling is neglected.
    """
    return flat_shell_lumped_mass(xyz, 3, thickness, rho, offset)


def shell_tria3_consistent_mass(xyz, thickness, rho, offset=None) -> np.ndarray:
    """Consistent mass of shell triangles in global DOFs, shape (ne, 18, 18).

    ``rho t int N_a N_b dA`` on each translation and ``rho t^3 / 12 int N_a N_b dA`` on each
    of the three rotations (the element's linear interpolation; isotropic rotary inertia,
    including the drilling rotation, so the matrix is positive definite), built on the flat
    element and joined to the nodes by the same rigid links (warping, offset) as the stiffness,
    so an offset couples translations and rotations (the parallel-axis terms are included). The
    drilling field's in-plane displacements are not in the mass.

    Parameters
    ----------
    xyz : (ne, 3, 3) float
    thickness, rho : (ne,) float
    offset : (ne,) float, optional
    """
    return flat_shell_consistent_mass(xyz, 3, thickness, rho, offset)


def shell_tria3_resultants(xyz, thickness, E, nu, u_e, offset=None) -> dict:
    """Stress resultants at the centroid of shell triangles.

    Same keys and conventions as :func:`hullvib.elements.mitc4.shell_mitc4_resultants`
    (``N``, ``M``, ``Q``, ``von_mises_top``, ``von_mises_bottom``, ``axes``);
    ``Q`` comes from moment equilibrium of the DKT moment field.

    Parameters
    ----------
    xyz : (ne, 3, 3) float
    thickness, E, nu : (ne,) float
    u_e : (ne, 18) float
        Global element displacements.
    offset : (ne,) float, optional
    """
    return flat_shell_resultants(xyz, 3, thickness, E, nu, u_e, offset, _t3_resultant_kernel)
