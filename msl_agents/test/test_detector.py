"""PeakFitDetector on synthetic fields: finds peaks it passes, ignores noise, plateaus and
known sources."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from msl_agents.search.base import RaySpec, RobotLimits, SearchEnv, SearchObs
from msl_agents.search.detector import DetectorConfig, PeakFitDetector
from msl_runtime.grid import GridMap

RAYS = np.radians([-90.0, -45.0, 0.0, 45.0, 90.0])
SRC = np.array([10.0, 6.0])

Field = Callable[[np.ndarray], np.ndarray]


def gaussian(spread: float, intensity: float = 1.0) -> Field:
    return lambda p: intensity * np.exp(-np.sum((p - SRC) ** 2, -1) / (2 * spread**2))


def exponential(spread: float, intensity: float = 0.8) -> Field:
    return lambda p: intensity * np.exp(-np.sqrt(np.sum((p - SRC) ** 2, -1)) / spread)


def _drive(field: Field, path: np.ndarray, noise: float, known: np.ndarray | None = None,
           seed: int = 0, cfg: DetectorConfig | None = None):
    """Feed the detector one robot moving along ``path`` (T, 3); returns its detections."""
    env = SearchEnv(GridMap(np.zeros((12, 20), bool), 1.0),
                    RobotLimits(0.5, 1.5, 1.0, 0.1, 0.2), RaySpec(RAYS, 1.5, noise), 1, 1, (0,), 1)
    det = PeakFitDetector(cfg)
    det.reset(env, np.random.default_rng(seed))
    rng = np.random.default_rng(seed)
    kn = np.zeros((1, 0, 2)) if known is None else known[None]
    out = []
    for t, pose in enumerate(path):
        ang = pose[2] + RAYS
        ends = pose[:2] + 1.5 * np.stack([np.cos(ang), np.sin(ang)], -1)
        rays = field(ends) + noise * rng.standard_normal(5)
        centre = field(pose[:2]) + noise * rng.standard_normal()
        obs = SearchObs(0.1 * t, pose[None, None], rays[None, None], np.zeros((1, 1, 5), bool),
                        np.array([[centre]]), np.zeros((1, 1, 12, 20), np.int8), kn,
                        np.ones((1, 1), bool))
        out += det.update(obs)
    return out


def _line(offset: float, speed: float = 0.5, yaw: float = 0.0) -> np.ndarray:
    """A straight pass along x at y = SRC.y + offset, 0.1 s ticks."""
    x = np.arange(2.0, 18.0, speed * 0.1)
    return np.stack([x, np.full_like(x, SRC[1] + offset), np.full_like(x, yaw)], -1)


@pytest.mark.parametrize("offset", [0.0, 0.5, -0.9])
@pytest.mark.parametrize("speed", [0.5, 1.5])
def test_one_report_near_a_gaussian_source_it_passes(offset: float, speed: float) -> None:
    dets = _drive(gaussian(2.5), _line(offset, speed), noise=0.01)
    assert len(dets) == 1
    assert np.hypot(dets[0].x - SRC[0], dets[0].y - SRC[1]) < 0.5


@pytest.mark.parametrize("offset", [0.0, 0.7])
def test_cone_shaped_exponential_source_is_located_within_the_confirm_radius(
        offset: float) -> None:
    dets = _drive(exponential(2.0), _line(offset), noise=0.01)
    assert len(dets) == 1
    assert np.hypot(dets[0].x - SRC[0], dets[0].y - SRC[1]) < 1.0


def test_a_weak_source_above_the_noise_is_found() -> None:
    dets = _drive(gaussian(3.0, intensity=0.15), _line(0.3), noise=0.01)
    assert len(dets) == 1 and np.hypot(dets[0].x - SRC[0], dets[0].y - SRC[1]) < 1.0


def test_noise_alone_never_triggers_a_report() -> None:
    rng = np.random.default_rng(5)
    steps = rng.uniform(-0.3, 0.3, (1500, 1)).cumsum(0)
    yaw = steps[:, 0]
    xy = np.cumsum(0.05 * np.stack([np.cos(yaw), np.sin(yaw)], -1), 0) + np.array([10.0, 6.0])
    path = np.concatenate([xy, yaw[:, None]], -1)
    assert _drive(lambda p: np.full(p.shape[:-1], 0.04), path, noise=0.01, seed=1) == []


def test_a_flat_plateau_is_not_a_source() -> None:
    assert _drive(gaussian(20.0), _line(0.0), noise=0.01) == []


def test_a_known_source_is_not_reported_again() -> None:
    assert _drive(gaussian(2.5), _line(0.0), noise=0.01, known=SRC[None] + 0.4) == []


def test_passing_its_own_report_again_gives_no_second_report() -> None:
    there = _line(0.3)
    back = there[::-1].copy()
    back[:, 2] = np.pi
    assert len(_drive(gaussian(2.5), np.concatenate([there, back]), noise=0.01)) == 1


def test_bad_config_is_rejected() -> None:
    with pytest.raises(ValueError):
        DetectorConfig(history=2)
