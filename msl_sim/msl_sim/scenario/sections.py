"""Per-section parsers of a scenario mapping (one function per YAML section).

Each takes the :class:`~msl_sim.scenario.validate.Validator` and the decoded
mapping, checks its section and returns the frozen spec. They run in the
order :func:`msl_sim.scenario.parse.parse_scenario` calls them, so the first
problem of a file is always the one reported.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from msl_sim.scenario.maps import cell_index, free_region, parse_map, spread_poses
from msl_sim.scenario.spec import (
    BEACON_MODELS,
    DEFAULT_RAY_ANGLES_DEG,
    PROFILES,
    TIDES,
    BeaconSpec,
    CurrentSpec,
    MissionSpec,
    RobotsSpec,
    SensorSpec,
    SourceSpec,
    WorldSpec,
)
from msl_sim.scenario.validate import Validator, describe

TOP_KEYS = (
    "name", "seed", "world", "sources", "beacons", "current", "robots", "sensors", "mission"
)
WORLD_KEYS = ("resolution", "map")
SOURCE_KEYS = ("x", "y", "intensity", "profile", "spread")
BEACON_KEYS = ("positions", "model", "noise_std", "outlier_prob", "miss_prob", "reference")
CURRENT_KEYS = ("direction_deg", "tide")
ROBOT_KEYS = (
    "search_agents", "mdp_agent", "start", "starts", "thrust1", "turn_step", "radius",
    "odom_noise",
)
SENSOR_KEYS = ("ray_angles_deg", "ray_length", "noise_std")
MISSION_KEYS = (
    "dt", "max_time", "confirm_radius", "attenuation", "coverage_goal", "lockstep_timeout",
    "lost_after",
)

Cell = tuple[int, int]


def parse_world(v: Validator, data: Mapping) -> WorldSpec:
    """``world:`` — resolution (m per cell, default 1) and the map text (required)."""
    wd = v.section(data, "world", WORLD_KEYS)
    resolution = v.number(wd, "resolution", "world", 1.0, positive=True)
    if "map" not in wd:
        raise v.fail("world.map", "is required")
    map_text = wd["map"]
    if not isinstance(map_text, str):
        raise v.fail("world.map", f"must be a string (use 'map: |'), got {describe(map_text)}")
    return WorldSpec(resolution, parse_map(map_text, "world.map", v.origin))


def locate(v: Validator, world: WorldSpec, x: float, y: float, field: str, what: str) -> Cell:
    """(col, row) of the free cell holding (x, y) m; an error if off the map or in an obstacle."""
    grid = world.grid
    cell = cell_index(grid, world.resolution, x, y)
    if cell is None:
        raise v.fail(
            field,
            f"{what} ({x:g}, {y:g}) is outside the map "
            f"[0, {world.width:g}) x [0, {world.height:g}) m",
        )
    if grid[cell[1], cell[0]]:
        raise v.fail(field, f"{what} ({x:g}, {y:g}) is in an obstacle (cell {cell})")
    return cell


def parse_sources(
    v: Validator, data: Mapping, world: WorldSpec
) -> tuple[tuple[SourceSpec, ...], list[Cell]]:
    """``sources:`` — at least one, each on a free cell; returns the specs and their cells."""
    raw_sources = data.get("sources")
    if raw_sources is None:
        raise v.fail("sources", "is required (at least one source)")
    if not isinstance(raw_sources, list):
        raise v.fail("sources", f"must be a list, got {describe(raw_sources)}")
    if not raw_sources:
        raise v.fail("sources", "needs at least one source")
    sources: list[SourceSpec] = []
    cells: list[Cell] = []
    for i, s in enumerate(raw_sources):
        p = f"sources[{i}]"
        if not isinstance(s, Mapping):
            raise v.fail(p, f"must be a mapping, got {describe(s)}")
        v.keys(s, p, SOURCE_KEYS)
        src = SourceSpec(
            x=v.number(s, "x", p),
            y=v.number(s, "y", p),
            intensity=v.number(s, "intensity", p, 1.0, positive=True),
            profile=v.choice(s, "profile", p, "gaussian", PROFILES),
            spread=v.number(s, "spread", p, 3.0, positive=True),
        )
        cells.append(locate(v, world, src.x, src.y, p, "source"))
        sources.append(src)
    return tuple(sources), cells


def _beacon_positions(v: Validator, bd: Mapping, world: WorldSpec) -> tuple:
    if "positions" in bd:
        raw_pos = bd["positions"]
        if not isinstance(raw_pos, list):
            raise v.fail("beacons.positions", f"must be a list of [x, y], got {describe(raw_pos)}")
        positions = tuple(
            v.vector(b, f"beacons.positions[{i}]", 2) for i, b in enumerate(raw_pos)
        )
    else:  # the four corners (§6.4)
        W, H = world.width, world.height
        positions = ((0.0, 0.0), (W, 0.0), (W, H), (0.0, H))
    if len(positions) < 3:
        raise v.fail(
            "beacons.positions", f"needs at least three beacons to localize, got {len(positions)}"
        )
    for i, b in enumerate(positions):
        for j in range(i):
            if b == positions[j]:
                raise v.fail(f"beacons.positions[{i}]", f"duplicates beacons.positions[{j}]")
    return positions


def parse_beacons(v: Validator, data: Mapping, world: WorldSpec) -> BeaconSpec:
    """``beacons:`` — positions (default: the four map corners), model, noise, reference."""
    bd = v.section(data, "beacons", BEACON_KEYS)
    positions = _beacon_positions(v, bd, world)
    model = v.choice(bd, "model", "beacons", "range", BEACON_MODELS)
    reference = v.integer(bd, "reference", "beacons", 0, minimum=0)
    if reference >= len(positions):
        raise v.fail(
            "beacons.reference", f"must index a beacon (0..{len(positions) - 1}), got {reference}"
        )
    return BeaconSpec(
        positions=tuple((float(x), float(y)) for x, y in positions),
        model=model,
        noise_std=v.number(bd, "noise_std", "beacons", 0.2, nonneg=True),
        outlier_prob=v.number(bd, "outlier_prob", "beacons", 0.0, nonneg=True, upper=1.0),
        miss_prob=v.number(bd, "miss_prob", "beacons", 0.0, nonneg=True, upper=1.0),
        reference=reference,
    )


def parse_current(v: Validator, data: Mapping) -> CurrentSpec:
    """``current:`` — direction (deg, default 0) and tide (default none)."""
    cd = v.section(data, "current", CURRENT_KEYS)
    return CurrentSpec(
        direction_deg=v.number(cd, "direction_deg", "current", 0.0),
        tide=v.choice(cd, "tide", "current", "none", TIDES),
    )


def parse_sensors(v: Validator, data: Mapping) -> SensorSpec:
    """``sensors:`` — ray angles (deg), ray length (m) and noise std."""
    sd = v.section(data, "sensors", SENSOR_KEYS)
    if "ray_angles_deg" in sd:
        angles = v.vector(sd["ray_angles_deg"], "sensors.ray_angles_deg")
        if not angles:
            raise v.fail("sensors.ray_angles_deg", "needs at least one ray")
    else:
        angles = DEFAULT_RAY_ANGLES_DEG
    return SensorSpec(
        ray_angles_deg=angles,
        ray_length=v.number(sd, "ray_length", "sensors", 1.5, positive=True),
        noise_std=v.number(sd, "noise_std", "sensors", 0.01, nonneg=True),
    )


def parse_mission(v: Validator, data: Mapping) -> MissionSpec:
    """``mission:`` — tick, time limit, confirmation, coverage goal, lockstep limits."""
    md = v.section(data, "mission", MISSION_KEYS)
    return MissionSpec(
        dt=v.number(md, "dt", "mission", 0.1, positive=True),
        max_time=v.number(md, "max_time", "mission", 600.0, positive=True),
        confirm_radius=v.number(md, "confirm_radius", "mission", 1.0, positive=True),
        attenuation=v.number(md, "attenuation", "mission", 0.1, nonneg=True, upper=1.0),
        coverage_goal=v.number(md, "coverage_goal", "mission", 0.95, positive=True, upper=1.0),
        lockstep_timeout=v.number(md, "lockstep_timeout", "mission", 2.0, positive=True),
        lost_after=v.integer(md, "lost_after", "mission", 10, minimum=1),
    )


def _start(v: Validator, rd: Mapping, world: WorldSpec, count: int) -> tuple[tuple, Any]:
    """(start, starts): the shared start (default: the map centre) and the explicit list."""
    if "start" in rd and "starts" in rd:
        raise v.fail("robots.starts", "give either robots.start or robots.starts, not both")
    if "start" in rd:
        start = v.vector(rd["start"], "robots.start", 3)
    elif "starts" in rd:
        start = (0.0, 0.0, 0.0)  # replaced by starts[0] below
    else:
        start = (world.width / 2.0, world.height / 2.0, 0.0)
        cell = cell_index(world.grid, world.resolution, start[0], start[1])
        if cell is None or world.grid[cell[1], cell[0]]:
            raise v.fail(
                "robots.start",
                f"not given, and the map centre ({start[0]:g}, {start[1]:g}) is an obstacle; "
                "set robots.start: [x, y, yaw]",
            )
    if "starts" not in rd:
        return start, None
    raw_starts = rd["starts"]
    if not isinstance(raw_starts, list):
        raise v.fail(
            "robots.starts", f"must be a list of [x, y, yaw], got {describe(raw_starts)}"
        )
    if len(raw_starts) != count:
        raise v.fail(
            "robots.starts", f"needs one [x, y, yaw] per robot ({count}), got {len(raw_starts)}"
        )
    starts = tuple(v.vector(s, f"robots.starts[{i}]", 3) for i, s in enumerate(raw_starts))
    return starts[0], starts


def _check_reachable(
    v: Validator, world: WorldSpec, start: tuple, starts: tuple | None,
    sources: tuple[SourceSpec, ...], cells: list[Cell],
) -> None:
    """Every start is on a free cell from which every source is 4-connected."""
    count = len(starts) if starts is not None else 1
    fields = ([f"robots.starts[{i}]" for i in range(count)] if starts is not None
              else ["robots.start"])
    points = starts if starts is not None else (start,)
    for field, sp in zip(fields, points, strict=True):
        scell = locate(v, world, sp[0], sp[1], field, "start")
        region = free_region(world.grid, *scell)
        for i, (src, (c, r)) in enumerate(zip(sources, cells, strict=True)):
            if not region[r, c]:
                raise v.fail(
                    field,
                    f"source sources[{i}] at ({src.x:g}, {src.y:g}) is not reachable from "
                    f"the start ({sp[0]:g}, {sp[1]:g}) through 4-connected free cells",
                )


def _check_apart(v: Validator, world: WorldSpec, start: tuple, starts: tuple | None,
                 count: int, radius: float) -> None:
    """Explicit starts are 2·radius apart; a shared start has room for the whole team."""
    if starts is not None:
        for i in range(count):
            for j in range(i):
                d = math.hypot(starts[i][0] - starts[j][0], starts[i][1] - starts[j][1])
                if d < 2.0 * radius:
                    raise v.fail(
                        f"robots.starts[{i}]",
                        f"{d:g} m from robots.starts[{j}]; robots must start at least "
                        f"2*radius = {2 * radius:g} m apart",
                    )
        return
    try:
        spread_poses(world.grid, world.resolution, start, count, 2.0 * radius)
    except ValueError as exc:
        raise v.fail("robots.start", str(exc)) from None


def parse_robots(
    v: Validator, data: Mapping, world: WorldSpec,
    sources: tuple[SourceSpec, ...], cells: list[Cell],
) -> RobotsSpec:
    """``robots:`` — team, start(s) (checked against the sources), kinematics, odometry noise."""
    rd = v.section(data, "robots", ROBOT_KEYS)
    search_agents = v.integer(rd, "search_agents", "robots", 2, minimum=0)
    mdp_agent = v.boolean(rd, "mdp_agent", "robots", True)
    count = search_agents + (1 if mdp_agent else 0)
    if count == 0:
        raise v.fail("robots.search_agents", "the team is empty (no search agents, no mdp_agent)")
    radius = v.number(rd, "radius", "robots", 0.2, positive=True)
    odom_noise = (
        v.vector(rd["odom_noise"], "robots.odom_noise", 2, nonneg=True)
        if "odom_noise" in rd
        else (0.05, 0.02)
    )
    start, starts = _start(v, rd, world, count)
    _check_reachable(v, world, start, starts, sources, cells)
    _check_apart(v, world, start, starts, count, radius)
    return RobotsSpec(
        search_agents=search_agents,
        mdp_agent=mdp_agent,
        start=(float(start[0]), float(start[1]), float(start[2])),
        starts=starts,
        thrust1=v.number(rd, "thrust1", "robots", 0.5, positive=True),
        turn_step=v.number(rd, "turn_step", "robots", 0.1, positive=True),
        radius=radius,
        odom_noise=(float(odom_noise[0]), float(odom_noise[1])),
    )
