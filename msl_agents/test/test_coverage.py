"""The coverage-map core: merge algebra (property tests), marking, lagged per-robot copies."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from msl_agents.coverage import (
    OBSTACLE,
    UNVISITED,
    VISITED,
    CoverageCopy,
    check_coverage,
    coverage_fraction,
    mark_points,
    merge,
    new_coverage,
)
from msl_runtime.contract import COVERAGE_LAG_S, COVERAGE_PERIOD_S

SHAPE = (4, 5)
maps = arrays(np.int8, SHAPE, elements=st.sampled_from([UNVISITED, VISITED, OBSTACLE]))


@settings(max_examples=200, deadline=None)
@given(maps, maps)
def test_merge_is_commutative(a: np.ndarray, b: np.ndarray) -> None:
    assert np.array_equal(merge(a, b), merge(b, a))


@settings(max_examples=200, deadline=None)
@given(maps, maps, maps)
def test_merge_is_associative(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> None:
    assert np.array_equal(merge(merge(a, b), c), merge(a, merge(b, c)))


@settings(max_examples=200, deadline=None)
@given(maps)
def test_merge_is_idempotent(a: np.ndarray) -> None:
    assert np.array_equal(merge(a, a), a)


@settings(max_examples=200, deadline=None)
@given(maps, maps)
def test_merge_keeps_every_mark_and_obstacle(a: np.ndarray, b: np.ndarray) -> None:
    m = merge(a, b)
    assert np.all(m >= a) and np.all(m >= b)  # nothing either side marked is lost
    assert np.all((m == OBSTACLE) == ((a == OBSTACLE) | (b == OBSTACLE)))
    assert np.all((m == UNVISITED) == ((a == UNVISITED) & (b == UNVISITED)))
    assert m.dtype == np.int8


@settings(max_examples=100, deadline=None)
@given(st.lists(maps, min_size=1, max_size=6), st.randoms(use_true_random=False))
def test_copies_converge_whatever_the_delivery_order(ms: list[np.ndarray], rnd) -> None:
    order = list(range(len(ms)))
    rnd.shuffle(order)
    fwd = ms[0]
    for m in ms[1:]:
        fwd = merge(fwd, m)
    shuffled = ms[order[0]]
    for i in order[1:] + order[:2]:  # some maps arrive twice
        shuffled = merge(shuffled, ms[i])
    assert np.array_equal(fwd, shuffled)


def test_merge_order_pinned_on_all_pairs() -> None:
    vals = [UNVISITED, VISITED, OBSTACLE]
    got = {(a, b): int(merge(np.int8(a), np.int8(b))) for a in vals for b in vals}
    assert got[(UNVISITED, VISITED)] == VISITED
    assert got[(VISITED, OBSTACLE)] == OBSTACLE
    assert got[(UNVISITED, OBSTACLE)] == OBSTACLE
    assert all(got[(a, a)] == a for a in vals)


def test_new_coverage_marks_obstacles_and_leaves_free_cells_unvisited() -> None:
    obst = np.zeros(SHAPE, dtype=bool)
    obst[0, :] = True
    cov = new_coverage(obst)
    assert cov.dtype == np.int8
    assert np.all(cov[0] == OBSTACLE) and np.all(cov[1:] == UNVISITED)


def test_check_coverage_rejects_bad_values_and_shapes() -> None:
    with pytest.raises(ValueError, match="-1, 0 or 100"):
        check_coverage(np.full(SHAPE, 50, dtype=np.int8))
    with pytest.raises(ValueError, match="shape"):
        check_coverage(np.zeros((3, 3), dtype=np.int8), SHAPE)


def test_mark_points_marks_free_cells_once_and_never_obstacles() -> None:
    obst = np.zeros(SHAPE, dtype=bool)
    obst[2, 3] = True
    cov = new_coverage(obst)
    pts = np.array([[0.5, 0.5], [0.6, 0.4], [3.5, 2.5], [np.nan, 1.0], [-1.0, 0.0], [4.9, 3.9]])
    changed = mark_points(cov, pts, resolution=1.0)
    assert changed == 2  # (0,0) twice, (4,3); the obstacle, NaN and off-map are ignored
    assert cov[0, 0] == VISITED and cov[3, 4] == VISITED and cov[2, 3] == OBSTACLE
    assert mark_points(cov, pts, resolution=1.0) == 0


def test_mark_points_batched_marks_each_map_with_its_own_points() -> None:
    cov = np.stack([new_coverage(np.zeros(SHAPE, bool))] * 3)
    pts = np.array([[[0.5, 0.5]], [[1.5, 0.5]], [[np.nan, np.nan]]])
    assert mark_points(cov, pts, resolution=1.0) == 2
    assert cov[0, 0, 0] == VISITED and cov[0, 0, 1] == UNVISITED
    assert cov[1, 0, 1] == VISITED and cov[1, 0, 0] == UNVISITED
    assert np.all(cov[2] == UNVISITED)


def test_coverage_fraction_counts_visited_free_cells() -> None:
    cov = new_coverage(np.zeros((2, 2), bool))
    cov[0, 0] = VISITED
    cov[1, 1] = OBSTACLE
    assert coverage_fraction(cov) == pytest.approx(1 / 3)


def test_copy_merges_a_peer_map_only_after_the_lag() -> None:
    cp = CoverageCopy(np.zeros(SHAPE, bool), 1.0)
    peer = new_coverage(np.zeros(SHAPE, bool))
    peer[1, 1] = VISITED
    cp.receive(peer, stamp=2.0)
    cp.step(2.0 + COVERAGE_LAG_S - 0.1)
    assert cp.cov[1, 1] == UNVISITED and cp.pending == 1
    cp.step(2.0 + COVERAGE_LAG_S)  # float sum 2.5 exactly due
    assert cp.cov[1, 1] == VISITED and cp.pending == 0


def test_copy_result_does_not_depend_on_arrival_order() -> None:
    def run(order: list[int]) -> list[np.ndarray]:
        cp = CoverageCopy(np.zeros(SHAPE, bool), 1.0)
        peers = []
        for k in range(3):
            m = new_coverage(np.zeros(SHAPE, bool))
            m[k, k] = VISITED
            peers.append((m, 0.1 * (k + 1)))
        out = []
        for tick in range(12):
            t = round(0.1 * tick, 10)
            if tick == 5:
                for i in order:
                    cp.receive(*peers[i])
            cp.step(t, np.array([[4.5, 3.5]]))
            out.append(cp.cov.copy())
        return out

    a, b = run([0, 1, 2]), run([2, 0, 1])
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_copy_republishes_at_most_every_period_and_only_when_changed() -> None:
    cp = CoverageCopy(np.zeros(SHAPE, bool), 1.0)
    assert cp.publish_due(0.0) is not None  # first map goes out at once
    cp.step(0.1, np.array([[0.5, 0.5]]))
    assert cp.publish_due(0.1) is None  # changed, but the period has not elapsed
    assert cp.publish_due(COVERAGE_PERIOD_S) is not None
    assert cp.publish_due(2 * COVERAGE_PERIOD_S) is None  # not changed since
    cp.step(2.5, np.array([[0.5, 0.5]]))  # already visited: no change
    assert cp.publish_due(3 * COVERAGE_PERIOD_S) is None
    cp.step(3.1, np.array([[1.5, 0.5]]))
    assert cp.publish_due(3.1 + COVERAGE_PERIOD_S) is not None


def test_copy_rejects_a_malformed_peer_map() -> None:
    cp = CoverageCopy(np.zeros(SHAPE, bool), 1.0)
    with pytest.raises(ValueError):
        cp.receive(np.zeros((2, 2), np.int8), 0.0)
    assert cp.pending == 0
