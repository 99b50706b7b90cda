"""Typed parameters of the localization node (defaults mirrored in config/localization.yaml)."""

from __future__ import annotations

from dataclasses import dataclass

from msl_localization.errors import FilterConfigError
from msl_localization.filters import VARIANTS, FilterConfig
from msl_localization.models import MeasurementModel, MotionNoise
from msl_runtime.contract import sensor_subscription
from msl_runtime.errors import ParameterError
from msl_runtime.params import param

NODE_NAME = "localization"


@dataclass(frozen=True)
class LocalizationConfig:
    """Parameters of the localization node (defaults mirrored in config/localization.yaml)."""

    robots: tuple[str, ...] = param(("agent_0", "agent_1", "mdp_agent"),
                                    "robots to localize, one filter each")
    variant: str = param("tempered_augmented",
                         "see msl_localization.filters.VARIANTS and docs/localization.md")
    n_particles: int = param(
        1000, "particle budget (kld: maximum; preprocessed_triple: shared by 4 batches)")
    resampler: str = param("multinomial", "multinomial (roulette) | systematic | stratified | "
                                          "residual")
    roughening_k: float = param(0.2, "Gordon et al. roughening constant K (0 = off)")
    zero_motion_updates: int = param(
        -1, "extra cycles on the first reading; -1 = the variant's default")
    # motion model (msl_localization.models.MotionNoise)
    trans_frac: float = param(0.1, "translation std per metre moved", "m/m")
    rot_frac: float = param(0.05, "rotation std per radian turned", "rad/rad")
    rot_per_m: float = param(0.05, "rotation std per metre moved", "rad/m")
    speed_std: float = param(1.0, "unmodelled velocity (tide current), per-update diffusion",
                             "m/s")
    yaw_rate_std: float = param(0.3, "unmodelled yaw rate", "rad/s")
    # measurement model (msl_localization.models.MeasurementModel)
    min_outlier_prob: float = param(0.02, "floor on the reading's outlier probability")
    std_scale: float = param(1.0, "multiplies the reading's std")
    min_std: float = param(0.05, "floor on the reading's std", "m")
    outlier_range: float = param(0.0, "uniform outlier width; 0 = the reading's max_range", "m")
    # kld (AMCL-style)
    kld_epsilon: float = param(0.05, "KLD sampling error bound")
    kld_z: float = param(0.99, "KLD upper standard-normal quantile")
    kld_min_particles: int = param(0, "0 = max(50, n_particles // 10)")
    alpha_slow: float = param(-1.0, "Augmented MCL slow average rate; -1 = variant default "
                                    "(kld 0.001, others off)")
    alpha_fast: float = param(-1.0, "Augmented MCL fast average rate; -1 = variant default "
                                    "(kld 0.1)")
    # node behaviour
    initial_cov_xy: float = param(0.25, "x/y variance for an initialpose with an all-zero "
                                        "covariance", "m^2")
    initial_cov_yaw: float = param(0.07, "yaw variance for such an initialpose", "rad^2")
    particles_every: int = param(1, "publish /<robot>/particles every k updates; 0 = never")
    particles_max: int = param(200, "at most this many poses per PoseArray")
    odom_wait: float = param(0.05, "wall time a reading waits for the odometry of its stamp",
                             "s")
    seed: int = param(0, "robot i's filter uses Generator(SeedSequence([seed, i]))")
    warn_period: float = param(2.0, "time between repeated warnings of one kind", "s")
    sensor_qos: str = param(
        "best_effort", "reliability of the odom / beacons subscriptions: best_effort "
        "(accepts reliable and best-effort publishers) | reliable")
    tf_broadcast: bool = param(True, "publish map -> <robot>/odom on /tf (AMCL's convention)")
    transform_tolerance: float = param(
        0.0, "future-date map -> odom by this much (AMCL's transform_tolerance)", "s")
    # start gate (msl-mission sets these in lockstep; msl_runtime.start_gate)
    wait_pose_readers: tuple[int, ...] = param(
        (0,), "subscriptions /<robot>/pose must have matched before the node publishes "
        "its first pose: one count for every robot or one per robot (robots' order); "
        "0 = no wait. Until then the node updates its filters but holds what it publishes "
        "(the simulator re-sends its first tick meanwhile)")
    match_timeout: float = param(15.0, "wall time the first pose waits for those readers at "
                                       "most", "s")

    def pose_readers(self) -> dict[str, int]:
        """The readers each robot's ``/<robot>/pose`` waits for (``wait_pose_readers``)."""
        n = self.wait_pose_readers
        counts = n * len(self.robots) if len(n) == 1 else n
        return dict(zip(self.robots, counts, strict=True))

    def filter_config(self) -> FilterConfig:
        """The core's :class:`FilterConfig` (raises ParameterError naming the parameter)."""
        cfg = FilterConfig(
            variant=self.variant,
            n_particles=self.n_particles,
            resampler=self.resampler,
            motion=MotionNoise(
                self.trans_frac, self.rot_frac, self.rot_per_m, self.speed_std, self.yaw_rate_std
            ),
            measurement=MeasurementModel(
                self.min_outlier_prob, self.std_scale, self.min_std, self.outlier_range
            ),
            roughening_k=self.roughening_k,
            zero_motion_updates=None if self.zero_motion_updates < 0 else self.zero_motion_updates,
            kld_epsilon=self.kld_epsilon,
            kld_z=self.kld_z,
            kld_min_particles=self.kld_min_particles,
            alpha_slow=None if self.alpha_slow < 0 else self.alpha_slow,
            alpha_fast=None if self.alpha_fast < 0 else self.alpha_fast,
        )
        try:
            cfg.validate("")
        except FilterConfigError as exc:
            # "filter.motion.speed_std" -> parameter "speed_std"
            raise ParameterError(exc.field.split(".")[-1], exc.message) from None
        return cfg

    def validate(self) -> None:
        """Raise ParameterError naming the first bad parameter."""
        if not self.robots or any(not r or "/" in r for r in self.robots):
            raise ParameterError("robots", "need at least one robot name, without '/'")
        if len(set(self.robots)) != len(self.robots):
            raise ParameterError("robots", "duplicate robot names")
        if self.variant not in VARIANTS:
            raise ParameterError("variant", f"must be one of {list(VARIANTS)}")
        for name in ("initial_cov_xy", "initial_cov_yaw", "warn_period"):
            if getattr(self, name) <= 0:
                raise ParameterError(name, "must be > 0")
        if self.odom_wait < 0:
            raise ParameterError("odom_wait", "must be >= 0")
        if self.transform_tolerance < 0:
            raise ParameterError("transform_tolerance", "must be >= 0")
        try:
            sensor_subscription(self.sensor_qos)
        except ValueError as exc:
            raise ParameterError("sensor_qos", str(exc)) from None
        n = self.wait_pose_readers
        if len(n) not in (1, len(self.robots)) or any(k < 0 for k in n):
            raise ParameterError("wait_pose_readers", f"need one count >= 0 for every robot or "
                                 f"one per robot ({len(self.robots)}), got {list(n)}")
        if not self.match_timeout >= 0:
            raise ParameterError("match_timeout", f"must be >= 0, got {self.match_timeout!r}")
        if self.particles_every < 0 or self.particles_max < 0:
            raise ParameterError("particles_every", "particles_every and particles_max >= 0")
        self.filter_config()
