"""Tables of ``msl-locbench`` (Markdown and CSV)."""

from __future__ import annotations

import math

import numpy as np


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

