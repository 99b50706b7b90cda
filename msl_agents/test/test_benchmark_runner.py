"""The headless mission runner: lockstep lags, determinism, batching, coverage copies."""

from __future__ import annotations

import math

import numpy as np
import pytest

from msl_agents.benchmark.runner import MissionBatch, run_mission, with_team
from msl_agents.search.base import Detection, SearchObs, SourceDetector
from msl_agents.search.lagged import Lagged, TeamCoverage, stamp_s
from msl_runtime import contract as C
from msl_runtime.errors import ParameterError
from msl_sim.scenario import parse_scenario

MAP = "\n".join(["#" * 14] + ["#" + "." * 12 + "#"] * 8 + ["#" * 14]) + "\n"


def small(**mission) -> object:
    """A 14 x 10 m room, one source, one search agent and the MDP agent."""
    return parse_scenario({
        "name": "room", "seed": 3, "world": {"map": MAP},
        "sources": [{"x": 10.5, "y": 5.5, "intensity": 1.0, "spread": 2.0}],
        "robots": {"search_agents": 1, "mdp_agent": True, "start": [3.5, 5.5, 0.0],
                   "turn_step": 0.2},
        "mission": {"dt": 0.2, "max_time": 60.0, **mission},
    })


class Oracle(SourceDetector):
    """Reports the true source once, from robot 0, at the first tick (for lag tests)."""

    def reset(self, env, rng) -> None:
        self.done = False

    def update(self, obs: SearchObs) -> list[Detection]:
        if self.done:
            return []
        self.done = True
        return [Detection(0, 0, 10.5, 5.5, 0.1, 1.0)]


class Probe:
    """Wraps a strategy and records what it was shown."""

    name = "probe"
    team_coupled = False

    def __init__(self, inner) -> None:
        self.inner, self.seen = inner, []

    def act(self, obs: SearchObs) -> np.ndarray:
        self.seen.append((obs.t, obs.known_sources.copy(), obs.coverage.copy()))
        return self.inner.act(obs)


def test_run_mission_is_deterministic_and_reports_the_simulator_keys():
    a = run_mission(small(), 3, "lawnmower")
    b = run_mission(small(), 3, "lawnmower")
    for k in ("wall_time_s", "ticks_per_s", "batch_worlds"):
        a.pop(k), b.pop(k)
    assert a == b
    for key in ("scenario", "seed", "success", "termination", "sim_time_s", "ticks",
                "coverage", "sources", "sources_confirmed", "false_reports",
                "false_confirmations", "reports_received", "localization"):
        assert key in a


def test_report_reaches_the_mdp_agent_and_confirmation_the_simulator_after_their_lags():
    batch = MissionBatch(small(), [("lawnmower", 1, {})], 3, detector=Oracle)
    dt = batch.dt
    mdp_cmd, gains = [], []
    step, advance = batch._mdp_step, batch._advance

    def spy(t, grad, pose, cmd):
        step(t, grad, pose, cmd)
        mdp_cmd.append((t, float(np.abs(cmd[0, -1]).sum())))

    def spy_advance(t, cmd):
        advance(t, cmd)
        gains.append((t, float(batch.sim.gains[0, 0])))

    batch._mdp_step, batch._advance = spy, spy_advance
    rep = batch.run()[0]
    first_move = next(t for t, c in mdp_cmd if c > 0)
    assert first_move == pytest.approx(math.ceil(C.REPORT_LAG_S / dt - 1e-9) * dt)
    confirm = next(e for e in batch.referees[0].events if e["kind"] == "confirm")
    report = next(e for e in batch.referees[0].events if e["kind"] == "report")
    assert report["t"] == 0.0  # scored from its stamp
    applied = next(t for t, g in gains if g < 1.0)
    # the decision stamped s is applied when the simulator closes the first tick t >= s + lag
    lag_ticks = math.ceil(C.CONFIRM_LAG_S / dt - 1e-9)
    assert applied == pytest.approx(confirm["t"] + lag_ticks * dt, abs=1e-6)
    assert rep["success"] and rep["sources"][0]["confirmed_at_s"] == confirm["t"]


def test_search_agents_see_reports_only_after_the_report_lag():
    batch = MissionBatch(small(), [("lawnmower", 1, {})], 3, detector=Oracle, max_ticks=10)
    probe = Probe(batch.groups[0].strategy)
    batch.groups[0].strategy = probe
    batch.run()
    for t, known, _ in probe.seen:
        assert (known.shape[1] > 0) == (t >= C.REPORT_LAG_S - 1e-9), t


def test_coverage_copies_merge_peers_only_after_the_lag_and_period():
    cov = TeamCoverage(np.zeros((4, 6), dtype=bool), 1, 2, C.COVERAGE_LAG_S, C.COVERAGE_PERIOD_S)
    dt = 0.1
    for k in range(30):
        t = stamp_s(k, dt)
        cov.merge_due(t)
        cells = np.array([[[k % 24], [23]]])  # robot 0 walks, robot 1 stays in cell 23
        cov.mark(cells, np.ones_like(cells, dtype=bool))
        cov.publish_due(t)
        seen_by_1 = np.flatnonzero(cov.copies[0, 1].ravel() == 0)
        # robot 1 knows robot 0's cells marked by the last publication at least lag old
        pubs = [p for p in np.arange(0, t + 1e-9, C.COVERAGE_PERIOD_S)
                if p + C.COVERAGE_LAG_S <= t + 1e-9]
        expect = set(range(round(max(pubs) / dt) + 1)) if pubs else set()
        assert set(seen_by_1) - {23} == expect, t


def test_team_coverage_agrees_with_the_coverage_core():
    cov_mod = pytest.importorskip("msl_agents.coverage")
    obstacles = np.zeros((5, 7), dtype=bool)
    obstacles[2, 3] = True
    team = TeamCoverage(obstacles, 1, 3, C.COVERAGE_LAG_S, C.COVERAGE_PERIOD_S)
    copies = [cov_mod.CoverageCopy(obstacles, 1.0) for _ in range(3)]
    rng = np.random.default_rng(0)
    for k in range(40):
        t = stamp_s(k, 0.2)
        pts = rng.uniform(0, [7, 5], size=(3, 2, 2))
        team.merge_due(t)
        cells = (np.floor(pts[..., 1]) * 7 + np.floor(pts[..., 0])).astype(np.int64)
        team.mark(cells[None], ~obstacles.ravel()[cells][None])
        team.publish_due(t)
        for r, c in enumerate(copies):
            c.step(t, pts[r])
        for c in copies:
            m = c.publish_due(t)
            if m is not None:
                for other in copies:
                    other.receive(m, t)
        for r in range(3):
            np.testing.assert_array_equal(team.copies[0, r], copies[r].cov)


def test_worlds_of_one_batch_are_independent_missions():
    batch = MissionBatch(small(), [("random_walk", 3, {})], 4, max_ticks=60)
    reps = batch.run()
    assert [r["world_index"] for r in reps] == [0, 1, 2]
    assert len({round(r["path_length_m"], 6) for r in reps}) == 3


def test_strategies_share_a_batch_on_one_world():
    batch = MissionBatch(small(), [("lawnmower", 1, {}), ("gradient", 1, {})], 4, max_ticks=30)
    reps = batch.run()
    assert [r["strategy"] for r in reps] == ["lawnmower", "gradient"]
    assert all(r["ticks"] == 30 for r in reps)


def test_with_team_changes_only_the_number_of_search_agents():
    scn = small()
    s4 = with_team(scn, 4)
    assert s4.robots.search_agents == 4 and s4.world == scn.world
    assert s4.robot_names()[-1] == C.MDP_AGENT and len(s4.start_poses()) == 5


def test_lagged_queue_releases_what_the_simulators_queue_releases():
    from msl_sim.lockstep import StampedEvents

    rng = np.random.default_rng(1)
    a, b = Lagged(0.5), StampedEvents(0.5)
    for k in range(200):
        t = stamp_s(k, 0.1)
        for _ in range(int(rng.integers(0, 3))):
            s = stamp_s(max(0, k - int(rng.integers(0, 3))), 0.1)
            a.offer(s, k)
            b.offer(s, k)
        assert a.due(t) == b.due(t)


def test_the_mdp_agents_serving_order_reaches_its_core():
    batch = MissionBatch(small(), [("lawnmower", 1, {})], 1, mdp_order="nearest")
    assert batch._mdp_core().cfg.order == "nearest"
    assert MissionBatch(small(), [("lawnmower", 1, {})], 1)._mdp_core().cfg.order == "fifo"
    with pytest.raises(ParameterError, match="order"):
        MissionBatch(small(), [("lawnmower", 1, {})], 1, mdp_order="random")._mdp_core()
