"""The stages every analysis shares: case -> mesh -> model -> assembly (K, M) -> constraints.

:func:`prepare` runs them once and returns a frozen :class:`PreparedModel`; the analyses
(:mod:`hullvib.analyses.static`, :mod:`hullvib.analyses.modal`, :mod:`hullvib.transient`)
read it and return their own frozen result objects (:mod:`hullvib.results`), never writing
back into it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Mapping

import numpy as np
import scipy.sparse as sp

from .assembly import assemble_model
from .case import Case
from .constraints import Reduction, build_reduction
from .errors import InputError
from .massprops import MassProperties, mass_properties
from .mesh import Mesh, read_mesh
from . import compiled, progress
from .model import Model, build_model, mesh_report, total_load
from .results import CaseInfo, CellGroup, ModelGeometry, frozen_mapping


@dataclass(frozen=True)
class PreparedModel:
    """Output of the shared stages: the model, its assembled matrices and the constraint reduction."""

    case: Case
    mesh: Mesh
    model: Model
    K: sp.csr_matrix
    M: sp.csr_matrix
    reduction: Reduction
    massprops: MassProperties
    timings: Mapping[str, float]       # mesh_read, model, assembly, constraints (s)

    def free_dof_name(self, j: int) -> str:
        """Label of free (reduced) DOF ``j``, e.g. ``node 12 uz``."""
        return self.model.dof_name(int(self.reduction.free[j]))

    def load(self) -> np.ndarray:
        """(ndof,) the case's nodal forces plus gravity (see :func:`hullvib.model.total_load`)."""
        return total_load(self.model, self.M)


def prepare(case: Case) -> PreparedModel:
    """Read the mesh, build the model, assemble K and M, eliminate constraints."""
    timings = {}
    t0 = time.perf_counter()
    mesh = read_mesh(input_file(case, "mesh.file", case.data["mesh"]["file"]))
    t1 = time.perf_counter()
    timings["mesh_read"] = t1 - t0
    model = build_model(case, mesh)
    t2 = time.perf_counter()
    timings["model"] = t2 - t1
    if not model.groups and not model.point_mass.any():
        raise InputError("the model has no elements and no masses: add [[beams]], [[shells]], [[springs]] or [[masses]]",
                         file=case.path)
    # small models take the serial kernels of the ahead-of-time library, when one is in use
    compiled.allow_library_for(model.ndof)
    K, M = progress.timed("assembly", assemble_model, model)
    t3 = time.perf_counter()
    timings["assembly"] = t3 - t2
    red = build_reduction(model, K, M, extra_stiffened=nonlinear_stiffened_dofs(model))
    timings["constraints"] = time.perf_counter() - t3
    mp = mass_properties(M, model.points)
    return PreparedModel(case, mesh, model, K, M, red, mp, frozen_mapping(timings))


def input_file(case: Case, key: str, rel: str) -> str:
    """Absolute path of the file ``rel`` named under ``key``; an error naming the case file and the
    key, and saying that paths are relative to the case file's folder, when it is missing."""
    import os

    path = case.resolve(key, rel)
    if not os.path.isfile(path):
        raise case.error(key, f"file '{rel}' not found (looked for {path}; paths are relative to the folder "
                              f"of {os.path.basename(case.file_of(key))})")
    return path


def nonlinear_stiffened_dofs(model: Model) -> np.ndarray | None:
    """(ndof,) True at DOFs a nonlinear spring or damper acts on (they are not in K); None without any."""
    from .nonlinear import deflection_operator, has_nonlinear

    if not has_nonlinear(model):
        return None
    held = np.zeros(model.ndof, bool)
    for kind in ("nl_spring", "nl_damper"):
        if kind in model.groups:
            D = deflection_operator(model.groups[kind], model.ndof)
            held |= np.asarray(abs(D).sum(axis=0)).ravel() > 0
    return held


def model_summary(prep: PreparedModel) -> dict:
    """Counts, mass properties and lumped masses of the model (``hullvib info``, summary.json)."""
    model, red = prep.model, prep.reduction
    counts = {}
    for kind, g in model.groups.items():
        per_set = {}
        for sid in np.unique(g.set_id):
            per_set[model.element_sets[sid]] = int((g.set_id == sid).sum())
        counts[kind] = {"total": g.n, "sets": per_set}
    return {
        "title": prep.case.title,
        "nodes": model.n_mesh_nodes,
        "reference_nodes": model.n_nodes - model.n_mesh_nodes,
        "dofs": model.ndof,
        "free_dofs": red.nf,
        "supported_dofs": int(len(red.supported)),
        "dependent_dofs": int(len(red.dependent)),
        "removed_dofs": int(len(red.removed)),
        "elements": counts,
        "total_mass_kg": prep.massprops.mass,
        "cg_m": prep.massprops.cg.tolist(),
        "inertia_cg_kg_m2": prep.massprops.inertia_cg.tolist(),
        "lumped_masses": model.mass_items,
        "mesh": mesh_report(prep.mesh, model),
    }


def model_geometry(model: Model) -> ModelGeometry:
    """Nodes and connectivity by element kind and set: what result files and pictures draw."""
    groups = {kind: CellGroup(conn=g.conn, set_id=g.set_id) for kind, g in model.groups.items()}
    return ModelGeometry(points=model.points, n_mesh_nodes=model.n_mesh_nodes, groups=frozen_mapping(groups),
                         element_sets=tuple(model.element_sets), node_labels=frozen_mapping(model.node_labels))


def case_info(prep: PreparedModel) -> CaseInfo:
    """The case facts the result files repeat (title, options, model summary)."""
    case = prep.case
    ride = case.data.get("ride")
    return CaseInfo(path=case.path, title=case.title, analysis=case.data["analysis"]["type"],
                    model=frozen_mapping(model_summary(prep)), output=frozen_mapping(case.data["output"]),
                    ride=frozen_mapping(ride) if ride else None,
                    crew=tuple(frozen_mapping(c) for c in case.data.get("crew", [])),
                    shock=frozen_mapping(case.data["shock"]) if case.data.get("shock") else None)


__all__ = ["PreparedModel", "input_file", "prepare", "model_summary", "model_geometry", "case_info", "nonlinear_stiffened_dofs"]
