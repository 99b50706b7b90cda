"""Validation of a whole scenario (:func:`parse_scenario`) and of files (:func:`load_scenario`)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from msl_sim.errors import ScenarioError
from msl_sim.scenario import sections as S
from msl_sim.scenario.spec import Scenario
from msl_sim.scenario.validate import Validator, describe


def parse_scenario(data: Any, origin: str | None = None) -> Scenario:
    """Validate a scenario given as the mapping a YAML file decodes to.

    ``origin`` (a file name) is put into every error. Raises
    :class:`ScenarioError` on the first problem found.
    """
    v = Validator(origin)
    if not isinstance(data, Mapping):
        raise v.fail("(root)", f"a scenario must be a mapping, got {describe(data)}")
    v.check_finite(data, "")
    v.keys(data, "", S.TOP_KEYS)
    name = v.string(data, "name", "")
    if not name.strip():
        raise v.fail("name", "must not be empty")
    seed = v.integer(data, "seed", "", 0, minimum=0)
    world = S.parse_world(v, data)
    sources, cells = S.parse_sources(v, data, world)
    beacons = S.parse_beacons(v, data, world)
    current = S.parse_current(v, data)
    sensors = S.parse_sensors(v, data)
    mission = S.parse_mission(v, data)
    robots = S.parse_robots(v, data, world, sources, cells)
    return Scenario(
        name=name,
        seed=seed,
        world=world,
        sources=sources,
        beacons=beacons,
        current=current,
        robots=robots,
        sensors=sensors,
        mission=mission,
        origin=origin,
    )


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file (YAML, safe loader).

    Raises :class:`ScenarioError` (field ``file``) when the file cannot be read
    or is not valid YAML, and for every validation problem.
    """
    p = Path(path)
    origin = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError("file", f"cannot read: {exc.strerror or exc}", origin) from None
    except UnicodeDecodeError:
        raise ScenarioError("file", "is not UTF-8 text", origin) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError("file", f"invalid YAML{where}: {problem}", origin) from None
    return parse_scenario(data, origin)
