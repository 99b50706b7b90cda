"""The simulator's typed parameters: validation and the shipped YAML mirror."""

from pathlib import Path

import pytest
import yaml

from msl_runtime.errors import ParameterError
from msl_runtime.params import from_mapping, yaml_defaults

CONFIG = Path(__file__).resolve().parents[1] / "config"


def test_sim_yaml_mirrors_the_dataclass_defaults():
    from msl_sim.config import SimConfig

    shipped = yaml.safe_load((CONFIG / "sim.yaml").read_text())
    assert shipped == yaml_defaults(SimConfig, "msl_sim")


def test_unknown_parameter_is_rejected_by_name():
    from msl_sim.config import SimConfig

    with pytest.raises(ParameterError) as e:
        from_mapping(SimConfig, {"mdoe": "lockstep"})
    assert e.value.field == "mdoe"


def test_wrong_type_and_bad_value_name_the_field():
    from msl_sim.config import SimConfig

    with pytest.raises(ParameterError) as e:
        from_mapping(SimConfig, {"perfect_localization": "yes"})
    assert e.value.field == "perfect_localization"
    with pytest.raises(ParameterError) as e:
        from_mapping(SimConfig, {"mode": "fast"})
    assert e.value.field == "mode"
    with pytest.raises(ParameterError) as e:
        from_mapping(SimConfig, {"realtime_factor": float("nan")})
    assert e.value.field == "realtime_factor"
