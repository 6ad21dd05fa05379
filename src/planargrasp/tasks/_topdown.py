"""Out of the plane: a top-down pick, its weight carried by friction, bracketed by two LPs.

Each contact force has a normal part ``f_n`` (along the inward normal), an in-plane friction
part ``f_t`` (along ``t = (-n_y, n_x)``) and a vertical one ``f_z``, in one Coulomb cone
``sqrt(f_t^2 + f_z^2) <= mu f_n``. The balance has six rows about the centre of mass:
``(F_x, F_y, tau_z)`` in the plane, and ``F_z``, ``M_x = sum r_y f_z``, ``M_y = -sum r_x f_z``
out of it (contacts and loads in one plane through the centre of mass: a thin part).

The circular cone is replaced by a k-gon inscribed in it (vertex radius mu: fewer forces, so
the force it needs is an upper bound) and one circumscribed about it (vertex radius
``mu / cos(pi/k)``: a lower bound), and the discs and arcs of the task set by polygons around
it (upper) and inside it (lower). Both are linear programs; ``k`` doubles until the bracket
is narrower than :data:`BRACKET` (0.5 %).
"""

from __future__ import annotations

import math

import numpy as np

from planargrasp.tasks._planar import lp_required

#: The relative width ``(high - low) / high`` the bracket is refined below.
BRACKET = 0.005

#: Polygon sides tried, in order (48 sides: each polygon within 0.22 % of its circle).
SIDES = (48, 96)


def cone_wrenches(points, normals, mu, center, scale, k, radius):
    """Six-row wrenches ``(C, k, 6)`` of a ``k``-gon friction cone at each contact.

    Vertex ``j`` is ``n + radius (cos phi_j t + sin phi_j z)``, ``phi_j = 2 pi j / k``.
    """
    p = np.asarray(points, dtype=float)
    n = np.asarray(normals, dtype=float)
    n = n / np.hypot(n[:, 0], n[:, 1])[:, None]
    t = np.stack([-n[:, 1], n[:, 0]], -1)
    r = (p - np.asarray(center, dtype=float)) * scale
    phi = 2 * np.pi * np.arange(k) / k
    fxy = n[:, None, :] + radius * np.cos(phi)[None, :, None] * t[:, None, :]
    fz = np.broadcast_to(radius * np.sin(phi), (len(p), k))
    rx, ry = r[:, 0:1], r[:, 1:2]
    return np.stack([fxy[..., 0], fxy[..., 1], rx * fxy[..., 1] - ry * fxy[..., 0],
                     fz, ry * fz, -rx * fz], -1)  # fmt: skip


def _task_rows(tset, k, outer):
    """Return ``(loads (V, 6), per_kg (V, 6))``: vertex pairs of the task polytope, 6 rows."""
    vl, vm = tset.vertices(k, outer=outer)
    i, j = np.meshgrid(np.arange(len(vl)), np.arange(len(vm)), indexing="ij")
    loads = np.zeros((i.size, 6))
    per_kg = np.zeros((i.size, 6))
    loads[:, :3] = vl[i.ravel()]
    per_kg[:, :3] = vm[j.ravel()]
    per_kg[:, 3] = -tset.down_per_kg  # the weight pulls down: the contacts push up
    return loads, per_kg


def _one(points, normals, mu, groups, tset, k, upper, max_force):
    radius = mu if upper else mu / math.cos(math.pi / k)
    w = cone_wrenches(points, normals, mu, tset.center, tset.scale, k, radius)
    finger = np.empty(len(points), dtype=np.int64)
    for f, g in enumerate(groups):
        finger[list(g)] = f
    gens = w.reshape(-1, 6)
    fing = np.repeat(finger, k)
    loads, per_kg = _task_rows(tset, k, outer=upper)
    force, a = lp_required(gens, fing, loads + tset.mass * per_kg, tight=False)
    payload = np.nan
    if max_force is not None:
        payload = lp_required(gens, fing, loads, payload=(max_force, per_kg), tight=False)[0]
    return force, a, payload, w


def topdown(points, normals, mu, groups, tset, max_force=None, *, bracket=BRACKET):
    """Bracket the least per-finger force of a top-down pick, for one grasp.

    Returns ``dict(low, high, payload, forces (C, 3), sides)``: ``low <= exact <= high``;
    ``payload`` is the largest mass held at ``max_force`` with the upper model (a mass the
    grasp certainly holds); ``forces`` are the contact forces ``(f_n, f_t, f_z)`` in N of
    the upper model at its worst task wrench.
    """
    for k in SIDES:
        hi, a, payload, w = _one(points, normals, mu, groups, tset, k, True, max_force)
        lo = _one(points, normals, mu, groups, tset, k, False, None)[0]
        if not math.isfinite(hi) or hi == 0 or (hi - lo) < bracket * hi:
            break
    forces = np.full((len(points), 3), np.nan)
    if a is not None:
        c = len(points)
        a = a.reshape(len(a), c, k)
        loads = np.zeros((len(a), len(groups)))
        for f, g in enumerate(groups):
            loads[:, f] = a[:, list(g)].sum((1, 2))
        v = int(np.argmax(loads.max(1)))
        phi = 2 * np.pi * np.arange(k) / k
        forces = np.column_stack([a[v].sum(1), mu * a[v] @ np.cos(phi), mu * a[v] @ np.sin(phi)])
    return {"low": lo, "high": hi, "payload": payload, "forces": forces, "sides": k}
