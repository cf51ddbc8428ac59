"""Kernels through ``hullvib.compiled``: numba imported only when a kernel first needs it, and the
ahead-of-time library (numba.pycc) giving what numba's own machine code gives.

References: numpy expressions of the same arithmetic written in the tests, numba's own ``typeof``
for the argument types, and (a cross-check between the two compiled paths) the stiffness matrix
and frequencies of the same model through numba's kernels.
"""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from conftest import REPO
from hullvib import compiled

KERNELS = textwrap.dedent("""
    import numpy as np
    from hullvib import compiled
    from hullvib.compiled import njit

    @njit(cache=True, inline="always")
    def _weight(i):
        return 1.0 + 0.5 * i

    @njit(cache=True)
    def _square(v):
        return v * v

    @njit(cache=True, parallel=True)
    def weighted_squares(x, out):
        for i in compiled.prange(x.shape[0]):
            out[i] = _weight(i) * _square(x[i])

    @njit(cache=True)
    def column_sums(A):
        s = np.zeros(A.shape[1])
        for i in range(A.shape[0]):
            for j in range(A.shape[1]):
                s[j] += A[i, j]
        return s
""")


def _python(code: str, *args, env=None):
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(code), *map(str, args)], capture_output=True,
                          text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_declaring_and_importing_kernels_does_not_import_numba():
    out = _python("""
        import sys
        import hullvib.prepare, hullvib.analyses.eigen, hullvib.transient, hullvib.linalg
        import hullvib.elements.tria, hullvib.analyses.newmark_core, hullvib.post.iir, hullvib.post.float_text
        print("numba" in sys.modules, "llvmlite" in sys.modules)
    """)
    assert out.split() == ["False", "False"]


def test_kernels_through_numba_call_each_other_inline_and_run_parallel_loops(tmp_path):
    (tmp_path / "tiny_kernels.py").write_text(KERNELS)
    sys.path.insert(0, str(tmp_path))
    try:
        import tiny_kernels as tk
        x = np.linspace(-2.0, 3.0, 1001)
        out = np.empty_like(x)
        tk.weighted_squares(x, out)
        # numpy reference of the same arithmetic
        np.testing.assert_array_equal(out, (1.0 + 0.5 * np.arange(x.size)) * (x * x))
        A = np.arange(12.0).reshape(4, 3)
        np.testing.assert_array_equal(tk.column_sums(A), A.sum(axis=0))
        assert tk.weighted_squares.dispatcher.signatures      # numba's dispatcher, reached through the kernel
        assert pickle.loads(pickle.dumps(tk.column_sums)) is tk.column_sums
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop("tiny_kernels", None)


@pytest.mark.parametrize("value", [
    np.zeros(3), np.zeros((2, 3)), np.zeros((2, 3), order="F"), np.zeros((4, 6))[::2, ::3],
    np.zeros((3, 2, 2), dtype=np.int64), np.zeros(5, dtype=np.int32), np.zeros(2, dtype=bool),
    np.frombuffer(b"\0" * 16), 3, 2.5, True, np.float64(1.0), np.int32(2), np.int64(7), np.bool_(False),
])
def test_argument_codes_name_numba_types(value):
    import numba

    assert compiled._type_code(value) == compiled._numba_type_code(numba.typeof(value))


def test_argument_codes_leave_out_what_the_library_cannot_take():
    assert compiled._type_code(None) is None
    assert compiled._type_code((1, 2)) is None
    assert compiled._type_code("text") is None


BUILD = """
    import sys
    sys.path.insert(0, sys.argv[1])
    import numpy as np
    import tiny_kernels as tk
    from hullvib import compiled
    x = np.linspace(0.0, 1.0, 7)
    tk.weighted_squares(x, np.empty_like(x))
    tk.column_sums(np.ones((3, 2)))
    print(compiled.build_library(sys.argv[2]))
"""

USE = """
    import sys
    sys.path.insert(0, sys.argv[1])
    import numpy as np
    from hullvib import compiled
    print(compiled.use_library(sys.argv[2]))
    import tiny_kernels as tk
    x = np.linspace(-2.0, 3.0, 1001)
    out = np.empty_like(x)
    tk.weighted_squares(x, out)
    ok = bool(np.array_equal(out, (1.0 + 0.5 * np.arange(x.size)) * (x * x)))
    A = np.arange(12.0).reshape(4, 3)
    ok = ok and bool(np.array_equal(tk.column_sums(A), A.sum(axis=0)))
    print(ok, "numba" in sys.modules)
    # types the library was not built for go to numba, which compiles them
    A32 = np.arange(12.0, dtype=np.float32).reshape(4, 3)
    print(bool(np.array_equal(tk.column_sums(A32), A.sum(axis=0))), "numba" in sys.modules)
    compiled.allow_library_for(compiled.LIBRARY_MAX_DOFS + 1)     # a large model: numba's kernels
    print(compiled.library_in_use())
"""


def test_library_gives_numbas_results_without_numba_and_falls_back_for_other_types(tmp_path):
    (tmp_path / "tiny_kernels.py").write_text(KERNELS)
    library = tmp_path / "library"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    built = _python(BUILD, tmp_path, library, env=env)
    assert "'kernels': 2" in built and "'functions': 2" in built and "up_to_date" not in built
    assert "'up_to_date': True" in _python(BUILD, tmp_path, library, env=env)     # the same kernels again
    lines = _python(USE, tmp_path, library, env=env).split("\n")
    assert lines[0] == "True"
    assert lines[1] == "True False"          # right results, numba never imported
    assert lines[2] == "True True"           # float32: numba compiled it
    assert lines[3] == "False"


def test_library_built_for_another_numpy_or_processor_is_not_used(tmp_path):
    (tmp_path / "tiny_kernels.py").write_text(KERNELS)
    library = tmp_path / "library"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    _python(BUILD, tmp_path, library, env=env)
    manifest = library / compiled.MANIFEST_NAME
    data = json.loads(manifest.read_text())
    for key, other in (("numpy", "0.0.1"), ("cpu", "another processor")):
        changed = json.loads(json.dumps(data))
        changed["versions"][key] = other
        manifest.write_text(json.dumps(changed))
        assert _python(USE, tmp_path, library, env=env).split("\n")[0] == "False"
    manifest.write_text(json.dumps(data))
    assert _python(USE, tmp_path, library, env=env).split("\n")[0] == "True"
    assert not compiled.use_library(str(tmp_path / "nothing here"))


RUN = """
    import json, sys
    import numpy as np
    import hullvib.cli as cli
    from hullvib import compiled
    cli._OWN_PROCESS = sys.argv[1] == "library"
    assert cli.main(["run", sys.argv[2], "--out", sys.argv[3], "--quiet"]) == 0
    from hullvib.case import load_case
    from hullvib.prepare import prepare
    prep = prepare(load_case(sys.argv[2]))
    np.save(sys.argv[3] + "/K.npy", prep.K.toarray())
    print(compiled.library_in_use(), "numba" in sys.modules)
"""


def test_modal_run_on_the_library_matches_numbas_kernels(tmp_path):
    """Cross-check of the two compiled paths on a shipped case, run by its command line in a fresh
    process; needs the library that ``hullvib warmup`` builds (the test command runs it first)."""
    folder = os.environ.get("NUMBA_CACHE_DIR")
    if not folder or not os.path.isfile(compiled.library_paths(folder)[1]):
        pytest.skip("no ahead-of-time library: `hullvib warmup` builds it")
    case = REPO / "cases" / "examples" / "plate_modal.toml"
    out = {}
    for path in ("library", "numba"):
        folder_out = tmp_path / path
        folder_out.mkdir()
        out[path] = _python(RUN, path, case, folder_out).split()
    assert out["library"] == ["True", "False"]
    assert out["numba"] == ["False", "True"]
    K_lib, K_jit = (np.load(tmp_path / p / "K.npy") for p in ("library", "numba"))
    # same source, same LLVM optimisation and no fast-math: equal to rounding
    np.testing.assert_allclose(K_lib, K_jit, rtol=0, atol=1e-13 * np.abs(K_jit).max())
    f_lib, f_jit = (np.loadtxt(tmp_path / p / "modes.csv", delimiter=",", skiprows=1, usecols=1)
                    for p in ("library", "numba"))
    np.testing.assert_allclose(f_lib, f_jit, rtol=1e-9)
