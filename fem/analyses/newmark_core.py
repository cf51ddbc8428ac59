"""The Newmark-beta core shared by every transient path.

One implementation of what the linear direct, modal, dense-Newton and sparse-Newton paths
have in common:

* the options and the result (:class:`NewmarkOptions`, :class:`TransientResult`);
* the integration constants (:func:`newmark_coefficients`) and the update formulas, written
  once as compiled functions callable from compiled kernels and from Python alike:
  :func:`newmark_predictor` (the history terms of the effective load) and
  :func:`newmark_corrector` (accelerations, velocities, displacements from the increment);
* the external loads and prescribed support motion (:class:`TransientProblem`), in the free
  DOFs or projected on a basis (modes, a reduced hull);
* output sampling: :func:`record_sample` (compiled) stores the probes of the steps that are
  multiples of ``output_every`` and the fields every ``field_every`` steps into the arrays
  of an :class:`OutputRecorder`, which gives the probe histories and fields;
* the stepping loop :func:`integrate`, which hands blocks of steps to a :class:`StepSolver`.

A path differs from the others only by its :class:`StepSolver`: how one step's equations are
solved (factorise once, diagonal modal equations, dense Newton, sparse Newton).

Equation over the free DOFs ``f`` with prescribed DOFs ``p`` (relative partitioning with
coupling terms)::

    M a + C v + K u (+ nonlinear forces) = f(t) - M_fp a_p(t) - C_fp v_p(t) - K_fp u_p(t)

Newmark relations (Newmark 1959; Bathe, *Finite Element Procedures*, 1996, sec. 9.2.4,
Table 9.3) in increment form, ``Du = u_{n+1} - u_n``::

    a_{n+1} = c0 Du - c2 v_n - c3 a_n,   v_{n+1} = v_n + c6 a_n + c7 a_{n+1}

so the equation at ``t_{n+1}`` reads
``(K + c1 C + c0 M) Du = R_{n+1} - K u_n + M (c2 v_n + c3 a_n) + C (c4 v_n + c5 a_n)`` for a
linear system.

Load specification (``force``)
------------------------------
* ``None``: no applied load;
* an ``(nf,)`` array: constant load;
* a tuple ``(S, g)``: ``S`` an ``(nf, k)`` sparse or dense spatial distribution and ``g``
  a callable ``g(t: float) -> (k,)`` of time amplitudes; ``f(t) = S @ g(t)`` (cheap, and
  projected once on a basis: ``phi^T S``);
* a callable ``f(t: float) -> (nf,)``: general but evaluated in full every step.

Prescribed motion (``prescribed``)
----------------------------------
``prescribed(t)`` is called ONCE with the 1-D array of all step times ``t (nt,)`` and must
return ``(u_p, v_p, a_p)``, each ``(nt, np)``, the exact displacement, velocity and
acceleration of the prescribed DOFs (the caller supplies the derivatives).
"""

from __future__ import annotations

import abc
import math
import time as _time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import scipy.sparse as sp
from hullvib.compiled import njit

from hullvib.errors import InputError, ModelError

__all__ = [
    "NewmarkOptions",
    "TransientResult",
    "newmark_coefficients",
    "newmark_predictor",
    "newmark_corrector",
    "record_sample",
    "ForceHistory",
    "prescribed_history",
    "TransientProblem",
    "SampleBlock",
    "OutputRecorder",
    "NewmarkState",
    "StepSolver",
    "integrate",
    "transient_result",
    "as_sparse",
    "check_mass_rows",
    "solve_mass",
    "BLOCK_STEPS",
    "BLOCK_VALUES",
]

BLOCK_STEPS = 4096  # most steps per block handed to a step solver
BLOCK_VALUES = 1 << 17  # most values (steps x unknowns) of one block of loads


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


# ------------------------------------------------------------------ the recurrence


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


@njit(cache=True)
def newmark_predictor(v, a, coef, hist_m, hist_c):
    """History terms of the effective load: ``hist_m = c2 v + c3 a``, ``hist_c = c4 v + c5 a``.

    ``M hist_m + C hist_c`` is what the step's residual gains from the state at ``t_n``
    (Bathe 1996, Table 9.3); ``-hist_m`` is also the predicted acceleration at ``Du = 0``.
    """
    c2, c3, c4, c5 = coef[2], coef[3], coef[4], coef[5]
    for i in range(v.shape[0]):
        hist_m[i] = c2 * v[i] + c3 * a[i]
        hist_c[i] = c4 * v[i] + c5 * a[i]


@njit(cache=True)
def newmark_corrector(u, v, a, du, coef, u_new, v_new, a_new):
    """Newmark update from the increment ``du = u_{n+1} - u_n`` (Bathe 1996, Table 9.3).

    ``a_{n+1} = c0 du - c2 v_n - c3 a_n``, ``v_{n+1} = v_n + c6 a_n + c7 a_{n+1}``,
    ``u_{n+1} = u_n + du``. The outputs may be the inputs (update in place).
    """
    c0, c2, c3, c6, c7 = coef[0], coef[2], coef[3], coef[6], coef[7]
    for i in range(u.shape[0]):
        ai = c0 * du[i] - c2 * v[i] - c3 * a[i]
        v_new[i] = v[i] + c6 * a[i] + c7 * ai
        a_new[i] = ai
        u_new[i] = u[i] + du[i]


@njit(cache=True)
def record_sample(step, u, v, a, every, field_every, ptr, ind, val, Yu, Yv, Ya, UF):
    """Sample the state of ``step``: every ``every`` steps the probes ``Y[step // every] = P x``
    of ``x = u, v, a`` with ``P`` in CSR form ``(ptr, ind, val)``; every ``field_every`` steps
    (0 = never) the displacement ``UF[step // field_every] = u``."""
    if step % every == 0:
        k = step // every
        for r in range(ptr.shape[0] - 1):
            su = 0.0
            sv = 0.0
            sa = 0.0
            for p in range(ptr[r], ptr[r + 1]):
                j = ind[p]
                w = val[p]
                su += w * u[j]
                sv += w * v[j]
                sa += w * a[j]
            Yu[k, r] = su
            Yv[k, r] = sv
            Ya[k, r] = sa
    if field_every > 0 and step % field_every == 0:
        UF[step // field_every] = u


# ------------------------------------------------------------------ checks, helpers


def as_sparse(A, shape, name):
    """``A`` as float CSR of the given shape (None stays None); InputError naming ``name``."""
    if A is None:
        return None
    A = sp.csr_matrix(A, dtype=float)
    if shape is not None and A.shape != shape:
        raise InputError(f"{name} has shape {A.shape}, expected {shape}")
    return A


def check_mass_rows(M) -> None:
    """ModelError naming the free DOFs with an all-zero mass row."""
    rowsum = np.asarray(abs(M).sum(axis=1)).ravel()
    massless = np.flatnonzero(rowsum == 0.0)
    if massless.size:
        shown = ", ".join(str(i) for i in massless[:20]) + (" ..." if massless.size > 20 else "")
        raise ModelError(
            f"mass matrix singular at free DOFs [{shown}] ({massless.size} massless DOFs): remove or "
            "condense the massless DOFs before the transient analysis"
        )


def solve_mass(M, rhs: np.ndarray, solver: str) -> np.ndarray:
    """``M^{-1} rhs`` (the consistent initial acceleration); zero for a zero ``rhs``.

    Diagonal M by division, else one factorisation (ModelError if singular).
    """
    if not np.any(rhs):
        return np.zeros(rhs.shape[0])
    d = M.diagonal()
    if M.count_nonzero() == np.count_nonzero(d):
        return rhs / d
    from hullvib.linalg import factorize  # noqa: PLC0415

    try:
        x = factorize(M, solver=solver).solve(rhs)
    except (RuntimeError, ModelError) as exc:  # SuperLU "exactly singular" / hullvib.linalg zero pivot
        raise ModelError(f"mass matrix singular at free DOFs ({exc}): remove massless DOFs first") from exc
    if not np.all(np.isfinite(x)):
        raise ModelError("mass matrix singular at free DOFs (non-finite initial acceleration)")
    return x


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


# ------------------------------------------------------------- loads and supports


class ForceHistory:
    """Normalised load ``f(t)``: none, constant vector, ``S @ g(t)``, or a callable."""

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
        """``g(t) (k,)`` of a separable load (shape checked)."""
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


def prescribed_history(prescribed, times: np.ndarray, npres: int):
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


class TransientProblem:
    """The data every path shares: step times, loads, support motion, probes, initial state.

    Built from the arguments of :func:`hullvib.analyses.newmark.newmark_direct`; all shapes
    are checked here. ``extra_prescribed`` are further operators on the prescribed DOFs
    (e.g. spring deflections ``D_p``) that size ``np`` when no coupling block does.

    Attributes
    ----------
    nf, npres, nsteps : int
    times : (nsteps + 1,) step times
    loads : ForceHistory
    hist : (u_p, v_p, a_p) each (nsteps + 1, np), or None
    K_fp, C_fp, M_fp : (nf, np) CSR or None
    B, Bp, nrec : probe operators on the free and prescribed DOFs, number of probes
    u0, v0 : (nf,) initial displacement and velocity
    """

    def __init__(self, options: NewmarkOptions, nf: int, *, force=None, prescribed=None, K_fp=None, C_fp=None,
                 M_fp=None, output_matrix=None, output_matrix_p=None, u0=None, v0=None, extra_prescribed=()):
        npres = 0
        for A in (K_fp, C_fp, M_fp, output_matrix_p, *extra_prescribed):
            if A is not None:
                npres = A.shape[1]
                break
        self.options = options
        self.nf, self.npres = nf, npres
        self.K_fp = as_sparse(K_fp, (nf, npres), "K_fp")
        self.C_fp = as_sparse(C_fp, (nf, npres), "C_fp")
        self.M_fp = as_sparse(M_fp, (nf, npres), "M_fp")
        self.nsteps = options.nsteps
        self.times = float(options.dt) * np.arange(self.nsteps + 1)
        self.loads = ForceHistory(force, nf)
        self.hist = prescribed_history(prescribed, self.times, npres)
        # coupling force K_fp u_p + C_fp v_p + M_fp a_p as one mat-vec with a stacked block
        blocks = [(B, j) for j, B in enumerate((self.K_fp, self.C_fp, self.M_fp)) if B is not None and B.nnz]
        if self.hist is not None and blocks:
            self._W = sp.hstack([B for B, _ in blocks], format="csr")
            self._W_rows = [j for _, j in blocks]
        else:
            self._W, self._W_rows = None, []
        self.B, self.Bp, self.nrec = _output_operators(output_matrix, output_matrix_p, nf, npres)
        self.u0 = np.zeros(nf) if u0 is None else np.array(u0, dtype=float).ravel()
        self.v0 = np.zeros(nf) if v0 is None else np.array(v0, dtype=float).ravel()
        if self.u0.shape != (nf,) or self.v0.shape != (nf,):
            raise InputError(f"u0/v0 must have shape ({nf},)", key="initial_conditions")
        self._basis = None

    def project_on(self, basis: np.ndarray) -> None:
        """Give :meth:`external_rows` in the coordinates ``q`` of ``u = basis q`` (``basis^T R``).

        The spatial parts (``S``, a constant load, the coupling blocks) are projected once.
        """
        basis = np.asarray(basis, dtype=float)
        self._basis = basis
        L = self.loads
        self._pS = None
        if L.kind == "separable":
            self._pS = np.asarray((L.S.T @ basis).T) if sp.issparse(L.S) else basis.T @ L.S
        self._pconst = basis.T @ L.const if L.kind == "constant" else None
        self._pW = np.asarray((self._W.T @ basis).T) if self._W is not None else None

    @property
    def width(self) -> int:
        """Columns of :meth:`external_rows` (nf, or the size of the projection basis)."""
        return self.nf if self._basis is None else self._basis.shape[1]

    def external_rows(self, s0: int, s1: int) -> np.ndarray:
        """``f(t) - K_fp u_p - C_fp v_p - M_fp a_p`` at steps ``s0 .. s1 - 1``: (s1 - s0, width)."""
        L, basis = self.loads, self._basis
        out = np.zeros((s1 - s0, self.width))
        if L.kind == "constant":
            out += L.const if basis is None else self._pconst
        elif L.kind == "separable":
            G = np.array([L.amplitudes(t) for t in self.times[s0:s1]]).reshape(s1 - s0, -1)
            out += np.asarray(L.S @ G.T).T if basis is None else G @ self._pS.T
        elif L.kind == "callable":
            for i in range(s0, s1):
                f = L.at(self.times[i])
                out[i - s0] = f if basis is None else basis.T @ f
        if self._W is not None:
            P = np.hstack([self.hist[j][s0:s1] for j in self._W_rows])
            out -= np.asarray(self._W @ P.T).T if basis is None else P @ self._pW.T
        return out

    def prescribed_rows(self, D, which: int, s0: int, s1: int, n: int) -> np.ndarray:
        """``D @ x_p`` at steps ``s0 .. s1 - 1`` with ``x_p`` the prescribed u (0), v (1) or a (2)."""
        if D is None or self.hist is None:
            return np.zeros((s1 - s0, n))
        return np.asarray((D @ self.hist[which][s0:s1].T).T)


# ------------------------------------------------------------------ output sampling


class SampleBlock:
    """The sampling a step solver passes on: it calls
    ``record_sample(step, u, v, a, *samples.args)`` after each step (``args`` are the
    recorder's ``(every, field_every, ptr, ind, val, Yu, Yv, Ya, UF)``)."""

    def __init__(self, args: tuple):
        self.args = args


class OutputRecorder:
    """Probe histories and fields of a run, sampled by :func:`record_sample`.

    Parameters
    ----------
    problem : TransientProblem
    n : int
        Unknowns of the step solver's state.
    B_state : (nrec, n) sparse/dense or None
        Probes from the solver's state coordinates (``B`` itself, or ``B @ basis``); None:
        no free-DOF contribution.
    to_field : callable (n,) -> (nf,) or None
        Free-DOF field of a state (None: the state is the field).
    keep_states : bool
        Also sample the states themselves (``states()``: (nout, n) each of u, v, a).

    ``samples`` (:class:`SampleBlock`) holds the tail of :func:`record_sample`'s arguments
    that a step solver passes on: ``(every, field_every, ptr, ind, val, Yu, Yv, Ya, UF)``.
    """

    def __init__(self, problem: TransientProblem, n: int, B_state=None, to_field=None, keep_states: bool = False):
        opt = problem.options
        self.problem = problem
        self.n = n
        self.every, self.field_every = int(opt.output_every), int(opt.field_every)
        self.nout = problem.nsteps // self.every + 1
        self.nrec = problem.nrec
        P = sp.csr_matrix((self.nrec, n)) if B_state is None else sp.csr_matrix(B_state, dtype=float)
        if keep_states:
            P = sp.vstack([P, sp.identity(n, format="csr")], format="csr")
        P.sort_indices()
        self.to_field = to_field
        self._Y = [np.zeros((self.nout, P.shape[0])) for _ in range(3)]
        nfield = problem.nsteps // self.field_every + 1 if self.field_every else 0
        self._UF = np.empty((nfield, n))
        self.samples = SampleBlock((self.every, self.field_every, P.indptr.astype(np.int64),
                                    P.indices.astype(np.int64), P.data.astype(float), *self._Y, self._UF))

    def record_initial(self, u, v, a) -> None:
        record_sample(0, u, v, a, *self.samples.args)

    def states(self) -> dict[str, np.ndarray]:
        """Sampled states ``{"u", "v", "a"}`` (nout, n) (``keep_states`` runs)."""
        return {q: Y[:, self.nrec:] for q, Y in zip("uva", self._Y)}

    def fields(self) -> list:
        """``[(t, (nf,) displacement field)]`` every ``field_every`` steps."""
        times = self.problem.times
        return [(times[k * self.field_every], self._UF[k].copy() if self.to_field is None else
                 self.to_field(self._UF[k])) for k in range(self._UF.shape[0])]

    def outputs(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Sample times and ``{"u", "v", "a"}`` probe histories with the prescribed DOFs' part."""
        p = self.problem
        steps = np.arange(self.nout) * self.every
        Y = {q: np.ascontiguousarray(Yq[:, :self.nrec]) for q, Yq in zip("uva", self._Y)}
        if p.Bp is not None and p.hist is not None:
            for j, q in enumerate("uva"):
                Y[q] = Y[q] + (p.Bp @ p.hist[j][steps].T).T
        return p.times[steps], Y


# ---------------------------------------------------------------- the step loop


@dataclass
class NewmarkState:
    """State at the current step in a solver's coordinates (updated in place) and ``coef``."""

    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    coef: np.ndarray


class StepSolver(abc.ABC):
    """How one path solves its steps; the core (:func:`integrate`) owns loads, state and sampling.

    A solver integrates ``n`` unknowns; :func:`integrate` gives it the effective loads of a
    block of steps in those coordinates (``TransientProblem.external_rows``, projected when
    the problem has a basis) and the recorder's :class:`SampleBlock`.
    """

    n: int

    @abc.abstractmethod
    def advance(self, s0: int, loads: np.ndarray, state: NewmarkState, samples: SampleBlock) -> None:
        """Advance ``state`` from step ``s0`` over ``loads.shape[0]`` steps.

        ``loads[j]`` is the effective external load at step ``s0 + 1 + j``. Each step updates
        ``state`` with :func:`newmark_corrector` and then calls
        :func:`record_sample` ``(step, u, v, a, *samples.args)``. Raises ModelError on a failed step.
        """

    def block_limit(self) -> int:
        """Most steps per block this solver wants (default: no limit beyond memory)."""
        return BLOCK_STEPS

    def info(self) -> dict[str, Any]:
        """Diagnostics merged into :attr:`TransientResult.info`."""
        return {}


def _progress_every(nsteps: int) -> int:
    return max(1, nsteps // 100)


def integrate(problem: TransientProblem, solver: StepSolver, state: NewmarkState, recorder: OutputRecorder,
              progress: Callable[[int, int], None] | None = None) -> float:
    """Run all steps: blocks of loads to ``solver.advance``, samples to ``recorder``.

    Blocks hold at most :data:`BLOCK_STEPS` steps and :data:`BLOCK_VALUES` values; with
    ``progress`` they end at every 1 % of the steps, where ``progress(step, nsteps)`` is
    called. Returns the wall time of the loop (s).
    """
    nsteps = problem.nsteps
    width = max(problem.width, solver.n, 1)
    size = max(1, min(solver.block_limit(), BLOCK_VALUES // width))
    pevery = _progress_every(nsteps)
    t0 = _time.perf_counter()
    step = 0
    while step < nsteps:
        s1 = min(nsteps, step + size)
        if progress is not None:
            s1 = min(s1, (step // pevery + 1) * pevery)
        solver.advance(step, problem.external_rows(step + 1, s1 + 1), state, recorder.samples)
        step = s1
        if progress is not None:
            progress(step, nsteps)
    return _time.perf_counter() - t0


def transient_result(recorder: OutputRecorder, loop_seconds: float, info: dict) -> TransientResult:
    """Assemble the result of a run from its recorder."""
    times, Y = recorder.outputs()
    nsteps = recorder.problem.nsteps
    return TransientResult(time=times, outputs=Y, fields=recorder.fields(),
                           steps_per_second=nsteps / loop_seconds if loop_seconds > 0 else math.inf, info=info)
