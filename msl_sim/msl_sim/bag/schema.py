"""Message definitions for MCAP schemas, concatenated the way rosbag2 does (no rclpy).

rosbag2 (``rosbag2_cpp::LocalMessageDefinitionSource``) stores, per message
type, one schema with encoding ``ros2msg`` whose data is:

* the type's ``.msg`` file verbatim (comments and blank lines kept), then
* for every dependency not seen before, depth first, the dependencies of one
  file in sorted order: ``"\\n"``, a line of 80 ``=``, ``MSG: <dep>`` (the
  dependency exactly as written in the field, ``pkg/Type``, with the package
  of the referring file prepended when the field gives none), and that
  file's text (recursively).

Field types are found with rosbag2's regular expression (the first word of a
line, minus array brackets, that is not a primitive type). If any ``.msg``
file is missing, rosbag2 falls back to ``ros2idl``: the same concatenation of
``.idl`` files, each preceded by the delimiter with ``IDL: pkg/msg/Type``
(the root too), dependencies taken from ``#include`` lines. Both are done
here, so schemas written by this module are byte-identical to rosbag2's.

Definitions are looked up as ``<prefix>/share/<pkg>/<msg|srv|action>/<Type>.msg``
for the first ``AMENT_PREFIX_PATH`` entry that registers the package (as
``ament_index_cpp::get_package_share_directory``).
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from msl_sim.bag.errors import DefinitionNotFoundError

DELIMITER = "=" * 80 + "\n"

# rosbag2: R"((?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+)" (ECMAScript, no multiline:
# ``^`` is the start of the text only, exactly like Python's ``re`` without MULTILINE).
MSG_FIELD_TYPE_RE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
IDL_INCLUDE_RE = re.compile(r"(?:^|\n)#include\s+(?:\"|<)([a-zA-Z0-9_/]+)\.idl(?:\"|>)")
PRIMITIVE_TYPES = frozenset(
    {
        "bool", "byte", "char", "float32", "float64", "int8", "uint8",
        "int16", "uint16", "int32", "uint32", "int64", "uint64", "string",
    }
)  # fmt: skip
MAX_RECURSION_DEPTH = 50  # ROSBAG2_CPP_LOCAL_MESSAGE_DEFINITION_SOURCE_MAX_RECURSION_DEPTH

_ROS_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_NO_NS_RE = re.compile(rf"^({_ROS_NAME})/({_ROS_NAME})$")
_WITH_NS_RE = re.compile(rf"^({_ROS_NAME})/({_ROS_NAME})/({_ROS_NAME})$")


@dataclass(frozen=True)
class MessageDefinition:
    """A complete message definition as stored in an MCAP schema record."""

    type_name: str  # "pkg/msg/Type"
    encoding: str  # "ros2msg" | "ros2idl" | "" (definition not found)
    text: str

    @property
    def data(self) -> bytes:
        """Schema data (UTF-8)."""
        return self.text.encode("utf-8")


def ament_prefixes(env: dict[str, str] | None = None) -> list[Path]:
    """Entries of ``AMENT_PREFIX_PATH`` in order."""
    value = (env if env is not None else os.environ).get("AMENT_PREFIX_PATH", "")
    return [Path(p) for p in value.split(os.pathsep) if p]


def package_share(package: str, prefixes: Sequence[Path]) -> Path | None:
    """``share/<package>`` of the first prefix that registers ``package`` in its ament index.

    Falls back to the first prefix that merely has ``share/<package>``.
    """
    for prefix in prefixes:
        if (prefix / "share/ament_index/resource_index/packages" / package).exists():
            return prefix / "share" / package
    for prefix in prefixes:
        if (prefix / "share" / package).is_dir():
            return prefix / "share" / package
    return None


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``pkg/Type`` or ``pkg/msg/Type`` → ``(pkg, interface kind, Type)``."""
    m = _NO_NS_RE.match(type_name)
    if m:
        return m.group(1), "msg", m.group(2)
    m = _WITH_NS_RE.match(type_name)
    if m:
        return m.group(1), m.group(2), m.group(3)
    raise ValueError(f"invalid message type name: {type_name!r}")


def parse_msg_dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types of a ``.msg`` text, sorted (rosbag2's rule).

    A type without a package (``Point``) belongs to ``package``.
    """
    deps: set[str] = set()
    for m in MSG_FIELD_TYPE_RE.finditer(text):
        t = m.group(1)
        if t in PRIMITIVE_TYPES:
            continue
        deps.add(t if "/" in t else f"{package}/{t}")
    return sorted(deps)


def parse_idl_dependencies(text: str) -> list[str]:
    """``#include``-d types of an ``.idl`` text (``pkg/msg/Type``), sorted."""
    return sorted({m.group(1) for m in IDL_INCLUDE_RE.finditer(text)})


class DefinitionSource:
    """Finds and concatenates message definitions; caches file contents.

    ``prefixes`` defaults to ``AMENT_PREFIX_PATH``.
    """

    def __init__(self, prefixes: Sequence[Path] | None = None) -> None:
        self.prefixes = list(prefixes) if prefixes is not None else ament_prefixes()
        self._files: dict[tuple[str, str], tuple[str, list[str]]] = {}
        self._full: dict[str, MessageDefinition] = {}

    def _load(self, type_name: str, fmt: str) -> tuple[str, list[str]]:
        key = (type_name, fmt)
        if key in self._files:
            return self._files[key]
        pkg, kind, name = split_type_name(type_name)
        share = package_share(pkg, self.prefixes)
        path = share / kind / f"{name}.{fmt}" if share else None
        if path is None or not path.is_file():
            raise DefinitionNotFoundError(type_name)
        text = path.read_bytes().decode("utf-8")
        deps = parse_msg_dependencies(text, pkg) if fmt == "msg" else parse_idl_dependencies(text)
        self._files[key] = (text, deps)
        return text, deps

    def _concatenate(self, root: str, fmt: str) -> str:
        seen: set[str] = set()
        tag = "MSG: " if fmt == "msg" else "IDL: "

        def append(type_name: str, depth: int) -> str:
            if depth <= 0:
                raise RecursionError(f"max recursion depth resolving definition of {root}")
            text, deps = self._load(type_name, fmt)
            out = [text]
            for dep in deps:
                if dep not in seen:
                    seen.add(dep)
                    out.append("\n" + DELIMITER + tag + dep + "\n")
                    out.append(append(dep, depth - 1))
            return "".join(out)

        body = append(root, MAX_RECURSION_DEPTH)
        if fmt == "idl":
            body = DELIMITER + tag + root + "\n" + body
        return body

    def full_text(self, type_name: str) -> MessageDefinition:
        """The complete definition of ``type_name`` (``pkg/msg/Type``), as rosbag2 writes it.

        ``ros2msg`` when every ``.msg`` file is found, else ``ros2idl``; if
        neither works (or the name is not understood) an empty definition
        with encoding ``""``, like rosbag2's ``unknown`` (MCAP requires an
        empty encoding for an empty schema).
        """
        if type_name in self._full:
            return self._full[type_name]
        try:
            result = MessageDefinition(type_name, "ros2msg", self._concatenate(type_name, "msg"))
        except DefinitionNotFoundError:
            try:
                result = MessageDefinition(
                    type_name, "ros2idl", self._concatenate(type_name, "idl")
                )
            except (DefinitionNotFoundError, ValueError):
                result = MessageDefinition(type_name, "", "")
        except ValueError:
            result = MessageDefinition(type_name, "", "")
        self._full[type_name] = result
        return result

    def type_hash(self, type_name: str) -> str:
        """RIHS01 type hash from the generated ``<Type>.json`` (``""`` if not found)."""
        import json

        try:
            pkg, kind, name = split_type_name(type_name)
        except ValueError:
            return ""
        share = package_share(pkg, self.prefixes)
        if share is None:
            return ""
        path = share / kind / f"{name}.json"
        try:
            hashes = json.loads(path.read_text())["type_hashes"]
        except (OSError, ValueError, KeyError):
            return ""
        full = f"{pkg}/{kind}/{name}"
        for entry in hashes:
            if entry.get("type_name") == full:
                return str(entry.get("hash_string", ""))
        return ""


def split_definitions(text: str) -> list[tuple[str, str]]:
    """Split a ``ros2msg`` schema into ``[(type_name, text), ...]`` (root first, name ``""``).

    Inverse of the concatenation; each text is what was between delimiters
    (the trailing ``"\\n"`` added before each delimiter is removed).
    """
    parts = text.split("\n" + DELIMITER)
    out = [("", parts[0])]
    for part in parts[1:]:
        header, _, body = part.partition("\n")
        if header.startswith("MSG: "):
            header = header[5:]
        out.append((header.strip(), body))
    return out
