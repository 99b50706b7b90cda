"""Typed node parameters: declared in one place, mirrored in a shipped YAML.

A node describes its parameters as a frozen dataclass whose fields carry the
defaults, help texts and units (:func:`param`). :func:`declare` declares every
field on an rclpy node and :func:`read` turns the values back into the
dataclass, so the dataclass is the single place where names, types, defaults
and units live; ``config/<node>.yaml`` mirrors the defaults for users (a unit
test checks the mirror) and ``<node> --help`` prints them (:func:`help_text`).

One rule for every way a parameter reaches a node (``-p name:=value`` on the
command line or a ``--params-file``): an unknown name, a value of the wrong
type or a value out of range is a :class:`~msl_runtime.errors.ParameterError`
naming the field (the node runner turns it into exit code 2). An integer is
accepted for a float parameter (``-p speed:=1``); a float never for an integer.

This module imports no rclpy at module level; ``declare`` / ``read`` take the
node object.
"""

from __future__ import annotations

import dataclasses
import inspect
import io
import math
import tokenize
from pathlib import Path
from typing import Any, NamedTuple, TypeVar

import yaml

from msl_runtime.errors import ParameterError

T = TypeVar("T")

#: Parameters every rclpy node accepts besides its own (``qos_overrides.*`` too).
ROS_PARAMETERS = ("use_sim_time", "start_type_description_service")


def param(default: Any, help: str, unit: str = "") -> Any:
    """A dataclass field with its help text and unit (shown by ``--help``).

    ``speed: float = param(0.5, "forward speed", "m/s")``. ``unit`` is the SI
    unit of the value ("" for counts, names and flags).
    """
    return dataclasses.field(default=default, metadata={"help": help, "unit": unit})


class ParamDoc(NamedTuple):
    """One parameter as ``--help`` shows it."""

    name: str
    type: str  # ROS type: bool, int, float, string, string[], float[] ...
    default: Any
    unit: str
    help: str


def _field_types(cls: type) -> dict[str, type]:
    import typing

    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


def _default(f: dataclasses.Field) -> Any:
    return f.default if f.default is not dataclasses.MISSING else f.default_factory()


def check_overrides(cls: type, values: dict[str, Any], origin: str | None = None) -> dict[str, Any]:
    """Check parameter overrides (``-p`` / files) against ``cls``; returns them coerced.

    Names in :data:`ROS_PARAMETERS` and ``qos_overrides.*`` pass through.

    Raises:
        ParameterError: unknown name or wrong type, naming the field.
    """
    types = _field_types(cls)
    out: dict[str, Any] = {}
    for key, value in values.items():
        if key in ROS_PARAMETERS or key.startswith("qos_overrides."):
            continue
        if key not in types:
            raise ParameterError(key, f"unknown parameter{_suggest(key, types)}", origin)
        out[key] = _coerce(key, types[key], value, origin)
    return out


def _suggest(key: str, names: Any) -> str:
    import difflib

    close = difflib.get_close_matches(key, list(names), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def declare(node: Any, cls: type[T]) -> None:
    """Declare every field of the dataclass ``cls`` as a parameter of ``node``.

    The node's overrides (``-p`` and parameter files, as rcl parsed them) are
    checked first with :func:`check_overrides`, so an unknown name or a value
    of the wrong type raises :class:`ParameterError` instead of an rclpy
    exception; an integer given for a float parameter is declared as a float.
    """
    # rclpy keeps the parsed overrides of this node here (no public accessor).
    given = {n: p.value for n, p in getattr(node, "_parameter_overrides", {}).items()}
    coerced = check_overrides(cls, given, origin="--ros-args")
    for f in dataclasses.fields(cls):
        value = coerced.get(f.name, _default(f))
        if isinstance(value, tuple):
            value = list(value)
        node.declare_parameter(f.name, value, ignore_override=True)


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
        default = _default(f)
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
    for key in (*ROS_PARAMETERS, "qos_overrides"):  # every rclpy node's own (ros2 param dump)
        merged.pop(key, None)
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


# ---------------------------------------------------------------------- --help

_ROS_TYPES = {bool: "bool", int: "int", float: "double", str: "string"}


def _ros_type(typ: Any) -> str:
    if getattr(typ, "__origin__", None) in (tuple, list):
        (inner,) = {a for a in typ.__args__ if a is not Ellipsis}
        return _ROS_TYPES.get(inner, str(inner)) + "[]"
    return _ROS_TYPES.get(typ, getattr(typ, "__name__", str(typ)))


def _field_comments(cls: type) -> dict[str, str]:
    """Trailing ``# comment`` of each field line of ``cls``'s source ({} if unavailable).

    The fallback for fields declared without :func:`param`; a comment starting
    with ``[unit]`` gives the unit.
    """
    try:
        src = inspect.getsource(cls)
    except (OSError, TypeError):
        return {}
    out: dict[str, str] = {}
    line_tokens: list[tokenize.TokenInfo] = []
    try:
        for tok in tokenize.generate_tokens(io.StringIO(src).readline):
            if tok.type in (tokenize.NEWLINE, tokenize.NL):
                line_tokens = []
                continue
            if tok.type == tokenize.COMMENT and len(line_tokens) >= 2:
                first, second = line_tokens[0], line_tokens[1]
                if first.type == tokenize.NAME and second.string == ":" and first.start[1] > 0:
                    out.setdefault(first.string, tok.string.lstrip("#").strip())
            if tok.type not in (tokenize.INDENT, tokenize.DEDENT):
                line_tokens.append(tok)
    except (tokenize.TokenError, IndentationError):
        pass
    return out


def _docstring_attributes(cls: type) -> dict[str, str]:
    """The ``Attributes:`` section of ``cls``'s (Google-style) docstring, name -> text."""
    lines = inspect.cleandoc(cls.__doc__ or "").splitlines()
    out: dict[str, str] = {}
    if "Attributes:" not in (ln.strip() for ln in lines):
        return out
    start = [ln.strip() for ln in lines].index("Attributes:") + 1
    indent, name = None, None
    for ln in lines[start:]:
        if not ln.strip():
            continue
        lead = len(ln) - len(ln.lstrip())
        if indent is None:
            indent = lead
        if lead < indent:
            break
        head, sep, rest = ln.strip().partition(":")
        if lead == indent and sep and head.isidentifier():
            name = head
            out[name] = rest.strip()
        elif name is not None:
            out[name] += " " + ln.strip()
    return out


def describe(cls: type) -> list[ParamDoc]:
    """Name, ROS type, default, unit and help text of every field of ``cls``.

    Help and unit come from the field's :func:`param` metadata, else from the
    field's trailing comment in the source (``# [unit] text`` or ``# text``),
    else from the ``Attributes:`` section of the class docstring.
    """
    types = _field_types(cls)
    comments: dict[str, str] | None = None
    docs = []
    for f in dataclasses.fields(cls):
        text, unit = f.metadata.get("help", ""), f.metadata.get("unit", "")
        if not text:
            if comments is None:
                comments = {**_docstring_attributes(cls), **_field_comments(cls)}
            text = comments.get(f.name, "")
            if text.startswith("[") and "]" in text:
                unit, text = text[1:text.index("]")], text[text.index("]") + 1:].strip()
        docs.append(ParamDoc(f.name, _ros_type(types[f.name]), _default(f), unit, text))
    return docs


def _fmt_default(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, tuple | list):
        return "[" + ", ".join(_fmt_default(x) for x in v) + "]"
    if isinstance(v, str):
        return repr(v) if v == "" or " " in v else v
    return str(v)


def help_text(cls: type, prog: str, node_name: str, description: str = "") -> str:
    """The ``--help`` text of a node: usage, description and its parameters.

    One line per parameter: name, ROS type, default, unit and help text.
    """
    import textwrap

    docs = describe(cls)
    rows = [(d.name, d.type, _fmt_default(d.default), f"[{d.unit}]" if d.unit else "", d.help)
            for d in docs]
    rows.append(("use_sim_time", "bool", "false", "", "take time from /clock (every ROS node)"))
    w = [max(len(r[i]) for r in rows) for i in range(4)]
    w[2] = min(w[2], 28)
    lines = [f"usage: {prog} [-h] [--ros-args [-r __ns:=/NS] [-p NAME:=VALUE ...] "
             "[--params-file FILE ...]]", ""]
    if description.strip():
        lines += [textwrap.dedent(description).strip(), ""]
    lines.append(f"parameters of node '{node_name}' (-p NAME:=VALUE or a --params-file with "
                 f"'{node_name}: {{ros__parameters: {{...}}}}'):")
    for name, typ, default, unit, text in rows:
        head = f"  {name:<{w[0]}}  {typ:<{w[1]}}  {default:<{w[2]}}  {unit:<{w[3]}}"
        lines.append(f"{head}  {text}".rstrip())
    lines += ["", "Invalid parameters (unknown name, wrong type, out of range) exit with code 2 "
              "naming the field; SIGINT / SIGTERM end the node cleanly (exit code 0)."]
    return "\n".join(lines)


def wants_help(argv: list[str]) -> bool:
    """True when ``-h`` / ``--help`` comes before ``--ros-args`` in ``argv`` (argv[0] = prog)."""
    own = argv[1:argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    return "-h" in own or "--help" in own
