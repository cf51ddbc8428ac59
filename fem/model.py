"""Case + Mesh -> Model: per-element property arrays, masses, links and supports resolved once.

Everything a later stage needs is an array here; nothing downstream looks at the case
file again except the analysis options. Node sets are looked up by name in the mesh
(node sets, or the nodes of a cell set). Reference nodes created for distributed
masses (RBE3) are appended after the mesh nodes.

The case is one that :func:`hullvib.case.load_case` validated: keys, types, ranges and the
plain defaults are the schema's (:mod:`hullvib.schema`); only what needs the mesh (set
names, element lengths, beam orientations, one-node sets) is checked here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .case import Case
from .conventions import DOF_NAMES
from .errors import InputError
from .mesh import Mesh, id_list
from .results import dof_label, node_label


def _suggest(name: str, options) -> str:
    """The schema's "did you mean" text (imported on an error only: the schema builds its models at import)."""
    from .schema import suggest

    return suggest(name, options)


@dataclass
class ElementGroup:
    """Elements of one kind: connectivity plus per-element property arrays."""

    kind: str                        # "beam", "quad", "tria", "spring", "ground_spring", ...
    conn: np.ndarray                 # (ne, nn) node indices
    props: dict[str, np.ndarray]     # per-element arrays, (ne,) or (ne, k)
    set_id: np.ndarray               # (ne,) index into Model.element_sets
    mesh_index: np.ndarray | None = None  # (ne,) index of the cell in mesh.cells[kind] (for cell data)
    laws: list = field(default_factory=list)  # nonlinear groups: law objects, indexed by props["law"]

    @property
    def n(self) -> int:
        return int(self.conn.shape[0])


@dataclass
class RigidLink:
    """RBE2: every DOF of each slave follows the master rigidly."""

    master: int
    slaves: np.ndarray
    name: str = ""   # what the link is, in messages ("rigid_links[3]", "rigid mass 'turret'")


@dataclass
class DistributingLink:
    """RBE3: the reference node moves as the weighted least-squares rigid fit of the nodes' translations."""

    reference: int
    nodes: np.ndarray
    weights: np.ndarray


@dataclass
class Support:
    name: str
    nodes: np.ndarray
    dofs: np.ndarray          # (k,) components 0..5
    driven: str | None = None


@dataclass
class Model:
    points: np.ndarray                       # (nn, 3) mesh nodes + reference nodes
    n_mesh_nodes: int
    groups: dict[str, ElementGroup]
    element_sets: list[str]                  # names; ElementGroup.set_id indexes this
    point_mass: np.ndarray                   # (nn, 6) lumped diagonal: m, m, m, Ixx, Iyy, Izz (global axes)
    rigid_links: list[RigidLink]
    distributing_links: list[DistributingLink]
    supports: list[Support]
    force: np.ndarray                        # (6 nn,) nodal forces and moments
    gravity: np.ndarray                      # (3,) m/s^2
    node_labels: dict[int, str] = field(default_factory=dict)  # reference nodes -> description
    mass_items: list[dict] = field(default_factory=list)       # lumped masses as given (how attached), for reports
    mesh: Mesh | None = None

    @property
    def n_nodes(self) -> int:
        return int(self.points.shape[0])

    @property
    def ndof(self) -> int:
        return 6 * self.n_nodes

    def fixed_dofs(self) -> np.ndarray:
        parts = [6 * s.nodes[:, None] + s.dofs[None, :] for s in self.supports]
        return np.unique(np.concatenate([p.ravel() for p in parts])) if parts else np.zeros(0, np.int64)

    def node_name(self, node: int) -> str:
        """Human label of a node: mesh node id (1-based as in the mesh file) or a reference node."""
        return node_label(node, self.n_mesh_nodes, self.node_labels)

    def dof_name(self, dof: int) -> str:
        return dof_label(dof, self.n_mesh_nodes, self.node_labels)


def _refuse_unsupported(case: Case, mesh: Mesh, name: str, key: str) -> None:
    """Error when set ``name`` holds cells of a type hullvib cannot use (they would be lost)."""
    bad = mesh.ignored_in(name)
    if bad:
        what = "; ".join(f"{len(ids)} {kind} cell(s), element ids {id_list(ids)}" for kind, ids in sorted(bad.items()))
        raise case.error(key, f"set '{name}' of {_base(mesh.file)} holds cells hullvib cannot use ({what}); "
                              "supported: 2-node line, 3-node triangle, 4-node quad, vertex")


def _base(path: str) -> str:
    import os

    return os.path.basename(path) if path else "the mesh"


def node_set(case: Case, mesh: Mesh, name: str, key: str) -> np.ndarray:
    try:
        nodes = mesh.nodes_of(name)
    except KeyError:
        if any(name in v["sets"] for v in mesh.ignored.values()):
            _refuse_unsupported(case, mesh, name, key)
        raise case.error(key, f"set '{name}' not found in the mesh{_suggest(name, mesh.set_names())}") from None
    _refuse_unsupported(case, mesh, name, key)
    if len(nodes) == 0:
        raise case.error(key, f"set '{name}' has no nodes")
    return nodes


def _single_node(case: Case, mesh: Mesh, name: str, key: str) -> int:
    """The one node of a node set (link masters and references)."""
    nodes = node_set(case, mesh, name, key)
    if len(nodes) != 1:
        raise case.error(key, f"set '{name}' must hold exactly one node, it has {len(nodes)}")
    return int(nodes[0])


def _line_cells(case: Case, mesh: Mesh, name: str, key: str) -> np.ndarray:
    _refuse_unsupported(case, mesh, name, key)
    if name not in mesh.cell_sets:
        hint = " (it is a node set; give 2-node line cells)" if name in mesh.node_sets else _suggest(name, mesh.set_names())
        raise case.error(key, f"cell set '{name}' not found in the mesh{hint}")
    idx = mesh.cells_of(name, "line")
    if len(idx) == 0:
        raise case.error(key, f"set '{name}' has no 2-node line cells")
    _warn_unused_kinds(case, mesh, name, key, ("line",), "2-node elements")
    return idx


def _warn_unused_kinds(case: Case, mesh: Mesh, name: str, key: str, used: tuple, what: str) -> None:
    """A named warning for cells of set ``name`` that the entry does not use (e.g. lines in a shell set)."""
    from . import progress

    for kind in ("line", "triangle", "quad"):
        idx = mesh.cells_of(name, kind)
        if kind not in used and len(idx):
            progress.warning(f"{case.file_of(key)}: {key}: set '{name}' also holds {len(idx)} {kind} cell(s) "
                             f"(element ids {id_list(mesh.cell_id(kind, idx))}), which are not {what}: "
                             "not used by this entry")


def _dof_list(value) -> np.ndarray:
    """Sorted DOF components 0..5 of ``"all"``, a DOF name or a list of names (names checked by the schema)."""
    if value == "all":
        return np.arange(6)
    items = [value] if isinstance(value, str) else value
    return np.array(sorted({DOF_NAMES.index(d) for d in items}), dtype=np.int64)


def build_model(case: Case, mesh: Mesh) -> Model:
    """Resolve sets, materials, sections, masses, links, supports and loads into arrays."""
    from .elements.sections import section_properties

    points = [mesh.points]
    n_mesh = mesh.n_nodes
    element_sets: list[str] = []
    groups_parts: dict[str, list[tuple]] = {}

    def set_index(name: str) -> int:
        if name not in element_sets:
            element_sets.append(name)
        return element_sets.index(name)

    # beams
    for i, b in enumerate(case.get("beams", [])):
        key = f"beams[{i}]"
        idx = _line_cells(case, mesh, b["set"], f"{key}.set")
        conn = mesh.cells["line"][idx]
        mat = case.data["materials"][b["material"]]
        sec = dict(b["section"])
        props = section_properties(sec.pop("shape"), **sec)
        shear = b["shear"]
        xyz = mesh.points[conn]
        if "orientation" in b:
            orient = np.tile(np.array(b["orientation"], float), (len(conn), 1))
        else:
            orient = _default_orientation(xyz)
        axis = xyz[:, 1] - xyz[:, 0]
        length = np.linalg.norm(axis, axis=1)
        scale = max(np.ptp(mesh.points, axis=0).max(), 1e-300)
        short = length <= 1e-9 * scale
        if short.any():
            e = conn[short][0]
            raise case.error(f"{key}.set", f"zero-length beam element(s) in set '{b['set']}': element ids "
                             f"{id_list(mesh.cell_id('line', idx[short]))} (first between nodes "
                             f"{mesh.node_id(e[0])} and {mesh.node_id(e[1])})")
        onorm = np.linalg.norm(orient, axis=1)
        if not (onorm > 0).all():
            raise case.error(f"{key}.orientation", "must not be the zero vector")
        cosang = np.abs(np.einsum("ij,ij->i", axis, orient)) / (length * onorm)
        par = cosang > 1.0 - 1e-8
        if par.any():
            e = conn[par][0]
            raise case.error(f"{key}.orientation", f"{orient[par][0].tolist()} is parallel to beam element(s) of set "
                             f"'{b['set']}' (nodes {e[0] + 1}-{e[1] + 1}); give a vector in the beam's local x-z plane")
        ne = len(conn)
        p = {k: np.full(ne, float(v)) for k, v in props.items()}
        if not shear:
            p["Asy"] = np.zeros(ne)
            p["Asz"] = np.zeros(ne)
        p.update(E=np.full(ne, mat["E"]), G=np.full(ne, mat["G"]), rho=np.full(ne, mat["rho"]),
                 orientation=orient, consistent_mass=np.full(ne, b["mass"] == "consistent"),
                 offset=np.tile(np.array(b.get("offset") or (0.0, 0.0, 0.0), float), (ne, 1)))
        groups_parts.setdefault("beam", []).append((conn, p, np.full(ne, set_index(b["set"])), idx))

    # shells
    for i, s in enumerate(case.get("shells", [])):
        key = f"shells[{i}]"
        name = s["set"]
        _refuse_unsupported(case, mesh, name, f"{key}.set")
        if name not in mesh.cell_sets:
            raise case.error(f"{key}.set", f"cell set '{name}' not found in the mesh{_suggest(name, mesh.set_names())}")
        mat = case.data["materials"][s["material"]]
        found = False
        for kind, gname in (("quad", "quad"), ("triangle", "tria")):
            idx = mesh.cells_of(name, kind)
            if len(idx) == 0:
                continue
            found = True
            conn = mesh.cells[kind][idx]
            _check_shell_cells(case, mesh, f"{key}.set", name, kind, idx, conn)
            ne = len(conn)
            p = dict(thickness=np.full(ne, float(s["thickness"])), offset=np.full(ne, float(s["offset"])),
                     E=np.full(ne, mat["E"]), nu=np.full(ne, mat["nu"]), rho=np.full(ne, mat["rho"]),
                     consistent_mass=np.full(ne, s["mass"] == "consistent"))
            if kind == "quad":
                from .elements.mitc4 import FORMULATIONS

                p["formulation"] = np.full(ne, FORMULATIONS[s["formulation"]], np.int64)
            groups_parts.setdefault(gname, []).append((conn, p, np.full(ne, set_index(name)), idx))
        if not found:
            raise case.error(f"{key}.set", f"set '{name}' has no quadrilateral or triangular cells")
        _warn_unused_kinds(case, mesh, name, f"{key}.set", ("quad", "triangle"), "shells")

    # springs and dampers: linear per DOF (2-node or to ground), or a law along one DOF
    for table, value_key, prop, kinds in (("springs", "stiffness", "k", ("spring", "ground_spring", "nl_spring")),
                                          ("dampers", "damping", "c", ("damper", "ground_damper", "nl_damper"))):
        for i, entry in enumerate(case.get(table, [])):
            key = f"{table}[{i}]"
            if "law" in entry:
                _nonlinear_entry(case, mesh, entry, key, kinds[2], groups_parts, set_index)
                continue
            conn, name, idx = _entry_cells(case, mesh, entry, key)
            ne = len(conn)
            p = {prop: np.tile(np.array(entry[value_key], float), (ne, 1))}
            if entry["axes"] == "element":  # 2-node springs only (the schema's rule)
                p["axes"] = _spring_axes(case, mesh.points[conn], f"{key}.axes")
            groups_parts.setdefault(kinds[0] if idx is not None else kinds[1], []).append(
                (conn, p, np.full(ne, set_index(name)), idx))

    groups = {}
    for kind, parts in groups_parts.items():
        conn = np.concatenate([p[0] for p in parts])
        if kind in ("nl_spring", "nl_damper"):
            props = {k: np.concatenate([p[1][k] for p in parts]) for k in ("dof", "ground")}
            props["law"] = np.concatenate([np.full(len(p[0]), j) for j, p in enumerate(parts)])  # one law per entry
            laws = [p[1]["laws"][0] for p in parts]
            conn = np.concatenate([p[0] for p in parts])
            set_id = np.concatenate([p[2] for p in parts])
            groups[kind] = ElementGroup(kind, conn, props, set_id, None)
            groups[kind].laws = laws
            continue
        for p in parts[1:]:
            if set(p[1]) != set(parts[0][1]):
                # e.g. element-axis and global springs mixed: fill missing axes with identity
                missing = set(parts[0][1]) ^ set(p[1])
                raise InputError(f"cannot mix spring options {sorted(missing)} in one model yet", file=case.path)
        props = {k: np.concatenate([p[1][k] for p in parts]) for k in parts[0][1]}
        set_id = np.concatenate([p[2] for p in parts])
        mesh_index = None if parts[0][3] is None else np.concatenate([p[3] for p in parts])
        groups[kind] = ElementGroup(kind, conn, props, set_id, mesh_index)
    if "quad" in groups and np.any(groups["quad"].props.get("formulation", 0) == 1):
        from .elements.mitc4 import shell_nodal_directors   # MITC4+ quads: directors shared across the mesh

        groups["quad"].props["directors"] = shell_nodal_directors(mesh.points, groups["quad"].conn,
                                                                  crease_angle=case.data["mesh"]["crease_angle"])

    # masses
    point_mass = [np.zeros((n_mesh, 6))]
    rbe3: list[DistributingLink] = []
    rigid_masses: dict[tuple, list] = {}   # node set -> (reference node, CG, label) of its rigid masses
    node_labels: dict[int, str] = {}
    mass_items = []
    n_total = n_mesh
    for i, m in enumerate(case.get("masses", [])):
        key = f"masses[{i}]"
        nodes = node_set(case, mesh, m["nodes"], f"{key}.nodes")
        mass = float(m["mass"])
        inertia = np.array(m["inertia"], float) if "inertia" in m else np.zeros(3)  # absent: distribute = "equal"
        how = m["distribute"]
        label = m["name"]
        if len(nodes) == 1 and "at" not in m:
            point_mass[0][nodes[0], :3] += mass
            point_mass[0][nodes[0], 3:] += inertia
            mass_items.append(dict(name=label, mass=mass, node=int(nodes[0]), at=mesh.points[nodes[0]].tolist(),
                                   attached="node"))
        elif how == "equal":
            point_mass[0][nodes, :3] += mass / len(nodes)
            mass_items.append(dict(name=label, mass=mass, node=None, at=mesh.points[nodes].mean(axis=0).tolist(),
                                   attached="equal"))
        else:  # "rbe3" or "rigid": a new reference node at the mass's CG carries it
            at = np.array(m.get("at", mesh.points[nodes].mean(axis=0)), float)
            ref = n_total
            n_total += 1
            points.append(at[None, :])
            pm = np.zeros((1, 6))
            pm[0, :3] = mass
            pm[0, 3:] = inertia
            point_mass.append(pm)
            if how == "rigid":
                rigid_masses.setdefault(tuple(nodes.tolist()), []).append((ref, at, label))
            else:
                rbe3.append(DistributingLink(ref, nodes, np.ones(len(nodes))))
            node_labels[ref] = f"mass '{label}' reference node"
            mass_items.append(dict(name=label, mass=mass, node=ref, at=at.tolist(), attached=how))

    for i, d in enumerate(case.get("distributing_links", [])):
        key = f"distributing_links[{i}]"
        ref = _single_node(case, mesh, d["reference"], f"{key}.reference")
        nodes = node_set(case, mesh, d["nodes"], f"{key}.nodes")
        rbe3.append(DistributingLink(ref, nodes[nodes != ref], np.ones(int((nodes != ref).sum()))))

    rbe2 = []
    for i, r in enumerate(case.get("rigid_links", [])):
        key = f"rigid_links[{i}]"
        master = _single_node(case, mesh, r["master"], f"{key}.master")
        slaves = node_set(case, mesh, r["slaves"], f"{key}.slaves")
        rbe2.append(RigidLink(master, slaves[slaves != master], key))

    all_points = np.concatenate(points)
    nn = len(all_points)
    pmass = np.concatenate(point_mass)

    supports = []
    for i, s in enumerate(case.get("supports", [])):
        key = f"supports[{i}]"
        nodes = node_set(case, mesh, s["nodes"], f"{key}.nodes")
        supports.append(Support(s["nodes"], nodes, _dof_list(s["fix"]), s.get("driven")))
    supported = np.unique(np.concatenate([s.nodes for s in supports])) if supports else np.zeros(0, np.int64)
    rbe2 = _attach_rigid_masses(rbe2, rigid_masses, all_points, supported)

    force = np.zeros(6 * nn)
    gravity = np.zeros(3)
    for i, ld in enumerate(case.get("loads", [])):
        if "gravity" in ld:
            gravity = gravity + np.array(ld["gravity"], float)
        if "force" in ld or "moment" in ld:  # present only when given (the schema then requires nodes)
            nodes = node_set(case, mesh, ld["nodes"], f"loads[{i}].nodes")
            share = 1.0 / len(nodes) if ld["total"] else 1.0
            f6 = np.zeros(6)
            f6[:3] = ld.get("force", [0.0, 0.0, 0.0])
            f6[3:] = ld.get("moment", [0.0, 0.0, 0.0])
            force.reshape(nn, 6)[nodes] += share * f6

    model = Model(points=all_points, n_mesh_nodes=n_mesh, groups=groups, element_sets=element_sets,
                  point_mass=pmass, rigid_links=rbe2, distributing_links=rbe3, supports=supports,
                  force=force, gravity=gravity, node_labels=node_labels, mass_items=mass_items, mesh=mesh)
    _warn_left_out(case, mesh, model)
    return model


def _check_shell_cells(case: Case, mesh: Mesh, key: str, name: str, kind: str, idx, conn) -> None:
    """Shell cells with a repeated node (a collapsed quad) or a zero area are errors naming their ids."""
    srt = np.sort(conn, axis=1)
    repeated = (srt[:, 1:] == srt[:, :-1]).any(axis=1)
    if repeated.any():
        raise case.error(key, f"{kind} cell(s) of set '{name}' with a repeated node (element ids "
                              f"{id_list(mesh.cell_id(kind, idx[repeated]))}); write a collapsed quad as a triangle")
    x = mesh.points[conn]
    if kind == "quad":  # area = |d13 x d24| / 2 (the diagonals' cross product)
        area = 0.5 * np.linalg.norm(np.cross(x[:, 2] - x[:, 0], x[:, 3] - x[:, 1]), axis=1)
    else:
        area = 0.5 * np.linalg.norm(np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), axis=1)
    scale = max(float(np.ptp(mesh.points, axis=0).max()), 1e-300)
    flat = area <= 1e-12 * scale * scale
    if flat.any():
        raise case.error(key, f"zero-area {kind} cell(s) in set '{name}': element ids "
                              f"{id_list(mesh.cell_id(kind, idx[flat]))} (their nodes are collinear)")


def unused_mesh_nodes(model: Model) -> np.ndarray:
    """0-based mesh nodes on no element, link or lumped mass: they take no part in the analysis."""
    used = np.zeros(model.n_nodes, bool)
    for g in model.groups.values():
        used[g.conn.ravel()] = True
    for r in model.rigid_links:
        used[r.master] = True
        used[r.slaves] = True
    for d in model.distributing_links:
        used[d.reference] = True
        used[d.nodes] = True
    used |= (model.point_mass != 0).any(axis=1)
    return np.flatnonzero(~used[: model.n_mesh_nodes])


def mesh_report(mesh: Mesh, model: Model) -> dict:
    """What was read from the mesh and what was left out (``hullvib info``)."""
    unused = unused_mesh_nodes(model)
    return {
        "file": mesh.file,
        "nodes_read": mesh.n_nodes,
        "cells_read": {k: int(len(v)) for k, v in mesh.cells.items() if len(v)},
        "ignored_cells": {t: int(len(v["ids"])) for t, v in sorted(mesh.ignored.items())},
        "unused_nodes": int(len(unused)),
        "unused_node_ids": [int(i) for i in mesh.node_id(unused[:20])],
    }


def mesh_report_lines(report: dict) -> list[str]:
    """The ``hullvib info`` lines of :func:`mesh_report`: what was read, what was left out."""
    import os

    read = ", ".join(f"{n} {k}" for k, n in report["cells_read"].items())
    lines = [f"  mesh read      {os.path.basename(report['file'])}: {report['nodes_read']} nodes; cells: {read or 'none'}"]
    ignored = [f"{n} {t} cells (unsupported type)" for t, n in report["ignored_cells"].items()]
    if report["unused_nodes"]:
        more = ", ..." if report["unused_nodes"] > len(report["unused_node_ids"]) else ""
        ignored.append(f"{report['unused_nodes']} nodes on no element and without mass (ids "
                       f"{', '.join(map(str, report['unused_node_ids']))}{more})")
    lines.append(f"  ignored        {'; '.join(ignored) or 'nothing'}")
    return lines


def _attach_rigid_masses(links: list[RigidLink], rigid_masses: dict, points: np.ndarray,
                         supported: np.ndarray) -> list[RigidLink]:
    """The RBE2s of the ``distribute = "rigid"`` masses, merged with ``links``.

    ``rigid_masses`` maps a node set (tuple) to its masses' (reference node, CG, label). Rigid sets that
    share a node are one rigid body (an RBE2 ties all six DOFs), and so is a rigid set with a rigid link
    it touches: each such group becomes one RBE2, whose master is the link's master, or else a supported
    node of the group (a slave's DOFs cannot be supported), or else the group's node nearest the masses'
    CG (any node gives the same rigid body). A group that touches two rigid links is left to the
    constraints, which report the DOFs they both make dependent.
    """
    if not rigid_masses:
        return links
    sets = [np.array(k, np.int64) for k in rigid_masses]
    items = list(rigid_masses.values())
    parent = list(range(len(sets) + len(links)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    members = sets + [np.concatenate([[l.master], l.slaves]).astype(np.int64) for l in links]
    first_owner: dict[int, int] = {}
    for i, nodes in enumerate(members):
        for node in nodes.tolist():
            j = first_owner.setdefault(node, i)
            if j != i and (i < len(sets) or j < len(sets)):   # two given links are never merged here
                parent[root(i)] = root(j)
    groups: dict[int, list[int]] = {}
    for i in range(len(members)):
        groups.setdefault(root(i), []).append(i)
    out = []
    for group in groups.values():
        given = [i - len(sets) for i in group if i >= len(sets)]
        mass_sets = [i for i in group if i < len(sets)]
        if not mass_sets or len(given) > 1:
            out += [links[g] for g in given]
            out += [_rigid_mass_link(sets[i], items[i], points, None, supported) for i in mass_sets]
            continue
        nodes = np.unique(np.concatenate([members[i] for i in group]))
        refs = [r for i in mass_sets for r in items[i]]
        out.append(_rigid_mass_link(nodes, refs, points, links[given[0]] if given else None, supported))
    return out


def _rigid_mass_link(nodes: np.ndarray, refs: list, points: np.ndarray, given: RigidLink | None,
                     supported: np.ndarray) -> RigidLink:
    names = ", ".join(f"'{label}'" for _, _, label in refs)
    if given is not None:
        master, name = given.master, f"{given.name} with rigid mass {names}"
    else:
        held = np.intersect1d(nodes, supported)
        candidates = held if len(held) else nodes
        cg = np.mean([at for _, at, _ in refs], axis=0)
        master = int(candidates[np.argmin(np.linalg.norm(points[candidates] - cg, axis=1))])
        name = f"rigid mass {names}"
    slaves = np.concatenate([nodes[nodes != master], [ref for ref, _, _ in refs]]).astype(np.int64)
    return RigidLink(master, slaves, name)


def _warn_left_out(case: Case, mesh: Mesh, model: Model) -> None:
    """Named warnings for what the model leaves out: unsupported cells in no set it uses, unused nodes."""
    from . import progress

    for kind, v in sorted(mesh.ignored.items()):
        progress.warning(f"{_base(mesh.file)}: {len(v['ids'])} {kind} cell(s) (element ids {id_list(v['ids'])}) "
                         "are of a type hullvib cannot use and in no set the case uses: ignored")
    unused = unused_mesh_nodes(model)
    if len(unused):
        progress.warning(f"{_base(mesh.file)}: {len(unused)} node(s) (ids {id_list(mesh.node_id(unused))}) belong to "
                         "no element and carry no mass: they take no part in the analysis")


def _entry_cells(case: Case, mesh: Mesh, entry: dict, key: str):
    """(conn, set name, mesh cell index) of a [[springs]] / [[dampers]] entry: the 2-node line cells
    of ``set`` (conn (ne, 2)), or one element to ground per node of ``nodes`` (conn (ne, 1), index None)."""
    if "set" in entry:
        idx = _line_cells(case, mesh, entry["set"], f"{key}.set")
        return mesh.cells["line"][idx], entry["set"], idx
    return node_set(case, mesh, entry["nodes"], f"{key}.nodes")[:, None], entry["nodes"], None


def _nonlinear_entry(case: Case, mesh: Mesh, entry: dict, key: str, kind: str, groups_parts, set_index) -> None:
    """A [[springs]] or [[dampers]] entry with ``law = {...}`` acting along one global DOF.

    2-node cells (a, b) give the deflection u_b - u_a along ``dof``; node sets give
    springs/dampers to ground with deflection u_a (see hullvib.elements.nonlinear_spring).
    """
    from .elements import nonlinear_spring as nls

    dof = DOF_NAMES.index(entry["dof"])
    law = nls.make_spring_law(entry["law"]) if kind == "nl_spring" else nls.make_damper_law(entry["law"])
    conn, name, idx = _entry_cells(case, mesh, entry, key)
    ground = np.full(len(conn), idx is None)
    if idx is None:
        conn = np.hstack([conn, conn])  # (a, a): the deflection is u_a
    ne = len(conn)
    groups_parts.setdefault(kind, []).append(
        (conn, {"dof": np.full(ne, dof), "law": np.zeros(ne, np.int64), "ground": ground, "laws": [law]},
         np.full(ne, set_index(name)), None))


def _default_orientation(xyz: np.ndarray) -> np.ndarray:
    """Per element: global z in the local x-z plane, or global y for nearly vertical beams."""
    axis = xyz[:, 1] - xyz[:, 0]
    axis = axis / np.linalg.norm(axis, axis=1, keepdims=True).clip(1e-300)
    vertical = np.abs(axis[:, 2]) > 0.99
    return np.where(vertical[:, None], np.array([[0.0, 1.0, 0.0]]), np.array([[0.0, 0.0, 1.0]]))


def _spring_axes(case: Case, xyz: np.ndarray, key: str) -> np.ndarray:
    """Element axes of 2-node springs: x along the spring, y, z completing a right-handed frame."""
    ex = xyz[:, 1] - xyz[:, 0]
    length = np.linalg.norm(ex, axis=1)
    if (length <= 0).any():
        raise case.error(key, "'element' axes need springs of non-zero length")
    ex = ex / length[:, None]
    ref = np.where(np.abs(ex[:, 2:3]) < 0.9, np.array([[0.0, 0.0, 1.0]]), np.array([[0.0, 1.0, 0.0]]))
    ey = np.cross(ref, ex)
    ey /= np.linalg.norm(ey, axis=1, keepdims=True)
    ez = np.cross(ex, ey)
    return np.stack([ex, ey, ez], axis=1)


def gravity_load(model: Model, M) -> np.ndarray:
    """(ndof,) nodal gravity load ``M a_g``, ``a_g`` the gravity acceleration on every translation DOF.

    Consistent with the mass matrix (lumped, rotary or link-distributed masses alike): the
    load of a uniform acceleration field is the mass matrix times the rigid translation.
    """
    a = np.zeros((model.n_nodes, 6))
    a[:, :3] = model.gravity
    return M @ a.ravel()


def total_load(model: Model, M) -> np.ndarray:
    """(ndof,) the case's nodal forces and moments plus the gravity load."""
    f = model.force.copy()
    if model.gravity.any():
        f += gravity_load(model, M)
    return f
