"""Tables of ``msl-locbench`` (Markdown and CSV)."""

from __future__ import annotations

import math

import numpy as np

from msl_localization.locbench.stats import wilson

# Done-when thresholds of the new default (issue 11), checked by :func:`criteria_table`
TRACK_RATIO_MAX = 1.05  # median tracking RMSE <= 1.05 x the better of standard and kld
FIRST_RATIO_MAX = 0.9  # first-estimate error <= 0.9 x standard's
RECOVERY_MIN = 0.95  # recovers from the kidnapping in >= 95 % of runs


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
            "in 95 % ellipse | update ms |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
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
                f"{_fmt(r['ratio_to_ref'], 1)} | {_pct(r['in95'])} | {_fmt(r['update_ms'], 2)} |"
            )
        lines.append("")
    return "\n".join(lines)



def _pct(v: float, digits: int = 0) -> str:
    return "–" if math.isnan(v) else f"{100 * v:.{digits}f} %"


def calibration_table(summary: list[dict]) -> str:
    """Per setting, variant and N: how often the error lies inside the published ellipses.

    ``in 95 % ellipse``: error inside the χ²(2) 95 % ellipse of the
    published covariance (0.95 if calibrated); ``in 2σ``: inside the "2σ"
    ellipse (Mahalanobis distance ≤ 2; 0.865 if calibrated); the same for
    the particle set's own covariance (no floor), and for the first estimate
    alone.
    """
    lines = [
        "| setting | variant | N | in 95 % ellipse | in 2σ ellipse | without floor: in 95 % | "
        "first estimate in 95 % | without floor |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in summary:
        lines.append(
            f"| {r['setting']} | {r['variant']} | {r['n']} | {_pct(r['in95'], 1)} | "
            f"{_pct(r['in2sigma'], 1)} | {_pct(r['in95_particles'], 1)} | "
            f"{_pct(r['first_in95'])} | {_pct(r['first_in95_particles'])} |"
        )
    return "\n".join(lines) + "\n"


def criteria_table(summary: list[dict], candidate: str) -> tuple[str, bool]:
    """The done-when checks of ``candidate`` per setting and N, and whether all pass.

    Median tracking RMSE over the better (smaller) of ``standard`` and
    ``kld``; median first-estimate error over ``standard``'s; kidnap
    recovery rate with its Wilson 95 % interval (settings with a kidnapping).
    """
    by = {(r["setting"], r["variant"], r["n"]): r for r in summary}
    lines = [
        f"| setting | N | track median {candidate} / best of standard, kld | "
        f"err@0 {candidate} / standard | recovered (Wilson 95 %) |",
        "|---|---:|---:|---:|---:|",
    ]
    ok_all = True
    for setting, n in dict.fromkeys((r["setting"], r["n"]) for r in summary):
        c, s, k = (by.get((setting, v, n)) for v in (candidate, "standard", "kld"))
        if c is None or s is None or k is None:
            continue
        best = min(s["track_rmse_median_m"], k["track_rmse_median_m"])
        tr = c["track_rmse_median_m"] / best
        fr = c["initial_error_median_m"] / s["initial_error_median_m"]
        ok_t, ok_f = tr <= TRACK_RATIO_MAX + 1e-9, fr <= FIRST_RATIO_MAX + 1e-9
        rec = "–"
        ok_r = True
        if c["recovered_runs"] >= 0:
            lo, hi = wilson(c["recovered_runs"], c["runs"])
            ok_r = c["recovered_frac"] >= RECOVERY_MIN
            rec = (
                f"{c['recovered_runs']}/{c['runs']} ({100 * lo:.0f}–{100 * hi:.0f} %) "
                + ("ok" if ok_r else "MISSED")
            )
        ok_all &= ok_t and ok_f and ok_r
        lines.append(
            f"| {setting} | {n} | {tr:.2f} {'ok' if ok_t else 'MISSED'} | "
            f"{fr:.2f} {'ok' if ok_f else 'MISSED'} | {rec} |"
        )
    return "\n".join(lines) + "\n", ok_all


def paired_table(rows: list[dict], candidate: str, others: tuple[str, ...]) -> str:
    """Paired per-trajectory comparison of ``candidate`` against ``others``.

    Per setting and N: median over trajectories of the tracking-RMSE ratio
    (> 1 = candidate worse), in how many trajectories the candidate is
    better, the Wilcoxon signed-rank p-value (two-sided), and the medians of
    the first-estimate error.
    """
    from scipy.stats import wilcoxon

    idx = {(r["setting"], r["variant"], r["n"], r["traj"]): r for r in rows}
    lines = [
        f"| setting | N | {candidate} vs | median ratio | better in | Wilcoxon p | "
        "err@0 median m |",
        "|---|---:|---|---:|---:|---:|---|",
    ]
    combos = dict.fromkeys((r["setting"], r["n"]) for r in rows if r["variant"] == candidate)
    for setting, n in combos:
        for other in others:
            pairs = [
                (idx[(setting, candidate, n, t)], idx[(setting, other, n, t)])
                for (s_, v, n_, t) in idx
                if s_ == setting and v == candidate and n_ == n and (setting, other, n, t) in idx
            ]
            if not pairs:
                continue
            a = np.array([p[0]["track_rmse"] for p in pairs])
            b = np.array([p[1]["track_rmse"] for p in pairs])
            diff = a - b
            p = wilcoxon(a, b).pvalue if np.any(diff != 0) and len(a) > 1 else math.nan
            e0a = np.median([p_[0]["initial_error"] for p_ in pairs])
            e0b = np.median([p_[1]["initial_error"] for p_ in pairs])
            lines.append(
                f"| {setting} | {n} | {other} | {np.median(a / b):.2f} | "
                f"{int(np.sum(a < b))}/{len(a)} | {p:.1g} | {e0a:.2f} vs {e0b:.2f} |"
            )
    return "\n".join(lines) + "\n"
