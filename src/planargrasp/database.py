"""The database stage: offline grasp databases for catalogues of parts, stored in SQLite.

One file, WAL mode, a versioned schema (``PRAGMA user_version``). A build plans every
(part, parameter set) combination on a process pool or a Dask cluster; workers compute and
return results, only the driver writes, and every result goes in one transaction, so a crash
at any moment leaves only whole results and running the build again does only the missing
work. Queries give back the same :class:`~planargrasp.plan.Plan` (same grasps, same order) as
:func:`planargrasp.plan.plan` with the same parameters.

Schema (version 1)
------------------
``parts``
    One row per distinct outline: ``key`` (the content key :attr:`Shape.key`, unique),
    ``name`` (the first name seen, by default the file's stem), ``source``, ``units``,
    ``mm_per_unit``, ``outline`` (WKB of the validated, oriented geometry that was planned).
``part_sources``
    Every (name, source) that loaded to a part, for look-ups by name.
``paramsets``
    One row per parameter set: ``fingers``, ``mu``, ``method``, ``rank_by``, ``top``,
    ``sampling`` and ``options`` (canonical JSON), ``package_version``, ``conventions``
    (JSON), ``params_key`` (a hash of all of them, unique).
``results``
    One row per (part, parameter set): ``status`` (``ok`` or ``failed``, with ``error`` and
    ``message``), the search statistics (``candidates``, ``force_closure``, ``n_grasps``,
    ``seconds``), and what a :class:`~planargrasp.plan.Plan` needs besides its grasps
    (``center``, ``torque_scale``, ``contacts``, ``stats``, ``params`` as JSON).
``grasps``
    ``(part_id, paramset_id, rank)`` primary key; ``indices``, ``points``, ``normals``, ``s``
    (arc positions) and ``ring`` as JSON arrays; ``epsilon``, ``epsilon_linf``,
    ``min_friction`` as reals.
``load_failures``
    Sources that failed to load: ``source``, ``error``, ``message``.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import multiprocessing
import os
import sqlite3
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import shapely

from planargrasp import __version__
from planargrasp.errors import InputError, PlanarGraspError
from planargrasp.shape import Shape, load

__all__ = [
    "SCHEMA_VERSION",
    "APPLICATION_ID",
    "BuildSummary",
    "DatabaseError",
    "SchemaVersionError",
    "BuildError",
    "GraspDatabase",
    "read_export",
]

#: Schema version this planargrasp writes and reads (``PRAGMA user_version``).
SCHEMA_VERSION = 1

#: ``PRAGMA application_id`` of planargrasp databases ("PGDB").
APPLICATION_ID = 0x50474442

#: Schema of the JSON written by :meth:`GraspDatabase.export`.
EXPORT_SCHEMA = "planargrasp.db-export/1"

# plan() keywords a build accepts, with their defaults; fingers and mu come as grids, and the
# per-part torque reference (center, torque_scale) or execution details (chunk, progress) are
# not parameters of a database.
_SAMPLING_OPTIONS = {"count": None, "spacing": None, "corner_angle": 15.0, "corner_clearance": None}
_SEARCH_OPTIONS = {
    "top": 10,
    "rank_by": "epsilon",
    "method": "exact",
    "min_separation": 0.0,
    "diversity": 0.0,
    "check_access": False,
    "approach_length": None,
    "budget": None,
    "rng": 0,
}
_REFUSED_OPTIONS = {"center", "torque_scale", "progress", "fingers", "mu"}
_MARGINS = ("epsilon", "epsilon_linf", "min_friction")


class DatabaseError(PlanarGraspError):
    """A grasp database cannot be opened, read or written, or a query has no answer."""


class SchemaVersionError(DatabaseError):
    """The database file has a schema version this planargrasp cannot read or migrate."""


class BuildError(DatabaseError):
    """A build finished but some parts failed (their errors are recorded in the database)."""


# --------------------------------------------------------------------------------------------
# Schema and migrations
# --------------------------------------------------------------------------------------------

_SCHEMA_V1 = """
CREATE TABLE parts (
    part_id     INTEGER PRIMARY KEY,
    key         TEXT NOT NULL UNIQUE,
    name        TEXT NOT NULL,
    source      TEXT,
    units       TEXT,
    mm_per_unit REAL,
    outline     BLOB NOT NULL
);
CREATE INDEX parts_name ON parts (name);
CREATE TABLE part_sources (
    part_id INTEGER NOT NULL REFERENCES parts (part_id),
    name    TEXT NOT NULL,
    source  TEXT NOT NULL DEFAULT '',
    PRIMARY KEY (part_id, name, source)
) WITHOUT ROWID;
CREATE INDEX part_sources_name ON part_sources (name);
CREATE TABLE paramsets (
    paramset_id     INTEGER PRIMARY KEY,
    params_key      TEXT NOT NULL UNIQUE,
    fingers         INTEGER NOT NULL,
    mu              REAL NOT NULL,
    method          TEXT NOT NULL,
    rank_by         TEXT NOT NULL,
    top             INTEGER NOT NULL,
    sampling        TEXT NOT NULL,
    options         TEXT NOT NULL,
    package_version TEXT NOT NULL,
    conventions     TEXT NOT NULL
);
CREATE INDEX paramsets_query ON paramsets (fingers, mu, method, rank_by);
CREATE TABLE results (
    part_id        INTEGER NOT NULL REFERENCES parts (part_id),
    paramset_id    INTEGER NOT NULL REFERENCES paramsets (paramset_id),
    status         TEXT NOT NULL CHECK (status IN ('ok', 'failed')),
    error          TEXT,
    message        TEXT,
    n_grasps       INTEGER NOT NULL DEFAULT 0,
    candidates     INTEGER,
    force_closure  INTEGER,
    seconds        REAL,
    center         TEXT,
    torque_scale   REAL,
    contacts       TEXT,
    stats          TEXT,
    params         TEXT,
    created        REAL NOT NULL,
    PRIMARY KEY (part_id, paramset_id)
) WITHOUT ROWID;
CREATE INDEX results_paramset ON results (paramset_id, status);
CREATE TABLE grasps (
    part_id      INTEGER NOT NULL,
    paramset_id  INTEGER NOT NULL,
    rank         INTEGER NOT NULL,
    indices      TEXT NOT NULL,
    points       TEXT NOT NULL,
    normals      TEXT NOT NULL,
    s            TEXT,
    ring         TEXT,
    epsilon      REAL,
    epsilon_linf REAL,
    min_friction REAL,
    PRIMARY KEY (part_id, paramset_id, rank),
    FOREIGN KEY (part_id, paramset_id) REFERENCES results (part_id, paramset_id)
) WITHOUT ROWID;
CREATE INDEX grasps_paramset_epsilon ON grasps (paramset_id, epsilon DESC);
CREATE TABLE load_failures (
    source  TEXT PRIMARY KEY,
    error   TEXT NOT NULL,
    message TEXT NOT NULL,
    created REAL NOT NULL
) WITHOUT ROWID;
"""


def _migrate_0_to_1(con: sqlite3.Connection) -> None:
    for statement in _SCHEMA_V1.split(";"):
        if statement.strip():
            con.execute(statement)


#: ``_MIGRATIONS[v]`` upgrades a database at version ``v`` to ``v + 1`` (0 is an empty file).
_MIGRATIONS: dict[int, Callable[[sqlite3.Connection], None]] = {0: _migrate_0_to_1}


# --------------------------------------------------------------------------------------------
# Results and summaries
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BuildSummary:
    """What a :meth:`GraspDatabase.build` did.

    Parameters
    ----------
    parts : int
        Sources given (files or shapes).
    parameter_sets : int
        Parameter sets in the grid (fingers x mu).
    computed : int
        (part, parameter set) results planned and stored by this run.
    skipped : int
        Results already in the database (from an earlier run, or another builder that stored
        them first), not stored again.
    grasps_stored : int
        Grasp rows this run wrote.
    load_failures : int
        Sources that failed to load (this run).
    plan_failures : int
        Requested (part, parameter set) results recorded as failed (this run or earlier).
    lost : int
        Tasks whose worker died before returning (not recorded; a new run retries them).
    seconds : float
        Wall-clock time of the build.
    write_seconds : float
        Time the driver spent writing the database.
    """

    parts: int
    parameter_sets: int
    computed: int
    skipped: int
    grasps_stored: int
    load_failures: int
    plan_failures: int
    lost: int
    seconds: float
    write_seconds: float

    @property
    def failures(self) -> int:
        """int : load failures + plan failures + lost tasks."""
        return self.load_failures + self.plan_failures + self.lost

    def __str__(self) -> str:
        lost = f", {self.lost} lost (run again)" if self.lost else ""
        return (
            f"parts {self.parts}, parameter sets {self.parameter_sets}, "
            f"results {self.computed} new + {self.skipped} already stored, "
            f"grasps stored {self.grasps_stored}, failures {self.failures} "
            f"({self.load_failures} load, {self.plan_failures} plan{lost}), "
            f"time {self.seconds:.2f} s (writing {self.write_seconds:.2f} s)"
        )


# --------------------------------------------------------------------------------------------
# Parameter sets
# --------------------------------------------------------------------------------------------


def _canonical(value) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def _normalise_options(options: dict[str, Any]) -> dict[str, Any]:
    """Check ``plan`` options for a database and fill in the defaults (canonical types)."""
    refused = set(options) & _REFUSED_OPTIONS
    if refused:
        raise InputError(
            f"{', '.join(sorted(refused))}: not a database parameter "
            "(fingers and mu are the grid; the torque reference is each part's own)"
        )
    known = {**_SAMPLING_OPTIONS, **_SEARCH_OPTIONS, "chunk": None}
    unknown = set(options) - set(known)
    if unknown:
        raise InputError(
            f"{', '.join(sorted(unknown))}: unknown plan option(s); expected some of "
            f"{', '.join(sorted(known))}"
        )
    out = {**_SAMPLING_OPTIONS, **_SEARCH_OPTIONS}
    for name, value in options.items():
        if name == "chunk" or value is None and name == "rng":
            continue
        out[name] = value
    rng = out["rng"]
    if isinstance(rng, bool) or not isinstance(rng, int | np.integer):
        raise InputError(f"rng: a database needs an integer seed, got {type(rng).__name__}")
    for name in ("min_separation", "diversity", "corner_angle"):
        out[name] = float(out[name])
    for name in ("spacing", "corner_clearance", "approach_length"):
        if out[name] is not None:
            out[name] = float(out[name])
    for name in ("count", "budget", "top", "rng"):
        if out[name] is not None:
            out[name] = int(out[name])
    out["check_access"] = bool(out["check_access"])
    return out


def _grid(values, name, kind):
    if isinstance(values, int | float | np.integer | np.floating):
        values = [values]
    values = list(values)
    if not values:
        raise InputError(f"{name}: expected at least one value")
    out = []
    for v in values:
        if kind is int:
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or not 1 <= v <= 8:
                raise InputError(f"{name}: expected integers from 1 to 8, got {v!r}")
            v = int(v)
        else:
            if not isinstance(v, int | float | np.integer | np.floating) or not (
                math.isfinite(v) and v >= 0
            ):
                raise InputError(f"{name}: expected finite friction coefficients >= 0, got {v!r}")
            v = float(v)
        if v not in out:
            out.append(v)
    return out


@dataclass(frozen=True)
class _ParamSet:
    fingers: int
    mu: float
    options: dict  # normalised plan options (sampling and search)

    @property
    def sampling(self) -> dict:
        return {k: self.options[k] for k in _SAMPLING_OPTIONS}

    @property
    def search(self) -> dict:
        return {k: v for k, v in self.options.items() if k not in _SAMPLING_OPTIONS}

    def key(self, version: str) -> str:
        payload = {"fingers": self.fingers, "mu": self.mu, **self.options, "version": version}
        return hashlib.sha256(_canonical(payload).encode()).hexdigest()[:32]

    def plan_kwargs(self) -> dict:
        return {"fingers": self.fingers, "mu": self.mu, **self.options}


# --------------------------------------------------------------------------------------------
# The work done in workers (importable, picklable, no database access)
# --------------------------------------------------------------------------------------------


def _json(a) -> str | None:
    if a is None:
        return None
    return json.dumps(np.asarray(a).tolist())


def _plan_task(task: dict) -> dict:
    """Plan one (part, parameter set); return JSON-ready rows (runs in a worker).

    Any exception is returned as data (``ok=False``) so that one bad part never stops a build.
    """
    out = {"part_id": task["part_id"], "paramset_id": task["paramset_id"]}
    try:
        from planargrasp.plan import _jsonable, plan

        shape = Shape(
            geometry=shapely.from_wkb(task["outline"]),
            name=task["name"],
            source=task["source"],
            units=task["units"],
            mm_per_unit=task["mm_per_unit"],
        )
        result = plan(shape, **task["kwargs"])
    except Exception as exc:  # noqa: BLE001 - a failed part is a recorded outcome
        out.update(ok=False, error=type(exc).__name__, message=str(exc) or repr(exc))
        return out
    g, c = result.grasps, result.contacts
    m = g.indices.shape[1] if g.indices.ndim == 2 else task["kwargs"]["fingers"]
    s = None if c.s is None else c.s[g.indices]
    ring = None if c.ring is None else c.ring[g.indices]
    rows = [
        (
            k + 1,
            _json(g.indices[k]),
            _json(g.points[k]),
            _json(g.normals[k]),
            None if s is None else _json(s[k]),
            None if ring is None else _json(ring[k]),
            float(g.epsilon[k]),
            float(g.epsilon_linf[k]),
            float(g.min_friction[k]),
        )
        for k in range(len(g))
    ]
    contacts = {
        "points": c.points.tolist(),
        "normals": c.normals.tolist(),
        **{
            name: None if getattr(c, name) is None else getattr(c, name).tolist()
            for name in ("s", "ring", "edge", "ring_length")
        },
    }
    out.update(
        ok=True,
        fingers=m,
        rows=rows,
        candidates=int(result.stats.get("candidates", 0)),
        force_closure=int(result.stats.get("force_closure", 0)),
        seconds=float(result.stats.get("seconds", 0.0)),
        center=json.dumps(result.center.tolist()),
        torque_scale=float(result.torque_scale),
        contacts=json.dumps(contacts),
        stats=json.dumps(_jsonable(result.stats)),
        params=json.dumps(_jsonable(result.params)),
    )
    return out


# --------------------------------------------------------------------------------------------
# Executors: serial, process pool, Dask
# --------------------------------------------------------------------------------------------


def _run_serial(tasks: Sequence[dict]) -> Iterator[tuple[dict, dict | BaseException]]:
    for task in tasks:
        yield task, _plan_task(task)


def _run_pool(tasks: Sequence[dict], workers: int) -> Iterator[tuple[dict, dict | BaseException]]:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    method = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context(method))
    try:
        futures = {pool.submit(_plan_task, t): t for t in tasks}
        for future in as_completed(futures):
            try:
                yield futures[future], future.result()
            except Exception as exc:  # noqa: BLE001 - a dead worker: report the task as lost
                yield futures[future], exc
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


_CONNECT_TIMEOUT = "15s"  # how long to wait for a Dask scheduler


def _run_dask(tasks: Sequence[dict], scheduler) -> Iterator[tuple[dict, dict | BaseException]]:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise DatabaseError(
            "--scheduler needs Dask distributed: pip install 'planargrasp[dist]' "
            "(or 'dask[distributed]')"
        ) from None
    own = not isinstance(scheduler, Client)
    if own:
        try:
            client = Client(scheduler, timeout=_CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise DatabaseError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    else:
        client = scheduler
    try:
        futures = [client.submit(_plan_task, t, pure=False) for t in tasks]
        by_key = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        for future in as_completed(futures, loop=client.loop):
            task = by_key[future.key]
            try:
                yield task, future.result()
            except Exception as exc:  # noqa: BLE001 - a lost worker: report the task as lost
                yield task, exc
            future.release()
    finally:
        if own:
            client.close()


# --------------------------------------------------------------------------------------------
# The database
# --------------------------------------------------------------------------------------------


def _default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


class GraspDatabase:
    """An offline grasp database in one SQLite file.

    Parameters
    ----------
    path : str or os.PathLike
        The database file.
    create : bool, default True
        Create the file (and its schema) when it does not exist; with ``False`` a missing file
        is a :class:`DatabaseError`.
    timeout : float, default 60
        Seconds to wait for another writer's lock (SQLite busy timeout).

    Raises
    ------
    DatabaseError
        The file is not a planargrasp database or cannot be opened.
    SchemaVersionError
        Its schema version is newer than this planargrasp reads.

    Examples
    --------
    >>> db = GraspDatabase("grasps.sqlite")                       # doctest: +SKIP
    >>> db.build(["a.wkt", "b.svg"], fingers=(2, 3), mu=(0.3, 0.6), count=32)  # doctest: +SKIP
    >>> db.top("a", fingers=3, mu=0.3).grasps.epsilon             # doctest: +SKIP
    """

    def __init__(self, path, *, create: bool = True, timeout: float = 60.0):
        self.path = Path(path)
        if not create and not self.path.is_file():
            raise DatabaseError(f"{self.path}: no such database")
        try:
            self._con = sqlite3.connect(self.path, timeout=timeout, isolation_level=None)
            self._con.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
            self._con.execute("PRAGMA foreign_keys = ON")
            self._open()
        except sqlite3.DatabaseError as exc:
            raise DatabaseError(f"{self.path}: not a usable SQLite database ({exc})") from None

    # -- connection and schema ---------------------------------------------------------------

    def _open(self) -> None:
        con = self._con
        version = con.execute("PRAGMA user_version").fetchone()[0]
        app = con.execute("PRAGMA application_id").fetchone()[0]
        if version == SCHEMA_VERSION and app == APPLICATION_ID:
            _wal(con)
            return
        if version > SCHEMA_VERSION:
            raise SchemaVersionError(
                f"{self.path}: schema version {version}, but planargrasp {__version__} reads "
                f"schema version {SCHEMA_VERSION}: upgrade planargrasp to open it"
            )
        con.execute("BEGIN IMMEDIATE")
        try:
            version = con.execute("PRAGMA user_version").fetchone()[0]  # re-read under the lock
            app = con.execute("PRAGMA application_id").fetchone()[0]
            tables = con.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]
            if version == 0 and tables and app != APPLICATION_ID:
                raise DatabaseError(f"{self.path}: an SQLite file, but not a planargrasp database")
            if version and app != APPLICATION_ID:
                raise DatabaseError(f"{self.path}: an SQLite file, but not a planargrasp database")
            while version < SCHEMA_VERSION:
                if version not in _MIGRATIONS:
                    raise SchemaVersionError(
                        f"{self.path}: schema version {version}, and planargrasp {__version__} "
                        f"(schema version {SCHEMA_VERSION}) has no migration from it"
                    )
                _MIGRATIONS[version](con)
                version += 1
                con.execute(f"PRAGMA user_version = {version}")
            con.execute(f"PRAGMA application_id = {APPLICATION_ID}")
            con.execute("COMMIT")
        except BaseException:
            con.execute("ROLLBACK")
            raise
        _wal(con)

    def close(self) -> None:
        """Close the connection."""
        self._con.close()

    def __enter__(self) -> GraspDatabase:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def schema_version(self) -> int:
        """int : ``PRAGMA user_version`` of the file."""
        return self._con.execute("PRAGMA user_version").fetchone()[0]

    def integrity_check(self) -> str:
        """Return SQLite's ``PRAGMA integrity_check`` verdict (``"ok"`` when sound)."""
        return "; ".join(r[0] for r in self._con.execute("PRAGMA integrity_check"))

    def _transaction(self):
        return _Transaction(self._con)

    # -- building ----------------------------------------------------------------------------

    def build(
        self,
        sources: Iterable,
        *,
        fingers: int | Sequence[int] = (3,),
        mu: float | Sequence[float] = (0.5,),
        workers: int | None = None,
        scheduler=None,
        progress: bool | None = None,
        retry_failed: bool = False,
        load_options: dict | None = None,
        **plan_options: Any,
    ) -> BuildSummary:
        """Plan every (part, fingers, mu) combination and store the top grasps.

        Parameters
        ----------
        sources : iterable of str, os.PathLike or Shape
            Part outlines: files (read with :func:`planargrasp.load` and ``load_options``) or
            loaded shapes. A part's name is its shape's name (by default the file's stem).
        fingers : int or sequence of int, default (3,)
            Grid of finger counts m.
        mu : float or sequence of float, default (0.5,)
            Grid of friction coefficients.
        workers : int, optional
            Worker processes on this machine; default all cores. ``1`` plans in this process.
        scheduler : str or dask.distributed.Client, optional
            Send the work to a Dask distributed cluster (``"tcp://host:port"``) instead of
            the local pool; needs the ``dist`` extra.
        progress : bool or None, default None
            A tqdm bar over parts on stderr; ``None`` shows it only on a terminal.
        retry_failed : bool, default False
            Plan again the (part, parameter set) results recorded as failed.
        load_options : dict, optional
            Keywords for :func:`planargrasp.load` (``repair``, ``part``, ``units``, ...).
        **plan_options
            Keywords of :func:`planargrasp.plan.plan` (``count``, ``spacing``, ``top``,
            ``rank_by``, ``method``, ``min_separation``, ``diversity``, ``check_access``,
            ``approach_length``, ``budget``, ``rng`` (an int), ``corner_angle``,
            ``corner_clearance``, ``chunk``).

        Returns
        -------
        BuildSummary

        Notes
        -----
        Each result is written in one ``BEGIN IMMEDIATE`` transaction that first checks that
        no other builder stored it, so concurrent builders on one file neither corrupt it nor
        duplicate rows (they may plan the same result twice; the second is dropped). A
        parameter set's identity includes the package version: a new planargrasp plans again.
        """
        t0 = time.perf_counter()
        grid_f = _grid(fingers, "fingers", int)
        grid_mu = _grid(mu, "mu", float)
        options = _normalise_options(plan_options)
        chunk = plan_options.get("chunk")
        if workers is not None and (
            isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
        ):
            raise InputError(f"workers: expected a positive integer, got {workers!r}")
        if workers is not None and scheduler is not None:
            raise InputError("workers, scheduler: give one (a Dask cluster has its own workers)")
        if progress not in (None, True, False):
            raise InputError(f"progress: expected True, False or None, got {progress!r}")
        load_options = dict(load_options or {})
        sources = list(sources)
        paramsets = [_ParamSet(f, m, options) for f in grid_f for m in grid_mu]

        write_seconds = 0.0
        tw = time.perf_counter()
        paramset_ids = self._register_paramsets(paramsets)
        parts, load_failed = self._register_parts(sources, load_options)
        write_seconds += time.perf_counter() - tw

        # What is still missing (a part may appear under several sources: plan it once).
        part_ids = sorted({pid for pid in parts if pid is not None})
        done = self._done(part_ids, paramset_ids)
        tasks, failed_before = [], 0
        outlines = self._outlines(part_ids)
        for pid in part_ids:
            for ps, psid in zip(paramsets, paramset_ids, strict=True):
                status = done.get((pid, psid))
                if status == "ok" or (status == "failed" and not retry_failed):
                    failed_before += status == "failed"
                    continue
                kwargs = ps.plan_kwargs()
                if chunk is not None:
                    kwargs["chunk"] = chunk
                tasks.append(
                    {"part_id": pid, "paramset_id": psid, "kwargs": kwargs, **outlines[pid]}
                )
        skipped = len(part_ids) * len(paramsets) - len(tasks) - failed_before

        remaining = {pid: 0 for pid in part_ids}
        for task in tasks:
            remaining[task["part_id"]] += 1
        bar = _bar(progress, len(sources))
        # Sources with nothing to do (failed to load, or complete) count as done at once.
        waiting: dict[int, int] = {}  # part id -> sources waiting for it
        for pid in parts:
            if pid is None or remaining[pid] == 0:
                bar.update(1)
            else:
                waiting[pid] = waiting.get(pid, 0) + 1

        if not tasks:
            runner = iter(())
        elif scheduler is not None:
            runner = _run_dask(tasks, scheduler)
        else:
            n = min(_default_workers() if workers is None else workers, len(tasks))
            runner = _run_serial(tasks) if n == 1 else _run_pool(tasks, n)

        computed = grasps_stored = plan_failures = lost = 0
        try:
            for task, result in runner:
                pid = task["part_id"]
                if isinstance(result, BaseException):
                    lost += 1
                else:
                    tw = time.perf_counter()
                    stored = self._store(result, retry_failed)
                    write_seconds += time.perf_counter() - tw
                    if not result["ok"]:
                        plan_failures += 1
                    if stored:
                        computed += 1
                        grasps_stored += len(result.get("rows", ()))
                    elif result["ok"]:
                        skipped += 1
                remaining[pid] -= 1
                if remaining[pid] == 0:
                    bar.update(waiting.pop(pid, 0))
                    bar.set_postfix(failures=len(load_failed) + plan_failures + lost)
        finally:
            close = getattr(runner, "close", None)
            if close is not None:
                close()
            bar.close()
        return BuildSummary(
            parts=len(sources),
            parameter_sets=len(paramsets),
            computed=computed,
            skipped=skipped,
            grasps_stored=grasps_stored,
            load_failures=len(load_failed),
            plan_failures=plan_failures + failed_before,
            lost=lost,
            seconds=time.perf_counter() - t0,
            write_seconds=write_seconds,
        )

    def _register_paramsets(self, paramsets: Sequence[_ParamSet]) -> list[int]:
        from planargrasp.plan import CONVENTIONS

        conventions = _canonical(dict(CONVENTIONS))
        ids = []
        with self._transaction() as con:
            for ps in paramsets:
                key = ps.key(__version__)
                con.execute(
                    "INSERT OR IGNORE INTO paramsets (params_key, fingers, mu, method, rank_by, "
                    "top, sampling, options, package_version, conventions) "
                    "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (
                        key,
                        ps.fingers,
                        ps.mu,
                        ps.options["method"],
                        ps.options["rank_by"],
                        ps.options["top"],
                        _canonical(ps.sampling),
                        _canonical(ps.search),
                        __version__,
                        conventions,
                    ),
                )
                ids.append(
                    con.execute(
                        "SELECT paramset_id FROM paramsets WHERE params_key = ?", (key,)
                    ).fetchone()[0]
                )
        return ids

    def _register_parts(self, sources, load_options) -> tuple[list[int | None], list[str]]:
        """Load every source; store parts and load failures; return part ids (None = failed)."""
        loaded: list[Shape | tuple[str, BaseException]] = []
        for source in sources:
            label = source.source or source.name if isinstance(source, Shape) else str(source)
            try:
                shape = load(source, **load_options)  # a Shape is validated again
                shape.key  # noqa: B018 - computed here, outside the transaction
                loaded.append(shape)
            except PlanarGraspError as exc:
                loaded.append((label, exc))
            except Exception as exc:  # noqa: BLE001 - any unreadable file is a recorded failure
                loaded.append((label, exc))
        ids: list[int | None] = []
        failed: list[str] = []
        now = time.time()
        with self._transaction() as con:
            for item in loaded:
                if isinstance(item, tuple):
                    label, exc = item
                    con.execute(
                        "INSERT OR REPLACE INTO load_failures VALUES (?, ?, ?, ?)",
                        (label, type(exc).__name__, str(exc), now),
                    )
                    ids.append(None)
                    failed.append(label)
                    continue
                shape = item
                con.execute(
                    "INSERT OR IGNORE INTO parts (key, name, source, units, mm_per_unit, outline)"
                    " VALUES (?, ?, ?, ?, ?, ?)",
                    (
                        shape.key,
                        shape.name,
                        shape.source,
                        shape.units,
                        shape.mm_per_unit,
                        shapely.to_wkb(shape.geometry),
                    ),
                )
                pid = con.execute("SELECT part_id FROM parts WHERE key = ?", (shape.key,))
                pid = pid.fetchone()[0]
                con.execute(
                    "INSERT OR IGNORE INTO part_sources VALUES (?, ?, ?)",
                    (pid, shape.name, shape.source or ""),
                )
                if shape.source is not None:
                    con.execute("DELETE FROM load_failures WHERE source = ?", (shape.source,))
                ids.append(pid)
        return ids, failed

    def _done(self, part_ids, paramset_ids) -> dict[tuple[int, int], str]:
        wanted = set(part_ids)
        out = {}
        for psid in sorted(set(paramset_ids)):
            for pid, status in self._con.execute(
                "SELECT part_id, status FROM results WHERE paramset_id = ?", (psid,)
            ):
                if pid in wanted:
                    out[(pid, psid)] = status
        return out

    def _outlines(self, part_ids) -> dict[int, dict]:
        out = {}
        for pid in part_ids:
            row = self._con.execute(
                "SELECT name, source, units, mm_per_unit, outline FROM parts WHERE part_id = ?",
                (pid,),
            ).fetchone()
            out[pid] = dict(
                zip(("name", "source", "units", "mm_per_unit", "outline"), row, strict=True)
            )
        return out

    def _store(self, result: dict, retry_failed: bool) -> bool:
        """Write one result in one transaction; return False if it was already stored."""
        key = (result["part_id"], result["paramset_id"])
        with self._transaction() as con:
            row = con.execute(
                "SELECT status FROM results WHERE part_id = ? AND paramset_id = ?", key
            ).fetchone()
            if row is not None:
                if not (row[0] == "failed" and retry_failed):
                    return False
                con.execute("DELETE FROM results WHERE part_id = ? AND paramset_id = ?", key)
            if not result["ok"]:
                con.execute(
                    "INSERT INTO results (part_id, paramset_id, status, error, message, created)"
                    " VALUES (?, ?, 'failed', ?, ?, ?)",
                    (*key, result["error"], result["message"], time.time()),
                )
                return True
            con.execute(
                "INSERT INTO results (part_id, paramset_id, status, n_grasps, candidates, "
                "force_closure, seconds, center, torque_scale, contacts, stats, params, created)"
                " VALUES (?, ?, 'ok', ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    *key,
                    len(result["rows"]),
                    result["candidates"],
                    result["force_closure"],
                    result["seconds"],
                    result["center"],
                    result["torque_scale"],
                    result["contacts"],
                    result["stats"],
                    result["params"],
                    time.time(),
                ),
            )
            con.executemany(
                "INSERT INTO grasps VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [(*key, *r) for r in result["rows"]],
            )
        return True

    # -- queries -----------------------------------------------------------------------------

    def part(self, shape) -> dict:
        """Find a stored part.

        Parameters
        ----------
        shape : str, os.PathLike or Shape
            A part's name (or the name of any source that loaded to it), its key (or a prefix
            of at least 6 characters), a file (loaded, then found by content key) or a Shape.

        Returns
        -------
        dict
            ``part_id``, ``key``, ``name``, ``source``, ``units``, ``mm_per_unit``.
        """
        con = self._con
        cols = "part_id, key, name, source, units, mm_per_unit"
        rows: list = []
        if isinstance(shape, Shape):
            rows = con.execute(f"SELECT {cols} FROM parts WHERE key = ?", (shape.key,)).fetchall()
            label = shape.name
        elif isinstance(shape, str | os.PathLike):
            label = str(shape)
            rows = con.execute(
                f"SELECT DISTINCT {', '.join('p.' + c for c in cols.split(', '))} FROM parts p "
                "JOIN part_sources s ON s.part_id = p.part_id WHERE s.name = ? OR p.name = ?",
                (label, label),
            ).fetchall()
            if not rows and len(label) >= 6:
                rows = con.execute(
                    f"SELECT {cols} FROM parts WHERE key LIKE ? || '%'", (label.lower(),)
                ).fetchall()
            if not rows and Path(label).is_file():
                key = load(label).key
                rows = con.execute(f"SELECT {cols} FROM parts WHERE key = ?", (key,)).fetchall()
        else:
            raise InputError(
                f"shape: expected a name, a key, a file or a Shape, got {type(shape).__name__}"
            )
        if not rows:
            raise DatabaseError(f"{self.path}: no part {label!r} (see `planargrasp db stats`)")
        if len(rows) > 1:
            keys = ", ".join(f"{r[2]} ({r[3] or 'in memory'}, key {r[1][:12]})" for r in rows)
            raise DatabaseError(
                f"{self.path}: {len(rows)} parts are called {label!r}: {keys}; give a key"
            )
        return dict(zip(cols.split(", "), rows[0], strict=True))

    def top(self, shape, *, fingers: int, mu: float, limit: int | None = None, **plan_options: Any):
        """Return the stored plan of a part: the same grasps, in the same order, as ``plan``.

        Parameters
        ----------
        shape : str, os.PathLike or Shape
            The part (see :meth:`part`).
        fingers : int
        mu : float
        limit : int, optional
            Return only the first ``limit`` grasps.
        **plan_options
            The other :func:`planargrasp.plan.plan` options the database was built with
            (defaults as in ``plan``). ``top`` is a lower bound here: a parameter set built
            with a larger ``top`` answers a query for fewer.

        Returns
        -------
        planargrasp.plan.Plan
            Contacts, grasps (best first), stats, params and conventions as stored, and the
            stored part as its shape; ``plan(...).to_json()["grasps"]`` and
            ``db.top(...).to_json()["grasps"]`` are equal.

        Raises
        ------
        DatabaseError
            No such part, no such parameter set, or the result is missing or failed.
        """
        from planargrasp.plan import Grasps, Plan

        if limit is not None and (
            isinstance(limit, bool) or not isinstance(limit, int) or limit < 1
        ):
            raise InputError(f"limit: expected a positive integer, got {limit!r}")
        f = _grid([fingers], "fingers", int)[0]
        m = _grid([mu], "mu", float)[0]
        options = _normalise_options(plan_options)
        want_top = options["top"]
        part = self.part(shape)
        psid, stored_top = self._find_paramset(f, m, options, want_top)
        row = self._con.execute(
            "SELECT status, error, message, center, torque_scale, contacts, stats, params "
            "FROM results WHERE part_id = ? AND paramset_id = ?",
            (part["part_id"], psid),
        ).fetchone()
        if row is None:
            raise DatabaseError(
                f"{self.path}: {part['name']} has no result for fingers={f}, mu={m} yet "
                "(run `planargrasp db build` again)"
            )
        if row[0] != "ok":
            raise DatabaseError(
                f"{self.path}: planning {part['name']} with fingers={f}, mu={m} failed: "
                f"{row[1]}: {row[2]}"
            )
        n = want_top
        if limit is not None:
            n = min(n, limit)
        grasps = self._con.execute(
            "SELECT indices, points, normals, epsilon, epsilon_linf, min_friction FROM grasps "
            "WHERE part_id = ? AND paramset_id = ? ORDER BY rank LIMIT ?",
            (part["part_id"], psid, n),
        ).fetchall()
        from planargrasp.contacts import Contacts

        c = json.loads(row[5])
        contacts = Contacts(
            points=np.asarray(c["points"], dtype=float).reshape(-1, 2),
            normals=np.asarray(c["normals"], dtype=float).reshape(-1, 2),
            **{k: None if c[k] is None else np.asarray(c[k]) for k in ("s", "ring", "edge")},
            ring_length=None if c["ring_length"] is None else np.asarray(c["ring_length"]),
        )
        # Contacts() normalises the normals again, which can move the last bit: keep the
        # stored unit normals exactly, so that the plan equals the one that was stored.
        normals = np.asarray(c["normals"], dtype=float).reshape(-1, 2)
        normals.setflags(write=False)
        object.__setattr__(contacts, "normals", normals)
        g = Grasps(
            indices=np.asarray([json.loads(r[0]) for r in grasps], dtype=np.int64).reshape(-1, f),
            points=np.asarray([json.loads(r[1]) for r in grasps], dtype=float).reshape(-1, f, 2),
            normals=np.asarray([json.loads(r[2]) for r in grasps], dtype=float).reshape(-1, f, 2),
            **{
                name: np.asarray([_real(r[3 + i]) for r in grasps], dtype=float)
                for i, name in enumerate(_MARGINS)
            },
        )
        stats = json.loads(row[6])
        stats["returned"] = len(g)
        params = json.loads(row[7])
        params["top"] = want_top
        conventions = json.loads(
            self._con.execute(
                "SELECT conventions FROM paramsets WHERE paramset_id = ?", (psid,)
            ).fetchone()[0]
        )
        outline = self._con.execute(
            "SELECT outline FROM parts WHERE part_id = ?", (part["part_id"],)
        ).fetchone()[0]
        return Plan(
            contacts=contacts,
            grasps=g,
            center=np.asarray(json.loads(row[3]), dtype=float),
            torque_scale=float(row[4]),
            stats=stats,
            params=params,
            conventions=conventions,
            shape=Shape(
                geometry=shapely.from_wkb(outline),
                name=part["name"],
                source=part["source"],
                units=part["units"],
                mm_per_unit=part["mm_per_unit"],
            ),
        )

    def _find_paramset(self, fingers, mu, options, want_top) -> tuple[int, int]:
        sampling = _canonical({k: options[k] for k in _SAMPLING_OPTIONS})
        search = {k: v for k, v in options.items() if k not in _SAMPLING_OPTIONS}
        rows = self._con.execute(
            "SELECT paramset_id, top, options, package_version FROM paramsets "
            "WHERE fingers = ? AND mu = ? AND method = ? AND rank_by = ? AND sampling = ? "
            "ORDER BY paramset_id",
            (fingers, mu, options["method"], options["rank_by"], sampling),
        ).fetchall()
        rest = {k: v for k, v in search.items() if k != "top"}
        matches = []
        for psid, top, opts, version in rows:
            stored = {k: v for k, v in json.loads(opts).items() if k != "top"}
            if stored == rest and top >= want_top:
                matches.append((version == __version__, top == want_top, psid, top))
        if not matches:
            known = self._con.execute(
                "SELECT fingers, mu, method, rank_by, top, sampling FROM paramsets"
            ).fetchall()
            listing = "; ".join(
                f"fingers={r[0]} mu={r[1]:g} method={r[2]} rank_by={r[3]} top={r[4]} "
                f"sampling={r[5]}"
                for r in known[:8]
            )
            raise DatabaseError(
                f"{self.path}: no parameter set fingers={fingers}, mu={mu:g} with these options "
                f"(stored: {listing or 'none'}{'; ...' if len(known) > 8 else ''})"
            )
        # Prefer this package version, then the same top, then the newest.
        best = max(matches)
        return best[2], best[3]

    def stats(self) -> dict:
        """Summarise the database.

        Returns
        -------
        dict
            ``path``, ``schema_version``, ``bytes``, ``parts``, ``results``, ``grasps``,
            ``load_failures`` (list of ``{source, error, message}``), ``plan_failures`` (list of
            ``{part, fingers, mu, error, message}``) and ``paramsets`` (one dict per parameter
            set: its parameters and ``ok``, ``failed``, ``grasps``, ``seconds``,
            ``force_closure_share``).
        """
        con = self._con
        one = lambda sql: con.execute(sql).fetchone()[0]  # noqa: E731
        paramsets = []
        for row in con.execute(
            "SELECT p.paramset_id, fingers, mu, method, rank_by, top, sampling, options, "
            "package_version, "
            "(SELECT count(*) FROM results r WHERE r.paramset_id = p.paramset_id "
            " AND status = 'ok'), "
            "(SELECT count(*) FROM results r WHERE r.paramset_id = p.paramset_id "
            " AND status = 'failed'), "
            "(SELECT coalesce(sum(n_grasps), 0) FROM results r "
            " WHERE r.paramset_id = p.paramset_id), "
            "(SELECT coalesce(sum(seconds), 0.0) FROM results r "
            " WHERE r.paramset_id = p.paramset_id), "
            "(SELECT sum(force_closure) * 1.0 / nullif(sum(candidates), 0) FROM results r "
            " WHERE r.paramset_id = p.paramset_id) "
            "FROM paramsets p ORDER BY p.paramset_id"
        ):
            paramsets.append(
                {
                    "paramset_id": row[0],
                    "fingers": row[1],
                    "mu": row[2],
                    "method": row[3],
                    "rank_by": row[4],
                    "top": row[5],
                    "sampling": json.loads(row[6]),
                    "options": json.loads(row[7]),
                    "planargrasp": row[8],
                    "ok": row[9],
                    "failed": row[10],
                    "grasps": row[11],
                    "seconds": row[12],
                    "force_closure_share": row[13],
                }
            )
        return {
            "path": str(self.path),
            "schema_version": self.schema_version,
            "bytes": self.path.stat().st_size if self.path.exists() else 0,
            "parts": one("SELECT count(*) FROM parts"),
            "results": one("SELECT count(*) FROM results WHERE status = 'ok'"),
            "grasps": one("SELECT count(*) FROM grasps"),
            "paramsets": paramsets,
            "load_failures": [
                dict(zip(("source", "error", "message"), r, strict=True))
                for r in con.execute(
                    "SELECT source, error, message FROM load_failures ORDER BY source"
                )
            ],
            "plan_failures": [
                dict(zip(("part", "key", "fingers", "mu", "error", "message"), r, strict=True))
                for r in con.execute(
                    "SELECT p.name, p.key, s.fingers, s.mu, r.error, r.message FROM results r "
                    "JOIN parts p ON p.part_id = r.part_id "
                    "JOIN paramsets s ON s.paramset_id = r.paramset_id "
                    "WHERE r.status = 'failed' ORDER BY p.name, s.paramset_id"
                )
            ],
        }

    def rows(self) -> list[dict]:
        """Return every stored grasp as a flat dict, ordered by part, parameter set and rank.

        Returns
        -------
        list of dict
            Keys: ``part``, ``part_key``, ``paramset_id``, ``fingers``, ``mu``, ``method``,
            ``rank_by``, ``top``, ``sampling`` and ``options`` (canonical JSON strings),
            ``planargrasp``, ``rank``, ``indices`` (m ints), ``points`` and ``normals``
            (m x 2 floats), ``s`` (m floats or None), ``ring`` (m ints or None),
            ``epsilon``, ``epsilon_linf``, ``min_friction``. This is the row format of every
            export.
        """
        out = []
        for r in self._con.execute(
            "SELECT p.name, p.key, s.paramset_id, s.fingers, s.mu, s.method, s.rank_by, s.top, "
            "s.sampling, s.options, s.package_version, g.rank, g.indices, g.points, g.normals, "
            "g.s, g.ring, g.epsilon, g.epsilon_linf, g.min_friction FROM grasps g "
            "JOIN parts p ON p.part_id = g.part_id "
            "JOIN paramsets s ON s.paramset_id = g.paramset_id "
            "ORDER BY p.key, s.params_key, g.rank"
        ):
            out.append(
                {
                    **dict(zip(_ROW_KEYS[:12], r[:12], strict=True)),
                    "indices": json.loads(r[12]),
                    "points": json.loads(r[13]),
                    "normals": json.loads(r[14]),
                    "s": None if r[15] is None else json.loads(r[15]),
                    "ring": None if r[16] is None else json.loads(r[16]),
                    **{name: _real(r[17 + i]) for i, name in enumerate(_MARGINS)},
                }
            )
        return out

    def export(self, path, *, format: Literal["csv", "json", "parquet"] | None = None) -> int:
        """Write every stored grasp to a file (one row per grasp, see :meth:`rows`).

        Parameters
        ----------
        path : str, os.PathLike or file object
            Output file (``"-"`` or a text stream for CSV/JSON on stdout).
        format : {"csv", "json", "parquet"}, optional
            Default from the suffix. CSV cells hold arrays as JSON; JSON writes
            ``{"schema", "planargrasp", "conventions", "parts", "grasps"}``; Parquet (needs
            pyarrow) has list columns.

        Returns
        -------
        int
            Rows written.
        """
        fmt = format or _export_format(path)
        if fmt not in ("csv", "json", "parquet"):
            raise InputError(f"format: expected 'csv', 'json' or 'parquet', got {fmt!r}")
        rows = self.rows()
        if fmt == "parquet":
            try:
                import pyarrow as pa
                import pyarrow.parquet as pq
            except ImportError:
                raise DatabaseError("parquet export needs pyarrow: pip install pyarrow") from None
            if path == "-" or not isinstance(path, str | os.PathLike):
                raise InputError("path: parquet is binary; give a file name")
            table = pa.Table.from_pylist(rows, schema=_arrow_schema(pa))
            pq.write_table(table, str(path))
            return len(rows)
        if fmt == "csv":
            buffer = io.StringIO()
            writer = csv.DictWriter(buffer, fieldnames=_ROW_KEYS, lineterminator="\n")
            writer.writeheader()
            for row in rows:
                writer.writerow(
                    {
                        k: json.dumps(v) if k in _ARRAY_KEYS and v is not None else v
                        for k, v in row.items()
                    }
                )
            text = buffer.getvalue()
        else:
            from planargrasp.plan import CONVENTIONS, _num

            parts = [
                dict(zip(("key", "name", "source", "units", "mm_per_unit", "wkt"), r, strict=True))
                for r in self._con.execute(
                    "SELECT key, name, source, units, mm_per_unit, outline FROM parts ORDER BY key"
                )
            ]
            for p in parts:
                p["wkt"] = shapely.to_wkt(shapely.from_wkb(p["wkt"]), rounding_precision=-1)
            payload = {
                "schema": EXPORT_SCHEMA,
                "planargrasp": __version__,
                "conventions": dict(CONVENTIONS),
                "parts": parts,
                "grasps": [{**r, **{k: _num(r[k]) for k in _MARGINS}} for r in rows],
            }
            text = json.dumps(payload, indent=1) + "\n"
        if path == "-":
            sys.stdout.write(text)
        elif hasattr(path, "write"):
            path.write(text)
        else:
            Path(path).write_text(text, encoding="utf-8")
        return len(rows)


_ROW_KEYS = [
    "part",
    "part_key",
    "paramset_id",
    "fingers",
    "mu",
    "method",
    "rank_by",
    "top",
    "sampling",
    "options",
    "planargrasp",
    "rank",
    "indices",
    "points",
    "normals",
    "s",
    "ring",
    "epsilon",
    "epsilon_linf",
    "min_friction",
]
_ARRAY_KEYS = {"indices", "points", "normals", "s", "ring"}
_INT_KEYS = {"paramset_id", "fingers", "top", "rank"}
_FLOAT_KEYS = {"mu", *_MARGINS}


def _real(x) -> float:
    return math.nan if x is None else float(x)


def _arrow_schema(pa):
    fields = []
    for k in _ROW_KEYS:
        if k in ("indices", "ring"):
            t = pa.list_(pa.int64())
        elif k in ("points", "normals"):
            t = pa.list_(pa.list_(pa.float64()))
        elif k == "s":
            t = pa.list_(pa.float64())
        elif k in _INT_KEYS:
            t = pa.int64()
        elif k in _FLOAT_KEYS:
            t = pa.float64()
        else:
            t = pa.string()
        fields.append(pa.field(k, t))
    return pa.schema(fields)


def _export_format(path) -> str:
    suffix = Path(str(path)).suffix.lower().lstrip(".")
    if suffix in ("csv", "json", "parquet"):
        return suffix
    raise InputError(f"format: cannot tell the format of {path!s}; give csv, json or parquet")


def read_export(path, *, format: Literal["csv", "json", "parquet"] | None = None) -> list[dict]:
    """Read the rows of a :meth:`GraspDatabase.export` file back (as :meth:`~GraspDatabase.rows`).

    Parameters
    ----------
    path : str or os.PathLike
    format : {"csv", "json", "parquet"}, optional
        Default from the suffix.

    Returns
    -------
    list of dict
    """
    fmt = format or _export_format(path)
    if fmt == "parquet":
        import pyarrow.parquet as pq

        return pq.read_table(str(path)).to_pylist()
    text = Path(path).read_text(encoding="utf-8")
    if fmt == "json":
        data = json.loads(text)
        if data.get("schema") != EXPORT_SCHEMA:
            raise InputError(f"{path}: not a planargrasp database export")
        return [{**r, **{k: float(r[k]) for k in _MARGINS}} for r in data["grasps"]]
    if fmt != "csv":
        raise InputError(f"format: expected 'csv', 'json' or 'parquet', got {fmt!r}")
    out = []
    for row in csv.DictReader(io.StringIO(text)):
        rec: dict[str, Any] = {}
        for k in _ROW_KEYS:
            v = row[k]
            if k in _ARRAY_KEYS:
                rec[k] = json.loads(v) if v != "" else None
            elif k in _INT_KEYS:
                rec[k] = int(v)
            elif k in _FLOAT_KEYS:
                rec[k] = float(v)
            else:
                rec[k] = v
        out.append(rec)
    return out


def _wal(con: sqlite3.Connection) -> None:
    # WAL with synchronous=NORMAL: a crash of the process (kill -9 included) never loses a
    # committed transaction; only an OS crash or power cut can drop the last few commits, and
    # the file stays consistent either way.
    con.execute("PRAGMA journal_mode = WAL")
    con.execute("PRAGMA synchronous = NORMAL")


class _Transaction:
    """``BEGIN IMMEDIATE`` ... ``COMMIT`` (``ROLLBACK`` on any exception, Ctrl-C included)."""

    def __init__(self, con: sqlite3.Connection):
        self.con = con

    def __enter__(self) -> sqlite3.Connection:
        self.con.execute("BEGIN IMMEDIATE")
        return self.con

    def __exit__(self, kind, exc, tb) -> None:
        if kind is None:
            self.con.execute("COMMIT")
        else:
            self.con.execute("ROLLBACK")


class _NoBar:
    def update(self, n=1):
        pass

    def set_postfix(self, **kw):
        pass

    def close(self):
        pass


def _bar(progress, total):
    if progress is False:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, unit="part", disable=None if progress is None else not progress)
