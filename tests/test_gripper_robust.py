"""Jaw regions and the jaw's probability of closure (grippers._jaw_regions, grippers._jaw_pfc)."""

import json
import math

import numpy as np
import pytest
import shapely
from shapely import affinity

import planargrasp as pg
from planargrasp.errors import InputError
from planargrasp.grippers import (
    MAX_ANGLE,
    ParallelJaw,
    jaw_candidates,
    jaw_contacts,
    jaw_probability,
    jaw_regions,
)

BOX = [(-20, -10), (20, -10), (20, 10), (-20, 10)]


def shapes_dir():
    from pathlib import Path

    return Path(__file__).resolve().parents[1] / "shapes"


def decide(points, normals, mu):
    """Exact force closure, each contact end once (a point contact's copy left out)."""
    out = []
    for p, n in zip(points, normals, strict=True):
        keep = (
            [0]
            + ([] if np.array_equal(p[0], p[1]) else [1])
            + [2]
            + ([] if np.array_equal(p[2], p[3]) else [3])
        )
        out.append(bool(pg.closure.force_closure(p[keep], n[keep], mu)))
    return np.array(out, dtype=bool)


def on_edges(shape, planned, pts):
    """Whether every contact end of each jaw lies on an edge its planned contact lay on."""
    ring = np.asarray(shape.parts[0].exterior.coords)
    segs = [shapely.LineString(ring[i : i + 2]) for i in range(len(ring) - 1)]
    tol = 1e-8 * shape.size
    ok = np.ones(len(pts), dtype=bool)
    if not len(pts):
        return ok
    for cols in ([0, 1], [2, 3]):
        mine = [s for s in segs if min(s.distance(shapely.Point(q)) for q in planned[cols]) <= tol]
        for k in range(len(pts)):
            ok[k] &= all(
                min(s.distance(shapely.Point(q)) for s in mine) <= tol for q in pts[k, cols]
            )
    return ok


def placements(center, theta, s, delta):
    th = theta + np.asarray(delta, dtype=float)
    v = np.stack([-np.sin(th), np.cos(th)], -1)
    return th, v @ np.asarray(center) + np.asarray(s, dtype=float)


def holds(shape, jaw, mu, planned, center, theta, s, delta):
    th, t = placements(center, theta, s, delta)
    pts, nrm, _, opening, touched = jaw_contacts(shape, jaw, th, t)
    ok = touched & (opening <= jaw.max_opening + 1e-9 * shape.size)
    idx = np.flatnonzero(ok)
    ok[idx] = decide(pts[idx], nrm[idx], mu) & on_edges(shape, planned, pts[idx])
    return ok


def test_jaw_contacts_are_the_candidates_contacts():
    shape = pg.load(shapes_dir() / "gear.svg", part="largest")
    jaw = ParallelJaw(150.0, pad_width=10.0)
    c = jaw_candidates(shape, jaw, theta_step=5.0, offsets=16)
    pts, nrm, edges, opening, touched = jaw_contacts(shape, jaw, c.theta, c.offset)
    assert touched.all()
    np.testing.assert_allclose(pts, c.points, atol=1e-9 * shape.size)
    np.testing.assert_array_equal(nrm, c.normals)
    np.testing.assert_allclose(opening, c.opening, atol=1e-9 * shape.size)


def test_a_box_held_on_its_long_faces_slides_until_the_pads_leave_them():
    # pads 10 wide on faces 40 long: the contact stays on the faces while |offset| <= 20 + 5
    box = pg.load(BOX)
    r = jaw_regions(box, ParallelJaw(30.0, pad_width=10.0), [[0, 0]], [math.pi / 2], 0.6)[0]
    assert r.force_closure
    assert r.offset_lo == pytest.approx(-25.0) and r.offset_hi == pytest.approx(25.0)
    assert r.tolerance == pytest.approx(25.0)
    assert 0 < r.angle_hi < math.radians(MAX_ANGLE)


def test_no_friction_to_spare_gives_no_angle():
    # turned, the pads touch at diagonal corners: the line between them leans atan(10 / 20)
    # from the normal, exactly the friction angle at mu = 0.5, so any turn loses closure
    box = pg.load(BOX)
    r = jaw_regions(box, ParallelJaw(30.0, pad_width=10.0), [[0, 0]], [math.pi / 2], 0.5)[0]
    assert r.angle_lo == pytest.approx(0.0, abs=1e-12) and r.angle_hi == pytest.approx(
        0.0, abs=1e-12
    )
    assert not holds(
        box,
        ParallelJaw(30.0, pad_width=10.0),
        0.5,
        None or np.array([[-5, -10], [5, -10], [-5, 10], [5, 10]], float),
        [0, 0],
        math.pi / 2,
        [0.0],
        [1e-3],
    )[0]


CASES = [
    ("flange.dxf", 150.0, 10.0, 4),
    ("l-shape.wkt", 80.0, 10.0, 3),
    ("gear.svg", 150.0, 0.0, 2),
]


@pytest.mark.parametrize(("name", "opening", "width", "top"), CASES)
def test_dense_sampling_inside_the_regions_finds_no_failure(name, opening, width, top):
    shape = pg.load(shapes_dir() / name, part="largest")
    jaw = ParallelJaw(opening, pad_width=width)
    plan = pg.plan(shape, fingers=2, gripper=jaw, top=top, regions=True)
    g = plan.grasps
    rng = np.random.default_rng(3)
    limited = 0
    for k in range(len(g)):
        (o_lo, o_hi), (a_lo, a_hi) = g.regions[k]
        planned = g.points[k]
        s = np.concatenate([[o_lo, o_hi, 0.0], rng.uniform(o_lo, o_hi, 150)])
        d = np.concatenate([[a_lo, a_hi], rng.uniform(a_lo, a_hi, 150)])
        args = (shape, jaw, plan.params.mu, planned, g.jaw_center[k], g.jaw_theta[k])
        assert holds(*args, s, np.zeros_like(s)).all()
        assert holds(*args, np.zeros_like(d), d).all()
        # just beyond an end that is not the search's limit, something changes
        for end, sign in ((o_hi, 1), (o_lo, -1)):
            if abs(end) < shape.size * 0.999:
                beyond = end + sign * np.linspace(1e-7, 2e-2, 60) * shape.size
                assert not holds(*args, beyond, np.zeros_like(beyond)).all()
                limited += 1
        for end, sign in ((a_hi, 1), (a_lo, -1)):
            if abs(end) < math.radians(MAX_ANGLE) * 0.999:
                beyond = end + sign * np.linspace(1e-9, math.radians(2), 60)
                assert not holds(*args, np.zeros_like(beyond), beyond).all()
                limited += 1
    assert limited > 0


def shapely_probability(shape, jaw, center, theta, mu, pose_sigma, samples, rng):
    """An independent simulation: displace the part with shapely, clip it by the pads' band."""
    sx, sy, sth = pose_sigma
    dx, dy = rng.normal(0, sx, samples), rng.normal(0, sy, samples)
    dyaw = rng.normal(0, sth, samples)
    u = np.array([math.cos(theta), math.sin(theta)])
    v = np.array([-u[1], u[0]])
    c = np.asarray(center, dtype=float)
    half, reach = max(jaw.pad_width / 2, 0.0), jaw.max_opening / 2
    tol = 1e-7 * shape.size
    hits = []
    for k in range(samples):
        part = affinity.rotate(shape.parts[0], dyaw[k], origin=tuple(shape.centroid))
        part = affinity.translate(part, dx[k], dy[k])
        band = shapely.Polygon(
            [
                c - 4 * reach * u - half * v,
                c + 4 * reach * u - half * v,
                c + 4 * reach * u + half * v,
                c - 4 * reach * u + half * v,
            ]
        )
        if jaw.pad_width == 0:
            band = shapely.LineString([c - 4 * reach * u, c + 4 * reach * u])
        clip = part.intersection(band)
        if clip.is_empty:
            hits.append(False)
            continue
        xy = shapely.get_coordinates(clip)
        uu = (xy - c) @ u
        if uu.min() < -reach - tol or uu.max() > reach + tol:
            hits.append(False)
            continue
        ring = np.asarray(part.exterior.coords)
        pts, nrm = [], []
        for side, sel in ((1, uu <= uu.min() + tol), (-1, uu >= uu.max() - tol)):
            q = xy[sel]
            vv = (q - c) @ v
            for p in (q[np.argmin(vv)], q[np.argmax(vv)]):
                at_vertex = np.hypot(*(ring - p).T).min() <= tol
                if at_vertex or len(q) > 1 and np.ptp(vv) > tol:
                    n = side * u
                else:  # a pad corner on an edge: the edge's inward normal
                    d = [
                        shapely.LineString(ring[i : i + 2]).distance(shapely.Point(p))
                        for i in range(len(ring) - 1)
                    ]
                    i = int(np.argmin(d))
                    e = ring[i + 1] - ring[i]
                    n = np.array([-e[1], e[0]]) / np.hypot(*e)
                    n = n if part.exterior.is_ccw else -n
                pts.append(p)
                nrm.append(n)
        hits.append(bool(decide(np.array([pts]), np.array([nrm]), mu)[0]))
    return np.array(hits)


@pytest.mark.parametrize(
    ("name", "opening", "width"), [("flange.dxf", 150.0, 10.0), ("l-shape.wkt", 80.0, 10.0)]
)
def test_the_jaw_pfc_agrees_with_an_independent_shapely_simulation(name, opening, width):
    shape = pg.load(shapes_dir() / name, part="largest")
    jaw = ParallelJaw(opening, pad_width=width)
    plan = pg.plan(shape, fingers=2, gripper=jaw, top=3)
    g = plan.grasps
    sigma, n = (1.5, 1.5, 3.0), 400
    for k in range(len(g)):
        prob = jaw_probability(
            shape,
            jaw,
            g.jaw_center[k : k + 1],
            g.jaw_theta[k : k + 1],
            0.5,
            pose_sigma=sigma,
            samples=n,
            rng=np.random.default_rng(k),
        )
        ref = shapely_probability(
            shape, jaw, g.jaw_center[k], g.jaw_theta[k], 0.5, sigma, n, np.random.default_rng(k)
        )
        assert prob.low[0] <= ref.mean() <= prob.high[0]
        assert abs(ref.mean() - prob.value[0]) <= 2 / n  # the same draws: the same verdicts


def test_jaw_pfc_without_pose_noise_is_the_exact_friction_probability():
    box = pg.load(BOX)
    jaw = ParallelJaw(30.0, pad_width=10.0)
    p = jaw_probability(box, jaw, [[0, 0]], [math.pi / 2], 0.5, pose_sigma=None, mu_sigma=0.2)
    assert p.samples[0] == 0 and p.value[0] == pytest.approx(1.0)  # needs no friction at all


def test_a_jaw_plan_gives_regions_and_pfc_everywhere():
    jaw = ParallelJaw(30.0, pad_width=10.0)
    plan = pg.plan(
        BOX,
        fingers=2,
        gripper=jaw,
        mu=0.6,
        regions=True,
        pfc=300,
        pose_sigma=(0.5, 0.5, 1.0),
        top=2,
    )
    g = plan.grasps
    assert g.regions.shape == (len(g), 2, 2) and g.tolerance[0] == pytest.approx(25.0)
    assert ((g.pfc_ci[:, 0] <= g.pfc) & (g.pfc <= g.pfc_ci[:, 1])).all()
    back = type(plan).from_json(plan.to_json())
    np.testing.assert_allclose(back.grasps.regions, g.regions)
    np.testing.assert_allclose(back.grasps.pfc, g.pfc)
    text = pg.exports.plan_export(
        plan, plan.poses((0.0, 0.0, 0.0), grasp_height=0.01, scale=0.001), "moveit"
    )
    extra = json.loads(text)["grasps"][0]["planargrasp"]
    assert extra["tolerance"] == pytest.approx(25.0)
    assert extra["jaw_region"]["offset"] == pytest.approx([-25.0, 25.0])
    assert extra["pfc"] == pytest.approx(g.pfc[0])


def test_rank_by_tolerance_orders_jaw_grasps_by_their_certified_offset():
    jaw = ParallelJaw(80.0, pad_width=10.0)
    plan = pg.plan(shapes_dir() / "l-shape.wkt", fingers=2, gripper=jaw, top=3, rank_by="tolerance")
    tol = plan.grasps.tolerance
    assert (np.diff(tol) <= 1e-12).all()


@pytest.mark.parametrize("name", ["slip_sigma", "normal_sigma"])
def test_contact_noise_is_refused_for_a_jaw_by_name(name):
    with pytest.raises(InputError, match=rf"^{name}: does not apply to a parallel jaw"):
        pg.plan(BOX, fingers=2, gripper=ParallelJaw(30.0), pfc=10, **{name: 0.5})
