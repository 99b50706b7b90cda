"""Random walk: straight runs in random directions (pure numpy, batched).

The null baseline of search (no gradient, no map): each robot drives at
thrust 2 along its heading; runs end after an exponentially distributed time
(mean ``mean_run_s``), and then the robot turns to a uniformly random new
heading. When the ray closest to the heading ends in an obstacle the run
ends early: the robot tumbles to a new random heading, bent to the nearest
clear one on the known map (:class:`msl_agents.search.motion.MapAvoider`). Random numbers come from
per-robot streams (:func:`msl_agents.search.base.robot_streams`).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from msl_agents.search.base import SearchEnv, SearchObs, SearchStrategy, draw, robot_streams
from msl_agents.search.motion import MapAvoider, heading_command


class RandomWalkStrategy(SearchStrategy):
    """Correlated random walk with exponential run lengths (see the module docstring)."""

    name: ClassVar[str] = "random_walk"
    team_coupled: ClassVar[bool] = False

    def __init__(self, mean_run_s: float = 6.0, speed: float | None = None) -> None:
        """``mean_run_s`` s mean run duration, ``speed`` m/s (default thrust 2)."""
        self.mean_run_s = mean_run_s
        self.speed = speed

    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """Per-robot streams; headings are drawn at the first observation."""
        self.env = env
        self.streams = robot_streams(rng, env)
        self._speed = self.speed or env.limits.thrust2
        self.avoid = MapAvoider.from_env(env)
        self.heading: np.ndarray | None = None
        self.left = np.zeros((env.n_worlds, env.n_robots))

    def act(self, obs: SearchObs) -> np.ndarray:
        """(W, R, 2) commands: keep the run's heading; new run when it ends or is blocked.

        Every robot draws a heading and a run time every tick (used or not), so
        its stream never depends on the other robots.
        """
        yaw, xy, W = obs.pose[..., 2], obs.pose[..., :2], obs.pose.shape[0]
        ang = draw(self.streams, W, "uniform", -math.pi, math.pi)
        run = draw(self.streams, W, "exponential", self.mean_run_s)
        if self.heading is None:
            self.heading, self.left = ang, run
        self.left -= self.env.limits.dt
        new = (self.left <= 0.0) | ~self.avoid.clear(xy, self.heading)
        if np.count_nonzero(new):
            self.heading = np.where(new, self.avoid.steer(xy, ang), self.heading)
            self.left = np.where(new, run, self.left)
        cmd = heading_command(yaw, self.heading, self._speed, self.env.limits)
        return np.where(obs.active[..., None], cmd, 0.0)
