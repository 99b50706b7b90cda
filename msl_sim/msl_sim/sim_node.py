"""The simulator node: plays a scenario's world over the topic contract.

Thin shell around :class:`msl_sim.batch.BatchSim` (one world) and
:class:`msl_sim.referee.Referee`. Lockstep (default): at tick k it publishes
``/clock`` = t_k and every robot's readings stamped t_k, then waits until every
live robot answered with a ``cmd_vel`` stamped t_k or ``lockstep_timeout``
wall seconds passed; missing answers are zero commands, a robot silent for
``lost_after`` ticks in a row is lost (not waited for) until it speaks again.
Realtime: a wall-clock timer steps at ``1 / dt · realtime_factor`` Hz and the
latest command of each robot wins.

Run: ``msl-sim --ros-args -p scenario:=walls_30x20 -p perfect_localization:=true``
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rclpy
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from visualization_msgs.msg import Marker, MarkerArray

from msl_interfaces.msg import BeaconRanges, GradientReading, MissionStatus, SourceReport
from msl_runtime import contract as C
from msl_runtime import params as P
from msl_runtime.msgconv import float32_array, float64_array, grid_to_msg, set_pose
from msl_runtime.ros_common import Throttle, fast_publisher, qos, stamp_ns, to_time_msg
from msl_sim.batch import BatchSim
from msl_sim.errors import EXIT_INVALID_INPUT, ConfigError, ParameterError
from msl_sim.referee import Referee, Termination
from msl_sim.scenario import Scenario, find_scenario, load_scenario
from msl_sim.world import World

NODE_NAME = "msl_sim"


def _set_planar(pose: object, xyyaw: np.ndarray) -> None:
    """Write (x, y, yaw) into a geometry_msgs/Pose in place (no new objects)."""
    x, y, yaw = (float(v) for v in xyyaw)
    pose.position.x = x
    pose.position.y = y
    pose.orientation.z = math.sin(0.5 * yaw)
    pose.orientation.w = math.cos(0.5 * yaw)


@dataclass(frozen=True)
class SimConfig:
    """Parameters of the simulator node (defaults mirrored in config/sim.yaml)."""

    scenario: str = "default_mission"  # shipped scenario name or path to a YAML file
    seed: int = -1  # -1: the scenario's seed
    mode: str = "lockstep"  # lockstep | realtime
    perfect_localization: bool = False  # publish /<robot>/pose from ground truth
    lockstep_timeout: float = -1.0  # wall s; -1: the scenario's mission.lockstep_timeout
    lost_after: int = -1  # ticks; -1: the scenario's mission.lost_after
    start_timeout: float = 10.0  # wall s to wait for every robot's cmd_vel publisher
    wait_subscribers: int = 0  # also wait until every per-robot topic has this many readers
    realtime_factor: float = 1.0  # realtime mode: sim seconds per wall second
    output_dir: str = ""  # where report.json goes; "" = ./msl_runs/<scenario>-<stamp>
    write_report: bool = True
    exit_on_finish: bool = True  # shut down after the mission ends
    max_ticks: int = 0  # 0 = no limit beyond mission.max_time
    status_every: int = 10  # publish /mission/status every N ticks

    def validate(self) -> None:
        """Raise ParameterError naming the first bad field."""
        if self.mode not in ("lockstep", "realtime"):
            raise ParameterError("mode", f"must be 'lockstep' or 'realtime', got {self.mode!r}")
        if self.realtime_factor <= 0:
            raise ParameterError("realtime_factor", "must be > 0")
        if self.start_timeout < 0:
            raise ParameterError("start_timeout", "must be >= 0")
        if self.status_every <= 0:
            raise ParameterError("status_every", "must be > 0")
        if self.max_ticks < 0:
            raise ParameterError("max_ticks", "must be >= 0")


class SimNode(Node):
    """The simulator with its referee (see module docstring)."""

    def __init__(self, cfg: SimConfig | None = None) -> None:
        super().__init__(NODE_NAME)
        P.declare(self, SimConfig)
        self.cfg = cfg or P.read(self, SimConfig)
        self.scn: Scenario = load_scenario(find_scenario(self.cfg.scenario))
        seed = self.scn.seed if self.cfg.seed < 0 else self.cfg.seed
        self.seed = seed
        self.world = World(self.scn)
        self.robots = self.scn.robot_names()
        self.sim = BatchSim(self.world, 1, len(self.robots), np.random.default_rng(seed))
        self.sim.reset()
        m = self.scn.mission
        self.dt = float(m.dt)
        self.timeout = m.lockstep_timeout if self.cfg.lockstep_timeout < 0 else \
            self.cfg.lockstep_timeout
        self.lost_after = m.lost_after if self.cfg.lost_after < 0 else self.cfg.lost_after
        self.referee = Referee(self.world, self.robots, m.confirm_radius, m.coverage_goal,
                               m.max_time)
        self.tick = 0
        self.state = MissionStatus.STATE_WAITING
        self.cmds = np.zeros((len(self.robots), 2))
        self.answered = np.zeros(len(self.robots), dtype=bool)
        self.silent = np.zeros(len(self.robots), dtype=int)
        self.lost = np.zeros(len(self.robots), dtype=bool)
        self.t_ns = 0
        self.truth_by_stamp: dict[int, np.ndarray] = {}
        self.throttle = Throttle(2.0)
        self.wall_start = time.monotonic()
        self.finished = False
        self._last_exec = np.zeros((len(self.robots), 2))  # executed (v, w) of the last tick

        # publishers
        self.pub_clock = fast_publisher(self, Clock, C.CLOCK.name, C.CLOCK.qos)
        self.pub_map = self.create_publisher(type(grid_to_msg(self.world.grid_map)), C.MAP.name,
                                             qos(C.MAP.qos))
        self.pub_status = self.create_publisher(MissionStatus, C.MISSION_STATUS.name,
                                                qos(C.MISSION_STATUS.qos))
        self.pub_markers = self.create_publisher(MarkerArray, C.SIM_MARKERS.name,
                                                 qos(C.SIM_MARKERS.qos))
        self.pubs: list[dict[str, object]] = []
        for r, name in enumerate(self.robots):
            p = {
                "odom": fast_publisher(self, Odometry, C.robot_topic(name, C.ODOM), C.ODOM.qos),
                "beacons": fast_publisher(self, BeaconRanges, C.robot_topic(name, C.BEACONS),
                                          C.BEACONS.qos),
                "gradient": fast_publisher(self, GradientReading,
                                           C.robot_topic(name, C.GRADIENT), C.GRADIENT.qos),
                "truth": fast_publisher(self, Odometry, C.robot_topic(name, C.GROUND_TRUTH),
                                        C.GROUND_TRUTH.qos),
            }
            if self.cfg.perfect_localization:
                p["pose"] = fast_publisher(self, PoseWithCovarianceStamped,
                                           C.robot_topic(name, C.POSE), C.POSE.qos)
            else:
                self.create_subscription(
                    PoseWithCovarianceStamped, C.robot_topic(name, C.POSE),
                    lambda msg, r=r: self._on_pose(r, msg), qos(C.POSE.qos))
            self.create_subscription(TwistStamped, C.robot_topic(name, C.CMD_VEL),
                                     lambda msg, r=r: self._on_cmd(r, msg), qos(C.CMD_VEL.qos))
            self.pubs.append(p)
        self.create_subscription(SourceReport, C.SOURCES_REPORTED.name, self._on_report,
                                 qos(C.SOURCES_REPORTED.qos))
        self.create_subscription(SourceReport, C.SOURCES_CONFIRMED.name, self._on_confirm,
                                 qos(C.SOURCES_CONFIRMED.qos))
        self._build_messages()
        self.pub_map.publish(self._map_msg)
        self._publish_markers()
        self._publish_status()
        self.get_logger().info(
            f"scenario {self.scn.summary()}; mode {self.cfg.mode}; robots {self.robots}; "
            f"perfect_localization={self.cfg.perfect_localization}")

    # ------------------------------------------------------------ messages
    def _build_messages(self) -> None:
        """Pre-build the message objects mutated every tick (saves allocations)."""
        self._map_msg = grid_to_msg(self.world.grid_map)
        s = self.scn
        self._ray_angles = float32_array(np.deg2rad(np.asarray(s.sensors.ray_angles_deg)))
        self._beacon_ids = [f"b{i}" for i in range(len(self.world.beacon_xy))]
        self._beacon_x = float64_array(self.world.beacon_xy[:, 0])
        self._beacon_y = float64_array(self.world.beacon_xy[:, 1])
        self._beacon_std = float64_array(np.full(len(self._beacon_ids), s.beacons.noise_std))
        self._model = (BeaconRanges.MODEL_TDOA if s.beacons.model == "tdoa"
                       else BeaconRanges.MODEL_RANGE)
        # One message object per robot and topic, mutated every tick: only the stamp
        # and the readings change (publish() serialises immediately, so reuse is safe).
        self._msgs: list[dict[str, object]] = []
        for name in self.robots:
            o = Odometry()
            o.header.frame_id = C.odom_frame(name)
            o.child_frame_id = C.base_frame(name)
            b = BeaconRanges()
            b.header.frame_id = C.MAP_FRAME
            b.model = self._model
            b.beacon_ids = self._beacon_ids
            b.beacon_x = self._beacon_x
            b.beacon_y = self._beacon_y
            b.std = self._beacon_std
            b.reference_index = int(s.beacons.reference)
            b.outlier_prob = float(s.beacons.outlier_prob)
            b.max_range = float(self.world.beacon_max_range)
            g = GradientReading()
            g.header.frame_id = C.base_frame(name)
            g.ray_angles = self._ray_angles
            g.ray_length = float(s.sensors.ray_length)
            g.noise_std = float(s.sensors.noise_std)
            gt = Odometry()
            gt.header.frame_id = C.MAP_FRAME
            gt.child_frame_id = C.base_frame(name)
            pw = PoseWithCovarianceStamped()
            pw.header.frame_id = C.MAP_FRAME
            pw.pose.covariance[0] = pw.pose.covariance[7] = pw.pose.covariance[35] = 1e-6
            self._msgs.append({"odom": o, "beacons": b, "gradient": g, "truth": gt, "pose": pw})
        self._clock_msg = Clock()

    def _publish_markers(self) -> None:
        arr = MarkerArray()
        stamp = to_time_msg(self.tick * self.dt)
        for i, (xy, inten) in enumerate(zip(self.world.source_xy, self.world.source_intensity,
                                            strict=True)):
            mk = Marker()
            mk.header.frame_id = C.MAP_FRAME
            mk.header.stamp = stamp
            mk.ns, mk.id, mk.type, mk.action = "sources", i, Marker.SPHERE, Marker.ADD
            set_pose(mk.pose, xy[0], xy[1], 0.0)
            size = 0.3 + 0.5 * float(inten)
            mk.scale.x = mk.scale.y = mk.scale.z = size
            confirmed = bool(self.sim.confirmed[0, i])
            mk.color.r, mk.color.g, mk.color.b, mk.color.a = (
                (0.1, 0.8, 0.1, 0.9) if confirmed else (0.9, 0.1, 0.1, 0.9))
            arr.markers.append(mk)
        for i, xy in enumerate(self.world.beacon_xy):
            mk = Marker()
            mk.header.frame_id = C.MAP_FRAME
            mk.header.stamp = stamp
            mk.ns, mk.id, mk.type, mk.action = "beacons", i, Marker.CUBE, Marker.ADD
            set_pose(mk.pose, xy[0], xy[1], 0.0)
            mk.scale.x = mk.scale.y = mk.scale.z = 0.3
            mk.color.r, mk.color.g, mk.color.b, mk.color.a = 0.1, 0.3, 0.9, 0.9
            arr.markers.append(mk)
        mk = Marker()
        mk.header.frame_id = C.MAP_FRAME
        mk.header.stamp = stamp
        mk.ns, mk.id, mk.type, mk.action = "current", 0, Marker.ARROW, Marker.ADD
        d = self.world.current_dir
        set_pose(mk.pose, 0.5 * self.world.width, 0.5 * self.world.height,
                 math.atan2(float(d[1]), float(d[0])))
        speed = float(self.sim.tide_level[0])
        mk.scale.x, mk.scale.y, mk.scale.z = max(0.1, 2.0 * speed), 0.15, 0.15
        mk.color.r, mk.color.g, mk.color.b, mk.color.a = 0.2, 0.7, 0.9, 0.7
        arr.markers.append(mk)
        self.pub_markers.publish(arr)

    def _publish_status(self) -> None:
        st = MissionStatus()
        st.header.frame_id = C.MAP_FRAME
        st.header.stamp = to_time_msg(self.tick * self.dt)
        st.state = self.state
        term = self.referee.termination
        st.termination = term.value if term else ""
        st.tick = self.tick
        st.sim_time_s = self.tick * self.dt
        st.coverage = self.referee.coverage()
        st.sources_total = len(self.referee.sources)
        st.sources_confirmed = self.referee.sources_confirmed()
        st.reports_received = self.referee.reports_received
        st.false_reports = self.referee.false_reports
        st.robots = list(self.robots)
        st.lost_robots = [n for n, lost in zip(self.robots, self.lost, strict=True) if lost]
        self.pub_status.publish(st)

    def _publish_readings(self) -> None:
        """Publish /clock and every robot's readings for the current tick."""
        t = self.tick * self.dt
        stamp = to_time_msg(t)
        self.t_ns = stamp_ns(stamp)
        self._clock_msg.clock = stamp
        self.pub_clock.publish(self._clock_msg)
        sim = self.sim
        grad = sim.sense_gradient()
        beac = sim.sense_beacons()
        pose = sim.pose[0]
        odom = sim.odom[0]
        self.truth_by_stamp[self.t_ns] = pose.copy()
        if len(self.truth_by_stamp) > 60:  # keep the last 60 ticks (dicts keep insertion order)
            del self.truth_by_stamp[next(iter(self.truth_by_stamp))]
        for r in range(len(self.robots)):
            p, m = self.pubs[r], self._msgs[r]
            o = m["odom"]
            o.header.stamp = stamp
            _set_planar(o.pose.pose, odom[r])
            o.twist.twist.linear.x = float(self._last_exec[r, 0])
            o.twist.twist.angular.z = float(self._last_exec[r, 1])
            p["odom"].publish(o)
            b = m["beacons"]
            b.header.stamp = stamp
            b.value = float64_array(beac[0, r])
            p["beacons"].publish(b)
            g = m["gradient"]
            g.header.stamp = stamp
            g.concentration = float32_array(grad.concentration[0, r])
            g.obstacle = grad.obstacle[0, r].tolist()
            g.center_concentration = float(grad.center[0, r])
            p["gradient"].publish(g)
            gt = m["truth"]
            gt.header.stamp = stamp
            _set_planar(gt.pose.pose, pose[r])
            p["truth"].publish(gt)
            if "pose" in p:
                pw = m["pose"]
                pw.header.stamp = stamp
                _set_planar(pw.pose.pose, pose[r])
                p["pose"].publish(pw)

    # ------------------------------------------------------------ callbacks
    def _on_cmd(self, r: int, msg: TwistStamped) -> None:
        v, w = msg.twist.linear.x, msg.twist.angular.z
        if not (math.isfinite(v) and math.isfinite(w)):
            if self.throttle(f"cmd_nan_{r}"):
                self.get_logger().warning(f"dropping non-finite cmd_vel of {self.robots[r]}")
            return
        if self.lost[r]:
            self.lost[r] = False
            self.get_logger().info(f"{self.robots[r]} speaks again: waiting for it")
        self.silent[r] = 0
        if self.cfg.mode == "lockstep":
            if stamp_ns(msg.header.stamp) != self.t_ns:
                if self.throttle(f"cmd_stamp_{r}"):
                    self.get_logger().debug(f"stale cmd_vel of {self.robots[r]} ignored")
                return
            self.answered[r] = True
        self.cmds[r] = (v, w)

    def _on_pose(self, r: int, msg: PoseWithCovarianceStamped) -> None:
        truth = self.truth_by_stamp.get(stamp_ns(msg.header.stamp))
        x, y = msg.pose.pose.position.x, msg.pose.pose.position.y
        if truth is None or not (math.isfinite(x) and math.isfinite(y)):
            return
        self.referee.on_pose_estimate(self.robots[r], (x, y), (truth[r, 0], truth[r, 1]))

    def _valid_report(self, msg: SourceReport, what: str) -> bool:
        x, y = msg.position.x, msg.position.y
        if not (math.isfinite(x) and math.isfinite(y)):
            if self.throttle(f"{what}_nan"):
                self.get_logger().warning(f"dropping {what} with non-finite position")
            return False
        return True

    def _on_report(self, msg: SourceReport) -> None:
        if self._valid_report(msg, "report"):
            self.referee.on_report(msg.robot, msg.position.x, msg.position.y,
                                   self.tick * self.dt)

    def _on_confirm(self, msg: SourceReport) -> None:
        if not self._valid_report(msg, "confirmation"):
            return
        idx = self.sim.confirm(0, np.array([msg.position.x, msg.position.y]))
        self.referee.on_confirmation(msg.robot, msg.position.x, msg.position.y,
                                     self.tick * self.dt, int(idx))
        self.get_logger().info(
            f"confirmation by {msg.robot} at ({msg.position.x:.2f}, {msg.position.y:.2f}): "
            + (f"source {idx} attenuated" if idx >= 0 else "no source there (false report)"))
        self._publish_markers()

    # ------------------------------------------------------------ stepping
    def _advance(self) -> None:
        """Step the world with the collected commands and score the tick."""
        cmd = self.cmds.copy()
        if self.cfg.mode == "lockstep":
            missing = ~self.answered
            cmd[missing] = 0.0
            self.silent[missing & ~self.lost] += 1
            newly = (self.silent >= self.lost_after) & ~self.lost
            for r in np.flatnonzero(newly):
                self.lost[r] = True
                self.get_logger().warning(
                    f"{self.robots[r]} silent for {self.silent[r]} ticks: marked lost")
        res = self.sim.step(cmd[None])
        # executed (v, w): the clamped command, without translation where it was aborted
        applied = res.applied_cmd[0]
        self._last_exec = np.where(res.moved[0][:, None], applied, [0.0, 1.0] * applied)
        self.tick += 1
        self.referee.observe_tick(self.tick, self.tick * self.dt, self.sim.pose[0])
        self.answered[:] = False
        if self.cfg.mode == "lockstep":
            self.cmds[:] = 0.0
        term = self.referee.check_termination()
        if term is None and self.cfg.max_ticks and self.tick >= self.cfg.max_ticks:
            self.referee.termination = term = Termination.TIMEOUT
        if term is not None:
            self._finish()
        elif self.tick % self.cfg.status_every == 0:
            self._publish_status()

    def _finish(self) -> None:
        self.state = MissionStatus.STATE_FINISHED
        self._publish_status()
        wall = time.monotonic() - self.wall_start
        rep = self.referee.report(self.scn.name, self.seed, wall, extra={
            "mode": self.cfg.mode,
            "perfect_localization": self.cfg.perfect_localization,
            "robots": self.robots,
            "lost_robots": [n for n, lost in zip(self.robots, self.lost, strict=True) if lost],
        })
        self.report = rep
        if self.cfg.write_report:
            out = Path(self.cfg.output_dir) if self.cfg.output_dir else (
                Path("msl_runs") / f"{self.scn.name}-{time.strftime('%Y%m%d-%H%M%S')}")
            path = self.referee.write(out, rep)
            self.get_logger().info(f"report written to {path}")
        self.get_logger().info(
            f"mission finished: {rep['termination']} after {rep['ticks']} ticks "
            f"({rep['sim_time_s']:.1f} s sim, {wall:.1f} s wall, "
            f"{rep['ticks_per_s'] or 0:.0f} ticks/s); coverage {rep['coverage']:.2f}; "
            f"sources confirmed {rep['sources_confirmed']}/{len(rep['sources'])}")
        self.finished = True

    def _live(self) -> np.ndarray:
        return ~self.lost

    def _not_ready(self) -> list[str]:
        """Robots without a cmd_vel publisher yet, and topics short of readers."""
        waiting = [n for n in self.robots
                   if self.count_publishers(C.robot_topic(n, C.CMD_VEL)) == 0]
        if self.cfg.wait_subscribers > 0:
            pubs = [self.pub_clock, *(pub for p in self.pubs for pub in p.values())]
            waiting += [pub.topic_name for pub in pubs
                        if pub.get_subscription_count() < self.cfg.wait_subscribers]
            # commands come from other processes: count readers besides ourselves
            waiting += [t for t in (C.robot_topic(n, C.CMD_VEL) for n in self.robots)
                        if self.count_subscribers(t) < 1 + self.cfg.wait_subscribers]
        return waiting

    def _wait_for_controllers(self, ex: SingleThreadedExecutor) -> None:
        deadline = time.monotonic() + self.cfg.start_timeout
        waiting = self._not_ready()
        while waiting and rclpy.ok(context=self.context) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
            waiting = self._not_ready()
        if waiting:
            self.get_logger().warning(f"starting before these are ready: {waiting}")
        # let discovery settle so the first readings are not lost
        end = time.monotonic() + 0.3
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)

    def run(self, ex: SingleThreadedExecutor) -> None:
        """Run the mission until it ends (or the context shuts down)."""
        self._wait_for_controllers(ex)
        self.state = MissionStatus.STATE_RUNNING
        self.wall_start = time.monotonic()
        self._publish_status()
        if self.cfg.mode == "lockstep":
            while rclpy.ok(context=self.context) and not self.finished:
                self._publish_readings()
                deadline = time.monotonic() + self.timeout
                while True:
                    waiting = ~self.answered & self._live()
                    if not waiting.any():
                        break
                    remaining = deadline - time.monotonic()
                    if remaining <= 0:
                        break
                    ex.spin_once(timeout_sec=remaining)
                self._advance()
        else:
            period = self.dt / self.cfg.realtime_factor
            self._publish_readings()
            next_t = time.monotonic() + period
            while rclpy.ok(context=self.context) and not self.finished:
                remaining = next_t - time.monotonic()
                if remaining > 0:
                    ex.spin_once(timeout_sec=remaining)
                    continue
                next_t += period
                self._advance()
                if not self.finished:
                    self._publish_readings()
        if not self.cfg.exit_on_finish:
            while rclpy.ok(context=self.context):
                ex.spin_once(timeout_sec=0.5)

    def finish_early(self) -> None:
        """On SIGINT/SIGTERM: write the report of the mission so far."""
        if not self.finished and self.state == MissionStatus.STATE_RUNNING:
            if self.referee.termination is None:
                self.referee.termination = Termination.INTERRUPTED
            self._finish()


def main(args: list[str] | None = None) -> int:
    """Entry point ``msl-sim``."""
    import signal

    try:
        P.check_param_files(list(sys.argv if args is None else args), SimConfig, NODE_NAME)
    except ConfigError as exc:
        print(f"msl-sim: {exc}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    rclpy.init(args=args)
    node: SimNode | None = None
    code = 0

    def _term(_sig: int, _frm: object) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _term)
    try:
        node = SimNode()
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        node.run(ex)
    except ConfigError as exc:
        print(f"msl-sim: {exc}", file=sys.stderr)
        code = EXIT_INVALID_INPUT
    except (KeyboardInterrupt, ExternalShutdownException):
        if node is not None:
            node.finish_early()
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
