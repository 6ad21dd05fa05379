"""Reads from a grasp database: parts, parameter sets, stored plans, summaries, grasp rows."""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
from pathlib import Path
from types import MappingProxyType

import shapely

from planargrasp import _records
from planargrasp._version import __version__
from planargrasp.database import _alias, _packed
from planargrasp.errors import DatabaseError, InputError
from planargrasp.params import PlanParams
from planargrasp.results import Plan
from planargrasp.shape import Shape, load

_PART_COLUMNS = ("part_id", "key", "name", "source", "units", "mm_per_unit", "alias_of",
                 "transform")  # fmt: skip


def _part(row) -> dict:
    out = dict(zip(_PART_COLUMNS, row, strict=True))
    out["transform"] = None if out["transform"] is None else json.loads(out["transform"])
    return out


def find_part(con, path: Path, shape, load_options: dict | None = None) -> dict:
    """Find a stored part by name, key (or a prefix of 6+ characters), file or Shape.

    A file is loaded (with ``load_options``) and found by its content key.
    """
    cols = ", ".join(_PART_COLUMNS)
    rows: list = []
    if isinstance(shape, Shape):
        rows = con.execute(f"SELECT {cols} FROM parts WHERE key = ?", (shape.key,)).fetchall()
        label = shape.name
    elif isinstance(shape, str | os.PathLike):
        label = str(shape)
        # two indexed lookups (an OR across the join would scan every part)
        rows = con.execute(
            f"SELECT {cols} FROM parts WHERE name = ? UNION "
            f"SELECT {', '.join('p.' + c for c in _PART_COLUMNS)} FROM parts p "
            "JOIN part_sources s ON s.part_id = p.part_id WHERE s.name = ?",
            (label, label),
        ).fetchall()
        if not rows and len(label) >= 6:
            rows = con.execute(
                f"SELECT {cols} FROM parts WHERE key LIKE ? || '%'", (label.lower(),)
            ).fetchall()
        if not rows and Path(label).is_file():
            key = load(label, **(load_options or {})).key
            rows = con.execute(f"SELECT {cols} FROM parts WHERE key = ?", (key,)).fetchall()
    else:
        raise InputError(
            f"shape: expected a name, a key, a file or a Shape, got {type(shape).__name__}"
        )
    if not rows:
        raise DatabaseError(f"{path}: no part {label!r}{_sheet_hint(con, label)}")
    if len(rows) > 1:
        keys = ", ".join(f"{r[2]} ({r[3] or 'in memory'}, key {r[1][:12]})" for r in rows)
        raise DatabaseError(f"{path}: {len(rows)} parts are called {label!r}: {keys}; give a key")
    return _part(rows[0])


def _sheet_hint(con, label: str) -> str:
    """Say how to find a part of a sheet given by its file (stored as ``<stem>#<k>``)."""
    if Path(label).is_file():
        stem = Path(label).stem.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_")
        names = [
            r[0]
            for r in con.execute(
                "SELECT name FROM parts WHERE name LIKE ? ESCAPE '\\' ORDER BY name", (stem + "#%",)
            )
        ]
        if names:
            shown = ", ".join(names[:6]) + (", ..." if len(names) > 6 else "")
            return (f": {label} is a sheet of parts, stored one by one ({shown}); give --part K "
                    "(part=K) with the file, or one of those names")  # fmt: skip
    return " (see `planargrasp db parts` for the stored parts)"


def _shown(value) -> str:
    """Return an option's value as a reader writes it: ``0.364``, ``jaw(max_opening=80)``."""
    if hasattr(value, "to_json"):  # a gripper or a task: its fields
        value = value.to_json()
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, dict):
        kind = {"parallel_jaw": "jaw"}.get(value.get("type"), value.get("type", ""))
        inner = " ".join(f"{k}={_shown(v)}" for k, v in value.items()
                         if k != "type" and v not in (None, 0, 0.0, False))  # fmt: skip
        return f"{kind}({inner})"
    if isinstance(value, list | tuple):
        return ",".join(map(_shown, value))
    return "none" if value is None else str(value)


def describe(params: PlanParams, names=None) -> str:
    """``fingers=3 mu=0.5 count=16``: a parameter set by its options that are not defaults.

    With ``names``, by those options instead.
    """
    if names is None:
        shown = {"fingers": params.fingers, "mu": params.mu, **json.loads(params.identity())}
    else:
        shown = {n: getattr(params, n) for n in PlanParams.database_fields() if n in names}
    return " ".join(f"{k}={_word(k, v)}" for k, v in shown.items()) or "(any options)"


def _word(name, value) -> str:
    """One option's value as a reader wants it: a hand in words, numbers without noise."""
    if name == "gripper" and value is not None:
        from planargrasp.grippers import Fingertips, ParallelJaw, gripper_from_json

        hand = value if isinstance(value, Fingertips | ParallelJaw) else gripper_from_json(value)
        return f"({hand.describe()})"
    return _shown(value)


#: Relative tolerance of ``mu`` in queries: a stored 0.3 answers 0.30000000000000004, and
#: ``--friction-angle 20`` finds the set built with ``--friction-angle 20``.
MU_RTOL = 1e-9


def _agrees(stored: PlanParams, query: PlanParams, name: str) -> bool:
    a, b = getattr(stored, name), getattr(query, name)
    if name == "mu":
        return math.isclose(a, b, rel_tol=MU_RTOL, abs_tol=0.0)
    return a == b


@functools.lru_cache(maxsize=4096)
def _params(text: str) -> PlanParams:
    """Read a stored parameter set's record (once per process: a frozen, validated carrier)."""
    return PlanParams.from_json(text)


def find_paramset(
    con, path: Path, query: PlanParams, given: set[str], mu_at_most: float | None = None
) -> tuple[int, PlanParams]:
    """Find the stored parameter set that answers a query.

    A stored set matches when it agrees with ``query`` on every option in ``given`` (the ones
    the caller gave; the others match anything; ``mu`` within a relative :data:`MU_RTOL`),
    ``top`` being a lower bound. With ``mu_at_most``, the matching sets with ``mu <= X`` and,
    among them, those of the largest such mu: a grasp that is force-closure at a friction
    coefficient stays so at every larger one, so those grasps hold at X too. Among several,
    the one of this planargrasp version, then the one with exactly the given ``top``; sets
    that still differ in another option are ambiguous, and the error names the options.
    """
    matches = []
    for psid, text, version in con.execute(
        "SELECT paramset_id, params, package_version FROM paramsets ORDER BY paramset_id"
    ):
        stored = _params(text)
        same = all(_agrees(stored, query, n) for n in given - {"top"})
        if mu_at_most is not None and stored.mu > mu_at_most * (1 + MU_RTOL):
            same = False
        if same and ("top" not in given or stored.top >= query.top):
            matches.append((version == __version__, stored.top == query.top, psid, stored))
    if mu_at_most is not None and matches:
        top_mu = max(m[3].mu for m in matches)
        matches = [m for m in matches if m[3].mu == top_mu]
    if not matches:
        known = [_params(r[0]) for r in con.execute("SELECT params FROM paramsets")]
        listing = "; ".join(describe(p) for p in known[:8]) + ("; ..." if len(known) > 8 else "")
        asked = describe(query, given) + ("" if mu_at_most is None else f" mu<={mu_at_most:g}")
        raise DatabaseError(f"{path}: no parameter set {asked} (stored: {listing or 'none'})")
    best = max(m[:2] for m in matches)
    chosen = [m for m in matches if m[:2] == best]
    kinds = {m[3].replace(top=1) for m in chosen}
    if len(kinds) > 1:
        differ = [
            name
            for name in PlanParams.database_fields()
            if len({getattr(k, name) for k in kinds}) > 1
        ]
        listing = "; ".join(describe(k, differ) for k in sorted(kinds, key=describe))
        raise DatabaseError(
            f"{path}: {len(kinds)} stored parameter sets match {describe(query, given)}: "
            f"{listing}; give {', '.join(differ)} to choose"
        )
    _, _, psid, stored = max(chosen, key=lambda m: m[2])
    return psid, stored


def _result_row(con, pid: int, psid: int):
    return con.execute(
        "SELECT status, error, message, contacts_id, data FROM results "
        "WHERE part_id = ? AND paramset_id = ?",
        (pid, psid),
    ).fetchone()


def stored_plan(con, path: Path, part: dict, psid: int, stored: PlanParams, top, limit) -> Plan:
    """Return the stored plan of (part, parameter set), cut to ``top`` (and ``limit``) grasps.

    An alias without a plan of its own gets its planned part's, mapped (:mod:`._alias`).
    """
    record, shape = stored_record(con, path, part, psid, stored, top, limit)
    return dataclasses.replace(Plan.from_json(record), shape=shape)


def stored_record(con, path: Path, part, psid, stored: PlanParams, top, limit):
    """Return ``(plan record, shape)`` of :func:`stored_plan`."""
    row = _result_row(con, part["part_id"], psid)
    mapped = row is None and part.get("alias_of") is not None and _alias.mappable(stored)
    if mapped:
        row = _result_row(con, part["alias_of"], psid)
    what = f"{part['name']} with {describe(stored)}"
    if row is None:
        raise DatabaseError(f"{path}: {what} has no result yet (run `planargrasp db build` again)")
    if row[0] != "ok":
        raise DatabaseError(f"{path}: planning {what} failed: {row[1]}: {row[2]}")
    conventions = con.execute("SELECT conventions FROM paramsets WHERE paramset_id = ?", (psid,))
    record = _packed.load_plan(con, row[3], row[4], stored, json.loads(conventions.fetchone()[0]))
    outline, loader = con.execute(
        "SELECT outline, loader FROM parts WHERE part_id = ?", (part["part_id"],)
    ).fetchone()
    shape = Shape(
        geometry=shapely.from_wkb(outline),
        **{k: part[k] for k in ("name", "source", "units", "mm_per_unit")},
        loader=MappingProxyType(json.loads(loader or "{}")),  # files before 0.6: not said
    )
    n = top if limit is None else min(top, limit)
    record["grasps"] = record["grasps"][:n]
    if mapped:
        record = _alias.map_record(record, part["transform"], shape, stored)
    record["params"] = stored.replace(top=top).to_json()
    record["stats"]["returned"] = len(record["grasps"])
    return record, shape


#: The results a part answers with: its own, or for an alias without one its planned part's
#: (``planned`` is the part whose row it is).
_EFFECTIVE = """
SELECT {cols}, r.paramset_id, r.part_id AS planned, r.status, r.n_grasps, r.seconds
FROM parts p JOIN results r ON r.part_id = p.part_id
UNION ALL
SELECT {cols}, r.paramset_id, r.part_id AS planned, r.status, r.n_grasps, r.seconds
FROM parts p JOIN results r ON r.part_id = p.alias_of WHERE NOT EXISTS
    (SELECT 1 FROM results o WHERE o.part_id = p.part_id AND o.paramset_id = r.paramset_id)
"""


def _effective(con) -> list[tuple[dict, int, int, str, int, float]]:
    """Return every result a part answers with (an alias's mapped ones where they map).

    Rows ``(part, paramset_id, planned part id, status, n_grasps, seconds)``.
    """
    cols = ", ".join("p." + c for c in _PART_COLUMNS)
    params = {
        psid: PlanParams.from_json(text)
        for psid, text in con.execute("SELECT paramset_id, params FROM paramsets")
    }
    out = []
    for row in con.execute(_EFFECTIVE.format(cols=cols)):
        part, rest = _part(row[: len(_PART_COLUMNS)]), row[len(_PART_COLUMNS) :]
        if rest[1] != part["part_id"] and not _alias.mappable(params[rest[0]]):
            continue
        out.append((part, *rest))
    return out


def stored_results(con) -> list[tuple[dict, int, PlanParams]]:
    """Every stored plan that succeeded: ``(part, paramset_id, params)``, by part, then set.

    Aliases included (their plans are their planned parts', mapped).
    """
    params = {
        psid: PlanParams.from_json(text)
        for psid, text in con.execute("SELECT paramset_id, params FROM paramsets")
    }
    rows = [r for r in _effective(con) if r[3] == "ok"]
    rows.sort(key=lambda r: (r[0]["name"], r[0]["key"], r[1]))
    return [(part, psid, params[psid]) for part, psid, *_ in rows]


def summary(con, path: Path, schema_version: int) -> dict:
    """Return what :meth:`GraspDatabase.stats` returns."""
    one = lambda sql: con.execute(sql).fetchone()[0]  # noqa: E731
    paramsets = []
    for row in con.execute(
        "SELECT p.paramset_id, params, package_version, "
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
        params = PlanParams.from_json(row[1])
        paramsets.append(
            {
                "paramset_id": row[0],
                **{k: getattr(params, k) for k in ("fingers", "mu", "method", "rank_by", "top")},
                "params": params.to_json(),
                "options": describe(params),
                "planargrasp": row[2],
                "ok": row[3],
                "failed": row[4],
                "grasps": row[5],
                "seconds": row[6],
                "force_closure_share": row[7],
            }
        )
    return {
        "path": str(path),
        "schema_version": schema_version,
        "bytes": _size(path),
        "parts": one("SELECT count(*) FROM parts"),
        "results": one("SELECT count(*) FROM results WHERE status = 'ok'"),
        "aliases": one("SELECT count(*) FROM parts WHERE alias_of IS NOT NULL"),
        "grasps": one("SELECT coalesce(sum(n_grasps), 0) FROM results WHERE status = 'ok'"),
        "paramsets": paramsets,
        "load_failures": [
            dict(zip(("source", "error", "message"), r, strict=True))
            for r in con.execute("SELECT source, error, message FROM load_failures ORDER BY source")
        ],
        "plan_failures": [
            {"part": r[0], "key": r[1], "params": describe(PlanParams.from_json(r[2])),
             "fingers": r[3], "mu": r[4], "error": r[5], "message": r[6], "paramset_id": r[7]}
            for r in con.execute(
                "SELECT p.name, p.key, s.params, s.fingers, s.mu, r.error, r.message, "
                "s.paramset_id "
                "FROM results r JOIN parts p ON p.part_id = r.part_id "
                "JOIN paramsets s ON s.paramset_id = r.paramset_id "
                "WHERE r.status = 'failed' ORDER BY p.name, s.paramset_id"
            )
        ],
    }  # fmt: skip


def grasp_rows(con) -> list[dict]:
    """Every stored grasp as an export row (:data:`planargrasp._records.EXPORT_KEYS`).

    An alias's rows are its planned part's grasps, mapped.
    """
    sets = {
        psid: (pkey, json.loads(params), version, PlanParams.from_json(params))
        for psid, pkey, params, version in con.execute(
            "SELECT paramset_id, params_key, params, package_version FROM paramsets")
    }  # fmt: skip
    found = stored_results(con)
    found.sort(key=lambda r: (r[0]["key"], sets[r[1]][0]))
    out = []
    for part, psid, params in found:
        pkey, text, version, _ = sets[psid]
        record, _ = stored_record(con, Path(""), part, psid, params, params.top, None)
        for grasp in record["grasps"]:
            out.append(
                _records.export_row(
                    part,
                    {"paramset_id": psid, "params_key": pkey, "params": text,
                     "planargrasp": version},
                    grasp,
                )
            )  # fmt: skip
    return out


def part_records(con) -> list[dict]:
    """Every stored part as a shape record (exact WKT), by key."""
    out = []
    for key, name, source, units, mpu, outline in con.execute(
        "SELECT key, name, source, units, mm_per_unit, outline FROM parts ORDER BY key"
    ):
        wkt = shapely.to_wkt(shapely.from_wkb(outline), rounding_precision=-1)
        out.append(
            {"key": key, "name": name, "source": source, "units": units, "mm_per_unit": mpu,
             "wkt": wkt}
        )  # fmt: skip
    return out


def parts(con) -> list[dict]:
    """Every stored part: name, key, source, units, area, results and grasps stored.

    An alias's results and grasps are its planned part's (``alias_of`` names that part).
    """
    counts: dict[int, list[int]] = {}
    for part, _, _, status, n, _ in _effective(con):
        c = counts.setdefault(part["part_id"], [0, 0, 0])
        c[0] += status == "ok"
        c[1] += status == "failed"
        c[2] += n if status == "ok" else 0
    names = dict(con.execute("SELECT part_id, name FROM parts"))
    out = []
    for pid, key, name, source, units, outline, alias_of, transform in con.execute(
        "SELECT part_id, key, name, source, units, outline, alias_of, transform FROM parts "
        "ORDER BY name, key"
    ):
        ok, failed, grasps = counts.get(pid, (0, 0, 0))
        sources = [r[0] for r in con.execute(
            "SELECT DISTINCT source FROM part_sources WHERE part_id = ? AND source != '' "
            "ORDER BY source", (pid,))]  # fmt: skip
        out.append(
            {"name": name, "key": key, "source": source, "sources": sources, "units": units,
             "area": shapely.from_wkb(outline).area, "results": ok, "failed": failed,
             "grasps": grasps, "alias_of": None if alias_of is None else names[alias_of],
             "transform": None if transform is None else json.loads(transform)}
        )  # fmt: skip
    return out


def _size(path: Path) -> int:
    """Bytes of a database file, or of every file of a shard folder."""
    if path.is_dir():
        return sum(f.stat().st_size for f in path.iterdir() if f.is_file())
    return path.stat().st_size if path.exists() else 0
