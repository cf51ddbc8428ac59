"""Hull generator: frame subsets by plate and the stiffeners' eccentricity."""

import numpy as np

from hullvib.vehicles.tracked_hull import HALF_WIDTH, HEIGHT, build_tracked_hull, stiffener_offsets


def test_frame_subsets_partition_the_frames_and_offsets_point_inward():
    mesh, _ = build_tracked_hull()
    frames = mesh.cell_sets["frames"]["line"]
    names = ("frames_belly", "frames_roof", "frames_side_left", "frames_side_right")
    parts = [mesh.cell_sets[n]["line"] for n in names]
    assert sorted(np.concatenate(parts).tolist()) == sorted(frames.tolist())       # a partition
    off = stiffener_offsets({"belly": 0.012, "roof": 0.012, "side_left": 0.02, "side_right": 0.02},
                            {"belly_stiffeners": 0.10, "roof_stiffeners": 0.08, "frames": 0.10})
    # half the plate plus half the bar, towards the inside of the hull (the centre of its box)
    centre = np.array([0.0, 0.0, HEIGHT / 2])
    for n, idx in zip(names, parts):
        p = mesh.points[mesh.cells["line"][idx]].mean(axis=1)
        w = np.asarray(off[n])
        assert np.all((centre - p) @ w > 0), n
    assert np.allclose(off["frames_belly"], [0, 0, 0.056]) and np.allclose(off["frames_side_left"], [0, -0.06, 0])
    assert np.allclose(off["roof_stiffeners"], [0, 0, -0.046])
    ys = mesh.points[mesh.cells["line"][mesh.cell_sets["frames_side_left"]["line"]]][:, :, 1]
    assert np.allclose(ys, HALF_WIDTH)


def _beams_by_set(case):
    return {b["set"]: b for b in case.data["beams"]}


def test_eccentric_hull_case_places_the_stiffeners_by_the_offset_rule():
    # cases/tracked_hull/hull_eccentric.toml against hull.toml: the same model but for the stiffeners,
    # whose offsets are those of stiffener_offsets for the case's own plate thicknesses and bar heights
    import os

    from hullvib.case import load_case

    root = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "cases", "tracked_hull")
    mid = load_case(os.path.join(root, "hull.toml"), require_analysis=False)
    ecc = load_case(os.path.join(root, "hull_eccentric.toml"), require_analysis=False)
    beams_mid, beams_ecc = _beams_by_set(mid), _beams_by_set(ecc)
    longitudinals = ("belly_stiffeners", "roof_stiffeners")
    frame_parts = ("frames_belly", "frames_roof", "frames_side_left", "frames_side_right")
    assert set(beams_mid) - set(beams_ecc) == {"frames"}
    assert set(beams_ecc) - set(beams_mid) == set(frame_parts)
    for name in set(beams_mid) & set(beams_ecc):       # same sections; offsets on the stiffeners only
        assert beams_ecc[name]["section"] == beams_mid[name]["section"], name
        assert not np.any(beams_mid[name].get("offset") or [0.0]), name
        if name not in longitudinals:
            assert not np.any(beams_ecc[name].get("offset") or [0.0]), name
    for name in frame_parts:
        assert beams_ecc[name]["section"] == beams_mid["frames"]["section"], name
    assert mid.data["shells"] == ecc.data["shells"] and mid.data["masses"] == ecc.data["masses"]
    thickness = {s["set"]: s["thickness"] for s in ecc.data["shells"]}
    heights = {name: beams_mid[name]["section"]["h"] for name in longitudinals + ("frames",)}
    rule = stiffener_offsets(thickness, heights)
    for name in longitudinals + frame_parts:
        np.testing.assert_allclose(beams_ecc[name]["offset"], rule[name], rtol=0, atol=1e-12, err_msg=name)
