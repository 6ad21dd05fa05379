"""An alias's stored plan: the planned part's plan mapped by the alias's transform.

Points map by ``x -> A x + t`` and normals by ``n -> A n``, coordinate by coordinate (the same
arithmetic for a contact and for the grasp points that are that contact, so that they stay
equal bit for bit); the torque reference point maps with the points and the torque scale (the
largest centroid-to-outline distance) is the same. Arc positions, rings and edges are found
again on the alias's own outline (its first vertex is not the planned part's). Force closure,
its margins and the least friction are invariant under rotations, translations and mirrors,
but the mapped coordinates are rounded: the verdicts are decided again, with the parameter
set's method, on the mapped grasps, and a grasp whose verdict changed (a marginal grasp:
the origin on the boundary of the wrench hull) gets its margins computed again on the mapped
grasp too. Rank order is kept.

A parameter set with a task (loads in the world frame) or certified regions (arc-length
intervals along the planned part's rings) is not invariant: an alias is planned itself for it.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from planargrasp import _records, closure
from planargrasp.contacts import boundary_rings
from planargrasp.params import PlanParams
from planargrasp.robust import normal_tolerance
from planargrasp.shape import Shape


def mappable(params: PlanParams) -> bool:
    """Whether a parameter set's plans map to moved, turned or mirrored copies of a part."""
    return params.task is None and not params.regions


def transform_record(a: np.ndarray, t: np.ndarray) -> dict:
    """Return the JSON of a transform ``x -> a @ x + t`` (stored with an alias)."""
    return {
        "matrix": np.asarray(a, dtype=float).tolist(),
        "translation": np.asarray(t, dtype=float).tolist(),
        "rotation_deg": math.degrees(math.atan2(a[1][0], a[0][0])),
        "mirror": bool(np.linalg.det(a) < 0),
    }


def _points(xy, a, t) -> list:
    """Map points (any nesting of ``[x, y]`` lists) by ``a @ p + t``, coordinate-wise."""
    p = np.asarray(xy, dtype=float)
    x, y = p[..., 0], p[..., 1]
    out = np.stack([a[0, 0] * x + a[0, 1] * y + t[0], a[1, 0] * x + a[1, 1] * y + t[1]], -1)
    return out.tolist()


def _positions(points, rings) -> tuple[list, list, list]:
    """Return ``(s, ring, edge)`` of points on the rings (each on its nearest ring)."""
    if not len(points):
        return [], [], []
    pts = shapely.points(np.asarray(points, dtype=float))
    lines = [shapely.LineString(r) for r in rings]
    dist = np.stack([shapely.distance(line, pts) for line in lines])
    which = np.argmin(dist, axis=0)
    s, edge = np.empty(len(pts)), np.empty(len(pts), dtype=np.int64)
    for k, (line, ring) in enumerate(zip(lines, rings, strict=True)):
        on = which == k
        if on.any():
            s[on] = shapely.line_locate_point(line, pts[on])
            cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(ring, axis=0).T))])
            edge[on] = np.clip(np.searchsorted(cum, s[on], side="right") - 1, 0, len(ring) - 2)
    return s.tolist(), which.tolist(), edge.tolist()


def _at(values, indices):
    return None if values is None else [values[i] for i in indices]


def _map_grasp(g: dict, a, t, rings, before: dict, after: dict) -> dict:
    """Map one grasp record; a grasp on the contacts takes the mapped contacts' values."""
    out = dict(g)
    keys = ("points", "normals", "s", "ring")
    if all(g.get(k) == _at(before.get(k), g["indices"]) for k in keys):
        out.update({k: _at(after.get(k), g["indices"]) for k in keys})
    else:
        out["points"] = _points(g["points"], a, t)
        out["normals"] = _points(g["normals"], a, np.zeros(2))
        if g.get("s") is not None:
            out["s"], out["ring"], _ = _positions(out["points"], rings)
    if g.get("fingertips") is not None:
        out["fingertips"] = _points(g["fingertips"], a, t)
    if g.get("jaw") is not None:
        jaw = dict(g["jaw"])
        theta = math.radians(jaw["theta_deg"])
        u = a @ [math.cos(theta), math.sin(theta)]
        jaw.update(center=_points(jaw["center"], a, t), contacts=_points(jaw["contacts"], a, t),
                   theta_deg=math.degrees(math.atan2(u[1], u[0])))  # fmt: skip
        out["jaw"] = jaw
    return out


def map_record(record: dict, transform: dict, shape: Shape, params: PlanParams) -> dict:
    """Return a planned part's stored plan record mapped onto its alias ``shape``.

    Parameters
    ----------
    record : dict
        The planned part's plan record (without its shape).
    transform : dict
        The alias's :func:`transform_record`.
    shape : Shape
        The alias.
    params : PlanParams
        The parameter set (its mu and method decide the verdicts again).

    Returns
    -------
    dict
        The alias's plan record (grasps in the planned order, verdicts decided again).
    """
    a = np.asarray(transform["matrix"], dtype=float)
    t = np.asarray(transform["translation"], dtype=float)
    rings = boundary_rings(shape)
    out = dict(record)
    c = dict(record["contacts"])
    c["points"] = _points(c["points"], a, t) if c["points"] else []
    c["normals"] = _points(c["normals"], a, np.zeros(2)) if c["normals"] else []
    if c.get("s") is not None:
        c["s"], c["ring"], c["edge"] = _positions(c["points"], rings)
        c["ring_length"] = [float(np.hypot(*np.diff(r, axis=0).T).sum()) for r in rings]
    out["contacts"] = c
    out["center"] = _points(record["center"], a, t)
    grasps = [_map_grasp(g, a, t, rings, record["contacts"], c) for g in record["grasps"]]
    same = [g for g in grasps if len(g["indices"]) == params.fingers]
    if same:
        pts = np.asarray([g["points"] for g in same], dtype=float)
        nrm = np.asarray([g["normals"] for g in same], dtype=float)
        kw = {"center": out["center"], "torque_scale": record["torque_scale"]}
        fc = closure.force_closure(pts, nrm, params.mu, method=params.method, **kw)
        for k in np.flatnonzero(fc != np.asarray([g["force_closure"] for g in same])):
            g = same[k]
            g["force_closure"] = bool(fc[k])
            for norm, name in (("l1", "epsilon"), ("linf", "epsilon_linf")):
                g[name] = _records.num(closure.epsilon(pts[k], nrm[k], params.mu, norm=norm,
                                                       **kw))  # fmt: skip
            g["min_friction"] = _records.num(closure.min_friction(pts[k], nrm[k]))
            if "normal_tolerance_deg" in g:
                least = _records.real(g["min_friction"])
                g["normal_tolerance_deg"] = float(normal_tolerance(np.array([least]), params.mu)[0])
    out["grasps"] = grasps
    return out
