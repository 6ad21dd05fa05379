"""The parser and the entry point: :func:`build_parser`, :func:`main` and the exit codes.

Exit codes: 0 success, 1 failure (one line on stderr), 2 usage error, 130 interrupted
(Ctrl-C), 141 the reader of stdout went away.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import warnings

from planargrasp import closure
from planargrasp._version import __version__
from planargrasp.cli import _options as options
from planargrasp.cli._commands import _cmd_plan, _cmd_report, _cmd_sample, _plan_interrupted
from planargrasp.cli._db import add_db_commands
from planargrasp.cli._poses import add_pose_options
from planargrasp.errors import KernelError, PlanarGraspError, PlanarGraspWarning

__all__ = ["build_parser", "main"]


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


def _version():
    """``planargrasp X.Y.Z (kernel: numba A.B.C)`` or ``(kernel: numpy)``."""
    try:
        kernel = closure.kernel_info()
    except KernelError as exc:
        kernel = f"none: {exc}"
    return f"planargrasp {__version__} (kernel: {kernel})"


def build_parser() -> argparse.ArgumentParser:
    """Return the ``planargrasp`` argument parser."""
    parser = options.parser(
        prog="planargrasp",
        description="Exact force-closure grasp synthesis for 2D part outlines. Lengths are in "
        "the shape's units (see --units).",
    )
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    _add_sample(sub)
    _add_plan(sub)
    _add_report(sub)
    add_db_commands(sub)
    return parser


def _add_sample(sub):
    """Add ``planargrasp sample``: load a shape, sample and print its contacts."""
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


def _add_plan(sub):
    """Add ``planargrasp plan``: find, rank and print the grasps of a part."""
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
        "-q",
        "--quiet",
        action="store_true",
        help="no progress bar nor slow-load line on stderr, and no table there when an output "
        "goes to stdout (warnings and errors are still printed)",
    )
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
    add_pose_options(pp)
    pp.set_defaults(func=_cmd_plan, on_interrupt=_plan_interrupted)


def _add_report(sub):
    """Add ``planargrasp report``: plan a part and write a sheet per part (``--full``: more)."""
    rp = _shape_command(
        sub,
        "report",
        help="plan a part and write a one-page report (an appendix with --full)",
        description="Plan a part like 'planargrasp plan' and write an A4 sheet per part: the "
        "part with its top grasps, the best three grasps, and the table of the top grasps "
        "with their pose (jaw centre, angle and opening; fingertip centres or contact "
        "points) and, with a task, the force they need. --full adds an appendix: the "
        "parameters and conventions, a gallery, a page per grasp with its central axes, "
        "the distributions. Or, with --out REPORT.html, one self-contained interactive page.",
    )
    rp.add_argument(
        "--out",
        required=True,
        metavar="REPORT.pdf",
        help="output file: .pdf (one file), .png (one file per page, REPORT-01.png, ...) or "
        ".html (one self-contained page: the picture and a sortable table of the top grasps)",
    )
    rp.add_argument(
        "--format",
        dest="format",
        choices=["pdf", "png", "html"],
        help="pdf, png or html (default: from the suffix of --out)",
    )
    rp.add_argument(
        "--compare",
        action="append",
        metavar="SPEC",
        help="HTML only, up to 3 times: another plan of the same part beside this one, at the "
        "same scale: a `plan --json` record (FILE.json), or the options that change, as "
        "'mu=0.3', 'fingers=2 mu=0.8', 'gripper=jaw.json' or 'gripper=jaw max-opening=60' "
        "(each NAME=VALUE is --NAME VALUE added to this command's options, a bare NAME a "
        "switch, commas separate several values)",
    )
    rp.add_argument(
        "--full",
        action="store_true",
        help="follow each part's sheet with the appendix: the part page (samples, "
        "parameters, conventions, notes), a gallery, a page per top grasp with its central "
        "axes, and the distributions (epsilon, least friction on a sample of at most "
        "50,000 grasps, contact usage: the search then scores every contact set); PDF and "
        "PNG only",
    )
    _workers_option(rp)
    rp.set_defaults(func=_cmd_report)


def main(argv=None) -> int:
    """Run the command line; return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    # what `report --compare 'mu=0.3'` parses again, with its options changed
    args.argv = [str(a) for a in (sys.argv[1:] if argv is None else argv)]
    args.parser = parser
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
