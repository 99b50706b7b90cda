"""``msl-bag``: record, play, inspect and recover rosbag2-compatible MCAP bags.

::

    msl-bag record [TOPIC ...] [-a] [-e REGEX] [-x REGEX] [-o DIR] [--use-sim-time]
                   [-d SPLIT_S] [-b SPLIT_BYTES] [--stop-after S] [--resume] ...
    msl-bag play BAG [--rate R] [--loop] [--topics T ...] [-e REGEX] [-x REGEX]
                 [--remap OLD:=NEW ...] [--message-order sent|received]
                 [--start-offset S] [--clock [HZ]] ...
    msl-bag info BAG [--json]
    msl-bag reindex BAG

Exit codes: 0 success, 2 invalid input (bad option, missing or unreadable
bag, output directory not empty), 1 other failures. ``record`` and ``play``
accept ``--ros-args ...`` at the end (passed to rclpy). ``info`` and
``reindex`` do not need a ROS graph.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from msl_sim.bag.errors import BagError
from msl_sim.bag.mcapfile import COMPRESSIONS
from msl_sim.bag.options import MESSAGE_ORDERS, PlayOptions, RecordOptions
from msl_sim.bag.qos_yaml import summarize
from msl_sim.bag.writer import DEFAULT_CHUNK_SIZE, DEFAULT_COMPRESSION, DEFAULT_FLUSH_PERIOD_S
from msl_sim.errors import EXIT_INVALID_INPUT


def split_ros_args(argv: list[str]) -> tuple[list[str], list[str]]:
    """``(own args, ros args)``: everything from ``--ros-args`` on goes to rclpy."""
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        return argv[:i], argv[i:]
    return argv, []


def default_bag_name(now: float | None = None) -> str:
    """rosbag2's default output name, ``rosbag2_YYYY_MM_DD-HH_MM_SS`` (local time)."""
    return time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S", time.localtime(now))


def _fmt_time(ns: int) -> str:
    dt = datetime.fromtimestamp(ns / 1e9, tz=UTC)
    return f"{dt.strftime('%b %d %Y %H:%M:%S.%f')[:-3]} UTC ({ns / 1e9:.9f})"


def _fmt_size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n} B"


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``msl-bag``."""
    p = argparse.ArgumentParser(
        prog="msl-bag",
        description="Record, play, inspect and recover rosbag2-compatible MCAP bags.",
        epilog="Exit codes: 0 success, 2 invalid input, 1 other failures.")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("record", help="record topics to an MCAP bag")
    r.add_argument("topics", nargs="*", help="topics to record (default: all)")
    r.add_argument("-a", "--all", action="store_true", dest="all_topics",
                   help="record all topics (the default when no topic or regex is given)")
    r.add_argument("-e", "--regex", help="record topics whose name contains a match")
    r.add_argument("-x", "--exclude", "--exclude-regex", dest="exclude", metavar="REGEX",
                   help="do not record topics whose name contains a match")
    r.add_argument("--include-hidden-topics", action="store_true", dest="include_hidden",
                   help="also record hidden topics (a name token starting with '_')")
    r.add_argument("-o", "--output", type=Path,
                   help="bag directory (default: ./rosbag2_<date>-<time>)")
    r.add_argument("--use-sim-time", action="store_true",
                   help="log time from /clock (sim time) instead of the system clock")
    r.add_argument("-d", "--max-bag-duration", type=float, default=0.0,
                   dest="max_bag_duration_s", metavar="SECONDS",
                   help="split: start a new file after this many seconds of log time "
                        "(as ros2 bag record -d; default 0 = one file)")
    r.add_argument("-b", "--max-bag-size", type=int, default=0, metavar="BYTES",
                   help="split: start a new file at this size in bytes (default 0 = never)")
    r.add_argument("--stop-after", type=float, dest="stop_after_s", metavar="SECONDS",
                   help="stop recording after this many wall seconds")
    r.add_argument("--resume", action="store_true",
                   help="continue the bag in --output in its next file (a restarted "
                        "recorder): unfinished files are recovered first")
    r.add_argument("--particles-every", type=int, default=10, metavar="N",
                   help="keep one /<robot>/particles message in N (default 10; 1 keeps all, "
                        "0 drops them)")
    r.add_argument("--compression", choices=sorted(COMPRESSIONS), default=DEFAULT_COMPRESSION,
                   help=f"MCAP chunk compression (default: {DEFAULT_COMPRESSION}, like "
                        "rosbag2's zstd_fast preset; none for speed)")
    r.add_argument("--chunk-size", type=int, default=DEFAULT_CHUNK_SIZE,
                   help=f"max chunk size in bytes (default {DEFAULT_CHUNK_SIZE})")
    r.add_argument("--flush-period", type=float, default=DEFAULT_FLUSH_PERIOD_S,
                   dest="flush_period_s",
                   help="write the current chunk out at least this often, seconds "
                        f"(default {DEFAULT_FLUSH_PERIOD_S}; bounds the loss on SIGKILL)")
    r.add_argument("--discovery-period", type=float, default=0.1, dest="discovery_period_s",
                   help="seconds between topic discovery passes (default 0.1)")
    r.add_argument("--qos-depth", type=int, default=1000,
                   help="queue depth of each subscription (default 1000)")
    r.add_argument("--overwrite", action="store_true", help="replace an existing bag")

    pl = sub.add_parser("play", help="replay a bag")
    pl.add_argument("bag", type=Path, help="bag directory or .mcap file")
    pl.add_argument("-r", "--rate", type=float, default=1.0, help="playback speed factor")
    pl.add_argument("-l", "--loop", action="store_true", help="replay forever")
    pl.add_argument("--topics", nargs="+", help="replay only these topics")
    pl.add_argument("-e", "--regex", help="replay the topics whose name contains a match "
                                          "(with --topics: those too)")
    pl.add_argument("-x", "--exclude-regex", "--exclude", dest="exclude_regex",
                    metavar="REGEX", help="do not replay topics whose name contains a match")
    pl.add_argument("--exclude-topics", nargs="+", default=[], metavar="TOPIC",
                    help="do not replay these topics")
    pl.add_argument("-m", "--remap", nargs="+", default=[], metavar="OLD:=NEW",
                    help="publish topic OLD as NEW")
    pl.add_argument("--message-order", choices=MESSAGE_ORDERS, default="sent",
                    help="order and pace messages by publish time (sent, default: the "
                         "publishers' timing, even if the recorder lagged) or log time "
                         "(received)")
    pl.add_argument("--reorder-window", type=float, default=10.0, dest="reorder_window_s",
                    metavar="SECONDS",
                    help="with --message-order sent: how far (publish-time seconds) a "
                         "message may be displaced in the log-time order and still go out "
                         "in order (default 10)")
    pl.add_argument("--start-offset", type=float, default=0.0, dest="start_offset_s",
                    help="skip the first seconds of the bag")
    pl.add_argument("--clock", type=float, nargs="?", const=100.0, default=None,
                    dest="clock_hz", metavar="HZ",
                    help="publish /clock from the playback time base (publish or log time, "
                         "see --message-order) at HZ (default 100) and with messages; never "
                         "back in time")
    pl.add_argument("--delay", type=float, default=0.0, dest="delay_s",
                    help="wait this many seconds before playing")
    pl.add_argument("--wait-for-subscribers", type=float, nargs="?", const=10.0, default=0.0,
                    dest="wait_for_subscribers_s", metavar="TIMEOUT",
                    help="before playing, wait (up to TIMEOUT s, default 10) until every "
                         "replayed topic has a subscriber")
    pl.add_argument("-k", "--keep-alive", action="store_true",
                    help="stay up after the end (latched topics remain available)")

    i = sub.add_parser("info", help="print a bag's summary")
    i.add_argument("bag", type=Path, help="bag directory or .mcap file")
    i.add_argument("--json", action="store_true", help="machine-readable output")

    x = sub.add_parser("reindex", help="recover a truncated bag: rebuild index, summary "
                                       "and metadata.yaml")
    x.add_argument("bag", type=Path, help="bag directory or .mcap file")
    x.add_argument("--keep-original", action="store_true",
                   help="keep the old file as <file>.orig")
    return p


def info_text(bag: Path) -> str:
    """The text ``msl-bag info`` prints (like ``ros2 bag info``)."""
    from msl_sim.bag.reader import BagReader

    s = BagReader(bag).summary()
    lines = [
        f"Files:             {', '.join(str(f.name) for f in s.files)}",
        f"Bag size:          {_fmt_size(s.size_bytes)}",
        "Storage id:        mcap",
        f"Duration:          {s.duration_ns / 1e9:.9f}s",
        f"Start:             {_fmt_time(s.start_ns)}",
        f"End:               {_fmt_time(s.end_ns)}",
        f"Messages:          {s.message_count}",
    ]
    if s.note:
        lines.append(f"Warning:           {s.note}")
    width = max((len(t.name) for t in s.topics), default=0)
    twidth = max((len(t.type) for t in s.topics), default=0)
    for k, t in enumerate(s.topics):
        head = "Topic information: " if k == 0 else " " * 19
        lines.append(
            f"{head}Topic: {t.name:<{width}} | Type: {t.type:<{twidth}} | "
            f"Count: {t.message_count:>7} | Serialization Format: {t.serialization_format} | "
            f"QoS: {summarize(t.offered_qos_profiles)}"
        )
    if not s.topics:
        lines.append("Topic information:")
    return "\n".join(lines)


def info_json(bag: Path) -> str:
    """``msl-bag info --json``."""
    from msl_sim.bag.reader import BagReader

    s = BagReader(bag).summary()
    return json.dumps(
        {
            "bag": str(s.bag_dir),
            "files": [str(f) for f in s.files],
            "size_bytes": s.size_bytes,
            "start_ns": s.start_ns,
            "end_ns": s.end_ns,
            "duration_s": s.duration_ns / 1e9,
            "message_count": s.message_count,
            "indexed": s.indexed,
            "note": s.note,
            "topics": [
                {
                    "name": t.name,
                    "type": t.type,
                    "count": t.message_count,
                    "qos": [p.to_dict() for p in t.offered_qos_profiles],
                }
                for t in s.topics
            ],
        },
        indent=2,
    )


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``msl-bag``; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    own, ros = split_ros_args(argv)
    args = parser().parse_args(own)
    try:
        if args.command == "info":
            print(info_json(args.bag) if args.json else info_text(args.bag))
            return 0
        if args.command == "reindex":
            from msl_sim.bag.reader import reindex

            res = reindex(args.bag, keep_original=args.keep_original)
            m = res.metadata
            state = "was complete" if res.was_complete else f"was unfinished ({res.reason})"
            print(f"reindexed {args.bag}: {state}; {res.recovered_messages} messages on "
                  f"{len(m.topics)} topics, {m.duration_ns / 1e9:.3f} s"
                  + (f", {res.dropped_bytes} trailing bytes dropped" if res.dropped_bytes else ""))
            return 0
        ros_args = ["msl-bag", *ros]
        if args.command == "record":
            from msl_sim.bag.recorder_node import run

            opts = RecordOptions(
                output=args.output or Path(default_bag_name()),
                topics=list(args.topics),
                regex=args.regex,
                exclude=args.exclude,
                all_topics=args.all_topics,
                include_hidden=args.include_hidden,
                use_sim_time=args.use_sim_time,
                stop_after_s=args.stop_after_s,
                max_bag_duration_s=args.max_bag_duration_s,
                max_bag_size=args.max_bag_size,
                resume=args.resume,
                particles_every=args.particles_every,
                compression=args.compression,
                chunk_size=args.chunk_size,
                flush_period_s=args.flush_period_s,
                discovery_period_s=args.discovery_period_s,
                qos_depth=args.qos_depth,
                overwrite=args.overwrite,
            )
            opts.validate()
            return run(opts, ros_args)
        if args.command == "play":
            from msl_sim.bag.player_node import run

            popts = PlayOptions(
                bag=args.bag,
                rate=args.rate,
                loop=args.loop,
                topics=args.topics,
                regex=args.regex,
                exclude_regex=args.exclude_regex,
                exclude_topics=args.exclude_topics,
                remap=args.remap,
                message_order=args.message_order,
                reorder_window_s=args.reorder_window_s,
                start_offset_s=args.start_offset_s,
                clock_hz=args.clock_hz,
                delay_s=args.delay_s,
                wait_for_subscribers_s=args.wait_for_subscribers_s,
                keep_alive=args.keep_alive,
            )
            popts.validate()
            return run(popts, ros_args)
    except BagError as exc:
        print(f"msl-bag {args.command}: {exc}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return 0
    return 1


if __name__ == "__main__":
    sys.exit(main())
