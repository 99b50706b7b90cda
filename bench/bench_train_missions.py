"""Full-mission evaluation of ENN policies against the lawnmower (headless runner).

    python bench/bench_train_missions.py --out DIR [--policy NAME=PATH ...]
        [--scenarios default_mission,...] [--families open,...] [--seeds 10]
        [--family-seeds 3] [--baselines lawnmower]

Every mission runs through ``msl_agents.benchmark`` (search + detector + the
verifying MDP agent that drives to and confirms each report; perfect
localization): each shipped scenario with ``--seeds`` worlds in one batch per
strategy (the same batches ``msl-benchmark --scenarios`` runs), each generated
family at benchmark seeds 0..``--family-seeds``−1 (never used by training,
which draws ``TRAINING_SEEDS``) with every strategy batched on the same world.
``--policy NAME=PATH`` adds an ENN group named NAME driven by that policy file
(``enn`` = the shipped one is always included). Writes ``DIR/reports.jsonl``;
``msl-benchmark --from-reports DIR/reports.jsonl --out DIR/table
--scaling-seeds 0`` builds the tables (Wilson intervals). One process: run
it under ``nice`` on a shared machine.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--policy", action="append", default=[], metavar="NAME=PATH")
    ap.add_argument("--scenarios", default="default_mission,fig515_geodesic,maze_three,"
                    "open_two_gaussian,tide_world,walls_30x20")
    ap.add_argument("--families", default=None,
                    help="generated families (default: all; '' for none)")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--family-seeds", type=int, default=3)
    ap.add_argument("--baselines", default="lawnmower")
    a = ap.parse_args(argv)

    from msl_agents.benchmark.jobs import Job, run_job
    from msl_agents.enn import load_policy
    from msl_agents.search import registry
    from msl_sim.scenario.generate import FAMILIES

    kwargs: dict[str, dict] = {}
    for item in a.policy:
        name, _, path = item.partition("=")
        if not name or not path or name in registry.STRATEGIES:
            print(f"--policy: need NAME=PATH with a new NAME, got {item!r}", file=sys.stderr)
            return 2
        registry.STRATEGIES[name] = registry.STRATEGIES["enn"]
        kwargs[name] = {"policy": load_policy(path)}
    strategies = (*(s for s in a.baselines.split(",") if s), "enn", *kwargs)
    fams = ",".join(FAMILIES) if a.families is None else a.families
    families = [f for f in fams.split(",") if f]
    jobs = [Job((s,), path=p, seed=0, n_worlds=a.seeds, strategy_kwargs=kwargs)
            for p in a.scenarios.split(",") if p for s in strategies]
    jobs += [Job(strategies, family=f, seed=k, strategy_kwargs=kwargs)
             for f in families for k in range(a.family_seeds)]
    a.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with (a.out / "reports.jsonl").open("w") as fh:
        for i, job in enumerate(jobs):
            reps = run_job(job)
            for r in reps:
                fh.write(json.dumps(r, default=str) + "\n")
            fh.flush()
            ok = sum(bool(r["success"]) for r in reps)
            print(f"[{i + 1}/{len(jobs)}] {job.label()} {','.join(job.strategies)}: "
                  f"{ok}/{len(reps)} succeeded, {time.perf_counter() - t0:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
