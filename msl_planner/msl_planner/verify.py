"""Checking a reported source with the MDP agent's own gradient sensor (pure numpy).

A report says "a source is near (x, y)". It may be wrong: a peak of the noise,
the flank of a plume the reporter passed at a distance, the attenuated remains of
a source already confirmed, or simply a few metres off. The simulator (and the
referee) attenuate / count a confirmation only if a not yet confirmed source lies
within ``confirm_radius`` of the *confirmed position*, so the agent must find the
peak itself before it confirms.

On arrival the agent takes a *look*: it turns in place through ``verify_turn``
rad and collects every reading: the centre sensor at its position and the ray
ends around it (the rays span ±90°; the readings of the last seconds of the
approach cover what lies behind). :func:`fit_quadratic` fits
``c(p) ≈ a + gᵀd + ½ dᵀHd`` (d = p − p₀) to the samples within 1.5 ray lengths by
least squares; noise averages out over the ~100 samples. The peak is taken from
a second fit to log c (exact for a Gaussian plume; the strongest samples weigh
most), the rest (gradient, whether the centre is a maximum) from the first. Then
:func:`judge` decides:

* **refine**: the peak (the stationary point of a negative-definite H) is more
  than ``settle`` m from the look position, or outside the fitted disk, or the
  fit has no maximum (then along the gradient): drive there and look again;
* **confirm** at the peak estimate when it is within ``settle`` m (or the last
  look allows no more refinement but the peak is inside the disk), its level
  reaches the threshold and it is not a source already confirmed;
* **reject** otherwise, with a reason: the field is too weak for the reported
  concentration (``min_ratio`` × the report's, and ``snr`` × the sensor noise),
  the field rises away from the report beyond ``search_radius``, no peak after
  ``max_looks`` looks, or the peak is a source confirmed before (within the
  confirm radius of a confirmed position: confirmed sources are attenuated, not
  removed, so their peaks stay).

Confirming at the peak estimate, not at the reported position, turns a report a
metre or two off into a correct confirmation. Limits: two sources closer than
about two spreads merge into one peak between them (the fit cannot separate
them); a profile with a cusp (exponential, geodesic) is fitted with a small
bias towards the look position, which the refinement looks remove.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from enum import Enum
from typing import NamedTuple

import numpy as np


class GradientSample(NamedTuple):
    """One reading of the agent's gradient sensor (``GradientReading`` without ROS).

    Attributes:
        center: concentration at the robot's position (NaN if no centre sensor).
        rays: (K,) concentration at the ray ends, NaN in obstacles / no value.
        ray_angles: (K,) rad, ray directions relative to the heading.
        ray_length: m.
        noise_std: concentration noise std (0 if unknown).
    """

    center: float
    rays: np.ndarray
    ray_angles: np.ndarray
    ray_length: float
    noise_std: float = 0.0


def sample_points(x: float, y: float, yaw: float,
                  reading: GradientSample) -> tuple[np.ndarray, np.ndarray]:
    """The finite readings of one sample with their positions.

    Returns:
        points (P, 2) m in the map frame (the centre first, then the ray ends) and
        values (P,) concentration; NaN readings are left out.
    """
    ang = yaw + np.asarray(reading.ray_angles, dtype=float)
    ends = np.stack([x + reading.ray_length * np.cos(ang),
                     y + reading.ray_length * np.sin(ang)], axis=1)
    pts = np.vstack([[x, y], ends])
    vals = np.concatenate([[reading.center], np.asarray(reading.rays, dtype=float)])
    ok = np.isfinite(vals) & np.all(np.isfinite(pts), axis=1)
    return pts[ok], vals[ok]


class PeakFit(NamedTuple):
    """A local quadratic model of the field around ``origin``.

    Attributes:
        origin: (2,) m, the look position (mean of the centre positions).
        value: fitted concentration at the origin.
        gradient: (2,) concentration per m at the origin.
        hessian: (2, 2) concentration per m².
        peak: (2,) m, the maximum of the model, or None if H is not negative definite.
        peak_value: the model's value at ``peak`` (``value`` when there is none).
        residual_std: std of the residuals (concentration units).
        n: number of samples.
        max_observed: largest sample value.
        center_mean: mean of the centre readings (NaN if none).
        radius: m, the largest sample distance from the origin (the fitted disk).
    """

    origin: np.ndarray
    value: float
    gradient: np.ndarray
    hessian: np.ndarray
    peak: np.ndarray | None
    peak_value: float
    residual_std: float
    n: int
    max_observed: float
    center_mean: float
    radius: float


def fit_quadratic(points: np.ndarray, values: np.ndarray, origin: np.ndarray,
                  center_mean: float = math.nan, log: bool = False,
                  noise_std: float = 0.0) -> PeakFit | None:
    """Least-squares quadratic ``a + gᵀd + ½ dᵀHd`` through (points (N, 2), values (N,)).

    With ``log`` the quadratic is fitted to log(value) instead (exact for a Gaussian
    plume, close to the peak for the others), on the samples above a tenth of the
    largest one and above 3 × ``noise_std``, each weighted by value² (the variance
    of log c is about noise² / c²); ``value``, ``gradient`` and ``hessian`` then
    describe log c, ``peak_value`` is back in concentration units. Returns None
    with fewer than 6 (usable) samples or a rank-deficient design (e.g. all on a line).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    c = np.asarray(values, dtype=float).ravel()
    o = np.asarray(origin, dtype=float)
    if c.size < 6:
        return None
    c_max = float(c.max())
    w = np.ones(c.size)
    y = c
    if log:
        keep = c >= max(0.1 * c_max, 3.0 * noise_std, 1e-12)
        pts, c = pts[keep], c[keep]
        if c.size < 6:
            return None
        y, w = np.log(c), c / c.max()
    d = pts - o
    scale = max(float(np.max(np.hypot(d[:, 0], d[:, 1]))), 1e-6)
    u = d / scale  # conditioning: fit in units of the disk radius
    A = np.column_stack([np.ones(c.size), u[:, 0], u[:, 1], u[:, 0] ** 2, u[:, 0] * u[:, 1],
                         u[:, 1] ** 2])
    coef, _, rank, _ = np.linalg.lstsq(A * w[:, None], y * w, rcond=None)
    if rank < 6:
        return None
    resid = c - (np.exp(A @ coef) if log else A @ coef)
    g = coef[1:3] / scale
    H = np.array([[2.0 * coef[3], coef[4]], [coef[4], 2.0 * coef[5]]]) / scale ** 2
    peak, peak_value = None, float(coef[0])
    if np.all(np.linalg.eigvalsh(H) < 0.0):
        step = -np.linalg.solve(H, g)
        peak = o + step
        peak_value = float(coef[0] + 0.5 * g @ step)
    if log:
        peak_value = float(np.exp(peak_value))
    dof = max(c.size - 6, 1)
    return PeakFit(o, float(coef[0]), g, H, peak, peak_value,
                   float(math.sqrt(float(resid @ resid) / dof)), int(c.size), c_max,
                   float(center_mean), scale)


class Look:
    """The samples of one look, accumulated tick by tick.

    The look's own readings (turning in place) are added with :meth:`add`; readings
    taken on the way in (the last seconds of the approach) with :meth:`seed`. The
    fit uses every sample within ``radius_factor`` ray lengths of the look position
    (the mean robot position during the look).
    """

    def __init__(self, radius_factor: float = 1.5, log_peak: bool = True) -> None:
        self.radius_factor = float(radius_factor)
        self.log_peak = log_peak
        self.ray_length = 0.0
        self._pts: list[np.ndarray] = []
        self._vals: list[np.ndarray] = []
        self._centres: list[tuple[float, float, float]] = []  # x, y, centre reading
        self.noise_std = 0.0
        self.ticks = 0

    def _noise(self, reading: GradientSample) -> None:
        self.ray_length = max(self.ray_length, float(reading.ray_length))
        if math.isfinite(reading.noise_std) and reading.noise_std > 0:
            self.noise_std = max(self.noise_std, float(reading.noise_std))

    def seed(self, x: float, y: float, yaw: float, reading: GradientSample) -> None:
        """Account a reading taken before the look (at pose x m, y m, yaw rad)."""
        pts, vals = sample_points(x, y, yaw, reading)
        self._pts.append(pts)
        self._vals.append(vals)
        self._noise(reading)

    def add(self, x: float, y: float, yaw: float, reading: GradientSample | None) -> None:
        """Account one tick of the look with its reading at pose (x m, y m, yaw rad);
        None = no reading this tick."""
        self.ticks += 1
        if reading is None:
            return
        self.seed(x, y, yaw, reading)
        self._centres.append((x, y, float(reading.center)))

    @property
    def readings(self) -> int:
        """Readings of the look itself (ticks with a reading)."""
        return len(self._centres)

    def fit(self) -> PeakFit | None:
        """The quadratic fit of the samples near the look position (None: too few or
        degenerate)."""
        if not self._centres:
            return None
        cen = np.asarray(self._centres)
        origin = cen[:, :2].mean(axis=0)
        cv = cen[:, 2][np.isfinite(cen[:, 2])]
        pts, vals = np.vstack(self._pts), np.concatenate(self._vals)
        radius = self.radius_factor * self.ray_length
        near = np.hypot(pts[:, 0] - origin[0], pts[:, 1] - origin[1]) <= radius + 1e-9
        centre = float(cv.mean()) if cv.size else math.nan
        fit = fit_quadratic(pts[near], vals[near], origin, centre)
        if fit is None or not self.log_peak:
            return fit
        lg = fit_quadratic(pts[near], vals[near], origin, centre, log=True,
                           noise_std=self.noise_std)
        if lg is None or lg.peak is None:
            return fit
        # the peak of log c: exact for a Gaussian plume, and the top samples weigh most
        return fit._replace(peak=lg.peak, peak_value=lg.peak_value)


class VerdictKind(str, Enum):
    """What :func:`judge` decided."""

    CONFIRM = "confirm"
    REJECT = "reject"
    REFINE = "refine"


class Verdict(NamedTuple):
    """A decision of :func:`judge`: confirm at / refine to (x, y), or reject; ``level`` is
    the concentration the decision rests on, ``reason`` says why (for logs and
    ``SourceReport.reason``)."""

    kind: VerdictKind
    x: float
    y: float
    reason: str
    level: float = math.nan


class VerifyParams(NamedTuple):
    """Thresholds of :func:`judge` (AgentConfig ``verify_*``; see the module docstring)."""

    min_ratio: float = 0.5
    snr: float = 5.0
    settle: float = 0.6
    max_looks: int = 4
    search_radius: float = 3.0
    confirm_radius: float = 1.0


def threshold(report_concentration: float, noise_std: float, p: VerifyParams) -> float:
    """The level a peak must reach: ``max(min_ratio × reported, snr × noise)``."""
    rep = report_concentration if math.isfinite(report_concentration) else 0.0
    return max(p.min_ratio * max(rep, 0.0), p.snr * max(noise_std, 0.0))


def judge(fit: PeakFit | None, report_xy: tuple[float, float], report_concentration: float,
          noise_std: float, looks_done: int, confirmed: Sequence[tuple[float, float]],
          p: VerifyParams) -> Verdict:
    """Decide after a look (see the module docstring).

    Args:
        fit: the look's :class:`PeakFit` (None: no usable readings).
        report_xy: m, the reported position.
        report_concentration: what the reporter measured (0/NaN: unknown).
        noise_std: the sensor's noise std (0: use the fit's residual std).
        looks_done: looks taken for this target, this one included.
        confirmed: m, positions of the sources confirmed before.
        p: thresholds.
    """
    rx, ry = report_xy
    if fit is None:
        return Verdict(VerdictKind.REJECT, rx, ry, "no usable gradient readings during the look")
    sigma = noise_std if noise_std > 0 else fit.residual_std
    thr = threshold(report_concentration, sigma, p)
    if fit.max_observed < thr:
        return Verdict(VerdictKind.REJECT, rx, ry,
                       f"field too weak: strongest reading {fit.max_observed:.3f} < "
                       f"{thr:.3f} (report {report_concentration:.3f}, noise {sigma:.3f})",
                       fit.max_observed)
    o = fit.origin
    last = looks_done >= p.max_looks
    if fit.peak is not None and math.dist(fit.peak, o) <= fit.radius:
        cand = fit.peak
        if math.dist(cand, o) > p.settle and not last:
            return _refine(cand, report_xy, p, "peak estimate off the look position")
        level = min(fit.peak_value, fit.max_observed)
        return _candidate(cand, level, thr, report_xy, confirmed, p)
    if _centre_is_local_max(fit, sigma):
        return _candidate(o, fit.center_mean, thr, report_xy, confirmed, p)
    if fit.peak is not None:
        direction = (fit.peak - o) / math.dist(fit.peak, o)
    else:
        gn = float(np.hypot(*fit.gradient))
        if gn * fit.radius < sigma:
            return Verdict(VerdictKind.REJECT, rx, ry,
                           f"no peak and no gradient at ({o[0]:.2f}, {o[1]:.2f})", fit.value)
        direction = fit.gradient / gn
    if last:
        return Verdict(VerdictKind.REJECT, rx, ry,
                       f"no peak found after {looks_done} looks (the field still rises towards "
                       f"{_deg(direction):.0f} deg)", fit.max_observed)
    return _refine(o + fit.radius * direction, report_xy, p, "field rises beyond the look")


def _deg(v: np.ndarray) -> float:
    return math.degrees(math.atan2(float(v[1]), float(v[0])))


def _centre_is_local_max(fit: PeakFit, sigma: float) -> bool:
    """The centre readings are at least the model everywhere on the fitted disk's rim."""
    if not math.isfinite(fit.center_mean):
        return False
    ang = np.linspace(0.0, 2.0 * math.pi, 16, endpoint=False)
    d = fit.radius * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    rim = fit.value + d @ fit.gradient + 0.5 * np.einsum("ni,ij,nj->n", d, fit.hessian, d)
    return bool(fit.center_mean + 2.0 * sigma >= rim.max())


def _refine(xy: np.ndarray, report_xy: tuple[float, float], p: VerifyParams,
            why: str) -> Verdict:
    x, y = float(xy[0]), float(xy[1])
    if math.dist((x, y), report_xy) > p.search_radius:
        return Verdict(VerdictKind.REJECT, *report_xy,
                       f"no peak within {p.search_radius:.1f} m of the report (the field "
                       f"rises towards ({x:.2f}, {y:.2f}))")
    return Verdict(VerdictKind.REFINE, x, y, why)


def _candidate(xy: np.ndarray, level: float, thr: float, report_xy: tuple[float, float],
               confirmed: Sequence[tuple[float, float]], p: VerifyParams) -> Verdict:
    x, y = float(xy[0]), float(xy[1])
    rx, ry = report_xy
    if math.dist((x, y), report_xy) > p.search_radius:
        return Verdict(VerdictKind.REJECT, rx, ry,
                       f"the peak at ({x:.2f}, {y:.2f}) is more than {p.search_radius:.1f} m "
                       "from the report", level)
    if not level >= thr:
        return Verdict(VerdictKind.REJECT, rx, ry,
                       f"peak at ({x:.2f}, {y:.2f}) reads {level:.3f} < {thr:.3f}", level)
    for cx, cy in confirmed:
        if math.dist((x, y), (cx, cy)) <= p.confirm_radius:
            return Verdict(VerdictKind.REJECT, rx, ry,
                           f"the peak at ({x:.2f}, {y:.2f}) is the source confirmed at "
                           f"({cx:.2f}, {cy:.2f})", level)
    return Verdict(VerdictKind.CONFIRM, x, y,
                   f"peak {level:.3f} at ({x:.2f}, {y:.2f}), "
                   f"{math.dist((x, y), report_xy):.2f} m from the report", level)
