#!/usr/bin/env python3
"""Re-record the tracked sample bag ``bags/sample/`` (one command; see bags/README.md).

Runs ``msl-mission default_mission --localization pf --max-ticks 300`` (30 s
simulated: search agents, the particle filter with its particle clouds and
``map -> odom`` on /tf, the MDP agent with its plan) with the recorder's
defaults (zstd chunks, one particle cloud in 10), then writes the bag into
``bags/sample/`` as ``sample_0.mcap`` + ``metadata.yaml`` (same records and
timestamps; the file renamed), next to the mission's ``report.json``. The
Foxglove layout ``bags/sample/foxglove_layout.json`` is kept.

Usage: ``python bags/make_sample.py [--ticks 300] [--seed N]``
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

SAMPLE = Path(__file__).resolve().parent / "sample"
KEEP = {"foxglove_layout.json"}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ticks", type=int, default=300)
    ap.add_argument("--seed", type=int, default=None)
    args = ap.parse_args()
    from msl_sim.bag.reader import BagReader
    from msl_sim.bag.writer import BagWriter

    with tempfile.TemporaryDirectory(prefix="msl_sample_") as tmp:
        out = Path(tmp) / "run"
        cmd = ["msl-mission", "default_mission", "--localization", "pf", "--max-ticks",
               str(args.ticks), "-o", str(out)]
        if args.seed is not None:
            cmd += ["--seed", str(args.seed)]
        res = subprocess.run(cmd, text=True, capture_output=True)
        print(res.stdout[-3000:])
        if res.returncode != 0:
            print(res.stderr[-3000:], file=sys.stderr)
            return res.returncode
        for p in SAMPLE.iterdir():
            if p.name not in KEEP:
                p.unlink()
        r = BagReader(out / "bag")
        w = BagWriter(SAMPLE, compression="zstd", overwrite=True)
        ids = {t.name: w.add_topic(t.name, t.type, t.offered_qos_profiles,
                                   definition=r.definitions().get(t.type),
                                   type_hash=t.type_description_hash) for t in r.topics}
        for m in r.messages():
            w.write(ids[m.topic], m.data, m.log_time_ns, m.publish_time_ns, m.sequence)
        meta = w.close()
        shutil.copy(out / "report.json", SAMPLE / "report.json")
    size = sum(p.stat().st_size for p in SAMPLE.glob("*.mcap"))
    print(f"bags/sample: {meta.message_count} messages on {len(meta.topics)} topics, "
          f"{meta.duration_ns / 1e9:.1f} s, {size / 1024:.0f} KiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
