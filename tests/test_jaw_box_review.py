"""A placement that was inside a certified jaw box and does not hold (review of grippers._jaw_box).

A 40 x 20 box with a small notch in its right face, held across its 20-high ends: the box
certified for the planner's first grasp contains a placement, slid and turned, where the pad's
end passes within about 1e-8 of the corner (-20, 10): the contacts are taken on the top and
bottom edges (their normals) and the grasp is not force-closure. The failing stretch is about
1.2e-8 wide in offset and 3e-10 in angle, near the kernel's touch tolerance. The box is now
certified with the tolerance's curves too: the placement is outside it, and the grid inside holds.
"""

import numpy as np
import pytest
from test_gripper_robust import holds

import planargrasp as pg
from planargrasp.grippers import ParallelJaw, jaw_regions

NOTCH_BOX = [(-20, -10), (20, -10), (20, 4.5), (19, 5), (20, 5.5), (20, 10), (-20, 10)]
PLANNED = np.array([[-20.0, -5.5], [-20.0, 4.5], [20.0, -5.5], [20.0, 4.5]])


@pytest.mark.slow
def test_every_placement_of_the_notched_box_certified_box_holds():
    shape, jaw, center = pg.load(NOTCH_BOX), ParallelJaw(50.0, pad_width=10.0), [0.0, -0.5]
    r = jaw_regions(shape, jaw, [center], [0.0], 0.5, box=True)[0]
    s, delta = 0.4858898943408499, -0.23813420338622243
    assert not holds(shape, jaw, 0.5, PLANNED, center, 0.0, [s], [delta])[0]
    (s0, s1), (d0, d1) = r.box_offset, r.box_angle
    assert not (s0 <= s <= s1 and d0 <= delta <= d1)  # a failing placement: not in the box
    ss, dd = np.meshgrid(np.linspace(s0, s1, 60), np.linspace(d0, d1, 60))
    assert holds(shape, jaw, 0.5, PLANNED, center, 0.0, ss.ravel(), dd.ravel()).all()
