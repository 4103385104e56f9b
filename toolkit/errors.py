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


class DeviceError(ToolkitError):
    """A haptic device is missing, failed, or was used in a way it does not allow."""


class HapticFault(ToolkitError):
    """A haptic run ended on a fault; the device was commanded zero torque before this was raised.

    Attributes:
        reason: What tripped: ``"callback"`` (the callback raised), ``"device"`` (the device
            raised), ``"reading"`` (an implausible encoder reading), ``"watchdog"`` (a tick
            missed its deadline), ``"command"`` (no efforts could be computed) or ``"loop"``
            (the loop itself failed).
        run: The ticks recorded before the fault (a ``toolkit.haptics.LoopResult``), or None.
    """

    def __init__(self, message: str, *, reason: str, run: object = None, field: str | None = None) -> None:
        self.reason = reason
        self.run = run
        super().__init__(message, field=field)
