"""Public Python API: run a case and get result objects, without writing files."""

from __future__ import annotations

from pathlib import Path


def run_case(case):
    """Run a case file and return its result object (static, modal or transient)."""
    from .case import load_case
    from .run import prepare, run_modal, run_static

    c = load_case(str(case))
    kind = c.data["analysis"]["type"]
    if kind == "transient":
        from .transient import prepare_transient, run_transient

        return run_transient(prepare_transient(c))
    prep = prepare(c)
    return run_modal(prep) if kind == "modal" else run_static(prep)
