"""Regions from linework, shared by the readers: end snapping, noding, odd faces, polygonal parts.

The DXF reader fills its curves here, the SVG reader its outline paths and the mesh reader its
cross-sections (:func:`region_from_lines`); :func:`polygonal` is the one way any reader (and
:func:`planargrasp.load`) takes the polygonal content out of a geometry.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from planargrasp.errors import GeometryError, PlanarGraspWarning

__all__ = [
    "GRID_TOLERANCE",
    "NEAR_GAP_FACTOR",
    "SNAP_TOLERANCE",
    "arrangement_faces",
    "chain",
    "diagonal",
    "grid_spacing",
    "leaves",
    "polygonal",
    "region_from_lines",
    "report_open_ends",
]

#: Curve ends closer than this (relative to the drawing size) are joined: CAD noise (an
#: outline whose "closed" flag is off, ends 0.6 um apart on a 516-unit drawing; gaps of 0.02
#: units on a 1300-unit sheet) closes, while a real gap of a part is far wider than 1e-4 of
#: the drawing. ``join_tolerance=`` sets it in drawing units.
SNAP_TOLERANCE = 1e-4
#: Coordinates are snapped to a grid of this spacing (relative to the size) for noding.
GRID_TOLERANCE = 1e-9


def leaves(geometry) -> Iterator:
    """Yield the non-empty points, lines and polygons inside a geometry (collections opened).

    Examples
    --------
    >>> g = shapely.from_wkt(
    ...     "GEOMETRYCOLLECTION (POINT (0 0), MULTIPOLYGON (((0 0, 1 0, 1 1, 0 0))))")
    >>> [p.geom_type for p in leaves(g)]
    ['Point', 'Polygon']
    """
    if hasattr(geometry, "geoms"):
        for g in geometry.geoms:
            yield from leaves(g)
    elif not geometry.is_empty:
        yield geometry


def polygonal(geometry) -> Polygon | MultiPolygon | None:
    """Return the polygonal content of a geometry as one Polygon or MultiPolygon, or None.

    Parameters
    ----------
    geometry : shapely geometry
        Anything: a polygon, a collection of polygons, lines and points, nested.

    Returns
    -------
    shapely.Polygon, shapely.MultiPolygon or None
        ``None`` when the geometry holds no non-empty polygon (never an empty polygon). A
        polygon, or a valid multipolygon, comes back as it is; the polygons of anything else
        are gathered (lines and points dropped) and, when each is valid, unioned (overlapping
        pieces merge). An invalid input stays invalid (a multipolygon of the pieces): nothing
        is repaired here, so that the caller can refuse it or repair it on purpose.

    Examples
    --------
    >>> two = shapely.from_wkt(
    ...     "GEOMETRYCOLLECTION (POLYGON ((0 0, 2 0, 2 2, 0 2, 0 0)), "
    ...     "POLYGON ((1 0, 3 0, 3 2, 1 2, 1 0)), LINESTRING (5 5, 6 6))")
    >>> polygonal(two).area, polygonal(shapely.Point(0, 0)) is None
    (6.0, True)
    """
    if isinstance(geometry, Polygon):
        return None if geometry.is_empty else geometry
    if isinstance(geometry, MultiPolygon) and not geometry.is_empty and geometry.is_valid:
        return geometry
    polys = [g for g in leaves(geometry) if isinstance(g, Polygon)]
    if not polys:
        return None
    if len(polys) == 1:
        return polys[0]
    if not all(shapely.is_valid(p) for p in polys):
        return MultiPolygon(polys)
    kept = [g for g in leaves(shapely.union_all(polys)) if isinstance(g, Polygon)]
    if not kept:
        return None
    return kept[0] if len(kept) == 1 else MultiPolygon(kept)


def diagonal(points) -> float:
    """Return the diagonal of the bounding box of ``(n, 2)`` points (0 when there are none)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) == 0:
        return 0.0
    return float(np.hypot(*(points.max(axis=0) - points.min(axis=0))))


def region_from_lines(lines, *, size=None, join_tolerance=None):
    """Fill the closed loops formed by polylines.

    Parameters
    ----------
    lines : sequence of (k, 2) float arrays
        Polylines (k >= 2); a closed loop repeats its first point, and a loop may also be
        made of several pieces meeting end to end.
    size : float, optional
        The drawing size that scales the tolerances; default the bounding-box diagonal of
        `lines`.
    join_tolerance : float, optional
        Ends closer than this (drawing units) are joined; default ``SNAP_TOLERANCE * size``.

    Returns
    -------
    shapely.Polygon or shapely.MultiPolygon
        The filled region, valid, possibly empty (no closed loop).

    Notes
    -----
    Ends closer than ``SNAP_TOLERANCE * size`` are merged (to the first end of their
    cluster), the lines are noded on a grid (:func:`grid_spacing`, with ``union_all``,
    which also merges repeated lines) and polygonized into faces; dangling and cut lines
    bound no face and are dropped. A face is material when the fewest curves crossed to
    reach it from outside the drawing is odd (a breadth-first search over faces that
    share an edge). When every loop is closed this is the even-odd rule: a loop inside
    a loop is a hole, a loop inside that an island, where two loops overlap the overlap
    is empty. Coincident edges count once (a loop drawn twice is one loop, and two loops
    sharing a collinear stretch are not an overlap there). A stray line drawn across a
    region (a centre line touching the outline at both ends) does not split it into
    material and hole.
    """
    faces = arrangement_faces(lines, size, join_tolerance)
    if faces.size == 0:
        return shapely.Polygon()
    grid = grid_spacing(_size_of(lines) if size is None else size)
    material = _odd_faces(faces)
    if not material.any():
        return shapely.Polygon()
    # the faces tile the plane without overlap: a coverage union is exact and fast
    region = shapely.coverage_union_all(faces[material])
    if not region.is_valid:
        region = shapely.union_all(faces[material], grid_size=grid)
    region = polygonal(region)
    return shapely.Polygon() if region is None else region


#: Open curve ends nearer than this many join tolerances to another end look like an outline
#: that does not quite close (centre lines and leaders end far from anything).
NEAR_GAP_FACTOR = 100.0


def report_open_ends(
    source, lines, tol, geometry, size, *, near=None, ends="curve ends", stacklevel=4
):
    """Report open-line ends that nearly meet another end: an outline left open was dropped.

    Parameters
    ----------
    source : str
        The file named in the message.
    lines : sequence of (k, 2) float arrays
        The polylines the region was filled from (closed ones are skipped).
    tol : float
        The join tolerance used (drawing units).
    geometry : shapely.Polygon or shapely.MultiPolygon
        The region filled with that tolerance.
    size : float
        The drawing size.
    near : float, optional
        Gaps up to this (drawing units) nearly meet; default ``NEAR_GAP_FACTOR * tol``.
    ends : str, default "curve ends"
        What the message calls the ends (``"subpath ends"`` for SVG).
    stacklevel : int, default 4
        Passed to :func:`warnings.warn`.

    Returns
    -------
    None

    Raises
    ------
    GeometryError
        Joining those gaps closes a region markedly larger than what is left and holding it:
        the gaps were in the part's outline, and the rest (its holes) would be a confidently
        wrong part.
    """
    pieces = [p for p in lines if len(p) >= 2 and np.any(p[0] != p[-1])]
    if len(pieces) < 1 or tol <= 0:
        return
    from scipy.spatial import cKDTree

    points = np.concatenate([np.stack([p[0], p[-1]]) for p in pieces])
    dist, _ = cKDTree(points).query(points, k=2)
    near = (dist[:, 1] > tol) & (dist[:, 1] <= (NEAR_GAP_FACTOR * tol if near is None else near))
    if not near.any():
        return
    gap = float(dist[near, 1].max())
    # The signature of a lost outline: joined, the gaps close a region that holds what is
    # left (its holes, or a part of it) and is markedly larger.
    joined = region_from_lines(lines, size=size, join_tolerance=1.5 * gap)
    outer = shapely.union_all(
        [shapely.Polygon(p.exterior) for p in getattr(joined, "geoms", [joined]) if not p.is_empty]
    )  # fmt: skip
    if joined.area > 1.5 * geometry.area and outer.buffer(tol).contains(geometry):
        raise GeometryError(
            source,
            f"an outline does not close (its ends are up to {gap:.3g} drawing units apart, "
            f"over the join tolerance {tol:.3g}): what is left would be its holes, refusing; "
            f"join_tolerance={gap * 1.5:.3g} (--join-tolerance) closes it",
        )
    warnings.warn(
        f"{source}: {int(near.sum())} {ends} nearly meet (gaps up to {gap:.3g} drawing "
        f"units, over the join tolerance {tol:.3g}): an outline that does not close was left "
        "out; join_tolerance= (--join-tolerance) above the gap closes it",
        PlanarGraspWarning,
        stacklevel=stacklevel,
    )


def _size_of(lines):
    return diagonal(np.concatenate([np.asarray(p, dtype=float).reshape(-1, 2) for p in lines]))


def arrangement_faces(lines, size=None, join_tolerance=None):
    """Return the bounded faces of the arrangement of lines (ends joined, noded on the grid)."""
    pieces = [np.asarray(p, dtype=float).reshape(-1, 2) for p in lines]
    pieces = [p for p in pieces if len(p) >= 2]
    empty = np.zeros(0, dtype=object)
    if not pieces:
        return empty
    if size is None:
        size = _size_of(pieces)
    if not size > 0.0:
        return empty
    grid = grid_spacing(size)
    join = SNAP_TOLERANCE * size if join_tolerance is None else float(join_tolerance)
    pieces = _snap_ends(pieces, join)
    pieces = [p for p in pieces if np.any(p != p[0])]
    if not pieces:
        return empty
    geoms = shapely.linestrings(
        np.concatenate(pieces), indices=np.repeat(np.arange(len(pieces)), [len(p) for p in pieces])
    )
    noded = shapely.union_all(geoms, grid_size=grid)
    faces = shapely.get_parts(shapely.polygonize(shapely.get_parts(noded)))
    return faces[shapely.area(faces) > 0.0]


def grid_spacing(size):
    """Return the snapping grid for a drawing of this size: a power of ten.

    Parameters
    ----------
    size : float
        The drawing size (bounding-box diagonal), > 0.

    Returns
    -------
    float
        The largest power of ten not above ``GRID_TOLERANCE * size``, so that round
        coordinates (integers, millimetre decimals) are kept exactly.
    """
    return 10.0 ** math.floor(math.log10(GRID_TOLERANCE * size))


def chain(pieces: list[np.ndarray]) -> np.ndarray:
    """Join edge pieces in path order, reversing a piece when its far end meets the chain."""
    pieces = [p for p in pieces if len(p) >= 1]
    if not pieces:
        return np.empty((0, 2))
    first = pieces[0]
    if len(pieces) > 1:
        nxt = pieces[1]
        d_end = min(np.hypot(*(first[-1] - nxt[0])), np.hypot(*(first[-1] - nxt[-1])))
        d_start = min(np.hypot(*(first[0] - nxt[0])), np.hypot(*(first[0] - nxt[-1])))
        if d_start < d_end:
            first = first[::-1]
    out = [first]
    end = first[-1]
    for piece in pieces[1:]:
        if np.hypot(*(piece[-1] - end)) < np.hypot(*(piece[0] - end)):
            piece = piece[::-1]
        out.append(piece)
        end = piece[-1]
    return np.concatenate(out)


def _snap_ends(pieces: list[np.ndarray], tol: float) -> list[np.ndarray]:
    """Merge polyline ends closer than `tol` to the first end of their cluster."""
    from scipy.sparse import coo_array  # scipy is imported when a drawing needs it
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    ends = np.concatenate([np.stack([p[0], p[-1]]) for p in pieces])
    pairs = cKDTree(ends).query_pairs(tol, output_type="ndarray")
    if len(pairs) == 0:
        return pieces
    n = len(ends)
    graph = coo_array((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    first = np.full(labels.max() + 1, n)
    np.minimum.at(first, labels, np.arange(n))
    snapped = ends[first[labels]]
    out = []
    for i, p in enumerate(pieces):
        p = p.copy()
        p[0] = snapped[2 * i]
        p[-1] = snapped[2 * i + 1]
        out.append(p)
    return out


def _odd_faces(faces: np.ndarray) -> np.ndarray:
    """(F,) bool: faces an odd number of edge crossings away from the outside.

    Faces from ``polygonize`` share their edges' coordinates exactly, so two faces are
    neighbours when a ring segment of one is a ring segment of the other; a segment of
    one face only borders the outside.
    """
    n = len(faces)
    rings, ring_face = shapely.get_rings(faces, return_index=True)
    xy, ring_of = shapely.get_coordinates(rings, return_index=True)
    same = ring_of[1:] == ring_of[:-1]
    a, b = xy[:-1][same], xy[1:][same]
    face_of = ring_face[ring_of[:-1][same]]
    swap = (a[:, 0] > b[:, 0]) | ((a[:, 0] == b[:, 0]) & (a[:, 1] > b[:, 1]))
    lo = np.where(swap[:, None], b, a)
    hi = np.where(swap[:, None], a, b)
    keys = np.column_stack([lo, hi])
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    order = np.argsort(inverse, kind="stable")
    grouped = inverse[order]
    first = np.flatnonzero(np.r_[True, grouped[1:] != grouped[:-1]])
    k = counts[grouped[first]]
    # node 0 is the outside, face i is node i + 1
    outside = face_of[order[first[k == 1]]] + 1
    pair = first[k >= 2]
    left = face_of[order[pair]] + 1
    right = face_of[order[pair + 1]] + 1
    rows = np.concatenate([np.zeros(len(outside), dtype=np.int64), left])
    cols = np.concatenate([outside, right])
    from scipy.sparse import coo_array
    from scipy.sparse.csgraph import shortest_path

    graph = coo_array((np.ones(len(rows)), (rows, cols)), shape=(n + 1, n + 1)).tocsr()
    depth = shortest_path(graph, directed=False, unweighted=True, indices=0)[1:]
    finite = np.isfinite(depth)
    return finite & (np.where(finite, depth, 0).astype(np.int64) % 2 == 1)
