"""The MDP agent's behaviour, without ROS (thesis §7.2, Table 7.1, Fig. 7.1; §6.4).

The MDP agent does the homing: search agents report sources; the agent serves
the reports (first found, first served by default), plans to each with value
iteration on the occupancy grid, follows the policy from its pose estimate,
checks on arrival with its own gradient sensor that a source is there and
confirms it (after which the simulator attenuates it) or rejects the report.

Per pose estimate (:meth:`MdpAgentCore.step`, one command per tick, zero when idle):

1. Reports whose stamp + ``REPORT_LAG_S`` has passed enter the queue
   (:class:`msl_planner.targets.ReportInbox`; deterministic in lockstep);
   invalid ones (off the map, in an obstacle) are rejected at once, duplicates
   merged.
2. Without a current target the next one is taken (``order``: ``fifo`` or
   ``nearest``) and planned to (:class:`msl_planner.planning.GridPlanner`); a target
   no path reaches is dropped as unreachable.
3. **Drive**: the policy's move at the pose estimate (or QMDP over the particle
   cloud) becomes a waypoint, :func:`twist_towards` a command. The
   :class:`~msl_planner.watchdog.ProgressWatchdog` watches the cost to go: after
   ``stall_time`` s without ``stall_progress`` m of progress the robot backs up
   for ``backup_time`` s and re-plans with the cells ahead of it marked blocked
   (a robot in the way, a pose estimate pushing into a wall); after
   ``max_stalls`` stalls the target is dropped as unreachable with the reason.
4. **Look** (within ``verify_approach`` of the report): the robot turns in place,
   the readings of its own sensor (and of the approach) are fitted
   (:mod:`msl_planner.verify`), and the target is confirmed at the peak, rejected,
   or refined (drive to the peak estimate and look again).
5. **Idle** (nothing to serve): with ``return_home`` it drives back to where it
   started (its deployment point), else it stands still.

Every decision (confirmed / rejected / unreachable, position, reason) is in
:attr:`StepOutput.decisions`; the node publishes them on ``/sources/confirmed``
and ``/sources/rejected``. Pure numpy; no rclpy.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, replace
from enum import Enum

import numpy as np

from msl_planner.agent_config import AgentConfig
from msl_planner.drift import DriftEstimator, twist_with_current
from msl_planner.planning import GridPlanner, PathLengths, Plan, check_report, nearest_free_point
from msl_planner.targets import OfferResult, Outcome, ReportInbox, Target, TargetQueue
from msl_planner.verify import GradientSample, Look, Verdict, VerdictKind, judge
from msl_planner.watchdog import ProgressWatchdog
from msl_runtime.contract import REPORT_LAG_S
from msl_runtime.geometry import wrap_scalar
from msl_runtime.grid import GridMap

#: s; the agent plans around peers' poses stamped at least this long ago (delivered for
#: certain in lockstep, so a run does not depend on the order messages arrive in).
PEER_LAG_S = REPORT_LAG_S

__all__ = ["AgentConfig", "Decision", "GradientSample", "MdpAgentCore", "Outcome", "Phase",
           "StepOutput", "Target", "TargetQueue", "check_report", "twist_towards"]


class Phase(str, Enum):
    """What the agent is doing with its current target."""

    IDLE = "idle"
    DRIVE = "drive"  # towards the report, or a refinement point of a look
    LOOK = "look"  # turning in place, reading its sensor
    BACKUP = "backup"  # reversing after a stall


def twist_towards(
    pose: tuple[float, float, float],
    waypoint: tuple[float, float],
    cfg: AgentConfig,
    boost: bool = False,
) -> tuple[float, float]:
    """(v m/s, ω rad/s) driving ``pose`` (x, y, yaw) towards ``waypoint`` (x, y).

    ω = heading_gain × heading error, clamped to ±turn_step/dt; v = speed ×
    cos(error) (speed = thrust 2 when ``boost`` and thrust 1 otherwise), zero
    when the error exceeds ``turn_in_place`` (turn first). Never backwards.
    """
    x, y, yaw = pose
    dx, dy = waypoint[0] - x, waypoint[1] - y
    if math.hypot(dx, dy) < 1e-9:
        return 0.0, 0.0
    err = wrap_scalar(math.atan2(dy, dx) - yaw)
    w_max = cfg.max_turn_rate
    w = max(-w_max, min(w_max, cfg.heading_gain * err))
    if abs(err) > cfg.turn_in_place:
        return 0.0, w
    speed = cfg.thrust2 if boost else cfg.thrust1
    return speed * math.cos(err), w


@dataclass(frozen=True)
class Decision:
    """How the agent closed a report.

    Attributes:
        outcome: confirmed, rejected or unreachable.
        target: the report (its reported position and who reported it).
        x, y: m; confirmed: the peak the agent found; otherwise the reported position.
        reason: human readable (``SourceReport.reason``).
        level: the concentration the decision rests on (NaN if none).
    """

    outcome: Outcome
    target: Target
    x: float
    y: float
    reason: str
    level: float = math.nan


@dataclass
class StepOutput:
    """What the agent does in answer to one pose estimate.

    Attributes:
        v, w: the command (m/s, rad/s).
        decisions: reports closed in this step (in order).
        path: (L, 2) m, the plan from the robot's cell, when it changed (else None).
        events: (level, key, message) tuples to log (``key`` for throttling).
        mode: ``idle`` | ``home`` | ``drive`` | ``recover`` | ``look`` | ``backup`` |
            ``arrived``.
    """

    v: float = 0.0
    w: float = 0.0
    decisions: list[Decision] = field(default_factory=list)
    path: np.ndarray | None = None
    events: list[tuple[str, str, str]] = field(default_factory=list)
    mode: str = "idle"

    @property
    def confirmed(self) -> Target | None:
        """The target confirmed in this step (at its confirmed position), if any."""
        for d in self.decisions:
            if d.outcome is Outcome.CONFIRMED:
                return replace(d.target, x=d.x, y=d.y)
        return None


class MdpAgentCore:
    """The MDP agent's behaviour (see the module docstring)."""

    def __init__(self, cfg: AgentConfig) -> None:
        cfg.validate()
        self.cfg = cfg
        self.queue = TargetQueue(cfg.confirm_radius, cfg.order)
        self.inbox = ReportInbox(REPORT_LAG_S)
        self.planner = GridPlanner(cfg.connectivity, cfg.p_intended, cfg.living_cost, cfg.tol,
                                   cfg.max_sweeps)
        self.grid: GridMap | None = None
        self.map_version = 0
        self.plan: Plan | None = None
        self.particles: np.ndarray | None = None  # (N, 2) m
        self.particles_t: float = -math.inf
        self._path_key: tuple | None = None
        self._lengths: PathLengths | None = None
        self.replans = 0
        self.phase = Phase.IDLE
        self.goal: tuple[float, float] | None = None  # point driven to
        self.goal_tol = cfg.confirm_radius
        self.look: Look | None = None
        self.looks_done = 0
        self.watchdog = ProgressWatchdog(cfg.stall_time, cfg.stall_progress)
        self.drift = DriftEstimator(cfg.dt, cfg.current_tau, max_sample=cfg.thrust2)
        # True after a stall of the current target in a current of at least
        # current_threshold·thrust1: drive with the crab angle at up to thrust 2
        self.against_current = False
        self.stalls = 0  # of the current target
        self.total_stalls = 0
        self.blocked: set[tuple[int, int]] = set()  # (row, col), for the current target
        self.robot_blocked: dict[tuple[int, int], float] = {}  # (row, col) -> until (s)
        self.robot_stalls = 0  # stalls of the current target with a peer robot beside
        self.peers: dict[str, deque[tuple[float, float, float]]] = {}  # name -> (t, x, y)
        self._backup_left = 0
        self.decisions: list[Decision] = []
        self.home: tuple[float, float] | None = None  # the first pose: where it waits
        self._home_plan: Plan | None = None
        self._home_failed = False
        #: (t, x, y, yaw, reading) of the last ``verify_memory`` s, for the next look
        self._recent: deque[tuple[float, float, float, float, GradientSample]] = deque()

    # ------------------------------------------------------------ inputs
    def set_map(self, grid: GridMap) -> bool:
        """Use a new map; returns True when it differs from the current one (re-plan)."""
        if grid.same_as(self.grid):
            return False
        self.grid = grid
        self.map_version += 1
        self._lengths = None
        return True

    def offer_report(self, target: Target) -> tuple[OfferResult, str]:
        """Queue a report now (no lag): ``(QUEUED, "")``, ``(DUPLICATE, why)`` or
        ``(INVALID, why)``."""
        why = check_report(self.grid, target.x, target.y)
        if why is not None:
            return OfferResult.INVALID, why
        return self.queue.offer(target)

    def receive_report(self, target: Target) -> bool:
        """Hold a report until the pose stamped ``target.received_s + REPORT_LAG_S``;
        False when it arrived after that (late: the run is not reproducible)."""
        return self.inbox.add(target)

    def resume(self, closed: list[tuple[Outcome, Target]], reports: list[Target]) -> int:
        """Restore the state of an earlier run of the agent (after a restart).

        ``closed``: its decisions (outcome, target at the decided position, with the
        report's robot and id); ``reports``: every report seen so far. Decided
        reports are skipped, the rest is queued at once (no lag: they are old) in
        (stamp, robot, id) order, duplicates merged. Returns the number queued.
        """
        decided = set()
        for outcome, t in closed:
            self.queue.closed[outcome].append(t)
            decided.add((t.report_robot, t.report_id))
        queued = 0
        for r in sorted(reports, key=lambda r: (r.received_s, r.report_robot, r.report_id)):
            if (r.report_robot, r.report_id) not in decided:
                queued += self.offer_report(r)[0] is OfferResult.QUEUED
        return queued

    def set_peer(self, name: str, t: float, x: float, y: float) -> None:
        """A pose estimate (x, y m) of another robot, stamped ``t`` s (``peers``)."""
        q = self.peers.setdefault(name, deque(maxlen=64))
        if math.isfinite(x) and math.isfinite(y) and (not q or t > q[-1][0]):
            q.append((float(t), float(x), float(y)))

    def peer_positions(self, t: float) -> list[tuple[float, float]]:
        """m, the latest pose of each peer stamped <= t - PEER_LAG_S (in lockstep those
        have arrived for certain, so the run does not depend on arrival order)."""
        out = []
        for q in self.peers.values():
            old = [(x, y) for (ts, x, y) in q if ts <= t - PEER_LAG_S + 1e-9]
            if old:
                out.append(old[-1])
        return out

    def _blocked_at(self, t: float) -> set[tuple[int, int]]:
        """Cells planned as obstacles at ``t``: the target's stall cells and the cells of
        robots met at a stall (until they expire)."""
        return self.blocked | {c for c, until in self.robot_blocked.items() if until > t}

    def set_particles(self, xy: np.ndarray, t: float) -> None:
        """The latest particle cloud, (N, 2) m, stamped ``t`` s."""
        self.particles = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        self.particles_t = float(t)

    # ------------------------------------------------------------ decisions
    def _decide(self, out: StepOutput, outcome: Outcome, x: float, y: float, reason: str,
                level: float = math.nan) -> None:
        """Close the current target and reset the per-target state."""
        t = self.queue.current
        assert t is not None
        self.queue.close_current(outcome, at=replace(t, x=x, y=y))
        d = Decision(outcome, t, float(x), float(y), reason, float(level))
        self.decisions.append(d)
        out.decisions.append(d)
        kind = {Outcome.CONFIRMED: "confirm", Outcome.REJECTED: "reject",
                Outcome.UNREACHABLE: "abandon"}[outcome]
        out.events.append(("info" if outcome is Outcome.CONFIRMED else "warn", kind,
                           f"{outcome.value} {t.label} at ({t.x:.2f}, {t.y:.2f}): {reason}"))
        self._reset_target()

    def _reset_target(self) -> None:
        self.plan = None
        self.phase = Phase.IDLE
        self.goal = None
        self.look = None
        self.looks_done = 0
        self.stalls = self.robot_stalls = 0
        self.against_current = False
        self.blocked = set()
        self.robot_blocked = {}
        self._backup_left = 0
        self.watchdog.reset()
        self._recent.clear()

    def _release_reports(self, out: StepOutput, t: float) -> None:
        for target in self.inbox.due(t):
            res, why = self.offer_report(target)
            if res is OfferResult.QUEUED:
                out.events.append(("info", "queued",
                                   f"report {target.label} at ({target.x:.2f}, {target.y:.2f}) "
                                   f"queued ({len(self.queue)} target(s) to serve)"))
                continue
            key = "reject" if res is OfferResult.INVALID else f"report_{res.value}"
            out.events.append(("warn", key, f"ignoring report {target.label} at "
                                            f"({target.x:.2f}, {target.y:.2f}): {why}"))
            if res is OfferResult.INVALID and math.isfinite(target.x) and math.isfinite(target.y):
                d = Decision(Outcome.REJECTED, target, target.x, target.y, why)
                self.decisions.append(d)
                out.decisions.append(d)

    # ------------------------------------------------------------ planning
    def _path_costs(self, x: float, y: float):
        def cost(targets: list[Target]) -> list[float]:
            if self._lengths is None:
                self._lengths = PathLengths(self.grid)
            return self._lengths.from_point(x, y, [(t.x, t.y) for t in targets])
        return cost

    def _ensure_plan(self, out: StepOutput, x: float, y: float, t: float = 0.0) -> Plan | None:
        """The plan to the current goal, taking the next target and planning as needed
        (dropping targets no path reaches)."""
        assert self.grid is not None
        while True:
            target = self.queue.next(self._path_costs(x, y))
            if target is None:
                self._reset_target()
                return None
            if self.goal is None:
                self.goal = (target.x, target.y)
                self.goal_tol = self.cfg.verify_approach if self.cfg.verify \
                    else self.cfg.confirm_radius
                self.phase = Phase.DRIVE
            p = self.plan
            if p is not None and p.target is target and p.map_version == self.map_version \
                    and p.goal_xy == self.goal and p.blocked <= self._blocked_at(t):
                return p
            res = self._plan_to(out, target, x, y, t)
            if isinstance(res, Plan):
                return res
            outcome = Outcome.REJECTED if res.startswith("goal") else Outcome.UNREACHABLE
            self._decide(out, outcome, target.x, target.y, res)

    def _plan_to(self, out: StepOutput, target: Target, x: float, y: float,
                 t: float) -> Plan | str:
        """Plan to the goal around the blocked cells (without them if they cut it off)."""
        res: Plan | str = "no map"
        blocked_now = self._blocked_at(t)
        here = self.grid.cell_at(x, y)
        blocked_now.discard((here[1], here[0]) if here is not None else (-1, -1))
        for blocked in ([blocked_now, set()] if blocked_now else [set()]):
            res = self.planner.plan(self.grid, target, self.map_version, self.goal, blocked)
            self.replans += 1
            if isinstance(res, Plan) and res.usable(self._start_state(res, x, y)):
                break
            if isinstance(res, Plan):
                res = "no path from the robot's position on the map"
        if isinstance(res, str):
            return res
        if not res.blocked:
            self.blocked, self.robot_blocked = set(), {}  # they cut the goal off: forget them
        self.plan = res
        self._path_key = None
        self.watchdog.reset()
        where = "" if self.goal == (target.x, target.y) else \
            f" (refining to ({self.goal[0]:.2f}, {self.goal[1]:.2f}))"
        out.events.append((
            "info", "plan",
            f"planned to ({target.x:.2f}, {target.y:.2f}) from {target.label}{where}: "
            + ("the cached solution" if res.cached else
               f"{res.result.sweeps} sweeps, {res.result.total_time_s * 1e3:.1f} ms")
            + (f", {len(res.blocked)} cell(s) blocked" if res.blocked else "")))
        return res

    @staticmethod
    def _start_state(plan: Plan, x: float, y: float) -> int:
        """State of the robot's cell, or of the nearest free cell when the estimate is in
        an obstacle or off the map."""
        s = plan.state_at(x, y)
        if s >= 0 or plan.mdp.n_states == 0:
            return s
        cells = plan.mdp.cells
        res = plan.grid.resolution
        cx = plan.grid.origin_x + (cells[:, 1] + 0.5) * res
        cy = plan.grid.origin_y + (cells[:, 0] + 0.5) * res
        return int(np.argmin(np.hypot(cx - x, cy - y)))

    def _recovery_state(self, plan: Plan, x: float, y: float) -> int:
        """Nearest usable state (by cell-centre distance) when the estimate is not on one."""
        usable = np.flatnonzero(np.isfinite(plan.result.values) & ~plan.mdp.terminal
                                | plan.mdp.goal)
        if usable.size == 0:
            return -1
        cells = plan.mdp.cells[usable]
        res = plan.grid.resolution
        cx = plan.grid.origin_x + (cells[:, 1] + 0.5) * res
        cy = plan.grid.origin_y + (cells[:, 0] + 0.5) * res
        return int(usable[np.argmin(np.hypot(cx - x, cy - y))])

    def _qmdp_action(self, plan: Plan, t: float) -> int:
        """argmax_a of the mean Q over the particle cloud's usable cells; -1 if none."""
        if self.particles is None or t - self.particles_t > self.cfg.particles_max_age:
            return -1
        cells = plan.grid.cell_of(self.particles)  # (N, 2) (col, row), -1 off the map
        ok = cells[:, 0] >= 0
        states = np.full(cells.shape[0], -1, dtype=np.int64)
        states[ok] = plan.mdp.state_index[cells[ok, 1], cells[ok, 0]]
        states = states[states >= 0]
        if states.size == 0:
            return -1
        q = plan.q[:, states]
        live = np.all(np.isfinite(q), axis=0)
        if not live.any():
            return -1
        return int(np.argmax(q[:, live].mean(axis=1)))

    # ------------------------------------------------------------ behaviour
    def step(self, x: float, y: float, yaw: float, t: float,
             reading: GradientSample | None = None) -> StepOutput:
        """Answer one pose estimate (x, y m, yaw rad, stamped t s) with a command;
        ``reading`` is the own gradient sensor's reading of the same stamp (used while
        looking; None: no reading this tick)."""
        out = StepOutput()
        self._release_reports(out, t)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(yaw)):
            out.events.append(("warn", "bad_pose", "non-finite pose estimate: idling"))
            return out
        if self.home is None:
            self.home = (x, y)
        self.drift.observe(t, x, y, yaw)
        if self.grid is not None:
            self._act(out, x, y, yaw, t, reading)
        self.drift.commanded(out.v, out.w)
        out.events = [(lvl, key, f"[t={t:.1f} s] {text}") for lvl, key, text in out.events]
        return out

    def _act(self, out: StepOutput, x: float, y: float, yaw: float, t: float,
             reading: GradientSample | None) -> None:
        if self.phase is Phase.BACKUP and self.queue.current is not None:
            self._backup_left -= 1
            if self._backup_left > 0:
                out.v, out.mode = -0.5 * self.cfg.thrust1, "backup"
                return
            self.phase, self.plan = Phase.DRIVE, None  # re-plan around the blocked cells
        if self.phase is Phase.LOOK and self.queue.current is not None:
            self._look_step(out, x, y, yaw, reading)
            return
        self._remember(x, y, yaw, t, reading)
        plan = self._ensure_plan(out, x, y, t)
        if plan is None:
            if not self._go_home(out, x, y, yaw, t) and self._path_key != ("idle",):
                self._path_key = ("idle",)
                out.path = np.zeros((0, 2))
            return
        self._home_plan, self._home_failed = None, False
        gx, gy = self.goal
        if math.hypot(gx - x, gy - y) <= self.goal_tol:
            out.mode = "arrived"
            if not self.cfg.verify:
                target = plan.target
                self._decide(out, Outcome.CONFIRMED, target.x, target.y,
                             "arrived (not verified: verify is off)")
                return
            self.phase, self.look = Phase.LOOK, Look()
            for _, rx, ry, ryaw, rd in self._recent:
                self.look.seed(rx, ry, ryaw, rd)
            self._recent.clear()
            out.events.append(("info", "look", f"looking for the source of "
                               f"{plan.target.label} at ({x:.2f}, {y:.2f})"))
            self._look_step(out, x, y, yaw, reading)
            return
        self._drive(out, plan, x, y, yaw, t)

    def _remember(self, x: float, y: float, yaw: float, t: float,
                  reading: GradientSample | None) -> None:
        """Keep the readings of the last ``verify_memory`` s (the approach of a look)."""
        if not self.cfg.verify or self.queue.current is None:
            return
        if reading is not None:
            self._recent.append((t, x, y, yaw, reading))
        while self._recent and self._recent[0][0] < t - self.cfg.verify_memory - 1e-9:
            self._recent.popleft()

    def _look_step(self, out: StepOutput, x: float, y: float, yaw: float,
                   reading: GradientSample | None) -> None:
        """Turn in place and collect readings; decide when the look is complete."""
        assert self.look is not None and self.queue.current is not None
        self.look.add(x, y, yaw, reading)
        out.mode = "look"
        if self.look.ticks < self.cfg.look_ticks:
            out.w = self.cfg.max_turn_rate
            return
        self.looks_done += 1
        target = self.queue.current
        noise = self.look.noise_std
        verdict = judge(self.look.fit(), (target.x, target.y), target.concentration, noise,
                        self.looks_done, [(c.x, c.y) for c in self.queue.confirmed],
                        self.cfg.verify_params)
        if verdict.kind is VerdictKind.REFINE:
            verdict = self._refinement(verdict, x, y, target, noise)
        if verdict.kind is VerdictKind.REFINE:
            self.goal, self.goal_tol = (verdict.x, verdict.y), self.cfg.refine_tolerance
            self.phase, self.plan, self.look = Phase.DRIVE, None, None
            out.events.append(("info", "refine", f"{target.label}: {verdict.reason}: "
                               f"moving to ({verdict.x:.2f}, {verdict.y:.2f})"))
            return
        if verdict.kind is VerdictKind.CONFIRM:
            x_c, y_c = nearest_free_point(self.grid, verdict.x, verdict.y)
            self._decide(out, Outcome.CONFIRMED, x_c, y_c, verdict.reason, verdict.level)
        else:
            self._decide(out, Outcome.REJECTED, verdict.x, verdict.y, verdict.reason,
                         verdict.level)

    def _refinement(self, verdict: Verdict, x: float, y: float, target: Target,
                    noise: float) -> Verdict:
        """Pull a refinement point out of obstacles (towards the robot); when no move is
        possible, decide with this look as the last one."""
        p = np.array([verdict.x, verdict.y])
        o = np.array([x, y])
        for f in np.linspace(1.0, 0.0, 11):
            q = o + f * (p - o)
            if check_report(self.grid, float(q[0]), float(q[1])) is None:
                if f * float(np.hypot(*(p - o))) > self.cfg.refine_tolerance:
                    return verdict._replace(x=float(q[0]), y=float(q[1]))
                break
        assert self.look is not None
        return judge(self.look.fit(), (target.x, target.y), target.concentration, noise,
                     self.cfg.verify_max_looks, [(c.x, c.y) for c in self.queue.confirmed],
                     self.cfg.verify_params)

    def _go_home(self, out: StepOutput, x: float, y: float, yaw: float, t: float) -> bool:
        """Idle: drive back to the deployment point (the first pose), so that the next
        report is nearer on average (§7.2 deploys the MDP agent at the centre). Gives
        up (until the next target) when it makes no progress. True while driving."""
        if not self.cfg.return_home or self.home is None or self._home_failed:
            return False
        hx, hy = self.home
        if math.hypot(hx - x, hy - y) <= self.cfg.confirm_radius:
            self._home_plan = None
            return False
        p = self._home_plan
        if p is None or p.map_version != self.map_version:
            res = self.planner.plan(self.grid, Target(hx, hy, "home"), self.map_version)
            if isinstance(res, str) or not res.usable(self._start_state(res, x, y)):
                self._home_failed = True
                return False
            self._home_plan = p = res
            self.watchdog.reset()
        self._drive(out, p, x, y, yaw, t, (hx, hy), self.cfg.confirm_radius)
        out.mode = "home"
        s = p.state_at(x, y)
        cost = p.cost_to_go(s) if not (p.usable(s) and p.mdp.goal[s]) else 0.0
        if self.watchdog.update(t, cost):
            self._home_failed = True
            out.v = out.w = 0.0
        return True

    def _drive(self, out: StepOutput, plan: Plan, x: float, y: float, yaw: float,
               t: float, goal: tuple[float, float] | None = None,
               goal_tol: float | None = None) -> None:
        """Follow the plan to ``goal`` (default: the current goal); watch the progress
        towards a target's goal."""
        watch = goal is None
        goal = self.goal if goal is None else goal
        goal_tol = self.goal_tol if goal_tol is None else goal_tol
        s = plan.state_at(x, y)
        out.mode = "drive"
        if not plan.usable(s):
            s_rec = self._recovery_state(plan, x, y)
            if s_rec < 0:
                out.events.append(("warn", "stuck", "no usable cell to recover to"))
                return
            r, c = plan.mdp.cells[s_rec]
            out.mode = "recover"
            out.events.append(("warn", "recover",
                               "pose estimate off the usable cells: heading to the nearest one"))
            out.v, out.w = twist_towards((x, y, yaw), plan.grid.centre(int(c), int(r)), self.cfg)
            self._update_path(out, plan, s_rec)
            if watch:
                self._watch(out, plan, s_rec, x, y, t)
            return
        gx, gy = goal
        if plan.mdp.goal[s]:
            waypoint, boost = (gx, gy), False
        else:
            a = self._qmdp_action(plan, t) if self.cfg.action_selection == "qmdp" else -1
            if a < 0:
                a = int(plan.result.policy[s])
                r, c = plan.mdp.cells[plan.mdp.succ[a, s]]
                waypoint = plan.grid.centre(int(c), int(r))
            else:
                dc, dr = plan.mdp.moves[a]
                step = plan.grid.resolution / math.hypot(dc, dr)
                waypoint = (x + dc * step, y + dr * step)
            if plan.mdp.goal[int(plan.mdp.succ[a, s])]:
                waypoint = (gx, gy)
            boost = (self.cfg.use_thrust2
                     and plan.straight_ahead(s) >= self.cfg.boost_distance
                     and math.hypot(gx - x, gy - y) > self.cfg.boost_distance + goal_tol)
        cfg = self.cfg
        if self.against_current:
            v, w = twist_with_current((x, y, yaw), waypoint, (self.drift.vx, self.drift.vy),
                                      cfg.thrust1, cfg.thrust2, cfg.heading_gain,
                                      cfg.max_turn_rate, cfg.turn_in_place, cfg.dt)
        else:
            v, w = twist_towards((x, y, yaw), waypoint, cfg, boost=boost)
            if boost and abs(w) >= 0.5 * cfg.max_turn_rate:
                v = min(v, cfg.thrust1)  # do not turn fast at thrust 2
        out.v, out.w = v, w
        self._update_path(out, plan, s)
        if watch:
            self._watch(out, plan, s, x, y, t)

    def _watch(self, out: StepOutput, plan: Plan, s: int, x: float, y: float,
               t: float) -> None:
        """Progress watchdog: back up, block the cells ahead and re-plan; drop the target
        after ``max_stalls`` stalls."""
        gx, gy = self.goal
        cost = math.hypot(gx - x, gy - y) if plan.usable(s) and plan.mdp.goal[s] \
            else plan.cost_to_go(s)
        if not self.watchdog.update(t, cost):
            return
        self.total_stalls += 1
        target = plan.target
        near = [(px, py) for px, py in self.peer_positions(t)
                if math.hypot(px - x, py - y) <= self.cfg.peer_radius]
        if near and self.robot_stalls < 2 * self.cfg.max_stalls:
            # a robot in the way: plan around the cells it occupies for a while; this
            # does not count towards dropping the target (the robot will move on)
            self.robot_stalls += 1
            cells = self._cells_near(near, 2.0 * self.cfg.robot_radius)
            for c in cells:
                self.robot_blocked[c] = t + self.cfg.robot_block_time
            what = f"{len(near)} robot(s) in the way: re-planning around {len(cells)} cell(s)"
        else:
            self.stalls += 1
            drift = self.drift.speed
            if (self.cfg.current_compensation and not self.against_current
                    and drift >= self.cfg.current_threshold * self.cfg.thrust1):
                # a current holds the robot back: steer against it at up to thrust 2
                self.against_current = True
                out.events.append(("warn", "current", f"a current of ~{drift:.2f} m/s "
                                   f"({self.drift.vx:+.2f}, {self.drift.vy:+.2f}): driving "
                                   "with the crab angle at up to thrust 2"))
            if self.stalls >= self.cfg.max_stalls:
                self._decide(out, Outcome.UNREACHABLE, target.x, target.y,
                             f"no progress towards ({gx:.2f}, {gy:.2f}) for "
                             f"{self.cfg.stall_time:.0f} s, {self.stalls} times (re-planned "
                             f"around {len(self.blocked)} blocked cell(s))")
                out.v = out.w = 0.0
                return
            ahead = plan.cells_ahead(s, self.cfg.block_ahead)
            self.blocked |= set(ahead)
            what = f"re-planning around {len(ahead)} more blocked cell(s)"
        out.events.append(("warn", "stall", f"no progress towards ({gx:.2f}, {gy:.2f}) for "
                           f"{self.cfg.stall_time:.0f} s: backing up, {what}"))
        self._backup_left = max(round(self.cfg.backup_time / self.cfg.dt), 0)
        if self._backup_left > 0:
            self.phase = Phase.BACKUP
            out.v, out.w, out.mode = -0.5 * self.cfg.thrust1, 0.0, "backup"
        else:
            self.plan = None

    def _cells_near(self, points: list[tuple[float, float]],
                    radius: float) -> set[tuple[int, int]]:
        """(row, col) of the free cells within ``radius`` m of any point (square test)."""
        g = self.grid
        out = set()
        for px, py in points:
            for dx in (-radius, 0.0, radius):
                for dy in (-radius, 0.0, radius):
                    c = g.cell_at(px + dx, py + dy)
                    if c is not None and not g.grid[c[1], c[0]]:
                        out.add((c[1], c[0]))
        return out

    def _update_path(self, out: StepOutput, plan: Plan, s: int) -> None:
        key = (id(plan), s)
        if key != self._path_key:
            self._path_key = key
            out.path = plan.path_xy(s)
