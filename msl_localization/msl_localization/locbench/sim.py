"""Benchmark settings and simulated trajectories of ``msl-locbench``.

The trajectories come from the project's world model
(:class:`msl_sim.batch.BatchSim`, imported lazily: this is an offline tool):
all trajectories of a setting are worlds of one batch, driven by a scripted
wander controller, plus one long run routed across the map for the figures.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from msl_localization.locbench.data import Setting, Trajectories
from msl_localization.models import BeaconReading, GridMap, position_crb


def generated_settings(spec: str, quick: bool) -> list[Setting]:
    """Settings on generated worlds, ``spec`` = ``"family:seed,family:seed"``.

    Each is run like ``walls`` (kidnapped after the accuracy window) with the
    world's own beacons; for checks on worlds the filters were never tuned on
    (use validation seeds, ``msl_sim.scenario.generate.VALIDATION_SEEDS``).
    Raises ValueError for a malformed spec.
    """
    out = []
    t = 30 if quick else 60
    for item in (x for x in spec.split(",") if x):
        family, _, seed = item.partition(":")
        out.append(Setting(f"{family}-{int(seed)}", f"generated:{family}", t, kidnap=True,
                           recovery_ticks=40 if quick else 80, family=family,
                           world_seed=int(seed), route=False))
    return out


def settings(quick: bool) -> list[Setting]:
    """The three settings (short runs when ``quick``)."""
    t = 30 if quick else 60
    return [
        Setting("walls", "walls_30x20", t, kidnap=True, recovery_ticks=40 if quick else 80),
        Setting("tide", "tide_world", t, speed=1.0),
        Setting("outliers", "walls_30x20", t, speed=0.5, outlier_prob=0.3, miss_prob=0.1),
    ]


# --------------------------------------------------------------- trajectories


def load_world(setting: Setting) -> Any:  # msl_sim.world.World, imported lazily
    """The :class:`msl_sim.world.World` of a setting (scenario with its changes)."""
    from msl_sim.scenario import find_scenario, load_scenario
    from msl_sim.world import World

    if setting.family is not None:
        from msl_sim.scenario.generate import generate_scenario

        scn = generate_scenario(setting.family, setting.world_seed)
    else:
        scn = load_scenario(find_scenario(setting.scenario))
    changes = {}
    if setting.outlier_prob is not None:
        changes["outlier_prob"] = setting.outlier_prob
    if setting.miss_prob is not None:
        changes["miss_prob"] = setting.miss_prob
    if changes:
        scn = dataclasses.replace(scn, beacons=dataclasses.replace(scn.beacons, **changes))
    return World(scn)


def _random_free_poses(world: Any, n: int, rng: np.random.Generator) -> np.ndarray:
    """``(n, 3)`` poses at random reachable free cells (cell centre ± 0.3 m)."""
    cells = np.argwhere(world.reachable_mask & world.free_mask)  # (K, 2) row, col
    pick = cells[rng.integers(0, len(cells), n)]
    xy = (pick[:, ::-1] + 0.5 + rng.uniform(-0.3, 0.3, (n, 2))) * world.resolution
    return np.column_stack([xy, rng.uniform(-np.pi, np.pi, n)])


def _trajectories(world: Any, setting: Setting, truth: np.ndarray, delta: np.ndarray,
                  values: np.ndarray, kidnap_tick: int | None) -> Trajectories:
    """Bundle simulated (T, 3) / (T, 3) / (T, B) arrays per trajectory with the world's
    map and beacon model."""
    scn = world.scenario
    return Trajectories(
        setting=setting,
        grid_map=GridMap(world.grid, world.resolution),
        dt=world.dt,
        truth=truth,
        odom_delta=delta,
        values=values,
        beacon_xy=np.array(world.beacon_xy),
        model=scn.beacons.model,
        std=scn.beacons.noise_std,
        reference=scn.beacons.reference,
        outlier_prob=scn.beacons.outlier_prob,
        max_range=world.beacon_max_range,
        kidnap_tick=kidnap_tick,
    )


def simulate(setting: Setting, n_traj: int, seed: int) -> Trajectories:
    """Drive ``n_traj`` robots (one per world of a BatchSim) with a wander controller."""
    from msl_sim.batch import BatchSim

    world = load_world(setting)
    rng = np.random.default_rng([seed, 0x5EED])
    sim = BatchSim(world, n_worlds=n_traj, n_robots=1, rng=np.random.default_rng([seed, 1]))
    sim.reset(_random_free_poses(world, n_traj, rng)[:, None, :])
    total = setting.ticks + (setting.recovery_ticks if setting.kidnap else 0)
    kidnap_tick = setting.ticks if setting.kidnap else None
    W = n_traj
    truth = np.zeros((W, total + 1, 3))
    delta = np.zeros((W, total + 1, 3))
    values = np.zeros((W, total + 1, len(world.beacon_xy)))
    truth[:, 0] = sim.pose[:, 0]
    values[:, 0] = sim.sense_beacons()[:, 0]
    turn_dir = rng.choice([-1.0, 1.0], W)
    wander = np.zeros(W)
    blocked_prev = np.zeros(W, dtype=bool)
    look = 1.2  # m
    for k in range(1, total + 1):
        pose = sim.pose[:, 0]
        ahead = pose[:, :2] + look * np.column_stack([np.cos(pose[:, 2]), np.sin(pose[:, 2])])
        blocked = ~world.is_free(ahead)
        new = blocked & ~blocked_prev
        turn_dir = np.where(new, rng.choice([-1.0, 1.0], W), turn_dir)
        wander = 0.9 * wander + rng.normal(0.0, 0.25, W)
        omega = np.where(blocked, turn_dir * world.max_omega, np.clip(wander, -0.6, 0.6))
        v = np.where(blocked, 0.1 * setting.speed, setting.speed)
        res = sim.step(np.column_stack([v, omega])[:, None, :])
        blocked_prev = blocked | ~res.moved[:, 0]
        if kidnap_tick is not None and k == kidnap_tick:
            here = sim.pose[:, 0, :2].copy()
            cand = _random_free_poses(world, 64 * W, rng).reshape(W, 64, 3)
            far = np.hypot(*(cand[..., :2] - here[:, None, :]).transpose(2, 0, 1)) >= 8.0
            choice = np.argmax(far, axis=1)  # first far candidate (always exists in practice)
            sim.pose[:, 0, :2] = cand[np.arange(W), choice, :2]
        truth[:, k] = sim.pose[:, 0]
        delta[:, k] = res.odom_delta[:, 0]
        values[:, k] = sim.sense_beacons()[:, 0]
    return _trajectories(world, setting, truth, delta, values, kidnap_tick)


def simulate_route(
    setting: Setting,
    start: tuple[float, float],
    goal: tuple[float, float],
    max_ticks: int,
    seed: int,
) -> Trajectories:
    """One trajectory routed from ``start`` to ``goal`` (Figs. 6.8–6.15: upper left to
    lower right), driven on ground truth by the project's waypoint follower."""
    from msl_runtime.waypoints import FollowerConfig, GridRouter, WaypointFollower
    from msl_sim.batch import BatchSim

    world = load_world(setting)
    sim = BatchSim(world, n_worlds=1, n_robots=1, rng=np.random.default_rng([seed, 2]))
    sim.reset(np.array([[start[0], start[1], 0.0]]))
    # the grid route itself as waypoints (cell centres), followed leg by leg
    route = GridRouter(world.grid, world.resolution).route(np.array(start), np.array(goal))
    follower = WaypointFollower(
        np.asarray(route, dtype=float),
        None,
        FollowerConfig(speed=setting.speed, max_yaw_rate=world.max_omega),
    )
    truth, delta, values = [sim.pose[0, 0].copy()], [np.zeros(3)], [sim.sense_beacons()[0, 0]]
    for _ in range(max_ticks):
        x, y, yaw = sim.pose[0, 0]
        v, om = follower.command(x, y, yaw)
        if follower.done:
            break
        res = sim.step(np.array([[[v, om]]]))
        truth.append(sim.pose[0, 0].copy())
        delta.append(res.odom_delta[0, 0])
        values.append(sim.sense_beacons()[0, 0])
    return _trajectories(world, dataclasses.replace(setting, ticks=len(truth), kidnap=False),
                         np.array(truth)[None], np.array(delta)[None], np.array(values)[None],
                         None)


def crb_rms(tr: Trajectories, w: int) -> float:
    """RMS over the accuracy window of ``sqrt(trace(CRB))`` of one reading (all beacons)."""
    b = len(tr.beacon_xy)
    vals = np.zeros(b)  # only presence matters for the bound
    template = BeaconReading(
        tr.model,
        tr.beacon_xy,
        vals,
        np.full(b, tr.std),
        tr.reference,
        tr.outlier_prob,
        tr.max_range,
    )
    crb = position_crb(tr.truth[w, : tr.setting.ticks, :2], template, None)
    return float(np.sqrt(np.mean(np.trace(crb, axis1=1, axis2=2))))


