"""Errors of the msl stack. Every package's ``errors.py`` derives from these.

Robot-side code (nodes, planner, filters, agents) and the simulator share this
one hierarchy, so a caller can catch :class:`MslError` for anything the stack
raises and :class:`ConfigError` for anything a user can fix in a file or a
parameter.
"""

from __future__ import annotations

#: Exit code of every command and node for invalid input files or parameters.
EXIT_INVALID_INPUT = 2


class MslError(Exception):
    """Base class of all errors raised by the msl packages."""


class ConfigError(MslError):
    """An input file or parameter set is invalid.

    ``field`` names the offending field as a dotted path (``sources[1].x``),
    so the message a user sees points at what to fix.
    """

    def __init__(self, field: str, message: str, origin: str | None = None) -> None:
        self.field = field
        self.message = message
        self.origin = origin
        where = f"{origin}: " if origin else ""
        super().__init__(f"{where}{field}: {message}")

    def __reduce__(self) -> tuple:
        # picklable with its three arguments, so an error raised in a worker process
        # (msl-benchmark, msl-train) reaches the parent as itself, not as a broken pool
        return (type(self), (self.field, self.message, self.origin))


class ParameterError(ConfigError):
    """A node's parameters (or parameter file) are invalid."""


class MapError(ConfigError, ValueError):
    """An occupancy grid is unusable (empty, no free cell, bad resolution or origin).

    Also a ``ValueError``: node shells that drop a malformed ``/map`` catch that.
    """
