"""Certified boxes of jaw placements, slid and turned together (grippers._jaw_box)."""

import math

import numpy as np
import pytest
from test_gripper_robust import BOX, HEXAGON, SLOT_JAW, U_JAW, holds, load

import planargrasp as pg
from planargrasp.errors import InputError
from planargrasp.grippers import ParallelJaw, jaw_contacts, jaw_regions

BOX_JAW = ParallelJaw(50.0, pad_width=10.0)


def planned_points(shape, jaw, center, theta):
    v = np.array([-math.sin(theta), math.cos(theta)])
    u = np.array([math.cos(theta), math.sin(theta)])
    pts = jaw_contacts(shape, jaw, np.array([theta]), np.array([v @ center]),
                       np.array([u @ center]))[0]  # fmt: skip
    return pts[0]


def box_samples(region, rng, n=300):
    """Random placements inside the box, its corners and points along its edges."""
    (s0, s1), (d0, d1) = region.box_offset, region.box_angle
    s, d = rng.uniform(s0, s1, n), rng.uniform(d0, d1, n)
    edge = np.linspace(0.0, 1.0, 25)
    s = np.concatenate([s, [s0, s0, s1, s1], s0 + (s1 - s0) * edge, s0 + (s1 - s0) * edge,
                        np.full(25, s0), np.full(25, s1)])  # fmt: skip
    d = np.concatenate([d, [d0, d1, d0, d1], np.full(25, d0), np.full(25, d1),
                        d0 + (d1 - d0) * edge, d0 + (d1 - d0) * edge])  # fmt: skip
    return s, d


def check_box(shape, jaw, mu, center, theta, planned, rng):
    r = jaw_regions(shape, jaw, [center], [theta], mu, box=True)[0]
    assert r.force_closure
    (s0, s1), (d0, d1) = r.box_offset, r.box_angle
    assert r.offset_lo <= s0 <= 0.0 <= s1 <= r.offset_hi  # the planned placement, inside
    assert r.angle_lo <= d0 <= 0.0 <= d1 <= r.angle_hi
    s, d = box_samples(r, rng)
    assert holds(shape, jaw, mu, planned, center, theta, s, d).all()
    return r


def test_the_product_of_the_intervals_is_not_a_box_and_the_certified_box_is_smaller():
    """A box held across its 20 high ends: slid 15 with the axis held, or turned 30 degrees
    with the offset held, it holds; slid and turned together, a pad runs off its face."""
    shape, rng = pg.load(BOX), np.random.default_rng(5)
    planned = planned_points(shape, BOX_JAW, np.zeros(2), 0.0)
    r = check_box(shape, BOX_JAW, 0.5, np.zeros(2), 0.0, planned, rng)
    s = rng.uniform(r.offset_lo, r.offset_hi, 400)
    d = rng.uniform(r.angle_lo, r.angle_hi, 400)
    assert not holds(shape, BOX_JAW, 0.5, planned, np.zeros(2), 0.0, s, d).all()
    (s0, s1), (d0, d1) = r.box_offset, r.box_angle
    assert s1 - s0 < r.offset_hi - r.offset_lo and d1 - d0 < r.angle_hi - r.angle_lo
    assert s1 > 0 and d1 > 0  # not the planned placement alone
    assert r.to_json()["box"] == {"offset": [s0, s1], "angle_deg": [math.degrees(d0),
                                                                    math.degrees(d1)]}


def test_a_box_whose_angle_interval_is_one_angle_is_the_offset_interval():
    shape = pg.load(BOX)  # held flat on its long faces: any turn loses the line contacts
    r = jaw_regions(shape, ParallelJaw(30.0, pad_width=10.0), [[0, 0]], [math.pi / 2], 0.5,
                    box=True)[0]  # fmt: skip
    assert r.box_offset == (r.offset_lo, r.offset_hi)
    assert r.box_angle == (r.angle_lo, r.angle_hi)


PLANS = [
    pytest.param("hexagon", ParallelJaw(50.0, pad_width=10.0), 0.5, 1, marks=pytest.mark.slow),
    ("u-shape", U_JAW, 0.5, 2),
    ("slot-plate", SLOT_JAW, 1.5, 1),
    pytest.param("l-shape.wkt", ParallelJaw(80.0, pad_width=10.0), 0.5, 2,
                 marks=pytest.mark.slow),
]


@pytest.mark.parametrize(("name", "jaw", "mu", "top"), PLANS)
def test_dense_sampling_inside_the_certified_boxes_finds_no_failure(name, jaw, mu, top):
    shape = pg.load(HEXAGON) if name == "hexagon" else load(name)
    g = pg.plan(shape, fingers=2, gripper=jaw, mu=mu, top=top).grasps
    rng = np.random.default_rng(7)
    for k in range(len(g)):
        check_box(shape, jaw, mu, g.jaw_center[k], g.jaw_theta[k], g.points[k], rng)


def test_a_box_is_not_taken_with_a_margin_nor_other_than_a_bool():
    shape = pg.load(BOX)
    with pytest.raises(InputError, match="box"):
        jaw_regions(shape, BOX_JAW, [[0, 0]], [0.0], 0.5, box=True, min_epsilon=0.1)
    with pytest.raises(InputError, match="box"):
        jaw_regions(shape, BOX_JAW, [[0, 0]], [0.0], 0.5, box="yes")
    r = jaw_regions(shape, BOX_JAW, [[0, 0]], [0.0], 0.5)[0]
    assert math.isnan(r.box_offset[0]) and "box" not in r.to_json()
