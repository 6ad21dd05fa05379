"""Certified boxes of jaw placements, slid and turned together (grippers._jaw_box)."""

import math

import numpy as np
import pytest
from test_gripper_robust import holds

import planargrasp as pg
from planargrasp.errors import InputError
from planargrasp.grippers import JawRegion, ParallelJaw, _jaw_box, jaw_contacts, jaw_regions
from planargrasp.grippers._jaw_box import box_holds
from planargrasp.grippers._jaw_walk import _Context

BOX_JAW = ParallelJaw(50.0, pad_width=10.0)
NOTCH_BOX = [(-20, -10), (20, -10), (20, 4.5), (19, 5), (20, 5.5), (20, 10), (-20, 10)]


def context(shape, jaw, center, theta, mu):
    v = np.array([-math.sin(theta), math.cos(theta)])
    u = np.array([math.cos(theta), math.sin(theta)])
    pts = jaw_contacts(shape, jaw, np.array([theta]), np.array([v @ center]),
                       np.array([u @ center]))[0][0]  # fmt: skip
    return _Context(shape, jaw, np.asarray(center, float), theta, mu, (pts[:2], pts[2:])), pts


def grid(box, n=60):
    """An ``n x n`` grid of placements over the box, its sides included."""
    (s0, s1), (d0, d1) = box
    s, d = np.meshgrid(np.linspace(s0, s1, n), np.linspace(d0, d1, n))
    return s.ravel(), d.ravel()


def test_the_review_placement_fails_and_no_box_about_it_is_certified():
    """The review's counterexample: both band lines pass within the touch tolerance of two
    diagonal corners; the contacts take the top and bottom edges' normals."""
    shape, center = pg.load(NOTCH_BOX), np.array([0.0, -0.5])
    ctx, planned = context(shape, BOX_JAW, center, 0.0, 0.5)
    s, d = 0.4858898943408499, -0.23813420338622243
    assert not holds(shape, BOX_JAW, 0.5, planned, center, 0.0, [s], [d])[0]
    assert not box_holds(ctx, s - 0.05, s + 0.05, d - 0.002, d + 0.002)
    # the same box slid off the corners' crossing holds everywhere: certified
    s_far = s - 0.3
    assert box_holds(ctx, s_far - 0.05, s_far + 0.05, d - 0.002, d + 0.002)
    ss, dd = grid(((s_far - 0.05, s_far + 0.05), (d - 0.002, d + 0.002)))
    assert holds(shape, BOX_JAW, 0.5, planned, center, 0.0, ss, dd).all()


def near_corner_crossings(ctx, box, rng, n=400):
    """Placements about where a band line passes a vertex of the part (on either line),
    within a few touch tolerances: where the kernel's decisions change."""
    (s0, s1), (d0, d1) = box
    d = rng.uniform(d0, d1, n)
    k = rng.integers(0, len(ctx.w), n)
    wx, wy = ctx.w[k].T
    v = -wx * np.sin(d) + wy * np.cos(d)  # the vertex's v in the turned frame
    line = rng.choice([-ctx.half, ctx.half], n)
    s = v - line + rng.normal(0, 3e-9 * ctx.size, n)
    if d0 <= 0 <= d1:  # and about the planned angle, where line contacts tie
        s = np.r_[s, rng.uniform(s0, s1, n)]
        d = np.r_[d, rng.normal(0, 3e-9 * ctx.size / max(ctx.half, 1e-9), n)]
    keep = (s >= s0) & (s <= s1) & (d >= d0) & (d <= d1)
    return s[keep], d[keep]


S_REVIEW, D_REVIEW = 0.4858898943408499, -0.23813420338622243
BOXES = [  # part, jaw, mu, centre, theta, a box to certify (offset, angle)
    # the review's angle, slid off the corners' crossing
    (NOTCH_BOX, BOX_JAW, 0.5, [0.0, -0.5], 0.0,
     ((S_REVIEW - 0.35, S_REVIEW - 0.25), (D_REVIEW - 0.002, D_REVIEW + 0.002))),
    ([(-20, -10), (20, -10), (20, 10), (-20, 10)], BOX_JAW, 0.5, [0.0, 0.0], 0.0,
     ((-1.0, 1.0), (-0.04, 0.04))),
]  # fmt: skip


@pytest.mark.parametrize("case", range(len(BOXES)))
def test_dense_sampling_inside_a_certified_box_and_about_its_crossings_holds(case):
    poly, jaw, mu, center, theta, box = BOXES[case]
    shape, rng = pg.load(poly), np.random.default_rng(case)
    ctx, planned = context(shape, jaw, center, theta, mu)
    (s0, s1), (d0, d1) = box
    assert box_holds(ctx, s0, s1, d0, d1)
    s, d = grid(box)
    s2, d2 = near_corner_crossings(ctx, box, rng)
    if d0 <= 0 <= d1:
        assert len(s2) > 20
    assert holds(shape, jaw, mu, planned, center, theta, np.r_[s, s2], np.r_[d, d2]).all()


def test_a_box_is_not_taken_with_a_margin_nor_other_than_a_bool():
    shape = pg.load(NOTCH_BOX)
    with pytest.raises(InputError, match="box"):
        jaw_regions(shape, BOX_JAW, [[0, -0.5]], [0.0], 0.5, box=True, min_epsilon=0.1)
    with pytest.raises(InputError, match="box"):
        jaw_regions(shape, BOX_JAW, [[0, -0.5]], [0.0], 0.5, box="yes")
    r = jaw_regions(shape, BOX_JAW, [[0, -0.5]], [0.0], 0.5)[0]
    assert math.isnan(r.box_offset[0]) and "box_offset" not in r.to_json()
    boxed = JawRegion(-1.0, 1.0, -0.1, 0.1, True, (-0.5, 0.25), (-0.05, 0.02))
    js = boxed.to_json()
    assert js["box_offset"] == [-0.5, 0.25]
    assert js["box_angle_deg"] == [math.degrees(-0.05), math.degrees(0.02)]
    assert JawRegion(*[math.nan] * 4, False, (math.nan,) * 2, (math.nan,) * 2).to_json() == {
        "offset": None,
        "angle_deg": None,
    }


L_SHAPE = [(0, 0), (60, 0), (60, 20), (20, 20), (20, 50), (0, 50)]
L_JAW = ParallelJaw(80.0, pad_width=10.0)


@pytest.mark.parametrize("box", [((-1.0, 1.0), (0.0, 0.0)), ((-1.0, 0.0), (0.0, 0.0))])
def test_a_pad_end_at_an_edge_end_with_the_band_line_along_the_next_edge_is_certified(box):
    """The L's top grasp: a pad's end at the corner (60, 20), its band line along the edge
    (60, 20)-(20, 20) at the planned angle. That edge's band point is 0 / 0 there and no
    candidate (the first box read it as one and refused every box about the placement)."""
    shape, center = pg.load(L_SHAPE), np.array([30.0, 15.0])
    ctx, planned = context(shape, L_JAW, center, 0.0, 0.5)
    assert box_holds(ctx, *box[0], *box[1])
    s = np.r_[np.linspace(*box[0], 400), box[0][0] + np.geomspace(1e-12, 1e-3, 100)]
    assert holds(shape, L_JAW, 0.5, planned, center, 0.0, s, 0 * s).all()


def test_a_sampled_failure_is_a_failing_placement_of_the_box():
    """The rectangle held with its pads' ends at the top corners: a band line sweeps past
    the corner (-20, 10) as the jaws turn, and a thin stretch there fails."""
    shape, center = pg.load([(-20, -10), (20, -10), (20, 10), (-20, 10)]), np.array([0.0, 5.0])
    ctx, planned = context(shape, BOX_JAW, center, 0.0, 0.5)
    sides = [0.4, 0.2, 0.0098, 0.0098]
    s, d = _jaw_box._sampled_failure(ctx, sides)
    assert -0.4 <= s <= 0.2 and -0.0098 <= d <= 0.0098
    assert not holds(shape, BOX_JAW, 0.5, planned, center, 0.0, [s], [d])[0]
    assert _jaw_box._sampled_failure(ctx, [0.0, 0.2, 0.0, 0.0]) is None


def _ray_fails(s_lo, s_hi, d_lo, d_hi):
    """A made-up predicate: the placements ``s = 20 delta``, ``delta < 0`` fail (a ray from
    the planned placement into one quadrant); the witness is the box's farthest one."""
    d = max(d_lo, s_lo / 20)
    return (False, (20 * d, d)) if d < 0 else (True, None)


def test_the_search_finds_a_one_sided_box_beside_failures_that_reach_the_planned_placement(
    monkeypatch,
):
    """Halving both sides towards the planned placement never clears the ray (the first
    search gave the placement alone); cutting one side at a time gives a one-sided box."""
    monkeypatch.setattr(_jaw_box, "_sampled_failure", lambda ctx, sides: None)
    monkeypatch.setattr(_jaw_box, "_box_check", lambda ctx, *box: _ray_fails(*box))
    (s0, s1), (d0, d1) = _jaw_box.certified_box(None, (-2.0, 1.0), (-0.1, 0.1))
    assert _ray_fails(s0, s1, d0, d1)[0]
    assert s0 <= 0 <= s1 and d0 <= 0 <= d1
    assert (s1 - s0) * (d1 - d0) >= 0.5 * 3.0 * 0.2  # half the intervals' product at least
    for f in 0.5 ** np.arange(_jaw_box.SHRINKS + 1):  # the first search: every box fails
        assert not _ray_fails(-2.0 * f, 1.0 * f, -0.1 * f, 0.1 * f)[0]


U_SHAPE = [(0, 0), (60, 0), (60, 70), (48, 70), (48, 30), (12, 30), (12, 70), (0, 70)]
U_JAW = ParallelJaw(25.0, pad_width=4.0, finger_thickness=2.0)


def test_dense_sampling_inside_the_searched_box_of_the_u_straddling_a_leg_holds():
    """The U's top grasp straddles a leg just above the base: the box the search returns
    (one-sided in offset, its lower side where the jaw in the gap would land on the base)
    holds on a grid and about every band line passing a vertex."""
    shape = pg.load(U_SHAPE)
    g = pg.plan(shape, fingers=2, gripper=U_JAW, mu=0.5, top=1).grasps
    center, theta = g.jaw_center[0], float(g.jaw_theta[0])
    r = jaw_regions(shape, U_JAW, [center], [theta], 0.5, box=True)[0]
    box = (r.box_offset, r.box_angle)
    (s0, s1), (d0, d1) = box
    assert s0 <= 0 <= s1 and d0 <= 0 <= d1 and (s1 - s0) * (d1 - d0) > 0
    assert r.offset_lo <= s0 and s1 <= r.offset_hi and r.angle_lo <= d0 and d1 <= r.angle_hi
    ctx, planned = context(shape, U_JAW, center, theta, 0.5)
    s, d = grid(box, 80)
    s2, d2 = near_corner_crossings(ctx, box, np.random.default_rng(7), 2000)
    assert len(s2) > 100
    assert holds(shape, U_JAW, 0.5, planned, center, theta, np.r_[s, s2], np.r_[d, d2]).all()
