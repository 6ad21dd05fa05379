"""The page of an HTML report: the facts, the picture, the filters, the table, the data.

Each plan is one ``<section class="plan">`` whose element ids start with its prefix
(``p1-``, ``p2-``, ...: a sheet of parts gives one section each). Every string from the plan
(the part's name and source, notes, conventions) is escaped.
"""

from __future__ import annotations

import math
from html import escape

import numpy as np

from planargrasp._records import parameter_lines
from planargrasp._report_text import task_words
from planargrasp._version import __version__
from planargrasp.report_html._compare import check_comparable, compare_html
from planargrasp.report_html._filter import hand_text, kind_attrs, plans_filter_html
from planargrasp.report_html._script import PLANS_SCRIPT, SCRIPT, STYLE
from planargrasp.report_html._svg import grasp_svg
from planargrasp.report_html._table import columns, records_json, table_html, title_of

__all__ = ["page_html"]

#: No request of any kind: no script, style, font or image from anywhere but the page itself.
CSP = "default-src 'none'; style-src 'unsafe-inline'; script-src 'unsafe-inline'; img-src data:"


def _g(x) -> str:
    return f"{x:.6g}" if isinstance(x, float) else str(x)


def _facts(plan, unit: str) -> str:
    """Return the part, the torque reference, the parameters and the search as a list."""
    shape, st = plan.shape, plan.stats
    items = []
    if shape is not None:
        x0, y0, x1, y1 = shape.bounds
        mm = "unknown" if shape.mm_per_unit is None else f"{shape.mm_per_unit:.6g}"
        items += [
            ("source", shape.source),
            ("units", unit),
            ("mm per unit", mm),
            ("size (w x h)", f"{x1 - x0:.6g} x {y1 - y0:.6g} {unit}"),
            ("area", f"{shape.area:.6g} {unit}^2"),
            ("holes", sum(len(q.interiors) for q in shape.parts)),
        ]
    items += [
        ("torque reference", "({:.6g}, {:.6g}) {}".format(*(c + 0.0 for c in plan.center), unit)),
        ("torque scale rho", f"{plan.torque_scale:.6g} {unit}"),
    ]
    items += [(name, task_words(plan.params.task) if name == "task" else _g(value))
              for name, value in parameter_lines(plan.params)]  # fmt: skip
    if plan.params.gripper is None:
        items.append(("gripper", "points"))
    items += [
        ("contact sets", f"{st.candidates:,}" + (f" (sample of {st.total_sets:,})"
                                                 if st.sampled else "")),
        ("force-closure sets", f"{st.force_closure:,}"),
        ("contacts", f"{st.contacts} ({st.usable_contacts} usable)"),
    ]  # fmt: skip
    items += [("note", note) for note in st.notes]
    rows = "".join(f"<dt>{escape(str(k))}</dt><dd>{escape(str(v))}</dd>" for k, v in items)
    return f'<dl class="facts">{rows}</dl>'


def _filters(plan, cols, prefix: str) -> str:
    """Return the filter form (hidden until the script shows it: it needs the script)."""
    g = plan.grasps
    finite = g.min_friction[np.isfinite(g.min_friction)]
    top = max(1.0, 2 * plan.params.mu, float(finite.max()) if len(finite) else 0.0)
    top = math.ceil(top * 10) / 10
    parts = [
        f'<label>friction mu <input type="range" id="{prefix}mu-slider" min="0" '
        f'max="{top:g}" step="0.01" value="{top:g}"></label>',
        f'<label>holds at mu <input type="number" id="{prefix}mu" min="0" step="any" '
        f'placeholder="any"></label>',
    ]
    for c in cols:
        if c.filter is None:
            continue
        word = "at least" if c.filter == "min" else "at most"
        unit = "" if c.unit in ("", "-") else f" [{escape(c.unit)}]"
        parts.append(
            f'<label>{escape(c.header)} {word}{unit} <input type="number" step="any" '
            f'data-key="{c.key}" data-op="{c.filter}" placeholder="any"></label>'
        )
    parts.append('<button type="reset">clear</button>')
    parts.append(f'<output id="{prefix}status"></output>')
    return f'<form class="filters" id="{prefix}filters" hidden>{"".join(parts)}</form>'


def _legend(plan) -> str:
    g = plan.grasps
    what = ["red dots: fingers (numbered)", "orange wedges: friction cones",
            "arrows: inward normals", "grey dots: sampled contacts",
            "cross: torque reference"]  # fmt: skip
    if g.tip_centers is not None:
        what.append("green disks: fingertips")
    if g.jaw_center is not None:
        how = "closed" if getattr(plan.params.gripper, "internal", False) else "open"
        what.append(
            "green bars: jaw pads at contact (dashed, with the highlighted grasp: "
            f"where they come down, {how})"
        )
    if g.regions is not None and g.jaw_center is None:
        what.append("thick green: certified contact regions")
    return (f'<p class="legend">{escape("; ".join(what))}. The best grasp is drawn strongly, '
            "the others faintly; a rank in the table links to its grasp.</p>")  # fmt: skip


def _section(plan, top, index: int, view=None, title=None) -> str:
    """Return one plan's section (its heading ``title``, default the part's name)."""
    prefix = f"p{index + 1}-"
    shape = plan.shape
    name = shape.name if shape is not None else "contacts"
    unit = (shape.units if shape is not None else None) or "units"
    n = len(plan.grasps) if top is None else min(top, len(plan.grasps))
    cols = columns(plan, unit)
    titles = [title_of(plan, k, unit) for k in range(n)]
    conventions = "".join(f"<dt>{escape(k)}</dt><dd>{escape(v)}</dd>"
                          for k, v in plan.conventions.items())  # fmt: skip
    return "\n".join([
        f'<section class="plan" id="{prefix}plan" data-prefix="{prefix}"'
        f"{kind_attrs(plan.params.fingers, hand_text(plan.params.gripper, unit))}>",
        f"<h1>{escape(title or 'planargrasp report: ' + name)}</h1>",
        _facts(plan, unit),
        f"<h2>The part and its top {n} grasps (in {escape(unit)}, y up)</h2>",
        grasp_svg(plan, n, titles, prefix=prefix, unit=unit, view=view),
        _legend(plan),
        f"<h2>Grasps ({n} of {len(plan.grasps)}, best first)</h2>",
        _filters(plan, cols, prefix),
        table_html(plan, cols, n, prefix),
        f'<p><button type="button" id="{prefix}copy" disabled hidden>copy the selected '
        f'grasp\'s record (JSON)</button> <output id="{prefix}copied"></output></p>',
        f'<pre class="detail" id="{prefix}detail" hidden>Click a row or a grasp to select '
        "it.</pre>",
        f'<div class="tooltip" id="{prefix}tip" hidden></div>',
        f'<details><summary>Conventions</summary><dl class="facts">{conventions}</dl></details>',
        f'<script type="application/json" id="{prefix}data">{records_json(plan, n, unit)}'
        "</script>",
        "</section>",
    ])  # fmt: skip


def page_html(
    plans, top=None, compare: bool = False, header: str = "", titles=None, title=None
) -> str:
    """Return the whole page for ``plans`` (a list of Plan), their best ``top`` grasps each.

    Parameters
    ----------
    plans : list of Plan
    top : int, optional
        Grasps drawn and listed per plan (default all).
    compare : bool, default False
        Two to four plans of one part: a compare section first (the plans side by side), and
        every picture of the page in the same view box (the same scale).
    header : str, default ""
        HTML put first in the body (a site's navigation).
    titles : list of str, optional
        Each section's heading (default ``planargrasp report: NAME``).
    title : str, optional
        The document's title (default from the parts' names).

    Returns
    -------
    str
        One HTML document: inline style, inline SVG, inline script, no external reference.
    """
    names = ", ".join(p.shape.name if p.shape is not None else "contacts" for p in plans)
    if compare and plans:
        names = f"{plans[0].shape.name if plans[0].shape is not None else 'contacts'} compared"
    view, head = None, []
    kinds = [(p.params.fingers, hand_text(p.params.gripper, _unit(p))) for p in plans]
    choose = plans_filter_html(kinds)
    if compare:
        check_comparable(plans)
        section, view = compare_html(plans, top, _unit(plans[0]), choose)
        head = [section]
    elif choose:
        head = [choose]
    titles = titles or [None] * len(plans)
    pairs = enumerate(zip(plans, titles, strict=True))
    sections = (
        [header] * bool(header)
        + head
        + [_section(plan, top, i, view, title) for i, (plan, title) in pairs]
    )
    script = SCRIPT + PLANS_SCRIPT if choose.startswith("<form") else SCRIPT
    return document(title or "planargrasp report: " + names, sections, STYLE, script)


def _unit(plan) -> str:
    return (plan.shape.units if plan.shape is not None else None) or "units"


def document(title: str, body: list[str], style: str, script: str) -> str:
    """Return one self-contained page: the head (CSP, no request), ``body``, the script."""
    return "\n".join([
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f'<meta http-equiv="Content-Security-Policy" content="{CSP}">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f'<meta name="generator" content="planargrasp {escape(__version__)}">',
        f"<title>{escape(title)}</title>",
        f"<style>{style}</style></head><body>",
        *body,
        f"<script>{script}</script>",
        "</body></html>",
        "",
    ])  # fmt: skip
