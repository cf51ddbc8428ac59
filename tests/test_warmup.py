"""The compile notice: one line on stderr when a kernel is compiled, none when it is loaded from the cache;
the warmup plan covers every analysis path with the shipped cases."""

from __future__ import annotations

import subprocess
import sys
import textwrap

from conftest import REPO
from hullvib import warmup

KERNEL_MODULE = textwrap.dedent("""
    from hullvib.compiled import njit

    @njit(cache=True)
    def twice(x):
        return 2.0 * x
""")

SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[1])
    from hullvib.warmup import compile_notice
    compile_notice("modal")
    import tiny_kernel
    assert tiny_kernel.twice(1.5) == 3.0
    assert tiny_kernel.twice(2.5) == 5.0      # same signature: no second compile
""")


def _run(folder):
    return subprocess.run([sys.executable, "-c", SCRIPT, str(folder)], capture_output=True, text=True, timeout=120)


def test_notice_once_on_compile_and_silent_on_cache_load(tmp_path):
    (tmp_path / "tiny_kernel.py").write_text(KERNEL_MODULE)
    first = _run(tmp_path)
    assert first.returncode == 0, first.stderr
    lines = [ln for ln in first.stderr.splitlines() if ln.startswith("hullvib:")]
    assert lines == [f"hullvib: compiling numerical kernels (first run only, ~{warmup.COMPILE_ESTIMATE_S['modal']} s; "
                     "`hullvib warmup` compiles them all)"]
    second = _run(tmp_path)                 # the machine code now comes from numba's cache
    assert second.returncode == 0, second.stderr
    assert "hullvib:" not in second.stderr


def test_notice_silent_with_quiet(tmp_path):
    # -q: nothing but warnings and errors, also when kernels are compiled
    (tmp_path / "tiny_kernel.py").write_text(KERNEL_MODULE)
    script = SCRIPT.replace('compile_notice("modal")', 'compile_notice("modal", quiet=True)')
    assert script != SCRIPT
    proc = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "hullvib:" not in proc.stderr


def test_warmup_plan_covers_every_analysis_path(tmp_path):
    runs = warmup.warmup_cases(str(REPO / "cases"), str(tmp_path / "coarse.msh"))
    analyses = [(d["analysis"].get("type", "transient"), d["analysis"].get("method")) for _, d, _ in runs]
    for kind, method in [("static", None), ("modal", None), ("modal", "subspace"), ("transient", "modal"),
                         ("transient", "craig-bampton")]:
        assert (kind, method) in analyses, (kind, method)
    # every run is short: a few steps of the transient cases
    for _, d, _ in runs:
        a = d["analysis"]
        if "duration" in a and "dt" in a:
            assert a["duration"] / a["dt"] <= 10
