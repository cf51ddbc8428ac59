"""Nastran bulk data in and out: a deck as a hullvib mesh plus case tables, a model as a deck.

In (:func:`read_deck`): GRID (CP in CORD2R/CORD2C/CORD2S, PS), CQUAD4, CTRIA3, CBAR, CBEAM,
CELAS1/PELAS, CELAS2, CDAMP2, CBUSH/PBUSH, CONM2, PSHELL, PBAR, PBARL, PBEAM, PBEAML, MAT1,
RBE2, RBE3, SPC1, SPC (zero), GRAV, PARAM,WTMASS and PARAM,COUPMASS. The deck becomes a :class:`~hullvib.mesh.Mesh`
whose sets are named by property (``PSHELL_10``, ``PBEAM_5``, ``PBUSH_3``) or element
(``CONM2_7``, ``RBE2_12``, ``RBE3_12_ref``, ``SPC1_1_123``) and the case tables that give those
sets their properties (``[materials.MAT1_1]``, ``[[shells]]``, ``[[beams]]``, ``[[springs]]``,
``[[masses]]``, ``[[rigid_links]]``, ``[[distributing_links]]``, ``[[supports]]``, gravity).
A card hullvib cannot represent is an error naming the card; cards of solution control and
loads that a vibration case takes from its TOML (EIGRL, FORCE, other PARAMs ...) are named in
a warning. Nodes are numbered 1..n in GRID id order.

Mapping (MSC Nastran Quick Reference Guide): beam plane 1 (x-y, ``I1``, ``K1``) is hullvib's
``Iz``, ``Asy``; plane 2 is ``Iy``, ``Asz``; hullvib's orientation (local z) is ``x × v``.
PBAR ``K`` blank: no shear deformation; PBEAM ``K`` default 1, 0: none. Non-structural mass
per length or area is added to the density (``rho + NSM / A``, ``rho + NSM / t``).
Shell ``ZOFFS`` is hullvib's shell ``offset`` (both along the element normal G1-G2-G3); beam
offsets WA = WB are hullvib's beam ``offset`` (global components).

Out (:func:`write_deck`): the built model (nodes, reference nodes, shells, beams, linear
springs and dampers, lumped masses, rigid and distributing links, supports, gravity) as a
large-field deck that :func:`read_deck` reads back into the same model.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from .bulk_data import BulkData, Card, large_field_card, read_bulk_data
from .conventions import DOF_NAMES
from .errors import InputError
from .mesh import CELL_KINDS, Mesh

DECK_SUFFIXES = (".bdf", ".nas")

#: cards read into the model
SUPPORTED_CARDS = ("GRID", "CORD2R", "CORD2C", "CORD2S", "CQUAD4", "CTRIA3", "CBAR", "CBEAM", "CELAS1", "CELAS2",
                   "PELAS", "CDAMP2", "CBUSH", "PBUSH", "CONM2", "PSHELL", "PBAR", "PBARL", "PBEAM", "PBEAML",
                   "MAT1", "RBE2", "RBE3", "SPC1", "SPC", "GRAV", "PARAM")
#: cards of solution control and loads: the case file sets these; named in a warning
IGNORED_CARDS = ("EIGRL", "EIGR", "EIGB", "FORCE", "FORCE1", "FORCE2", "MOMENT", "MOMENT1", "MOMENT2", "LOAD",
                 "DLOAD", "TLOAD1", "TLOAD2", "RLOAD1", "RLOAD2", "DAREA", "DELAY", "DPHASE", "TABLED1", "TABLED2",
                 "TABLED3", "TABLED4", "TABDMP1", "TSTEP", "TSTEPNL", "FREQ", "FREQ1", "FREQ2", "NLPARM", "PLOAD",
                 "PLOAD2", "PLOAD4", "TEMP", "TEMPD", "SPCD", "DTI", "DMIG")
_ALL_DOFS = "123456"
_PARAM_MEANINGLESS = ("POST", "AUTOSPC", "GRDPNT", "PRGPST", "MAXRATIO", "OGEOM", "NOCOMPS", "K6ROT", "SNORM",
                      "PATVER", "BAILOUT", "RESVEC", "LGDISP", "G")


@dataclass
class Deck:
    """A deck read into hullvib's terms: the mesh, case tables, the warnings and the GRID ids."""

    path: str
    mesh: Mesh
    tables: dict
    warnings: list[str]
    grid_ids: np.ndarray
    modes: int | None = None       # EIGRL ND, for `hullvib import`


@dataclass
class _Build:
    """Collects sets and case entries while the cards are interpreted."""

    cell_sets: dict = field(default_factory=dict)   # name -> kind -> list of cell indices
    node_sets: dict = field(default_factory=dict)   # name -> list of node indices
    cells: dict = field(default_factory=lambda: {k: [] for k in CELL_KINDS})
    cell_ids: dict = field(default_factory=lambda: {k: [] for k in CELL_KINDS})
    tables: dict = field(default_factory=dict)

    def add_cells(self, name: str, kind: str, conn: np.ndarray, ids) -> None:
        start = sum(len(c) for c in self.cells[kind])
        self.cells[kind].append(np.asarray(conn, np.int64).reshape(len(conn), -1))
        self.cell_ids[kind].append(np.asarray(ids, np.int64).ravel())
        self.cell_sets.setdefault(name, {}).setdefault(kind, []).append(np.arange(start, start + len(conn)))

    def add_nodes(self, name: str, nodes) -> None:
        self.node_sets.setdefault(name, []).append(np.asarray(nodes, np.int64).ravel())

    def entry(self, table: str, item: dict) -> None:
        self.tables.setdefault(table, []).append(item)


_CACHE: dict[tuple, Deck] = {}


def is_deck(path: str) -> bool:
    return os.path.splitext(str(path))[1].lower() in DECK_SUFFIXES


def read_deck(path: str, *, warn: bool = True) -> Deck:
    """Read a deck (cached by path, size and modification time); warnings printed once per read."""
    path = os.path.abspath(path)
    if not os.path.isfile(path):
        raise InputError("Nastran deck not found", file=path)
    st = os.stat(path)
    key = (path, st.st_size, st.st_mtime_ns)
    deck = _CACHE.get(key)
    if deck is None:
        deck = _interpret(read_bulk_data(path))
        _CACHE.clear()
        _CACHE[key] = deck
        if warn:
            from . import progress

            for w in deck.warnings:
                progress.warning(w)
    return deck


def read_deck_mesh(path: str) -> Mesh:
    """The mesh of a deck (the hook of :func:`hullvib.mesh.read_mesh` for ``.bdf`` files)."""
    return read_deck(path).mesh


# ------------------------------------------------------------------------ coordinate systems
def _coordinate_systems(cards: list[Card]):
    """cid -> (kind, origin (3,), axes (3, 3) rows ex, ey, ez in basic)."""
    raw = {}
    for c in cards:
        if c.name in ("CORD2R", "CORD2C", "CORD2S"):
            cid = c.integer(0, "CID", required=True)
            if cid in raw or cid == 0:
                raise c.error(f"coordinate system {cid} is defined twice" if cid else "CID 0 is the basic system")
            pts = [c.real(i, n, 0.0) for i, n in enumerate(("A1", "A2", "A3", "B1", "B2", "B3", "C1", "C2", "C3"), 2)]
            raw[cid] = (c, c.name[-1], c.integer(1, "RID", 0), np.array(pts).reshape(3, 3))
    systems = {0: ("R", np.zeros(3), np.eye(3))}

    def resolve(cid: int, chain: tuple):
        if cid in systems:
            return systems[cid]
        if cid not in raw:
            return None
        c, kind, rid, abc = raw[cid]
        if cid in chain:
            raise c.error(f"coordinate systems refer to each other in a cycle ({' -> '.join(map(str, chain))})")
        ref = resolve(rid, chain + (cid,))
        if ref is None:
            raise c.error(f"RID = {rid}: no such coordinate system")
        a, b, cc = (to_basic(ref, p) for p in abc)
        ez = b - a
        n = np.linalg.norm(ez)
        ey = np.cross(ez, cc - a)
        if n == 0 or np.linalg.norm(ey) <= 1e-12 * n * np.linalg.norm(cc - a):
            raise c.error("points A, B and C are collinear or coincident")
        ez, ey = ez / n, ey / np.linalg.norm(ey)
        systems[cid] = (kind, a, np.array([np.cross(ey, ez), ey, ez]))
        return systems[cid]

    for cid in raw:
        resolve(cid, ())
    return systems


def to_basic(system, p: np.ndarray) -> np.ndarray:
    """Basic coordinates of point(s) ``p`` given in ``system`` (rectangular, cylindrical R, θ°, z, or
    spherical R, θ°, φ°)."""
    kind, origin, axes = system
    p = np.asarray(p, float)
    if kind == "C":
        r, th, z = p[..., 0], np.radians(p[..., 1]), p[..., 2]
        p = np.stack([r * np.cos(th), r * np.sin(th), z], axis=-1)
    elif kind == "S":
        r, th, ph = p[..., 0], np.radians(p[..., 1]), np.radians(p[..., 2])
        p = np.stack([r * np.sin(th) * np.cos(ph), r * np.sin(th) * np.sin(ph), r * np.cos(th)], axis=-1)
    return origin + p @ axes


# ------------------------------------------------------------------------ interpretation
def _interpret(bulk: BulkData) -> Deck:
    path = bulk.path
    by_name: dict[str, list[Card]] = {}
    for c in bulk.cards:
        by_name.setdefault(c.name, []).append(c)
    warnings: list[str] = []
    unknown = sorted(set(by_name) - set(SUPPORTED_CARDS) - set(IGNORED_CARDS))
    if unknown:
        first = by_name[unknown[0]][0]
        counts = ", ".join(f"{n} ({len(by_name[n])})" for n in unknown)
        raise InputError(f"card(s) not supported: {counts}; the model would not mean what the deck says "
                         f"(supported: {', '.join(SUPPORTED_CARDS)})", file=first.file, key=f"line {first.line}")
    ignored = [n for n in IGNORED_CARDS if n in by_name]
    if ignored:
        warnings.append(f"{path}: ignored (the case file sets solution and loads): "
                        + ", ".join(f"{n} ({len(by_name[n])})" for n in ignored))
    modes = None
    for c in by_name.get("EIGRL", []):
        nd = c.value(3)
        if isinstance(nd, int) and nd > 0:
            modes = nd

    wtmass = 1.0
    coupled_mass = False
    other_params = []
    for c in by_name.get("PARAM", []):
        pname = c.string(0, "N", "")
        if pname == "WTMASS":
            wtmass = c.real(1, "V1", required=True)
            if not wtmass > 0:
                raise c.error(f"WTMASS = {wtmass} must be > 0")
        elif pname == "COUPMASS":
            value = c.value(1)
            if not isinstance(value, (int, float)):
                raise c.error(f"COUPMASS = {c.fields[1].strip() if len(c.fields) > 1 else ''!r}: expected a number")
            coupled_mass = value > 0
        else:
            other_params.append(pname)
    if other_params:
        warnings.append(f"{path}: PARAM {', '.join(sorted(set(other_params)))} ignored")

    systems = _coordinate_systems(by_name.get("CORD2R", []) + by_name.get("CORD2C", []) + by_name.get("CORD2S", []))

    # GRID
    grids = by_name.get("GRID", [])
    if not grids:
        raise InputError("no GRID cards: the deck has no nodes", file=path)
    gid = np.array([c.integer(0, "ID", required=True) for c in grids], np.int64)
    order = np.argsort(gid, kind="stable")
    gid_sorted = gid[order]
    dup = np.flatnonzero(np.diff(gid_sorted) == 0)
    if len(dup):
        raise grids[order[dup[0] + 1]].error(f"GRID {gid_sorted[dup[0]]} is defined twice")
    xyz = np.zeros((len(grids), 3))
    for k in order:
        c = grids[k]
        cp = c.integer(1, "CP", 0)
        x = np.array([c.real(i, n, 0.0) for i, n in ((2, "X1"), (3, "X2"), (4, "X3"))])
        if cp not in systems:
            raise c.error(f"CP = {cp}: no such coordinate system")
        xyz[k] = to_basic(systems[cp], x)
        cd = c.integer(5, "CD", 0)
        if cd not in (0, -1):
            raise c.error(f"CD = {cd}: displacement coordinate systems other than basic are not supported")
        if c.integer(7, "SEID", 0):
            raise c.error("superelements (SEID) are not supported")
    points = xyz[order]
    n_nodes = len(points)

    index_of = dict(zip(gid_sorted.tolist(), range(n_nodes)))

    def node(card: Card, i: int, name: str, required: bool = True) -> int | None:
        g = card.integer(i, name, required=required)
        if g is None or (g == 0 and not required):
            return None
        j = index_of.get(g)
        if j is None:
            raise card.error(f"{name} = {g}: no such GRID")
        return j

    def nodes_of(card: Card, ids, name: str) -> np.ndarray:
        ids = np.asarray(ids, np.int64)
        j = np.searchsorted(gid_sorted, ids).clip(0, n_nodes - 1)
        bad = gid_sorted[j] != ids
        if bad.any():
            raise card.error(f"{name} = {ids[bad][0]}: no such GRID")
        return j

    b = _Build()
    mats = _materials(by_name.get("MAT1", []), warnings, wtmass)

    def material(card: Card, mid: int, what: str) -> str:
        if mid not in mats:
            raise card.error(f"{what} = {mid}: no such MAT1")
        return f"MAT1_{mid}"

    materials: dict[str, dict] = {}

    def use_material(name: str, extra_rho: float = 0.0, suffix: str = "") -> str:
        mid = int(name.split("_")[1])
        m = dict(mats[mid])
        if extra_rho:
            m["rho"] = m["rho"] + extra_rho
            name = f"{name}_{suffix}"
        materials[name] = m
        return name

    _shells(by_name, b, node, material, use_material, warnings, wtmass)
    _beams(by_name, b, node, points, material, use_material, warnings, wtmass)
    _scalar_springs(by_name, b, node, warnings)
    _bushes(by_name, b, node, points, systems, warnings)
    _masses(by_name, b, node, points, systems, wtmass)
    _links(by_name, b, node, nodes_of)
    _supports(by_name, b, node, nodes_of, grids, order, bulk.case_control)
    _gravity(by_name, b, systems, bulk.case_control)

    if coupled_mass:  # PARAM,COUPMASS > 0: consistent mass matrices for shells and beams
        for table in ("shells", "beams"):
            for e in b.tables.get(table, []):
                e["mass"] = "consistent"
    if materials:
        b.tables["materials"] = materials
    cells = {k: (np.concatenate(v) if v else np.zeros((0, {"line": 2, "triangle": 3, "quad": 4, "vertex": 1}[k]),
                                                       np.int64)) for k, v in b.cells.items()}
    cell_sets = {n: {k: np.concatenate(v) for k, v in kinds.items()} for n, kinds in b.cell_sets.items()}
    node_sets = {n: np.unique(np.concatenate(v)) for n, v in b.node_sets.items()}
    cell_ids = {k: np.concatenate(v) for k, v in b.cell_ids.items() if v}
    mesh = Mesh(points=points, cells=cells, cell_sets=cell_sets, node_sets=node_sets, file=path)
    if hasattr(mesh, "node_ids"):  # messages then name GRID and element ids
        mesh.node_ids, mesh.cell_ids = gid_sorted, cell_ids
    return Deck(path=path, mesh=mesh, tables=b.tables, warnings=warnings, grid_ids=gid_sorted, modes=modes)


def _materials(cards: list[Card], warnings: list[str], wtmass: float) -> dict[int, dict]:
    out = {}
    for c in cards:
        mid = c.integer(0, "MID", required=True)
        if mid in out:
            raise c.error(f"MAT1 {mid} is defined twice")
        E = c.real(1, "E")
        G = c.real(2, "G")
        nu = c.real(3, "NU")
        rho = c.real(4, "RHO", 0.0) * wtmass
        if E is None or not E > 0:
            raise c.error("E must be given and > 0 (hullvib's shells and beams need Young's modulus)")
        if nu is None and G is None:
            raise c.error("give NU or G (with both blank Nastran sets them to 0)")
        if nu is None:
            nu = E / (2.0 * G) - 1.0
        if not -1.0 < nu < 0.5:
            raise c.error(f"Poisson's ratio {nu:.6g} (from E and G) must lie in (-1, 0.5)")
        if rho < 0:
            raise c.error(f"RHO = {rho} must be >= 0")
        m = {"E": E, "nu": nu, "rho": rho}
        if G is not None:
            if not G > 0:
                raise c.error(f"G = {G} must be > 0")
            m["G"] = G
        ge = c.real(7, "GE", 0.0)
        if ge:
            warnings.append(f"{c.file}: {c.label}: GE = {ge:g} ignored (damping comes from the case's [damping])")
        out[mid] = m
    return out


def _shells(by_name, b: _Build, node, material, use_material, warnings, wtmass) -> None:
    props = {}
    for c in by_name.get("PSHELL", []):
        pid = c.integer(0, "PID", required=True)
        if pid in props:
            raise c.error(f"PSHELL {pid} is defined twice")
        mid1 = c.integer(1, "MID1")
        t = c.real(2, "T")
        mid2 = c.integer(3, "MID2")
        bend = c.real(4, "12I/T**3", 1.0)
        mid3 = c.integer(5, "MID3")
        tst = c.real(6, "TS/T", 5.0 / 6.0)
        nsm = c.real(7, "NSM", 0.0) * wtmass
        if c.integer(10, "MID4"):
            raise c.error("MID4 (membrane-bending coupling) is not supported")
        if t is None or not t > 0:
            raise c.error("T must be given and > 0")
        if mid1 is None or mid2 is None or mid1 != mid2:
            raise c.error(f"MID1 = {mid1} and MID2 = {mid2}: hullvib's shells take one material for membrane "
                          "and bending (give MID2 = MID1)")
        if abs(bend - 1.0) > 1e-12:
            raise c.error(f"12I/T**3 = {bend:g}: only 1.0 (a homogeneous plate) is supported")
        if mid3 is None:
            warnings.append(f"{c.file}: {c.label}: MID3 blank (no transverse shear in Nastran); hullvib's shells "
                            "include transverse shear (negligible for thin plates)")
        elif mid3 != mid1:
            raise c.error(f"MID3 = {mid3} differs from MID1 = {mid1}")
        if abs(tst - 5.0 / 6.0) > 1e-6:
            warnings.append(f"{c.file}: {c.label}: TS/T = {tst:g} ignored (hullvib uses 5/6)")
        mat = material(c, mid1, "MID1")
        if nsm:
            warnings.append(f"{c.file}: {c.label}: NSM = {nsm:g} kg/m^2 added to the density as NSM/T")
        props[pid] = (mat, t, nsm)
    used = {}
    for name, kind, nn in (("CQUAD4", "quad", 4), ("CTRIA3", "triangle", 3)):
        for c in by_name.get(name, []):
            c.integer(0, "EID", required=True)
            pid = c.integer(1, "PID", required=True)
            if pid not in props:
                raise c.error(f"PID = {pid}: no such PSHELL")
            conn = [node(c, 2 + a, f"G{a + 1}") for a in range(nn)]
            if len(set(conn)) < nn:
                raise c.error("repeated grid in the connectivity")
            zoffs = c.real(7 if nn == 4 else 6, "ZOFFS", 0.0)
            tflag_at, t_at = (9, 10) if nn == 4 else (10, 11)
            tflag = c.integer(tflag_at, "TFLAG", 0)
            ts = [c.real(t_at + a, f"T{a + 1}") for a in range(nn)]
            expected = 1.0 if tflag == 1 else props[pid][1]
            if any(t is not None and abs(t - expected) > 1e-12 * max(abs(expected), 1e-300) for t in ts):
                raise c.error("corner thicknesses T1.. differ from the PSHELL thickness (tapered shells are not "
                              "supported)")
            used.setdefault((pid, zoffs), {}).setdefault(kind, []).append([c.value(0)] + conn)
    by_pid: dict[int, list] = {}
    for (pid, zoffs) in used:
        by_pid.setdefault(pid, []).append(zoffs)
    for (pid, zoffs), kinds in used.items():
        mat, t, nsm = props[pid]
        name = f"PSHELL_{pid}" if len(by_pid[pid]) == 1 else f"PSHELL_{pid}_zoffs_{zoffs:.9g}"
        for kind, rows in kinds.items():
            rows = np.array(rows, np.int64)
            b.add_cells(name, kind, rows[:, 1:], rows[:, 0])
        entry = {"set": name, "material": use_material(mat, nsm / t, f"PSHELL_{pid}"), "thickness": t}
        if zoffs:
            entry["offset"] = zoffs
        b.entry("shells", entry)


_PBARL_SHAPES = {"ROD": 1, "TUBE": 2, "BAR": 2, "BOX": 4}


def _section_from_l(c: Card, kind: str, dims: list[float]) -> dict:
    """PBARL / PBEAML dimensions -> a hullvib section (figures of PBARL in the MSC QRG: DIM1 along z, DIM2 along y)."""
    if kind == "ROD":
        return {"shape": "circle", "d": 2.0 * dims[0]}
    if kind == "TUBE":
        r1, r2 = dims
        if not r2 < r1:
            raise c.error(f"TUBE inner radius DIM2 = {r2:g} must be less than the outer radius DIM1 = {r1:g}")
        if r2 == 0:
            return {"shape": "circle", "d": 2.0 * r1}
        return {"shape": "tube", "d": 2.0 * r1, "t": r1 - r2}
    if kind == "BAR":
        return {"shape": "rect", "b": dims[1], "h": dims[0]}
    if kind == "BOX":
        if abs(dims[2] - dims[3]) > 1e-12 * max(dims[2], dims[3]):
            raise c.error(f"BOX with walls {dims[2]:g} and {dims[3]:g}: hullvib's box has one wall thickness")
        if not 2.0 * dims[2] < min(dims[0], dims[1]):
            raise c.error(f"BOX wall {dims[2]:g} must be less than half of DIM1 = {dims[0]:g} and DIM2 = {dims[1]:g}")
        return {"shape": "box", "b": dims[1], "h": dims[0], "t": dims[2]}
    raise c.error(f"TYPE = {kind}: supported section types are {', '.join(_PBARL_SHAPES)}")


def _beam_properties(by_name, material, warnings, wtmass) -> dict:
    """pid -> (card name, material name, section dict (explicit or shape), nsm per length, area)."""
    from .elements.sections import section_properties

    props = {}

    def add(c, pid, value):
        if pid in props:
            raise c.error(f"property {pid} is defined twice (as {props[pid][0]} and {c.name})")
        props[pid] = value

    def explicit(c, A, I1, I2, I12, J, K1, K2):
        for n, v in (("A", A), ("I1", I1), ("I2", I2), ("J", J)):
            if v is None or not v > 0:
                raise c.error(f"{n} must be given and > 0")
        if I12:
            raise c.error(f"I12 = {I12:g}: unsymmetric sections are not supported")
        return {"shape": "explicit", "A": A, "Iy": I2, "Iz": I1, "J": J, "Asy": K1 * A, "Asz": K2 * A}

    for c in by_name.get("PBAR", []):
        pid = c.integer(0, "PID", required=True)
        mat = material(c, c.integer(1, "MID", required=True), "MID")
        A, I1, I2, J = (c.real(i, n) for i, n in ((2, "A"), (3, "I1"), (4, "I2"), (5, "J")))
        nsm = c.real(6, "NSM", 0.0) * wtmass
        K1, K2, I12 = c.real(16, "K1", 0.0), c.real(17, "K2", 0.0), c.real(18, "I12", 0.0)
        add(c, pid, ("PBAR", mat, explicit(c, A, I1, I2, I12, J, K1, K2), nsm, A))
    for c in by_name.get("PBEAM", []):
        pid = c.integer(0, "PID", required=True)
        mat = material(c, c.integer(1, "MID", required=True), "MID")
        station = [c.real(i, n, 0.0) for i, n in ((2, "A"), (3, "I1"), (4, "I2"), (5, "I12"), (6, "J"), (7, "NSM"))]
        i = 8
        if isinstance(c.value(i), str):
            pass  # no C..F line for end A
        elif len(c) > 8:
            i = 16
        while isinstance(c.value(i), str) and c.value(i) in ("YES", "YESA", "NO"):
            so = c.value(i)
            other = [c.real(i + k, n, 0.0) for k, n in ((2, "A"), (3, "I1"), (4, "I2"), (5, "I12"), (6, "J"),
                                                        (7, "NSM"))]
            if any(abs(a - o) > 1e-12 * max(abs(a), 1e-300) for a, o in zip(station, other)):
                raise c.error("tapered PBEAM (stations with other values than end A) is not supported")
            i += 16 if so == "YES" else 8
        K1, K2 = c.real(i, "K1", 1.0), c.real(i + 1, "K2", 1.0)
        A, I1, I2, I12, J, nsm = station
        add(c, pid, ("PBEAM", mat, explicit(c, A, I1, I2, I12, J, K1, K2), nsm * wtmass, A))
    for name in ("PBARL", "PBEAML"):
        for c in by_name.get(name, []):
            pid = c.integer(0, "PID", required=True)
            mat = material(c, c.integer(1, "MID", required=True), "MID")
            kind = c.string(3, "TYPE")
            if kind not in _PBARL_SHAPES:
                raise c.error(f"TYPE = {kind}: supported section types are {', '.join(_PBARL_SHAPES)}")
            nd = _PBARL_SHAPES[kind]
            vals = [c.value(k) for k in range(8, len(c))]
            dims = [float(v) if isinstance(v, (int, float)) else None for v in vals[:nd]]
            if len(dims) < nd or any(d is None or not d > 0 for d in dims):
                raise c.error(f"{kind} needs {nd} positive dimensions DIM1..DIM{nd}")
            rest = vals[nd:]
            nsm = float(rest[0]) if rest and isinstance(rest[0], (int, float)) else 0.0
            if name == "PBEAML" and len(rest) > 1:  # further stations: SO, X/XB, DIM..., NSM
                k = 1
                while k < len(rest):
                    if not isinstance(rest[k], str):
                        raise c.error("cannot read the stations after end A (expected SO = YES or NO)")
                    st = rest[k + 2: k + 2 + nd]
                    if not all(isinstance(v, (int, float)) for v in st):
                        raise c.error("cannot read the dimensions of a station after end A")
                    st = [float(v) for v in st]
                    if st != dims:
                        raise c.error("tapered PBEAML (stations with other dimensions than end A) is not supported")
                    k += 3 + nd
            section = _section_from_l(c, kind, dims)
            A = float(section_properties(**section)["A"])
            add(c, pid, (name, mat, section, nsm * wtmass, A))
    return props


def _beams(by_name, b: _Build, node, points, material, use_material, warnings, wtmass) -> None:
    props = _beam_properties(by_name, material, warnings, wtmass)
    for pid, (name, _, _, nsm, _) in props.items():
        if nsm:
            warnings.append(f"{by_name[name][0].file}: {name} {pid}: NSM = {nsm:g} kg/m added to the density as NSM/A")
    elems = []  # (pid, ga, gb, v)
    for cname in ("CBAR", "CBEAM"):
        for c in by_name.get(cname, []):
            c.integer(0, "EID", required=True)
            pid = c.integer(1, "PID", required=True)
            if pid not in props:
                raise c.error(f"PID = {pid}: no such PBAR, PBARL, PBEAM or PBEAML")
            if (cname == "CBAR") != (props[pid][0] in ("PBAR", "PBARL")):
                raise c.error(f"{cname} cannot refer to {props[pid][0]} {pid}")
            ga, gb = node(c, 2, "GA"), node(c, 3, "GB")
            if ga == gb:
                raise c.error("GA = GB: zero-length beam")
            x1 = c.value(4)
            if isinstance(x1, int) and c.blank(5) and c.blank(6):
                g0 = node(c, 4, "G0")
                v = points[g0] - points[ga]
            else:
                v = np.array([c.real(4, "X1", 0.0), c.real(5, "X2", 0.0), c.real(6, "X3", 0.0)])
            if not np.any(v):
                raise c.error("no orientation vector (X1, X2, X3 or G0)")
            offt = c.value(7)
            if isinstance(offt, str) and offt not in ("GGG", "BGG", "GGO", "BGO", "GOG", "BOG", "GOO", "BOO"):
                raise c.error(f"OFFT = {offt}: not understood")
            if isinstance(offt, int) and cname == "CBEAM":
                raise c.error("BIT (warping) is not supported")
            if c.value(8) or c.value(9):
                raise c.error("pin flags PA/PB are not supported")
            wa = np.array([c.real(k, "W%dA" % (k - 9), 0.0) for k in (10, 11, 12)])
            wb = np.array([c.real(k, "W%dB" % (k - 12), 0.0) for k in (13, 14, 15)])
            if np.abs(wa - wb).max() > 1e-12 * max(np.abs(wa).max(), np.abs(wb).max()):
                raise c.error("offset vectors WA and WB differ: hullvib's beam offset is the same at both ends")
            in_element = isinstance(offt, str) and offt[1] == "O"
            if in_element and offt[2] != "O":
                raise c.error(f"OFFT = {offt}: the offsets at A and B in different systems are not supported")
            if cname == "CBEAM" and (c.value(16) or c.value(17)):
                raise c.error("warping scalar points SA/SB are not supported")
            elems.append((pid, ga, gb, v, c, wa, in_element))
    if not elems:
        return
    pid = np.array([e[0] for e in elems])
    eids = np.array([e[4].value(0) for e in elems], np.int64)
    conn = np.array([(e[1], e[2]) for e in elems], np.int64)
    v = np.array([e[3] for e in elems], float)
    axis = points[conn[:, 1]] - points[conn[:, 0]]
    length = np.linalg.norm(axis, axis=1)
    short = length <= 1e-12 * max(float(np.ptp(points, axis=0).max()), 1e-300)
    if short.any():
        raise elems[int(np.argmax(short))][4].error("GA and GB are at the same point: zero-length beam")
    axis /= length[:, None]
    z = np.cross(axis, v)
    zn = np.linalg.norm(z, axis=1)
    if (zn <= 1e-9 * np.linalg.norm(v, axis=1)).any():
        raise elems[int(np.argmin(zn))][4].error("orientation vector parallel to the beam axis")
    z /= zn[:, None]
    y = np.cross(z, axis)
    # offsets WA = WB: global components, or element components (OFFT xOO) turned to global
    offset = np.array([e[5] for e in elems], float)
    in_element = np.array([e[6] for e in elems])
    if in_element.any():
        local = offset[in_element]
        offset[in_element] = (local[:, [0]] * axis[in_element] + local[:, [1]] * y[in_element]
                              + local[:, [2]] * z[in_element])
    key_w = np.round(offset, 12)
    # hullvib's default orientation: global z, or global y for members within ~8 degrees of vertical
    vertical = np.abs(axis[:, 2]) > 0.99
    zd = np.where(vertical[:, None], np.array([[0.0, 1.0, 0.0]]), np.array([[0.0, 0.0, 1.0]]))
    zd = zd - np.einsum("ij,ij->i", zd, axis)[:, None] * axis
    zd /= np.linalg.norm(zd, axis=1, keepdims=True)
    tol = 1e-9
    default = np.abs(np.abs(np.einsum("ij,ij->i", z, zd)) - 1.0) < tol
    swapped = ~default & (np.abs(np.abs(np.einsum("ij,ij->i", y, zd)) - 1.0) < tol)
    other = ~default & ~swapped
    canon = np.where((z[:, [0]] < 0) | ((z[:, [0]] == 0) & (z[:, [1]] < 0)) |
                     ((z[:, [0]] == 0) & (z[:, [1]] == 0) & (z[:, [2]] < 0)), -z, z)
    key_o = np.round(canon, 9)
    for p in np.unique(pid):
        cname, mat, section, nsm, area = props[int(p)]
        groups = []
        sel = pid == p
        if (sel & default).any():
            groups.append(("", sel & default, section, None))
        if (sel & swapped).any():
            groups.append(("_swapped", sel & swapped, _swap_section(section), None))
        if (sel & other).any():
            vecs, inv = np.unique(key_o[sel & other], axis=0, return_inverse=True)
            idx = np.flatnonzero(sel & other)
            for j, vec in enumerate(vecs):
                groups.append((f"_orient{j + 1}", np.isin(np.arange(len(pid)), idx[inv.ravel() == j]), section,
                               canon[idx[inv.ravel() == j][0]]))
        split = []  # the groups again, one per distinct offset
        for suffix, mask, sec, orient in groups:
            offs, inv = np.unique(key_w[mask], axis=0, return_inverse=True)
            idx = np.flatnonzero(mask)
            for j, w in enumerate(offs):
                sub = np.zeros(len(pid), bool)
                sub[idx[inv.ravel() == j]] = True
                split.append((suffix + (f"_offset{j + 1}" if len(offs) > 1 else ""), sub, sec, orient,
                              offset[idx[inv.ravel() == j][0]]))
        for suffix, mask, sec, orient, w in split:
            name = f"{cname}_{int(p)}{suffix}" if len(split) > 1 else f"{cname}_{int(p)}"
            b.add_cells(name, "line", conn[mask], eids[mask])
            entry = {"set": name, "material": use_material(mat, nsm / area, f"{cname}_{int(p)}"),
                     "section": dict(sec)}
            if orient is not None:
                entry["orientation"] = [float(x) for x in orient]
            if np.any(w):
                entry["offset"] = [float(x) for x in w]
            b.entry("beams", entry)


def _swap_section(section: dict) -> dict:
    """The same section with local y and z exchanged (a beam turned by 90 degrees about its axis)."""
    s = dict(section)
    if s["shape"] == "explicit":
        s["Iy"], s["Iz"] = section["Iz"], section["Iy"]
        s["Asy"], s["Asz"] = section["Asz"], section["Asy"]
    elif s["shape"] in ("rect", "box"):
        s["b"], s["h"] = section["h"], section["b"]
    return s


def _scalar_springs(by_name, b: _Build, node, warnings) -> None:
    """CELAS1 / CELAS2 (stiffness) and CDAMP2 (damping): combined per node pair into 6-vectors."""
    pelas = {}
    for c in by_name.get("PELAS", []):
        for off in (0, 4):
            if c.blank(off):
                continue
            pid = c.integer(off, "PID", required=True)
            pelas[pid] = c.real(off + 1, "K", required=True)
            if c.real(off + 2, "GE", 0.0):
                warnings.append(f"{c.file}: {c.label}: GE ignored (damping comes from the case's [damping])")
    for table, value_key, cards in (("springs", "stiffness", ("CELAS1", "CELAS2")), ("dampers", "damping", ("CDAMP2",))):
        pairs: dict[tuple, dict] = {}   # (a, b or -1) -> {"k": (6,), "base": name}
        for cname in cards:
            for c in by_name.get(cname, []):
                c.integer(0, "EID", required=True)
                if cname == "CELAS1":
                    pid = c.integer(1, "PID", required=True)
                    if pid not in pelas:
                        raise c.error(f"PID = {pid}: no such PELAS")
                    k, base = pelas[pid], f"PELAS_{pid}"
                else:
                    k, base = c.real(1, "K" if cname == "CELAS2" else "B", required=True), cname
                    if cname == "CELAS2" and c.real(6, "GE", 0.0):
                        warnings.append(f"{c.file}: {c.label}: GE ignored (damping comes from the case's [damping])")
                if k < 0:
                    raise c.error(f"negative value {k:g} is not supported")
                g1, g2 = node(c, 2, "G1", required=False), node(c, 4, "G2", required=False)
                c1, c2 = c.integer(3, "C1", 0), c.integer(5, "C2", 0)
                if g1 is None and g2 is None:
                    raise c.error("no grid (G1, G2)")
                if g1 is None:
                    g1, c1, g2, c2 = g2, c2, None, 0
                if g2 is not None and c1 != c2:
                    raise c.error(f"C1 = {c1} and C2 = {c2}: only a spring between the same component of two grids "
                                  "is supported")
                if g2 == g1:
                    raise c.error("G1 = G2")
                if not 1 <= c1 <= 6:
                    raise c.error(f"component {c1} must be 1..6")
                key = (g1, -1 if g2 is None else g2)
                item = pairs.setdefault(key, {"k": np.zeros(6), "base": base, "eid": c.value(0)})
                item["k"][c1 - 1] += k
        groups: dict[tuple, list] = {}
        for (ga, gb), item in pairs.items():
            groups.setdefault((item["base"], gb < 0, tuple(item["k"])), []).append((ga, gb, item["eid"]))
        count: dict[tuple, int] = {}
        for base, ground, _ in groups:
            count[(base, ground)] = count.get((base, ground), 0) + 1
        seen: dict[tuple, int] = {}
        for (base, ground, kvec), members in groups.items():
            seen[(base, ground)] = seen.get((base, ground), 0) + 1
            name = base + (f"_{seen[(base, ground)]}" if count[(base, ground)] > 1 else "") + ("_ground" if ground else "")
            if ground:
                b.add_nodes(name, [m[0] for m in members])
                b.entry(table, {"nodes": name, value_key: [float(x) for x in kvec]})
            else:
                rows = np.array(members, np.int64)
                b.add_cells(name, "line", rows[:, :2], rows[:, 2])
                b.entry(table, {"set": name, value_key: [float(x) for x in kvec]})


def _bushes(by_name, b: _Build, node, points, systems, warnings) -> None:
    pbush = {}
    for c in by_name.get("PBUSH", []):
        pid = c.integer(0, "PID", required=True)
        k = np.zeros(6)
        d = np.zeros(6)
        for line in range(0, (len(c) + 7) // 8):
            word = c.value(8 * line + 1)
            vals = [c.real(8 * line + 2 + j, f"{word}{j + 1}", 0.0) if word in ("K", "B") else 0.0 for j in range(6)]
            if word == "K":
                k = np.array(vals)
            elif word == "B":
                d = np.array(vals)
            elif word == "GE":
                if c.real(8 * line + 2, "GE1", 0.0):
                    warnings.append(f"{c.file}: {c.label}: GE ignored (damping comes from the case's [damping])")
            elif word is not None:
                raise c.error(f"{word} line is not supported (K, B and GE are)")
        if (k < 0).any() or (d < 0).any():
            raise c.error("negative K or B is not supported")
        pbush[pid] = (k, d)
    groups: dict[tuple, list] = {}
    for c in by_name.get("CBUSH", []):
        c.integer(0, "EID", required=True)
        pid = c.integer(1, "PID", required=True)
        if pid not in pbush:
            raise c.error(f"PID = {pid}: no such PBUSH")
        k, d = pbush[pid]
        ga, gb = node(c, 2, "GA"), node(c, 3, "GB", required=False)
        cid = c.value(7)
        x1 = c.value(4)
        has_orient = x1 is not None or not c.blank(5) or not c.blank(6)
        if any(not c.blank(i) for i in range(8, 13)):
            raise c.error("S, OCID and S1..S3 (spring location) are not supported")
        if cid is not None:
            cid = c.integer(7, "CID")
            if cid not in systems:
                raise c.error(f"CID = {cid}: no such coordinate system")
            if systems[cid][0] != "R" or not np.allclose(systems[cid][2], np.eye(3), atol=1e-12):
                raise c.error(f"CID = {cid}: only element axes along the basic axes are supported")
            axes = "global"
        elif gb is None or np.allclose(points[ga], points[gb]):
            raise c.error("coincident or grounded CBUSH needs CID")
        else:
            ex = points[gb] - points[ga]
            ex /= np.linalg.norm(ex)
            transverse_iso = k[1] == k[2] and k[4] == k[5] and d[1] == d[2] and d[4] == d[5]
            if has_orient:
                if isinstance(x1, int) and c.blank(5) and c.blank(6):
                    v = points[node(c, 4, "GO")] - points[ga]
                else:
                    v = np.array([c.real(4, "X1", 0.0), c.real(5, "X2", 0.0), c.real(6, "X3", 0.0)])
                ey = v - (v @ ex) * ex
                if np.linalg.norm(ey) <= 1e-9 * np.linalg.norm(v):
                    raise c.error("orientation vector parallel to GA-GB")
                ey /= np.linalg.norm(ey)
                ref = np.array([0.0, 0.0, 1.0]) if abs(ex[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
                hy = np.cross(ref, ex)
                hy /= np.linalg.norm(hy)
                if abs(abs(hy @ ey) - 1.0) > 1e-9 and not transverse_iso:
                    raise c.error("element y axis differs from hullvib's element axes (y normal to global z) and "
                                  "K2 != K3 or K5 != K6; give CID = 0 for basic axes")
            elif not transverse_iso:
                raise c.error("no CID and no orientation vector, with K2 != K3 or K5 != K6")
            axes = "element"
        if d.any() and axes != "global":
            raise c.error("PBUSH B (damping) needs basic axes (CID = 0)")
        groups.setdefault((pid, axes, gb is None), []).append((ga, -1 if gb is None else gb, c.value(0)))
    per_pid: dict[int, int] = {}
    for pid, _, _ in groups:
        per_pid[pid] = per_pid.get(pid, 0) + 1
    for (pid, axes, ground), members in groups.items():
        k, d = pbush[pid]
        name = f"PBUSH_{pid}" + (f"_{axes}" if per_pid[pid] > 1 else "") + ("_ground" if ground else "")
        if ground:
            b.add_nodes(name, [m[0] for m in members])
            ref = {"nodes": name}
        else:
            rows = np.array(members, np.int64)
            b.add_cells(name, "line", rows[:, :2], rows[:, 2])
            ref = {"set": name}
        if k.any() or not d.any():
            b.entry("springs", {**ref, "stiffness": [float(x) for x in k], "axes": axes})
        if d.any():
            b.entry("dampers", {**ref, "damping": [float(x) for x in d]})


def _masses(by_name, b: _Build, node, points, systems, wtmass) -> None:
    plain: dict[float, list] = {}
    for c in by_name.get("CONM2", []):
        eid = c.integer(0, "EID", required=True)
        g = node(c, 1, "G")
        cid = c.integer(2, "CID", 0)
        m = c.real(3, "M", 0.0) * wtmass
        x = np.array([c.real(4, "X1", 0.0), c.real(5, "X2", 0.0), c.real(6, "X3", 0.0)])
        if cid == -1:
            x = x - points[g]
        if np.abs(x).max() > 1e-12 * max(np.ptp(points, axis=0).max(), 1.0):
            raise c.error("offset mass (X1..X3) is not supported: put a GRID at the mass and tie it with RBE2/RBE3")
        inertia = np.array([c.real(i, n, 0.0) for i, n in ((8, "I11"), (9, "I21"), (10, "I22"), (11, "I31"),
                                                           (12, "I32"), (13, "I33"))]) * wtmass
        if inertia[[1, 3, 4]].any():
            raise c.error("products of inertia I21, I31, I32 are not supported")
        if inertia.any() and cid not in (0, -1):
            if cid not in systems or not np.allclose(systems[cid][2], np.eye(3), atol=1e-12):
                raise c.error(f"CID = {cid}: inertia in a rotated system is not supported")
        if not m > 0:
            raise c.error(f"M = {m:g} must be > 0")
        if (inertia < 0).any():
            raise c.error("negative moments of inertia")
        if inertia.any():
            name = f"CONM2_{eid}"
            b.add_nodes(name, [g])
            b.entry("masses", {"nodes": name, "mass": m, "inertia": [float(inertia[0]), float(inertia[2]),
                                                                       float(inertia[5])], "name": name})
        else:
            plain.setdefault(m, []).append((eid, g))
    for m, items in plain.items():
        name = f"CONM2_{items[0][0]}" + (f"_and_{len(items) - 1}_more" if len(items) > 1 else "")
        nodes = [g for _, g in items]
        if len(set(nodes)) != len(nodes):
            dup = next(n for n in nodes if nodes.count(n) > 1)
            raise InputError(f"several CONM2 of {m:g} on one GRID; add them up into one CONM2",
                             file=by_name["CONM2"][0].file, key=f"CONM2 on node {dup + 1}")
        b.add_nodes(name, nodes)
        if len(items) == 1:
            b.entry("masses", {"nodes": name, "mass": m, "name": name})
        else:
            b.entry("masses", {"nodes": name, "mass": m * len(items), "distribute": "equal", "name": name})


def _int_list(c: Card, start: int, stop_words=("UM", "ALPHA", "TREF")) -> tuple[list[int], int]:
    """Integers from field ``start`` (blanks skipped, ``THRU`` ranges expanded) until a real or a keyword."""
    out, i = [], start
    while i < len(c):
        v = c.value(i)
        if v is None:
            i += 1
            continue
        if isinstance(v, str):
            if v == "THRU" and out and isinstance(c.value(i + 1), int):
                out.extend(range(out[-1] + 1, c.value(i + 1) + 1))
                i += 2
                continue
            if v in stop_words:
                break
            raise c.error(f"field {i + 2} = {v!r}: expected a grid id")
        if isinstance(v, float):
            break
        out.append(v)
        i += 1
    return out, i


def _links(by_name, b: _Build, node, nodes_of) -> None:
    for c in by_name.get("RBE2", []):
        eid = c.integer(0, "EID", required=True)
        gn = node(c, 1, "GN")
        cm = str(c.integer(2, "CM", required=True))
        if sorted(cm) != sorted(_ALL_DOFS):
            raise c.error(f"CM = {cm}: hullvib's rigid links tie all six DOFs (give CM = 123456)")
        ids, _ = _int_list(c, 3)
        if not ids:
            raise c.error("no dependent grids GM")
        b.add_nodes(f"RBE2_{eid}_master", [gn])
        b.add_nodes(f"RBE2_{eid}", nodes_of(c, ids, "GM"))
        b.entry("rigid_links", {"master": f"RBE2_{eid}_master", "slaves": f"RBE2_{eid}"})
    for c in by_name.get("RBE3", []):
        eid = c.integer(0, "EID", required=True)
        ref = node(c, 2, "REFGRID")
        refc = str(c.integer(3, "REFC", required=True))
        if sorted(refc) != sorted(_ALL_DOFS):
            raise c.error(f"REFC = {refc}: only 123456 is supported")
        i = 4
        weights, grids = [], []
        while i < len(c):
            v = c.value(i)
            if v is None:
                i += 1
                continue
            if isinstance(v, str):
                raise c.error(f"{v} is not supported (only WT, C, G groups)")
            w = c.real(i, "WT")
            comp = str(c.integer(i + 1, "C", required=True))
            if sorted(comp) != ["1", "2", "3"]:
                raise c.error(f"C = {comp}: only the translations 123 of the independent grids are supported")
            ids, i = _int_list(c, i + 2)
            weights.append(w)
            grids.extend(ids)
        if not grids:
            raise c.error("no independent grids")
        if any(abs(w - weights[0]) > 1e-12 * abs(weights[0]) for w in weights):
            raise c.error(f"weights {sorted(set(weights))}: only equal weights are supported")
        b.add_nodes(f"RBE3_{eid}_ref", [ref])
        b.add_nodes(f"RBE3_{eid}", nodes_of(c, grids, "G"))
        b.entry("distributing_links", {"reference": f"RBE3_{eid}_ref", "nodes": f"RBE3_{eid}"})


def _select(cards: list[Card], case_control: dict, word: str, what: str) -> list[Card]:
    sids = sorted({c.integer(0, "SID", required=True) for c in cards})
    if len(sids) <= 1:
        return cards
    chosen = case_control.get(word)
    if chosen is None:
        raise cards[0].error(f"several {what} sets ({', '.join(map(str, sids))}) and no {word} = in the case control")
    return [c for c in cards if c.value(0) == chosen]


def _supports(by_name, b: _Build, node, nodes_of, grids, order, case_control) -> None:
    fixed: dict[str, list] = {}
    spc = by_name.get("SPC1", []) + by_name.get("SPC", [])
    for c in _select(spc, case_control, "SPC", "SPC/SPC1") if spc else []:
        if c.name == "SPC1":
            comp = str(c.integer(1, "C", required=True))
            ids, _ = _int_list(c, 2)
            if not ids:
                raise c.error("no grids")
            pairs = [(comp, nodes_of(c, ids, "G"))]
        else:
            pairs = []
            for off in (1, 4):
                if c.blank(off):
                    continue
                g = node(c, off, "G")
                if c.real(off + 2, "D", 0.0):
                    raise c.error("enforced displacement D is not supported (only D = 0)")
                pairs.append((str(c.integer(off + 1, "C", required=True)), [g]))
        for comp, nodes in pairs:
            if not comp or any(ch not in _ALL_DOFS for ch in comp):
                raise c.error(f"component {comp}: use digits 1..6")
            fixed.setdefault("".join(sorted(set(comp))), []).extend(np.atleast_1d(nodes).tolist())
    rank = np.empty(len(order), np.int64)
    rank[order] = np.arange(len(order))
    for k, c in enumerate(grids):
        ps = c.integer(6, "PS", 0)
        if ps:
            comp = str(ps)
            if any(ch not in _ALL_DOFS for ch in comp):
                raise c.error(f"PS = {comp}: use digits 1..6")
            fixed.setdefault("".join(sorted(set(comp))), []).append(int(rank[k]))
    per_node: dict[int, set] = {}
    for comp, nodes in fixed.items():
        for n in nodes:
            per_node.setdefault(n, set()).update(comp)
    by_comp: dict[str, list] = {}
    for n, comp in per_node.items():
        by_comp.setdefault("".join(sorted(comp)), []).append(n)
    for comp, nodes in sorted(by_comp.items()):
        name = f"SPC_{comp}"
        b.add_nodes(name, nodes)
        fix = "all" if comp == _ALL_DOFS else [DOF_NAMES[int(ch) - 1] for ch in comp]
        b.entry("supports", {"nodes": name, "fix": fix})


def _gravity(by_name, b: _Build, systems, case_control) -> None:
    cards = by_name.get("GRAV", [])
    if not cards:
        return
    g = np.zeros(3)
    for c in _select(cards, case_control, "LOAD", "GRAV"):
        cid = c.integer(1, "CID", 0)
        if cid not in systems:
            raise c.error(f"CID = {cid}: no such coordinate system")
        a = c.real(2, "A", required=True)
        n = np.array([c.real(3, "N1", 0.0), c.real(4, "N2", 0.0), c.real(5, "N3", 0.0)])
        if not n.any():
            raise c.error("direction N1, N2, N3 is zero")
        if c.integer(6, "MB", 0):
            raise c.error("MB (main-bulk coordinates) is not supported")
        g += a * (n @ systems[cid][2])
    b.entry("loads", {"gravity": [float(x) for x in g]})


# ------------------------------------------------------------------------ case merge
#: the key that identifies an entry of each array table, for TOML entries overriding deck entries
_IDENTITY = {"shells": ("set",), "beams": ("set",), "springs": ("set", "nodes"), "dampers": ("set", "nodes"),
             "masses": ("nodes",), "rigid_links": ("slaves",), "distributing_links": ("nodes",),
             "supports": ("nodes",), "loads": ()}


def merge_deck_tables(data: dict, sources: dict, deck_path: str) -> None:
    """Put the deck's tables under the case's: a case entry naming a deck set updates it key by key.

    ``[materials.MAT1_1]`` in the case updates the deck material key by key; a ``[[shells]]``
    (``[[beams]]``, ...) entry whose ``set`` (or ``nodes``) names a deck entry's set updates that
    entry; other case entries are added. A case ``gravity`` load replaces the deck's GRAV.
    ``sources`` (top-level key or ``table[i]`` -> file) is updated to match.
    """
    deck = read_deck(deck_path)
    tables = deck.tables
    mats = dict(tables.get("materials", {}))
    for name, m in (data.get("materials") or {}).items():
        mats[name] = {**mats.get(name, {}), **m} if isinstance(m, dict) else m
    if mats:
        data["materials"] = mats
        sources.setdefault("materials", deck_path)
    for table, ident in _IDENTITY.items():
        deck_entries = [dict(e) for e in tables.get(table, [])]
        if not deck_entries:
            continue
        case_entries = data.get(table)
        if case_entries is not None and not isinstance(case_entries, list):
            continue  # the schema reports the wrong type
        case_entries = case_entries or []
        if table == "loads" and any(isinstance(e, dict) and "gravity" in e for e in case_entries):
            deck_entries = [e for e in deck_entries if "gravity" not in e]
        origin = [deck_path] * len(deck_entries)
        added = []
        for i, e in enumerate(case_entries):
            src = sources.get(f"{table}[{i}]", sources.get(table, deck_path))
            hit = None
            if isinstance(e, dict):
                for key in ident:
                    if key in e:
                        hit = next((j for j, d in enumerate(deck_entries) if d.get(key) == e[key]), None)
                        break
            if hit is None:
                added.append((e, src))
            else:
                deck_entries[hit].update(e)
                origin[hit] = src
        data[table] = deck_entries + [e for e, _ in added]
        for i, src in enumerate(origin + [s for _, s in added]):
            sources[f"{table}[{i}]"] = src
        sources.setdefault(table, deck_path)


# ------------------------------------------------------------------------ writing
def write_deck(path: str, model, *, title: str = "hullvib model", modes: int = 10) -> list[str]:
    """Write a built :class:`~hullvib.model.Model` as a Nastran deck (SOL 103); returns warnings.

    Nodes (mesh and reference nodes) become GRIDs 1..n; per-element property arrays are
    grouped into PSHELL / PBEAM / PBUSH / MAT1 by equal values; lumped masses are CONM2
    (one per node), links RBE2 / RBE3, supports SPC1 (set 1), gravity GRAV (set 1).
    Nonlinear springs and dampers and nodal forces cannot be written: they are named in the
    returned warnings.
    """
    from .io_utils import atomic_write_text

    warnings = []
    out: list[str] = []
    card = out.append
    nn = model.n_nodes
    pts = model.points
    for i in range(nn):
        card(large_field_card("GRID", [i + 1, 0, pts[i, 0], pts[i, 1], pts[i, 2]]))
    eid = [0]

    def next_eid():
        eid[0] += 1
        return eid[0]

    mats: dict[tuple, int] = {}

    def mat_id(E, nu, rho, G=None) -> int:
        key = (float(E), None if nu is None else float(nu), float(rho), None if G is None else float(G))
        if key not in mats:
            mats[key] = len(mats) + 1
        return mats[key]

    pid = [0]
    groups = model.groups
    for kind, cname in (("quad", "CQUAD4"), ("tria", "CTRIA3")):
        g = groups.get(kind)
        if g is None:
            continue
        p = g.props
        rows = np.column_stack([p["thickness"], p["E"], p["nu"], p["rho"]])
        uniq, inv = np.unique(rows, axis=0, return_inverse=True)
        pids = []
        for t, E, nu, rho in uniq:
            pid[0] += 1
            m = mat_id(E, nu, rho)
            card(large_field_card("PSHELL", [pid[0], m, t, m, 1.0, m]))
            pids.append(pid[0])
        for e in range(g.n):
            conn = [int(n) + 1 for n in g.conn[e]]
            zoffs = float(p["offset"][e])
            fields = [next_eid(), pids[inv.ravel()[e]]] + conn + [None] * (4 - len(conn))
            if cname == "CQUAD4":
                fields = fields[:6] + [None, zoffs if zoffs else None]
            else:
                fields = fields[:5] + [None, zoffs if zoffs else None]
            card(large_field_card(cname, fields))
    g = groups.get("beam")
    if g is not None:
        p = g.props
        rows = np.column_stack([p[k] for k in ("A", "Iy", "Iz", "J", "Asy", "Asz", "E", "G", "rho")])
        uniq, inv = np.unique(rows, axis=0, return_inverse=True)
        pids = []
        for A, Iy, Iz, J, Asy, Asz, E, G, rho in uniq:
            pid[0] += 1
            nu = E / (2.0 * G) - 1.0
            m = mat_id(E, nu if -1.0 < nu < 0.5 else None, rho, G)
            card(large_field_card("PBEAM", [pid[0], m, A, Iz, Iy, 0.0, J, 0.0] + [None] * 8 + [Asy / A, Asz / A]))
            pids.append(pid[0])
        xyz = pts[g.conn]
        axis = xyz[:, 1] - xyz[:, 0]
        axis /= np.linalg.norm(axis, axis=1, keepdims=True)
        v = np.cross(p["orientation"], axis)  # local y = z x x
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        offsets = p.get("offset", np.zeros((g.n, 3)))
        for e in range(g.n):
            w = [float(x) for x in offsets[e]] if np.any(offsets[e]) else []
            card(large_field_card("CBEAM", [next_eid(), pids[inv.ravel()[e]], int(g.conn[e, 0]) + 1,
                                            int(g.conn[e, 1]) + 1, v[e, 0], v[e, 1], v[e, 2]]
                                  + ([None, None, None] + w + w if w else [])))
    for kind, value in (("spring", "k"), ("damper", "c")):
        g = groups.get(kind)
        if g is None:
            continue
        p = g.props
        values = p[value]
        element_axes = "axes" in p
        uniq, inv = np.unique(values, axis=0, return_inverse=True)
        pids = []
        for row in uniq:
            pid[0] += 1
            card(large_field_card("PBUSH", [pid[0], "K" if kind == "spring" else "B"] + [float(x) for x in row]))
            pids.append(pid[0])
        for e in range(g.n):
            a, bb = int(g.conn[e, 0]) + 1, int(g.conn[e, 1]) + 1
            if element_axes:
                ey = p["axes"][e, 1]
                card(large_field_card("CBUSH", [next_eid(), pids[inv.ravel()[e]], a, bb, ey[0], ey[1], ey[2]]))
            else:
                card(large_field_card("CBUSH", [next_eid(), pids[inv.ravel()[e]], a, bb, None, None, None, 0]))
    for kind, value, cname in (("ground_spring", "k", "CELAS2"), ("ground_damper", "c", "CDAMP2")):
        g = groups.get(kind)
        if g is None:
            continue
        vals = g.props[value]
        for e in range(g.n):
            for comp in range(6):
                if vals[e, comp]:
                    card(large_field_card(cname, [next_eid(), float(vals[e, comp]), int(g.conn[e, 0]) + 1, comp + 1]))
    for kind in ("nl_spring", "nl_damper"):
        g = groups.get(kind)
        if g is not None:
            names = sorted({model.element_sets[s] for s in np.unique(g.set_id)})
            warnings.append(f"nonlinear {'springs' if kind == 'nl_spring' else 'dampers'} not written (Nastran bulk "
                            f"data has no such law): sets {', '.join(names)}")
    flags = [groups[k].props["consistent_mass"] for k in ("quad", "tria", "beam")
             if k in groups and "consistent_mass" in groups[k].props]
    if flags and np.concatenate(flags).all():
        card("PARAM,COUPMASS,1")
    elif flags and np.concatenate(flags).any():
        names = sorted({model.element_sets[s] for k in ("quad", "tria", "beam") if k in groups
                        for s in np.unique(groups[k].set_id[groups[k].props.get("consistent_mass", np.zeros(0, bool))])})
        warnings.append("consistent mass on some sets only (" + ", ".join(names) + "): Nastran's PARAM,COUPMASS is "
                        "global, the deck has lumped mass")
    pm = model.point_mass
    for i in np.flatnonzero(pm.any(axis=1)):
        m = pm[i]
        if not (m[0] == m[1] == m[2]):
            raise InputError(f"node {i + 1} has unequal translational masses {m[:3].tolist()}; CONM2 has one mass")
        card(large_field_card("CONM2", [next_eid(), int(i) + 1, 0, float(m[0]), None, None, None, None,
                                        float(m[3]), 0.0, float(m[4]), 0.0, 0.0, float(m[5])]))
    for link in model.rigid_links:
        card(large_field_card("RBE2", [next_eid(), link.master + 1, 123456] + [int(s) + 1 for s in link.slaves]))
    for link in model.distributing_links:
        fields = [next_eid(), None, link.reference + 1, 123456]
        for w in np.unique(link.weights):
            members = link.nodes[link.weights == w]
            fields += [float(w), 123] + [int(s) + 1 for s in members]
        card(large_field_card("RBE3", fields))
    for s in model.supports:
        comp = int("".join(str(d + 1) for d in s.dofs))
        nodes = [int(n) + 1 for n in s.nodes]
        card(large_field_card("SPC1", [1, comp] + nodes))
        if s.driven:
            warnings.append(f"support '{s.name}': driven = \"{s.driven}\" not written (a plain SPC1)")
    if model.gravity.any():
        gnorm = float(np.linalg.norm(model.gravity))
        card(large_field_card("GRAV", [1, 0, gnorm] + [float(x) for x in model.gravity / gnorm]))
    if np.any(model.force):
        warnings.append("nodal forces and moments not written (the deck is for modal analysis)")
    mat_cards = []
    for (E, nu, rho, G), mid in mats.items():
        mat_cards.append(large_field_card("MAT1", [mid, E, G, nu, rho]))
    head = ["$ written by hullvib", "SOL 103", "CEND", f"TITLE = {title[:60]}", "ECHO = NONE", "SPC = 1",
            "METHOD = 1", "DISPLACEMENT(PLOT) = ALL", "BEGIN BULK",
            large_field_card("EIGRL", [1, None, None, int(modes)])]
    atomic_write_text(path, "\n".join(head + mat_cards + out + ["ENDDATA"]) + "\n")
    return warnings


# ------------------------------------------------------------------------ import
def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v).__name__)


def case_toml(deck: Deck, mesh_file: str, modes: int | None = None) -> str:
    """A case file for a deck converted to a mesh file: [mesh], [analysis] (modal) and the deck's tables."""
    lines = [f"# converted from {os.path.basename(deck.path)} by hullvib import; sets are named by Nastran "
             "property or element id", f'title = {_toml_value(os.path.splitext(os.path.basename(deck.path))[0])}',
             "", "[mesh]", f"file = {_toml_value(mesh_file)}", "", "[analysis]", 'type = "modal"',
             f"modes = {int(modes or deck.modes or 10)}"]
    for name, m in deck.tables.get("materials", {}).items():
        lines += ["", f"[materials.{name}]"] + [f"{k} = {_toml_value(v)}" for k, v in m.items()]
    for table in ("shells", "beams", "springs", "dampers", "masses", "rigid_links", "distributing_links", "supports",
                  "loads"):
        for e in deck.tables.get(table, []):
            lines += ["", f"[[{table}]]"] + [f"{k} = {_toml_value(v)}" for k, v in e.items()]
    return "\n".join(lines) + "\n"


def import_deck(deck_path: str, out_case: str, mesh_out: str | None = None, modes: int | None = None) -> dict:
    """``hullvib import``: write a Gmsh mesh and a case file that together are the deck's model."""
    from .io_utils import atomic_write_text
    from .mesh import write_gmsh

    deck = read_deck(deck_path)
    mesh = deck.mesh
    for name, kinds in mesh.cell_sets.items():  # a Gmsh file merges repeated cells: refuse what would be lost
        for kind, idx in kinds.items():
            conn = np.sort(mesh.cells[kind][idx], axis=1)
            if len(np.unique(conn, axis=0)) < len(conn):
                raise InputError(f"set {name} holds two {kind} elements on the same grids; a mesh file would merge "
                                 "them (run the deck as [mesh] file instead)", file=deck.path)
    mesh_out = mesh_out or os.path.splitext(out_case)[0] + ".msh"
    write_gmsh(mesh_out, mesh)
    rel = os.path.relpath(os.path.abspath(mesh_out), os.path.dirname(os.path.abspath(out_case)))
    atomic_write_text(out_case, case_toml(deck, rel.replace(os.sep, "/"), modes))
    return {"nodes": mesh.n_nodes, "mesh": mesh_out, "case": out_case, "sets": len(mesh.set_names())}


__all__ = ["DECK_SUFFIXES", "Deck", "IGNORED_CARDS", "SUPPORTED_CARDS", "case_toml", "import_deck", "is_deck",
           "merge_deck_tables", "read_deck", "read_deck_mesh", "to_basic", "write_deck"]
