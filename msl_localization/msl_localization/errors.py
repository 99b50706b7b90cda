"""Errors of msl_localization; all derive from :mod:`msl_runtime.errors`."""

from __future__ import annotations

from msl_runtime.errors import EXIT_INVALID_INPUT, ConfigError, MslError, ParameterError

__all__ = [
    "EXIT_INVALID_INPUT",
    "ConfigError",
    "FilterConfigError",
    "LocalizationError",
    "MeasurementError",
    "ParameterError",
]


class LocalizationError(MslError):
    """Base class of the errors raised by the localization core."""


class FilterConfigError(ConfigError, LocalizationError):
    """A particle-filter configuration is invalid (``field`` names the setting)."""


class MeasurementError(LocalizationError, ValueError):
    """A beacon reading is malformed (wrong sizes, all values missing, bad model).

    The node drops such a reading with a throttled warning; offline code lets
    it propagate.
    """
