"""CSV and JSON result files, written atomically."""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np

from hullvib.io_utils import atomic_write_text


def _clean(obj):
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def write_json(path: str, data: dict) -> None:
    atomic_write_text(path, json.dumps(_clean(data), indent=2) + "\n")


def write_csv(path: str, columns: dict[str, np.ndarray | list]) -> None:
    """Columns of equal length -> CSV with a header row; floats with 10 significant digits."""
    names = list(columns)
    cols = [list(columns[n]) for n in names]
    n = len(cols[0]) if cols else 0
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    for i in range(n):
        w.writerow([_fmt(c[i]) for c in cols])
    atomic_write_text(path, buf.getvalue())


def write_matrix_csv(path: str, header: list[str], rows: np.ndarray) -> None:
    """A 2-D float array with a header row (fast path for long histories)."""
    buf = io.StringIO()
    buf.write(",".join(header) + "\n")
    np.savetxt(buf, np.asarray(rows, float), delimiter=",", fmt="%.10g")
    atomic_write_text(path, buf.getvalue())


def _fmt(v):
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.10g}"
    return v
