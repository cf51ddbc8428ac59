"""Transient case: terrain-driven supports, probes, damping, Newmark (direct or modal).

Formulation: total displacements of the free DOFs with the supported DOFs' motion moved
to the right-hand side through the coupling blocks K_fp, C_fp, M_fp
(:mod:`hullvib.analyses.newmark`). Supports with ``driven = "terrain"`` follow the ground
height under them in uz: support i at body position x_i meets ground point s at
``s = v t - start - (x_front - x_i)``, x_front the largest x of all driven supports.
Tracks: a support with y > 0 runs on the left track, y < 0 on the right one.

Linear runs are about the static equilibrium: loads given in [[loads]] (gravity,
forces) are applied constantly and, with ``static_preload`` (default true when there are
loads), the run starts from the static solution so the response starts at rest.
Reported accelerations are absolute (the supports' motion included).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .case import Case
from .conventions import DOF_NAMES
from .errors import InputError
from .prepare import PreparedModel
from .terrain import kmh_to_ms

VEL_NAMES = ("vx", "vy", "vz", "vrx", "vry", "vrz")
ACC_NAMES = ("ax", "ay", "az", "arx", "ary", "arz")


@dataclass(frozen=True)
class Probe:
    name: str
    node: int
    note: str = ""


@dataclass(frozen=True)
class TransientSetup:
    """Probes and terrain-driven supports of a transient case (built from a prepared model)."""

    probes: tuple[Probe, ...]
    profile_left: object
    profile_right: object
    start: float                      # distance of the front driven support before s = 0 at t = 0 (m)
    speed: float                      # m/s
    driven_dofs: np.ndarray           # indices into reduction.supported (the uz of driven nodes)
    driven_x: np.ndarray
    driven_track: np.ndarray          # +1 left, -1 right
    arrival_s: np.ndarray             # arrival time of each driven support at s = 0


# ------------------------------------------------------------------------ terrain
def _obstacle(case: Case, table: dict, key: str):
    from .terrain import Obstacle, TerrainError, load_table_profile

    kind = table["profile"]
    if kind == "table":
        if "file" not in table:
            raise case.error(f"{key}.file", "profile = \"table\" needs file = \"profile.csv\"")
        from .prepare import input_file  # a missing file: the case file, the key, paths relative to it

        path = input_file(case, f"{key}.file", table["file"])
        try:
            return load_table_profile(path)
        except TerrainError as exc:
            raise InputError(exc.message, file=path, key=f"{key}.file") from None
    if kind == "flat":
        return None
    try:
        return Obstacle(kind=kind, height=float(table["height"]), length=float(table["length"]),
                        at=float(table["at"]), ramp=table.get("ramp"), rounding=float(table["rounding"]))
    except (TerrainError, ValueError) as exc:
        raise case.error(f"{key}.{getattr(exc, 'key', None) or 'profile'}", getattr(exc, "message", str(exc))) from None


def _profile(case: Case, table: dict, key: str):
    from .terrain import FlatProfile, Obstacle, ObstacleSequence, TerrainError

    if "obstacles" in table:
        obs = []
        for i, t in enumerate(table["obstacles"]):
            o = _obstacle(case, t, f"{key}.obstacles[{i}]")
            if not isinstance(o, Obstacle):
                raise case.error(f"{key}.obstacles[{i}].profile", "a list of obstacles takes sine, haversine or trapezoid")
            obs.append(o)
        try:
            return ObstacleSequence(obs)
        except TerrainError as exc:
            raise case.error(f"{key}.obstacles", exc.message) from None
    ob = _obstacle(case, table, key)
    if ob is None:
        return FlatProfile()
    if isinstance(ob, Obstacle):
        return ObstacleSequence([ob])
    return ob


def terrain_profiles(case: Case):
    """(left profile, right profile) from [terrain] (keys and defaults checked by the case schema)."""
    from .terrain import FlatProfile

    ter = case.data["terrain"]
    if ter.get("profile") in ("iso8608", "rms"):  # a random course: both tracks generated together
        from .terrain import random_course

        course = random_course(ter)
        return wheel_path(course.left, ter), wheel_path(course.right, ter)
    tracks = ter["tracks"]
    base = {k: v for k, v in ter.items() if k not in ("left", "right", "start", "tracks", "name")}
    common = _profile(case, base, "terrain") if base else FlatProfile()
    left = _profile(case, ter["left"], "terrain.left") if "left" in ter else (common if tracks in ("both", "left") else FlatProfile())
    right = _profile(case, ter["right"], "terrain.right") if "right" in ter else (common if tracks in ("both", "right") else FlatProfile())
    return wheel_path(left, ter), wheel_path(right, ter)


def wheel_path(profile, ter: dict):
    """The ground motion a driven support follows: the profile, bridged by the track band
    (``track_bridging``) and enveloped by a rigid road wheel (``wheel_radius``), in that order."""
    from .road_wheel import WheelCentrePath, bridged_profile
    from .terrain import FlatProfile

    if isinstance(profile, FlatProfile):
        return profile
    if ter.get("track_bridging"):
        profile = bridged_profile(profile, float(ter["track_bridging"]))
    if ter.get("wheel_radius"):
        profile = WheelCentrePath(profile, float(ter["wheel_radius"]), tolerance=1e-9)
    return profile


# ------------------------------------------------------------------------ probes
def resolve_probes(case: Case, prep: PreparedModel) -> list[Probe]:
    mesh, model = prep.mesh, prep.model
    probes = []
    seen = set()
    for i, p in enumerate(case.get("probes", [])):
        key = f"probes[{i}]"
        name = p["name"]
        if name in seen:
            raise case.error(f"{key}.name", f"probe name '{name}' is used twice")
        seen.add(name)
        given = [k for k in ("nodes", "node", "at") if k in p]
        if len(given) != 1:
            raise case.error(key, "give exactly one of nodes = \"SET\", node = ID or at = [x, y, z]")
        note = ""
        if "nodes" in p:
            from .model import node_set

            nodes = node_set(case, mesh, p["nodes"], f"{key}.nodes")
            if len(nodes) > 1:
                c = mesh.points[nodes].mean(axis=0)
                node = int(nodes[np.argmin(np.linalg.norm(mesh.points[nodes] - c, axis=1))])
                note = f"set '{p['nodes']}' has {len(nodes)} nodes: the one nearest its centroid is used"
            else:
                node = int(nodes[0])
        elif "node" in p:
            node = int(p["node"]) - 1
            if not 0 <= node < mesh.n_nodes:
                raise case.error(f"{key}.node", f"node {p['node']} does not exist (the mesh has nodes 1..{mesh.n_nodes})")
        else:
            at = np.array(p["at"], float)
            d = np.linalg.norm(mesh.points - at, axis=1)
            node = int(np.argmin(d))
            note = f"nearest node {node + 1} is {d[node]:.4g} m from {list(at)}"
        probes.append(Probe(name, node, note))
    return probes


def build_transient_setup(prep: PreparedModel) -> TransientSetup:
    """Probes, terrain profiles, speed and the driven supports of the case's [motion] and [terrain]."""
    case, model, red = prep.case, prep.model, prep.reduction
    if not case.data.get("motion") and any(s.driven for s in model.supports):
        raise case.error("motion", "driven supports need [motion] speed_kmh = ...")
    speed = kmh_to_ms(float(case.data["motion"]["speed_kmh"])) if case.data.get("motion") else 0.0
    start = float(case.data["terrain"]["start"])
    left, right = terrain_profiles(case)
    pos = {int(d): j for j, d in enumerate(red.supported)}
    driven = []
    for s in model.supports:
        if s.driven == "terrain":
            if 2 not in s.dofs:
                raise case.error("supports", f"driven support '{s.name}' must fix uz")
            driven.extend(pos[6 * int(n) + 2] for n in s.nodes)
    driven = np.array(sorted(set(driven)), dtype=np.int64)
    nodes = red.supported[driven] // 6
    x = model.points[nodes, 0]
    y = model.points[nodes, 1]
    track = np.where(y >= 0, 1, -1)
    arrival = arrival_times(x, start, speed) if len(x) and speed > 0 else np.zeros(len(x))
    probes = resolve_probes(case, prep)
    for i, c in enumerate(case.data.get("crew", [])):
        from .model import node_set

        nodes = node_set(case, prep.mesh, c["nodes"], f"crew[{i}].nodes")
        pts = prep.mesh.points[nodes]
        node = int(nodes[np.argmin(np.linalg.norm(pts - pts.mean(axis=0), axis=1))])
        probes.append(Probe(f"crew_{c['name']}", node, f"floor of crew station '{c['name']}'"))
    return TransientSetup(tuple(probes), left, right, start, speed, driven, x, track, arrival)


def ground_distance(t, x, start: float, speed: float) -> np.ndarray:
    """(nt, n) ground point under each support: ``s_i(t) = v t - start - (x_front - x_i)``."""
    x = np.asarray(x, float)
    x_front = x.max() if len(x) else 0.0
    return speed * np.asarray(t, float)[:, None] - start - (x_front - x)[None, :]


def arrival_times(x, start: float, speed: float) -> np.ndarray:
    """(n,) time at which each support reaches ``s = 0``: ``(start + x_front - x_i) / v``."""
    x = np.asarray(x, float)
    return (start + (x.max() - x)) / speed


def prescribed_motion(setup: TransientSetup, n_supported: int):
    """Callable t (nt,) -> (u_p, v_p, a_p), each (nt, n_supported): terrain uz at driven DOFs, zero elsewhere."""
    x, track = setup.driven_x, setup.driven_track
    v, start = setup.speed, setup.start

    def motion(t):
        t = np.atleast_1d(np.asarray(t, float))
        out = [np.zeros((len(t), n_supported)) for _ in range(3)]
        if len(x) == 0:
            return tuple(out)
        s = ground_distance(t, x, start, v)
        for sign, prof in ((1, setup.profile_left), (-1, setup.profile_right)):
            cols = np.flatnonzero(track == sign)
            if len(cols) == 0:
                continue
            ss = s[:, cols]
            out[0][:, setup.driven_dofs[cols]] = prof.height(ss)
            out[1][:, setup.driven_dofs[cols]] = v * prof.slope(ss)
            out[2][:, setup.driven_dofs[cols]] = v * v * prof.curvature(ss)
        return tuple(out)

    return motion


def history_beside(motion, times: np.ndarray, setup: TransientSetup):
    """``motion`` whose values at ``times`` (and any subset of them) come from one evaluation in
    a side process started now; other times are evaluated directly. Only when a support follows
    a road-wheel path (its tabulation costs seconds on a long course) and the history is long;
    otherwise ``motion`` itself."""
    from .road_wheel import WheelCentrePath
    from .side_process import Pending

    wheel = any(isinstance(p, WheelCentrePath) for p in (setup.profile_left, setup.profile_right))
    if not wheel or len(setup.driven_x) == 0 or times.size * len(setup.driven_x) < 100_000:
        return motion
    times = np.asarray(times, float)
    pending = Pending(lambda: motion(times))
    held = {}

    def from_history(t):
        t = np.atleast_1d(np.asarray(t, float))
        if t.size < 1000:  # a few instants (the static preload's t = 0): at once, without waiting
            return motion(t)
        k = np.clip(np.searchsorted(times, t), 0, times.size - 1)
        if not np.array_equal(times[k], t):
            return motion(t)
        if "uva" not in held:
            held["uva"] = pending.result()
        return tuple(x[k] for x in held["uva"])

    from_history.cancel = pending.cancel
    return from_history


def newmark_options(case: Case):
    from .analyses.newmark import NewmarkOptions

    an = case.data["analysis"]
    opt = NewmarkOptions(dt=float(an["dt"]), duration=float(an["duration"]), beta=float(an["beta"]),
                         gamma=float(an["gamma"]), output_every=int(an["output_every"]),
                         field_every=int(an["pvd_every"]))
    try:
        opt.validate()
    except InputError as exc:
        exc.file = case.file_of("analysis")
        raise
    return opt


def damping_matrix(case: Case, K_ff, M_ff):
    """C over the free DOFs from [damping] (none | rayleigh); modal ratios for the modal path."""
    from .analyses.newmark import rayleigh_damping

    d = case.data["damping"]
    kind = d["type"]
    if kind == "none":
        return None, 0.0, {}
    if kind == "rayleigh":
        if "frequencies_hz" in d and ("alpha" in d or "beta" in d):
            raise case.error("damping", "give either alpha/beta or frequencies_hz with ratio, not both")
        if "frequencies_hz" not in d and "alpha" not in d and "beta" not in d:
            raise case.error("damping", "Rayleigh damping needs alpha and/or beta, or frequencies_hz and ratio")
        try:
            if "frequencies_hz" in d:
                if "ratio" not in d:
                    raise case.error("damping.ratio", "Rayleigh damping from two frequencies needs 'ratio'")
                C, a, b = rayleigh_damping(K_ff, M_ff, freqs_hz=d["frequencies_hz"], ratio=d["ratio"])
            else:
                C, a, b = rayleigh_damping(K_ff, M_ff, alpha=d.get("alpha", 0.0), beta=d.get("beta", 0.0))
        except InputError as exc:
            exc.file = case.file_of("damping")
            key = (exc.key or "").rsplit(".", 1)[-1]
            exc.key = "damping." + {"freqs_hz": "frequencies_hz"}.get(key, key or "type")
            exc.message = exc.message.replace("freqs_hz", "frequencies_hz")
            raise
        return C, 0.0, {"type": "rayleigh", "alpha": a, "beta": b}
    if kind == "modal":
        if "ratio" not in d:
            raise case.error("damping.ratio", "modal damping needs 'ratio' (one value or one per mode)")
        return None, np.asarray(d["ratio"], float), {"type": "modal", "ratio": d["ratio"]}
    raise case.error("damping.type", f"must be 'none', 'rayleigh' or 'modal', got '{kind}'")


def highest_frequency(K_ff, M_ff) -> float:
    """omega_max (rad/s) of K phi = omega^2 M phi, for the critical step of conditionally stable Newmark.

    Lanczos on the largest eigenvalue converges in a few dozen iterations; with a diagonal M
    the problem is symmetrised as M^-1/2 K M^-1/2. Massless DOFs (infinite frequency) make
    every explicit-like scheme unstable and are reported.
    """
    import scipy.sparse.linalg as spla

    m = M_ff.diagonal()
    off = (M_ff - sp.diags(m)).count_nonzero() if sp.issparse(M_ff) else 1
    if off == 0:
        if np.any(m <= 0):
            raise InputError("conditionally stable Newmark parameters (2 beta < gamma) need mass on every free DOF; "
                             "use beta >= gamma / 2", key="analysis.beta")
        s = sp.diags(1.0 / np.sqrt(m))
        A = (s @ K_ff @ s).tocsr()
        lam = spla.eigsh(A, k=1, which="LA", return_eigenvectors=False, tol=1e-6)[0]
    else:
        lam = spla.eigsh(K_ff, k=1, M=M_ff, which="LA", return_eigenvectors=False, tol=1e-6)[0]
    return float(np.sqrt(max(lam, 0.0)) * 1.01)  # 1 % margin over the Lanczos estimate


def run_transient(prep: PreparedModel, setup: TransientSetup | None = None, progress=None, memo=None):
    """Transient analysis of a prepared model -> :class:`hullvib.results.TransientResult`.

    ``setup`` defaults to :func:`build_transient_setup` of ``prep``; ``progress(step, nsteps)``
    is called while integrating. ``memo(key, compute)``, when given, returns ``compute()`` or
    the value it kept for ``key``: the stages that depend only on the prepared model and the
    key's parts (the static preload, the Craig-Bampton basis and its system-mode report) are
    then taken from it. A caller keeps one memo per prepared model (a study worker does).
    """
    from .analyses.modal_superposition import modal_superposition
    from .analyses.newmark import newmark_direct
    from .analyses.static import solve_static
    from .prepare import case_info, model_geometry
    from .results import TransientResult, frozen_mapping

    case, model, red = prep.case, prep.model, prep.reduction
    if setup is None:
        setup = build_transient_setup(prep)
    timings = dict(prep.timings)
    opt = newmark_options(case)
    an = case.data["analysis"]
    method = an["method"]
    if not setup.probes:
        raise case.error("probes", "a transient analysis needs at least one [[probes]] entry")
    t0 = time.perf_counter()
    K_ff = red.ff(prep.K)
    M_ff = red.ff(prep.M)
    K_fp = red.fp(prep.K)
    M_fp = red.fp(prep.M)
    C_ff, zeta, damp_info = damping_matrix(case, K_ff, M_ff)
    C_fp = None
    if damp_info.get("type") == "rayleigh":
        C_fp = damp_info["alpha"] * M_fp + damp_info["beta"] * K_fp
    from .assembly import assemble_damping
    from .nonlinear import nonlinear_system

    C_lin = assemble_damping(model)
    if C_lin is not None:
        C_ff = red.ff(C_lin) + (C_ff if C_ff is not None else 0)
        Cd_fp = red.fp(C_lin)
        C_fp = Cd_fp if C_fp is None else C_fp + Cd_fp
    system = nonlinear_system(model, red)
    method_reason = None
    if method == "auto":
        from .analyses.transient_choice import choose_transient_method

        method, method_reason = choose_transient_method(system is not None, an["solver"])
    if system is not None and method == "modal":
        raise case.error("analysis.method", "the model has nonlinear springs/dampers: use method = \"direct\"")
    f_f = red.free_part(prep.load())
    has_load = bool(np.any(f_f))
    motion = prescribed_motion(setup, len(red.supported))
    # the supports' history over all step times, computed beside the static preload and the
    # reduction when the wheel paths make it costly (hullvib.side_process)
    motion = history_beside(motion, float(opt.dt) * np.arange(opt.nsteps + 1), setup)
    dofs = np.array([6 * p.node + j for p in setup.probes for j in range(6)])
    B = red.T_f[dofs]
    Bp = red.T_p[dofs] if len(red.supported) else None
    remember = memo if memo is not None else (lambda key, compute: compute())
    u0 = None
    preload = has_load and bool(an["static_preload"])
    up0 = motion(np.array([0.0]))[0][0] if preload else None
    newton_tol = min(1e-10, float(an["newton_tol"]))
    # the reduced path solves the nonlinear preload in its own coordinates, where it is exact
    if preload and not (method == "craig-bampton" and system is not None):
        def full_preload():
            if system is not None:
                from .analyses.nonlinear_newmark import static_equilibrium

                return static_equilibrium(K_ff, system, f_f, u_p=up0 if len(red.supported) else None,
                                          K_fp=K_fp if len(red.supported) else None, solver=an["solver"],
                                          tol=newton_tol)
            return solve_static(K_ff, f_f - K_fp @ up0, solver=an["solver"], dof_name=prep.free_dof_name)

        u0 = remember(("static_preload", an["solver"], newton_tol, system is not None, array_digest(up0),
                       array_digest(f_f)), full_preload)
    timings["transient_setup"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    common = dict(force=f_f if has_load else None, prescribed=motion if len(red.supported) else None,
                  K_fp=K_fp if len(red.supported) else None, M_fp=M_fp if len(red.supported) else None,
                  C_fp=C_fp, output_matrix=B, output_matrix_p=Bp, u0=u0, progress=progress)
    if method == "modal":
        from .analyses.modal import solve_modes

        nmodes = int(an["modes"])
        # block shifted Lanczos (one factor per shift for blocks of solves; its own Sturm count)
        omega2, phi, _ = solve_modes(K_ff, red.ff_split(prep.M), nmodes, "lanczos", an["solver"], an.get("shift"),
                                     None)
        timings["eigen"] = time.perf_counter() - t1
        res = modal_superposition(omega2, phi, opt, M=M_ff, modal_damping=zeta, **common)
    elif method == "craig-bampton":
        from .analyses.nonlinear_newmark import newmark_nonlinear

        from .analyses.modal_quantities import rigid_body_vectors

        # rigid-body fields on the independent DOFs (each free DOF is a DOF of the full vector)
        rigid_f = rigid_body_vectors(prep.model.points, prep.massprops.cg)[red.free]
        basis_key = ("craig_bampton_basis", int(an["modes"]), bool(an["boundary_inertia"]), an["solver"],
                     damp_info.get("type"), array_digest(f_f if has_load else None))
        cb = remember(basis_key, lambda: craig_bampton_basis(
            K_ff, M_ff, K_fp, C_fp, M_fp, system, f_f if has_load else None, int(an["modes"]),
            bool(an["boundary_inertia"]), an["solver"]))
        if preload and system is not None:
            u0 = remember(basis_key + ("reduced_static_preload", newton_tol, array_digest(up0)),
                          lambda: reduced_static_equilibrium(
                              cb.T, K_ff, system, f_f, up0 if len(red.supported) else None,
                              K_fp if len(red.supported) else None, tol=newton_tol))
            common["u0"] = u0
        cb_info, cb_full = remember(basis_key + ("system_modes", array_digest(u0)),
                                    lambda: craig_bampton_system_modes(cb, K_ff, M_ff, system, u0, an["solver"],
                                                                       rigid_f=rigid_f))
        timings["reduction"] = time.perf_counter() - t1
        t1 = time.perf_counter()  # the integration timer: the stepping only
        try:
            res = newmark_nonlinear(K_ff, M_ff, C_ff, opt, system, solver=an["solver"],
                                    max_iter=int(an["max_iterations"]), tol_force=float(an["newton_tol"]),
                                    basis=cb, **common)
        except BaseException:
            cb_full[0].cancel()
            getattr(motion, "cancel", lambda: None)()
            raise
    elif system is not None:
        from .analyses.nonlinear_newmark import newmark_nonlinear

        res = newmark_nonlinear(K_ff, M_ff, C_ff, opt, system, solver=an["solver"],
                                max_iter=int(an["max_iterations"]), newton_space=an["newton_space"],
                                tol_force=float(an["newton_tol"]), **common)
    else:
        omega_max = None if opt.unconditionally_stable else highest_frequency(K_ff, M_ff)
        res = newmark_direct(K_ff, M_ff, C_ff, opt, solver=an["solver"], omega_max=omega_max, **common)
    timings["integration"] = time.perf_counter() - t1
    columns = {}
    for k, p in enumerate(setup.probes):
        for j in range(6):
            columns[f"{p.name}.{DOF_NAMES[j]}"] = res.outputs["u"][:, 6 * k + j]
        for j in range(6):
            columns[f"{p.name}.{VEL_NAMES[j]}"] = res.outputs["v"][:, 6 * k + j]
        for j in range(6):
            columns[f"{p.name}.{ACC_NAMES[j]}"] = res.outputs["a"][:, 6 * k + j]
    field_times = np.array([f[0] for f in res.fields]) if res.fields else np.zeros(0)
    fields = None
    if res.fields:
        up = motion(field_times)[0]
        U = np.stack([f[1] for f in res.fields], axis=1)
        full = red.expand(U, up.T if len(red.supported) else None)
        fields = full.T.reshape(len(field_times), model.n_nodes, 6)
    summary = {
        "method": method, "dt": opt.dt, "duration": opt.duration, "nsteps": opt.nsteps, "beta": opt.beta,
        "gamma": opt.gamma, "speed_kmh": setup.speed * 3.6, "start_m": setup.start,
        "steps_per_second": res.steps_per_second, "damping": damp_info or {"type": "none"},
        "first_arrival_s": float(setup.arrival_s.min()) if len(setup.arrival_s) else None,
        "last_arrival_s": float(setup.arrival_s.max()) if len(setup.arrival_s) else None,
        "probes": {p.name: {"node": p.node + 1, "xyz_m": model.points[p.node].tolist(), "note": p.note}
                   for p in setup.probes},
        "solver_info": {k: v for k, v in res.info.items() if isinstance(v, (int, float, str, bool))},
    }
    if method_reason:
        summary["method_reason"] = method_reason
    if method == "modal":  # the superposed modes: the response above the highest is left out
        from .analyses.modal_quantities import frequencies_hz

        summary["modal_frequencies_hz"] = frequencies_hz(omega2).tolist()
    if method == "craig-bampton":
        # a copy: a kept report stays as built
        summary["craig_bampton"] = finish_craig_bampton_report(dict(cb_info), cb_full)
    elements = element_histories(model, system, res.info.get("element_histories")) if system is not None else None
    return TransientResult(time=res.time, columns=frozen_mapping(columns), field_times=field_times, fields=fields,
                           summary=frozen_mapping(summary), case=case_info(prep), geometry=model_geometry(model),
                           timings=frozen_mapping(timings), elements=elements)


def element_histories(model, system, sampled):
    """:class:`hullvib.results.ElementHistories` from the sampled element states of a condensed path."""
    from .nonlinear import element_names
    from .results import ElementHistories

    if sampled is None:
        return None
    delta, F, vel, Fd = sampled
    gs, gd = model.groups.get("nl_spring"), model.groups.get("nl_damper")
    els = system.elements

    def sets(g):
        return tuple(model.element_sets[i] for i in g.set_id) if g is not None else ()

    kinds, limits, ys = [], [], []
    if gs is not None:
        for j in range(gs.n):
            law = gs.laws[gs.props["law"][j]]
            kinds.append(law.law_type)
            limits.append((getattr(law, "jounce", np.nan), getattr(law, "rebound", np.nan)))
            ys.append(model.points[gs.conn[j, 0], 1])
    return ElementHistories(
        spring_names=tuple(els.names_springs), spring_sets=sets(gs), spring_kinds=tuple(kinds),
        deflection=np.asarray(delta, float).reshape(len(delta), -1), force=np.asarray(F, float).reshape(len(F), -1),
        limits=np.array(limits, float).reshape(-1, 2), y=np.array(ys, float),
        damper_names=tuple(els.names_dampers), damper_sets=sets(gd),
        velocity=np.asarray(vel, float).reshape(len(vel), -1), damper_force=np.asarray(Fd, float).reshape(len(Fd), -1))


def array_digest(a) -> str | None:
    """sha256 of an array's float64 bytes (None for None): a part of a memo key."""
    import hashlib

    return None if a is None else hashlib.sha256(np.ascontiguousarray(a, dtype=float).tobytes()).hexdigest()


def craig_bampton_basis(K_ff, M_ff, K_fp, C_fp, M_fp, system, f_f, n_modes, boundary_inertia, solver):
    """Craig-Bampton basis of the free DOFs around the nonlinear elements.

    Interface: the free DOFs the nonlinear springs and dampers act on and those coupled to the
    prescribed (driven) DOFs; the gravity/applied load is a residual vector, so the static
    preload lies in the basis exactly (:func:`reduced_static_equilibrium`).
    """
    from .analyses.craig_bampton import craig_bampton

    cols = set()
    for D in (system.D_f, system.Dd_f):
        if D is not None and D.nnz:
            cols.update(np.flatnonzero(np.asarray(abs(D).sum(axis=0)).ravel()).tolist())
    for A in (K_fp, C_fp, M_fp):
        if A is not None and A.nnz:
            cols.update(np.flatnonzero(np.asarray(abs(A).sum(axis=1)).ravel()).tolist())
    boundary = np.array(sorted(cols), dtype=np.int64)
    extra = None if f_f is None else np.asarray(f_f, float)[:, None]
    return craig_bampton(K_ff, M_ff, boundary, n_modes, extra_loads=extra, boundary_inertia=boundary_inertia,
                         solver=_positive_definite_solver(solver))


def _positive_definite_solver(solver: str) -> str:
    """The backend for the positive definite fixed-interface problem: PARDISO when ``auto`` finds it
    (one factor serves the block solves of the eigensolver), else cholespy, else ``auto``."""
    if solver != "auto":
        return solver
    from .linalg import available_solvers

    avail = available_solvers()
    return next((name for name in ("pardiso", "cholespy") if name in avail), "auto")


def reduced_static_equilibrium(T, K_ff, system, f_f, u_p, K_fp, *, tol: float) -> np.ndarray:
    """Static equilibrium of the nonlinear system solved in the coordinates ``u_f = T q`` -> ``T q``.

    Exact for a Craig-Bampton basis of :func:`craig_bampton_basis`: with the interface
    displacements ``u_b`` given, the interior's static response is ``Psi u_b + K_ii^-1 f_i``
    (constraint modes plus the load's residual vector), and the springs, dampers and support
    couplings act on interface DOFs only; so the exact equilibrium lies in the span of ``T``
    and the Galerkin (Ritz) solution in that span is it.
    """
    import scipy.sparse as sp

    from .analyses.nonlinear_static import static_equilibrium

    T = np.asarray(T)
    npres = 0 if u_p is None else int(np.size(u_p))
    sysc = system.checked(T.shape[0], npres)
    Kr = T.T @ (K_ff @ T)
    Er = sysc.projected(T)
    K_fp_r = None if K_fp is None else sp.csr_matrix(T.T @ K_fp)
    q = static_equilibrium(sp.csr_matrix(0.5 * (Kr + Kr.T)), Er, T.T @ np.asarray(f_f, float), u_p=u_p,
                           K_fp=K_fp_r, solver="dense", tol=tol)
    return T @ q


def craig_bampton_system_modes(basis, K_ff, M_ff, system, u0, solver, rigid_f=None):
    """What the summary says of a Craig-Bampton basis, and the pending full-model comparison.

    The system modes of the reduced model (springs at their tangent rate in the start state
    ``u0``) are reported beside the full model's, for every mode below the cutoff (highest
    fixed-interface frequency / 1.5) and two more: frequencies and effective masses
    ``(phi^T M r)^2 / (phi^T M phi)`` for the rigid-body fields ``r = rigid_f`` (x, y, z
    translations in kg, rotations about the CG in kg m^2; the influence vectors of a unit
    ground motion, since a rigid motion of the supports moves the vehicle rigidly). The full
    model's modes are computed in a side process (:mod:`hullvib.side_process`) while the
    reduced model steps; :func:`finish_craig_bampton_report` merges them in.
    """
    import scipy.linalg as sla

    from .analyses.modal import solve_modes
    from .analyses.modal_quantities import effective_modal_mass, modal_assurance
    from .nonlinear import tangent_stiffness
    from .side_process import Pending

    n_modes = int(basis.n_modes)
    u_start = np.zeros(K_ff.shape[0]) if u0 is None else u0
    K_sys = (K_ff + tangent_stiffness(system, u_start)).tocsr()
    # n_modes + 2 full-model modes: enough for the system modes below the cutoff on the
    # tracked hull (74 of 80, 143 of 150)
    k_full = int(max(1, min(n_modes + 2, K_ff.shape[0] - 2)))
    full_solver = _positive_definite_solver(solver)

    def full_model():
        w2_full, phi_full, _ = solve_modes(K_sys, M_ff, k_full, "lanczos", full_solver, None, None)
        return np.asarray(w2_full), np.asarray(phi_full)

    pending = Pending(full_model)
    T = basis.T
    w2_red, q_red = sla.eigh(T.T @ (K_sys @ T), T.T @ (M_ff @ T))
    hz_red = np.sqrt(np.maximum(w2_red, 0.0)) / (2 * np.pi)
    cutoff = float(np.max(basis.fixed_interface_hz)) / 1.5 if len(basis.fixed_interface_hz) else 0.0
    k = int(min(len(w2_red), np.count_nonzero(hz_red < cutoff) + 2, k_full))
    phi_red = T @ q_red[:, :k]
    info = {"boundary_dofs": int(len(basis.boundary)), "fixed_interface_modes": n_modes,
            "residual_vectors": int(basis.n_residual), "reduced_size": int(basis.r),
            "fixed_interface_hz": np.asarray(basis.fixed_interface_hz).tolist(),
            "cutoff_hz": cutoff, "system_modes_compared": k,
            "system_hz_reduced": hz_red[:k].tolist()}
    if rigid_f is not None:
        info["effective_mass_components"] = ["x_kg", "y_kg", "z_kg", "rx_kg_m2", "ry_kg_m2", "rz_kg_m2"]
        info["effective_mass_reduced"] = effective_modal_mass(phi_red, M_ff, rigid_f).tolist()

    def compare(w2_full, phi_full):
        """The reduced model's system modes against the full model's (frequencies, MAC, effective masses)."""
        hz_full = np.sqrt(np.maximum(w2_full[:k], 0.0)) / (2 * np.pi)
        phi_full = phi_full[:, :k]
        below = hz_full < cutoff
        rel = np.abs(hz_red[:k] - hz_full) / np.maximum(hz_full, 1e-12)
        out = {"system_hz_full": hz_full.tolist(),
               "system_hz_max_difference_below_cutoff": float(rel[below & (hz_full > 1e-6)].max(initial=0.0)),
               "system_mac_diagonal": np.diag(modal_assurance(phi_red, phi_full, M_ff)).tolist()}
        if rigid_f is not None:
            out["effective_mass_full"] = effective_modal_mass(phi_full, M_ff, rigid_f).tolist()
        return out

    return info, (pending, compare)


def finish_craig_bampton_report(info: dict, comparison) -> dict:
    """``info`` with the full model's system modes of :func:`craig_bampton_basis` merged in
    (or the reason they are missing: the comparison is informative only)."""
    pending, compare = comparison
    try:
        info.update(compare(*pending.result()))
    except Exception as exc:  # noqa: BLE001 - reported in the summary instead of failing the run
        info["system_hz_full"] = f"not computed: {str(exc).splitlines()[0]}"
    return info
