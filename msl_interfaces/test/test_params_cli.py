"""--help from the config dataclass, and -p overrides checked like parameter files."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from msl_runtime.errors import ParameterError
from msl_runtime.params import check_overrides, describe, help_text, param, wants_help


@dataclass(frozen=True)
class _Cfg:
    """A node's parameters."""

    speed: float = param(0.5, "forward speed", "m/s")
    count: int = param(3, "how many")
    robots: tuple[str, ...] = param(("agent_0",), "robots to drive")
    on: bool = True  # [s] a comment-documented field
    name: str = "a"


@dataclass(frozen=True)
class _Doc:
    """Docstring-documented.

    Attributes:
        gain: m/s per rad; how hard
            to steer.
        other: plain.
    """

    gain: float = 1.0
    other: int = 2


def test_help_lists_every_field_with_type_default_unit_and_text():
    text = help_text(_Cfg, "my-node", "my_node", "My node does things.")
    lines = {ln.split()[0]: ln for ln in text.splitlines() if ln.startswith("  ")}
    assert set(lines) == {"speed", "count", "robots", "on", "name", "use_sim_time"}
    assert "double" in lines["speed"] and "0.5" in lines["speed"] and "[m/s]" in lines["speed"]
    assert "forward speed" in lines["speed"]
    assert "string[]" in lines["robots"] and "[agent_0]" in lines["robots"]
    assert "[s]" in lines["on"] and "a comment-documented field" in lines["on"]
    assert text.startswith("usage: my-node") and "My node does things." in text


def test_help_texts_fall_back_to_the_docstring_attributes():
    docs = {d.name: d for d in describe(_Doc)}
    assert docs["gain"].help == "m/s per rad; how hard to steer."
    assert docs["other"].help == "plain." and docs["other"].type == "int"


@pytest.mark.parametrize(("argv", "expected"), [
    (["prog", "--help"], True), (["prog", "-h"], True), (["prog"], False),
    (["prog", "--ros-args", "-p", "x:=--help"], False),
])
def test_help_is_asked_before_ros_args_only(argv, expected):
    assert wants_help(argv) is expected


@pytest.mark.parametrize(("values", "field"), [
    ({"count": "abc"}, "count"),          # -p count:=abc
    ({"count": 1000.5}, "count"),         # -p count:=1000.5
    ({"robots": "agent_0"}, "robots"),    # -p robots:=agent_0 (not a list)
    ({"bogus": 1}, "bogus"),              # unknown, like an unknown key in a file
    ({"on": 1}, "on"),
    ({"speed": float("nan")}, "speed"),
])
def test_bad_overrides_name_the_field(values, field):
    with pytest.raises(ParameterError) as e:
        check_overrides(_Cfg, values)
    assert e.value.field.split("[")[0] == field


def test_overrides_accept_ros_parameters_and_ints_for_floats():
    got = check_overrides(_Cfg, {"speed": 1, "use_sim_time": True,
                                 "qos_overrides./tf.publisher.depth": 5})
    assert got == {"speed": 1.0} and isinstance(got["speed"], float)


def test_unknown_override_suggests_the_closest_name():
    with pytest.raises(ParameterError, match="did you mean 'speed'"):
        check_overrides(_Cfg, {"sped": 1.0})
