"""``method = "auto"`` of a transient analysis: the integration path and the factorisation, with the reason.

What was measured on the tracked-hull bump (14,172 free DOFs, ``bench/newmark_steps.py --hull``,
figures in docs/performance.md) and what follows from it:

* Direct Newmark spends its step in the forward and back substitution with the factor of
  ``K_eff = K + gamma/(beta dt) C + M/(beta dt^2)``. ``K_eff`` is positive definite (positive
  lumped mass), so a Cholesky factor applies. PARDISO's (METIS ordering), solved on both cores
  without MKL's reproducibility mode, took 0.8-1.1 ms a solve against 3.2 ms for CHOLMOD's
  supernodal one (cholespy) and 4.3 ms for SuperLU (symmetric mode, minimum-degree ordering),
  and 1000 steps integrated in 0.43-0.52 of cholespy's time; all give the same histories to
  round-off. The linear path takes PARDISO when it is installed,
  then cholespy, then SuperLU. The nonlinear path keeps a reproducible factor (cholespy first):
  lift-offs amplify rounding-level differences between runs.
* A single-precision Cholesky factor solves no faster here (the supernodal solve is not limited
  by the factor's bytes alone), and each step of iterative refinement adds a solve and a
  mat-vec: never chosen.
* Modal superposition steps in a fraction of a millisecond but truncates the response to the
  kept modes: its histories differ from the direct ones far beyond round-off, so ``auto`` never
  takes it (ask for ``method = "modal"`` explicitly). The same holds for Craig-Bampton.
* With nonlinear springs or dampers the direct path (the structure factorised once, Newton on
  the springs) is the only exact one.
"""

from __future__ import annotations


def factorisation_backend(solver: str = "auto", linear: bool = True) -> str:
    """The backend :func:`hullvib.linalg.factorize` uses for a positive definite ``K_eff`` with ``solver``
    on the linear direct path (``linear=True``: fast solves) or the nonlinear one."""
    from hullvib.linalg import AUTO_ORDER, available_solvers

    if solver != "auto":
        return solver
    avail = available_solvers()
    if linear and "pardiso" in avail:
        return "pardiso"
    return next(name for name in AUTO_ORDER if name in avail)


_BACKEND_TEXT = {"pardiso": "PARDISO Cholesky solved on both cores (the fastest solve measured)",
                 "cholespy": "cholespy (CHOLMOD supernodal Cholesky)",
                 "superlu": "SuperLU (neither PARDISO nor cholespy is installed)", "cholmod": "CHOLMOD"}


def choose_transient_method(nonlinear: bool, solver: str = "auto") -> tuple[str, str]:
    """(method, one-line reason) for ``method = "auto"`` (module docstring)."""
    backend = factorisation_backend(solver, linear=not nonlinear)
    how = _BACKEND_TEXT.get(backend, backend) if solver == "auto" else f"{backend} (as asked)"
    if nonlinear:
        return "direct", (f"method auto: direct Newmark with Newton on the nonlinear springs/dampers (the only "
                          f"exact path), structure factorised by {how}")
    return "direct", (f"method auto: direct Newmark (exact; modal superposition would truncate the response), "
                      f"K_eff factorised by {how}")
