"""``msl-mission``: bring up a whole mission, keep it alive, record it, print its summary.

There is no ``ros2 launch`` among the PyPI wheels, so this is the project's
launcher: it validates the scenario, starts the recorder, the simulator, the
localization node (``--localization pf``), one search agent per robot
(``search-agent``; one for the team with a team-coupled strategy) and the MDP
agent as separate processes on one ROS domain (loopback only), waits for the
simulator to finish the mission, stops everything in order (so the bag and the
report are complete) and prints a summary.

Respawn (on by default, ``--no-respawn``): like launch's ``respawn=True``, a node
that dies is started again (:mod:`msl_sim.supervise`); a respawned localization
node is re-initialised from the last poses it published, a respawned MDP agent
gets its decisions and the reports back, a respawned recorder writes the next
file of the same bag. ``report.json`` lists the restarts.

Output (default ``bags/<scenario>-<UTC stamp>/``; an existing non-empty directory
is refused unless ``--overwrite``)::

    bag/            rosbag2 directory: metadata.yaml + bag_0.mcap (...)
    report.json     the referee's mission report (+ mission.png), restarts, strategy
    logs/           one log file per process
    processes.json  pid of every process
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import sys
import time
from pathlib import Path
from typing import Any

from msl_runtime import contract as C
from msl_sim.domains import DomainClaim, claim_domain
from msl_sim.errors import EXIT_INVALID_INPUT, ConfigError
from msl_sim.mission_plan import OUTPUTS, MissionPlan, attach_restores, ros_args
from msl_sim.scenario import find_scenario, load_scenario
from msl_sim.supervise import Supervisor

__all__ = ["MissionPlan", "main", "ros_args"]

def run(plan: MissionPlan, env: dict[str, str], wall_limit: float
        ) -> tuple[int, Supervisor, Any]:
    """Start the processes, keep them alive, wait for the simulator, stop the rest;
    returns the simulator's exit code, the supervisor and the (closed) watcher."""
    watcher = None
    if plan.respawn or plan.args.watch:
        from msl_sim.mission_watch import MissionWatcher

        localized = plan.scn.robot_names() if plan.args.localization == "pf" else []
        watcher = MissionWatcher(int(env["ROS_DOMAIN_ID"]), localized)
        attach_restores(plan, watcher)
    sup = Supervisor(plan.procs, plan.out / "logs", env, max_restarts=plan.args.max_restarts,
                     sim_time=watcher.sim_time if watcher else (lambda: None))
    interrupted = False

    def _sig(_s: int, _f: object) -> None:
        nonlocal interrupted
        interrupted = True

    old_int = signal.signal(signal.SIGINT, _sig)
    old_term = signal.signal(signal.SIGTERM, _sig)
    try:
        sup.start_all()
        deadline = time.monotonic() + wall_limit
        while not interrupted and time.monotonic() < deadline and not sup.essential_exited():
            sup.poll()
            time.sleep(0.2)
        if time.monotonic() >= deadline:
            print(f"msl-mission: wall-time limit {wall_limit:.0f} s reached", file=sys.stderr)
    finally:
        sup.stop_all()
        if watcher is not None:
            watcher.close()
        signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)
    sim = next(p for p in plan.procs if p.essential)
    code = sim.proc.returncode if sim.proc else 1
    return (130 if interrupted and code == 0 else code), sup, watcher


def complete_report(out: Path, plan: MissionPlan, sup: Supervisor,
                    watcher: Any = None) -> None:
    """Add what msl-mission knows to the simulator's report.json: restarts, strategy,
    MDP agent, recorder, what became of every report."""
    path = out / "report.json"
    if not path.exists():
        return
    rep = json.loads(path.read_text())
    if watcher is not None:
        rep["report_outcomes"] = watcher.outcomes(plan.scn.mission.confirm_radius)
    rep["restarts"] = sup.restart_records()
    rep["search"] = plan.info.get("search")
    rep["mdp"] = plan.info.get("mdp_agent")
    rep["respawn"] = plan.respawn
    if "recorder" in plan.info:
        rec = plan.info["recorder"]
        n = sum(1 for r in sup.restarts if r.process == "recorder")
        rep["recorder"] = {"bag": rec["bag"], "restarts": n,
                           "appended": bool(n and rec["append"]),
                           "restart_dirs": rec["restart_dirs"]}
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(rep, indent=2, allow_nan=False))
    tmp.replace(path)


def _summary(out: Path) -> str:
    rep_path = out / "report.json"
    if not rep_path.exists():
        return f"no report written (see {out / 'logs'})"
    rep = json.loads(rep_path.read_text())
    search = rep.get("search") or {}
    lines = [
        f"mission {rep['scenario']} (seed {rep['seed']}): {rep['termination']}, "
        f"success={rep['success']}",
        f"  {rep['ticks']} ticks, {rep['sim_time_s']:.1f} s sim in {rep['wall_time_s']:.1f} s "
        f"wall ({rep['ticks_per_s'] or 0:.0f} ticks/s), coverage {rep['coverage']:.1%}"
        + (f", search {search['strategy']} ({search['node']})" if search.get("node") else ""),
        f"  sources confirmed {rep['sources_confirmed']}/{len(rep['sources'])}, "
        f"false reports {rep['false_reports']}, false confirmations "
        f"{rep.get('false_confirmations', 0)}, rejected {rep.get('reports_rejected', 0)}, "
        f"unreachable {rep.get('targets_unreachable', 0)}",
    ]

    def _t(v: float | None) -> str:
        return "never" if v is None else f"at {v:.1f} s"

    for s in rep["sources"]:
        err = "" if s["error_m"] is None else f", error {s['error_m']:.2f} m"
        lines.append(f"    source at ({s['x']:.1f}, {s['y']:.1f}) I={s['intensity']:.2f}: "
                     f"reported {_t(s['reported_at_s'])}, confirmed {_t(s['confirmed_at_s'])}"
                     f"{err}")
    ro = rep.get("report_outcomes")
    if ro:
        lines.append(f"  reports {ro['reports']}: confirmed {ro['confirmed']}, rejected "
                     f"{ro['rejected']}, unreachable {ro['unreachable']}, merged as duplicates "
                     f"{ro['merged']}, pending at the end {ro['pending']}")
    for rj in rep.get("rejections", []):
        lines.append(f"    {rj['kind']} {rj['report_robot']}#{rj['report_id']} at "
                     f"({rj['x']:.1f}, {rj['y']:.1f}) at {rj['t']:.1f} s: {rj['reason']}")
    for robot, loc in rep.get("localization", {}).items():
        if loc.get("rmse_m") is not None:
            lines.append(f"  {robot}: pose RMSE {loc['rmse_m']:.3f} m, "
                         f"max {loc['max_error_m']:.3f} m")
    for r in rep.get("restarts", []):
        when = "" if r["sim_time_s"] is None else f" at {r['sim_time_s']:.1f} s sim"
        lines.append(f"  restart {r['attempt']} of {r['process']} (exit {r['exit_code']})"
                     f"{when}" + (f": {r['note']}" if r["note"] else ""))
    lines.append(f"  report: {rep_path}")
    if (out / "bag" / "metadata.yaml").exists() or (out / "bag").is_dir():
        rec = rep.get("recorder") or {}
        more = ""
        if rec.get("restarts"):
            more = (f"; recorder restarted {rec['restarts']} time(s): " +
                    ("the next files of the same bag (nothing lost but the gaps)"
                     if rec.get("appended") else f"continued in {', '.join(rec['restart_dirs'])}"))
        lines.append(f"  bag:    {out / 'bag'}  (msl-bag info {out / 'bag'}){more}")
    return "\n".join(lines)


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="msl-mission", description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario", nargs="?", default="default_mission",
                    help="shipped scenario name or YAML path (default: default_mission)")
    ap.add_argument("-o", "--out", type=Path, default=None,
                    help="output directory (default: bags/<scenario>-<stamp>); must be new "
                         "or empty unless --overwrite")
    ap.add_argument("--overwrite", action="store_true",
                    help="replace the outputs of an earlier mission in --out")
    ap.add_argument("--no-record", dest="record", action="store_false",
                    help="do not record a bag")
    ap.add_argument("--localization", choices=("perfect", "pf"), default="perfect",
                    help="perfect: simulator publishes poses; pf: the localization node")
    ap.add_argument("--search", choices=C.SEARCH_STRATEGIES, default=None,
                    help=f"search strategy of the search agents (default {C.DEFAULT_SEARCH}; "
                         "without the search-agent node: lawnmower through scripted-driver)")
    ap.add_argument("--mdp", choices=("mdp", "idle"), default="mdp",
                    help="controller of mdp_agent (mdp-agent when installed)")
    ap.add_argument("--order", choices=("fifo", "nearest"), default="fifo",
                    help="order in which the MDP agent serves reports (default fifo, §7.2)")
    ap.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--max-ticks", type=int, default=0,
                    help="end the mission after this many ticks (0: the scenario's max_time)")
    ap.add_argument("--lockstep-timeout", type=float, default=None,
                    help="wall s the simulator waits for a tick's commands (default: the "
                         "scenario's mission.lockstep_timeout)")
    ap.add_argument("--record-args", default="",
                    help="extra arguments for msl-bag record, e.g. \"--compression zstd\"")
    ap.add_argument("--single-process", action="store_true",
                    help="run the robot-side nodes (localization, search agents, MDP agent) in "
                         "one msl-container process with one executor")
    ap.add_argument("--no-respawn", dest="respawn", action="store_false",
                    help="do not restart nodes that die (default: restart them)")
    ap.add_argument("--no-watch", dest="watch", action="store_false",
                    help="without respawn: do not watch reports and decisions either (no "
                         "report_outcomes in report.json)")
    ap.add_argument("--max-restarts", type=int, default=5,
                    help="restarts per process at most (default 5)")
    ap.add_argument("--domain-id", type=int, default=None,
                    help="ROS_DOMAIN_ID (default: ROS_DOMAIN_ID from the environment when set "
                         "and not 0, else a free id claimed for the run, see msl_sim.domains)")
    ap.add_argument("--wall-limit", type=float, default=1800.0,
                    help="stop after this many wall seconds (default 1800)")
    return ap


def prepare_out(out: Path, overwrite: bool) -> None:
    """Create the output directory; refuse a used one unless ``overwrite``.

    Raises:
        ConfigError: ``out`` exists and is not empty (and not ``overwrite``), or is a file.
    """
    if out.exists() and not out.is_dir():
        raise ConfigError("--out", f"{out} exists and is not a directory")
    if out.is_dir() and any(out.iterdir()):
        if not overwrite:
            raise ConfigError("--out", f"{out} is not empty (an earlier mission?); choose a "
                                       "new directory or pass --overwrite")
        for name in os.listdir(out):
            if name in OUTPUTS or name.startswith("bag."):
                target = out / name
                shutil.rmtree(target) if target.is_dir() else target.unlink()
    out.mkdir(parents=True, exist_ok=True)


def main(argv: list[str] | None = None) -> int:
    """Entry point ``msl-mission``."""
    args = _parser().parse_args(argv)
    try:
        path = find_scenario(args.scenario)
        scn = load_scenario(path)
        root = Path(os.environ.get("MSL_ROOT", "."))
        out = args.out or (root / "bags" / f"{scn.name}-{time.strftime('%Y%m%d-%H%M%S')}")
        if args.max_restarts < 0:
            raise ConfigError("--max-restarts", "must be >= 0")
        plan = MissionPlan(scn, str(path), args, out)
        prepare_out(out, args.overwrite)
    except ConfigError as exc:
        print(f"msl-mission: {exc}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    claim: DomainClaim | None = None
    if args.domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(args.domain_id)
    elif os.environ.get("ROS_DOMAIN_ID", "0") in ("", "0"):
        claim = claim_domain()  # held for the run: parallel missions and tests never mix
        env["ROS_DOMAIN_ID"] = str(claim.domain_id)
    try:
        print(f"msl-mission: {scn.summary()} -> {out} (ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']})")
        code, sup, watcher = run(plan, env, args.wall_limit)
        complete_report(out, plan, sup, watcher)
    finally:
        if claim is not None:
            claim.release()
    print(_summary(out))
    return code


if __name__ == "__main__":
    sys.exit(main())
