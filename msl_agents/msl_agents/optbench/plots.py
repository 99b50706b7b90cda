"""Plots of msl-optbench: box plots per function and Fig. 4.2 (HYB orderings)."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from msl_agents.benchfuncs import get_function
from msl_agents.optbench.config import BenchConfig
from msl_agents.optbench.report import _Rows
from msl_agents.optim.hybrid import ORDERINGS, ordering_label


def _plot_function(args: tuple[str, list[str], list[np.ndarray], list[np.ndarray], Path]) -> None:
    """One box-plot PNG: |f − f*| and evaluations to f* per algorithm (a pool task)."""
    key, algs, errs, evals, path = args
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bf = get_function(key)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.6))
    a1.boxplot([np.maximum(e, 1e-16) for e in errs], tick_labels=algs)
    a1.set_yscale("log")
    a1.axhline(bf.tolerance, color="tab:red", lw=0.8, ls="--", label="tolerance")
    a1.set_ylabel("|f − f*| (floored at 1e-16)")
    a1.set_title(f"{key} {bf.name}: best value")
    a1.legend(loc="upper right", fontsize=7)
    a2.boxplot(evals, tick_labels=algs)
    a2.set_ylabel("evaluations until f*")
    a2.set_title(f"{key}: evaluations (budget when not reached)")
    for ax in (a1, a2):
        ax.tick_params(axis="x", labelsize=8)
    fig.subplots_adjust(left=0.07, right=0.99, bottom=0.1, top=0.91, wspace=0.22)
    fig.savefig(path, dpi=80)
    plt.close(fig)


def write_plots(rows: list[dict], summary: dict, cfg: BenchConfig, out: Path) -> None:
    """Box plots per function (|f − f*| and evaluations) and the Fig. 4.2 histogram;
    the box plots are drawn by ``cfg.workers`` processes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ix = _Rows(rows)
    box = out / "boxplots"
    box.mkdir(parents=True, exist_ok=True)
    algs = list(cfg.algorithms)
    jobs = [
        (
            key,
            algs,
            [np.abs(ix.get(key, a, "error")) for a in algs],
            [ix.evals(key, a, cfg.budget) for a in algs],
            box / f"{key}.png",
        )
        for key in cfg.functions
    ]
    if cfg.workers > 1 and len(jobs) > 2:
        with ProcessPoolExecutor(max_workers=cfg.workers) as pool:
            list(pool.map(_plot_function, jobs))
    else:
        for job in jobs:
            _plot_function(job)
    if "HYB" in algs:
        fig, ax = plt.subplots(figsize=(8, 3.6))
        labels = [ordering_label(i) for i in range(len(ORDERINGS))]
        pos = np.arange(len(labels))
        ax.bar(pos - 0.2, summary["orderings_best"], 0.4, label="run's best value found")
        ax.bar(pos + 0.2, summary["orderings_epoch_winners"], 0.4, label="major epochs won")
        ax.set_xticks(pos, labels, fontsize=8)
        ax.set_ylabel("count")
        ax.set_title("Fig. 4.2: HYB orderings responsible for the optimum (all functions)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "fig42_orderings.png", dpi=90)
        plt.close(fig)
