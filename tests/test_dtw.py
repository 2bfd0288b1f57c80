"""The closest pair of symbol sequences under DTW (Figure 5's choice of atomic behaviour)."""
import itertools

import numpy as np
import pytest

import reference as ref
from vlmm.dtw import closest_pair_cost


def test_closest_pair_cost_is_the_smallest_cost_over_pairs(rng):
    points = rng.random((6, 2))
    table = np.linalg.norm(points[:, None] - points[None], axis=2)
    seqs = [rng.integers(6, size=rng.integers(1, 9)) for _ in range(5)]
    want = min(ref.dtw(a, b, table) / (len(a) + len(b)) for a, b in itertools.combinations(seqs, 2))
    assert closest_pair_cost(seqs, table) == pytest.approx(want, rel=1e-12)


def test_closest_pair_cost_of_a_repeated_sequence_is_zero():
    table = np.abs(np.subtract.outer(np.arange(3.0), np.arange(3.0)))
    assert closest_pair_cost([[0, 1, 2], [2, 2], [0, 1, 2]], table) == 0.0
    # Warping makes a sequence and its slowed-down copy identical too.
    assert closest_pair_cost([[0, 1, 2], [0, 0, 1, 1, 2, 2]], table) == 0.0


def test_closest_pair_cost_needs_two_sequences():
    with pytest.raises(ValueError, match="at least two"):
        closest_pair_cost([[0, 1]], np.zeros((2, 2)))
