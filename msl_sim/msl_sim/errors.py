"""Errors of msl_sim; all derive from :mod:`msl_runtime.errors`."""

from __future__ import annotations

from msl_runtime.errors import EXIT_INVALID_INPUT, ConfigError, MslError, ParameterError

__all__ = ["EXIT_INVALID_INPUT", "ConfigError", "MslError", "ParameterError", "ScenarioError"]


class ScenarioError(ConfigError):
    """A scenario file is invalid (unknown key, wrong type, bad value, ...)."""
