"""Task loads: will this gripper hold this part? (the seed's Proposition 1 with magnitudes).

A :class:`Task` says what a grasp must hold (the part's weight in the plane or out of it, the
arm's accelerations, external loads, a safety factor); :func:`task_answers` says, for a batch
of grasps, the least per-finger force that holds all of it (``required_force``, N), whether a
gripper's ``max_force`` is enough (``holds``), the reserve (``task_margin = max_force /
required_force``), the largest mass held (``max_payload``, kg) and the contact forces at the
worst load.

- **In the plane** the answer is closed form (:mod:`._planar`: the largest ratio of the task
  set's support to the grasp's per-finger wrench set's support over the latter's facets) and
  equals a linear program to rounding.
- **Top-down** (``gravity="down"``) the contact forces are 3-D in circular Coulomb cones: the
  answer is bracketed by two linear programs with polygonal cones inscribed in and
  circumscribed about the circular one (:mod:`._topdown`), the bracket narrower than 0.5 %;
  ``required_force`` is its upper end (the force that certainly holds), ``required_low`` its
  lower end.

A finger is what a force limit applies to: a point finger or fingertip (its normal force),
or a jaw pad (the squeeze force shared by the pad's contacts).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planargrasp._arrays import readonly
from planargrasp.errors import InputError
from planargrasp.tasks._model import STANDARD_GRAVITY, Load, Task
from planargrasp.tasks._planar import (
    CHUNK,
    finger_generators,
    lp_required,
    payload_planar,
    planar_bounds,
    primitive_wrenches,
    required_planar,
    spans_space,
)
from planargrasp.tasks._set import TaskSet, metres_per_unit, resolve
from planargrasp.tasks._topdown import BRACKET, topdown

__all__ = [
    "BRACKET",
    "STANDARD_GRAVITY",
    "Load",
    "Task",
    "TaskAnswers",
    "TaskSet",
    "lower_bounds",
    "metres_per_unit",
    "resolve",
    "task_answers",
]


@dataclass(frozen=True, eq=False)
class TaskAnswers:
    """What a batch of G grasps of C contacts does with a task.

    Attributes
    ----------
    required_force : (G,) float
        The least per-finger force (N) that holds the whole task set (inf: no force does).
        Top-down: the upper end of the bracket (a force that certainly holds).
    required_low : (G,) float
        The lower end (equal to ``required_force`` in the plane, where it is exact).
    holds : (G,) bool or None
        ``required_force <= max_force`` (None without a force limit).
    task_margin : (G,) float
        ``max_force / required_force`` (>= 1 holds, with that reserve); NaN without a limit.
    max_payload : (G,) float
        The largest mass (kg) whose weight and inertia, with the external loads, are held at
        ``max_force`` (inf when no load scales with the mass; NaN without a limit).
    forces : (G, C, 3) float
        Contact forces ``(normal, in-plane friction along t = (-n_y, n_x), vertical
        friction)`` in N that hold the worst task wrench at the required force (NaN where
        not computed).
    max_force : float or None
    top_down : bool
        The answers are a bracket (3-D contact forces) rather than closed form.
    """

    required_force: np.ndarray
    required_low: np.ndarray
    holds: np.ndarray | None
    task_margin: np.ndarray
    max_payload: np.ndarray
    forces: np.ndarray
    max_force: float | None
    top_down: bool

    def __post_init__(self):
        for name in ("required_force", "required_low", "task_margin", "max_payload", "forces"):
            object.__setattr__(self, name, readonly(np.asarray(getattr(self, name), float)))
        if self.holds is not None:
            object.__setattr__(self, "holds", readonly(np.asarray(self.holds, dtype=bool)))

    def __len__(self) -> int:
        return len(self.required_force)


def _groups(groups, c):
    if groups is None:
        return tuple((i,) for i in range(c))
    out = tuple(tuple(int(i) for i in g) for g in groups)
    flat = sorted(i for g in out for i in g)
    if flat != list(range(c)):
        raise InputError(f"groups: expected a partition of the {c} contacts, got {groups!r}")
    return out


def _check(points, normals, mu, max_force):
    p = np.asarray(points, dtype=float)
    n = np.asarray(normals, dtype=float)
    if p.ndim == 2:
        p, n = p[None], n[None]
    if p.ndim != 3 or p.shape[-1] != 2 or n.shape != p.shape:
        raise InputError(f"points, normals: expected (G, C, 2) arrays, got {p.shape}, {n.shape}")
    if not (np.isfinite(p).all() and np.isfinite(n).all()):
        raise InputError("points, normals: must be finite")
    if (np.hypot(n[..., 0], n[..., 1]) == 0).any():
        raise InputError("normals: must be non-zero")
    if not (isinstance(mu, int | float) and math.isfinite(mu) and mu >= 0):
        raise InputError(f"mu: expected a number >= 0, got {mu!r}")
    if max_force is not None and not (math.isfinite(max_force) and max_force > 0):
        raise InputError(f"max_force: expected a force in N > 0, got {max_force!r}")
    return p, n


def lower_bounds(points, normals, mu, tset: TaskSet, groups=None) -> np.ndarray:
    """Cheap lower bounds ``(G,)`` of ``required_force`` (exact in the plane).

    Top-down, the in-plane part of the task needs at least its planar force (the 3-D cone's
    in-plane friction is at most ``mu f_n``), and the weight needs ``W / (mu fingers)``.
    """
    p, n = _check(points, normals, mu, None)
    g = _groups(groups, p.shape[1])
    out = np.empty(len(p))
    for s in range(0, len(p), CHUNK):
        gens = finger_generators(primitive_wrenches(p[s:s + CHUNK], n[s:s + CHUNK], mu,
                                                    tset.center, tset.scale), g)  # fmt: skip
        out[s : s + CHUNK] = required_planar(gens, tset)[0]
    if tset.top_down:
        w = tset.weight
        out = np.maximum(out, np.inf if mu == 0 and w > 0 else w / max(mu * len(g), 1e-300))
        out[~_weight_balances(p, tset)] = np.inf
    return out


def _weight_balances(points, tset) -> np.ndarray:
    """``(G,) bool``: vertical contact forces can carry the weight with no moment.

    ``sum f_z = W`` and ``sum f_z r = 0`` (r from the centre of mass) have a solution iff the
    weight's row ``(W, 0, 0)`` is in the span of the contacts' rows ``(1, r_x, r_y)``: not
    when the contacts lie on one line that misses the centre of mass (the part turns about
    it, whatever the grip). Least squares, with a tolerance relative to the part's size.
    """
    r = (points - tset.center) * tset.scale
    a = np.stack([np.ones(r.shape[:2]), r[..., 0], r[..., 1]], 1)  # (G, 3, C)
    size = max(float(np.abs(r).max(initial=0.0)), 1e-300)
    b = np.array([1.0, 0.0, 0.0])
    x = np.linalg.pinv(a, rcond=1e-12) @ b  # (G, C): the least-norm forces per unit weight
    resid = np.linalg.norm(np.einsum("gkc,gc->gk", a, x) - b, axis=-1)
    return (tset.weight == 0) | (resid <= 1e-9 * max(1.0, size))


def task_answers(points, normals, mu, task, *, shape=None, scale=None, groups=None,
                 max_force=None, forces=True) -> TaskAnswers:  # fmt: skip
    """Answer a task for grasps ``points, normals (G, C, 2)`` at friction ``mu``.

    Parameters
    ----------
    points, normals : (G, C, 2) float
        Contacts (shape units) and inward normals.
    mu : float
    task : Task or TaskSet
        A :class:`Task` is resolved on ``shape`` (area, centroid, inertia, units).
    shape : Shape, optional
    scale : float, optional
        Metres per drawing unit (default from the shape's units; a part with none is refused).
    groups : sequence of sequences of int, optional
        The contacts of each finger (default: each contact a finger; a jaw: ``[(0, 1),
        (2, 3)]``, each pad's two contact ends).
    max_force : float, optional
        The per-finger force limit (N).
    forces : bool, default True
        Compute the contact forces at the worst load (an LP per grasp).

    Returns
    -------
    TaskAnswers

    Examples
    --------
    Two fingers on opposite faces of a 0.1 m bar, picked top-down: ``m g / (2 mu)``.

    >>> ans = task_answers([[[-0.05, 0], [0.05, 0]]], [[[1, 0], [-1, 0]]], 0.5,
    ...                    Task(mass=0.2, gravity="down", center_of_mass=(0, 0)), scale=1.0)
    >>> round(float(ans.required_force[0]), 3), 0.2 * 9.80665 / (2 * 0.5)
    (1.961, 1.96133)
    """
    p, n = _check(points, normals, mu, max_force)
    g = _groups(groups, p.shape[1])
    tset = task if isinstance(task, TaskSet) else resolve(task, shape, scale=scale)
    size = len(p)
    req, low = np.empty(size), np.empty(size)
    payload = np.full(size, np.nan)
    fout = np.full((size, p.shape[1], 3), np.nan)
    if tset.top_down:
        for q in range(size):
            r = topdown(p[q], n[q], mu, g, tset, max_force)
            req[q], low[q], payload[q], fout[q] = r["high"], r["low"], r["payload"], r["forces"]
    else:
        for s in range(0, size, CHUNK):
            sl = slice(s, s + CHUNK)
            w = primitive_wrenches(p[sl], n[sl], mu, tset.center, tset.scale)
            gens = finger_generators(w, g)
            bounds = planar_bounds(gens, tset)  # the candidate planes, once per chunk
            req[sl], worst, normals_c = required_planar(gens, tset, bounds=bounds)
            flat = ~spans_space(gens)
            for q in np.flatnonzero(flat):  # the wrenches span a plane: Z is flat, use the LP
                r = _flat_lp(w[q], g, tset, max_force)
                req[s + q], payload[s + q] = r
            if max_force is not None:
                pl = payload_planar(gens, tset, max_force, bounds=bounds)
                payload[sl] = np.where(flat, payload[sl], pl)
            if forces:
                for q in range(len(w)):
                    if np.isfinite(req[s + q]) and not flat[q]:
                        wst = tset.worst(-normals_c[q, worst[q]])
                        fout[s + q] = _planar_forces(w[q], g, wst, mu)
        low[:] = req
    holds = None if max_force is None else req <= max_force
    margin = np.full(size, np.nan) if max_force is None else np.where(
        req > 0, max_force / np.where(req > 0, req, 1.0), np.inf)  # fmt: skip
    return TaskAnswers(required_force=req, required_low=low, holds=holds, task_margin=margin,
                       max_payload=payload, forces=fout, max_force=max_force,
                       top_down=tset.top_down)  # fmt: skip


def _finger_of(groups, c):
    finger = np.empty(c, dtype=np.int64)
    for f, grp in enumerate(groups):
        finger[list(grp)] = f
    return finger


def _flat_lp(w, groups, tset, max_force):
    """In-plane LP for a grasp whose wrenches ``w (C, 2, 3)`` span only a plane.

    The task's discs and arcs become polygons around them (256 sides): an upper bound.
    """
    fing = np.repeat(_finger_of(groups, len(w)), 2)
    vl, vm = tset.vertices(256, outer=True)
    loads = np.repeat(vl, len(vm), axis=0)  # every pair (load vertex, per-kg vertex)
    per_kg = np.tile(vm, (len(vl), 1))
    force = lp_required(w.reshape(-1, 3), fing, loads + tset.mass * per_kg)[0]
    payload = np.nan
    if max_force is not None:
        payload = lp_required(w.reshape(-1, 3), fing, loads, payload=(max_force, per_kg))[0]
    return force, payload


def _planar_forces(w, groups, wrench, mu):
    """Contact forces ``(C, 3)`` holding ``wrench`` at the least per-finger force."""
    c = len(w)
    fing = np.repeat(_finger_of(groups, c), 2)
    _, a = lp_required(w.reshape(-1, 3), fing, wrench[None])
    if a is None:
        return np.full((c, 3), np.nan)
    a = a.reshape(c, 2)
    return np.column_stack([a.sum(1), mu * (a[:, 0] - a[:, 1]), np.zeros(c)])


# The public home of the carriers (pickles, reprs and the API reference name this path).
for _cls in (Load, Task, TaskAnswers, TaskSet):
    _cls.__module__ = __name__
del _cls
