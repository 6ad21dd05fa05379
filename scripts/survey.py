"""Survey a folder of drawings before building a grasp database from it.

For every part file under the folder (any suffix planargrasp reads): its parts, holes, the
areas of the largest parts, its units, and every warning or the error its loading gives,
one block per file, then a summary line. Loading options are the library's defaults unless
given (``--outlines``, ``--join-tolerance``, ``--whole-drawing``, ``--layer``).

    python scripts/survey.py ../drawings
    python scripts/survey.py ../drawings --join-tolerance 0.05 --layer CUT
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import planargrasp as pg
from planargrasp.shape import FORMATS


def survey(path: Path, options: dict) -> tuple[str, list[str]]:
    """Load one file; return its summary line and what it said (warnings or the error)."""
    said: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t = time.perf_counter()
        try:
            shape = pg.load(path, **options)
        except pg.PlanarGraspError as exc:
            return f"{path}: not loaded", [f"error: {exc}"]
        seconds = time.perf_counter() - t
    said += [f"warning: {w.message}" for w in caught]
    parts = shape.parts
    holes = sum(len(p.interiors) for p in parts)
    unit = shape.units or "units (not stated)"
    areas = ", ".join(f"{p.area:.4g}" for p in parts[:5]) + (", ..." if len(parts) > 5 else "")
    line = f"{path}: {len(parts)} part(s), {holes} hole(s), areas {areas} {unit}^2, {seconds:.2f} s"
    return line, said


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path)
    ap.add_argument("--outlines", action="store_true", help="SVG: read closed paths as outlines")
    ap.add_argument("--whole-drawing", action="store_true", help="SVG: also what is off the page")
    ap.add_argument("--join-tolerance", type=float, help="DXF: join ends closer than this")
    ap.add_argument("--layer", action="append", help="DXF: only this layer (repeatable)")
    args = ap.parse_args()
    files = sorted(p for p in args.folder.rglob("*") if p.suffix.lower() in FORMATS)
    loaded = failed = warned = 0
    for path in files:
        options = {}
        fmt = FORMATS[path.suffix.lower()]
        if fmt == "svg" and args.outlines:
            options["outlines"] = True
        if fmt == "svg" and args.whole_drawing:
            options["page"] = False
        if fmt == "dxf" and args.join_tolerance is not None:
            options["join_tolerance"] = args.join_tolerance
        if fmt == "dxf" and args.layer:
            options["layer"] = args.layer
        line, said = survey(path, options)
        print(line)
        for text in said:
            print(f"    {text}")
        failed += line.endswith("not loaded")
        loaded += not line.endswith("not loaded")
        warned += bool(said) and not line.endswith("not loaded")
    print(f"{len(files)} file(s): {loaded} loaded ({warned} with warnings), {failed} not loaded")


if __name__ == "__main__":
    main()
