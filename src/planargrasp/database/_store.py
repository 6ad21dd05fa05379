"""Writes to a grasp database: transactions, parts, parameter sets and results.

Only the driver of a build writes; every result goes in one ``BEGIN IMMEDIATE`` transaction,
so a crash at any moment leaves only whole results.
"""

from __future__ import annotations

import sqlite3
import time
import warnings
from collections.abc import Sequence

import shapely

from planargrasp import _records
from planargrasp._version import __version__
from planargrasp.database import _alias, _canonical, _packed
from planargrasp.database._schema import params_key
from planargrasp.errors import PlanarGraspWarning
from planargrasp.params import PlanParams
from planargrasp.shape import Shape, load, split_parts, text_parts


class Transaction:
    """``BEGIN IMMEDIATE`` ... ``COMMIT`` (``ROLLBACK`` on any exception, Ctrl-C included)."""

    def __init__(self, con: sqlite3.Connection):
        self.con = con

    def __enter__(self) -> sqlite3.Connection:
        self.con.execute("BEGIN IMMEDIATE")
        return self.con

    def __exit__(self, kind, exc, tb) -> None:
        self.con.execute("COMMIT" if kind is None else "ROLLBACK")


def register_paramsets(con: sqlite3.Connection, paramsets: Sequence[PlanParams]) -> list[int]:
    """Store the parameter sets (once each, under this package version); return their ids."""
    conventions = _records.dumps(_records.CONVENTIONS)
    ids = []
    with Transaction(con):
        for ps in paramsets:
            key = params_key(ps, __version__)
            con.execute(
                "INSERT OR IGNORE INTO paramsets (params_key, params, fingers, mu, method, "
                "rank_by, top, package_version, conventions) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (key, _records.dumps(ps.to_json()), ps.fingers, ps.mu, ps.method, ps.rank_by,
                 ps.top, __version__, conventions),
            )  # fmt: skip
            row = con.execute("SELECT paramset_id FROM paramsets WHERE params_key = ?", (key,))
            ids.append(row.fetchone()[0])
    return ids


def load_part(source, load_options) -> list[dict]:
    """Load one source; return its parts as dicts (``ok``), or its failure (``error``, ...).

    A sheet of several disjoint parts gives one part each (named ``<name>#<k>``, ``k`` by
    decreasing area) unless ``load_options`` selects one with ``part``. Runs in a worker for
    files, so that a crash while loading one is that file's failure.
    """
    label = source.source or source.name if isinstance(source, Shape) else str(source)
    try:
        with warnings.catch_warnings(record=True) as caught:  # said again by the driver
            warnings.simplefilter("always", PlanarGraspWarning)
            if isinstance(source, Shape) and not load_options:
                shape = source  # validated when it was made (the constructor trusts load)
            else:
                shape = load(source, **load_options)  # a Shape with options: validated again
        said = [str(w.message) for w in caught if issubclass(w.category, PlanarGraspWarning)]
        shapes = (shape,) if "part" in load_options else _sheet_parts(shape, label, said)
        return [
            {
                "ok": True,
                "label": label,
                "key": s.key,
                "name": s.name,
                "source": s.source,
                "units": s.units,
                "mm_per_unit": s.mm_per_unit,
                "loader": _records.dumps(dict(s.loader)),
                "outline": shapely.to_wkb(s.geometry),
                "warnings": said if k == 0 else [],
            }
            for k, s in enumerate(shapes)
        ]
    except Exception as exc:  # noqa: BLE001 - any unreadable file is a recorded failure
        return [{"ok": False, "label": label, "error": type(exc).__name__, "message": str(exc)}]


def _sheet_parts(shape, label, said) -> tuple[Shape, ...]:
    """Return the parts of a sheet to store: not those that look like text (glyph outlines).

    The glyphs (:func:`planargrasp.shape.text_parts`: a label, a calibration mark, small
    next to the parts) are skipped with a warning appended to ``said``, as by
    ``plan --part all``; ``part=K`` stores one of them.
    """
    parts = split_parts(shape)
    glyphs = text_parts(parts)
    if not any(glyphs):
        return parts
    ids = [k for k, g in enumerate(glyphs) if g]
    listed = ", ".join(f"#{k}" for k in ids[:8]) + (", ..." if len(ids) > 8 else "")
    said.append(
        f"{label}: skipped {len(ids)} of its {len(parts)} parts ({listed}): they look like "
        f"text drawn as outlines (a label or a calibration mark); give part=K (--part K) to "
        f"store one"
    )
    return tuple(p for p, g in zip(parts, glyphs, strict=True) if not g)


def register_parts(
    con, loaded: Sequence[dict], *, aliases: bool = True, mirror: bool = False
) -> tuple[list[int | None], list[str]]:
    """Store loaded parts and load failures (from :func:`load_part`); return the part ids.

    A new part equal in canonical form to a stored planned part (:mod:`._canonical`; with
    ``mirror``, mirror images too) is stored as its alias, with the transform, unless
    ``aliases`` is False.
    """
    ids: list[int | None] = []
    failed: list[str] = []
    now = time.time()
    planned: dict[str, list] = {}  # bucket -> [(part id, form)] of planned parts, read once
    sources, found = [], []
    with Transaction(con):
        # read under the write lock: a concurrent builder's parts are stored by then
        known = _known_keys(con, [item["key"] for item in loaded if item["ok"]])
        for item in loaded:
            if not item["ok"]:
                con.execute(
                    "INSERT OR REPLACE INTO load_failures VALUES (?, ?, ?, ?)",
                    (item["label"], item["error"], item["message"], now),
                )
                ids.append(None)
                failed.append(item["label"])
                continue
            pid = known.get(item["key"])
            if pid is None:
                pid = known[item["key"]] = _new_part(con, item, aliases, mirror, planned)
            sources.append((pid, item["name"], item["source"] or ""))
            if item["source"] is not None:
                found.append((item["source"],))
            ids.append(pid)
        con.executemany("INSERT OR IGNORE INTO part_sources VALUES (?, ?, ?)", sources)
        con.executemany("DELETE FROM load_failures WHERE source = ?", found)
    return ids, failed


def _known_keys(con, keys) -> dict[str, int]:
    """``{key: part_id}`` of the stored parts among ``keys`` (indexed lookups, in batches)."""
    out, keys = {}, sorted(set(keys))
    for k in range(0, len(keys), 500):
        batch = keys[k : k + 500]
        out.update(con.execute(
            f"SELECT key, part_id FROM parts WHERE key IN ({','.join('?' * len(batch))})", batch
        ).fetchall())  # fmt: skip
    return out


def _new_part(con, item: dict, aliases: bool, mirror: bool, planned: dict) -> int:
    """Insert a new part, as an alias of an equal planned part if there is one.

    ``planned`` holds the forms of the planned parts of each bucket met so far (read from
    the database once per bucket, then kept up to date): a batch of copies compares each
    with the same few forms.
    """
    form = _canonical.canonical(shapely.from_wkb(item["outline"]), mirror=mirror)
    alias_of = transform = None
    forms = planned.get(form.bucket)
    if forms is None and aliases:
        forms = planned[form.bucket] = [
            (pid, _canonical.canonical(shapely.from_wkb(outline), mirror=mirror))
            for pid, outline in con.execute(
                "SELECT part_id, outline FROM parts WHERE bucket = ? AND alias_of IS NULL "
                "ORDER BY part_id", (form.bucket,)
            )
        ]  # fmt: skip
    for pid, stored in forms or ():
        found = _canonical.match(form, stored, mirror=mirror)
        if found is not None:
            alias_of, transform = pid, _records.dumps(_alias.transform_record(*found))
            break
    cur = con.execute(
        "INSERT INTO parts (key, name, source, units, mm_per_unit, outline, alias_of, "
        "transform, bucket, loader) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        (*(item[k] for k in ("key", "name", "source", "units", "mm_per_unit", "outline")),
         alias_of, transform, form.bucket, item.get("loader")),
    )  # fmt: skip
    if alias_of is None and forms is not None:
        forms.append((cur.lastrowid, form))  # a later copy in this batch compares with it
    return cur.lastrowid


def statuses(con, part_ids, paramset_ids) -> dict[tuple[int, int], str]:
    """``{(part_id, paramset_id): status}`` of the stored results among these."""
    wanted = set(part_ids)
    out = {}
    for psid in sorted(set(paramset_ids)):
        for pid, status in con.execute(
            "SELECT part_id, status FROM results WHERE paramset_id = ?", (psid,)
        ):
            if pid in wanted:
                out[(pid, psid)] = status
    return out


def outlines(con, part_ids) -> dict[int, dict]:
    """Return what a worker needs to rebuild each part: name, source, units, WKB outline."""
    out = {}
    for pid in part_ids:
        row = con.execute(
            "SELECT name, source, units, mm_per_unit, outline, loader FROM parts WHERE part_id = ?",
            (pid,),
        ).fetchone()
        keys = ("name", "source", "units", "mm_per_unit", "outline", "loader")
        out[pid] = dict(zip(keys, row, strict=True))
    return out


def store_result(con, result: dict, retry_failed: bool) -> bool:
    """Write one worker result in one transaction; return False if it was already stored.

    ``result`` is what :func:`planargrasp.database._build.plan_task` returns: ``ok`` with the
    packed contact set and grasps and the counts, or ``ok=False`` with ``error`` and
    ``message``.
    """
    key = (result["part_id"], result["paramset_id"])
    with Transaction(con):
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
        cid = _packed.store_contacts(con, result["contacts_digest"], result["contacts"])
        con.execute(
            "INSERT INTO results (part_id, paramset_id, status, n_grasps, candidates, "
            "force_closure, seconds, contacts_id, data, created) "
            "VALUES (?, ?, 'ok', ?, ?, ?, ?, ?, ?, ?)",
            (*key, result["n_grasps"], result["candidates"], result["force_closure"],
             result["seconds"], cid, result["data"], time.time()),
        )  # fmt: skip
    return True
