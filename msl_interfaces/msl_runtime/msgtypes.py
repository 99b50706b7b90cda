"""Message types by name and messages as YAML, for any type the workspace has (no rclpy).

:func:`import_message_type` resolves ``pkg/msg/Type`` at run time (what
discovery reports), so tools work on every interface package installed --
the stack's own, ``tf2_msgs``, the common messages. :func:`to_plain` /
:func:`to_yaml` print a message the way ``ros2 topic echo`` does
(``rosidl_runtime_py.message_to_yaml``, which has no wheel): fields in
definition order, nested messages as mappings, arrays as lists truncated
after ``truncate_length`` items with a ``'...'`` marker.
"""

from __future__ import annotations

import array
import importlib
import sys
from typing import Any

import yaml


def import_message_type(type_name: str) -> Any:
    """The Python class of ``pkg/msg/Type`` (or ``pkg/srv/Type_Event``, ``pkg/Type``).

    Raises:
        ImportError: unknown package or type, or a malformed name.
    """
    parts = type_name.split("/")
    if len(parts) == 2:  # pkg/Type (ROS 1 style, some tools)
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ImportError(f"invalid type name {type_name!r} (expected pkg/msg/Type)")
    module = importlib.import_module(".".join(parts[:-1]))
    try:
        return getattr(module, parts[-1])
    except AttributeError:
        raise ImportError(f"no type {parts[-1]!r} in {'.'.join(parts[:-1])}") from None


def is_message(value: object) -> bool:
    """True for an instance of a generated ROS message class."""
    return hasattr(type(value), "get_fields_and_field_types")


def to_plain(msg: Any, truncate_length: int | None = 128, no_arr: bool = False,
             no_str: bool = False) -> Any:
    """A message as nested dicts / lists / scalars, in field order (``ros2 topic echo``).

    Arrays longer than ``truncate_length`` (None: never) keep that many items
    and end with ``'...'``; ``no_arr`` / ``no_str`` replace arrays / strings by
    ``'<array type: ...>'`` / ``'<string length: N>'`` as rosidl_runtime_py does.
    """
    if not is_message(msg):
        return _plain_value(msg, "", truncate_length, no_arr, no_str)
    out = {}
    for name, typ in msg.get_fields_and_field_types().items():
        out[name] = _plain_value(getattr(msg, name), typ, truncate_length, no_arr, no_str)
    return out


def _plain_value(v: Any, typ: str, truncate_length: int | None, no_arr: bool,
                 no_str: bool) -> Any:
    if is_message(v):
        return to_plain(v, truncate_length, no_arr, no_str)
    if isinstance(v, str):
        return f"<string length: <{len(v)}>>" if no_str else v
    if isinstance(v, bytes) and typ in ("octet", "byte"):
        return v[0] if len(v) == 1 else list(v)
    if isinstance(v, array.array | list | tuple | bytes) or type(v).__module__ == "numpy":
        if hasattr(v, "tolist") and not isinstance(v, list | tuple):
            v = v.tolist()
        if no_arr:
            return f"<array type: {typ}, length: {len(v)}>"
        items = list(v)
        cut = truncate_length is not None and len(items) > truncate_length
        items = items[:truncate_length] if cut else items
        plain = [_plain_value(x, "", truncate_length, no_arr, no_str) for x in items]
        return [*plain, "..."] if cut else plain
    if hasattr(v, "item"):  # numpy scalar
        return v.item()
    return v


def field_path(msg: Any, path: str) -> Any:
    """The value at a dotted field path (``pose.pose.position``, ``transforms[0].header``).

    Raises:
        KeyError: a field that does not exist (named in the message).
    """
    value = msg
    for part in (p for p in path.strip(".").split(".") if p):
        name, _, idx = part.partition("[")
        try:
            value = getattr(value, name) if name else value
            if idx:
                value = value[int(idx.rstrip("]"))]
        except (AttributeError, IndexError, ValueError):
            raise KeyError(f"no field {part!r} in {path!r}") from None
    return value


class _Dumper(yaml.SafeDumper):
    """Block style with indented sequences, like ros2 topic echo."""


def _repr_tuple(dumper: yaml.SafeDumper, data: tuple) -> Any:
    return dumper.represent_list(list(data))


_Dumper.add_representer(tuple, _repr_tuple)


def to_yaml(value: Any, flow_style: bool = False) -> str:
    """YAML text of a :func:`to_plain` value (or any plain value)."""
    return yaml.dump(value, Dumper=_Dumper, allow_unicode=True, width=sys.maxsize,
                     default_flow_style=flow_style, sort_keys=False)


def message_yaml(msg: Any, truncate_length: int | None = 128, no_arr: bool = False,
                 no_str: bool = False, flow_style: bool = False) -> str:
    """``ros2 topic echo``'s text of one message (without the ``---`` separator)."""
    return to_yaml(to_plain(msg, truncate_length, no_arr, no_str), flow_style)
