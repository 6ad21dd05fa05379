"""Certified regions of parallel-jaw grasps: the lateral offsets and closing angles that hold.

:func:`jaw_regions` gives each grasp two intervals, of the pads' lateral offset and of the
closing angle, each with the other held. Why finitely many placements certify an interval, and with
``min_epsilon`` a margin along it: :mod:`._jaw_walk`. With ``box=True`` also a box of both
together: :mod:`._jaw_box` (imported when asked for).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planargrasp._checks import is_real, torque_frame
from planargrasp.errors import InputError
from planargrasp.grippers._jaw import jaw_contacts
from planargrasp.grippers._jaw_walk import _Context, _walk

#: The angle interval is searched up to this many degrees each way of the planned axis.
MAX_ANGLE = 30.0


@dataclass(frozen=True, eq=False)
class JawRegion:
    """The certified region of one parallel-jaw grasp (see the module notes).

    Attributes
    ----------
    offset_lo, offset_hi : float
        The lateral offsets of the pads, relative to the planned one (shape units, along
        ``(-sin theta, cos theta)``), from ``offset_lo <= 0`` to ``offset_hi >= 0``, the axis
        held. NaN when the grasp is not force-closure.
    angle_lo, angle_hi : float
        The closing angles relative to the planned one (radians, the jaws turned about their
        centre), the offset held. NaN when the grasp is not force-closure.
    force_closure : bool
        The exact verdict of the planned placement.
    box_offset, box_angle : (float, float)
        A certified box of both together (``jaw_regions(..., box=True)``): every placement
        with its offset in ``box_offset`` and its angle in ``box_angle`` (radians), slid and
        turned, holds (:mod:`planargrasp.grippers._jaw_box`). NaN when not asked for or not
        force-closure; ``(0, 0), (0, 0)`` when no box was certified.
    """

    offset_lo: float
    offset_hi: float
    angle_lo: float
    angle_hi: float
    force_closure: bool
    box_offset: tuple = (math.nan, math.nan)
    box_angle: tuple = (math.nan, math.nan)

    @property
    def tolerance(self) -> float:
        """float : The certified half-width of the offset interval (0 if not force-closure)."""
        if not self.force_closure:
            return 0.0
        return float(min(-self.offset_lo, self.offset_hi))

    def to_json(self) -> dict:
        """Return ``{"offset": [lo, hi], "angle_deg": [lo, hi]}`` (None if not force-closure).

        With a box, also ``"box_offset"`` and ``"box_angle_deg"``.
        """
        boxed = not math.isnan(self.box_offset[0])
        if not self.force_closure:
            out = {"offset": None, "angle_deg": None}
            return {**out, "box_offset": None, "box_angle_deg": None} if boxed else out
        out = {
            "offset": [float(self.offset_lo), float(self.offset_hi)],
            "angle_deg": [math.degrees(self.angle_lo), math.degrees(self.angle_hi)],
        }
        if boxed:
            out["box_offset"] = [float(x) for x in self.box_offset]
            out["box_angle_deg"] = [math.degrees(x) for x in self.box_angle]
        return out


def jaw_regions(
    shape,
    jaw,
    center,
    theta,
    mu,
    *,
    max_angle: float = MAX_ANGLE,
    min_epsilon: float = 0.0,
    box: bool = False,
    torque_center=None,
    torque_scale=None,
) -> list:
    """Certified regions of parallel-jaw grasps (see the module notes).

    Parameters
    ----------
    shape : Shape
    jaw : ParallelJaw
    center : (G, 2) float
        The planned jaw centres.
    theta : (G,) float
        The planned closing angles (radians).
    mu : float
    max_angle : float, default 30
        How far, in degrees, the angle interval is searched each way.
    min_epsilon : float, default 0
        Every placement in the region also keeps ``epsilon >= min_epsilon``
        (:func:`planargrasp.epsilon` with the torque reference below); a grasp whose own
        epsilon is smaller has no region.
    box : bool, default False
        Also certify a box of both together (``JawRegion.box_offset``, ``box_angle``: every
        placement slid and turned within it holds; :mod:`planargrasp.grippers._jaw_box`).
        It walks many lines (its cost against the intervals alone:
        ``scripts/bench_gripper.py --box``), so it is asked for; refused with
        ``min_epsilon > 0``.
    torque_center, torque_scale : optional
        The torque reference of epsilon (defaults: the part's centroid and radius, as the
        planner's margins).

    Returns
    -------
    list of JawRegion

    Examples
    --------
    A box held across its 20-wide faces by 10-wide pads: the pads slide until their ends reach
    the faces' ends (15 either way), whatever the friction.

    >>> import planargrasp as pg
    >>> from planargrasp.grippers import ParallelJaw
    >>> box = pg.load([(-20, -10), (20, -10), (20, 10), (-20, 10)])
    >>> r = jaw_regions(box, ParallelJaw(50, pad_width=10), [[0, 0]], [0.0], 0.5)[0]
    >>> round(r.offset_lo, 4), round(r.offset_hi, 4)
    (-15.0, 15.0)
    """
    if not (is_real(min_epsilon) and math.isfinite(min_epsilon) and min_epsilon >= 0):
        raise InputError(f"min_epsilon: expected a finite margin >= 0, got {min_epsilon!r}")
    if not isinstance(box, (bool, np.bool_)):
        raise InputError(f"box: expected True or False, got {box!r}")
    if box and min_epsilon > 0:
        raise InputError("box: not certified with a margin (min_epsilon > 0); ask for one of them")
    ref, rho = torque_frame(shape, torque_center, torque_scale)
    center = np.asarray(center, dtype=float).reshape(-1, 2)
    theta = np.asarray(theta, dtype=float).reshape(-1)
    v = np.stack([-np.sin(theta), np.cos(theta)], -1)
    u = np.stack([np.cos(theta), np.sin(theta)], -1)
    along = (u * center).sum(-1)
    pts, nrm, _, _, touched = jaw_contacts(shape, jaw, theta, (v * center).sum(-1), along)
    b = math.tan(math.radians(max_angle) / 2)
    out = []
    for k in range(len(theta)):
        ctx = _Context(shape, jaw, center[k], theta[k], mu, (pts[k, :2], pts[k, 2:]),
                       min_epsilon, ref, rho)  # fmt: skip
        if not (
            touched[k]
            and ctx.holds(theta[k : k + 1], v[k : k + 1] @ center[k], along[k : k + 1])[0]
        ):
            nan = math.nan
            extra = {"box_offset": (nan, nan), "box_angle": (nan, nan)}
            out.append(JawRegion(nan, nan, nan, nan, False, **(extra if box else {})))
            continue
        reach = shape.size
        lo, hi = (-reach * _walk(ctx, -reach, 0.0), reach * _walk(ctx, reach, 0.0))
        a_lo = -2 * math.atan(b * _walk(ctx, 0.0, -b))
        a_hi = 2 * math.atan(b * _walk(ctx, 0.0, b))
        extra = {}
        if box:
            from planargrasp.grippers._jaw_box import certified_box

            extra = dict(zip(("box_offset", "box_angle"),
                             certified_box(ctx, (lo, hi), (a_lo, a_hi)), strict=True))  # fmt: skip
        out.append(JawRegion(lo, hi, a_lo, a_hi, True, **extra))
    return out
