"""A log's support-polygon distances in one pass agree bit for bit with the cache's
block-by-block refresh they replay (the recorder's measured-ZMP margins)."""

import numpy as np
import pytest

from qpforce.errors import InvalidProblemError
from qpforce.solvers.support import SupportPolygonCache

SOLE = np.array([[0.10, 0.05], [0.10, -0.05], [-0.05, -0.05], [-0.05, 0.05]])


def _blockwise(cache, runs, size):
    """Each run's distances through get() and signed_distances, a block at a time."""
    out = []
    for key, points, queries in runs:
        values = np.empty(len(queries))
        for b, start in enumerate(range(0, len(queries), size)):
            rows = slice(start, start + size)
            poly, _ = cache.get(key, points[b], ticks=len(queries[rows]))
            values[rows] = poly.signed_distances(queries[rows])
        out.append(values)
    return out


def _runs(rng, size, n_runs=12):
    """Runs of contact sets: one sole, two soles, a sole edge (a segment), a point, sites
    that move, sometimes past convexity (the kept vertex order re-hulled); each run's
    length not a multiple of the block, and a set that comes back after another."""
    two = np.vstack([SOLE + (0.0, 0.1), SOLE - (0.0, 0.1)])
    shapes = {"one": SOLE, "two": two, "edge": SOLE[:2], "point": SOLE[:1]}
    runs = []
    for _ in range(n_runs):
        name = rng.choice(list(shapes))
        base = shapes[name]
        m = int(rng.integers(1, 6 * size))
        n_blocks = -(-m // size)
        drift = rng.normal(scale=0.002, size=(n_blocks, *base.shape)).cumsum(axis=0)
        if rng.random() < 0.3:  # a vertex pushed inside: the kept order no longer convex
            drift[n_blocks // 2:, 0] -= (0.2, 0.0)
        points = np.concatenate([base + drift, np.zeros((n_blocks, len(base), 1))], axis=2)
        queries = rng.uniform(-0.15, 0.2, size=(m, 2))
        runs.append((name, points, queries))
    return runs


@pytest.mark.parametrize("seed", range(8))
def test_replay_is_the_block_by_block_refresh_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    size = 10
    runs = _runs(rng, size)
    expected = _blockwise(SupportPolygonCache(0.0, size), runs, size)
    replayed = SupportPolygonCache(0.0, size)
    for (key, points, queries), want in zip(runs, expected, strict=True):
        got = replayed.replay_signed_distances(key, points, queries)
        assert np.array_equal(got, want)


def test_replay_leaves_the_cache_as_the_refreshes_would():
    """A set that comes back right after a short run (of the same key) reuses the standing
    polygon for its first block, as get() does."""
    rng = np.random.default_rng(1)
    points = np.concatenate([np.repeat(SOLE[None], 2, axis=0), np.zeros((2, 4, 1))], axis=2)
    short = (rng.uniform(-0.1, 0.1, size=(13, 2)))
    later = np.concatenate([SOLE + 0.01, np.zeros((4, 1))], axis=1)[None].repeat(2, axis=0)
    more = rng.uniform(-0.1, 0.1, size=(15, 2))
    runs = [("one", points, short), ("one", later, more)]
    expected = _blockwise(SupportPolygonCache(0.02, 10), runs, 10)
    cache = SupportPolygonCache(0.02, 10)
    got = [cache.replay_signed_distances(*run) for run in runs]
    for g, want in zip(got, expected, strict=True):
        assert np.array_equal(g, want)
    reference = SupportPolygonCache(0.02, 10)
    _blockwise(reference, runs, 10)
    assert np.array_equal(cache.hull.vertices, reference.hull.vertices)
    assert np.array_equal(cache.shrunk.vertices, reference.shrunk.vertices)
    assert cache._age == reference._age


def test_replay_checks_the_blocks_match_the_queries():
    with pytest.raises(InvalidProblemError, match="need 2 blocks"):
        SupportPolygonCache(0.0, 10).replay_signed_distances(
            "one", np.zeros((3, 4, 3)), np.zeros((15, 2)))
