"""hullvib beside OpenSeesPy, pyfe3d + eigsh and CalculiX on the same two models, 25 modes each.

Models: the tracked hull of ``cases/tracked_hull/modal.toml`` (shells, Timoshenko beams, springs,
rigid and distributing links, lumped masses) and a closed shell box of 0.1 m MITC4 quads
(``bench/peers/box_model.py``, 15,564 DOFs). hullvib reads each case and exports its model
(nodes, elements, sections, springs, links, masses, supports) as arrays
(``bench/peers/model_export.py``); each peer gets that same model in its own input:

* OpenSeesPy (``bench/peers/run_opensees.py``): ShellMITC4, ElasticTimoshenkoBeam, zeroLength,
  rigidLink, eigen with ARPACK;
* pyfe3d (``bench/peers/run_pyfe3d.py``): Quad4, BeamC, Spring, lumped mass, scipy's eigsh in
  shift-invert mode;
* CalculiX (``bench/peers/calculix_input.py``): S4, B31, SPRING2, MASS, *RIGID BODY, *EQUATION;
  ccx expands shells and beams into 3-D bricks.

Each run is its own process, timed from start to exit with the child's peak resident set size.
Per round the order is hullvib, then each peer, and the rounds repeat (median of 3 by default);
the ratio is the median over rounds of peer wall time / hullvib wall time of the same round.
hullvib runs through its command line (``hullvib run CASE --out DIR``), the peers from their
input (the OpenSees and pyfe3d scripts read the exported arrays, ccx reads its deck): the
exports are written before the clock starts.

Frequencies are paired by order; the mode shapes (translations of the mesh nodes) are also
paired by the modal assurance criterion, and the report says where that pairing differs from
the order. Peers that are missing are installed (pip for openseespy and pyfe3d, apt-get for
Debian's calculix-ccx) unless ``--no-install`` is given; a peer that still cannot run is
reported as missing and the others go on.

Usage::

    python bench/peers.py                          # both models, all peers, 3 rounds
    python bench/peers.py --models hull --peers opensees --repeat 1
    python bench/peers.py --json peers.json --no-install
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HELPERS = os.path.join(ROOT, "bench", "peers")
sys.path.insert(0, HELPERS)
sys.path.insert(0, os.path.join(ROOT, "bench"))

import box_model  # noqa: E402
import calculix_input  # noqa: E402
from hull_modal import copy_hull_cases  # noqa: E402
import machine_speed  # noqa: E402
import model_export  # noqa: E402

N_MODES = 25
PEERS = ("opensees", "pyfe3d", "calculix")
LABELS = {"hullvib": "hullvib", "opensees": "OpenSeesPy", "pyfe3d": "pyfe3d + eigsh", "calculix": "CalculiX ccx"}

# runs a command, then prints wall time, the peak RSS of its process tree, its exit code and CPU time
_TIMER = r"""
import resource, subprocess, sys, time
t0 = time.perf_counter()
r = subprocess.run(sys.argv[2:], cwd=sys.argv[1], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
wall = time.perf_counter() - t0
ru = resource.getrusage(resource.RUSAGE_CHILDREN)
sys.stderr.write(r.stderr)
sys.stdout.write(f"@@ {wall} {ru.ru_maxrss} {r.returncode} {ru.ru_utime + ru.ru_stime}\n" + r.stdout)
"""


# ----------------------------------------------------------------------------------------------
# peers present or installed
# ----------------------------------------------------------------------------------------------
def _python_module_ok(module: str) -> bool:
    if importlib.util.find_spec(module.split(".")[0]) is None:
        return False
    r = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True, text=True)
    return r.returncode == 0


def _apt_install(package: str) -> bool:
    """apt-get install (with an update if the first try fails), as root only; True if it succeeded."""
    if not shutil.which("apt-get") or os.geteuid() != 0:
        return False
    r = subprocess.run(["apt-get", "install", "-y", "-q", package], capture_output=True)
    if r.returncode != 0:
        subprocess.run(["apt-get", "update", "-q"], capture_output=True)
        r = subprocess.run(["apt-get", "install", "-y", "-q", package], capture_output=True)
    return r.returncode == 0


def ensure_peers(wanted, install: bool) -> dict:
    """{peer: None if usable else the reason it is not}; installs what is missing when asked."""
    status = {}
    for peer in wanted:
        if peer in ("opensees", "pyfe3d"):
            module, package = ("openseespy.opensees", "openseespy") if peer == "opensees" else ("pyfe3d", "pyfe3d")
            if not _python_module_ok(module) and install:
                print(f"installing {package} (pip) ...", flush=True)
                # openseespy 3.8 needs Python 3.12: pip would otherwise fail to resolve it on 3.11
                spec = package if peer != "opensees" or sys.version_info >= (3, 12) else "openseespy<3.8"
                subprocess.run([sys.executable, "-m", "pip", "install", "-q", spec], check=False)
            if peer == "opensees" and not _python_module_ok(module) and install and _apt_install("libopenblas0-pthread"):
                print("installed OpenBLAS (apt-get) for OpenSees' libblas.so.3 / liblapack.so.3", flush=True)
            status[peer] = None if _python_module_ok(module) else f"python module {module} missing (pip install {package})"
        else:
            if shutil.which("ccx") is None and install:
                print("installing calculix-ccx (apt-get) ...", flush=True)
                _apt_install("calculix-ccx")
            status[peer] = None if shutil.which("ccx") else "ccx missing (apt-get install calculix-ccx)"
    return status


# ----------------------------------------------------------------------------------------------
# one timed process
# ----------------------------------------------------------------------------------------------
def timed(cmd, cwd) -> dict:
    r = subprocess.run([sys.executable, "-c", _TIMER, cwd, *cmd], capture_output=True, text=True)
    head, _, rest = r.stdout.partition("\n")
    _, wall, peak_kb, rc, cpu = head.split()
    return {"wall_s": float(wall), "cpu_s": float(cpu), "peak_rss_mb": int(peak_kb) / 1024.0, "rc": int(rc),
            "stdout": rest, "stderr": r.stderr}


def run_hullvib(case: str, work: str) -> dict:
    out = os.path.join(work, "hullvib_out")
    shutil.rmtree(out, ignore_errors=True)
    r = timed([sys.executable, "-m", "hullvib.cli", "run", case, "--out", out], ROOT)
    if r["rc"] != 0:
        raise RuntimeError(f"hullvib failed: {r['stderr'][-1500:]}")
    with open(os.path.join(out, "summary.json")) as fh:
        s = json.load(fh)
    r.update(frequencies_hz=np.array(s["frequencies_hz"]), dofs=s["free_dofs"], timings=s.get("timings_s", {}),
             solver=s.get("solver"), results=out)
    return r


def run_peer(peer: str, npz: str, work: str, n_mesh: int) -> dict:
    if peer == "calculix":
        for ext in (".dat", ".frd", ".sta", ".cvg", ".12d"):
            if os.path.exists(os.path.join(work, "ccx_model" + ext)):
                os.remove(os.path.join(work, "ccx_model" + ext))
        r = timed(["ccx", "-i", "ccx_model"], work)
        if r["rc"] != 0 or not os.path.exists(os.path.join(work, "ccx_model.dat")):
            raise RuntimeError(f"ccx failed: {(r['stdout'] + r['stderr'])[-1500:]}")
        r["frequencies_hz"] = calculix_input.read_frequencies(os.path.join(work, "ccx_model.dat"))
        r["dofs"] = calculix_input.read_equation_count(r["stdout"])
        r["shapes"] = calculix_input.read_frd_displacements(os.path.join(work, "ccx_model.frd"), n_mesh)
        return r
    script = os.path.join(HELPERS, "run_opensees.py" if peer == "opensees" else "run_pyfe3d.py")
    out = os.path.join(work, f"{peer}_out.npz")
    r = timed([sys.executable, script, npz, str(N_MODES), out], HELPERS)
    if r["rc"] != 0:
        raise RuntimeError(f"{peer} failed: {r['stderr'][-1500:]}")
    with np.load(out) as f:
        r.update(frequencies_hz=f["frequencies_hz"], shapes=f["shapes"], dofs=int(f["dofs"]),
                 timings={"import": float(f["t_import"]), "build": float(f["t_build"]), "eigen": float(f["t_eigen"])})
    return r


# ----------------------------------------------------------------------------------------------
# comparison
# ----------------------------------------------------------------------------------------------
def hullvib_shapes(results: str, n_mesh: int) -> np.ndarray | None:
    """(n_modes, n_mesh, 3) translations from the run's modes.vtu, None if it has none."""
    path = os.path.join(results, "modes.vtu")
    if not os.path.exists(path):
        return None
    import meshio

    m = meshio.read(path)
    keys = sorted(k for k in m.point_data if k.startswith("mode_"))
    return np.array([m.point_data[k][:n_mesh] for k in keys]) if keys else None


def mac_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """MAC_ij = |a_i . b_j|^2 / (|a_i|^2 |b_j|^2) of two (n, m, 3) sets of shapes."""
    A = a.reshape(len(a), -1)
    B = b.reshape(len(b), -1)
    num = (A @ B.T) ** 2
    return num / np.outer((A * A).sum(1), (B * B).sum(1)).clip(1e-300)


def compare(ref_f, ref_shapes, f, shapes) -> dict:
    n = min(len(ref_f), len(f))
    rel = f[:n] / ref_f[:n] - 1.0
    out = {"max_rel_first10": float(np.abs(rel[:10]).max()), "mean_rel_first10": float(np.abs(rel[:10]).mean()),
           "max_rel_all": float(np.abs(rel).max()), "mean_rel_all": float(np.abs(rel).mean()),
           "rel": rel.tolist(), "mac_pairing": None}
    if ref_shapes is not None and shapes is not None and len(shapes) and np.abs(shapes).max() > 0:
        from scipy.optimize import linear_sum_assignment

        mac = mac_matrix(ref_shapes[:n], shapes[:n])
        _, cols = linear_sum_assignment(-mac)
        rel_mac = f[cols] / ref_f[:n] - 1.0
        swapped = [(i + 1, int(c) + 1) for i, c in enumerate(cols) if c != i]
        out["mac_pairing"] = {"peer_mode_of": (cols + 1).tolist(), "mac": mac[np.arange(n), cols].tolist(),
                              "mac_by_order": np.diag(mac).tolist(), "differs_at": swapped,
                              "max_rel_first10": float(np.abs(rel_mac[:10]).max()),
                              "max_rel_all": float(np.abs(rel_mac).max()), "rel": rel_mac.tolist()}
    return out


def prepare_model(name: str, work: str) -> tuple[str, dict]:
    """(case path, exported arrays) of a model."""
    if name == "hull":
        case = os.path.join(ROOT, "cases", "tracked_hull", "modal.toml")
    elif name == "hull-rigid":
        case = write_hull_case_without_rbe3(work)
    else:
        case = box_model.write_box_case(work)
    return case, model_export.export_model(case)


def write_hull_case_without_rbe3(work: str) -> str:
    """The tracked hull's modal case with every mass attached in a way each peer represents exactly
    (:func:`masses_without_rbe3`), written into ``work`` (a copy of the case files, the mesh read from
    the repository); returns the modal case's path."""
    mesh = os.path.join(ROOT, "meshes", "tracked_hull.msh")
    case_dir = copy_hull_cases(work, mesh, lambda name, text: masses_without_rbe3(text)
                               if name == "hull_structure.toml" else text)
    return os.path.join(case_dir, "modal.toml")


def masses_without_rbe3(text: str) -> str:
    """A case file's ``[[masses]]`` with no distributing link: those placed at a CG (``at``) become
    ``distribute = "rigid"`` (an RBE2 spider: OpenSees' rigidLink beam), the other masses on several
    nodes ``distribute = "equal"``; masses that name their ``distribute`` keep it."""
    head, *blocks = text.split("[[masses]]\n")
    for i, block in enumerate(blocks):
        body, sep, rest = block.partition("\n\n")
        if "distribute =" not in body:
            body += '\ndistribute = "rigid"' if "\nat = " in "\n" + body else '\ndistribute = "equal"'
        blocks[i] = body + sep + rest
    return "[[masses]]\n".join([head, *blocks])


def load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--models", nargs="+", default=["hull", "box"], choices=["hull", "box", "hull-rigid"],
                   help="hull-rigid: the hull with its masses rigidly attached or spread, no RBE3 (OpenSees has none)")
    p.add_argument("--peers", nargs="+", default=list(PEERS), choices=list(PEERS))
    p.add_argument("--repeat", type=int, default=3, help="rounds (hullvib, then each peer); median over rounds")
    p.add_argument("--no-install", action="store_true", help="do not pip / apt-get install missing peers")
    p.add_argument("--json", default=None, help="write all figures to this JSON file")
    args = p.parse_args(argv)

    status = ensure_peers(args.peers, install=not args.no_install)
    for peer, why in status.items():
        if why:
            print(f"{LABELS[peer]}: not run: {why}")
    peers = [q for q in args.peers if status[q] is None]
    print(f"load average at start: {load_average()}", flush=True)
    report = {"load_average_start": load_average(), "machine_start": machine_speed.measure(), "models": {}}
    print(machine_speed.line(report["machine_start"]), flush=True)
    for name in args.models:
        with tempfile.TemporaryDirectory(prefix=f"peers_{name}_") as work:
            case, data = prepare_model(name, work)
            npz = os.path.join(work, "model.npz")
            np.savez(npz, **data)
            n_mesh = int(data["n_mesh_nodes"])
            usable = list(peers)
            if "calculix" in usable:
                try:
                    calculix_input.write_deck(data, os.path.join(work, "ccx_model.inp"), N_MODES)
                except NotImplementedError as exc:
                    print(f"{name}: CalculiX: not run: {exc}")
                    usable.remove("calculix")
            runs = {k: [] for k in ["hullvib", *usable]}
            failed = {}
            for rnd in range(args.repeat):
                runs["hullvib"].append(run_hullvib(case, work))
                for peer in usable:
                    if peer in failed:
                        continue
                    try:
                        runs[peer].append(run_peer(peer, npz, work, n_mesh))
                    except RuntimeError as exc:
                        failed[peer] = str(exc)
                        print(f"{name}: {LABELS[peer]} failed: {exc}", flush=True)
                print(f"{name}: round {rnd + 1}/{args.repeat} done (load average {load_average()}): " + ", ".join(
                    f"{LABELS[k]} {v[-1]['wall_s']:.1f} s wall, {v[-1]['cpu_s']:.1f} s CPU, {v[-1]['peak_rss_mb']:.0f} MB"
                    for k, v in runs.items() if len(v) == rnd + 1), flush=True)
            report["models"][name] = summarise(name, runs, failed, n_mesh)
    report["load_average_end"] = load_average()
    print(f"load average at end: {report['load_average_end']}")
    report["machine_end"] = machine_speed.measure()
    print(machine_speed.line(report["machine_end"]))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=2)
    return 0


def summarise(name: str, runs: dict, failed: dict, n_mesh: int) -> dict:
    hv = runs["hullvib"]
    ref_f = hv[-1]["frequencies_hz"]
    ref_shapes = hullvib_shapes(hv[-1]["results"], n_mesh)
    rows = {}
    print(f"\n== {name}: {N_MODES} modes, median of {len(hv)} alternated runs ==")
    print(f"{'code':<16} {'DOFs':>8} {'wall s':>8} {'CPU s':>8} {'x hullvib':>10} {'peak MB':>8}  "
          f"{'max |df/f| 1-10':>15} {'max |df/f| 1-25':>15}  pairing")
    for code, rs in runs.items():
        if not rs:
            continue
        wall = statistics.median(r["wall_s"] for r in rs)
        cpu = statistics.median(r["cpu_s"] for r in rs)
        ratio = statistics.median(r["wall_s"] / h["wall_s"] for r, h in zip(rs, hv))
        peak = max(r["peak_rss_mb"] for r in rs)
        row = {"dofs": rs[-1]["dofs"], "wall_s": wall, "cpu_s": cpu, "walls_s": [r["wall_s"] for r in rs], "ratio_to_hullvib": ratio,
               "peak_rss_mb": peak, "frequencies_hz": np.asarray(rs[-1]["frequencies_hz"]).tolist(),
               "timings_s": rs[-1].get("timings", {})}
        if code == "hullvib":
            cmp_txt = f"{'':>15} {'':>15}  (reference)"
        else:
            c = compare(ref_f, ref_shapes, np.asarray(rs[-1]["frequencies_hz"]), rs[-1].get("shapes"))
            row["comparison"] = c
            mp = c["mac_pairing"]
            if mp is None:
                pairing = "order (no shapes for MAC)"
            elif not mp["differs_at"]:
                pairing = f"order = MAC (min MAC {min(mp['mac'][:10]):.2f} on 1-10)"
            else:
                pairing = (f"MAC differs at {mp['differs_at'][:6]}{' ...' if len(mp['differs_at']) > 6 else ''}; "
                           f"by MAC: {mp['max_rel_first10']:.2%} / {mp['max_rel_all']:.2%}")
            cmp_txt = f"{c['max_rel_first10']:>15.3%} {c['max_rel_all']:>15.3%}  {pairing}"
        print(f"{LABELS[code]:<16} {row['dofs'] or 0:>8} {wall:>8.2f} {cpu:>8.2f} {ratio:>10.2f} {peak:>8.0f}  {cmp_txt}")
        rows[code] = row
    print("frequencies (Hz), by order:")
    print("  mode " + "".join(f"{LABELS[c]:>16}" for c in rows))
    for i in range(N_MODES):
        vals = [rows[c]["frequencies_hz"][i] if i < len(rows[c]["frequencies_hz"]) else float("nan") for c in rows]
        print(f"  {i + 1:>4} " + "".join(f"{v:>16.4f}" for v in vals))
    for peer, why in failed.items():
        print(f"  {LABELS[peer]} failed: {why[:300]}")
    return {"codes": rows, "failed": failed}


if __name__ == "__main__":
    sys.exit(main())
