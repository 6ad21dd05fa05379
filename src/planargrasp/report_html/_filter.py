"""The plan filter of a page with several plans: a fingers select and a gripper select.

The compare view (its panels, its table's rows and the plans' sections), a database part's
page (a section per stored parameter set) and a database's index (a column per parameter
set) mark each plan's element with ``data-fingers`` and ``data-gripper``; the form offers the
values the page's plans have, and the script (``PLANS_SCRIPT``) hides the elements (an index
column: its header and its cells) that do not match. A key with one value for every plan is
shown as text instead of a select; a page of one plan has no filter (its facts say both).
"""

from __future__ import annotations

from html import escape

__all__ = ["hand_text", "kind_attrs", "plans_filter_html"]


def hand_text(gripper, units: str | None = None) -> str:
    """Return a gripper in words (its ``describe()``): ``"points"`` without one.

    Parameters
    ----------
    gripper : Fingertips, ParallelJaw, dict or None
        A gripper, its JSON (as ``PlanParams.to_json()["gripper"]``) or None.
    units : str, optional
        The part's unit, written after every length.

    Examples
    --------
    >>> hand_text(None), hand_text({"type": "fingertips", "radius": 2.0})
    ('points', 'fingertips of radius 2')
    """
    if gripper is None:
        return "points"
    if isinstance(gripper, dict):
        from planargrasp.grippers import gripper_from_json

        gripper = gripper_from_json(gripper)
    return gripper.describe(units)


def kind_attrs(fingers, hand: str) -> str:
    """Return the attributes ``data-fingers`` and ``data-gripper`` of a plan's element."""
    return f' data-fingers="{escape(str(fingers))}" data-gripper="{escape(hand)}"'


def plans_filter_html(kinds, noun: str = "plans") -> str:
    """Return the plan filter of ``kinds`` (one ``(fingers, gripper text)`` per plan).

    Parameters
    ----------
    kinds : list of (int, str)
    noun : str, default "plans"
        What the count says is shown (``"2 of 3 plans shown"``).

    Returns
    -------
    str
        ``<form id="plans-filter">`` (hidden until the script runs) with a select
        ``#plans-fingers`` or ``#plans-gripper`` for each key whose values differ, the other
        key as text, and ``output#plans-count``; a ``<p class="plans">`` of the text when
        no key differs; ``""`` for fewer than two plans.
    """
    if len(kinds) < 2:
        return ""
    parts, varies = [], False
    for key, label, values in (("fingers", "fingers", [str(f) for f, _ in kinds]),
                               ("gripper", "gripper", [h for _, h in kinds])):  # fmt: skip
        seen = sorted(set(values), key=lambda v: (len(v), v) if key == "fingers" else v)
        if len(seen) == 1:
            parts.append(f'<span class="same">{label}: {escape(seen[0])} (every one)</span>')
            continue
        varies = True
        options = "".join(f'<option value="{escape(v)}">{escape(v)}</option>' for v in seen)
        parts.append(f'<label>{label} <select id="plans-{key}" data-key="{key}">'
                     f'<option value="">any</option>{options}</select></label>')  # fmt: skip
    if not varies:  # nothing to choose: the text, with or without the script
        return f'<p class="plans">{"; ".join(parts)}</p>'
    parts.append(f'<output id="plans-count" data-noun="{escape(noun)}"></output>')
    return f'<form class="filters plans" id="plans-filter" hidden>{"".join(parts)}</form>'
