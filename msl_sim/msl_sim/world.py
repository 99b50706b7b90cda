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
- ``geodesic``        I·exp(−d_g/s), d_g the path length around obstacles
  (§5.4.2, Fig. 5.15, where the thesis builds the field by dynamic
  programming from the source node). D(v), the shortest path from the source
  point to every free-cell corner v, is precomputed once per source with
  ``scipy.sparse.csgraph.dijkstra`` on the graph of cell corners: inside each
  free cell its sides and diagonals, across two side-by-side free cells the
  knight moves (16 directions: at most 2.7 % longer than the straight line
  far from the source, where 8 directions are off by up to 8 %). No edge enters an
  obstacle and nothing squeezes between two obstacles that touch only at a
  corner; paths may run along an obstacle's side and bend at its corner. A
  point p of cell c gets d_g(p) = |p − s| + the bilinear interpolation over c
  of the detour D(v) − |v − s| at c's four corners. Near the source (within
  ``_GEO_SIGHT`` cells) D is exact: the source joins every corner it sees.
  This deviates on purpose from "graph distance of the cell centre + |p −
  centre|": that field jumps by up to 0.75 m at cell borders next to walls
  (measured on fig515_geodesic), which a gradient-following robot would
  read as spurious gradients. The interpolated detour is continuous, never
  below the Euclidean distance, exactly Euclidean where the source is in
  sight nearby, and zero at the source; in open space it is within 2.7 % of
  Euclidean (measured: max +2.2 %, median +0.4 % on a 30 x 20 open map).
  Behind a wall the interpolated detour can be up to ~10 % shorter than the
  true path inside the cells where the path bends. Points in obstacles, off
  the map or not connected to the source get 0.

The Euclidean profiles are defined everywhere (also inside obstacles); the
sensors never report a value there (they flag the ray as an obstacle).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from msl_runtime.grid import GridMap
from msl_sim.scenario import TIDE_FACTORS, Scenario, free_region, spread_poses

#: Radius in cells of the block around a geodesic source whose cell corners the
#: source joins directly when it sees them.
_GEO_SIGHT = 4


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def euclidean_profile(prof: str, d2: np.ndarray, s: np.ndarray | float) -> np.ndarray:
    """Unit-intensity value of a Euclidean ``prof`` (gaussian, inverse_square,
    exponential) at squared distances ``d2`` m² with spread ``s`` m (broadcast)."""
    if prof == "gaussian":
        return np.exp(-d2 / (2.0 * s * s))
    if prof == "inverse_square":
        return 1.0 / (1.0 + d2 / (s * s))
    if prof == "exponential":
        return np.exp(-np.sqrt(d2) / s)
    raise ValueError(f"unknown profile {prof!r}")  # unreachable after validation


def candidate_cells(p: np.ndarray, q: np.ndarray, res: float, top: np.ndarray) -> tuple[
        np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The cells segments p -> q (N, 2) m (N >= 1) may touch, for :func:`segments_touch_cells`.

    ``top`` (2,) int the largest (col, row). Returns ``good`` (N,) bool (finite and of
    nonzero length: a zero-length segment is just its excluded start point, never
    blocked), ``pp``, ``qq`` (N, 2) the segments with bad ones at the origin, ``cc``
    (N, Kc, 1) and ``rr`` (N, 1, Kr) int candidate columns and rows (clamped to
    [0, top]) and ``inside`` (N, Kc, Kr) bool, the candidates of each segment's box.
    A closed cell c touches [lo, hi] iff c·res <= hi and (c + 1)·res >= lo.
    """
    good = np.all(np.isfinite(p) & np.isfinite(q), axis=1) & np.any(p != q, axis=1)
    pp = np.where(good[:, None], p, 0.0)
    qq = np.where(good[:, None], q, 0.0)
    lo = np.minimum(pp, qq)
    hi = np.maximum(pp, qq)
    c_lo = np.minimum(np.maximum(np.floor(lo / res).astype(np.int64) - 1, 0), top)
    c_hi = np.minimum(np.maximum(np.floor(hi / res).astype(np.int64), 0), top)
    span = np.max(c_hi - c_lo, axis=0) + 1  # (2,) cells in x and y to test
    cc = c_lo[:, 0, None, None] + np.arange(span[0])[None, :, None]  # (N, Kc, 1)
    rr = c_lo[:, 1, None, None] + np.arange(span[1])[None, None, :]  # (N, 1, Kr)
    inside = (cc <= c_hi[:, 0, None, None]) & (rr <= c_hi[:, 1, None, None])
    return good, pp, qq, cc, rr, inside


def segments_touch_cells(pp: np.ndarray, qq: np.ndarray, cc: np.ndarray, rr: np.ndarray,
                         occ: np.ndarray, res: float) -> np.ndarray:
    """(N,) bool: segment n, ``pp[n]`` -> ``qq[n]`` (N, 2) m, touches one of its candidate
    closed cells ``occ[n]`` (N, Kc, Kr) bool, the cells (``cc[n, kc, 0]``, ``rr[n, 0, kr]``)
    of size ``res`` m (Liang-Barsky clipping of p + t (q − p), t in (0, 1])."""
    seg, kc, kr = np.nonzero(occ)
    out = np.zeros(pp.shape[0], dtype=bool)
    if seg.size:
        p0 = pp[seg]
        dd = qq[seg] - p0
        amin = np.stack([cc[seg, kc, 0], rr[seg, 0, kr]], axis=-1) * res
        amax = amin + res
        moving = dd != 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (amin - p0) / dd
            t2 = (amax - p0) / dd
        in_slab = (p0 >= amin) & (p0 <= amax)
        t_lo = np.where(moving, np.minimum(t1, t2), np.where(in_slab, -np.inf, np.inf))
        t_hi = np.where(moving, np.maximum(t1, t2), np.where(in_slab, np.inf, -np.inf))
        lo_t = np.maximum(np.max(t_lo, axis=1), 0.0)
        hi_t = np.minimum(np.min(t_hi, axis=1), 1.0)
        hit = (lo_t <= hi_t) & (hi_t > 0.0)
        out[seg[hit]] = True
    return out


class World:
    """The immutable world of one scenario (all lengths in m, angles in rad).

    Attributes
    ----------
    scenario : Scenario
    grid : (rows, cols) bool, True = obstacle, row 0 = southern-most row
    grid_map : the same grid as a :class:`msl_runtime.grid.GridMap` (origin 0, 0)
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
        #: The occupancy grid as the stack's one grid type (what ``/map`` publishes).
        self.grid_map: GridMap = GridMap(self.grid, self.resolution)
        self._cell_max = _readonly(np.array([self.cols - 1, self.rows - 1], dtype=np.int64))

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
        self._geo: dict[int, np.ndarray] = {}
        if "geodesic" in self.source_profile:
            self._geo_graph = self._corner_graph()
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
        top = self._cell_max
        good, pp, qq, cc, rr, inside = candidate_cells(p, q, res, top)
        occ = inside & self.grid[np.minimum(rr, top[1]), np.minimum(cc, top[0])]  # (N, Kc, Kr)
        return (segments_touch_cells(pp, qq, cc, rr, occ, res) & good).reshape(shape)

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
        return euclidean_profile(prof, dx * dx + dy * dy, s)

    def geodesic_distance(self, i: int, xy: np.ndarray) -> np.ndarray:
        """Path length in m around obstacles from geodesic source ``i`` to points (..., 2).

        d(p) = |p − s| + bilinear interpolation, over p's cell, of the detour
        D(v) − |v − s| at the cell's four corners (see the module doc).
        inf in obstacles, off the map and where the source cannot be reached.
        """
        if i not in self._geo:
            raise ValueError(f"source {i} is not geodesic")
        detour = self._geo[i]  # (rows*cols, 4): SW, SE, NW, NE corners
        xy = np.asarray(xy, dtype=float)
        shape = xy.shape[:-1]
        p = xy.reshape(-1, 2)
        cr = self.cell_of(p)
        ok = cr[:, 0] >= 0
        c = np.where(ok, cr[:, 0], 0)
        r = np.where(ok, cr[:, 1], 0)
        flat = r * self.cols + c
        fx = np.clip(p[:, 0] / self.resolution - c, 0.0, 1.0)
        fy = np.clip(p[:, 1] / self.resolution - r, 0.0, 1.0)
        ex = detour[flat]
        reach = ok & np.isfinite(ex[:, 0])  # a free cell's corners are all reachable or none
        ex = np.where(reach[:, None], ex, 0.0)
        interp = (ex[:, 0] * (1.0 - fx) + ex[:, 1] * fx) * (1.0 - fy) + (
            ex[:, 2] * (1.0 - fx) + ex[:, 3] * fx
        ) * fy
        d = np.hypot(p[:, 0] - self.source_xy[i, 0], p[:, 1] - self.source_xy[i, 1]) + interp
        return np.where(reach, d, np.inf).reshape(shape)

    # ------------------------------------------------------------------ geodesic tables

    def _corner_graph(self) -> tuple[np.ndarray, np.ndarray, csr_matrix]:
        """The graph of free-cell corners shared by every geodesic source.

        Returns corner_id (rows*cols, 4) node of each cell's SW, SE, NW, NE
        corner; node_xy (n_nodes, 2) in m; and the graph (n_nodes + 1 nodes,
        the last one left free for the source) with, inside every free cell,
        its 4 sides (res) and 2 diagonals (res·√2), and across every two
        side-by-side free cells the 2 knight moves (res·√5). No edge enters an
        obstacle; edges may run along an obstacle's side or touch its corner.
        A corner shared by exactly two diagonal free cells between two
        obstacles is split into two nodes, so nothing passes a zero-width gap.
        """
        rows, cols, res = self.rows, self.cols, self.resolution
        free = self.free_mask
        rr, cc = np.mgrid[0:rows, 0:cols]

        def vid(c: np.ndarray, r: np.ndarray) -> np.ndarray:
            return r * (cols + 1) + c

        corner = np.stack(
            [vid(cc, rr), vid(cc + 1, rr), vid(cc, rr + 1), vid(cc + 1, rr + 1)], axis=-1
        )  # (rows, cols, 4)
        n_nodes = (rows + 1) * (cols + 1)
        # Pinch vertices (interior vertex (i, j)); cells around it: SW, SE, NW, NE.
        sw, se = free[:-1, :-1], free[:-1, 1:]
        nw, ne = free[1:, :-1], free[1:, 1:]
        pinch_a = sw & ne & ~se & ~nw  # NE cell gets its own SW corner node
        pinch_b = se & nw & ~sw & ~ne  # NW cell gets its own SE corner node
        ja, ia = np.nonzero(pinch_a)
        corner[ja + 1, ia + 1, 0] = n_nodes + np.arange(ja.size)
        n_nodes += ja.size
        jb, ib = np.nonzero(pinch_b)
        corner[jb + 1, ib, 1] = n_nodes + np.arange(jb.size)
        n_nodes += jb.size
        node_xy = np.zeros((n_nodes, 2))
        for k, (ox, oy) in enumerate(((0, 0), (1, 0), (0, 1), (1, 1))):
            node_xy[corner[..., k].ravel()] = np.stack(
                [(cc + ox).ravel() * res, (rr + oy).ravel() * res], axis=-1
            )
        heads, tails, lengths = [], [], []

        def add(a: np.ndarray, b: np.ndarray, length: float) -> None:
            heads.extend((a, b))
            tails.extend((b, a))
            lengths.extend((np.full(a.size, length), np.full(a.size, length)))

        fc = corner[free]  # (n_free, 4)
        for a, b in ((0, 1), (2, 3), (0, 2), (1, 3)):
            add(fc[:, a], fc[:, b], res)
        add(fc[:, 0], fc[:, 3], res * math.sqrt(2.0))
        add(fc[:, 1], fc[:, 2], res * math.sqrt(2.0))
        pair_h = free[:, :-1] & free[:, 1:]
        left, right = corner[:, :-1][pair_h], corner[:, 1:][pair_h]
        add(left[:, 0], right[:, 3], res * math.sqrt(5.0))
        add(left[:, 2], right[:, 1], res * math.sqrt(5.0))
        pair_v = free[:-1, :] & free[1:, :]
        low, up = corner[:-1, :][pair_v], corner[1:, :][pair_v]
        add(low[:, 0], up[:, 3], res * math.sqrt(5.0))
        add(low[:, 1], up[:, 2], res * math.sqrt(5.0))
        h = np.concatenate(heads)
        t = np.concatenate(tails)
        w = np.concatenate(lengths)
        # Sides shared by two cells appear twice; csr_matrix would sum duplicates.
        _, first = np.unique(h * (n_nodes + 1) + t, return_index=True)
        graph = csr_matrix((w[first], (h[first], t[first])), shape=(n_nodes + 1, n_nodes + 1))
        return corner.reshape(-1, 4), node_xy, graph

    def _geodesic_tables(self, i: int) -> np.ndarray:
        """Detour table (rows*cols, 4) of source ``i``: D(v) − |v − s| at each cell's corners.

        D is the Dijkstra distance from the source point through the corner
        graph; the source joins, in straight lines, every corner of the free
        cells within ``_GEO_SIGHT`` cells of its own that it sees without
        touching an obstacle, so D is exact near the source.
        inf for obstacle cells and cells the source cannot reach.
        """
        corner, node_xy, graph = self._geo_graph
        n_nodes = node_xy.shape[0]
        s = self.source_xy[i]
        sc, sr = (int(v) for v in self.cell_of(s))
        k = _GEO_SIGHT
        cc, rr = np.meshgrid(
            np.arange(max(sc - k, 0), min(sc + k + 1, self.cols)),
            np.arange(max(sr - k, 0), min(sr + k + 1, self.rows)),
        )
        cells = (rr * self.cols + cc).ravel()
        cells = cells[self.free_mask.reshape(-1)[cells]]
        nodes = corner[cells].ravel()  # (n_cells * 4,)
        centres = np.repeat(self.cell_center(cells % self.cols, cells // self.cols), 4, axis=0)
        # Aim a hair inside the cell that owns the corner node, so touching the
        # obstacle at the corner itself does not count as blocked.
        aim = node_xy[nodes] + 1e-9 * (centres - node_xy[nodes])
        seen = ~self.segment_blocked(np.broadcast_to(s, aim.shape), aim)
        own = sr * self.cols + sc
        seen |= np.repeat(cells == own, 4)  # the source's own cell is convex and free
        nodes = nodes[seen]
        legs = np.hypot(node_xy[nodes, 0] - s[0], node_xy[nodes, 1] - s[1])
        # csgraph treats explicit zeros as missing edges: floor the length at 1e-12 m.
        # Duplicate (node) entries are summed by csr_matrix: keep each node once.
        nodes, first = np.unique(nodes, return_index=True)
        src_edges = csr_matrix(
            (np.maximum(legs[first], 1e-12), (np.full(nodes.size, n_nodes), nodes)),
            shape=graph.shape,
        )
        dist = dijkstra(graph + src_edges, directed=True, indices=n_nodes)[:n_nodes]
        euclid = np.hypot(node_xy[:, 0] - s[0], node_xy[:, 1] - s[1])
        detour = dist[corner] - euclid[corner]
        detour[~self.free_mask.reshape(-1)] = np.inf
        return _readonly(np.maximum(detour, 0.0))
