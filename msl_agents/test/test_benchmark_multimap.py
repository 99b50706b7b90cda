"""Multi-map batches: one MissionBatch over several generated worlds (one map per world)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from msl_agents.benchmark.cli import BenchConfig, jobs, team_groups
from msl_agents.benchmark.jobs import Job, run_job
from msl_agents.benchmark.runner import MissionBatch, with_team
from msl_sim.scenario.generate import generate_scenario
from msl_sim.world import World

#: Strategies that draw no random numbers (enn without its stall reflex).
DETERMINISTIC = [("frontier", {}), ("lawnmower", {}), ("enn", {"escape": None})]


def noiseless(family: str, seed: int, n_search: int = 2):
    """A generated world with no sensor or odometry noise and a fixed team size, so that
    the simulator's shared random stream cannot change what the robots do."""
    scn = with_team(generate_scenario(family, seed), n_search)
    return replace(scn, sensors=replace(scn.sensors, noise_std=0.0),
                   robots=replace(scn.robots, odom_noise=(0.0, 0.0)))


def _key(rep: dict) -> tuple:
    return (rep["scenario"], rep["termination"], rep["sources_confirmed"], rep["false_reports"],
            round(rep["sim_time_s"], 6), round(rep["coverage"], 9),
            round(rep["path_length_m"], 6),
            tuple((round(d["x"], 9), round(d["y"], 9), d["t"]) for d in rep["declared"]))


@pytest.mark.slow
def test_a_multi_map_batch_runs_every_world_as_its_own_single_map_batch_would():
    # three rooms worlds of different sizes, sources and starts; 60 s each
    scns = [noiseless("rooms", s) for s in (3, 5, 6)]
    assert len({World(s).grid.shape for s in scns}) == 3
    multi = MissionBatch(scns, [(n, 3, kw) for n, kw in DETERMINISTIC], seed=3,
                         max_ticks=300).run()
    single = [MissionBatch(s, [(n, 1, kw) for n, kw in DETERMINISTIC], seed=3,
                           max_ticks=300).run() for s in scns]
    # multi is group-major (strategy, then scenario); single is per scenario, then strategy
    for g, (name, _) in enumerate(DETERMINISTIC):
        for i, scn in enumerate(scns):
            m, s = multi[3 * g + i], single[i][g]
            assert (m["strategy"], m["scenario"]) == (name, scn.name)
            assert _key(m) == _key(s), (name, scn.name)
    assert sum(r["sources_confirmed"] for r in multi) > 0  # the comparison has content


def test_multi_map_reports_carry_each_worlds_scenario_seed_and_mission_length():
    reps = run_job(Job(("lawnmower",), family="open", seed=0, seeds=(0, 2), max_ticks=20))
    scns = [generate_scenario("open", s) for s in (0, 2)]
    assert [r["scenario"] for r in reps] == [s.name for s in scns]
    assert [r["seed"] for r in reps] == [0, 0]  # the batch's simulator seed
    assert [r["mission_seed"] for r in reps] == [0, 2]
    assert [r["max_time_s"] for r in reps] == [s.mission.max_time for s in scns]
    assert all(r["batch_seeds"] == [0, 2] and r["batch_ticks"] == 20 for r in reps)


def test_multi_map_batch_rejects_different_teams_and_pf_naming_the_problem():
    a, b = with_team(generate_scenario("open", 0), 2), with_team(generate_scenario("open", 1), 3)
    with pytest.raises(ValueError, match="robots"):
        MissionBatch([a, b], [("lawnmower", 2, {})], seed=0)
    with pytest.raises(ValueError, match="particle-filter"):
        MissionBatch([a, a], [("lawnmower", 2, {})], seed=0, localization="pf")
    with pytest.raises(ValueError, match="2 worlds in every group"):
        MissionBatch([a, a], [("lawnmower", 1, {})], seed=0)


def test_the_benchmark_batches_a_familys_seeds_by_team_size():
    groups = team_groups("rooms", list(range(10)))
    assert sorted(s for g in groups for s in g) == list(range(10))
    for g in groups:
        teams = {generate_scenario("rooms", s).robots.search_agents for s in g}
        assert len(teams) == 1
    cfg = BenchConfig(families=["rooms"], strategies=["lawnmower", "enn"], seeds=10,
                      scaling_seeds=2, scaling_strategies=["lawnmower"], scaling_teams=(1, 2))
    todo = jobs(cfg)
    main = [j for j in todo if j.study == "main"]
    assert sorted(j.seeds for j in main) == sorted(groups)
    assert all(j.seed == j.seeds[0] for j in main)
    scaling = [j for j in todo if j.study == "scaling"]
    assert sorted((j.n_search, j.seeds) for j in scaling) == [(1, (0, 1)), (2, (0, 1))]
    per_seed = jobs(replace(cfg, per_seed_batches=True))
    assert sorted(j.seed for j in per_seed if j.study == "main") == list(range(10))
    assert all(not j.seeds for j in per_seed)
    assert all(not j.seeds for j in jobs(replace(cfg, localization="pf")))
