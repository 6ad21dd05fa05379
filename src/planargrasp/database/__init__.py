"""The database stage: offline grasp databases for catalogues of parts, stored in SQLite.

One file, WAL mode, a versioned schema (``PRAGMA user_version``, see
:mod:`planargrasp.database._schema`). A build plans every (part, parameter set) combination
on a process pool or a Dask cluster; workers compute and return plan records, only the driver
writes, and every result goes in one transaction, so a crash at any moment leaves only whole
results and running the build again does only the missing work. Queries give back the same
:class:`~planargrasp.Plan` (same record, field by field) as :func:`planargrasp.plan` with the
same parameters.

The package, one module per concern: ``_schema`` (tables, migrations, opening a file),
``_store`` (transactions and writes), ``_build`` (the parameter grid, workers, executors),
``_query`` (parts, parameter sets, stored plans, summaries), ``_export`` (CSV, JSON,
Parquet) and ``_shards`` (a build's results as Parquet shards in a folder, merged into the
database later, or read as they are). :class:`GraspDatabase` is the one public entry to them.
"""

from __future__ import annotations

import functools
import json
import sqlite3
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from planargrasp import _checks as checks
from planargrasp.database import _build, _diff, _export, _packed, _query, _schema, _shards
from planargrasp.database._build import BuildSummary
from planargrasp.database._export import EXPORT_SCHEMA, read_export
from planargrasp.database._schema import APPLICATION_ID, SCHEMA_VERSION
from planargrasp.errors import (
    BuildError,
    DatabaseError,
    InputError,
    PlanarGraspError,
    SchemaVersionError,
)
from planargrasp.params import PlanParams
from planargrasp.results import Plan

__all__ = [
    "APPLICATION_ID",
    "EXPORT_SCHEMA",
    "SCHEMA_VERSION",
    "BuildError",
    "BuildSummary",
    "DatabaseError",
    "GraspDatabase",
    "SchemaVersionError",
    "read_export",
]


def _guarded(method):
    """Turn what SQLite reports after opening into a DatabaseError that says what it is.

    Only SQLite's own corruption reports ("malformed", "not a database") are called damage; a
    query SQLite refuses (a table or column missing: not the layout planargrasp wrote) and a
    stored record that is not JSON are named as such. Any other exception is a bug (ours or
    the caller's) and propagates as itself.
    """

    @functools.wraps(method)
    def call(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except PlanarGraspError:
            raise
        except sqlite3.DatabaseError as exc:
            text = str(exc)
            if "malformed" in text or "not a database" in text:
                raise DatabaseError(
                    f"{self.path}: the database is damaged ({text}); check it with PRAGMA "
                    f"integrity_check (`sqlite3 {self.path} 'PRAGMA integrity_check'`) or "
                    "build it again"
                ) from None
            raise DatabaseError(
                f"{self.path}: SQLite refused the query ({type(exc).__name__}: {text}); the "
                "file is not laid out as planargrasp writes it (changed by another program?) "
                "or is in use; build it again into a new file if it persists"
            ) from None
        except (json.JSONDecodeError, _packed.PackedError) as exc:
            what = "is not valid JSON" if isinstance(exc, json.JSONDecodeError) else "is damaged"
            raise DatabaseError(
                f"{self.path}: a stored record {what} ({exc}); it was changed outside "
                "planargrasp: build the database again"
            ) from None

    return call


class GraspDatabase:
    """An offline grasp database in one SQLite file.

    Parameters
    ----------
    path : str or os.PathLike
        The database file, or (``readonly`` only) a shard folder a ``build(shards=...)``
        wrote: it is read as the database it merges into (in memory, see :meth:`merge`).
    create : bool, default True
        Create the file (and its schema) when it does not exist, at the first :meth:`build`
        (a query on a missing file is an error and creates nothing); with ``False`` a missing
        file is a :class:`DatabaseError` at once.
    readonly : bool, default False
        Open for queries only: the file is opened read-only and never written (a database of
        an older schema is migrated in a copy in memory). Writers migrate it in place.
    timeout : float, default 60
        Seconds to wait for another writer's lock (SQLite busy timeout).

    Raises
    ------
    DatabaseError
        The file is missing (``create=False`` or ``readonly``), not a planargrasp database, or
        cannot be opened.
    SchemaVersionError
        Its schema version is newer than this planargrasp reads.

    Examples
    --------
    >>> import planargrasp as pg, tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> part = pg.load([(0, 0), (10, 0), (10, 10), (0, 10)], name="square")
    >>> with GraspDatabase(folder / "grasps.sqlite") as db:
    ...     print(db.build([part], fingers=(2, 3), mu=0.5, count=8, workers=1, progress=False))
    ...     best = db.top("square", fingers=2, mu=0.5)
    ... # doctest: +ELLIPSIS
    inputs 1, parameter sets 2, planned 1 of 1 (0 aliases), results 2 new + 0 already stored, ...
    >>> best.grasps.indices[0].tolist(), best.params.count
    ([0, 5], 8)
    """

    def __init__(self, path, *, create: bool = True, readonly: bool = False, timeout=60.0):
        self.path = Path(path)
        self.readonly = bool(readonly)
        self._timeout = timeout
        self._conn = None
        if self.path.is_dir():
            if not readonly:
                raise DatabaseError(
                    f"{self.path}: a folder (shards of a build?); a shard folder is opened "
                    f"read-only, or merged into a database: planargrasp db merge DB {self.path}"
                )
            self._conn = _shards.open_folder(self.path)
        elif readonly or not create or self.path.exists():
            self._conn = _schema.connect(
                self.path, create=create, readonly=readonly, timeout=timeout
            )
        # else: the file is created by the first build, so that a query never creates one

    @property
    def _con(self):
        if self._conn is None:
            raise DatabaseError(f"{self.path}: no such database (a build creates it)")
        return self._conn

    def close(self) -> None:
        """Close the connection (a writer leaves no log next to the file, see ``release``)."""
        if self._conn is not None:
            if not self.readonly:
                _schema.release(self._conn)
            self._conn.close()

    def __enter__(self) -> GraspDatabase:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def schema_version(self) -> int:
        """int : ``PRAGMA user_version`` of the database (after any migration)."""
        return self._con.execute("PRAGMA user_version").fetchone()[0]

    def integrity_check(self) -> str:
        """Return SQLite's ``PRAGMA integrity_check`` verdict (``"ok"`` when sound)."""
        return "; ".join(r[0] for r in self._con.execute("PRAGMA integrity_check"))

    # -- building ----------------------------------------------------------------------------

    @_guarded
    def build(
        self,
        sources: Iterable,
        params: PlanParams | None = None,
        *,
        fingers: int | Sequence[int] | None = None,
        mu: float | Sequence[float] | None = None,
        workers: int | None = None,
        scheduler=None,
        progress: bool | None = None,
        retry_failed: bool = False,
        load_options: dict | None = None,
        chunk: int = 65536,
        aliases: bool = True,
        mirror_equal: bool = False,
        shards=None,
        shard_size: int | None = None,
        **options: Any,
    ) -> BuildSummary:
        """Plan every (part, fingers, mu) combination and store the top grasps.

        Parameters
        ----------
        sources : iterable of str, os.PathLike or Shape
            Part outlines: files (read with :func:`planargrasp.load` and ``load_options``) or
            loaded shapes. A part's name is its shape's name (by default the file's stem).
        params : PlanParams, optional
            The other search options (default: :class:`PlanParams`' defaults); ``options``
            change them.
        fingers : int or sequence of int, optional
            Grid of finger counts m (default ``params.fingers``).
        mu : float or sequence of float, optional
            Grid of friction coefficients (default ``params.mu``).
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
        chunk : int, default 65536
            Contact sets per block in each search (memory, not results).
        aliases : bool, default True
            Plan each distinct part once: a new part equal in canonical form to a stored
            planned part (moved, turned) is stored as its alias, and its grasps are that
            part's mapped by the transform (see :mod:`planargrasp.database._canonical`).
            ``False`` plans every part.
        mirror_equal : bool, default False
            Mirror images are equal too (aliases with a reflection).
        shards : str or os.PathLike, optional
            A folder (created if missing): the parts and parameter sets go into this
            database, the results into Parquet shard files in the folder, written by the
            workers themselves (a Dask cluster's workers need the folder on a shared file
            system), and its ``manifest.json``. What the folder holds is not planned again.
            :meth:`merge` brings the results into a database; the read-only queries read the
            folder as it is too. Needs pyarrow.
        shard_size : int, optional
            Tasks (part, parameter set) per shard (default 8): what a killed worker loses.
        **options
            Fields of :class:`PlanParams` (``count``, ``spacing``, ``top``, ``rank_by``,
            ``method``, ...), except ``center`` and ``torque_scale``, which are each part's.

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
        self._writable()
        if fingers is not None and "fingers" not in options:
            # the base takes the grid's first finger count (a parallel jaw needs 2)
            options = {**options, "fingers": _build.grid_values(fingers, "fingers")[0]}
        base = _build.database_params(params, options)
        if self._conn is None:
            self._conn = _schema.connect(
                self.path, create=True, readonly=False, timeout=self._timeout
            )

        paramsets = _build.paramset_grid(
            base,
            base.fingers if fingers is None else fingers,
            base.mu if mu is None else mu,
        )
        chunk = checks.integer("chunk", chunk)
        for name, value in (("aliases", aliases), ("mirror_equal", mirror_equal)):
            if not isinstance(value, bool):
                raise InputError(f"{name}: expected True or False, got {value!r}")
        if mirror_equal and not aliases:
            raise InputError("mirror_equal: applies to aliases, and aliases is False")
        if shards is None:
            if shard_size is not None:
                raise InputError("shard_size: applies to shards, and shards is None")
            return self._build(sources, paramsets, workers, scheduler, progress, retry_failed,
                               load_options, chunk, aliases, mirror_equal, None)  # fmt: skip
        size = _shards.SHARD_SIZE if shard_size is None else shard_size
        with _shards.ShardFolder(shards, checks.integer("shard_size", size)) as folder:
            return self._build(sources, paramsets, workers, scheduler, progress, retry_failed,
                               load_options, chunk, aliases, mirror_equal, folder)  # fmt: skip

    def _build(self, sources, paramsets, workers, scheduler, progress, retry_failed,
               load_options, chunk, aliases, mirror_equal, folder) -> BuildSummary:  # fmt: skip
        return _build.build(
            self._con,
            sources,
            paramsets,
            workers=workers,
            scheduler=scheduler,
            progress=progress,
            retry_failed=retry_failed,
            load_options=checks.load_options(load_options),
            chunk=chunk,
            aliases=aliases,
            mirror_equal=mirror_equal,
            shards=folder,
        )

    @_guarded
    def merge(self, folder) -> dict:
        """Bring a shard folder (``build(shards=...)``) into this database.

        Parts and parameter sets the database lacks are added (parts by content key,
        parameter sets by key: their row ids here are this database's), then every result of
        every shard the manifest lists, each shard in one transaction. Idempotent: a result
        held already is kept (a failed one is replaced by a success). Every shard's sha256 is
        checked before the first is read: a damaged or missing shard merges nothing.

        Parameters
        ----------
        folder : str or os.PathLike
            The shard folder.

        Returns
        -------
        dict
            ``shards``, ``parts``, ``paramsets`` (in the folder), ``results`` (new here) and
            ``already`` (held already).

        Raises
        ------
        DatabaseError
            Not a shard folder, a damaged or missing shard, or a parameter set whose params or
            conventions here are not the folder's under the same key.
        """
        self._writable()
        folder = Path(folder)
        if not folder.is_dir():
            raise DatabaseError(f"{folder}: no such shard folder")
        if self._conn is None:
            _shards.read_manifest(folder)  # a clear error before a database is made
            self._conn = _schema.connect(
                self.path, create=True, readonly=False, timeout=self._timeout
            )
        return _shards.merge(self._con, folder)

    def _writable(self) -> None:
        if self.readonly:
            raise DatabaseError(f"{self.path}: opened read-only")

    # -- queries -----------------------------------------------------------------------------

    @_guarded
    def part(self, shape, *, load_options: dict | None = None) -> dict:
        """Find a stored part.

        Parameters
        ----------
        shape : str, os.PathLike or Shape
            A part's name (or the name of any source that loaded to it), its key (or a prefix
            of at least 6 characters), a file (loaded with ``load_options``, then found by
            content key) or a Shape.

        Returns
        -------
        dict
            ``part_id``, ``key``, ``name``, ``source``, ``units``, ``mm_per_unit``, and
            ``alias_of`` (the planned part's id, None for a planned part) and ``transform``
            (an alias's, as a dict: ``matrix``, ``translation``, ``rotation_deg``,
            ``mirror``; None for a planned part).
        """
        return _query.find_part(self._con, self.path, shape, checks.load_options(load_options))

    @_guarded
    def top(
        self,
        shape,
        params: PlanParams | None = None,
        *,
        limit: int | None = None,
        load_options: dict | None = None,
        mu_at_most: float | None = None,
        **options: Any,
    ) -> Plan:
        """Return the stored plan of a part: the same record, grasps in the same order, as ``plan``.

        Parameters
        ----------
        shape : str, os.PathLike or Shape
            The part (see :meth:`part`).
        params : PlanParams, optional
            The parameter set, every option given. Without it, ``options`` name the ones
            that matter; the others match any stored value (an error names the options
            that tell several matching sets apart).
        limit : int, optional
            Return only the first ``limit`` grasps.
        load_options : dict, optional
            For ``shape`` given as a file: how to load it.
        mu_at_most : float, optional
            Instead of ``mu``: the stored set with the largest mu not above this (its grasps
            are force-closure at every larger mu, so at this one too).
        **options
            Fields of :class:`PlanParams`. ``top`` is a lower bound here: a parameter set
            built with a larger ``top`` answers a query for fewer; without ``top`` the stored
            top grasps all come back.

        Returns
        -------
        Plan
            Contacts, grasps (best first), stats, params and conventions as stored, and the
            stored part as its shape: ``plan(...).to_json()`` and ``db.top(...).to_json()``
            are equal but for the timing in ``stats``.

        Raises
        ------
        DatabaseError
            No such part, no matching or several ambiguous parameter sets (the message says
            which options tell them apart), or the result is missing or failed.
        """
        if limit is not None:
            limit = checks.integer("limit", limit)
        query = _build.database_params(params, options)
        given = set(PlanParams.database_fields()) if params is not None else set(options)
        if mu_at_most is not None:
            if "mu" in options:
                raise InputError("mu, mu_at_most: give one")
            mu_at_most = PlanParams(mu=mu_at_most).mu  # checked like a friction coefficient
            given.discard("mu")
        part = self.part(shape, load_options=load_options)
        psid, stored = _query.find_paramset(self._con, self.path, query, given, mu_at_most)
        want_top = query.top if "top" in given else stored.top
        return _query.stored_plan(self._con, self.path, part, psid, stored, want_top, limit)

    @_guarded
    def results(
        self,
        *,
        shapes: Sequence | None = None,
        fingers: int | None = None,
        mu: float | None = None,
        paramset_id: int | None = None,
    ) -> list[tuple[dict, int, PlanParams]]:
        """Return every stored plan that succeeded (or those selected), without its grasps.

        Parameters
        ----------
        shapes : sequence, optional
            Only these parts (each as :meth:`part` finds it: a name, a key, a file).
        fingers : int, optional
            Only the parameter sets of this finger count.
        mu : float, optional
            Only the parameter sets of this friction coefficient.
        paramset_id : int, optional
            Only this parameter set (its id in :meth:`stats`).

        Returns
        -------
        list of (dict, int, PlanParams)
            ``(part, paramset_id, params)`` ordered by part name, key and parameter set:
            the part as :meth:`part` gives it, the parameter set's id and its parameters.
            :meth:`stored` gives each one's plan.
        """
        keep = self._selection(shapes, fingers, mu, paramset_id)
        return [r for r in _query.stored_results(self._con) if keep(r[0]["key"], r[1], r[2])]

    def _selection(self, shapes, fingers, mu, paramset_id):
        """Return ``keep(part_key, paramset_id, params) -> bool``, every selector checked."""
        keys = None
        if shapes is not None:
            if isinstance(shapes, str) or not isinstance(shapes, Sequence):
                raise InputError(f"shapes: expected a list of parts, got {shapes!r}")
            keys = {self.part(s)["key"] for s in shapes}
        if fingers is not None:
            fingers = checks.integer("fingers", fingers, low=1)
        if mu is not None:
            mu = checks.friction("mu", mu)
        if paramset_id is not None:
            paramset_id = checks.integer("paramset_id", paramset_id, low=0)
        sets = _query.summary(self._con, self.path, self.schema_version)["paramsets"]
        for name, value in (("paramset_id", paramset_id), ("fingers", fingers), ("mu", mu)):
            if value is not None and not any(p[name] == value for p in sets):
                stored = ", ".join(sorted({f"{p[name]:g}" for p in sets})) or "none"
                raise InputError(
                    f"{name}: {self.path} has no parameter set with {name} "
                    f"{value:g} (stored: {stored}; see `planargrasp db stats`)"
                )

        def keep(key, psid, params):
            return ((keys is None or key in keys) and (fingers is None or params.fingers == fingers)
                    and (mu is None or params.mu == mu)
                    and (paramset_id is None or psid == paramset_id))  # fmt: skip

        return keep

    @_guarded
    def stored(self, part: dict, paramset_id: int) -> Plan:
        """Return one stored plan (every stored grasp) of a :meth:`results` entry.

        Parameters
        ----------
        part : dict
            The part, as :meth:`results` or :meth:`part` give it.
        paramset_id : int
            The parameter set's id.

        Returns
        -------
        Plan
            As :meth:`top` returns it for that part and parameter set.
        """
        row = self._con.execute(
            "SELECT params FROM paramsets WHERE paramset_id = ?", (int(paramset_id),)
        ).fetchone()
        if row is None:
            raise DatabaseError(f"{self.path}: no parameter set {paramset_id}")
        params = PlanParams.from_json(row[0])
        return _query.stored_plan(self._con, self.path, part, paramset_id, params, params.top,
                                  None)  # fmt: skip

    @_guarded
    def parts(self) -> list[dict]:
        """Return every stored part.

        Returns
        -------
        list of dict
            ``name``, ``key``, ``source`` (the first), ``sources`` (every file that loaded to
            it), ``units``, ``area``, ``results`` (ok), ``failed``, ``grasps``, and
            ``alias_of`` (the planned part's name, None for a planned part) and
            ``transform`` (an alias's: ``matrix``, ``translation``, ``rotation_deg``,
            ``mirror``). An alias's results and grasps are its planned part's.
        """
        return _query.parts(self._con)

    @_guarded
    def stats(self) -> dict:
        """Summarise the database.

        Returns
        -------
        dict
            ``path``, ``schema_version``, ``bytes``, ``parts``, ``aliases`` (of those parts),
            ``results`` (planned), ``grasps`` (stored),
            ``load_failures`` (list of ``{source, error, message}``), ``plan_failures`` (list of
            ``{part, key, params, fingers, mu, error, message, paramset_id}``) and
            ``paramsets`` (one dict per parameter set: ``fingers``, ``mu``, ``method``,
            ``rank_by``, ``top``, ``params`` (every option), ``options`` (the non-default
            ones, as text), and ``ok``, ``failed``, ``grasps``, ``seconds``,
            ``force_closure_share``).
        """
        return _query.summary(self._con, self.path, self.schema_version)

    @_guarded
    def rows(self) -> list[dict]:
        """Return every stored grasp as a flat dict, ordered by part, parameter set and rank.

        Returns
        -------
        list of dict
            The keys of :data:`planargrasp._records.EXPORT_KEYS`: ``part``, ``part_key``,
            ``paramset_id``, ``params_key``, ``params`` (a dict of every option),
            ``planargrasp``, ``rank``, ``indices`` (m ints), ``points`` and ``normals``
            (m x 2 floats), ``s`` (m floats or None), ``ring`` (m ints or None),
            ``force_closure``, ``epsilon``, ``epsilon_linf``, ``min_friction``. This is the
            row format of every export.
        """
        return _query.grasp_rows(self._con)

    @_guarded
    def diff(self, other: GraspDatabase, *, rtol: float = 1e-9) -> list[dict]:
        """List the parts and parameter sets whose stored top grasps differ from ``other``'s.

        Parameters
        ----------
        other : GraspDatabase
            The database to compare with (e.g. built by another planargrasp version).
        rtol : float, default 1e-9
            Relative tolerance of points, normals and margins; contact indices and verdicts
            must be equal.

        Returns
        -------
        list of dict
            One per differing (part, parameter set): ``part``, ``key``, ``params``,
            ``fingers``, ``mu``, ``status`` (``"differ"``, ``"only in A"`` for this one,
            ``"only in B"`` for ``other``) and ``detail`` (the first difference). Parts are
            matched by content, parameter sets by every option.
        """
        if not isinstance(other, GraspDatabase):
            raise InputError(f"other: expected a GraspDatabase, got {type(other).__name__}")
        rtol = float(rtol)
        if not rtol >= 0:
            raise InputError(f"rtol: expected a number >= 0, got {rtol}")
        return _diff.diff(self, other, rtol=rtol)

    @_guarded
    def export(
        self,
        path,
        *,
        format: _export.Format | None = None,
        shapes: Sequence | None = None,
        fingers: int | None = None,
        mu: float | None = None,
        paramset_id: int | None = None,
    ) -> int:
        """Write every stored grasp (or those selected) to a file, one row per grasp.

        Parameters
        ----------
        path : str, os.PathLike or file object
            Output file (``"-"`` or a text stream for CSV/JSON on stdout).
        format : {"csv", "json", "parquet"}, optional
            Default from the suffix. CSV cells hold arrays and the params as JSON; JSON writes
            ``{"schema", "planargrasp", "conventions", "parts", "grasps"}``; Parquet (needs
            pyarrow) has list columns and the params as JSON text.
        shapes, fingers, mu, paramset_id : optional
            Only the grasps of these parts and parameter sets (see :meth:`results`).

        Returns
        -------
        int
            Rows written.
        """
        fmt = format or _export.export_format(path)
        keep = self._selection(shapes, fingers, mu, paramset_id)
        rows = [
            r
            for r in self.rows()
            if keep(r["part_key"], r["paramset_id"], PlanParams.from_json(r["params"]))
        ]
        kept = {r["part_key"] for r in rows}
        parts = [p for p in _query.part_records(self._con) if p["key"] in kept]
        parts = parts if fmt == "json" else []
        return _export.write(rows, parts, path, fmt)
