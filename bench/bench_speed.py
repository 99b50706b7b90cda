"""Speed of the headless mission runner against a baseline git ref, in the same run.

    python bench/bench_speed.py [--ref main] [--family rooms] [--seed 0]
                                [--max-ticks 600] [--repeat 3]

Extracts the baseline's Python packages (``git archive REF``) into a temporary
directory and runs one benchmark batch (every usable strategy on one generated
world, as ``msl-benchmark`` does) alternately with the baseline's code and
with this tree's code, each in a fresh process. Prints the CPU time of each
(``time.process_time`` inside the child: the batch only, imports excluded; the
best of ``--repeat`` runs counts, the machine is shared), the speed-up ratio
baseline / this tree, and whether the mission reports are identical (every
field except wall and CPU times), which a pure speed change must keep.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: source directories holding the Python packages the runner imports
PKG_DIRS = ("msl_agents", "msl_sim", "msl_planner", "msl_interfaces", "msl_localization")

CHILD = r"""
import hashlib, json, sys, time
from msl_agents.benchmark.jobs import Job, run_job
from msl_agents.search import registry
fam, seed, ticks = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
names = tuple(n for n in registry.names() if registry.unusable(n) is None)
job = Job(names, family=fam, seed=seed, max_ticks=ticks)
c = time.process_time()
reps = run_job(job)
cpu = time.process_time() - c
skip = {"wall_s", "wall_time_s", "ticks_per_s", "batch_wall_s", "batch_cpu_s", "cpu_s"}
clean = [{k: v for k, v in r.items() if k not in skip} for r in reps]
digest = hashlib.sha256(json.dumps(clean, sort_keys=True, default=str).encode()).hexdigest()
print(json.dumps({"cpu": cpu, "digest": digest, "n": len(reps),
                  "module": __import__("msl_agents").__file__}))
"""


def _extract(ref: str, dest: Path) -> None:
    """The baseline's package directories of ``ref`` into ``dest``."""
    arch = subprocess.run(["git", "-C", str(ROOT), "archive", ref, *PKG_DIRS],
                          check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=arch, check=True)


def _run(src: Path, args: argparse.Namespace) -> dict:
    """One batch in a fresh process importing the packages under ``src``."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(src / d) for d in PKG_DIRS]
                                        + [env.get("PYTHONPATH", "")])
    out = subprocess.run([sys.executable, "-c", CHILD, args.family, str(args.seed),
                          str(args.max_ticks)], env=env, check=True, capture_output=True,
                         text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    """Print the CPU time of the baseline and of this tree, their ratio and identity."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", default="main", help="baseline git ref")
    ap.add_argument("--family", default="rooms")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-ticks", type=int, default=600)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_speed_") as tmp:
        base_src = Path(tmp)
        _extract(args.ref, base_src)
        runs: dict[str, list[dict]] = {"base": [], "new": []}
        for _ in range(args.repeat):  # alternate, so both see the same machine load
            runs["base"].append(_run(base_src, args))
            runs["new"].append(_run(ROOT, args))
    base = min(r["cpu"] for r in runs["base"])
    new = min(r["cpu"] for r in runs["new"])
    same = len({r["digest"] for r in runs["base"] + runs["new"]}) == 1
    n = runs["new"][0]["n"]
    print(f"{args.family}:{args.seed}, {n} missions, {args.max_ticks or 'all'} ticks; "
          f"load average {os.getloadavg()[0]:.1f}; best of {args.repeat}")
    print(f"baseline ({args.ref}): {base:7.2f} CPU s   ({runs['base'][0]['module']})")
    print(f"this tree        : {new:7.2f} CPU s   ({runs['new'][0]['module']})")
    print(f"speed-up         : {base / new:5.2f} x")
    print(f"reports identical: {same}")
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()
