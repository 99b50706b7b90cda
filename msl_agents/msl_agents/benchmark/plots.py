"""Benchmark plots: fraction of sources found vs t / T_cov, success rates, scaling."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from msl_agents.benchmark.stats import AUC_HORIZON, fraction_curve


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def fraction_found(rows: list[dict[str, Any]], path: Path) -> None:
    """One panel per family: mean fraction of sources confirmed vs t / T_cov per strategy."""
    plt = _plt()
    main = [r for r in rows if r["study"] == "main"]
    fams = sorted({r["family"] for r in main})
    strats = sorted({r["strategy"] for r in main})
    if not fams:
        return
    cols = min(4, len(fams))
    nrows = math.ceil(len(fams) / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4 * cols, 3.2 * nrows), squeeze=False)
    grid = np.linspace(0.0, AUC_HORIZON, 201)
    for ax, fam in zip(axes.ravel(), fams, strict=False):
        for s in strats:
            rs = [r for r in main if r["family"] == fam and r["strategy"] == s]
            if rs:
                ax.plot(grid, fraction_curve(rs, grid), label=s, lw=1.2)
        ax.set_title(fam)
        ax.set_xlim(0, AUC_HORIZON)
        ax.set_ylim(0, 1)
        ax.set_xlabel("t / T_cov")
        ax.set_ylabel("fraction of sources confirmed")
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(fams):]:
        ax.axis("off")
    axes.ravel()[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def success_bars(summary: list[dict[str, Any]], path: Path) -> None:
    """Success rate per family (groups) and strategy (bars) with the 95 % interval."""
    plt = _plt()
    main = [s for s in summary if s["study"] == "main"]
    fams = [*sorted({s["family"] for s in main} - {"all"}), "all"]
    strats = sorted({s["strategy"] for s in main})
    if not strats:
        return
    fig, ax = plt.subplots(figsize=(max(6, 1.2 * len(fams) * len(strats) / 3), 4))
    width = 0.8 / len(strats)
    for k, st in enumerate(strats):
        x, y, lo, hi = [], [], [], []
        for i, f in enumerate(fams):
            s = next((s for s in main if s["family"] == f and s["strategy"] == st), None)
            if s is None:
                continue
            x.append(i + (k - (len(strats) - 1) / 2) * width)
            y.append(1 - s["p_fail"])
            lo.append((1 - s["p_fail"]) - (1 - s["p_fail_hi"]))
            hi.append((1 - s["p_fail_lo"]) - (1 - s["p_fail"]))
        ax.bar(x, y, width, yerr=[lo, hi], capsize=2, label=st)
    ax.set_xticks(range(len(fams)))
    ax.set_xticklabels(fams, rotation=20)
    ax.set_ylim(0, 1)
    ax.set_ylabel("success rate (95 % CI)")
    ax.legend(fontsize=7, ncol=min(len(strats), 5))
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def scaling_plot(sc: list[dict[str, Any]], path: Path) -> None:
    """Speed-up T(1)/T(n) per strategy against the ideal n and √n."""
    if not sc:
        return
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 4))
    ns = np.array(sorted({s["n_search"] for s in sc}), dtype=float)
    ax.plot(ns, ns, "k--", lw=1, label="ideal n")
    ax.plot(ns, np.sqrt(ns), "k:", lw=1, label="independent √n")
    for st in sorted({s["strategy"] for s in sc}):
        pts = [(s["n_search"], s["speedup"]) for s in sc if s["strategy"] == st]
        ax.plot(*zip(*pts, strict=True), marker="o", label=st)
    ax.set_xlabel("search agents n")
    ax.set_ylabel("speed-up T(1) / T(n)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
