"""Grippers: the hands a plan is made for, what they can touch, and the parallel-jaw planner.

A :class:`Fingertips` hand has ``m`` round fingertips of radius ``r``, each pushing along its
contact's inward normal ``n``: touching the part at ``p``, the fingertip's centre is
``p - r n`` (the pose to send). A contact is usable only if that disk does not cut the part, so
holes and notches narrower than the fingertip, and concave corners too tight for it, drop out
by themselves; fingertips must not overlap (``min_spacing`` between centres, at least ``2 r``)
and the hand spans at most ``max_span`` between centres. With ``check_access`` the finger's
body is a capsule of radius ``r`` from the centre outwards along ``-n``, which must not cut the
part either.

A :class:`ParallelJaw` closes two flat pads along an axis; the contacts are what they touch
(:func:`jaw_candidates`, :func:`jaw_contacts`), and :func:`plan_jaw` decides every placement
with the exact kernel. :func:`jaw_regions` certifies the lateral offsets and closing angles
around a jaw grasp that still hold it (:class:`JawRegion`), and :func:`jaw_probability` is its
probability of closure under the part's pose error. They live here, not in
:mod:`planargrasp.robust`, because they are built on the jaw's contact geometry.

Lengths are in the shape's units. The geometric tests use shapely's exact distances with a
tolerance of :data:`TOUCH_RTOL` of the shape's size (the loaders' chord tolerance for curves).
"""

from planargrasp.grippers._fingertips import (
    TOUCH_RTOL,
    body_clear,
    free_arcs,
    spread_ok,
    tip_centers,
    touchable,
)
from planargrasp.grippers._jaw import (
    JawCandidates,
    boundary_edges,
    jaw_candidates,
    jaw_contacts,
    jaw_polygons,
    jaw_sweep_clear,
)
from planargrasp.grippers._jaw_pfc import displaced_jaws, jaw_probability
from planargrasp.grippers._jaw_plan import JawPlan, plan_jaw
from planargrasp.grippers._jaw_regions import MAX_ANGLE, JawRegion, jaw_regions
from planargrasp.grippers._models import (
    Fingertips,
    Gripper,
    ParallelJaw,
    gripper_from_json,
    load_gripper,
)

__all__ = [
    "TOUCH_RTOL",
    "Fingertips",
    "Gripper",
    "JawCandidates",
    "JawPlan",
    "JawRegion",
    "MAX_ANGLE",
    "ParallelJaw",
    "body_clear",
    "boundary_edges",
    "displaced_jaws",
    "free_arcs",
    "gripper_from_json",
    "jaw_candidates",
    "jaw_contacts",
    "jaw_polygons",
    "jaw_probability",
    "jaw_regions",
    "jaw_sweep_clear",
    "load_gripper",
    "plan_jaw",
    "spread_ok",
    "tip_centers",
    "touchable",
]

# The public home of the models (pickles, reprs and the API reference name this path).
for _cls in (Fingertips, ParallelJaw, JawCandidates, JawPlan, JawRegion):
    _cls.__module__ = __name__
del _cls
