"""Typed parameters: validation and the shipped YAML mirrors of the defaults."""

from pathlib import Path

import pytest
import yaml

from msl_sim.errors import ParameterError
from msl_sim.params import from_mapping, load_param_file, yaml_defaults

CONFIG = Path(__file__).resolve().parents[1] / "config"


def test_driver_yaml_mirrors_the_dataclass_defaults():
    from msl_sim.scripted_driver import DriverConfig

    shipped = yaml.safe_load((CONFIG / "scripted_driver.yaml").read_text())
    assert shipped == yaml_defaults(DriverConfig, "scripted_driver")


def test_sim_yaml_mirrors_the_dataclass_defaults():
    from msl_sim.sim_node import SimConfig

    shipped = yaml.safe_load((CONFIG / "sim.yaml").read_text())
    assert shipped == yaml_defaults(SimConfig, "msl_sim")


def test_unknown_parameter_is_rejected_by_name():
    from msl_sim.sim_node import SimConfig

    with pytest.raises(ParameterError) as e:
        from_mapping(SimConfig, {"mdoe": "lockstep"})
    assert e.value.field == "mdoe"


def test_wrong_type_and_bad_value_name_the_field():
    from msl_sim.sim_node import SimConfig

    with pytest.raises(ParameterError) as e:
        from_mapping(SimConfig, {"perfect_localization": "yes"})
    assert e.value.field == "perfect_localization"
    with pytest.raises(ParameterError) as e:
        from_mapping(SimConfig, {"mode": "fast"})
    assert e.value.field == "mode"
    with pytest.raises(ParameterError) as e:
        from_mapping(SimConfig, {"realtime_factor": float("nan")})
    assert e.value.field == "realtime_factor"


def test_param_file_is_validated_up_front(tmp_path):
    from msl_sim.scripted_driver import DriverConfig

    p = tmp_path / "d.yaml"
    p.write_text("scripted_driver:\n  ros__parameters:\n    pattern: spiral\n")
    with pytest.raises(ParameterError) as e:
        load_param_file(p, DriverConfig, "scripted_driver")
    assert e.value.field == "pattern"
    p.write_text("scripted_driver:\n  ros__parameters:\n    speed: 0.8\n    use_sim_time: true\n")
    assert load_param_file(p, DriverConfig, "scripted_driver").speed == 0.8
