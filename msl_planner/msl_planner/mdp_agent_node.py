"""The MDP-agent node: homing to reported sources, checked with its own sensor (§7.2).

Thin shell around :class:`msl_planner.agent_core.MdpAgentCore`. It converts
messages and publishes; the behaviour (queue, planning, watchdog, the sensor
check, move → twist) lives in the core.

Subscribes (relative names resolve in the robot's namespace, default ``/mdp_agent``):

* ``/map`` (OccupancyGrid, latched): re-plans when it changes;
* ``/sources/reported`` (SourceReport): targets; a report stamped s takes effect
  at the pose stamped >= s + ``REPORT_LAG_S`` (deterministic in lockstep);
* ``pose`` (PoseWithCovarianceStamped): answered with one ``cmd_vel`` each,
  stamped with the pose's stamp (lockstep), zero when idle;
* ``gradient`` (GradientReading), with ``verify``: the reading of a pose's stamp is
  handled with that pose (a pose waits for it at most ``gradient_wait`` wall s);
* ``/<peer>/pose`` of each of ``peers``: planned around when they block the way;
* ``particles`` (PoseArray), only with ``action_selection:=qmdp``.

Publishes ``cmd_vel`` (TwistStamped), ``plan`` (nav_msgs/Path, latched),
``/sources/confirmed`` (status CONFIRMED, at the peak it found) and
``/sources/rejected`` (status REJECTED or UNREACHABLE, with the reason). It never
subscribes to ground truth.

Run: ``mdp-agent --ros-args -r __ns:=/mdp_agent -p use_sim_time:=true``
(parameters: ``config/mdp_agent.yaml``).
"""

from __future__ import annotations

import math
import sys
import time
from collections import OrderedDict, deque

import numpy as np
from geometry_msgs.msg import PoseArray, PoseWithCovarianceStamped, TwistStamped
from nav_msgs.msg import OccupancyGrid, Path
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.node import Node

from msl_interfaces.msg import GradientReading, SourceReport
from msl_planner.agent_core import AgentConfig, Decision, MdpAgentCore, StepOutput, Target
from msl_planner.agent_messages import decision_msg, gradient_sample, path_msg
from msl_planner.targets import STATUS_OF, Outcome, load_resume
from msl_planner.verify import GradientSample
from msl_runtime import contract as C
from msl_runtime import params as P
from msl_runtime.msgconv import grid_from_msg, pose_xyyaw
from msl_runtime.ros_common import (
    NodeStartGate,
    Throttle,
    fast_publisher,
    from_time_msg,
    qos,
    spin_node,
    stamp_ns,
)
from msl_runtime.start_gate import Need

NODE_NAME = "mdp_agent"
#: SourceReport.status of each outcome (tests/test_mdp_agent_cli.py checks the constants)
STATUS = STATUS_OF
#: Event keys logged every time (the rest is throttled per key).
UNTHROTTLED = ("plan", "confirm", "reject", "abandon", "queued", "look", "refine", "stall")
#: A pose stamped this much before the last one means time restarted (a replay loop).
REPLAY_JUMP_NS = 1_000_000_000
#: Gradient readings kept by stamp for their poses.
MAX_READINGS = 64


class MdpAgentNode(Node):
    """See the module docstring."""

    def __init__(self, **node_kwargs: object) -> None:  # e.g. cli_args (msl-container)
        super().__init__(NODE_NAME, namespace=C.MDP_AGENT, **node_kwargs)
        P.declare(self, AgentConfig)
        self.cfg: AgentConfig = P.read(self, AgentConfig)
        self.robot = self.cfg.robot or self.get_namespace().strip("/").split("/")[-1] \
            or C.MDP_AGENT
        self.core = MdpAgentCore(self.cfg)
        self.throttle = Throttle(self.cfg.throttle_s)
        self.decision_seq = 0
        if self.cfg.resume_file:
            self.decision_seq, closed, reports = load_resume(self.cfg.resume_file)
            queued = self.core.resume(closed, reports)
            self.get_logger().info(
                f"resumed from {self.cfg.resume_file}: {len(closed)} decision(s), "
                f"{len(reports)} report(s), {queued} target(s) queued, next id "
                f"{self.decision_seq}")
        self._readings: OrderedDict[int, GradientSample] = OrderedDict()
        self._poses: deque[tuple[int, PoseWithCovarianceStamped, float]] = deque()
        self._last_cmd: TwistStamped | None = None
        self.pub_cmd = fast_publisher(self, TwistStamped, C.CMD_VEL.name, C.CMD_VEL.qos)
        self.pub_plan = fast_publisher(self, Path, C.PLAN.name, C.PLAN.qos)
        self.pub_decision = {
            Outcome.CONFIRMED: fast_publisher(self, SourceReport, C.SOURCES_CONFIRMED.name,
                                              C.SOURCES_CONFIRMED.qos),
            Outcome.REJECTED: fast_publisher(self, SourceReport, C.SOURCES_REJECTED.name,
                                             C.SOURCES_REJECTED.qos)}
        self.pub_decision[Outcome.UNREACHABLE] = self.pub_decision[Outcome.REJECTED]
        sensor = qos(C.sensor_subscription(self.cfg.sensor_qos))
        self.create_subscription(OccupancyGrid, C.MAP.name, self._on_map, qos(C.MAP.qos))
        sub_rep = self.create_subscription(SourceReport, C.SOURCES_REPORTED.name,
                                           self._on_report, qos(C.SOURCES_REPORTED.qos))
        self.create_subscription(PoseWithCovarianceStamped, C.POSE.name, self._on_pose, sensor)
        if self.cfg.verify:
            self.create_subscription(GradientReading, C.GRADIENT.name, self._on_gradient,
                                     sensor)
            wall = Clock(clock_type=ClockType.STEADY_TIME)
            self.create_timer(max(self.cfg.gradient_wait / 2, 0.01), self._drain, clock=wall)
        for peer in (p for p in self.cfg.peers if p and p != self.robot):
            self.create_subscription(PoseWithCovarianceStamped, C.robot_topic(peer, C.POSE),
                                     lambda m, peer=peer: self._on_peer(peer, m), sensor)
        if self.cfg.action_selection == "qmdp":
            self.create_subscription(PoseArray, C.PARTICLES.name, self._on_particles,
                                     qos(C.PARTICLES.qos))
        self.gate = self._start_gate(sub_rep)
        self.get_logger().info(
            f"MDP agent {self.robot}: confirm radius {self.cfg.confirm_radius} m, thrust1 "
            f"{self.cfg.thrust1} m/s, |w| <= {self.cfg.max_turn_rate:.2f} rad/s, "
            f"{self.cfg.connectivity} moves, p_intended {self.cfg.p_intended}, "
            f"action selection {self.cfg.action_selection}, order {self.cfg.order}, "
            f"sensor check {'on' if self.cfg.verify else 'off'}")

    def _start_gate(self, sub_rep: object) -> NodeStartGate:
        """The first answer waits until the team's report writers and the simulator's
        decision readers matched: see msl_runtime.start_gate."""
        n = self.cfg.wait_searchers
        conf, rej = (self.pub_decision[o] for o in (Outcome.CONFIRMED, Outcome.REJECTED))
        return NodeStartGate(self, [
            Need(f"writers of {C.SOURCES_REPORTED.name}", sub_rep.get_publisher_count, n),
            Need(f"readers of {C.SOURCES_CONFIRMED.name}", conf.get_subscription_count,
                 1 if n else 0),
            Need(f"readers of {C.SOURCES_REJECTED.name}", rej.get_subscription_count,
                 1 if n else 0)], self.cfg.match_timeout, on_open=self._drain)

    # ------------------------------------------------------------ logging
    def _log(self, level: str, key: str, text: str) -> None:
        """Log an event; decisions and plans always, other warnings throttled per key.
        (rclpy fixes the severity of each call site: one call per severity.)"""
        if key not in UNTHROTTLED and not self.throttle(key):
            return
        if level == "warn":
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    # ------------------------------------------------------------ callbacks
    def _on_map(self, msg: OccupancyGrid) -> None:
        try:
            grid = grid_from_msg(msg, self.cfg.occupied_threshold, self.cfg.unknown_is_obstacle)
        except ValueError as exc:
            self._log("warn", "bad_map", f"dropping malformed /map: {exc}")
            return
        if self.core.set_map(grid):
            rows, cols = grid.grid.shape
            self.get_logger().info(f"map {cols}x{rows} cells at {grid.resolution} m "
                                   f"(version {self.core.map_version}): re-planning")

    def _on_report(self, msg: SourceReport) -> None:
        x, y = float(msg.position.x), float(msg.position.y)
        frame = msg.header.frame_id
        if frame not in ("", C.MAP_FRAME):
            self._log("warn", "report_frame",
                      f"ignoring report from {msg.robot!r} in frame {frame!r} (expected map)")
            return
        if not (math.isfinite(x) and math.isfinite(y)):
            self._log("warn", "report_nan", f"ignoring report {msg.robot}#{msg.id}: "
                                            "non-finite position")
            return
        t = Target(x, y, report_robot=str(msg.robot), report_id=int(msg.id),
                   position_std=float(msg.position_std) if math.isfinite(msg.position_std)
                   else 0.0,
                   concentration=float(msg.concentration) if math.isfinite(msg.concentration)
                   else 0.0,
                   received_s=from_time_msg(msg.header.stamp))
        if not self.core.receive_report(t):
            self._log("warn", "report_late",
                      f"report {t.label} stamped {t.received_s:.2f} s arrived after its lag "
                      f"({C.REPORT_LAG_S} s): this run is not reproducible")

    def _on_particles(self, msg: PoseArray) -> None:
        n = len(msg.poses)
        if n == 0:
            return
        xy = np.fromiter((c for p in msg.poses for c in (p.position.x, p.position.y)),
                         dtype=np.float64, count=2 * n).reshape(n, 2)
        self.core.set_particles(xy, from_time_msg(msg.header.stamp))

    def _on_peer(self, peer: str, msg: PoseWithCovarianceStamped) -> None:
        p = msg.pose.pose.position
        self.core.set_peer(peer, from_time_msg(msg.header.stamp), float(p.x), float(p.y))

    def _on_gradient(self, msg: GradientReading) -> None:
        try:
            reading = gradient_sample(msg)
        except ValueError as exc:
            self._log("warn", "bad_gradient", f"dropping malformed gradient reading: {exc}")
            return
        self._readings[stamp_ns(msg.header.stamp)] = reading
        while len(self._readings) > MAX_READINGS:
            self._readings.popitem(last=False)
        self._drain()

    def _on_pose(self, msg: PoseWithCovarianceStamped) -> None:
        self._poses.append((stamp_ns(msg.header.stamp), msg, time.monotonic()))
        self._drain()

    def _drain(self) -> None:
        """Answer the waiting poses in order: each with the reading of its stamp, or
        without it once a newer pose waits or ``gradient_wait`` wall s passed."""
        if not self.gate.poll():
            return  # the poses wait (the simulator re-sends its first tick meanwhile)
        now = time.monotonic()
        while self._poses:
            st, msg, arrived = self._poses[0]
            if self._answered(st):
                self._poses.popleft()
                self._step(msg, None)  # a re-sent pose: the same command again
                continue
            reading = self._readings.pop(st, None) if self.cfg.verify else None
            if (self.cfg.verify and reading is None and len(self._poses) == 1
                    and now - arrived < self.cfg.gradient_wait):
                return
            self._poses.popleft()
            if self.cfg.verify and reading is None:
                self._log("warn", "no_gradient", f"no gradient reading stamped like the pose "
                                                 f"{st * 1e-9:.2f} s: answering without it")
            self._step(msg, reading)

    def _answered(self, st: int) -> bool:
        """A pose stamped ``st`` ns was answered already (not a replay restart)."""
        last = stamp_ns(self._last_cmd.header.stamp) if self._last_cmd is not None else -1
        return last - REPLAY_JUMP_NS < st <= last

    def _step(self, msg: PoseWithCovarianceStamped, reading: GradientSample | None) -> None:
        stamp = msg.header.stamp
        st = stamp_ns(stamp)
        if self._answered(st):
            # a pose sent again (the simulator re-sends its first tick until every robot
            # answered): answer with the same command, do not act twice
            if st == stamp_ns(self._last_cmd.header.stamp):
                self.pub_cmd.publish(self._last_cmd)
            return
        try:
            x, y, yaw = pose_xyyaw(msg.pose.pose)
            if msg.header.frame_id not in ("", C.MAP_FRAME):
                self._log("warn", "pose_frame",
                          f"pose in frame {msg.header.frame_id!r}, expected map: idling")
                out = StepOutput()
            else:
                out = self.core.step(x, y, yaw, from_time_msg(stamp), reading)
        except Exception as exc:  # never leave a tick unanswered
            self._log("warn", "step_error", f"step failed ({exc!r}): idling")
            out = StepOutput()
        cmd = TwistStamped()
        cmd.header.stamp = stamp
        cmd.header.frame_id = C.base_frame(self.robot)
        cmd.twist.linear.x = float(out.v)
        cmd.twist.angular.z = float(out.w)
        for d in out.decisions:  # before the command: the simulator gets them first
            self._publish_decision(d, stamp)
        self.pub_cmd.publish(cmd)
        self._last_cmd = cmd
        for level, key, text in out.events:
            self._log(level, key, text)
        if out.path is not None:
            self.pub_plan.publish(path_msg(out.path, stamp))

    # ------------------------------------------------------------ outputs
    def _publish_decision(self, d: Decision, stamp: object) -> None:
        self.pub_decision[d.outcome].publish(
            decision_msg(d, stamp, self.robot, self.decision_seq))
        self.decision_seq += 1


def main(args: list[str] | None = None) -> int:
    """Entry point ``mdp-agent``."""
    return spin_node(MdpAgentNode, "mdp-agent", args, config_errors=(ParameterException,),
                     schema=(AgentConfig, NODE_NAME))


if __name__ == "__main__":
    sys.exit(main())
