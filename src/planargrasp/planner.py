"""Compose the stages: shape -> contacts -> candidates -> closure -> ranking -> a Plan.

:func:`plan` runs, in named steps: the parameters (:func:`_params`), the source and its
contacts (:func:`_source`), the contact sets to search (:func:`_space`), the search and the
ranking (:func:`_search`), the final margins and extras of the top grasps (:func:`_grasps`),
the statistics and notes (:func:`_stats`), and one :class:`~planargrasp.results.Plan`
(:func:`_make_plan`). A parallel jaw plans its placements instead
(:func:`planargrasp.grippers.plan_jaw`). The carriers live in :mod:`planargrasp.results`, the
options in :mod:`planargrasp.params`; the stages' extras (regions, probability, refinement)
in :mod:`planargrasp._extras`, the words in :mod:`planargrasp._notes`.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from dataclasses import dataclass

import numpy as np

from planargrasp import _extras, _notes, _task_plan, candidates, closure, ranking, search
from planargrasp._arrays import readonly
from planargrasp._checks import torque_frame
from planargrasp._progress import SHOW, search_bar
from planargrasp.contacts import (
    Contacts,
    corner_contacts,
    join_contacts,
    reachable,
    sample_contacts,
)
from planargrasp.errors import InputError, SearchInterrupted
from planargrasp.grippers import ParallelJaw, plan_jaw, spread_ok, tip_centers
from planargrasp.params import PlanParams, RunOptions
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
    run: RunOptions | None = None,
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
        The seed of ``budget`` sampling (the same as ``seed=``; ``None``: ``params.seed``,
        default 0). A plan records its seed, so a ``numpy.random.Generator`` is refused.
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
    run : RunOptions, optional
        The execution options above as one carrier (then give none of them as keywords).
    **options
        Any field of :class:`~planargrasp.params.PlanParams`: ``fingers``, ``mu``,
        ``count``, ``spacing``, ``top``, ``rank_by``, ``method``, ``min_separation``,
        ``diversity``, ``check_access``, ``approach_length``, ``budget``, ``seed``,
        ``corner_angle``, ``corner_clearance``, ``center``, ``torque_scale``.

    Returns
    -------
    Plan
        With ``run`` recording the execution options.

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
    given = {
        "chunk": chunk,
        "progress": progress,
        "distribution": distribution,
        "time_limit": time_limit,
        "prune": prune,
        "keep_all": keep_all,
        "workers": workers,
    }
    if run is None:
        run = RunOptions(**given)
    elif not isinstance(run, RunOptions):
        raise InputError(f"run: expected a RunOptions, got {type(run).__name__}")
    elif any(given[k] != getattr(RunOptions(), k) for k in given):
        raise InputError("run: give the execution options as run=RunOptions(...) or as "
                         "keywords, not both")  # fmt: skip
    p = _params(params, rng, options)
    token = SHOW.set(run.progress)
    try:
        return _plan(source, p, run)
    finally:
        SHOW.reset(token)


#: A sampled search whose contacts' pair table would take more than this decides its sets
#: with the batch functions instead (memory O(chunk), whatever the contact count).
SAMPLED_TABLE_BYTES = 256 * 2**20


#: Searches of at least this many contact sets run in every core by default.
PARALLEL_MIN_SETS = 2_000_000


#: Searches of at least this many sets start their threshold from a sample (a local search).
SEED_MIN_SETS = 200_000


#: With ``refine``, the search keeps at least this many of its best sets (see
#: :mod:`planargrasp._extras`).
REFINE_POOL = _extras.REFINE_POOL


def _params(params, rng, options) -> PlanParams:
    """Return the one validated PlanParams of a call (``rng`` is the seed, ``options`` fields)."""
    if rng is not None:
        if "seed" in options:
            raise InputError("rng, seed: give one (they are the same option)")
        if isinstance(rng, bool) or not isinstance(rng, int | np.integer):
            raise InputError(
                f"rng: a plan records its seed, so give an integer, got {type(rng).__name__}"
            )
        options = {**options, "seed": int(rng)}
    if params is None:
        return PlanParams.from_options(**options)
    if not isinstance(params, PlanParams):
        raise InputError(f"params: expected a PlanParams, got {type(params).__name__}")
    return params.replace(**options) if options else params


def _plan(source, p: PlanParams, run: RunOptions) -> Plan:
    """Run the steps of :func:`plan` on validated parameters."""
    t0 = time.perf_counter()
    p.refuse_inapplicable()
    shape, contacts = _source(source, p)
    ref, rho = torque_frame(shape, p.center, p.torque_scale, validate=False)
    if p.task is not None:
        _task_plan.task_set(shape, p)  # a part with no unit is refused before the search
    if isinstance(p.gripper, ParallelJaw):
        return _jaw_plan(shape, p, run, ref, rho, t0)
    space = _space(p, shape, contacts, run)
    found = _search(p, shape, space, ref, rho, run, t0)
    cut = found.cut
    try:
        grasps = _grasps(p, shape, found, extras=cut is None)
    except KeyboardInterrupt:  # Ctrl-C in the extras: the search's grasps are known, keep them
        cut = _CUT
        grasps = _grasps(p, shape, found, extras=False)
    stats, histogram = _stats(p, shape, space, found, grasps, run, t0)
    if cut is not None:
        stats = dataclasses.replace(stats, notes=(cut, *stats.notes), partial=True)
    f = found
    full_minf = f.scored.get("min_friction")
    if full_minf is not None and not (f.complete and run.keep_all):
        full_minf = None
    result = _make_plan(
        p, run, shape, contacts, grasps, stats, ref, rho,
        fc_indices=readonly(f.used[f.fc_idx], np.int32) if run.keep_all else None,
        fc_epsilon=readonly(f.fc_eps, float, copy=False) if run.keep_all else None,
        fc_min_friction=None if full_minf is None else readonly(full_minf, float),
        distribution=_distribution(f.work, f.used, f.out.tally, run.distribution, p.fingers),
        histogram=histogram,
        refined=(_extras.refined(shape, p, f.work, f.used, f.fc_idx, f.fc_eps, f.best)
                 if p.refine else None),
        usable=None if space.mask.all() else space.mask,
    )  # fmt: skip
    if f.out.stopped == "Ctrl-C" or cut is not None:
        raise SearchInterrupted(result)
    return result


#: The note of a plan whose extras were cut short by Ctrl-C (the search itself had finished).
_CUT = (
    "partial: interrupted after the search, while computing the regions, probabilities of "
    "closure or task answers: the grasps are the search's, ranked by epsilon, without them"
)


def _source(source, p: PlanParams):
    """Return ``(shape or None, contacts or None)``: the part, and the contacts to search.

    A parallel jaw's contacts are where its pads touch (None here); fingertips can also roll
    onto convex corners.
    """
    if isinstance(source, Contacts):
        if len(source) < p.fingers:
            raise InputError(
                f"source: {len(source)} contacts cannot make a {p.fingers}-finger grasp"
            )
        for needs, what in (
            (p.check_access, "check_access: needs a shape, but source is a Contacts"),
            (p.gripper is not None,
             "gripper: needs a shape (its fingertips are tested against it)"),
            (p.holes != "include", "holes: needs a shape, but source is a Contacts"),
            (p.distinct and (source.edge is None or source.ring is None),
             "distinct: needs the contacts' edges (Contacts with ring and edge, as "
             "sample_contacts gives them)"),
        ):  # fmt: skip
            if needs:
                raise InputError(what)
        return None, source
    shape = source if isinstance(source, Shape) else load(source)
    require_single_part(shape)
    if isinstance(p.gripper, ParallelJaw):
        return shape, None
    contacts = sample_contacts(shape, count=p.count, spacing=p.spacing,
                               corner_angle=p.corner_angle,
                               corner_clearance=p.corner_clearance)  # fmt: skip
    if p.gripper is not None:  # rolling fingertips can also touch convex corners
        contacts = join_contacts(contacts, corner_contacts(shape, corner_angle=p.corner_angle))
    return shape, contacts


@dataclass(frozen=True, eq=False)
class _Space:
    """The contact sets a search goes over (see :func:`_space`)."""

    contacts: Contacts  # the plan's contacts
    mask: np.ndarray  # (N,) bool: the usable contacts
    dropped: dict  # {reason: count} of the others
    usable: np.ndarray  # (U,) int32 indices of the usable contacts
    total: int  # C(U, m)
    sampled: bool  # a budget below the total: a sample of sets
    considered: int  # sets the search goes over
    sets: object  # None (every set), the sampled sets, or their ranks
    used: np.ndarray  # the contacts the search tables (sorted indices)
    batch: bool  # no pair table: the batch functions decide the sets
    generator: np.random.Generator  # the seeded source of the sampling


def _space(p: PlanParams, shape, contacts: Contacts, run: RunOptions) -> _Space:
    """Choose the contacts and the contact sets to search; refuse what memory cannot hold."""
    mask, dropped = _notes.usable_contacts(p, shape, contacts)
    usable = np.flatnonzero(mask).astype(np.int32)  # int32 keeps F x m index lists small
    n_use = len(usable)
    total = candidates.count_combinations(n_use, p.fingers)
    sampled = p.budget is not None and total > p.budget
    generator = np.random.default_rng(p.seed)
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
        sets, considered = compact[sets], p.budget
    else:
        sets, used, considered = None, usable, total
    need = closure.prepare_bytes(len(used))
    batch = sampled and need > SAMPLED_TABLE_BYTES  # no pair table: the batch functions
    if need > closure.PREPARE_MEMORY_LIMIT and not batch:
        raise InputError(
            f"count: a search over {len(used):,} contacts needs {need / 1e9:.3g} GB for the "
            f"kernel's pair table (at most {closure.PREPARE_MEMORY_LIMIT / 1e9:.3g} GB); give "
            "fewer contacts, or a budget (a sampled search tables only the contacts it uses)"
        )
    if run.keep_all:
        _check_keep_all(considered, p.fingers)
    return _Space(contacts, mask, dropped, usable, int(total), bool(sampled), int(considered),
                  sets, used, bool(batch), generator)  # fmt: skip


@dataclass(frozen=True, eq=False)
class _Found:
    """What the search and the ranking found (see :func:`_search`)."""

    out: search.Outcome  # the search's outcome (counts, tally, stop reason)
    fc_idx: np.ndarray  # (F, m) the force-closure sets kept, into ``work``
    fc_eps: np.ndarray  # (F,) their epsilon
    chosen: np.ndarray  # (G,) positions into fc_idx of the top grasps
    scored: dict  # margins the ranking computed over fc_idx
    complete: bool  # whether ``scored`` covers every force-closure set
    table: closure.ContactTable | None  # the kernel's table of ``work``
    work: Contacts  # the contacts the sets index
    used: np.ndarray  # indices of ``work`` into the plan's contacts
    tips: np.ndarray | None  # fingertip centres of ``work``
    cut: str | None = None  # a note when Ctrl-C cut the ranking's extras (ranked by epsilon)

    @property
    def best(self) -> np.ndarray:
        """The top sets ``(G, m)``, into ``work``."""
        return self.fc_idx[self.chosen]


def _search(p, shape, space: _Space, ref, rho, run: RunOptions, t0: float) -> _Found:
    """Search the contact sets and rank what the search kept, keeping more until it proves it."""
    work = _contacts_of(space)
    points, normals = work.points, work.normals
    # The contacts and the parameters are validated carriers: the kernel trusts them.
    table = None if space.batch else closure.prepare(
        points, normals, p.mu, center=ref, torque_scale=rho, validate=False)  # fmt: skip
    tips = None if p.gripper is None else tip_centers(points, normals, p.gripper.radius)
    images = _images(p, shape, work)
    if p.rank_by == "pfc" and p.pfc is None:
        raise InputError("rank_by: 'pfc' needs pfc=SAMPLES (--pfc SAMPLES)")
    if p.rank_by in ("tolerance", "pfc") and shape is None:
        raise InputError(f"rank_by: {p.rank_by!r} needs a shape (it runs along the outline)")
    # least friction: a keeper that halves mu (needs the table); a sampled search without
    # one keeps its force-closure sets (at most the budget)
    least = p.rank_by == "min_friction" and not run.keep_all and not space.batch
    use_prune = (run.prune and not run.keep_all and run.distribution == 0
                 and p.rank_by != "min_friction")  # fmt: skip
    every = (
        run.keep_all
        or (p.rank_by == "min_friction" and space.batch)
        or p.rank_by == "task"
        or p.holds
    )  # a task scores every force-closure set
    use_prune = use_prune and not every
    filtered = bool(images) or p.diversity > 0 or p.distinct
    want = sys.maxsize if every else ranking.want_for(p, filtered)
    if p.refine:
        want = max(want, REFINE_POOL)
    workers = run.workers
    if workers is None:
        workers = os.cpu_count() or 1 if space.considered >= PARALLEL_MIN_SETS else 1
    filters = _Filters(p, points, tips)
    deadline = None if run.time_limit is None else t0 + run.time_limit
    linf_floor = (p.rank_by == "epsilon_linf" and not every and space.sets is None
                  and not space.batch)  # fmt: skip
    if linf_floor:
        want = sys.maxsize  # every set whose epsilon reaches the floor below is kept
    used = space.used
    while True:
        floor, seeds = 0.0, None
        if linf_floor:
            floor = _linf_floor(table, p, filters, ranking.limit_for(p, filtered))
        elif use_prune and space.sets is None and space.considered >= SEED_MIN_SETS:
            light = {"samples": 4000, "rounds": 2} if p.fingers <= 3 else {}
            floor, *seeds = search.seed_threshold(table, p.fingers, want,
                                                  filters.score(table, p.method),
                                                  return_sets=True, **light)  # fmt: skip
        job = search.Job(
            table=table, m=p.fingers, method=p.method, filters=filters, want=want,
            prune=use_prune, tally=not use_prune, sample=run.distribution, seed=p.seed,
            chunk=run.chunk, floor=floor, sets=space.sets, least_friction=least,
            batch=(points, normals, p.mu, ref, rho) if space.batch else None,
        )  # fmt: skip
        bar = search_bar(run.progress, space.considered)
        try:
            out = search.run(job, workers=workers, bar=bar, deadline=deadline)
        finally:
            if bar is not None:
                bar.close()
        fc_idx = out.indices.astype(np.int32, copy=False).reshape(-1, p.fingers)
        fc_eps = out.epsilon
        if out.stopped is not None and seeds:  # the seed's sets are candidates tested too
            fc_idx, fc_eps = _with_seeds(fc_idx, fc_eps, *seeds, len(points))
        if space.batch:  # table the contacts of the sets kept, and go on with those alone
            keep = np.unique(fc_idx).astype(np.int32)
            fc_idx = np.searchsorted(keep, fc_idx).astype(np.int32)
            work, used = _subset(work, keep), used[keep]
            points, normals = work.points, work.normals
            tips = None if tips is None else tips[keep]
            table = closure.prepare(points, normals, p.mu, center=ref, torque_scale=rho,
                                    validate=False)  # fmt: skip
        if fc_eps is None:  # the sets of least friction: their epsilon, now that they are few
            fc_eps = closure.epsilon_indices(
                table, fc_idx, verdicts=ranking.known_verdicts(p.method, len(fc_idx))
            )
        exhaustive = (not out.dropped and out.counts.pruned == 0) or out.stopped is not None
        if p.rank_by == "task" and not space.batch and space.sets is None and not run.keep_all:
            # a set that is not force-closure may hold the task: rank those too
            extra = _task_plan.other_sets(work, fc_idx.reshape(-1, p.fingers), filters)
            fc_idx = np.concatenate([fc_idx.reshape(-1, p.fingers), extra]).astype(np.int32)
            fc_eps = np.concatenate([fc_eps, np.zeros(len(extra))])
        cut = None
        try:
            try:
                chosen, scored, complete = _extras.choose(
                    shape, p, table, work, fc_idx, fc_eps, images, None if exhaustive else out
                )
            except KeyboardInterrupt:  # in a pool's tolerance or PFC: what epsilon ranks
                if p.rank_by not in ("tolerance", "pfc"):
                    raise
                cut = _CUT
                chosen, scored, complete = ranking.rank(
                    p.replace(rank_by="epsilon"), table, work, fc_idx, fc_eps, images,
                    None if exhaustive else out.threshold)  # fmt: skip
        except ranking.NeedMore:
            if linf_floor:  # the floor did not prove it: keep every set (nothing is dropped)
                linf_floor = False
            else:
                want *= 4
            continue
        return _Found(out, fc_idx, fc_eps, chosen, scored, complete, table, work, used, tips,
                      cut)  # fmt: skip


def _contacts_of(space: _Space) -> Contacts:
    """Return the contacts the search tables (all of them, or those a sample uses)."""
    contacts = space.contacts
    return contacts if len(space.used) == len(contacts) else _subset(contacts, space.used)


def _images(p, shape, work):
    """Return ``[(transforms, tolerance)]``: images of better grasps to drop."""
    images = []
    if p.plane_diversity > 0:
        images.append((np.array([[[1.0, 0, 0], [0, 1.0, 0]]]), p.plane_diversity))
    if p.drop_symmetric and shape is not None:
        turns = symmetries(shape)
        if len(turns):
            spacing = float(np.sum(work.ring_length)) / max(len(work), 1)
            images.append((turns, spacing))
    return images


def _grasps(p, shape, f: _Found, extras: bool = True) -> Grasps:
    """Return the top grasps with their final margins (the search's, and the rest for G).

    ``extras=False`` leaves out the regions, probabilities of closure and task answers.
    """
    best = f.best
    points, normals = f.work.points, f.work.normals
    # ranked by a task, the grasps may include sets that are not force-closure
    known = None if p.rank_by == "task" else ranking.known_verdicts(p.method, len(best))
    linf = f.scored.get("epsilon_linf")
    minf = f.scored.get("min_friction")
    if linf is None:
        best_linf = closure.epsilon_indices(f.table, best, norm="linf", verdicts=known)
    else:
        best_linf = linf[f.chosen]
    if minf is None:
        best_minf = closure.min_friction(points[best], normals[best])
    else:
        best_minf = minf[f.chosen]
    if p.method == "exact" and p.rank_by != "task":
        verdict = np.ones(len(best), dtype=bool)
    else:
        verdict = closure.force_closure_indices(f.table, best)
    return Grasps(
        indices=f.used[best],
        points=points[best],
        normals=normals[best],
        epsilon=f.fc_eps[f.chosen],
        epsilon_linf=best_linf,
        min_friction=best_minf,
        force_closure=verdict,
        tip_centers=None if f.tips is None else f.tips[best],
        **(_extras.region_fields(shape, p, points[best], normals[best]) if extras else {}),
        **(_extras.pfc_fields(shape, p, points[best]) if extras else {}),
        **(_task_plan.task_fields(shape, p, points[best], normals[best]) if extras else {}),
    )


def _stats(p, shape, space: _Space, f: _Found, grasps: Grasps, run: RunOptions, t0: float):
    """Return ``(SearchStats, Histogram or None)``: the counts, and the notes in words."""
    counts, out = f.out.counts, f.out
    stopped = out.stopped
    if stopped == "time_limit":
        stopped = f"time_limit {run.time_limit:g} s"
    considered = counts.covered if stopped is not None else space.considered
    contacts = space.contacts
    notes = _notes.explain(p, shape, contacts, space.usable, considered, counts.separated_out,
                           counts.force_closure, space.generator, space.dropped,
                           counts.gripper_out)  # fmt: skip
    fc_counted = counts.tested + counts.separated_out + counts.gripper_out == counts.covered
    if not fc_counted:
        notes = (*notes, f"pruned: {counts.pruned:,} of {considered:,} contact sets were "
                 f"skipped untested (their epsilon bound is below the top {p.top}); "
                 f"force_closure counts the {counts.tested:,} tested (prune=False, --no-prune "
                 "tests and scores every set)")  # fmt: skip
    if "task_note" in f.scored:  # the task ranking says how far it proved the order
        notes = (*notes, f.scored["task_note"])
    if "pfc_note" in f.scored:  # every grasp scored had the same PFC: ranked by epsilon
        notes = (*notes, f.scored["pfc_note"])
    if stopped is not None:
        notes = (f"partial: stopped by {stopped} after {counts.covered:,} of "
                 f"{space.considered:,} contact sets; the grasps are the best of those",
                 *notes)  # fmt: skip
    stats = SearchStats(
        candidates=int(considered),
        total_sets=int(space.total),
        sampled=space.sampled,
        separated_out=int(counts.separated_out),
        force_closure=int(counts.force_closure),
        usable_contacts=int(len(space.usable)),
        contacts=int(len(contacts)),
        returned=int(len(grasps)),
        seconds=time.perf_counter() - t0,
        notes=notes,
        gripper_out=int(counts.gripper_out),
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
        usage[f.used] = out.tally.usage
        histogram = Histogram(edges=out.tally.edges, counts=out.tally.counts, usage=usage,
                              total=out.tally.total)  # fmt: skip
    return stats, histogram


def _make_plan(p, run, shape, contacts, grasps, stats, ref, rho, **extra) -> Plan:
    """Build the one Plan of a search (both the contact-set search and the jaw planner)."""
    return Plan(contacts=contacts, grasps=grasps, params=p, stats=stats, center=ref,
                torque_scale=float(rho), shape=shape, run=run, **extra)  # fmt: skip


def _jaw_plan(shape, p, run, ref, rho, t0) -> Plan:
    """Plan a parallel jaw's placements (:func:`planargrasp.grippers.plan_jaw`)."""
    memo = _extras.JawExtras(shape, p)
    score = {"tolerance": memo.tolerance, "pfc": memo.pfc}.get(p.rank_by)
    if p.rank_by == "task" or p.holds:
        score = _task_plan.jaw_score(shape, p)
    j = plan_jaw(shape, p, ref, rho, score=score, ceiling=1.0 if p.rank_by == "pfc" else None)
    grasps = Grasps(
        indices=np.arange(4 * len(j.points)).reshape(-1, 4),
        points=j.points,
        normals=j.normals,
        epsilon=j.epsilon,
        epsilon_linf=j.epsilon_linf,
        min_friction=j.min_friction,
        force_closure=j.force_closure,
        jaw_center=j.center,
        jaw_theta=j.theta,
        jaw_opening=j.opening,
        **_task_plan.task_fields(shape, p, j.points, j.normals),
        **memo.fields(j.center, j.theta),
    )
    stats = SearchStats(
        candidates=j.placements,
        total_sets=j.placements,
        sampled=False,
        separated_out=0,
        force_closure=j.force_closure_count,
        usable_contacts=j.fitting,
        contacts=int(len(j.contacts)),
        returned=int(len(grasps)),
        seconds=time.perf_counter() - t0,
        notes=j.notes + _task_plan.jaw_note(p) + memo.notes(),
    )
    return _make_plan(p, run, shape, j.contacts, grasps, stats, ref, rho)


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
            known = ranking.known_verdicts(method, len(idx))
            return idx, closure.epsilon_indices(table, idx, verdicts=known)

        return score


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
    known = ranking.known_verdicts(p.method, len(top))
    linf = closure.epsilon_indices(table, top, norm="linf", verdicts=known)
    if len(linf) < limit:
        return 0.0
    kth = float(np.partition(linf, len(linf) - limit)[len(linf) - limit])
    return kth / (p.fingers * (1 + 1e-6))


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
