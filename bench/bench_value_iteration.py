#!/usr/bin/env python3
"""Value iteration throughput: vectorised numpy vs ``scipy.sparse`` vs a naive per-cell loop.

For square grids of 50², 100², 200² and 500² cells with 4 and 8 moves, all in
one run on this machine:

* ``numpy``: :func:`msl_planner.value_iteration.value_iteration` (whole-array
  sweeps), solved to the tolerance; best wall time of ``--repeat`` solves;
* ``sparse``: :func:`value_iteration_sparse` (the (A·S, S) ``scipy.sparse``
  transition matrix times V), solved to the tolerance;
* ``naive``: :func:`value_iteration_naive`, a plain Python loop over cells,
  actions and outcomes, on the grids up to ``--naive-max`` cells a side:
  solved fully when that takes at most ``--naive-full-s`` seconds, else timed
  over ``--naive-sweeps`` sweeps and its full-solve time extrapolated from the
  sweep rate (marked ``~``).

A *backup* is one Bellman update of one state, V(s) ← max_a [...] over all
actions; ``Mb/s`` is millions of backups per second (sweeps × updated states /
sweep time; multiply by A for state-action backups). Ratios are against the
naive loop (and the sparse formulation) measured in the same run, because the
machine is shared and absolute timings drift. The naive loop's first sweeps
are checked against the vectorised solver's (same values).

World: random obstacles (density 0.2, seeded), the goal at the centre, slip
model p = 0.8, γ = 1, living cost 1 per metre (diagonals √2), tolerance 1e-6;
the number of sweeps is roughly the longest optimal path in moves.

Aims (issue 5): ≥ 20 M backups/s, the 500² 8-move grid solved within 4 s,
≥ 100× the naive loop.

Usage: ``python bench/bench_value_iteration.py [--quick] [--json out.json]``
(source ``ros2_ws/env.sh`` first). ``--quick``: 50² and 100² only (< 30 s).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from msl_planner.mdp import GridMDP, grid_mdp
from msl_planner.value_iteration import (
    ViResult,
    value_iteration,
    value_iteration_naive,
    value_iteration_sparse,
)


def bench_world(n: int, connectivity: int, seed: int = 0, density: float = 0.2) -> GridMDP:
    """The benchmark MDP: n × n random obstacles, goal at the centre."""
    rng = np.random.default_rng(seed)
    occ = rng.random((n, n)) < density
    goal = (n // 2, n // 2)
    occ[goal] = False
    return grid_mdp(occ, [goal], connectivity=connectivity, p_intended=0.8, living_cost=1.0)


def _best(fn, repeat: int) -> tuple[ViResult, float, float]:
    """Run ``fn`` ``repeat`` times; (last result, best wall s of the sweeps, best CPU s)."""
    best_wall, best_cpu, res = float("inf"), float("inf"), None
    for _ in range(repeat):
        c0 = time.process_time()
        res = fn()
        cpu = time.process_time() - c0
        best_wall = min(best_wall, res.solve_time_s)
        best_cpu = min(best_cpu, cpu)
    assert res is not None
    return res, best_wall, best_cpu


def run(args: argparse.Namespace) -> list[dict]:
    """Run every configuration; returns one row per (grid, moves)."""
    rows = []
    for n in args.sizes:
        for conn in args.actions:
            t0 = time.perf_counter()
            mdp = bench_world(n, conn, seed=args.seed)
            build_s = time.perf_counter() - t0
            repeat = args.repeat if n < 500 else max(1, args.repeat - 1)
            vec, vec_s, vec_cpu = _best(lambda m=mdp: value_iteration(m, tol=args.tol), repeat)
            states = vec.n_updated
            row: dict = {
                "grid": f"{n}x{n}",
                "cells": n * n,
                "actions": conn,
                "states": states,
                "sweeps": vec.sweeps,
                "residual": vec.residual,
                "build_s": build_s,
                "numpy_s": vec_s,
                "numpy_total_s": vec.total_time_s,
                "numpy_cpu_s": vec_cpu,
                "numpy_mbps": vec.backups / vec_s / 1e6,
            }
            if n <= args.sparse_max:
                sps, sps_s, _ = _best(lambda m=mdp: value_iteration_sparse(m, tol=args.tol),
                                      repeat)
                if sps.sweeps != vec.sweeps:
                    raise SystemExit(f"sparse solver disagrees on sweeps at {n}² {conn}")
                row["sparse_s"] = sps_s
                row["sparse_mbps"] = sps.backups / sps_s / 1e6
            if n <= args.naive_max:
                k = args.naive_sweeps
                nav = value_iteration_naive(mdp, tol=0.0, max_sweeps=k)
                ref = value_iteration(mdp, tol=0.0, max_sweeps=k)
                fin = np.isfinite(ref.values)
                err = float(np.abs(nav.values[fin] - ref.values[fin]).max())
                if err > 1e-9:
                    raise SystemExit(f"naive loop disagrees with numpy ({err}) at {n}² {conn}")
                per_sweep = nav.solve_time_s / k
                row["naive_est_s"] = per_sweep * vec.sweeps
                row["naive_full"] = False
                if row["naive_est_s"] <= args.naive_full_s:  # cheap enough: a full solve
                    nav = value_iteration_naive(mdp, tol=args.tol)
                    if nav.sweeps != vec.sweeps:
                        raise SystemExit(f"naive loop disagrees on sweeps at {n}² {conn}")
                    per_sweep = nav.solve_time_s / nav.sweeps
                    row["naive_est_s"] = nav.solve_time_s
                    row["naive_full"] = True
                row["naive_sweep_s"] = per_sweep
                row["naive_mbps"] = states / per_sweep / 1e6
            rows.append(row)
            _print_row(row)
    return rows


HEADER = (
    f"{'grid':>9} {'A':>2} {'states':>7} {'sweeps':>6} | {'numpy s':>8} {'Mb/s':>6} | "
    f"{'sparse s':>8} {'Mb/s':>6} | {'naive s':>9} {'Mb/s':>6} | {'np/naive':>8} {'np/sparse':>9}"
)


def _fmt(v: float | None, spec: str, width: int) -> str:
    return f"{'-':>{width}}" if v is None else f"{v:{width}{spec}}"


def _print_row(r: dict) -> None:
    naive_s = r.get("naive_est_s")
    mark = "" if r.get("naive_full") else "~"
    naive_txt = f"{mark + format(naive_s, '.2f'):>9}" if naive_s is not None else f"{'-':>9}"
    ratio_n = r["numpy_mbps"] / r["naive_mbps"] if "naive_mbps" in r else None
    ratio_s = r["numpy_mbps"] / r["sparse_mbps"] if "sparse_mbps" in r else None
    print(
        f"{r['grid']:>9} {r['actions']:>2} {r['states']:>7} {r['sweeps']:>6} | "
        f"{r['numpy_s']:8.3f} {r['numpy_mbps']:6.1f} | "
        f"{_fmt(r.get('sparse_s'), '.3f', 8)} {_fmt(r.get('sparse_mbps'), '.1f', 6)} | "
        f"{naive_txt} {_fmt(r.get('naive_mbps'), '.2f', 6)} | "
        f"{_fmt(ratio_n, '.0f', 7)}× {_fmt(ratio_s, '.1f', 8)}×",
        flush=True,
    )


def _aims(rows: list[dict]) -> list[str]:
    out = []
    largest = max(r["cells"] for r in rows)
    big = [r for r in rows if r["cells"] == largest]
    for r in big:
        ok = r["numpy_mbps"] >= 20.0
        out.append(f"{'met ' if ok else 'MISS'} ≥ 20 M backups/s on {r['grid']} A={r['actions']}:"
                   f" {r['numpy_mbps']:.1f}")
    for r in rows:
        if r["grid"] == "500x500" and r["actions"] == 8:
            ok = r["numpy_total_s"] <= 4.0
            out.append(f"{'met ' if ok else 'MISS'} 500² 8 moves within 4 s: "
                       f"{r['numpy_total_s']:.2f} s (sweeps {r['numpy_s']:.2f} s, "
                       f"{r['sweeps']} sweeps)")
    with_naive = [r for r in rows if "naive_mbps" in r]
    if with_naive:
        ratios = [r["numpy_mbps"] / r["naive_mbps"] for r in with_naive]
        top = max(r["cells"] for r in with_naive)
        at_top = [r["numpy_mbps"] / r["naive_mbps"] for r in with_naive if r["cells"] == top]
        ok = min(at_top) >= 100.0
        out.append(f"{'met ' if ok else 'MISS'} ≥ 100× the naive loop on the largest grid it ran "
                   f"({with_naive[-1]['grid']}): {min(at_top):.0f}× .. {max(at_top):.0f}× "
                   f"(all grids: {min(ratios):.0f}× .. {max(ratios):.0f}×)")
    return out


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="50² and 100² grids only (< 30 s)")
    ap.add_argument("--sizes", type=int, nargs="+", default=None, help="grid sides")
    ap.add_argument("--actions", type=int, nargs="+", default=[4, 8], choices=[4, 8])
    ap.add_argument("--repeat", type=int, default=3, help="solves per config (best is kept)")
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--naive-sweeps", type=int, default=3)
    ap.add_argument("--naive-max", type=int, default=200, help="largest side for the naive loop")
    ap.add_argument("--naive-full-s", type=float, default=3.0,
                    help="solve fully with the naive loop when that takes at most this long")
    ap.add_argument("--sparse-max", type=int, default=500, help="largest side for scipy.sparse")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default="", help="write the rows and aims to this JSON file")
    args = ap.parse_args(argv)
    if args.sizes is None:
        args.sizes = [50, 100] if args.quick else [50, 100, 200, 500]
    if args.quick:
        args.repeat = min(args.repeat, 2)
    t0 = time.perf_counter()
    print(HEADER)
    rows = run(args)
    aims = _aims(rows)
    print()
    for line in aims:
        print(line)
    print(f"\ntotal wall time {time.perf_counter() - t0:.1f} s "
          "(timings are best-of-repeat sweep times; the machine is shared)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"rows": rows, "aims": aims, "args": vars(args)}, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
