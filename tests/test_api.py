"""hullvib.api: run a case from a path or a dict, typed frozen results, writers and figures."""

import dataclasses
import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from hullvib import api

CHAIN = Path(__file__).parent.parent / "cases" / "examples" / "spring_mass.toml"


def _chain_frequencies_hz(k=1e5, m=10.0):
    """Ground -k- m -k- m -k- m/2 along x: det(K - w^2 M) = 0 reduces to
    mu^3 - 6 mu^2 + 9 mu - 2 = (mu - 2)(mu^2 - 4 mu + 1) = 0 with mu = w^2 m / k
    (hand expansion of the 3x3 determinant), so mu = 2 - sqrt 3, 2, 2 + sqrt 3."""
    mu = np.array([2 - np.sqrt(3), 2.0, 2 + np.sqrt(3)])
    return np.sqrt(mu * k / m) / (2 * np.pi)


def test_run_case_from_path_and_from_dict(tmp_path):
    from_path = api.run_case(CHAIN)
    with open(CHAIN, "rb") as fh:
        tables = tomllib.load(fh)
    from_dict = api.run_case(tables, base_dir=CHAIN.parent)
    ref = _chain_frequencies_hz()[:2]
    for result in (from_path, from_dict):
        assert isinstance(result, api.ModalResult)
        # ARPACK converges the two modes to machine precision on a 3-DOF problem
        np.testing.assert_allclose(result.frequencies_hz, ref, rtol=1e-10)
        assert result.shapes.shape == (2, result.geometry.n_nodes, 6)
        assert result.case.analysis == "modal"
    with pytest.raises(dataclasses.FrozenInstanceError):
        from_dict.method = "subspace"
    with pytest.raises(TypeError):
        from_dict.summary["method"] = "subspace"


def test_write_results_writes_the_cli_files(tmp_path):
    from hullvib.cli import main

    result = api.run_case(CHAIN)
    folder = api.write_results(result, tmp_path / "api")
    assert main(["run", str(CHAIN), "--out", str(tmp_path / "cli"), "--quiet"]) == 0
    api_files = sorted(p.relative_to(folder).as_posix() for p in Path(folder).rglob("*"))
    cli_files = sorted(p.relative_to(tmp_path / "cli").as_posix() for p in (tmp_path / "cli").rglob("*"))
    assert api_files == cli_files
    summary = json.loads((Path(folder) / "summary.json").read_text())
    np.testing.assert_allclose(summary["frequencies_hz"], _chain_frequencies_hz()[:2], rtol=1e-10)


def test_probe_figures_are_figures_without_pyplot():
    from matplotlib.figure import Figure

    from hullvib.post.plots import probe_figures

    t = np.linspace(0.0, 2.0, 401)
    cols = {f"p.{c}": np.sin(2 * np.pi * 5.0 * t) for c in ("ux", "uy", "uz", "ax", "ay", "az")}
    history, spectrum = probe_figures("test", "p", t, cols, "acceleration")
    assert isinstance(history, Figure) and isinstance(spectrum, Figure)
    # the 5 Hz sine of unit amplitude sits exactly on a bin (2 s record): the spectrum peaks at 5 Hz
    f, amp = spectrum.axes[0].lines[0].get_data()
    assert f[np.argmax(amp)] == pytest.approx(5.0, abs=0.5)
