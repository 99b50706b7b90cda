"""The benchmark's work list: which batches run, and running one (in a worker process).

A :class:`Job` is one :class:`~msl_agents.benchmark.runner.MissionBatch`:

* a generated world (``family``, ``seed``): every strategy drives one world of
  the batch (the world differs per seed, so strategies share the batch);
* several generated worlds (``family``, ``seeds``; a multi-map batch): every
  strategy drives one world per seed, all in one batch (the seeds must have
  the same team size); the simulator Generator is ``default_rng(seeds[0])``;
* a scenario file (``path``): one strategy drives ``n_worlds`` worlds (seeds
  ``0 .. n_worlds − 1`` are the worlds of one batch on the same world);
* the scaling study (``n_search`` set): the same world with another team size and,
  for every size, the mission length the generator gives a single agent.

:func:`run_job` is a top-level function so a process pool can run it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from msl_agents.benchmark.runner import MissionBatch, with_team
from msl_agents.search.detectors import DEFAULT as DEFAULT_DETECTOR


@dataclass(frozen=True)
class Job:
    """One batch of missions (see the module docstring)."""

    strategies: tuple[str, ...]
    family: str = ""  # generated world: its family and generator seed
    seed: int = 0
    seeds: tuple[int, ...] = ()  # multi-map batch: the family's seeds (seed = seeds[0])
    path: str = ""  # scenario file (then ``seed`` is the batch seed)
    n_worlds: int = 1  # worlds per strategy
    n_search: int | None = None  # override the team size (scaling study)
    localization: str = "perfect"
    detector: str = DEFAULT_DETECTOR
    max_ticks: int = 0
    study: str = "main"
    strategy_kwargs: dict[str, dict] = field(default_factory=dict)

    def label(self) -> str:
        """Short human-readable name (progress bar, errors)."""
        if self.family:
            what = f"{self.family}:{','.join(map(str, self.seeds))}" if self.seeds \
                else f"{self.family}:{self.seed}"
        else:
            what = self.path
        team = f" n={self.n_search}" if self.n_search else ""
        return f"{self.study} {what}{team}"


def load(job: Job) -> Any:
    """The job's :class:`msl_sim.scenario.Scenario` (generated or read, team size applied),
    or the list of them of a multi-map job."""
    if job.seeds:
        from dataclasses import replace as _replace

        return [load(_replace(job, seeds=(), seed=s)) for s in job.seeds]
    if job.family:
        from msl_sim.scenario.generate import generate_scenario

        scn = generate_scenario(job.family, job.seed)
    else:
        from msl_sim.scenario import find_scenario, load_scenario

        scn = load_scenario(find_scenario(job.path))
    if job.n_search is not None:
        from dataclasses import replace

        from msl_sim.scenario.generate import max_time_for

        # the same world and mission length for every team size: long enough for one agent
        mission = replace(scn.mission, max_time=max(scn.mission.max_time, max_time_for(scn, 1)))
        scn = replace(with_team(scn, job.n_search), mission=mission,
                      name=f"{scn.name}_n{job.n_search}")
    return scn


def run_job(job: Job) -> list[dict[str, Any]]:
    """Run one batch; returns one report dict per mission with the job's labels added."""
    t0, c0 = time.perf_counter(), time.process_time()
    scn = load(job)
    n = len(job.seeds) if job.seeds else job.n_worlds
    groups = [(s, n, job.strategy_kwargs.get(s, {})) for s in job.strategies]
    seed = job.seeds[0] if job.seeds else job.seed
    batch = MissionBatch(scn, groups, seed, job.localization, job.detector, job.max_ticks)
    reports = batch.run()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    out = []
    for rep in reports:
        w = rep["world_index"] - next(int(g.worlds[0]) for g in batch.groups
                                      if g.name == rep["strategy"])
        if job.seeds:
            mission_seed = job.seeds[w]
        else:
            mission_seed = int(w) if job.n_worlds > 1 else job.seed
        rep.update({
            "family": job.family or scn.name, "study": job.study,
            "mission_seed": mission_seed, "batch_seed": seed,
            "batch_seeds": list(job.seeds) or [seed], "localization": job.localization,
            "detector": job.detector, "batch_wall_s": wall, "batch_cpu_s": cpu,
            "batch_size": len(reports), "batch_ticks": batch.tick,
            "confirm_radius": batch.scn.mission.confirm_radius,
        })
        out.append(rep)
    return out
