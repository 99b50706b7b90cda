"""Typed node parameters (msl_runtime.params): names, types and files checked by field."""

from dataclasses import dataclass

import pytest

from msl_runtime.errors import ParameterError
from msl_runtime.params import from_mapping, load_param_file, param_files, yaml_defaults


@dataclass(frozen=True)
class _Cfg:
    name: str = "a"
    count: int = 3
    gain: float = 0.5
    on: bool = True
    robots: tuple[str, ...] = ("agent_0",)

    def validate(self) -> None:
        if self.count < 0:
            raise ParameterError("count", "must be >= 0")


def test_defaults_round_trip_through_the_yaml_mapping():
    d = yaml_defaults(_Cfg, "node")
    assert d == {"node": {"ros__parameters": {"name": "a", "count": 3, "gain": 0.5, "on": True,
                                              "robots": ["agent_0"]}}}
    assert from_mapping(_Cfg, d["node"]["ros__parameters"]) == _Cfg()


@pytest.mark.parametrize(("key", "value"), [
    ("count", 1.5), ("count", True), ("gain", "x"), ("gain", float("inf")), ("on", 1),
    ("name", 3), ("robots", "agent_0"), ("robots", [1]),
])
def test_wrong_types_name_the_field(key, value):
    with pytest.raises(ParameterError) as e:
        from_mapping(_Cfg, {key: value})
    assert e.value.field.split("[")[0] == key


def test_unknown_key_and_validate_name_the_field():
    with pytest.raises(ParameterError) as e:
        from_mapping(_Cfg, {"cuont": 1})
    assert e.value.field == "cuont"
    with pytest.raises(ParameterError) as e:
        from_mapping(_Cfg, {"count": -1})
    assert e.value.field == "count"


def test_param_file_sections_merge_and_use_sim_time_is_allowed(tmp_path):
    p = tmp_path / "p.yaml"
    p.write_text("/**:\n  ros__parameters:\n    gain: 2.0\n"
                 "node:\n  ros__parameters:\n    count: 5\n    use_sim_time: true\n")
    cfg = load_param_file(p, _Cfg, "node")
    assert (cfg.gain, cfg.count) == (2.0, 5)
    p.write_text("node:\n  ros__parameters:\n    bogus: 1\n")
    with pytest.raises(ParameterError) as e:
        load_param_file(p, _Cfg, "node")
    assert e.value.field == "bogus" and e.value.origin == str(p)


def test_param_files_are_found_after_ros_args_only():
    argv = ["prog", "--params-file", "x.yaml", "--ros-args", "--params-file", "a.yaml",
            "-p", "k:=v", "--params-file", "b.yaml"]
    assert param_files(argv) == ["a.yaml", "b.yaml"]
