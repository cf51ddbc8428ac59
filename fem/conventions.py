"""Names the case file and the results share: the six DOFs of a node and the analysis types.

Kept apart from the case schema (:mod:`hullvib.schema`, which builds its pydantic models at import)
so that modules needing only these names do not import it.
"""

#: node DOFs in their order (vehicle axes x forward, y left, z up)
DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")
ANALYSIS_TYPES = ("static", "modal", "transient")
