"""msl-train: seeded reproducibility, resume, the Dask path, outputs; NSGA-II pieces; rollout."""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np
import pytest

from msl_agents.enn import load_policy
from msl_agents.optim import Problem
from msl_agents.optim.nsga2 import hypervolume_2d
from msl_agents.search.base import SearchStrategy
from msl_agents.search.detector import PeakFitDetector
from msl_agents.training.nsga import HybridVariation, ReevalNSGA2
from msl_agents.training.rollout import run_teams
from msl_agents.training.train import QUICK, TrainConfig, knee_index, main, select_member, train
from msl_agents.training.validate import wilson
from msl_agents.training.worlds import FAMILIES, HELDOUT_FAMILIES, sample_scenario
from msl_runtime.contract import CONFIRM_LAG_S, REPORT_LAG_S
from msl_sim.scenario import find_scenario, load_scenario
from msl_sim.world import World

TINY = replace(QUICK, population=4, generations=1, episode=8.0, validation_episode=8.0,
               imitation_episode=8.0)


def _front(out) -> tuple[np.ndarray, np.ndarray]:
    z = np.load(out / "front_weights.npz")
    return z["weights"], z["objectives"]


def test_same_seed_gives_the_same_front_and_policy(tmp_path) -> None:
    with ThreadPoolExecutor(2) as ex:
        train(TINY, tmp_path / "a", executor=ex, progress=False)
        train(TINY, tmp_path / "b", executor=ex, progress=False)
    wa, fa = _front(tmp_path / "a")
    wb, fb = _front(tmp_path / "b")
    assert np.array_equal(wa, wb) and np.array_equal(fa, fb)
    pa = json.loads((tmp_path / "a" / "policy.json").read_text())
    pb = json.loads((tmp_path / "b" / "policy.json").read_text())
    assert pa["weights"] == pb["weights"]
    other = replace(TINY, seed=TINY.seed + 1)
    with ThreadPoolExecutor(2) as ex:
        train(other, tmp_path / "c", executor=ex, progress=False)
    assert not np.array_equal(_front(tmp_path / "c")[0][:1], wa[:1])


def test_resumed_run_reproduces_the_uninterrupted_run(tmp_path) -> None:
    two = replace(TINY, generations=2)
    with ThreadPoolExecutor(2) as ex:
        train(two, tmp_path / "full", executor=ex, progress=False)
        # an interrupted run: the checkpoint holds the first calls only
        train(replace(two, generations=1), tmp_path / "part", executor=ex, progress=False)
        ck = np.load(tmp_path / "part" / "checkpoint.npz")
        cfg_json = json.dumps(
            {**json.loads(str(ck["config"])), "generations": 2}, sort_keys=True)
        arrays = {k: ck[k] for k in ck.files if k != "config"}
        np.savez(tmp_path / "part" / "checkpoint.npz", config=cfg_json, **arrays)
        train(two, tmp_path / "part", executor=ex, progress=False)
    assert np.array_equal(_front(tmp_path / "full")[0], _front(tmp_path / "part")[0])


def test_policy_file_records_config_seed_objectives_and_version(tmp_path) -> None:
    with ThreadPoolExecutor(2) as ex:
        train(TINY, tmp_path, executor=ex, progress=False)
    pol = load_policy(tmp_path / "policy.json")
    assert pol.training["seed"] == TINY.seed and pol.training["population"] == 4
    assert set(pol.objectives) == {"homing", "exploration"}
    assert pol.selection["rule"].startswith("best validation score")
    assert pol.output_mapping == TINY.output_mapping
    assert pol.training["imitation_samples"] > 0
    assert pol.project_version
    for name in ("front.csv", "pareto.png", "fitness.csv", "fitness.md", "summary.json"):
        assert (tmp_path / name).is_file()
    rows = (tmp_path / "front.csv").read_text().splitlines()
    assert rows[0].startswith("index,homing,exploration") and len(rows) >= 2


@pytest.mark.slow
def test_dask_cluster_gives_the_same_front_as_the_process_pool(tmp_path) -> None:
    distributed = pytest.importorskip("distributed")
    # in-process workers, TCP on loopback only, no dashboard
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  protocol="tcp", host="127.0.0.1", scheduler_port=0,
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        train(TINY, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    train(TINY, tmp_path / "pool", workers=2, progress=False)
    assert np.array_equal(_front(tmp_path / "dask")[0], _front(tmp_path / "pool")[0])


def test_quick_configuration_runs_from_the_command_line(tmp_path) -> None:
    assert main(["--quick", "--out", str(tmp_path), "--workers", "1", "--no-progress",
                 "--population", "4", "--generations", "1"]) == 0
    assert load_policy(tmp_path / "policy.json").training["generations"] == 1


def test_bad_arguments_exit_2(tmp_path) -> None:
    assert main(["--quick", "--population", "5", "--out", str(tmp_path)]) == 2


def test_config_validation_names_the_field() -> None:
    with pytest.raises(ValueError, match="variation"):
        TrainConfig(variation="de").validate()


def test_reevaluating_nsga2_improves_a_zdt1_front() -> None:
    def zdt1(x: np.ndarray) -> np.ndarray:
        g = 1 + 9 * x[:, 1:].mean(axis=1)
        return np.stack([x[:, 0], g * (1 - np.sqrt(x[:, 0] / g))], axis=1)

    prob = Problem(zdt1, np.zeros(6), np.ones(6), n_obj=2)
    for variation in (None, HybridVariation()):
        alg = ReevalNSGA2(pop_size=20, variation=variation)
        alg.setup(prob, np.random.default_rng(0))
        x = alg.ask()
        alg.tell(x, zdt1(x))
        hv0 = hypervolume_2d(alg.values, (1.1, 11.0))
        for _ in range(30):
            x = alg.ask()
            assert x.shape == (40, 6)  # parents and offspring together
            alg.tell(x, zdt1(x))
        assert hypervolume_2d(alg.values, (1.1, 11.0)) > hv0 + 0.5


def test_hybrid_variation_stays_in_bounds_and_keeps_the_count() -> None:
    rng = np.random.default_rng(1)
    par = rng.uniform(-1, 1, (10, 30))
    var = HybridVariation()
    var.front = par[:2]
    kids = var(par, -np.ones(30), np.ones(30), rng)
    assert kids.shape == (10, 30) and np.all(np.abs(kids) <= 1.0)
    assert not np.array_equal(kids, par)


def test_knee_and_selection_rule() -> None:
    f = np.array([[0.0, 1.0], [0.1, 0.2], [1.0, 0.0]])
    assert knee_index(f) == 1
    assert select_member(np.array([0.3, 0.5, 0.4]), f) == 1
    assert select_member(np.array([0.5, 0.2, 0.5]), f) in (0, 2)


def test_wilson_interval() -> None:
    lo, hi = wilson(8, 10)
    assert 0.44 < lo < 0.5 and 0.94 < hi < 0.97
    assert wilson(0, 0) == (0.0, 1.0)


@pytest.mark.parametrize("family", FAMILIES + HELDOUT_FAMILIES)
def test_generated_worlds_are_valid_and_seeded(family: str) -> None:
    a, b = sample_scenario(7, family), sample_scenario(7, family)
    assert a == b and 1 <= len(a.sources) <= 4
    assert sample_scenario(8, family).world != a.world or sample_scenario(8, family) != a
    World(a)  # builds (geodesic tables, reachability)


class _GoTo(SearchStrategy):
    """Drives every robot straight east at thrust 1 (a scripted test strategy)."""

    def reset(self, env, rng) -> None:
        self.env = env

    def act(self, obs):
        return np.stack([np.full(obs.pose.shape[:2], 0.5), np.zeros(obs.pose.shape[:2])], -1)


def test_rollout_confirms_a_found_source_after_the_lag_and_counts_it_once() -> None:
    sc = load_scenario(find_scenario("open_two_gaussian"))
    w = World(sc)
    src = w.source_xy[0]
    start = np.array([[src[0] - 4.0, src[1] + 0.3, 0.0]])
    log: list[dict] = []
    res = run_teams(w, _GoTo(), PeakFitDetector(), 1, 1, 200, np.random.default_rng(0),
                    starts=start, stop_when_done=False, report_log=log)
    assert res.true_reports[0] == res.reports[0] == 1
    t_rep = log[0]["t"]
    assert res.found_t[0, 0] == pytest.approx(t_rep)
    assert np.isinf(res.found_t[0, 1])
    assert res.homing[0] > 0 and 0 < res.exploration[0] < 1
    assert REPORT_LAG_S > 0 and CONFIRM_LAG_S > 0


def test_training_and_validation_worlds_come_from_disjoint_seed_ranges() -> None:
    from msl_agents.training.worlds import TRAIN_FAMILIES, _pick
    from msl_sim.scenario.generate import TRAINING_SEEDS, VALIDATION_SEEDS, seed_role

    for s in (0, 1, 12345, 2**32 - 1):
        fam, gs = _pick(s, None, TRAINING_SEEDS)
        assert fam in TRAIN_FAMILIES and seed_role(gs) == "training"
        assert seed_role(_pick(s, None, VALIDATION_SEEDS)[1]) == "validation"
    assert "caves" not in TRAIN_FAMILIES


def test_summarise_counts_success_median_time_precision_and_recall() -> None:
    from msl_agents.training.validate import summarise

    runs = [{"all_found_t": [10.0, None, 30.0], "reports": [2, 1, 3], "true_reports": [2, 0, 3],
             "found": [2, 1, 2], "sources": 2}]
    s = summarise(runs)
    assert s["runs"] == 3 and s["success"] == 2
    assert s["median_time_s"] == 30.0
    assert s["precision"] == pytest.approx(5 / 6) and s["recall"] == pytest.approx(5 / 6)
    s2 = summarise([{**runs[0], "all_found_t": [None, None, 5.0]}])
    assert s2["median_time_s"] is None  # more than half never found everything
