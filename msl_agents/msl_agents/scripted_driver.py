"""Scripted driver node: lawnmower sweep or waypoint following from the pose topic.

Answers every ``/<robot>/pose`` with a ``cmd_vel`` stamped like the pose, so
the lockstep chain works. Serves one robot (its namespace, ``robots:=['']``)
or several robots from one process (``robots:=[agent_0, agent_1]``).

Run: ``scripted-driver --ros-args -r __ns:=/agent_0`` or
``scripted-driver --ros-args -p robots:="[agent_0, agent_1, mdp_agent]"``
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped
from nav_msgs.msg import OccupancyGrid
from rclpy.node import Node

from msl_agents.search.peak import PeakDetector
from msl_interfaces.msg import GradientReading, SourceReport
from msl_runtime import contract as C
from msl_runtime import params as P
from msl_runtime.errors import ParameterError
from msl_runtime.msgconv import grid_from_msg, pose_xyyaw
from msl_runtime.params import param
from msl_runtime.ros_common import (
    Throttle,
    fast_publisher,
    monitored_subscription,
    qos,
    spin_node,
    stamp_ns,
)
from msl_runtime.waypoints import (
    FollowerConfig,
    GridRouter,
    WaypointFollower,
    lawnmower_waypoints,
)

NODE_NAME = "scripted_driver"


@dataclass(frozen=True)
class DriverConfig:
    """Parameters of the scripted driver (defaults mirrored in config/scripted_driver.yaml)."""

    robots: tuple[str, ...] = param(
        ("",), "robots to drive; '' = the node's own namespace (relative topics)")
    pattern: str = param("lawnmower", "lawnmower | waypoints | idle")
    waypoints: tuple[float, ...] = param((0.0, 0.0), "x0, y0, x1, y1, ... (pattern waypoints)",
                                         "m")
    spacing: float = param(1.5, "distance between lawnmower lanes", "m")
    team_index: int = param(-1, "lane group of the first robot; -1: its index in robots")
    team_size: int = param(0, "lanes are split among this many robots; 0: len(robots)")
    speed: float = param(0.5, "forward speed", "m/s")
    max_yaw_rate: float = param(1.0, "largest commanded yaw rate", "rad/s")
    tolerance: float = param(0.3, "a waypoint is reached within this distance", "m")
    loop: bool = param(True, "restart the pattern when done")
    report_sources: bool = param(False, "publish /sources/reported at concentration peaks")
    report_threshold: float = param(0.4, "concentration a peak must exceed to be reported")
    report_separation: float = param(2.0, "least distance between two reports of one robot",
                                     "m")
    report_id_base: int = param(0, "first SourceReport.id of every robot (msl-mission sets "
                                "it on a respawn: a restarted driver never reuses old ids)")
    sensor_qos: str = param(
        "best_effort", "reliability of the pose / gradient subscriptions: best_effort "
        "(accepts reliable and best-effort publishers) | reliable")

    def validate(self) -> None:
        """Raise ParameterError naming the first bad field."""
        if self.pattern not in ("lawnmower", "waypoints", "idle"):
            raise ParameterError("pattern", f"unknown pattern {self.pattern!r}")
        if self.pattern == "waypoints" and (len(self.waypoints) < 2 or len(self.waypoints) % 2):
            raise ParameterError("waypoints", "expected an even number of values x0, y0, ...")
        for name in ("spacing", "speed", "max_yaw_rate", "tolerance"):
            if getattr(self, name) <= 0:
                raise ParameterError(name, "must be > 0")
        if not 0 <= self.report_id_base < 2**31:
            raise ParameterError("report_id_base", "must be in [0, 2^31)")
        if len(set(self.robots)) != len(self.robots):
            raise ParameterError("robots", "duplicate robot names")
        try:
            C.sensor_subscription(self.sensor_qos)
        except ValueError as exc:
            raise ParameterError("sensor_qos", str(exc)) from None


class ScriptedDriver(Node):
    """See module docstring."""

    def __init__(self, **node_kwargs: object) -> None:  # e.g. cli_args (msl-container)
        super().__init__(NODE_NAME, **node_kwargs)
        P.declare(self, DriverConfig)
        self.cfg = P.read(self, DriverConfig)
        self.throttle = Throttle(2.0)
        self.followers: dict[str, WaypointFollower | None] = {r: None for r in self.cfg.robots}
        self.grid = None
        self.pubs: dict[str, object] = {}
        self.detectors = {r: PeakDetector(self.cfg.report_threshold, 0.1,
                                          self.cfg.report_separation) for r in self.cfg.robots}
        self.last_gradient: dict[str, tuple[int, float, float]] = {}
        self.last_pose: dict[str, tuple[int, float, float, object]] = {}  # stamp ns, x, y, stamp
        self.fed: dict[str, int] = {}  # stamp ns of the last reading fed to the detector
        self.last_cmd: dict[str, TwistStamped] = {}  # the last answer per robot
        self.report_ids = dict.fromkeys(self.cfg.robots, self.cfg.report_id_base)
        self.pub_report = (self.create_publisher(SourceReport, C.SOURCES_REPORTED.name,
                                                 qos(C.SOURCES_REPORTED.qos))
                           if self.cfg.report_sources else None)
        self.create_subscription(OccupancyGrid, C.MAP.name, self._on_map, qos(C.MAP.qos))
        sensor = C.sensor_subscription(self.cfg.sensor_qos)
        for i, robot in enumerate(self.cfg.robots):
            pose_topic = C.robot_topic(robot, C.POSE) if robot else C.POSE.name
            cmd_topic = C.robot_topic(robot, C.CMD_VEL) if robot else C.CMD_VEL.name
            self.pubs[robot] = fast_publisher(self, TwistStamped, cmd_topic, C.CMD_VEL.qos)
            if self.cfg.report_sources:
                grad_topic = C.robot_topic(robot, C.GRADIENT) if robot else C.GRADIENT.name
                monitored_subscription(
                    self, GradientReading, grad_topic, sensor,
                    lambda msg, robot=robot: self._on_gradient(robot, msg), self.throttle)
            monitored_subscription(
                self, PoseWithCovarianceStamped, pose_topic, sensor,
                lambda msg, robot=robot, i=i: self._on_pose(robot, i, msg), self.throttle)

    def _on_map(self, msg: OccupancyGrid) -> None:
        try:
            gm = grid_from_msg(msg)
        except ValueError as exc:
            self.get_logger().warning(f"dropping malformed /map: {exc}")
            return
        self.grid = gm
        self.router = GridRouter(gm.grid, gm.resolution)
        for i, robot in enumerate(self.cfg.robots):
            self.followers[robot] = self._make_follower(i)

    def _make_follower(self, i: int) -> WaypointFollower:
        c = self.cfg
        fc = FollowerConfig(speed=c.speed, max_yaw_rate=c.max_yaw_rate, tolerance=c.tolerance)
        if c.pattern == "lawnmower":
            size = c.team_size or len(c.robots)
            index = (c.team_index if c.team_index >= 0 else 0) + i
            wps = lawnmower_waypoints(self.grid.grid, self.grid.resolution, c.spacing,
                                      index % size, size)
        elif c.pattern == "waypoints":
            wps = np.asarray(c.waypoints, dtype=float).reshape(-1, 2)
        else:
            wps = np.zeros((0, 2))
        return WaypointFollower(wps, self.router, fc, loop=c.loop)

    def _on_gradient(self, robot: str, msg: GradientReading) -> None:
        rays = np.asarray(msg.concentration, dtype=float)
        rays = rays[np.isfinite(rays)]
        self.last_gradient[robot] = (stamp_ns(msg.header.stamp), float(msg.center_concentration),
                                     float(rays.max()) if rays.size else -math.inf)
        self._maybe_report(robot)

    def _maybe_report(self, robot: str) -> None:
        """Feed the reading and the pose of one stamp to the peak detector, once, whichever
        of the two arrived last (their arrival order differs from run to run)."""
        last, pose = self.last_gradient.get(robot), self.last_pose.get(robot)
        if last is None or pose is None or last[0] != pose[0] or pose[0] == self.fed.get(robot):
            return
        self.fed[robot] = pose[0]
        _, x, y, stamp = pose
        hit = self.detectors[robot].update(x, y, last[1], last[2])
        if hit is None:
            return
        rep = SourceReport()
        rep.header.stamp = stamp
        rep.header.frame_id = C.MAP_FRAME
        rep.robot = robot or self.get_namespace().strip("/")
        rep.id = self.report_ids[robot]
        self.report_ids[robot] += 1
        rep.position.x, rep.position.y = hit[0], hit[1]
        rep.position_std = float(self.cfg.spacing / 2.0)
        rep.concentration = float(hit[2])
        self.pub_report.publish(rep)
        self.get_logger().info(f"{rep.robot} reports a source at ({hit[0]:.2f}, {hit[1]:.2f}), "
                               f"concentration {hit[2]:.2f}")

    def _on_pose(self, robot: str, i: int, msg: PoseWithCovarianceStamped) -> None:
        last = self.last_cmd.get(robot)
        st, last_st = stamp_ns(msg.header.stamp), stamp_ns(last.header.stamp) if last else -1
        if last_st - 1_000_000_000 < st <= last_st:  # (> 1 s back: a replay restarted)
            if st == last_st:  # the same pose sent again (the simulator's first tick):
                self.pubs[robot].publish(last)  # the same answer, without acting twice
            return
        x, y, yaw = pose_xyyaw(msg.pose.pose)
        v = w = 0.0
        if not all(math.isfinite(a) for a in (x, y, yaw)):
            if self.throttle(f"nan_{robot}"):
                self.get_logger().warning(f"non-finite pose for {robot or 'self'}: idling")
        elif self.followers.get(robot) is not None:
            v, w = self.followers[robot].command(x, y, yaw)
            if self.pub_report is not None:
                self.last_pose[robot] = (stamp_ns(msg.header.stamp), x, y, msg.header.stamp)
                self._maybe_report(robot)
        out = TwistStamped()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = C.base_frame(robot) if robot else "base_link"
        out.twist.linear.x = float(v)
        out.twist.angular.z = float(w)
        self.pubs[robot].publish(out)
        self.last_cmd[robot] = out


def main(args: list[str] | None = None) -> int:
    """Entry point ``scripted-driver``."""
    return spin_node(ScriptedDriver, "scripted-driver", args, schema=(DriverConfig, NODE_NAME))


if __name__ == "__main__":
    sys.exit(main())
