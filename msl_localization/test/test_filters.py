"""The filter loop and its variants: weights, estimate, determinism, convergence."""

from __future__ import annotations

import math

import numpy as np
import pytest

from msl_localization.errors import FilterConfigError
from msl_localization.filters import (
    VARIANTS,
    FilterConfig,
    ParticleFilter,
    best_batch,
    estimate,
    kld_bound,
)
from msl_localization.models import BeaconReading, GridMap, compose

BEACONS = np.array([[0.0, 0.0], [12.0, 0.0], [12.0, 10.0], [0.0, 10.0]])


def room() -> GridMap:
    """12 m × 10 m, 1 m cells, border walls and an inner wall segment."""
    g = np.zeros((10, 12), dtype=bool)
    g[0, :] = g[-1, :] = True
    g[:, 0] = g[:, -1] = True
    g[3:7, 6] = True
    return GridMap(g, 1.0)


def reading_at(xy: np.ndarray, rng: np.random.Generator, std: float = 0.15) -> BeaconReading:
    d = np.hypot(*(np.asarray(xy)[None, :2] - BEACONS).T)
    return BeaconReading.make(
        "range", BEACONS, d + rng.normal(0, std, d.shape), std, max_range=20.0
    )


def test_particle_in_wall_gets_zero_weight() -> None:
    m = room()
    pf = ParticleFilter(
        m, FilterConfig(variant="standard", n_particles=100), np.random.default_rng(0)
    )
    truth = np.array([3.5, 4.5])
    reading = reading_at(truth, np.random.default_rng(1))
    particles = np.array(
        [
            [3.5, 4.5, 0.0],  # free, at the truth
            [6.5, 4.5, 0.0],  # inside the inner wall
            [0.5, 5.0, 0.0],  # inside the border wall
            [-1.0, 4.0, 0.0],  # off the map
            [8.5, 2.5, 0.0],  # free, far from the truth
        ]
    )
    lw = pf.log_weights(particles, reading)
    assert np.isfinite(lw[[0, 4]]).all()
    assert np.isneginf(lw[[1, 2, 3]]).all()
    # the wall particle would fit the ranges well: only the map rules it out
    wall_only = pf.log_weights(
        np.array([[6.5, 4.5, 0.0]]), reading_at([6.5, 4.5], np.random.default_rng(2))
    )
    assert np.isneginf(wall_only).all()


def test_no_particle_survives_in_a_wall() -> None:
    m = room()
    pf = ParticleFilter(
        m, FilterConfig(variant="standard", n_particles=400), np.random.default_rng(0)
    )
    rng = np.random.default_rng(3)
    truth = np.array([6.5, 7.05, 0.0])  # 5 cm above the inner wall, vague readings:
    # about half of the likely positions lie inside the wall
    pf.update(reading_at(truth, rng, std=0.5))
    for _ in range(5):
        pf.predict([0.0, 0.0, 0.0], 0.1)
        pf.update(reading_at(truth, rng, std=0.5))
        assert m.is_free(pf.particles[:, :2]).all()


def test_estimate_of_a_symmetric_cloud() -> None:
    # four particles symmetric about (2, 3) with yaws symmetric about pi
    # (across the ±pi cut, where an arithmetic mean of yaw would give ~0)
    p = np.array(
        [
            [1.0, 3.0, np.pi - 0.2],
            [3.0, 3.0, -np.pi + 0.2],
            [2.0, 2.0, np.pi - 0.1],
            [2.0, 4.0, -np.pi + 0.1],
        ]
    )
    est = estimate(p)
    assert est.pose[:2] == pytest.approx([2.0, 3.0])
    assert abs(abs(est.pose[2]) - np.pi) < 1e-6
    assert est.cov[0, 0] == pytest.approx(0.5)
    assert est.cov[1, 1] == pytest.approx(0.5)
    assert est.cov[2, 2] == pytest.approx((2 * 0.04 + 2 * 0.01) / 4, rel=1e-5)
    assert est.cov[0, 1] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(est.cov, est.cov.T)


def test_weighted_estimate_follows_the_weights() -> None:
    p = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, np.pi / 2]])
    est = estimate(p, [3.0, 1.0])
    assert est.pose[0] == pytest.approx(1.0)
    assert est.pose[2] == pytest.approx(math.atan2(1.0, 3.0), abs=1e-6)
    assert est.cov[0, 0] == pytest.approx(0.75 * 1.0 + 0.25 * 9.0)


def run(
    variant: str, seed: int, steps: int = 40, n: int = 1000
) -> tuple[np.ndarray, ParticleFilter]:
    """Drive a robot in the room, return the errors per step and the filter."""
    m = room()
    pf = ParticleFilter(
        m, FilterConfig(variant=variant, n_particles=n), np.random.default_rng(seed)
    )
    rng = np.random.default_rng(seed + 1000)
    truth = np.array([2.5, 2.5, 0.3])
    errors = []
    for k in range(steps):
        if k:
            delta = np.array([0.15, 0.0, 0.04])
            nxt = compose(truth, delta)
            if m.is_free(nxt[:2]):
                truth = nxt
            else:
                delta = np.array([0.0, 0.0, 0.6])
                truth = compose(truth, delta)
            pf.predict(delta + rng.normal(0, [0.01, 0.01, 0.005]), 0.1)
        est = pf.update(reading_at(truth, rng))
        errors.append(math.hypot(*(est.pose[:2] - truth[:2])))
    return np.array(errors), pf


@pytest.mark.parametrize("variant", VARIANTS)
def test_every_variant_converges_on_a_short_synthetic_run(variant: str) -> None:
    errors, pf = run(variant, seed=11)
    # within one cell (1 m) for the whole last quarter of the run, and well under it at the end
    assert errors[-10:].max() < 1.0, errors
    assert errors[-5:].mean() < 0.4, errors
    est = pf.last_estimate
    assert est is not None and np.all(np.linalg.eigvalsh(est.cov) >= 0)


@pytest.mark.parametrize("variant", VARIANTS)
def test_same_seed_same_run(variant: str) -> None:
    a, pa = run(variant, seed=5, steps=8, n=200)
    b, pb = run(variant, seed=5, steps=8, n=200)
    c, _ = run(variant, seed=6, steps=8, n=200)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(pa.particles, pb.particles)
    assert not np.array_equal(a, c)


def test_preprocessing_shares_the_budget_and_keeps_the_best_batch() -> None:
    cfg = FilterConfig(variant="preprocessed_triple", n_particles=1000)
    assert cfg.batches == 4 and cfg.running_particles == 250 and cfg.passes == 3
    assert cfg.zero_motion == 5
    with np.errstate(divide="ignore"):
        logw = np.log(np.array([[0.1, 0.1], [0.5, 0.0], [0.2, 0.25], [0.0, 0.0]]))
    assert best_batch(logw) == 1  # masses 0.2, 0.5, 0.45, 0
    assert best_batch(np.full((2, 3), -np.inf)) in (0, 1)
    m = room()
    pf = ParticleFilter(m, cfg, np.random.default_rng(0))
    pf.update(reading_at(np.array([3.5, 7.5]), np.random.default_rng(1)))
    assert pf.particles.shape == (250, 3)
    assert pf.n_updates == 1


def test_variant_pass_counts() -> None:
    assert [FilterConfig(variant=v).passes for v in VARIANTS] == [1, 2, 3, 3, 1, 1]
    assert FilterConfig(variant="standard").zero_motion == 0
    assert FilterConfig(variant="kld").alphas == (0.001, 0.1)
    assert FilterConfig(variant="triple").alphas == (0.0, 0.0)


def test_kld_bound_matches_fox_2003() -> None:
    # k = 2, ε = 0.05, z = 0.99: (1/0.1)·(1 - 2/9 + sqrt(2/9)·0.99)³
    a = 2 / 9
    expected = 10.0 * (1 - a + math.sqrt(a) * 0.99) ** 3
    assert kld_bound(2, 0.05, 0.99) == pytest.approx(expected)
    assert kld_bound(1, 0.05, 0.99) == 0.0
    n = kld_bound(np.arange(2, 200), 0.05, 2.33)
    assert np.all(np.diff(n) > 0)
    # large k: n ≈ (k-1)/(2ε) · (1 + O(1/sqrt(k)))
    assert kld_bound(10001, 0.05, 2.33) / (10000 / 0.1) == pytest.approx(1.0, abs=0.06)


def test_kld_uses_many_particles_when_uncertain_and_few_when_converged() -> None:
    m = room()
    cfg = FilterConfig(variant="kld", n_particles=3000, kld_min_particles=100)
    pf = ParticleFilter(m, cfg, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    truth = np.array([3.5, 7.5, 0.0])
    pf.update(reading_at(truth, rng, std=3.0))  # a vague first reading: spread belief
    spread_n = pf.particles.shape[0]
    for _ in range(15):
        pf.predict([0.0, 0.0, 0.0], 0.1)
        pf.update(reading_at(truth, rng))
    converged_n = pf.particles.shape[0]
    assert spread_n > 2 * converged_n
    assert 100 <= converged_n <= 3000


def test_augmented_mcl_recovers_from_a_kidnapping() -> None:
    m = room()
    pf = ParticleFilter(m, FilterConfig(variant="kld", n_particles=2000), np.random.default_rng(0))
    rng = np.random.default_rng(1)
    a, b = np.array([2.5, 2.5, 0.0]), np.array([9.5, 7.5, 0.0])
    for _ in range(20):
        pf.predict([0.0, 0.0, 0.0], 0.1)
        pf.update(reading_at(a, rng))
    assert pf.n_injected == 0 or np.hypot(*(pf.last_estimate.pose[:2] - a[:2])) < 0.5
    errors = []
    for _ in range(80):
        pf.predict([0.0, 0.0, 0.0], 0.1)
        est = pf.update(reading_at(b, rng))
        errors.append(np.hypot(*(est.pose[:2] - b[:2])))
    assert pf.n_injected > 0
    assert max(errors[-10:]) < 0.5


def test_without_injection_the_kidnapped_standard_filter_stays_lost() -> None:
    # the control of the previous test: the same run without random particles
    m = room()
    pf = ParticleFilter(
        m, FilterConfig(variant="standard", n_particles=2000), np.random.default_rng(0)
    )
    rng = np.random.default_rng(1)
    a, b = np.array([2.5, 2.5, 0.0]), np.array([9.5, 7.5, 0.0])
    for _ in range(20):
        pf.predict([0.0, 0.0, 0.0], 0.1)
        pf.update(reading_at(a, rng))
    for _ in range(30):
        pf.predict([0.0, 0.0, 0.0], 0.1)
        est = pf.update(reading_at(b, rng))
    assert np.hypot(*(est.pose[:2] - b[:2])) > 1.0
    assert pf.n_injected == 0


def test_all_particles_in_walls_reinitialises() -> None:
    m = room()
    pf = ParticleFilter(
        m, FilterConfig(variant="standard", n_particles=500), np.random.default_rng(0)
    )
    pf.reset_gaussian([6.5, 5.0, 0.0], np.diag([1e-4, 1e-4, 1e-4]))  # inside the inner wall
    assert not m.is_free(pf.particles[:, :2]).any()
    pf.update(reading_at(np.array([3.5, 7.5]), np.random.default_rng(1)))
    assert pf.n_reinit == 1
    assert m.is_free(pf.particles[:, :2]).all()


def test_reset_gaussian_places_the_cloud_at_the_given_pose() -> None:
    m = room()
    pf = ParticleFilter(
        m, FilterConfig(variant="triple", n_particles=2000), np.random.default_rng(0)
    )
    pf.reset_gaussian([3.0, 7.0, 1.0], np.diag([0.04, 0.09, 0.01]))
    est = estimate(pf.particles)
    assert est.pose == pytest.approx([3.0, 7.0, 1.0], abs=0.03)
    assert np.sqrt(np.diag(est.cov)) == pytest.approx([0.2, 0.3, 0.1], rel=0.1)
    assert pf.initialized


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"variant": "fancy"}, "filter.variant"),
        ({"n_particles": 3}, "filter.n_particles"),
        ({"resampler": "roulette"}, "filter.resampler"),
        ({"roughening_k": -1.0}, "filter.roughening_k"),
        ({"kld_epsilon": 0.0}, "filter.kld_epsilon"),
        ({"alpha_slow": 0.2, "alpha_fast": 0.1}, "filter.alpha_fast"),
    ],
)
def test_invalid_config_names_the_field(kw: dict, field: str) -> None:
    with pytest.raises(FilterConfigError) as e:
        FilterConfig(**kw).validate()
    assert e.value.field == field


def test_config_from_dict_rejects_unknown_keys() -> None:
    cfg = FilterConfig.from_dict({"variant": "kld", "motion": {"speed_std": 0.5}})
    assert cfg.motion.speed_std == 0.5
    with pytest.raises(FilterConfigError) as e:
        FilterConfig.from_dict({"motion": {"speed": 0.5}})
    assert e.value.field == "filter.motion.speed"
    with pytest.raises(FilterConfigError) as e:
        FilterConfig.from_dict({"particles": 10})
    assert e.value.field == "filter.particles"
