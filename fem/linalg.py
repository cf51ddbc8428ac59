"""Sparse symmetric factorisation behind one interface, with swappable backends.

Backends
--------
``cholespy``
    CHOLMOD's supernodal Cholesky ``P A P^T = L L^T`` through the cholespy wheel, for positive
    definite matrices only (``K``, ``K_eff`` of Newmark, ``K - sigma M`` with ``sigma`` below the
    spectrum). ``"auto"`` tries it first; a matrix that is not positive definite, or numerically
    singular, goes to the next backend. Its inertia is known without pivots: a Cholesky factor
    exists only when no eigenvalue is negative.
``superlu``
    :func:`scipy.sparse.linalg.splu` in SuperLU's symmetric mode (``SymmetricMode=True``,
    ``diag_pivot_thresh=0``, ordering ``MMD_AT_PLUS_A``), so that the factorisation is
    ``P^T A P = L U`` with a symmetric permutation and diagonal pivots; ``U = D L^T`` then holds
    the ``D`` of an ``L D L^T`` factorisation. Always available.
``cholmod``
    scikit-sparse CHOLMOD, simplicial ``L D L^T`` (no pivoting), used when ``sksparse.cholmod``
    imports.
``pardiso``
    Intel MKL PARDISO, real symmetric indefinite ``L D L^T`` (``mtype=-2``, Bunch-Kaufman 1x1 and
    2x2 pivots inside METIS nested-dissection supernodes), called directly on the MKL runtime
    that the pypardiso (or mkl) wheel installs. Its inertia comes from ``iparm(22), iparm(23)``
    (MKL PARDISO reference, "pardiso iparm Parameter"); the ordering and symbolic analysis are
    kept, so a new shift of the same sparsity pattern costs only the numerical factorisation
    (:meth:`Factorization.refactor`). ``"auto"`` picks it for indefinite matrices when installed.

Inertia
-------
By Sylvester's law of inertia, ``A = L D L^T`` (``L`` non-singular) has as many negative
eigenvalues as ``D`` has negative entries. The shifted matrix ``K - sigma M`` therefore counts
the eigenvalues of ``K phi = lambda M phi`` below ``sigma`` (Sturm sequence property; Bathe,
*Finite Element Procedures*, 2nd ed., sec. 8.2.5).
"""

from __future__ import annotations

import abc
import collections
import ctypes
import hashlib
import functools
import os
import time

import numpy as np
import scipy.sparse as sp
from hullvib import compiled
from hullvib.compiled import get_num_threads, njit

from hullvib import ordering_cache, progress
from hullvib.errors import ModelError

try:  # optional backend
    from sksparse import cholmod as _cholmod
except Exception:  # pragma: no cover - depends on the environment
    _cholmod = None

class _LazyModule:
    """Import an optional backend on first use (pypardiso's import alone costs ~0.6 s)."""

    def __init__(self, name: str):
        self._name, self._mod = name, None

    def __getattr__(self, attr):
        if self._mod is None:
            import importlib

            self._mod = importlib.import_module(self._name)
        return getattr(self._mod, attr)


import importlib.util as _ilu  # noqa: E402

_cholespy = _LazyModule("cholespy") if _ilu.find_spec("cholespy") is not None else None
#: SuperLU and LinearOperator (15 ms to import; a modal run on PARDISO needs neither)
spla = _LazyModule("scipy.sparse.linalg")


@functools.cache
def _mkl_runtime_path() -> str | None:
    """Path of MKL's single dynamic library ``libmkl_rt`` installed by the mkl wheel (a dependency of
    pypardiso), or None. ``HULLVIB_MKL_RT`` names another one. The wheel puts it in the
    environment's ``lib`` folder, looked at first; the wheel's file list (``importlib.metadata``, 15-20
    ms to import and read) only when it is not there."""
    import glob
    import os
    import sys

    path = os.environ.get("HULLVIB_MKL_RT")
    if path:
        return path if os.path.exists(path) else None
    hits = sorted(glob.glob(os.path.join(sys.prefix, "lib", "libmkl_rt.so*")), key=len)
    if hits:
        return hits[0]
    try:
        import importlib.metadata as md

        files = md.distribution("mkl").files or []
        for f in files:
            if f.name.startswith("libmkl_rt.so") or f.name in ("libmkl_rt.dylib", "mkl_rt.2.dll", "mkl_rt.dll"):
                path = os.path.normpath(str(f.locate()))
                if os.path.exists(path):
                    return path
    except Exception:  # pragma: no cover - depends on the environment
        pass
    return None

#: order in which ``solver="auto"`` picks a backend (fastest first); the Cholesky-only backends
#: (:data:`POSITIVE_DEFINITE_ONLY`) come first in this order and give way to the next one when the
#: matrix is not positive definite. PARDISO before SuperLU: measured here (docs/performance.md) its
#: METIS-ordered factorisation of the 14k-DOF hull's ``K - sigma M`` takes a third of SuperLU's CPU
#: time and it gives the inertia whatever pivots it takes
AUTO_ORDER = ("cholespy", "pardiso", "cholmod", "superlu")

#: backends that factorise positive definite matrices only
POSITIVE_DEFINITE_ONLY = ("cholespy",)

#: a Cholesky factor is refused (next backend) when the smallest eigenvalue of the Jacobi-scaled
#: matrix ``D^-1/2 A D^-1/2`` is estimated below this: the pivot-ratio singularity test of the
#: other backends cannot be made on a factor whose pivots are hidden
_CHOLESKY_MIN_SCALED_EIGENVALUE = 1e-10

#: matrices up to this size fall back to a dense eigenvalue count when the sparse
#: factorisation cannot give the inertia (off-diagonal pivoting happened)
DENSE_INERTIA_LIMIT = 3000

_SINGULAR_PIVOT_RATIO = 1e-10


def available_solvers() -> list[str]:
    """Names of the factorisation backends that import on this machine, in "auto" preference order."""
    names = ["superlu"]
    if _cholespy is not None:
        names.append("cholespy")
    if _cholmod is not None:
        names.append("cholmod")
    if _mkl_runtime_path() is not None:
        names.append("pardiso")
    return sorted(names, key=AUTO_ORDER.index)


def _pick_solver(solver: str, positive_definite: bool | None = False) -> str:
    """Backend that factorises a matrix of unknown definiteness (the first candidate)."""
    return _candidates(solver, positive_definite)[0]


def _candidates(solver: str, positive_definite: bool | None = None) -> list[str]:
    """Backends to try in turn.

    ``"auto"``: the installed positive-definite-only backends (skipped when ``positive_definite``
    is False), then the first installed general one of AUTO_ORDER. A named positive-definite-only
    backend is followed by SuperLU, for a matrix that turns out not to be positive definite.
    """
    avail = available_solvers()
    if solver == "auto":
        names = [] if positive_definite is False else [n for n in AUTO_ORDER if n in avail and n in POSITIVE_DEFINITE_ONLY]
        names.append(next(n for n in AUTO_ORDER if n in avail and n not in POSITIVE_DEFINITE_ONLY))
        return names
    if solver not in AUTO_ORDER:
        choices = ", ".join(repr(name) for name in ("auto",) + AUTO_ORDER)
        raise ValueError(f"unknown solver {solver!r}; choose one of {choices}")
    if solver not in avail:
        raise ValueError(f"solver {solver!r} is not installed; available: {', '.join(avail)}")
    return [solver, "superlu"] if solver in POSITIVE_DEFINITE_ONLY else [solver]


class Factorization(abc.ABC):
    """A factorised sparse matrix ``A`` (n x n).

    Attributes
    ----------
    name : str
        Backend name (``"cholespy"``, ``"superlu"``, ``"cholmod"``, ``"pardiso"``).
    n : int
        Matrix size.
    seconds : float
        Wall time of the factorisation.
    """

    name = "base"

    def __init__(self, n: int):
        self.n = int(n)
        self.seconds = 0.0

    @abc.abstractmethod
    def solve(self, b: np.ndarray) -> np.ndarray:
        """Solve ``A x = b`` for ``b`` of shape (n,) or (n, k); returns the same shape."""

    def solve_columns(self, B: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Solve ``A X = B`` for a block of right-hand sides B (n, k); X is returned column-major
        (each solution contiguous), as block algorithms (Lanczos, BLAS updates) use it. ``out``: a
        column-major (n, k) array to hold X (a backend that solves into it allocates nothing)."""
        return _into(np.asfortranarray(self.solve(B)), out)

    def negative_pivot_count(self) -> int | None:
        """Number of negative eigenvalues of ``A`` from the factors, or None if unknown."""
        return None

    def pivot_ratios(self) -> np.ndarray | None:
        """|pivot| / |A_ii| for each DOF (original numbering), or None if the backend hides it."""
        return None

    def operation_counts(self) -> tuple[float, float] | None:
        """Estimated (factorisation flops, solve flops per right-hand side), or None."""
        return None

    def refactor(self, A, positive_definite: bool | None = None) -> "Factorization":
        """Factorisation of another matrix ``A`` of the same size (a new shift) by this backend, or by
        the next one when a Cholesky-only backend meets an indefinite ``A``. Backends that keep their
        analysis (PARDISO) reuse it when the sparsity pattern is the same."""
        name = "auto" if self.name in POSITIVE_DEFINITE_ONLY else self.name
        return factorize(A, solver=name, check_singular=False, positive_definite=positive_definite)

    def as_operator(self) -> spla.LinearOperator:
        """``A^-1`` as a :class:`scipy.sparse.linalg.LinearOperator`."""
        return spla.LinearOperator((self.n, self.n), matvec=self.solve, matmat=self.solve, dtype=float)


class _SuperLUFactorization(Factorization):
    name = "superlu"

    def __init__(self, A: sp.csc_matrix, symmetric: bool):
        super().__init__(A.shape[0])
        self.symmetric = symmetric
        self._diag = A.diagonal()
        if symmetric:
            self._lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                                 options=dict(SymmetricMode=True))
        else:
            self._lu = spla.splu(A)

    def solve(self, b):
        return self._lu.solve(np.asarray(b, dtype=float))

    def _symmetric_pivots(self) -> np.ndarray | None:
        lu = self._lu
        # Pr A Pc = L U; the permutation is symmetric (diagonal pivots only) iff perm_r == perm_c
        if not self.symmetric or not np.array_equal(lu.perm_r, lu.perm_c):
            return None
        return lu.U.diagonal()

    def operation_counts(self):
        # right-looking elimination: column j costs ~ 2 nnz(L[:, j]) nnz(U[j, :]) flops
        lcol = np.diff(self._lu.L.tocsc().indptr).astype(float) - 1.0
        urow = np.diff(self._lu.U.tocsr().indptr).astype(float) - 1.0
        return float(2.0 * np.dot(lcol, urow)), float(2.0 * (self._lu.L.nnz + self._lu.U.nnz))

    def negative_pivot_count(self):
        d = self._symmetric_pivots()
        return None if d is None else int(np.count_nonzero(d < 0.0))

    def pivot_ratios(self):
        d = self._symmetric_pivots()
        if d is None:
            return None
        scale = np.abs(self._diag)
        scale[scale == 0.0] = max(np.abs(self._diag).max(), 1.0)
        # pivot of original DOF j sits at position perm_c[j]
        return np.abs(d[self._lu.perm_c]) / scale


class _CholmodFactorization(Factorization):  # pragma: no cover - optional backend
    name = "cholmod"

    def __init__(self, A: sp.csc_matrix):
        super().__init__(A.shape[0])
        self._diag = A.diagonal()
        # supernodal LL^T where A is positive definite (K_eff, K - sigma M with sigma < 0): fastest;
        # simplicial LDL^T otherwise (indefinite shifted matrices, Sturm counts)
        try:
            self._f = _cholmod.cholesky(A, mode="supernodal")
            self._d = np.square(np.asarray(self._f.L().diagonal()))
        except _cholmod.CholmodNotPositiveDefiniteError:
            self._f = _cholmod.cholesky(A, mode="simplicial")
            self._d = np.asarray(self._f.D())
        if np.any(self._d == 0.0) or not np.all(np.isfinite(self._d)):
            raise RuntimeError("Factor is exactly singular")

    def solve(self, b):
        b = np.asarray(b, dtype=float)
        x = self._f(b)
        return np.asarray(x).reshape(b.shape)

    def negative_pivot_count(self):
        return int(np.count_nonzero(self._d < 0.0))

    def pivot_ratios(self):
        scale = np.abs(self._diag)
        scale[scale == 0.0] = max(np.abs(self._diag).max(), 1.0)
        perm = np.asarray(self._f.P())  # row/col k of the factor is DOF perm[k]
        ratios = np.empty(self.n)
        ratios[perm] = np.abs(self._d) / scale[perm]
        return ratios


def _scaled_min_eigenvalue_bound(solve, diag: np.ndarray) -> float:
    """Upper bound on lambda_min(D^-1/2 A D^-1/2) from a Cholesky factor's ``solve`` (``A^-1``):
    the Rayleigh quotient after two inverse iterations."""
    s = np.sqrt(diag)
    u = np.random.default_rng(0).uniform(-1.0, 1.0, diag.size)
    # S^-1 u = D^1/2 A^-1 D^1/2 u
    u1 = s * solve(s * u)
    u2 = s * solve(s * (u1 / np.linalg.norm(u1)))
    u1 = u1 / np.linalg.norm(u1)
    if not np.all(np.isfinite(u2)):
        return 0.0
    # Rayleigh quotient of u2: u2^T S u2 / u2^T u2 = u2^T u1 / u2^T u2 (S u2 = u1)
    return float(np.dot(u2, u1) / np.dot(u2, u2))


class _NotPositiveDefinite(Exception):
    """A Cholesky-only backend met a non-positive pivot or a numerically singular matrix."""


class _CholespyFactorization(Factorization):
    """CHOLMOD supernodal ``L L^T`` (cholespy): positive definite matrices only.

    cholespy reads the lower triangle. It does not expose the factor, so singularity is judged
    from the smallest eigenvalue of the Jacobi-scaled matrix ``S = D^-1/2 A D^-1/2``: every pivot
    ratio ``d_j / A_jj`` of an ``L D L^T`` of ``A`` is a diagonal entry of a Schur complement of
    ``S`` and so at least ``lambda_min(S)`` (eigenvalue interlacing), and the Rayleigh quotient
    after two inverse iterations bounds ``lambda_min(S)`` from above. A bound below
    ``_CHOLESKY_MIN_SCALED_EIGENVALUE`` hands the matrix to a backend that can name the DOFs.
    """

    name = "cholespy"

    def __init__(self, A: sp.csc_matrix, check_singular: bool):
        super().__init__(A.shape[0])
        diag = A.diagonal()
        if not np.all(diag > 0.0):
            raise _NotPositiveDefinite("non-positive diagonal entry")
        lower = sp.tril(A, format="csc")
        lower.sort_indices()
        try:
            with _quiet_stderr():  # CHOLMOD prints a warning before raising on a negative pivot
                self._solver = _cholespy.CholeskySolverD(
                    self.n, lower.indptr.astype(np.int32), lower.indices.astype(np.int32),
                    np.ascontiguousarray(lower.data, dtype=float), _cholespy.MatrixType.CSC)
        except ValueError as exc:  # "Matrix is not positive definite!"
            raise _NotPositiveDefinite(str(exc)) from None
        if check_singular and _scaled_min_eigenvalue_bound(self.solve, diag) < _CHOLESKY_MIN_SCALED_EIGENVALUE:
            raise _NotPositiveDefinite("numerically singular")

    def solve(self, b):
        b = np.ascontiguousarray(b, dtype=float)
        x = np.empty_like(b)
        self._solver.solve(b, x)
        return x

    def negative_pivot_count(self):
        return 0  # a Cholesky factor exists only for a positive definite matrix


class _quiet_stderr:
    """Silence C-level writes to file descriptor 2 (CHOLMOD's warnings) for the enclosed block."""

    def __enter__(self):
        import os
        import sys

        try:
            sys.stderr.flush()
            self._saved = os.dup(2)
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 2)
            os.close(devnull)
        except OSError:
            self._saved = None
        return self

    def __exit__(self, *exc):
        import os

        if self._saved is not None:
            os.dup2(self._saved, 2)
            os.close(self._saved)
        return False


class _PivotPerturbed(Exception):
    """PARDISO perturbed some pivots: its factor is not exact."""


class _MKLPardiso:
    """Thin ctypes binding of MKL's ``pardiso`` for one real symmetric indefinite matrix (mtype -2).

    The upper triangle is passed in zero-based CSR (``iparm(35) = 1``), so no index copies are made
    per call. Phases (MKL reference): 11 ordering and symbolic analysis, 22 numerical factorisation,
    33 solve, -1 release.
    """

    _lib = None

    @classmethod
    def library(cls):
        if cls._lib is None:
            lib = ctypes.CDLL(_mkl_runtime_path())
            lib.pardiso.restype = None
            cls._lib = lib
        return cls._lib

    def __init__(self, upper: sp.csr_matrix, threads: int, mtype: int = -2, reproducible: bool = True):
        self._alive = False
        self.lib = self.library()
        self.n = upper.shape[0]
        #: 2: real symmetric positive definite (Cholesky ``L L^T``); -2: real symmetric indefinite
        self.mtype = int(mtype)
        self.reproducible = bool(reproducible)
        self.pt = np.zeros(64, dtype=np.int64)        # internal solver memory pointer
        self.iparm = np.zeros(64, dtype=np.int32)
        ip = self.iparm
        ip[0] = 1       # iparm(1): use the values below, not the defaults (else all others are ignored)
        ip[1] = 3       # iparm(2): METIS nested dissection, its parallel (OpenMP) version: the same
                        # ordering as the serial one (iparm(2) = 2) on the 146k-DOF hull, 1.0 s
                        # instead of 1.4-1.55 s of analysis
        ip[7] = 0       # iparm(8): iterative refinement only when pivots were perturbed
        ip[9] = 8       # iparm(10): pivot perturbation 1e-8 (then reported in iparm(14))
        ip[10] = 0      # iparm(11): no scaling
        ip[12] = 0      # iparm(13): no weighted matching (keeps the inertia of the matrix itself)
        ip[17] = -1     # iparm(18): report the non-zeros of the factor
        ip[20] = 1      # iparm(21): Bunch-Kaufman 1x1 and 2x2 pivoting
        # iparm(24): two-level factorisation, which runs on both cores (the classic one kept to one
        # here: 3.5 s against 1.8 s wall for the 146k-DOF hull's L D L^T). The Cholesky factor keeps
        # the classic one: its solves on two threads were the faster (docs/performance.md)
        ip[23] = 1 if self.mtype == -2 else 0
        ip[34] = 1      # iparm(35): zero-based indices
        self.threads = max(1, int(threads))
        # iparm(34): conditional numerical reproducibility for this many threads; without it two
        # factorisations of the same matrix in one process differ at rounding level, which a
        # run with lift-offs and landings amplifies to visible differences in its peaks. Off for
        # a factor made for many fast solves (``reproducible=False``): its solves then run on
        # both cores, 3 to 4 times faster, and differ between runs at rounding level
        ip[33] = self.threads if self.reproducible else 0
        self.indptr = np.ascontiguousarray(upper.indptr, dtype=np.int32)
        self.indices = np.ascontiguousarray(upper.indices, dtype=np.int32)
        self.data = np.ascontiguousarray(upper.data, dtype=float)
        kept = None
        if self.keeps_ordering:
            self._key = (self.n, hashlib.sha1(self.indptr.tobytes() + self.indices.tobytes()).hexdigest())
            kept = self._orderings.get(self._key)
            if kept is None:  # an earlier run on the same mesh (hullvib.ordering_cache)
                kept = ordering_cache.load(self._key[1], self.n)
                if kept is not None:
                    self._orderings[self._key] = kept
        self._perm = kept if kept is not None else np.zeros(self.n, dtype=np.int32)
        self._perm_is_kept = kept is not None
        self._alive = False

    #: fill-reducing orderings by sparsity pattern, reused by every analysis of that pattern
    #: in this process, and kept on disk for later runs (:mod:`hullvib.ordering_cache`; METIS inside
    #: PARDISO returned different orderings for the same pattern from one call to the next, and so
    #: factors that differ at rounding level)
    _orderings: "collections.OrderedDict[tuple, np.ndarray]" = collections.OrderedDict()
    _ORDERINGS_KEPT = 8

    @property
    def keeps_ordering(self) -> bool:
        """Whether this factor takes and keeps orderings by pattern. Not a factor for many fast solves
        (``reproducible=False``), which PARDISO's own METIS call orders every time: analysed with an
        ordering passed in (``iparm(5) = 1``), PARDISO solves a single right-hand side on one thread
        whatever the thread count, most likely for want of the separator tree of its own METIS call
        to share the solve out along (the default hull's ``K_eff``, the same factor size: 1.0-1.7 ms a
        solve on two threads with METIS's ordering, 1.5-4.6 ms with that ordering passed back;
        docs/performance.md). Its solves differ between runs at rounding level anyway (``iparm(34)``)."""
        return self.reproducible

    def _ordering(self, phase: int) -> np.ndarray:
        """The ``perm`` argument: at the analysis phase the kept ordering of this pattern
        (``iparm(5) = 1``: use it) or an array for METIS to return its ordering in
        (``iparm(5) = 2``), kept for the next analysis of the pattern; for a factor that keeps no
        ordering (``keeps_ordering``), METIS's ordering unseen (``iparm(5) = 0``)."""
        if phase in (11, 12, 13):
            self.iparm[4] = 0 if not self.keeps_ordering else 1 if self._perm_is_kept else 2
        return self._perm

    def _keep_ordering(self) -> None:
        if not self.keeps_ordering:
            return
        if not self._perm_is_kept:
            self._orderings[self._key] = self._perm
            self._perm_is_kept = True
            ordering_cache.store(self._key[1], self._perm)
            while len(self._orderings) > self._ORDERINGS_KEPT:
                self._orderings.popitem(last=False)
        elif self._key in self._orderings:
            self._orderings.move_to_end(self._key)

    def call(self, phase: int, b: np.ndarray | None = None, threads: int | None = None,
             out: np.ndarray | None = None) -> np.ndarray | None:
        lib = self.lib
        if self.iparm[23] != 0:
            # the two-level factor must be solved on as many threads as it was made with: MKL's solve
            # on another thread count returns wrong solutions (measured: relative errors of 0.8 to 200)
            threads = None
        # the thread count of this call, set for the calling thread only and restored after it: a
        # global MKL_Set_Num_Threads is overridden by a thread-local setting, which threadpoolctl's
        # limits make whenever MKL is loaded (so PARDISO ran on one thread inside them, and its
        # results changed with whether MKL had been loaded before the limits were entered)
        previous = lib.MKL_Set_Num_Threads_Local(ctypes.c_int(threads or self.threads))
        try:
            return self._call(phase, b, out)
        finally:
            lib.MKL_Set_Num_Threads_Local(ctypes.c_int(previous))

    def _call(self, phase: int, b: np.ndarray | None, out: np.ndarray | None = None) -> np.ndarray | None:
        lib = self.lib
        i32 = ctypes.POINTER(ctypes.c_int32)
        vp = ctypes.c_void_p
        if b is None:
            nrhs, bb, x = 1, np.zeros(1), np.zeros(1)
        else:
            bb = np.asfortranarray(b, dtype=float)    # PARDISO reads blocks of right-hand sides column-major
            nrhs = 1 if bb.ndim == 1 else bb.shape[1]
            x = out if _is_output_for(out, bb) else np.empty_like(bb, order="F")
        err = ctypes.c_int32(0)
        lib.pardiso(self.pt.ctypes.data_as(vp), ctypes.byref(ctypes.c_int32(1)), ctypes.byref(ctypes.c_int32(1)),
                    ctypes.byref(ctypes.c_int32(self.mtype)), ctypes.byref(ctypes.c_int32(phase)),
                    ctypes.byref(ctypes.c_int32(self.n)), self.data.ctypes.data_as(vp),
                    self.indptr.ctypes.data_as(i32), self.indices.ctypes.data_as(i32),
                    self._ordering(phase).ctypes.data_as(i32),
                    ctypes.byref(ctypes.c_int32(nrhs)), self.iparm.ctypes.data_as(i32),
                    ctypes.byref(ctypes.c_int32(0)), bb.ctypes.data_as(vp), x.ctypes.data_as(vp), ctypes.byref(err))
        if phase in (11, 12, 13):
            self._alive = True
            if err.value == 0:
                self._keep_ordering()
        if err.value == -4 and self.mtype == 2:  # a non-positive pivot in the Cholesky factorisation
            raise _NotPositiveDefinite("PARDISO error -4")
        if err.value == -4:  # zero pivot, numerically singular
            raise RuntimeError("Factor is exactly singular (PARDISO error -4)")
        if err.value == -2 or err.value == -12:
            raise MemoryError(f"PARDISO: not enough memory (error {err.value})")
        if err.value != 0:
            raise RuntimeError(f"PARDISO error {err.value} in phase {phase}")
        return None if b is None else x

    def release(self):
        if self._alive:
            self._alive = False
            try:
                self.call(-1)
            except Exception:  # pragma: no cover - interpreter shutdown
                pass

    def __del__(self):
        self.release()


def _pardiso_threads() -> int:
    """Threads of a new PARDISO factor: at most two, at most the usable cores (a side process is
    pinned to one), and at most ``MKL_NUM_THREADS`` when that is set (study workers set it to 1).
    Each call runs on this count whatever thread-local limit the caller is in (:meth:`_MKLPardiso.call`)."""
    import os

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    threads = min(2, cores)
    try:
        threads = min(threads, int(os.environ.get("MKL_NUM_THREADS", "") or threads))
    except ValueError:  # not a number: MKL ignores it too
        pass
    return max(1, threads)


class _PardisoFactorization(Factorization):
    """MKL PARDISO ``L D L^T`` with Bunch-Kaufman pivots; exact inertia from ``iparm(22), iparm(23)``.

    ``cholesky=True``: PARDISO's ``L L^T`` (mtype 2) of a positive definite matrix instead; a matrix
    that is not positive definite raises :class:`_NotPositiveDefinite` (the caller gives way to the
    ``L D L^T``). ``reproducible=False``: no conditional numerical reproducibility, and every solve
    on the factor's threads (see :class:`_MKLPardiso`).
    """

    name = "pardiso"

    def __init__(self, A: sp.csc_matrix | None, handle: _MKLPardiso | None = None,
                 upper: sp.csr_matrix | None = None, cholesky: bool = False, reproducible: bool = True,
                 check_singular: bool = False):
        super().__init__((A if upper is None else upper).shape[0])
        if upper is None:
            upper = sp.triu(A, format="csr")
            upper.sort_indices()
        mtype = 2 if cholesky else -2
        if handle is not None and (handle.indptr.size != upper.indptr.size
                                   or handle.mtype != mtype or handle.reproducible != reproducible
                                   or not np.array_equal(handle.indptr, upper.indptr)
                                   or not np.array_equal(handle.indices, upper.indices)):
            handle.release()
            handle = None
        #: wall time of PARDISO's ordering and symbolic analysis (phase 11); 0 when reused
        self.analysis_seconds = 0.0
        if handle is None:
            handle = _MKLPardiso(upper, _pardiso_threads(), mtype=mtype, reproducible=reproducible)
            t0 = time.perf_counter()
            handle.call(11)
            self.analysis_seconds = time.perf_counter() - t0
        else:
            handle.data = np.ascontiguousarray(upper.data, dtype=float)
        self._h = handle
        try:
            handle.call(22)
        except _NotPositiveDefinite:
            handle.release()
            raise
        ip = handle.iparm
        if int(ip[13]) > 0:
            # perturbed pivots make the factor inexact (and its inertia unsafe): SuperLU decides
            raise _PivotPerturbed(int(ip[13]))
        if cholesky:
            self._neg = 0       # a Cholesky factor exists only for a positive definite matrix
            if check_singular:
                diag = upper.diagonal()
                if _scaled_min_eigenvalue_bound(self.solve, diag) < _CHOLESKY_MIN_SCALED_EIGENVALUE:
                    handle.release()
                    raise _NotPositiveDefinite("numerically singular")
        else:
            self._neg = int(ip[22])
            self._zero = self.n - int(ip[21]) - self._neg
            if self._zero > 0:
                raise RuntimeError("Factor is exactly singular (PARDISO: zero pivots)")
        self.factor_nnz = int(ip[17])
        self.factor_memory_mb = max(int(ip[14]), int(ip[15]) + int(ip[16])) / 1024.0

    def refactor(self, A, positive_definite: bool | None = None) -> "Factorization":
        """Factorisation of ``A`` reusing the METIS ordering and symbolic analysis when the sparsity
        pattern is the same; this factor's memory passes to the new one, which replaces it."""
        t0 = time.perf_counter()
        handle, self._h = self._h, None
        A = sp.csc_matrix(A, dtype=float)
        try:
            tried = handle.mtype == 2 and positive_definite is not False
            new = _pardiso_cholesky(A, handle, reproducible=handle.reproducible) if tried else None
            if new is None:
                new = _PardisoFactorization(A, None if tried else handle,
                                            reproducible=True if tried else handle.reproducible)
        except _PivotPerturbed:
            new = _SuperLUFactorization(A, symmetric=True)
        except RuntimeError as exc:
            if "singular" not in str(exc).lower():
                raise
            raise _singular_error(A) from None
        new.seconds = time.perf_counter() - t0
        return new

    def _solve_threads(self, nrhs: int) -> int | None:
        # a reproducible factor solves a single right-hand side on one thread (its two-thread solve
        # was no faster: analysed with its kept ordering, PARDISO does not share a single solve out);
        # a factor made for fast solves, and every block, on the factor's threads
        return 1 if self._h.reproducible and nrhs < 4 else None

    def solve(self, b):
        if self._h is None:
            raise RuntimeError("this PARDISO factor was handed on to a refactorisation")
        b = np.asarray(b, dtype=float)
        x = self._h.call(33, b, threads=self._solve_threads(1 if b.ndim == 1 else b.shape[1]))
        return np.ascontiguousarray(x)

    def solve_columns(self, B, out=None):
        if self._h is None:
            raise RuntimeError("this PARDISO factor was handed on to a refactorisation")
        B = np.asarray(B, dtype=float)
        return _into(self._h.call(33, B, threads=self._solve_threads(1 if B.ndim == 1 else B.shape[1]), out=out),
                     out)

    def negative_pivot_count(self):
        return self._neg


def _pardiso_cholesky(A, handle: "_MKLPardiso | None" = None, upper: sp.csr_matrix | None = None,
                      reproducible: bool = True, check_singular: bool = False) -> "_PardisoFactorization | None":
    """PARDISO's ``L L^T`` of ``A`` (or of its upper triangle ``upper``), or None when ``A`` is not
    positive definite (or, with ``check_singular``, numerically singular); ``handle`` (reused when
    it fits) is released in that case, so the caller's ``L D L^T`` starts a new one."""
    if not np.all((A if upper is None else upper).diagonal() > 0.0):
        if handle is not None:
            handle.release()
        return None
    try:
        return _PardisoFactorization(A, handle, upper, cholesky=True, reproducible=reproducible,
                                     check_singular=check_singular)
    except _NotPositiveDefinite:
        return None


@progress.phased("factorisation")
def factorize(A, solver: str = "auto", symmetric: bool = True, check_singular: bool = True,
              positive_definite: bool | None = None, reproducible: bool = True) -> Factorization:
    """Factorise a sparse matrix with the chosen backend.

    Parameters
    ----------
    A : (n, n) sparse
        Symmetric (possibly indefinite, e.g. ``K - sigma M``) unless ``symmetric=False``.
    solver : {"auto", "cholespy", "superlu", "cholmod", "pardiso"}
        ``"auto"`` tries the Cholesky-only cholespy first (if installed; skipped when
        ``positive_definite`` is False), then the first installed of PARDISO, CHOLMOD, SuperLU
        (:data:`AUTO_ORDER`). ``"cholespy"`` falls back to SuperLU for a matrix that is not
        positive definite.
    symmetric : bool
        Use a symmetric factorisation (needed for the inertia). ``False`` forces a general SuperLU.
    check_singular : bool
        Raise :class:`ModelError` when a pivot is (numerically) zero, i.e. ``|d_j| < 1e-10 |A_jj|``;
        switch off for shifted matrices whose shift may lie close to an eigenvalue.
    positive_definite : bool, optional
        What the caller knows of ``A``: False (indefinite, e.g. a Sturm count above the lowest
        eigenvalue) makes ``"auto"`` skip the Cholesky-only backends; None or True tries them.
        True also lets ``"pardiso"`` (and ``"auto"`` with ``reproducible=False``) take PARDISO's
        Cholesky factorisation, with its ``L D L^T`` as the fallback.
    reproducible : bool
        False: the factor is for many solves of one right-hand side each (a time integration of a
        linear system). ``"auto"`` then takes PARDISO's Cholesky factor for a positive definite
        ``A``, without MKL's conditional reproducibility and solving on both cores: its solves
        took a quarter to three quarters of cholespy's time on the tracked hull (docs/performance.md), and their
        results differ between runs at rounding level, which a stable linear recurrence does not
        amplify.

    Raises
    ------
    ModelError
        The matrix is singular; the message names the DOF indices with zero pivots.
    """
    A = sp.csc_matrix(A, dtype=float)
    if A.shape[0] != A.shape[1]:
        raise ValueError(f"matrix must be square, got shape {A.shape}")
    names = _candidates(solver, positive_definite) if symmetric else ["superlu"]
    pardiso_cholesky = (symmetric and positive_definite is True and "pardiso" in available_solvers()
                        and (solver == "pardiso" or (solver == "auto" and not reproducible)))
    t0 = time.perf_counter()
    try:
        fact = None
        if pardiso_cholesky:
            fact = _pardiso_cholesky(A, reproducible=reproducible, check_singular=check_singular)
            if fact is None:
                names = names[-1:]  # not positive definite (or singular): the general backend decides
        for name in names[:-1] if fact is None else ():  # Cholesky-only backends: give way when A is not positive definite
            try:
                fact = _CholespyFactorization(A, check_singular)
                break
            except _NotPositiveDefinite:
                continue
        if fact is None:
            fact = _general_factorization(A, names[-1], symmetric)
    except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
        if "singular" not in str(exc).lower():
            raise
        raise _singular_error(A) from None
    fact.seconds = time.perf_counter() - t0
    if check_singular:
        ratios = fact.pivot_ratios()
        if ratios is not None:
            bad = np.flatnonzero(ratios < _SINGULAR_PIVOT_RATIO)
            if bad.size:
                raise ModelError(_singular_message(bad))
    return fact


def _general_factorization(A: sp.csc_matrix, name: str, symmetric: bool) -> Factorization:
    if name == "superlu":
        return _SuperLUFactorization(A, symmetric)
    if name == "cholmod":
        try:
            return _CholmodFactorization(A)
        except _cholmod.CholmodError:  # zero pivot in LDL^T (needs pivoting, or singular): SuperLU decides
            return _SuperLUFactorization(A, symmetric)
    try:
        return _PardisoFactorization(A)
    except _PivotPerturbed:
        return _SuperLUFactorization(A, symmetric)


def _singular_message(dofs: np.ndarray) -> str:
    dofs = np.asarray(dofs)
    shown = ", ".join(str(int(d)) for d in dofs[:20])
    more = f" (and {dofs.size - 20} more)" if dofs.size > 20 else ""
    return (f"singular matrix: zero pivot at DOF index {shown}{more} "
            "(unsupported rigid-body motion or a DOF without stiffness)")


def _singular_error(A: sp.csc_matrix) -> ModelError:
    dofs = find_singular_dofs(A)
    if dofs.size == 0:
        return ModelError("singular matrix: the factorisation found a zero pivot "
                          "(unsupported rigid-body motion or a DOF without stiffness)")
    return ModelError(_singular_message(dofs))


def find_singular_dofs(A, pivot_ratio: float = _SINGULAR_PIVOT_RATIO) -> np.ndarray:
    """DOF indices at which a symmetric ``A`` has (numerically) zero pivots.

    DOFs whose row and column are empty or whose diagonal is zero come first. Otherwise ``A`` is
    factorised after a regularisation ``A + 1e-13 diag(|A_jj|)`` (the last DOF eliminated in each
    mechanism then gets a pivot of order ``1e-13 A_jj``) and the DOFs with
    ``|d_j| < pivot_ratio |A_jj|`` are returned: one DOF per independent mechanism, in the way a
    Nastran ``MAXRATIO`` check reports them. Cost: one extra factorisation.

    Parameters
    ----------
    A : (n, n) sparse symmetric
    pivot_ratio : float

    Returns
    -------
    (m,) int array, sorted.
    """
    A = sp.csc_matrix(A, dtype=float)
    diag = A.diagonal()
    zero_diag = np.flatnonzero(diag == 0.0)
    if zero_diag.size:
        return zero_diag
    scale = np.abs(diag)
    reg = A + sp.diags(1e-13 * scale)
    try:
        lu = _SuperLUFactorization(sp.csc_matrix(reg), symmetric=True)
    except RuntimeError:
        return np.empty(0, dtype=np.int64)
    ratios = lu.pivot_ratios()
    if ratios is None:
        return np.empty(0, dtype=np.int64)
    return np.sort(np.flatnonzero(ratios < pivot_ratio)).astype(np.int64)


def _is_output_for(out, X: np.ndarray, rows: int | None = None) -> bool:
    """Whether ``out`` can take a result shaped like the column-major block ``X`` (with ``rows``
    rows): float64, column-major, writeable and not sharing memory with ``X``."""
    if out is None:
        return False
    shape = X.shape if rows is None else (rows,) + X.shape[1:]
    return (out.shape == shape and out.dtype == np.float64 and out.flags.f_contiguous and out.flags.writeable
            and not np.may_share_memory(out, X))


def _into(X: np.ndarray, out: np.ndarray | None) -> np.ndarray:
    """``X``, or ``out`` holding a copy of it when ``out`` can take it (:func:`_is_output_for`)."""
    if out is X or not _is_output_for(out, X):
        return X
    out[...] = X
    return out


@njit(cache=True, parallel=True)
def _csr_times_rows(indptr, indices, data, X, bounds, out):
    """out = A X for CSR ``A`` and column-major blocks ``X``, ``out`` (n, k); the row ranges
    ``bounds[c]:bounds[c + 1]`` (balanced by their non-zeros) in parallel."""
    k = out.shape[1]
    for c in compiled.prange(bounds.shape[0] - 1):
        acc = np.empty(k)
        for i in range(bounds[c], bounds[c + 1]):
            acc[:] = 0.0
            for p in range(indptr[i], indptr[i + 1]):
                col = indices[p]
                v = data[p]
                for j in range(k):
                    acc[j] += v * X[col, j]
            for j in range(k):
                out[i, j] = acc[j]


#: smallest matrix (non-zeros) that :func:`csr_times_block` multiplies on all cores: below it the
#: product takes milliseconds either way, and a run that never needs the compiled kernel does not
#: compile it (1.5 s of the default hull's first run)
PARALLEL_PRODUCT_MIN_NNZ = 2_000_000

#: ... or rows: scipy's product with a column-major block copies the block to row-major and the
#: result back (passes over n x k doubles that dominate a nearly diagonal matrix's product): the
#: 1M-DOF hull's lumped mass (1.0e6 non-zeros, 12 columns) 0.100 s against 0.029 s compiled,
#: the 146k-DOF one's 0.007 s against 0.003 s (the same result to the bit)
PARALLEL_PRODUCT_MIN_ROWS = 100_000

#: row ranges per thread in :func:`csr_times_block` (equal shares of the non-zeros)
_ROW_RANGES_PER_THREAD = 8

#: True in a process forked from this one (:mod:`hullvib.side_process`): numba's OpenMP layer (GNU
#: OpenMP) aborts a forked child that uses it after the parent did, so the child multiplies serially
_forked_child = [False]


def _mark_forked_child() -> None:
    _forked_child[0] = True


os.register_at_fork(after_in_child=_mark_forked_child)


class SparsePlusLowRank:
    """A symmetric matrix ``S + W W^T``: a sparse ``S`` and a low-rank term (``W`` sparse, n x r).

    The free-DOF mass matrix of a model with distributed masses is one: a mass on an RBE3 reference
    node couples every node it is spread over, so ``T_f^T M T_f`` holds a dense block of rank at
    most 6 per mass (:meth:`hullvib.constraints.Reduction.ff_split`). Kept as ``W W^T`` such a block
    costs ``nnz(W)`` numbers instead of ``nnz(W)^2 / r``; ``K - sigma S`` factorises as fast as a
    model without those masses, and solves with ``K - sigma M`` and its inertia follow from that
    factor (:class:`LowRankShiftedFactorization`).

    Supports what the eigensolvers use of a matrix: ``@`` with vectors and blocks (from either
    side), ``diagonal()``, ``shape``, ``tocsr()`` / ``toarray()`` (assembled) and ``submatrix``.
    """

    __array_ufunc__ = None   # ``ndarray @ self`` defers to :meth:`__rmatmul__`

    def __init__(self, sparse, W):
        self.sparse = sp.csr_matrix(sparse, dtype=float)
        self.W = sp.csc_matrix(W, dtype=float)
        if self.W.shape[0] != self.sparse.shape[0] or self.sparse.shape[0] != self.sparse.shape[1]:
            raise ValueError(f"S {self.sparse.shape} must be square with as many rows as W {self.W.shape}")
        self.shape = self.sparse.shape
        self.dtype = np.dtype(float)
        # W's non-zero rows (the nodes the masses are spread over) and W on them: products with
        # blocks gather and scatter those rows only, never copying a whole block
        self.rows = np.unique(self.W.indices)
        self._W_rows = sp.csr_matrix(self.W[self.rows])

    @property
    def rank(self) -> int:
        """Columns of ``W``."""
        return int(self.W.shape[1])

    def transpose_low_rank_times(self, X) -> np.ndarray:
        """``W^T X`` (r,) or (r, k)."""
        return self._W_rows.T @ X[self.rows]

    def add_low_rank_times(self, G, out) -> None:
        """``out += W G`` in place, for ``G`` (r,) or (r, k)."""
        out[self.rows] += self._W_rows @ G

    def __matmul__(self, X):
        if sp.issparse(X):
            return self.tocsr() @ X
        out = self.sparse @ X
        self.add_low_rank_times(self.transpose_low_rank_times(X), out)
        return out

    def __rmatmul__(self, X):  # X A = (A X^T)^T, A symmetric
        return (self @ np.asarray(X).T).T

    dot = __matmul__

    def diagonal(self) -> np.ndarray:
        return self.sparse.diagonal() + np.asarray(self.W.multiply(self.W).sum(axis=1)).ravel()

    def tocsr(self) -> sp.csr_matrix:
        """``S + W W^T`` assembled."""
        return (self.sparse + (self.W @ self.W.T)).tocsr()

    def toarray(self) -> np.ndarray:
        return self.tocsr().toarray()

    def submatrix(self, index) -> "SparsePlusLowRank":
        """The rows and columns ``index``: ``S[index][:, index] + W[index] W[index]^T``."""
        return SparsePlusLowRank(self.sparse[index][:, index], self.W[index])

    def zero_rows(self) -> np.ndarray:
        """(n,) True on the rows (and, by symmetry, columns) that are zero in both terms."""
        row = np.asarray(abs(self.sparse).sum(axis=1)).ravel()
        return (row == 0) & (np.diff(self.W.tocsr().indptr) == 0)


#: non-zeros taken at a time by :func:`abs_row_sums` (8 MB of values)
_ROW_SUM_CHUNK = 1 << 20


def abs_row_sums(A) -> np.ndarray:
    """(n,) sums of ``|A_ij|`` over each row of a sparse ``A``, a chunk of rows at a time.

    ``abs(A).sum(axis=1)`` copies the whole matrix first: for the 1M-DOF hull's stiffness (28.6M
    non-zeros) 0.34 GB of memory touched for the first time, which costs this VM more than the sum
    (docs/performance.md, "Memory reused").
    """
    A = sp.csr_matrix(A)
    n = A.shape[0]
    out = np.zeros(n)
    indptr = A.indptr
    r0 = 0
    while r0 < n:
        # rows up to the chunk's worth of non-zeros (at least one row)
        r1 = max(r0 + 1, int(np.searchsorted(indptr, indptr[r0] + _ROW_SUM_CHUNK, side="right")) - 1)
        a, b = indptr[r0], indptr[r1]
        if b > a:
            rows = np.repeat(np.arange(r1 - r0), np.diff(indptr[r0:r1 + 1]))
            out[r0:r1] = np.bincount(rows, weights=np.abs(A.data[a:b]), minlength=r1 - r0)
        r0 = r1
    return out


def assembled(M):
    """``M`` as a sparse matrix: a :class:`SparsePlusLowRank` summed, anything else as given."""
    return M.tocsr() if isinstance(M, SparsePlusLowRank) else M


def csr_times_block(A, X, out: np.ndarray | None = None) -> np.ndarray:
    """``A @ X`` for a sparse ``A`` and a block of vectors ``X`` (n, k), column-major result (into
    ``out``, a column-major (n, k) array, when given).

    For a CSR ``A`` with at least :data:`PARALLEL_PRODUCT_MIN_NNZ` non-zeros or
    :data:`PARALLEL_PRODUCT_MIN_ROWS` rows and ``k > 1``, row
    ranges holding equal shares of the non-zeros are computed on all cores (scipy's product runs on
    one; the distributed masses of a hull, assembled, put most of ``M``'s non-zeros in a few thousand
    rows, so equal row counts would leave one core with nearly all the work). Each entry sums in the order of scipy's (the row's entries in storage order). A
    :class:`SparsePlusLowRank` adds its low-rank term to the product of its sparse one.
    """
    if isinstance(A, SparsePlusLowRank):
        out = csr_times_block(A.sparse, X, out)
        A.add_low_rank_times(A.transpose_low_rank_times(np.asarray(X, dtype=float)), out)
        return out
    if (not (sp.issparse(A) and A.format == "csr") or np.ndim(X) != 2 or X.shape[1] < 2 or _forked_child[0]
            or (A.nnz < PARALLEL_PRODUCT_MIN_NNZ and A.shape[0] < PARALLEL_PRODUCT_MIN_ROWS)):
        return _into(np.asfortranarray(A @ X), out)
    Xc = np.asfortranarray(X, dtype=float)
    if not _is_output_for(out, Xc, rows=A.shape[0]):
        out = np.empty((A.shape[0], Xc.shape[1]), order="F")
    nranges = _ROW_RANGES_PER_THREAD * get_num_threads()
    # first rows of equal shares of the non-zeros (non-decreasing, from 0 to n)
    bounds = np.searchsorted(A.indptr, np.linspace(0, A.indptr[-1], nranges + 1)).astype(np.int64)
    bounds[0], bounds[-1] = 0, A.shape[0]
    _csr_times_rows(A.indptr, A.indices, np.asarray(A.data, dtype=float), Xc, bounds, out)
    return out


#: largest share of rows with off-diagonal entries for which :class:`BlockProduct` splits a matrix
#: into its diagonal and the block of those rows
NEARLY_DIAGONAL_MAX_ROW_SHARE = 0.25


class BlockProduct:
    """``A @ X`` for one matrix and many blocks of vectors ``X`` (n, k), set up once.

    A lumped mass matrix is diagonal but for the rows of the nodes that distributed masses are
    spread over. When at most :data:`NEARLY_DIAGONAL_MAX_ROW_SHARE` of the rows hold off-diagonal
    entries (and the matrix has fewer than :data:`PARALLEL_PRODUCT_MIN_ROWS` rows) the product is
    ``diag(A) X`` plus the off-diagonal block on those rows and columns, gathered and scattered:
    no copy of the block to row-major and back, as scipy's product makes (12 columns: 0.39 ms
    against 0.85 ms for the default hull's mass, 0.06 ms against 0.57 ms for a diagonal one of
    14,823 rows). Otherwise, and for single vectors, it is
    :func:`csr_times_block`. A :class:`SparsePlusLowRank` keeps its low-rank term.
    """

    def __init__(self, A):
        self.A = A
        self.low_rank = A if isinstance(A, SparsePlusLowRank) else None
        S = A.sparse if self.low_rank is not None else A
        self._split = None
        n = S.shape[0]
        if sp.issparse(S) and S.format == "csr" and S.shape[0] == S.shape[1] and n < PARALLEL_PRODUCT_MIN_ROWS:
            diagonal = np.asarray(S.diagonal(), dtype=float)
            off = sp.csr_matrix(S - sp.diags(diagonal, format="csr"), dtype=float)
            off.eliminate_zeros()
            rows = np.flatnonzero(np.diff(off.indptr))
            if rows.size <= NEARLY_DIAGONAL_MAX_ROW_SHARE * n:
                cols = np.unique(off.indices)
                self._split = (diagonal[:, None], rows, cols, sp.csr_matrix(off[rows][:, cols]))

    def __call__(self, X, out: np.ndarray | None = None) -> np.ndarray:
        """``A X``, column-major (into ``out`` as :func:`csr_times_block`)."""
        if self._split is None or np.ndim(X) != 2:
            return csr_times_block(self.A, X, out)
        diagonal, rows, cols, block = self._split
        Xf = np.asfortranarray(X, dtype=float)
        if not _is_output_for(out, Xf):
            out = np.empty(Xf.shape, order="F")
        np.multiply(diagonal, Xf, out=out)
        if rows.size:
            out[rows] += block @ Xf[cols]
        if self.low_rank is not None:
            self.low_rank.add_low_rank_times(self.low_rank.transpose_low_rank_times(Xf), out)
        return out


class ShiftedPencil:
    """``K - sigma M`` for many shifts sigma on one sparsity pattern.

    The upper triangles of K and M are put once on their common pattern (as the real and imaginary
    parts of one complex sparse matrix, so no entry of either is lost to cancellation); each shift
    is then one vector operation on the values, and PARDISO gets the same pattern every time (its
    ordering and symbolic analysis are reused).
    """

    def __init__(self, K, M):
        #: ``W`` of a :class:`SparsePlusLowRank` ``M``, whose sparse part alone is put on the pattern
        self.low_rank = M.W if isinstance(M, SparsePlusLowRank) else None
        self.K, self.M = K, M
        Ku = sp.triu(sp.csr_matrix(K, dtype=float), format="csr")
        Mu = sp.triu(sp.csr_matrix(M.sparse if self.low_rank is not None else M, dtype=float), format="csr")
        both = (Ku + 1j * Mu).tocsr()
        both.sum_duplicates()
        both.sort_indices()
        self.n = both.shape[0]
        self.indptr, self.indices = both.indptr, both.indices
        self.k_values = np.ascontiguousarray(both.data.real)
        self.m_values = np.ascontiguousarray(both.data.imag)

    @functools.cached_property
    def abs_row_sum_bounds(self) -> tuple[float, float]:
        """(max row sum of |K|, of |M|) (an upper bound for ``M = S + W W^T``): the infinity norms a
        backward error is measured against."""
        k = float(abs_row_sums(self.K).max())
        if self.low_rank is None:
            return k, float(abs_row_sums(self.M).max())
        absW = abs(self.low_rank)
        m = (abs_row_sums(self.M.sparse).max() + (absW @ (absW.T @ np.ones(absW.shape[0]))).max())
        return k, float(m)

    def assembled(self) -> "ShiftedPencil":
        """The same pencil with a :class:`SparsePlusLowRank` ``M`` assembled (itself otherwise)."""
        return self if self.low_rank is None else ShiftedPencil(self.K, self.M.tocsr())

    def upper(self, sigma: float) -> sp.csr_matrix:
        """Upper triangle of ``K - sigma M`` (of ``K - sigma S`` for ``M = S + W W^T``; CSR, sorted indices)."""
        values = self.k_values - sigma * self.m_values if sigma != 0.0 else self.k_values.copy()
        return sp.csr_matrix((values, self.indices, self.indptr), shape=(self.n, self.n))

    def full(self, sigma: float) -> sp.csc_matrix:
        """``K - sigma M`` (``K - sigma S`` for ``M = S + W W^T``; CSC, both triangles)."""
        U = self.upper(sigma)
        return (U + sp.triu(U, k=1).T).tocsc()


#: largest normwise backward error (Rigal & Gaches) of a low-rank-updated solve, tested once per
#: factor, above which the assembled ``K - sigma M`` is factorised instead
LOW_RANK_BACKWARD_ERROR = 1e-10


class LowRankShiftedFactorization(Factorization):
    """``K - sigma M`` for ``M = S + W W^T``, from a factor of ``A = K - sigma S``.

    Solves by the Sherman-Morrison-Woodbury identity (Hager, SIAM Rev. 31 (1989) 221-239)::

        (A - sigma W W^T)^-1 B = A^-1 B + Z C^-1 Z^T B,   Z = A^-1 W,   C = I / sigma - W^T Z  (r x r),

    with ``Z`` computed once (``r`` solves, in one block with the check's right-hand side below;
    ``block``: a column-major ``n x (r + 1)`` array to compute them in, e.g. the block of the factor
    this one replaces). The inertia follows from the bordered matrix
    ``[[A, W], [W^T, I / sigma]]``, whose two Schur complements are ``C`` and ``K - sigma M``
    (Haynsworth, Linear Algebra Appl. 1 (1968) 73-81)::

        neg(K - sigma M) = neg(A) + neg(C) - (r if sigma < 0 else 0).

    The update is exact in exact arithmetic; in floating point it loses accuracy when ``A`` is
    nearly singular while ``K - sigma M`` is not. One solve with a random right-hand side is
    checked at construction: ``accurate`` is False when its normwise backward error exceeds
    :data:`LOW_RANK_BACKWARD_ERROR`.

    Raises
    ------
    ModelError
        ``C`` is singular: the shift is an eigenvalue.
    """

    def __init__(self, base: Factorization, pencil: "ShiftedPencil", sigma: float, seed: int = 0,
                 block: np.ndarray | None = None):
        super().__init__(base.n)
        self.base, self.sigma, self.name = base, float(sigma), base.name
        self._mass = pencil.M
        W = pencil.low_rank
        r = W.shape[1]
        # the columns of W and a random right-hand side for the backward-error check, solved as one
        # block (the 1M-DOF hull: 2.0-2.7 s for 36 columns, 0.5 s for one more on its own); a block
        # handed on keeps this VM from touching 0.3 GB of new memory at each shift
        B = np.empty((self.n, r + 1), order="F")
        B[:, :r] = W.toarray()
        b = np.random.default_rng(seed).standard_normal(self.n)
        B[:, r] = b
        Y = np.asfortranarray(base.solve_columns(B, out=block))  # a block that does not fit is not used
        del B
        self._block = Y                  # Z = A^-1 W in its first r columns
        Z = self._Z
        C = np.eye(r) / sigma - self._mass.transpose_low_rank_times(Z)
        lam, Q = np.linalg.eigh(0.5 * (C + C.T))
        scale = float(np.abs(lam).max())
        if not np.all(np.isfinite(lam)) or float(np.abs(lam).min()) <= 64.0 * r * np.finfo(float).eps * scale:
            raise ModelError(f"singular matrix: K - sigma M at sigma = {sigma:.6g} (the low-rank update is singular)")
        self._Cinv = (Q / lam) @ Q.T
        neg = base.negative_pivot_count()
        self._neg = None if neg is None else int(neg) + int(np.count_nonzero(lam < 0.0)) - (r if sigma < 0.0 else 0)
        # backward error of one solve with a random right-hand side (a singular A passes a test
        # confined to the range of W: its null space is missed there)
        x = self._corrected(Y[:, r])
        res = pencil.K @ x - sigma * (pencil.M @ x) - b
        norm_k, norm_m = pencil.abs_row_sum_bounds
        norm_a = norm_k + abs(sigma) * norm_m
        self.backward_error = float(np.abs(res).max() / (norm_a * np.abs(x).max() + np.abs(b).max()))
        self.accurate = self.backward_error <= LOW_RANK_BACKWARD_ERROR

    @property
    def _Z(self) -> np.ndarray:
        """``Z = A^-1 W`` (n x r), the block's first r columns."""
        return self._block[:, :-1]

    @property
    def rank(self) -> int:
        """Columns of ``W``: the rank of the mass update."""
        return int(self._Z.shape[1])

    def _corrected(self, y: np.ndarray) -> np.ndarray:
        """``y + Z C^-1 Z^T b`` for ``y = A^-1 b`` (a vector): ``Z^T b = W^T A^-1 b = W^T y`` (A
        symmetric), a product with the sparse W, not with Z."""
        return y + self._Z @ (self._Cinv @ self._mass.transpose_low_rank_times(y))

    def solve(self, b):
        return self._corrected(self.base.solve(np.asarray(b, dtype=float)))

    def solve_columns(self, B, out=None):
        Y = np.asfortranarray(self.base.solve_columns(np.asarray(B, dtype=float), out=out))
        if Y.ndim == 1:
            return self._corrected(Y)
        H = self._Cinv @ self._mass.transpose_low_rank_times(Y)
        # Y += Z H in place (on one BLAS thread inside block Lanczos: lifting that limit around it
        # doubled the Lanczos orthogonalisation time of the 14k hull)
        Y += self._Z @ H
        return Y

    def negative_pivot_count(self):
        return self._neg


def factorize_shifted(pencil: ShiftedPencil, sigma: float, solver: str = "auto",
                      positive_definite: bool | None = None, previous: Factorization | None = None) -> Factorization:
    """Factorisation of ``K - sigma M`` from a :class:`ShiftedPencil`, without singularity check.

    PARDISO takes the pencil's upper triangle directly and reuses the ordering and symbolic analysis
    of ``previous`` (a PARDISO factor of the same pencil and kind, whose memory passes to the new
    factor; a Cholesky factor handed on to an ``L D L^T`` keeps only its METIS ordering); with
    ``positive_definite=True`` it tries its Cholesky factorisation first. The other backends get
    the assembled matrix through :func:`factorize`.

    A pencil whose ``M`` is a :class:`SparsePlusLowRank` ``S + W W^T`` factorises ``K - sigma S``
    and applies the low-rank update (:class:`LowRankShiftedFactorization`; the block of a PARDISO-based
    ``previous`` passes to it as well). When ``K - sigma S`` is singular, or the update fails its
    accuracy test, the assembled ``K - sigma M`` is factorised.

    Raises
    ------
    ModelError
        The shifted matrix is singular (a shift on an eigenvalue).
    """
    block = None
    if isinstance(previous, LowRankShiftedFactorization):
        if isinstance(previous.base, _PardisoFactorization):  # handed on: its block is reused too
            block, previous._block = previous._block, None
        previous = previous.base
    if pencil.low_rank is None or sigma == 0.0:
        return _factorize_pencil(pencil, sigma, solver, positive_definite, previous)
    t0 = time.perf_counter()
    try:
        base = _factorize_pencil(pencil, sigma, solver, positive_definite, previous)
    except ModelError:  # K - sigma S singular; K - sigma M need not be
        base = None
    if base is not None:
        fact = LowRankShiftedFactorization(base, pencil, sigma, block=block)
        if fact.accurate:
            fact.analysis_seconds = getattr(base, "analysis_seconds", None)
            fact.seconds = time.perf_counter() - t0
            return fact
        del fact
    fact = _factorize_pencil(pencil.assembled(), sigma, solver, positive_definite, None)
    fact.seconds = time.perf_counter() - t0
    return fact


def _factorize_pencil(pencil: ShiftedPencil, sigma: float, solver: str, positive_definite: bool | None,
                      previous: Factorization | None) -> Factorization:
    """:func:`factorize_shifted` of the pencil's sparse part."""
    if _candidates(solver, positive_definite) != ["pardiso"]:
        return factorize(pencil.full(sigma), solver=solver, check_singular=False, positive_definite=positive_definite)
    t0 = time.perf_counter()
    handle = None
    if isinstance(previous, _PardisoFactorization):
        handle, previous._h = previous._h, None
    try:
        upper = pencil.upper(sigma)
        # PARDISO's Cholesky when asked for (positive_definite=True); not positive definite: the L D L^T
        # decides. The block Lanczos solver asks for the L D L^T at both shifts (one symbolic analysis)
        fact = _pardiso_cholesky(None, handle, upper) if positive_definite is True else None
        if fact is None:
            fact = _PardisoFactorization(None, None if positive_definite is True else handle, upper=upper)
    except _PivotPerturbed:
        fact = _SuperLUFactorization(pencil.full(sigma), symmetric=True)
    except RuntimeError as exc:
        if "singular" not in str(exc).lower():
            raise
        raise ModelError(f"singular matrix: K - sigma M at sigma = {sigma:.6g} has a zero pivot") from None
    fact.seconds = time.perf_counter() - t0
    return fact


def negative_eigenvalue_count(A, solver: str = "auto") -> int:
    """Number of negative eigenvalues of a symmetric sparse matrix (Sylvester's law of inertia).

    Uses the ``D`` of an ``L D L^T`` (SuperLU in symmetric mode with diagonal pivots, CHOLMOD
    LDL^T or PARDISO's reported inertia). When SuperLU had to take an off-diagonal pivot (zero on
    the diagonal) the count is retried with another ordering, then done densely for
    ``n <= DENSE_INERTIA_LIMIT``.

    Raises
    ------
    numpy.linalg.LinAlgError
        The matrix is exactly singular or the inertia cannot be obtained.
    """
    A = sp.csc_matrix(A, dtype=float)
    if solver == "cholespy":  # Cholesky only: it tells "no negative eigenvalue" or gives way to SuperLU
        solver = "auto"
    if solver == "auto":
        # PARDISO when installed (exact inertia, METIS); else, measured: SuperLU's LDL^T of an
        # indefinite matrix beats CHOLMOD's simplicial one up to ~150k DOFs; beyond, SuperLU's MMD
        # fill runs out of memory (1M shell DOFs) where CHOLMOD fits
        if "pardiso" in available_solvers():
            solver = "pardiso"
        else:
            solver = "cholmod" if _cholmod is not None and A.shape[0] > 300_000 else "superlu"
    try:
        fact = factorize(A, solver=solver, symmetric=True, check_singular=False, positive_definite=False)
        count = fact.negative_pivot_count()
    except ModelError as exc:
        raise np.linalg.LinAlgError(f"inertia of a singular matrix: {exc}") from None
    if count is not None:
        return count
    for spec in ("COLAMD", "NATURAL"):
        try:
            lu = spla.splu(A, permc_spec=spec, diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
        except RuntimeError:
            continue
        if np.array_equal(lu.perm_r, lu.perm_c):
            return int(np.count_nonzero(lu.U.diagonal() < 0.0))
    if A.shape[0] <= DENSE_INERTIA_LIMIT:
        return int(np.count_nonzero(np.linalg.eigvalsh(A.toarray()) < 0.0))
    raise np.linalg.LinAlgError(
        "inertia not available: the factorisation needed off-diagonal pivoting "
        "(zero diagonal entries); install pypardiso or scikit-sparse, or move the shift")


__all__ = [
    "AUTO_ORDER",
    "BlockProduct",
    "POSITIVE_DEFINITE_ONLY",
    "Factorization",
    "LowRankShiftedFactorization",
    "ShiftedPencil",
    "SparsePlusLowRank",
    "assembled",
    "available_solvers",
    "csr_times_block",
    "factorize",
    "factorize_shifted",
    "find_singular_dofs",
    "negative_eigenvalue_count",
]
