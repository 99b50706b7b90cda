"""Message building of the simulator node (imports message classes, not rclpy).

:class:`SimMessages` pre-builds one message object per robot and topic and
refills it every tick: only the stamp and the readings change, and
``publish()`` serialises immediately, so reusing the objects is safe and saves
the allocations that dominated the tick at 8 robots. Markers and the mission
status are built here too, so the node only publishes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rosgraph_msgs.msg import Clock
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from msl_interfaces.msg import BeaconRanges, GradientReading, MissionStatus
from msl_runtime import contract as C
from msl_runtime.geometry import map_to_odom
from msl_runtime.msgconv import (
    float32_array,
    float64_array,
    grid_to_msg,
    set_pose,
    set_transform,
    transform_msg,
)
from msl_runtime.ros_common import to_time_msg
from msl_sim.batch import GradientBatch
from msl_sim.referee import Referee
from msl_sim.world import World


def set_planar(pose: object, xyyaw: np.ndarray) -> None:
    """Write (x, y, yaw) into a geometry_msgs/Pose in place (no new objects)."""
    x, y, yaw = (float(v) for v in xyyaw)
    pose.position.x = x
    pose.position.y = y
    pose.orientation.z = math.sin(0.5 * yaw)
    pose.orientation.w = math.cos(0.5 * yaw)


class RobotMessages:
    """The reusable messages of one robot (frames from the contract)."""

    def __init__(self, name: str, world: World) -> None:
        scn = world.scenario
        self.odom = Odometry()
        self.odom.header.frame_id = C.odom_frame(name)
        self.odom.child_frame_id = C.base_frame(name)
        b = BeaconRanges()
        b.header.frame_id = C.MAP_FRAME
        b.model = BeaconRanges.MODEL_TDOA if scn.beacons.model == "tdoa" \
            else BeaconRanges.MODEL_RANGE
        n_b = len(world.beacon_xy)
        b.beacon_ids = [f"b{i}" for i in range(n_b)]
        b.beacon_x = float64_array(world.beacon_xy[:, 0])
        b.beacon_y = float64_array(world.beacon_xy[:, 1])
        b.std = float64_array(np.full(n_b, scn.beacons.noise_std))
        b.reference_index = int(scn.beacons.reference)
        b.outlier_prob = float(scn.beacons.outlier_prob)
        b.max_range = float(world.beacon_max_range)
        self.beacons = b
        g = GradientReading()
        g.header.frame_id = C.base_frame(name)
        g.ray_angles = float32_array(world.ray_angles)
        g.ray_length = float(world.ray_length)
        g.noise_std = float(scn.sensors.noise_std)
        self.gradient = g
        self.truth = Odometry()
        self.truth.header.frame_id = C.MAP_FRAME
        self.truth.child_frame_id = C.base_frame(name)
        pw = PoseWithCovarianceStamped()
        pw.header.frame_id = C.MAP_FRAME
        pw.pose.covariance[0] = pw.pose.covariance[7] = pw.pose.covariance[35] = 1e-6
        self.pose = pw


class SimMessages:
    """Every message the simulator publishes, built from the world and refilled per tick."""

    def __init__(self, world: World, robots: Sequence[str], map_to_odom_tf: bool = False
                 ) -> None:
        self.world = world
        self.robots = list(robots)
        self.map: OccupancyGrid = grid_to_msg(world.grid_map)
        self.clock = Clock()
        self.per_robot = [RobotMessages(name, world) for name in self.robots]
        #: /tf of a tick: every robot's odom -> base_link (as a base driver publishes it),
        #: then with ``map_to_odom_tf`` (perfect localization) map -> odom from the truth.
        zero = (0.0, 0.0, 0.0)
        self.tf = TFMessage(transforms=[
            transform_msg(C.odom_frame(n), C.base_frame(n), zero) for n in self.robots])
        self.map_to_odom_tf = map_to_odom_tf
        if map_to_odom_tf:
            self.tf.transforms += [transform_msg(C.MAP_FRAME, C.odom_frame(n), zero)
                                   for n in self.robots]

    def fill_tick(self, t_s: float, pose: np.ndarray, odom: np.ndarray,
                  executed: np.ndarray, grad: GradientBatch, beacons: np.ndarray) -> object:
        """Refill every robot's messages for the tick at ``t_s`` s; returns the stamp.

        Args:
            pose: (R, 3) ground truth x, y, yaw of world 0.
            odom: (R, 3) dead-reckoned poses.
            executed: (R, 2) executed (v, w) of the last tick (odometry twist).
            grad: the gradient readings of world 0 (``BatchSim.sense_gradient``).
            beacons: (1, R, B) beacon readings (``BatchSim.sense_beacons``).
        """
        stamp = to_time_msg(t_s)
        self.clock.clock = stamp
        for r, m in enumerate(self.per_robot):
            o = m.odom
            o.header.stamp = stamp
            set_planar(o.pose.pose, odom[r])
            o.twist.twist.linear.x = float(executed[r, 0])
            o.twist.twist.angular.z = float(executed[r, 1])
            b = m.beacons
            b.header.stamp = stamp
            b.value = float64_array(beacons[0, r])
            g = m.gradient
            g.header.stamp = stamp
            g.concentration = float32_array(grad.concentration[0, r])
            g.obstacle = grad.obstacle[0, r].tolist()
            g.center_concentration = float(grad.center[0, r])
            gt = m.truth
            gt.header.stamp = stamp
            set_planar(gt.pose.pose, pose[r])
            pw = m.pose
            pw.header.stamp = stamp
            set_planar(pw.pose.pose, pose[r])
        self._fill_tf(stamp, pose, odom)
        return stamp

    def _fill_tf(self, stamp: object, pose: np.ndarray, odom: np.ndarray) -> None:
        n = len(self.robots)
        tfs = self.tf.transforms
        for r in range(n):
            tfs[r].header.stamp = stamp
            set_transform(tfs[r], *odom[r])
        if self.map_to_odom_tf:
            corr = map_to_odom(pose, odom)
            for r in range(n):
                tfs[n + r].header.stamp = stamp
                set_transform(tfs[n + r], *corr[r])

    def markers(self, t_s: float, confirmed: np.ndarray, tide_speed: float) -> MarkerArray:
        """Sources (red; green once confirmed), beacons and the current arrow."""
        w = self.world
        arr = MarkerArray()
        stamp = to_time_msg(t_s)

        def marker(ns: str, i: int, kind: int, xy: Sequence[float], yaw: float,
                   scale: tuple[float, float, float],
                   rgba: tuple[float, float, float, float]) -> None:
            mk = Marker()
            mk.header.frame_id = C.MAP_FRAME
            mk.header.stamp = stamp
            mk.ns, mk.id, mk.type, mk.action = ns, i, kind, Marker.ADD
            set_pose(mk.pose, xy[0], xy[1], yaw)
            mk.scale.x, mk.scale.y, mk.scale.z = scale
            mk.color.r, mk.color.g, mk.color.b, mk.color.a = rgba
            arr.markers.append(mk)

        for i, (xy, inten) in enumerate(zip(w.source_xy, w.source_intensity, strict=True)):
            size = 0.3 + 0.5 * float(inten)
            marker("sources", i, Marker.SPHERE, xy, 0.0, (size, size, size),
                   (0.1, 0.8, 0.1, 0.9) if bool(confirmed[i]) else (0.9, 0.1, 0.1, 0.9))
        for i, xy in enumerate(w.beacon_xy):
            marker("beacons", i, Marker.CUBE, xy, 0.0, (0.3, 0.3, 0.3), (0.1, 0.3, 0.9, 0.9))
        d = w.current_dir
        marker("current", 0, Marker.ARROW, (0.5 * w.width, 0.5 * w.height),
               math.atan2(float(d[1]), float(d[0])), (max(0.1, 2.0 * tide_speed), 0.15, 0.15),
               (0.2, 0.7, 0.9, 0.7))
        return arr

    def status(self, state: int, tick: int, t_s: float, referee: Referee,
               lost: np.ndarray) -> MissionStatus:
        """The referee's view as a ``MissionStatus`` (latched on ``/mission/status``)."""
        st = MissionStatus()
        st.header.frame_id = C.MAP_FRAME
        st.header.stamp = to_time_msg(t_s)
        st.state = state
        st.termination = referee.termination.value if referee.termination else ""
        st.tick = tick
        st.sim_time_s = t_s
        st.coverage = referee.coverage()
        st.sources_total = len(referee.sources)
        st.sources_confirmed = referee.sources_confirmed()
        st.reports_received = referee.reports_received
        st.false_reports = referee.false_reports
        st.reports_rejected = referee.reports_rejected
        st.targets_unreachable = referee.targets_unreachable
        st.robots = list(self.robots)
        st.lost_robots = [n for n, is_lost in zip(self.robots, lost, strict=True) if is_lost]
        return st
