"""The compact grasp store: a result's grasps as packed columns in one BLOB, contacts shared.

A stored result is one row of ``results`` whose ``data`` BLOB holds

- the result record (the plan record without its shape, grasps, contacts, and without its
  params and conventions when they are the parameter set's) as JSON in the header, and
- the grasps as columns, one array each, best first: ``indices`` (m per grasp, the smallest
  unsigned integer type that holds the contact count: 1 byte for N <= 256), ``force_closure``
  (1 byte), ``epsilon``, ``epsilon_linf``, ``min_friction`` (float64).

Points, normals, arc positions and rings are *not* stored per grasp when they are the
contacts' own (every point-finger grasp): they are the float64 values of the result's contact
set (``contact_sets``, shared by every result of a part with the same contacts, zlib
compressed) at the grasp's indices, exactly the values the verdict was decided on. Grasps whose
points are not contact samples (refined ones) get float64 ``points``, ``normals``, ``s`` and
``ring`` columns of their own. ``normal_tolerance_deg`` is derived from ``min_friction`` and
mu when that gives back the stored value bit for bit (else it is a column). Any other grasp
field (a gripper's pose, probabilities of closure, a task's answers) is kept as JSON, one
object per grasp, in the header. Every value comes back bit for bit: a stored plan's record
equals the planned one.

Layout of a BLOB: ``b"PGA1"``, one flag byte (1: the rest is zlib-compressed), then a
little-endian uint32 header length, the header (JSON: ``{"a": [[name, dtype, shape], ...],
"m": meta}``) and the arrays' bytes in header order.
"""

from __future__ import annotations

import hashlib
import json
import struct
import zlib

import numpy as np

from planargrasp import _records
from planargrasp.params import PlanParams
from planargrasp.robust import normal_tolerance

_MAGIC = b"PGA1"

#: Keys of a grasp record held in columns (any other key is kept as JSON).
CORE = ("rank", "indices", "points", "normals", "s", "ring", "force_closure",
        *_records.MARGINS, "normal_tolerance_deg")  # fmt: skip

_CONTACT_FLOATS = {"points": (-1, 2), "normals": (-1, 2), "s": (-1,), "ring_length": (-1,)}
_CONTACT_INTS = ("ring", "edge")


def pack(arrays: dict[str, np.ndarray], meta=None, *, compress: bool = False) -> bytes:
    """Return arrays (and JSON-ready ``meta``) as one BLOB (see the module's notes)."""
    arrays = {k: np.ascontiguousarray(v) for k, v in arrays.items()}
    head = {"a": [[k, v.dtype.str, list(v.shape)] for k, v in arrays.items()], "m": meta}
    text = json.dumps(head, separators=(",", ":")).encode()
    body = struct.pack("<I", len(text)) + text + b"".join(v.tobytes() for v in arrays.values())
    if compress:
        return _MAGIC + b"\x01" + zlib.compress(body, 9)
    return _MAGIC + b"\x00" + body


class PackedError(ValueError):
    """A stored BLOB that does not unpack: changed outside planargrasp (see ``_guarded``)."""


def unpack(blob: bytes) -> tuple[dict[str, np.ndarray], object]:
    """Return the ``(arrays, meta)`` of a :func:`pack` BLOB."""
    blob = bytes(blob)
    if blob[:4] != _MAGIC or len(blob) < 5:
        raise PackedError("not a packed grasp store BLOB")
    try:
        body = zlib.decompress(blob[5:]) if blob[4] == 1 else blob[5:]
        (n,) = struct.unpack_from("<I", body)
    except (zlib.error, struct.error) as exc:
        raise PackedError(f"a damaged packed BLOB ({exc})") from None
    head = json.loads(body[4 : 4 + n])
    arrays, at = {}, 4 + n
    for name, dtype, shape in head["a"]:
        dt = np.dtype(dtype)
        size = int(np.prod(shape, dtype=np.int64)) * dt.itemsize
        arrays[name] = np.frombuffer(body, dt, count=size // dt.itemsize, offset=at).reshape(shape)
        at += size
    return arrays, head["m"]


def _index_dtype(top: int) -> np.dtype:
    for dt in (np.uint8, np.uint16, np.uint32):
        if top <= np.iinfo(dt).max:
            return np.dtype(dt).newbyteorder("<")
    return np.dtype("<i8")


def pack_contacts(contacts: dict) -> tuple[str, bytes]:
    """Return ``(digest, BLOB)`` of a contacts record (float64, compressed)."""
    arrays = {}
    for name, shape in _CONTACT_FLOATS.items():
        if contacts.get(name) is not None:
            arrays[name] = np.asarray(contacts[name], dtype="<f8").reshape(shape)
    for name in _CONTACT_INTS:
        if contacts.get(name) is not None:
            values = np.asarray(contacts[name], dtype=np.int64)
            arrays[name] = values.astype(_index_dtype(int(values.max(initial=0))))
            if values.min(initial=0) < 0:
                arrays[name] = values.astype("<i8")
    blob = pack(arrays, None, compress=True)
    return hashlib.sha256(blob).hexdigest()[:32], blob


def unpack_contacts(blob: bytes) -> dict:
    """Return the contacts record of a :func:`pack_contacts` BLOB."""
    arrays, _ = unpack(blob)
    out = {name: None for name in ("points", "normals", "s", "ring", "edge", "ring_length")}
    for name, values in arrays.items():
        out[name] = values.astype(float if name in _CONTACT_FLOATS else np.int64).tolist()
    return out


def _from_contacts(grasps, contacts) -> bool:
    """Whether every grasp's points, normals, s and ring are the contacts' at its indices."""
    for g in grasps:
        for key in ("points", "normals", "s", "ring"):
            mine, theirs = g.get(key), contacts.get(key)
            if theirs is None or mine is None:
                if mine is not theirs:
                    return False
                continue
            if mine != [theirs[i] for i in g["indices"]]:
                return False
    return True


def pack_grasps(grasps: list[dict], contacts: dict, mu: float, result: dict) -> bytes:
    """Return a result's grasp records (and its ``result`` record) as one BLOB.

    Parameters
    ----------
    grasps : list of dict
        Grasp records, best first (:func:`planargrasp._records.grasp_records`).
    contacts : dict
        The plan's contacts record (what the indices refer to).
    mu : float
        The parameter set's friction coefficient (``normal_tolerance_deg`` is derived from it).
    result : dict
        The result record (JSON-ready), kept in the header.

    Returns
    -------
    bytes
    """
    meta: dict = {"r": result, "n": len(grasps)}
    sizes = {len(g["indices"]) for g in grasps}
    if len(sizes) > 1:  # grasps of different sizes: records as JSON (not seen in practice)
        meta["x"] = grasps
        return pack({}, meta, compress=True)
    m = sizes.pop() if sizes else 0
    indices = np.asarray([g["indices"] for g in grasps], dtype=np.int64).reshape(len(grasps), m)
    arrays = {
        "indices": indices.astype(_index_dtype(int(indices.max(initial=0))))
        if indices.min(initial=0) >= 0 else indices.astype("<i8"),
        "force_closure": np.asarray([bool(g["force_closure"]) for g in grasps], dtype="u1"),
        **{k: np.asarray([_records.real(g[k]) for g in grasps], dtype="<f8")
           for k in _records.MARGINS},
    }  # fmt: skip
    if [g["rank"] for g in grasps] != list(range(1, len(grasps) + 1)):
        arrays["rank"] = np.asarray([g["rank"] for g in grasps], dtype="<i8")
    if not _from_contacts(grasps, contacts):
        for key in ("points", "normals"):
            values = np.asarray([g[key] for g in grasps], "<f8")
            arrays[key] = values.reshape(len(grasps), m, 2)
        for key in ("s", "ring"):
            if grasps and all(g[key] is not None for g in grasps):
                arrays[key] = np.asarray([g[key] for g in grasps], "<f8" if key == "s" else "<i8")
            meta[f"no_{key}"] = [g[key] is None for g in grasps]
    tol = [g.get("normal_tolerance_deg") for g in grasps]
    if grasps and all(t is not None for t in tol):
        derived = normal_tolerance(arrays["min_friction"], mu)
        if [float(v) for v in derived] != tol:
            arrays["normal_tolerance_deg"] = np.asarray(tol, dtype="<f8")
        meta["t"] = 1
    extras = [
        {k: v for k, v in g.items() if k not in CORE or (k == "normal_tolerance_deg"
                                                          and "t" not in meta)}
        for g in grasps
    ]  # fmt: skip
    if any(extras):
        meta["x"] = extras
    return pack(arrays, meta, compress=True)


def unpack_grasps(blob: bytes, contacts: dict, mu: float) -> tuple[dict, list[dict]]:
    """Return ``(result record, grasp records)`` of a :func:`pack_grasps` BLOB."""
    arrays, meta = unpack(blob)
    result, n = meta["r"], meta["n"]
    if "indices" not in arrays:
        return result, list(meta.get("x") or [])
    indices = arrays["indices"].astype(np.int64).tolist()
    fc = arrays["force_closure"].astype(bool).tolist()
    margins = {k: arrays[k].tolist() for k in _records.MARGINS}
    ranks = arrays["rank"].tolist() if "rank" in arrays else list(range(1, n + 1))
    if "points" in arrays:
        pts, nrm = arrays["points"].tolist(), arrays["normals"].tolist()
        s = arrays["s"].tolist() if "s" in arrays else [None] * n
        ring = arrays["ring"].tolist() if "ring" in arrays else [None] * n
        s = [None if no else v for v, no in zip(s, meta["no_s"], strict=True)]
        ring = [None if no else v for v, no in zip(ring, meta["no_ring"], strict=True)]
    else:
        cp, cn, cs, cr = (contacts.get(k) for k in ("points", "normals", "s", "ring"))
        pts = [[cp[i] for i in row] for row in indices]
        nrm = [[cn[i] for i in row] for row in indices]
        s = [None if cs is None else [cs[i] for i in row] for row in indices]
        ring = [None if cr is None else [cr[i] for i in row] for row in indices]
    tol = None
    if "normal_tolerance_deg" in arrays:
        tol = arrays["normal_tolerance_deg"].tolist()
    elif meta.get("t"):
        tol = [float(v) for v in normal_tolerance(arrays["min_friction"], mu)]
    extras = meta.get("x") or [{}] * n
    grasps = []
    for k in range(n):
        g = {"rank": ranks[k], "indices": indices[k], "points": pts[k], "normals": nrm[k],
             "s": s[k], "ring": ring[k], "force_closure": fc[k],
             **{name: _records.num(margins[name][k]) for name in _records.MARGINS}}  # fmt: skip
        if tol is not None:
            g["normal_tolerance_deg"] = tol[k]
        g.update(extras[k])
        grasps.append(g)
    return result, grasps


def _same(value, stored) -> bool:
    """Whether a record's value is the stored JSON one (compared as JSON: tuples are lists)."""
    return value == stored or json.loads(_records.dumps(value)) == stored


def pack_plan(record: dict, params: dict, conventions: dict) -> tuple[str, bytes, bytes]:
    """Return a plan record's contact set and result as BLOBs: ``(digest, contacts, data)``.

    What :func:`store_plan` stores, without a database: a shard of a distributed build holds
    these same bytes (:mod:`._shards`).

    Parameters
    ----------
    record : dict
        The plan record (:meth:`Plan.to_json`); its shape is the part's, not packed here.
    params, conventions : dict
        The parameter set's (dropped from the packed result record when equal).

    Returns
    -------
    tuple of (str, bytes, bytes)
        The contact set's digest and BLOB, and the ``data`` BLOB of the result's row.
    """
    contacts = record["contacts"]
    digest, blob = pack_contacts(contacts)
    rest = {k: v for k, v in record.items() if k not in ("shape", "grasps", "contacts")}
    for key, stored in (("params", params), ("conventions", conventions)):
        if key in rest and _same(rest[key], stored):
            del rest[key]
    mu = float(params["mu"])  # the parameter set's own JSON (PlanParams.to_json)
    data = pack_grasps(record["grasps"], contacts, mu, json.loads(_records.dumps(rest)))
    return digest, blob, data


def store_contacts(con, digest: str, blob: bytes) -> int:
    """Store a contact set once (by digest); return its ``contacts_id``."""
    con.execute("INSERT OR IGNORE INTO contact_sets (digest, data) VALUES (?, ?)", (digest, blob))
    cid = con.execute("SELECT contacts_id FROM contact_sets WHERE digest = ?", (digest,))
    return cid.fetchone()[0]


def store_plan(con, record: dict, params: dict, conventions: dict) -> tuple[int, bytes]:
    """Store a plan record's contact set (once per distinct set); return its id and ``data``.

    Parameters
    ----------
    con : sqlite3.Connection
        In a transaction.
    record : dict
        The plan record (:meth:`Plan.to_json`); its shape is the part's, not stored here.
    params, conventions : dict
        The parameter set's (dropped from the stored result record when equal).

    Returns
    -------
    tuple of (int, bytes)
        ``contacts_id`` and the ``data`` BLOB of the result's row.
    """
    digest, blob, data = pack_plan(record, params, conventions)
    return store_contacts(con, digest, blob), data


def load_plan(con, contacts_id: int, data: bytes, params: PlanParams, conventions: dict) -> dict:
    """Return the plan record (without shape) of a stored result (see :func:`store_plan`)."""
    row = con.execute("SELECT data FROM contact_sets WHERE contacts_id = ?", (contacts_id,))
    contacts = unpack_contacts(row.fetchone()[0])
    rest, grasps = unpack_grasps(data, contacts, params.mu)
    return {"conventions": conventions, "params": params.to_json(), **rest,
            "contacts": contacts, "grasps": grasps}  # fmt: skip
