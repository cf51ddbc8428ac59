"""Implicit Newmark-beta integration of linear structural dynamics on arrays.

The unknowns are the total (absolute) displacements of the free DOFs ``f``; the
prescribed DOFs ``p`` (moving supports) enter through the coupling blocks of the
partitioned matrices ("relative partitioning with coupling terms", no big mass or
penalty)::

    M a + C v + K u = f(t) - M_fp a_p(t) - C_fp v_p(t) - K_fp u_p(t)

with ``K = K_ff`` etc. over the free DOFs and ``K_fp`` the free-prescribed blocks.

The Newmark family (Newmark 1959; Bathe, *Finite Element Procedures*, 1996, sec. 9.2.4,
Table 9.3) advances::

    u_{n+1} = u_n + dt v_n + dt^2 [(1/2 - beta) a_n + beta a_{n+1}]
    v_{n+1} = v_n + dt [(1 - gamma) a_n + gamma a_{n+1}]

by factorising ``K_eff = K + gamma/(beta dt) C + 1/(beta dt^2) M`` once and doing one
back-substitution and three sparse mat-vecs (K, M, C) per step. The step is solved for the
increment ``du = u_{n+1} - u_n`` from the residual of the equation at ``t_{n+1}``
(algebraically the same as the total form of Bathe's Table 9.3), so the accelerations do not
lose digits to ``(u_{n+1} - u_n) / (beta dt^2)`` when the displacements are large. The defaults
``beta = 0.3025, gamma = 0.6`` (``gamma = 1/2 + alpha, beta = (1 + alpha)^2 / 4`` with
``alpha = 0.1``) are unconditionally stable with numerical damping of the high modes
(spectral radius 0.8182 at ``omega dt -> inf``), as used by the hull transient analysis
this project reproduces. ``gamma = 1/2, beta = 1/4`` (trapezoidal rule) is second-order
accurate and conserves energy; any ``gamma != 1/2`` is first order.

Stability and accuracy of the SDOF recurrence follow Hughes, *The Finite Element Method*
(1987), ch. 9.1: amplification matrix, spectral radius, algorithmic damping ratio, period
elongation and the critical step of the conditionally stable members (``2 beta < gamma``).

Load specification (``force``)
------------------------------
* ``None``: no applied load;
* an ``(nf,)`` array: constant load;
* a tuple ``(S, g)``: ``S`` an ``(nf, k)`` sparse or dense spatial distribution and ``g``
  a callable ``g(t: float) -> (k,)`` of time amplitudes; ``f(t) = S @ g(t)``. This is the
  cheap form (and the fast one in modal superposition, where ``phi^T S`` is precomputed);
* a callable ``f(t: float) -> (nf,)``: general but evaluated in full every step.

Prescribed motion (``prescribed``)
----------------------------------
``prescribed(t)`` is called ONCE with the 1-D array of all step times ``t (nt,)`` and must
return ``(u_p, v_p, a_p)``, each ``(nt, np)``, the exact displacement, velocity and
acceleration of the prescribed DOFs (the caller supplies the derivatives).
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from hullvib.errors import InputError, ModelError

__all__ = [
    "NewmarkOptions",
    "TransientResult",
    "newmark_amplification",
    "algorithmic_damping",
    "spectral_radius",
    "critical_time_step",
    "check_stability",
    "rayleigh_damping",
    "newmark_direct",
    "newmark_coefficients",
]


# --------------------------------------------------------------------------- options


@dataclass(frozen=True)
class NewmarkOptions:
    """Newmark-beta time integration parameters.

    Attributes
    ----------
    dt : float
        Time step (s), > 0.
    duration : float
        Simulated time (s), >= dt. The number of steps is ``floor(duration / dt)``.
    beta, gamma : float
        Newmark parameters; ``gamma >= 1/2``, ``beta > 0``. Unconditionally stable when
        ``2 beta >= gamma``; otherwise stable only below the critical step
        (:func:`critical_time_step`), which needs the highest natural frequency.
    output_every : int
        Record the probe outputs every ``output_every`` steps (step 0 included).
    field_every : int
        Store the full free-DOF displacement field every ``field_every`` steps
        (0 = never), which bounds memory on large models.
    """

    dt: float
    duration: float
    beta: float = 0.3025
    gamma: float = 0.6
    output_every: int = 1
    field_every: int = 0

    @property
    def nsteps(self) -> int:
        """Number of time steps, ``floor(duration / dt)`` (tolerant to round-off)."""
        return int(math.floor(self.duration / self.dt + 1e-9))

    @property
    def unconditionally_stable(self) -> bool:
        """True when ``2 beta >= gamma >= 1/2``."""
        return self.gamma >= 0.5 and 2.0 * self.beta >= self.gamma

    def validate(self) -> None:
        """Check the ranges; raise :class:`InputError` with the offending ``analysis.*`` key.

        Conditional stability (``2 beta < gamma``) is not an error here; it needs the
        highest frequency and is checked by :func:`check_stability`.
        """
        if not (math.isfinite(self.dt) and self.dt > 0.0):
            raise InputError(f"time step dt must be > 0, got {self.dt!r}", key="analysis.dt")
        if not (math.isfinite(self.duration) and self.duration >= self.dt):
            raise InputError(
                f"duration ({self.duration!r} s) must be at least one time step dt ({self.dt!r} s)",
                key="analysis.duration",
            )
        if not (self.gamma >= 0.5):
            raise InputError(
                f"Newmark gamma = {self.gamma!r} < 1/2 gives negative numerical damping "
                "(unstable); use gamma >= 0.5",
                key="analysis.gamma",
            )
        if not (self.beta > 0.0):
            raise InputError(
                f"Newmark beta = {self.beta!r}: the implicit integrator needs beta > 0 "
                "(beta = 0 is the explicit central-difference scheme)",
                key="analysis.beta",
            )
        if int(self.output_every) != self.output_every or self.output_every < 1:
            raise InputError(
                f"output_every must be an integer >= 1, got {self.output_every!r}",
                key="analysis.output_every",
            )
        if int(self.field_every) != self.field_every or self.field_every < 0:
            raise InputError(
                f"field_every must be an integer >= 0 (0 = never), got {self.field_every!r}",
                key="analysis.field_every",
            )


@dataclass
class TransientResult:
    """Result of a transient analysis.

    Attributes
    ----------
    time : (nout,) ndarray
        Output times (s), every ``output_every`` steps from t = 0.
    outputs : dict[str, (nout, nrec) ndarray]
        ``"u"``, ``"v"``, ``"a"``: absolute displacement, velocity, acceleration of the
        probes ``y = output_matrix @ x_f + output_matrix_p @ x_p``.
    fields : list of (t, (nf,) ndarray)
        Full free-DOF displacement fields every ``field_every`` steps (empty if 0).
    steps_per_second : float
        Time steps per wall-clock second of the stepping loop (factorisation excluded).
    info : dict
        Diagnostics: nsteps, dt, beta, gamma, timings, sizes, solver.
    """

    time: np.ndarray
    outputs: dict[str, np.ndarray]
    fields: list = field(default_factory=list)
    steps_per_second: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)


# ------------------------------------------------------------------ SDOF analysis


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


# ------------------------------------------------------------------------ damping


def rayleigh_damping(K, M, alpha: float | None = None, beta: float | None = None, *, freqs_hz=None, ratio=None):
    """Rayleigh damping ``C = alpha M + beta K``.

    Either explicit ``alpha``/``beta`` (a missing one is 0), or ``freqs_hz = (f1, f2)``
    with ``ratio`` (a scalar damping ratio at both, or ``(zeta1, zeta2)``), solving
    ``zeta_i = alpha / (2 w_i) + beta w_i / 2`` (Chopra, *Dynamics of Structures*, eq. 11.4.9).
    Being linear, it applies to coupling blocks as well: ``C_fp = alpha M_fp + beta K_fp``.

    Returns
    -------
    C : sparse CSR (shape of K), alpha : float (1/s), beta : float (s)
    """
    if freqs_hz is not None:
        if alpha is not None or beta is not None:
            raise InputError("give either alpha/beta or freqs_hz with ratio, not both", key="analysis.damping")
        if ratio is None:
            raise InputError("freqs_hz needs a damping ratio", key="analysis.damping.ratio")
        f1, f2 = (float(x) for x in freqs_hz)
        if not (f1 > 0 and f2 > 0 and f1 != f2):
            raise InputError(f"freqs_hz must be two distinct positive frequencies, got {freqs_hz!r}",
                             key="analysis.damping.freqs_hz")
        z = np.broadcast_to(np.asarray(ratio, dtype=float), (2,))
        w = 2.0 * np.pi * np.array([f1, f2])
        A = np.column_stack([0.5 / w, 0.5 * w])
        alpha, beta = (float(x) for x in np.linalg.solve(A, z))
    else:
        if alpha is None and beta is None:
            raise InputError("Rayleigh damping needs alpha/beta or freqs_hz and ratio", key="analysis.damping")
        alpha = float(alpha or 0.0)
        beta = float(beta or 0.0)
    C = (alpha * sp.csr_matrix(M) + beta * sp.csr_matrix(K)).tocsr()
    return C, alpha, beta


# ---------------------------------------------------------------------- internals


def _factorize(A, solver: str = "auto"):
    """Factorise a sparse matrix; returns an object with ``.solve(b)``.

    Uses :func:`hullvib.linalg.factorize` when available, else SciPy SuperLU.
    """
    try:
        from hullvib.linalg import factorize  # noqa: PLC0415
    except ImportError:
        factorize = None
    if factorize is not None:
        return factorize(A, solver=solver)
    if solver not in ("auto", "superlu"):
        raise InputError(f"solver {solver!r} unavailable (hullvib.linalg missing); use 'auto' or 'superlu'",
                         key="analysis.solver")
    return spla.splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", options=dict(SymmetricMode=True))


def _as_sparse(A, shape, name):
    if A is None:
        return None
    A = sp.csr_matrix(A, dtype=float)
    if shape is not None and A.shape != shape:
        raise InputError(f"{name} has shape {A.shape}, expected {shape}")
    return A


class _ForceHistory:
    """Normalised load ``f(t)``: constant vector, ``S @ g(t)``, or a callable."""

    def __init__(self, force, nf: int):
        self.nf = nf
        self.kind = "none"
        self.const = None
        self.S = None
        self.g = None
        self.fn = None
        if force is None:
            return
        if isinstance(force, tuple):
            if len(force) != 2 or not callable(force[1]):
                raise InputError("force tuple must be (spatial (nf, k), time_fn t -> (k,))", key="force")
            S = force[0]
            S = sp.csr_matrix(S, dtype=float) if sp.issparse(S) else np.asarray(S, dtype=float)
            if S.ndim == 1:
                S = S[:, None]
            if S.shape[0] != nf:
                raise InputError(f"force spatial part has {S.shape[0]} rows, expected {nf}", key="force")
            self.kind, self.S, self.g = "separable", S, force[1]
        elif callable(force):
            self.kind, self.fn = "callable", force
        else:
            f = np.asarray(force, dtype=float).ravel()
            if f.shape != (nf,):
                raise InputError(f"constant force has shape {f.shape}, expected ({nf},)", key="force")
            self.kind, self.const = "constant", f

    def amplitudes(self, t: float) -> np.ndarray:
        g = np.atleast_1d(np.asarray(self.g(t), dtype=float)).ravel()
        if g.shape != (self.S.shape[1],):
            raise InputError(f"force time_fn returned shape {g.shape}, expected ({self.S.shape[1]},)", key="force")
        return g

    def at(self, t: float) -> np.ndarray | None:
        """``f(t)`` as a new (nf,) array, or None when there is no load."""
        if self.kind == "none":
            return None
        if self.kind == "constant":
            return self.const.copy()
        if self.kind == "separable":
            return np.asarray(self.S @ self.amplitudes(t), dtype=float).ravel()
        f = np.asarray(self.fn(t), dtype=float).ravel()
        if f.shape != (self.nf,):
            raise InputError(f"force callable returned shape {f.shape}, expected ({self.nf},)", key="force")
        return f


def _prescribed_history(prescribed, times: np.ndarray, npres: int):
    """Evaluate ``prescribed(times)`` once -> three (nt, np) arrays, or None."""
    if prescribed is None:
        return None
    if npres == 0:
        raise InputError("prescribed motion given but no coupling matrix / output_matrix_p to size it",
                         key="prescribed")
    out = prescribed(times)
    if not (isinstance(out, (tuple, list)) and len(out) == 3):
        raise InputError("prescribed(t) must return (u_p, v_p, a_p)", key="prescribed")
    nt = times.shape[0]
    res = []
    for name, x in zip(("u_p", "v_p", "a_p"), out):
        x = np.asarray(x, dtype=float)
        if x.ndim == 1 and npres == 1 and x.shape[0] == nt:
            x = x[:, None]
        if x.shape != (nt, npres):
            raise InputError(f"prescribed {name} has shape {x.shape}, expected ({nt}, {npres})", key="prescribed")
        res.append(x)
    return tuple(res)


def _n_prescribed(*blocks) -> int:
    for B in blocks:
        if B is not None:
            return B.shape[1]
    return 0


def _check_mass_rows(M) -> None:
    rowsum = np.asarray(abs(M).sum(axis=1)).ravel()
    massless = np.flatnonzero(rowsum == 0.0)
    if massless.size:
        shown = ", ".join(str(i) for i in massless[:20]) + (" ..." if massless.size > 20 else "")
        raise ModelError(
            f"mass matrix singular at free DOFs [{shown}] ({massless.size} massless DOFs): remove or "
            "condense the massless DOFs before the transient analysis"
        )


def _solve_mass(M, rhs: np.ndarray, solver: str) -> np.ndarray:
    """``M^{-1} rhs``; diagonal M by division, else one factorisation (ModelError if singular)."""
    d = M.diagonal()
    if M.count_nonzero() == np.count_nonzero(d):
        return rhs / d
    try:
        lu = _factorize(M, solver)
        x = lu.solve(rhs)
    except (RuntimeError, ModelError) as exc:  # SuperLU "exactly singular" / hullvib.linalg zero pivot
        raise ModelError(f"mass matrix singular at free DOFs ({exc}): remove massless DOFs first") from exc
    if not np.all(np.isfinite(x)):
        raise ModelError("mass matrix singular at free DOFs (non-finite initial acceleration)")
    return x


def newmark_coefficients(dt: float, beta: float, gamma: float) -> tuple[float, ...]:
    """Bathe's integration constants ``a0..a7`` (Bathe 1996, Table 9.3)."""
    return (
        1.0 / (beta * dt * dt),
        gamma / (beta * dt),
        1.0 / (beta * dt),
        0.5 / beta - 1.0,
        gamma / beta - 1.0,
        0.5 * dt * (gamma / beta - 2.0),
        dt * (1.0 - gamma),
        gamma * dt,
    )


def _progress_every(nsteps: int) -> int:
    return max(1, nsteps // 100)


# ------------------------------------------------------------------------- solver


def newmark_direct(
    K,
    M,
    C,
    options: NewmarkOptions,
    *,
    force=None,
    prescribed: Callable | None = None,
    K_fp=None,
    C_fp=None,
    M_fp=None,
    output_matrix=None,
    output_matrix_p=None,
    u0=None,
    v0=None,
    solver: str = "auto",
    progress: Callable[[int, int], None] | None = None,
    omega_max: float | None = None,
) -> TransientResult:
    """Direct Newmark-beta integration of ``M a + C v + K u = f - M_fp a_p - C_fp v_p - K_fp u_p``.

    Parameters
    ----------
    K, M : (nf, nf) sparse
        Stiffness and mass over the free DOFs. M may be non-diagonal (rigid links) but must
        have mass on every free DOF: a zero row raises :class:`ModelError` naming the DOFs
        (remove or condense massless DOFs first).
    C : (nf, nf) sparse or None
        Viscous damping (None = undamped); see :func:`rayleigh_damping`.
    options : NewmarkOptions
    force : None, (nf,), (S (nf, k), g: t -> (k,)) or callable t -> (nf,)
        Applied load (see the module docstring).
    prescribed : callable or None
        ``prescribed(t (nt,)) -> (u_p, v_p, a_p)``, each (nt, np); called once.
    K_fp, C_fp, M_fp : (nf, np) sparse or None
        Free-prescribed coupling blocks.
    output_matrix : (nrec, nf) sparse/dense or None
        Probe selection on the free DOFs (None = no free-DOF contribution; pass
        ``scipy.sparse.identity(nf)`` for all).
    output_matrix_p : (nrec, np) or None
        Probe contribution of the prescribed DOFs.
    u0, v0 : (nf,) or None
        Initial total displacement and velocity (default 0). ``a0`` is the consistent
        ``M^{-1}(f0 - C v0 - K u0 - coupling0)``.
    solver : str
        Passed to :func:`hullvib.linalg.factorize`.
    progress : callable(step, nsteps) or None
        Called about every 1 % of the steps and at the end.
    omega_max : float or None
        Highest natural frequency (rad/s); needed only for conditionally stable
        parameters (``2 beta < gamma``).

    Returns
    -------
    TransientResult
    """
    check_stability(options, omega_max)
    K = _as_sparse(K, None, "K")
    nf = K.shape[0]
    M = _as_sparse(M, (nf, nf), "M")
    C = _as_sparse(C, (nf, nf), "C")
    if C is not None and C.nnz == 0:
        C = None
    npres = _n_prescribed(K_fp, C_fp, M_fp, output_matrix_p)
    K_fp = _as_sparse(K_fp, (nf, npres), "K_fp")
    C_fp = _as_sparse(C_fp, (nf, npres), "C_fp")
    M_fp = _as_sparse(M_fp, (nf, npres), "M_fp")
    _check_mass_rows(M)

    nsteps = options.nsteps
    dt, beta, gamma = float(options.dt), float(options.beta), float(options.gamma)
    times = dt * np.arange(nsteps + 1)
    loads = _ForceHistory(force, nf)
    hist = _prescribed_history(prescribed, times, npres)

    # coupling force K_fp u_p + C_fp v_p + M_fp a_p as one mat-vec with a stacked block
    blocks = [(B, j) for j, B in enumerate((K_fp, C_fp, M_fp)) if B is not None and B.nnz]
    if hist is not None and blocks:
        W = sp.hstack([B for B, _ in blocks], format="csr")
        Phist = np.hstack([hist[j] for _, j in blocks])
    else:
        W = Phist = None

    B, Bp, nrec = _output_operators(output_matrix, output_matrix_p, nf, npres)

    u = np.zeros(nf) if u0 is None else np.array(u0, dtype=float).ravel()
    v = np.zeros(nf) if v0 is None else np.array(v0, dtype=float).ravel()
    if u.shape != (nf,) or v.shape != (nf,):
        raise InputError(f"u0/v0 must have shape ({nf},)", key="initial_conditions")

    def external(step: int) -> np.ndarray:
        r = loads.at(times[step])
        if r is None:
            r = np.zeros(nf)
        if W is not None:
            r -= W @ Phist[step]
        return r

    rhs0 = external(0) - K @ u
    if C is not None:
        rhs0 -= C @ v
    a = _solve_mass(M, rhs0, solver) if np.any(rhs0) else np.zeros(nf)

    c0, c1, c2, c3, c4, c5, c6, c7 = newmark_coefficients(dt, beta, gamma)
    K_eff = K + c0 * M if C is None else K + c1 * C + c0 * M
    t_f = _time.perf_counter()
    try:
        lu = _factorize(K_eff.tocsr(), solver)
        solver_name = getattr(lu, "name", "superlu")
    except (RuntimeError, ModelError) as exc:
        raise ModelError(f"effective stiffness K + gamma/(beta dt) C + M/(beta dt^2) is singular ({exc})") from exc
    factor_seconds = _time.perf_counter() - t_f

    oe, fe = int(options.output_every), int(options.field_every)
    nout = nsteps // oe + 1
    Yu = np.empty((nout, nrec))
    Yv = np.empty((nout, nrec))
    Ya = np.empty((nout, nrec))
    fields: list = []

    def record(step: int) -> None:
        if step % oe == 0 and B is not None:
            k = step // oe
            Yu[k] = B @ u
            Yv[k] = B @ v
            Ya[k] = B @ a
        if fe and step % fe == 0:
            fields.append((times[step], u.copy()))

    record(0)
    pevery = _progress_every(nsteps)
    t_loop = _time.perf_counter()
    for step in range(1, nsteps + 1):
        # residual form: K_eff du = R_{n+1} - K u_n + M (c2 v + c3 a) + C (c4 v + c5 a);
        # solving for the increment keeps a = c0 du - ... free of the cancellation
        # c0 (u_{n+1} - u_n) of the total form (round-off / dt^2 on large displacements)
        rhs = external(step)
        rhs -= K @ u
        rhs += M @ (c2 * v + c3 * a)
        if C is not None:
            rhs += C @ (c4 * v + c5 * a)
        du = lu.solve(rhs)
        a_new = c0 * du - c2 * v - c3 * a
        v += c6 * a + c7 * a_new
        u = u + du
        a = a_new
        record(step)
        if progress is not None and (step % pevery == 0 or step == nsteps):
            progress(step, nsteps)
    loop_seconds = _time.perf_counter() - t_loop

    rec_steps = np.arange(nout) * oe
    if B is None:
        Yu[:] = 0.0
        Yv[:] = 0.0
        Ya[:] = 0.0
    if Bp is not None and hist is not None:
        Yu += (Bp @ hist[0][rec_steps].T).T
        Yv += (Bp @ hist[1][rec_steps].T).T
        Ya += (Bp @ hist[2][rec_steps].T).T

    info = dict(
        method="newmark_direct", nsteps=nsteps, dt=dt, beta=beta, gamma=gamma, nfree=nf, nprescribed=npres,
        nrec=nrec, factor_seconds=factor_seconds, loop_seconds=loop_seconds, solver=solver_name,
        force_kind=loads.kind, damped=C is not None,
    )
    return TransientResult(
        time=times[rec_steps], outputs={"u": Yu, "v": Yv, "a": Ya}, fields=fields,
        steps_per_second=nsteps / loop_seconds if loop_seconds > 0 else math.inf, info=info,
    )


def _output_operators(output_matrix, output_matrix_p, nf: int, npres: int):
    """Sparse probe operators (B (nrec, nf) or None, Bp (nrec, np) or None, nrec)."""
    B = None if output_matrix is None else sp.csr_matrix(output_matrix, dtype=float)
    Bp = None if output_matrix_p is None else sp.csr_matrix(output_matrix_p, dtype=float)
    if B is not None and B.shape[1] != nf:
        raise InputError(f"output_matrix has {B.shape[1]} columns, expected {nf}", key="output")
    if Bp is not None and Bp.shape[1] != npres:
        raise InputError(f"output_matrix_p has {Bp.shape[1]} columns, expected {npres}", key="output")
    if B is not None and Bp is not None and B.shape[0] != Bp.shape[0]:
        raise InputError("output_matrix and output_matrix_p must have the same number of rows", key="output")
    nrec = B.shape[0] if B is not None else (Bp.shape[0] if Bp is not None else 0)
    return B, Bp, nrec
