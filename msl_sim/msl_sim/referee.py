"""The referee: coverage, source reports and confirmations, termination, report.json.

Pure core (no rclpy). The simulator node feeds it ground truth every tick and
every report / confirmation / pose estimate it sees on the topics; the referee
is the only component besides the simulator allowed to compare against ground
truth.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from msl_sim.world import World


class Termination(str, Enum):
    """Why a mission ended (the report's ``termination`` values)."""

    ALL_SOURCES = "all_sources"
    COVERAGE = "coverage"
    TIMEOUT = "timeout"
    INTERRUPTED = "interrupted"  # SIGINT/SIGTERM before the mission ended (project addition)


@dataclass
class SourceRecord:
    """What the referee knows about one true source."""

    x: float
    y: float
    intensity: float
    reported_at_s: float | None = None
    confirmed_at_s: float | None = None
    reported_xy: tuple[float, float] | None = None
    confirmed_xy: tuple[float, float] | None = None

    def error_m(self) -> float | None:
        """Distance of the confirmed (else first reported) position to the truth, metres."""
        xy = self.confirmed_xy or self.reported_xy
        if xy is None:
            return None
        return float(math.hypot(xy[0] - self.x, xy[1] - self.y))


@dataclass
class PoseErrorStats:
    """Running pose-estimate error statistics of one robot."""

    n: int = 0
    sum_sq: float = 0.0
    max_err: float = 0.0

    def add(self, err: float) -> None:
        """Account one position error (metres)."""
        self.n += 1
        self.sum_sq += err * err
        self.max_err = max(self.max_err, err)

    def as_dict(self) -> dict[str, float | int | None]:
        """``{"rmse_m", "max_error_m", "samples"}`` (None when no estimate was seen)."""
        if self.n == 0:
            return {"rmse_m": None, "max_error_m": None, "samples": 0}
        return {
            "rmse_m": math.sqrt(self.sum_sq / self.n),
            "max_error_m": self.max_err,
            "samples": self.n,
        }


@dataclass
class Referee:
    """Scores one mission in one world.

    Args:
        world: the static world (map, true sources).
        robots: names of the robots, in the simulator's order.
        confirm_radius: metres; a report or confirmation within this distance
            of a true source is attributed to it.
        coverage_goal: fraction of reachable free cells that ends the mission.
        max_time: seconds of simulated time before the mission times out.
    """

    world: World
    robots: list[str]
    confirm_radius: float
    coverage_goal: float
    max_time: float
    visited: np.ndarray = field(init=False)
    sources: list[SourceRecord] = field(init=False)
    false_reports: int = 0
    false_confirmations: int = 0
    reports_received: int = 0
    confirmations_received: int = 0
    reports_rejected: int = 0
    targets_unreachable: int = 0
    termination: Termination | None = None
    sim_time_s: float = 0.0
    ticks: int = 0
    pose_errors: dict[str, PoseErrorStats] = field(init=False)
    trajectory: list[np.ndarray] = field(init=False)
    coverage_history: list[tuple[float, float]] = field(init=False)
    events: list[dict[str, Any]] = field(init=False)

    def __post_init__(self) -> None:
        self.visited = np.zeros_like(self.world.reachable_mask, dtype=bool)
        self._n_reachable = max(int(self.world.reachable_mask.sum()), 1)
        self._n_visited = 0  # reachable cells in ``visited`` (kept by observe_tick)
        self.sources = [
            SourceRecord(float(x), float(y), float(i))
            for (x, y), i in zip(self.world.source_xy, self.world.source_intensity, strict=True)
        ]
        self.pose_errors = {r: PoseErrorStats() for r in self.robots}
        self.trajectory = []
        self.coverage_history = []
        self.events = []

    # ------------------------------------------------------------------ ticks
    def observe_tick(self, tick: int, t_s: float, poses: np.ndarray,
                     cells: np.ndarray | None = None) -> None:
        """Account ground truth after tick ``tick`` at sim time ``t_s``.

        Args:
            tick: number of ticks stepped so far.
            t_s: simulated time, seconds.
            poses: (R, 3) true poses x, y (m), yaw (rad) of the robots.
            cells: optional (R, 2) ``world.cell_of(poses[:, :2])`` when the caller
                already has it (the headless runner computes it for all worlds at once).
        """
        self.ticks = tick
        self.sim_time_s = t_s
        if cells is None:
            cells = self.world.cell_of(poses[:, :2])
        ok = (cells[:, 0] >= 0) & (cells[:, 1] >= 0)
        rr, cc = cells[ok, 1], cells[ok, 0]
        fresh = ~self.visited[rr, cc] & self.world.reachable_mask[rr, cc]
        if np.count_nonzero(fresh):  # each newly visited cell once (robots may share one)
            flat = rr[fresh] * self.visited.shape[1] + cc[fresh]
            self._n_visited += 1 if flat.size == 1 else int(np.unique(flat).size)
        self.visited[rr, cc] = True
        self.trajectory.append(np.array(poses[:, :2], dtype=np.float32))
        if tick % 10 == 0:
            self.coverage_history.append((t_s, self.coverage()))

    def coverage(self) -> float:
        """Fraction of reachable free cells visited by any robot, 0..1."""
        return float(self._n_visited) / self._n_reachable

    def sources_confirmed(self) -> int:
        """Number of true sources confirmed so far."""
        return sum(1 for s in self.sources if s.confirmed_at_s is not None)

    def check_termination(self) -> Termination | None:
        """Decide whether the mission is over; remembers and returns the reason."""
        if self.termination is not None:
            return self.termination
        if self.sources and self.sources_confirmed() == len(self.sources):
            self.termination = Termination.ALL_SOURCES
        elif self.coverage() >= self.coverage_goal:
            self.termination = Termination.COVERAGE
        elif self.sim_time_s >= self.max_time - 1e-9:
            self.termination = Termination.TIMEOUT
        return self.termination

    # ---------------------------------------------------------------- reports
    def _match(self, x: float, y: float, want_unconfirmed: bool) -> int:
        best, best_d = -1, self.confirm_radius
        for i, s in enumerate(self.sources):
            if want_unconfirmed and s.confirmed_at_s is not None:
                continue
            d = math.hypot(x - s.x, y - s.y)
            if d <= best_d:
                best, best_d = i, d
        return best

    def on_report(self, robot: str, x: float, y: float, t_s: float) -> int:
        """A search agent reported a source at (x, y) m; returns the matched index or -1."""
        self.reports_received += 1
        i = self._match(x, y, want_unconfirmed=False)
        if i < 0:
            self.false_reports += 1
        elif self.sources[i].reported_at_s is None:
            self.sources[i].reported_at_s = t_s
            self.sources[i].reported_xy = (x, y)
        self.events.append({"t": t_s, "kind": "report", "robot": robot, "x": x, "y": y,
                            "source": i})
        return i

    def on_confirmation(self, robot: str, x: float, y: float, t_s: float,
                        matched: int) -> None:
        """The MDP agent confirmed (x, y); ``matched`` is the simulator's match or -1.

        An unmatched confirmation counts as a false report.
        """
        self.confirmations_received += 1
        if matched < 0:
            self.false_reports += 1
            self.false_confirmations += 1
        else:
            s = self.sources[matched]
            s.confirmed_at_s = t_s
            s.confirmed_xy = (x, y)
            if s.reported_at_s is None:
                s.reported_at_s = t_s
                s.reported_xy = (x, y)
        self.events.append({"t": t_s, "kind": "confirm", "robot": robot, "x": x, "y": y,
                            "source": matched})

    def on_rejection(self, robot: str, x: float, y: float, t_s: float, unreachable: bool,
                     reason: str = "", report_robot: str = "", report_id: int = 0) -> None:
        """The MDP agent rejected the report at (x, y) m (its sensor saw no source there)
        or gave the target up as unreachable (``unreachable``), at stamp ``t_s`` s."""
        if unreachable:
            self.targets_unreachable += 1
        else:
            self.reports_rejected += 1
        self.events.append({"t": t_s, "kind": "unreachable" if unreachable else "reject",
                            "robot": robot, "x": x, "y": y, "reason": reason,
                            "report_robot": report_robot, "report_id": report_id,
                            "source": self._match(x, y, want_unconfirmed=False)})

    def on_pose_estimate(self, robot: str, est_xy: tuple[float, float],
                         true_xy: tuple[float, float]) -> None:
        """A pose estimate of ``robot`` and the ground truth at the same stamp (m)."""
        stats = self.pose_errors.get(robot)
        if stats is not None:
            stats.add(math.hypot(est_xy[0] - true_xy[0], est_xy[1] - true_xy[1]))

    # ----------------------------------------------------------------- report
    def report(self, scenario: str, seed: int, wall_time_s: float,
               extra: dict[str, Any] | None = None) -> dict[str, Any]:
        """The mission report as a dict with the DESIGN.md keys."""
        n_conf = self.sources_confirmed()
        rep: dict[str, Any] = {
            "scenario": scenario,
            "seed": seed,
            "success": bool(self.sources) and n_conf == len(self.sources),
            "termination": self.termination.value if self.termination else None,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": wall_time_s,
            "ticks": self.ticks,
            "ticks_per_s": self.ticks / wall_time_s if wall_time_s > 0 else None,
            "coverage": self.coverage(),
            "sources": [
                {
                    "x": s.x,
                    "y": s.y,
                    "intensity": s.intensity,
                    "reported_at_s": s.reported_at_s,
                    "confirmed_at_s": s.confirmed_at_s,
                    "error_m": s.error_m(),
                }
                for s in self.sources
            ],
            "sources_confirmed": n_conf,
            "false_reports": self.false_reports,
            "false_confirmations": self.false_confirmations,
            "reports_received": self.reports_received,
            "reports_rejected": self.reports_rejected,
            "targets_unreachable": self.targets_unreachable,
            "rejections": [{k: e[k] for k in ("t", "kind", "x", "y", "reason", "report_robot",
                                              "report_id", "source")}
                           for e in self.events if e["kind"] in ("reject", "unreachable")],
            "localization": {r: st.as_dict() for r, st in self.pose_errors.items()},
        }
        if extra:
            rep.update(extra)
        return rep

    def write(self, out_dir: Path, report: dict[str, Any], plots: bool = True) -> Path:
        """Write ``report.json`` (and plots beside it) into ``out_dir``; returns the json path."""
        out_dir.mkdir(parents=True, exist_ok=True)
        path = out_dir / "report.json"
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(report, indent=2, allow_nan=False, default=_json_default))
        tmp.replace(path)
        if plots:
            self._plot(out_dir)
        return path

    def _plot(self, out_dir: Path) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        w = self.world
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5))
        ax.imshow(w.grid, origin="lower", cmap="Greys", extent=(0, w.width, 0, w.height),
                  vmin=0, vmax=1.5)
        ax.imshow(np.where(self.visited, 1.0, np.nan), origin="lower", cmap="Blues",
                  alpha=0.25, extent=(0, w.width, 0, w.height), vmin=0, vmax=1)
        if self.trajectory:
            traj = np.stack(self.trajectory)  # (T, R, 2)
            for r, name in enumerate(self.robots):
                ax.plot(traj[:, r, 0], traj[:, r, 1], lw=0.8, label=name)
        for s in self.sources:
            ax.plot(s.x, s.y, marker="*", ms=14,
                    color="green" if s.confirmed_at_s is not None else "red")
        ax.set_xlim(0, w.width)
        ax.set_ylim(0, w.height)
        ax.set_aspect("equal")
        ax.set_title("trajectories (* green: confirmed, red: not)")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.legend(fontsize=7, loc="upper right")
        if self.coverage_history:
            t, c = zip(*self.coverage_history, strict=True)
            ax2.plot(t, c)
        ax2.axhline(self.coverage_goal, ls="--", color="grey")
        ax2.set_xlabel("sim time [s]")
        ax2.set_ylabel("coverage")
        ax2.set_ylim(0, 1)
        ax2.set_title("coverage of reachable free cells")
        fig.tight_layout()
        fig.savefig(out_dir / "mission.png", dpi=90)
        plt.close(fig)


def summary_line(rep: dict[str, Any]) -> str:
    """One line of a mission report: termination, ticks, times, coverage, sources."""
    return (f"{rep['termination']} after {rep['ticks']} ticks ({rep['sim_time_s']:.1f} s sim, "
            f"{rep['wall_time_s']:.1f} s wall, {rep['ticks_per_s'] or 0:.0f} ticks/s); "
            f"coverage {rep['coverage']:.2f}; sources confirmed "
            f"{rep['sources_confirmed']}/{len(rep['sources'])}")


def _json_default(o: object) -> object:
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o)}")
