"""The mission watcher: a small rclpy node inside ``msl-mission`` that remembers
what a respawned node needs.

It runs in its own context and thread on the mission's domain and keeps:

* the last ``/<robot>/pose`` of every localized robot (raw bytes, deserialised
  only when needed): a respawned localization node is re-initialised from them
  through ``/<robot>/initialpose``, as a user would with RViz's "2D Pose Estimate";
* every ``/sources/reported`` report and every decision on ``/sources/confirmed``
  and ``/sources/rejected``: a respawned MDP agent reads them from a resume file
  (``mdp-agent -p resume_file:=...``), so it neither forgets queued reports nor
  serves decided ones again;
* the latest ``/mission/status`` (sim time of restarts).

It never reads ground truth. Only ``msl-mission`` uses it.
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Any

from msl_runtime import contract as C


class MissionWatcher:
    """See the module docstring.

    Args:
        domain_id: the mission's ROS domain.
        localized: robots whose poses come from the localization node.
    """

    def __init__(self, domain_id: int, localized: list[str]) -> None:
        import rclpy
        from geometry_msgs.msg import PoseWithCovarianceStamped
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        from msl_interfaces.msg import MissionStatus, SourceReport
        from msl_runtime.ros_common import qos

        self._lock = threading.Lock()
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=int(domain_id))
        self.node = rclpy.create_node("msl_mission_watch", context=self.ctx)
        self._pose_type = PoseWithCovarianceStamped
        self.localized = list(localized)
        self.poses: dict[str, bytes] = {}
        self.pose_counts: dict[str, int] = dict.fromkeys(localized, 0)
        self.reports: list[dict[str, Any]] = []
        self.decisions: list[dict[str, Any]] = []
        self.status: Any = None
        sensor = qos(C.sensor_subscription("best_effort"))
        for robot in localized:
            self.node.create_subscription(
                PoseWithCovarianceStamped, C.robot_topic(robot, C.POSE),
                lambda data, r=robot: self._on_pose(r, data), sensor, raw=True)
        self.node.create_subscription(SourceReport, C.SOURCES_REPORTED.name, self._on_report,
                                      qos(C.SOURCES_REPORTED.qos))
        for spec in (C.SOURCES_CONFIRMED, C.SOURCES_REJECTED):
            self.node.create_subscription(SourceReport, spec.name, self._on_decision,
                                          qos(spec.qos))
        self.node.create_subscription(MissionStatus, C.MISSION_STATUS.name, self._on_status,
                                      qos(C.MISSION_STATUS.qos))
        self._init_pub = {r: self.node.create_publisher(
            PoseWithCovarianceStamped, C.robot_topic(r, C.INITIAL_POSE),
            qos(C.INITIAL_POSE.qos)) for r in localized}
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, name="msl-mission-watch",
                                        daemon=True)
        self._thread.start()

    # ------------------------------------------------------------ callbacks
    def _spin(self) -> None:
        try:
            while self.ctx.ok():
                self.executor.spin_once(timeout_sec=0.1)
        except Exception:  # shutting down from the main thread
            pass

    def _on_pose(self, robot: str, data: bytes) -> None:
        with self._lock:
            self.poses[robot] = data
            self.pose_counts[robot] += 1

    @staticmethod
    def _row(msg: Any) -> dict[str, Any]:
        from msl_runtime.ros_common import from_time_msg

        return {"status": int(msg.status), "robot": msg.robot, "id": int(msg.id),
                "x": float(msg.position.x), "y": float(msg.position.y),
                "position_std": float(msg.position_std),
                "concentration": float(msg.concentration), "report_robot": msg.report_robot,
                "report_id": int(msg.report_id), "reason": msg.reason,
                "stamp_s": from_time_msg(msg.header.stamp)}

    def _on_report(self, msg: Any) -> None:
        with self._lock:
            self.reports.append(self._row(msg))

    def _on_decision(self, msg: Any) -> None:
        row = self._row(msg)
        with self._lock:
            if not any(d["robot"] == row["robot"] and d["id"] == row["id"]
                       and d["stamp_s"] == row["stamp_s"] for d in self.decisions):
                self.decisions.append(row)

    def _on_status(self, msg: Any) -> None:
        self.status = msg

    # ------------------------------------------------------------ queries
    def sim_time(self) -> float | None:
        """The mission's sim time from the latest /mission/status (None before one)."""
        st = self.status
        return None if st is None else round(float(st.sim_time_s), 6)

    def outcomes(self, radius: float, robot: str = C.MDP_AGENT) -> dict[str, Any]:
        """What became of every report seen on /sources/reported, for the report.

        A report is ``confirmed`` / ``rejected`` / ``unreachable`` when a decision of
        ``robot`` names it (report_robot, report_id); ``merged`` when it lies within
        ``radius`` m of a decided report (the agent merged it as a duplicate);
        ``pending`` otherwise (still queued, or in the inbox, when the mission ended).
        """
        with self._lock:
            reports, decisions = list(self.reports), [d for d in self.decisions
                                                      if d["robot"] == robot]
        by_id = {(d["report_robot"], d["report_id"]): d for d in decisions}
        names = {1: "confirmed", 2: "rejected", 3: "unreachable"}
        counts = dict.fromkeys(("confirmed", "rejected", "unreachable", "merged", "pending"), 0)
        decided = [r for r in reports if (r["robot"], r["id"]) in by_id]
        pending = []
        for r in reports:
            d = by_id.get((r["robot"], r["id"]))
            if d is not None:
                counts[names.get(d["status"], "rejected")] += 1
            elif any(((r["x"] - q["x"]) ** 2 + (r["y"] - q["y"]) ** 2) ** 0.5 < radius
                     for q in decided):
                counts["merged"] += 1
            else:
                counts["pending"] += 1
                pending.append({k: r[k] for k in ("robot", "id", "x", "y", "stamp_s")})
        return {"reports": len(reports), **counts, "pending_reports": pending}

    def write_resume(self, path: Path, robot: str = C.MDP_AGENT) -> dict[str, int]:
        """Write the MDP agent's resume file: its decisions so far and every report.

        Returns counts (``decisions``, ``reports``, ``next_id``).
        """
        with self._lock:
            mine = [d for d in self.decisions if d["robot"] == robot]
            data = {"next_id": 1 + max((d["id"] for d in mine), default=-1),
                    "decisions": mine, "reports": list(self.reports)}
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(data, indent=1))
        tmp.replace(path)
        return {"decisions": len(data["decisions"]), "reports": len(data["reports"]),
                "next_id": data["next_id"]}

    def restore_poses_async(self, timeout: float = 60.0) -> str:
        """Re-initialise a respawned localization node from the last poses it published.

        Snapshots the last poses now; in the background, waits until the new node
        subscribes to each robot's ``initialpose`` and publishes a pose (so its filter
        exists), then publishes the snapshot there. Returns a note for the report.
        """
        from rclpy.serialization import deserialize_message

        with self._lock:
            snap = {r: deserialize_message(b, self._pose_type) for r, b in self.poses.items()}
            counts = dict(self.pose_counts)
        if not snap:
            return "no pose seen before the restart: global localization"

        def work() -> None:
            deadline = time.monotonic() + timeout
            todo = dict(snap)
            while todo and time.monotonic() < deadline and self.ctx.ok():
                for r in list(todo):
                    pub = self._init_pub[r]
                    with self._lock:
                        fresh = self.pose_counts[r] > counts[r]
                    if fresh and pub.get_subscription_count() > 0:
                        pub.publish(todo.pop(r))
                time.sleep(0.05)

        threading.Thread(target=work, name="msl-mission-initialpose", daemon=True).start()
        where = ", ".join(f"{r} ({m.pose.pose.position.x:.2f}, {m.pose.pose.position.y:.2f})"
                          for r, m in sorted(snap.items()))
        return f"re-initialised from the last published poses: {where}"

    def close(self) -> None:
        """Stop the thread and shut the context down."""
        import rclpy

        try:
            rclpy.try_shutdown(context=self.ctx)
        finally:
            self._thread.join(timeout=2.0)
            try:
                self.node.destroy_node()
            except Exception:  # context already gone
                pass
