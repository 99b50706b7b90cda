"""Per-run metrics and per-(setting, variant, N) summaries of ``msl-locbench``."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from msl_localization.filters import VARIANTS
from msl_localization.locbench.data import RunResult, Trajectories

TRACK_AFTER_S = 2.0  # tracking RMSE ignores the global-localization transient
CHI2_2D_95 = 5.991464547107979  # chi²(2) 95 % quantile: the 95 % error ellipse
CHI2_2D_2SIGMA = 4.0  # the "2σ" ellipse: holds 1 - e^-2 = 86.5 % of a calibrated Gaussian


def mahalanobis2(err_xy: np.ndarray, cov_xy: np.ndarray) -> np.ndarray:
    """Squared Mahalanobis distance ``(T,)`` of errors ``(T, 2)`` under ``(c_xx, c_xy, c_yy)``.

    ``inf`` where the covariance is singular (and the error not zero), NaN
    where it is unknown.
    """
    a, b, c = cov_xy[:, 0], cov_xy[:, 1], cov_xy[:, 2]
    e0, e1 = err_xy[:, 0], err_xy[:, 1]
    det = a * c - b * b
    q = c * e0 * e0 - 2.0 * b * e0 * e1 + a * e1 * e1
    moved = e0 * e0 + e1 * e1 > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        d2 = np.where(det > 0, q / np.where(det > 0, det, 1.0), np.where(moved, np.inf, 0.0))
    return np.where(np.isfinite(a), d2, np.nan)


def inside_fraction(d2: np.ndarray, limit: float) -> float:
    """Fraction of the known ``d2`` values ``<= limit`` (NaN if none is known)."""
    known = d2[~np.isnan(d2)]
    return float(np.mean(known <= limit)) if known.size else math.nan


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval (default 95 %) of a rate ``k / n``."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, mid - half), min(1.0, mid + half))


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
    exy = res.est[:t, :2] - truth[:t, :2]
    for name, cov in (("", res.cov_xy), ("_particles", res.particle_cov_xy)):
        if cov is None:
            d2 = np.full(t, np.nan)
        else:
            d2 = mahalanobis2(exy, cov[:t])
        out[f"in95{name}"] = inside_fraction(d2, CHI2_2D_95)
        out[f"in2sigma{name}"] = inside_fraction(d2, CHI2_2D_2SIGMA)
        out[f"first_in95{name}"] = float(d2[0] <= CHI2_2D_95) if not np.isnan(d2[0]) else math.nan
    return out



def _nanmedian(x: Sequence[float]) -> float:
    a = np.asarray(x, dtype=float)
    a = a[np.isfinite(a)]
    return float(np.median(a)) if a.size else math.nan


def _nanmean(x: Sequence[float]) -> float:
    a = np.asarray(x, dtype=float)
    a = a[np.isfinite(a)]
    return float(np.mean(a)) if a.size else math.nan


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
                "recovered_runs": int(np.sum(np.isfinite(rec))) if rs[0]["kidnap"] else -1,
                "in95": _nanmean([r["in95"] for r in rs]),
                "in2sigma": _nanmean([r["in2sigma"] for r in rs]),
                "first_in95": _nanmean([r["first_in95"] for r in rs]),
                "in95_particles": _nanmean([r["in95_particles"] for r in rs]),
                "first_in95_particles": _nanmean([r["first_in95_particles"] for r in rs]),
            }
        )
    return out

