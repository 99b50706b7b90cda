"""The topic contract: every topic name, QoS and frame of the stack, in one place.

Pure data (no rclpy): nodes turn a :class:`QosSpec` into an
``rclpy.qos.QoSProfile`` with :func:`msl_runtime.ros_common.qos`. Per-robot topics
are *relative* names, resolved inside the robot's namespace
(``/<robot>/<name>``); :func:`robot_topic` builds the absolute name for nodes
that serve several robots from one process.
"""

from __future__ import annotations

from enum import Enum
from typing import NamedTuple


class Reliability(str, Enum):
    """DDS reliability kinds used by the contract."""

    RELIABLE = "reliable"
    BEST_EFFORT = "best_effort"


class Durability(str, Enum):
    """DDS durability kinds used by the contract."""

    VOLATILE = "volatile"
    TRANSIENT_LOCAL = "transient_local"


class QosSpec(NamedTuple):
    """A QoS profile as plain data (history is always KEEP_LAST ``depth``)."""

    reliability: Reliability = Reliability.RELIABLE
    durability: Durability = Durability.VOLATILE
    depth: int = 10


DEFAULT = QosSpec()
LATCHED = QosSpec(Reliability.RELIABLE, Durability.TRANSIENT_LOCAL, 1)
SENSOR = QosSpec(Reliability.RELIABLE, Durability.VOLATILE, 10)
BEST_EFFORT = QosSpec(Reliability.BEST_EFFORT, Durability.VOLATILE, 5)
#: ``/tf``: tf2's dynamic broadcaster QoS (reliable, volatile, depth 100).
TF_QOS = QosSpec(Reliability.RELIABLE, Durability.VOLATILE, 100)
#: Reports are latched per writer (transient local, 50 deep): a reader whose match with a
#: search agent completes after the agent's first report (discovery is slow on a loaded
#: machine, the lockstep clock is not) or that restarts (the MDP agent) still gets it.
REPORTS = QosSpec(Reliability.RELIABLE, Durability.TRANSIENT_LOCAL, 50)
CONFIRMED = QosSpec(Reliability.RELIABLE, Durability.TRANSIENT_LOCAL, 50)
#: Subscriptions to sensor streams (gradient, beacons, odom, pose). Best effort accepts
#: reliable *and* best-effort publishers (real drivers often publish best effort); the
#: depth absorbs bursts such as a bag replay. ``sensor_subscription("reliable")`` gives
#: the reliable variant (msl-mission uses it in lockstep, where a lost reading would
#: stall a tick until its timeout).
SENSOR_SUB = QosSpec(Reliability.BEST_EFFORT, Durability.VOLATILE, 100)
SENSOR_SUB_RELIABLE = QosSpec(Reliability.RELIABLE, Durability.VOLATILE, 100)


def sensor_subscription(reliability: str = "best_effort") -> QosSpec:
    """QoS of a sensor subscription: ``best_effort`` (default) or ``reliable``.

    Raises:
        ValueError: any other value (node configs turn it into a ParameterError).
    """
    if reliability == Reliability.BEST_EFFORT.value:
        return SENSOR_SUB
    if reliability == Reliability.RELIABLE.value:
        return SENSOR_SUB_RELIABLE
    raise ValueError(f"sensor QoS must be 'best_effort' or 'reliable', got {reliability!r}")



class TopicSpec(NamedTuple):
    """One row of the topic table (DESIGN.md / docs/ARCHITECTURE.md)."""

    name: str  # absolute ("/map") or relative to the robot namespace ("gradient")
    type: str  # ROS type name, "pkg/msg/Type"
    qos: QosSpec


# Global topics
CLOCK = TopicSpec("/clock", "rosgraph_msgs/msg/Clock", DEFAULT)
MAP = TopicSpec("/map", "nav_msgs/msg/OccupancyGrid", LATCHED)
COVERAGE_MAP = TopicSpec("/coverage_map", "nav_msgs/msg/OccupancyGrid", LATCHED)
SOURCES_REPORTED = TopicSpec("/sources/reported", "msl_interfaces/msg/SourceReport", REPORTS)
SOURCES_CONFIRMED = TopicSpec("/sources/confirmed", "msl_interfaces/msg/SourceReport", CONFIRMED)
SOURCES_REJECTED = TopicSpec("/sources/rejected", "msl_interfaces/msg/SourceReport", CONFIRMED)
MISSION_STATUS = TopicSpec("/mission/status", "msl_interfaces/msg/MissionStatus", LATCHED)
#: ``map → <robot>/odom`` (localization node; the simulator in perfect-localization mode)
#: and ``<robot>/odom → <robot>/base_link`` (simulator, like a base driver).
TF = TopicSpec("/tf", "tf2_msgs/msg/TFMessage", TF_QOS)
SIM_MARKERS = TopicSpec("/sim/markers", "visualization_msgs/msg/MarkerArray", LATCHED)

# Per-robot topics (relative names inside /<robot>/)
GRADIENT = TopicSpec("gradient", "msl_interfaces/msg/GradientReading", SENSOR)
BEACONS = TopicSpec("beacons", "msl_interfaces/msg/BeaconRanges", SENSOR)
ODOM = TopicSpec("odom", "nav_msgs/msg/Odometry", SENSOR)
CMD_VEL = TopicSpec("cmd_vel", "geometry_msgs/msg/TwistStamped", SENSOR)
POSE = TopicSpec("pose", "geometry_msgs/msg/PoseWithCovarianceStamped", SENSOR)
INITIAL_POSE = TopicSpec("initialpose", "geometry_msgs/msg/PoseWithCovarianceStamped", DEFAULT)
PARTICLES = TopicSpec("particles", "geometry_msgs/msg/PoseArray", BEST_EFFORT)
PLAN = TopicSpec("plan", "nav_msgs/msg/Path", LATCHED)
GROUND_TRUTH = TopicSpec("ground_truth", "nav_msgs/msg/Odometry", SENSOR)

#: Topics only the referee, the recorder and evaluation tools may read.
GROUND_TRUTH_ONLY = (GROUND_TRUTH.name,)

# Frames (REP 103 / REP 105)
MAP_FRAME = "map"


def odom_frame(robot: str) -> str:
    """Frame id of a robot's odometry frame, ``<robot>/odom``."""
    return f"{robot}/odom"


def base_frame(robot: str) -> str:
    """Frame id of a robot's body frame, ``<robot>/base_link``."""
    return f"{robot}/base_link"


def search_agent_names(n: int) -> list[str]:
    """Names of ``n`` search agents: ``agent_0 … agent_{n-1}``."""
    return [f"agent_{i}" for i in range(n)]


MDP_AGENT = "mdp_agent"

#: Search strategies ``msl-mission --search NAME`` can start (the ``search-agent``
#: node's ``strategy`` parameter). The registry in ``msl_agents.search`` implements
#: exactly these (a test checks); ``enn`` is the default.
SEARCH_STRATEGIES = ("enn", "lawnmower", "random_walk", "brw", "gradient", "pso", "gso",
                     "frontier")
DEFAULT_SEARCH = "enn"
#: Strategies whose robots use each other's poses or readings: msl-mission runs one
#: search-agent process for the whole team (``-p robots:=[agent_0, ...]``) instead of
#: one per robot (``-r __ns:=/agent_k``).
TEAM_COUPLED_SEARCH = ("pso", "gso")


# Lockstep delivery lags (sim seconds). In lockstep mode a run must be reproducible
# from its seed, but messages on different topics arrive in no guaranteed order. So
# every event that changes what another node does is stamped with the tick it was
# decided on and *applied* a fixed lag later, by which time it has certainly arrived
# (the lag spans several lockstep round trips). The headless runner applies the same
# lags, so it reproduces the ROS graph. A late event (arrived after its lag) is still
# applied, with a warning, and the run is then no longer reproducible.

#: The MDP agent takes a report stamped s into its queue when it handles the pose
#: stamped >= s + REPORT_LAG_S; the referee scores it from its stamp.
REPORT_LAG_S = 0.5
#: The simulator applies a confirmation stamped s (attenuates the source) when it
#: advances from a tick t >= s + CONFIRM_LAG_S; the referee scores it from its stamp.
CONFIRM_LAG_S = 0.5
#: A search agent merges a peer's coverage map stamped s into its copy when it
#: handles the readings stamped >= s + COVERAGE_LAG_S.
COVERAGE_LAG_S = 0.5
#: A search agent republishes its coverage copy at most every COVERAGE_PERIOD_S,
#: and only when it changed.
COVERAGE_PERIOD_S = 1.0


def robot_topic(robot: str, topic: TopicSpec) -> str:
    """Absolute name of a per-robot topic, e.g. ``/agent_0/gradient``."""
    if topic.name.startswith("/"):
        return topic.name
    return f"/{robot}/{topic.name}"
