"""Mesh convergence of the hull's first 10 frequencies, slow: run with `pytest -m slow`.

A cross-check of the code against itself (coarser meshes against the default one): the hull has
no closed form. The independent references of the hull's frequencies are the paper's values in
tests/test_tracked_hull.py; those of the shell element are the plate and shell benchmarks.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _modes(tmp_path, size: float | None) -> np.ndarray:
    # the hull (hull.toml, with the repository's hull_structure.toml) and its linear tyres (tyres.toml) in one file
    hull_dir = os.path.join(ROOT, "cases", "tracked_hull")
    structure = os.path.join(hull_dir, "hull_structure.toml").replace("\\", "/")
    model = (open(os.path.join(hull_dir, "hull.toml")).read().replace('include = "hull_structure.toml"', f'include = "{structure}"')
             + "\n" + open(os.path.join(hull_dir, "tyres.toml")).read())
    assert structure in model
    if size is not None:
        mesh = tmp_path / f"hull_{size}.msh"
        subprocess.run([sys.executable, "-m", "hullvib.cli", "mesh", "tracked-hull", "--size", str(size), "--out",
                        str(mesh), "--quiet"], check=True)
        model = re.sub(r'file = ".*tracked_hull.msh"', f'file = "{mesh.as_posix()}"', model)
    else:
        model = re.sub(r'file = "(.*tracked_hull.msh)"',
                       lambda m: f'file = "{os.path.join(ROOT, "meshes", "tracked_hull.msh")}"', model)
    tag = "default" if size is None else str(size)
    (tmp_path / f"model_{tag}.toml").write_text(model)
    case = tmp_path / f"modal_{tag}.toml"
    case.write_text(f'include = "model_{tag}.toml"\n[analysis]\ntype = "modal"\nmodes = 10\n')
    out = tmp_path / f"out_{tag}"
    proc = subprocess.run([sys.executable, "-m", "hullvib.cli", "run", str(case), "--out", str(out), "--quiet"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return np.array(json.load(open(out / "summary.json"))["frequencies_hz"])


@pytest.mark.slow
def test_first_ten_frequencies_converge(tmp_path):
    # measured 2026-12-13: size 0.3 (10k DOF) within 1.8 %, size 0.16 (28k DOF) within 1.1 % of the default
    base = _modes(tmp_path, None)
    for size in (0.3, 0.16):
        f = _modes(tmp_path, size)
        assert np.all(np.abs(f / base - 1.0) < 0.02), (size, f / base - 1.0)
