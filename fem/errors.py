"""Error types shared by the solver.

:class:`InputError` is the one exception for bad user input; the CLI prints it as
``file: key: message`` on one line and exits with code 2.
"""

from __future__ import annotations


class InputError(Exception):
    """Bad user input (case file, mesh, command-line argument)."""

    def __init__(self, message: str, file: str | None = None, key: str | None = None):
        super().__init__(message)
        self.message = message
        self.file = file
        self.key = key

    def __str__(self) -> str:
        parts = [p for p in (self.file, self.key) if p]
        parts.append(self.message)
        return ": ".join(parts)


class ModelError(InputError):
    """A model that cannot be solved as given: mechanism, singular matrix, missing support."""


class SchemaError(Exception):
    """A case that breaks the schema (:mod:`hullvib.schema`): ``key`` as written in the file,
    ``message`` one line."""

    def __init__(self, key: str, message: str):
        super().__init__(f"{key}: {message}")
        self.key = key
        self.message = message
