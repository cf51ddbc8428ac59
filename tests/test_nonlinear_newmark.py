"""Newton-Raphson Newmark and nonlinear static equilibrium."""

import numpy as np
import pytest
import scipy.sparse as sp

from hullvib.analyses.newmark import newmark_direct
from hullvib.analyses.newmark_core import NewmarkOptions
from hullvib.analyses.nonlinear_newmark import newmark_nonlinear
from hullvib.analyses.nonlinear_static import static_equilibrium
from hullvib.analyses.nonlinear_system import NonlinearSystem
from hullvib.elements.nonlinear_spring import NonlinearElements, make_damper_law, make_spring_law
from hullvib.errors import ModelError

# 3-mass chain on a base: ground(p) -k0, c0- m1 -k1- m2 -k2- m3
MASS = np.array([10.0, 5.0, 2.0])
K1, K2, K0, C0 = 4e4, 2e4, 1e5, 50.0
K_LIN = sp.csr_matrix(np.array([[K1, -K1, 0], [-K1, K1 + K2, -K2], [0, -K2, K2]]))
C_LIN = sp.csr_matrix(np.array([[30.0, -30, 0], [-30, 30, 0], [0, 0, 0]]))
M = sp.diags(MASS).tocsr()
F_EXT = np.array([0.0, 0.0, 100.0])


def base_motion(t):
    w = 2 * np.pi * 7
    return (0.01 * np.sin(w * t))[:, None], (0.01 * w * np.cos(w * t))[:, None], (-0.01 * w * w * np.sin(w * t))[:, None]


def chain_system(law, damper=None):
    dampers = [damper] if damper is not None else []
    els = NonlinearElements([law], dampers, ["base spring"], ["base damper"] if damper else [])
    one, minus = sp.csr_matrix([[1.0, 0, 0]]), sp.csr_matrix([[-1.0]])
    return NonlinearSystem(els, D_f=one, D_p=minus, Dd_f=one if damper else None, Dd_p=minus if damper else None)


@pytest.mark.parametrize("solver, newton_space", [("auto", "full"), ("superlu", "full"), ("superlu", "condensed"),
                                                  ("auto", "condensed")])
@pytest.mark.parametrize("newton", ["full", "modified"])
def test_linear_law_reproduces_newmark_direct(solver, newton_space, newton):
    opt = NewmarkOptions(dt=1e-3, duration=1.0, beta=0.3025, gamma=0.6)
    system = chain_system(make_spring_law({"type": "linear", "k": K0}), make_damper_law({"type": "linear", "c": C0}))
    e0 = sp.csr_matrix(([1.0], ([0], [0])), shape=(3, 3))
    ref = newmark_direct(K_LIN + K0 * e0, M, C_LIN + C0 * e0, opt, force=F_EXT, prescribed=base_motion,
                         K_fp=sp.csr_matrix([[-K0], [0], [0]]), C_fp=sp.csr_matrix([[-C0], [0], [0]]),
                         output_matrix=sp.identity(3))
    res = newmark_nonlinear(K_LIN, M, C_LIN, opt, system, force=F_EXT, prescribed=base_motion,
                            output_matrix=sp.identity(3), solver=solver, newton=newton, newton_space=newton_space)
    for q in "uva":
        err = np.abs(res.outputs[q] - ref.outputs[q]).max() / np.abs(ref.outputs[q]).max()
        assert err < 1e-9, (q, err)
    # linear: full Newton needs one correction + one that confirms; the condensed residual is
    # in the element deflections, exactly zero after the one correction
    assert res.info["iterations_max"] == (2 if newton_space == "full" else 1)


def hardening_system():
    # F = k x + k3 x^3, strongly progressive over the response
    return chain_system(make_spring_law({"type": "polynomial", "coefficients": [0.0, K0, 0.0, 5e9]}))


def test_newton_converges_quadratically():
    opt = NewmarkOptions(dt=0.01, duration=0.3, beta=0.25, gamma=0.5)
    res = newmark_nonlinear(K_LIN, M, C_LIN, opt, hardening_system(), force=np.array([3e3, 0, 0]),
                            output_matrix=sp.identity(3), newton="full", tol_force=1e-12, tol_disp=1e-14)
    r = np.array(res.info["residual_history"])
    assert len(r) >= 4, r
    rel = r / r[0]
    # quadratic convergence: rel_{k+1} <= C rel_k^2 once the iterates are near the solution
    # (Newton's theorem, e.g. Dennis & Schnabel 1983, thm 5.2.1); the floor is round-off
    pairs = [(a, b) for a, b in zip(rel[:-1], rel[1:]) if b > 1e-13 and a < 0.1]
    assert pairs, rel
    for a, b in pairs:
        assert b <= 50.0 * a * a, rel
    modified = newmark_nonlinear(K_LIN, M, C_LIN, opt, hardening_system(), force=np.array([3e3, 0, 0]),
                                 output_matrix=sp.identity(3), newton="modified", tol_force=1e-12, tol_disp=1e-14)
    np.testing.assert_allclose(modified.outputs["u"], res.outputs["u"], rtol=0, atol=1e-10)


def test_dense_kernel_and_sparse_loop_agree_on_nonlinear_problem():
    opt = NewmarkOptions(dt=2e-3, duration=0.5)
    kw = dict(force=F_EXT, prescribed=base_motion, output_matrix=sp.identity(3))
    a = newmark_nonlinear(K_LIN, M, C_LIN, opt, hardening_system(), solver="dense", **kw)
    b = newmark_nonlinear(K_LIN, M, C_LIN, opt, hardening_system(), solver="superlu", **kw)
    for q in "uva":
        np.testing.assert_allclose(a.outputs[q], b.outputs[q], rtol=0, atol=1e-9 * np.abs(b.outputs[q]).max())


@pytest.mark.parametrize("solver", ["dense", "superlu"])
def test_failure_names_step_and_spring(solver):
    opt = NewmarkOptions(dt=0.01, duration=0.3, beta=0.25, gamma=0.5)
    with pytest.raises(ModelError, match=r"step \d+ \(t = [0-9.]+ s\).*base spring"):
        newmark_nonlinear(K_LIN, M, C_LIN, opt, hardening_system(), force=np.array([3e3, 0, 0]),
                          output_matrix=sp.identity(3), max_iter=1, solver=solver)


def test_static_equilibrium_single_spring_closed_form():
    # mass on a spring to ground, deflection delta = -u (compression under a downward u)
    k, k3, W = 1e4, 1e8, 500.0
    system = NonlinearSystem(NonlinearElements([make_spring_law({"type": "polynomial", "coefficients": [0, k, 0, k3]})],
                                               [], ["s"], []), sp.csr_matrix([[-1.0]]))
    u = static_equilibrium(sp.csr_matrix((1, 1)), system, np.array([-W]))
    roots = np.roots([k3, 0.0, k, -W])  # k x + k3 x^3 = W
    x = float(roots[np.abs(roots.imag) < 1e-12].real.max())
    assert abs(-u[0] - x) < 1e-12 * x
    # hydro-gas: p0 A (V0 / (V0 - A x))^n = W  ->  x = V0/A (1 - (p0 A / W)^(1/n))
    p0, A, V0, n, W = 2e6, 0.005, 1e-3, 1.4, 2e4
    gas = NonlinearSystem(NonlinearElements([make_spring_law({"type": "hydrogas", "p0": p0, "area": A,
                                                              "volume": V0, "n": n})], [], ["g"], []),
                          sp.csr_matrix([[-1.0]]))
    u = static_equilibrium(sp.csr_matrix((1, 1)), gas, np.array([-W]))
    assert abs(-u[0] - V0 / A * (1 - (p0 * A / W) ** (1 / n))) < 1e-12


def test_static_equilibrium_zero_rate_start_and_failure():
    # a table starting with zero slope (singular tangent at u = 0) still converges
    law = make_spring_law({"type": "table", "deflection": [0.0, 0.03, 0.06, 0.1], "force": [0.0, 1e3, 2e4, 6e4]})
    system = NonlinearSystem(NonlinearElements([law], [], ["s"], []), sp.csr_matrix([[-1.0]]))
    u = static_equilibrium(sp.csr_matrix((1, 1)), system, np.array([-1.5e4]))
    assert abs(law.evaluate(-u)[0][0] - 1.5e4) < 1e-6
    # a softening spring that cannot carry the load: ModelError naming the spring
    weak = make_spring_law({"type": "table", "deflection": [0.0, 0.1], "force": [0.0, 0.0]})
    sysw = NonlinearSystem(NonlinearElements([weak], [], ["weak spring"], []), sp.csr_matrix([[-1.0]]))
    with pytest.raises(ModelError, match="weak spring|singular"):
        static_equilibrium(sp.csr_matrix((1, 1)), sysw, np.array([-1.0e3]))
