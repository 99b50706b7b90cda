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
import rclpy
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped
from nav_msgs.msg import OccupancyGrid
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from msl_sim import contract as C
from msl_sim import params as P
from msl_sim.driver_core import FollowerConfig, GridRouter, WaypointFollower, lawnmower_waypoints
from msl_sim.errors import EXIT_INVALID_INPUT, ConfigError, ParameterError
from msl_sim.msgconv import msg_to_grid, pose_xyyaw
from msl_sim.ros_common import Throttle, fast_publisher, qos

NODE_NAME = "scripted_driver"


@dataclass(frozen=True)
class DriverConfig:
    """Parameters of the scripted driver (defaults mirrored in config/scripted_driver.yaml)."""

    robots: tuple[str, ...] = ("",)  # "" = the node's own namespace (relative topics)
    pattern: str = "lawnmower"  # lawnmower | waypoints | idle
    waypoints: tuple[float, ...] = (0.0, 0.0)  # x0, y0, x1, y1, ... (m), pattern=waypoints
    spacing: float = 1.5  # m between lawnmower lanes
    team_index: int = -1  # lane group of the first robot; -1: its index in `robots`
    team_size: int = 0  # lanes split among this many robots; 0: len(robots)
    speed: float = 0.5  # m/s
    max_yaw_rate: float = 1.0  # rad/s
    tolerance: float = 0.3  # m
    loop: bool = True  # restart the pattern when done

    def validate(self) -> None:
        """Raise ParameterError naming the first bad field."""
        if self.pattern not in ("lawnmower", "waypoints", "idle"):
            raise ParameterError("pattern", f"unknown pattern {self.pattern!r}")
        if self.pattern == "waypoints" and (len(self.waypoints) < 2 or len(self.waypoints) % 2):
            raise ParameterError("waypoints", "expected an even number of values x0, y0, ...")
        for name in ("spacing", "speed", "max_yaw_rate", "tolerance"):
            if getattr(self, name) <= 0:
                raise ParameterError(name, "must be > 0")
        if len(set(self.robots)) != len(self.robots):
            raise ParameterError("robots", "duplicate robot names")


class ScriptedDriver(Node):
    """See module docstring."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        P.declare(self, DriverConfig)
        self.cfg = P.read(self, DriverConfig)
        self.throttle = Throttle(2.0)
        self.followers: dict[str, WaypointFollower | None] = {r: None for r in self.cfg.robots}
        self.grid = None
        self.pubs: dict[str, object] = {}
        self.create_subscription(OccupancyGrid, C.MAP.name, self._on_map, qos(C.MAP.qos))
        for i, robot in enumerate(self.cfg.robots):
            pose_topic = C.robot_topic(robot, C.POSE) if robot else C.POSE.name
            cmd_topic = C.robot_topic(robot, C.CMD_VEL) if robot else C.CMD_VEL.name
            self.pubs[robot] = fast_publisher(self, TwistStamped, cmd_topic, C.CMD_VEL.qos)
            self.create_subscription(
                PoseWithCovarianceStamped, pose_topic,
                lambda msg, robot=robot, i=i: self._on_pose(robot, i, msg), qos(C.POSE.qos))

    def _on_map(self, msg: OccupancyGrid) -> None:
        try:
            gm = msg_to_grid(msg)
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

    def _on_pose(self, robot: str, i: int, msg: PoseWithCovarianceStamped) -> None:
        x, y, yaw = pose_xyyaw(msg.pose.pose)
        v = w = 0.0
        if not all(math.isfinite(a) for a in (x, y, yaw)):
            if self.throttle(f"nan_{robot}"):
                self.get_logger().warning(f"non-finite pose for {robot or 'self'}: idling")
        elif self.followers.get(robot) is not None:
            v, w = self.followers[robot].command(x, y, yaw)
        out = TwistStamped()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = C.base_frame(robot) if robot else "base_link"
        out.twist.linear.x = float(v)
        out.twist.angular.z = float(w)
        self.pubs[robot].publish(out)


def main(args: list[str] | None = None) -> int:
    """Entry point ``scripted-driver``."""
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = ScriptedDriver()
        rclpy.spin(node)
    except ConfigError as exc:
        print(f"scripted-driver: {exc}", file=sys.stderr)
        code = EXIT_INVALID_INPUT
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
