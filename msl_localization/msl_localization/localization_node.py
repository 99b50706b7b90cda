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
  at most ``particles_max`` poses).

Ordering. The simulator publishes, per tick, odometry then beacons, both
stamped t_k, but they arrive on different subscriptions. A reading is
processed as soon as an odometry message with a stamp ≥ its own has arrived,
or after ``odom_wait`` wall seconds with the latest odometry there is (a robot
without odometry then runs on zero motion).

Malformed input (NaN/inf where not allowed, wrong array sizes, unknown
beacon model, a reading before the map, an initial pose in another frame) is
dropped with a throttled warning; the node keeps running. It never reads
ground truth. Parameters: :class:`LocalizationConfig` (defaults mirrored in
``config/localization.yaml``); invalid parameters stop it with exit code 2.

Run: ``localization-node --ros-args -p robots:="[agent_0, agent_1]" -p use_sim_time:=true``
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np
from geometry_msgs.msg import PoseArray, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter

from msl_interfaces.msg import BeaconRanges
from msl_localization.errors import FilterConfigError, MeasurementError
from msl_localization.filters import VARIANTS, FilterConfig, ParticleFilter
from msl_localization.models import BeaconReading, GridMap, MeasurementModel, MotionNoise
from msl_localization.models import odom_increment as _increment
from msl_localization.ros_convert import (
    fill_pose_msg,
    initial_pose_from_msg,
    particles_msg,
    pose_from_odom,
    reading_from_msg,
)
from msl_runtime import contract as C
from msl_runtime import params as P
from msl_runtime.errors import MapError, ParameterError
from msl_runtime.msgconv import grid_from_msg
from msl_runtime.ros_common import Throttle, fast_publisher, from_time_msg, qos, spin_node, stamp_ns

NODE_NAME = "localization"


@dataclass(frozen=True)
class LocalizationConfig:
    """Parameters of the localization node (defaults mirrored in config/localization.yaml)."""

    robots: tuple[str, ...] = ("agent_0", "agent_1", "mdp_agent")  # robots to localize
    variant: str = "tempered_augmented"  # see filters.VARIANTS; docs/localization.md
    n_particles: int = 1000  # budget (kld: maximum; preprocessed_triple: shared by 4 batches)
    resampler: str = "multinomial"  # multinomial (roulette) | systematic | stratified | residual
    roughening_k: float = 0.2  # Gordon et al. roughening constant K (0 = off)
    zero_motion_updates: int = -1  # extra cycles on the first reading; -1 = variant default
    # motion model (msl_localization.models.MotionNoise)
    trans_frac: float = 0.1  # translation std per metre moved
    rot_frac: float = 0.05  # rotation std per radian turned
    rot_per_m: float = 0.05  # rotation std (rad) per metre moved
    speed_std: float = 1.0  # m/s of unmodelled velocity (tide current), per-update diffusion
    yaw_rate_std: float = 0.3  # rad/s of unmodelled yaw rate
    # measurement model (msl_localization.models.MeasurementModel)
    min_outlier_prob: float = 0.02  # floor on the reading's outlier probability
    std_scale: float = 1.0  # multiplies the reading's std
    min_std: float = 0.05  # m, floor on the std
    outlier_range: float = 0.0  # m, uniform outlier width; 0 = the reading's max_range
    # kld (AMCL-style)
    kld_epsilon: float = 0.05
    kld_z: float = 0.99
    kld_min_particles: int = 0  # 0 = max(50, n_particles // 10)
    alpha_slow: float = -1.0  # Augmented MCL; -1 = variant default (kld 0.001, others off)
    alpha_fast: float = -1.0  # -1 = variant default (kld 0.1)
    # node behaviour
    initial_cov_xy: float = 0.25  # m², used when an initialpose has an all-zero covariance
    initial_cov_yaw: float = 0.07  # rad²
    particles_every: int = 1  # publish particles every k updates; 0 = never
    particles_max: int = 200  # at most this many poses per PoseArray
    odom_wait: float = 0.05  # wall s a reading waits for the odometry of its tick
    seed: int = 0  # robot i's filter uses Generator(SeedSequence([seed, i]))
    warn_period: float = 2.0  # s between repeated warnings of one kind

    def filter_config(self) -> FilterConfig:
        """The core's :class:`FilterConfig` (raises ParameterError naming the parameter)."""
        cfg = FilterConfig(
            variant=self.variant,
            n_particles=self.n_particles,
            resampler=self.resampler,
            motion=MotionNoise(
                self.trans_frac, self.rot_frac, self.rot_per_m, self.speed_std, self.yaw_rate_std
            ),
            measurement=MeasurementModel(
                self.min_outlier_prob, self.std_scale, self.min_std, self.outlier_range
            ),
            roughening_k=self.roughening_k,
            zero_motion_updates=None if self.zero_motion_updates < 0 else self.zero_motion_updates,
            kld_epsilon=self.kld_epsilon,
            kld_z=self.kld_z,
            kld_min_particles=self.kld_min_particles,
            alpha_slow=None if self.alpha_slow < 0 else self.alpha_slow,
            alpha_fast=None if self.alpha_fast < 0 else self.alpha_fast,
        )
        try:
            cfg.validate("")
        except FilterConfigError as exc:
            # "filter.motion.speed_std" -> parameter "speed_std"
            raise ParameterError(exc.field.split(".")[-1], exc.message) from None
        return cfg

    def validate(self) -> None:
        """Raise ParameterError naming the first bad parameter."""
        if not self.robots or any(not r or "/" in r for r in self.robots):
            raise ParameterError("robots", "need at least one robot name, without '/'")
        if len(set(self.robots)) != len(self.robots):
            raise ParameterError("robots", "duplicate robot names")
        if self.variant not in VARIANTS:
            raise ParameterError("variant", f"must be one of {list(VARIANTS)}")
        for name in ("initial_cov_xy", "initial_cov_yaw", "warn_period"):
            if getattr(self, name) <= 0:
                raise ParameterError(name, "must be > 0")
        if self.odom_wait < 0:
            raise ParameterError("odom_wait", "must be >= 0")
        if self.particles_every < 0 or self.particles_max < 0:
            raise ParameterError("particles_every", "particles_every and particles_max >= 0")
        self.filter_config()


class _Robot:
    """Per-robot state: the filter, the odometry bookkeeping, the pending reading."""

    def __init__(self, name: str, index: int) -> None:
        self.name = name
        self.index = index
        self.pf: ParticleFilter | None = None
        self.odom: np.ndarray | None = None  # latest odometry pose
        self.odom_ns = -1  # its stamp
        self.odom_used: np.ndarray | None = None  # odometry pose at the last update
        self.t_used: float | None = None  # stamp (s) of the last update
        self.pending: tuple[BeaconReading, object, int, float] | None = None  # reading, stamp
        self.updates = 0


class LocalizationNode(Node):
    """See the module docstring."""

    def __init__(self) -> None:
        super().__init__(
            NODE_NAME,
            parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)],
            allow_undeclared_parameters=False,
        )
        P.declare(self, LocalizationConfig)
        self.cfg: LocalizationConfig = P.read(self, LocalizationConfig)
        self.filter_cfg = self.cfg.filter_config()
        self.default_cov = np.diag(
            [self.cfg.initial_cov_xy, self.cfg.initial_cov_xy, self.cfg.initial_cov_yaw]
        )
        self.throttle = Throttle(self.cfg.warn_period)
        self.map: GridMap | None = None
        self.robots = {name: _Robot(name, i) for i, name in enumerate(self.cfg.robots)}
        self.pub_pose: dict[str, object] = {}
        self.pub_particles: dict[str, object] = {}
        self._pose_msg: dict[str, PoseWithCovarianceStamped] = {}
        self.create_subscription(OccupancyGrid, C.MAP.name, self._on_map, qos(C.MAP.qos))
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
            self.create_subscription(
                Odometry, C.robot_topic(name, C.ODOM),
                lambda msg, n=name: self._on_odom(n, msg), qos(C.ODOM.qos),
            )
            self.create_subscription(
                BeaconRanges, C.robot_topic(name, C.BEACONS),
                lambda msg, n=name: self._on_beacons(n, msg), qos(C.BEACONS.qos),
            )
            self.create_subscription(
                PoseWithCovarianceStamped, C.robot_topic(name, C.INITIAL_POSE),
                lambda msg, n=name: self._on_initialpose(n, msg), qos(C.INITIAL_POSE.qos),
            )
        # Wall-clock timer: flushes readings whose odometry did not come in time.
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(max(self.cfg.odom_wait / 2, 0.005), self._flush_pending,
                          clock=self._wall)
        self.get_logger().info(
            f"localizing {list(self.cfg.robots)} with {self.cfg.variant}, "
            f"{self.cfg.n_particles} particles; waiting for /map"
        )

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
            robot.odom_used = robot.odom
            robot.pending = None
        self.get_logger().info(
            f"map {gm.cols}x{gm.rows} cells at {gm.resolution} m: filters (re)started"
        )

    def _on_odom(self, name: str, msg: Odometry) -> None:
        robot = self.robots[name]
        try:
            pose = pose_from_odom(msg)
        except MeasurementError as exc:
            self._warn(f"odom_{name}", f"{name}: dropping odometry: {exc}")
            return
        robot.odom = pose
        robot.odom_ns = stamp_ns(msg.header.stamp)
        if robot.odom_used is None:
            robot.odom_used = pose
        if robot.pending is not None and robot.odom_ns >= robot.pending[2]:
            self._process(robot)

    def _on_beacons(self, name: str, msg: BeaconRanges) -> None:
        robot = self.robots[name]
        if self.map is None or robot.pf is None:
            self._warn(f"nomap_{name}", f"{name}: dropping beacon reading: no /map yet")
            return
        try:
            reading = reading_from_msg(msg)
        except MeasurementError as exc:
            self._warn(f"beacons_{name}", f"{name}: dropping beacon reading: {exc}")
            return
        if robot.pending is not None:  # its odometry never came: use what there is
            self._process(robot)
        robot.pending = (reading, msg.header.stamp, stamp_ns(msg.header.stamp), time.monotonic())
        if robot.odom_ns >= robot.pending[2]:
            self._process(robot)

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
        now = time.monotonic()
        for robot in self.robots.values():
            if robot.pending is not None and now - robot.pending[3] >= self.cfg.odom_wait:
                self._process(robot)

    # ---------------------------------------------------------------- update

    def _process(self, robot: _Robot) -> None:
        """Predict with the odometry since the last update, correct, publish."""
        reading, stamp, _, _ = robot.pending
        robot.pending = None
        pf = robot.pf
        if pf is None:
            return
        t = from_time_msg(stamp)
        if robot.odom is not None and robot.odom_used is not None:
            dt = 0.0 if robot.t_used is None else max(0.0, t - robot.t_used)
            pf.predict(_increment(robot.odom_used, robot.odom), dt)
            robot.odom_used = robot.odom
        robot.t_used = t
        try:
            est = pf.update(reading)
        except (ValueError, FloatingPointError) as exc:  # defensive: never crash the node
            self._warn(f"update_{robot.name}", f"{robot.name}: update failed: {exc}")
            return
        if not np.all(np.isfinite(est.pose)):
            self._warn(f"nan_{robot.name}", f"{robot.name}: non-finite estimate, re-initialising")
            pf.reset_global()
            return
        robot.updates += 1
        m = self._pose_msg[robot.name]
        m.header.stamp = stamp
        fill_pose_msg(m, est)
        self.pub_pose[robot.name].publish(m)
        k = self.cfg.particles_every
        if k and robot.updates % k == 0:
            pa = particles_msg(pf.particles, self.cfg.particles_max)
            pa.header.stamp = stamp
            self.pub_particles[robot.name].publish(pa)


def main(args: list[str] | None = None) -> int:
    """Entry point ``localization-node``."""
    return spin_node(LocalizationNode, "localization-node", args,
                     schema=(LocalizationConfig, NODE_NAME))


if __name__ == "__main__":
    sys.exit(main())
