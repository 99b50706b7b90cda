"""Training throughput: team evaluations per second with 1 and 2 local workers.

    python bench/bench_train_speed.py [--teams 64] [--worlds 4] [--episode 30] [--inputs frontier]

Runs the same generation workload (``--worlds`` generated worlds, ``--teams``
teams each, the msl-train evaluation task) through a process pool of 1 and of
2 workers, and prints team-episodes per second, simulated robot-seconds per
wall second, and the 2-worker/1-worker ratio measured in the same run, with
the machine's load average (the machine is shared: compare ratios, not
absolute numbers). Also times one batch of W = 1 against W = teams, the
batching gain.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from msl_agents.enn.inputs import get_spec
from msl_agents.enn.net import Arch
from msl_agents.training.evaluation import TaskSpec, evaluate_task
from msl_agents.training.worlds import world_seed


def _workload(a: argparse.Namespace) -> tuple[list[TaskSpec], np.ndarray]:
    spec = get_spec(a.inputs)
    arch = Arch(spec.n_inputs)
    w = np.random.default_rng(0).uniform(-1, 1, (a.teams, arch.n_params))
    tasks = [TaskSpec(world_seed(5, 1, k), None, a.inputs, 20, a.episode, k)
             for k in range(a.worlds)]
    return tasks, w


def _run(tasks: list[TaskSpec], w: np.ndarray, workers: int) -> float:
    with ProcessPoolExecutor(max_workers=workers) as ex:
        list(ex.map(evaluate_task, tasks[:workers], [w[:2]] * workers))  # warm up imports
        t0 = time.perf_counter()
        futs = [ex.submit(evaluate_task, t, w) for t in tasks]
        for f in futs:
            f.result()
        return time.perf_counter() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--teams", type=int, default=64)
    p.add_argument("--worlds", type=int, default=4)
    p.add_argument("--episode", type=float, default=30.0, help="s simulated per episode")
    p.add_argument("--inputs", default="frontier")
    a = p.parse_args()
    tasks, w = _workload(a)
    load0 = os.getloadavg()[0]
    evals = a.teams * a.worlds
    t1 = _run(tasks, w, 1)
    t2 = _run(tasks, w, 2)
    load1 = os.getloadavg()[0]
    print(f"workload: {a.worlds} worlds x {a.teams} teams x {a.episode:g} s ({a.inputs}); "
          f"load average {load0:.1f} -> {load1:.1f} on {os.cpu_count()} cores")
    for n, t in ((1, t1), (2, t2)):
        print(f"{n} worker(s): {t:6.1f} s wall, {evals / t:6.2f} team-episodes/s, "
              f"{evals * a.episode / t:7.0f} team-seconds simulated per wall second")
    print(f"ratio 2 workers / 1 worker: {t1 / t2:.2f}x")
    # batching gain: one world, W = 1 team per batch vs all teams in one batch
    one = tasks[0]
    t0 = time.perf_counter()
    for k in range(4):
        evaluate_task(one, w[k : k + 1])
    t_single = (time.perf_counter() - t0) / 4
    t0 = time.perf_counter()
    evaluate_task(one, w)
    t_batch = time.perf_counter() - t0
    print(f"batching: 1 team per batch {t_single:.2f} s/team, {a.teams} teams per batch "
          f"{t_batch / a.teams:.3f} s/team -> {t_single * a.teams / t_batch:.1f}x")


if __name__ == "__main__":
    main()
