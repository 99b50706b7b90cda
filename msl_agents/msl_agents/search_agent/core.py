"""The search agent's core: one tick of strategy, detector and coverage copies (pure numpy).

The ROS node (:mod:`msl_agents.search_agent.node`) only converts messages and
calls this. Per released tick (stamp t, :mod:`msl_agents.search_agent.ticks`) it
does what the headless runner (:mod:`msl_agents.benchmark.runner`) does for the
same robots, in the same order, so a lockstep mission reproduces the runner:

1. every served robot's coverage copy merges the peer maps stamped
   ``<= t − COVERAGE_LAG_S`` and marks the robot's cell and the free cells its
   rays end in (from the pose *estimate*; rays that hit an obstacle mark nothing);
2. the known sources become those reported up to ``t − REPORT_LAG_S`` and
   confirmed up to ``t − CONFIRM_LAG_S`` (anyone's, own reports included);
3. the strategy acts and the detector runs on the same observation; the
   detections are reports stamped t;
4. each copy that changed is due for publication, at most every
   ``COVERAGE_PERIOD_S``.

Several robots (a team-coupled strategy) keep one copy each, as the runner
does; a robot's published copy reaches its siblings in the process directly
(their copy of it over DDS is a harmless duplicate: merging is idempotent).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from msl_agents.coverage import CoverageCopy
from msl_agents.search.base import (
    Detection,
    RaySpec,
    RobotLimits,
    SearchEnv,
    SearchObs,
    SearchStrategy,
    SourceDetector,
)
from msl_agents.search.lagged import Lagged
from msl_runtime import contract as C
from msl_runtime.grid import GridMap

__all__ = ["Reading", "SearchAgentCore", "StepResult"]

_EPS = 1e-9


class Reading(NamedTuple):
    """One robot's gradient reading (``GradientReading``), as arrays."""

    rays: np.ndarray  # (K,) concentration at the ray ends; NaN = obstacle / no value
    obstacle: np.ndarray  # (K,) bool
    center: float  # concentration at the robot (NaN if none)
    angles: np.ndarray  # (K,) rad, relative to the heading
    length: float  # m
    noise_std: float


class StepResult(NamedTuple):
    """What one tick produced."""

    cmd: np.ndarray  # (R, 2) v (m/s), ω (rad/s); 0 for robots that did not act
    detections: list[Detection]  # reports stamped with the tick (robot = served index)
    coverage: list[tuple[int, np.ndarray]]  # (robot index, (rows, cols) int8) to publish


class SearchAgentCore:
    """Strategy + detector + coverage copies for ``R`` served robots (W = 1).

    Args:
        grid: the known map (/map).
        strategy, detector: fresh instances (reset here).
        limits: the robots' motion limits.
        first: the first reading (gives the ray geometry and noise).
        team_index: (R,) team index of each served robot; team_size: search agents.
        strategy_rng, detector_rng: the Generators the strategy / detector draw from.
    """

    def __init__(self, grid: GridMap, strategy: SearchStrategy, detector: SourceDetector,
                 limits: RobotLimits, first: Reading, team_index: tuple[int, ...],
                 team_size: int, strategy_rng: np.random.Generator,
                 detector_rng: np.random.Generator) -> None:
        self.grid = grid
        self.n = len(team_index)
        self.k = len(first.angles)
        self.rays = RaySpec(np.asarray(first.angles, dtype=float), float(first.length),
                            float(first.noise_std))
        self.env = SearchEnv(grid, limits, self.rays, 1, self.n, tuple(team_index), team_size)
        self.strategy = strategy
        self.detector = detector
        strategy.reset(self.env, strategy_rng)
        detector.reset(self.env, detector_rng)
        self.copies = [CoverageCopy(grid.grid, grid.resolution, tuple(grid.origin))
                       for _ in range(self.n)]
        self.seen_reports: Lagged[tuple[float, float]] = Lagged(C.REPORT_LAG_S)
        self.seen_confirms: Lagged[tuple[float, float]] = Lagged(C.CONFIRM_LAG_S)
        self.known: list[tuple[float, float]] = []
        self.last_pose = np.full((self.n, 3), np.nan)
        self.last_t = -np.inf
        self.late_maps = 0  # peer maps that arrived after the tick they were due at
        self.late_events = 0  # reports / confirmations that arrived after their due tick

    # ------------------------------------------------------------ inputs between ticks
    def check_reading(self, reading: Reading) -> None:
        """Raise ValueError when a reading does not fit the ray geometry of the first one."""
        if len(reading.rays) != self.k or len(reading.obstacle) != self.k:
            raise ValueError(f"expected {self.k} rays, got {len(reading.rays)} values and "
                             f"{len(reading.obstacle)} obstacle flags")

    def receive_coverage(self, values: np.ndarray, stamp: float) -> bool:
        """A peer's coverage map stamped ``stamp`` s (all copies get it).

        Returns False when it came late (its merge tick was already handled: the
        merge then happens at the next tick, and the run is not reproducible).
        Raises ValueError for a wrong shape or cell values.
        """
        for c in self.copies:
            c.receive(values, stamp)
        late = stamp + C.COVERAGE_LAG_S < self.last_t - _EPS
        self.late_maps += int(late)
        return not late

    def receive_report(self, stamp: float, x: float, y: float) -> bool:
        """A report seen on /sources/reported (a peer's; own ones are added by :meth:`step`).

        Returns False when it came after the tick it was due at (``stamp + REPORT_LAG_S``):
        it then counts from the next tick and the run is not reproducible.
        """
        self.seen_reports.offer(stamp, (x, y))
        return self._on_time(stamp + C.REPORT_LAG_S)

    def receive_confirmation(self, stamp: float, x: float, y: float) -> bool:
        """A confirmation seen on /sources/confirmed; False when late (see receive_report)."""
        self.seen_confirms.offer(stamp, (x, y))
        return self._on_time(stamp + C.CONFIRM_LAG_S)

    def _on_time(self, due: float) -> bool:
        late = due < self.last_t - _EPS
        self.late_events += int(late)
        return not late

    # ------------------------------------------------------------ one tick
    def _known_sources(self, t: float) -> np.ndarray:
        for _, xy in self.seen_reports.due(t) + self.seen_confirms.due(t):
            self.known.append(xy)
        out = np.full((1, len(self.known), 2), np.nan)
        if self.known:
            out[0] = self.known
        return out

    def _mark_points(self, pose: np.ndarray, reading: Reading) -> np.ndarray:
        """(P, 2) points robot ``pose`` marks: its position and its non-obstacle ray ends."""
        ang = pose[2] + self.rays.angles
        ends = pose[:2] + self.rays.length * np.stack([np.cos(ang), np.sin(ang)], -1)
        return np.concatenate([pose[None, :2], ends[~np.asarray(reading.obstacle, bool)]])

    def step(self, t: float, readings: list[Reading | None],
             poses: list[np.ndarray | None]) -> StepResult:
        """Handle the tick stamped ``t`` s; robots with no reading or pose do not act."""
        n, k = self.n, self.k
        active = np.array([rd is not None and p is not None for rd, p in zip(readings, poses,
                                                                              strict=True)])
        rays = np.full((1, n, k), np.nan)
        obst = np.ones((1, n, k), dtype=bool)
        center = np.full((1, n), np.nan)
        for r in np.flatnonzero(active):
            rd, p = readings[r], np.asarray(poses[r], dtype=float)
            self.last_pose[r] = p
            rays[0, r] = rd.rays
            obst[0, r] = rd.obstacle
            center[0, r] = rd.center
        for r, c in enumerate(self.copies):
            c.step(t, self._mark_points(self.last_pose[r], readings[r]) if active[r] else None)
        known = self._known_sources(t)
        pose = np.where(np.isfinite(self.last_pose), self.last_pose, 0.0)[None]
        cov = np.stack([c.cov for c in self.copies])[None]
        obs = SearchObs(t, pose, rays, obst, center, cov, known, active[None])
        cmd = np.where(active[:, None], np.asarray(self.strategy.act(obs))[0], 0.0)
        dets = [d for d in self.detector.update(obs) if active[d.robot]]
        for d in dets:
            self.seen_reports.offer(t, (d.x, d.y))
        out: list[tuple[int, np.ndarray]] = []
        for r, c in enumerate(self.copies):
            m = c.publish_due(t)
            if m is not None:
                out.append((r, m))
        for r, m in out:  # siblings in this process get it directly
            for j, c in enumerate(self.copies):
                if j != r:
                    c.receive(m, t)
        self.last_t = t
        return StepResult(cmd, dets, out)
