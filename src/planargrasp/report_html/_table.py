"""The table of an HTML report: named columns with units, one row per grasp, and its records.

Every cell carries its exact value in ``data-v`` (Python's shortest round-trip ``repr`` of the
float, ``Infinity``/``NaN`` for the others) for sorting and filtering, and shows it rounded as
the command line prints it (least friction ``0+`` when the grasp needs some friction).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from html import escape

import numpy as np

from planargrasp._records import jaw_region_record, least_friction_text
from planargrasp.robust import normal_tolerance

__all__ = ["Column", "columns", "records_json", "table_html", "title_of"]


@dataclass(frozen=True)
class Column:
    """One column: its key, header, unit, and which way its filter goes.

    Parameters
    ----------
    key : str
        Name (the ``data-key`` of the header).
    header : str
        What the header says.
    unit : str
        Its unit (``"-"``: a pure number; ``""``: not a number).
    cells : callable
        ``cells(k)`` returns grasp ``k``'s ``(shown text, sort value)``.
    filter : {"min", "max", None}
        A threshold the page offers: keep rows at least (``"min"``) or at most (``"max"``) it.
    """

    key: str
    header: str
    unit: str
    cells: object
    filter: str | None = None


def value_text(x) -> str:
    """Return a value as ``data-v``: ``repr`` of a finite float, else ``Infinity``/``NaN``.

    Examples
    --------
    >>> value_text(0.1), value_text(float("inf")), value_text(3), value_text(True)
    ('0.1', 'Infinity', '3', '1')
    """
    if isinstance(x, bool | np.bool_):
        return "1" if x else "0"
    if isinstance(x, int | np.integer):
        return str(int(x))
    x = float(x)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "Infinity" if x > 0 else "-Infinity"
    return repr(x)


def _g4(x, spec=".4g") -> str:
    x = float(x)
    if math.isnan(x):
        return "nan"
    return "inf" if math.isinf(x) else format(x, spec)


def _number(values, spec=".4g"):
    return lambda k: (_g4(values[k], spec), values[k])


def columns(plan, unit: str) -> list[Column]:
    """Return the columns for a plan's grasps: those its fields and its gripper carry.

    Parameters
    ----------
    plan : Plan
    unit : str
        The unit of the part's lengths (shown in the headers).
    """
    g, p = plan.grasps, plan.params
    tol = normal_tolerance(g.min_friction, p.mu) if len(g) else np.zeros(0)
    cols = [
        Column("rank", "rank", "", lambda k: (str(k + 1), k + 1)),
        Column(
            "contacts",
            "contacts",
            "index",
            lambda k: (
                " ".join(map(str, g.indices[k])),
                " ".join(f"{i:06d}" for i in g.indices[k]),
            ),
        ),
        Column("epsilon", "epsilon (L1)", "-", _number(g.epsilon), "min"),
        Column("epsilon_linf", "epsilon (Linf)", "-", _number(g.epsilon_linf), "min"),
        Column(
            "min_friction", "least friction", "mu", lambda k: (_least(g, k), g.min_friction[k])
        ),  # fmt: skip
        Column("normal_tolerance", "normal tolerance", "deg", _number(tol, ".3g"), "min"),
    ]
    if g.tolerance is not None:
        cols.append(Column("tolerance", "region tolerance", unit, _number(g.tolerance), "min"))
    if g.pfc is not None:
        cols.append(Column("pfc", "P(closure)", "-", _number(g.pfc, ".3f"), "min"))
    if g.jaw_center is not None:
        c, th, w = g.jaw_center, np.degrees(g.jaw_theta), g.jaw_opening
        cols += [
            Column("jaw_x", "jaw centre x", unit, _number(c[:, 0])),
            Column("jaw_y", "jaw centre y", unit, _number(c[:, 1])),
            Column("jaw_theta", "closing axis", "deg", _number(th)),
            Column("jaw_opening", "opening", unit, _number(w)),
        ]
    if g.jaw_center is not None and g.regions is not None:
        cols += _jaw_region_columns(g, unit)
    cols += _task_columns(g)
    return cols


def _jaw_region_columns(g, unit: str) -> list[Column]:
    """Return a jaw region's two columns: its offset and angle intervals (as the record's).

    Shown ``[lo, hi]``; sorted by the interval's width. ``-``: no region (not force-closure).
    """
    records = [jaw_region_record(g.regions[k]) for k in range(len(g))]

    def cells(name):
        def cell(k):
            lo_hi = records[k][name]
            if lo_hi is None:
                return "-", math.nan
            return f"[{_g4(lo_hi[0])}, {_g4(lo_hi[1])}]", lo_hi[1] - lo_hi[0]

        return cell

    return [Column("jaw_offsets", "offset interval", unit, cells("offset")),
            Column("jaw_angles", "angle interval", "deg", cells("angle_deg"))]  # fmt: skip


def _task_columns(g) -> list[Column]:
    """Return the task's columns: required force, margin, verdict (none without a task)."""
    force = getattr(g, "required_force", None)
    if force is None:
        return []
    cols = [Column("required_force", "required force", "N", _number(force), "max")]
    margin = getattr(g, "task_margin", None)
    if margin is not None and not np.isnan(margin).all():
        cols.append(Column("task_margin", "margin", "-", _number(margin, ".3g"), "min"))
    holds = getattr(g, "holds", None)
    if holds is not None:
        cols.append(Column("holds", "holds", "", lambda k: ("yes" if holds[k] else "no",
                                                            bool(holds[k]))))  # fmt: skip
    return cols


def _least(g, k) -> str:
    """Least friction as the command line prints it (``0+``: it needs some friction)."""
    if g.min_friction[k] != g.min_friction[k]:
        return "nan"
    return least_friction_text(g.min_friction[k], g.points[k], g.normals[k])


def title_of(plan, k: int, unit: str) -> str:
    """Return grasp ``k``'s one-line summary (the SVG's ``<title>``, a tooltip without script)."""
    g = plan.grasps
    pts = " ".join(f"({x:.4g}, {y:.4g})" for x, y in g.points[k])
    text = (f"grasp #{k + 1}: epsilon {_g4(g.epsilon[k])}, epsilon_linf "
            f"{_g4(g.epsilon_linf[k])}, least friction {_least(g, k)}; "
            f"contacts {pts} {unit}")  # fmt: skip
    force = getattr(g, "required_force", None)
    if force is not None:
        text += f"; required force {_g4(force[k])} N"
    return text


def table_html(plan, cols: list[Column], n: int, prefix: str = "") -> str:
    """Return the table of the first ``n`` grasps: a header per column, a row per grasp.

    Rows have ids ``{prefix}r{rank}``; the rank links to the grasp in the picture
    (``#{prefix}g{rank}``, which the page's style highlights without script).
    """
    heads = []
    for c in cols:
        unit = f' <span class="unit">[{escape(c.unit)}]</span>' if c.unit else ""
        kind = "text" if c.key == "contacts" else "num"
        heads.append(f'<th scope="col" data-key="{c.key}" data-type="{kind}">'
                     f"{escape(c.header)}{unit}</th>")  # fmt: skip
    rows = []
    for k in range(n):
        cells = []
        for c in cols:
            text, value = c.cells(k)
            v = escape(value) if isinstance(value, str) else value_text(value)
            shown = escape(text)
            if c.key == "rank":
                shown = f'<a href="#{prefix}g{k + 1}">{shown}</a>'
            cells.append(f'<td data-v="{v}">{shown}</td>')
        rows.append(f'<tr id="{prefix}r{k + 1}" data-rank="{k + 1}">' + "".join(cells) + "</tr>")
    if not rows:
        rows.append(f'<tr><td colspan="{len(cols)}">no force-closure grasp found</td></tr>')
    return (f'<table class="grasps" id="{prefix}table"><thead><tr>{"".join(heads)}</tr></thead>'
            f'<tbody>{"".join(rows)}</tbody></table>')  # fmt: skip


def _finite(value):
    """Replace non-finite floats by their names, recursively (JSON has no inf nor NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def records_json(plan, n: int, unit: str) -> str:
    r"""Return the page's data: the first ``n`` grasp records of ``Plan.to_json()``, the units.

    Keys sorted, no spaces, and ``<``, ``>``, ``&`` written as ``\u003c`` ... so the text is
    safe inside ``<script type="application/json">``.
    """
    mm = None if plan.shape is None else plan.shape.mm_per_unit
    data = {
        "grasps": plan.to_json()["grasps"][:n],
        "least": [_least(plan.grasps, k) for k in range(n)],
        "mm_per_unit": mm,
        "unit": unit,
    }
    text = json.dumps(_finite(data), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
