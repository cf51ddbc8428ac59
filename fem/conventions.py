"""Names the case file and the results share: the six DOFs of a node, the analysis types and the
factorisation backends.

Kept apart from the case schema (:mod:`hullvib.schema`, which builds its pydantic models at import)
so that modules needing only these names do not import it.
"""

#: node DOFs in their order (vehicle axes x forward, y left, z up)
DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")
ANALYSIS_TYPES = ("static", "modal", "transient")
#: factorisation backends of hullvib.linalg ("auto" picks the first installed of AUTO_ORDER)
SOLVER_NAMES = ("auto", "cholespy", "superlu", "cholmod", "pardiso")
#: Python module each optional backend needs (hullvib.linalg imports the same ones); the schema
#: rejects a backend that is not installed
SOLVER_MODULES = {"cholespy": "cholespy", "cholmod": "sksparse", "pardiso": "pypardiso"}
