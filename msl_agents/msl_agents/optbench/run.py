"""Running msl-optbench: one seeded run per (function, algorithm, run), in a process pool."""

from __future__ import annotations

import json
import os
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np

from msl_agents.benchfuncs import BenchFunction, get_function
from msl_agents.optbench.config import _FACTORIES, BenchConfig, _validate
from msl_agents.optbench.plots import write_plots
from msl_agents.optbench.report import summarize, write_csv, write_tables
from msl_agents.optim import minimize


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
