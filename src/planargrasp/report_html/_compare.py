"""The compare view of an HTML report: two to four plans of one part side by side, one scale.

Every panel is the part and a plan's best grasps drawn in one shared view box (the union of
the plans' own), so a unit of the part is the same length on screen in each panel; a table
under the panels gives each plan's parameters that differ and its best grasp's numbers.
"""

from __future__ import annotations

from html import escape

from planargrasp._records import parameter_lines
from planargrasp.errors import InputError
from planargrasp.report_html._filter import hand_text, kind_attrs
from planargrasp.report_html._svg import grasp_svg, union_view, view_box
from planargrasp.report_html._table import _g4, _least, title_of, value_text

__all__ = ["PANEL_GRASPS", "check_comparable", "compare_html", "plan_labels"]

#: Grasps drawn in each panel (the best ones); every grasp is in the plan's own section.
PANEL_GRASPS = 3


def check_comparable(plans, names=None) -> None:
    """Refuse plans that are not two to four plans of the same part in the same units.

    Parameters
    ----------
    plans : list of Plan
    names : list of str, optional
        What to call each plan in an error (default ``plans[0]``, ``plans[1]``, ...).

    Raises
    ------
    InputError
        Fewer than two or more than four plans, a plan without a part, or a plan of another
        part (another outline, or the same outline in other units).
    """
    names = names or [f"plans[{k}]" for k in range(len(plans))]
    if not 2 <= len(plans) <= 4:
        raise InputError(f"compare: two to four plans side by side, got {len(plans)}")
    for name, plan in zip(names, plans, strict=True):
        if plan.shape is None:
            raise InputError(f"{name}: a plan of contacts without a part cannot be compared")
    first = plans[0].shape
    for name, plan in zip(names[1:], plans[1:], strict=True):
        s = plan.shape
        if s.key != first.key:
            raise InputError(
                f"{name}: a plan of part {s.name!r} (key {s.key[:12]}), not of {first.name!r} "
                f"(key {first.key[:12]}) from {names[0]}: compare plans of one part"
            )
        if (s.units, s.mm_per_unit) != (first.units, first.mm_per_unit):
            raise InputError(
                f"{name}: part {s.name!r} in {s.units or 'no unit'} (mm per unit "
                f"{s.mm_per_unit}), not in {first.units or 'no unit'} (mm per unit "
                f"{first.mm_per_unit}) as in {names[0]}: load it in the same units"
            )


def _short(value) -> str:
    if isinstance(value, dict):  # a gripper, in words
        from planargrasp.grippers import gripper_from_json

        return gripper_from_json(value).describe()
    return str(value)


def plan_labels(plans) -> list[str]:
    """Return each plan's parameters that differ from another plan's, as ``name=value`` text.

    Parameters
    ----------
    plans : list of Plan

    Returns
    -------
    list of str
        One label per plan (``"the same parameters"`` when nothing differs).
    """
    shown = []
    for plan in plans:
        lines = dict(parameter_lines(plan.params))
        lines["mu"] = f"{plan.params.mu:.6g}"
        lines.setdefault("gripper", "points")
        shown.append({k: _short(v) for k, v in lines.items()})
    names = [n for n in shown[0] if len({s.get(n, "-") for s in shown}) > 1]
    names += [n for s in shown for n in s if n not in shown[0] and n not in names]
    return [" ".join(f"{n}={s.get(n, '-')}" for n in names) or "the same parameters"
            for s in shown]  # fmt: skip


def _cell(text, value) -> str:
    return f'<td data-v="{value_text(value)}">{escape(text)}</td>'


def _kind(plan, unit: str) -> str:
    return kind_attrs(plan.params.fingers, hand_text(plan.params.gripper, unit))


def _row(k: int, plan, label: str, unit: str) -> str:
    g, prefix = plan.grasps, f"p{k + 1}-"
    cells = [f'<td data-v="{k + 1}"><a href="#{prefix}plan">{k + 1}</a></td>',
             f'<td data-v="{escape(label)}">{escape(label)}</td>',
             _cell(str(plan.params.fingers), plan.params.fingers),
             _cell(f"{plan.params.mu:.6g}", plan.params.mu),
             _cell(str(len(g)), len(g)),
             _cell(str(plan.stats.force_closure), plan.stats.force_closure)]  # fmt: skip
    if len(g):
        cells += [_cell(_g4(g.epsilon[0]), g.epsilon[0]),
                  _cell(_g4(g.epsilon_linf[0]), g.epsilon_linf[0]),
                  _cell(_least(g, 0), g.min_friction[0])]  # fmt: skip
    else:
        cells += ['<td data-v="NaN">-</td>'] * 3
    return f'<tr id="c{k + 1}-row" data-plan="{prefix}"{_kind(plan, unit)}>{"".join(cells)}</tr>'


_HEADS = (("plan", "plan", ""), ("label", "differs", ""), ("fingers", "fingers", ""),
          ("mu", "mu", "-"), ("grasps", "grasps", ""), ("force_closure", "force-closure sets", ""),
          ("epsilon", "best epsilon (L1)", "-"), ("epsilon_linf", "best epsilon (Linf)", "-"),
          ("min_friction", "least friction of the best", "mu"))  # fmt: skip


def compare_html(plans, top, unit: str, choose: str = "") -> tuple[str, tuple]:
    """Return the compare section of ``plans`` and the view box every picture shares.

    Parameters
    ----------
    plans : list of Plan
        Two to four plans of one part (see :func:`check_comparable`).
    top : int or None
        Grasps per plan in the sections (the panels draw at most :data:`PANEL_GRASPS`).
    unit : str
        The part's unit.
    choose : str, default ""
        The plan filter (``_filter.plans_filter_html``), put above the panels.

    Returns
    -------
    (str, tuple of float)
        The ``<section class="compare" id="compare">`` and the shared view box.
    """
    ns = [len(p.grasps) if top is None else min(top, len(p.grasps)) for p in plans]
    view = union_view(view_box(p, n) for p, n in zip(plans, ns, strict=True))
    labels = plan_labels(plans)
    panels = []
    for k, (plan, n, label) in enumerate(zip(plans, ns, labels, strict=True)):
        m = min(n, PANEL_GRASPS)
        titles = [title_of(plan, j, unit) for j in range(m)]
        svg = grasp_svg(plan, m, titles, prefix=f"c{k + 1}-", unit=unit, view=view,
                        cls="picture panel")  # fmt: skip
        panels.append(
            f'<figure class="panel" id="c{k + 1}-panel" data-plan="p{k + 1}-"'
            f"{_kind(plan, unit)}>{svg}"
            f'<figcaption><a href="#p{k + 1}-plan">plan {k + 1}</a>: {escape(label)} '
            f"({len(plan.grasps)} grasps, best {m} drawn)</figcaption></figure>"
        )
    heads = "".join(
        f'<th scope="col" data-key="{key}">{escape(text)}'
        + (f' <span class="unit">[{unit_}]</span>' if unit_ else "")
        + "</th>"
        for key, text, unit_ in _HEADS
    )
    pairs = enumerate(zip(plans, labels, strict=True))
    rows = "".join(_row(k, p, lab, unit) for k, (p, lab) in pairs)
    x0, y0, x1, y1 = view
    name = plans[0].shape.name
    return "\n".join([
        f'<section class="compare" id="compare" data-plans="{len(plans)}">',
        f"<h1>planargrasp compare: {escape(name)}, {len(plans)} plans</h1>",
        f"<p>Every panel shows the same window of the part, {x1 - x0:.6g} x {y1 - y0:.6g} "
        f"{escape(unit)} (the same view box), so a {escape(unit)} is as long on screen in "
        "each. A plan's number links to its section below.</p>",
        *([choose] if choose else []),
        f'<div class="panels n{len(plans)}">{"".join(panels)}</div>',
        f'<table class="grasps compare" id="compare-table"><thead><tr>{heads}</tr></thead>'
        f"<tbody>{rows}</tbody></table>",
        "</section>",
    ]), view  # fmt: skip
