"""The per-test ROS domain claim: held ids are never handed out twice."""

from __future__ import annotations

import os
import subprocess
import sys

import conftest


def test_claimed_domains_are_distinct_while_held_and_reusable_after_release():
    held = [conftest._claim_domain() for _ in range(30)]
    try:
        ids = [d for d, _ in held]
        assert len(set(ids)) == 30 and all(1 <= d <= 200 for d in ids)
    finally:
        for _, fd in held:
            os.close(fd)
    dom, fd = conftest._claim_domain()
    os.close(fd)
    assert 1 <= dom <= 200


def test_a_domain_held_by_another_process_is_skipped():
    dom, fd = conftest._claim_domain()
    try:
        here = os.path.dirname(conftest.__file__)
        code = (
            f"import sys; sys.path.insert(0, {here!r}); import conftest\n"
            f"print(conftest._claim_domain(start={dom - 1})[0])\n"
        )
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             timeout=60)
    finally:
        os.close(fd)
    # the child starts its search at our id and must move past it
    assert out.returncode == 0, out.stderr
    assert int(out.stdout) != dom and 1 <= int(out.stdout) <= 200
