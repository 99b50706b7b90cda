"""Fused numba kernels for the particle filter's hot path (pure numpy + numba, no rclpy).

Each kernel computes what a numpy function of :mod:`msl_localization.models`,
:mod:`msl_localization.resampling` or :mod:`msl_localization.filters` computes,
in one pass over the particles instead of a dozen numpy calls (numpy's
per-call cost dominates at 1,000 particles). The numpy functions stay the
reference; ``test/test_kernels.py`` checks every kernel against them.

* :func:`motion_into` — draw the motion noise, compose the odometry
  increment, add the noise, wrap yaw
  (:func:`~msl_localization.models.sample_motion`);
* :func:`weights_fused` (= :func:`weight_exponents`, a polynomial float32
  ``exp`` and :func:`weights_cumsum`) — likelihood × free-cell indicator and
  its float64 cumulative sum (:func:`~msl_localization.models.likelihood32`,
  :class:`~msl_localization.filters.FreeLookup`);
* :func:`summary` — mean, circular-mean yaw, covariance with wrapped yaw
  residuals, spread, and the float32 cos/sin rows of the next motion
  (:func:`~msl_localization.filters._summary`); :func:`cos_sin` alone
  (:func:`~msl_localization.models.cos_sin_rows`);
* :func:`gather` — resampled particle rows
  (:func:`~msl_localization.filters.take_rows`);
* :func:`sorted_search` / :func:`more_passes` — roulette-wheel index search
  from sorted uniforms by a merge walk (``searchsorted(side="right")``);
* :func:`kld_stop` — KLD-sampling's bin keys and first-hit counting;
* :func:`correct` — one whole correction (weights, ESS, roulette wheel and
  extra passes or KLD-sampling, gather, summary) in one call;
* :func:`exponentials_into`, :func:`normals_into`, :func:`uniforms_into`,
  :func:`permutation` — the random stream of :mod:`msl_localization.streams`
  (bit-identical to its numpy reference), used by the ``*_rng`` kernels.

numba's scalar ``exp`` and ``cos`` call libm (8× slower here than numpy's
SIMD loops), so the kernels use float32 Cephes polynomials that compile to
plain arithmetic (within 1e-6 relative / 2e-7 absolute of numpy's, tested).

Random numbers: the callers draw one 64-bit key per use from the filter's
own ``numpy.random.Generator`` (``random_raw``) exactly as the numpy path
does, and the kernels expand it into variates by the counter-based stream of
:mod:`msl_localization.streams` (SplitMix64, Box–Muller, ``-log u``,
Fisher–Yates) — the same numbers as the numpy path, bit for bit. numba's
and numpy's global random states are never used.

Kernels write into arrays the caller allocates where they are called per
step (:func:`motion_into`, :func:`correct`): numba boxes every array a kernel
returns through a pickled dtype (1–5 µs each here), and the dispatcher pays
per argument (numpy scalars most), so the per-step kernels take few, mostly
array, arguments.

Switch: the environment variable ``MSL_PF_KERNELS=numpy`` (read once, at
import) forces the numpy path; if numba cannot be imported the numpy path is
used with one warning. :data:`ENABLED` says which path is active.

Every kernel is compiled for explicit signatures (one machine-code version
each, no type-dependent recompiles) with ``cache=True``: the first import
ever compiles (seconds, docs/localization.md) and writes the cache next to
this file (``__pycache__``), or in numba's user-wide cache directory
(``NUMBA_CACHE_DIR``, else ``~/.cache/numba``) if that is not writable;
later imports load it. If no cache directory is writable the kernels are
compiled at every import, with one warning. Compilation happens at import, so a node that has
imported the filter never compiles inside a tick; :func:`warmup` runs each
kernel once on a tiny input.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from msl_localization import streams as _st

F64_1D = NDArray[np.float64]  # shapes in the docstrings
F64_2D = NDArray[np.float64]
F32_1D = NDArray[np.float32]
F32_2D = NDArray[np.float32]
I64_1D = NDArray[np.int64]

_MODE = os.environ.get("MSL_PF_KERNELS", "numba").strip().lower()

try:
    if _MODE == "numpy":
        raise ImportError("MSL_PF_KERNELS=numpy")
    import numba as _nb
except Exception as _e:  # any failing numba import (missing, incompatible numpy, ...)
    _nb = None
    if _MODE != "numpy":
        warnings.warn(
            f"numba unavailable ({_e}); the particle filter uses its numpy path",
            RuntimeWarning,
            stacklevel=2,
        )

ENABLED: bool = _nb is not None
"""True when the numba kernels are in use (else the callers take the numpy path)."""

_TWO_PI = 2.0 * np.pi
_HALF_PI32 = np.float32(np.pi / 2)
# the random stream's constants (msl_localization.streams)
_GAMMA, _MIX1, _MIX2, _U24, _MASK24 = (_st.GAMMA, _st.MIX1, _st.MIX2, _st.U24, _st.MASK24)
_SQRTHF, _LQ1, _LQ2 = _st.SQRTHF, _st.LOG_Q1, _st.LOG_Q2
_LP0, _LP1, _LP2, _LP3, _LP4, _LP5, _LP6, _LP7, _LP8 = _st.LOG_P
_TWO_PI32, _PI32 = _st.TWO_PI32, _st.PI32
_U53 = 2.0**-53


def rows(p: F64_2D) -> F64_2D:
    """Particles ``(N, 3)`` as C-contiguous rows ``(3, N)`` (a view in the filter's layout).

    The filter keeps particles with contiguous columns (Fortran order), so
    ``p.T`` is already C-contiguous float64; other layouts and dtypes are copied.
    """
    q = np.asarray(p).T
    if q.dtype == np.float64 and q.flags.c_contiguous:
        return q
    return np.ascontiguousarray(q, dtype=np.float64)


def _probe() -> None:  # pragma: no cover - never called; only located for the cache
    pass


_CACHE = False
"""True when numba can cache the kernels (an in-tree or user-wide cache directory is writable)."""
if ENABLED:
    try:
        _nb.njit(cache=True)(_probe)  # finds a cache locator now; compiles nothing
        _CACHE = True
    except RuntimeError as _e:  # no writable cache directory: compile at every start
        warnings.warn(
            f"numba cannot cache the particle-filter kernels ({_e}); they are compiled at "
            "every start (set NUMBA_CACHE_DIR to a writable directory)",
            RuntimeWarning,
            stacklevel=2,
        )

if ENABLED:
    def _sig(s: str) -> Callable[[Callable], Callable]:
        return _nb.njit(s, cache=_CACHE, nogil=True, error_model="numpy")

    # ------------------------------------------------------------------ motion

    # -------------------------------------------------------------- weights

    @_sig(
        "void(float64[:, ::1], float32[::1], float32[::1], float32[::1], float32[::1], boolean, "
        "float32, float32, float32[::1], float32, float32, float32, float32, float32, int64, "
        "float32[:, ::1], float32[::1])"
    )
    def weight_exponents(q: F64_2D, bx: F32_1D, by: F32_1D, z: F32_1D, nhiv: F32_1D,
                         has_ref: bool, rx: np.float32, ry: np.float32, table: F32_1D,
                         scale: np.float32, ox: np.float32, oy: np.float32, hx: np.float32,
                         hy: np.float32, stride: int, e: F32_2D, free: F32_1D) -> None:
        """Gaussian exponents ``e`` ``(K, N)`` and free-cell indicator ``free`` ``(N,)`` (float32).

        ``q`` ``(3, N)`` particle rows (x, y, yaw); per used value ``k``:
        beacon ``(bx, by)``, value ``z``, ``nhiv = -0.5/σ²``; TDoA reference
        ``(rx, ry)`` if ``has_ref``. ``e[k, i] = nhiv·(|x_i - b_k| -
        |x_i - ref| - z_k)²`` in float32 as
        :func:`~msl_localization.models.likelihood32` (NaN for NaN
        positions: :func:`weights_cumsum` zeroes them by ``free``). The
        free-cell table (padded, flattened) and ``scale, ox, oy, hx, hy,
        stride`` are those of :class:`~msl_localization.filters.FreeLookup`.
        """
        n = q.shape[1]
        k = bx.shape[0]
        zero = np.float32(0.0)
        for i in range(n):
            fx = np.float32(q[0, i]) * scale + ox
            fy = np.float32(q[1, i]) * scale + oy
            # clamp into the padded table (selects, no branches); NaN -> 0, a padding
            # cell like numpy's NaN -> hi, so the indicator is the same (0)
            fx = fx if fx > zero else zero
            fx = fx if fx < hx else hx
            fy = fy if fy > zero else zero
            fy = fy if fy < hy else hy
            free[i] = table[np.int64(fy) * stride + np.int64(fx)]
        for j in range(k):
            bxj = bx[j]
            byj = by[j]
            zj = z[j]
            hj = nhiv[j]
            if has_ref:
                for i in range(n):
                    x = np.float32(q[0, i])
                    y = np.float32(q[1, i])
                    dx = x - bxj
                    dy = y - byj
                    ex = x - rx
                    ey = y - ry
                    r = np.sqrt(dx * dx + dy * dy) - np.sqrt(ex * ex + ey * ey) - zj
                    e[j, i] = r * r * hj
            else:
                for i in range(n):
                    dx = np.float32(q[0, i]) - bxj
                    dy = np.float32(q[1, i]) - byj
                    r = np.sqrt(dx * dx + dy * dy) - zj
                    e[j, i] = r * r * hj

    @_sig("Tuple((float32[::1], float64[::1]))(float32[:, ::1], float32[::1], float32, "
          "float32[::1])")
    def weights_cumsum(g: F32_2D, gain: F32_1D, floor: np.float32,
                       free: F32_1D) -> tuple[F32_1D, F64_1D]:
        """Weights ``(N,)`` float32 and their cumulative sum ``(N,)`` float64.

        ``g`` ``(K, N)`` the exponentials of :func:`weight_exponents`,
        ``gain = (1-ε)/(σ√2π)`` per value, ``floor = ε/W``, ``free`` ``(N,)``:
        ``w_i = free_i · Π_k (g[k, i]·gain_k + floor)`` in float32 (the
        order of the numpy path), 0 where ``free_i`` is 0 (also for NaN
        ``g``); accumulated in float64.
        """
        k, n = g.shape
        w = np.empty(n, dtype=np.float32)
        c = np.empty(n)
        zero = np.float32(0.0)
        g0 = gain[0]
        for i in range(n):  # loops over particles: they vectorise
            w[i] = g[0, i] * g0 + floor
        for j in range(1, k):
            gj = gain[j]
            for i in range(n):
                w[i] *= g[j, i] * gj + floor
        for i in range(n):
            f = free[i]
            w[i] = w[i] * f if f != zero else zero
        tot = 0.0
        for i in range(n):
            tot += np.float64(w[i])
            c[i] = tot
        return w, c

    @_nb.njit(cache=_CACHE, nogil=True, error_model="numpy")
    def _exp_nonpos_inplace(x: F32_1D, ni: NDArray[np.int32]) -> None:
        """``x = exp(x)`` in float32 for ``x <= 0`` (``ni``: int32 scratch, same size).

        Cephes ``expf``: Cody–Waite reduction and a degree-6 polynomial (~2e-7
        relative); below ``ln(FLT_MIN)`` clamped there (~1e-38 instead of a
        denormal or 0). ``2^n`` from the exponent bits. No libm call, so both
        loops vectorise (numba's scalar ``exp`` is 8× slower than numpy's SIMD
        one here).
        """
        lo = np.float32(-87.33654)
        for i in range(x.shape[0]):
            v = x[i]
            v = v if v > lo else lo
            n = np.rint(v * np.float32(1.44269504088896341))
            r = v - n * np.float32(0.693359375) - n * np.float32(-2.12194440e-4)
            p = ((((np.float32(1.9875691500e-4) * r + np.float32(1.3981999507e-3)) * r
                   + np.float32(8.3334519073e-3)) * r + np.float32(4.1665795894e-2)) * r
                 + np.float32(1.6666665459e-1)) * r + np.float32(5.0000001201e-1)
            x[i] = p * (r * r) + r + np.float32(1.0)
            ni[i] = (np.int32(n) + np.int32(127)) << np.int32(23)
        pw = ni.view(np.float32)
        for i in range(x.shape[0]):
            x[i] *= pw[i]

    @_sig(
        "Tuple((float32[::1], float64[::1]))(float64[:, ::1], float32[::1], float32[::1], "
        "float32[::1], float32[::1], boolean, float32, float32, float32[::1], float32, float32, "
        "float32, float32, float32, int64, float32[::1], float32)"
    )
    def weights_fused(q: F64_2D, bx: F32_1D, by: F32_1D, z: F32_1D, nhiv: F32_1D,
                      has_ref: bool, rx: np.float32, ry: np.float32, table: F32_1D,
                      scale: np.float32, ox: np.float32, oy: np.float32, hx: np.float32,
                      hy: np.float32, stride: int, gain: F32_1D,
                      floor: np.float32) -> tuple[F32_1D, F64_1D]:
        """:func:`weight_exponents`, ``exp`` and :func:`weights_cumsum` in one call.

        Same arguments as those two; ``exp`` by :func:`_exp_nonpos_inplace`
        instead of numpy's (the exponents are ``<= 0``).
        Returns the weights ``(N,)`` float32 and their cumulative sum ``(N,)``.
        """
        n = q.shape[1]
        k = bx.shape[0]
        e = np.empty((k, n), dtype=np.float32)
        free = np.empty(n, dtype=np.float32)
        weight_exponents(q, bx, by, z, nhiv, has_ref, rx, ry, table, scale, ox, oy, hx, hy,
                         stride, e, free)
        _exp_nonpos_inplace(e.ravel(), np.empty(k * n, dtype=np.int32))
        return weights_cumsum(e, gain, floor, free)

    # -------------------------------------------------------------- summary

    @_nb.njit(cache=_CACHE, nogil=True, error_model="numpy")
    def _cos32(x: np.float32) -> np.float32:
        """``cos(x)`` in float32 (Cephes ``cosf``: reduction by π/4 in three parts and
        the degree-4/3 polynomials, ~1e-7 absolute for ``|x| < 8192``; no libm call)."""
        f32 = np.float32
        a = x if x >= f32(0.0) else -x
        j = np.int64(a * f32(1.27323954473516))
        j += j & 1  # even octant boundary: reduce to [-π/4, π/4]
        y = f32(j)
        j &= 7
        # selects, not branches (the loop over particles vectorises)
        hi = j > 3
        j = j - 4 if hi else j
        sign = f32(-1.0) if hi else f32(1.0)
        sign = -sign if j > 1 else sign
        a = ((a - y * f32(0.78515625)) - y * f32(2.4187564849853515625e-4)) \
            - y * f32(3.77489497744594108e-8)
        z = a * a
        rs = ((f32(-1.9515295891e-4) * z + f32(8.3321608736e-3)) * z
              - f32(1.6666654611e-1)) * z * a + a
        rc = ((f32(2.443315711809948e-5) * z - f32(1.388731625493765e-3)) * z
              + f32(4.166664568298827e-2)) * z * z - f32(0.5) * z + f32(1.0)
        r = rs if (j == 1 or j == 2) else rc
        return sign * r

    @_sig("void(float64[::1], float32[:, ::1])")
    def cos_sin(yaw: F64_1D, cs: F32_2D) -> None:
        """``cs`` ``(2, N)`` float32 = ``cos θ``, ``cos(θ - π/2)`` of yaws ``(N,)``.

        As :func:`~msl_localization.models.cos_sin_rows` (float32 argument,
        ``sin`` as a shifted ``cos``), with :func:`_cos32` (within 2e-7 of
        numpy's float32 ``cos``, tested).
        """
        for i in range(yaw.shape[0]):
            t = np.float32(yaw[i])
            cs[0, i] = _cos32(t)
            cs[1, i] = _cos32(t - _HALF_PI32)

    @_sig("Tuple((float64[::1], float64[:, ::1], float64[::1]))(float64[:, ::1], "
          "float32[:, ::1])")
    def summary(q: F64_2D, cs: F32_2D) -> tuple[F64_1D, F64_2D, F64_1D]:
        """Mean ``(3,)``, covariance ``(3, 3)``, spread ``(3,)`` of particle rows ``q`` ``(3, N)``.

        Writes ``cos θ``, ``sin θ`` of the yaws into ``cs`` ``(2, N)`` float32
        (as :func:`cos_sin`), reused by the next motion. Yaw: circular mean
        ``atan2(Σ sin, Σ cos)``; residuals wrapped to ``[-π, π]``; spread =
        max − min per dimension of the residuals; covariance ``Σ r rᵀ / N``.
        """
        n = q.shape[1]
        sxx = 0.0
        syy = 0.0
        sc = 0.0
        ss = 0.0
        for i in range(n):  # no reduction in this loop: it vectorises (branch-free cos)
            t = np.float32(q[2, i])
            cs[0, i] = _cos32(t)
            cs[1, i] = _cos32(t - _HALF_PI32)
        for i in range(n):
            sc += np.float64(cs[0, i])
            ss += np.float64(cs[1, i])
            sxx += q[0, i]
            syy += q[1, i]
        mx = sxx / n
        my = syy / n
        yaw = np.arctan2(ss, sc)
        inv = 1.0 / _TWO_PI
        cxx = cxy = cxt = cyy = cyt = ctt = 0.0
        lo0 = lo1 = lo2 = np.inf
        hi0 = hi1 = hi2 = -np.inf
        for i in range(n):
            r0 = q[0, i] - mx
            r1 = q[1, i] - my
            r2 = q[2, i] - yaw
            r2 -= _TWO_PI * np.rint(r2 * inv)
            cxx += r0 * r0
            cxy += r0 * r1
            cxt += r0 * r2
            cyy += r1 * r1
            cyt += r1 * r2
            ctt += r2 * r2
            lo0 = min(lo0, r0)
            hi0 = max(hi0, r0)
            lo1 = min(lo1, r1)
            hi1 = max(hi1, r1)
            lo2 = min(lo2, r2)
            hi2 = max(hi2, r2)
        f = 1.0 / n
        mean = np.empty(3)
        mean[0] = mx
        mean[1] = my
        mean[2] = yaw
        cov = np.empty((3, 3))
        cov[0, 0] = cxx * f
        cov[0, 1] = cov[1, 0] = cxy * f
        cov[0, 2] = cov[2, 0] = cxt * f
        cov[1, 1] = cyy * f
        cov[1, 2] = cov[2, 1] = cyt * f
        cov[2, 2] = ctt * f
        spread = np.empty(3)
        spread[0] = hi0 - lo0
        spread[1] = hi1 - lo1
        spread[2] = hi2 - lo2
        return mean, cov, spread

    # -------------------------------------------------------- random stream
    # msl_localization.streams is the numpy reference of these (bit-identical).

    @_nb.njit(cache=_CACHE, nogil=True, error_model="numpy", inline="always")
    def _word(key: np.uint64, j: int) -> np.uint64:
        """Word ``j`` of the SplitMix64 stream from ``key``."""
        z = key + np.uint64(j + 1) * _GAMMA
        z = (z ^ (z >> np.uint64(30))) * _MIX1
        z = (z ^ (z >> np.uint64(27))) * _MIX2
        return z ^ (z >> np.uint64(31))

    @_nb.njit(cache=_CACHE, nogil=True, error_model="numpy", inline="always")
    def _log32(v: np.float32) -> np.float32:
        """``log v`` in float32 for normal ``v > 0`` (Cephes ``logf``; selects, no libm)."""
        f32 = np.float32
        b = np.float32(v).view(np.int32)
        e = f32((b >> np.int32(23)) - np.int32(126))
        m = np.int32((b & np.int32(0x7FFFFF)) | np.int32(0x3F000000)).view(np.float32)
        small = m < _SQRTHF
        e = e - f32(1.0) if small else e
        m = m + m - f32(1.0) if small else m - f32(1.0)
        z = m * m
        y = ((((((((_LP0 * m + _LP1) * m + _LP2) * m + _LP3) * m + _LP4) * m + _LP5) * m
               + _LP6) * m + _LP7) * m + _LP8) * m * z
        y = y + _LQ1 * e
        y = y + f32(-0.5) * z
        return m + y + _LQ2 * e

    @_nb.njit(cache=_CACHE, nogil=True, error_model="numpy")
    def _halves(key: np.uint64, a: F32_1D, b: F32_1D) -> None:
        """``a``, ``b`` ``(h,)`` = the uniforms of words ``0..h-1`` (high / low 24 bits).

        (Separate arrays and one store per array and loop throughout: numba
        cannot prove that two offsets into one array do not alias, and then
        does not vectorise.)
        """
        for j in range(a.shape[0]):
            w = _word(key, j)
            a[j] = np.float32(np.int32(w >> np.uint64(40)) + np.int32(1)) * _U24
            b[j] = np.float32(np.int32((w >> np.uint64(8)) & _MASK24) + np.int32(1)) * _U24

    @_sig("void(uint64, float64[::1])")
    def exponentials_into(key: np.uint64, out: F64_1D) -> None:
        """``out`` ``(n,)`` = the stream's first ``n`` standard exponentials."""
        n = out.shape[0]
        h = (n + 1) // 2
        a = np.empty(h, dtype=np.float32)
        b = np.empty(h, dtype=np.float32)
        _halves(key, a, b)
        for j in range(h):
            a[j] = -_log32(a[j])
        for j in range(h):
            b[j] = -_log32(b[j])
        for j in range(h):
            out[j] = np.float64(a[j])
        for j in range(n - h):
            out[h + j] = np.float64(b[j])

    @_sig("void(uint64[::1], float32[::1])")
    def uniforms_into(keys: NDArray[np.uint64], out: F32_1D) -> None:
        """``out`` ``(n,)`` = the first ``n`` uniforms of the stream of ``keys[0]``."""
        n = out.shape[0]
        h = (n + 1) // 2
        a = np.empty(h, dtype=np.float32)
        b = np.empty(h, dtype=np.float32)
        _halves(keys[0], a, b)
        for j in range(h):
            out[j] = a[j]
        for j in range(n - h):
            out[h + j] = b[j]

    @_sig("void(uint64, float32[::1])")
    def normals_into(key: np.uint64, out: F32_1D) -> None:
        """``out`` ``(n,)`` = the stream's first ``n`` standard normals (Box–Muller)."""
        n = out.shape[0]
        h = (n + 1) // 2
        a = np.empty(h, dtype=np.float32)
        b = np.empty(h, dtype=np.float32)
        c = np.empty(h, dtype=np.float32)
        s = np.empty(h, dtype=np.float32)
        _halves(key, a, b)
        for j in range(h):
            a[j] = np.sqrt(np.float32(-2.0) * _log32(a[j]))
        for j in range(h):
            t = b[j] * _TWO_PI32 - _PI32
            c[j] = _cos32(t)
            s[j] = _cos32(t - _HALF_PI32)
        for j in range(h):
            out[j] = a[j] * c[j]
        for j in range(n - h):
            out[h + j] = a[j] * s[j]

    @_sig("int64[::1](uint64, int64)")
    def permutation(key: np.uint64, n: int) -> I64_1D:
        """The stream's permutation of ``range(n)`` (Fisher–Yates as the reference)."""
        p = np.arange(n)
        for i in range(n - 1, 0, -1):
            f = np.float64(_word(key, i) >> np.uint64(11)) * _U53
            j = min(np.int64(f * np.float64(i + 1)), i)
            t = p[i]
            p[i] = p[j]
            p[j] = t
        return p

    # ----------------------------------------------------------- resampling

    @_sig("float64[:, ::1](float64[:, ::1], int64[::1])")
    def gather(q: F64_2D, idx: I64_1D) -> F64_2D:
        """Rows ``q[:, idx]`` ``(3, n)`` of particle rows ``q`` ``(3, N)``.

        Raises ``IndexError`` for an index outside ``[0, N)`` (no wrap-around).
        """
        n = idx.shape[0]
        m = q.shape[1]
        out = np.empty((3, n))
        for i in range(n):
            j = idx[i]
            if j < 0 or j >= m:
                raise IndexError("particle index out of range")
            out[0, i] = q[0, j]
            out[1, i] = q[1, j]
            out[2, i] = q[2, j]
        return out

    @_nb.njit(cache=_CACHE, nogil=True, error_model="numpy")
    def _walk(c: F64_1D, s: F64_1D, f: float, out: I64_1D) -> None:
        """``out[i]`` = first ``j`` with ``c[j] > s[i]·f``, at most ``len(c) - 1``.

        ``s`` ascending: a merge walk (measured: 3× faster than a branch-free
        walk and than ``np.searchsorted`` at 1,000 particles).
        """
        last = c.shape[0] - 1
        j = 0
        for i in range(out.shape[0]):
            pos = s[i] * f
            while j < last and c[j] <= pos:
                j += 1
            out[i] = j

    @_sig("int64[::1](float64[::1], float64[::1])")
    def sorted_search(c: F64_1D, e: F64_1D) -> I64_1D:
        """Roulette-wheel indices ``(len(e) - 1,)`` from exponentials ``e`` ``(n + 1,)``.

        ``s = cumsum(e)``; position ``i`` is ``s[i]·(c[-1]/s[-1])`` (sorted
        uniforms times the total of the cumulative weights ``c`` ``(N,)``); its
        index the first ``j`` with ``c[j] > position``, at most ``N - 1``
        (``searchsorted(c, pos, side="right")`` clipped), by a merge walk.
        """
        m = e.shape[0]
        n = m - 1
        s = np.empty(m)
        acc = 0.0
        for i in range(m):
            acc += e[i]
            s[i] = acc
        out = np.empty(n, dtype=np.int64)
        _walk(c, s, c[c.shape[0] - 1] / s[n], out)
        return out

    def _more_passes(w: NDArray, sel: I64_1D, e: F64_2D) -> I64_1D:
        k, m = e.shape
        n = sel.shape[0]
        c = np.empty(n)
        s = np.empty(m)
        cur = sel.copy()
        nxt = np.empty(n, dtype=np.int64)
        j = np.empty(n, dtype=np.int64)
        for p in range(k):
            acc = 0.0
            for i in range(m):
                acc += e[p, i]
                s[i] = acc
            acc = 0.0
            for i in range(n):
                acc += np.float64(w[cur[i]])
                c[i] = acc
            _walk(c, s, c[n - 1] / s[m - 1], j)
            for i in range(n):
                nxt[i] = cur[j[i]]
            cur, nxt = nxt, cur
        return cur

    more_passes = _nb.njit(
        ["int64[::1](float32[::1], int64[::1], float64[:, ::1])",
         "int64[::1](float64[::1], int64[::1], float64[:, ::1])"],
        cache=_CACHE, nogil=True, error_model="numpy",
    )(_more_passes)
    more_passes.__doc__ = """``k`` further roulette passes over the set ``sel`` ``(n,)`` indexes.

    ``w`` ``(N,)`` the weights of the set ``sel`` indexes, ``e`` ``(k, n + 1)``
    standard exponentials (one row per pass). Per pass: ``c = cumsum(w[sel])``
    (float64), positions from ``cumsum(e[p])`` as :func:`sorted_search`,
    ``sel = sel[searchsorted(c, pos, "right")]`` (clipped). Returns the
    composed indices ``(n,)``.
    """

    # ------------------------------------------- the same, drawing from a key

    @_sig(
        "void(float64[:, ::1], float32[:, ::1], uint64[::1], float64, float64, float64, "
        "float64, float64, float64, float32[:, ::1], float64[:, ::1])"
    )
    def motion_into(q: F64_2D, cs: F32_2D, keys: NDArray[np.uint64], sx: float, sy: float,
                    st: float, d0: float, d1: float, d2: float, z: F32_2D, out: F64_2D) -> None:
        """New particle rows into ``out`` ``(3, N)``: rows ``q`` moved by ``(d0, d1, d2)``.

        ``z`` ``(3, N)`` float32 (written): the standard normals, row-major
        the first ``3N`` of the stream of ``keys[0]`` (:func:`normals_into`);
        ``cs`` ``(2, N)`` float32 cos and sin of the yaws, ``sx, sy, st`` the
        noise std per axis (m, m, rad), ``(d0, d1, d2)`` the body-frame
        increment (m, m, rad). Yaw wrapped to ``[-π, π]`` by ``θ -
        2π·rint(θ/2π)``. (The caller allocates ``out``: returning a new
        array from a kernel costs more than the whole motion of 1,000
        particles here, numba boxes it through a pickled dtype.)
        """
        normals_into(keys[0], z.reshape(z.size))
        n = q.shape[1]
        inv = 1.0 / _TWO_PI
        for i in range(n):
            c = np.float64(cs[0, i])
            s = np.float64(cs[1, i])
            out[0, i] = q[0, i] + (sx * np.float64(z[0, i]) + d0 * c - d1 * s)
            out[1, i] = q[1, i] + (sy * np.float64(z[1, i]) + d1 * c + d0 * s)
            y = q[2, i] + (st * np.float64(z[2, i]) + d2)
            out[2, i] = y - _TWO_PI * np.rint(y * inv)

    @_sig("int64[::1](float64[::1], uint64, int64)")
    def sorted_search_rng(c: F64_1D, key: np.uint64, n: int) -> I64_1D:
        """:func:`sorted_search` of the stream's first ``n + 1`` exponentials."""
        e = np.empty(n + 1)
        exponentials_into(key, e)
        return sorted_search(c, e)

    def _more_passes_rng(w: NDArray, sel: I64_1D, key: np.uint64, k: int) -> I64_1D:
        m = sel.shape[0] + 1
        e = np.empty(k * m)
        exponentials_into(key, e)
        return more_passes(w, sel, e.reshape((k, m)))

    more_passes_rng = _nb.njit(
        ["int64[::1](float32[::1], int64[::1], uint64, int64)",
         "int64[::1](float64[::1], int64[::1], uint64, int64)"],
        cache=_CACHE, nogil=True, error_model="numpy",
    )(_more_passes_rng)
    more_passes_rng.__doc__ = """:func:`more_passes` with ``e`` ``(k, n + 1)`` = the stream's first
    ``k·(n + 1)`` exponentials of ``key`` (row-major)."""

    # ------------------------------------------------------------------ KLD

    @_sig(
        "int64(float64[:, ::1], int64[::1], int64[::1], float64[::1], float64[::1], int64[::1], "
        "int64[::1], int64, int64[::1])"
    )
    def kld_stop(q: F64_2D, idx: I64_1D, order: I64_1D, scale: F64_1D, offset: F64_1D,
                 coef: I64_1D, table: I64_1D, t0: int, kmax: I64_1D) -> int:
        """Number of draws KLD-sampling keeps; marks first hits in ``table``.

        Draw ``i`` (time order) is particle ``idx[order[i]]`` of the rows
        ``q`` ``(3, N)``; its bin key is ``coef · int64(q·scale + offset)``; it is
        the first hit of its bin if ``table[key] > t0 + i`` (then set to
        it). With ``k_i`` the occupied bins after draw ``i``, returns the
        first ``i + 1`` with ``k_i <= kmax[i]``, else ``len(order)``.
        """
        nmax = order.shape[0]
        k = 0
        for i in range(nmax):
            m = idx[order[i]]
            key = (coef[0] * np.int64(q[0, m] * scale[0] + offset[0])
                   + coef[1] * np.int64(q[1, m] * scale[1] + offset[1])
                   + coef[2] * np.int64(q[2, m] * scale[2] + offset[2]))
            if key < 0 or key >= table.shape[0]:
                raise IndexError("KLD bin outside the map's table")
            t = t0 + i
            if table[key] > t:
                table[key] = t
                k += 1
            if k <= kmax[i]:
                return i + 1
        return nmax

    # ------------------------------------------------- one fused correction

    @_sig(
        "Tuple((float64, float64, int64))(float64[:, ::1], float32[:, ::1], float32[::1], "
        "boolean, float32[::1], int64, float32[::1], uint64[::1], int64, float64, boolean, "
        "float64[:, ::1], int64[::1], int64[::1], int64, int64[::1], float64[::1], "
        "float32[::1], float64[:, ::1])"
    )
    def correct(q: F64_2D, gk: F32_2D, gs: F32_1D, has_ref: bool, table: F32_1D, stride: int,
                z: F32_1D, keys: NDArray[np.uint64], k_more: int, ess_min: float, kld: bool,
                kf: F64_2D, kcoef: I64_1D, ktable: I64_1D, kt0: int, kmax: I64_1D,
                out: F64_1D, cs: F32_1D, stats: F64_2D) -> tuple[float, float, int]:
        """One correction of particle rows ``q`` ``(3, N)``: weigh, resample, summarise.

        :func:`weights_fused` with its arrays packed: ``gk`` ``(4, K)`` =
        ``bx, by, nhiv, gain``; ``gs`` ``(8,)`` = ``rx, ry, scale, ox, oy, hx,
        hy, floor``; ``z`` the values. If the total weight is ``> 0`` and the
        ESS fraction ``(Σw)²/(N·Σw²)`` is ``>= ess_min``: the roulette wheel
        from the exponentials of ``keys[0]`` (:func:`sorted_search_rng`),
        then either ``k_more`` further passes from ``keys[1]``
        (:func:`more_passes_rng`) or, if ``kld``, KLD-sampling with the
        permutation of ``keys[1]`` (:func:`permutation`, :func:`kld_stop`
        with ``kf`` = (scale, offset) rows, ``kcoef``, ``ktable``, ``kmax``
        and ``kt0`` the table time offset), then :func:`gather` and
        :func:`summary`. (Few, mostly array arguments: the dispatcher's
        per-argument cost, ~0.2 µs for a numpy scalar, added up to more than
        the resampling.)

        Returns ``(total, ess, m)``, ``m`` the new set's size (0: not
        resampled — total not ``> 0`` or ESS below ``ess_min``). Writes the
        new rows ``(3, m)`` row-major into ``out[:3m]``, their cos/sin rows
        ``(2, m)`` into ``cs[:2m]`` and ``stats`` ``(5, 3)`` = mean,
        covariance (3 rows), spread. (Outputs from the caller: see
        :func:`motion_into`.)
        """
        n = q.shape[1]
        w, c = weights_fused(q, gk[0], gk[1], z, gk[2], has_ref, gs[0], gs[1], table, gs[2],
                             gs[3], gs[4], gs[5], gs[6], stride, gk[3], gs[7])
        total = c[n - 1]
        ss = 0.0
        for i in range(n):
            wi = np.float64(w[i])
            ss += wi * wi
        ess = total * total / (n * ss) if ss > 0.0 else 0.0
        if not (total > 0.0 and ess >= ess_min):
            return total, ess, 0
        if kld:
            idx = sorted_search_rng(c, keys[0], kmax.shape[0])
            order = permutation(keys[1], kmax.shape[0])
            stop = kld_stop(q, idx, order, kf[0], kf[1], kcoef, ktable, kt0, kmax)
            sel = np.empty(stop, dtype=np.int64)
            for i in range(stop):
                sel[i] = idx[order[i]]
        else:
            sel = sorted_search_rng(c, keys[0], n)
            if k_more > 0:
                sel = more_passes_rng(w, sel, keys[1], k_more)
        m = sel.shape[0]
        rows_out = out[: 3 * m].reshape((3, m))
        for i in range(m):
            j = sel[i]
            rows_out[0, i] = q[0, j]
            rows_out[1, i] = q[1, j]
            rows_out[2, i] = q[2, j]
        mean, cov, spread = summary(rows_out, cs[: 2 * m].reshape((2, m)))
        for j in range(3):
            stats[0, j] = mean[j]
            stats[1, j] = cov[0, j]
            stats[2, j] = cov[1, j]
            stats[3, j] = cov[2, j]
            stats[4, j] = spread[j]
        return total, ess, m

    def warmup() -> None:
        """Run every kernel once on a tiny input (loads the cache; no-op cost after)."""
        q = np.zeros((3, 1))
        z32 = np.zeros((3, 1), dtype=np.float32)
        cs = np.ones((2, 1), dtype=np.float32)
        one = np.ones(1, dtype=np.float32)
        f1 = np.float32(1.0)
        e = np.empty((1, 1), dtype=np.float32)
        weight_exponents(q, one, one, one, one, False, f1, f1, one, f1, f1, f1, f1, f1, 1, e, one)
        weights_cumsum(e, one, f1, one)
        weights_fused(q, one, one, one, one, False, f1, f1, one, f1, f1, f1, f1, f1, 1, one, f1)
        summary(q, cs)
        cos_sin(q[0], cs)
        c = np.ones(1)
        sorted_search(c, np.ones(2))
        gather(q, np.zeros(1, dtype=np.int64))
        sel = np.zeros(1, dtype=np.int64)
        more_passes(one, sel, np.ones((1, 2)))
        more_passes(c, sel, np.ones((1, 2)))
        kld_stop(q, sel, sel, c.repeat(3), c.repeat(3), sel.repeat(3), sel + (1 << 62), 0, sel)
        key = np.uint64(1)
        sorted_search_rng(c, key, 1)
        more_passes_rng(one, sel, key, 1)
        more_passes_rng(c, sel, key, 1)
        permutation(key, 2)
        ki = np.zeros(1, dtype=np.int64)
        keys = np.ones(2, dtype=np.uint64)
        uniforms_into(keys, one)
        correct(q, np.ones((4, 1), dtype=np.float32), np.ones(8, dtype=np.float32), False, one,
                1, one, keys, 0, 0.0, False, np.ones((2, 3)), sel.repeat(3), ki, 0, ki,
                np.empty(3), np.empty(2, dtype=np.float32), np.empty((5, 3)))
        motion_into(q, cs, keys, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, z32, np.empty((3, 1)))

else:
    weight_exponents = weights_cumsum = weights_fused = None  # type: ignore[assignment]
    cos_sin = summary = None  # type: ignore[assignment]
    gather = sorted_search = more_passes = kld_stop = None  # type: ignore[assignment]
    exponentials_into = normals_into = permutation = None  # type: ignore[assignment]
    uniforms_into = None  # type: ignore[assignment]
    sorted_search_rng = more_passes_rng = correct = None  # type: ignore[assignment]
    motion_into = None  # type: ignore[assignment]

    def warmup() -> None:
        """No kernels (numpy path): nothing to warm up."""
