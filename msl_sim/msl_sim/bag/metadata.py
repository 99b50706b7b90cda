"""rosbag2 ``metadata.yaml`` (bag format version 9, as ``ros2 bag`` writes it in Jazzy).

Layout (``rosbag2_storage::BagMetadata``)::

    rosbag2_bagfile_information:
      version: 9
      storage_identifier: mcap
      duration: {nanoseconds: N}
      starting_time: {nanoseconds_since_epoch: N}
      message_count: N
      topics_with_message_count:
        - topic_metadata:
            name: /map
            type: nav_msgs/msg/OccupancyGrid
            serialization_format: cdr
            offered_qos_profiles: [ {history, depth, reliability, ...}, ... ]
            type_description_hash: RIHS01_...
          message_count: N
      compression_format: ""
      compression_mode: ""
      relative_file_paths: [bag_0.mcap]
      files:
        - {path: bag_0.mcap, starting_time: ..., duration: ..., message_count: N}
      custom_data: ~
      ros_distro: jazzy

Times are log (receive) times in nanoseconds. Reading accepts versions 4-9
(QoS profiles as a YAML string before version 9).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from msl_sim.bag.errors import BagError
from msl_sim.bag.qos_yaml import QosProfileData, load_profiles, profiles_to_data

METADATA_FILE = "metadata.yaml"
BAG_VERSION = 9
STORAGE_ID = "mcap"

_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@dataclass
class TopicInfo:
    """One recorded topic (one MCAP channel)."""

    name: str
    type: str
    offered_qos_profiles: list[QosProfileData] = field(default_factory=list)
    serialization_format: str = "cdr"
    type_description_hash: str = ""
    message_count: int = 0


@dataclass
class FileInfo:
    """One storage file of a bag."""

    path: str
    starting_time_ns: int
    duration_ns: int
    message_count: int


@dataclass
class BagMetadata:
    """Contents of ``metadata.yaml``."""

    topics: list[TopicInfo]
    files: list[FileInfo]
    starting_time_ns: int
    duration_ns: int
    message_count: int
    version: int = BAG_VERSION
    storage_identifier: str = STORAGE_ID
    compression_format: str = ""
    compression_mode: str = ""
    custom_data: dict[str, str] | None = None
    ros_distro: str = field(default_factory=lambda: os.environ.get("ROS_DISTRO", "jazzy"))

    @property
    def relative_file_paths(self) -> list[str]:
        """File names relative to the bag directory."""
        return [f.path for f in self.files]

    @property
    def end_time_ns(self) -> int:
        """Log time of the last message, ns."""
        return self.starting_time_ns + self.duration_ns

    def to_dict(self) -> dict[str, Any]:
        """The inner mapping (``rosbag2_bagfile_information``'s value)."""
        return {
            "version": self.version,
            "storage_identifier": self.storage_identifier,
            "duration": {"nanoseconds": int(self.duration_ns)},
            "starting_time": {"nanoseconds_since_epoch": int(self.starting_time_ns)},
            "message_count": int(self.message_count),
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.type,
                        "serialization_format": t.serialization_format,
                        "offered_qos_profiles": profiles_to_data(t.offered_qos_profiles),
                        "type_description_hash": t.type_description_hash,
                    },
                    "message_count": int(t.message_count),
                }
                for t in self.topics
            ],
            "compression_format": self.compression_format,
            "compression_mode": self.compression_mode,
            "relative_file_paths": self.relative_file_paths,
            "files": [
                {
                    "path": f.path,
                    "starting_time": {"nanoseconds_since_epoch": int(f.starting_time_ns)},
                    "duration": {"nanoseconds": int(f.duration_ns)},
                    "message_count": int(f.message_count),
                }
                for f in self.files
            ],
            "custom_data": self.custom_data or None,
            "ros_distro": self.ros_distro,
        }


class _IndentDumper(yaml.SafeDumper):
    """Indents block sequences inside mappings, like yaml-cpp (and ``ros2 bag``)."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        super().increase_indent(flow, False)


def dump_yaml(data: Any) -> str:
    """YAML text in rosbag2's block style (key order kept)."""
    return yaml.dump(data, Dumper=_IndentDumper, sort_keys=False, default_flow_style=False)


def metadata_yaml(meta: BagMetadata) -> str:
    """The text of ``metadata.yaml``."""
    return dump_yaml({"rosbag2_bagfile_information": meta.to_dict()})


def serialized_metadata(meta: BagMetadata) -> str:
    """The ``serialized_metadata`` value rosbag2 stores in the MCAP ``rosbag2`` metadata record."""
    return dump_yaml(meta.to_dict())


def write_metadata(bag_dir: Path, meta: BagMetadata) -> Path:
    """Write ``metadata.yaml`` atomically (temporary file + rename); returns its path."""
    path = Path(bag_dir) / METADATA_FILE
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(metadata_yaml(meta), encoding="utf-8")
    os.replace(tmp, path)
    return path


def _get(d: dict[str, Any], key: str, where: str) -> Any:
    if not isinstance(d, dict) or key not in d:
        raise BagError(f"{where}: missing key {key!r}")
    return d[key]


def parse_metadata(data: dict[str, Any], origin: str = METADATA_FILE) -> BagMetadata:
    """Parse the inner mapping (or the whole document) of a ``metadata.yaml``."""
    if isinstance(data, dict) and "rosbag2_bagfile_information" in data:
        data = data["rosbag2_bagfile_information"]
    version = int(_get(data, "version", origin))
    topics = []
    for i, entry in enumerate(_get(data, "topics_with_message_count", origin) or []):
        where = f"{origin}: topics_with_message_count[{i}]"
        tm = _get(entry, "topic_metadata", where)
        topics.append(
            TopicInfo(
                name=str(_get(tm, "name", where)),
                type=str(_get(tm, "type", where)),
                serialization_format=str(tm.get("serialization_format", "cdr")),
                offered_qos_profiles=load_profiles(tm.get("offered_qos_profiles")),
                type_description_hash=str(tm.get("type_description_hash", "") or ""),
                message_count=int(_get(entry, "message_count", where)),
            )
        )
    files = []
    for i, f in enumerate(data.get("files") or []):
        where = f"{origin}: files[{i}]"
        files.append(
            FileInfo(
                path=str(_get(f, "path", where)),
                starting_time_ns=int(_get(f, "starting_time", where)["nanoseconds_since_epoch"]),
                duration_ns=int(_get(f, "duration", where)["nanoseconds"]),
                message_count=int(_get(f, "message_count", where)),
            )
        )
    if not files:
        files = [FileInfo(p, 0, 0, 0) for p in data.get("relative_file_paths") or []]
    return BagMetadata(
        topics=topics,
        files=files,
        starting_time_ns=int(_get(data, "starting_time", origin)["nanoseconds_since_epoch"]),
        duration_ns=int(_get(data, "duration", origin)["nanoseconds"]),
        message_count=int(_get(data, "message_count", origin)),
        version=version,
        storage_identifier=str(data.get("storage_identifier", "")),
        compression_format=str(data.get("compression_format", "") or ""),
        compression_mode=str(data.get("compression_mode", "") or ""),
        custom_data=data.get("custom_data") or None,
        ros_distro=str(data.get("ros_distro", "") or ""),
    )


def read_metadata(bag_dir: Path) -> BagMetadata:
    """Read ``<bag_dir>/metadata.yaml``."""
    path = Path(bag_dir) / METADATA_FILE
    try:
        data = yaml.load(path.read_text(encoding="utf-8"), Loader=_Loader)
    except OSError as exc:
        raise BagError(f"{path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise BagError(f"{path}: invalid YAML: {exc}") from None
    return parse_metadata(data, str(path))


def build_metadata(
    file_name: str,
    topics: Sequence[TopicInfo],
    start_ns: int | None,
    end_ns: int | None,
    compression: str = "",
) -> BagMetadata:
    """Metadata of a one-file bag from its topics (with counts) and message time range."""
    count = sum(t.message_count for t in topics)
    start = int(start_ns) if (start_ns is not None and count) else 0
    duration = max(0, int(end_ns) - start) if (end_ns is not None and count) else 0
    return BagMetadata(
        topics=list(topics),
        files=[FileInfo(file_name, start, duration, count)],
        starting_time_ns=start,
        duration_ns=duration,
        message_count=count,
        # MCAP chunk compression is internal to the file: rosbag2 leaves these empty too.
        compression_format="",
        compression_mode="",
        custom_data={"msl_chunk_compression": compression} if compression else None,
    )


def merge_metadata(parts: Sequence[BagMetadata], compression: str = "") -> BagMetadata:
    """The metadata of a bag of several files from each file's own metadata.

    Topics are merged by name (counts summed; the offered QoS profiles of the
    first file that has the topic, plus any other distinct profiles), files
    concatenated in order, the time range spans them all.
    """
    topics: dict[str, TopicInfo] = {}
    files: list[FileInfo] = []
    start: int | None = None
    end: int | None = None
    for meta in parts:
        files += meta.files
        for t in meta.topics:
            have = topics.get(t.name)
            if have is None:
                topics[t.name] = TopicInfo(t.name, t.type, list(t.offered_qos_profiles),
                                           t.serialization_format, t.type_description_hash,
                                           t.message_count)
                continue
            have.message_count += t.message_count
            have.offered_qos_profiles += [p for p in t.offered_qos_profiles
                                          if p not in have.offered_qos_profiles]
        if meta.message_count:
            start = meta.starting_time_ns if start is None else min(start, meta.starting_time_ns)
            e = meta.end_time_ns
            end = e if end is None else max(end, e)
    count = sum(t.message_count for t in topics.values())
    return BagMetadata(
        topics=list(topics.values()),
        files=files,
        starting_time_ns=start or 0,
        duration_ns=max(0, (end or 0) - (start or 0)),
        message_count=count,
        custom_data={"msl_chunk_compression": compression} if compression else None,
    )
