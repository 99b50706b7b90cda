"""Steering and sensing helpers shared by the search baselines (pure numpy, batched (W, R)).

Everything here is vectorised over ``W`` worlds and ``R`` robots; angles in
rad, lengths in m, speeds in m/s. Nothing draws random numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from msl_agents.search.base import RaySpec, RobotLimits, SearchEnv
from msl_agents.search.maps import MapStack
from msl_runtime.geometry import wrap_angle
from msl_runtime.grid import GridMap

#: Above this heading error (rad) a robot turns on the spot instead of driving.
TURN_IN_PLACE = 1.0
#: Yaw-rate gain, (rad/s) per rad of heading error.
HEADING_GAIN = 3.0


def heading_command(yaw: np.ndarray, heading: np.ndarray, speed: np.ndarray | float,
                    limits: RobotLimits) -> np.ndarray:
    """(W, R, 2) command turning ``yaw`` (W, R) towards ``heading`` (W, R) at ``speed``.

    ω = HEADING_GAIN · error within ±max_omega; v = speed · cos(error), 0 when
    the error exceeds TURN_IN_PLACE (turn first). NaN headings give (0, 0).
    """
    err = np.mod(heading - yaw + math.pi, 2.0 * math.pi) - math.pi  # NaN stays NaN
    out = np.empty((*np.shape(err), 2))
    m = limits.max_omega
    out[..., 1] = np.minimum(np.maximum(HEADING_GAIN * err, -m), m)
    out[..., 0] = np.where(np.abs(err) > TURN_IN_PLACE, 0.0, speed * np.cos(err))
    bad = np.isnan(err)
    if np.count_nonzero(bad):
        out[bad] = 0.0
    return out


def goto_command(pose: np.ndarray, target: np.ndarray, speed: np.ndarray | float,
                 limits: RobotLimits, slow_radius: float = 0.5) -> np.ndarray:
    """(W, R, 2) command driving ``pose`` (W, R, 3) towards ``target`` (W, R, 2) m.

    Slows down linearly within ``slow_radius`` of the target; NaN targets stop.
    """
    d = target - pose[..., :2]
    dist = np.hypot(d[..., 0], d[..., 1])
    heading = np.arctan2(d[..., 1], d[..., 0])  # NaN where the target is NaN
    sp = np.asarray(speed) * np.minimum(dist / slow_radius, 1.0)
    return heading_command(pose[..., 2], heading, sp, limits)


class MapAvoider:
    """Bends desired headings around obstacles of the known map (the latched ``/map``).

    A heading is *clear* when the points ``probe`` m ahead along it (from the
    pose estimate) are free cells. :meth:`steer` keeps the desired heading if
    it is clear, else takes the clear candidate (offsets of 30° steps) closest
    to it, else turns around. The ray fan only samples its end points (a ray
    can end beyond a thin wall), so the map is the reliable check.

    ``grid`` is one map shared by every world, or per-world maps
    (``SearchEnv.grid`` as a tuple, or a :class:`~msl_agents.search.maps.MapStack`):
    then the leading axis of the arrays passed to :meth:`clear` / :meth:`steer` is
    the world (W), or ``worlds`` gives the world of each leading entry.
    """

    OFFSETS = np.radians([0, 30, -30, 60, -60, 90, -90, 120, -120, 150, -150, 180])

    def __init__(self, grid: GridMap | Sequence[GridMap] | MapStack,
                 probe: tuple[float, ...] = (0.3, 0.6, 0.9)) -> None:
        from scipy.ndimage import distance_transform_edt

        stack = grid if isinstance(grid, MapStack) else (
            None if isinstance(grid, GridMap) else MapStack(grid))
        if stack is not None and stack.single:
            grid, stack = stack.maps[0], None
        # (M, rows, cols) obstacles: the one map, or the padded maps of the stack
        if stack is None:
            g = np.asarray(grid.grid, dtype=bool)[None]
            self.ox, self.oy = grid.origin_x, grid.origin_y
            self.res = grid.resolution
        else:
            g = ~stack.free
            self.ox, self.oy = stack.origin
            self.res = stack.resolution
        free = np.pad(~g, ((0, 0), (1, 1), (1, 1)), constant_values=False)
        self.free = free[0] if stack is None else free  # (rows + 2, cols + 2) or (M, ...)
        self.probe = np.asarray(probe, dtype=float)
        # cells from which no probe can reach an obstacle (or the map edge): the distance
        # from the cell centre to the nearest obstacle cell centre exceeds half a cell
        # diagonal (robot anywhere in its cell) + the longest probe + half a cell diagonal
        reach = (math.sqrt(2.0) * self.res + self.probe.max()) / self.res
        edt = np.stack([distance_transform_edt(f)[1:-1, 1:-1] for f in free])
        self.open = np.pad(edt > reach, ((0, 0), (1, 1), (1, 1)), constant_values=False).ravel()
        self.cols_p = g.shape[2] + 2
        self._o2 = np.array([self.ox, self.oy])
        self._hi2 = np.array([free.shape[2] - 1, free.shape[1] - 1])  # (col, row)
        self._free_flat = free.ravel()
        self._probe_col = self.probe[:, None]  # (P, 1)
        self._flat_w = np.array([1, self.cols_p], dtype=np.int64)  # (col, row) -> flat index
        # x - 0 and x / 1 are exact: skip them on maps at the origin with 1 m cells
        self._shift = bool(self.ox != 0.0 or self.oy != 0.0)
        self._scale = bool(self.res != 1.0)
        #: (W,) offset of each world's map in the flat masks; None for one shared map
        self._woff = None if stack is None else stack.world_map * (free.shape[1] * free.shape[2])

    @classmethod
    def from_env(cls, env: SearchEnv, probe: tuple[float, ...] = (0.3, 0.6, 0.9)) -> MapAvoider:
        """The avoider of ``env.grid`` (one map, or one per world of ``env.n_worlds``)."""
        return cls(env.grid if isinstance(env.grid, GridMap) else MapStack.from_env(env), probe)

    def _padded_flat(self, xy: np.ndarray, worlds: np.ndarray | None = None) -> np.ndarray:
        """(...) flat index into the padded masks of the cells of points ``xy`` (..., 2).
        The padded masks' border is blocked, so clamping an index into the padded map
        gives the same answer as "off the map" (also for NaN positions, whose cast
        index clamps onto the border). With per-world maps the leading axis of ``xy``
        is the world, or ``worlds`` (xy.shape[0],) names each entry's world."""
        if self._shift:
            xy = xy - self._o2
        if self._scale:
            xy = xy / self.res
        with np.errstate(invalid="ignore"):
            cr = np.floor(xy).astype(np.int64)
        cr += 1
        np.maximum(cr, 0, out=cr)  # np.clip costs ~10x more on these small arrays
        np.minimum(cr, self._hi2, out=cr)
        flat = cr @ self._flat_w
        if self._woff is not None:
            off = self._woff if worlds is None else self._woff[np.asarray(worlds)]
            flat += off.reshape(off.shape + (1,) * (flat.ndim - 1))
        return flat

    def clear(self, xy: np.ndarray, heading: np.ndarray,
              worlds: np.ndarray | None = None) -> np.ndarray:
        """(...) bool: every probe point along ``heading`` (...) from ``xy`` (..., 2) is free
        (``worlds``: see :meth:`_padded_flat`)."""
        far = self.open[self._padded_flat(xy, worlds)]
        heading = np.asarray(heading)
        if np.count_nonzero(far) == far.size:  # far.all(), cheaper on small arrays
            return np.ones(np.broadcast_shapes(far.shape, heading.shape), dtype=bool)
        h = heading[..., None]
        cs = np.empty((*h.shape, 2))  # (..., 1, 2) (cos, sin)
        cs[..., 0], cs[..., 1] = np.cos(h), np.sin(h)
        pts = xy[..., None, :] + self._probe_col * cs  # (..., P, 2)
        return self._free_flat[self._padded_flat(pts, worlds)].all(axis=-1)

    def steer(self, xy: np.ndarray, heading: np.ndarray,
              worlds: np.ndarray | None = None) -> np.ndarray:
        """(W, R) the clear heading closest to the desired ``heading`` (W, R) rad (any
        leading shape; ``worlds``: see :meth:`_padded_flat`)."""
        ok0 = self.clear(xy, heading, worlds)
        if np.count_nonzero(ok0) == ok0.size:  # all clear: the same result as below
            return wrap_angle(heading)
        cand = heading[..., None] + self.OFFSETS  # (W, R, C)
        ok = self.clear(xy[..., None, :], cand, worlds)
        first = np.argmax(ok, axis=-1)
        out = cand.reshape(-1, cand.shape[-1])[np.arange(first.size), first.ravel()].reshape(
            first.shape)
        out = np.where(ok.any(axis=-1), out, heading + math.pi)
        return wrap_angle(np.where(np.isfinite(heading), out, heading))


def gradient_estimate(rays: np.ndarray, center: np.ndarray, yaw: np.ndarray,
                      spec: RaySpec) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares concentration gradient from the ray readings.

    Fits c_k − c_0 = g · p_k over the rays with a value (p_k the ray end point
    relative to the robot, rotated into the map frame).

    Returns:
        grad: (W, R, 2) gradient in the map frame (units per m); 0 where fewer
            than two rays have a value.
        snr: (W, R) |g| divided by its standard error under the sensor noise
            (``spec.noise_std``; a floor of 1e-6 keeps it finite).
    """
    ok = np.isfinite(rays) & np.isfinite(center)[..., None]
    full = ok.all(axis=-1)
    n_full = np.count_nonzero(full)
    if n_full == full.size:  # == full.all(), without the reduce overhead
        return _gradient_all_rays(rays, center, yaw, spec)
    slow = _gradient_masked(rays, center, yaw, spec, ok)
    if n_full == 0:  # no robot takes the fast fit: skip it (the same numbers)
        return slow
    fast = _gradient_all_rays(rays, center, yaw, spec)  # every robot whose rays all read
    # per robot, never per batch: a robot's numbers must not depend on its batch-mates
    return (np.where(full[..., None], fast[0], slow[0]), np.where(full, fast[1], slow[1]))


def _gradient_masked(rays: np.ndarray, center: np.ndarray, yaw: np.ndarray, spec: RaySpec,
                     ok: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`gradient_estimate` over the rays in ``ok`` (the general least-squares fit)."""
    ang = yaw[..., None] + np.asarray(spec.angles)  # (W, R, K)
    px, py = spec.length * np.cos(ang), spec.length * np.sin(ang)
    d = np.where(ok, rays - np.where(np.isfinite(center), center, 0.0)[..., None], 0.0)
    px, py = np.where(ok, px, 0.0), np.where(ok, py, 0.0)
    a, b, c = (px * px).sum(-1), (px * py).sum(-1), (py * py).sum(-1)
    bx, by = (px * d).sum(-1), (py * d).sum(-1)
    det = a * c - b * b
    good = (np.count_nonzero(ok, axis=-1) >= 2) & (det > 1e-9 * spec.length**4)
    det = np.where(good, det, 1.0)
    gx = np.where(good, (c * bx - b * by) / det, 0.0)
    gy = np.where(good, (a * by - b * bx) / det, 0.0)
    grad = np.empty((*gx.shape, 2))
    grad[..., 0], grad[..., 1] = gx, gy
    # std of g along its own direction: sigma * sqrt(2 * u^T (P^T P)^-1 u) (centre noise too)
    norm = np.hypot(gx, gy)
    pos = norm > 0
    safe = np.where(pos, norm, 1)
    ux, uy = np.where(pos, gx / safe, 1.0), np.where(pos, gy / safe, 0.0)
    quad = np.where(good, (c * ux * ux - 2 * b * ux * uy + a * uy * uy) / det, np.inf)
    se = max(spec.noise_std, 1e-6) * np.sqrt(2.0 * quad)
    return grad, np.where(good, norm / se, 0.0)


_FIT_CACHE: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}


def _gradient_all_rays(rays: np.ndarray, center: np.ndarray, yaw: np.ndarray,
                       spec: RaySpec) -> tuple[np.ndarray, np.ndarray]:
    """:func:`gradient_estimate` when every ray has a value: the least-squares fit is a
    fixed (2, K) matrix in the body frame, rotated by the yaw afterwards."""
    key = (tuple(np.asarray(spec.angles).tolist()), spec.length)
    if key not in _FIT_CACHE:
        a = np.asarray(spec.angles)
        P = spec.length * np.stack([np.cos(a), np.sin(a)], axis=1)  # (K, 2) body frame
        inv = np.linalg.inv(P.T @ P)
        _FIT_CACHE[key] = (inv @ P.T, inv)
    fit, inv = _FIT_CACHE[key]
    d = rays - center[..., None]
    gb = d @ fit.T  # (W, R, 2) body frame
    c, s = np.cos(yaw), np.sin(yaw)
    grad = np.empty(gb.shape)
    grad[..., 0] = c * gb[..., 0] - s * gb[..., 1]
    grad[..., 1] = s * gb[..., 0] + c * gb[..., 1]
    norm = np.hypot(gb[..., 0], gb[..., 1])
    safe = np.where(norm > 0, norm, 1.0)
    ux, uy = np.where(norm > 0, gb[..., 0] / safe, 1.0), gb[..., 1] / safe
    quad = inv[0, 0] * ux * ux + 2 * inv[0, 1] * ux * uy + inv[1, 1] * uy * uy
    se = max(spec.noise_std, 1e-6) * np.sqrt(2.0 * quad)
    return grad, norm / se


def near_known(xy: np.ndarray, known: np.ndarray, radius: float) -> np.ndarray:
    """(W, R) bool: a known source (W, M, 2; NaN-padded) is within ``radius`` m of xy (W, R, 2)."""
    if known.shape[1] == 0:
        return np.zeros(xy.shape[:2], dtype=bool)
    d = np.hypot(xy[:, :, None, 0] - known[:, None, :, 0], xy[:, :, None, 1] - known[:, None, :, 1])
    return (d <= radius).any(axis=-1)  # NaN compares False


def points_at_known(xy: np.ndarray, direction: np.ndarray, known: np.ndarray,
                    radius: float, cos_limit: float = 0.7) -> np.ndarray:
    """(W, R) bool: ``direction`` (W, R, 2) points at a known source within ``radius`` m.

    Used to ignore the plume of a source that is already reported: its
    gradient points at it.
    """
    if known.shape[1] == 0:
        return np.zeros(xy.shape[:2], dtype=bool)
    rel = known[:, None, :, :] - xy[:, :, None, :]  # (W, R, M, 2)
    dist = np.hypot(rel[..., 0], rel[..., 1])
    dn = np.hypot(direction[..., 0], direction[..., 1])[..., None]
    cos = (rel[..., 0] * direction[..., None, 0] + rel[..., 1] * direction[..., None, 1]) / \
        np.maximum(dist * dn, 1e-12)
    hit = (dist <= radius) & ((cos >= cos_limit) | (dist < 1.0))
    return hit.any(axis=-1)
