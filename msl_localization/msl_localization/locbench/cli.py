"""The ``msl-locbench`` command: options, the run over worker processes, the outputs."""

from __future__ import annotations

import argparse
import csv
import dataclasses
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from msl_localization.errors import EXIT_INVALID_INPUT
from msl_localization.filters import VARIANTS, FilterConfig
from msl_localization.locbench.data import Setting, Trajectories
from msl_localization.locbench.plots import plot_errors, plot_trajectories
from msl_localization.locbench.report import (
    calibration_table,
    criteria_table,
    markdown_table,
    paired_table,
)
from msl_localization.locbench.run import Plan, base_config, run_filter, run_trajectory
from msl_localization.locbench.sim import generated_settings, settings, simulate, simulate_route
from msl_localization.locbench.stats import summarize


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """Command-line options (argparse exits with code 2 on bad input)."""
    ap = argparse.ArgumentParser(
        prog="msl-locbench",
        description="msl-locbench: how good is each particle-filter variant, really?",
    )
    ap.add_argument("--quick", action="store_true", help="few short trajectories (< 30 s)")
    ap.add_argument("--trajectories", type=int, default=None, help="per setting (default 50)")
    ap.add_argument("--budgets", default=None, help="comma-separated N (default 250,1000,4000)")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--settings", default="walls,tide,outliers",
                    help="shipped settings to run (comma-separated; '' for none)")
    ap.add_argument("--generated", default="",
                    help="generated worlds FAMILY:SEED,... (e.g. open:10000,maze:10001)")
    ap.add_argument("--ref-particles", type=int, default=None, help="default 100000")
    ap.add_argument("--ref-trajectories", type=int, default=None, help="per setting (default 10)")
    ap.add_argument(
        "--jobs", type=int, default=None, help="worker processes (default 2; 1 with --quick)"
    )
    ap.add_argument(
        "--candidate",
        default=FilterConfig().variant,
        help="variant checked against the done-when criteria (default: the default variant)",
    )
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--out", type=Path, default=Path("locbench_out"))
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--no-progress", action="store_true")
    return ap.parse_args(argv)


@dataclass(frozen=True)
class Options:
    """The validated options of one run."""

    n_traj: int
    budgets: list[int]
    variants: list[str]
    settings: list[Setting]
    ref_n: int
    ref_traj: int
    jobs: int


def check_options(a: argparse.Namespace) -> Options | str:
    """The run's :class:`Options`, or the text of the first invalid input."""
    n_traj = a.trajectories or (2 if a.quick else 50)
    try:
        budgets = [int(x) for x in (a.budgets or "250,1000,4000").split(",") if x]
    except ValueError:
        return f"budgets {a.budgets!r}"
    variants = [v for v in a.variants.split(",") if v]
    ref_n = a.ref_particles or (5_000 if a.quick else 100_000)
    ref_traj = a.ref_trajectories if a.ref_trajectories is not None else (1 if a.quick else 10)
    jobs = a.jobs if a.jobs is not None else (1 if a.quick else 2)
    sts = [s for s in settings(a.quick) if s.name in a.settings.split(",")]
    try:
        gen = generated_settings(a.generated, a.quick)
    except ValueError:
        return f"generated {a.generated!r} (FAMILY:SEED,...)"
    if gen:
        from msl_sim.scenario.generate import FAMILIES

        unknown = [g.family for g in gen if g.family not in FAMILIES]
        if unknown:
            return f"generated families {unknown} (one of {sorted(FAMILIES)})"
    sts += gen
    bad = [v for v in variants if v not in VARIANTS]
    if a.candidate not in VARIANTS:
        bad.append(a.candidate)
    if bad or not sts or n_traj < 1 or jobs < 1 or any(b < 16 for b in budgets):
        return (
            f"variants {bad or 'ok'}, settings {a.settings!r}, "
            f"trajectories {n_traj}, jobs {jobs}, budgets {budgets} (each >= 16)"
        )
    return Options(n_traj, budgets, variants, sts, ref_n, ref_traj, jobs)


def run_all(
    trs: list[Trajectories], plan: Plan, n_traj: int, jobs: int, progress: bool
) -> dict[tuple[int, int], tuple]:
    """:func:`run_trajectory` for every (setting index, trajectory), on ``jobs`` processes."""
    from concurrent.futures import ProcessPoolExecutor, as_completed

    from tqdm import tqdm

    work = [(si, w) for si in range(len(trs)) for w in range(n_traj)]
    results: dict[tuple[int, int], tuple] = {}
    bar = tqdm(total=len(work), desc="msl-locbench", unit="traj", disable=not progress,
               file=sys.stderr)
    if jobs == 1:
        for si, w in work:
            results[(si, w)] = run_trajectory(trs[si], si, w, plan)
            bar.update(1)
    else:
        with ProcessPoolExecutor(max_workers=jobs) as ex:
            futs = {ex.submit(run_trajectory, trs[si], si, w, plan): (si, w) for si, w in work}
            for fut in as_completed(futs):
                results[futs[fut]] = fut.result()
                bar.update(1)
    bar.close()
    return results


def collect(
    results: dict[tuple[int, int], tuple], sts: list[Setting]
) -> tuple[list[dict], dict[str, dict[int, float]], dict[tuple[str, str, int], list[np.ndarray]]]:
    """Rows, references and error curves in a deterministic order, whatever the completion
    order of the workers."""
    rows: list[dict] = []
    refs: dict[str, dict[int, float]] = {}
    curves: dict[tuple[str, str, int], list[np.ndarray]] = {}
    for si, w in sorted(results):
        r_rows, r_curves, ref = results[(si, w)]
        rows += r_rows
        for k, e in r_curves.items():
            curves.setdefault(k, []).append(e)
        if ref is not None:
            refs.setdefault(sts[si].name, {})[w] = ref
    return rows, refs, curves


def write_csv(path: Path, rows: list[dict]) -> None:
    """``rows`` (dicts with the same keys) as a CSV file with a header."""
    with open(path, "w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
        wr.writeheader()
        wr.writerows(rows)


def routed_demos(opts: Options, plan: Plan, quick: bool, out: Path) -> list[str]:
    """One long routed run per setting (upper left to lower right): the belief-vs-truth
    figures; returns the Markdown lines with each variant's RMSE."""
    lines = [
        "",
        f"Long routed runs (upper left to lower right, N = {plan.plot_n}): RMSE m per variant",
        "",
    ]
    for si, st in enumerate(opts.settings):
        if not st.route:
            continue
        demo = simulate_route(
            st, (2.5, 17.5), (27.5, 2.5), 150 if quick else 1200, plan.seed + 1000 * si
        )
        est = {}
        for variant in opts.variants:
            cfg = dataclasses.replace(base_config(), variant=variant, n_particles=plan.plot_n)
            rng = np.random.default_rng([plan.seed, si, 7, VARIANTS.index(variant)])
            est[variant] = run_filter(demo, 0, cfg, rng).est
        plot_trajectories(demo, 0, est, plan.plot_n, out / f"trajectories_{st.name}.png")
        rm = {
            v: float(np.sqrt(np.mean(np.sum((e[:, :2] - demo.truth[0, :, :2]) ** 2, axis=1))))
            for v, e in est.items()
        }
        lines.append(
            f"- {st.name} ({demo.truth.shape[1] * demo.dt:.0f} s): "
            + ", ".join(f"{v} {r:.2f}" for v, r in rm.items())
        )
    return lines


def extra_tables(rows: list[dict], summary: list[dict], candidate: str) -> str:
    """Calibration per variant; the done-when checks and paired tests of ``candidate``."""
    out = ["", "### Calibration: error inside the published covariance ellipse", "",
           calibration_table(summary)]
    if candidate in {r["variant"] for r in rows}:
        table, ok = criteria_table(summary, candidate)
        out += [f"### Done-when checks of `{candidate}`", "", table,
                f"All checks {'pass' if ok else 'do NOT pass'}.", "",
                f"### Paired per-trajectory comparison of `{candidate}`", "",
                paired_table(rows, candidate, ("standard", "kld"))]
    return "\n".join(out) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``msl-locbench``; returns the exit code."""
    a = parse_args(argv)
    opts = check_options(a)
    if isinstance(opts, str):
        print(f"msl-locbench: invalid input: {opts}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    a.out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    budgets = opts.budgets
    plan = Plan(
        tuple(opts.variants),
        tuple(budgets),
        opts.ref_n,
        min(opts.ref_traj, opts.n_traj),
        a.seed,
        1000 if 1000 in budgets else budgets[len(budgets) // 2],
    )
    sts = opts.settings
    trs = [simulate(st, opts.n_traj, a.seed + 1000 * si) for si, st in enumerate(sts)]
    results = run_all(trs, plan, opts.n_traj, opts.jobs, not a.no_progress)
    rows, refs, curves = collect(results, sts)
    summary = summarize(rows, refs)
    write_csv(a.out / "runs.csv", rows)
    write_csv(a.out / "summary.csv", summary)
    elapsed = time.perf_counter() - t_start
    md = (
        f"msl-locbench: {opts.n_traj} trajectories per setting, budgets {budgets}, "
        f"seed {a.seed}, {opts.jobs} worker(s), {elapsed:.0f} s wall.\n\n"
        + markdown_table(summary, refs, opts.ref_n)
        + extra_tables(rows, summary, a.candidate)
    )
    (a.out / "summary.md").write_text(md)
    if not a.no_plots:
        plot_errors(curves, sts, trs[0].dt, plan.plot_n, a.out / "error_over_time.png")
        md += "\n".join(routed_demos(opts, plan, a.quick, a.out)) + "\n"
        (a.out / "summary.md").write_text(md)
    print(md)
    print(
        f"wrote {a.out}/runs.csv, summary.csv, summary.md"
        + ("" if a.no_plots else ", error_over_time.png, trajectories_*.png")
    )
    return 0


def main_cli() -> None:
    """Console-script wrapper: exit with :func:`main`'s code."""
    sys.exit(main())
