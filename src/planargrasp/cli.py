"""The ``planargrasp`` command line: argparse subcommands over the public API.

Exit codes: 0 success, 1 failure (one line on stderr), 2 usage error.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from planargrasp import __version__
from planargrasp.errors import PlanarGraspError

CONVENTIONS = {
    "normals": "unit, pointing into the material (the direction a finger pushes)",
    "orientation": "exteriors counter-clockwise, holes clockwise, y axis up",
    "s": "arc length along the contact's ring from its first vertex, in the ring's direction",
}


def _shape_parent() -> argparse.ArgumentParser:
    """Options shared by every subcommand that loads a shape."""
    p = argparse.ArgumentParser(add_help=False)
    g = p.add_argument_group("shape loading")
    g.add_argument("shape", help="part outline: .geojson/.json, .wkt, .svg, .dxf, .stl/.obj/.ply")
    g.add_argument(
        "--format",
        choices=["geojson", "wkt", "svg", "dxf", "mesh"],
        help="override the format guessed from the suffix",
    )
    g.add_argument(
        "--part",
        help="select one part: 'largest', an index (by decreasing area) or a GeoJSON feature id",
    )
    g.add_argument(
        "--repair", action="store_true", help="repair a self-intersecting outline with make_valid"
    )
    g.add_argument("--units", help="convert coordinates to this unit (mm, cm, m, in, ft, pt, px)")
    g.add_argument(
        "--stroke",
        nargs="?",
        const=True,
        type=float,
        default=None,
        metavar="WIDTH",
        help="SVG: thicken stroke-only elements into outlines (optionally with WIDTH)",
    )
    g.add_argument("--layer", action="append", help="DXF: read only this layer (repeatable)")
    g.add_argument("--axis", help="mesh: projection axis x, y or z (default z)")
    g.add_argument(
        "--height", type=float, help="mesh: cross-section at this height instead of the silhouette"
    )
    return p


def _load_shape(args):
    from planargrasp.shape import load

    options = {}
    if args.stroke is not None:
        options["stroke"] = args.stroke
    if args.layer:
        options["layer"] = args.layer if len(args.layer) > 1 else args.layer[0]
    if args.axis is not None:
        options["axis"] = args.axis
    if args.height is not None:
        options["height"] = args.height
    part = args.part
    if part is not None and part.lstrip("-").isdigit():
        part = int(part)
    return load(
        args.shape, format=args.format, repair=args.repair, part=part, units=args.units, **options
    )


def _sampling_parent() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(add_help=False)
    g = p.add_argument_group("contact sampling")
    m = g.add_mutually_exclusive_group()
    m.add_argument("--count", type=int, help="number of contacts (default 64)")
    m.add_argument("--spacing", type=float, help="largest arc-length gap between contacts")
    g.add_argument(
        "--corner-clearance",
        type=float,
        help="no contact within this arc length "
        "of a real corner (default 0.5%% of the bounding-box diagonal)",
    )
    g.add_argument(
        "--corner-angle",
        type=float,
        default=15.0,
        help="turning angle in degrees above which a vertex is a corner (default 15)",
    )
    return p


def _sample_contacts(args, shape):
    from planargrasp.contacts import sample_contacts

    return sample_contacts(
        shape,
        count=args.count,
        spacing=args.spacing,
        corner_angle=args.corner_angle,
        corner_clearance=args.corner_clearance,
    )


def _shape_json(shape):
    return {
        "name": shape.name,
        "source": shape.source,
        "units": shape.units,
        "mm_per_unit": shape.mm_per_unit,
        "key": shape.key,
        "area": shape.area,
        "bounds": list(shape.bounds),
        "parts": len(shape.parts),
        "holes": sum(len(p.interiors) for p in shape.parts),
        "wkt": shape.geometry.wkt,
    }


def _contacts_json(contacts):
    return {
        "points": contacts.points.tolist(),
        "normals": contacts.normals.tolist(),
        "s": None if contacts.s is None else contacts.s.tolist(),
        "ring": None if contacts.ring is None else contacts.ring.tolist(),
        "edge": None if contacts.edge is None else contacts.edge.tolist(),
    }


def _write_json(path, payload):
    Path(path).write_text(json.dumps(payload, indent=1) + "\n", encoding="utf-8")


def _cmd_sample(args):
    shape = _load_shape(args)
    contacts = _sample_contacts(args, shape)
    unit = shape.units or "units"
    x0, y0, x1, y1 = shape.bounds
    print(
        f"{shape.name}: {len(shape.parts)} part(s), "
        f"{sum(len(p.interiors) for p in shape.parts)} hole(s), area {shape.area:.6g} "
        f"{unit}^2, bounds [{x0:.4g}, {x1:.4g}] x [{y0:.4g}, {y1:.4g}] {unit}"
    )
    print(f"{len(contacts)} contacts, normals inward (unit)")
    print(f"{'i':>4} {'x':>10} {'y':>10} {'nx':>8} {'ny':>8} {'ring':>5} {'s':>10}")
    rows = (
        range(len(contacts))
        if len(contacts) <= 20
        else [*range(10), None, *range(len(contacts) - 5, len(contacts))]
    )
    for i in rows:
        if i is None:
            print(f"{'...':>4}")
            continue
        p, n = contacts.points[i], contacts.normals[i]
        print(
            f"{i:>4} {p[0]:>10.4f} {p[1]:>10.4f} {n[0]:>8.4f} {n[1]:>8.4f} "
            f"{contacts.ring[i]:>5} {contacts.s[i]:>10.4f}"
        )
    if args.json:
        _write_json(
            args.json,
            {
                "planargrasp": __version__,
                "conventions": CONVENTIONS,
                "shape": _shape_json(shape),
                "contacts": _contacts_json(contacts),
            },
        )
        print(f"wrote {args.json}")
    if args.plot:
        from planargrasp.plotting import plot_contacts, save_figure

        ax = plot_contacts(shape, contacts)[0].axes
        save_figure(ax, args.plot)
        print(f"wrote {args.plot}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Return the ``planargrasp`` argument parser."""
    parser = argparse.ArgumentParser(
        prog="planargrasp",
        description="Exact force-closure grasp synthesis for 2D part outlines.",
    )
    parser.add_argument("--version", action="version", version=f"planargrasp {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    sp = sub.add_parser(
        "sample",
        parents=[_shape_parent(), _sampling_parent()],
        help="load a shape and sample contacts with inward normals",
        description="Load a part outline, sample contacts evenly by arc length (holes "
        "included) with inward unit normals, print them, optionally plot or write JSON.",
    )
    sp.add_argument("--plot", metavar="OUT.png", help="draw the part and the contacts")
    sp.add_argument("--json", metavar="OUT.json", help="write the shape and contacts as JSON")
    sp.set_defaults(func=_cmd_sample)
    return parser


def main(argv=None) -> int:
    """Run the command line; return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except PlanarGraspError as exc:
        print(f"planargrasp: error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"planargrasp: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("planargrasp: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
