"""The ``planargrasp`` command line: argparse subcommands over the public API.

Exit codes: 0 success, 1 failure (one line on stderr), 2 usage error.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import warnings

import numpy as np

from planargrasp import _cli_options as options
from planargrasp._db_cli import add_db_commands
from planargrasp._version import __version__
from planargrasp.errors import InputError, PlanarGraspError, PlanarGraspWarning

#: Seconds after which a load that is still running says so on stderr.
SLOW_LOAD_SECONDS = 2.0


def _load_shape(args):
    from planargrasp.shape import load

    with options.slow_note(f"loading {args.shape}", SLOW_LOAD_SECONDS):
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


def _json_text(payload) -> str:
    return json.dumps(payload, indent=1) + "\n"


def _say(line) -> None:
    if line:
        print(line)


def _cmd_sample(args):
    from planargrasp._records import CONTACTS_SCHEMA, CONVENTIONS, contacts_record
    from planargrasp.contacts import sample_contacts

    plot = None if args.plot is None else options.figure_path(args.plot)
    shape = _load_shape(args)
    params = options.params_from_args(args)
    contacts = options.checked(
        sample_contacts,
        shape,
        count=params.count,
        spacing=params.spacing,
        corner_angle=params.corner_angle,
        corner_clearance=params.corner_clearance,
    )
    unit = shape.units or "units"
    x0, y0, x1, y1 = (v + 0.0 for v in shape.bounds)  # no "-0"
    holes = sum(len(p.interiors) for p in shape.parts)
    print(
        f"{shape.name}: {_count(len(shape.parts), 'part')}, {_count(holes, 'hole')}, "
        f"area {shape.area:.6g} {unit}^2, bounds [{x0:.4g}, {x1:.4g}] x [{y0:.4g}, {y1:.4g}] "
        f"{unit}"
    )
    print(f"{len(contacts)} contacts, normals inward (unit), lengths in {_unit(shape)}")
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
        (px, py), (nx, ny) = contacts.points[i], contacts.normals[i]
        print(
            f"{i:>4} {_f(px, 10, '.4f')} {_f(py, 10, '.4f')} {_f(nx, 8, '.4f')} "
            f"{_f(ny, 8, '.4f')} {contacts.ring[i]:>5} {_f(contacts.s[i], 10, '.4f')}"
        )
    if args.json:
        payload = {
            "schema": CONTACTS_SCHEMA,
            "planargrasp": __version__,
            "conventions": CONVENTIONS,
            "shape": _shape_summary(shape),
            "contacts": contacts_record(contacts),
        }
        _say(options.write_text(args.json, _json_text(payload), "--json"))
    if plot is not None:
        from planargrasp.plotting import plot_contacts, save_figure

        ax = plot_contacts(shape, contacts, numbers=True)[0].axes
        save_figure(ax, plot)
        print(f"wrote {plot}")
    return 0


def _unit(shape) -> str:
    """Return the unit of a shape's lengths, or what to say when the file has none."""
    return shape.units if shape is not None and shape.units else "file units (unit not stated)"


def _count(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _f(x, width, spec) -> str:
    """Format a number, printing a rounding-level zero (-1.4e-17) as 0."""
    text = f"{x:{spec}}"
    if float(text) == 0:
        text = f"{0.0:{spec}}"
    return f"{text:>{width}}"


def _run_plan(args, **execution):
    """Plan the shape, or with ``--part all`` every part of it; return the list of plans."""
    from planargrasp.plan import plan
    from planargrasp.shape import split_parts

    shape = _load_shape(args)
    params = options.params_from_args(args)
    shapes = split_parts(shape) if args.part == "all" else (shape,)
    return [options.checked(plan, one, params, progress=None, **execution) for one in shapes]


def _fmt(x, width=9):
    return f"{x:>{width}.4g}" if x == x else f"{'nan':>{width}}"


def _point(x, y, size) -> str:
    """``(x, y)`` to 3 significant digits, coordinates within rounding of 0 printed as 0."""
    tiny = 1e-12 * max(size, 1.0)
    return "({:.3g}, {:.3g})".format(*(0.0 if abs(v) <= tiny else v for v in (x, y)))


def print_plan(result, file=None) -> None:
    """Print a readable table of a plan's top grasps, its stats and notes."""
    out = file or sys.stdout
    p, st, g = result.params, result.stats, result.grasps
    name = result.shape.name if result.shape is not None else "contacts"
    size = result.shape.size if result.shape is not None else float(np.ptp(result.contacts.points))
    friction = f"mu = {p.mu:.4g} (friction angle {p.friction_angle:.3g} deg)"
    if p.mu_range is not None:
        friction = f"mu in [{p.mu_range[0]:.4g}, {p.mu_range[1]:.4g}] (closure over all of it)"
    print(
        f"{name}: {st.contacts} contacts, {_count(p.fingers, 'finger')}, {friction}, "
        f"method {p.method}, lengths in {_unit(result.shape)}",
        file=out,
    )
    sampled = f" (uniform sample of {st.total_sets})" if st.sampled else ""
    found = f"{st.force_closure} force-closure"
    if not st.fc_counted:
        found = (f"{st.tested} tested, {st.force_closure} of them force-closure, "
                 f"{st.pruned} pruned by the bound")  # fmt: skip
    workers = f" on {st.workers} processes" if st.workers > 1 else ""
    print(f"{st.candidates} contact sets{sampled}, {found}, {st.seconds:.3f} s{workers}",
          file=out)  # fmt: skip
    for note in st.notes:
        if not note.startswith("pruned: "):  # said on the line above
            print(f"note: {note}", file=out)
    if not len(g):
        print("no force-closure grasp found", file=out)
        return
    m = g.indices.shape[1]
    tips = g.tip_centers
    print(
        f"{'rank':>4}  {'contacts':<{4 * m + 2}} {'epsilon':>9} {'eps_linf':>9} "
        f"{'min_mu':>9}  points" + ("  ->  fingertip centres (the pose)" if tips is not None
                                   else ""),
        file=out,
    )  # fmt: skip
    for k in range(len(g)):
        idx = " ".join(f"{i:>3}" for i in g.indices[k])
        pts = " ".join(_point(x, y, size) for x, y in g.points[k])
        if g.tolerance is not None:
            pts += f"  tolerance {g.tolerance[k]:.4g}"
        if g.pfc is not None:
            pts += f"  pfc {g.pfc[k]:.3f} [{g.pfc_ci[k, 0]:.3f}, {g.pfc_ci[k, 1]:.3f}]"
        if tips is not None:
            pts += "  ->  " + " ".join(_point(x, y, size) for x, y in tips[k])
        if g.jaw_center is not None:
            c = g.jaw_center[k]
            axis = np.degrees(g.jaw_theta[k])
            pts += (f"  jaw at {_point(c[0], c[1], size)}, axis {axis:.4g} deg, "
                    f"opening {g.jaw_opening[k]:.4g}")  # fmt: skip
        flag = "" if g.force_closure[k] else "  (not force-closure)"
        print(
            f"{k + 1:>4}  [{idx}] {_fmt(g.epsilon[k])} {_fmt(g.epsilon_linf[k])} "
            f"{_fmt(g.min_friction[k])}  {pts}{flag}",
            file=out,
        )
    _print_refined(result, size, out)


def _print_refined(result, size, out) -> None:
    """Print the refined grasps, each with its start (discrete rank or cluster) and gain."""
    r = result.refined
    if r is None:
        return
    name = {"epsilon": "epsilon", "epsilon_linf": "eps_linf", "min_friction": "-min_mu"}
    print(f"refined continuously along the outline ({name[r.measure]} maximised; each "
          "finger stays on its edge, corner clearance kept):", file=out)  # fmt: skip
    if not len(r):
        print("  no grasp to refine", file=out)
        return
    print(f"{'rank':>4}  {'from':>5} {name[r.measure]:>9} {'start':>9} {'gain':>9}  points",
          file=out)  # fmt: skip
    for k in range(len(r)):
        start = f"#{r.rank[k] + 1}" if r.rank[k] >= 0 else "other"
        pts = " ".join(_point(x, y, size) for x, y in r.points[k])
        flag = "" if r.force_closure[k] else "  (not force-closure)"
        print(f"{k + 1:>4}  {start:>5} {_fmt(r.value[k])} {_fmt(r.start_value[k])} "
              f"{_fmt(r.gain[k])}  {pts}{flag}", file=out)  # fmt: skip


def csv_text(results) -> str:
    """Return the top grasps of plans as CSV: one row per grasp, per-finger columns."""
    import csv
    import io

    from planargrasp._records import plan_csv

    # per-finger columns for the most contacts of a grasp (a parallel jaw has four ends)
    fingers = max(r.grasps.indices.shape[1] if len(r.grasps) else r.params.fingers
                  for r in results)  # fmt: skip
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    for k, result in enumerate(results):
        head, rows = plan_csv(result.to_json(), fingers=fingers)
        if k == 0:
            writer.writerow(head)
        writer.writerows(rows)
    return buffer.getvalue()


def _cmd_plan(args):
    plot = None if args.plot is None else options.figure_path(args.plot)
    if "-" in (args.json, args.csv) and args.json == args.csv:
        raise InputError("--json -, --csv -: only one of them can go to stdout")
    results = _run_plan(args, time_limit=args.time_limit, prune=not args.no_prune,
                        workers=args.workers)  # fmt: skip
    to_stdout = "-" in (args.json, args.csv)
    out = sys.stderr if to_stdout else None
    for k, result in enumerate(results):
        if len(results) > 1:
            x0, y0, x1, y1 = result.shape.bounds
            print(f"== part {k} of {len(results)}: {result.shape.name}, area "
                  f"{result.shape.area:.6g}, bounds [{x0:.4g}, {x1:.4g}] x [{y0:.4g}, {y1:.4g}]",
                  file=out)  # fmt: skip
        print_plan(result, file=out)
    if args.json:
        from planargrasp._records import PLANS_SCHEMA

        payload = results[0].to_json() if len(results) == 1 else {
            "schema": PLANS_SCHEMA, "plans": [r.to_json() for r in results]}  # fmt: skip
        _say(options.write_text(args.json, _json_text(payload), "--json"))
    if args.csv:
        _say(options.write_text(args.csv, csv_text(results), "--csv"))
    if plot is not None:
        from planargrasp.plotting import plot_contacts, plot_grasp, save_figure

        for k, result in enumerate(results):
            where = plot if len(results) == 1 else plot.with_name(f"{plot.stem}-{k}{plot.suffix}")
            if len(result.grasps):
                ax = plot_grasp(result, 0)[0].axes
            else:  # the part and its contacts, said to have no grasp: the file is written
                ax = plot_contacts(result.shape, result.contacts)[0].axes
                ax.set_title(f"{result.shape.name}: no force-closure grasp found")
            save_figure(ax, where)
            print(f"wrote {where}", file=out)
    return 0


def _plan_interrupted(args, exc=None):
    """On Ctrl-C: print the best grasps found so far (the table), say how far it got."""
    plan = getattr(exc, "plan", None)
    if plan is None:
        return "nothing was written"
    print_plan(plan, file=sys.stderr if "-" in (args.json, args.csv) else None)
    return "the table above is the best of the contact sets tested; nothing was written"


def _cmd_report(args):
    from planargrasp.report import DISTRIBUTION_SAMPLE, report_format, write_report

    fmt = report_format(args.out, args.format)
    results = _run_plan(args, distribution=DISTRIBUTION_SAMPLE, workers=args.workers)
    for result in results:
        print_plan(result)
    for path in write_report(results, args.out, format=fmt, progress=None):
        print(f"wrote {path}")
    return 0


def _workers_option(p):
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="processes to search in (default: every core for searches of 2 million sets or "
        "more); the result is the same for any N",
    )


def _shape_command(sub, name, *, sampling_only=False, **kw):
    """Add a subcommand that loads one shape: the shape argument, loading and search options."""
    p = sub.add_parser(name, allow_abbrev=False, **kw)
    p.add_argument("shape", help="part outline: .geojson/.json, .wkt, .svg, .dxf, .stl/.obj/.ply")
    options.add_loading_options(p)
    options.add_search_options(p, sampling_only=sampling_only)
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
        sampling_only=True,
        help="load a shape and sample contacts with inward normals",
        description="Load a part outline, sample contacts evenly by arc length (holes "
        "included) with inward unit normals, print them, optionally plot or write JSON.",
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
        help="write the whole plan as JSON (readable with planargrasp.Plan.from_json); "
        "- writes it to stdout (the table then goes to stderr)",
    )
    pp.add_argument("--csv", metavar="OUT.csv", help="write the top grasps as CSV (- for stdout)")
    pp.add_argument("--plot", metavar="OUT.png", help="draw the best grasp (.png, .svg, .pdf)")
    pp.add_argument(
        "--time-limit",
        type=float,
        metavar="SECONDS",
        help="stop testing contact sets after this long and give the best of those tested, "
        "marked partial (Ctrl-C does the same, then exits 130)",
    )
    _workers_option(pp)
    pp.add_argument(
        "--no-prune",
        action="store_true",
        help="test and score every contact set (the same grasps; slower, and force_closure "
        "then counts every force-closure set)",
    )
    pp.set_defaults(func=_cmd_plan, on_interrupt=_plan_interrupted)

    rp = _shape_command(
        sub,
        "report",
        help="plan a part and write a multi-page report",
        description="Plan a part like 'planargrasp plan' and write an A4 report: the part, "
        "a gallery of the top grasps, a page per grasp with its central axes, distributions.",
    )
    rp.add_argument(
        "--out",
        required=True,
        metavar="REPORT.pdf",
        help="output file: .pdf (one file) or .png (one file per page, REPORT-01.png, ...)",
    )
    rp.add_argument(
        "--format",
        dest="format",
        choices=["pdf", "png"],
        help="pdf or png (default: from the suffix of --out)",
    )
    _workers_option(rp)
    rp.set_defaults(func=_cmd_report)

    add_db_commands(sub)
    return parser


def main(argv=None) -> int:
    """Run the command line; return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    # ezdxf's recover mode logs every repair it makes; the loader's own errors say what matters.
    logging.getLogger("ezdxf").setLevel(logging.ERROR)
    with warnings.catch_warnings():
        warnings.simplefilter("always", PlanarGraspWarning)
        warnings.showwarning = _show_warning
        return _run(args)


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """Print a warning on one line, as the errors are (``planargrasp: warning: ...``)."""
    sys.stderr.write(f"planargrasp: warning: {message}\n")


def _run(args) -> int:
    try:
        return args.func(args)
    except PlanarGraspError as exc:
        print(f"planargrasp: error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        # The reader went away (`planargrasp ... | head`): stop quietly, as other tools do.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except OSError as exc:
        where = exc.filename or getattr(args, "shape", None) or "planargrasp"
        print(f"planargrasp: error: {where}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        hint = getattr(args, "on_interrupt", None)
        said = None
        if hint is not None:
            said = hint(args, exc) if hint is _plan_interrupted else hint(args)
        print(f"planargrasp: interrupted{'; ' + said if said else ''}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
