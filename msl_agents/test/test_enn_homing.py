"""The evolved team's climbing reflex (EnnStrategy ``homing``), no ROS graph."""

from __future__ import annotations

import numpy as np

from msl_agents.search.base import RaySpec, RobotLimits, SearchEnv, SearchObs
from msl_agents.search.enn import EnnStrategy
from msl_runtime.grid import GridMap

LIMITS = RobotLimits(0.5, 1.5, 1.0, 0.2, 0.2)
RAYS = RaySpec(np.radians([-90.0, -45.0, 0.0, 45.0, 90.0]), 1.5, 0.01)
SOURCE = np.array([8.0, 5.0])


def _conc(xy: np.ndarray) -> np.ndarray:
    d2 = ((xy - SOURCE) ** 2).sum(-1)
    return np.exp(-d2 / (2.0 * 3.0**2))


def _obs(known: np.ndarray | None = None) -> SearchObs:
    """Robot 0 in the plume of SOURCE facing it, robot 1 far away in clean air."""
    pose = np.array([[[5.0, 5.0, 0.0], [16.0, 16.0, 1.0]]])
    ang = pose[..., 2:3] + RAYS.angles
    ends = pose[..., None, :2] + RAYS.length * np.stack([np.cos(ang), np.sin(ang)], -1)
    rays = _conc(ends)
    rays[0, 1] = 0.0
    centre = _conc(pose[..., :2])
    centre[0, 1] = 0.0
    cov = np.full((1, 2, 20, 20), -1, dtype=np.int8)
    cov[..., 0, :] = cov[..., -1, :] = cov[..., :, 0] = cov[..., :, -1] = 100
    known = np.full((1, 0, 2), np.nan) if known is None else known
    return SearchObs(0.0, pose, rays, np.zeros(rays.shape, bool), centre, cov, known,
                     np.ones((1, 2), bool))


def _pair() -> tuple[EnnStrategy, EnnStrategy]:
    g = np.zeros((20, 20), dtype=bool)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = True
    env = SearchEnv(GridMap(g, 1.0), LIMITS, RAYS, 1, 2, (0, 1), 2)
    homing, bare = EnnStrategy(escape=None), EnnStrategy(escape=None, homing=False)
    for s in (homing, bare):
        s.reset(env, np.random.default_rng(0))
    return homing, bare


def test_a_robot_in_a_plume_climbs_it_and_one_in_clean_air_follows_its_network() -> None:
    homing, bare = _pair()
    obs = _obs()
    h, b = homing.act(obs), bare.act(obs)
    assert np.array_equal(h[0, 1], b[0, 1])  # no gradient: the network's own command
    assert homing.climber is not None and homing.climber.climbing[0, 0]
    # facing the source: straight ahead at thrust 1, no turn
    assert np.allclose(h[0, 0], [LIMITS.thrust1, 0.0], atol=1e-6)
    assert not np.allclose(b[0, 0], h[0, 0])


def test_the_plume_of_a_known_source_is_left_to_the_network() -> None:
    homing, bare = _pair()
    obs = _obs(known=SOURCE[None, None, :].copy())
    assert np.array_equal(homing.act(obs), bare.act(obs))
    assert not homing.climber.climbing.any()


def test_the_climbing_reflex_homes_on_sources_the_networks_pass_by() -> None:
    """Generated open world 9200+8 (never used for training or tuning): without the
    reflex the evolved team confirms 1 of the 3 sources in 120 s, with it all three."""
    from msl_agents.benchmark.runner import MissionBatch
    from msl_sim.scenario.generate import generate_scenario

    scn = generate_scenario("open", 9208)
    batch = MissionBatch(scn, [("enn", 1, {}), ("enn", 1, {"homing": False})], 9208,
                         max_ticks=600)
    with_reflex, without = batch.run()
    assert without["sources_confirmed"] < with_reflex["sources_confirmed"] == 3
    assert with_reflex["termination"] == "all_sources"
    assert with_reflex["sim_time_s"] < without["sim_time_s"]


def test_homing_is_an_enn_only_node_parameter() -> None:
    import pytest

    from msl_agents.search_agent.config import SearchAgentConfig
    from msl_runtime.errors import ParameterError

    SearchAgentConfig(strategy="enn", homing=False).validate()
    with pytest.raises(ParameterError, match="homing"):
        SearchAgentConfig(strategy="frontier", homing=False).validate()
