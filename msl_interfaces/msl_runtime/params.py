"""Typed node parameters: declared in one place, mirrored in a shipped YAML.

A node describes its parameters as a frozen dataclass whose fields carry the
defaults. :func:`declare` declares every field on an rclpy node and
:func:`read` turns the values back into the dataclass, so the dataclass is the
single place where names, types and defaults live; ``config/<node>.yaml``
mirrors the defaults for users (a unit test checks the mirror).

This module imports no rclpy at module level; ``declare`` / ``read`` take the
node object.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, TypeVar

import yaml

from msl_runtime.errors import ParameterError

T = TypeVar("T")


def _field_types(cls: type) -> dict[str, type]:
    import typing

    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


def declare(node: Any, cls: type[T]) -> None:
    """Declare every field of the dataclass ``cls`` as a parameter of ``node``."""
    for f in dataclasses.fields(cls):
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        if isinstance(default, tuple):
            default = list(default)
        node.declare_parameter(f.name, default)


def read(node: Any, cls: type[T]) -> T:
    """Read the parameters declared by :func:`declare` back into a ``cls`` instance.

    Raises:
        ParameterError: a value has the wrong type or is not finite.
    """
    values = {f.name: node.get_parameter(f.name).value for f in dataclasses.fields(cls)}
    return from_mapping(cls, values, origin="parameters")


def from_mapping(cls: type[T], values: dict[str, Any], origin: str | None = None) -> T:
    """Build ``cls`` from a plain mapping, checking names and types.

    Raises:
        ParameterError: unknown key, wrong type, NaN / infinity.
    """
    types = _field_types(cls)
    kwargs: dict[str, Any] = {}
    for key, value in values.items():
        if key not in types:
            raise ParameterError(key, "unknown parameter", origin)
        kwargs[key] = _coerce(key, types[key], value, origin)
    obj = cls(**kwargs)
    validate = getattr(obj, "validate", None)
    if callable(validate):
        validate()
    return obj


def _coerce(key: str, typ: Any, value: Any, origin: str | None) -> Any:
    origin_t = getattr(typ, "__origin__", None)
    if typ is bool:
        if not isinstance(value, bool):
            raise ParameterError(key, f"expected a boolean, got {value!r}", origin)
        return value
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(key, f"expected an integer, got {value!r}", origin)
        return value
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(key, f"expected a number, got {value!r}", origin)
        if not math.isfinite(value):
            raise ParameterError(key, "must be finite", origin)
        return float(value)
    if typ is str:
        if not isinstance(value, str):
            raise ParameterError(key, f"expected a string, got {value!r}", origin)
        return value
    if origin_t in (tuple, list):
        (inner,) = {a for a in typ.__args__ if a is not Ellipsis}
        if not isinstance(value, list | tuple):
            raise ParameterError(key, f"expected a list, got {value!r}", origin)
        return tuple(_coerce(f"{key}[{i}]", inner, v, origin) for i, v in enumerate(value))
    return value


def yaml_defaults(cls: type, node_name: str) -> dict[str, Any]:
    """The defaults of ``cls`` as a ROS parameter-file mapping ``{node: {ros__parameters}}``."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        out[f.name] = list(default) if isinstance(default, tuple) else default
    return {node_name: {"ros__parameters": out}}


def load_param_file(path: str | Path, cls: type[T], node_name: str) -> T:
    """Validate a ROS parameter YAML file for ``node_name`` against ``cls``.

    Accepts ``{node_name: {ros__parameters: {...}}}`` or ``{"/**": {...}}``.

    Raises:
        ParameterError: unreadable file, unknown key, wrong type.
    """
    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ParameterError("<file>", f"cannot read parameter file: {exc}", str(p)) from exc
    if not isinstance(data, dict):
        raise ParameterError("<file>", "expected a mapping", str(p))
    merged: dict[str, Any] = {}
    for key in ("/**", node_name, f"/{node_name}"):
        section = data.get(key)
        if section is None:
            continue
        params = section.get("ros__parameters") if isinstance(section, dict) else None
        if not isinstance(params, dict):
            raise ParameterError(f"{key}.ros__parameters", "expected a mapping", str(p))
        merged.update(params)
    merged.pop("use_sim_time", None)
    return from_mapping(cls, merged, origin=str(p))


def param_files(argv: list[str]) -> list[str]:
    """Paths given with ``--params-file`` after ``--ros-args`` in ``argv``."""
    if "--ros-args" not in argv:
        return []
    rest = argv[argv.index("--ros-args") + 1:]
    return [rest[i + 1] for i, a in enumerate(rest[:-1]) if a == "--params-file"]


def check_param_files(argv: list[str], cls: type, node_name: str) -> None:
    """Validate every ``--params-file`` in ``argv`` against ``cls`` before a node starts.

    rclpy silently ignores unknown keys in a parameter file; this makes them (and
    wrong types) an error naming the field.

    Raises:
        ParameterError: the first problem found.
    """
    for path in param_files(argv):
        load_param_file(path, cls, node_name)
