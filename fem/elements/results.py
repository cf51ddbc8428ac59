"""Former name of :mod:`hullvib.elements.stress_recovery` (kept for importers not yet moved)."""

from .stress_recovery import element_results

__all__ = ["element_results"]
