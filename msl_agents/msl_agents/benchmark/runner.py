"""The headless mission runner: a whole mission in lockstep on ``msl_sim.batch.BatchSim``.

One batch is one :class:`~msl_sim.world.World` with ``W`` simulated worlds;
each *group* of worlds is driven by one search-strategy instance (so several
strategies can share one batch on the same world, or one strategy can run
many worlds). Per tick ``k`` (stamp ``t_k = k · dt``) it does what the ROS
graph does, in the simulator node's order of random draws:

1. ``sense_gradient()`` then ``sense_beacons()`` (the simulator publishes the
   readings stamped ``t_k``; concentrations pass through float32 as in
   ``GradientReading``, yaw through a quaternion as in the pose messages);
   the pose estimate is the ground truth (``perfect``) or the particle
   filter's (``pf``).
2. Search agents: merge peers' coverage copies stamped ``s <= t_k −
   COVERAGE_LAG_S``, mark their own cells, see the sources reported
   (confirmed) up to ``t_k − REPORT_LAG_S`` (``− CONFIRM_LAG_S``), act, run the
   detector (its detections are reports stamped ``t_k``), publish changed
   coverage copies at most every ``COVERAGE_PERIOD_S``.
3. The MDP agent of each world (:class:`msl_planner.agent_core.MdpAgentCore`)
   queues the reports stamped ``<= t_k − REPORT_LAG_S`` and answers the pose
   stamped ``t_k``; a confirmation is stamped ``t_k``.
4. The simulator closes the tick: the referee scores reports due at ``t_k``
   from their stamps, confirmations stamped ``<= t_k − CONFIRM_LAG_S``
   attenuate their source (``BatchSim.confirm``) and are scored from their
   stamps, then ``step`` draws the odometry noise, and the referee observes
   the new poses and decides termination.

A world that terminated stops (zero commands, nothing scored). With ``W = 1``
and the simulator Generator ``default_rng(seed)`` (:func:`run_mission`) the
draws are exactly the simulator node's, so the report reproduces the ROS
graph's. Worlds of a larger batch share one Generator: each is a valid
independent mission, reproducible by re-running the same batch.

*Multi-map batches.* ``scenario`` may also be a list of ``k`` scenarios (the
seeds of one generated family, say): every group then drives ``k`` worlds and
its world ``i`` is ``scenarios[i]`` — its own map, sources, beacons, current,
start poses, mission length and referee — so one strategy call per tick serves
``k`` maps (``msl_sim.batch.BatchSim`` with one World per world; the
strategies get one GridMap per world in ``SearchEnv.grid``). The scenarios
must share the team (robot names), dt, the robots' limits, the sensors and
the confirm radius. Maps of different sizes are padded to the largest with
obstacle cells at the top and right (origin (0, 0) everywhere), so the
coverage copies are ``(W, R, rows_p, cols_p)``. Particle-filter localization
needs one map per batch.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from msl_agents.search import registry
from msl_agents.search.base import (
    Detection,
    RaySpec,
    RobotLimits,
    SearchEnv,
    SearchObs,
    SearchStrategy,
    SourceDetector,
)
from msl_agents.search.detectors import DEFAULT as DEFAULT_DETECTOR
from msl_agents.search.detectors import make_detector
from msl_agents.search.lagged import TeamCoverage, stamp_s
from msl_agents.search.motion import gradient_estimate
from msl_planner.agent_core import AgentConfig, MdpAgentCore, Target
from msl_runtime import contract as C

#: Stream ids mixed with the mission seed for the agents' Generators
#: (``default_rng([seed, stream])``); the simulator uses ``default_rng(seed)``.
STRATEGY_STREAM = 1
DETECTOR_STREAM = 2


@dataclass
class Group:
    """One strategy instance and the worlds of the batch it drives."""

    name: str
    strategy: SearchStrategy
    worlds: np.ndarray  # (W_g,) world indices
    label: dict[str, Any] = field(default_factory=dict)  # extra report fields


def with_team(scenario: Any, n_search: int) -> Any:
    """The scenario with ``n_search`` search agents (same world, start and limits)."""
    return replace(scenario, robots=replace(scenario.robots, search_agents=int(n_search),
                                            starts=None))


def _yaw_via_quaternion(yaw: np.ndarray) -> np.ndarray:
    """The yaw a pose message carries (z = sin(yaw/2), w = cos(yaw/2) -> atan2), like
    msl_runtime.msgconv, element by element with ``math`` for bit-equality."""
    sin, cos, atan2 = math.sin, math.cos, math.atan2
    out = []
    for a in yaw.ravel().tolist():
        z, w = sin(a / 2.0), cos(a / 2.0)
        out.append(atan2(2.0 * (w * z), 1.0 - 2.0 * (z * z)))
    return np.array(out, dtype=yaw.dtype).reshape(yaw.shape)


class MissionBatch:
    """One batch of missions on one scenario (see the module docstring).

    Args:
        scenario: a validated :class:`msl_sim.scenario.Scenario`, or a list of ``k``
            of them (a multi-map batch: every group has ``k`` worlds, world ``i`` of a
            group is ``scenario[i]``; see the module docstring).
        groups: ``(strategy name, number of worlds, constructor kwargs)`` per group.
        seed: mission seed: the simulator Generator is ``default_rng(seed)``, the
            agents' ``default_rng([seed, stream])``.
        localization: ``perfect`` (pose = ground truth) or ``pf`` (particle filters).
        detector: name for :func:`msl_agents.search.detectors.make_detector`, or a
            callable returning a fresh :class:`SourceDetector` (one per group).
        max_ticks: stop after this many ticks (0: the scenario's max_time).
        mdp_order: the MDP agent's serving order, ``fifo`` (default, §7.2) or
            ``nearest`` (its ``order`` parameter).
    """

    def __init__(self, scenario: Any, groups: list[tuple[str, int, dict]], seed: int,
                 localization: str = "perfect", detector: str | Any = DEFAULT_DETECTOR,
                 max_ticks: int = 0, mdp_order: str = "fifo") -> None:
        from msl_sim.batch import BatchSim
        from msl_sim.lockstep import StampedEvents
        from msl_sim.referee import Referee
        from msl_sim.world import World

        if localization not in ("perfect", "pf"):
            raise ValueError(f"localization must be 'perfect' or 'pf', got {localization!r}")
        multi = isinstance(scenario, list | tuple)
        scns = list(scenario) if multi else [scenario]
        if not scns:
            raise ValueError("need at least one scenario")
        self.multimap = multi
        self.scn = scns[0]  # the shared parameters (team, dt, limits, sensors)
        self.seed = int(seed)
        self.localization = localization
        self.mdp_order = mdp_order
        self.W = sum(n for _, n, _ in groups)
        if multi:
            _check_compatible(scns)
            if any(n != len(scns) for _, n, _ in groups):
                raise ValueError(f"a multi-map batch of {len(scns)} scenarios needs "
                                 f"{len(scns)} worlds in every group, got "
                                 f"{[n for _, n, _ in groups]}")
            if localization == "pf":
                raise ValueError("particle-filter localization needs one map per batch")
            distinct = [World(s) for s in scns]
            #: The scenario and World of every world of the batch (group-major order).
            self.scns = scns * len(groups)
            self.worlds = distinct * len(groups)
            self.world = distinct[0]
        else:
            self.world = World(scenario)
            self.scns, self.worlds = [scenario] * self.W, [self.world] * self.W
        self.names = self.scn.robot_names()
        self.n_search = self.scn.robots.search_agents
        self.mdp = self.scn.robots.mdp_agent
        self.R = len(self.names)
        self.sim = BatchSim(self.worlds if multi else self.world, self.W, self.R,
                            np.random.default_rng(self.seed))
        self.dt = self.scn.mission.dt
        self.max_ticks = int(max_ticks)
        self.referees = [Referee(wd, list(self.names), s.mission.confirm_radius,
                                 s.mission.coverage_goal, s.mission.max_time)
                         for s, wd in zip(self.scns, self.worlds, strict=True)]
        #: (W, rows_p, cols_p) obstacle grids padded to the largest map (multi-map only)
        self._obstacles = self.sim.stack.grids[self.sim.stack.map_index] if multi else None
        self.env = self._env()
        self.groups = self._groups(groups, detector)
        self.cov = TeamCoverage(self._obstacles if multi else self.world.grid, self.W,
                                self.n_search, C.COVERAGE_LAG_S, C.COVERAGE_PERIOD_S)
        Q = StampedEvents
        self.reports: Q[tuple[int, Detection]] = Q(C.REPORT_LAG_S)  # the simulator's
        self.poses: Q[tuple] = Q(C.REPORT_LAG_S)  # pose estimates, scored once due (as msl-sim)
        self.mdp_inbox: Q[tuple[int, Detection]] = Q(C.REPORT_LAG_S)  # the MDP agents'
        self.seen_reports: Q[tuple[int, float, float]] = Q(C.REPORT_LAG_S)  # search agents'
        self.decisions: Q[tuple[int, str, float, float]] = Q(C.CONFIRM_LAG_S)  # the sim's
        self.seen_confirms: Q[tuple[int, float, float]] = Q(C.CONFIRM_LAG_S)  # search agents'

        self.known: list[list[tuple[float, float]]] = [[] for _ in range(self.W)]
        self.declared: list[list[tuple[float, float, float, str]]] = [[] for _ in range(self.W)]
        self.cores = [self._mdp_core(w) for w in range(self.W)] if self.mdp else []
        self._verifying = hasattr(MdpAgentCore, "receive_report")
        self._new_reports: list[tuple[float, tuple[int, Detection]]] = []
        self._ray_angles32 = np.asarray(self.world.ray_angles, np.float32).astype(np.float64)
        self._ray_length32 = float(np.float32(self.world.ray_length))
        self._noise32 = float(np.float32(self.scn.sensors.noise_std))
        self.done = np.zeros(self.W, dtype=bool)
        self.path_len = np.zeros(self.W)
        self.loc = self._localization()
        self.tick = 0

    # ------------------------------------------------------------ set-up
    def _env(self) -> SearchEnv:
        """The strategies' SearchEnv; the ray geometry as GradientReading carries it
        (float32 angles, length and noise, like the search-agent node sees it)."""
        s, w = self.scn, self.world
        limits = RobotLimits(w.thrust1, w.thrust2, w.max_omega, w.dt, w.radius)
        rays = RaySpec(np.asarray(w.ray_angles, np.float32).astype(np.float64),
                       float(np.float32(w.ray_length)), float(np.float32(s.sensors.noise_std)))
        grid = tuple(wd.grid_map for wd in self.worlds) if self.multimap else w.grid_map
        return SearchEnv(grid, limits, rays, self.W, self.n_search,
                         tuple(range(self.n_search)), self.n_search)

    def _group_env(self, worlds: np.ndarray) -> SearchEnv:
        """The SearchEnv of the group driving ``worlds`` (its maps when multi-map)."""
        env = self.env._replace(n_worlds=len(worlds))
        if self.multimap:
            env = env._replace(grid=tuple(self.env.grid[int(w)] for w in worlds))
        return env

    def _groups(self, groups: list[tuple[str, int, dict]], detector: str | Any) -> list[Group]:
        """One strategy instance per group; one detector for the whole batch (detectors
        treat worlds and robots independently and draw no random numbers, so this
        equals one detector per group or per robot process, at a fraction of the cost)."""
        out, w0 = [], 0
        for name, n, kw in groups:
            strat = registry.make(name, **(kw or {}))
            strat.reset(self._group_env(np.arange(w0, w0 + n)),
                        np.random.default_rng([self.seed, STRATEGY_STREAM]))
            out.append(Group(name, strat, np.arange(w0, w0 + n)))
            w0 += n
        self.detector: SourceDetector = make_detector(detector, self.scn.mission.confirm_radius) \
            if isinstance(detector, str) else detector()
        self.detector.reset(self.env, np.random.default_rng([self.seed, DETECTOR_STREAM]))
        return out

    def _mdp_core(self, w: int = 0) -> MdpAgentCore:
        s = self.scns[w]
        core = MdpAgentCore(AgentConfig(confirm_radius=s.mission.confirm_radius,
                                        thrust1=s.robots.thrust1, turn_step=s.robots.turn_step,
                                        dt=s.mission.dt, order=self.mdp_order))
        core.set_map(self.worlds[w].grid_map)
        return core

    def _localization(self) -> Any:
        if self.localization == "perfect":
            return None
        from msl_agents.benchmark.localization import BatchLocalization

        return BatchLocalization(self.scn, self.world, self.W, self.R, self.seed)

    # ------------------------------------------------------------ one tick
    def _sense(self, t: float) -> tuple[Any, np.ndarray]:
        """The tick's readings and pose estimates; sets ``self.fresh`` (W, R): robots that
        got a pose for this stamp (always with perfect localization)."""
        grad = self.sim.sense_gradient()
        beac = self.sim.sense_beacons()
        if self.loc is None:
            pose = self.sim.pose.copy()
            self.fresh = np.ones((self.W, self.R), dtype=bool)
        else:
            pose, self.fresh = self.loc.update(t, self.sim.odom, beac, ~self.done)
            for w, r in zip(*np.nonzero(self.fresh), strict=True):
                self.poses.offer(t, (int(w), self.names[r], (pose[w, r, 0], pose[w, r, 1]),
                                     (self.sim.pose[w, r, 0], self.sim.pose[w, r, 1])))
        pose[..., 2] = _yaw_via_quaternion(pose[..., 2])
        return grad, pose

    def _known_sources(self, t: float) -> np.ndarray:
        for _, (w, x, y) in self.seen_reports.due(t) + self.seen_confirms.due(t):
            self.known[w].append((x, y))
        m = max((len(k) for k in self.known), default=0)
        out = np.full((self.W, m, 2), np.nan)
        for w, k in enumerate(self.known):
            if k:
                out[w, :len(k)] = k
        return out

    def _search_step(self, t: float, grad: Any, pose: np.ndarray) -> np.ndarray:
        S = self.n_search
        cmd = np.zeros((self.W, self.R, 2))
        if S == 0:
            return cmd
        rays = grad.concentration[:, :S].astype(np.float32).astype(np.float64)
        center = grad.center[:, :S].astype(np.float32).astype(np.float64)
        p = pose[:, :S]
        active = ~self.done[:, None] & self.fresh[:, :S]
        self.cov.merge_due(t)
        self._mark(p, grad.obstacle[:, :S], active)
        known = self._known_sources(t)
        obs = SearchObs(t, p, rays, grad.obstacle[:, :S], center, self.cov.copies, known,
                        active)
        live = [(g, slice(int(g.worlds[0]), int(g.worlds[0]) + len(g.worlds)))
                for g in self.groups]  # groups are contiguous: views, no copies
        live = [(g, ws) for g, ws in live if np.count_nonzero(self.done[ws]) < ws.stop - ws.start]
        # the ray-fan gradient once for every world (a robot's estimate does not depend on
        # its batch-mates), instead of once per strategy that climbs
        est = gradient_estimate(rays, center, p[..., 2], self.env.rays) \
            if sum(getattr(g.strategy, "uses_gradient", False) for g, _ in live) > 1 else None
        for g, ws in live:
            sub = SearchObs(t, p[ws], rays[ws], obs.ray_obstacle[ws], center[ws],
                            self.cov.copies[ws], known[ws], active[ws],
                            (est[0][ws], est[1][ws]) if est is not None else None)
            cmd[ws, :S] = np.where(sub.active[..., None], g.strategy.act(sub), 0.0)
        for d in self.detector.update(obs):
            w = int(d.world)
            if self.done[w]:
                continue
            self.reports.offer(t, (w, d))
            self.mdp_inbox.offer(t, (w, d))
            self._new_reports.append((t, (w, d)))
            self.seen_reports.offer(t, (w, d.x, d.y))
            self.declared[w].append((d.x, d.y, t, self.names[d.robot]))
        self.cov.publish_due(t)
        return cmd

    def _mark(self, p: np.ndarray, obstacle: np.ndarray, active: np.ndarray) -> None:
        """Mark the robot's cell and the free cells its rays end in, from the estimate."""
        w, rays = self.world, self.env.rays
        ang = p[..., 2:3] + rays.angles  # (W, S, K), float32-rounded geometry as the node
        cs = np.empty((*ang.shape, 2))  # (W, S, K, 2) ray directions (filled, not stacked)
        cs[..., 0], cs[..., 1] = np.cos(ang), np.sin(ang)
        pts = np.empty((*ang.shape[:-1], ang.shape[-1] + 1, 2))  # (W, S, K+1, 2)
        pts[..., 0, :] = p[..., :2]
        pts[..., 1:, :] = p[..., None, :2] + rays.length * cs  # the rays' end points
        if self.multimap:  # the padded per-world maps (points off every map: -1)
            cr = self.sim.cell_of(pts)
            wi = np.arange(pts.shape[0])[:, None, None]
            on = (cr[..., 0] >= 0) & ~self._obstacles[wi, np.maximum(cr[..., 1], 0),
                                                      np.maximum(cr[..., 0], 0)]
            cols = self._obstacles.shape[2]
        else:
            cr = w.cell_of(pts)
            on = (cr[..., 0] >= 0) & w.free_mask[np.maximum(cr[..., 1], 0),
                                                 np.maximum(cr[..., 0], 0)]
            cols = w.cols
        valid = on & active[..., None]
        valid[..., 1:] &= ~obstacle
        self.cov.mark(cr[..., 1] * cols + cr[..., 0], valid)

    def _mdp_step(self, t: float, grad: Any, pose: np.ndarray, cmd: np.ndarray) -> None:
        """Every world's MDP agent answers its pose stamped ``t`` (reports after their lag).

        With the verifying core (``MdpAgentCore.receive_report``, its own gradient
        reading and ``StepOutput.decisions``) the core applies REPORT_LAG_S itself and
        every decision (confirmed / rejected / unreachable) is stamped ``t``; the
        older core gets the reports once due and confirms on arrival.
        """
        if not self.mdp:
            return
        r = self.R - 1
        lagging = not self._verifying  # the older core: the runner applies the lag
        for stamp, (w, d) in (self.mdp_inbox.due(t) if lagging else self._new_reports):
            target = Target(d.x, d.y, report_robot=self.names[d.robot],
                            position_std=d.position_std, concentration=d.concentration,
                            received_s=stamp)
            if lagging:
                self.cores[w].offer_report(target)
            else:
                self.cores[w].receive_report(target)
        self._new_reports = []
        fresh_peers = self.fresh[:, :r].tolist()  # Python lists: no per-world numpy calls
        pose_l = pose.tolist()
        readings = None if lagging else self._mdp_readings(grad, r)
        for w in np.flatnonzero(~self.done & self.fresh[:, r]).tolist():
            core, pw = self.cores[w], pose_l[w]
            if not lagging:  # the search agents' poses, as msl-mission's peers:=[agent_..]
                for p, f in enumerate(fresh_peers[w]):
                    if f:
                        core.set_peer(self.names[p], t, pw[p][0], pw[p][1])
            x, y, yaw = pw[r]
            if lagging:
                out = self.cores[w].step(x, y, yaw, t)
                closed = [("confirmed", out.confirmed.x, out.confirmed.y)] \
                    if out.confirmed is not None else []
            else:
                out = self.cores[w].step(x, y, yaw, t, readings(w))
                closed = [(d.outcome.value, d.x, d.y) for d in out.decisions]
            cmd[w, r] = (out.v, out.w)
            for kind, x, y in closed:
                self.decisions.offer(t, (int(w), kind, x, y))
                if kind == "confirmed":
                    self.seen_confirms.offer(t, (int(w), x, y))

    def _mdp_readings(self, grad: Any, r: int) -> Any:
        """``w -> `` the MDP agent's own GradientReading (float32 fields) as the core's
        sample in world ``w``; the float32 round trip is done once for all worlds."""
        from msl_planner.verify import GradientSample

        center = grad.center[:, r].astype(np.float32).astype(np.float64).tolist()
        conc = grad.concentration[:, r].astype(np.float32).astype(np.float64)  # (W, K)
        angles, length, noise = self._ray_angles32, self._ray_length32, self._noise32
        return lambda w: GradientSample(center[w], conc[w], angles, length, noise)

    def _advance(self, t: float, cmd: np.ndarray) -> None:
        cmd[~self.fresh] = 0.0  # no pose, no answer: the simulator executes zero
        for stamp, (w, d) in self.reports.due(t):
            if not self.done[w]:
                self.referees[w].on_report(self.names[d.robot], d.x, d.y, stamp)
        for _, (w, name, est, truth) in self.poses.due(t):
            if not self.done[w]:
                self.referees[w].on_pose_estimate(name, est, truth)
        for stamp, (w, kind, x, y) in self.decisions.due(t):
            if self.done[w]:
                continue
            if kind == "confirmed":
                idx = self.sim.confirm(w, np.array([x, y]))
                self.referees[w].on_confirmation(C.MDP_AGENT, x, y, stamp, int(idx))
            else:
                self.referees[w].on_rejection(C.MDP_AGENT, x, y, stamp, kind == "unreachable")
        before = self.sim.pose[..., :2].copy()
        cmd[self.done] = 0.0
        self.sim.step(cmd)
        step = np.hypot(*(self.sim.pose[..., :2] - before).transpose(2, 0, 1))
        self.path_len += np.where(self.done, 0.0, step[:, : self.n_search].sum(axis=1))
        self.tick += 1
        t1 = stamp_s(self.tick, self.dt)
        cells = self._cells(self.sim.pose[..., :2])  # (W, R, 2), once for all worlds
        for w in np.flatnonzero(~self.done):
            ref = self.referees[w]
            ref.observe_tick(self.tick, t1, self.sim.pose[w], cells[w])
            if ref.check_termination() is None and self.max_ticks and self.tick >= self.max_ticks:
                from msl_sim.referee import Termination

                ref.termination = Termination.TIMEOUT
            if ref.termination is not None:
                self.done[w] = True

    def _cells(self, xy: np.ndarray) -> np.ndarray:
        """(W, R, 2) (col, row) of points (W, R, 2) m in each world's own map (-1 off it)."""
        if not self.multimap:
            return self.world.cell_of(xy)
        cr = self.sim.cell_of(xy)
        if not hasattr(self, "_shape_w"):
            self._shape_w = np.array([[wd.cols, wd.rows] for wd in self.worlds])[:, None, :]
        off = np.any(cr >= self._shape_w, axis=-1)  # in another map's padding
        cr[off] = -1
        return cr

    # ------------------------------------------------------------ run
    def run(self, progress: Any = None) -> list[dict[str, Any]]:
        """Run every world to its end; one report dict per world (group order)."""
        wall0 = time.perf_counter()
        while not self.done.all():
            t = stamp_s(self.tick, self.dt)
            grad, pose = self._sense(t)
            cmd = self._search_step(t, grad, pose)
            self._mdp_step(t, grad, pose, cmd)
            self._advance(t, cmd)
            if progress is not None:
                progress(self.tick)
        wall = time.perf_counter() - wall0
        return [self._report(w, g, wall) for g in self.groups for w in g.worlds]

    def _report(self, w: int, g: Group, wall: float) -> dict[str, Any]:
        from msl_sim.scenario.bounds import coverage_time, swath

        ref, scn = self.referees[w], self.scns[w]
        rep = ref.report(scn.name, self.seed, wall, extra={
            "mode": "headless", "perfect_localization": self.localization == "perfect",
            "robots": list(self.names), "lost_robots": [], "late_messages": 0,
            "strategy": g.name, "world_index": int(w), "batch_worlds": self.W,
            "n_search": self.n_search, "path_length_m": float(self.path_len[w]),
            "declared": [{"x": x, "y": y, "t": t, "robot": r} for x, y, t, r in self.declared[w]],
            "t_cov_s": coverage_time(scn), "swath_m": swath(scn),
            "max_time_s": scn.mission.max_time, **g.label,
        })
        return rep


def _check_compatible(scns: list[Any]) -> None:
    """Raise ValueError naming the first field in which the scenarios of a multi-map
    batch differ where the runner needs them equal (team, dt, confirm radius, limits)."""
    first = scns[0]
    fields = {
        "robots (names)": lambda s: tuple(s.robot_names()),
        "mission.dt": lambda s: s.mission.dt,
        "mission.confirm_radius": lambda s: s.mission.confirm_radius,
        "robots.thrust1": lambda s: s.robots.thrust1,
        "robots.turn_step": lambda s: s.robots.turn_step,
        "world.resolution": lambda s: s.world.resolution,
        "sensors": lambda s: s.sensors,
    }
    for name, get in fields.items():
        for s in scns[1:]:
            if get(s) != get(first):
                raise ValueError(f"multi-map batch: {name} differs between {first.name!r} "
                                 f"and {s.name!r}")


def run_mission(scenario: Any, seed: int, strategy: str, localization: str = "perfect",
                detector: str = DEFAULT_DETECTOR, max_ticks: int = 0,
                strategy_kwargs: dict | None = None, mdp_order: str = "fifo") -> dict[str, Any]:
    """One mission exactly as the ROS graph runs it (W = 1); its report dict.

    ``scenario`` is a :class:`msl_sim.scenario.Scenario`, a shipped name or a
    path; ``seed`` the simulator seed (``msl-sim``'s ``seed`` parameter).
    """
    if isinstance(scenario, str):
        from msl_sim.scenario import find_scenario, load_scenario

        scenario = load_scenario(find_scenario(scenario))
    batch = MissionBatch(scenario, [(strategy, 1, strategy_kwargs or {})], seed,
                         localization, detector, max_ticks, mdp_order)
    return batch.run()[0]
