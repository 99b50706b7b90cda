"""Process supervision for ``msl-mission``: start, watch, respawn, stop (no rclpy).

Like ``launch``'s ``respawn=True``: a process with ``respawn`` that exits while
the mission runs is started again after ``respawn_delay`` s, at most
``max_restarts`` times; one that exits with code 2 (invalid input) is not, since a
restart would fail the same way. Each restart is recorded (:class:`Restart`) for
the mission report. A :class:`ProcSpec` may build a different command for a
restart (``command``: e.g. the recorder appends to its bag, the MDP agent gets
its state back) and run a hook once it is started (``after_start``: e.g. send
the localization node its last poses). The current pid of every process is kept
in ``processes.json`` (for users and the kill tests).
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

#: Exit code of a process that rejected its input (msl_runtime.errors.EXIT_INVALID_INPUT).
EXIT_INVALID_INPUT = 2


@dataclass
class ProcSpec:
    """One process of the mission.

    Attributes:
        name: log file and report name.
        cmd: the command of the first start.
        essential: the mission ends when this one exits (the simulator).
        stop_order: lower stops first.
        respawn: restart it when it exits while the mission runs.
        command: ``command(k)`` gives the command of start k (k >= 1 for restarts, and
            k = 0 when ``cmd`` is empty); None: ``cmd`` every time.
        after_start: ``after_start(k)`` runs after start k (k >= 1), e.g. to restore state;
            it returns a note for the report ("" for none).
        start_delay: wall s to wait after the first start before the next process starts.
    """

    name: str
    cmd: list[str]
    essential: bool = False
    stop_order: int = 1
    respawn: bool = False
    command: Callable[[int], list[str]] | None = None
    after_start: Callable[[int], str] | None = None
    start_delay: float = 0.0
    proc: subprocess.Popen | None = field(default=None, repr=False)
    starts: int = 0
    reported: bool = False  # an exit without respawn was reported


@dataclass
class Restart:
    """One restart of a process (a row of the report's ``restarts``)."""

    process: str
    attempt: int  # 1 for the first restart
    exit_code: int  # of the process that died (negative: killed by that signal)
    wall_s: float  # wall s since the mission started, when it was restarted
    sim_time_s: float | None  # the mission's sim time then (None: not known)
    note: str = ""


class Supervisor:
    """Starts :class:`ProcSpec` processes and watches them (see the module docstring).

    Args:
        procs: in start order.
        logs: directory of the ``<name>.log`` files (restarts append to them).
        env: environment of every process.
        respawn_delay: wall s between an exit and the restart.
        max_restarts: restarts per process at most.
        sim_time: returns the mission's sim time (s) or None, for the restart records.
    """

    def __init__(self, procs: list[ProcSpec], logs: Path, env: dict[str, str],
                 respawn_delay: float = 0.5, max_restarts: int = 5,
                 sim_time: Callable[[], float | None] = lambda: None) -> None:
        self.procs = procs
        self.logs = Path(logs)
        self.env = env
        self.respawn_delay = float(respawn_delay)
        self.max_restarts = int(max_restarts)
        self.sim_time = sim_time
        self.restarts: list[Restart] = []
        self.t0 = time.monotonic()
        self._due: dict[str, tuple[float, int]] = {}  # name -> (restart time, exit code)
        self.stopping = False

    # ------------------------------------------------------------ starting
    def _start(self, p: ProcSpec) -> None:
        k = p.starts
        if p.command is not None and (k > 0 or not p.cmd):
            cmd = p.command(k)
            p.cmd = p.cmd or cmd
        else:
            cmd = p.cmd
        mode = "a" if k > 0 else "w"
        with open(self.logs / f"{p.name}.log", mode) as fh:
            if k > 0:
                fh.write(f"\n----- msl-mission: restart {k}: {' '.join(cmd)}\n")
                fh.flush()
            p.proc = subprocess.Popen(cmd, env=self.env, stdout=fh, stderr=subprocess.STDOUT,
                                      start_new_session=True)
        p.starts += 1
        self.write_pids()

    def start_all(self) -> None:
        """Start every process in order."""
        self.logs.mkdir(parents=True, exist_ok=True)
        self.t0 = time.monotonic()
        for p in self.procs:
            self._start(p)
            if p.start_delay > 0:
                time.sleep(p.start_delay)

    def write_pids(self) -> None:
        """``processes.json`` beside the logs: name -> {pid, starts, cmd}."""
        data = {p.name: {"pid": p.proc.pid if p.proc else None, "starts": p.starts,
                         "command": p.cmd[0] if p.cmd else ""} for p in self.procs}
        path = self.logs.parent / "processes.json"
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(data, indent=2))
        tmp.replace(path)

    # ------------------------------------------------------------ watching
    def essential_exited(self) -> bool:
        """True when an essential process has exited."""
        return any(p.essential and p.proc is not None and p.proc.poll() is not None
                   for p in self.procs)

    def poll(self) -> None:
        """Notice exits of non-essential processes; respawn those that may be."""
        now = time.monotonic()
        for p in self.procs:
            if p.essential or p.proc is None:
                continue
            if p.name in self._due:
                when, code = self._due[p.name]
                if now >= when and not self.stopping:
                    del self._due[p.name]
                    self._respawn(p, code)
                continue
            code = p.proc.poll()
            if code is None or p.reported:
                continue
            if self._may_respawn(p, code):
                print(f"msl-mission: {p.name} exited with {code}: restarting it",
                      file=sys.stderr)
                self._due[p.name] = (now + self.respawn_delay, code)
            else:
                print(f"msl-mission: {p.name} exited with {code} (see "
                      f"{self.logs / (p.name + '.log')})", file=sys.stderr)
                p.reported = True

    def _may_respawn(self, p: ProcSpec, code: int) -> bool:
        return (p.respawn and not self.stopping and code != EXIT_INVALID_INPUT
                and p.starts - 1 < self.max_restarts)

    def _respawn(self, p: ProcSpec, code: int) -> None:
        self._start(p)
        note = p.after_start(p.starts - 1) if p.after_start is not None else ""
        self.restarts.append(Restart(p.name, p.starts - 1, int(code),
                                     round(time.monotonic() - self.t0, 3), self.sim_time(),
                                     note))

    # ------------------------------------------------------------ stopping
    def stop_all(self, timeout: float = 15.0) -> None:
        """SIGINT every running process in stop order (SIGKILL after ``timeout`` s)."""
        self.stopping = True
        self._due.clear()
        for p in sorted(self.procs, key=lambda q: q.stop_order):
            if p.proc is not None and p.proc.poll() is None:
                p.proc.send_signal(signal.SIGINT)
                try:
                    p.proc.wait(timeout=timeout)
                except subprocess.TimeoutExpired:
                    p.proc.kill()
                    p.proc.wait()

    def restart_records(self) -> list[dict]:
        """The restarts as report rows."""
        return [asdict(r) for r in self.restarts]
