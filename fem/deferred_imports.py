"""numpy's optional submodules loaded on first use in the ``hullvib`` command's process.

numpy loads ``f2py``, ``testing``, ``ma``, ``polynomial`` and a few others only when one of them
is first named (``numpy.__getattr__``, NEP 52). SciPy's vendored array-API layer (SciPy 1.17,
``scipy._lib.array_api_compat.numpy``) copies numpy's namespace at import with ``hasattr`` over
``dir(numpy)``, which names each of them: ``import scipy.sparse`` then also imports the Fortran
wrapper generator, the test tools with ``unittest``, masked arrays, and through ``f2py`` the
``charset_normalizer`` package where it is installed. Measured on this project's 2-core machine:
``import scipy.sparse`` after numpy, 0.23 s, and 0.08 s with those submodules deferred.

:func:`defer_numpy_submodules` puts a :class:`importlib.util.LazyLoader` module for each in
``sys.modules`` and on the ``numpy`` package: naming one costs nothing, and the first attribute
read executes the real module in place, so code that uses them sees no difference. Only the
command line calls it; ``import hullvib`` leaves the caller's process as it is.

``numpy.ma`` is a :class:`_DeferredModule` holding one name of its own: ``np.unique`` (numpy 2.4)
asks ``np.ma.is_masked(ar)`` of every array, which would execute the masked-array package (12-15 ms
with the signature parsing it does at import, on this project's 2-core machine). Until
``numpy.ma.core`` has run no masked array can exist, so the answer is False; once it has run, the
question goes to its ``is_masked``. Any other name read runs the real package, which replaces the
stand-in with the real function.

:func:`defer_asyncio` does the same for the ``asyncio`` package, which pydantic's import would
otherwise load whole for one question about coroutine functions.

:func:`defer_stdlib_modules` defers the standard-library modules that SciPy's import statements name
for its test and docstring tools alone (``subprocess`` in ``scipy._lib._testutils``, ``pydoc`` in
``scipy._lib._docscrape``): each is a :class:`_DeferredModule` whose code runs on the first name read
from it. An import statement reads only ``__spec__``, which the deferred module holds, so
``import subprocess`` binds it without running it; :class:`importlib.util.LazyLoader` would run it
there.
"""

from __future__ import annotations

import importlib.util
import os
import sys

DEFERRED_NUMPY_SUBMODULES = ("f2py", "testing", "ma", "polynomial", "ctypeslib", "rec", "char", "strings")

#: standard-library modules that ``import scipy.sparse`` imports but no hullvib run uses (SciPy 1.17);
#: 10-12 ms of a run's start-up on this project's 2-core machine
DEFERRED_STDLIB_MODULES = ("subprocess", "pydoc")


def defer_numpy_submodules(names=DEFERRED_NUMPY_SUBMODULES) -> list[str]:
    """Make each ``numpy.<name>`` not yet imported a lazily executed module; returns the names deferred."""
    import numpy

    deferred = []
    for name in names:
        full = f"numpy.{name}"
        if full in sys.modules or name in vars(numpy):
            continue
        try:
            spec = importlib.util.find_spec(full)
        except (ImportError, ValueError):
            continue
        if spec is None or spec.loader is None:
            continue
        stand_ins = _STAND_INS.get(name)
        if stand_ins and spec.submodule_search_locations:
            module = _deferred_module(full, spec)   # runs on the first name it does not hold
            vars(module).update(stand_ins)
        else:
            loader = importlib.util.LazyLoader(spec.loader)
            spec.loader = loader
            module = importlib.util.module_from_spec(spec)
            loader.exec_module(module)      # registers the deferred execution; runs nothing yet
        sys.modules[full] = module
        setattr(numpy, name, module)        # found as an attribute: numpy.__getattr__ is not called
        deferred.append(name)
    return deferred


def _is_masked_before_numpy_ma(x) -> bool:
    """``numpy.ma.is_masked`` while the masked-array package has not run: no masked array exists
    before ``numpy.ma.core`` has been executed; after that, its own answer."""
    core = sys.modules.get("numpy.ma.core")
    return False if core is None else bool(core.is_masked(x))


def _deferred_module(name: str, spec) -> "_DeferredModule":
    """A :class:`_DeferredModule` for the module or package ``name`` found as ``spec`` (a package's
    submodules import through its ``__path__`` without running it)."""
    module = _DeferredModule(name)
    module.__spec__ = spec
    module.__file__ = spec.origin
    module.__loader__ = spec.loader
    if spec.submodule_search_locations is not None:
        module.__path__ = list(spec.submodule_search_locations)
        module.__package__ = name
    else:
        module.__package__ = spec.parent
    return module


#: names a deferred package answers without running (numpy's own code reads them on hot paths)
_STAND_INS = {"ma": {"is_masked": _is_masked_before_numpy_ma}}


def defer_stdlib_modules(names=DEFERRED_STDLIB_MODULES) -> list[str]:
    """Make each plain module of ``names`` not yet imported a :class:`_DeferredModule`; returns the
    names deferred."""
    deferred = []
    for name in names:
        if name in sys.modules:
            continue
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            continue
        if spec is None or spec.loader is None or spec.submodule_search_locations is not None:
            continue  # packages keep their usual import
        sys.modules[name] = _deferred_module(name, spec)
        deferred.append(name)
    return deferred


class _DeferredModule(type(sys)):
    """A module or package whose code runs, into this same object, when a name it does not yet hold
    is first read (what it was made with, ``__spec__``, ``__file__``, ``__path__``, and the
    submodules already in it do not count)."""

    def __getattr__(self, name):
        spec = self.__dict__["__spec__"]
        self.__class__ = type(sys)            # plain module from here on
        spec.loader.exec_module(self)         # the module's code (a package's ``__init__``) in this namespace
        return getattr(self, name)


def defer_asyncio() -> bool:
    """Load ``asyncio.coroutines`` alone and defer the rest of ``asyncio`` until first used.

    ``typing_extensions.deprecated`` (which pydantic-core applies at import) runs ``import
    asyncio.coroutines`` to ask whether a function is a coroutine function; on Python 3.11 the
    ``asyncio`` package then imports its event loops with ``ssl``, ``socket`` and
    ``concurrent.futures``: 60-70 ms of ``from pydantic import BaseModel`` (0.15-0.17 s, 0.09 s with
    the deferral, on this project's 2-core machine). Here ``asyncio.coroutines`` (which imports no
    other part of ``asyncio``) is executed alone and ``asyncio`` is a :class:`_DeferredModule`
    holding it: any other name read from ``asyncio``, or ``import asyncio`` followed by its use,
    runs the real package in place. Returns whether the deferral was installed (not when ``asyncio``
    is already imported, or its ``coroutines`` has relative imports in this Python)."""
    if "asyncio" in sys.modules or "asyncio.coroutines" in sys.modules:
        return False
    try:
        spec = importlib.util.find_spec("asyncio")
        locations = list(spec.submodule_search_locations or [])
        path = os.path.join(locations[0], "coroutines.py")
        with open(path, encoding="utf-8") as fh:
            source = fh.read()
    except (ImportError, ValueError, AttributeError, IndexError, OSError):
        return False
    if "from ." in source or "import asyncio" in source:
        return False
    package = _deferred_module("asyncio", spec)
    sub_spec = importlib.util.spec_from_file_location("asyncio.coroutines", path)
    coroutines = importlib.util.module_from_spec(sub_spec)
    sys.modules["asyncio"] = package
    sys.modules["asyncio.coroutines"] = coroutines
    try:
        sub_spec.loader.exec_module(coroutines)
    except Exception:
        del sys.modules["asyncio"], sys.modules["asyncio.coroutines"]
        return False
    package.coroutines = coroutines
    return True
