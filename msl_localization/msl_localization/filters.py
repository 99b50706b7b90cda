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

Weights. All weights are handled as log-weights; a particle inside an obstacle
or off the map gets ``-inf`` (weight zero). If every particle is invalid the
filter re-initialises uniformly (counted in ``n_reinit``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msl_localization.errors import FilterConfigError
from msl_localization.models import (
    TWO_PI,
    BeaconReading,
    GridMap,
    MeasurementModel,
    MotionNoise,
    PreparedReading,
    log_likelihood,
    prepare_reading,
    sample_motion,
    wrap_angle,
)
from msl_localization.resampling import RESAMPLERS, get_resampler, indices_from_positions

FloatArray = NDArray[np.float64]

VARIANTS = ("standard", "double", "triple", "preprocessed_triple", "kld")
_PASSES = {"standard": 1, "double": 2, "triple": 3, "preprocessed_triple": 3, "kld": 1}


@dataclass(frozen=True)
class FilterConfig:
    """Settings of one particle filter (validated by :meth:`validate`).

    ``n_particles``: the particle budget (max for ``kld``; shared by the start
    batches of ``preprocessed_triple``). ``resampler``: one of
    :data:`msl_localization.resampling.RESAMPLERS` (the thesis uses the
    roulette wheel, ``multinomial``). ``zero_motion_updates``,
    ``alpha_slow``, ``alpha_fast``: ``None`` picks the variant's default
    (5 / 0.001 / 0.1 for the variants that use them, else 0).
    """

    variant: str = "preprocessed_triple"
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
        """Roulette-wheel passes per reading (1, 2 or 3)."""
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
        dslow, dfast = (0.001, 0.1) if self.variant == "kld" else (0.0, 0.0)
        return (
            dslow if self.alpha_slow is None else self.alpha_slow,
            dfast if self.alpha_fast is None else self.alpha_fast,
        )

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
    circle about the circular mean.
    """

    pose: FloatArray
    cov: FloatArray


def _summary(
    particles: FloatArray, weights: ArrayLike | None = None
) -> tuple[Estimate, FloatArray]:
    """Estimate and the spread ``(3,)`` (max − min of x, y and the yaw residuals)."""
    q = particles.T  # (3, N) view: contiguous rows in the filter's layout
    n = q.shape[1]
    th32 = q[2].astype(np.float32)  # float32 trig (SIMD); sums accumulate in float64
    sn = np.sin(th32)
    cs = np.cos(th32)
    r = np.empty((3, n))
    if weights is None:
        mean = q[:2].sum(axis=1) / n
        yaw = math.atan2(sn.sum(dtype=np.float64), cs.sum(dtype=np.float64))
    else:
        w = np.asarray(weights, dtype=float)
        w = w / w.sum()
        mean = q[:2] @ w
        yaw = math.atan2(float(sn @ w), float(cs @ w))
    np.subtract(q[:2], mean[:, None], out=r[:2])
    r2 = np.subtract(q[2], yaw, out=r[2])
    r2 -= TWO_PI * np.rint(r2 * (1.0 / TWO_PI))
    cov = (r @ r.T) / n if weights is None else (r * w) @ r.T
    spread = r.max(axis=1) - r.min(axis=1)
    return Estimate(np.array([mean[0], mean[1], yaw]), cov), spread


def estimate(particles: FloatArray, weights: ArrayLike | None = None) -> Estimate:
    """Weighted mean and covariance of particles ``(N, 3)``; yaw averaged on the circle.

    ``weights`` ``(N,)`` non-negative (uniform if ``None``). The yaw mean is
    ``atan2(Σ w sin θ, Σ w cos θ)``; the covariance is ``Σ w r rᵀ`` with the
    residuals ``r = (x - x̄, y - ȳ, wrap(θ - θ̄))`` (the maximum-likelihood
    form, normalised by the total weight).
    """
    return _summary(particles, weights)[0]


def take_rows(p: FloatArray, idx: NDArray[np.int64]) -> FloatArray:
    """``p[idx]`` for particles ``(N, 3)``, returned with contiguous columns."""
    return np.take(p.T, idx, axis=1).T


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


class ParticleFilter:
    """One robot's particle filter (pure numpy; the node holds one per robot).

    Use: ``pf.predict(odom_delta, dt)`` with each odometry increment, then
    ``pf.update(reading)`` with each beacon reading, which returns the
    :class:`Estimate`. Until the first reading the filter has no particles
    (global localization starts at the first reading); :meth:`reset_gaussian`
    sets a known pose (``initialpose``) instead.

    ``particles`` ``(n, 3)`` and ``weights`` ``(n,)`` are the current set
    (after resampling the weights are uniform).
    """

    def __init__(self, grid_map: GridMap, config: FilterConfig, rng: np.random.Generator) -> None:
        config.validate()
        self.map = grid_map
        self.config = config
        self.rng = rng
        self._resample = get_resampler(config.resampler)
        self._bin_yaw = math.radians(config.kld_bin_yaw_deg)
        self._alphas = config.alphas
        self._is_kld = config.variant == "kld"
        self.particles: FloatArray = np.empty((0, 3))
        self.last_estimate: Estimate | None = None
        self.n_updates = 0
        self.n_reinit = 0
        self.n_injected = 0
        self.w_slow = 0.0
        self.w_fast = 0.0
        self._global_pending = True
        # Yaw is not observable from beacon readings, only through motion: from
        # a global initialisation until the first odometry translation the yaw
        # keeps its prior (uniform) — redrawn after each resampling, so that
        # resampling cannot pick a heading the data never supported.
        self._yaw_unobserved = False
        # Roughening std (3,) decided at the last correction, applied with the
        # next motion (same distribution, no extra random draws).
        self._rough_sigma: FloatArray | None = None
        self._prep_for: BeaconReading | None = None
        self._prep: PreparedReading | None = None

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
        self.last_estimate = estimate(self.particles)

    # ------------------------------------------------------------- the loop

    def predict(self, delta: ArrayLike, dt: float) -> None:
        """Move the particles by a body-frame odometry increment ``(3,)`` over ``dt`` s.

        Ignored before the first reading (the start pose is unknown anyway).
        """
        if self._global_pending:
            return
        d = np.asarray(delta, dtype=float)
        if self._yaw_unobserved and math.hypot(d[0], d[1]) > 0.0:
            self._yaw_unobserved = False  # from now on motion informs the heading
        self.particles = sample_motion(
            self.particles, delta, dt, self.config.motion, self.rng, self._rough_sigma
        )
        self._rough_sigma = None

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
        self.n_updates += 1
        self.last_estimate = est
        return est

    # ------------------------------------------------------------ internals

    def log_weights(self, particles: FloatArray, reading: BeaconReading) -> FloatArray:
        """Log-weights ``(N,)`` of particles ``(N, 3)`` for ``reading``.

        The measurement log-likelihood, and ``-inf`` (weight zero) for a
        particle inside an obstacle or off the map.
        """
        if reading is not self._prep_for:  # constants once per reading
            self._prep = prepare_reading(reading, self.config.measurement, self.map.diagonal)
            self._prep_for = reading
        ll = log_likelihood(
            particles, reading, self.config.measurement, self.map.diagonal, self._prep
        )
        ll[~self.map.is_free(particles)] = -np.inf
        return ll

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
        self.w_slow = self.w_fast = 0.0
        self._rough_sigma = None
        self._global_pending = False
        self._yaw_unobserved = True

    def _correct(self, reading: BeaconReading) -> Estimate:
        cfg = self.config
        if self._rough_sigma is not None:  # no motion since the last correction
            self.particles = sample_motion(
                self.particles, (0.0, 0.0, 0.0), 0.0, cfg.motion, self.rng, self._rough_sigma
            )
            self._rough_sigma = None
        p = self.particles
        ll = self.log_weights(p, reading)
        top = float(np.max(ll))
        if top == -np.inf:
            # Every particle in an obstacle or off the map: start over.
            self.n_reinit += 1
            p = self.map.sample_free_poses(cfg.running_particles, self.rng)
            ll = self.log_weights(p, reading)
            top = float(np.max(ll))
        slow, fast = self._alphas
        if slow > 0:
            w_avg = math.exp(top) * float(np.mean(np.exp(ll - top)))
            if self.w_slow == 0.0:
                self.w_slow = self.w_fast = w_avg
            else:
                self.w_slow += slow * (w_avg - self.w_slow)
                self.w_fast += fast * (w_avg - self.w_fast)
        sel: NDArray[np.int64] | None = None  # composed indices of all passes
        passes = cfg.passes
        for k in range(passes):
            ll -= top
            w = np.exp(ll, out=ll)  # unnormalised weights; fine for the resamplers
            if self._is_kld and k == 0:
                idx = self._kld_indices(p, w)
            else:
                idx = self._resample(w, self.rng, None)
            sel = idx if sel is None else sel[idx]
            if k + 1 < passes:  # re-weigh the resampled set by the same reading
                ll = np.log(w[idx])
                top = float(np.max(ll))
        p = take_rows(p, sel)
        if self._yaw_unobserved:
            p[:, 2] = self.rng.uniform(-np.pi, np.pi, p.shape[0])
        est, spread = _summary(p)
        if slow > 0 and self.w_slow > 0:
            prob = max(0.0, 1.0 - self.w_fast / self.w_slow)
            if prob > 0:
                inj = self.rng.random(p.shape[0]) < prob
                k_inj = int(inj.sum())
                if k_inj:
                    p[inj] = self.map.sample_free_poses(k_inj, self.rng)
                    self.n_injected += k_inj
        n = p.shape[0]
        kk = cfg.roughening_k
        self._rough_sigma = kk * spread * n ** (-1.0 / 3.0) if kk > 0 and n > 1 else None
        self.particles = p
        return est

    def _kld_indices(self, p: FloatArray, w: FloatArray) -> NDArray[np.int64]:
        """KLD-sampling: iid draws until the Fox bound for the occupied bins is met."""
        cfg = self.config
        nmax = cfg.n_particles
        # iid draws in random order (a prefix must be an iid sample)
        idx = indices_from_positions(np.cumsum(w), self.rng.random(nmax))
        keys = kld_bin_keys(take_rows(p, idx), cfg.kld_bin_xy, self._bin_yaw)
        _, first = np.unique(keys, return_index=True)
        new = np.zeros(nmax, dtype=np.int64)
        new[first] = 1
        k = np.cumsum(new)  # occupied bins after n = 1..nmax draws
        n = np.arange(1, nmax + 1)
        ok = (n >= kld_bound(k, cfg.kld_epsilon, cfg.kld_z)) & (n >= cfg.kld_min)
        stop = int(np.argmax(ok)) + 1 if ok.any() else nmax
        return idx[:stop]
