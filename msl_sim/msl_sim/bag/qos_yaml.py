"""Offered QoS profiles as rosbag2 stores them, both ways (pure data, no rclpy).

rosbag2 records, for every topic, the QoS profiles its publishers *offered*
(one entry per publisher, as discovery reports them) and writes them twice:

* in the MCAP channel metadata, key ``offered_qos_profiles``: a YAML string
  (a block sequence of mappings, ``yaml-cpp`` ``Dump`` style);
* in ``metadata.yaml`` (``topic_metadata.offered_qos_profiles``): the same
  sequence as YAML data (bag version 9) or as that string (version <= 8).

Since bag version 9 (rosbag2 in Jazzy) the policies are written as their rmw
names (``reliable``, ``transient_local`` ...); older bags used the rmw enum
integers. Both are read. Durations are ``{sec, nsec}``; "infinite" is
``RMW_DURATION_INFINITE`` = 9223372036 s 854775807 ns.

Discovery does not carry the history policy, so profiles recorded from
discovery have ``history: unknown`` and ``depth: 0`` (what ``ros2 bag record``
writes too). :func:`replay_profile` picks the depth for playback.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import yaml

from msl_runtime import contract
from msl_runtime.contract import Durability, QosSpec, Reliability
from msl_sim.bag.errors import BagError

#: Names of the rmw enum values, indexed by the enum's integer (bag version <= 8).
HISTORY_NAMES = ("system_default", "keep_last", "keep_all", "unknown")
RELIABILITY_NAMES = ("system_default", "reliable", "best_effort", "unknown", "best_available")
DURABILITY_NAMES = ("system_default", "transient_local", "volatile", "unknown", "best_available")
LIVELINESS_NAMES = (
    "system_default",
    "automatic",
    "manual_by_node",  # deprecated in rmw, kept so the integers line up
    "manual_by_topic",
    "unknown",
    "best_available",
)

#: Depth rosbag2 gives a playback publisher whose recorded history is unknown
#: (``rmw_qos_profile_default.depth``).
ROSBAG2_DEFAULT_DEPTH = 10
#: Depth of playback publishers on volatile topics: deep, so a subscriber that
#: lags behind a fast replay does not lose messages (costs only memory).
VOLATILE_REPLAY_DEPTH = 1000


@dataclass(frozen=True)
class QosTime:
    """A QoS duration, seconds and nanoseconds (as ``rmw_time_t``)."""

    sec: int
    nsec: int

    @property
    def is_infinite(self) -> bool:
        """True for ``RMW_DURATION_INFINITE`` (and the unspecified value 0)."""
        return (self.sec, self.nsec) in ((9223372036, 854775807), (0, 0))

    def to_ns(self) -> int:
        """Duration in nanoseconds."""
        return self.sec * 1_000_000_000 + self.nsec

    @staticmethod
    def from_ns(ns: int) -> QosTime:
        """A duration from integer nanoseconds."""
        return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


#: ``RMW_DURATION_INFINITE`` as rosbag2 writes it.
INFINITE = QosTime(9223372036, 854775807)


@dataclass(frozen=True)
class QosProfileData:
    """One offered QoS profile, field for field as rosbag2 stores it."""

    history: str = "keep_last"
    depth: int = ROSBAG2_DEFAULT_DEPTH
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline: QosTime = field(default=INFINITE)
    lifespan: QosTime = field(default=INFINITE)
    liveliness: str = "automatic"
    liveliness_lease_duration: QosTime = field(default=INFINITE)
    avoid_ros_namespace_conventions: bool = False

    @property
    def transient_local(self) -> bool:
        """True when the profile offers transient-local durability (a latched topic)."""
        return self.durability == "transient_local"

    @property
    def reliable(self) -> bool:
        """True when the profile offers reliable delivery."""
        return self.reliability == "reliable"

    def to_dict(self) -> dict[str, Any]:
        """The profile as rosbag2's YAML mapping (keys in rosbag2's order)."""
        return {
            "history": self.history,
            "depth": int(self.depth),
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": {"sec": self.deadline.sec, "nsec": self.deadline.nsec},
            "lifespan": {"sec": self.lifespan.sec, "nsec": self.lifespan.nsec},
            "liveliness": self.liveliness,
            "liveliness_lease_duration": {
                "sec": self.liveliness_lease_duration.sec,
                "nsec": self.liveliness_lease_duration.nsec,
            },
            "avoid_ros_namespace_conventions": bool(self.avoid_ros_namespace_conventions),
        }


def from_spec(spec: QosSpec) -> QosProfileData:
    """A contract :class:`~msl_runtime.contract.QosSpec` as an offered profile."""
    return QosProfileData(
        history="keep_last",
        depth=spec.depth,
        reliability="reliable" if spec.reliability == Reliability.RELIABLE else "best_effort",
        durability=(
            "transient_local" if spec.durability == Durability.TRANSIENT_LOCAL else "volatile"
        ),
    )


def to_spec(profile: QosProfileData, depth: int | None = None) -> QosSpec:
    """An offered profile as a contract :class:`QosSpec` (KEEP_LAST ``depth``)."""
    return QosSpec(
        Reliability.RELIABLE if profile.reliable else Reliability.BEST_EFFORT,
        Durability.TRANSIENT_LOCAL if profile.transient_local else Durability.VOLATILE,
        int(depth if depth is not None else max(profile.depth, 1)),
    )


def _enum(value: Any, names: Sequence[str], key: str) -> str:
    if isinstance(value, bool):
        raise BagError(f"offered_qos_profiles: {key}: expected a name or an integer")
    if isinstance(value, int):
        return names[value] if 0 <= value < len(names) else "unknown"
    if isinstance(value, str):
        v = value.strip().lower()
        return v if v in names else "unknown"
    raise BagError(f"offered_qos_profiles: {key}: expected a name or an integer, got {value!r}")


def _time(value: Any, key: str) -> QosTime:
    if not isinstance(value, dict) or "sec" not in value or "nsec" not in value:
        raise BagError(f"offered_qos_profiles: {key}: expected a mapping with sec and nsec")
    return QosTime(int(value["sec"]), int(value["nsec"]))


def profile_from_dict(d: dict[str, Any]) -> QosProfileData:
    """Parse one profile mapping (names for version 9, integers for version <= 8)."""
    if not isinstance(d, dict):
        raise BagError(f"offered_qos_profiles: expected a mapping, got {type(d).__name__}")
    try:
        return QosProfileData(
            history=_enum(d.get("history", "unknown"), HISTORY_NAMES, "history"),
            depth=int(d.get("depth", 0)),
            reliability=_enum(d["reliability"], RELIABILITY_NAMES, "reliability"),
            durability=_enum(d["durability"], DURABILITY_NAMES, "durability"),
            deadline=_time(d.get("deadline", {"sec": 0, "nsec": 0}), "deadline"),
            lifespan=_time(d.get("lifespan", {"sec": 0, "nsec": 0}), "lifespan"),
            liveliness=_enum(d.get("liveliness", "automatic"), LIVELINESS_NAMES, "liveliness"),
            liveliness_lease_duration=_time(
                d.get("liveliness_lease_duration", {"sec": 0, "nsec": 0}),
                "liveliness_lease_duration",
            ),
            avoid_ros_namespace_conventions=bool(d.get("avoid_ros_namespace_conventions", False)),
        )
    except KeyError as exc:
        raise BagError(f"offered_qos_profiles: missing key {exc.args[0]}") from None


def profiles_to_data(profiles: Iterable[QosProfileData]) -> list[dict[str, Any]]:
    """Profiles as YAML data (``metadata.yaml`` version 9)."""
    return [p.to_dict() for p in profiles]


def dump_profiles(profiles: Iterable[QosProfileData]) -> str:
    """Profiles as the YAML string rosbag2 writes in the MCAP channel metadata.

    A block sequence of block mappings without a trailing newline, which is
    what ``yaml-cpp``'s ``Dump`` produces; an empty list gives ``""``.
    """
    data = profiles_to_data(profiles)
    if not data:
        return ""
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False).rstrip("\n")


def load_profiles(value: str | list[Any] | None) -> list[QosProfileData]:
    """Parse offered profiles from a YAML string or already-parsed YAML data."""
    if value is None or value == "" or value == []:
        return []
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise BagError(f"offered_qos_profiles: invalid YAML: {exc}") from None
        if value is None:
            return []
    if not isinstance(value, list):
        raise BagError("offered_qos_profiles: expected a sequence of profiles")
    return [profile_from_dict(d) for d in value]


def request_for_offers(offers: Sequence[QosProfileData]) -> tuple[bool, bool]:
    """``(reliable, transient_local)`` a recorder should request to hear every publisher.

    rosbag2's rule (``Rosbag2QoS::adapt_request_to_offers``): reliable only if
    every publisher offers reliable, transient local only if every publisher
    offers it (then latched messages published before we subscribed arrive).
    With no publishers: reliable, volatile.
    """
    if not offers:
        return True, False
    reliable = all(p.reliable for p in offers)
    transient = all(p.transient_local for p in offers)
    return reliable, transient


def _effectively_same(profiles: Sequence[QosProfileData]) -> bool:
    ref = profiles[0]
    return all(
        (p.reliability, p.durability, p.deadline, p.liveliness, p.liveliness_lease_duration)
        == (
            ref.reliability,
            ref.durability,
            ref.deadline,
            ref.liveliness,
            ref.liveliness_lease_duration,
        )
        for p in profiles[1:]
    )


def contract_depth(topic: str) -> int | None:
    """KEEP_LAST depth of ``topic`` in the project's topic contract, if it is a contract topic.

    Global topics match by absolute name, per-robot topics by their relative
    name inside any namespace (``/agent_0/plan`` matches ``plan``).
    """
    specs = [v for v in vars(contract).values() if isinstance(v, contract.TopicSpec)]
    for spec in specs:
        if spec.name.startswith("/") and spec.name == topic:
            return spec.qos.depth
    parts = topic.strip("/").split("/")
    if len(parts) == 2:
        for spec in specs:
            if not spec.name.startswith("/") and spec.name == parts[1]:
                return spec.qos.depth
    return None


def replay_profile(topic: str, offers: Sequence[QosProfileData]) -> QosProfileData:
    """The profile a player offers for ``topic`` given the profiles recorded for it.

    Reliability and durability as rosbag2 (``adapt_offer_to_recorded_offers``):
    the recorded profile when all publishers offered the same compatibility
    policies, otherwise rosbag2's default offer (reliable, volatile). So
    latched topics are replayed transient local and stay latched.

    Depth (discovery does not report it): the recorded depth when known (> 0);
    for transient-local topics the contract's depth for a contract topic
    (``/map`` → 1, ``/sources/confirmed`` → 50) else rosbag2's default 10, so a
    late joiner gets what it would have got from the original publisher; for
    volatile topics :data:`VOLATILE_REPLAY_DEPTH`.
    """
    if not offers or not _effectively_same(offers):
        base = QosProfileData()
    else:
        base = offers[0]
    if base.transient_local:
        known = max((p.depth for p in offers), default=0)
        depth = known if known > 0 else (contract_depth(topic) or ROSBAG2_DEFAULT_DEPTH)
    else:
        depth = max(VOLATILE_REPLAY_DEPTH, max((p.depth for p in offers), default=0))
    return QosProfileData(
        history="keep_last",
        depth=depth,
        reliability=base.reliability if base.reliability in ("reliable", "best_effort")
        else "reliable",
        durability=base.durability if base.durability in ("volatile", "transient_local")
        else "volatile",
        deadline=base.deadline,
        lifespan=base.lifespan,
        liveliness=base.liveliness,
        liveliness_lease_duration=base.liveliness_lease_duration,
        avoid_ros_namespace_conventions=base.avoid_ros_namespace_conventions,
    )


def summarize(profiles: Sequence[QosProfileData]) -> str:
    """Short human-readable summary, e.g. ``reliable/transient_local`` (for ``info``)."""
    if not profiles:
        return "-"
    kinds = sorted({f"{p.reliability}/{p.durability}" for p in profiles})
    n = len(profiles)
    pubs = f" x{n}" if n > 1 else ""
    return ",".join(kinds) + pubs
