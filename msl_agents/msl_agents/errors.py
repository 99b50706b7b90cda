"""Errors of msl_agents. All derive from :mod:`msl_runtime.errors`."""

from __future__ import annotations

from msl_runtime.errors import EXIT_INVALID_INPUT, ConfigError, MslError

__all__ = [
    "EXIT_INVALID_INPUT",
    "AlgorithmConfigError",
    "ObjectiveError",
    "OptimError",
    "ProblemError",
]


class OptimError(MslError):
    """Misuse of an optimizer at run time (``tell`` without ``ask``, ...)."""


class ObjectiveError(OptimError):
    """An objective returned values of the wrong shape or type."""


class ProblemError(ConfigError):
    """A problem definition is invalid (bounds of the wrong shape, lower >= upper, ...)."""


class AlgorithmConfigError(ConfigError):
    """An algorithm or benchmark parameter is invalid; ``field`` names the parameter."""
