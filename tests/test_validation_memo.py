"""The memo of validated cases: a hit gives what the schema gives, without importing the schema;
errors always come from the schema. Reference: ``hullvib.schema.validate_case`` of the same tables."""

from __future__ import annotations

import importlib
import importlib.util
import subprocess
import sys
import textwrap

import pytest

from conftest import REPO
from hullvib import case as case_module
from hullvib.errors import InputError
from hullvib.schema import validate_case

CASE = REPO / "cases" / "tracked_hull" / "modal.toml"


@pytest.fixture
def memo(tmp_path):
    case_module.use_validation_memo(str(tmp_path))
    yield tmp_path / "validated-cases"
    case_module.use_validation_memo(None)


def test_memo_hit_equals_the_schemas_validation(memo):
    first = case_module.load_case(CASE)
    assert len(list(memo.glob("*.pickle"))) == 1
    second = case_module.load_case(CASE)
    data, _ = case_module.merged_tables(CASE)
    reference = validate_case(data)
    assert first.data == reference and second.data == reference
    # the types too (tuples stay tuples), not only the values
    assert repr(second.data) == repr(reference)
    assert len(list(memo.glob("*.pickle"))) == 1


def test_changed_tables_are_validated_again(memo):
    case_module.load_case(CASE)
    data, _ = case_module.merged_tables(CASE)
    data.pop("include", None)
    data["analysis"]["modes"] = 12
    got = case_module.load_case(data, base_dir=str(CASE.parent)).data
    assert got["analysis"]["modes"] == 12
    assert got == validate_case(data)
    assert len(list(memo.glob("*.pickle"))) == 2


def test_errors_come_from_the_schema_and_are_not_kept(memo, tmp_path):
    bad = tmp_path / "bad.toml"
    text = CASE.read_text().replace('include = "model.toml"', f'include = "{(CASE.parent / "model.toml").as_posix()}"')
    bad.write_text(text.replace("modes = 25", "modez = 25"))
    messages = []
    for _ in range(2):
        with pytest.raises(InputError) as err:
            case_module.load_case(bad)
        messages.append(str(err.value))
    assert messages[0] == messages[1] and "modez" in messages[0]
    assert not list(memo.glob("*.pickle"))


def test_damaged_memo_file_is_validated_again(memo):
    first = case_module.load_case(CASE).data
    (path,) = memo.glob("*.pickle")
    path.write_bytes(b"not a pickle")
    assert case_module.load_case(CASE).data == first
    assert path.read_bytes() != b"not a pickle"


def test_a_hit_in_a_new_process_does_not_import_the_schema(tmp_path):
    script = textwrap.dedent("""
        import sys
        from hullvib import case
        case.use_validation_memo(sys.argv[1])
        data = case.load_case(sys.argv[2]).data
        print("hullvib.schema" in sys.modules, "pydantic" in sys.modules, data["analysis"]["type"])
    """)
    runs = [subprocess.run([sys.executable, "-c", script, str(tmp_path), str(CASE)], capture_output=True, text=True,
                           timeout=120) for _ in range(2)]
    for r in runs:
        assert r.returncode == 0, r.stderr
    assert runs[0].stdout.split() == ["True", "True", "modal"]
    assert runs[1].stdout.split() == ["False", "False", "modal"]


def test_a_backend_uninstalled_after_a_hit_is_still_an_error(memo, tmp_path, monkeypatch):
    """The schema rejects a backend that is not installed; the memo must not hide its removal."""
    data, _ = case_module.merged_tables(CASE)
    data.pop("include", None)
    data["analysis"]["solver"] = "cholmod"
    if importlib.util.find_spec("sksparse") is not None:
        pytest.skip("scikit-sparse is installed here")
    with pytest.raises(InputError, match="not installed"):
        case_module.load_case(data, base_dir=str(CASE.parent))
    fake = tmp_path / "site"
    (fake / "sksparse").mkdir(parents=True)
    (fake / "sksparse" / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(fake))
    importlib.invalidate_caches()
    assert case_module.load_case(data, base_dir=str(CASE.parent)).data["analysis"]["solver"] == "cholmod"
    assert len(list(memo.glob("*.pickle"))) == 1
    monkeypatch.undo()
    importlib.invalidate_caches()
    with pytest.raises(InputError, match="not installed"):
        case_module.load_case(data, base_dir=str(CASE.parent))
