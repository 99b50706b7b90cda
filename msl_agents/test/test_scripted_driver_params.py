"""The scripted driver's typed parameters: the shipped YAML mirror and up-front file checks."""

from pathlib import Path

import pytest
import yaml

from msl_runtime.errors import ParameterError
from msl_runtime.params import load_param_file, yaml_defaults

CONFIG = Path(__file__).resolve().parents[1] / "config"


def test_driver_yaml_mirrors_the_dataclass_defaults():
    from msl_agents.scripted_driver import DriverConfig

    shipped = yaml.safe_load((CONFIG / "scripted_driver.yaml").read_text())
    assert shipped == yaml_defaults(DriverConfig, "scripted_driver")


def test_param_file_is_validated_up_front(tmp_path):
    from msl_agents.scripted_driver import DriverConfig

    p = tmp_path / "d.yaml"
    p.write_text("scripted_driver:\n  ros__parameters:\n    pattern: spiral\n")
    with pytest.raises(ParameterError) as e:
        load_param_file(p, DriverConfig, "scripted_driver")
    assert e.value.field == "pattern"
    p.write_text("scripted_driver:\n  ros__parameters:\n    speed: 0.8\n    use_sim_time: true\n")
    assert load_param_file(p, DriverConfig, "scripted_driver").speed == 0.8
