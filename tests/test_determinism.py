"""In lockstep the same scenario and seed give the same report.json, byte for byte apart
from the wall-clock fields, with perfect localization and with the particle filter.

Two full missions per case (the real ROS graph: simulator, localization node, one
search-agent process per robot running the default evolved team, MDP agent), compared
after dropping ``wall_time_s`` and ``ticks_per_s``. A lockstep timeout (a tick closed
before every answer came) would make a run depend on the machine's load: both runs
must have none, so a failure says whether the graph or the machine diverged. The
controllers hold their first answer until their team topics matched
(``msl_runtime.start_gate``), so a report never arrives after its lag.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

# whole missions: more than the suite's 300 s default on a loaded machine (the subprocess
# waits inside have their own, longer limits)
pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(900)]

WALL_CLOCK = ("wall_time_s", "ticks_per_s")


def _run(ros_env: dict, out: Path, extra: list[str]) -> str:
    proc = subprocess.run(["msl-mission", "default_mission", "-o", str(out), "--no-record",
                           "--lockstep-timeout", "30.0", *extra], env=ros_env,
                          capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rep = json.loads((out / "report.json").read_text())
    assert rep["lockstep_timeouts"] == 0 and rep["late_messages"] == 0, proc.stdout
    for key in WALL_CLOCK:
        rep.pop(key)
    return json.dumps(rep, indent=1, sort_keys=True)


@pytest.mark.parametrize("localization", ["perfect", "pf"])
def test_same_seed_gives_the_same_report(ros_env, tmp_path, localization):
    extra = ["--localization", localization, "--seed", "5"]
    if localization == "pf":
        extra += ["--max-ticks", "400"]  # 40 s of sim: the filter's whole start and a confirm
    a = _run(ros_env, tmp_path / "a", extra)
    b = _run(ros_env, tmp_path / "b", extra)
    if a != b:
        import difflib

        diff = "\n".join(difflib.unified_diff(a.splitlines(), b.splitlines(), lineterm="",
                                              n=1))
        pytest.fail(f"reports differ:\n{diff[:4000]}")
    rep = json.loads(a)
    assert rep["seed"] == 5 and rep["ticks"] > 0
