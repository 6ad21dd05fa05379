"""Shards: a build's results as Parquet files in a folder, merged into the SQLite index later.

``db build DB SHAPES... --shards DIR`` registers the parts and parameter sets in ``DB`` (the
index) as any build does, but its workers write the results into ``DIR`` instead of sending
them to the driver: each worker plans a small batch of (part, parameter set) tasks and writes
them as one Parquet file ``DIR/shard-<id>.parquet`` (to a temporary name in ``DIR``, then
``os.replace``), and returns only the shard's name, checksum and counts. The driver then adds
the shard to ``DIR/manifest.json`` (rewritten atomically the same way). A shard file not in
the manifest (its worker or the driver was killed before it landed) is not a result: the same
command plans its tasks again, so a killed worker loses at most its current shard.

A shard holds, per task, what :func:`._store.store_result` would store: the part's content key
and the parameter set's key (not the index's row ids, so that a folder merges into any
database), the status (a failure is a row too, with its error and message), the search's
counts and the packed result (:func:`._packed.pack_plan`: the same bytes the index stores).
``DIR/parts-<id>.parquet`` holds the parts (outline, units, aliases by key, every source).

``manifest.json`` holds the shard format, the planargrasp version and schema, the conventions,
the parameter sets (every option, with their keys), the parts' units, the load failures, the
parts file and every landed shard with its row count and sha256 checksum. A build checks every
listed shard's checksum before it skips its tasks (a damaged or missing shard is planned
again, with a warning); :func:`merge` checks them before it reads any (and refuses a damaged
one); reading a folder (:func:`open_folder`) merges it into a database in memory, so every
query answers from a folder exactly as from the index it merges into.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import socket
import time
import uuid
import warnings
from pathlib import Path

from planargrasp import _records
from planargrasp._version import __version__
from planargrasp.database import _packed, _schema
from planargrasp.database._build import WorkerDied, plan_task
from planargrasp.database._schema import SCHEMA_VERSION, params_key
from planargrasp.database._store import Transaction
from planargrasp.errors import DatabaseError, InputError, PlanarGraspWarning
from planargrasp.params import PlanParams

#: The shard folder's format (``manifest.json``'s ``format``, ``version``).
FORMAT = ("planargrasp-shards", 1)

MANIFEST = "manifest.json"

#: Tasks per shard unless told (``--shard-size``): what a killed worker can lose.
SHARD_SIZE = 8

_OURS = re.compile(r"^(shard|parts)-[0-9a-f]{16}\.parquet$")
_RESULT_COLUMNS = ("part_key", "params_key", "status", "error", "message", "n_grasps",
                   "candidates", "force_closure", "seconds", "contacts_digest", "contacts",
                   "data")  # fmt: skip
_PART_COLUMNS = ("key", "name", "source", "units", "mm_per_unit", "outline", "alias_of",
                 "transform", "bucket", "loader", "sources")  # fmt: skip


def _arrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise DatabaseError(
            "shards need pyarrow: pip install 'planargrasp[parquet]' (or 'pyarrow')"
        ) from None
    return pa, pq


def _schema_of(columns):
    pa, _ = _arrow()
    kinds = {"n_grasps": pa.int64(), "candidates": pa.int64(), "force_closure": pa.int64(),
             "seconds": pa.float64(), "mm_per_unit": pa.float64(), "contacts": pa.binary(),
             "data": pa.binary(), "outline": pa.binary()}  # fmt: skip
    meta = {"format": f"{FORMAT[0]} {FORMAT[1]}", "planargrasp": __version__}
    return pa.schema([(c, kinds.get(c, pa.string())) for c in columns], metadata=meta)


def _parquet_bytes(rows: list[dict], columns) -> bytes:
    pa, pq = _arrow()
    sink = pa.BufferOutputStream()
    pq.write_table(pa.Table.from_pylist(rows, schema=_schema_of(columns)), sink)
    return sink.getvalue().to_pybytes()


def _parquet_rows(data: bytes, columns=None) -> list[dict]:
    pa, pq = _arrow()
    return pq.read_table(pa.BufferReader(data), columns=columns).to_pylist()


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all: a temporary file, fsync, ``os.replace``."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    if hasattr(os, "O_DIRECTORY"):  # the rename itself survives a crash of the machine
        fd = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


# --------------------------------------------------------------------------------------------
# The work done in workers (importable, picklable)
# --------------------------------------------------------------------------------------------


def shard_task(job: dict) -> dict:
    """Plan a batch of tasks and write them as one shard (runs in a worker); return its entry.

    ``job`` holds the folder (``dir``, a path the worker sees: a shared file system for a Dask
    cluster), the shard's name and the tasks (:func:`._build._missing`'s, with the keys).
    """
    return write_shard(job, [_row(task, plan_task(task)) for task in job["tasks"]])


def _row(task: dict, result: dict) -> dict:
    """One shard row: what :func:`._store.store_result` would store of ``result``."""
    row = dict.fromkeys(_RESULT_COLUMNS)
    row.update(part_key=task["part_key"], params_key=task["params_key"], n_grasps=0)
    if not result["ok"]:
        row.update(status="failed", error=result["error"], message=result["message"])
        return row
    row.update(status="ok", **{k: result[k] for k in _PACKED})
    return row


#: The fields of a planned result that a shard row holds as they are (``plan_task`` packed).
_PACKED = ("n_grasps", "candidates", "force_closure", "seconds", "contacts_digest", "contacts",
           "data")  # fmt: skip


def write_shard(job: dict, rows: list[dict]) -> dict:
    """Write ``rows`` as the job's shard file (atomically); return its manifest entry."""
    data = _parquet_bytes(rows, _RESULT_COLUMNS)
    write_atomic(Path(job["dir"]) / f"{job['shard']}.parquet", data)
    return {
        "shard": job["shard"],
        "rows": len(rows),
        "sha256": hashlib.sha256(data).hexdigest(),
        "bytes": len(data),
        "grasps": sum(r["n_grasps"] for r in rows),
        "failed": sum(r["status"] == "failed" for r in rows),
        "writer": f"{socket.gethostname()}:{os.getpid()}",
        "tasks": [[r["status"], r["n_grasps"]] for r in rows],
    }


# --------------------------------------------------------------------------------------------
# The manifest
# --------------------------------------------------------------------------------------------


def _new_manifest() -> dict:
    return {
        "format": FORMAT[0],
        "version": FORMAT[1],
        "planargrasp": __version__,
        "schema": SCHEMA_VERSION,
        "conventions": json.loads(_records.dumps(_records.CONVENTIONS)),
        "paramsets": [],
        "units": [],
        "parts": None,
        "load_failures": [],
        "shards": {},
    }


def read_manifest(path: Path) -> dict:
    """Return a shard folder's manifest, its format checked (a DatabaseError names the file)."""
    file = path / MANIFEST
    if not file.is_file():
        raise DatabaseError(f"{path}: not a shard folder (no {MANIFEST})")
    try:
        manifest = json.loads(file.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DatabaseError(f"{file}: not valid JSON ({exc})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT[0]:
        raise DatabaseError(f"{file}: not a planargrasp shard manifest")
    if manifest.get("version") != FORMAT[1] or manifest.get("schema") != SCHEMA_VERSION:
        raise DatabaseError(
            f"{file}: shard format {manifest.get('version')} (schema {manifest.get('schema')}), "
            f"but planargrasp {__version__} reads format {FORMAT[1]} (schema {SCHEMA_VERSION})"
        )
    return manifest


def _verified(path: Path, entry: dict) -> bytes | None:
    """Return the file's bytes if it is there and its sha256 is the manifest's, else None."""
    file = path / f"{entry['name']}.parquet"
    try:
        data = file.read_bytes()
    except OSError:
        return None
    return data if hashlib.sha256(data).hexdigest() == entry["sha256"] else None


# --------------------------------------------------------------------------------------------
# The driver's side of a sharded build
# --------------------------------------------------------------------------------------------


class ShardFolder:
    """The shard folder of one build: its lock, manifest, landed shards (used by ``_build``).

    Parameters
    ----------
    path : os.PathLike
        The folder (created if missing).
    size : int
        Tasks per shard.
    """

    def __init__(self, path, size: int):
        self.path = Path(path)
        self.size = size
        self.written = 0
        self.write_seconds = 0.0
        self._lock = None
        self.manifest: dict = {}
        self._done: dict[tuple[str, str], str] = {}

    def __enter__(self) -> ShardFolder:
        _arrow()
        if self.path.exists() and not self.path.is_dir():
            raise InputError(f"shards {self.path}: a file, not a folder")
        self.path.mkdir(parents=True, exist_ok=True)
        self._lock = _lock(self.path)
        try:
            self._open()
        except BaseException:
            self.__exit__()
            raise
        return self

    def _open(self) -> None:
        manifest = (read_manifest(self.path) if (self.path / MANIFEST).exists()
                    else _new_manifest())  # fmt: skip
        if manifest["planargrasp"] != __version__ or manifest["conventions"] != json.loads(
            _records.dumps(_records.CONVENTIONS)
        ):
            raise DatabaseError(
                f"{self.path}: shards of planargrasp {manifest['planargrasp']} (its "
                f"conventions), and this is planargrasp {__version__}: merge them "
                "(`planargrasp db merge`) and build into a new shard folder"
            )
        self.manifest = manifest
        self._check_landed()
        self._remove_orphans()

    def __exit__(self, *exc) -> None:
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def _check_landed(self) -> None:
        """Check every landed shard's checksum; forget (and plan again) the damaged ones."""
        dropped = []
        for name, entry in list(self.manifest["shards"].items()):
            data = _verified(self.path, {"name": name, **entry})
            if data is None:
                dropped.append(name)
                del self.manifest["shards"][name]
                continue
            for r in _parquet_rows(data, ["part_key", "params_key", "status"]):
                key = (r["part_key"], r["params_key"])
                if self._done.get(key) != "ok":
                    self._done[key] = r["status"]
        parts = self.manifest["parts"]
        if parts is not None and _verified(self.path, parts) is None:
            raise DatabaseError(
                f"{self.path / (parts['name'] + '.parquet')}: missing or damaged (checksum); "
                "the folder's parts are lost: build into a new shard folder"
            )
        if dropped:
            warnings.warn(
                f"{self.path}: {len(dropped)} shard(s) missing or damaged (checksum: "
                f"{', '.join(dropped)}); their results are planned again",
                PlanarGraspWarning,
                stacklevel=5,
            )
            self._save()

    def _remove_orphans(self) -> None:
        """Remove shard files no manifest lists (killed before they landed) and temporaries."""
        listed = set(self.manifest["shards"])
        if self.manifest["parts"] is not None:
            listed.add(self.manifest["parts"]["name"])
        for file in self.path.iterdir():
            stale = _OURS.match(file.name) and file.stem not in listed
            if stale or (file.name.startswith(".") and file.name.endswith(".tmp")):
                file.unlink(missing_ok=True)

    def _save(self) -> None:
        tw = time.perf_counter()
        text = json.dumps(self.manifest, indent=1) + "\n"
        write_atomic(self.path / MANIFEST, text.encode())
        self.write_seconds += time.perf_counter() - tw

    def pending(self, con, part_ids, load_failed, tasks, retry_failed):
        """Record the build's parts and parameter sets; return the tasks no shard holds.

        Returns ``(tasks, (failed_before, skipped))``: the tasks still to plan, with their
        keys and the parameter set's stored params and conventions added, and how many the
        folder holds as failed (not retried) and as done.
        """
        self._record_parts(con, part_ids, load_failed)
        known = {p["params_key"] for p in self.manifest["paramsets"]}
        sets = {}
        for psid, key, params, conventions in con.execute(
            "SELECT paramset_id, params_key, params, conventions FROM paramsets"
        ):
            sets[psid] = (key, json.loads(params), json.loads(conventions))
        keys = dict(con.execute("SELECT part_id, key FROM parts"))
        for psid in sorted({t["paramset_id"] for t in tasks}):
            key, params, _ = sets[psid]
            if key not in known:
                self.manifest["paramsets"].append({"params_key": key, "params": params})
                known.add(key)
        self._save()
        out, failed, skipped = [], 0, 0
        for task in tasks:
            key, params, conventions = sets[task["paramset_id"]]
            status = self._done.get((keys[task["part_id"]], key))
            if status == "ok":
                skipped += 1
            elif status == "failed" and not retry_failed:
                failed += 1
            else:
                out.append({**task, "part_key": keys[task["part_id"]], "params_key": key,
                            "stored_params": params, "conventions": conventions})  # fmt: skip
        return out, (failed, skipped)

    def _record_parts(self, con, part_ids, load_failed) -> None:
        """Write the parts file: the earlier one's parts and these (with their planned parts)."""
        rows: dict[str, dict] = {}
        old = self.manifest["parts"]
        if old is not None:
            for r in _parquet_rows(_verified(self.path, old)):
                rows[r["key"]] = r
        ids = set(part_ids)
        ids |= {a for (a,) in con.execute(
            f"SELECT alias_of FROM parts WHERE alias_of IS NOT NULL AND part_id IN "
            f"({','.join(map(str, sorted(ids))) or 'NULL'})")}  # fmt: skip
        for row in _store_parts(con, sorted(ids)):
            if row["key"] in rows:
                sources = json.loads(rows[row["key"]]["sources"]) + json.loads(row["sources"])
                unique = [list(s) for s in dict.fromkeys(map(tuple, sources))]
                rows[row["key"]]["sources"] = json.dumps(unique)
            else:
                rows[row["key"]] = row
        data = _parquet_bytes(list(rows.values()), _PART_COLUMNS)
        digest = hashlib.sha256(data).hexdigest()
        if old is None or old["sha256"] != digest:
            name = f"parts-{digest[:16]}"
            write_atomic(self.path / f"{name}.parquet", data)
            self.manifest["parts"] = {"name": name, "rows": len(rows), "sha256": digest}
        self.manifest["units"] = sorted({(r["units"] or "", r["mm_per_unit"] or 0.0)
                                         for r in rows.values()})  # fmt: skip
        loaded = {s[1] for r in rows.values() for s in json.loads(r["sources"])}
        failures = {f["source"]: f for f in self.manifest["load_failures"]}
        for label in load_failed:
            row = con.execute("SELECT source, error, message FROM load_failures WHERE source = ?",
                              (label,)).fetchone()  # fmt: skip
            if row is not None:
                failures[row[0]] = dict(zip(("source", "error", "message"), row, strict=True))
        self.manifest["load_failures"] = [f for s, f in failures.items() if s not in loaded]

    def run(self, tasks, runner):
        """Run the tasks in shards on ``runner``; yield ``(task, outcome)`` per task.

        A shard whose worker died is run again one task per shard; a task that kills its
        worker alone is recorded as failed (``WorkerDied``) in a shard the driver writes.
        """
        jobs = [self._job(tasks[i : i + self.size]) for i in range(0, len(tasks), self.size)]
        again: list[dict] = []
        yield from self._landed(runner(jobs, shard_task), again)
        if again:
            yield from self._landed(runner(again, shard_task), None)

    def _job(self, tasks) -> dict:
        return {"dir": str(self.path.resolve()), "shard": f"shard-{uuid.uuid4().hex[:16]}",
                "tasks": list(tasks)}  # fmt: skip

    def _landed(self, outcomes, again):
        for job, out in outcomes:
            if isinstance(out, WorkerDied) and again is not None and len(job["tasks"]) > 1:
                again.extend(self._job([t]) for t in job["tasks"])
                continue
            if isinstance(out, WorkerDied):
                failed = {"ok": False, "error": "WorkerDied", "message": str(out)}
                out = write_shard(job, [_row(t, failed) for t in job["tasks"]])
            if isinstance(out, BaseException):  # lost: a new run plans these again
                for task in job["tasks"]:
                    yield task, out
                continue
            entry = {k: out[k] for k in ("rows", "sha256", "bytes", "grasps", "failed", "writer")}
            self.manifest["shards"][out["shard"]] = entry
            self._save()
            self.written += 1
            for task, (status, n) in zip(job["tasks"], out["tasks"], strict=True):
                self._done[(task["part_key"], task["params_key"])] = status
                yield task, {"part_id": task["part_id"], "paramset_id": task["paramset_id"],
                             "ok": status == "ok", "n_grasps": n}  # fmt: skip


def _lock(path: Path):
    """Hold ``path/.lock`` for this build (released when the process ends, kill -9 included)."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock (one build per folder at a time, as documented)
        return None
    f = open(path / ".lock", "a+")  # noqa: SIM115 - held open for the build
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        f.close()
        raise DatabaseError(
            f"{path}: another build is writing this shard folder (wait for it to end, or "
            "give another --shards folder)"
        ) from None
    return f


def _store_parts(con, part_ids) -> list[dict]:
    """Return the index's parts as parts-file rows (aliases by their planned part's key)."""
    keys = dict(con.execute("SELECT part_id, key FROM parts"))
    out = []
    for pid in part_ids:
        row = con.execute(
            "SELECT key, name, source, units, mm_per_unit, outline, alias_of, transform, bucket, "
            "loader FROM parts WHERE part_id = ?", (pid,)
        ).fetchone()  # fmt: skip
        item = dict(zip(_PART_COLUMNS[:-1], row, strict=True))
        item["outline"] = bytes(item["outline"])
        item["alias_of"] = None if item["alias_of"] is None else keys[item["alias_of"]]
        sources = con.execute(
            "SELECT name, source FROM part_sources WHERE part_id = ? ORDER BY name, source",
            (pid,),
        ).fetchall()
        item["sources"] = json.dumps([list(s) for s in sources])
        out.append(item)
    return out


# --------------------------------------------------------------------------------------------
# Merging a folder into a database, and reading one
# --------------------------------------------------------------------------------------------


def merge(con, path) -> dict:
    """Bring a shard folder's parts, parameter sets and results into a database.

    Idempotent: a result the database holds is kept (a failed one is replaced by a shard's
    success). Every shard's checksum is checked before the first is read.

    Returns
    -------
    dict
        ``shards``, ``parts``, ``paramsets``, ``results`` (new in the database) and
        ``already`` (held already).

    Raises
    ------
    DatabaseError
        Not a shard folder, a damaged or missing file (checksum), or a parameter set whose
        identity is not the database's (other params or conventions under its key).
    """
    path = Path(path)
    manifest = read_manifest(path)
    entries = [{"name": name, **e} for name, e in manifest["shards"].items()]
    parts = manifest["parts"]
    for entry in ([parts] if parts is not None else []) + entries:
        if _verified(path, entry) is None:
            raise DatabaseError(
                f"{path / (entry['name'] + '.parquet')}: missing or damaged (its sha256 is not "
                "the manifest's); nothing was merged: run the same `db build ... --shards` "
                "command again to plan it again, then merge"
            )
    with Transaction(con):
        psids = _merge_paramsets(con, path, manifest)
        pids = _merge_parts(con, [] if parts is None else _parquet_rows(_verified(path, parts)))
        _merge_load_failures(con, manifest)
    new = already = 0
    for entry in entries:
        data = _verified(path, entry)
        if data is None:
            raise DatabaseError(f"{path / (entry['name'] + '.parquet')}: changed while merging")
        with Transaction(con):
            for row in _parquet_rows(data):
                if row["part_key"] not in pids or row["params_key"] not in psids:
                    raise DatabaseError(
                        f"{path / (entry['name'] + '.parquet')}: a result of a part or "
                        "parameter set the manifest does not list (changed outside planargrasp)"
                    )
                fresh = _merge_result(con, pids[row["part_key"]], psids[row["params_key"]], row)
                new += fresh
                already += not fresh
    return {"shards": len(entries), "parts": len(pids), "paramsets": len(psids),
            "results": new, "already": already}  # fmt: skip


def _merge_paramsets(con, path: Path, manifest: dict) -> dict[str, int]:
    conventions = _records.dumps(manifest["conventions"])
    out = {}
    for entry in manifest["paramsets"]:
        ps = PlanParams.from_json(entry["params"])
        key = params_key(ps, manifest["planargrasp"])
        text = _records.dumps(entry["params"])
        if key != entry["params_key"] or text != _records.dumps(ps.to_json()):
            raise DatabaseError(
                f"{path / MANIFEST}: parameter set {entry['params_key']} is not the identity of "
                f"its params under planargrasp {manifest['planargrasp']} (changed outside "
                "planargrasp?); nothing was merged"
            )
        row = con.execute(
            "SELECT paramset_id, params, conventions FROM paramsets WHERE params_key = ?", (key,)
        ).fetchone()
        if row is None:
            cur = con.execute(
                "INSERT INTO paramsets (params_key, params, fingers, mu, method, rank_by, top, "
                "package_version, conventions) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (key, text, ps.fingers, ps.mu, ps.method, ps.rank_by, ps.top,
                 manifest["planargrasp"], conventions),
            )  # fmt: skip
            out[key] = cur.lastrowid
        elif json.loads(row[1]) != json.loads(text) or json.loads(row[2]) != json.loads(
            conventions
        ):
            raise DatabaseError(
                f"{path / MANIFEST}: parameter set {key} has other params or conventions in "
                "the database than in the shards (a different planner or parameter identity "
                "under one key); nothing was merged"
            )
        else:
            out[key] = row[0]
    return out


def _merge_parts(con, rows: list[dict]) -> dict[str, int]:
    """Insert the parts the database lacks (planned ones first); return ``{key: part_id}``."""
    out: dict[str, int] = {}
    for row in sorted(rows, key=lambda r: r["alias_of"] is not None):
        found = con.execute("SELECT part_id FROM parts WHERE key = ?", (row["key"],)).fetchone()
        if found is not None:
            pid = found[0]
        else:
            alias_of = None if row["alias_of"] is None else out[row["alias_of"]]
            pid = con.execute(
                "INSERT INTO parts (key, name, source, units, mm_per_unit, outline, alias_of, "
                "transform, bucket, loader) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (row["key"], row["name"], row["source"], row["units"], row["mm_per_unit"],
                 row["outline"], alias_of, row["transform"], row["bucket"], row["loader"]),
            ).lastrowid  # fmt: skip
        for name, source in json.loads(row["sources"]):
            con.execute("INSERT OR IGNORE INTO part_sources VALUES (?, ?, ?)", (pid, name, source))
        out[row["key"]] = pid
    return out


def _merge_load_failures(con, manifest: dict) -> None:
    loaded = {s for (s,) in con.execute("SELECT source FROM part_sources")}
    for f in manifest["load_failures"]:
        if f["source"] not in loaded:
            con.execute("INSERT OR REPLACE INTO load_failures VALUES (?, ?, ?, ?)",
                        (f["source"], f["error"], f["message"], time.time()))  # fmt: skip


def _merge_result(con, pid: int, psid: int, row: dict) -> bool:
    """Store one shard row as :func:`._store.store_result` would; False if already held."""
    key = (pid, psid)
    held = con.execute(
        "SELECT status FROM results WHERE part_id = ? AND paramset_id = ?", key
    ).fetchone()
    if held is not None:
        if not (held[0] == "failed" and row["status"] == "ok"):
            return False
        con.execute("DELETE FROM results WHERE part_id = ? AND paramset_id = ?", key)
    if row["status"] != "ok":
        con.execute(
            "INSERT INTO results (part_id, paramset_id, status, error, message, created) "
            "VALUES (?, ?, 'failed', ?, ?, ?)",
            (*key, row["error"], row["message"], time.time()),
        )
        return True
    cid = _packed.store_contacts(con, row["contacts_digest"], row["contacts"])
    con.execute(
        "INSERT INTO results (part_id, paramset_id, status, n_grasps, candidates, "
        "force_closure, seconds, contacts_id, data, created) "
        "VALUES (?, ?, 'ok', ?, ?, ?, ?, ?, ?, ?)",
        (*key, row["n_grasps"], row["candidates"], row["force_closure"], row["seconds"], cid,
         row["data"], time.time()),
    )  # fmt: skip
    return True


def open_folder(path):
    """Return a database in memory holding a shard folder (:func:`merge`), for queries."""
    import sqlite3

    path = Path(path)
    read_manifest(path)  # a clear error before a database is made
    con = sqlite3.connect(":memory:", isolation_level=None)
    con.execute("PRAGMA foreign_keys = ON")
    _schema._upgrade(con, path)
    merge(con, path)
    return con
