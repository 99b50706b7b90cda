"""The simulator node: plays a scenario's world over the topic contract.

Thin shell around :class:`~msl_sim.batch.BatchSim` (one world), the lockstep gate
(:mod:`msl_sim.lockstep`), the message builder (:mod:`msl_sim.sim_messages`) and the
referee; stepping and lags: docs/ARCHITECTURE.md "Time and stepping". Run:
``msl-sim --ros-args -p scenario:=walls_30x20 -p perfect_localization:=true``"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from msl_interfaces.msg import BeaconRanges, GradientReading, MissionStatus, SourceReport
from msl_runtime import contract as C
from msl_runtime import params as P
from msl_runtime.ros_common import (
    Throttle,
    fast_publisher,
    from_time_msg,
    monitored_subscription,
    qos,
    spin_node,
    stamp_ns,
    wait_until_ready,
)
from msl_sim import lockstep as LS
from msl_sim.batch import BatchSim
from msl_sim.config import NODE_NAME, SimConfig
from msl_sim.referee import Referee, Termination, summary_line
from msl_sim.scenario import find_scenario, load_scenario
from msl_sim.sim_messages import SimMessages
from msl_sim.world import World


class SimNode(Node):
    """The simulator with its referee (see module docstring)."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        self._configure()
        self._create_publishers()
        self._create_subscriptions()
        self.pub_map.publish(self.msgs.map)
        self._publish_markers()
        self._publish_status()
        self.get_logger().info(
            f"scenario {self.scn.summary()}; mode {self.cfg.mode}; robots {self.robots}; "
            f"perfect_localization={self.cfg.perfect_localization}")

    def _configure(self) -> None:
        """Parameters, scenario, world, simulator, referee, lockstep state."""
        P.declare(self, SimConfig)
        self.cfg: SimConfig = P.read(self, SimConfig)
        self.scn = load_scenario(find_scenario(self.cfg.scenario))
        self.seed = self.scn.seed if self.cfg.seed < 0 else self.cfg.seed
        self.world = World(self.scn)
        self.robots = self.scn.robot_names()
        self.sim = BatchSim(self.world, 1, len(self.robots), np.random.default_rng(self.seed))
        m = self.scn.mission
        self.dt = float(m.dt)
        self.timeout = m.lockstep_timeout if self.cfg.lockstep_timeout < 0 \
            else self.cfg.lockstep_timeout
        lost_after = m.lost_after if self.cfg.lost_after < 0 else self.cfg.lost_after
        self.gate = LS.LockstepGate(len(self.robots), lost_after, self.cfg.mode == "lockstep")
        self.referee = Referee(self.world, self.robots, m.confirm_radius, m.coverage_goal,
                               m.max_time)
        self.reports: LS.StampedEvents[SourceReport] = LS.StampedEvents(C.REPORT_LAG_S)
        self.decisions: LS.StampedEvents[SourceReport] = LS.StampedEvents(C.CONFIRM_LAG_S)
        self.source_writers = [(C.SOURCES_REPORTED, self.cfg.wait_reporters)] + [
            (t, self.cfg.wait_deciders) for t in (C.SOURCES_CONFIRMED, C.SOURCES_REJECTED)]
        self.poses: LS.StampedEvents[tuple] = LS.StampedEvents(C.REPORT_LAG_S)  # scored when due
        self.msgs = SimMessages(self.world, self.robots, self.cfg.perfect_localization)
        self.tick, self.state = 0, MissionStatus.STATE_WAITING
        self.truth_by_stamp: dict[int, np.ndarray] = {}
        self.poses_seen = LS.OncePer(60 * len(self.robots))  # (robot, stamp ns) scored
        self.throttle = Throttle(2.0)
        self.wall_start = time.monotonic()
        self.finished, self.lockstep_timeouts = False, 0  # ticks closed by the timeout
        self.executed = np.zeros((len(self.robots), 2))  # executed (v, w) of the last tick

    def _create_publishers(self) -> None:
        self.pub_map = self.create_publisher(type(self.msgs.map), C.MAP.name, qos(C.MAP.qos))
        self.pub_status = self.create_publisher(MissionStatus, C.MISSION_STATUS.name,
                                                qos(C.MISSION_STATUS.qos))
        self.pub_markers = self.create_publisher(MarkerArray, C.SIM_MARKERS.name,
                                                 qos(C.SIM_MARKERS.qos))
        kinds = [("odom", Odometry, C.ODOM), ("beacons", BeaconRanges, C.BEACONS),
                 ("gradient", GradientReading, C.GRADIENT), ("truth", Odometry, C.GROUND_TRUTH)]
        if self.cfg.perfect_localization:
            kinds.append(("pose", PoseWithCovarianceStamped, C.POSE))
        # (publisher, reused message refilled by fill_tick) of every tick: /clock, readings, /tf
        self.tick_pubs = [(fast_publisher(self, Clock, C.CLOCK.name, C.CLOCK.qos), self.msgs.clock)]
        for name, m in zip(self.robots, self.msgs.per_robot, strict=True):
            self.tick_pubs += [(fast_publisher(self, typ, C.robot_topic(name, spec), spec.qos),
                                getattr(m, key)) for key, typ, spec in kinds]
        if self.cfg.publish_tf:
            self.tick_pubs.append((fast_publisher(self, TFMessage, C.TF.name, C.TF.qos),
                                   self.msgs.tf))

    def _create_subscriptions(self) -> None:
        subs = [(TwistStamped, C.CMD_VEL, self._on_cmd)]
        if not self.cfg.perfect_localization:
            subs.append((PoseWithCovarianceStamped, C.POSE, self._on_pose))
        for r, name in enumerate(self.robots):
            for typ, spec, cb in subs:  # lost commands and poses are reported (throttled)
                monitored_subscription(self, typ, C.robot_topic(name, spec),
                                       C.sensor_subscription(self.cfg.sensor_qos),
                                       lambda msg, r=r, cb=cb: cb(r, msg), self.throttle,
                                       lost_event=False)
        for spec, events in ((C.SOURCES_REPORTED, self.reports),
                             (C.SOURCES_CONFIRMED, self.decisions),
                             (C.SOURCES_REJECTED, self.decisions)):
            self.create_subscription(SourceReport, spec.name,
                                     lambda msg, ev=events: self._on_source(ev, msg),
                                     qos(spec.qos))

    def _publish_markers(self) -> None:
        self.pub_markers.publish(self.msgs.markers(self.tick * self.dt, self.sim.confirmed[0],
                                                   float(self.sim.tide_level[0])))

    def _publish_status(self) -> None:
        self.pub_status.publish(self.msgs.status(self.state, self.tick, self.tick * self.dt,
                                                 self.referee, self.gate.lost))

    def _publish_readings(self) -> None:
        """Open the tick; publish /clock and every robot's readings stamped t_k."""
        sim = self.sim
        stamp = self.msgs.fill_tick(self.tick * self.dt, sim.pose[0], sim.odom[0],
                                    self.executed, sim.sense_gradient(), sim.sense_beacons())
        t_ns = stamp_ns(stamp)
        self.gate.open(t_ns)
        self.truth_by_stamp[t_ns] = sim.pose[0].copy()
        if len(self.truth_by_stamp) > 60:  # the last 60 ticks (dicts keep insertion order)
            del self.truth_by_stamp[next(iter(self.truth_by_stamp))]
        self._send_readings()

    def _send_readings(self) -> None:  # the open tick's /clock, readings, /tf (again: 1st tick)
        for pub, msg in self.tick_pubs:
            pub.publish(msg)

    def _on_cmd(self, r: int, msg: TwistStamped) -> None:
        res = self.gate.offer(r, stamp_ns(msg.header.stamp), msg.twist.linear.x,
                              msg.twist.angular.z)
        if res == LS.Offer.NON_FINITE and self.throttle(f"cmd_nan_{r}"):
            self.get_logger().warning(f"dropping non-finite cmd_vel of {self.robots[r]}")
        elif res == LS.Offer.REVIVED:
            self.get_logger().info(f"{self.robots[r]} speaks again: waiting for it")

    def _on_pose(self, r: int, msg: PoseWithCovarianceStamped) -> None:
        key = (r, stamp_ns(msg.header.stamp))
        if not self.poses_seen.first(key):  # the same estimate again (a re-sent tick)
            return
        truth = self.truth_by_stamp.get(key[1])
        x, y = msg.pose.pose.position.x, msg.pose.pose.position.y
        if truth is not None and math.isfinite(x) and math.isfinite(y):  # arrival order and
            self.poses.offer(from_time_msg(msg.header.stamp),  # the last ticks do not matter
                             (self.robots[r], (x, y), (truth[r, 0], truth[r, 1])))

    def _on_source(self, events: LS.StampedEvents[SourceReport], msg: SourceReport) -> None:
        """Reports, confirmations and rejections wait in ``events`` until their lag passed."""
        if not (math.isfinite(msg.position.x) and math.isfinite(msg.position.y)):
            if self.throttle("source_nan"):
                self.get_logger().warning(f"dropping source message of {msg.robot!r} "
                                          "with a non-finite position")
            return
        late = events.late
        events.offer(from_time_msg(msg.header.stamp), msg)
        if events.late > late and self.throttle("source_late"):
            self.get_logger().warning(
                f"source message of {msg.robot!r} stamped {from_time_msg(msg.header.stamp):.2f}"
                " s arrived after its lag: this run is not reproducible")

    def _apply_due_events(self, t_s: float) -> None:
        """Score the reports and pose estimates due at ``t_s``; apply due decisions."""
        for _, (name, est, truth) in self.poses.due(t_s):
            self.referee.on_pose_estimate(name, est, truth)
        for stamp, msg in self.reports.due(t_s):
            self.referee.on_report(msg.robot, msg.position.x, msg.position.y, stamp)
        for stamp, msg in self.decisions.due(t_s):
            x, y = msg.position.x, msg.position.y
            if msg.status in (SourceReport.STATUS_REJECTED, SourceReport.STATUS_UNREACHABLE):
                self.referee.on_rejection(
                    msg.robot, x, y, stamp, msg.status == SourceReport.STATUS_UNREACHABLE,
                    msg.reason, msg.report_robot, int(msg.report_id))
                continue
            idx = self.sim.confirm(0, np.array([x, y]))
            self.referee.on_confirmation(msg.robot, x, y, stamp, int(idx))
            self.get_logger().info(
                f"confirmation by {msg.robot} at ({x:.2f}, {y:.2f}): "
                + (f"source {idx} attenuated" if idx >= 0 else "no source there (false report)"))
            self._publish_markers()

    def _advance(self) -> None:
        """Close the tick, step the world with its commands and score it."""
        closed = self.gate.close()
        for r in closed.newly_lost:
            self.get_logger().warning(
                f"{self.robots[r]} silent for {self.gate.silent[r]} ticks: marked lost")
        self._apply_due_events(self.tick * self.dt)
        res = self.sim.step(closed.cmds[None])
        applied = res.applied_cmd[0]  # executed: clamped, no translation where aborted
        self.executed = np.where(res.moved[0][:, None], applied, [0.0, 1.0] * applied)
        self.tick += 1
        self.referee.observe_tick(self.tick, self.tick * self.dt, self.sim.pose[0])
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
        lost = [n for n, gone in zip(self.robots, self.gate.lost, strict=True) if gone]
        self.report = rep = self.referee.report(self.scn.name, self.seed, wall, extra={
            "mode": self.cfg.mode, "perfect_localization": self.cfg.perfect_localization,
            "robots": self.robots, "lost_robots": lost,
            "late_messages": self.reports.late + self.decisions.late,
            "lockstep_timeouts": self.lockstep_timeouts})
        if self.cfg.write_report:
            out = Path(self.cfg.output_dir) if self.cfg.output_dir else (
                Path("msl_runs") / f"{self.scn.name}-{time.strftime('%Y%m%d-%H%M%S')}")
            path = self.referee.write(out, rep)
            self.get_logger().info(f"report written to {path}")
        self.get_logger().info(f"mission finished: {summary_line(rep)}")
        self.finished = True

    def _not_ready(self) -> list[str]:
        """Robots without a cmd_vel publisher yet, and topics short of readers."""
        waiting = [n for n in self.robots
                   if self.count_publishers(C.robot_topic(n, C.CMD_VEL)) == 0]
        if self.cfg.wait_subscribers > 0:
            waiting += [pub.topic_name for pub, _ in self.tick_pubs  # /tf is optional
                        if pub.topic_name != C.TF.name
                        and pub.get_subscription_count() < self.cfg.wait_subscribers]
            # commands come from other processes: count readers besides ourselves
            waiting += [t for t in (C.robot_topic(n, C.CMD_VEL) for n in self.robots)
                        if self.count_subscribers(t) < 1 + self.cfg.wait_subscribers]
        # report / decision writers (a report before its match completed would come late)
        waiting += [f"{t.name} (writers)" for t, n in self.source_writers
                    if self.count_publishers(t.name) < n]
        return waiting

    def run(self, ex: SingleThreadedExecutor) -> None:
        """Run the mission until it ends (or the context shuts down)."""
        waiting = wait_until_ready(ex, self._not_ready, self.cfg.start_timeout,
                                   ok=lambda: rclpy.ok(context=self.context))
        if waiting:
            self.get_logger().warning(f"starting before these are ready: {waiting}")
        self.state = MissionStatus.STATE_RUNNING
        self.wall_start = time.monotonic()
        self._publish_status()
        going = lambda: rclpy.ok(context=self.context) and not self.finished  # noqa: E731
        if self.cfg.mode == "lockstep":
            LS.run_lockstep(self.gate, ex, self._publish_readings, self._send_readings,
                            self._advance, going, self.timeout, self.cfg.start_timeout,
                            self._timed_out)
        else:
            LS.run_realtime(self.dt / self.cfg.realtime_factor,
                            lambda t: ex.spin_once(timeout_sec=t), self._publish_readings,
                            self._advance, going)
        while not self.cfg.exit_on_finish and rclpy.ok(context=self.context):
            ex.spin_once(timeout_sec=0.1)

    def _timed_out(self) -> None:  # a tick closed without every live robot's answer: say so
        self.lockstep_timeouts += 1
        if self.throttle("lockstep_timeout"):
            late = [n for n, w in zip(self.robots, self.gate.waiting(), strict=True) if w]
            self.get_logger().warning(f"tick {self.tick}: lockstep timeout, no answer from {late}")

    def finish_early(self) -> None:
        """On SIGINT/SIGTERM: write the report of the mission so far."""
        if not self.finished and self.state == MissionStatus.STATE_RUNNING:
            if self.referee.termination is None:
                self.referee.termination = Termination.INTERRUPTED
            self._finish()


def main(args: list[str] | None = None) -> int:
    """Entry point ``msl-sim``."""
    return spin_node(SimNode, "msl-sim", args, schema=(SimConfig, NODE_NAME),
                     run=lambda node, ex: node.run(ex),
                     on_interrupt=lambda node: node.finish_early())


if __name__ == "__main__":
    sys.exit(main())
