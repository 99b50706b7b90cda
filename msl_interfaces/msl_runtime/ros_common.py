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


class SequenceGaps:
    """Counts messages lost on one subscription from the publisher's sequence numbers.

    DDS numbers every sample a writer sends (``publication_sequence_number``
    in rclpy's ``MessageInfo``). A jump from n to n + k means k - 1 samples of
    that writer never reached the callback: the subscription's KEEP_LAST
    queue overflowed (a burst longer than its depth) or the transport dropped
    them (best effort). A number that goes back (another writer, a restarted
    publisher) starts a new baseline and counts nothing.
    """

    def __init__(self) -> None:
        self.last: int | None = None
        self.lost = 0

    def add(self, seq: int) -> int:
        """Record sequence number ``seq``; returns how many were skipped before it."""
        last, self.last = self.last, seq
        if last is None or seq <= last or seq <= 0:
            return 0
        gap = seq - last - 1
        self.lost += gap
        return gap


def monitored_subscription(node: object, msg_type: type, topic: str, spec: QosSpec,
                           callback: Callable[[object], None], throttle: Throttle,
                           lost_event: bool = True) -> object:
    """A subscription that warns (throttled) when messages are lost.

    Two detectors: the rmw's ``message_lost`` QoS event where the middleware
    reports it, and gaps in the publisher's sequence numbers
    (:class:`SequenceGaps`), which also catch a KEEP_LAST queue that
    overflowed in a burst (a bag replayed too fast, a stalled executor).
    Gaps are only counted while the topic has one publisher (the numbers
    belong to one writer). ``callback(msg)`` is called as usual. ``lost_event``
    False skips the QoS event (each event handler costs the executor a little on
    every wait; the simulator's many subscriptions rely on the gaps alone).
    """
    from rclpy.event_handler import SubscriptionEventCallbacks, UnsupportedEventTypeError

    gaps = SequenceGaps()
    logger = node.get_logger()
    key = f"lost:{topic}"

    def warn(n: int, why: str) -> None:
        if throttle(key):
            more = throttle.suppressed.pop(key, 0)
            logger.warning(
                f"{topic}: {n} message(s) lost ({why}; {gaps.lost} lost so far"
                + (f", {more} warnings suppressed" if more else "")
                + f"): subscription depth {spec.depth}, {spec.reliability.value}")

    def on_message(msg: object, info: dict) -> None:
        seq = int(info.get("publication_sequence_number") or 0)
        if seq:
            gap = gaps.add(seq)
            if gap and sub.get_publisher_count() == 1:
                warn(gap, "gap in the publisher's sequence numbers")
            elif gap:  # several writers: their numbers are not one sequence
                gaps.lost -= gap
        callback(msg)

    def on_lost(event: object) -> None:
        n = int(getattr(event, "total_count_change", 0))
        if n > 0:
            warn(n, "reported by the middleware")

    try:
        sub = node.create_subscription(
            msg_type, topic, on_message, qos(spec),
            event_callbacks=SubscriptionEventCallbacks(message_lost=on_lost if lost_event
                                                       else None))
    except UnsupportedEventTypeError:  # rmw without the message_lost event: gaps only
        sub = node.create_subscription(msg_type, topic, on_message, qos(spec))
    return sub


def drain_subscription(sub: object, limit: int = 1000) -> int:
    """Take the messages already queued on ``sub`` now and run its callback on each.

    For a node that must not act on a timeout while the input it waits for is
    queued but not yet taken (a burst: the executor takes one message per
    subscription and wait). Returns how many were taken (at most ``limit``).
    """
    from rclpy.subscription import Subscription

    n = 0
    while n < limit:
        try:
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
        except Exception:  # destroyed meanwhile
            return n
        if taken is None:
            return n
        msg, info = taken
        if sub._callback_type is Subscription.CallbackType.WithMessageInfo:
            sub.callback(msg, info)
        else:
            sub.callback(msg)
        n += 1
    return n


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


class NodeStartGate:
    """A :class:`msl_runtime.start_gate.StartGate` of ``node``, polled by a 0.1 s wall timer
    until it opens; then ``on_open()`` runs once (from the timer) and the opening is
    logged (a warning naming what was missing when the wait timed out)."""

    def __init__(self, node: object, needs: list, timeout_s: float,
                 on_open: Callable[[], None]) -> None:
        from rclpy.clock import Clock, ClockType

        from msl_runtime.start_gate import StartGate

        self.gate = StartGate(needs, timeout_s)
        self._node = node
        self._timer = None
        if not self.gate.is_open:
            self._timer = node.create_timer(
                0.1, lambda: self.poll() and on_open(),
                clock=Clock(clock_type=ClockType.STEADY_TIME))

    def poll(self) -> bool:
        """True once the gate is open (the first True destroys the timer and logs)."""
        if self._timer is None:
            return True
        if not self.gate.ready():
            return False
        self._node.destroy_timer(self._timer)
        self._timer = None
        g = self.gate
        if g.timed_out:
            self._node.get_logger().warning(
                f"answering after {g.waited_s:.1f} s without every team match "
                f"({'; '.join(g.timed_out)}): this run may not be reproducible")
        else:
            self._node.get_logger().info(f"team topics matched after {g.waited_s:.1f} s")
        return True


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
              on_interrupt: Callable[[object], None] | None = None,
              description: str | None = None) -> int:
    """The body of every node's ``main``: help, validate, init, spin, clean shutdown.

    ``schema`` = (config dataclass, node name): ``-h`` / ``--help`` prints the
    node's parameters with types, defaults and units and returns 0 without
    starting rclpy (``description`` defaults to the node module's docstring);
    every ``--params-file`` is validated against it before rclpy starts, and
    ``-p`` overrides when the node declares its parameters
    (:func:`msl_runtime.params.declare`). Invalid parameters or input files
    (:class:`~msl_runtime.errors.ConfigError`, plus ``config_errors``) print
    ``prog: field: message`` and return exit code 2.

    SIGINT and SIGTERM end the node within about 0.1 s, idle or not (the spin
    wakes up every 0.1 s; rclpy's own handlers, which would shut the context
    down before ``on_interrupt`` can publish, are not installed): exit code 0,
    ``destroy_node`` and rclpy's shutdown run, then the process exits at once
    (``os._exit`` after flushing stdout, stderr and logging: the interpreter's
    teardown of numpy / scipy modules alone took 0.5 s on a loaded machine). A
    second signal during the shutdown is ignored.

    Hooks: ``run(node, executor)`` replaces the spin loop for nodes that
    drive their own loop (the simulator's lockstep; it must wake up at least
    every 0.1 s); ``on_interrupt(node)`` runs on SIGINT/SIGTERM before the node
    is destroyed (e.g. to write a report).
    """
    import signal
    import sys

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    from msl_runtime.errors import EXIT_INVALID_INPUT, ConfigError
    from msl_runtime.params import check_param_files, help_text, wants_help

    argv = list(sys.argv if args is None else args)
    if schema is not None:
        if wants_help(argv):
            doc = description if description is not None else \
                getattr(sys.modules.get(getattr(make_node, "__module__", "")), "__doc__", "")
            try:
                print(help_text(schema[0], prog, schema[1], (doc or "").split("\n\n")[0]))
            except BrokenPipeError:  # piped into head & co.
                sys.stderr.close()
            return 0
        try:
            check_param_files(argv, *schema)
        except ConfigError as exc:
            print(f"{prog}: {exc}", file=sys.stderr)
            return EXIT_INVALID_INPUT

    def _stop(_sig: int, _frame: object) -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise KeyboardInterrupt

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    node = None
    code = 0
    interrupted = False
    try:
        node = make_node()
        ex = make_executor()
        ex.add_node(node)
        if run is not None:
            run(node, ex)
        else:
            while rclpy.ok(context=node.context):
                ex.spin_once(timeout_sec=0.1)
    except (ConfigError, *config_errors) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        code = EXIT_INVALID_INPUT
    except (KeyboardInterrupt, ExternalShutdownException):
        interrupted = True
        if node is not None and on_interrupt is not None:
            on_interrupt(node)
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if interrupted:
        _exit_now(code)
    return code


def _exit_now(code: int) -> None:
    """Flush stdio and logging, then end the process without the interpreter's teardown."""
    import logging
    import os
    import sys

    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    logging.shutdown()
    os._exit(code)
