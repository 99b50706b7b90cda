"""Biased random walk (BRW, thesis §2.3.4; Dhariwal, Sukhatme & Requicha 2004).

E. coli chemotaxis as run and tumble: a robot runs straight at thrust 2 for an
exponentially distributed time (mean ``mean_run_s``) and then tumbles (turns
to a uniformly random heading). The *bias*: while the centre concentration
has risen since the run began by more than ``k_sigma`` noise standard
deviations, run time elapses ``bias`` times slower, so runs up the gradient
last longer and the walk drifts towards sources. Near a source that is
already reported (within ``known_radius`` m) there is no bias, so the walk
moves on. Obstacles of the known map end a run early (a tumble).
No communication, no map: every robot is independent.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from msl_agents.search.base import SearchEnv, SearchObs, SearchStrategy, draw, robot_streams
from msl_agents.search.motion import MapAvoider, heading_command, near_known


class BiasedRandomWalkStrategy(SearchStrategy):
    """Run-and-tumble with runs lengthened up the gradient (see the module docstring)."""

    name: ClassVar[str] = "brw"
    team_coupled: ClassVar[bool] = False

    def __init__(self, mean_run_s: float = 4.0, bias: float = 4.0, k_sigma: float = 3.0,
                 known_radius: float = 4.0, speed: float | None = None) -> None:
        """``mean_run_s`` s unbiased mean run, ``bias`` slow-down of run time up the
        gradient, ``k_sigma`` rise (noise stds) that counts as up-gradient,
        ``known_radius`` m around reported sources without bias, ``speed`` m/s."""
        self.mean_run_s, self.bias, self.k_sigma = mean_run_s, bias, k_sigma
        self.known_radius = known_radius
        self.speed = speed

    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """Per-robot streams; the first run starts at the first observation."""
        self.env = env
        self.streams = robot_streams(rng, env)
        self._speed = self.speed or env.limits.thrust2
        W, R = env.n_worlds, env.n_robots
        self.avoid = MapAvoider.from_env(env)
        self.heading: np.ndarray | None = None
        self.left = np.zeros((W, R))
        self.c_start = np.zeros((W, R))

    def act(self, obs: SearchObs) -> np.ndarray:
        """(W, R, 2) commands: run, slower clock up the gradient, tumble when the run ends."""
        yaw, W = obs.pose[..., 2], obs.pose.shape[0]
        c = np.where(np.isfinite(obs.center), obs.center, 0.0)
        ang = draw(self.streams, W, "uniform", -math.pi, math.pi)  # every tick, every robot
        run = draw(self.streams, W, "exponential", self.mean_run_s)
        if self.heading is None:
            self.heading, self.left, self.c_start = yaw + ang, run, c.copy()
            return np.zeros((*yaw.shape, 2))
        up = (c - self.c_start) > self.k_sigma * max(self.env.rays.noise_std, 1e-6)
        up &= ~near_known(obs.pose[..., :2], obs.known_sources, self.known_radius)
        self.left -= np.where(up, self.env.limits.dt / self.bias, self.env.limits.dt)
        xy = obs.pose[..., :2]
        tumble = (self.left <= 0.0) | ~self.avoid.clear(xy, self.heading)
        if np.count_nonzero(tumble):
            self.heading = np.where(tumble, self.avoid.steer(xy, yaw + ang), self.heading)
            self.left = np.where(tumble, run, self.left)
            self.c_start = np.where(tumble, c, self.c_start)
        cmd = heading_command(yaw, self.heading, self._speed, self.env.limits)
        return np.where(obs.active[..., None], cmd, 0.0)
