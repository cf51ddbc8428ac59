"""Pictures of models and mode shapes with pyvista, off-screen.

Headless recipe (no X server): the stock ``vtk`` wheel renders through EGL when
``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow`` is set before vtk is imported; this
module sets it if unset, and uses ``pyvista.Plotter(off_screen=True)``. Where EGL is not
available, OSMesa builds of vtk (``vtk-osmesa``) work the same way.

Views (``view=``): ``"iso"`` (from front-left-above, x forward, y left, z up), ``"side"``
(from the right, -y: x to the right, z up), ``"front"`` (from +x: y to the right, z up),
``"top"`` (from +z: x to the right, y up); side, front and top use a parallel projection.
"""

from __future__ import annotations

import csv
import json
import math
import os

import numpy as np

from hullvib.elements.kinds import VTK_CELL_BY_NODE_COUNT
from hullvib.errors import InputError
from hullvib.io_utils import atomic_path

VIEWS = ("iso", "side", "front", "top")
# camera direction (from the focal point towards the camera) and view-up vector of each view
_CAMERA = {
    "iso": ((1.0, 1.0, 0.8), (0.0, 0.0, 1.0)),
    "side": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
    "front": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "top": ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
}
# element sets drawn as "suspension" by render_mesh (other beam sets are "stiffeners")
SUSPENSION_SETS = ("torsion_bars", "road_arms", "brackets", "bushes", "tyres", "track_springs",
                   "suspension", "springs", "dampers")


def _pyvista():
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv

    pv.OFF_SCREEN = True
    return pv


def _mode_table(folder: str) -> dict[int, dict]:
    path = os.path.join(folder, "modes.csv")
    rows = {}
    if os.path.isfile(path):
        with open(path) as fh:
            for r in csv.DictReader(fh):
                rows[int(r["mode"])] = r
    return rows


def panel_views(view, n: int, key: str = "view") -> list[str]:
    """One view name per panel from a name or a sequence of names (cycled)."""
    names = [view] if isinstance(view, str) else list(view)
    if not names:
        raise InputError("no view given", key=key)
    bad = [v for v in names if v not in VIEWS]
    if bad:
        raise InputError(f"unknown view(s) {bad}; use one of {', '.join(VIEWS)}", key=key)
    return [names[k % len(names)] for k in range(n)]


def _set_camera(plotter, view: str, bounds, zoom: float = 1.0, aspect: float | None = None) -> None:
    """Point the active renderer's camera at ``bounds`` (xmin, xmax, ymin, ymax, zmin, zmax) from ``view``.

    Side, front and top views are parallel projections scaled so that the model's extent in
    the view plane fills the panel (``aspect`` = panel width / height) with a 12 % margin.
    """
    direction, up = _CAMERA[view]
    b = np.asarray(bounds, float).reshape(3, 2)
    centre = b.mean(axis=1)
    d = np.asarray(direction) / np.linalg.norm(direction)
    plotter.camera_position = [tuple(centre + 10.0 * np.ptp(b, axis=1).max() * d), tuple(centre), up]
    if view == "iso":
        plotter.disable_parallel_projection()
        plotter.reset_camera()
    else:
        plotter.enable_parallel_projection()
        plotter.reset_camera()
        u = np.asarray(up, float)
        r = np.cross(-d, u)
        corners = np.array([[x, y, z] for x in b[0] for y in b[1] for z in b[2]])
        width = np.ptp(corners @ r)
        height = np.ptp(corners @ u)
        aspect = aspect or 1.0
        plotter.camera.parallel_scale = 0.56 * max(height, width / aspect)
    if zoom != 1.0:
        plotter.camera.zoom(zoom)


def render_modes(folder: str, modes: list[int], out: str, scale: float = 0.08,
                 window_size=(1600, 1000), view="iso", columns: int = 3) -> str:
    """Draw the deformed shapes of ``modes`` (1-based) over the undeformed outline into one PNG.

    Each panel is coloured by displacement magnitude and titled with mode number,
    frequency and kind; the largest displacement is ``scale`` times the model size.
    ``view`` is one of :data:`VIEWS` for all panels, or a sequence giving one view per
    panel (e.g. ``["front", "side", "side", "side", "iso", "iso"]`` for roll, pitch, ...).
    """
    vtu = os.path.join(folder, "modes.vtu")
    if not os.path.isfile(vtu):
        raise InputError("not a modal result folder (no modes.vtu)", file=folder)
    pv = _pyvista()
    grid = pv.read(vtu)
    with open(os.path.join(folder, "summary.json")) as fh:
        freqs = json.load(fh).get("frequencies_hz", [])
    table = _mode_table(folder)
    available = [m for m in modes if f"mode_{m:03d}" in grid.point_data]
    missing = sorted(set(modes) - set(available))
    if missing:
        raise InputError(f"mode(s) {missing} are not in the result (it has {len(freqs)} modes)", key="--modes")
    n = len(available)
    views = panel_views(view, n, key="--view")
    cols = min(max(1, int(columns)), n)
    rows = math.ceil(n / cols)
    size = float(np.ptp(grid.points, axis=0).max()) or 1.0
    width = window_size[0]
    height = max(int(window_size[1] * rows / 2), 400)
    plotter = pv.Plotter(off_screen=True, shape=(rows, cols), window_size=(width, height), border=False)
    outline = grid.extract_all_edges() if grid.n_cells < 200_000 else grid.outline()
    for k, m in enumerate(available):
        plotter.subplot(k // cols, k % cols)
        vec = np.asarray(grid.point_data[f"mode_{m:03d}"])
        mag = np.linalg.norm(vec, axis=1)
        peak = mag.max() if mag.max() > 0 else 1.0
        warped = grid.copy()
        warped.points = grid.points + vec * (scale * size / peak)
        warped.point_data["|u|"] = mag / peak
        plotter.add_mesh(outline, color="grey", opacity=0.6, line_width=1)
        plotter.add_mesh(warped, scalars="|u|", cmap="viridis", clim=(0, 1), show_scalar_bar=(k == 0),
                         line_width=3, scalar_bar_args={"title": "|u| / max", "fmt": "%.1f", "width": 0.5,
                                                           "position_x": 0.25, "position_y": 0.02})
        f = float(freqs[m - 1]) if m - 1 < len(freqs) else float("nan")
        kind = table.get(m, {}).get("kind", "")
        plotter.add_text(f"mode {m}: {f:.4g} Hz {kind} ({views[k]} view)", font_size=10, position="upper_edge")
        both = np.vstack([grid.points, warped.points])
        box = np.array([both.min(axis=0), both.max(axis=0)]).T.ravel()
        _set_camera(plotter, views[k], box, aspect=(width / cols) / (height / rows))
    with atomic_path(out) as tmp:
        plotter.screenshot(tmp + ".png")
        os.replace(tmp + ".png", tmp)
    plotter.close()
    return out


# ------------------------------------------------------------------ model pictures
def _category(kind: str, name: str, suspension_sets) -> str:
    if kind in ("quad", "tria", "triangle"):
        return "plates"
    if name in suspension_sets or kind in ("spring", "damper", "ground_spring", "nl_spring", "nl_damper"):
        return "suspension"
    return "stiffeners"


DRAWN_KINDS = ("beam", "spring", "quad", "tria", "damper", "nl_spring", "nl_damper")


def _blocks_from_geometry(geometry):
    """(points, [(set name, kind, conn)], reference points) of a :class:`hullvib.results.ModelGeometry`."""
    blocks = [(name, kind, conn) for name, kind, conn in geometry.blocks()
              if kind in DRAWN_KINDS and conn.shape[1] >= 2]
    return geometry.points, blocks, geometry.reference_points


def _blocks_from_mesh(path: str):
    """The same from a mesh file: each cell in the largest named set that holds it."""
    from hullvib.mesh import read_mesh

    mesh = read_mesh(path)
    blocks = []
    for kind in ("quad", "triangle", "line"):
        cells = mesh.cells.get(kind)
        if cells is None or not len(cells):
            continue
        owner = np.full(len(cells), -1)
        names = sorted((n for n in mesh.cell_sets if len(mesh.cells_of(n, kind))),
                       key=lambda n: len(mesh.cells_of(n, kind)))
        for j, name in enumerate(names):     # smallest first, so the largest set wins
            owner[mesh.cells_of(name, kind)] = j
        for j, name in enumerate(names):
            sel = owner == j
            if sel.any():
                blocks.append((name, "quad" if kind != "line" else "beam", cells[sel]))
        if (owner < 0).any():
            blocks.append((f"unnamed {kind}s", "quad" if kind != "line" else "beam", cells[owner < 0]))
    return mesh.points, blocks, np.zeros((0, 3))


def _model_source(source):
    """(points, blocks, reference points) of ``source``: a ModelGeometry, a result folder or VTU, or a mesh file."""
    from .tables import read_geometry

    if not isinstance(source, (str, os.PathLike)):
        return _blocks_from_geometry(source)
    source = os.fspath(source)
    if os.path.isdir(source) or source.lower().endswith(".vtu"):
        folder = source if os.path.isdir(source) else os.path.dirname(source)
        path = os.path.join(folder, "geometry.npz")
        if not os.path.isfile(path):
            raise InputError("no geometry.npz next to the result: cannot tell the element sets (run the case again)",
                             file=source)
        return _blocks_from_geometry(read_geometry(path))
    if not os.path.isfile(source):
        raise InputError("file not found", file=source)
    if source.lower().endswith(".toml"):
        raise InputError("a case file: draw its model with hullvib.api.render_mesh (it builds the model first)",
                         file=source)
    return _blocks_from_mesh(source)


_PALETTES = {
    "plates": ("#a6cee3", "#b2df8a", "#fdbf6f", "#cab2d6", "#ffff99", "#fb9a99", "#d9d9d9", "#8dd3c7",
               "#bebada", "#ccebc5"),
    "stiffeners": ("#1f3a93", "#00727a", "#404040", "#2c7fb8", "#7a4a00", "#5b2c83"),
    "suspension": ("#e31a1c", "#ff7f00", "#33a02c", "#b15928", "#e7298a", "#6a3d9a", "#ffd000"),
}


def _palette(category: str, k: int) -> str:
    colors = _PALETTES[category]
    return colors[k % len(colors)]


def render_mesh(source, out: str, view="iso", shell_opacity=1.0, hide=(),
                panel_size=(1000, 760), line_width: float = 4.0, show_references: bool = True,
                suspension_sets=SUSPENSION_SETS, title: str | None = None, zoom: float = 1.0) -> str:
    """Draw a model's mesh coloured by element set into one PNG, with a legend.

    Parameters
    ----------
    source : ModelGeometry or str
        A :class:`hullvib.results.ModelGeometry` (the element sets a case assigns; e.g.
        ``result.geometry``), a result folder / result VTU (its ``geometry.npz``) or a mesh
        file (``.msh``, ``.inp``: its named cell sets). For a case file use
        :func:`hullvib.api.render_mesh`.
    out : str
        PNG path (written atomically).
    view : str or sequence of str
        One of :data:`VIEWS`; a sequence draws one panel per view, side by side.
    shell_opacity : float or sequence of float
        Opacity of the shells, per panel if a sequence (e.g. 0.2 to see the beams inside).
    hide : sequence of str, or sequence of sequences
        Element sets left out (for all panels, or one list per panel).
    panel_size : (int, int)
        Pixels of each rendered panel.
    show_references : bool
        Draw the reference nodes of lumped masses (geometry and result input) as black points.
    suspension_sets : sequence of str
        Beam sets coloured as suspension; all springs are, other beams are stiffeners.
    zoom : float or sequence of float
        Camera zoom per panel (1: the whole model fills the panel).

    Shells get pastel colours, stiffener beams dark ones, suspension strong ones; beams and
    springs are drawn as lines ``line_width`` pixels wide. The panels are rendered by
    pyvista and put together, with the legend, by matplotlib.
    """
    points, blocks, refs = _model_source(source)
    if not blocks:
        raise InputError("the model has no elements to draw", file=source if isinstance(source, str) else None)
    views = panel_views(view, 1 if isinstance(view, str) else len(view))
    n = len(views)

    def per_panel(value, what):
        vals = [value] * n if np.isscalar(value) else list(value)
        if len(vals) != n:
            raise InputError(f"{what} needs one entry per view ({n})", key=what)
        return vals

    opac = per_panel(shell_opacity, "shell_opacity")
    zooms = per_panel(zoom, "zoom")
    hide = list(hide)
    hides = [hide] * n if (not hide or isinstance(hide[0], str)) else per_panel(hide, "hide")
    order = {"plates": 0, "stiffeners": 1, "suspension": 2}
    cats = [_category(kind, name, suspension_sets) for name, kind, _ in blocks]
    ranked = sorted(range(len(blocks)), key=lambda i: (order[cats[i]], blocks[i][0]))
    counters = {c: 0 for c in order}
    colour = {}
    for i in ranked:
        colour[i] = _palette(cats[i], counters[cats[i]])
        counters[cats[i]] += 1

    pv = _pyvista()
    grids = {}
    for i in ranked:
        name, kind, conn = blocks[i]
        ctype = VTK_CELL_BY_NODE_COUNT[conn.shape[1]]
        used, local = np.unique(conn, return_inverse=True)
        cells = np.hstack([np.full((len(conn), 1), conn.shape[1]), local.reshape(conn.shape)]).ravel()
        grids[i] = pv.UnstructuredGrid(cells, np.full(len(conn), ctype, np.uint8), np.asarray(points[used], float))
    bounds = np.array([points.min(axis=0), points.max(axis=0)]).T.ravel()
    images = []
    for p in range(n):
        plotter = pv.Plotter(off_screen=True, window_size=tuple(panel_size), border=False)
        plotter.set_background("white")
        for i in ranked:
            if blocks[i][0] in hides[p]:
                continue
            if blocks[i][2].shape[1] == 2:
                pts = grids[i].points
                conn = blocks[i][2]
                if np.allclose(points[conn[:, 0]], points[conn[:, 1]]):   # zero-length springs: points
                    plotter.add_mesh(pv.PolyData(np.asarray(pts, float)), color=colour[i], point_size=line_width * 2,
                                     render_points_as_spheres=True)
                else:
                    plotter.add_mesh(grids[i], color=colour[i], line_width=line_width)
            else:
                plotter.add_mesh(grids[i], color=colour[i], opacity=float(opac[p]), show_edges=True,
                                 edge_color=(0.3, 0.3, 0.3), line_width=0.5, ambient=0.35, diffuse=0.7)
        if show_references and len(refs):
            plotter.add_mesh(pv.PolyData(np.asarray(refs, float)), color="black", point_size=9,
                             render_points_as_spheres=True)
        _set_camera(plotter, views[p], bounds, zooms[p], aspect=panel_size[0] / panel_size[1])
        images.append(plotter.screenshot(return_img=True))
        plotter.close()

    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    w_in = panel_size[0] / 100.0
    h_in = panel_size[1] / 100.0
    fig = Figure(figsize=(w_in * n, h_in + 1.3))
    axes = fig.subplots(1, n, squeeze=False)
    for p, ax in enumerate(axes[0]):
        ax.imshow(images[p])
        ax.set_axis_off()
        extra = f", shells {opac[p]:g} opaque" if opac[p] < 1 else ""
        if hides[p]:
            extra += ", without " + ", ".join(hides[p])
        ax.set_title(f"{views[p]} view{extra}", fontsize=11)
    handles = [Patch(facecolor=colour[i], edgecolor="0.3", label=f"{blocks[i][0]}") for i in ranked]
    labels = [f"{blocks[i][0]} ({cats[i]})" for i in ranked]
    if show_references and len(refs):
        handles.append(Patch(facecolor="black", label="mass reference nodes"))
        labels.append("lumped-mass reference nodes")
    fig.legend(handles, labels, loc="lower center", ncol=min(6, len(labels)), fontsize=9, frameon=False)
    if title:
        fig.suptitle(title, fontsize=13)
    rows = math.ceil(len(labels) / min(6, len(labels)))
    fig.tight_layout(rect=(0, 0.035 * rows + 0.01, 1, 0.97 if title else 1))
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    return out
