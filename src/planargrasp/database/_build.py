"""Building a grasp database: the parameter grid, the work done in workers, the executors.

Workers (a process pool, a Dask cluster, or this process) plan one (part, parameter set) each
and return its plan record as data; only the driver writes (:mod:`._store`).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import time
import warnings
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
import shapely

from planargrasp import _records, planner
from planargrasp._checks import integer
from planargrasp.database import _alias, _packed, _store
from planargrasp.errors import DatabaseError, InputError, PlanarGraspWarning
from planargrasp.params import PlanParams
from planargrasp.shape import Shape


@dataclass(frozen=True)
class BuildSummary:
    """What a :meth:`GraspDatabase.build` did.

    Parameters
    ----------
    parts : int
        Sources given (files or shapes), printed as ``inputs``: a sheet of several parts is one.
    parameter_sets : int
        Parameter sets in the grid (fingers x mu).
    computed : int
        (part, parameter set) results planned and stored by this run.
    skipped : int
        Results already in the database (from an earlier run, or another builder that stored
        them first), or with ``shards`` in the shard folder, not stored again.
    grasps_stored : int
        Grasp rows this run wrote.
    load_failures : int
        Sources that failed to load (this run).
    plan_failures : int
        Requested (part, parameter set) results recorded as failed (this run or earlier).
    lost : int
        Tasks whose worker died before returning (not recorded; a new run retries them).
    seconds : float
        Wall-clock time of the build.
    write_seconds : float
        Time the driver spent writing the database.
    distinct : int, default 0
        Distinct parts among the sources (by content).
    aliases : int, default 0
        Of those, the aliases: copies of another part moved, turned (or, with
        ``mirror_equal``, mirrored), whose grasps are that part's mapped, not planned.
    shards : int or None, default None
        Shard files this run wrote (a build with ``shards``: its results are in them, not
        in the database, until ``merge``); None for a build into the database.
    """

    parts: int
    parameter_sets: int
    computed: int
    skipped: int
    grasps_stored: int
    load_failures: int
    plan_failures: int
    lost: int
    seconds: float
    write_seconds: float
    distinct: int = 0
    aliases: int = 0
    shards: int | None = None

    @property
    def planned_parts(self) -> int:
        """int : distinct parts planned (not aliases)."""
        return self.distinct - self.aliases

    @property
    def failures(self) -> int:
        """int : load failures + plan failures + lost tasks."""
        return self.load_failures + self.plan_failures + self.lost

    def __str__(self) -> str:
        lost = f", {self.lost} lost (run again)" if self.lost else ""
        shards = "" if self.shards is None else f", shards written {self.shards}"
        return (
            f"inputs {self.parts}, parameter sets {self.parameter_sets}, "
            f"planned {self.planned_parts} of {self.distinct} ({self.aliases} aliases), "
            f"results {self.computed} new + {self.skipped} already stored, "
            f"grasps stored {self.grasps_stored}, failures {self.failures} "
            f"({self.load_failures} load, {self.plan_failures} plan{lost}){shards}, "
            f"time {self.seconds:.2f} s (writing {self.write_seconds:.2f} s)"
        )


# --------------------------------------------------------------------------------------------
# The parameter grid
# --------------------------------------------------------------------------------------------


def grid_values(values, name: str) -> list:
    """Return the distinct values of a grid axis (``fingers`` or ``mu``), in the order given.

    The values are checked by :class:`PlanParams`, one parameter set each.
    """
    if isinstance(values, int | float | np.integer | np.floating):
        values = [values]
    try:
        values = list(values)
    except TypeError:
        raise InputError(f"{name}: expected a value or a sequence of values") from None
    if not values:
        raise InputError(f"{name}: expected at least one value")
    return list(dict.fromkeys(values))


def database_params(params: PlanParams | None, options: dict[str, Any]) -> PlanParams:
    """Return the parameters of a database build or query: ``params`` changed by ``options``.

    Refuses the per-part options (the torque reference is each part's own).
    """
    per_part = set(PlanParams.__dataclass_fields__) - set(PlanParams.database_fields())
    given = set(options) & per_part
    if params is not None:
        given |= {name for name in per_part if getattr(params, name) is not None}
    if given:
        raise InputError(
            f"{', '.join(sorted(given))}: not a database parameter "
            "(the torque reference is each part's own)"
        )
    base = PlanParams() if params is None else params
    return base.replace(**options) if options else base


def paramset_grid(params: PlanParams, fingers, mu) -> list[PlanParams]:
    """One PlanParams per (fingers, mu) of the grid (each validated)."""
    return [
        params.replace(fingers=f, mu=m)
        for f in grid_values(fingers, "fingers")
        for m in grid_values(mu, "mu")
    ]


# --------------------------------------------------------------------------------------------
# The work done in workers (importable, picklable, no database access)
# --------------------------------------------------------------------------------------------


def plan_task(task: dict) -> dict:
    """Plan one (part, parameter set); return its result row, packed (runs in a worker).

    The row holds what the index stores (:func:`._store.store_result`) and what a shard
    writes: ``ok``, the counts, and the contact set and grasps packed against the parameter
    set's stored JSON in the task (:func:`._packed.pack_plan`), so that the driver, the one
    writer, only writes. Any exception is returned as data (``ok=False``, ``error``,
    ``message``) so that one bad part never stops a build.
    """
    out = {"part_id": task["part_id"], "paramset_id": task["paramset_id"]}
    try:
        shape = Shape(
            geometry=shapely.from_wkb(task["outline"]),
            name=task["name"],
            source=task["source"],
            units=task["units"],
            mm_per_unit=task["mm_per_unit"],
            loader=MappingProxyType(json.loads(task.get("loader") or "{}")),
        )
        params = PlanParams.from_json(task["params"])
        result = planner.plan(shape, params, chunk=task["chunk"])
        record = _records.plan_record(result, shape=False)  # the shape is stored with its part
        digest, contacts, data = _packed.pack_plan(record, task["stored_params"],
                                                   task["conventions"])  # fmt: skip
    except Exception as exc:  # noqa: BLE001 - a failed part is a recorded outcome
        out.update(ok=False, error=type(exc).__name__, message=str(exc) or repr(exc))
        return out
    stats = record["stats"]
    out.update(ok=True, n_grasps=len(record["grasps"]), candidates=stats["candidates"],
               force_closure=stats["force_closure"], seconds=stats["seconds"],
               contacts_digest=digest, contacts=contacts, data=data)  # fmt: skip
    return out


def load_task(task: dict) -> dict:
    """Load one file for a build (runs in a worker); see :func:`._store.load_part`."""
    return _store.load_part(task["source"], task["load_options"])


# --------------------------------------------------------------------------------------------
# Executors: serial, process pool, Dask
# --------------------------------------------------------------------------------------------


class WorkerDied(Exception):
    """A worker process died running one task alone (a crash below Python: a segfault...).

    Returned, not raised, by the pool runner: the task is recorded as failed and the build
    goes on.
    """


def _run_serial(tasks: Sequence[dict], fn) -> Iterator[tuple[dict, dict | BaseException]]:
    for task in tasks:
        yield task, fn(task)


def _context():
    method = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    return multiprocessing.get_context(method)


def _run_pool(tasks: Sequence[dict], workers: int, fn) -> Iterator[tuple[dict, object]]:
    """Run ``fn`` on every task in a process pool, at most ``workers`` in flight.

    When a worker dies (the pool breaks), the tasks that were in flight are run again, each
    alone in a fresh process: the one that crashes again gets a :class:`WorkerDied` as its
    result, the others their results, and the rest of the tasks go on in a new pool.
    """
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    todo = list(reversed(tasks))
    while todo:
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=_context())
        inflight: dict = {}
        suspects: list = []
        try:
            while (todo or inflight) and not suspects:
                while todo and len(inflight) < workers:
                    task = todo.pop()
                    inflight[pool.submit(fn, task)] = task
                done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                for future in done:
                    task = inflight.pop(future)
                    try:
                        result = future.result()
                    except BrokenProcessPool:
                        suspects.append(task)
                        continue
                    except Exception as exc:  # noqa: BLE001 - reported as the task's outcome
                        result = exc
                    yield task, result
            suspects += list(inflight.values())
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        for task in suspects:
            yield task, _alone(fn, task)


def _alone(fn, task):
    """Run one task in its own process; a death of that process is the task's WorkerDied."""
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    with ProcessPoolExecutor(max_workers=1, mp_context=_context()) as pool:
        try:
            return pool.submit(fn, task).result()
        except BrokenProcessPool:
            return WorkerDied(
                "the worker process died (a crash below Python, such as a segmentation fault)"
            )
        except Exception as exc:  # noqa: BLE001 - reported as the task's outcome
            return exc


_CONNECT_TIMEOUT = "15s"  # how long to wait for a Dask scheduler


def _run_dask(tasks: Sequence[dict], scheduler, fn) -> Iterator[tuple[dict, object]]:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise DatabaseError(
            "--scheduler needs Dask distributed: pip install 'planargrasp[dist]' "
            "(or 'dask[distributed]')"
        ) from None
    own = not isinstance(scheduler, Client)
    if own:
        try:
            client = Client(scheduler, timeout=_CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise DatabaseError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    else:
        client = scheduler
    try:
        futures = [client.submit(fn, t, pure=False) for t in tasks]
        by_key = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        for future in as_completed(futures, loop=client.loop):
            task = by_key[future.key]
            try:
                yield task, future.result()
            except Exception as exc:  # noqa: BLE001 - a lost worker: report the task as lost
                # A task that killed its workers again and again (Dask gave up) is a failure.
                yield task, WorkerDied(str(exc)) if type(exc).__name__ == "KilledWorker" else exc
            future.release()
    finally:
        if own:
            client.close()


def _default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


# --------------------------------------------------------------------------------------------
# The build
# --------------------------------------------------------------------------------------------


def build(
    con,
    sources: Iterable,
    paramsets: Sequence[PlanParams],
    *,
    workers: int | None,
    scheduler,
    progress: bool | None,
    retry_failed: bool,
    load_options: dict,
    chunk: int,
    aliases: bool = True,
    mirror_equal: bool = False,
    shards=None,
) -> BuildSummary:
    """Plan every (part, parameter set) not stored yet and store it (``GraspDatabase.build``).

    With ``shards`` (a :class:`._shards.ShardFolder`) the results go into its shard files
    instead, and what it holds already is not planned again.
    """
    t0 = time.perf_counter()
    runner = _runner(workers, scheduler, progress)
    sources = list(sources)
    tw = time.perf_counter()
    paramset_ids = _store.register_paramsets(con, paramsets)
    write_seconds = time.perf_counter() - tw
    parts, load_failed, seconds = _load_sources(con, sources, load_options, runner,
                                                aliases, mirror_equal)  # fmt: skip
    write_seconds += seconds
    # What is still missing (a part may appear under several sources, an alias's plans are
    # its planned part's: plan each once).
    part_ids = sorted({pid for pid in parts if pid is not None})
    planner = _planners(con, part_ids, paramsets)
    tasks, failed_before, skipped = _missing(con, planner, paramsets, paramset_ids,
                                             retry_failed, chunk)  # fmt: skip
    if shards is not None:
        tasks, (failed_in, skipped_in) = shards.pending(con, part_ids, load_failed, tasks,
                                                        retry_failed)  # fmt: skip
        failed_before, skipped = failed_before + failed_in, skipped + skipped_in
    n_alias = con.execute(
        f"SELECT count(*) FROM parts WHERE alias_of IS NOT NULL AND part_id IN "
        f"({','.join(map(str, part_ids)) or 'NULL'})"
    ).fetchone()[0]

    remaining = {q: 0 for m in planner.values() for q in m.values()}
    for task in tasks:
        remaining[task["part_id"]] += 1
    bar = _bar(progress, len(parts))
    # Sources with nothing to do (failed to load, or complete) count as done at once.
    need: list[set] = []  # per source: the planned parts it still waits for
    waiting: dict[int, list[int]] = {}  # planned part id -> sources waiting for it
    for k, pid in enumerate(parts):
        need.append(set() if pid is None else {q for q in planner[pid].values() if remaining[q]})
        for q in need[-1]:
            waiting.setdefault(q, []).append(k)
        if not need[-1]:
            bar.update(1)

    running = runner(tasks, plan_task) if shards is None else shards.run(tasks, runner)
    computed = grasps_stored = plan_failures = lost = 0
    try:
        for task, result in running:
            pid = task["part_id"]
            if isinstance(result, WorkerDied):  # it crashed alone: a failure, not a loss
                result = {"part_id": pid, "paramset_id": task["paramset_id"], "ok": False,
                          "error": "WorkerDied", "message": str(result)}  # fmt: skip
            if isinstance(result, BaseException):
                lost += 1
            else:
                tw = time.perf_counter()  # a shard is written by its worker
                stored = shards is not None or _store.store_result(con, result, retry_failed)
                write_seconds += time.perf_counter() - tw
                if not result["ok"]:
                    plan_failures += 1
                if stored:
                    computed += 1
                    grasps_stored += _grasps(result)
                elif result["ok"]:
                    skipped += 1
            remaining[pid] -= 1
            if remaining[pid] == 0:
                for k in waiting.pop(pid, ()):
                    need[k].discard(pid)
                    bar.update(not need[k])
                bar.set_postfix(failures=len(load_failed) + plan_failures + lost)
    finally:
        close = getattr(running, "close", None)
        if close is not None:
            close()
        bar.close()
    return BuildSummary(
        parts=len(sources),
        parameter_sets=len(paramsets),
        computed=computed,
        skipped=skipped,
        grasps_stored=grasps_stored,
        load_failures=len(load_failed),
        plan_failures=plan_failures + failed_before,
        lost=lost,
        seconds=time.perf_counter() - t0,
        write_seconds=write_seconds + (0.0 if shards is None else shards.write_seconds),
        distinct=len(part_ids),
        aliases=n_alias,
        shards=None if shards is None else shards.written,
    )


def _grasps(result: dict) -> int:
    """Grasps of a worker's result (a planned one, or a shard's outcome: both hold the count)."""
    return result["n_grasps"] if result["ok"] else 0


def _runner(workers, scheduler, progress):
    """Check the execution options; return ``runner(tasks, fn)`` over the chosen executor."""
    if workers is not None:
        integer("workers", workers)
    if workers is not None and scheduler is not None:
        raise InputError("workers, scheduler: give one (a Dask cluster has its own workers)")
    if progress not in (None, True, False):
        raise InputError(f"progress: expected True, False or None, got {progress!r}")

    def runner(tasks, fn):
        if not tasks:
            return iter(())
        if scheduler is not None:
            return _run_dask(tasks, scheduler, fn)
        if workers == 1:  # in this process: fastest for small jobs, but no crash isolation
            return _run_serial(tasks, fn)
        n = min(_default_workers() if workers is None else workers, len(tasks))
        return _run_pool(tasks, n, fn)

    return runner


def _load_sources(con, sources, load_options, runner, aliases=True, mirror=False):
    """Load every source (files in the workers) and register its parts.

    Returns ``(parts, load_failed, write_seconds)``: one part id per part (a sheet gives
    several) or None per failed source, the failures, and the time spent writing.
    """
    # Files load in the workers (a crash while loading one is that file's failure); loaded
    # shapes are checked here.
    loaded: list = [None] * len(sources)
    files = []
    for i, source in enumerate(sources):
        if isinstance(source, Shape):
            loaded[i] = _store.load_part(source, load_options)
        else:
            files.append({"index": i, "source": str(source), "load_options": load_options})
    for task, result in runner(files, load_task):
        if isinstance(result, BaseException):
            result = [{"ok": False, "label": task["source"], "error": type(result).__name__,
                       "message": str(result) or repr(result)}]  # fmt: skip
        loaded[task["index"]] = result
    for each in loaded:  # what loading said in a worker, said here, once per file
        for text in each[0].get("warnings", ()):
            warnings.warn(text, PlanarGraspWarning, stacklevel=4)
    tw = time.perf_counter()
    parts, load_failed = _store.register_parts(
        con, [d for each in loaded for d in each], aliases=aliases, mirror=mirror
    )
    return parts, load_failed, time.perf_counter() - tw


def _planners(con, part_ids, paramsets) -> dict[int, dict[int, int]]:
    """Return ``{part: {paramset index: the part whose plan it is}}``.

    An alias's plans are its planned part's for the parameter sets that map
    (:func:`._alias.mappable`), its own for the others.
    """
    out = {}
    for pid in part_ids:
        alias_of = con.execute("SELECT alias_of FROM parts WHERE part_id = ?", (pid,))
        alias_of = alias_of.fetchone()[0]
        out[pid] = {
            k: alias_of if alias_of is not None and _alias.mappable(ps) else pid
            for k, ps in enumerate(paramsets)
        }
    return out


def _missing(con, planner, paramsets, paramset_ids, retry_failed, chunk):
    """Return ``(tasks, failed_before, skipped)``: the (part, parameter set) pairs to plan."""
    pairs = sorted({(q, k) for m in planner.values() for k, q in m.items()})
    done = _store.statuses(con, [q for q, _ in pairs], paramset_ids)
    tasks, failed_before = [], 0
    outlines = _store.outlines(con, sorted({q for q, _ in pairs}))
    stored = {psid: (json.loads(p), json.loads(c)) for psid, p, c in
              con.execute("SELECT paramset_id, params, conventions FROM paramsets")}  # fmt: skip
    for pid, k in pairs:
        ps, psid = paramsets[k], paramset_ids[k]
        status = done.get((pid, psid))
        if status == "ok" or (status == "failed" and not retry_failed):
            failed_before += status == "failed"
            continue
        tasks.append(
            {"part_id": pid, "paramset_id": psid, "params": ps.to_json(), "chunk": chunk,
             "stored_params": stored[psid][0], "conventions": stored[psid][1], **outlines[pid]}
        )  # fmt: skip
    skipped = len(pairs) - len(tasks) - failed_before
    return tasks, failed_before, skipped


class _NoBar:
    def update(self, n=1):
        pass

    def set_postfix(self, **kw):
        pass

    def close(self):
        pass


def _bar(progress, total):
    if progress is False:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, unit="part", disable=None if progress is None else not progress)
