"""The search agent's typed parameters: YAML mirror, validation naming the field, team indices."""

import dataclasses
from pathlib import Path

import pytest
import yaml

from msl_agents.search import registry
from msl_agents.search.detector import DetectorConfig
from msl_agents.search_agent.config import (
    DETECTOR_STREAM,
    PARAM_KEY,
    STRATEGY_STREAM,
    THRUST2_FACTOR,
    SearchAgentConfig,
    detector_config,
    team_indices,
)
from msl_runtime import contract as C
from msl_runtime.errors import ParameterError
from msl_runtime.params import from_mapping, load_param_file, yaml_defaults

CONFIG = Path(__file__).resolve().parents[1] / "config" / "search_agent.yaml"


def test_yaml_mirrors_the_dataclass_defaults():
    assert yaml.safe_load(CONFIG.read_text()) == yaml_defaults(SearchAgentConfig, PARAM_KEY)


def test_every_detector_threshold_is_a_parameter_with_the_detector_default():
    cfg = SearchAgentConfig()
    for f in dataclasses.fields(DetectorConfig):
        assert getattr(cfg, f"detector_{f.name}") == getattr(DetectorConfig(), f.name), f.name
    assert detector_config(cfg) == DetectorConfig()


def test_node_constants_match_the_simulator_and_the_headless_runner():
    from msl_agents.benchmark import runner
    from msl_sim.scenario.spec import THRUST2_FACTOR as SIM_THRUST2

    assert THRUST2_FACTOR == SIM_THRUST2
    assert (STRATEGY_STREAM, DETECTOR_STREAM) == (runner.STRATEGY_STREAM, runner.DETECTOR_STREAM)


def test_every_contract_strategy_is_accepted_and_registered():
    assert set(C.SEARCH_STRATEGIES) == set(registry.names())
    for name in C.SEARCH_STRATEGIES:
        from_mapping(SearchAgentConfig, {"strategy": name, "robots": ["agent_0", "agent_1"]})


@pytest.mark.parametrize("values, field", [
    ({"strategy": "spiral"}, "strategy"),
    ({"strategy": "lawnmower", "policy": "/tmp/p.json"}, "policy"),
    ({"robots": ["agent_0", "agent_0"]}, "robots"),
    ({"robots": []}, "robots"),
    ({"thrust1": 0.0}, "thrust1"),
    ({"dt": -0.1}, "dt"),
    ({"confirm_radius": 0.0}, "confirm_radius"),
    ({"team_size": -1}, "team_size"),
    ({"seed": -3}, "seed"),
    ({"sensor_qos": "fast"}, "sensor_qos"),
    ({"detector": "magic"}, "detector"),
    ({"detector_history": 2}, "detector_history"),
    ({"detector_min_peak": -1.0}, "detector_min_peak"),
    ({"detector_confirm_ticks": 0}, "detector_confirm_ticks"),
    ({"thrust1": "fast"}, "thrust1"),
    ({"speed": 1.0}, "speed"),
])
def test_bad_parameters_name_the_field(values, field):
    with pytest.raises(ParameterError) as e:
        from_mapping(SearchAgentConfig, values)
    assert e.value.field == field


def test_param_file_is_validated_up_front(tmp_path):
    p = tmp_path / "a.yaml"
    p.write_text("/**:\n  ros__parameters:\n    strategy: spiral\n")
    with pytest.raises(ParameterError) as e:
        load_param_file(p, SearchAgentConfig, PARAM_KEY)
    assert e.value.field == "strategy"
    p.write_text("/**:\n  ros__parameters:\n    strategy: brw\n    use_sim_time: true\n")
    assert load_param_file(p, SearchAgentConfig, PARAM_KEY).strategy == "brw"


def test_team_index_comes_from_the_namespace_or_the_parameter():
    cfg = SearchAgentConfig(team_size=3)
    assert team_indices(cfg, "/agent_2") == ((2,), 3)
    assert team_indices(SearchAgentConfig(team_size=3, team_index=1), "/robot") == ((1,), 3)
    team = SearchAgentConfig(robots=("agent_1", "agent_0"), strategy="pso")
    assert team_indices(team, "/") == ((1, 0), 2)
    with pytest.raises(ParameterError) as e:
        team_indices(SearchAgentConfig(team_size=2), "/agent_2")
    assert e.value.field == "team_size"


def test_team_coupled_strategy_refuses_one_robot_of_a_larger_team():
    with pytest.raises(ParameterError) as e:
        team_indices(SearchAgentConfig(strategy="gso", team_size=3), "/agent_0")
    assert e.value.field == "robots"


def test_limits_follow_the_thesis_thrusts_and_turn_step():
    lim = SearchAgentConfig(thrust1=0.4, turn_step=0.2, dt=0.2, radius=0.3).limits()
    assert lim.thrust2 == pytest.approx(1.2) and lim.max_omega == pytest.approx(1.0)
    assert (lim.thrust1, lim.dt, lim.radius) == (0.4, 0.2, 0.3)
