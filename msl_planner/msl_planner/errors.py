"""Errors of msl_planner; all derive from :mod:`msl_runtime.errors`."""

from __future__ import annotations

from msl_runtime.errors import EXIT_INVALID_INPUT, ConfigError, MslError, ParameterError

__all__ = [
    "EXIT_INVALID_INPUT",
    "ConfigError",
    "MdpConfigError",
    "ParameterError",
    "PlannerError",
    "UnreachableGoalError",
]


class PlannerError(MslError):
    """Base class of the errors raised by the planning core at run time."""


class MdpConfigError(ConfigError, PlannerError):
    """A grid MDP or learner setting is invalid (``field`` names the setting).

    Examples: a goal inside an obstacle, a slip probability outside [0, 1],
    a discount above 1.
    """


class UnreachableGoalError(PlannerError):
    """No goal can be reached from the requested start state.

    Raised by helpers that need a path (:func:`msl_planner.value_iteration.greedy_path`
    with ``require_goal=True``); value iteration itself reports unreachable goals in
    its result instead of raising.
    """
