"""Resampling schemes of ``filterpy.monte_carlo``, drawing from a ``numpy.random.Generator``.

``filterpy.monte_carlo`` (multinomial = the thesis's roulette wheel,
systematic, stratified, residual) draws its uniforms from numpy's *global*
random state, and its systematic and stratified schemes walk the cumulative
sum in a Python ``while`` loop. The filter must be reproducible from its own
``Generator`` and fast, so every scheme here takes the generator, draws the
uniforms from it and maps them to indices with the same rule as filterpy,
vectorised with ``np.searchsorted``. :func:`filterpy_reference` runs
filterpy's own function on given uniforms; the unit tests check that both
give the same indices for the same uniforms.

filterpy 1.4.5's ``residual_resample`` has a bug: the residual is computed as
``weights - floor(N·weights)`` instead of ``N·weights - floor(N·weights)``
(Liu & Chen 1998), so the residual weights can be negative or sum to zero and
the copy counts are biased. :func:`residual` implements the published
algorithm; ``test_resampling.py`` shows the bug and the fix.

All functions take normalised or unnormalised non-negative ``weights`` ``(N,)``
with a positive sum and return ``(n,)`` int64 indices (``n = N`` unless
given). Zero-weight particles are never selected.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msl_localization import kernels as _kernels
from msl_localization import streams as _streams

IntArray = NDArray[np.int64]
Resampler = Callable[[ArrayLike, np.random.Generator, "int | None"], IntArray]


def _cumsum(weights: ArrayLike) -> NDArray[np.float64]:
    w = weights if isinstance(weights, np.ndarray) else np.asarray(weights, dtype=float)
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"weights must be a non-empty 1-D array, got shape {w.shape}")
    c = w.cumsum(dtype=np.float64)  # float32 weights accumulate in float64
    total = float(c[-1])
    if not (math.isfinite(total) and total > 0.0):
        raise ValueError("weights must be finite, non-negative and have a positive sum")
    return c


def indices_from_positions(cumsum: NDArray[np.float64], positions: ArrayLike) -> IntArray:
    """Map positions in ``[0, 1)`` to indices: the first ``j`` with ``cumsum[j] > p·total``.

    This is filterpy's rule (``positions[i] < cumulative_sum[j]``); scaling by
    the total instead of forcing ``cumsum[-1] = 1`` keeps round-off from ever
    selecting a trailing zero-weight particle.
    """
    p = np.asarray(positions, dtype=float) * cumsum[-1]
    idx = np.searchsorted(cumsum, p, side="right").astype(np.int64, copy=False)
    return np.minimum(idx, cumsum.size - 1, out=idx)


def sorted_uniforms(rng: np.random.Generator, n: int) -> NDArray[np.float64]:
    """``n`` iid U(0, 1) values in ascending order, in O(n).

    The order statistics of ``n`` uniforms are ``S_i / S_{n+1}`` with
    ``S_i`` partial sums of standard exponentials (Devroye 1986, §V.3;
    used for resampling by Carpenter, Clifford & Fearnhead 1999). Sorted
    positions make ``searchsorted`` about twice as fast.
    """
    s = np.cumsum(rng.standard_exponential(n + 1))
    return s[:-1] / s[-1]


def multinomial_cumsum(c: NDArray[np.float64], rng: np.random.Generator, n: int) -> IntArray:
    """:func:`multinomial` from the cumulative sum ``c`` ``(N,)`` of the weights."""
    return multinomial_key(c, _streams.draw_key(rng), n)


def multinomial_key(c: NDArray[np.float64], key: np.uint64, n: int) -> IntArray:
    """:func:`multinomial_cumsum` with the ``n + 1`` exponentials from the stream of ``key``
    (:mod:`msl_localization.streams`; the key drawn from the Generator beforehand)."""
    if _kernels.ENABLED:  # same draws, same indices: merge walk instead of searchsorted
        return _kernels.sorted_search_rng(np.ascontiguousarray(c), key, n)
    s = _streams.exponentials(key, n + 1).cumsum()
    pos = s[:-1]
    pos *= c[-1] / s[-1]  # sorted U(0, 1) order statistics times the total
    idx = c.searchsorted(pos, side="right")
    return np.minimum(idx, c.size - 1, out=idx)


def systematic_cumsum(c: NDArray[np.float64], rng: np.random.Generator, n: int) -> IntArray:
    """:func:`systematic` from the cumulative sum ``c`` ``(N,)`` of the weights."""
    return indices_from_positions(c, (rng.random() + np.arange(n)) / n)


def stratified_cumsum(c: NDArray[np.float64], rng: np.random.Generator, n: int) -> IntArray:
    """:func:`stratified` from the cumulative sum ``c`` ``(N,)`` of the weights."""
    return indices_from_positions(c, (rng.random(n) + np.arange(n)) / n)


def residual_cumsum(c: NDArray[np.float64], rng: np.random.Generator, n: int) -> IntArray:
    """:func:`residual` from the cumulative sum ``c`` ``(N,)`` of the weights."""
    w = np.diff(c, prepend=0.0) / c[-1]
    nw = n * w
    copies = np.floor(nw).astype(np.int64)
    det = np.repeat(np.arange(w.size, dtype=np.int64), copies)
    rest = n - det.size
    if rest <= 0:
        return det[:n]
    res = nw - copies
    rc = np.cumsum(res)
    if rc[-1] <= 0.0:  # only by round-off: fall back to the weights themselves
        rc = c
    return np.concatenate([det, indices_from_positions(rc, rng.random(rest))])


def multinomial(weights: ArrayLike, rng: np.random.Generator, n: int | None = None) -> IntArray:
    """Roulette-wheel (multinomial) resampling: ``n`` independent draws ∝ weights.

    The uniforms come sorted (:func:`sorted_uniforms`, scaled to the weight
    total in the same step): the multiset of indices has the multinomial
    distribution; the indices come out sorted.
    """
    c = _cumsum(weights)
    return multinomial_cumsum(c, rng, c.size if n is None else int(n))


def systematic(weights: ArrayLike, rng: np.random.Generator, n: int | None = None) -> IntArray:
    """Systematic resampling: one uniform offset, ``n`` positions exactly ``1/n`` apart.

    Particle ``i`` gets ``floor(n·w_i)`` or ``ceil(n·w_i)`` copies.
    """
    c = _cumsum(weights)
    return systematic_cumsum(c, rng, c.size if n is None else int(n))


def stratified(weights: ArrayLike, rng: np.random.Generator, n: int | None = None) -> IntArray:
    """Stratified resampling: one uniform in each of ``n`` equal strata of ``[0, 1)``."""
    c = _cumsum(weights)
    return stratified_cumsum(c, rng, c.size if n is None else int(n))


def residual(weights: ArrayLike, rng: np.random.Generator, n: int | None = None) -> IntArray:
    """Residual resampling (Liu & Chen 1998), fixing filterpy's residual bug.

    Particle ``i`` first gets ``floor(n·w_i)`` copies deterministically; the
    remaining ``n - Σ floor(n·w_i)`` are drawn multinomially from the residual
    weights ``n·w_i - floor(n·w_i)`` (filterpy uses ``w_i - floor(n·w_i)``).
    """
    c = _cumsum(weights)
    return residual_cumsum(c, rng, c.size if n is None else int(n))


RESAMPLERS: dict[str, Resampler] = {
    "multinomial": multinomial,
    "systematic": systematic,
    "stratified": stratified,
    "residual": residual,
}
CumsumResampler = Callable[[NDArray[np.float64], np.random.Generator, int], IntArray]
# The same schemes from a precomputed cumulative sum of the weights (the filter's hot path).
CUMSUM_RESAMPLERS: dict[str, CumsumResampler] = {
    "multinomial": multinomial_cumsum,
    "systematic": systematic_cumsum,
    "stratified": stratified_cumsum,
    "residual": residual_cumsum,
}


def get_resampler(name: str) -> Resampler:
    """The resampling function called ``name`` (see :data:`RESAMPLERS`)."""
    try:
        return RESAMPLERS[name]
    except KeyError:
        raise ValueError(f"unknown resampler {name!r}; one of {sorted(RESAMPLERS)}") from None


# ------------------------------------------------------- filterpy, as shipped

_FILTERPY_LOCK = threading.Lock()


def filterpy_reference(name: str, weights: ArrayLike, uniforms: ArrayLike) -> IntArray:
    """Run ``filterpy.monte_carlo``'s own ``<name>_resample`` on given uniforms.

    filterpy reads ``numpy.random.random`` through its module's global name
    ``random``; it is replaced for the duration of the call by a function that
    hands out ``uniforms`` (``(N,)`` for multinomial, stratified and residual —
    residual consumes only as many as it needs — a single value for
    systematic). For tests and documentation: slow (Python loops) and not
    reentrant across threads without the lock.
    """
    from filterpy.monte_carlo import resampling as fr

    fn = {
        "multinomial": fr.multinomial_resample,
        "systematic": fr.systematic_resample,
        "stratified": fr.stratified_resample,
        "residual": fr.residual_resample,
    }[name]
    u = np.asarray(uniforms, dtype=float).ravel()

    def fake_random(size: int | None = None) -> float | NDArray[np.float64]:
        if size is None:
            return float(u[0])
        return u[:size].copy()

    with _FILTERPY_LOCK:
        saved = fr.random
        fr.random = fake_random
        try:
            return np.asarray(fn(np.asarray(weights, dtype=float)), dtype=np.int64)
        finally:
            fr.random = saved
