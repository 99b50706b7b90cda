"""Glowworm swarm optimisation robots (thesis §2.3.1; Krishnanand & Ghose 2005, 2009).

Each search robot is a glowworm carrying luciferin ℓ, updated every
``period_s`` from its own reading J (the centre concentration):

    ℓ ← (1 − ρ)·ℓ + γ·J                                  (ρ = 0.4, γ = 0.6)

Its neighbours are the team-mates within its decision radius r_d that glow
brighter; it moves towards one of them chosen with probability ∝ (ℓ_j − ℓ_i),
and adapts the radius towards ``n_t`` neighbours,

    r_d ← min(r_s, max(0, r_d + β·(n_t − |N|)))           (β = 0.08, n_t = 5)

with the sensing range r_s = ``sense_range`` m (the constants are the
papers'). The local decision domain is what splits a swarm among several
peaks. A robot with no brighter neighbour climbs its own ray-fan gradient
when that is significant (Krishnanand & Ghose's robots use a local search
there) and otherwise explores by a random walk with mutual repulsion. It
uses team-mates' poses and luciferin: ``team_coupled = True``. To move on
after a find, readings within ``known_radius`` m of a known source count as
J = 0. With the 2-4 robots of the benchmark worlds GSO has few neighbours;
it was designed for swarms of tens to hundreds (§2.3.1).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from msl_agents.search.base import SearchEnv, SearchObs, SearchStrategy, draw, robot_streams
from msl_agents.search.gradient import Climber
from msl_agents.search.motion import MapAvoider, heading_command
from msl_agents.search.pso import known_masked_fitness, repulsion


class GsoStrategy(SearchStrategy):
    """Glowworm swarm robots (see the module docstring)."""

    name: ClassVar[str] = "gso"
    team_coupled: ClassVar[bool] = True
    uses_gradient: ClassVar[bool] = True  # the Climber

    def __init__(self, period_s: float = 1.0, rho: float = 0.4, gamma: float = 0.6,
                 beta: float = 0.08, n_t: int = 5, sense_range: float = 12.0,
                 luciferin0: float = 5.0, known_radius: float = 5.0, spread: float = 6.0,
                 mean_run_s: float = 6.0) -> None:
        """See the module docstring for every parameter (times in s, lengths in m)."""
        self.period_s, self.rho, self.gamma, self.beta, self.n_t = period_s, rho, gamma, beta, n_t
        self.sense_range, self.luciferin0, self.known_radius = sense_range, luciferin0, known_radius
        self.spread, self.mean_run_s = spread, mean_run_s

    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """Per-robot streams; luciferin ℓ0 and r_d = r_s for every robot."""
        self.env = env
        self.streams = robot_streams(rng, env)
        W, R = env.n_worlds, env.n_robots
        self.luc = np.full((W, R), self.luciferin0)
        self.rd = np.full((W, R), self.sense_range)
        self.leader = np.full((W, R), -1, dtype=np.int64)
        self.clock = 0.0
        self.heading: np.ndarray | None = None
        self.run_left = np.zeros((W, R))
        self.climber = Climber(env)
        self.avoid = MapAvoider.from_env(env)

    def _update(self, obs: SearchObs) -> None:
        """Luciferin, neighbourhoods, leader choice and decision radius (one GSO step)."""
        xy, W, R = obs.pose[..., :2], obs.pose.shape[0], obs.pose.shape[1]
        J = known_masked_fitness(obs, self.known_radius)
        self.luc = (1.0 - self.rho) * self.luc + self.gamma * J
        d = np.hypot(xy[:, :, None, 0] - xy[:, None, :, 0], xy[:, :, None, 1] - xy[:, None, :, 1])
        brighter = self.luc[:, None, :] - self.luc[:, :, None]  # (W, i, j) ℓ_j − ℓ_i
        eps = 2.0 * self.gamma * max(self.env.rays.noise_std, 1e-6)  # above the noise
        nbr = (d < self.rd[..., None]) & (brighter > eps) & obs.active[:, None, :]
        p = np.where(nbr, brighter, 0.0)
        tot = p.sum(axis=-1, keepdims=True)
        cdf = np.cumsum(p / np.where(tot > 0, tot, 1.0), axis=-1)
        u = draw(self.streams, W, "random")  # (W, R), every robot every update
        pick = np.minimum((cdf < u[..., None]).sum(axis=-1), R - 1)
        self.leader = np.where(tot[..., 0] > 0, pick, -1)
        n = nbr.sum(axis=-1)
        self.rd = np.clip(self.rd + self.beta * (self.n_t - n), 0.0, self.sense_range)

    def _explore(self, obs: SearchObs) -> np.ndarray:
        yaw, W = obs.pose[..., 2], obs.pose.shape[0]
        ang = draw(self.streams, W, "uniform", -math.pi, math.pi)
        run = draw(self.streams, W, "exponential", self.mean_run_s)
        if self.heading is None:
            self.heading, self.run_left = yaw + ang, run
        self.run_left -= self.env.limits.dt
        new = self.run_left <= 0
        self.heading = np.where(new, yaw + ang, self.heading)
        self.run_left = np.where(new, run, self.run_left)
        hv = np.stack([np.cos(self.heading), np.sin(self.heading)], -1) + \
            repulsion(obs.pose[..., :2], self.spread)
        return np.arctan2(hv[..., 1], hv[..., 0])

    def act(self, obs: SearchObs) -> np.ndarray:
        """(W, R, 2) commands: follow the chosen brighter neighbour, else climb or explore."""
        yaw, xy, W = obs.pose[..., 2], obs.pose[..., :2], obs.pose.shape[0]
        if self.clock <= 1e-9:
            self._update(obs)
            self.clock = self.period_s
        self.clock -= self.env.limits.dt
        explore = self._explore(obs)
        climb, h_climb = self.climber.heading(obs)
        lead = self.leader >= 0
        lxy = xy[np.arange(W)[:, None], np.where(lead, self.leader, 0)]
        h_lead = np.arctan2(lxy[..., 1] - xy[..., 1], lxy[..., 0] - xy[..., 0])
        heading = np.where(lead, h_lead, np.where(climb, h_climb, explore))
        speed = np.where(lead | ~climb, self.env.limits.thrust2, self.env.limits.thrust1)
        steer = self.avoid.steer(xy, heading)
        self.heading = np.where(~lead & ~climb & (steer != heading), steer, self.heading)
        cmd = heading_command(yaw, steer, speed, self.env.limits)
        return np.where(obs.active[..., None], cmd, 0.0)
