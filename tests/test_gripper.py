"""Tests of planargrasp.grippers: fingertips, parallel jaws, their geometry, poses, bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from helpers import bundled, run_cli

import planargrasp as pg
from planargrasp.closure import force_closure
from planargrasp.contacts import corner_contacts
from planargrasp.errors import InputError
from planargrasp.grippers import (
    TOUCH_RTOL,
    Fingertips,
    ParallelJaw,
    body_clear,
    boundary_edges,
    gripper_from_json,
    jaw_candidates,
    jaw_polygons,
    load_gripper,
    spread_ok,
    tip_centers,
    touchable,
)

SLOT = shapely.Polygon([(0, 0), (10, 0), (10, 10), (6, 10), (6, 4), (4, 4), (4, 10), (0, 10)])


# ------------------------------------------------------------------ the model and its input


def test_fingertips_json_round_trip():
    g = Fingertips(2.5, min_spacing=8, max_span=60)
    assert gripper_from_json(g.to_json()) == g
    assert gripper_from_json(json.dumps(g.to_json())) == g
    assert gripper_from_json({"radius": 1.0}).max_span == math.inf
    assert Fingertips(3.0).spacing == 6.0 and Fingertips(1.0, min_spacing=5).spacing == 5.0


@pytest.mark.parametrize(
    ("data", "word"),
    [
        ({"radius": -1}, "gripper.radius"),
        ({"radius": float("nan")}, "gripper.radius"),
        ({"radius": float("inf")}, "gripper.radius"),
        ({"radius": "3"}, "gripper.radius"),
        ({"radius": True}, "gripper.radius"),
        ({"radius": 1, "min_spacing": -2}, "gripper.min_spacing"),
        ({"radius": 1, "max_span": 0}, "gripper.max_span"),
        ({"radius": 2, "max_span": 3}, "gripper.max_span"),  # below 2 r
        ({"radius": 1, "finger_width": 3}, "finger_width"),
        ({"min_spacing": 3}, "radius"),
        ({"type": "suction", "radius": 1}, "suction"),
        ({"type": "parallel_jaw", "max_opening": -80}, "gripper.max_opening"),
        ({"type": "parallel_jaw", "max_opening": 80, "min_opening": 90}, "gripper.min_opening"),
        ({"type": "parallel_jaw", "max_opening": 80, "pad_width": float("inf")}, "pad_width"),
        ({"type": "parallel_jaw", "max_opening": 80, "radius": 2}, "radius"),
        ({"type": "parallel_jaw", "pad_width": 2}, "max_opening"),
        ([1, 2], "JSON object"),
    ],
)
def test_bad_gripper_fields_are_named(data, word):
    with pytest.raises(InputError, match=word):
        gripper_from_json(data)


def test_gripper_file_errors_name_the_file(tmp_path):
    with pytest.raises(InputError, match="no such gripper file"):
        load_gripper(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{radius: 1}")
    with pytest.raises(InputError, match="bad.json: not valid JSON"):
        load_gripper(bad)
    good = tmp_path / "hand.json"
    good.write_text(json.dumps({"type": "fingertips", "radius": 2, "max_span": None}))
    assert load_gripper(good) == Fingertips(2.0)


def test_params_carry_the_gripper():
    p = pg.PlanParams(gripper=Fingertips(2.0, max_span=40), holes="exclude")
    assert pg.PlanParams.from_json(p.to_json()) == p
    assert p.key != pg.PlanParams(holes="exclude").key
    assert pg.PlanParams().key == pg.PlanParams(gripper=None).key  # no gripper: same search
    with pytest.raises(InputError, match="gripper: expected a planargrasp.Fingertips"):
        pg.PlanParams(gripper=3.0)
    with pytest.raises(InputError, match="holes"):
        pg.PlanParams(holes="outside")


# ------------------------------------------------------------------------------ geometry


def test_touchable_against_disk_polygons():
    """The disk test agrees with intersecting the (tolerance-shrunk) disk with the part."""
    shape = pg.load(bundled("gear.svg"))
    c = pg.sample_contacts(shape, count=300)
    tol = TOUCH_RTOL * shape.size
    for r in (0.5, 2.0, 3.0, 4.0):
        got = touchable(shape.geometry, c.points, c.normals, r, size=shape.size)
        centers = tip_centers(c.points, c.normals, r)
        disks = shapely.buffer(shapely.points(centers), r - tol, quad_segs=256)
        cut = shapely.area(shapely.intersection(disks, shape.geometry)) > 0
        d = shapely.distance(shapely.points(centers), shape.geometry)
        clear_of_edge = np.abs(d - (r - tol)) > 1e-3 * tol  # the polygons are not exact disks
        assert (got == ~cut)[clear_of_edge].all(), r
        assert clear_of_edge.mean() > 0.95
        assert 0 < got.sum() < len(c) or r < 1  # both kinds occur (a 0.5 fingertip fits all)


def test_fingertips_fit_holes_as_wide_as_they_are():
    """Flattened 7 mm holes take a 3 mm fingertip everywhere, a 3.6 mm one nowhere."""
    shape = pg.load(bundled("gear.svg"))
    c = pg.sample_contacts(shape, count=400)
    hole = np.isin(c.ring, [2, 3, 4, 5])  # the four 6.99 mm lightening holes
    for r, want in ((3.0, True), (3.6, False)):
        ok = touchable(shape.geometry, c.points, c.normals, r, size=shape.size)
        assert (ok[hole] == want).all(), r


def test_narrow_slot_and_tight_concave_corners_drop_out():
    p = np.array([[5, 4], [5, 0], [4, 7], [4.5, 4], [1, 0]], float)  # slot bottom, outer side
    n = np.array([[0, -1], [0, 1], [-1, 0], [0, -1], [0, 1]], float)  # inward: into material
    # slot width 2: a fingertip of radius 1.5 fits nowhere inside, radius 0.9 does
    assert touchable(SLOT, p, n, 1.5, size=15).tolist() == [False, True, False, False, True]
    assert touchable(SLOT, p, n, 0.9, size=15).tolist() == [True, True, True, False, True]


def test_body_capsule_blocks_what_the_segment_lets_through():
    # a contact at the bottom of the slot, the finger coming straight down the slot
    p, n = np.array([[5.0, 4.0]]), np.array([[0.0, -1.0]])
    assert body_clear(SLOT, p, n, 0.9, 20.0, size=15).tolist() == [True]
    assert body_clear(SLOT, p, n, 1.1, 20.0, size=15).tolist() == [False]


def test_corner_contacts_sit_in_the_normal_cone():
    shape = pg.load(bundled("l-shape.wkt"))
    c = corner_contacts(shape)
    assert len(c) > 0
    r = 2.0
    ok = touchable(shape.geometry, c.points, c.normals, r, size=shape.size)
    assert ok.all()  # a fingertip rolling onto a convex corner touches only the corner
    d = shapely.distance(shapely.points(tip_centers(c.points, c.normals, r)), shape.geometry)
    np.testing.assert_allclose(d, r, rtol=1e-9)
    # no corner contact at the concave corner of the L
    reflex = [v for v in np.asarray(shape.geometry.exterior.coords)[:-1]
              if not any(np.allclose(v, q) for q in c.points)]  # fmt: skip
    assert len(reflex) >= 1


def test_spread_keeps_fingertips_apart_and_within_span():
    g = Fingertips(1.0, min_spacing=3.0, max_span=10.0)
    c = np.array([[[0, 0], [3, 0]], [[0, 0], [2.9, 0]], [[0, 0], [10, 0]], [[0, 0], [10.1, 0]]])
    assert spread_ok(c, g).tolist() == [True, False, True, False]


# ------------------------------------------------------------------------------ planning


@pytest.fixture(scope="module")
def gear_plan():
    return pg.plan(bundled("gear.svg"), fingers=3, top=5, gripper=Fingertips(4.0, max_span=70))


def test_plan_with_fingertips_gives_poses_and_respects_the_hand(gear_plan):
    res = gear_plan
    g, grip = res.grasps, res.params.gripper
    assert len(g) == 5 and g.tip_centers.shape == (5, 3, 2)
    np.testing.assert_allclose(g.tip_centers, g.points - 4.0 * g.normals)
    assert spread_ok(g.tip_centers, grip).all()
    shape = res.shape
    flat = g.tip_centers.reshape(-1, 2)
    d = shapely.distance(shapely.points(flat), shape.geometry)
    assert (d >= 4.0 - 1e-6).all()  # no fingertip cuts the part (so none in a 7 mm hole)
    assert res.usable is not None and (~res.usable).sum() > 0
    assert set(g.indices.ravel()) <= set(np.flatnonzero(res.usable))
    assert any("fingertip radius 4" in note for note in res.stats.notes)
    assert res.stats.gripper_out > 0


def test_plan_record_round_trip_keeps_the_pose(gear_plan):
    rec = gear_plan.to_json()
    assert rec["params"]["gripper"] == {"type": "fingertips", "radius": 4.0,
                                        "min_spacing": 0.0, "max_span": 70.0}  # fmt: skip
    assert rec["grasps"][0]["fingertips"] == gear_plan.grasps.tip_centers[0].tolist()
    back = pg.Plan.from_json(json.dumps(rec))
    np.testing.assert_array_equal(back.grasps.tip_centers, gear_plan.grasps.tip_centers)
    np.testing.assert_array_equal(back.usable, gear_plan.usable)
    assert back.params == gear_plan.params


def test_without_a_gripper_nothing_changes():
    a = pg.plan(bundled("l-shape.wkt"), fingers=3, top=3)
    assert a.grasps.tip_centers is None and a.usable is None
    assert "fingertips" not in a.to_json()["grasps"][0]


def test_holes_excluded():
    res = pg.plan(bundled("plate-with-hole.wkt"), fingers=3, top=10, holes="exclude")
    assert (res.contacts.ring[res.grasps.indices] == 0).all()
    assert (res.contacts.ring[~res.usable] != 0).all()
    assert any("lie on holes" in n for n in res.stats.notes)
    with pytest.raises(InputError, match="holes: needs a shape"):
        pg.plan(res.contacts, holes="exclude")
    with pytest.raises(InputError, match="gripper: needs a shape"):
        pg.plan(res.contacts, gripper=Fingertips(1.0))


def test_a_fingertip_too_big_for_the_part_leaves_no_grasp_and_says_why():
    res = pg.plan(bundled("l-shape.wkt"), fingers=2, gripper=Fingertips(1.0, max_span=2.5))
    assert len(res.grasps) == 0
    assert res.stats.notes


# ------------------------------------------------------------------------------ the CLI


def test_cli_fingertips_json_csv_and_errors(tmp_path, capsys):
    shape = bundled("gear.svg")
    assert run_cli(["plan", shape, "--finger-radius", "3", "--max-span", "60", "--top", "2",
                    "--json", "-"]) == 0  # fmt: skip
    rec = json.loads(capsys.readouterr().out)
    assert rec["params"]["gripper"]["radius"] == 3.0
    assert len(rec["grasps"][0]["fingertips"]) == 3
    assert run_cli(["plan", shape, "--finger-radius", "3", "--top", "2", "--csv", "-"]) == 0
    head = capsys.readouterr().out.splitlines()[0].split(",")
    assert "tipx0" in head and "tipy2" in head
    hand = tmp_path / "hand.json"
    hand.write_text(json.dumps({"type": "fingertips", "radius": 3, "max_span": 60}))
    assert run_cli(["plan", shape, "--gripper", hand, "--top", "2", "--json", "-"]) == 0
    assert json.loads(capsys.readouterr().out)["params"]["gripper"]["max_span"] == 60.0
    for argv, word in [
        (["--finger-radius", "-3"], "--finger-radius"),
        (["--max-span", "10"], "needs --finger-radius"),
        (["--gripper", hand, "--finger-radius", "2"], "not both"),
        (["--gripper", tmp_path / "missing.json"], "no such gripper file"),
    ]:
        assert run_cli(["plan", shape, *argv]) == 1  # a bad value, like every flag's (exit 1)
        err = capsys.readouterr().err
        assert word in err and len(err.strip().splitlines()) == 1, err
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"radius": 3, "pad": 1}))
    assert run_cli(["plan", shape, "--gripper", bad]) == 1
    assert "pad" in capsys.readouterr().err


def test_cli_exterior_only_and_help(capsys):
    assert run_cli(["plan", bundled("plate-with-hole.wkt"), "--exterior-only", "--json", "-"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["params"]["holes"] == "exclude"
    assert all(set(g["ring"]) == {0} for g in rec["grasps"])
    assert run_cli(["plan", "--help"]) == 0
    out = capsys.readouterr().out
    assert "--finger-radius" in out and "shape's units" in out and "--exterior-only" in out


# ------------------------------------------------------------------------------ parallel jaws


def rect(w, h):
    return pg.load([(0, 0), (w, 0), (w, h), (0, h)])


def test_jaw_json_and_params():
    j = ParallelJaw(80, min_opening=5, pad_width=10, finger_thickness=4)
    assert gripper_from_json(j.to_json()) == j
    assert gripper_from_json({"max_opening": 80}) == ParallelJaw(80)  # the type is implied
    p = pg.PlanParams(fingers=2, gripper=j)
    assert pg.PlanParams.from_json(p.to_json()) == p
    with pytest.raises(InputError, match="fingers: a parallel jaw grasps with 2 fingers"):
        pg.PlanParams(gripper=j)


def test_jaws_on_parallel_edges_never_beat_mu_and_wider_pads_never_lose():
    """Closing across the long sides of a 40 x 20 box, the pads centred: epsilon <= mu, and
    growing with the pad width (the contact segments only grow)."""
    shape = rect(40, 20)
    kw = {"center": shape.centroid, "torque_scale": shape.radius}
    for mu in (0.2, 0.5, 1.0, 3.0):
        eps = []
        for w in (0.0, 2.0, 6.0, 12.0, 30.0):
            c = jaw_candidates(shape, ParallelJaw(30, pad_width=w))
            at = np.flatnonzero(np.isclose(c.theta, np.pi / 2) & np.isclose(c.offset, -20.0))
            assert at.size >= 1  # (both long sides put a pad centred there)
            e = float(pg.epsilon(c.points[at[:1]], c.normals[at[:1]], mu, **kw)[0])
            assert e <= mu * (1 + 1e-12)  # force along the faces comes only from friction
            eps.append(e)
        assert all(b >= a * (1 - 1e-12) for a, b in zip(eps, eps[1:], strict=False)), eps
        assert eps[-1] > eps[0]
    # and over the whole search, no grasp on the two long sides beats mu either
    res = pg.plan(shape, fingers=2, mu=0.3, top=20, gripper=ParallelJaw(30, pad_width=8))
    flat = np.isclose(np.degrees(res.grasps.jaw_theta) % 180, 90)
    assert flat.any() and (res.grasps.epsilon[flat] <= 0.3 * (1 + 1e-12)).all()


def test_a_part_wider_than_the_opening_has_no_grasp_and_says_why():
    res = pg.plan(rect(40, 30), fingers=2, gripper=ParallelJaw(25, pad_width=5))
    assert len(res.grasps) == 0  # only corner pinches fit, and they need mu > 1
    assert any("needs an opening of 30 (closing at 90 deg)" in n for n in res.stats.notes)
    assert len(pg.plan(rect(40, 30), fingers=2, mu=1.2, gripper=ParallelJaw(25)).grasps)
    res = pg.plan(rect(40, 30), fingers=2, gripper=ParallelJaw(25, min_opening=24))
    assert any("narrowest width of the part found" in n or "needs an opening" in n
               for n in res.stats.notes)  # fmt: skip


def test_jaw_contacts_are_what_the_jaws_touch_and_the_sweep_is_clear():
    shape = pg.load(bundled("gear.svg"))
    jaw = ParallelJaw(80, pad_width=6, finger_thickness=3)
    res = pg.plan(shape, fingers=2, top=8, gripper=jaw)
    g = res.grasps
    assert len(g) == 8 and g.jaw_center.shape == (8, 2)
    assert (g.jaw_opening <= 80 + 1e-9).all()
    for k in range(len(g)):
        u = np.array([np.cos(g.jaw_theta[k]), np.sin(g.jaw_theta[k])])
        # the contact ends lie on the jaw faces, the faces opening apart, and on the outline
        a = (g.points[k, :2] - g.jaw_center[k]) @ u
        b = (g.points[k, 2:] - g.jaw_center[k]) @ u
        np.testing.assert_allclose(a, -g.jaw_opening[k] / 2, atol=1e-9 * shape.size)
        np.testing.assert_allclose(b, g.jaw_opening[k] / 2, atol=1e-9 * shape.size)
        d = shapely.distance(shapely.points(g.points[k]), shape.geometry.boundary)
        assert (d <= 1e-7 * shape.size).all()
        # dense check of the sweep: no point of the part strictly inside a swept jaw
        polys = jaw_polygons(jaw, g.jaw_center[k], g.jaw_theta[k], g.jaw_opening[k],
                             swept=True, size=shape.size)  # fmt: skip
        inner = shapely.buffer(shape.geometry, -1e-6 * shape.size)
        assert not shapely.intersects(polys, inner).any()
    # the exact verdicts, recomputed
    assert pg.force_closure(g.points, g.normals, res.params.mu).all()


def test_jaw_results_do_not_depend_on_the_grid_phase_at_flats():
    shape = rect(40, 20)
    jaw = ParallelJaw(30, pad_width=8)
    a = jaw_candidates(shape, jaw, theta_step=1.0)
    b = jaw_candidates(shape, jaw, theta_step=0.7)  # 90 degrees is not on this grid
    for c in (a, b):
        assert np.isclose(c.theta, np.pi / 2).any()  # the flats' normal is always tried
    ra = pg.plan(shape, fingers=2, top=1, gripper=jaw)
    assert np.isclose(np.degrees(ra.grasps.jaw_theta[0]) % 180, 90)


def test_jaw_plan_records_csv_and_cli(tmp_path, capsys):
    shape = bundled("flange.dxf")
    assert run_cli(["plan", shape, "--gripper", "jaw", "--max-opening", "80", "--pad-width",
                    "10", "--top", "2", "--json", "-"]) == 0  # fmt: skip
    rec = json.loads(capsys.readouterr().out)
    assert rec["params"]["fingers"] == 2
    assert rec["params"]["gripper"]["type"] == "parallel_jaw"
    jaw = rec["grasps"][0]["jaw"]
    assert set(jaw) == {"center", "theta_deg", "opening", "contacts"} and jaw["opening"] <= 80
    back = pg.Plan.from_json(rec)
    assert back.grasps.jaw_opening[0] == jaw["opening"]
    assert run_cli(["plan", shape, "--gripper", "jaw", "--max-opening", "80", "--csv", "-"]) == 0
    head = capsys.readouterr().out.splitlines()[0].split(",")
    assert head[-4:] == ["jaw_x", "jaw_y", "jaw_theta_deg", "jaw_opening"]
    assert "x3" in head and "ny3" in head  # both ends of both jaws' contacts
    for argv, word in [
        (["--gripper", "jaw"], "needs --max-opening"),
        (["--max-opening", "80"], "need --gripper jaw"),
        (["--gripper", "jaw", "--max-opening", "80", "--min-opening", "90"], "--min-opening"),
        (["--gripper", "jaw", "--max-opening", "-1"], "--max-opening"),
        (["--gripper", "jaw", "--max-opening", "80", "--finger-radius", "2"], "do not apply"),
        (["--gripper", "jaw", "--max-opening", "80", "--fingers", "3"], "2 fingers"),
    ]:
        assert run_cli(["plan", shape, *argv]) == 1
        err = capsys.readouterr().err
        assert word in err and len(err.strip().splitlines()) == 1, err
    out = tmp_path / "jaw.png"
    assert run_cli(["plan", shape, "--gripper", "jaw", "--max-opening", "80", "--plot", out]) == 0
    assert out.stat().st_size > 10_000


def test_jaw_results_do_not_depend_on_where_the_outline_starts():
    """The same outline listed from another vertex (and reversed) gives the same grasps."""
    xy = np.asarray(pg.load(bundled("l-shape.wkt")).geometry.exterior.coords)[:-1]
    jaw = ParallelJaw(80, pad_width=6)
    ref = pg.plan(pg.load(xy.tolist()), fingers=2, top=5, gripper=jaw)
    for order in (np.roll(xy, 3, axis=0), xy[::-1]):
        got = pg.plan(pg.load(order.tolist()), fingers=2, top=5, gripper=jaw)
        np.testing.assert_allclose(got.grasps.epsilon, ref.grasps.epsilon, rtol=1e-12)
        np.testing.assert_allclose(got.grasps.jaw_theta, ref.grasps.jaw_theta, atol=1e-12)
        np.testing.assert_allclose(got.grasps.jaw_center, ref.grasps.jaw_center, atol=1e-9)


def region_samples(res, k, count, rng):
    """Placements drawn uniformly inside grasp ``k``'s certified regions: ``(count, m, 2)``
    points and normals; a fingertip rolled onto a corner (an empty interval) keeps its own."""
    from planargrasp.robust import Outline, boundary_point

    lo, hi = res.grasps.regions[k].T
    ring = res.contacts.ring[res.grasps.indices[k]]
    span = np.mod(hi - lo, Outline(res.shape, 180.0, 0.0).length[ring])
    s = lo + rng.uniform(0, 1, (count, len(lo))) * span
    p, n = boundary_point(res.shape, np.broadcast_to(ring, s.shape), s)
    rolled = lo == hi
    p[:, rolled] = res.grasps.points[k, rolled]
    n[:, rolled] = res.grasps.normals[k, rolled]
    return p, n


def test_regions_stay_where_the_fingertip_can_touch():
    from planargrasp.grippers import free_arcs
    from planargrasp.robust import boundary_point

    shape = pg.load(bundled("gear.svg"))
    r = 3.0
    arcs = free_arcs(shape, r)
    # every sampled point of every free arc is touchable (the Lipschitz certificate)
    rng = np.random.default_rng(0)
    for ring, a in enumerate(arcs):
        s = a[:, 0] + rng.uniform(0, 1, (200, len(a))) * (a[:, 1] - a[:, 0])
        p, n = boundary_point(shape, np.full(s.shape, ring), s)
        assert touchable(shape.geometry, p.reshape(-1, 2), n.reshape(-1, 2), r,
                         size=shape.size).all()  # fmt: skip
    res = pg.plan(shape, fingers=3, top=6, gripper=Fingertips(r), regions=True)
    for k in range(len(res.grasps)):
        p, n = region_samples(res, k, 1000, rng)
        assert touchable(shape.geometry, p.reshape(-1, 2), n.reshape(-1, 2), r,
                         size=shape.size).all()  # fmt: skip
        assert force_closure(p, n, res.params.mu).all()


def test_regions_with_check_access_keep_the_finger_body_clear():
    shape = pg.load(bundled("gear.svg"))
    res = pg.plan(shape, fingers=3, top=4, gripper=Fingertips(2.0), check_access=True,
                  regions=True)  # fmt: skip
    length = 0.1 * shape.size
    rng = np.random.default_rng(5)
    for k in range(len(res.grasps)):
        p, n = region_samples(res, k, 500, rng)
        assert body_clear(shape.geometry, p.reshape(-1, 2), n.reshape(-1, 2), 2.0, length,
                          size=shape.size).all()  # fmt: skip


# one value per option that a parallel jaw does not use (each set, so each must be refused)
JAW_UNUSED = {
    "count": 20, "spacing": 3.0, "corner_angle": 30.0, "corner_clearance": 0.5,
    "min_separation": 1.0, "diversity": 1.0, "plane_diversity": 0.1,
    "refine": True, "holes": "exclude",
    "check_access": True, "approach_length": 5.0, "budget": 100,
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(JAW_UNUSED))
def test_an_option_a_jaw_does_not_use_is_refused_by_name(name):
    jaw = ParallelJaw(max_opening=80.0)
    with pytest.raises(InputError, match=rf"^{name}: does not apply to a parallel jaw"):
        pg.plan(bundled("square.geojson"), gripper=jaw, fingers=2,
                         **{name: JAW_UNUSED[name]})  # fmt: skip


@pytest.mark.parametrize("name", sorted(JAW_UNUSED))
def test_the_same_options_are_not_refused_for_point_fingers(name):
    if name in ("count", "spacing"):
        options = {name: JAW_UNUSED[name]}
    else:
        options = {"count": 12, name: JAW_UNUSED[name]}
    if name == "rank_by":
        options["regions"] = False
    if name == "budget":
        options["budget"] = 50
    params = pg.PlanParams(fingers=2, **options)
    params.refuse_inapplicable()  # raises if the option were refused for point fingers


def test_the_noise_of_pfc_without_pfc_is_refused():
    for name, value in (("slip_sigma", 0.5), ("normal_sigma", 2.0), ("pose_sigma", (1, 1, 1))):
        with pytest.raises(InputError, match=rf"^{name}: applies only with pfc=SAMPLES"):
            pg.plan(bundled("square.geojson"), count=12, **{name: value})
    assert run_cli(["plan", bundled("square.geojson"), "--count", 12, "--slip-sigma", 0.5]) == 1


def _ways(shape, plan):
    """The features (real corners, runs between them) each jaw grasp pushes on, jaws unordered."""
    from planargrasp.grippers._jaw_plan import contact_features

    g = plan.grasps
    feat = contact_features(shape, g.points, g.normals, plan.contacts.edge[g.indices], 15.0)
    return [tuple(sorted((frozenset(f[:2]), frozenset(f[2:])), key=sorted)) for f in feat.tolist()]


def test_contact_features_are_real_corners_faces_or_curves():
    from planargrasp.grippers._jaw_plan import contact_features

    square = pg.load(bundled("square.geojson"))
    start, end, n = boundary_edges(square)[:3]  # the edges as the jaw sees them
    mid, prev = (start + end) / 2, np.roll(np.arange(4), 1)
    bisector = (n + n[prev]) / np.linalg.norm(n + n[prev], axis=1)[:, None]
    # a pad touching a corner (as the start of its edge or the end of the one before) with a
    # normal between the faces': the corner itself
    f = contact_features(square, np.vstack([start, start]), np.vstack([bisector, bisector]),
                         np.r_[np.arange(4), prev], 15.0)  # fmt: skip
    assert f.tolist() == [0, 1, 2, 3] * 2
    faces = contact_features(square, mid, n, np.arange(4), 15.0)
    assert len(set(faces.tolist())) == 4 and faces.min() >= 4  # four faces
    # a pad flat on a face, slid to its end: that face, whichever edge the corner is given on
    assert (contact_features(square, start, n, prev, 15.0) == faces).all()
    assert (contact_features(square, start, n[prev], np.arange(4), 15.0) == faces[prev]).all()
    # a flattened disk has no corner and no flat: one curve, every vertex on it
    disk = pg.load(bundled("disk.wkt"))
    xy, _, dn = boundary_edges(disk)[:3]
    assert len(set(contact_features(disk, xy, dn, np.arange(len(xy)), 15.0).tolist())) == 1
    # a rounded rectangle: its flats and its fillets are distinct pieces, not one ring
    rounded = pg.load(shapely.box(0, 0, 100, 40).buffer(-5).buffer(5))
    rs, re_, rn = boundary_edges(rounded)[:3]
    pieces = contact_features(rounded, (rs + re_) / 2, rn, np.arange(len(rs)), 15.0)
    assert len(set(pieces.tolist())) == 8  # four faces, four fillets
    # a pad turned a degree on a face's end, where a fillet begins: the face, not the fillet
    length = np.hypot(*(re_ - rs).T)
    k = int(np.argmax(length))  # a face
    after = (k + 1) % len(rs)  # the fillet's first edge starts where the face ends
    assert np.allclose(rs[after], re_[k]) and length[after] < 0.02 * rounded.size
    turn = np.radians(1.0)
    tilted = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]]) @ rn[k]
    got = contact_features(rounded, re_[k][None], tilted[None], np.array([after]), 15.0)
    assert got[0] == pieces[k] != pieces[after]


def test_the_top_jaw_grasps_are_different_ways_to_hold_the_part():
    plate = pg.load(bundled("plate-with-hole.wkt"))
    jaw = ParallelJaw(max_opening=80, pad_width=10)
    top = pg.plan(plate, gripper=jaw, fingers=2, top=5)
    ways = _ways(plate, top)
    assert len(top.grasps) == 5 and len(set(ways)) == 5
    every = pg.plan(plate, gripper=jaw, fingers=2, top=5, all_placements=True)
    assert len(set(_ways(plate, every))) < 5  # the same pads slid along the same faces
    # the distinct plan's best is the best placement of all
    assert top.grasps.epsilon[0] == every.grasps.epsilon[0]
    assert (np.diff(pg.ranking.tie_key(top.grasps.epsilon)) <= 0).all()  # ranked by the margin
    with pytest.raises(InputError, match="all_placements: applies only to a parallel jaw"):
        pg.plan(plate, fingers=2, count=12, all_placements=True)


def test_drop_symmetric_leaves_out_a_jaw_grasp_that_is_an_image_of_a_better_one():
    from planargrasp.shape import symmetries

    gear = pg.load(bundled("gear.svg"))
    turns = symmetries(gear)
    assert len(turns)  # the gear's quarter turns
    jaw = ParallelJaw(max_opening=80)
    every = pg.plan(gear, gripper=jaw, fingers=2, top=5)
    kept = pg.plan(gear, gripper=jaw, fingers=2, top=5, drop_symmetric=True)

    def images_of_earlier(g):
        out = []
        for k in range(1, len(g)):
            for j in range(k):
                img = np.einsum("sij,mj->smi", turns[:, :, :2], g.points[j]) + turns[:, None, :, 2]
                d = np.linalg.norm(g.points[k][None, :, None] - img[:, None], axis=-1)
                if (np.maximum(d.min(2).max(1), d.min(1).max(1)) <= 0.01 * gear.size).any():
                    out.append(k)
        return out

    assert images_of_earlier(every.grasps)  # without it: the best grasp turned a quarter
    assert not images_of_earlier(kept.grasps)
    assert kept.grasps.epsilon[0] == every.grasps.epsilon[0]


def test_a_jaw_turned_on_the_same_faces_is_the_same_grasp():
    # a 100 x 40 plate and a jaw that opens 80: it can only close across the width; turning
    # the jaw a degree keeps it on the same two faces (inside the friction cone), which is
    # the same grasp, not five
    plate = pg.load(shapely.Polygon([(0, 0), (100, 0), (100, 40), (0, 40)]))
    jaw = ParallelJaw(max_opening=80)
    top = pg.plan(plate, gripper=jaw, fingers=2, top=5)
    assert len(top.grasps) == 1 and np.isclose(top.grasps.jaw_theta[0], np.pi / 2)
    assert any("are all one way to hold the part" in n for n in top.stats.notes)
    every = pg.plan(plate, gripper=jaw, fingers=2, top=40, all_placements=True)
    assert len(every.grasps) == 40 and len(set(_ways(plate, every))) == 1
    assert len(np.unique(np.round(np.degrees(every.grasps.jaw_theta)))) > 1  # turned copies
    assert len(np.unique(np.round(every.grasps.jaw_center, 6), axis=0)) > 1  # slid copies
    # a disk: every diameter is the same way to hold it
    disk = pg.load(bundled("disk.wkt"))
    one = pg.plan(disk, gripper=ParallelJaw(max_opening=80), fingers=2, top=5)
    assert len(one.grasps) == 1


# ------------------------------------------- jaws coming down into notches, slots and holes

#: A U: a 60 x 30 base and two 12 wide legs 40 long, 36 apart (wider than the jaw opens).
U_SHAPE = [(0, 0), (60, 0), (60, 70), (48, 70), (48, 30), (12, 30), (12, 70), (0, 70)]
#: The same with the legs 6 apart: a jaw 25 open with 4 thick fingers cannot come down there.
U_NARROW = [(0, 0), (30, 0), (30, 70), (18, 70), (18, 30), (12, 30), (12, 70), (0, 70)]
SLOT_PLATE = "POLYGON ((0 0, 80 0, 80 50, 0 50, 0 0), (20 21, 60 21, 60 29, 20 29, 20 21))"


def descent_footprints(jaw, center, theta, opening):
    """The region each jaw covers from where it comes down to the contact, built here
    independently: external jaws come down ``max_opening`` apart about the centre (fingers
    ``finger_thickness`` behind the faces), internal ones closed, backs together."""
    u = np.stack([np.cos(theta), np.sin(theta)], -1)
    v = np.stack([-u[:, 1], u[:, 0]], -1)
    half = np.maximum(jaw.pad_width, 1e-6) / 2
    h, f = opening / 2, jaw.finger_thickness
    if jaw.internal:
        d = max(jaw.min_opening, 2 * f) / 2
        spans = [(-h, -d + f), (d - f, h)]
    else:
        spans = [(-jaw.max_opening / 2 - f, -h), (h, jaw.max_opening / 2 + f)]
    out = []
    for lo, hi in spans:
        a = center + lo[..., None] * u if np.ndim(lo) else center + lo * u
        b = center + hi[..., None] * u if np.ndim(hi) else center + hi * u
        ring = np.stack([a + half * v, b + half * v, b - half * v, a - half * v, a + half * v], 1)
        out.append(shapely.polygons(ring))
    return out


def assert_descents_clear(shape, jaw, center, theta, opening):
    for polys in descent_footprints(jaw, np.asarray(center), np.asarray(theta),
                                    np.asarray(opening)):  # fmt: skip
        cut = shapely.area(shapely.intersection(polys, shape.geometry))
        assert (cut <= 1e-7 * shape.size**2).all(), cut.max()


def test_a_u_shape_is_held_by_straddling_a_leg():
    """The legs are 36 apart, the jaw opens 25: closing on the outer extent, only corner
    pinches fit (the jaws' centre outside the part); coming down into the gap, a jaw holds a
    leg across its two long sides."""
    shape = pg.load(U_SHAPE)
    jaw = ParallelJaw(25, pad_width=8, finger_thickness=4)
    res = pg.plan(shape, fingers=2, top=5, gripper=jaw)
    g = res.grasps
    assert len(g) and any(n.startswith("external grasps") for n in res.stats.notes)
    legs = [shapely.box(0, 30, 12, 70), shapely.box(48, 30, 60, 70)]
    c = shapely.Point(g.jaw_center[0])
    leg = next((b for b in legs if b.contains(c)), None)
    assert leg is not None, g.jaw_center[0]  # the best grasp's centre inside a leg
    x0, _, x1, _ = leg.bounds
    assert np.isclose(np.degrees(g.jaw_theta[0]) % 180, 0) and np.isclose(g.jaw_opening[0], 12)
    np.testing.assert_allclose(np.sort(g.points[0, [0, 2], 0]), [x0, x1])  # on both sides
    assert g.epsilon[0] > 0 and force_closure(g.points, g.normals, res.params.mu).all()
    # the outer extent alone: the same placements as the part's convex hull gives them
    hull = pg.load(list(shape.geometry.convex_hull.exterior.coords)[:-1])
    outer = pg.plan(hull, fingers=2, top=1, gripper=jaw).grasps
    assert not len(outer) or outer.epsilon[0] < g.epsilon[0]


def test_internal_jaws_grip_a_slot_from_inside():
    plate = pg.load(shapely.from_wkt(SLOT_PLATE))
    jaw = ParallelJaw(20, pad_width=10, finger_thickness=2, internal=True)
    res = pg.plan(plate, fingers=2, top=5, gripper=jaw)
    g = res.grasps
    assert len(g) and any(n.startswith("internal grasps") for n in res.stats.notes)
    slot = shapely.box(20, 21, 60, 29)
    assert slot.contains(shapely.Point(g.jaw_center[0]))
    assert (res.contacts.ring[g.indices[0]] == 1).all()  # all four on the slot's walls
    assert np.isclose(g.jaw_opening[0], 8) and np.isclose(np.degrees(g.jaw_theta[0]) % 180, 90)
    # the normals still point into the material: away from the slot's centre line
    away = np.einsum("ki,ki->k", g.normals[0], g.points[0] - np.array([40.0, 25.0]))
    assert (away > 0).all()
    assert force_closure(g.points, g.normals, res.params.mu).all()
    assert_descents_clear(plate, jaw, g.jaw_center, g.jaw_theta, g.jaw_opening)
    c = jaw_candidates(plate, jaw)
    assert c.internal.all() and c.fits.any()
    # the same jaw outside: the rim (21) is wider than it opens, nothing fits
    assert not len(pg.plan(plate, fingers=2, gripper=ParallelJaw(20, pad_width=10)).grasps)
    # opening wider, one jaw comes down in the slot and the two hold the rim
    ext = pg.plan(plate, fingers=2, top=1, gripper=ParallelJaw(30, pad_width=10,
                                                               finger_thickness=2))  # fmt: skip
    assert set(ext.contacts.ring[ext.grasps.indices[0]].tolist()) == {0, 1}
    assert np.isclose(ext.grasps.jaw_opening[0], 21)


@pytest.mark.parametrize(
    "name, jaw",
    [
        ("u", ParallelJaw(25, pad_width=8, finger_thickness=4)),
        ("u-narrow", ParallelJaw(25, pad_width=8, finger_thickness=4)),
        ("slot", ParallelJaw(30, pad_width=10, finger_thickness=3)),
        ("slot", ParallelJaw(20, min_opening=3, pad_width=4, finger_thickness=1, internal=True)),
        ("gear", ParallelJaw(80, pad_width=6, finger_thickness=3)),
        ("gear", ParallelJaw(20, pad_width=3, finger_thickness=1, internal=True)),
    ],
)
def test_no_jaw_comes_down_where_it_is_not_clear(name, jaw):
    """Every placement that fits (not only the returned grasps) comes down and moves to its
    contact clear of the part, checked here with shapely; the returned grasps are
    force-closure by the exact kernel."""
    shape = {"u": lambda: pg.load(U_SHAPE), "u-narrow": lambda: pg.load(U_NARROW),
             "slot": lambda: pg.load(shapely.from_wkt(SLOT_PLATE)),
             "gear": lambda: pg.load(bundled("gear.svg"))}[name]()  # fmt: skip
    c = jaw_candidates(shape, jaw, theta_step=3.0, offsets=24)
    f = np.flatnonzero(c.fits)
    assert f.size
    assert_descents_clear(shape, jaw, c.center[f], c.theta[f], c.opening[f])
    res = pg.plan(shape, fingers=2, top=10, gripper=jaw, all_placements=True)
    g = res.grasps
    assert len(g) and force_closure(g.points, g.normals, res.params.mu).all()
    assert_descents_clear(shape, jaw, g.jaw_center, g.jaw_theta, g.jaw_opening)
    if name == "u-narrow":  # the gap (6) is too narrow for a finger 25 / 2 + 4 from the centre
        across = np.isclose(np.degrees(c.theta[f]) % 180, 0) & (c.center[f, 1] > 30 + 4)
        assert not across.any()


def test_internal_jaw_json_cli_and_bad_input(tmp_path, capsys):
    j = ParallelJaw(20, pad_width=4, finger_thickness=2, internal=True)
    assert gripper_from_json(j.to_json()) == j and j.descent_opening == 4
    # an external jaw's JSON is the form older records have (no key): their parameter keys hold
    assert "internal" not in ParallelJaw(20).to_json() and ParallelJaw(20).descent_opening == 20
    with pytest.raises(InputError, match="gripper.internal: expected true or false"):
        gripper_from_json({"max_opening": 20, "internal": "yes"})
    with pytest.raises(InputError, match="gripper.internal: the closed jaws are 30 wide"):
        ParallelJaw(20, finger_thickness=15, internal=True)
    plate = tmp_path / "slot.wkt"
    plate.write_text(SLOT_PLATE)
    assert run_cli(["plan", plate, "--gripper", "jaw", "--max-opening", "20", "--pad-width", "4",
                    "--internal", "--json", "-"]) == 0  # fmt: skip
    rec = json.loads(capsys.readouterr().out)
    assert rec["params"]["gripper"]["internal"] is True
    assert pg.Plan.from_json(rec).params.gripper.internal is True
    assert run_cli(["plan", plate, "--internal"]) == 1
    assert "--internal: parallel-jaw options need --gripper jaw" in capsys.readouterr().err


def test_an_internal_grasp_is_sent_closed_before_it_opens_onto_the_walls():
    """The MoveIt pre-grasp posture of an internal grasp is the closed jaws (4 mm here), not
    max_opening: opened that wide, the jaws would come down on the part."""
    plate = pg.load(shapely.from_wkt(SLOT_PLATE), source_units="mm")
    for internal, before in ((True, 0.004), (False, 0.030)):
        jaw = ParallelJaw(30 if not internal else 20, pad_width=4, finger_thickness=2,
                          internal=internal)  # fmt: skip
        poses = pg.plan(plate, fingers=2, top=1, gripper=jaw).poses((0, 0, 0), grasp_height=0.0)
        assert poses.to_json()["conventions"]["descent_opening"] == pytest.approx(before)
        g = poses.to_moveit(joint_names=["finger"])["grasps"][0]
        assert g["pre_grasp_posture"]["points"][0]["positions"] == pytest.approx([before / 2])
        assert g["grasp_posture"]["points"][0]["positions"] == pytest.approx(
            [poses.opening[0] / 2])  # fmt: skip
