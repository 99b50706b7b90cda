"""``msl-optbench``: the thesis's 30-function benchmark (Table 4.2, ANOVA Tables 4.3–4.4,
Fig. 4.2) at one evaluation budget for every algorithm.

For every (function, algorithm) pair it runs ``--runs`` seeded runs (default 20) at
``--budget`` evaluations (default 25,000 = population 50 × 500 iterations, §4.4) of GA,
POLY, CK, SA, PSO, HYB and, as outside references at the same budget,
``scipy.optimize.differential_evolution`` (DE) and ``scipy.optimize.dual_annealing`` (DA).
Run r of every algorithm on function Fi uses the same seed (``SeedSequence([seed, i, r])``),
so population algorithms start from the same population (§4.6).

Outputs (in ``--out``): ``runs.csv`` (every run), ``table.md`` (Table 4.2 layout with the
thesis's HYB column and success counts), ``anova.md`` (one-way ANOVA with Scheffé and
Tukey HSD post-hoc tests on best values and on evaluations, Tables 4.3–4.4 layout),
``summary.json``, ``boxplots/F*.png`` and ``fig42_orderings.png``.

A run *reaches* f* when its best value is within ``1e-4·max(1, |f*|)``; a function counts
as solved by an algorithm when the median run reaches it (median of |f − f*| over the
runs). Exit code 2 on invalid arguments.
"""

from __future__ import annotations

import argparse
import csv
import functools
import json
import os
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from msl_agents.benchfuncs import FUNCTIONS, BenchFunction, get_function
from msl_agents.errors import EXIT_INVALID_INPUT, AlgorithmConfigError
from msl_agents.optim import CK, GA, HYB, POLY, PSO, SA, BoltzmannSelection, minimize
from msl_agents.optim.base import Algorithm
from msl_agents.optim.hybrid import ORDERINGS, ordering_label

__all__ = [
    "ALGORITHMS",
    "DEFAULT_ALGORITHMS",
    "BenchConfig",
    "anova_posthoc",
    "compare_hyb_de",
    "main",
    "run_benchmark",
    "run_one",
]

#: Column order of the thesis's Table 4.2, then the outside references.
DEFAULT_ALGORITHMS: tuple[str, ...] = ("CK", "SA", "GA", "PSO", "POLY", "HYB", "DE", "DA")

_FACTORIES: dict[str, Callable[[], Algorithm]] = {
    "GA": GA,
    "POLY": POLY,
    "CK": CK,
    "SA": SA,
    "PSO": PSO,
    "HYB": HYB,
    "BOLTZ": lambda: GA(selection=BoltzmannSelection()),
}
#: Every algorithm the benchmark knows (BOLTZ, GA with Boltzmann selection, is optional).
ALGORITHMS: tuple[str, ...] = (*DEFAULT_ALGORITHMS, "BOLTZ")

QUICK_FUNCTIONS = ("F1", "F7", "F15")


# ======================================================================= single runs
class _BudgetExhausted(Exception):
    pass


class _Counted:
    """Wraps a vectorised function for scipy: counts evaluations, keeps every value, and
    stops the optimizer (by an exception) exactly at the budget."""

    def __init__(self, func: Callable[[np.ndarray], np.ndarray], budget: int) -> None:
        self.func = func
        self.budget = budget
        self.used = 0
        self.chunks: list[np.ndarray] = []
        self.best_f = np.inf
        self.best_x: np.ndarray | None = None

    def __call__(self, x: np.ndarray) -> Any:
        x = np.asarray(x, dtype=float)
        room = self.budget - self.used
        if room <= 0:
            raise _BudgetExhausted
        if x.ndim == 1:  # one point (dual annealing, DE's polish): the cheap scalar path
            v = float(self.func(x))
            if v != v:
                v = np.inf
            self.used += 1
            self.chunks.append(np.array([v]))
            if v < self.best_f:
                self.best_f, self.best_x = v, x.copy()
            return v
        pts = x.T  # DE vectorised: x is (d, S)
        cut = pts.shape[0] > room
        if cut:
            pts = pts[:room]
        f = np.asarray(self.func(pts), dtype=float)
        f = np.where(np.isnan(f), np.inf, f)
        self.used += pts.shape[0]
        self.chunks.append(f)
        i = int(np.argmin(f))
        if f[i] < self.best_f:
            self.best_f, self.best_x = float(f[i]), pts[i].copy()
        if cut:
            raise _BudgetExhausted
        return f


def _run_scipy(name: str, bf: BenchFunction, budget: int, rng: np.random.Generator) -> dict:
    from scipy.optimize import differential_evolution, dual_annealing

    c = _Counted(bf.func, budget)
    bounds = list(zip(bf.lower, bf.upper, strict=True))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            if name == "DE":
                # scipy defaults (best1bin, popsize 15, tol 0.01, polish); maxiter high enough
                # that the budget, enforced exactly by _Counted, is the cap.
                differential_evolution(
                    c, bounds, rng=rng, maxiter=budget, vectorized=True, updating="deferred"
                )
            else:
                # scipy defaults (maxiter 1000 annealing iterations, local search on).
                dual_annealing(c, bounds, rng=rng, maxfun=budget)
        except _BudgetExhausted:
            pass
    hist = np.minimum.accumulate(np.concatenate(c.chunks))
    x = c.best_x if c.best_x is not None else np.full(2, np.nan)
    return {"f": c.best_f, "x": x, "n_evals": c.used, "history": hist, "info": {}}


def run_one(key: str, algorithm: str, run: int, budget: int, seed: int) -> dict[str, Any]:
    """One seeded run of ``algorithm`` on function ``key``; returns a CSV row (dict)."""
    bf = get_function(key)
    fi = int(bf.key[1:])
    rng = np.random.default_rng(np.random.SeedSequence([seed, fi, run]))
    t0 = time.perf_counter()
    if algorithm in ("DE", "DA"):
        out = _run_scipy(algorithm, bf, budget, rng)
    else:
        res = minimize(bf.problem(), _FACTORIES[algorithm](), budget, rng)
        out = {"f": res.f, "x": res.x, "n_evals": res.n_evals, "history": res.history,
               "info": res.info}
    wall = time.perf_counter() - t0
    tol = bf.tolerance
    hit = np.flatnonzero(out["history"] - bf.f_opt <= tol)
    info = out["info"]
    return {
        "function": bf.key,
        "algorithm": algorithm,
        "run": run,
        "best_f": float(out["f"]),
        "error": float(out["f"] - bf.f_opt),
        "reached": bool(hit.size > 0),
        "evals_to_target": int(hit[0]) + 1 if hit.size else "",
        "evals_used": int(out["n_evals"]),
        "wall_s": round(wall, 5),
        "x1": float(out["x"][0]),
        "x2": float(out["x"][1]),
        "hyb_best_ordering": info.get("best_ordering", "") if algorithm == "HYB" else "",
        "hyb_winning_orderings": ";".join(str(v) for v in info.get("winning_orderings", []))
        if algorithm == "HYB"
        else "",
    }


def _run_task(task: tuple[str, str, Sequence[int], int, int]) -> list[dict[str, Any]]:
    key, alg, runs, budget, seed = task
    return [run_one(key, alg, r, budget, seed) for r in runs]


# ======================================================================= statistics
def anova_posthoc(groups: dict[str, np.ndarray], alpha: float = 0.05) -> dict[str, Any]:
    """One-way ANOVA of ``groups`` (name -> samples) with Scheffé and Tukey HSD post-hoc.

    Returns ``{"p": ANOVA p-value (nan when undefined), "scheffe": {a: [b, ...]},
    "tukey": {a: [b, ...]}}`` where ``a: [b, ...]`` lists the groups whose mean is
    significantly *larger* than a's (a is significantly better, minimisation).

    Scheffé (Scheffé 1953): pair (i, j) differs when
    ``(m_i − m_j)² / (MS_within·(1/n_i + 1/n_j)) > (k − 1)·F_{α; k−1, N−k}``. The thesis's
    eq. 4.1 multiplies in α and n as well, which is a typo. Tukey HSD (Tukey–Kramer for
    unequal n) uses ``scipy.stats.studentized_range`` and decides as
    ``scipy.stats.tukey_hsd`` does. When every group has zero variance the ANOVA is undefined
    (the thesis prints "-----"); then any two different means count as different.
    """
    from scipy import stats

    names = list(groups)
    data = [np.asarray(groups[n], dtype=float) for n in names]
    k = len(data)
    ns = np.array([d.size for d in data], dtype=float)
    means = np.array([d.mean() for d in data])
    total_n = ns.sum()
    ssw = sum(float(((d - d.mean()) ** 2).sum()) for d in data)
    dfw = total_n - k
    msw = ssw / dfw if dfw > 0 else 0.0
    scheffe: dict[str, list[str]] = {n: [] for n in names}
    tukey: dict[str, list[str]] = {n: [] for n in names}
    finite = np.all([np.all(np.isfinite(d)) for d in data])
    if not finite or k < 2:
        return {"p": float("nan"), "scheffe": scheffe, "tukey": tukey}
    scale = max(1.0, float(np.max(np.abs(means))))
    degenerate = msw <= (1e-300 + 1e-24 * scale**2)
    if degenerate:
        p = float("nan")
        for i in range(k):
            for j in range(k):
                if means[j] - means[i] > 1e-12 * scale:
                    scheffe[names[i]].append(names[j])
                    tukey[names[i]].append(names[j])
        return {"p": p, "scheffe": scheffe, "tukey": tukey}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = float(stats.f_oneway(*data).pvalue)
    fcrit = _f_crit(alpha, k - 1, dfw)
    qcrit = _q_crit(alpha, k, dfw)
    for i in range(k):
        for j in range(k):
            if i == j or not means[j] > means[i]:
                continue
            diff = means[j] - means[i]
            stat = diff**2 / (msw * (1 / ns[i] + 1 / ns[j]))
            if stat > (k - 1) * fcrit:
                scheffe[names[i]].append(names[j])
            # Tukey-Kramer: q = diff / sqrt(MS_within/2·(1/n_i + 1/n_j)) against the
            # studentized range, the decision scipy.stats.tukey_hsd makes (p < α <=> q > q_α)
            q = diff / np.sqrt(msw / 2 * (1 / ns[i] + 1 / ns[j]))
            if q > qcrit:
                tukey[names[i]].append(names[j])
    return {"p": p, "scheffe": scheffe, "tukey": tukey}


@functools.lru_cache(maxsize=64)
def _f_crit(alpha: float, dfn: float, dfd: float) -> float:
    from scipy import stats

    return float(stats.f.ppf(1 - alpha, dfn, dfd))


@functools.lru_cache(maxsize=64)
def _q_crit(alpha: float, k: int, df: float) -> float:
    """Upper α point of the studentized range for k groups and df degrees of freedom
    (cached: the root finding in ``scipy.stats.studentized_range.ppf`` takes seconds)."""
    from scipy import stats

    return float(stats.studentized_range.ppf(1 - alpha, k, df))


def compare_hyb_de(
    err_h: np.ndarray, err_d: np.ndarray, best_h: np.ndarray, best_d: np.ndarray, tol: float
) -> str:
    """"win", "tie" or "loss" of HYB against DE on one function.

    Both medians reach f* (|f − f*| <= tol): tie; exactly one: that one wins; neither: the
    lower median best value wins, within ``tol`` a tie."""
    ok_h = float(np.median(np.abs(err_h))) <= tol
    ok_d = float(np.median(np.abs(err_d))) <= tol
    if ok_h and ok_d:
        return "tie"
    if ok_h != ok_d:
        return "win" if ok_h else "loss"
    mh, md = float(np.median(best_h)), float(np.median(best_d))
    if abs(mh - md) <= tol:
        return "tie"
    return "win" if mh < md else "loss"


# ======================================================================= the benchmark
@dataclass(frozen=True)
class BenchConfig:
    """What to run. ``functions`` are keys F1..F30, ``algorithms`` names of ALGORITHMS."""

    functions: tuple[str, ...]
    algorithms: tuple[str, ...]
    runs: int = 20
    budget: int = 25_000
    seed: int = 0
    workers: int = 2
    out: Path = Path("optbench_out")
    plots: bool = True
    progress: bool = True


def _validate(cfg: BenchConfig) -> None:
    for k in cfg.functions:
        try:
            get_function(k)
        except KeyError as e:
            raise AlgorithmConfigError("functions", str(e)) from None
    for a in cfg.algorithms:
        if a not in ALGORITHMS:
            raise AlgorithmConfigError("algorithms", f"unknown {a!r}; choose from {ALGORITHMS}")
    if not cfg.functions:
        raise AlgorithmConfigError("functions", "at least one function is needed")
    if not cfg.algorithms:
        raise AlgorithmConfigError("algorithms", "at least one algorithm is needed")
    if cfg.runs < 2:
        raise AlgorithmConfigError("runs", "must be >= 2 (ANOVA needs replicates)")
    if cfg.budget < 100:
        raise AlgorithmConfigError("budget", "must be >= 100 evaluations")
    if cfg.workers < 1:
        raise AlgorithmConfigError("workers", "must be >= 1")


def _execute(cfg: BenchConfig) -> list[dict[str, Any]]:
    tasks = [
        (k, a, tuple(range(cfg.runs)), cfg.budget, cfg.seed)
        for k in cfg.functions
        for a in cfg.algorithms
    ]
    # Expensive tasks first, so the pool does not end on one long straggler.
    cost = {"DA": 5.0, "HYB": 1.5, "CK": 1.5, "GA": 1.5, "POLY": 1.5, "BOLTZ": 1.5}
    tasks.sort(key=lambda t: -cost.get(t[1], 1.0))
    rows: list[dict[str, Any]] = []
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a pinned dependency
        tqdm = None
    bar = (
        tqdm(total=len(tasks) * cfg.runs, unit="run", desc="msl-optbench", file=sys.stderr)
        if tqdm is not None and cfg.progress
        else None
    )
    if cfg.workers == 1:
        for t in tasks:
            rows.extend(_run_task(t))
            if bar is not None:
                bar.update(cfg.runs)
    else:
        with ProcessPoolExecutor(max_workers=cfg.workers) as pool:
            futures = [pool.submit(_run_task, t) for t in tasks]
            for fut in as_completed(futures):
                rows.extend(fut.result())
                if bar is not None:
                    bar.update(cfg.runs)
    if bar is not None:
        bar.close()
    order = {k: i for i, k in enumerate(cfg.functions)}
    aorder = {a: i for i, a in enumerate(cfg.algorithms)}
    rows.sort(key=lambda r: (order[r["function"]], aorder[r["algorithm"]], r["run"]))
    return rows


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


def run_benchmark(cfg: BenchConfig) -> dict[str, Any]:
    """Run the benchmark and write every output; returns the summary (also summary.json)."""
    _validate(cfg)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    rows = _execute(cfg)
    wall = time.perf_counter() - t0
    meta = {
        "n_runs": len(rows),
        "wall_s": wall,
        "workers": cfg.workers,
        "cpu_count": os.cpu_count(),
        "loadavg_start": load0,
        "loadavg_end": os.getloadavg(),
        "budget": cfg.budget,
        "runs": cfg.runs,
        "seed": cfg.seed,
        "functions": list(cfg.functions),
        "algorithms": list(cfg.algorithms),
    }
    write_csv(rows, out / "runs.csv")
    summary = summarize(rows, cfg)
    write_tables(summary, cfg, out, meta)
    if cfg.plots:
        write_plots(rows, summary, cfg, out)
    meta["total_s"] = time.perf_counter() - t0
    payload = {"meta": meta, **{k: v for k, v in summary.items() if k != "per_function"}}
    payload["per_function"] = {
        k: {a: v[a] for a in cfg.algorithms} | {"f_opt": v["f_opt"], "thesis_hyb": v["thesis_hyb"]}
        for k, v in summary["per_function"].items()
    }
    (out / "summary.json").write_text(json.dumps(payload, indent=1, default=float))
    return {"meta": meta, **summary}


# ======================================================================= CLI
def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="msl-optbench",
        description="Reproduce the thesis's Table 4.2 / Tables 4.3-4.4 / Fig. 4.2 benchmark.",
    )
    p.add_argument("--budget", type=int, default=None, help="evaluations per run (25000)")
    p.add_argument("--runs", type=int, default=None, help="seeded runs per pair (20)")
    p.add_argument("--functions", default=None, help="comma list (F1,F7) or 'all'")
    p.add_argument(
        "--algorithms", default=None,
        help=f"comma list of {','.join(ALGORITHMS)} (default {','.join(DEFAULT_ALGORITHMS)})",
    )
    p.add_argument("--workers", type=int, default=2, help="worker processes (2)")
    p.add_argument("--seed", type=int, default=0, help="base seed (0)")
    p.add_argument("--out", default="optbench_out", help="output directory")
    p.add_argument(
        "--quick", action="store_true",
        help=f"smoke run: {','.join(QUICK_FUNCTIONS)}, 3 runs, budget 5000 (unless given)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the PNG outputs")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _split(text: str) -> tuple[str, ...]:
    return tuple(t.strip().upper() for t in text.split(",") if t.strip())


def config_from_args(argv: Sequence[str] | None = None) -> BenchConfig:
    """Parse command-line arguments into a validated :class:`BenchConfig`."""
    a = _parser().parse_args(argv)
    if a.functions is None or a.functions.lower() == "all":
        functions = QUICK_FUNCTIONS if a.quick and a.functions is None else tuple(
            f.key for f in FUNCTIONS
        )
    else:
        functions = _split(a.functions)
    algorithms = DEFAULT_ALGORITHMS if a.algorithms is None else _split(a.algorithms)
    runs = a.runs if a.runs is not None else (3 if a.quick else 20)
    budget = a.budget if a.budget is not None else (5000 if a.quick else 25_000)
    cfg = BenchConfig(
        functions=functions, algorithms=algorithms, runs=runs, budget=budget, seed=a.seed,
        workers=a.workers, out=Path(a.out), plots=not a.no_plots, progress=not a.no_progress,
    )
    _validate(cfg)
    return cfg


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point; returns the exit code (2 on invalid arguments)."""
    try:
        cfg = config_from_args(argv)
    except AlgorithmConfigError as e:
        print(f"msl-optbench: {e}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    res = run_benchmark(cfg)
    meta = res["meta"]
    n_fn = len(cfg.functions)
    print(f"{meta['n_runs']} runs in {meta['wall_s']:.1f} s (total {meta['total_s']:.1f} s), "
          f"{cfg.workers} workers, load {meta['loadavg_start'][0]:.2f} -> "
          f"{meta['loadavg_end'][0]:.2f}")
    print("functions solved (median run reaches f*): " + ", ".join(
        f"{a} {res['solved'][a]}/{n_fn}" for a in cfg.algorithms))
    if res["hyb_vs_de_by_function"]:
        v = res["hyb_vs_de"]
        print(f"HYB vs DE: {v['win']} wins, {v['tie']} ties, {v['loss']} losses")
    print(f"outputs in {Path(cfg.out).resolve()}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
