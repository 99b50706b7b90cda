"""The MDP agent's behaviour, without ROS (thesis §7.2, Table 7.1, Fig. 7.1; §6.4).

The MDP agent does the homing: search agents report sources; the agent serves
the reports first found, first served, plans to each with value iteration on
the occupancy grid, follows the policy from its pose estimate and confirms
the source on arrival, after which the simulator attenuates it.

* :class:`TargetQueue`: the FIFO of reported sources. A report closer than the
  confirm radius to a target already queued, being served, confirmed or given
  up is a duplicate and is merged into it (dropped).
* :class:`GridPlanner`: the grid MDP of the current map with the target's cell
  as the goal, solved by :func:`msl_planner.value_iteration.value_iteration`;
  re-planned whenever the target or the map changes.
* :func:`twist_towards`: turns "drive to this waypoint" into (v, ω) within the
  robot's limits: thrust 1 (default 0.5 m/s), thrust 2 = 3 × thrust 1 on long
  straight stretches (§5.3.3), and a yaw rate of at most ``turn_step / dt``
  (0.1 rad per 0.1 s tick, §6.2).
* :class:`MdpAgentCore`: the whole behaviour per pose estimate: answer every
  pose with a command (zero when idle), detect arrival, confirm, take the next
  target. With ``action_selection = "qmdp"`` the move maximises the expected
  Q-value over the particle cloud of the localization node (QMDP, Littman,
  Cassandra & Kaelbling 1995) instead of taking the policy at the pose
  estimate; the thesis (§6.4, Fig. 6.6) maps the policy on the estimate only.

Pure numpy; no rclpy. The node (:mod:`msl_planner.mdp_agent_node`) converts messages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from msl_planner.errors import ParameterError
from msl_planner.mdp import GridMDP, grid_mdp
from msl_planner.value_iteration import ViResult, greedy_path, q_values, value_iteration
from msl_runtime.geometry import wrap_scalar
from msl_runtime.grid import GridMap


@dataclass(frozen=True)
class AgentConfig:
    """Parameters of the MDP agent (node parameters; defaults mirrored in
    ``config/mdp_agent.yaml``).

    Attributes:
        robot: name used in ``SourceReport.robot`` of confirmations; "" = the
            node's namespace (``mdp_agent``).
        confirm_radius: m; arrival (and duplicate) distance; match the scenario's
            ``mission.confirm_radius``.
        thrust1: m/s, forward speed of thrust 1.
        thrust2_factor: thrust 2 = factor × thrust 1.
        use_thrust2: drive at thrust 2 on straight stretches of the plan.
        boost_distance: m of straight plan ahead (and distance to the target)
            needed before thrust 2 is used.
        turn_step: rad per tick, the largest heading change in one tick.
        dt: s per tick (with ``turn_step``: |ω| ≤ turn_step / dt).
        heading_gain: (rad/s) per rad of heading error.
        turn_in_place: rad; above this heading error the robot turns without moving.
        connectivity: 4 or 8 moves of the planning MDP.
        p_intended: probability that a planned move goes where intended (slip model).
        living_cost: cost per metre moved (planning only).
        tol: value-iteration tolerance.
        max_sweeps: value-iteration sweep limit.
        occupied_threshold: OccupancyGrid values ≥ this are obstacles.
        unknown_is_obstacle: treat unknown cells (-1) as obstacles.
        action_selection: ``policy`` (move of the policy at the pose estimate) or
            ``qmdp`` (move maximising the expected Q over the particle cloud).
        particles_max_age: s; older particle clouds are not used (falls back to policy).
        throttle_s: wall s between repeated warnings of one kind.
    """

    robot: str = ""
    confirm_radius: float = 1.0
    thrust1: float = 0.5
    thrust2_factor: float = 3.0
    use_thrust2: bool = True
    boost_distance: float = 2.0
    turn_step: float = 0.1
    dt: float = 0.1
    heading_gain: float = 3.0
    turn_in_place: float = 0.8
    connectivity: int = 8
    p_intended: float = 0.8
    living_cost: float = 1.0
    tol: float = 1e-6
    max_sweeps: int = 100000
    occupied_threshold: int = 50
    unknown_is_obstacle: bool = True
    action_selection: str = "policy"
    particles_max_age: float = 1.0
    throttle_s: float = 2.0

    def validate(self) -> None:
        """Raise :class:`ParameterError` naming the first bad field."""
        positive = ("confirm_radius", "thrust1", "turn_step", "dt", "heading_gain", "tol",
                    "throttle_s", "turn_in_place")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ParameterError(name, f"must be > 0, got {getattr(self, name)!r}")
        if self.thrust2_factor < 1.0:
            raise ParameterError("thrust2_factor", f"must be >= 1, got {self.thrust2_factor!r}")
        if self.boost_distance < 0 or self.particles_max_age < 0 or self.living_cost < 0:
            bad = next(n for n in ("boost_distance", "particles_max_age", "living_cost")
                       if getattr(self, n) < 0)
            raise ParameterError(bad, "must be >= 0")
        if self.connectivity not in (4, 8):
            raise ParameterError("connectivity", f"must be 4 or 8, got {self.connectivity!r}")
        if not 0.0 < self.p_intended <= 1.0:
            raise ParameterError("p_intended", f"must be in (0, 1], got {self.p_intended!r}")
        if self.max_sweeps <= 0:
            raise ParameterError("max_sweeps", f"must be > 0, got {self.max_sweeps!r}")
        if not 0 < self.occupied_threshold <= 100:
            raise ParameterError("occupied_threshold", "must be in [1, 100]")
        if self.action_selection not in ("policy", "qmdp"):
            raise ParameterError("action_selection",
                                 f"must be 'policy' or 'qmdp', got {self.action_selection!r}")

    @property
    def max_turn_rate(self) -> float:
        """rad/s, the largest |ω|."""
        return self.turn_step / self.dt

    @property
    def thrust2(self) -> float:
        """m/s, forward speed of thrust 2."""
        return self.thrust1 * self.thrust2_factor


@dataclass
class Target:
    """A reported source the agent should visit.

    Attributes:
        x, y: m, map frame.
        report_robot, report_id: who reported it, and their sequence number.
        position_std: m, the report's uncertainty.
        concentration: the report's measured concentration.
        received_s: s, time the report arrived (ROS time of the node).
    """

    x: float
    y: float
    report_robot: str = ""
    report_id: int = 0
    position_std: float = 0.0
    concentration: float = 0.0
    received_s: float = 0.0

    def distance(self, x: float, y: float) -> float:
        """m from (x, y)."""
        return math.hypot(self.x - x, self.y - y)


def check_report(grid: GridMap | None, x: float, y: float) -> str | None:
    """Why a reported position cannot be a target ("" reasons), or None if it is valid.

    Without a map only finiteness is checked (the rest is checked when served).
    """
    if not (math.isfinite(x) and math.isfinite(y)):
        return "non-finite position"
    if grid is None:
        return None
    cell = grid.cell_at(x, y)
    if cell is None:
        return "outside the map"
    if grid.grid[cell[1], cell[0]]:
        return "inside an obstacle"
    return None


class TargetQueue:
    """First found, first served queue of targets with duplicate merging.

    ``current`` is the target being served (the head). A new report within
    ``radius`` of a queued, current, confirmed or abandoned target is a duplicate.
    """

    def __init__(self, radius: float) -> None:
        self.radius = float(radius)
        self.pending: list[Target] = []
        self.current: Target | None = None
        self.confirmed: list[Target] = []
        self.abandoned: list[Target] = []

    def _near(self, targets: list[Target], t: Target) -> bool:
        return any(o.distance(t.x, t.y) < self.radius for o in targets)

    def offer(self, t: Target) -> str:
        """Add a report: returns ``queued`` or why it was merged (``duplicate of ...``)."""
        if self.current is not None and self.current.distance(t.x, t.y) < self.radius:
            return "duplicate of the target being served"
        for name, group in (("a queued target", self.pending),
                            ("a confirmed source", self.confirmed),
                            ("an abandoned target", self.abandoned)):
            if self._near(group, t):
                return f"duplicate of {name}"
        self.pending.append(t)
        return "queued"

    def next(self) -> Target | None:
        """The target being served, taking the oldest pending one when there is none."""
        if self.current is None and self.pending:
            self.current = self.pending.pop(0)
        return self.current

    def confirm_current(self) -> Target:
        """Mark the current target confirmed and return it."""
        assert self.current is not None
        t, self.current = self.current, None
        self.confirmed.append(t)
        return t

    def abandon_current(self) -> Target:
        """Give up the current target (unreachable, in an obstacle) and return it."""
        assert self.current is not None
        t, self.current = self.current, None
        self.abandoned.append(t)
        return t

    def __len__(self) -> int:
        return len(self.pending) + (self.current is not None)


@dataclass(eq=False)
class Plan:
    """A value-iteration plan to one target on one map."""

    grid: GridMap
    target: Target
    goal_cell: tuple[int, int]  # (row, col): the MDP's array index of the target's cell
    mdp: GridMDP
    result: ViResult
    map_version: int
    _q: np.ndarray | None = None

    @property
    def q(self) -> np.ndarray:
        """(A, S) Q-values of the solution (computed on first use, for QMDP)."""
        if self._q is None:
            self._q = q_values(self.mdp, self.result.values)
        return self._q

    def state_at(self, x: float, y: float) -> int:
        """State of the cell containing (x, y); -1 off the map / in an obstacle."""
        cell = self.grid.cell_at(x, y)
        if cell is None:
            return -1
        return int(self.mdp.state_index[cell[1], cell[0]])

    def usable(self, s: int) -> bool:
        """The state can reach the goal (a finite value)."""
        return s >= 0 and bool(np.isfinite(self.result.values[s]))

    def path_xy(self, start: int) -> np.ndarray:
        """(L, 2) m: cell centres along the intended moves from ``start``, then the target."""
        pts = []
        if self.usable(start):
            for s in greedy_path(self.mdp, self.result.policy, start):
                r, c = self.mdp.cells[s]
                pts.append(self.grid.centre(int(c), int(r)))
        pts.append((self.target.x, self.target.y))
        return np.asarray(pts, dtype=np.float64)

    def straight_ahead(self, s: int) -> float:
        """m of plan ahead of state ``s`` that keeps the direction of its first move."""
        a = int(self.result.policy[s]) if s >= 0 else -1
        if a < 0:
            return 0.0
        step = float(np.hypot(*self.mdp.moves[a])) * self.grid.resolution
        length, cur = 0.0, s
        for _ in range(self.mdp.n_states):
            if int(self.result.policy[cur]) != a:
                break
            nxt = int(self.mdp.succ[a, cur])
            if nxt == cur:
                break
            length += step
            cur = nxt
        return length


class GridPlanner:
    """Builds and solves the grid MDP of a map for one target (see :class:`Plan`)."""

    def __init__(self, cfg: AgentConfig) -> None:
        self.cfg = cfg

    def plan(self, grid: GridMap, target: Target, map_version: int) -> Plan | str:
        """A :class:`Plan` to ``target`` on ``grid``, or why there is none (a string)."""
        why = check_report(grid, target.x, target.y)
        if why is not None:
            return f"target {why}"
        cell = grid.cell_at(target.x, target.y)
        assert cell is not None
        goal = (cell[1], cell[0])  # (row, col): the MDP indexes the grid array
        mdp = grid_mdp(grid.grid, [goal], connectivity=self.cfg.connectivity,
                       p_intended=self.cfg.p_intended,
                       living_cost=self.cfg.living_cost * grid.resolution)
        res = value_iteration(mdp, tol=self.cfg.tol, max_sweeps=self.cfg.max_sweeps)
        return Plan(grid, target, goal, mdp, res, map_version)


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


@dataclass
class StepOutput:
    """What the agent does in answer to one pose estimate.

    Attributes:
        v, w: the command (m/s, rad/s).
        confirmed: the target confirmed in this step, if any.
        path: (L, 2) m, the plan from the robot's cell, when it changed (else None).
        events: (level, key, message) tuples to log (``key`` for throttling).
        mode: ``idle`` | ``drive`` | ``recover`` | ``arrived``.
    """

    v: float = 0.0
    w: float = 0.0
    confirmed: Target | None = None
    path: np.ndarray | None = None
    events: list[tuple[str, str, str]] = field(default_factory=list)
    mode: str = "idle"


class MdpAgentCore:
    """The MDP agent's behaviour (see the module docstring)."""

    def __init__(self, cfg: AgentConfig) -> None:
        cfg.validate()
        self.cfg = cfg
        self.queue = TargetQueue(cfg.confirm_radius)
        self.planner = GridPlanner(cfg)
        self.grid: GridMap | None = None
        self.map_version = 0
        self.plan: Plan | None = None
        self.particles: np.ndarray | None = None  # (N, 2) m
        self.particles_t: float = -math.inf
        self._path_key: tuple | None = None
        self.replans = 0

    # ------------------------------------------------------------ inputs
    def set_map(self, grid: GridMap) -> bool:
        """Use a new map; returns True when it differs from the current one (re-plan)."""
        if grid.same_as(self.grid):
            return False
        self.grid = grid
        self.map_version += 1
        return True

    def offer_report(self, target: Target) -> str:
        """A reported source: ``queued``, or why it is ignored."""
        why = check_report(self.grid, target.x, target.y)
        if why is not None:
            return why
        return self.queue.offer(target)

    def set_particles(self, xy: np.ndarray, t: float) -> None:
        """The latest particle cloud, (N, 2) m, stamped ``t`` s."""
        self.particles = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        self.particles_t = float(t)

    # ------------------------------------------------------------ behaviour
    def _ensure_plan(self, out: StepOutput, x: float, y: float) -> Plan | None:
        """The plan to the current target, planning (and abandoning targets that have no
        plan or cannot be reached from the robot's position) as needed."""
        assert self.grid is not None
        while True:
            target = self.queue.next()
            if target is None:
                self.plan = None
                return None
            p = self.plan
            if p is not None and p.target is target and p.map_version == self.map_version:
                return p
            res = self.planner.plan(self.grid, target, self.map_version)
            self.replans += 1
            if isinstance(res, str) or not res.usable(self._start_state(res, x, y)):
                why = res if isinstance(res, str) else "unreachable from the robot's position"
                self.plan = None
                self.queue.abandon_current()
                out.events.append(("warn", "abandon",
                                   f"abandoning target ({target.x:.2f}, {target.y:.2f}): {why}"))
                continue
            self.plan = res
            self._path_key = None
            out.events.append((
                "info", "plan",
                f"planned to ({target.x:.2f}, {target.y:.2f}) from {target.report_robot or '?'}"
                f"#{target.report_id}: {res.result.sweeps} sweeps, "
                f"{res.result.total_time_s * 1e3:.1f} ms"))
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

    def step(self, x: float, y: float, yaw: float, t: float) -> StepOutput:
        """Answer one pose estimate (x, y m, yaw rad, stamped t s) with a command."""
        out = StepOutput()
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(yaw)):
            out.events.append(("warn", "bad_pose", "non-finite pose estimate: idling"))
            return out
        if self.grid is None:
            return out
        plan = self._ensure_plan(out, x, y)
        if plan is None:
            if self._path_key != ("idle",):
                self._path_key = ("idle",)
                out.path = np.zeros((0, 2))
            return out
        target = plan.target
        if target.distance(x, y) <= self.cfg.confirm_radius:
            out.confirmed = self.queue.confirm_current()
            out.mode = "arrived"
            out.events.append(("info", "confirm",
                               f"arrived at ({target.x:.2f}, {target.y:.2f}): confirmed"))
            self.plan = None
            nxt = self._ensure_plan(out, x, y)
            if nxt is None and self._path_key != ("idle",):
                self._path_key = ("idle",)
                out.path = np.zeros((0, 2))
            return out
        s = plan.state_at(x, y)
        out.mode = "drive"
        if not plan.usable(s):
            s_rec = self._recovery_state(plan, x, y)
            if s_rec < 0:
                out.events.append(("warn", "stuck", "no usable cell to recover to"))
                return out
            r, c = plan.mdp.cells[s_rec]
            out.mode = "recover"
            out.events.append(("warn", "recover",
                               "pose estimate off the usable cells: heading to the nearest one"))
            waypoint = plan.grid.centre(int(c), int(r))
            out.v, out.w = twist_towards((x, y, yaw), waypoint, self.cfg)
            self._update_path(out, plan, s_rec)
            return out
        if plan.mdp.goal[s]:
            waypoint = (target.x, target.y)
            boost = False
        else:
            a = -1
            if self.cfg.action_selection == "qmdp":
                a = self._qmdp_action(plan, t)
            if a < 0:
                a = int(plan.result.policy[s])
                r, c = plan.mdp.cells[plan.mdp.succ[a, s]]
                waypoint = plan.grid.centre(int(c), int(r))
            else:
                dc, dr = plan.mdp.moves[a]
                step = plan.grid.resolution / math.hypot(dc, dr)
                waypoint = (x + dc * step, y + dr * step)
            nxt = int(plan.mdp.succ[a, s])
            if plan.mdp.goal[nxt]:
                waypoint = (target.x, target.y)
            boost = (self.cfg.use_thrust2
                     and plan.straight_ahead(s) >= self.cfg.boost_distance
                     and target.distance(x, y) > self.cfg.boost_distance + self.cfg.confirm_radius)
        v, w = twist_towards((x, y, yaw), waypoint, self.cfg, boost=boost)
        if boost and abs(w) >= 0.5 * self.cfg.max_turn_rate:
            v = min(v, self.cfg.thrust1)  # do not turn fast at thrust 2
        out.v, out.w = v, w
        self._update_path(out, plan, s)
        return out

    def _update_path(self, out: StepOutput, plan: Plan, s: int) -> None:
        key = (id(plan), s)
        if key != self._path_key:
            self._path_key = key
            out.path = plan.path_xy(s)
