"""Figures of ``msl-locbench``: error over time, belief vs truth (Figs. 6.8–6.15 style)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from msl_localization.filters import VARIANTS
from msl_localization.locbench.sim import Setting, Trajectories


def plot_errors(curves: dict, settings_: list[Setting], dt: float, n: int, path: Path) -> None:
    """Median and interquartile band of the error over time, per variant (budget ``n``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(settings_), figsize=(5 * len(settings_), 3.8), squeeze=False)
    for ax, st in zip(axes[0], settings_, strict=True):
        for variant in VARIANTS:
            e = curves.get((st.name, variant, n))
            if e is None:
                continue
            e = np.asarray(e)
            t = np.arange(e.shape[1]) * dt
            med = np.median(e, axis=0)
            lo, hi = np.percentile(e, [25, 75], axis=0)
            (line,) = ax.plot(t, med, label=variant, lw=1.4)
            ax.fill_between(t, lo, hi, color=line.get_color(), alpha=0.15, lw=0)
        if st.kidnap:
            ax.axvline(st.ticks * dt, color="k", ls=":", lw=1)
            ax.text(st.ticks * dt, ax.get_ylim()[1] * 0.9, " kidnapped", fontsize=8)
        ax.axhline(1.0, color="grey", lw=0.8, ls="--")
        ax.set_yscale("log")
        ax.set_title(f"{st.name} (N = {n})")
        ax.set_xlabel("time, s")
        ax.set_ylabel("position error, m (median, IQR)")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_trajectories(
    tr: Trajectories, w: int, runs: dict[str, np.ndarray], n: int, path: Path
) -> None:
    """Belief vs truth of one trajectory, one panel per variant (Figs. 6.8–6.15 style)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m = tr.grid_map
    t = tr.setting.ticks
    cols = min(3, len(runs))
    rows_ = math.ceil(len(runs) / cols)
    fig, axes = plt.subplots(rows_, cols, figsize=(5.2 * cols, 3.8 * rows_), squeeze=False)
    for ax in axes.ravel()[len(runs) :]:
        ax.axis("off")
    for ax, (variant, est) in zip(axes.ravel(), runs.items(), strict=False):
        ax.imshow(
            m.grid, origin="lower", cmap="Greys", extent=(0, m.width, 0, m.height), vmin=0, vmax=1.4
        )
        ax.plot(*tr.truth[w, :t, :2].T, color="tab:blue", lw=1.5, label="truth")
        ax.plot(*est[:t, :2].T, color="tab:red", lw=1.0, marker=".", ms=2, label="belief")
        ax.plot(*tr.truth[w, 0, :2], "o", color="tab:blue")
        ax.plot(*tr.truth[w, t - 1, :2], "s", color="tab:blue")
        err = np.hypot(*(est[:t, :2] - tr.truth[w, :t, :2]).T)
        ax.set_title(f"{variant} (N = {n}), RMSE {np.sqrt(np.mean(err**2)):.2f} m", fontsize=9)
        ax.set_xlim(0, m.width)
        ax.set_ylim(0, m.height)
        ax.set_aspect("equal")
    axes[0][0].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{tr.setting.name}: belief (red) vs truth (blue), start o, end ■")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

