"""Result folders: which files each analysis writes, and the text the CLI prints.

The writers take result objects (:mod:`hullvib.results`) only: everything they write comes
from the result (its arrays, its :class:`~hullvib.results.CaseInfo` and its
:class:`~hullvib.results.ModelGeometry`), never from the case file or the model.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from hullvib.errors import InputError
from hullvib.results import ModalResult, StaticResult, TransientResult

from .tables import write_csv, write_geometry, write_json
from .vtk import write_modes_vtu, write_static_vtu

GEOMETRY_FILE = "geometry.npz"


def _base_summary(result, total_time_s: float | None) -> dict:
    info = result.case.model
    timings = dict(result.timings)
    if total_time_s is not None:
        timings["total"] = total_time_s
    return {
        "case": result.case.path,
        "title": result.case.title,
        "analysis": result.case.analysis,
        "nodes": info["nodes"],
        "dofs": info["dofs"],
        "free_dofs": info["free_dofs"],
        "total_mass_kg": info["total_mass_kg"],
        "cg_m": info["cg_m"],
        "inertia_cg_kg_m2": info["inertia_cg_kg_m2"],
        "elements": {k: v["total"] for k, v in info["elements"].items()},
        "timings_s": timings,
    }


def _vtk_enabled(result) -> bool:
    return bool(result.case.output["vtk"])


def _plots_enabled(result) -> bool:
    return bool(result.case.output["plots"])


def write_results(result, folder: str, total_time_s: float | None = None) -> None:
    """Write a static, modal or transient result into ``folder`` (the files ``hullvib run`` writes).

    ``total_time_s`` (the run's wall time) is added to ``summary.json``'s timings when given.
    """
    if isinstance(result, StaticResult):
        write_static_outputs(folder, result, total_time_s)
    elif isinstance(result, ModalResult):
        write_modal_outputs(folder, result, total_time_s)
    elif isinstance(result, TransientResult):
        write_transient_outputs(folder, result, total_time_s)
    else:
        raise TypeError(f"not a result object: {type(result).__name__}")


def write_static_outputs(folder: str, result: StaticResult, total_time_s: float | None = None) -> None:
    geo = result.geometry
    if _vtk_enabled(result):
        write_static_vtu(os.path.join(folder, "static.vtu"), geo, result)
    write_geometry(os.path.join(folder, GEOMETRY_FILE), geo)
    nodes = result.supported_nodes
    R = result.reaction
    write_csv(os.path.join(folder, "reactions.csv"), {
        "node": [geo.node_name(n) for n in nodes],
        "x_m": geo.points[nodes, 0], "y_m": geo.points[nodes, 1], "z_m": geo.points[nodes, 2],
        "fx_N": R[nodes, 0], "fy_N": R[nodes, 1], "fz_N": R[nodes, 2],
        "mx_Nm": R[nodes, 3], "my_Nm": R[nodes, 4], "mz_Nm": R[nodes, 5]})
    s = _base_summary(result, total_time_s)
    s.update(result.summary)
    write_json(os.path.join(folder, "summary.json"), s)


def write_modal_outputs(folder: str, result: ModalResult, total_time_s: float | None = None) -> None:
    out = result.case.output
    cols = {"mode": np.arange(1, len(result.frequencies_hz) + 1), "frequency_hz": result.frequencies_hz,
            "omega_rad_s": np.sqrt(np.clip(result.omega2, 0, None))}
    cols.update(result.table)
    write_csv(os.path.join(folder, "modes.csv"), cols)
    write_geometry(os.path.join(folder, GEOMETRY_FILE), result.geometry)
    if _vtk_enabled(result):
        write_modes_vtu(os.path.join(folder, "modes.vtu"), result.geometry, result)
        if out.get("animate"):
            from .animation import write_mode_animation

            write_mode_animation(folder, result, fraction=float(out["mode_scale"]), frames=int(out["frames_per_cycle"]))
    s = _base_summary(result, total_time_s)
    s.update(result.summary)
    write_json(os.path.join(folder, "summary.json"), s)


def format_static_lines(result: StaticResult) -> list[str]:
    """Peak displacement (and stress) lines ``hullvib run`` prints for a static result."""
    s = result.summary
    lines = [f"peak displacement {s['peak_displacement_m']:.6g} m at {s['peak_displacement_node']}"]
    if "max_von_mises_Pa" in s:
        lines.append(f"max von Mises stress {s['max_von_mises_Pa'] / 1e6:.6g} MPa")
    return lines


def format_mode_table(result) -> str:
    lines = [f"{'mode':>4}  {'frequency (Hz)':>14}  kind"]
    kinds = result.table.get("kind", [""] * len(result.frequencies_hz))
    where = result.table.get("dominant_set", [""] * len(result.frequencies_hz))
    for i, f in enumerate(result.frequencies_hz):
        lines.append(f"{i + 1:>4}  {f:>14.6g}  {kinds[i]}" + (f" ({where[i]})" if where[i] else ""))
    return "\n".join(lines)


#: how a lumped mass is attached (``Model.mass_items[...]["attached"]``), as ``hullvib info`` says it
ATTACHMENT_WORDS = {"rbe3": ", distributing link", "rigid": ", rigid", "equal": ", spread equally"}


def format_info(info: dict) -> str:
    lines = [f"{info['title']}",
             f"  nodes          {info['nodes']}" + (f" (+{info['reference_nodes']} reference nodes)"
                                                     if info["reference_nodes"] else ""),
             f"  DOFs           {info['dofs']}: {info['free_dofs']} free, {info['supported_dofs']} supported, "
             f"{info['dependent_dofs']} eliminated by links, {info['removed_dofs']} unstiffened (dropped)"]
    lines.append("  elements")
    for kind, c in info["elements"].items():
        sets = ", ".join(f"{k} {v}" for k, v in c["sets"].items())
        lines.append(f"    {kind:<14} {c['total']:>7}   ({sets})")
    if info.get("lumped_masses"):
        lines.append("  lumped masses")
        for m in info["lumped_masses"]:
            at = m["at"]
            how = ATTACHMENT_WORDS.get(m.get("attached"), "")
            lines.append(f"    {m['name']:<24} {m['mass']:>10.6g} kg at ({at[0]:.4g}, {at[1]:.4g}, {at[2]:.4g}) m{how}")
    cg = info["cg_m"]
    lines.append(f"  total mass     {info['total_mass_kg']:.9g} kg")
    lines.append(f"  CG             ({cg[0]:.6g}, {cg[1]:.6g}, {cg[2]:.6g}) m")
    lines.append("  inertia about CG (kg m^2)")
    for row in info["inertia_cg_kg_m2"]:
        lines.append("    " + "  ".join(f"{v:>14.7g}" for v in row))
    return "\n".join(lines)


def read_modal_result(folder: str):
    """Frequencies (from summary.json) and mode shapes (n, nn, 6) (from modes.vtu) of a modal result folder."""
    import meshio

    summ = os.path.join(folder, "summary.json")
    vtu = os.path.join(folder, "modes.vtu")
    for path in (summ, vtu):
        if not os.path.isfile(path):
            raise InputError("not a modal result folder (missing " + os.path.basename(path) + ")", file=folder)
    with open(summ) as fh:
        freq = np.array(json.load(fh).get("frequencies_hz", []), float)
    mesh = meshio.read(vtu)
    shapes = []
    for i in range(len(freq)):
        t = mesh.point_data.get(f"mode_{i + 1:03d}")
        r = mesh.point_data.get(f"rot_{i + 1:03d}")
        if t is None:
            break
        shapes.append(np.hstack([t, r if r is not None else np.zeros_like(t)]))
    return freq[: len(shapes)], np.array(shapes), mesh


def compare_modal_results(folder_a: str, folder_b: str, out: str | None = None) -> str:
    """MAC matrix between two modal results on the same mesh; writes mac.csv and pairs.csv."""
    from hullvib.analyses.modal_quantities import modal_assurance, pair_modes

    fa, sa, ma = read_modal_result(folder_a)
    fb, sb, mb = read_modal_result(folder_b)
    if sa.shape[1:] != sb.shape[1:]:
        raise InputError(f"the two results are on different meshes ({sa.shape[1]} vs {sb.shape[1]} nodes)",
                         file=folder_b)
    # translations only: rotations (rad) and translations (m) do not share a unit
    A = sa[:, :, :3].reshape(len(fa), -1).T
    B = sb[:, :, :3].reshape(len(fb), -1).T
    mac = modal_assurance(A, B)
    out = out or os.path.join(folder_b, "mac.csv")
    cols = {"mode_a": np.arange(1, len(fa) + 1), "frequency_a_hz": fa}
    for j in range(len(fb)):
        cols[f"b{j + 1:03d}"] = mac[:, j]
    write_csv(out, cols)
    pairs = pair_modes(fa, A, fb, B)
    rows = {"mode_a": [], "mode_b": [], "frequency_a_hz": [], "frequency_b_hz": [], "rel_diff": [], "mac": []}
    for p in pairs:  # clusters of repeated roots are compared as subspaces (mac = worst principal angle)
        for ia, ib in zip(np.atleast_1d(p["a"]), np.atleast_1d(p["b"])):
            ia, ib = int(ia), int(ib)
            rows["mode_a"].append(ia + 1)
            rows["mode_b"].append(ib + 1)
            rows["frequency_a_hz"].append(fa[ia])
            rows["frequency_b_hz"].append(fb[ib])
            rows["rel_diff"].append((fb[ib] - fa[ia]) / fa[ia] if fa[ia] else fb[ib] - fa[ia])
            rows["mac"].append(float(p["mac"]))
    write_csv(os.path.splitext(out)[0] + "_pairs.csv", rows)
    lines = [f"{'A':>4} {'f_A (Hz)':>12} {'B':>4} {'f_B (Hz)':>12} {'diff':>10} {'MAC':>8}"]
    for k in range(len(rows["mode_a"])):
        lines.append(f"{rows['mode_a'][k]:>4} {rows['frequency_a_hz'][k]:>12.6g} {rows['mode_b'][k]:>4} "
                     f"{rows['frequency_b_hz'][k]:>12.6g} {rows['rel_diff'][k]:>10.2e} {rows['mac'][k]:>8.5f}")
    if len(fa) <= 30 and len(fb) <= 30:
        lines.append("MAC matrix (rows: modes of A, columns: modes of B)")
        lines.append("     " + "".join(f"{j + 1:>5}" for j in range(len(fb))))
        for i in range(len(fa)):
            lines.append(f"{i + 1:>4} " + "".join(f"{mac[i, j]:>5.2f}" for j in range(len(fb))))
    lines.append(f"MAC matrix written to {out}")
    return "\n".join(lines)


def probe_statistics(time_s: np.ndarray, columns: dict[str, np.ndarray]) -> dict:
    """Per column: peak |value| and its time, RMS, dominant frequency; translational accelerations also in g."""
    from .spectra import dominant_frequency, signal_statistics

    dt = float(time_s[1] - time_s[0]) if len(time_s) > 1 else 0.0
    stats: dict[str, dict] = {}
    varying = []
    for name, sig in columns.items():
        probe, comp = name.rsplit(".", 1)
        sig = np.asarray(sig, float)
        st = signal_statistics(sig, time_s)
        entry = {"peak": float(st["peak_abs"]), "time_of_peak_s": float(st["time_of_peak"]), "rms": float(st["rms"])}
        if comp in ("ax", "ay", "az"):
            entry["peak_g"] = entry["peak"] / 9.80665
        if dt > 0 and np.ptp(sig) > 0:
            varying.append((entry, sig))
        stats.setdefault(probe, {})[comp] = entry
    if varying:  # all spectra in one transform call, one contiguous column per signal
        block = np.asfortranarray(np.column_stack([sig for _, sig in varying]))
        for (entry, _), f in zip(varying, np.atleast_1d(dominant_frequency(block, dt, fmin=0.2))):
            entry["dominant_frequency_hz"] = float(f)
    return stats


@dataclass(frozen=True)
class TransientStatistics:
    """Per-probe statistics (:func:`probe_statistics`) and, with a ``[ride]`` table, ride metrics
    (:func:`hullvib.post.ride.ride_summary`) of a transient result."""

    probes: Mapping[str, Mapping[str, Mapping[str, float]]]   # probe -> component -> peak, rms, ...
    ride: Mapping | None = None
    peaks: Mapping | None = None        # vertical accelerations raw and low-passed (post.suspension.probe_peaks)
    wheels: Mapping | None = None       # road-wheel contact statistics
    travel: Mapping | None = None       # suspension travel against the stops
    crew: Mapping | None = None         # crew-station comfort
    shock: Mapping | None = None        # shock response spectra


def transient_statistics(result: TransientResult) -> TransientStatistics:
    """Probe statistics, ride metrics, suspension, crew-station and shock summaries of a transient result."""
    from . import suspension as susp

    ride = None
    if result.case.ride:
        from .ride import ride_summary

        ride = ride_summary(result.time, result.columns, dict(result.case.ride))
    t = result.time
    az = {p: result.columns[f"{p}.az"] for p in result.probes if f"{p}.az" in result.columns}
    peaks = susp.probe_peaks(t, az, float(result.case.output.get("lowpass_hz", 30.0))) if len(t) > 8 else None
    wheels = travel = None
    e = result.elements
    if e is not None:
        kinds = np.array(e.spring_kinds)
        contact = np.flatnonzero(kinds == "contact")
        if contact.size:
            wheels = susp.wheel_statistics(t, e.force[:, contact], [e.spring_names[i] for i in contact])
        stops = np.flatnonzero(kinds == "stops")
        if stops.size:
            lim = e.limits[stops]
            static = e.deflection[0, stops]
            travel = susp.travel_statistics(t, e.deflection[:, stops], [e.spring_names[i] for i in stops],
                                            jounce_limit=lim[:, 0] - static, rebound_limit=lim[:, 1] + static,
                                            static_deflection=static)
    crew = None
    if result.case.crew:
        floors = {c["name"]: result.columns[f"crew_{c['name']}.az"] for c in result.case.crew}
        crew = {}
        for c in result.case.crew:
            one = susp.crew_station_metrics(t, {c["name"]: floors[c["name"]]}, m=c["mass"], k=c["stiffness"],
                                            c=c["damping"], weighting=c["weighting"], skip=c["skip"])
            crew[c["name"]] = one["stations"][c["name"]] | {"seat": one["seat"], "weighting": one["weighting"]}
    shock = None
    if result.case.shock:
        sh = result.case.shock
        f_mode = result.summary.get("craig_bampton", {}).get("cutoff_hz")
        shock = susp.shock_spectra(t, {p: result.columns[f"{p}.az"] for p in sh["probes"]}, f_min=sh["f_min"],
                                   f_max=sh.get("f_max"), Q=sh["q"], fraction=sh["fraction"], f_mode_max=f_mode)
    return TransientStatistics(probes=probe_statistics(t, result.columns), ride=ride, peaks=peaks, wheels=wheels,
                               travel=travel, crew=crew, shock=shock)


def format_probe_lines(stats: TransientStatistics) -> list[str]:
    """One line per probe: peak uz, peak az and when (what ``hullvib run`` prints)."""
    lines = []
    for probe, comps in stats.probes.items():
        az = comps.get("az", {})
        uz = comps.get("uz", {})
        lines.append(f"{probe}: peak uz {1e3 * uz.get('peak', 0):.3g} mm, peak az {az.get('peak', 0):.4g} m/s^2 "
                     f"({az.get('peak_g', 0):.3g} g) at {az.get('time_of_peak_s', 0):.3f} s")
    return lines


def plot_title(result: TransientResult) -> str:
    """The case title, with the speed appended when the title does not already give it."""
    speed = result.summary.get("speed_kmh")
    title = result.case.title
    if speed and f"{speed:g} km/h" not in title:
        title += f", {speed:g} km/h"
    return title


def write_transient_outputs(folder: str, result: TransientResult, total_time_s: float | None = None,
                            stats: TransientStatistics | None = None) -> TransientStatistics:
    """history.csv, probe and ride plots, VTK fields and summary.json of a transient result;
    returns the statistics written (``stats``, or computed here while the first figures are drawn)."""
    from .plots import FigureJobs, probe_figures
    from .tables import write_matrix_csv
    from .vtk import write_pvd, write_vtu

    def write_tables_and_fields():
        header = ["time_s"] + list(result.columns)
        data = np.column_stack([result.time] + [result.columns[c] for c in result.columns])
        write_matrix_csv(os.path.join(folder, "history.csv"), header, data)
        write_geometry(os.path.join(folder, GEOMETRY_FILE), result.geometry)
        if result.fields is not None and _vtk_enabled(result):
            sub = os.path.join(folder, "transient_fields")
            os.makedirs(sub, exist_ok=True)
            entries = []
            for k, (t, U) in enumerate(zip(result.field_times, result.fields)):
                name = f"step_{k:05d}.vtu"
                write_vtu(os.path.join(sub, name), result.geometry, {"displacement": U[:, :3], "rotation": U[:, 3:]},
                          field_data={"time_s": np.array([t])})
                entries.append((float(t), f"transient_fields/{name}"))
            write_pvd(os.path.join(folder, "transient.pvd"), entries)

    plots = []
    if not _plots_enabled(result):
        stats = stats or transient_statistics(result)
        write_tables_and_fields()
    else:
        title = plot_title(result)
        probe_builders = []
        for probe in result.summary["probes"]:
            for q in ("displacement", "acceleration"):
                def probe_pair(probe=probe, q=q):
                    history, spectrum = probe_figures(title, probe, result.time, result.columns, q)
                    return [(history, f"{probe}_{q}.png"), (spectrum, f"{probe}_{q}_spectrum.png")]
                probe_builders.append(probe_pair)
        # the probe figures are drawn while this process computes the statistics the other
        # figures need, and those while it writes the tables and fields
        with FigureJobs(folder, len(probe_builders) + 8, samples=len(result.time)) as jobs:
            jobs.submit(probe_builders)
            stats = stats or transient_statistics(result)
            later = _suspension_figures(result, stats)
            if stats.ride is not None:
                def ride():
                    from .ride import ride_figures

                    figs = ride_figures(result.case.title, result.time, result.columns, dict(result.case.ride))
                    return list(zip(figs, ("ride_accelerations.png", "ride_spectra.png")))
                later.append(ride)
            jobs.submit(later)
            write_tables_and_fields()
            plots = jobs.names()
    s = _base_summary(result, total_time_s)
    s.update(result.summary)
    s["probes"] = {p: dict(v) for p, v in s["probes"].items()}
    if stats.ride is not None:
        s["ride"] = stats.ride
    s["probe_statistics"] = stats.probes
    for key in ("peaks", "wheels", "travel", "crew", "shock"):
        if getattr(stats, key) is not None:
            s[key] = getattr(stats, key)
    for probe, comps in stats.probes.items():  # also under each probe, next to its node: probes.<name>.<component>
        s["probes"][probe].update(comps)
    s["plots"] = plots
    write_json(os.path.join(folder, "summary.json"), s)
    return stats


def _suspension_figures(result: TransientResult, stats: TransientStatistics) -> list:
    """Builders of the tyre-force, airborne-timeline, travel, low-passed acceleration, SRS
    and crew-seat figures (see :class:`hullvib.post.plots.FigureJobs`)."""
    from . import suspension as susp

    t, e, out = result.time, result.elements, []

    def job(name, make):
        out.append(lambda: [(make(), name)])

    if stats.peaks:
        az = {p: result.columns[f"{p}.az"] for p in stats.peaks["probes"]}
        cutoff = float(result.case.output.get("lowpass_hz", 30.0))
        job("accelerations_lowpass.png", lambda: susp.probe_acceleration_figure(t, az, cutoff))
    if e is not None:
        kinds = np.array(e.spring_kinds)
        sides = np.where(e.y >= 0, "left", "right")
        for kind in ("contact", "stops"):
            cols = np.flatnonzero(kinds == kind)
            if not cols.size:
                continue
            labels = [e.spring_names[i] for i in cols]
            side = list(sides[cols])
            if kind == "contact":
                force = e.force[:, cols]
                job("tyre_forces.png", lambda force=force, labels=labels, side=side:
                    susp.tyre_force_figure(t, force, labels, sides=side))
                job("airborne.png", lambda force=force, labels=labels: susp.airborne_timeline_figure(t, force, labels))
            else:
                lim, static, d = e.limits[cols], e.deflection[0, cols], e.deflection[:, cols]
                job("travel.png", lambda lim=lim, static=static, d=d, labels=labels, side=side:
                    susp.travel_figure(t, d, labels, jounce_limit=lim[:, 0] - static,
                                       rebound_limit=lim[:, 1] + static, sides=side, static_deflection=static))
    if stats.shock:
        job("shock_spectra.png", lambda: susp.srs_figure(stats.shock))
    if stats.crew:
        def crew():
            seats = {}
            for c in result.case.crew:
                seats.update(susp.seat_accelerations(t, {c["name"]: result.columns[f"crew_{c['name']}.az"]},
                                                     m=c["mass"], k=c["stiffness"], c=c["damping"]))
            return susp.crew_seat_figure(t, seats, {"stations": {n: dict(v) for n, v in stats.crew.items()}})
        job("crew_seats.png", crew)
    return out
