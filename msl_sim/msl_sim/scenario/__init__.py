"""Scenario files: loading, validation and defaults (pure Python + numpy, no rclpy).

A scenario is a YAML file (format: ``docs/ARCHITECTURE.md`` "Scenario files",
which extends ``../shared/DESIGN.md``). :func:`load_scenario` reads it with the
safe loader and :func:`parse_scenario` validates it: every problem raises
:class:`msl_sim.errors.ScenarioError` whose ``field`` is a dotted path
(``sources[1].spread``, ``world.map``, ``robots.start``) and whose message
says what is wrong. Defaults fill what is left out. The result is a tree of
frozen dataclasses; nothing in it can change after validation.

Map convention: the text's first line is the northern-most row, ``#`` is an
obstacle, ``.`` is free. :attr:`WorldSpec.grid` stores it with row 0 =
southern-most row, so cell (c, r) covers [c·res, (c+1)·res) × [r·res, (r+1)·res)
like ``nav_msgs/OccupancyGrid``.

Modules: :mod:`~msl_sim.scenario.spec` (data types, constants),
:mod:`~msl_sim.scenario.maps` (map text, cells, free regions, robot placement),
:mod:`~msl_sim.scenario.validate` (field checks), :mod:`~msl_sim.scenario.sections`
(one parser per YAML section), :mod:`~msl_sim.scenario.parse` (whole scenario,
files), :mod:`~msl_sim.scenario.files` (shipped scenarios) and
:mod:`~msl_sim.scenario.generate` (procedural scenario families, imported on use).
"""

from msl_sim.scenario.files import find_scenario, list_scenarios, scenario_dirs
from msl_sim.scenario.maps import (
    FREE_CHAR,
    OBSTACLE_CHAR,
    cell_index,
    free_region,
    parse_map,
    spread_poses,
)
from msl_sim.scenario.parse import load_scenario, parse_scenario
from msl_sim.scenario.spec import (
    BEACON_MODELS,
    DEFAULT_RAY_ANGLES_DEG,
    PROFILES,
    THRUST2_FACTOR,
    TIDE_FACTORS,
    TIDES,
    BeaconSpec,
    CurrentSpec,
    MissionSpec,
    RobotsSpec,
    Scenario,
    SensorSpec,
    SourceSpec,
    WorldSpec,
)

__all__ = [
    "BEACON_MODELS",
    "DEFAULT_RAY_ANGLES_DEG",
    "FREE_CHAR",
    "OBSTACLE_CHAR",
    "PROFILES",
    "THRUST2_FACTOR",
    "TIDES",
    "TIDE_FACTORS",
    "BeaconSpec",
    "CurrentSpec",
    "MissionSpec",
    "RobotsSpec",
    "Scenario",
    "SensorSpec",
    "SourceSpec",
    "WorldSpec",
    "cell_index",
    "find_scenario",
    "free_region",
    "list_scenarios",
    "load_scenario",
    "parse_map",
    "parse_scenario",
    "scenario_dirs",
    "spread_poses",
]
