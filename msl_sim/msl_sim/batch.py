"""Vectorised stepping of many independent worlds: kinematics, currents, sensors.

Pure numpy, no rclpy. :class:`BatchSim` holds the state of ``W`` independent
copies of one :class:`~msl_sim.world.World`, each with ``R`` robots, as arrays
of shape (W, R, ...) and advances all of them in one :meth:`BatchSim.step`.
The simulator node runs it with W = 1; offline loops (ENN training, filter
benchmarks) run hundreds of worlds at once with exactly the same physics.

Per tick (:meth:`BatchSim.step`), for a command (v m/s, ω rad/s) per robot:

1. v is clamped to [−thrust1, thrust2] (thrust2 = 3·thrust1, §5.3.3) and ω to
   ±turn_step/dt (§5.4); NaN commands count as 0.
2. The yaw turns by ω·dt (always applied), wrapped to (−π, π].
3. The robot translates by (v·[cos, sin](yaw) + current)·dt. The move is
   aborted (§5.2.5: the robot stays, ``moved`` False) if the new point is off
   the map or in an obstacle, if the straight segment touches an obstacle cell
   (closed cells, so passing exactly through a corner between two diagonal
   obstacle cells is blocked: no corner cutting), or if the robot would come
   closer than 2·radius to another robot *and* closer than it was (robots
   that start too close may separate). Robots are resolved in index order
   within a tick (robot r sees the new positions of robots < r). One tick is
   far shorter than 2·radius, so end-point checks suffice between robots.
4. The current is ``current_dir`` × the tide speed of the tick: none 0, low
   0.5·thrust1, medium 1.0·thrust1, high 1.5·thrust1 (§5.3.4), or for
   ``random`` a fresh uniform choice among those four per world and tick.
5. Odometry integrates the *executed body motion* — yaw increment and v·dt
   along the heading, nothing for an aborted move, never the current (the
   robot cannot feel it) — with noise: translation std odom_noise[0]·|d|
   (both body axes), rotation std odom_noise[1]·(|dθ| + |d|).

All random draws come from the Generator given to the constructor, so the
same seed gives the same run.

Multi-map mode: ``BatchSim(worlds, W, R, rng)`` with a sequence of W
:class:`~msl_sim.world.World` objects (the same object may repeat) runs world w
of the batch on ``worlds[w]``: its map, sources, beacons, current, tide and
start poses. All worlds must share resolution, dt, thrust1, thrust2,
max_omega, radius, ray_angles, ray_length, sensors.noise_std,
robots.odom_noise and the beacon model (else ``ValueError`` naming the field).
The maps are padded to one (rows_p, cols_p) grid (obstacle rows on top,
obstacle columns on the right, origin (0, 0); see
:class:`~msl_sim.world_stack.WorldStack`, ``sim.stack``) and every step and
sensor reading is still one numpy call over all W worlds. Sources are padded
to S_max slots: ``gains`` and ``confirmed`` are (W, S_max), the padded slots
(``sim.stack.source_mask`` False) have intensity 0 and never confirm.
``sense_beacons`` returns (W, R, B_max) with NaN in padded beacon slots.
``sim.worlds`` is the tuple of the W worlds (``(world,) * W`` for one World),
``sim.world`` the first. A sequence whose entries are all the same World
object runs exactly like that single World (same code path, same draws).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from msl_runtime.contract import search_agent_names
from msl_runtime.geometry import wrap_angle
from msl_sim.scenario import TIDE_FACTORS
from msl_sim.world import World
from msl_sim.world_stack import WorldStack

_TIDE_ORDER = ("none", "low", "medium", "high")


class StepResult(NamedTuple):
    """What one :meth:`BatchSim.step` did.

    moved : (W, R) bool, False where the translation was aborted
    odom_delta : (W, R, 3) noisy increment (dx m, dy m, dyaw rad) the odometry
        saw, expressed in the robot's odometry body frame *before* the step:
        odom_new = odom_old ⊕ delta, i.e. x' = x + cos(yaw)·dx − sin(yaw)·dy,
        y' = y + sin(yaw)·dx + cos(yaw)·dy, yaw' = wrap(yaw + dyaw)
    applied_cmd : (W, R, 2) the clamped command (v m/s, ω rad/s) that was executed
    current : (W, 2) current velocity in m/s (map frame) that acted this tick
    """

    moved: np.ndarray
    odom_delta: np.ndarray
    applied_cmd: np.ndarray
    current: np.ndarray


class GradientBatch(NamedTuple):
    """Gradient sensor readings (§5.4.1).

    concentration : (W, R, K) float at each ray's end point plus N(0, noise_std);
        NaN where the end point is an obstacle or off the map
    obstacle : (W, R, K) bool, True where the ray's end point is an obstacle / off the map
    center : (W, R) float concentration at the robot's position plus N(0, noise_std)
    """

    concentration: np.ndarray
    obstacle: np.ndarray
    center: np.ndarray


#: The parameters every world of a multi-map batch must share: name -> getter.
_SHARED = {
    "resolution": lambda wd: wd.resolution,
    "dt": lambda wd: wd.dt,
    "thrust1": lambda wd: wd.thrust1,
    "thrust2": lambda wd: wd.thrust2,
    "max_omega": lambda wd: wd.max_omega,
    "radius": lambda wd: wd.radius,
    "ray_angles": lambda wd: tuple(wd.ray_angles.tolist()),
    "ray_length": lambda wd: wd.ray_length,
    "sensors.noise_std": lambda wd: wd.scenario.sensors.noise_std,
    "robots.odom_noise": lambda wd: tuple(wd.scenario.robots.odom_noise),
    "beacons.model": lambda wd: wd.scenario.beacons.model,
}


def check_shared(worlds: Sequence[World]) -> None:
    """Raise ``ValueError`` naming the first parameter the worlds of a batch do not share."""
    first = worlds[0]
    for name, get in _SHARED.items():
        ref = get(first)
        for w, wd in enumerate(worlds[1:], start=1):
            if get(wd) != ref:
                raise ValueError(f"worlds of one BatchSim must share {name}: world 0 has "
                                 f"{ref!r}, world {w} has {get(wd)!r}")


class BatchSim:
    """W independent worlds with R robots each, stepped together.

    Parameters
    ----------
    world : the shared static :class:`World`, or a sequence of W Worlds (world w
        of the batch runs on ``world[w]``; multi-map mode, see the module doc)
    n_worlds : W >= 1; default 1 for one World, the sequence's length for several
    n_robots : R >= 1; default the scenario's robot count (must then be the same
        in every world)
    rng : the only source of randomness; default ``np.random.default_rng(scenario.seed)``
        (the first world's scenario)

    State (read freely, do not write): ``pose`` (W, R, 3) ground truth x, y, yaw;
    ``odom`` (W, R, 3) dead-reckoned pose; ``gains`` (W, S); ``confirmed`` (W, S)
    bool; ``tide_level`` (W,) current speed in m/s for the next step; ``tick`` int.
    S is the source count, S_max over the worlds in multi-map mode.
    ``worlds`` (W,) tuple of the World of every world; ``world`` = ``worlds[0]``.
    """

    def __init__(
        self,
        world: World | Sequence[World],
        n_worlds: int | None = None,
        n_robots: int | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        if isinstance(world, World):
            n_worlds = 1 if n_worlds is None else n_worlds
            worlds: tuple[World, ...] = (world,) * max(int(n_worlds), 0)
        else:
            worlds = tuple(world)
            if not worlds or not all(isinstance(wd, World) for wd in worlds):
                raise ValueError("world must be a World or a non-empty sequence of Worlds")
            if n_worlds is None:
                n_worlds = len(worlds)
            if len(worlds) != n_worlds:
                raise ValueError(f"got {len(worlds)} worlds for n_worlds = {n_worlds}")
            world = worlds[0]
        scn = world.scenario
        if n_robots is None:
            counts = sorted({wd.scenario.robots.count for wd in worlds})
            if len(counts) > 1:
                raise ValueError(f"the worlds' scenarios have different robot counts {counts}; "
                                 "give n_robots")
            n_robots = scn.robots.count
        if n_worlds < 1 or n_robots < 1:
            raise ValueError(f"need n_worlds >= 1 and n_robots >= 1, got {n_worlds}, {n_robots}")
        #: True when the worlds are not all the same World object (multi-map mode).
        self.multi: bool = any(wd is not world for wd in worlds)
        if self.multi:
            check_shared(worlds)
        self.world = world
        self.worlds: tuple[World, ...] = worlds
        self.n_worlds = int(n_worlds)
        self.n_robots = int(n_robots)
        self.rng = rng if rng is not None else np.random.default_rng(scn.seed)
        #: Robot names, index order: the scenario's when R matches it, else agent_0..agent_{R-1}.
        names = {tuple(wd.scenario.robot_names()) for wd in worlds}
        self.robot_names: list[str] = (
            scn.robot_names()
            if n_robots == scn.robots.count and len(names) == 1
            else search_agent_names(n_robots)
        )
        self._odom_a, self._odom_b = scn.robots.odom_noise
        self._sensor_std = scn.sensors.noise_std
        self._tide_speeds = np.array([TIDE_FACTORS[k] * world.thrust1 for k in _TIDE_ORDER])
        self._stack: WorldStack | None = None
        #: what the map / field queries go to: the World, or the WorldStack of all worlds
        self._geom: World | WorldStack = world
        self._n_src = world.n_sources
        if self.multi:
            self._stack = WorldStack(worlds)
            self._geom = self._stack
            self._n_src = self._stack.s_max
            self._current_dir = self._stack.current_dir  # (W, 2)
            self._tide_random = np.array([wd.tide == "random" for wd in worlds])
            self._tide_fixed = np.array(
                [0.0 if wd.tide == "random" else wd.tide_speeds[wd.tide] for wd in worlds])
            bcs = [wd.scenario.beacons for wd in worlds]
            self._bc_std = np.array([b.noise_std for b in bcs])[:, None, None]
            self._bc_outlier = np.array([b.outlier_prob for b in bcs])[:, None, None]
            self._bc_miss = np.array([b.miss_prob for b in bcs])[:, None, None]
            self._bc_ref = np.array([b.reference for b in bcs], dtype=np.int64)
            self._bc_max_range = np.array([wd.beacon_max_range for wd in worlds])[:, None, None]
        self.pose = np.zeros((self.n_worlds, self.n_robots, 3))
        self.odom = np.zeros_like(self.pose)
        self.gains = np.ones((self.n_worlds, self._n_src))
        self.confirmed = np.zeros((self.n_worlds, self._n_src), dtype=bool)
        self.tide_level = np.zeros(self.n_worlds)
        self.tick = 0
        self.reset()

    # ------------------------------------------------------------------ state

    @property
    def stack(self) -> WorldStack:
        """The :class:`WorldStack` of the W worlds: padded grids (M, rows_p, cols_p),
        ``map_index`` (W,), padded sources and beacons (built on first use for one World)."""
        if self._stack is None:
            self._stack = WorldStack(self.worlds)
        return self._stack

    @property
    def source_mask(self) -> np.ndarray:
        """(W, S) bool: True for a real source slot, False for a padded one (multi-map)."""
        if self.multi:
            return self.stack.source_mask
        return np.ones((self.n_worlds, self._n_src), dtype=bool)

    def cell_of(self, xy: np.ndarray) -> np.ndarray:
        """(W, ..., 2) points in m -> (W, ..., 2) int64 (col, row) of each world's cell.

        One World: ``world.cell_of`` (−1 off the map). Multi-map: the cell in the
        padded grid (the same as the world's own on its map; −1 outside the padded extent).
        """
        return self._geom.cell_of(xy)

    @property
    def time(self) -> float:
        """Simulated time in s since the last reset (tick · dt)."""
        return self.tick * self.world.dt

    @property
    def current(self) -> np.ndarray:
        """(W, 2) current velocity in m/s that the next step applies."""
        if self.multi:
            return self.tide_level[:, None] * self._current_dir
        return self.tide_level[:, None] * self.world.current_dir[None, :]

    def ground_truth(self) -> np.ndarray:
        """(W, R, 3) copy of the true poses (only the referee/recorder may see this)."""
        return self.pose.copy()

    def start_poses(self) -> np.ndarray:
        """(W, R, 3) every world's own start poses (``worlds[w].start_poses(R)``)."""
        R = self.n_robots
        if not self.multi:
            return np.broadcast_to(self.world.start_poses(R), (self.n_worlds, R, 3))
        per: dict[int, np.ndarray] = {}
        for wd in self.worlds:
            if id(wd) not in per:
                per[id(wd)] = np.asarray(wd.start_poses(R), dtype=float)
        return np.stack([per[id(wd)] for wd in self.worlds])

    def reset(self, starts: np.ndarray | None = None) -> None:
        """Put the robots at their start poses and clear gains, confirmations, odometry.

        ``starts``: None (the scenario's start poses, robots spread apart on
        free cells around a shared start; each world's own in multi-map mode),
        (R, 3) for every world, or (W, R, 3).
        Raises ``ValueError`` if a start is not on a free cell.
        """
        W, R = self.n_worlds, self.n_robots
        if starts is None:
            starts = self.world.start_poses(R) if not self.multi else self.start_poses()
        starts = np.asarray(starts, dtype=float)
        if starts.shape == (R, 3):
            starts = np.broadcast_to(starts, (W, R, 3))
        if starts.shape != (W, R, 3):
            raise ValueError(f"starts must have shape {(R, 3)} or {(W, R, 3)}, got {starts.shape}")
        if not np.all(np.isfinite(starts)):
            raise ValueError("starts must be finite")
        if not np.all(self._geom.is_free(starts[..., :2])):
            raise ValueError("every start must be on a free cell of the map")
        self.pose = np.array(starts, dtype=float)
        self.pose[..., 2] = wrap_angle(self.pose[..., 2])
        self.odom = self.pose.copy()
        self.gains = np.ones((W, self._n_src))
        self.confirmed = np.zeros((W, self._n_src), dtype=bool)
        self.tick = 0
        self.tide_level = self._draw_tide()

    def _draw_tide(self) -> np.ndarray:
        if self.multi:
            if np.any(self._tide_random):
                drawn = self._tide_speeds[self.rng.integers(0, len(_TIDE_ORDER), self.n_worlds)]
                return np.where(self._tide_random, drawn, self._tide_fixed)
            return self._tide_fixed.copy()
        tide = self.world.tide
        if tide == "random":
            return self._tide_speeds[self.rng.integers(0, len(_TIDE_ORDER), self.n_worlds)]
        return np.full(self.n_worlds, self.world.tide_speeds[tide])

    # ------------------------------------------------------------------ motion

    def step(self, cmd: np.ndarray) -> StepResult:
        """Advance every world by one tick.

        ``cmd``: (W, R, 2) or (R, 2) (same for every world): forward speed v in
        m/s and yaw rate ω in rad/s, clamped as the module doc says.
        """
        wd = self.world
        W, R = self.n_worlds, self.n_robots
        cmd = np.asarray(cmd, dtype=float)
        if cmd.shape == (R, 2):
            cmd = np.broadcast_to(cmd, (W, R, 2))
        if cmd.shape != (W, R, 2):
            raise ValueError(f"cmd must have shape {(W, R, 2)} or {(R, 2)}, got {cmd.shape}")
        cmd = np.where(np.isfinite(cmd), cmd, 0.0)
        if wd.thrust1 and wd.thrust2 and wd.max_omega:
            # == np.clip for nonzero bounds (signed zeros aside), at a fraction of its cost
            v = np.minimum(np.maximum(cmd[..., 0], -wd.thrust1), wd.thrust2)
            omega = np.minimum(np.maximum(cmd[..., 1], -wd.max_omega), wd.max_omega)
        else:
            v = np.clip(cmd[..., 0], -wd.thrust1, wd.thrust2)
            omega = np.clip(cmd[..., 1], -wd.max_omega, wd.max_omega)
        dt = wd.dt

        current = self.current  # (W, 2) acting this tick
        dtheta = omega * dt
        yaw = wrap_angle(self.pose[..., 2] + dtheta)
        self.pose[..., 2] = yaw
        d = v * dt  # signed body translation, m
        heading = np.empty((*yaw.shape, 2))  # (W, R, 2)
        heading[..., 0], heading[..., 1] = np.cos(yaw), np.sin(yaw)
        target = self.pose[..., :2] + (d[..., None] * heading + (current * dt)[:, None, :])

        # Map edge and obstacles do not depend on the other robots: all at once.
        geom = self._geom
        moved = geom.is_free(target) & ~geom.segment_blocked(self.pose[..., :2], target)  # (W, R)
        min_sep = 2.0 * wd.radius
        involved = self._robots_may_meet(target, min_sep) if R > 1 else None
        if involved is not None:
            # robots that can meet no one move on the map check alone, in bulk; the others
            # in index order (r sees the new positions of robots < r)
            alone = ~involved
            if np.count_nonzero(alone):
                self.pose[:, alone, :2] = np.where(moved[:, alone, None], target[:, alone],
                                                   self.pose[:, alone, :2])
            for r in np.flatnonzero(involved).tolist():
                p = self.pose[:, r, :2]
                q = target[:, r]
                others = self.pose[:, np.arange(R) != r, :2]  # (W, R-1, 2)
                d_new = np.hypot(q[:, None, 0] - others[..., 0], q[:, None, 1] - others[..., 1])
                d_old = np.hypot(p[:, None, 0] - others[..., 0], p[:, None, 1] - others[..., 1])
                moved[:, r] &= ~np.any((d_new < min_sep) & (d_new < d_old), axis=1)
                self.pose[:, r, :2] = np.where(moved[:, r, None], q, p)
        else:
            self.pose[..., :2] = np.where(moved[..., None], target, self.pose[..., :2])

        # Odometry: executed body motion only (no current), with noise.
        d_exec = np.where(moved, d, 0.0)
        dth = dtheta
        fx = d_exec
        fy = np.zeros_like(d_exec)
        if self._odom_a > 0.0 or self._odom_b > 0.0:
            z = self.rng.standard_normal((W, R, 3))
            ad = np.abs(d_exec)
            fx = fx + z[..., 0] * (self._odom_a * ad)
            fy = fy + z[..., 1] * (self._odom_a * ad)
            dth = dth + z[..., 2] * (self._odom_b * (np.abs(dtheta) + ad))
        oyaw = wrap_angle(self.odom[..., 2] + dth)
        c, s = np.cos(oyaw), np.sin(oyaw)
        self.odom[..., 0] += fx * c - fy * s
        self.odom[..., 1] += fx * s + fy * c
        self.odom[..., 2] = oyaw
        cd, sd = np.cos(dth), np.sin(dth)
        odom_delta = np.empty((W, R, 3))
        odom_delta[..., 0], odom_delta[..., 1] = fx * cd - fy * sd, fx * sd + fy * cd
        odom_delta[..., 2] = dth

        self.tick += 1
        self.tide_level = self._draw_tide()
        executed = np.empty((W, R, 2))
        executed[..., 0], executed[..., 1] = v, omega
        return StepResult(moved, odom_delta, executed, current)

    def _robots_may_meet(self, target: np.ndarray, min_sep: float) -> np.ndarray | None:
        """The robots that could end this tick closer than ``min_sep`` to another robot of
        their world: (R,) bool over all worlds, or None when no pair of any world can.

        Exact pre-check: robots i, j can only conflict if |p_i − p_j| < min_sep
        + |step_i| + |step_j|. When no pair can, the ordered per-robot loop
        would abort nothing and is skipped; a robot in no such pair (with a margin
        of 1 µm against rounding) can neither be stopped nor stop another, so only
        the others need the ordered loop.
        """
        p = self.pose[..., :2]
        reach = np.hypot(target[..., 0] - p[..., 0], target[..., 1] - p[..., 1])  # (W, R)
        diff = p[:, :, None, :] - p[:, None, :, :]
        gap = np.hypot(diff[..., 0], diff[..., 1]) - reach[:, :, None] - reach[:, None, :]
        gap[:, np.arange(gap.shape[1]), np.arange(gap.shape[1])] = np.inf
        if not np.any(gap < min_sep):
            return None
        return np.any(gap < min_sep + 1e-6, axis=(0, 2))

    # ------------------------------------------------------------------ sensors

    def sense_gradient(self) -> GradientBatch:
        """Read the K gradient rays and the centre sensor of every robot (§5.4.1).

        Rays point at ``sensors.ray_angles_deg`` relative to the heading; a
        ray's value is the concentration (with the current gains) at its end
        point, ``ray_length`` m away, plus N(0, sensors.noise_std).
        """
        wd = self.world
        K = wd.ray_angles.size
        ang = self.pose[..., 2:3] + wd.ray_angles  # (W, R, K)
        ends = self.pose[..., None, :2] + wd.ray_length * np.stack(
            [np.cos(ang), np.sin(ang)], axis=-1
        )
        geom = self._geom
        obstacle = ~geom.is_free(ends)
        pts = np.concatenate([ends, self.pose[..., None, :2]], axis=2)  # (W, R, K+1, 2)
        conc = geom.concentration(pts, self.gains)
        if self._sensor_std > 0.0:
            conc = conc + self._sensor_std * self.rng.standard_normal(conc.shape)
        rays = np.where(obstacle, np.nan, conc[..., :K])
        return GradientBatch(rays, obstacle, conc[..., K])

    def sense_beacons(self) -> np.ndarray:
        """(W, R, B) beacon readings in m; NaN = missed ping.

        ``range`` model: |p − b_i| + N(0, σ). ``tdoa`` model: (|p − b_i| −
        |p − b_ref|) + N(0, σ) for i ≠ ref and exactly 0 for the reference
        (a missed reference ping makes the whole reading NaN). With probability
        ``outlier_prob`` a reading is a reverberation outlier, uniform on
        [0, beacon_max_range] (range) or [−beacon_max_range, beacon_max_range]
        (tdoa); with probability ``miss_prob`` it is missed. The noise is not
        clipped (a range near a beacon can be slightly negative), so the
        likelihood is exactly Gaussian.

        Multi-map mode: (W, R, B_max), each world with its own beacons and
        noise parameters, NaN in the padded beacon slots.
        """
        if self.multi:
            return self._sense_beacons_multi()
        wd = self.world
        bc = wd.scenario.beacons
        diff = self.pose[..., None, :2] - wd.beacon_xy  # (W, R, B, 2)
        dist = np.hypot(diff[..., 0], diff[..., 1])
        shape = dist.shape
        ref = bc.reference
        if bc.model == "tdoa":
            val = dist - dist[..., ref : ref + 1]
        else:
            val = dist
        if bc.noise_std > 0.0:
            val = val + bc.noise_std * self.rng.standard_normal(shape)
        mr = wd.beacon_max_range
        if bc.outlier_prob > 0.0:
            out = self.rng.random(shape) < bc.outlier_prob
            lo = -mr if bc.model == "tdoa" else 0.0
            val = np.where(out, self.rng.uniform(lo, mr, shape), val)
        if bc.model == "tdoa":
            val[..., ref] = 0.0
        if bc.miss_prob > 0.0:
            miss = self.rng.random(shape) < bc.miss_prob
            if bc.model == "tdoa":
                miss = miss | miss[..., ref : ref + 1]
            val = np.where(miss, np.nan, val)
        return val

    def _sense_beacons_multi(self) -> np.ndarray:
        """:meth:`sense_beacons` for worlds with different beacons: (W, R, B_max)."""
        st = self.stack
        W, R = self.n_worlds, self.n_robots
        tdoa = self.world.scenario.beacons.model == "tdoa"
        diff = self.pose[..., None, :2] - st.beacon_xy[:, None]  # (W, R, B, 2)
        dist = np.hypot(diff[..., 0], diff[..., 1])
        shape = dist.shape
        ref = self._bc_ref[:, None, None]  # (W, 1, 1)
        wi, ri = np.arange(W)[:, None], np.arange(R)[None, :]
        val = dist - np.take_along_axis(dist, ref, axis=2) if tdoa else dist
        if np.any(self._bc_std > 0.0):
            val = val + self._bc_std * self.rng.standard_normal(shape)
        mr = self._bc_max_range
        if np.any(self._bc_outlier > 0.0):
            out = self.rng.random(shape) < self._bc_outlier
            lo = -mr if tdoa else np.zeros_like(mr)
            val = np.where(out, self.rng.uniform(lo, mr, shape), val)
        if tdoa:
            val[wi, ri, self._bc_ref[:, None]] = 0.0
        if np.any(self._bc_miss > 0.0):
            miss = self.rng.random(shape) < self._bc_miss
            if tdoa:
                miss = miss | np.take_along_axis(miss, ref, axis=2)
            val = np.where(miss, np.nan, val)
        return np.where(st.beacon_mask[:, None, :], val, np.nan)

    # ------------------------------------------------------------------ sources

    def confirm(self, w: int, xy: np.ndarray) -> int:
        """Confirm a source in world ``w`` at ``xy`` (2,) m.

        The nearest not-yet-confirmed source within ``mission.confirm_radius``
        gets gain ``mission.attenuation`` (§7.3) and is marked confirmed.
        Returns its index, or −1 if there is none (a false report).
        Multi-map mode: world ``w``'s own sources, radius and attenuation; padded
        source slots never confirm.
        """
        wd = self.worlds[w]
        mission = wd.scenario.mission
        xy = np.asarray(xy, dtype=float)
        if xy.shape != (2,) or not np.all(np.isfinite(xy)):
            return -1
        d = np.hypot(*(wd.source_xy - xy).T)
        cand = (~self.confirmed[w, : wd.n_sources]) & (d <= mission.confirm_radius)
        if not np.any(cand):
            return -1
        i = int(np.argmin(np.where(cand, d, np.inf)))
        self.gains[w, i] = mission.attenuation
        self.confirmed[w, i] = True
        return i
