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
* ``formulation = "mitc4+"`` selects another element, the MITC4+ shell (Ko, Lee & Bathe,
  Comput. Struct. 182, 2017): the continuum-mechanics-based 4-node shell of Dvorkin & Bathe on
  the element's bilinear mid-surface with nodal directors (:func:`shell_nodal_directors`), MITC4
  transverse shear, the MITC4+ assumed membrane strains tied at the edge midpoints and the
  centre (built from x = x0 + r x_r + s x_s + r s x_d) with the in-plane field of the 2D-MITC4
  element (Ko, Lee & Bathe, Comput. Struct. 192, 2017), 2 x 2 x 2 Gauss, and a Hughes-Brezzi
  drilling penalty of bending strength (:func:`mitc4_plus_stiffness`). Curvature enters through the
  directors, so it does not lock in bending-dominated curved shells where flat facets do, and the
  in-plane field has no parasitic shear in in-plane bending.
* ``formulation = "dkq"`` / ``"dkmq"``: the flat element above (same Allman drilling membrane, rigid
  links and mass) with another plate part: the Discrete Kirchhoff Quadrilateral (Batoz & Ben Tahar,
  IJNME 18, 1982; thin plates, no transverse shear flexibility) or the Discrete Kirchhoff-Mindlin
  Quadrilateral (Katili, IJNME 36, 1993; thin to moderately thick), serendipity rotation field with the
  mid-side rotations eliminated by edge constraints (:func:`dkq_rotation_field`, :func:`dkq_flat_stiffness`).

Node DOFs are ux, uy, uz, rx, ry, rz in global axes, element DOF ``6*a + j``.
Frame, rigid links, material and lumping come from :mod:`hullvib.elements.flat_shell`;
:func:`hullvib.elements.block_assembly.shell_mitc4_assemble_blocks` adds the same matrices
straight into the 6x6 node blocks of a global pattern (no (ne, 24, 24) array).
"""

from __future__ import annotations

import numpy as np
from hullvib.compiled import njit

from hullvib.errors import InputError
from hullvib.elements.flat_shell import (DRILL_PENALTY_RATIO, ELEMENTS_PER_CHUNK, discrete_kirchhoff_curvatures,
                                         flat_shell_consistent_mass,
                                         flat_shell_lumped_mass,
                                         flat_shell_resultants, flat_shell_stiffness, global_to_flat,
                                         plane_stress_matrix, rigid_link_and_rotate)

#: Drilling penalty of the MITC4+ element: MITC4_PLUS_DRILL_RATIO * G * t^3 over the element.
MITC4_PLUS_DRILL_RATIO = 1.0
#: Reissner-Mindlin shear correction factor.
SHEAR_CORRECTION = 5.0 / 6.0

_GP = 1.0 / np.sqrt(3.0)
_SQRT3 = np.sqrt(3.0)
_XI_NODE = np.array([-1.0, 1.0, 1.0, -1.0])
_ETA_NODE = np.array([-1.0, -1.0, 1.0, 1.0])
_G3_POINT = np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)])
_G3_WEIGHT = np.array([5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0])


# ----------------------------------------------------------------------------------
# MITC4 flat element kernels
# ----------------------------------------------------------------------------------
@njit(cache=True)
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


@njit(cache=True)
def _edge_term(values, i, j, v):
    """Edge (i, j) drilling term: +v on node j (theta_j), -v on node i (theta_i)."""
    values[j] += v
    values[i] -= v


@njit(cache=True)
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
        _edge_term(Nu, i, j, M * cu)
        _edge_term(Nv, i, j, M * cv)
        _edge_term(Nux, i, j, Mx * cu)
        _edge_term(Nuy, i, j, My * cu)
        _edge_term(Nvx, i, j, Mx * cv)
        _edge_term(Nvy, i, j, My * cv)


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def _lower_btdb_iso(K, B, d11, d12, d33, w):
    """Lower triangle of K += w B^T D B, B (3, 12), K (12, 12), D = [[d11, d12, 0], [d12, d11, 0], [0, 0, d33]]."""
    for c in range(12):
        e0 = w * (d11 * B[0, c] + d12 * B[1, c])
        e1 = w * (d12 * B[0, c] + d11 * B[1, c])
        e2 = w * d33 * B[2, c]
        for r in range(c + 1):
            K[c, r] += B[0, r] * e0 + B[1, r] * e1 + B[2, r] * e2


@njit(cache=True)
def _lower_btb_shear(K, B, w):
    """Lower triangle of K += w B^T B for the two transverse shear rows B (2, 12), K (12, 12)."""
    for c in range(12):
        e0 = w * B[0, c]
        e1 = w * B[1, c]
        for r in range(c + 1):
            K[c, r] += B[0, r] * e0 + B[1, r] * e1



#: ``formulation`` codes of the quad kernels (the case key ``[[shells]] formulation``).
FORMULATIONS = {"mitc4": 0, "mitc4+": 1, "dkq": 2, "dkmq": 3}


@njit(cache=True)
def _covariant_membrane_rows(r, s, X, row_rr, row_ss, row_rs):
    """Covariant membrane strains e_rr, e_ss, e_rs (Ko, Lee & Bathe 2017, eq. 7b) of the bilinear
    mid-surface X (4, 3) at (r, s): rows (12,) over the mid-surface translations (u, v, w) per node."""
    for i in range(3):
        xr = 0.0
        xs = 0.0
        xd = 0.0
        for a in range(4):
            xr += 0.25 * _XI_NODE[a] * X[a, i]
            xs += 0.25 * _ETA_NODE[a] * X[a, i]
            xd += 0.25 * _XI_NODE[a] * _ETA_NODE[a] * X[a, i]
        gr = xr + s * xd
        gs = xs + r * xd
        for a in range(4):
            nr = 0.25 * _XI_NODE[a] * (1.0 + _ETA_NODE[a] * s)
            ns = 0.25 * _ETA_NODE[a] * (1.0 + _XI_NODE[a] * r)
            row_rr[3 * a + i] = gr * nr
            row_ss[3 * a + i] = gs * ns
            row_rs[3 * a + i] = 0.5 * (gr * ns + gs * nr)


@njit(cache=True)
def mitc4_plus_tying(X, tie, coef, scratch):
    """MITC4+ tying strains and interpolation coefficients of one element (Ko, Lee & Bathe 2017).

    tie rows (5, 12): e_rr at A (0, 1), B (0, -1), e_ss at C (1, 0), D (-1, 0), e_rs at E (0, 0);
    coef = a_A, a_B, a_C, a_D, a_E with c_r, c_s the in-plane components of the distortion vector
    x_d = c_r x_r + c_s x_s + c_n n (X in the mean-plane frame, so x_r, x_s lie in that plane),
    d = c_r^2 + c_s^2 - 1, a_A = c_r (c_r - 1)/(2d), a_B = c_r (c_r + 1)/(2d), a_C = c_s (c_s - 1)/(2d),
    a_D = c_s (c_s + 1)/(2d), a_E = 2 c_r c_s / d (their eq. 27); coef[5:7] = c_r, c_s and coef[7:17] the
    coefficients of :func:`_inplane_coefficients`. scratch: (12,) work row.
    """
    _covariant_membrane_rows(0.0, 1.0, X, tie[0], scratch, scratch)
    _covariant_membrane_rows(0.0, -1.0, X, tie[1], scratch, scratch)
    _covariant_membrane_rows(1.0, 0.0, X, scratch, tie[2], scratch)
    _covariant_membrane_rows(-1.0, 0.0, X, scratch, tie[3], scratch)
    _covariant_membrane_rows(0.0, 0.0, X, scratch, scratch, tie[4])
    xr0 = xr1 = xs0 = xs1 = xd0 = xd1 = 0.0
    for a in range(4):
        xr0 += 0.25 * _XI_NODE[a] * X[a, 0]
        xr1 += 0.25 * _XI_NODE[a] * X[a, 1]
        xs0 += 0.25 * _ETA_NODE[a] * X[a, 0]
        xs1 += 0.25 * _ETA_NODE[a] * X[a, 1]
        xd0 += 0.25 * _XI_NODE[a] * _ETA_NODE[a] * X[a, 0]
        xd1 += 0.25 * _XI_NODE[a] * _ETA_NODE[a] * X[a, 1]
    det = xr0 * xs1 - xr1 * xs0
    cr = (xd0 * xs1 - xd1 * xs0) / det
    cs = (xr0 * xd1 - xr1 * xd0) / det
    d = cr * cr + cs * cs - 1.0
    coef[0] = cr * (cr - 1.0) / (2.0 * d)
    coef[1] = cr * (cr + 1.0) / (2.0 * d)
    coef[2] = cs * (cs - 1.0) / (2.0 * d)
    coef[3] = cs * (cs + 1.0) / (2.0 * d)
    coef[4] = 2.0 * cr * cs / d
    coef[5] = cr
    coef[6] = cs
    _inplane_coefficients(cr, cs, coef)


@njit(cache=True)
def _inplane_coefficients(cr, cs, coef):
    """coef[7:12] = n1 ... n5 and coef[12:17] = m1 ... m5 of the in-plane assumed strain field
    (:func:`_mitc4_plus_inplane_rows`) from the distortion coefficients c_r, c_s.

    With g_r(s) = (1 + c_r s) x_r + c_s s x_s and g_s(r) = c_r r x_r + (1 + c_s r) x_s in the element's
    plane, the centre's base vectors against the point's dual vectors, x_i . g^j, are the entries of
    [[1 + c_s r, -c_s s], [-c_r r, 1 + c_r s]] / (1 + c_r s + c_s r); they are taken at the Gauss
    lines' points A, B = (0, +-1/sqrt 3) and C, D = (+-1/sqrt 3, 0)."""
    q = _GP
    dA, dB = 1.0 + cr * q, 1.0 - cr * q
    Arr, Ars = 1.0 / dA, -cs * q / dA
    Brr, Brs = 1.0 / dB, cs * q / dB
    dC, dD = 1.0 + cs * q, 1.0 - cs * q
    Css, Csr = 1.0 / dC, -cr * q / dC
    Dss, Dsr = 1.0 / dD, cr * q / dD
    coef[7] = 0.5 * (Arr * Arr - Brr * Brr)
    coef[8] = 0.5 * (Ars * Ars - Brs * Brs)
    coef[9] = 0.5 * (Arr * Arr + Brr * Brr)
    coef[10] = 0.5 * (Arr * Ars + Brr * Brs)
    coef[11] = 0.5 * (Arr * Ars - Brr * Brs)
    coef[12] = 0.5 * (Css * Css - Dss * Dss)
    coef[13] = 0.5 * (Csr * Csr - Dsr * Dsr)
    coef[14] = 0.5 * (Css * Css + Dss * Dss)
    coef[15] = 0.5 * (Csr * Css + Dsr * Dss)
    coef[16] = 0.5 * (Csr * Css - Dsr * Dss)


@njit(cache=True)
def _mitc4_plus_inplane_rows(r, s, tie, coef, out):
    """Assumed covariant membrane strains e_rr, e_ss, e_rs at (r, s) with the in-plane field of the
    2D-MITC4 element embedded in the MITC4+ shell (Ko, Lee & Bathe, Comput. Struct. 192, 2017; as
    restated for the MITC4+ membrane by Ko, Bathe & Zhang, Comput. Struct. 308, 2025, eq. 25): out
    (3, 12) over the mid-surface translations, from the tying rows of :func:`mitc4_plus_tying`.

    On the centre's base vectors: e_rr = c1 + lam s (...), e_ss = c2 + lam r (...), e_rs = c3 with
    lam = j0 / j = 1 / (1 + c_r s + c_s r) and c1 ... c6 the tying-point combinations below; then
    expressed on the point's base vectors g_r(s), g_s(r)."""
    aA, aB, aC, aD, aE, cr, cs = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5], coef[6]
    n1, n2, n3, n4, n5 = coef[7], coef[8], coef[9], coef[10], coef[11]
    m1, m2, m3, m4, m5 = coef[12], coef[13], coef[14], coef[15], coef[16]
    lam = 1.0 / (1.0 + cr * s + cs * r)
    r3 = _SQRT3
    grr, grs, gsr, gss = 1.0 + cr * s, cs * s, cr * r, 1.0 + cs * r
    for c in range(12):
        tA, tB, tC, tD, tE = tie[0, c], tie[1, c], tie[2, c], tie[3, c], tie[4, c]
        c6 = aA * tA + aB * tB + aC * tC + aD * tD + aE * tE
        c1 = 0.5 * (tA + tB) - c6
        c2 = 0.5 * (tC + tD) - c6
        c3 = tE
        c4 = 0.5 * (tA - tB)
        c5 = 0.5 * (tC - tD)
        err = c1 + lam * s * (r3 * (n1 * c1 + n2 * c2 + 2.0 * n5 * c3) + n3 * c4 + n4 * c5 + n1 * c6 / r3)
        ess = c2 + lam * r * (r3 * (m2 * c1 + m1 * c2 + 2.0 * m5 * c3) + m4 * c4 + m3 * c5 + m1 * c6 / r3)
        ers = c3
        out[0, c] = grr * grr * err + grs * grs * ess + 2.0 * grr * grs * ers
        out[1, c] = gsr * gsr * err + gss * gss * ess + 2.0 * gsr * gss * ers
        out[2, c] = grr * gsr * err + grs * gss * ess + (grr * gss + grs * gsr) * ers


@njit(cache=True)
def _cross_into(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def _continuum_rows(r, s, zeta, X, V, t, rows, g, vx):
    """Covariant strain rows (5, 24) e_rr, e_ss, e_rs, e_rz, e_sz of the continuum-mechanics-based
    4-node shell at (r, s, zeta) (Dvorkin & Bathe 1984; Ko, Lee & Bathe 2017, eqs. 1-5) and its base
    vectors g (3, 3) = g_r, g_s, g_z.

    x = sum h_a (x_a + zeta t/2 V_a), u = sum h_a (u_a + zeta t/2 theta_a x V_a) with the nodal
    directors V_a and global rotation vectors theta_a; node DOFs (u, v, w, rx, ry, rz), 6 a + j.
    g . (theta x V) = theta . (V x g) gives the rotation columns.
    """
    ht = 0.5 * t
    for i in range(3):
        gr = 0.0
        gs = 0.0
        gz = 0.0
        for a in range(4):
            hr = 0.25 * _XI_NODE[a] * (1.0 + _ETA_NODE[a] * s)
            hs = 0.25 * _ETA_NODE[a] * (1.0 + _XI_NODE[a] * r)
            ha = 0.25 * (1.0 + _XI_NODE[a] * r) * (1.0 + _ETA_NODE[a] * s)
            p = X[a, i] + zeta * ht * V[a, i]
            gr += hr * p
            gs += hs * p
            gz += ha * ht * V[a, i]
        g[0, i] = gr
        g[1, i] = gs
        g[2, i] = gz
    for a in range(4):
        hr = 0.25 * _XI_NODE[a] * (1.0 + _ETA_NODE[a] * s)
        hs = 0.25 * _ETA_NODE[a] * (1.0 + _XI_NODE[a] * r)
        ha = 0.25 * (1.0 + _XI_NODE[a] * r) * (1.0 + _ETA_NODE[a] * s)
        _cross_into(V[a], g[0], vx[0])
        _cross_into(V[a], g[1], vx[1])
        _cross_into(V[a], g[2], vx[2])
        b = 6 * a
        zt = zeta * ht
        for i in range(3):
            rows[0, b + i] = hr * g[0, i]
            rows[0, b + 3 + i] = hr * zt * vx[0, i]
            rows[1, b + i] = hs * g[1, i]
            rows[1, b + 3 + i] = hs * zt * vx[1, i]
            rows[2, b + i] = 0.5 * (hs * g[0, i] + hr * g[1, i])
            rows[2, b + 3 + i] = 0.5 * zt * (hs * vx[0, i] + hr * vx[1, i])
            rows[3, b + i] = 0.5 * hr * g[2, i]
            rows[3, b + 3 + i] = 0.5 * (ht * ha * vx[0, i] + hr * zt * vx[2, i])
            rows[4, b + i] = 0.5 * hs * g[2, i]
            rows[4, b + 3 + i] = 0.5 * (ht * ha * vx[1, i] + hs * zt * vx[2, i])


@njit(cache=True)
def mitc4_plus_work_arrays():
    """Scratch arrays of :func:`mitc4_plus_stiffness` (one set per thread)."""
    return (np.empty((5, 24)), np.empty((3, 3)), np.empty((3, 3)), np.empty((5, 24)), np.empty((3, 3)),
            np.empty((5, 12)), np.empty(17), np.empty(12), np.empty((3, 12)), np.empty((3, 12)),
            np.empty((5, 24)), np.empty((3, 3)), np.empty((4, 3)), np.empty(4), np.empty(24),
            np.empty(4), np.empty(4), np.empty(4), np.empty(5))


@njit(cache=True)
def _mitc4_plus_point_B(r, s, zeta, X, V, t, work, frame):
    """Cartesian strain rows B (5, 24) = eps11, eps22, gamma12, gamma23, gamma13 of the MITC4+ shell at
    (r, s, zeta) in the point's frame (t1 along g_r, t3 = g_z / |g_z|; frame (3, 3) rows t1, t2, t3),
    from the tying rows already in work (:func:`mitc4_plus_tying`); returns the Jacobian determinant.
    The director stretch e_zz is left out (zero normal stress)."""
    rows, g, gt, trow, vx, mtie, coef, asum, mdisp, B, A = (work[0], work[1], work[2], work[3], work[4], work[5],
                                                        work[6], work[8], work[9], work[10], work[11])
    _continuum_rows(r, s, zeta, X, V, t, rows, g, vx)
    # MITC4 transverse shear, tied on the edges at this zeta
    _continuum_rows(0.0, 1.0, zeta, X, V, t, trow, gt, vx)
    for cc in range(24):
        rows[3, cc] = 0.5 * (1.0 + s) * trow[3, cc]
    _continuum_rows(0.0, -1.0, zeta, X, V, t, trow, gt, vx)
    for cc in range(24):
        rows[3, cc] += 0.5 * (1.0 - s) * trow[3, cc]
    _continuum_rows(1.0, 0.0, zeta, X, V, t, trow, gt, vx)
    for cc in range(24):
        rows[4, cc] = 0.5 * (1.0 + r) * trow[4, cc]
    _continuum_rows(-1.0, 0.0, zeta, X, V, t, trow, gt, vx)
    for cc in range(24):
        rows[4, cc] += 0.5 * (1.0 - r) * trow[4, cc]
    # MITC4+ membrane: replace the mid-surface part of e_rr, e_ss, e_rs
    _covariant_membrane_rows(r, s, X, mdisp[0], mdisp[1], mdisp[2])
    _mitc4_plus_inplane_rows(r, s, mtie, coef, asum)
    for k in range(3):
        for a in range(4):
            for i in range(3):
                rows[k, 6 * a + i] += asum[k, 3 * a + i] - mdisp[k, 3 * a + i]
    # contravariant base vectors g^i = (g_j x g_k) / det and the point's frame
    det = (g[0, 0] * (g[1, 1] * g[2, 2] - g[1, 2] * g[2, 1]) - g[0, 1] * (g[1, 0] * g[2, 2] - g[1, 2] * g[2, 0])
           + g[0, 2] * (g[1, 0] * g[2, 1] - g[1, 1] * g[2, 0]))
    _cross_into(g[1], g[2], gt[0])
    _cross_into(g[2], g[0], gt[1])
    _cross_into(g[0], g[1], gt[2])
    nz = np.sqrt(g[2, 0] ** 2 + g[2, 1] ** 2 + g[2, 2] ** 2)
    d = 0.0
    for i in range(3):
        frame[2, i] = g[2, i] / nz
        d += g[0, i] * frame[2, i]
    n1 = 0.0
    for i in range(3):
        frame[0, i] = g[0, i] - d * frame[2, i]
        n1 += frame[0, i] ** 2
    n1 = np.sqrt(n1)
    for i in range(3):
        frame[0, i] /= n1
    _cross_into(frame[2], frame[0], frame[1])
    for i in range(3):
        for a in range(3):
            A[i, a] = (gt[i, 0] * frame[a, 0] + gt[i, 1] * frame[a, 1] + gt[i, 2] * frame[a, 2]) / det
    for cc in range(24):
        err = rows[0, cc]
        ess = rows[1, cc]
        ers = rows[2, cc]
        erz = rows[3, cc]
        esz = rows[4, cc]
        for k in range(5):
            if k == 0:
                p, q = 0, 0
            elif k == 1:
                p, q = 1, 1
            elif k == 2:
                p, q = 0, 1
            elif k == 3:
                p, q = 1, 2
            else:
                p, q = 0, 2
            v = (err * A[0, p] * A[0, q] + ess * A[1, p] * A[1, q] + ers * (A[0, p] * A[1, q] + A[1, p] * A[0, q])
                 + erz * (A[0, p] * A[2, q] + A[2, p] * A[0, q]) + esz * (A[1, p] * A[2, q] + A[2, p] * A[1, q]))
            B[k, cc] = v if k < 2 else 2.0 * v
    return det


@njit(cache=True)
def _mitc4_plus_geometry(xl, z, X, h, zlink):
    """Mid-surface coordinates X (4, 3) = (mean-plane x, y, node height h), h from the link lengths
    z = offset - h (sum h = 0 on a quad's mean plane), and the offset-only link lengths zlink."""
    off = 0.25 * (z[0] + z[1] + z[2] + z[3])
    for a in range(4):
        h[a] = off - z[a]
        zlink[a] = off
        X[a, 0] = xl[a, 0]
        X[a, 1] = xl[a, 1]
        X[a, 2] = h[a]


@njit(cache=True)
def mitc4_plus_stiffness(xl, z, V, t, E, nu, K, zlink, work):
    """Local 24x24 stiffness of the MITC4+ shell element (every entry overwritten).

    The continuum-mechanics-based 4-node shell (Dvorkin & Bathe 1984) on the element's bilinear
    mid-surface X = (mean-plane coordinates, node heights) with nodal directors V (4, 3) (local axes):
    MITC4 assumed transverse shear strains (tied at (0, +-1), (+-1, 0), same zeta), the mid-surface
    membrane strains replaced by the MITC4+ assumed field (Ko, Lee & Bathe, Comput. Struct. 182,
    2017, eqs. 7 and 27) with the 2D-MITC4 in-plane field (:func:`_mitc4_plus_inplane_rows`), the
    bending parts displacement-based; 2 x 2 x 2 Gauss; the shell material law (plane stress, shear factor 5/6) in each point's frame (:func:`_mitc4_plus_point_B`). The
    drilling rotation has no stiffness in this theory: a Hughes-Brezzi penalty (skew(grad u) -
    theta_z)^2 on the mean plane (2 x 2 Gauss, strength G t^3 over the element, the bending scale)
    supplies it (rigid-body exact through the node heights). zlink (4,): link lengths for :func:`hullvib.elements.flat_shell.rigid_link_and_rotate`
    (the offset only: the warp is in the geometry). Node DOFs (u, v, w, rx, ry, rz) in local axes.
    """
    B, X, h, prow, N, dx, dy, jac = work[10], work[12], work[13], work[14], work[15], work[16], work[17], work[18]
    frame = work[11]
    _mitc4_plus_geometry(xl, z, X, h, zlink)
    mitc4_plus_tying(X, work[5], work[6], work[7])
    c = E / (1.0 - nu * nu)
    G = 0.5 * E / (1.0 + nu)
    ks = SHEAR_CORRECTION * G
    K[:, :] = 0.0
    fr = np.empty((3, 3))
    for ig in range(8):
        r = _GP * _XI_NODE[ig % 4]
        s = _GP * _ETA_NODE[ig % 4]
        zeta = _GP if ig >= 4 else -_GP
        w = abs(_mitc4_plus_point_B(r, s, zeta, X, V, t, work, fr))
        for cc in range(24):
            e0 = w * c * (B[0, cc] + nu * B[1, cc])
            e1 = w * c * (nu * B[0, cc] + B[1, cc])
            e2 = w * c * 0.5 * (1.0 - nu) * B[2, cc]
            e3 = w * ks * B[3, cc]
            e4 = w * ks * B[4, cc]
            for rr in range(cc + 1):
                K[cc, rr] += B[0, rr] * e0 + B[1, rr] * e1 + B[2, rr] * e2 + B[3, rr] * e3 + B[4, rr] * e4
    # drilling: Hughes-Brezzi penalty on the mean plane, u_f = u - h ry, v_f = v + h rx, of strength
    # G t^3 over the element (the bending scale: a membrane-scale G t locks the bending of curved
    # elements, whose bending rotations have a component about the element normal)
    area = 0.0
    for ig in range(4):
        _q4_point(_GP * _XI_NODE[ig], _GP * _ETA_NODE[ig], xl, N, dx, dy, jac)
        area += jac[4]
    for ig in range(4):
        _q4_point(_GP * _XI_NODE[ig], _GP * _ETA_NODE[ig], xl, N, dx, dy, jac)
        for cc in range(24):
            prow[cc] = 0.0
        for a in range(4):
            b = 6 * a
            prow[b] = -0.5 * dy[a]
            prow[b + 1] = 0.5 * dx[a]
            prow[b + 3] = 0.5 * dx[a] * h[a]
            prow[b + 4] = 0.5 * dy[a] * h[a]
            prow[b + 5] = -N[a]
        gam = MITC4_PLUS_DRILL_RATIO * G * t * t * t * jac[4] / area
        for cc in range(24):
            e = gam * prow[cc]
            for rr in range(cc + 1):
                K[cc, rr] += prow[rr] * e
    for cc in range(24):
        for rr in range(cc):
            K[rr, cc] = K[cc, rr]


@njit(cache=True)
def mitc4_plus_resultants(xl, z, V, t, E, nu, d, work, Nr, Mr, Qr):
    """N, M (3,) and Q (2,) at the element centre of the MITC4+ shell from its local mid-surface
    DOFs d (24,): 2-point Gauss through the thickness of the stresses of :func:`_mitc4_plus_point_B`
    (axes t1, t2 of the centre, t1 along g_r, which is the mean-plane e1 of a flat element)."""
    B, X, h = work[10], work[12], work[13]
    zl = np.empty(4)
    _mitc4_plus_geometry(xl, z, X, h, zl)
    mitc4_plus_tying(X, work[5], work[6], work[7])
    c = E / (1.0 - nu * nu)
    G = 0.5 * E / (1.0 + nu)
    fr = np.empty((3, 3))
    for i in range(3):
        Nr[i] = 0.0
        Mr[i] = 0.0
    Qr[0] = 0.0
    Qr[1] = 0.0
    for iz in range(2):
        zeta = _GP if iz == 1 else -_GP
        _mitc4_plus_point_B(0.0, 0.0, zeta, X, V, t, work, fr)
        eps = np.zeros(5)
        for k in range(5):
            for cc in range(24):
                eps[k] += B[k, cc] * d[cc]
        sig0 = c * (eps[0] + nu * eps[1])
        sig1 = c * (nu * eps[0] + eps[1])
        sig2 = c * 0.5 * (1.0 - nu) * eps[2]
        wz = 0.5 * t
        zz = zeta * 0.5 * t
        Nr[0] += wz * sig0
        Nr[1] += wz * sig1
        Nr[2] += wz * sig2
        Mr[0] += wz * zz * sig0
        Mr[1] += wz * zz * sig1
        Mr[2] += wz * zz * sig2
        Qr[0] += wz * SHEAR_CORRECTION * G * eps[4]
        Qr[1] += wz * SHEAR_CORRECTION * G * eps[3]


@njit(cache=True)
def _q4_membrane_stiffness(xl, t, E, nu, Km, work):
    """Km += lower triangle of the 12x12 Allman drilling membrane stiffness (local DOFs u, v, theta_z per
    node): 3x3 Gauss for the strain energy (2x2 leaves a spurious mode of the Allman field on
    rectangles), the Hughes-Brezzi penalty at 1 point (Ibrahimbegovic et al. 1990)."""
    N, dx, dy, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy, g, Bm = (work[0], work[1], work[2], work[3], work[4], work[5],
                                                         work[6], work[7], work[8], work[9], work[10], work[11])
    c = E / (1.0 - nu * nu)
    G = 0.5 * E / (1.0 + nu)
    for ig in range(9):
        xi = _G3_POINT[ig % 3]
        eta = _G3_POINT[ig // 3]
        _q4_point(xi, eta, xl, N, dx, dy, jac)
        _q4_drill(xi, eta, xl, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy)
        _q4_membrane_B(N, dx, dy, Nux, Nuy, Nvx, Nvy, Bm, g)
        w = jac[4] * _G3_WEIGHT[ig % 3] * _G3_WEIGHT[ig // 3] * t
        _lower_btdb_iso(Km, Bm, c, c * nu, c * 0.5 * (1.0 - nu), w)
    _q4_point(0.0, 0.0, xl, N, dx, dy, jac)
    _q4_drill(0.0, 0.0, xl, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy)
    _q4_membrane_B(N, dx, dy, Nux, Nuy, Nvx, Nvy, Bm, g)
    gam = DRILL_PENALTY_RATIO * G * t * 4.0 * jac[4]
    for cc in range(12):
        e = gam * g[cc]
        for r in range(cc + 1):
            Km[cc, r] += g[r] * e


@njit(cache=True)
def _scatter_membrane_plate(Km, Kp, mmap, pmap, K):
    """K (24, 24) from the lower triangles of the membrane Km and plate Kp (uncoupled in the flat element)."""
    K[:, :] = 0.0
    for cc in range(12):
        mc = mmap[cc]
        pc = pmap[cc]
        for r in range(cc + 1):
            K[mc, mmap[r]] = Km[cc, r]
            K[mmap[r], mc] = Km[cc, r]
            K[pc, pmap[r]] = Kp[cc, r]
            K[pmap[r], pc] = Kp[cc, r]


@njit(cache=True)
def mitc4_flat_stiffness(xl, t, E, nu, K, work):
    """Local 24x24 stiffness of the flat MITC4 element with drilling (every entry overwritten).

    Membrane (u, v, theta_z) and plate (w, rx, ry) parts are accumulated in dense
    12x12 lower triangles, then placed into K with mmap / pmap (uncoupled in the flat element).
    """
    (N, dx, dy, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy, g, Bm, Bb, Bs, Dm, Db, tie, mmap, pmap, Km, Kp) = work
    c = E / (1.0 - nu * nu)
    cb = t * t * t / 12.0
    G = 0.5 * E / (1.0 + nu)
    ks = SHEAR_CORRECTION * G * t
    Km[:, :] = 0.0
    Kp[:, :] = 0.0
    _q4_membrane_stiffness(xl, t, E, nu, Km, work)
    # bending + MITC4 shear: 2x2 Gauss
    _q4_tying(xl, N, dx, dy, jac, tie)
    for ig in range(4):
        xi = _GP * _XI_NODE[ig]
        eta = _GP * _ETA_NODE[ig]
        _q4_point(xi, eta, xl, N, dx, dy, jac)
        _q4_plate_B(xi, eta, dx, dy, jac, tie, Bb, Bs)
        _lower_btdb_iso(Kp, Bb, c, c * nu, c * 0.5 * (1.0 - nu), jac[4] * cb)
        _lower_btb_shear(Kp, Bs, jac[4] * ks)
    _scatter_membrane_plate(Km, Kp, mmap, pmap, K)


# ----------------------------------------------------------------------------------
# DKQ / DKMQ flat element kernels (bending on the MITC4 element's Allman membrane)
# ----------------------------------------------------------------------------------
@njit(cache=True)
def _serendipity_derivs(xi, eta, jac, dNx, dNy):
    """Cartesian derivatives (8,) of the 8-node serendipity functions at (xi, eta): corners 0-3, then the
    mid-sides of edges (0, 1), (1, 2), (2, 3), (3, 0); jac from :func:`_q4_point` (straight edges, so the
    bilinear map is the geometry)."""
    x_xi, y_xi, x_eta, y_eta, det = jac[0], jac[1], jac[2], jac[3], jac[4]
    for a in range(8):
        if a < 4:
            sa = _XI_NODE[a]
            ta = _ETA_NODE[a]
            dxi = 0.25 * sa * (1.0 + ta * eta) * (2.0 * sa * xi + ta * eta)
            deta = 0.25 * ta * (1.0 + sa * xi) * (sa * xi + 2.0 * ta * eta)
        elif a == 4:
            dxi = -xi * (1.0 - eta)
            deta = -0.5 * (1.0 - xi * xi)
        elif a == 5:
            dxi = 0.5 * (1.0 - eta * eta)
            deta = -(1.0 + xi) * eta
        elif a == 6:
            dxi = -xi * (1.0 + eta)
            deta = 0.5 * (1.0 - xi * xi)
        else:
            dxi = -0.5 * (1.0 - eta * eta)
            deta = -(1.0 - xi) * eta
        dNx[a] = (y_eta * dxi - y_xi * deta) / det
        dNy[a] = (-x_eta * dxi + x_xi * deta) / det


@njit(cache=True)
def dkq_rotation_field(xl, t, nu, shear, H, qtie):
    """Rotations of the DKQ / DKMQ plate at the 8 serendipity nodes and the element's edge shear rows.

    H (8, 2, 12): beta_x, beta_y at the corners and mid-sides over the plate DOFs (w, rx, ry) per node
    (beta_x = ry, beta_y = -rx). Along edge k = (i, j), length L, unit tangent s, the rotation is
    quadratic, beta = linear + 4 s (1 - s) dbeta_k s_vec, with the normal rotation linear (Batoz & Ben
    Tahar, IJNME 18, 1982; Batoz & Dhatt, Modelisation des structures par elements finis, vol. 2,
    DKQ). The edge's Timoshenko-beam equilibrium Q = dM/ds with M = D dbeta_s/ds, Q = D_s gamma_s and the
    mean edge shear gamma_s = (w_j - w_i)/L + (beta_s,i + beta_s,j)/2 + 2/3 dbeta_k give
    dbeta_k = -3/2 A_k / (1 + phi_k), A_k = (w_j - w_i)/L + (beta_s,i + beta_s,j)/2,
    phi_k = 2 / (kappa (1 - nu)) (t / L)^2 (Katili, IJNME 36, 1993, DKMQ); ``shear`` False sets
    phi_k = 0, the Kirchhoff constraints of DKQ (gamma_s = 0 at the corners and mid-side).
    qtie (4, 12): edge shear force over D (flexural rigidity), Q_s / D = 12 A_k / (L^2 (1 + phi_k)), as the
    covariant components tied like MITC4's: xi-component at (0, -1), (0, +1), eta-component at (-1, 0),
    (+1, 0) (x_,xi = +-L/2 s on those edges); for DKMQ gamma_s = Q_s / D_s, for DKQ the edge-beam
    equilibrium shear (used in stress recovery only).
    """
    for a in range(8):
        for c in range(12):
            H[a, 0, c] = 0.0
            H[a, 1, c] = 0.0
    for a in range(4):
        H[a, 0, 3 * a + 2] = 1.0
        H[a, 1, 3 * a + 1] = -1.0
    for k in range(4):
        i = k
        j = (k + 1) % 4
        dx = xl[j, 0] - xl[i, 0]
        dy = xl[j, 1] - xl[i, 1]
        L = np.sqrt(dx * dx + dy * dy)
        sx = dx / L
        sy = dy / L
        phi = 2.0 / (SHEAR_CORRECTION * (1.0 - nu)) * (t / L) ** 2 if shear else 0.0
        cb = -1.5 / (1.0 + phi)
        cq = 12.0 / (L * L * (1.0 + phi))
        if k == 0:
            row, sgn = 0, 0.5 * L
        elif k == 1:
            row, sgn = 3, 0.5 * L
        elif k == 2:
            row, sgn = 1, -0.5 * L
        else:
            row, sgn = 2, -0.5 * L
        m = 4 + k
        for c in range(12):
            qtie[row, c] = 0.0
        for a, sw in ((i, -1.0), (j, 1.0)):
            # A_k row: (w_j - w_i)/L + s . (beta_i + beta_j)/2
            aw = sw / L
            arx = -0.5 * sy
            ary = 0.5 * sx
            H[m, 0, 3 * a] += cb * aw * sx
            H[m, 1, 3 * a] += cb * aw * sy
            H[m, 0, 3 * a + 1] += cb * arx * sx
            H[m, 1, 3 * a + 1] += cb * arx * sy - 0.5
            H[m, 0, 3 * a + 2] += cb * ary * sx + 0.5
            H[m, 1, 3 * a + 2] += cb * ary * sy
            qtie[row, 3 * a] += sgn * cq * aw
            qtie[row, 3 * a + 1] += sgn * cq * arx
            qtie[row, 3 * a + 2] += sgn * cq * ary


@njit(cache=True)
def _dkq_point_B(xi, eta, jac, H, qtie, dNx, dNy, Bb, Bq):
    """Curvature rows Bb (3, 12) = beta_x,x, beta_y,y, beta_x,y + beta_y,x of the serendipity rotation
    field and the Cartesian edge-shear rows Bq (2, 12) (qtie interpolated as MITC4's tied strains) at
    (xi, eta)."""
    _serendipity_derivs(xi, eta, jac, dNx, dNy)
    discrete_kirchhoff_curvatures(dNx, dNy, H, Bb)
    x_xi, y_xi, x_eta, y_eta, det = jac[0], jac[1], jac[2], jac[3], jac[4]
    for c in range(12):
        gxi = 0.5 * (1.0 - eta) * qtie[0, c] + 0.5 * (1.0 + eta) * qtie[1, c]
        geta = 0.5 * (1.0 - xi) * qtie[2, c] + 0.5 * (1.0 + xi) * qtie[3, c]
        Bq[0, c] = (y_eta * gxi - y_xi * geta) / det
        Bq[1, c] = (-x_eta * gxi + x_xi * geta) / det


@njit(cache=True)
def dkq_work_arrays():
    """Scratch arrays of :func:`dkq_flat_stiffness` beside :func:`mitc4_work_arrays` (one set per thread):
    H (8, 2, 12), qtie (4, 12), dNx, dNy (8,), Bq (2, 12)."""
    return np.empty((8, 2, 12)), np.empty((4, 12)), np.empty(8), np.empty(8), np.empty((2, 12))


@njit(cache=True)
def dkq_flat_stiffness(xl, t, E, nu, shear, K, work, dwork):
    """Local 24x24 stiffness of the flat DKQ (``shear`` False) or DKMQ (True) element with the Allman
    drilling membrane of :func:`mitc4_flat_stiffness` (every entry overwritten).

    Bending energy int kappa^T D_b kappa dA of :func:`dkq_rotation_field`'s rotations, 2x2 Gauss (Batoz &
    Ben Tahar 1982); DKMQ adds int Q_s^T Q_s / D_s dA of the tied edge shears (Katili 1993), D_s = 5/6 G t.
    """
    (N, dx, dy, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy, g, Bm, Bb, Bs, Dm, Db, tie, mmap, pmap, Km, Kp) = work
    H, qtie, dNx, dNy, Bq = dwork
    c = E / (1.0 - nu * nu)
    cb = t * t * t / 12.0
    Dflex = c * cb
    ks = SHEAR_CORRECTION * 0.5 * E / (1.0 + nu) * t
    Km[:, :] = 0.0
    Kp[:, :] = 0.0
    _q4_membrane_stiffness(xl, t, E, nu, Km, work)
    dkq_rotation_field(xl, t, nu, shear, H, qtie)
    for ig in range(4):
        xi = _GP * _XI_NODE[ig]
        eta = _GP * _ETA_NODE[ig]
        _q4_point(xi, eta, xl, N, dx, dy, jac)
        _dkq_point_B(xi, eta, jac, H, qtie, dNx, dNy, Bb, Bq)
        _lower_btdb_iso(Kp, Bb, c, c * nu, c * 0.5 * (1.0 - nu), jac[4] * cb)
        if shear:
            _lower_btb_shear(Kp, Bq, jac[4] * Dflex * Dflex / ks)
    _scatter_membrane_plate(Km, Kp, mmap, pmap, K)


@njit(cache=True)
def mitc4_work_arrays(mmap, pmap):
    """Scratch arrays of :func:`mitc4_flat_stiffness` (one set per thread); mmap, pmap from
    :func:`hullvib.elements.flat_shell.membrane_plate_dof_maps` (4)."""
    return (np.empty(4), np.empty(4), np.empty(4), np.empty(5),
            np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4),
            np.empty(12), np.empty((3, 12)), np.empty((3, 12)), np.empty((2, 12)),
            np.empty((3, 3)), np.empty((3, 3)), np.empty((5, 12)), mmap, pmap,
            np.empty((12, 12)), np.empty((12, 12)))


@njit(cache=True)
def local_directors(R, Vg, e, Vl):
    """Vl (4, 3): element e's nodal directors in its local axes (R @ Vg[e, a], turned to the side of the
    element normal e3); the element normal itself where no directors are given (Vg of shape (0, 4, 3))."""
    for a in range(4):
        if Vg.shape[0] == 0:
            Vl[a, 0] = 0.0
            Vl[a, 1] = 0.0
            Vl[a, 2] = 1.0
            continue
        for i in range(3):
            Vl[a, i] = R[i, 0] * Vg[e, a, 0] + R[i, 1] * Vg[e, a, 1] + R[i, 2] * Vg[e, a, 2]
        n = np.sqrt(Vl[a, 0] ** 2 + Vl[a, 1] ** 2 + Vl[a, 2] ** 2)
        sgn = 1.0 if Vl[a, 2] >= 0.0 else -1.0
        for i in range(3):
            Vl[a, i] *= sgn / n


@njit(cache=True)
def _smooth(normals, f, g, cos_crease):
    """Whether quads f and g meet at less than the crease angle (normals up to sign)."""
    d = normals[f, 0] * normals[g, 0] + normals[f, 1] * normals[g, 1] + normals[f, 2] * normals[g, 2]
    return abs(d) >= cos_crease


@njit(cache=True)
def _open_fan(conn, normals, ptr, elems, corners, cos_crease, e, node, scratch):
    """True when the quads at ``node`` within the crease angle of element ``e`` do not close around it
    (a free edge, a symmetry plane, a crease): some edge from the node belongs to one of them only."""
    cnt = 0
    for k in range(ptr[node], ptr[node + 1]):
        f = elems[k]
        if not _smooth(normals, f, e, cos_crease):
            continue
        b = corners[k]
        for o in (1, 3):
            j = conn[f, (b + o) % 4]
            found = False
            for i in range(cnt):
                if scratch[i, 0] == j:
                    scratch[i, 1] += 1
                    found = True
            if not found:
                scratch[cnt, 0] = j
                scratch[cnt, 1] = 1
                cnt += 1
    for i in range(cnt):
        if scratch[i, 1] == 1:
            return True
    return False


@njit(cache=True)
def _add_quad_nodes(conn, normals, ptr, elems, cos_crease, at, ref, skip, out, via, n):
    """Append to out[:n] the nodes (but ``skip``) of the quads at node ``at`` whose normal lies within
    the crease angle of quad ``ref``'s, each once, with the quad it came from in ``via``; returns the
    new count."""
    for k in range(ptr[at], ptr[at + 1]):
        f = elems[k]
        if not _smooth(normals, f, ref, cos_crease):
            continue
        for o in range(4):
            j = conn[f, o]
            if j == skip:
                continue
            dup = False
            for i in range(n):
                if out[i] == j:
                    dup = True
            if not dup:
                out[n] = j
                via[n] = f
                n += 1
    return n


@njit(cache=True)
def _edge_fit_normal(points, conn, normals, ptr, elems, cos_crease, e, node, n0, out):
    """out (3,): the normal at ``node`` of the quadric height function z = b x + c y + d x^2 + e x y +
    f y^2 through the node, fitted by least squares in the tangent frame of the estimate n0 to the
    nodes of two rings of quads: those at the node within the crease angle of element ``e``, and
    those at their nodes within the crease angle of the first-ring quad they are reached through;
    n0 where those nodes do not fix the five coefficients."""
    out[0], out[1], out[2] = n0[0], n0[1], n0[2]
    t1 = np.array([1.0, 0.0, 0.0]) if abs(n0[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 -= (t1[0] * n0[0] + t1[1] * n0[1] + t1[2] * n0[2]) * n0
    t1 /= np.sqrt(t1[0] ** 2 + t1[1] ** 2 + t1[2] ** 2)
    t2 = np.array([n0[1] * t1[2] - n0[2] * t1[1], n0[2] * t1[0] - n0[0] * t1[2], n0[0] * t1[1] - n0[1] * t1[0]])
    # the first ring: the nodes of the quads at the node; the second: those of the quads at them
    cap1 = 3 * (ptr[node + 1] - ptr[node]) + 1
    ring = np.empty(cap1, np.int64)
    via = np.empty(cap1, np.int64)      # a quad of the first ring at each of its nodes
    nr = _add_quad_nodes(conn, normals, ptr, elems, cos_crease, node, e, node, ring, via, 0)
    cap2 = nr
    for i in range(nr):
        cap2 += 4 * (ptr[ring[i] + 1] - ptr[ring[i]])
    pts = np.empty(cap2, np.int64)
    seen_via = np.empty(cap2, np.int64)
    npt = 0
    for i in range(nr):
        npt = _add_quad_nodes(conn, normals, ptr, elems, cos_crease, ring[i], via[i], node, pts, seen_via, npt)
    if npt < 5:
        return
    A = np.empty((npt, 5))
    z = np.empty(npt)
    h2 = 0.0
    for i in range(npt):
        dx = points[pts[i], 0] - points[node, 0]
        dy = points[pts[i], 1] - points[node, 1]
        dz = points[pts[i], 2] - points[node, 2]
        A[i, 0] = dx * t1[0] + dy * t1[1] + dz * t1[2]
        A[i, 1] = dx * t2[0] + dy * t2[1] + dz * t2[2]
        z[i] = dx * n0[0] + dy * n0[1] + dz * n0[2]
        h2 += A[i, 0] ** 2 + A[i, 1] ** 2
    h = np.sqrt(h2 / npt)
    for i in range(npt):
        x = A[i, 0] / h
        y = A[i, 1] / h
        A[i, 0] = x
        A[i, 1] = y
        A[i, 2] = x * x
        A[i, 3] = x * y
        A[i, 4] = y * y
        z[i] /= h
    N = A.T @ A
    lam = np.linalg.eigvalsh(N)
    if lam[0] <= 1e-8 * lam[4]:
        return
    c = np.linalg.solve(N, A.T @ z)
    v = n0 - c[0] * t1 - c[1] * t2
    v /= np.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    out[0], out[1], out[2] = v[0], v[1], v[2]


@njit(cache=True)
def _directors_kernel(points, conn, normals, ptr, elems, corners, cos_crease, out):
    n0 = np.empty(3)
    scratch = np.empty((4 * (int(np.max(ptr[1:] - ptr[:-1])) + 1), 2), np.int64)
    for e in range(conn.shape[0]):
        for a in range(4):
            node = conn[e, a]
            sx = 0.0
            sy = 0.0
            sz = 0.0
            for k in range(ptr[node], ptr[node + 1]):
                f = elems[k]
                d = normals[f, 0] * normals[e, 0] + normals[f, 1] * normals[e, 1] + normals[f, 2] * normals[e, 2]
                if abs(d) >= cos_crease:
                    # Max's weight of the corner triangle (node, next, previous node of quad f)
                    b = corners[k]
                    p = conn[f, b]
                    q1 = conn[f, (b + 1) % 4]
                    q2 = conn[f, (b + 3) % 4]
                    ax = points[q1, 0] - points[p, 0]
                    ay = points[q1, 1] - points[p, 1]
                    az = points[q1, 2] - points[p, 2]
                    bx = points[q2, 0] - points[p, 0]
                    by = points[q2, 1] - points[p, 1]
                    bz = points[q2, 2] - points[p, 2]
                    w = 1.0 / ((ax * ax + ay * ay + az * az) * (bx * bx + by * by + bz * bz))
                    cx = (ay * bz - az * by) * w
                    cy = (az * bx - ax * bz) * w
                    cz = (ax * by - ay * bx) * w
                    sg = 1.0 if cx * normals[f, 0] + cy * normals[f, 1] + cz * normals[f, 2] > 0.0 else -1.0
                    if d < 0.0:
                        sg = -sg
                    sx += sg * cx
                    sy += sg * cy
                    sz += sg * cz
            n = np.sqrt(sx * sx + sy * sy + sz * sz)
            n0[0] = sx / n
            n0[1] = sy / n
            n0[2] = sz / n
            if _open_fan(conn, normals, ptr, elems, corners, cos_crease, e, node, scratch):
                _edge_fit_normal(points, conn, normals, ptr, elems, cos_crease, e, node, n0, out[e, a])
            else:
                out[e, a, 0] = n0[0]
                out[e, a, 1] = n0[1]
                out[e, a, 2] = n0[2]


def shell_nodal_directors(points, conn, crease_angle: float = 30.0) -> np.ndarray:
    """Nodal directors of quads for ``formulation = "mitc4+"``: (ne, 4, 3) unit vectors.

    At each node of each element, the discrete surface normal of the quads at that node whose normal
    (e3 of :func:`hullvib.elements.flat_shell.shell_local_frame`) lies within ``crease_angle`` degrees
    of the element's own: the sum over those quads of Max's corner vectors
    ``(e1 x e2) / (|e1|^2 |e2|^2)``, e1 and e2 the quad's two edges from the node (N. Max, "Weights for
    computing vertex normals from facet normals", J. Graphics Tools 4(2), 1999), each turned to the
    element's side. It is the exact normal at an interior node whose neighbours lie on a sphere, on any
    mesh; a plain mean of the quads' normals is not, where the elements at a node differ in size. Where
    those quads do not close around the node (free edges, symmetry planes, creases) a one-sided normal
    is first-order only: there the director is the normal of a quadric height function fitted to two
    rings of quads (:func:`_edge_fit_normal`). A fold or junction steeper than the crease angle keeps
    each side's own normal.

    Parameters
    ----------
    points : (nn, 3) float
    conn : (ne, 4) int
    crease_angle : float, degrees
    """
    from hullvib.elements.flat_shell import shell_local_frame

    conn = np.ascontiguousarray(conn, dtype=np.int64)
    out = np.empty((len(conn), 4, 3))
    if len(conn) == 0:
        return out
    points = np.ascontiguousarray(points, dtype=float)
    normals = np.ascontiguousarray(shell_local_frame(points[conn])[:, 2, :])
    order = np.argsort(conn.ravel(), kind="stable")
    elems = (order // 4).astype(np.int64)
    corners = (order % 4).astype(np.int64)
    counts = np.bincount(conn.ravel(), minlength=int(conn.max()) + 1)
    ptr = np.zeros(len(counts) + 1, np.int64)
    np.cumsum(counts, out=ptr[1:])
    _directors_kernel(points, conn, normals, ptr, elems, corners, float(np.cos(np.radians(crease_angle))), out)
    return out


@njit(cache=True)
def _mitc4_resultant_kernel(R, xl, z, t, E, nu, form, V, u, mmap, pmap, Nout, Mout, Qout):
    ne = xl.shape[0]
    nchunk = (ne + ELEMENTS_PER_CHUNK - 1) // ELEMENTS_PER_CHUNK
    for ic in range(nchunk):
        N, dx, dy, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy, g, Bm, Bb, Bs, Dm, Db, tie, _, _, _, _ = mitc4_work_arrays(mmap, pmap)
        plus = mitc4_plus_work_arrays()
        H, qtie, dNx, dNy, Bq = dkq_work_arrays()
        d = np.empty(24)
        zl = np.empty(4)
        Vl = np.empty((4, 3))
        for e in range(ic * ELEMENTS_PER_CHUNK, min(ne, (ic + 1) * ELEMENTS_PER_CHUNK)):
            if form[e] == 1:
                local_directors(R[e], V, e, Vl)
                off = 0.25 * (z[e, 0] + z[e, 1] + z[e, 2] + z[e, 3])
                for a in range(4):
                    zl[a] = off
                global_to_flat(u[e], zl, R[e], 4, d)
                mitc4_plus_resultants(xl[e], z[e], Vl, t[e], E[e], nu[e], d, plus, Nout[e], Mout[e], Qout[e])
                continue
            global_to_flat(u[e], z[e], R[e], 4, d)
            plane_stress_matrix(E[e], nu[e], t[e], Dm)
            plane_stress_matrix(E[e], nu[e], t[e] ** 3 / 12.0, Db)
            ks = SHEAR_CORRECTION * 0.5 * E[e] / (1.0 + nu[e]) * t[e]
            xe = xl[e]
            if form[e] < 2:
                _q4_tying(xe, N, dx, dy, jac, tie)
            _q4_point(0.0, 0.0, xe, N, dx, dy, jac)
            _q4_drill(0.0, 0.0, xe, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy)
            _q4_membrane_B(N, dx, dy, Nux, Nuy, Nvx, Nvy, Bm, g)
            if form[e] >= 2:
                # DKQ / DKMQ: curvature of the serendipity rotations, Q from the tied edge shear forces
                dkq_rotation_field(xe, t[e], nu[e], form[e] == 3, H, qtie)
                _dkq_point_B(0.0, 0.0, jac, H, qtie, dNx, dNy, Bb, Bq)
                ks = Db[0, 0]          # Q = D Bq d, D the flexural rigidity
                for c in range(12):
                    Bs[0, c] = Bq[0, c]
                    Bs[1, c] = Bq[1, c]
            else:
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
def mitc4_membrane_B(xl, xi: float, eta: float):
    """Membrane strain rows of the flat element at one point (for studies of the membrane field).

    Parameters
    ----------
    xl : (4, 2) float
        Mean-plane node coordinates (as :func:`hullvib.elements.flat_shell.flat_element_geometry`
        returns them).
    xi, eta : float
        Natural coordinates in [-1, 1].

    Returns
    -------
    Bm : (3, 12) float
        ``[eps_xx, eps_yy, gamma_xy]`` rows over the local membrane DOFs ``(u, v, theta_z)`` of the
        four nodes: bilinear part in the ``u, v`` columns, Allman drilling part in the ``theta_z`` columns.
    g : (12,) float
        Drilling penalty row ``(v,x - u,y)/2 - theta_z``.
    det : float
        Jacobian determinant of the bilinear map at (xi, eta).
    """
    xl = np.ascontiguousarray(xl, dtype=float)
    N, dx, dy, jac = np.empty(4), np.empty(4), np.empty(4), np.empty(5)
    Nu, Nv, Nux, Nuy, Nvx, Nvy = (np.empty(4) for _ in range(6))
    Bm, g = np.empty((3, 12)), np.empty(12)
    _q4_point(float(xi), float(eta), xl, N, dx, dy, jac)
    _q4_drill(float(xi), float(eta), xl, jac, Nu, Nv, Nux, Nuy, Nvx, Nvy)
    _q4_membrane_B(N, dx, dy, Nux, Nuy, Nvx, Nvy, Bm, g)
    return Bm, g, float(jac[4])


def mitc4_plus_membrane_strains(X, u, r: float, s: float) -> np.ndarray:
    """MITC4+ assumed covariant membrane strains [e_rr, e_ss, e_rs] at (r, s) (for studies and tests).

    Parameters
    ----------
    X : (4, 3) float
        Mid-surface node coordinates in the element's mean-plane frame (x, y, height), as the kernel
        builds them (the in-plane part of the distortion vector from the first two components).
    u : (4, 3) float
        Mid-surface node displacements, same frame.
    r, s : float
        Natural coordinates in [-1, 1].
    """
    X = np.ascontiguousarray(X, dtype=float)
    tie, coef, scratch, rows = np.empty((5, 12)), np.empty(17), np.empty(12), np.empty((3, 12))
    mitc4_plus_tying(X, tie, coef, scratch)
    _mitc4_plus_inplane_rows(float(r), float(s), tie, coef, rows)
    return rows @ np.asarray(u, dtype=float).ravel()


def formulation_codes(formulation, ne: int) -> np.ndarray:
    """(ne,) int64 codes of :data:`FORMULATIONS` from None (all ``"mitc4"``), one name, or (ne,) names / codes."""
    if formulation is None:
        return np.zeros(ne, np.int64)
    arr = np.asarray(formulation)
    if arr.dtype.kind in "US":
        bad = set(np.unique(arr).tolist()) - set(FORMULATIONS)
        if bad:
            raise InputError(f"formulation must be one of {sorted(FORMULATIONS)}, got {sorted(bad)}", key="formulation")
        arr = np.vectorize(FORMULATIONS.get, otypes=[np.int64])(arr)
    codes = np.broadcast_to(np.asarray(arr, dtype=np.int64), (ne,)).copy()
    if np.any((codes < 0) | (codes >= len(FORMULATIONS))):
        raise InputError("formulation codes must be " + ", ".join(f"{v} ({k})" for k, v in FORMULATIONS.items()),
                         key="formulation")
    return codes


def shell_mitc4_stiffness(xyz, thickness, E, nu, offset=None, formulation=None, directors=None) -> np.ndarray:
    """Stiffness matrices of MITC4 shell elements with drilling rotations.

    Parameters
    ----------
    xyz : (ne, 4, 3) float
        Global node coordinates, nodes in cyclic order.
    thickness, E, nu : (ne,) float (or scalars)
        Shell thickness, Young's modulus, Poisson ratio (isotropic).
    offset : (ne,) float, optional
        Mid-surface offset along e3 from the node (mean) plane, default 0.
    formulation : str or (ne,) str / int, optional
        ``"mitc4"`` (default, code 0): the flat element above; ``"mitc4+"`` (code 1): the MITC4+
        shell element (:func:`mitc4_plus_stiffness`); ``"dkq"`` (code 2) / ``"dkmq"`` (code 3): the flat
        element with DKQ / DKMQ bending (:func:`dkq_flat_stiffness`).
    directors : (ne, 4, 3) float, optional
        Nodal directors of the ``"mitc4+"`` elements (:func:`shell_nodal_directors`); default the
        element normal at every node (the element then has no curvature of its own).

    Returns
    -------
    (ne, 24, 24) float
        Global stiffness, DOF ``6*a + j`` (ux, uy, uz, rx, ry, rz).

    Notes
    -----
    MITC4 bending/shear (Dvorkin & Bathe 1984), Hughes-Brezzi / Ibrahimbegovic-
    Taylor-Wilson (1990) drilling membrane, rigid-link warping correction; the MITC4+ shell
    (Ko, Lee & Bathe 2017) with ``formulation = "mitc4+"``.
    """
    ne = np.shape(xyz)[0] if np.ndim(xyz) == 3 else 0
    return flat_shell_stiffness(xyz, 4, thickness, E, nu, offset,
                                _with_formulation(_quad_element_matrices, formulation_codes(formulation, ne),
                                                  checked_directors(directors, ne)))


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
    return flat_shell_lumped_mass(xyz, 4, thickness, rho, offset)


def shell_mitc4_consistent_mass(xyz, thickness, rho, offset=None) -> np.ndarray:
    """Consistent mass of MITC4 shell elements in global DOFs, shape (ne, 24, 24).

    ``rho t int N_a N_b dA`` on each translation and ``rho t^3 / 12 int N_a N_b dA`` on each
    of the three rotations (the element's bilinear interpolation; isotropic rotary inertia,
    including the drilling rotation, so the matrix is positive definite), built on the flat
    element and joined to the nodes by the same rigid links (warping, offset) as the stiffness,
    so an offset couples translations and rotations (the parallel-axis terms are included). The
    drilling field's in-plane displacements are not in the mass.

    Parameters
    ----------
    xyz : (ne, 4, 3) float
    thickness, rho : (ne,) float
    offset : (ne,) float, optional
    """
    return flat_shell_consistent_mass(xyz, 4, thickness, rho, offset)


def checked_directors(directors, ne: int) -> np.ndarray:
    """Finite (ne, 4, 3) float directors, or an empty (0, 4, 3) array for None (the element normals)."""
    if directors is None:
        return np.zeros((0, 4, 3))
    V = np.ascontiguousarray(directors, dtype=float)
    if V.shape != (ne, 4, 3) or not np.all(np.isfinite(V)) or np.any(np.linalg.norm(V, axis=2) == 0.0):
        raise InputError(f"directors must be finite non-zero vectors of shape ({ne}, 4, 3)", key="directors")
    return V


def _quad_element_matrices(*args):
    """The element matrices from the fused assembly's per-formulation kernels
    (:func:`hullvib.elements.block_assembly.quad_element_matrices`): one compiled code path."""
    from .block_assembly import quad_element_matrices

    return quad_element_matrices(*args)


def _with_formulation(kernel, form, V):
    """The kernel with the (ne,) formulation codes and the directors bound after the material arguments
    (the signature :func:`hullvib.elements.flat_shell.flat_shell_stiffness` / ``flat_shell_resultants`` call)."""

    def call(R, xl, z, t, E, nu, *rest):
        return kernel(R, xl, z, t, E, nu, form, V, *rest)

    return call


def shell_mitc4_resultants(xyz, thickness, E, nu, u_e, offset=None, formulation=None, directors=None) -> dict:
    """Stress resultants at the centre of MITC4 shell elements.

    Parameters
    ----------
    xyz : (ne, 4, 3) float
    thickness, E, nu : (ne,) float
    u_e : (ne, 24) float
        Global element displacements (DOF ``6*a + j``).
    offset : (ne,) float, optional
    formulation, directors : as for :func:`shell_mitc4_stiffness` (``"mitc4+"``: resultants of the
        MITC4+ shell, 2-point Gauss through the thickness at the centre; ``"dkq"`` / ``"dkmq"``: ``M`` from
        the serendipity rotation field, ``Q`` from the tied edge shear forces of
        :func:`dkq_rotation_field`, the edge-beam equilibrium shear for DKQ).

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
    ne = np.shape(xyz)[0] if np.ndim(xyz) == 3 else 0
    return flat_shell_resultants(xyz, 4, thickness, E, nu, u_e, offset,
                                 _with_formulation(_mitc4_resultant_kernel, formulation_codes(formulation, ne),
                                                   checked_directors(directors, ne)))
