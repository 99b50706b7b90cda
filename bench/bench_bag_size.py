#!/usr/bin/env python3
"""Bag size per simulated minute: the recorder's old defaults against its new ones.

Runs ``msl-mission`` twice on the same scenario and seed (``--localization pf``,
so the localization node publishes its particle clouds, the largest stream):

* **before**: ``--record-args "--compression none --particles-every 1"`` -- the
  recorder's defaults before issue 10.7 (uncompressed, every particle cloud);
* **after**: the recorder's defaults (zstd chunk compression, one particle
  cloud in 10).

and, to show what each change contributes, rewrites the *before* bag with the
recorder's writer as (zstd, every cloud) and (none, 1 in 10). Prints MB per
simulated minute (MB = 10^6 bytes; simulated time from the report) and the
ratio of each to *before*, measured in the same run.

Usage: ``python bench/bench_bag_size.py [--scenario default_mission] [--ticks 1200]``
(source ``ros2_ws/env.sh`` first; each mission takes about a minute on this machine).
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

PARTICLES = re.compile(r"/particles$")


def mission(scenario: str, ticks: int, out: Path, record_args: str) -> tuple[Path, float]:
    """Run one recorded mission; returns (bag dir, simulated seconds)."""
    cmd = ["msl-mission", scenario, "--localization", "pf", "--max-ticks", str(ticks),
           "-o", str(out)]
    if record_args:
        cmd += ["--record-args", record_args]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
    if res.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{res.stdout[-2000:]}\n{res.stderr[-2000:]}")
    report = json.loads((out / "report.json").read_text())
    return out / "bag", float(report["sim_time_s"])


def size_bytes(bag: Path) -> int:
    """Bytes of the bag's MCAP files."""
    return sum(p.stat().st_size for p in bag.glob("*.mcap"))


def rewrite(src: Path, dst: Path, compression: str, particles_every: int) -> Path:
    """``src`` written again by the recorder's writer with these two settings."""
    from msl_sim.bag.reader import BagReader
    from msl_sim.bag.writer import BagWriter

    r = BagReader(src)
    w = BagWriter(dst, compression=compression)
    ids = {t.name: w.add_topic(t.name, t.type, t.offered_qos_profiles,
                               type_hash=t.type_description_hash) for t in r.topics}
    seen: dict[str, int] = {}
    for m in r.messages():
        k = seen.get(m.topic, 0)
        seen[m.topic] = k + 1
        if PARTICLES.search(m.topic) and k % particles_every:
            continue
        w.write(ids[m.topic], m.data, m.log_time_ns, m.publish_time_ns, m.sequence)
    w.close()
    return dst


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="default_mission")
    ap.add_argument("--ticks", type=int, default=1200, help="mission length in ticks")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_bag_size_") as tmp:
        work = Path(tmp)
        before, sim_s = mission(args.scenario, args.ticks, work / "before",
                                "--compression none --particles-every 1")
        after, sim_after = mission(args.scenario, args.ticks, work / "after", "")
        rows = [
            ("before: none, every particle cloud (old defaults)", size_bytes(before), sim_s),
            ("zstd, every particle cloud (rewritten)",
             size_bytes(rewrite(before, work / "z_all", "zstd", 1)), sim_s),
            ("none, 1 particle cloud in 10 (rewritten)",
             size_bytes(rewrite(before, work / "n_10", "none", 10)), sim_s),
            ("after: zstd, 1 particle cloud in 10 (new defaults)", size_bytes(after), sim_after),
        ]
        from msl_sim.bag.reader import BagReader

        share = {t.name: t for t in BagReader(before).topics}
        n_part = sum(t.message_count for n, t in share.items() if PARTICLES.search(n))
    print(f"scenario {args.scenario}, {args.ticks} ticks ({sim_s:.0f} s simulated), "
          f"--localization pf; {n_part} particle clouds in the 'before' bag")
    print(f"{'recording':54s} {'MB':>8s} {'MB/sim min':>11s} {'x before':>9s}")
    base = rows[0][1] / rows[0][2]
    for name, size, secs in rows:
        per_min = size / 1e6 / (secs / 60)
        print(f"{name:54s} {size / 1e6:8.2f} {per_min:11.2f} {size / secs / base:9.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
