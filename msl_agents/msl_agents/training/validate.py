"""Validation of trained policies against the lawnmower on worlds training never saw.

    python -m msl_agents.training.validate [--policy FILE ...] [--shipped] [--seeds 10]
        [--heldout N] [--heldout-base 424242] [--workers 2] [--out DIR]

For each *world set* — the shipped scenarios (``--shipped``: ``--seeds`` runs
each) and ``--heldout`` generated worlds (one run each): the benchmark
families at seeds from ``VALIDATION_SEEDS`` (never trained on, never
benchmarked; group ``heldout``) and this package's ``caves`` family, a kind of
world training never sees (group ``heldout_family``) —
every strategy runs with the same seeds: each ENN policy given, the lawnmower
at the scripted driver's defaults (0.5 m/s) and a fast lawnmower (thrust 2,
1.5 m/s). Runs use :func:`msl_agents.training.rollout.run_teams` with the
scenario's search agents, perfect localization, the same
:class:`~msl_agents.search.detector.PeakFitDetector`, until all sources are
found or ``max_time``. The ``--seeds`` runs of one shipped scenario are the
worlds of one batch simulation seeded with the scenario seed (each world its
own noise and random tide draws).

Reported per strategy and world set: success rate (every source found within
max_time) with a Wilson 95 % interval, median time to all sources (failures
count as never: the median is "> max" when half or more fail), detector
precision (true reports / reports) with a Wilson interval, recall (sources
found / sources). Results go to ``DIR/validation.json`` and ``DIR/validation.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from msl_agents.enn.policy import load_policy
from msl_agents.search.base import SearchStrategy
from msl_agents.search.detector import PeakFitDetector
from msl_agents.search.enn import EnnStrategy
from msl_agents.training.baselines import LawnmowerStrategy
from msl_agents.training.evaluation import world_for
from msl_agents.training.rollout import run_teams
from msl_agents.training.worlds import HELDOUT_FAMILIES, TRAIN_FAMILIES, world_seed

__all__ = ["main", "run_one", "summarise", "wilson"]


def wilson(k: int, n: int) -> tuple[float, float]:
    """95 % Wilson score interval of k successes in n trials (0..1; (0, 1) for n = 0),
    from ``scipy.stats.binomtest``."""
    if n == 0:
        return (0.0, 1.0)
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(0.95, method="wilson")
    return (float(ci.low), float(ci.high))


def _strategy(kind: str, arg: str) -> SearchStrategy:
    if kind == "enn":
        return EnnStrategy(load_policy(arg or None))
    if kind == "lawnmower":
        return LawnmowerStrategy(speed=float(arg))
    raise ValueError(f"unknown strategy kind {kind!r}")


def run_one(world: int | str, family: str | None, kind: str, arg: str, n_runs: int,
            seed: int, pool: str = "validation") -> dict[str, Any]:
    """``n_runs`` runs of one strategy on one world; per-run results as lists."""
    w = world_for(world, family, pool)
    sc = w.scenario
    n_ticks = round(sc.mission.max_time / w.dt)
    t0 = time.perf_counter()
    res = run_teams(w, _strategy(kind, arg), PeakFitDetector(), n_runs,
                    sc.robots.search_agents, n_ticks, np.random.default_rng(seed),
                    stop_when_done=True)
    return {
        "world": sc.name,
        "family": family,
        "sources": int(w.n_sources),
        "max_time": float(sc.mission.max_time),
        "found_fraction": res.found_fraction.tolist(),
        "all_found_t": [None if not math.isfinite(v) else float(v) for v in res.all_found_t],
        "reports": res.reports.tolist(),
        "true_reports": res.true_reports.tolist(),
        "duplicates": res.duplicates.tolist(),
        "found": np.isfinite(res.found_t).sum(axis=1).tolist(),
        "wall_s": time.perf_counter() - t0,
    }


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Success, median time, precision and recall over a list of :func:`run_one` results."""
    ok = [t is not None for r in runs for t in r["all_found_t"]]
    times = [t if t is not None else math.inf for r in runs for t in r["all_found_t"]]
    n = len(ok)
    k = int(sum(ok))
    rep = int(sum(sum(r["reports"]) for r in runs))
    tru = int(sum(sum(r["true_reports"]) for r in runs))
    found = int(sum(sum(r["found"]) for r in runs))
    total = int(sum(r["sources"] * len(r["found"]) for r in runs))
    med = float(np.median(times)) if n else math.nan
    return {
        "runs": n,
        "success": k,
        "success_rate": k / n if n else math.nan,
        "success_ci95": wilson(k, n),
        "median_time_s": med if math.isfinite(med) else None,
        "reports": rep,
        "true_reports": tru,
        "precision": tru / rep if rep else None,
        "precision_ci95": wilson(tru, rep) if rep else None,
        "recall": found / total if total else None,
        "recall_ci95": wilson(found, total) if total else None,
    }


def _jobs(args: argparse.Namespace) -> list[tuple[str, tuple]]:
    strategies = [] if args.baselines_only else [("enn", p) for p in (args.policy or [""])]
    if not args.enn_only:
        strategies += [("lawnmower", "0.5"), ("lawnmower", "1.5")]
    jobs: list[tuple[str, tuple]] = []
    if args.shipped:
        from msl_sim.scenario import list_scenarios

        for name in list_scenarios():
            for kind, arg in strategies:
                jobs.append(("shipped", (name, None, kind, arg, args.seeds,
                                         int(world_for(name, None).scenario.seed), "shipped")))
    fams = [(f, "validation") for f in TRAIN_FAMILIES] + [(f, "own") for f in HELDOUT_FAMILIES]
    for k in range(args.heldout):
        fam, pool = fams[k % len(fams)]
        ws = world_seed(args.heldout_base, 7, k)
        group = "heldout" if pool == "validation" else "heldout_family"
        for kind, arg in strategies:
            jobs.append((group, (ws, fam, kind, arg, 1, ws % (2**31), pool)))
    return jobs


def _label(kind: str, arg: str) -> str:
    if kind == "enn":
        return f"enn:{Path(arg).name if arg else 'shipped'}"
    return f"lawnmower@{arg}m/s"


def main(argv: list[str] | None = None) -> int:
    """Entry point; writes validation.json and validation.md."""
    p = argparse.ArgumentParser(prog="msl-enn-validate", description=__doc__.splitlines()[0])
    p.add_argument("--policy", action="append", help="policy file (repeat; default: shipped)")
    p.add_argument("--shipped", action="store_true", help="run the shipped scenarios")
    p.add_argument("--seeds", type=int, default=10, help="runs per shipped scenario")
    p.add_argument("--heldout", type=int, default=0, help="number of held-out generated worlds")
    p.add_argument("--heldout-base", type=int, default=424242)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, default=Path("enn_validation"))
    p.add_argument("--enn-only", action="store_true", help="skip the lawnmower baselines")
    p.add_argument("--baselines-only", action="store_true", help="only the lawnmower baselines")
    a = p.parse_args(argv)
    jobs = _jobs(a)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=max(1, a.workers)) as ex:
        futs = [(group, job, ex.submit(run_one, *job)) for group, job in jobs]
        results = [(group, job, f.result()) for group, job, f in futs]
    table: dict[str, dict[str, Any]] = {}
    per_world: dict[str, dict[str, dict[str, Any]]] = {}
    for group, job, res in results:
        lab = _label(job[2], job[3])
        table.setdefault(group, {}).setdefault(lab, []).append(res)
        if group == "shipped":
            per_world.setdefault(res["world"], {})[lab] = summarise([res])
    summary = {g: {lab: summarise(rs) for lab, rs in d.items()} for g, d in table.items()}
    a.out.mkdir(parents=True, exist_ok=True)
    doc = {"summary": summary, "per_scenario": per_world,
           "runs": [{"group": g, "strategy": _label(j[2], j[3]), **r} for g, j, r in results],
           "wall_s": time.perf_counter() - t0, "args": {k: str(v) for k, v in vars(a).items()}}
    (a.out / "validation.json").write_text(json.dumps(doc, indent=1))
    (a.out / "validation.md").write_text(_markdown(summary, per_world))
    print(_markdown(summary, per_world))
    return 0


def _fmt(s: dict[str, Any]) -> str:
    lo, hi = s["success_ci95"]
    med = "> max" if s["median_time_s"] is None else f"{s['median_time_s']:.1f}"
    prec = "–" if s["precision"] is None else (
        f"{s['precision']:.2f} [{s['precision_ci95'][0]:.2f}, {s['precision_ci95'][1]:.2f}]")
    rec = "–" if s["recall"] is None else f"{s['recall']:.2f}"
    return (f"{s['success']}/{s['runs']} ({s['success_rate']:.0%}) [{lo:.0%}, {hi:.0%}] | {med} | "
            f"{prec} ({s['true_reports']}/{s['reports']}) | {rec}")


def _markdown(summary: dict[str, Any], per_world: dict[str, Any]) -> str:
    head = ("| world set | strategy | success (Wilson 95 %) | median time to all [s] | "
            "precision (true/reports) | recall |\n|---|---|---|---|---|---|\n")
    lines = [head]
    for g, d in summary.items():
        for lab, s in d.items():
            lines.append(f"| {g} | {lab} | {_fmt(s)} |\n")
    if per_world:
        lines.append("\n| shipped scenario | strategy | success | median time [s] | precision | "
                     "recall |\n|---|---|---|---|---|---|\n")
        for wname, d in sorted(per_world.items()):
            for lab, s in d.items():
                lines.append(f"| {wname} | {lab} | {_fmt(s)} |\n")
    return "".join(lines)


if __name__ == "__main__":
    sys.exit(main())
