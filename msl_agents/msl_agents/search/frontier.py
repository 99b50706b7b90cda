"""Frontier exploration with gradient homing (Yamauchi 1997, 1998; modern baseline).

Frontier-based exploration (B. Yamauchi, "A frontier-based approach for
autonomous exploration", CIRA 1997; "Frontier-based exploration using
multiple robots", Agents 1998): a *frontier* is an unvisited free cell next
to a visited one in the robot's copy of the shared coverage map
(:func:`msl_agents.search.nav.frontier_mask`); each robot drives to the
frontier cell it can reach most cheaply, along the shortest path on the
known map, and picks a new one when it gets there (or when the target is no
longer a frontier, or after ``replan_s``). As in Yamauchi (1998) robots share
only the map and decide independently, so the strategy is not team-coupled;
a deterministic dispersion term sends robot ``i`` of ``n`` preferably
towards the direction ``2π i / n`` (frontier cost × (1 + ``dispersion`` ·
(1 − cos Δθ) / 2)), so a team that starts together fans out.

Gradient homing: where the ray fan sees a significant gradient that does not
point at a known source, the robot climbs it
(:class:`msl_agents.search.gradient.Climber`) and exploration resumes after.
Shortest paths come from ``scipy.sparse.csgraph.dijkstra`` with a distance
limit first (``search_radius``), so a re-plan explores only the cells near
the robot unless no frontier is close.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from msl_agents.search.base import SearchEnv, SearchObs, SearchStrategy
from msl_agents.search.gradient import Climber
from msl_agents.search.motion import goto_command
from msl_agents.search.nav import angle_diff, frontier_mask, make_nav


class FrontierStrategy(SearchStrategy):
    """Nearest-frontier exploration with gradient homing (see the module docstring)."""

    name: ClassVar[str] = "frontier"
    team_coupled: ClassVar[bool] = False
    uses_gradient: ClassVar[bool] = True  # the Climber

    def __init__(self, search_radius: float = 8.0, reach: float = 0.8, replan_s: float = 6.0,
                 dispersion: float = 1.0, homing: bool = True, stall_s: float = 4.0,
                 ban_s: float = 30.0, min_distance: float = 2.5) -> None:
        """``search_radius`` m of the first, limited frontier search; ``reach`` m at which a
        target counts as reached; ``replan_s`` s before a target is re-chosen anyway;
        ``dispersion`` weight of the preferred-direction term; ``homing`` climbs gradients;
        ``stall_s`` s without progress before a target is banned for ``ban_s`` s;
        ``min_distance`` m, preferred least path length to a new target."""
        self.search_radius, self.reach, self.replan_s = search_radius, reach, replan_s
        self.dispersion, self.homing = dispersion, homing
        self.stall_s, self.ban_s, self.min_distance = stall_s, ban_s, min_distance

    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """Navigation graph(s) and empty targets (deterministic: ``rng`` is not used)."""
        self.env = env
        self.nav = make_nav(env.grid, env.n_worlds)
        W, R, N = env.n_worlds, env.n_robots, self.nav.n
        self.target = np.full((W, R), -1, dtype=np.int64)
        self.age = np.zeros((W, R))
        self.field = np.full((W, R, N + 1), np.inf, dtype=np.float32)
        self.best = np.full((W, R), np.inf)
        self.stall = np.zeros((W, R))
        self.banned = np.full((W, R, 8), -1, dtype=np.int64)
        self.ban_until = np.zeros((W, R, 8))
        self._ban_slot = np.zeros((W, R), dtype=np.int64)
        self.t = 0.0
        self.prefer = 2.0 * math.pi * np.array(env.team_index) / max(env.team_size, 1)
        self.climber = Climber(env) if self.homing else None

    def _choose(self, w: int, r: int, cell: int, frontier: np.ndarray) -> None:
        """New target for robot (w, r) at flat ``cell`` (of world ``w``'s map): the
        cheapest cell of ``frontier`` (rows, cols) bool."""
        nav = self.nav.for_world(w)
        ban = self.banned[w, r][self.ban_until[w, r] > self.t]
        f = np.setdiff1d(np.flatnonzero(self.nav.local_mask(frontier, w)), ban,
                         assume_unique=True)
        self.age[w, r] = 0.0
        self.best[w, r], self.stall[w, r] = np.inf, 0.0
        if cell < 0 or f.size == 0:
            self.target[w, r] = -1
            return
        for limit in (self.search_radius, np.inf):
            d = nav.distances(np.array([cell]), limit=limit)[0]
            reach = f[np.isfinite(d[f]) & (f != cell)]
            far = reach[d[reach] >= self.min_distance]
            if far.size:
                reach = far
            if reach.size:
                break
        if reach.size == 0:
            self.target[w, r] = -1
            return
        dx, dy = (nav.centres[reach] - nav.centres[cell]).T
        turn = angle_diff(np.arctan2(dy, dx), self.prefer[r])
        cost = d[reach] * (1.0 + self.dispersion * 0.5 * (1.0 - np.cos(turn)))
        goal = int(reach[np.argmin(cost)])
        self.target[w, r] = goal
        row = nav.fields(np.array([goal]), limit=float(d[goal]) + 3.0)[0]
        if row.size == self.field.shape[2]:
            self.field[w, r] = row
        else:  # a smaller map of a multi-map batch: the columns past its cells stay inf
            self.field[w, r, : row.size] = row
            self.field[w, r, row.size:] = np.inf

    def act(self, obs: SearchObs) -> np.ndarray:
        """(W, R, 2) commands: climb a usable gradient, else drive to the chosen frontier."""
        nav, W, R = self.nav, obs.pose.shape[0], obs.pose.shape[1]
        xy = obs.pose[..., :2]
        cell = nav.cell_index(xy)
        tgt = self.target
        tgt_xy = nav.centre(np.where(tgt >= 0, tgt, 0))
        still = tgt >= 0
        dist = np.hypot(*(tgt_xy - xy).transpose(2, 0, 1))
        near = dist < self.reach
        dt = self.env.limits.dt
        self.t += dt
        self.age += dt
        progress = dist < self.best - 0.1
        self.best = np.where(progress, dist, self.best)
        self.stall = np.where(progress, 0.0, self.stall + dt)
        stalled = (tgt >= 0) & (self.stall > self.stall_s)
        if np.count_nonzero(stalled):
            w, r = np.nonzero(stalled)
            k = self._ban_slot[w, r] % self.banned.shape[2]
            self.banned[w, r, k], self.ban_until[w, r, k] = tgt[w, r], self.t + self.ban_s
            self._ban_slot[w, r] += 1
        need = obs.active & (~still | near | stalled | (self.age > self.replan_s))
        if np.count_nonzero(need):  # the frontier only matters to robots choosing a target
            frontier = frontier_mask(obs.coverage)
            for w, r in zip(*np.nonzero(need), strict=True):
                self._choose(int(w), int(r), int(cell[w, r]), frontier[w, r])
        tgt = self.target
        safe_t, safe_c = np.where(tgt >= 0, tgt, 0), np.where(cell >= 0, cell, 0)
        wi, ri = np.arange(W)[:, None, None], np.arange(R)[None, :, None]
        nd = self.field[wi, ri, nav.neighbours(safe_c)]
        nc = nav.next_cell(safe_c, nd, self.field[wi[..., 0], ri[..., 0], safe_c])
        goal = np.where((tgt >= 0)[..., None], nav.centre(safe_t), xy)
        cmd = goto_command(obs.pose, nav.steer_target(cell, nc, goal), self.env.limits.thrust2,
                           self.env.limits)
        if self.climber is not None:
            climb, heading = self.climber.heading(obs)
            if np.count_nonzero(climb):
                cmd = np.where(climb[..., None], self.climber.command(obs, climb, heading), cmd)
        return np.where(obs.active[..., None], cmd, 0.0)
