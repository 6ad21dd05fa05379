"""Robust grasps: certified contact regions along the outline, and the probability of closure.

The parts: :func:`contact_regions` (``_regions``), :func:`closure_probability` and the noise
model (``_probability``), the closed-form tolerances :func:`normal_tolerance` and
:func:`friction_probability` (``planargrasp._tolerances``), and the outline geometry they share,
:class:`Outline` and :func:`boundary_position` (``_outline``).

:func:`contact_regions` finds, for a force-closure grasp whose contacts lie on a part's
outline, an arc-length interval per finger such that **every** choice of contact positions
inside the intervals is force-closure (and keeps ``epsilon >= min_epsilon`` when asked), with
the normals the outline has there.

Why two corners certify a box on straight edges
------------------------------------------------
Finger ``i`` at arc length ``s_i`` on a straight edge with unit direction ``d`` (the ring's
direction) and inward normal ``n = rot90(d)`` has the cone edges ``f = n +- mu t`` (``t = d``)
and the wrenches ``w(s_i) = (f, (p(s_i) - c) x f / rho)``. Sliding by ``ds`` adds
``ds (d x f) / rho`` to the torque of both cone edges, and ``d x f = d x n = 1``: both torques
grow by the same ``ds / rho``. So for any direction ``u`` of wrench space the support value
``h(u; s) = max_k u . w_k(s)`` is ``max_i (A_i(u) + s_i u_z / rho)``: monotone in every
``s_i``, increasing when ``u_z > 0`` and decreasing when ``u_z < 0``. Over a box of positions
its least value is therefore at the corner ``lo`` (every finger at the low end of its
interval) for ``u_z > 0`` and at the corner ``hi`` for ``u_z < 0`` (``u_z = 0``: any). The
origin is interior to the hull (force closure) iff ``h(u) > 0`` for every ``u``, and epsilon is
the least ``h(u)`` over unit ``u``, so::

    box force-closure  <=>  force-closure at lo and at hi
    min over the box of epsilon  >=  min(epsilon(lo), epsilon(hi))

(the first "<=" direction because ``lo`` and ``hi`` are in the box). Two exact-kernel tests
certify a whole box, whatever the number of fingers.

Across vertices the normal jumps and this fails (on star-like flattened curves about one box in
ten whose corners are force-closure has a failing interior point). Each finger's interval is
therefore cut at the outline's vertices into pieces, one edge each; the box is the union of the
sub-boxes that take one piece per finger, and each sub-box is certified by its own two corners
(at a vertex each piece uses its own edge's normal). The certificate is exact: no sampling, no
Lipschitz constant. Intervals never cross a real corner (turning angle above
``corner_angle``, where the normal is undefined) and keep ``corner_clearance`` from it.

The intervals are found by bisection on their half-width (certification is monotone: a smaller
box lies inside a larger one): the largest common half-width ``radius`` first, then, unless
``symmetric``, each finger's ends pushed further out in turn, the others held. The work grows
like the product of the edge counts the intervals span, so an interval spans at most
:data:`MAX_PIECES` outline edges (on finely flattened curves a region may then be smaller than
the largest certifiable one; it is certified all the same).
"""

from planargrasp._tolerances import friction_probability, normal_tolerance
from planargrasp.robust._outline import ON_BOUNDARY_RTOL, Outline, boundary_point, boundary_position
from planargrasp.robust._probability import (
    Z95,
    Probability,
    closure_probability,
    noise_model,
    sample_friction,
    wilson,
)
from planargrasp.robust._regions import (
    BISECTION_STEPS,
    MAX_PIECES,
    MAX_SUBBOXES,
    Regions,
    contact_regions,
    slip_lower_bound,
)

__all__ = [
    "BISECTION_STEPS",
    "MAX_PIECES",
    "MAX_SUBBOXES",
    "ON_BOUNDARY_RTOL",
    "Z95",
    "Outline",
    "Probability",
    "Regions",
    "boundary_point",
    "boundary_position",
    "closure_probability",
    "contact_regions",
    "friction_probability",
    "noise_model",
    "normal_tolerance",
    "sample_friction",
    "slip_lower_bound",
    "wilson",
]
