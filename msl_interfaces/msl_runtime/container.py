"""A node container: several nodes in one process on one executor (like an rclcpp
component container), for ``msl-container`` and ``msl-mission --single-process``.

The nodes are named by ``package.module:Class`` (loaded with importlib, so the
container depends on no node package) with their own ``--ros-args`` (namespace
remap, ``-p`` parameters), given in a YAML file::

    nodes:
      - class: msl_localization.localization_node:LocalizationNode
        args: [--ros-args, -p, "robots:=[agent_0, mdp_agent]", -p, use_sim_time:=true]
      - class: msl_planner.mdp_agent_node:MdpAgentNode
        args: [--ros-args, -r, __ns:=/mdp_agent, -p, use_sim_time:=true]

A node class takes keyword arguments for ``rclpy.node.Node`` (``cli_args``,
``use_global_arguments``). One executor (``MSL_EXECUTOR``: single or events)
spins them all; SIGINT/SIGTERM end it cleanly. Bad input (file, class, node
parameters) exits 2 naming it.
"""

from __future__ import annotations

import importlib
import signal
import sys
from pathlib import Path
from typing import Any

from msl_runtime.errors import EXIT_INVALID_INPUT, ConfigError


def load_spec(path: str | Path) -> list[tuple[str, list[str]]]:
    """``[(class path, args), ...]`` of a container file (see the module docstring).

    Raises:
        ConfigError: unreadable file, missing ``nodes``, a bad entry.
    """
    import yaml

    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError("container", f"cannot read {path}: {exc}") from None
    nodes = data.get("nodes") if isinstance(data, dict) else None
    if not isinstance(nodes, list) or not nodes:
        raise ConfigError("nodes", "expected a non-empty list of {class, args}")
    out = []
    for i, entry in enumerate(nodes):
        cls = entry.get("class") if isinstance(entry, dict) else None
        args = entry.get("args", []) if isinstance(entry, dict) else None
        if not isinstance(cls, str) or ":" not in cls:
            raise ConfigError(f"nodes[{i}].class", "expected 'package.module:Class'")
        if not isinstance(args, list) or not all(isinstance(a, str) for a in args):
            raise ConfigError(f"nodes[{i}].args", "expected a list of strings")
        out.append((cls, list(args)))
    return out


def node_class(path: str) -> type:
    """The class named ``package.module:Class``.

    Raises:
        ConfigError: the module or class does not exist.
    """
    mod, _, name = path.partition(":")
    try:
        return getattr(importlib.import_module(mod), name)
    except (ImportError, AttributeError) as exc:
        raise ConfigError("class", f"cannot load {path!r}: {exc}") from None


def run(spec: list[tuple[str, list[str]]], ros_args: list[str] | None = None) -> int:
    """Create every node of ``spec``, spin them on one executor; returns the exit code."""
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException

    from msl_runtime.ros_common import make_executor

    def _term(_sig: int, _frame: object) -> None:
        raise KeyboardInterrupt

    rclpy.init(args=ros_args)
    signal.signal(signal.SIGTERM, _term)
    nodes: list[Any] = []
    code = 0
    try:
        ex = make_executor()
        for cls_path, args in spec:
            node = node_class(cls_path)(cli_args=args, use_global_arguments=False)
            nodes.append(node)
            ex.add_node(node)
        ex.spin()
    except (ConfigError, ParameterException) as exc:
        print(f"msl-container: {exc}", file=sys.stderr)
        code = EXIT_INVALID_INPUT
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def main(argv: list[str] | None = None) -> int:
    """Entry point ``msl-container FILE [--ros-args ...]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: msl-container FILE [--ros-args ...]\n\n" + (__doc__ or ""),
              file=sys.stdout if argv else sys.stderr)
        return 0 if argv else EXIT_INVALID_INPUT
    try:
        spec = load_spec(argv[0])
    except ConfigError as exc:
        print(f"msl-container: {exc}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    return run(spec, ["msl-container", *argv[1:]])
