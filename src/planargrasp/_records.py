"""The one record format: a plan, its grasps, contacts and shape as JSON objects and rows.

Every output goes through here: :meth:`Plan.to_json` / :meth:`Plan.from_json`, the grasp
database (a stored result is a plan record split in three: the part, the result record and one
record per grasp), ``db export`` rows and the ``plan --csv`` rows. Adding a per-grasp field
means adding it to :func:`grasp_records` and :func:`grasps_fields` (and to the carrier).

This module maps to and from the carriers' *fields* (plain dicts of arrays and values); the
carriers themselves live in :mod:`planargrasp.results`, which builds them from those fields.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np
import shapely

from planargrasp._conventions import CONVENTIONS
from planargrasp.closure import epsilon, force_closure
from planargrasp.contacts import Contacts
from planargrasp.errors import InputError
from planargrasp.params import PlanParams
from planargrasp.robust import friction_probability, noise_model, normal_tolerance
from planargrasp.shape import Shape

#: Schema of the JSON ``planargrasp sample --json`` writes (a shape and its contacts).
CONTACTS_SCHEMA = "planargrasp.contacts/1"

#: Schema of ``plan --part all --json``: ``{"schema", "plans": [plan records]}``.
PLANS_SCHEMA = "planargrasp.plans/1"

#: Schema of a plan record (:meth:`Plan.to_json`).
PLAN_SCHEMA = "planargrasp.plan/2"

#: The first schema: no per-grasp verdicts nor arc positions, params as the plan() keywords.
PLAN_SCHEMA_V1 = "planargrasp.plan/1"


#: The margins of a grasp, in record order (stored as indexed real columns in a database).
MARGINS = ("epsilon", "epsilon_linf", "min_friction")

#: Per-grasp record keys that hold arrays (JSON text in a CSV cell).
GRASP_ARRAYS = ("indices", "points", "normals", "s", "ring")


# --------------------------------------------------------------------------------------------
# numbers
# --------------------------------------------------------------------------------------------


def num(x) -> float | str:
    """Return a float for JSON: finite as is, else ``"inf"``, ``"-inf"`` or ``"nan"``."""
    x = float(x)
    return x if math.isfinite(x) else ("inf" if x > 0 else "-inf" if x < 0 else "nan")


def real(x) -> float:
    """Read back what :func:`num` wrote (``None``, as SQLite gives NaN, is NaN)."""
    return math.nan if x is None else float(x)


def dumps(value) -> str:
    """Canonical compact JSON text (sorted keys), as stored in a database cell."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


# --------------------------------------------------------------------------------------------
# shape and contacts
# --------------------------------------------------------------------------------------------


def shape_record(shape: Shape) -> dict:
    """Return a shape's identity and outline (exact WKT) as a JSON-ready dict."""
    return {
        "name": shape.name,
        "source": shape.source,
        "units": shape.units,
        "mm_per_unit": shape.mm_per_unit,
        "loader": dict(shape.loader),
        "key": shape.key,
        "wkt": shapely.to_wkt(shape.geometry, rounding_precision=-1),
    }


def shape_from_record(data: Mapping, geometry=None) -> Shape:
    """Build the shape of a :func:`shape_record` (``geometry`` overrides its WKT)."""
    return Shape(
        geometry=shapely.from_wkt(data["wkt"]) if geometry is None else geometry,
        name=data["name"],
        source=data["source"],
        units=data["units"],
        mm_per_unit=data["mm_per_unit"],
        loader=MappingProxyType(dict(data.get("loader") or {})),  # records before 0.6: none
    )


_CONTACT_KEYS = ("points", "normals", "s", "ring", "edge", "ring_length")


def contacts_record(contacts: Contacts) -> dict:
    """Return contacts as a JSON-ready dict (``None`` for positions they do not have)."""
    return {
        name: None if getattr(contacts, name) is None else getattr(contacts, name).tolist()
        for name in _CONTACT_KEYS
    }


def contacts_from_record(data: Mapping) -> Contacts:
    """Build the contacts of a :func:`contacts_record`, normals kept bit for bit."""
    return Contacts(
        points=np.asarray(data["points"], dtype=float).reshape(-1, 2),
        normals=np.asarray(data["normals"], dtype=float).reshape(-1, 2),
        **{k: None if data.get(k) is None else np.asarray(data[k]) for k in _CONTACT_KEYS[2:]},
        unit_normals=True,
    )


# --------------------------------------------------------------------------------------------
# grasps
# --------------------------------------------------------------------------------------------


def grasp_records(grasps, contacts: Contacts, mu: float | None = None) -> list[dict]:
    """Return one JSON-ready dict per grasp, best first.

    Keys: ``rank`` (1-based), ``indices`` (m ints), ``points`` and ``normals`` (m x 2),
    ``s`` and ``ring`` (each finger's arc position and ring, ``None`` for contacts without
    boundary positions), ``force_closure``, ``epsilon``, ``epsilon_linf``, ``min_friction``,
    and with ``mu`` the certified ``normal_tolerance_deg``
    (:func:`planargrasp.robust.normal_tolerance`; derived, not read back); with a fingertip
    gripper the pose, ``fingertips`` (m x 2 fingertip centres).
    """
    g = grasps
    s = None if contacts.s is None else contacts.s[g.indices]
    ring = None if contacts.ring is None else contacts.ring[g.indices]
    tol = None if mu is None else normal_tolerance(g.min_friction, mu)
    return [
        {
            "rank": k + 1,
            "indices": g.indices[k].tolist(),
            "points": g.points[k].tolist(),
            "normals": g.normals[k].tolist(),
            "s": None if s is None else s[k].tolist(),
            "ring": None if ring is None else ring[k].tolist(),
            "force_closure": bool(g.force_closure[k]),
            **{name: num(getattr(g, name)[k]) for name in MARGINS},
            **({} if tol is None else {"normal_tolerance_deg": float(tol[k])}),
            **({} if g.tip_centers is None else {"fingertips": g.tip_centers[k].tolist()}),
            **({} if g.jaw_center is None else {"jaw": jaw_record(g, k)}),
            **(
                {}
                if g.pfc is None
                else {"pfc": {"value": float(g.pfc[k]), "ci": g.pfc_ci[k].tolist()}}
            ),  # fmt: skip
            **({} if g.required_force is None else {"task": task_record(g, k)}),
            **(
                {}
                if g.regions is None or g.jaw_center is None
                else {
                    "jaw_region": jaw_region_record(g.regions[k]),
                    "tolerance": float(g.tolerance[k]),
                }
            ),  # fmt: skip
            **(
                {}
                if g.regions is None or g.jaw_center is not None
                else {
                    "regions": [
                        None if np.isnan(a) else [float(a), float(b)] for a, b in g.regions[k]
                    ],
                    "tolerance": float(g.tolerance[k]),
                }
            ),
        }
        for k in range(len(g))
    ]


def jaw_region_record(region) -> dict:
    """Return a jaw grasp's certified region ``(2, 2)`` as ``{"offset", "angle_deg"}``.

    The lateral-offset interval (shape units) and the closing-angle interval (degrees), both
    relative to the placement; None when the grasp is not force-closure.
    """
    (o_lo, o_hi), (a_lo, a_hi) = (float(v) for v in region[0]), (float(v) for v in region[1])
    if math.isnan(o_lo):
        return {"offset": None, "angle_deg": None}
    return {"offset": [o_lo, o_hi], "angle_deg": [math.degrees(a_lo), math.degrees(a_hi)]}


def task_record(g, k: int) -> dict:
    """Return grasp ``k``'s task answers: forces in N, the payload in kg (inf as ``"inf"``).

    ``contact_forces_n`` are ``(normal, in-plane friction along t = (-n_y, n_x), vertical
    friction)`` per contact, holding the worst task load at the required force.
    """
    return {
        "required_force_n": num(g.required_force[k]),
        "required_low_n": num(g.required_low[k]),
        "holds": None if g.holds is None else bool(g.holds[k]),
        "task_margin": num(g.task_margin[k]),
        "max_payload_kg": num(g.max_payload[k]),
        "contact_forces_n": [[num(v) for v in row] for row in g.contact_forces[k]],
    }


def _task_fields(records) -> dict:
    """Return the Grasps task fields of records that all carry ``task``."""
    if not records or not all(r.get("task") is not None for r in records):
        return {}
    t = [r["task"] for r in records]
    out = {
        "required_force": [real(x["required_force_n"]) for x in t],
        "required_low": [real(x["required_low_n"]) for x in t],
        "task_margin": [real(x["task_margin"]) for x in t],
        "max_payload": [real(x["max_payload_kg"]) for x in t],
        "contact_forces": [[[real(v) for v in row] for row in x["contact_forces_n"]] for x in t],
    }
    out = {k: np.asarray(v, dtype=float) for k, v in out.items()}
    if all(x["holds"] is not None for x in t):
        out["holds"] = np.asarray([x["holds"] for x in t], dtype=bool)
    return out


def jaw_record(g, k: int) -> dict:
    """Return the pose of parallel-jaw grasp ``k``: centre, axis angle (degrees), opening."""
    return {
        "center": g.jaw_center[k].tolist(),
        "theta_deg": float(np.degrees(g.jaw_theta[k])),
        "opening": float(g.jaw_opening[k]),
        "contacts": [g.points[k, :2].tolist(), g.points[k, 2:].tolist()],
    }


def grasps_fields(records: Sequence[Mapping], fingers: int) -> dict[str, np.ndarray]:
    """Return the :class:`~planargrasp.results.Grasps` fields of :func:`grasp_records` rows.

    Rows without ``force_closure`` (schema ``/1``) get ``epsilon > 0``.
    """
    # a parallel-jaw grasp has four contact ends for its two fingers
    m = len(records[0]["indices"]) if records else int(fingers)
    out = {
        "indices": np.asarray([r["indices"] for r in records], dtype=np.int64).reshape(-1, m),
        "points": np.asarray([r["points"] for r in records], dtype=float).reshape(-1, m, 2),
        "normals": np.asarray([r["normals"] for r in records], dtype=float).reshape(-1, m, 2),
        **{name: np.asarray([real(r[name]) for r in records], dtype=float) for name in MARGINS},
    }
    if records and all("force_closure" in r for r in records):
        out["force_closure"] = np.asarray([bool(r["force_closure"]) for r in records])
    out.update(_task_fields(records))
    if records and all(r.get("fingertips") is not None for r in records):
        out["tip_centers"] = np.asarray([r["fingertips"] for r in records], dtype=float)
    if records and all(r.get("pfc") is not None for r in records):
        out["pfc"] = np.asarray([r["pfc"]["value"] for r in records], dtype=float)
        out["pfc_ci"] = np.asarray([r["pfc"]["ci"] for r in records], dtype=float)
    if records and all(r.get("regions") is not None for r in records):
        out["regions"] = np.asarray(
            [[[math.nan, math.nan] if v is None else v for v in r["regions"]] for r in records],
            dtype=float,
        )
        out["tolerance"] = np.asarray([r["tolerance"] for r in records], dtype=float)
    if records and all(r.get("jaw_region") is not None for r in records):
        nan2 = [math.nan, math.nan]
        out["regions"] = np.asarray(
            [[r["jaw_region"]["offset"] or nan2, np.radians(r["jaw_region"]["angle_deg"] or nan2)]
             for r in records], dtype=float)  # fmt: skip
        out["tolerance"] = np.asarray([r["tolerance"] for r in records], dtype=float)
    if records and all(r.get("jaw") is not None for r in records):
        out["jaw_center"] = np.asarray([r["jaw"]["center"] for r in records], dtype=float)
        out["jaw_theta"] = np.radians([r["jaw"]["theta_deg"] for r in records])
        out["jaw_opening"] = np.asarray([r["jaw"]["opening"] for r in records], dtype=float)
    return out


def parameter_lines(p) -> list[tuple[str, object]]:
    """Return the parameters a reader needs: the main ones, then any that are not defaults.

    Shared by the reports (PDF and HTML): ``[(name, value), ...]`` of a :class:`PlanParams`.
    """
    sampling = f"{p.count} contacts" if p.count is not None else f"spacing {p.spacing:g}"
    lines = [
        ("fingers", p.fingers),
        ("mu", f"{p.mu:.6g} (friction angle {p.friction_angle:.4g} deg)"),
        ("sampling", sampling),
        ("method", p.method),
        ("rank by", p.rank_by),
        ("top", p.top),
    ]
    shown = {"fingers", "mu", "count", "spacing", "method", "rank_by", "top"}
    if p.gripper is not None:
        if p.gripper.kind == "parallel_jaw":
            lines[2] = ("contacts", "where the jaws touch (no sampling)")
        shown.add("gripper")
        lines.append(("gripper", p.gripper.describe()))
    for name, value in json.loads(p.identity()).items():
        if name not in shown:
            lines.append((name.replace("_", " "), value))
    return lines


def least_friction_text(value, points, normals, spec: str = ".4g") -> str:
    """Return a grasp's least friction as printed: ``0+`` when it needs some friction.

    ``min_friction`` is the infimum of the coefficients at which the grasp is force-closure;
    0 can mean "at every mu > 0 but not at 0" (two jaws on parallel faces) or "without
    friction too" (four frictionless fingers). The records keep the number; text says which.

    Examples
    --------
    >>> least_friction_text(0.0, [[1, 0], [-1, 0]], [[-1, 0], [1, 0]])
    '0+'
    >>> least_friction_text(0.25, [[1, 0], [-1, 0]], [[-1, 0], [1, 0]], ".2f")
    '0.25'
    """
    value = float(value)
    if value == 0 and not bool(force_closure(points, normals, 0.0, validate=False)):
        return "0+"
    return format(value, spec)


# --------------------------------------------------------------------------------------------
# plans
# --------------------------------------------------------------------------------------------


def plan_record(plan, *, shape: bool = True) -> dict:
    """Return the record of a plan: everything but the all-force-closure arrays.

    ``shape=False`` leaves the shape out (``None``): a database stores it with its part.

    With a friction range (``params.mu_range``) each grasp also has its margins at the top
    of the range, ``epsilon_at_mu_high`` and ``epsilon_linf_at_mu_high``; with a friction
    spread (``params.mu_sigma``) its probability of closure ``pfc_friction`` (derived).
    """
    grasps = grasp_records(plan.grasps, plan.contacts, plan.params.mu)
    if plan.params.pfc is not None:
        p = plan.params
        model = {**noise_model(p.slip_sigma, p.normal_sigma, p.mu, p.mu_sigma or 0.0, "normal",
                               p.pose_sigma), "seed": p.seed}  # fmt: skip
        for record in grasps:
            if "pfc" in record:
                record["pfc"].update(samples=p.pfc, model=model)
    if plan.params.mu_sigma is not None:
        pfc = friction_probability(plan.grasps.min_friction, plan.params.mu, plan.params.mu_sigma)
        for record, value in zip(grasps, pfc, strict=True):
            record["pfc_friction"] = float(value)
    if plan.params.mu_range is not None and len(plan.grasps):
        g, hi = plan.grasps, plan.params.mu_range[1]
        kw = {"center": plan.center, "torque_scale": plan.torque_scale}
        for norm, key in (("l1", "epsilon_at_mu_high"), ("linf", "epsilon_linf_at_mu_high")):
            values = epsilon(g.points, g.normals, hi, norm=norm, **kw)
            for record, value in zip(grasps, values, strict=True):
                record[key] = num(value)
    return {
        "schema": PLAN_SCHEMA,
        "planargrasp": plan.version,
        "conventions": dict(plan.conventions),
        "params": plan.params.to_json(),
        "stats": plan.stats.to_json(),
        "center": plan.center.tolist(),
        "torque_scale": plan.torque_scale,
        "shape": None if plan.shape is None or not shape else shape_record(plan.shape),
        "contacts": contacts_record(plan.contacts),
        "usable": None if plan.usable is None else plan.usable.tolist(),
        "run": plan.run.to_json(),
        "grasps": grasps,
        **({} if plan.refined is None else {"refined": plan.refined.to_json()}),
    }


def plan_fields(data: Any) -> dict[str, Any]:
    """Return the :class:`~planargrasp.results.Plan` fields of a plan record (``/2`` or ``/1``).

    ``grasps`` and ``stats`` come back as plain dicts for the caller to wrap.
    """
    schema = data.get("schema") if isinstance(data, dict) else None
    if schema not in (PLAN_SCHEMA, PLAN_SCHEMA_V1):
        got = schema if isinstance(data, dict) else type(data).__name__
        raise InputError(
            f"data: expected a plan with schema {PLAN_SCHEMA!r} (or {PLAN_SCHEMA_V1!r}), "
            f"got {got!r}"
        )
    try:
        if schema == PLAN_SCHEMA:
            params = PlanParams.from_json(data["params"])
        else:
            params = params_from_v1(data["params"])
        stats = dict(data["stats"])
        return {
            "contacts": contacts_from_record(data["contacts"]),
            "grasps": grasps_fields(data["grasps"], params.fingers),
            "params": params,
            "stats": stats,
            "center": np.asarray(data["center"], dtype=float),
            "torque_scale": float(data["torque_scale"]),
            "conventions": dict(data["conventions"]),
            "shape": shape_from_record(data["shape"]) if data.get("shape") else None,
            "usable": None if data.get("usable") is None else np.asarray(data["usable"], bool),
            "version": str(data.get("planargrasp", "unknown")),
            "refined": data.get("refined"),
            "run": data.get("run"),
        }
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"data: not a complete {schema} plan record ({exc!r})") from None


def params_from_v1(params: Mapping) -> PlanParams:
    """Read the ``params`` of a ``planargrasp.plan/1`` record (the 0.1 plan() keywords).

    ``/1`` wrote the count of contacts sampled as ``count`` even with ``spacing``, never its
    seed (0 unless the caller gave another) nor ``approach_length``.
    """
    options = {
        k: v
        for k, v in params.items()
        if k not in ("friction_angle_deg", "chunk") and v is not None
    }
    if options.get("spacing") is not None:
        options.pop("count", None)
    return PlanParams(**options)


def plan_result_record(record: Mapping) -> dict:
    """Return the part of a plan record a database stores per result: all but shape and grasps."""
    return {k: v for k, v in record.items() if k not in ("shape", "grasps")}


# --------------------------------------------------------------------------------------------
# tables: plan --csv, database export rows
# --------------------------------------------------------------------------------------------


#: Per-finger CSV columns, each followed by the finger's number: ``i0 x0 y0 nx0 ny0 s0 ring0``.
FINGER_COLUMNS = ("i", "x", "y", "nx", "ny", "s", "ring")


def finger_columns(fingers: int) -> list[str]:
    """Return the per-finger CSV column names for ``fingers`` fingers."""
    return [f"{c}{j}" for j in range(fingers) for c in FINGER_COLUMNS]


def finger_cells(grasp: Mapping, fingers: int) -> list:
    """Return a grasp record's per-finger CSV cells, blank past its own finger count."""
    m = len(grasp["indices"])
    cells: list = []
    for j in range(fingers):
        if j >= m:
            cells += [""] * len(FINGER_COLUMNS)
            continue
        cells += [
            grasp["indices"][j],
            *map(repr, grasp["points"][j]),
            *map(repr, grasp["normals"][j]),
            "" if grasp["s"] is None else repr(grasp["s"][j]),
            "" if grasp["ring"] is None else grasp["ring"][j],
        ]
    return cells


def finger_values(row: Mapping[str, str]) -> dict:
    """Read the per-finger cells of a CSV row back into grasp-record arrays."""
    out: dict[str, Any] = {"indices": [], "points": [], "normals": [], "s": [], "ring": []}
    j = 0
    while row.get(f"i{j}", "") != "":
        out["indices"].append(int(row[f"i{j}"]))
        out["points"].append([float(row[f"x{j}"]), float(row[f"y{j}"])])
        out["normals"].append([float(row[f"nx{j}"]), float(row[f"ny{j}"])])
        out["s"].append(None if row[f"s{j}"] == "" else float(row[f"s{j}"]))
        out["ring"].append(None if row[f"ring{j}"] == "" else int(row[f"ring{j}"]))
        j += 1
    for key in ("s", "ring"):
        if any(v is None for v in out[key]):
            out[key] = None
    return out


def plan_csv(record: Mapping, fingers: int | None = None) -> tuple[list[str], list[list]]:
    """Header and rows of ``plan --csv``: one row per grasp, per-finger columns.

    Columns: ``part``, ``units`` (of every length), ``fingers``, ``mu``, ``rank``,
    ``force_closure``, the margins, ``normal_tolerance_deg``, then for each finger j
    ``ij xj yj nxj nyj sj ringj``, and with a fingertip gripper ``tipxj tipyj`` (the pose; a
    parallel jaw: ``jaw_x jaw_y jaw_theta_deg jaw_opening``)
    (floats written with ``repr``: exact). The plan's JSON record says the rest (conventions,
    every parameter).
    """
    shape, params = record.get("shape") or {}, record["params"]
    if fingers is not None:
        m = fingers
    else:  # the most contacts of a grasp (a parallel jaw's four contact ends)
        m = max((len(g["indices"]) for g in record["grasps"]), default=params["fingers"])
    head = ["part", "units", "fingers", "mu", "rank", "force_closure", *MARGINS,
            "normal_tolerance_deg", *finger_columns(m)]  # fmt: skip
    part = [shape.get("name", "contacts"), shape.get("units") or "", params["fingers"],
            repr(params["mu"])]  # fmt: skip
    rows = [
        [*part, g["rank"], int(g["force_closure"]), *(repr(real(g[k])) for k in MARGINS),
         repr(g.get("normal_tolerance_deg", math.nan)), *finger_cells(g, m)]
        for g in record["grasps"]
    ]  # fmt: skip
    if any(g.get("fingertips") is not None for g in record["grasps"]):
        head += tip_columns(m)
        for row, g in zip(rows, record["grasps"], strict=True):
            row += tip_cells(g, m)
    if any(g.get("jaw") is not None for g in record["grasps"]):
        head += list(JAW_COLUMNS)
        for row, g in zip(rows, record["grasps"], strict=True):
            row += jaw_cells(g)
    if any(g.get("task") is not None for g in record["grasps"]):
        head += list(TASK_COLUMNS)
        for row, g in zip(rows, record["grasps"], strict=True):
            t = g.get("task") or {}
            row += [repr(real(t[c])) if c in t and c != "holds" else
                    ("" if t.get("holds") is None else int(t["holds"])) if c == "holds" else ""
                    for c in TASK_COLUMNS]  # fmt: skip
    return head, rows


#: The task columns of ``plan --csv`` (forces in N, the payload in kg).
TASK_COLUMNS = ("required_force_n", "required_low_n", "holds", "task_margin", "max_payload_kg")


#: The pose columns of a parallel-jaw grasp in ``plan --csv``.
JAW_COLUMNS = ("jaw_x", "jaw_y", "jaw_theta_deg", "jaw_opening")


def jaw_cells(grasp: Mapping) -> list:
    """Return a grasp record's parallel-jaw pose cells (blank without a jaw pose)."""
    jaw = grasp.get("jaw")
    if jaw is None:
        return [""] * len(JAW_COLUMNS)
    return [*map(repr, jaw["center"]), repr(jaw["theta_deg"]), repr(jaw["opening"])]


def tip_columns(fingers: int) -> list[str]:
    """Per-finger columns of the fingertip pose: ``tipx0 tipy0 tipx1 ...``."""
    return [f"tip{c}{j}" for j in range(fingers) for c in ("x", "y")]


def tip_cells(grasp: Mapping, fingers: int) -> list:
    """Return a grasp record's fingertip-centre cells (blank without a pose, past its m)."""
    tips = grasp.get("fingertips")
    cells: list = []
    for j in range(fingers):
        if tips is None or j >= len(tips):
            cells += ["", ""]
        else:
            cells += [repr(tips[j][0]), repr(tips[j][1])]
    return cells


#: The optional answers of an export row (None when the plan did not ask for them): the
#: probability of closure and its 95 % interval, the certified region's radius (``tolerance``)
#: and the per-finger arc intervals (``regions``) or a jaw's offset and angle intervals.
OPTIONAL_EXPORT = ("pfc", "pfc_ci", "tolerance", "regions", "jaw_region")

#: Keys of a database export row, in order: the part, the parameter set, the grasp record.
#: The task answers of an export row (None without a task): N, bool, ratio, kg.
TASK_EXPORT = ("required_force_n", "holds", "task_margin", "max_payload_kg")

EXPORT_KEYS = (
    "part",
    "part_key",
    "units",
    "paramset_id",
    "params_key",
    "params",
    "planargrasp",
    "rank",
    "indices",
    "points",
    "normals",
    "s",
    "ring",
    "force_closure",
    *MARGINS,
    "normal_tolerance_deg",
    "fingertips",
    "jaw",
    *TASK_EXPORT,
    *OPTIONAL_EXPORT,
)
EXPORT_INT = frozenset({"paramset_id", "rank"})
EXPORT_FLOAT = frozenset(MARGINS)


def export_row(part: Mapping, paramset: Mapping, grasp: Mapping) -> dict:
    """One export row: ``part`` (name, key, units), ``paramset`` and a grasp record."""
    return {
        "part": part["name"],
        "part_key": part["key"],
        "units": part["units"],
        "paramset_id": paramset["paramset_id"],
        "params_key": paramset["params_key"],
        "params": paramset["params"],
        "planargrasp": paramset["planargrasp"],
        **{k: grasp[k] for k in ("rank", *GRASP_ARRAYS, "force_closure")},
        **{k: real(grasp[k]) for k in MARGINS},
        "normal_tolerance_deg": grasp.get("normal_tolerance_deg"),
        "fingertips": grasp.get("fingertips"),
        "jaw": grasp.get("jaw"),
        **_task_export(grasp.get("task")),
        "pfc": None if grasp.get("pfc") is None else float(grasp["pfc"]["value"]),
        "pfc_ci": None if grasp.get("pfc") is None else [float(v) for v in grasp["pfc"]["ci"]],
        **{k: grasp.get(k) for k in ("tolerance", "regions", "jaw_region")},
    }


def _task_export(task) -> dict:
    """Return the :data:`TASK_EXPORT` cells of a grasp record's ``task`` (None without one)."""
    if task is None:
        return dict.fromkeys(TASK_EXPORT)
    return {"holds": task["holds"], **{k: real(task[k]) for k in TASK_EXPORT if k != "holds"}}


#: The CSV export's columns before the per-finger ones (the params as JSON text, and its
#: fingers and mu on their own for filtering).
EXPORT_CSV_HEAD = (
    "part", "part_key", "units", "paramset_id", "params_key", "planargrasp", "fingers", "mu",
    "params", "rank", "force_closure", *MARGINS, "normal_tolerance_deg",
)  # fmt: skip


def export_csv(rows: Sequence[Mapping]) -> tuple[list[str], list[list]]:
    """Header and rows of a CSV export: the columns of ``plan --csv``, flat, per finger.

    Rows with fewer fingers than the most leave the extra finger columns blank.
    """
    m = max((len(r["indices"]) for r in rows), default=0)
    out = []
    for r in rows:
        params = r["params"]
        margins = [repr(float(r[k])) for k in MARGINS]
        tol = r["normal_tolerance_deg"]
        head = [r["part"], r["part_key"], r["units"] or "", r["paramset_id"], r["params_key"],
                r["planargrasp"], params["fingers"], repr(params["mu"]), dumps(params),
                r["rank"], int(r["force_closure"]), *margins,
                "" if tol is None else repr(tol)]  # fmt: skip
        out.append([*head, *finger_cells(r, m)])
    tips = any(r.get("fingertips") is not None for r in rows)
    jaws = any(r.get("jaw") is not None for r in rows)
    tasks = any(r.get("required_force_n") is not None for r in rows)
    extra = _optional_csv_columns(rows, m)
    for row, r in zip(out, rows, strict=True):
        row += (tip_cells(r, m) if tips else []) + (jaw_cells(r) if jaws else [])
        if tasks:
            row += ["" if r.get(k) is None else int(r[k]) if k == "holds" else repr(float(r[k]))
                    for k in TASK_EXPORT]  # fmt: skip
        cells = _optional_csv_cells(r, m)
        row += [cells.get(c, "") for c in extra]
    head = [*EXPORT_CSV_HEAD, *finger_columns(m)]
    return [*head, *(tip_columns(m) if tips else []), *(JAW_COLUMNS if jaws else ()),
            *(TASK_EXPORT if tasks else ()), *extra], out  # fmt: skip


def _optional_csv_cells(r: Mapping, m: int) -> dict[str, str]:
    """Return the CSV cells of a row's :data:`OPTIONAL_EXPORT` answers, by column."""
    cells: dict[str, str] = {}
    if r.get("pfc") is not None:
        cells.update(pfc=repr(r["pfc"]), pfc_ci_low=repr(r["pfc_ci"][0]),
                     pfc_ci_high=repr(r["pfc_ci"][1]))  # fmt: skip
    if r.get("tolerance") is not None:
        cells["tolerance"] = repr(float(r["tolerance"]))
    if r.get("regions") is not None:
        cells["regions"] = "1"
    for j, interval in enumerate(r.get("regions") or []):
        if interval is not None:
            cells[f"region_lo{j}"], cells[f"region_hi{j}"] = map(repr, interval)
    jr = r.get("jaw_region")
    if jr is not None:  # a jaw grasp that is not force-closure has no region: blank cells
        cells["jaw_region"] = "1"
        for k in ("offset", "angle_deg"):
            if jr[k] is not None:
                cells[f"jaw_{k}_lo"], cells[f"jaw_{k}_hi"] = map(repr, jr[k])
    return cells


def _optional_csv_columns(rows: Sequence[Mapping], m: int) -> list[str]:
    """Return the CSV columns of the optional answers some row carries, in a fixed order."""
    present: set[str] = set()
    for r in rows:
        present.update(_optional_csv_cells(r, m))
    order = ["pfc", "pfc_ci_low", "pfc_ci_high", "tolerance", "regions",
             *(f"region_{e}{j}" for j in range(m) for e in ("lo", "hi")), "jaw_region",
             *(f"jaw_{k}_{e}" for k in ("offset", "angle_deg") for e in ("lo", "hi"))]  # fmt: skip
    return [c for c in order if c in present]


def _optional_from_csv(row: Mapping[str, str], m: int) -> dict:
    """Read back the cells :func:`_optional_csv_cells` wrote (None where blank)."""

    def cell(k):
        return None if row.get(k, "") == "" else float(row[k])

    def pair(lo, hi):
        return None if cell(lo) is None else [cell(lo), cell(hi)]

    out: dict[str, Any] = {
        "pfc": cell("pfc"),
        "pfc_ci": pair("pfc_ci_low", "pfc_ci_high"),
        "tolerance": cell("tolerance"),
        "regions": None,
        "jaw_region": None,
    }
    if row.get("regions", "") != "":
        out["regions"] = [pair(f"region_lo{j}", f"region_hi{j}") for j in range(m)]
    if row.get("jaw_region", "") != "":
        out["jaw_region"] = {k: pair(f"jaw_{k}_lo", f"jaw_{k}_hi") for k in ("offset", "angle_deg")}
    return out


def export_from_csv(row: Mapping[str, str]) -> dict:
    """Decode one CSV export row (as :func:`export_csv` wrote it) into an export row."""
    out: dict[str, Any] = {
        "part": row["part"],
        "part_key": row["part_key"],
        "units": row["units"] or None,
        "paramset_id": int(row["paramset_id"]),
        "params_key": row["params_key"],
        "params": json.loads(row["params"]),
        "planargrasp": row["planargrasp"],
        "rank": int(row["rank"]),
        **finger_values(row),
        "force_closure": bool(int(row["force_closure"])),
        **{k: float(row[k]) for k in MARGINS},
        "normal_tolerance_deg": None
        if row["normal_tolerance_deg"] == ""
        else float(row["normal_tolerance_deg"]),
        "fingertips": None,
        "jaw": None,
    }
    if row.get("jaw_x", "") != "":
        out["jaw"] = {
            "center": [float(row["jaw_x"]), float(row["jaw_y"])],
            "theta_deg": float(row["jaw_theta_deg"]),
            "opening": float(row["jaw_opening"]),
            "contacts": [out["points"][:2], out["points"][2:]],
        }
    if row.get("tipx0", "") != "":
        out["fingertips"] = [
            [float(row[f"tipx{j}"]), float(row[f"tipy{j}"])] for j in range(len(out["indices"]))
        ]
    for k in TASK_EXPORT:
        cell = row.get(k, "")
        out[k] = None if cell == "" else bool(int(cell)) if k == "holds" else float(cell)
    out.update(_optional_from_csv(row, len(out["indices"])))
    return {k: out[k] for k in EXPORT_KEYS}


_TASK_FLOATS = (*(k for k in TASK_EXPORT if k != "holds"), "tolerance")


def export_json(row: Mapping) -> dict:
    """One export row for a JSON file (margins and task numbers as :func:`num` writes them)."""
    floats = {k: num(row[k]) for k in _TASK_FLOATS if row.get(k) is not None}
    return {**row, **{k: num(row[k]) for k in MARGINS}, **floats}


def export_from_json(row: Mapping) -> dict:
    """Read back :func:`export_json` (rows of older exports get no task: None)."""
    floats = {k: real(row[k]) if row.get(k) is not None else None for k in _TASK_FLOATS}
    absent = dict.fromkeys((*TASK_EXPORT, *OPTIONAL_EXPORT))
    return {**absent, **row, **{k: real(row[k]) for k in MARGINS}, **floats}


__all__ = [
    "CONTACTS_SCHEMA",
    "CONVENTIONS",
    "EXPORT_KEYS",
    "MARGINS",
    "PLANS_SCHEMA",
    "PLAN_SCHEMA",
    "PLAN_SCHEMA_V1",
    "contacts_from_record",
    "contacts_record",
    "dumps",
    "export_csv",
    "export_from_csv",
    "export_from_json",
    "export_json",
    "export_row",
    "finger_cells",
    "finger_columns",
    "finger_values",
    "grasp_records",
    "grasps_fields",
    "num",
    "params_from_v1",
    "plan_csv",
    "plan_fields",
    "plan_record",
    "plan_result_record",
    "real",
    "shape_from_record",
    "shape_record",
    "jaw_cells",
    "jaw_record",
    "jaw_region_record",
    "tip_cells",
    "tip_columns",
]
