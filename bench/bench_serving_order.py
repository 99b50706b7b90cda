#!/usr/bin/env python3
"""The MDP agent's serving order, ``fifo`` (§7.2, default) against ``nearest``, on generated worlds.

Whole missions through the headless runner (``msl_agents.benchmark.runner``,
which reproduces the ROS graph: tests/test_benchmark_agreement.py): the same
worlds and seeds, the same search team, only the MDP agent's ``order``
differs. Per order it prints successes (every source confirmed within
max_time, Wilson 95 % interval), the median time to all sources over the
worlds both orders solved (paired), and what became of the targets: sources
confirmed, sources reported but never confirmed at the end ("left"),
reports rejected, targets dropped as unreachable, false confirmations.

    python bench/bench_serving_order.py [--family warehouse] [--seeds 10]
        [--strategy enn] [--localization perfect|pf] [--workers 2] [--out DIR]

Writes ``runs.jsonl`` (one line per mission) into ``--out`` when given.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from msl_agents.benchmark.runner import MissionBatch
from msl_agents.benchmark.stats import proportion_ci
from msl_sim.scenario.generate import generate_scenario

ORDERS = ("fifo", "nearest")


def one(family: str, seed: int, order: str, strategy: str, localization: str) -> dict[str, Any]:
    """One mission on ``family`` world ``seed`` with the MDP agent serving in ``order``."""
    scn = generate_scenario(family, seed)
    t0 = time.process_time()
    rep = MissionBatch(scn, [(strategy, 1, {})], seed, localization, mdp_order=order).run()[0]
    src = rep["sources"]
    confirmed = [s["confirmed_at_s"] for s in src if s["confirmed_at_s"] is not None]
    return {
        "family": family, "seed": seed, "order": order, "strategy": strategy,
        "localization": localization, "success": bool(rep["success"]),
        "termination": rep["termination"], "sim_time_s": rep["sim_time_s"],
        "time_all_sources_s": max(confirmed) if rep["success"] else None,
        "sources_total": len(src), "sources_confirmed": rep["sources_confirmed"],
        "left_reported_unconfirmed": sum(1 for s in src if s["reported_at_s"] is not None
                                         and s["confirmed_at_s"] is None),
        "reports_received": rep["reports_received"], "reports_rejected": rep["reports_rejected"],
        "targets_unreachable": rep["targets_unreachable"],
        "false_confirmations": rep["false_confirmations"],
        "reasons": sorted({e["reason"] for e in rep["rejections"]}),
        "max_waiting": max_waiting(src, rep["sim_time_s"]),
        "cpu_s": round(time.process_time() - t0, 1),
    }


def max_waiting(sources: list[dict[str, Any]], end_s: float) -> int:
    """Most sources reported and not yet confirmed at one time (> 1: the order can matter)."""
    ev = []
    for s in sources:
        if s["reported_at_s"] is not None:
            ev.append((s["reported_at_s"], 1))
            ev.append((s["confirmed_at_s"] if s["confirmed_at_s"] is not None else end_s, -1))
    best = cur = 0
    for _, d in sorted(ev):  # at equal times a confirmation (-1) comes first
        cur += d
        best = max(best, cur)
    return best


def summary(runs: list[dict[str, Any]]) -> str:
    """The comparison table (markdown)."""
    by = {(r["order"], r["seed"]): r for r in runs}
    seeds = sorted({r["seed"] for r in runs})
    both = [s for s in seeds if all(by.get((o, s), {}).get("success") for o in ORDERS)]
    lines = ["| order | success [95 % CI] | median T all, s (worlds both solved: "
             f"{len(both)}) | confirmed / sources | reported, never confirmed | rejected "
             "| unreachable | false confirmations | worlds with > 1 waiting |",
             "|---|---|---|---|---|---|---|---|---|"]
    for o in ORDERS:
        rs = [by[(o, s)] for s in seeds if (o, s) in by]
        k = sum(r["success"] for r in rs)
        lo, hi = proportion_ci(k, len(rs))
        t = [by[(o, s)]["time_all_sources_s"] for s in both]
        med = f"{statistics.median(t):.0f}" if t else "—"
        lines.append(
            f"| {o} | {k}/{len(rs)} [{lo:.2f}, {hi:.2f}] | {med} "
            f"| {sum(r['sources_confirmed'] for r in rs)} / {sum(r['sources_total'] for r in rs)} "
            f"| {sum(r['left_reported_unconfirmed'] for r in rs)} "
            f"| {sum(r['reports_rejected'] for r in rs)} "
            f"| {sum(r['targets_unreachable'] for r in rs)} "
            f"| {sum(r['false_confirmations'] for r in rs)} "
            f"| {sum(r['max_waiting'] > 1 for r in rs)} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", default="warehouse")
    ap.add_argument("--seeds", type=int, default=10, help="generator seeds 0..N-1")
    ap.add_argument("--strategy", default="enn", help="search strategy of the team")
    ap.add_argument("--localization", choices=("perfect", "pf"), default="perfect")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path)
    a = ap.parse_args()
    jobs = [(a.family, s, o, a.strategy, a.localization) for s in range(a.seeds) for o in ORDERS]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=max(1, a.workers)) as ex:
        runs = list(ex.map(one, *zip(*jobs, strict=True)))
    print(f"{a.family} seeds 0-{a.seeds - 1}, strategy {a.strategy}, localization "
          f"{a.localization}: {len(runs)} missions in {time.perf_counter() - t0:.0f} s wall, "
          f"{sum(r['cpu_s'] for r in runs):.0f} CPU s")
    print(summary(runs))
    for r in runs:
        print(f"  seed {r['seed']:2d} {r['order']:8s} success {r['success']!s:5s} "
              f"T {r['time_all_sources_s']}  {r['sources_confirmed']}/{r['sources_total']} "
              f"left {r['left_reported_unconfirmed']} rej {r['reports_rejected']} "
              f"unreach {r['targets_unreachable']} waiting<={r['max_waiting']} {r['reasons']}")
    if a.out:
        a.out.mkdir(parents=True, exist_ok=True)
        (a.out / "runs.jsonl").write_text("".join(json.dumps(r) + "\n" for r in runs))


if __name__ == "__main__":
    main()
