"""Shell benchmarks: computed vs published reference values, with mesh convergence.

Runs every benchmark and prints Markdown tables; ``--write-docs`` replaces the part of
docs/elements.md between ``<!-- benchmarks:begin -->`` and ``<!-- benchmarks:end -->``.

* Scordelis-Lo roof and both simply supported plates go through the real case-file
  path: a mesh file and a TOML case in a temporary folder, ``hullvib.case.load_case``,
  ``hullvib.prepare.prepare`` and ``run_static`` / ``run_modal``.
* Pinched cylinder, twisted beam and clamped plate call the kernels directly
  (``shell_mitc4_stiffness`` / ``shell_tria3_stiffness``, ``hullvib.assembly.assemble_csr``,
  scipy ``spsolve``).

Run: python bench/shell_benchmarks.py [--write-docs] [--quick]
(``--quick`` skips the 32-element meshes.)
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

import numpy as np
import scipy.sparse.linalg as sla

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOCS = os.path.join(ROOT, "docs", "elements.md")
BEGIN, END = "<!-- benchmarks:begin -->", "<!-- benchmarks:end -->"

# references
SCORDELIS_REF = 0.3024        # MacNeal & Harder (1985), free-edge midpoint vertical displacement
PINCHED_REF = 1.8248e-5       # Belytschko et al. (1985), MacNeal & Harder (1985): radial under the load
TWISTED_REF = {2: 5.424e-3, 1: 1.754e-3}   # MacNeal & Harder (1985): out-of-plane, in-plane tip load
CLAMPED_COEF = 0.00126532     # Timoshenko & Woinowsky-Krieger, table 35: w_c = c q a^4 / D


# ----------------------------------------------------------------------------------
# meshes and solvers
# ----------------------------------------------------------------------------------
def grid(nx: int, ny: int):
    """Node index array (nx+1, ny+1) and quads (nx*ny, 4), counter-clockwise in (i, j)."""
    idx = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
    quads = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()])
    return idx, quads


def solve(K, fixed, f):
    free = np.flatnonzero(~fixed.ravel())
    u = np.zeros(K.shape[0])
    u[free] = sla.spsolve(K.tocsr()[free][:, free].tocsc(), f.ravel()[free])
    return u.reshape(-1, 6)


def kernel_stiffness(X, conn, t, E, nu, kind="quad"):
    from hullvib.assembly import assemble_csr, element_dof_map
    from hullvib.elements.mitc4 import shell_mitc4_stiffness
    from hullvib.elements.tria import shell_tria3_stiffness

    kfun = shell_mitc4_stiffness if kind == "quad" else shell_tria3_stiffness
    return assemble_csr(element_dof_map(conn), kfun(X[conn], t, E, nu), 6 * len(X))


def run_case(folder, points, quads, point_sets, body: str, analysis: str):
    """Write mesh + TOML into ``folder``, run it through load_case / prepare / run_*; return the result."""
    import meshio

    from hullvib.case import load_case
    from hullvib.analyses.modal import run_modal
    from hullvib.analyses.static import run_static
    from hullvib.prepare import prepare

    meshio.Mesh(points, [("quad", quads)], cell_sets={"shell": [np.arange(len(quads))]},
                point_sets={k: np.asarray(v) for k, v in point_sets.items()}).write(os.path.join(folder, "mesh.inp"))
    path = os.path.join(folder, "case.toml")
    with open(path, "w") as fh:
        fh.write('[mesh]\nfile = "mesh.inp"\n' + body)
    prep = prepare(load_case(path))
    return run_static(prep) if analysis == "static" else run_modal(prep)


# ----------------------------------------------------------------------------------
# benchmarks
# ----------------------------------------------------------------------------------
def scordelis_lo(n: int) -> float:
    """Scordelis-Lo roof (MacNeal & Harder 1985) through the case path, n x n quarter mesh.

    R = 25, L = 50, 40 deg, t = 0.25, E = 4.32e8, nu = 0, self-weight 90 per unit
    area (gravity on rho = 90 / (t g)), rigid diaphragms (uy = uz = 0, rx = 0 at the end).
    x along the axis from mid-span (symmetry) to the diaphragm, phi from the crown.
    Returns the free-edge mid-span vertical displacement (positive down).
    """
    R, L, t, g = 25.0, 50.0, 0.25, 9.81
    idx, quads = grid(n, n)
    X, P = np.meshgrid(np.linspace(0, L / 2, n + 1), np.linspace(0, np.radians(40.0), n + 1), indexing="ij")
    pts = np.column_stack([X.ravel(), R * np.sin(P).ravel(), R * np.cos(P).ravel()])
    sets = {"sym_x": idx[0], "crown": idx[:, 0], "diaphragm": idx[-1]}
    body = f"""
[materials.roof]
E = 4.32e8
nu = 0.0
rho = {90.0 / (t * g)!r}
[[shells]]
set = "shell"
material = "roof"
thickness = {t}
[[supports]]
nodes = "sym_x"
fix = ["ux", "ry", "rz"]
[[supports]]
nodes = "crown"
fix = ["uy", "rx", "rz"]
[[supports]]
nodes = "diaphragm"
fix = ["uy", "uz", "rx"]
[[loads]]
gravity = [0.0, 0.0, {-g}]
[analysis]
type = "static"
"""
    with tempfile.TemporaryDirectory() as tmp:
        res = run_case(tmp, pts, quads, sets, body, "static")
    return -float(res.displacement[idx[0, -1], 2])


def cylinder_octant(R, length, angle, n):
    """Cylinder surface x in [0, length], polar angle from +z in [0, angle], n x n quads."""
    idx, quads = grid(n, n)
    x, th = np.meshgrid(np.linspace(0, length, n + 1), np.linspace(0, angle, n + 1), indexing="ij")
    X = np.c_[x.ravel(), (R * np.sin(th)).ravel(), (R * np.cos(th)).ravel()]
    return X, quads


def pinched_cylinder(n: int) -> float:
    """Pinched cylinder with rigid diaphragms (Belytschko et al. 1985), n x n octant, kernels direct.

    R = 300, L = 600, t = 3, E = 3e6, nu = 0.3, unit pinching loads; returns the radial
    displacement under the load (positive inwards).
    """
    R, L, t, E, nu = 300.0, 600.0, 3.0, 3e6, 0.3
    X, conn = cylinder_octant(R, L / 2, np.pi / 2, n)
    fixed = np.zeros((len(X), 6), bool)
    diaphragm = np.isclose(X[:, 0], L / 2)
    fixed[diaphragm, 1] = fixed[diaphragm, 2] = True
    sym_x = np.isclose(X[:, 0], 0)
    fixed[sym_x, 0] = fixed[sym_x, 4] = fixed[sym_x, 5] = True
    sym_y = np.isclose(X[:, 1], 0)
    fixed[sym_y, 1] = fixed[sym_y, 3] = fixed[sym_y, 5] = True
    sym_z = np.abs(X[:, 2]) < 1e-9 * R
    fixed[sym_z, 2] = fixed[sym_z, 3] = fixed[sym_z, 4] = True
    f = np.zeros((len(X), 6))
    f[0, 2] = -0.25        # node 0 at (0, 0, R): a quarter of the unit load
    return -float(solve(kernel_stiffness(X, conn, t, E, nu), fixed, f)[0, 2])


def twisted_beam(nx: int, ny: int, direction: int) -> float:
    """MacNeal & Harder twisted beam (L = 12, W = 1.1, t = 0.32, 90 deg twist), unit tip load.

    direction 2: out-of-plane (z) load, 1: in-plane (y); returns the mean tip displacement
    along the load.
    """
    L, W, t, E, nu = 12.0, 1.1, 0.32, 29e6, 0.22
    x, s = np.meshgrid(np.linspace(0, L, nx + 1), np.linspace(-W / 2, W / 2, ny + 1), indexing="ij")
    phi = np.pi / 2 * x / L
    X = np.c_[x.ravel(), (s * np.cos(phi)).ravel(), (s * np.sin(phi)).ravel()]
    _, conn = grid(nx, ny)
    fixed = np.zeros((len(X), 6), bool)
    fixed[np.isclose(X[:, 0], 0)] = True
    tip = np.flatnonzero(np.isclose(X[:, 0], L))
    f = np.zeros((len(X), 6))
    f[tip, direction] = np.r_[0.5, np.ones(ny - 1), 0.5] / ny     # consistent with a uniform edge load
    u = solve(kernel_stiffness(X, conn, t, E, nu), fixed, f)
    return float(u[tip, direction].mean())


def clamped_plate(n: int, t_over_a: float, kind: str = "quad") -> float:
    """Clamped square plate, uniform pressure; centre deflection / Kirchhoff value (kernels direct)."""
    a, E, nu, q = 1.0, 200e9, 0.3, 1.0
    t = t_over_a * a
    idx, conn = grid(n, n)
    x, y = np.meshgrid(np.linspace(0, a, n + 1), np.linspace(0, a, n + 1), indexing="ij")
    X = np.c_[x.ravel(), y.ravel(), np.zeros(x.size)]
    if kind == "tria":
        conn = np.concatenate([conn[:, [0, 1, 2]], conn[:, [0, 2, 3]]])
    fixed = np.zeros((len(X), 6), bool)
    fixed[np.unique(np.r_[idx[0], idx[-1], idx[:, 0], idx[:, -1]])] = True
    f = np.zeros((len(X), 6))
    np.add.at(f[:, 2], conn.ravel(), q * a * a / len(conn) / conn.shape[1])
    u = solve(kernel_stiffness(X, conn, t, E, nu, kind), fixed, f)
    D = E * t ** 3 / (12 * (1 - nu ** 2))
    return float(u[idx[n // 2, n // 2], 2] / (CLAMPED_COEF * q * a ** 4 / D))


PLATE = dict(a=10.0, E=200e9, nu=0.3, rho=8000.0)


def kirchhoff_ss_plate(t: float, nmodes: int):
    """Kirchhoff SS square plate, omega_mn = pi^2 ((m/a)^2 + (n/a)^2) sqrt(D / (rho t)): (Hz, (m, n))."""
    a, E, nu, rho = PLATE["a"], PLATE["E"], PLATE["nu"], PLATE["rho"]
    D = E * t ** 3 / (12 * (1 - nu ** 2))
    modes = sorted((np.pi ** 2 * (m * m + k * k) / a ** 2 * np.sqrt(D / (rho * t)) / (2 * np.pi), (m, k))
                   for m in range(1, 6) for k in range(1, 6))
    return [f for f, _ in modes[:nmodes]], [mk for _, mk in modes[:nmodes]]


def mindlin_ss_plate(t: float, nmodes: int, shear_factor: float = 5.0 / 6.0):
    """Mindlin SS (hard: w = 0, tangential rotation = 0) square plate, Navier closed form: (Hz, (m, n)).

    With ``w, psi = div(beta)`` ~ sin(m pi x/a) sin(n pi y/a), ``k^2 = pi^2 (m^2 + n^2)/a^2``,
    ``S = kappa G t``, ``I = rho t^3/12`` (Mindlin 1951; the Navier form of Hashemi &
    Arsanjani, Int. J. Solids Struct. 42, 2005) the flexural frequency is the lower root of
    ``I rho t w^4 - w^2 (rho t (D k^2 + S) + I S k^2) + S D k^4 = 0``.
    For t/a = 0.1, nu = 0.3, kappa = 5/6 this gives ``omega t sqrt(rho/G)`` = 0.0930, 0.2219,
    0.3406, 0.4149 for modes (1,1), (1,2), (2,2), (1,3): the Mindlin values tabulated by
    Srinivas, Rao & Rao (J. Sound Vib. 12, 1970) next to the 3-D solution (0.0932, 0.2226, ...).
    """
    a, E, nu, rho = PLATE["a"], PLATE["E"], PLATE["nu"], PLATE["rho"]
    D = E * t ** 3 / (12 * (1 - nu ** 2))
    S = shear_factor * E / (2 * (1 + nu)) * t
    I, m = rho * t ** 3 / 12, rho * t
    out = []
    for p in range(1, 6):
        for q in range(1, 6):
            k2 = np.pi ** 2 * (p * p + q * q) / a ** 2
            A, B, C = I * m, -(m * (D * k2 + S) + I * S * k2), S * D * k2 ** 2
            w2 = 2 * C / (-B + np.sqrt(B * B - 4 * A * C))      # lower root, no cancellation
            out.append((np.sqrt(w2) / (2 * np.pi), (p, q)))
    out.sort()
    return [f for f, _ in out[:nmodes]], [mk for _, mk in out[:nmodes]]


def ss_plate_frequencies(n: int, t: float, nmodes: int, hard: bool) -> np.ndarray:
    """Simply supported square plate (a = 10, steel) through the case path, n x n quads; Hz.

    ``hard=False`` (thin plate): w and the in-plane translations fixed on the edges, rotations
    free. ``hard=True`` (Mindlin reference): w and the tangential rotation fixed on the edges
    (beta_y = -rx on the x = const edges, beta_x = ry on the y = const edges), for which the
    Navier solution is exact; in-plane translations and rz fixed everywhere (flat plate: membrane and
    bending are uncoupled, this only removes the membrane modes).
    """
    a, E, nu, rho = PLATE["a"], PLATE["E"], PLATE["nu"], PLATE["rho"]
    idx, quads = grid(n, n)
    x = np.linspace(0, a, n + 1)
    X, Y = np.meshgrid(x, x, indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    if hard:
        sets = {"x_edges": np.r_[idx[0], idx[-1]], "y_edges": np.r_[idx[:, 0], idx[:, -1]], "all": idx.ravel()}
        supports = """
[[supports]]
nodes = "all"
fix = ["ux", "uy", "rz"]
[[supports]]
nodes = "x_edges"
fix = ["uz", "rx"]
[[supports]]
nodes = "y_edges"
fix = ["uz", "ry"]
"""
    else:
        sets = {"edges": np.unique(np.r_[idx[0], idx[-1], idx[:, 0], idx[:, -1]])}
        supports = """
[[supports]]
nodes = "edges"
fix = ["ux", "uy", "uz", "rz"]
"""
    body = f"""
[materials.steel]
E = {E}
nu = {nu}
rho = {rho}
[[shells]]
set = "shell"
material = "steel"
thickness = {t}
{supports}
[analysis]
type = "modal"
modes = {nmodes}
sturm_check = false
"""
    with tempfile.TemporaryDirectory() as tmp:
        res = run_case(tmp, pts, quads, sets, body, "modal")
    return np.asarray(res.frequencies_hz)


# ----------------------------------------------------------------------------------
# tables
# ----------------------------------------------------------------------------------
def _fmt(v, digits=5):
    return f"{v:.{digits}g}"


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def convergence_rows(meshes, values, ref, label):
    rows = []
    for m, v in zip(meshes, values):
        rows.append([label(m), _fmt(v), f"{v / ref:.4f}", f"{100 * (v / ref - 1):+.2f} %"])
    return rows


def run_all(quick: bool = False) -> str:
    meshes = [4, 8, 16] if quick else [4, 8, 16, 32]
    out = []
    t0 = time.perf_counter()

    vals = [scordelis_lo(n) for n in meshes]
    out.append("#### Scordelis-Lo roof (case path)\n\nR = 25, L = 50, 40 deg, t = 0.25, E = 4.32e8, nu = 0, "
               "self-weight 90 per unit area, rigid diaphragms; quarter model, free-edge mid-span vertical "
               f"displacement; reference {SCORDELIS_REF} (MacNeal & Harder 1985).\n")
    out.append(table(["quarter mesh", "computed", "ratio", "error"],
                     convergence_rows(meshes, vals, SCORDELIS_REF, lambda m: f"{m}x{m}")))

    vals = [pinched_cylinder(n) for n in meshes]
    out.append("\n#### Pinched cylinder with rigid diaphragms (kernels)\n\nR = 300, L = 600, t = 3, E = 3e6, nu = 0.3, "
               f"unit loads; octant model, radial displacement under the load; reference {PINCHED_REF} "
               "(Belytschko et al. 1985; MacNeal & Harder 1985).\n")
    out.append(table(["octant mesh", "computed", "ratio", "error"],
                     convergence_rows(meshes, vals, PINCHED_REF, lambda m: f"{m}x{m}")))

    tw = [(12, 2), (24, 4), (48, 8)]
    rows = []
    for d, name in ((2, "out-of-plane (z)"), (1, "in-plane (y)")):
        for nx, ny in tw:
            v = twisted_beam(nx, ny, d)
            rows.append([name, f"{nx}x{ny}", _fmt(TWISTED_REF[d], 4), _fmt(v), f"{v / TWISTED_REF[d]:.4f}"])
    out.append("\n#### Twisted beam (kernels)\n\nMacNeal & Harder (1985): L = 12, W = 1.1, t = 0.32, E = 29e6, "
               "nu = 0.22, 90 deg twist, unit tip load; every element is warped. 12x2 is the standard mesh.\n")
    out.append(table(["load", "mesh", "reference", "computed", "ratio"], rows))

    thin_t, nm = 0.05, 8
    ref, mn = kirchhoff_ss_plate(thin_t, nm)
    pm = [8, 16] if quick else [8, 16, 32]
    res = {n: ss_plate_frequencies(n, thin_t, nm, hard=False) for n in pm}
    rows = [[f"({m},{k})", _fmt(r)] + [f"{res[n][i]:.5g} ({res[n][i] / r:.4f})" for n in pm]
            for i, (r, (m, k)) in enumerate(zip(ref, mn))]
    out.append("\n#### Simply supported plate, thin, 8 frequencies (case path)\n\na = 10, t = 0.05 (t/a = 0.005), "
               "E = 200e9, nu = 0.3, rho = 8000; w and in-plane translations fixed on the edges; Kirchhoff closed "
               "form `f_mn = pi/2 ((m/a)^2 + (n/a)^2) sqrt(D/(rho t))` in Hz. Computed Hz (ratio).\n")
    out.append(table(["mode", "reference Hz"] + [f"{n}x{n}" for n in pm], rows))

    thick_t, nm = 1.0, 6
    ref, mn = mindlin_ss_plate(thick_t, nm)
    kref, _ = kirchhoff_ss_plate(thick_t, nm)
    res = {n: ss_plate_frequencies(n, thick_t, nm, hard=True) for n in pm}
    rows = [[f"({m},{k})", _fmt(r), _fmt(kr)] + [f"{res[n][i]:.5g} ({res[n][i] / r:.4f})" for n in pm]
            for i, (r, kr, (m, k)) in enumerate(zip(ref, kref, mn))]
    out.append("\n#### Simply supported plate, thick, Mindlin reference (case path)\n\na = 10, t = 1.0 (t/a = 0.1), "
               "steel as above; hard simple support (w and the tangential rotation fixed on the edges). Reference: "
               "Mindlin closed form with shear factor 5/6 and rotary inertia (Navier solution, see "
               "`mindlin_ss_plate`: `omega t sqrt(rho/G)` = 0.0930, 0.2219, 0.3406, 0.4149 as tabulated by "
               "Srinivas, Rao & Rao 1970). The Kirchhoff value is shown for scale. Computed Hz (ratio to Mindlin).\n")
    out.append(table(["mode", "Mindlin Hz", "Kirchhoff Hz"] + [f"{n}x{n}" for n in pm], rows))

    rows = []
    for kind, n in (("quad", 8), ("quad", 16), ("tria", 8), ("tria", 16)):
        vals = [clamped_plate(n, r, kind) for r in (1e-2, 1e-3, 1e-4)]
        label = f"MITC4 {n}x{n}" if kind == "quad" else f"DKT {n}x{n}x2"
        rows.append([label] + [f"{v:.4f}" for v in vals])
    out.append("\n#### Clamped square plate, uniform pressure: locking table (kernels)\n\nCentre deflection / "
               f"Kirchhoff value {CLAMPED_COEF} q a^4 / D (Timoshenko & Woinowsky-Krieger, table 35); a = 1, "
               "E = 200e9, nu = 0.3; a value independent of t/a means no shear locking.\n")
    out.append(table(["mesh", "t/a = 1e-2", "t/a = 1e-3", "t/a = 1e-4"], rows))
    out.append(f"\n(`python bench/shell_benchmarks.py`, {time.perf_counter() - t0:.0f} s.)")
    return "\n".join(out)


def write_docs(text: str, path: str = DOCS) -> None:
    doc = open(path).read()
    i, j = doc.index(BEGIN), doc.index(END)
    open(path, "w").write(doc[:i + len(BEGIN)] + "\n" + text + "\n" + doc[j:])


def main(argv):
    text = run_all(quick="--quick" in argv)
    print(text)
    if "--write-docs" in argv:
        write_docs(text)


if __name__ == "__main__":
    main(sys.argv[1:])
