"""``method = "auto"`` (transient): takes the exact direct path, says why in one line, and falls back
to SuperLU when PARDISO and cholespy are absent.

Declared cross-check: ``auto`` must give the histories of ``method = "direct"`` (the direct path is
checked against independent integrators in test_newmark.py); the SuperLU fallback must agree with
the Cholesky run to round-off (1e-9 of each history's peak, the baseline-invariance tolerance).
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from conftest import BICYCLE
from hullvib import api
from hullvib.analyses import transient_choice


def _run(method: str):
    tables = tomllib.loads(BICYCLE)
    tables["analysis"]["method"] = method
    tables["analysis"]["duration"] = 0.05
    return api.run_case(tables)


@pytest.fixture(scope="module")
def direct():
    return _run("direct")


def test_auto_is_the_direct_path_with_its_reason(direct):
    auto = _run("auto")
    assert auto.summary["method"] == "direct"
    reason = auto.summary["method_reason"]
    assert reason.startswith("method auto: direct Newmark") and "\n" not in reason
    assert "method_reason" not in direct.summary
    # the linear path's PARDISO solves run on both cores without MKL's reproducibility mode, so two
    # runs may differ at rounding level (1e-12 of each history's peak: a stable recurrence of ~30
    # steps, each solve accurate to ~1e-14 relative to its largest entry)
    for name, x in direct.columns.items():
        peak = np.abs(x).max()
        np.testing.assert_allclose(auto.columns[name], x, rtol=0, atol=1e-12 * peak if peak > 0 else 1e-300)


def test_auto_without_cholespy_falls_back_to_superlu(direct, monkeypatch):
    import hullvib.linalg as linalg

    monkeypatch.setattr(linalg, "available_solvers", lambda: ["superlu"])
    assert transient_choice.factorisation_backend("auto") == "superlu"
    method, reason = transient_choice.choose_transient_method(False, "auto")
    assert method == "direct" and "SuperLU" in reason
    auto = _run("auto")
    assert "SuperLU" in auto.summary["method_reason"]
    for name, x in direct.columns.items():
        peak = np.abs(x).max()
        np.testing.assert_allclose(auto.columns[name], x, rtol=0, atol=1e-9 * peak if peak > 0 else 1e-300)


def test_nonlinear_reason_and_explicit_solver():
    method, reason = transient_choice.choose_transient_method(True, "superlu")
    assert method == "direct" and "nonlinear" in reason and "superlu (as asked)" in reason
