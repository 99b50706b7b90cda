"""``msl-bag play``: the player node (thin rclpy shell around :class:`BagReader`).

* One publisher per replayed topic, with the QoS it was recorded with
  (:func:`msl_sim.bag.qos_yaml.replay_profile`): latched (transient-local)
  topics are replayed transient local and stay latched while the player runs.
* Messages are published raw (the recorded CDR bytes, never deserialized),
  in log-time order, paced by wall time: a message recorded ``dt`` after the
  start is published ``dt / rate`` after playback starts.
* ``--start-offset`` skips the first seconds; the last message before the
  offset of every transient-local topic is published at the start anyway,
  so a latched ``/map`` is not lost by skipping.
* ``--clock [HZ]`` publishes ``/clock`` with bag (log) time at ``HZ``
  (default 100) and before every message that advances bag time; a
  ``/clock`` recorded in the bag is then not replayed (one clock source).
  Without ``--clock`` a recorded ``/clock`` is replayed like any topic.
* At the end the player waits (up to 5 s) until reliable subscribers have
  acknowledged everything, then exits -- or, with ``--keep-alive``, stays up
  (latched topics remain available) until SIGINT / SIGTERM.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock as ClockMsg

from msl_runtime import contract
from msl_sim.bag.errors import BagError
from msl_sim.bag.qos_yaml import QosProfileData, replay_profile
from msl_sim.bag.reader import BagMessage, BagReader
from msl_sim.bag.recorder_node import StopFlag, import_message_type
from msl_sim.bag.topics import absolute


@dataclass
class PlayOptions:
    """Options of ``msl-bag play`` (see ``msl-bag play --help``)."""

    bag: Path
    rate: float = 1.0
    loop: bool = False
    topics: list[str] | None = None
    start_offset_s: float = 0.0
    clock_hz: float | None = None
    delay_s: float = 0.0
    wait_for_subscribers_s: float = 0.0
    keep_alive: bool = False
    node_name: str = "msl_bag_player"

    def validate(self) -> None:
        """Raise :class:`BagError` naming the first bad option."""
        if not self.rate > 0:
            raise BagError("rate: must be > 0")
        if self.start_offset_s < 0:
            raise BagError("start_offset: must be >= 0 seconds")
        if self.clock_hz is not None and not self.clock_hz > 0:
            raise BagError("clock: frequency must be > 0 Hz")
        if self.delay_s < 0:
            raise BagError("delay: must be >= 0 seconds")
        if self.wait_for_subscribers_s < 0:
            raise BagError("wait_for_subscribers: must be >= 0 seconds")


def qos_profile(p: QosProfileData) -> QoSProfile:
    """Profile data as an rclpy ``QoSProfile`` (KEEP_LAST)."""
    q = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(1, p.depth),
        reliability=ReliabilityPolicy.BEST_EFFORT if p.reliability == "best_effort"
        else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if p.durability == "transient_local"
        else DurabilityPolicy.VOLATILE,
    )
    if not p.lifespan.is_infinite:
        q.lifespan = Duration(nanoseconds=p.lifespan.to_ns())
    return q


class PlayerNode(Node):
    """Replays a bag (see module docstring)."""

    def __init__(self, opts: PlayOptions) -> None:
        opts.validate()
        self.reader = BagReader(opts.bag)  # before the node: a bad bag fails fast
        super().__init__(opts.node_name)
        self.opts = opts
        bag_topics = {t.name: t for t in self.reader.topics}
        if opts.topics:
            wanted = [absolute(t) for t in opts.topics]
            for t in wanted:
                if t not in bag_topics:
                    self.get_logger().warning(f"{t}: not in the bag, ignored")
            names = [t for t in wanted if t in bag_topics]
        else:
            names = list(bag_topics)
        if opts.clock_hz is not None and contract.CLOCK.name in names:
            self.get_logger().info("--clock given: the recorded /clock is not replayed")
            names.remove(contract.CLOCK.name)
        self.publishers_: dict[str, Any] = {}
        self.profiles: dict[str, QosProfileData] = {}
        for name in names:
            info = bag_topics[name]
            try:
                msg_type = import_message_type(info.type)
            except (ImportError, AttributeError) as exc:
                self.get_logger().warning(f"{name}: cannot import {info.type} ({exc}), skipped")
                continue
            prof = replay_profile(name, info.offered_qos_profiles)
            self.profiles[name] = prof
            self.publishers_[name] = self.create_publisher(msg_type, name, qos_profile(prof))
        self.clock_pub = None
        if opts.clock_hz is not None:
            from msl_runtime.ros_common import qos

            self.clock_pub = self.create_publisher(ClockMsg, contract.CLOCK.name,
                                                   qos(contract.CLOCK.qos))
        self.stop: StopFlag | None = None
        self.published = 0
        self.published_by_topic: dict[str, int] = dict.fromkeys(self.publishers_, 0)
        self._last_clock_ns = -1

    # ------------------------------------------------------------------ helpers
    def _ok(self) -> bool:
        return self.context.ok() and not (self.stop is not None and self.stop.set)

    def _publish_clock(self, bag_ns: int) -> None:
        if self.clock_pub is None:
            return
        msg = ClockMsg()
        msg.clock.sec, msg.clock.nanosec = divmod(int(bag_ns), 1_000_000_000)
        self.clock_pub.publish(msg)
        self._last_clock_ns = bag_ns

    def _publish(self, m: BagMessage) -> None:
        if self.clock_pub is not None and m.log_time_ns > self._last_clock_ns:
            self._publish_clock(m.log_time_ns)
        self.publishers_[m.topic].publish(m.data)
        self.published += 1
        self.published_by_topic[m.topic] += 1

    def wait_for_subscribers(self, timeout_s: float) -> bool:
        """Wait until every publisher has a subscriber (or ``timeout_s``); True if all."""
        deadline = time.monotonic() + timeout_s
        while self._ok():
            missing = [n for n, p in self.publishers_.items() if p.get_subscription_count() == 0]
            if not missing:
                return True
            if time.monotonic() >= deadline:
                self.get_logger().warning(f"no subscriber after {timeout_s:.1f} s on {missing}")
                return False
            time.sleep(0.02)
        return False

    # --------------------------------------------------------------------- play
    def play_once(self) -> bool:
        """Replay the bag once; False if interrupted."""
        rate = self.opts.rate
        start = self.reader.start_ns + round(self.opts.start_offset_s * 1e9)
        topics = list(self.publishers_)
        if self.opts.start_offset_s > 0:
            self._republish_latched_before(start)
        period = 1.0 / self.opts.clock_hz if self.opts.clock_hz else None
        t0 = time.monotonic()
        next_clock = t0
        if period is not None:
            self._publish_clock(start)
            next_clock = t0 + period
        for m in self.reader.messages(topics=topics, start_ns=start):
            target = t0 + (m.log_time_ns - start) / 1e9 / rate
            while True:
                now = time.monotonic()
                if period is not None and now >= next_clock:
                    bag_now = start + int((now - t0) * rate * 1e9)
                    if bag_now > self._last_clock_ns:
                        self._publish_clock(min(bag_now, m.log_time_ns))
                    next_clock += period * max(1, int((now - next_clock) / period) + 1)
                if now >= target:
                    break
                if not self._ok():
                    return False
                wake = target if period is None else min(target, next_clock)
                time.sleep(min(max(wake - now, 0.0), 0.05))
            if not self._ok():
                return False
            self._publish(m)
        return True

    def _republish_latched_before(self, start: int) -> None:
        latched = [n for n, p in self.profiles.items() if p.transient_local]
        if not latched:
            return
        last: dict[str, BagMessage] = {}
        for m in self.reader.messages(topics=latched, end_ns=start):
            last[m.topic] = m
        for m in sorted(last.values(), key=lambda x: x.log_time_ns):
            self._publish(m)

    def wait_acked(self, timeout_s: float = 5.0) -> None:
        """Wait until reliable subscribers acknowledged everything published."""
        deadline = time.monotonic() + timeout_s
        for name, pub in self.publishers_.items():
            if self.profiles[name].reliability != "reliable":
                continue
            left = deadline - time.monotonic()
            if left <= 0:
                break
            pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))

    def play(self) -> int:
        """Delay / wait, replay (looping if asked), then hold or drain; returns messages sent."""
        if self.opts.wait_for_subscribers_s > 0:
            self.wait_for_subscribers(self.opts.wait_for_subscribers_s)
        if self.opts.delay_s > 0:
            end = time.monotonic() + self.opts.delay_s
            while self._ok() and time.monotonic() < end:
                time.sleep(0.02)
        while self._ok():
            if not self.play_once() or not self.opts.loop:
                break
        if self._ok():
            self.wait_acked()
        while self.opts.keep_alive and self._ok():
            time.sleep(0.05)
        return self.published


def run(opts: PlayOptions, ros_args: list[str] | None = None) -> int:
    """Play until the end (or SIGINT / SIGTERM); returns the exit code."""
    stop = StopFlag()
    stop.install()
    rclpy.init(args=ros_args, signal_handler_options=SignalHandlerOptions.NO)
    node: PlayerNode | None = None
    try:
        node = PlayerNode(opts)
        node.stop = stop
        node.get_logger().info(
            f"playing {node.reader.path} ({node.reader.message_count} messages, "
            f"{len(node.publishers_)} topics) at rate {opts.rate}"
        )
        node.play()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            print(f"[msl-bag] published {node.published} messages", file=sys.stderr)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def main(args: list[str] | None = None) -> int:
    """Entry point (``msl-bag play`` is the usual way: see :mod:`msl_sim.bag.cli`)."""
    from msl_sim.bag.cli import main as cli_main

    return cli_main(["play", *(args if args is not None else sys.argv[1:])])
