"""The search agent's core, one instance per robot as the ROS graph runs it, reproduces
the headless runner (which the benchmark uses) tick for tick; so does one core serving
the whole team (a team-coupled process).

The test plays the ROS graph without DDS: per tick it senses on
``msl_sim.batch.BatchSim`` exactly as the runner does (the simulator node's draws),
gives every robot its own :class:`SearchAgentCore` (one ``search-agent`` process per
robot), delivers each robot's published coverage maps and reports to every other
robot as messages stamped with the tick, and executes the commands. The declared
reports and the path length must equal the runner's (up to rounding: numpy's fast
paths differ in the last bits between a batch of robots and one robot). The readings
carry the runner's ray geometry; a real GradientReading carries it as float32.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from msl_agents.benchmark.runner import MissionBatch
from msl_agents.search import registry
from msl_agents.search.base import RobotLimits
from msl_agents.search_agent.config import (
    DETECTOR_STREAM,
    STRATEGY_STREAM,
    SearchAgentConfig,
    make_detector,
)
from msl_agents.search_agent.core import Reading, SearchAgentCore
from msl_runtime.msgconv import quaternion_to_yaw, yaw_to_quaternion

SEED = 4


def _scenario(n_search: int = 3):
    from msl_sim.scenario import find_scenario, load_scenario

    scn = load_scenario(find_scenario("default_mission"))
    return replace(scn, robots=replace(scn.robots, search_agents=n_search, mdp_agent=False,
                                       starts=None))


def _random_policy(seed: int = 2):
    """An ENN with random weights on the ``frontier`` inputs: it reads the coverage copy
    along its rays, so its path depends on when peers' maps are merged."""
    from msl_agents.enn.inputs import get_spec
    from msl_agents.enn.net import Arch
    from msl_agents.enn.policy import Policy

    spec = get_spec("frontier")
    arch = Arch(spec.n_inputs)
    return Policy(arch, spec, np.random.default_rng(seed).uniform(-1, 1, arch.n_params))


def _graph(scn, strategy: str, ticks: int, rays, seed: int = SEED, team: bool = False,
           kwargs: dict | None = None):
    """The mission as search-agent cores play it (no MDP agent): one core per robot, or
    one core for the whole team (``team``, a team-coupled process). ``rays`` is the ray
    geometry the readings carry (the runner's, so both start from the same numbers)."""
    from msl_sim.batch import BatchSim
    from msl_sim.world import World

    world = World(scn)
    n = scn.robots.search_agents
    sim = BatchSim(world, 1, n, np.random.default_rng(seed))
    cfg = SearchAgentConfig(detector="peak", confirm_radius=scn.mission.confirm_radius)
    lim = RobotLimits(world.thrust1, world.thrust2, world.max_omega, world.dt, world.radius)
    groups = [tuple(range(n))] if team else [(r,) for r in range(n)]
    cores: list[SearchAgentCore | None] = [None] * len(groups)
    declared, path = [], 0.0
    for k in range(ticks):
        t = float(k * scn.mission.dt)
        sec = math.floor(t)
        t = sec + round((t - sec) * 1e9) * 1e-9  # through a ROS stamp
        grad = sim.sense_gradient()
        sim.sense_beacons()
        cmd = np.zeros((1, n, 2))
        results = []
        for g, robots in enumerate(groups):
            rds, poses = [], []
            for r in robots:
                x, y, yaw = sim.pose[0, r]
                yaw = quaternion_to_yaw(yaw_to_quaternion(float(yaw)))
                rds.append(Reading(grad.concentration[0, r].astype(np.float32).astype(float),
                                   grad.obstacle[0, r], float(np.float32(grad.center[0, r])),
                                   np.asarray(rays.angles, dtype=float), float(rays.length),
                                   float(rays.noise_std)))
                poses.append(np.array([x, y, yaw]))
            if cores[g] is None:
                cores[g] = SearchAgentCore(
                    world.grid_map, registry.make(strategy, **(kwargs or {})),
                    make_detector(cfg), lim, rds[0], robots, n,
                    np.random.default_rng([seed, STRATEGY_STREAM]),
                    np.random.default_rng([seed, DETECTOR_STREAM]))
            res = cores[g].step(t, rds, poses)
            cmd[0, list(robots)] = res.cmd
            results.append((robots, res))
        for g, (robots, res) in enumerate(results):  # "DDS": every message reaches everyone
            for _, values in res.coverage:
                for c in cores:
                    c.receive_coverage(values, t)
            for d in res.detections:
                declared.append((d.x, d.y, t, f"agent_{robots[d.robot]}"))
                for j, c in enumerate(cores):
                    if j != g:
                        c.receive_report(t, d.x, d.y)
        before = sim.pose[0, :, :2].copy()
        sim.step(cmd)
        path += float(np.hypot(*(sim.pose[0, :, :2] - before).T).sum())
    return declared, path


SLOW = pytest.mark.slow


@pytest.mark.parametrize("strategy, team", [
    ("enn", False), ("pso", True), pytest.param("enn", True, marks=SLOW),
    pytest.param("brw", False, marks=SLOW), pytest.param("lawnmower", False, marks=SLOW),
    pytest.param("frontier", False, marks=SLOW), pytest.param("brw", True, marks=SLOW)])
def test_search_agent_cores_reproduce_the_headless_runner(strategy, team):
    scn = _scenario()
    kwargs = {"policy": _random_policy()} if strategy == "enn" else {}
    batch = MissionBatch(scn, [(strategy, 1, kwargs)], SEED, detector="peak", max_ticks=300)
    rep = batch.run()[0]
    declared, path = _graph(scn, strategy, rep["ticks"], batch.env.rays, team=team,
                            kwargs=kwargs)
    assert rep["ticks"] > 50
    # Equal up to rounding (numpy's fast paths differ in the last bits between a batch of
    # robots and one robot); a lag, marking or known-source mistake changes the reports
    # and the path by far more than this.
    assert path == pytest.approx(rep["path_length_m"], rel=1e-6)
    runner = [(d["t"], d["robot"]) for d in rep["declared"]]
    assert runner == [(t, r) for _, _, t, r in declared]
    assert np.allclose([(d["x"], d["y"]) for d in rep["declared"]],
                       [(x, y) for x, y, _, _ in declared], atol=1e-6, rtol=0.0)
