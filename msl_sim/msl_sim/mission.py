"""``msl-mission``: bring up a whole mission, record it, print its summary.

There is no ``ros2 launch`` among the PyPI wheels, so this is the project's
launcher: it validates the scenario, starts the recorder, the simulator and
one controller per robot as separate processes on one ROS domain (loopback
only), waits for the simulator to finish the mission, stops everything in
order (so the bag and the report are complete) and prints a summary.

Output (default ``bags/<scenario>-<UTC stamp>/``)::

    bag/            rosbag2 directory: metadata.yaml + bag_0.mcap
    report.json     the referee's mission report (+ mission.png)
    logs/           one log file per process
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from msl_sim.domains import DomainClaim, claim_domain
from msl_sim.errors import EXIT_INVALID_INPUT, ConfigError
from msl_sim.scenario import Scenario, find_scenario, load_scenario


@dataclass
class ProcSpec:
    """One process of the mission."""

    name: str
    cmd: list[str]
    essential: bool = False  # the mission ends when this one exits
    stop_order: int = 1  # lower stops first
    proc: subprocess.Popen | None = field(default=None, repr=False)


def ros_args(params: dict[str, object], ns: str | None = None) -> list[str]:
    """``--ros-args -p k:=v ...`` for a parameter mapping (+ a namespace remap)."""
    out = ["--ros-args"]
    if ns:
        out += ["-r", f"__ns:=/{ns}"]
    for k, v in params.items():
        if isinstance(v, bool):
            s = "true" if v else "false"
        elif isinstance(v, list | tuple):
            s = "[" + ",".join(str(x) for x in v) + "]"
        else:
            s = str(v)
        out += ["-p", f"{k}:={s}"]
    return out


def _have(cmd: str) -> bool:
    return shutil.which(cmd) is not None


def plan(scn: Scenario, scenario_arg: str, args: argparse.Namespace, out: Path) -> list[ProcSpec]:
    """The processes of a mission, in start order."""
    procs: list[ProcSpec] = []
    perfect = args.localization == "perfect"
    if args.record:
        # niced: the recorder has deep queues and may lag a little; the lockstep chain
        # (simulator -> controllers) may not (3 robots: 144 -> 211 ticks/s, no loss)
        procs.append(ProcSpec("recorder", ["nice", "-n", "19", "msl-bag", "record",
                                           "-o", str(out / "bag"),
                                           "--use-sim-time", *args.record_args.split()],
                              stop_order=3))
    sim_params: dict[str, object] = {
        "scenario": scenario_arg, "perfect_localization": perfect, "mode": args.mode,
        "output_dir": str(out), "use_sim_time": False,
        # with a recorder, wait until it reads every per-robot topic: nothing is lost
        "wait_subscribers": 1 if args.record else 0, "start_timeout": 20.0,
    }
    if args.seed is not None:
        sim_params["seed"] = args.seed
    if args.max_ticks:
        sim_params["max_ticks"] = args.max_ticks
    procs.append(ProcSpec("sim", ["msl-sim", *ros_args(sim_params)], essential=True,
                          stop_order=0))
    robots = scn.robot_names()
    search = [r for r in robots if r.startswith("agent_")]
    if not perfect:
        procs.append(ProcSpec("localization", [
            "localization-node", *ros_args({"robots": robots, "use_sim_time": True})]))
    if search:
        procs.append(ProcSpec("search_agents", ["scripted-driver", *ros_args({
            "robots": search, "pattern": "lawnmower", "speed": scn.robots.thrust2,
            "report_sources": True, "use_sim_time": True})]))
    if "mdp_agent" in robots:
        if args.mdp == "mdp" and _have("mdp-agent"):
            procs.append(ProcSpec("mdp_agent", ["mdp-agent", *ros_args({
                "use_sim_time": True, "confirm_radius": scn.mission.confirm_radius,
                "thrust1": scn.robots.thrust1, "turn_step": scn.robots.turn_step,
                "dt": scn.mission.dt}, ns="mdp_agent")]))
        else:
            procs.append(ProcSpec("mdp_agent", ["scripted-driver", *ros_args(
                {"robots": ["mdp_agent"], "pattern": "idle", "use_sim_time": True})]))
    return procs


def _summary(out: Path) -> str:
    rep_path = out / "report.json"
    if not rep_path.exists():
        return f"no report written (see {out / 'logs'})"
    rep = json.loads(rep_path.read_text())
    lines = [
        f"mission {rep['scenario']} (seed {rep['seed']}): {rep['termination']}, "
        f"success={rep['success']}",
        f"  {rep['ticks']} ticks, {rep['sim_time_s']:.1f} s sim in {rep['wall_time_s']:.1f} s "
        f"wall ({rep['ticks_per_s'] or 0:.0f} ticks/s), coverage {rep['coverage']:.1%}",
        f"  sources confirmed {rep['sources_confirmed']}/{len(rep['sources'])}, "
        f"false reports {rep['false_reports']}",
    ]
    def _t(v: float | None) -> str:
        return "never" if v is None else f"at {v:.1f} s"

    for s in rep["sources"]:
        err = "" if s["error_m"] is None else f", error {s['error_m']:.2f} m"
        lines.append(f"    source at ({s['x']:.1f}, {s['y']:.1f}) I={s['intensity']:.2f}: "
                     f"reported {_t(s['reported_at_s'])}, confirmed {_t(s['confirmed_at_s'])}"
                     f"{err}")
    for robot, loc in rep.get("localization", {}).items():
        if loc.get("rmse_m") is not None:
            lines.append(f"  {robot}: pose RMSE {loc['rmse_m']:.3f} m, "
                         f"max {loc['max_error_m']:.3f} m")
    lines.append(f"  report: {rep_path}")
    if (out / "bag" / "metadata.yaml").exists():
        lines.append(f"  bag:    {out / 'bag'}  (msl-bag info {out / 'bag'})")
    return "\n".join(lines)


def run(procs: list[ProcSpec], out: Path, env: dict[str, str], wall_limit: float) -> int:
    """Start the processes, wait for the essential one, stop the rest; returns its code."""
    logs = out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    interrupted = False

    def _sig(_s: int, _f: object) -> None:
        nonlocal interrupted
        interrupted = True

    old_int = signal.signal(signal.SIGINT, _sig)
    old_term = signal.signal(signal.SIGTERM, _sig)
    code = 0
    try:
        for p in procs:
            fh = open(logs / f"{p.name}.log", "w")
            p.proc = subprocess.Popen(p.cmd, env=env, stdout=fh, stderr=subprocess.STDOUT,
                                      start_new_session=True)
            if p.name == "recorder":
                time.sleep(1.0)  # let the recorder discover the graph before the sim starts
        essential = [p for p in procs if p.essential]
        deadline = time.monotonic() + wall_limit
        while not interrupted and time.monotonic() < deadline:
            if any(p.proc.poll() is not None for p in essential):
                break
            for p in procs:
                if not p.essential and p.proc.poll() not in (None, 0):
                    print(f"msl-mission: {p.name} exited with {p.proc.returncode} "
                          f"(see {logs / (p.name + '.log')})", file=sys.stderr)
                    p.essential = True  # report once, keep going
            time.sleep(0.2)
        if time.monotonic() >= deadline:
            print(f"msl-mission: wall-time limit {wall_limit:.0f} s reached", file=sys.stderr)
    finally:
        for p in sorted(procs, key=lambda q: q.stop_order):
            if p.proc and p.proc.poll() is None:
                p.proc.send_signal(signal.SIGINT)
                try:
                    p.proc.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    p.proc.kill()
                    p.proc.wait()
        signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)
    sim = next(p for p in procs if p.essential)
    code = sim.proc.returncode if sim.proc else 1
    return 130 if interrupted and code == 0 else code


def main(argv: list[str] | None = None) -> int:
    """Entry point ``msl-mission``."""
    ap = argparse.ArgumentParser(prog="msl-mission", description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario", nargs="?", default="default_mission",
                    help="shipped scenario name or YAML path (default: default_mission)")
    ap.add_argument("-o", "--out", type=Path, default=None,
                    help="output directory (default: bags/<scenario>-<stamp>)")
    ap.add_argument("--no-record", dest="record", action="store_false",
                    help="do not record a bag")
    ap.add_argument("--localization", choices=("perfect", "pf"), default="perfect",
                    help="perfect: simulator publishes poses; pf: the localization node")
    ap.add_argument("--mdp", choices=("mdp", "idle"), default="mdp",
                    help="controller of mdp_agent (mdp-agent when installed)")
    ap.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--max-ticks", type=int, default=0,
                    help="end the mission after this many ticks (0: the scenario's max_time)")
    ap.add_argument("--record-args", default="",
                    help="extra arguments for msl-bag record, e.g. \"--compression zstd\"")
    ap.add_argument("--domain-id", type=int, default=None,
                    help="ROS_DOMAIN_ID (default: ROS_DOMAIN_ID from the environment when set "
                         "and not 0, else a free id claimed for the run, see msl_sim.domains)")
    ap.add_argument("--wall-limit", type=float, default=1800.0,
                    help="stop after this many wall seconds (default 1800)")
    args = ap.parse_args(argv)
    try:
        path = find_scenario(args.scenario)
        scn = load_scenario(path)
    except ConfigError as exc:
        print(f"msl-mission: {exc}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    root = Path(os.environ.get("MSL_ROOT", "."))
    out = args.out or (root / "bags" / f"{scn.name}-{time.strftime('%Y%m%d-%H%M%S')}")
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    claim: DomainClaim | None = None
    if args.domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(args.domain_id)
    elif os.environ.get("ROS_DOMAIN_ID", "0") in ("", "0"):
        claim = claim_domain()  # held for the run: parallel missions and tests never mix
        env["ROS_DOMAIN_ID"] = str(claim.domain_id)
    try:
        procs = plan(scn, str(path), args, out)
        print(f"msl-mission: {scn.summary()} -> {out} (ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']})")
        code = run(procs, out, env, args.wall_limit)
    finally:
        if claim is not None:
            claim.release()
    print(_summary(out))
    return code


if __name__ == "__main__":
    sys.exit(main())
