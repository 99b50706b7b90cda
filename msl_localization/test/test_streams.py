"""The filter's counter-based random stream (msl_localization.streams) and its kernels.

The numpy functions of :mod:`msl_localization.streams` are the reference;
the kernels must give bit-identical variates for the same key. The
distributions are checked against their exact laws on large seeded samples
(Kolmogorov–Smirnov distance against a generous bound, moments).
"""

from __future__ import annotations

import math
from itertools import permutations

import numpy as np
import pytest

from msl_localization import kernels, streams

needs_kernels = pytest.mark.skipif(not kernels.ENABLED, reason="numba kernels disabled")
KEYS = [0, 1, 2**63 + 12345, 2**64 - 1, 0x9E3779B97F4A7C15]


def ks_distance(x: np.ndarray, cdf) -> float:
    x = np.sort(np.asarray(x, dtype=np.float64))
    n = x.size
    f = cdf(x)
    return float(max(np.max(np.arange(1, n + 1) / n - f), np.max(f - np.arange(n) / n)))


def normal_cdf(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.vectorize(math.erf)(x / math.sqrt(2.0)))


def test_key_comes_from_the_generator_and_advances_it_by_one_word() -> None:
    a, b = np.random.default_rng(7), np.random.default_rng(7)
    k = streams.draw_key(a)
    assert isinstance(k, np.uint64)
    assert int(k) == int(b.bit_generator.random_raw())
    assert a.random() == b.random()  # both Generators are in the same state afterwards


def test_words_are_splitmix64() -> None:
    # the published SplitMix64 sequence from seed 0 (first outputs)
    w = streams.words(0, 3)
    assert [int(x) for x in w] == [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]


@pytest.mark.parametrize("n", [1, 2, 3, 10, 1001])
def test_uniforms_are_in_the_half_open_unit_interval_on_the_24_bit_grid(n: int) -> None:
    u = streams.uniforms24(123, n)
    assert u.dtype == np.float32 and u.shape == (n,)
    assert np.all(u > 0) and np.all(u <= 1)
    assert np.all(u * 2**24 == np.rint(u * 2**24))
    # a prefix of a longer stream of the same halves
    a, b = streams.halves(123, (n + 1) // 2)
    np.testing.assert_array_equal(u, np.concatenate([a, b])[:n])


def test_log32_and_cos32_are_accurate() -> None:
    v = (np.arange(1, 1 << 24, 7)).astype(np.float32) * np.float32(2.0**-24)
    ref = np.log(v.astype(np.float64))
    got = streams.log32(v).astype(np.float64)
    assert np.max(np.abs(got - ref) / np.maximum(np.abs(ref), 1e-3)) < 2e-7
    assert np.max(np.abs(got - ref)) < 1e-6
    x = np.linspace(-2 * math.pi, 2 * math.pi, 100001).astype(np.float32)
    assert np.max(np.abs(streams.cos32(x) - np.cos(x.astype(np.float64)))) < 2e-7


def test_normals_have_the_standard_normal_law() -> None:
    z = streams.normals32(2024, 200_000).astype(np.float64)
    assert abs(z.mean()) < 5 / math.sqrt(z.size)
    assert abs(z.var() - 1.0) < 5 * math.sqrt(2.0 / z.size)
    assert abs(np.mean(z**4) - 3.0) < 0.05
    assert np.max(np.abs(z)) <= 5.78
    assert ks_distance(z[:20000], normal_cdf) < 1.63 / math.sqrt(20000)  # KS at 1 %
    # the cos and sin halves are uncorrelated
    h = z.size // 2
    assert abs(np.corrcoef(z[:h], z[h:])[0, 1]) < 5 / math.sqrt(h)


def test_exponentials_have_the_standard_exponential_law() -> None:
    e = streams.exponentials(99, 200_000)
    assert e.dtype == np.float64 and np.all(e >= 0)
    assert abs(e.mean() - 1.0) < 5 / math.sqrt(e.size)
    assert abs(e.var() - 1.0) < 5 * math.sqrt(8.0 / e.size)
    assert ks_distance(e[:20000], lambda x: 1.0 - np.exp(-x)) < 1.63 / math.sqrt(20000)


def test_permutations_are_uniform() -> None:
    counts = dict.fromkeys(permutations(range(3)), 0)
    rng = np.random.default_rng(3)
    trials = 6000
    for _ in range(trials):
        counts[tuple(streams.permutation(streams.draw_key(rng), 3).tolist())] += 1
    expected = trials / 6
    chi2 = sum((c - expected) ** 2 / expected for c in counts.values())
    assert chi2 < 20.5  # chi-square, 5 degrees of freedom, p = 0.001
    p = streams.permutation(5, 1000)
    assert sorted(p.tolist()) == list(range(1000))
    assert streams.permutation(5, 1).tolist() == [0]


@needs_kernels
@pytest.mark.parametrize("key", KEYS)
@pytest.mark.parametrize("n", [1, 2, 3, 1001, 3000])
def test_kernel_streams_are_bit_identical_to_the_numpy_reference(key: int, n: int) -> None:
    k = np.uint64(key)
    e = np.empty(n)
    kernels.exponentials_into(k, e)
    np.testing.assert_array_equal(e, streams.exponentials(k, n))
    z = np.empty(n, dtype=np.float32)
    kernels.normals_into(k, z)
    np.testing.assert_array_equal(z, streams.normals32(k, n))
    np.testing.assert_array_equal(kernels.permutation(k, n), streams.permutation(k, n))
    u = np.empty(n, dtype=np.float32)
    kernels.uniforms_into(np.array([key], dtype=np.uint64), u)
    np.testing.assert_array_equal(u, streams.uniforms24(k, n))


@needs_kernels
def test_motion_kernel_uses_the_stream_normals() -> None:
    rng = np.random.default_rng(0)
    n = 500
    q = np.ascontiguousarray(rng.normal(size=(3, n)))
    cs = np.ascontiguousarray(np.vstack([np.cos(q[2]), np.sin(q[2])]).astype(np.float32))
    z = np.empty((3, n), dtype=np.float32)
    got = np.empty((3, n))
    kernels.motion_into(q, cs, np.array([77], dtype=np.uint64), 0.1, 0.2, 0.3, 0.5, -0.1, 0.05,
                        z, got)
    zr = streams.normals32(77, 3 * n).reshape(3, n)
    np.testing.assert_array_equal(z, zr)
    c, s = cs.astype(np.float64)
    z64 = zr.astype(np.float64)
    ref = np.vstack([q[0] + (0.1 * z64[0] + 0.5 * c - -0.1 * s),
                     q[1] + (0.2 * z64[1] + -0.1 * c + 0.5 * s),
                     q[2] + (0.3 * z64[2] + 0.05)])
    ref[2] -= 2 * np.pi * np.rint(ref[2] / (2 * np.pi))
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)


def test_same_generator_seed_gives_the_same_filter_draws() -> None:
    from msl_localization.resampling import multinomial

    w = np.random.default_rng(1).random(300)
    a = multinomial(w, np.random.default_rng(11))
    b = multinomial(w, np.random.default_rng(11))
    c = multinomial(w, np.random.default_rng(12))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
