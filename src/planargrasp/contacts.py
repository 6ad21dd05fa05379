"""The contacts stage: sample contact points and inward normals along a shape's boundary."""

from __future__ import annotations

import math
from dataclasses import InitVar, dataclass

import numpy as np
import shapely

from planargrasp._arrays import readonly
from planargrasp._checks import CORNER_ANGLE, angle, integer
from planargrasp._checks import corner_clearance as checks_corner_clearance
from planargrasp.errors import InputError
from planargrasp.shape import Shape

__all__ = [
    "Contacts",
    "DEFAULT_COUNT",
    "boundary_distance",
    "boundary_rings",
    "corner_contacts",
    "join_contacts",
    "reachable",
    "sample_contacts",
]

#: Contacts sampled when neither ``count`` nor ``spacing`` is given.
DEFAULT_COUNT = 64

#: Most contacts one call samples (56 bytes each, and a search over them needs far more).
MAX_CONTACTS = 10_000_000


def _real(x) -> bool:
    return isinstance(x, int | float | np.integer | np.floating) and not isinstance(x, bool)


def _bytes(n) -> str:
    """Return the memory of ``n`` contacts' arrays, in words."""
    return f"{56 * float(n) / 1e9:.3g} GB"


@dataclass(frozen=True, eq=False, repr=False)
class Contacts:
    """A set of N candidate contacts: points, inward unit normals, and where they lie.

    Parameters
    ----------
    points : (N, 2) float
        Contact points.
    normals : (N, 2) float
        Inward normals (the direction a finger pushes); normalised to unit length here.
    s : (N,) float, optional
        Arc-length position of each contact along its ring, from the ring's first vertex in
        the ring's direction (counter-clockwise on exteriors, clockwise on holes).
    ring : (N,) int, optional
        Index of the ring of each contact: rings are numbered part by part (largest part
        first), the exterior before the holes.
    edge : (N,) int, optional
        Index of the ring edge (from vertex ``edge`` to ``edge + 1``) each contact lies on.
    ring_length : (R,) float, optional
        Length of every ring, for distances along the boundary.
    unit_normals : bool, default False
        The normals are unit already (read back from a record): keep them bit for bit instead
        of normalising them again, which can move their last bit.

    Notes
    -----
    Contacts that do not come from a shape can be built directly:
    ``Contacts(points=..., normals=...)``; they then have no boundary positions and
    :func:`boundary_distance` falls back to the straight-line distance.
    """

    points: np.ndarray
    normals: np.ndarray
    s: np.ndarray | None = None
    ring: np.ndarray | None = None
    edge: np.ndarray | None = None
    ring_length: np.ndarray | None = None
    unit_normals: InitVar[bool] = False

    def __post_init__(self, unit_normals):
        points = np.asarray(self.points, dtype=float)
        normals = np.asarray(self.normals, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2:
            raise InputError(f"points: expected an (N, 2) array, got shape {points.shape}")
        if normals.shape != points.shape:
            raise InputError(
                f"normals: expected shape {points.shape} like points, got {normals.shape}"
            )
        if not (np.isfinite(points).all() and np.isfinite(normals).all()):
            raise InputError("points, normals: non-finite values")
        norm = np.hypot(normals[:, 0], normals[:, 1])
        if (norm == 0).any():
            raise InputError(f"normals: zero-length normal at index {int(np.argmin(norm))}")
        object.__setattr__(self, "points", readonly(points, float))
        if not unit_normals:
            normals = normals / norm[:, None]
        elif np.abs(norm - 1.0).max(initial=0.0) > 1e-12:
            raise InputError("normals: unit_normals=True, but some normals are not unit vectors")
        object.__setattr__(self, "normals", readonly(normals, float))
        n = len(points)
        for name, dtype in (("s", float), ("ring", np.int64), ("edge", np.int64)):
            value = getattr(self, name)
            if value is not None:
                value = np.asarray(value)
                if value.shape != (n,):
                    raise InputError(f"{name}: expected shape ({n},), got {value.shape}")
                object.__setattr__(self, name, readonly(value, dtype))
        if self.ring_length is not None:
            object.__setattr__(self, "ring_length", readonly(self.ring_length, float))

    def __len__(self) -> int:
        return len(self.points)

    def __repr__(self) -> str:
        """Return a one-line summary (the arrays are in the fields)."""
        where = "" if self.ring is None else f" on {len(np.unique(self.ring))} ring(s)"
        return f"Contacts({len(self)} contacts{where})"


def boundary_distance(contacts: Contacts, i, j) -> np.ndarray:
    """Distance between contacts measured along the boundary.

    Parameters
    ----------
    contacts : Contacts
    i, j : (...) int array_like
        Contact indices (broadcast together).

    Returns
    -------
    (...) float
        The shorter way round the ring for contacts on the same ring, ``inf`` for contacts on
        different rings. Contacts without boundary positions use the straight-line distance.
    """
    i, j = np.broadcast_arrays(np.asarray(i), np.asarray(j))
    if contacts.s is None or contacts.ring is None or contacts.ring_length is None:
        d = contacts.points[i] - contacts.points[j]
        return np.hypot(d[..., 0], d[..., 1])
    ds = np.abs(contacts.s[i] - contacts.s[j])
    length = contacts.ring_length[contacts.ring[i]]
    along = np.minimum(ds, length - ds)
    return np.where(contacts.ring[i] == contacts.ring[j], along, np.inf)


def boundary_rings(shape: Shape):
    """Return the closed rings as (k + 1, 2) arrays without repeated consecutive vertices.

    Rings are numbered part by part (largest part first), the exterior before the holes;
    each runs with the material on its left (exteriors counter-clockwise, holes clockwise).
    """
    rings = []
    for poly in shape.parts:
        for ring in (poly.exterior, *poly.interiors):
            xy = np.asarray(ring.coords, dtype=float)
            keep = np.ones(len(xy), dtype=bool)
            keep[1:] = np.any(np.diff(xy, axis=0) != 0, axis=1)
            xy = xy[keep]
            if not np.array_equal(xy[0], xy[-1]):
                xy = np.vstack([xy, xy[:1]])
            rings.append(xy)
    return rings


def sample_contacts(
    shape: Shape,
    *,
    count: int | None = None,
    spacing: float | None = None,
    corner_angle: float = CORNER_ANGLE,
    corner_clearance: float | None = None,
) -> Contacts:
    """Sample contacts evenly by arc length over every ring of a shape, holes included.

    Parameters
    ----------
    shape : Shape
        The part (see :func:`planargrasp.load`).
    count : int, optional
        Exactly this many samples (default 64 when neither ``count`` nor ``spacing`` is given).
    spacing : float, optional
        Largest arc-length gap between neighbouring samples; the count is the smallest that
        achieves it. Refused together with ``count``.
    corner_angle : float, default 15.0
        A vertex whose turning angle (between its two edges, in degrees) exceeds this is a real
        corner, where the normal is undefined. The many small turns of a flattened curve stay
        below it (a circle flattened with 24 or more chords turns by 15 degrees or less).
    corner_clearance : float, optional
        No sample lies within this arc length of a real corner, on either side. Default: 0.5 %
        of the shape's bounding-box diagonal. ``0`` allows samples up to the corner (a sample
        exactly at a corner takes the normal of the edge after it).

    Returns
    -------
    Contacts
        ``N = count`` contacts in boundary order (ring by ring, along each ring's direction).

    Notes
    -----
    Samples are placed on the *admissible* boundary (every ring minus the clearance zones
    around real corners): its total length ``A`` is cut into ``N`` equal steps and sample
    ``k`` sits at ``(k + 1/2) A / N`` along it, so rings get samples in proportion to their
    admissible length and no sample sits on a ring's start vertex by construction.

    The normal of a sample is the left normal of the edge it lies on (exteriors run
    counter-clockwise and holes clockwise, so it points into the material, inside holes too).
    On a flattened curve the edge normal differs from the true curve normal by at most half the
    angle subtended by the chord: the loaders flatten curves to a chord deviation of 1e-4 of
    the drawing size, which keeps that error below about 1 degree for any arc whose radius is
    above 1 % of the drawing size.

    Examples
    --------
    >>> import planargrasp
    >>> sq = planargrasp.load([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> c = planargrasp.sample_contacts(sq, count=4, corner_clearance=0)
    >>> c.points
    array([[1., 0.],
           [2., 1.],
           [1., 2.],
           [0., 1.]])
    >>> c.normals[0]
    array([0., 1.])
    """
    _check_sampling(shape, count, spacing)
    corner_angle = angle("corner_angle", corner_angle)
    corner_clearance = checks_corner_clearance(shape, corner_clearance)

    rings = boundary_rings(shape)
    cum = [np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))]) for xy in rings]
    lengths = np.array([c[-1] for c in cum])

    # Admissible intervals (ring, a, b) in ring-local arc length, in boundary order.
    intervals = []
    threshold = math.radians(corner_angle)
    for r, (xy, c) in enumerate(zip(rings, cum, strict=True)):
        d = np.diff(xy, axis=0)
        d_in = np.roll(d, 1, axis=0)
        turn = np.abs(
            np.arctan2(d_in[:, 0] * d[:, 1] - d_in[:, 1] * d[:, 0], (d_in * d).sum(axis=1))
        )
        corners = c[:-1][turn > threshold]
        intervals.extend(_free_intervals(r, corners, lengths[r], corner_clearance))
    if not intervals:
        raise InputError(
            f"corner_clearance: {corner_clearance:g} leaves no boundary to sample on "
            f"{shape.name} (every edge is within the clearance of a corner)"
        )
    iv = np.array(intervals, dtype=float)
    span = iv[:, 2] - iv[:, 1]
    starts = np.concatenate([[0.0], np.cumsum(span)])
    total = starts[-1]
    if count is None and spacing is not None:
        wanted = total / spacing
        if not wanted <= MAX_CONTACTS:
            raise InputError(
                f"spacing: {spacing:g} on {total:.6g} of boundary means {wanted:.3g} contacts "
                f"({_bytes(wanted)}); planargrasp samples at most {MAX_CONTACTS:,}"
            )
        count = max(1, math.ceil(wanted - 1e-12))
    count = DEFAULT_COUNT if count is None else int(count)

    u = (np.arange(count) + 0.5) * (total / count)
    k = np.clip(np.searchsorted(starts, u, side="right") - 1, 0, len(iv) - 1)
    ring = iv[k, 0].astype(np.int64)
    s = iv[k, 1] + (u - starts[k])

    points, normals, edge = _on_rings(rings, cum, ring, s)
    return Contacts(points=points, normals=normals, s=s, ring=ring, edge=edge, ring_length=lengths)


def _check_sampling(shape, count, spacing):
    """Check the arguments of :func:`sample_contacts` that say how many contacts to take."""
    if not isinstance(shape, Shape):
        raise InputError(f"shape: expected a Shape (see planargrasp.load), got {type(shape)}")
    if count is not None and spacing is not None:
        raise InputError("count and spacing: give one or the other, not both")
    if count is not None:
        integer("count", count)
    if count is not None and count > MAX_CONTACTS:
        raise InputError(
            f"count: {count:,} contacts would need {_bytes(count)}; planargrasp samples at most "
            f"{MAX_CONTACTS:,}"
        )
    if spacing is not None and not (_real(spacing) and math.isfinite(spacing) and spacing > 0):
        raise InputError(f"spacing: expected a positive finite length, got {spacing!r}")


def _on_rings(rings, cum, ring, s):
    """Return the points, inward normals and edges at arc lengths ``s`` of rings ``ring``."""
    count = len(s)
    points = np.empty((count, 2))
    normals = np.empty((count, 2))
    edge = np.empty(count, dtype=np.int64)
    for r in np.unique(ring):
        sel = ring == r
        xy, c = rings[r], cum[r]
        e = np.clip(np.searchsorted(c, s[sel], side="right") - 1, 0, len(xy) - 2)
        seg = xy[e + 1] - xy[e]
        seg_len = c[e + 1] - c[e]
        t = ((s[sel] - c[e]) / seg_len)[:, None]
        points[sel] = xy[e] + t * seg
        normals[sel] = np.stack([-seg[:, 1], seg[:, 0]], axis=1) / seg_len[:, None] + 0.0
        edge[sel] = e
    return points, normals, edge


def corner_contacts(
    shape: Shape, *, corner_angle: float = CORNER_ANGLE, step: float = 30.0
) -> Contacts:
    """Contacts at the convex corners of a shape, for fingertips that roll onto a corner.

    A round fingertip touching a convex vertex can push along any direction of the vertex's
    normal cone (between the inward normals of its two edges). Each convex corner (turning
    angle above ``corner_angle``, turning towards the material) gets contacts at the vertex
    with normals spread evenly strictly inside that cone: an odd number, about one per ``step``
    degrees, so the bisector is always one of them (one at a corner that turns by less than
    ``2 step``, three at a right angle with the default step).

    Parameters
    ----------
    shape : Shape
    corner_angle : float, default 15
        Turning angle in degrees above which a vertex is a corner (as in
        :func:`sample_contacts`).
    step : float, default 30
        About the angle in degrees between the normals offered at one corner.

    Returns
    -------
    Contacts
        In boundary order; ``s`` is the vertex's arc length, ``edge`` the edge it starts.

    Examples
    --------
    >>> import planargrasp
    >>> sq = planargrasp.load([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> c = corner_contacts(sq)
    >>> len(c), c.points[1].tolist(), c.normals[1].round(4).tolist()
    (12, [0.0, 0.0], [0.7071, 0.7071])
    """
    if not (_real(step) and math.isfinite(step) and step > 0):
        raise InputError(f"step: expected a positive angle in degrees, got {step!r}")
    rings = boundary_rings(shape)
    cum = [np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))]) for xy in rings]
    lengths = np.array([c[-1] for c in cum])
    pts, nrm, ss, rr, ee = [], [], [], [], []
    threshold = math.radians(corner_angle)
    for r, (xy, c) in enumerate(zip(rings, cum, strict=True)):
        d = np.diff(xy, axis=0)
        d_in = np.roll(d, 1, axis=0)
        cross = d_in[:, 0] * d[:, 1] - d_in[:, 1] * d[:, 0]
        turn = np.arctan2(cross, (d_in * d).sum(axis=1))
        for k in np.flatnonzero(turn > threshold):  # left turns: convex (material on the left)
            a_in = math.atan2(d_in[k, 1], d_in[k, 0]) + math.pi / 2  # inward normal, edge in
            count = 2 * math.floor(math.degrees(turn[k]) / (2 * step)) + 1  # odd: the bisector
            for j in range(1, count + 1):
                a = a_in + turn[k] * (j - 0.5) / count
                pts.append(xy[k])
                nrm.append((math.cos(a), math.sin(a)))
                ss.append(c[k])
                rr.append(r)
                ee.append(k)
    if not pts:
        empty = np.zeros((0, 2))
        return Contacts(points=empty, normals=empty, s=np.zeros(0), ring=np.zeros(0, int),
                        edge=np.zeros(0, int), ring_length=lengths)  # fmt: skip
    return Contacts(
        points=np.array(pts), normals=np.array(nrm), s=np.array(ss), ring=np.array(rr),
        edge=np.array(ee), ring_length=lengths,
    )  # fmt: skip


def join_contacts(*parts: Contacts) -> Contacts:
    """Join contact sets of one shape into one, in boundary order (by ring, then arc length).

    Examples
    --------
    >>> import planargrasp
    >>> sq = planargrasp.load([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> both = join_contacts(sample_contacts(sq, count=4), corner_contacts(sq, step=60))
    >>> len(both), both.s.round(6).tolist()[:3]
    (8, [0.0, 1.0, 2.0])
    """
    pts = np.concatenate([c.points for c in parts])
    order = np.lexsort((np.concatenate([c.s for c in parts]),
                        np.concatenate([c.ring for c in parts])))  # fmt: skip
    return Contacts(
        points=pts[order],
        normals=np.concatenate([c.normals for c in parts])[order],
        s=np.concatenate([c.s for c in parts])[order],
        ring=np.concatenate([c.ring for c in parts])[order],
        edge=np.concatenate([c.edge for c in parts])[order],
        ring_length=parts[0].ring_length,
        unit_normals=True,
    )


def _free_intervals(ring, corners, length, clearance):
    """Pieces of ``[0, length)`` farther than ``clearance`` from every corner position."""
    if len(corners) == 0 or clearance == 0:
        return [(ring, 0.0, length)]
    out = []
    cs = np.sort(corners)
    # Gaps between consecutive corners, the last one wrapping round the ring start.
    nxt = np.append(cs[1:], cs[0] + length)
    for a, b in zip(cs + clearance, nxt - clearance, strict=True):
        if b <= a:
            continue
        if b <= length:
            out.append((ring, a, b))
        elif a >= length:
            out.append((ring, a - length, b - length))
        else:
            out.append((ring, a, length))
            out.append((ring, 0.0, b - length))
    out.sort(key=lambda t: t[1])
    return out


def reachable(shape: Shape, contacts: Contacts, length: float) -> np.ndarray:
    """Tell which contacts a finger can reach from outside along the normal.

    Parameters
    ----------
    shape : Shape
    contacts : Contacts
        ``N`` contacts on the shape's boundary.
    length : float
        Approach length: the finger travels from ``p - length * n`` to ``p``.

    Returns
    -------
    (N,) bool
        True where that segment meets the part only at its end ``p``.

    Notes
    -----
    The segment is tested from ``p - 1e-7 * size * n`` outward, so touching the boundary at
    the contact itself does not count as blocked; any other contact with the part (its
    interior or its boundary: a hole's opposite wall, a concavity's far side) blocks it.
    """
    if not (math.isfinite(length) and length > 0):
        raise InputError(f"approach_length: expected a positive length, got {length!r}")
    eps = 1e-7 * shape.size
    p, n = contacts.points, contacts.normals
    segments = shapely.linestrings(np.stack([p - eps * n, p - length * n], axis=1))
    shapely.prepare(shape.geometry)
    return ~shapely.intersects(shape.geometry, segments)
