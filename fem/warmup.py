"""Numba kernels: the one-line compile notice and ``hullvib warmup``, which fills the kernel cache.

Every kernel is compiled with ``cache=True``: the first run on a machine (or after an upgrade
of hullvib, numba or Python) compiles it and writes the machine code to the cache folder of
:mod:`hullvib.kernel_cache` (named by a fingerprint of the sources, so a changed source is never
loaded stale); later runs load it. :func:`compile_notice`
prints ``hullvib: compiling numerical kernels (first run only, ~N s)`` on stderr once, when the
first kernel of a run has to be compiled (numba's ``numba:compile`` event fires only on a cache
miss, never on a cache load).

:func:`warmup` runs, on a coarse tracked-hull mesh (a few hundred nodes, written to a temporary
folder), the shipped tracked-hull cases that together take every analysis path (static, modal by
ARPACK and by subspace iteration, direct linear Newmark, Newmark with lift-off contact,
stops and dampers, modal superposition, Craig-Bampton) plus the example cases for triangles;
each for a few steps. The kernels they compile are the ones the full-size cases load, since the
kernels see the same dtypes and memory layouts at any mesh size; the one kernel only large models
take (the row-parallel product of a sparse matrix with a block, from 100,000 rows) is called on
its own.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
import tomllib

#: rough compile time of the kernels a command needs the first time (2-core machine), s
COMPILE_ESTIMATE_S = {"static": 15, "modal": 15, "transient": 25, "warmup": 50}

_notice = {"printed": False, "estimate": 15, "registered": False, "quiet": False}


def compile_notice(kind: str = "modal", quiet: bool = False) -> None:
    """Print the one-line notice on stderr when a kernel is compiled rather than loaded from the cache.

    ``kind`` (``static``, ``modal``, ``transient``, ``warmup``) picks the time estimate printed;
    ``quiet`` (the command's ``-q``) prints nothing. The listener goes to numba when a kernel first
    needs numba (:func:`hullvib.compiled.after_numba_import`): a run on the ahead-of-time library
    never imports it.
    """
    _notice["estimate"] = COMPILE_ESTIMATE_S.get(kind, 30)
    _notice["quiet"] = bool(quiet)
    if not _notice["registered"]:
        _notice["registered"] = True
        from .compiled import after_numba_import

        after_numba_import(_listen_for_compiles)


def _listen_for_compiles() -> None:
    from numba.core import event

    class CompileNotice(event.Listener):
        def on_start(self, ev) -> None:
            if not _notice["printed"] and not _notice["quiet"]:
                _notice["printed"] = True
                print(f"hullvib: compiling numerical kernels (first run only, ~{_notice['estimate']} s; "
                      "`hullvib warmup` compiles them all)", file=sys.stderr, flush=True)

        def on_end(self, ev) -> None:
            pass

    event.register("numba:compile", CompileNotice())


def repository_cases() -> str | None:
    """The ``cases`` folder beside the package source (an editable install from a clone), or None."""
    here = os.path.dirname(os.path.abspath(__file__))
    cases = os.path.join(os.path.dirname(here), "cases")
    return cases if os.path.isdir(os.path.join(cases, "tracked_hull")) else None


def _load_toml(path: str) -> dict:
    with open(path, "rb") as fh:
        return tomllib.load(fh)


def warmup_cases(cases: str, mesh_file: str) -> list[tuple[str, dict, str]]:
    """(label, case tables, base folder) of the short runs that compile every kernel."""
    hull = os.path.join(cases, "tracked_hull")
    short = {"duration": 0.006}

    def case(name: str, analysis: dict | None = None, **tables) -> dict:
        data = _load_toml(os.path.join(hull, name))
        data["mesh"] = {"file": mesh_file}
        data.setdefault("analysis", {}).update(analysis or {})
        data.update(tables)
        return data

    runs = [
        ("static", case("static.toml"), hull),
        ("modal (arpack)", case("modal.toml", {"modes": 8}), hull),
        ("modal (subspace)", case("modal.toml", {"modes": 8, "method": "subspace"}), hull),
        ("transient, direct", case("bump_40kmh.toml", short), hull),
        ("transient, damped", case("bump_40kmh_damped.toml", short), hull),
        ("transient, modal superposition", case("bump_40kmh.toml", dict(short, method="modal", modes=8)), hull),
        ("transient, lift-off and dampers", case("bump_40kmh_liftoff.toml", short), hull),
        ("transient, Craig-Bampton", case("apg_20kmh.toml", dict(short, modes=8)), hull),
    ]
    examples = os.path.join(cases, "examples")
    for name in ("plate_modal.toml", "frame_static.toml", "spring_mass.toml", "bicycle_bump.toml"):
        path = os.path.join(examples, name)
        if os.path.isfile(path):
            data = _load_toml(path)
            if data["analysis"]["type"] == "transient":
                data["analysis"]["duration"] = 10 * data["analysis"]["dt"]
            runs.append((f"example {name[:-5]}", data, examples))
    return runs


def warmup(quiet: bool = False, size: float = 0.5) -> float:
    """Compile (or load) every kernel by running :func:`warmup_cases`; returns the wall time, s."""
    from . import api
    from .errors import InputError
    from .vehicles.tracked_hull import write_tracked_hull_mesh

    cases = repository_cases()
    if cases is None:
        raise InputError("the shipped cases folder was not found beside the package (install from a clone "
                         "with `pip install -e .`)", key="warmup")
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="hullvib-warmup-") as tmp:
        mesh = os.path.join(tmp, "tracked_hull_coarse.msh")
        write_tracked_hull_mesh(mesh, size=size)
        for label, data, base in warmup_cases(cases, mesh):
            t = time.perf_counter()
            if "include" in data:
                data["include"] = [os.path.join(base, p) for p in
                                   ([data["include"]] if isinstance(data["include"], str) else data["include"])]
            api.run_case(data, base_dir=base)
            if not quiet:
                print(f"  {label:<34} {time.perf_counter() - t:6.1f} s", flush=True)
        from .post.float_text import format_table  # the history.csv writer

        t = time.perf_counter()
        format_table([[0.0, -1.5e-7], [float("nan"), 2.0]])
        if not quiet:
            print(f"  {'table writer':<34} {time.perf_counter() - t:6.1f} s", flush=True)
        import numpy as np

        from .post import iir  # the statistics' filters and shock-spectrum recursion

        t = time.perf_counter()
        x = np.linspace(0.0, 1.0, 64)
        sos = iir.butter_lowpass_sos(4, 5.0, 64.0)
        iir.sosfiltfilt(sos, x)
        iir.sosfilt(sos, x)
        iir.lfilter([1.0], [1.0, -0.5], x)
        iir.srs_peaks([[0.1, 0.2, 0.1]], [[1.0, -1.5, 0.7]], x, 4)
        if not quiet:
            print(f"  {'filters':<34} {time.perf_counter() - t:6.1f} s", flush=True)
        import scipy.sparse as sp

        from .linalg import PARALLEL_PRODUCT_MIN_ROWS, csr_times_block

        # the row-parallel product with blocks of vectors that models from 100,000 rows take (the mass
        # products of block Lanczos), on a diagonal matrix of that many rows
        t = time.perf_counter()
        n = PARALLEL_PRODUCT_MIN_ROWS
        csr_times_block(sp.identity(n, format="csr"), np.ones((n, 2), order="F"), out=np.empty((n, 2), order="F"))
        if not quiet:
            print(f"  {'large-model products':<34} {time.perf_counter() - t:6.1f} s", flush=True)
        from .elements.mitc4 import shell_mitc4_resultants, shell_mitc4_stiffness

        # the quad formulations no shipped case uses: each has its own kernel (compiled on first use)
        t = time.perf_counter()
        quad = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.02], [1.0, 1.0, 0.0], [0.0, 1.0, 0.01]]])
        for formulation in ("mitc4+", "dkq"):
            shell_mitc4_stiffness(quad, 0.01, 2.1e11, 0.3, formulation=formulation)
        shell_mitc4_resultants(quad, 0.01, 2.1e11, 0.3, np.zeros((1, 24)), formulation="dkq")
        if not quiet:
            print(f"  {'quad formulations':<34} {time.perf_counter() - t:6.1f} s", flush=True)
    return time.perf_counter() - t0


def build_kernel_library() -> str:
    """Compile the ahead-of-time library (:func:`hullvib.compiled.build_library`) from the kernels this
    process called, into the kernel cache folder; returns the line to print."""
    from . import compiled, kernel_cache

    folder = kernel_cache.folder()
    if not folder:
        return "no kernel cache folder: no ahead-of-time library (runs load their kernels through numba)"
    t = time.perf_counter()
    quiet, _notice["quiet"] = _notice["quiet"], True   # numba.pycc compiles: no "first run" notice
    try:
        built = compiled.build_library(folder)
    except RuntimeError as exc:
        return f"{exc}: runs load their kernels through numba"
    finally:
        _notice["quiet"] = quiet
    state = "up to date" if built.get("up_to_date") else f"{time.perf_counter() - t:.1f} s"
    return (f"ahead-of-time library for models up to {compiled.LIBRARY_MAX_DOFS:,} DOFs: {built['kernels']} kernels, "
            f"{built['functions']} functions, {state}")
