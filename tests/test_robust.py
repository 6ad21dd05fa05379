"""Tests of planargrasp.robust: certified contact regions against closed forms and sampling."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import SHARES, bundled, run_cli
from helpers import share as share_of

import planargrasp as pg
from planargrasp.closure import epsilon, force_closure
from planargrasp.errors import InputError
from planargrasp.robust import Outline, boundary_point, boundary_position, contact_regions

SQUARE = pg.load([(-1, -1), (1, -1), (1, 1), (-1, 1)])


@pytest.mark.parametrize("mu", [0.1, 0.3, 0.7, 1.5, 2.0])
def test_square_mid_edges_radius_is_min_mu_one(mu):
    r = contact_regions(SQUARE, [[0, -1], [0, 1]], mu, symmetric=True, corner_clearance=0)
    assert r.force_closure
    assert r.radius == pytest.approx(min(mu, 1.0), rel=1e-8)
    # the offsets along the two edges differ by less than 2 mu everywhere in the regions
    assert r.radius <= min(mu, 1.0)


def _samples(shape, regions, k, rng):
    out = Outline(shape, 180.0, 0.0)
    span = np.mod(regions.hi - regions.lo, out.length[regions.ring])
    s = regions.lo + rng.uniform(0, 1, (k, len(span))) * span
    corners = regions.lo + np.array([[0.0] * len(span), list(span)])
    s = np.concatenate([s, corners])
    return boundary_point(shape, np.broadcast_to(regions.ring, s.shape), s)


@pytest.mark.parametrize(
    ("name", "m"),
    [("l-shape.wkt", 3), ("hexagon.geojson", 3), ("gear.svg", 3), ("star.wkt", 3),
     ("ellipse.geojson", 2), ("star.wkt", 4)],
)  # fmt: skip
def test_certified_regions_never_hold_a_sampled_failure(name, m):
    """Dense sampling inside every certified box finds only force-closure grasps."""
    rng = np.random.default_rng(hash(name) % 2**32)
    res = pg.plan(bundled(name), fingers=m, count=40, top=6)
    shape = res.shape
    grown = 0
    for g in res.grasps.points:
        r = contact_regions(shape, g, 0.5)
        assert r.force_closure
        pts, nrm = _samples(shape, r, 2000, rng)
        assert force_closure(pts, nrm, 0.5).all()
        grown += r.radius > 0
    assert grown == len(res.grasps)


def test_min_epsilon_is_kept_everywhere():
    rng = np.random.default_rng(1)
    res = pg.plan(bundled("star.wkt"), fingers=3, count=40, top=3)
    shape = res.shape
    for g, e in zip(res.grasps.points, res.grasps.epsilon, strict=True):
        floor = 0.5 * e
        r = contact_regions(shape, g, 0.5, min_epsilon=floor)
        pts, nrm = _samples(shape, r, 1000, rng)
        eps = epsilon(pts, nrm, 0.5, center=shape.centroid, torque_scale=shape.radius)
        assert (eps >= floor * (1 - 1e-9)).all()
        wider = contact_regions(shape, g, 0.5)
        assert wider.radius >= r.radius  # asking for less margin never shrinks the region


def wavy_star():
    """A flattened curve r = 1 + 0.35 cos(5 theta): 240 short edges, no real corner."""
    th = np.linspace(0, 2 * np.pi, 241)[:-1]
    r = 1 + 0.35 * np.cos(5 * th)
    return pg.load(np.stack([r * np.cos(th), r * np.sin(th)], 1).tolist())


def test_the_two_corner_certificate_needs_the_vertex_cuts():
    """Across vertices, two corners can pass while the box holds a failure; the cut boxes
    never let such a box through."""
    rng = np.random.default_rng(7)
    shape = wavy_star()
    c = pg.sample_contacts(shape, count=60)
    naive_passed = found = 0
    for _ in range(300):
        idx = np.sort(rng.choice(len(c), 3, replace=False))
        if not force_closure(c.points[idx], c.normals[idx], 0.5):
            continue
        r = rng.uniform(0.05, 0.4)
        lo, hi = c.s[idx] - r, c.s[idx] + r
        ring = c.ring[idx]
        corners = [boundary_point(shape, ring, x) for x in (lo, hi)]
        if not all(force_closure(p, n, 0.5) for p, n in corners):
            continue
        naive_passed += 1
        s = lo + rng.uniform(0, 1, (400, 3)) * (hi - lo)
        pts, nrm = boundary_point(shape, np.broadcast_to(ring, s.shape), s)
        if not force_closure(pts, nrm, 0.5).all():
            found += 1
            reg = contact_regions(shape, c.points[idx], 0.5, symmetric=True)
            assert reg.radius < r  # the certificate refuses that box
    assert found > 0.1 * naive_passed > 0


@pytest.mark.parametrize(*SHARES)
def test_regions_on_a_flattened_curve_hold_under_sampling(share):
    # the first 12 force-closure draws: 4 of them (a fixed-seed sample) by default, 8 if slow
    rng = np.random.default_rng(3)
    shape = wavy_star()
    c = pg.sample_contacts(shape, count=60)
    grasps = []
    for _ in range(200):
        idx = np.sort(rng.choice(len(c), 3, replace=False))
        if force_closure(c.points[idx], c.normals[idx], 0.5):
            grasps.append(idx)
            if len(grasps) == 12:
                break
    assert len(grasps) == 12
    for k, idx in share_of(list(enumerate(grasps)), share, 4, seed=12):
        reg = contact_regions(shape, c.points[idx], 0.5)
        pts, nrm = _samples(shape, reg, 1500, np.random.default_rng([3, k]))
        assert force_closure(pts, nrm, 0.5).all()


def test_bad_points_and_not_force_closure():
    with pytest.raises(InputError, match=r"points\[1\]: .* from the outline"):
        contact_regions(SQUARE, [[0, -1], [0, 0.5]], 0.5)
    with pytest.raises(InputError, match="mu"):
        contact_regions(SQUARE, [[0, -1], [0, 1]], -1)
    with pytest.raises(InputError, match="min_epsilon"):
        contact_regions(SQUARE, [[0, -1], [0, 1]], 0.5, min_epsilon=-1)
    r = contact_regions(SQUARE, [[0, -1], [1, 0]], 0.5)  # adjacent edges: needs mu > 1
    assert not r.force_closure and r.radius == 0 and np.isnan(r.lo).all()
    assert r.to_json() == [None, None]


def test_boundary_position_round_trip():
    shape = pg.load(bundled("gear.svg"))
    c = pg.sample_contacts(shape, count=50)
    ring, s = boundary_position(shape, c.points)
    assert (ring == c.ring).all()
    np.testing.assert_allclose(s, c.s, atol=1e-9 * shape.size)
    p, n = boundary_point(shape, ring, s)
    np.testing.assert_allclose(p, c.points, atol=1e-9 * shape.size)
    np.testing.assert_allclose(n, c.normals, atol=1e-9)


def test_plan_regions_records_and_rank_by_tolerance(capsys):
    res = pg.plan(bundled("l-shape.wkt"), fingers=3, count=40, top=5, regions=True)
    g = res.grasps
    assert g.regions.shape == (5, 3, 2) and (g.tolerance > 0).all()
    rec = res.to_json()["grasps"][0]
    assert len(rec["regions"]) == 3 and rec["tolerance"] == float(g.tolerance[0])
    back = pg.Plan.from_json(json.dumps(res.to_json()))
    np.testing.assert_array_equal(back.grasps.regions, g.regions)
    by_tol = pg.plan(bundled("l-shape.wkt"), fingers=3, count=40, top=5, rank_by="tolerance",
                     regions=True)  # fmt: skip
    t = by_tol.grasps.tolerance
    assert (np.diff(t) <= 1e-12).all()  # best tolerance first
    assert t[0] >= g.tolerance.max() - 1e-12
    assert run_cli(["plan", bundled("l-shape.wkt"), "--count", "30", "--regions", "--top", "2",
                    "--json", "-"]) == 0  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert "regions" in out["grasps"][0] and "tolerance" in out["grasps"][0]
    with pytest.raises(InputError, match="needs a shape"):
        pg.plan(res.contacts, fingers=3, rank_by="tolerance")


# ------------------------------------------------------------------ probability of closure


def test_friction_only_probability_matches_the_closed_form():
    from planargrasp.closure import min_friction
    from planargrasp.robust import closure_probability, friction_probability

    res = pg.plan(bundled("star.wkt"), fingers=3, count=40, top=5)
    g = res.grasps
    mu, sigma = 0.3, 0.15
    exact = friction_probability(min_friction(g.points, g.normals), mu, sigma)
    given = closure_probability(res.shape, g.points, mu, mu_sigma=sigma)
    np.testing.assert_allclose(given.value, exact, rtol=1e-12)  # the closed form, no sampling
    assert (given.samples == 0).all() and given.model["exact"]
    # sampling the same model agrees (a tiny slip forces the Monte Carlo path)
    prob = closure_probability(res.shape, g.points, mu, mu_sigma=sigma, slip_sigma=1e-12,
                               samples=20_000, rng=1)  # fmt: skip
    assert ((prob.low <= exact) & (exact <= prob.high)).all(), (prob.value, exact)
    # uniform friction: 1 - F(min_friction) for the truncated uniform law
    prob_u = closure_probability(res.shape, g.points, mu, mu_sigma=sigma, mu_dist="uniform",
                                 slip_sigma=1e-12, samples=20_000, rng=2)  # fmt: skip
    half = sigma * np.sqrt(3)
    lo, hi = max(0.0, mu - half), mu + half
    want = np.clip((hi - min_friction(g.points, g.normals)) / (hi - lo), 0, 1)
    assert ((prob_u.low <= want) & (want <= prob_u.high)).all()
    exact_u = closure_probability(res.shape, g.points, mu, mu_sigma=sigma, mu_dist="uniform")
    np.testing.assert_allclose(exact_u.value, want, rtol=1e-12)


def test_slip_probability_is_bounded_below_by_the_regions():
    from planargrasp.robust import closure_probability, slip_lower_bound

    shape = pg.load(bundled("l-shape.wkt"))
    res = pg.plan(shape, fingers=3, count=40, top=4)
    for gp in res.grasps.points:
        reg = contact_regions(shape, gp, 0.5)
        ring, s0 = boundary_position(shape, gp)
        for slip in (0.5, 2.0, 8.0):
            p, lo, hi = closure_probability(shape, gp, 0.5, slip_sigma=slip, samples=4000, rng=3)
            bound = slip_lower_bound(reg, s0, slip, res.contacts.ring_length)
            assert bound <= hi + 1e-12  # certified: never above the interval
            assert 0 <= lo <= p <= hi <= 1


def test_probability_facts_and_bad_input():
    from planargrasp.robust import closure_probability

    g = [[0, -1], [0, 1]]
    p, lo, hi = closure_probability(SQUARE, g, 0.5, samples=50, rng=0)  # no noise: exact
    assert p == lo == hi == 1.0
    adj = [[0, -1], [1, 0]]  # adjacent mid-edges: closed iff mu > 1
    assert closure_probability(SQUARE, adj, 0.5, samples=50, rng=0).value[0] == 0.0
    assert closure_probability(SQUARE, adj, 1.0).value[0] == 0.0  # marginal at mu = 1
    assert closure_probability(SQUARE, adj, 1.0 + 1e-9).value[0] == 1.0
    # adaptive: stops once the interval is narrow enough
    prob = closure_probability(SQUARE, g, 0.5, slip_sigma=0.4, normal_sigma=5.0, samples=100_000,
                               width=0.05, rng=4)  # fmt: skip
    assert prob.samples[0] < 100_000 and prob.high[0] - prob.low[0] <= 0.05
    for kw, word in [({"slip_sigma": -1}, "slip_sigma"), ({"normal_sigma": np.nan}, "normal_sigma"),
                     ({"mu_sigma": -0.1}, "mu_sigma"), ({"samples": 0}, "samples"),
                     ({"mu_dist": "beta"}, "mu_dist"), ({"width": 0}, "width")]:  # fmt: skip
        with pytest.raises(InputError, match=word):
            closure_probability(SQUARE, g, 0.5, **kw)
    with pytest.raises(InputError, match=r"points\[0\]"):
        closure_probability(SQUARE, [[0, 0], [0, 1]], 0.5)


def test_plan_pfc_fields_ranking_and_cli(capsys):
    kw = {"fingers": 3, "count": 40, "top": 5, "pfc": 1000, "slip_sigma": 1.0,
          "normal_sigma": 3.0, "mu_sigma": 0.1}  # fmt: skip
    res = pg.plan(bundled("l-shape.wkt"), **kw)
    g = res.grasps
    assert g.pfc.shape == (5,)
    assert (g.pfc_ci[:, 0] <= g.pfc).all() and (g.pfc <= g.pfc_ci[:, 1]).all()
    rec = res.to_json()["grasps"][0]["pfc"]
    assert rec["samples"] == 1000 and rec["model"]["seed"] == 0
    assert rec["model"]["slip_sigma"] == 1.0
    again = pg.plan(bundled("l-shape.wkt"), **kw)
    np.testing.assert_array_equal(again.grasps.pfc, g.pfc)  # seeded: reproducible
    ranked = pg.plan(bundled("l-shape.wkt"), **kw, rank_by="pfc")
    assert (np.diff(ranked.grasps.pfc) <= 0).all()  # best probability first
    assert ranked.grasps.pfc[0] >= g.pfc.max()
    back = pg.Plan.from_json(json.dumps(res.to_json()))
    np.testing.assert_array_equal(back.grasps.pfc, g.pfc)
    with pytest.raises(InputError, match="rank_by: 'pfc' needs pfc"):
        pg.plan(bundled("l-shape.wkt"), rank_by="pfc")
    with pytest.raises(InputError, match="slip_sigma"):
        pg.PlanParams(pfc=10, slip_sigma=-1)
    assert run_cli(["plan", bundled("l-shape.wkt"), "--count", "30", "--pfc", "500",
                    "--slip-sigma", "0.5", "--top", "2", "--json", "-"]) == 0  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert out["grasps"][0]["pfc"]["samples"] == 500


def test_pose_error_moves_the_contacts_along_the_finger_lines():
    from planargrasp.robust import closure_probability

    g = [[0, -1], [0, 1]]  # antipodal mid-edges of [-1, 1]^2, mu = 0.5
    none = closure_probability(SQUARE, g, 0.5, samples=500, rng=0, slip_sigma=1e-12)
    zero = closure_probability(SQUARE, g, 0.5, samples=500, rng=0, slip_sigma=1e-12,
                               pose_sigma=(0, 0, 0))  # fmt: skip
    assert none.value[0] == zero.value[0] == 1.0
    # a shift along the fingers' line changes nothing; a rotation tilts the contact normals
    along = closure_probability(SQUARE, g, 0.5, samples=2000, rng=1, pose_sigma=(0, 0.3, 0))
    assert along.value[0] == 1.0
    tilt = closure_probability(SQUARE, g, 0.5, samples=2000, rng=1, pose_sigma=(0, 0, 40))
    # closed iff the rotation, modulo the square's quarter turns, stays below the friction
    # angle atan(0.5) = 26.57 deg: the fingers then meet two opposite sides tilted by it
    from scipy.special import ndtr

    a = np.degrees(np.arctan(0.5))
    want = sum(ndtr((90 * q + a) / 40) - ndtr((90 * q - a) / 40) for q in range(-4, 5))
    assert tilt.low[0] <= want <= tilt.high[0], (tilt.value, want)
    # a shift far sideways leaves the fingers nothing to touch
    away = closure_probability(SQUARE, g, 0.5, samples=500, rng=2, pose_sigma=(50, 0, 0))
    assert away.value[0] < 0.1
    with pytest.raises(InputError, match="pose"):
        closure_probability(SQUARE, g, 0.5, pose_sigma=(1, 2))
    with pytest.raises(InputError, match="pose"):
        closure_probability(SQUARE, g, 0.5, pose_sigma=(1, -2, 0))
    res = pg.plan(SQUARE, fingers=2, count=8, top=1, corner_clearance=0, pfc=500,
                  pose_sigma=(0.0, 0.0, 40.0))  # fmt: skip
    assert res.to_json()["grasps"][0]["pfc"]["model"]["pose_sigma"] == [0.0, 0.0, 40.0]
    with pytest.raises(InputError, match="pose_sigma"):
        pg.PlanParams(pose_sigma=(1.0, -1.0, 0.0))


def test_the_noise_model_has_one_vocabulary_and_the_old_names_warn():
    from planargrasp.robust import closure_probability

    g = [[0, -1], [0, 1]]
    new = closure_probability(SQUARE, g, 0.5, slip_sigma=0.3, normal_sigma=2.0, samples=500)
    with pytest.warns(DeprecationWarning, match="slip_sigma"):
        old = closure_probability(SQUARE, g, 0.5, slip=0.3, normal_sigma=2.0, samples=500)
    assert old.value[0] == new.value[0] and old.model == new.model
    assert set(new.model) == {"slip_sigma", "normal_sigma", "mu", "mu_sigma", "mu_dist",
                              "pose_sigma"}  # fmt: skip
    plan = pg.plan(SQUARE, fingers=2, mu=0.5, count=8, top=1, pfc=200, slip_sigma=0.3)
    model = plan.to_json()["grasps"][0]["pfc"]["model"]
    assert {k: model[k] for k in new.model} == {**new.model, "normal_sigma": 0.0}
    with pytest.raises(InputError, match="slip and slip_sigma"):
        closure_probability(SQUARE, g, 0.5, slip=0.3, slip_sigma=0.3)
    with pytest.raises(InputError, match="spin: unknown option"):
        closure_probability(SQUARE, g, 0.5, spin=1)


@pytest.mark.parametrize("pose", [(0.5, 0.5, 1.0), (3.0, 3.0, 10.0), (0.0, 0.0, 20.0)])
def test_pose_error_ray_casts_are_the_scan_of_every_edge(pose, monkeypatch):
    """The bundled casts (near edges, then the bundle's box) find each ray's first entering
    edge exactly as a scan of every edge of the flange does, bit for bit."""
    from planargrasp.robust import _probability as module
    from planargrasp.robust._outline import Outline

    shape = pg.load(bundled("flange.dxf"))
    points = pg.plan(shape, fingers=3, mu=0.5, count=32, top=6).grasps.points
    outline = Outline(shape, 180.0, 0.0)
    fast = module._pose_contacts(shape, outline, points, pose, 200, np.random.default_rng(3))

    def scan(outline, o, d, points, size):
        edges = module._edges(outline)
        t, j, u = module._cast(edges, o.reshape(-1, 2), d.reshape(-1, 2), np.arange(len(edges[0])))
        arc = edges[4][j] + np.clip(u, 0, 1) * edges[5][j]
        return t.reshape(o.shape[:3]), edges[3][j].reshape(o.shape[:3]), arc.reshape(o.shape[:3])

    monkeypatch.setattr(module, "_ray_hits", scan)
    slow = module._pose_contacts(shape, outline, points, pose, 200, np.random.default_rng(3))
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_saturated_pfc_ranking_says_it_ranks_by_epsilon():
    """Every grasp scored at PFC 1.000: the plan says so, and the order is epsilon's."""
    shape = pg.load(bundled("square.geojson"))
    kw = {"fingers": 2, "count": 16, "top": 3, "pfc": 20, "slip_sigma": 1e-9}
    ranked = pg.plan(shape, rank_by="pfc", **kw)
    assert np.all(ranked.grasps.pfc == 1.0)
    note = next(n for n in ranked.stats.notes if n.startswith("pfc saturated"))
    assert "ranked by epsilon (the next criterion)" in note and "PFC 1.000" in note
    plain = pg.plan(shape, **kw)
    np.testing.assert_array_equal(ranked.grasps.epsilon, plain.grasps.epsilon)
    assert not any(n.startswith("pfc saturated") for n in plain.stats.notes)
    jaw = pg.plan(shape, fingers=2, gripper=pg.ParallelJaw(max_opening=60), top=3, pfc=20,
                  rank_by="pfc")  # fmt: skip
    assert any(n.startswith("pfc saturated") for n in jaw.stats.notes)


def test_the_saturation_note_counts_the_tied_best():
    from planargrasp._extras import saturation_note

    assert saturation_note([1.0, 0.9, 1.0], 2).startswith(
        "pfc saturated: the best 2 of the 3 grasps scored all have PFC 1.000")  # fmt: skip
    assert saturation_note([1.0, 0.9, 1.0], 3) is None
    assert saturation_note([0.5], 1) is None


def _full_pool_pfc_top(shape, p):
    """The PFC top as it was computed before: every grasp of the pool scored."""
    from planargrasp import _extras

    pool = pg.plan(shape, p.replace(rank_by="epsilon", pfc=None, slip_sigma=0.0,
                                    normal_sigma=0.0, top=max(4 * p.top, 40)))  # fmt: skip
    value = _extras.pfc(shape, p, pool.grasps.points).value
    order = pg.ranking.rank_order(pool.grasps.indices, {"pfc": value,
                                  "epsilon": pool.grasps.epsilon}, "pfc")  # fmt: skip
    return pool.grasps.points[order[: p.top]], len(pool.grasps)


@pytest.mark.parametrize(
    ("name", "noise"),
    [("square.geojson", {"slip_sigma": 1e-9}),  # saturated: every PFC 1
     ("square.geojson", {"normal_sigma": 15.0, "mu": 0.3}),  # none at 1
     ("l-shape.wkt", {"slip_sigma": 3.0, "mu": 0.3})],  # the best at 1, the next below
)  # fmt: skip
def test_pfc_ranking_scores_only_what_its_top_needs(monkeypatch, name, noise):
    """Scoring stops once the top cannot change (saturated), with the full pool's answer."""
    from planargrasp import _extras
    from planargrasp.robust import closure_probability

    shape = pg.load(bundled(name))
    p = pg.PlanParams(fingers=2, count=16, top=3, pfc=40, rank_by="pfc", **noise)
    want, pool = _full_pool_pfc_top(shape, p)
    calls = []

    def counted(*args, **kwargs):
        calls.append(1)
        return closure_probability(*args, **kwargs)

    monkeypatch.setattr("planargrasp.robust.closure_probability", counted)
    _extras._PFC_MEMO.clear()
    got = pg.plan(shape, p)
    np.testing.assert_array_equal(got.grasps.points, want)
    if np.all(got.grasps.pfc == 1.0):  # saturated: a batch of top, not the whole pool
        assert len(calls) < pool and any("of a pool of" in n for n in got.stats.notes)
    else:
        assert len(calls) <= pool


def test_scored_until_settled_stops_only_when_nothing_unscored_can_enter():
    from planargrasp.ranking import scored_until_settled

    eps = np.array([5.0, 4, 3, 3, 2, 1])
    ones = np.ones(6)
    assert scored_until_settled(lambda k: ones[k], eps, 2)[1] == 2
    # the 2nd value at the ceiling ties the next unscored epsilon: that one could still win
    assert scored_until_settled(lambda k: ones[k], eps, 3)[1] == 6
    below = np.array([0.9, 1.0, 0.8, 1.0, 1.0, 1.0])
    got, n = scored_until_settled(lambda k: below[k], eps, 2)
    assert n == 4 and np.isnan(got[n:]).all() and (got[:n] == below[:n]).all()
    assert scored_until_settled(lambda k: below[k], eps, 2, ceiling=2.0)[1] == 6
