"""The search stage: pruning never changes a result, bounded memory, workers, the tally."""

import numpy as np
import pytest
from helpers import bundled

import planargrasp as pg
from planargrasp import closure, search
from planargrasp.errors import InputError

SHAPES = ["gear.svg", "ellipse.geojson", "square.geojson", "hexagon.geojson", "star.wkt",
          "l-shape.wkt", "triangle.wkt", "plate-with-hole.wkt"]  # fmt: skip
SIZES = {2: 60, 3: 40, 4: 24, 5: 16}


def same_grasps(a, b):
    np.testing.assert_array_equal(a.grasps.indices, b.grasps.indices)
    np.testing.assert_array_equal(a.grasps.epsilon, b.grasps.epsilon)
    np.testing.assert_array_equal(a.grasps.epsilon_linf, b.grasps.epsilon_linf)
    np.testing.assert_array_equal(a.grasps.min_friction, b.grasps.min_friction)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("m", [2, 3, 4, 5])
def test_pruning_never_changes_the_top(shape, m):
    kw = {"fingers": m, "mu": 0.4, "count": SIZES[m], "top": 10}
    fast = pg.plan(bundled(shape), **kw)
    full = pg.plan(bundled(shape), prune=False, keep_all=True, **kw)
    same_grasps(fast, full)
    # and the reference: every force-closure set, ranked by the one ranking function (epsilon,
    # its ties to 12 digits by epsilon_linf, computed here for every set)
    pts = full.contacts.points[full.fc_indices]
    nrm = full.contacts.normals[full.fc_indices]
    linf = closure.epsilon(pts, nrm, 0.4, norm="linf", center=full.center,
                           torque_scale=full.torque_scale)  # fmt: skip
    margins = {"epsilon": full.fc_epsilon, "epsilon_linf": linf}
    order = pg.ranking.rank_order(full.fc_indices, margins, "epsilon")
    np.testing.assert_array_equal(full.grasps.indices, full.fc_indices[order[:10]])
    assert full.stats.pruned == 0 and full.stats.scored == full.stats.force_closure
    if m >= 3 and full.stats.force_closure > 50:
        assert fast.stats.pruned > 0  # the bound did skip work here
    if fast.stats.fc_counted:
        assert fast.stats.force_closure == full.stats.force_closure


def walk_all(table, m, thr):
    """Every set the walk yields with the threshold held at ``thr``."""
    keeper = search.TopKeeper(10**12, thr)  # never raises its threshold
    walk = search.PrunedSearch(table, m, block=3)
    blocks = list(walk.walk(keeper, chunk=500))
    return np.concatenate(blocks) if blocks else np.zeros((0, m), np.int64), walk


@pytest.mark.parametrize(
    ("shape", "m", "n"),
    [
        ("gear.svg", 4, 22),
        ("square.geojson", 4, 20),
        ("star.wkt", 5, 15),
        ("ellipse.geojson", 4, 20),
    ],
)
def test_the_walk_keeps_every_set_at_or_above_the_threshold(shape, m, n):
    # The group bounds (block maxima, suffix maxima, the per-set pair-plane bound) are upper
    # bounds of the kernel's epsilon bit for bit: at any threshold, every force-closure set
    # whose epsilon reaches it comes out of the walk.
    s = pg.load(bundled(shape))
    c = pg.sample_contacts(s, count=n)
    table = closure.prepare(c.points, c.normals, 0.4, center=s.centroid, torque_scale=s.radius)
    every = np.array(list(pg.candidates.iter_combinations(n, m, chunk=10**6))[0], np.int64)
    fc = closure.force_closure_indices(table, every)
    eps = np.zeros(len(every))
    eps[fc] = closure.epsilon_indices(table, every[fc], verdicts=np.ones(fc.sum(), bool))
    for q in (0.5, 0.9, 0.99, 1.0):
        thr = float(np.quantile(eps[fc], q))
        got, walk = walk_all(table, m, thr)
        need = {tuple(r) for r in every[eps >= thr].tolist()}
        assert need <= {tuple(r) for r in got.tolist()}
        assert walk.pruned > 0 and walk.pruned + len(got) == len(every)
        assert walk.reaches(every[eps >= thr], thr).all()


def test_degenerate_contacts_with_exact_ties():
    # A square sampled on a grid: parallel sides, exact zeros, many exactly tied margins.
    pts, nrm = [], []
    for t in np.linspace(-0.8, 0.8, 9):
        for p, n in (((t, -1), (0, 1)), ((t, 1), (0, -1)), ((-1, t), (1, 0)), ((1, t), (-1, 0))):
            pts.append(p)
            nrm.append(n)
    c = pg.Contacts(points=np.array(pts, float), normals=np.array(nrm, float))
    for m in (3, 4):
        a = pg.plan(c, fingers=m, mu=0.3, top=12)
        b = pg.plan(c, fingers=m, mu=0.3, top=12, prune=False)
        same_grasps(a, b)
        assert len(np.unique(b.grasps.epsilon)) < 12  # ties in the top, resolved the same way


@pytest.mark.parametrize(
    "options",
    [{"rank_by": "epsilon_linf"}, {"rank_by": "tolerance"}, {"diversity": 30.0},
     {"drop_symmetric": True}, {"min_separation": 8.0}, {"method": "paper"}],
)  # fmt: skip
def test_pruning_with_every_ranking_and_filter(options):
    kw = {"fingers": 4, "mu": 0.5, "count": 26, "top": 6, **options}
    every = pg.plan(bundled("gear.svg"), prune=False, keep_all=True, **kw)  # keeps every set
    same_grasps(pg.plan(bundled("gear.svg"), **kw), every)
    same_grasps(pg.plan(bundled("gear.svg"), prune=False, **kw), every)


@pytest.mark.parametrize(("shape", "m", "n"), [("ellipse.geojson", 3, 70), ("star.wkt", 4, 30),
                                               ("hexagon.geojson", 5, 18)])  # fmt: skip
def test_epsilon_linf_from_a_floor_is_exact(shape, m, n):
    # epsilon_linf <= m epsilon: sets below (the seed's 10th epsilon_linf) / m cannot rank
    kw = {"fingers": m, "mu": 0.4, "count": n, "top": 10, "rank_by": "epsilon_linf"}
    lean = pg.plan(bundled(shape), **kw)
    every = pg.plan(bundled(shape), prune=False, keep_all=True, **kw)
    same_grasps(lean, every)
    assert lean.stats.pruned > 0 or lean.stats.scored < every.stats.scored


def test_a_filter_that_needs_more_than_was_kept_searches_again():
    # Diversity this large rejects most of the best sets: the keeper's first 256 are not
    # enough, and the search runs again keeping more (the result is still exact).
    kw = {"fingers": 3, "mu": 0.5, "count": 60, "top": 8, "diversity": 60.0}
    a = pg.plan(bundled("gear.svg"), **kw)
    b = pg.plan(bundled("gear.svg"), prune=False, keep_all=True, **kw)
    same_grasps(a, b)
    assert len(a.grasps) == 8


def test_workers_give_the_same_result():
    kw = {"fingers": 4, "mu": 0.5, "count": 40, "top": 10}
    one = pg.plan(bundled("gear.svg"), workers=1, **kw)
    two = pg.plan(bundled("gear.svg"), workers=2, **kw)
    same_grasps(one, two)
    assert two.stats.workers == 2 and one.stats.workers == 1
    kw.update(fingers=3, distribution=500)
    one = pg.plan(bundled("ellipse.geojson"), workers=1, **kw)
    two = pg.plan(bundled("ellipse.geojson"), workers=2, **kw)
    same_grasps(one, two)
    np.testing.assert_array_equal(one.histogram.counts, two.histogram.counts)
    np.testing.assert_array_equal(one.histogram.usage, two.histogram.usage)
    np.testing.assert_array_equal(one.distribution.indices, two.distribution.indices)
    np.testing.assert_array_equal(one.distribution.epsilon, two.distribution.epsilon)


def test_histogram_and_sample_are_exact_and_bounded():
    kw = {"fingers": 3, "mu": 0.5, "count": 40, "top": 5}
    full = pg.plan(bundled("star.wkt"), prune=False, keep_all=True, distribution=300, **kw)
    h = full.histogram
    assert h.total == full.stats.force_closure == len(full.fc_epsilon) == h.counts.sum()
    want, _ = np.histogram(full.fc_epsilon, bins=h.edges)
    np.testing.assert_array_equal(h.counts, want)
    np.testing.assert_array_equal(h.usage, np.bincount(full.fc_indices.ravel(), minlength=40))
    d = full.distribution
    assert len(d.indices) == 300 and d.total == h.total and d.sampled
    rows = {tuple(r) for r in full.fc_indices.tolist()}
    assert {tuple(r) for r in d.indices.tolist()} <= rows
    lean = pg.plan(bundled("star.wkt"), **kw)
    assert lean.fc_indices is None and lean.fc_epsilon is None and lean.histogram is None


def test_tally_sample_does_not_depend_on_order_or_partition():
    rng = np.random.default_rng(3)
    idx = np.sort(rng.choice(50, size=(2000, 3)), axis=1)
    idx = np.unique(idx[(np.diff(idx, axis=1) > 0).all(1)], axis=0)
    eps = rng.random(len(idx))
    a = search.Tally(50, 1.0, sample=100, seed=7)
    a.add(idx, eps)
    b = search.Tally(50, 1.0, sample=100, seed=7)
    perm = rng.permutation(len(idx))
    parts = [search.Tally(50, 1.0, sample=100, seed=7) for _ in range(3)]
    for k, part in enumerate(np.array_split(perm, 3)):
        parts[k].add(idx[part], eps[part])
        b.merge(parts[k])
    np.testing.assert_array_equal(a.sampled()[0], b.sampled()[0])
    np.testing.assert_array_equal(a.counts, b.counts)
    c = search.Tally(50, 1.0, sample=100, seed=8)
    c.add(idx, eps)
    assert not np.array_equal(a.sampled()[0], c.sampled()[0])  # the seed matters


def test_keeper_keeps_ties_at_the_boundary():
    k = search.TopKeeper(3)
    k.add(np.arange(20).reshape(10, 2), np.array([5, 1, 5, 2, 5, 5, 0, 3, 1, 5.0]))
    idx, eps = k.result()
    assert sorted(eps.tolist()) == [5.0] * 5  # the 3rd best is a 5: every 5 stays
    # the threshold sits just below the 5s: what the ranking takes as tied with them stays too
    assert k.dropped and k.threshold == 5.0 * (1 - pg.ranking.TIE_SLACK)


def test_bad_execution_options():
    part = bundled("square.geojson")
    for bad in (0, -1, True, 1.5):
        with pytest.raises(InputError, match="workers"):
            pg.plan(part, workers=bad)
    for name in ("prune", "keep_all"):
        with pytest.raises(InputError, match=name):
            pg.plan(part, **{name: "yes"})


def test_keep_all_says_what_it_would_need(monkeypatch):
    import os

    real = os.sysconf
    monkeypatch.setattr(os, "sysconf", lambda k: 1000 if k == "SC_AVPHYS_PAGES" else real(k))
    with pytest.raises(InputError, match=r"keep_all: .* could need .* GB"):
        pg.plan(bundled("gear.svg"), fingers=4, count=120, keep_all=True)


@pytest.mark.parametrize(("shape", "m", "n"), [("gear.svg", 3, 48), ("star.wkt", 4, 26),
                                               ("l-shape.wkt", 3, 50)])  # fmt: skip
def test_least_friction_ranking_in_bounded_memory(shape, m, n):
    kw = {"fingers": m, "mu": 0.5, "count": n, "top": 6, "rank_by": "min_friction"}
    lean = pg.plan(bundled(shape), **kw)
    full = pg.plan(bundled(shape), keep_all=True, **kw)
    same_grasps(lean, full)
    same_grasps(pg.plan(bundled(shape), workers=2, **kw), full)  # workers' levels merged
    assert lean.fc_indices is None and full.stats.force_closure > 4 * 6 + 4096  # it halved
    # the keeper itself: what it keeps holds the least-friction sets, at a level below mu
    c, fc = full.contacts, full.fc_indices.astype(np.int64)
    table = closure.prepare(c.points, c.normals, 0.5, center=full.center,
                            torque_scale=full.torque_scale)  # fmt: skip
    keeper = search.LeastFrictionKeeper(table, 6)
    for part in np.array_split(fc, 7):
        keeper.add(part)
    kept, _ = keeper.result()
    assert keeper.dropped and keeper.level < 0.5 and len(kept) < len(fc)
    need = closure.min_friction(c.points[fc], c.normals[fc])
    assert (need[np.isin(search.set_keys(fc, len(c)), search.set_keys(kept, len(c)))]
            < keeper.level).all()  # fmt: skip
    worst_kept_top = np.sort(need)[5]
    assert {tuple(r) for r in fc[need <= worst_kept_top].tolist()} <= {
        tuple(r) for r in kept.tolist()}  # fmt: skip


def test_a_search_stopped_at_once_still_gives_the_seed_grasps(monkeypatch):
    # The threshold's seed scored real candidates: a search interrupted before its first block
    # returns the best of those (workers=1, so the interruption is in this process).
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(search.Job, "_decide", interrupted)
    with pytest.raises(pg.errors.SearchInterrupted) as info:
        pg.plan(bundled("gear.svg"), fingers=4, mu=0.5, count=60, top=3, workers=1)
    got = info.value.plan
    assert got.stats.partial and len(got.grasps) == 3
    assert got.grasps.force_closure.all() and (got.grasps.epsilon > 0).all()
    assert len({tuple(r) for r in got.grasps.indices.tolist()}) == 3


@pytest.mark.parametrize(("m", "n", "budget"), [(3, 80, 20_000), (4, 40, 30_000)])
def test_a_budget_of_ranks_unranked_by_the_tasks_is_the_same_plan(monkeypatch, m, n, budget):
    c = pg.candidates
    ranked = c.ranked_sample(n, m, budget, np.random.default_rng(5))
    np.testing.assert_array_equal(
        ranked[0:budget], c.sample_combinations(n, m, budget, np.random.default_rng(5))
    )
    kw = {"fingers": m, "mu": 0.5, "count": n, "top": 8, "budget": budget, "seed": 3}
    lazy = pg.plan(bundled("gear.svg"), workers=2, **kw)
    monkeypatch.setattr(pg.candidates, "ranked_sample", lambda *a: None)
    rows = pg.plan(bundled("gear.svg"), workers=1, **kw)  # the sets unranked up front
    same_grasps(lazy, rows)
    assert lazy.stats.sampled and lazy.stats.candidates == budget
