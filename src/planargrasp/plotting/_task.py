"""The task on a grasp figure: the loads where they act, and the contact forces that hold them.

Drawn in the drawing's frame and units: each contact's in-plane force (normal plus in-plane
friction) as an arrow from the contact into the part, scaled so the largest is as long as
the friction cones; a vertical friction (a top-down pick) as a number beside the contact;
the external loads as arrows pointing at their points (their cones as two thin lines); the
weight at the centre of mass as an arrow in the plane or, top-down, the "into the drawing"
symbol; the acceleration bound as a dashed circle about the centre of mass.
"""

from __future__ import annotations

import math

import numpy as np

FORCE_COLOR = "#1b7837"
LOAD_COLOR = "#c51b7d"


def draw_task(ax, plan, k: int, length: float) -> list:
    """Draw plan grasp ``k``'s task loads and contact forces on ``ax``; return the artists.

    ``length`` is the drawn length of the largest contact force (the cones' length).
    """
    g, task = plan.grasps, plan.params.task
    out = []
    forces = np.asarray(g.contact_forces[k], dtype=float)
    pts, nrm = np.asarray(g.points[k], float), np.asarray(g.normals[k], float)
    nrm = nrm / np.hypot(nrm[:, 0], nrm[:, 1])[:, None]
    tan = np.stack([-nrm[:, 1], nrm[:, 0]], -1)
    vec = forces[:, :1] * nrm + forces[:, 1:2] * tan
    big = float(np.nanmax(np.hypot(vec[:, 0], vec[:, 1]), initial=0.0))
    if big > 0 and np.isfinite(big):
        s = length / big
        for i, (p, v) in enumerate(zip(pts, vec, strict=True)):
            if not np.all(np.isfinite(v)) or not v.any():
                continue
            out.append(ax.annotate("", xy=p + s * v, xytext=p, zorder=6,
                                   arrowprops={"arrowstyle": "-|>", "color": FORCE_COLOR,
                                               "lw": 1.6}))  # fmt: skip
            if task.gravity == "down" and np.isfinite(forces[i, 2]):
                out.append(ax.annotate(f"{forces[i, 2]:.3g} N up", p, xytext=(4, -10),
                                       textcoords="offset points", fontsize=7,
                                       color=FORCE_COLOR, zorder=6))  # fmt: skip
        out.append(ax.plot([], [], color=FORCE_COLOR, lw=1.6,
                           label=f"contact forces (largest {big:.3g} N)")[0])  # fmt: skip
    out += _draw_loads(ax, plan, length)
    return out


def _draw_loads(ax, plan, length):
    from planargrasp.tasks import resolve

    task = plan.params.task
    ts = resolve(task, plan.shape)
    com = ts.center
    out = []
    weight = ts.mass * 9.80665
    if task.gravity == "down":
        out.append(ax.scatter([com[0]], [com[1]], s=160, marker="o", facecolors="none",
                              edgecolors=LOAD_COLOR, zorder=7))  # fmt: skip
        out.append(ax.scatter([com[0]], [com[1]], s=70, marker="x", color=LOAD_COLOR, zorder=7,
                              label=f"weight {weight:.3g} N, into the drawing"))  # fmt: skip
    elif task.gravity is not None:
        d = np.asarray(task.gravity) * length
        out.append(ax.annotate("", xy=com + d, xytext=com, zorder=7, arrowprops={
            "arrowstyle": "-|>", "color": LOAD_COLOR, "lw": 1.6}))  # fmt: skip
        out.append(ax.plot([], [], color=LOAD_COLOR, lw=1.6, label=f"weight {weight:.3g} N")[0])
    if task.accel > 0:
        circle = ax.add_patch(_circle(com, 0.5 * length))
        circle.set_label(f"accel <= {task.accel:g} m/s^2 (any direction)")
        out.append(circle)
    for load in task.loads:
        q = np.asarray(load.point, dtype=float)
        mag = load.magnitude
        if mag == 0:
            continue
        u = np.asarray(load.force) / mag
        out.append(ax.annotate("", xy=q, xytext=q - length * u, zorder=7, arrowprops={
            "arrowstyle": "-|>", "color": LOAD_COLOR, "lw": 1.4}))  # fmt: skip
        for sgn in (-1, 1) if load.cone else ():
            a = math.atan2(u[1], u[0]) + sgn * math.radians(load.cone)
            e = q - length * np.array([math.cos(a), math.sin(a)])
            out.append(ax.plot([q[0], e[0]], [q[1], e[1]], color=LOAD_COLOR, lw=0.7, ls=":")[0])
    if task.loads:
        out.append(ax.plot([], [], color=LOAD_COLOR, lw=1.4,
                           label=f"{len(task.loads)} external load(s)")[0])  # fmt: skip
    return out


def _circle(center, radius):
    from matplotlib.patches import Circle

    return Circle(center, radius, fill=False, ls="--", lw=0.9, edgecolor=LOAD_COLOR, zorder=5)
