"""Tests of the direct Newmark-beta integrator (hullvib.analyses.newmark)."""

import math

import numpy as np
import pytest
import scipy.sparse as sp

from hullvib.errors import InputError, ModelError
from hullvib.analyses.damping import rayleigh_damping
from hullvib.analyses.newmark import newmark_direct
from hullvib.analyses.newmark_core import NewmarkOptions
from hullvib.analyses.newmark_stability import (
    algorithmic_damping,
    check_stability,
    critical_time_step,
    newmark_amplification,
    spectral_radius,
)


def sdof(k=4.0 * math.pi**2, m=1.0):
    return sp.csr_matrix([[k]]), sp.csr_matrix([[m]])


def chain(n_free, k=1.0e4, m=2.0, consistent=False, two_supports=False):
    """Spring chain: prescribed node 0, free nodes 1..n_free, optional prescribed last node.

    Returns K_ff, K_fp, M_ff, M_fp (sparse CSR) and the prescribed node indices.
    """
    nn = n_free + 1 + (1 if two_supports else 0)
    ks = k * (1.0 + 0.1 * np.arange(nn - 1))  # unequal springs
    K = np.zeros((nn, nn))
    M = np.zeros((nn, nn))
    for e, ke in enumerate(ks):
        K[e:e + 2, e:e + 2] += ke * np.array([[1.0, -1.0], [-1.0, 1.0]])
        me = m * (1.0 + 0.05 * e)
        if consistent:
            M[e:e + 2, e:e + 2] += me / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
        else:
            M[e:e + 2, e:e + 2] += me / 2.0 * np.eye(2)
    pres = [0, nn - 1] if two_supports else [0]
    free = [i for i in range(nn) if i not in pres]
    c = sp.csr_matrix
    return (c(K[np.ix_(free, free)]), c(K[np.ix_(free, pres)]), c(M[np.ix_(free, free)]),
            c(M[np.ix_(free, pres)]))


# ----------------------------------------------------------------- amplification


@pytest.mark.parametrize("xi", [0.0, 0.05])
def test_sdof_free_vibration_equals_amplification_power(xi):
    K, M = sdof()
    w = 2.0 * math.pi
    C = sp.csr_matrix([[2.0 * xi * w]])
    dt, nsteps = 0.02, 300
    opts = NewmarkOptions(dt=dt, duration=nsteps * dt)
    u0, v0 = 0.7, -1.3
    res = newmark_direct(K, M, C, opts, output_matrix=sp.identity(1), u0=[u0], v0=[v0])
    a0 = -(2 * xi * w * v0 + w * w * u0)  # consistent initial acceleration of the SDOF
    A = newmark_amplification(w * dt, xi, 0.3025, 0.6)
    x = np.array([u0, dt * v0, dt * dt * a0])
    for n in (1, 17, nsteps):
        xn = np.linalg.matrix_power(A, n) @ x
        got = np.array([res.outputs["u"][n, 0], dt * res.outputs["v"][n, 0], dt * dt * res.outputs["a"][n, 0]])
        np.testing.assert_allclose(got, xn, rtol=0, atol=1e-10)


def test_algorithmic_damping_and_period_elongation_reference_values():
    # beta = 0.3025, gamma = 0.6: xi_bar = 0.0050, 0.0240, 0.0431 and T_bar/T - 1 = 0.0009,
    # 0.0211, 0.0803 at Omega = 0.1, 0.5, 1 (tabulated values from the eigenvalues of the
    # Newmark amplification matrix; definitions of Hughes 1987, sec. 9.1.3).
    xi_b, pe = algorithmic_damping([0.1, 0.5, 1.0], 0.3025, 0.6)
    np.testing.assert_array_equal(np.round(xi_b, 4), [0.0050, 0.0240, 0.0431])
    np.testing.assert_array_equal(np.round(pe, 4), [0.0009, 0.0211, 0.0803])
    # trapezoidal rule: no algorithmic damping; period error Omega^2/12 to leading order
    # (Hughes 1987, sec. 9.1.3)
    xi_t, pe_t = algorithmic_damping(0.01, 0.25, 0.5)
    assert abs(xi_t) < 1e-12
    assert pe_t == pytest.approx(0.01**2 / 12.0, rel=1e-3)


def test_spectral_radius_limit():
    # gamma = 1/2 + alpha, beta = (1 + alpha)^2 / 4 with alpha = 0.1: the limiting amplification
    # matrix has a double root -(1 - alpha)/(1 + alpha) -> rho_inf = 0.9/1.1 = 0.8182
    assert round(spectral_radius(1e7, 0.3025, 0.6), 4) == 0.8182
    assert spectral_radius(1e7, 0.3025, 0.6) == pytest.approx(0.9 / 1.1, rel=1e-6)
    # unconditionally stable: rho <= 1 over the whole range
    rho = spectral_radius(np.logspace(-2, 4, 40), 0.3025, 0.6)
    assert np.all(rho <= 1.0 + 1e-12)


@pytest.mark.parametrize("beta,gamma,xi", [(0.1, 0.6, 0.0), (0.1, 0.6, 0.05), (1.0 / 6.0, 0.5, 0.0)])
def test_critical_time_step_is_stability_limit(beta, gamma, xi):
    # linear acceleration method (beta = 1/6, gamma = 1/2): Omega_crit = sqrt(12) (Bathe 1996, Table 9.4)
    wmax = 37.0
    dtc = critical_time_step(wmax, beta, gamma, xi)
    if beta == 1.0 / 6.0:
        assert dtc * wmax == pytest.approx(math.sqrt(12.0), rel=1e-12)
    assert spectral_radius(wmax * dtc * (1 - 1e-4), beta, gamma, xi) <= 1.0 + 1e-9
    assert spectral_radius(wmax * dtc * (1 + 1e-3), beta, gamma, xi) > 1.0 + 1e-6
    assert critical_time_step(wmax, 0.3025, 0.6) == math.inf


# --------------------------------------------------------------------- energy


@pytest.mark.parametrize("model", ["sdof", "chain"])
def test_trapezoidal_rule_conserves_energy(model):
    # gamma = 1/2, beta = 1/4 conserves E = (v^T M v + u^T K u)/2 exactly in free vibration
    # (Hughes 1987, sec. 9.1.4, energy method)
    if model == "sdof":
        K, M = sdof()
        u0 = np.array([0.01])
    else:
        K, _, M, _ = chain(6, consistent=True)
        u0 = np.linspace(0.001, 0.006, 6) ** 2
    nf = K.shape[0]
    opts = NewmarkOptions(dt=0.013, duration=10000 * 0.013, beta=0.25, gamma=0.5)
    res = newmark_direct(K, M, None, opts, output_matrix=sp.identity(nf), u0=u0, solver="superlu")
    U, V = res.outputs["u"], res.outputs["v"]
    assert U.shape == (10001, nf)
    E = 0.5 * np.einsum("ti,ti->t", V, (M @ V.T).T) + 0.5 * np.einsum("ti,ti->t", U, (K @ U.T).T)
    assert np.max(np.abs(E / E[0] - 1.0)) < 1e-12
    # the default beta = 0.3025, gamma = 0.6 dissipates it
    res_d = newmark_direct(K, M, None, NewmarkOptions(dt=0.013, duration=1000 * 0.013),
                           output_matrix=sp.identity(nf), u0=u0)
    Ud, Vd = res_d.outputs["u"][-1], res_d.outputs["v"][-1]
    assert 0.5 * Vd @ (M @ Vd) + 0.5 * Ud @ (K @ Ud) < 0.999 * E[0]


# -------------------------------------------------------------- base excitation


def haversine_base(h, T):
    """z_b = h/2 (1 - cos(2 pi t / T)) on [0, T], 0 after, and its exact derivatives."""
    Ob = 2.0 * math.pi / T

    def prescribed(t):
        t = np.asarray(t, dtype=float)
        on = (t >= 0.0) & (t <= T)
        z = np.where(on, 0.5 * h * (1.0 - np.cos(Ob * t)), 0.0)
        zd = np.where(on, 0.5 * h * Ob * np.sin(Ob * t), 0.0)
        zdd = np.where(on, 0.5 * h * Ob * Ob * np.cos(Ob * t), 0.0)
        return z[:, None], zd[:, None], zdd[:, None]

    return prescribed


def haversine_sdof_exact(t, w, h, T):
    """Closed form of u'' + w^2 u = w^2 z_b(t), u(0) = u'(0) = 0 (z_b the haversine bump).

    On [0, T]: u = h/2 [1 - r cos(Ob t) + (r - 1) cos(w t)], r = w^2 / (w^2 - Ob^2)
    (particular + homogeneous solution); after T: free vibration from u(T), u'(T).
    """
    Ob = 2.0 * math.pi / T
    r = w * w / (w * w - Ob * Ob)
    t = np.asarray(t, dtype=float)

    def forced(s):
        return 0.5 * h * (1.0 - r * np.cos(Ob * s) + (r - 1.0) * np.cos(w * s))

    uT = forced(T)
    vT = 0.5 * h * (r * Ob * math.sin(Ob * T) - (r - 1.0) * w * math.sin(w * T))
    free = uT * np.cos(w * (t - T)) + vT / w * np.sin(w * (t - T))
    return np.where(t <= T, forced(t), free)


@pytest.mark.parametrize("beta,gamma,order", [(0.25, 0.5, 2.0), (0.3025, 0.6, 1.0)])
def test_base_excited_sdof_convergence_order(beta, gamma, order):
    m, k = 10.0, 10.0 * (2.0 * math.pi * 1.3) ** 2
    w = math.sqrt(k / m)
    h, T, duration = 0.1, 0.3, 1.5
    K, M = sp.csr_matrix([[k]]), sp.csr_matrix([[m]])
    K_fp = sp.csr_matrix([[-k]])
    prescribed = haversine_base(h, T)
    errors = []
    dts = [T / 40, T / 80, T / 160, T / 320]
    for dt in dts:
        opts = NewmarkOptions(dt=dt, duration=duration, beta=beta, gamma=gamma)
        B = sp.csr_matrix([[1.0], [0.0]])
        Bp = sp.csr_matrix([[0.0], [1.0]])  # second probe: the base itself
        res = newmark_direct(K, M, None, opts, prescribed=prescribed, K_fp=K_fp,
                             output_matrix=B, output_matrix_p=Bp)
        exact = haversine_sdof_exact(res.time, w, h, T)
        errors.append(np.max(np.abs(res.outputs["u"][:, 0] - exact)))
        zb, _, zbdd = prescribed(res.time)
        np.testing.assert_array_equal(res.outputs["u"][:, 1], zb[:, 0])
        np.testing.assert_array_equal(res.outputs["a"][:, 1], zbdd[:, 0])
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 0.05 * h
    np.testing.assert_allclose(rates, order, atol=0.15)


# ------------------------------------------------------------- rigid translation


def test_rigid_translation_of_two_supports():
    K, K_fp, M, M_fp = chain(3, consistent=True, two_supports=True)
    C, _, _ = rayleigh_damping(K, M, alpha=0.0, beta=2e-3)
    C_fp, _, _ = rayleigh_damping(K_fp, M_fp, alpha=0.0, beta=2e-3)
    c = 0.37  # m/s, both supports u_p = c t

    def prescribed(t):
        t = np.asarray(t)
        return np.column_stack([c * t, c * t]), np.full((t.size, 2), c), np.zeros((t.size, 2))

    opts = NewmarkOptions(dt=1e-3, duration=0.5, field_every=100)
    res = newmark_direct(K, M, C, opts, prescribed=prescribed, K_fp=K_fp, C_fp=C_fp, M_fp=M_fp,
                         output_matrix=sp.identity(3), v0=np.full(3, c))
    U, A = res.outputs["u"], res.outputs["a"]
    up = c * res.time
    # round-off scales: internal forces k |u| and accelerations (k/m) |u| cancel exactly
    k_scale = abs(K).max() * up.max()
    spring_force = (K @ U.T).T + np.outer(up, K_fp @ np.ones(2))  # K_ff u_f + K_fp u_p
    assert np.max(np.abs(spring_force)) < 1e-12 * k_scale
    assert np.max(np.abs(A)) < 1e-12 * k_scale / M.diagonal().min()  # relative acceleration (a_p = 0)
    assert np.max(np.abs(A)) < 1e-11  # m/s^2
    np.testing.assert_allclose(U, np.repeat(up[:, None], 3, axis=1), rtol=0, atol=1e-12)
    assert len(res.fields) == 6 and res.fields[-1][0] == pytest.approx(0.5)


# ----------------------------------------------------------------- validation


def test_options_validation_errors():
    with pytest.raises(InputError) as e:
        NewmarkOptions(dt=0.01, duration=1.0, gamma=0.45).validate()
    assert e.value.key == "analysis.gamma" and "gamma" in str(e.value)
    with pytest.raises(InputError) as e:
        NewmarkOptions(dt=0.0, duration=1.0).validate()
    assert e.value.key == "analysis.dt"
    with pytest.raises(InputError) as e:
        NewmarkOptions(dt=-1e-3, duration=1.0).validate()
    assert e.value.key == "analysis.dt"
    with pytest.raises(InputError) as e:
        NewmarkOptions(dt=0.01, duration=0.005).validate()
    assert e.value.key == "analysis.duration"
    with pytest.raises(InputError):
        NewmarkOptions(dt=0.01, duration=1.0, output_every=0).validate()
    assert NewmarkOptions(dt=0.0015, duration=0.3).nsteps == 200


def test_conditional_stability_checks():
    K, M = sdof(k=1.0e4, m=1.0)  # omega = 100 rad/s
    opts_cond = NewmarkOptions(dt=0.03, duration=0.3, beta=0.1, gamma=0.6)
    dtc = critical_time_step(100.0, 0.1, 0.6)  # = sqrt(5)/100 = 0.02236 s
    with pytest.raises(InputError) as e:
        newmark_direct(K, M, None, opts_cond)  # omega_max unknown
    assert "omega_max" in str(e.value)
    with pytest.raises(InputError) as e:
        check_stability(opts_cond, omega_max=100.0)
    assert e.value.key == "analysis.dt" and f"{dtc:.6g}" in str(e.value)
    ok = NewmarkOptions(dt=0.02, duration=0.3, beta=0.1, gamma=0.6)
    res = newmark_direct(K, M, None, ok, output_matrix=sp.identity(1), u0=[1.0], omega_max=100.0)
    assert np.all(np.abs(res.outputs["u"]) <= 1.0 + 1e-9)
    with pytest.raises(InputError):
        newmark_direct(K, M, None, NewmarkOptions(dt=0.01, duration=1.0, gamma=0.4))


def test_massless_dof_raises_model_error():
    K, _, M, _ = chain(4)
    M = M.tolil()
    M[2, :] = 0.0
    M[:, 2] = 0.0
    with pytest.raises(ModelError, match=r"mass matrix singular at free DOFs \[2\]"):
        newmark_direct(K, M.tocsr(), None, NewmarkOptions(dt=1e-3, duration=0.01), force=np.ones(4))
    # singular but without an empty row (two DOFs sharing one rigidly linked mass)
    M2 = sp.csr_matrix(np.kron(np.eye(2), np.ones((2, 2))))
    with pytest.raises(ModelError, match="mass matrix singular"):
        newmark_direct(K, M2, None, NewmarkOptions(dt=1e-3, duration=0.01), force=np.ones(4))


# ------------------------------------------------------------- loads, outputs


def test_force_forms_agree_and_outputs_subsampled():
    K, _, M, _ = chain(8, consistent=True)
    C, _, _ = rayleigh_damping(K, M, freqs_hz=(2.0, 30.0), ratio=0.03)
    S = np.linspace(1.0, 2.0, 8)

    def g(t):
        return np.array([math.sin(9.0 * t) + 0.5])

    opts = NewmarkOptions(dt=2e-3, duration=0.6, output_every=3, field_every=50)
    B = sp.csr_matrix(np.eye(8)[[0, 7]])
    calls = []
    r1 = newmark_direct(K, M, C, opts, force=(sp.csr_matrix(S[:, None]), g), output_matrix=B,
                        progress=lambda i, n: calls.append((i, n)))
    r2 = newmark_direct(K, M, C, opts, force=lambda t: S * g(t)[0], output_matrix=B)
    r3 = newmark_direct(K, M, C, opts, force=S * 0.5, output_matrix=B)
    r4 = newmark_direct(K, M, C, opts, force=(S, lambda t: 0.5), output_matrix=B)
    np.testing.assert_allclose(r1.outputs["u"], r2.outputs["u"], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(r3.outputs["u"], r4.outputs["u"])
    assert r1.outputs["u"].shape == (101, 2) and r1.time[1] == pytest.approx(6e-3)
    assert len(r1.fields) == 7 and r1.fields[0][1].shape == (8,)
    assert calls[-1] == (300, 300) and 90 <= len(calls) <= 101
    assert r1.steps_per_second > 0 and r1.info["nsteps"] == 300
    # constant load on the damped chain settles to the static solution K u = f
    r5 = newmark_direct(K, M, C * 20.0, NewmarkOptions(dt=5e-3, duration=20.0, output_every=4000),
                        force=S, output_matrix=sp.identity(8))
    u_static = np.linalg.solve(K.toarray(), S)
    np.testing.assert_allclose(r5.outputs["u"][-1], u_static, rtol=1e-6)


def test_rayleigh_damping_from_two_frequencies():
    # zeta(w) = alpha/(2 w) + beta w/2 hits the ratio at both frequencies (Chopra eq. 11.4.9)
    K, M = sdof()
    _, alpha, beta = rayleigh_damping(K, M, freqs_hz=(1.5, 12.0), ratio=0.02)
    for f in (1.5, 12.0):
        w = 2 * math.pi * f
        assert alpha / (2 * w) + beta * w / 2 == pytest.approx(0.02, rel=1e-12)
    C, a2, b2 = rayleigh_damping(K, M, alpha=0.3)
    assert (a2, b2) == (0.3, 0.0) and C[0, 0] == pytest.approx(0.3)
    with pytest.raises(InputError):
        rayleigh_damping(K, M)


def _dense_newmark(K, M, C, f, dt, nsteps, beta, gamma):
    """Textbook Newmark-beta in total displacements (Bathe, Finite Element Procedures, 1996,
    Table 9.3), dense: an independent reference for the sparse integrator. Not
    ``conftest.reference_newmark``: that one is the incremental form (Chopra), the integrator's own,
    and a long run is where the two forms' rounding would part."""
    a0, a1 = 1.0 / (beta * dt * dt), gamma / (beta * dt)
    a2, a3 = 1.0 / (beta * dt), 1.0 / (2.0 * beta) - 1.0
    a4, a5 = gamma / beta - 1.0, dt / 2.0 * (gamma / beta - 2.0)
    K_eff = K + a0 * M + a1 * C
    n = K.shape[0]
    u, v = np.zeros(n), np.zeros(n)
    acc = np.linalg.solve(M, f(0.0) - C @ v - K @ u)
    U = [u.copy()]
    for i in range(1, nsteps + 1):
        r = f(i * dt) + M @ (a0 * u + a2 * v + a3 * acc) + C @ (a1 * u + a4 * v + a5 * acc)
        u_new = np.linalg.solve(K_eff, r)
        acc_new = a0 * (u_new - u) - a2 * v - a3 * acc
        v = v + dt * ((1.0 - gamma) * acc + gamma * acc_new)
        u, acc = u_new, acc_new
        U.append(u.copy())
    return np.array(U)


@pytest.mark.parametrize("damping", ["none", "one damper", "rayleigh"])
def test_long_run_matches_a_dense_textbook_integrator(damping):
    # 40 free DOFs, 700 steps, undamped, with one discrete damper, or Rayleigh-damped: the sparse
    # integrator's increment form gives the textbook total form's histories to rounding (both
    # solve the same equations directly, each step's solve backward-stable)
    K, _, M, _ = chain(40, consistent=True)
    n = K.shape[0]
    if damping == "none":
        C = None
    elif damping == "one damper":
        C = sp.csr_matrix(([150.0, -150.0, -150.0, 150.0], ([10, 10, 11, 11], [10, 11, 10, 11])), shape=(n, n))
    else:
        C, _, _ = rayleigh_damping(K, M, freqs_hz=(3.0, 40.0), ratio=0.02)
    S = np.sin(np.linspace(0.0, 3.0, n)) + 0.2

    def force(t):
        return S * (math.sin(23.0 * t) + 0.3 * math.cos(61.0 * t))

    dt, nsteps = 1.5e-3, 700
    opts = NewmarkOptions(dt=dt, duration=nsteps * dt)
    res = newmark_direct(K, M, C, opts, force=force, output_matrix=sp.identity(n))
    Cd = np.zeros((n, n)) if C is None else C.toarray()
    ref = _dense_newmark(K.toarray(), M.toarray(), Cd, force, dt, nsteps, 0.3025, 0.6)
    assert res.outputs["u"].shape == ref.shape
    np.testing.assert_allclose(res.outputs["u"], ref, rtol=0, atol=1e-9 * np.abs(ref).max())
