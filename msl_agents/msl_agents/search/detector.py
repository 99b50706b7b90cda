"""Source detector: a local peak fit on the robot's own recent readings (pure numpy).

Every tick a robot has six samples of the field: the five ray end points
(``ray_length`` m away at the ray angles, placed with the robot's pose
*estimate*) and its own position (the centre sensor). The detector keeps the
last ``history`` ticks of them per robot and, whenever the strongest current
sample is above ``min_peak``, fits a quadratic surface to the logarithm of the
concentration by weighted least squares (weights c², i.e. inverse variance
of log c under additive noise):

    log c(u, v) ≈ θ0 + θ1 u + θ2 v + θ3 u² + θ4 uv + θ5 v²

(u, v relative to the robot). A Gaussian plume is exactly quadratic in log
space; exponential, geodesic and inverse-square plumes are close to it near
their top. The fit proposes a peak where the gradient vanishes. It counts as
evidence of a source only if all of these hold:

* the surface is a real cap: both Hessian eigenvalues ≤ −``min_curvature``,
  and the larger one lies ``curvature_t`` standard errors below zero (its
  standard error from the fit's covariance s²·(AᵀWA)⁻¹, s² the weighted
  residual variance): flat plateaus, ridges and caps fitted to noise fail;
* the peak lies within ``max_offset`` of the robot and within ``max_gap`` of
  some sample (interpolated, not extrapolated);
* the fitted peak value is ≥ ``min_peak`` and ≥ ``min_snr`` × noise_std, and
  no more than ``max_overshoot`` × the largest sample + 3 noise_std (no wild
  extrapolation, e.g. into a wall);
* the peak lies in a free cell of the known map, at least ``wall_clearance``
  from every obstacle cell: a plume leaking through a wall (the Euclidean
  profiles do) has its highest free-space values along the wall, which is a
  local maximum of the readings but not a source;
* the weighted RMS residual in log space is ≤ ``max_residual`` (one smooth
  cap: rejects noise, and most merged plumes of two sources);
* the peak position's standard error (delta method on p = −H⁻¹g with the
  fit's covariance) is ≤ ``max_position_se``: a broad, flat top is only
  reported once the robot has sampled it well enough to place it;
* at least ``min_samples`` valid samples (obstacle rays carry none).

Each robot is fitted every ``fit_every`` ticks (staggered over the robots).
A *report* needs ``confirm_ticks`` consecutive fits of such evidence whose
estimates agree within ``agree_radius``; the reported position is their mean.
A report is suppressed when it lies within ``exclusion_radius`` of a known
source (``SearchObs.known_sources``: anyone's reports and confirmations seen
on the topics, so an attenuated, already confirmed source is not reported
again) or of this robot's own earlier reports.

Batched over (W, R). To save work, a robot is fitted only when its strongest
current sample is >= ``min_peak`` and its centre reading is >= ``near_top`` ×
that sample − 3 noise_std (near a top all six samples are close to the peak
value; on a slope the ray pointing uphill reads clearly more than the robot).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from msl_agents.search.base import Detection, SearchEnv, SearchObs, SourceDetector
from msl_agents.search.maps import MapStack

__all__ = ["DetectorConfig", "PeakFitDetector"]


@dataclass(frozen=True)
class DetectorConfig:
    """Thresholds of :class:`PeakFitDetector` (lengths in m, concentrations in intensity units)."""

    history: int = 15  # ticks of samples kept per robot
    min_peak: float = 0.05  # fitted peak (and strongest current sample) at least this
    min_snr: float = 8.0  # fitted peak at least this × noise_std
    min_curvature: float = 1.0 / 64.0  # 1/m², log space (a Gaussian of spread <= 8 m)
    max_offset: float = 1.2  # peak at most this far from the robot
    max_gap: float = 0.6  # peak at most this far from the nearest sample
    max_overshoot: float = 1.25  # fitted peak <= this × the largest sample + 3 noise_std
    curvature_t: float = 3.0  # the cap's curvature must be this many standard errors below 0
    wall_clearance: float = 0.25  # peak at least this far from any obstacle cell
    max_position_se: float = 0.3  # standard error of the fitted peak position at most this
    max_residual: float = 0.2  # weighted RMS residual of log c
    min_samples: int = 12
    confirm_ticks: int = 3  # consecutive agreeing fits before a report
    agree_radius: float = 0.4
    exclusion_radius: float = 2.0  # no report this close to a known source or own report
    max_reports: int = 32  # per robot
    fit_every: int = 2  # fit each robot every this many ticks (staggered), to save work
    near_top: float = 0.92  # fit only when centre >= this × strongest sample − 3 noise_std

    def __post_init__(self) -> None:
        if self.history < 3 or self.confirm_ticks < 1 or self.min_samples < 6:
            raise ValueError("history >= 3, confirm_ticks >= 1 and min_samples >= 6 required")


class PeakFitDetector(SourceDetector):
    """See the module docstring."""

    def __init__(self, config: DetectorConfig | None = None) -> None:
        self.cfg = config or DetectorConfig()

    def reset(self, env: SearchEnv, rng: np.random.Generator) -> None:
        """Start a mission: clear the sample buffers, streaks and own reports."""
        c = self.cfg
        w, r = env.n_worlds, env.n_robots
        k = len(env.rays.angles) + 1
        self.env = env
        self.noise = float(env.rays.noise_std)
        self.angles = np.asarray(env.rays.angles, dtype=float)
        self.length = float(env.rays.length)
        self.pos = np.full((w, r, c.history, k, 2), np.nan)
        self.val = np.full((w, r, c.history, k), np.nan)
        self.head = 0
        self.streak = np.zeros((w, r), dtype=np.int64)
        self.sum_xy = np.zeros((w, r, 2))
        self.sum_se = np.zeros((w, r))
        self.last_xy = np.full((w, r, 2), np.nan)
        self.peak_c = np.zeros((w, r))
        self.own = np.full((w, r, c.max_reports, 2), np.nan)
        self.tick = 0
        self.n_own = np.zeros((w, r), dtype=np.int64)
        self._probe_d: float | None = None
        self._probe = np.zeros((1, 2))
        maps = MapStack.from_env(env)
        self._maps = None if maps.single else maps
        self._grid = maps.maps[0]  # the map of every world when they share one

    # ------------------------------------------------------------------ fitting
    def _fit(self, pos: np.ndarray, val: np.ndarray, centre: np.ndarray,
             worlds: np.ndarray | None = None) -> tuple[
        np.ndarray, np.ndarray, np.ndarray, np.ndarray
    ]:
        """Fit N robots' samples ``pos`` (N, S, 2), ``val`` (N, S) around ``centre`` (N, 2);
        ``worlds`` (N,) their worlds (needed with per-world maps).

        Returns (ok (N,) bool, peak (N, 2) m map frame, peak value (N,), standard
        error of the peak position (N,) m).
        """
        c = self.cfg
        floor = max(3.0 * self.noise, 1e-3)
        good = np.isfinite(val) & np.isfinite(pos[..., 0]) & np.isfinite(pos[..., 1]) & (
            val > floor)
        n_good = good.sum(axis=1)
        u = np.where(good, pos[..., 0] - centre[:, None, 0], 0.0)
        v = np.where(good, pos[..., 1] - centre[:, None, 1], 0.0)
        z = np.log(np.where(good, val, 1.0))
        wts = np.where(good, np.square(np.where(good, val, 0.0)), 0.0)
        a = np.empty((*u.shape, 6))  # (N, S, 6) design matrix (filled, not np.stack-ed)
        a[..., 0] = 1.0
        a[..., 1], a[..., 2], a[..., 3], a[..., 4], a[..., 5] = u, v, u * u, u * v, v * v
        aw = a * wts[..., None]
        awt = aw.transpose(0, 2, 1)
        m = awt @ a  # (N, 6, 6)
        rhs = (awt @ z[..., None])[..., 0]
        tr = np.trace(m, axis1=1, axis2=2)
        m = m + (1e-9 * np.maximum(tr, 1e-12))[:, None, None] * np.eye(6)
        minv = np.linalg.inv(m)
        theta = (minv @ rhs[..., None])[..., 0]
        hess = np.empty((theta.shape[0], 2, 2))  # (N, 2, 2)
        hess[:, 0, 0], hess[:, 0, 1] = 2 * theta[:, 3], theta[:, 4]
        hess[:, 1, 0], hess[:, 1, 1] = theta[:, 4], 2 * theta[:, 5]
        grad = theta[:, 1:3]
        det = np.linalg.det(hess)
        safe = np.abs(det) > 1e-12
        hinv = np.linalg.inv(np.where(safe[:, None, None], hess, np.eye(2)))
        p = -np.einsum("nij,nj->ni", hinv, grad)
        zp = theta[:, 0] + 0.5 * np.einsum("ni,ni->n", grad, p)
        evals, evecs = np.linalg.eigh(hess)
        eig_max, e = evals[:, -1], evecs[:, :, -1]  # (N,), (N, 2)
        resid = z - (a @ theta[..., None])[..., 0]
        wsum = np.maximum(wts.sum(axis=1), 1e-300)
        rms = np.sqrt(np.sum(wts * resid**2, axis=1) / wsum)
        # standard error of the largest Hessian eigenvalue: Cov(θ) = s²·M⁻¹ with s² the
        # weighted residual variance, and dλ/d(θ3, θ4, θ5) = (2e0², 2e0e1, 2e1²)
        s2 = np.sum(wts * resid**2, axis=1) / np.maximum(n_good - 6, 1)
        cov = s2[:, None, None] * minv[:, 3:, 3:]
        gl = np.empty((e.shape[0], 3))
        gl[:, 0], gl[:, 1], gl[:, 2] = 2 * e[:, 0] ** 2, 2 * e[:, 0] * e[:, 1], 2 * e[:, 1] ** 2
        se = np.sqrt(np.maximum(np.einsum("ni,nij,nj->n", gl, cov, gl), 0.0))
        # standard error of the peak position (delta method on p = -H⁻¹ g):
        # dp = -H⁻¹ (dg + dH p), over θ1..θ5
        full = s2[:, None, None] * minv[:, 1:, 1:]  # (N, 5, 5)
        px, py = p[:, 0], p[:, 1]
        dv = np.zeros((px.shape[0], 2, 5))  # (N, 2, 5): d(g, H) terms of dp
        dv[:, 0, 0] = 1.0
        dv[:, 1, 1] = 1.0
        dv[:, 0, 2] = 2 * px
        dv[:, 0, 3], dv[:, 1, 3] = py, px
        dv[:, 1, 4] = 2 * py
        jac = -hinv @ dv
        cov_p = jac @ full @ jac.transpose(0, 2, 1)
        pos_se = np.sqrt(np.maximum(np.trace(cov_p, axis1=1, axis2=2), 0.0))
        gap = np.min(np.where(good, np.hypot(u - p[:, None, 0], v - p[:, None, 1]), np.inf),
                     axis=1)
        vmax = np.max(np.where(good, val, -np.inf), axis=1)
        with np.errstate(over="ignore"):
            peak = np.exp(np.minimum(zp, 50.0))
        abs_p = p + centre
        ok = (
            safe
            & (n_good >= c.min_samples)
            & (eig_max <= -c.min_curvature)
            & (eig_max + c.curvature_t * se <= 0.0)
            & (np.hypot(p[:, 0], p[:, 1]) <= c.max_offset)
            & (gap <= c.max_gap)
            & (peak >= max(c.min_peak, c.min_snr * self.noise))
            & (peak <= c.max_overshoot * vmax + 3.0 * self.noise)
            & (rms <= c.max_residual)
            & (pos_se <= c.max_position_se)
            & self._clear(abs_p, worlds)
        )
        return ok, abs_p, peak, pos_se

    def _clear(self, xy: np.ndarray, worlds: np.ndarray | None = None) -> np.ndarray:
        """(N,) bool: points (N, 2) lie in free cells, >= wall_clearance from obstacle cells
        (of the maps of ``worlds`` (N,) when the worlds' maps differ)."""
        d = self.cfg.wall_clearance
        if self._probe_d != d:  # the point itself and 8 probes at wall_clearance
            self._probe = np.array([[0.0, 0.0]] + [
                [dx * (0.7071 if dx and dy else 1.0), dy * (0.7071 if dx and dy else 1.0)]
                for dx, dy in ((d, 0.0), (-d, 0.0), (0.0, d), (0.0, -d), (d, d), (d, -d),
                               (-d, d), (-d, -d))])
            self._probe_d = d
        # one is_free call for all 9 points of every robot (N, 9, 2)
        if self._maps is None:
            return self._grid.is_free(xy[:, None, :] + self._probe).all(axis=1)
        if worlds is None:
            raise ValueError("per-world maps: _clear needs the worlds of the points")
        return self._maps.is_free(xy[:, None, :] + self._probe, worlds).all(axis=1)

    # ------------------------------------------------------------------ update
    def update(self, obs: SearchObs) -> list[Detection]:
        """Account this tick's readings; returns the new reports."""
        c = self.cfg
        pose = obs.pose
        ang = pose[..., 2:3] + self.angles
        cs = np.empty((*ang.shape, 2))  # (W, R, K, 2) ray directions (filled, not stacked)
        cs[..., 0], cs[..., 1] = np.cos(ang), np.sin(ang)
        ends = pose[..., None, :2] + self.length * cs
        h = self.head
        self.pos[:, :, h, :-1] = ends
        self.pos[:, :, h, -1] = pose[..., :2]
        rays = np.where(obs.ray_obstacle, np.nan, obs.rays)
        self.val[:, :, h, :-1] = rays
        self.val[:, :, h, -1] = obs.center
        self.head = (h + 1) % c.history
        cur = np.concatenate([rays, obs.center[..., None]], axis=-1)
        top = np.max(np.where(np.isnan(cur), -np.inf, cur), axis=-1)
        # cheap pre-filter: a strong sample, and the robot itself not far below it
        # (near a top every sample is close to the peak value; on a slope the far ray is not)
        with np.errstate(invalid="ignore"):
            strong = (top >= c.min_peak) & (obs.center >= c.near_top * top - 3.0 * self.noise)
        strong &= obs.active & np.isfinite(pose[..., 0]) & np.isfinite(pose[..., 1])
        strong &= ~self._near_known(obs, pose[..., :2])
        # fit every fit_every-th tick per robot (staggered over the robots' team indices,
        # on the sim tick, so a robot is fitted on the same ticks whether it runs alone in
        # its node or in a batch of the headless runner); skipped robots keep their streak
        self.tick += 1
        k_t = round(obs.t / self.env.limits.dt)
        stagger = np.broadcast_to((np.asarray(self.env.team_index)[None, :] + k_t)
                                  % c.fit_every == 0, strong.shape)
        fit_now = strong & stagger
        wi, ri = np.nonzero(fit_now)
        evidence = ~strong | ~stagger  # True = no reason to break the streak this tick
        evidence &= strong
        if wi.size:
            n = wi.size
            ok, peak_xy, peak_c, pos_se = self._fit(
                self.pos[wi, ri].reshape(n, -1, 2), self.val[wi, ri].reshape(n, -1),
                pose[wi, ri, :2], wi)
            evidence[wi[ok], ri[ok]] = True
            wi, ri, peak_xy, peak_c, pos_se = wi[ok], ri[ok], peak_xy[ok], peak_c[ok], pos_se[ok]
            last = self.last_xy[wi, ri]
            agree = np.hypot(*(peak_xy - last).T) <= c.agree_radius  # NaN last -> False
            cont = agree & (self.streak[wi, ri] > 0)
            self.streak[wi, ri] = np.where(cont, self.streak[wi, ri] + 1, 1)
            self.sum_xy[wi, ri] = np.where(cont[:, None], self.sum_xy[wi, ri] + peak_xy, peak_xy)
            self.sum_se[wi, ri] = np.where(cont, self.sum_se[wi, ri] + pos_se, pos_se)
            self.last_xy[wi, ri] = peak_xy
            self.peak_c[wi, ri] = np.maximum(np.where(cont, self.peak_c[wi, ri], 0.0), peak_c)
        # not strong, or fitted without evidence: the streak breaks
        self.streak[~evidence] = 0
        self.last_xy[~evidence] = np.nan
        due = np.argwhere(self.streak >= c.confirm_ticks)
        out: list[Detection] = []
        for w, r in due:
            xy = self.sum_xy[w, r] / self.streak[w, r]
            se = float(self.sum_se[w, r] / self.streak[w, r])
            self.streak[w, r] = 0
            self.last_xy[w, r] = np.nan
            if self._suppressed(obs, int(w), int(r), xy):
                continue
            k = self.n_own[w, r]
            if k < c.max_reports:
                self.own[w, r, k] = xy
                self.n_own[w, r] += 1
            out.append(Detection(int(w), int(r), float(xy[0]), float(xy[1]), max(se, 0.05),
                                 float(self.peak_c[w, r])))
        return out

    def _near_known(self, obs: SearchObs, xy: np.ndarray) -> np.ndarray:
        """(W, R) bool: robots so close to a known source or an own report that any peak
        they could fit (within max_offset) would be suppressed anyway."""
        rad = self.cfg.exclusion_radius - self.cfg.max_offset
        if rad <= 0:
            return np.zeros(xy.shape[:2], dtype=bool)
        near = np.zeros(xy.shape[:2], dtype=bool)
        if obs.known_sources.size:
            d = np.hypot(xy[:, :, None, 0] - obs.known_sources[:, None, :, 0],
                         xy[:, :, None, 1] - obs.known_sources[:, None, :, 1])
            near |= (d < rad).any(axis=2)  # NaN compares False
        if np.count_nonzero(self.n_own):
            m = int(self.n_own.max())
            own = self.own[:, :, :m]
            d = np.hypot(xy[..., None, 0] - own[..., 0], xy[..., None, 1] - own[..., 1])
            near |= (d < rad).any(axis=2)
        return near

    def _suppressed(self, obs: SearchObs, w: int, r: int, xy: np.ndarray) -> bool:
        rad = self.cfg.exclusion_radius
        known = obs.known_sources[w] if obs.known_sources.size else np.zeros((0, 2))
        pts = np.concatenate([known, self.own[w, r, : self.n_own[w, r]]], axis=0)
        if pts.size == 0:
            return False
        d = np.hypot(pts[:, 0] - xy[0], pts[:, 1] - xy[1])
        return bool(np.any(d[np.isfinite(d)] < rad))
