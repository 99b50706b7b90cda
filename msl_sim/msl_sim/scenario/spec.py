"""Scenario data types and constants: a validated scenario is a tree of frozen dataclasses.

Map convention: the text's first line is the northern-most row, ``#`` is an
obstacle, ``.`` is free. :attr:`WorldSpec.grid` stores it with row 0 =
southern-most row, so cell (c, r) covers [c·res, (c+1)·res) × [r·res, (r+1)·res)
like ``nav_msgs/OccupancyGrid``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from msl_runtime.contract import MDP_AGENT, search_agent_names
from msl_sim.scenario.maps import OBSTACLE_CHAR, spread_poses

PROFILES = ("gaussian", "inverse_square", "exponential", "geodesic")
TIDES = ("none", "low", "medium", "high", "random")
BEACON_MODELS = ("range", "tdoa")

#: Current speed of each fixed tide as a multiple of thrust 1 (§5.3.4).
TIDE_FACTORS: dict[str, float] = {"none": 0.0, "low": 0.5, "medium": 1.0, "high": 1.5}
#: Ratio thrust 2 / thrust 1 (§5.3.3).
THRUST2_FACTOR = 3.0

DEFAULT_RAY_ANGLES_DEG = (-90.0, -45.0, 0.0, 45.0, 90.0)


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
