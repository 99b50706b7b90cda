"""The shared coverage map core (pure numpy, no rclpy; DESIGN.md ``/coverage_map``).

A coverage map is an ``int8`` array ``(rows, cols)`` (or batched ``(..., rows,
cols)``) indexed ``[row, col]`` like :class:`msl_runtime.grid.GridMap`, with the
values of ``nav_msgs/OccupancyGrid``:

* ``-1`` (:data:`UNVISITED`): free, nobody has seen the cell yet,
* ``0`` (:data:`VISITED`): free, some search agent has seen or visited it,
* ``100`` (:data:`OBSTACLE`): an obstacle (from ``/map``).

**Merge.** Two copies merge cell by cell with the order -1 < 0 < 100, which is
the numeric order of the values, so :func:`merge` is ``np.maximum``: it is
commutative, associative and idempotent (a join semi-lattice), hence copies
that exchange maps in any order, any number of times, converge to the same
map, and a map one agent marked survives in every copy that merged it (the
property tests in ``test_coverage.py`` pin this).

**Marking.** :func:`mark_points` sets the cells under given points (the
robot's estimated position and the end points of its gradient rays: what it
visits and what it sees) from unvisited to visited; obstacles stay obstacles.

**Per-robot copies with the lockstep lag** (:class:`CoverageCopy`): every
search agent keeps its own copy. A peer's map stamped ``s`` is buffered and
merged only when the agent handles readings stamped ``t >= s +
COVERAGE_LAG_S`` (so the result does not depend on when the message happened
to arrive), and the agent republishes its copy at most every
``COVERAGE_PERIOD_S`` and only when it changed since the last publication.
The ROS node converts messages and calls :meth:`CoverageCopy.receive`,
:meth:`CoverageCopy.step` and :meth:`CoverageCopy.publish_due`; nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from msl_runtime.contract import COVERAGE_LAG_S, COVERAGE_PERIOD_S

__all__ = [
    "OBSTACLE",
    "UNVISITED",
    "VISITED",
    "CoverageCopy",
    "check_coverage",
    "coverage_fraction",
    "mark_points",
    "merge",
    "new_coverage",
]

UNVISITED = -1
VISITED = 0
OBSTACLE = 100
_VALUES = np.array([UNVISITED, VISITED, OBSTACLE], dtype=np.int8)
#: Tolerance on stamps (s) so that float sums like 0.1 + 0.5 compare as intended.
_EPS = 1e-9


def new_coverage(obstacles: np.ndarray) -> np.ndarray:
    """A fresh map: ``(rows, cols)`` bool obstacles (True) -> int8 map, 100 / -1."""
    obstacles = np.asarray(obstacles, dtype=bool)
    return np.where(obstacles, np.int8(OBSTACLE), np.int8(UNVISITED)).astype(np.int8)


def check_coverage(cov: np.ndarray, shape: tuple[int, int] | None = None) -> np.ndarray:
    """``cov`` as an int8 map; raises ValueError for other values or a wrong shape.

    Use on maps that come from outside (a received message) before merging.
    """
    a = np.asarray(cov)
    if a.ndim < 2:
        raise ValueError(f"a coverage map needs 2 dimensions (rows, cols), got shape {a.shape}")
    if shape is not None and a.shape[-2:] != tuple(shape):
        raise ValueError(f"coverage map has shape {a.shape[-2:]}, expected {tuple(shape)}")
    if not np.all(np.isin(a, _VALUES)):
        bad = np.unique(a[~np.isin(a, _VALUES)])[:5]
        raise ValueError(f"coverage values must be -1, 0 or 100, got {bad.tolist()}")
    return a.astype(np.int8, copy=False)


def merge(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cell-wise merge of two coverage maps (order -1 < 0 < 100): ``np.maximum``.

    Shapes broadcast (``(..., rows, cols)``). Returns a new int8 array.
    Commutative, associative and idempotent.
    """
    return np.maximum(np.asarray(a, dtype=np.int8), np.asarray(b, dtype=np.int8))


def mark_points(
    cov: np.ndarray,
    xy: np.ndarray,
    resolution: float,
    origin: tuple[float, float] = (0.0, 0.0),
) -> int:
    """Mark the cells under points as visited, in place; returns how many cells changed.

    Args:
        cov: ``(..., rows, cols)`` int8 map(s), modified in place.
        xy: ``(..., K, 2)`` points in m whose leading dims match ``cov``'s
            leading dims (K points per map); NaN and off-map points are ignored.
        resolution: m per cell.
        origin: map-frame position (m) of the lower-left corner of cell (0, 0).

    Obstacle cells are never changed; visited cells stay visited.
    """
    rows, cols = cov.shape[-2:]
    lead = cov.shape[:-2]
    pts = np.asarray(xy, dtype=float)
    if pts.shape[:-2] != lead or pts.shape[-1] != 2:
        raise ValueError(f"points of shape {pts.shape} do not match maps of shape {cov.shape}")
    with np.errstate(invalid="ignore"):
        c = np.floor((pts[..., 0] - origin[0]) / resolution)
        r = np.floor((pts[..., 1] - origin[1]) / resolution)
        ok = (c >= 0) & (c < cols) & (r >= 0) & (r < rows)
    n_maps = int(np.prod(lead)) if lead else 1
    which = np.broadcast_to(np.arange(n_maps).reshape((*lead, 1)), pts.shape[:-1])
    key = which.astype(np.int64) * (rows * cols) + (
        np.where(ok, r, 0) * cols + np.where(ok, c, 0)).astype(np.int64)
    key = np.unique(key[ok])
    flat = cov.reshape(-1)  # a view for contiguous maps
    key = key[flat[key] == UNVISITED]
    flat[key] = VISITED
    if not np.shares_memory(flat, cov):  # reshape copied (non-contiguous input)
        cov[...] = flat.reshape(cov.shape)
    return int(key.size)


def coverage_fraction(cov: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """Fraction of free cells (or of the cells in ``mask``) that are visited: ``(...)``."""
    free = cov != OBSTACLE if mask is None else np.broadcast_to(mask, cov.shape)
    seen = (cov == VISITED) & free
    return seen.sum(axis=(-2, -1)) / np.maximum(free.sum(axis=(-2, -1)), 1)


@dataclass
class CoverageCopy:
    """One search agent's copy of the shared coverage map, with the lockstep lag.

    Use (once per gradient reading stamped ``t``, in stamp order):

    1. :meth:`receive` every peer map as it arrives (any order, any time),
    2. :meth:`step` with ``t`` and the points the robot sees/visits: merges the
       buffered peer maps stamped ``<= t - lag`` and marks the points,
    3. :meth:`publish_due` with ``t``: the map to publish (stamped ``t``) or None.

    Args:
        obstacles: ``(rows, cols)`` bool obstacle grid (the latched ``/map``).
        resolution, origin: the grid's geometry (m).
        lag: s, :data:`msl_runtime.contract.COVERAGE_LAG_S`.
        period: s, :data:`msl_runtime.contract.COVERAGE_PERIOD_S`.
    """

    obstacles: np.ndarray
    resolution: float
    origin: tuple[float, float] = (0.0, 0.0)
    lag: float = COVERAGE_LAG_S
    period: float = COVERAGE_PERIOD_S
    cov: np.ndarray = field(init=False)
    _pending: list[tuple[float, np.ndarray]] = field(init=False, default_factory=list)
    _changed: bool = field(init=False, default=True)
    _last_pub: float = field(init=False, default=-np.inf)

    def __post_init__(self) -> None:
        self.cov = new_coverage(self.obstacles)

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of the map."""
        return self.cov.shape  # type: ignore[return-value]

    def receive(self, peer: np.ndarray, stamp: float) -> None:
        """Buffer a peer's map stamped ``stamp`` (s); raises ValueError if malformed.

        A map from the agent's own past (echo of its own publication) is harmless:
        merging is idempotent.
        """
        m = check_coverage(peer, self.shape).copy()
        self._pending.append((float(stamp), m))

    def step(self, t: float, points: np.ndarray | None = None) -> None:
        """Handle the readings stamped ``t`` (s): merge due peer maps, mark ``points`` (K, 2) m."""
        due = [m for s, m in self._pending if s + self.lag <= t + _EPS]
        if due:
            self._pending = [(s, m) for s, m in self._pending if s + self.lag > t + _EPS]
            merged = self.cov
            for m in due:
                merged = merge(merged, m)
            if not np.array_equal(merged, self.cov):
                self.cov = merged
                self._changed = True
        if points is not None and len(points):
            if mark_points(self.cov, np.asarray(points, dtype=float).reshape(-1, 2),
                           self.resolution, self.origin):
                self._changed = True

    def publish_due(self, t: float) -> np.ndarray | None:
        """The copy to publish now (stamped ``t``), or None: at most every ``period`` s,
        only when it changed since the last publication (the first call always publishes)."""
        if not self._changed or t + _EPS < self._last_pub + self.period:
            return None
        self._changed = False
        self._last_pub = t
        return self.cov.copy()

    @property
    def pending(self) -> int:
        """Number of peer maps buffered and not yet merged."""
        return len(self._pending)
