"""The particle filter's random variates: a counter-based stream keyed from its Generator.

numpy's ``Generator`` costs ~23 ns per float32 normal and ~18 ns per
exponential on the reference machine (3,000 normals and 1,001 exponentials
per filter step: ~90 µs of a 0.4 ms step). The filter's hot path therefore
draws **one 64-bit key** per call from its own ``numpy.random.Generator``
(:func:`draw_key`: ``rng.bit_generator.random_raw()``, so the Generator's
state advances deterministically and nothing else — no global state — is
involved) and expands it into as many variates as it needs:

* words: ``w_j = mix(key + (j + 1)·γ)`` (uint64, wrapping), ``j = 0, 1, …`` —
  SplitMix64 (Steele, Lea & Flood 2014; the seeding generator of xoshiro),
  ``γ = 0x9E3779B97F4A7C15``, ``mix`` its finaliser;
* uniforms: two per word, ``a_j = (w_j >> 40) + 1`` and ``b_j =
  ((w_j >> 8) & (2²⁴ - 1)) + 1``, times ``2⁻²⁴``: float32 in ``(0, 1]``,
  exact multiples of ``2⁻²⁴``; ``n`` uniforms are ``[a; b][:n]`` of
  ``ceil(n/2)`` words (contiguous halves: the kernels' loops vectorise);
* exponentials: ``-log u`` (float32 ``log``, Cephes ``logf``:
  within 1e-7 relative of the exact value; largest value ``24·ln 2 ≈ 16.6``,
  which a standard exponential exceeds with probability 6e-8), as float64;
* normals (float32): Box–Muller, ``r_j = sqrt(-2 log a_j)``, ``t_j = 2π·b_j
  - π``, ``n`` normals ``[r cos t; r sin t][:n]`` (``sin t = cos(t - π/2)``,
  Cephes ``cosf``); ``|z| ≤ 5.77`` (a standard normal exceeds that with
  probability 8e-9);
* permutations: Fisher–Yates with 53-bit uniforms from the words
  (:func:`permutation`).

This module is the numpy reference of the stream (the fallback without
numba, ``MSL_PF_KERNELS=numpy``); :mod:`msl_localization.kernels` computes
the same numbers inside its kernels with the same float32 operations in the
same order (IEEE single rounding, no fused multiply-add), so both paths give
bit-identical variates for a key (tested in ``test/test_streams.py``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

GAMMA = np.uint64(0x9E3779B97F4A7C15)
MIX1 = np.uint64(0xBF58476D1CE4E5B9)
MIX2 = np.uint64(0x94D049BB133111EB)
U24 = np.float32(2.0**-24)
MASK24 = np.uint64((1 << 24) - 1)

_f32 = np.float32
# Cephes logf / cosf constants (float32), shared with the kernels
SQRTHF = _f32(0.707106781186547524)
LOG_P = tuple(_f32(c) for c in (
    7.0376836292e-2, -1.1514610310e-1, 1.1676998740e-1, -1.2420140846e-1, 1.4249322787e-1,
    -1.6668057665e-1, 2.0000714765e-1, -2.4999993993e-1, 3.3333331174e-1,
))
LOG_Q1 = _f32(-2.12194440e-4)
LOG_Q2 = _f32(0.693359375)
TWO_PI32 = _f32(2.0 * np.pi)
PI32 = _f32(np.pi)
HALF_PI32 = _f32(np.pi / 2)


def draw_key(rng: np.random.Generator) -> np.uint64:
    """One 64-bit key from the filter's Generator (advances its bit generator by one word)."""
    return np.uint64(rng.bit_generator.random_raw())


def draw_keys(rng: np.random.Generator, k: int) -> NDArray[np.uint64]:
    """``k`` keys ``(k,)`` at once: the same as ``k`` calls of :func:`draw_key` (one call)."""
    return rng.bit_generator.random_raw(k)


def words(key: int | np.uint64, n: int) -> NDArray[np.uint64]:
    """The stream's first ``n`` 64-bit words ``(n,)`` (SplitMix64 from ``key``)."""
    z = np.uint64(key) + np.arange(1, n + 1, dtype=np.uint64) * GAMMA
    z = (z ^ (z >> np.uint64(30))) * MIX1
    z = (z ^ (z >> np.uint64(27))) * MIX2
    return z ^ (z >> np.uint64(31))


def halves(key: int | np.uint64, h: int) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """The uniforms of the first ``h`` words: ``(a, b)``, each ``(h,)`` float32 in ``(0, 1]``.

    ``a_j = ((w_j >> 40) + 1)·2⁻²⁴`` (the high 24 bits), ``b_j = (((w_j >> 8)
    & (2²⁴ - 1)) + 1)·2⁻²⁴`` (bits 8–31).
    """
    w = words(key, h)
    a = ((w >> np.uint64(40)).astype(np.int32) + 1).astype(np.float32) * U24
    b = (((w >> np.uint64(8)) & MASK24).astype(np.int32) + 1).astype(np.float32) * U24
    return a, b


def uniforms24(key: int | np.uint64, n: int) -> NDArray[np.float32]:
    """The stream's first ``n`` uniforms ``(n,)`` float32 in ``(0, 1]``: ``[a; b][:n]``
    of :func:`halves` for ``h = ceil(n/2)`` words."""
    a, b = halves(key, (n + 1) // 2)
    return np.concatenate([a, b])[:n]


def log32(v: NDArray[np.float32]) -> NDArray[np.float32]:
    """``log v`` in float32 for normal positive ``v`` (Cephes ``logf``, the kernels' order)."""
    b = v.view(np.int32)
    e = ((b >> 23) - 126).astype(np.float32)
    m = ((b & 0x7FFFFF) | 0x3F000000).view(np.float32)
    small = m < SQRTHF
    e = np.where(small, e - _f32(1.0), e)
    m = np.where(small, m + m - _f32(1.0), m - _f32(1.0))
    z = m * m
    y = LOG_P[0] * m + LOG_P[1]  # Horner: ((p0·m + p1)·m + …)·m + p8
    for c in LOG_P[2:]:
        y = y * m + c
    y = y * m * z
    y = y + LOG_Q1 * e
    y = y + _f32(-0.5) * z
    return m + y + LOG_Q2 * e


def cos32(x: NDArray[np.float32]) -> NDArray[np.float32]:
    """``cos x`` in float32 (Cephes ``cosf``, as :func:`msl_localization.kernels._cos32`)."""
    a = np.abs(x)
    j = (a * _f32(1.27323954473516)).astype(np.int64)
    j += j & 1
    y = j.astype(np.float32)
    j &= 7
    hi = j > 3
    j = np.where(hi, j - 4, j)
    sign = np.where(hi, _f32(-1.0), _f32(1.0))
    sign = np.where(j > 1, -sign, sign)
    a = ((a - y * _f32(0.78515625)) - y * _f32(2.4187564849853515625e-4)) \
        - y * _f32(3.77489497744594108e-8)
    z = a * a
    rs = ((_f32(-1.9515295891e-4) * z + _f32(8.3321608736e-3)) * z
          - _f32(1.6666654611e-1)) * z * a + a
    rc = ((_f32(2.443315711809948e-5) * z - _f32(1.388731625493765e-3)) * z
          + _f32(4.166664568298827e-2)) * z * z - _f32(0.5) * z + _f32(1.0)
    return sign * np.where((j == 1) | (j == 2), rs, rc)


def exponentials(key: int | np.uint64, n: int) -> NDArray[np.float64]:
    """The stream's first ``n`` standard exponentials ``(n,)``: float64 of float32 ``-log u``
    for the uniforms of :func:`uniforms24`."""
    return (-log32(uniforms24(key, n))).astype(np.float64)


def normals32(key: int | np.uint64, n: int) -> NDArray[np.float32]:
    """The stream's first ``n`` standard normals ``(n,)`` float32 (Box–Muller).

    With ``(a, b)`` the :func:`halves` of ``h = ceil(n/2)`` words, ``r =
    sqrt(-2 log a)``, ``t = 2π·b - π``: ``[r cos t; r sin t][:n]``.
    """
    a, b = halves(key, (n + 1) // 2)
    r = np.sqrt(_f32(-2.0) * log32(a))
    t = b * TWO_PI32 - PI32
    return np.concatenate([r * cos32(t), r * cos32(t - HALF_PI32)])[:n]


def permutation(key: int | np.uint64, n: int) -> NDArray[np.int64]:
    """A uniform random permutation of ``range(n)`` ``(n,)`` (Fisher–Yates, Durstenfeld).

    ``p = 0..n-1``; for ``i = n-1`` down to ``1`` swap ``p[i]`` and ``p[j_i]``,
    ``j_i = min(floor(f_i·(i+1)), i)`` with ``f_i = (w_i >> 11)·2⁻⁵³`` from
    word ``i`` (53-bit uniforms in ``[0, 1)``; the ``min`` only guards the
    float64 product's round-up). A Python loop here (the reference; the
    kernel runs the same swaps).
    """
    f = (words(key, n) >> np.uint64(11)).astype(np.float64) * 2.0**-53
    j = np.minimum((f * np.arange(1, n + 1, dtype=np.float64)).astype(np.int64),
                   np.arange(n)).tolist()
    p = list(range(n))
    for i in range(n - 1, 0, -1):
        k = j[i]
        p[i], p[k] = p[k], p[i]
    return np.array(p, dtype=np.int64)
