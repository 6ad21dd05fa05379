"""The command line's shared option groups: shape loading, the search (PlanParams), databases.

Every subcommand that loads shapes takes :func:`add_loading_options`; every one that searches
takes :func:`add_search_options`, whose flags are made from the fields of
:class:`~planargrasp.params.PlanParams` (their ``cli`` metadata), and turns them back into one
``PlanParams`` with :func:`params_from_args`, the one place the command line builds search
parameters. Options a user did not give stay ``None`` here, so a database query can tell them
from defaults.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import os
import sys
import tempfile
import threading
import types
import typing
from pathlib import Path
from typing import Any

from planargrasp.errors import InputError, PlanarGraspError
from planargrasp.params import PlanParams

FORMATS = ("geojson", "wkt", "svg", "dxf", "mesh")


def parser(**kwargs) -> argparse.ArgumentParser:
    """Return an ArgumentParser that never takes abbreviations of long options."""
    return argparse.ArgumentParser(allow_abbrev=False, **kwargs)


# --------------------------------------------------------------------------------------------
# shape loading
# --------------------------------------------------------------------------------------------


def add_loading_options(p: argparse.ArgumentParser) -> None:
    """Add the ``shape loading`` group (every loader option; not the shape argument itself)."""
    g = p.add_argument_group("shape loading")
    g.add_argument(
        "--input-format",
        dest="shape_format",
        choices=FORMATS,
        help="read shapes as this format instead of guessing from the suffix",
    )
    g.add_argument(
        "--part",
        help="select one part: 'largest', an index (by decreasing area) or a GeoJSON feature "
        "id; 'all' plans every part of a sheet, one result each (plan, report), but for "
        "parts that look like text drawn as outlines (named on stderr; --part K plans one)",
    )
    g.add_argument(
        "--repair",
        action="store_const",
        const=True,
        help="repair a self-intersecting outline with make_valid",
    )
    g.add_argument(
        "--units",
        help="convert coordinates to this unit (mm, cm, m, in, ft, pt, pc, px; any case, or "
        "a name such as inch); the shape's units are then this unit",
    )
    g.add_argument(
        "--fill",
        choices=["as-drawn", "outer"],
        help="outer: fill every part to its outer boundary, holes dropped (a silhouette)",
    )
    g.add_argument(
        "--keep-tiny-holes",
        action="store_const",
        const=True,
        help="keep holes too small to be features (under 1e-5 of the part's area or narrower "
        "than 1e-4 of its size: by default they are filled, with a warning saying how many)",
    )
    g.add_argument(
        "--source-units",
        metavar="UNIT",
        help="the unit every file is drawn in, for files that do not say (WKT, GeoJSON, meshes, "
        "DXF without $INSUNITS); it overrides what a file says, with a warning",
    )
    g.add_argument(
        "--default-units",
        metavar="UNIT",
        help="the unit of the files that do not say theirs; a unit a file declares wins (a "
        "batch of mixed files); not with --source-units",
    )
    g.add_argument(
        "--stroke",
        nargs="?",
        const=True,
        type=float,
        metavar="WIDTH",
        help="SVG: thicken stroke-only elements into outlines (optionally with WIDTH, in the "
        "drawing's user units)",
    )
    out = g.add_mutually_exclusive_group()
    out.add_argument(
        "--outlines",
        action="store_const",
        const=True,
        dest="outlines",
        help="SVG: read closed paths as part outlines and holes, nested even-odd, whatever "
        "their fill (the default when nothing is filled)",
    )
    out.add_argument(
        "--no-outlines",
        action="store_const",
        const=False,
        dest="outlines",
        help="SVG: never read closed strokes as outlines",
    )
    g.add_argument(
        "--whole-drawing",
        action="store_const",
        const=False,
        dest="page",
        help="SVG: read everything drawn, also off the page (default: what a renderer shows)",
    )
    g.add_argument("--layer", action="append", help="DXF: read only this layer (repeatable)")
    g.add_argument(
        "--join-tolerance",
        type=float,
        metavar="D",
        help="DXF, SVG outlines: join curve and subpath ends closer than D (drawing units; "
        "default 1e-4 of the size, for SVG at least the stroke width)",
    )
    g.add_argument("--axis", help="mesh: projection axis x, y or z (default z)")
    g.add_argument(
        "--height",
        type=float,
        help="mesh: cross-section at this height (shape units) instead of the silhouette",
    )


def load_options(args) -> dict[str, Any]:
    """Return the :func:`planargrasp.load` keywords of the loading flags the user gave."""
    options: dict[str, Any] = {}
    if args.shape_format is not None:
        options["format"] = args.shape_format
    if args.repair:
        options["repair"] = True
    if args.units is not None:
        options["units"] = args.units
    if args.source_units is not None:
        options["source_units"] = args.source_units
    if getattr(args, "default_units", None) is not None:
        options["default_units"] = args.default_units
    if getattr(args, "fill", None) is not None:
        options["fill"] = args.fill.replace("-", " ")
    if getattr(args, "keep_tiny_holes", None):
        options["keep_tiny_holes"] = True
    if args.part is not None and args.part != "all":  # "all": split by the command
        options["part"] = int(args.part) if args.part.lstrip("-").isdigit() else args.part
    if args.stroke is not None:
        options["stroke"] = args.stroke
    if args.layer:
        options["layer"] = args.layer if len(args.layer) > 1 else args.layer[0]
    if getattr(args, "outlines", None) is not None:
        options["outlines"] = args.outlines
    if getattr(args, "page", None) is not None:
        options["page"] = args.page
    if getattr(args, "join_tolerance", None) is not None:
        options["join_tolerance"] = args.join_tolerance
    if args.axis is not None:
        options["axis"] = args.axis
    if args.height is not None:
        options["height"] = args.height
    return options


# --------------------------------------------------------------------------------------------
# the search: one flag per PlanParams field
# --------------------------------------------------------------------------------------------

_HINTS = typing.get_type_hints(PlanParams)


def _kind(name: str):
    """``(type, choices, is_flag)`` of a field, from its annotation."""
    hint = _HINTS[name]
    base = hint
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        base = next(a for a in typing.get_args(hint) if a is not type(None))
    if typing.get_origin(base) is typing.Literal:
        return str, typing.get_args(base), False
    if base is bool:
        return None, None, True
    if typing.get_origin(base) is tuple:
        return float, None, False
    return base, None, False


def add_search_options(
    p: argparse.ArgumentParser, *, grid=False, database=False, sampling_only=False
) -> None:
    """Add the ``contact sampling`` and ``grasp search`` groups, one flag per PlanParams field.

    Parameters
    ----------
    grid : bool
        ``--fingers`` and ``--mu`` (and ``--friction-angle``) take one or more values.
    database : bool
        Leave out the options that are not database parameters (the torque reference).
    sampling_only : bool
        Only the ``contact sampling`` group (``planargrasp sample``).
    """
    names = ("contact sampling",) if sampling_only else ("contact sampling", "grasp search")
    groups = {name: p.add_argument_group(name) for name in names}
    exclusive: dict[str, Any] = {}
    for f in dataclasses.fields(PlanParams):
        cli = f.metadata["cli"]
        if cli.get("custom"):
            continue
        if (database and not f.metadata.get("database", True)) or cli["group"] not in groups:
            continue
        group = groups[cli["group"]]
        kind, choices, flag = _kind(f.name)
        many = grid and cli.get("grid", False)
        kw: dict[str, Any] = {"dest": f.name, "help": cli["help"], "default": None}
        if flag or "const" in cli:
            kw.update(action="store_const", const=cli.get("const", True))
        else:
            kw.update(type=kind, metavar=cli.get("metavar"))
            if choices:
                kw.update(choices=choices, metavar=None)
            if "nargs" in cli:
                kw["nargs"] = cli["nargs"]
            if many:
                kw["nargs"] = "+"
                kw["help"] = kw["help"].replace(" (default", ", one or more values (default")
        where = group
        if cli.get("exclusive") or f.name == "mu":
            key = cli.get("exclusive", "friction")
            where = exclusive.get(key) or exclusive.setdefault(
                key, group.add_mutually_exclusive_group()
            )
        where.add_argument(cli["flag"], **kw)
        if f.name == "check_access" and not sampling_only:
            _add_gripper_options(p)
            _add_task_options(p)
        if f.name == "mu":
            where.add_argument(
                "--friction-angle",
                type=float,
                nargs="+" if many else None,
                metavar="DEG",
                help="friction angle in degrees, mu = tan(angle)"
                + (", one or more values" if many else ""),
            )


#: The gripper flags: one PlanParams field (``gripper``), several flags.
GRIPPER_FLAGS = {"radius": "--finger-radius", "min_spacing": "--min-spacing",
                 "max_span": "--max-span"}  # fmt: skip
JAW_FLAGS = {"max_opening": "--max-opening", "min_opening": "--min-opening",
             "pad_width": "--pad-width", "finger_thickness": "--finger-thickness",
             "internal": "--internal"}  # fmt: skip


def _add_gripper_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group(
        "gripper", "a round-fingertip hand (lengths in the shape's units, like every length)"
    )
    g.add_argument(
        "--gripper",
        dest="gripper_file",
        metavar="jaw|FILE.json",
        help="'jaw': a parallel jaw (with --max-opening ...; fingers 2); or the gripper as a "
        'JSON file: {"type": "fingertips", "radius": R, ...} or {"type": "parallel_jaw", '
        '"max_opening": W, ...}',
    )
    g.add_argument("--max-opening", type=float, metavar="W", help="parallel jaw: widest opening")
    g.add_argument("--min-opening", type=float, metavar="W", help="parallel jaw: narrowest opening")
    g.add_argument(
        "--pad-width",
        type=float,
        metavar="D",
        help="parallel jaw: width of each flat pad along its face (default 0, a knife edge)",
    )
    g.add_argument(
        "--finger-thickness",
        type=float,
        metavar="D",
        help="parallel jaw: extent of each jaw behind its face (swept as the jaws close)",
    )
    g.add_argument(
        "--internal",
        action="store_true",
        default=None,
        help="parallel jaw: internal grasps, the jaws come down closed into a hole, slot or "
        "notch and open onto its walls (default: external, closing on the part)",
    )
    g.add_argument(
        "--finger-radius",
        type=float,
        metavar="R",
        help="fingertip radius: contacts whose fingertip disk would cut the part are dropped, "
        "convex corners get rolling contacts, each grasp gets its fingertip centres",
    )
    g.add_argument(
        "--min-spacing",
        type=float,
        metavar="D",
        help="least distance between fingertip centres (at least 2 R: fingertips never overlap)",
    )
    g.add_argument(
        "--max-span", type=float, metavar="D", help="largest distance between fingertip centres"
    )
    g.add_argument(
        "--max-force",
        type=float,
        metavar="N",
        help="the force limit per finger in newtons (a jaw: each pad's squeeze force; "
        "fingertips: each finger's normal force), for the task flags",
    )


def _add_task_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group(
        "task", "what the grasp must hold: forces in N, masses in kg, accelerations in m/s^2 "
        "and rad/s^2, points in the shape's units (a part with no unit needs --source-units)",
    )  # fmt: skip
    g.add_argument("--mass", type=float, metavar="KG", help="the part's mass")
    g.add_argument(
        "--density",
        type=float,
        metavar="KG_M3",
        help="the part's density (with --thickness): mass = density x area x thickness",
    )
    g.add_argument(
        "--thickness", type=float, metavar="D", help="the part's thickness (shape units)"
    )
    g.add_argument(
        "--center-of-mass",
        type=float,
        nargs=2,
        metavar=("X", "Y"),
        help="the centre of mass (shape units; default the outline's centroid)",
    )
    g.add_argument(
        "--gravity",
        metavar="down|GX,GY",
        help="'down': a top-down pick (the weight out of the plane, carried by "
        "friction); GX,GY: the part in a vertical plane, gravity along that direction",
    )
    g.add_argument(
        "--accel",
        type=float,
        metavar="A",
        help="bound on the arm's in-plane acceleration (m/s^2, any direction)",
    )
    g.add_argument(
        "--angular-accel",
        type=float,
        metavar="ALPHA",
        help="bound on the angular acceleration about the plane's normal (rad/s^2)",
    )
    g.add_argument(
        "--load",
        type=float,
        nargs=4,
        action="append",
        metavar=("X", "Y", "FX", "FY"),
        help="an external force (N) at a point; repeat for more",
    )
    g.add_argument(
        "--cone",
        type=float,
        metavar="DEG",
        help="every --load may take any direction within DEG of its own",
    )
    g.add_argument("--safety", type=float, metavar="S", help="safety factor on every load (>= 1)")
    g.add_argument(
        "--holds",
        dest="holds",
        action="store_const",
        const=True,
        default=None,
        help="return only grasps that hold the task within --max-force",
    )


#: The task flags: their dest and the Task field each sets.
TASK_FLAGS = {
    "mass": "--mass", "density": "--density", "thickness": "--thickness",
    "center_of_mass": "--center-of-mass", "gravity": "--gravity", "accel": "--accel",
    "angular_accel": "--angular-accel", "loads": "--load", "safety": "--safety",
}  # fmt: skip


def _task_of(args):
    """Return the Task the task flags describe, or None (errors name the flag)."""
    from planargrasp.tasks import Load, Task

    given = {k: getattr(args, "load" if k == "loads" else k, None) for k in TASK_FLAGS}
    given = {k: v for k, v in given.items() if v is not None}
    cone = getattr(args, "cone", None)
    if cone is not None and "loads" not in given:
        raise InputError("--cone: applies to --load; give a --load X Y FX FY")
    if not given:
        return None
    if "loads" in given:
        try:
            given["loads"] = tuple(Load((x, y), (fx, fy), cone or 0.0)
                                   for x, y, fx, fy in given["loads"])  # fmt: skip
        except InputError as exc:
            raise InputError(f"--load: {str(exc).partition(': ')[2]}") from None
    if "gravity" in given and given["gravity"] != "down":
        try:
            given["gravity"] = tuple(float(v) for v in given["gravity"].split(","))
        except ValueError:
            raise InputError(
                f"--gravity: expected 'down' or GX,GY, got {given['gravity']!r}"
            ) from None
    if "center_of_mass" in given:
        given["center_of_mass"] = tuple(given["center_of_mass"])
    try:
        return Task(**given)
    except InputError as exc:
        name, sep, rest = str(exc).partition(": ")
        name, _, coordinate = name.partition(" ")  # "center_of_mass x"
        flag = TASK_FLAGS.get(name, "--load" if name.startswith("load") else None)
        if flag and coordinate:
            flag = f"{flag} {coordinate}"
        if name == "task":
            flag = "--mass"
        raise InputError(f"{flag}: {rest}" if flag and sep else str(exc)) from None


def _gripper_of(args):
    """Return the gripper the gripper flags describe, or None (errors name the flag)."""
    gripper = _gripper_only(args)
    force = getattr(args, "max_force", None)
    if force is None:
        return gripper
    if gripper is None:
        raise InputError("--max-force: a force limit needs a gripper (--gripper jaw ..., "
                         "--finger-radius R or --gripper FILE.json)")  # fmt: skip
    try:
        return dataclasses.replace(gripper, max_force=force)
    except InputError as exc:
        raise InputError(f"--max-force: {str(exc).partition(': ')[2]}") from None


def _gripper_only(args):
    from planargrasp.grippers import Fingertips, ParallelJaw, load_gripper

    path = getattr(args, "gripper_file", None)
    given = {k: getattr(args, k.replace("radius", "finger_radius"), None) for k in GRIPPER_FLAGS}
    given = {k: v for k, v in given.items() if v is not None}
    jaw = {k: getattr(args, k, None) for k in JAW_FLAGS}
    jaw = {k: v for k, v in jaw.items() if v is not None}
    if path == "jaw" or (jaw and path is None):
        if path is None:
            flags = ", ".join(JAW_FLAGS[k] for k in jaw)
            raise InputError(f"{flags}: parallel-jaw options need --gripper jaw")
        if given:
            flags = ", ".join(GRIPPER_FLAGS[k] for k in given)
            raise InputError(f"{flags}: fingertip options do not apply to --gripper jaw")
        if "max_opening" not in jaw:
            raise InputError("--gripper jaw: needs --max-opening W")
        return _built(ParallelJaw, jaw, JAW_FLAGS)
    if path is not None and jaw:
        flags = ", ".join(JAW_FLAGS[k] for k in jaw)
        raise InputError(f"--gripper: give the gripper as a file or by {flags}, not both")
    if path is not None:
        if given:
            flags = ", ".join(GRIPPER_FLAGS[k] for k in given)
            raise InputError(f"--gripper: give the gripper as a file or by {flags}, not both")
        return load_gripper(path)
    if not given:
        return None
    if "radius" not in given:
        flags = ", ".join(GRIPPER_FLAGS[k] for k in given)
        raise InputError(f"{flags}: needs --finger-radius (or --gripper FILE.json)")
    return _built(Fingertips, given, GRIPPER_FLAGS)


def _built(kind, values, flags):
    """Build a gripper from flag values; an error names the flag, not the field."""
    try:
        return kind(**values)
    except InputError as exc:
        name, sep, rest = str(exc).partition(": ")
        flag = flags.get(name.removeprefix("gripper."))
        raise InputError(f"{flag}: {rest}" if flag and sep else str(exc)) from None


def _flag_of(name: str) -> str:
    return PlanParams.__dataclass_fields__[name].metadata["cli"]["flag"]


def _mu_of_angle(angle: float) -> float:
    if not (math.isfinite(angle) and 0 <= angle < 90):
        raise InputError(f"--friction-angle: expected degrees in [0, 90), got {angle:g}")
    return math.tan(math.radians(angle))


#: ``--mu`` above this is more likely an angle in degrees than a friction coefficient.
MU_WARNING = 2.0

#: ``--friction-angle`` below this (degrees, but above 0) is more likely a coefficient.
ANGLE_WARNING = 2.0


def search_options(args) -> dict[str, Any]:
    """Return the PlanParams options the user gave (``--friction-angle`` turned into ``mu``).

    Warns on stderr when a friction value looks like the other kind (``--mu 30``,
    ``--friction-angle 0.5``).
    """
    given = {
        f.name: getattr(args, f.name)
        for f in dataclasses.fields(PlanParams)
        if getattr(args, f.name, None) is not None
    }
    angle = getattr(args, "friction_angle", None)
    for a in angle if isinstance(angle, list) else [] if angle is None else [angle]:
        if 0 < a < ANGLE_WARNING:
            warn(
                f"--friction-angle {a:g} is {a:g} degrees (mu = {math.tan(math.radians(a)):.3g}), "
                f"almost no friction; did you mean --mu {a:g}?"
            )
    mus = given.get("mu")
    for mu in mus if isinstance(mus, list) else [] if mus is None else [mus]:
        if math.isfinite(mu) and mu > MU_WARNING:
            warn(
                f"--mu {mu:g} is a friction coefficient (a friction angle of "
                f"{math.degrees(math.atan(mu)):.1f} degrees); did you mean --friction-angle {mu:g}?"
            )
    if angle is not None:
        given["mu"] = (
            [_mu_of_angle(a) for a in angle] if isinstance(angle, list) else _mu_of_angle(angle)
        )
    for name in ("center", "mu_range", "pose_sigma"):
        if isinstance(given.get(name), list):
            given[name] = tuple(given[name])
    task = _task_of(args)
    if task is not None:
        given["task"] = task
    gripper = _gripper_of(args)
    if gripper is not None:
        given["gripper"] = gripper
        if gripper.kind == "parallel_jaw" and given.get("fingers") is None:
            given["fingers"] = 2  # a parallel jaw has two fingers
    return given


def checked(make, *args, **kwargs):
    """Call ``make`` (a PlanParams constructor), naming the flag in any error it raises."""
    try:
        return make(*args, **kwargs)
    except InputError as exc:
        name, sep, rest = str(exc).partition(": ")
        if sep and name in PlanParams.__dataclass_fields__:
            raise InputError(f"{_flag_of(name)}: {rest}") from None
        if sep and name in ("workers", "time_limit"):  # execution options of the command line
            raise InputError(f"--{name.replace('_', '-')}: {rest}") from None
        raise


def params_from_args(args) -> PlanParams:
    """Return the one PlanParams of the search flags (defaults for what was not given).

    Options that the plan would not use are refused here, naming their flag.
    """
    params = checked(PlanParams, **search_options(args))
    checked(params.refuse_inapplicable)
    return params


# --------------------------------------------------------------------------------------------
# databases
# --------------------------------------------------------------------------------------------


def add_database_argument(p: argparse.ArgumentParser, *, creates=False) -> None:
    """Add the database file, the first positional argument of every ``db`` subcommand."""
    p.add_argument(
        "database",
        metavar="DB",
        help="the database file" + (" (created if missing)" if creates else ""),
    )


# --------------------------------------------------------------------------------------------
# output
# --------------------------------------------------------------------------------------------


@contextlib.contextmanager
def slow_note(what: str, after: float, show: bool | None = None):
    """Say on stderr, in one line, that ``what`` is still running after ``after`` seconds.

    ``show`` None (the default) says it only on a terminal, as the progress bars do: a pipe, a
    log or a script gets no such line; False never (``--quiet``), True always.
    """
    if show is None:
        show = sys.stderr.isatty()
    timer = None
    if show:
        timer = threading.Timer(after, lambda: (sys.stderr.write(f"planargrasp: {what} ...\n"),
                                                sys.stderr.flush()))  # fmt: skip
        timer.daemon = True
        timer.start()
    try:
        yield
    finally:
        if timer is not None:
            timer.cancel()


def warn(text: str) -> None:
    """Write one warning line on stderr."""
    sys.stderr.write(f"planargrasp: warning: {text}\n")


#: Figure formats ``--plot`` writes (the suffix decides).
FIGURE_SUFFIXES = (".png", ".svg", ".pdf", ".jpg", ".jpeg", ".tif", ".tiff", ".webp", ".eps")


def figure_path(path, flag: str = "--plot") -> Path:
    """Check a figure's file name before any work: a known suffix, ``.png`` when it has none."""
    path = Path(path)
    if path.suffix == "":
        return path.with_name(path.name + ".png")
    if path.suffix.lower() not in FIGURE_SUFFIXES:
        raise InputError(
            f"{flag} {path}: unknown figure format {path.suffix!r}; give one of "
            f"{', '.join(FIGURE_SUFFIXES)}"
        )
    return path


def write_text(path, text: str, flag: str) -> str | None:
    """Write ``text`` to ``path`` (``"-"``: stdout), whole or not at all; return what to print.

    A file is written under a temporary name next to it and renamed into place, so a full disk
    or an interruption never leaves a partial file (a device or a pipe is written directly).
    """
    if str(path) == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return None
    path = Path(path)
    try:
        if path.exists() and not path.is_file():  # a device or a pipe: write to it as it is
            with open(path, "w", encoding="utf-8", newline="") as fh:
                fh.write(text)
            return f"wrote {path}"
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
        try:
            with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
                fh.write(text)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError as exc:
        raise PlanarGraspError(f"{flag} {path}: cannot write ({exc.strerror or exc})") from None
    return f"wrote {path}"
