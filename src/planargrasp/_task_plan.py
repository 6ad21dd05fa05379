"""A plan with a task: the task answers of its grasps, and ranking or filtering by them.

The answers come from :mod:`planargrasp.tasks`. In the plane they are exact and cheap (closed
form, vectorised), so ranking by them scores every force-closure set the search keeps; top
down each answer is a pair of linear programs, so the ranking goes best first by a cheap lower
bound (:func:`planargrasp.tasks.lower_bounds`) and stops once the k-th best certified force is
below the next bound: the sets it never solves cannot be better.
"""

from __future__ import annotations

import numpy as np

from planargrasp import ranking, tasks
from planargrasp.errors import InputError

#: A parallel jaw's fingers are its pads: contacts 0, 1 (jaw A) and 2, 3 (jaw B).
JAW_PADS = ((0, 1), (2, 3))

#: Ranking by a task (or keeping only the grasps that hold) scores every force-closure set
#: the search keeps; above this many sets it is refused (use ``budget``).
MAX_SETS = 2_000_000

#: Top down, at most this many sets (times ``top``, at least :data:`TOP_DOWN_MIN`) get their
#: linear programs, best first by the lower bound; the plan's notes say whether the ranking
#: was proven within them.
TOP_DOWN_POOL = 4
TOP_DOWN_MIN = 20


def max_force(p):
    """Return the gripper's force limit (N), or None."""
    return getattr(p.gripper, "max_force", None)


def task_set(shape, p):
    """Resolve the plan's task on its shape (a part with no unit is refused, naming it)."""
    if shape is None:
        raise InputError("task: needs a shape (its outline gives the mass, centroid, inertia)")
    return tasks.resolve(p.task, shape)


def _groups(p, m):
    return JAW_PADS if m == 4 and p.gripper is not None and p.gripper.kind == "parallel_jaw" \
        else None  # fmt: skip


def task_fields(shape, p, points, normals) -> dict:
    """``required_force`` ... ``contact_forces`` for the Grasps of a plan with a task."""
    if p.task is None:
        return {}
    ts = task_set(shape, p)
    g = len(points)
    if not g:
        m = points.shape[1] if points.ndim == 3 else p.fingers
        z = np.zeros(0)
        return {"required_force": z, "required_low": z, "task_margin": z, "max_payload": z,
                "contact_forces": np.zeros((0, m, 3)),
                **({} if max_force(p) is None else {"holds": np.zeros(0, bool)})}  # fmt: skip
    ans = tasks.task_answers(points, normals, p.mu, ts, groups=_groups(p, points.shape[1]),
                             max_force=max_force(p))  # fmt: skip
    out = {"required_force": ans.required_force, "required_low": ans.required_low,
           "task_margin": ans.task_margin, "max_payload": ans.max_payload,
           "contact_forces": ans.forces}  # fmt: skip
    if ans.holds is not None:
        out["holds"] = ans.holds
    return out


def other_sets(work, fc_idx, filters) -> np.ndarray:
    """Return every contact set through the plan's filters that is not in ``fc_idx``.

    The sets that are not force-closure, for a ranking by a task (a grasp that is not
    force-closure may hold it). Refused above :data:`MAX_SETS` sets (give ``budget``).
    """
    from planargrasp import candidates

    n, m = len(work.points), fc_idx.shape[1]
    total = candidates.count_combinations(n, m)
    if total > MAX_SETS:
        raise InputError(
            f"rank_by: ranking by a task scores every contact set, and there are {total:,} "
            f"(more than {MAX_SETS:,}); give budget= (--budget) or fewer contacts"
        )
    every = filters(candidates.all_combinations(n, m))[0]
    weights = n ** np.arange(m, dtype=np.int64)
    known = np.isin(every.astype(np.int64) @ weights, fc_idx.astype(np.int64) @ weights)
    return every[~known]


def certified(points, normals, p, ts, order, lows, top, keep=None):
    """Walk ``order`` best first; return ``(positions, required)`` of the best ``top``.

    ``lows`` are lower bounds (exact in the plane). Top down each set in turn gets its
    certified (upper) force, until ``top`` are found whose k-th force is at most the next
    lower bound (ranking by the force), or, with ``keep`` (a filter on the force), until
    ``top`` pass it (ranking by another margin, ``order`` already in that order).
    """
    if not ts.top_down:
        pos = order if keep is None else order[keep(lows[order])]
        return pos[:top], lows[pos[:top]]
    groups = _groups(p, points.shape[1])
    found, force = [], []
    budget = max(TOP_DOWN_POOL * top, TOP_DOWN_MIN)
    for q in order.tolist():
        budget -= 1
        if budget < 0:
            break
        if keep is None and len(found) >= top and np.sort(force)[top - 1] <= lows[q]:
            break
        if keep is not None and not keep(lows[q]):
            continue
        if np.isinf(lows[q]):  # no force holds it (the bound is the answer): no LP
            found.append(q)
            force.append(np.inf)
            continue
        f = tasks.task_answers(points[q][None], normals[q][None], p.mu, ts, groups=groups,
                               forces=False).required_force[0]  # fmt: skip
        if keep is None or keep(f):
            found.append(q)
            force.append(f)
            if keep is not None and len(found) == top:
                break
    found, force = np.asarray(found, dtype=np.int64), np.asarray(force, dtype=float)
    if keep is None:
        sub = np.lexsort((np.arange(len(force)), force))[:top]
        found, force = found[sub], force[sub]
    return found, force


def _walk_note(points, normals, p, ts, order, lows, top):
    """Return the certified walk of a top-down ranking, and a note if its budget stopped it."""
    found, force = certified(points, normals, p, ts, order, lows, top)
    if not ts.top_down or not len(order):
        return found, force, None
    budget = max(TOP_DOWN_POOL * top, TOP_DOWN_MIN)
    walked = min(budget, len(order))
    proven = walked == len(order) or (len(force) >= top and force[top - 1] <= lows[order[walked]]
                                      if walked < len(order) else True)  # fmt: skip
    if proven:
        return found, force, None
    note = (
        f"task: the top-down ranking solved the {walked} sets of least lower bound "
        f"(of {len(order):,}); sets past them were not solved, so a better grasp may be "
        "among them (its bound is below the last force found)"
    )
    return found, force, note


def choose(shape, p, table, work, fc_idx, fc_eps, images, rest):
    """Positions of the top grasps among the force-closure sets kept, by the task.

    ``rank_by="task"``: the least required force first (ties by epsilon); ``holds``: only
    the sets whose required force is within the gripper's limit, in the plan's ranking.
    """
    if len(fc_idx) > MAX_SETS:
        raise InputError(
            f"rank_by: ranking by a task scores every force-closure set, and this search keeps "
            f"{len(fc_idx):,} (more than {MAX_SETS:,}); give budget= (--budget) or fewer contacts"
        )
    ts = task_set(shape, p)
    points, normals = work.points[fc_idx], work.normals[fc_idx]
    lows = tasks.lower_bounds(points, normals, p.mu, ts, _groups(p, points.shape[1]))
    limit = max_force(p)
    keep = None if not p.holds else (lambda f: f <= limit)
    if p.rank_by == "task":
        order = ranking.rank_order(fc_idx, {"required_force": lows, "epsilon": fc_eps}, "task")
        found, force, note = _walk_note(points, normals, p, ts, order, lows, p.top)
        # the least forces first: the grasps that hold are the first ones
        scored = {} if note is None else {"task_note": note}
        return (found if keep is None else found[force <= limit]), scored, False
    chosen, scored, _ = ranking.rank(p.replace(top=len(fc_idx), holds=False), table, work,
                                     fc_idx, fc_eps, images, rest)  # fmt: skip
    found, _ = certified(points, normals, p, ts, chosen, lows, p.top, keep=keep)
    return found, {}, False


def jaw_score(shape, p):
    """Return a jaw placement score for :func:`~planargrasp.grippers.plan_jaw` (larger first).

    ``rank_by="task"``: minus the required force, over a pool of the best force-closure
    placements by epsilon and the others with the least lower bounds of the force;
    ``holds``: NaN (left out) where the force exceeds ``max_force``, else the plan's own
    order (epsilon).
    """
    ts = task_set(shape, p)
    limit = max_force(p)

    def score(center, theta, *, points, normals):
        if p.rank_by == "task":
            lows = tasks.lower_bounds(points, normals, p.mu, ts, JAW_PADS)
            order = np.lexsort((np.arange(len(lows)), lows))
            found, force = certified(points, normals, p, ts, order, lows, p.top)
            # the others are no better than the top found (their bound says so): rank them
            # after, by that bound
            key = -np.nextafter(np.maximum(lows, force.max(initial=0.0)), np.inf)
            key[found] = -force
        else:
            force = tasks.task_answers(points, normals, p.mu, ts, groups=JAW_PADS,
                                       forces=False).required_force  # fmt: skip
            key = np.zeros(len(force))
        return np.where(p.holds & (-key > (limit or np.inf)), np.nan, key)

    if p.rank_by == "task":  # pool every fitting placement by minus a lower bound of the force
        score.bound = lambda points, normals: -tasks.lower_bounds(points, normals, p.mu, ts,
                                                                  JAW_PADS)  # fmt: skip
    return score


def jaw_note(p) -> tuple:
    """Return the note of a jaw plan ranked by its task: the pool it ranked."""
    if p.task is None or p.rank_by != "task":
        return ()
    pool = max(4 * p.top, 40)
    return (
        f"task: ranked the best {pool} distinct force-closure placements by epsilon and "
        f"the {pool} others of least lower bound by their required force (the rest were "
        "not solved)",
    )
