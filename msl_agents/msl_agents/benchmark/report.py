"""Benchmark outputs: ``results.csv`` (one row per mission) and ``summary.md``."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from msl_agents.benchmark.stats import COLUMNS


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "" if v != v else f"{v:.6g}"
    return str(v)


def write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    """results.csv with :data:`~msl_agents.benchmark.stats.COLUMNS` (empty cell = NaN)."""
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([_fmt(r.get(c, "")) for c in COLUMNS])


def _num(v: float, digits: int = 2) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def _iqr(med: float, q1: float, q3: float, digits: int = 2) -> str:
    if med != med:
        return "–"
    return f"{med:.{digits}f} [{q1:.{digits}f}, {q3:.{digits}f}]"


TABLE_HEAD = ("| strategy | runs | P(fail) [95 % CI] | T all, s: median [IQR] | T / T_cov | "
              "T / T_lawnmower | precision | recall | loc. err, m | AUC F(t≤2T_cov) |\n"
              "|---|---:|---|---|---|---|---:|---:|---:|---:|\n")


def table(summary: list[dict[str, Any]], family: str, study: str = "main") -> str:
    """One markdown table: the strategies of ``family`` (``all`` = pooled)."""
    lines = [TABLE_HEAD]
    for s in summary:
        if s["family"] != family or s["study"] != study:
            continue
        lines.append(
            f"| {s['strategy']} | {s['n']} | {s['p_fail']:.2f} [{_num(s['p_fail_lo'])}, "
            f"{_num(s['p_fail_hi'])}] | {_iqr(s['t_med'], s['t_q1'], s['t_q3'], 0)} | "
            f"{_iqr(s['tcov_med'], s['tcov_q1'], s['tcov_q3'])} | "
            f"{_iqr(s['lm_med'], s['lm_q1'], s['lm_q3'])} | {_num(s['precision'])} | "
            f"{_num(s['recall'])} | {_num(s['matched_error_m'])} | {_num(s['auc_mean'], 3)} |\n")
    return "".join(lines)


def scaling_table(sc: list[dict[str, Any]]) -> str:
    """Markdown table of the scaling study."""
    lines = ["| strategy | n | successes/runs | T median, s | T(1)/T(n) | ideal n | √n |\n",
             "|---|---:|---:|---:|---:|---:|---:|\n"]
    for s in sc:
        lines.append(f"| {s['strategy']} | {s['n_search']} | {s['successes']}/{s['runs']} | "
                     f"{_num(s['t_med'], 0)} | {_num(s['speedup'])} | {s['ideal']:.0f} | "
                     f"{s['independent']:.2f} |\n")
    return "".join(lines)


def write_summary(path: Path, summary: list[dict[str, Any]], sc: list[dict[str, Any]],
                  meta: dict[str, Any]) -> None:
    """summary.md: settings, the pooled table, one table per family, the scaling study."""
    fams = sorted({s["family"] for s in summary if s["study"] == "main"} - {"all"})
    out = ["# Mission benchmark\n\n"]
    out.append("Settings: " + ", ".join(f"{k} = {v}" for k, v in meta.items()) + "\n\n")
    out.append(
        "P(fail): probability of not confirming every source within max_time, 95 % "
        f"{meta.get('interval', 'Wilson')} interval. Times over successes only: median "
        "[IQR]. T_cov = free area / (n_search · swath · thrust 1) with swath = "
        f"{meta.get('swath_m', 3.0):g} m (the ray fan's lateral span); T / T_lawnmower uses "
        "the lawnmower's time on the same world and seed (both successful). Precision / "
        "recall: the search agents' reports matched one-to-one to the true sources "
        "(Hungarian, within the confirm radius); loc. err: mean distance of matched "
        "pairs. AUC: area under the fraction of sources confirmed vs t / T_cov on "
        "[0, 2], normalised to 1.\n\n")
    out.append("## All families pooled\n\n" + table(summary, "all") + "\n")
    for f in fams:
        out.append(f"## {f}\n\n" + table(summary, f) + "\n")
    if sc:
        out.append("## Scaling (same worlds, 1, 2, 4, 8 search agents)\n\n"
                   + scaling_table(sc) + "\n")
    path.write_text("".join(out))
