"""msl-container input checks (msl_runtime.container), no ROS graph."""

from __future__ import annotations

from pathlib import Path

import pytest

from msl_runtime.container import load_spec, main, node_class
from msl_runtime.errors import ConfigError


def test_spec_file_lists_classes_with_their_arguments(tmp_path: Path) -> None:
    f = tmp_path / "c.yaml"
    f.write_text("nodes:\n  - class: msl_runtime.container:load_spec\n"
                 "    args: [--ros-args, -r, '__ns:=/agent_0']\n  - class: a.b:C\n")
    assert load_spec(f) == [("msl_runtime.container:load_spec",
                             ["--ros-args", "-r", "__ns:=/agent_0"]), ("a.b:C", [])]
    assert node_class("msl_runtime.container:load_spec") is load_spec


@pytest.mark.parametrize(("text", "field"), [
    ("nodes: []\n", "nodes"), ("{}\n", "nodes"), ("nodes:\n  - class: nocolon\n", "nodes[0].class"),
    ("nodes:\n  - class: a:B\n    args: [1]\n", "nodes[0].args")])
def test_bad_spec_names_the_field(tmp_path: Path, text: str, field: str) -> None:
    f = tmp_path / "c.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_spec(f)
    assert err.value.field == field


def test_unknown_class_and_bad_file_exit_2(tmp_path: Path, capsys) -> None:
    with pytest.raises(ConfigError):
        node_class("msl_runtime.container:NoSuchNode")
    assert main([str(tmp_path / "missing.yaml")]) == 2
    assert "cannot read" in capsys.readouterr().err
    assert main([]) == 2
