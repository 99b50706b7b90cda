"""Per-run metrics and per-(setting, variant, N) summaries of ``msl-locbench``."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from msl_localization.filters import VARIANTS
from msl_localization.locbench.data import RunResult, Trajectories

TRACK_AFTER_S = 2.0  # tracking RMSE ignores the global-localization transient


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

