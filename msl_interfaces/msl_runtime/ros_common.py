"""Small rclpy helpers shared by every node shell (QoS conversion, time, logging).

This is the only module of ``msl_runtime`` that imports
rclpy; cores never import it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from builtin_interfaces.msg import Time
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from msl_runtime.contract import Durability, QosSpec, Reliability


def qos(spec: QosSpec) -> QoSProfile:
    """Turn a contract :class:`QosSpec` into an rclpy ``QoSProfile``."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        reliability=(
            ReliabilityPolicy.RELIABLE
            if spec.reliability == Reliability.RELIABLE
            else ReliabilityPolicy.BEST_EFFORT
        ),
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL
            if spec.durability == Durability.TRANSIENT_LOCAL
            else DurabilityPolicy.VOLATILE
        ),
    )


def to_time_msg(t_s: float) -> Time:
    """Seconds (float) to ``builtin_interfaces/Time``."""
    sec = math.floor(t_s)
    nsec = round((t_s - sec) * 1e9)
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nsec)


def from_time_msg(t: Time) -> float:
    """``builtin_interfaces/Time`` to seconds (float)."""
    return float(t.sec) + float(t.nanosec) * 1e-9


def stamp_ns(t: Time) -> int:
    """``builtin_interfaces/Time`` to integer nanoseconds (exact, for matching)."""
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


class Throttle:
    """Allow an action at most once per ``period_s`` of wall time per key.

    Used for throttled warnings about dropped messages.
    """

    def __init__(self, period_s: float = 2.0) -> None:
        self.period_s = period_s
        self._last: dict[str, float] = {}
        self.suppressed: dict[str, int] = {}

    def __call__(self, key: str) -> bool:
        """True when the action keyed ``key`` may run now."""
        now = time.monotonic()
        last = self._last.get(key)
        if last is None or now - last >= self.period_s:
            self._last[key] = now
            return True
        self.suppressed[key] = self.suppressed.get(key, 0) + 1
        return False


def fast_publisher(node: object, msg_type: type, topic: str, spec: QosSpec) -> object:
    """A publisher without rclpy's default QoS-event handlers.

    rclpy attaches two event handlers (incompatible QoS / type) to every
    publisher by default, and its executor walks every handler in Python on
    each wait: with dozens of per-robot publishers that dominated the
    simulator's tick (4 ms per wait at 8 robots). Subscriptions keep their
    handlers, so QoS mismatches are still reported on the reading side.
    """
    from rclpy.event_handler import PublisherEventCallbacks

    return node.create_publisher(
        msg_type, topic, qos(spec),
        event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))


def wait_until_ready(executor: object, not_ready: Callable[[], list[str]], timeout_s: float,
                     ok: Callable[[], bool] = lambda: True, settle_s: float = 0.3) -> list[str]:
    """Spin ``executor`` until ``not_ready()`` is empty, ``ok()`` is False or ``timeout_s``
    wall seconds passed, then ``settle_s`` more so discovery settles and the first
    messages are not lost. Returns what was still not ready (empty when all was)."""
    deadline = time.monotonic() + timeout_s
    waiting = not_ready()
    while waiting and ok() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
        waiting = not_ready()
    end = time.monotonic() + settle_s
    while ok() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    return waiting


#: Executors :func:`make_executor` can build (``MSL_EXECUTOR`` environment variable).
EXECUTORS = ("single", "events")


def make_executor(kind: str | None = None) -> object:
    """The executor of a node process: ``single`` (rclpy's SingleThreadedExecutor, the
    default) or ``events`` (``rclpy.experimental.EventsExecutor``, callbacks dispatched
    from C++); ``kind`` None reads ``MSL_EXECUTOR`` from the environment.

    Raises:
        ConfigError: an unknown kind (field ``MSL_EXECUTOR``).
    """
    import os

    from msl_runtime.errors import ConfigError

    kind = kind or os.environ.get("MSL_EXECUTOR", "single") or "single"
    if kind == "single":
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor()
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    raise ConfigError("MSL_EXECUTOR", f"must be one of {list(EXECUTORS)}, got {kind!r}")


def spin_node(make_node: Callable[[], object], prog: str, args: list[str] | None = None,
              config_errors: tuple[type[BaseException], ...] = (),
              schema: tuple[type, str] | None = None,
              run: Callable[[object, object], None] | None = None,
              on_interrupt: Callable[[object], None] | None = None) -> int:
    """The body of every node's ``main``: validate, init, spin, clean shutdown.

    ``schema`` = (config dataclass, node name): every ``--params-file`` is
    validated against it before rclpy starts. Invalid parameters or input
    files (:class:`~msl_runtime.errors.ConfigError`, plus ``config_errors``) print
    ``prog: field: message`` and return exit code 2; SIGINT and SIGTERM end
    the spin normally (exit code 0) so that ``destroy_node`` runs.

    Hooks: ``run(node, executor)`` replaces ``executor.spin()`` for nodes that
    drive their own loop (the simulator's lockstep); ``on_interrupt(node)`` runs
    on SIGINT/SIGTERM before the node is destroyed (e.g. to write a report).
    """
    import signal
    import sys

    import rclpy
    from rclpy.executors import ExternalShutdownException

    from msl_runtime.errors import EXIT_INVALID_INPUT, ConfigError
    from msl_runtime.params import check_param_files

    def _term(_sig: int, _frame: object) -> None:
        raise KeyboardInterrupt

    if schema is not None:
        try:
            check_param_files(list(sys.argv if args is None else args), *schema)
        except ConfigError as exc:
            print(f"{prog}: {exc}", file=sys.stderr)
            return EXIT_INVALID_INPUT
    rclpy.init(args=args)
    signal.signal(signal.SIGTERM, _term)
    node = None
    code = 0
    try:
        node = make_node()
        ex = make_executor()
        ex.add_node(node)
        if run is not None:
            run(node, ex)
        else:
            ex.spin()
    except (ConfigError, *config_errors) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        code = EXIT_INVALID_INPUT
    except (KeyboardInterrupt, ExternalShutdownException):
        if node is not None and on_interrupt is not None:
            on_interrupt(node)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
