"""Domain-id claims: a held id is never handed out twice, on this machine."""

from __future__ import annotations

import subprocess
import sys

from msl_sim.domains import N_DOMAINS, claim_domain


def test_claimed_domains_are_distinct_while_held_and_reusable_after_release():
    held = [claim_domain() for _ in range(30)]
    try:
        ids = [c.domain_id for c in held]
        assert len(set(ids)) == 30 and all(1 <= d <= N_DOMAINS for d in ids)
    finally:
        for c in held:
            c.release()
    held[0].release()  # idempotent
    assert "released" in repr(held[0])


def _claim_in_child(dom: int) -> int:
    """The id a new process claims when it searches from ``dom`` on."""
    code = (
        "from msl_sim.domains import claim_domain\n"
        f"print(claim_domain(start={dom - 1}).domain_id)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    return int(out.stdout)


def test_a_domain_held_by_another_process_is_skipped():
    with claim_domain() as mine:
        got = _claim_in_child(mine.domain_id)
    # the child starts its search at our id and must move past it
    assert got != mine.domain_id and 1 <= got <= N_DOMAINS


def test_a_released_domain_can_be_claimed_by_another_process():
    claim = claim_domain()
    claim.release()
    # nobody else grabs it in this instant (parallel runs start at other offsets)
    assert _claim_in_child(claim.domain_id) == claim.domain_id
