"""A short soak (bench/bench_soak.py): the whole team with the particle filter and the
recorder for 600 ticks, without a lockstep timeout, a lost robot or a lost message.

The 10,000-tick run with 8 search agents and the memory figures are in
docs/benchmarks.md (``python bench/bench_soak.py``). The lockstep timeout is 5 s here
so that a loaded machine cannot close a tick early (that is what is counted).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

# whole missions: more than the suite's 300 s default on a loaded machine (the subprocess
# waits inside have their own, longer limits)
pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(900)]

BENCH = Path(__file__).resolve().parents[1] / "bench" / "bench_soak.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_soak", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_short_soak_has_no_timeout_no_lost_robot_and_no_recorder_loss(ros_env, tmp_path,
                                                                      monkeypatch):
    for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
        monkeypatch.setenv(key, ros_env[key])
    res = _bench().run(3, 600, tmp_path / "soak", every=2.0, warmup=0.2,
                       extra=["--lockstep-timeout", "5.0"])
    assert res["exit_code"] == 0, (tmp_path / "soak" / "mission.log").read_text()[-3000:]
    assert res["ticks"] == 600
    assert res["lockstep_timeouts"] == 0 and res["late_messages"] == 0
    assert res["lost_robots"] == [] and res["restarts"] == []
    assert res["recorder_loss_total"] == 0, res["recorder_loss"]
    assert set(res["rss"]) >= {"sim", "localization", "mdp_agent", "recorder"}
