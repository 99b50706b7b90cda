"""The filter loop and its variants: weights, estimate, determinism, convergence."""

from __future__ import annotations

import math

import numpy as np
import pytest

from msl_localization import streams
from msl_localization.errors import FilterConfigError
from msl_localization.filters import (
    VARIANTS,
    FilterConfig,
    FreeLookup,
    ParticleFilter,
    best_batch,
    ess_fraction,
    estimate,
    floor_covariance,
    information_floor,
    kld_bound,
    take_rows,
    tempering_step,
)
from msl_localization.models import (
    BeaconReading,
    GridMap,
    MeasurementModel,
    compose,
    log_likelihood,
    position_crb,
)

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
        ({"ess_threshold": 1.0}, "filter.ess_threshold"),
        ({"stage_ess": 0.0}, "filter.stage_ess"),
        ({"max_stages": 0}, "filter.max_stages"),
        ({"mcmc_moves": -1}, "filter.mcmc_moves"),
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


# ------------------------------------------------------------ honest covariance


def random_spd(rng: np.random.Generator, n: int, scale: float) -> np.ndarray:
    a = rng.normal(size=(n, n)) * scale
    return a @ a.T + np.eye(n) * 1e-6 * scale


def test_floored_covariance_dominates_both_the_particles_and_the_floor() -> None:
    rng = np.random.default_rng(0)
    for _ in range(300):
        c = random_spd(rng, 3, rng.uniform(0.01, 1.0))
        f = random_spd(rng, 2, rng.uniform(0.01, 1.0))
        f_yaw = float(rng.uniform(0, 0.5))
        r = floor_covariance(c, (f[0, 0], f[0, 1], f[1, 1]), f_yaw)
        np.testing.assert_allclose(r, r.T, atol=1e-12)
        assert np.linalg.eigvalsh(r - c).min() > -1e-9  # R ⪰ C
        assert np.linalg.eigvalsh(r[:2, :2] - f).min() > -1e-9  # R_xy ⪰ F
        assert r[2, 2] >= f_yaw - 1e-12
    # a covariance above the floor is published unchanged (the same object)
    big = np.diag([1.0, 1.0, 1.0])
    assert floor_covariance(big, (0.1, 0.0, 0.1), 0.01) is big
    # a collapsed set publishes exactly the floor
    r = floor_covariance(np.zeros((3, 3)), (0.04, 0.01, 0.09), 0.02)
    np.testing.assert_allclose(r, [[0.04, 0.01, 0], [0.01, 0.09, 0], [0, 0, 0.02]], atol=1e-12)


def test_information_floor_is_one_kalman_correction_of_the_process_noise() -> None:
    q = (0.01, 0.02)
    j = (80.0, 10.0, 50.0)
    expected = np.linalg.inv(np.diag(1 / np.array(q)) + np.array([[j[0], j[1]], [j[1], j[2]]]))
    np.testing.assert_allclose(information_floor(q, j), expected[[0, 0, 1], [0, 1, 1]])


def test_collapsed_first_pose_publishes_at_least_the_crb() -> None:
    # the example: preprocessed_triple's first pose had an xy variance of
    # ~1e-29 m² (one distinct particle left) and an error of 0.34 m
    truth = np.array([3.5, 7.5])
    m = room()
    raw_traces = []
    for seed in range(5):
        pf = ParticleFilter(
            m, FilterConfig(variant="preprocessed_triple"), np.random.default_rng(seed)
        )
        reading = reading_at(truth, np.random.default_rng(seed + 50))
        est = pf.update(reading)
        raw = est.particle_cov if est.particle_cov is not None else est.cov
        raw_traces.append(np.trace(raw[:2, :2]))
        crb = position_crb([est.pose[:2]], reading, MeasurementModel(), m.diagonal)[0]
        # uniform prior over the map: (Q0⁻¹ + J)⁻¹ is within 1 % of the CRB here
        assert np.linalg.eigvalsh(est.cov[:2, :2] - 0.99 * crb).min() > -1e-12
    assert min(raw_traces) < 1e-20  # the particle set itself did collapse


def calibration(variant: str, floor: bool, seeds: int = 12) -> float:
    """Fraction of tracking steps whose error lies inside the published 95 % ellipse."""
    inside = []
    for seed in range(seeds):
        m = room()
        cfg = FilterConfig(variant=variant, n_particles=1000, cov_floor=floor)
        pf = ParticleFilter(m, cfg, np.random.default_rng(seed))
        rng = np.random.default_rng(seed + 1000)
        truth = np.array([2.5, 2.5, 0.3])
        for k in range(40):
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
            if k >= 10:
                err = est.pose[:2] - truth[:2]
                inside.append(err @ np.linalg.solve(est.cov[:2, :2], err) <= 5.991)
    return float(np.mean(inside))


@pytest.mark.slow
def test_floor_restores_calibration_of_the_over_confident_variants() -> None:
    # k roulette passes sample from prior·L^k: their particle covariance is too small
    raw, floored = calibration("triple", False), calibration("triple", True)
    assert raw < 0.8 and floored > raw + 0.1
    assert calibration("tempered_augmented", True) >= 0.9
    assert calibration("standard", True) >= 0.9


# ------------------------------------------------------------ tempered variant


def exact_posterior(reading: BeaconReading, m: GridMap) -> tuple[np.ndarray, np.ndarray]:
    """Mean and xy covariance of the first-reading posterior on a 2 cm grid (uniform prior)."""
    xs = np.arange(0.01, m.width, 0.02)
    ys = np.arange(0.01, m.height, 0.02)
    gx, gy = np.meshgrid(xs, ys)
    g = np.column_stack([gx.ravel(), gy.ravel()])
    ll = log_likelihood(g, reading, MeasurementModel(), m.diagonal)
    ll[~m.is_free(g)] = -np.inf
    w = np.exp(ll - ll.max())
    w /= w.sum()
    mu = w @ g
    return mu, ((g - mu) * w[:, None]).T @ (g - mu)


def test_tempered_first_correction_samples_the_bayes_posterior_not_l_cubed() -> None:
    m = room()
    for seed in range(3):
        reading = reading_at(np.array([3.5, 7.5]), np.random.default_rng(100 + seed), std=0.3)
        mu, cov = exact_posterior(reading, m)
        ratios = {}
        for variant in ("tempered_augmented", "triple"):
            pf = ParticleFilter(
                m, FilterConfig(variant=variant, n_particles=4000), np.random.default_rng(seed)
            )
            pf.update(reading)
            e = estimate(pf.particles)
            ratios[variant] = np.trace(e.cov[:2, :2]) / np.trace(cov)
            if variant == "tempered_augmented":
                assert pf.last_stages > 1  # a global belief: corrected in stages
                assert np.hypot(*(e.pose[:2] - mu)) < 0.05
        assert 0.8 < ratios["tempered_augmented"] < 1.2, ratios
        assert ratios["triple"] < 0.6, ratios  # L³: about a third


def test_tempered_variant_uses_one_pass_while_tracking() -> None:
    errors, pf = run("tempered_augmented", seed=3, steps=40)
    assert pf.n_tempered >= 1  # the global start
    assert errors[-5:].max() < 0.5
    stages = []
    m = pf.map
    rng = np.random.default_rng(9)
    truth = pf.last_estimate.pose.copy()
    for _ in range(10):
        pf.predict([0.0, 0.0, 0.0], 0.1)
        pf.update(reading_at(truth, rng))
        stages.append(pf.last_stages)
    assert stages == [1] * 10 and m is pf.map


def test_tempering_step_keeps_the_stage_ess_at_the_target() -> None:
    rng = np.random.default_rng(2)
    logl = -0.5 * (rng.normal(size=2000) * 30.0) ** 2  # a sharp likelihood
    logl[:100] = -np.inf  # particles in walls
    d = tempering_step(logl, 1.0, 0.5)
    assert 0 < d < 1
    w = np.exp(d * (logl - logl[np.isfinite(logl)].max()))
    assert ess_fraction(w) == pytest.approx(0.5, abs=0.05)
    assert tempering_step(np.zeros(100), 0.7, 0.5) == 0.7  # flat: the whole remainder
    assert ess_fraction(np.ones(10)) == 1.0
    assert ess_fraction([1.0, 0, 0, 0]) == 0.25


def test_multimodal_belief_publishes_its_densest_mode_with_the_spread_in_the_covariance() -> None:
    rng = np.random.default_rng(1)
    a = np.column_stack([rng.normal(3.0, 0.1, 600), rng.normal(3.0, 0.1, 600), np.zeros(600)])
    b = np.column_stack([rng.normal(9.0, 0.1, 400), rng.normal(7.0, 0.1, 400), np.zeros(400)])
    p = np.asfortranarray(np.vstack([a, b]))
    pf = ParticleFilter(room(), FilterConfig(variant="tempered_augmented"), rng)
    mean_est = estimate(p)
    spread = p.max(axis=0) - p.min(axis=0)
    est = pf._mode_estimate(p, mean_est, spread)
    assert np.hypot(*(est.pose[:2] - [3.0, 3.0])) < 0.05  # not the mean (5.4, 4.6)
    # the mean squared error of that pose under the whole belief: 0.4 · (6² + 4²) ≈ 20.8
    assert np.trace(est.cov[:2, :2]) == pytest.approx(0.4 * 52 + 0.02, rel=0.05)
    # a unimodal set keeps its plain mean
    single = np.asfortranarray(a)
    e1 = estimate(single)
    assert pf._mode_estimate(single, e1, single.max(0) - single.min(0)) is e1


def test_a_missed_ping_does_not_trigger_injection_in_the_tempered_variant() -> None:
    m = room()
    pf = ParticleFilter(m, FilterConfig(variant="tempered_augmented"), np.random.default_rng(0))
    rng = np.random.default_rng(1)
    truth = np.array([2.5, 2.5])
    for _ in range(40):
        pf.predict([0.0, 0.0, 0.0], 0.1)
        pf.update(reading_at(truth, rng))
    before = pf.n_injected
    for _ in range(30):  # beacon 2 stops answering
        r = reading_at(truth, rng)
        values = r.values.copy()
        values[2] = np.nan
        pf.predict([0.0, 0.0, 0.0], 0.1)
        pf.update(BeaconReading.make("range", BEACONS, values, 0.15, max_range=20.0))
    assert pf.n_injected == before
    assert np.hypot(*(pf.last_estimate.pose[:2] - truth)) < 0.3


# ------------------------------------------------------------ fast paths


def test_free_lookup_matches_the_grid_map_away_from_cell_borders() -> None:
    rng = np.random.default_rng(3)
    for grid_map in (room(), GridMap(rng.random((13, 7)) < 0.3, 0.5, (-3.2, 1.7))):
        lookup = FreeLookup(grid_map)
        xy = np.column_stack([rng.uniform(-10, 20, 50000), rng.uniform(-10, 20, 50000)])
        xy[:4] = [[np.nan, 1.0], [np.inf, 1.0], [1e30, 1.0], [1.0, -1e30]]
        cell = (xy - np.array(grid_map.origin)) / grid_map.resolution
        with np.errstate(invalid="ignore"):
            near = np.abs(cell - np.rint(cell)).min(axis=1) < 1e-3
        got = lookup(xy.T.astype(np.float32)) == 1.0
        expected = grid_map.is_free(xy)
        np.testing.assert_array_equal(got[~near], expected[~near])


def test_kld_sampling_stops_where_the_sequential_fox_rule_stops() -> None:
    import copy

    m = room()
    cfg = FilterConfig(variant="kld", n_particles=800, kld_min_particles=30)
    pf = ParticleFilter(m, cfg, np.random.default_rng(4))
    rng = np.random.default_rng(5)
    for spread in (0.3, 1.5, 6.0):
        p = np.asfortranarray(np.column_stack([
            np.clip(rng.normal(4.5, spread, 800), 1.01, 10.99),
            np.clip(rng.normal(7.5, spread, 800), 1.01, 8.99),
            rng.uniform(-np.pi, np.pi, 800),
        ]))
        w = rng.random(800)
        c = w.cumsum()
        twin = copy.deepcopy(pf.rng)
        got = pf._kld_indices(p, c)
        # the same draws, replayed one by one with a set of bins (Fox 2003)
        s = np.cumsum(streams.exponentials(streams.draw_key(twin), 801))
        idx = np.minimum(np.searchsorted(c, s[:-1] * (c[-1] / s[-1]), side="right"), 799)
        order = streams.permutation(streams.draw_key(twin), 800)
        bins: set[tuple[int, int, int]] = set()
        stop = 800
        for n, j in enumerate(order, start=1):
            x, y, th = p[idx[j]]
            bins.add((int(x // 0.5), int(y // 0.5), int((th + np.pi) // math.radians(10))))
            if n >= max(kld_bound(len(bins), cfg.kld_epsilon, cfg.kld_z), cfg.kld_min):
                stop = n
                break
        assert got.size == stop
        np.testing.assert_array_equal(np.sort(got), np.sort(idx[order[:stop]]))


def test_take_rows_keeps_the_filter_layout() -> None:
    p = np.asfortranarray(np.arange(30.0).reshape(10, 3))
    out = take_rows(p, np.array([3, 3, 0]))
    np.testing.assert_array_equal(out, p[[3, 3, 0]])
    assert out.flags.f_contiguous
