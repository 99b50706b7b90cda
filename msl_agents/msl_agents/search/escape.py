"""A stall reflex for strategies whose commands are a fixed function of their inputs.

An evolved network (:class:`msl_agents.search.enn.EnnStrategy`) maps its inputs to a
command deterministically. When the commanded move is impossible — the robot is
pressed against a wall (the simulator aborts a move whose segment touches an
obstacle cell, §5.2.5), or a parked robot is in the way — nothing it senses
changes, so it asks for the same move again, for the rest of the mission. On
generated worlds nobody trained on this happened in corridors of ``maze`` and
``warehouse`` worlds (one robot stood still for 230 of 240 s).

:class:`StallEscape` watches each robot's own pose estimate (as a bumper or an
odometry watchdog would on a real robot): when over the last ``window_s`` the
robot was commanded at least ``min_command`` × thrust 1 on average but its
estimate moved less than ``min_progress`` of the commanded distance, it
overrides the strategy for ``escape_s``: it turns to a uniformly random heading
bent to the nearest clear one on the known map
(:class:`msl_agents.search.motion.MapAvoider`) and drives along it at thrust 1 —
the random walk's tumble. Then the strategy is in control again.

Random numbers come from per-robot streams, drawn only when that robot starts
an escape, so a robot's escapes are the same whether one process serves the
whole team or one process serves each robot. Pure numpy, batched (W, R).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from msl_agents.search.base import SearchEnv, robot_streams
from msl_agents.search.motion import MapAvoider, heading_command


class EscapeConfig(NamedTuple):
    """When a robot counts as stalled, and how it escapes."""

    window_s: float = 2.0  # s of history judged
    min_command: float = 0.5  # mean commanded |v| over the window, × thrust 1
    min_progress: float = 0.2  # displacement of the estimate / commanded distance
    escape_s: float = 3.0  # s of the escape run


class StallEscape:
    """See the module docstring. ``reset`` once per mission, ``filter`` once per tick."""

    def __init__(self, config: EscapeConfig | None = None) -> None:
        self.cfg = config or EscapeConfig()
        c = self.cfg
        if not (c.window_s > 0 and c.escape_s > 0 and c.min_command > 0
                and 0 < c.min_progress < 1):
            raise ValueError(f"invalid escape config {c}")

    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """Start a mission: empty history, per-robot streams from ``rng``."""
        self.env = env
        self.avoid = MapAvoider.from_env(env)
        self.streams = robot_streams(rng, env)
        dt = env.limits.dt
        self.n = max(1, round(self.cfg.window_s / dt))
        self.escape_ticks = max(1, round(self.cfg.escape_s / dt))
        W, R = env.n_worlds, env.n_robots
        self.xy = np.full((self.n, W, R, 2), np.nan)  # the estimates of the window
        self.dist = np.zeros((self.n, W, R))  # commanded |v| · dt of the window
        self.k = 0
        self.left = np.zeros((W, R), dtype=np.int64)  # escape ticks left
        self.heading = np.zeros((W, R))
        self.escapes = np.zeros((W, R), dtype=np.int64)  # escapes started (diagnostics)

    def filter(self, pose: np.ndarray, active: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        """(W, R, 2) the commands to send: ``cmd`` (W, R, 2) of the strategy, or the escape
        run for robots that stalled; ``pose`` (W, R, 3) this tick's estimates, ``active``
        (W, R) robots that act this tick (others keep their history and timers)."""
        lim = self.env.limits
        slot = self.k % self.n
        old = self.xy[slot]  # the estimate n ticks ago (NaN until the window is full)
        want = self.dist.sum(axis=0)
        moved = np.hypot(pose[..., 0] - old[..., 0], pose[..., 1] - old[..., 1])
        stalled = (active & (self.left == 0)
                   & (want >= self.cfg.min_command * lim.thrust1 * self.n * lim.dt)
                   & (moved < self.cfg.min_progress * want))  # NaN -> False
        out = np.array(cmd, dtype=float)
        if np.count_nonzero(stalled):
            W = pose.shape[0]
            for r in np.flatnonzero(stalled.any(axis=0)).tolist():
                ang = self.streams[r].uniform(-np.pi, np.pi, size=W)
                rows = np.flatnonzero(stalled[:, r])  # the worlds' maps: worlds=rows
                self.heading[rows, r] = self.avoid.steer(pose[rows, r, :2], ang[rows],
                                                         worlds=rows)
            self.left[stalled] = self.escape_ticks
            self.escapes[stalled] += 1
        esc = active & (self.left > 0)
        if np.count_nonzero(esc):
            run = heading_command(pose[..., 2], self.heading, lim.thrust1, lim)
            out = np.where(esc[..., None], run, out)
            self.left[esc] -= 1
            self.xy[:, esc] = np.nan  # judge the strategy afresh after the escape
            self.dist[:, esc] = 0.0
        upd = active & ~esc
        self.xy[slot][upd] = pose[..., :2][upd]
        self.dist[slot][upd] = np.abs(out[..., 0][upd]) * lim.dt
        self.k += 1
        return out
