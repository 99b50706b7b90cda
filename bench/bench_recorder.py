#!/usr/bin/env python3
"""Recorder throughput: sustained messages per second that ``msl-bag record`` takes with zero loss.

Measures, in one run on this machine (timings drift on the shared machine,
so the result is printed as a ratio to a baseline of the same run):

1. baseline: the raw publish rate of the publisher process alone (no
   subscriber), ``--topics`` topics of ``nav_msgs/Odometry`` (pre-serialized,
   published as bytes so the generator itself is cheap), free running;
2. ramp: ``msl-bag record`` records the publisher at a fixed total rate for
   ``--seconds`` seconds (the publisher waits until the recorder subscribed,
   publishes reliable KEEP_LAST depth ``--pub-depth`` -- the contract's sensor
   QoS -- and waits for all acknowledgements); the rate doubles while every
   published message is in the bag, then bisects between the last lossless
   and the first lossy rate (``--bisect`` steps).

   The ramp runs once per ``--compression`` (default: ``zstd`` -- the
   recorder's default -- and ``none``), so the cost of chunk compression is
   a ratio measured in the same run.
3. reference: the same ramp into a bare rclpy process whose raw
   subscriptions (same QoS) only count -- the ceiling of any Python recorder.

The messages are 256 different Odometry messages (random poses and
covariances), so zstd sees realistic, not all-zero, data.

Prints each step, then the highest lossless rate per compression, the
baseline and their ratio (and the ratio to the counting subscriber), and the
headroom over a 3-robot mission at 200 ticks/s (18 per-robot topics + /clock
= 3800 msgs/s).

Usage: ``python bench/bench_recorder.py [--seconds 5] [--topics 4] [--start 2000]
[--compression zstd none]`` (source ``ros2_ws/env.sh`` first). ``--publisher``
is the internal publisher mode.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

MISSION_RATE = 3 * 6 * 200 + 200  # 3 robots x 6 topics x 200 ticks/s + /clock


# ----------------------------------------------------------------- publisher mode
def run_publisher(args: argparse.Namespace) -> int:
    """Publish ``rate`` msgs/s in total (0: as fast as possible) for ``seconds``; print JSON."""
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile
    from rclpy.serialization import serialize_message

    rclpy.init()
    node = rclpy.create_node("bench_publisher")
    pubs = [node.create_publisher(Odometry, f"/bench/t{k}", QoSProfile(depth=args.pub_depth))
            for k in range(args.topics)]
    import numpy as np

    rng = np.random.default_rng(0)
    pool = []
    for _ in range(256):  # varied content: compression sees realistic data
        msg = Odometry()
        msg.header.frame_id = "agent_0/odom"
        msg.child_frame_id = "agent_0/base_link"
        msg.pose.pose.position.x, msg.pose.pose.position.y = rng.uniform(0, 30, 2).tolist()
        msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = rng.uniform(-1, 1, 2).tolist()
        msg.pose.covariance = rng.normal(0, 0.1, 36).tolist()
        msg.twist.twist.linear.x = float(rng.uniform(0, 1.5))
        pool.append(serialize_message(msg))  # published raw: the generator stays cheap
    if args.wait:
        deadline = time.monotonic() + 30
        while any(p.get_subscription_count() == 0 for p in pubs):
            if time.monotonic() > deadline:
                print(json.dumps({"error": "no subscriber"}), flush=True)
                return 1
            rclpy.spin_once(node, timeout_sec=0.01)
        time.sleep(0.2)
    n = 0
    t0 = time.monotonic()
    end = t0 + args.seconds
    while True:
        now = time.monotonic()
        if now >= end:
            break
        due = args.topics * 64 if args.rate <= 0 else int((now - t0) * args.rate) - n
        if due <= 0:
            time.sleep(0.0005)
            continue
        for _ in range(due):
            pubs[n % args.topics].publish(pool[n % len(pool)])
            n += 1
    elapsed = time.monotonic() - t0
    acked = all(p.wait_for_all_acked(Duration(seconds=10)) for p in pubs) if args.wait else True
    print(json.dumps({"published": n, "elapsed": elapsed, "rate": n / elapsed, "acked": acked}),
          flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


# ------------------------------------------------------------------ counter mode
def run_counter(args: argparse.Namespace) -> int:
    """A bare rclpy consumer: raw subscriptions (same QoS as the recorder) that only count.

    Prints ``{"received": n}`` when stopped with SIGINT.
    """
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.qos import QoSProfile
    from rclpy.signals import SignalHandlerOptions

    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("bench_counter")
    count = [0]

    def cb(_data: bytes) -> None:
        count[0] += 1

    for k in range(args.topics):
        node.create_subscription(Odometry, f"/bench/t{k}", cb, QoSProfile(depth=args.qos_depth),
                                 raw=True)
    while not stop:
        rclpy.spin_once(node, timeout_sec=0.1)
    print(json.dumps({"received": count[0]}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


# ---------------------------------------------------------------------- driver
def _env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env


def publisher_cmd(args: argparse.Namespace, rate: float, wait: bool) -> list[str]:
    cmd = [sys.executable, __file__, "--publisher", "--rate", str(rate), "--seconds",
           str(args.seconds), "--topics", str(args.topics), "--pub-depth", str(args.pub_depth)]
    return cmd + (["--wait"] if wait else [])


def baseline(args: argparse.Namespace, domain: int) -> float:
    out = subprocess.run(publisher_cmd(args, 0, wait=False), env=_env(domain),
                         capture_output=True, text=True, timeout=120)
    return float(json.loads(out.stdout.strip().splitlines()[-1])["rate"])


def step(args: argparse.Namespace, rate: float, domain: int, work: Path,
         consumer: str = "recorder", compression: str = "zstd") -> dict:
    """Run the publisher at ``rate`` msgs/s into the consumer; returns published, received."""
    from msl_sim.bag.reader import BagReader

    bag = work / f"bag_{consumer}_{compression}_{int(rate)}"
    env = _env(domain)
    if consumer == "recorder":
        cmd = ["msl-bag", "record", "-o", str(bag), "-e", "^/bench/",
               "--qos-depth", str(args.qos_depth), "--compression", compression]
    else:
        cmd = [sys.executable, __file__, "--counter", "--topics", str(args.topics),
               "--qos-depth", str(args.qos_depth)]
    rec = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True)
    try:
        out = subprocess.run(publisher_cmd(args, rate, wait=True), env=env,
                             capture_output=True, text=True, timeout=args.seconds + 90)
        res = json.loads(out.stdout.strip().splitlines()[-1])
        time.sleep(0.3)
    finally:
        rec.send_signal(signal.SIGINT)
        try:
            rec.wait(timeout=60)
        except subprocess.TimeoutExpired:
            rec.kill()
            rec.wait()
    if "error" in res:
        raise RuntimeError(f"publisher: {res['error']}; consumer: {rec.stderr.read()[-500:]}")
    if consumer == "recorder":
        recorded = BagReader(bag).message_count
    else:
        recorded = int(json.loads(rec.stdout.read().strip().splitlines()[-1])["received"])
    return {"target": rate, "published": res["published"], "recorded": recorded,
            "achieved": res["rate"], "lossless": recorded == res["published"]}


def ramp(args: argparse.Namespace, domain: int, work: Path, consumer: str,
         compression: str = "zstd") -> float:
    """Highest lossless rate (msgs/s actually published) for ``consumer``."""
    good, bad = 0.0, None
    label = consumer if consumer != "recorder" else f"rec/{compression}"

    def show(r: dict) -> None:
        print(f"  {label:9s} target {r['target']:8,.0f}/s  achieved {r['achieved']:8,.0f}/s  "
              f"published {r['published']:7d}  received {r['recorded']:7d}  "
              f"{'lossless' if r['lossless'] else 'LOSS'}", flush=True)

    rate = args.start
    while True:
        r = step(args, rate, domain, work, consumer, compression)
        show(r)
        if not r["lossless"]:
            bad = rate
            break
        good = max(good, r["achieved"])
        if r["achieved"] < 0.9 * rate:  # the publisher cannot go faster
            print("  publisher saturated before any loss", flush=True)
            break
        rate *= 2
    if bad is not None:
        lo, hi = good or args.start / 2, bad
        for _ in range(args.bisect):
            mid = (lo + hi) / 2
            r = step(args, mid, domain, work, consumer, compression)
            show(r)
            if r["lossless"]:
                lo, good = mid, max(good, r["achieved"])
            else:
                hi = mid
    return good


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--publisher", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--counter", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--wait", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--rate", type=float, default=0.0, help=argparse.SUPPRESS)
    ap.add_argument("--seconds", type=float, default=5.0, help="seconds per step")
    ap.add_argument("--topics", type=int, default=4, help="topics the load is spread over")
    ap.add_argument("--pub-depth", type=int, default=10, help="publisher KEEP_LAST depth")
    ap.add_argument("--qos-depth", type=int, default=1000, help="recorder queue depth")
    ap.add_argument("--start", type=float, default=2000.0, help="first rate, msgs/s")
    ap.add_argument("--bisect", type=int, default=3, help="bisection steps after the ramp")
    ap.add_argument("--compression", nargs="+", default=["zstd", "none"],
                    choices=["zstd", "lz4", "none"],
                    help="recorder chunk compressions to ramp (default: zstd none)")
    ap.add_argument("--no-counter", action="store_true",
                    help="skip the bare counting-subscriber reference ramp")
    args = ap.parse_args()
    if args.publisher:
        return run_publisher(args)
    if args.counter:
        return run_counter(args)

    from msl_sim.domains import claim_domain

    with claim_domain() as claim, tempfile.TemporaryDirectory(prefix="bench_recorder_") as tmp:
        domain = claim.domain_id
        base = baseline(args, domain)
        print(f"baseline: publisher alone (no subscriber): {base:,.0f} msgs/s "
              f"({args.topics} topics, nav_msgs/Odometry)", flush=True)
        work = Path(tmp)
        counter = ramp(args, domain, work, "counter") if not args.no_counter else float("nan")
        good = {c: ramp(args, domain, work, "recorder", c) for c in args.compression}
    print()
    print(f"publisher alone (same run):    {base:,.0f} msgs/s")
    if not args.no_counter:
        print(f"bare rclpy counting subscriber, zero loss (same run): {counter:,.0f} msgs/s")
    for c, g in good.items():
        print(f"recorder --compression {c:5s} sustained, zero loss: {g:,.0f} msgs/s; "
              f"/ publisher {g / base:.2f}"
              + (f", / counter {g / counter:.2f}" if not args.no_counter else "")
              + f"; headroom over the 3-robot mission ({MISSION_RATE} msgs/s) "
              f"x{g / MISSION_RATE:.1f}")
    if "zstd" in good and "none" in good:
        print(f"ratio zstd / none: {good['zstd'] / good['none']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
