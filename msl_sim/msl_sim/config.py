"""Typed parameters of the simulator node (defaults mirrored in ``config/sim.yaml``)."""

from __future__ import annotations

from dataclasses import dataclass

from msl_runtime.errors import ParameterError

NODE_NAME = "msl_sim"


@dataclass(frozen=True)
class SimConfig:
    """Parameters of the simulator node (defaults mirrored in config/sim.yaml)."""

    scenario: str = "default_mission"  # shipped scenario name or path to a YAML file
    seed: int = -1  # -1: the scenario's seed
    mode: str = "lockstep"  # lockstep | realtime
    perfect_localization: bool = False  # publish /<robot>/pose from ground truth
    lockstep_timeout: float = -1.0  # wall s; -1: the scenario's mission.lockstep_timeout
    lost_after: int = -1  # ticks; -1: the scenario's mission.lost_after
    start_timeout: float = 10.0  # wall s to wait for every robot's cmd_vel publisher
    wait_subscribers: int = 0  # also wait until every per-robot topic has this many readers
    realtime_factor: float = 1.0  # realtime mode: sim seconds per wall second
    output_dir: str = ""  # where report.json goes; "" = ./msl_runs/<scenario>-<stamp>
    write_report: bool = True
    exit_on_finish: bool = True  # shut down after the mission ends
    max_ticks: int = 0  # 0 = no limit beyond mission.max_time
    status_every: int = 10  # publish /mission/status every N ticks

    def validate(self) -> None:
        """Raise ParameterError naming the first bad field."""
        if self.mode not in ("lockstep", "realtime"):
            raise ParameterError("mode", f"must be 'lockstep' or 'realtime', got {self.mode!r}")
        if self.realtime_factor <= 0:
            raise ParameterError("realtime_factor", "must be > 0")
        if self.start_timeout < 0:
            raise ParameterError("start_timeout", "must be >= 0")
        if self.status_every <= 0:
            raise ParameterError("status_every", "must be > 0")
        if self.max_ticks < 0:
            raise ParameterError("max_ticks", "must be >= 0")
