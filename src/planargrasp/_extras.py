"""The per-grasp extras of a plan: certified regions, probability of closure, refinement.

Each takes the plan's validated :class:`~planargrasp.params.PlanParams` and calls its stage
with ``validate=False`` (the options were checked once, by the carrier).
"""

from __future__ import annotations

import numpy as np

from planargrasp import ranking
from planargrasp._checks import approach_length as approach_length_for
from planargrasp._progress import SHOW, phase
from planargrasp.errors import InputError

#: With ``refine``, the search keeps at least this many of its best sets, to start the
#: refinement from distinct clusters of good grasps too.
REFINE_POOL = 2048


def choose(shape, p, table, work, fc_idx, fc_eps, images, out):
    """Rank the sets kept: positions of the top grasps, margins scored, completeness.

    ``out`` is the search outcome when sets were left out (pruned or dropped), else None;
    raises :class:`NeedMore` when the sets kept cannot prove the ranking.
    """
    rest = None if out is None else out.threshold
    if p.rank_by == "task" or p.holds:
        from planargrasp import _task_plan

        return _task_plan.choose(shape, p, table, work, fc_idx, fc_eps, images, rest)
    if p.rank_by in ("tolerance", "pfc"):
        # rank a pool of the best grasps by epsilon by their tolerance or probability
        pool = max(4 * p.top, 40)
        chosen, scored, complete = ranking.rank(p.replace(rank_by="epsilon", top=pool), table, work,
                                         fc_idx, fc_eps, images, rest)  # fmt: skip
        pts = work.points[fc_idx[chosen]]
        if p.rank_by == "tolerance":
            nrms = work.normals[fc_idx[chosen]]
            key = np.array([r.radius for r in regions(shape, p, pts, nrms, symmetric=True)])
        else:  # scored in epsilon order until the top is settled (saturated PFC: early)
            key, n = ranking.scored_until_settled(lambda k: pfc(shape, p, pts[k]).value,
                                                  fc_eps[chosen], p.top)  # fmt: skip
            chosen, key = chosen[:n], key[:n]
            note = saturation_note(key, p.top, pool=len(pts))
            if note:
                scored = {**scored, "pfc_note": note}
        sub = ranking.rank_order(fc_idx[chosen], {p.rank_by: key, "epsilon": fc_eps[chosen]},
                                 p.rank_by, limit=p.top)  # fmt: skip
        return chosen[sub], scored, False
    return ranking.rank(p, table, work, fc_idx, fc_eps, images, rest)


def refined(shape, p, work, used, fc_idx, fc_eps, best):
    """Refine the top grasps and the best of other clusters (:mod:`planargrasp.refine`).

    Starts: the plan's grasps, then the best set (by epsilon, among the best
    :data:`REFINE_POOL` kept) of each other combination of outline runs between real corners
    that the fingers lie on, up to ``max(2 top, 8)`` more.
    The refined grasps are ordered by the measure (ties: the start order), near-duplicates
    (every finger within 1e-4 of the size of a better refined grasp's) dropped, ``top`` kept.
    """
    from planargrasp.refine import Refined, refine_grasps

    if shape is None:
        raise InputError("refine: needs a shape (the fingers slide along its outline)")
    from planargrasp.robust import Outline

    m = p.fingers
    starts = [tuple(r) for r in best.tolist()]
    if len(fc_idx):
        # one start per combination of the outline runs (between real corners) the fingers
        # are on, best first: refinement slides a finger along its run, never across a corner
        outline = Outline(shape, p.corner_angle, 0.0)
        run = np.zeros(len(work), dtype=np.int64)
        for r in np.unique(work.ring).tolist():
            sel = work.ring == r
            run[sel] = np.searchsorted(outline.corners[r], work.s[sel], side="right")
        order = ranking.rank_order(fc_idx, {"epsilon": fc_eps}, "epsilon",
                                   limit=min(len(fc_idx), REFINE_POOL))  # fmt: skip

        def runs(row):
            return tuple(sorted(zip(work.ring[row].tolist(), run[row].tolist(), strict=True)))

        seen = {runs(r) for r in best}
        for row in fc_idx[order].tolist():
            if len(starts) >= len(best) + max(2 * p.top, 8):
                break
            key = runs(row)
            if key not in seen and tuple(row) not in starts:
                seen.add(key)
                starts.append(tuple(row))
    if not starts:
        return Refined(points=np.zeros((0, m, 2)), normals=np.zeros((0, m, 2)),
                       ring=np.zeros((0, m), int), s=np.zeros((0, m)), value=np.zeros(0),
                       epsilon=np.zeros(0), start_value=np.zeros(0), gain=np.zeros(0),
                       rank=np.zeros(0, int), force_closure=np.zeros(0, bool))  # fmt: skip
    idx = np.array(starts, dtype=np.int64).reshape(-1, m)
    rank = np.concatenate([np.arange(len(best)), np.full(len(idx) - len(best), -1)])
    measure = p.rank_by if p.rank_by in ("epsilon_linf", "min_friction") else "epsilon"
    res = refine_grasps(
        shape, work.points[idx], p.mu, normals=work.normals[idx], measure=measure,
        center=p.center, torque_scale=p.torque_scale, corner_angle=p.corner_angle,
        corner_clearance=p.corner_clearance, min_separation=p.min_separation,
        gripper=p.gripper, check_access=p.check_access, approach_length=p.approach_length,
        rank=rank, start_indices=used[idx], progress=SHOW.get(), validate=False,
    )  # fmt: skip
    order = np.lexsort((np.arange(len(res)), -res.value))
    keep, tol = [], 1e-4 * shape.size
    for k in order.tolist():
        if not res.force_closure[k]:
            continue
        near = any(np.abs(res.points[k][:, None] - res.points[j][None]).max(-1).min(1).max()
                   <= tol for j in keep)  # fmt: skip
        if not near:
            keep.append(k)
        if len(keep) == p.top:
            break
    sel = np.array(keep, dtype=np.int64)
    return Refined(
        points=res.points[sel], normals=res.normals[sel], ring=res.ring[sel], s=res.s[sel],
        value=res.value[sel], epsilon=res.epsilon[sel], start_value=res.start_value[sel],
        gain=res.gain[sel], rank=res.rank[sel], force_closure=res.force_closure[sel],
        measure=res.measure, start_indices=res.start_indices[sel],
    )  # fmt: skip


def regions(shape, p, points, normals, *, symmetric=False):
    """Certified contact regions of grasps ``points (G, m, 2)`` (the plan's conventions).

    With a fingertip hand every interval also stays where its fingertip can touch.
    """
    from planargrasp.grippers import Fingertips, free_arcs
    from planargrasp.robust import contact_regions

    free = None
    if isinstance(p.gripper, Fingertips):
        reach = None
        if p.check_access:
            reach = approach_length_for(shape, p.approach_length)
        free = free_arcs(shape, p.gripper.radius, reach)
    return [
        contact_regions(
            shape,
            g,
            p.mu,
            symmetric=symmetric,
            center=p.center,
            torque_scale=p.torque_scale,
            corner_angle=p.corner_angle,
            corner_clearance=p.corner_clearance,
            free=free,
            normals=nrm,
            validate=False,
        )  # fmt: skip
        for g, nrm in phase(zip(points, normals, strict=True), "regions", len(points))
    ]


def saturation_note(values, top: int, pool: int | None = None) -> str | None:
    """Say so when the best ``top`` of the probabilities scored ``values`` are all equal.

    The ranking by PFC then orders them by epsilon, its next criterion. ``pool``: the grasps
    that were to be scored, when scoring stopped early (:func:`ranking.scored_until_settled`).
    """
    values = np.sort(np.asarray(values, dtype=float))[::-1]
    best = values[: max(top, 1)]
    if len(best) < 2 or not np.all(best == best[0]):
        return None
    scored = f"{len(values)} grasps scored"
    if pool is not None and pool > len(values):
        scored = (f"{len(values)} grasps scored (of a pool of {pool}: the others could not "
                  "enter the top)")  # fmt: skip
    which = (f"all {scored} have" if len(best) == len(values) else
             f"the best {len(best)} of the {scored} all have")  # fmt: skip
    return (f"pfc saturated: {which} PFC {best[0]:.3f}, so they are ranked by epsilon (the "
            "next criterion); more noise (--pose-sigma, --slip-sigma, --normal-sigma, "
            "--mu-sigma) or --rank-by tolerance tells them apart")  # fmt: skip


#: Probabilities of closure already computed in this process, by (shape, model, grasp): the
#: ranking pool and the grasps returned score the same grasps once.
_PFC_MEMO: dict = {}


def pfc(shape, p, points):
    """Return the probability of closure of grasps ``points (G, m, 2)`` (the plan's model).

    Each grasp draws from its own stream, seeded by the plan's ``seed`` and the grasp's
    contact points, so its value does not depend on which other grasps are evaluated with it
    (the ranking pool and the grasps returned agree, and each is computed once).
    """
    import zlib

    from planargrasp.robust import Probability, closure_probability

    model = (shape.key, p.mu, p.slip_sigma, p.normal_sigma, p.mu_sigma, p.pfc, p.pose_sigma,
             p.seed)  # fmt: skip

    def one(g):
        key = (model, g.tobytes())
        if key not in _PFC_MEMO:
            if len(_PFC_MEMO) > 4096:
                _PFC_MEMO.clear()
            _PFC_MEMO[key] = closure_probability(
                shape,
                g,
                p.mu,
                slip_sigma=p.slip_sigma,
                normal_sigma=p.normal_sigma,
                mu_sigma=p.mu_sigma or 0.0,
                samples=p.pfc,
                pose_sigma=p.pose_sigma,
                rng=np.random.default_rng([p.seed, zlib.crc32(g.tobytes())]),
                validate=False,
            )
        return _PFC_MEMO[key]

    parts = [one(g) for g in phase(np.ascontiguousarray(points, dtype=float), "pfc",
                                   len(points))]  # fmt: skip
    return Probability(
        value=np.array([float(q.value[0]) for q in parts]),
        low=np.array([float(q.low[0]) for q in parts]),
        high=np.array([float(q.high[0]) for q in parts]),
        samples=np.array([int(q.samples[0]) for q in parts]),
        model=parts[0].model if parts else {},
    )


def pfc_fields(shape, p, points):
    """``pfc`` and ``pfc_ci`` for the Grasps of a plan with ``pfc=SAMPLES``."""
    if p.pfc is None:
        return {}
    if shape is None:
        raise InputError("pfc: needs a shape (contacts slip along its outline)")
    if not len(points):
        return {"pfc": np.zeros(0), "pfc_ci": np.zeros((0, 2))}
    prob = pfc(shape, p, points)
    return {"pfc": prob.value, "pfc_ci": np.stack([prob.low, prob.high], -1)}


def region_fields(shape, p, points, normals):
    """``regions`` and ``tolerance`` for the Grasps of a plan with ``regions=True``."""
    if not p.regions:
        return {}
    if shape is None:
        raise InputError("regions: needs a shape (the regions run along its outline)")
    regs = regions(shape, p, points, normals)
    m = points.shape[1] if points.ndim == 3 else p.fingers
    return {
        "regions": np.array([np.stack([r.lo, r.hi], -1) for r in regs]).reshape(-1, m, 2),
        "tolerance": np.array([r.radius for r in regs], dtype=float),
    }


class JawExtras:
    """Certified regions and probability of closure of parallel-jaw grasps, each worked once.

    ``tolerance`` and ``pfc`` score placements for the ranking (``rank_by``); ``fields`` gives
    the Grasps fields of the chosen ones (``regions (G, 2, 2)``: the offset interval, then the
    angle interval in radians, both relative to the placement; ``tolerance``; ``pfc``,
    ``pfc_ci``), reusing what the ranking worked out. Each grasp's samples are seeded by the
    plan's ``seed`` and its placement, as for point contacts.
    """

    def __init__(self, shape, p):
        self.shape, self.p = shape, p
        self._regions, self._pfc = {}, {}

    @staticmethod
    def _keys(center, theta):
        pairs = zip(np.asarray(center, dtype=float), np.asarray(theta, dtype=float), strict=True)
        return [np.concatenate([c, [t]]).tobytes() for c, t in pairs]

    def regions(self, center, theta):
        """Return the :class:`~planargrasp.grippers.JawRegion` of each placement."""
        from planargrasp.grippers import jaw_regions

        keys = self._keys(center, theta)
        todo = [k for k, key in enumerate(keys) if key not in self._regions]
        for k in phase(todo, "regions", len(todo)):
            self._regions[keys[k]] = jaw_regions(self.shape, self.p.gripper, center[k : k + 1],
                                                 theta[k : k + 1], self.p.mu)[0]  # fmt: skip
        return [self._regions[key] for key in keys]

    def tolerance(self, center, theta, **_):
        """Return each placement's certified offset half-width."""
        return np.array([r.tolerance for r in self.regions(center, theta)], dtype=float)

    def probability(self, center, theta):
        """Return ``(value, low, high)`` per placement (the plan's pose and friction noise)."""
        import zlib

        from planargrasp.grippers import jaw_probability

        p = self.p
        keys = self._keys(center, theta)
        for k in phase(range(len(keys)), "pfc", len(keys)):
            if keys[k] in self._pfc:
                continue
            rng = np.random.default_rng([p.seed, zlib.crc32(keys[k])])
            q = jaw_probability(self.shape, p.gripper, center[k : k + 1], theta[k : k + 1], p.mu,
                                pose_sigma=p.pose_sigma, mu_sigma=p.mu_sigma or 0.0,
                                samples=p.pfc, rng=rng)  # fmt: skip
            self._pfc[keys[k]] = (float(q.value[0]), float(q.low[0]), float(q.high[0]))
        return np.array([self._pfc[key] for key in keys], dtype=float).reshape(-1, 3)

    def pfc(self, center, theta, **_):
        """Return each placement's probability of closure."""
        return self.probability(center, theta)[:, 0]

    def notes(self) -> tuple:
        """Say so when ranked by PFC and every placement scored had the same."""
        if self.p.rank_by != "pfc":
            return ()
        note = saturation_note([v[0] for v in self._pfc.values()], self.p.top)
        return () if note is None else (note,)

    def fields(self, center, theta):
        """Return the Grasps fields of the chosen placements (none unless asked for)."""
        out = {}
        if self.p.regions or self.p.rank_by == "tolerance":
            regs = self.regions(center, theta) if len(theta) else []
            out["regions"] = np.array([[[r.offset_lo, r.offset_hi], [r.angle_lo, r.angle_hi]]
                                       for r in regs], dtype=float).reshape(-1, 2, 2)  # fmt: skip
            out["tolerance"] = np.array([r.tolerance for r in regs], dtype=float)
        if self.p.pfc is not None:
            q = self.probability(center, theta) if len(theta) else np.zeros((0, 3))
            out["pfc"], out["pfc_ci"] = q[:, 0], q[:, 1:]
        return out
