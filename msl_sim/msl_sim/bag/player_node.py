"""``msl-bag play``: the player node (thin rclpy shell around :class:`BagReader`).

* One publisher per replayed topic, with the QoS it was recorded with
  (:func:`msl_sim.bag.qos_yaml.replay_profile`): latched (transient-local)
  topics are replayed transient local and stay latched while the player runs.
  Topics: all, or ``--topics`` / ``--regex``, minus ``--exclude-regex`` /
  ``--exclude-topics``; ``--remap old:=new`` publishes a topic under another
  name (``ros2 bag play`` rules).
* Messages are published raw (the recorded CDR bytes, never deserialized),
  ordered and paced by publish time (``--message-order sent``, default) or log
  time (``received``), see :mod:`msl_sim.bag.playback`: a message ``dt`` after
  the start goes out ``dt / rate`` after playback starts.
* ``--start-offset`` skips the first seconds; the last message before the
  offset of every transient-local topic is published at the start anyway,
  so a latched ``/map`` is not lost by skipping.
* ``--clock [HZ]`` publishes ``/clock`` from the playback time base at ``HZ``
  (default 100) and before every message that advances it, never going back
  in time; a ``/clock`` recorded in the bag is then not replayed (one clock
  source). Without ``--clock`` a recorded ``/clock`` is replayed like any topic.
* At the end the player waits (up to 5 s) until reliable subscribers have
  acknowledged everything, then exits -- or, with ``--keep-alive``, stays up
  (latched topics remain available) until SIGINT / SIGTERM.
"""

from __future__ import annotations

import sys
import time
from typing import Any

from rclpy.duration import Duration
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg

from msl_runtime import contract
from msl_runtime.ros_common import qos
from msl_sim.bag.options import PlayOptions
from msl_sim.bag.playback import MonotoneClock, Reorder, pace_ns
from msl_sim.bag.qos_yaml import QosProfileData, replay_profile
from msl_sim.bag.reader import BagMessage, BagReader
from msl_sim.bag.ros_shell import StopFlag, import_message_type, qos_profile, run_node
from msl_sim.bag.topics import absolute, select_for_playback


class PlayerNode(Node):
    """Replays a bag (see module docstring)."""

    def __init__(self, opts: PlayOptions) -> None:
        opts.validate()
        self.reader = BagReader(opts.bag)  # before the node: a bad bag fails fast
        super().__init__(opts.node_name)
        self.opts = opts
        bag_topics = {t.name: t for t in self.reader.topics}
        for t in opts.topics or ():
            if absolute(t) not in bag_topics:
                self.get_logger().warning(f"{absolute(t)}: not in the bag, ignored")
        names = select_for_playback(bag_topics, opts.topics, opts.regex, opts.exclude_regex,
                                    opts.exclude_topics)
        if opts.clock_hz is not None and contract.CLOCK.name in names:
            self.get_logger().info("--clock given: the recorded /clock is not replayed")
            names.remove(contract.CLOCK.name)
        remap = opts.remappings()
        self.publishers_: dict[str, Any] = {}
        self.profiles: dict[str, QosProfileData] = {}
        for name in names:
            info = bag_topics[name]
            try:
                msg_type = import_message_type(info.type)
            except (ImportError, AttributeError) as exc:
                self.get_logger().warning(f"{name}: cannot import {info.type} ({exc}), skipped")
                continue
            prof = replay_profile(remap.get(name, name), info.offered_qos_profiles)
            self.profiles[name] = prof
            self.publishers_[name] = self.create_publisher(msg_type, remap.get(name, name),
                                                           qos_profile(prof))
        self.clock_pub = None
        if opts.clock_hz is not None:
            self.clock_pub = self.create_publisher(ClockMsg, contract.CLOCK.name,
                                                   qos(contract.CLOCK.qos))
        self.stop: StopFlag | None = None
        self.published = 0
        self.published_by_topic: dict[str, int] = dict.fromkeys(self.publishers_, 0)
        self.clock = MonotoneClock()
        self.late = 0  # messages the reorder window could not put in publish order

    # ------------------------------------------------------------------ helpers
    def _ok(self) -> bool:
        return self.context.ok() and not (self.stop is not None and self.stop.set)

    def _publish_clock(self, bag_ns: int) -> None:
        if self.clock_pub is None or self.clock.advance(bag_ns) is None:
            return
        msg = ClockMsg()
        msg.clock.sec, msg.clock.nanosec = divmod(int(bag_ns), 1_000_000_000)
        self.clock_pub.publish(msg)

    def _publish(self, m: BagMessage, t_ns: int | None) -> None:
        if t_ns is not None:
            self._publish_clock(t_ns)
        self.publishers_[m.topic].publish(m.data)
        self.published += 1
        self.published_by_topic[m.topic] += 1

    def wait_for_subscribers(self, timeout_s: float, settle_s: float = 0.5) -> bool:
        """Wait until every publisher has a subscriber (or ``timeout_s``); True if all.

        Then ``settle_s`` more: discovery completes on the subscriber's side a
        moment after ours, and a best-effort subscriber drops what comes before.
        """
        deadline = time.monotonic() + timeout_s
        while self._ok():
            missing = [n for n, p in self.publishers_.items() if p.get_subscription_count() == 0]
            if not missing:
                time.sleep(settle_s)
                return True
            if time.monotonic() >= deadline:
                self.get_logger().warning(f"no subscriber after {timeout_s:.1f} s on {missing}")
                return False
            time.sleep(0.02)
        return False

    # --------------------------------------------------------------------- play
    def _wait_until(self, target: float, t_ns: int, start: int, t0: float) -> bool:
        """Sleep until wall time ``target``, publishing the periodic clock; False if stopped."""
        period = 1.0 / self.opts.clock_hz if self.opts.clock_hz else None
        while True:
            now = time.monotonic()
            if period is not None:
                self._publish_clock(min(start + int((now - t0) * self.opts.rate * 1e9), t_ns))
            if now >= target:
                return True
            if not self._ok():
                return False
            time.sleep(min(max(target - now, 0.0), 0.05 if period is None else period))

    def play_once(self) -> bool:
        """Replay the bag once; False if interrupted."""
        order, rate = self.opts.message_order, self.opts.rate
        messages = self.reader.messages(topics=list(self.publishers_))
        reorder = Reorder(round(self.opts.reorder_window_s * 1e9)) if order == "sent" else None
        latched = {n for n, p in self.profiles.items() if p.transient_local}
        before: dict[str, BagMessage] = {}  # last latched message before the offset
        start: int | None = None
        t0: float | None = None
        for m in (reorder(messages) if reorder is not None else messages):
            t = pace_ns(m, order)
            if start is None:
                start = t + round(self.opts.start_offset_s * 1e9)
            if t < start:
                if m.topic in latched:
                    before[m.topic] = m
                continue
            if t0 is None:  # the first message at or after the offset: playback starts
                t0 = time.monotonic()
                self._publish_clock(start)
                for old in sorted(before.values(), key=lambda x: pace_ns(x, order)):
                    self._publish(old, None)  # latched: no clock of its own (never back)
                before.clear()
            if not self._wait_until(t0 + (t - start) / 1e9 / rate, t, start, t0):
                return False
            self._publish(m, t)
        for old in before.values():  # every message before the offset: still latch these
            self._publish(old, None)
        if reorder is not None and reorder.late:
            self.late += reorder.late
            self.get_logger().warning(
                f"{reorder.late} messages were displaced by more than --reorder-window "
                f"{self.opts.reorder_window_s} s and went out after later ones")
        return True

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

    def make(stop: StopFlag) -> PlayerNode:
        node = PlayerNode(opts)
        node.stop = stop
        node.get_logger().info(
            f"playing {node.reader.bag_dir} ({node.reader.message_count} messages, "
            f"{len(node.publishers_)} topics) at rate {opts.rate}, ordered by "
            f"{'publish' if opts.message_order == 'sent' else 'log'} time")
        return node

    def finish(node: PlayerNode) -> None:
        print(f"[msl-bag] published {node.published} messages", file=sys.stderr)

    return run_node(make, lambda node: node.play(), ros_args, finish)
