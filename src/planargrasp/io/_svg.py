"""The SVG reader: the filled regions of an SVG file as one shapely geometry, user units, y up.

This private module is the only place that touches :mod:`svgelements`; the rest of the
package sees :func:`read_svg` alone.
"""

from __future__ import annotations

import io
import math
import re
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from os import PathLike

import numpy as np
import shapely
import svgelements as se
from shapely import affinity
from shapely.geometry import LineString, MultiPolygon, Polygon

from planargrasp.errors import InputError, NoRegionError, PlanarGraspWarning, ShapeLoadError
from planargrasp.io._regions import polygonal
from planargrasp.io._svg_checks import (  # noqa: F401 (the limits are documented here)
    MAX_SVG_DEPTH,
    MAX_SVG_ELEMENTS,
    check_expansion,
    check_finite,
)
from planargrasp.io._svg_checks import local_name as _local
from planargrasp.io._svg_outlines import outline_region
from planargrasp.io._units import CSS_UNITS, mm_per

__all__ = ["read_svg", "CHORD_TOLERANCE", "SNAP_FRACTION"]

#: Largest distance between a flattened chord and the true curve, as a fraction of the
#: diagonal of the drawing's bounding box.
CHORD_TOLERANCE = 1e-4

#: Coordinates are snapped to a grid no coarser than this fraction of the drawing's
#: diagonal (rounded down to a power of ten) before the rings are noded.
SNAP_FRACTION = 1e-6

_SVG_NS = "http://www.w3.org/2000/svg"

#: Containers whose content is never rendered in place (only through references).
_NOT_RENDERED = {
    "symbol", "clipPath", "mask", "pattern", "marker", "linearGradient", "radialGradient",
    "filter", "defs",
}  # fmt: skip

_LENGTH = re.compile(r"^\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*([a-zA-Z%]*)\s*$")

_CAPS = {"butt": "flat", "round": "round", "square": "square"}
_JOINS = {"miter": "mitre", "miter-clip": "mitre", "arcs": "mitre", "round": "round",
          "bevel": "bevel"}  # fmt: skip

_MAX_POINTS_PER_SEGMENT = 20_000


@dataclass(frozen=True)
class _Item:
    """One drawable element: its local segments, transform and paint."""

    segments: list
    matrix: np.ndarray  # (2, 3) affine, local -> root user units (y down)
    filled: bool
    evenodd: bool
    stroked: bool
    stroke_width: float  # local units
    cap: str
    join: str
    miter_limit: float


def read_svg(
    path: str | PathLike,
    *,
    stroke: bool | float = False,
    ppi: float = 96.0,
    outlines: bool | None = None,
    page: bool = True,
    join_tolerance: float | None = None,
) -> tuple[Polygon | MultiPolygon, str, float]:
    """Read the filled region of an SVG file.

    Parameters
    ----------
    path : str or path-like
        The SVG file.
    stroke : bool or float, default False
        ``False``: only fills count; elements with ``fill="none"`` are skipped.
        ``True``: every painted stroke is also thickened into an outline (its centre line
        buffered by half the stroke width, in the element's own coordinates, so skew and
        non-uniform scale shape the stroke as they do on screen) and unioned in.
        A positive number: like ``True``, but every unfilled or stroked element is thickened
        with this stroke width, in root user units (whatever its own stroke says).
    ppi : float, default 96.0
        Pixels per inch used for ``px`` lengths (CSS says 96).
    outlines : bool, optional
        Read the paths of the drawing as cuts, as a laser cuts them, whatever their paint:
        what laser-cutter and CAD exports draw, unfilled strokes. Closed subpaths (and open
        stroked ones, joined end to end) bound faces; a face in the holes of an even number
        of others is a piece (a loop inside a loop is a hole), and pieces sharing a cut are
        separate parts (``planargrasp.io._svg_outlines.sheet_pieces``). ``None``
        (default) does so when the drawing has no filled element but its strokes enclose
        area (with a warning saying so); ``False`` never.
    page : bool, default True
        Keep what a renderer shows: the drawing clipped to the page (the viewBox, else the
        width and height), with a warning when something was cut; ``False`` reads the whole
        drawing.
    join_tolerance : float, optional
        Reading outlines, subpath ends closer than this (user units) are joined: a subpath
        whose end meets its start is closed, and open stroked subpaths meeting end to end
        are chained into one outline, as the DXF reader joins curve ends. Default
        ``SNAP_TOLERANCE * size`` (1e-4 of the drawing's diagonal), or the widest stroke of
        an open subpath when that is wider (ends a stroke width apart touch on screen).
        Refused when the drawing is not read as outlines.

    Returns
    -------
    geometry : shapely.Polygon or shapely.MultiPolygon
        The union of every filled element, valid, in the SVG's user units (the ``viewBox``
        coordinates) with the y axis flipped (``y_up = -y_svg``). Not oriented.
    declared_unit : str
        The physical unit of the root ``width`` (or ``height``): one of ``"mm"``, ``"cm"``,
        ``"in"``, ``"pt"``, ``"pc"``, ``"px"`` (``"px"`` when absent or unitless).
    mm_per_unit : float
        Millimetres per user unit, from ``width``/``height`` against the ``viewBox``
        (``25.4 / ppi`` per user unit when there is no physical size).

    Raises
    ------
    planargrasp.errors.ShapeLoadError
        The file is missing, unreadable, empty, not XML or not an SVG document.
    planargrasp.errors.NoRegionError
        The file draws no filled region of positive area.
    planargrasp.errors.InputError
        ``stroke`` or ``ppi`` is not valid.

    Notes
    -----
    Curves (quadratic and cubic Béziers, elliptical arcs, circles, ellipses, rounded
    rectangle corners) are flattened into chords so that no chord is farther than
    ``CHORD_TOLERANCE = 1e-4`` times the diagonal of the drawing's bounding box from the true
    curve; the number of chords per segment comes from the bound
    ``max|B''| h**2 / 8`` on the interpolation error.

    Each element is filled as SVG fills it: every subpath is closed (explicitly or
    implicitly), the rings are snapped to a grid (``set_precision``, no coarser than
    ``SNAP_FRACTION = 1e-6`` of the diagonal) and noded, the faces of the arrangement are
    built with ``polygonize``, and a face is kept when its winding number (at a point inside
    it) is non-zero (``fill-rule="nonzero"``) or odd (``fill-rule="evenodd"``). The part is
    the union of every element. Transforms (nested groups, ``use``, skew, non-uniform scale)
    are applied exactly; content of ``defs``, ``symbol``, ``clipPath``, ``mask``, ``pattern``
    and ``marker`` is drawn only through ``use``. Elements with ``display: none``,
    ``visibility: hidden`` or a fully transparent fill are not filled. Clipping and masking
    are not applied, and text is not drawn.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "sq.svg").write_text(
    ...     '<svg xmlns="http://www.w3.org/2000/svg" width="20mm" height="20mm" '
    ...     'viewBox="0 0 10 10"><rect x="1" y="1" width="4" height="2"/></svg>')
    >>> geometry, unit, mm_per_unit = read_svg(d / "sq.svg")
    >>> geometry.area, geometry.bounds, unit, mm_per_unit
    (8.0, (1.0, -3.0, 5.0, -1.0), 'mm', 2.0)
    """
    stroke_mode, stroke_override = _check_stroke(stroke)
    if not (isinstance(ppi, int | float) and math.isfinite(ppi) and ppi > 0):
        raise InputError(f"ppi must be a positive finite number, got {ppi!r}")
    source = str(path)
    root = _read_xml(path, source)
    unit, mm_per_unit, page_box = _prepare_root(root, ppi)
    items = _parse(root, ppi, source)
    if not page:
        page_box = None
    if page_box is not None:
        items = _on_page_items(items, page_box, source)
    region = _region(items, outlines, stroke_mode, stroke_override, join_tolerance, source)
    return _on_page(region, page_box, source), unit, mm_per_unit


def _region(items, outlines, stroke_mode, stroke_override, join_tolerance, source):
    """Return the drawing's region: its outlines (as cuts) or its fills and strokes."""
    region = None
    auto = outlines is None and not stroke_mode and not any(item.filled for item in items)
    if outlines or (auto and any(item.stroked for item in items)):
        region = _outline_region(items, source, join_tolerance, auto=not outlines)
        if region is not None and not outlines:
            warnings.warn(
                f"{source}: no filled element: reading its closed stroked paths as outlines "
                "(nested even-odd; outlines=False or --stroke to read it otherwise)",
                PlanarGraspWarning,
                stacklevel=5,
            )
    if region is None:
        if join_tolerance is not None:
            raise InputError(
                f"join_tolerance: applies to SVG outlines only, and {source} is read by its "
                "fills (outlines=True, --outlines, reads its paths as outlines)"
            )
        region = _filled_region(items, stroke_mode, stroke_override, source)
    return region


def _parse(root, ppi, source):
    """Return the drawable items of a prepared root (never-rendered content hidden)."""
    _hide_unrendered(root)
    try:
        svg = se.SVG.parse(io.BytesIO(ET.tostring(root)), reify=False, ppi=ppi)
        return _collect(svg)
    except Exception as exc:  # svgelements raises many kinds on malformed attributes
        raise ShapeLoadError(source, f"cannot interpret the SVG content ({exc})") from exc


def _filled_region(items, stroke_mode, stroke_override, source):
    """Return the union of the filled items and (with ``stroke``) the thickened strokes."""
    stroked_items = []
    if stroke_mode:
        for item in items:
            if stroke_override is not None and (item.stroked or not item.filled):
                stroked_items.append(item)
            elif stroke_override is None and item.stroked:
                stroked_items.append(item)
    filled_items = [item for item in items if item.filled]
    if not filled_items and not stroked_items:
        _refuse_unfilled(items, stroke_mode, source)
    tol = CHORD_TOLERANCE * _diagonal(filled_items + stroked_items)
    if not tol > 0:
        raise NoRegionError(source, "the drawn elements have zero extent")
    grid = 10.0 ** math.floor(math.log10(tol * SNAP_FRACTION / CHORD_TOLERANCE))

    pieces = []
    for item in filled_items:
        rings = [_ring(pts) for pts, _closed in _flatten(item, tol) if len(pts) >= 3]
        if rings:
            pieces.append(_fill(rings, item.evenodd, grid))
    for item in stroked_items:
        pieces.append(_stroke(item, tol, grid, stroke_override))
    pieces = [p for p in pieces if not p.is_empty]
    geometry = polygonal(shapely.union_all(pieces)) if pieces else None
    if geometry is None or geometry.area <= 0:
        hint = (
            "; unfilled (stroke-only) elements were skipped, stroke=True (--stroke) would "
            "thicken them"
            if not stroke_mode and any(not item.filled for item in items)
            else ""
        )
        raise NoRegionError(source, f"the filled elements enclose no area{hint}")
    return geometry


def _refuse_unfilled(items, stroke_mode, source):
    """Raise the NoRegionError of a drawing with nothing to fill (and say what would)."""
    if not items:
        raise NoRegionError(source, "the SVG draws no shape element (path, rect, circle, ...)")
    if not stroke_mode:
        raise NoRegionError(
            source,
            "no filled region: the drawing has only unfilled (stroke-only) elements; "
            "stroke=True (--stroke) would thicken their strokes into outlines",
        )
    raise NoRegionError(
        source,
        "no filled region and no painted stroke; stroke=<width> (--stroke WIDTH) would "
        "thicken the centre lines of the unfilled elements",
    )


#: Share of the drawn area cut at the page edge above which loading says so (below it, the
#: cut is a curve flattened a hair past the edge, as icons often are).
PAGE_WARN_FRACTION = 1e-4


def _on_page(geometry, page_box, source):
    """Keep what a renderer shows: the drawing clipped to the page, and say what was cut."""
    if page_box is None:
        return geometry
    x0, y0, x1, y1 = page_box
    page = shapely.box(x0, -y1, x1, -y0)  # y up
    # curves flattened against the page edge may cross it by the chord tolerance: on the page
    slack = CHORD_TOLERANCE * math.hypot(x1 - x0, y1 - y0)
    bx0, by0, bx1, by1 = geometry.bounds
    if bx0 >= x0 - slack and bx1 <= x1 + slack and by0 >= -y1 - slack and by1 <= -y0 + slack:
        return geometry  # all on the page: unchanged
    shown = polygonal(shapely.intersection(geometry, page))
    if shown is None or shown.area <= 0:
        raise NoRegionError(
            source, "everything drawn lies outside the page (page=False, --whole-drawing, "
            "reads the whole drawing)"
        )  # fmt: skip
    lost = 1.0 - shown.area / geometry.area
    if lost > PAGE_WARN_FRACTION:
        warnings.warn(
            f"{source}: {100 * lost:.3g} % of the drawn area lies outside the page and was "
            "left out, as a renderer shows it (page=False, --whole-drawing, keeps it)",
            PlanarGraspWarning,
            stacklevel=4,
        )
    return shown


# --------------------------------------------------------------------------- input


def _check_stroke(stroke):
    if isinstance(stroke, bool | np.bool_):
        return bool(stroke), None
    if isinstance(stroke, int | float) and math.isfinite(stroke) and stroke > 0:
        return True, float(stroke)
    raise InputError(f"stroke must be True, False or a positive stroke width, got {stroke!r}")


def _read_xml(path, source):
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise ShapeLoadError(source, f"cannot read the file ({exc.strerror or exc})") from exc
    if not data.strip():
        raise ShapeLoadError(source, "the file is empty")
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise ShapeLoadError(source, f"malformed XML ({exc})") from exc
    if _local(root.tag) != "svg":
        raise ShapeLoadError(
            source, f"not an SVG document (the root element is <{_local(root.tag)}>, not <svg>)"
        )
    check_expansion(root, source)
    check_finite(root, source)
    return root


def _length(text):
    """Return ``(value, unit)`` of an SVG length, or ``None`` when absent or unreadable."""
    if text is None:
        return None
    match = _LENGTH.match(text)
    if match is None:
        return None
    value = float(match.group(1))
    return (value, match.group(2).lower()) if math.isfinite(value) else None


def _prepare_root(root, ppi):
    """Record the root's physical size and remove the viewport mapping.

    After this the content parses in plain user units: the root viewport is set to the
    viewBox size (so percentages still resolve), and no viewBox transform is applied.

    Returns
    -------
    unit : str
    mm_per_unit : float
    page : (4,) float or None
        The page in user units (y down): the viewBox, else the width and height.
    """
    px_mm = mm_per("px", ppi=ppi)
    width = _length(root.get("width"))
    height = _length(root.get("height"))
    box = None
    if root.get("viewBox"):
        try:
            box = [float(v) for v in root.get("viewBox").replace(",", " ").split()]
        except ValueError:
            box = None
        if box is not None and (len(box) != 4 or not all(map(math.isfinite, box))):
            box = None
        if box is not None and (box[2] <= 0 or box[3] <= 0):
            box = None

    def physical(length):
        # millimetres of an absolute length; None for %, em, ex or missing
        if length is None or length[0] <= 0:
            return None
        value, unit = length
        if unit in ("", "px"):
            return value * px_mm, "px"
        if unit in CSS_UNITS:
            return value * mm_per(unit), unit if unit != "q" else "mm"
        return None

    pw, ph = physical(width), physical(height)
    unit = (pw or ph or (None, "px"))[1]
    if box is None:
        mm_per_unit = px_mm
    else:
        scales = []
        if pw is not None:
            scales.append(pw[0] / box[2])
        if ph is not None:
            scales.append(ph[0] / box[3])
        if not scales:
            mm_per_unit = px_mm
        else:
            aspect = (root.get("preserveAspectRatio") or "").split()
            mm_per_unit = max(scales) if "slice" in aspect else min(scales)

    for attribute in ("viewBox", "preserveAspectRatio", "width", "height"):
        root.attrib.pop(attribute, None)
    page = None
    if box is not None:
        root.set("width", repr(box[2]))
        root.set("height", repr(box[3]))
        page = (box[0], box[1], box[0] + box[2], box[1] + box[3])
    else:
        for name, length in (("width", pw), ("height", ph)):
            if length is not None:
                root.set(name, repr(length[0] / px_mm))
        if pw is not None and ph is not None:
            page = (0.0, 0.0, pw[0] / px_mm, ph[0] / px_mm)
    return unit, mm_per_unit, page


def _hide_unrendered(root):
    """Move never-rendered containers (symbol, clipPath, mask, ...) into a ``defs``.

    svgelements skips ``defs`` but draws the children of ``symbol`` and ``mask`` in place;
    moving them keeps their ids usable by ``use`` while nothing is drawn directly.
    """
    moved = []

    def visit(node):
        for child in list(node):
            name = _local(child.tag)
            if name == "defs":
                continue
            if name in _NOT_RENDERED:
                node.remove(child)
                moved.append(child)
            elif _negative_size(child, name):
                node.remove(child)  # SVG: a negative size is an error; nothing is drawn
            else:
                visit(child)

    visit(root)
    if moved:
        defs = ET.SubElement(root, f"{{{_SVG_NS}}}defs")
        defs.extend(moved)


#: The size attributes of the basic shapes: a negative one means the shape is not drawn.
_SIZES = {"rect": ("width", "height"), "circle": ("r",), "ellipse": ("rx", "ry")}


def _negative_size(elem, name) -> bool:
    for attr in _SIZES.get(name, ()):
        length = _length(elem.get(attr))
        if length is not None and length[0] < 0:
            return True
    return False


def _collect(svg):
    items = []
    for element in svg.elements():
        if not isinstance(element, se.Shape):
            continue
        values = element.values
        if values.get("visibility") in ("hidden", "collapse"):
            continue
        m = element.transform
        matrix = np.array([[m.a, m.c, m.e], [m.b, m.d, m.f]], dtype=float)
        if not np.all(np.isfinite(matrix)):
            continue
        fill = element.fill
        filled = fill is not None and fill.value is not None and fill.alpha > 0
        paint = element.stroke
        width = element.stroke_width
        stroked = (
            paint is not None
            and paint.value is not None
            and paint.alpha > 0
            and width is not None
            and width > 0
        )
        try:
            miter = float(values.get("stroke-miterlimit", 4.0))
        except (TypeError, ValueError):
            miter = 4.0
        items.append(
            _Item(
                segments=list(element.segments(transformed=False)),
                matrix=matrix,
                filled=filled,
                evenodd=str(values.get("fill-rule", "nonzero")).strip() == "evenodd",
                stroked=stroked,
                stroke_width=float(width) if width else 0.0,
                cap=_CAPS.get(str(values.get("stroke-linecap", "butt")).strip(), "flat"),
                join=_JOINS.get(str(values.get("stroke-linejoin", "miter")).strip(), "mitre"),
                miter_limit=max(miter, 1.0),
            )
        )
    return items


# --------------------------------------------------------------------------- flattening


def _apply(matrix, points):
    """Map local ``(k, 2)`` points to root user units with y up."""
    out = points @ matrix[:, :2].T + matrix[:, 2]
    out[:, 1] = -out[:, 1]
    return out


def _xy(point):
    return (float(point[0]), float(point[1]))


def _item_box(item):
    """Bounding box ``(lo, hi)`` of an item in root user units (y up), from coarse samples.

    ``None`` when it has no finite point.
    """
    probe = np.linspace(0.0, 1.0, 9)
    chunks = []
    for seg in item.segments:
        if isinstance(seg, se.Move):
            if seg.end is not None:
                chunks.append(np.array([_xy(seg.end)]))
        elif seg.start is not None and seg.end is not None:
            chunks.append(np.asarray(seg.npoint(probe), dtype=float))
    if not chunks:
        return None
    pts = _apply(item.matrix, np.concatenate(chunks))
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    return (pts.min(axis=0), pts.max(axis=0)) if len(pts) else None


def _diagonal(items):
    """Diagonal of the bounding box of all segments, from coarse samples of each."""
    boxes = [b for b in map(_item_box, items) if b is not None]
    if not boxes:
        return 0.0
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    return float(np.hypot(*(hi - lo)))


def _on_page_items(items, page_box, source):
    """Drop the elements that lie wholly off the page (no renderer shows them), saying so."""
    x0, y0, x1, y1 = page_box[0], -page_box[3], page_box[2], -page_box[1]  # y up
    keep = []
    for item in items:
        box = _item_box(item)
        if box is None or (box[0][0] <= x1 and box[1][0] >= x0 and box[0][1] <= y1
                           and box[1][1] >= y0):  # fmt: skip
            keep.append(item)
    if len(keep) < len(items):
        warnings.warn(
            f"{source}: {len(items) - len(keep)} of {len(items)} elements lie wholly off the "
            "page and were left out, as a renderer shows it (page=False, --whole-drawing, "
            "keeps them)",
            PlanarGraspWarning,
            stacklevel=4,
        )
    return keep


def _segment_points(seg, tol_local):
    """Flatten one segment: ``(n, 2)`` points after its start, the last one its end."""
    if isinstance(seg, se.Line | se.Close):
        return np.array([_xy(seg.end)])
    # |B''| from second differences: exact for quadratic and cubic Béziers, a close
    # estimate for arcs (a margin covers the rest).
    probe = np.asarray(seg.npoint(np.linspace(0.0, 1.0, 17)), dtype=float)
    second = np.linalg.norm(probe[2:] - 2 * probe[1:-1] + probe[:-2], axis=1).max() * 16**2
    n = math.ceil(math.sqrt(1.25 * second / (8.0 * tol_local))) if second > 0 else 1
    n = min(max(n, 1), _MAX_POINTS_PER_SEGMENT)
    pts = np.asarray(seg.npoint(np.linspace(0.0, 1.0, n + 1)[1:]), dtype=float)
    pts[-1] = _xy(seg.end)
    return pts


def _flatten(item, tol):
    """Flatten an item into subpaths in root user units (y up).

    Returns
    -------
    list of ((k, 2) float, bool)
        Each subpath's points (repeated points dropped) and whether it was closed with
        ``Z``.
    """
    sigma = np.linalg.svd(item.matrix[:, :2], compute_uv=False)[0]
    tol_local = tol / sigma if sigma > 0 else tol
    subpaths = []
    current, closed = None, False

    def finish():
        if current is not None and len(current) >= 1:
            pts = np.concatenate(current)
            subpaths.append((pts, closed))

    for seg in item.segments:
        if isinstance(seg, se.Move):
            finish()
            current, closed = ([np.array([_xy(seg.end)])] if seg.end is not None else None), False
            continue
        if seg.start is None or seg.end is None:
            continue
        if current is None:
            current, closed = [np.array([_xy(seg.start)])], False
        current.append(_segment_points(seg, tol_local))
        if isinstance(seg, se.Close):
            closed = True
    finish()

    out = []
    for pts, was_closed in subpaths:
        pts = _apply(item.matrix, pts)
        if not np.all(np.isfinite(pts)):
            continue
        keep = np.ones(len(pts), dtype=bool)
        keep[1:] = np.any(pts[1:] != pts[:-1], axis=1)
        out.append((pts[keep], was_closed))
    return out


def _outline_region(items, source, join_tolerance, *, auto):
    """Return the region bounded by the outlines of ``items`` (None: none, when ``auto``)."""
    size = _diagonal(items)
    if not size > 0:
        raise NoRegionError(source, "the drawn elements have zero extent")
    tol = CHORD_TOLERANCE * size
    subpaths = []
    for item in items:
        scale = np.linalg.svd(item.matrix[:, :2], compute_uv=False)[0]
        width = item.stroke_width * scale if item.stroked else None
        subpaths.extend((pts, closed, width) for pts, closed in _flatten(item, tol))
    return outline_region(subpaths, size, join_tolerance, source, auto=auto)


def _ring(pts):
    """Close a subpath the way SVG fills it: ``(k, 2)`` with the last point equal the first."""
    return pts if np.array_equal(pts[0], pts[-1]) else np.vstack([pts, pts[:1]])


# --------------------------------------------------------------------------- filling


def _winding(points, edges):
    """Winding numbers of ``(F, 2)`` points about ``(E, 4)`` directed edges.

    Only edges whose bounding box meets the rightward ray from a point can cross it (an
    STRtree finds those pairs), so the work grows with the crossings, not with F x E; every
    pair is then decided with the same formula as the all-pairs version.
    """
    if not len(points) or not len(edges):
        return np.zeros(len(points), dtype=np.int64)
    far = float(max(edges[:, [0, 2]].max(), points[:, 0].max())) + 1.0
    tree = shapely.STRtree(shapely.linestrings(edges.reshape(-1, 2, 2)))
    rays = shapely.linestrings(
        np.stack([points, np.column_stack([np.full(len(points), far), points[:, 1]])], axis=1)
    )
    pi, ei = tree.query(rays)
    px, py = points[pi, 0], points[pi, 1]
    x0, y0, x1, y1 = (edges[ei, i] for i in range(4))
    cross = (x1 - x0) * (py - y0) - (px - x0) * (y1 - y0)
    up = (y0 <= py) & (y1 > py) & (cross > 0)
    down = (y1 <= py) & (y0 > py) & (cross < 0)
    step = up.astype(np.int64) - down.astype(np.int64)
    return np.bincount(pi, weights=step, minlength=len(points)).astype(np.int64)


def _fill(rings, evenodd, grid):
    """Region that SVG fills for closed ``rings`` under the fill rule."""
    lines = shapely.set_precision(_lines(rings), grid)
    lines = [g for g in lines if not g.is_empty and g.length > 0]
    if not lines:
        return Polygon()
    if len(lines) == 1:
        simple = Polygon(shapely.get_coordinates(lines[0]))
        if simple.is_valid:
            return simple
    coords = [shapely.get_coordinates(g) for g in lines]
    edges = np.concatenate([np.hstack([c[:-1], c[1:]]) for c in coords])
    noded = shapely.union_all(lines)
    faces = list(shapely.get_parts(shapely.polygonize(shapely.get_parts(noded))))
    if not faces:
        return Polygon()
    inside = shapely.get_coordinates(shapely.point_on_surface(faces))
    wn = _winding(inside, edges)
    keep = (wn % 2 == 1) if evenodd else (wn != 0)
    kept = [f for f, k in zip(faces, keep, strict=True) if k]
    return shapely.union_all(kept) if kept else Polygon()


def _lines(rings):
    return np.array([LineString(r) for r in rings], dtype=object)


def _stroke(item, tol, grid, override):
    """Outline of an item's stroke.

    With the element's own width the centre lines are buffered in its local coordinates and
    then transformed (so skew and non-uniform scale deform the stroke as on screen); an
    ``override`` width is in root user units and buffers the transformed centre lines.
    """
    if override is None:
        sigma = np.linalg.svd(item.matrix[:, :2], compute_uv=False)[0]
        tol_local = tol / sigma if sigma > 0 else tol
        identity = np.hstack([np.eye(2), np.zeros((2, 1))])
        subpaths = _flatten(_replace_matrix(item, identity), tol_local)
        radius = item.stroke_width / 2
    else:
        tol_local = tol
        subpaths = _flatten(item, tol)
        radius = override / 2
    quad_segs = _quad_segs(radius, tol_local)
    parts = []
    for pts, closed in subpaths:
        if len(pts) == 1:
            if item.cap == "flat":
                continue  # a zero-length subpath with butt caps paints nothing
            center = shapely.Point(pts[0])
            parts.append(center.buffer(radius, quad_segs=quad_segs, cap_style=item.cap))
            continue
        line = LineString(_ring(pts) if closed else pts)
        parts.append(
            line.buffer(
                radius,
                quad_segs=quad_segs,
                cap_style=item.cap,
                join_style=item.join,
                mitre_limit=item.miter_limit,
            )
        )
    if not parts:
        return Polygon()
    outline = shapely.union_all(parts)
    if override is None:
        # _flatten flipped y with the identity matrix: local (x, -y) -> root (X, -Y)
        m = item.matrix
        outline = affinity.affine_transform(
            outline, [m[0, 0], -m[0, 1], -m[1, 0], m[1, 1], m[0, 2], -m[1, 2]]
        )
    outline = polygonal(outline)
    return Polygon() if outline is None else shapely.set_precision(outline, grid)


def _replace_matrix(item, matrix):
    return _Item(**{**item.__dict__, "matrix": matrix})


def _quad_segs(radius, tol):
    """Segments per quarter circle so that a buffer's round parts deviate at most ``tol``."""
    if radius <= tol:
        return 1
    return min(max(math.ceil((math.pi / 2) / (2 * math.acos(1 - tol / radius))), 1), 4096)
