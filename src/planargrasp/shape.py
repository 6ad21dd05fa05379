"""The shape stage: load part outlines from files or geometry, validate them, and carry them.

Every source goes through one path: a reader turns it into a shapely geometry (plus what it
knows about units), then :func:`load` validates that geometry once (finite coordinates, a
closed region of positive area, no self-intersection unless ``repair=True``), orients it
(exteriors counter-clockwise, holes clockwise, y axis up), selects a part if asked, and wraps
it in an immutable :class:`Shape`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from planargrasp import io
from planargrasp.errors import (
    GeometryError,
    InputError,
    MultiplePartsError,
    NoRegionError,
    PlanarGraspWarning,
    SelfIntersectionError,
)
from planargrasp.io import (
    FORMATS,
    MAX_NESTING,  # noqa: F401 - planargrasp.shape.MAX_NESTING, named by the docs' limits table
    MM_PER_UNIT,
    UNIT_ALIASES,
    leaves,
    mm_per,
    polygonal,
    unit_name,
)

__all__ = [
    "TINY_HOLE_AREA",
    "TINY_HOLE_WIDTH",
    "Shape",
    "load",
    "split_parts",
    "symmetries",
    "text_parts",
    "unit_name",
    "FORMATS",
    "MM_PER_UNIT",
    "UNIT_ALIASES",
]

#: Largest coordinate magnitude accepted, and the smallest drawing size: beyond them areas
#: and distances overflow or underflow double precision.
MAX_COORDINATE = 1e100
MIN_SIZE = 1e-100


@dataclass(frozen=True, repr=False)
class Shape:
    """A validated part outline.

    Parameters
    ----------
    geometry : shapely.Polygon or shapely.MultiPolygon
        Valid, non-empty, positive area; exteriors counter-clockwise, holes clockwise, y up.
    name : str
        A short name (by default the file's stem).
    source : str or None
        Where the outline came from (a path, or ``None`` for in-memory geometry).
    units : str or None
        Length unit of the coordinates (``"mm"``, ``"in"``, ``"px"``, ``"user"`` for SVG user
        units that are not CSS pixels, ...), ``None`` when unknown.
    mm_per_unit : float or None
        Millimetres per coordinate unit, ``None`` when unknown.
    loader : mapping
        How the source was read (read-only; not part of equality or the key): the ``format``, the
        ``part`` selected, ``fill``, ``repair`` and the reader ``options`` with their defaults
        (a mesh's axis and section height, an SVG's ppi, a DXF's layers, ...), so that a
        record says which part of which file, read how; empty for in-memory geometry given
        no options.

    Notes
    -----
    Build shapes with :func:`load`, which validates and orients; the constructor trusts its
    arguments. ``key`` is a content hash of the canonical geometry, independent of the name,
    the source and the vertex order of each ring.
    """

    geometry: Polygon | MultiPolygon
    name: str = "shape"
    source: str | None = None
    units: str | None = None
    mm_per_unit: float | None = None
    loader: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}), compare=False)

    @cached_property
    def key(self) -> str:
        """str : SHA-256 (hex, 16 bytes) of the normalised geometry's WKB at 1e-9 of its size."""
        grid = 10.0 ** math.floor(math.log10(self.size * 1e-9))
        canon = shapely.normalize(shapely.set_precision(self.geometry, grid))
        return hashlib.sha256(shapely.to_wkb(canon, hex=False)).hexdigest()[:32]

    @property
    def parts(self) -> tuple[Polygon, ...]:
        """tuple of shapely.Polygon : the connected parts, largest area first."""
        return _parts(self.geometry)

    @property
    def area(self) -> float:
        """float : area of the outline (holes subtracted)."""
        return float(self.geometry.area)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """tuple of float : ``(xmin, ymin, xmax, ymax)``."""
        return tuple(float(v) for v in self.geometry.bounds)

    @property
    def size(self) -> float:
        """float : length of the bounding box diagonal, the shape's length scale."""
        x0, y0, x1, y1 = self.bounds
        return float(math.hypot(x1 - x0, y1 - y0))

    @property
    def centroid(self) -> np.ndarray:
        """(2,) float : the area centroid (the default torque reference point)."""
        c = self.geometry.centroid
        return np.array([c.x, c.y])

    @property
    def radius(self) -> float:
        """float : the largest distance from the centroid to the outline (the torque scale)."""
        xy = shapely.get_coordinates(self.geometry.boundary)
        return float(np.max(np.hypot(*(xy - self.centroid).T)))

    def __repr__(self) -> str:
        """Return a one-line summary (the geometry itself is in ``geometry``)."""
        parts, holes = len(self.parts), sum(len(p.interiors) for p in self.parts)
        x0, y0, x1, y1 = self.bounds
        unit = self.units or "units"
        return (
            f"Shape({self.name!r}: {parts} part{'s' * (parts != 1)}, {holes} "
            f"hole{'s' * (holes != 1)}, {x1 - x0:.4g} x {y1 - y0:.4g} {unit}, "
            f"area {self.area:.4g}, source {self.source!r})"
        )

    def _repr_svg_(self) -> str:
        """Return the outline as SVG, for notebooks (shapely draws it)."""
        return self.geometry._repr_svg_()


#: Most rotational order tried when looking for a part's symmetries.
MAX_SYMMETRY_ORDER = 72


def symmetries(shape: Shape, *, tol: float = 1e-4) -> np.ndarray:
    """Return the rotations about the centroid and mirrors through it that map a part onto itself.

    Parameters
    ----------
    shape : Shape
    tol : float, default 1e-4
        A rotation is a symmetry when the area of the symmetric difference between the
        rotated outline and the outline is at most ``tol`` times the area (curves flattened
        into chords are symmetric only to about that).

    Returns
    -------
    (S, 2, 3) float
        Affine maps ``x -> A x + b``, the identity left out: the rotations by ``2 pi k / n``
        (``n`` up to :data:`MAX_SYMMETRY_ORDER`; the largest ``n`` that fits gives them all),
        then the mirrors.

    Examples
    --------
    >>> square = load([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> len(symmetries(square))  # 3 rotations, 4 mirrors
    7
    """
    c = shape.centroid
    geometry = shape.geometry

    def fits(matrix):
        moved = affinity.affine_transform(geometry, [*matrix.ravel(), *(c - matrix @ c)])
        return shapely.symmetric_difference(moved, geometry).area <= tol * shape.area

    out = []
    for n in range(MAX_SYMMETRY_ORDER, 1, -1):
        a = 2 * math.pi / n
        if fits(np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])):
            for k in range(1, n):
                a = 2 * math.pi * k / n
                out.append(np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]))
            break
    # A mirror axis through the centroid maps the farthest vertices onto themselves: it runs
    # through one of them or halfway between two neighbours (by angle).
    xy = shapely.get_coordinates(geometry.boundary) - c
    radius = np.hypot(xy[:, 0], xy[:, 1])
    far = np.unique(np.round(np.arctan2(*xy[radius >= radius.max() * (1 - 1e-6)].T[::-1]), 9))
    wrap = np.where(np.arange(len(far)) == len(far) - 1, 2 * np.pi, 0.0)
    halves = (far + np.roll(far, -1) + wrap) / 2
    seen: list[float] = []
    for theta in np.concatenate([far, halves])[: 4 * MAX_SYMMETRY_ORDER]:
        t = float(theta % np.pi)
        if any(abs(t - u) < 1e-6 or abs(abs(t - u) - np.pi) < 1e-6 for u in seen):
            continue
        seen.append(t)
        mirror = np.array([[math.cos(2 * t), math.sin(2 * t)], [math.sin(2 * t), -math.cos(2 * t)]])
        if fits(mirror):
            out.append(mirror)
    return np.array([np.column_stack([m, c - m @ c]) for m in out]).reshape(-1, 2, 3)


def split_parts(shape: Shape) -> tuple[Shape, ...]:
    """Return every connected part of a shape as a Shape of its own, largest first.

    Part ``k`` is named ``"<name>#<k>"`` (``k`` is its index for ``part=k``); a shape of one
    part comes back as it is.

    Examples
    --------
    >>> wkt = "MULTIPOLYGON (((0 0, 2 0, 2 2, 0 2, 0 0)), ((5 0, 6 0, 6 1, 5 1, 5 0)))"
    >>> two = load(shapely.from_wkt(wkt))
    >>> [(p.name, p.area) for p in split_parts(two)]
    [('shape#0', 4.0), ('shape#1', 1.0)]
    """
    parts = shape.parts
    if len(parts) == 1:
        return (shape,)
    return tuple(
        Shape(
            geometry=p,
            name=f"{shape.name}#{k}",
            source=shape.source,
            units=shape.units,
            mm_per_unit=shape.mm_per_unit,
            loader=_with_part(shape.loader, k),
        )  # fmt: skip
        for k, p in enumerate(parts)
    )


#: A run of glyph-like parts: at least this many pieces ...
GLYPH_MIN_PIECES = 4
#: ... whose total area is at most this fraction of the sheet's (every part's) area.
GLYPH_MAX_AREA_FRACTION = 0.05


def text_parts(parts) -> tuple[bool, ...]:
    """Return which parts of a sheet look like text drawn as outlines (glyphs), not parts.

    A geometric test (the loaders do not read text): a part is a glyph when it belongs to a
    row of at least ``GLYPH_MIN_PIECES`` small pieces side by side, like the letters of a
    line of text. Two pieces are neighbours when their bounding boxes overlap vertically by
    at least half the lower one's height and the gap between them is at most the taller
    one's height; a row is a chain of neighbours. A row is text when it is wider than twice
    its height, its pieces do not all have the same area (the letters differ: a row of
    identical washers is parts), and together they cover at most
    ``GLYPH_MAX_AREA_FRACTION`` of the area of every part (labels are small next to the
    parts they name). A calibration box drawn as a rectangle with an SVG ``<text>`` label
    inside is a rectangle to this test, and a part.

    Parameters
    ----------
    parts : sequence of Shape
        The parts of one sheet (:func:`split_parts`).

    Returns
    -------
    tuple of bool
        One flag per part, ``True`` for a glyph.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> plate = load(box(0, 0, 100, 60))
    >>> word = [load(box(10 + 5 * i, 70, 13 + 5 * i, 74 + 2 * (i % 2))) for i in range(5)]
    >>> text_parts([plate, *word])
    (False, True, True, True, True, True)
    >>> text_parts([plate, *[load(box(10 + 5 * i, 70, 13 + 5 * i, 74)) for i in range(5)]])
    (False, False, False, False, False, False)
    """
    parts = list(parts)
    n = len(parts)
    if n < GLYPH_MIN_PIECES:
        return (False,) * n
    b = np.array([p.bounds for p in parts], dtype=float)
    area = np.array([p.area for p in parts], dtype=float)
    h = b[:, 3] - b[:, 1]
    overlap = np.minimum(b[:, None, 3], b[None, :, 3]) - np.maximum(b[:, None, 1], b[None, :, 1])
    gap = np.maximum(b[None, :, 0] - b[:, None, 2], b[:, None, 0] - b[None, :, 2])
    near = (overlap >= 0.5 * np.minimum(h[:, None], h[None, :])) & (
        gap <= np.maximum(h[:, None], h[None, :])
    )
    label = np.arange(n)  # connected rows: propagate the smallest index through neighbours
    for _ in range(n):
        new = np.where(near, label[None, :], n).min(axis=1)
        new = np.minimum(new, label)
        if np.array_equal(new, label):
            break
        label = new
    flags = np.zeros(n, dtype=bool)
    for row in np.unique(label):
        members = np.flatnonzero(label == row)
        if len(members) < GLYPH_MIN_PIECES:
            continue
        width = b[members, 2].max() - b[members, 0].min()
        height = b[members, 3].max() - b[members, 1].min()
        a = area[members]
        if (width > 2 * height and a.max() > 1.25 * a.min()
                and a.sum() <= GLYPH_MAX_AREA_FRACTION * area.sum()):  # fmt: skip
            flags[members] = True
    return tuple(bool(f) for f in flags)


def _parts(geometry) -> tuple[Polygon, ...]:
    parts = list(getattr(geometry, "geoms", [geometry]))
    order = sorted(range(len(parts)), key=lambda i: (-parts[i].area, i))
    return tuple(parts[i] for i in order)


def load(
    source,
    *,
    name: str | None = None,
    format: str | None = None,
    repair: bool = False,
    part: Literal["largest"] | int | str | None = None,
    units: str | None = None,
    source_units: str | None = None,
    default_units: str | None = None,
    fill: Literal["as drawn", "outer"] = "as drawn",
    keep_tiny_holes: bool = False,
    **options: Any,
) -> Shape:
    """Load a part outline and validate it.

    Parameters
    ----------
    source : str, os.PathLike, shapely geometry, (V, 2) array_like or Shape
        A file (``.geojson``/``.json``, ``.wkt``, ``.svg``, ``.dxf``, ``.stl``/``.obj``/``.ply``),
        a shapely Polygon/MultiPolygon, a ``(V, 2)`` ring of coordinates (closed or not), or a
        Shape (re-validated, with ``part``/``units`` applied).
    name : str, optional
        Name of the shape; by default the file's stem, else ``"shape"``.
    format : {"geojson", "wkt", "svg", "dxf", "mesh"}, optional
        Override the format guessed from the file suffix.
    repair : bool, default False
        Repair a self-intersecting outline with ``shapely.make_valid`` (which keeps every piece
        of area; ``buffer(0)`` is never used because it silently drops area). Without it a
        self-intersection is an error.
    part : "largest", int or str, optional
        Select one connected part: the largest, the ``i``-th in order of decreasing area, or
        the GeoJSON feature whose ``id`` (or ``properties.name``) matches. By default all parts
        are kept.
    units : str, optional
        Convert coordinates to this unit (one of :data:`MM_PER_UNIT` or an alias such as
        ``"inch"``, any case); the source's unit must be known, or given as ``source_units``.
    source_units : str, optional
        The unit of the source's coordinates, for sources that do not declare one (WKT,
        GeoJSON, meshes, a DXF without ``$INSUNITS``); it overrides a unit the file declares,
        with a warning when they differ.
    default_units : str, optional
        The unit of a source that declares none; a unit the file declares wins (a batch of
        mixed files: the SVGs in px and the DXFs with ``$INSUNITS`` keep theirs). Not with
        ``source_units``.
    fill : {"as drawn", "outer"}, default "as drawn"
        ``"outer"``: every part filled to its outer boundary, holes dropped (a silhouette,
        e.g. a drafting side view whose thread lines close an inner rectangle).
    **options
        Reader options. SVG: ``stroke`` (bool or a stroke width: thicken stroke-only elements
        into outlines), ``ppi``, ``outlines`` (read closed paths as region boundaries, nested
        even-odd; by default when nothing is filled), ``page`` (clip to the page, default
        True), ``join_tolerance`` (reading outlines: subpath ends closer than this, in user
        units, are joined, so a subpath returning to its start and open subpaths meeting end
        to end close; default 1e-4 of the drawing's size, or the widest stroke of an open
        subpath when wider). DXF: ``layer`` (a name or a list of
        names), ``join_tolerance`` (curve ends closer than this, in drawing units, are
        joined; default 1e-4 of the drawing's size). Mesh: ``axis`` (``"x"``, ``"y"``,
        ``"z"`` or a 3-vector; default ``"z"``) and ``height`` (cross-section at that height
        along the axis instead of the silhouette).

    keep_tiny_holes : bool, default False
        Keep holes too small to be features: by default a hole of less than
        :data:`TINY_HOLE_AREA` of its part's area, or narrower (twice its area over its
        perimeter) than :data:`TINY_HOLE_WIDTH` of the drawing's size, is filled, with one
        warning saying how many (the burn-correction loops a laser-cut drawing leaves at slot
        corners are such holes, invisible on the part and each a spurious set of contacts).

    Returns
    -------
    Shape

    Raises
    ------
    ShapeLoadError
        The file is missing, unreadable, empty or malformed (:class:`UnknownFormatError` for an
        unknown suffix).
    GeometryError
        No closed region, zero area, non-finite coordinates (:class:`NoRegionError`,
        :class:`GeometryError`), a self-intersection (:class:`SelfIntersectionError`), or a part
        selection that does not exist (:class:`MultiplePartsError`).
    InputError
        An unknown option or a bad argument value.

    Examples
    --------
    >>> import planargrasp
    >>> sq = planargrasp.load([(0, 0), (2, 0), (2, 2), (0, 2)], name="square")
    >>> sq.area, sq.geometry.exterior.is_ccw
    (4.0, True)
    >>> planargrasp.load([(0, 0), (1, 1), (1, 0), (0, 1)])
    Traceback (most recent call last):
    ...
    planargrasp.errors.SelfIntersectionError: shape: the outline intersects itself ...
    """
    units, source_units, default_units = _check_load(units, source_units, default_units, fill,
                                                     part, keep_tiny_holes)  # fmt: skip
    named = name is not None
    geometry, label, src, name, source_unit, mm_per_unit, feature_ids = _source(
        source, name, format, options
    )
    geometry = _region(geometry, label, repair, fill, part, feature_ids, keep_tiny_holes)
    source_units = _source_unit(label, source_unit, mm_per_unit, source_units, default_units)
    geometry, source_unit, mm_per_unit = _convert(
        geometry, label, source_unit, mm_per_unit, units, source_units
    )
    loader = _loader(source, format, options, part, fill, repair, keep_tiny_holes)
    if part is not None and part != "largest" and not named and not isinstance(source, Shape):
        name = f"{name}#{part}"  # one part of a sheet, named as --part all names it
    return Shape(
        geometry=geometry,
        name=name or "shape",
        source=src,
        units=source_unit,
        mm_per_unit=mm_per_unit,
        loader=loader,
    )


def _check_load(units, source_units, default_units, fill, part, keep_tiny):
    """Check ``load``'s arguments; return the three units' canonical names (or None)."""
    units, source_units, default_units = (
        None if u is None else unit_name(u, n)
        for u, n in ((units, "units"), (source_units, "source_units"),
                     (default_units, "default_units"))
    )  # fmt: skip
    if fill not in ("as drawn", "outer"):
        raise InputError(f"fill: expected 'as drawn' or 'outer', got {fill!r}")
    if isinstance(part, bool) or (part is not None and not isinstance(part, (int, str))):
        raise InputError(f"part: expected 'largest', an index or an id, got {part!r}")
    if not isinstance(keep_tiny, bool):
        raise InputError(f"keep_tiny_holes: expected True or False, got {keep_tiny!r}")
    return units, source_units, default_units


def _region(geometry, label, repair, fill, part, feature_ids, keep_tiny):
    """Return the validated, filled, selected region of what a reader gave."""
    try:
        geometry = _validate(geometry, label, repair)
        if fill == "outer":
            outers = [Polygon(p.exterior) for p in getattr(geometry, "geoms", [geometry])]
            geometry = _validate(shapely.union_all(outers), label, repair)
        geometry = _select_part(geometry, part, feature_ids, label, repair)
        return geometry if keep_tiny else _fill_tiny_holes(geometry, label)
    except shapely.errors.ShapelyError as exc:  # GEOS on degenerate input: say so, by name
        raise GeometryError(label, f"the outline cannot be processed ({exc})") from None


def _loader(source, format, options, part, fill, repair, keep_tiny) -> MappingProxyType:
    """Return how a source was read (:attr:`Shape.loader`)."""
    loader = dict(source.loader) if isinstance(source, Shape) else {}
    if isinstance(source, (str, os.PathLike)):
        loader.update(io.reading_options(source, format, options))
    elif not isinstance(source, Shape):
        loader["format"] = "geometry"
    if part is not None:
        loader["part"] = part
    if fill != "as drawn" or "fill" in loader:
        loader["fill"] = fill
    if repair:
        loader["repair"] = True
    if keep_tiny:
        loader["keep_tiny_holes"] = True
    return _frozen(loader)


def _frozen(loader: dict) -> MappingProxyType:
    """Return loader settings as a read-only mapping (JSON values: a vector as a list)."""
    return MappingProxyType(json.loads(json.dumps(loader, sort_keys=True)))


def _with_part(loader, k: int):
    """Return loader settings with ``part`` set to ``k`` (a part split out of a sheet)."""
    return _frozen({**loader, "part": k}) if loader else loader


def _source(source, name, format, options):
    """Read any source: ``(geometry, label, src, name, unit, mm_per_unit, feature_ids)``."""
    feature_ids: dict[str, BaseGeometry] = {}
    mm_per_unit = None
    source_unit = None
    if isinstance(source, Shape):
        io.check_options("geometry", options, str(source.source or source.name))
        geometry, label = source.geometry, source.source or source.name
        source_unit, mm_per_unit = source.units, source.mm_per_unit
        name = name or source.name
        src = source.source
    elif isinstance(source, BaseGeometry):
        io.check_options("geometry", options, "geometry")
        geometry, label, src = source, name or "shape", None
    elif isinstance(source, (str, os.PathLike)):
        label = src = str(Path(source))
        reading = io.read(source, format, **options)
        geometry, source_unit, mm_per_unit, feature_ids = reading
        name = name or Path(source).stem
    else:
        io.check_options("geometry", options, "coordinates")
        geometry = io.from_coordinates(source, name or "shape")
        label, src = name or "shape", None
    return geometry, label, src, name, source_unit, mm_per_unit, feature_ids


def _source_unit(label, declared, mm_per_unit, source_units, default_units):
    """Return the unit to read the source in (None: the file's own, or none).

    ``source_units`` (a warning when the file says another), else the file's unit, else
    ``default_units``.
    """
    if default_units is not None and source_units is not None:
        raise InputError("default_units: give source_units (every file) or default_units "
                         "(the files that declare no unit), not both")  # fmt: skip
    if source_units is None:
        return default_units if mm_per_unit is None else None
    if mm_per_unit is not None and declared != source_units:
        warnings.warn(
            f"{label}: the file says its unit is {declared}, read as {source_units} "
            "(source_units overrides it; default_units applies only to files with no unit)",
            stacklevel=3,
        )
    return source_units


def _convert(geometry, label, source_unit, mm_per_unit, units, source_units):
    """Apply ``source_units`` and convert to ``units``: ``(geometry, unit, mm_per_unit)``."""
    if source_units is not None:
        source_unit, mm_per_unit = source_units, mm_per(source_units)
    if units is not None and units != source_unit:
        if mm_per_unit is None:
            raise InputError(
                f"units: cannot convert {label} to {units!r}: it does not say its unit; "
                "give the unit it is drawn in as source_units (--source-units)"
            )
        factor = mm_per_unit / mm_per(units)
        geometry = affinity.scale(geometry, factor, factor, origin=(0, 0))
        source_unit, mm_per_unit = units, mm_per(units)
    return geometry, source_unit, mm_per_unit


#: A hole of less than this share of its part's area is not a feature (``keep_tiny_holes``).
TINY_HOLE_AREA = 1e-5
#: Nor is a hole narrower (2 area / perimeter) than this share of the drawing's size.
TINY_HOLE_WIDTH = 1e-4


def _fill_tiny_holes(geometry, label):
    """Return ``geometry`` with its tiny holes filled, saying how many (see ``load``)."""
    polys = list(getattr(geometry, "geoms", [geometry]))
    x0, y0, x1, y1 = geometry.bounds
    size = math.hypot(x1 - x0, y1 - y0)
    out, dropped = [], 0
    for p in polys:
        area = Polygon(p.exterior).area
        keep = []
        for ring in p.interiors:
            hole = Polygon(ring)
            tiny = hole.area < TINY_HOLE_AREA * area
            tiny = tiny or 2 * hole.area / max(ring.length, 1e-300) < TINY_HOLE_WIDTH * size
            dropped += tiny
            if not tiny:
                keep.append(ring)
        out.append(Polygon(p.exterior, keep) if len(keep) < len(p.interiors) else p)
    if not dropped:
        return geometry
    warnings.warn(
        f"{label}: {dropped} tiny hole(s) filled (each under {TINY_HOLE_AREA:g} of its part's "
        f"area or narrower than {TINY_HOLE_WIDTH:g} of the drawing's size: burn-correction "
        "loops and slivers, not features); keep_tiny_holes=True (--keep-tiny-holes) keeps them",
        PlanarGraspWarning,
        stacklevel=5,
    )
    return out[0] if len(out) == 1 else MultiPolygon(out)


def _validate(geometry, label, repair):
    """Check a geometry and return it oriented: exteriors CCW, holes CW."""
    xyz = shapely.get_coordinates(geometry, include_z=True)
    if xyz.size and not np.isnan(xyz[:, 2]).all():
        warnings.warn(
            f"{label}: 3D coordinates: the z values are dropped (a part outline is planar)",
            PlanarGraspWarning,
            stacklevel=3,
        )
        geometry = shapely.force_2d(geometry)
    coords = shapely.get_coordinates(geometry)
    if coords.size and not np.isfinite(coords).all():
        raise GeometryError(label, "non-finite coordinates (NaN or inf) in the outline")
    if coords.size and np.abs(coords).max() > MAX_COORDINATE:
        raise GeometryError(
            label,
            f"coordinates as large as {np.abs(coords).max():.3g}; planargrasp reads coordinates "
            f"up to {MAX_COORDINATE:g} in magnitude (convert the units, or move the drawing)",
        )
    if coords.size:
        extent = float(np.hypot(*np.ptp(coords, axis=0)))
        if 0 < extent < MIN_SIZE:
            raise GeometryError(
                label, f"the drawing is {extent:.3g} across; planargrasp reads drawings at "
                f"least {MIN_SIZE:g} across (convert the units)"
            )  # fmt: skip
    polygons = polygonal(geometry)
    if polygons is None:
        kinds = sorted({g.geom_type for g in leaves(geometry)}) or ["nothing"]
        raise NoRegionError(label, f"no closed region: the source holds only {', '.join(kinds)}")
    if not shapely.is_valid(polygons):
        if not repair:
            raise SelfIntersectionError(
                label,
                f"the outline intersects itself ({shapely.is_valid_reason(polygons)}); "
                "pass repair=True (--repair) to fix it with make_valid",
            )
        polygons = polygonal(shapely.make_valid(polygons))
    if polygons is None or polygons.area <= 0.0:
        raise NoRegionError(label, "the outline has zero area")
    # Drop zero-area slivers that make_valid or a union may leave, then orient.
    parts = [p for p in getattr(polygons, "geoms", [polygons]) if p.area > 0.0]
    polygons = parts[0] if len(parts) == 1 else MultiPolygon(parts)
    return shapely.orient_polygons(polygons, exterior_cw=False)


def _select_part(geometry, part, feature_ids, label, repair):
    if part is None:
        return geometry
    parts = _parts(geometry)
    if isinstance(part, str) and part != "largest":
        if part not in feature_ids:
            known = ", ".join(sorted(feature_ids)) or "none"
            raise MultiplePartsError(label, f"part: no part with id {part!r} (ids: {known})")
        sub = _validate(feature_ids[part], label, repair)
        return sub
    index = 0 if part == "largest" else part
    if not -len(parts) <= index < len(parts):
        raise MultiplePartsError(
            label, f"part: index {index} out of range, the outline has {len(parts)} part(s)"
        )
    return parts[index]


def require_single_part(shape: Shape) -> Polygon:
    """Return the only part of ``shape``, or raise :class:`MultiplePartsError`."""
    parts = shape.parts
    if len(parts) > 1:
        areas = ", ".join(f"{p.area:.4g}" for p in parts[:5])
        layers = ""
        if shape.source and Path(shape.source).suffix.lower() == ".dxf":
            found = io.dxf_layers(shape.source)
            if len(found) > 1:  # the parts may be a part and its guides and texts
                shown = ", ".join(f"{k!r} ({n} curve{'s' * (n != 1)})"
                                  for k, n in list(found.items())[:8])  # fmt: skip
                more = f", and {len(found) - 8} more" if len(found) > 8 else ""
                layers = (f"; its layers: {shown}{more}: layer='NAME' (--layer NAME) reads "
                          "only those")  # fmt: skip
        raise MultiplePartsError(
            shape.source or shape.name,
            f"{len(parts)} disjoint parts (areas {areas}{', ...' if len(parts) > 5 else ''}); "
            "a grasp holds one rigid part: select one with part='largest' (--part largest), "
            f"an index or an id, or plan every part with --part all{layers}",
        )
    return parts[0]
