"""One import name: a ``fem.py`` or ``post.py`` in the working folder does not shadow the package.

The folders ``fem/`` and ``post/`` install as ``hullvib`` and ``hullvib.post``; nothing imports
a top-level ``fem`` or ``post``. ``python -m`` puts the working folder first on ``sys.path``, so
modules of those names there would be imported instead if anything asked for them.
"""

from __future__ import annotations

import subprocess
import sys

from conftest import EXAMPLES


def test_local_fem_and_post_modules_do_not_shadow_hullvib(tmp_path):
    for name in ("fem", "post"):
        (tmp_path / f"{name}.py").write_text(f'raise ImportError("the local {name}.py was imported")\n')
    run = dict(cwd=tmp_path, capture_output=True, text=True, timeout=120)
    version = subprocess.run([sys.executable, "-m", "hullvib.cli", "--version"], **run)
    assert version.returncode == 0, version.stderr
    assert version.stdout.startswith("hullvib ")
    info = subprocess.run([sys.executable, "-m", "hullvib.cli", "info", str(EXAMPLES / "spring_mass.toml")], **run)
    assert info.returncode == 0, info.stderr
    assert "local" not in info.stderr
    # spring_mass.toml: three lumped masses 10 + 10 + 5 kg (the case file)
    assert "total mass     25 kg" in info.stdout
