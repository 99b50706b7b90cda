"""Fixtures for topic-level tests: real node processes on a private ROS domain.

Every test gets its own ``ROS_DOMAIN_ID`` and
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``. The id is claimed with
:func:`msl_sim.domains.claim_domain` (a ``flock`` per id, shared with every
test run and mission on the machine) and held until the test's processes are
stopped, so parallel runs never share a domain.

``launch`` starts a command with that environment and stops it (SIGINT, then
SIGKILL) at teardown; ``ros`` gives an rclpy node in the test process on the same
domain.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Modules that run whole missions (several node processes each, CPU-bound for minutes).
#: ``./test.sh`` (``--dist loadgroup``) runs them on one worker, one after the other: two
#: missions at once on a 2-core machine starve each other (and the niced recorder) and
#: take longer than in turn, while the other worker runs the rest of the suite.
MISSION_MODULES = frozenset({
    "test_benchmark_agreement.py", "test_determinism.py", "test_mission.py",
    "test_mission_soak.py", "test_replay_localization.py", "test_respawn.py",
    "test_sample_bag.py", "test_search_agent.py", "test_search_agent_input.py",
    "test_search_agent_team.py"})


def pytest_configure(config: pytest.Config) -> None:
    # registered here too: with -p no:xdist (--strict-markers) the marker is still known
    config.addinivalue_line("markers", "xdist_group(name): run on one xdist worker with "
                                       "--dist loadgroup")


@pytest.hookimpl(tryfirst=True)  # before xdist's, which turns the group into the node id
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Put the whole-mission tests in one xdist group (see MISSION_MODULES)."""
    for item in items:
        if item.path.name in MISSION_MODULES and item.path.parent == Path(__file__).parent:
            item.add_marker(pytest.mark.xdist_group("missions"))


@pytest.fixture
def ros_domain() -> Iterator[int]:
    """A private ROS domain id for this test, held until its processes are stopped."""
    from msl_sim.domains import claim_domain

    with claim_domain() as claim:
        yield claim.domain_id


@pytest.fixture
def ros_env(ros_domain: int) -> dict[str, str]:
    """Environment for node processes: private domain, loopback-only discovery."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(ros_domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


class Launched:
    """A started node process with its log file."""

    def __init__(self, proc: subprocess.Popen, log: Path) -> None:
        self.proc = proc
        self.log = log

    def output(self) -> str:
        """Everything the process printed so far (stdout and stderr)."""
        return self.log.read_text(errors="replace") if self.log.exists() else ""

    def stop(self, timeout: float = 10.0) -> int:
        """SIGINT, wait, then SIGKILL; returns the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode


@pytest.fixture
def launch(ros_env: dict[str, str], tmp_path: Path) -> Iterator[Callable[..., Launched]]:
    """Start commands (list of str) in the private domain; all stopped at teardown."""
    started: list[Launched] = []

    def _launch(cmd: list[str], name: str | None = None, **kw: object) -> Launched:
        name = name or Path(cmd[0]).name
        log = tmp_path / f"{name}-{len(started)}.log"
        fh = open(log, "w")
        proc = subprocess.Popen(
            cmd, env=kw.pop("env", ros_env), stdout=fh, stderr=subprocess.STDOUT, **kw
        )
        launched = Launched(proc, log)
        started.append(launched)
        return launched

    yield _launch
    for launched in reversed(started):
        launched.stop()


@pytest.fixture
def ros(ros_domain: int) -> Iterator[object]:
    """An rclpy node in the test process, on the test's private domain."""
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros_domain)
    node = rclpy.create_node(f"pytest_{os.getpid()}", context=ctx)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def spin_until(node: object, predicate: Callable[[], bool], timeout: float) -> bool:
    """Spin ``node`` until ``predicate()`` is true or ``timeout`` wall seconds pass."""
    from rclpy.executors import SingleThreadedExecutor

    ex = SingleThreadedExecutor(context=node.context)
    ex.add_node(node)
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            ex.spin_once(timeout_sec=0.05)
        return predicate()
    finally:
        ex.remove_node(node)
        ex.shutdown(timeout_sec=0)  # release its guard condition before the context goes


PYTHON = sys.executable
