"""msl-locbench: how good is each particle-filter variant, really? (§6.4, §6.5)

Simulates seeded trajectories with the project's world model
(:class:`msl_sim.batch.BatchSim`, all trajectories of a setting at once as
worlds of one batch), driven by a simple scripted wander controller, and runs
every filter variant at every particle budget on the same odometry and beacon
readings. No ROS graph: the cores are called directly.

Settings (each ``--trajectories`` seeded trajectories):

``walls``
    ``walls_30x20`` (§6.3, four corner beacons, range model σ = 0.2 m,
    5 % outliers, 2 % missed pings). At tick ``T`` (6 s) the robot is
    *kidnapped* (teleported at least 8 m away; odometry does not see it) and
    the run goes on for 8 s more. Accuracy metrics use ticks ``0 … T-1``; the
    recovery time uses the rest.
``tide``
    ``tide_world`` (§5.3.3–5.3.5): TDoA beacons, a medium current (0.5 m/s)
    the odometry does not see.
``outliers``
    ``walls_30x20`` with 30 % reverberation outliers and 10 % missed pings.

Per run (setting, variant, budget N, trajectory), against ground truth:
RMSE and maximum position error, tracking RMSE (after the first 2 s), time
until the error stays under one cell, the rates of Fig. 6.16 (estimate in an
obstacle / off the map while the robot is free = the thesis's "true
negative"; robot in an obstacle while the estimate is free = "false
positive", zero by construction here since the simulator never lets a robot
into an obstacle; estimate in the robot's cell = "true positive"), recovery
time after the kidnapping, and update time per step (predict + update, wall
clock). References for scale, on the same trajectories: the Cramér–Rao bound
of the beacon geometry for one reading (RMS over the run of
``sqrt(trace(CRB))``), and the ``standard`` filter with ``--ref-particles``
(100,000) on the first ``--ref-trajectories`` trajectories of each setting.

Budget: ``N`` particles per variant; ``preprocessed_triple`` spreads its four
start batches over the budget (``N/4`` each, ``N/4`` running); ``kld`` uses
``N`` as its maximum.

Outputs in ``--out``: ``runs.csv`` (one row per run), ``summary.csv`` and
``summary.md`` (per setting, variant, N), ``error_over_time.png``,
``trajectories_<setting>.png`` (belief vs truth of one long run routed from
the upper left to the lower right, in the style of Figs. 6.8–6.15).
``--quick`` runs a small version (< 30 s) for tests.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from msl_localization.errors import EXIT_INVALID_INPUT, MeasurementError
from msl_localization.filters import VARIANTS, FilterConfig, ParticleFilter
from msl_localization.models import BeaconReading, GridMap, MeasurementModel, position_crb

TRACK_AFTER_S = 2.0  # tracking RMSE ignores the global-localization transient


# ------------------------------------------------------------------ settings


@dataclass(frozen=True)
class Setting:
    """One benchmark setting: a scenario, optional changes, run length."""

    name: str
    scenario: str
    ticks: int  # accuracy window, ticks
    kidnap: bool = False  # if True, the run goes on for ``recovery_ticks`` after a teleport
    recovery_ticks: int = 80
    speed: float = 0.5  # forward command of the wander controller, m/s
    outlier_prob: float | None = None
    miss_prob: float | None = None


def settings(quick: bool) -> list[Setting]:
    """The three settings (short runs when ``quick``)."""
    t = 30 if quick else 60
    return [
        Setting("walls", "walls_30x20", t, kidnap=True, recovery_ticks=40 if quick else 80),
        Setting("tide", "tide_world", t, speed=1.0),
        Setting("outliers", "walls_30x20", t, speed=0.5, outlier_prob=0.3, miss_prob=0.1),
    ]


# --------------------------------------------------------------- trajectories


@dataclass
class Trajectories:
    """Simulated data of ``W`` trajectories of ``T + 1`` ticks (tick 0 = start)."""

    setting: Setting
    grid_map: GridMap
    dt: float
    truth: np.ndarray  # (W, T+1, 3)
    odom_delta: np.ndarray  # (W, T+1, 3); row 0 unused (zeros)
    values: np.ndarray  # (W, T+1, B) beacon values, NaN = missed
    beacon_xy: np.ndarray  # (B, 2)
    model: str
    std: float
    reference: int
    outlier_prob: float
    max_range: float
    kidnap_tick: int | None

    def readings(self, w: int) -> list[BeaconReading | None]:
        """The beacon readings of trajectory ``w``, one per tick; None where unusable
        (every ping missed, or the TDoA reference missed), as the node drops them."""
        out: list[BeaconReading | None] = []
        for k in range(self.values.shape[1]):
            try:
                out.append(
                    BeaconReading.make(
                        self.model,
                        self.beacon_xy,
                        self.values[w, k],
                        self.std,
                        self.reference,
                        self.outlier_prob,
                        self.max_range,
                    )
                )
            except MeasurementError:
                out.append(None)
        return out


def load_world(setting: Setting) -> Any:  # msl_sim.world.World, imported lazily
    """The :class:`msl_sim.world.World` of a setting (scenario with its changes)."""
    from msl_sim.scenario import find_scenario, load_scenario
    from msl_sim.world import World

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


# ---------------------------------------------------------------------- runs


@dataclass
class RunResult:
    """Per-tick estimates and timing of one filter run."""

    est: np.ndarray  # (T+1, 3)
    update_s: np.ndarray  # (T+1,) wall seconds of predict + update per tick
    n_particles: np.ndarray  # (T+1,)


def run_filter(
    tr: Trajectories,
    w: int,
    config: FilterConfig,
    rng: np.random.Generator,
    readings: list[BeaconReading | None] | None = None,
) -> RunResult:
    """Run one filter over trajectory ``w``: update at tick 0, then predict + update.

    ``readings``: ``tr.readings(w)``, passed in to build them once per trajectory.
    """
    if readings is None:
        readings = tr.readings(w)
    pf = ParticleFilter(tr.grid_map, config, rng)
    n = tr.truth.shape[1]
    est = np.full((n, 3), np.nan)
    times = np.zeros(n)
    counts = np.zeros(n, dtype=np.int64)
    last = np.array([tr.grid_map.width / 2, tr.grid_map.height / 2, 0.0])
    for k in range(n):
        reading = readings[k]
        t0 = time.perf_counter()
        if k:
            pf.predict(tr.odom_delta[w, k], tr.dt)
        if reading is not None:
            last = pf.update(reading).pose
        times[k] = time.perf_counter() - t0
        est[k] = last
        counts[k] = pf.particles.shape[0]
    return RunResult(est, times, counts)


def first_time_staying_below(err: np.ndarray, limit: float, dt: float) -> float:
    """Time (s, from the window's start) after which ``err`` stays ``< limit``; NaN if never."""
    above = np.flatnonzero(err >= limit)
    if above.size == 0:
        return 0.0
    if above[-1] == err.size - 1:
        return math.nan
    return float((above[-1] + 1) * dt)


def metrics(tr: Trajectories, w: int, res: RunResult) -> dict[str, float]:
    """Accuracy, Fig. 6.16 rates, recovery and timing of one run."""
    m = tr.grid_map
    t = tr.setting.ticks
    truth = tr.truth[w]
    err = np.hypot(*(res.est[:, :2] - truth[:, :2]).T)
    win = err[:t]
    track0 = round(TRACK_AFTER_S / tr.dt)
    est_free = m.is_free(res.est[:t, :2])
    true_free = m.is_free(truth[:t, :2])
    same_cell = np.all(m.cell_of(res.est[:t, :2]) == m.cell_of(truth[:t, :2]), axis=1)
    out = {
        "rmse": float(np.sqrt(np.mean(win**2))),
        "track_rmse": float(np.sqrt(np.mean(win[track0:] ** 2))),
        "max_error": float(win.max()),
        "initial_error": float(win[0]),  # belief after the first reading (global init)
        "final_error": float(win[-1]),
        "conv_time_s": first_time_staying_below(win, m.resolution, tr.dt),
        "belief_in_wall": float(np.mean(~est_free & true_free)),  # Fig. 6.16a "true negatives"
        "truth_in_wall": float(np.mean(est_free & ~true_free)),  # Fig. 6.16b "false positives"
        "same_cell": float(np.mean(same_cell)),  # Fig. 6.16c "true positives"
        "update_ms": float(np.median(res.update_s[1:]) * 1e3),
        "particles_mean": float(np.mean(res.n_particles)),
        "recovery_s": math.nan,
    }
    if tr.kidnap_tick is not None:
        post = err[tr.kidnap_tick :]
        out["recovery_s"] = first_time_staying_below(post, m.resolution, tr.dt)
    return out


# ------------------------------------------------------------------ summary


def _nanmedian(x: Sequence[float]) -> float:
    a = np.asarray(x, dtype=float)
    a = a[np.isfinite(a)]
    return float(np.median(a)) if a.size else math.nan


def summarize(rows: list[dict], refs: dict[str, dict[int, float]]) -> list[dict]:
    """One row per (setting, variant, N): means over trajectories and ratios."""
    keys = sorted(
        {(r["setting"], r["variant"], r["n"]) for r in rows},
        key=lambda k: (k[0], VARIANTS.index(k[1]) if k[1] in VARIANTS else 99, k[2]),
    )
    out = []
    for setting, variant, n in keys:
        rs = [r for r in rows if (r["setting"], r["variant"], r["n"]) == (setting, variant, n)]
        ref = refs.get(setting, {})
        on_ref = [r for r in rs if r["traj"] in ref]
        ref_ratio = math.nan
        if on_ref:
            own = np.mean([r["track_rmse"] for r in on_ref])
            ref_ratio = float(own / np.mean([ref[r["traj"]] for r in on_ref]))
        conv = np.array([r["conv_time_s"] for r in rs])
        rec = np.array([r["recovery_s"] for r in rs])
        out.append(
            {
                "setting": setting,
                "variant": variant,
                "n": n,
                "runs": len(rs),
                "rmse_m": float(np.mean([r["rmse"] for r in rs])),
                "track_rmse_m": float(np.mean([r["track_rmse"] for r in rs])),
                "track_rmse_median_m": float(np.median([r["track_rmse"] for r in rs])),
                "max_error_m": float(np.max([r["max_error"] for r in rs])),
                "initial_error_median_m": float(np.median([r["initial_error"] for r in rs])),
                "converged_frac": float(np.mean(np.isfinite(conv))),
                "conv_time_median_s": _nanmedian(conv),
                "belief_in_wall": float(np.mean([r["belief_in_wall"] for r in rs])),
                "truth_in_wall": float(np.mean([r["truth_in_wall"] for r in rs])),
                "same_cell": float(np.mean([r["same_cell"] for r in rs])),
                "recovered_frac": float(np.mean(np.isfinite(rec))) if rs[0]["kidnap"] else math.nan,
                "recovery_median_s": _nanmedian(rec),
                "update_ms": float(np.mean([r["update_ms"] for r in rs])),
                "particles_mean": float(np.mean([r["particles_mean"] for r in rs])),
                "crb_rms_m": float(np.mean([r["crb_rms"] for r in rs])),
                "ratio_to_crb": float(
                    np.mean([r["track_rmse"] for r in rs]) / np.mean([r["crb_rms"] for r in rs])
                ),
                "ratio_to_ref": ref_ratio,
            }
        )
    return out


def _fmt(v: object, digits: int = 2) -> str:
    if isinstance(v, float):
        if math.isnan(v):
            return "–"
        return f"{v:.{digits}f}"
    return str(v)


def markdown_table(summary: list[dict], refs: dict[str, dict[int, float]], ref_n: int) -> str:
    """The summary as a Markdown table (one per setting) plus the references."""
    lines: list[str] = []
    for setting in dict.fromkeys(r["setting"] for r in summary):
        rows = [r for r in summary if r["setting"] == setting]
        ref = refs.get(setting, {})
        ref_txt = (
            f"{np.mean(list(ref.values())):.3f} m over {len(ref)} trajectories"
            if ref
            else "not run"
        )
        lines += [
            f"### {setting}",
            "",
            f"CRB of one reading (RMS over the runs): {rows[0]['crb_rms_m']:.3f} m; "
            f"standard filter with {ref_n:,} particles, tracking RMSE: {ref_txt}.",
            "",
            "| variant | N | RMSE m | track RMSE m (median) | err@0 m | max err m | converged | "
            "t_conv s | in wall % | same cell % | recovered | t_rec s | ×CRB | ×ref | "
            "update ms |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for r in rows:
            lines.append(
                f"| {r['variant']} | {r['n']} | {_fmt(r['rmse_m'])} | "
                f"{_fmt(r['track_rmse_m'])} ({_fmt(r['track_rmse_median_m'])}) | "
                f"{_fmt(r['initial_error_median_m'])} | "
                f"{_fmt(r['max_error_m'], 1)} | {_fmt(100 * r['converged_frac'], 0)} % | "
                f"{_fmt(r['conv_time_median_s'], 1)} | {_fmt(100 * r['belief_in_wall'], 1)} | "
                f"{_fmt(100 * r['same_cell'], 0)} | "
                + (
                    f"{_fmt(100 * r['recovered_frac'], 0)} %"
                    if not math.isnan(r["recovered_frac"])
                    else "–"
                )
                + f" | {_fmt(r['recovery_median_s'], 1)} | {_fmt(r['ratio_to_crb'], 1)} | "
                f"{_fmt(r['ratio_to_ref'], 1)} | {_fmt(r['update_ms'], 2)} |"
            )
        lines.append("")
    return "\n".join(lines)


# -------------------------------------------------------------------- plots


def plot_errors(curves: dict, settings_: list[Setting], dt: float, n: int, path: Path) -> None:
    """Median and interquartile band of the error over time, per variant (budget ``n``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(settings_), figsize=(5 * len(settings_), 3.8), squeeze=False)
    for ax, st in zip(axes[0], settings_, strict=True):
        for variant in VARIANTS:
            e = curves.get((st.name, variant, n))
            if e is None:
                continue
            e = np.asarray(e)
            t = np.arange(e.shape[1]) * dt
            med = np.median(e, axis=0)
            lo, hi = np.percentile(e, [25, 75], axis=0)
            (line,) = ax.plot(t, med, label=variant, lw=1.4)
            ax.fill_between(t, lo, hi, color=line.get_color(), alpha=0.15, lw=0)
        if st.kidnap:
            ax.axvline(st.ticks * dt, color="k", ls=":", lw=1)
            ax.text(st.ticks * dt, ax.get_ylim()[1] * 0.9, " kidnapped", fontsize=8)
        ax.axhline(1.0, color="grey", lw=0.8, ls="--")
        ax.set_yscale("log")
        ax.set_title(f"{st.name} (N = {n})")
        ax.set_xlabel("time, s")
        ax.set_ylabel("position error, m (median, IQR)")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_trajectories(
    tr: Trajectories, w: int, runs: dict[str, np.ndarray], n: int, path: Path
) -> None:
    """Belief vs truth of one trajectory, one panel per variant (Figs. 6.8–6.15 style)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m = tr.grid_map
    t = tr.setting.ticks
    cols = min(3, len(runs))
    rows_ = math.ceil(len(runs) / cols)
    fig, axes = plt.subplots(rows_, cols, figsize=(5.2 * cols, 3.8 * rows_), squeeze=False)
    for ax in axes.ravel()[len(runs) :]:
        ax.axis("off")
    for ax, (variant, est) in zip(axes.ravel(), runs.items(), strict=False):
        ax.imshow(
            m.grid, origin="lower", cmap="Greys", extent=(0, m.width, 0, m.height), vmin=0, vmax=1.4
        )
        ax.plot(*tr.truth[w, :t, :2].T, color="tab:blue", lw=1.5, label="truth")
        ax.plot(*est[:t, :2].T, color="tab:red", lw=1.0, marker=".", ms=2, label="belief")
        ax.plot(*tr.truth[w, 0, :2], "o", color="tab:blue")
        ax.plot(*tr.truth[w, t - 1, :2], "s", color="tab:blue")
        err = np.hypot(*(est[:t, :2] - tr.truth[w, :t, :2]).T)
        ax.set_title(f"{variant} (N = {n}), RMSE {np.sqrt(np.mean(err**2)):.2f} m", fontsize=9)
        ax.set_xlim(0, m.width)
        ax.set_ylim(0, m.height)
        ax.set_aspect("equal")
    axes[0][0].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{tr.setting.name}: belief (red) vs truth (blue), start o, end ■")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --------------------------------------------------------------------- main


def base_config() -> FilterConfig:
    """Filter settings shared by every variant in the benchmark (the node's defaults)."""
    return FilterConfig(measurement=MeasurementModel())


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """Command-line options (argparse exits with code 2 on bad input)."""
    ap = argparse.ArgumentParser(prog="msl-locbench", description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="few short trajectories (< 30 s)")
    ap.add_argument("--trajectories", type=int, default=None, help="per setting (default 50)")
    ap.add_argument("--budgets", default=None, help="comma-separated N (default 250,1000,4000)")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--settings", default="walls,tide,outliers")
    ap.add_argument("--ref-particles", type=int, default=None, help="default 100000")
    ap.add_argument("--ref-trajectories", type=int, default=None, help="per setting (default 10)")
    ap.add_argument(
        "--jobs", type=int, default=None, help="worker processes (default 2; 1 with --quick)"
    )
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--out", type=Path, default=Path("locbench_out"))
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--no-progress", action="store_true")
    return ap.parse_args(argv)


@dataclass(frozen=True)
class Plan:
    """What one benchmark run covers (shared by the worker processes)."""

    variants: tuple[str, ...]
    budgets: tuple[int, ...]
    ref_n: int
    ref_traj: int
    seed: int
    plot_n: int  # budget of the plots


def run_trajectory(
    tr: Trajectories, si: int, w: int, plan: Plan
) -> tuple[list[dict], dict, float | None]:
    """Every variant and budget (and the reference, if due) on trajectory ``w``.

    Returns the result rows, the error curves keyed (setting, variant, N), the
    reference tracking RMSE (or None).
    Every run has its own Generator seeded from (seed, setting, w, variant, N).
    """
    base = base_config()
    st = tr.setting
    crb = crb_rms(tr, w)
    readings = tr.readings(w)
    rows: list[dict] = []
    curves: dict[tuple[str, str, int], np.ndarray] = {}
    for variant in plan.variants:
        vi = VARIANTS.index(variant)
        for n in plan.budgets:
            cfg = dataclasses.replace(base, variant=variant, n_particles=n)
            rng = np.random.default_rng([plan.seed, si, w, vi, n])
            res = run_filter(tr, w, cfg, rng, readings)
            rows.append(
                {
                    "setting": st.name,
                    "variant": variant,
                    "n": n,
                    "traj": w,
                    "kidnap": st.kidnap,
                    "crb_rms": crb,
                    **metrics(tr, w, res),
                }
            )
            curves[(st.name, variant, n)] = np.hypot(*(res.est[:, :2] - tr.truth[w, :, :2]).T)
    ref = None
    if w < plan.ref_traj:
        cfg = dataclasses.replace(base, variant="standard", n_particles=plan.ref_n)
        res = run_filter(tr, w, cfg, np.random.default_rng([plan.seed, si, w, 99]), readings)
        ref = metrics(tr, w, res)["track_rmse"]
    return rows, curves, ref


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``msl-locbench``; returns the exit code."""
    from concurrent.futures import ProcessPoolExecutor

    from tqdm import tqdm

    a = parse_args(argv)
    n_traj = a.trajectories or (2 if a.quick else 50)
    try:
        budgets = [int(x) for x in (a.budgets or "250,1000,4000").split(",") if x]
    except ValueError:
        print(f"msl-locbench: invalid input: budgets {a.budgets!r}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    variants = [v for v in a.variants.split(",") if v]
    ref_n = a.ref_particles or (5_000 if a.quick else 100_000)
    ref_traj = a.ref_trajectories if a.ref_trajectories is not None else (1 if a.quick else 10)
    jobs = a.jobs if a.jobs is not None else (1 if a.quick else 2)
    sts = [s for s in settings(a.quick) if s.name in a.settings.split(",")]
    bad = [v for v in variants if v not in VARIANTS]
    if bad or not sts or n_traj < 1 or jobs < 1 or any(b < 16 for b in budgets):
        print(
            f"msl-locbench: invalid input: variants {bad or 'ok'}, settings {a.settings!r}, "
            f"trajectories {n_traj}, jobs {jobs}, budgets {budgets} (each >= 16)",
            file=sys.stderr,
        )
        return EXIT_INVALID_INPUT
    a.out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    plan = Plan(
        tuple(variants),
        tuple(budgets),
        ref_n,
        min(ref_traj, n_traj),
        a.seed,
        1000 if 1000 in budgets else budgets[len(budgets) // 2],
    )
    trs = [simulate(st, n_traj, a.seed + 1000 * si) for si, st in enumerate(sts)]
    work = [(si, w) for si in range(len(sts)) for w in range(n_traj)]
    results: dict[tuple[int, int], tuple] = {}
    bar = tqdm(
        total=len(work), desc="msl-locbench", unit="traj", disable=a.no_progress, file=sys.stderr
    )
    if jobs == 1:
        for si, w in work:
            results[(si, w)] = run_trajectory(trs[si], si, w, plan)
            bar.update(1)
    else:
        with ProcessPoolExecutor(max_workers=jobs) as ex:
            futs = {ex.submit(run_trajectory, trs[si], si, w, plan): (si, w) for si, w in work}
            for fut in _as_completed(futs):
                results[futs[fut]] = fut.result()
                bar.update(1)
    bar.close()
    rows: list[dict] = []
    refs: dict[str, dict[int, float]] = {}
    curves: dict[tuple[str, str, int], list[np.ndarray]] = {}
    for si, w in work:  # deterministic order, whatever the completion order
        r_rows, r_curves, ref = results[(si, w)]
        rows += r_rows
        for k, e in r_curves.items():
            curves.setdefault(k, []).append(e)
        if ref is not None:
            refs.setdefault(sts[si].name, {})[w] = ref
    summary = summarize(rows, refs)
    with open(a.out / "runs.csv", "w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
        wr.writeheader()
        wr.writerows(rows)
    with open(a.out / "summary.csv", "w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=list(summary[0].keys()))
        wr.writeheader()
        wr.writerows(summary)
    elapsed = time.perf_counter() - t_start
    md = (
        f"msl-locbench: {n_traj} trajectories per setting, budgets {budgets}, seed {a.seed}, "
        f"{jobs} worker(s), {elapsed:.0f} s wall.\n\n" + markdown_table(summary, refs, ref_n)
    )
    (a.out / "summary.md").write_text(md)
    if not a.no_plots:
        plot_errors(curves, sts, trs[0].dt, plan.plot_n, a.out / "error_over_time.png")
        demo_lines = [
            "",
            f"Long routed runs (upper left to lower right, N = {plan.plot_n}): RMSE m per variant",
            "",
        ]
        for si, st in enumerate(sts):
            demo = simulate_route(
                st, (2.5, 17.5), (27.5, 2.5), 150 if a.quick else 1200, a.seed + 1000 * si
            )
            est = {}
            for variant in variants:
                cfg = dataclasses.replace(base_config(), variant=variant, n_particles=plan.plot_n)
                rng = np.random.default_rng([a.seed, si, 7, VARIANTS.index(variant)])
                est[variant] = run_filter(demo, 0, cfg, rng).est
            plot_trajectories(demo, 0, est, plan.plot_n, a.out / f"trajectories_{st.name}.png")
            rm = {
                v: float(np.sqrt(np.mean(np.sum((e[:, :2] - demo.truth[0, :, :2]) ** 2, axis=1))))
                for v, e in est.items()
            }
            demo_lines.append(
                f"- {st.name} ({demo.truth.shape[1] * demo.dt:.0f} s): "
                + ", ".join(f"{v} {r:.2f}" for v, r in rm.items())
            )
        md += "\n".join(demo_lines) + "\n"
        (a.out / "summary.md").write_text(md)
    print(md)
    print(
        f"wrote {a.out}/runs.csv, summary.csv, summary.md"
        + ("" if a.no_plots else ", error_over_time.png, trajectories_*.png")
    )
    return 0


def _as_completed(futs: dict) -> Any:
    from concurrent.futures import as_completed

    return as_completed(futs)


def main_cli() -> None:
    """Console-script wrapper: exit with :func:`main`'s code."""
    sys.exit(main())


if __name__ == "__main__":
    main_cli()
