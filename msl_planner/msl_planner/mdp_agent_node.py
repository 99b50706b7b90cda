"""The MDP-agent node: first found, first served homing to reported sources (§7.2).

Thin shell around :class:`msl_planner.agent_core.MdpAgentCore`. It converts
messages and publishes; the behaviour (queue, planning, arrival, move → twist)
lives in the core.

Subscribes (relative names resolve in the robot's namespace, default ``/mdp_agent``):

* ``/map`` (OccupancyGrid, latched): re-plans when it changes;
* ``/sources/reported`` (SourceReport): targets, first found first served;
* ``pose`` (PoseWithCovarianceStamped): answered with one ``cmd_vel`` each,
  stamped with the pose's stamp (lockstep), zero when idle;
* ``particles`` (PoseArray), only with ``action_selection:=qmdp``.

Publishes ``cmd_vel`` (TwistStamped), ``plan`` (nav_msgs/Path, latched) and
``/sources/confirmed`` (SourceReport) on arrival. It never subscribes to
ground truth.

Run: ``mdp-agent --ros-args -r __ns:=/mdp_agent -p use_sim_time:=true``
(parameters: ``config/mdp_agent.yaml``).
"""

from __future__ import annotations

import math
import sys

import numpy as np
from geometry_msgs.msg import PoseArray, PoseStamped, PoseWithCovarianceStamped, TwistStamped
from nav_msgs.msg import OccupancyGrid, Path
from rclpy.exceptions import ParameterException
from rclpy.node import Node

from msl_interfaces.msg import SourceReport
from msl_planner.agent_core import AgentConfig, MdpAgentCore, StepOutput, Target
from msl_runtime import contract as C
from msl_runtime import params as P
from msl_runtime.msgconv import grid_from_msg, pose_xyyaw, set_pose
from msl_runtime.ros_common import Throttle, fast_publisher, from_time_msg, qos, spin_node

NODE_NAME = "mdp_agent"


class MdpAgentNode(Node):
    """See the module docstring."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME, namespace=C.MDP_AGENT)
        P.declare(self, AgentConfig)
        self.cfg: AgentConfig = P.read(self, AgentConfig)
        self.robot = self.cfg.robot or self.get_namespace().strip("/").split("/")[-1] \
            or C.MDP_AGENT
        self.core = MdpAgentCore(self.cfg)
        self.throttle = Throttle(self.cfg.throttle_s)
        self.confirm_seq = 0
        self.pub_cmd = fast_publisher(self, TwistStamped, C.CMD_VEL.name, C.CMD_VEL.qos)
        self.pub_plan = fast_publisher(self, Path, C.PLAN.name, C.PLAN.qos)
        self.pub_confirm = fast_publisher(self, SourceReport, C.SOURCES_CONFIRMED.name,
                                          C.SOURCES_CONFIRMED.qos)
        self.create_subscription(OccupancyGrid, C.MAP.name, self._on_map, qos(C.MAP.qos))
        self.create_subscription(SourceReport, C.SOURCES_REPORTED.name, self._on_report,
                                 qos(C.SOURCES_REPORTED.qos))
        self.create_subscription(PoseWithCovarianceStamped, C.POSE.name, self._on_pose,
                                 qos(C.POSE.qos))
        if self.cfg.action_selection == "qmdp":
            self.create_subscription(PoseArray, C.PARTICLES.name, self._on_particles,
                                     qos(C.PARTICLES.qos))
        self.get_logger().info(
            f"MDP agent {self.robot}: confirm radius {self.cfg.confirm_radius} m, thrust1 "
            f"{self.cfg.thrust1} m/s, |w| <= {self.cfg.max_turn_rate:.2f} rad/s, "
            f"{self.cfg.connectivity} moves, p_intended {self.cfg.p_intended}, "
            f"action selection {self.cfg.action_selection}")

    # ------------------------------------------------------------ logging
    def _log(self, level: str, key: str, text: str) -> None:
        if level == "info" and key in ("plan", "confirm"):
            self.get_logger().info(text)
        elif self.throttle(key):
            (self.get_logger().warning if level == "warn" else self.get_logger().info)(text)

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
        t = Target(x, y, report_robot=str(msg.robot), report_id=int(msg.id),
                   position_std=float(msg.position_std) if math.isfinite(msg.position_std)
                   else 0.0,
                   concentration=float(msg.concentration) if math.isfinite(msg.concentration)
                   else 0.0,
                   received_s=from_time_msg(msg.header.stamp))
        status = self.core.offer_report(t)
        if status == "queued":
            self.get_logger().info(
                f"report {msg.robot}#{msg.id} at ({x:.2f}, {y:.2f}) queued "
                f"({len(self.core.queue)} target(s) to serve)")
        else:
            self._log("warn", f"report_{status.split()[0]}",
                      f"ignoring report {msg.robot}#{msg.id} at ({x:.2f}, {y:.2f}): {status}")

    def _on_particles(self, msg: PoseArray) -> None:
        n = len(msg.poses)
        if n == 0:
            return
        xy = np.fromiter((c for p in msg.poses for c in (p.position.x, p.position.y)),
                         dtype=np.float64, count=2 * n).reshape(n, 2)
        self.core.set_particles(xy, from_time_msg(msg.header.stamp))

    def _on_pose(self, msg: PoseWithCovarianceStamped) -> None:
        stamp = msg.header.stamp
        try:
            x, y, yaw = pose_xyyaw(msg.pose.pose)
            if msg.header.frame_id not in ("", C.MAP_FRAME):
                self._log("warn", "pose_frame",
                          f"pose in frame {msg.header.frame_id!r}, expected map: idling")
                out = StepOutput()
            else:
                out = self.core.step(x, y, yaw, from_time_msg(stamp))
        except Exception as exc:  # never leave a tick unanswered
            self._log("warn", "step_error", f"step failed ({exc!r}): idling")
            out = StepOutput()
        cmd = TwistStamped()
        cmd.header.stamp = stamp
        cmd.header.frame_id = C.base_frame(self.robot)
        cmd.twist.linear.x = float(out.v)
        cmd.twist.angular.z = float(out.w)
        self.pub_cmd.publish(cmd)
        for level, key, text in out.events:
            self._log(level, key, text)
        if out.confirmed is not None:
            self._publish_confirmation(out.confirmed, stamp)
        if out.path is not None:
            self._publish_path(out.path, stamp)

    # ------------------------------------------------------------ outputs
    def _publish_confirmation(self, t: Target, stamp: object) -> None:
        rep = SourceReport()
        rep.header.stamp = stamp
        rep.header.frame_id = C.MAP_FRAME
        rep.robot = self.robot
        rep.id = self.confirm_seq
        rep.position.x, rep.position.y, rep.position.z = float(t.x), float(t.y), 0.0
        rep.position_std = float(t.position_std)
        rep.concentration = float(t.concentration)
        rep.report_robot = t.report_robot
        rep.report_id = int(t.report_id)
        self.confirm_seq += 1
        self.pub_confirm.publish(rep)
        self.get_logger().info(
            f"confirmed source at ({t.x:.2f}, {t.y:.2f}) reported by {t.report_robot}"
            f"#{t.report_id}")

    def _publish_path(self, xy: np.ndarray, stamp: object) -> None:
        path = Path()
        path.header.stamp = stamp
        path.header.frame_id = C.MAP_FRAME
        for i in range(xy.shape[0]):
            ps = PoseStamped()
            ps.header = path.header
            nxt = xy[min(i + 1, xy.shape[0] - 1)] - xy[i] if xy.shape[0] > 1 else (1.0, 0.0)
            yaw = math.atan2(float(nxt[1]), float(nxt[0])) if np.any(nxt) else 0.0
            set_pose(ps.pose, xy[i, 0], xy[i, 1], yaw)
            path.poses.append(ps)
        self.pub_plan.publish(path)


def main(args: list[str] | None = None) -> int:
    """Entry point ``mdp-agent``."""
    return spin_node(MdpAgentNode, "mdp-agent", args, config_errors=(ParameterException,),
                     schema=(AgentConfig, NODE_NAME))


if __name__ == "__main__":
    sys.exit(main())
