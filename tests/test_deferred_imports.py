"""numpy's optional submodules deferred in the command's process: not executed by ``import
scipy.sparse``, and whole (the real module) on first use. Each check runs in a fresh interpreter,
since the deferral changes ``sys.modules``."""

import subprocess
import sys
import textwrap

import pytest


def _python(code: str) -> str:
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_scipy_import_does_not_execute_the_deferred_submodules():
    out = _python("""
        import sys
        from hullvib.deferred_imports import defer_numpy_submodules
        deferred = defer_numpy_submodules()
        import scipy.sparse, scipy.sparse.linalg, scipy.linalg
        import importlib.util
        from hullvib.deferred_imports import _DeferredModule
        lazy = [n for n in deferred
                if isinstance(sys.modules["numpy." + n], (importlib.util._LazyModule, _DeferredModule))]
        print(",".join(sorted(deferred)), "|", ",".join(sorted(lazy)), "|", "charset_normalizer" in sys.modules)
    """)
    deferred, lazy, charset = (part.strip() for part in out.split("|"))
    assert "f2py" in deferred.split(",") and "testing" in deferred.split(",")
    # still unexecuted after SciPy's import named every one of them
    assert lazy == deferred
    assert charset == "False"


@pytest.mark.parametrize("use, expected", [
    # each result worked out by hand from the module's documented behaviour
    ("int(numpy.ma.masked_array([1, 2, 3], mask=[0, 1, 0]).sum())", "4"),
    ("numpy.polynomial.polynomial.polyval(2.0, [1.0, 0.0, 3.0])", "13.0"),
    ("callable(numpy.f2py.run_main)", "True"),
    ("numpy.testing.assert_allclose(1.0, 1.0 + 1e-12) is None", "True"),
    ("numpy.char.upper('ab')", "AB"),
])
def test_a_deferred_submodule_works_on_first_use(use, expected):
    out = _python(f"""
        from hullvib.deferred_imports import defer_numpy_submodules
        defer_numpy_submodules()
        import scipy.sparse
        import numpy
        print({use})
    """)
    assert out.strip() == expected


def test_import_statements_after_deferral_get_the_real_module():
    out = _python("""
        from hullvib.deferred_imports import defer_numpy_submodules
        defer_numpy_submodules()
        import numpy
        from numpy.polynomial import legendre
        import numpy.ma as ma
        x, w = legendre.leggauss(2)       # Gauss points +-1/sqrt(3), weights 1
        print(round(float(abs(x[0]) * 3 ** 0.5), 12), float(w.sum()), ma is numpy.ma, int(ma.masked_array([4, 6]).sum()),
              type(ma).__name__)
    """)
    assert out.split() == ["1.0", "2.0", "True", "10", "module"]


def test_unique_leaves_masked_arrays_unloaded_and_they_work_after():
    # np.unique asks np.ma.is_masked of its input (numpy 2.4); the expected values by hand
    out = _python("""
        import sys
        from hullvib.deferred_imports import defer_numpy_submodules
        defer_numpy_submodules()
        import scipy.sparse
        import numpy as np
        u = np.unique(np.array([3, 1, 3, 2]))
        before = "numpy.ma.core" in sys.modules
        m = np.ma.masked_array([2, 5, 2, 7], mask=[0, 1, 0, 0])
        print(u.tolist(), before, np.ma.is_masked(m), np.ma.is_masked(np.ones(2)),
              np.unique(m).compressed().tolist(), type(np.ma).__name__)
    """)
    assert out.strip() == "[1, 2, 3] False True False [2, 7] module"


def test_masked_array_core_imported_directly_is_seen_by_the_stand_in():
    out = _python("""
        from hullvib.deferred_imports import defer_numpy_submodules
        defer_numpy_submodules()
        import numpy as np
        from numpy.ma.core import masked_array, is_masked
        m = masked_array([1.0, 2.0], mask=[1, 0])
        print(np.ma.__dict__.get("is_masked") is not is_masked, np.ma.is_masked(m), int(np.unique(m).count()))
    """)
    # the stand-in answers for the real function: True (one masked entry), one unmasked unique value
    assert out.split() == ["True", "True", "1"]


def test_already_imported_submodules_are_left_alone():
    out = _python("""
        import numpy.ma
        from hullvib.deferred_imports import defer_numpy_submodules
        print("ma" in defer_numpy_submodules())
    """)
    assert out.strip() == "False"


def test_pydantic_import_leaves_asyncio_deferred_and_asyncio_then_works_whole():
    out = _python("""
        import sys
        from hullvib.deferred_imports import defer_asyncio
        installed = defer_asyncio()
        from pydantic import BaseModel
        import hullvib.schema
        before = "asyncio.base_events" in sys.modules or "ssl" in sys.modules
        import asyncio

        async def triple(x):
            await asyncio.sleep(0)
            return 3 * x

        value = asyncio.run(triple(7))                      # 21, by hand
        import asyncio.subprocess                           # a submodule after the real load
        from asyncio import Queue
        print(installed, before, value, asyncio.coroutines.iscoroutinefunction(triple),
              asyncio.subprocess.PIPE == -1, Queue.__module__, type(asyncio) is type(sys))
    """)
    assert out.split() == ["True", "False", "21", "True", "True", "asyncio.queues", "True"]


def test_asyncio_already_imported_is_left_alone():
    out = _python("""
        import asyncio, sys
        from hullvib.deferred_imports import defer_asyncio
        print(defer_asyncio(), sys.modules["asyncio"] is asyncio)
    """)
    assert out.split() == ["False", "True"]


def test_scipy_import_leaves_the_deferred_stdlib_modules_unexecuted_and_they_work_after():
    out = _python("""
        import sys
        from hullvib.deferred_imports import defer_stdlib_modules, _DeferredModule
        deferred = defer_stdlib_modules()
        import scipy.sparse, scipy.sparse.linalg
        unexecuted = [n for n in deferred if isinstance(sys.modules[n], _DeferredModule)]
        import subprocess
        done = subprocess.run([sys.executable, "-c", "print(6 * 7)"], capture_output=True, text=True)
        import pydoc
        print(",".join(sorted(deferred)), "|", ",".join(sorted(unexecuted)), "|", done.stdout.strip(),
              pydoc.getdoc(len) == len.__doc__.strip(), type(subprocess).__name__, sys.modules["subprocess"] is subprocess)
    """)
    deferred, unexecuted, rest = (part.strip() for part in out.split("|"))
    assert deferred == "pydoc,subprocess"
    assert unexecuted == deferred                 # SciPy's `import subprocess` and `import pydoc` ran neither
    # 42 by hand; pydoc's docstring of a builtin is its __doc__ without surrounding whitespace
    assert rest.split() == ["42", "True", "module", "True"]


def test_from_import_of_a_deferred_stdlib_module_runs_it():
    out = _python("""
        from hullvib.deferred_imports import defer_stdlib_modules
        defer_stdlib_modules()
        from subprocess import PIPE, DEVNULL
        print(PIPE, DEVNULL)
    """)
    assert out.split() == ["-1", "-3"]          # the documented values of subprocess.PIPE and DEVNULL
