"""SVG outlines: the region bounded by a drawing's cut paths, as laser-cutter exports draw them.

Laser-cut sheets (boxes.py and the like) draw every cut as an unfilled stroke. A part outline
is a subpath closed with ``Z``, a subpath that returns to its start without one, or several
open subpaths meeting end to end (the sides of a rectangle, drawn in any direction). All of
them become polylines for :func:`planargrasp.io._regions.region_from_lines`, the chainer the
DXF reader uses: ends closer than the join tolerance are joined, and ends that nearly meet
are reported the same way.
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy.spatial import cKDTree

from planargrasp.errors import NoRegionError
from planargrasp.io._regions import (
    NEAR_GAP_FACTOR,
    SNAP_TOLERANCE,
    arrangement_faces,
    grid_spacing,
    polygonal,
    report_open_ends,
)

__all__ = ["Subpath", "default_join", "outline_lines", "outline_region", "sheet_pieces"]

#: One flattened subpath: ``(points (k, 2) in root user units, closed with Z, stroke width in
#: root user units or None when the element is not stroked)``.
Subpath = tuple[np.ndarray, bool, float | None]


def default_join(subpaths: list[Subpath], size: float) -> float:
    """Return the default join tolerance: ``SNAP_TOLERANCE * size``, or the stroke if wider.

    Two stroked ends closer than the stroke width touch on screen (their round or square caps
    overlap, and a laser's kerf is as wide), so a gap narrower than the widest stroke of an
    open subpath is not a gap a renderer shows.
    """
    widths = [w for pts, closed, w in subpaths if w is not None and not closed and len(pts) >= 2]
    return max(SNAP_TOLERANCE * size, max(widths, default=0.0))


def outline_lines(subpaths: list[Subpath], join: float) -> list[np.ndarray]:
    """Return the polylines that bound outlines.

    A subpath closed with ``Z`` is a ring; an open stroked subpath is a line (joined to the
    lines it meets end to end, or to its own start, by the region builder); an open
    unstroked one counts only when its end meets its start within ``join``.
    """
    lines = []
    for pts, closed, width in subpaths:
        if len(pts) < 2:
            continue
        if closed:
            if len(pts) >= 3:
                lines.append(pts if np.array_equal(pts[0], pts[-1]) else np.vstack([pts, pts[:1]]))
        elif width is not None or (len(pts) >= 3 and np.hypot(*(pts[0] - pts[-1])) <= join):
            lines.append(pts)
    return lines


def outline_region(subpaths: list[Subpath], size: float, join_tolerance, source, *, auto):
    """Return the region bounded by the outlines, nested even-odd, or None.

    ``None`` (only when ``auto``) means that nothing encloses area, so that the caller can
    read the drawing otherwise; on request (``auto=False``) that is a NoRegionError. Ends
    that nearly meet (wider than the join tolerance, within ``NEAR_GAP_FACTOR`` of it) are
    reported as the DXF reader reports them.
    """
    join = default_join(subpaths, size) if join_tolerance is None else float(join_tolerance)
    # ends this far apart nearly meet: 1 % of the size by default (as DXF), whatever the stroke
    near = NEAR_GAP_FACTOR * (SNAP_TOLERANCE * size if join_tolerance is None else join)
    lines = outline_lines(subpaths, join)
    widths = [w for _pts, _closed, w in subpaths if w is not None]
    geometry = sheet_pieces(lines, size, join, max(widths, default=SNAP_TOLERANCE * size))
    if geometry is None or geometry.area <= 0:
        gap = _near_gap(lines, join, near)
        if auto and gap is None:
            return None
        n_open = sum(1 for p in lines if not np.array_equal(p[0], p[-1]))
        said = (
            f"subpath ends nearly meet (gaps up to {gap:.3g} user units, over the join "
            f"tolerance {join:.3g}): join_tolerance={1.5 * gap:.3g} (--join-tolerance) closes "
            "them, stroke=True (--stroke) reads the strokes"
            if gap is not None
            else f"ends joined within {join:.3g} user units; join_tolerance= "
            "(--join-tolerance) joins wider gaps"
        )
        raise NoRegionError(
            source,
            f"reading outlines: the {len(lines) - n_open} closed paths and {n_open} open "
            f"stroked subpaths enclose no area ({said})",
        )
    report_open_ends(
        source, lines, join, geometry, size, near=near, ends="subpath ends", stacklevel=6
    )
    return geometry


def sheet_pieces(lines, size, join, kerf):
    """Return the pieces a laser cutting along ``lines`` frees, as one geometry (or None).

    Every line is a cut. The faces of the arrangement (ends joined within ``join``, noded
    on the grid) nest: a face lying in a hole of ``k`` other faces is a piece when ``k`` is
    even and scrap when it is odd (a loop inside a loop is a hole, a loop inside that an
    island). Pieces that share a cut (a puzzle, a sheet cut into strips) are kept apart by
    the ``kerf`` (the stroke width), half on each side of the shared cut, so that each is
    its own part; pieces that do not touch are exactly their faces.
    """
    faces = arrangement_faces(lines, size, join) if lines else np.zeros(0, dtype=object)
    if faces.size == 0:
        return None
    n_holes = shapely.get_num_interior_rings(faces)
    owner = np.repeat(np.arange(len(faces)), n_holes)
    rings = [
        shapely.get_interior_ring(f, k)
        for f, n in zip(faces, n_holes, strict=True)
        for k in range(n)
    ]
    holes = np.array([shapely.Polygon(r) for r in rings], dtype=object)
    depth = np.zeros(len(faces), dtype=np.int64)
    if len(holes):
        inside = shapely.point_on_surface(faces)
        pi, hi = shapely.STRtree(holes).query(inside, predicate="within")
        keep = owner[hi] != pi
        depth += np.bincount(pi[keep], minlength=len(faces))
    material = faces[depth % 2 == 0]
    if not len(material):
        return None
    grid = grid_spacing(size)
    region = shapely.coverage_union_all(material)
    if not region.is_valid:
        region = shapely.union_all(material, grid_size=grid)
    # cuts between two pieces: on the pieces' boundaries but not on the region's
    shared = shapely.difference(
        shapely.union_all(shapely.boundary(material), grid_size=grid),
        shapely.boundary(region),
        grid_size=grid,
    )
    if shared.length > kerf:
        region = shapely.difference(region, shared.buffer(kerf / 2, quad_segs=4), grid_size=grid)
    return polygonal(region)


def _near_gap(lines, join, limit):
    """Return the widest gap between open ends that nearly meet (None when none do)."""
    pieces = [p for p in lines if not np.array_equal(p[0], p[-1])]
    if not pieces or join <= 0:
        return None
    points = np.concatenate([np.stack([p[0], p[-1]]) for p in pieces])
    dist = cKDTree(points).query(points, k=2)[0][:, 1]
    near = dist[(dist > join) & (dist <= limit)]
    return float(near.max()) if len(near) else None
