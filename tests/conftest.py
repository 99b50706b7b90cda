"""Fixtures for topic-level tests: real node processes on a private ROS domain.

Every test gets its own ``ROS_DOMAIN_ID`` and
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``. The id is claimed with an exclusive
``flock`` on a per-id lock file in the temp directory and held until the test's
processes are stopped, so parallel test runs on one machine (two checkouts, CI next
to a developer) never share a domain; consecutive tests of one run get different ids
too. The lock files are shared with every run on the machine; the OS releases a
lock when its holder dies, so a crashed run leaves nothing to clean up.

``launch`` starts a command with that environment and stops it (SIGINT, then
SIGKILL) at teardown; ``ros`` gives an rclpy node in the test process on the same
domain.
"""

from __future__ import annotations

import fcntl
import itertools
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_counter = itertools.count()


_LOCK_DIR = Path(tempfile.gettempdir()) / "msl-ros-domain-locks"
_N_DOMAINS = 200  # ids 1..200; ids above 232 are invalid for Fast DDS, 0 is the default


def _claim_domain(start: int | None = None) -> tuple[int, int]:
    """Claim a free domain id in 1..200; returns (id, fd of the held lock file).

    Starts at an offset that depends on the process id and a counter (so runs and
    consecutive tests spread out), or at id ``start + 1`` when given, and takes the
    first id whose lock is free.
    """
    _LOCK_DIR.mkdir(parents=True, exist_ok=True)
    if start is None:
        start = (os.getpid() * 37 + next(_counter) * 11) % _N_DOMAINS
    for k in range(_N_DOMAINS):
        dom = 1 + (start + k) % _N_DOMAINS
        fd = os.open(_LOCK_DIR / f"{dom}.lock", os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        return dom, fd
    raise RuntimeError(f"all {_N_DOMAINS} ROS domain ids are claimed (locks in {_LOCK_DIR})")


@pytest.fixture
def ros_domain() -> Iterator[int]:
    """A private ROS domain id for this test, held until its processes are stopped."""
    dom, fd = _claim_domain()
    try:
        yield dom
    finally:
        os.close(fd)  # releases the flock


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
