"""What ``msl-topic`` and ``msl-node`` share: options, a short-lived node, QoS, graph output."""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any

#: Seconds a command spins before it reads the graph (discovery), like ros2's --spin-time.
DEFAULT_SPIN_TIME_S = 1.0
EXIT_OK, EXIT_FAILURE, EXIT_USAGE = 0, 1, 2


def add_graph_arguments(p: argparse.ArgumentParser) -> None:
    """``--spin-time``, ``-s/--use-sim-time`` and ``--no-daemon`` (ros2's common flags)."""
    p.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S, metavar="S",
                   help=f"seconds to spin for discovery before reading the graph "
                        f"(default {DEFAULT_SPIN_TIME_S})")
    p.add_argument("-s", "--use-sim-time", action="store_true",
                   help="take the node's time from /clock")
    p.add_argument("--no-daemon", action="store_true",
                   help="accepted for ros2 compatibility: there is no daemon, every call "
                        "discovers the graph itself")


def add_qos_arguments(p: argparse.ArgumentParser) -> None:
    """ros2's QoS override flags; unset values follow the publishers' offers."""
    p.add_argument("--qos-profile", choices=("default", "sensor_data", "system_default",
                                             "services_default", "parameters",
                                             "parameter_events", "action_status_default"),
                   help="preset profile to start from (default: compatible with the "
                        "publishers)")
    p.add_argument("--qos-depth", type=int, metavar="N", help="queue depth (default 10)")
    p.add_argument("--qos-history", choices=("keep_last", "keep_all", "system_default"),
                   help="history policy (default keep_last)")
    p.add_argument("--qos-reliability", choices=("reliable", "best_effort", "system_default"),
                   help="reliability (default: reliable if every publisher offers it, "
                        "else best_effort)")
    p.add_argument("--qos-durability", choices=("transient_local", "volatile",
                                                "system_default"),
                   help="durability (default: transient_local if every publisher offers it, "
                        "else volatile)")


def subscription_qos(args: argparse.Namespace, offers: list[Any]) -> Any:
    """The QoS to subscribe with: overrides first, else compatible with every offer.

    ``offers``: the publishers' ``QoSProfile`` objects (``TopicEndpointInfo.qos_profile``).
    """
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        QoSPresetProfiles,
        QoSProfile,
        ReliabilityPolicy,
    )

    if args.qos_profile:
        base = QoSPresetProfiles.get_from_short_key(args.qos_profile)
        q = QoSProfile(history=base.history, depth=base.depth, reliability=base.reliability,
                       durability=base.durability)
    else:
        rel = ReliabilityPolicy.RELIABLE if offers and all(
            o.reliability == ReliabilityPolicy.RELIABLE for o in offers) \
            else ReliabilityPolicy.BEST_EFFORT
        dur = DurabilityPolicy.TRANSIENT_LOCAL if offers and all(
            o.durability == DurabilityPolicy.TRANSIENT_LOCAL for o in offers) \
            else DurabilityPolicy.VOLATILE
        q = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=rel,
                       durability=dur)
    if args.qos_depth is not None:
        q.depth = args.qos_depth
    if args.qos_history:
        q.history = HistoryPolicy.get_from_short_key(args.qos_history)
    if args.qos_reliability:
        q.reliability = ReliabilityPolicy.get_from_short_key(args.qos_reliability)
    if args.qos_durability:
        q.durability = DurabilityPolicy.get_from_short_key(args.qos_durability)
    return q


class Stop:
    """SIGINT / SIGTERM set ``stop.set`` (rclpy's handlers are not installed)."""

    def __init__(self) -> None:
        self.set = False
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._handle)

    def _handle(self, _sig: int, _frame: object) -> None:
        self.set = True


@contextlib.contextmanager
def cli_node(name: str, use_sim_time: bool = False) -> Iterator[tuple[Any, Any, Stop]]:
    """(node, executor, stop) of a hidden command-line node (``_msl_<name>_<pid>``)."""
    import os

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.signals import SignalHandlerOptions

    stop = Stop()
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(
        f"_msl_{name}_{os.getpid()}", start_parameter_services=False,
        parameter_overrides=[Parameter("use_sim_time", value=use_sim_time)])
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        yield node, ex, stop
    finally:
        ex.shutdown(timeout_sec=0)
        node.destroy_node()
        rclpy.try_shutdown()


def spin_for(ex: Any, seconds: float, stop: Stop, until: Callable[[], bool] = lambda: False
             ) -> bool:
    """Spin ``ex`` for ``seconds`` (None: forever) or until ``until()``; False if stopped."""
    end = None if seconds is None else time.monotonic() + seconds
    while not stop.set:
        if until():
            return True
        if end is not None and time.monotonic() >= end:
            return True
        ex.spin_once(timeout_sec=0.05 if end is None else max(0.0, min(0.05, end -
                                                                         time.monotonic())))
    return False


def is_hidden(name: str) -> bool:
    """True for a hidden topic or node: a name token starting with ``_``."""
    return any(tok.startswith("_") for tok in name.split("/") if tok)


def qos_lines(q: Any, indent: str = "  ") -> list[str]:
    """A QoS profile as ``ros2 topic info -v`` prints it."""
    def dur(d: Any) -> str:
        ns = int(d.nanoseconds)
        return "Infinite" if ns in (0, 9223372036854775807) else f"{ns} nanoseconds"

    depth = "UNKNOWN" if int(q.depth) == 0 else str(q.depth)
    return [f"{indent}Reliability: {q.reliability.name}",
            f"{indent}History (Depth): {q.history.name if depth != 'UNKNOWN' else ''}"
            f"{'(' + depth + ')' if depth != 'UNKNOWN' else 'UNKNOWN'}",
            f"{indent}Durability: {q.durability.name}",
            f"{indent}Lifespan: {dur(q.lifespan)}",
            f"{indent}Deadline: {dur(q.deadline)}",
            f"{indent}Liveliness: {q.liveliness.name}",
            f"{indent}Liveliness lease duration: {dur(q.liveliness_lease_duration)}"]


def out(text: str = "") -> None:
    """Print a line (a closed pipe, e.g. ``| head``, ends quietly)."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        sys.stderr.close()
        raise SystemExit(EXIT_OK) from None


def err(prog: str, text: str) -> None:
    """``prog: text`` on stderr."""
    print(f"{prog}: {text}", file=sys.stderr, flush=True)
