"""Parameters of the ``search-agent`` node (pure Python, no rclpy).

One frozen dataclass, :class:`SearchAgentConfig`, holds every parameter with its
default; ``msl_agents/config/search_agent.yaml`` mirrors the defaults (a unit test
checks the mirror). :meth:`SearchAgentConfig.validate` raises
:class:`~msl_runtime.errors.ParameterError` naming the first bad field, so a bad
parameter makes the node exit with code 2.

The helpers here turn the parameters into the cores' inputs: the team indices of
the served robots (:func:`team_indices`), the robot limits
(:meth:`SearchAgentConfig.limits`), the detector (:func:`make_detector`) and the
random streams (:data:`STRATEGY_STREAM`, :data:`DETECTOR_STREAM`: the same
``default_rng([seed, stream])`` the headless runner gives its strategies and
detectors, so a node and the runner draw the same numbers).
"""

from __future__ import annotations

import dataclasses
import math
import re
import typing
from dataclasses import dataclass

from msl_agents.search import registry
from msl_agents.search.base import RobotLimits, SearchStrategy, SourceDetector
from msl_agents.search.detector import DetectorConfig, PeakFitDetector
from msl_runtime import contract as C
from msl_runtime.errors import ParameterError

__all__ = [
    "DETECTORS",
    "DETECTOR_STREAM",
    "NODE_NAME",
    "PARAM_KEY",
    "STRATEGY_STREAM",
    "THRUST2_FACTOR",
    "SearchAgentConfig",
    "detector_config",
    "make_detector",
    "make_strategy",
    "team_indices",
]

NODE_NAME = "search_agent"
#: Key of the parameter mapping in config/search_agent.yaml ("/**": any namespace).
PARAM_KEY = "/**"
#: Thrust 2 = THRUST2_FACTOR × thrust 1 (§5.3.3; the simulator's scenario uses the same).
THRUST2_FACTOR = 3.0
#: Stream ids mixed with ``seed``: ``default_rng([seed, STRATEGY_STREAM])`` for the
#: strategy, ``[seed, DETECTOR_STREAM]`` for the detector (as the headless runner).
STRATEGY_STREAM = 1
DETECTOR_STREAM = 2
#: Detector names: ``peakfit`` (msl_agents.search.detector.PeakFitDetector, the
#: default) and ``peak`` (the scripted searchers' baseline peak detector).
DETECTORS = ("peakfit", "peak")

_DET = DetectorConfig()
_AGENT_RE = re.compile(r"^agent_(\d+)$")


@dataclass(frozen=True)
class _AgentParams:
    """Parameters of the search-agent node (defaults mirrored in config/search_agent.yaml).

    Lengths in m, speeds in m/s, angles in rad, times in s of sim time. Every threshold
    of :class:`~msl_agents.search.detector.DetectorConfig` is also a parameter,
    ``detector_<name>`` with DetectorConfig's default (added below, so the two never
    drift apart).
    """

    robots: tuple[str, ...] = ("",)  # "" = the node's own namespace (relative topics)
    strategy: str = C.DEFAULT_SEARCH  # any name of msl_runtime.contract.SEARCH_STRATEGIES
    policy: str = ""  # ENN policy file; "" = the shipped one (strategy enn only)
    escape: bool = True  # enn: the stall reflex (msl_agents.search.escape); false = bare nets
    homing: bool = True  # enn: the climbing reflex (msl_agents.search.gradient.Climber)
    team_size: int = 0  # search agents in the mission; 0 = len(robots)
    team_index: int = -1  # team index of the first robot; -1 = from its name agent_<k>
    thrust1: float = 0.5  # m/s, forward speed of thrust 1 (thrust 2 = 3 × thrust 1)
    turn_step: float = 0.1  # rad per tick (yaw-rate limit turn_step / dt)
    dt: float = 0.1  # s per tick
    radius: float = 0.2  # m, robot radius
    confirm_radius: float = 1.0  # m; the detector never reports closer to a known source
    seed: int = 0  # mission seed (the strategy / detector random streams)
    report_id_base: int = 0  # first SourceReport.id of every robot (msl-mission sets it on a
    # respawn, so a restarted agent never reuses the ids of its previous life)
    sensor_qos: str = "best_effort"  # gradient and pose subscriptions: best_effort | reliable
    max_pending: int = 64  # ticks held at most while their gradient or pose is missing
    # the first answer waits until the team's topics matched (msl-mission sets these in
    # lockstep; 0 = do not wait): /sources/reported and /coverage_map with a writer and a
    # reader in every search process, the simulator's and the MDP agents' readers of the
    # reports, the MDP agents' /sources/confirmed writers (msl_runtime.start_gate)
    wait_searchers: int = 0  # search processes of the mission, this one included
    wait_deciders: int = 0  # MDP agents of the mission
    match_timeout: float = 15.0  # wall s the first answer waits for those matches at most
    detector: str = "peakfit"  # peakfit | peak
    # the baseline peak detector (detector: peak)
    peak_threshold: float = 0.4  # concentration a peak must exceed
    peak_drop: float = 0.1  # fall below the running maximum that ends a peak
    peak_separation: float = 2.0  # m between two reports of one robot

    def validate(self) -> None:
        """Raise :class:`ParameterError` naming the first bad field."""
        if self.strategy not in C.SEARCH_STRATEGIES:
            raise ParameterError("strategy", f"unknown search strategy {self.strategy!r}; "
                                 f"known: {', '.join(C.SEARCH_STRATEGIES)}")
        if self.policy and self.strategy != "enn":
            raise ParameterError("policy", f"only strategy enn takes a policy file, "
                                 f"not {self.strategy!r}")
        if not self.escape and self.strategy != "enn":
            raise ParameterError("escape", f"only strategy enn has the stall reflex to turn "
                                 f"off, not {self.strategy!r}")
        if not self.homing and self.strategy != "enn":
            raise ParameterError("homing", f"only strategy enn has the climbing reflex to "
                                 f"turn off, not {self.strategy!r}")
        if not self.robots:
            raise ParameterError("robots", "at least one robot")
        if len(set(self.robots)) != len(self.robots):
            raise ParameterError("robots", "duplicate robot names")
        if "" in self.robots and len(self.robots) > 1:
            raise ParameterError("robots", "'' (own namespace) serves one robot only")
        for name in ("thrust1", "turn_step", "dt", "radius", "confirm_radius"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(name, f"must be > 0, got {v!r}")
        if self.team_size < 0:
            raise ParameterError("team_size", f"must be >= 0, got {self.team_size}")
        if self.team_index < -1:
            raise ParameterError("team_index", f"must be >= -1, got {self.team_index}")
        if self.seed < 0:
            raise ParameterError("seed", f"must be >= 0, got {self.seed}")
        for name in ("wait_searchers", "wait_deciders"):
            if getattr(self, name) < 0:
                raise ParameterError(name, f"must be >= 0, got {getattr(self, name)}")
        if not (math.isfinite(self.match_timeout) and self.match_timeout >= 0):
            raise ParameterError("match_timeout", f"must be >= 0, got {self.match_timeout!r}")
        if not 0 <= self.report_id_base < 2**31:
            raise ParameterError("report_id_base", f"must be in [0, 2^31), got "
                                 f"{self.report_id_base}")
        if self.max_pending < 1:
            raise ParameterError("max_pending", f"must be >= 1, got {self.max_pending}")
        try:
            C.sensor_subscription(self.sensor_qos)
        except ValueError as exc:
            raise ParameterError("sensor_qos", str(exc)) from None
        if self.detector not in DETECTORS:
            raise ParameterError("detector", f"unknown detector {self.detector!r}; "
                                 f"known: {', '.join(DETECTORS)}")
        for name in ("peak_threshold", "peak_separation"):
            if not getattr(self, name) > 0:
                raise ParameterError(name, "must be > 0")
        if self.peak_drop < 0:
            raise ParameterError("peak_drop", "must be >= 0")
        detector_config(self)  # DetectorConfig's own checks

    @property
    def team_coupled(self) -> bool:
        """True for strategies that serve the whole team from one process (PSO, GSO)."""
        return self.strategy in C.TEAM_COUPLED_SEARCH

    def limits(self) -> RobotLimits:
        """The robot limits the strategies take (thrust 2 = 3 × thrust 1, ω = turn_step / dt)."""
        return RobotLimits(self.thrust1, THRUST2_FACTOR * self.thrust1,
                           self.turn_step / self.dt, self.dt, self.radius)


def _detector_fields() -> list[tuple[str, type, dataclasses.Field]]:
    hints = typing.get_type_hints(DetectorConfig)
    return [(f"detector_{f.name}", hints[f.name], dataclasses.field(default=getattr(_DET, f.name)))
            for f in dataclasses.fields(DetectorConfig)]


#: The node's parameters: :class:`_AgentParams` plus ``detector_<name>`` for every
#: DetectorConfig field (same type and default).
SearchAgentConfig = dataclasses.make_dataclass(
    "SearchAgentConfig", _detector_fields(), bases=(_AgentParams,), frozen=True,
    namespace={"__doc__": _AgentParams.__doc__, "__module__": __name__})


def detector_config(cfg: SearchAgentConfig) -> DetectorConfig:
    """The :class:`DetectorConfig` of the ``detector_*`` parameters.

    The exclusion radius is at least ``confirm_radius``: a report that close to a
    known source would be scored as that source again.

    Raises:
        ParameterError: a threshold DetectorConfig refuses (field ``detector_*``).
    """
    kw = {f.name: getattr(cfg, f"detector_{f.name}") for f in dataclasses.fields(DetectorConfig)}
    kw["exclusion_radius"] = max(kw["exclusion_radius"], cfg.confirm_radius)
    for k, v in kw.items():
        if isinstance(v, float) and not v >= 0:
            raise ParameterError(f"detector_{k}", f"must be >= 0, got {v!r}")
        if isinstance(v, int) and v < 1:
            raise ParameterError(f"detector_{k}", f"must be >= 1, got {v!r}")
    try:
        return DetectorConfig(**kw)
    except ValueError as exc:
        raise ParameterError("detector_history", str(exc)) from None


def make_detector(cfg: SearchAgentConfig) -> SourceDetector:
    """The source detector the parameters select (not reset yet)."""
    if cfg.detector == "peak":
        # the headless runner's baseline detector (bench), so both score alike
        from msl_agents.search.detectors import PeakSourceDetector

        return PeakSourceDetector(cfg.peak_threshold, cfg.peak_drop, cfg.peak_separation)
    return PeakFitDetector(detector_config(cfg))


def make_strategy(cfg: SearchAgentConfig) -> SearchStrategy:
    """The strategy instance (not reset yet); for ``enn`` its policy file is loaded and
    validated here, so a node with a bad policy fails at start-up.

    Raises:
        ParameterError / PolicyError (ConfigErrors, exit code 2): unknown strategy,
            unusable policy file.
    """
    if cfg.strategy == "enn":
        from msl_agents.enn.policy import load_policy
        from msl_agents.search.enn import DEFAULT_ESCAPE, EnnStrategy

        return EnnStrategy(load_policy(cfg.policy or None),
                           escape=DEFAULT_ESCAPE if cfg.escape else None, homing=cfg.homing)
    try:
        return registry.make(cfg.strategy)
    except (KeyError, ImportError) as exc:
        raise ParameterError("strategy", str(exc)) from None


def team_indices(cfg: SearchAgentConfig, namespace: str) -> tuple[tuple[int, ...], int]:
    """(team index of each served robot, team size).

    A robot's index is ``team_index + i`` when ``team_index >= 0``, else the ``k`` of
    its name ``agent_<k>`` (the namespace's last part for the robot ``""``), else its
    position in ``robots``. ``team_size`` 0 means the number of served robots.

    Raises:
        ParameterError: an index outside the team, or two robots with one index.
    """
    names = [r or namespace.strip("/").split("/")[-1] for r in cfg.robots]
    idx: list[int] = []
    for i, name in enumerate(names):
        m = _AGENT_RE.match(name)
        if cfg.team_index >= 0:
            idx.append(cfg.team_index + i)
        elif m:
            idx.append(int(m.group(1)))
        else:
            idx.append(i)
    size = cfg.team_size or len(names)
    if len(set(idx)) != len(idx):
        raise ParameterError("team_index", f"two robots share a team index: {idx}")
    if max(idx) >= size:
        raise ParameterError("team_size", f"is {size}, but a served robot has team index "
                             f"{max(idx)} (robots {names})")
    if cfg.team_coupled and size > len(names):
        raise ParameterError("robots", f"{cfg.strategy} is team-coupled: serve the whole team "
                             f"({size} robots) from one process, robots:=[agent_0, ...]")
    return tuple(idx), size
