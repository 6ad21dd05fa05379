"""The search run: a :class:`Job` over one process or several, the same result."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planargrasp import candidates, closure
from planargrasp.search._bound import PrunedSearch
from planargrasp.search._keepers import LeastFrictionKeeper, Tally, TopKeeper


@dataclass
class Counts:
    """What a search did to its contact sets (summed over blocks and workers)."""

    covered: int = 0  # sets accounted for: tested, pruned or filtered
    tested: int = 0  # sets decided by the force-closure test
    force_closure: int = 0  # of those, force-closure
    scored: int = 0  # sets whose epsilon was computed
    pruned: int = 0  # sets skipped because their bound is below the threshold
    separated_out: int = 0  # removed by min_separation
    gripper_out: int = 0  # removed by the gripper's spread

    def add(self, other: Counts) -> None:
        for f in self.__dataclass_fields__:
            setattr(self, f, getattr(self, f) + getattr(other, f))


@dataclass
class Job:
    """Everything one search process needs (a worker inherits or unpickles it).

    ``filters(idx) -> (idx', separated_out, gripper_out)`` applies the plan's per-set filters;
    ``method`` is the closure test; ``want`` how many of the best by epsilon must be exact;
    ``prune`` whether bounds may skip sets; ``sample``/``seed`` the tally's sample (a tally
    is kept only when every force-closure set is scored).
    """

    table: object
    m: int
    method: str
    filters: object
    want: int
    prune: bool
    tally: bool
    sample: int
    seed: int
    chunk: int
    floor: float = 0.0
    least_friction: bool = False  # keep the sets of least friction instead of best epsilon
    sets: np.ndarray | None = None  # explicit contact sets (a sampled search)
    batch: tuple | None = None  # (points, normals, mu, center, rho) when there is no table

    def __post_init__(self):
        self._bounds = None

    @property
    def bounds(self) -> PrunedSearch:
        if self._bounds is None:
            self._bounds = PrunedSearch(self.table, self.m)
        return self._bounds

    @property
    def _bound_pays(self) -> bool:
        """Whether the pair-plane tables are worth building.

        A sampled search over many contacts touches few of their pairs: then only the
        kernel's own planes are used.
        """
        if self.sets is None:
            return True
        n = self.contacts
        return len(self.sets) * math.comb(self.m, 2) * 8 >= n * (n - 1) // 2

    @property
    def contacts(self) -> int:
        return self.table.size if self.table is not None else len(self.batch[0])

    @property
    def walks(self) -> bool:
        """Whether the sets come from the pruned walk (``m >= 4``: bounds before the test)."""
        return (self.prune and self.sets is None and self.table is not None and self.m >= 4
                and self.bounds.ok)  # fmt: skip

    def tasks(self) -> list:
        """Return the units of work: first contacts, or slices of the sampled sets."""
        if self.sets is not None:
            return [slice(s, s + self.chunk) for s in range(0, len(self.sets), self.chunk)]
        return list(range(self.contacts - self.m + 1))

    def size(self, task) -> int:
        """Contact sets a task accounts for."""
        if isinstance(task, slice):
            return len(self.sets[task])
        return math.comb(self.contacts - 1 - task, self.m - 1)

    def new_state(self):
        if self.least_friction:
            keeper = LeastFrictionKeeper(self.table, self.want)
        else:
            keeper = TopKeeper(self.want, self.floor)
        top = _eps_top(self.table.unit_wrench if self.table is not None else self._unit())
        tally = Tally(self.contacts, top, self.sample, self.seed)
        return keeper, (tally if self.tally else None), Counts()

    def run(self, task, keeper, tally, counts, shared=None, deadline=None) -> bool:
        """Search one task, updating ``keeper``, ``tally`` and ``counts``.

        Returns False when ``deadline`` (a ``time.perf_counter()`` value) passed between two
        blocks and the task stopped there (``counts.covered`` says how far it got).
        """
        import time

        if shared is not None:
            keeper.threshold = max(keeper.threshold, shared.value)
        if isinstance(task, slice):
            blocks = [np.asarray(self.sets[task], dtype=np.int64)]
        elif self.walks:
            b = self.bounds
            before, tested = b.pruned, counts.tested
            for blk in b.walk(keeper, first=[task], chunk=self.chunk):
                self._decide(blk, keeper, tally, counts, bound=False)
                if shared is not None:
                    keeper.threshold = max(keeper.threshold, shared.value)
                    shared.value = max(shared.value, keeper.threshold)
                if deadline is not None and time.perf_counter() > deadline:
                    counts.pruned += b.pruned - before
                    counts.covered += counts.tested - tested + b.pruned - before
                    return False
            counts.pruned += b.pruned - before
            counts.covered += self.size(task)
            return True
        else:
            blocks = self._first_blocks(task)
        trusted = not isinstance(task, slice)  # enumerated here (a sample's sets: checked)
        for blk in blocks:
            self._decide(blk, keeper, tally, counts, bound=self.prune, trusted=trusted)
            counts.covered += len(blk)
            if shared is not None:
                keeper.threshold = max(keeper.threshold, shared.value)
                shared.value = max(shared.value, keeper.threshold)
            if deadline is not None and time.perf_counter() > deadline:
                return False
        return True

    def prepare(self) -> None:
        """Build the tables the tasks read (a worker then inherits them)."""
        if self.table is None:
            return
        if self.sets is not None and len(self.sets):
            self.sets[0:1]  # a lazy sample builds its unranking table here, once
        if self.walks:
            if self.bounds.bm is None:
                self.bounds._block_tables()
        elif self.sets is None:
            next(self._first_blocks(0), None)
        if self.prune and self.m >= 3:
            closure.plane_tables(self.table, self.m)

    def _first_blocks(self, i):
        """Blocks of the sets whose first contact is ``i``, lexicographic."""
        n, m = self.contacts, self.m
        if math.comb(n, m - 1) > 2_000_000:  # too many tails to table: stream them
            for r in candidates.iter_combinations(n - i - 1, m - 1, chunk=self.chunk):
                yield np.hstack([np.full((len(r), 1), i, np.int64), r + i + 1])
            return
        tails = self.__dict__.get("_tails")
        if tails is None:  # every (m - 1)-subset of the contacts; those after i are a suffix
            tails = self._tails = candidates.all_combinations(n, m - 1).astype(np.int64)
        rest = tails[len(tails) - math.comb(n - i - 1, m - 1) :]
        for s in range(0, len(rest), self.chunk):
            r = rest[s : s + self.chunk]
            yield np.hstack([np.full((len(r), 1), i, np.int64), r])

    def _unit(self):
        """Return the unit primitive wrench rows ``(6, N)`` of the batch contacts."""
        p, n, mu, c, rho = self.batch
        return closure.unit_wrenches(p, n, mu, c, rho)

    def _decide(self, idx, keeper, tally, counts, *, bound, trusted=True):
        """Decide one block of sets; ``trusted``: sorted rows in range (made by this job)."""
        idx, sep, grip = self.filters(idx)
        counts.separated_out += sep
        counts.gripper_out += grip
        counts.tested += len(idx)
        if self.table is None:  # no shared table: the batch functions, set by set
            p, n, mu, c, rho = self.batch
            fc, eps = closure.score_batch(p[idx], n[idx], mu, c, rho, self.method)
            idx, eps = idx[fc], eps[fc]
            counts.force_closure += len(idx)
            counts.scored += len(idx)
            keeper.add(idx, eps)
            if tally is not None:
                tally.add(idx, eps)
            return
        fc = closure.force_closure_indices(
            self.table, idx, method=self.method, validate=not trusted
        )
        idx = idx[fc]
        counts.force_closure += len(idx)
        if bound and self.m >= 3 and keeper.threshold > 0 and self._bound_pays and self.bounds.ok:
            before = self.bounds.pruned
            idx = idx[self.bounds.reaches(idx, keeper.threshold)]
            counts.pruned += self.bounds.pruned - before
        eps = None
        if not self.least_friction or tally is not None:
            known = np.ones(len(idx), dtype=bool) if self.method == "exact" else None
            eps = closure.epsilon_indices(
                self.table, idx, norm="l1", verdicts=known, validate=not trusted
            )
            counts.scored += len(idx)
        keeper.add(idx, eps)
        if tally is not None:
            tally.add(idx, eps)


def _eps_top(u) -> float:
    """Return a bound on every epsilon: the largest unit primitive wrench norm (> 0)."""
    w1 = np.sqrt(u[0] ** 2 + u[1] ** 2 + u[2] ** 2)
    w2 = np.sqrt(u[3] ** 2 + u[4] ** 2 + u[5] ** 2)
    top = float(np.max(np.maximum(w1, w2), initial=0.0))
    return top * (1 + 1e-9) if top > 0 and math.isfinite(top) else 1.0


@dataclass
class Outcome:
    """What :func:`run` returns: the sets kept, the tally and the counts."""

    indices: np.ndarray  # (F, m) the sets kept (every set that can be in the top `want`)
    epsilon: np.ndarray  # (F,)
    dropped: bool  # whether sets with a smaller epsilon were left out
    threshold: float  # every set left out has an epsilon below this
    tally: Tally | None
    counts: Counts
    stopped: str | None  # why the search stopped early, or None
    workers: int


_JOB = {}  # the job of a worker process (set before fork, or by the initialiser)


def _init_worker(job, shared, deadline):
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    _JOB["job"] = job if job is not None else _JOB["job"]
    _JOB["shared"], _JOB["deadline"] = shared, deadline


def _work(task):
    job, shared = _JOB["job"], _JOB["shared"]
    keeper, tally, counts = job.new_state()
    done = job.run(task, keeper, tally, counts, shared, _JOB["deadline"])
    idx, eps = keeper.result()
    return task, idx, eps, keeper.dropped, keeper.bound, tally, counts, done


def run(job: Job, *, workers: int = 1, bar=None, deadline=None) -> Outcome:
    """Run a search job in ``workers`` processes; the result does not depend on ``workers``.

    Parameters
    ----------
    job : Job
    workers : int
        Processes (1: this one).
    bar : tqdm, optional
        Updated with the contact sets accounted for.
    deadline : float, optional
        A ``time.perf_counter()`` value after which no new task starts (the result is then
        the best of the tasks done, ``stopped`` says so).

    Notes
    -----
    The top ``want`` by epsilon is exact whatever the workers and the order (each keeps
    every set at or above a threshold that never exceeds the final ``want``-th epsilon); the
    tally's sums and sample do not depend on them either. Only the work counters
    (``tested``, ``pruned``, ``scored``) depend on how fast the threshold rose.
    """
    import time

    keeper, tally, counts = job.new_state()
    tasks = job.tasks()
    if job.sets is None and job.m >= 3:
        tasks = sorted(tasks, key=job.size, reverse=True)  # big first: even shares
    stopped = None
    done = set()
    if workers <= 1 or len(tasks) < 2:
        try:
            for task in tasks:
                if not job.run(task, keeper, tally, counts, deadline=deadline):
                    stopped = "time_limit"
                    break
                if bar is not None:
                    bar.update(job.size(task))
        except KeyboardInterrupt:
            stopped = "Ctrl-C"
        idx, eps = keeper.result()
        return Outcome(idx, eps, keeper.dropped, keeper.threshold, tally, counts, stopped, 1)
    import multiprocessing as mp

    job.prepare()  # tables every worker reads: built once, before the workers start
    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    ctx = mp.get_context(method)
    shared = ctx.Value("d", job.floor, lock=False)
    if method == "fork":
        _JOB["job"] = job
        init = (None, shared, deadline)
    else:
        init = (job, shared, deadline)
    pool = ctx.Pool(workers, initializer=_init_worker, initargs=init)
    try:
        for task, idx, eps, dropped, thr, t_tally, t_counts, finished in pool.imap_unordered(
            _work, tasks
        ):
            done.add(task if not isinstance(task, slice) else task.start)
            keeper.absorb(idx, eps, dropped, thr)
            if tally is not None:
                tally.merge(t_tally)
            counts.add(t_counts)
            if bar is not None:
                bar.update(job.size(task))
            if not finished or (
                deadline is not None and time.perf_counter() > deadline and len(done) < len(tasks)
            ):
                stopped = "time_limit"
                break
    except KeyboardInterrupt:
        stopped = "Ctrl-C"
    finally:
        pool.terminate()
        pool.join()
        _JOB.clear()
    idx, eps = keeper.result()
    return Outcome(idx, eps, keeper.dropped, keeper.threshold, tally, counts, stopped, workers)
