"""Exports of a grasp database: every stored grasp as CSV, JSON or Parquet rows, and back.

One row per grasp, with the keys of :data:`planargrasp._records.EXPORT_KEYS`: the part (name,
key, units), the parameter set (id, key, its params as a JSON object, the planargrasp version)
and the grasp's record (rank, indices, points, normals, arc positions, verdict, margins). CSV
has the flat per-finger columns of ``plan --csv`` instead of arrays. Parquet has typed columns:
lists for the arrays, a struct for the jaw pose and its certified region, and the jaw pose
again as flat float columns (:data:`PARQUET_FLAT`, for pandas; dropped on reading back).
"""

from __future__ import annotations

import csv
import io
import json
import os
import sys
from pathlib import Path
from typing import Literal

from planargrasp import _records
from planargrasp._version import __version__
from planargrasp.errors import DatabaseError, InputError

#: Schema of the JSON written by :meth:`GraspDatabase.export`.
EXPORT_SCHEMA = "planargrasp.db-export/2"

Format = Literal["csv", "json", "parquet"]


def export_format(path) -> str:
    """Return the format a file name asks for (its suffix)."""
    suffix = Path(str(path)).suffix.lower().lstrip(".")
    if suffix in ("csv", "json", "parquet"):
        return suffix
    raise InputError(f"format: cannot tell the format of {path!s}; give csv, json or parquet")


def write(rows: list[dict], parts: list[dict], path, fmt: str) -> int:
    """Write export rows (and, for JSON, the parts) to ``path``; return the row count."""
    if fmt not in ("csv", "json", "parquet"):
        raise InputError(f"format: expected 'csv', 'json' or 'parquet', got {fmt!r}")
    if fmt == "parquet":
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise DatabaseError("parquet export needs pyarrow: pip install pyarrow") from None
        if path == "-" or not isinstance(path, str | os.PathLike):
            raise InputError("path: parquet is binary; give a file name")
        flat = [{**r, **_flat_pose(r), "params": _records.dumps(r["params"])} for r in rows]
        pq.write_table(pa.Table.from_pylist(flat, schema=_arrow_schema(pa)), str(path))
        return len(rows)
    if fmt == "csv":
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        head, cells = _records.export_csv(rows)
        writer.writerow(head)
        writer.writerows(cells)
        text = buffer.getvalue()
    else:
        payload = {
            "schema": EXPORT_SCHEMA,
            "planargrasp": __version__,
            "conventions": _records.CONVENTIONS,
            "parts": parts,
            "grasps": [_records.export_json(r) for r in rows],
        }
        text = json.dumps(payload, indent=1) + "\n"
    if path == "-":
        sys.stdout.write(text)
    elif hasattr(path, "write"):
        path.write(text)
    else:
        Path(path).write_text(text, encoding="utf-8")
    return len(rows)


def read_export(path, *, format: Format | None = None) -> list[dict]:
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
    fmt = format or export_format(path)
    if fmt == "parquet":
        import pyarrow.parquet as pq

        table = pq.read_table(str(path))
        table = table.drop_columns([c for c in PARQUET_FLAT if c in table.column_names])
        rows = table.to_pylist()
        missing = dict.fromkeys(k for k in _records.EXPORT_KEYS if k not in table.column_names)
        return [{**missing, **r, "params": json.loads(r["params"])} for r in rows]
    text = Path(path).read_text(encoding="utf-8")
    if fmt == "json":
        data = json.loads(text)
        if not isinstance(data, dict) or data.get("schema") != EXPORT_SCHEMA:
            raise InputError(f"{path}: not a planargrasp database export ({EXPORT_SCHEMA})")
        return [_records.export_from_json(r) for r in data["grasps"]]
    if fmt != "csv":
        raise InputError(f"format: expected 'csv', 'json' or 'parquet', got {fmt!r}")
    return [_records.export_from_csv(row) for row in csv.DictReader(io.StringIO(text))]


#: The flat pose columns of a Parquet export (null for a grasp without a jaw pose).
PARQUET_FLAT = ("jaw_x", "jaw_y", "jaw_theta_deg", "jaw_opening")


def _flat_pose(row: dict) -> dict:
    """Return the :data:`PARQUET_FLAT` cells of an export row."""
    jaw = row.get("jaw")
    if jaw is None:
        return dict.fromkeys(PARQUET_FLAT)
    x, y = jaw["center"]
    return {"jaw_x": x, "jaw_y": y, "jaw_theta_deg": jaw["theta_deg"],
            "jaw_opening": jaw["opening"]}  # fmt: skip


def _arrow_schema(pa):
    interval = pa.list_(pa.float64())  # [lo, hi]
    types = {
        "indices": pa.list_(pa.int64()),
        "ring": pa.list_(pa.int64()),
        "points": pa.list_(pa.list_(pa.float64())),
        "normals": pa.list_(pa.list_(pa.float64())),
        "s": pa.list_(pa.float64()),
        "force_closure": pa.bool_(),
        "normal_tolerance_deg": pa.float64(),
        # the hand's pose, typed (null for a plan without that hand)
        "fingertips": pa.list_(pa.list_(pa.float64())),
        "jaw": pa.struct([
            ("center", pa.list_(pa.float64())),
            ("theta_deg", pa.float64()),
            ("opening", pa.float64()),
            ("contacts", pa.list_(pa.list_(pa.list_(pa.float64())))),
        ]),
    }  # fmt: skip
    types.update(
        pfc=pa.float64(), pfc_ci=interval, tolerance=pa.float64(),
        regions=pa.list_(interval),  # per finger, null where a finger has no interval
        jaw_region=pa.struct([("offset", interval), ("angle_deg", interval)]),
    )  # fmt: skip
    types["holds"] = pa.bool_()
    for k in ("required_force_n", "task_margin", "max_payload_kg"):
        types[k] = pa.float64()
    for k in _records.EXPORT_INT:
        types[k] = pa.int64()
    for k in _records.EXPORT_FLOAT:
        types[k] = pa.float64()
    keys = (*_records.EXPORT_KEYS, *PARQUET_FLAT)
    return pa.schema([pa.field(k, types.get(k, pa.float64() if k in PARQUET_FLAT
                                            else pa.string())) for k in keys])  # fmt: skip
