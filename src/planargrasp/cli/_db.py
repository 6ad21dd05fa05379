"""The ``planargrasp db`` subcommands (build, merge, top, parts, stats, export, report, ...).

The database is :mod:`planargrasp.database`. :func:`add_db_commands` adds them to the main
parser; every handler returns the exit code (0) or raises a
:class:`~planargrasp.errors.PlanarGraspError` (printed as one line, exit 1).
"""

from __future__ import annotations

import sys
from pathlib import Path

from planargrasp.cli import _options as options
from planargrasp.cli._poses import SUFFIXES, add_pose_options, pose_request
from planargrasp.cli._print import json_text, print_top
from planargrasp.errors import DatabaseError, InputError

__all__ = ["add_db_commands"]


def add_db_commands(subparsers) -> None:
    """Add the ``db`` subcommand: ``build``, ``top``, ``parts``, ``stats``, ``export``, ``report``.

    Every one takes the database file as its first argument; ``build`` and ``top`` take the
    loading and search options of ``planargrasp plan`` (``build`` a grid of ``--fingers`` and
    ``--mu``).

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The main parser's subcommands.
    """
    db = subparsers.add_parser(
        "db",
        allow_abbrev=False,
        help="offline grasp databases: build, query, summarise, export",
        description="Offline grasp databases in one SQLite file: plan every (part, fingers, "
        "mu) combination of a catalogue once (resumable, in parallel), then query it.",
    )
    dbsub = db.add_subparsers(dest="db_command", metavar="DB_COMMAND", required=True)

    _add_build(dbsub)
    _add_merge(dbsub)
    _add_top(dbsub)
    _add_parts(dbsub)
    _add_stats(dbsub)
    _add_export(dbsub)
    _add_report(dbsub)
    _add_migrate(dbsub)
    _add_diff(dbsub)


def _add_report(dbsub):
    """Add ``db report``: the database as a site of HTML pages."""
    r = dbsub.add_parser(
        "report",
        allow_abbrev=False,
        help="write the database as HTML pages: an index of every part, a page per part",
        description="Write a site into the folder --out: index.html (every part with a "
        "thumbnail of its best grasp, its units, area, the best margin of each stored "
        "parameter set and its failures, sortable and filterable) and parts/NAME.html per "
        "part (the HTML report of every stored parameter set). The pages open from the file "
        "system (no server, no network); the database is only read.",
    )
    options.add_database_argument(r)
    r.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="the site's folder (created if missing; its pages are replaced)",
    )
    r.add_argument(
        "--serve",
        action="store_true",
        help="then serve the folder on http://127.0.0.1:PORT/ (Python's http.server) until Ctrl-C",
    )
    r.add_argument("--port", type=int, metavar="PORT",
                   help="the port of --serve (default 8000; 0: any free port)")  # fmt: skip
    r.set_defaults(func=_cmd_report)


def _cmd_report(args):
    from planargrasp.database import GraspDatabase
    from planargrasp.report_html import site_server, write_site

    if args.port is not None and not args.serve:
        raise InputError("--port: the port of --serve; give --serve too")
    port = 8000 if args.port is None else args.port
    if args.serve and not 0 <= port <= 65535:
        raise InputError(f"--port: expected 0 to 65535, got {port}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: a file, not a folder (give a folder for the site)")
    with GraspDatabase(args.database, readonly=True) as db:
        pages = write_site(db, out)
    print(f"wrote {len(pages)} page(s) to {out} (open {out / 'index.html'})")
    if args.serve:
        server = site_server(out, port)
        print(f"serving {out} on http://127.0.0.1:{server.server_port}/ (Ctrl-C stops)",
              flush=True)  # fmt: skip
        try:
            server.serve_forever()
        except KeyboardInterrupt:
            print("stopped")
        finally:
            server.server_close()
    return 0


def _add_diff(dbsub):
    """Add ``db diff``: the results whose top grasps differ between two databases."""
    d = dbsub.add_parser(
        "diff",
        allow_abbrev=False,
        help="list the parts and parameter sets whose top grasps differ between two databases",
        description="Compare two grasp databases (e.g. built by two planargrasp versions): "
        "list every (part, parameter set) whose stored top grasps differ (contact indices, "
        "verdicts, or points, normals and margins beyond --rtol) or that only one has. Parts "
        "are matched by content, parameter sets by every option. Exit status 0 when they "
        "agree, 1 when they differ. Both files are opened read-only.",
    )
    d.add_argument("database", type=Path, metavar="A", help="the first database file")
    d.add_argument("other", type=Path, metavar="B", help="the second database file")
    d.add_argument(
        "--rtol", type=float, default=1e-9, metavar="R",
        help="relative tolerance of points, normals and margins (default 1e-9)",
    )  # fmt: skip
    d.add_argument("--json", action="store_true", help="print the differences as JSON")
    d.set_defaults(func=_cmd_diff)


def _cmd_diff(args):
    from planargrasp.database import GraspDatabase

    with GraspDatabase(args.database, readonly=True) as a, \
            GraspDatabase(args.other, readonly=True) as b:  # fmt: skip
        rows = a.diff(b, rtol=args.rtol)
    if args.json:
        sys.stdout.write(json_text(rows))
    else:
        for r in rows:
            detail = f": {r['detail']}" if r["detail"] else ""
            print(f"{r['part']} ({r['key'][:12]}) {r['params']}: {r['status']}{detail}")
        print(f"{len(rows)} result(s) differ between {args.database} and {args.other}")
    return 1 if rows else 0


def _add_migrate(dbsub):
    """Add ``db migrate``: bring a database written by an older planargrasp to this schema."""
    m = dbsub.add_parser(
        "migrate",
        allow_abbrev=False,
        help="rewrite a database of an older schema in this planargrasp's schema, in place",
        description="Rewrite a database of an older schema (planargrasp 0.1 to 0.5) in this "
        "planargrasp's schema, in place, in one transaction. The read-only commands read an "
        "older database without it (migrating a copy in memory each time); `db build` "
        "migrates it too.",
    )
    options.add_database_argument(m)
    m.set_defaults(func=_cmd_migrate)


def _cmd_migrate(args):
    from planargrasp.database import GraspDatabase

    with GraspDatabase(args.database, readonly=True) as db:
        pass  # checks that the file exists and is a planargrasp database, writes nothing
    import sqlite3

    con = sqlite3.connect(f"{Path(args.database).resolve().as_uri()}?mode=ro", uri=True)
    before = con.execute("PRAGMA user_version").fetchone()[0]
    con.close()
    with GraspDatabase(args.database, create=False) as db:
        after = db.schema_version
    if before == after:
        print(f"{args.database}: schema {after} already")
    else:
        con = sqlite3.connect(args.database)
        con.execute("VACUUM")  # the old tables' pages back to the file system
        con.close()
        print(f"{args.database}: migrated from schema {before} to schema {after}")
    return 0


def _add_build(dbsub):
    """Add ``db build``: plan every combination of a catalogue, resumably."""
    b = dbsub.add_parser(
        "build",
        allow_abbrev=False,
        help="plan every (part, fingers, mu) combination and store the top grasps",
        description="Plan every (part, fingers, mu) combination and store the top grasps. "
        "Each result is written in one transaction: after a crash, Ctrl-C or kill, the same "
        "command does only the missing work. A part that fails to load or plan is recorded "
        "and the build goes on; the exit status is 1 if any failed.",
    )
    options.add_database_argument(b, creates=True)
    b.add_argument("shapes", nargs="+", metavar="SHAPE", help="part outline files")
    options.add_loading_options(b)
    options.add_search_options(b, grid=True, database=True)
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
    run.add_argument(
        "--shards", metavar="DIR",
        help="write the results as Parquet shards into the folder DIR (by the workers "
        "themselves; on a Dask cluster DIR must be on a file system every worker shares) "
        "instead of into DB, which gets the parts and parameter sets; the same command "
        "resumes; `db merge DB DIR` brings the results into DB (needs pyarrow)",
    )  # fmt: skip
    run.add_argument(
        "--shard-size",
        type=int,
        metavar="N",
        help="with --shards: (part, parameter set) results per shard (default 8)",
    )
    same = b.add_argument_group("distinct parts")
    same.add_argument(
        "--mirror-equal", action="store_true",
        help="a part's mirror image is the same part (planned once, an alias with a reflection)",
    )  # fmt: skip
    same.add_argument(
        "--no-aliases", action="store_true",
        help="plan every part, even a moved or turned copy of another (default: plan each "
        "distinct part once; copies are aliases whose grasps are its grasps, mapped)",
    )  # fmt: skip
    b.set_defaults(func=_cmd_build, on_interrupt=_build_interrupted)


def _add_top(dbsub):
    """Add ``db top``: the stored top grasps of a part."""
    t = dbsub.add_parser(
        "top",
        allow_abbrev=False,
        help="the stored top grasps of a part (the same as `planargrasp plan`)",
        description="Print the stored top grasps of a part for one parameter set: the same "
        "grasps in the same order as `planargrasp plan` with the same parameters. Options "
        "not given match any stored value; if several stored sets match, the error says "
        "which options tell them apart. --export writes the robot's poses of those grasps, "
        "the same file as `planargrasp plan --export` with the same parameters.",
    )
    options.add_database_argument(t)
    t.add_argument(
        "--shape", required=True, metavar="NAME",
        help="the part: its name (default: the file's stem), its key, or its file",
    )  # fmt: skip
    t.add_argument("--limit", type=int, metavar="K", help="print only the best K grasps")
    t.add_argument(
        "--json", nargs="?", const="-", metavar="OUT.json",
        help="write the plan as JSON (as `plan --json`) to OUT.json, or stdout without a name",
    )  # fmt: skip
    t.add_argument(
        "--mu-at-most", type=float, metavar="MU",
        help="instead of --mu: the stored parameter set with the largest mu not above MU (its "
        "grasps hold at MU too: closure only grows with friction)",
    )  # fmt: skip
    options.add_loading_options(t)
    options.add_search_options(t, database=True)
    add_pose_options(t)
    t.set_defaults(func=_cmd_top)


def _add_parts(dbsub):
    """Add ``db parts``: the stored parts."""
    parts = dbsub.add_parser(
        "parts",
        allow_abbrev=False,
        help="list the stored parts",
        description="Every stored part: its name (what --shape takes), key, source files, "
        "units, area and how many results and grasps are stored.",
    )
    options.add_database_argument(parts)
    parts.add_argument("--json", action="store_true", help="print the list as JSON")
    parts.set_defaults(func=_cmd_parts)


def _add_stats(dbsub):
    """Add ``db stats``: a summary of the database."""
    s = dbsub.add_parser(
        "stats",
        allow_abbrev=False,
        help="summarise a database",
        description="Parts, parameter sets, results, grasps and failures of a database.",
    )
    options.add_database_argument(s)
    s.add_argument("--json", action="store_true", help="print the summary as JSON")
    s.set_defaults(func=_cmd_stats)


def _add_export(dbsub):
    """Add ``db export``: every stored grasp as CSV, JSON or Parquet."""
    e = dbsub.add_parser(
        "export",
        allow_abbrev=False,
        help="write every stored grasp as CSV, JSON or Parquet, or every stored plan's poses",
        description="Write every stored grasp, one row each (part, parameters, rank, contact "
        "indices, points, normals, arc positions, verdict, margins). Parquet needs pyarrow. "
        "With --export FORMAT DIR: the robot's poses of every stored plan instead, one file "
        "per (part, parameter set), each the file `planargrasp plan --export` writes for "
        "that part; every part lies at the one --part-pose (a pick station where the parts "
        "come one at a time, each in its drawing's frame).",
    )
    options.add_database_argument(e)
    e.add_argument(
        "--format",
        choices=["csv", "json", "parquet"],
        help="the rows' format (default: from the -o file's suffix, else csv)",
    )
    e.add_argument(
        "-o", "--output", metavar="PATH",
        help="output file (default stdout; parquet needs a file)",
    )  # fmt: skip
    sel = e.add_argument_group("selection", "export only these (default: everything stored)")
    sel.add_argument(
        "--shape",
        nargs="+",
        metavar="NAME",
        help="parts, each a name, a key or a file (as `db top --shape`)",
    )
    sel.add_argument("--fingers", type=int, metavar="M", help="parameter sets of M fingers")
    sel.add_argument("--mu", type=float, metavar="MU", help="parameter sets of friction MU")
    sel.add_argument("--params", type=int, metavar="ID",
                     help="one parameter set, by its id in `db stats`")  # fmt: skip
    add_pose_options(
        e, out="DIR",
        out_help="; into the folder DIR (created if missing), one file per stored plan, "
        "named PART-ID.json (.csv, .npy) with ID the parameter set of `db stats`",
        per_part=True,
    )  # fmt: skip
    e.set_defaults(func=_cmd_export)


def _cmd_build(args):
    from planargrasp.database import BuildError, GraspDatabase

    given = options.search_options(args)
    fingers, mu = given.pop("fingers", None), given.pop("mu", None)
    with GraspDatabase(args.database) as db:
        summary = options.checked(
            db.build,
            args.shapes,
            fingers=fingers,
            mu=mu,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=False if args.no_progress else None,
            retry_failed=args.retry_failed,
            load_options=options.load_options(args),
            aliases=not args.no_aliases,
            mirror_equal=args.mirror_equal,
            **_shard_options(args),
            **given,
        )
    print(str(summary))
    if args.shards is not None:
        print(f"results in the shards of {args.shards}: `planargrasp db merge {args.database} "
              f"{args.shards}` brings them into {args.database} (the db queries read "
              f"{args.shards} as it is too)")  # fmt: skip
    if summary.failures:
        raise BuildError(
            f"{summary.failures} failure(s) in {args.database} "
            f"(see `planargrasp db stats {args.database}`)"
        )
    return 0


def _shard_options(args) -> dict:
    if args.shards is None:
        if args.shard_size is not None:
            raise InputError("--shard-size: applies to --shards; give --shards DIR too")
        return {}
    return {"shards": args.shards, "shard_size": args.shard_size}


def _build_interrupted(args) -> str:
    where = args.database if args.shards is None else f"the shards of {args.shards}"
    return (
        f"every result finished so far is saved in {where}; "
        "run the same command again to do only the rest"
    )


def _add_merge(dbsub):
    """Add ``db merge``: a shard folder's results into the database."""
    m = dbsub.add_parser(
        "merge",
        allow_abbrev=False,
        help="bring the shards of a `db build --shards DIR` into a database",
        description="Bring a shard folder written by `db build DB ... --shards DIR` into the "
        "database DB (created if missing): its parts and parameter sets, then every result of "
        "every shard its manifest lists, each shard in one transaction. Idempotent (merging "
        "again adds nothing). Every shard's sha256 is checked first: a damaged or missing "
        "shard merges nothing (the build's command plans it again); a parameter set held in "
        "DB with other params or conventions under the same key is refused.",
    )
    options.add_database_argument(m, creates=True)
    m.add_argument("folder", metavar="DIR", help="the shard folder (--shards of db build)")
    m.set_defaults(func=_cmd_merge)


def _cmd_merge(args):
    from planargrasp.database import GraspDatabase

    with GraspDatabase(args.database) as db:
        done = db.merge(args.folder)
    print(f"merged {done['shards']} shard(s) of {args.folder} into {args.database}: "
          f"{done['results']} result(s) new, {done['already']} already held, "
          f"{done['parts']} part(s), {done['paramsets']} parameter set(s)")  # fmt: skip
    return 0


def _cmd_top(args):
    from planargrasp.database import GraspDatabase

    if args.limit is not None and args.limit < 1:
        raise InputError(f"--limit: expected a positive integer, got {args.limit}")
    poses = pose_request(args)
    if poses is not None and args.json == "-" and poses.out == "-":
        raise InputError("--json -, --export F -: only one of them can go to stdout")
    with GraspDatabase(args.database, readonly=True) as db:
        result = options.checked(
            db.top,
            args.shape,
            limit=args.limit,
            load_options=options.load_options(args),
            mu_at_most=args.mu_at_most,
            **options.search_options(args),
        )
    if poses is not None:
        poses.check(result.shape, result.params.gripper, where=_REBUILD)
    out = sys.stderr if poses is not None and poses.out == "-" else None
    if args.json is not None:
        text = json_text(result.to_json())
        if args.json == "-":
            sys.stdout.write(text)
            if poses is not None:
                print(poses.write(result), file=sys.stderr)
            return 0
        from pathlib import Path

        Path(args.json).write_text(text, encoding="utf-8")
    print_top(result, file=out)
    if args.json is not None:
        print(f"wrote {args.json}", file=out)
    if poses is not None:
        line = poses.write(result)
        if line:
            print(line, file=out)
    return 0


#: How a stored part without a unit gets one (its unit is fixed when it is built).
_REBUILD = "build the database again with --source-units UNIT"


def _read(args, query):
    """Run ``query(db)`` on the database opened read-only; print it as JSON with ``--json``."""
    from planargrasp.database import GraspDatabase

    with GraspDatabase(args.database, readonly=True) as db:
        info = query(db)
    if getattr(args, "json", False):
        sys.stdout.write(json_text(info))
        return None
    return info


def _cmd_parts(args):
    rows = _read(args, lambda db: db.parts())
    if rows is None:
        return 0
    print(f"{'name':<24} {'key':<12} {'units':<6} {'area':>12} {'results':>7} {'failed':>6} "
         f"{'grasps':>7}  source")  # fmt: skip
    for r in rows:
        alias = ""
        if r["alias_of"] is not None:
            t = r["transform"]
            alias = (f"  (alias of {r['alias_of']}: turned {t['rotation_deg']:.6g} deg"
                     f"{', mirrored' if t['mirror'] else ''})")  # fmt: skip
        print(
            f"{r['name']:<24} {r['key'][:12]:<12} {r['units'] or '-':<6} {r['area']:>12.6g} "
            f"{r['results']:>7} {r['failed']:>6} {r['grasps']:>7}  "
            f"{r['source'] or '(in memory)'}{alias}"
        )
    return 0


def _cmd_stats(args):
    info = _read(args, lambda db: db.stats())
    if info is None:
        return 0
    print(
        f"{info['path']}: schema {info['schema_version']}, {info['bytes'] / 1e6:.2f} MB, "
        f"{info['parts']} part(s) ({info['aliases']} alias(es)), "
        f"{len(info['paramsets'])} parameter set(s), "
        f"{info['results']} result(s), {info['grasps']} grasp(s), "
        f"{len(info['load_failures'])} load failure(s), "
        f"{len(info['plan_failures'])} plan failure(s)"
    )
    print(f"{'id':>4} {'ok':>6} {'failed':>6} {'grasps':>8} {'fc share':>9} {'cpu s':>8}  "
         "version  options")  # fmt: skip
    for p in info["paramsets"]:
        share = "-" if p["force_closure_share"] is None else f"{p['force_closure_share']:.3f}"
        print(
            f"{p['paramset_id']:>4} {p['ok']:>6} {p['failed']:>6} {p['grasps']:>8} {share:>9} "
            f"{p['seconds']:>8.2f}  {p['planargrasp']:<7}  {p['options']}"
        )
    for f in info["load_failures"]:
        print(f"load failed: {f['source']}: {f['error']}: {f['message']}")
    for f in info["plan_failures"]:
        print(f"plan failed: {f['part']} ({f['params']}): {f['error']}: {f['message']}")
    return 0


def _cmd_export(args):
    from planargrasp.database import GraspDatabase

    poses = pose_request(args, stdout=False)
    if poses is not None:
        return _export_poses(args, poses)
    output = "-" if args.output is None else args.output
    fmt = args.format
    if fmt is None:  # from the file's suffix (a .json file gets JSON), else CSV
        suffix = Path(output).suffix.lower().lstrip(".") if output != "-" else ""
        fmt = suffix if suffix in ("csv", "json", "parquet") else "csv"
    with GraspDatabase(args.database, readonly=True) as db:
        n = db.export(output, format=fmt, **_selected(args))
    if output != "-":
        print(f"wrote {n} grasp(s) to {output}")
    return 0


def _export_poses(args, poses):
    """``db export --export FORMAT DIR``: every stored plan's poses, one file each.

    Every (part, parameter set) is checked before the first file is written.
    """
    import types
    from pathlib import Path

    from planargrasp.database import GraspDatabase

    if args.format is not None or args.output is not None:
        flag = "--format" if args.format is not None else "-o/--output"
        raise InputError(f"{flag}: the grasp rows' option; --export writes poses into a folder")
    folder = Path(poses.out)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"--export {poses.fmt} {folder}: not a folder")
    with GraspDatabase(args.database, readonly=True) as db:
        results = db.results(**_selected(args))
        placed = _placements(args, db, results, poses)
        for (part, psid, params), request in zip(results, placed, strict=True):
            try:  # the stored part's name, units and scale, without loading its outline
                request.check(types.SimpleNamespace(**part), params.gripper, where=_REBUILD)
            except InputError as exc:
                raise InputError(f"{exc} (parameter set {psid})") from None
        names = _file_names(results, SUFFIXES[poses.fmt])
        if results:
            folder.mkdir(parents=True, exist_ok=True)
        for (part, psid, _), name, request in zip(results, names, placed, strict=True):
            request.write(db.stored(part, psid), folder / name)
    print(f"wrote {len(results)} file(s) to {folder}")
    return 0


def _selected(args) -> dict:
    """Return the ``db export`` selection flags as :meth:`GraspDatabase.results` options."""
    return {"shapes": args.shape, "fingers": args.fingers, "mu": args.mu,
            "paramset_id": args.params}  # fmt: skip


def _placements(args, db, results, poses):
    """Return each result's pose request.

    The part lies at its ``--part-poses`` entry, or at the one ``--part-pose``: a part the file
    does not list needs ``--part-pose`` given.
    """
    import dataclasses

    from planargrasp.cli._poses import read_part_poses

    if args.part_poses is None:
        return [poses] * len(results)
    table = read_part_poses(args.part_poses, args.surface_z or 0.0)
    by_key = {}
    for name, pose in table.items():
        try:
            key = db.part(name)["key"]
        except (InputError, DatabaseError):
            raise InputError(f"--part-poses {args.part_poses}: no stored part {name!r} "
                             "(see `planargrasp db parts`)") from None  # fmt: skip
        by_key[key] = pose
    missing = sorted({p["name"] for p, _, _ in results if p["key"] not in by_key})
    if missing and args.part_pose is None:
        shown = ", ".join(missing[:5]) + (", ..." if len(missing) > 5 else "")
        raise InputError(f"--part-poses {args.part_poses}: no pose for {len(missing)} part(s) "
                         f"({shown}); list them, select parts with --shape, or give "
                         "--part-pose for the others")  # fmt: skip
    return [dataclasses.replace(poses, part_pose=by_key[p["key"]]) if p["key"] in by_key
            else poses for p, _, _ in results]  # fmt: skip


def _file_names(results, suffix):
    """``PART-ID.suffix`` per result, the part's key added where two parts share a name."""
    import re

    safe = {}
    for part, _, _ in results:
        safe.setdefault(re.sub(r"[^A-Za-z0-9._-]+", "_", part["name"]) or "part", set()).add(
            part["key"]
        )
    out = []
    for part, psid, _ in results:
        stem = re.sub(r"[^A-Za-z0-9._-]+", "_", part["name"]) or "part"
        if len(safe[stem]) > 1:
            stem = f"{stem}-{part['key'][:12]}"
        out.append(f"{stem}-{psid}{suffix}")
    return out
