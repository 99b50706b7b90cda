"""Tables of msl-optbench: the summary, table.md / anova.md (Tables 4.2–4.4 layout) and runs.csv."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from msl_agents.benchfuncs import get_function
from msl_agents.optbench.config import BenchConfig
from msl_agents.optbench.stats import anova_posthoc, compare_hyb_de
from msl_agents.optim.hybrid import ORDERINGS, ordering_label


def _fmt(v: float) -> str:
    if not np.isfinite(v):
        return str(v)
    if v == 0:
        return "0"
    if 1e-3 <= abs(v) < 1e6:
        return f"{v:.8g}"
    return f"{v:.4e}"


class _Rows:
    """Runs indexed by (function, algorithm)."""

    def __init__(self, rows: list[dict]) -> None:
        self.by: dict[tuple[str, str], list[dict]] = {}
        for r in rows:
            self.by.setdefault((r["function"], r["algorithm"]), []).append(r)

    def get(self, key: str, alg: str, field: str) -> np.ndarray:
        return np.array([r[field] for r in self.by.get((key, alg), [])], dtype=float)

    def evals(self, key: str, alg: str, budget: int) -> np.ndarray:
        """Evaluations until f* was reached; the budget for runs that never reached it."""
        return np.array(
            [
                r["evals_to_target"] if r["evals_to_target"] != "" else budget
                for r in self.by.get((key, alg), [])
            ],
            dtype=float,
        )


def summarize(rows: list[dict], cfg: BenchConfig) -> dict[str, Any]:
    """Per-function statistics, success counts, HYB vs DE, ANOVA results."""
    ix = _Rows(rows)
    per_fn: dict[str, Any] = {}
    solved = {a: 0 for a in cfg.algorithms}
    runs_ok = {a: 0 for a in cfg.algorithms}
    versus = {"win": 0, "tie": 0, "loss": 0}
    versus_list: dict[str, str] = {}
    for key in cfg.functions:
        bf = get_function(key)
        tol = bf.tolerance
        entry: dict[str, Any] = {"f_opt": bf.f_opt, "thesis_hyb": bf.thesis_hyb, "tol": tol}
        for a in cfg.algorithms:
            best = ix.get(key, a, "best_f")
            err = np.abs(ix.get(key, a, "error"))
            ok = int((err <= tol).sum())
            med_ok = bool(np.median(err) <= tol)
            solved[a] += int(med_ok)
            runs_ok[a] += ok
            ev = ix.evals(key, a, cfg.budget)
            entry[a] = {
                "mean": float(best.mean()),
                "median": float(np.median(best)),
                "std": float(best.std(ddof=1)) if best.size > 1 else 0.0,
                "reached": ok,
                "median_reaches": med_ok,
                "mean_evals": float(ev.mean()),
                "mean_wall_s": float(ix.get(key, a, "wall_s").mean()),
            }
        entry["anova_best"] = anova_posthoc(
            {a: ix.get(key, a, "best_f") for a in cfg.algorithms}
        )
        entry["anova_evals"] = anova_posthoc(
            {a: ix.evals(key, a, cfg.budget) for a in cfg.algorithms}
        )
        if "HYB" in cfg.algorithms and "DE" in cfg.algorithms:
            res = compare_hyb_de(
                ix.get(key, "HYB", "error"),
                ix.get(key, "DE", "error"),
                ix.get(key, "HYB", "best_f"),
                ix.get(key, "DE", "best_f"),
                tol,
            )
            versus[res] += 1
            versus_list[key] = res
        per_fn[key] = entry
    orderings_best = [0] * len(ORDERINGS)
    orderings_epoch = [0] * len(ORDERINGS)
    for r in rows:
        if r["algorithm"] != "HYB":
            continue
        if r["hyb_best_ordering"] not in ("", -1, "-1"):
            orderings_best[int(r["hyb_best_ordering"])] += 1
        for v in str(r["hyb_winning_orderings"]).split(";"):
            if v != "":
                orderings_epoch[int(v)] += 1
    wall_by_alg = {
        a: round(float(sum(ix.get(k, a, "wall_s").sum() for k in cfg.functions)), 2)
        for a in cfg.algorithms
    }
    return {
        "per_function": per_fn,
        "wall_s_by_algorithm": wall_by_alg,
        "solved": solved,
        "runs_reached": runs_ok,
        "hyb_vs_de": versus,
        "hyb_vs_de_by_function": versus_list,
        "orderings_best": orderings_best,
        "orderings_epoch_winners": orderings_epoch,
    }


def write_tables(summary: dict[str, Any], cfg: BenchConfig, out: Path, meta: dict) -> None:
    """Write ``table.md`` and ``anova.md``."""
    algs = list(cfg.algorithms)
    n = cfg.runs
    lines = [
        "# Table 4.2 (reproduced): mean of the best values over "
        f"{n} runs at {cfg.budget} evaluations",
        "",
        f"Seed {cfg.seed}; {meta['n_runs']} runs in {meta['wall_s']:.1f} s wall with "
        f"{cfg.workers} worker(s). A run reaches f* when |f − f*| <= 1e-4·max(1, |f*|).",
        "",
        "| F | " + " | ".join(algs) + " | HYB (thesis) | f(X*) | HYB reached |",
        "| --- | " + " | ".join("---" for _ in algs) + " | --- | --- | --- |",
    ]
    for key, e in summary["per_function"].items():
        cells = [_fmt(e[a]["mean"]) + ("" if e[a]["median_reaches"] else " ✗") for a in algs]
        hyb = f"{e['HYB']['reached']}/{n}" if "HYB" in algs else "-"
        lines.append(
            f"| {key} | " + " | ".join(cells) + f" | {_fmt(e['thesis_hyb'])} | "
            f"{_fmt(e['f_opt'])} | {hyb} |"
        )
    lines += [
        "",
        "✗: the median run does not reach f*.",
        "",
        f"## Runs reaching f* (of {n}) per function",
        "",
        "| F | " + " | ".join(algs) + " |",
        "| --- | " + " | ".join("---" for _ in algs) + " |",
    ]
    for key, e in summary["per_function"].items():
        lines.append(
            f"| {key} | "
            + " | ".join(
                f"**{e[a]['reached']}**" if e[a]["median_reaches"] else str(e[a]["reached"])
                for a in algs
            )
            + " |"
        )
    lines.append(
        "| solved (median run) | "
        + " | ".join(f"{summary['solved'][a]}/{len(cfg.functions)}" for a in algs)
        + " |"
    )
    lines += [
        "",
        "Bold: the median run reaches f*.",
        "",
        "## Mean evaluations until f* was reached (budget when never reached)",
        "",
        "| F | " + " | ".join(algs) + " |",
        "| --- | " + " | ".join("---" for _ in algs) + " |",
    ]
    for key, e in summary["per_function"].items():
        lines.append(f"| {key} | " + " | ".join(f"{e[a]['mean_evals']:.0f}" for a in algs) + " |")
    if summary["hyb_vs_de_by_function"]:
        v = summary["hyb_vs_de"]
        lines += [
            "",
            f"## HYB against DE: {v['win']} wins, {v['tie']} ties, {v['loss']} losses",
            "",
            "| F | " + " | ".join(summary["hyb_vs_de_by_function"]) + " |",
            "| --- | " + " | ".join("---" for _ in summary["hyb_vs_de_by_function"]) + " |",
            "| HYB vs DE | " + " | ".join(summary["hyb_vs_de_by_function"].values()) + " |",
        ]
    if "HYB" in algs:
        lines += [
            "",
            "## Fig. 4.2: which ordering produced each HYB run's best value",
            "",
            "| ordering | runs (best value found) | major epochs won |",
            "| --- | --- | --- |",
        ]
        for i in range(len(ORDERINGS)):
            lines.append(
                f"| {ordering_label(i)} | {summary['orderings_best'][i]} | "
                f"{summary['orderings_epoch_winners'][i]} |"
            )
    (out / "table.md").write_text("\n".join(lines) + "\n")

    alines = [
        "# One-way ANOVA with post-hoc tests (Tables 4.3–4.4 layout)",
        "",
        "A cell lists the algorithms that the column's algorithm beats significantly "
        "(α = 0.05, lower mean is better); `*` means none. P: the ANOVA p-value "
        "(`-----` when every group has zero variance).",
        "",
    ]
    for title, key_a in (
        ("Table 4.3: evaluations until f* (budget when not reached)", "anova_evals"),
        ("Table 4.4: best values", "anova_best"),
    ):
        for test in ("scheffe", "tukey"):
            tname = "Scheffé" if test == "scheffe" else "Tukey HSD"
            alines += [
                f"## {title}, {tname}",
                "",
                "| F | P-value | " + " | ".join(algs) + " |",
                "| --- | --- | " + " | ".join("---" for _ in algs) + " |",
            ]
            for key, e in summary["per_function"].items():
                res = e[key_a]
                p = res["p"]
                ptxt = "-----" if not np.isfinite(p) else f"{p:.4g}"
                cells = [", ".join(res[test][a]) or "*" for a in algs]
                alines.append(f"| {key} | {ptxt} | " + " | ".join(cells) + " |")
            alines.append("")
    (out / "anova.md").write_text("\n".join(alines))


def write_csv(rows: list[dict], path: Path) -> None:
    """Every run as one CSV row."""
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
