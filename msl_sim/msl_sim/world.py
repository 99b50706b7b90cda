"""The static world: grid, sources and their concentration field, beacons, current.

Pure numpy/scipy, no rclpy. A :class:`World` is built once from a validated
:class:`~msl_sim.scenario.Scenario` and never changes; every simulated world of
a :class:`~msl_sim.batch.BatchSim` (and every offline loop) shares it. What
changes per world (robot poses, source gains after confirmation, the tide of
the tick) lives in the batch simulator.

Source profiles (d = distance from the source in m, s = spread in m,
I = intensity × gain), summed over the sources:

- ``gaussian``        I·exp(−d²/(2s²))
- ``inverse_square``  I / (1 + (d/s)²)   (the +1 keeps it finite at the source)
- ``exponential``     I·exp(−d/s)
- ``geodesic``        I·exp(−d_g/s), d_g the shortest path around obstacles
  (§5.4.2, Fig. 5.15: the thesis builds the field with dynamic programming
  from the source node; we use Dijkstra on the 8-connected free grid without
  corner cutting, which is the same recursion with exact costs). A query point
  p in cell c gets d_g(p) = min over the free neighbours n of c that are
  reachable by a straight line (n = c, the 4 sides, and the diagonals whose two
  side cells are free) of D[n] + |p − centre(n)|, and directly |p − source| when
  the source's cell is such a neighbour. This makes the field continuous
  across cell borders and exact next to the source; D is the graph distance
  from the source point to each cell centre. Points in obstacles, off the map
  or not connected to the source get 0.

The Euclidean profiles are defined everywhere (also inside obstacles); the
sensors never report a value there (they flag the ray as an obstacle).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from msl_sim.scenario import TIDE_FACTORS, Scenario, free_region, spread_poses

# The 9 neighbour offsets (dc, dr) of a cell, own cell first.
_OFFSETS = np.array(
    [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)], dtype=np.int64
)


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


class World:
    """The immutable world of one scenario (all lengths in m, angles in rad).

    Attributes
    ----------
    scenario : Scenario
    grid : (rows, cols) bool, True = obstacle, row 0 = southern-most row
    resolution : float, m per cell
    rows, cols : int
    width, height : float, m
    free_mask : (rows, cols) bool, ~grid
    reachable_mask : (rows, cols) bool, free cells 4-connected to the start(s)
    source_xy : (S, 2); source_intensity : (S,); source_spread : (S,)
    source_profile : tuple of S profile names
    beacon_xy : (B, 2); beacon_max_range : float (largest beacon-to-map-corner distance;
        the map diagonal for the default corner beacons)
    current_dir : (2,) unit vector of the flow direction
    thrust1, thrust2 : float, m/s; max_omega : float, rad/s (turn_step / dt)
    ray_angles : (K,) rad relative to the heading; ray_length : float
    """

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        ws = scenario.world
        self.grid: np.ndarray = _readonly(np.array(ws.grid, dtype=bool))
        self.resolution: float = float(ws.resolution)
        self.rows, self.cols = self.grid.shape
        self.width: float = self.cols * self.resolution
        self.height: float = self.rows * self.resolution
        self.free_mask: np.ndarray = _readonly(~self.grid)

        starts = scenario.start_poses()
        reach = np.zeros_like(self.grid)
        for x, y, _ in starts:
            c, r = (int(v) for v in self.cell_of(np.array([x, y])))
            reach |= free_region(self.grid, c, r)
        self.reachable_mask: np.ndarray = _readonly(reach)

        src = scenario.sources
        self.source_xy: np.ndarray = _readonly(np.array([[s.x, s.y] for s in src], dtype=float))
        self.source_intensity: np.ndarray = _readonly(np.array([s.intensity for s in src], float))
        self.source_spread: np.ndarray = _readonly(np.array([s.spread for s in src], float))
        self.source_profile: tuple[str, ...] = tuple(s.profile for s in src)
        self.n_sources: int = len(src)

        self.beacon_xy: np.ndarray = _readonly(np.array(scenario.beacons.positions, dtype=float))
        corners = np.array(
            [[0.0, 0.0], [self.width, 0.0], [self.width, self.height], [0.0, self.height]]
        )
        self.beacon_max_range: float = float(
            np.max(np.linalg.norm(self.beacon_xy[:, None, :] - corners[None], axis=-1))
        )

        a = math.radians(scenario.current.direction_deg)
        self.current_dir: np.ndarray = _readonly(np.array([math.cos(a), math.sin(a)]))
        self.tide: str = scenario.current.tide
        #: Current speed in m/s of each fixed tide (none, low, medium, high), §5.3.4.
        self.tide_speeds: dict[str, float] = {
            k: f * scenario.robots.thrust1 for k, f in TIDE_FACTORS.items()
        }

        rb = scenario.robots
        self.thrust1: float = rb.thrust1
        self.thrust2: float = rb.thrust2
        self.max_omega: float = rb.turn_step / scenario.mission.dt
        self.radius: float = rb.radius
        self.dt: float = scenario.mission.dt
        angles = np.radians(np.array(scenario.sensors.ray_angles_deg, dtype=float))
        self.ray_angles: np.ndarray = _readonly(angles)
        self.ray_length: float = scenario.sensors.ray_length

        # Neighbour validity shared by every geodesic source: (rows*cols, 9) bool.
        self._nbr_valid, self._nbr_index = self._neighbour_tables()
        self._geo: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for i, prof in enumerate(self.source_profile):
            if prof == "geodesic":
                self._geo[i] = self._geodesic_tables(i)
        self._frozen = True

    def __setattr__(self, name: str, value: object) -> None:
        if getattr(self, "_frozen", False):
            raise AttributeError(f"World is immutable (cannot set {name!r})")
        object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ geometry

    def cell_of(self, xy: np.ndarray) -> np.ndarray:
        """(..., 2) points in m -> (..., 2) int64 (col, row); both -1 off the map (or NaN)."""
        xy = np.asarray(xy, dtype=float)
        cr = np.floor(xy / self.resolution)
        inside = (
            (xy[..., 0] >= 0.0)
            & (xy[..., 0] < self.width)
            & (xy[..., 1] >= 0.0)
            & (xy[..., 1] < self.height)
        )
        cr = np.where(inside[..., None], cr, -1.0)
        out = cr.astype(np.int64)
        # floor(x/res) can round up to cols for x just below width
        np.minimum(out[..., 0], self.cols - 1, out=out[..., 0])
        np.minimum(out[..., 1], self.rows - 1, out=out[..., 1])
        return out

    def on_map(self, xy: np.ndarray) -> np.ndarray:
        """(..., 2) -> (...) bool: inside [0, width) x [0, height)."""
        xy = np.asarray(xy, dtype=float)
        return (
            (xy[..., 0] >= 0.0)
            & (xy[..., 0] < self.width)
            & (xy[..., 1] >= 0.0)
            & (xy[..., 1] < self.height)
        )

    def is_free(self, xy: np.ndarray) -> np.ndarray:
        """(..., 2) -> (...) bool; False off the map and in obstacles."""
        cr = self.cell_of(xy)
        ok = cr[..., 0] >= 0
        c = np.where(ok, cr[..., 0], 0)
        r = np.where(ok, cr[..., 1], 0)
        return ok & self.free_mask[r, c]

    def segment_blocked(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Whether the straight segments p -> q (..., 2) m touch an obstacle cell -> (...) bool.

        Obstacle cells count as *closed* squares, so a segment through the
        corner point between two diagonal obstacle cells is blocked (no corner
        cutting), and so is one sliding exactly along an obstacle's edge. The
        start point itself is excluded (t in (0, 1]), so a robot resting on an
        obstacle's edge can always move away from it. Parts of a segment off the
        map are not checked here (use :meth:`on_map` on the end point).
        """
        p = np.asarray(p, dtype=float)
        q = np.asarray(q, dtype=float)
        shape = np.broadcast_shapes(p.shape, q.shape)[:-1]
        p = np.broadcast_to(p, (*shape, 2)).reshape(-1, 2)
        q = np.broadcast_to(q, (*shape, 2)).reshape(-1, 2)
        if p.shape[0] == 0:
            return np.zeros(shape, dtype=bool)
        res = self.resolution
        # A zero-length segment is just its (excluded) start point: never blocked.
        good = np.all(np.isfinite(p) & np.isfinite(q), axis=1) & np.any(p != q, axis=1)
        pp = np.where(good[:, None], p, 0.0)
        qq = np.where(good[:, None], q, 0.0)
        lo = np.minimum(pp, qq)
        hi = np.maximum(pp, qq)
        # Closed cell c touches [lo, hi] iff c*res <= hi and (c+1)*res >= lo.
        c_lo = np.floor(lo / res).astype(np.int64) - 1
        c_hi = np.floor(hi / res).astype(np.int64)
        c_lo[:, 0] = np.clip(c_lo[:, 0], 0, self.cols - 1)
        c_lo[:, 1] = np.clip(c_lo[:, 1], 0, self.rows - 1)
        c_hi[:, 0] = np.clip(c_hi[:, 0], 0, self.cols - 1)
        c_hi[:, 1] = np.clip(c_hi[:, 1], 0, self.rows - 1)
        span = np.max(c_hi - c_lo, axis=0) + 1  # (2,) cells in x and y to test
        oc = np.arange(span[0])[None, :, None]
        orow = np.arange(span[1])[None, None, :]
        cc = c_lo[:, 0, None, None] + oc  # (N, Kc, 1)
        rr = c_lo[:, 1, None, None] + orow  # (N, 1, Kr)
        inside = (cc <= c_hi[:, 0, None, None]) & (rr <= c_hi[:, 1, None, None])
        cc_i = np.minimum(cc, self.cols - 1)
        rr_i = np.minimum(rr, self.rows - 1)
        occ = inside & self.grid[rr_i, cc_i]  # (N, Kc, Kr)
        if not np.any(occ):
            return np.zeros(shape, dtype=bool)
        # Liang-Barsky clipping of p + t (q - p), t in [0, 1], against each closed cell.
        d = qq - pp

        def slab(p0: np.ndarray, dd: np.ndarray, amin: np.ndarray, amax: np.ndarray):
            with np.errstate(divide="ignore", invalid="ignore"):
                t1 = (amin - p0) / dd
                t2 = (amax - p0) / dd
            moving = dd != 0.0
            inside_slab = (p0 >= amin) & (p0 <= amax)
            t_lo = np.where(moving, np.minimum(t1, t2), np.where(inside_slab, -np.inf, np.inf))
            t_hi = np.where(moving, np.maximum(t1, t2), np.where(inside_slab, np.inf, -np.inf))
            return t_lo, t_hi

        tx0, tx1 = slab(pp[:, 0, None, None], d[:, 0, None, None], cc * res, (cc + 1) * res)
        ty0, ty1 = slab(pp[:, 1, None, None], d[:, 1, None, None], rr * res, (rr + 1) * res)
        t_lo = np.maximum(np.maximum(tx0, ty0), 0.0)
        t_hi = np.minimum(np.minimum(tx1, ty1), 1.0)
        hit = occ & (t_lo <= t_hi) & (t_hi > 0.0)
        return (np.any(hit, axis=(1, 2)) & good).reshape(shape)

    def cell_center(self, col: np.ndarray, row: np.ndarray) -> np.ndarray:
        """Centres (..., 2) in m of cells given by int arrays ``col``, ``row``."""
        return np.stack(
            [(np.asarray(col) + 0.5) * self.resolution, (np.asarray(row) + 0.5) * self.resolution],
            axis=-1,
        )

    def start_poses(self, n: int | None = None) -> np.ndarray:
        """(n, 3) start poses: the scenario's when ``n`` is its robot count (or None),
        otherwise ``n`` robots spread around ``robots.start`` (see ``spread_poses``)."""
        scn = self.scenario
        if n is None or n == scn.robots.count:
            return scn.start_poses()
        return spread_poses(self.grid, self.resolution, scn.robots.start, n, 2.0 * self.radius)

    # ------------------------------------------------------------------ field

    def concentration(self, xy: np.ndarray, gains: np.ndarray | None = None) -> np.ndarray:
        """Summed source intensity at points ``xy``.

        Parameters
        ----------
        xy : (W, ..., 2) points in m (W independent worlds)
        gains : (W, S) intensity factors per world (1, or the attenuation once
            confirmed); None = all 1.

        Returns
        -------
        (W, ...) float concentration (units of the source intensities).
        """
        xy = np.asarray(xy, dtype=float)
        n_w = xy.shape[0]
        if gains is None:
            gains = np.ones((n_w, self.n_sources))
        gains = np.asarray(gains, dtype=float)
        if gains.shape != (n_w, self.n_sources):
            raise ValueError(f"gains must have shape {(n_w, self.n_sources)}, got {gains.shape}")
        gshape = (n_w,) + (1,) * (xy.ndim - 2)
        out = np.zeros(xy.shape[:-1])
        for i in range(self.n_sources):
            out += (gains[:, i] * self.source_intensity[i]).reshape(gshape) * self.profile_value(
                i, xy
            )
        return out

    def profile_value(self, i: int, xy: np.ndarray) -> np.ndarray:
        """Unit-intensity profile of source ``i`` at points ``xy`` (..., 2) -> (...)."""
        s = self.source_spread[i]
        prof = self.source_profile[i]
        if prof == "geodesic":
            return np.exp(-self.geodesic_distance(i, xy) / s)
        dx = xy[..., 0] - self.source_xy[i, 0]
        dy = xy[..., 1] - self.source_xy[i, 1]
        d2 = dx * dx + dy * dy
        if prof == "gaussian":
            return np.exp(-d2 / (2.0 * s * s))
        if prof == "inverse_square":
            return 1.0 / (1.0 + d2 / (s * s))
        if prof == "exponential":
            return np.exp(-np.sqrt(d2) / s)
        raise ValueError(f"unknown profile {prof!r}")  # unreachable after validation

    def geodesic_distance(self, i: int, xy: np.ndarray) -> np.ndarray:
        """Path length in m around obstacles from geodesic source ``i`` to points (..., 2).

        inf in obstacles, off the map and where the source cannot be reached.
        """
        if i not in self._geo:
            raise ValueError(f"source {i} is not geodesic")
        dn, near = self._geo[i]
        xy = np.asarray(xy, dtype=float)
        shape = xy.shape[:-1]
        p = xy.reshape(-1, 2)
        cr = self.cell_of(p)
        ok = cr[:, 0] >= 0
        c = np.where(ok, cr[:, 0], 0)
        r = np.where(ok, cr[:, 1], 0)
        flat = r * self.cols + c
        cand = dn[flat]  # (N, 9), inf where not a valid neighbour
        ncx = (c[:, None] + _OFFSETS[None, :, 0] + 0.5) * self.resolution
        ncy = (r[:, None] + _OFFSETS[None, :, 1] + 0.5) * self.resolution
        d = np.min(cand + np.hypot(p[:, 0:1] - ncx, p[:, 1:2] - ncy), axis=1)
        direct = np.hypot(p[:, 0] - self.source_xy[i, 0], p[:, 1] - self.source_xy[i, 1])
        d = np.where(near[flat], np.minimum(d, direct), d)
        d = np.where(ok & self.free_mask.reshape(-1)[flat], d, np.inf)
        return d.reshape(shape)

    # ------------------------------------------------------------------ geodesic tables

    def _neighbour_tables(self) -> tuple[np.ndarray, np.ndarray]:
        """valid (rows*cols, 9) bool and index (rows*cols, 9) int of straight-line neighbours.

        Neighbour n of free cell c is valid when n is on the map and free and,
        for a diagonal, both cells sharing a side with c and n are free (no
        corner cutting).
        """
        rows, cols = self.rows, self.cols
        free = self.free_mask
        pad = np.zeros((rows + 2, cols + 2), dtype=bool)
        pad[1:-1, 1:-1] = free
        rr, cc = np.mgrid[0:rows, 0:cols]
        valid = np.zeros((rows, cols, 9), dtype=bool)
        index = np.zeros((rows, cols, 9), dtype=np.int64)
        for k, (dc, dr) in enumerate(_OFFSETS):
            ok = free & pad[1 + dr : rows + 1 + dr, 1 + dc : cols + 1 + dc]
            if dc != 0 and dr != 0:
                ok = ok & pad[1 + dr : rows + 1 + dr, 1 : cols + 1]
                ok = ok & pad[1 : rows + 1, 1 + dc : cols + 1 + dc]
            valid[:, :, k] = ok
            index[:, :, k] = np.clip(rr + dr, 0, rows - 1) * cols + np.clip(cc + dc, 0, cols - 1)
        return valid.reshape(-1, 9), index.reshape(-1, 9)

    def _geodesic_tables(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Per-source lookup tables: dn (rows*cols, 9) = D[neighbour] or inf, near (rows*cols,)."""
        n = self.rows * self.cols
        valid, index = self._nbr_valid, self._nbr_index
        res = self.resolution
        # Graph: cell nodes 0..n-1 (8-connected, no corner cutting) + virtual source node n.
        src_rows, src_cols, weights = [], [], []
        step = np.hypot(_OFFSETS[:, 0], _OFFSETS[:, 1]) * res
        cells = np.arange(n)
        for k in range(1, 9):
            m = valid[:, k]
            src_rows.append(cells[m])
            src_cols.append(index[m, k])
            weights.append(np.full(int(m.sum()), step[k]))
        sx, sy = self.source_xy[i]
        sc, sr = (int(v) for v in self.cell_of(np.array([sx, sy])))
        s_flat = sr * self.cols + sc
        # The source point sees its own cell and every valid neighbour of it in a straight line.
        vis = index[s_flat][valid[s_flat]]
        vis_xy = self.cell_center(vis % self.cols, vis // self.cols)
        src_rows.append(np.full(vis.size, n))
        src_cols.append(vis)
        # csgraph treats explicit zeros as missing edges: a source exactly at a cell
        # centre would lose its own cell, so the edge length is floored at 1e-12 m.
        weights.append(np.maximum(np.hypot(vis_xy[:, 0] - sx, vis_xy[:, 1] - sy), 1e-12))
        graph = csr_matrix(
            (np.concatenate(weights), (np.concatenate(src_rows), np.concatenate(src_cols))),
            shape=(n + 1, n + 1),
        )
        dist = dijkstra(graph, directed=True, indices=n)[:n]
        dn = np.where(valid, dist[index], np.inf)
        near = np.zeros(n, dtype=bool)
        near[vis] = True  # the source cell is a valid neighbour of these cells (symmetric)
        return _readonly(dn), _readonly(near)
