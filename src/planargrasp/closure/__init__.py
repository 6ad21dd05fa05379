"""Force closure of planar point-contact grasps with Coulomb friction: exact tests and margins.

Conventions (see ``shared/notes/force-closure.md``): contact ``i`` has point ``p_i`` and inward
normal ``n_i`` (any positive length), tangent ``t_i = (-n_y, n_x)``, friction-cone edges
``f_i1 = n_i + mu t_i`` and ``f_i2 = n_i - mu t_i``; the primitive wrench of an edge is
``(f_x, f_y, ((p - c) x f) / rho)`` with reference point ``c`` (``center``) and torque scale
``rho`` (``torque_scale``). A grasp is force-closure (strictly) when the ``2 m`` primitive
wrenches positively span R^3; a marginal grasp (origin on the hull boundary) is not.

The exact decision works on the signs of the 3x3 determinants ``det(w_a, w_b, w_c)`` of the
primitive wrenches: the grasp is force-closure iff some determinant is non-zero (rank 3) and,
for every pair ``(a, b)``, the determinants ``det(w_a, w_b, w_c)`` over the other wrenches ``c``
are either all zero or take both strict signs. Each pair of edges from two contacts is one
central-axis test point of the paper (the intersection of the two edge lines, where the torque
of the plane spanned by the two wrenches vanishes); the pairs of edges of one contact are the
contact points themselves.

Every verdict is the exact answer for the floating-point numbers given (points, normals, mu;
``center`` and ``torque_scale`` never matter), decided the way robust geometry libraries do it.
Each determinant is first evaluated in floating point, in a frame near the grasp, with a
rigorous forward error bound (:func:`_det_bits`: ``64 eps`` times the product of the three
wrenches' absolute-value polynomials bounds the rounding error of the whole chain from the
inputs); where the bound does not separate the value from zero the sign is unknown. A grasp
whose verdict the known signs settle needs nothing more (a pair of wrenches with both signs
known is satisfied whatever its unknown signs are; one with a single known sign and nothing
unknown fails the grasp); for the rest, the unknown signs are recomputed exactly in integer
arithmetic from the raw doubles (:mod:`planargrasp.closure._exact`), in the frame of the origin. On
curved outlines the fallback almost never runs; on polygons it proves the exact zeros of
parallel edges and concurrent edge lines. :func:`exact_sign_count` counts it.

The decision is split into parts that depend on one contact, on a pair of contacts and on a
triple of contacts, so that a grasp search over one shared contact set (:func:`prepare`,
:func:`force_closure_indices`, :func:`epsilon_indices`) computes each part once; the batch
functions evaluate the same parts per candidate. The verdicts are the same because they are
exact; the margins are bit-identical because they use the same arithmetic.

With numba installed (``pip install "planargrasp[fast]"``) the float filter of the batch and
indexed tests runs compiled (:func:`kernel_info`; ``PLANARGRASP_KERNEL=numpy`` forces the numpy
path); the grasps it leaves undecided take the numpy path and its exact fallback, so the
verdicts, and the count of exact signs, are the same with either kernel.
"""

from planargrasp.closure._batch import force_closure
from planargrasp.closure._epsilon import MIN_MARGIN, ORIENT_RTOL, epsilon, score_batch
from planargrasp.closure._friction import min_friction
from planargrasp.closure._kernel import KERNEL_ENV, compiled_calls, kernel_info, kernel_name
from planargrasp.closure._planes import (
    EPS_TABLE_BYTES,
    EPS_TABLE_MIN_PAIRS,
    PlaneTables,
    epsilon_indices,
    plane_tables,
)
from planargrasp.closure._resists import resists
from planargrasp.closure._table import (
    PREPARE_BYTES_PER_PAIR,
    PREPARE_MEMORY_LIMIT,
    TRIPLE_TABLE_MAX_N,
    ContactTable,
    force_closure_indices,
    prepare,
    prepare_bytes,
)
from planargrasp.closure._wrenches import (
    CHUNK,
    DET_RTOL,
    Method,
    Norm,
    exact_sign_count,
    unit_wrenches,
)

__all__ = [
    "CHUNK",
    "DET_RTOL",
    "EPS_TABLE_BYTES",
    "KERNEL_ENV",
    "EPS_TABLE_MIN_PAIRS",
    "MIN_MARGIN",
    "ORIENT_RTOL",
    "PREPARE_BYTES_PER_PAIR",
    "PREPARE_MEMORY_LIMIT",
    "TRIPLE_TABLE_MAX_N",
    "ContactTable",
    "compiled_calls",
    "Method",
    "Norm",
    "PlaneTables",
    "epsilon",
    "epsilon_indices",
    "exact_sign_count",
    "force_closure",
    "force_closure_indices",
    "kernel_info",
    "kernel_name",
    "min_friction",
    "plane_tables",
    "prepare",
    "prepare_bytes",
    "resists",
    "score_batch",
    "unit_wrenches",
]


#: Names that moved to :mod:`planargrasp.robust` in 0.5 (a warning, then the moved function).
_MOVED = {
    "normal_tolerance": "planargrasp.robust.normal_tolerance(min_friction, mu): the argument "
    "order is now the least friction first, as in friction_probability",
    "friction_probability": "planargrasp.robust.friction_probability (same arguments)",
}


def __getattr__(name):
    """Return a deprecated name (``normal_tolerance``, ``friction_probability``: now in robust)."""
    if name not in _MOVED:
        raise AttributeError(f"module 'planargrasp.closure' has no attribute {name!r}")
    import warnings

    from planargrasp import _tolerances

    warnings.warn(
        f"planargrasp.closure.{name} moved to {_MOVED[name]}; the old name goes in 0.6",
        DeprecationWarning,
        stacklevel=2,
    )
    if name == "normal_tolerance":
        return lambda mu, min_friction: _tolerances.normal_tolerance(min_friction, mu)
    return _tolerances.friction_probability
