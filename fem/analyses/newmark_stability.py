"""Stability and accuracy of the Newmark-beta recurrence on one degree of freedom.

Hughes, *The Finite Element Method* (1987), ch. 9.1: amplification matrix, spectral radius,
algorithmic damping ratio, period elongation and the critical step of the conditionally
stable members (``2 beta < gamma``) of the family.
"""

from __future__ import annotations

import math

import numpy as np

from hullvib.errors import InputError

from .newmark_core import NewmarkOptions

__all__ = [
    "newmark_amplification",
    "spectral_radius",
    "algorithmic_damping",
    "critical_time_step",
    "check_stability",
]


def newmark_amplification(Omega: float, xi: float = 0.0, beta: float = 0.3025, gamma: float = 0.6) -> np.ndarray:
    """Amplification matrix of Newmark's method on ``u'' + 2 xi w u' + w^2 u = 0``.

    ``x_{n+1} = A x_n`` with ``x = [u, dt v, dt^2 a]`` and ``Omega = w dt``. Substituting the
    Newmark updates into the equation at ``t_{n+1}`` gives
    ``D (dt^2 a_{n+1}) = -Omega^2 u_n - (2 xi Omega + Omega^2) dt v_n
    - (2 xi Omega (1 - gamma) + Omega^2 (1/2 - beta)) dt^2 a_n``, with
    ``D = 1 + 2 xi Omega gamma + beta Omega^2`` (Hughes 1987, sec. 9.1.2).

    Returns
    -------
    (3, 3) ndarray
    """
    O = float(Omega)
    D = 1.0 + 2.0 * xi * O * gamma + beta * O * O
    row_a = np.array([-O * O, -(2.0 * xi * O + O * O), -(2.0 * xi * O * (1.0 - gamma) + O * O * (0.5 - beta))]) / D
    row_u = np.array([1.0, 1.0, 0.5 - beta]) + beta * row_a
    row_v = np.array([0.0, 1.0, 1.0 - gamma]) + gamma * row_a
    return np.vstack([row_u, row_v, row_a])


def spectral_radius(Omega, beta: float = 0.3025, gamma: float = 0.6, xi: float = 0.0):
    """Spectral radius ``max |lambda(A)|`` of :func:`newmark_amplification` (scalar or array Omega)."""
    f = np.vectorize(lambda O: float(np.max(np.abs(np.linalg.eigvals(newmark_amplification(O, xi, beta, gamma))))))
    out = f(np.asarray(Omega, dtype=float))
    return float(out) if np.ndim(out) == 0 else out


def _principal_eig(O: float, beta: float, gamma: float) -> complex:
    lam = np.linalg.eigvals(newmark_amplification(O, 0.0, beta, gamma))
    k = int(np.argmax(lam.imag))
    return complex(lam[k])


def algorithmic_damping(Omega, beta: float = 0.3025, gamma: float = 0.6):
    """Algorithmic damping ratio and period elongation of the undamped Newmark recurrence.

    From the principal complex eigenvalue ``lambda = rho exp(i Omega_bar)`` of ``A``
    (Hughes 1987, sec. 9.1.3): ``xi_bar = -ln(rho) / Omega_bar`` and
    ``T_bar / T - 1 = Omega / Omega_bar - 1``. Where the principal roots are real
    (bifurcated, ``Omega`` beyond the oscillatory range) both are ``nan``.

    Returns
    -------
    xi_bar, period_elongation : float or ndarray (shape of Omega)
    """

    def one(O: float):
        if O == 0.0:
            return 0.0, 0.0
        lam = _principal_eig(O, beta, gamma)
        if lam.imag <= 1e-14 * max(abs(lam), 1e-300):
            return math.nan, math.nan
        Ob = math.atan2(lam.imag, lam.real)
        return -math.log(abs(lam)) / Ob, O / Ob - 1.0

    Om = np.asarray(Omega, dtype=float)
    xi_b, pe = np.vectorize(one)(Om)
    if np.ndim(xi_b) == 0:
        return float(xi_b), float(pe)
    return xi_b, pe


def critical_time_step(omega_max: float, beta: float, gamma: float, xi: float = 0.0) -> float:
    """Critical time step of the Newmark family (s).

    ``inf`` when unconditionally stable (``2 beta >= gamma >= 1/2``); otherwise
    ``Omega_crit / omega_max`` with (Hughes 1987, sec. 9.1, stability of the Newmark family)
    ``Omega_crit = [xi (gamma - 1/2) + sqrt(gamma/2 - beta + xi^2 (gamma - 1/2)^2)] / (gamma/2 - beta)``.

    Parameters
    ----------
    omega_max : float
        Highest natural circular frequency of the model (rad/s).
    """
    if gamma < 0.5:
        raise InputError(f"Newmark gamma = {gamma!r} < 1/2 is unstable for every dt", key="analysis.gamma")
    if 2.0 * beta >= gamma or omega_max <= 0.0:
        return math.inf
    g = gamma - 0.5
    h = 0.5 * gamma - beta
    Om_crit = (xi * g + math.sqrt(h + xi * xi * g * g)) / h
    return Om_crit / float(omega_max)


def check_stability(options: NewmarkOptions, omega_max: float | None = None) -> None:
    """Validate ``options`` and the step size against the critical step.

    Raises
    ------
    InputError
        Any range error of :meth:`NewmarkOptions.validate`; conditionally stable
        parameters (``2 beta < gamma``) without ``omega_max``; ``dt`` above the critical
        step (the message names it).
    """
    options.validate()
    if options.unconditionally_stable:
        return
    if omega_max is None:
        raise InputError(
            f"Newmark beta = {options.beta!r}, gamma = {options.gamma!r} (2 beta < gamma) is only "
            "conditionally stable: the highest natural frequency omega_max is needed to check dt; "
            "use 2 beta >= gamma (e.g. beta = 0.3025, gamma = 0.6)",
            key="analysis.beta",
        )
    dt_crit = critical_time_step(omega_max, options.beta, options.gamma)
    if options.dt > dt_crit:
        raise InputError(
            f"dt = {options.dt:.6g} s exceeds the critical time step {dt_crit:.6g} s of Newmark "
            f"beta = {options.beta!r}, gamma = {options.gamma!r} for omega_max = {omega_max:.6g} rad/s",
            key="analysis.dt",
        )
