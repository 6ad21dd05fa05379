"""The ``planargrasp`` command line: argparse subcommands over the public API.

Exit codes: 0 success, 1 failure (one line on stderr), 2 usage error.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from planargrasp import _cli_options as options
from planargrasp._db_cli import add_db_commands
from planargrasp._version import __version__
from planargrasp.errors import PlanarGraspError


def _load_shape(args):
    from planargrasp.shape import load

    return load(args.shape, **options.load_options(args))


def _shape_summary(shape):
    """Return the shape's record plus the numbers a reader looks for."""
    from planargrasp._records import shape_record

    return {
        **shape_record(shape),
        "area": shape.area,
        "bounds": list(shape.bounds),
        "parts": len(shape.parts),
        "holes": sum(len(p.interiors) for p in shape.parts),
    }


def _write_json(path, payload):
    Path(path).write_text(json.dumps(payload, indent=1) + "\n", encoding="utf-8")


def _cmd_sample(args):
    from planargrasp._records import CONVENTIONS, contacts_record
    from planargrasp.contacts import sample_contacts

    shape = _load_shape(args)
    p = options.params_from_args(args)
    contacts = options.checked(
        sample_contacts,
        shape,
        count=p.count,
        spacing=p.spacing,
        corner_angle=p.corner_angle,
        corner_clearance=p.corner_clearance,
    )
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
                "shape": _shape_summary(shape),
                "contacts": contacts_record(contacts),
            },
        )
        print(f"wrote {args.json}")
    if args.plot:
        from planargrasp.plotting import plot_contacts, save_figure

        ax = plot_contacts(shape, contacts)[0].axes
        save_figure(ax, args.plot)
        print(f"wrote {args.plot}")
    return 0


def _run_plan(args, **execution):
    from planargrasp.plan import plan

    shape = _load_shape(args)
    return plan(shape, options.params_from_args(args), progress=None, **execution)


def _fmt(x, width=9):
    return f"{x:>{width}.4g}" if x == x else f"{'nan':>{width}}"


def print_plan(result, file=None) -> None:
    """Print a readable table of a plan's top grasps and its stats."""
    out = file or sys.stdout
    p, st, g = result.params, result.stats, result.grasps
    name = result.shape.name if result.shape is not None else "contacts"
    print(
        f"{name}: {st.contacts} contacts, {p.fingers} fingers, mu = {p.mu:.4g} "
        f"(friction angle {p.friction_angle:.3g} deg), method {p.method}",
        file=out,
    )
    sampled = f" (uniform sample of {st.total_sets})" if st.sampled else ""
    print(
        f"{st.candidates} contact sets{sampled}, {st.force_closure} force-closure, "
        f"{st.seconds:.3f} s",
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
        flag = "" if g.force_closure[k] else "  (not force-closure)"
        print(
            f"{k + 1:>4}  [{idx}] {_fmt(g.epsilon[k])} {_fmt(g.epsilon_linf[k])} "
            f"{_fmt(g.min_friction[k])}  {pts}{flag}",
            file=out,
        )


def write_csv(result, path) -> None:
    """Write the top grasps as CSV: one row per grasp, per-finger columns (see ``_records``)."""
    import csv

    from planargrasp._records import grasp_csv

    head, rows = grasp_csv(result.to_json()["grasps"], result.params.fingers)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        w.writerows(rows)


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
    from planargrasp.report import DISTRIBUTION_SAMPLE, write_report

    result = _run_plan(args, distribution=DISTRIBUTION_SAMPLE)
    print_plan(result)
    written = write_report(result, args.out, format=args.format)
    for path in written or [args.out]:
        print(f"wrote {path}")
    return 0


def _shape_command(sub, name, **kw):
    """Add a subcommand that loads one shape: the shape argument, loading and search options."""
    p = sub.add_parser(name, allow_abbrev=False, **kw)
    p.add_argument("shape", help="part outline: .geojson/.json, .wkt, .svg, .dxf, .stl/.obj/.ply")
    options.add_loading_options(p)
    options.add_search_options(p)
    return p


def build_parser() -> argparse.ArgumentParser:
    """Return the ``planargrasp`` argument parser."""
    parser = options.parser(
        prog="planargrasp",
        description="Exact force-closure grasp synthesis for 2D part outlines. Lengths are in "
        "the shape's units (see --units).",
    )
    parser.add_argument("--version", action="version", version=f"planargrasp {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    sp = _shape_command(
        sub,
        "sample",
        help="load a shape and sample contacts with inward normals",
        description="Load a part outline, sample contacts evenly by arc length (holes "
        "included) with inward unit normals, print them, optionally plot or write JSON. "
        "Only the contact sampling options matter here.",
    )
    sp.add_argument("--plot", metavar="OUT.png", help="draw the part and the contacts")
    sp.add_argument("--json", metavar="OUT.json", help="write the shape and contacts as JSON")
    sp.set_defaults(func=_cmd_sample)

    pp = _shape_command(
        sub,
        "plan",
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

    rp = _shape_command(
        sub,
        "report",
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

    add_db_commands(sub)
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
