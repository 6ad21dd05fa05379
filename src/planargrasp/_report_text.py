"""The text of the reports' sheets: the gripper and task as lines, the top-grasp table with poses.

:mod:`planargrasp.report` draws it; it is built here, in Python, so that it can be checked
(and reused) without drawing a page.
"""

from __future__ import annotations

import math
import textwrap

import numpy as np

from planargrasp._records import least_friction_text, parameter_lines

__all__ = ["gripper_text", "plan_unit", "report_parameters", "sheet_lines", "task_words"]


def gripper_text(gripper, unit: str | None = None) -> str:
    """Return a gripper as a readable line (what the report prints, never a Python dict).

    The hand's own :meth:`~planargrasp.ParallelJaw.describe` (one wording everywhere).

    Parameters
    ----------
    gripper : ParallelJaw, Fingertips or None
        The plan's hand (``PlanParams.gripper``).
    unit : str, optional
        The part's length unit, written after each length (none when not given).

    Returns
    -------
    str
        One line such as ``"parallel jaw opening up to 150 mm, pads 10 mm wide"``.

    Examples
    --------
    >>> from planargrasp import Fingertips, ParallelJaw
    >>> gripper_text(ParallelJaw(150, pad_width=10, max_force=20), "mm")
    'parallel jaw opening up to 150 mm, pads 10 mm wide, at most 20 N per jaw'
    >>> gripper_text(Fingertips(radius=2, max_span=50))
    'fingertips of radius 2, span at most 50'
    >>> gripper_text(None)
    'point fingers'
    """
    return "point fingers" if gripper is None else gripper.describe(unit)


def report_parameters(plan):
    """Return the parameters as the report prints them (the gripper and the task as lines).

    A jaw has no sampling count nor finger count: it plans placements, not sampled contacts.

    Parameters
    ----------
    plan : Plan

    Returns
    -------
    list of (str, object)
        ``(name, value)`` pairs, as :func:`planargrasp._records.parameter_lines`.
    """
    grip, unit = plan.params.gripper, plan_unit(plan)
    jaw = grip is not None and grip.kind == "parallel_jaw"
    out = []
    for key, value in parameter_lines(plan.params):
        if key == "gripper":
            value = gripper_text(grip, unit)
        elif key == "task" and plan.params.task is not None:
            value = _task_text(plan.params.task)
        elif jaw and key in ("sampling", "fingers"):
            continue
        out.append((key, value))
    return out


def plan_unit(plan):
    """Return the length unit of a plan's part, ``None`` when it is not known.

    Parameters
    ----------
    plan : Plan

    Returns
    -------
    str or None
    """
    shape = plan.shape
    return shape.units if shape is not None and shape.units else None


def _hand(plan) -> str:
    """Return the hand and friction of a plan as one line."""
    p = plan.params
    mu = f"mu {p.mu:.6g} (friction angle {p.friction_angle:.3g} deg)"
    if p.gripper is None:
        return f"{p.fingers} point fingers, {mu}"
    if p.gripper.kind == "parallel_jaw":
        return f"{gripper_text(p.gripper, plan_unit(plan))}; {mu}"
    return f"{p.fingers} {gripper_text(p.gripper, plan_unit(plan))}; {mu}"


def sheet_lines(plan, rows: int = 10) -> tuple[list[str], list[str]]:
    """Return the text of a plan's report sheet: the summary above it, the table below.

    Parameters
    ----------
    plan : Plan
    rows : int, default 10
        Grasps in the table (at most the plan's).

    Returns
    -------
    (list of str, list of str)
        The summary lines (part, hand, search, task) and the table of the top grasps with
        their pose columns and, with a task, the force they need.
    """
    shape, st, p = plan.shape, plan.stats, plan.params
    unit = plan_unit(plan)
    head = []
    if shape is not None:
        x0, y0, x1, y1 = shape.bounds
        u = unit or "(unit not given)"
        holes = sum(len(q.interiors) for q in shape.parts)
        head.append(f"part     {shape.name}: {x1 - x0:.4g} x {y1 - y0:.4g} {u}, area "
                    f"{shape.area:.4g} {u}^2, {holes} hole{'s' * (holes != 1)}"
                    + (f"; from {shape.source}" if shape.source else ""))  # fmt: skip
    head.append(f"hand     {_hand(plan)}")
    jaw = plan.grasps.jaw_center is not None
    what = "jaw placements" if jaw else "contact sets"
    sampled = f" (sample of {st.total_sets:,})" if st.sampled else ""
    tail = "" if jaw else f" of {st.contacts} sampled contacts"
    head.append(f"search   {st.candidates:,} {what}{sampled}{tail}, {st.force_closure:,} "
                f"force-closure; ranked by {p.rank_by}")  # fmt: skip
    if p.task is not None:
        head.append(f"task     {_task_text(p.task)}")
    head += [f"note     {note}" for note in st.notes]
    wrapped = [w for line in head for w in textwrap.wrap(line, 112, subsequent_indent=" " * 9)]
    return wrapped, _pose_table(plan, rows)


def task_words(task) -> str:
    """Return a task in words, as ``planargrasp plan`` prints its ``task:`` line.

    Parameters
    ----------
    task : Task

    Returns
    -------
    str
        Its mass (or density and thickness), gravity, accelerations, loads and safety factor,
        the ones it has.

    Examples
    --------
    >>> from planargrasp.tasks import Task
    >>> task_words(Task(mass=0.2, gravity=(0, -1), accel=3.0))
    'mass 0.2 kg, gravity along (0, -1), accel 3 m/s^2'
    """
    what = []
    if task.mass is not None:
        what.append(f"mass {task.mass:g} kg")
    elif task.density is not None:
        what.append(f"density {task.density:g} kg/m^3 x thickness {task.thickness:g}")
    if task.gravity == "down":
        what.append("top-down (weight out of the plane, carried by friction)")
    elif task.gravity is not None:
        what.append(f"gravity along ({task.gravity[0]:.3g}, {task.gravity[1]:.3g})")
    if task.accel:
        what.append(f"accel {task.accel:g} m/s^2")
    if task.angular_accel:
        what.append(f"angular accel {task.angular_accel:g} rad/s^2")
    if task.loads:
        what.append(f"{len(task.loads)} load(s)")
    if task.safety != 1:
        what.append(f"safety x{task.safety:g}")
    return ", ".join(what)


def _task_text(task) -> str:
    """Return a task as one line: its mass (or density), gravity and extra loads."""
    mass = (f"mass {task.mass:g} kg" if task.mass is not None
            else f"density {task.density:g}, thickness {task.thickness:g}")  # fmt: skip
    extra = f", {len(task.loads)} extra loads" if task.loads else ""
    accel = f", acceleration {task.accel:g}" if task.accel else ""
    return f"{mass}, gravity {task.gravity}{accel}{extra}, safety factor {task.safety:g}"


def _pose_table(plan, rows: int) -> list[str]:
    """Return the top grasps as a table with their pose: jaw, fingertip centres or contacts."""
    g = plan.grasps
    if not len(g):
        return ["no force-closure grasp found"]
    n = min(rows, len(g))
    if n == 0:
        return [f"Top grasps: none shown of {len(g)} (top=0)"]
    u = plan_unit(plan) or "units"
    cols = [("rank", [f"{k + 1}" for k in range(n)]),
            ("epsilon", [f"{g.epsilon[k]:.4g}" for k in range(n)]),
            ("eps_linf", [f"{g.epsilon_linf[k]:.4g}" for k in range(n)]),
            ("least mu", [least_friction_text(g.min_friction[k], g.points[k], g.normals[k],
                                              ".3g") for k in range(n)])]  # fmt: skip
    if g.pfc is not None:
        cols.append(("p(closure)", [f"{g.pfc[k]:.3f}" for k in range(n)]))
    if g.required_force is not None:
        cols.append(("force N", [f"{g.required_force[k]:.3g}" if np.isfinite(g.required_force[k])
                                  else "never" for k in range(n)]))  # fmt: skip
        if g.holds is not None:
            cols.append(("holds", ["yes" if g.holds[k] else "no" for k in range(n)]))
    if g.jaw_center is not None:
        cols += [("centre x", [f"{g.jaw_center[k, 0]:.4g}" for k in range(n)]),
                 ("centre y", [f"{g.jaw_center[k, 1]:.4g}" for k in range(n)]),
                 ("angle deg", [f"{math.degrees(g.jaw_theta[k]):.4g}" for k in range(n)]),
                 ("opening", [f"{g.jaw_opening[k]:.4g}" for k in range(n)])]  # fmt: skip
        pose = f"jaw pose in {u}: closing-axis centre, angle from +x, opening at contact"
    else:
        at = g.tip_centers if g.tip_centers is not None else g.points
        name = "tip" if g.tip_centers is not None else "contact"
        for i in range(at.shape[1]):
            cols.append(
                (
                    f"{name} {i + 1} (x, y)",
                    [f"({at[k, i, 0]:.4g}, {at[k, i, 1]:.4g})" for k in range(n)],
                )
            )
        pose = (f"pose in {u}: fingertip centres" if g.tip_centers is not None
                else f"contact points in {u}")  # fmt: skip
    widths = [max(len(h), *(len(v) for v in vals)) for h, vals in cols]
    out = [f"Top grasps ({n} of {len(g)}); {pose}"]
    out.append("  ".join(h.rjust(w) for (h, _), w in zip(cols, widths, strict=True)))
    for k in range(n):
        out.append("  ".join(vals[k].rjust(w) for (_, vals), w in zip(cols, widths, strict=True)))
    return out
