"""``msl-benchmark``: every search strategy on the same worlds and seeds, one table.

    msl-benchmark [--scenarios FILE...] [--families F,...] [--strategies S,...]
                  [--seeds N] [--localization perfect|pf] [--workers K]
                  [--out DIR] [--quick]

Without ``--scenarios`` and ``--families`` every generated family runs
(``msl_sim.scenario.generate``, benchmark seeds 0..N-1: one world per seed,
all strategies batched on it); scenario files run N seeds as the worlds of
one batch per strategy. Then the scaling study (the same worlds with 1, 2, 4
and 8 search agents). Writes ``DIR/results.csv`` (one row per mission),
``DIR/summary.md`` (and ``summary.json``), ``fraction_found.png``,
``success.png`` and ``scaling.png``; ``DIR/reports.jsonl`` collects every
mission report as its batch finishes. Exit 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from msl_agents.benchmark import plots, report, stats
from msl_agents.benchmark.jobs import Job, run_job
from msl_agents.search import registry
from msl_agents.search.detectors import DEFAULT as DEFAULT_DETECTOR
from msl_agents.search.detectors import DETECTORS
from msl_runtime.errors import EXIT_INVALID_INPUT, ConfigError

SCALING_TEAMS = (1, 2, 4, 8)


@dataclass
class BenchConfig:
    """What one ``msl-benchmark`` run does (the command line, resolved)."""

    families: list[str] = field(default_factory=list)
    scenarios: list[str] = field(default_factory=list)
    strategies: list[str] = field(default_factory=list)
    seeds: int = 10
    localization: str = "perfect"
    detector: str = DEFAULT_DETECTOR
    workers: int = 2
    out: str = ""
    max_ticks: int = 0
    scaling_family: str = "open"
    scaling_seeds: int = 3
    scaling_strategies: list[str] = field(default_factory=list)
    scaling_teams: tuple[int, ...] = SCALING_TEAMS
    ci: str = "wilson"
    skipped: list[str] = field(default_factory=list)
    per_seed_batches: bool = False  # one batch per generated world (no multi-map batches)


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="msl-benchmark", description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenarios", nargs="+", default=[], metavar="FILE",
                    help="scenario files or shipped names (each: N seeds in one batch)")
    ap.add_argument("--families", default=None,
                    help="comma-separated generated families (default: all, unless --scenarios)")
    ap.add_argument("--strategies", default=None,
                    help="comma-separated strategies (default: every available one)")
    ap.add_argument("--seeds", type=int, default=10, help="seeds per family/scenario (10)")
    ap.add_argument("--localization", choices=("perfect", "pf"), default="perfect")
    ap.add_argument("--detector", choices=DETECTORS, default=DEFAULT_DETECTOR,
                    help=f"source detector for every strategy (default {DEFAULT_DETECTOR})")
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--out", default=None, help="output directory (default "
                    "benchmark_results/<UTC stamp>)")
    ap.add_argument("--quick", action="store_true",
                    help="a small run for tests (one family, 2 seeds, 3 strategies, <= 60 s)")
    ap.add_argument("--max-ticks", type=int, default=0, help="cap every mission (0: max_time)")
    ap.add_argument("--per-seed-batches", action="store_true",
                    help="one batch per generated world instead of one per family and team "
                    "size (slower; pf localization always runs per seed)")
    ap.add_argument("--scaling-family", default="open")
    ap.add_argument("--scaling-seeds", type=int, default=3, help="0 disables the scaling study")
    ap.add_argument("--scaling-strategies", default="lawnmower,frontier,enn")
    ap.add_argument("--ci", choices=("wilson", "exact"), default="wilson",
                    help="binomial interval: Wilson score or Clopper-Pearson (exact)")
    ap.add_argument("--from-reports", nargs="+", default=[], metavar="JSONL",
                    help="run nothing: rebuild the tables and plots from reports.jsonl files "
                         "of earlier runs (e.g. the baselines' run plus an enn-only run)")
    return ap


def _split(s: str | None) -> list[str]:
    return [x.strip() for x in s.split(",") if x.strip()] if s else []


def resolve(args: argparse.Namespace) -> BenchConfig:
    """The configuration of a parsed command line; raises ValueError naming a bad value."""
    from msl_sim.scenario.generate import FAMILIES

    cfg = BenchConfig(seeds=args.seeds, localization=args.localization,
                      detector=args.detector, workers=max(1, args.workers),
                      max_ticks=args.max_ticks, scaling_family=args.scaling_family,
                      scaling_seeds=args.scaling_seeds, ci=args.ci, scenarios=args.scenarios,
                      per_seed_batches=args.per_seed_batches)
    fams = _split(args.families)
    cfg.families = fams if fams or args.scenarios else list(FAMILIES)
    strategies = _split(args.strategies) or list(registry.names())
    cfg.scaling_strategies = _split(args.scaling_strategies)
    if args.quick:
        cfg.families = fams or ["open"]
        cfg.seeds = min(cfg.seeds, 2)
        strategies = _split(args.strategies) or ["lawnmower", "random_walk", "frontier"]
        cfg.scaling_strategies, cfg.scaling_teams = ["lawnmower"], (1, 2)
        cfg.scaling_seeds = min(cfg.scaling_seeds, 1)
        cfg.max_ticks = cfg.max_ticks or 400
    for f in cfg.families + ([cfg.scaling_family] if cfg.scaling_seeds else []):
        if f not in FAMILIES:
            raise ValueError(f"--families: unknown family {f!r}; known: {', '.join(FAMILIES)}")
    for s in strategies + cfg.scaling_strategies:
        if s not in registry.STRATEGIES:
            raise ValueError(f"--strategies: unknown strategy {s!r}; known: "
                             f"{', '.join(registry.names())}")
    explicit = bool(_split(args.strategies))
    for s in list(strategies):
        why = registry.unusable(s)
        if why is not None:
            if explicit:
                raise ValueError(f"--strategies: {s!r} cannot run here ({why})")
            strategies.remove(s)
            cfg.skipped.append(f"{s} ({why})")
    cfg.strategies = strategies
    cfg.scaling_strategies = [s for s in cfg.scaling_strategies
                              if s in strategies or registry.unusable(s) is None]
    if cfg.seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {cfg.seeds}")
    from msl_sim.scenario import find_scenario, load_scenario

    for path in cfg.scenarios:  # fail before any mission runs (ScenarioError names the field)
        load_scenario(find_scenario(path))
    stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    cfg.out = args.out or str(Path("benchmark_results") / stamp)
    return cfg


def team_groups(family: str, seeds: list[int]) -> list[tuple[int, ...]]:
    """``seeds`` of a generated family grouped by team size (a multi-map batch needs one
    team), each group in seed order, groups by their first seed."""
    from msl_sim.scenario.generate import generate_scenario

    by_team: dict[int, list[int]] = {}
    for s in seeds:
        by_team.setdefault(generate_scenario(family, s).robots.search_agents, []).append(s)
    return sorted((tuple(v) for v in by_team.values()), key=lambda g: g[0])


def jobs(cfg: BenchConfig) -> list[Job]:
    """Every batch of the run, the costliest first.

    A generated family's seeds run as multi-map batches, one per team size (every
    strategy drives one world per seed), unless ``per_seed_batches`` or particle-filter
    localization asks for one batch per world.
    """
    common = {"localization": cfg.localization, "detector": cfg.detector,
              "max_ticks": cfg.max_ticks}
    multi = not cfg.per_seed_batches and cfg.localization == "perfect"

    def family_jobs(family: str, seeds: list[int], **kw: Any) -> list[Job]:
        strategies = kw.pop("strategies")
        if not multi:
            return [Job(strategies, family=family, seed=s, **kw, **common) for s in seeds]
        teams = team_groups(family, seeds) if kw.get("n_search") is None else [tuple(seeds)]
        return [Job(strategies, family=family, seed=g[0], seeds=g, **kw, **common)
                for g in teams]

    out = [j for f in cfg.families
           for j in family_jobs(f, list(range(cfg.seeds)), strategies=tuple(cfg.strategies))]
    for path in cfg.scenarios:
        out += [Job((st,), path=path, seed=0, n_worlds=cfg.seeds, **common)
                for st in cfg.strategies]
    if cfg.scaling_seeds and cfg.scaling_strategies:
        out += [j for n in cfg.scaling_teams
                for j in family_jobs(cfg.scaling_family, list(range(cfg.scaling_seeds)),
                                     strategies=tuple(cfg.scaling_strategies), n_search=n,
                                     study="scaling")]
    # the most missions first, then the largest families
    order = {"dead_space": 0, "rooms": 1, "warehouse": 2, "many_sources": 3}
    return sorted(out, key=lambda j: (-len(j.seeds), order.get(j.family, 5),
                                      -(j.n_search or 0)))


def execute(cfg: BenchConfig, todo: list[Job]) -> list[dict[str, Any]]:
    """Run the jobs (a process pool when workers > 1) with a progress bar; all reports.

    Every finished batch's reports are appended to ``DIR/reports.jsonl`` at once, so
    a long run that is stopped keeps what it did.
    """
    from tqdm import tqdm

    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    total = sum(len(j.strategies) * (len(j.seeds) or j.n_worlds) for j in todo)
    reports: list[dict[str, Any]] = []
    with tqdm(total=total, unit="mission", desc="msl-benchmark", file=sys.stderr) as bar, \
            (out / "reports.jsonl").open("w") as log:
        def done(reps: list[dict[str, Any]]) -> None:
            reports.extend(reps)
            for r in reps:
                log.write(json.dumps(r, default=str) + "\n")
            log.flush()
            bar.update(len(reps))

        if cfg.workers == 1:
            for j in todo:
                done(run_job(j))
            return reports
        with ProcessPoolExecutor(max_workers=cfg.workers) as pool:
            futs = {pool.submit(run_job, j): j for j in todo}
            for fut in as_completed(futs):
                done(fut.result())
    return reports


def write_outputs(cfg: BenchConfig, reports: list[dict[str, Any]], wall: float) -> Path:
    """results.csv, summary.md/json and the plots; returns the output directory."""
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [stats.mission_row(r) for r in reports]
    rows.sort(key=lambda r: (r["study"], r["family"], r["scenario"], r["seed"], r["strategy"]))
    stats.add_lawnmower_ratio(rows)
    summary = stats.summarise(rows, cfg.ci)
    sc = stats.scaling(rows)
    report.write_csv(rows, out / "results.csv")
    swath = next((r.get("swath_m") for r in reports if r.get("swath_m")), 3.0)
    meta = {"strategies": ",".join(cfg.strategies), "families": ",".join(cfg.families) or "–",
            "scenarios": ",".join(cfg.scenarios) or "–", "seeds": cfg.seeds,
            "localization": cfg.localization, "detector": cfg.detector,
            "missions": len(rows), "wall_s": round(wall, 1), "workers": cfg.workers,
            "interval": "Wilson" if cfg.ci == "wilson" else "Clopper-Pearson",
            "swath_m": swath, "load_avg": os.getloadavg()[0] if hasattr(os, "getloadavg") else ""}
    cpu = sum(r["cpu_s"] for r in rows if r["cpu_s"] == r["cpu_s"])
    meta["cpu_s"] = round(cpu, 1)  # busy CPU time: a quiet K-core machine needs about cpu/K
    if cfg.max_ticks:
        meta["max_ticks"] = cfg.max_ticks
    if cfg.skipped:
        meta["skipped"] = "; ".join(cfg.skipped)
    report.write_summary(out / "summary.md", summary, sc, meta)
    (out / "summary.json").write_text(json.dumps(
        {"config": asdict(cfg), "meta": meta, "summary": summary, "scaling": sc},
        indent=1, default=str, allow_nan=True))
    plots.fraction_found(rows, out / "fraction_found.png")
    plots.success_bars(summary, out / "success.png")
    plots.scaling_plot(sc, out / "scaling.png")
    return out


def _load_reports(paths: list[str], cfg: BenchConfig) -> list[dict[str, Any]]:
    """Mission reports from reports.jsonl files; the last one wins for a repeated mission."""
    seen: dict[tuple, dict[str, Any]] = {}
    for p in paths:
        for line in Path(p).read_text().splitlines():
            if line.strip():
                r = json.loads(line)
                seen[(r.get("study"), r["scenario"], r.get("mission_seed"), r["strategy"])] = r
    reports = list(seen.values())
    cfg.strategies = sorted({r["strategy"] for r in reports})
    cfg.families = sorted({r.get("family", "") for r in reports if r.get("study") == "main"})
    return reports


def main(argv: list[str] | None = None) -> int:
    """Entry point ``msl-benchmark``; returns the exit code."""
    args = _parser().parse_args(argv)
    try:
        cfg = resolve(args)
    except (ValueError, ConfigError) as exc:
        print(f"msl-benchmark: {exc}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    if cfg.skipped:
        print(f"msl-benchmark: skipped: {'; '.join(cfg.skipped)}", file=sys.stderr)
    t0 = time.perf_counter()
    try:
        reports = _load_reports(args.from_reports, cfg) if args.from_reports else \
            execute(cfg, jobs(cfg))
    except (OSError, ValueError, ConfigError) as exc:  # e.g. no room for the team
        print(f"msl-benchmark: {exc}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    out = write_outputs(cfg, reports, time.perf_counter() - t0)
    print(f"msl-benchmark: {len(reports)} missions in {time.perf_counter() - t0:.1f} s -> "
          f"{out / 'summary.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
