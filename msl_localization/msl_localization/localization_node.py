"""Localization node: one particle filter per robot, published the way AMCL does.

For every robot in ``robots`` (one process serves them all):

* subscribes ``/<robot>/odom`` (nav_msgs/Odometry, dead reckoning),
  ``/<robot>/beacons`` (msl_interfaces/BeaconRanges) and
  ``/<robot>/initialpose`` (geometry_msgs/PoseWithCovarianceStamped: re-initialise
  around the given pose), plus the latched ``/map`` (nav_msgs/OccupancyGrid);
* per beacon reading: predicts with the odometry increment since the last
  update, corrects with the reading and publishes ``/<robot>/pose``
  (PoseWithCovarianceStamped, frame ``map``) **stamped with the reading's
  stamp**, so the lockstep chain simulator → localization → controller works;
  every ``particles_every`` updates also ``/<robot>/particles`` (PoseArray,
  at most ``particles_max`` poses), and on ``/tf`` the transform
  ``map → <robot>/odom`` (AMCL's convention: the correction between the
  estimate and the odometry of the reading's stamp, so ``map → odom →
  base_link`` places the robot at the estimate; the odometry frame is the
  ``frame_id`` of the robot's odometry messages).

QoS. The sensor subscriptions (odom, beacons) are ``sensor_qos`` (best
effort by default, which accepts reliable and best-effort publishers; depth
100 absorbs bursts such as a bag replay); lost messages (a queue overflow or
a transport drop) are reported in a throttled warning.

Ordering. Odometry and beacon readings of one stamp arrive on two topics in
either order (and in bursts from a bag replay): :class:`msl_localization.pairing.OdomPairer`
holds each reading until the odometry of its stamp is there (or ``odom_wait``
wall seconds passed) and releases readings in stamp order.

Readings that come before the first ``/map`` (a bag replay's burst can overtake
the latched map) are held, the last 100 per robot, and processed when it
arrives. Malformed input (NaN/inf where not allowed, wrong array sizes,
unknown beacon model, an initial pose in another frame) is dropped with a
throttled warning; the node keeps running. It never reads
ground truth. Parameters: :class:`LocalizationConfig` (defaults mirrored in
``config/localization.yaml``); invalid parameters stop it with exit code 2.

Start gate. With ``wait_pose_readers`` (``msl-mission`` sets it in lockstep) a
robot's outputs wait until its ``/<robot>/pose`` publisher matched that many
subscriptions (or ``match_timeout`` wall s passed, then a warning names what was
missing): a reader that matches late (the niced recorder, a controller) would
miss the first poses. Readings are processed as they come; what an update
publishes (pose, particles, transform) is held, the latest per robot, and sent
when the gate opens. A re-sent first tick (the simulator re-sends it until every
robot answered) is answered once the gate is open (:mod:`msl_runtime.start_gate`).

Time. Poses and transforms carry the readings' stamps; ``use_sim_time`` (default
false, as every ROS node) only affects the node's clock (log stamps).

Run: ``localization-node --ros-args -p robots:="[agent_0, agent_1]" -p use_sim_time:=true``
"""

from __future__ import annotations

import sys
import time
from collections import deque

import numpy as np
from geometry_msgs.msg import PoseArray, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from tf2_msgs.msg import TFMessage

from msl_interfaces.msg import BeaconRanges
from msl_localization.errors import MeasurementError
from msl_localization.filters import ParticleFilter
from msl_localization.models import BeaconReading, GridMap
from msl_localization.models import odom_increment as _increment
from msl_localization.node_config import NODE_NAME, LocalizationConfig
from msl_localization.pairing import OdomPairer, Paired
from msl_localization.ros_convert import (
    fill_pose_msg,
    initial_pose_from_msg,
    particles_msg,
    pose_from_odom,
    reading_from_msg,
)
from msl_runtime import contract as C
from msl_runtime import params as P
from msl_runtime.errors import MapError
from msl_runtime.geometry import map_to_odom
from msl_runtime.msgconv import grid_from_msg, transform_msg
from msl_runtime.ros_common import (
    NodeStartGate,
    Throttle,
    drain_subscription,
    fast_publisher,
    from_time_msg,
    monitored_subscription,
    qos,
    spin_node,
    stamp_ns,
    to_time_msg,
)
from msl_runtime.start_gate import Need


class _Robot:
    """Per-robot state: the filter, the odometry/reading pairing, the last update."""

    def __init__(self, name: str, index: int, odom_wait: float) -> None:
        self.name = name
        self.index = index
        self.pf: ParticleFilter | None = None
        self.pairer: OdomPairer[BeaconReading] = OdomPairer(odom_wait)
        self.odom: np.ndarray | None = None  # latest odometry pose
        self.odom_used: np.ndarray | None = None  # odometry pose at the last update
        self.t_used: float | None = None  # stamp (s) of the last update
        self.updates = 0
        self.odom_frame = C.odom_frame(name)  # the odometry messages' frame_id once seen
        self.early: deque = deque(maxlen=C.SENSOR_SUB.depth)  # readings before the first map
        self.odom_sub: object = None


class LocalizationNode(Node):
    """See the module docstring."""

    def __init__(self, **node_kwargs: object) -> None:  # e.g. cli_args (msl-container)
        super().__init__(NODE_NAME, **node_kwargs)
        P.declare(self, LocalizationConfig)
        self.cfg: LocalizationConfig = P.read(self, LocalizationConfig)
        self.filter_cfg = self.cfg.filter_config()
        self.default_cov = np.diag(
            [self.cfg.initial_cov_xy, self.cfg.initial_cov_xy, self.cfg.initial_cov_yaw]
        )
        self.throttle = Throttle(self.cfg.warn_period)
        self.map: GridMap | None = None
        self.robots = {name: _Robot(name, i, self.cfg.odom_wait)
                       for i, name in enumerate(self.cfg.robots)}
        self._create_endpoints()
        # what an update publishes, held (the latest per robot) until the gate opens
        self._held: dict[str, list[tuple[object, object]]] = {}
        self.gate = NodeStartGate(self, [
            Need(f"readers of {C.robot_topic(name, C.POSE)}",
                 self.pub_pose[name].get_subscription_count, want)
            for name, want in self.cfg.pose_readers().items()],
            self.cfg.match_timeout, on_open=self._release_held)
        # Wall-clock timer: releases readings whose odometry did not come in time.
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(max(self.cfg.odom_wait / 2, 0.005), self._flush_pending,
                          clock=self._wall)
        self.get_logger().info(
            f"localizing {list(self.cfg.robots)} with {self.cfg.variant}, "
            f"{self.cfg.n_particles} particles; waiting for /map"
        )

    def _create_endpoints(self) -> None:
        self.pub_pose: dict[str, object] = {}
        self.pub_particles: dict[str, object] = {}
        self._pose_msg: dict[str, PoseWithCovarianceStamped] = {}
        self.create_subscription(OccupancyGrid, C.MAP.name, self._on_map, qos(C.MAP.qos))
        self.pub_tf = fast_publisher(self, TFMessage, C.TF.name, C.TF.qos) \
            if self.cfg.tf_broadcast else None
        sensor = C.sensor_subscription(self.cfg.sensor_qos)
        for name in self.cfg.robots:
            self.pub_pose[name] = fast_publisher(
                self, PoseWithCovarianceStamped, C.robot_topic(name, C.POSE), C.POSE.qos
            )
            self.pub_particles[name] = fast_publisher(
                self, PoseArray, C.robot_topic(name, C.PARTICLES), C.PARTICLES.qos
            )
            m = PoseWithCovarianceStamped()
            m.header.frame_id = C.MAP_FRAME
            self._pose_msg[name] = m
            self.robots[name].odom_sub = monitored_subscription(
                self, Odometry, C.robot_topic(name, C.ODOM), sensor,
                lambda msg, n=name: self._on_odom(n, msg), self.throttle)
            monitored_subscription(self, BeaconRanges, C.robot_topic(name, C.BEACONS), sensor,
                                   lambda msg, n=name: self._on_beacons(n, msg), self.throttle)
            self.create_subscription(
                PoseWithCovarianceStamped, C.robot_topic(name, C.INITIAL_POSE),
                lambda msg, n=name: self._on_initialpose(n, msg), qos(C.INITIAL_POSE.qos))

    # -------------------------------------------------------------- helpers

    def _warn(self, key: str, text: str) -> None:
        if self.throttle(key):
            n = self.throttle.suppressed.pop(key, 0)
            more = f" ({n} more since the last warning)" if n else ""
            self.get_logger().warning(text + more)

    def _new_filter(self, robot: _Robot) -> ParticleFilter:
        rng = np.random.default_rng(np.random.SeedSequence([self.cfg.seed, robot.index]))
        return ParticleFilter(self.map, self.filter_cfg, rng)

    # ------------------------------------------------------------ callbacks

    def _on_map(self, msg: OccupancyGrid) -> None:
        try:
            gm = grid_from_msg(msg)
        except MapError as exc:
            self._warn("map", f"dropping malformed /map: {exc}")
            return
        if gm.same_as(self.map):
            return
        self.map = gm
        for robot in self.robots.values():
            robot.pf = self._new_filter(robot)  # global localization at the next reading
            robot.odom_used = None  # odometry reference: the next processed reading's
            robot.pairer.reset()
        self.get_logger().info(
            f"map {gm.cols}x{gm.rows} cells at {gm.resolution} m: filters (re)started")
        for robot in self.robots.values():  # readings that came before the map (a burst)
            while robot.early:
                for p in robot.pairer.add_reading(*robot.early.popleft(), time.monotonic()):
                    self._process(robot, p)

    def _on_odom(self, name: str, msg: Odometry) -> None:
        robot = self.robots[name]
        try:
            pose = pose_from_odom(msg)
        except MeasurementError as exc:
            self._warn(f"odom_{name}", f"{name}: dropping odometry: {exc}")
            return
        robot.odom = pose
        robot.odom_frame = msg.header.frame_id or robot.odom_frame
        for p in robot.pairer.add_odom(stamp_ns(msg.header.stamp), pose):
            self._process(robot, p)

    def _on_beacons(self, name: str, msg: BeaconRanges) -> None:
        robot = self.robots[name]
        try:
            reading = reading_from_msg(msg)
        except MeasurementError as exc:
            self._warn(f"beacons_{name}", f"{name}: dropping beacon reading: {exc}")
            return
        if self.map is None or robot.pf is None:  # held (the last 100) until the map comes
            if len(robot.early) == robot.early.maxlen:
                self._warn(f"nomap_{name}", f"{name}: dropping beacon reading: no /map yet")
            robot.early.append((stamp_ns(msg.header.stamp), reading, msg.header.stamp))
            return
        stale = robot.pairer.dropped_stale
        ready = robot.pairer.add_reading(stamp_ns(msg.header.stamp), reading, msg.header.stamp,
                                         time.monotonic())
        if robot.pairer.dropped_stale > stale:
            last = self._pose_msg[name]
            if robot.updates and stamp_ns(last.header.stamp) == stamp_ns(msg.header.stamp):
                if self._gate_open():  # (while closed, its answer is held already)
                    self.pub_pose[name].publish(last)  # a re-sent tick (handshake): again
            else:
                self._warn(f"stale_{name}", f"{name}: dropping a beacon reading older than "
                                            "the last one processed")
        for p in ready:
            self._process(robot, p)

    def _on_initialpose(self, name: str, msg: PoseWithCovarianceStamped) -> None:
        robot = self.robots[name]
        if robot.pf is None:
            self._warn(f"nomap_{name}", f"{name}: dropping initialpose: no /map yet")
            return
        try:
            pose, cov = initial_pose_from_msg(msg, self.default_cov)
        except MeasurementError as exc:
            self._warn(f"init_{name}", f"{name}: dropping initialpose: {exc}")
            return
        robot.pf.reset_gaussian(pose, cov)
        robot.odom_used = robot.odom
        self.get_logger().info(
            f"{name}: re-initialised at ({pose[0]:.2f}, {pose[1]:.2f}, {pose[2]:.2f})"
        )

    def _flush_pending(self) -> None:
        for robot in self.robots.values():
            if robot.pairer.pending and robot.odom_sub is not None:
                drain_subscription(robot.odom_sub)  # odometry queued in a burst is not late
            for p in robot.pairer.flush(time.monotonic()):
                self._process(robot, p)

    # ---------------------------------------------------------------- update

    def _process(self, robot: _Robot, paired: Paired[BeaconReading]) -> None:
        """Predict with the odometry since the last update, correct, publish."""
        pf = robot.pf
        if pf is None:
            return
        t = from_time_msg(paired.stamp)
        if paired.odom is not None:
            if robot.odom_used is None:
                robot.odom_used = paired.odom
            dt = 0.0 if robot.t_used is None else max(0.0, t - robot.t_used)
            pf.predict(_increment(robot.odom_used, paired.odom), dt)
            robot.odom_used = paired.odom
        robot.t_used = t
        try:
            est = pf.update(paired.reading)
        except (ValueError, FloatingPointError) as exc:  # defensive: never crash the node
            self._warn(f"update_{robot.name}", f"{robot.name}: update failed: {exc}")
            return
        if not np.all(np.isfinite(est.pose)):
            self._warn(f"nan_{robot.name}", f"{robot.name}: non-finite estimate, re-initialising")
            pf.reset_global()
            return
        robot.updates += 1
        m = self._pose_msg[robot.name]
        m.header.stamp = paired.stamp
        fill_pose_msg(m, est)
        out: list[tuple[object, object]] = [(self.pub_pose[robot.name], m)]
        k = self.cfg.particles_every
        if k and robot.updates % k == 0:
            pa = particles_msg(pf.particles, self.cfg.particles_max)
            pa.header.stamp = paired.stamp
            out.append((self.pub_particles[robot.name], pa))
        if self.pub_tf is not None and paired.odom is not None:
            stamp = paired.stamp if not self.cfg.transform_tolerance else \
                to_time_msg(t + self.cfg.transform_tolerance)
            out.append((self.pub_tf, TFMessage(transforms=[transform_msg(
                C.MAP_FRAME, robot.odom_frame, map_to_odom(est.pose, paired.odom), stamp)])))
        if not self._gate_open():
            if not self._held:  # once: the first held update says what it waits for
                self.get_logger().info(
                    f"{robot.name}: holding the pose of t = {t:.3f} s until the pose readers "
                    f"matched ({'; '.join(self.gate.gate.missing()) or 'opening'})")
            self._held[robot.name] = out  # the latest update (m is refilled in place)
            return
        for pub, msg in out:
            pub.publish(msg)

    # ----------------------------------------------------------- start gate

    def _gate_open(self) -> bool:
        """True once the start gate opened (what was held goes out first)."""
        if not self.gate.poll():
            return False
        self._release_held()
        return True

    def _release_held(self) -> None:
        held, self._held = self._held, {}
        for out in held.values():
            for pub, msg in out:
                pub.publish(msg)


def main(args: list[str] | None = None) -> int:
    """Entry point ``localization-node``."""
    return spin_node(LocalizationNode, "localization-node", args,
                     schema=(LocalizationConfig, NODE_NAME))


if __name__ == "__main__":
    sys.exit(main())
