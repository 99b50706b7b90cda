"""Lawnmower (boustrophedon) sweep, split among the team (pure numpy, batched).

The lanes are :func:`msl_runtime.waypoints.lawnmower_waypoints` (east-west
lanes one ``spacing`` apart, default the sensor swath 2 · ray length; every
free run of a lane contributes its two ends); robot ``team_index`` sweeps
every ``team_size``-th lane (the team advances side by side) starting from
the end of its lane list nearest to its start. Each waypoint is reached by
descending a shortest-path distance field on the known map
(:class:`msl_agents.search.nav.NavGrid`), so walls, other robots and
currents do not stop it: a robot pushed off its route continues from where
it is. A waypoint not reached within ``stuck_s`` of no progress is skipped.
When the list is done the sweep restarts in reverse. Drives at thrust 2.

No randomness, no gradient use: this is the coverage baseline every other
strategy is normalised by.
"""

from __future__ import annotations

from typing import ClassVar, NamedTuple

import numpy as np

from msl_agents.search.base import SearchEnv, SearchObs, SearchStrategy
from msl_agents.search.maps import MapStack
from msl_agents.search.motion import goto_command
from msl_agents.search.nav import NavGrid, make_nav
from msl_runtime.grid import GridMap
from msl_runtime.waypoints import lawnmower_waypoints


class SweepPlan:
    """Per-robot waypoint lists with their distance fields on one map.

    Padded to the longest list K: ``xy`` (R, K, 2) waypoints in m, ``count`` (R,)
    real waypoints per robot, ``dist`` (R, K, N + 1) path lengths in m to each
    waypoint (float32, :meth:`NavGrid.fields`). ``grid`` is the map (default
    ``env.grid``), ``nav`` its navigation grid, ``start`` (R, 2) m the robots'
    first pose estimates that order each list.
    """

    def __init__(self, nav: NavGrid, env: SearchEnv, spacing: float, start: np.ndarray,
                 grid: GridMap | None = None) -> None:
        g = env.grid if grid is None else grid
        lists = []
        for r in range(env.n_robots):
            size = max(env.team_size, 1)
            wp = lawnmower_waypoints(np.asarray(g.grid), g.resolution, spacing,
                                     env.team_index[r] % size, size)
            if wp.shape[0] == 0:  # more robots than lanes: sweep the whole map
                wp = lawnmower_waypoints(np.asarray(g.grid), g.resolution, spacing)
            wp = wp + np.array([g.origin_x, g.origin_y])
            cells = nav.cell_index(wp)
            wp, cells = wp[cells >= 0], cells[cells >= 0]
            d = nav.fields(cells)
            s = int(nav.cell_index(start[r]))
            if wp.shape[0] and s >= 0 and np.isfinite(d[-1, s]) and d[-1, s] < d[0, s]:
                wp, d = wp[::-1], d[::-1]
            lists.append((wp, d))
        R, K = env.n_robots, max(1, max(w.shape[0] for w, _ in lists))
        self.count = np.array([w.shape[0] for w, _ in lists], dtype=np.int64)
        self.xy = np.zeros((R, K, 2))
        self.dist = np.full((R, K, nav.n + 1), np.inf, dtype=np.float32)
        for r, (wp, d) in enumerate(lists):
            k = wp.shape[0]
            self.xy[r, :k], self.dist[r, :k] = wp, d
            self.xy[r, k:] = start[r]


class _SweepTables(NamedTuple):
    """The sweep plans of every map, flat over (map, robot) rows.

    ``row`` (W, R) (or (1, R) with one map) the row of each world's robot in
    ``xy`` (M·R, K, 2), ``count`` (M·R,) and ``dist`` (M·R, K, N + 1) (N: the
    largest map's cell count; inf past a smaller map's cells).
    """

    row: np.ndarray
    xy: np.ndarray
    count: np.ndarray
    dist: np.ndarray


class LawnmowerStrategy(SearchStrategy):
    """Boustrophedon sweep with lanes split among the team (see the module docstring)."""

    name: ClassVar[str] = "lawnmower"
    team_coupled: ClassVar[bool] = False

    def __init__(self, spacing: float | None = None, tolerance: float = 0.6,
                 stuck_s: float = 8.0, speed: float | None = None) -> None:
        """``spacing`` m between lanes (default 2 · ray length), ``tolerance`` m to reach a
        waypoint, ``stuck_s`` s without progress before a waypoint is skipped, ``speed``
        m/s (default thrust 2)."""
        self.spacing = spacing
        self.tolerance = tolerance
        self.stuck_s = stuck_s
        self.speed = speed

    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """Remember the map(s); the sweep plans are built on the first observation, one
        per distinct map (the lanes are ordered from each robot's first pose estimate in
        the first world using that map)."""
        self.env = env
        self.maps = MapStack.from_env(env)
        self.nav = make_nav(self.maps)
        self._spacing = self.spacing or 2.0 * env.rays.length
        self._speed = self.speed or env.limits.thrust2
        #: world 0's map's plan (the one plan of a single-map batch); every map's: plans
        self.plan: SweepPlan | None = None
        self.plans: list[SweepPlan] = []
        self._tab: _SweepTables | None = None
        W, R = env.n_worlds, env.n_robots
        self.index = np.zeros((W, R), dtype=np.int64)
        self.best = np.full((W, R), np.inf)
        self.since = np.zeros((W, R))
        self.forward = np.ones((W, R), dtype=bool)
        self._r = np.arange(R)[None, :]

    def targets(self, obs: SearchObs, hold: np.ndarray | None = None) -> np.ndarray:
        """(W, R, 2) the point each robot drives to this tick (advancing its waypoint).

        Robots in ``hold`` (W, R) bool (busy elsewhere, e.g. climbing a gradient)
        keep their waypoint and restart its progress watch when they come back.
        """
        if self._tab is None:
            self._plan(obs)
        plan = self._tab
        r = plan.row
        xy = obs.pose[..., :2]
        cell = self.nav.cell_index(xy)
        safe = np.where(cell >= 0, cell, 0)
        count = plan.count[r]  # (1 or W, R)
        k = np.maximum(count, 1)
        idx = np.where(self.forward, self.index, k - 1 - self.index)
        goal = plan.xy[r, idx]
        dist_goal = np.hypot(goal[..., 0] - xy[..., 0], goal[..., 1] - xy[..., 1])
        path = np.where(cell >= 0, plan.dist[r, idx, safe], dist_goal)
        progress = path < self.best - 0.05
        self.best = np.where(progress, path, self.best)
        self.since = np.where(progress, 0.0, self.since + self.env.limits.dt)
        if hold is not None:
            self.best = np.where(hold, np.inf, self.best)
            self.since = np.where(hold, 0.0, self.since)
        done = (dist_goal < self.tolerance) | ~np.isfinite(path) | (self.since > self.stuck_s)
        done &= obs.active & (count > 0)
        if hold is not None:
            done &= ~hold
        if np.count_nonzero(done):
            self.index = np.where(done, self.index + 1, self.index)
            wrap = self.index >= k
            self.forward = np.where(wrap, ~self.forward, self.forward)
            self.index = np.where(wrap, 0, self.index)
            self.best = np.where(done, np.inf, self.best)
            self.since = np.where(done, 0.0, self.since)
            idx = np.where(self.forward, self.index, k - 1 - self.index)
            goal = plan.xy[r, idx]
        nav = self.nav
        field = plan.dist[r[..., None], idx[..., None], nav.neighbours(safe)]  # (W, R, 8)
        nc = nav.next_cell(safe, field, plan.dist[r, idx, safe])
        return nav.steer_target(cell, nc, goal)

    def _plan(self, obs: SearchObs) -> None:
        """Plan every distinct map's sweep from the first observation."""
        st, R = self.maps, self.env.n_robots
        for m in range(st.n_maps):
            w = st.first_world(m)
            nav = self.nav.for_world(w)
            self.plans.append(SweepPlan(nav, self.env, self._spacing, obs.pose[w, :, :2],
                                        st.maps[m]))
        self.plan = self.plans[int(st.world_map[0])]
        if st.single:
            p = self.plan
            self._tab = _SweepTables(self._r, p.xy, p.count, p.dist)
            return
        M, K = st.n_maps, max(p.xy.shape[1] for p in self.plans)
        xy = np.zeros((M, R, K, 2))
        dist = np.full((M, R, K, self.nav.n + 1), np.inf, dtype=np.float32)
        for m, p in enumerate(self.plans):
            k = p.xy.shape[1]
            xy[m, :, :k] = p.xy
            xy[m, :, k:] = p.xy[:, -1:]  # never read (index < count), kept finite
            dist[m, :, :k, : p.dist.shape[2]] = p.dist
        row = st.world_map[:, None] * R + self._r  # (W, R)
        self._tab = _SweepTables(row, xy.reshape(M * R, K, 2),
                                 np.concatenate([p.count for p in self.plans]),
                                 dist.reshape(M * R, K, -1))

    def act(self, obs: SearchObs) -> np.ndarray:
        """(W, R, 2) commands: drive towards the next routed point of the sweep."""
        cmd = goto_command(obs.pose, self.targets(obs), self._speed, self.env.limits)
        return np.where(obs.active[..., None], cmd, 0.0)
