"""The mdp-agent process rejects bad parameters up front with exit code 2."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros


@pytest.fixture(autouse=True)
def _installed() -> None:
    if not shutil.which("mdp-agent"):
        pytest.skip("mdp-agent is not installed")


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["-p", "confirm_radius:=-1.0"], "confirm_radius"),
        (["-p", "connectivity:=6"], "connectivity"),
        (["-p", "action_selection:=pomdp"], "action_selection"),
        (["-p", "thrust1:=fast"], "thrust1"),  # a string for a float (an int is accepted,
        #                                         as in parameter files)
    ],
)
def test_bad_parameter_exits_2_naming_the_field(ros_env, args: list[str], field: str) -> None:
    res = subprocess.run(["mdp-agent", "--ros-args", *args], env=ros_env, capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 2, res.stdout + res.stderr
    assert field in res.stderr


def test_parameter_file_with_unknown_key_exits_2(ros_env, tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    confirm_radiu: 1.0\n")
    res = subprocess.run(["mdp-agent", "--ros-args", "--params-file", str(bad)], env=ros_env,
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert "confirm_radiu" in res.stderr and "unknown parameter" in res.stderr


def test_outcome_statuses_are_the_message_constants() -> None:
    from msl_interfaces.msg import SourceReport
    from msl_planner.targets import STATUS_OF, Outcome

    assert STATUS_OF == {Outcome.CONFIRMED: SourceReport.STATUS_CONFIRMED,
                         Outcome.REJECTED: SourceReport.STATUS_REJECTED,
                         Outcome.UNREACHABLE: SourceReport.STATUS_UNREACHABLE}


def test_unreadable_resume_file_exits_2_naming_the_field(ros_env, tmp_path: Path) -> None:
    bad = tmp_path / "resume.json"
    bad.write_text("{not json")
    res = subprocess.run(["mdp-agent", "--ros-args", "-p", f"resume_file:={bad}"],
                         env=ros_env, capture_output=True, text=True, timeout=60)
    assert res.returncode == 2, res.stdout + res.stderr
    assert "resume_file" in res.stderr
