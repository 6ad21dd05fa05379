"""The ``sample``, ``plan`` and ``report`` commands: each takes the parsed arguments, returns 0.

Errors are raised as :class:`~planargrasp.errors.PlanarGraspError` (one line on stderr, exit
1, see :mod:`planargrasp.cli._main`); what they print is written by :mod:`planargrasp.cli._print`.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

from planargrasp._version import __version__
from planargrasp.cli import _options as options
from planargrasp.cli._poses import pose_request
from planargrasp.cli._print import csv_text, json_text, print_contacts, print_plan
from planargrasp.errors import InputError

#: Seconds after which a load that is still running says so on stderr (on a terminal only).
SLOW_LOAD_SECONDS = 5.0


def _load_shape(args):
    from planargrasp.shape import load

    quiet = getattr(args, "quiet", False)
    with options.slow_note(f"loading {args.shape}", SLOW_LOAD_SECONDS, False if quiet else None):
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
    print_contacts(shape, contacts)
    if args.json:
        payload = {
            "schema": CONTACTS_SCHEMA,
            "planargrasp": __version__,
            "conventions": CONVENTIONS,
            "shape": _shape_summary(shape),
            "contacts": contacts_record(contacts),
        }
        _say(options.write_text(args.json, json_text(payload), "--json"))
    if plot is not None:
        from planargrasp.plotting import plot_contacts, save_figure

        ax = plot_contacts(shape, contacts, numbers=True)[0].axes
        save_figure(ax, plot)
        print(f"wrote {plot}")
    return 0


def _run_plan(args, poses=None, **execution):
    """Plan the shape, or with ``--part all`` every part of it; return the list of plans.

    A pose request (``poses``) is checked against the part and the hand before planning.
    """
    from planargrasp.planner import plan

    shape = _load_shape(args)
    params = options.params_from_args(args)
    shapes = _sheet_parts(shape) if args.part == "all" else (shape,)
    if params.gripper is not None and shape.units is None:
        options.warn(
            f"{shape.name} has no unit, so the gripper's sizes are read in its drawing units; "
            "give --source-units or --default-units if they are millimetres (or another unit)"
        )
    if poses is not None:
        poses.check(shape, params.gripper)
    progress = False if getattr(args, "quiet", False) else None
    return [options.checked(plan, one, params, progress=progress, **execution) for one in shapes]


def _sheet_parts(shape):
    """Return the parts of a sheet for ``--part all``, without the text drawn as outlines.

    The parts that :func:`planargrasp.shape.text_parts` reads as glyphs (a row of small
    letter-like pieces) are named on stderr and skipped: ``--part K`` plans one of them.
    """
    from planargrasp.shape import split_parts, text_parts

    parts = split_parts(shape)
    glyphs = text_parts(parts)
    if any(glyphs):
        ids = [k for k, g in enumerate(glyphs) if g]
        listed = ", ".join(f"#{k}" for k in ids[:8]) + (", ..." if len(ids) > 8 else "")
        print(f"planargrasp: note: skipping {len(ids)} of the {len(parts)} parts of "
              f"{shape.name} ({listed}): they look like text drawn as outlines (glyphs side by "
              f"side, a label or a calibration mark); give --part {ids[0]} to plan one",
              file=sys.stderr)  # fmt: skip
    return tuple(p for p, g in zip(parts, glyphs, strict=True) if not g)


def _cmd_plan(args):
    plot = None if args.plot is None else options.figure_path(args.plot)
    export = None if args.export is None else args.export[1]
    if [args.json, args.csv, export].count("-") > 1:
        raise InputError("--json -, --csv -, --export F -: only one of them can go to stdout")
    poses = pose_request(args)
    if poses is not None and args.part == "all":
        raise InputError("--export: one part at a time (give --part N)")
    results = _run_plan(args, poses, time_limit=args.time_limit, prune=not args.no_prune,
                        workers=args.workers)  # fmt: skip
    to_stdout = "-" in (args.json, args.csv, export)
    out = sys.stderr if to_stdout else None
    if to_stdout and args.quiet:  # the table and "wrote" lines would be info on stderr
        out = io.StringIO()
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
        _say(options.write_text(args.json, json_text(payload), "--json"))
    if args.csv:
        _say(options.write_text(args.csv, csv_text(results), "--csv"))
    if poses is not None:
        line = poses.write(results[0])
        if line:
            print(line, file=out)
    if plot is not None:
        from planargrasp.plotting import plot_contacts, plot_grasp, save_figure

        for k, result in enumerate(results):
            where = plot if len(results) == 1 else plot.with_name(f"{plot.stem}-{k}{plot.suffix}")
            if len(result.grasps):
                ax = plot_grasp(result, 0).axes[0]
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
    compare = getattr(args, "compare", None)
    if compare and fmt != "html":
        raise InputError(f"--compare: only for an HTML report (--out REPORT.html), not {fmt}")
    if compare and args.part == "all":
        raise InputError("--compare: one part at a time (give --part N)")
    folder = Path(args.out).parent
    if not folder.is_dir():  # said before planning, not after
        raise InputError(f"--out {args.out}: the folder {folder} does not exist; create it first")
    if args.full and fmt == "html":
        raise InputError(
            "--full: the appendix is for PDF and PNG reports (the HTML page has "
            "no appendix); leave it out"
        )
    # only the appendix draws the distributions: the sheet does not need the sample (nor the
    # search that scores every set to draw it)
    sample = {"distribution": DISTRIBUTION_SAMPLE} if args.full else {}
    results = _run_plan(args, workers=args.workers, **sample)
    if compare:
        return _report_compare(args, results[0])
    for result in results:
        print_plan(result)
    full = {"full": True} if args.full else {}
    for path in write_report(results, args.out, format=fmt, progress=None, **full):
        print(f"wrote {path}")
    return 0


def _report_compare(args, first):
    """``report --compare``: this plan and the others, side by side at one scale."""
    from planargrasp.cli._compare import compared_plans
    from planargrasp.report_html import check_comparable, plan_labels, write_html_report

    plans = [first, *compared_plans(args, lambda a: _run_plan(a, workers=a.workers)[0])]
    check_comparable(plans, [str(args.shape)] + [f"--compare {s}" for s in args.compare])
    for k, (plan, label) in enumerate(zip(plans, plan_labels(plans), strict=True)):
        print(f"== plan {k + 1} of {len(plans)}: {label}")
        print_plan(plan)
    for path in write_html_report(plans, args.out, compare=True):
        print(f"wrote {path}")
    return 0
