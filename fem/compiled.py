"""Compiled kernels: numba's just-in-time machine code, or an ahead-of-time library for small models.

Every kernel of the package is declared with :func:`njit` (numba's options: ``cache``, ``parallel``,
``inline``) and parallel loops are written ``compiled.prange``. Declaring a kernel does not import
numba. A call from Python goes to

* the **ahead-of-time library**, when one is in use (:func:`use_library`, the command line's own
  process) and holds this kernel for the types of the call's arguments: a plain extension module
  compiled by ``hullvib warmup`` with ``numba.pycc`` (numba documentation, "Compiling code ahead of
  time"), which needs neither numba nor LLVM at run time. Loading it takes under a millisecond,
  against 0.25-0.45 s for importing numba and loading its cached kernels (2-core machine). Its
  kernels run serially, so :func:`allow_library_for` sets it aside for models above
  :data:`LIBRARY_MAX_DOFS`, whose parallel assembly saves more than numba's start-up costs;
* otherwise numba's dispatcher (made on first use, machine code from numba's cache of
  :mod:`hullvib.kernel_cache`), which compiles what it has not seen.

Inside compiled code a kernel calls another one as numba's dispatcher: numba types a kernel through
its ``_numba_type_``. Both paths compile the same Python source with the same LLVM optimisation
level and without fast-math, so their results agree; the tests compare them.

The library is built by :func:`build_library` from the signatures that the warmup's runs
called from Python, into the fingerprinted cache folder (a changed source gives a new folder, so
a library is never stale); a manifest beside it lists each kernel's exported functions with their
argument types and what it was built for (Python, numpy, the installed numba and llvmlite, the
processor), and a library built for anything else is not used.
"""

from __future__ import annotations

import functools
import importlib.machinery
import importlib.util
import json
import os
import sys

import numpy as np

#: models with more DOFs take numba's parallel kernels, not the (serial) library's. Measured on the
#: tracked hull (2 cores): at 146k DOFs the library's serial assembly took 0.20-0.44 s against
#: 0.48-0.74 s for numba's, loading included; at 1M DOFs 2.0-3.4 s against 1.6 s. From 100,000 rows
#: the block products of the eigensolver run in parallel too (``linalg.PARALLEL_PRODUCT_MIN_ROWS``)
LIBRARY_MAX_DOFS = 100_000

#: file names of the library and its manifest in the kernel cache folder
LIBRARY_NAME = "hullvib_kernels"
MANIFEST_NAME = LIBRARY_NAME + ".json"

#: numba options a library function can honour (``parallel`` runs serially there)
_LIBRARY_OPTIONS = {"cache", "parallel", "inline"}

_kernels: dict[str, "Kernel"] = {}
_after_numba: list = []
_state: dict = {"numba": None, "library": None, "allowed": True}


def _numba():
    """numba, imported on first need; the hooks of :func:`after_numba_import` run then."""
    numba = _state["numba"]
    if numba is None:
        import numba

        _state["numba"] = numba
        while _after_numba:
            _after_numba.pop(0)()
    return numba


def after_numba_import(hook) -> None:
    """Run ``hook()`` once numba is imported: now if it already is, else when a kernel first needs it."""
    if _state["numba"] is not None or "numba" in sys.modules:
        _numba()
        hook()
    else:
        _after_numba.append(hook)


def __getattr__(name):
    if name == "prange":   # read by numba when it compiles a kernel (``compiled.prange``)
        return _numba().prange
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def get_num_threads() -> int:
    """numba's thread count for parallel kernels."""
    return _numba().get_num_threads()


def _type_code(value):
    """The library's name of the numba type of an argument (dtype, dimensions, layout, writable),
    or None for a type the library does not export. 0.2 microseconds for an array (from a cache
    of the codes seen, keyed by dtype, dimensions and the flags' bits)."""
    if type(value) is np.ndarray:
        key = (value.dtype, value.ndim, value.flags.num)
        code = _array_codes.get(key)
        if code is None:
            code = _array_codes[key] = _array_code(value)
        return code
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int64"
    if isinstance(value, float):
        return "float64"
    if isinstance(value, np.generic):
        return value.dtype.name if isinstance(value, (np.number, np.bool_)) else None
    return None


def _array_code(value: np.ndarray):
    flags = value.flags
    if not flags.aligned:
        return None
    layout = "C" if flags.c_contiguous else ("F" if flags.f_contiguous else "A")
    return f"{value.dtype.name}[{value.ndim}{layout}{'' if flags.writeable else 'r'}]"


_array_codes: dict = {}


def _numba_type_code(t):
    """:func:`_type_code` of a numba type, or None."""
    numba = _numba()
    types = numba.core.types
    if isinstance(t, types.Array):
        if not t.aligned or t.layout not in ("C", "F", "A"):
            return None
        return f"{t.dtype}[{t.ndim}{t.layout}{'' if t.mutable else 'r'}]"
    if isinstance(t, (types.Boolean, types.Integer, types.Float)):
        return str(t)
    return None


class Kernel:
    """A compiled kernel: the Python function, its numba options, and where its calls go."""

    def __init__(self, py_func, options: dict):
        functools.update_wrapper(self, py_func)
        self.py_func = py_func
        #: numba's options (read by numba's inlining pass under this name)
        self.targetoptions = dict(options)
        self.key = f"{py_func.__module__}:{py_func.__qualname__}"
        self._dispatcher = None
        #: called from Python in this process (the warmup's library takes these)
        self.called = False
        self._library = None      # {argument codes: function} of the library in use, or None

    @property
    def dispatcher(self):
        """numba's dispatcher for this kernel (imports numba)."""
        if self._dispatcher is None:
            self._dispatcher = _numba().njit(**self.targetoptions)(self.py_func)
        return self._dispatcher

    @property
    def _numba_type_(self):
        return self.dispatcher._numba_type_

    def __call__(self, *args, **kwargs):
        self.called = True
        library = self._library
        if library is not None and _state["allowed"] and not kwargs:
            function = library.get(tuple(_type_code(a) for a in args))
            if function is not None:
                return function(*args)
        return self.dispatcher(*args, **kwargs)

    def __getattr__(self, name):  # signatures, overloads, ... of numba's dispatcher (public names only)
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self.dispatcher, name)

    def __reduce__(self):
        return (_kernel, (self.key,))

    def __repr__(self) -> str:
        return f"<hullvib kernel {self.key}>"


def _kernel(key: str) -> Kernel:
    module, _ = key.split(":", 1)
    importlib.import_module(module)
    return _kernels[key]


def njit(function=None, **options):
    """Declare a kernel: ``@njit(cache=True, parallel=True)`` as numba's ``njit``, without importing
    numba until the kernel first runs through numba."""
    def declare(py_func):
        kernel = Kernel(py_func, options)
        _kernels[kernel.key] = kernel
        library = _state["library"]
        if library is not None:
            kernel._library = library.get(kernel.key)
        return kernel

    return declare(function) if callable(function) else declare


# ---------------------------------------------------------------------------- the library

def _versions() -> dict:
    """What a library is built for: Python, numpy, the installed numba and llvmlite, the extension
    suffix and the processor (its machine code is for the host processor)."""
    from .kernel_cache import cpu_identity, package_identity

    return {"python": sys.version.split()[0], "numpy": np.__version__,
            "numba": package_identity("numba", "llvmlite"), "cpu": cpu_identity(),
            "suffix": importlib.machinery.EXTENSION_SUFFIXES[0]}


def library_paths(folder: str) -> tuple[str, str]:
    """(extension module, manifest) of the library in ``folder``."""
    return (os.path.join(folder, LIBRARY_NAME + importlib.machinery.EXTENSION_SUFFIXES[0]),
            os.path.join(folder, MANIFEST_NAME))


def use_library(folder: str | None) -> bool:
    """Send kernel calls to the library in ``folder`` when it is there and was built for this Python,
    numpy, numba and processor (:func:`_versions`); returns whether it is in use."""
    if not folder:
        return False
    so_path, manifest_path = library_paths(folder)
    try:
        with open(manifest_path, encoding="utf-8") as fh:
            manifest = json.load(fh)
    except (OSError, ValueError):
        return False
    if manifest.get("versions") != _versions() or not os.path.isfile(so_path):
        return False
    try:
        spec = importlib.util.spec_from_file_location(LIBRARY_NAME, so_path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    except Exception:  # a damaged or foreign file: numba's path stays
        return False
    library = {}
    for key, entries in manifest.get("kernels", {}).items():
        table = {}
        for entry in entries:
            function = getattr(module, entry["export"], None)
            if function is not None:
                table[tuple(entry["args"])] = function
        library[key] = table
    _state["library"] = library
    for key, kernel in _kernels.items():
        kernel._library = library.get(key)
    return True


def library_in_use() -> bool:
    """Whether kernel calls go to the library (one is in use and the model is small enough)."""
    return _state["library"] is not None and _state["allowed"]


def allow_library_for(n_dofs: int) -> bool:
    """Use the (serial) library only for models of at most :data:`LIBRARY_MAX_DOFS` DOFs; returns
    whether it is used."""
    _state["allowed"] = int(n_dofs) <= LIBRARY_MAX_DOFS
    return library_in_use()


def _library_holds(so_path: str, manifest_path: str, kernels: dict) -> bool:
    """Whether the library in place was built for this machine's versions with these kernels and
    argument types (then a new build would give the same library)."""
    try:
        with open(manifest_path, encoding="utf-8") as fh:
            old = json.load(fh)
    except (OSError, ValueError):
        return False

    def signatures(table):
        return {key: sorted(tuple(e["args"]) for e in entries) for key, entries in table.items()}

    return (os.path.isfile(so_path) and old.get("versions") == _versions()
            and signatures(old.get("kernels", {})) == signatures(kernels))


def build_library(folder: str, selected=None) -> dict:
    """Compile, with ``numba.pycc``, every signature numba has compiled in this process for the
    kernels called from Python (or for ``selected``, a list of kernels) into the library of
    ``folder``; returns ``{"kernels": k, "functions": f, "skipped": [...]}`` (with ``"up_to_date":
    True`` where the library in place already holds exactly these, and nothing was compiled).

    Needs a C compiler and linker (``cc``) beside numba; raises ``RuntimeError`` without them. The
    files are written under temporary names and renamed into place, the manifest last."""
    numba = _numba()
    import shutil
    import tempfile

    import warnings

    with warnings.catch_warnings():
        # numba.pycc is pending deprecation (numba 0.57): without it, the runs keep numba's path
        warnings.simplefilter("ignore")
        try:
            from numba.pycc import CC
        except ImportError as exc:
            raise RuntimeError(f"the ahead-of-time library was not built (numba.pycc: {exc})") from None

    chosen = list(selected) if selected is not None else [k for k in _kernels.values() if k.called]
    cc = CC(LIBRARY_NAME)
    cc.verbose = False
    import llvmlite.binding as llvm

    cc.target_cpu = numba.core.config.CPU_NAME or llvm.get_host_cpu_name()
    manifest = {"versions": None, "kernels": {}}
    skipped, count = [], 0
    for kernel in sorted(chosen, key=lambda k: k.key):
        if set(kernel.targetoptions) - _LIBRARY_OPTIONS or kernel._dispatcher is None:
            skipped.append(kernel.key)
            continue
        entries = []
        for args, cres in kernel._dispatcher.overloads.items():
            codes = [_numba_type_code(t) for t in args]
            if None in codes:
                continue
            name = f"k{count}"
            count += 1
            cc.export(name, cres.signature)(kernel.py_func)
            entries.append({"export": name, "args": codes})
        if entries:
            manifest["kernels"][kernel.key] = entries
        else:
            skipped.append(kernel.key)
    if not count:
        return {"kernels": 0, "functions": 0, "skipped": skipped}
    os.makedirs(folder, exist_ok=True)
    so_path, manifest_path = library_paths(folder)
    if _library_holds(so_path, manifest_path, manifest["kernels"]):
        return {"kernels": len(manifest["kernels"]), "functions": count, "skipped": skipped, "up_to_date": True}
    with tempfile.TemporaryDirectory(prefix="hullvib-pycc-", dir=folder) as build:
        cc.output_dir = build
        cc.output_file = os.path.basename(so_path)
        try:
            cc.compile()
        except Exception as exc:  # no compiler, or the linker failed
            raise RuntimeError(f"the ahead-of-time library was not built ({type(exc).__name__}: {exc})") from None
        manifest["versions"] = _versions()
        if os.path.exists(manifest_path):
            os.remove(manifest_path)             # no manifest ever names a library it was not built with
        shutil.move(os.path.join(build, cc.output_file), so_path + ".new")
        os.replace(so_path + ".new", so_path)
        with open(manifest_path + ".new", "w", encoding="utf-8") as fh:
            json.dump(manifest, fh, indent=1)
        os.replace(manifest_path + ".new", manifest_path)
    return {"kernels": len(manifest["kernels"]), "functions": count, "skipped": skipped}


__all__ = ["LIBRARY_MAX_DOFS", "Kernel", "after_numba_import", "allow_library_for", "build_library",
           "get_num_threads", "library_in_use", "njit", "use_library"]
