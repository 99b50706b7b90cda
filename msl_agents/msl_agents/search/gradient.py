"""Hill climbing with a sweep fallback (thesis §2.2; Rozas et al. 1991 style gradient ascent).

Each robot estimates the local concentration gradient from its own ray fan
(least squares over the rays, :func:`msl_agents.search.motion.gradient_estimate`)
and climbs it at thrust 1 while the estimate is significant (``snr_min``
standard errors) and the centre reading is above the noise floor. Hill
climbing alone stops at the first peak (§2.2), so:

* a gradient that points at an already reported or confirmed source within
  ``known_radius`` m is that source's plume and is ignored;
* a climb that gains nothing for ``patience_s`` marks the robot's position as
  a local peak it will not climb to again (``taboo_radius`` m, per robot);
* without a usable gradient the robot sweeps: the lawnmower
  (:class:`msl_agents.search.lawnmower.LawnmowerStrategy`) resumes its lanes
  from wherever the climb left it.

:class:`Climber` is the climbing half, reused by the frontier strategy.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from msl_agents.search.base import SearchEnv, SearchObs, SearchStrategy
from msl_agents.search.lawnmower import LawnmowerStrategy
from msl_agents.search.motion import (
    MapAvoider,
    goto_command,
    gradient_estimate,
    heading_command,
    near_known,
    points_at_known,
)


class Climber:
    """Gradient ascent from the ray fan with plume and local-peak taboos (batched (W, R))."""

    def __init__(self, env: SearchEnv, snr_min: float = 4.0, floor_sigma: float = 5.0,
                 known_radius: float = 10.0, patience_s: float = 12.0,
                 taboo_radius: float = 3.0, taboo_slots: int = 16) -> None:
        self.env = env
        self.snr_min, self.known_radius = snr_min, known_radius
        self.floor = floor_sigma * max(env.rays.noise_std, 1e-3)
        self.patience_s, self.taboo_radius = patience_s, taboo_radius
        W, R = env.n_worlds, env.n_robots
        self.taboo = np.full((W, R, taboo_slots, 2), np.nan)
        self._slot = np.zeros((W, R), dtype=np.int64)
        self.climbing = np.zeros((W, R), dtype=bool)
        self.best = np.full((W, R), -np.inf)
        self.since = np.zeros((W, R))
        self.idle = np.zeros((W, R))
        self.avoid = MapAvoider.from_env(env)

    def heading(self, obs: SearchObs) -> tuple[np.ndarray, np.ndarray]:
        """(climb (W, R) bool, heading (W, R) rad): who climbs this tick, and where to.

        A climb starts at ``snr_min`` and continues down to ``snr_min / 2``
        (hysteresis). The patience clock runs while climbing and is reset by a
        gain of two noise stds or by ``patience_s`` without climbing.
        """
        xy, yaw = obs.pose[..., :2], obs.pose[..., 2]
        grad, snr = obs.gradient if obs.gradient is not None else \
            gradient_estimate(obs.rays, obs.center, yaw, self.env.rays)
        c = np.where(np.isfinite(obs.center), obs.center, -np.inf)
        need = np.where(self.climbing, 0.5 * self.snr_min, self.snr_min)
        ok = (snr >= need) & (c >= self.floor) & obs.active
        ok &= ~points_at_known(xy, grad, obs.known_sources, self.known_radius)
        ok &= ~near_known(xy, obs.known_sources, 2.0)
        W, R = yaw.shape
        if np.count_nonzero(self._slot):  # no taboo yet: all NaN, nothing is near one
            ok &= ~near_known(xy.reshape(W * R, 1, 2), self.taboo.reshape(W * R, -1, 2),
                              self.taboo_radius).reshape(W, R)
        dt = self.env.limits.dt
        self.idle = np.where(ok, 0.0, self.idle + dt)
        fresh = self.idle > self.patience_s  # long out of any climb: a new episode
        if np.count_nonzero(fresh):
            self.best = np.where(fresh, -np.inf, self.best)
            self.since = np.where(fresh, 0.0, self.since)
        gain = ok & (c > self.best + 2.0 * max(self.env.rays.noise_std, 1e-6))
        self.best = np.where(gain, c, self.best)
        self.since = np.where(gain, 0.0, np.where(ok, self.since + dt, self.since))
        stuck = ok & (self.since > self.patience_s)
        if np.count_nonzero(stuck):  # a local peak nobody reported: remember it and move on
            w, r = np.nonzero(stuck)
            self.taboo[w, r, self._slot[w, r] % self.taboo.shape[2]] = xy[w, r]
            self._slot[w, r] += 1
            self.since[w, r] = 0.0
            ok &= ~stuck
        self.climbing = ok
        return ok, np.arctan2(grad[..., 1], grad[..., 0])

    def command(self, obs: SearchObs, climb: np.ndarray, heading: np.ndarray) -> np.ndarray:
        """(W, R, 2) climbing commands at thrust 1 (obstacles bend the heading)."""
        yaw = obs.pose[..., 2]
        h = self.avoid.steer(obs.pose[..., :2], heading)
        return heading_command(yaw, h, self.env.limits.thrust1, self.env.limits)


class GradientStrategy(SearchStrategy):
    """Hill climbing with a lawnmower sweep fallback (see the module docstring)."""

    name: ClassVar[str] = "gradient"
    team_coupled: ClassVar[bool] = False
    uses_gradient: ClassVar[bool] = True

    def __init__(self, snr_min: float = 4.0, known_radius: float = 10.0,
                 patience_s: float = 12.0, spacing: float | None = None) -> None:
        """``snr_min`` gradient significance, ``known_radius`` m of ignored plumes around
        known sources, ``patience_s`` s without gain before a peak is abandoned,
        ``spacing`` m between the fallback sweep's lanes (default 2 · ray length)."""
        self.snr_min, self.known_radius, self.patience_s = snr_min, known_radius, patience_s
        self.sweep = LawnmowerStrategy(spacing=spacing)

    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """Reset the sweep and the climber (deterministic: ``rng`` is not used)."""
        self.env = env
        self.sweep.reset(env, rng)
        self.climber = Climber(env, self.snr_min, known_radius=self.known_radius,
                               patience_s=self.patience_s)

    def act(self, obs: SearchObs) -> np.ndarray:
        """(W, R, 2) commands: climb where the gradient is usable, else sweep."""
        climb, heading = self.climber.heading(obs)
        target = self.sweep.targets(obs, hold=climb)
        cmd = goto_command(obs.pose, target, self.env.limits.thrust2, self.env.limits)
        if np.count_nonzero(climb):
            cmd = np.where(climb[..., None], self.climber.command(obs, climb, heading), cmd)
        return np.where(obs.active[..., None], cmd, 0.0)
