"""The lawnmower baseline as a batched SearchStrategy, for the ENN's validation.

Today's scripted driver (``scripted-driver``, pattern ``lawnmower``): a
boustrophedon sweep over the free cells with lanes ``spacing`` apart, split
among the team (robot k takes every team_size-th lane starting at k), each
leg routed on the grid (:mod:`msl_runtime.waypoints`), looping when done.
Defaults are the driver's (0.5 m/s = thrust 1, 1.5 m lanes). One
:class:`~msl_runtime.waypoints.WaypointFollower` per (world, robot), so this
is a Python loop over W × R robots (fine for evaluation, not for training).
The benchmark engineer's strategy registry supersedes this module once it
lands on main.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from msl_agents.search.base import SearchEnv, SearchObs, SearchStrategy
from msl_agents.search.maps import MapStack
from msl_runtime.waypoints import FollowerConfig, GridRouter, WaypointFollower, lawnmower_waypoints

__all__ = ["LawnmowerStrategy"]


class LawnmowerStrategy(SearchStrategy):
    """Boustrophedon sweep split among the team (module doc)."""

    name: ClassVar[str] = "lawnmower"

    def __init__(self, spacing: float = 1.5, speed: float = 0.5, max_yaw_rate: float = 1.0,
                 tolerance: float = 0.3) -> None:
        self.spacing = spacing
        self.cfg = FollowerConfig(speed=speed, max_yaw_rate=max_yaw_rate, tolerance=tolerance)
        self.followers: list[list[WaypointFollower]] = []

    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """Plan every robot's lanes on the known map (world ``w``'s map when
        ``env.grid`` is a tuple of per-world maps)."""
        maps = MapStack.from_env(env)
        routers = [GridRouter(g.grid, g.resolution) for g in maps.maps]
        self.followers = []
        for w in range(env.n_worlds):
            m = int(maps.world_map[w])
            g, router = maps.maps[m], routers[m]
            row = []
            for r in range(env.n_robots):
                k = env.team_index[r] % env.team_size
                wps = lawnmower_waypoints(g.grid, g.resolution, self.spacing, k, env.team_size)
                row.append(WaypointFollower(wps, router, self.cfg, loop=True))
            self.followers.append(row)

    def act(self, obs: SearchObs) -> np.ndarray:
        """(W, R, 2) commands from each robot's follower."""
        w_, r_ = obs.pose.shape[:2]
        out = np.zeros((w_, r_, 2))
        for w in range(w_):
            for r in range(r_):
                if obs.active[w, r] and np.all(np.isfinite(obs.pose[w, r])):
                    x, y, yaw = obs.pose[w, r]
                    out[w, r] = self.followers[w][r].command(float(x), float(y), float(yaw))
        return out
