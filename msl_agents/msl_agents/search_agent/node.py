"""The ``search-agent`` node: one search robot (or a team-coupled team) per process.

Thin shell around :class:`msl_agents.search_agent.core.SearchAgentCore`: it
converts messages, pairs each robot's gradient with its pose estimate of the same
stamp (:class:`~msl_agents.search_agent.ticks.TickPairer`), calls the core once per
tick and publishes. Parameters: :class:`~msl_agents.search_agent.config.SearchAgentConfig`
(``config/search_agent.yaml``).

Subscribes (relative names resolve in the robot's namespace ``/agent_k``):
``gradient`` (GradientReading) and ``pose`` (PoseWithCovarianceStamped: the pose
*estimate*, never ground truth), both with ``sensor_qos``; ``/map`` (latched);
``/coverage_map`` (transient local: a late or restarted agent gets every peer's
latest map); ``/sources/reported`` and ``/sources/confirmed`` (known sources).

Publishes ``cmd_vel`` (TwistStamped, one decision per tick, stamped with the
reading's stamp: lockstep; a re-sent reading of the last answered tick, as the
simulator's first-tick handshake sends, gets the same command again),
``/coverage_map`` (its copy, when it changed, at most every ``COVERAGE_PERIOD_S``) and
``/sources/reported`` (the detector's reports, stamped with the reading's stamp, frame
map, status REPORTED). Within a tick the coverage map and reports go out before the
command, so they are on their way before the simulator advances.

Run: ``search-agent --ros-args -r __ns:=/agent_0 -p team_size:=2 -p use_sim_time:=true``;
team-coupled: ``search-agent --ros-args -p strategy:=pso -p robots:=[agent_0,agent_1]``.
"""

from __future__ import annotations

import sys

import numpy as np
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped
from nav_msgs.msg import OccupancyGrid
from rclpy.node import Node

from msl_agents.search_agent import config as K
from msl_agents.search_agent import messages as M
from msl_agents.search_agent.core import Reading, SearchAgentCore, StepResult
from msl_agents.search_agent.ticks import Tick, TickPairer
from msl_interfaces.msg import GradientReading, SourceReport
from msl_runtime import contract as C
from msl_runtime import params as P
from msl_runtime.grid import GridMap
from msl_runtime.msgconv import grid_from_msg, grid_to_msg
from msl_runtime.ros_common import (
    NodeStartGate,
    Throttle,
    fast_publisher,
    from_time_msg,
    qos,
    spin_node,
    stamp_ns,
)
from msl_runtime.ros_common import to_time_msg as _time
from msl_runtime.start_gate import Need

#: /coverage_map publisher: latched like contract.COVERAGE_MAP, with a writer history
#: deep enough that no publication is overwritten before every peer has it (a lost
#: intermediate map would change *when* peers merge what it carried).
COVERAGE_PUB = C.QosSpec(C.Reliability.RELIABLE, C.Durability.TRANSIENT_LOCAL, 10)
#: /coverage_map subscription: a burst of latched maps from every peer at start-up.
COVERAGE_SUB = C.QosSpec(C.Reliability.RELIABLE, C.Durability.TRANSIENT_LOCAL, 100)


class SearchAgentNode(Node):
    """See the module docstring."""

    def __init__(self, **node_kwargs: object) -> None:  # e.g. cli_args (msl-container)
        super().__init__(K.NODE_NAME, **node_kwargs)
        P.declare(self, K.SearchAgentConfig)
        self.cfg: K.SearchAgentConfig = P.read(self, K.SearchAgentConfig)
        ns = self.get_namespace()
        self.team_index, self.team_size = K.team_indices(self.cfg, ns)
        self.names = [r or ns.strip("/").split("/")[-1] for r in self.cfg.robots]
        self.strategy = K.make_strategy(self.cfg)  # fail fast on a bad policy (exit 2)
        self.detector = K.make_detector(self.cfg)
        self.throttle = Throttle(2.0)
        self.pairer: TickPairer[Reading, np.ndarray] = TickPairer(len(self.names),
                                                                  self.cfg.max_pending)
        self.grid: GridMap | None = None
        self.core: SearchAgentCore | None = None
        self.waiting: list[Tick] = []  # released before /map arrived
        self.early: list[tuple[str, object]] = []  # coverage/reports before the core exists
        self.report_ids = [self.cfg.report_id_base] * len(self.names)
        self.last_cmd: list[TwistStamped | None] = [None] * len(self.names)
        self.stamps = {}  # tick stamp (ns) -> builtin_interfaces/Time of the reading
        self.pub_cmd = [fast_publisher(self, TwistStamped, self._topic(r, C.CMD_VEL),
                                       C.CMD_VEL.qos) for r in self.cfg.robots]
        self.pub_cov = fast_publisher(self, OccupancyGrid, C.COVERAGE_MAP.name, COVERAGE_PUB)
        self.pub_rep = fast_publisher(self, SourceReport, C.SOURCES_REPORTED.name,
                                      C.SOURCES_REPORTED.qos)
        sensor = qos(C.sensor_subscription(self.cfg.sensor_qos))
        for i, robot in enumerate(self.cfg.robots):
            self.create_subscription(GradientReading, self._topic(robot, C.GRADIENT),
                                     lambda m, i=i: self._on_gradient(i, m), sensor)
            self.create_subscription(PoseWithCovarianceStamped, self._topic(robot, C.POSE),
                                     lambda m, i=i: self._on_pose(i, m), sensor)
        self.create_subscription(OccupancyGrid, C.MAP.name, self._on_map, qos(C.MAP.qos))
        sub_cov = self.create_subscription(OccupancyGrid, C.COVERAGE_MAP.name,
                                           self._on_coverage, qos(COVERAGE_SUB))
        sub_rep = self.create_subscription(SourceReport, C.SOURCES_REPORTED.name,
                                           lambda m: self._on_source(m, confirmed=False),
                                           qos(C.SOURCES_REPORTED.qos))
        sub_conf = self.create_subscription(SourceReport, C.SOURCES_CONFIRMED.name,
                                            lambda m: self._on_source(m, confirmed=True),
                                            qos(C.SOURCES_CONFIRMED.qos))
        s, d = self.cfg.wait_searchers, self.cfg.wait_deciders
        rep, cov = C.SOURCES_REPORTED.name, C.COVERAGE_MAP.name
        self.gate = NodeStartGate(self, [  # see SearchAgentConfig.wait_searchers
            Need(f"writers of {rep}", sub_rep.get_publisher_count, s),
            Need(f"readers of {rep}", self.pub_rep.get_subscription_count,
                 s + d + 1 if s else 0),  # + the simulator's referee
            Need(f"writers of {cov}", sub_cov.get_publisher_count, s),
            Need(f"readers of {cov}", self.pub_cov.get_subscription_count, s),
            Need(f"writers of {C.SOURCES_CONFIRMED.name}", sub_conf.get_publisher_count, d)],
            self.cfg.match_timeout, on_open=self._flush_waiting)
        self.get_logger().info(
            f"search agent {self.names} (team index {list(self.team_index)} of "
            f"{self.team_size}): strategy {self.cfg.strategy}, detector {self.cfg.detector}, "
            f"seed {self.cfg.seed}, sensor QoS {self.cfg.sensor_qos}")

    @staticmethod
    def _topic(robot: str, spec: C.TopicSpec) -> str:
        return C.robot_topic(robot, spec) if robot else spec.name

    def _warn(self, key: str, text: str) -> None:
        if self.throttle(key):
            self.get_logger().warning(text)

    # ------------------------------------------------------------ inputs
    def _on_map(self, msg: OccupancyGrid) -> None:
        try:
            gm = grid_from_msg(msg)
        except ValueError as exc:
            self._warn("map", f"dropping malformed /map: {exc}")
            return
        if self.grid is not None:
            same = (gm.grid.shape == self.grid.grid.shape and gm.resolution == self.grid.resolution
                    and np.array_equal(gm.grid, self.grid.grid))
            if not same:
                self._warn("map_changed", "/map changed during the mission: keeping the first")
            return
        self.grid = gm
        self._flush_waiting()

    def _flush_waiting(self) -> None:
        """Handle the ticks held until /map came and the team's topics matched."""
        if self.grid is None or not self.gate.poll():
            return
        waiting, self.waiting = self.waiting, []
        for tick in waiting:
            self._handle(tick)

    def _on_gradient(self, i: int, msg: GradientReading) -> None:
        try:
            rd = M.reading_from_msg(msg)
            if self.core is not None:
                self.core.check_reading(rd)
        except ValueError as exc:
            self._warn(f"grad{i}", f"dropping malformed gradient of {self.names[i]}: {exc}")
            return
        if not self._repeat(i, msg):
            self._released(self.pairer.add_gradient(i, self._stamp(msg), rd))

    def _on_pose(self, i: int, msg: PoseWithCovarianceStamped) -> None:
        try:
            pose = M.pose_from_msg(msg)
        except ValueError as exc:
            self._warn(f"pose{i}", f"dropping malformed pose of {self.names[i]}: {exc}")
            return
        if not self._repeat(i, msg):
            self._released(self.pairer.add_pose(i, self._stamp(msg), pose))

    def _repeat(self, i: int, msg: object) -> bool:
        """A re-sent reading of the tick robot ``i`` answered last (the simulator re-sends its
        first tick until every robot answered): answer again with the same command."""
        last = self.last_cmd[i]
        if last is None or stamp_ns(msg.header.stamp) != stamp_ns(last.header.stamp):
            return False
        self.pub_cmd[i].publish(last)
        return True

    def _stamp(self, msg: object) -> int:
        ns = stamp_ns(msg.header.stamp)
        self.stamps.setdefault(ns, msg.header.stamp)
        return ns

    def _on_coverage(self, msg: OccupancyGrid) -> None:
        if self.core is None:
            self.early.append(("coverage", msg))
            del self.early[:-4 * self.cfg.max_pending]
            return
        try:
            values, stamp = M.coverage_from_msg(msg, self.grid)
            on_time = self.core.receive_coverage(values, stamp)
        except ValueError as exc:
            self._warn("coverage", f"dropping malformed /coverage_map: {exc}")
            return
        if not on_time:
            self._warn("coverage_late", "a peer's /coverage_map arrived after its merge tick "
                       f"({self.core.late_maps} so far): this run is not reproducible")

    def _on_source(self, msg: SourceReport, confirmed: bool) -> None:
        want = SourceReport.STATUS_CONFIRMED if confirmed else SourceReport.STATUS_REPORTED
        try:
            stamp, x, y = M.source_from_msg(msg, want)
        except ValueError as exc:
            self._warn(f"source{confirmed}", f"dropping malformed source message: {exc}")
            return
        if not confirmed and msg.robot in self.names:
            return  # our own report: the core added it when it was made
        if self.core is None:
            self.early.append(("confirmed" if confirmed else "reported", msg))
            del self.early[:-4 * self.cfg.max_pending]
            return
        add = self.core.receive_confirmation if confirmed else self.core.receive_report
        if not add(stamp, x, y):
            self._warn("source_late", f"a source message stamped {stamp:.3f} s arrived after "
                       f"its lag ({self.core.late_events} so far): this run is not reproducible")

    # ------------------------------------------------------------ ticks
    def _released(self, ticks: list[Tick]) -> None:
        for tick in ticks:
            if not tick.any_complete:
                self._warn("incomplete", f"tick {tick.stamp_ns * 1e-9:.3f} s given up: no "
                           "pose estimate or no reading of its stamp came")
                self.stamps.pop(tick.stamp_ns, None)
                continue
            if self.grid is None or not self.gate.poll():
                self.waiting.append(tick)
                del self.waiting[:-self.cfg.max_pending]
                continue
            self._handle(tick)

    def _make_core(self, first: Reading) -> None:
        seed = self.cfg.seed
        self.core = SearchAgentCore(
            self.grid, self.strategy, self.detector, self.cfg.limits(), first,
            self.team_index, self.team_size,
            np.random.default_rng([seed, K.STRATEGY_STREAM]),
            np.random.default_rng([seed, K.DETECTOR_STREAM]))
        early, self.early = self.early, []
        for kind, msg in early:
            if kind == "coverage":
                self._on_coverage(msg)
            else:
                self._on_source(msg, confirmed=kind == "confirmed")

    def _handle(self, tick: Tick) -> None:
        stamp = self.stamps.pop(tick.stamp_ns, None) or _time(tick.stamp_ns * 1e-9)
        for s in [s for s in self.stamps if s < tick.stamp_ns]:
            del self.stamps[s]
        if self.core is None:
            self._make_core(next(g for g in tick.gradients if g is not None))
            self.get_logger().info(f"first tick handled: t = {from_time_msg(stamp):.3f} s")
        grads = [g if c else None for g, c in zip(tick.gradients, tick.complete, strict=True)]
        try:
            for g in grads:
                if g is not None:
                    self.core.check_reading(g)
        except ValueError as exc:
            self._warn("rays", f"tick dropped: {exc}")
            return
        res = self.core.step(from_time_msg(stamp), grads, list(tick.poses))
        self._publish(stamp, tick, res)

    def _publish(self, stamp: object, tick: Tick, res: StepResult) -> None:
        for _r, values in res.coverage:
            msg = grid_to_msg(self.grid, values)
            msg.header.stamp = stamp
            self.pub_cov.publish(msg)
        for d in res.detections:
            robot = self.names[d.robot]
            self.pub_rep.publish(M.report_msg(stamp, d, robot, self.report_ids[d.robot]))
            self.report_ids[d.robot] += 1
            self.get_logger().info(f"{robot} reports a source at ({d.x:.2f}, {d.y:.2f}) "
                                   f"± {d.position_std:.2f} m, concentration "
                                   f"{d.concentration:.3f}")
        for r, robot in enumerate(self.cfg.robots):
            if tick.complete[r]:
                cmd = M.cmd_msg(stamp, C.base_frame(robot or self.names[r]), res.cmd[r, 0],
                                res.cmd[r, 1])
                self.last_cmd[r] = cmd
                self.pub_cmd[r].publish(cmd)


def main(args: list[str] | None = None) -> int:
    """Entry point ``search-agent``."""
    return spin_node(SearchAgentNode, "search-agent", args,
                     schema=(K.SearchAgentConfig, K.PARAM_KEY))


if __name__ == "__main__":
    sys.exit(main())
