#!/usr/bin/env python3
"""Lockstep simulator throughput against the raw rclpy round-trip rate.

Measures, in one run on this machine:

1. the raw two-process rclpy round trip (a ping process publishes a
   ``TwistStamped``, an echo process answers, reliable QoS, ``spin_once``):
   the ceiling for any lockstep loop, since each tick needs at least one
   round trip sim -> controller -> sim;
2. lockstep ticks/s of ``msl-sim`` with 1, 3 and 8 robots driven by the
   scripted driver (one process serving all robots), perfect localization,
   with ``msl-bag record`` recording every topic;
3. with ``--team``: the real team through ``msl-mission`` (one process per search
   agent, the localization node with a particle filter per robot, the MDP agent,
   the recorder) for 3 and 8 search agents, in four layouts: separate processes
   or one ``msl-container`` process (``--single-process``), each with rclpy's
   SingleThreadedExecutor or ``rclpy.experimental.EventsExecutor``
   (``MSL_EXECUTOR``);

and prints ticks/s next to the round-trip rate and their ratio.

Usage: ``python bench/bench_lockstep.py [--ticks 1000] [--robots 1 3 8] [--no-record]``,
``python bench/bench_lockstep.py --team [--ticks 600] [--robots 3 8]``
(source ``ros2_ws/env.sh`` first).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
NICE: list[str] = []  # set by --nice-recorder (default 19, as msl-mission runs it)
ROOT = HERE.parent


def _env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env


def pingpong(n: int, domain: int) -> float:
    """Round trips per second between two processes (n round trips)."""
    env = _env(domain)
    echo = subprocess.Popen([sys.executable, str(HERE / "pingpong.py"), "echo"], env=env)
    try:
        out = subprocess.run([sys.executable, str(HERE / "pingpong.py"), "ping", str(n)],
                             env=env, capture_output=True, text=True, timeout=120, check=True)
        return float(out.stdout.strip().splitlines()[-1])
    finally:
        echo.send_signal(signal.SIGINT)
        echo.wait(timeout=10)


def scenario_with(robots: int, tmp: Path, mdp: bool = False) -> Path:
    """The default mission with ``robots`` search agents (and the MDP agent) and no
    timeout in sight."""
    from msl_sim.scenario import find_scenario

    data = yaml.safe_load(find_scenario("default_mission").read_text())
    data.setdefault("robots", {})
    data["robots"]["search_agents"] = robots
    data["robots"]["mdp_agent"] = mdp
    data["robots"].pop("starts", None)
    data.setdefault("mission", {})
    data["mission"]["max_time"] = 1e6
    data["mission"]["coverage_goal"] = 1.0
    data["name"] = f"bench_{robots}{'_mdp' if mdp else ''}"
    p = tmp / f"{data['name']}.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def lockstep(robots: int, ticks: int, record: bool, domain: int, tmp: Path) -> dict:
    """Run the simulator for ``ticks`` ticks; returns ticks/s and recorder counts."""
    env = _env(domain)
    scn = scenario_with(robots, tmp)
    out = tmp / f"run_{robots}"
    names = [f"agent_{i}" for i in range(robots)]
    procs = []
    rec = None
    if record:
        rec = subprocess.Popen([*NICE, "msl-bag", "record", "-o", str(out / "bag"),
                                "--use-sim-time"],
                               env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
        time.sleep(1.0)
    procs.append(subprocess.Popen(
        ["scripted-driver", "--ros-args", "-p", f"robots:=[{','.join(names)}]",
         "-p", "use_sim_time:=true"], env=env, stdout=subprocess.DEVNULL,
        stderr=subprocess.STDOUT))
    sim = subprocess.run(
        ["msl-sim", "--ros-args", "-p", f"scenario:={scn}", "-p", "perfect_localization:=true",
         "-p", f"max_ticks:={ticks}", "-p", f"output_dir:={out}", "-p", "lockstep_timeout:=1.0",
         "-p", "lost_after:=1000000", "-p", f"wait_subscribers:={1 if record else 0}"],
        env=env, capture_output=True, text=True, timeout=600)
    for p in procs:
        p.send_signal(signal.SIGINT)
        p.wait(timeout=10)
    rep = json.loads((out / "report.json").read_text())
    result = {"robots": robots, "ticks": rep["ticks"], "ticks_per_s": rep["ticks_per_s"],
              "lost": rep.get("lost_robots", [])}
    if rec is not None:
        time.sleep(0.5)
        rec.send_signal(signal.SIGINT)
        rec.wait(timeout=30)
        meta = yaml.safe_load((out / "bag" / "metadata.yaml").read_text())
        counts = {t["topic_metadata"]["name"]: t["message_count"]
                  for t in meta["rosbag2_bagfile_information"]["topics_with_message_count"]}
        result["recorded_clock"] = counts.get("/clock", 0)
        result["recorded_gradient_0"] = counts.get("/agent_0/gradient", 0)
    if sim.returncode != 0:
        print(sim.stderr[-2000:], file=sys.stderr)
    return result


#: (label, msl-mission arguments, MSL_EXECUTOR) of the --team layouts
LAYOUTS = (("processes, SingleThreadedExecutor", [], "single"),
           ("processes, EventsExecutor", [], "events"),
           ("one container, SingleThreadedExecutor", ["--single-process"], "single"),
           ("one container, EventsExecutor", ["--single-process"], "events"))


def team(robots: int, ticks: int, record: bool, domain: int, tmp: Path, layout: list[str],
         executor: str) -> dict:
    """The real team through msl-mission for ``ticks`` ticks; ticks/s and health."""
    env = _env(domain)
    env["MSL_EXECUTOR"] = executor
    scn = scenario_with(robots, tmp, mdp=True)
    out = tmp / f"team_{robots}_{executor}_{len(layout)}"
    cmd = ["msl-mission", str(scn), "-o", str(out), "--overwrite", "--localization", "pf",
           "--max-ticks", str(ticks), "--no-respawn", "--lockstep-timeout", "5.0",
           # a node that dies (not respawned here) would leave 5 s ticks: give up early
           "--wall-limit", str(max(180.0, 0.5 * ticks)),
           "--domain-id", str(domain), *layout]
    if not record:
        cmd.append("--no-record")
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=3600)
    rep = json.loads((out / "report.json").read_text())
    if proc.returncode != 0:
        print(proc.stdout[-2000:], proc.stderr[-2000:], file=sys.stderr)
    died = [line for line in (proc.stdout + proc.stderr).splitlines() if " exited with " in line]
    return {"robots": robots, "ticks": rep["ticks"], "ticks_per_s": rep["ticks_per_s"],
            "died": died,
            "timeouts": rep.get("lockstep_timeouts"), "lost": rep.get("lost_robots", [])}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ticks", type=int, default=1000)
    ap.add_argument("--robots", type=int, nargs="+", default=[1, 3, 8])
    ap.add_argument("--pings", type=int, default=3000)
    ap.add_argument("--no-record", dest="record", action="store_false")
    ap.add_argument("--team", action="store_true",
                    help="the real team through msl-mission in four layouts (see above)")
    ap.add_argument("--executors", nargs="+", default=["single", "events"],
                    choices=["single", "events"],
                    help="--team: MSL_EXECUTOR values to run (events = rclpy's "
                         "experimental EventsExecutor)")
    ap.add_argument("--nice-recorder", type=int, default=19,
                    help="run the recorder under `nice -n N` (it has deep queues and can lag)")
    args = ap.parse_args()
    if args.nice_recorder:
        NICE[:] = ["nice", "-n", str(args.nice_recorder)]
    from msl_sim.domains import claim_domain

    claim = claim_domain()
    domain = claim.domain_id
    rt = pingpong(args.pings, domain)
    print(f"raw rclpy round trip (2 processes): {rt:8.0f} round trips/s  "
          f"(load average {os.getloadavg()[0]:.1f})")
    if args.team:
        with tempfile.TemporaryDirectory() as d:
            for n in args.robots:
                for label, layout, executor in LAYOUTS:
                    if executor not in args.executors:
                        continue
                    r = team(n, args.ticks, args.record, domain, Path(d), layout, executor)
                    print(f"team, {n} search agents + MDP agent + localization (pf)"
                          f"{' + recorder' if args.record else ''}, {label}: "
                          f"{r['ticks_per_s']:6.1f} ticks/s = {r['ticks_per_s'] / rt:6.3f} x "
                          f"round trip ({r['ticks']} ticks, {r['timeouts']} timeouts, load "
                          f"{os.getloadavg()[0]:.1f})"
                          + "".join(f"\n    DIED: {line}" for line in r["died"]), flush=True)
        rt2 = pingpong(args.pings, domain)
        print(f"raw rclpy round trip again: {rt2:8.0f} round trips/s")
        claim.release()
        return 0
    with tempfile.TemporaryDirectory() as d:
        for n in args.robots:
            r = lockstep(n, args.ticks, args.record, domain, Path(d))
            extra = ""
            if "recorded_clock" in r:
                extra = (f"  recorded /clock {r['recorded_clock']}, "
                         f"/agent_0/gradient {r['recorded_gradient_0']}")
            print(f"lockstep, {n} robot(s){' + recorder' if args.record else ''}: "
                  f"{r['ticks_per_s']:8.0f} ticks/s  = {r['ticks_per_s'] / rt:5.2f} x round trip"
                  f"  ({r['ticks']} ticks){extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
