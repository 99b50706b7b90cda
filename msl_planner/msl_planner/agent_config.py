"""Parameters of the MDP agent (node parameters; defaults mirrored in ``config/mdp_agent.yaml``)."""

from __future__ import annotations

from dataclasses import dataclass

from msl_planner.errors import ParameterError
from msl_planner.targets import ORDERS
from msl_planner.verify import VerifyParams

SENSOR_QOS = ("best_effort", "reliable")


@dataclass(frozen=True)
class AgentConfig:
    """Parameters of the MDP agent.

    Attributes:
        robot: name used in ``SourceReport.robot`` of decisions; "" = the node's
            namespace (``mdp_agent``).
        confirm_radius: m; arrival (and duplicate) distance; match the scenario's
            ``mission.confirm_radius``.
        thrust1: m/s, forward speed of thrust 1.
        thrust2_factor: thrust 2 = factor × thrust 1.
        use_thrust2: drive at thrust 2 on straight stretches of the plan.
        boost_distance: m of straight plan ahead (and distance to the goal)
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
        order: ``fifo`` (first found, first served, §7.2) or ``nearest`` (the
            pending target with the shortest path from the robot).
        verify: check each target with the own gradient sensor before confirming
            (:mod:`msl_planner.verify`); False confirms on arrival at the report.
        verify_turn: rad turned in place per look (the rays span ±90°; the readings
            of the approach cover the rest).
        verify_approach: m; with ``verify`` the agent drives this close to the report
            before its first look.
        verify_memory: s of readings before a look (the approach) that the look uses.
        verify_min_ratio: a peak must read at least this fraction of the report's
            concentration.
        verify_snr: ... and at least this many sensor noise std.
        verify_settle: m; a peak estimate this close to the look position ends the
            refinement.
        verify_max_looks: looks per target at most.
        verify_search_radius: m; the peak must lie within this distance of the report.
        refine_tolerance: m; arrival distance at a refinement point.
        stall_time: s of sim time without progress towards the goal before the
            watchdog re-plans around the blocked cells.
        stall_progress: m the cost to go must drop by within ``stall_time``.
        max_stalls: stalls per target before it is dropped as unreachable.
        block_ahead: m of plan ahead of the robot marked blocked on a stall.
        backup_time: s of reversing at half thrust 1 after a stall.
        current_compensation: after a stall in a current (the drift of the own poses
            against the own commands, :mod:`msl_planner.drift`) of at least
            ``current_threshold`` × thrust 1, steer the rest of the way to the target
            with the crab angle at up to thrust 2.
        current_threshold: fraction of thrust 1.
        current_tau: s, time constant of the drift estimate.
        peers: names of the other robots whose ``/<peer>/pose`` the node follows ("" =
            none); a stall with one within ``peer_radius`` m re-plans around it for
            ``robot_block_time`` s and does not count towards ``max_stalls``.
        peer_radius: m.
        robot_radius: m, of every robot (cells within two radii of a peer are blocked).
        robot_block_time: s a peer's cells stay blocked.
        return_home: when idle, drive back to the first pose (the deployment point).
        gradient_wait: wall s a pose waits for the gradient reading of its stamp
            before it is answered without it (node only; lockstep delivers the
            reading before the pose, so this only matters when the sensor is lost).
        sensor_qos: ``best_effort`` (accepts both kinds of publishers) or
            ``reliable`` (lockstep: a lost reading would stall a tick) for the
            pose and gradient subscriptions.
        wait_searchers: writers of ``/sources/reported`` in the mission (msl-mission
            sets it in lockstep; 0 = do not wait): the first pose is answered only once
            the node's report subscription has matched that many and its decision
            publishers the simulator's readers (so no report of the first ticks reaches
            the agent late), or ``match_timeout`` wall s passed.
        match_timeout: wall s the first answer waits for those matches at most.
        resume_file: a JSON file with the decisions and reports of an earlier run
            (written by msl-mission when it restarts the agent); "" = a fresh start.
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
    order: str = "fifo"
    verify: bool = True
    verify_turn: float = 1.6
    verify_approach: float = 0.4
    verify_memory: float = 3.0
    verify_min_ratio: float = 0.5
    verify_snr: float = 5.0
    verify_settle: float = 0.6
    verify_max_looks: int = 4
    verify_search_radius: float = 3.0
    refine_tolerance: float = 0.25
    stall_time: float = 6.0
    stall_progress: float = 0.5
    max_stalls: int = 3
    block_ahead: float = 1.5
    backup_time: float = 1.0
    current_compensation: bool = True
    current_threshold: float = 0.4
    current_tau: float = 10.0
    peers: tuple[str, ...] = ("",)
    peer_radius: float = 1.5
    robot_radius: float = 0.2
    robot_block_time: float = 15.0
    return_home: bool = True
    gradient_wait: float = 0.25
    sensor_qos: str = "best_effort"
    wait_searchers: int = 0
    match_timeout: float = 15.0
    resume_file: str = ""
    throttle_s: float = 2.0

    def validate(self) -> None:
        """Raise :class:`ParameterError` naming the first bad field."""
        positive = ("confirm_radius", "thrust1", "turn_step", "dt", "heading_gain", "tol",
                    "throttle_s", "turn_in_place", "verify_turn", "verify_settle",
                    "verify_approach", "verify_search_radius", "refine_tolerance", "stall_time",
                    "peer_radius", "robot_radius", "robot_block_time", "current_tau")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ParameterError(name, f"must be > 0, got {getattr(self, name)!r}")
        nonneg = ("boost_distance", "particles_max_age", "living_cost", "verify_min_ratio",
                  "verify_memory",
                  "verify_snr", "stall_progress", "block_ahead", "backup_time", "gradient_wait",
                  "wait_searchers", "match_timeout", "current_threshold")
        for name in nonneg:
            if not getattr(self, name) >= 0:
                raise ParameterError(name, f"must be >= 0, got {getattr(self, name)!r}")
        if self.thrust2_factor < 1.0:
            raise ParameterError("thrust2_factor", f"must be >= 1, got {self.thrust2_factor!r}")
        if self.connectivity not in (4, 8):
            raise ParameterError("connectivity", f"must be 4 or 8, got {self.connectivity!r}")
        if not 0.0 < self.p_intended <= 1.0:
            raise ParameterError("p_intended", f"must be in (0, 1], got {self.p_intended!r}")
        for name in ("max_sweeps", "verify_max_looks", "max_stalls"):
            if getattr(self, name) <= 0:
                raise ParameterError(name, f"must be > 0, got {getattr(self, name)!r}")
        if not 0 < self.occupied_threshold <= 100:
            raise ParameterError("occupied_threshold", "must be in [1, 100]")
        choices = (("action_selection", ("policy", "qmdp")), ("order", ORDERS),
                   ("sensor_qos", SENSOR_QOS))
        for name, allowed in choices:
            if getattr(self, name) not in allowed:
                raise ParameterError(name, f"must be one of {list(allowed)}, got "
                                           f"{getattr(self, name)!r}")

    @property
    def max_turn_rate(self) -> float:
        """rad/s, the largest |ω|."""
        return self.turn_step / self.dt

    @property
    def thrust2(self) -> float:
        """m/s, forward speed of thrust 2."""
        return self.thrust1 * self.thrust2_factor

    @property
    def look_ticks(self) -> int:
        """Ticks of one look: readings taken while turning ``verify_turn`` rad."""
        return int(-(-self.verify_turn // self.turn_step)) + 1

    @property
    def verify_params(self) -> VerifyParams:
        """The thresholds of :func:`msl_planner.verify.judge`."""
        return VerifyParams(self.verify_min_ratio, self.verify_snr, self.verify_settle,
                            self.verify_max_looks, self.verify_search_radius,
                            self.confirm_radius)
