"""Cost of the headless mission runner, as ratios to the bare simulator in the same run.

    python bench/bench_runner.py [--family rooms] [--seed 1] [--ticks 400] [--repeat 3]

Measures, on one generated world, CPU time per tick (``time.process_time``,
less sensitive to other processes than wall time) of

* ``sim``: the bare ``BatchSim`` (sense_gradient, sense_beacons, step) with W
  worlds (the baseline),
* ``runner/<strategy>``: a MissionBatch with that strategy on one world,
* ``runner/all``: every baseline strategy batched on one world (what the
  benchmark runs per generated world),

and prints each as ms per tick and as a multiple of the baseline, plus the
budget arithmetic of the default ``msl-benchmark`` run (batches × ticks ×
cost / workers). The best of ``--repeat`` runs counts (the machine is shared).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from msl_agents.benchmark.runner import MissionBatch
from msl_agents.search import registry
from msl_sim.batch import BatchSim
from msl_sim.scenario.generate import FAMILIES, generate_scenario
from msl_sim.world import World


def _sim_cost(scn, n_worlds: int, ticks: int) -> float:
    world = World(scn)
    sim = BatchSim(world, n_worlds, scn.robots.count, np.random.default_rng(0))
    cmd = np.zeros((n_worlds, scn.robots.count, 2))
    cmd[..., 0], cmd[..., 1] = 0.5, 0.2
    c = time.process_time()
    for _ in range(ticks):
        sim.sense_gradient()
        sim.sense_beacons()
        sim.step(cmd)
    return (time.process_time() - c) / ticks


def _runner_cost(scn, seed: int, names: list[str], ticks: int) -> float:
    batch = MissionBatch(scn, [(n, 1, {}) for n in names], seed, max_ticks=ticks)
    c = time.process_time()
    batch.run()
    return (time.process_time() - c) / batch.tick


def main() -> None:
    """Print the cost table and the budget arithmetic."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", default="rooms", choices=list(FAMILIES))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--ticks", type=int, default=400)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    scn = generate_scenario(args.family, args.seed)
    names = [n for n in registry.names() if registry.unusable(n) is None]
    print(f"{scn.summary()}; load average {os.getloadavg()[0]:.1f}")
    rows = [("sim (W=1)", lambda: _sim_cost(scn, 1, args.ticks)),
            (f"sim (W={len(names)})", lambda: _sim_cost(scn, len(names), args.ticks))]
    rows += [(f"runner/{n}", lambda n=n: _runner_cost(scn, args.seed, [n], args.ticks))
             for n in names]
    rows.append((f"runner/all ({len(names)})",
                 lambda: _runner_cost(scn, args.seed, names, args.ticks)))
    base = None
    results = {}
    for label, fn in rows:
        best = min(fn() for _ in range(args.repeat))
        base = base or best
        results[label] = best
        print(f"{label:24s} {best * 1e3:7.2f} ms/tick  {best / base:6.2f} x sim(W=1)")
    per_tick = results[f"runner/all ({len(names)})"]
    # budget: 8 families x 10 seeds, one batch each; ticks per batch ~ max_time / dt
    ticks = [generate_scenario(f, s).mission.max_time / generate_scenario(f, s).mission.dt
             for f in FAMILIES for s in range(3)]
    est = len(FAMILIES) * 10 * float(np.mean(ticks)) * per_tick / 2
    print(f"default run (upper bound: every batch to max_time): {len(FAMILIES) * 10} batches x "
          f"{np.mean(ticks):.0f} ticks x {per_tick * 1e3:.1f} ms / 2 workers = {est:.0f} s")


if __name__ == "__main__":
    main()
