"""Map, motion and measurement models against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from msl_localization.errors import MeasurementError
from msl_localization.models import (
    BeaconReading,
    MeasurementModel,
    MotionNoise,
    compose,
    cos_sin_rows,
    likelihood,
    log_likelihood,
    mixture_fisher_information,
    mixture_logpdf,
    motion_work,
    odom_increment,
    position_crb,
    predict_measurement,
    prepare_reading,
    reading_information,
    sample_motion,
    wrap_angle,
)

EXACT = MeasurementModel(min_outlier_prob=0.0, std_scale=1.0, min_std=0.0)


def gauss(x: float, mu: float, s: float) -> float:
    return math.exp(-0.5 * ((x - mu) / s) ** 2) / (s * math.sqrt(2 * math.pi))


def test_range_likelihood_matches_hand_computation() -> None:
    beacons = [[0.0, 0.0], [10.0, 0.0]]
    # particle at (3, 4): distances 5 and sqrt(49 + 16) = sqrt(65)
    reading = BeaconReading.make("range", beacons, [5.2, 8.0], [0.2, 0.4], max_range=20.0)
    ll = log_likelihood(np.array([[3.0, 4.0]]), reading, EXACT, default_range=99.0)
    expected = gauss(5.2, 5.0, 0.2) * gauss(8.0, math.sqrt(65), 0.4)
    assert ll.shape == (1,)
    assert math.exp(ll[0]) == pytest.approx(expected, rel=1e-5)


def test_range_likelihood_with_outlier_mixture_matches_hand_computation() -> None:
    beacons = [[0.0, 0.0], [10.0, 0.0]]
    reading = BeaconReading.make(
        "range", beacons, [5.2, 15.0], 0.2, outlier_prob=0.1, max_range=20.0
    )
    ll = log_likelihood(np.array([[3.0, 4.0]]), reading, EXACT, default_range=99.0)
    eps, width = 0.1, 20.0  # uniform outliers on [0, max_range]
    expected = ((1 - eps) * gauss(5.2, 5.0, 0.2) + eps / width) * (
        (1 - eps) * gauss(15.0, math.sqrt(65), 0.2) + eps / width
    )
    assert math.exp(ll[0]) == pytest.approx(expected, rel=1e-5)


def test_tdoa_likelihood_matches_hand_computation() -> None:
    beacons = [[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]]
    # particle at (3, 4): d = 5, sqrt(65), sqrt(9 + 36) = sqrt(45); reference 0
    h1, h2 = math.sqrt(65) - 5.0, math.sqrt(45) - 5.0
    reading = BeaconReading.make(
        "tdoa", beacons, [0.0, 3.0, 1.5], 0.3, reference=0, outlier_prob=0.2, max_range=15.0
    )
    ll = log_likelihood(np.array([[3.0, 4.0]]), reading, EXACT, default_range=99.0)
    eps, width = 0.2, 30.0  # TDoA outliers uniform on [-max_range, max_range]
    expected = ((1 - eps) * gauss(3.0, h1, 0.3) + eps / width) * (
        (1 - eps) * gauss(1.5, h2, 0.3) + eps / width
    )
    assert math.exp(ll[0]) == pytest.approx(expected, rel=1e-5)


def test_missed_ping_carries_no_information() -> None:
    beacons = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]
    xy = np.array([[3.0, 4.0], [6.0, 2.0]])
    full = BeaconReading.make("range", beacons, [5.1, 8.0, 9.0], 0.3)
    missed = BeaconReading.make("range", beacons, [5.1, np.nan, 9.0], 0.3)
    only = BeaconReading.make("range", [beacons[0], beacons[2]], [5.1, 9.0], 0.3)
    m = MeasurementModel()
    assert not np.allclose(log_likelihood(xy, full, m, 20.0), log_likelihood(xy, missed, m, 20.0))
    np.testing.assert_allclose(
        log_likelihood(xy, missed, m, 20.0), log_likelihood(xy, only, m, 20.0), rtol=1e-6
    )


def test_outlier_floor_keeps_a_far_outlier_from_killing_the_truth() -> None:
    beacons = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]
    truth = np.array([[4.0, 6.0]])
    d = np.hypot(*(truth - np.array(beacons)).T)
    d[1] += 7.0  # one reverberation outlier
    reading = BeaconReading.make("range", beacons, d, 0.1)
    wrong = np.array([[7.0, 6.0]])
    robust = MeasurementModel(min_outlier_prob=0.05)
    assert (
        log_likelihood(truth, reading, robust, 15.0)[0]
        > log_likelihood(wrong, reading, robust, 15.0)[0]
    )
    # the pure Gaussian gives the outlier a 70-sigma penalty
    assert log_likelihood(truth, reading, EXACT, 15.0)[0] < -2000


@pytest.mark.parametrize(
    ("values", "std", "model"),
    [
        ([1.0, 2.0], 0.2, "range"),  # 2 values for 3 beacons
        ([np.nan, np.nan, np.nan], 0.2, "range"),  # all missed
        ([1.0, 2.0, 3.0], [0.2, 0.0, 0.2], "range"),  # zero std
        ([1.0, -2.0, 3.0], 0.2, "range"),  # negative range
        ([1.0, 2.0, np.inf], 0.2, "range"),
        ([np.nan, 2.0, 3.0], 0.2, "tdoa"),  # reference missed
        ([1.0, 2.0, 3.0], 0.2, "sonar"),
    ],
)
def test_malformed_reading_is_rejected(values: list[float], std: object, model: str) -> None:
    with pytest.raises(MeasurementError):
        BeaconReading.make(model, [[0, 0], [1, 0], [0, 1]], values, std)


def test_compose_and_odom_increment_are_inverse() -> None:
    rng = np.random.default_rng(3)
    prev = np.column_stack([rng.normal(size=(50, 2)), rng.uniform(-np.pi, np.pi, 50)])
    curr = np.column_stack([rng.normal(size=(50, 2)), rng.uniform(-np.pi, np.pi, 50)])
    np.testing.assert_allclose(compose(prev, odom_increment(prev, curr)), curr, atol=1e-12)
    # a forward step of 1 m from yaw 90° moves north
    np.testing.assert_allclose(
        compose([1.0, 2.0, np.pi / 2], [1.0, 0.0, 0.0]), [1.0, 3.0, np.pi / 2], atol=1e-12
    )


def test_noise_free_motion_model_applies_the_odometry_increment() -> None:
    rng = np.random.default_rng(0)
    p = np.column_stack([rng.normal(size=(20, 2)), rng.uniform(-3, 3, 20)])
    zero = MotionNoise(0.0, 0.0, 0.0, 0.0, 0.0)
    out = sample_motion(p, [0.3, -0.1, 0.2], 0.1, zero, rng)
    np.testing.assert_allclose(out, compose(p, [0.3, -0.1, 0.2]), atol=1e-6)


def test_motion_noise_scales_with_distance_and_time() -> None:
    rng = np.random.default_rng(1)
    p = np.zeros((20000, 3))
    noise = MotionNoise(
        trans_frac=0.1, rot_frac=0.0, rot_per_m=0.05, speed_std=0.0, yaw_rate_std=0.0
    )
    out = sample_motion(p, [2.0, 0.0, 0.0], 1.0, noise, rng)
    assert out[:, 0].std() == pytest.approx(0.2, rel=0.05)  # 0.1 per metre × 2 m
    assert out[:, 1].std() == pytest.approx(0.2, rel=0.05)
    assert out[:, 2].std() == pytest.approx(0.1, rel=0.05)  # 0.05 rad per metre × 2 m
    diffusion = MotionNoise(0.0, 0.0, 0.0, speed_std=0.5, yaw_rate_std=0.0)
    out = sample_motion(p, [0.0, 0.0, 0.0], 0.2, diffusion, rng)
    assert out[:, 0].std() == pytest.approx(0.1, rel=0.05)  # 0.5 m/s × 0.2 s


def test_wrap_angle_range() -> None:
    a = wrap_angle(np.array([0.0, np.pi + 0.1, -np.pi - 0.1, 7.0, -7.0]))
    np.testing.assert_allclose(
        a, [0.0, -np.pi + 0.1, np.pi - 0.1, 7.0 - 2 * np.pi, -7.0 + 2 * np.pi], atol=1e-12
    )


def test_crb_of_a_symmetric_range_geometry() -> None:
    # At the centre of a square with four corner beacons the unit vectors are
    # at ±45°, ±135°: J = (1/σ²) Σ u uᵀ = (2/σ²) I, so the CRB is σ²/2 · I.
    s = 0.2
    beacons = [[0, 0], [10, 0], [10, 10], [0, 10]]
    reading = BeaconReading.make("range", beacons, [7.0] * 4, s)
    crb = position_crb([[5.0, 5.0]], reading)
    np.testing.assert_allclose(crb[0], np.eye(2) * s**2 / 2, rtol=1e-9)
    # one missed ping: fewer beacons, a larger bound
    missed = BeaconReading.make("range", beacons, [7.0, np.nan, 7.0, 7.0], s)
    assert np.trace(position_crb([[5.0, 5.0]], missed)[0]) > np.trace(crb[0])


def test_crb_is_infinite_for_a_degenerate_geometry() -> None:
    # one beacon: only the radial direction is observable
    reading = BeaconReading.make("range", [[0.0, 0.0]], [5.0], 0.2)
    assert np.isinf(position_crb([[3.0, 4.0]], reading)).all()


def test_outliers_reduce_the_fisher_information() -> None:
    s = 0.2
    assert mixture_fisher_information(s, 0.0, 30.0) == pytest.approx(1 / s**2)
    i_small = mixture_fisher_information(s, 0.05, 30.0)
    i_large = mixture_fisher_information(s, 0.3, 30.0)
    assert 1 / s**2 > i_small > i_large > 0
    # with negligible outlier density the value tends to (1 - eps)/σ²
    assert mixture_fisher_information(s, 0.1, 1e9) == pytest.approx(0.9 / s**2, rel=1e-3)


def test_reading_information_is_the_inverse_of_the_crb_of_the_filters_model() -> None:
    beacons = [[0, 0], [12, 0], [12, 10], [0, 10]]
    model = MeasurementModel()  # the filter's floors: min std, min outlier probability
    for kind, values in (("range", [7.0, np.nan, 6.0, 8.0]), ("tdoa", [0.0, 1.0, -2.0, 0.5])):
        reading = BeaconReading.make(kind, beacons, values, 0.15, outlier_prob=0.1, max_range=20)
        prep = prepare_reading(reading, model, 15.6)
        jxx, jxy, jyy = reading_information(3.0, 4.0, prep)
        crb = position_crb([[3.0, 4.0]], reading, model, 15.6)[0]
        np.testing.assert_allclose(np.linalg.inv([[jxx, jxy], [jxy, jyy]]), crb, rtol=1e-9)


def test_float32_linear_likelihood_matches_the_float64_mixture() -> None:
    rng = np.random.default_rng(4)
    beacons = [[0, 0], [12, 0], [12, 10], [0, 10]]
    reading = BeaconReading.make(
        "range", beacons, [7.0, 5.0, np.nan, 9.0], 0.2, outlier_prob=0.05, max_range=20
    )
    model = MeasurementModel()
    prep = prepare_reading(reading, model, 15.6)
    assert prep.geometry.linear
    xy = rng.uniform(0, 10, (500, 2))
    fast = np.log(likelihood(xy, prep).astype(float))
    std, eps, width = model.effective(reading, 15.6)
    present = ~np.isnan(reading.values)
    h = predict_measurement(xy, reading)[:, present]
    slow = mixture_logpdf(reading.values[present] - h, std[present], eps, width).sum(axis=1)
    np.testing.assert_allclose(fast, slow, rtol=1e-5, atol=1e-5)


def test_many_beacons_take_the_log_path_and_do_not_underflow() -> None:
    # 60 beacons with tiny outlier floors: the product of the factors would
    # underflow float32, so the float64 log-domain sum is used
    rng = np.random.default_rng(5)
    beacons = rng.uniform(0, 50, (60, 2))
    truth = np.array([20.0, 20.0])
    d = np.hypot(*(truth - beacons).T)
    reading = BeaconReading.make("range", beacons, d + 30.0, 0.05, max_range=100.0)
    model = MeasurementModel(min_outlier_prob=1e-6)
    prep = prepare_reading(reading, model, 100.0)
    assert not prep.geometry.linear
    ll = log_likelihood(np.array([truth, truth + 1.0]), reading, model, 100.0, prep)
    assert np.isfinite(ll).all() and ll[0] < -1000


def test_reading_geometry_is_reused_for_readings_like_the_last() -> None:
    beacons = [[0, 0], [12, 0], [12, 10], [0, 10]]
    cache: dict = {}
    a = prepare_reading(BeaconReading.make("range", beacons, [7.0, 5.0, 6.0, 9.0], 0.2),
                        MeasurementModel(), 15.6, cache)
    b = prepare_reading(BeaconReading.make("range", beacons, [6.0, 4.0, 7.0, 8.0], 0.2),
                        MeasurementModel(), 15.6, cache)
    c = prepare_reading(BeaconReading.make("range", beacons, [6.0, np.nan, 7.0, 8.0], 0.2),
                        MeasurementModel(), 15.6, cache)
    assert a.geometry is b.geometry and c.geometry is not a.geometry
    assert c.geometry.used == (0, 2, 3)
    np.testing.assert_array_equal(b.z[:, 0], [6.0, 4.0, 7.0, 8.0])


def test_motion_with_a_reused_work_array_equals_the_plain_call() -> None:
    p = np.asfortranarray(np.column_stack([np.random.default_rng(0).normal(size=(300, 2)),
                                           np.random.default_rng(1).uniform(-3, 3, 300)]))
    noise = MotionNoise()
    a = sample_motion(p, [0.3, -0.1, 0.2], 0.1, noise, np.random.default_rng(7), (0.01, 0, 0))
    work = motion_work(300)
    cos_sin_rows(p[:, 2], work[3:5])
    b = sample_motion(p, (0.3, -0.1, 0.2), 0.1, noise, np.random.default_rng(7), (0.01, 0, 0),
                      None, work)
    np.testing.assert_array_equal(a, b)
    assert np.all(np.abs(a[:, 2]) <= np.pi)
