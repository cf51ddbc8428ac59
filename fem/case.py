"""Case files: TOML (or a dict) -> a validated :class:`Case`.

The keys, types, allowed values, units and defaults are declared once, in
:mod:`hullvib.schema`; the whole case is checked there before anything is computed:
unknown keys are rejected with a "did you mean" suggestion, types and ranges are checked,
and every defaulted key is filled in, so ``case.data["analysis"]["modes"]`` needs no default
downstream. ``include = "other.toml"`` (or a list) merges shared model files first; the
including file's tables override included ones key by key, and arrays of tables
(``[[beams]]`` ...) are concatenated. Errors name the file that set the key, and relative
paths are taken from the folder of that file. The keys are documented in
``docs/case-files.md`` (tables generated from the schema).
"""

from __future__ import annotations

import copy
import os
import tomllib
from dataclasses import dataclass, field
from typing import Any

from .conventions import ANALYSIS_TYPES, DOF_NAMES, SOLVER_MODULES
from .errors import InputError

__all__ = ["Case", "load_case", "merged_tables", "case_from_tables", "DOF_NAMES", "ANALYSIS_TYPES", "SCHEMA"]


def _schema_view() -> dict[str, Any]:
    """Read-only view of the top-level tables: key -> (spec, required).

    ``spec`` is ``"named"`` (then the second item is the per-name keys), a dict of keys
    (a table), a one-item list of such a dict (an array of tables), or None (a value).
    Derived from :class:`hullvib.schema.CaseFile`; nothing is declared here.
    """
    from typing import get_args, get_origin

    from pydantic import BaseModel

    from .schema import CaseFile

    def keys(model):
        return {k: (None, f.is_required()) for k, f in model.model_fields.items()}

    view: dict[str, Any] = {}
    for name, info in CaseFile.model_fields.items():
        ann = info.annotation
        args = [a for a in get_args(ann) if a is not type(None)]
        origin = get_origin(ann)
        if origin is dict:
            view[name] = ("named", keys(args[1]))
        elif origin is list and isinstance(args[0], type) and issubclass(args[0], BaseModel):
            view[name] = ([keys(args[0])], False)
        else:
            model = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else next(
                (a for a in args if isinstance(a, type) and issubclass(a, BaseModel)), None)
            view[name] = (keys(model), info.is_required()) if model else (None, False)
    return view


def __getattr__(name):
    if name == "SCHEMA":   # built on first use: the schema's models are built when it is imported
        globals()["SCHEMA"] = view = _schema_view()
        return view
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: folder of the memo of validated cases (:func:`use_validation_memo`), or None
_memo: dict[str, str | None] = {"folder": None}

#: memo files kept (the newest)
MEMO_FILES_KEPT = 64


def use_validation_memo(folder: str | None) -> None:
    """Keep the validated form of each case in ``folder`` (the command's own process; ``folder`` is the
    kernel cache folder named by a fingerprint of the sources, so a change of the schema's code
    starts a new memo): a case whose merged tables were validated before is not validated again.

    Validation is a function of the merged tables and of which optional factorisation backends are
    installed (no validator reads a file), so the memo key is a hash of the tables (pickled) and of
    the installed pydantic, pydantic-core and backends (:func:`hullvib.kernel_cache.package_identity`).
    Only successful validations are kept: a case with an error always goes through the schema, which
    words the error. A hit skips importing the schema, whose pydantic models take 0.1-0.15 s to build."""
    _memo["folder"] = os.path.join(folder, "validated-cases") if folder else None


def _validated(data: dict) -> dict:
    """:func:`hullvib.schema.validate_case` of ``data``, from the memo when it holds it."""
    folder = _memo["folder"]
    path = None
    if folder:
        import hashlib
        import pickle

        from .kernel_cache import package_identity

        # the schema rejects a backend that is not installed: which ones are is part of the key
        identity = package_identity("pydantic", "pydantic_core", *SOLVER_MODULES.values())
        key = hashlib.sha256(pickle.dumps((data, identity), protocol=5)).hexdigest()
        path = os.path.join(folder, key[:40] + ".pickle")
        try:
            with open(path, "rb") as fh:
                return pickle.load(fh)
        except Exception:  # not there, or damaged: validated (again) and written
            pass
    from .schema import validate_case

    result = validate_case(data)
    if path:
        _remember(path, result)
    return result


def _remember(path: str, result: dict) -> None:
    import pickle

    from .kernel_cache import keep_newest

    try:
        os.makedirs(os.path.dirname(path), exist_ok=True)
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "wb") as fh:
            pickle.dump(result, fh, protocol=5)
        os.replace(tmp, path)
        folder = os.path.dirname(path)
        keep_newest([os.path.join(folder, f) for f in os.listdir(folder) if f.endswith(".pickle")],
                    MEMO_FILES_KEPT, os.remove, keep=path)
    except OSError:  # a read-only cache: no memo
        pass


def _table_list(v) -> bool:
    return isinstance(v, list) and all(isinstance(x, dict) for x in v)


@dataclass
class Case:
    """A validated case: the raw (merged) tables plus where they came from."""

    path: str
    data: dict[str, Any]
    sources: dict[str, str] = field(default_factory=dict)  # top-level key -> file that set it

    @property
    def folder(self) -> str:
        return os.path.dirname(os.path.abspath(self.path))

    @property
    def name(self) -> str:
        return os.path.splitext(os.path.basename(self.path))[0]

    @property
    def title(self) -> str:
        return self.data.get("title", self.name)

    def file_of(self, key: str) -> str:
        head = key.split(".")[0]
        return self.sources.get(head) or self.sources.get(head.split("[")[0]) or self.path

    def error(self, key: str, message: str) -> InputError:
        return InputError(message, file=self.file_of(key), key=key)

    def resolve(self, key: str, rel: str) -> str:
        """Absolute path of a file named under ``key`` (relative to the file that set it)."""
        if os.path.isabs(rel):
            return rel
        return os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(self.file_of(key))), rel))

    def get(self, key: str, default=None):
        return self.data.get(key, default)


def load_case(source, require_analysis: bool = True, *, base_dir: str | None = None,
              name: str = "case") -> Case:
    """Read, merge includes of, and validate a case; defaults filled in from the schema.

    ``source`` is a path to a TOML case file or a dict of the same structure (then relative
    paths, ``include`` too, are taken from ``base_dir``, default the current folder, and
    ``name`` stands for the file name in :attr:`Case.name` and in error messages).
    ``require_analysis=False`` accepts a model file without ``[analysis]`` (``hullvib info``).
    Raises :class:`InputError` (``file: key: message``) on the first violation.
    """
    if isinstance(source, dict):
        path = os.path.join(os.path.abspath(base_dir or os.getcwd()), name)
        data, sources = _merge_raw(copy.deepcopy(source), path, [])
    else:
        path = os.path.abspath(os.fspath(source))
        data, sources = _load_merged(path, [])
    _merge_nastran_deck(data, sources, path)
    case = Case(path=path, data=data, sources=sources)
    if not require_analysis and "analysis" not in data:
        data["analysis"] = {"type": "static"}
        sources["analysis"] = case.path
    from .errors import SchemaError

    try:
        case.data = _validated(data)
    except SchemaError as exc:
        raise case.error(exc.key, exc.message) from None
    return case


def merged_tables(path) -> tuple[dict, dict[str, str]]:
    """The tables of a case file with its includes merged, not validated, and the file that set each
    top-level key (``Case.sources``): what :func:`case_from_tables` takes after edits (parameter studies)."""
    return _load_merged(os.path.abspath(os.fspath(path)), [])


def case_from_tables(path, data: dict, sources: dict[str, str]) -> Case:
    """A validated :class:`Case` from merged tables (see :func:`merged_tables`); relative paths and error
    messages refer to the files in ``sources``, the others to ``path``."""
    from .schema import SchemaError, validate_case

    case = Case(path=os.path.abspath(os.fspath(path)), data=copy.deepcopy(data), sources=dict(sources))
    try:
        case.data = validate_case(case.data)
    except SchemaError as exc:
        raise case.error(exc.key, exc.message) from None
    return case


def _merge_nastran_deck(data: dict, sources: dict, path: str) -> None:
    """``[mesh] file`` a Nastran deck: its properties go under the case's (:func:`hullvib.nastran.merge_deck_tables`)."""
    mesh = data.get("mesh")
    rel = mesh.get("file") if isinstance(mesh, dict) else None
    if not isinstance(rel, str) or os.path.splitext(rel)[1].lower() not in (".bdf", ".nas"):
        return
    from .nastran import merge_deck_tables

    setter = sources.get("mesh") or path
    deck = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(setter)), rel))
    if not os.path.isfile(deck):
        raise InputError(f"Nastran deck '{rel}' not found (looked for {deck}; paths are relative to the folder of "
                         f"{os.path.basename(setter)})", file=setter, key="mesh.file")
    merge_deck_tables(data, sources, deck)


def _read_toml(path: str) -> dict:
    if not os.path.isfile(path):
        raise InputError("case file not found", file=path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML ({exc})", file=path) from None
    except OSError as exc:
        raise InputError(f"cannot read ({exc.strerror})", file=path) from None


def _load_merged(path: str, chain: list[str]):
    if path in chain:
        raise InputError("include cycle: " + " -> ".join(os.path.basename(p) for p in chain + [path]),
                         file=chain[-1], key="include")
    return _merge_raw(_read_toml(path), path, chain)


def _merge_raw(raw: dict, path: str, chain: list[str]):
    """Merge the includes of ``raw`` (read from, or standing for, ``path``) and then ``raw``."""
    inc = raw.pop("include", None)
    merged: dict[str, Any] = {}
    sources: dict[str, str] = {}
    if inc is not None:
        if not (isinstance(inc, str) or (isinstance(inc, list) and all(isinstance(x, str) for x in inc))):
            raise InputError("must be a string or a list of strings", file=path, key="include")
        for rel in [inc] if isinstance(inc, str) else inc:
            sub = os.path.normpath(os.path.join(os.path.dirname(path), rel))
            if not os.path.isfile(sub):
                raise InputError(f"included file not found: {rel}", file=path, key="include")
            sub_data, sub_src = _load_merged(sub, chain + [path])
            _merge_into(merged, sources, sub_data, sub_src)
    _merge_into(merged, sources, raw, {k: path for k in raw})
    return merged, sources


def _merge_into(dst: dict, dst_src: dict, src: dict, src_src: dict) -> None:
    """Merge ``src`` into ``dst``: tables key by key, arrays of tables concatenated.

    ``dst_src`` maps a top-level key (``"mesh"``) or an array item (``"beams[2]"``) to the
    file that set it, so errors and relative paths refer to the right file.
    """
    for key, value in src.items():
        if isinstance(value, list) and _table_list(value) and isinstance(dst.get(key), list):
            base = len(dst[key])
            dst[key] = dst[key] + value
            for i in range(len(value)):
                dst_src[f"{key}[{base + i}]"] = src_src.get(f"{key}[{i}]", src_src.get(key))
            continue
        if isinstance(value, dict) and isinstance(dst.get(key), dict):
            merged = dict(dst[key])
            merged.update(value)
            dst[key] = merged
        else:
            dst[key] = value
            if isinstance(value, list):
                for i in range(len(value)):
                    dst_src[f"{key}[{i}]"] = src_src.get(f"{key}[{i}]", src_src.get(key))
        dst_src[key] = src_src.get(key)
