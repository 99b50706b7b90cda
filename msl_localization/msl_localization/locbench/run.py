"""Running the filters of ``msl-locbench`` over simulated trajectories."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from msl_localization.filters import VARIANTS, FilterConfig, ParticleFilter
from msl_localization.locbench.data import RunResult, Trajectories
from msl_localization.locbench.sim import crb_rms
from msl_localization.locbench.stats import metrics
from msl_localization.models import BeaconReading, MeasurementModel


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
    cov = np.full((n, 3), np.nan)
    pcov = np.full((n, 3), np.nan)
    times = np.zeros(n)
    counts = np.zeros(n, dtype=np.int64)
    last = np.array([tr.grid_map.width / 2, tr.grid_map.height / 2, 0.0])
    last_c = last_p = (np.nan, np.nan, np.nan)
    for k in range(n):
        reading = readings[k]
        t0 = time.perf_counter()
        if k:
            pf.predict(tr.odom_delta[w, k], tr.dt)
        if reading is not None:
            e = pf.update(reading)
            times[k] = time.perf_counter() - t0
            last = e.pose
            c = e.cov
            last_c = (c[0, 0], c[0, 1], c[1, 1])
            p = e.particle_cov if e.particle_cov is not None else c
            last_p = (p[0, 0], p[0, 1], p[1, 1])
        else:
            times[k] = time.perf_counter() - t0
        est[k] = last
        cov[k] = last_c
        pcov[k] = last_p
        counts[k] = pf.particles.shape[0]
    return RunResult(est, times, counts, cov, pcov)


def base_config() -> FilterConfig:
    """Filter settings shared by every variant in the benchmark (the node's defaults)."""
    return FilterConfig(measurement=MeasurementModel())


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
