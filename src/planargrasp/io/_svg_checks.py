"""Checks of an SVG's XML before svgelements reads it: expansion limits and finite numbers.

svgelements drops what it cannot read as a number (``nan``, ``inf``) and the point with it, so
``<polygon points="nan,nan 4,0 4,4 0,4"/>`` would load as a triangle: such an element is
refused here, named.
"""

from __future__ import annotations

import math
import re

from planargrasp.errors import ShapeLoadError


def local_name(tag) -> str:
    """Return an XML tag without its namespace (``""`` for comments and the like)."""
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


_local = local_name

#: Deepest element nesting read (deeper is refused before svgelements recurses into it).
MAX_SVG_DEPTH = 200

#: Most elements an SVG may expand to, ``use`` references included (a 2 KB file of groups
#: that each use the level below twice expands to millions of copies).
MAX_SVG_ELEMENTS = 200_000

_HREF = ("href", "{http://www.w3.org/1999/xlink}href")


def check_expansion(root, source) -> None:
    """Refuse an SVG nested deeper than MAX_SVG_DEPTH or expanding past MAX_SVG_ELEMENTS."""
    by_id = {}
    stack = [(root, 1)]
    while stack:
        elem, depth = stack.pop()
        if depth > MAX_SVG_DEPTH:
            raise ShapeLoadError(
                source, f"elements nested more than {MAX_SVG_DEPTH} deep; planargrasp reads at "
                "most that depth"
            )  # fmt: skip
        if elem.get("id") is not None:
            by_id.setdefault(elem.get("id"), elem)
        stack.extend((child, depth + 1) for child in elem)
    sizes: dict[int, int] = {}
    active: set[int] = set()

    def size(elem, chain):
        key = id(elem)
        if key in sizes:
            return sizes[key]
        if key in active or chain > MAX_SVG_DEPTH:
            raise ShapeLoadError(
                source, "a <use> refers to itself or its ancestors, or use references are "
                f"chained more than {MAX_SVG_DEPTH} deep"
            )  # fmt: skip
        active.add(key)
        total = 1
        for child in elem:
            total += size(child, chain + 1)
        if _local(elem.tag) == "use":
            ref = next((elem.get(a) for a in _HREF if elem.get(a)), None)
            target = by_id.get(ref[1:]) if ref and ref.startswith("#") else None
            if target is not None:
                total += size(target, chain + 1)
        active.discard(key)
        if total > MAX_SVG_ELEMENTS:
            raise ShapeLoadError(
                source, f"the drawing expands to more than {MAX_SVG_ELEMENTS:,} elements (use "
                "references repeated); planargrasp reads at most that many"
            )  # fmt: skip
        sizes[key] = total
        return total

    size(root, 1)


#: The geometry attributes of each element, checked for numbers that are not finite.
_COORDINATES = {
    "polygon": ("points",), "polyline": ("points",), "path": ("d",),
    "rect": ("x", "y", "width", "height", "rx", "ry"), "circle": ("cx", "cy", "r"),
    "ellipse": ("cx", "cy", "rx", "ry"), "line": ("x1", "y1", "x2", "y2"),
}  # fmt: skip
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_NOT_FINITE = re.compile(r"(?i)(?<![a-z])[-+]?(?:nan|inf(?:inity)?)(?![a-z])")


def check_finite(root, source) -> None:
    """Refuse an element whose coordinates hold NaN or an infinity (named, with its text)."""
    for elem in root.iter():
        name = local_name(elem.tag)
        for attr in _COORDINATES.get(name, ()):
            text = elem.get(attr)
            if text is None:
                continue
            bad = _NOT_FINITE.search(text)
            if bad is None:
                bad = next((m for m in _NUMBER.finditer(text)
                            if not math.isfinite(float(m.group()))), None)  # fmt: skip
            if bad is not None:
                shown = text if len(text) <= 60 else text[:57] + "..."
                ident = f' id="{elem.get("id")}"' if elem.get("id") is not None else ""
                raise ShapeLoadError(
                    source,
                    f'<{name}{ident} {attr}="{shown}">: {bad.group()!r} is not a '
                    "finite number; refusing the element rather than dropping its point",
                )
