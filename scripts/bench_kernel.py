"""Benchmark the compiled kernel (numba) against the numpy kernel, same run, one core.

Run on one core, e.g.:
    OMP_NUM_THREADS=1 taskset -c 0 python scripts/bench_kernel.py

The batch exact test (``force_closure``) at m = 2..5 on grasps with contacts near an ellipse
(as ``bench_closure.py``), and the indexed kernel (``prepare`` once, then
``force_closure_indices`` on every m-subset of N contacts on an ellipse, m = 3 and 4). Each
figure is the best of ``--repeat`` runs, the two kernels alternating; the verdicts of the two
kernels are compared grasp by grasp and the agreement is printed. Needs numba
(``pip install ".[fast]"``); the first run compiles the kernels (cached afterwards).
"""

from __future__ import annotations

import argparse
import os
import time
from itertools import combinations

import numpy as np
from bench_closure import random_grasps

from planargrasp.closure import (
    KERNEL_ENV,
    exact_sign_count,
    force_closure,
    force_closure_indices,
    kernel_info,
    prepare,
)


def timed(kernel, fn, *args):
    """``fn(*args)`` on one kernel: ``(result, seconds, exact signs computed)``."""
    os.environ[KERNEL_ENV] = kernel
    before = exact_sign_count()
    start = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - start, exact_sign_count() - before


def compare(fn, args, k, repeat):
    """Best seconds of both kernels, alternating, and the count of equal verdicts."""
    fn(*args)  # warm: caches, the compiled kernels
    best = {"numpy": np.inf, "numba": np.inf}
    out = {}
    for _ in range(repeat):
        for kernel in best:
            got, sec, exact = timed(kernel, fn, *args)
            best[kernel] = min(best[kernel], sec)
            out[kernel] = (got, exact)
    same = int((out["numpy"][0] == out["numba"][0]).sum())
    rates = {kk: k / s / 1e6 for kk, s in best.items()}
    return rates, same, out["numpy"][1], out["numba"][1], float(out["numpy"][0].mean())


def row(label, k, rates, same, ex_np, ex_nb, frac):
    speed = rates["numba"] / rates["numpy"]
    print(
        f"| {label} | {k:,} | {frac:.3f} | {rates['numpy']:.2f} | {rates['numba']:.2f} | "
        f"{speed:.1f}x | {same:,} / {k:,} | {ex_np:,} / {ex_nb:,} |"
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grasps", type=int, default=200_000, help="batch grasps per m")
    ap.add_argument("--contacts", type=int, default=120, help="N of the indexed kernel")
    ap.add_argument("--repeat", type=int, default=3, help="runs per kernel (best is kept)")
    ap.add_argument("--mu", type=float, default=0.5)
    a = ap.parse_args(argv)
    os.environ[KERNEL_ENV] = "numba"
    print(f"kernel: {kernel_info()}; M grasps/s, best of {a.repeat}, same run")
    print()
    print("| test | grasps | FC share | numpy M/s | numba M/s | speed-up | equal verdicts "
          "| exact signs numpy / numba |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    rng = np.random.default_rng(0)
    for m in (2, 3, 4, 5):
        k = a.grasps if m <= 3 else a.grasps // 4
        p, n = random_grasps(rng, k, m)
        row(f"batch m={m}", k, *compare(force_closure, (p, n, a.mu), k, a.repeat))
    ang = np.linspace(0, 2 * np.pi, a.contacts, endpoint=False)
    pts = np.stack([2 * np.cos(ang), np.sin(ang)], -1)
    nrm = -np.stack([np.cos(ang) / 2, np.sin(ang)], -1)
    table = prepare(pts, nrm, a.mu)
    for m in (3, 4):
        idx = np.array(list(combinations(range(a.contacts), m)), dtype=np.int64)
        if m == 4:
            idx = idx[rng.permutation(len(idx))[: 4 * a.grasps]]
        k = len(idx)
        row(f"indexed m={m}, N={a.contacts}", k,
            *compare(force_closure_indices, (table, idx), k, a.repeat))  # fmt: skip
    os.environ.pop(KERNEL_ENV)


if __name__ == "__main__":
    main()
