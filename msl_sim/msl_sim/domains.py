"""Claim a free ``ROS_DOMAIN_ID`` on this machine for a run (tests, missions).

Every run that starts its own ROS graph (a test, ``msl-mission``) takes a
domain id no other such run on the machine is using, so parallel runs (two
checkouts, CI next to a developer, a mission during the tests) never see each
other's topics. An id is claimed with an exclusive, non-blocking ``flock`` on a
per-id lock file in ``<tempdir>/msl-ros-domain-locks`` and held until the
claim is released (or its process dies: the OS drops the lock, so a crashed
run leaves nothing to clean up). Lock file descriptors are not inherited by
child processes (PEP 446), so the claimer's children do not keep an id alive.

Only runs that use this module see each other's claims; a graph started by
hand on a fixed id is not known here (choose ids above :data:`N_DOMAINS` for
those, or 0, the ROS default, which is never handed out).

No rclpy import: this is used before any ROS context exists.
"""

from __future__ import annotations

import fcntl
import itertools
import os
import tempfile
from pathlib import Path

N_DOMAINS = 200
"""Ids handed out: 1..200 (Fast DDS accepts up to 232; 0 is the ROS default)."""

_counter = itertools.count()


def lock_dir() -> Path:
    """The directory of the per-id lock files (shared by every user's runs)."""
    return Path(tempfile.gettempdir()) / "msl-ros-domain-locks"


class DomainClaim:
    """A held domain id; release it with :meth:`release` or a ``with`` block.

    Attributes:
        domain_id: the claimed id, 1..:data:`N_DOMAINS`.
    """

    def __init__(self, domain_id: int, fd: int) -> None:
        self.domain_id = domain_id
        self._fd: int | None = fd

    def release(self) -> None:
        """Give the id back (idempotent)."""
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor drops the flock
            self._fd = None

    def __enter__(self) -> DomainClaim:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def __repr__(self) -> str:
        state = "held" if self._fd is not None else "released"
        return f"DomainClaim({self.domain_id}, {state})"


def claim_domain(start: int | None = None) -> DomainClaim:
    """Claim the first free domain id, searching from an offset.

    Args:
        start: search from id ``start % N_DOMAINS + 1`` on; default: an offset
            derived from the process id and a per-process counter, so that
            parallel runs and consecutive claims spread over the ids.

    Returns:
        The held :class:`DomainClaim`.

    Raises:
        RuntimeError: every id is held by some run.
    """
    d = lock_dir()
    if not d.is_dir():
        d.mkdir(parents=True, exist_ok=True)
        try:  # shared by every user's runs, like the temp directory itself
            d.chmod(0o1777)
        except OSError:
            pass
    if start is None:
        start = os.getpid() * 37 + next(_counter) * 11
    for k in range(N_DOMAINS):
        dom = 1 + (start + k) % N_DOMAINS
        # read-only is enough for flock and also opens another user's lock file
        fd = os.open(d / f"{dom}.lock", os.O_RDONLY | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        return DomainClaim(dom, fd)
    raise RuntimeError(f"all {N_DOMAINS} ROS domain ids are claimed (locks in {d})")
