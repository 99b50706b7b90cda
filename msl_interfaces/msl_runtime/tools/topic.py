"""``msl-topic``: list, echo, hz and info of topics, like ``ros2 topic`` (which has no wheel).

::

    msl-topic list [-t] [-c] [-v] [--include-hidden-topics]
    msl-topic info TOPIC [-v]
    msl-topic echo TOPIC [TYPE] [--once | -n N] [--field F] [--no-arr] [--no-str]
                   [--flow-style] [-l N | -f] [-i] [--raw] [--timeout S] [--qos-* ...]
    msl-topic hz TOPIC [-w N] [--wall-time] [--duration S] [--qos-* ...]

Any message type the workspace has: the type comes from discovery (or the
TYPE argument) and is imported by name. ``echo`` and ``hz`` subscribe with a
QoS compatible with every publisher (reliable only if all publishers are,
transient local only if all are, so a latched ``/map`` is received) unless
``--qos-*`` says otherwise. Exit codes: 0 ok, 1 nothing received / unknown
topic or type, 2 bad arguments.
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
import time
from collections import deque
from typing import Any

from msl_runtime.tools.common import (
    EXIT_FAILURE,
    EXIT_OK,
    add_graph_arguments,
    add_qos_arguments,
    cli_node,
    err,
    is_hidden,
    out,
    qos_lines,
    spin_for,
    subscription_qos,
)

PROG = "msl-topic"


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``msl-topic``."""
    p = argparse.ArgumentParser(prog=PROG, description="Topic introspection (ros2 topic).",
                                epilog="Exit codes: 0 ok, 1 nothing found or received, "
                                       "2 bad arguments.")
    sub = p.add_subparsers(dest="verb", required=True)
    ls = sub.add_parser("list", help="the topics of the graph")
    ls.add_argument("-t", "--show-types", action="store_true", help="also the types")
    ls.add_argument("-c", "--count-topics", action="store_true", help="only their number")
    ls.add_argument("--include-hidden-topics", action="store_true",
                    help="also hidden topics (a name token starting with '_')")
    ls.add_argument("-v", "--verbose", action="store_true",
                    help="publishers and subscribers of every topic")
    add_graph_arguments(ls)

    info = sub.add_parser("info", help="type, publishers and subscribers of a topic")
    info.add_argument("topic")
    info.add_argument("-v", "--verbose", action="store_true",
                      help="every endpoint: node, type hash, GID and QoS")
    add_graph_arguments(info)

    e = sub.add_parser("echo", help="print the messages of a topic as YAML")
    e.add_argument("topic")
    e.add_argument("type", nargs="?", help="message type pkg/msg/Type (default: discovered)")
    e.add_argument("--once", action="store_true", help="print the first message and exit")
    e.add_argument("-n", "--count", type=int, metavar="N",
                   help="print N messages and exit (rostopic echo -n)")
    e.add_argument("--timeout", type=float, metavar="S",
                   help="give up after S seconds without a message (exit code 1)")
    e.add_argument("--field", help="print only this field (dotted path, e.g. pose.pose)")
    e.add_argument("-f", "--full-length", action="store_true", help="never truncate arrays")
    e.add_argument("-l", "--truncate-length", type=int, default=128, metavar="N",
                   help="show at most N items of an array (default 128)")
    e.add_argument("--no-arr", action="store_true", help="do not print arrays")
    e.add_argument("--no-str", action="store_true", help="do not print strings")
    e.add_argument("--flow-style", action="store_true", help="YAML flow style")
    e.add_argument("-i", "--include-message-info", action="store_true",
                   help="also print each message's info (timestamps, sequence number)")
    e.add_argument("--raw", action="store_true", help="print the serialized bytes (CDR)")
    add_qos_arguments(e)
    add_graph_arguments(e)

    hz = sub.add_parser("hz", help="the publishing rate of a topic")
    hz.add_argument("topic")
    hz.add_argument("-w", "--window", type=int, default=10000, metavar="N",
                    help="rate over the last N messages (default 10000)")
    hz.add_argument("--wall-time", action="store_true",
                    help="time messages with the wall clock even with --use-sim-time")
    hz.add_argument("--duration", type=float, metavar="S",
                    help="stop after S seconds (default: until Ctrl-C)")
    add_qos_arguments(hz)
    add_graph_arguments(hz)
    return p


# --------------------------------------------------------------------------- verbs
def cmd_list(args: argparse.Namespace) -> int:
    """``msl-topic list``."""
    with cli_node("topic", args.use_sim_time) as (node, ex, stop):
        spin_for(ex, args.spin_time, stop)
        topics = sorted(t for t in node.get_topic_names_and_types()
                        if args.include_hidden_topics or not is_hidden(t[0]))
        if args.count_topics:
            out(str(len(topics)))
            return EXIT_OK
        if args.verbose:
            for label, count in (("Published topics", node.count_publishers),
                                 ("Subscribed topics", node.count_subscribers)):
                out(f"{label}:")
                for name, types in topics:
                    n = count(name)
                    if n:
                        out(f" * {name} [{', '.join(types)}] {n} "
                            f"{'publisher' if label[0] == 'P' else 'subscriber'}"
                            f"{'s' if n > 1 else ''}")
                out()
            return EXIT_OK
        for name, types in topics:
            out(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return EXIT_OK


def cmd_info(args: argparse.Namespace) -> int:
    """``msl-topic info``."""
    topic = _absolute(args.topic)
    with cli_node("topic", args.use_sim_time) as (node, ex, stop):
        spin_for(ex, args.spin_time, stop)
        types = dict(node.get_topic_names_and_types()).get(topic)
        if types is None:
            err(PROG, f"unknown topic '{topic}'")
            return EXIT_FAILURE
        out(f"Type: {', '.join(types)}")
        for label, infos in (("Publisher", node.get_publishers_info_by_topic(topic)),
                             ("Subscription", node.get_subscriptions_info_by_topic(topic))):
            if args.verbose:
                out()
            out(f"{label} count: {len(infos)}")
            if args.verbose:
                for i in infos:
                    out()
                    out(f"Node name: {i.node_name}")
                    out(f"Node namespace: {i.node_namespace}")
                    out(f"Topic type: {i.topic_type}")
                    out(f"Topic type hash: {i.topic_type_hash}")
                    out(f"Endpoint type: {i.endpoint_type.name}")
                    out(f"GID: {'.'.join(f'{b:02x}' for b in i.endpoint_gid)}")
                    out("QoS profile:")
                    for line in qos_lines(i.qos_profile):
                        out(line)
    return EXIT_OK


def _absolute(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def _resolve(node: Any, ex: Any, stop: Any, topic: str, type_name: str | None,
             timeout: float | None, spin_time: float) -> tuple[Any, list[Any]] | None:
    """(message class, publisher QoS offers) of ``topic``; waits for it to appear."""
    from msl_runtime.msgtypes import import_message_type

    found: dict[str, list[str]] = {}

    def appeared() -> bool:
        found.update(dict(node.get_topic_names_and_types()))
        return topic in found and (type_name is not None or bool(found[topic]))

    spin_for(ex, spin_time, stop, appeared)
    if not appeared():
        if type_name is None:
            print(f"{PROG}: waiting for topic '{topic}' to appear...", file=sys.stderr)
        if not spin_for(ex, timeout, stop, appeared) or (type_name is None and not appeared()):
            if not stop.set:
                err(PROG, f"topic '{topic}' did not appear")
            return None
    name = type_name or found[topic][0]
    if type_name is None and len(found[topic]) > 1:
        err(PROG, f"'{topic}' has several types {found[topic]}: give one as TYPE")
        return None
    try:
        return import_message_type(name), [i.qos_profile for i in
                                           node.get_publishers_info_by_topic(topic)]
    except ImportError as exc:
        err(PROG, f"cannot load the message type {name!r}: {exc}")
        return None


def cmd_echo(args: argparse.Namespace) -> int:
    """``msl-topic echo``."""
    from msl_runtime.msgtypes import field_path, message_yaml, to_plain, to_yaml

    topic = _absolute(args.topic)
    limit = 1 if args.once else args.count
    trunc = None if args.full_length else args.truncate_length
    with cli_node("topic", args.use_sim_time) as (node, ex, stop):
        resolved = _resolve(node, ex, stop, topic, args.type, args.timeout, args.spin_time)
        if resolved is None:
            return EXIT_OK if stop.set else EXIT_FAILURE
        msg_type, offers = resolved
        got = [0]
        last = [time.monotonic()]

        def on_msg(msg: Any, info: dict[str, Any]) -> None:
            if limit is not None and got[0] >= limit:
                return
            got[0] += 1
            last[0] = time.monotonic()
            if args.include_message_info:
                out(to_yaml(dict(info)).rstrip() + "\n---")
            if args.raw:
                out(repr(bytes(msg)) + "\n---")
                return
            if args.field:
                try:
                    value = to_plain(field_path(msg, args.field), trunc, args.no_arr,
                                     args.no_str)
                except KeyError as exc:
                    err(PROG, str(exc.args[0]))
                    stop.set = True
                    return
                text = to_yaml(value, args.flow_style)
                text = text[:-4] if text.endswith("\n...\n") else text
            else:
                text = message_yaml(msg, trunc, args.no_arr, args.no_str, args.flow_style)
            out(text.rstrip("\n") + "\n---")

        node.create_subscription(msg_type, topic, on_msg, subscription_qos(args, offers),
                                 raw=args.raw)

        def done() -> bool:
            return (limit is not None and got[0] >= limit) or (
                args.timeout is not None and time.monotonic() - last[0] > args.timeout)

        spin_for(ex, None, stop, done)
    if args.timeout is not None and not got[0] and not stop.set:
        err(PROG, f"no message on '{topic}' within {args.timeout} s")
        return EXIT_FAILURE
    return EXIT_OK


def rate_stats(times_s: list[float]) -> tuple[float, float, float, float] | None:
    """(rate Hz, min, max, std dev of the periods in s) of receive times, or None (< 2)."""
    if len(times_s) < 2:
        return None
    d = [b - a for a, b in itertools.pairwise(times_s)]
    mean = sum(d) / len(d)
    if mean <= 0:
        return None
    std = math.sqrt(sum((x - mean) ** 2 for x in d) / len(d))
    return 1.0 / mean, min(d), max(d), std


def cmd_hz(args: argparse.Namespace) -> int:
    """``msl-topic hz``: one report a second, as ``ros2 topic hz``."""
    topic = _absolute(args.topic)
    with cli_node("topic", args.use_sim_time) as (node, ex, stop):
        resolved = _resolve(node, ex, stop, topic, None, args.duration, args.spin_time)
        if resolved is None:
            return EXIT_OK if stop.set else EXIT_FAILURE
        msg_type, offers = resolved
        times: deque[float] = deque(maxlen=max(2, args.window))
        clock = node.get_clock()
        wall = args.wall_time or not args.use_sim_time

        def on_msg(_data: bytes) -> None:
            times.append(time.monotonic() if wall else clock.now().nanoseconds * 1e-9)

        node.create_subscription(msg_type, topic, on_msg, subscription_qos(args, offers),
                                 raw=True)
        end = None if args.duration is None else time.monotonic() + args.duration
        seen = 0
        while not stop.set and (end is None or time.monotonic() < end):
            spin_for(ex, 1.0 if end is None else min(1.0, max(0.0, end - time.monotonic())),
                     stop)
            stats = rate_stats(list(times))
            if stats is None or len(times) == seen:
                if not stop.set:
                    print("no new messages", file=sys.stderr, flush=True)
                continue
            seen = len(times)
            rate, lo, hi, std = stats
            out(f"average rate: {rate:.3f}\n\tmin: {lo:.3f}s max: {hi:.3f}s std dev: "
                f"{std:.5f}s window: {len(times)}")
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``msl-topic``; returns the exit code."""
    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    verbs = {"list": cmd_list, "info": cmd_info, "echo": cmd_echo, "hz": cmd_hz}
    return verbs[args.verb](args)


if __name__ == "__main__":
    sys.exit(main())
