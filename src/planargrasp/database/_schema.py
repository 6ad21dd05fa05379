"""Schema and migrations of a grasp database, and opening a file (read-write or read-only).

Schema (version 3)
------------------
``parts``
    One row per distinct outline: ``key`` (the content key :attr:`Shape.key`, unique),
    ``name`` (the first name seen, by default the file's stem), ``source``, ``units``,
    ``mm_per_unit``, ``outline`` (WKB of the validated, oriented geometry), ``bucket`` (its
    canonical form's bucket, :mod:`._canonical`), and for an alias (a copy of a planned part
    moved, turned or mirrored) ``alias_of`` (the planned part) and ``transform`` (JSON
    ``{"matrix": [[a, b], [c, d]], "translation": [tx, ty], "rotation_deg", "mirror"}``: the
    planned part's points ``x`` map to ``matrix @ x + translation`` on the alias), ``loader``
    (JSON: how the first source was read, :attr:`Shape.loader`; NULL in older files).
``part_sources``
    Every (name, source) that loaded to a part, for look-ups by name.
``paramsets``
    One row per parameter set: ``params`` (the canonical JSON of a
    :class:`~planargrasp.params.PlanParams`), ``package_version``, ``conventions`` (JSON),
    ``params_key`` (a hash of the params' identity and the version, unique), and ``fingers``,
    ``mu``, ``method``, ``rank_by``, ``top`` copied out of ``params`` for queries.
``results``
    One row per planned (part, parameter set): ``status`` (``ok`` or ``failed``, with
    ``error`` and ``message``), the search statistics (``candidates``, ``force_closure``,
    ``n_grasps``, ``seconds``), ``contacts_id`` (the contact set) and ``data``: the result
    record and its grasps as packed columns in one BLOB (:mod:`._packed`).
``contact_sets``
    The plans' contact sets, float64 arrays in one compressed BLOB each, stored once per
    distinct set (``digest``): every parameter set of a part samples the same contacts.
``load_failures``
    Sources that failed to load: ``source``, ``error``, ``message``.

Version 2 (planargrasp 0.2 to 0.5) kept one JSON record per grasp in a ``grasps`` table and
the whole plan record (contacts included) per result; version 1 (planargrasp 0.1) kept the
grasp and result fields in columns of their own. Both are migrated in place by a writer, and
in a copy in memory by a reader (which never writes).
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
from collections.abc import Callable
from pathlib import Path

import shapely

from planargrasp import _records
from planargrasp._version import __version__
from planargrasp.database import _canonical, _packed
from planargrasp.errors import DatabaseError, SchemaVersionError
from planargrasp.params import PlanParams

#: Schema version this planargrasp writes and reads (``PRAGMA user_version``).
SCHEMA_VERSION = 3

#: ``PRAGMA application_id`` of planargrasp databases ("PGDB").
APPLICATION_ID = 0x50474442

_TABLES_V2 = """
CREATE TABLE parts (
    part_id     INTEGER PRIMARY KEY,
    key         TEXT NOT NULL UNIQUE,
    name        TEXT NOT NULL,
    source      TEXT,
    units       TEXT,
    mm_per_unit REAL,
    outline     BLOB NOT NULL
);
CREATE TABLE part_sources (
    part_id INTEGER NOT NULL REFERENCES parts (part_id),
    name    TEXT NOT NULL,
    source  TEXT NOT NULL DEFAULT '',
    PRIMARY KEY (part_id, name, source)
) WITHOUT ROWID;
CREATE TABLE paramsets{suffix} (
    paramset_id     INTEGER PRIMARY KEY,
    params_key      TEXT NOT NULL UNIQUE,
    params          TEXT NOT NULL,
    fingers         INTEGER NOT NULL,
    mu              REAL NOT NULL,
    method          TEXT NOT NULL,
    rank_by         TEXT NOT NULL,
    top             INTEGER NOT NULL,
    package_version TEXT NOT NULL,
    conventions     TEXT NOT NULL
);
CREATE TABLE results{suffix} (
    part_id        INTEGER NOT NULL REFERENCES parts (part_id),
    paramset_id    INTEGER NOT NULL REFERENCES paramsets (paramset_id),
    status         TEXT NOT NULL CHECK (status IN ('ok', 'failed')),
    error          TEXT,
    message        TEXT,
    n_grasps       INTEGER NOT NULL DEFAULT 0,
    candidates     INTEGER,
    force_closure  INTEGER,
    seconds        REAL,
    record         TEXT,
    created        REAL NOT NULL,
    PRIMARY KEY (part_id, paramset_id)
) WITHOUT ROWID;
CREATE TABLE grasps{suffix} (
    part_id      INTEGER NOT NULL,
    paramset_id  INTEGER NOT NULL,
    rank         INTEGER NOT NULL,
    epsilon      REAL,
    epsilon_linf REAL,
    min_friction REAL,
    record       TEXT NOT NULL,
    PRIMARY KEY (part_id, paramset_id, rank),
    FOREIGN KEY (part_id, paramset_id) REFERENCES results (part_id, paramset_id)
) WITHOUT ROWID;
CREATE TABLE load_failures (
    source  TEXT PRIMARY KEY,
    error   TEXT NOT NULL,
    message TEXT NOT NULL,
    created REAL NOT NULL
) WITHOUT ROWID;
"""

_TABLES_V3 = """
CREATE TABLE parts (
    part_id     INTEGER PRIMARY KEY,
    key         TEXT NOT NULL UNIQUE,
    name        TEXT NOT NULL,
    source      TEXT,
    units       TEXT,
    mm_per_unit REAL,
    outline     BLOB NOT NULL,
    alias_of    INTEGER REFERENCES parts (part_id),
    transform   TEXT,
    bucket      TEXT,
    loader      TEXT
);
CREATE TABLE contact_sets (
    contacts_id INTEGER PRIMARY KEY,
    digest      TEXT NOT NULL UNIQUE,
    data        BLOB NOT NULL
);
CREATE TABLE results{suffix} (
    result_id      INTEGER PRIMARY KEY,
    part_id        INTEGER NOT NULL REFERENCES parts (part_id),
    paramset_id    INTEGER NOT NULL REFERENCES paramsets (paramset_id),
    status         TEXT NOT NULL CHECK (status IN ('ok', 'failed')),
    error          TEXT,
    message        TEXT,
    n_grasps       INTEGER NOT NULL DEFAULT 0,
    candidates     INTEGER,
    force_closure  INTEGER,
    seconds        REAL,
    contacts_id    INTEGER REFERENCES contact_sets (contacts_id),
    data           BLOB,
    created        REAL NOT NULL,
    UNIQUE (part_id, paramset_id)
)
"""

_INDEXES_V3 = {
    "parts_alias": "CREATE INDEX parts_alias ON parts (alias_of)",
    "parts_bucket": "CREATE INDEX parts_bucket ON parts (bucket)",
    "results": "CREATE INDEX results_paramset ON results (paramset_id, status)",
}

_INDEXES_V2 = {
    "parts": "CREATE INDEX parts_name ON parts (name)",
    "part_sources": "CREATE INDEX part_sources_name ON part_sources (name)",
    "paramsets": "CREATE INDEX paramsets_query ON paramsets (fingers, mu, method, rank_by)",
    "results": "CREATE INDEX results_paramset ON results (paramset_id, status)",
    "grasps": "CREATE INDEX grasps_paramset_epsilon ON grasps (paramset_id, epsilon DESC)",
}


def params_key(params: PlanParams, version: str) -> str:
    """Return the unique key of a parameter set: its identity and the planargrasp version."""
    text = f"{params.identity()}\n{version}"
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _run(con: sqlite3.Connection, script: str) -> None:
    for statement in script.split(";"):
        if statement.strip():
            con.execute(statement)


def _tables(names: tuple[str, ...], suffix: str = "") -> str:
    """Return the ``CREATE TABLE`` statements of some version-2 tables, ``suffix`` added."""
    chosen = []
    for statement in _TABLES_V2.split(";"):
        words = statement.split()
        if len(words) > 2 and words[2].replace("{suffix}", "").split("(")[0] in names:
            chosen.append(statement.replace("{suffix}", suffix))
    return ";".join(chosen)


def _create_0_to_3(con: sqlite3.Connection) -> None:
    v2 = _tables(("part_sources", "paramsets", "load_failures"))
    _run(con, v2 + ";" + _TABLES_V3.replace("{suffix}", ""))
    for name in ("part_sources", "paramsets"):
        con.execute(_INDEXES_V2[name])
    con.execute(_INDEXES_V2["parts"])
    for statement in _INDEXES_V3.values():
        con.execute(statement)


def _migrate_2_to_3(con: sqlite3.Connection) -> None:
    """Version 2 to 3: grasps packed per result, contact sets shared, parts' canonical buckets."""
    for column in ("alias_of INTEGER REFERENCES parts (part_id)", "transform TEXT",
                   "bucket TEXT", "loader TEXT"):  # fmt: skip
        con.execute(f"ALTER TABLE parts ADD COLUMN {column}")
    for pid, outline in con.execute("SELECT part_id, outline FROM parts").fetchall():
        bucket = _canonical.canonical(shapely.from_wkb(outline)).bucket
        con.execute("UPDATE parts SET bucket = ? WHERE part_id = ?", (bucket, pid))
    chosen = [st for st in _TABLES_V3.split(";") if "contact_sets" in st.split("(")[0]]
    _run(con, chosen[0] + ";" + _TABLES_V3.split(";")[-1].replace("{suffix}", "_v3"))
    paramsets = {
        psid: (json.loads(params), json.loads(conventions))
        for psid, params, conventions in con.execute(
            "SELECT paramset_id, params, conventions FROM paramsets")
    }  # fmt: skip
    for row in con.execute(
        "SELECT part_id, paramset_id, status, error, message, n_grasps, candidates, "
        "force_closure, seconds, record, created FROM results ORDER BY part_id, paramset_id"
    ).fetchall():
        pid, psid = row[:2]
        cid = data = None
        if row[2] == "ok":
            record = json.loads(row[9])
            record["grasps"] = [json.loads(g[0]) for g in con.execute(
                "SELECT record FROM grasps WHERE part_id = ? AND paramset_id = ? ORDER BY rank",
                (pid, psid))]  # fmt: skip
            cid, data = _packed.store_plan(con, record, *paramsets[psid])
        con.execute(
            "INSERT INTO results_v3 (part_id, paramset_id, status, error, message, n_grasps, "
            "candidates, force_closure, seconds, contacts_id, data, created) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (*row[:9], cid, data, row[10]),
        )
    con.execute("DROP TABLE grasps")
    con.execute("DROP TABLE results")
    con.execute("ALTER TABLE results_v3 RENAME TO results")
    for statement in _INDEXES_V3.values():
        con.execute(statement)


def _migrate_1_to_2(con: sqlite3.Connection) -> None:
    """Version 1 to 2: parameter sets as PlanParams JSON, results and grasps as records."""
    _run(con, _tables(("paramsets", "results", "grasps"), suffix="_v2"))
    ids: dict[int, int] = {}  # v1 paramset id -> v2 id (two v1 sets can be one v2 set)
    meta: dict[int, tuple[dict, str, dict]] = {}
    rows = con.execute(
        "SELECT paramset_id, fingers, mu, sampling, options, package_version, conventions "
        "FROM paramsets ORDER BY paramset_id"
    ).fetchall()
    for psid, fingers, mu, sampling, options, version, conventions in rows:
        opts = {**json.loads(sampling), **json.loads(options)}
        opts["seed"] = opts.pop("rng", 0)
        opts = {k: v for k, v in opts.items() if v is not None}
        params = PlanParams(fingers=fingers, mu=mu, **opts)
        key = params_key(params, version)
        found = con.execute("SELECT paramset_id FROM paramsets_v2 WHERE params_key = ?", (key,))
        found = found.fetchone()
        if found is None:
            con.execute(
                "INSERT INTO paramsets_v2 VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (psid, key, _records.dumps(params.to_json()), params.fingers, params.mu,
                 params.method, params.rank_by, params.top, version, conventions),
            )  # fmt: skip
        ids[psid] = psid if found is None else found[0]
        meta[psid] = (params.to_json(), version, json.loads(conventions))
    for row in con.execute(
        "SELECT part_id, paramset_id, status, error, message, n_grasps, candidates, "
        "force_closure, seconds, center, torque_scale, contacts, stats, created FROM results"
    ).fetchall():
        pid, psid, status = row[:3]
        record = None
        if status == "ok":
            params, version, conventions = meta[psid]
            record = _records.dumps(
                {
                    "schema": _records.PLAN_SCHEMA,
                    "planargrasp": version,
                    "conventions": conventions,
                    "params": params,
                    "stats": json.loads(row[12]),
                    "center": json.loads(row[9]),
                    "torque_scale": row[10],
                    "contacts": json.loads(row[11]),
                }
            )
        con.execute(
            "INSERT OR IGNORE INTO results_v2 VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (pid, ids[psid], *row[2:9], record, row[13]),
        )
    for row in con.execute(
        "SELECT part_id, paramset_id, rank, indices, points, normals, s, ring, epsilon, "
        "epsilon_linf, min_friction FROM grasps"
    ).fetchall():
        pid, psid, rank = row[:3]
        margins = [_records.real(x) for x in row[8:11]]
        exact = meta[psid][0]["method"] == "exact"
        record = {
            "rank": rank,
            **{k: None if v is None else json.loads(v) for k, v in zip(
                ("indices", "points", "normals", "s", "ring"), row[3:8], strict=True)},
            "force_closure": exact or margins[0] > 0,
            **{k: _records.num(v) for k, v in zip(_records.MARGINS, margins, strict=True)},
        }  # fmt: skip
        con.execute(
            "INSERT OR IGNORE INTO grasps_v2 VALUES (?, ?, ?, ?, ?, ?, ?)",
            (pid, ids[psid], rank, *row[8:11], _records.dumps(record)),
        )
    for name in ("grasps", "results", "paramsets"):
        con.execute(f"DROP TABLE {name}")
    for name in ("paramsets", "results", "grasps"):
        con.execute(f"ALTER TABLE {name}_v2 RENAME TO {name}")
    for name in ("paramsets", "results", "grasps"):
        con.execute(_INDEXES_V2[name])
    bad = con.execute("PRAGMA foreign_key_check").fetchall()
    if bad:
        raise DatabaseError(f"migration to schema 2 left {len(bad)} dangling reference(s)")


#: ``MIGRATIONS[v]`` upgrades a database at version ``v`` to the version it returns with.
MIGRATIONS: dict[int, tuple[int, Callable[[sqlite3.Connection], None]]] = {
    0: (3, _create_0_to_3),
    1: (2, _migrate_1_to_2),
    2: (3, _migrate_2_to_3),
}


def _wal(con: sqlite3.Connection) -> None:
    # WAL with synchronous=NORMAL: a crash of the process (kill -9 included) never loses a
    # committed transaction; only an OS crash or power cut can drop the last few commits, and
    # the file stays consistent either way.
    con.execute("PRAGMA journal_mode = WAL")
    con.execute("PRAGMA synchronous = NORMAL")


def release(con: sqlite3.Connection) -> None:
    """Leave a writer's file in rollback-journal mode when it is the last one open.

    A reader of a WAL file keeps a shared-memory index and an empty log next to it (SQLite's
    read-only connections cannot remove them), so a read-only command would leave two files
    behind. Switching back to ``journal_mode = DELETE`` checkpoints the log and removes both;
    it needs the file to itself, so while another connection is open it fails at once (no
    wait) and the file stays in WAL, as it must. The next writer switches to WAL again.
    """
    try:
        con.execute("PRAGMA busy_timeout = 0")
        con.execute("PRAGMA journal_mode = DELETE")
    except (sqlite3.OperationalError, sqlite3.ProgrammingError):
        pass  # another connection holds the file (it stays in WAL), or this one is closed


def _versions(con):
    return (
        con.execute("PRAGMA user_version").fetchone()[0],
        con.execute("PRAGMA application_id").fetchone()[0],
    )


def _upgrade(con: sqlite3.Connection, path: Path) -> None:
    """Bring the schema to :data:`SCHEMA_VERSION` in one transaction (foreign keys off)."""
    con.execute("PRAGMA foreign_keys = OFF")  # no effect inside a transaction: set it first
    con.execute("BEGIN IMMEDIATE")
    try:
        version, app = _versions(con)  # re-read under the lock
        tables = con.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]
        if (version == 0 and tables) or (version and app != APPLICATION_ID):
            raise DatabaseError(f"{path}: an SQLite file, but not a planargrasp database")
        while version < SCHEMA_VERSION:
            if version not in MIGRATIONS:
                raise SchemaVersionError(
                    f"{path}: schema version {version}, and planargrasp {__version__} "
                    f"(schema version {SCHEMA_VERSION}) has no migration from it"
                )
            target, step = MIGRATIONS[version]
            step(con)
            version = target
            con.execute(f"PRAGMA user_version = {version}")
        con.execute(f"PRAGMA application_id = {APPLICATION_ID}")
        con.execute("COMMIT")
    except BaseException:
        con.execute("ROLLBACK")
        raise
    finally:
        con.execute("PRAGMA foreign_keys = ON")


def _writable(con: sqlite3.Connection, path: Path) -> None:
    """Refuse to write into a file SQLite finds damaged (a write could only make it worse)."""
    check = con.execute("PRAGMA quick_check").fetchone()[0]
    if check != "ok":
        raise DatabaseError(
            f"{path}: the database is damaged ({check}); planargrasp does not write into it: "
            "build into a new file (the read-only commands may still read what is intact)"
        )


def connect(path: Path, *, create: bool, readonly: bool, timeout: float) -> sqlite3.Connection:
    """Open a grasp database at :data:`SCHEMA_VERSION`.

    A writer (``readonly=False``) creates the file if ``create``, migrates an older schema in
    place in one transaction and switches to WAL. A reader opens the file read-only (SQLite
    ``mode=ro``) and never writes: an older schema is copied into memory and migrated there.

    Raises
    ------
    DatabaseError
        Missing file (reader, or ``create=False``), not SQLite, not a planargrasp database.
    SchemaVersionError
        A newer schema than this planargrasp reads, or one it cannot migrate.
    """
    if (readonly or not create) and not path.is_file():
        raise DatabaseError(f"{path}: no such database")
    try:
        if readonly:
            con = sqlite3.connect(
                f"{path.resolve().as_uri()}?mode=ro", uri=True, timeout=timeout,
                isolation_level=None,
            )  # fmt: skip
        else:
            con = sqlite3.connect(path, timeout=timeout, isolation_level=None)
        con.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
        con.execute("PRAGMA foreign_keys = ON")
        version, app = _versions(con)
        if version > SCHEMA_VERSION:
            raise SchemaVersionError(
                f"{path}: schema version {version}, but planargrasp {__version__} reads "
                f"schema version {SCHEMA_VERSION}: upgrade planargrasp to open it"
            )
        if version == SCHEMA_VERSION and app == APPLICATION_ID:
            if not readonly:
                _writable(con, path)
                _wal(con)
            return con
        if readonly:
            if version == 0 or app != APPLICATION_ID:
                raise DatabaseError(f"{path}: an SQLite file, but not a planargrasp database")
            memory = sqlite3.connect(":memory:", isolation_level=None)
            con.backup(memory)
            con.close()
            _upgrade(memory, path)
            return memory
        if version:
            _writable(con, path)
        _upgrade(con, path)
        _wal(con)
        return con
    except sqlite3.DatabaseError as exc:
        raise DatabaseError(
            f"{path}: not a usable SQLite database, or a damaged one ({exc}); check it with "
            "PRAGMA integrity_check"
        ) from None
