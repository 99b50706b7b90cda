"""Resampling wrappers: filterpy's rules on the filter's Generator; the residual fix."""

from __future__ import annotations

import numpy as np
import pytest

from msl_localization.resampling import (
    CUMSUM_RESAMPLERS,
    RESAMPLERS,
    filterpy_reference,
    indices_from_positions,
    multinomial,
    residual,
    sorted_uniforms,
    systematic,
)

WEIGHTS = np.array([0.05, 0.3, 0.0, 0.15, 0.25, 0.1, 0.0, 0.15])


def copy_counts(idx: np.ndarray, n: int) -> np.ndarray:
    return np.bincount(idx, minlength=n)


@pytest.mark.parametrize("seed", range(5))
def test_same_indices_as_filterpy_for_the_same_uniforms(seed: int) -> None:
    rng = np.random.default_rng(seed)
    w = rng.random(200) ** 3
    w /= w.sum()
    n = w.size
    c = np.cumsum(w)
    u = rng.random(n)
    np.testing.assert_array_equal(
        indices_from_positions(c, u), filterpy_reference("multinomial", w, u)
    )
    np.testing.assert_array_equal(
        indices_from_positions(c, (u + np.arange(n)) / n), filterpy_reference("stratified", w, u)
    )
    np.testing.assert_array_equal(
        indices_from_positions(c, (u[0] + np.arange(n)) / n),
        filterpy_reference("systematic", w, u[:1]),
    )


@pytest.mark.parametrize("name", sorted(RESAMPLERS))
def test_resampling_preserves_expected_copy_counts(name: str) -> None:
    rng = np.random.default_rng(42)
    fn = RESAMPLERS[name]
    n = WEIGHTS.size
    trials = 4000
    counts = np.array([copy_counts(fn(WEIGHTS, rng, None), n) for _ in range(trials)])
    assert (counts.sum(axis=1) == n).all()
    # E[copies_i] = n·w_i; 5-sigma bound of the mean for a multinomial count
    sd = np.sqrt(n * WEIGHTS * (1 - WEIGHTS) / trials)
    np.testing.assert_array_less(np.abs(counts.mean(axis=0) - n * WEIGHTS), 5 * sd + 1e-12)


@pytest.mark.parametrize("name", sorted(RESAMPLERS))
def test_zero_weight_particles_are_never_selected(name: str) -> None:
    rng = np.random.default_rng(7)
    w = np.zeros(1000)
    w[[3, 500, 999]] = [0.2, 0.5, 0.3]
    for _ in range(50):
        idx = RESAMPLERS[name](w, rng, None)
        assert set(np.unique(idx)) <= {3, 500, 999}
    w2 = np.array([0.0, 1.0, 0.0])  # trailing zero weight, round-off safe
    assert (RESAMPLERS[name](w2, rng, 1000) == 1).all()


def test_systematic_copies_are_floor_or_ceil_of_n_w() -> None:
    rng = np.random.default_rng(0)
    n = WEIGHTS.size
    for _ in range(500):
        c = copy_counts(systematic(WEIGHTS, rng), n)
        assert (c >= np.floor(n * WEIGHTS)).all() and (c <= np.ceil(n * WEIGHTS)).all()


def test_residual_gives_at_least_the_integer_part_of_n_w() -> None:
    rng = np.random.default_rng(0)
    w = np.array([0.375, 0.375, 0.125, 0.125])
    for _ in range(200):
        c = copy_counts(residual(w, rng), 4)
        assert (c >= np.floor(4 * w)).all()


def test_filterpy_residual_bug_biases_the_copy_counts_and_the_fix_does_not() -> None:
    # N·w = (1.5, 1.5, 0.5, 0.5): one deterministic copy of particles 0 and 1,
    # the other two draws ∝ the residuals (0.5, 0.5, 0.5, 0.5). filterpy
    # computes the residual as w - floor(N·w) = (-0.625, -0.625, 0.125, 0.125):
    # negative "weights" whose cumulative sum is not monotone.
    w = np.array([0.375, 0.375, 0.125, 0.125])
    rng = np.random.default_rng(1)
    trials = 3000
    fp = np.array(
        [copy_counts(filterpy_reference("residual", w, rng.random(4)), 4) for _ in range(trials)]
    )
    ours = np.array([copy_counts(residual(w, rng), 4) for _ in range(trials)])
    expected = 4 * w
    assert np.abs(ours.mean(axis=0) - expected).max() < 0.05
    # filterpy: particles 2 and 3 get (almost) no copies instead of 0.5 each
    assert fp.mean(axis=0)[2:].max() < 0.2
    assert np.abs(fp.mean(axis=0) - expected).max() > 0.3


def test_draws_come_from_the_given_generator_only() -> None:
    # The legacy global state is what filterpy uses; the wrappers must neither
    # depend on it nor advance it. (The test restores it.)
    saved = np.random.get_state()  # noqa: NPY002
    try:
        np.random.seed(0)  # noqa: NPY002
        a = [f(WEIGHTS, np.random.default_rng(5), None) for f in RESAMPLERS.values()]
        np.random.seed(123)  # noqa: NPY002
        b = [f(WEIGHTS, np.random.default_rng(5), None) for f in RESAMPLERS.values()]
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
        before = np.random.get_state()[1].copy()  # noqa: NPY002
        for f in RESAMPLERS.values():
            f(WEIGHTS, np.random.default_rng(0), None)
        np.testing.assert_array_equal(np.random.get_state()[1], before)  # noqa: NPY002
    finally:
        np.random.set_state(saved)  # noqa: NPY002


def test_sorted_uniforms_are_sorted_and_uniform() -> None:
    u = sorted_uniforms(np.random.default_rng(0), 20000)
    assert (np.diff(u) >= 0).all() and 0 < u[0] and u[-1] < 1
    # Kolmogorov–Smirnov distance to U(0, 1)
    ks = np.max(np.abs(u - np.arange(1, u.size + 1) / u.size))
    assert ks < 1.63 / np.sqrt(u.size)  # 1 % level


def test_output_size_can_differ_from_the_input_size() -> None:
    rng = np.random.default_rng(0)
    for fn in RESAMPLERS.values():
        assert fn(WEIGHTS, rng, 3).shape == (3,)
        assert fn(WEIGHTS, rng, 50).shape == (50,)


def test_invalid_weights_raise() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError):
        multinomial(np.zeros(4), rng)
    with pytest.raises(ValueError):
        systematic(np.array([np.nan, 1.0]), rng)


@pytest.mark.parametrize("name", sorted(RESAMPLERS))
def test_cumsum_resamplers_draw_the_same_indices_as_the_weight_resamplers(name: str) -> None:
    w = np.random.default_rng(3).random(500) ** 4
    w[::7] = 0.0
    a = RESAMPLERS[name](w.astype(np.float32), np.random.default_rng(11), 400)
    b = CUMSUM_RESAMPLERS[name](np.cumsum(w.astype(np.float32), dtype=float),
                                np.random.default_rng(11), 400)
    np.testing.assert_array_equal(a, b)
    assert a.size == 400 and np.all(w[a] > 0)
