"""Newmark modal superposition against independent references.

References:
- an independent Newmark recursion on the full (undecoupled) matrices, written below from
  Chopra, *Dynamics of Structures*, Table 5.4.2 (linear systems, incremental form) with the
  scalars m, c, k replaced by matrices: with all modes and a classical damping matrix the
  modal equations are the same recursion in another basis, so both agree to round-off;
- closed forms of the SDOF response (Chopra ch. 2-4) with the tolerance from Newmark's period
  error: average acceleration (beta = 1/4, gamma = 1/2) keeps the amplitude and lengthens the
  period by (T_bar - T) / T ~ (omega dt)^2 / 12 (Chopra sec. 5.5); its free vibration is exactly
  u_n = u_0 cos(n theta), tan(theta / 2) = omega dt / 2 (trapezoidal rule; Hughes 1987, sec. 9.1);
- the 2-DOF fixed-free chain of equal masses and springs, whose modes are known in closed form:
  omega^2 = (k/m) (3 -+ sqrt 5) / 2, shapes (1, (1 +- sqrt 5) / 2) (Chopra sec. 10.2 type example).
"""

import math

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from conftest import reference_newmark
from hullvib.errors import InputError, ModelError
from hullvib.analyses.newmark import NewmarkOptions
from hullvib.analyses.modal_superposition import modal_superposition, rayleigh_modal_damping


def base_chain(n_free=30, k=2.0e5, m=5.0):
    """Fixed-free chain on a prescribed base node 0 with consistent (non-diagonal) bar mass.

    Returns K_ff, K_fp, M_ff, M_fp as CSR.
    """
    nn = n_free + 1
    K = np.zeros((nn, nn))
    M = np.zeros((nn, nn))
    for e in range(n_free):
        ke, me = k * (1.0 + 0.02 * e), m * (1.0 - 0.01 * e)
        K[e:e + 2, e:e + 2] += ke * np.array([[1.0, -1.0], [-1.0, 1.0]])
        M[e:e + 2, e:e + 2] += me / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    c = sp.csr_matrix
    return c(K[1:, 1:]), c(K[1:, :1]), c(M[1:, 1:]), c(M[1:, :1])


def haversine(h, T):
    """Base motion z = h/2 (1 - cos(2 pi t / T)) for t <= T, with its exact derivatives."""
    Ob = 2.0 * math.pi / T

    def prescribed(t):
        t = np.asarray(t, dtype=float)
        on = t <= T
        z = np.where(on, 0.5 * h * (1.0 - np.cos(Ob * t)), 0.0)
        zd = np.where(on, 0.5 * h * Ob * np.sin(Ob * t), 0.0)
        zdd = np.where(on, 0.5 * h * Ob * Ob * np.cos(Ob * t), 0.0)
        return z[:, None], zd[:, None], zdd[:, None]

    return prescribed


def sdof(omega, m=2.0):
    """One DOF of mass m and stiffness m omega^2, as the arrays modal_superposition takes."""
    return np.array([omega**2]), np.ones((1, 1)), sp.csr_matrix([[m]])


# --------------------------------------------------------------- all modes vs independent Newmark


@pytest.mark.parametrize("beta, gamma", [(0.3025, 0.6), (0.25, 0.5)])
def test_all_modes_equal_independent_newmark_with_base_excitation(beta, gamma):
    # 30-DOF chain on a moving base, consistent mass, Rayleigh damping C = a M + b K
    # (classical, so the modal equations decouple exactly)
    K, K_fp, M, M_fp = base_chain()
    a_r, b_r = 2.0, 1.0e-4
    C, C_fp = a_r * M + b_r * K, a_r * M_fp + b_r * K_fp
    omega2, phi = sla.eigh(K.toarray(), M.toarray())
    zeta = rayleigh_modal_damping(omega2, a_r, b_r)
    dt, nsteps = 1e-3, 600
    opts = NewmarkOptions(dt=dt, duration=nsteps * dt, beta=beta, gamma=gamma, output_every=2, field_every=100)
    probes = [0, 14, 29]
    B = sp.csr_matrix(np.eye(30)[probes])
    Bp = sp.csr_matrix([[0.0], [0.0], [1.0]])  # the third probe reports the motion relative to ground + base
    base = haversine(0.1, 0.05)
    rm = modal_superposition(omega2, phi * 3.7, opts, M=M, modal_damping=zeta, prescribed=base,  # any mode scaling
                             K_fp=K_fp, C_fp=C_fp, M_fp=M_fp, output_matrix=B, output_matrix_p=Bp)

    zp, vp, ap = base(dt * np.arange(nsteps + 1))
    Mfp, Cfp, Kfp = (np.asarray(X.toarray()) for X in (M_fp, C_fp, K_fp))
    u, v, a = reference_newmark(K, C, M, dt, nsteps, lambda i: -(Mfp @ ap[i] + Cfp @ vp[i] + Kfp @ zp[i]),
                                beta=beta, gamma=gamma)
    rec = np.arange(0, nsteps + 1, 2)
    np.testing.assert_allclose(rm.time, dt * rec, rtol=0, atol=1e-15)
    for key, ref, base_part in (("u", u, zp), ("v", v, vp), ("a", a, ap)):
        expected = ref[rec][:, probes] + base_part[rec] @ np.array([[0.0, 0.0, 1.0]])
        scale = np.abs(expected).max()
        assert scale > 0
        np.testing.assert_allclose(rm.outputs[key], expected, rtol=0, atol=1e-9 * scale, err_msg=key)
    assert len(rm.fields) == nsteps // 100 + 1
    t_last, u_last = rm.fields[-1]
    assert t_last == pytest.approx(nsteps * dt)
    np.testing.assert_allclose(u_last, u[-1], rtol=0, atol=1e-9 * np.abs(u).max())


# ------------------------------------------------------------------------- SDOF closed forms


def test_free_vibration_is_the_trapezoidal_rule_cosine():
    # u(0) = u0, v(0) = 0, average acceleration: u_n = u0 cos(n theta) exactly (up to round-off),
    # theta = 2 atan(omega dt / 2); against the exact u0 cos(omega t) the error is bounded by the
    # phase drift u0 omega t (omega dt)^2 / 12 (period elongation, Chopra sec. 5.5)
    omega, u0, dt, nsteps = 2 * math.pi * 3.0, 0.01, 2e-3, 2000
    omega2, phi, M = sdof(omega)
    r = modal_superposition(omega2, phi, NewmarkOptions(dt=dt, duration=nsteps * dt, beta=0.25, gamma=0.5),
                            M=M, u0=[u0], output_matrix=sp.identity(1))
    n = np.arange(nsteps + 1)
    theta = 2.0 * math.atan(omega * dt / 2.0)
    u = r.outputs["u"][:, 0]
    np.testing.assert_allclose(u, u0 * np.cos(n * theta), rtol=0, atol=1e-10 * u0)
    np.testing.assert_allclose(r.outputs["v"][:, 0], -u0 * omega * np.sin(n * theta), rtol=0, atol=1e-10 * u0 * omega)
    t = n * dt
    drift = u0 * omega * t * (omega * dt) ** 2 / 12.0
    err = np.abs(u - u0 * np.cos(omega * t))
    assert np.all(err <= 1.05 * drift + 1e-15)
    assert err.max() > 0.5 * drift.max()  # the bound is sharp: the elongation is really there


def test_damped_step_load_closed_form():
    # step load p0 from rest, zeta = 0.05: u = p0/k [1 - e^{-zeta w t} (cos wd t + zeta / sqrt(1 - zeta^2) sin wd t)]
    # (Chopra eq. 4.3.2); the error of the average acceleration rule is the phase drift of the
    # transient part, <= (p0/k) omega t (omega dt)^2 / 12
    omega, zeta, m, p0, dt, nsteps = 2 * math.pi * 5.0, 0.05, 3.0, 150.0, 1e-3, 1500
    omega2, phi, M = sdof(omega, m)
    k = m * omega**2
    r = modal_superposition(omega2, phi, NewmarkOptions(dt=dt, duration=nsteps * dt, beta=0.25, gamma=0.5),
                            M=M, force=np.array([p0]), modal_damping=zeta, output_matrix=sp.identity(1))
    t = dt * np.arange(nsteps + 1)
    wd = omega * math.sqrt(1 - zeta**2)
    exact = p0 / k * (1 - np.exp(-zeta * omega * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)))
    tol = p0 / k * omega * t * (omega * dt) ** 2 / 12.0
    err = np.abs(r.outputs["u"][:, 0] - exact)
    assert np.all(err <= 1.1 * tol + 1e-12 * p0 / k)
    # a wrong damping ratio would be seen: 10 % more damping moves the response far outside the bound
    other = p0 / k * (1 - np.exp(-1.1 * zeta * omega * t) * np.cos(wd * t))
    assert np.abs(other - exact).max() > 10 * tol.max()


def test_undamped_harmonic_load_closed_form():
    # p(t) = p0 sin(W t) from rest: u = (p0/k) / (1 - r^2) [sin W t - r sin w t] (Chopra eq. 3.1.6),
    # given as a separable load (S, g); tolerance: phase drift of both components
    omega, Omega, m, p0, dt, nsteps = 2 * math.pi * 4.0, 2 * math.pi * 2.5, 1.5, 80.0, 1e-3, 2000
    omega2, phi, M = sdof(omega, m)
    k, ratio = m * omega**2, Omega / omega
    r = modal_superposition(omega2, phi, NewmarkOptions(dt=dt, duration=nsteps * dt, beta=0.25, gamma=0.5), M=M,
                            force=(np.array([[p0]]), lambda t: np.array([math.sin(Omega * t)])),
                            output_matrix=sp.identity(1))
    t = dt * np.arange(nsteps + 1)
    ust = p0 / k / (1 - ratio**2)
    exact = ust * (np.sin(Omega * t) - ratio * np.sin(omega * t))
    tol = abs(ust) * t * (Omega * (Omega * dt) ** 2 + ratio * omega * (omega * dt) ** 2) / 12.0
    err = np.abs(r.outputs["u"][:, 0] - exact)
    assert np.all(err <= 1.1 * tol + 1e-12 * abs(ust))


def test_two_dof_modes_in_closed_form():
    # fixed-free chain of two equal masses and springs, u0 = a1 phi1 + a2 phi2 with the closed-form
    # modes; each mode vibrates as the trapezoidal-rule cosine of its own frequency
    k, m, dt, nsteps = 4.0e4, 10.0, 1e-3, 800
    s5 = math.sqrt(5.0)
    omega2 = k / m * np.array([(3 - s5) / 2, (3 + s5) / 2])
    phi = np.array([[1.0, 1.0], [(1 + s5) / 2, (1 - s5) / 2]])
    K = k * np.array([[2.0, -1.0], [-1.0, 1.0]])
    M = sp.csr_matrix(m * np.eye(2))
    np.testing.assert_allclose(K @ phi, m * phi * omega2, rtol=1e-12)  # the closed form is an eigenpair
    a1, a2 = 2e-3, -5e-4
    r = modal_superposition(omega2, phi, NewmarkOptions(dt=dt, duration=nsteps * dt, beta=0.25, gamma=0.5), M=M,
                            u0=a1 * phi[:, 0] + a2 * phi[:, 1], output_matrix=sp.identity(2))
    n = np.arange(nsteps + 1)[:, None]
    theta = 2.0 * np.arctan(np.sqrt(omega2) * dt / 2.0)
    expected = a1 * np.cos(n * theta[0]) * phi[:, 0] + a2 * np.cos(n * theta[1]) * phi[:, 1]
    np.testing.assert_allclose(r.outputs["u"], expected, rtol=0, atol=1e-10 * np.abs(expected).max())


# --------------------------------------------------------------------------------- truncation


def three_storey():
    """3-DOF shear building (storey masses and stiffnesses), Rayleigh damping; dense K, C, M."""
    m = np.array([3.0e3, 2.5e3, 2.0e3])
    k = np.array([6.0e6, 4.0e6, 3.0e6])
    K = np.array([[k[0] + k[1], -k[1], 0.0], [-k[1], k[1] + k[2], -k[2]], [0.0, -k[2], k[2]]])
    M = np.diag(m)
    a_r, b_r = 0.8, 2.0e-3
    return K, a_r * M + b_r * K, M, a_r, b_r


def test_load_orthogonal_to_higher_modes_needs_one_mode():
    # f(t) = M phi_1 g(t) has phi_j^T f = 0 for j > 1: with classical damping only mode 1 responds,
    # so the first mode alone reproduces the independent full 3-DOF recursion (to round-off);
    # adding phi_3 to the load distribution makes the 1-mode result miss exactly the mode-3 response
    K, C, M, a_r, b_r = three_storey()
    omega2, phi = sla.eigh(K, M)
    dt, nsteps = 2e-3, 500
    opts = NewmarkOptions(dt=dt, duration=nsteps * dt)  # default beta = 0.3025, gamma = 0.6

    def g(t):
        return np.array([1.0e4 * math.sin(2 * math.pi * 3.0 * t) * math.exp(-t)])

    zeta = rayleigh_modal_damping(omega2, a_r, b_r)
    S1 = (M @ phi[:, 0])[:, None]
    r1 = modal_superposition(omega2[:1], phi[:, :1], opts, M=sp.csr_matrix(M), force=(S1, g),
                             modal_damping=zeta[:1], output_matrix=sp.identity(3))
    u_full, _, _ = reference_newmark(K, C, M, dt, nsteps, lambda i: S1[:, 0] * g(i * dt)[0], beta=0.3025, gamma=0.6)
    scale = np.abs(u_full).max()
    assert scale > 0
    np.testing.assert_allclose(r1.outputs["u"], u_full, rtol=0, atol=1e-9 * scale)

    S13 = (M @ (phi[:, 0] + 40.0 * phi[:, 2]))[:, None]
    r13 = modal_superposition(omega2[:1], phi[:, :1], opts, M=sp.csr_matrix(M), force=(S13, g),
                              modal_damping=zeta[:1], output_matrix=sp.identity(3))
    u13, _, _ = reference_newmark(K, C, M, dt, nsteps, lambda i: S13[:, 0] * g(i * dt)[0], beta=0.3025, gamma=0.6)
    np.testing.assert_allclose(r13.outputs["u"], u_full, rtol=0, atol=1e-9 * scale)  # mode 3 is cut off
    assert np.abs(u13 - u_full).max() > 1e-3 * scale  # ... and it was there in the full response


# ------------------------------------------------------------------ load forms, initial state


def test_force_forms_and_initial_conditions_against_independent_newmark():
    K, _, M, _ = base_chain(n_free=10)
    omega2, phi = sla.eigh(K.toarray(), M.toarray())
    dt, nsteps = 2e-4, 250
    opts = NewmarkOptions(dt=dt, duration=nsteps * dt, field_every=25)
    S = np.linspace(0.0, 1.0, 10)
    u0 = phi[:, 2] * 1e-3
    eye = sp.identity(10)
    u_ref, _, _ = reference_newmark(K, np.zeros((10, 10)), M, dt, nsteps, lambda i: S, u0=u0,
                                    beta=opts.beta, gamma=opts.gamma)
    atol = 1e-9 * np.abs(u_ref).max()
    for force in (S, lambda t: S.copy(), (S[:, None], lambda t: np.ones(1))):  # constant, callable, separable
        r = modal_superposition(omega2, phi, opts, M=M, force=force, u0=u0, output_matrix=eye)
        np.testing.assert_allclose(r.outputs["u"], u_ref, rtol=0, atol=atol)
    np.testing.assert_allclose(r.outputs["u"][0], u0, atol=1e-15)
    assert len(r.fields) == nsteps // 25 + 1
    calls = []
    modal_superposition(omega2, phi, opts, M=M, force=S, progress=lambda i, n: calls.append(i))
    assert calls[-1] == nsteps and len(calls) >= 50


def test_modal_input_errors():
    K, _, M, _ = base_chain(n_free=6)
    omega2, phi = sla.eigh(K.toarray(), M.toarray())
    opts = NewmarkOptions(dt=1e-4, duration=1e-2)
    bad = phi.copy()
    bad[:, 1] += 0.3 * bad[:, 0]
    with pytest.raises(ModelError, match="M-orthogonal"):
        modal_superposition(omega2, bad, opts, M=M)
    with pytest.raises(InputError):
        modal_superposition(omega2[:3], phi, opts, M=M)
    with pytest.raises(InputError):
        modal_superposition(omega2, phi, opts, M=M, modal_damping=[0.01, 0.02])
    # conditionally stable parameters (2 beta < gamma): critical step Omega_crit = 1 / sqrt(gamma/2 - beta)
    # = 2.24 for beta = 0.1, gamma = 0.6 (Hughes 1987, sec. 9.1); omega_max dt = 3 is beyond it
    wmax = math.sqrt(omega2.max())
    with pytest.raises(InputError) as e:
        modal_superposition(omega2, phi, NewmarkOptions(dt=3.0 / wmax, duration=1.0, beta=0.1, gamma=0.6), M=M)
    assert e.value.key == "analysis.dt"
