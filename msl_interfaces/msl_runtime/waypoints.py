"""Grid routing, boustrophedon waypoints and a waypoint follower (pure numpy, no rclpy).

Shared robot-side navigation helpers: the scripted driver and the lawnmower
search baseline (a boustrophedon sweep whose lanes are split among the team,
each leg routed on the grid with a shortest path so walls do not stop it),
and the localization benchmark's trajectories.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path


def lawnmower_waypoints(grid: np.ndarray, resolution: float, spacing: float,
                        lane_index: int = 0, n_lanes_groups: int = 1) -> np.ndarray:
    """Boustrophedon waypoints over the free cells of ``grid``.

    Args:
        grid: (rows, cols) bool, True = obstacle, row 0 southern-most.
        resolution: metres per cell.
        spacing: distance between lanes, metres (typically the sensor swath).
        lane_index, n_lanes_groups: take every ``n_lanes_groups``-th lane starting
            at ``lane_index`` (splits the sweep among a team).

    Returns:
        (K, 2) waypoints in metres: the two ends of every free run of each lane,
        alternating direction lane by lane.
    """
    rows, cols = grid.shape
    height = rows * resolution
    lanes_y = np.arange(spacing / 2.0, height, spacing)
    pts: list[tuple[float, float]] = []
    forward = True
    for k, y in enumerate(lanes_y):
        if k % n_lanes_groups != lane_index:
            continue
        r = min(int(y / resolution), rows - 1)
        free = ~grid[r]
        # free runs along the lane: starts/ends via diff of the padded mask
        d = np.diff(np.concatenate(([0], free.astype(np.int8), [0])))
        starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1
        segs = [((s + 0.5) * resolution, (e + 0.5) * resolution) for s, e in
                zip(starts, ends, strict=True)]
        if not forward:
            segs = [(b, a) for a, b in reversed(segs)]
        for a, b in segs:
            pts.append((a, y))
            if b != a:
                pts.append((b, y))
        if segs:
            forward = not forward
    return np.asarray(pts, dtype=float).reshape(-1, 2)


class GridRouter:
    """Shortest 8-connected paths on a grid (no corner cutting), for routing legs."""

    def __init__(self, grid: np.ndarray, resolution: float) -> None:
        self.grid = grid
        self.resolution = resolution
        rows, cols = grid.shape
        idx = np.arange(rows * cols).reshape(rows, cols)
        free = ~grid
        src, dst, w = [], [], []
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
            r0, r1 = max(0, -dr), rows - max(0, dr)
            c0, c1 = max(0, -dc), cols - max(0, dc)
            a = free[r0:r1, c0:c1] & free[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
            if dr and dc:  # diagonal: both orthogonal neighbours must be free too
                a &= free[r0 + dr:r1 + dr, c0:c1] & free[r0:r1, c0 + dc:c1 + dc]
            s = idx[r0:r1, c0:c1][a]
            t = idx[r0 + dr:r1 + dr, c0 + dc:c1 + dc][a]
            cost = math.hypot(dr, dc)
            src += [s, t]
            dst += [t, s]
            w += [np.full(s.size, cost)] * 2
        n = rows * cols
        self._graph = csr_matrix((np.concatenate(w), (np.concatenate(src), np.concatenate(dst))),
                                 shape=(n, n))

    def cell(self, xy: np.ndarray) -> tuple[int, int]:
        """(col, row) of a point in metres, clipped to the grid."""
        rows, cols = self.grid.shape
        c = int(np.clip(xy[0] // self.resolution, 0, cols - 1))
        r = int(np.clip(xy[1] // self.resolution, 0, rows - 1))
        return c, r

    def route(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray | None:
        """Cell-centre waypoints (K, 2) in metres from ``start`` to ``goal``; None if
        unreachable. The last point is ``goal`` itself."""
        rows, cols = self.grid.shape
        cs, rs = self.cell(start)
        cg, rg = self.cell(goal)
        s, g = rs * cols + cs, rg * cols + cg
        if self.grid[rg, cg]:
            return None
        _, pred = shortest_path(self._graph, directed=True, indices=s,
                                return_predecessors=True)
        if g != s and pred[g] < 0:
            return None
        path = [g]
        while path[-1] != s:
            path.append(int(pred[path[-1]]))
        path.reverse()
        cells = np.asarray(path[1:-1], dtype=int)
        pts = np.stack([(cells % cols + 0.5) * self.resolution,
                        (cells // cols + 0.5) * self.resolution], axis=1) if cells.size \
            else np.zeros((0, 2))
        return np.vstack([pts, np.asarray(goal, dtype=float)[None]])


@dataclass
class FollowerConfig:
    """Limits and gains of the waypoint follower."""

    speed: float = 0.5  # m/s cruise speed
    max_yaw_rate: float = 1.0  # rad/s
    tolerance: float = 0.3  # m, waypoint reached
    heading_gain: float = 2.0  # rad/s per rad of heading error
    stuck_ticks: int = 30  # ticks without progress before a recovery manoeuvre
    recovery_ticks: int = 12  # length of the back-up-and-turn manoeuvre
    max_retries: int = 3  # recoveries before the waypoint is skipped


@dataclass
class WaypointFollower:
    """Follows a list of waypoints, routing each leg around obstacles.

    Call :meth:`command` once per pose; it returns (v m/s, omega rad/s).
    """

    waypoints: np.ndarray
    router: GridRouter | None = None
    cfg: FollowerConfig = field(default_factory=FollowerConfig)
    loop: bool = False
    index: int = 0
    _route: np.ndarray | None = None
    _best_dist: float = math.inf
    _no_progress: int = 0
    _recover: int = 0
    _retries: int = 0
    _turn_sign: float = 1.0
    done: bool = False

    def _next_leg(self, xy: np.ndarray) -> None:
        while self.index < len(self.waypoints):
            goal = self.waypoints[self.index]
            route = self.router.route(xy, goal) if self.router else goal[None]
            if route is not None:
                self._route = route
                self._best_dist, self._no_progress = math.inf, 0
                return
            self.index += 1  # unreachable waypoint: skip it
            self._retries = 0
        if self.loop and len(self.waypoints):
            self.index = 0
            self._route = None
            return
        self.done = True

    def command(self, x: float, y: float, yaw: float) -> tuple[float, float]:
        """The (v, omega) command for a robot at (x, y, yaw) (m, m, rad)."""
        xy = np.array([x, y])
        if self.done:
            return 0.0, 0.0
        if self._recover > 0:  # blocked (another robot, most likely): back up and turn
            self._recover -= 1
            if self._recover == 0:
                self._route = None  # re-route from wherever we are now
            return -0.5 * self.cfg.speed, self._turn_sign * self.cfg.max_yaw_rate
        if self._route is None or len(self._route) == 0:
            self._next_leg(xy)
            if self.done or self._route is None:
                return 0.0, 0.0
        target = self._route[0]
        dist = float(np.hypot(*(target - xy)))
        if dist < self.cfg.tolerance:
            self._route = self._route[1:]
            if len(self._route) == 0:
                self.index += 1
                self._retries = 0
                self._route = None
            return self.command(x, y, yaw) if not self.done else (0.0, 0.0)
        if dist < self._best_dist - 1e-3:
            self._best_dist, self._no_progress = dist, 0
        else:
            self._no_progress += 1
            if self._no_progress > self.cfg.stuck_ticks:
                self._best_dist, self._no_progress = math.inf, 0
                self._retries += 1
                if self._retries > self.cfg.max_retries:  # give this waypoint up
                    self.index += 1
                    self._retries = 0
                    self._route = None
                    return 0.0, 0.0
                self._recover = self.cfg.recovery_ticks
                self._turn_sign = -self._turn_sign
                return 0.0, 0.0
        err = math.atan2(target[1] - y, target[0] - x) - yaw
        err = (err + math.pi) % (2 * math.pi) - math.pi
        w = max(-self.cfg.max_yaw_rate, min(self.cfg.max_yaw_rate, self.cfg.heading_gain * err))
        v = self.cfg.speed * max(0.0, math.cos(err)) if abs(err) < math.pi / 3 else 0.0
        v = min(v, dist / 0.2) if dist < 0.2 * self.cfg.speed else v
        return v, w
