"""The toolkit's exceptions: one root, itself a ``ValueError``."""

from __future__ import annotations


class ToolkitError(ValueError):
    """Root of every error the toolkit raises on purpose.

    Attributes:
        file: The file the error is about, or ``None``.
        field: The dotted field path inside that file (``joints[2].limits.lower``), or ``None``.
        value: The offending value, when there is one.
    """

    def __init__(
        self, message: str, *, file: str | None = None, field: str | None = None, value: object = None
    ) -> None:
        self.message = message
        self.file = file
        self.field = field
        self.value = value
        super().__init__(str(self))

    def __str__(self) -> str:
        parts = [p for p in (self.file, self.field) if p]
        return ": ".join([*parts, self.message])


class RobotFileError(ToolkitError):
    """A robot description file is missing, malformed or inconsistent."""


class ProblemFileError(ToolkitError):
    """A problem file is missing, malformed or names something unknown."""


class InputError(ToolkitError):
    """An argument given to a function is of the wrong shape, type or value."""


class SolverError(ToolkitError):
    """A solver backend is missing or failed in a way the caller must know about."""
