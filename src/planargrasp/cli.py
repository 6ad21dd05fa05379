"""The ``planargrasp`` command line: argparse subcommands over the public API.

Exit codes: 0 success, 1 failure (one line on stderr), 2 usage error.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from planargrasp._db_cli import add_db_commands
from planargrasp._version import __version__
from planargrasp.errors import PlanarGraspError


def _shape_parent() -> argparse.ArgumentParser:
    """Options shared by every subcommand that loads a shape."""
    p = argparse.ArgumentParser(add_help=False)
    g = p.add_argument_group("shape loading")
    g.add_argument("shape", help="part outline: .geojson/.json, .wkt, .svg, .dxf, .stl/.obj/.ply")
    g.add_argument(
        "--input-format",
        dest="shape_format",
        choices=["geojson", "wkt", "svg", "dxf", "mesh"],
        help="read SHAPE as this format instead of guessing from the suffix",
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
        args.shape,
        format=args.shape_format,
        repair=args.repair,
        part=part,
        units=args.units,
        **options,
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


def _plan_parent() -> argparse.ArgumentParser:
    """Options of the grasp search, shared by ``plan``, ``report`` and ``db build``."""
    p = argparse.ArgumentParser(add_help=False)
    g = p.add_argument_group("grasp search")
    g.add_argument("--fingers", type=int, default=3, help="fingers per grasp (default 3)")
    f = g.add_mutually_exclusive_group()
    f.add_argument("--mu", type=float, help="Coulomb friction coefficient (default 0.5)")
    f.add_argument(
        "--friction-angle",
        type=float,
        metavar="DEG",
        help="friction angle in degrees (mu = tan(angle))",
    )
    g.add_argument("--top", type=int, default=10, help="how many grasps to keep (default 10)")
    g.add_argument(
        "--rank-by",
        choices=["epsilon", "epsilon_linf", "min_friction"],
        default="epsilon",
        help="ranking margin (default epsilon, the L1 Ferrari-Canny margin)",
    )
    g.add_argument(
        "--method",
        choices=["exact", "paper", "lp"],
        default="exact",
        help="force-closure test: exact (default), the paper's eq. (23) as printed "
        "(not exact), or a linear program (slow reference)",
    )
    g.add_argument(
        "--min-separation",
        type=float,
        default=0.0,
        metavar="D",
        help="finger width: no two contacts of a grasp closer than D (straight line)",
    )
    g.add_argument(
        "--diversity",
        type=float,
        default=0.0,
        metavar="D",
        help="no two returned grasps whose contacts all lie within D of each other "
        "along the boundary",
    )
    g.add_argument(
        "--check-access",
        action="store_true",
        help="drop contacts a finger cannot reach along the normal from outside",
    )
    g.add_argument(
        "--approach-length",
        type=float,
        metavar="L",
        help="approach segment length for --check-access (default 10%% of the "
        "bounding-box diagonal)",
    )
    g.add_argument(
        "--budget",
        type=int,
        help="test a seeded uniform sample of this many contact sets when there are more",
    )
    g.add_argument("--seed", type=int, default=0, help="seed for --budget sampling (default 0)")
    return p


def plan_kwargs(args) -> dict:
    """Map parsed ``_plan_parent`` and ``_sampling_parent`` options to :func:`plan` keywords."""
    import math

    if args.friction_angle is not None:
        if not 0 <= args.friction_angle < 90:
            raise PlanarGraspError(
                f"--friction-angle: expected degrees in [0, 90), got {args.friction_angle}"
            )
        mu = math.tan(math.radians(args.friction_angle))
    else:
        mu = 0.5 if args.mu is None else args.mu
    return {
        "fingers": args.fingers,
        "mu": mu,
        "count": args.count,
        "spacing": args.spacing,
        "top": args.top,
        "rank_by": args.rank_by,
        "method": args.method,
        "min_separation": args.min_separation,
        "diversity": args.diversity,
        "check_access": args.check_access,
        "approach_length": args.approach_length,
        "budget": args.budget,
        "rng": args.seed,
        "corner_angle": args.corner_angle,
        "corner_clearance": args.corner_clearance,
    }


def _shape_summary(shape):
    """Return :func:`planargrasp.plan.shape_json` plus the numbers a reader looks for."""
    from planargrasp.plan import shape_json

    return {
        **shape_json(shape),
        "area": shape.area,
        "bounds": list(shape.bounds),
        "parts": len(shape.parts),
        "holes": sum(len(p.interiors) for p in shape.parts),
    }


def _write_json(path, payload):
    Path(path).write_text(json.dumps(payload, indent=1) + "\n", encoding="utf-8")


def _cmd_sample(args):
    from planargrasp.plan import CONVENTIONS, contacts_json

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
                "conventions": dict(CONVENTIONS),
                "shape": _shape_summary(shape),
                "contacts": contacts_json(contacts),
            },
        )
        print(f"wrote {args.json}")
    if args.plot:
        from planargrasp.plotting import plot_contacts, save_figure

        ax = plot_contacts(shape, contacts)[0].axes
        save_figure(ax, args.plot)
        print(f"wrote {args.plot}")
    return 0


def _run_plan(args):
    from planargrasp.plan import plan

    shape = _load_shape(args)
    return plan(shape, progress=None, **plan_kwargs(args))


def _fmt(x, width=9):
    return f"{x:>{width}.4g}" if x == x else f"{'nan':>{width}}"


def print_plan(result, file=None) -> None:
    """Print a readable table of a plan's top grasps and its stats."""
    out = file or sys.stdout
    p, st, g = result.params, result.stats, result.grasps
    name = result.shape.name if result.shape is not None else "contacts"
    print(
        f"{name}: {st['contacts']} contacts, {p['fingers']} fingers, mu = {p['mu']:.4g} "
        f"(friction angle {p['friction_angle_deg']:.3g} deg), method {p['method']}",
        file=out,
    )
    sampled = f" (uniform sample of {st['total_sets']})" if st["sampled"] else ""
    print(
        f"{st['candidates']} contact sets{sampled}, {st['force_closure']} force-closure, "
        f"{st['seconds']:.3f} s",
        file=out,
    )
    if not len(g):
        print("no force-closure grasp found", file=out)
        return
    m = g.indices.shape[1]
    print(
        f"{'rank':>4}  {'contacts':<{4 * m + 2}} {'epsilon':>9} {'eps_linf':>9} "
        f"{'min_mu':>9}  points",
        file=out,
    )
    for k in range(len(g)):
        idx = " ".join(f"{i:>3}" for i in g.indices[k])
        pts = " ".join(f"({x:.3g}, {y:.3g})" for x, y in g.points[k])
        print(
            f"{k + 1:>4}  [{idx}] {_fmt(g.epsilon[k])} {_fmt(g.epsilon_linf[k])} "
            f"{_fmt(g.min_friction[k])}  {pts}",
            file=out,
        )


def write_csv(result, path) -> None:
    """Write the top grasps as CSV: one row per grasp, per-finger columns."""
    import csv

    g = result.grasps
    m = result.params["fingers"]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        head = ["rank", "epsilon", "epsilon_linf", "min_friction"]
        for j in range(m):
            head += [f"i{j}", f"x{j}", f"y{j}", f"nx{j}", f"ny{j}"]
        w.writerow(head)
        for k in range(len(g)):
            row = [
                k + 1,
                repr(float(g.epsilon[k])),
                repr(float(g.epsilon_linf[k])),
                repr(float(g.min_friction[k])),
            ]
            for j in range(m):
                row += [
                    int(g.indices[k, j]),
                    *map(float, g.points[k, j]),
                    *map(float, g.normals[k, j]),
                ]
            w.writerow(row)


def _cmd_plan(args):
    result = _run_plan(args)
    print_plan(result)
    if args.json:
        _write_json(args.json, result.to_json())
        print(f"wrote {args.json}")
    if args.csv:
        write_csv(result, args.csv)
        print(f"wrote {args.csv}")
    if args.plot:
        from planargrasp.plotting import plot_grasp, save_figure

        if not len(result.grasps):
            raise PlanarGraspError(f"--plot {args.plot}: no force-closure grasp to draw")
        ax = plot_grasp(result, 0)[0].axes
        save_figure(ax, args.plot)
        print(f"wrote {args.plot}")
    return 0


def _cmd_report(args):
    from planargrasp.report import write_report

    result = _run_plan(args)
    print_plan(result)
    written = write_report(result, args.out, format=args.format)
    for path in written or [args.out]:
        print(f"wrote {path}")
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

    pp = sub.add_parser(
        "plan",
        parents=[_shape_parent(), _sampling_parent(), _plan_parent()],
        help="find and rank the force-closure grasps of a part",
        description="Sample contacts on a part, test every m-finger contact set for force "
        "closure (exact test by default), rank the force-closure grasps by margin and print "
        "the best. Margins use the part's area centroid as torque reference and its largest "
        "centroid-to-outline distance as torque scale.",
    )
    pp.add_argument(
        "--json",
        metavar="OUT.json",
        help="write the whole plan as JSON (readable with planargrasp.Plan.from_json)",
    )
    pp.add_argument("--csv", metavar="OUT.csv", help="write the top grasps as CSV")
    pp.add_argument("--plot", metavar="OUT.png", help="draw the best grasp (.png, .svg, .pdf)")
    pp.set_defaults(func=_cmd_plan)

    rp = sub.add_parser(
        "report",
        parents=[_shape_parent(), _sampling_parent(), _plan_parent()],
        help="plan a part and write a multi-page report",
        description="Plan a part like 'planargrasp plan' and write an A4 report: the part, "
        "a gallery of the top grasps, a page per grasp with its central axes, distributions.",
    )
    rp.add_argument("--out", required=True, metavar="REPORT.pdf", help="output file")
    rp.add_argument(
        "--format",
        dest="format",
        choices=["pdf", "png"],
        default="pdf",
        help="pdf (one file) or png (one file per page)",
    )
    rp.set_defaults(func=_cmd_report)

    add_db_commands(
        sub,
        sampling_parent=_sampling_parent,
        plan_parent=_plan_parent,
        plan_kwargs=plan_kwargs,
    )
    return parser


def main(argv=None) -> int:
    """Run the command line; return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    # ezdxf's recover mode logs every repair it makes; the loader's own errors say what matters.
    logging.getLogger("ezdxf").setLevel(logging.ERROR)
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
