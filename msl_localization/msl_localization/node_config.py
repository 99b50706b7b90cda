"""Typed parameters of the localization node (defaults mirrored in config/localization.yaml)."""

from __future__ import annotations

from dataclasses import dataclass

from msl_localization.errors import FilterConfigError
from msl_localization.filters import VARIANTS, FilterConfig
from msl_localization.models import MeasurementModel, MotionNoise
from msl_runtime.errors import ParameterError

NODE_NAME = "localization"


@dataclass(frozen=True)
class LocalizationConfig:
    """Parameters of the localization node (defaults mirrored in config/localization.yaml)."""

    robots: tuple[str, ...] = ("agent_0", "agent_1", "mdp_agent")  # robots to localize
    variant: str = "tempered_augmented"  # see filters.VARIANTS; docs/localization.md
    n_particles: int = 1000  # budget (kld: maximum; preprocessed_triple: shared by 4 batches)
    resampler: str = "multinomial"  # multinomial (roulette) | systematic | stratified | residual
    roughening_k: float = 0.2  # Gordon et al. roughening constant K (0 = off)
    zero_motion_updates: int = -1  # extra cycles on the first reading; -1 = variant default
    # motion model (msl_localization.models.MotionNoise)
    trans_frac: float = 0.1  # translation std per metre moved
    rot_frac: float = 0.05  # rotation std per radian turned
    rot_per_m: float = 0.05  # rotation std (rad) per metre moved
    speed_std: float = 1.0  # m/s of unmodelled velocity (tide current), per-update diffusion
    yaw_rate_std: float = 0.3  # rad/s of unmodelled yaw rate
    # measurement model (msl_localization.models.MeasurementModel)
    min_outlier_prob: float = 0.02  # floor on the reading's outlier probability
    std_scale: float = 1.0  # multiplies the reading's std
    min_std: float = 0.05  # m, floor on the std
    outlier_range: float = 0.0  # m, uniform outlier width; 0 = the reading's max_range
    # kld (AMCL-style)
    kld_epsilon: float = 0.05
    kld_z: float = 0.99
    kld_min_particles: int = 0  # 0 = max(50, n_particles // 10)
    alpha_slow: float = -1.0  # Augmented MCL; -1 = variant default (kld 0.001, others off)
    alpha_fast: float = -1.0  # -1 = variant default (kld 0.1)
    # node behaviour
    initial_cov_xy: float = 0.25  # m², used when an initialpose has an all-zero covariance
    initial_cov_yaw: float = 0.07  # rad²
    particles_every: int = 1  # publish particles every k updates; 0 = never
    particles_max: int = 200  # at most this many poses per PoseArray
    odom_wait: float = 0.05  # wall s a reading waits for the odometry of its tick
    seed: int = 0  # robot i's filter uses Generator(SeedSequence([seed, i]))
    warn_period: float = 2.0  # s between repeated warnings of one kind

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
        if self.particles_every < 0 or self.particles_max < 0:
            raise ParameterError("particles_every", "particles_every and particles_max >= 0")
        self.filter_config()
