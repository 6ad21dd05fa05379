import numpy as np
import pytest
from helpers import SHAPES

import planargrasp as pg
from planargrasp.errors import InputError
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


_L_SHAPE = [(0, 0), (60, 0), (60, 20), (20, 20), (20, 50), (0, 50)]


def _edge_key(contacts, k):
    """The brute-force label of contact k: on an edge (its normal), or rolling on a corner."""
    at = (int(contacts.ring[k]), *map(float, contacts.points[k]))
    shared = sum(
        (int(contacts.ring[j]), *map(float, contacts.points[j])) == at for j in range(len(contacts))
    )
    where = at[1:] if shared > 1 else tuple(round(float(v), 9) + 0.0 for v in contacts.normals[k])
    return (int(contacts.ring[k]), int(contacts.edge[k]), shared > 1, *where)


def _grouped(ranked):
    """Brute force: walk the whole ungrouped ranking, keep the first grasp of each edge set."""
    seen, kept = set(), []
    for row in ranked.grasps.indices.tolist():
        key = tuple(sorted(_edge_key(ranked.contacts, k) for k in row))
        if key not in seen:
            seen.add(key)
            kept.append(row)
    return kept


@pytest.mark.parametrize(
    ("rank_by", "gripper"),
    [("epsilon", None), ("epsilon_linf", None), ("min_friction", None),
     ("epsilon", pg.Fingertips(radius=1.0))],
)  # fmt: skip
def test_distinct_keeps_the_best_of_each_edge_set_of_the_whole_ranking(rank_by, gripper):
    """The pruned top-k with distinct = the full ungrouped ranking, same-edge copies removed."""
    part = pg.load(_L_SHAPE)
    kw = {"fingers": 3, "mu": 0.5, "count": 24, "rank_by": rank_by, "gripper": gripper}
    every = pg.plan(part, top=10**6, prune=False, **kw)  # the whole ranking, ungrouped
    assert len(every.grasps) == every.stats.force_closure > 100
    want = _grouped(every)
    assert 10 < len(want) < len(every.grasps) / 2  # the grouping does merge many
    for top in (1, 5, 12):
        got = pg.plan(part, top=top, distinct=True, **kw)
        assert got.grasps.indices.tolist() == want[:top], top
    plain = pg.plan(part, top=12, **kw)
    assert plain.grasps.indices.tolist() == every.grasps.indices[:12].tolist()
    assert plain.grasps.indices.tolist() != want[:12]  # without it, copies are in the top


def test_distinct_composes_with_diversity():
    """distinct first (the first of each edge set), then diversity on what is left."""
    from planargrasp.ranking import select_diverse

    part = pg.load(_L_SHAPE)
    kw = {"fingers": 3, "mu": 0.5, "count": 24}
    every = pg.plan(part, top=10**6, prune=False, **kw)
    grouped = np.array(_grouped(every))
    order = select_diverse(grouped, np.arange(len(grouped)), every.contacts, 6, 8.0)
    got = pg.plan(part, top=6, distinct=True, diversity=8.0, **kw)
    assert got.grasps.indices.tolist() == grouped[order].tolist()


def test_distinct_is_refused_where_it_does_not_apply():
    part = pg.load(_L_SHAPE)
    jaw = pg.ParallelJaw(max_opening=80)
    with pytest.raises(InputError, match="distinct: does not apply to a parallel jaw"):
        pg.plan(part, fingers=2, gripper=jaw, distinct=True)
    with pytest.raises(InputError, match="distinct: not with refine"):
        pg.plan(part, fingers=3, count=12, distinct=True, refine=True)
    with pytest.raises(InputError, match="distinct: not with rank_by=tolerance"):
        pg.plan(part, fingers=3, count=12, distinct=True, rank_by="tolerance")
    c = pg.sample_contacts(part, count=12)
    bare = pg.Contacts(points=c.points, normals=c.normals)
    with pytest.raises(InputError, match="distinct: needs the contacts' edges"):
        pg.plan(bare, fingers=3, distinct=True)
    assert len(pg.plan(c, fingers=3, distinct=True, top=3).grasps) == 3


# -- ties: the mirror images of a grasp on a symmetric part differ only in rounding ----------


def test_rank_order_takes_epsilon_equal_to_twelve_digits_as_a_tie():
    from planargrasp.ranking import tie_key

    x = 0.3277725240566235
    idx = np.array([[0, 1, 2], [3, 4, 5], [0, 1, 3]])
    eps = np.array([x, np.nextafter(x, 1.0), x * (1 + 1e-9)])  # a tie, then a real difference
    linf = np.array([0.9, 0.1, 0.0])
    order = rank_order(idx, {"epsilon": eps, "epsilon_linf": linf}, "epsilon")
    assert order.tolist() == [2, 0, 1]  # the real difference first, then the tie by linf
    assert tie_key(eps[0]) == tie_key(eps[1]) != tie_key(eps[2])
    assert tie_key([0.0, np.inf, -2.5]).tolist() == [0.0, np.inf, -2.5]


def _reference_top(shape, m, top):
    """Every force-closure set, ranked by epsilon then epsilon_linf to 12 digits, then index."""
    from planargrasp.ranking import tie_key

    every = pg.plan(shape, fingers=m, mu=0.5, count=24, top=10**6, prune=False).grasps
    keys = tuple(every.indices[:, j] for j in range(m - 1, -1, -1))
    fine = np.lexsort(keys + (-tie_key(every.epsilon_linf), -tie_key(every.epsilon)))[:top]
    raw = np.lexsort(keys + (-every.epsilon,))[:top]  # the order by epsilon's last bits
    return every.indices[fine], every.indices[raw]


@pytest.mark.parametrize("name", ["square.geojson", "hexagon.geojson", "star.wkt"])
@pytest.mark.parametrize("m", [3, 4])
def test_pruned_top_breaks_epsilon_ties_by_epsilon_linf(name, m):
    """The pruned, parallel top-k equals the brute-force ranking with ties to 12 digits."""
    shape = pg.load(SHAPES / name)
    want, by_bits = _reference_top(shape, m, 10)
    got = pg.plan(shape, fingers=m, mu=0.5, count=24, top=10, workers=2).grasps.indices
    np.testing.assert_array_equal(got, want)
    if name == "square.geojson":  # the case this guards: rounding noise used to decide
        assert not np.array_equal(by_bits, want)


def test_jaw_ties_go_to_the_larger_epsilon_linf():
    from planargrasp.ranking import tie_key

    jaw = pg.ParallelJaw(80)
    g = pg.plan(pg.load(SHAPES / "flange.dxf"), fingers=2, gripper=jaw, mu=0.5, top=6).grasps
    e, f = tie_key(g.epsilon), tie_key(g.epsilon_linf)
    assert (np.diff(e) <= 0).all()
    tied = np.diff(e) == 0
    assert tied.any()  # the flange's mirror images
    assert (np.diff(f)[tied] <= 0).all()
