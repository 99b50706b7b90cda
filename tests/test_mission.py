"""msl-mission end to end: the default pipeline on a small world, and bad input."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

DATA = Path(__file__).resolve().parent / "data"


def test_mission_runs_records_and_reports(ros_env, tmp_path):
    out = tmp_path / "m"
    proc = subprocess.run(["msl-mission", str(DATA / "two_rooms.yaml"), "-o", str(out),
                           "--max-ticks", "200", "--mdp", "idle"],
                          env=ros_env, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rep = json.loads((out / "report.json").read_text())
    assert rep["ticks"] == 200 and rep["termination"] == "timeout"
    assert rep["coverage"] > 0.3  # the lawnmower drivers moved the search agents
    assert (out / "bag" / "metadata.yaml").exists()
    assert "mission two_rooms" in proc.stdout and "coverage" in proc.stdout
    for name in ("sim", "recorder", "search_agents", "mdp_agent"):
        assert (out / "logs" / f"{name}.log").exists()


def test_mission_with_a_bad_scenario_exits_2_and_names_the_field(ros_env, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((DATA / "two_rooms.yaml").read_text().replace("dt: 0.1", "dt: 0"))
    proc = subprocess.run(["msl-mission", str(bad), "-o", str(tmp_path / "m")], env=ros_env,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "mission.dt" in proc.stderr
    assert not (tmp_path / "m").exists()  # nothing is written
