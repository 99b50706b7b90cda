"""msl-mission respawns a node killed mid-mission (SIGKILL), and the mission still ends
with every source confirmed; report.json lists the restart.

Each test runs the default mission's world, waits (on /mission/status) until it is
well under way, kills one process by its pid from ``processes.json`` and waits for
the mission to end. The kill lands at a tick that depends on the machine's speed,
so the mission gets 300 s of sim time instead of 120 (the scripted lawnmower
searchers need up to ~115 s for both sources with the particle filter): the test
checks the respawn, not how fast the search is.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
from pathlib import Path

import pytest
from conftest import spin_until

# whole missions: more than the suite's 300 s default on a loaded machine (the subprocess
# waits inside have their own, longer limits)
pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(900)]


def _status_probe(ros: object) -> dict:
    from msl_interfaces.msg import MissionStatus
    from msl_runtime import contract as C
    from msl_runtime.ros_common import qos

    seen: dict = {"tick": 0, "state": None}

    def on_status(m: MissionStatus) -> None:
        seen["tick"], seen["state"] = int(m.tick), int(m.state)

    ros.create_subscription(MissionStatus, C.MISSION_STATUS.name, on_status,
                            qos(C.MISSION_STATUS.qos))
    return seen


def _default_mission_with_time(tmp: Path) -> Path:
    import yaml

    from msl_sim.scenario import find_scenario

    data = yaml.safe_load(find_scenario("default_mission").read_text())
    data["mission"]["max_time"] = 300.0
    path = tmp / "default_mission_300s.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _mission_with_a_kill(ros_env: dict, ros: object, out: Path, victim: str, kill_tick: int,
                         extra: list[str]) -> tuple[dict, str]:
    seen = _status_probe(ros)
    log = open(out.parent / f"{out.name}.log", "w")
    scn = _default_mission_with_time(out.parent)
    proc = subprocess.Popen(["msl-mission", str(scn), "-o", str(out), *extra],
                            env=ros_env, stdout=log, stderr=subprocess.STDOUT, text=True)
    try:
        assert spin_until(ros, lambda: seen["tick"] >= kill_tick or proc.poll() is not None,
                          timeout=400), "the mission did not get under way"
        assert proc.poll() is None, (out.parent / f"{out.name}.log").read_text()
        pid = json.loads((out / "processes.json").read_text())[victim]["pid"]
        os.kill(pid, signal.SIGKILL)
        proc.wait(timeout=900)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=60)
        log.close()
    text = (out.parent / f"{out.name}.log").read_text()
    assert proc.returncode == 0, text
    return json.loads((out / "report.json").read_text()), text


def _check(rep: dict, victim: str, text: str) -> dict:
    assert rep["termination"] == "all_sources" and rep["success"], text
    assert rep["false_confirmations"] == 0
    assert [r["process"] for r in rep["restarts"]] == [victim], rep["restarts"]
    r = rep["restarts"][0]
    assert r["exit_code"] == -signal.SIGKILL and r["attempt"] == 1
    assert r["sim_time_s"] is not None and r["sim_time_s"] > 0
    assert f"restart 1 of {victim}" in text
    return r


def test_killed_search_agent_is_respawned(ros_env, ros, tmp_path):
    rep, text = _mission_with_a_kill(ros_env, ros, tmp_path / "m", "search_agent_1", 150,
                                     ["--no-record"])
    _check(rep, "search_agent_1", text)


def test_killed_mdp_agent_is_respawned_with_its_reports_and_decisions(ros_env, ros, tmp_path):
    # at 20 s sim the agent serves the first report (made at ~9 s)
    rep, text = _mission_with_a_kill(ros_env, ros, tmp_path / "m", "mdp_agent", 200,
                                     ["--no-record"])
    r = _check(rep, "mdp_agent", text)
    assert r["note"].startswith("resumed with")
    resumes = sorted((tmp_path / "m" / "state").glob("mdp_agent_resume_*.json"))
    assert len(resumes) == 1 and json.loads(resumes[0].read_text())["reports"]


def test_killed_localization_node_is_respawned_from_its_last_poses(ros_env, ros, tmp_path):
    rep, text = _mission_with_a_kill(ros_env, ros, tmp_path / "m", "localization", 200,
                                     ["--no-record", "--localization", "pf"])
    r = _check(rep, "localization", text)
    assert r["note"].startswith("re-initialised from the last published poses")
    log = (tmp_path / "m" / "logs" / "localization.log").read_text()
    assert log.count("re-initialised at") >= 3  # every robot got its initial pose
    # tracked from the last poses, not re-localized globally (that gives metres of RMSE);
    # a loaded machine may let one estimate jump while the node restarts (2.14 m seen)
    for robot, loc in rep["localization"].items():
        assert loc["rmse_m"] < 0.5 and loc["max_error_m"] < 3.0, (robot, loc)


def test_killed_recorder_is_respawned_into_the_same_bag(ros_env, ros, tmp_path):
    rep, text = _mission_with_a_kill(ros_env, ros, tmp_path / "m", "recorder", 200, [])
    _check(rep, "recorder", text)
    rec = rep["recorder"]
    assert rec["restarts"] == 1
    bag = tmp_path / "m" / "bag"
    if rec["appended"]:  # msl-bag record --resume: the next file of the same bag
        import yaml

        meta = yaml.safe_load((bag / "metadata.yaml").read_text())
        assert len(meta["rosbag2_bagfile_information"]["relative_file_paths"]) >= 2
    else:  # an older recorder: the restart records into bag.1 beside it
        assert [Path(d).name for d in rec["restart_dirs"]] == ["bag.1"]
        assert (Path(rec["restart_dirs"][0]) / "metadata.yaml").exists()
    assert any(bag.glob("*.mcap"))
    assert "recorder restarted 1 time(s)" in text
