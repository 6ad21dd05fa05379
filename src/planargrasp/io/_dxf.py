"""The DXF reader: a drawing's modelspace to flattened linework to a filled region.

The reader uses ezdxf's recovering loader, expands block references, flattens every curve to
polylines with a chord tolerance relative to the drawing's size (:mod:`._dxf_curves`), joins
loose pieces end to end and fills the closed loops they form
(:func:`planargrasp.io._regions.region_from_lines`); then it reports the linework that looks
wrong (open outlines, crossing annotation, damaged entities).
"""

from __future__ import annotations

import math
import os
import re
import warnings
from collections.abc import Iterator

import numpy as np
import shapely

from planargrasp.errors import (
    GeometryError,
    InputError,
    NoRegionError,
    PlanarGraspWarning,
    ShapeLoadError,
)
from planargrasp.io._dxf_curves import (
    MAX_ARC_STEP_DEG,
    finite_polyline,
    flatten_entity,
    hatch_rings,
)
from planargrasp.io._regions import (
    SNAP_TOLERANCE,
    arrangement_faces,
    grid_spacing,
    polygonal,
    region_from_lines,
    report_open_ends,
)
from planargrasp.io._units import INSUNITS

__all__ = ["CHORD_TOLERANCE", "MAX_ARC_STEP_DEG", "MAX_EXPANDED_ENTITIES", "dxf_units", "read_dxf"]

#: Largest distance between a flattened curve and its chords, relative to the drawing size.
CHORD_TOLERANCE = 1e-5

_CURVES = frozenset(
    {"LINE", "ARC", "CIRCLE", "ELLIPSE", "SPLINE", "LWPOLYLINE", "POLYLINE", "HATCH"}
)
# Annotation whose graphics must not become part geometry.
_NOT_GEOMETRY = frozenset(
    {"DIMENSION", "ARC_DIMENSION", "LARGE_RADIAL_DIMENSION", "LEADER", "MLEADER", "MULTILEADER"}
)
#: Linetypes of drafting annotation (centre, hidden and phantom lines): never part edges.
ANNOTATION_LINETYPES = ("CENTER", "HIDDEN", "PHANTOM", "DASHDOT", "DIVIDE")
_MAX_BLOCK_DEPTH = 32

#: Most entities a drawing may expand to, block references included (a block inserted into
#: itself twice, or a chain of blocks each inserting the last four times, grows exponentially
#: while the depth limit alone allows 2**32 copies).
MAX_EXPANDED_ENTITIES = 1_000_000

#: Most entity records an ASCII DXF file may hold, counted in its text before ezdxf parses it
#: (ezdxf's recovering reader takes about a second per 10,000 entities: a file of a million
#: tiny LINEs would take minutes, so it is refused at once).
MAX_DXF_ENTITIES = 200_000

#: A group code 0 line and the record name after it (a group code is never a letter).
_RECORD = re.compile(rb"^[ \t]*0[ \t]*\r?\n[ \t]*[A-Za-z_]", re.MULTILINE)
_BINARY_SENTINEL = b"AutoCAD Binary DXF"


def read_dxf(path, *, layer=None, join_tolerance=None):
    """Read the filled region drawn in a DXF file's modelspace.

    Parameters
    ----------
    path : str or os.PathLike
        The DXF file (ASCII or binary). Damaged files are opened with
        ``ezdxf.recover.readfile``, which accepts many files the strict reader rejects.
    layer : str or sequence of str, optional
        Read only entities on this layer (or these layers); names are case-insensitive.
        Entities on layer ``"0"`` inside a block take the layer of their INSERT.
        ``None`` (default) reads every layer.

    Returns
    -------
    geometry : shapely.Polygon or shapely.MultiPolygon
        The region, valid, in drawing units, not oriented (rings keep whatever direction
        GEOS gives them) and with every part kept.
    unit_name : str or None
        The drawing unit from ``$INSUNITS`` (``"mm"``, ``"in"``, ...) or ``None`` when
        the header says unitless (0) or has no ``$INSUNITS``.
    mm_per_unit : float or None
        Millimetres per drawing unit, ``None`` when the unit is unknown.

    Raises
    ------
    ShapeLoadError
        The file is missing, unreadable, empty, not a DXF, or has no entity on `layer`.
    NoRegionError
        The entities form no closed region (open lines only, or zero area).
    GeometryError
        A block reference could not be expanded.

    Notes
    -----
    Entities read: LWPOLYLINE and POLYLINE (closed flag, bulges as circular arcs), LINE,
    ARC, CIRCLE, ELLIPSE (full and partial), SPLINE (control points or fit points) and the
    boundary paths of HATCH (polyline and edge paths), all inside INSERTs (and MINSERT
    arrays) too, with the block transforms applied. Text, dimensions, points and 3D
    entities are ignored. Everything is projected onto the WCS XY plane.

    Let ``size`` be the diagonal of the bounding box of the entities read. Curves are
    flattened so that no chord is farther than ``CHORD_TOLERANCE * size`` (1e-5) from the
    true curve, and circular arcs additionally use chords of at most ``MAX_ARC_STEP_DEG``
    (5 degrees), so that a chord's normal is within 2.5 degrees of the curve's.
    Curve ends closer than ``SNAP_TOLERANCE * size`` (1e-4) are joined, so loops made of
    loose LINE/ARC pieces close; see :func:`region_from_lines` for how loops are filled.
    Each HATCH is filled from its own boundary paths by the same rule and the result is
    the union of the linework's region and the hatches' regions (a hatch drawn over an
    outline adds nothing).

    Examples
    --------
    >>> import ezdxf, tempfile, pathlib
    >>> doc = ezdxf.new()
    >>> doc.header["$INSUNITS"] = 4
    >>> msp = doc.modelspace()
    >>> _ = msp.add_lwpolyline([(0, 0), (40, 0), (40, 20), (0, 20)], close=True)
    >>> _ = msp.add_circle((10, 10), 5)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "plate.dxf"
    >>> doc.saveas(path)
    >>> geometry, unit, mm = read_dxf(path)
    >>> round(geometry.area, 1), len(geometry.interiors), unit, mm
    (721.5, 1, 'mm', 1.0)
    """
    source = os.fspath(path)
    layers = _layer_set(layer)
    doc = _open(source)
    unit_name, mm_per_unit = dxf_units(doc)
    entities = _entities(doc, source, layers, layer)
    size = _size(entities)
    if not (math.isfinite(size) and size > 0.0):
        raise NoRegionError(source, "the entities have zero or non-finite extent")
    lines, layers_of, hatches, degenerate = _linework(entities, CHORD_TOLERANCE * size)
    join = _join(size, join_tolerance)
    geometry, lines, layers_of = _part(source, lines, layers_of, hatches, size, join)
    if geometry is None or geometry.area <= 0.0:
        raise NoRegionError(
            source,
            f"the {len(lines)} curves read form no closed region (only open lines whose ends "
            f"do not meet within {join:.3g} drawing units; "
            "join_tolerance= (--join-tolerance) joins wider gaps)",
        )
    _check_degenerate(source, degenerate, geometry, size)
    report_open_ends(source, lines, join, geometry, size)
    _report_crossing_lines(source, lines, layers_of, join, geometry, size)
    return geometry, unit_name, mm_per_unit


def _entities(doc, source, layers, layer) -> list:
    """Return the curve entities of the modelspace on ``layers``, block references expanded."""
    msp = doc.modelspace()
    if len(msp) == 0:
        raise ShapeLoadError(source, "the DXF modelspace has no entities (empty drawing)")
    expanded = _expansion(doc, msp)
    if expanded > MAX_EXPANDED_ENTITIES:
        what = "without end (a block inserts itself)" if math.isinf(expanded) else (
            f"to {expanded:.3g} entities")  # fmt: skip
        raise ShapeLoadError(
            source,
            f"the drawing expands {what}: block references repeated or inserted into "
            f"themselves; planargrasp reads at most {MAX_EXPANDED_ENTITIES:,} entities",
        )
    skipped: list[str] = []
    budget = [MAX_EXPANDED_ENTITIES]
    try:
        entities = list(_primitives(msp, layers, None, 0, skipped, budget))
    except _TooMany:
        raise ShapeLoadError(
            source,
            f"the drawing expands to more than {MAX_EXPANDED_ENTITIES:,} entities (block "
            "references repeated or inserted into themselves); planargrasp reads at most that "
            "many",
        ) from None
    if skipped:  # the other parts load; the ones left out are named
        warnings.warn(
            f"{source}: {len(skipped)} block reference(s) could not be expanded and were left "
            f"out: {'; '.join(sorted(set(skipped))[:3])}",
            PlanarGraspWarning,
            stacklevel=4,
        )
    if not entities:
        if layers is not None:
            present = sorted({e.dxf.get("layer", "0") for e in msp})
            raise ShapeLoadError(
                source,
                f"no curve entities on layer {_layer_names(layer)}; layers in the drawing: "
                + (", ".join(present) if present else "none"),
            )
        kinds = sorted({e.dxftype() for e in msp})
        raise NoRegionError(source, f"no curve entities to outline (found only {', '.join(kinds)})")
    return entities


def _linework(entities, tol):
    """Flatten the entities: ``(lines, layers_of, hatches, degenerate)``.

    ``lines`` are the finite polylines of the curves and ``layers_of`` the layer of each;
    ``hatches`` the rings of each HATCH; ``degenerate`` the ``(label, points)`` of the closed
    entities that enclose nothing.
    """
    lines: list[np.ndarray] = []
    hatches: list[list[np.ndarray]] = []
    degenerate: list[tuple[str, np.ndarray]] = []
    layers_of: list[str] = []
    for entity in entities:
        if entity.dxftype() == "HATCH":
            rings = hatch_rings(entity, tol)
            if rings:
                hatches.append(rings)
        else:
            pieces = flatten_entity(entity, tol)
            if _closed(entity) and not any(_encloses(q) for q in pieces):
                label = f"{entity.dxftype()} on layer {entity.dxf.get('layer', '0')!r}"
                degenerate.append((label, np.concatenate(pieces) if pieces else np.zeros((0, 2))))
            lines.extend(pieces)
            layers_of.extend([_layer_of(entity, None)] * len(pieces))
    finite = [finite_polyline(p) for p in lines]
    lines = [p for p, ok in zip(lines, finite, strict=True) if ok]
    layers_of = [name for name, ok in zip(layers_of, finite, strict=True) if ok]
    hatches = [[r for r in rings if finite_polyline(r)] for rings in hatches]
    return lines, layers_of, hatches, degenerate


def _fill(lines, hatches, size, join):
    """Return the union of the linework's region and the hatches' regions, or None."""
    regions = []
    if lines:
        regions.append(region_from_lines(lines, size=size, join_tolerance=join))
    for rings in hatches:
        if rings:
            regions.append(region_from_lines(rings, size=size, join_tolerance=join))
    if not regions:
        return None
    return polygonal(shapely.union_all(regions, grid_size=grid_spacing(size)))


def _part(source, lines, layers_of, hatches, size, join):
    """Fill the linework, leaving out open lines that cross the part and close nothing.

    Returns ``(geometry or None, lines, layers_of)``, the lines those kept.
    """
    geometry = _fill(lines, hatches, size, join)
    if not lines or geometry is None:
        return geometry, lines, layers_of
    keep = _closing_lines(lines, join, geometry, size)
    if len(keep) == len(lines):
        return geometry, lines, layers_of
    dropped = sorted({layers_of[i] for i in range(len(lines)) if i not in set(keep)})
    n_drop = len(lines) - len(keep)
    lines = [lines[i] for i in keep]
    layers_of = [layers_of[i] for i in keep]
    without = _fill(lines, hatches, size, join)
    if (
        without is None
        or shapely.symmetric_difference(without, geometry).area > 1e-9 * geometry.area
    ):
        warnings.warn(
            f"{source}: {n_drop} open line(s) that close nothing but cross the part "
            f"were ignored (they split or flipped it), on layer(s) "
            f"{', '.join(map(repr, dropped))}",
            PlanarGraspWarning,
            stacklevel=4,
        )
    return without, lines, layers_of


def _dangling_crossing(lines, tol, geometry):
    """Return the open lines with a free end (meeting no other end) that cross the part."""
    from scipy.spatial import cKDTree

    is_open = [len(p) >= 2 and np.any(p[0] != p[-1]) for p in lines]
    ends = np.concatenate([np.stack([p[0], p[-1]]) for p in lines])
    dist, _ = cKDTree(ends).query(ends, k=2)
    lonely = (dist[:, 1] > tol).reshape(-1, 2).any(axis=1)
    dangling = [i for i in range(len(lines)) if is_open[i] and lonely[i]]
    if not dangling:
        return []
    boundary = geometry.boundary
    shapely.prepare(boundary)
    return [i for i in dangling if shapely.intersects(shapely.LineString(lines[i]), boundary)]


def _closing_lines(lines, tol, geometry, size):
    """Return the lines to build the part from: all but the crossing ones that close nothing.

    An open line with a free end that crosses the part *closes nothing* when the area the
    linework encloses (the union of the bounded faces of its arrangement) is the same without
    it: it only cuts faces that other lines bound (a leader across a plate), and it must not
    split or flip them. A line that does enclose area without which a face is lost (four lines
    overshooting at the corners of a rectangle) is kept. All the crossing lines are tried
    together first, then one by one.
    """
    crossing = _dangling_crossing(lines, tol, geometry)
    if not crossing:
        return list(range(len(lines)))

    def enclosed(drop):
        faces = arrangement_faces([p for i, p in enumerate(lines) if i not in drop], size, tol)
        return float(shapely.area(shapely.union_all(faces))) if faces.size else 0.0

    whole = enclosed(set())
    same = lambda a: abs(a - whole) <= 1e-9 * max(whole, 1e-300)  # noqa: E731
    drop = set(crossing)
    if not same(enclosed(drop)):
        drop = set()
        for i in crossing:
            if same(enclosed(drop | {i})):
                drop.add(i)
    return [i for i in range(len(lines)) if i not in drop]


def _report_crossing_lines(source, lines, layers_of, tol, geometry, size) -> None:
    """Name the layers of open lines that change the part (annotation such as leaders).

    A line whose ends meet no other end bounds nothing by itself; when it crosses the part
    and the part without it differs, it split or flipped faces, and its layers are named so
    that the user can leave them out with ``layer=``.
    """
    crossing = _dangling_crossing(lines, tol, geometry) if lines else []
    if not crossing or len(crossing) == len(lines):
        return  # none, or the part is drawn only with such lines (overshooting corners)
    drop = set(crossing)
    without = region_from_lines(
        [p for i, p in enumerate(lines) if i not in drop], size=size, join_tolerance=tol
    )
    if abs(without.area - geometry.area) <= 1e-9 * geometry.area:
        return  # those lines change nothing (centre lines through a hole, say)
    layers = sorted({layers_of[i] for i in crossing})
    warnings.warn(
        f"{source}: {len(crossing)} open line(s) that cross the part change it, on layer(s) "
        f"{', '.join(map(repr, layers))}: if they are annotation (leaders, centre lines), "
        f"leave them out with layer= (--layer); the drawing's layers: "
        f"{', '.join(sorted(set(layers_of)))}",
        PlanarGraspWarning,
        stacklevel=4,
    )


def _join(size, join_tolerance) -> float:
    """Return the join tolerance in drawing units (default ``SNAP_TOLERANCE * size``)."""
    return SNAP_TOLERANCE * size if join_tolerance is None else float(join_tolerance)


def _closed(entity) -> bool:
    """Whether an entity is closed by its own definition (a closed polyline, a circle)."""
    kind = entity.dxftype()
    if kind == "LWPOLYLINE":
        return bool(entity.closed)
    if kind == "POLYLINE":
        return bool(entity.is_closed)
    return kind == "CIRCLE"


def _encloses(ring: np.ndarray) -> bool:
    """Whether a flattened closed curve has three distinct vertices and a positive area."""
    if len(ring) < 3:
        return False
    x, y = ring[:, 0], ring[:, 1]
    return abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))) > 0.0


def _check_degenerate(source, degenerate, geometry, size) -> None:
    """Warn of closed entities that enclose nothing; refuse when one reaches past the part.

    A closed polyline left with two vertices is what ezdxf's recover mode makes of one whose
    vertex group codes are damaged: if it reaches beyond the part that is left, it was most
    likely the outline, and returning the rest would be a silently different part.
    """
    if not degenerate:
        return
    bounds = shapely.box(*geometry.bounds).buffer(1e-6 * size)
    outside = [
        label
        for label, pts in degenerate
        if len(pts) and not shapely.contains_xy(bounds, pts[:, 0], pts[:, 1]).all()
    ]
    if outside:
        raise GeometryError(
            source,
            f"{outside[0]} is closed but encloses nothing (fewer than 3 vertices or zero area: "
            "a damaged entity?) and reaches beyond the part that is left; refusing rather than "
            f"returning a different part ({len(outside)} such entit"
            f"{'y' if len(outside) == 1 else 'ies'}; leave its layer out with layer=)",
        )
    warnings.warn(
        f"{source}: {len(degenerate)} closed entit{'y' if len(degenerate) == 1 else 'ies'} "
        f"enclose nothing and were skipped ({degenerate[0][0]})",
        PlanarGraspWarning,
        stacklevel=4,
    )


def dxf_units(doc):
    """Return ``(unit_name, mm_per_unit)`` from a document's ``$INSUNITS``, or ``(None, None)``.

    Parameters
    ----------
    doc : ezdxf.document.Drawing
        The document.

    Returns
    -------
    unit_name : str or None
        ``"mm"``, ``"in"``, ... (see :data:`INSUNITS`); ``None`` for 0, missing or unknown.
    mm_per_unit : float or None
        Millimetres per drawing unit.
    """
    try:
        code = int(doc.header.get("$INSUNITS", 0))
    except (TypeError, ValueError):
        return None, None
    return INSUNITS.get(code, (None, None))


def dxf_layers(path) -> dict[str, int]:
    """Return the curves on each layer of a DXF file's modelspace, most first.

    For messages: a drawing that splits into many parts often holds them on layers of their
    own (a part, its construction lines, its texts), and ``layer=`` reads only some.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    dict of str to int
        Layer name -> number of curve entities and block references on it (empty if the
        file cannot be read).
    """
    try:
        doc = _open(os.fspath(path))
    except (ShapeLoadError, InputError):
        return {}
    counts: dict[str, int] = {}
    for e in doc.modelspace():
        if e.dxftype() in _CURVES or e.dxftype() == "INSERT":
            name = str(e.dxf.get("layer", "0"))
            counts[name] = counts.get(name, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


# --- opening -------------------------------------------------------------------------------


def _open(source):
    import ezdxf
    from ezdxf import recover

    if not os.path.exists(source):
        raise ShapeLoadError(source, "no such file")
    if os.path.isdir(source):
        raise ShapeLoadError(source, "is a directory, not a DXF file")
    try:
        nbytes = os.path.getsize(source)
    except OSError as exc:
        raise ShapeLoadError(source, f"cannot read the file ({exc.strerror or exc})") from None
    if nbytes == 0:
        raise ShapeLoadError(source, "the file is empty")
    try:
        with open(source, "rb") as f:
            binary = f.read(len(_BINARY_SENTINEL)) == _BINARY_SENTINEL
            count = None if binary else _records(f.read())  # bounded: stops past the limit
    except OSError as exc:
        raise ShapeLoadError(source, f"cannot read the file ({exc.strerror or exc})") from None
    if count is not None and count > MAX_DXF_ENTITIES:
        raise ShapeLoadError(
            source, f"the file holds more than {MAX_DXF_ENTITIES:,} entities; planargrasp "
            "reads at most that many (split the drawing into smaller files)"
        )  # fmt: skip
    try:
        # the recovering reader reads ASCII DXF only; binary DXF is machine written
        doc = ezdxf.readfile(source) if binary else recover.readfile(source)[0]
    except OSError as exc:
        raise ShapeLoadError(source, f"cannot read the file ({exc})") from None
    except ezdxf.DXFError as exc:
        raise ShapeLoadError(source, f"not a readable DXF file ({exc})") from None
    except (ValueError, TypeError, KeyError, IndexError, UnicodeError) as exc:
        raise ShapeLoadError(source, f"not a readable DXF file ({type(exc).__name__})") from None
    return doc


def _records(data: bytes) -> int:
    """Count the records of DXF text, stopping once past :data:`MAX_DXF_ENTITIES`."""
    count = 0
    for _ in _RECORD.finditer(data):
        count += 1
        if count > MAX_DXF_ENTITIES:
            break
    return count


def _layer_set(layer):
    if layer is None:
        return None
    names = [layer] if isinstance(layer, str) else list(layer)
    if not names or not all(isinstance(n, str) for n in names):
        raise InputError(f"layer must be a string or a non-empty list of strings, got {layer!r}")
    return frozenset(n.casefold() for n in names)


def _layer_names(layer):
    return repr(layer) if isinstance(layer, str) else ", ".join(map(repr, layer))


def _annotation_linetype(entity, layer_name) -> bool:
    """Whether an entity is drawn in a centre, hidden or phantom line (its own or its layer's)."""
    linetype = str(entity.dxf.get("linetype", "BYLAYER")).upper()
    if linetype in ("BYLAYER", "BYBLOCK"):
        doc = entity.doc
        layers = doc.layers if doc is not None else None
        if layers is None or not layers.has_entry(layer_name):
            return False
        linetype = str(layers.get(layer_name).dxf.get("linetype", "CONTINUOUS")).upper()
    return linetype.startswith(ANNOTATION_LINETYPES)


def _layer_of(entity, parent_layer):
    name = entity.dxf.get("layer", "0")
    if parent_layer is not None and name == "0":
        return parent_layer
    return name


def _expansion(doc, msp) -> float:
    """Count the entities the modelspace expands to, block references included, unexpanded.

    Memoised per block; a block that (indirectly) inserts itself counts as infinite. The
    count stops growing once past :data:`MAX_EXPANDED_ENTITIES` (it only has to tell that).
    """
    counts: dict[str, float] = {}
    active: set[str] = set()

    def count(entities) -> float:
        total = 0.0
        for e in entities:
            total += 1
            if e.dxftype() == "INSERT":
                name = e.dxf.get("name", "")
                total += max(int(e.mcount), 1) * block(name)
            if total > MAX_EXPANDED_ENTITIES:
                return total
        return total

    def block(name) -> float:
        if name in counts:
            return counts[name]
        if name in active or len(active) > _MAX_BLOCK_DEPTH:
            return math.inf
        layout = doc.blocks.get(name)
        if layout is None:
            return 0.0
        active.add(name)
        counts[name] = count(layout)
        active.discard(name)
        return counts[name]

    return count(msp)


class _TooMany(Exception):
    """The expansion went past :data:`MAX_EXPANDED_ENTITIES`."""


def _spend(budget, n):
    budget[0] -= n
    if budget[0] < 0:
        raise _TooMany


def _primitives(entities, layers, parent_layer, depth, skipped, budget) -> Iterator:
    """Yield the curve entities of `entities`, block references expanded (virtual copies).

    ``budget`` is a one-item list: entities left before :data:`MAX_EXPANDED_ENTITIES`.
    """
    for entity in entities:
        _spend(budget, 1)
        kind = entity.dxftype()
        if kind in _NOT_GEOMETRY:
            continue
        if entity.dxf.get("invisible", 0):
            continue
        name = _layer_of(entity, parent_layer)
        explicit = layers is not None and name.casefold() in layers  # asked for by name
        if kind in _CURVES and kind != "HATCH" and not explicit and _annotation_linetype(
            entity, name
        ):  # fmt: skip
            continue
        if kind == "INSERT":
            if depth >= _MAX_BLOCK_DEPTH:
                skipped.append(f"block nesting deeper than {_MAX_BLOCK_DEPTH}")
                continue
            block = entity.dxf.get("name", "?")

            def _skip(e, reason, _block=block):
                if e.dxftype() in _CURVES:
                    skipped.append(f"{e.dxftype()} in block {_block!r}: {reason}")

            _spend(budget, max(int(entity.mcount), 1))  # MINSERT: rows x columns copies
            if entity.dxf.get("zscale", 1.0) == 0:  # planar content: the z scale is moot
                entity.dxf.zscale = 1.0
            inserts = entity.multi_insert() if entity.mcount > 1 else (entity,)
            for insert in inserts:
                try:
                    children = list(insert.virtual_entities(skipped_entity_callback=_skip))
                except Exception as exc:  # ezdxf raises several kinds for broken blocks
                    skipped.append(f"block {entity.dxf.get('name', '?')!r}: {exc}")
                    continue
                yield from _primitives(children, layers, name, depth + 1, skipped, budget)
        elif kind in _CURVES:
            if layers is None or name.casefold() in layers:
                yield entity


def _size(entities):
    from ezdxf import bbox

    try:
        box = bbox.extents(entities, fast=True)
    except Exception:  # fall back to a crude estimate from flattened points
        box = None
    if box is not None and box.has_data:
        return float(np.hypot(box.size.x, box.size.y))
    return 0.0
