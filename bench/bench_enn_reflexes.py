"""The evolved team's reflexes, A/B on generated worlds: bare networks vs the reflexes.

    python bench/bench_enn_reflexes.py [--seeds 300:310] [--families F,...] [--frontier]

Runs, in one multi-map batch per family and team size (``msl-benchmark``'s
layout), the evolved team in four variants on the same worlds: the bare
networks (``escape=None, homing=False``, the baseline), the stall reflex
only, the homing reflex only and both (the default), optionally the frontier
explorer for reference. Prints, per family and pooled, the missions with
every source confirmed and the sources confirmed, with each variant's ratio
to the baseline measured in the same run. Use seeds the benchmark (0–9) and
earlier A/Bs did not use, so the comparison is on worlds nobody tuned for.
"""

from __future__ import annotations

import argparse
import collections
import time

from msl_agents.benchmark.cli import team_groups
from msl_agents.benchmark.jobs import Job, load
from msl_agents.benchmark.runner import MissionBatch
from msl_sim.scenario.generate import FAMILIES

VARIANTS = {
    "bare": ("enn", {"escape": None, "homing": False}),
    "stall": ("enn", {"homing": False}),
    "homing": ("enn", {"escape": None}),
    "both (default)": ("enn", {}),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="300:310", help="first:last+1 generator seeds")
    ap.add_argument("--families", default=",".join(FAMILIES))
    ap.add_argument("--frontier", action="store_true", help="add the frontier explorer")
    args = ap.parse_args()
    lo, hi = (int(v) for v in args.seeds.split(":"))
    seeds = list(range(lo, hi))
    variants = dict(VARIANTS)
    if args.frontier:
        variants["frontier"] = ("frontier", {})
    names = list(variants)
    done: collections.Counter[tuple[str, str]] = collections.Counter()
    found: collections.Counter[tuple[str, str]] = collections.Counter()
    worlds: collections.Counter[str] = collections.Counter()
    t0 = time.process_time()
    fams = [f for f in args.families.split(",") if f]
    for fam in fams:
        for g in team_groups(fam, seeds):
            scns = load(Job(("enn",), family=fam, seed=g[0], seeds=g))
            groups = [(variants[n][0], len(g), variants[n][1]) for n in names]
            reps = MissionBatch(scns, groups, g[0]).run()
            for v, n in enumerate(names):
                for r in reps[v * len(g):(v + 1) * len(g)]:
                    done[n, fam] += r["termination"] == "all_sources"
                    found[n, fam] += r["sources_confirmed"]
            worlds[fam] += len(g)
    cpu = time.process_time() - t0
    print(f"seeds {lo}-{hi - 1}, {sum(worlds.values())} worlds, {cpu:.0f} CPU s")
    print("| variant | " + " | ".join(fams) + " | complete | ratio | sources | ratio |")
    print("|---|" + "---:|" * (len(fams) + 4))
    base_c = sum(done["bare", f] for f in fams)
    base_s = sum(found["bare", f] for f in fams)
    for n in names:
        c, s = sum(done[n, f] for f in fams), sum(found[n, f] for f in fams)
        cells = " | ".join(f"{done[n, f]}/{worlds[f]}" for f in fams)
        print(f"| {n} | {cells} | {c} | {c / max(base_c, 1):.2f} | {s} | "
              f"{s / max(base_s, 1):.2f} |")


if __name__ == "__main__":
    main()
