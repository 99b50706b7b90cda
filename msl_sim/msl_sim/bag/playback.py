"""Playback order and time base of ``msl-bag play`` (pure; no rclpy).

``--message-order sent`` (the default) orders and paces the messages by their
publish time -- the publisher's DDS source timestamp the recorder stored, as
``ros2 bag play --message-order sent`` -- so a recorder that fell behind and
gave a burst of messages one log time does not make the player release them
as a burst. ``received`` uses the log time (the recorder's clock when it took
the message; sim time for bags recorded with ``--use-sim-time``).
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Iterator

from msl_sim.bag.mcapfile import BagMessage


def pace_ns(m: BagMessage, order: str) -> int:
    """The time (ns) a message is ordered and paced by: publish time (``sent``) or log time."""
    return m.publish_time_ns if order == "sent" else m.log_time_ns


class Reorder:
    """Puts a stream in log-time order into publish-time order, with a bounded window.

    A message is released once a message published ``window_ns`` later has
    been read (or the stream ended), so displacements of up to the window
    are undone (a recorder that lagged by seconds); ``late`` counts messages
    that came later than that and are released out of order. Ties keep the
    stream order.
    """

    def __init__(self, window_ns: int) -> None:
        self.window_ns = int(window_ns)
        self.late = 0
        self._heap: list[tuple[int, int, BagMessage]] = []
        self._n = 0
        self._newest = None  # largest publish time read so far
        self._released = None  # publish time of the last released message

    def __call__(self, stream: Iterable[BagMessage]) -> Iterator[BagMessage]:
        """The messages of ``stream`` by publish time."""
        for m in stream:
            t = m.publish_time_ns
            heapq.heappush(self._heap, (t, self._n, m))
            self._n += 1
            self._newest = t if self._newest is None else max(self._newest, t)
            while self._heap and self._heap[0][0] <= self._newest - self.window_ns:
                yield self._release()
        while self._heap:
            yield self._release()

    def _release(self) -> BagMessage:
        t, _n, m = heapq.heappop(self._heap)
        if self._released is not None and t < self._released:
            self.late += 1
        else:
            self._released = t
        return m


class MonotoneClock:
    """The ``/clock`` values a player publishes: never back in time.

    :meth:`advance` returns the time to publish, or None when ``t_ns`` is not
    after the last published time (a latched message republished at a
    ``--start-offset`` has an older time than the start: it must not pull the
    clock back).
    """

    def __init__(self) -> None:
        self.last_ns: int | None = None

    def advance(self, t_ns: int) -> int | None:
        """``t_ns`` if it is later than everything published so far, else None."""
        if self.last_ns is not None and t_ns <= self.last_ns:
            return None
        self.last_ns = int(t_ns)
        return self.last_ns
