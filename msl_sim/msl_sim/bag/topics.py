"""Which topics a recording or a playback takes (pure; rosbag2's selection rules)."""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass

from msl_sim.bag.errors import BagError


def absolute(name: str) -> str:
    """A topic name with a leading ``/`` (names given on the command line may omit it)."""
    return name if name.startswith("/") else "/" + name


def is_hidden(name: str) -> bool:
    """True for hidden topics: a name token starting with ``_`` (``/_action/...``)."""
    return any(tok.startswith("_") for tok in name.split("/") if tok)


@dataclass(frozen=True)
class TopicFilter:
    """Topic selection of ``msl-bag record`` (as ``ros2 bag record``).

    A topic is taken if it is listed in ``topics``, or matches ``regex``
    (searched anywhere in the name, ``std::regex_search`` like rosbag2), or
    -- when neither ``topics`` nor ``regex`` is given, or ``all_topics`` --
    always; hidden topics only when listed or ``include_hidden``. A topic
    matching ``exclude`` (searched) is never taken unless listed explicitly.
    """

    topics: tuple[str, ...] = ()
    regex: str | None = None
    exclude: str | None = None
    all_topics: bool = False
    include_hidden: bool = False

    def __post_init__(self) -> None:
        for key in ("regex", "exclude"):
            value = getattr(self, key)
            if value is not None:
                try:
                    re.compile(value)
                except re.error as exc:
                    raise BagError(f"{key}: invalid regular expression {value!r}: {exc}") from None
        object.__setattr__(self, "topics", tuple(absolute(t) for t in self.topics))

    @property
    def records_all(self) -> bool:
        """True when every (non-excluded, visible) topic is taken."""
        return self.all_topics or (not self.topics and self.regex is None)

    def matches(self, name: str) -> bool:
        """Whether topic ``name`` (absolute) is recorded."""
        if name in self.topics:
            return True
        if is_hidden(name) and not self.include_hidden:
            return False
        if self.exclude is not None and re.search(self.exclude, name):
            return False
        if self.records_all:
            return True
        return self.regex is not None and re.search(self.regex, name) is not None

    def select(self, names: Iterable[str]) -> list[str]:
        """The matching names, in order."""
        return [n for n in names if self.matches(n)]


def select_for_playback(names: Iterable[str], topics: Iterable[str] | None = None,
                        regex: str | None = None, exclude_regex: str | None = None,
                        exclude_topics: Iterable[str] = ()) -> list[str]:
    """The topics ``msl-bag play`` replays (``ros2 bag play`` rules), in the given order.

    Those listed in ``topics`` or matching ``regex`` (searched) -- every topic
    when neither is given -- minus those matching ``exclude_regex`` or listed in
    ``exclude_topics``.

    Raises:
        BagError: an invalid regular expression.
    """
    for key, value in (("regex", regex), ("exclude_regex", exclude_regex)):
        if value is not None:
            try:
                re.compile(value)
            except re.error as exc:
                raise BagError(f"{key}: invalid regular expression {value!r}: {exc}") from None
    listed = {absolute(t) for t in topics or ()}
    dropped = {absolute(t) for t in exclude_topics}
    out = []
    for n in names:
        take = (not listed and regex is None) or n in listed or (
            regex is not None and re.search(regex, n) is not None)
        if take and n not in dropped and not (
                exclude_regex is not None and re.search(exclude_regex, n)):
            out.append(n)
    return out
