"""Energy balance of the nonlinear Newmark paths on a half car driven by the moving ground.

Model (vertical plane): body (heave z, pitch theta) on two stations; at each station a road
wheel on a linear suspension spring and damper (in K, C), a blow-off damper and bump/rebound
stops (nonlinear; the rebound stop is not reached on this course), and a compression-only tyre
contact to a massless ground point that follows
a course of six haversine bumps; the front wheel also has a linear spring to its ground point
(K_fp coupling) and the rear one a linear tyre damper (C_fp coupling). Gravity, started from the
static equilibrium. Free DOFs f = (z, theta, z_w1, z_w2), prescribed p = (z_g1, z_g2).

Discrete energy identity of the trapezoidal rule (beta = 1/4, gamma = 1/2; T. J. R. Hughes,
*The Finite Element Method*, 1987, sec. 9.3.3; S. Krenk, *Non-linear Modeling and Analysis of
Solids and Structures*, 2009, ch. 8). With [x] = x_{n+1} - x_n and {x} = (x_n + x_{n+1}) / 2 the
integrator gives [u_f] = dt {v_f} and [v_f] = dt {a_f}, so for the equation of motion
M a + C v + K u + D^T F + Dd^T F_d = f held at every step (and the massless ground, M_fp = 0)::

    [1/2 v_f^T M v_f] = [u_f]^T M {a_f}                        (exact)
    [1/2 u^T K u]     = [u]^T K {u}                            (exact, u = (u_f, u_p), K symmetric)

and summing [u]^T ({M a + C v + K u + D^T F + Dd^T F_d - f}) = [u_p]^T {R_p} over the steps::

    W_ground = T + V_K + W_springs + W_C + W_dampers - W_gravity

with the trapezoidal work sums W_x = sum {force_x} [deflection_x] (the trapezoidal rule of the
work integral int force d(deflection)) and R_p the reaction at the prescribed DOFs. The ground
work is this trapezoidal sum of the reaction over the prescribed displacement increments (for a
support velocity that the trapezoidal rule integrates exactly it equals the trapezoidal rule of
the power R_p v_p). For linear springs and for a contact that stays closed W_springs is the
change of the laws' potentials exactly; through a lift-off or landing step the trapezoidal sum
misses the kink of the potential k max(delta - gap, 0)^2 / 2 by k p q / 2 (p, q the parts of the
step's deflection increment either side of the kink): O(dt^2) per event, so the balance against
the laws' own potentials has a residual that falls at second order with dt.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from hullvib.analyses.newmark_core import NewmarkOptions
from hullvib.analyses.nonlinear_newmark import newmark_nonlinear
from hullvib.analyses.nonlinear_system import NonlinearSystem
from hullvib.elements.nonlinear_spring import ContactLaw, DamperLaw, NonlinearElements, StopsLaw

G = 9.81
MB, JB, MW = 1800.0, 2400.0, 70.0           # body mass (kg), pitch inertia (kg m^2), wheel mass (kg)
XS = np.array([1.2, -1.3])                  # station positions from the CG (m)
KS, CS = 1.2e5, 1.5e3                       # linear suspension spring (N/m) and damper (N s/m)
KT = 6e5                                    # tyre contact rate (N/m)
K_LAT, C_TYRE = 2e4, 4e2                    # front linear tyre spring (N/m), rear tyre damper (N s/m)
STOPS = StopsLaw(k=2e6, jounce=0.12, rebound=0.0)   # on the suspension deflection z_w - z_station
BLOW_OFF = DamperLaw("blow_off", [2.0e3, 4.0e3, 0.2, 0.5e3, 1.5e3])
CONTACT = ContactLaw(k=KT)
SPEED, BUMP_L, BUMP_X0 = 8.0, 0.6, 0.5      # m/s, bump length (m), distance of the front wheel (m)
BUMP_RELATIVE = np.array([1.0, 0.78, 1.11, 0.89, 1.06, 0.83])   # bump heights / the course's height scale
BUMP_PITCH = 2.7                            # m between bump starts
DURATION = 2.6                              # s: the rear wheel is past the last bump and the body settling

NF, NP = 4, 2


def linear_matrices():
    """Full (f + p) K, C and the free mass matrix; rows/columns (z, theta, z_w1, z_w2, z_g1, z_g2)."""
    n = NF + NP
    K = np.zeros((n, n))
    C = np.zeros((n, n))

    def couple(A, i, ci, j, cj, k):
        """Spring/damper k on the relative coordinate ci x_i - cj x_j (vectors ci, cj on rows i, j)."""
        d = np.zeros(n)
        d[i] += ci
        d[j] -= cj
        A += k * np.outer(d, d)

    for s, x in enumerate(XS):
        station = np.zeros(n)
        station[0], station[1] = 1.0, -x          # z_station = z - x theta (pitch nose down positive)
        rel = station.copy()
        rel[2 + s] -= 1.0
        K += KS * np.outer(rel, rel)
        C += CS * np.outer(rel, rel)
    couple(K, 2, 1.0, 4, 1.0, K_LAT)              # front wheel - ground 1
    couple(C, 3, 1.0, 5, 1.0, C_TYRE)             # rear wheel - ground 2
    M = np.diag([MB, JB, MW, MW])
    return K, C, M


def operators():
    """Deflection operators over (f, p): tyres delta = z_g - z_w (compression > 0), stops and
    dampers on z_w - z_station (jounce > 0)."""
    D = np.zeros((4, NF + NP))
    for s, x in enumerate(XS):
        D[s, 2 + s], D[s, 4 + s] = -1.0, 1.0
        D[2 + s, 2 + s], D[2 + s, 0], D[2 + s, 1] = 1.0, -1.0, x
    Dd = D[2:].copy()
    return D, Dd


def ground(t, height):
    """Haversine bumps (height * BUMP_RELATIVE, BUMP_L) under each station: u_p, v_p, a_p (nt, 2),
    exact derivatives."""
    t = np.atleast_1d(t)
    s0 = SPEED * t[:, None] - BUMP_X0 - (XS.max() - XS)[None, :]
    w = 2 * np.pi / BUMP_L
    u, v, a = (np.zeros_like(s0) for _ in range(3))
    for i, rel in enumerate(BUMP_RELATIVE):
        s = s0 - i * BUMP_PITCH
        h = 0.5 * height * rel * (s > 0) * (s < BUMP_L)
        u += h * (1 - np.cos(w * s))
        v += h * w * SPEED * np.sin(w * s)
        a += h * (w * SPEED) ** 2 * np.cos(w * s)
    return u, v, a


def gravity():
    return -G * np.array([MB, 0.0, MW, MW])


def static_state(K, D):
    """Static equilibrium with both tyres in contact and the stops free (checked): a linear solve."""
    D_t = D[:2, :NF]
    A = K[:NF, :NF] + KT * D_t.T @ D_t
    u = np.linalg.solve(A, gravity())
    assert np.all(D_t @ u > 0.0) and np.all(np.abs(D[2:, :NF] @ u) < 0.12)
    return u


def run(height, dt, newton_space, duration=DURATION):
    K, C, M = linear_matrices()
    D, Dd = operators()
    els = NonlinearElements([CONTACT, CONTACT, STOPS, STOPS], [BLOW_OFF, BLOW_OFF],
                            ["tyre 1", "tyre 2", "stops 1", "stops 2"], ["damper 1", "damper 2"])
    system = NonlinearSystem(els, sp.csr_matrix(D[:, :NF]), sp.csr_matrix(D[:, NF:]), sp.csr_matrix(Dd[:, :NF]),
                             sp.csr_matrix(Dd[:, NF:]))
    opt = NewmarkOptions(dt=dt, duration=duration, beta=0.25, gamma=0.5)
    u0 = static_state(K, D)
    res = newmark_nonlinear(K[:NF, :NF], M, C[:NF, :NF], opt, system, force=gravity(),
                            prescribed=lambda t: ground(t, height), K_fp=K[:NF, NF:], C_fp=C[:NF, NF:],
                            output_matrix=sp.identity(NF), u0=u0, tol_disp=1e-13, tol_force=1e-13,
                            newton_space=newton_space)
    return res, (K, C, M, D, Dd)


def energy_terms(res, mats, height):
    """The terms of the discrete balance at every step, from the recorded states (module docstring)."""
    K, C, M, D, Dd = mats
    t = res.time
    uf, vf, af = (res.outputs[q] for q in "uva")
    up, vp, _ = ground(t, height)
    u = np.hstack([uf, up])
    v = np.hstack([vf, vp])
    delta = u @ D.T
    vel = v @ Dd.T
    F = np.column_stack([CONTACT.evaluate(delta[:, 0])[0], CONTACT.evaluate(delta[:, 1])[0],
                         STOPS.evaluate(delta[:, 2])[0], STOPS.evaluate(delta[:, 3])[0]])
    Fd = np.column_stack([BLOW_OFF.evaluate(vel[:, j])[0] for j in range(2)])
    # reaction at the (massless) prescribed DOFs: the p rows of the internal force
    R = u @ K[NF:].T + v @ C[NF:].T + F @ D[:, NF:] + Fd @ Dd[:, NF:]

    def trapezoidal_work(force, disp):
        incr = 0.5 * (force[1:] + force[:-1]) * np.diff(disp, axis=0)
        return np.concatenate([[0.0], np.cumsum(incr.sum(axis=1))])

    pot = np.column_stack([CONTACT.potential(delta[:, 0]), CONTACT.potential(delta[:, 1]),
                           STOPS.potential(delta[:, 2]), STOPS.potential(delta[:, 3])]).sum(axis=1)
    kinetic = 0.5 * np.einsum("ni,ij,nj->n", vf, M, vf)
    strain = 0.5 * np.einsum("ni,ij,nj->n", u, K, u)
    return dict(
        ground=trapezoidal_work(R, up),
        kinetic=kinetic - kinetic[0],
        strain=strain - strain[0],
        potential=pot - pot[0],
        spring_work=trapezoidal_work(F, delta),
        linear_damping=trapezoidal_work(v @ C.T, u),
        dampers=trapezoidal_work(Fd, u @ Dd.T),
        gravity=(uf - uf[0]) @ gravity(),
        penetration=delta[:, :2], travel=delta[:, 2:], accel=af,
    )


def balance(e, with_potential: bool):
    stored = e["kinetic"] + e["strain"] + (e["potential"] if with_potential else e["spring_work"])
    return e["ground"] - (stored + e["linear_damping"] + e["dampers"] - e["gravity"])


def energy_scale(e):
    """The size of the energy exchanged: the largest |term| over the run."""
    return max(np.abs(e[k]).max() for k in ("ground", "kinetic", "strain", "linear_damping", "dampers", "gravity"))


@pytest.mark.parametrize("newton_space", ["condensed", "full"])
def test_contact_always_closed_balances_to_round_off(newton_space):
    height = 0.004
    res, mats = run(height, 1e-3, newton_space)
    e = energy_terms(res, mats, height)
    # the regime is linear in the springs: tyres always compressed, stops never reached
    assert e["penetration"].min() > 0.0
    assert np.all(e["travel"] < STOPS.jounce) and np.all(e["travel"] > -STOPS.rebound)
    assert e["dampers"][-1] > 0.0 and e["linear_damping"][-1] > 0.0 and np.abs(e["ground"]).max() > 0.0
    # exact identity of the trapezoidal rule: only the Newton tolerance and round-off remain
    r = balance(e, with_potential=True)
    assert np.abs(r).max() <= 1e-9 * energy_scale(e), np.abs(r).max() / energy_scale(e)


@pytest.mark.parametrize("newton_space", ["condensed", "full"])
def test_liftoff_balance_residual_is_second_order(newton_space):
    """Through lift-offs, landings and stop contacts the balance against the laws' potentials
    misses k p q / 2 at each kink step (module docstring). Its sign (landing or lift-off) and
    size (the kink's place in the step) change from one dt to the next, so the measured error is
    the total variation of the residual over the run, sum |r_{n+1} - r_n|: the energy error made,
    whatever its sign. Summed over the course's events it falls as dt^2."""
    height = 0.09
    error = []
    for dt in (1e-3, 5e-4, 2.5e-4):
        res, mats = run(height, dt, newton_space)
        e = energy_terms(res, mats, height)
        assert e["penetration"].min() < 0.0, "a wheel must leave the ground"
        assert e["travel"].max() > STOPS.jounce, "the bump stops must be hit"
        # the trapezoidal work of the laws balances exactly whatever the regime
        exact = balance(e, with_potential=False)
        assert np.abs(exact).max() <= 1e-9 * energy_scale(e), np.abs(exact).max() / energy_scale(e)
        r = balance(e, with_potential=True) / energy_scale(e)
        error.append(np.abs(np.diff(r)).sum())
    orders = np.log2(np.array(error[:-1]) / np.array(error[1:]))
    assert np.all(orders >= 1.8), (error, orders)
    assert error[0] < 1e-2  # and small: the kink steps only
