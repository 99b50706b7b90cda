"""The processes of a mission, for ``msl-mission`` (:mod:`msl_sim.mission`).

:class:`MissionPlan` turns a scenario and the command line into
:class:`~msl_sim.supervise.ProcSpec` processes in start order: the recorder, the
simulator, the localization node (``--localization pf``), the search agents (one
``search-agent`` per robot, one for the team with a team-coupled strategy; one
``scripted-driver`` lawnmower per robot when search-agent is not installed), the
MDP agent, optionally all robot-side nodes in one ``msl-container``
(``--single-process``). :func:`attach_restores` hooks what a respawned node gets
back (last poses, the MDP agent's resume file). Only parameters a node declares
(its shipped ``config/*.yaml``) are passed beyond the documented command lines.
"""

from __future__ import annotations

import argparse
import itertools
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from msl_runtime import contract as C
from msl_sim.errors import ConfigError
from msl_sim.scenario import Scenario
from msl_sim.supervise import ProcSpec

#: Node classes of the entry points ``--single-process`` runs in one msl-container.
NODE_CLASSES = {"localization-node": "msl_localization.localization_node:LocalizationNode",
                "scripted-driver": "msl_agents.scripted_driver:ScriptedDriver",
                "mdp-agent": "msl_planner.mdp_agent_node:MdpAgentNode",
                "search-agent": "msl_agents.search_agent.node:SearchAgentNode"}
#: Entries of a mission directory that ``--overwrite`` removes.
OUTPUTS = ("bag", "report.json", "mission.png", "logs", "state", "processes.json")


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


def declared(package: str, config: str) -> set[str]:
    """Parameter names a node declares, from its shipped ``config/<config>.yaml``
    (the mirror of its parameter dataclass); empty if not installed."""
    try:
        import yaml
        from ament_index_python.packages import get_package_share_directory

        path = Path(get_package_share_directory(package)) / "config" / f"{config}.yaml"
        data = yaml.safe_load(path.read_text())
        (node,) = data.values()
        return set(node["ros__parameters"])
    except Exception:  # not installed / not readable: declare nothing extra
        return set()


def _only(params: dict[str, object], names: set[str]) -> dict[str, object]:
    return {k: v for k, v in params.items() if k in names}


def _recorder_supports_resume() -> bool:
    """``msl-bag record --resume`` (continue a killed bag in its next file) is available."""
    try:
        out = subprocess.run(["msl-bag", "record", "--help"], capture_output=True, text=True,
                             timeout=60).stdout
    except (OSError, subprocess.TimeoutExpired):
        return False
    return "--resume" in out


class MissionPlan:
    """The processes of a mission (in start order) and what the report says about them."""

    def __init__(self, scn: Scenario, scenario_arg: str, args: argparse.Namespace,
                 out: Path) -> None:
        self.scn, self.args, self.out = scn, args, out
        self.lockstep = args.mode == "lockstep"
        self.seed = scn.seed if args.seed is None else args.seed
        self.sensor_qos = "reliable" if self.lockstep else "best_effort"
        self.procs: list[ProcSpec] = []
        self.contained: list[ProcSpec] = []  # nodes run inside the container process
        self.info: dict[str, Any] = {}
        self.respawn = args.respawn
        if args.record:
            self.procs.append(self._recorder())
        self.procs.append(self._sim(scenario_arg))
        robots = scn.robot_names()
        if args.localization == "pf":
            self.procs.append(self._localization(robots))
        searchers = self._search([r for r in robots if r.startswith("agent_")])
        self.procs += searchers
        if C.MDP_AGENT in robots:
            self.procs.append(self._mdp())
        if self.lockstep:  # the simulator starts once it sees every report / decision writer
            sim = next(p for p in self.procs if p.name == "sim")
            deciders = int(any(p.name == "mdp_agent" and p.cmd[0] == "mdp-agent"
                               for p in self.procs))
            sim.cmd += ["-p", f"wait_reporters:={_report_writers(searchers)}",
                        "-p", f"wait_deciders:={deciders}"]
            # ... and every controller holds its first answer until its team topics
            # matched (msl_runtime.start_gate): no report reaches a peer late
            for p in self.procs:
                if p.cmd[0] == "search-agent":
                    p.cmd += ["-p", f"wait_searchers:={len(searchers)}",
                              "-p", f"wait_deciders:={deciders}"]
                elif p.name == "mdp_agent" and p.cmd[0] == "mdp-agent":
                    p.cmd += ["-p", f"wait_searchers:={_report_writers(searchers)}"]
            # ... and the localization node holds its first poses until every reader of
            # /<robot>/pose matched (the niced recorder matched late and missed them)
            loc = next((p for p in self.procs if p.name == "localization"), None)
            if loc is not None and "wait_pose_readers" in declared("msl_localization",
                                                                   "localization"):
                counts = self.pose_readers(robots)
                loc.cmd += ["-p", "wait_pose_readers:=[" + ",".join(
                    str(counts[r]) for r in robots) + "]"]
        if args.single_process:
            self._contain()

    def pose_readers(self, robots: list[str]) -> dict[str, int]:
        """The subscriptions of each robot's ``/<robot>/pose`` in this mission: the
        simulator's referee (it scores the estimates), the robot's controller (a search
        agent, the team-coupled one, a scripted driver, the MDP agent), the MDP agent's
        peer subscriptions, the recorder (when it records the topic) and msl-mission's
        watcher (respawn or watch: it keeps the last poses for a respawned node)."""
        counts = dict.fromkeys(robots, 0)

        def add(names: list[str]) -> None:
            for r in names:
                if r in counts:
                    counts[r] += 1

        for p in self.procs:
            node, params, ns = _command_line(p.cmd)
            if node == "msl-sim" and params.get("perfect_localization") != "true":
                add(robots)
            elif node in ("search-agent", "scripted-driver"):
                own = _list(params["robots"]) if "robots" in params else [""]
                add([r or ns for r in own])
            elif node == "mdp-agent":
                add([ns] + [r for r in _list(params.get("peers", "[]")) if r and r != ns])
        if self.args.record:
            add([r for r in robots if _recorded(self.args.record_args,
                                                C.robot_topic(r, C.POSE))])
        if self.respawn or self.args.watch:  # msl_sim.mission_watch.MissionWatcher
            add(robots)
        return counts

    def _contain(self) -> None:
        """Run the robot-side nodes in one ``msl-container`` process (one executor)."""
        inside = [p for p in self.procs if p.cmd[0] in NODE_CLASSES]
        if not inside:
            return
        state = self.out / "state"

        def spec(k: int) -> list[str]:
            nodes = [{"class": NODE_CLASSES[p.cmd[0]],
                      "args": (p.command(k) if (k and p.command) else p.cmd)[1:]}
                     for p in inside]
            state.mkdir(parents=True, exist_ok=True)
            path = state / f"container_{k}.yaml"
            import yaml

            path.write_text(yaml.safe_dump({"nodes": nodes}, sort_keys=False))
            return ["msl-container", str(path)]

        def after(k: int) -> str:
            return "; ".join(n for n in (p.after_start(k) for p in inside if p.after_start) if n)

        self.procs = [p for p in self.procs if p not in inside]
        self.contained = inside
        self.procs.append(ProcSpec("robots", [], respawn=self.respawn, command=spec,
                                   after_start=after))
        self.info["single_process"] = [p.name for p in inside]

    # ------------------------------------------------------------ processes
    def _recorder(self) -> ProcSpec:
        # niced: the recorder has deep queues and may lag a little; the lockstep chain
        # (simulator -> controllers) may not (3 robots: 144 -> 211 ticks/s, no loss)
        base = ["nice", "-n", "19", "msl-bag", "record", "--use-sim-time",
                *self.args.record_args.split()]
        bag = self.out / "bag"
        self.info["recorder"] = {"bag": str(bag), "append": None, "restart_dirs": []}

        def command(k: int) -> list[str]:
            if self.info["recorder"]["append"] is None:
                self.info["recorder"]["append"] = _recorder_supports_resume()
            if self.info["recorder"]["append"]:
                return [*base, "-o", str(bag), "--resume"]
            d = self.out / f"bag.{k}"
            self.info["recorder"]["restart_dirs"].append(str(d))
            return [*base, "-o", str(d)]

        return ProcSpec("recorder", [*base, "-o", str(bag)], stop_order=3,
                        respawn=self.respawn, command=command, start_delay=1.0)

    def _sim(self, scenario_arg: str) -> ProcSpec:
        a = self.args
        params: dict[str, object] = {
            "scenario": scenario_arg, "perfect_localization": a.localization == "perfect",
            "mode": a.mode, "output_dir": str(self.out), "use_sim_time": False,
            # with a recorder, wait until it reads every per-robot topic: nothing is lost
            "wait_subscribers": 1 if a.record else 0, "start_timeout": 20.0,
        }
        if a.seed is not None:
            params["seed"] = a.seed
        if a.max_ticks:
            params["max_ticks"] = a.max_ticks
        if a.lockstep_timeout is not None:
            params["lockstep_timeout"] = a.lockstep_timeout
        params.update(_only({"sensor_qos": self.sensor_qos}, declared("msl_sim", "sim")))
        return ProcSpec("sim", ["msl-sim", *ros_args(params)], essential=True, stop_order=0)

    def _localization(self, robots: list[str]) -> ProcSpec:
        params: dict[str, object] = {"robots": robots, "use_sim_time": True}
        names = declared("msl_localization", "localization")
        extra = {"sensor_qos": self.sensor_qos}
        if self.lockstep:
            # the odometry of a reading's tick always comes in lockstep: wait for it
            # (a wall-clock fallback would make the run depend on the machine's load)
            extra["odom_wait"] = 5.0
        params.update(_only(extra, names))
        return ProcSpec("localization", ["localization-node", *ros_args(params)],
                        respawn=self.respawn)

    def _search(self, robots: list[str]) -> list[ProcSpec]:
        a, s = self.args, self.scn
        strategy = a.search or C.DEFAULT_SEARCH
        if not robots:
            self.info["search"] = {"strategy": None, "node": None}
            return []
        if _have("search-agent"):
            common: dict[str, object] = {
                "strategy": strategy, "team_size": len(robots), "thrust1": s.robots.thrust1,
                "turn_step": s.robots.turn_step, "dt": s.mission.dt, "radius": s.robots.radius,
                "confirm_radius": s.mission.confirm_radius, "seed": self.seed,
                "sensor_qos": self.sensor_qos, "use_sim_time": True}
            self.info["search"] = {"strategy": strategy, "node": "search-agent",
                                   "requested": strategy}
            if strategy in C.TEAM_COUPLED_SEARCH:
                return [ProcSpec("search_agents", ["search-agent", *ros_args(
                    {**common, "robots": robots})], respawn=self.respawn)]
            return [ProcSpec(f"search_{r}", ["search-agent", *ros_args(common, ns=r)],
                             respawn=self.respawn) for r in robots]
        why = "search-agent is not installed: lawnmower through scripted-driver"
        if a.search not in (None, "lawnmower"):
            raise ConfigError("--search", f"{a.search!r} needs the search-agent node, which is "
                                          "not installed (only lawnmower runs without it)")
        if a.search is None:
            print(f"msl-mission: {why} (instead of the default {C.DEFAULT_SEARCH!r})",
                  file=sys.stderr)
        self.info["search"] = {"strategy": "lawnmower", "node": "scripted-driver",
                               "requested": strategy, "note": why}
        qos = _only({"sensor_qos": self.sensor_qos}, declared("msl_agents", "scripted_driver"))
        return [ProcSpec(f"search_{r}", ["scripted-driver", *ros_args({
            "pattern": "lawnmower", "team_index": k, "team_size": len(robots),
            "speed": s.robots.thrust2, "report_sources": True, "use_sim_time": True, **qos},
            ns=r)], respawn=self.respawn) for k, r in enumerate(robots)]

    def _mdp(self) -> ProcSpec:
        a, s = self.args, self.scn
        if a.mdp == "idle" or not _have("mdp-agent"):
            self.info["mdp_agent"] = {"node": "scripted-driver (idle)"}
            return ProcSpec("mdp_agent", ["scripted-driver", *ros_args(
                {"pattern": "idle", "use_sim_time": True}, ns=C.MDP_AGENT)],
                respawn=self.respawn)
        params: dict[str, object] = {
            "use_sim_time": True, "confirm_radius": s.mission.confirm_radius,
            "thrust1": s.robots.thrust1, "turn_step": s.robots.turn_step, "dt": s.mission.dt,
            "order": a.order, "sensor_qos": self.sensor_qos,
            "peers": [r for r in s.robot_names() if r != C.MDP_AGENT] or [""],
            "robot_radius": s.robots.radius}
        if self.lockstep:
            # the gradient of a pose's tick always comes in lockstep: wait for it (the
            # 0.25 s wall fallback made a loaded run confirm a tick later than an idle one)
            params["gradient_wait"] = 5.0
        self.info["mdp_agent"] = {"node": "mdp-agent", "order": a.order}
        cmd = ["mdp-agent", *ros_args(params, ns=C.MDP_AGENT)]
        return ProcSpec("mdp_agent", cmd, respawn=self.respawn)


def _command_line(cmd: list[str]) -> tuple[str, dict[str, str], str]:
    """(entry point, ``-p`` parameters as given, namespace without '/') of a command."""
    params, ns = {}, ""
    for flag, arg in itertools.pairwise(cmd):
        if flag == "-p" and ":=" in arg:
            k, v = arg.split(":=", 1)
            params[k] = v
        elif flag == "-r" and arg.startswith("__ns:="):
            ns = arg.split(":=", 1)[1].strip("/")
    return (cmd[0] if cmd else ""), params, ns


def _list(value: str) -> list[str]:
    """A ``[a,b]`` parameter value as a list of names."""
    return [x.strip().strip("'\"") for x in value.strip().strip("[]").split(",") if x.strip()]


def _recorded(record_args: str, topic: str) -> bool:
    """Whether ``msl-bag record`` with the extra ``record_args`` records ``topic``
    (True when they do not parse: the recorder would then fail on its own)."""
    from msl_sim.bag.cli import parser
    from msl_sim.bag.topics import TopicFilter

    try:
        a = parser().parse_args(["record", *record_args.split()])
        f = TopicFilter(tuple(a.topics), a.regex, a.exclude, a.all_topics, a.include_hidden)
    except (SystemExit, Exception):  # argparse exits on bad input, a bad regex raises
        return True
    return f.matches(topic)


def _report_writers(searchers: list[ProcSpec]) -> int:
    """Publishers of /sources/reported among the search processes (one per robot each,
    the team-coupled search-agent one for the team; a scripted driver only with
    ``report_sources``)."""
    n = 0
    for p in searchers:
        if p.cmd[0] == "search-agent" or "report_sources:=true" in p.cmd:
            n += 1
    return n


#: A search process started for the k-th time numbers its reports from k × this, so
#: a respawned agent never reuses an id of its previous life ((robot, id) names a
#: report for the MDP agent, its resume file and the report outcomes).
REPORT_ID_STRIDE = 1_000_000


def _fresh_report_ids(base: tuple[str, ...]) -> Callable[[int], list[str]]:
    """The command of start k of a search process: ``base`` with ids from k × stride."""
    return lambda k: [*base, "-p", f"report_id_base:={k * REPORT_ID_STRIDE}"]


def attach_restores(plan: MissionPlan, watcher: Any) -> None:
    """Hook the state restores of respawned nodes to the mission watcher."""
    state = plan.out / "state"
    for p in plan.procs + plan.contained:
        if p.name.startswith("search_") and p.cmd and p.cmd[0] in ("search-agent",
                                                                  "scripted-driver"):
            p.command = _fresh_report_ids(tuple(p.cmd))
        elif p.name == "localization":
            p.after_start = lambda _k: watcher.restore_poses_async()
        elif p.name == "mdp_agent" and p.cmd[0] == "mdp-agent":
            base = list(p.cmd)

            def command(k: int, base: list[str] = base) -> list[str]:
                state.mkdir(parents=True, exist_ok=True)
                path = state / f"mdp_agent_resume_{k}.json"
                counts = watcher.write_resume(path)
                plan.info.setdefault("mdp_resumes", []).append({"file": str(path), **counts})
                return [*base, "-p", f"resume_file:={path}"]

            p.command = command
            p.after_start = lambda k: (
                "resumed with {decisions} decision(s) and {reports} report(s)".format(
                    **plan.info["mdp_resumes"][-1]))


