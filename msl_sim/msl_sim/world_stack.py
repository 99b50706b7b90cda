"""Several :class:`~msl_sim.world.World` maps padded to one shape, queried in one numpy call.

Pure numpy, no rclpy. A :class:`WorldStack` holds W worlds (the same World
object may repeat) whose maps differ; :class:`~msl_sim.batch.BatchSim` uses it
when it batches worlds of different maps. Every query takes points of shape
(W, ..., 2) — the first axis is the world — and answers for world w with
``worlds[w]``'s map and sources, without a Python loop over the worlds.

Padding convention (docs: /work/coord/TEAM.md, "Multi-map batching"): every map
is padded to (rows_p, cols_p) = (max rows, max cols) over the stack, with
obstacle rows added at the TOP (north, higher row indices) and obstacle
columns at the RIGHT (east, higher col indices). The origin stays (0, 0), so a
point's cell (col, row) is the same in the original and the padded map; every
point off its own map but inside the padded extent lies in an obstacle. Hence
:meth:`is_free` and :meth:`segment_blocked` equal ``worlds[w].is_free`` /
``worlds[w].segment_blocked`` for points on world w's own map, and say "not
free" / "blocked" where the World would say "off the map";
:meth:`concentration` equals ``worlds[w].concentration`` everywhere
(bit-identical: the same operations in the same source order; padded source
slots have intensity 0 and add exactly 0).

The M distinct maps (equal grids count once) are stacked as ``grids`` (M,
rows_p, cols_p) with ``map_index`` (W,) the map of each world.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from msl_sim.world import World, candidate_cells, euclidean_profile, segments_touch_cells

_GEODESIC = "geodesic"


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _per_world(v: np.ndarray, ndim: int) -> np.ndarray:
    """(W, ...) per-world values reshaped to broadcast against (W, ...) with ``ndim`` axes."""
    return v.reshape(v.shape[:1] + (1,) * (ndim - 1) + v.shape[1:])


class WorldStack:
    """W worlds of possibly different maps, padded to one grid shape.

    Parameters
    ----------
    worlds : W >= 1 :class:`World` objects, all of the same resolution.

    Attributes
    ----------
    worlds : tuple of the W worlds
    resolution : float, m per cell (shared)
    rows_p, cols_p : int, padded grid shape
    grids : (M, rows_p, cols_p) bool, True = obstacle (padded cells are obstacles)
    map_index : (W,) int64, index into ``grids`` of each world's map
    world_index : (W,) int64, index of each world's World object among the distinct ones
    rows, cols : (W,) int64, each world's own grid shape
    n_sources : (W,) int64; s_max : int = max(n_sources)
    source_mask : (W, s_max) bool, True for a real source slot (False = padding)
    source_xy : (W, s_max, 2) m (padding: 0); source_intensity : (W, s_max) (padding: 0)
    source_spread : (W, s_max) m (padding: 1)
    n_beacons : (W,) int64; b_max : int
    beacon_xy : (W, b_max, 2) m, NaN in padded slots
    beacon_mask : (W, b_max) bool, True for a real beacon
    current_dir : (W, 2) unit flow direction of each world
    """

    def __init__(self, worlds: Sequence[World]) -> None:
        worlds = tuple(worlds)
        if not worlds:
            raise ValueError("a WorldStack needs at least one world")
        res = worlds[0].resolution
        for wd in worlds[1:]:
            if wd.resolution != res:
                raise ValueError(f"worlds differ in resolution: {res} vs {wd.resolution}")
        self.worlds: tuple[World, ...] = worlds
        self.n_worlds: int = len(worlds)
        self.resolution: float = float(res)
        W = self.n_worlds

        # distinct World objects (for per-world tables) and distinct maps (for the grids)
        uniq: dict[int, int] = {}
        self.unique_worlds: list[World] = []
        widx = np.empty(W, dtype=np.int64)
        for w, wd in enumerate(worlds):
            if id(wd) not in uniq:
                uniq[id(wd)] = len(self.unique_worlds)
                self.unique_worlds.append(wd)
            widx[w] = uniq[id(wd)]
        self.world_index: np.ndarray = _readonly(widx)

        self.rows: np.ndarray = _readonly(np.array([wd.rows for wd in worlds], dtype=np.int64))
        self.cols: np.ndarray = _readonly(np.array([wd.cols for wd in worlds], dtype=np.int64))
        self.rows_p: int = int(self.rows.max())
        self.cols_p: int = int(self.cols.max())
        self.width_p: float = self.cols_p * self.resolution
        self.height_p: float = self.rows_p * self.resolution
        maps: dict[tuple[tuple[int, int], bytes], int] = {}
        grids: list[np.ndarray] = []
        map_of_world = np.empty(len(self.unique_worlds), dtype=np.int64)
        for u, wd in enumerate(self.unique_worlds):
            key = (wd.grid.shape, np.packbits(wd.grid).tobytes())
            if key not in maps:
                maps[key] = len(grids)
                grids.append(self.pad(wd.grid, True))
            map_of_world[u] = maps[key]
        midx = map_of_world[widx]
        self.grids: np.ndarray = _readonly(np.stack(grids))
        self.map_index: np.ndarray = _readonly(midx)
        self._cell_top = _readonly(np.array([self.cols_p - 1, self.rows_p - 1], dtype=np.int64))
        # flat free / obstacle lookups: cell (c, r) of world w is [offset[w] + r * cols_p + c]
        self._free_flat = _readonly(~self.grids.reshape(-1))
        self._grid_flat = _readonly(self.grids.reshape(-1))
        self._offset = _readonly(midx * (self.rows_p * self.cols_p))
        # x / res and cols * res are exact when res is a power of two: then a point below
        # its own map's width never lands in a padded column (else cell_of corrects it)
        self._exact_cells = math.frexp(self.resolution)[0] == 0.5
        self._width = _readonly(self.cols * self.resolution)
        self._height = _readonly(self.rows * self.resolution)

        # sources, padded to s_max slots
        self.n_sources: np.ndarray = _readonly(
            np.array([wd.n_sources for wd in worlds], dtype=np.int64))
        self.s_max: int = int(self.n_sources.max())
        S = self.s_max
        sxy = np.zeros((W, S, 2))
        sint = np.zeros((W, S))
        sspr = np.ones((W, S))
        prof = np.full((W, S), "gaussian", dtype=object)
        for w, wd in enumerate(worlds):
            n = wd.n_sources
            sxy[w, :n] = wd.source_xy
            sint[w, :n] = wd.source_intensity
            sspr[w, :n] = wd.source_spread
            prof[w, :n] = wd.source_profile
        self.source_mask: np.ndarray = _readonly(np.arange(S)[None, :] < self.n_sources[:, None])
        self.source_xy: np.ndarray = _readonly(sxy)
        self.source_intensity: np.ndarray = _readonly(sint)
        self.source_spread: np.ndarray = _readonly(sspr)
        #: (W, s_max) profile name of every slot (padding: "gaussian" with intensity 0)
        self.source_profile: np.ndarray = _readonly(prof)
        # the real (world, slot) pairs of every profile, in (world, slot) order
        self._groups: list[tuple[str, np.ndarray, np.ndarray]] = []
        for name in sorted({p for wd in worlds for p in wd.source_profile}):
            wi, si = np.nonzero((prof == name) & self.source_mask)
            self._groups.append((name, wi, si))
        self._geo_table: np.ndarray | None = None  # (G, rows_p*cols_p, 4), built on first use
        self._geo_row: np.ndarray | None = None  # (U, s_max) row of the table, -1 = not geodesic

        # beacons, padded with NaN
        self.n_beacons: np.ndarray = _readonly(
            np.array([wd.beacon_xy.shape[0] for wd in worlds], dtype=np.int64))
        self.b_max: int = int(self.n_beacons.max())
        bxy = np.full((W, self.b_max, 2), np.nan)
        for w, wd in enumerate(worlds):
            bxy[w, : wd.beacon_xy.shape[0]] = wd.beacon_xy
        self.beacon_xy: np.ndarray = _readonly(bxy)
        self.beacon_mask: np.ndarray = _readonly(
            np.arange(self.b_max)[None, :] < self.n_beacons[:, None])
        self.current_dir: np.ndarray = _readonly(np.stack([wd.current_dir for wd in worlds]))

    # ------------------------------------------------------------------ padding

    def pad(self, a: np.ndarray, fill: object) -> np.ndarray:
        """A (rows, cols, ...) per-cell array padded to (rows_p, cols_p, ...) with ``fill``
        at the top rows and right columns (the padding convention)."""
        out = np.full((self.rows_p, self.cols_p, *a.shape[2:]), fill, dtype=a.dtype)
        out[: a.shape[0], : a.shape[1]] = a
        return out

    # ------------------------------------------------------------------ geometry

    def cell_of(self, xy: np.ndarray) -> np.ndarray:
        """(W, ..., 2) points in m -> (W, ..., 2) int64 (col, row) in the padded grid;
        both -1 outside the padded extent (or NaN). On world w's own map the cell is
        exactly ``worlds[w].cell_of``'s; off it (inside the padded extent) it is a
        padded obstacle cell."""
        return self._cells(xy, None)

    def _cells(self, xy: np.ndarray, sel: np.ndarray | None) -> np.ndarray:
        """:meth:`cell_of` for points (P, ..., 2) of the worlds ``sel`` (P,) (None = all W)."""
        xy = np.asarray(xy, dtype=float)
        x, y = xy[..., 0], xy[..., 1]
        cr = np.floor(xy / self.resolution)
        inside = (x >= 0.0) & (x < self.width_p) & (y >= 0.0) & (y < self.height_p)
        cr = np.where(inside[..., None], cr, -1.0)
        out = cr.astype(np.int64)
        np.minimum(out[..., 0], self.cols_p - 1, out=out[..., 0])
        np.minimum(out[..., 1], self.rows_p - 1, out=out[..., 1])
        if not self._exact_cells:
            # like World.cell_of: x just below the own width stays in the last own column,
            # x at or beyond it goes to a padded column (only rounding can break this)
            nd = x.ndim
            for k, v, lim, n in ((0, x, self._width, self.cols), (1, y, self._height, self.rows)):
                if sel is not None:
                    lim, n = lim[sel], n[sel]
                lim_b, n_b = _per_world(lim, nd), _per_world(n, nd)
                c = out[..., k]
                fixed = np.where(v < lim_b, np.minimum(c, n_b - 1), np.maximum(c, n_b))
                out[..., k] = np.where(inside, fixed, -1)
        return out

    def is_free(self, xy: np.ndarray) -> np.ndarray:
        """(W, ..., 2) -> (W, ...) bool; False outside world w's own map and in obstacles."""
        cr = self.cell_of(xy)
        ok = cr[..., 0] >= 0
        flat = cr[..., 1] * self.cols_p + cr[..., 0]
        flat += _per_world(self._offset, flat.ndim)
        return ok & self._free_flat[np.where(ok, flat, 0)]

    def segment_blocked(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Whether the segments p -> q (W, ..., 2) m touch an obstacle cell of world w's
        padded map -> (W, ...) bool.

        The same closed-cell test as :meth:`World.segment_blocked` (start point
        excluded); parts of a segment in the padding count as obstacles, parts
        outside the padded extent are not checked.
        """
        p = np.asarray(p, dtype=float)
        q = np.asarray(q, dtype=float)
        shape = np.broadcast_shapes(p.shape, q.shape)[:-1]
        if len(shape) == 0 or shape[0] != self.n_worlds:
            raise ValueError(f"points must have shape (W={self.n_worlds}, ..., 2), got {shape}")
        offset = np.broadcast_to(_per_world(self._offset, len(shape)), shape).reshape(-1)
        p = np.broadcast_to(p, (*shape, 2)).reshape(-1, 2)
        q = np.broadcast_to(q, (*shape, 2)).reshape(-1, 2)
        if p.shape[0] == 0:
            return np.zeros(shape, dtype=bool)
        res = self.resolution
        top = self._cell_top
        good, pp, qq, cc, rr, inside = candidate_cells(p, q, res, top)
        flat = (offset[:, None, None] + np.minimum(rr, top[1]) * self.cols_p
                + np.minimum(cc, top[0]))
        occ = inside & self._grid_flat[flat]  # (N, Kc, Kr)
        return (segments_touch_cells(pp, qq, cc, rr, occ, res) & good).reshape(shape)

    # ------------------------------------------------------------------ field

    def concentration(self, xy: np.ndarray, gains: np.ndarray | None = None) -> np.ndarray:
        """Summed source intensity at points ``xy`` (W, ..., 2) of each world.

        ``gains``: (W, s_max) intensity factors (None = all 1). Returns (W, ...),
        equal to ``worlds[w].concentration(xy[w:w+1], gains[w:w+1, :n_sources[w]])[0]``
        bit for bit: each real source's term (gain·intensity)·profile is computed for
        the worlds that have it (one numpy call per profile), and the terms are
        summed in source order like World does; padded slots add nothing.
        """
        xy = np.asarray(xy, dtype=float)
        W, S = self.n_worlds, self.s_max
        if xy.shape[0] != W:
            raise ValueError(f"points must have shape (W={W}, ..., 2), got {xy.shape}")
        if gains is None:
            gains = np.ones((W, S))
        gains = np.asarray(gains, dtype=float)
        if gains.shape != (W, S):
            raise ValueError(f"gains must have shape {(W, S)}, got {gains.shape}")
        nd = xy.ndim - 1
        terms = np.zeros((W, S, *xy.shape[1:-1]))
        for prof, wi, si in self._groups:
            amp = gains[wi, si] * self.source_intensity[wi, si]
            terms[wi, si] = _per_world(amp, nd) * self._profile(prof, wi, si, xy[wi])
        out = np.zeros(xy.shape[:-1])
        for i in range(S):
            out += terms[:, i]
        return out

    def profile_value(self, i: int, xy: np.ndarray) -> np.ndarray:
        """Unit-intensity profile of source slot ``i`` of every world at (W, ..., 2) -> (W, ...);
        0 where world w has no source ``i``."""
        xy = np.asarray(xy, dtype=float)
        out = np.zeros(xy.shape[:-1])
        for prof, wi, si in self._groups:
            k = si == i
            if np.any(k):
                out[wi[k]] = self._profile(prof, wi[k], si[k], xy[wi[k]])
        return out

    def _profile(self, prof: str, wi: np.ndarray, si: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """Unit-intensity profile ``prof`` of sources (wi, si) (P,) at points (P, ..., 2)."""
        nd = xy.ndim - 1
        s = _per_world(self.source_spread[wi, si], nd)
        if prof == _GEODESIC:
            return np.exp(-self._geodesic(wi, si, xy) / s)
        dx = xy[..., 0] - _per_world(self.source_xy[wi, si, 0], nd)
        dy = xy[..., 1] - _per_world(self.source_xy[wi, si, 1], nd)
        return euclidean_profile(prof, dx * dx + dy * dy, s)

    def _geo_tables(self) -> tuple[np.ndarray, np.ndarray]:
        """(G, rows_p*cols_p, 4) padded detour tables of every geodesic source of every
        distinct World (inf in padded cells) and (U, s_max) the row of each (World index,
        slot), -1 where that slot is not geodesic."""
        if self._geo_table is None or self._geo_row is None:
            rows: list[np.ndarray] = []
            row_of = np.full((len(self.unique_worlds), self.s_max), -1, dtype=np.int64)
            for u, wd in enumerate(self.unique_worlds):
                for i, prof in enumerate(wd.source_profile):
                    if prof == _GEODESIC:
                        row_of[u, i] = len(rows)
                        rows.append(self.pad(wd._geo[i].reshape(wd.rows, wd.cols, 4), np.inf))
            tab = np.stack(rows) if rows else np.zeros((0, self.rows_p, self.cols_p, 4))
            self._geo_table = _readonly(tab.reshape(len(rows), -1, 4))
            self._geo_row = _readonly(row_of)
        return self._geo_table, self._geo_row

    def geodesic_distance(self, i: int, xy: np.ndarray) -> np.ndarray:
        """Path length in m around obstacles from source slot ``i`` of every world to
        points (W, ..., 2) -> (W, ...); equal to ``worlds[w].geodesic_distance(i, xy[w])``
        where slot ``i`` of world w is geodesic, inf elsewhere."""
        xy = np.asarray(xy, dtype=float)
        out = np.full(xy.shape[:-1], np.inf)
        wi = np.flatnonzero((self.source_profile[:, i] == _GEODESIC) & self.source_mask[:, i])
        if wi.size:
            out[wi] = self._geodesic(wi, np.full(wi.size, i), xy[wi])
        return out

    def _geodesic(self, wi: np.ndarray, si: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """Geodesic distance from the geodesic sources (wi, si) (P,) to points (P, ..., 2),
        with exactly World.geodesic_distance's operations."""
        table, row_of = self._geo_tables()
        g = row_of[self.world_index[wi], si]
        shape = xy.shape[:-1]
        n_per = int(np.prod(shape[1:], dtype=np.int64))
        p = xy.reshape(-1, 2)
        cr = self._cells(xy, wi).reshape(-1, 2)
        ok = cr[:, 0] >= 0
        c = np.where(ok, cr[:, 0], 0)
        r = np.where(ok, cr[:, 1], 0)
        fx = np.clip(p[:, 0] / self.resolution - c, 0.0, 1.0)
        fy = np.clip(p[:, 1] / self.resolution - r, 0.0, 1.0)
        ex = table[np.repeat(g, n_per), r * self.cols_p + c]
        reach = ok & np.isfinite(ex[:, 0])
        ex = np.where(reach[:, None], ex, 0.0)
        interp = (ex[:, 0] * (1.0 - fx) + ex[:, 1] * fx) * (1.0 - fy) + (
            ex[:, 2] * (1.0 - fx) + ex[:, 3] * fx
        ) * fy
        sx = np.repeat(self.source_xy[wi, si, 0], n_per)
        sy = np.repeat(self.source_xy[wi, si, 1], n_per)
        d = np.hypot(p[:, 0] - sx, p[:, 1] - sy) + interp
        return np.where(reach, d, np.inf).reshape(shape)
