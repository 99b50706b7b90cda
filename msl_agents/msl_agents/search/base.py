"""Search strategies behind one interface (pure numpy, no rclpy).

A *search strategy* turns what search agents sense into motion commands. The
same core runs in three places:

* the headless mission runner and the benchmark (many worlds at once, W > 1),
* offline training of the evolved networks,
* the ``search-agent`` node (one robot per process, W = 1, R = 1, or one
  process for a whole team when the strategy is ``team_coupled``).

Everything is batched over ``W`` independent worlds and the ``R`` robots a
caller serves. Arrays are float64 unless noted; lengths in m, angles in rad,
time in s.

A strategy sees only what a real robot has: its pose *estimate* (never ground
truth), its own gradient rays, its copy of the shared coverage map and the
source reports/confirmations published on the topics. Strategies that also
use team-mates' poses or readings (PSO, GSO: "team_coupled") must say so; the
mission launcher then runs one process for the whole team.

Source detection is separate (:class:`SourceDetector`): every strategy is
scored with the same detector, so the benchmark compares motion, not
detectors.
"""

from __future__ import annotations

import abc
from typing import ClassVar, NamedTuple

import numpy as np

from msl_runtime.grid import GridMap

#: Coverage-map cell values (DESIGN.md ``/coverage_map``): -1 unvisited, 0 visited, 100 obstacle.
UNVISITED = -1
VISITED = 0
OBSTACLE = 100


class RobotLimits(NamedTuple):
    """Motion limits of a search robot (scenario ``robots`` / ``mission``)."""

    thrust1: float  # m/s, forward speed of thrust 1
    thrust2: float  # m/s, forward speed of thrust 2 (3 × thrust 1, §5.3.3)
    max_omega: float  # rad/s, |yaw rate| limit (turn_step / dt)
    dt: float  # s per tick
    radius: float  # m, robot radius (collision distance 2·radius)


class RaySpec(NamedTuple):
    """The gradient sensor array (§5.3.4, §5.4.1), as ``GradientReading`` carries it."""

    angles: np.ndarray  # (K,) rad relative to the heading
    length: float  # m, distance of each ray's end point from the robot
    noise_std: float  # concentration units


class SearchEnv(NamedTuple):
    """What a strategy knows before the mission starts.

    ``team_index[r]`` is the index of served robot ``r`` in the team
    (``agent_<team_index>``) and ``team_size`` the number of search agents in
    the mission, so a single-robot node (R = 1) can still take its share of a
    split sweep.

    ``grid`` is the known obstacle map (the latched ``/map``): one
    :class:`GridMap` shared by every world, or a tuple of ``n_worlds`` GridMaps,
    world ``w`` of the batch using ``grid[w]`` (the same object may repeat). The
    maps of a tuple must share resolution and origin (ValueError otherwise) and
    are padded to one shape (:mod:`msl_agents.search.maps`: rows added at the top,
    columns at the right, padded cells obstacles); the coverage copies of
    :class:`SearchObs` then have that padded shape, padded cells 100.
    """

    grid: GridMap | tuple[GridMap, ...]  # known obstacle map(s), see above
    limits: RobotLimits
    rays: RaySpec
    n_worlds: int  # W
    n_robots: int  # R, robots served by this strategy instance
    team_index: tuple[int, ...]  # (R,) index of each served robot in the team
    team_size: int  # search agents in the mission


class SearchObs(NamedTuple):
    """What the served robots sense at one tick (all arrays batched (W, R, ...)).

    ``coverage`` is each robot's own copy of the shared coverage map, already
    merged with what it received (:mod:`msl_agents.coverage`); int8 (-1
    unvisited, 0 visited, 100 obstacle), indexed ``[w, r, row, col]`` (with
    per-world maps padded to ``(rows_p, cols_p)``, padded cells 100).
    ``known_sources`` holds the positions of sources reported or confirmed so
    far on the topics (anyone's), NaN-padded to a common length M.
    ``active`` is False for robots that should not move (mission over, lost).
    ``gradient`` is optional: :func:`msl_agents.search.motion.gradient_estimate` of
    these rays, centre readings and yaws with the env's ray spec, when the caller
    already has it (the headless runner computes it once for every world of a
    batch); a strategy must act alike with or without it.
    """

    t: float  # s, stamp of the readings
    pose: np.ndarray  # (W, R, 3) pose estimate x, y (m), yaw (rad)
    rays: np.ndarray  # (W, R, K) concentration at the ray ends; NaN = obstacle / no value
    ray_obstacle: np.ndarray  # (W, R, K) bool, the ray's end point is an obstacle / off map
    center: np.ndarray  # (W, R) concentration at the robot
    coverage: np.ndarray  # (W, R, rows, cols) int8
    known_sources: np.ndarray  # (W, M, 2) m, NaN-padded
    active: np.ndarray  # (W, R) bool
    gradient: tuple[np.ndarray, np.ndarray] | None = None  # ((W, R, 2) gradient, (W, R) snr)


class SearchStrategy(abc.ABC):
    """A search strategy core (see the module docstring).

    Subclasses set ``name`` and implement :meth:`reset` and :meth:`act`. They
    keep per-world, per-robot state in arrays and must be deterministic given
    the Generator passed to :meth:`reset` (no global random state).
    """

    #: Name used by ``msl-mission --search NAME`` and ``msl-benchmark --strategies``.
    name: ClassVar[str] = ""
    #: True when robots use each other's poses or readings (PSO, GSO): one process per team.
    team_coupled: ClassVar[bool] = False
    #: True when :meth:`act` uses the ray-fan gradient estimate (``SearchObs.gradient``):
    #: a caller that batches several strategies may compute it once for all of them.
    uses_gradient: ClassVar[bool] = False

    @abc.abstractmethod
    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """Start a mission: remember ``env`` and draw any initial state from ``rng``."""

    @abc.abstractmethod
    def act(self, obs: SearchObs) -> np.ndarray:
        """(W, R, 2) commands: forward speed v (m/s) and yaw rate ω (rad/s).

        The simulator clamps v to [−thrust1, thrust2] and ω to ±max_omega;
        inactive robots' rows are ignored (return 0 there).
        """


def robot_streams(rng: np.random.Generator, env: SearchEnv) -> list[np.random.Generator]:
    """One Generator per served robot, derived from ``rng`` and the robot's team index.

    Every process of a mission gets a Generator seeded the same way; drawing
    robot ``r``'s random numbers from ``default_rng([s, team_index[r]])`` (``s``
    one draw from ``rng``) makes a robot's decisions the same whether one
    process serves the whole team or one process serves each robot.
    """
    s = int(rng.integers(0, 2**63 - 1))
    return [np.random.default_rng([s, int(i)]) for i in env.team_index]


def draw(streams: list[np.random.Generator], n_worlds: int, fn: str, *args: float) -> np.ndarray:
    """(W, R) draws of ``Generator.<fn>(*args, size=W)`` from each robot's stream."""
    out = np.empty((n_worlds, len(streams)))
    for r, g in enumerate(streams):
        out[:, r] = getattr(g, fn)(*args, size=n_worlds)
    return out


class Detection(NamedTuple):
    """One source a detector decided it has found (to publish on ``/sources/reported``)."""

    world: int  # w index in the batch
    robot: int  # r index among the served robots
    x: float  # m, map frame
    y: float  # m
    position_std: float  # m, 1-σ uncertainty of (x, y)
    concentration: float  # the reading that triggered it


class SourceDetector(abc.ABC):
    """Decides from one robot's own readings and pose estimate that it is at a source.

    Batched like :class:`SearchStrategy`; :meth:`update` is called once per tick
    with the same observation the strategy gets and returns the new detections.
    """

    @abc.abstractmethod
    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """Start a mission."""

    @abc.abstractmethod
    def update(self, obs: SearchObs) -> list[Detection]:
        """New detections of this tick (usually none)."""
