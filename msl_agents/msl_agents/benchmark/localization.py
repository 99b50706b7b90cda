"""Particle-filter localization for the headless runner (``--localization pf``).

What ``localization-node`` does, per world and robot: one
:class:`msl_localization.filters.ParticleFilter` with the node's default
parameters (:class:`msl_localization.node_config.LocalizationConfig`), seeded
like the node (``SeedSequence([seed, robot index])``, the node's ``seed``
parameter defaults to 0; worlds after the first of a batch mix in the mission
seed and the world index). Every beacon reading stamped ``t`` is paired with
the odometry of the same stamp: predict with the odometry increment since the
last update (``dt`` = time since it), correct with the reading, and the
estimate is the pose published stamped ``t``. Values pass through the message
types (``BeaconRanges.outlier_prob`` and ``max_range`` are float32, poses go
through quaternions).

Cost: one filter update per robot per tick in Python (about 0.5 ms at 1,000
particles), so pf runs are several times slower than perfect localization.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from msl_localization.errors import MeasurementError
from msl_localization.filters import ParticleFilter
from msl_localization.models import BeaconReading, odom_increment
from msl_localization.node_config import LocalizationConfig


def _via_quaternion(yaw: float) -> float:
    z, w = math.sin(yaw / 2.0), math.cos(yaw / 2.0)
    return math.atan2(2.0 * (w * z), 1.0 - 2.0 * (z * z))


class BatchLocalization:
    """One particle filter per (world, robot); see the module docstring."""

    def __init__(self, scenario: Any, world: Any, n_worlds: int, n_robots: int, seed: int,
                 cfg: LocalizationConfig | None = None) -> None:
        self.cfg = cfg or LocalizationConfig()
        fcfg = self.cfg.filter_config()
        b = scenario.beacons
        self.model = b.model
        self.beacon_xy = np.asarray(world.beacon_xy, dtype=float)
        self.std = np.full(len(self.beacon_xy), float(b.noise_std))
        self.reference = int(b.reference)
        self.outlier = float(np.float32(b.outlier_prob))
        self.max_range = float(np.float32(world.beacon_max_range))
        self.filters = [[ParticleFilter(world.grid_map, fcfg, np.random.default_rng(
            np.random.SeedSequence([self.cfg.seed, r] if w == 0 else [self.cfg.seed, r, seed, w])))
            for r in range(n_robots)] for w in range(n_worlds)]
        self.odom_used: list[list[np.ndarray | None]] = [[None] * n_robots
                                                         for _ in range(n_worlds)]
        self.t_used: list[list[float | None]] = [[None] * n_robots for _ in range(n_worlds)]
        self.last = np.full((n_worlds, n_robots, 3), np.nan)

    def update(self, t: float, odom: np.ndarray, beacons: np.ndarray,
               active: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(pose (W, R, 3), fresh (W, R) bool): the estimates for the readings stamped ``t``.

        ``odom`` (W, R, 3) dead-reckoned poses, ``beacons`` (W, R, B) readings
        (NaN = missed ping), ``active`` (W,) worlds still running. ``fresh`` is
        False where no pose is published for ``t`` (every ping missed: the node
        drops such a reading; the robot then has nothing to answer), and the
        last estimate is returned there.
        """
        W, R = odom.shape[:2]
        fresh = np.zeros((W, R), dtype=bool)
        for w in range(W):
            if active is not None and not active[w]:
                continue
            for r in range(R):
                o = np.array([odom[w, r, 0], odom[w, r, 1], _via_quaternion(odom[w, r, 2])])
                est = self._one(w, r, t, o, beacons[w, r])
                if est is not None:
                    self.last[w, r], fresh[w, r] = est, True
        return self.last.copy(), fresh

    def _one(self, w: int, r: int, t: float, odom: np.ndarray,
             vals: np.ndarray) -> np.ndarray | None:
        pf = self.filters[w][r]
        if self.odom_used[w][r] is None:
            self.odom_used[w][r] = odom
        reading = BeaconReading(self.model, self.beacon_xy, np.asarray(vals, dtype=float),
                                self.std, self.reference, self.outlier, self.max_range)
        try:  # what reading_from_msg rejects (every range missed; TDoA without a
            reading.validate()  # difference or its reference) the node drops: nothing published
        except MeasurementError:
            return None
        tu = self.t_used[w][r]
        dt = 0.0 if tu is None else max(0.0, t - tu)
        pf.predict(odom_increment(self.odom_used[w][r], odom), dt)
        self.odom_used[w][r] = odom
        self.t_used[w][r] = t
        est = pf.update(reading)
        if not np.all(np.isfinite(est.pose)):
            pf.reset_global()
            return None
        return np.asarray(est.pose, dtype=float)
