"""Bad input through the real CLI: exit code 2, one stderr line naming the file and the key, no traceback,
no result files left behind.

Every case is written into its own folder and all of them are run once, concurrently (each run is a
separate ``python -m hullvib.cli`` process, most of whose time is start-up), by a module fixture; the
parametrised tests then check one case each.
"""

from __future__ import annotations

import concurrent.futures
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from conftest import BICYCLE, MESHES, STEEL, line_mesh, result_files, run_cli, write_case, write_mesh

# --------------------------------------------------------------------------- base cases
BEAM_MODAL = """
[mesh]
file = "beam.msh"
""" + STEEL + """
[[beams]]
set = "members"
material = "steel"
section = { shape = "circle", d = 0.05 }

[[supports]]
nodes = "start"
fix = "all"

[analysis]
type = "modal"
modes = 3
"""

SHELL_MODAL = """
[mesh]
file = "plate.msh"
""" + STEEL + """
[[shells]]
set = "plate"
material = "steel"
thickness = 0.0

[[supports]]
nodes = "edge"
fix = "all"

[analysis]
type = "modal"
modes = 3
"""



@dataclass
class BadCase:
    """One bad input: how to build it, and what its single error line must name."""

    name: str
    build: object                 # callable(folder: Path) -> list of CLI args (after "run")
    names_file: str               # file name (basename) the message must contain
    names_key: str                # key or set the message must contain
    says: list[str] = field(default_factory=list)  # further phrases the message must contain


def _beam(folder: Path, text: str, n: int = 4) -> list:
    line_mesh(folder / "beam.msh", n, 2.0)
    return [write_case(folder / "case.toml", text)]


def _replace(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def _missing_case(folder):
    return [folder / "nope.toml"]


def _missing_mesh(folder):
    return [write_case(folder / "case.toml", _replace(BEAM_MODAL, '"beam.msh"', '"absent.msh"'))]


def _not_toml(folder):
    return _beam(folder, BEAM_MODAL + "\n[analysis\n")


def _unknown_key(folder):
    return _beam(folder, _replace(BEAM_MODAL, "modes = 3", "mode = 3"))


def _unknown_set(folder):
    return _beam(folder, _replace(BEAM_MODAL, 'nodes = "start"', 'nodes = "strat"'))


def _unknown_material(folder):
    return _beam(folder, _replace(BEAM_MODAL, 'material = "steel"', 'material = "steal"'))


def _string_for_number(folder):
    return _beam(folder, _replace(BEAM_MODAL, "E = 210e9", 'E = "210e9"'))


def _negative_E(folder):
    return _beam(folder, _replace(BEAM_MODAL, "E = 210e9", "E = -210e9"))


def _zero_E(folder):
    return _beam(folder, _replace(BEAM_MODAL, "E = 210e9", "E = 0.0"))


def _nu_half(folder):
    return _beam(folder, _replace(BEAM_MODAL, "nu = 0.3", "nu = 0.5"))


def _nu_below(folder):
    return _beam(folder, _replace(BEAM_MODAL, "nu = 0.3", "nu = -1.2"))


def _zero_section(folder):
    return _beam(folder, _replace(BEAM_MODAL, "d = 0.05", "d = 0.0"))


def _negative_section(folder):
    return _beam(folder, _replace(BEAM_MODAL, 'shape = "circle", d = 0.05', 'shape = "rect", b = 0.05, h = -0.1'))


def _zero_thickness(folder):
    # 2 x 2 quads on a 1 m square plate
    x, y = np.meshgrid(np.linspace(0, 1, 3), np.linspace(0, 1, 3), indexing="ij")
    pts = np.column_stack([x.ravel(), y.ravel(), np.zeros(9)])
    nid = np.arange(9).reshape(3, 3)
    quads = np.array([[nid[i, j], nid[i + 1, j], nid[i + 1, j + 1], nid[i, j + 1]] for i in range(2) for j in range(2)])
    write_mesh(folder / "plate.msh", pts, {"quad": quads}, {"plate": {"quad": np.arange(4)}}, {"edge": nid[0]})
    return [write_case(folder / "case.toml", SHELL_MODAL)]


def _zero_length_beam(folder):
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0]], float)  # nodes 2 and 3 coincide
    write_mesh(folder / "beam.msh", pts, {"line": [[0, 1], [1, 2], [2, 3]]}, {"members": {"line": [0, 1, 2]}},
               {"start": [0]})
    return [write_case(folder / "case.toml", BEAM_MODAL)]


def _parallel_orientation(folder):
    return _beam(folder, _replace(BEAM_MODAL, 'd = 0.05 }', 'd = 0.05 }\norientation = [2.0, 0.0, 0.0]'))


def _mechanism(folder):
    # node 6 is on no element: a mass there has nothing to hold it
    pts = np.vstack([np.column_stack([np.linspace(0, 2, 5), np.zeros(5), np.zeros(5)]), [[3.0, 1.0, 0.0]]])
    write_mesh(folder / "beam.msh", pts, {"line": np.column_stack([np.arange(4), np.arange(1, 5)])},
               {"members": {"line": np.arange(4)}}, {"start": [0], "loose": [5]})
    return [write_case(folder / "case.toml", BEAM_MODAL + '\n[[masses]]\nnodes = "loose"\nmass = 5.0\n')]


def _static_unsupported(folder):
    text = _replace(BEAM_MODAL, '[[supports]]\nnodes = "start"\nfix = "all"\n', "")
    text = _replace(text, 'type = "modal"\nmodes = 3', 'type = "static"')
    return _beam(folder, text + '\n[[loads]]\nnodes = "end"\nforce = [0.0, 0.0, -100.0]\n')


def _zero_modes(folder):
    return _beam(folder, _replace(BEAM_MODAL, "modes = 3", "modes = 0"))


def _unknown_analysis(folder):
    return _beam(folder, _replace(BEAM_MODAL, 'type = "modal"', 'type = "modall"'))


def _missing_include(folder):
    return _beam(folder, 'include = "shared.toml"\n' + BEAM_MODAL)


def _unknown_dof(folder):
    return _beam(folder, _replace(BEAM_MODAL, 'fix = "all"', 'fix = ["ux", "uw"]'))


def _out_inside_file(folder):
    (folder / "occupied").write_text("a regular file\n")
    return _beam(folder, BEAM_MODAL) + ["--out", folder / "occupied" / "out"]


def _bicycle(folder, text):
    return [write_case(folder / "case.toml", text)]


def _zero_dt(folder):
    return _bicycle(folder, _replace(BICYCLE, "dt = 0.002", "dt = 0.0"))


def _duration_below_dt(folder):
    return _bicycle(folder, _replace(BICYCLE, "duration = 0.1", "duration = 0.001"))


def _gamma_below_half(folder):
    return _bicycle(folder, _replace(BICYCLE, "duration = 0.1", "duration = 0.1\ngamma = 0.4"))


def _probe_no_node(folder):
    return _bicycle(folder, _replace(BICYCLE, 'nodes = "centre"', 'nodes = "cnetre"'))


def _probe_node_id(folder):
    return _bicycle(folder, _replace(BICYCLE, 'nodes = "centre"', "node = 999"))


def _terrain_not_monotone(folder):
    (folder / "profile.csv").write_text("distance,height\n0.0,0.0\n1.0,0.01\n0.5,0.02\n2.0,0.0\n")
    text = _replace(BICYCLE, 'profile = "haversine"\nheight = 0.05\nlength = 0.5\n', 'profile = "table"\nfile = "profile.csv"\n')
    return _bicycle(folder, text)


def _rayleigh_equal_frequencies(folder):
    return _bicycle(folder, BICYCLE + '\n[damping]\ntype = "rayleigh"\nfrequencies_hz = [2.0, 2.0]\nratio = 0.02\n')


def _rayleigh_alpha_and_frequencies(folder):
    # two definitions of the same damping: alpha would be silently dropped
    return _bicycle(folder, BICYCLE + '\n[damping]\ntype = "rayleigh"\nalpha = 0.5\nfrequencies_hz = [1.0, 10.0]\n'
                    'ratio = 0.02\n')


def _unknown_solver(folder):
    return _bicycle(folder, _replace(BICYCLE, "duration = 0.1", 'duration = 0.1\nsolver = "mumps"'))


def _misspelt_profile(folder):
    return _bicycle(folder, _replace(BICYCLE, 'profile = "haversine"', 'profile = "havresine"'))


def _ride_probe_missing(folder):
    return _bicycle(folder, BICYCLE + '\n[ride]\nseat = "driver"\n')


def _spring_law_bad(folder):
    return _bicycle(folder, _replace(BICYCLE, "stiffness = [1e6, 1e6, 2e5, 0.0, 0.0, 0.0]",
                                     'law = {type = "hydrogas", p0 = 1e6, area = 0.01, volume = -1.0}\ndof = "uz"'))


def _corrupt_mesh(folder):
    (folder / "beam.msh").write_text("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0\n")
    return [write_case(folder / "case.toml", BEAM_MODAL)]


CASES = [
    BadCase("missing case file", _missing_case, "nope.toml", "nope.toml", ["not found"]),
    BadCase("missing mesh file", _missing_mesh, "absent.msh", "absent.msh", ["not found"]),
    BadCase("corrupt mesh file", _corrupt_mesh, "beam.msh", "beam.msh", ["cannot read mesh"]),
    BadCase("not TOML", _not_toml, "case.toml", "case.toml", ["TOML"]),
    BadCase("unknown key", _unknown_key, "case.toml", "analysis.mode", ["unknown key", "did you mean 'modes'"]),
    BadCase("unknown set", _unknown_set, "case.toml", "supports[0].nodes", ["'strat'", "did you mean 'start'"]),
    BadCase("unknown material", _unknown_material, "case.toml", "beams[0].material", ["'steal'"]),
    BadCase("string for a number", _string_for_number, "case.toml", "materials.steel.E", ["must be a number"]),
    BadCase("negative E", _negative_E, "case.toml", "materials.steel.E", ["positive"]),
    BadCase("zero E", _zero_E, "case.toml", "materials.steel.E", ["positive"]),
    BadCase("nu = 0.5", _nu_half, "case.toml", "materials.steel.nu", ["(-1, 0.5)"]),
    BadCase("nu < -1", _nu_below, "case.toml", "materials.steel.nu", ["(-1, 0.5)"]),
    BadCase("zero section size", _zero_section, "case.toml", "beams[0].section", ["'d'"]),
    BadCase("negative section size", _negative_section, "case.toml", "beams[0].section", ["'h'"]),
    BadCase("zero shell thickness", _zero_thickness, "case.toml", "shells[0].thickness", ["positive"]),
    BadCase("zero-length beam", _zero_length_beam, "case.toml", "beams[0].set", ["zero-length"]),
    BadCase("orientation parallel to the axis", _parallel_orientation, "case.toml", "beams[0].orientation",
            ["parallel", "[2.0, 0.0, 0.0]"]),
    BadCase("mechanism", _mechanism, "case.toml", "node 6", ["mechanism"]),
    BadCase("static without supports", _static_unsupported, "case.toml", "supports", ["without supports"]),
    BadCase("modes < 1", _zero_modes, "case.toml", "analysis.modes", ["at least 1"]),
    BadCase("unknown analysis type", _unknown_analysis, "case.toml", "analysis.type", ["did you mean 'modal'"]),
    BadCase("include of a missing file", _missing_include, "case.toml", "include", ["shared.toml"]),
    BadCase("unknown DOF name", _unknown_dof, "case.toml", "supports[0].fix", ["'uw'"]),
    BadCase("output folder not writable", _out_inside_file, "occupied", "--out", ["not writable"]),
    BadCase("transient dt = 0", _zero_dt, "case.toml", "analysis.dt", []),
    BadCase("duration shorter than dt", _duration_below_dt, "case.toml", "analysis.duration", []),
    BadCase("gamma < 1/2", _gamma_below_half, "case.toml", "analysis.gamma", []),
    BadCase("probe set names no node", _probe_no_node, "case.toml", "probes[0].nodes", ["'cnetre'"]),
    BadCase("probe node id out of range", _probe_node_id, "case.toml", "probes[0].node", ["999"]),
    BadCase("Rayleigh frequencies not distinct", _rayleigh_equal_frequencies, "case.toml", "damping.frequencies_hz",
            []),
    BadCase("Rayleigh alpha and frequencies both given", _rayleigh_alpha_and_frequencies, "case.toml", "damping",
            []),
    BadCase("terrain table not monotone", _terrain_not_monotone, "profile.csv", "terrain", ["increasing"]),
    BadCase("unknown solver", _unknown_solver, "case.toml", "analysis.solver", ["'mumps'"]),
    BadCase("misspelt terrain profile", _misspelt_profile, "case.toml", "terrain.profile",
            ["did you mean 'haversine'"]),
    BadCase("[ride] names no probe", _ride_probe_missing, "case.toml", "ride.seat", ["'driver'"]),
    BadCase("bad spring law", _spring_law_bad, "case.toml", "springs[0].law.volume", ["positive"]),
]

RESULT_NAMES = ("summary.json", "modes.csv", "modes.vtu", "modes.pvd", "static.vtu", "reactions.csv",
                "history.csv", "transient.pvd")


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    """Build every bad case in its own folder and run them all (4 at a time)."""
    root = tmp_path_factory.mktemp("bad")
    jobs = {}
    for i, case in enumerate(CASES):
        folder = root / f"case{i:02d}"
        folder.mkdir()
        args = case.build(folder)
        if "--out" not in args:
            args = args + ["--out", folder / "out"]
        out = Path(args[args.index("--out") + 1])
        jobs[case.name] = (args, out)
    with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
        futures = {name: pool.submit(run_cli, "run", *args) for name, (args, _) in jobs.items()}
        return {name: (fut.result(), jobs[name][1]) for name, fut in futures.items()}


def test_at_least_fourteen_distinct_cases():
    assert len({c.name for c in CASES}) == len(CASES) >= 14


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_bad_input_is_one_clean_error_line(case, outcomes):
    proc, out = outcomes[case.name]
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip("\n").split("\n")
    assert len(lines) == 1, proc.stderr
    line = lines[0]
    assert line.startswith("hullvib: error: "), line
    assert case.names_file in line, f"the message does not name the file {case.names_file!r}: {line}"
    assert case.names_key in line, f"the message does not name {case.names_key!r}: {line}"
    for phrase in case.says:
        assert phrase in line, f"missing {phrase!r}: {line}"
    assert proc.stdout == "" or "results in" not in proc.stdout
    left = [f for f in result_files(out) if Path(f).name in RESULT_NAMES or f.endswith((".vtu", ".png", ".csv"))]
    assert left == [], f"partial output left in {out}: {left}"
