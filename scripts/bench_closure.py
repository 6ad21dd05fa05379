"""Benchmark the force-closure core against a per-candidate scipy ConvexHull baseline.

Run on one core, e.g.:
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python scripts/bench_closure.py

Part 1: batch functions (``force_closure``, ``epsilon``) at m = 2..5 on grasps with contacts
near an ellipse, next to the baseline (per candidate: primitive wrenches, a rank guard, then
``scipy.spatial.ConvexHull``; FC iff every facet offset is negative, epsilon = least distance),
timed on a sample and extrapolated.

Part 2: the indexed kernel (``prepare``, ``force_closure_indices``, ``epsilon_indices``) on every
m-subset of N contacts evenly spaced on an ellipse (the grasp-search configurations of issue 4),
chunked; seconds per stage and the peak resident memory of the process.

``--kernel both``: instead, the targets of the compiled kernel (``planargrasp[fast]``), each
measured on the numpy and on the numba kernel in the same run (``PLANARGRASP_KERNEL``, best of
``--repeat``, the kernels alternating), with the results of the two compared element by
element (verdicts equal, margins equal bit for bit); the search and the database grid run in
fresh subprocesses, one worker. ``--kernel numpy`` or ``numba``: parts 1-3 on that kernel.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import time
from math import comb
from pathlib import Path

import numpy as np
from _bench import add_docs_table_option, run_main
from _kernels import random_grasps
from _tolerance import tolerance_force_closure
from scipy.spatial import ConvexHull, QhullError

from planargrasp.closure import (
    KERNEL_ENV,
    epsilon,
    epsilon_indices,
    exact_sign_count,
    force_closure,
    force_closure_indices,
    min_friction,
    prepare,
)

ROOT = Path(__file__).resolve().parents[1]


def hull_baseline(pts, nrm, mu):
    """Per-candidate ConvexHull: returns (fc, eps) arrays."""
    fc = np.zeros(len(pts), dtype=bool)
    eps = np.zeros(len(pts))
    for q in range(len(pts)):
        n = nrm[q] / np.linalg.norm(nrm[q], axis=1, keepdims=True)
        t = np.stack([-n[:, 1], n[:, 0]], 1)
        f = np.concatenate([n + mu * t, n - mu * t])
        p = np.concatenate([pts[q], pts[q]])
        w = np.column_stack([f, p[:, 0] * f[:, 1] - p[:, 1] * f[:, 0]])
        if np.linalg.matrix_rank(w - w.mean(0)) < 3:
            continue
        try:
            h = ConvexHull(w)
        except QhullError:
            continue
        d = -h.equations[:, 3]
        if d.min() > 0:
            fc[q] = True
            eps[q] = d.min()
    return fc, eps


def rate(fn, k):
    t = time.perf_counter()
    out = fn()
    return k / (time.perf_counter() - t), out


def all_combos(n, r):
    """All r-subsets of range(n), lexicographic, (C(n, r), r) int32, built by extension."""
    cur = np.arange(n, dtype=np.int32)[:, None]
    for _ in range(r - 1):
        last = cur[:, -1].astype(np.int64)
        reps = n - 1 - last
        base = np.repeat(cur, reps, axis=0)
        first = np.repeat(last + 1, reps)
        offs = np.arange(base.shape[0]) - np.repeat(np.cumsum(reps) - reps, reps)
        cur = np.hstack([base, (first + offs).astype(np.int32)[:, None]])
    return cur[: comb(n, r)] if r else np.zeros((1, 0), np.int32)


def combos_chunks(n, m):
    """All m-subsets of range(n) in lexicographic order, one block per first index."""
    tail = all_combos(n - 1, m - 1) + 1  # subsets of range(1, n)
    for i in range(n - m + 1):
        sub = tail[np.searchsorted(tail[:, 0], i + 1) :]
        yield np.hstack([np.full((len(sub), 1), i, dtype=np.int32), sub])


def peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def part1(args):
    rng = np.random.default_rng(args.seed)
    print("## batch functions (contacts near an ellipse, mu = 0.5)")
    print()
    print(
        "| m | FC fraction | exact M/s | hull M/s | ratio | epsilon on FC M/s | "
        "hull epsilon M/s | ratio | agree | min_friction on FC k/s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for m in (2, 3, 4, 5):
        k = args.batch
        pts, nrm = random_grasps(rng, k, m)
        force_closure(pts[:1000], nrm[:1000], 0.5)  # warm-up
        r_fc, fc = rate(lambda pts=pts, nrm=nrm: force_closure(pts, nrm, 0.5), k)
        sel = np.flatnonzero(fc)
        ps, ns = pts[sel], nrm[sel]
        r_eps, eps = rate(lambda ps=ps, ns=ns: epsilon(ps, ns, 0.5), len(sel))
        s = args.hull_samples
        r_h, (hfc, heps) = rate(lambda p=pts[:s], q=nrm[:s]: hull_baseline(p, q, 0.5), s)
        agree = np.array_equal(hfc, fc[:s])
        e_all = epsilon(pts[:s], nrm[:s], 0.5)
        agree = agree and bool(np.allclose(e_all, heps, rtol=0, atol=1e-9))
        q = min(len(sel), args.min_friction_samples)
        r_mf, _ = rate(lambda ps=ps[:q], ns=ns[:q]: min_friction(ps, ns), q)
        print(
            f"| {m} | {fc.mean():.2f} | {r_fc / 1e6:.2f} | {r_h / 1e6:.4f} | {r_fc / r_h:.0f}x |"
            f" {r_eps / 1e6:.3f} | {r_h / 1e6:.4f} | {r_eps / r_h:.0f}x | {agree} |"
            f" {r_mf / 1e3:.1f} |"
        )
    print()


def part2(args):
    print("## indexed kernel: every m-subset of N contacts on an ellipse (a = 2, b = 1)")
    print()
    print(
        "| N | m | candidates | FC | prepare s | FC test s | epsilon (FC only) s | "
        "enumeration s | total s | FC M/s | epsilon M/s | peak RSS MB |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for n, m in ((200, 3), (100, 4), (60, 5)):
        th = np.linspace(0, 2 * np.pi, n, endpoint=False)
        pts = np.stack([2 * np.cos(th), np.sin(th)], 1)
        nrm = -np.stack([np.cos(th) / 2, np.sin(th) * 2], 1)
        t0 = time.perf_counter()
        table = prepare(pts, nrm, 0.5, center=(0.0, 0.0), torque_scale=2.0)
        t_prep = time.perf_counter() - t0
        t_gen = t_fc = t_eps = 0.0
        n_fc = 0
        best = -np.inf
        gen = combos_chunks(n, m)
        while True:
            t = time.perf_counter()
            block = next(gen, None)
            t_gen += time.perf_counter() - t
            if block is None:
                break
            t = time.perf_counter()
            fc = force_closure_indices(table, block, chunk=args.chunk)
            t_fc += time.perf_counter() - t
            t = time.perf_counter()
            sel = block[fc]
            if len(sel):
                e = epsilon_indices(table, sel, verdicts=np.ones(len(sel), bool), chunk=args.chunk)
                best = max(best, float(e.max()))
            t_eps += time.perf_counter() - t
            n_fc += int(fc.sum())
        total = t_prep + t_gen + t_fc + t_eps
        k = comb(n, m)
        print(
            f"| {n} | {m} | {k} | {n_fc} | {t_prep:.3f} | {t_fc:.2f} | {t_eps:.2f} | "
            f"{t_gen:.2f} | {total:.2f} | {k / t_fc / 1e6:.2f} | "
            f"{n_fc / max(t_eps, 1e-9) / 1e6:.3f} | {peak_mb():.0f} |"
        )
    print()


def best_rate(fn, k, repeat):
    """Best of ``repeat`` rates (items per second) and the last output."""
    best, out = 0.0, None
    for _ in range(repeat):
        r, out = rate(fn, k)
        best = max(best, r)
    return best, out


def square_grasps(rng, k, m):
    """Contacts on the sides of the square [0, 10]^2 at multiples of 0.1 (many exact zeros)."""
    side = rng.integers(0, 4, (k, m))
    s = rng.integers(1, 100, (k, m)) / 10
    corner = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    along = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    pts = corner[side] + s[..., None] * along[side]
    nrm = np.stack([-along[side][..., 1], along[side][..., 0]], -1)
    return pts, nrm


def part3(args):
    """Exact path against a copy of 0.2's tolerance test (scripts/_tolerance.py), same run."""
    rng = np.random.default_rng(args.seed + 1)
    print("## exact path (filter + exact fallback) against a tolerance rule (_tolerance.py)")
    print()
    print(
        "| grasps | m | tolerance rule M/s | exact M/s | change | verdicts changed | "
        "signs computed exactly | per grasp |"
    )
    print("|---|---|---|---|---|---|---|---|")
    k = args.batch // 2
    for name, make in (
        ("ellipse", random_grasps),
        ("ellipse + 1e6", lambda r, k, m: (lambda p, n: (p + 1e6, n))(*random_grasps(r, k, m))),
        ("square (0.1 grid)", square_grasps),
    ):
        for m in (2, 3, 4, 5):
            pts, nrm = make(rng, k, m)
            r_old, v_old = best_rate(lambda p=pts, n=nrm: tolerance_force_closure(p, n, 0.5), k, 3)
            c0 = exact_sign_count()
            r_new, v_new = best_rate(lambda p=pts, n=nrm: force_closure(p, n, 0.5), k, 3)
            signs = (exact_sign_count() - c0) / 3
            print(
                f"| {name} | {m} | {r_old / 1e6:.2f} | {r_new / 1e6:.2f} | "
                f"{r_old / r_new - 1:+.0%} | {int((v_old != v_new).sum()):,} of {k:,} | "
                f"{signs:,.0f} | {signs / k:.2g} |",
                flush=True,
            )
    print()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=200_000)
    ap.add_argument("--hull-samples", type=int, default=3000)
    ap.add_argument("--chunk", type=int, default=32768)
    ap.add_argument("--min-friction-samples", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--skip-batch", action="store_true")
    ap.add_argument("--skip-indexed", action="store_true")
    ap.add_argument("--skip-exact", action="store_true")
    ap.add_argument("--exact-only", action="store_true")
    ap.add_argument("--kernel", choices=["both", "numpy", "numba"], default=None)
    ap.add_argument("--repeat", type=int, default=3, help="--kernel both: runs per kernel")
    ap.add_argument("--plan-count", type=int, default=200, help="--kernel both: the gear's N")
    ap.add_argument("--database-parts", type=int, default=20, help="--kernel both: 0 skips")
    ap.add_argument("--one-plan", action="store_true", help=argparse.SUPPRESS)
    add_docs_table_option(ap)
    args = ap.parse_args()
    if args.one_plan:
        return one_plan(args)
    if args.kernel == "both":
        from _kernels import kernel_targets

        return kernel_targets(args)
    if args.kernel:
        os.environ[KERNEL_ENV] = args.kernel
    try:
        from threadpoolctl import threadpool_info

        libs = ", ".join(
            f"{d.get('internal_api')} {d.get('num_threads')} thread(s)" for d in threadpool_info()
        )
    except ImportError:
        libs = "threadpoolctl not installed"
    print(f"BLAS: {libs}")
    print()
    if not args.skip_exact:
        part3(args)
    if args.exact_only:
        return
    if not args.skip_batch:
        part1(args)
    if not args.skip_indexed:
        part2(args)


def one_plan(args):
    """The gear's ``prune=False`` search on one worker, in this process; print a JSON line."""
    import planargrasp

    planargrasp.plan(ROOT / "shapes" / "gear.svg", fingers=4, count=12, prune=False, workers=1)
    t = time.perf_counter()
    res = planargrasp.plan(
        ROOT / "shapes" / "gear.svg", fingers=4, count=args.plan_count, mu=0.5, top=10,
        prune=False, workers=1,
    )  # fmt: skip
    out = {"seconds": time.perf_counter() - t, "candidates": res.stats.candidates}
    out["top"] = res.grasps.indices.tolist()
    out["eps"] = [float(e).hex() for e in res.grasps.epsilon]
    print(json.dumps(out))


if __name__ == "__main__":
    run_main(main)
