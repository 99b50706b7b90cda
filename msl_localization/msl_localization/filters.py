"""Particle-filter localization: one filter loop, the thesis's variants selectable by name.

Variants (§3.6, §6.4 Figs. 6.7–6.14, §6.5):

``standard``
    Uniform initialisation over the free cells at the first reading; per
    reading one roulette-wheel (multinomial) pass; the estimate is the mean of
    the resampled set (Fig. 6.7).
``double``, ``triple``
    After the first pass the resampled set is weighted again (by the same
    reading) and passed through the roulette wheel a second / third time
    before the estimate (Figs. 6.9, 6.11). Re-weighting by the same reading
    is likelihood tempering: ``k`` passes sample from ``∝ prior·L^k``, a
    sharper posterior that discards outlying hypotheses faster at the price of
    over-confidence.
``preprocessed_triple``
    At the first reading four batches (A–D) of particles are spread over the
    free area; the batch with the largest likelihood mass is kept (Fig. 6.13)
    and the others discarded. The first reading is then processed with
    ``zero_motion_updates`` (default 5) further zero-motion correction
    cycles before motion starts ("iterated about five times with zero
    motion", §6.4); then triple resampling per reading (Fig. 6.14). Under an
    equal particle budget the four batches share it: each holds
    ``n_particles // n_batches`` and that is the running set size.
``kld``
    AMCL-style adaptive resampling: KLD-sampling (Fox 2003) draws particles
    until ``n ≥ (k-1)/(2ε)·(1 - 2/(9(k-1)) + sqrt(2/(9(k-1)))·z)³`` with ``k``
    the number of occupied bins (0.5 m × 0.5 m × 10° by default) and
    ``min_particles ≤ n ≤ n_particles``; Augmented MCL (Thrun et al.,
    *Probabilistic Robotics* Table 8.3) injects uniform random particles
    with probability ``max(0, 1 - w_fast/w_slow)`` for recovery. ``z`` is
    used as given (AMCL/nav2's ``pf_z`` = 0.99 convention), not converted
    from a probability.
``tempered_augmented`` (not in the thesis; derived from it, see docs/localization.md)
    What the preprocessing and the extra passes are good at — a sharp first
    estimate from a global belief — without what they cost (an
    over-confident ``L^k`` posterior, a quarter of the budget while
    tracking). Per reading the effective sample size (ESS, Liu & Chen 1998)
    of the single-pass weights decides:

    * ``ESS ≥ ess_threshold·N`` (tracking): one roulette pass, as ``standard``;
    * else (global or degenerate belief): *adaptive tempering* — progressive
      correction (Musso, Oudjane & Le Gland 2001) with an ESS-chosen schedule
      (Jasra et al. 2011; the annealing of Gall et al. 2007): the likelihood
      is applied in stages ``L^Δ1, L^Δ2, …`` with ``ΣΔ = 1`` (so the target
      is the Bayes posterior, not ``L^k``), each ``Δ`` the largest that keeps
      the stage's ESS ``≥ ess_threshold·N``, at most ``max_stages``; between
      stages the set is resampled and moved: roughening-sized Gaussian steps,
      accepted by Metropolis–Hastings against ``1_free·L^β`` while the prior
      is the uniform map prior (the first reading: the MH move leaves the
      stage's target invariant), plain roughening afterwards (regularised
      progressive correction).

    plus Augmented-MCL injection as ``kld`` (``alpha_slow`` 0.001,
    ``alpha_fast`` 0.1), with the average likelihood taken per used value
    (``w_avg^(1/K)``) so that missed pings do not look like a drop in fit.
    All ``N`` particles run (no batch split).

Diversity. Repeated resampling collapses a set onto few distinct states. Two
mechanisms keep it alive, both on by default for every variant: the motion
model's diffusion (``MotionNoise.speed_std``, ``yaw_rate_std``, per
``predict``); and *roughening* after every correction (so also between the
zero-motion cycles of ``preprocessed_triple``) (Gordon, Salmond & Smith 1993): each
dimension gets Gaussian jitter with std ``K·E·n^(-1/3)``, ``E`` the spread
(max − min) of the set in that dimension (yaw: of the residuals about the
circular mean), ``n`` the set size, ``K = roughening_k`` (0.2; 0 disables).
The jitter is drawn together with the next motion noise (independent
Gaussians add in variance), so ``particles`` right after :meth:`update` is the
resampled set itself; a correction without motion in between applies it
first.

Heading. Beacon readings say nothing about yaw; only motion does. From a
global initialisation until the first odometry translation the yaw of every
particle is redrawn uniformly after each resampling (its exact posterior
marginal), so the zero-motion cycles of ``preprocessed_triple`` — which
collapse the set onto very few distinct particles — cannot fix a heading the
data never supported.

Honest covariance. A resampled set can collapse onto a few distinct states;
its covariance then says ~0 while the error is not. The published covariance
is floored (``cov_floor``, on by default, every variant) by a lower bound of
the posterior covariance that does not depend on the particles: with ``Q``
the noise the filter itself added since the last update (motion diffusion and
roughening; the uniform-map variance after a global start) and ``J`` the
Fisher information of the reading at the estimate (the inverse of the
per-reading Cramér–Rao bound, :func:`msl_localization.models.reading_information`),
the linear-Gaussian posterior satisfies ``P = ((P⁻ + Q)⁻¹ + J)⁻¹ ⪰ (Q⁻¹ + J)⁻¹``
in x, y, and ``P_yaw ≥ Q_yaw`` (readings carry no yaw information). The
published matrix is the smallest change of the particle covariance that is
``⪰`` that floor (:func:`floor_covariance`).

Weights. Likelihoods are computed in the linear domain (float32) when that
cannot under- or overflow, else as log-weights; a particle inside an obstacle
or off the map gets weight zero. If every particle is invalid the filter
re-initialises uniformly (counted in ``n_reinit``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msl_localization import kernels as _kernels
from msl_localization import streams as _streams
from msl_localization.errors import FilterConfigError
from msl_localization.models import (
    TWO_PI,
    BeaconReading,
    GridMap,
    MeasurementModel,
    MotionNoise,
    PreparedReading,
    cos_sin_rows,
    likelihood32,
    log_likelihood,
    motion_variance,
    motion_work,
    prepare_reading,
    reading_information,
    sample_motion,
    wrap_angle,
)
from msl_localization.resampling import CUMSUM_RESAMPLERS, RESAMPLERS, multinomial_key

FloatArray = NDArray[np.float64]

TEMPERED = "tempered_augmented"
VARIANTS = ("standard", "double", "triple", "preprocessed_triple", "kld", TEMPERED)
_PASSES = {
    "standard": 1, "double": 2, "triple": 3, "preprocessed_triple": 3, "kld": 1, TEMPERED: 1,
}
_AUGMENTED = ("kld", TEMPERED)
# KLD first-occurrence table: dense over the map's bins up to this many entries
_KLD_TABLE_MAX = 1 << 22


@dataclass(frozen=True)
class FilterConfig:
    """Settings of one particle filter (validated by :meth:`validate`).

    ``n_particles``: the particle budget (max for ``kld``; shared by the start
    batches of ``preprocessed_triple``). ``resampler``: one of
    :data:`msl_localization.resampling.RESAMPLERS` (the thesis uses the
    roulette wheel, ``multinomial``). ``zero_motion_updates``,
    ``alpha_slow``, ``alpha_fast``: ``None`` picks the variant's default
    (5 / 0.001 / 0.1 for the variants that use them, else 0).
    ``tempered_augmented``: ``ess_threshold`` — temper when the single-pass
    ESS is below this fraction of the set; ``stage_ess`` — choose each
    stage's exponent so that its ESS is this fraction; ``max_stages`` — at
    most this many stages per reading; ``mcmc_moves`` — Metropolis–Hastings
    moves per stage under the uniform map prior. ``cov_floor``: floor the
    published covariance (see the module docstring).
    """

    variant: str = TEMPERED
    n_particles: int = 1000
    resampler: str = "multinomial"
    motion: MotionNoise = field(default_factory=MotionNoise)
    measurement: MeasurementModel = field(default_factory=MeasurementModel)
    roughening_k: float = 0.2
    n_batches: int = 4
    zero_motion_updates: int | None = None
    kld_epsilon: float = 0.05
    kld_z: float = 0.99
    kld_bin_xy: float = 0.5
    kld_bin_yaw_deg: float = 10.0
    kld_min_particles: int = 0  # 0: max(50, n_particles // 10)
    alpha_slow: float | None = None
    alpha_fast: float | None = None
    ess_threshold: float = 0.1
    stage_ess: float = 0.5
    max_stages: int = 20
    mcmc_moves: int = 2
    cov_floor: bool = True

    @classmethod
    def from_dict(cls, d: dict[str, Any], prefix: str = "filter") -> FilterConfig:
        """Build from a plain mapping (``motion`` / ``measurement`` sub-mappings), validated."""
        d = dict(d)
        known = set(cls.__dataclass_fields__)
        for k in d:
            if k not in known:
                raise FilterConfigError(f"{prefix}.{k}", "unknown setting")
        sub: dict[str, Any] = {}
        for key, typ in (("motion", MotionNoise), ("measurement", MeasurementModel)):
            if key in d:
                v = d.pop(key)
                if isinstance(v, typ):
                    sub[key] = v
                    continue
                if not isinstance(v, dict):
                    raise FilterConfigError(f"{prefix}.{key}", "must be a mapping")
                fields = set(typ.__dataclass_fields__)
                for k in v:
                    if k not in fields:
                        raise FilterConfigError(f"{prefix}.{key}.{k}", "unknown setting")
                try:
                    sub[key] = typ(**{k: float(x) for k, x in v.items()})
                except (TypeError, ValueError) as e:
                    raise FilterConfigError(f"{prefix}.{key}", f"bad value: {e}") from None
        cfg = cls(**d, **sub)
        cfg.validate(prefix)
        return cfg

    @property
    def passes(self) -> int:
        """Roulette-wheel passes per reading (1, 2 or 3; ``tempered_augmented``: 1 or more)."""
        return _PASSES[self.variant]

    @property
    def zero_motion(self) -> int:
        """Extra zero-motion correction cycles on the first reading."""
        if self.zero_motion_updates is not None:
            return self.zero_motion_updates
        return 5 if self.variant == "preprocessed_triple" else 0

    @property
    def batches(self) -> int:
        """Number of start batches (1 unless ``preprocessed_triple``)."""
        return self.n_batches if self.variant == "preprocessed_triple" else 1

    @property
    def running_particles(self) -> int:
        """Size of the set between updates (max for ``kld``)."""
        return self.n_particles // self.batches

    @property
    def kld_min(self) -> int:
        """Minimum particle count of KLD-sampling."""
        if self.kld_min_particles > 0:
            return min(self.kld_min_particles, self.n_particles)
        return min(self.n_particles, max(50, self.n_particles // 10))

    @property
    def alphas(self) -> tuple[float, float]:
        """``(alpha_slow, alpha_fast)`` of Augmented-MCL injection (0, 0 = off)."""
        dslow, dfast = (0.001, 0.1) if self.variant in _AUGMENTED else (0.0, 0.0)
        return (
            dslow if self.alpha_slow is None else self.alpha_slow,
            dfast if self.alpha_fast is None else self.alpha_fast,
        )

    @property
    def tempered(self) -> bool:
        """True for the variant with ESS-adaptive tempering."""
        return self.variant == TEMPERED

    def validate(self, prefix: str = "filter") -> None:
        """Raise :class:`FilterConfigError` naming the first invalid setting."""
        if self.variant not in VARIANTS:
            raise FilterConfigError(f"{prefix}.variant", f"must be one of {list(VARIANTS)}")
        if self.resampler not in RESAMPLERS:
            raise FilterConfigError(f"{prefix}.resampler", f"must be one of {sorted(RESAMPLERS)}")
        if not isinstance(self.n_batches, int) or self.n_batches < 1:
            raise FilterConfigError(f"{prefix}.n_batches", "must be an integer >= 1")
        if not isinstance(self.n_particles, int) or self.n_particles < 4 * self.batches:
            raise FilterConfigError(
                f"{prefix}.n_particles", f"must be an integer >= {4 * self.batches}"
            )
        if not (math.isfinite(self.roughening_k) and self.roughening_k >= 0):
            raise FilterConfigError(f"{prefix}.roughening_k", "must be >= 0")
        if self.zero_motion_updates is not None and self.zero_motion_updates < 0:
            raise FilterConfigError(f"{prefix}.zero_motion_updates", "must be >= 0")
        if not 0 < self.kld_epsilon < 1:
            raise FilterConfigError(f"{prefix}.kld_epsilon", "must be in (0, 1)")
        if not (math.isfinite(self.kld_z) and self.kld_z > 0):
            raise FilterConfigError(f"{prefix}.kld_z", "must be > 0")
        if not self.kld_bin_xy > 0:
            raise FilterConfigError(f"{prefix}.kld_bin_xy", "must be > 0")
        if not 0 < self.kld_bin_yaw_deg <= 360:
            raise FilterConfigError(f"{prefix}.kld_bin_yaw_deg", "must be in (0, 360]")
        if self.kld_min_particles < 0:
            raise FilterConfigError(f"{prefix}.kld_min_particles", "must be >= 0")
        slow, fast = self.alphas
        if not (0 <= slow <= 1 and 0 <= fast <= 1):
            raise FilterConfigError(f"{prefix}.alpha_slow", "alphas must be in [0, 1]")
        if slow > 0 and fast <= slow:
            raise FilterConfigError(f"{prefix}.alpha_fast", "must be > alpha_slow")
        if not 0 < self.ess_threshold < 1:
            raise FilterConfigError(f"{prefix}.ess_threshold", "must be in (0, 1)")
        if not 0 < self.stage_ess < 1:
            raise FilterConfigError(f"{prefix}.stage_ess", "must be in (0, 1)")
        if not isinstance(self.max_stages, int) or self.max_stages < 1:
            raise FilterConfigError(f"{prefix}.max_stages", "must be an integer >= 1")
        if not isinstance(self.mcmc_moves, int) or self.mcmc_moves < 0:
            raise FilterConfigError(f"{prefix}.mcmc_moves", "must be an integer >= 0")
        self.motion.validate(f"{prefix}.motion")
        self.measurement.validate(f"{prefix}.measurement")

    def with_(self, **kw: Any) -> FilterConfig:
        """A validated copy with some fields replaced."""
        cfg = replace(self, **kw)
        cfg.validate()
        return cfg


@dataclass(frozen=True)
class Estimate:
    """Pose estimate: ``pose`` ``(3,)`` (x m, y m, yaw rad) and ``cov`` ``(3, 3)``.

    The covariance is in (x, y, yaw) order with yaw residuals taken on the
    circle about the circular mean. ``cov`` is what the filter publishes (the
    particle covariance, floored when the filter's ``cov_floor`` is on);
    ``particle_cov`` is the covariance of the particle set itself (``None``
    when the two are the same object).
    """

    pose: FloatArray
    cov: FloatArray
    particle_cov: FloatArray | None = None


_ONES: dict[tuple[int, type], NDArray] = {}
# KLD arguments of kernels.correct for the other variants (unused there)
_NO_KLD = (np.zeros((2, 3)), np.zeros(3, dtype=np.int64), np.zeros(1, dtype=np.int64),
           np.zeros(1, dtype=np.int64))


_WARM = [False]


def _warmup_kernels() -> None:
    """Run the numba kernels once per process (a tiny call: no compile in a first tick)."""
    if not _WARM[0]:
        _kernels.warmup()
        _WARM[0] = True


def _ones(n: int, dtype: type) -> NDArray:
    """A cached read-only vector of ``n`` ones (sums as BLAS dot products: one fast call)."""
    o = _ONES.get((n, dtype))
    if o is None:
        if len(_ONES) > 64:
            _ONES.clear()
        o = _ONES[(n, dtype)] = np.ones(n, dtype=dtype)
        o.setflags(write=False)
    return o


def _summary(
    particles: FloatArray,
    weights: ArrayLike | None = None,
    cs_out: NDArray[np.float32] | None = None,
) -> tuple[Estimate, FloatArray, NDArray[np.float32]]:
    """Estimate, spread ``(3,)`` (max − min of x, y and the yaw residuals) and ``cos_sin``.

    ``cos_sin`` ``(2, N)`` float32: cos and sin of the particles' yaws
    (:func:`msl_localization.models.cos_sin_rows`, into ``cs_out`` if
    given), reused by the next motion.
    """
    if weights is None and _kernels.ENABLED:  # the same in one fused pass
        cs = np.empty((2, particles.shape[0]), dtype=np.float32) if cs_out is None else cs_out
        mean_, cov_, spread_ = _kernels.summary(_kernels.rows(particles), cs)
        return Estimate(mean_, cov_), spread_, cs
    q = particles.T  # (3, N) view: contiguous rows in the filter's layout
    n = q.shape[1]
    cs = cos_sin_rows(q[2], cs_out)  # float32 trig (SIMD)
    if weights is None:
        mx, my = (q[:2] @ _ones(n, np.float64)).tolist()
        mx /= n
        my /= n
        c, s = (cs @ _ones(n, np.float32)).tolist()
    else:
        w = np.asarray(weights, dtype=float)
        w = w / w.sum()
        mx, my = (q[:2] @ w).tolist()
        c, s = (cs @ w).tolist()
    yaw = math.atan2(s, c)
    mean = np.array([[mx], [my], [yaw]])
    r = q - mean
    hi = r.max(axis=1)
    lo = r.min(axis=1)
    if hi[2] > math.pi or lo[2] < -math.pi:  # yaw residuals across ±π: wrap them
        r2 = r[2]
        r2 -= TWO_PI * np.rint(r2 * (1.0 / TWO_PI))
        hi[2] = r2.max()
        lo[2] = r2.min()
    if weights is None:
        cov = np.einsum("ij,kj->ik", r, r)
        cov *= 1.0 / n
    else:
        cov = (r * w) @ r.T
    hi -= lo
    return Estimate(mean[:, 0], cov), hi, cs


def estimate(particles: FloatArray, weights: ArrayLike | None = None) -> Estimate:
    """Weighted mean and covariance of particles ``(N, 3)``; yaw averaged on the circle.

    ``weights`` ``(N,)`` non-negative (uniform if ``None``). The yaw mean is
    ``atan2(Σ w sin θ, Σ w cos θ)``; the covariance is ``Σ w r rᵀ`` with the
    residuals ``r = (x - x̄, y - ȳ, wrap(θ - θ̄))`` (the maximum-likelihood
    form, normalised by the total weight).
    """
    return _summary(particles, weights)[0]


def floor_covariance(
    cov: FloatArray, floor_xy: tuple[float, float, float], floor_yaw: float
) -> FloatArray:
    """The smallest change of ``cov`` ``(3, 3)`` that is at least the floor.

    ``floor_xy`` = ``(F_xx, F_xy, F_yy)`` (m², positive definite),
    ``floor_yaw`` (rad², ``>= 0``). Returns ``R`` with ``R ⪰ cov``,
    ``R_xy ⪰ F_xy`` and ``R_yaw,yaw ≥ floor_yaw``: in the metric of ``F``
    (``W = L⁻¹ C_xy L⁻ᵀ``, ``F = L Lᵀ``) every eigenvalue of ``W`` below 1
    is raised to 1, the yaw variance to ``floor_yaw``; the cross-covariances
    are kept (only the diagonal blocks grow, so ``R - cov ⪰ 0``). Returns
    ``cov`` itself when it already satisfies the floor. Scalar arithmetic
    (a 2×2 problem).
    """
    c = cov.tolist()
    a, b, d = c[0][0], c[0][1], c[1][1]
    f11, f12, f22 = floor_xy
    raise_yaw = c[2][2] < floor_yaw
    # fast path: the smallest eigenvalue of C_xy is at least the largest of F
    if not raise_yaw and 0.5 * (a + d) - math.hypot(0.5 * (a - d), b) >= 0.5 * (
        f11 + f22
    ) + math.hypot(0.5 * (f11 - f22), f12):
        return cov
    l11 = math.sqrt(f11)
    l21 = f12 / l11
    l22 = math.sqrt(max(f22 - l21 * l21, 1e-12 * f22))
    i11, i22 = 1.0 / l11, 1.0 / l22
    i21 = -l21 * i11 * i22
    # W = L⁻¹ C L⁻ᵀ with L⁻¹ = [[i11, 0], [i21, i22]]
    w11 = i11 * i11 * a
    w12 = i11 * (i21 * a + i22 * b)
    w22 = i21 * i21 * a + 2.0 * i21 * i22 * b + i22 * i22 * d
    h = 0.5 * (w11 + w22)
    g = math.hypot(0.5 * (w11 - w22), w12)
    lo, hi = h - g, h + g  # eigenvalues of W
    if lo >= 1.0 and not raise_yaw:
        return cov
    out = cov.copy()
    if lo < 1.0:
        # eigenvector of the larger eigenvalue: (w12, hi - w11) or (hi - w22, w12)
        vx, vy = (w12, hi - w11) if abs(hi - w11) >= abs(hi - w22) else (hi - w22, w12)
        nv = math.hypot(vx, vy)
        if nv == 0.0:  # W ∝ I
            vx, vy = 1.0, 0.0
        else:
            vx, vy = vx / nv, vy / nv
        ux, uy = -vy, vx  # eigenvector of ``lo``
        add_hi, add_lo = max(0.0, 1.0 - hi), 1.0 - lo
        e11 = add_hi * vx * vx + add_lo * ux * ux
        e12 = add_hi * vx * vy + add_lo * ux * uy
        e22 = add_hi * vy * vy + add_lo * uy * uy
        # R_xy = C + L E Lᵀ with L = [[l11, 0], [l21, l22]]
        out[0, 0] += l11 * l11 * e11
        out[0, 1] += l11 * (l21 * e11 + l22 * e12)
        out[1, 0] = out[0, 1]
        out[1, 1] += l21 * l21 * e11 + 2.0 * l21 * l22 * e12 + l22 * l22 * e22
    if raise_yaw:
        out[2, 2] = floor_yaw
    return out


def information_floor(
    q_xy: tuple[float, float], j: tuple[float, float, float]
) -> tuple[float, float, float]:
    """``(Q⁻¹ + J)⁻¹`` ``(F_xx, F_xy, F_yy)`` for ``Q = diag(q_xy)`` m² and ``J`` 1/m²."""
    a = 1.0 / q_xy[0] + j[0]
    b = j[1]
    d = 1.0 / q_xy[1] + j[2]
    det = a * d - b * b
    return d / det, -b / det, a / det


def take_rows(p: FloatArray, idx: NDArray[np.int64]) -> FloatArray:
    """``p[idx]`` for particles ``(N, 3)``, returned with contiguous columns.

    ``idx`` ``(n,)`` in ``[0, N)`` (the kernel path raises ``IndexError``
    for a negative index instead of wrapping around).
    """
    if _kernels.ENABLED and idx.dtype == np.int64:
        return _kernels.gather(_kernels.rows(p), np.ascontiguousarray(idx)).T
    return p.T.take(idx, axis=1).T


def kld_bound(k: ArrayLike, epsilon: float, z: float) -> FloatArray:
    """Fox (2003) sample count for ``k`` occupied bins (``0`` for ``k <= 1``).

    ``n = (k-1)/(2ε) · (1 - 2/(9(k-1)) + sqrt(2/(9(k-1))) · z)³``.
    """
    k = np.asarray(k, dtype=float)
    km1 = np.maximum(k - 1.0, 1.0)
    a = 2.0 / (9.0 * km1)
    n = km1 / (2.0 * epsilon) * (1.0 - a + np.sqrt(a) * z) ** 3
    return np.where(k > 1, n, 0.0)


def kld_bin_keys(particles: FloatArray, bin_xy: float, bin_yaw: float) -> NDArray[np.int64]:
    """One int64 key per particle ``(N, 3)`` for its (x, y, yaw) histogram bin."""
    off = 1 << 20
    ix = np.floor(particles[:, 0] / bin_xy).astype(np.int64) + off
    iy = np.floor(particles[:, 1] / bin_xy).astype(np.int64) + off
    it = np.floor((particles[:, 2] % (2 * np.pi)) / bin_yaw).astype(np.int64)
    return (ix << 42) | (iy << 21) | it


def best_batch(logw: FloatArray) -> int:
    """Index of the batch (row of ``(b, m)`` log-weights) with the largest weight mass.

    Mass = ``log Σ exp(logw)`` per row; a row of all ``-inf`` has mass ``-inf``.
    """
    mx = np.max(logw, axis=1, keepdims=True)
    safe = np.where(np.isfinite(mx), mx, 0.0)
    with np.errstate(divide="ignore"):
        mass = np.log(np.sum(np.exp(logw - safe), axis=1)) + safe[:, 0]
    return int(np.argmax(mass))


def log_normalize(logw: FloatArray) -> FloatArray:
    """Normalised weights ``(N,)`` from log-weights (``-inf`` → 0). Needs one finite entry."""
    m = np.max(logw)
    w = np.exp(logw - m)
    return w / w.sum()


def ess_fraction(w: ArrayLike, total: float | None = None) -> float:
    """Effective sample size over the set size, ``(Σw)² / (n·Σw²)`` (1 = uniform weights).

    ``total``: ``Σw`` if known.
    """
    w = np.asarray(w)
    s = float(w.sum(dtype=np.float64)) if total is None else total
    w2 = float(np.dot(w, w))
    return s * s / (w.size * w2) if w2 > 0 else 0.0


def tempering_step(logl: FloatArray, remaining: float, target: float) -> float:
    """The largest ``Δ ∈ (0, remaining]`` with ESS fraction of ``exp(Δ·logl)`` ``≥ target``.

    ``logl`` ``(N,)`` log-likelihoods (``-inf`` allowed, one finite entry
    needed). The ESS of tempered weights falls with ``Δ``; it is evaluated
    on a geometric grid of 24 values down to ``remaining·2⁻²³`` at once and
    interpolated (log Δ) between the bracketing grid points — the schedule
    needs no more precision than that.
    """
    fin = np.isfinite(logl)
    lf = logl[fin]
    lf = lf - lf.max()
    n = logl.size
    deltas = remaining * np.exp2(-np.arange(24.0))  # (G,) descending
    e = np.exp(deltas[:, None] * lf[None, :])  # (G, M)
    s1 = e.sum(axis=1)
    s2 = np.einsum("gm,gm->g", e, e)
    ess = s1 * s1 / (n * s2)
    ok = ess >= target
    if ok[0]:
        return remaining
    if not ok.any():
        return float(deltas[-1])
    j = int(np.argmax(ok))  # first (largest) admissible Δ; j - 1 is not admissible
    la, lb = math.log(deltas[j]), math.log(deltas[j - 1])
    ea, eb = float(ess[j]), float(ess[j - 1])
    t = (ea - target) / (ea - eb) if ea != eb else 0.0
    return math.exp(la + t * (lb - la))


class FreeLookup:
    """``free(xy32)`` ``(N,)`` float32: 1 where a position lies in a free cell, else 0.

    The cells of :meth:`GridMap.is_free` (off the map and NaN = not free),
    from float32 positions ``(2, N)`` (the likelihood's own copy, so the hot
    path casts once) and a padded table. float32 resolves 1e-4 of a cell on
    maps up to ~1,000 cells across: only a position that close to a cell
    border can be classified differently from the float64 lookup.
    """

    def __init__(self, grid_map: GridMap) -> None:
        m = grid_map
        f32 = np.float32
        self._table = np.pad(~m.grid, 1, constant_values=False).ravel().astype(f32)
        self._scale = f32(1.0 / m.resolution)
        # cell (c, r) of the map sits at (c + 1, r + 1) of the padded table
        self._offset = np.array(
            [[1.0 - m.origin[0] / m.resolution], [1.0 - m.origin[1] / m.resolution]], dtype=f32
        )
        self._hi = np.array([[m.cols + 1.0], [m.rows + 1.0]], dtype=f32)
        self._stride = m.cols + 2

    def kernel_args(self) -> tuple:
        """The lookup's constants for :func:`msl_localization.kernels.weights_cumsum`.

        ``(table (M,) float32, scale, ox, oy, hx, hy (float32), stride (int))``.
        """
        f32 = np.float32
        o = self._offset[:, 0]
        h = self._hi[:, 0]
        return (self._table, self._scale, f32(o[0]), f32(o[1]), f32(h[0]), f32(h[1]),
                int(self._stride))

    def __call__(self, xy32: NDArray[np.float32]) -> NDArray[np.float32]:
        """Free-cell indicator ``(N,)`` of float32 positions ``(2, N)``."""
        f = xy32 * self._scale
        f += self._offset
        np.maximum(f, 0.0, out=f)  # left of / below the map -> the padding (NaN stays)
        np.fmin(f, self._hi, out=f)  # right of / above the map, NaN -> the padding
        i = f.astype(np.intp)
        flat = i[1] * self._stride
        flat += i[0]
        return self._table[flat]


class ParticleFilter:
    """One robot's particle filter (pure numpy; the node holds one per robot).

    Use: ``pf.predict(odom_delta, dt)`` with each odometry increment, then
    ``pf.update(reading)`` with each beacon reading, which returns the
    :class:`Estimate`. Until the first reading the filter has no particles
    (global localization starts at the first reading); :meth:`reset_gaussian`
    sets a known pose (``initialpose``) instead.

    ``particles`` ``(n, 3)`` and ``weights`` ``(n,)`` are the current set
    (after resampling the weights are uniform). Counters: ``n_updates``,
    ``n_reinit``, ``n_injected``, ``n_tempered`` (readings corrected in more
    than one stage), ``last_stages`` (stages of the last correction).
    """

    def __init__(self, grid_map: GridMap, config: FilterConfig, rng: np.random.Generator) -> None:
        config.validate()
        self.map = grid_map
        self.config = config
        self.rng = rng
        self._draw = CUMSUM_RESAMPLERS[config.resampler]
        self._passes = config.passes
        self._tempered = config.tempered
        self._free = FreeLookup(grid_map)
        self._free_args = self._free.kernel_args() if _kernels.ENABLED else ()
        self._kargs_for: object = None  # the reading geometry of ``_kargs``
        self._kargs: tuple = ()
        _warmup_kernels()
        self._bin_yaw = math.radians(config.kld_bin_yaw_deg)
        self._alphas = config.alphas
        self._is_kld = config.variant == "kld"
        # The roulette wheel's variates are streams of keys drawn from ``rng`` at the
        # start of each correction (every path, so the numpy path draws the same):
        # one key, two for the extra passes or KLD's permutation.
        self._keyed = config.resampler == "multinomial"
        self._two_keys = self._passes > 1 or self._is_kld
        self._fused = _kernels.ENABLED and self._keyed  # one kernel call per correction
        self._kld_kargs: tuple = ()
        self._packed_for: object = None  # the reading geometry of ``_packed`` (kernels.correct)
        self._packed: tuple = ()
        self.particles: FloatArray = np.empty((0, 3))
        self.last_estimate: Estimate | None = None
        self.n_updates = 0
        self.n_reinit = 0
        self.n_injected = 0
        self.n_tempered = 0
        self.last_stages = 0
        self.w_slow = 0.0
        self.w_fast = 0.0
        self._global_pending = True
        # Yaw is not observable from beacon readings, only through motion: from
        # a global initialisation until the first odometry translation the yaw
        # keeps its prior (uniform) — redrawn after each resampling, so that
        # resampling cannot pick a heading the data never supported.
        self._yaw_unobserved = False
        # True while the prior of the set is the uniform map prior (a global
        # start, until its first correction is complete): MH moves are exact.
        self._uniform_prior = False
        # Roughening std (3,) decided at the last correction, applied with the
        # next motion (same distribution, no extra random draws).
        self._rough_sigma: tuple[float, float, float] | None = None
        # motion work arrays per set size; rows 3-4 of ``_work[n]`` hold cos and sin of
        # the yaws of the particle array ``_cs_for`` (written by the last estimate)
        self._work: dict[int, NDArray[np.float32]] = {}
        self._cs_for: FloatArray | None = None
        # Variance (x, y, yaw) of the noise the filter added since the last
        # update: the Q of the covariance floor.
        self._q = [math.inf, math.inf, math.inf]
        self._prep_for: BeaconReading | None = None
        self._prep: PreparedReading | None = None
        self._geom_cache: dict = {}
        self._kld_table: NDArray[np.int64] | None = None
        self._kld_need: FloatArray | None = None
        self._kld_offset_t = 0

    # ----------------------------------------------------------- state control

    @property
    def weights(self) -> FloatArray:
        """``(n,)`` normalised weights of ``particles`` (uniform: the set is resampled)."""
        n = self.particles.shape[0]
        return np.full(n, 1.0 / n) if n else np.empty(0)

    @property
    def initialized(self) -> bool:
        """True once the filter holds particles."""
        return not self._global_pending

    def reset_global(self) -> None:
        """Forget everything: the next reading starts a global localization."""
        self.particles = np.empty((0, 3))
        self.last_estimate = None
        self.w_slow = self.w_fast = 0.0
        self._rough_sigma = None
        self._global_pending = True

    def reset_gaussian(self, pose: ArrayLike, cov: ArrayLike) -> None:
        """Re-initialise around ``pose`` ``(3,)`` with covariance ``cov`` ``(3, 3)``.

        Draws ``running_particles`` poses from the Gaussian (AMCL's
        ``initialpose``); draws in obstacles are redrawn a few times, the rest
        kept (they get weight zero at the next reading). No preprocessing
        phase follows.
        """
        mean = np.asarray(pose, dtype=float).reshape(3)
        c = np.asarray(cov, dtype=float).reshape(3, 3)
        c = 0.5 * (c + c.T) + np.eye(3) * 1e-9
        n = self.config.running_particles
        p = self.rng.multivariate_normal(mean, c, size=n, method="eigh")
        for _ in range(10):
            bad = ~self.map.is_free(p[:, :2])
            if not bad.any():
                break
            p[bad] = self.rng.multivariate_normal(mean, c, size=int(bad.sum()), method="eigh")
        p[:, 2] = wrap_angle(p[:, 2])
        self.particles = np.asfortranarray(p)
        self.w_slow = self.w_fast = 0.0
        self._rough_sigma = None
        self._global_pending = False
        self._yaw_unobserved = False
        self._uniform_prior = False
        self._q = [float(c[0, 0]), float(c[1, 1]), float(c[2, 2])]
        self.last_estimate = estimate(self.particles)

    # ------------------------------------------------------------- the loop

    def predict(self, delta: ArrayLike, dt: float) -> None:
        """Move the particles by a body-frame odometry increment ``(3,)`` over ``dt`` s.

        Ignored before the first reading (the start pose is unknown anyway).
        """
        if self._global_pending:
            return
        d = tuple(delta.tolist() if isinstance(delta, np.ndarray) else map(float, delta))
        if self._yaw_unobserved and (d[0] != 0.0 or d[1] != 0.0):
            self._yaw_unobserved = False  # from now on motion informs the heading
        rough = self._rough_sigma
        var_xy, var_yaw = motion_variance(d, dt, self.config.motion)
        self._add_noise(var_xy, var_yaw, rough)
        p = self.particles
        n = p.shape[0]
        work = self._work_for(n)
        if _kernels.ENABLED and self._cs_for is p:  # sample_motion's kernel path, inlined
            ex = (0.0, 0.0, 0.0) if rough is None else rough
            out = np.empty((3, n))
            _kernels.motion_into(
                _kernels.rows(p), work[3:5], _streams.draw_keys(self.rng, 1),
                math.sqrt(var_xy + ex[0] ** 2), math.sqrt(var_xy + ex[1] ** 2),
                math.sqrt(var_yaw + ex[2] ** 2), d[0], d[1], d[2], work[:3], out,
            )
            self.particles = out.T
        else:
            cs = None if self._cs_for is p else cos_sin_rows(p[:, 2], work[3:5])
            self.particles = sample_motion(p, d, dt, self.config.motion, self.rng, rough, cs,
                                           work)
        self._rough_sigma = None
        self._cs_for = None

    def update(self, reading: BeaconReading) -> Estimate:
        """Correct with one beacon reading; returns the new :class:`Estimate`.

        ``reading`` must be valid (:meth:`BeaconReading.validate`).
        """
        cfg = self.config
        if self._global_pending:
            self._global_init(reading)
            est = self._correct(reading)
            for _ in range(cfg.zero_motion):
                est = self._correct(reading)  # zero motion: roughening is the only move
        else:
            est = self._correct(reading)
        if cfg.cov_floor:
            est = self._floored(est)
        self._q = [0.0, 0.0, 0.0]
        self.n_updates += 1
        self.last_estimate = est
        return est

    # ------------------------------------------------------------ internals

    def _prepared(self, reading: BeaconReading) -> PreparedReading:
        if reading is not self._prep_for:  # constants once per reading
            self._prep = prepare_reading(
                reading, self.config.measurement, self.map.diagonal, self._geom_cache
            )
            self._prep_for = reading
        return self._prep

    def log_weights(self, particles: FloatArray, reading: BeaconReading) -> FloatArray:
        """Log-weights ``(N,)`` of particles ``(N, 3)`` for ``reading``.

        The measurement log-likelihood, and ``-inf`` (weight zero) for a
        particle inside an obstacle or off the map.
        """
        pr = self._prepared(reading)
        ll = log_likelihood(particles, reading, self.config.measurement, self.map.diagonal, pr)
        ll[~self.map.is_free(particles)] = -np.inf
        return ll

    def _weights(self, particles: FloatArray, reading: BeaconReading) -> tuple[NDArray, float]:
        """Unnormalised weights ``w`` ``(N,)`` and ``log_scale``: likelihood = ``w·e^log_scale``.

        Zero for particles in obstacles or off the map. Linear float32 when
        safe (``log_scale`` 0), else from the log-likelihood (``w`` ≤ 1).
        """
        pr = self._prepared(reading)
        if pr.geometry.linear:
            q32 = particles.T[:2].astype(np.float32)
            w = likelihood32(q32, pr)
            w *= self._free(q32)
            return w, 0.0
        ll = self.log_weights(particles, reading)
        top = float(np.max(ll))
        if top == -np.inf:
            return np.zeros_like(ll), 0.0
        return np.exp(ll - top), top

    def _weights_cumsum(
        self, particles: FloatArray, reading: BeaconReading
    ) -> tuple[NDArray, float, NDArray[np.float64]]:
        """:meth:`_weights` and the float64 cumulative sum ``(N,)`` of the weights."""
        pr = self._prepared(reading)
        g = pr.geometry
        if g.linear and _kernels.ENABLED:  # likelihood × free cell and cumsum, fused
            bx, by, nhiv, has_ref, rx, ry, tab, sc, ox, oy, hx, hy, st, gain, fl = \
                self._kernel_args(g)
            w, c = _kernels.weights_fused(
                _kernels.rows(particles), bx, by, pr.z32[:, 0], nhiv, has_ref, rx, ry,
                tab, sc, ox, oy, hx, hy, st, gain, fl,
            )
            return w, 0.0, c
        w, scale = self._weights(particles, reading)
        return w, scale, w.cumsum(dtype=np.float64)

    def _kernel_args(self, g: Any) -> tuple:
        """The weight kernels' constants of a reading geometry (kept for the last one)."""
        if g is not self._kargs_for:
            ref = g.ref32
            rx, ry = (np.float32(0.0), np.float32(0.0)) if ref is None else ref[:, 0]
            self._kargs = (
                g.b32[0, :, 0], g.b32[1, :, 0], g.nhiv32[:, 0], ref is not None, rx, ry,
                *self._free_args, g.gain32[:, 0], g.floor32,
            )
            self._kargs_for = g
        return self._kargs

    def _add_noise(
        self, var_xy: float, var_yaw: float, extra: tuple[float, float, float] | None = None
    ) -> None:
        """Count the noise of one motion (and pending roughening) into the floor's Q."""
        ex = (0.0, 0.0, 0.0) if extra is None else extra
        q = self._q
        q[0] += var_xy + ex[0] ** 2
        q[1] += var_xy + ex[1] ** 2
        q[2] += var_yaw + ex[2] ** 2

    def _global_init(self, reading: BeaconReading) -> None:
        """Spread particles over the free area; keep the best batch (preprocessing)."""
        cfg = self.config
        m = cfg.running_particles
        b = cfg.batches
        cand = self.map.sample_free_poses(m * b, self.rng)
        if b > 1:
            best = best_batch(self.log_weights(cand, reading).reshape(b, m))
            cand = cand[best * m : (best + 1) * m]
        self.particles = cand
        self._start_global()

    def _start_global(self) -> None:
        self.w_slow = self.w_fast = 0.0
        self._rough_sigma = None
        self._global_pending = False
        self._yaw_unobserved = True
        self._uniform_prior = True
        # the uniform prior over the map's bounding box (its variance per axis)
        m = self.map
        self._q = [m.width**2 / 12.0, m.height**2 / 12.0, math.pi**2 / 3.0]

    def _correct(self, reading: BeaconReading) -> Estimate:
        cfg = self.config
        rng = self.rng
        if self._rough_sigma is not None:  # no motion since the last correction
            self._add_noise(0.0, 0.0, self._rough_sigma)
            self.particles = sample_motion(
                self.particles, (0.0, 0.0, 0.0), 0.0, cfg.motion, rng, self._rough_sigma
            )
            self._rough_sigma = None
        p = self.particles
        keys = None
        if self._keyed:  # the resampling's keys first, in every path
            keys = _streams.draw_keys(rng, 2 if self._two_keys else 1)
            if self._fused and not self._yaw_unobserved:
                est = self._correct_fused(p, reading, keys)
                if est is not None:
                    return est
        w, scale, c = self._weights_cumsum(p, reading)
        if not float(c[-1]) > 0.0:
            # Every particle in an obstacle or off the map: start over.
            self.n_reinit += 1
            p = self.map.sample_free_poses(cfg.running_particles, rng)
            self._uniform_prior = True
            m = self.map
            self._q = [m.width**2 / 12.0, m.height**2 / 12.0, max(self._q[2], math.pi**2 / 3.0)]
            w, scale, c = self._weights_cumsum(p, reading)
        n = p.shape[0]
        slow = self._alphas[0]
        if slow > 0:
            self._track_average(float(c[-1]) / n, scale, reading)
        self.last_stages = 1
        if self._tempered and ess_fraction(w, float(c[-1])) < cfg.ess_threshold:
            p = self._temper(p, w, scale, reading)
        else:
            passes = self._passes
            if self._is_kld:
                sel = self._kld_indices(p, c, keys)
            elif keys is not None:
                sel = multinomial_key(c, keys[0], n)
            else:
                sel = self._draw(c, rng, n)
            if passes > 1:
                sel = self._more_passes(w, sel, passes - 1, None if keys is None else keys[-1])
            p = take_rows(p, sel)
        self._uniform_prior = False
        if self._yaw_unobserved:
            p[:, 2] = rng.uniform(-np.pi, np.pi, p.shape[0])
        work = self._work_for(p.shape[0])
        est, spread, _ = _summary(p, None, work[3:5])
        return self._finish(p, est, spread, work)

    def _correct_fused(
        self, p: FloatArray, reading: BeaconReading, keys: NDArray[np.uint64]
    ) -> Estimate | None:
        """:meth:`_correct`'s common case in one kernel call (:func:`kernels.correct`).

        The same draws and results as the unfused path; ``None`` (nothing
        changed but the KLD table's first hits) when that path must run: a
        log-domain reading, every weight zero, the tempered variant's ESS
        below its threshold, or a map too large for KLD's table.
        """
        cfg = self.config
        g = self._prepared(reading).geometry
        if not g.linear:
            return None
        kld = self._is_kld
        if kld:
            if self._kld_need is None:
                self._kld_init()
            if self._kld_table is None:
                return None
            kf, kc, kt, kmax = self._kld_kargs
            kt0 = self._kld_offset_t - cfg.n_particles
        else:
            kf, kc, kt, kmax = _NO_KLD
            kt0 = 0
        ess_min = cfg.ess_threshold if self._tempered else 0.0
        if g is not self._packed_for:
            _, _, _, has_ref, rx, ry, tab, sc, ox, oy, hx, hy, st, _, fl = self._kernel_args(g)
            self._packed = (
                np.ascontiguousarray(np.vstack([g.b32[0, :, 0], g.b32[1, :, 0], g.nhiv32[:, 0],
                                                g.gain32[:, 0]]), dtype=np.float32),
                np.array([rx, ry, sc, ox, oy, hx, hy, fl], dtype=np.float32),
                has_ref, tab, st,
            )
            self._packed_for = g
        gk, gs, has_ref, tab, st = self._packed
        n = p.shape[0]
        nmax = cfg.n_particles if kld else n
        out = np.empty(3 * nmax)
        # the new set's cos/sin rows straight into its motion work array (same size)
        cs = self._kld_cs if kld else self._work_for(n)[3:5].reshape(2 * n)
        stats = np.empty((5, 3))
        total, ess, m = _kernels.correct(
            _kernels.rows(p), gk, gs, has_ref, tab, st, self._prep.z32[:, 0], keys,
            self._passes - 1, ess_min, kld, kf, kc, kt, kt0, kmax, out, cs, stats,
        )
        if m == 0:
            return None
        if kld:
            self._kld_offset_t = kt0
            work = self._work_for(m)
            work[3:5] = cs[: 2 * m].reshape(2, m)
            q = out[: 3 * m].reshape(3, m).T
        else:
            work = self._work_for(n)
            q = out.reshape(3, n).T
        if self._alphas[0] > 0:
            self._track_average(total / n, 0.0, reading)
        self.last_stages = 1
        self._uniform_prior = False
        return self._finish(q, Estimate(stats[0], stats[1:4]), stats[4], work)

    def _finish(
        self, p: FloatArray, est: Estimate, spread: FloatArray, work: NDArray[np.float32] | None
    ) -> Estimate:
        """The end of a correction: mode estimate, injection, roughening; keeps the set ``p``.

        ``work`` rows 3–4 hold the cos/sin of ``p``'s yaws.
        """
        cfg = self.config
        rng = self.rng
        slow = self._alphas[0]
        if self._tempered:
            est = self._mode_estimate(p, est, spread)
        if slow > 0 and self.w_slow > 0:
            prob = 1.0 - self.w_fast / self.w_slow
            if prob > 0:
                inj = self._uniforms(p.shape[0]) < prob
                k_inj = int(np.count_nonzero(inj))
                if k_inj:
                    p[inj] = self.map.sample_free_poses(k_inj, rng)
                    self.n_injected += k_inj
                    work = None
        n = p.shape[0]
        kk = cfg.roughening_k
        if kk > 0 and n > 1:
            f = kk * n ** (-1.0 / 3.0)
            sx, sy, st = spread.tolist()
            self._rough_sigma = (f * sx, f * sy, f * st)
        else:
            self._rough_sigma = None
        self.particles = p
        self._cs_for = p if work is not None else None
        return est

    def _uniforms(self, n: int) -> NDArray[np.float32]:
        """``n`` uniforms ``(n,)`` in ``(0, 1]``: the stream of one key from ``rng``."""
        keys = _streams.draw_keys(self.rng, 1)
        if _kernels.ENABLED:
            u = np.empty(n, dtype=np.float32)
            _kernels.uniforms_into(keys, u)
            return u
        return _streams.uniforms24(keys[0], n)

    def _work_for(self, n: int) -> NDArray[np.float32]:
        """The motion work array for a set of ``n`` particles (kept per size)."""
        w = self._work.get(n)
        if w is None:
            if len(self._work) > 8:
                self._work.clear()
            w = self._work[n] = motion_work(n)
        return w

    def _more_passes(
        self, w: NDArray, sel: NDArray[np.int64], k: int, key: np.uint64 | None = None
    ) -> NDArray[np.int64]:
        """``k`` further roulette passes: re-weigh the resampled set by the same reading.

        ``sel`` indexes the set that ``w`` weighs; returns the composed indices.
        For the roulette wheel the passes' exponential spacings are the
        stream of one key (:mod:`msl_localization.streams`), pass by pass.
        """
        rng = self.rng
        n = sel.size
        if self.config.resampler != "multinomial":
            for _ in range(k):
                sel = sel[self._draw(w[sel].cumsum(dtype=np.float64), rng, n)]
            return sel
        if key is None:  # all passes' exponentials: the stream of one key
            key = _streams.draw_key(rng)
        if _kernels.ENABLED:  # the same draws and indices, one fused call
            return _kernels.more_passes_rng(np.ascontiguousarray(w), sel, key, k)
        w64 = w.astype(np.float64)
        spacings = _streams.exponentials(key, k * (n + 1)).reshape(k, n + 1).cumsum(axis=1)
        for s in spacings:
            c = w64.take(sel).cumsum()
            pos = s[:-1] * (c[-1] / s[-1])  # sorted uniforms times the total
            sel = sel.take(c.searchsorted(pos, side="right"), mode="clip")
        return sel

    def _track_average(self, mean: float, scale: float, reading: BeaconReading) -> None:
        """Augmented MCL: short- and long-term averages of the measurement likelihood.

        ``mean``: the mean weight, the likelihood being ``weight·e^scale``.
        """
        slow, fast = self._alphas
        if self.config.tempered:
            # per used value: a missed ping must not look like a drop in fit
            k = len(self._prepared(reading).geometry.used)
            w_avg = math.exp((math.log(mean) + scale) / k)
        else:
            w_avg = math.exp(scale) * mean
        if self.w_slow == 0.0:
            self.w_slow = self.w_fast = w_avg
        else:
            self.w_slow += slow * (w_avg - self.w_slow)
            self.w_fast += fast * (w_avg - self.w_fast)

    def _temper(
        self, p: FloatArray, w: NDArray, scale: float, reading: BeaconReading
    ) -> FloatArray:
        """Adaptive tempering (progressive correction) of one reading; the resampled set.

        Stages ``L^Δ`` with ``ΣΔ = 1``, each ``Δ`` the largest keeping the
        stage's ESS ``≥ stage_ess·n`` (:func:`tempering_step`), at most
        ``max_stages``; after each stage but the last the set is resampled and
        moved: under the uniform map prior by ``mcmc_moves`` random-walk
        Metropolis–Hastings steps targeting ``1_free·L^β`` (β the exponent so
        far), with the step size of Roberts, Gelman & Gilks (1997),
        ``2.38/√2`` times the local posterior std ``sqrt(diag(J⁻¹)/β)``;
        otherwise by one roughening jitter (regularised progressive
        correction, Musso et al. 2001).
        """
        cfg = self.config
        rng = self.rng
        n = p.shape[0]
        with np.errstate(divide="ignore"):
            logl = np.log(w.astype(np.float64))
        beta = 0.0
        stages = 0
        while True:
            stages += 1
            remaining = 1.0 - beta
            last = stages >= cfg.max_stages
            delta = remaining if last else tempering_step(logl, remaining, cfg.stage_ess)
            if delta >= remaining * (1.0 - 1e-9):
                delta = remaining
            lw = delta * (logl - float(np.max(logl)))
            idx = self._draw(np.exp(lw).cumsum(), rng, n)
            p = take_rows(p, idx)
            logl = logl[idx]
            beta += delta
            if delta == remaining:
                break
            if self._uniform_prior:
                p, logl = self._mh_moves(p, logl, beta, scale, reading)
                continue
            spread = _summary(p)[1]
            sig = cfg.roughening_k * spread * n ** (-1.0 / 3.0)  # (3,)
            if self._yaw_unobserved:
                sig[2] = 0.0
            if not np.any(sig > 0):
                continue
            prop = self._jittered(p, sig)
            logl_p = self._log_lik(prop, reading, scale)
            if not np.any(np.isfinite(logl_p)):
                break  # every move left the free area: keep the last resampled set
            p, logl = prop, logl_p
        self.last_stages = stages
        if stages > 1:
            self.n_tempered += 1
        return p

    def _log_lik(self, p: FloatArray, reading: BeaconReading, scale: float) -> FloatArray:
        """Log-likelihood ``(N,)`` relative to ``e^scale`` (``-inf`` off the free area)."""
        wp, sp = self._weights(p, reading)
        with np.errstate(divide="ignore"):
            return np.log(wp.astype(np.float64)) + (sp - scale)

    def _jittered(self, p: FloatArray, sig: FloatArray) -> FloatArray:
        """``p`` plus independent Gaussian steps of std ``sig`` ``(3,)``, yaw wrapped."""
        prop = np.asfortranarray(p + self.rng.standard_normal(p.shape) * sig)
        prop[:, 2] -= TWO_PI * np.rint(prop[:, 2] * (1.0 / TWO_PI))
        return prop

    def _mh_moves(
        self, p: FloatArray, logl: FloatArray, beta: float, scale: float, reading: BeaconReading
    ) -> tuple[FloatArray, FloatArray]:
        """Random-walk Metropolis–Hastings moves for ``1_free·L^beta`` (see :meth:`_temper`)."""
        m = self.map
        x, y = (p.T[:2] @ _ones(p.shape[0], np.float64)).tolist()
        jxx, jxy, jyy = reading_information(x / p.shape[0], y / p.shape[0], self._prep)
        det = jxx * jyy - jxy * jxy
        if det > 0:
            vx, vy = jyy / det, jxx / det  # diag(J⁻¹), m²
        else:  # one value: no bound in some direction
            vx = vy = (m.width**2 + m.height**2) / 12.0
        k = 2.38 / math.sqrt(2.0) / math.sqrt(beta)
        sig = np.array([min(k * math.sqrt(vx), m.width), min(k * math.sqrt(vy), m.height), 0.0])
        if not self._yaw_unobserved:
            sig[2] = self.config.roughening_k * math.pi  # yaw is not in the target: any step
        for _ in range(self.config.mcmc_moves):
            prop = self._jittered(p, sig)
            logl_p = self._log_lik(prop, reading, scale)
            with np.errstate(invalid="ignore"):
                acc = np.log(self.rng.random(p.shape[0])) < beta * (logl_p - logl)
            p = np.asfortranarray(np.where(acc[:, None], prop, p))
            logl = np.where(acc, logl_p, logl)
        return p, logl

    def _mode_estimate(self, p: FloatArray, est: Estimate, spread: FloatArray) -> Estimate:
        """A multimodal set's estimate: its densest mode, with the covariance about it.

        Only when the set spreads over more than four KLD bins in x or y
        (a global or multimodal belief): the mean of such a set can lie
        between the modes, in no likely place (Thrun et al., *Probabilistic
        Robotics* §4.3.4; AMCL publishes its heaviest cluster). Start at the
        fullest ``kld_bin_xy`` histogram bin, then three flat-kernel
        mean-shift steps of radius two bins (Comaniciu & Meer 2002). The
        covariance is taken about this estimate over the whole set,
        ``Σ (x_i - x̂)(x_i - x̂)ᵀ / n``: the belief's mean squared error of
        the published pose, so the other modes stay in the covariance.
        """
        b = self.config.kld_bin_xy
        if max(float(spread[0]), float(spread[1])) <= 4.0 * b:
            return est
        q = p.T
        n = q.shape[1]
        lo = q[:2].min(axis=1)
        ij = ((q[:2] - lo[:, None]) * (1.0 / b)).astype(np.intp)
        ny = int(ij[1].max()) + 1
        k = int(np.argmax(np.bincount(ij[0] * ny + ij[1])))
        cx = float(lo[0]) + (k // ny + 0.5) * b
        cy = float(lo[1]) + (k % ny + 0.5) * b
        r2 = (2.0 * b) ** 2
        sel = None
        for _ in range(3):
            near = (q[0] - cx) ** 2 + (q[1] - cy) ** 2 <= r2
            if not near.any():
                break
            sel = near
            cx, cy = float(q[0][sel].mean()), float(q[1][sel].mean())
        if sel is None:
            return est
        th = q[2][sel]
        yaw = math.atan2(float(np.sin(th).sum()), float(np.cos(th).sum()))
        r = q - np.array([[cx], [cy], [yaw]])
        r[2] -= TWO_PI * np.rint(r[2] * (1.0 / TWO_PI))
        cov = np.einsum("ij,kj->ik", r, r)
        cov *= 1.0 / n
        return Estimate(np.array([cx, cy, yaw]), cov)

    def _floored(self, est: Estimate) -> Estimate:
        """The estimate with its covariance floored (module docstring, :func:`floor_covariance`)."""
        q = self._q
        if not (q[0] > 0.0 and q[1] > 0.0):
            return est
        x, y, _ = est.pose.tolist()
        j = reading_information(x, y, self._prep)
        f_xy = information_floor((q[0], q[1]), j)
        cov = floor_covariance(est.cov, f_xy, q[2])
        if cov is est.cov:
            return est
        return Estimate(est.pose, cov, est.cov)

    def _kld_indices(
        self, p: FloatArray, c: FloatArray, keys: NDArray[np.uint64] | None = None
    ) -> NDArray[np.int64]:
        """KLD-sampling: iid draws until the Fox bound for the occupied bins is met.

        The ``n_particles`` iid draws are made as sorted draws (fast search)
        in a uniformly random order (a random permutation gives each draw its
        time), which is an iid sequence; the exponentials and the permutation
        are the streams of ``keys`` (drawn here if not given;
        :mod:`msl_localization.streams`). The number of occupied bins after
        each prefix comes from the first time each bin is hit.
        """
        nmax = self.config.n_particles
        rng = self.rng
        if keys is None:
            keys = _streams.draw_keys(rng, 2)
        if _kernels.ENABLED:
            if self._kld_need is None:
                self._kld_init()
            idx = _kernels.sorted_search_rng(c, keys[0], nmax)
            order = _kernels.permutation(keys[1], nmax)  # draw order[i] is made at time i
            if self._kld_table is not None:
                self._kld_offset_t -= nmax  # as below: below every older table entry
                stop = _kernels.kld_stop(
                    _kernels.rows(p), idx, order, self._kld_scale[:, 0], self._kld_offset[:, 0],
                    self._kld_coef, self._kld_table, self._kld_offset_t, self._kld_kmax,
                )
                return idx.take(order[:stop])
            return self._kld_sorted(self._kld_keys(take_rows(p, idx))[order], idx, order)
        s = np.cumsum(_streams.exponentials(keys[0], nmax + 1))
        pos = s[:-1]
        pos *= c[-1] / s[-1]
        idx = np.searchsorted(c, pos, side="right")
        np.minimum(idx, c.size - 1, out=idx)
        order = _streams.permutation(keys[1], nmax)  # draw order[i] is made at time i
        keys = self._kld_keys(take_rows(p, idx))[order]  # bins in time order
        table = self._kld_table
        if table is not None:
            # First hit per bin: this call's times are offset below every older
            # entry of the table, so no reset is needed between calls.
            self._kld_offset_t -= nmax
            tt = self._kld_time + self._kld_offset_t
            np.minimum.at(table, keys, tt)
            k = (table[keys] == tt).cumsum()  # occupied bins after 1..nmax draws
        else:  # huge map: sort-based
            return self._kld_sorted(keys, idx, order)
        return self._kld_stop(idx, order, k)

    def _kld_sorted(
        self, keys: NDArray[np.int64], idx: NDArray[np.int64], order: NDArray[np.int64]
    ) -> NDArray[np.int64]:
        """KLD stop from the bin keys ``(nmax,)`` in time order, by sorting (huge maps)."""
        new = np.zeros(order.size, dtype=np.int64)
        new[np.unique(keys, return_index=True)[1]] = 1
        return self._kld_stop(idx, order, new.cumsum())

    def _kld_stop(
        self, idx: NDArray[np.int64], order: NDArray[np.int64], k: NDArray[np.int64]
    ) -> NDArray[np.int64]:
        """The kept draws: ``k`` ``(nmax,)`` occupied bins after 1..nmax draws."""
        nmax = order.size
        ok = k <= self._kld_kmax  # n = 1..nmax draws suffice for k bins
        j = int(ok.argmax())
        stop = j + 1 if ok[j] else nmax
        return idx.take(order[:stop])

    def _kld_keys(self, p: FloatArray) -> NDArray[np.int64]:
        """Dense bin index per particle ``(n, 3)`` (x, y, yaw bins over the map).

        Only for particles on the map (the drawn ones: positive weight means a
        free cell); builds the tables on first use.
        """
        if self._kld_need is None:
            self._kld_init()
        f = p.T * self._kld_scale
        f += self._kld_offset  # >= 0 on the map; yaw in [-π, π] -> [0, nt - 1]
        return self._kld_coef @ f.astype(np.int64)

    def _kld_init(self) -> None:
        """Build the KLD tables (bound per bin count, first-hit table, key scales)."""
        cfg = self.config
        m = self.map
        b = cfg.kld_bin_xy
        nx = math.ceil(m.width / b) + 1
        self._kld_ny = ny = math.ceil(m.height / b) + 1
        self._kld_nt = nt = math.ceil(TWO_PI / self._bin_yaw) + 1
        nmax = cfg.n_particles
        bounds = kld_bound(np.arange(nmax + 1), cfg.kld_epsilon, cfg.kld_z)
        # draw count needed with k occupied bins: the Fox bound and the minimum
        need = np.maximum(bounds, cfg.kld_min)  # nondecreasing in k
        # the largest k for which n = 1..nmax draws suffice (-1: none)
        self._kld_kmax = np.searchsorted(need, np.arange(1, nmax + 1), side="right") - 1
        self._kld_need = need
        self._kld_time = np.arange(nmax, dtype=np.int64)
        if nx * ny * nt <= _KLD_TABLE_MAX:
            self._kld_table = np.full(nx * ny * nt, 1 << 62, dtype=np.int64)
            self._kld_offset_t = 1 << 62
        self._kld_scale = np.array([[1.0 / b], [1.0 / b], [1.0 / self._bin_yaw]])
        self._kld_offset = np.array(
            [[-m.origin[0] / b], [-m.origin[1] / b], [math.pi / self._bin_yaw]]
        )
        self._kld_coef = np.array([ny * nt, nt, 1], dtype=np.int64)
        if self._kld_table is not None:
            self._kld_kargs = (
                np.ascontiguousarray(np.vstack([self._kld_scale[:, 0], self._kld_offset[:, 0]])),
                self._kld_coef, self._kld_table, self._kld_kmax,
            )
            self._kld_cs = np.empty(2 * nmax, dtype=np.float32)  # kernels.correct's scratch
