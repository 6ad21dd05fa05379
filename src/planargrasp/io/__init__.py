"""Readers of part files: one registry from file suffix to reader, and :func:`read` behind it.

Each reader turns a file into a shapely geometry plus what the file says about its units
(:class:`Reading`); :func:`planargrasp.load` then validates, orients and selects. The readers
live in private modules (``_text``: WKT and GeoJSON, ``_svg``, ``_dxf``, ``_mesh``), share
the region builder of ``_regions`` and the unit table of ``_units``, and are imported only
when a file of theirs is read (svgelements, ezdxf and trimesh load on first use).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from shapely.geometry.base import BaseGeometry

from planargrasp.errors import InputError, PlanarGraspError, ShapeLoadError, UnknownFormatError
from planargrasp.io._regions import leaves, polygonal
from planargrasp.io._text import MAX_NESTING, from_coordinates, read_geojson, read_wkt
from planargrasp.io._units import MM_PER_UNIT, UNIT_ALIASES, mm_per, svg_unit_name, unit_name

__all__ = [
    "FORMATS",
    "MAX_NESTING",
    "MM_PER_UNIT",
    "READERS",
    "UNIT_ALIASES",
    "Reader",
    "Reading",
    "check_options",
    "dxf_layers",
    "from_coordinates",
    "leaves",
    "mm_per",
    "polygonal",
    "read",
    "reading_options",
    "unit_name",
]


class Reading(NamedTuple):
    """What a reader gives: the geometry (unchecked) and what the file says about it."""

    #: The geometry as read: any kind; :func:`planargrasp.load` validates it.
    geometry: BaseGeometry
    #: The length unit of the coordinates, ``None`` when the file does not say.
    unit: str | None
    #: Millimetres per coordinate unit, ``None`` when unknown.
    mm_per_unit: float | None
    #: GeoJSON feature ``id`` (or ``properties.name``) -> its geometry, for ``part=``.
    feature_ids: dict[str, BaseGeometry]


@dataclass(frozen=True)
class Reader:
    """One file format: its name, its reader and the options the reader accepts."""

    #: The format name (``format=``, ``--input-format``).
    format: str
    #: ``read(path, **options) -> Reading``.
    read: Callable[..., Reading]
    #: The option names ``read`` accepts.
    options: frozenset[str] = frozenset()
    #: Whether an empty file is refused before the reader sees it (the text readers say so
    #: themselves, after decoding).
    binary: bool = True
    #: The options' defaults (those of the reader function; a test checks they agree), so that
    #: a record can say with what the file was read even where nothing was given.
    defaults: tuple[tuple[str, Any], ...] = ()


def _read_wkt(path) -> Reading:
    return Reading(read_wkt(path), None, None, {})


def _read_geojson(path) -> Reading:
    geometry, feature_ids = read_geojson(path)
    return Reading(geometry, None, None, feature_ids)


def _read_svg(path, **options) -> Reading:
    from planargrasp.io._svg import read_svg

    geometry, declared, mm_per_unit = read_svg(path, **options)
    return Reading(geometry, svg_unit_name(declared, mm_per_unit), mm_per_unit, {})


def _read_dxf(path, **options) -> Reading:
    from planargrasp.io._dxf import read_dxf

    return Reading(*read_dxf(path, **options), {})


def _read_mesh(path, **options) -> Reading:
    from planargrasp.io._mesh import read_mesh

    return Reading(*read_mesh(path, **options), {})


_GEOJSON = Reader("geojson", _read_geojson, binary=False)
_MESH = Reader("mesh", _read_mesh, frozenset({"axis", "height"}), True,
               (("axis", "z"), ("height", None)))  # fmt: skip

#: File suffix -> its reader.
READERS: dict[str, Reader] = {
    ".geojson": _GEOJSON,
    ".json": _GEOJSON,
    ".wkt": Reader("wkt", _read_wkt, binary=False),
    ".svg": Reader(
        "svg",
        _read_svg,
        frozenset({"stroke", "ppi", "outlines", "page", "join_tolerance"}),
        True,
        (
            ("join_tolerance", None),
            ("outlines", None),
            ("page", True),
            ("ppi", 96.0),
            ("stroke", False),
        ),
    ),  # fmt: skip
    ".dxf": Reader(
        "dxf",
        _read_dxf,
        frozenset({"layer", "join_tolerance"}),
        True,
        (("join_tolerance", None), ("layer", None)),
    ),
    ".stl": _MESH,
    ".obj": _MESH,
    ".ply": _MESH,
}

#: File suffix -> format name.
FORMATS = {suffix: reader.format for suffix, reader in READERS.items()}

_BY_FORMAT = {reader.format: reader for reader in READERS.values()}


def _finite(value, positive=False) -> bool:
    ok = isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)
    return ok and math.isfinite(value) and (value > 0 or not positive)


_OPTION_CHECKS = {
    "layer": lambda v: (
        isinstance(v, str)
        or (isinstance(v, list | tuple) and bool(v) and all(isinstance(x, str) for x in v))
    ),
    "stroke": lambda v: isinstance(v, bool) or _finite(v, positive=True),
    "ppi": lambda v: _finite(v, positive=True),
    "axis": lambda v: (
        (isinstance(v, str) and v.lower() in ("x", "y", "z"))
        or (isinstance(v, list | tuple | np.ndarray) and len(v) == 3 and all(_finite(x) for x in v))
    ),
    "height": _finite,
    "outlines": lambda v: v is None or isinstance(v, bool),
    "page": lambda v: isinstance(v, bool),
    "join_tolerance": lambda v: v is None or (_finite(v) and v >= 0),
}
_OPTION_TYPES = {
    "layer": "a layer name or a list of layer names",
    "stroke": "True, False or a positive stroke width",
    "ppi": "a positive number of pixels per inch",
    "axis": "'x', 'y', 'z' or a 3-vector",
    "height": "a finite height",
    "outlines": "True, False or None",
    "page": "True or False",
    "join_tolerance": "a length >= 0 in drawing units",
}


def check_options(fmt: str, options: dict[str, Any], label: str) -> None:
    """Refuse reader options that ``fmt`` does not take, or values of the wrong kind.

    Parameters
    ----------
    fmt : str
        A format name, or ``"geometry"`` for in-memory input (which takes none).
    options : dict
        The reader options given to :func:`planargrasp.load`.
    label : str
        The source named in the message.

    Raises
    ------
    InputError
        An unknown option (the message lists the format's options) or a bad value.
    """
    reader = _BY_FORMAT.get(fmt)
    allowed = reader.options if reader is not None else frozenset()
    unknown = set(options) - allowed
    if unknown:
        names = ", ".join(sorted(allowed)) or "none"
        raise InputError(
            f"{label}: unknown option(s) {', '.join(sorted(unknown))} for {fmt} input "
            f"(options for it: {names})"
        )
    for name, value in options.items():
        if not _OPTION_CHECKS[name](value):
            raise InputError(f"{name}: expected {_OPTION_TYPES[name]}, got {value!r}")


def read(source, fmt: str | None = None, **options: Any) -> Reading:
    """Read a part file with the reader of its format.

    Parameters
    ----------
    source : str or os.PathLike
        The file.
    fmt : str, optional
        The format name (one of the values of :data:`FORMATS`); by default from the suffix.
    **options
        Options of that format's reader (see :func:`planargrasp.load`).

    Returns
    -------
    Reading
        The geometry as read (unchecked), its unit and millimetres per unit (``None`` when
        unknown) and the GeoJSON feature ids.

    Raises
    ------
    ShapeLoadError
        The file is missing, not a regular file, unreadable, empty or malformed; any failure
        of a reader or of the libraries under it is one, naming the file
        (:class:`UnknownFormatError` for an unknown suffix).
    InputError
        An unknown format name, an unknown option or a bad option value.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "sq.wkt"
    >>> _ = path.write_text("POLYGON ((0 0, 2 0, 2 2, 0 2, 0 0))")
    >>> reading = read(path)
    >>> reading.geometry.area, reading.unit
    (4.0, None)
    """
    path = Path(source)
    _check_file(path)
    fmt = fmt or FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise UnknownFormatError(
            path,
            f"unknown format {path.suffix or '(no suffix)'!r}; "
            f"expected one of {', '.join(sorted(FORMATS))} (or pass format=, --input-format)",
        )
    if fmt not in _BY_FORMAT:
        raise InputError(f"format: expected one of geojson, wkt, svg, dxf, mesh; got {fmt!r}")
    check_options(fmt, options, str(path))
    return _run(_BY_FORMAT[fmt], path, options)


def dxf_layers(path) -> dict[str, int]:
    """Return the curves on each layer of a DXF file (see :func:`planargrasp.io._dxf.dxf_layers`).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    dict of str to int
        Layer name -> curve entities on it, most first (empty if unreadable).
    """
    from planargrasp.io._dxf import dxf_layers as layers

    return layers(path)


def reading_options(source, fmt: str | None, options: dict[str, Any]) -> dict[str, Any]:
    """Return the format and every option a file is read with, defaults included.

    Parameters
    ----------
    source : str or os.PathLike
        The file.
    fmt : str, optional
        The format name given (by default from the suffix).
    options : dict
        The reader options given.

    Returns
    -------
    dict
        ``{"format": name, "options": {option: value}}`` (JSON-ready: a vector as a list), what
        a plan record says the file was read with (``None`` format for an unknown suffix).

    Examples
    --------
    >>> reading_options("part.stl", None, {"height": 2.0})
    {'format': 'mesh', 'options': {'axis': 'z', 'height': 2.0}}
    """
    fmt = fmt or FORMATS.get(Path(source).suffix.lower())
    reader = _BY_FORMAT.get(fmt)
    given = dict(reader.defaults if reader is not None else ())
    given.update(options)
    out = {k: (np.asarray(v).tolist() if isinstance(v, list | tuple | np.ndarray) else v)
           for k, v in sorted(given.items())}  # fmt: skip
    return {"format": fmt, "options": out}


def _check_file(path: Path) -> None:
    try:
        if not path.is_file():
            if path.is_dir():
                raise ShapeLoadError(path, "a directory, not a part file")
            problem = "not a regular file" if path.exists() else "no such file"
            raise ShapeLoadError(path, problem)
    except OSError as exc:  # a name too long, a permission, ...
        raise ShapeLoadError(path, f"cannot open ({exc.strerror or exc})") from None


def _run(reader: Reader, path: Path, options: dict[str, Any]) -> Reading:
    """Run one reader at the loader boundary: every failure a ShapeLoadError naming the file."""
    try:
        if reader.binary and path.stat().st_size == 0:
            raise ShapeLoadError(path, "the file is empty")
        reading = reader.read(path, **options)
    except (PlanarGraspError, Warning):  # a warning turned into an error (-W error) stays one
        raise
    except RecursionError:
        raise ShapeLoadError(path, "nested too deeply to read") from None
    except MemoryError:
        raise ShapeLoadError(path, "too large to read in memory") from None
    except Exception as exc:  # noqa: BLE001 - the loader boundary: say what failed, and where
        raise ShapeLoadError(
            path, f"cannot read the file ({type(exc).__name__}: {exc})"[:300]
        ) from None
    mm = reading.mm_per_unit
    if mm is not None and not (math.isfinite(mm) and mm > 0):
        raise ShapeLoadError(
            path, f"its declared size gives {mm!r} millimetres per unit (check the "
            "width, height and viewBox, or $INSUNITS)"
        )  # fmt: skip
    return reading
