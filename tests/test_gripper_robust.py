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
#: A U: two 12 wide legs 36 apart on a 60 x 30 base (a jaw opening 25 straddles a leg).
U_SHAPE = [(0, 0), (60, 0), (60, 70), (48, 70), (48, 30), (12, 30), (12, 70), (0, 70)]
#: A plate with an 8 wide slot (internal jaws open on its long walls).
SLOT_PLATE = "POLYGON ((0 0, 80 0, 80 50, 0 50, 0 0), (20 21, 60 21, 60 29, 20 29, 20 21))"
U_JAW = ParallelJaw(25.0, pad_width=4.0, finger_thickness=2.0)
SLOT_JAW = ParallelJaw(20.0, pad_width=10.0, finger_thickness=2.0, internal=True)


def shapes_dir():
    from pathlib import Path

    return Path(__file__).resolve().parents[1] / "shapes"


def decide(points, normals, mu):
    """Exact force closure, each contact end once (a point contact's copy left out)."""
    out = np.zeros(len(points), dtype=bool)
    a_pt = (points[:, 0] == points[:, 1]).all(-1)
    b_pt = (points[:, 2] == points[:, 3]).all(-1)
    for a in (False, True):  # grouped by which jaw touches at a point
        for b in (False, True):
            k = np.flatnonzero((a_pt == a) & (b_pt == b))
            keep = [0] + ([] if a else [1]) + [2] + ([] if b else [3])
            if k.size:
                out[k] = pg.closure.force_closure(points[k][:, keep], normals[k][:, keep], mu)
    return out


def load(name):
    if name == "u-shape":
        return pg.load(U_SHAPE)
    if name == "slot-plate":
        return pg.load(shapely.from_wkt(SLOT_PLATE))
    return pg.load(shapes_dir() / name, part="largest")


def rings_of(part):
    """The part's rings, oriented so that the left normal of every edge points into it."""
    part = shapely.geometry.polygon.orient(part, 1.0)
    return [np.asarray(part.exterior.coords)] + [np.asarray(r.coords) for r in part.interiors]


def on_edges(shape, planned, pts):
    """Whether every contact end of each jaw lies on an edge its planned contact lay on."""
    segs = [shapely.LineString(ring[i : i + 2]) for ring in rings_of(shape.parts[0])
            for i in range(len(ring) - 1)]  # fmt: skip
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
    """The planned jaw slid by ``s`` along its pads or turned by ``delta`` about its centre:
    closing angles, lateral offsets, and where along the axis the jaws come down."""
    th = theta + np.asarray(delta, dtype=float)
    v = np.stack([-np.sin(th), np.cos(th)], -1)
    u = np.stack([np.cos(th), np.sin(th)], -1)
    return th, v @ np.asarray(center) + np.asarray(s, dtype=float), u @ np.asarray(center)


def holds(shape, jaw, mu, planned, center, theta, s, delta):
    th, t, along = placements(center, theta, s, delta)
    pts, nrm, _, opening, touched = jaw_contacts(shape, jaw, th, t, along)
    least = jaw.descent_opening if jaw.internal else jaw.min_opening
    tol = 1e-9 * shape.size
    with np.errstate(invalid="ignore"):
        ok = touched & (opening <= jaw.max_opening + tol) & (opening >= least - tol)
    idx = np.flatnonzero(ok)
    ok[idx] = decide(pts[idx], nrm[idx], mu) & on_edges(shape, planned, pts[idx])
    return ok


def test_jaw_contacts_are_the_candidates_contacts():
    shape = pg.load(shapes_dir() / "gear.svg", part="largest")
    jaw = ParallelJaw(150.0, pad_width=10.0)
    c = jaw_candidates(shape, jaw, theta_step=5.0, offsets=16)
    along = np.cos(c.theta) * c.center[:, 0] + np.sin(c.theta) * c.center[:, 1]
    pts, nrm, edges, opening, touched = jaw_contacts(shape, jaw, c.theta, c.offset, along)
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


HEXAGON = [(20 * math.cos(a), 20 * math.sin(a)) for a in np.arange(6) * math.pi / 3]


def epsilon_at(shape, jaw, mu, center, theta, s, delta):
    """Epsilon (the planner's torque frame) of each placement; 0 where the jaws touch nothing."""
    th, t, along = placements(center, theta, s, delta)
    pts, nrm, _, _, touched = jaw_contacts(shape, jaw, th, t, along)
    out = np.zeros(len(th))
    a_pt = (pts[:, 0] == pts[:, 1]).all(-1)
    b_pt = (pts[:, 2] == pts[:, 3]).all(-1)
    for a in (False, True):  # each contact end once: by which jaw touches at a point
        for b in (False, True):
            k = np.flatnonzero(touched & (a_pt == a) & (b_pt == b))
            keep = [0] + ([] if a else [1]) + [2] + ([] if b else [3])
            if k.size:
                frame = {"center": shape.centroid, "torque_scale": shape.radius}
                out[k] = pg.closure.epsilon(pts[k][:, keep], nrm[k][:, keep], mu, **frame)
    return out


def crossing(f, a, b, level):
    """Where ``f`` falls below ``level`` between ``a`` (above) and ``b`` (below): bisection."""
    for _ in range(48):
        m = 0.5 * (a + b)
        a, b = (m, b) if f(m) >= level else (a, m)
    return a


MIN_EPS = [
    # vertex contacts: the pads turn about two opposite corners, epsilon falls smoothly
    ("hexagon", ParallelJaw(60.0, pad_width=8.0), [0.0, 0.0], 0.0, 0.5, 0.2),
    ("hexagon", ParallelJaw(60.0, pad_width=8.0), [0.0, 0.0], 0.0, 0.5, 0.3),
    ("hexagon", ParallelJaw(60.0, pad_width=8.0), [0.0, 3.0], 0.0, 0.8, 0.25),
    # line contacts: the pads slide, epsilon falls as they run off the faces' ends
    ("box", ParallelJaw(50.0, pad_width=10.0), [0.0, 0.0], math.pi / 2, 0.6, 0.3),
    ("box", ParallelJaw(50.0, pad_width=10.0), [3.0, 1.0], 0.0, 0.4, 0.3),
]


@pytest.mark.parametrize(("name", "jaw", "center", "theta", "mu", "e"), MIN_EPS)
def test_min_epsilon_regions_keep_the_margin_and_end_where_it_is_lost(
    name, jaw, center, theta, mu, e
):
    shape = pg.load(HEXAGON if name == "hexagon" else BOX)
    plain = jaw_regions(shape, jaw, [center], [theta], mu)[0]
    r = jaw_regions(shape, jaw, [center], [theta], mu, min_epsilon=e)[0]
    assert r.force_closure
    assert plain.offset_lo <= r.offset_lo <= 0 <= r.offset_hi <= plain.offset_hi
    assert plain.angle_lo <= r.angle_lo <= 0 <= r.angle_hi <= plain.angle_hi
    args = (shape, jaw, mu, center, theta)
    s = np.r_[r.offset_lo, r.offset_hi, np.linspace(r.offset_lo, r.offset_hi, 301)]
    d = np.r_[r.angle_lo, r.angle_hi, np.linspace(r.angle_lo, r.angle_hi, 301)]
    planned = jaw_contacts(shape, jaw, *placements(center, theta, [0.0], [0.0]))[0][0]
    assert holds(shape, jaw, mu, planned, center, theta, s, np.zeros_like(s)).all()
    assert holds(shape, jaw, mu, planned, center, theta, np.zeros_like(d), d).all()
    assert (epsilon_at(*args, s, np.zeros_like(s)) >= e).all()
    assert (epsilon_at(*args, np.zeros_like(d), d) >= e).all()
    # each end the margin bounds is where epsilon crosses e, found here by bisection
    bounded = 0
    for end, limit in ((r.offset_hi, plain.offset_hi), (r.offset_lo, plain.offset_lo)):
        if abs(end - limit) > 1e-6:
            f = lambda x: epsilon_at(*args, [x], [0.0])[0]  # noqa: E731
            root = crossing(f, 0.0, end + 1.0 * np.sign(end), e)
            assert end == pytest.approx(root, abs=1e-6)
            bounded += 1
    for end, limit in ((r.angle_hi, plain.angle_hi), (r.angle_lo, plain.angle_lo)):
        if abs(end - limit) > 1e-9 and end != 0:
            f = lambda x: epsilon_at(*args, [0.0], [x])[0]  # noqa: E731
            root = crossing(f, 0.0, end + 0.05 * np.sign(end), e)
            assert end == pytest.approx(root, abs=1e-7)
            bounded += 1
    assert bounded > 0


def test_a_line_contact_turned_is_a_point_contact_so_its_margin_drops_at_once():
    # the pads flat on the faces touch along 10 each; turned by any angle they touch at one
    # corner each, and epsilon falls at once below what the flat pads had
    box, jaw = pg.load(BOX), ParallelJaw(50.0, pad_width=10.0)
    flat = epsilon_at(box, jaw, 0.6, [0, 0], math.pi / 2, [0.0], [0.0])[0]
    turned = epsilon_at(box, jaw, 0.6, [0, 0], math.pi / 2, [0.0], [1e-6])[0]
    assert turned < 0.2 < flat
    r = jaw_regions(box, jaw, [[0, 0]], [math.pi / 2], 0.6, min_epsilon=0.2)[0]
    assert r.force_closure and r.tolerance > 0
    assert r.angle_lo == pytest.approx(0, abs=1e-12) and r.angle_hi == pytest.approx(0, abs=1e-12)
    too_much = jaw_regions(box, jaw, [[0, 0]], [math.pi / 2], 0.6, min_epsilon=flat * 1.01)[0]
    assert not too_much.force_closure and math.isnan(too_much.offset_lo)


@pytest.mark.parametrize("bad", [-0.1, math.nan, math.inf, "0.2"])
def test_min_epsilon_of_jaw_regions_is_checked_by_name(bad):
    with pytest.raises(InputError, match="min_epsilon"):
        jaw_regions(pg.load(BOX), ParallelJaw(50.0, pad_width=10.0), [[0, 0]], [0.0], 0.5,
                    min_epsilon=bad)  # fmt: skip


PLANNED = [
    ("u-shape", U_JAW, 0.5),
    ("slot-plate", SLOT_JAW, 0.5),
    ("slot-plate", SLOT_JAW, 1.5),
    ("flange.dxf", ParallelJaw(150.0, pad_width=10.0), 0.5),
    ("gear.svg", ParallelJaw(150.0, pad_width=10.0), 0.5),
    ("gear.svg", ParallelJaw(20.0, pad_width=3.0, finger_thickness=1.0, internal=True), 0.5),
]


@pytest.mark.parametrize(("name", "jaw", "mu"), PLANNED)
def test_jaw_contacts_at_the_planned_placement_are_the_planned_contacts(name, jaw, mu):
    """The one placement rule: the jaws coming down at a returned grasp's centre touch what
    the search found, whether they came down outside the part, in a gap or inside a slot."""
    shape = load(name)
    plan = pg.plan(shape, fingers=2, gripper=jaw, mu=mu, top=8, all_placements=True)
    g = plan.grasps
    assert len(g)
    u = np.stack([np.cos(g.jaw_theta), np.sin(g.jaw_theta)], -1)
    v = np.stack([-u[:, 1], u[:, 0]], -1)
    pts, nrm, edges, opening, touched = jaw_contacts(
        shape, jaw, g.jaw_theta, (v * g.jaw_center).sum(-1), (u * g.jaw_center).sum(-1)
    )
    assert touched.all()
    np.testing.assert_array_equal(edges, plan.contacts.edge[g.indices])
    np.testing.assert_allclose(pts, g.points, rtol=0, atol=1e-12 * shape.size)
    np.testing.assert_allclose(nrm, g.normals, rtol=0, atol=1e-12)
    np.testing.assert_allclose(opening, g.jaw_opening, rtol=0, atol=1e-12 * shape.size)


def test_the_u_leg_and_slot_grasps_have_regions_and_the_descent_bounds_them():
    """The bug this guards: regions and PFC of grasps placed in a gap were computed as if
    the jaws closed on the part's outer extent (NaN regions, tolerance 0, PFC 0)."""
    plan = pg.plan(U_SHAPE, fingers=2, gripper=U_JAW, top=3, regions=True, pfc=200,
                   pose_sigma=(0.5, 0.5, 1.0))  # fmt: skip
    g = plan.grasps
    leg = np.flatnonzero(np.isclose(g.jaw_opening, 12.0))
    assert leg.size and np.isfinite(g.regions[leg]).all() and (g.tolerance[leg] > 0).all()
    assert (g.pfc[leg] > 0).all()
    # the pads slide down the leg until jaw B, in the gap, would come down on the base
    k = leg[0]
    low = g.jaw_center[k, 1] - U_JAW.pad_width / 2 - 30.0
    # (certified: never past that, short of it by at most the walk's last step back)
    assert -low <= g.regions[k, 0, 0] <= -low + 1e-4
    slot = pg.plan(pg.load(shapely.from_wkt(SLOT_PLATE)), fingers=2, gripper=SLOT_JAW, top=1,
                   regions=True)  # fmt: skip
    (lo, hi), _ = slot.grasps.regions[0]  # the pads (10) slide along the slot (40) to its ends
    assert -15.0 <= lo <= -15.0 + 1e-4 and 15.0 - 1e-4 <= hi <= 15.0


CASES = [
    # the flange's regions take half a minute (every ring counts): a slow test, run in CI
    pytest.param("flange.dxf", ParallelJaw(150.0, pad_width=10.0), 0.5, 4, marks=pytest.mark.slow),
    ("l-shape.wkt", ParallelJaw(80.0, pad_width=10.0), 0.5, 3),
    ("gear.svg", ParallelJaw(150.0, pad_width=0.0), 0.5, 2),
    ("u-shape", U_JAW, 0.5, 3),
    ("slot-plate", SLOT_JAW, 1.5, 2),
]


@pytest.mark.parametrize(("name", "jaw", "mu", "top"), CASES)
def test_dense_sampling_inside_the_regions_finds_no_failure(name, jaw, mu, top):
    shape = load(name)
    plan = pg.plan(shape, fingers=2, gripper=jaw, mu=mu, top=top, regions=True)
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
    """An independent simulation: displace the part with shapely; the jaws come down where
    planned (a sample fails if a descent footprint cuts the displaced part) and close (open)
    onto what lies in their band between the descent faces and their reach."""
    sx, sy, sth = pose_sigma
    dx, dy = rng.normal(0, sx, samples), rng.normal(0, sy, samples)
    dyaw = rng.normal(0, sth, samples)
    u = np.array([math.cos(theta), math.sin(theta)])
    v = np.array([-u[1], u[0]])
    c = np.asarray(center, dtype=float)
    half, reach, f = jaw.pad_width / 2, jaw.max_opening / 2, jaw.finger_thickness
    d0 = jaw.descent_opening / 2
    tol = 1e-7 * shape.size

    def box(u0, u1):  # the band between u0 and u1 (a segment for a knife edge)
        if half == 0:
            return shapely.LineString([c + u0 * u, c + u1 * u])
        return shapely.Polygon([c + u0 * u - half * v, c + u1 * u - half * v,
                                c + u1 * u + half * v, c + u0 * u + half * v])  # fmt: skip

    def foot(u0, u1):  # a finger: its face, and its thickness behind it (if any)
        if u1 > u0 and half > 0:
            return box(u0, u1)
        at = c + (u0 if u0 > -reach - f else u1) * u
        return shapely.LineString([at - half * v, at + half * v]) if half > 0 else box(u0, u1)

    def cut(geom, part):
        x = part.intersection(geom)
        return x.area / shape.size if geom.area > 0 else x.length

    if jaw.internal:  # closed jaws, backs together; each opens out to its reach
        feet = [foot(-d0, d0)]
        windows = [(box(-reach, -d0), -1), (box(d0, reach), 1)]  # (where it can touch, moving)
    else:
        feet = [foot(-reach - f, -reach), foot(reach, reach + f)]
        windows = [(box(-reach, reach), 1), (box(-reach, reach), -1)]
    hits = []
    for k in range(samples):
        part = affinity.rotate(shape.parts[0], dyaw[k], origin=tuple(shape.centroid))
        part = affinity.translate(part, dx[k], dy[k])
        if any(cut(ft, part) > tol for ft in feet):
            hits.append(False)  # a jaw comes down on the part
            continue
        rings = rings_of(part)
        corners = np.concatenate(rings)
        segs = np.concatenate([np.stack([r[:-1], r[1:]], 1) for r in rings])
        lines = shapely.linestrings(segs)
        pts, nrm = [], []
        for geom, move in windows:
            xy = shapely.get_coordinates(part.intersection(geom))
            if not len(xy):
                break
            uu = (xy - c) @ u
            # jaw A moving +u (or B moving -u) touches the least (greatest) u
            sel = uu <= uu.min() + tol if move > 0 else uu >= uu.max() - tol
            q = xy[sel]
            vv = (q - c) @ v
            side = move  # the face pushes the part along the jaw's motion
            for p in (q[np.argmin(vv)], q[np.argmax(vv)]):
                at_vertex = np.hypot(*(corners - p).T).min() <= tol
                if at_vertex or len(q) > 1 and np.ptp(vv) > tol:
                    n = side * u
                else:  # a pad corner on an edge: the edge's inward normal
                    a, b = segs[int(np.argmin(shapely.distance(lines, shapely.Point(p))))]
                    e = b - a
                    n = np.array([-e[1], e[0]]) / np.hypot(*e)
                pts.append(p)
                nrm.append(n)
        if len(pts) < 4:
            hits.append(False)  # a jaw met nothing
            continue
        hits.append(bool(decide(np.array([pts]), np.array([nrm]), mu)[0]))
    return np.array(hits)


@pytest.mark.parametrize(
    ("name", "jaw", "sigma"),
    [
        pytest.param(
            "flange.dxf",
            ParallelJaw(150.0, pad_width=10.0),
            (1.5, 1.5, 3.0),
            marks=pytest.mark.slow,
        ),
        ("l-shape.wkt", ParallelJaw(80.0, pad_width=10.0), (1.5, 1.5, 3.0)),
        ("u-shape", U_JAW, (0.5, 0.5, 1.0)),
        ("slot-plate", SLOT_JAW, (1.0, 1.0, 0.0)),
    ],
)
def test_the_jaw_pfc_agrees_with_an_independent_shapely_simulation(name, jaw, sigma):
    shape = load(name)
    plan = pg.plan(shape, fingers=2, gripper=jaw, top=3)
    g = plan.grasps
    n = 400
    values = []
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
        # the same draws, the same verdicts (up to two on a tolerance boundary)
        assert abs(ref.mean() - prob.value[0]) <= 2.5 / n
        values.append(ref.mean())
    if name in ("u-shape", "slot-plate"):  # grasps in a gap: neither certain nor hopeless
        assert 0 < max(values) and min(values) < 1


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
