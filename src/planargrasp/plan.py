"""Compose the stages: shape -> contacts -> candidates -> closure -> ranking -> a Plan.

The carriers it returns live in :mod:`planargrasp.results`, the parameters it runs in
:mod:`planargrasp.params`.
"""

from __future__ import annotations

import contextvars
import math
import os
import sys
import time

import numpy as np
import shapely

from planargrasp import candidates, closure, ranking, search
from planargrasp._arrays import readonly
from planargrasp.contacts import Contacts, corner_contacts, join_contacts, sample_contacts
from planargrasp.errors import InputError, SearchInterrupted
from planargrasp.gripper import ParallelJaw, body_clear, spread_ok, tip_centers, touchable
from planargrasp.jaw import boundary_edges, jaw_candidates, jaw_sweep_clear
from planargrasp.params import PlanParams
from planargrasp.results import Distribution, Grasps, Histogram, Plan, SearchStats
from planargrasp.shape import Shape, load, require_single_part, symmetries

__all__ = ["plan", "reachable"]


def plan(
    source,
    params: PlanParams | None = None,
    *,
    rng=None,
    chunk: int = 65536,
    progress: bool | None = False,
    distribution: int = 0,
    time_limit: float | None = None,
    prune: bool = True,
    keep_all: bool = False,
    workers: int | None = None,
    **options,
) -> Plan:
    """Find the best force-closure grasps of a part.

    Parameters
    ----------
    source : Shape, str, os.PathLike or Contacts
        A part (a path is read with :func:`planargrasp.load`; it must be one connected part)
        or explicit contacts (then ``center`` defaults to (0, 0) and ``torque_scale`` to 1).
    params : PlanParams, optional
        The search options (see :class:`~planargrasp.params.PlanParams` for each one and its
        default); keywords in ``options`` change them.
    rng : int, optional
        The seed of ``budget`` sampling (the same as ``seed=``; a plan records its seed, so
        this must be an integer).
    chunk : int, default 65536
        Contact sets per block; memory is bounded by it, results do not depend on it.
    progress : bool or None, default False
        A tqdm progress bar on stderr; ``None`` shows it only when stderr is a terminal.
    distribution : int, default 0
        Also keep a seeded uniform sample of at most this many force-closure grasps with
        their least friction (:attr:`Plan.distribution`, for the report's histograms).
    time_limit : float, optional
        Stop testing contact sets after this many seconds and return the best grasps of the
        sets tested, with ``stats.partial`` True and a note saying how far it got. Ctrl-C
        (``KeyboardInterrupt``) does the same but raises
        :class:`~planargrasp.errors.SearchInterrupted`, whose ``plan`` holds that result.
    prune : bool, default True
        Skip the contact sets whose upper bound on epsilon cannot reach the top (see
        :mod:`planargrasp.search`); the grasps returned are the same as with ``False``, which
        scores every force-closure set and keeps exact histograms (:attr:`Plan.histogram`).
    keep_all : bool, default False
        Also return every force-closure set and its epsilon (``Plan.fc_indices``,
        ``Plan.fc_epsilon``): memory grows with their number. Otherwise memory is bounded:
        the top sets, the histograms and the ``distribution`` sample.
    workers : int, optional
        Processes to search in (default: every core, for searches of at least
        :data:`PARALLEL_MIN_SETS` sets; one otherwise). The result is the same for any count.
    **options
        Any field of :class:`~planargrasp.params.PlanParams`: ``fingers``, ``mu``,
        ``count``, ``spacing``, ``top``, ``rank_by``, ``method``, ``min_separation``,
        ``diversity``, ``check_access``, ``approach_length``, ``budget``, ``seed``,
        ``corner_angle``, ``corner_clearance``, ``center``, ``torque_scale``.

    Returns
    -------
    Plan

    Notes
    -----
    Ranking: larger epsilon first (or smaller least friction), ties broken by the other
    margins and then by the lexicographically smaller contact set, so the order never depends
    on ``chunk``. ``method="paper"`` reproduces the paper's eq. (23) as printed, which accepts
    grasps that are not force-closure (their margins are then 0 and
    ``grasps.force_closure`` says False).

    Examples
    --------
    >>> import planargrasp as pg
    >>> square = pg.load([(0, 0), (10, 0), (10, 10), (0, 10)])
    >>> result = pg.plan(square, fingers=2, mu=0.3, count=8, top=2, corner_clearance=0)
    >>> result.contacts.points[[0, 5]].tolist()  # two fingers facing each other
    [[2.5, 0.0], [2.5, 10.0]]
    >>> result.grasps.indices.tolist(), result.stats.force_closure
    ([[0, 5], [1, 4]], 4)
    >>> pg.plan(square, result.params.replace(mu=0.0)).stats.force_closure  # no friction
    0
    """
    token = _SHOW.set(progress)
    try:
        return _plan(source, params, rng, chunk, progress, distribution, time_limit, prune,
                     keep_all, workers, options)  # fmt: skip
    finally:
        _SHOW.reset(token)


#: Whether the running plan shows progress lines (its ``progress`` argument).
_SHOW = contextvars.ContextVar("planargrasp_progress", default=False)


def _phase(items, desc, total):
    """Iterate ``items`` with a progress line named ``desc`` when the plan shows progress.

    The line appears only when the phase lasts more than a second (tqdm's ``delay``).
    """
    show = _SHOW.get()
    if show is False:
        return items
    from tqdm import tqdm

    return tqdm(items, desc=desc, total=total, unit="grasps", delay=1.0, leave=False,
                disable=None if show is None else not show)  # fmt: skip


def _plan(source, params, rng, chunk, progress, distribution, time_limit, prune, keep_all,
          workers, options):  # fmt: skip
    """Run the body of :func:`plan` (its arguments, in order)."""
    t0 = time.perf_counter()
    if rng is not None:
        if "seed" in options:
            raise InputError("rng, seed: give one (they are the same option)")
        if isinstance(rng, bool) or not isinstance(rng, int | np.integer):
            raise InputError(
                f"rng: a plan records its seed, so give an integer, got {type(rng).__name__}"
            )
        options["seed"] = int(rng)
    if params is None:
        params = PlanParams()
    elif not isinstance(params, PlanParams):
        raise InputError(f"params: expected a PlanParams, got {type(params).__name__}")
    if options:
        params = params.replace(**options)
    chunk = _positive(chunk, "chunk")
    if time_limit is not None and not (
        isinstance(time_limit, int | float) and not isinstance(time_limit, bool)
        and math.isfinite(time_limit) and time_limit > 0
    ):  # fmt: skip
        raise InputError(f"time_limit: expected a finite number of seconds > 0, got {time_limit!r}")
    distribution = _positive(distribution, "distribution", zero=True)
    for name, value in (("prune", prune), ("keep_all", keep_all)):
        if not isinstance(value, bool | np.bool_):
            raise InputError(f"{name}: expected True or False, got {value!r}")
    if workers is not None:
        workers = _positive(workers, "workers")
    p = params

    shape = None
    if isinstance(source, Contacts):
        contacts = source
        if len(contacts) < p.fingers:
            raise InputError(
                f"source: {len(contacts)} contacts cannot make a {p.fingers}-finger grasp"
            )
        if p.check_access:
            raise InputError("check_access: needs a shape, but source is a Contacts")
        if p.gripper is not None:
            raise InputError("gripper: needs a shape (its fingertips are tested against it)")
        if p.holes != "include":
            raise InputError("holes: needs a shape, but source is a Contacts")
        ref = np.zeros(2) if p.center is None else np.asarray(p.center, dtype=float)
        rho = 1.0 if p.torque_scale is None else p.torque_scale
    else:
        shape = source if isinstance(source, Shape) else load(source)
        require_single_part(shape)
        if isinstance(p.gripper, ParallelJaw):
            return _plan_jaw(shape, p, t0)
        contacts = sample_contacts(
            shape,
            count=p.count,
            spacing=p.spacing,
            corner_angle=p.corner_angle,
            corner_clearance=p.corner_clearance,
        )
        if p.gripper is not None:  # rolling fingertips can also touch convex corners
            corners = corner_contacts(shape, corner_angle=p.corner_angle)
            contacts = join_contacts(contacts, corners)
        ref = shape.centroid if p.center is None else np.asarray(p.center, dtype=float)
        rho = shape.radius if p.torque_scale is None else p.torque_scale

    mask, dropped = _usable(p, shape, contacts)
    usable = np.flatnonzero(mask).astype(np.int32)  # int32 keeps F x m index lists small
    n_use = len(usable)
    total = candidates.count_combinations(n_use, p.fingers)
    sampled = p.budget is not None and total > p.budget
    generator = np.random.default_rng(p.seed)

    sets = None
    lazy = None
    if sampled and closure.prepare_bytes(n_use) <= SAMPLED_TABLE_BYTES:
        # the pair tables of every usable contact are small: sets stay ranks until a task
        # unranks its share (the same sets as sample_combinations, from the same draws)
        lazy = candidates.ranked_sample(n_use, p.fingers, p.budget, generator)
    if lazy is not None:
        sets, used, considered = lazy, usable, p.budget
    elif sampled:
        sets = usable[candidates.sample_combinations(n_use, p.fingers, p.budget, generator)]
        # A sampled search touches only the contacts of its sets: the kernel's pair table is
        # built over those alone (sorted, so compact indices keep the lexicographic order).
        used = np.flatnonzero(np.bincount(sets.ravel(), minlength=len(contacts))).astype(np.int32)
        compact = np.zeros(len(contacts), dtype=np.int32)
        compact[used] = np.arange(len(used), dtype=np.int32)
        sets = compact[sets]
        considered = p.budget
    else:
        used = usable
        considered = total
    total_planned = considered
    need = closure.prepare_bytes(len(used))
    batch = sampled and need > SAMPLED_TABLE_BYTES  # no pair table: the batch functions
    if need > closure.PREPARE_MEMORY_LIMIT and not batch:
        raise InputError(
            f"count: a search over {len(used):,} contacts needs {need / 1e9:.3g} GB for the "
            f"kernel's pair table (at most {closure.PREPARE_MEMORY_LIMIT / 1e9:.3g} GB); give "
            "fewer contacts, or a budget (a sampled search tables only the contacts it uses)"
        )
    keep_every = keep_all
    if keep_all:
        _check_keep_all(considered, p.fingers)
    work = contacts if len(used) == len(contacts) else _subset(contacts, used)
    points, normals = work.points, work.normals
    # The contacts and the parameters are validated carriers: the kernel trusts them.
    table = None
    if not batch:
        table = closure.prepare(points, normals, p.mu, center=ref, torque_scale=rho,
                                validate=False)  # fmt: skip
    tips = None if p.gripper is None else tip_centers(points, normals, p.gripper.radius)

    images = []  # (transforms, tolerance): drop images of better grasps under them
    if p.plane_diversity > 0:
        images.append((np.array([[[1.0, 0, 0], [0, 1.0, 0]]]), p.plane_diversity))
    if p.drop_symmetric and shape is not None:
        turns = symmetries(shape)
        if len(turns):
            spacing = float(np.sum(contacts.ring_length)) / max(len(contacts), 1)
            images.append((turns, spacing))
    if p.rank_by == "pfc" and p.pfc is None:
        raise InputError("rank_by: 'pfc' needs pfc=SAMPLES (--pfc SAMPLES)")
    if p.rank_by in ("tolerance", "pfc") and shape is None:
        raise InputError(f"rank_by: {p.rank_by!r} needs a shape (it runs along the outline)")

    # least friction: a keeper that halves mu (needs the table); a sampled search without
    # one keeps its force-closure sets (at most the budget)
    least = p.rank_by == "min_friction" and not keep_every and not batch
    use_prune = prune and not keep_every and distribution == 0 and p.rank_by != "min_friction"
    every = keep_every or (p.rank_by == "min_friction" and batch)
    want = sys.maxsize if every else _want(p, bool(images) or p.diversity > 0)
    if p.refine:
        want = max(want, REFINE_POOL)
    if workers is None:
        workers = os.cpu_count() or 1 if considered >= PARALLEL_MIN_SETS else 1
    filters = _Filters(p, points, tips)
    deadline = None if time_limit is None else t0 + time_limit
    linf_floor = p.rank_by == "epsilon_linf" and not every and sets is None and not batch
    if linf_floor:
        want = sys.maxsize  # every set whose epsilon reaches the floor below is kept
    while True:
        floor, seeds = 0.0, None
        if linf_floor:
            floor = _linf_floor(table, p, filters, _limit(p, bool(images) or p.diversity > 0))
        elif use_prune and sets is None and considered >= SEED_MIN_SETS:
            light = {"samples": 4000, "rounds": 2} if p.fingers <= 3 else {}
            floor, *seeds = search.seed_threshold(table, p.fingers, want,
                                                  filters.score(table, p.method),
                                                  return_sets=True, **light)  # fmt: skip
        job = search.Job(table=table, m=p.fingers, method=p.method, filters=filters, want=want,
                         prune=use_prune, tally=not use_prune, sample=distribution,
                         seed=p.seed, chunk=chunk, floor=floor, sets=sets, least_friction=least,
                         batch=(points, normals, p.mu, ref, rho) if batch else None)  # fmt: skip
        bar = _progress(progress, considered)
        try:
            out = search.run(job, workers=workers, bar=bar, deadline=deadline)
        finally:
            if bar is not None:
                bar.close()
        fc_idx = out.indices.astype(np.int32, copy=False).reshape(-1, p.fingers)
        fc_eps = out.epsilon
        if out.stopped is not None and seeds:  # the seed's sets are candidates tested too
            fc_idx, fc_eps = _with_seeds(fc_idx, fc_eps, *seeds, len(points))
        if batch:  # table the contacts of the sets kept, and go on with those alone
            keep = np.unique(fc_idx).astype(np.int32)
            fc_idx = np.searchsorted(keep, fc_idx).astype(np.int32)
            work, used = _subset(work, keep), used[keep]
            points, normals = work.points, work.normals
            tips = None if tips is None else tips[keep]
            table = closure.prepare(points, normals, p.mu, center=ref, torque_scale=rho,
                                    validate=False)  # fmt: skip
        if fc_eps is None:  # the sets of least friction: their epsilon, now that they are few
            fc_eps = closure.epsilon_indices(table, fc_idx, verdicts=_known(p.method, len(fc_idx)))
        exhaustive = (not out.dropped and out.counts.pruned == 0) or out.stopped is not None
        try:
            chosen, scored, complete = _choose(shape, p, table, work, fc_idx, fc_eps, images,
                                               None if exhaustive else out)  # fmt: skip
        except _NeedMore:
            if linf_floor:  # the floor did not prove it: keep every set (nothing is dropped)
                linf_floor = False
            else:
                want *= 4
            continue
        break
    counts = out.counts
    stopped = out.stopped
    if stopped == "time_limit":
        stopped = f"time_limit {time_limit:g} s"
    interrupted = out.stopped == "Ctrl-C"
    tested = counts.covered
    separated_out, gripper_out = counts.separated_out, counts.gripper_out
    if stopped is not None:
        considered = tested
    best = fc_idx[chosen]
    # Final margins from what the search computed; only the G winners get what it did not.
    known = _known(p.method, len(best))
    linf = scored.get("epsilon_linf")
    minf = scored.get("min_friction")
    if linf is None:
        best_linf = closure.epsilon_indices(table, best, norm="linf", verdicts=known)
    else:
        best_linf = linf[chosen]
    if minf is None:
        best_minf = closure.min_friction(points[best], normals[best])
    else:
        best_minf = minf[chosen]
    if p.method == "exact":
        verdict = np.ones(len(best), dtype=bool)
    else:
        verdict = closure.force_closure_indices(table, best)
    grasps = Grasps(
        indices=used[best],
        points=points[best],
        normals=normals[best],
        epsilon=fc_eps[chosen],
        epsilon_linf=best_linf,
        min_friction=best_minf,
        force_closure=verdict,
        tip_centers=None if tips is None else tips[best],
        **_region_fields(shape, p, points[best], normals[best]),
        **_pfc_fields(shape, p, points[best]),
    )
    full_minf = minf if minf is not None and complete and keep_all else None
    n_fc = counts.force_closure
    notes = _notes(p, shape, contacts, usable, considered, separated_out, n_fc, generator,
                   dropped, gripper_out)  # fmt: skip
    fc_counted = counts.tested + separated_out + gripper_out == counts.covered
    if not fc_counted:
        notes = (*notes, f"pruned: {counts.pruned:,} of {considered:,} contact sets were "
                 f"skipped untested (their epsilon bound is below the top {p.top}); "
                 f"force_closure counts the {counts.tested:,} tested (prune=False, --no-prune "
                 "tests and scores every set)")  # fmt: skip
    if stopped is not None:
        notes = (f"partial: stopped by {stopped} after {tested:,} of {total_planned:,} contact "
                 f"sets; the grasps are the best of those", *notes)  # fmt: skip
    stats = SearchStats(
        candidates=int(considered),
        total_sets=int(total),
        sampled=bool(sampled),
        separated_out=int(separated_out),
        force_closure=int(n_fc),
        usable_contacts=int(n_use),
        contacts=int(len(contacts)),
        returned=int(len(grasps)),
        seconds=time.perf_counter() - t0,
        notes=notes,
        gripper_out=int(gripper_out),
        partial=stopped is not None,
        tested=int(counts.tested),
        pruned=int(counts.pruned),
        scored=int(counts.scored),
        fc_counted=bool(fc_counted),
        workers=int(out.workers),
    )
    histogram = None
    if out.tally is not None:
        usage = np.zeros(len(contacts), dtype=np.int64)
        usage[used] = out.tally.usage
        histogram = Histogram(edges=out.tally.edges, counts=out.tally.counts, usage=usage,
                              total=out.tally.total)  # fmt: skip
    result = Plan(
        contacts=contacts,
        grasps=grasps,
        params=p,
        stats=stats,
        center=ref,
        torque_scale=float(rho),
        shape=shape,
        fc_indices=readonly(used[fc_idx], np.int32) if keep_all else None,
        fc_epsilon=readonly(fc_eps, float, copy=False) if keep_all else None,
        fc_min_friction=None if full_minf is None else readonly(full_minf, float),
        distribution=_distribution(work, used, out.tally, distribution, p.fingers),
        histogram=histogram,
        refined=_refined(shape, p, work, used, fc_idx, fc_eps, best) if p.refine else None,
        usable=None if mask.all() else mask,
    )
    if interrupted:
        raise SearchInterrupted(result)
    return result


def _refined(shape, p, work, used, fc_idx, fc_eps, best):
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
        rank=rank, start_indices=used[idx], progress=_SHOW.get(),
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


def _regions(shape, p, points, normals, *, symmetric=False):
    """Certified contact regions of grasps ``points (G, m, 2)`` (the plan's conventions).

    With a fingertip hand every interval also stays where its fingertip can touch.
    """
    from planargrasp.gripper import Fingertips, free_arcs
    from planargrasp.robust import contact_regions

    free = None
    if isinstance(p.gripper, Fingertips):
        reach = None
        if p.check_access:
            reach = 0.1 * shape.size if p.approach_length is None else p.approach_length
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
        )  # fmt: skip
        for g, nrm in _phase(zip(points, normals, strict=True), "regions", len(points))
    ]


def _pfc(shape, p, points):
    """Return the probability of closure of grasps ``points (G, m, 2)`` (the plan's model).

    Each grasp draws from its own stream, seeded by the plan's ``seed`` and the grasp's
    contact points, so its value does not depend on which other grasps are evaluated with it
    (the ranking pool and the grasps returned agree).
    """
    import zlib

    from planargrasp.robust import Probability, closure_probability

    parts = [
        closure_probability(shape, g, p.mu, slip=p.slip_sigma, normal=p.normal_sigma,
                            mu_sigma=p.mu_sigma or 0.0, samples=p.pfc, pose=p.pose_sigma,
                            rng=np.random.default_rng([p.seed, zlib.crc32(g.tobytes())]))
        for g in _phase(np.ascontiguousarray(points, dtype=float), "pfc", len(points))
    ]  # fmt: skip
    return Probability(
        value=np.array([float(q.value[0]) for q in parts]),
        low=np.array([float(q.low[0]) for q in parts]),
        high=np.array([float(q.high[0]) for q in parts]),
        samples=np.array([int(q.samples[0]) for q in parts]),
        model=parts[0].model if parts else {},
    )


def _pfc_fields(shape, p, points):
    """``pfc`` and ``pfc_ci`` for the Grasps of a plan with ``pfc=SAMPLES``."""
    if p.pfc is None:
        return {}
    if shape is None:
        raise InputError("pfc: needs a shape (contacts slip along its outline)")
    if not len(points):
        return {"pfc": np.zeros(0), "pfc_ci": np.zeros((0, 2))}
    prob = _pfc(shape, p, points)
    return {"pfc": prob.value, "pfc_ci": np.stack([prob.low, prob.high], -1)}


def _region_fields(shape, p, points, normals):
    """``regions`` and ``tolerance`` for the Grasps of a plan with ``regions=True``."""
    if not p.regions:
        return {}
    if shape is None:
        raise InputError("regions: needs a shape (the regions run along its outline)")
    regs = _regions(shape, p, points, normals)
    m = points.shape[1] if points.ndim == 3 else p.fingers
    return {
        "regions": np.array([np.stack([r.lo, r.hi], -1) for r in regs]).reshape(-1, m, 2),
        "tolerance": np.array([r.radius for r in regs], dtype=float),
    }


def _plan_jaw(shape: Shape, p: PlanParams, t0: float) -> Plan:
    """Plan for a parallel jaw: close the jaws over every placement (:mod:`planargrasp.jaw`).

    The placements whose opening fits are decided by the exact kernel at ``mu``; the top ones
    by the ranking margin (then the smaller opening, the smaller angle and offset) that the
    swept jaws leave clear of the part are returned, each distinct contact geometry once.
    """
    jaw = p.gripper
    ref = shape.centroid if p.center is None else np.asarray(p.center, dtype=float)
    rho = shape.radius if p.torque_scale is None else p.torque_scale
    cand = jaw_candidates(shape, jaw)
    fit = np.flatnonzero(cand.fits)
    pts, nrm = cand.points[fit], cand.normals[fit]
    kw = {"center": ref, "torque_scale": rho}
    fc = _distinct(closure.force_closure, pts, nrm, p.mu, method=p.method)
    ok = fit[fc]
    eps = _distinct(closure.epsilon, cand.points[ok], cand.normals[ok], p.mu, **kw)
    if p.rank_by == "epsilon":
        key = -eps
    elif p.rank_by == "epsilon_linf":
        key = -_distinct(closure.epsilon, cand.points[ok], cand.normals[ok], p.mu, norm="linf",
                         **kw)  # fmt: skip
    else:
        key = _distinct(closure.min_friction, cand.points[ok], cand.normals[ok])
    order = np.lexsort((cand.offset[ok], cand.theta[ok], cand.opening[ok], key))
    size = shape.size
    chosen, seen, blocked = [], set(), 0
    for q in order:
        geom = tuple(np.round(cand.points[ok[q]].ravel() / (1e-9 * size)).astype(np.int64))
        if geom in seen:
            continue
        seen.add(geom)
        i = ok[q]
        if not jaw_sweep_clear(shape, jaw, cand.center[i], cand.theta[i], cand.opening[i]):
            blocked += 1
            continue
        chosen.append(q)
        if len(chosen) == p.top:
            break
    chosen = np.asarray(chosen, dtype=np.int64)
    best = ok[chosen]
    g_pts, g_nrm = cand.points[best], cand.normals[best]
    p_all, _, _, rings, starts, lengths = boundary_edges(shape)
    e = cand.edges[best].reshape(-1)
    flat_pts = g_pts.reshape(-1, 2)
    s_arc = starts[e] + np.hypot(*(flat_pts - p_all[e]).T)
    contacts = Contacts(points=flat_pts, normals=g_nrm.reshape(-1, 2), s=s_arc, ring=rings[e],
                        edge=e, ring_length=lengths)  # fmt: skip
    grasps = Grasps(
        indices=np.arange(4 * len(best)).reshape(-1, 4),
        points=g_pts,
        normals=g_nrm,
        epsilon=eps[chosen],
        epsilon_linf=_distinct(closure.epsilon, g_pts, g_nrm, p.mu, norm="linf", **kw),
        min_friction=_distinct(closure.min_friction, g_pts, g_nrm),
        force_closure=_distinct(closure.force_closure, g_pts, g_nrm, p.mu),
        jaw_center=cand.center[best],
        jaw_theta=cand.theta[best],
        jaw_opening=cand.opening[best],
    )
    notes = [
        f"parallel jaw (max opening {jaw.max_opening:g}, pad width {jaw.pad_width:g}): "
        f"{len(cand.theta):,} placements over {len(np.unique(cand.theta))} closing angles; "
        "the contacts are where the jaws touch (the contact sampling options do not apply)"
    ]
    if not len(fit) and len(cand.opening):
        i = int(np.argmin(cand.opening))
        notes.append(
            f"no jaw opening fits: the narrowest width of the part found is "
            f"{cand.opening[i]:.4g} (closing at {np.degrees(cand.theta[i]):.3g} deg), "
            f"max_opening is {jaw.max_opening:g}"
        )
    elif len(fit) and not len(ok):
        least = _distinct(closure.min_friction, pts, nrm).min(initial=np.inf)
        notes.append(f"no placement that fits is force-closure at mu = {p.mu:g} (the least "
                     f"friction any of them needs is {least:.4g})")  # fmt: skip
    if not len(ok) and (~cand.fits).any():
        wide = np.flatnonzero(~cand.fits)
        fc_wide = wide[_distinct(closure.force_closure, cand.points[wide], cand.normals[wide],
                                 p.mu, method=p.method)]  # fmt: skip
        if fc_wide.size:
            i = fc_wide[np.argmin(cand.opening[fc_wide])]
            notes.append(
                f"the narrowest force-closure placement needs an opening of "
                f"{cand.opening[i]:.4g} (closing at {np.degrees(cand.theta[i]):.3g} deg); "
                f"the jaw opens {jaw.min_opening:g} to {jaw.max_opening:g}"
            )
    if blocked:
        notes.append(f"{blocked} placements dropped: the swept jaws would cut the part")
    stats = SearchStats(
        candidates=int(len(cand.theta)),
        total_sets=int(len(cand.theta)),
        sampled=False,
        separated_out=0,
        force_closure=int(len(ok)),
        usable_contacts=int(len(fit)),
        contacts=int(len(contacts)),
        returned=int(len(grasps)),
        seconds=time.perf_counter() - t0,
        notes=tuple(notes),
    )
    return Plan(
        contacts=contacts,
        grasps=grasps,
        params=p,
        stats=stats,
        center=ref,
        torque_scale=float(rho),
        shape=shape,
    )


def _distinct(fn, points, normals, *args, **kwargs):
    """``fn`` on jaw grasps ``(K, 4, 2)`` with each point contact counted once.

    A jaw that touches at a point has its two contact ends equal; the grasp is the same with
    the copy left out (a repeated wrench changes no hull), and leaving it out spares the exact
    kernel the zero determinants of identical wrenches.
    """
    k = len(points)
    a_pt = (points[:, 0] == points[:, 1]).all(-1) & (normals[:, 0] == normals[:, 1]).all(-1)
    b_pt = (points[:, 2] == points[:, 3]).all(-1) & (normals[:, 2] == normals[:, 3]).all(-1)
    out = None
    for a in (False, True):
        for b in (False, True):
            sel = np.flatnonzero((a_pt == a) & (b_pt == b))
            if not sel.size:
                continue
            cols = [0] + ([] if a else [1]) + [2] + ([] if b else [3])
            got = fn(points[sel][:, cols], normals[sel][:, cols], *args, **kwargs)
            if out is None:
                out = np.empty(k, dtype=np.asarray(got).dtype)
            out[sel] = got
    return np.zeros(k) if out is None else out


#: A sampled search whose contacts' pair table would take more than this decides its sets
#: with the batch functions instead (memory O(chunk), whatever the contact count).
SAMPLED_TABLE_BYTES = 256 * 2**20

#: With ``refine``, the search keeps at least this many of its best sets, to start the
#: refinement from distinct clusters of good grasps too.
REFINE_POOL = 2048

#: Searches of at least this many contact sets run in every core by default.
PARALLEL_MIN_SETS = 2_000_000

#: Searches of at least this many sets start their threshold from a sample (a local search).
SEED_MIN_SETS = 200_000


class _Filters:
    """The plan's per-set filters (``min_separation``, the gripper's spread), picklable."""

    def __init__(self, p, points, tips):
        self.min_separation = p.min_separation
        self.gripper = p.gripper
        self.points = points
        self.tips = tips

    def __call__(self, idx):
        """Return the sets kept and how many each filter removed."""
        sep = grip = 0
        if self.min_separation > 0:
            keep = candidates.separated(self.points, idx, self.min_separation)
            sep = int(len(idx) - keep.sum())
            idx = idx[keep]
        if self.tips is not None:
            keep = spread_ok(self.tips[idx], self.gripper)
            grip = int(len(idx) - keep.sum())
            idx = idx[keep]
        return idx, sep, grip

    def score(self, table, method):
        """``score(idx) -> (force-closure idx, epsilon)`` through these filters (the seed)."""

        def score(idx):
            idx = self(idx)[0]
            idx = idx[closure.force_closure_indices(table, idx, method=method)]
            return idx, closure.epsilon_indices(table, idx, verdicts=_known(method, len(idx)))

        return score


def _limit(p, filtered):
    """How many of the best the ranking orders before its filters (it may ask for more)."""
    base = max(4 * p.top, 40) if p.rank_by in ("tolerance", "pfc") else p.top
    return max(8 * base, 256) if filtered else base


def _want(p, filtered):
    """How many of the best by epsilon the ranking needs exactly (it may ask for more)."""
    limit = _limit(p, filtered)
    if p.rank_by == "epsilon_linf":
        return max(4 * limit, 1024) + 1
    return limit


def _with_seeds(idx, eps, seed_idx, seed_eps, n):
    """Return the sets a stopped search kept and those its seed scored, each once."""
    both = np.concatenate([idx.reshape(-1, seed_idx.shape[1]), seed_idx]).astype(np.int32)
    eps = np.concatenate([eps, seed_eps])
    _, first = np.unique(search.set_keys(both, n), return_index=True)
    first = np.sort(first)
    return both[first], eps[first]


def _linf_floor(table, p, filters, limit):
    """Return an epsilon below which no set can be among the ``limit`` best by epsilon_linf.

    ``epsilon_linf <= m epsilon``: a set with ``epsilon < L / m`` has ``epsilon_linf < L``, and
    the ``limit``-th epsilon_linf ``L`` of the sets a seeded sample and a local search scored
    (real candidates) is at most the final one. A little below ``L / m``, so that the pool's
    proof (``m * rest < `` the ``limit``-th epsilon_linf) holds with its rounding margin.
    """
    _, idx, eps = search.seed_threshold(table, p.fingers, limit, filters.score(table, p.method),
                                        return_sets=True)  # fmt: skip
    if len(idx) < limit:
        return 0.0
    top = idx[np.argsort(-eps, kind="stable")[: max(4 * limit, 1024)]]
    linf = closure.epsilon_indices(table, top, norm="linf", verdicts=_known(p.method, len(top)))
    if len(linf) < limit:
        return 0.0
    kth = float(np.partition(linf, len(linf) - limit)[len(linf) - limit])
    return kth / (p.fingers * (1 + 1e-6))


class _NeedMore(Exception):
    """The sets kept do not prove the ranking: search again keeping more."""


def _check_keep_all(sets, m):
    """Refuse ``keep_all`` when every set being force-closure would not fit in memory."""
    need = sets * (4 * m + 8)
    try:
        avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return
    if need > avail:
        raise InputError(
            f"keep_all: keeping every force-closure set of {sets:,} contact sets could need "
            f"{need / 1e9:.3g} GB ({4 * m + 8} bytes a set) and {avail / 1e9:.3g} GB is "
            "available; leave keep_all off (the top grasps, exact histograms and a sample are "
            "kept in bounded memory)"
        )


def _choose(shape, p, table, work, fc_idx, fc_eps, images, out):
    """Rank the sets kept: positions of the top grasps, margins scored, completeness.

    ``out`` is the search outcome when sets were left out (pruned or dropped), else None;
    raises :class:`_NeedMore` when the sets kept cannot prove the ranking.
    """
    rest = None if out is None else out.threshold
    if p.rank_by in ("tolerance", "pfc"):
        # rank a pool of the best grasps by epsilon by their tolerance or probability
        pool = max(4 * p.top, 40)
        chosen, scored, complete = _rank(p.replace(rank_by="epsilon", top=pool), table, work,
                                         fc_idx, fc_eps, images, rest)  # fmt: skip
        pts = work.points[fc_idx[chosen]]
        if p.rank_by == "tolerance":
            nrms = work.normals[fc_idx[chosen]]
            key = np.array([r.radius for r in _regions(shape, p, pts, nrms, symmetric=True)])
        else:
            key = _pfc(shape, p, pts).value
        sub = ranking.rank_order(fc_idx[chosen], {p.rank_by: key, "epsilon": fc_eps[chosen]},
                                 p.rank_by, limit=p.top)  # fmt: skip
        return chosen[sub], scored, False
    return _rank(p, table, work, fc_idx, fc_eps, images, rest)


def _usable(p, shape, contacts):
    """Which contacts the search may use, and ``{reason: count}`` of those it may not.

    Reasons, applied in this order: ``holes`` (a hole's boundary, with ``holes="exclude"``),
    ``fingertip`` (the fingertip disk would cut the part), ``access`` (the approach: the
    segment, or with a gripper the finger's capsule, would cut the part).
    """
    mask = np.ones(len(contacts), dtype=bool)
    dropped = {}
    if shape is None:
        return mask, dropped
    if p.holes == "exclude":
        outer = set()
        ring = 0
        for poly in shape.parts:
            outer.add(ring)
            ring += 1 + len(poly.interiors)
        keep = np.isin(contacts.ring, sorted(outer))
        dropped["holes"] = int((mask & ~keep).sum())
        mask &= keep
    if p.gripper is not None:
        r = p.gripper.radius
        keep = touchable(shape.geometry, contacts.points, contacts.normals, r, size=shape.size)
        dropped["fingertip"] = int((mask & ~keep).sum())
        mask &= keep
    if p.check_access:
        length = 0.1 * shape.size if p.approach_length is None else p.approach_length
        if p.gripper is None:
            keep = reachable(shape, contacts, length)
        else:
            keep = body_clear(shape.geometry, contacts.points, contacts.normals,
                              p.gripper.radius, length, size=shape.size)  # fmt: skip
        dropped["access"] = int((mask & ~keep).sum())
        mask &= keep
    return mask, dropped


#: Contact sets whose least friction a plan with no grasp computes to say what was missing.
EXPLAIN_SAMPLE = 20_000


def _notes(p, shape, contacts, usable, considered, separated_out, n_fc, generator,
           dropped=None, gripper_out=0):  # fmt: skip
    """Say in words what removed most of the work and, with no grasp, why none was found."""
    notes = []
    n_use = len(usable)
    dropped = dropped or {}
    if shape is not None and contacts.ring is not None:
        rings = 1 + sum(len(q.interiors) for q in shape.parts)
        empty = sorted(set(range(rings)) - set(contacts.ring.tolist()))
        if empty:
            which = "the outer boundary" if 0 in empty else f"{len(empty)} hole(s)"
            notes.append(
                f"no contact on {which} ({len(empty)} of {rings} rings): the corner clearance "
                f"leaves too little of it (corner_clearance, --corner-clearance)"
            )
    n = len(contacts)
    if dropped.get("holes"):
        notes.append(f"holes='exclude' (--exterior-only): {dropped['holes']} of {n} contacts "
                     "lie on holes")  # fmt: skip
    if dropped.get("fingertip"):
        notes.append(
            f"fingertip radius {p.gripper.radius:g} (--finger-radius): {dropped['fingertip']} "
            f"of {n} contacts cannot be touched without the fingertip cutting the part"
        )
    if dropped.get("access"):
        what = "the finger's body" if p.gripper is not None else "the approach"
        notes.append(
            f"check_access (--check-access): {dropped['access']} of {n} contacts cannot be "
            f"reached ({what} would cut the part)"
        )
    if considered and gripper_out > considered / 2:
        notes.append(
            f"the gripper's spacing {p.gripper.spacing:g} and span {p.gripper.max_span:g} "
            f"(--min-spacing, --max-span) removed {gripper_out:,} of {considered:,} contact "
            f"sets ({100 * gripper_out / considered:.0f} %)"
        )
    if considered and separated_out > considered / 2:
        notes.append(
            f"min_separation {p.min_separation:g} (--min-separation) removed "
            f"{separated_out:,} of {considered:,} "
            f"contact sets ({100 * separated_out / considered:.0f} %)"
        )
    if n_fc:
        return tuple(notes)
    if considered and separated_out == considered:
        return tuple(notes)  # said above: no contact set is left to explain
    if p.fingers == 1:
        notes.append("one finger cannot hold a part: force closure needs 2 fingers with friction")
    elif p.mu == 0 and p.fingers < 4:
        notes.append("without friction (mu = 0) force closure needs at least 4 fingers")
    elif n_use < p.fingers:
        notes.append(f"{n_use} usable contacts cannot make a {p.fingers}-finger grasp")
    else:
        total = candidates.count_combinations(n_use, p.fingers)
        k = min(total, EXPLAIN_SAMPLE)
        sets = usable[candidates.sample_combinations(n_use, p.fingers, k, generator)]
        if p.min_separation > 0:
            sets = sets[candidates.separated(contacts.points, sets, p.min_separation)]
        least = closure.min_friction(contacts.points[sets], contacts.normals[sets]).min(
            initial=np.inf
        )
        where = "these contact sets" if k == total else f"{k:,} sampled contact sets"
        if np.isfinite(least):
            notes.append(
                f"the least friction any of {where} needs is mu = {least:.4g} "
                f"(friction angle {np.degrees(np.arctan(least)):.3g} deg); this plan has "
                f"mu = {p.mu:g}"
            )
        else:
            notes.append(f"no friction makes any of {where} force-closure")
    return tuple(notes)


def _positive(value, name, zero=False):
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < (not zero):
        what = "an integer >= 0" if zero else "a positive integer"
        raise InputError(f"{name}: expected {what}, got {value!r}")
    return int(value)


def _rank(p, table, contacts, fc_idx, fc_eps, images=(), rest=None):
    """Positions into ``fc_idx`` of the top grasps, and the margins scored on the way.

    ``rest``: when the search left sets out, every one of them has an epsilon below it
    (None: ``fc_idx`` holds every force-closure set). Raises :class:`_NeedMore` when the sets
    kept cannot prove the top.

    Returns
    -------
    chosen : (G,) int
    scored : dict
        ``{"epsilon_linf": (F,)}`` or ``{"min_friction": (F,)}`` when the ranking computed
        that margin (NaN where it did not need to), else empty.
    complete : bool
        Whether ``scored`` covers every force-closure grasp.
    """
    points, normals = contacts.points, contacts.normals
    # Rank only as deep as needed: the top k, or more while the filters need them.
    filtered = p.diversity > 0 or bool(images)
    limit = max(8 * p.top, 256) if filtered else p.top
    while True:
        if p.rank_by == "min_friction":
            # Score only a pool that provably holds the `limit` grasps of least friction.
            pool = _least_friction_pool(table, fc_idx, limit)
            values = closure.min_friction(points[fc_idx[pool]], normals[fc_idx[pool]])
        elif p.rank_by == "epsilon_linf":
            pool, values = _linf_pool(table, fc_idx, fc_eps, limit, p.method, rest)
        else:
            pool, values = None, None
        if pool is None:
            order = ranking.rank_order(fc_idx, {"epsilon": fc_eps}, "epsilon", limit=limit)
            complete = len(order) == len(fc_idx)
        else:
            sub = ranking.rank_order(fc_idx[pool], {p.rank_by: values}, p.rank_by, limit=limit)
            order = pool[sub]
            complete = len(pool) == len(fc_idx)
        for transforms, tolerance in images:  # near copies in the plane, symmetric images
            order = ranking.drop_images(fc_idx, order, points, transforms, tolerance)
        chosen = ranking.select_diverse(fc_idx, order, contacts, p.top, p.diversity)
        if len(chosen) == p.top:
            break
        if complete:
            if rest is not None:
                raise _NeedMore
            break
        limit *= 4
    if pool is None:
        return chosen, {}, False
    full = np.full(len(fc_idx), np.nan)
    full[pool] = values
    return chosen, {p.rank_by: full}, len(pool) == len(fc_idx)


def _distribution(work, used, tally, size, m):
    """Return the tally's seeded sample with its least friction (None without one)."""
    if size == 0 or tally is None:
        return None
    rows, eps = tally.sampled()
    rows = rows.reshape(-1, m)
    minf = closure.min_friction(work.points[rows], work.normals[rows]) if len(rows) else eps
    return Distribution(indices=used[rows], epsilon=eps, min_friction=minf, total=tally.total)


def _subset(contacts, used):
    """Return the contacts ``used`` (sorted indices) as their own Contacts, bit for bit."""
    pick = {k: None if getattr(contacts, k) is None else getattr(contacts, k)[used]
            for k in ("s", "ring", "edge")}  # fmt: skip
    return Contacts(
        points=contacts.points[used],
        normals=contacts.normals[used],
        ring_length=contacts.ring_length,
        unit_normals=True,
        **pick,
    )


def _known(method, k):
    """Verdicts already decided by the exact test (all True), so epsilon need not redo them."""
    return np.ones(k, dtype=bool) if method == "exact" else None


def _linf_pool(table, fc_idx, fc_eps, want, method, rest=None):
    """Return a pool holding the ``want`` grasps of largest epsilon_linf, and their margins.

    For a force-closure grasp ``epsilon <= epsilon_linf <= m * epsilon``: the Minkowski sum of
    the triangles ``{0, w_i1, w_i2}`` contains the hull of the wrenches and lies inside ``m``
    times it. So once the ``T`` grasps of largest epsilon are scored, no other grasp can beat
    the ``want``-th best epsilon_linf among them if ``m`` times the next epsilon is below it.
    ``rest`` bounds the epsilon of the sets the search left out (see :func:`_rank`): with it,
    the whole pool must beat ``m * rest`` too, else :class:`_NeedMore`.

    Returns
    -------
    pool : (P,) int
        Positions into ``fc_idx``.
    linf : (P,) float
        Their epsilon_linf.
    """
    m = fc_idx.shape[1]
    size = max(4 * want, 1024)
    linf = np.zeros(0)
    while True:
        # The top ``size + 1`` by epsilon; the pool scored so far is a prefix of it.
        pool = ranking.rank_order(fc_idx, {"epsilon": fc_eps}, "epsilon", limit=size + 1)
        last = len(pool) <= size
        nxt = None if last else fc_eps[pool[-1]]
        pool = pool if last else pool[:-1]
        new = pool[len(linf) :]
        linf = np.concatenate(
            [
                linf,
                closure.epsilon_indices(
                    table, fc_idx[new], norm="linf", verdicts=_known(method, len(new))
                ),
            ]
        )
        if last and rest is None:
            return pool, linf
        if last and len(linf) < want:
            raise _NeedMore
        kth = np.partition(linf, len(linf) - want)[len(linf) - want]
        if last:
            if m * rest * (1 + 1e-9) < kth:
                return pool, linf
            raise _NeedMore
        if m * nxt * (1 + 1e-9) < kth:
            return pool, linf
        size *= 4


def _least_friction_pool(table, fc_idx, want):
    """Positions into ``fc_idx`` of a pool that holds its ``want`` grasps of least friction.

    Force closure only grows with mu, so the grasps still force-closure at ``mu' < mu`` are
    exactly those whose least friction is below ``mu'``, and every grasp left out has a larger
    one than every grasp kept. Halve ``mu'`` while at least ``2 * want`` grasps stay (at most
    30 times), testing each trial with the exact kernel (millions of sets per second) instead
    of computing the least friction of all of them (tens of thousands per second).
    """
    pool = np.arange(len(fc_idx))
    trial = table.mu
    for _ in range(30):
        if len(pool) <= 2 * want:
            break
        trial /= 2.0
        half = closure.prepare(
            table.points,
            table.normals,
            trial,
            center=table.center,
            torque_scale=table.torque_scale,
            validate=False,
        )
        ok = closure.force_closure_indices(half, fc_idx[pool])
        if ok.sum() < 2 * want:
            break
        pool = pool[ok]
    return pool


def reachable(shape: Shape, contacts: Contacts, length: float) -> np.ndarray:
    """Tell which contacts a finger can reach from outside along the normal.

    Parameters
    ----------
    shape : Shape
    contacts : Contacts
        ``N`` contacts on the shape's boundary.
    length : float
        Approach length: the finger travels from ``p - length * n`` to ``p``.

    Returns
    -------
    (N,) bool
        True where that segment meets the part only at its end ``p``.

    Notes
    -----
    The segment is tested from ``p - 1e-7 * size * n`` outward, so touching the boundary at
    the contact itself does not count as blocked; any other contact with the part (its
    interior or its boundary: a hole's opposite wall, a concavity's far side) blocks it.
    """
    if not (math.isfinite(length) and length > 0):
        raise InputError(f"approach_length: expected a positive length, got {length!r}")
    eps = 1e-7 * shape.size
    p, n = contacts.points, contacts.normals
    segments = shapely.linestrings(np.stack([p - eps * n, p - length * n], axis=1))
    shapely.prepare(shape.geometry)
    return ~shapely.intersects(shape.geometry, segments)


def _progress(progress, total):
    """Return the search's progress bar (or None).

    Its ETA uses the rate over the whole run (``smoothing=0``), which the chunked search keeps
    steady, rather than the last few updates.
    """
    if progress is False:
        return None
    from tqdm import tqdm

    return tqdm(
        total=total,
        desc="search",
        unit="sets",
        unit_scale=True,
        smoothing=0,
        disable=None if progress is None else not progress,
        leave=False,
    )
