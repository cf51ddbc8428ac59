"""hullvib finite-element solver: mesh -> model -> assembly -> analyses -> results.

The solver package never imports :mod:`hullvib.post`; only :mod:`hullvib.cli` joins them.
"""

__version__ = "0.1.0"
