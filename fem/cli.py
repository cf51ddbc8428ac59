"""``hullvib`` command line: the one place that joins the solver (fem) and post-processing (post).

Bad input prints one line ``hullvib: error: FILE: KEY: message`` to stderr and exits with
code 2, without a traceback. A run writes its results into a hidden sibling of the results
folder and renames it into place only when everything succeeded
(:mod:`hullvib.output_folder`): a failed, interrupted (Ctrl-C) or terminated (SIGTERM) run
leaves the previous results as they were. Progress of long phases and warnings go to stderr
(:mod:`hullvib.progress`); ``-q`` (before or after the command) silences all but warnings
and errors.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from . import __version__
from .errors import InputError

#: True in the process of the ``hullvib`` command itself (:func:`entry`), not when :func:`main` is
#: called from another program
_OWN_PROCESS = False


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hullvib", description="Finite-element vibration solver for tracked-vehicle hulls.")
    p.add_argument("--version", action="version", version=f"hullvib {__version__}")
    p.add_argument("--quiet", "-q", action="store_true", dest="quiet_all",
                   help="print nothing but warnings and errors (also accepted after the command)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    r = sub.add_parser("run", help="run a case file (static, modal or transient analysis)")
    r.add_argument("case", help="case file (TOML)")
    r.add_argument("--out", help="output folder (default results/<case file stem>/)")
    r.add_argument("--quiet", "-q", action="store_true", help="print nothing but warnings and errors")

    i = sub.add_parser("info", help="print the model: nodes, elements, DOFs, mass, CG, inertia")
    i.add_argument("case")
    i.add_argument("--quiet", "-q", action="store_true", help="print nothing but warnings and errors")
    i.add_argument("--json", action="store_true", help="print the summary as JSON")

    m = sub.add_parser("mesh", help="write a generated model mesh (tracked-hull, ride18)")
    m.add_argument("model", choices=["tracked-hull", "ride18"])
    m.add_argument("--size", type=float, default=None, help="target element edge length, m (tracked-hull)")
    m.add_argument("--out", default=None, help="output mesh file")
    m.add_argument("--quiet", "-q", action="store_true")

    c = sub.add_parser("mac", help="MAC matrix and paired frequencies of two modal results on the same mesh, "
                                   "or of a modal result and a test's modes (Universal File)")
    c.add_argument("results_a")
    c.add_argument("results_b", help="a second results folder, or a test's Universal File (.uff, .unv: datasets 15, 55)")
    c.add_argument("--max-distance", type=float, default=None,
                   help="with a test file: largest test-node to model-node distance, m (default 2%% of the model size)")
    c.add_argument("--out", default=None, help="CSV file for the MAC matrix (default RESULTS_B/mac.csv)")
    c.add_argument("--quiet", "-q", action="store_true")

    d = sub.add_parser("render", help="draw mode shapes of a modal result to PNG (off-screen)")
    d.add_argument("results")
    d.add_argument("--modes", default="1-6", help="mode numbers, e.g. 1-6 or 1,3,7")
    d.add_argument("--out", default=None, help="PNG file (default RESULTS/modes.png)")
    d.add_argument("--scale", type=float, default=0.08, help="largest displacement as a fraction of the model size")
    d.add_argument("--view", default="iso", help="iso, side, front or top; comma-separated for one view per mode")
    d.add_argument("--quiet", "-q", action="store_true")

    a = sub.add_parser("animate", help="write the mode animation of a modal result folder (modes_anim.exo, "
                                       "ExodusII for ParaView) from its saved mode shapes, without re-running")
    a.add_argument("results")
    a.add_argument("--scale", type=float, default=0.05,
                   help="largest displacement as a fraction of the model size (default 0.05)")
    a.add_argument("--frames", type=int, default=12, help="frames per cycle (default 12)")
    a.add_argument("--out", default=None, help="ExodusII file (default RESULTS/modes_anim.exo)")
    a.add_argument("--quiet", "-q", action="store_true")

    from .interop import add_interop_parsers

    add_interop_parsers(sub)

    w = sub.add_parser("warmup", help="compile every numerical kernel into the cache (short runs on a coarse hull), "
                                      "so that no later run waits for the compiler")
    w.add_argument("--quiet", "-q", action="store_true")

    s = sub.add_parser("schema", help="print the case-file schema as JSON Schema (or its key tables as Markdown)")
    s.add_argument("--markdown", action="store_true", help="the key tables of docs/case-files.md instead")

    st = sub.add_parser("study", help="run a parameter study of a case (a grid or list over case keys) on Dask")
    st.add_argument("study", help="study file (TOML)")
    st.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler (tcp://host:port)")
    st.add_argument("--workers", type=int, default=None, help="worker processes of the local cluster (default: cores)")
    st.add_argument("--out", default=None, help="output folder (default results/<study file stem>/)")
    st.add_argument("--resume", action="store_true", help="skip the runs already finished in the output folder")
    st.add_argument("--quiet", "-q", action="store_true", help="no progress line")
    st.set_defaults(handler=cmd_study)
    return p


def cmd_study(args) -> int:
    from .study import cmd_study as run_study_command

    return run_study_command(args)


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that a run cleans up as on Ctrl-C."""


def _on_sigterm(signum, frame):
    raise Terminated()


def route_logged_warnings() -> None:
    """Warnings logged by hullvib modules print as ``hullvib: warning: ...`` (the handler is added once)."""
    import logging

    from . import progress

    log = logging.getLogger("hullvib")
    if any(getattr(h, "hullvib_warnings", False) for h in log.handlers):
        return

    class ToWarning(logging.Handler):
        hullvib_warnings = True

        def emit(self, record):
            progress.warning(record.getMessage())

    log.addHandler(ToWarning(logging.WARNING))
    log.propagate = False


def main(argv: list[str] | None = None) -> int:
    import signal

    from . import progress

    parser = _parser()
    args = parser.parse_args(argv)
    args.quiet = bool(getattr(args, "quiet", False) or args.quiet_all)
    if not args.command:
        parser.print_help()
        return 0
    if _OWN_PROCESS:          # before a command's case schema imports pydantic
        from . import kernel_cache
        from .case import use_validation_memo
        from .deferred_imports import defer_asyncio

        defer_asyncio()
        use_validation_memo(kernel_cache.folder())
    progress.configure(enabled=not args.quiet)
    route_logged_warnings()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if _main_thread() else None
    try:
        command = getattr(args, "handler", None) or {"run": cmd_run, "info": cmd_info, "mesh": cmd_mesh, "mac": cmd_mac, "render": cmd_render,
                   "animate": cmd_animate, "warmup": cmd_warmup,
                   "schema": cmd_schema}[args.command]
        return command(args)
    except InputError as exc:
        if not exc.file and getattr(args, "case", None):
            exc.file = args.case  # model errors (mechanism, singular K) belong to the case as a whole
        print(f"hullvib: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hullvib: interrupted (no results written)", file=sys.stderr)
        return 130
    except Terminated:
        print("hullvib: terminated (no results written)", file=sys.stderr)
        return 143
    except MemoryError:
        print("hullvib: error: out of memory: the model is too large for this machine with the chosen solver "
              "(try solver = \"cholmod\" or a coarser mesh)", file=sys.stderr)
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return 0


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def _say(args, *text):
    if not getattr(args, "quiet", False):
        print(*text)


def _output_folder(case, out: str | None) -> str:
    """The results folder a run will replace (checked, not created: see :mod:`hullvib.output_folder`)."""
    from .output_folder import check_target

    return check_target(out or os.path.join("results", case.name), key="--out")


def _start_up_own_process() -> None:
    """Before a command's numerical imports, in the ``hullvib`` command's own process only (not when
    :func:`main` is called from another program): numpy's optional submodules and the standard
    library's modules that only SciPy's test and docstring tools import deferred
    (:mod:`hullvib.deferred_imports`), the kernels of small models from the ahead-of-time library
    when ``hullvib warmup`` has built it (:func:`hullvib.compiled.use_library`), and, once numba is
    needed, its cached kernels loaded without its compiler registry
    (:func:`hullvib.kernel_cache.load_cached_kernels_without_refresh`)."""
    if not _OWN_PROCESS:
        return
    from . import compiled, kernel_cache
    from .deferred_imports import defer_numpy_submodules, defer_stdlib_modules
    from .kernel_cache import load_cached_kernels_without_refresh

    defer_stdlib_modules()
    defer_numpy_submodules()
    compiled.use_library(kernel_cache.folder())
    compiled.after_numba_import(load_cached_kernels_without_refresh)


def cmd_run(args) -> int:
    from .case import load_case

    t_start = time.perf_counter()
    case = load_case(args.case)
    out_arg = args.out or case.data["output"].get("folder")
    if args.out is None and out_arg is not None:
        out_arg = case.resolve("output.folder", out_arg)
    folder = _output_folder(case, out_arg)
    from .post_checks import check_post_tables

    check_post_tables(case)  # [ride], [[crew]], [shock] against the run's length, before computing
    _start_up_own_process()
    from .prepare import model_summary, prepare  # heavy imports only once the case file is valid
    from .warmup import compile_notice

    compile_notice(case.data["analysis"]["type"], quiet=args.quiet)

    kind = case.data["analysis"]["type"]
    prep = prepare(case)
    setup = None
    if kind == "transient":
        from .transient import build_transient_setup

        setup = build_transient_setup(prep)
    info = model_summary(prep)
    _say(args, f"{case.title}: {info['nodes']} nodes, {info['dofs']} DOFs ({info['free_dofs']} free), "
               f"mass {info['total_mass_kg']:.6g} kg")
    from . import progress
    from .output_folder import staged_folder

    if kind == "static":
        from .analyses.static import run_static
        from hullvib.post.report import format_static_lines, write_static_outputs

        result = run_static(prep)
        with staged_folder(folder) as staged:
            write_static_outputs(staged, result, time.perf_counter() - t_start)
        lines = format_static_lines(result)
    elif kind == "modal":
        from .analyses.modal import run_modal
        from hullvib.post.report import format_mode_table, write_modal_outputs

        result = run_modal(prep)
        with staged_folder(folder) as staged:
            write_modal_outputs(staged, result, time.perf_counter() - t_start)
        lines = [format_mode_table(result)]
        sc = result.summary.get("sturm_check")
        if sc is not None and sc.get("ok") is not True:
            progress.warning(sc["message"])
    else:
        from .transient import run_transient
        from hullvib.post.report import format_probe_lines, write_transient_outputs

        with progress.phase("time stepping", unit="steps") as bar:
            result = run_transient(prep, setup, progress=bar if progress.enabled() else None)
        with staged_folder(folder) as staged:  # the statistics are computed while figures are drawn
            stats = write_transient_outputs(staged, result, time.perf_counter() - t_start)
        lines = format_probe_lines(stats)
        if result.summary.get("method_reason"):
            lines.insert(0, result.summary["method_reason"])
    for line in lines:
        _say(args, line)
    timings = " ".join(f"{k} {v:.2f}s" for k, v in result.timings.items())
    _say(args, f"timings: {timings}; total {time.perf_counter() - t_start:.2f}s")
    _say(args, f"results in {os.path.relpath(folder)}")
    return 0


def cmd_info(args) -> int:
    import json

    from .case import load_case

    _start_up_own_process()
    from .prepare import model_summary, prepare

    case = load_case(args.case, require_analysis=False)
    from .warmup import compile_notice

    compile_notice("static", quiet=args.quiet)  # the assembly kernels
    prep = prepare(case)
    if case.data["analysis"]["type"] == "transient":
        from .transient import build_transient_setup

        build_transient_setup(prep)  # reports bad [motion], [terrain] and [[probes]] as `run` would
    info = model_summary(prep)
    if args.quiet:
        return 0
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    from hullvib.post.report import format_info

    from .model import mesh_report_lines

    print("\n".join([format_info(info)] + mesh_report_lines(info["mesh"])))
    return 0


def cmd_mesh(args) -> int:
    if args.model == "tracked-hull":
        from .vehicles.tracked_hull import DEFAULT_SIZE, write_tracked_hull_mesh

        out = args.out or "tracked_hull.msh"
        stats = write_tracked_hull_mesh(out, size=args.size or DEFAULT_SIZE)
    else:
        from .vehicles.ride18 import write_ride18_mesh

        out = args.out or "ride18.msh"
        stats = write_ride18_mesh(out)
    _say(args, f"wrote {out}: {stats['nodes']} nodes, {stats['elements']} elements")
    return 0


def cmd_mac(args) -> int:
    if os.path.splitext(args.results_b)[1].lower() in (".uff", ".unv"):
        from .interop import cmd_mac_test

        return cmd_mac_test(args)
    from hullvib.post.report import compare_modal_results

    text = compare_modal_results(args.results_a, args.results_b, args.out)
    _say(args, text)
    return 0


def cmd_render(args) -> int:
    try:
        import pyvista  # noqa: F401  (only this command draws with pyvista/VTK)
    except Exception as exc:  # ImportError, or a VTK/GL library that fails to load
        print(f"hullvib: error: render needs pyvista with a working VTK, and importing it failed "
              f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else 'no detail'}); every other "
              "command works without it", file=sys.stderr)
        return 1
    from hullvib.post.render import render_modes

    out = args.out or os.path.join(args.results, "modes.png")
    modes = _parse_modes(args.modes)
    views = [v.strip() for v in args.view.split(",")]
    bad = [v for v in views if v not in ("iso", "side", "front", "top")]
    if bad:
        raise InputError(f"unknown view '{bad[0]}' (use iso, side, front or top)", key="--view")
    render_modes(args.results, modes, out, scale=args.scale, view=views[0] if len(views) == 1 else views)
    _say(args, f"wrote {out}")
    return 0


def cmd_animate(args) -> int:
    from hullvib.post.animation import animate_results

    if not os.path.isdir(args.results):
        raise InputError("no such results folder", file=args.results)
    path = animate_results(args.results, fraction=args.scale, frames=args.frames, out=args.out)
    _say(args, f"wrote {os.path.relpath(path)}")
    return 0


def cmd_warmup(args) -> int:
    from .warmup import compile_notice, warmup

    compile_notice("warmup", quiet=args.quiet)
    _say(args, "compiling (or loading) every numerical kernel:")
    seconds = warmup(quiet=args.quiet)
    _say(args, f"kernels cached in {seconds:.1f} s")
    from .warmup import build_kernel_library

    _say(args, build_kernel_library())
    return 0


def cmd_schema(args) -> int:
    import json

    from .schema import json_schema, markdown_tables

    print(markdown_tables() if args.markdown else json.dumps(json_schema(), indent=2))
    return 0


def _parse_modes(text: str) -> list[int]:
    modes = []
    try:
        for part in text.split(","):
            if "-" in part:
                a, b = part.split("-")
                modes.extend(range(int(a), int(b) + 1))
            elif part.strip():
                modes.append(int(part))
    except ValueError:
        raise InputError(f"cannot read mode list '{text}' (use e.g. 1-6 or 1,3,7)", key="--modes") from None
    if not modes or min(modes) < 1:
        raise InputError(f"mode numbers start at 1, got '{text}'", key="--modes")
    return modes


def entry() -> None:
    """The ``hullvib`` command: :func:`main`, then the process leaves at once.

    Finalising the interpreter module by module (numba's dispatchers, LLVM, matplotlib) takes
    0.5-0.8 s once a run is over. By then every result is written and closed (each file through
    an atomic rename), so the streams are flushed and the process exits without it, unless a
    child process is still alive (the normal exit waits for it) or a profiler or tracer is
    attached (``python -m cProfile``, coverage: they write their reports at exit).

    It marks the process as the command's own, so that ``run`` and ``info`` start up faster
    (:func:`_start_up_own_process`), and defers ``asyncio`` past pydantic's import
    (:func:`hullvib.deferred_imports.defer_asyncio`)."""
    global _OWN_PROCESS
    _OWN_PROCESS = True
    code = main()
    if "logging" in sys.modules:  # only a run that imported logging can have handlers to close
        sys.modules["logging"].shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    # child processes exist only where multiprocessing was imported
    children = "multiprocessing" in sys.modules and sys.modules["multiprocessing"].active_children()
    if children or sys.getprofile() is not None or sys.gettrace() is not None:
        sys.exit(code)
    os._exit(code)


if __name__ == "__main__":
    entry()
