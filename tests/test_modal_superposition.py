"""Tests of Newmark modal superposition against the direct integration."""

import math

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from hullvib.errors import InputError, ModelError
from hullvib.analyses.newmark import NewmarkOptions, newmark_direct, rayleigh_damping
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
    Ob = 2.0 * math.pi / T

    def prescribed(t):
        t = np.asarray(t, dtype=float)
        on = t <= T
        z = np.where(on, 0.5 * h * (1.0 - np.cos(Ob * t)), 0.0)
        zd = np.where(on, 0.5 * h * Ob * np.sin(Ob * t), 0.0)
        zdd = np.where(on, 0.5 * h * Ob * Ob * np.cos(Ob * t), 0.0)
        return z[:, None], zd[:, None], zdd[:, None]

    return prescribed


def test_all_modes_reproduce_direct_with_base_excitation():
    K, K_fp, M, M_fp = base_chain()
    C, alpha, beta = rayleigh_damping(K, M, freqs_hz=(5.0, 60.0), ratio=0.04)
    C_fp, _, _ = rayleigh_damping(K_fp, M_fp, alpha, beta)
    omega2, phi = sla.eigh(K.toarray(), M.toarray())
    zeta = rayleigh_modal_damping(omega2, alpha, beta)
    opts = NewmarkOptions(dt=1e-3, duration=0.6, output_every=2, field_every=100)
    B = sp.csr_matrix(np.eye(30)[[0, 14, 29]])
    Bp = sp.csr_matrix(np.ones((3, 1)) * [[0.0], [0.0], [1.0]])  # third probe adds the base
    kw = dict(prescribed=haversine(0.1, 0.05), K_fp=K_fp, C_fp=C_fp, M_fp=M_fp,
              output_matrix=B, output_matrix_p=Bp)
    rd = newmark_direct(K, M, C, opts, **kw)
    rm = modal_superposition(omega2, phi * 3.7, opts, M=M, modal_damping=zeta, **kw)  # any mode scaling
    np.testing.assert_array_equal(rd.time, rm.time)
    for key in ("u", "v", "a"):
        scale = np.max(np.abs(rd.outputs[key]))
        assert scale > 0
        assert np.max(np.abs(rd.outputs[key] - rm.outputs[key])) < 1e-8 * scale, key
    assert len(rm.fields) == len(rd.fields) == 7
    np.testing.assert_allclose(rm.fields[-1][1], rd.fields[-1][1], rtol=0, atol=1e-8 * np.abs(rd.fields[-1][1]).max())


def test_truncated_modes_on_smooth_load_within_one_percent():
    # fixed-free chain, uniform load with a slow haversine pulse: the modal static
    # contributions (phi_i^T f)/w_i^2 decay ~ 1/(2i-1)^3, so 5 of 30 modes suffice
    K, _, M, _ = base_chain()
    omega2, phi = sla.eigh(K.toarray(), M.toarray())
    T1 = 2 * math.pi / math.sqrt(omega2[0])
    S = np.ones(30)

    def pulse(t):
        return np.array([0.5 * (1.0 - math.cos(2 * math.pi * t / (3 * T1))) if t <= 3 * T1 else 0.0])

    opts = NewmarkOptions(dt=T1 / 100, duration=6 * T1)
    B = sp.csr_matrix(np.eye(30)[[29]])
    C, alpha, beta = rayleigh_damping(K, M, freqs_hz=(0.5 / T1, 8.0 / T1), ratio=0.02)
    rd = newmark_direct(K, M, C, opts, force=(S[:, None], pulse), output_matrix=B)
    rm = modal_superposition(omega2[:5], phi[:, :5], opts, M=M, force=(S[:, None], pulse),
                             modal_damping=rayleigh_modal_damping(omega2[:5], alpha, beta), output_matrix=B)
    ud, um = rd.outputs["u"][:, 0], rm.outputs["u"][:, 0]
    rms_err = np.sqrt(np.mean((ud - um) ** 2)) / np.sqrt(np.mean(ud**2))
    assert rms_err < 0.01
    # a single mode is visibly worse
    r1 = modal_superposition(omega2[:1], phi[:, :1], opts, M=M, force=(S[:, None], pulse),
                             modal_damping=rayleigh_modal_damping(omega2[:1], alpha, beta), output_matrix=B)
    assert np.sqrt(np.mean((ud - r1.outputs["u"][:, 0]) ** 2)) > rms_err * np.sqrt(np.mean(ud**2))


def test_force_forms_and_initial_conditions():
    K, _, M, _ = base_chain(n_free=10)
    omega2, phi = sla.eigh(K.toarray(), M.toarray())
    opts = NewmarkOptions(dt=2e-4, duration=0.05, field_every=25)
    S = np.linspace(0.0, 1.0, 10)
    u0 = phi[:, 2] * 1e-3
    r_const = modal_superposition(omega2, phi, opts, M=M, force=S, u0=u0, output_matrix=sp.identity(10))
    r_call = modal_superposition(omega2, phi, opts, M=M, force=lambda t: S.copy(), u0=u0,
                                 output_matrix=sp.identity(10))
    r_dir = newmark_direct(K, M, None, opts, force=S, u0=u0, output_matrix=sp.identity(10))
    np.testing.assert_allclose(r_call.outputs["u"], r_const.outputs["u"], rtol=0, atol=1e-15)
    np.testing.assert_allclose(r_const.outputs["u"], r_dir.outputs["u"], rtol=0,
                               atol=1e-9 * np.abs(r_dir.outputs["u"]).max())
    np.testing.assert_allclose(r_const.outputs["u"][0], u0, atol=1e-15)
    assert len(r_const.fields) == 11
    calls = []
    modal_superposition(omega2, phi, opts, M=M, force=S, progress=lambda i, n: calls.append(i))
    assert calls[-1] == 250 and len(calls) >= 50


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
    # conditionally stable parameters: omega_max is known from the modes, dt too large
    wmax = math.sqrt(omega2.max())
    with pytest.raises(InputError) as e:
        modal_superposition(omega2, phi, NewmarkOptions(dt=3.0 / wmax, duration=1.0, beta=0.1, gamma=0.6), M=M)
    assert e.value.key == "analysis.dt"
