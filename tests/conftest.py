"""Shared helpers for the case-level tests: write small meshes and case files, run the CLI.

Meshes are written with :func:`hullvib.mesh.write_gmsh` (the project's own writer) into the
test's ``tmp_path``, so every test builds exactly the model it checks.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "cases" / "examples"
MESHES = REPO / "meshes" / "examples"

STEEL = """
[materials.steel]
E = 210e9
nu = 0.3
rho = 7850.0
"""


def run_cli(*args, cwd=None, timeout=120) -> subprocess.CompletedProcess:
    """Run ``python -m hullvib.cli ARGS`` and return the completed process (text output)."""
    env = dict(os.environ)
    env.setdefault("MPLBACKEND", "Agg")
    return subprocess.run([sys.executable, "-m", "hullvib.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout, env=env)


def write_mesh(path, points, cells, cell_sets=None, node_sets=None) -> Path:
    """Write a Gmsh mesh from plain arrays.

    Parameters
    ----------
    points : (nn, 3) array
    cells : dict kind -> (ne, k) 0-based connectivity (kinds: line, triangle, quad, vertex)
    cell_sets : dict name -> dict kind -> indices into ``cells[kind]``
    node_sets : dict name -> 0-based node indices
    """
    from hullvib.mesh import Mesh, write_gmsh

    mesh = Mesh(points=np.asarray(points, float),
                cells={k: np.asarray(v, np.int64) for k, v in cells.items()},
                cell_sets={n: {k: np.asarray(i, np.int64) for k, i in s.items()} for n, s in (cell_sets or {}).items()},
                node_sets={n: np.asarray(i, np.int64) for n, i in (node_sets or {}).items()})
    path = Path(path)
    write_gmsh(str(path), mesh)
    return path


def write_case(path, text: str) -> Path:
    path = Path(path)
    path.write_text(text, encoding="utf-8")
    return path


def line_mesh(path, n: int, length: float, direction=(1.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0)) -> Path:
    """Straight line of ``n`` 2-node cells: cell set 'members', node sets 'start', 'end', 'all'."""
    t = np.linspace(0.0, length, n + 1)
    pts = np.asarray(origin, float) + t[:, None] * np.asarray(direction, float)
    conn = np.column_stack([np.arange(n), np.arange(1, n + 1)])
    return write_mesh(path, pts, {"line": conn}, {"members": {"line": np.arange(n)}},
                      {"start": [0], "end": [n], "all": np.arange(n + 1)})


def result_files(folder) -> list[str]:
    """Files (recursively, relative names) in an output folder; [] when it does not exist."""
    folder = Path(folder)
    if not folder.exists():
        return []
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())
