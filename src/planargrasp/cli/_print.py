"""What the command line prints and writes as text: tables of grasps and contacts, JSON, CSV.

``planargrasp plan`` and ``planargrasp db top`` print the same grasps (:func:`print_plan`,
:func:`print_top`); the parts of a grasp's row they share (tolerance, probability of
closure, the pose of a gripper) are written once, by :func:`_grasp_extras`.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np

__all__ = ["csv_text", "json_text", "print_contacts", "print_plan", "print_top", "unit_text"]


def json_text(payload) -> str:
    """Return ``payload`` as the command line writes JSON (indented, one final newline)."""
    return json.dumps(payload, indent=1) + "\n"


def unit_text(shape) -> str:
    """Return the unit of a shape's lengths, or what to say when the file has none."""
    return shape.units if shape is not None and shape.units else "file units (unit not stated)"


def _count(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _f(x, width, spec) -> str:
    """Format a number, printing a rounding-level zero (-1.4e-17) as 0."""
    text = f"{x:{spec}}"
    if float(text) == 0:
        text = f"{0.0:{spec}}"
    return f"{text:>{width}}"


def _fmt(x, width=9):
    return f"{x:>{width}.4g}" if x == x else f"{'nan':>{width}}"


def _least(g, k) -> str:
    """Return the least friction of grasp ``k`` as printed (``0+``: it needs some friction)."""
    from planargrasp._records import least_friction_text

    if g.min_friction[k] != g.min_friction[k]:
        return "nan"
    return least_friction_text(g.min_friction[k], g.points[k], g.normals[k])


def _point(x, y, size) -> str:
    """``(x, y)`` to 3 significant digits, coordinates within rounding of 0 printed as 0."""
    tiny = 1e-12 * max(size, 1.0)
    return "({:.3g}, {:.3g})".format(*(0.0 if abs(v) <= tiny else v for v in (x, y)))


def _grasp_extras(g, k, point, sep) -> str:
    """Return the end of grasp ``k``'s row: tolerance, pfc, fingertip centres, jaw pose.

    Parameters
    ----------
    g : Grasps
        The grasps of a plan.
    k : int
        The row.
    point : callable
        ``point(x, y)`` formats one point.
    sep : str
        What separates the fingertip centres.
    """
    text = ""
    if g.tolerance is not None:
        text += f"  tolerance {g.tolerance[k]:.4g}"
    if g.pfc is not None:
        text += f"  pfc {g.pfc[k]:.3f} [{g.pfc_ci[k, 0]:.3f}, {g.pfc_ci[k, 1]:.3f}]"
    if g.tip_centers is not None:
        text += "  ->  " + sep.join(point(x, y) for x, y in g.tip_centers[k])
    if g.jaw_center is not None:
        c = g.jaw_center[k]
        axis = math.degrees(g.jaw_theta[k])
        text += (f"  jaw at {point(c[0], c[1])}, axis {axis:.4g} deg, "
                 f"opening {g.jaw_opening[k]:.4g}")  # fmt: skip
        if g.regions is not None and g.regions.shape[1:] == (2, 2):
            (o_lo, o_hi), (a_lo, a_hi) = g.regions[k]
            text += (f", region offset [{o_lo:.4g}, {o_hi:.4g}], angle "
                     f"[{math.degrees(a_lo):.3g}, {math.degrees(a_hi):.3g}] deg")  # fmt: skip
    return text


def print_contacts(shape, contacts) -> None:
    """Print a shape's summary line and a table of its contacts (the first 10 and last 5)."""
    unit = shape.units or "units"
    x0, y0, x1, y1 = (v + 0.0 for v in shape.bounds)  # no "-0"
    holes = sum(len(p.interiors) for p in shape.parts)
    print(
        f"{shape.name}: {_count(len(shape.parts), 'part')}, {_count(holes, 'hole')}, "
        f"area {shape.area:.6g} {unit}^2, bounds [{x0:.4g}, {x1:.4g}] x [{y0:.4g}, {y1:.4g}] "
        f"{unit}"
    )
    print(f"{len(contacts)} contacts, normals inward (unit), lengths in {unit_text(shape)}")
    print(f"{'i':>4} {'x':>10} {'y':>10} {'nx':>8} {'ny':>8} {'ring':>5} {'s':>10}")
    rows = (
        range(len(contacts))
        if len(contacts) <= 20
        else [*range(10), None, *range(len(contacts) - 5, len(contacts))]
    )
    for i in rows:
        if i is None:
            print(f"{'...':>4}")
            continue
        (px, py), (nx, ny) = contacts.points[i], contacts.normals[i]
        print(
            f"{i:>4} {_f(px, 10, '.4f')} {_f(py, 10, '.4f')} {_f(nx, 8, '.4f')} "
            f"{_f(ny, 8, '.4f')} {contacts.ring[i]:>5} {_f(contacts.s[i], 10, '.4f')}"
        )


def print_plan(result, file=None) -> None:
    """Print a readable table of a plan's top grasps, its stats and notes."""
    out = file or sys.stdout
    p, st, g = result.params, result.stats, result.grasps
    name = result.shape.name if result.shape is not None else "contacts"
    size = result.shape.size if result.shape is not None else float(np.ptp(result.contacts.points))
    friction = f"mu = {p.mu:.4g} (friction angle {p.friction_angle:.3g} deg)"
    if p.mu_range is not None:
        friction = f"mu in [{p.mu_range[0]:.4g}, {p.mu_range[1]:.4g}] (closure over all of it)"
    print(
        f"{name}: {st.contacts} contacts, {_count(p.fingers, 'finger')}, {friction}, "
        f"method {p.method}, lengths in {unit_text(result.shape)}",
        file=out,
    )
    sampled = f" (uniform sample of {st.total_sets})" if st.sampled else ""
    found = f"{st.force_closure} force-closure"
    if not st.fc_counted:
        found = (f"{st.tested} tested, {st.force_closure} of them force-closure, "
                 f"{st.pruned} pruned by the bound")  # fmt: skip
    workers = f" on {st.workers} processes" if st.workers > 1 else ""
    print(f"{st.candidates} contact sets{sampled}, {found}, {st.seconds:.3f} s{workers}",
          file=out)  # fmt: skip
    for note in st.notes:
        if not note.startswith("pruned: "):  # said on the line above
            print(f"note: {note}", file=out)
    if not len(g):
        print("no force-closure grasp found", file=out)
        return
    m = g.indices.shape[1]
    task = g.required_force is not None
    print(
        f"{'rank':>4}  {'contacts':<{4 * m + 2}} {'epsilon':>9} {'eps_linf':>9} "
        f"{'min_mu':>9}" + (f" {'req N':>9} {'margin':>7} {'holds':>5}" if task else "")
        + "  points" + ("  ->  fingertip centres (the pose)"
                        if g.tip_centers is not None else ""),
        file=out,
    )  # fmt: skip
    for k in range(len(g)):
        idx = " ".join(f"{i:>3}" for i in g.indices[k])
        pts = " ".join(_point(x, y, size) for x, y in g.points[k])
        pts += _grasp_extras(g, k, lambda x, y: _point(x, y, size), " ")
        flag = "" if g.force_closure[k] else "  (not force-closure)"
        print(
            f"{k + 1:>4}  [{idx}] {_fmt(g.epsilon[k])} {_fmt(g.epsilon_linf[k])} "
            f"{_least(g, k):>9}{_task_cells(g, k) if task else ''}  {pts}{flag}",
            file=out,
        )
    if task:
        _print_task(result, out)
    _print_refined(result, size, out)


def _task_cells(g, k) -> str:
    """Return the ``req N``, ``margin`` and ``holds`` cells of grasp ``k`` (``never``: none)."""
    f = g.required_force[k]
    req = "never" if not math.isfinite(f) else f"{f:.4g}"
    margin = "-" if not math.isfinite(g.task_margin[k]) else f"{g.task_margin[k]:.3g}"
    holds = "-" if g.holds is None else ("yes" if g.holds[k] else "no")
    return f" {req:>9} {margin:>7} {holds:>5}"


def _print_task(result, out) -> None:
    """Say what the task is, the force model, and what it takes when no grasp holds it."""
    p, g = result.params, result.grasps
    from planargrasp._report_text import task_words

    t = p.task
    limit = getattr(p.gripper, "max_force", None)
    model = ("req N: the least per-finger force, certified to 0.5 % (3-D friction cones)"
             if t.gravity == "down" else "req N: the least per-finger force (exact)")  # fmt: skip
    lim = f"; max force {limit:g} N per finger" if limit is not None else ""
    print(f"task: {task_words(t)}; {model}{lim}", file=out)
    if limit is not None and len(g) and not g.holds.any():
        best = float(np.min(g.required_force))
        need = ("no force holds it (the part turns or slips at every grasp shown)"
                if not math.isfinite(best) else f"the best of them needs {best:.4g} N")  # fmt: skip
        print(f"none of these grasps holds the task at {limit:g} N per finger: {need}", file=out)


def _print_refined(result, size, out) -> None:
    """Print the refined grasps, each with its start (discrete rank or cluster) and gain."""
    r = result.refined
    if r is None:
        return
    name = {"epsilon": "epsilon", "epsilon_linf": "eps_linf", "min_friction": "-min_mu"}
    print(f"refined continuously along the outline ({name[r.measure]} maximised; each "
          "finger stays on its edge, corner clearance kept):", file=out)  # fmt: skip
    if not len(r):
        print("  no grasp to refine", file=out)
        return
    print(f"{'rank':>4}  {'from':>5} {name[r.measure]:>9} {'start':>9} {'gain':>9}  points",
          file=out)  # fmt: skip
    for k in range(len(r)):
        start = f"#{r.rank[k] + 1}" if r.rank[k] >= 0 else "other"
        pts = " ".join(_point(x, y, size) for x, y in r.points[k])
        flag = "" if r.force_closure[k] else "  (not force-closure)"
        print(f"{k + 1:>4}  {start:>5} {_fmt(r.value[k])} {_fmt(r.start_value[k])} "
              f"{_fmt(r.gain[k])}  {pts}{flag}", file=out)  # fmt: skip


def print_top(result, file=None) -> None:
    """Print the stored top grasps of a database query (``planargrasp db top``) on ``file``."""
    g, p = result.grasps, result.params
    print(
        f"{result.shape.name}: {len(g)} grasp(s), fingers={p.fingers}, mu={p.mu:g}, "
        f"rank by {p.rank_by}, lengths in {unit_text(result.shape)}",
        file=file,
    )
    pose = "  ->  fingertip centres (x, y)" if g.tip_centers is not None else ""
    task = g.required_force is not None
    head = (f"{'rank':>4}  {'epsilon':>10} {'eps_linf':>10} {'min_mu':>8}"
            + (f" {'req N':>9} {'margin':>7} {'holds':>5}" if task else "")
            + "  contacts (index: x, y)")  # fmt: skip
    print(head + pose, file=file)
    for k in range(len(g)):
        where = "  ".join(
            f"{i}: {q[0]:.4g}, {q[1]:.4g}" for i, q in zip(g.indices[k], g.points[k], strict=True)
        )
        where += _grasp_extras(g, k, lambda x, y: f"{x:.4g}, {y:.4g}", "  ")
        print(
            f"{k + 1:>4}  {g.epsilon[k]:>10.4g} {g.epsilon_linf[k]:>10.4g} "
            f"{_least(g, k):>8}{_task_cells(g, k) if task else ''}  {where}",
            file=file,
        )
    if task:
        _print_task(result, file)


def csv_text(results) -> str:
    """Return the top grasps of plans as CSV: one row per grasp, per-finger columns."""
    import csv
    import io

    from planargrasp._records import plan_csv

    # per-finger columns for the most contacts of a grasp (a parallel jaw has four ends)
    fingers = max(r.grasps.indices.shape[1] if len(r.grasps) else r.params.fingers
                  for r in results)  # fmt: skip
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    for k, result in enumerate(results):
        head, rows = plan_csv(result.to_json(), fingers=fingers)
        if k == 0:
            writer.writerow(head)
        writer.writerows(rows)
    return buffer.getvalue()
