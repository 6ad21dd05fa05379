import itertools

import numpy as np
import pytest

from planargrasp import candidates
from planargrasp.candidates import (
    count_combinations,
    iter_combinations,
    sample_combinations,
    separated,
)
from planargrasp.errors import InputError


@pytest.mark.parametrize(
    ("n", "m"), [(1, 1), (5, 1), (5, 2), (7, 3), (8, 4), (9, 6), (6, 6), (3, 4)]
)
@pytest.mark.parametrize("chunk", [1, 5, 65536])
def test_iter_combinations_matches_itertools(n, m, chunk):
    blocks = list(iter_combinations(n, m, chunk=chunk))
    assert all(0 < len(b) <= chunk for b in blocks)
    got = np.concatenate(blocks) if blocks else np.zeros((0, m), dtype=int)
    want = np.array(list(itertools.combinations(range(n), m)), dtype=int).reshape(-1, m)
    np.testing.assert_array_equal(got, want)
    assert len(got) == count_combinations(n, m)


def test_iter_combinations_recurses_when_the_tail_table_is_large(monkeypatch):
    monkeypatch.setattr(candidates, "_MAX_TAIL_ROWS", 4)
    got = np.concatenate(list(iter_combinations(10, 4, chunk=7)))
    want = np.array(list(itertools.combinations(range(10), 4)))
    np.testing.assert_array_equal(got, want)


def test_chunk_must_be_positive():
    with pytest.raises(InputError, match="chunk"):
        list(iter_combinations(4, 2, chunk=0))


@pytest.mark.parametrize(("n", "m", "budget"), [(40, 3, 500), (8, 3, 40), (8, 3, 56), (30, 2, 1)])
def test_sample_combinations_distinct_sorted_and_seeded(n, m, budget):
    a = sample_combinations(n, m, budget, np.random.default_rng(7))
    b = sample_combinations(n, m, budget, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
    assert a.shape == (budget, m)
    assert np.all(np.diff(a, axis=1) > 0) and a.min() >= 0 and a.max() < n
    assert len(np.unique(a, axis=0)) == budget
    np.testing.assert_array_equal(a, a[np.lexsort(a.T[::-1])])


def test_sample_combinations_is_uniform():
    # 10 choose 2 = 45 sets; 20 draws of 20 sets each: every set appears about 20 * 20 / 45.
    rng = np.random.default_rng(1)
    counts = np.zeros((10, 10))
    for _ in range(400):
        for i, j in sample_combinations(10, 2, 10, rng):
            counts[i, j] += 1
    observed = counts[np.triu_indices(10, 1)]
    expected = 400 * 10 / 45
    chi2 = ((observed - expected) ** 2 / expected).sum()
    assert chi2 < 80  # 44 degrees of freedom: p < 1e-3 above about 80


def test_sample_combinations_refuses_too_large_budget():
    with pytest.raises(InputError, match="budget"):
        sample_combinations(5, 2, 11, np.random.default_rng(0))


def test_separated():
    pts = np.array([[0, 0], [1, 0], [3, 0], [3, 0.5]], dtype=float)
    idx = np.array([[0, 1, 2], [0, 2, 3], [0, 1, 3], [1, 2, 3]])
    np.testing.assert_array_equal(separated(pts, idx, 1.0), [True, False, True, False])
    np.testing.assert_array_equal(separated(pts, idx, 0.0), [True] * 4)
