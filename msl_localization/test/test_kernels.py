"""The numba kernels compute what the numpy reference path computes.

Each test runs one primitive twice on the same seeded inputs (and the same
random draws): once through :mod:`msl_localization.kernels`, once with the
kernels switched off (``kernels.ENABLED = False``: the numpy reference).

Tolerances: index results (resampling, KLD) must be identical. float64
results differ only by summation order (1e-12 relative). The motion kernel
adds the noise and increment in float64 where numpy uses a float32 matrix
product: 1e-5 m / rad for increments of ~1 m. float32 paths (weights; the
cos/sin rows): 1e-5 relative (the kernel's polynomial ``exp`` is within
1e-6 of numpy's, tested); the
circular mean yaw comes from float32 cos/sin sums (numpy: float32 dot,
kernel: float64 accumulation): 1e-5 rad on concentrated sets.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from test_filters import BEACONS, room  # the same room and beacons as the filter tests

from msl_localization import kernels
from msl_localization.filters import FilterConfig, ParticleFilter, _summary
from msl_localization.models import (
    BeaconReading,
    MotionNoise,
    cos_sin_rows,
    sample_motion,
)
from msl_localization.resampling import multinomial_cumsum

pytestmark = pytest.mark.skipif(not kernels.ENABLED, reason="numba kernels disabled")



def particles(n: int, rng: np.random.Generator, yaw_center: float = 0.0) -> np.ndarray:
    """``(n, 3)`` Fortran-ordered poses over (and a bit beyond) the room, yaw about a centre."""
    p = np.column_stack([
        rng.uniform(-1.0, 13.0, n),
        rng.uniform(-1.0, 11.0, n),
        np.angle(np.exp(1j * (yaw_center + rng.normal(0.0, 0.4, n)))),
    ])
    return np.asfortranarray(p)


def numpy_path(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(kernels, "ENABLED", False)


def wrapped_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))


@pytest.mark.parametrize("n", [1, 7, 1000])
@pytest.mark.parametrize("yaw_center", [0.0, math.pi, -3.1])
def test_motion_kernel_equals_numpy_and_wraps_yaw(
    monkeypatch: pytest.MonkeyPatch, n: int, yaw_center: float
) -> None:
    p = particles(n, np.random.default_rng(n), yaw_center)
    noise = MotionNoise()
    for delta, extra in [((0.3, -0.05, 0.2), None), ((0.0, 0.0, 0.0), (0.1, 0.2, 0.3)),
                         ((-1.0, 0.4, -3.0), (0.0, 0.0, 0.5))]:
        got = sample_motion(p, delta, 0.1, noise, np.random.default_rng(5), extra)
        with monkeypatch.context() as mp:
            numpy_path(mp)
            ref = sample_motion(p, delta, 0.1, noise, np.random.default_rng(5), extra)
        assert got.shape == ref.shape == (n, 3)
        assert got.flags.f_contiguous
        np.testing.assert_allclose(got[:, :2], ref[:, :2], rtol=0, atol=1e-5)
        assert np.max(np.abs(wrapped_diff(got[:, 2], ref[:, 2]))) < 1e-5
        assert np.all(np.abs(got[:, 2]) <= math.pi)


def make_reading(model: str, rng: np.random.Generator, missing: bool = False) -> BeaconReading:
    xy = np.array([4.0, 6.0])
    d = np.hypot(*(xy - BEACONS).T) + rng.normal(0, 0.2, 4)
    if model == "tdoa":
        d = d - d[1]
    if missing:
        d[3] = np.nan
    return BeaconReading.make(model, BEACONS, d, 0.2, reference=1, outlier_prob=0.05,
                              max_range=20.0)


@pytest.mark.parametrize("model", ["range", "tdoa"])
@pytest.mark.parametrize("missing", [False, True])
@pytest.mark.parametrize("n", [1, 1000])
def test_weights_kernel_equals_numpy_and_zeroes_off_map_and_nan(
    monkeypatch: pytest.MonkeyPatch, model: str, missing: bool, n: int
) -> None:
    rng = np.random.default_rng(3)
    p = particles(n, rng)
    if n > 1:  # walls, off the map on every side, NaN
        p[:6, :2] = [[0.5, 5.0], [6.5, 4.5], [-0.5, 5.0], [13.0, 5.0], [5.0, -3.0], [5.0, 10.2]]
        p[6, 0] = np.nan
        p[7, 1] = np.nan
    reading = make_reading(model, rng, missing)
    pf = ParticleFilter(room(), FilterConfig(variant="standard", n_particles=100),
                        np.random.default_rng(0))
    assert pf._prepared(reading).geometry.linear
    w, scale, c = pf._weights_cumsum(p, reading)
    with monkeypatch.context() as mp:
        numpy_path(mp)
        w_ref, scale_ref, c_ref = pf._weights_cumsum(p, reading)
    assert w.dtype == np.float32 and c.dtype == np.float64
    assert scale == scale_ref == 0.0
    bad = np.isnan(p[:, :2]).any(axis=1)
    assert np.all(w[bad] == 0.0)  # numpy: NaN·0 = NaN; the kernel gives weight 0
    np.testing.assert_allclose(w[~bad], w_ref[~bad], rtol=1e-5, atol=0)
    free = room().is_free(np.nan_to_num(p[:, :2], nan=-1.0))
    assert np.all((w > 0) == free)
    if not bad.any():
        np.testing.assert_allclose(c, c_ref, rtol=1e-5, atol=0)
    np.testing.assert_allclose(c, np.cumsum(w, dtype=np.float64), rtol=1e-12)


def test_exp_kernel_equals_numpy_exp_for_nonpositive_arguments() -> None:
    x = np.concatenate([[0.0, -1e-8, -87.0, -87.3, -88.0, -1e4],
                        -np.random.default_rng(0).random(20000) * 90.0]).astype(np.float32)
    y = x.copy()
    kernels._exp_nonpos_inplace(y, np.empty(x.size, dtype=np.int32))
    ref = np.exp(x)
    normal = ref >= np.finfo(np.float32).tiny
    np.testing.assert_allclose(y[normal], ref[normal], rtol=1e-6, atol=0)
    # below ln(FLT_MIN) the kernel clamps: at most FLT_MIN where numpy gives a denormal or 0
    assert np.all(y[~normal] <= np.finfo(np.float32).tiny * 1.0001)
    assert y[0] == 1.0


def test_cos_sin_kernel_equals_numpy_float32_trig(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(2)
    yaw = np.concatenate([[0.0, math.pi, -math.pi, math.pi / 2, -math.pi / 2, 1e-9, 40.0],
                          rng.uniform(-math.pi, math.pi, 20000), rng.uniform(-50.0, 50.0, 500)])
    got = cos_sin_rows(yaw)
    with monkeypatch.context() as mp:
        numpy_path(mp)
        ref = cos_sin_rows(yaw)
    assert got.dtype == np.float32 and got.shape == (2, yaw.size)
    np.testing.assert_allclose(got, ref, rtol=0, atol=2e-7)


@pytest.mark.parametrize("n", [1, 2, 1000])
@pytest.mark.parametrize("yaw_center", [0.0, math.pi, -math.pi + 0.05, 2.0])
def test_summary_kernel_equals_numpy_across_pi(
    monkeypatch: pytest.MonkeyPatch, n: int, yaw_center: float
) -> None:
    p = particles(n, np.random.default_rng(11), yaw_center)
    cs = np.empty((2, n), dtype=np.float32)
    est, spread, cs_out = _summary(p, None, cs)
    assert cs_out is cs
    with monkeypatch.context() as mp:
        numpy_path(mp)
        est_ref, spread_ref, cs_ref = _summary(p)
    np.testing.assert_allclose(cs, cs_ref, rtol=0, atol=2e-7)
    np.testing.assert_allclose(est.pose[:2], est_ref.pose[:2], rtol=1e-12, atol=1e-12)
    assert abs(wrapped_diff(est.pose[2], est_ref.pose[2])) < 1e-5
    np.testing.assert_allclose(est.cov, est_ref.cov, rtol=1e-4, atol=1e-8)
    np.testing.assert_allclose(spread, spread_ref, rtol=1e-4, atol=1e-8)
    assert spread[2] <= 2 * math.pi


@pytest.mark.parametrize("n_out", [1, 5, 1000])
def test_sorted_search_equals_searchsorted_with_zero_weights(
    monkeypatch: pytest.MonkeyPatch, n_out: int
) -> None:
    rng = np.random.default_rng(7)
    w = rng.random(1000)
    w[rng.random(1000) < 0.3] = 0.0
    w[:3] = 0.0
    w[-5:] = 0.0  # trailing zero weights must never be selected
    c = w.cumsum()
    got = multinomial_cumsum(c, np.random.default_rng(9), n_out)
    with monkeypatch.context() as mp:
        numpy_path(mp)
        ref = multinomial_cumsum(c, np.random.default_rng(9), n_out)
    np.testing.assert_array_equal(got, ref)
    assert np.all(w[got] > 0)
    assert kernels.sorted_search(np.array([2.0]), np.ones(2)).tolist() == [0]


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("k", [1, 2])
def test_more_passes_kernel_equals_numpy(
    monkeypatch: pytest.MonkeyPatch, dtype: type, k: int
) -> None:
    rng = np.random.default_rng(13)
    w = rng.random(800).astype(dtype)
    w[rng.random(800) < 0.2] = 0.0
    sel = np.sort(rng.integers(0, 800, 800)).astype(np.int64)
    sel = sel[w[sel] > 0]
    pf = ParticleFilter(room(), FilterConfig(variant="triple", n_particles=100),
                        np.random.default_rng(21))
    got = pf._more_passes(w, sel, k)
    pf.rng = np.random.default_rng(21)
    with monkeypatch.context() as mp:
        numpy_path(mp)
        ref = pf._more_passes(w, sel, k)
    np.testing.assert_array_equal(got, ref)


def test_kld_kernel_keeps_the_same_draws_over_repeated_calls(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    m = room()
    cfg = FilterConfig(variant="kld", n_particles=1000)
    a = ParticleFilter(m, cfg, np.random.default_rng(4))
    b = ParticleFilter(m, cfg, np.random.default_rng(4))
    rng = np.random.default_rng(8)
    for spread in (5.0, 0.3, 1.0, 0.1):  # broad and narrow sets: different stopping points
        p = np.asfortranarray(np.column_stack([
            np.clip(rng.normal(4.0, spread, 1000), 1.01, 10.99),
            np.clip(rng.normal(6.0, spread, 1000), 1.01, 8.99),
            np.angle(np.exp(1j * rng.normal(math.pi, spread, 1000))),
        ]))
        c = rng.random(1000).cumsum()
        got = a._kld_indices(p, c)
        with monkeypatch.context() as mp:
            numpy_path(mp)
            ref = b._kld_indices(p, c)
        np.testing.assert_array_equal(got, ref)
    assert a._kld_offset_t == b._kld_offset_t


@pytest.mark.parametrize("variant", ["standard", "triple", "kld", "tempered_augmented"])
def test_filter_runs_alike_with_and_without_kernels(
    monkeypatch: pytest.MonkeyPatch, variant: str
) -> None:
    """Whole filter, same seed: the same estimates (the kernels change only round-off)."""
    m = room()
    rng = np.random.default_rng(1)
    readings = [make_reading("range", rng) for _ in range(15)]
    cfg = FilterConfig(variant=variant, n_particles=500)

    def run() -> list[np.ndarray]:
        pf = ParticleFilter(m, cfg, np.random.default_rng(2))
        out = []
        for r in readings:
            pf.predict(np.array([0.05, 0.0, 0.01]), 0.1)
            out.append(pf.update(r).pose)
        return out

    got = run()
    with monkeypatch.context() as mp:
        numpy_path(mp)
        ref = run()
    for g, r in zip(got, ref, strict=True):
        np.testing.assert_allclose(g[:2], r[:2], atol=1e-3)
        assert abs(wrapped_diff(g[2], r[2])) < 1e-3


def test_gather_equals_take_rows_and_rejects_out_of_range_indices(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from msl_localization.filters import take_rows

    p = particles(50, np.random.default_rng(6))
    idx = np.random.default_rng(7).integers(0, 50, 80)
    got = take_rows(p, idx)
    with monkeypatch.context() as mp:
        numpy_path(mp)
        ref = take_rows(p, idx)
    np.testing.assert_array_equal(got, ref)
    assert got.flags.f_contiguous
    np.testing.assert_array_equal(take_rows(np.ascontiguousarray(p), idx[:1]), ref[:1])
    with pytest.raises(IndexError):
        take_rows(p, np.array([0, 50]))
    with pytest.raises(IndexError):
        take_rows(p, np.array([-1]))


def test_summary_accepts_other_layouts_and_dtypes(monkeypatch: pytest.MonkeyPatch) -> None:
    p = particles(20, np.random.default_rng(8))
    est = _summary(np.ascontiguousarray(p).astype(np.float32))[0]
    with monkeypatch.context() as mp:
        numpy_path(mp)
        ref = _summary(p.astype(np.float32).astype(np.float64))[0]
    np.testing.assert_allclose(est.pose[:2], ref.pose[:2], rtol=1e-12)
    np.testing.assert_allclose(est.cov, ref.cov, rtol=1e-4, atol=1e-8)


def _probe(env: dict[str, str], code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-W", "always", "-c", code], env={**os.environ, **env},
                          capture_output=True, text=True, timeout=120, check=True)


def test_env_switch_forces_the_numpy_path_without_warning() -> None:
    r = _probe({"MSL_PF_KERNELS": "numpy"},
               "from msl_localization import kernels; print(kernels.ENABLED)")
    assert r.stdout.strip() == "False"
    assert "Warning" not in r.stderr


def test_missing_numba_falls_back_to_numpy_with_one_warning() -> None:
    code = ("import sys; sys.modules['numba'] = None\n"
            "from msl_localization import filters, kernels\n"
            "import numpy as np\n"
            "print(kernels.ENABLED)\n")
    r = _probe({"MSL_PF_KERNELS": ""}, code)
    assert r.stdout.strip() == "False"
    assert r.stderr.count("numba unavailable") == 1


@pytest.mark.parametrize("variant", ["standard", "double", "triple", "preprocessed_triple", "kld",
                                     "tempered_augmented"])
def test_fused_correction_equals_the_kernel_by_kernel_path(variant: str) -> None:
    """``kernels.correct`` (one call per correction) against the same kernels called one by
    one: the same draws, so bit-identical particles, estimates and KLD table state."""
    m = room()
    rng = np.random.default_rng(6)
    readings = [make_reading("range", rng) for _ in range(20)]
    cfg = FilterConfig(variant=variant, n_particles=400)

    def run(fused: bool) -> tuple[list, ParticleFilter]:
        pf = ParticleFilter(m, cfg, np.random.default_rng(9))
        pf._fused = fused
        out = []
        for k, r in enumerate(readings):
            pf.predict(np.array([0.05 * (k > 2), 0.0, 0.01]), 0.1)
            est = pf.update(r)
            out.append((pf.particles.copy(), est.pose.copy(), est.cov.copy()))
        return out, pf

    got, a = run(True)
    ref, b = run(False)
    for (pg, eg, cg), (pr, er, cr) in zip(got, ref, strict=True):
        np.testing.assert_array_equal(pg, pr)
        np.testing.assert_array_equal(eg, er)
        np.testing.assert_array_equal(cg, cr)
    assert a.n_injected == b.n_injected and a.n_tempered == b.n_tempered
    if variant == "kld":
        assert a._kld_offset_t == b._kld_offset_t
        np.testing.assert_array_equal(a._kld_table, b._kld_table)
