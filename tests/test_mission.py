"""msl-mission end to end: the default pipeline on a small world, and bad input."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

DATA = Path(__file__).resolve().parent / "data"


def _mission(ros_env: dict, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(["msl-mission", *args], env=ros_env, capture_output=True, text=True,
                          timeout=timeout)


def test_mission_runs_records_and_reports(ros_env, tmp_path):
    out = tmp_path / "m"
    proc = _mission(ros_env, str(DATA / "two_rooms.yaml"), "-o", str(out), "--max-ticks", "200",
                    "--mdp", "idle")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rep = json.loads((out / "report.json").read_text())
    assert rep["ticks"] == 200 and rep["termination"] == "timeout"
    assert rep["coverage"] > 0.3  # the lawnmower drivers moved the search agents
    assert rep["restarts"] == [] and rep["respawn"] is True
    assert rep["search"]["strategy"] in ("lawnmower", "enn")
    assert rep["lockstep_timeouts"] >= 0  # counted (how many depends on the machine's load)
    assert (out / "bag" / "metadata.yaml").exists()
    assert "mission two_rooms" in proc.stdout and "coverage" in proc.stdout
    names = set(json.loads((out / "processes.json").read_text()))
    assert {"sim", "recorder", "mdp_agent"} <= names
    for name in names:
        assert (out / "logs" / f"{name}.log").exists()
    if rep["search"]["node"] != "search-agent":  # one process per search agent either way
        assert {"search_agent_0", "search_agent_1"} <= names


def test_single_process_runs_the_robot_side_nodes_in_one_container(ros_env, tmp_path):
    out = tmp_path / "m"
    proc = _mission(ros_env, str(DATA / "two_rooms.yaml"), "-o", str(out), "--max-ticks", "150",
                    "--no-record", "--single-process", "--localization", "pf",
                    "--lockstep-timeout", "5.0")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rep = json.loads((out / "report.json").read_text())
    assert rep["ticks"] == 150 and rep["lockstep_timeouts"] == 0
    names = set(json.loads((out / "processes.json").read_text()))
    assert names == {"sim", "robots"}  # one process for localization, searchers, MDP agent
    log = (out / "logs" / "robots.log").read_text()
    assert "localizing" in log and "MDP agent mdp_agent" in log
    assert all(loc["samples"] > 100 for loc in rep["localization"].values())
    ro = rep["report_outcomes"]
    assert ro["reports"] == sum(ro[k] for k in ("confirmed", "rejected", "unreachable",
                                                  "merged", "pending"))


def test_used_output_directory_is_refused_up_front_unless_overwrite(ros_env, tmp_path):
    out = tmp_path / "m"
    out.mkdir()
    (out / "report.json").write_text("{}")
    (out / "keep.txt").write_text("mine")
    proc = _mission(ros_env, str(DATA / "two_rooms.yaml"), "-o", str(out), "--no-record",
                    timeout=60)
    assert proc.returncode == 2 and "--out" in proc.stderr and "--overwrite" in proc.stderr
    assert not (out / "logs").exists()  # refused before anything started
    proc = _mission(ros_env, str(DATA / "two_rooms.yaml"), "-o", str(out), "--no-record",
                    "--overwrite", "--max-ticks", "50", "--mdp", "idle")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert json.loads((out / "report.json").read_text())["ticks"] == 50
    assert (out / "keep.txt").read_text() == "mine"  # only a mission's outputs are replaced


def test_search_strategy_needing_the_search_agent_node_without_it_exits_2(ros_env, tmp_path):
    if shutil.which("search-agent"):
        pytest.skip("search-agent is installed")
    proc = _mission(ros_env, str(DATA / "two_rooms.yaml"), "-o", str(tmp_path / "m"),
                    "--search", "frontier", timeout=60)
    assert proc.returncode == 2 and "--search" in proc.stderr
    assert not (tmp_path / "m").exists()


def test_mission_with_a_bad_scenario_exits_2_and_names_the_field(ros_env, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((DATA / "two_rooms.yaml").read_text().replace("dt: 0.1", "dt: 0"))
    proc = _mission(ros_env, str(bad), "-o", str(tmp_path / "m"), timeout=60)
    assert proc.returncode == 2
    assert "mission.dt" in proc.stderr
    assert not (tmp_path / "m").exists()  # nothing is written
