"""The compiled-kernel cache keyed by the package sources (hullvib.kernel_cache).

Reference: numba's documented cache behaviour ("Cache invalidation" in the numba manual: a
cached function is checked against its own source file only). A kernel that calls a function
of another file is shown to load stale from numba's own cache after that file changes, and to
be compiled again under the fingerprinted folder.
"""

import os
import subprocess
import sys
import textwrap

from hullvib import kernel_cache
from hullvib.kernel_cache import source_fingerprint

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SRC = os.path.join(REPO, "fem")

CALLEE = "from numba import njit\n\n\n@njit\ndef scale():\n    return {value}\n"
CALLER = textwrap.dedent("""
    from numba import njit
    from .callee import scale

    @njit(cache=True)
    def kernel(x):
        return scale() * x
""")
RUN = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[1])
    if sys.argv[2] == "keyed":
        sys.path.insert(0, sys.argv[3])
        import kernel_cache
        kernel_cache.configure([sys.argv[1] + "/pkg"])
    from pkg.caller import kernel
    print(kernel(1.0))
""")


def make_package(root, value):
    pkg = os.path.join(root, "pkg")
    os.makedirs(pkg, exist_ok=True)
    for name, text in (("__init__.py", ""), ("caller.py", CALLER)):
        with open(os.path.join(pkg, name), "w") as fh:
            fh.write(text)
    change_callee(root, value)
    return pkg


def change_callee(root, value):
    """Rewrite only the callee's file (the caller's file, which numba checks, stays as it was)."""
    with open(os.path.join(root, "pkg", "callee.py"), "w") as fh:
        fh.write(CALLEE.format(value=value))


def run(root, mode, cache):
    env = dict(os.environ, XDG_CACHE_HOME=cache)
    env.pop("NUMBA_CACHE_DIR", None)
    out = subprocess.run([sys.executable, "-c", RUN, root, mode, SRC], env=env, capture_output=True, text=True,
                         check=True)
    return float(out.stdout.split()[-1])


def test_fingerprint_follows_every_source(tmp_path):
    pkg = make_package(str(tmp_path), 2.0)
    before = source_fingerprint([pkg])
    assert source_fingerprint([pkg]) == before
    change_callee(str(tmp_path), 3.0)
    assert source_fingerprint([pkg]) != before


def test_a_changed_callee_is_compiled_again(tmp_path):
    for mode in ("numba", "keyed"):
        root = str(tmp_path / mode)
        cache = str(tmp_path / f"cache-{mode}")
        make_package(root, 2.0)
        assert run(root, mode, cache) == 2.0
        change_callee(root, 3.0)
        result = run(root, mode, cache)
        if mode == "numba":
            assert result == 2.0  # numba's own cache: the stale kernel (its file did not change)
        else:
            assert result == 3.0
            assert len([d for d in os.listdir(os.path.join(cache, "hullvib")) if d.startswith("numba-")]) == 2


KERNELS_FROM_THE_CACHE = textwrap.dedent("""
    import json, sys
    import numpy as np
    from hullvib.kernel_cache import load_cached_kernels_without_refresh
    patched = load_cached_kernels_without_refresh() if sys.argv[2] == "1" else False
    from numba import njit, prange

    @njit(cache=True)
    def serial(x):
        out = np.empty_like(x)          # NRT allocation
        for i in range(x.size):
            out[i] = np.sin(x[i]) + x[i] ** 2
        return out

    @njit(cache=True, parallel=True)
    def parallel(x):
        s = 0.0
        for i in prange(x.size):
            s += x[i] * x[i]
        return s

    x = np.linspace(0.0, 1.0, 1001)
    from numba.core.registry import cpu_target
    print(json.dumps({"patched": patched, "serial": serial(x).tolist(), "parallel": parallel(x),
                      "compiled": [len(serial.stats.cache_misses), len(parallel.stats.cache_misses)],
                      "full_registry": "numba.np.linalg" in sys.modules}))
""")


def test_cached_kernels_load_without_the_registry_and_compute_the_same(tmp_path):
    import json

    import numpy as np

    script = tmp_path / "kernels.py"
    script.write_text(KERNELS_FROM_THE_CACHE)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))

    def run(patch):
        done = subprocess.run([sys.executable, str(script), str(tmp_path), patch], capture_output=True, text=True,
                              env=env, timeout=300)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout.strip().splitlines()[-1])

    compiled = run("1")               # empty cache: compiled (a miss refreshes as numba does)
    assert compiled["patched"] and sum(compiled["compiled"]) >= 2
    loaded = run("1")                 # from the cache, the registry not loaded
    assert loaded["patched"] and loaded["compiled"] == [0, 0] and not loaded["full_registry"]
    plain = run("0")                  # numba's own path
    assert not plain["patched"] and plain["full_registry"]
    x = np.linspace(0.0, 1.0, 1001)
    # the independent reference: numpy's own evaluation of the same expressions
    for result in (compiled, loaded, plain):
        assert np.allclose(result["serial"], np.sin(x) + x ** 2, rtol=1e-15, atol=1e-15)
        assert abs(result["parallel"] - float(x @ x)) <= 1e-12 * float(x @ x)


def test_package_identity_changes_when_a_package_is_reinstalled(tmp_path, monkeypatch):
    package = tmp_path / "tiny_pkg_for_identity"
    package.mkdir()
    init = package / "__init__.py"
    init.write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    before = kernel_cache.package_identity("tiny_pkg_for_identity")
    os.utime(init, ns=(1_000_000_000, 1_000_000_000))       # a reinstall writes new files
    assert kernel_cache.package_identity("tiny_pkg_for_identity") != before
    assert kernel_cache.package_identity("no_such_package_here") == "no_such_package_here=absent"
