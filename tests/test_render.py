"""post.render: model pictures coloured by element set, mode-shape pictures with views (off-screen)."""

import os

import numpy as np
import pytest

from hullvib.errors import InputError

pytest.importorskip("pyvista")

from hullvib.api import render_mesh  # noqa: E402  (takes case files too)
from hullvib.post.render import VIEWS, panel_views  # noqa: E402

HERE = os.path.dirname(__file__)
FRAME = os.path.join(HERE, "..", "cases", "examples", "frame_static.toml")
PLATE = os.path.join(HERE, "..", "cases", "examples", "plate_modal.toml")


def _distinct_colours(path: str) -> int:
    import matplotlib.image as mpimg

    img = mpimg.imread(path)[..., :3]
    return len(np.unique((img.reshape(-1, 3) * 255).astype(np.uint8), axis=0))


def test_render_mesh_writes_coloured_png(tmp_path):
    out = str(tmp_path / "frame.png")
    assert render_mesh(FRAME, out, view=["iso", "side"], panel_size=(320, 240)) == out
    assert os.path.getsize(out) > 5_000
    with open(out, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    # a white background, black text and one grey would give a handful; sets and shading give many
    assert _distinct_colours(out) > 50


def test_render_mesh_shells_and_opacity(tmp_path):
    out = str(tmp_path / "plate.png")
    render_mesh(PLATE, out, view="top", shell_opacity=0.5, panel_size=(240, 240))
    assert os.path.getsize(out) > 3_000
    assert _distinct_colours(out) > 20


def test_render_mesh_bad_input(tmp_path):
    with pytest.raises(InputError):
        render_mesh(str(tmp_path / "missing.toml"), str(tmp_path / "x.png"))
    with pytest.raises(InputError, match="one entry per view"):
        render_mesh(FRAME, str(tmp_path / "x.png"), view=["iso", "side"], shell_opacity=[1.0])


def test_views():
    assert panel_views("side", 3) == ["side"] * 3
    assert panel_views(["front", "side"], 3) == ["front", "side", "front"]
    assert set(VIEWS) == {"iso", "side", "front", "top"}
    with pytest.raises(InputError, match="unknown view"):
        panel_views("left", 1)


def test_render_modes_per_panel_views(tmp_path):
    from hullvib.cli import main
    from hullvib.post.render import render_modes

    res = str(tmp_path / "plate")
    assert main(["run", PLATE, "--out", res, "--quiet"]) == 0
    out = str(tmp_path / "modes.png")
    render_modes(res, [1, 2], out, view=["top", "side"], window_size=(600, 400))
    assert os.path.getsize(out) > 5_000
    assert _distinct_colours(out) > 50
    with pytest.raises(InputError, match="unknown view"):
        render_modes(res, [1], out, view="below")
    # the result folder keeps the model geometry, so render_mesh draws it by element set
    render_mesh(res, str(tmp_path / "mesh.png"), panel_size=(240, 240))
    assert os.path.getsize(str(tmp_path / "mesh.png")) > 3_000
