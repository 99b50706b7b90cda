"""Map, motion and measurement models of the particle filter (pure numpy, no rclpy).

State of a particle: ``(x, y, yaw)`` in the map frame (metres, radians, REP 103:
x east, y north, yaw counter-clockwise from east). Every function is vectorised
over particles: arrays of particles have shape ``(N, 3)``.

* the map is :class:`msl_runtime.grid.GridMap` (re-exported here), the stack's
  one occupancy-grid type: a particle inside an obstacle or off the map gets
  weight zero (log-weight ``-inf``).
* :func:`sample_motion` — odometry motion model: the body-frame odometry
  increment ``(dx, dy, dyaw)`` is perturbed with noise proportional to the
  motion (Thrun et al., *Probabilistic Robotics*, §5.4) plus a world-frame
  diffusion ``speed_std·dt`` that absorbs what the odometry cannot see (the
  tide current of §5.3.3–5.3.4, wheel slip).
* :func:`log_likelihood` — beacon measurement models (§5.3.5, §6.4): ranges
  or TDoA range differences, each a mixture of a Gaussian around the predicted
  value and a uniform "reverberation" outlier density (the beam-model mixture
  of *Probabilistic Robotics* §6.3, restricted to the hit and random parts).
* :func:`position_crb` — Cramér–Rao bound of the beacon geometry for one
  reading (Fisher information of the same mixture model).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msl_localization import kernels as _kernels
from msl_localization import streams as _streams
from msl_localization.errors import FilterConfigError, MeasurementError
from msl_runtime.geometry import wrap_angle as wrap_angle  # re-exported
from msl_runtime.grid import GridMap as GridMap  # re-exported: the filters' map type

FloatArray = NDArray[np.float64]

LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)
TWO_PI = 2.0 * math.pi


# ------------------------------------------------------------------------ motion


@dataclass(frozen=True)
class MotionNoise:
    """Noise of the odometry motion model.

    ``trans_frac``: std (m) of the translation noise per metre moved, applied
    to each body-frame axis. ``rot_frac``: std (rad) of the rotation noise per
    radian turned. ``rot_per_m``: std (rad) of the rotation noise per metre
    moved. ``speed_std``: std (m/s) of an unmodelled world-frame velocity (the
    current the odometry does not see); adds ``speed_std·dt`` m of isotropic
    position noise per update. ``yaw_rate_std``: std (rad/s) of an unmodelled
    yaw rate; adds ``yaw_rate_std·dt`` rad per update.
    """

    trans_frac: float = 0.1
    rot_frac: float = 0.05
    rot_per_m: float = 0.05
    # Large on purpose: the tide current (up to 1.5·thrust1 = 0.75 m/s in the
    # shipped scenarios) is invisible to the odometry, and yaw is observable
    # only through motion. Chosen with msl-locbench (docs/localization.md):
    # 0.3 m/s lost track in the tide world, 1.0 m/s costs ~0.01 m of tracking
    # RMSE in the walls world.
    speed_std: float = 1.0
    yaw_rate_std: float = 0.3

    def validate(self, prefix: str = "motion") -> None:
        """Raise :class:`FilterConfigError` for a negative or non-finite std."""
        for name in ("trans_frac", "rot_frac", "rot_per_m", "speed_std", "yaw_rate_std"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise FilterConfigError(f"{prefix}.{name}", f"must be finite and >= 0, got {v}")


def compose(pose: ArrayLike, delta: ArrayLike) -> FloatArray:
    """SE(2) composition ``pose ⊕ delta``: apply body-frame increments.

    ``pose`` ``(..., 3)`` and ``delta`` ``(..., 3)`` (broadcast); returns ``(..., 3)``.
    """
    pose = np.asarray(pose, dtype=float)
    delta = np.asarray(delta, dtype=float)
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    x = pose[..., 0] + c * delta[..., 0] - s * delta[..., 1]
    y = pose[..., 1] + s * delta[..., 0] + c * delta[..., 1]
    yaw = wrap_angle(pose[..., 2] + delta[..., 2])
    return np.stack([x, y, yaw], axis=-1)


def odom_increment(prev: ArrayLike, curr: ArrayLike) -> FloatArray:
    """Body-frame increment ``prev⁻¹ ⊕ curr`` between two odometry poses ``(..., 3)``.

    This is what ``msl_sim.batch.StepResult.odom_delta`` reports per tick;
    ``compose(prev, odom_increment(prev, curr)) == curr``.
    """
    prev = np.asarray(prev, dtype=float)
    curr = np.asarray(curr, dtype=float)
    dx = curr[..., 0] - prev[..., 0]
    dy = curr[..., 1] - prev[..., 1]
    c, s = np.cos(prev[..., 2]), np.sin(prev[..., 2])
    return np.stack(
        [c * dx + s * dy, -s * dx + c * dy, wrap_angle(curr[..., 2] - prev[..., 2])], axis=-1
    )


def cos_sin_rows(yaw: ArrayLike, out: NDArray[np.float32] | None = None) -> NDArray[np.float32]:
    """``(2, N)`` float32: ``cos θ`` and ``sin θ = cos(θ - π/2)`` of yaws ``(N,)``, one cos call.

    ``out``: a ``(2, N)`` float32 array to fill (returned).
    """
    th = np.asarray(yaw)
    cs = np.empty((2, th.shape[0]), dtype=np.float32) if out is None else out
    if _kernels.ENABLED and cs.dtype == np.float32 and cs.flags.c_contiguous:  # one pass
        _kernels.cos_sin(np.ascontiguousarray(th, dtype=np.float64), cs)
        return cs
    cs[0] = th
    np.subtract(cs[0], np.float32(math.pi / 2), out=cs[1])
    return np.cos(cs, out=cs)


def motion_work(n: int) -> NDArray[np.float32]:
    """A ``(6, n)`` float32 work array for :func:`sample_motion` (row 5 = 1)."""
    w = np.empty((6, n), dtype=np.float32)
    w[5] = 1.0
    return w


def motion_variance(delta: ArrayLike, dt: float, noise: MotionNoise) -> tuple[float, float]:
    """Variances ``(var_xy m², var_yaw rad²)`` of the motion noise of one increment.

    ``var_xy`` per world axis: ``(trans_frac·|d|)² + (speed_std·dt)²``;
    ``var_yaw``: ``(rot_frac·|dyaw| + rot_per_m·|d| + yaw_rate_std·dt)²``
    (see :func:`sample_motion`).
    """
    d0, d1, d2 = delta if isinstance(delta, tuple) else np.asarray(delta, dtype=float).tolist()
    trans = math.hypot(d0, d1)
    var_xy = (noise.trans_frac * trans) ** 2 + (noise.speed_std * dt) ** 2
    s_yaw = noise.rot_frac * abs(d2) + noise.rot_per_m * trans + noise.yaw_rate_std * dt
    return var_xy, s_yaw * s_yaw


def sample_motion(
    particles: FloatArray,
    delta: ArrayLike,
    dt: float,
    noise: MotionNoise,
    rng: np.random.Generator,
    extra_std: ArrayLike | None = None,
    cos_sin: NDArray[np.float32] | None = None,
    work: NDArray[np.float32] | None = None,
) -> FloatArray:
    """Move particles ``(N, 3)`` by a noisy body-frame odometry increment.

    ``delta`` = ``(dx, dy, dyaw)`` (m, m, rad) in the frame of the previous
    pose, ``dt`` the time it covers (s). Per particle the pose is composed
    with the increment and perturbed by independent Gaussians:

    * translation: std ``trans_frac·|d|`` on each body axis — isotropic, so it
      is the same std on the world axes — plus the world-frame diffusion
      ``speed_std·dt``;
    * rotation: std ``rot_frac·|dyaw| + rot_per_m·|d| + yaw_rate_std·dt``;
    * ``extra_std`` ``(3,)`` (x m, y m, yaw rad): further independent noise
      (the filter passes its pending roughening here, so roughening costs no
      extra random draws).

    Independent Gaussians on one axis add in variance, so one draw per axis
    and particle suffices (:func:`motion_variance`). The ``3N`` standard
    normals (rows x, y, yaw) are the stream of one key drawn from ``rng``
    (:mod:`msl_localization.streams`). The noise and the
    rotated increment come from one float32 matrix product,
    ``[σ_x z_x, σ_y z_y, σ_θ z_θ] + R(θ)·(dx, dy) + (0, 0, dyaw) =
    A @ [z_x; z_y; z_θ; cos θ; sin θ; 1]`` (~1e-7 relative, far below the
    noise itself), added to the float64 poses. ``cos_sin`` ``(2, N)``
    float32: ``cos θ``, ``sin θ`` of the particles' yaws if the caller has
    them. ``work``: a :func:`motion_work` array ``(6, N)`` to reuse; when
    given with ``cos_sin=None`` its rows 3–4 must already hold them.
    Returns a new ``(N, 3)`` array with contiguous columns (Fortran order),
    the layout the filter keeps; yaw in ``[-pi, pi]``.
    """
    d0, d1, d2 = delta if isinstance(delta, tuple) else np.asarray(delta, dtype=float).tolist()
    n = particles.shape[0]
    var_xy, var_yaw = motion_variance((d0, d1, d2), dt, noise)
    ex = (0.0, 0.0, 0.0) if extra_std is None else extra_std
    q = particles.T  # (3, N) view
    if work is None:
        work = motion_work(n)
        if cos_sin is None:
            cos_sin = cos_sin_rows(q[2])
    if cos_sin is not None:
        work[3:5] = cos_sin
    if _kernels.ENABLED:  # the same normals and sum in one call (float64 sum, not float32)
        out = np.empty((3, n))
        _kernels.motion_into(  # the 3N normals: the stream of one key
            _kernels.rows(particles), work[3:5], _streams.draw_keys(rng, 1),
            math.sqrt(var_xy + ex[0] ** 2),
            math.sqrt(var_xy + ex[1] ** 2), math.sqrt(var_yaw + ex[2] ** 2), d0, d1, d2,
            work[:3], out,
        )
        return out.T
    work[:3] = _streams.normals32(_streams.draw_key(rng), 3 * n).reshape(3, n)
    a = np.array(
        [
            [math.sqrt(var_xy + ex[0] ** 2), 0.0, 0.0, d0, -d1, 0.0],
            [0.0, math.sqrt(var_xy + ex[1] ** 2), 0.0, d1, d0, 0.0],
            [0.0, 0.0, math.sqrt(var_yaw + ex[2] ** 2), 0.0, 0.0, d2],
        ],
        dtype=np.float32,
    )
    out = np.add(q, a @ work)  # float64 (3, N)
    yaw = out[2]
    yaw -= TWO_PI * np.rint(yaw * (1.0 / TWO_PI))
    return out.T


# ------------------------------------------------------------------- measurement

RANGE = "range"
TDOA = "tdoa"
MODELS = (RANGE, TDOA)


@dataclass(frozen=True)
class BeaconReading:
    """One round of beacon pings (mirrors ``msl_interfaces/BeaconRanges``).

    ``model``: ``"range"`` (``values[i]`` = distance to beacon i, m) or
    ``"tdoa"`` (``values[i]`` = distance to beacon i minus distance to the
    reference beacon, m; the reference's own value is 0). ``beacon_xy``
    ``(B, 2)`` m; ``values`` ``(B,)`` with NaN for a missed ping; ``std``
    ``(B,)`` m, standard deviation of each value's Gaussian noise;
    ``reference`` index of the TDoA reference beacon; ``outlier_prob`` the
    driver's estimate of the reverberation-outlier probability (0 if unknown);
    ``max_range`` largest reportable value, m (0 if unknown).
    """

    model: str
    beacon_xy: FloatArray
    values: FloatArray
    std: FloatArray
    reference: int = 0
    outlier_prob: float = 0.0
    max_range: float = 0.0

    @classmethod
    def make(
        cls,
        model: str,
        beacon_xy: ArrayLike,
        values: ArrayLike,
        std: ArrayLike | float,
        reference: int = 0,
        outlier_prob: float = 0.0,
        max_range: float = 0.0,
    ) -> BeaconReading:
        """Build and validate a reading (``std`` may be a scalar)."""
        b = np.asarray(beacon_xy, dtype=float)
        v = np.asarray(values, dtype=float)
        s = np.broadcast_to(np.asarray(std, dtype=float), v.shape).copy()
        r = cls(model, b, v, s, int(reference), float(outlier_prob), float(max_range))
        r.validate()
        return r

    def validate(self) -> None:
        """Raise :class:`MeasurementError` unless the reading is usable.

        Checks: known model, matching sizes, finite beacon positions, positive
        finite std for every present value, at least one present value
        (ranges) or one present difference plus the reference (TDoA).
        """
        if self.model not in MODELS:
            raise MeasurementError(f"unknown beacon model {self.model!r}")
        b, v, s = self.beacon_xy, self.values, self.std
        if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] < 1:
            raise MeasurementError(f"beacon_xy must be (B, 2), got {b.shape}")
        if v.shape != (b.shape[0],) or s.shape != (b.shape[0],):
            raise MeasurementError(
                f"sizes differ: {b.shape[0]} beacons, {v.shape} values, {s.shape} std"
            )
        if not np.all(np.isfinite(b)):
            raise MeasurementError("non-finite beacon position")
        present = ~np.isnan(v)
        if np.any(np.isinf(v)):
            raise MeasurementError("infinite value")
        if not np.all(np.isfinite(s[present]) & (s[present] > 0)):
            raise MeasurementError("std must be finite and > 0 for every present value")
        if not (0.0 <= self.outlier_prob < 1.0) or not math.isfinite(self.max_range):
            raise MeasurementError("outlier_prob must be in [0, 1), max_range finite")
        if self.model == RANGE:
            if not present.any():
                raise MeasurementError("every range is missing (NaN)")
            if np.any(v[present] < 0):
                raise MeasurementError("negative range")
        else:
            if not 0 <= self.reference < b.shape[0]:
                raise MeasurementError(f"reference index {self.reference} out of range")
            others = present.copy()
            others[self.reference] = False
            if not present[self.reference] or not others.any():
                raise MeasurementError("TDoA needs the reference and at least one difference")


@dataclass(frozen=True)
class MeasurementModel:
    """How the filter weighs a beacon reading.

    ``min_outlier_prob``: the outlier weight is ``max(reading.outlier_prob,
    min_outlier_prob)`` — a small floor keeps one bad ping from wiping out
    every particle near the truth. ``std_scale``: multiplies the reading's
    std (> 1 flattens the likelihood, useful with few particles). ``min_std``
    (m): floor on the std. ``outlier_range`` (m): width of the uniform outlier
    density; 0 = the reading's ``max_range``, else the map's diagonal.
    """

    min_outlier_prob: float = 0.02
    std_scale: float = 1.0
    min_std: float = 0.05
    outlier_range: float = 0.0

    def validate(self, prefix: str = "measurement") -> None:
        """Raise :class:`FilterConfigError` for an invalid setting."""
        if not 0.0 <= self.min_outlier_prob < 1.0:
            raise FilterConfigError(f"{prefix}.min_outlier_prob", "must be in [0, 1)")
        if not (math.isfinite(self.std_scale) and self.std_scale > 0):
            raise FilterConfigError(f"{prefix}.std_scale", "must be > 0")
        if not (math.isfinite(self.min_std) and self.min_std >= 0):
            raise FilterConfigError(f"{prefix}.min_std", "must be >= 0")
        if not (math.isfinite(self.outlier_range) and self.outlier_range >= 0):
            raise FilterConfigError(f"{prefix}.outlier_range", "must be >= 0")

    def effective(
        self, reading: BeaconReading, default_range: float
    ) -> tuple[FloatArray, float, float]:
        """``(std (B,), outlier_prob, outlier_width)`` used for ``reading``.

        ``outlier_width`` is the width (m) of the uniform outlier density:
        ``[0, R]`` for ranges, ``[-R, R]`` (width 2R) for TDoA differences.
        """
        std = np.maximum(reading.std * self.std_scale, self.min_std)
        eps = max(reading.outlier_prob, self.min_outlier_prob)
        r = self.outlier_range or reading.max_range or default_range
        width = r if reading.model == RANGE else 2.0 * r
        return std, eps, width


def mixture_logpdf(residual: FloatArray, std: FloatArray, eps: float, width: float) -> FloatArray:
    """Log of ``(1-eps)·N(residual; 0, std²) + eps/width`` (elementwise, broadcast)."""
    g = -0.5 * (residual / std) ** 2 - np.log(std) - LOG_SQRT_2PI
    if eps <= 0.0:
        return g
    return np.logaddexp(math.log1p(-eps) + g, math.log(eps / width))


def predict_measurement(xy: FloatArray, reading: BeaconReading) -> FloatArray:
    """Predicted values ``(N, B)`` for positions ``(N, 2)`` (reference column 0 in TDoA)."""
    b = reading.beacon_xy
    d = np.hypot(xy[:, 0:1] - b[None, :, 0], xy[:, 1:2] - b[None, :, 1])
    if reading.model == TDOA:
        d = d - d[:, reading.reference : reading.reference + 1]
    return d


class ReadingGeometry(NamedTuple):
    """What :func:`likelihood` needs of a reading besides its values.

    Beacons, noise and the pattern of missed pings rarely change from one
    reading to the next, so :func:`prepare_reading` can reuse this.
    ``K`` = number of values used (present, and not the TDoA reference).
    """

    used: tuple[int, ...]  # indices of the beacons whose value is used
    bxy: FloatArray  # (2, K, 1) x and y of those beacons, m
    std: FloatArray  # (K, 1) effective std, m
    ref: tuple[float, float] | None  # TDoA reference beacon position, m
    eps: float  # outlier probability
    width: float  # width of the uniform outlier density, m
    linear: bool  # the float32 linear-domain path cannot under- or overflow
    b32: NDArray[np.float32]  # (2, K, 1) bxy as float32
    nhiv32: NDArray[np.float32]  # (K, 1) -0.5/std²
    gain32: NDArray[np.float32]  # (K, 1) (1-eps)/(std·sqrt(2π))
    ref32: NDArray[np.float32] | None  # (2, 1) reference position as float32
    floor32: np.float32  # eps / width
    beacons: tuple[tuple[float, float, float], ...]  # (x, y, value information 1/m²) per value
    take: NDArray[np.intp]  # (K, 1) ``used`` as an index array


class PreparedReading(NamedTuple):
    """Per-reading constants of :func:`likelihood` (computed once per reading)."""

    geometry: ReadingGeometry
    z: FloatArray  # (K, 1) the used values, m
    z32: NDArray[np.float32]  # (K, 1)


# float32 normal range is ~1.2e-38 .. 3.4e38: keep products of K factors within 1e±30
_F32_LOG_LIMIT = 30.0 * math.log(10.0)


def reading_geometry(
    reading: BeaconReading, model: MeasurementModel, default_range: float
) -> ReadingGeometry:
    """The value-independent constants of ``reading`` under ``model`` (see :func:`likelihood`)."""
    eps = max(reading.outlier_prob, model.min_outlier_prob)
    rng_ = model.outlier_range or reading.max_range or default_range
    width = rng_ if reading.model == RANGE else 2.0 * rng_
    tdoa = reading.model == TDOA
    present = (~np.isnan(reading.values)).tolist()
    used = tuple(
        i for i, ok in enumerate(present) if ok and not (tdoa and i == reading.reference)
    )
    bxy = reading.beacon_xy.tolist()
    sd = reading.std.tolist()
    # std > 0: validated readings have std > 0 for present values, std_scale > 0
    std = [max(sd[i] * model.std_scale, model.min_std) for i in used]
    bx = [bxy[i][0] for i in used]
    by = [bxy[i][1] for i in used]
    ref = None
    if tdoa:
        ref = (bxy[reading.reference][0], bxy[reading.reference][1])
    k = len(used)
    floor = eps / width
    gains = [(1.0 - eps) / (s * math.sqrt(2.0 * math.pi)) for s in std]
    top = max(gains) + floor
    linear = (
        floor > 0.0
        and k * -math.log(floor) <= _F32_LOG_LIMIT
        and k * max(math.log(top), 0.0) <= _F32_LOG_LIMIT
    )
    f32 = np.float32
    b = np.array([bx, by], dtype=float).reshape(2, k, 1)
    info = [value_information(s, eps, width) for s in std]
    return ReadingGeometry(
        used=used,
        bxy=b,
        std=np.array(std, dtype=float).reshape(k, 1),
        ref=ref,
        eps=eps,
        width=width,
        linear=linear,
        b32=b.astype(f32),
        nhiv32=np.array([-0.5 / (s * s) for s in std], dtype=f32).reshape(k, 1),
        gain32=np.array(gains, dtype=f32).reshape(k, 1),
        ref32=None if ref is None else np.array([[ref[0]], [ref[1]]], dtype=f32),
        floor32=f32(floor),
        beacons=tuple(zip(bx, by, info, strict=True)),
        take=np.array(used, dtype=np.intp).reshape(k, 1),
    )


def prepare_reading(
    reading: BeaconReading,
    model: MeasurementModel,
    default_range: float,
    cache: dict | None = None,
) -> PreparedReading:
    """Constants of the likelihood of ``reading`` under ``model`` (see :func:`likelihood`).

    ``cache``: a dict owned by the caller (one per filter) in which the
    :class:`ReadingGeometry` is kept per beacon layout, noise and pattern of
    missed pings, so that a reading like the previous one costs only its
    values. The caller keeps ``model`` and ``default_range`` fixed per cache.
    """
    v = reading.values
    geom = None
    if cache is not None:
        key = (
            reading.model, reading.reference, reading.outlier_prob, reading.max_range,
            reading.beacon_xy.tobytes(), reading.std.tobytes(), np.isnan(v).tobytes(),
        )
        geom = cache.get(key)
        if geom is None:
            if len(cache) >= 64:
                cache.clear()
            geom = cache[key] = reading_geometry(reading, model, default_range)
    else:
        geom = reading_geometry(reading, model, default_range)
    z = v.take(geom.take)  # (K, 1)
    return PreparedReading(geom, z, z.astype(np.float32))


def likelihood(xy: FloatArray, prepared: PreparedReading) -> NDArray[np.float32]:
    """Likelihood ``(N,)`` (float32, linear domain) of a reading at positions ``xy``.

    ``xy`` ``(N, 2)`` or ``(N, 3)`` m (extra columns ignored; contiguous
    columns, Fortran order, are fastest). Only for ``prepared.linear``
    (checked by the caller): then every factor lies in ``[ε/W, gain + ε/W]``
    and the product of the ``K`` factors stays in float32's normal range.
    float32 throughout: exp and sqrt are SIMD-vectorised there (2-4x faster
    than float64); distances of tens of metres keep ~1e-5 m, far below the
    noise of the model.
    """
    return likelihood32(xy.T[:2].astype(np.float32), prepared)


def likelihood32(q: NDArray[np.float32], prepared: PreparedReading) -> NDArray[np.float32]:
    """:func:`likelihood` from positions as float32 rows ``(2, N)`` (x and y)."""
    pr = prepared.geometry
    d = q[:, None, :] - pr.b32  # (2, K, N)
    d *= d
    r = d[0]
    r += d[1]
    np.sqrt(r, out=r)  # (K, N) distances
    if pr.ref32 is not None:
        e = q - pr.ref32
        e *= e
        s = e[0]
        s += e[1]
        r -= np.sqrt(s, out=s)
    r -= prepared.z32
    r *= r
    r *= pr.nhiv32
    g = np.exp(r, out=r)
    g *= pr.gain32
    g += pr.floor32
    return np.multiply.reduce(g, axis=0)


def log_likelihood(
    xy: FloatArray,
    reading: BeaconReading,
    model: MeasurementModel,
    default_range: float,
    prepared: PreparedReading | None = None,
) -> FloatArray:
    """Log-likelihood ``(N,)`` of ``reading`` at positions ``xy`` ``(N, 2)`` m.

    Per present value: ``(1-ε)·N(z; h(x), σ²) + ε/W`` (see
    :meth:`MeasurementModel.effective`); values are independent given the
    position, so the log-likelihood is the sum over values. Missing values
    (NaN) carry no information and are skipped; in TDoA mode the reference
    beacon's own entry (always 0) is skipped too. For TDoA this matches the
    simulator, which adds independent noise to each difference (a real
    receiver's differences share the reference's noise; then this ignores
    that correlation, the usual approximation). ``default_range`` (m) bounds
    the outlier density when neither the model nor the reading gives one.
    ``prepared``: the result of :func:`prepare_reading` for this reading and
    model, to skip recomputing it. Uses the float32 :func:`likelihood` when
    that is safe, else float64 log-domain sums.
    """
    prep = prepared if prepared is not None else prepare_reading(reading, model, default_range)
    pr = prep.geometry
    if pr.linear:
        return np.log(likelihood(xy, prep)).astype(np.float64)
    x = xy[:, 0]
    y = xy[:, 1]
    dx = x - pr.bxy[0]  # (K, N)
    dy = y - pr.bxy[1]
    d = np.sqrt(dx * dx + dy * dy)
    if pr.ref is not None:
        rx = x - pr.ref[0]
        ry = y - pr.ref[1]
        d -= np.sqrt(rx * rx + ry * ry)
    return mixture_logpdf(prep.z - d, pr.std, pr.eps, pr.width).sum(axis=0)


# ------------------------------------------------------------ Cramér–Rao bound


def mixture_fisher_information(std: float, eps: float, width: float) -> float:
    """Fisher information (1/m²) about a location from one mixture-model value.

    For ``p(z) = (1-eps)·N(z; mu, std²) + eps/width`` the information about
    ``mu`` is ``∫ ((1-eps)·φ'(z))² / p(z) dz`` (the uniform part has no
    derivative); 1/std² when ``eps == 0``. Integrated numerically over
    ±12 std (the Gaussian derivative is negligible beyond).
    """
    if eps <= 0.0:
        return 1.0 / std**2
    z = np.linspace(-12.0 * std, 12.0 * std, 8001)
    phi = np.exp(-0.5 * (z / std) ** 2) / (std * math.sqrt(2 * math.pi))
    dphi = -z / std**2 * phi
    p = (1 - eps) * phi + eps / width
    return float(np.trapezoid(((1 - eps) * dphi) ** 2 / p, z))


def position_crb(
    xy: ArrayLike,
    reading: BeaconReading,
    model: MeasurementModel | None = None,
    default_range: float = 0.0,
) -> FloatArray:
    """Cramér–Rao bound ``(M, 2, 2)`` (m²) on the position from one reading.

    ``xy`` ``(M, 2)``: true positions. Uses the beacon geometry, the reading's
    std and the outlier mixture (via :func:`mixture_fisher_information`)
    with the present values of ``reading`` only (NaNs are ignored; the
    values themselves are not used). With ``model=None`` the reading's own
    noise is used unchanged (no floors). The Fisher information is
    ``J = Σ_i I_i g_i g_iᵀ`` with ``g_i`` the gradient of the predicted value
    (unit vector from the beacon for ranges, difference of unit vectors for
    TDoA, consistent with the independence assumption of
    :func:`log_likelihood`); the bound is ``J⁻¹`` (``inf`` where singular).
    """
    xy = np.atleast_2d(np.asarray(xy, dtype=float))
    if model is None:
        model = MeasurementModel(min_outlier_prob=0.0, std_scale=1.0, min_std=0.0)
    std, eps, width = model.effective(reading, default_range or 1.0)
    use = ~np.isnan(reading.values)
    if reading.model == TDOA:
        use[reading.reference] = False
    info = np.array(
        [mixture_fisher_information(float(s), eps, width) for s in std[use]]
    )  # (K,) — few beacons, not a hot path
    b = reading.beacon_xy
    diff = xy[:, None, :] - b[None, :, :]  # (M, B, 2)
    u = diff / np.maximum(np.linalg.norm(diff, axis=-1, keepdims=True), 1e-9)
    g = u[:, use, :]
    if reading.model == TDOA:
        g = g - u[:, reading.reference : reading.reference + 1, :]
    j = np.einsum("k,mki,mkj->mij", info, g, g)
    out = np.full_like(j, np.inf)
    det = j[:, 0, 0] * j[:, 1, 1] - j[:, 0, 1] * j[:, 1, 0]
    ok = det > 1e-12 * np.maximum(np.trace(j, axis1=1, axis2=2) ** 2, 1e-300)
    out[ok] = np.linalg.inv(j[ok])
    return out


@functools.lru_cache(maxsize=256)
def value_information(std: float, eps: float, width: float) -> float:
    """:func:`mixture_fisher_information`, cached per ``(std, eps, width)``."""
    return mixture_fisher_information(std, eps, width)


def reading_information(
    x: float, y: float, prepared: PreparedReading
) -> tuple[float, float, float]:
    """Fisher information ``(J_xx, J_xy, J_yy)`` (1/m²) of one reading about the position.

    At the position ``(x, y)`` m, from the values used by ``prepared`` (the
    filter's own measurement model: effective std, outlier mixture), as in
    :func:`position_crb`: ``J = Σ_i I_i g_i g_iᵀ``, ``g_i`` the gradient of
    the predicted value. Python scalars: a few beacons, once per update.
    """
    pr = prepared.geometry
    rx = ry = 0.0
    if pr.ref is not None:
        dx, dy = x - pr.ref[0], y - pr.ref[1]
        n = math.hypot(dx, dy) or 1e-9
        rx, ry = dx / n, dy / n
    jxx = jxy = jyy = 0.0
    for bx, by, info in pr.beacons:
        dx, dy = x - bx, y - by
        n = math.hypot(dx, dy) or 1e-9
        gx, gy = dx / n - rx, dy / n - ry
        jxx += info * gx * gx
        jxy += info * gx * gy
        jyy += info * gy * gy
    return jxx, jxy, jyy
