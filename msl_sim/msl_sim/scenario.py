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
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy import ndimage

from msl_runtime.contract import MDP_AGENT, search_agent_names
from msl_sim.errors import ScenarioError

PROFILES = ("gaussian", "inverse_square", "exponential", "geodesic")
TIDES = ("none", "low", "medium", "high", "random")
BEACON_MODELS = ("range", "tdoa")
OBSTACLE_CHAR = "#"
FREE_CHAR = "."

#: Current speed of each fixed tide as a multiple of thrust 1 (§5.3.4).
TIDE_FACTORS: dict[str, float] = {"none": 0.0, "low": 0.5, "medium": 1.0, "high": 1.5}
#: Ratio thrust 2 / thrust 1 (§5.3.3).
THRUST2_FACTOR = 3.0

DEFAULT_RAY_ANGLES_DEG = (-90.0, -45.0, 0.0, 45.0, 90.0)

# --------------------------------------------------------------------------- dataclasses


@dataclass(frozen=True)
class WorldSpec:
    """``world:`` — the occupancy grid.

    ``map_rows`` holds the map text's lines in file order (first = northern-most).
    """

    resolution: float
    map_rows: tuple[str, ...]

    @cached_property
    def grid(self) -> np.ndarray:
        """(rows, cols) bool, True = obstacle, row 0 = southern-most row (read-only)."""
        g = np.array([[ch == OBSTACLE_CHAR for ch in row] for row in reversed(self.map_rows)])
        g.setflags(write=False)
        return g

    @property
    def rows(self) -> int:
        """Number of grid rows (north-south extent in cells)."""
        return len(self.map_rows)

    @property
    def cols(self) -> int:
        """Number of grid columns (east-west extent in cells)."""
        return len(self.map_rows[0])

    @property
    def width(self) -> float:
        """East-west extent in metres."""
        return self.cols * self.resolution

    @property
    def height(self) -> float:
        """North-south extent in metres."""
        return self.rows * self.resolution


@dataclass(frozen=True)
class SourceSpec:
    """One emission source (``sources[i]``): position in m, intensity, profile, spread in m."""

    x: float
    y: float
    intensity: float
    profile: str
    spread: float


@dataclass(frozen=True)
class BeaconSpec:
    """``beacons:`` — acoustic beacons (§5.3.5, §6.4)."""

    positions: tuple[tuple[float, float], ...]
    model: str
    noise_std: float
    outlier_prob: float
    miss_prob: float
    reference: int


@dataclass(frozen=True)
class CurrentSpec:
    """``current:`` — flow direction (deg, CCW from east) and tide (§5.3.4)."""

    direction_deg: float
    tide: str


@dataclass(frozen=True)
class RobotsSpec:
    """``robots:`` — team, start, kinematics and odometry noise.

    ``start`` is always resolved (default: the map centre, yaw 0). ``starts``
    is the optional explicit per-robot list (in :meth:`Scenario.robot_names`
    order) or None.
    """

    search_agents: int
    mdp_agent: bool
    start: tuple[float, float, float]
    starts: tuple[tuple[float, float, float], ...] | None
    thrust1: float
    turn_step: float
    radius: float
    odom_noise: tuple[float, float]

    @property
    def thrust2(self) -> float:
        """Forward speed of thrust 2 in m/s (three times thrust 1, §5.3.3)."""
        return THRUST2_FACTOR * self.thrust1

    @property
    def count(self) -> int:
        """Number of robots (search agents plus the MDP agent if enabled)."""
        return self.search_agents + (1 if self.mdp_agent else 0)


@dataclass(frozen=True)
class SensorSpec:
    """``sensors:`` — gradient rays (§5.4.1): angles (deg, rel. to heading), length (m), noise."""

    ray_angles_deg: tuple[float, ...]
    ray_length: float
    noise_std: float


@dataclass(frozen=True)
class MissionSpec:
    """``mission:`` — tick length, limits, confirmation and lockstep parameters."""

    dt: float
    max_time: float
    confirm_radius: float
    attenuation: float
    coverage_goal: float
    lockstep_timeout: float
    lost_after: int


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. ``origin`` is the file it came from (or None)."""

    name: str
    seed: int
    world: WorldSpec
    sources: tuple[SourceSpec, ...]
    beacons: BeaconSpec
    current: CurrentSpec
    robots: RobotsSpec
    sensors: SensorSpec
    mission: MissionSpec
    origin: str | None = None

    def robot_names(self) -> list[str]:
        """``agent_0 … agent_{N-1}`` then ``mdp_agent`` when enabled."""
        names = search_agent_names(self.robots.search_agents)
        if self.robots.mdp_agent:
            names.append(MDP_AGENT)
        return names

    def start_poses(self) -> np.ndarray:
        """(N, 3) start pose (x m, y m, yaw rad) of every robot, in :meth:`robot_names` order.

        The explicit ``robots.starts`` if given; otherwise every robot at
        ``robots.start`` spread over nearby free cells (see :func:`spread_poses`).
        """
        if self.robots.starts is not None:
            return np.array(self.robots.starts, dtype=float)
        return spread_poses(
            self.world.grid,
            self.world.resolution,
            self.robots.start,
            self.robots.count,
            2.0 * self.robots.radius,
        )

    def summary(self) -> str:
        """One line: name, map size, sources, beacons, robots, beacon model, tide."""
        w = self.world
        profiles = ",".join(sorted({s.profile for s in self.sources}))
        return (
            f"{self.name}: {w.cols}x{w.rows} cells @ {w.resolution:g} m "
            f"({w.width:g}x{w.height:g} m), {len(self.sources)} sources ({profiles}), "
            f"{len(self.beacons.positions)} beacons ({self.beacons.model}), "
            f"{self.robots.count} robots, tide {self.current.tide}, "
            f"max_time {self.mission.max_time:g} s"
        )


# --------------------------------------------------------------------------- grid helpers


def parse_map(text: str, field: str = "world.map", origin: str | None = None) -> tuple[str, ...]:
    """Split map text into rows (file order), checking it is rectangular and uses ``#``/``.``.

    Leading/trailing blank lines and trailing whitespace on each line are
    ignored. Raises :class:`ScenarioError` for an empty or ragged map or an
    unknown character.
    """
    lines = [ln.rstrip() for ln in text.splitlines()]
    while lines and not lines[0]:
        lines.pop(0)
    while lines and not lines[-1]:
        lines.pop()
    if not lines:
        raise ScenarioError(field, "the map is empty", origin)
    width = len(lines[0])
    for i, ln in enumerate(lines):
        if len(ln) != width:
            raise ScenarioError(
                field,
                f"ragged map: line {i + 1} has {len(ln)} characters, line 1 has {width}",
                origin,
            )
        for j, ch in enumerate(ln):
            if ch not in (OBSTACLE_CHAR, FREE_CHAR):
                raise ScenarioError(
                    field,
                    f"unknown map character {ch!r} at line {i + 1}, column {j + 1} "
                    f"(use '{OBSTACLE_CHAR}' for obstacles, '{FREE_CHAR}' for free cells)",
                    origin,
                )
    return tuple(lines)


def cell_index(grid: np.ndarray, resolution: float, x: float, y: float) -> tuple[int, int] | None:
    """(col, row) of the cell holding point (x, y) in m, or None off the map."""
    rows, cols = grid.shape
    if not (0.0 <= x < cols * resolution and 0.0 <= y < rows * resolution):
        return None
    c, r = math.floor(x / resolution), math.floor(y / resolution)
    return min(c, cols - 1), min(r, rows - 1)


def free_region(grid: np.ndarray, col: int, row: int) -> np.ndarray:
    """(rows, cols) bool: the 4-connected free region containing cell (col, row)."""
    labels, _ = ndimage.label(~grid)  # default structure = 4-connectivity
    lab = labels[row, col]
    if lab == 0:
        return np.zeros_like(grid, dtype=bool)
    return labels == lab


def spread_poses(
    grid: np.ndarray,
    resolution: float,
    start: tuple[float, float, float],
    n: int,
    min_separation: float,
) -> np.ndarray:
    """Place ``n`` robots around one start pose, at least ``min_separation`` m apart.

    Robot 0 sits at ``start``; the others go, greedily and deterministically,
    to the centres of the free cells of the start's 4-connected region nearest
    to the start (ties broken by row, then column) that keep the separation.
    All keep the start yaw. Returns (n, 3); raises ``ValueError`` if the region
    is too small.
    """
    x0, y0, yaw0 = (float(v) for v in start)
    cell = cell_index(grid, resolution, x0, y0)
    if cell is None or grid[cell[1], cell[0]]:
        raise ValueError(f"start ({x0:g}, {y0:g}) is not in a free cell")
    poses = [(x0, y0, yaw0)]
    if n > 1:
        region = free_region(grid, *cell)
        rr, cc = np.nonzero(region)
        cx, cy = (cc + 0.5) * resolution, (rr + 0.5) * resolution
        d = np.hypot(cx - x0, cy - y0)
        order = np.lexsort((cc, rr, np.round(d, 9)))
        sep = min_separation + 1e-9
        for k in order:
            if len(poses) == n:
                break
            px, py = float(cx[k]), float(cy[k])
            if all(math.hypot(px - q[0], py - q[1]) >= sep for q in poses):
                poses.append((px, py, yaw0))
    if len(poses) < n:
        raise ValueError(
            f"cannot place {n} robots at least {min_separation:g} m apart around "
            f"({x0:g}, {y0:g}): the free region is too small"
        )
    return np.array(poses[:n], dtype=float)


# --------------------------------------------------------------------------- validation helpers

_MISSING = object()


def _path(parent: str, key: str) -> str:
    return f"{parent}.{key}" if parent else key


class _Validator:
    """Field-level checks that raise :class:`ScenarioError` with dotted paths."""

    def __init__(self, origin: str | None) -> None:
        self.origin = origin

    def fail(self, field: str, message: str) -> ScenarioError:
        return ScenarioError(field, message, self.origin)

    # -- structure
    def check_finite(self, value: Any, field: str) -> None:
        """NaN or infinity anywhere (dict values, list items, keys) is an error."""
        if isinstance(value, float) and not math.isfinite(value):
            raise self.fail(field or "(root)", f"{value!r} is not a finite number")
        if isinstance(value, Mapping):
            for k, v in value.items():
                self.check_finite(v, _path(field, str(k)))
        elif isinstance(value, list | tuple):
            for i, v in enumerate(value):
                self.check_finite(v, f"{field}[{i}]")

    def section(self, data: Mapping, key: str, allowed: tuple[str, ...]) -> dict:
        """A sub-mapping (missing or null = empty) whose keys are all in ``allowed``."""
        raw = data.get(key)
        if raw is None:
            return {}
        if not isinstance(raw, Mapping):
            raise self.fail(key, f"must be a mapping, got {type(raw).__name__}")
        self.keys(raw, key, allowed)
        return dict(raw)

    def keys(self, d: Mapping, parent: str, allowed: tuple[str, ...]) -> None:
        for k in d:
            if not isinstance(k, str) or k not in allowed:
                close = difflib.get_close_matches(str(k), allowed, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise self.fail(
                    _path(parent, str(k)),
                    f"unknown key {k!r}{hint}; allowed: {', '.join(allowed)}",
                )

    # -- scalars
    def number(
        self,
        d: Mapping,
        key: str,
        parent: str,
        default: Any = _MISSING,
        *,
        positive: bool = False,
        nonneg: bool = False,
        upper: float | None = None,
    ) -> float:
        field = _path(parent, key)
        v = d.get(key, _MISSING)
        if v is _MISSING:
            if default is _MISSING:
                raise self.fail(field, "is required")
            return float(default)
        return self.as_number(v, field, positive=positive, nonneg=nonneg, upper=upper)

    def as_number(
        self,
        v: Any,
        field: str,
        *,
        positive: bool = False,
        nonneg: bool = False,
        upper: float | None = None,
    ) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(field, f"must be a number, got {_describe(v)}")
        x = float(v)
        if not math.isfinite(x):
            raise self.fail(field, f"{v!r} is not a finite number")
        if positive and x <= 0.0:
            raise self.fail(field, f"must be > 0, got {v!r}")
        if nonneg and x < 0.0:
            raise self.fail(field, f"must be >= 0, got {v!r}")
        if upper is not None and x > upper:
            raise self.fail(field, f"must be <= {upper:g}, got {v!r}")
        return x

    def integer(
        self, d: Mapping, key: str, parent: str, default: Any = _MISSING, *, minimum: int = 0
    ) -> int:
        field = _path(parent, key)
        v = d.get(key, _MISSING)
        if v is _MISSING:
            if default is _MISSING:
                raise self.fail(field, "is required")
            return int(default)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(field, f"must be an integer, got {_describe(v)}")
        if v < minimum:
            raise self.fail(field, f"must be >= {minimum}, got {v!r}")
        return int(v)

    def boolean(self, d: Mapping, key: str, parent: str, default: bool) -> bool:
        field = _path(parent, key)
        v = d.get(key, default)
        if not isinstance(v, bool):
            raise self.fail(field, f"must be true or false, got {_describe(v)}")
        return v

    def string(self, d: Mapping, key: str, parent: str, default: Any = _MISSING) -> str:
        field = _path(parent, key)
        v = d.get(key, _MISSING)
        if v is _MISSING:
            if default is _MISSING:
                raise self.fail(field, "is required")
            return str(default)
        if not isinstance(v, str):
            raise self.fail(field, f"must be a string, got {_describe(v)}")
        return v

    def choice(self, d: Mapping, key: str, parent: str, default: str, choices: tuple) -> str:
        v = self.string(d, key, parent, default)
        if v not in choices:
            what = {"profile": "profile", "tide": "tide", "model": "beacon model"}.get(key, key)
            raise self.fail(
                _path(parent, key), f"unknown {what} {v!r}; expected one of: {', '.join(choices)}"
            )
        return v

    def vector(
        self, v: Any, field: str, length: int | None = None, *, nonneg: bool = False
    ) -> tuple[float, ...]:
        if not isinstance(v, list | tuple):
            raise self.fail(field, f"must be a list of numbers, got {_describe(v)}")
        if length is not None and len(v) != length:
            raise self.fail(field, f"must have {length} numbers, got {len(v)}")
        return tuple(self.as_number(x, f"{field}[{i}]", nonneg=nonneg) for i, x in enumerate(v))


def _describe(v: Any) -> str:
    if isinstance(v, bool):
        return f"boolean {v!r}"
    if isinstance(v, str):
        return f"string {v!r}"
    if v is None:
        return "null"
    return f"{type(v).__name__} {v!r}"


# --------------------------------------------------------------------------- parsing

_TOP_KEYS = (
    "name", "seed", "world", "sources", "beacons", "current", "robots", "sensors", "mission"
)
_WORLD_KEYS = ("resolution", "map")
_SOURCE_KEYS = ("x", "y", "intensity", "profile", "spread")
_BEACON_KEYS = ("positions", "model", "noise_std", "outlier_prob", "miss_prob", "reference")
_CURRENT_KEYS = ("direction_deg", "tide")
_ROBOT_KEYS = (
    "search_agents",
    "mdp_agent",
    "start",
    "starts",
    "thrust1",
    "turn_step",
    "radius",
    "odom_noise",
)
_SENSOR_KEYS = ("ray_angles_deg", "ray_length", "noise_std")
_MISSION_KEYS = (
    "dt",
    "max_time",
    "confirm_radius",
    "attenuation",
    "coverage_goal",
    "lockstep_timeout",
    "lost_after",
)


def parse_scenario(data: Any, origin: str | None = None) -> Scenario:
    """Validate a scenario given as the mapping a YAML file decodes to.

    ``origin`` (a file name) is put into every error. Raises
    :class:`ScenarioError` on the first problem found.
    """
    v = _Validator(origin)
    if not isinstance(data, Mapping):
        raise v.fail("(root)", f"a scenario must be a mapping, got {_describe(data)}")
    v.check_finite(data, "")
    v.keys(data, "", _TOP_KEYS)

    name = v.string(data, "name", "")
    if not name.strip():
        raise v.fail("name", "must not be empty")
    seed = v.integer(data, "seed", "", 0, minimum=0)

    # world
    wd = v.section(data, "world", _WORLD_KEYS)
    resolution = v.number(wd, "resolution", "world", 1.0, positive=True)
    if "map" not in wd:
        raise v.fail("world.map", "is required")
    map_text = wd["map"]
    if not isinstance(map_text, str):
        raise v.fail("world.map", f"must be a string (use 'map: |'), got {_describe(map_text)}")
    world = WorldSpec(resolution, parse_map(map_text, "world.map", origin))
    grid = world.grid

    def locate(x: float, y: float, field: str, what: str) -> tuple[int, int]:
        cell = cell_index(grid, resolution, x, y)
        if cell is None:
            raise v.fail(
                field,
                f"{what} ({x:g}, {y:g}) is outside the map "
                f"[0, {world.width:g}) x [0, {world.height:g}) m",
            )
        if grid[cell[1], cell[0]]:
            raise v.fail(field, f"{what} ({x:g}, {y:g}) is in an obstacle (cell {cell})")
        return cell

    # sources
    raw_sources = data.get("sources")
    if raw_sources is None:
        raise v.fail("sources", "is required (at least one source)")
    if not isinstance(raw_sources, list):
        raise v.fail("sources", f"must be a list, got {_describe(raw_sources)}")
    if not raw_sources:
        raise v.fail("sources", "needs at least one source")
    sources: list[SourceSpec] = []
    source_cells: list[tuple[int, int]] = []
    for i, s in enumerate(raw_sources):
        p = f"sources[{i}]"
        if not isinstance(s, Mapping):
            raise v.fail(p, f"must be a mapping, got {_describe(s)}")
        v.keys(s, p, _SOURCE_KEYS)
        src = SourceSpec(
            x=v.number(s, "x", p),
            y=v.number(s, "y", p),
            intensity=v.number(s, "intensity", p, 1.0, positive=True),
            profile=v.choice(s, "profile", p, "gaussian", PROFILES),
            spread=v.number(s, "spread", p, 3.0, positive=True),
        )
        source_cells.append(locate(src.x, src.y, p, "source"))
        sources.append(src)

    # beacons
    bd = v.section(data, "beacons", _BEACON_KEYS)
    if "positions" in bd:
        raw_pos = bd["positions"]
        if not isinstance(raw_pos, list):
            raise v.fail("beacons.positions", f"must be a list of [x, y], got {_describe(raw_pos)}")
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
    model = v.choice(bd, "model", "beacons", "range", BEACON_MODELS)
    reference = v.integer(bd, "reference", "beacons", 0, minimum=0)
    if reference >= len(positions):
        raise v.fail(
            "beacons.reference", f"must index a beacon (0..{len(positions) - 1}), got {reference}"
        )
    beacons = BeaconSpec(
        positions=tuple((float(x), float(y)) for x, y in positions),
        model=model,
        noise_std=v.number(bd, "noise_std", "beacons", 0.2, nonneg=True),
        outlier_prob=v.number(bd, "outlier_prob", "beacons", 0.0, nonneg=True, upper=1.0),
        miss_prob=v.number(bd, "miss_prob", "beacons", 0.0, nonneg=True, upper=1.0),
        reference=reference,
    )

    # current
    cd = v.section(data, "current", _CURRENT_KEYS)
    current = CurrentSpec(
        direction_deg=v.number(cd, "direction_deg", "current", 0.0),
        tide=v.choice(cd, "tide", "current", "none", TIDES),
    )

    # sensors
    sd = v.section(data, "sensors", _SENSOR_KEYS)
    if "ray_angles_deg" in sd:
        angles = v.vector(sd["ray_angles_deg"], "sensors.ray_angles_deg")
        if not angles:
            raise v.fail("sensors.ray_angles_deg", "needs at least one ray")
    else:
        angles = DEFAULT_RAY_ANGLES_DEG
    sensors = SensorSpec(
        ray_angles_deg=angles,
        ray_length=v.number(sd, "ray_length", "sensors", 1.5, positive=True),
        noise_std=v.number(sd, "noise_std", "sensors", 0.01, nonneg=True),
    )

    # mission
    md = v.section(data, "mission", _MISSION_KEYS)
    mission = MissionSpec(
        dt=v.number(md, "dt", "mission", 0.1, positive=True),
        max_time=v.number(md, "max_time", "mission", 600.0, positive=True),
        confirm_radius=v.number(md, "confirm_radius", "mission", 1.0, positive=True),
        attenuation=v.number(md, "attenuation", "mission", 0.1, nonneg=True, upper=1.0),
        coverage_goal=v.number(md, "coverage_goal", "mission", 0.95, positive=True, upper=1.0),
        lockstep_timeout=v.number(md, "lockstep_timeout", "mission", 0.5, positive=True),
        lost_after=v.integer(md, "lost_after", "mission", 10, minimum=1),
    )

    # robots
    rd = v.section(data, "robots", _ROBOT_KEYS)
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
    if "start" in rd and "starts" in rd:
        raise v.fail("robots.starts", "give either robots.start or robots.starts, not both")
    if "start" in rd:
        start = v.vector(rd["start"], "robots.start", 3)
    elif "starts" in rd:
        start = (0.0, 0.0, 0.0)  # replaced by starts[0] below
    else:
        start = (world.width / 2.0, world.height / 2.0, 0.0)
        cell = cell_index(grid, resolution, start[0], start[1])
        if cell is None or grid[cell[1], cell[0]]:
            raise v.fail(
                "robots.start",
                f"not given, and the map centre ({start[0]:g}, {start[1]:g}) is an obstacle; "
                "set robots.start: [x, y, yaw]",
            )
    starts: tuple[tuple[float, float, float], ...] | None = None
    if "starts" in rd:
        raw_starts = rd["starts"]
        if not isinstance(raw_starts, list):
            raise v.fail(
                "robots.starts", f"must be a list of [x, y, yaw], got {_describe(raw_starts)}"
            )
        if len(raw_starts) != count:
            raise v.fail(
                "robots.starts", f"needs one [x, y, yaw] per robot ({count}), got {len(raw_starts)}"
            )
        starts = tuple(
            v.vector(s, f"robots.starts[{i}]", 3) for i, s in enumerate(raw_starts)
        )
        start = starts[0]
    start_fields = (
        [f"robots.starts[{i}]" for i in range(count)] if starts is not None else ["robots.start"]
    )
    start_points = starts if starts is not None else (start,)
    for field, sp in zip(start_fields, start_points, strict=True):
        scell = locate(sp[0], sp[1], field, "start")
        region = free_region(grid, *scell)
        for i, (src, (c, r)) in enumerate(zip(sources, source_cells, strict=True)):
            if not region[r, c]:
                raise v.fail(
                    field,
                    f"source sources[{i}] at ({src.x:g}, {src.y:g}) is not reachable from "
                    f"the start ({sp[0]:g}, {sp[1]:g}) through 4-connected free cells",
                )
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
    else:
        try:
            spread_poses(grid, resolution, start, count, 2.0 * radius)
        except ValueError as exc:
            raise v.fail("robots.start", str(exc)) from None
    robots = RobotsSpec(
        search_agents=search_agents,
        mdp_agent=mdp_agent,
        start=(float(start[0]), float(start[1]), float(start[2])),
        starts=starts,
        thrust1=v.number(rd, "thrust1", "robots", 0.5, positive=True),
        turn_step=v.number(rd, "turn_step", "robots", 0.1, positive=True),
        radius=radius,
        odom_noise=(float(odom_noise[0]), float(odom_noise[1])),
    )

    return Scenario(
        name=name,
        seed=seed,
        world=world,
        sources=tuple(sources),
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


# --------------------------------------------------------------------------- shipped scenarios


def _source_tree_dir() -> Path:
    return Path(__file__).resolve().parent.parent / "scenarios"


def scenario_dirs() -> list[Path]:
    """Directories searched for shipped scenarios: the installed share dir, then the source tree."""
    dirs: list[Path] = []
    try:
        from ament_index_python.packages import (
            PackageNotFoundError,
            get_package_share_directory,
        )

        try:
            dirs.append(Path(get_package_share_directory("msl_sim")) / "scenarios")
        except (PackageNotFoundError, ValueError):
            pass
    except ImportError:  # pragma: no cover - ament_index_python ships with the workspace
        pass
    src = _source_tree_dir()
    if src not in dirs:
        dirs.append(src)
    return [d for d in dirs if d.is_dir()]


def list_scenarios() -> list[str]:
    """Names of the shipped scenarios (file stems), sorted."""
    names: set[str] = set()
    for d in scenario_dirs():
        names.update(p.stem for p in d.glob("*.yaml"))
    return sorted(names)


def find_scenario(name_or_path: str | Path) -> Path:
    """Resolve an existing file path, or a shipped scenario name (``walls_30x20``).

    Raises :class:`ScenarioError` (field ``file``) when neither exists.
    """
    p = Path(name_or_path)
    if p.is_file():
        return p
    stem = p.name[:-5] if p.name.endswith(".yaml") else p.name
    if str(p.parent) in ("", "."):
        for d in scenario_dirs():
            cand = d / f"{stem}.yaml"
            if cand.is_file():
                return cand
    shipped = ", ".join(list_scenarios()) or "none found"
    raise ScenarioError(
        "file", f"no such file or shipped scenario (shipped: {shipped})", str(name_or_path)
    )
