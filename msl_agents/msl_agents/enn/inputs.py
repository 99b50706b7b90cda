"""Input specs of the ENN: what a robot's network sees (pure numpy, no rclpy).

An *input spec* is a named, versioned list of features computed from one
robot's own observation only (its gradient rays and centre reading, its pose
*estimate*, its copy of the coverage map, the known obstacle map and the
source reports/confirmations seen on the topics). A policy file records the
spec (name and version) it was trained with; :func:`get_spec` refuses a
version it does not implement, so an old policy never silently gets new inputs.

Concentration scaling (every spec). A reading ``c`` (intensity units) maps to
``s(c) = clip(log10(c / c_lo) / log10(c_hi / c_lo), 0, 1)`` with
``c_lo = max(3·noise_std, 0.01)`` and ``c_hi = 1.0``: log-compressed so that
a faint plume far from its source and the steep top near it both give
usable differences between rays (the network's weights are bounded by 1, so
it cannot amplify a raw 0.01 difference); everything below three noise
standard deviations reads 0, the strongest sources read ~1. A ray whose end
point is an obstacle or off the map reads **-1** (§5.4.1).

Specs:

``thesis5`` (version 1): the thesis's 5 inputs (§5.4, §6.2): ``s(c_k)`` of the
five rays, -1 for obstacles. 162 weights.

``frontier`` (version 1): 22 inputs, so that an agent can prefer unvisited
ground, leave a found source and get unstuck:

=====  ===================================================================
0–4    the five rays as in ``thesis5``
5      the centre reading ``s(c_0)`` (0 when the sensor gives no value)
6–10   ray minus centre, ``clip(4·(s(c_k) − s(c_0)), −1, 1)``, 0 for an
       obstacle ray: which way the concentration rises
11–15  the coverage copy 2 × ray_length along each ray: +1 unvisited,
       0 visited, −1 obstacle or off the map
16–17  sin, cos of the bearing (relative to the heading) of the first step
       of a shortest grid path to the nearest unvisited cell of the coverage
       copy (8-connected, no corner cutting; breadth-first over at most
       ``frontier_range`` = 30 cells); 0, 0 when there is none in range
18     distance along that path: ``2·tanh(d / 5 m) − 1`` (−1 at the
       frontier, → 1 far away or none)
19     closeness of the nearest known (reported or confirmed) source,
       ``exp(−d / 1.5 m)`` (0 when none)
20     its bearing: sin(bearing) × feature 19 (turn away from it)
21     progress: distance moved since the previous reading over the
       largest possible step (thrust 2 · dt), mapped to [−1, 1] (−1: stuck)
=====  ===================================================================

The frontier field (16–18) is recomputed on readings whose tick index
``round(t / dt)`` is a multiple of ``frontier_period`` = 10 (stamp-based, so a
node and the training loop recompute on the same ticks) and read at the
robot's current cell in between.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "INPUT_SPECS",
    "FeatureExtractor",
    "FrontierField",
    "InputSpec",
    "conc_scale",
    "get_spec",
]

C_HI = 1.0
C_LO_MIN = 0.01
DIFF_GAIN = 4.0
KNOWN_SCALE_M = 1.5
FRONTIER_SCALE_M = 5.0
UNVISITED, VISITED, OBSTACLE = -1, 0, 100


@dataclass(frozen=True)
class InputSpec:
    """A named, versioned list of input features."""

    name: str
    version: int
    features: tuple[str, ...]
    description: str

    @property
    def n_inputs(self) -> int:
        """Number of network inputs F."""
        return len(self.features)


_RAYS = tuple(f"ray{k}" for k in range(5))
INPUT_SPECS: dict[str, InputSpec] = {
    "thesis5": InputSpec(
        "thesis5", 1, _RAYS, "the thesis's five gradient rays, log-scaled, obstacle = -1"
    ),
    "frontier": InputSpec(
        "frontier",
        1,
        (*_RAYS, "centre", *(f"diff{k}" for k in range(5)), *(f"cov{k}" for k in range(5)),
         "frontier_sin", "frontier_cos", "frontier_dist", "known_close", "known_side",
         "progress"),
        "rays, centre, ray-centre differences, coverage look-ahead, frontier bearing and "
        "distance, nearest known source, progress",
    ),
}


def get_spec(name: str, version: int | None = None) -> InputSpec:
    """The spec ``name``; raises KeyError for an unknown name or version."""
    if name not in INPUT_SPECS:
        raise KeyError(f"unknown input spec {name!r}; known: {', '.join(INPUT_SPECS)}")
    spec = INPUT_SPECS[name]
    if version is not None and int(version) != spec.version:
        raise KeyError(f"input spec {name!r} version {version} is not implemented "
                       f"(this build has version {spec.version})")
    return spec


def conc_scale(c: np.ndarray, noise_std: float) -> np.ndarray:
    """Log-scaled concentration in [0, 1] (module doc); NaN stays NaN."""
    lo = max(3.0 * float(noise_std), C_LO_MIN)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.log10(np.maximum(c, lo) / lo) / math.log10(C_HI / lo)
    # minimum/maximum == clip here (s >= +0 or NaN) at a tenth of np.clip's call cost
    return np.where(np.isnan(c), np.nan, np.minimum(np.maximum(s, 0.0), 1.0))


# 8 neighbour offsets (dc, dr) and their unit vectors
_NB = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1]])
_NB_UNIT = _NB / np.linalg.norm(_NB, axis=1, keepdims=True)
_BIG = np.int16(np.iinfo(np.int16).max)


class FrontierField:
    """Breadth-first grid distance (cells) to the nearest unvisited cell, for many maps.

    8-connected, unit cost per step, diagonal steps only when both side cells
    are free (no corner cutting), obstacles never entered.

    ``free`` is one known map ``(rows, cols)`` shared by every searched map, or
    ``(M, rows_p, cols_p)`` padded maps (padded cells are obstacles, ``shapes`` (M, 2)
    their ``(rows, cols)`` before padding): then :meth:`distance` and
    :meth:`direction` take ``maps``, the map of each searched map / robot.
    """

    def __init__(self, free: np.ndarray, max_range: int = 40,
                 shapes: np.ndarray | None = None) -> None:
        self.free = np.asarray(free, dtype=bool)
        self.multi = self.free.ndim == 3
        f = self.free if self.multi else self.free[None]
        self.rows, self.cols = f.shape[1:]
        self.shapes = (np.asarray(shapes, dtype=np.int64) if shapes is not None
                       else np.tile(np.array(f.shape[1:], dtype=np.int64), (f.shape[0], 1)))
        self.max_range = int(max_range)
        pad = np.pad(f, ((0, 0), (1, 1), (1, 1)), constant_values=False)
        # ok[k][(m,) r, c]: the step from cell (c - dc, r - dr) to (c, r) is allowed
        # (geometry only)
        steps = []
        for dc, dr in _NB:
            src = pad[:, 1 - dr : 1 - dr + self.rows, 1 - dc : 1 - dc + self.cols]
            ok = f & src
            if dc and dr:
                side1 = pad[:, 1 - dr : 1 - dr + self.rows, 1 : 1 + self.cols]  # (c, r - dr)
                side2 = pad[:, 1 : 1 + self.rows, 1 - dc : 1 - dc + self.cols]  # (c - dc, r)
                ok = ok & side1 & side2
            steps.append(ok)
        self._step_ok_m = np.stack(steps, axis=1)  # (M, 8, rows, cols)
        self._step_ok = [o[0] for o in steps]
        self._step_ok_all = self._step_ok_m[0]  # (8, rows, cols)
        self._nb_dc = np.array([dc for dc, _ in _NB])[None, :]  # (1, 8)
        self._nb_dr = np.array([dr for _, dr in _NB])[None, :]
        self._nb_k = np.arange(len(_NB))[None, :]

    def distance(self, unvisited: np.ndarray, cells: np.ndarray | None = None,
                 maps: np.ndarray | None = None) -> np.ndarray:
        """``(B, rows, cols)`` int16 distance in cells (``_BIG`` = none within range).

        Args:
            unvisited: ``(B, rows, cols)`` bool, the cells to reach.
            cells: optional ``(B, N, 2)`` int (col, row) of the robots: the
                search stops one ring after every robot's cell is reached.
            maps: ``(B,)`` int, the known map of each of the B maps (multi-map only).
        """
        if self.multi:
            if maps is None:
                raise ValueError("a multi-map FrontierField needs the maps of the batch")
            maps = np.asarray(maps, dtype=np.int64)
            ok_cur: np.ndarray | None = self._step_ok_m[maps]  # (B, 8, rows, cols)
            free = self.free[maps]
            lim_c = self.shapes[maps, 1][:, None] - 1
            lim_r = self.shapes[maps, 0][:, None] - 1
        else:
            ok_cur, free = None, self.free
            lim_c, lim_r = self.cols - 1, self.rows - 1
        reached_all = np.asarray(unvisited, dtype=bool) & free
        dist = np.where(reached_all, np.int16(0), _BIG).astype(np.int16)
        b = reached_all.shape[0]
        # maps still growing; a map drops out one ring after all its robots' cells are
        # reached (or when it stops growing), so the work shrinks as maps finish
        idx = np.arange(b)
        reached = reached_all
        extra = np.ones(b, dtype=np.int64)
        if cells is not None:
            cc = np.clip(cells[..., 0], 0, lim_c)
            rr = np.clip(cells[..., 1], 0, lim_r)
        for k in range(1, self.max_range + 1):
            g = reached.copy()
            for j, ((dc, dr), ok) in enumerate(zip(_NB, self._step_ok, strict=True)):
                # g[r, c] |= reached[r - dr, c - dc] & ok[r, c]
                r0, r1 = max(dr, 0), self.rows + min(dr, 0)
                c0, c1 = max(dc, 0), self.cols + min(dc, 0)
                okk = ok[r0:r1, c0:c1] if ok_cur is None else ok_cur[:, j, r0:r1, c0:c1]
                g[:, r0:r1, c0:c1] |= reached[:, r0 - dr : r1 - dr, c0 - dc : c1 - dc] & okk
            new = g & ~reached
            grew = new.any(axis=(1, 2))
            if idx.size == b:  # every map still growing: write in place (no gather/scatter)
                dist[new] = k
            else:
                sub = dist[idx]
                sub[new] = k
                dist[idx] = sub
            keep = grew
            if cells is not None:
                done = g[np.arange(idx.size)[:, None], rr[idx], cc[idx]].all(axis=1)
                extra[idx[done]] -= 1
                keep = keep & ~(done & (extra[idx] < 0))
            if not keep.any():
                break
            idx = idx[keep]
            reached = g[keep]
            if ok_cur is not None:
                ok_cur = ok_cur[keep]
        return dist

    def direction(
        self, dist: np.ndarray, cells: np.ndarray, which: np.ndarray,
        maps: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Unit map-frame direction ``(N, 2)`` of the first step towards the nearest
        unvisited cell and the distance in cells ``(N,)`` (inf: none), for robots in
        ``cells`` (N, 2) (col, row) reading map ``which`` (N,) of ``dist``; ``maps`` (N,)
        the known map of each robot (multi-map only)."""
        if self.multi:
            if maps is None:
                raise ValueError("a multi-map FrontierField needs the maps of the robots")
            maps = np.asarray(maps, dtype=np.int64)
            c = np.minimum(np.maximum(cells[:, 0], 0), self.shapes[maps, 1] - 1)
            r = np.minimum(np.maximum(cells[:, 1], 0), self.shapes[maps, 0] - 1)
        else:
            c = np.minimum(np.maximum(cells[:, 0], 0), self.cols - 1)  # ints: == np.clip
            r = np.minimum(np.maximum(cells[:, 1], 0), self.rows - 1)
        own = dist[which, r, c].astype(float)
        # the 8 neighbours of every robot at once, (N, 8)
        cc, rr = c[:, None] + self._nb_dc, r[:, None] + self._nb_dr
        inside = (cc >= 0) & (cc < self.cols) & (rr >= 0) & (rr < self.rows)
        cci, rri = np.where(inside, cc, 0), np.where(inside, rr, 0)
        if self.multi:
            ok = inside & self._step_ok_m[maps[:, None], self._nb_k, rri, cci]
        else:
            ok = inside & self._step_ok_all[self._nb_k, rri, cci]
        nb = np.where(ok, dist[np.asarray(which)[:, None], rri, cci], np.inf)
        nb[nb >= _BIG] = np.inf
        own[own >= _BIG] = np.inf
        best = nb.min(axis=1)
        use = np.isfinite(best) & ((best < own) | (own == 0))
        sel = (nb == best[:, None]) & use[:, None]
        vec = sel.astype(float) @ _NB_UNIT
        norm = np.linalg.norm(vec, axis=1)
        good = norm > 1e-9
        vec = np.where(good[:, None], vec / np.where(good, norm, 1.0)[:, None], 0.0)
        d = np.where(np.isfinite(own), own, np.inf)
        return vec, d


class FeatureExtractor:
    """Computes a spec's inputs ``(W, R, F)`` from batched observations (see module doc).

    Args:
        spec: the input spec.
        free: ``(rows, cols)`` bool free cells of the known map.
        resolution: m per cell; origin: (x, y) m of cell (0, 0)'s lower-left corner.
        ray_angles: ``(K,)`` rad; ray_length: m; noise_std: concentration units.
        max_step: m, thrust 2 · dt (the largest possible move per tick).
        dt: s per tick (for the stamp-based frontier schedule).
        frontier_period: ticks between frontier-field updates.
        frontier_range: cells the frontier search looks.
        world_map: with per-world maps, ``free`` is ``(M, rows_p, cols_p)`` (the padded
            maps, :class:`msl_agents.search.maps.MapStack`) and ``world_map`` (W,) the map
            of each world; coverage copies are then padded alike (padded cells 100).
        shapes: ``(M, 2)`` the maps' ``(rows, cols)`` before padding (with ``world_map``).
    """

    def __init__(
        self,
        spec: InputSpec,
        free: np.ndarray,
        resolution: float,
        ray_angles: np.ndarray,
        ray_length: float,
        noise_std: float,
        max_step: float,
        dt: float,
        origin: tuple[float, float] = (0.0, 0.0),
        frontier_period: int = 10,
        frontier_range: int = 30,
        world_map: np.ndarray | None = None,
        shapes: np.ndarray | None = None,
    ) -> None:
        self.spec = spec
        self.free = np.asarray(free, dtype=bool)
        self.res = float(resolution)
        self.origin = np.asarray(origin, dtype=float)
        self.angles = np.asarray(ray_angles, dtype=float)
        self.ray_length = float(ray_length)
        self.noise_std = float(noise_std)
        self.max_step = float(max_step)
        self.dt = float(dt)
        self.period = int(frontier_period)
        if (self.free.ndim == 3) != (world_map is not None):
            raise ValueError("per-world maps need free (M, rows, cols) and world_map (W,)")
        self.world_map = None if world_map is None else np.asarray(world_map, dtype=np.int64)
        self.field = (FrontierField(self.free, frontier_range, shapes)
                      if spec.name == "frontier" else None)
        self._dist: np.ndarray | None = None
        self._prev_xy: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the frontier field and the previous poses (a new mission)."""
        self._dist = None
        self._prev_xy = None

    def _cells(self, xy: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            cr = np.floor((xy - self.origin) / self.res)
        cr = np.where(np.isfinite(cr), cr, -1.0)  # == nan_to_num(nan=posinf=neginf=-1)
        return cr.astype(np.int64)

    def __call__(
        self,
        t: float,
        pose: np.ndarray,
        rays: np.ndarray,
        ray_obstacle: np.ndarray,
        center: np.ndarray,
        coverage: np.ndarray | None = None,
        known_sources: np.ndarray | None = None,
    ) -> np.ndarray:
        """Inputs ``(W, R, F)``.

        Args:
            t: s, stamp of the readings.
            pose: ``(W, R, 3)`` pose estimates.
            rays: ``(W, R, 5)`` concentrations (NaN: obstacle / no value).
            ray_obstacle: ``(W, R, 5)`` bool.
            center: ``(W, R)`` centre readings.
            coverage: ``(W, Rc, rows, cols)`` int8 coverage copies, Rc = R or 1
                (one map shared by the team); needed by ``frontier``.
            known_sources: ``(W, M, 2)`` m, NaN-padded; needed by ``frontier``.
        """
        s = conc_scale(rays, self.noise_std)
        ray_in = np.where(ray_obstacle | np.isnan(s), -1.0, s)
        if self.spec.name == "thesis5":
            return ray_in
        w, r = pose.shape[:2]
        s0 = conc_scale(center, self.noise_std)
        s0 = np.where(np.isnan(s0), 0.0, s0)
        diff = np.where(ray_in < 0, 0.0,
                        np.minimum(np.maximum(DIFF_GAIN * (s - s0[..., None]), -1.0), 1.0))
        diff = np.where(np.isnan(diff), 0.0, diff)  # clipped to [-1, 1]: only NaN to fix
        xy, yaw = pose[..., :2], pose[..., 2]
        assert coverage is not None and known_sources is not None
        rc = coverage.shape[1]
        # coverage look-ahead
        ang = yaw[..., None] + self.angles
        cs = np.empty((*ang.shape, 2))  # (W, R, K, 2) ray directions (filled, not stacked)
        cs[..., 0], cs[..., 1] = np.cos(ang), np.sin(ang)
        far = xy[..., None, :] + 2.0 * self.ray_length * cs
        cr = self._cells(far)  # (W, R, K, 2)
        rows, cols = self.free.shape[-2:]
        inside = (cr[..., 0] >= 0) & (cr[..., 0] < cols) & (cr[..., 1] >= 0) & (cr[..., 1] < rows)
        ci, ri = np.where(inside, cr[..., 0], 0), np.where(inside, cr[..., 1], 0)
        wi = np.arange(w)[:, None, None]
        rci = (np.arange(r)[None, :, None] if rc == r else np.zeros((1, 1, 1), int))
        val = coverage[wi, rci, ri, ci]
        cov_in = np.where(~inside | (val == OBSTACLE), -1.0, np.where(val == UNVISITED, 1.0, 0.0))
        # frontier field
        cells = self._cells(xy)  # (W, R, 2)
        tick = round(t / self.dt)
        if self._dist is None or self._dist.shape[0] != w * rc or tick % self.period == 0:
            unv = (coverage == UNVISITED).reshape(w * rc, rows, cols)
            cl = cells.reshape(w * rc, -1, 2) if rc == r else cells
            self._dist = self.field.distance(
                unv, cl, None if self.world_map is None else np.repeat(self.world_map, rc))
        which = (np.arange(w)[:, None] * rc + (np.arange(r)[None, :] if rc == r else 0))
        which = np.broadcast_to(which, (w, r)).reshape(-1)
        vec, d = self.field.direction(
            self._dist, cells.reshape(-1, 2), which,
            None if self.world_map is None else np.repeat(self.world_map, r))
        vec = vec.reshape(w, r, 2)
        d = d.reshape(w, r) * self.res
        rel = np.arctan2(vec[..., 1], vec[..., 0]) - yaw
        has = np.linalg.norm(vec, axis=-1) > 0
        f_sin = np.where(has, np.sin(rel), 0.0)
        f_cos = np.where(has, np.cos(rel), 0.0)
        f_dist = np.where(np.isfinite(d), 2.0 * np.tanh(d / FRONTIER_SCALE_M) - 1.0, 1.0)
        # nearest known source
        ks = np.asarray(known_sources, dtype=float)
        if ks.shape[1]:
            dxy = ks[:, None, :, :] - xy[:, :, None, :]  # (W, R, M, 2)
            dk = np.hypot(dxy[..., 0], dxy[..., 1])
            dk = np.where(np.isnan(dk), np.inf, dk)
            j = np.argmin(dk, axis=2)
            dmin = np.take_along_axis(dk, j[..., None], 2)[..., 0]
            near = np.take_along_axis(dxy, j[..., None, None], 2)[..., 0, :]
            close = np.where(np.isfinite(dmin), np.exp(-dmin / KNOWN_SCALE_M), 0.0)
            side = np.sin(np.arctan2(near[..., 1], near[..., 0]) - yaw)
            side = np.where(np.isfinite(dmin), side * close, 0.0)
        else:
            close = side = np.zeros((w, r))
        # progress
        if self._prev_xy is None or self._prev_xy.shape != xy.shape:
            prog = np.ones((w, r))
        else:
            step = np.hypot(*(xy - self._prev_xy).transpose(2, 0, 1))
            # min/max == np.clip here (step >= +0), without its call overhead
            prog = 2.0 * np.minimum(np.maximum(np.nan_to_num(step) / self.max_step, 0.0),
                                    1.0) - 1.0
        self._prev_xy = xy.copy()
        # the feature vector, filled in place (== concatenate of the parts, fewer calls)
        k, kc = ray_in.shape[-1], cov_in.shape[-1]
        out = np.empty((w, r, 2 * k + 1 + kc + 6))
        out[..., :k] = ray_in
        out[..., k] = s0
        out[..., k + 1: 2 * k + 1] = diff
        o = 2 * k + 1 + kc
        out[..., 2 * k + 1: o] = cov_in
        for i, f in enumerate((f_sin, f_cos, f_dist, close, side, prog)):
            out[..., o + i] = f
        return out
