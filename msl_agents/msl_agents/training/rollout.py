"""Team evaluation loop on the simulator's world model (offline tool; uses msl_sim).

:func:`run_teams` runs ``B`` independent teams of ``R`` search agents on
copies of one :class:`~msl_sim.world.World` in one
:class:`~msl_sim.batch.BatchSim` (the simulator node's physics and sensors):
every tick each robot senses, marks what it sees in its team's coverage map,
its detector looks for sources, its strategy answers with a command, and the
batch steps. Perfect localization: the pose estimate is the true pose.

Source reports are handled like the mission does, with the contract's lags
and without the MDP agent's travel: the first report within ``confirm_radius`` of a
true source confirms that source (the batch attenuates it ``CONFIRM_LAG_S``
after the report's stamp, §7.3). A report is *true* when it lies within
``confirm_radius`` of a source whose confirmation has not been applied yet
(so a teammate's duplicate inside the lag counts, as it would in the
mission; it is also counted in ``duplicates``); any other report is false.
Every report joins the team's
``known_sources`` ``REPORT_LAG_S`` after its stamp. Times to find a source are
the stamps of the true reports, so the times here are shorter than a
mission's by the MDP agent's drive to each report.

Training objectives (both to be *maximised*; NSGA-II minimises their
negatives). Our reading of eq. 5.1 and 5.2 (the thesis is vague and has
typos, see docs/agents.md):

* homing (eq. 5.1), ``f1 = Σ_i Σ_j K / (C_j + 1)``: i runs over the N ticks
  of the episode, j over the team's robots, and C_j is the distance (m) from
  robot j to the nearest source that has not been found yet, or 0 once every
  source is found (the thesis computes C from its distance-valued sensor
  field, Fig. 5.15; the simulator knows the true distance). We report
  ``f1 / (K·N·R)``, the mean of 1/(C + 1), in (0, 1]: K only scales.
* exploration (eq. 5.2), ``f2 = Σ_i Σ_j V_j``: V_j counts the cells robot j
  newly marks in the shared coverage map at tick i (its own cell and the cells
  under its ray ends: the thesis's "sensor values in visited cells", §5.2.3's
  count of explored cells). The sum over ticks and robots is the number of
  distinct cells the team marked; we report it as a fraction of the reachable
  free cells, in [0, 1].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from msl_agents.coverage import OBSTACLE, UNVISITED, mark_points, new_coverage
from msl_agents.search.base import (
    RaySpec,
    RobotLimits,
    SearchEnv,
    SearchObs,
    SearchStrategy,
    SourceDetector,
)
from msl_runtime.contract import CONFIRM_LAG_S, REPORT_LAG_S
from msl_sim.batch import BatchSim
from msl_sim.world import World

__all__ = ["RolloutResult", "make_env", "run_teams"]

_EPS = 1e-9


@dataclass
class RolloutResult:
    """Per-team results of :func:`run_teams` (arrays over the B teams)."""

    homing: np.ndarray  # (B,) mean 1/(C + 1), eq. 5.1 normalised
    exploration: np.ndarray  # (B,) fraction of reachable free cells marked, eq. 5.2 normalised
    found_t: np.ndarray  # (B, S) s, stamp of the first true report of each source (inf: never)
    reports: np.ndarray  # (B,) reports made
    true_reports: np.ndarray  # (B,) reports within confirm radius of an unconfirmed source
    duplicates: np.ndarray  # (B,) true reports of a source already reported (still unconfirmed)
    duration: float  # s simulated

    @property
    def all_found_t(self) -> np.ndarray:
        """(B,) s until every source was found (inf if not all were)."""
        return self.found_t.max(axis=1)

    @property
    def found_fraction(self) -> np.ndarray:
        """(B,) fraction of the sources found."""
        return np.isfinite(self.found_t).mean(axis=1)


def make_env(world: World, n_teams: int, n_robots: int) -> SearchEnv:
    """The :class:`SearchEnv` every strategy and detector of a rollout gets."""
    lim = RobotLimits(world.thrust1, world.thrust2, world.max_omega, world.dt, world.radius)
    rays = RaySpec(np.asarray(world.ray_angles), world.ray_length,
                   world.scenario.sensors.noise_std)
    return SearchEnv(world.grid_map, lim, rays, n_teams, n_robots, tuple(range(n_robots)),
                     n_robots)


def run_teams(
    world: World,
    strategy: SearchStrategy,
    detector: SourceDetector,
    n_teams: int,
    n_robots: int,
    n_ticks: int,
    rng: np.random.Generator,
    starts: np.ndarray | None = None,
    stop_when_done: bool = True,
    report_log: list[dict] | None = None,
) -> RolloutResult:
    """Run ``n_teams`` teams for ``n_ticks`` ticks (module doc).

    Args:
        world: the world all teams share (each in its own batch copy).
        strategy, detector: batched over (B = n_teams, R = n_robots); reset here.
        starts: ``(R, 3)`` or ``(B, R, 3)`` start poses; default the world's.
        stop_when_done: end early once every team has found every source.
        report_log: if given, one dict per report is appended (team, robot, t, x, y,
            nearest source, its distance, whether it was already found, true/false).
    """
    B, R = int(n_teams), int(n_robots)
    sim = BatchSim(world, n_worlds=B, n_robots=R, rng=rng)
    sim.reset(world.start_poses(R) if starts is None else starts)
    env = make_env(world, B, R)
    strategy.reset(env, rng)
    detector.reset(env, rng)
    mission = world.scenario.mission
    dt = world.dt
    S = world.n_sources
    src = np.asarray(world.source_xy)
    cov = np.broadcast_to(new_coverage(world.grid), (B, world.rows, world.cols)).copy()
    reach = world.reachable_mask
    n_reach = max(int(reach.sum()), 1)
    cov4 = cov[:, None]  # (B, 1, rows, cols): one map shared by the team
    found_t = np.full((B, S), np.inf)
    confirmed = np.zeros((B, S), dtype=bool)  # decided (a true report was made)
    pending: list[tuple[float, int, np.ndarray]] = []  # (stamp, team, xy) to confirm
    known = np.full((B, 8, 2), np.nan)
    n_known = np.zeros(B, dtype=np.int64)
    known_queue: list[tuple[float, int, np.ndarray]] = []
    reports = np.zeros(B, dtype=np.int64)
    true_rep = np.zeros(B, dtype=np.int64)
    duplicates = np.zeros(B, dtype=np.int64)
    homing = np.zeros(B)
    active = np.ones((B, R), dtype=bool)
    angles = np.asarray(world.ray_angles)
    ticks = 0
    for tick in range(int(n_ticks)):
        t = tick * dt
        # confirmations and report visibility due at this tick (contract lags)
        if pending:
            due = [p for p in pending if p[0] + CONFIRM_LAG_S <= t + _EPS]
            pending = [p for p in pending if p[0] + CONFIRM_LAG_S > t + _EPS]
            for _, w, xy in due:
                sim.confirm(w, xy)
        if known_queue:
            due = [q for q in known_queue if q[0] + REPORT_LAG_S <= t + _EPS]
            known_queue = [q for q in known_queue if q[0] + REPORT_LAG_S > t + _EPS]
            for _, w, xy in due:
                if n_known[w] == known.shape[1]:
                    known = np.concatenate([known, np.full((B, known.shape[1], 2), np.nan)], 1)
                known[w, n_known[w]] = xy
                n_known[w] += 1
        g = sim.sense_gradient()
        pose = sim.pose.copy()  # perfect localization
        ang = pose[..., 2:3] + angles
        ends = pose[..., None, :2] + world.ray_length * np.stack([np.cos(ang), np.sin(ang)], -1)
        seen = np.concatenate([pose[..., None, :2], ends], axis=2).reshape(B, -1, 2)
        mark_points(cov, seen, world.resolution)
        obs = SearchObs(t, pose, g.concentration, g.obstacle, g.center,
                        cov4, known[:, : max(int(n_known.max()), 0)], active)
        for det in detector.update(obs):
            w = det.world
            xy = np.array([det.x, det.y])
            reports[w] += 1
            known_queue.append((t, w, xy))
            d = np.hypot(src[:, 0] - xy[0], src[:, 1] - xy[1])
            near = d <= mission.confirm_radius
            cand = (~confirmed[w]) & near
            # true: within the radius of a source whose confirmation has not been applied
            # yet (a duplicate of a report still in the lag counts, as in the mission)
            hit = bool(cand.any())
            if not hit and bool(np.any(near & ~sim.confirmed[w])):
                true_rep[w] += 1
                duplicates[w] += 1
            if report_log is not None:
                j = int(np.argmin(d))
                report_log.append({"team": w, "robot": det.robot, "t": t, "x": det.x, "y": det.y,
                                   "nearest": j, "distance": float(d[j]),
                                   "already_found": bool(confirmed[w, j]),
                                   "true": hit or bool(np.any(near & ~sim.confirmed[w])),
                                   "peak": det.concentration})
            if hit:
                i = int(np.argmin(np.where(cand, d, np.inf)))
                confirmed[w, i] = True
                found_t[w, i] = t
                true_rep[w] += 1
                pending.append((t, w, xy))
        # homing: distance to the nearest source not found yet (0 when all are found)
        dxy = pose[:, :, None, :2] - src[None, None]
        dist = np.hypot(dxy[..., 0], dxy[..., 1])  # (B, R, S)
        dist = np.where(confirmed[:, None, :], np.inf, dist).min(axis=2)
        dist = np.where(np.isfinite(dist), dist, 0.0)
        homing += (1.0 / (dist + 1.0)).mean(axis=1)
        cmd = strategy.act(obs)
        sim.step(cmd)
        ticks += 1
        if stop_when_done and confirmed.all():
            break
    # teams that finished early keep the per-tick maximum for the remaining ticks
    homing = (homing + (int(n_ticks) - ticks)) / int(n_ticks)
    visited = (cov != UNVISITED) & (cov != OBSTACLE) & reach
    expl = visited.sum(axis=(1, 2)) / n_reach
    return RolloutResult(homing, expl, found_t, reports, true_rep, duplicates, ticks * dt)
