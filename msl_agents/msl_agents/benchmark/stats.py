"""Benchmark statistics: per-mission metrics and per (strategy, family) summaries.

Protocol (OTTO's: a mean over runs that often fail means nothing):

* **failure probability** within max_time with a 95 % interval (Wilson score
  by default, Clopper-Pearson on request; ``scipy.stats.binomtest``);
* over **successes only**: median and IQR of the time to all sources, raw
  (s), over the coverage bound T_cov (free area / (n_search · swath ·
  thrust 1), swath = the ray fan's lateral span, 3 m by default) and over the
  lawnmower's time on the same world (same scenario and seed);
* **declarations**: the search agents' reports matched one-to-one to the true
  sources (Hungarian matching, ``scipy.optimize.linear_sum_assignment``; a
  pair counts when closer than the confirm radius): precision, recall and
  the matched localization error, so duplicates (two robots reporting one
  source) count against a strategy;
* **AUC**: the area under F(t), the fraction of sources confirmed by time t,
  over t / T_cov in [0, 2], normalised to [0, 1] (1 = every source at once).
"""

from __future__ import annotations

import math
from collections import defaultdict
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.stats import binomtest

#: AUC horizon in units of T_cov.
AUC_HORIZON = 2.0


def match_declarations(declared: np.ndarray, truth: np.ndarray,
                       radius: float) -> tuple[int, float]:
    """(true positives, mean matched error m) of declared (D, 2) vs true (S, 2) positions.

    One-to-one Hungarian matching on distance; pairs farther than ``radius``
    do not count. The error is NaN without a match.
    """
    if len(declared) == 0 or len(truth) == 0:
        return 0, math.nan
    d = np.hypot(declared[:, None, 0] - truth[None, :, 0], declared[:, None, 1] - truth[None, :, 1])
    rows, cols = linear_sum_assignment(d)
    ok = d[rows, cols] <= radius
    tp = int(ok.sum())
    return tp, float(d[rows, cols][ok].mean()) if tp else math.nan


def found_times(rep: dict[str, Any]) -> list[float]:
    """Sorted confirmation times (s) of the true sources confirmed in a report."""
    return sorted(s["confirmed_at_s"] for s in rep["sources"] if s["confirmed_at_s"] is not None)


def auc(times: list[float], n_sources: int, t_cov: float, horizon: float = AUC_HORIZON) -> float:
    """∫ F(t) d(t / T_cov) over [0, horizon] / horizon, F the fraction confirmed by t."""
    if n_sources == 0 or t_cov <= 0:
        return math.nan
    end = horizon * t_cov
    return float(sum(max(0.0, end - t) for t in times) / (n_sources * end))


def mission_row(rep: dict[str, Any]) -> dict[str, Any]:
    """One results.csv row from a mission report (see :data:`COLUMNS`)."""
    times = found_times(rep)
    n_src = len(rep["sources"])
    success = bool(rep["success"])
    t_all = max(times) if success and times else math.nan
    errs = [s["error_m"] for s in rep["sources"] if s["error_m"] is not None]
    decl = np.array([[d["x"], d["y"]] for d in rep.get("declared", [])]).reshape(-1, 2)
    truth = np.array([[s["x"], s["y"]] for s in rep["sources"]]).reshape(-1, 2)
    tp, merr = match_declarations(decl, truth, rep.get("confirm_radius", 1.0))
    t_cov = rep.get("t_cov_s", math.nan)
    return {
        "scenario": rep["scenario"], "family": rep.get("family", ""),
        "strategy": rep.get("strategy", ""), "seed": rep.get("mission_seed", rep["seed"]),
        "success": success, "termination": rep["termination"],
        "sim_time_s": rep["sim_time_s"], "time_all_sources_s": t_all,
        "sources_total": n_src, "sources_confirmed": rep["sources_confirmed"],
        "false_reports": rep["false_reports"],
        "false_confirmations": rep["false_confirmations"], "coverage": rep["coverage"],
        "mean_report_error_m": float(np.mean(errs)) if errs else math.nan,
        "path_length_m": rep.get("path_length_m", math.nan),
        "study": rep.get("study", "main"), "n_search": rep.get("n_search", 0),
        "t_cov_s": t_cov, "max_time_s": rep.get("max_time_s", math.nan),
        "time_over_tcov": t_all / t_cov if t_cov else math.nan,
        "declared": len(decl), "true_matches": tp,
        "precision": tp / len(decl) if len(decl) else math.nan,
        "recall": tp / n_src if n_src else math.nan, "matched_error_m": merr,
        "auc": auc(times, n_src, t_cov), "found_times_s": " ".join(f"{t:.2f}" for t in times),
        "localization": rep.get("localization", "perfect"),
        "batch_seed": rep.get("batch_seed", rep["seed"]), "world_index": rep.get("world_index", 0),
        "batch_wall_s": rep.get("batch_wall_s", math.nan),
        "cpu_s": rep.get("batch_cpu_s", math.nan) / max(rep.get("batch_size", 1), 1),
        "batch_ticks": rep.get("batch_ticks", rep["ticks"]),
    }


#: results.csv columns, in order (the issue's first, then the extra ones).
COLUMNS = ("scenario", "family", "strategy", "seed", "success", "termination", "sim_time_s",
           "time_all_sources_s", "sources_total", "sources_confirmed", "false_reports",
           "false_confirmations", "coverage", "mean_report_error_m", "path_length_m", "study",
           "n_search", "t_cov_s", "max_time_s", "time_over_tcov", "time_over_lawnmower",
           "declared", "true_matches", "precision", "recall", "matched_error_m", "auc",
           "found_times_s", "localization", "batch_seed", "world_index", "batch_wall_s",
           "cpu_s", "batch_ticks")


def add_lawnmower_ratio(rows: list[dict[str, Any]]) -> None:
    """Set ``time_over_lawnmower`` on every row whose world the lawnmower solved too."""
    ref = {(r["study"], r["scenario"], r["seed"]): r["time_all_sources_s"]
           for r in rows if r["strategy"] == "lawnmower"}
    for r in rows:
        t_lm = ref.get((r["study"], r["scenario"], r["seed"]), math.nan)
        ok = r["success"] and t_lm == t_lm and t_lm > 0  # NaN-safe
        r["time_over_lawnmower"] = r["time_all_sources_s"] / t_lm if ok else math.nan


def proportion_ci(k: int, n: int, method: str = "wilson") -> tuple[float, float]:
    """95 % interval of a binomial proportion k / n (``wilson`` or ``exact`` = Clopper-Pearson)."""
    if n == 0:
        return math.nan, math.nan
    ci = binomtest(k, n).proportion_ci(0.95, method=method)
    return float(ci.low), float(ci.high)


def _quartiles(x: list[float]) -> tuple[float, float, float]:
    v = np.array([a for a in x if a == a], dtype=float)
    if v.size == 0:
        return math.nan, math.nan, math.nan
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return float(med), float(q1), float(q3)


def summarise(rows: list[dict[str, Any]], ci_method: str = "wilson") -> list[dict[str, Any]]:
    """Per (study, family, strategy) summary rows, plus family ``all`` per strategy."""
    groups: dict[tuple[str, str, str], list[dict]] = defaultdict(list)
    for r in rows:
        groups[(r["study"], r["family"], r["strategy"])].append(r)
        groups[(r["study"], "all", r["strategy"])].append(r)
    out = []
    for (study, fam, strat), rs in sorted(groups.items()):
        n = len(rs)
        fails = sum(not r["success"] for r in rs)
        lo, hi = proportion_ci(fails, n, ci_method)
        ok = [r for r in rs if r["success"]]
        t = _quartiles([r["time_all_sources_s"] for r in ok])
        tc = _quartiles([r["time_over_tcov"] for r in ok])
        tl = _quartiles([r.get("time_over_lawnmower", math.nan) for r in ok])
        decl = sum(r["declared"] for r in rs)
        tp = sum(r["true_matches"] for r in rs)
        src = sum(r["sources_total"] for r in rs)
        errs = [r["matched_error_m"] * r["true_matches"] for r in rs if r["true_matches"]]
        aucs = np.array([r["auc"] for r in rs], dtype=float)
        out.append({
            "study": study, "family": fam, "strategy": strat, "n": n, "failures": fails,
            "p_fail": fails / n, "p_fail_lo": lo, "p_fail_hi": hi, "successes": len(ok),
            "t_med": t[0], "t_q1": t[1], "t_q3": t[2],
            "tcov_med": tc[0], "tcov_q1": tc[1], "tcov_q3": tc[2],
            "lm_med": tl[0], "lm_q1": tl[1], "lm_q3": tl[2],
            "precision": tp / decl if decl else math.nan, "recall": tp / src if src else math.nan,
            "matched_error_m": sum(errs) / tp if tp else math.nan,
            "auc_mean": float(np.nanmean(aucs)) if np.isfinite(aucs).any() else math.nan,
            "auc_se": float(np.nanstd(aucs, ddof=1) / math.sqrt(np.isfinite(aucs).sum()))
            if np.isfinite(aucs).sum() > 1 else math.nan,
            "false_reports_mean": float(np.mean([r["false_reports"] for r in rs])),
            "found_fraction": sum(r["sources_confirmed"] for r in rs) / src if src else math.nan,
        })
    return out


def scaling(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Scaling study: per strategy and team size n, median time to all sources (successes)
    and the speed-up T(1) / T(n) against the ideal n and the independent-searcher √n."""
    by: dict[tuple[str, int], list[float]] = defaultdict(list)
    count: dict[tuple[str, int], list[int]] = defaultdict(lambda: [0, 0])
    for r in rows:
        if r["study"] != "scaling":
            continue
        key = (r["strategy"], int(r["n_search"]))
        count[key][1] += 1
        if r["success"]:
            by[key].append(r["time_all_sources_s"])
            count[key][0] += 1
    out = []
    for strat in sorted({k[0] for k in count}):
        t1 = float(np.median(by[(strat, 1)])) if by.get((strat, 1)) else math.nan
        for n in sorted(k[1] for k in count if k[0] == strat):
            tn = float(np.median(by[(strat, n)])) if by.get((strat, n)) else math.nan
            out.append({"strategy": strat, "n_search": n, "successes": count[(strat, n)][0],
                        "runs": count[(strat, n)][1], "t_med": tn,
                        "speedup": t1 / tn if tn == tn and t1 == t1 else math.nan,
                        "ideal": float(n), "independent": math.sqrt(n)})
    return out


def fraction_curve(rows: list[dict[str, Any]], grid: np.ndarray) -> np.ndarray:
    """Mean F(t) over missions on ``grid`` (t / T_cov): the fraction of sources confirmed."""
    if not rows:
        return np.full(grid.shape, np.nan)
    acc = np.zeros(grid.shape)
    for r in rows:
        times = [float(x) for x in str(r["found_times_s"]).split()] if r["found_times_s"] else []
        t = np.array(times) / r["t_cov_s"]
        acc += (t[None, :] <= grid[:, None]).sum(axis=1) / max(r["sources_total"], 1)
    return acc / len(rows)
