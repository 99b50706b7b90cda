"""The tables of docs/benchmark.md "Results" from one ``msl-benchmark`` output directory.

    python bench/bench_doc_tables.py DIR

Reads ``DIR/summary.json`` and ``DIR/reports.jsonl`` and prints, as Markdown:
the pooled table (strategies by successes), the successes per family
(``k/n``), the scaling study, the declaration counts the page quotes (reports,
false reports and confirmations, rejections, unreachable targets) and the CPU
time of the run (per study and family: the sum of each batch's
``batch_cpu_s``; half of it is the idle two-worker estimate). Runs nothing.
"""

from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path
from typing import Any


def _num(x: Any, digits: int = 2) -> str:
    """A number with ``digits`` decimals, "–" for None or NaN."""
    return "–" if x is None or x != x else f"{x:.{digits}f}"


def pooled_table(summary: list[dict[str, Any]]) -> tuple[str, list[str]]:
    """The pooled table and the strategy order (most successes first)."""
    rows = sorted((s for s in summary if s["study"] == "main" and s["family"] == "all"),
                  key=lambda s: (-s["successes"], s["p_fail"]))
    out = ["| strategy | runs | success | P(fail) [95 % CI] | T all, s: median [IQR] | "
           "T / T_cov | T / T_lawnmower | precision | recall | AUC |",
           "|---|---:|---:|---|---|---:|---:|---:|---:|---:|"]
    for s in rows:
        t = "–" if s["t_med"] is None or s["t_med"] != s["t_med"] else \
            f"{s['t_med']:.0f} [{s['t_q1']:.0f}, {s['t_q3']:.0f}]"
        out.append(f"| {s['strategy']} | {s['n']} | {s['successes']} | {s['p_fail']:.2f} "
                   f"[{s['p_fail_lo']:.2f}, {s['p_fail_hi']:.2f}] | {t} | {_num(s['tcov_med'])} | "
                   f"{_num(s['lm_med'])} | {_num(s['precision'])} | {_num(s['recall'])} | "
                   f"{_num(s['auc_mean'], 3)} |")
    return "\n".join(out), [s["strategy"] for s in rows]


def family_table(summary: list[dict[str, Any]], order: list[str]) -> str:
    """Successes out of runs per strategy and family."""
    main = {(s["strategy"], s["family"]): s for s in summary
            if s["study"] == "main" and s["family"] != "all"}
    fams = sorted({f for _, f in main})
    out = ["| strategy | " + " | ".join(fams) + " |", "|---|" + "---:|" * len(fams)]
    for st in order:
        cells = [f"{main[(st, f)]['successes']}/{main[(st, f)]['n']}" if (st, f) in main else "–"
                 for f in fams]
        out.append(f"| {st} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def counts(reports: list[dict[str, Any]]) -> dict[str, Any]:
    """Declaration counts over the main study's missions and the run's CPU time."""
    main = [r for r in reports if r.get("study") == "main"]

    def total(key: str) -> int:
        return int(sum(r.get(key) or 0 for r in main if isinstance(r.get(key), int | float)))

    cpu: dict[str, float] = collections.defaultdict(float)
    seen = set()
    for r in reports:
        key = (r.get("study"), r.get("family"), r.get("batch_seed"), r.get("n_search"))
        if key not in seen:  # every mission of a batch carries the batch's CPU time
            seen.add(key)
            cpu[f"{r.get('study')}/{r.get('family')}"] += float(r.get("batch_cpu_s") or 0.0)
    false_conf = collections.Counter(f"{r['family']}/{r['strategy']}" for r in main
                                     if r.get("false_confirmations"))
    return {"missions": len(main), "reports": total("reports_received"),
            "false_reports": total("false_reports"),
            "false_confirmations": total("false_confirmations"),
            "false_confirmations_where": dict(false_conf),
            "rejected": total("reports_rejected"), "unreachable": total("targets_unreachable"),
            "batches": len(seen), "cpu_s": {k: round(v, 1) for k, v in sorted(cpu.items())},
            "cpu_s_total": round(sum(cpu.values()), 1)}


def main() -> None:
    """Print the tables and counts of the run in ``DIR``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", help="an msl-benchmark output directory")
    d = Path(ap.parse_args().dir)
    summary = json.loads((d / "summary.json").read_text())
    table, order = pooled_table(summary["summary"])
    print(table, "\n")
    print(family_table(summary["summary"], order), "\n")
    print("scaling:", json.dumps(summary["scaling"], indent=1, default=str), "\n")
    reports = [json.loads(line) for line in (d / "reports.jsonl").read_text().splitlines()
               if line.strip()]
    print(json.dumps(counts(reports), indent=1))
    print("meta:", json.dumps(summary["meta"], default=str))


if __name__ == "__main__":
    main()
