"""Gripper models as data: what a real hand can touch, and where its fingers go.

A :class:`Fingertips` hand has ``m`` round fingertips of radius ``r``, each pushing along its
contact's inward normal ``n``: touching the part at ``p``, the fingertip's centre is
``p - r n`` (the pose to send). A contact is usable only if that disk does not cut the part, so
holes and notches narrower than the fingertip, and concave corners too tight for it, drop out
by themselves; fingertips must not overlap (``min_spacing`` between centres, at least ``2 r``)
and the hand spans at most ``max_span`` between centres. With ``check_access`` the finger's
body is a capsule of radius ``r`` from the centre outwards along ``-n``, which must not cut the
part either.

Lengths are in the shape's units. The geometric tests use shapely's exact distances with a
tolerance of :data:`TOUCH_RTOL` of the shape's size (the loaders' chord tolerance for curves):
a disk that touches the part along a straight edge is at distance ``r`` from it, exactly in the
mathematics and within rounding in floating point.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import shapely

from planargrasp.errors import InputError

__all__ = [
    "Fingertips",
    "Gripper",
    "ParallelJaw",
    "TOUCH_RTOL",
    "body_clear",
    "free_arcs",
    "gripper_from_json",
    "load_gripper",
    "spread_ok",
    "tip_centers",
    "touchable",
]

#: A fingertip disk (or finger capsule) counts as clear of the part when its distance to the
#: part is at least ``r - TOUCH_RTOL * size`` (``size``: the shape's bounding-box diagonal).
#: The loaders flatten curves to a chord deviation ``delta`` of at most ``1e-4`` of the
#: drawing size. A fingertip of radius ``r`` resting near a chord's end on a flattened arc of
#: radius ``R > r`` that curves towards it (a hole's wall) is tangent to the chord, not to the
#: arc, and overlaps the outline by about ``delta r / (R - r)``, although it fits the true
#: arc. The tolerance covers that while ``r / (R - r) <= 5`` at the loaders' largest
#: ``delta`` (a fingertip up to 5/6 of the arc's radius; the gear's 7 mm holes, flattened
#: finer, take a 3 mm fingertip everywhere), and stays far below any physical fit.
TOUCH_RTOL = 5e-4


def _size(name, value, *, positive=False, infinite=False):
    ok = (
        not isinstance(value, bool)
        and isinstance(value, int | float | np.integer | np.floating)
        and not math.isnan(value)
        and (math.isfinite(value) or (infinite and value > 0))
        and (value > 0 if positive else value >= 0)
    )
    if not ok:
        what = "a positive" if positive else "a non-negative"
        raise InputError(f"{name}: expected {what} {'length' if not infinite else 'length or inf'}"
                         f" in the shape's units, got {value!r}")  # fmt: skip
    return float(value)


@dataclass(frozen=True)
class Fingertips:
    """``m`` round fingertips (``m`` is the plan's ``fingers``), each pushing along its normal.

    Parameters
    ----------
    radius : float
        Fingertip radius ``r > 0`` (shape units). The fingertip touching at ``p`` with inward
        normal ``n`` is the disk of radius ``r`` centred at ``p - r n``.
    min_spacing : float, default 0
        Least distance between two fingertip centres; fingertips never overlap, so the
        distance used is ``max(2 r, min_spacing)``.
    max_span : float, default inf
        Largest distance between two fingertip centres (the hand's reach).

    Examples
    --------
    >>> Fingertips(2.0, max_span=50).to_json()
    {'type': 'fingertips', 'radius': 2.0, 'min_spacing': 0.0, 'max_span': 50.0}
    >>> Fingertips(-1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    planargrasp.errors.InputError: gripper.radius: expected a positive length ..., got -1
    """

    radius: float
    min_spacing: float = 0.0
    max_span: float = math.inf

    kind: ClassVar[str] = "fingertips"

    def __post_init__(self):
        object.__setattr__(self, "radius", _size("gripper.radius", self.radius, positive=True))
        object.__setattr__(self, "min_spacing", _size("gripper.min_spacing", self.min_spacing))
        span = _size("gripper.max_span", self.max_span, positive=True, infinite=True)
        object.__setattr__(self, "max_span", span)
        if span < self.spacing:
            raise InputError(
                f"gripper.max_span: {span:g} is less than the least spacing of two fingertips "
                f"({self.spacing:g} = max(2 radius, min_spacing)): no grasp could fit"
            )

    @property
    def spacing(self) -> float:
        """float : The least distance between two fingertip centres, ``max(2 r, min_spacing)``."""
        return max(2.0 * self.radius, self.min_spacing)

    def to_json(self) -> dict[str, Any]:
        """Return the JSON form (``max_span`` ``inf`` is written as ``None``)."""
        return {
            "type": self.kind,
            "radius": self.radius,
            "min_spacing": self.min_spacing,
            "max_span": None if math.isinf(self.max_span) else self.max_span,
        }


@dataclass(frozen=True)
class ParallelJaw:
    """Two parallel jaws closing along an axis, with flat pads.

    Parameters
    ----------
    max_opening : float
        Widest opening ``> 0`` (shape units): the part must fit between the jaws' faces.
    min_opening : float, default 0
        Narrowest opening the jaws can close to.
    pad_width : float, default 0
        Width of each jaw's flat face along the face (``0``: a knife edge, which touches the
        part at a point). A pad lying on a straight edge is a line contact, whose wrench cone
        is exactly that of two point contacts at the ends of the contact segment.
    finger_thickness : float, default 0
        Extent of each jaw behind its face, along the closing axis (drawn, and swept when the
        jaws close; see :mod:`planargrasp.jaw`).

    Examples
    --------
    >>> ParallelJaw(80, pad_width=10).to_json()["type"]
    'parallel_jaw'
    >>> ParallelJaw(80, min_opening=90)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    planargrasp.errors.InputError: gripper.min_opening: 90 is more than max_opening 80
    """

    max_opening: float
    min_opening: float = 0.0
    pad_width: float = 0.0
    finger_thickness: float = 0.0

    kind: ClassVar[str] = "parallel_jaw"

    def __post_init__(self):
        top = _size("gripper.max_opening", self.max_opening, positive=True)
        object.__setattr__(self, "max_opening", top)
        for name in ("min_opening", "pad_width", "finger_thickness"):
            object.__setattr__(self, name, _size(f"gripper.{name}", getattr(self, name)))
        if self.min_opening > top:
            raise InputError(
                f"gripper.min_opening: {self.min_opening:g} is more than max_opening {top:g}"
            )

    def to_json(self) -> dict[str, Any]:
        """Return the JSON form."""
        return {
            "type": self.kind,
            "max_opening": self.max_opening,
            "min_opening": self.min_opening,
            "pad_width": self.pad_width,
            "finger_thickness": self.finger_thickness,
        }


Gripper = Fingertips | ParallelJaw

_FIELDS = {
    "fingertips": ("radius", "min_spacing", "max_span"),
    "parallel_jaw": ("max_opening", "min_opening", "pad_width", "finger_thickness"),
}
_CLASSES = {"fingertips": Fingertips, "parallel_jaw": ParallelJaw}


def gripper_from_json(data, *, where: str = "gripper") -> Gripper:
    """Build a gripper from its JSON form (a dict, or JSON text).

    Parameters
    ----------
    data : dict or str
        ``{"type": "fingertips", "radius": ..., "min_spacing": ..., "max_span": ...}`` or
        ``{"type": "parallel_jaw", "max_opening": ..., "min_opening": ..., "pad_width": ...,
        "finger_thickness": ...}``; ``type`` may be left out.
    where : str
        What to name in error messages (a file name, say).

    Raises
    ------
    InputError
        Unknown type or field, a missing radius, or a value of the wrong type or sign; the
        message names the field.
    """
    if isinstance(data, str):
        try:
            data = json.loads(data)
        except json.JSONDecodeError as exc:
            raise InputError(f"{where}: not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise InputError(f"{where}: expected a JSON object, got {type(data).__name__}")
    values = dict(data)
    kind = values.pop("type", "parallel_jaw" if "max_opening" in values else "fingertips")
    if kind not in _FIELDS:
        raise InputError(
            f"{where}: unknown gripper type {kind!r}; expected 'fingertips' or 'parallel_jaw'"
        )
    unknown = sorted(set(values) - set(_FIELDS[kind]))
    if unknown:
        raise InputError(
            f"{where}: unknown field(s) {', '.join(unknown)} for a {kind} gripper; expected "
            f"{', '.join(_FIELDS[kind])}"
        )
    need = _FIELDS[kind][0]
    if need not in values:
        raise InputError(f"{where}: a {kind} gripper needs {need!r}")
    if values.get("max_span", 0) is None:
        values["max_span"] = math.inf
    try:
        return _CLASSES[kind](**values)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def load_gripper(path) -> Gripper:
    """Read a gripper from a JSON file (the form the grippers' ``to_json`` writes).

    Raises
    ------
    InputError
        The file cannot be read, or holds no valid gripper (the message names the file).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{p}: no such gripper file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: cannot read the gripper file ({exc})") from None
    return gripper_from_json(text, where=str(p))


def tip_centers(points, normals, radius: float) -> np.ndarray:
    """Fingertip centres ``p - r n`` for contacts ``points, normals (..., 2)`` (unit normals).

    Examples
    --------
    >>> tip_centers([[1.0, 0.0]], [[0.0, 1.0]], 2.0).tolist()
    [[1.0, -2.0]]
    """
    p = np.asarray(points, dtype=float)
    n = np.asarray(normals, dtype=float)
    return p - radius * n


def _clearance(region, geoms, radius, size):
    """Whether each geometry keeps at least ``radius`` (less the tolerance) from ``region``."""
    if len(geoms) == 0:
        return np.zeros(0, dtype=bool)
    shapely.prepare(region)
    d = shapely.distance(geoms, region)
    return d >= radius - TOUCH_RTOL * size


def touchable(region, points, normals, radius: float, *, size: float) -> np.ndarray:
    """Which contacts a fingertip of radius ``radius`` can touch without cutting the part.

    Parameters
    ----------
    region : shapely.Polygon or shapely.MultiPolygon
        The part.
    points, normals : (N, 2) float
        Contacts on its boundary, unit inward normals.
    radius : float
        Fingertip radius.
    size : float
        The part's length scale (for the tolerance, :data:`TOUCH_RTOL`).

    Returns
    -------
    (N,) bool
        True where the disk of radius ``radius`` centred at ``p - radius n`` stays outside
        the part's interior.

    Examples
    --------
    >>> import shapely
    >>> slot = shapely.Polygon([(0, 0), (10, 0), (10, 10), (6, 10), (6, 4), (4, 4), (4, 10),
    ...                         (0, 10)])  # a 2-wide slot from the top
    >>> touchable(slot, [[5, 4], [5, 0]], [[0, 1], [0, 1]], 1.5, size=15).tolist()
    [False, True]
    """
    c = tip_centers(points, normals, radius)
    return _clearance(region, shapely.points(c), radius, size)


def body_clear(region, points, normals, radius: float, length: float, *, size: float):
    """Tell which fingertips can approach without the finger's body cutting the part.

    The body is the capsule of radius ``radius`` from the centre ``p - r n`` outwards to
    ``p - (r + length) n``.

    Returns
    -------
    (N,) bool
    """
    p = np.asarray(points, dtype=float)
    n = np.asarray(normals, dtype=float)
    a = p - radius * n
    b = p - (radius + length) * n
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    return _clearance(region, lines, radius, size)


def spread_ok(centers, gripper: Fingertips) -> np.ndarray:
    """Which fingertip sets keep their centres between ``spacing`` and ``max_span`` apart.

    Parameters
    ----------
    centers : (K, m, 2) float
        Fingertip centres of each candidate.
    gripper : Fingertips

    Returns
    -------
    (K,) bool
    """
    c = np.asarray(centers, dtype=float)
    k, m = c.shape[:2]
    ok = np.ones(k, dtype=bool)
    lo, hi = gripper.spacing, gripper.max_span
    for a in range(m):
        for b in range(a + 1, m):
            d = np.hypot(c[:, a, 0] - c[:, b, 0], c[:, a, 1] - c[:, b, 1])
            ok &= (d >= lo) & (d <= hi)
    return ok


def free_arcs(shape, radius: float, approach: float | None = None) -> list[np.ndarray]:
    """Where along the outline a fingertip of ``radius`` can touch: arc-length intervals.

    For each ring (numbered as :class:`~planargrasp.Contacts` rings), the ``(k, 2)`` sorted
    intervals ``[a, b]`` of arc length on which every contact passes :func:`touchable`.
    Certified by a Lipschitz argument, not by sampling alone: along an edge the fingertip's
    centre moves at unit speed on the edge's offset, and its distance to the part is
    1-Lipschitz, so samples ``h`` apart that keep a distance of at least
    ``r - tol + h / 2`` (``tol`` the touch tolerance, ``h = tol / 4``) prove every point
    between them. An arc at the limit may be left out, never an untouchable one put in.
    With ``approach`` the finger's body must also be clear (:func:`body_clear`: its capsule
    moves with the centre, so the same argument holds).

    Examples
    --------
    >>> import planargrasp as pg
    >>> sq = pg.load([(0, 0), (10, 0), (10, 10), (0, 10)])
    >>> free_arcs(sq, 1.0)[0].round(6).tolist()  # the whole outline (convex corners)
    [[0.0, 40.0]]
    """
    from planargrasp.contacts import boundary_rings

    size = shape.size
    tol = TOUCH_RTOL * size
    h = tol / 4
    shapely.prepare(shape.geometry)
    out = []
    for xy in boundary_rings(shape):
        d = np.diff(xy, axis=0)
        ln = np.hypot(d[:, 0], d[:, 1])
        cum = np.concatenate([[0.0], np.cumsum(ln)])
        n = np.stack([-d[:, 1], d[:, 0]], 1) / ln[:, None]
        runs = []
        for e in range(len(d)):
            k = max(1, math.ceil(ln[e] / h))
            t = np.linspace(0.0, 1.0, k + 1)
            c = xy[e] + t[:, None] * d[e] - radius * n[e]
            dist = shapely.distance(shapely.points(c), shape.geometry)
            if approach:
                body = shapely.linestrings(np.stack([c, c - approach * n[e]], 1))
                dist = np.minimum(dist, shapely.distance(body, shape.geometry))
            good = dist >= radius - tol + 0.5 * ln[e] / k
            s = cum[e] + t * ln[e]
            # runs of consecutive good samples on this edge
            edges = np.flatnonzero(np.diff(np.concatenate([[0], good.view(np.int8), [0]])))
            for i0, i1 in zip(edges[::2], edges[1::2], strict=True):
                runs.append([s[i0], s[i1 - 1]])
        merged = []
        for lo, hi in runs:  # across a vertex the fingertip rolls from one edge to the next
            if merged and lo <= merged[-1][1] + 1e-12 * size:
                merged[-1][1] = max(merged[-1][1], hi)
            else:
                merged.append([lo, hi])
        out.append(np.array(merged, dtype=float).reshape(-1, 2))
    return out
