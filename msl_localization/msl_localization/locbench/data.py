"""Data types of ``msl-locbench``: a setting, simulated trajectories, one run's result."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from msl_localization.errors import MeasurementError
from msl_localization.models import BeaconReading, GridMap


@dataclass(frozen=True)
class Setting:
    """One benchmark setting: a scenario, optional changes, run length."""

    name: str
    scenario: str
    ticks: int  # accuracy window, ticks
    kidnap: bool = False  # if True, the run goes on for ``recovery_ticks`` after a teleport
    recovery_ticks: int = 80
    speed: float = 0.5  # forward command of the wander controller, m/s
    outlier_prob: float | None = None
    miss_prob: float | None = None
    family: str | None = None  # a generated world (msl_sim.scenario.generate) instead
    world_seed: int = 0  # its generator seed
    route: bool = True  # also run the long routed demo (30 m × 20 m maps only)


@dataclass
class Trajectories:
    """Simulated data of ``W`` trajectories of ``T + 1`` ticks (tick 0 = start)."""

    setting: Setting
    grid_map: GridMap
    dt: float
    truth: np.ndarray  # (W, T+1, 3)
    odom_delta: np.ndarray  # (W, T+1, 3); row 0 unused (zeros)
    values: np.ndarray  # (W, T+1, B) beacon values, NaN = missed
    beacon_xy: np.ndarray  # (B, 2)
    model: str
    std: float
    reference: int
    outlier_prob: float
    max_range: float
    kidnap_tick: int | None

    def readings(self, w: int) -> list[BeaconReading | None]:
        """The beacon readings of trajectory ``w``, one per tick; None where unusable
        (every ping missed, or the TDoA reference missed), as the node drops them."""
        out: list[BeaconReading | None] = []
        for k in range(self.values.shape[1]):
            try:
                out.append(
                    BeaconReading.make(
                        self.model,
                        self.beacon_xy,
                        self.values[w, k],
                        self.std,
                        self.reference,
                        self.outlier_prob,
                        self.max_range,
                    )
                )
            except MeasurementError:
                out.append(None)
        return out


@dataclass
class RunResult:
    """Per-tick estimates, published covariances and timing of one filter run.

    ``cov_xy`` / ``particle_cov_xy`` ``(T+1, 3)``: ``(c_xx, c_xy, c_yy)`` m² of
    the published covariance and of the particle set's own covariance (the
    same unless the filter floored it); NaN before the first estimate.
    """

    est: np.ndarray  # (T+1, 3)
    update_s: np.ndarray  # (T+1,) wall seconds of predict + update per tick
    n_particles: np.ndarray  # (T+1,)
    cov_xy: np.ndarray | None = None  # (T+1, 3)
    particle_cov_xy: np.ndarray | None = None  # (T+1, 3)
