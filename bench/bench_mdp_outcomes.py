#!/usr/bin/env python3
"""What the MDP agent does with the reports: whole missions through ``msl-mission``.

For every (scenario, seed, serving order) it runs one mission (lockstep, no
bag) and reads ``report.json``: termination, sources confirmed, false
confirmations (a confirmation with no unconfirmed source within the confirm
radius), rejections of reports that were within the confirm radius of a true
source ("true sources rejected"), targets dropped as unreachable, and what
became of every report (``report_outcomes``: confirmed / rejected / unreachable
/ merged / pending when the mission ended). Rates come with Wilson 95 %
intervals over the runs.

Usage (source ``ros2_ws/env.sh`` first; one mission at a time, niced)::

    python bench/bench_mdp_outcomes.py --shipped --seeds 10              # every shipped scenario
    python bench/bench_mdp_outcomes.py --family warehouse --family-seeds 0 1 2 \\
        --orders fifo nearest --localization pf                         # the issue's case
    python bench/bench_mdp_outcomes.py --quick                          # 2 missions, ~2 min

Writes ``runs.jsonl`` (one line per mission) and ``summary.md`` into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SHIPPED = ("default_mission", "fig515_geodesic", "maze_three", "open_two_gaussian",
           "tide_world", "walls_30x20")


def wilson(k: int, n: int) -> tuple[float, float]:
    """95 % Wilson score interval of k successes in n trials (0..1; (0, 1) for n = 0),
    from ``scipy.stats.binomtest``."""
    if n == 0:
        return (0.0, 1.0)
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(0.95, method="wilson")
    return (float(ci.low), float(ci.high))


def one(scenario: str, seed: int, order: str, localization: str, out: Path,
        extra: list[str]) -> dict:
    """Run one mission; the row of runs.jsonl."""
    run_dir = out / f"{Path(scenario).stem}-s{seed}-{order}-{localization}"
    cmd = ["nice", "-n", "10", "msl-mission", scenario, "-o", str(run_dir), "--overwrite",
           "--no-record", "--seed", str(seed), "--order", order, "--localization", localization,
           *extra]
    t0 = time.monotonic()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=7200)
    row: dict = {"scenario": Path(scenario).stem, "seed": seed, "order": order,
                 "localization": localization, "exit": proc.returncode,
                 "wall_s": round(time.monotonic() - t0, 1)}
    rep_path = run_dir / "report.json"
    if not rep_path.exists():
        row["error"] = (proc.stdout + proc.stderr)[-2000:]
        return row
    rep = json.loads(rep_path.read_text())
    rej = rep.get("rejections", [])
    ro = rep.get("report_outcomes") or {}
    row.update({
        "termination": rep["termination"], "success": rep["success"],
        "sim_time_s": rep["sim_time_s"], "sources": len(rep["sources"]),
        "confirmed": rep["sources_confirmed"],
        "false_confirmations": rep.get("false_confirmations", 0),
        "reports_received": rep.get("reports_received", 0),
        "false_reports": rep.get("false_reports", 0),
        "rejected": rep.get("reports_rejected", 0),
        "true_rejected": sum(1 for r in rej if r["kind"] == "reject" and r["source"] >= 0),
        "unreachable": rep.get("targets_unreachable", 0),
        "true_unreachable": sum(1 for r in rej if r["kind"] == "unreachable"
                                and r["source"] >= 0),
        "pending_at_end": ro.get("pending"), "merged": ro.get("merged"),
        "lockstep_timeouts": rep.get("lockstep_timeouts"),
        "confirm_times": [s["confirmed_at_s"] for s in rep["sources"]],
        "errors_m": [s["error_m"] for s in rep["sources"] if s["confirmed_at_s"] is not None],
        "reasons": [r["reason"] for r in rej],
    })
    return row


def summary(rows: list[dict]) -> str:
    """Markdown table per (scenario, order, localization), with totals."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        if "termination" in r:
            groups.setdefault((r["scenario"], r["order"], r["localization"]), []).append(r)
    lines = ["| scenario | order | loc | runs | success (Wilson 95 %) | sources confirmed | "
             "false confirmations | true sources rejected | rejected (all) | unreachable | "
             "pending at end | mean sim time of success s |",
             "| --- | --- | --- | ---: | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    tot = {"runs": 0, "succ": 0, "src": 0, "conf": 0, "fc": 0, "tr": 0}
    for (scn, order, loc), rs in sorted(groups.items()):
        n, k = len(rs), sum(r["success"] for r in rs)
        lo, hi = wilson(k, n)
        src, conf = sum(r["sources"] for r in rs), sum(r["confirmed"] for r in rs)
        times = [r["sim_time_s"] for r in rs if r["success"]]
        mt = f"{sum(times) / len(times):.0f}" if times else "–"
        lines.append(
            f"| {scn} | {order} | {loc} | {n} | {k}/{n} ({lo:.2f}–{hi:.2f}) | {conf}/{src} | "
            f"{sum(r['false_confirmations'] for r in rs)} | {sum(r['true_rejected'] for r in rs)}"
            f" | {sum(r['rejected'] for r in rs)} | {sum(r['unreachable'] for r in rs)} | "
            f"{sum(r['pending_at_end'] or 0 for r in rs)} | {mt} |")
        tot["runs"] += n
        tot["succ"] += k
        tot["src"] += src
        tot["conf"] += conf
        tot["fc"] += sum(r["false_confirmations"] for r in rs)
        tot["tr"] += sum(r["true_rejected"] for r in rs)
    n_conf = sum(r["confirmed"] + r["false_confirmations"] for g in groups.values() for r in g)
    lo, hi = wilson(tot["fc"], n_conf)
    lines.append(f"\nTotal: {tot['runs']} missions, {tot['succ']} successful; sources "
                 f"confirmed {tot['conf']}/{tot['src']}; false confirmations {tot['fc']} of "
                 f"{n_conf} confirmations (Wilson 95 % {lo:.3f}–{hi:.3f}); true sources "
                 f"rejected {tot['tr']}.")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--shipped", action="store_true", help="every shipped scenario")
    ap.add_argument("--scenarios", nargs="*", default=[], help="scenario names or files")
    ap.add_argument("--seeds", type=int, default=10, help="simulator seeds 0..N-1")
    ap.add_argument("--family", default=None, help="also generated worlds of this family")
    ap.add_argument("--family-seeds", type=int, nargs="*", default=[0, 1, 2])
    ap.add_argument("--orders", nargs="+", default=["fifo"], choices=("fifo", "nearest"))
    ap.add_argument("--localization", default="perfect", choices=("perfect", "pf"))
    ap.add_argument("--quick", action="store_true", help="default_mission, 2 seeds")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--extra", default="", help="more msl-mission arguments")
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="mdp_outcomes_"))
    out.mkdir(parents=True, exist_ok=True)
    scenarios = list(args.scenarios) + (list(SHIPPED) if args.shipped else [])
    seeds = list(range(args.seeds))
    if args.quick:
        scenarios, seeds = ["default_mission"], [0, 1]
    jobs = [(s, seed) for s in scenarios for seed in seeds]
    if args.family:
        gen = out / "worlds"
        gen.mkdir(exist_ok=True)
        for fs in args.family_seeds:
            path = gen / f"{args.family}_{fs}.yaml"
            subprocess.run(["msl-scenario", "generate", args.family, "--seed", str(fs),
                            "-o", str(path)], check=True)
            jobs.append((str(path), 0))
    rows = []
    with open(out / "runs.jsonl", "a") as fh:
        for scn, seed in jobs:
            for order in args.orders:
                row = one(scn, seed, order, args.localization, out, args.extra.split())
                rows.append(row)
                fh.write(json.dumps(row) + "\n")
                fh.flush()
                print(json.dumps({k: row.get(k) for k in (
                    "scenario", "seed", "order", "termination", "confirmed", "sources",
                    "false_confirmations", "true_rejected", "unreachable", "pending_at_end",
                    "wall_s")}), flush=True)
    text = summary(rows)
    (out / "summary.md").write_text(text + "\n")
    print(text)
    print(f"\nruns: {out / 'runs.jsonl'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
