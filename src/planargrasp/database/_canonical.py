"""Canonical forms of part outlines: plan each distinct part once, map its grasps to copies.

A part's canonical form is its outline moved so that its area centroid is at the origin and
turned to an orientation read from the outline's own geometry:

1. **Principal axes.** The second moments of area about the centroid give two principal
   axes; the major one (largest second moment along it) becomes +x, the other +y (a proper
   rotation). The sign of the major axis is fixed by the third moment: ``integral x^3 dA > 0``
   in the canonical frame. With mirroring allowed (``--mirror-equal``) the frame may also be
   reflected, the sign of y fixed by ``integral y^3 dA > 0``.
2. **Isotropic inertia** (the two second moments equal to a relative :data:`ISOTROPY`:
   squares, regular polygons, discs, every part with a 3-fold or higher rotational symmetry)
   has no principal axis: the vertex farthest from the centroid goes on +x instead.
3. **Ties.** Where a rule does not decide (a third moment near 0, several farthest vertices),
   every candidate orientation is kept. The part's canonical form is the first candidate by
   the strict thresholds; a new part is compared, in each of its candidate orientations by
   looser thresholds (so that a rounding error cannot move a copy to the other side of a
   threshold), with the canonical form of every stored part of the same bucket.

Two parts are equal when, for one of those orientations refined by the orthogonal
least-squares fit of the new part's vertices onto the stored part's (rounded coordinates turn
principal axes slightly), the stored outline mapped onto the new one is within a symmetric
Hausdorff distance of :data:`TOLERANCE` times the stored part's radius (largest
centroid-to-vertex distance), and their areas, perimeters and principal second moments agree.
The bucket (number of vertices of each ring, sorted) only narrows the search; the outlines
themselves are always compared. When the fit matches every edge to an edge, the largest
displacement of matched vertices bounds that Hausdorff distance (see :func:`_vertex_bound`)
and decides without measuring the outlines when it is within the tolerance; otherwise
shapely measures them.

A part equal to a stored one is stored as its *alias*, with the transform ``x -> A x + t``
(A orthogonal: a rotation, or a reflection with ``--mirror-equal``) that maps the planned
part onto it. Its grasps are the planned ones mapped: points by ``A x + t``, normals by
``A n``, the torque reference point with them (the torque scale is the same); verdicts are
decided again with the exact kernel on the mapped (rounded) coordinates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely

#: Relative Hausdorff distance (of the part's radius) under which two outlines are equal:
#: a file's coordinates rounded to 6 or 7 significant digits still give equal copies.
TOLERANCE = 1e-6

#: Relative difference of the principal second moments under which inertia is isotropic.
ISOTROPY = 1e-2

#: Relative third moment (of area * radius^3) under which its sign does not decide.
SKEW = 1e-4

#: Relative gap (of the radius) under which two vertices tie for the farthest.
TIE = 1e-5

#: How much looser the thresholds are for the candidates of a new part than for the
#: canonical form of a stored one.
LOOSE = 10.0


@dataclass(frozen=True)
class Canonical:
    """A part outline's canonical form and what is compared before it.

    Parameters
    ----------
    center : (2,) float
        Area centroid.
    radius : float
        Largest distance from the centroid to a vertex.
    bucket : str
        Ring vertex counts, sorted (parts of different buckets are never equal).
    invariants : (5,) float
        Area, perimeter, the two principal second moments, radius: equal parts agree.
    frames : tuple of (2, 2) float
        The canonical orientation (one frame, by the strict thresholds): ``F`` maps a
        centred point to canonical coordinates.
    geometry : shapely geometry
        The part's outline (as stored).
    edges : tuple of two (E, 2) float
        Every ring edge's start and end about the centroid (the starts are the vertices).
    moments : dict
        Area, second and third moments about the centroid (:func:`_moments`).
    next_vertex : (E,) int
        The vertex after each vertex in its ring (rows of ``edges``).
    """

    center: np.ndarray
    radius: float
    bucket: str
    invariants: np.ndarray
    frames: tuple
    geometry: object
    edges: tuple = field(default=(), compare=False, repr=False)
    moments: dict = field(default_factory=dict, compare=False, repr=False)
    next_vertex: np.ndarray | None = field(default=None, compare=False, repr=False)

    def outline(self, frame) -> object:
        """Return the outline centred and turned by ``frame`` (canonical coordinates)."""
        c, f = self.center, np.asarray(frame)
        return shapely.transform(self.geometry, lambda xy: (xy - c) @ f.T)


def _rings(geometry) -> list[np.ndarray]:
    polys = list(getattr(geometry, "geoms", [geometry]))
    out = []
    for p in polys:
        out.append(np.asarray(p.exterior.coords))
        out.extend(np.asarray(r.coords) for r in p.interiors)
    return out


def _edges(rings, c) -> tuple[np.ndarray, np.ndarray]:
    """Every ring edge ``(start, end)`` about ``c``, all rings stacked: ``(E, 2)`` each."""
    return (np.vstack([r[:-1] for r in rings]) - c, np.vstack([r[1:] for r in rings]) - c)


def _moments(edges) -> dict[str, float]:
    """Area moments of the edges' region up to the third (Green's theorem, holes clockwise)."""
    (x, y), (x1, y1) = edges[0].T, edges[1].T
    cr = x * y1 - x1 * y
    terms = np.stack([
        cr,
        cr * (x * x + x * x1 + x1 * x1),
        cr * (y * y + y * y1 + y1 * y1),
        cr * (x * y1 + 2 * x * y + 2 * x1 * y1 + x1 * y),
        cr * (x + x1) * (x * x + x1 * x1),
        cr * (x * x * (3 * y + y1) + 2 * x * x1 * (y + y1) + x1 * x1 * (y + 3 * y1)),
        cr * (y * y * (3 * x + x1) + 2 * y * y1 * (x + x1) + y1 * y1 * (x + 3 * x1)),
        cr * (y + y1) * (y * y + y1 * y1),
    ]).sum(axis=1) / [2, 12, 12, 24, 20, 60, 60, 20]  # fmt: skip
    names = ("a", "xx", "yy", "xy", "xxx", "xxy", "xyy", "yyy")
    return dict(zip(names, terms.tolist(), strict=True))


def _third(m, frame) -> tuple[float, float]:
    """``(integral x^3, integral y^3)`` in the frame (rows: the canonical axes).

    The cubic forms of the third moments ``m`` (:func:`_moments`), times the frame's
    determinant (the integrals of the mapped outline by Green's theorem: a reflection
    reverses its orientation).
    """
    (a, b), (c, d) = frame[0].tolist(), frame[1].tolist()
    det = a * d - b * c
    xxx, xxy, xyy, yyy = m["xxx"], m["xxy"], m["xyy"], m["yyy"]

    def cube(u, v):
        return u**3 * xxx + 3 * u * u * v * xxy + 3 * u * v * v * xyy + v**3 * yyy

    return det * cube(a, b), det * cube(c, d)


_MIRROR = np.diag([1.0, -1.0])


def _signed(frames, m, scale, skew, mirror, axis) -> list:
    """Fix the sign of one canonical axis by its third moment (both signs on a tie)."""
    out = []
    flip = np.diag([-1.0, -1.0]) if axis == 0 else _MIRROR
    for f in frames:
        if axis == 1 and not mirror:
            out.append(f)
            continue
        m3 = _third(m, f)[axis]
        if m3 > skew * scale:
            out.append(f)
        elif m3 < -skew * scale:
            out.append(flip @ f)
        else:
            out += [f, flip @ f]
    return out


def _frames(edges, m, radius, strict: bool, mirror: bool) -> list[np.ndarray]:
    """Candidate frames by the axis rule and (isotropic inertia) the farthest-vertex rule.

    Strict (a stored part's canonical form): the axis rule when the inertia is anisotropic,
    else the vertex rule. Loose (a new part's candidates): both wherever a copy rounded the
    other way could be on the other side of a threshold.
    """
    k = 1.0 if strict else LOOSE
    lam, e1 = _principal(m)
    aniso = (lam[1] - lam[0]) / max(lam[1] + lam[0], 1e-300)
    scale = abs(m["a"]) * radius**3
    frames: list[np.ndarray] = []
    if aniso >= ISOTROPY / k:
        frame = np.array([e1, [-e1[1], e1[0]]])
        frames = _signed([frame], m, scale, SKEW * k, mirror, 0)
    if aniso < ISOTROPY * k and not (strict and frames):
        xy = edges[0]
        dist = np.hypot(*xy.T)
        tied = xy[dist >= dist.max() - TIE * k * radius]
        for v in tied[:1] if strict else tied:
            ux, uy = v / math.hypot(*v)
            frames.append(np.array([[ux, uy], [-uy, ux]]))
    return _signed(frames, m, scale, SKEW * k, mirror, 1)


def canonical(geometry, *, mirror: bool = False) -> Canonical:
    """Return the canonical form of an outline (see the module's notes).

    Parameters
    ----------
    geometry : shapely Polygon or MultiPolygon
        A validated outline (exteriors counter-clockwise, holes clockwise).
    mirror : bool, default False
        Also allow reflections (mirrored parts equal).

    Returns
    -------
    Canonical
        Its :attr:`~Canonical.frames` are the strict ones; :func:`candidates` gives the
        loose ones of a new part.
    """
    geometry = shapely.orient_polygons(geometry)  # exteriors counter-clockwise: area > 0
    rings = _rings(geometry)
    centroid = geometry.centroid
    c = np.array([centroid.x, centroid.y])
    edges = _edges(rings, c)
    m = _moments(edges)
    radius = float(np.hypot(*edges[0].T).max())
    lam, _ = _principal(m)
    invariants = np.array([abs(m["a"]), geometry.length, lam[0], lam[1], radius])
    bucket = ",".join(str(n) for n in sorted(len(r) - 1 for r in rings))
    frames = _frames(edges, m, radius, strict=True, mirror=mirror)
    nxt = _next_vertex([len(r) - 1 for r in rings])
    return Canonical(c, radius, bucket, invariants, tuple(frames[:1]), geometry, edges, m, nxt)


def _principal(m) -> tuple[tuple[float, float], np.ndarray]:
    """Return the principal second moments ``(least, largest)`` and the major axis (unit).

    The closed form of the symmetric 2 x 2 eigenproblem (a LAPACK call costs more than the
    whole rest of a small part's canonical form); the axis is defined up to its sign, which
    :func:`_signed` fixes.
    """
    xx, yy, xy = m["xx"], m["yy"], m["xy"]
    half, mean = 0.5 * (xx - yy), 0.5 * (xx + yy)
    r = math.hypot(half, xy)
    lam = (mean - r, mean + r)
    if r == 0.0:
        return lam, np.array([1.0, 0.0])
    # the major eigenvector, from the better conditioned of the two equivalent forms
    if half >= 0:
        v = (half + r, xy)
    else:
        v = (xy, r - half)
    n = math.hypot(*v)
    return lam, np.array([v[0] / n, v[1] / n])


def candidates(form: Canonical, *, mirror: bool) -> list[np.ndarray]:
    """Return every candidate frame of a part by the loose thresholds."""
    edges, m = form.edges, form.moments
    if not m:  # a form built by hand
        edges = _edges(_rings(form.geometry), form.center)
        m = _moments(edges)
    return _frames(edges, m, form.radius, strict=False, mirror=mirror)


#: Up to this many vertex pairs the nearest vertices are found by comparing all pairs.
_BRUTE_PAIRS = 250_000


def _fit(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Return ``(near, R)``: the rotation ``R`` closest to ``R q_i = p_near(i)`` (least squares).

    The correspondence ``near`` is each ``q_i``'s nearest ``p``; ``R`` is None if that is not
    one to one.
    """
    if len(p) * len(q) <= _BRUTE_PAIRS:  # a few hundred vertices: all pairs, no scipy import
        d = (q * q).sum(1)[:, None] - 2.0 * q @ p.T + (p * p).sum(1)[None, :]
        near = np.argmin(d, axis=1)
    else:
        from scipy.spatial import cKDTree

        _, near = cKDTree(p).query(q)
    if len(set(near.tolist())) != len(q):
        return near, None
    # the proper rotation closest to the cross-covariance M (2-D Kabsch, in closed form)
    (m00, m01), (m10, m11) = (p[near].T @ q).tolist()
    angle = math.atan2(m10 - m01, m00 + m11)
    c, s = math.cos(angle), math.sin(angle)
    return near, np.array([[c, -s], [s, c]])


def match(new: Canonical, stored: Canonical, *, mirror: bool, tol: float = TOLERANCE):
    """Return the transform ``(A, t)`` mapping ``stored`` onto ``new`` if they are equal, else None.

    Each candidate orientation of ``new`` is refined by the orthogonal fit of its vertices to
    the stored part's (so that the rounding of a file's coordinates, which turns principal
    axes slightly, does not matter), then the outlines are compared.

    Parameters
    ----------
    new, stored : Canonical
        The new part and a stored (planned) part, from :func:`canonical`.
    mirror : bool
        Allow a reflection.
    tol : float, default :data:`TOLERANCE`
        Relative Hausdorff distance (of the stored part's radius).

    Returns
    -------
    tuple of ((2, 2) float, (2,) float) or None
        ``x_new = A @ x_stored + t`` for every point of the stored part.
    """
    if new.bucket != stored.bucket:
        return None
    rtol = max(1e-6, 1e3 * tol)
    if not all(
        abs(x - y) <= rtol * abs(y)
        for x, y in zip(new.invariants.tolist(), stored.invariants.tolist(), strict=True)
    ):  # np.allclose(..., atol=0) without its cost (most candidates stop here)
        return None
    f_s = stored.frames[0]
    q = _centred_vertices(stored)
    p = _centred_vertices(new)
    limit = tol * stored.radius
    for frame in candidates(new, mirror=mirror):
        proper = _det(frame) * _det(f_s) > 0
        if not mirror and not proper:
            continue
        # coarse: stored canonical -> new canonical is the identity; refine on the vertices
        coarse = frame.T @ f_s
        near, r = _fit(p, q @ coarse.T)
        if r is None:
            continue
        a = r @ coarse
        t = new.center - a @ stored.center
        if _vertex_bound(new, stored, near, q @ a.T, p) <= limit:
            return a, t
        mapped = shapely.transform(stored.geometry, lambda xy, a=a, t=t: xy @ a.T + t)
        if shapely.hausdorff_distance(mapped.boundary, new.geometry.boundary) <= limit:
            return a, t
    return None


def _det(f) -> float:
    return float(f[0, 0] * f[1, 1] - f[0, 1] * f[1, 0])


def _centred_vertices(form: Canonical) -> np.ndarray:
    """Every ring's vertices (closing vertex left out), stacked, about the centroid."""
    if form.edges:
        return form.edges[0]
    return np.vstack([r[:-1] for r in _rings(form.geometry)]) - form.center


def _ring_next(form: Canonical) -> np.ndarray:
    """``nxt[i]``: the vertex after vertex ``i`` in its ring (the order of the stacked rows)."""
    if form.next_vertex is not None:
        return form.next_vertex
    return _next_vertex([len(r) - 1 for r in _rings(form.geometry)])


def _next_vertex(sizes) -> np.ndarray:
    idx = np.arange(sum(sizes))
    nxt = idx + 1
    start = 0
    for n in sizes:
        nxt[start + n - 1] = start
        start += n
    return nxt


def _vertex_bound(new, stored, near, mapped, p) -> float:
    """Return an upper bound of the Hausdorff distance of the mapped stored outline to the new.

    ``near[i]`` is the new part's vertex matched to the stored part's vertex ``i`` (one to
    one), ``mapped`` the stored vertices about the new part's centroid, ``p`` the new ones.
    When every stored edge ``(i, next i)`` is matched to an edge of the new part (either
    way round), each point ``(1 - s) a + s b`` of a mapped edge is within
    ``(1 - s) |a - a'| + s |b - b'|`` of the point ``(1 - s) a' + s b'`` of its matched edge,
    and the other way round: the largest vertex displacement bounds the distance both ways.
    Otherwise inf (the caller measures the outlines).
    """
    nq, np_ = _ring_next(stored), _ring_next(new)
    a, b = near, near[nq]
    if not np.all((np_[a] == b) | (np_[b] == a)):
        return math.inf
    d = mapped - p[near]
    return float(np.sqrt((d * d).sum(axis=1)).max())
