import itertools
import json

import numpy as np
import pytest
from helpers import V010, bundled
from reference import epsilon_hull, fc_lp

import planargrasp as pg
from planargrasp import plan, search
from planargrasp._records import MARGINS
from planargrasp.errors import InputError, MultiplePartsError
from planargrasp.results import Plan


def _brute_force(shape, contacts, m, mu):
    """Every contact set tested on its own with the LP reference, margins from ConvexHull."""
    c, rho = shape.centroid, shape.radius
    fc, eps = [], []
    for idx in itertools.combinations(range(len(contacts)), m):
        p, n = contacts.points[list(idx)], contacts.normals[list(idx)]
        if fc_lp(p, n, mu, c, rho):
            fc.append(idx)
            eps.append(epsilon_hull(p, n, mu, c, rho))
    return np.array(fc).reshape(-1, m), np.array(eps)


# four fingers: 715 LPs and hulls, 5-13 s: slow (m = 4 plans are checked by scoring below)
@pytest.mark.parametrize(
    ("m", "mu"), [(2, 0.4), (3, 0.3), pytest.param(4, 0.2, marks=pytest.mark.slow)]
)
def test_counts_and_top_order_match_brute_force(l_shape_contacts, m, mu):
    shape, contacts = l_shape_contacts
    result = plan(shape, fingers=m, mu=mu, count=len(contacts), top=8)
    fc, eps = _brute_force(shape, contacts, m, mu)
    assert result.stats.candidates == len(list(itertools.combinations(range(13), m)))
    assert result.stats.force_closure == len(fc)
    assert len(result.grasps) == min(8, len(fc))
    # The plan's top k are the k largest reference margins, in order (ties within 1e-9).
    ref_sorted = np.sort(eps)[::-1][: len(result.grasps)]
    np.testing.assert_allclose(result.grasps.epsilon, ref_sorted, rtol=0, atol=1e-9)
    for k, row in enumerate(result.grasps.indices):
        pos = np.flatnonzero((fc == row).all(axis=1))
        assert len(pos) == 1
        assert eps[pos[0]] == pytest.approx(result.grasps.epsilon[k], abs=1e-9)
    np.testing.assert_array_equal(result.grasps.points, contacts.points[result.grasps.indices])


def test_results_do_not_depend_on_chunk_size():
    a = plan(bundled("star.wkt"), fingers=3, mu=0.3, count=30, top=15, chunk=65536)
    b = plan(bundled("star.wkt"), fingers=3, mu=0.3, count=30, top=15, chunk=7)
    np.testing.assert_array_equal(a.grasps.indices, b.grasps.indices)
    np.testing.assert_array_equal(a.grasps.epsilon, b.grasps.epsilon)
    assert a.stats.force_closure == b.stats.force_closure


def test_every_bundled_shape_plans(shape_file):
    shape = pg.load(shape_file, part="largest")
    result = plan(shape, fingers=3, mu=0.5, count=24, top=3)
    assert result.stats.candidates == 2024
    assert len(result.grasps) == min(3, result.stats.force_closure)
    assert result.stats.force_closure > 0
    assert np.all(result.grasps.epsilon > 0)
    assert np.all(np.diff(pg.ranking.tie_key(result.grasps.epsilon)) <= 0)  # to 12 digits


def test_explicit_contacts_antipodal_closed_form():
    r, mu = 2.0, 0.5
    contacts = pg.Contacts(points=[[-r, 0], [r, 0]], normals=[[1, 0], [-1, 0]])
    result = plan(contacts, fingers=2, mu=mu, torque_scale=r)
    assert result.stats.force_closure == 1
    assert result.grasps.epsilon[0] == pytest.approx(mu / np.sqrt(mu**2 + 2))
    np.testing.assert_array_equal(result.center, [0, 0])
    assert plan(contacts, fingers=2, mu=0.0).stats.force_closure == 0


def test_rank_by_min_friction(l_shape_contacts):
    shape, contacts = l_shape_contacts
    result = plan(shape, fingers=3, mu=0.6, count=13, top=5, rank_by="min_friction")
    assert np.all(np.diff(result.grasps.min_friction) >= 0)
    assert np.all(result.grasps.min_friction <= 0.6)
    lin = plan(shape, fingers=3, mu=0.6, count=13, top=5, rank_by="epsilon_linf")
    assert np.all(np.diff(pg.ranking.tie_key(lin.grasps.epsilon_linf)) <= 0)


def test_min_separation_against_brute_force(l_shape_contacts):
    shape, contacts = l_shape_contacts
    d = 25.0  # neighbouring contacts are about 17 apart
    result = plan(shape, fingers=3, mu=0.4, count=13, top=100, min_separation=d)
    fc, _ = _brute_force(shape, contacts, 3, 0.4)
    p = contacts.points
    ok = [
        row
        for row in fc
        if all(np.linalg.norm(p[a] - p[b]) >= d for a, b in itertools.combinations(row, 2))
    ]
    assert result.stats.force_closure == len(ok)
    assert result.stats.separated_out > 0


def test_budget_samples_uniformly_and_says_so():
    a = plan(bundled("hexagon.geojson"), fingers=3, mu=0.4, count=40, budget=500, rng=3)
    b = plan(bundled("hexagon.geojson"), fingers=3, mu=0.4, count=40, budget=500, rng=3)
    assert a.stats.sampled and a.stats.candidates == 500
    assert a.stats.total_sets == 9880
    np.testing.assert_array_equal(a.grasps.indices, b.grasps.indices)
    full = plan(bundled("hexagon.geojson"), fingers=3, mu=0.4, count=40, budget=10**6)
    assert not full.stats.sampled and full.stats.candidates == 9880


def test_check_access_blocks_contacts_across_a_hole():
    shape = pg.load(bundled("plate-with-hole.wkt"))
    contacts = pg.sample_contacts(shape, count=60)
    on_hole = contacts.ring == 1
    from planargrasp.contacts import reachable

    free = reachable(shape, contacts, 20.0)  # the hole is 16 across
    assert not free[on_hole].any() and free[~on_hole].all()
    free = reachable(shape, contacts, 5.0)
    assert free.all()
    result = plan(shape, fingers=3, count=60, check_access=True, approach_length=20.0)
    assert result.stats.usable_contacts == int((~on_hole).sum())
    assert not np.isin(result.grasps.indices, np.flatnonzero(on_hole)).any()


def test_diversity_spreads_the_top_grasps():
    dense = plan(bundled("square.geojson"), fingers=2, mu=0.3, count=80, top=5)
    spread = plan(bundled("square.geojson"), fingers=2, mu=0.3, count=80, top=5, diversity=8.0)
    assert len(spread.grasps) == 5
    c = spread.contacts
    for a, b in itertools.combinations(range(5), 2):
        ia, ib = spread.grasps.indices[a], spread.grasps.indices[b]
        d = pg.boundary_distance(c, ia[:, None], ib[None, :])
        assert max(d.min(axis=1).max(), d.min(axis=0).max()) > 8.0
    assert dense.grasps.epsilon[0] == spread.grasps.epsilon[0]


def test_json_round_trip(tmp_path):
    result = plan(bundled("plate-with-hole.wkt"), fingers=3, mu=0.5, count=20, top=4)
    data = result.to_json()
    assert data["schema"] == "planargrasp.plan/2"
    assert set(data["grasps"][0]) == {
        "rank", "indices", "points", "normals", "s", "ring", "force_closure", "epsilon",
        "epsilon_linf", "min_friction", "normal_tolerance_deg",
    }  # fmt: skip
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(data))
    back = Plan.from_json(path)
    for name in ("indices", "points", "normals", "force_closure", *MARGINS):
        np.testing.assert_array_equal(getattr(back.grasps, name), getattr(result.grasps, name))
    for name in ("points", "normals", "s", "ring", "edge", "ring_length"):
        np.testing.assert_array_equal(getattr(back.contacts, name), getattr(result.contacts, name))
    assert back.shape.key == result.shape.key
    assert back.params == result.params and back.stats == result.stats
    np.testing.assert_array_equal(back.center, result.center)
    assert back.torque_scale == result.torque_scale and back.conventions == result.conventions
    assert back.to_json() == json.loads(json.dumps(data))
    with pytest.raises(InputError, match="schema"):
        Plan.from_json({"schema": "other"})
    with pytest.raises(InputError, match="not a complete"):
        Plan.from_json({**data, "contacts": None})


def test_plan_json_of_version_0_1_still_reads():
    """A planargrasp.plan/1 file (written by 0.1.0) loads, with the same grasps as today."""
    old = json.loads((V010 / "plan1.json").read_text())
    back = Plan.from_json(V010 / "plan1.json")
    assert old["schema"] == "planargrasp.plan/1" and back.version == "0.1.0"
    assert back.params == pg.PlanParams(fingers=3, mu=0.5, count=20, top=4)
    for k, row in enumerate(old["grasps"]):
        assert back.grasps.indices[k].tolist() == row["indices"]
        assert back.grasps.normals[k].tolist() == row["normals"]
        assert [float(back.grasps.epsilon[k])] == [row["epsilon"]]
    assert back.grasps.force_closure.all()
    assert back.stats.force_closure == old["stats"]["force_closure"]
    again = plan(bundled("plate-with-hole.wkt"), back.params)
    np.testing.assert_array_equal(again.grasps.indices, back.grasps.indices)
    np.testing.assert_array_equal(again.grasps.epsilon, back.grasps.epsilon)


def test_params_and_keywords_are_one_api():
    params = pg.PlanParams(fingers=2, mu=0.3, count=12, top=3)
    a = plan(bundled("square.geojson"), params)
    b = plan(bundled("square.geojson"), fingers=2, mu=0.3, count=12, top=3)
    c = plan(bundled("square.geojson"), params.replace(top=5), top=3)
    assert a.params == b.params == c.params == params
    assert a.to_json()["grasps"] == b.to_json()["grasps"] == c.to_json()["grasps"]
    with pytest.raises(InputError, match="cuont: unknown search option"):
        plan(bundled("square.geojson"), cuont=3)
    with pytest.raises(InputError, match="rng: a plan records its seed"):
        plan(bundled("square.geojson"), rng=np.random.default_rng(0))


def test_final_margins_are_the_kernels():
    """The top grasps' margins, taken from the search, equal the batch functions' values."""
    result = plan(bundled("star.wkt"), fingers=3, mu=0.4, count=24, top=6, method="paper")
    g, c, rho = result.grasps, result.center, result.torque_scale
    kw = {"center": c, "torque_scale": rho}
    np.testing.assert_array_equal(g.epsilon, pg.epsilon(g.points, g.normals, 0.4, **kw))
    np.testing.assert_array_equal(
        g.epsilon_linf, pg.epsilon(g.points, g.normals, 0.4, norm="linf", **kw)
    )
    np.testing.assert_array_equal(g.min_friction, pg.min_friction(g.points, g.normals))
    np.testing.assert_array_equal(g.force_closure, pg.force_closure(g.points, g.normals, 0.4))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"fingers": 0}, "fingers"),
        ({"fingers": 9}, "fingers"),
        ({"mu": -0.1}, "mu"),
        ({"mu": float("nan")}, "mu"),
        ({"rank_by": "area"}, "rank_by"),
        ({"method": "guess"}, "method"),
        ({"top": 0}, "top"),
        ({"min_separation": -1.0}, "min_separation"),
        ({"budget": 0}, "budget"),
        ({"torque_scale": 0.0}, "torque_scale"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(InputError, match=match):
        plan(bundled("square.geojson"), count=8, **kwargs)


def test_several_parts_are_refused():
    two = pg.load([(0, 0), (2, 2), (2, 0), (0, 2)], repair=True)
    with pytest.raises(MultiplePartsError, match="part="):
        plan(two)
    contacts = pg.Contacts(points=[[0, 0], [1, 0]], normals=[[1, 0], [-1, 0]])
    with pytest.raises(InputError, match="check_access"):
        plan(contacts, fingers=2, check_access=True)


def test_no_force_closure_gives_an_empty_batch():
    result = plan(bundled("disk.wkt"), fingers=3, mu=0.0, count=12)
    assert result.stats.force_closure == 0 and len(result.grasps) == 0
    assert result.grasps.indices.shape == (0, 3)


@pytest.mark.parametrize(
    ("source", "m", "mu", "top", "diversity"),
    [
        (bundled("gear.svg"), 3, 0.5, 5, 0.0),
        (bundled("star.wkt"), 4, 0.4, 10, 0.0),
        (bundled("l-shape.wkt"), 3, 0.6, 4, 6.0),
        (bundled("triangle.wkt"), 2, 0.8, 3, 0.0),
    ],
)
def test_min_friction_ranking_matches_scoring_every_grasp(source, m, mu, top, diversity):
    from planargrasp import closure, ranking

    result = plan(
        source,
        fingers=m,
        mu=mu,
        count=36,
        top=top,
        rank_by="min_friction",
        diversity=diversity,
        keep_all=True,
    )
    c, fc = result.contacts, result.fc_indices
    every = closure.min_friction(c.points[fc], c.normals[fc])
    order = ranking.rank_order(fc, {"min_friction": every}, "min_friction")
    want = ranking.select_diverse(fc, order, c, top, diversity)
    np.testing.assert_array_equal(result.grasps.indices, fc[want])
    np.testing.assert_array_equal(result.grasps.min_friction, every[want])


@pytest.mark.parametrize(
    ("source", "m", "top", "diversity"),
    [
        (bundled("gear.svg"), 3, 5, 0.0),
        (bundled("star.wkt"), 4, 10, 0.0),
        (bundled("l-shape.wkt"), 3, 4, 6.0),
        (bundled("hexagon.geojson"), 5, 3, 0.0),
    ],
)
def test_epsilon_linf_ranking_matches_scoring_every_grasp(source, m, top, diversity):
    from planargrasp import closure, ranking

    result = plan(
        source,
        fingers=m,
        mu=0.4,
        count=40 if m < 5 else 22,
        top=top,
        rank_by="epsilon_linf",
        diversity=diversity,
        keep_all=True,
    )
    c, fc = result.contacts, result.fc_indices
    assert len(fc) > 1100  # more than the first pool: the bound is exercised
    every = closure.epsilon(
        c.points[fc],
        c.normals[fc],
        0.4,
        center=result.center,
        torque_scale=result.torque_scale,
        norm="linf",
    )
    order = ranking.rank_order(fc, {"epsilon_linf": every}, "epsilon_linf")
    want = ranking.select_diverse(fc, order, c, top, diversity)
    np.testing.assert_array_equal(result.grasps.indices, fc[want])
    np.testing.assert_allclose(result.grasps.epsilon_linf, every[want], rtol=1e-12)


def test_near_marginal_float_grasps_never_flip_with_the_frame():
    # A regular hexagon at a friction angle of exactly 30 degrees puts cone edges parallel to
    # the sides up to rounding: many grasps are within rounding of marginal. Up to 0.2 their
    # verdict depended on the torque frame; now it is the exact answer for the given doubles.
    from reference import fc_fraction

    from planargrasp import closure

    mu = float(np.tan(np.radians(30)))
    shape = pg.load(bundled("hexagon.geojson"))
    c = pg.sample_contacts(shape, count=24)
    idx = np.array(list(itertools.combinations(range(24), 4)))
    p, n = c.points[idx], c.normals[idx]
    frames = [
        {},
        {"center": shape.centroid, "torque_scale": shape.radius},
        {"center": (7.0, -3.0), "torque_scale": 0.1},
    ]
    verdicts = [closure.force_closure(p, n, mu, **f) for f in frames]
    assert all((v == verdicts[0]).all() for v in verdicts)
    eps = closure.epsilon(p, n, mu, center=shape.centroid, torque_scale=shape.radius)
    assert ((eps > 0) == verdicts[0]).all()
    near = np.flatnonzero((eps < 1e-9) | ~verdicts[0])[::97]
    for q in near[:40]:
        assert fc_fraction(p[q].tolist(), n[q].tolist(), mu) == bool(verdicts[0][q])
    exact = plan(shape, fingers=4, mu=mu, count=24, top=5)
    paper = plan(shape, fingers=4, mu=mu, count=24, top=5, method="paper")
    assert paper.stats.force_closure >= exact.stats.force_closure


def test_a_friction_range_gives_grasps_that_hold_over_all_of_it():
    lo, hi = 0.25, 0.6
    result = plan(bundled("star.wkt"), count=20, top=5, mu_range=(lo, hi))
    assert result.params.mu == lo and result.params.mu_range == (lo, hi)
    g = result.grasps
    kw = {"center": result.center, "torque_scale": result.torque_scale}
    for mu in np.linspace(lo, hi, 8):  # closure at every mu of the range
        assert pg.force_closure(g.points, g.normals, mu).all()
    assert (g.min_friction < lo).all()
    record = result.to_json()
    high = pg.epsilon(g.points, g.normals, hi, **kw)
    assert [r["epsilon_at_mu_high"] for r in record["grasps"]] == high.tolist()
    assert (high >= g.epsilon).all()  # margins only grow with friction
    assert Plan.from_json(record).params == result.params
    with pytest.raises(InputError, match="mu_range"):
        pg.PlanParams(mu_range=(0.6, 0.3))
    with pytest.raises(InputError, match="mu_range"):
        pg.PlanParams(mu_range=(0.1, float("inf")))


def test_symmetric_copies_of_better_grasps_are_left_out():
    from planargrasp.ranking import drop_images
    from planargrasp.shape import symmetries

    star = pg.load(bundled("star.wkt"))
    turns = symmetries(star)
    assert len(turns) == 9  # 4 rotations and 5 mirrors of a five-pointed star
    assert len(symmetries(pg.load(bundled("l-shape.wkt")))) == 0
    plain = plan(star, count=40, top=2000)  # deep enough an order for five distinct ones
    kept = plan(star, count=40, top=5, drop_symmetric=True)
    spacing = float(np.sum(plain.contacts.ring_length)) / 40
    # The kept grasps are the first of the plain order that are no image of a kept one.
    expect = drop_images(plain.grasps.indices, np.arange(len(plain.grasps)),
                         plain.contacts.points, turns, spacing)[:5]  # fmt: skip
    np.testing.assert_array_equal(kept.grasps.indices, plain.grasps.indices[expect])
    assert len(expect) < len(plain.grasps)  # some plain grasps were images
    # No kept grasp is an image of another under any symmetry.
    g = kept.grasps.points
    for a in range(5):
        for b in range(a + 1, 5):
            for t in turns:
                img = g[a] @ t[:, :2].T + t[:, 2]
                d = np.hypot(*(img[:, None] - g[b][None]).transpose(2, 0, 1))
                assert max(d.min(0).max(), d.min(1).max()) > spacing
    assert kept.params.drop_symmetric and kept.params.key != plain.params.replace(top=5).key


def test_plane_diversity_keeps_grasps_apart_in_the_plane():
    result = plan(bundled("star.wkt"), count=40, top=5, plane_diversity=6.0)
    g = result.grasps.points
    for a in range(len(g)):
        for b in range(a + 1, len(g)):
            d = np.hypot(*(g[a][:, None] - g[b][None]).transpose(2, 0, 1))
            assert max(d.min(0).max(), d.min(1).max()) > 6.0
    plain = plan(bundled("star.wkt"), count=40, top=5)
    assert result.grasps.epsilon[0] == plain.grasps.epsilon[0]  # the best is always kept
    assert not np.array_equal(result.grasps.indices, plain.grasps.indices)


def test_time_limit_and_ctrl_c_give_the_best_so_far(monkeypatch, capsys):

    from helpers import run_cli

    from planargrasp.errors import SearchInterrupted

    part = bundled("ellipse.geojson")
    res = plan(part, fingers=3, count=60, chunk=1000, time_limit=1e-9)
    assert res.stats.partial and res.stats.candidates == 1000  # one block, then it stopped
    assert res.stats.notes[0].startswith("partial: stopped by time_limit")
    full = plan(part, fingers=3, count=60)
    assert not full.stats.partial and full.stats.candidates == 34_220
    with pytest.raises(InputError, match="time_limit"):
        plan(part, time_limit=float("nan"))
    real, calls = search.Job._decide, []

    def interrupting(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(search.Job, "_decide", interrupting)
    with pytest.raises(SearchInterrupted) as info:
        plan(part, fingers=3, count=60, chunk=1000)
    got = info.value.plan
    # the first contact's 1711 sets came in two blocks; the third block was interrupted
    assert got.stats.partial and got.stats.candidates == 1711 and len(got.grasps)
    assert "Ctrl-C" in got.stats.notes[0]
    calls.clear()
    assert run_cli(["plan", part, "--count", "100", "--top", "2"]) == 130  # 3 blocks
    err = capsys.readouterr()
    assert "partial: stopped by Ctrl-C" in err.out and "interrupted" in err.err


def test_progress_eta_uses_the_whole_run_rate():
    from planargrasp._progress import search_bar

    bar = search_bar(True, 10)
    try:
        assert bar.smoothing == 0 and bar.desc.startswith("search")
    finally:
        bar.close()
    assert search_bar(False, 10) is None


@pytest.mark.parametrize("rank_by", ["epsilon", "pfc"])
def test_ctrl_c_during_pfc_keeps_the_finished_search(monkeypatch, capsys, rank_by):
    """Ctrl-C while the probabilities of closure are computed: the search's table is shown."""
    from helpers import run_cli

    from planargrasp import _extras
    from planargrasp.errors import SearchInterrupted

    part = bundled("ellipse.geojson")
    kw = {"fingers": 3, "count": 24, "top": 3, "pfc": 200, "rank_by": rank_by}
    plain = plan(part, **{**kw, "pfc": None, "rank_by": "epsilon"})

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(_extras, "pfc", interrupted)
    with pytest.raises(SearchInterrupted) as info:
        plan(part, **kw)
    got = info.value.plan
    assert got.stats.partial and got.grasps.pfc is None
    assert got.stats.notes[0].startswith("partial: interrupted after the search")
    np.testing.assert_array_equal(got.grasps.indices, plain.grasps.indices)  # epsilon's top
    argv = ["plan", part, "--count", "24", "--top", "3", "--pfc", "200", "--rank-by", rank_by]
    assert run_cli(argv) == 130
    err = capsys.readouterr()
    assert "rank  contacts" in err.out and "partial: interrupted after the search" in err.out
    assert "the table above is the best" in err.err
