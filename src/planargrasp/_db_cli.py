"""The ``planargrasp db`` subcommands (build, top, stats, export) over :mod:`planargrasp.database`.

:func:`add_db_commands` adds them to the main parser; every handler returns the exit code (0)
or raises a :class:`~planargrasp.errors.PlanarGraspError` (printed as one line, exit 1).
"""

from __future__ import annotations

import argparse
import copy
import json
import sys

from planargrasp.errors import InputError

__all__ = ["add_db_commands"]


def _out(text: str = "") -> None:
    sys.stdout.write(text + "\n")


def add_db_commands(subparsers, *, sampling_parent, plan_parent, plan_kwargs) -> None:
    """Add the ``db`` subcommand and its ``build``, ``top``, ``stats``, ``export`` commands.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The main parser's subcommands.
    sampling_parent, plan_parent : callable
        Factories of the shared argparse parents (contact sampling, grasp search).
    plan_kwargs : callable
        Maps parsed sampling and search options to :func:`planargrasp.plan.plan` keywords.
    """
    db = subparsers.add_parser(
        "db",
        help="offline grasp databases: build, query, summarise, export",
        description="Offline grasp databases in one SQLite file: plan every (part, fingers, "
        "mu) combination of a catalogue once (resumable, in parallel), then query it.",
    )
    dbsub = db.add_subparsers(dest="db_command", metavar="DB_COMMAND", required=True)

    b = dbsub.add_parser(
        "build",
        parents=[sampling_parent(), plan_parent()],
        conflict_handler="resolve",
        help="plan every (part, fingers, mu) combination and store the top grasps",
        description="Plan every (part, fingers, mu) combination and store the top grasps. "
        "Each result is written in one transaction: after a crash, Ctrl-C or kill, the same "
        "command does only the missing work. A part that fails to load or plan is recorded "
        "and the build goes on; the exit status is 1 if any failed.",
    )
    b.add_argument("shapes", nargs="+", metavar="SHAPE", help="part outline files")
    b.add_argument("--db", required=True, metavar="PATH", help="the database file (created)")
    grid = b.add_argument_group("parameter grid")
    grid.add_argument(
        "--fingers", type=int, nargs="+", default=[3], metavar="M",
        help="fingers per grasp, one or more values (default 3)",
    )  # fmt: skip
    friction = grid.add_mutually_exclusive_group()
    friction.add_argument(
        "--mu", type=float, nargs="+", metavar="MU",
        help="friction coefficients, one or more values (default 0.5)",
    )  # fmt: skip
    friction.add_argument(
        "--friction-angle", type=float, nargs="+", metavar="DEG",
        help="friction angles in degrees (mu = tan(angle)), one or more values",
    )  # fmt: skip
    loading = b.add_argument_group("shape loading")
    loading.add_argument(
        "--format", choices=["geojson", "wkt", "svg", "dxf", "mesh"],
        help="override the format guessed from each suffix",
    )  # fmt: skip
    loading.add_argument(
        "--part", help="select one part of each outline: 'largest' or an index by area"
    )
    loading.add_argument("--repair", action="store_true", help="repair self-intersections")
    loading.add_argument("--units", help="convert coordinates to this unit (mm, in, ...)")
    run = b.add_argument_group("execution")
    where = run.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=int, metavar="N", help="worker processes (default all cores)"
    )
    where.add_argument(
        "--scheduler", metavar="ADDRESS",
        help="Dask distributed scheduler, e.g. tcp://host:8786 (needs planargrasp[dist])",
    )  # fmt: skip
    run.add_argument(
        "--retry-failed", action="store_true", help="plan again the results recorded as failed"
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    b.set_defaults(func=lambda args: _cmd_build(args, plan_kwargs))

    t = dbsub.add_parser(
        "top",
        parents=[sampling_parent(), plan_parent()],
        help="the stored top grasps of a part (the same as `planargrasp plan`)",
        description="Print the stored top grasps of a part for one parameter set: the same "
        "grasps in the same order as `planargrasp plan` with the same parameters.",
    )
    t.add_argument("database", metavar="DB", help="the database file")
    t.add_argument(
        "--shape", required=True, metavar="NAME",
        help="the part: its name (default: the file's stem), its key, or its file",
    )  # fmt: skip
    t.add_argument("--limit", type=int, metavar="K", help="print only the best K grasps")
    t.add_argument(
        "--json", nargs="?", const="-", metavar="OUT.json",
        help="write the plan as JSON (as `plan --json`) to OUT.json, or stdout without a name",
    )  # fmt: skip
    t.set_defaults(func=lambda args: _cmd_top(args, plan_kwargs))

    s = dbsub.add_parser(
        "stats",
        help="summarise a database",
        description="Parts, parameter sets, results, grasps and failures of a database.",
    )
    s.add_argument("database", metavar="DB", help="the database file")
    s.add_argument("--json", action="store_true", help="print the summary as JSON")
    s.set_defaults(func=_cmd_stats)

    e = dbsub.add_parser(
        "export",
        help="write every stored grasp as CSV, JSON or Parquet",
        description="Write every stored grasp, one row each (part, parameters, rank, contact "
        "indices, points, normals, arc positions, margins). Parquet needs pyarrow.",
    )
    e.add_argument("database", metavar="DB", help="the database file")
    e.add_argument("--format", choices=["csv", "json", "parquet"], default="csv")
    e.add_argument(
        "-o", "--output", default="-", metavar="PATH",
        help="output file (default stdout; parquet needs a file)",
    )  # fmt: skip
    e.set_defaults(func=_cmd_export)


def _grid_kwargs(args, plan_kwargs):
    """Turn the grid options into (fingers list, mu list, other plan keywords)."""
    base = copy.copy(args)
    base.fingers, base.mu, base.friction_angle = args.fingers[0], None, None
    options = plan_kwargs(base)
    mus = []
    if args.friction_angle is not None:
        for angle in args.friction_angle:
            one = copy.copy(base)
            one.friction_angle = angle
            mus.append(plan_kwargs(one)["mu"])
    else:
        mus = args.mu if args.mu is not None else [options["mu"]]
    for name in ("fingers", "mu"):
        options.pop(name, None)
    return list(args.fingers), mus, options


def _cmd_build(args, plan_kwargs):
    from planargrasp.database import BuildError, GraspDatabase

    fingers, mus, options = _grid_kwargs(args, plan_kwargs)
    load_options = {"repair": args.repair}
    if args.format is not None:
        load_options["format"] = args.format
    if args.units is not None:
        load_options["units"] = args.units
    if args.part is not None:
        load_options["part"] = int(args.part) if args.part.lstrip("-").isdigit() else args.part
    with GraspDatabase(args.db) as db:
        summary = db.build(
            args.shapes,
            fingers=fingers,
            mu=mus,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=False if args.no_progress else None,
            retry_failed=args.retry_failed,
            load_options=load_options,
            **options,
        )
    _out(str(summary))
    if summary.failures:
        raise BuildError(
            f"{summary.failures} failure(s) in {args.db} (see `planargrasp db stats {args.db}`)"
        )
    return 0


def _cmd_top(args, plan_kwargs):
    from planargrasp.database import GraspDatabase

    options = plan_kwargs(args)
    fingers, mu = options.pop("fingers"), options.pop("mu")
    if args.limit is not None and args.limit < 1:
        raise InputError(f"--limit: expected a positive integer, got {args.limit}")
    with GraspDatabase(args.database, create=False) as db:
        result = db.top(args.shape, fingers=fingers, mu=mu, limit=args.limit, **options)
    if args.json is not None:
        text = json.dumps(result.to_json(), indent=1) + "\n"
        if args.json == "-":
            sys.stdout.write(text)
            return 0
        from pathlib import Path

        Path(args.json).write_text(text, encoding="utf-8")
    g = result.grasps
    _out(
        f"{result.shape.name}: {len(g)} grasp(s), fingers={fingers}, mu={mu:g}, "
        f"rank by {options['rank_by']}"
    )
    _out(f"{'rank':>4}  {'epsilon':>10} {'eps_linf':>10} {'min_mu':>8}  contacts (index: x, y)")
    for k in range(len(g)):
        where = "  ".join(
            f"{i}: {p[0]:.4g}, {p[1]:.4g}" for i, p in zip(g.indices[k], g.points[k], strict=True)
        )
        _out(
            f"{k + 1:>4}  {g.epsilon[k]:>10.4g} {g.epsilon_linf[k]:>10.4g} "
            f"{g.min_friction[k]:>8.4g}  {where}"
        )
    if args.json is not None:
        _out(f"wrote {args.json}")
    return 0


def _cmd_stats(args):
    from planargrasp.database import GraspDatabase

    with GraspDatabase(args.database, create=False) as db:
        info = db.stats()
    if args.json:
        _out(json.dumps(info, indent=1))
        return 0
    _out(
        f"{info['path']}: schema {info['schema_version']}, {info['bytes'] / 1e6:.2f} MB, "
        f"{info['parts']} part(s), {len(info['paramsets'])} parameter set(s), "
        f"{info['results']} result(s), {info['grasps']} grasp(s), "
        f"{len(info['load_failures'])} load failure(s), "
        f"{len(info['plan_failures'])} plan failure(s)"
    )
    _out(f"{'id':>4} {'m':>2} {'mu':>6} {'method':>7} {'rank_by':>12} {'top':>4} "
         f"{'ok':>6} {'failed':>6} {'grasps':>8} {'fc share':>9} {'cpu s':>8}")  # fmt: skip
    for p in info["paramsets"]:
        share = "-" if p["force_closure_share"] is None else f"{p['force_closure_share']:.3f}"
        _out(
            f"{p['paramset_id']:>4} {p['fingers']:>2} {p['mu']:>6.3g} {p['method']:>7} "
            f"{p['rank_by']:>12} {p['top']:>4} {p['ok']:>6} {p['failed']:>6} "
            f"{p['grasps']:>8} {share:>9} {p['seconds']:>8.2f}"
        )
    for f in info["load_failures"]:
        _out(f"load failed: {f['source']}: {f['error']}: {f['message']}")
    for f in info["plan_failures"]:
        _out(
            f"plan failed: {f['part']} (fingers={f['fingers']}, mu={f['mu']:g}): "
            f"{f['error']}: {f['message']}"
        )
    return 0


def _cmd_export(args):
    from planargrasp.database import GraspDatabase

    with GraspDatabase(args.database, create=False) as db:
        n = db.export(args.output, format=args.format)
    if args.output != "-":
        _out(f"wrote {n} grasp(s) to {args.output}")
    return 0


def _parser_for_tests() -> argparse.ArgumentParser:
    """Return a ``planargrasp``-like parser with only the ``db`` commands (for tests)."""
    from planargrasp import cli

    parser = argparse.ArgumentParser(prog="planargrasp")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    add_db_commands(
        sub,
        sampling_parent=cli._sampling_parent,
        plan_parent=cli._plan_parent,
        plan_kwargs=cli.plan_kwargs,
    )
    return parser
