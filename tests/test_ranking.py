import numpy as np
import pytest

import planargrasp as pg
from planargrasp.ranking import rank_order, select_diverse


def test_rank_order_epsilon_desc_ties_lexicographic():
    idx = np.array([[0, 2, 5], [0, 1, 5], [1, 2, 3], [0, 1, 2]])
    eps = np.array([0.2, 0.2, 0.5, 0.1])
    assert rank_order(idx, {"epsilon": eps}, "epsilon").tolist() == [2, 1, 0, 3]


def test_rank_order_min_friction_ascending():
    idx = np.array([[0, 1], [0, 2], [1, 2]])
    mf = np.array([0.3, 0.1, 0.3])
    assert rank_order(idx, {"min_friction": mf}, "min_friction").tolist() == [1, 0, 2]


def test_rank_order_does_not_depend_on_input_order():
    rng = np.random.default_rng(0)
    idx = np.sort(rng.choice(30, size=(200, 3)), axis=1)
    idx = np.unique(idx, axis=0)
    eps = rng.integers(0, 5, size=len(idx)) / 4.0  # many exact ties
    order = rank_order(idx, {"epsilon": eps}, "epsilon")
    perm = rng.permutation(len(idx))
    order2 = rank_order(idx[perm], {"epsilon": eps[perm]}, "epsilon")
    np.testing.assert_array_equal(idx[order], idx[perm][order2])


@pytest.fixture
def ring_contacts():
    shape = pg.load([(0, 0), (10, 0), (10, 10), (0, 10)])
    return pg.sample_contacts(shape, count=40, corner_clearance=0)  # spacing 1


def test_select_diverse_skips_near_copies(ring_contacts):
    idx = np.array([[0, 10, 20], [1, 11, 21], [0, 10, 25], [5, 15, 30]])
    order = np.arange(4)
    assert select_diverse(idx, order, ring_contacts, 10, 0).tolist() == [0, 1, 2, 3]
    # [1, 11, 21] is within 1 of [0, 10, 20] everywhere; [0, 10, 25] is 5 away at one finger.
    assert select_diverse(idx, order, ring_contacts, 10, 1.0).tolist() == [0, 2, 3]
    assert select_diverse(idx, order, ring_contacts, 2, 1.0).tolist() == [0, 2]
    # Wrap-around: contact 39 is 1 away from contact 0 along the ring, contact 38 is 2 away.
    idx2 = np.array([[0, 10, 20], [10, 20, 39], [10, 20, 38]])
    assert select_diverse(idx2, np.arange(3), ring_contacts, 5, 1.0).tolist() == [0, 2]
    assert select_diverse(idx2, np.arange(3), ring_contacts, 5, 2.0).tolist() == [0]


@pytest.mark.parametrize("limit", [1, 3, 10, 57, 200, 500])
@pytest.mark.parametrize("rank_by", ["epsilon", "min_friction"])
def test_limited_order_is_the_start_of_the_full_order(limit, rank_by):
    rng = np.random.default_rng(limit)
    idx = np.unique(np.sort(rng.choice(40, size=(300, 3)), axis=1), axis=0)
    idx = idx[np.all(np.diff(idx, axis=1) > 0, axis=1)]
    value = rng.integers(0, 6, size=len(idx)) / 5.0  # many exact ties across the cut
    full = rank_order(idx, {rank_by: value}, rank_by)
    part = rank_order(idx, {rank_by: value}, rank_by, limit=limit)
    np.testing.assert_array_equal(part, full[:limit])
