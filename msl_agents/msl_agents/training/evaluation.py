"""One evaluation task: a batch of teams on one world (runs in a worker process).

Everything a task needs travels as plain data (a world seed or a scenario
name, the weights, a few numbers), so it runs the same in a local process
pool and on a Dask worker; the world is rebuilt from its seed there.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from msl_agents.enn.inputs import get_spec
from msl_agents.enn.net import Arch
from msl_agents.enn.policy import Policy
from msl_agents.search.detector import DetectorConfig, PeakFitDetector
from msl_agents.search.enn import EnnStrategy
from msl_agents.training.rollout import run_teams
from msl_agents.training.worlds import GENERATOR, sample_scenario, validation_world
from msl_sim.scenario import find_scenario, load_scenario
from msl_sim.world import World

__all__ = ["TaskSpec", "evaluate_task", "world_for"]


@dataclass(frozen=True)
class TaskSpec:
    """What to evaluate: ``world`` is a generated-world seed (int) or a scenario name/path.

    ``pool`` says where an int seed comes from: ``train`` (the training generator),
    ``validation`` (held-out benchmark-family seeds), ``own`` (this package's sampler,
    e.g. the held-out ``caves`` family).
    """

    world: int | str
    family: str | None
    spec: str  # input spec name
    n_hidden: int
    episode_s: float  # cap on the episode length (s); the scenario's max_time if smaller
    rollout_seed: int
    stop_when_done: bool = False
    n_robots: int = 0  # 0: the scenario's search agents
    pool: str = "train"
    output_mapping: str = "thrust2_fixed"


@lru_cache(maxsize=16)
def world_for(world: int | str, family: str | None, pool: str = "train") -> World:
    """The World of a generated seed (from ``pool``) or a shipped scenario (cached)."""
    if isinstance(world, str):
        return World(load_scenario(find_scenario(world)))
    if pool == "train":
        return World(GENERATOR(int(world), family))
    if pool == "validation":
        return World(validation_world(int(world), family))
    if pool == "own":
        return World(sample_scenario(int(world), family))
    raise ValueError(f"unknown world pool {pool!r}")


def evaluate_task(task: TaskSpec, weights: np.ndarray) -> dict[str, np.ndarray]:
    """Run ``weights`` (B, D) as B teams on the task's world; per-team result arrays.

    Keys: ``homing``, ``exploration``, ``found_fraction``, ``all_found_t`` (s,
    inf: not all), ``reports``, ``true_reports`` (B,), ``episode_s`` (scalar).
    """
    world = world_for(task.world, task.family, task.pool)
    spec = get_spec(task.spec)
    arch = Arch(spec.n_inputs, task.n_hidden)
    w = np.asarray(weights, dtype=float)
    pol = Policy(arch, spec, w[0], output_mapping=task.output_mapping)
    n_robots = task.n_robots or world.scenario.robots.search_agents
    episode = min(task.episode_s, world.scenario.mission.max_time)
    n_ticks = round(episode / world.dt)
    bare = EnnStrategy(pol, weights=w, escape=None, homing=False)  # the networks alone
    res = run_teams(world, bare,
                    PeakFitDetector(DetectorConfig()), w.shape[0], n_robots, n_ticks,
                    np.random.default_rng(task.rollout_seed),
                    stop_when_done=task.stop_when_done)
    return {
        "homing": res.homing,
        "exploration": res.exploration,
        "found_fraction": res.found_fraction,
        "all_found_t": res.all_found_t,
        "reports": res.reports.astype(float),
        "true_reports": res.true_reports.astype(float),
        "episode_s": np.float64(episode),
    }
