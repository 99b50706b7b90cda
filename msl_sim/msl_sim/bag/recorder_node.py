"""``msl-bag record``: the recorder node (thin rclpy shell around :class:`BagWriter`).

* Discovers topics every ``discovery_period_s`` (wall/steady clock) and
  subscribes to each selected topic as soon as it has a publisher, so topics
  that appear later are picked up.
* Each subscription is raw (CDR bytes, never deserialized), KEEP_LAST with a
  deep queue (``qos_depth``, default 1000) for zero loss in bursts, and
  requests reliability / durability matched to the publishers' offers
  (rosbag2's rule: reliable / transient local when every publisher offers
  it, so a latched ``/map`` published before the recorder started is
  captured). If a publisher appears later whose offer is incompatible with
  the subscription (best effort, or volatile against a transient-local
  request), the subscription is recreated (checked about once a second)
  with the weaker request and volatile, so latched history is not recorded
  twice; messages in flight during the switch may be lost.
* Log time = the node clock when the message is taken (sim time under
  ``--use-sim-time``); publish time = the DDS source timestamp from the
  rclpy ``MessageInfo`` (the publisher's wall clock, as rosbag2), falling
  back to the log time when the middleware gives none; sequence = the
  publication sequence number.
* The callback drains every message already queued on its subscription, so
  the executor's per-wake-up cost is paid once per burst, not per message.
* Particle clouds (``/<robot>/particles``, the largest stream by far) are
  decimated: one message in ``particles_every`` is kept (default 10; 1 keeps
  all, 0 drops them).
* Chunks are written out at least every ``flush_period_s``; a new file is
  started every ``max_bag_duration_s`` of log time or ``max_bag_size`` bytes
  (``ros2 bag record -d / -b``); ``resume`` continues an existing bag in its
  next file (a recorder restarted after a crash). SIGINT / SIGTERM (or
  ``stop_after_s`` wall seconds) finish the file (index, summary) and write
  ``metadata.yaml``.
"""

from __future__ import annotations

import re
import sys
import time
from dataclasses import dataclass
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from msl_sim.bag.options import RecordOptions
from msl_sim.bag.qos_yaml import request_for_offers
from msl_sim.bag.ros_shell import StopFlag, import_message_type, profile_data, run_node
from msl_sim.bag.topics import TopicFilter
from msl_sim.bag.writer import BagWriter

#: Topics decimated by ``particles_every`` (the localization node's particle clouds).
PARTICLES_TOPIC = re.compile(r"/particles$")


@dataclass
class _Recorded:
    """State of one recorded topic."""

    name: str
    type_name: str
    msg_type: Any
    channel_id: int
    reliable: bool
    transient: bool
    sub: Any = None
    received: int = 0
    keep_every: int = 1  # write one message in this many (decimation)


class RecorderNode(Node):
    """Records the selected topics to one MCAP bag (see module docstring)."""

    def __init__(self, opts: RecordOptions) -> None:
        opts.validate()
        super().__init__(
            opts.node_name,
            parameter_overrides=[Parameter("use_sim_time", value=bool(opts.use_sim_time))],
        )
        self.opts = opts
        self.filter = TopicFilter(
            tuple(opts.topics), opts.regex, opts.exclude, opts.all_topics, opts.include_hidden
        )
        self.writer = BagWriter(
            opts.output,
            compression=opts.compression,
            chunk_size=opts.chunk_size,
            flush_period_s=opts.flush_period_s,
            overwrite=opts.overwrite,
            max_file_duration_s=opts.max_bag_duration_s,
            max_file_size=opts.max_bag_size,
            resume=opts.resume,
        )
        self.recorded: dict[str, _Recorded] = {}
        self._ignored: set[str] = set()
        self._clock = self.get_clock()
        self.stop_requested = False
        self._passes = 0
        self._t_start = time.monotonic()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(opts.discovery_period_s, self.discover, clock=steady)
        self.create_timer(min(0.1, max(opts.flush_period_s / 2, 0.01)),
                          self.writer.flush_if_due, clock=steady)
        if opts.stop_after_s is not None:
            self.create_timer(0.05, self._check_duration, clock=steady)
        resumed = f" (resuming a bag of {self.writer.resumed_files} file(s))" \
            if self.writer.resumed_files else ""
        self.get_logger().info(f"recording to {self.writer.path}{resumed}")
        self.discover()

    # ---------------------------------------------------------------- discovery
    def discover(self) -> None:
        """Subscribe to selected topics that have publishers; adapt QoS to new offers.

        Offers of already recorded topics are re-checked about once a second.
        """
        self._passes += 1
        recheck = self._passes % max(1, round(1.0 / self.opts.discovery_period_s)) == 0
        for name, types in self.get_topic_names_and_types():
            if name in self._ignored:
                continue
            rec = self.recorded.get(name)
            if rec is not None:
                if recheck:
                    self._maybe_downgrade(rec)
                continue
            if not self.filter.matches(name) or (
                    self.opts.particles_every == 0 and PARTICLES_TOPIC.search(name)):
                continue
            if len(types) != 1:
                self.get_logger().warning(f"{name}: several types {types}, not recorded")
                self._ignored.add(name)
                continue
            infos = self.get_publishers_info_by_topic(name)
            if not infos:
                continue  # no publisher yet: subscribe when one appears
            self._subscribe(name, types[0], infos)

    def _subscribe(self, name: str, type_name: str, infos: list[Any]) -> None:
        try:
            msg_type = import_message_type(type_name)
        except (ImportError, AttributeError) as exc:
            self.get_logger().warning(f"{name}: cannot import {type_name} ({exc}), not recorded")
            self._ignored.add(name)
            return
        offers = [profile_data(i.qos_profile) for i in infos]
        reliable, transient = request_for_offers(offers)
        type_hash = str(infos[0].topic_type_hash) if infos[0].topic_type_hash else None
        if type_hash is not None and not type_hash.startswith("RIHS"):
            type_hash = None
        cid = self.writer.add_topic(name, type_name, offers, type_hash=type_hash)
        rec = _Recorded(name, type_name, msg_type, cid, reliable, transient,
                        keep_every=self.opts.particles_every if PARTICLES_TOPIC.search(name)
                        else 1)
        self._create_sub(rec)
        self.recorded[name] = rec
        self.get_logger().info(
            f"subscribed to {name} [{type_name}] "
            f"{'reliable' if reliable else 'best_effort'}/"
            f"{'transient_local' if transient else 'volatile'}"
        )

    def _create_sub(self, rec: _Recorded) -> None:
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=self.opts.qos_depth,
            reliability=ReliabilityPolicy.RELIABLE if rec.reliable
            else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if rec.transient
            else DurabilityPolicy.VOLATILE,
        )
        rec.sub = self.create_subscription(
            rec.msg_type, rec.name, self._make_callback(rec), qos, raw=True
        )

    def _maybe_downgrade(self, rec: _Recorded) -> None:
        if not (rec.reliable or rec.transient):
            return
        infos = self.get_publishers_info_by_topic(rec.name)
        if not infos:
            return
        reliable, transient = request_for_offers([profile_data(i.qos_profile) for i in infos])
        if not ((rec.reliable and not reliable) or (rec.transient and not transient)):
            return
        # The new subscription is volatile even if every publisher is still transient
        # local: a new transient-local subscription would receive the latched history
        # again (duplicates in the bag).
        rec.reliable = rec.reliable and reliable
        rec.transient = False
        self.get_logger().warning(
            f"{rec.name}: a publisher offers weaker QoS; re-subscribing "
            f"{'reliable' if rec.reliable else 'best_effort'}/volatile"
        )
        self.destroy_subscription(rec.sub)
        self._create_sub(rec)

    # ----------------------------------------------------------------- messages
    def _make_callback(self, rec: _Recorded) -> Any:
        writer, cid = self.writer, rec.channel_id
        # The node clock's handle (ROS time: sim time under use_sim_time); reading it
        # directly avoids building an rclpy Time per message.
        get_now = self._clock.handle.get_now

        every = rec.keep_every

        def on_message(data: bytes, info: dict[str, Any]) -> None:
            sub = rec.sub
            n = 0
            while True:
                if (rec.received + n) % every == 0:
                    writer.write(cid, data, get_now().nanoseconds,
                                 info.get("source_timestamp") or None,
                                 info.get("publication_sequence_number") or 0)
                n += 1
                # Drain what is already queued (cheaper than one executor wake-up each).
                try:
                    with sub.handle:
                        taken = sub.handle.take_message(rec.msg_type, True)
                except Exception:  # subscription destroyed meanwhile
                    taken = None
                if taken is None:
                    break
                data, info = taken
            rec.received += n

        return on_message

    def _check_duration(self) -> None:
        if time.monotonic() - self._t_start >= float(self.opts.stop_after_s or 0):
            self.stop_requested = True

    # -------------------------------------------------------------------- close
    def close(self) -> None:
        """Finish the bag (idempotent) and log a one-line summary."""
        if self.writer.closed:
            return
        meta = self.writer.close()
        print(
            f"[msl-bag] recorded {meta.message_count} messages on {len(meta.topics)} topics "
            f"({meta.duration_ns / 1e9:.2f} s) to {self.writer.bag_dir}",
            file=sys.stderr,
        )


def run(opts: RecordOptions, ros_args: list[str] | None = None) -> int:
    """Record until SIGINT / SIGTERM / ``stop_after_s``; returns the exit code."""
    stopped: list[StopFlag] = []
    ex: list[SingleThreadedExecutor] = []

    def make(stop: StopFlag) -> RecorderNode:
        node = RecorderNode(opts)
        stopped.append(stop)
        ex.append(SingleThreadedExecutor())
        ex[0].add_node(node)
        return node

    def body(node: RecorderNode) -> None:
        while node.context.ok() and not node.stop_requested and not stopped[0].set:
            ex[0].spin_once(timeout_sec=0.1)

    return run_node(make, body, ros_args, finish=lambda node: node.close())
