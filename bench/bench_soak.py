#!/usr/bin/env python3
"""Soak: a long lockstep mission with the whole team, watched for timeouts, loss and leaks.

``msl-mission`` runs the walls_30x20 world with ``--agents`` search agents (one
scripted-driver process each, or search-agent when installed), the MDP agent, the
localization node (particle filters for every robot) and the recorder, for
``--ticks`` ticks. One source is too weak to be reported, so the mission never
ends early; the strong ones keep the MDP agent busy (with the false reports the
scripted searchers make on the way). While it runs, the resident memory (VmRSS) of
every process is sampled every ``--every`` wall seconds.

Afterwards it prints and writes (``soak.json`` in ``--out``):

* lockstep timeouts (ticks closed without every answer) from report.json;
* recorder loss per topic: messages published (ticks, per robot and tick for
  the simulator's and the localization node's topics, plus the re-sent first
  tick) minus messages in the bag;
* RSS of every process after the warm-up (``--warmup`` of the run) and at the
  end, and the growth in %; CPU ms per tick of every process.

Usage (source ``ros2_ws/env.sh``): ``python bench/bench_soak.py`` (10,000 ticks, 8
agents, tens of minutes on a loaded 2-core machine); ``--ticks 1500 --agents 3``
for a short run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import yaml


def soak_scenario(agents: int, ticks: int, path: Path) -> Path:
    """walls_30x20 with ``agents`` search agents, a weak (never reported) third source and
    time for ``ticks`` ticks."""
    from msl_sim.scenario import find_scenario

    data = yaml.safe_load(find_scenario("walls_30x20").read_text())
    data["name"] = f"soak_{agents}"
    data["robots"]["search_agents"] = agents
    data["sources"][2] = {"x": 14.5, "y": 10.5, "intensity": 0.05, "profile": "geodesic",
                          "spread": 3.0}  # below every detector's threshold: never reported
    dt = float(data["mission"].get("dt", 0.1))
    data["mission"]["max_time"] = float(ticks * dt + 100.0)
    data["mission"]["coverage_goal"] = 1.0
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def cpu_s(pid: int) -> float | None:
    """User + system CPU seconds of a process so far (None if it is gone)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def rss_kib(pid: int) -> int | None:
    """VmRSS of a process in KiB (None if it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


class RssSampler(threading.Thread):
    """Samples the RSS of every process listed in ``processes.json`` every ``every`` s.

    ``samples`` are taken while the mission runs; ``ended`` once the simulator wrote
    ``report.json`` (the mission is over: the simulator then draws mission.png with
    matplotlib, about +20–40 MiB once, and msl-mission stops the recorder, which
    finishes the bag). Growth is judged on ``samples`` only: what a process holds
    while it works, not what one end-of-run step allocates."""

    def __init__(self, out: Path, every: float) -> None:
        super().__init__(daemon=True)
        self.out, self.every = out, every
        self.samples: list[tuple[float, dict[str, int]]] = []
        self.ended: list[tuple[float, dict[str, int]]] = []
        self.cpu: dict[str, float] = {}  # CPU s of each process at its last sample
        self.stop = threading.Event()

    def run(self) -> None:
        t0 = time.monotonic()
        while not self.stop.wait(self.every):
            try:
                procs = json.loads((self.out / "processes.json").read_text())
            except (OSError, ValueError):
                continue
            done = (self.out / "report.json").exists()
            row = {name: rss_kib(p["pid"]) for name, p in procs.items() if p.get("pid")}
            (self.ended if done else self.samples).append(
                (time.monotonic() - t0, {k: v for k, v in row.items() if v}))
            for name, p in procs.items():
                c = cpu_s(p["pid"]) if p.get("pid") else None
                if c is not None:
                    self.cpu[name] = c


def growth(samples: list[tuple[float, dict[str, int]]], warmup: float,
           ended: list[tuple[float, dict[str, int]]] | None = None) -> dict[str, dict]:
    """Per process: RSS (MiB) at the end of the warm-up fraction and at the end of the
    mission, growth %; with ``ended`` also the peak after the mission ended."""
    if not samples:
        return {}
    t_end = samples[-1][0]
    after = [s for t, s in samples if t >= warmup * t_end]
    out = {}
    for name in sorted({n for _, s in samples for n in s}):
        series = [s[name] for s in after if name in s]
        if len(series) < 2:
            continue
        first, last, peak = series[0], series[-1], max(series)
        out[name] = {"rss_after_warmup_mib": round(first / 1024, 1),
                     "rss_end_mib": round(last / 1024, 1), "rss_peak_mib": round(peak / 1024, 1),
                     "growth_pct": round(100.0 * (last - first) / first, 2)}
        after_end = [s[name] for _, s in (ended or []) if name in s]
        if after_end:
            out[name]["rss_peak_after_end_mib"] = round(max(after_end) / 1024, 1)
    return out


def recorder_loss(out: Path, rep: dict) -> dict[str, int]:
    """Messages published minus recorded, per topic of the per-tick streams (>= 0)."""
    meta_path = out / "bag" / "metadata.yaml"
    meta = yaml.safe_load(meta_path.read_text())["rosbag2_bagfile_information"]
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in meta["topics_with_message_count"]}
    ticks = rep["ticks"]
    loss = {}
    topics = ["/clock"] + [f"/{r}/{k}" for r in rep["robots"]
                           for k in ("odom", "beacons", "gradient", "ground_truth", "pose",
                                     "cmd_vel")]
    for topic in topics:
        # every tick publishes one (the first tick may be re-sent: count it at most)
        loss[topic] = max(ticks - counts.get(topic, 0), 0)
    return loss


def run(agents: int, ticks: int, out: Path, every: float, warmup: float,
        localization: str = "pf", extra: list[str] | None = None) -> dict:
    """One soak mission; the result dict (also written to ``out/soak.json``)."""
    out.mkdir(parents=True, exist_ok=True)
    scn = soak_scenario(agents, ticks, out / "soak_scenario.yaml")
    mission = out / "mission"
    (mission / "report.json").unlink(missing_ok=True)  # a previous run's: not ended yet
    sampler = RssSampler(mission, every)
    uptime0 = os.getloadavg()
    t0 = time.monotonic()
    proc = subprocess.Popen(["msl-mission", str(scn), "-o", str(mission), "--overwrite",
                             "--localization", localization, "--max-ticks", str(ticks),
                             "--wall-limit", "36000", *(extra or [])],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    sampler.start()
    text, _ = proc.communicate()
    sampler.stop.set()
    wall = time.monotonic() - t0
    rep = json.loads((mission / "report.json").read_text())
    loss = recorder_loss(mission, rep)
    res = {"agents": agents, "ticks": rep["ticks"], "wall_s": round(wall, 1),
           "ticks_per_s": rep["ticks_per_s"], "lockstep_timeouts": rep["lockstep_timeouts"],
           "late_messages": rep["late_messages"], "lost_robots": rep["lost_robots"],
           "restarts": rep.get("restarts", []), "recorder_loss_total": sum(loss.values()),
           "recorder_loss": {k: v for k, v in loss.items() if v},
           "rss": growth(sampler.samples, warmup, sampler.ended),
           "samples": len(sampler.samples), "samples_after_end": len(sampler.ended),
           "rss_series_mib": [[round(t, 1), {k: round(v / 1024, 1) for k, v in row.items()}]
                              for t, row in sampler.samples + sampler.ended],
           "cpu_ms_per_tick": {k: round(1000.0 * v / max(rep["ticks"], 1), 2)
                               for k, v in sorted(sampler.cpu.items())},
           "loadavg_start": uptime0, "loadavg_end": os.getloadavg(),
           "exit_code": proc.returncode, "sources_confirmed": rep["sources_confirmed"],
           "false_confirmations": rep.get("false_confirmations")}
    (out / "soak.json").write_text(json.dumps(res, indent=2))
    (out / "mission.log").write_text(text)
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--agents", type=int, default=8)
    ap.add_argument("--ticks", type=int, default=10000)
    ap.add_argument("--every", type=float, default=5.0, help="wall s between RSS samples")
    ap.add_argument("--warmup", type=float, default=0.1, help="fraction of the run")
    ap.add_argument("--localization", default="pf", choices=("pf", "perfect"))
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="soak_"))
    res = run(args.agents, args.ticks, out, args.every, args.warmup, args.localization)
    print(f"soak: {res['agents']} search agents + MDP agent + localization ({args.localization})"
          f" + recorder, {res['ticks']} ticks in {res['wall_s']:.0f} s wall "
          f"({res['ticks_per_s']:.1f} ticks/s), load {res['loadavg_start'][0]:.1f} -> "
          f"{res['loadavg_end'][0]:.1f}")
    print(f"  lockstep timeouts {res['lockstep_timeouts']}, late messages "
          f"{res['late_messages']}, lost robots {res['lost_robots']}, restarts "
          f"{len(res['restarts'])}, recorder loss {res['recorder_loss_total']} "
          f"{res['recorder_loss'] or ''}")
    print("  RSS after warm-up -> end of the mission (peak), growth; peak after the end:")
    for name, g in sorted(res["rss"].items()):
        late = g.get("rss_peak_after_end_mib")
        print(f"    {name:16s} {g['rss_after_warmup_mib']:7.1f} -> {g['rss_end_mib']:7.1f} MiB "
              f"(peak {g['rss_peak_mib']:.1f}), {g['growth_pct']:+.1f} %"
              + (f"; after the end {late:.1f}" if late is not None else ""))
    print("  CPU per tick (ms, start-up included): " + ", ".join(
        f"{k} {v:.1f}" for k, v in res["cpu_ms_per_tick"].items()))
    print(f"  {out / 'soak.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
