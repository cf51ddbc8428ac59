"""Result objects handed from the analyses to post-processing (frozen: nothing downstream writes into them).

Every result carries what the writers and pictures need, so ``hullvib.post`` never reads the
case or rebuilds the model:

* :class:`CaseInfo`: the case's title, path, analysis type, output options, ``[ride]`` table
  and the model summary (nodes, DOFs, mass, CG, inertia);
* :class:`ModelGeometry`: node coordinates and element connectivity with element-set names
  (what VTK files and mesh pictures draw);
* ``timings``: wall time of each stage (mesh read, model, assembly, constraints, analysis).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator, Mapping

import numpy as np

from .conventions import DOF_NAMES


class FrozenMapping(Mapping):
    """A read-only mapping over a private copy of its items; unlike ``types.MappingProxyType``
    it pickles, so results travel between processes (parallel studies)."""

    __slots__ = ("_items",)

    def __init__(self, d: Mapping | None = None):
        object.__setattr__(self, "_items", dict(d or {}))

    def __getitem__(self, key):
        return self._items[key]

    def __iter__(self) -> Iterator:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __repr__(self) -> str:
        return f"FrozenMapping({self._items!r})"

    def __setattr__(self, name, value):
        raise AttributeError("FrozenMapping is read-only")

    def __reduce__(self):
        return (FrozenMapping, (self._items,))


def frozen_mapping(d: Mapping | None = None) -> Mapping:
    """A read-only mapping over a copy of ``d``."""
    return FrozenMapping(d)


def node_label(node: int, n_mesh_nodes: int, labels: Mapping) -> str:
    """A node as users know it: the mesh node id (1-based, as in the mesh file) or a reference node's label."""
    if node >= n_mesh_nodes:
        return labels.get(node, f"reference node {node + 1}")
    return f"node {node + 1}"


def dof_label(dof: int, n_mesh_nodes: int, labels: Mapping) -> str:
    """``"node 12 uz"``: the node label and the DOF name (6 DOFs a node)."""
    return f"{node_label(dof // 6, n_mesh_nodes, labels)} {DOF_NAMES[dof % 6]}"


@dataclass(frozen=True)
class CellGroup:
    """Connectivity of one element kind and the element set of each element."""

    conn: np.ndarray            # (ne, nodes per element) 0-based node indices
    set_id: np.ndarray          # (ne,) index into ModelGeometry.element_sets


@dataclass(frozen=True)
class ModelGeometry:
    """Nodes and element connectivity of a model, by element kind and element set."""

    points: np.ndarray                          # (nn, 3) mesh nodes, then reference nodes
    n_mesh_nodes: int
    groups: Mapping[str, CellGroup]             # kind ("beam", "quad", ...) -> cells
    element_sets: tuple[str, ...]
    node_labels: Mapping[int, str] = field(default_factory=frozen_mapping)  # reference nodes -> label

    @property
    def n_nodes(self) -> int:
        return int(self.points.shape[0])

    @property
    def reference_points(self) -> np.ndarray:
        """(nr, 3) the reference nodes appended after the mesh nodes (lumped masses)."""
        return self.points[self.n_mesh_nodes:]

    def node_name(self, node: int) -> str:
        """Mesh node id (1-based, as in the mesh file) or the reference node's label."""
        return node_label(node, self.n_mesh_nodes, self.node_labels)

    def dof_name(self, dof: int) -> str:
        return dof_label(dof, self.n_mesh_nodes, self.node_labels)

    def blocks(self) -> list[tuple[str, str, np.ndarray]]:
        """(element set name, kind, connectivity) per (kind, set) pair, in kind then set order."""
        out = []
        for kind, g in self.groups.items():
            for sid in np.unique(g.set_id):
                out.append((self.element_sets[int(sid)], kind, g.conn[g.set_id == sid]))
        return out


@dataclass(frozen=True)
class CaseInfo:
    """What the result files say about the case and the model."""

    path: str
    title: str
    analysis: str                                   # "static", "modal" or "transient"
    model: Mapping                                  # model summary (see hullvib.prepare.model_summary)
    output: Mapping = field(default_factory=frozen_mapping)   # the case's [output] table
    ride: Mapping | None = None                     # the case's [ride] table, if any
    crew: tuple = ()                                # the case's [[crew]] tables
    shock: Mapping | None = None                    # the case's [shock] table, if any


@dataclass(frozen=True)
class StaticResult:
    displacement: np.ndarray        # (nn, 6) full DOFs: ux uy uz rx ry rz
    reaction: np.ndarray            # (nn, 6) support reactions (zero elsewhere)
    load: np.ndarray                # (nn, 6) applied nodal loads incl. gravity
    supported_nodes: np.ndarray     # (k,) nodes with at least one supported DOF
    cell_data: Mapping[str, Mapping[str, np.ndarray]]  # kind -> name -> (ne, ...)
    summary: Mapping
    case: CaseInfo
    geometry: ModelGeometry
    timings: Mapping[str, float]


@dataclass(frozen=True)
class ModalResult:
    frequencies_hz: np.ndarray      # (n,)
    omega2: np.ndarray              # (n,)
    shapes: np.ndarray              # (n, nn, 6) mass-normalised, full DOFs
    method: str
    solver: str
    table: Mapping[str, np.ndarray]  # per-mode columns for modes.csv (kind, effective masses, ...)
    summary: Mapping
    case: CaseInfo
    geometry: ModelGeometry
    timings: Mapping[str, float]

    @property
    def kinds(self) -> list[str]:
        return list(self.table.get("kind", []))


@dataclass(frozen=True)
class ElementHistories:
    """Sampled state of the nonlinear springs and dampers (compression / jounce positive).

    ``kind`` of a spring is its law type (``"contact"`` for a tyre or track pad that lifts off,
    ``"stops"`` for bump/rebound stops, ...); ``limits`` (ns, 2) the stops' free travel (jounce,
    rebound) from the mesh position (NaN for other laws); ``y`` (ns,) the lateral coordinate of the
    element's first node (left track y >= 0).
    """

    spring_names: tuple
    spring_sets: tuple
    spring_kinds: tuple
    deflection: np.ndarray           # (nt, ns) m
    force: np.ndarray                # (nt, ns) N
    limits: np.ndarray               # (ns, 2) m
    y: np.ndarray                    # (ns,) m
    damper_names: tuple
    damper_sets: tuple
    velocity: np.ndarray             # (nt, nd) m/s
    damper_force: np.ndarray         # (nt, nd) N


@dataclass(frozen=True)
class TransientResult:
    time: np.ndarray                 # (nt,)
    columns: Mapping[str, np.ndarray]  # history name "<probe>.<component>" -> (nt,)
    field_times: np.ndarray          # (nfields,)
    fields: np.ndarray | None        # (nfields, nn, 6) displacements
    summary: Mapping
    case: CaseInfo
    geometry: ModelGeometry
    timings: Mapping[str, float]
    elements: ElementHistories | None = None   # nonlinear springs and dampers (condensed paths)

    @property
    def probes(self) -> list[str]:
        return list(self.summary.get("probes", {}))
