"""Particle-swarm robots (thesis §2.3.3, eqs. 2.2-2.3; Marques, Nunes & de Almeida 2006).

Every search robot is a particle whose fitness is its own centre reading.
Every ``period_s`` each robot updates its velocity (eq. 2.2, with the
inertia weight and acceleration constants of Clerc's constriction,
w = 0.729, c1 = c2 = 1.49 (Clerc & Kennedy 2002)):

    v ← w·v + c1·r1·(pbest − x) + c2·r2·(gbest − x),  r1, r2 ~ U(0, 1) per axis

and drives towards x + v·period (eq. 2.3) at |v| clamped to thrust 2.
``gbest`` is the best remembered position of any team-mate, so the robots
use each other's poses and readings: ``team_coupled = True`` (one process for
the team). Following Marques et al., the search has two phases: while no
team-mate has sensed anything above the noise floor (``floor_sigma`` noise
stds) the swarm explores — a random walk with mutual repulsion (robots
closer than ``spread`` m push apart); once someone has, it runs PSO.

Proceeding after a find (§2.3.3, the "collection" of a found source):
readings within ``known_radius`` m of a reported or confirmed source count
as zero fitness and memories there are forgotten, so the swarm leaves it;
remembered fitness also evaporates by ``decay`` per update, and a swarm
that converged (every robot within 2 m of gbest for ``converged_s``) taboos
gbest. Against stagnation, Kennedy & Eberhart's craziness gives a robot a
random velocity with probability ``craziness`` per update, and the gbest
robot searches locally up its own ray-fan gradient (GCPSO's local search,
van den Bergh & Engelbrecht 2002). Obstacles bend the heading
(:class:`msl_agents.search.motion.MapAvoider`).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from msl_agents.search.base import SearchEnv, SearchObs, SearchStrategy, draw, robot_streams
from msl_agents.search.gradient import Climber
from msl_agents.search.motion import MapAvoider, heading_command, near_known


def known_masked_fitness(obs: SearchObs, radius: float) -> np.ndarray:
    """(W, R) centre readings, 0 within ``radius`` of a known source (and NaN -> 0)."""
    c = np.where(np.isfinite(obs.center), obs.center, 0.0)
    return np.where(near_known(obs.pose[..., :2], obs.known_sources, radius), 0.0, c)


def repulsion(xy: np.ndarray, spread: float) -> np.ndarray:
    """(W, R, 2) unit-free push away from team-mates closer than ``spread`` m."""
    rel = xy[:, :, None, :] - xy[:, None, :, :]  # (W, R, R, 2) from j to i
    d = np.hypot(rel[..., 0], rel[..., 1])
    w = np.where((d > 1e-9) & (d < spread), (spread - d) / np.maximum(d, 1e-9), 0.0)
    return (rel * w[..., None]).sum(axis=2)


class PsoStrategy(SearchStrategy):
    """Particle-swarm robots with an exploration phase (see the module docstring)."""

    name: ClassVar[str] = "pso"
    team_coupled: ClassVar[bool] = True
    uses_gradient: ClassVar[bool] = True  # the Climber

    def __init__(self, period_s: float = 1.0, inertia: float = 0.729, c1: float = 1.49,
                 c2: float = 1.49, floor_sigma: float = 5.0, known_radius: float = 5.0,
                 decay: float = 0.98, spread: float = 6.0, mean_run_s: float = 6.0,
                 craziness: float = 0.1, converged_s: float = 10.0) -> None:
        """See the module docstring for every parameter (times in s, lengths in m)."""
        self.period_s, self.inertia, self.c1, self.c2 = period_s, inertia, c1, c2
        self.craziness, self.converged_s = craziness, converged_s
        self.floor_sigma, self.known_radius, self.decay = floor_sigma, known_radius, decay
        self.spread, self.mean_run_s = spread, mean_run_s

    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """Per-robot streams and empty memories; velocities start at rest."""
        self.env = env
        self.streams = robot_streams(rng, env)
        W, R = env.n_worlds, env.n_robots
        self.v = np.zeros((W, R, 2))
        self.pbest = np.full((W, R, 2), np.nan)
        self.pfit = np.zeros((W, R))
        self.goal = np.full((W, R, 2), np.nan)
        self.clock = 0.0
        self.started = False
        self.explore_heading: np.ndarray | None = None
        self.run_left = np.zeros((W, R))
        self.avoid = MapAvoider.from_env(env)
        self.climber = Climber(env)
        self.floor = self.floor_sigma * max(env.rays.noise_std, 1e-3)
        self.taboo = np.full((W, 0, 2), np.nan)  # converged best positions, per world
        self.still = np.zeros(W)

    def _update(self, obs: SearchObs) -> None:
        """One PSO step (eq. 2.2 / 2.3) for every robot."""
        xy, W = obs.pose[..., :2], obs.pose.shape[0]
        known = np.concatenate([obs.known_sources, self.taboo], axis=1)
        fit = known_masked_fitness(obs._replace(known_sources=known), self.known_radius)
        forget = near_known(np.nan_to_num(self.pbest, nan=-1e9), known, self.known_radius)
        self.pfit = np.where(forget, 0.0, self.pfit * self.decay)
        better = fit > self.pfit
        self.pfit = np.where(better, fit, self.pfit)
        self.pbest = np.where(better[..., None], xy, self.pbest)
        g = np.argmax(self.pfit, axis=1)  # (W,) best team-mate
        gbest = self.pbest[np.arange(W), g]  # (W, 2)
        r1 = np.stack([draw(self.streams, W, "random"), draw(self.streams, W, "random")], -1)
        r2 = np.stack([draw(self.streams, W, "random"), draw(self.streams, W, "random")], -1)
        pb = np.where(np.isfinite(self.pbest), self.pbest, xy)
        gb = np.where(np.isfinite(gbest), gbest, xy[:, 0])[:, None, :]
        v = self.inertia * self.v + self.c1 * r1 * (pb - xy) + self.c2 * r2 * (gb - xy)
        crazy = draw(self.streams, W, "random") < self.craziness  # Kennedy & Eberhart's
        ang = draw(self.streams, W, "uniform", -math.pi, math.pi)  # craziness operator
        vmax = self.env.limits.thrust2
        v = np.where(crazy[..., None], vmax * np.stack([np.cos(ang), np.sin(ang)], -1), v)
        self._converge(xy, gb[:, 0], obs.active)
        speed = np.hypot(v[..., 0], v[..., 1])
        self.v = v * np.minimum(1.0, vmax / np.maximum(speed, 1e-9))[..., None]
        self.swarming = (self.pfit.max(axis=1) >= self.floor)[:, None] & obs.active
        self.goal = xy + self.v * self.period_s

    def _converge(self, xy: np.ndarray, gbest: np.ndarray, active: np.ndarray) -> None:
        """A swarm that sat within 2 m of its gbest for ``converged_s`` has found what it
        can there: gbest becomes a taboo point (like a collected source) and memories reset."""
        d = np.hypot(xy[..., 0] - gbest[:, None, 0], xy[..., 1] - gbest[:, None, 1])
        close = np.all((d < 2.0) | ~active, axis=1) & np.isfinite(gbest[:, 0])
        self.still = np.where(close, self.still + self.period_s, 0.0)
        done = self.still >= self.converged_s
        if np.count_nonzero(done):
            add = np.where(done[:, None], gbest, np.nan)[:, None, :]
            self.taboo = np.concatenate([self.taboo, add], axis=1)
            self.pfit[done] = 0.0
            self.pbest[done] = np.nan
            self.still[done] = 0.0

    def _explore(self, obs: SearchObs) -> np.ndarray:
        """(W, R) exploration headings: random runs plus mutual repulsion."""
        yaw, W = obs.pose[..., 2], obs.pose.shape[0]
        ang = draw(self.streams, W, "uniform", -math.pi, math.pi)
        run = draw(self.streams, W, "exponential", self.mean_run_s)
        if self.explore_heading is None:
            self.explore_heading, self.run_left = yaw + ang, run
        self.run_left -= self.env.limits.dt
        new = self.run_left <= 0
        self.explore_heading = np.where(new, yaw + ang, self.explore_heading)
        self.run_left = np.where(new, run, self.run_left)
        push = repulsion(obs.pose[..., :2], self.spread)
        hv = np.stack([np.cos(self.explore_heading), np.sin(self.explore_heading)], -1) + push
        return np.arctan2(hv[..., 1], hv[..., 0])

    def act(self, obs: SearchObs) -> np.ndarray:
        """(W, R, 2) commands: PSO towards x + v·period, or exploration before any signal."""
        yaw, xy = obs.pose[..., 2], obs.pose[..., :2]
        if not self.started:  # random initial velocities (standard PSO initialisation)
            ang = draw(self.streams, obs.pose.shape[0], "uniform", -math.pi, math.pi)
            self.v = self.env.limits.thrust2 * np.stack([np.cos(ang), np.sin(ang)], -1)
            self.started = True
        if self.clock <= 1e-9:
            self._update(obs)
            self.clock = self.period_s
        self.clock -= self.env.limits.dt
        explore = self._explore(obs)
        d = self.goal - xy
        h_pso = np.arctan2(d[..., 1], d[..., 0])
        # == np.clip (the distance is >= +0 or NaN), without its call overhead
        sp_pso = np.minimum(np.maximum(np.hypot(d[..., 0], d[..., 1]) / self.period_s, 0.0),
                            self.env.limits.thrust2)
        heading = np.where(self.swarming, h_pso, explore)
        speed = np.where(self.swarming, sp_pso, self.env.limits.thrust2)
        # the gbest particle does not stagnate (GCPSO, van den Bergh & Engelbrecht 2002):
        # it searches locally, up its own ray-fan gradient where that is usable
        climb, h_climb = self.climber.heading(obs)
        best = np.arange(xy.shape[1])[None, :] == np.argmax(self.pfit, axis=1)[:, None]
        lead = best & climb & self.swarming
        heading = np.where(lead, h_climb, heading)
        speed = np.where(lead, self.env.limits.thrust1, speed)
        steer = self.avoid.steer(xy, heading)
        self.explore_heading = np.where(~self.swarming & (steer != heading), steer,
                                        self.explore_heading)
        cmd = heading_command(yaw, steer, speed, self.env.limits)
        return np.where(obs.active[..., None], cmd, 0.0)
