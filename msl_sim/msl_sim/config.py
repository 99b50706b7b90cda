"""Typed parameters of the simulator node (defaults mirrored in ``config/sim.yaml``)."""

from __future__ import annotations

from dataclasses import dataclass

from msl_runtime import contract
from msl_runtime.errors import ParameterError
from msl_runtime.params import param

NODE_NAME = "msl_sim"


@dataclass(frozen=True)
class SimConfig:
    """Parameters of the simulator node (defaults mirrored in config/sim.yaml)."""

    scenario: str = param("default_mission", "shipped scenario name or path to a YAML file")
    seed: int = param(-1, "random seed; -1: the scenario's seed")
    mode: str = param("lockstep", "lockstep | realtime")
    perfect_localization: bool = param(
        False, "publish /<robot>/pose and map -> <robot>/odom from ground truth")
    lockstep_timeout: float = param(
        -1.0, "wall time to wait for every cmd_vel of a tick; -1: the scenario's", "s")
    lost_after: int = param(-1, "silent ticks before a robot is lost; -1: the scenario's")
    start_timeout: float = param(10.0, "wall time to wait for every robot's cmd_vel publisher",
                                 "s")
    wait_subscribers: int = param(
        0, "also wait until every per-robot topic and /clock has this many readers "
           "(/tf is never waited for)")
    wait_reporters: int = param(
        0, "also wait until /sources/reported has this many publishers (msl-mission: one per "
           "search process), so no early report meets an unfinished discovery")
    wait_deciders: int = param(
        0, "also wait until /sources/confirmed and /sources/rejected have this many "
           "publishers each (msl-mission: 1, the MDP agent)")
    realtime_factor: float = param(1.0, "realtime mode: sim seconds per wall second")
    output_dir: str = param("", "where report.json goes; '' = ./msl_runs/<scenario>-<stamp>")
    write_report: bool = param(True, "write report.json (and mission.png) at the end")
    exit_on_finish: bool = param(True, "shut down after the mission ends")
    max_ticks: int = param(0, "end the mission after this many ticks; 0: mission.max_time only")
    status_every: int = param(10, "publish /mission/status every N ticks")
    sensor_qos: str = param(
        "best_effort", "reliability of the cmd_vel / pose subscriptions: best_effort "
        "(accepts reliable and best-effort publishers) | reliable")
    publish_tf: bool = param(True, "publish <robot>/odom -> <robot>/base_link on /tf")

    def validate(self) -> None:
        """Raise ParameterError naming the first bad field."""
        if self.mode not in ("lockstep", "realtime"):
            raise ParameterError("mode", f"must be 'lockstep' or 'realtime', got {self.mode!r}")
        if self.realtime_factor <= 0:
            raise ParameterError("realtime_factor", "must be > 0")
        if self.start_timeout < 0:
            raise ParameterError("start_timeout", "must be >= 0")
        for name in ("wait_subscribers", "wait_reporters", "wait_deciders"):
            if getattr(self, name) < 0:
                raise ParameterError(name, "must be >= 0")
        if self.status_every <= 0:
            raise ParameterError("status_every", "must be > 0")
        if self.max_ticks < 0:
            raise ParameterError("max_ticks", "must be >= 0")
        try:
            contract.sensor_subscription(self.sensor_qos)
        except ValueError as exc:
            raise ParameterError("sensor_qos", str(exc)) from None
