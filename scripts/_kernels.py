"""The targets of the compiled kernel, numpy and numba in the same run (``bench_closure.py``).

Imported by ``scripts/bench_closure.py --kernel both``; see its docstring.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from itertools import combinations
from pathlib import Path

import numpy as np

from planargrasp.closure import (
    KERNEL_ENV,
    epsilon,
    epsilon_indices,
    force_closure,
    force_closure_indices,
    kernel_info,
    prepare,
)

HERE = Path(__file__).resolve().parent
KERNELS = ("numpy", "numba")


def random_grasps(rng, k, m):
    """Contacts near an ellipse with noisy inward normals: ``(points, normals) (k, m, 2)``."""
    ang = rng.uniform(0, 2 * np.pi, (k, m))
    pts = np.stack([2 * np.cos(ang), np.sin(ang)], -1)
    nrm = -np.stack([np.cos(ang) / 2, np.sin(ang)], -1) + 0.3 * rng.normal(size=(k, m, 2))
    return pts, nrm


def _both(fn, args, repeat):
    """Best seconds of ``fn(*args)`` on each kernel (alternating) and the last results."""
    best, out = dict.fromkeys(KERNELS, np.inf), {}
    for kernel in KERNELS:  # warm: caches, the compiled kernels
        os.environ[KERNEL_ENV] = kernel
        fn(*args)
    for _ in range(repeat):
        for kernel in KERNELS:
            os.environ[KERNEL_ENV] = kernel
            t = time.perf_counter()
            out[kernel] = fn(*args)
            best[kernel] = min(best[kernel], time.perf_counter() - t)
    os.environ.pop(KERNEL_ENV)
    return best, out


def _same(a, b):
    """Count of equal entries (floats: equal bit for bit)."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "f":
        a, b = a.view(np.int64), b.view(np.int64)
    return int((a == b).sum())


def _verdict(target, got, higher=True):
    """``met`` or ``missed by x`` (``higher``: a rate, else seconds)."""
    ok = got >= target if higher else got <= target
    if ok:
        return "met"
    return f"missed ({target / got if higher else got / target:.1f}x short)"


def _row(what, unit, target, k, best, out, higher=True):
    if higher:
        val = {kk: k / best[kk] / 1e6 for kk in KERNELS}
        fmt = "{:.2f}"
    else:
        val, fmt = best, "{:.2f}"
    agree = f"{_same(out['numpy'], out['numba']):,} / {k:,}"
    print(
        f"| {what} | {fmt.format(val['numpy'])} | {fmt.format(val['numba'])} | "
        f"{val['numba'] / val['numpy'] if higher else val['numpy'] / val['numba']:.1f}x | "
        f"{'>=' if higher else '<='} {target:g} {unit} | "
        f"{_verdict(target, val['numba'], higher)} | {agree} |",
        flush=True,
    )


def _subprocess(kernel, cmd):
    env = {**os.environ, KERNEL_ENV: kernel, "OMP_NUM_THREADS": "1"}
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    return proc.stdout


def kernel_targets(args):
    """Print the issue's target rows, numpy next to numba, with the agreement of each."""
    os.environ[KERNEL_ENV] = "numba"
    print(f"kernel: {kernel_info()}; best of {args.repeat}, same run, one core")
    os.environ.pop(KERNEL_ENV)
    try:
        load = os.getloadavg()[0]
        print(f"load average at the start: {load:.2f} on {os.cpu_count()} CPUs")
    except OSError:
        pass
    print()
    print("| what | numpy | numba | speed-up | target (numba) | | equal results |")
    print("|---|---|---|---|---|---|---|")
    rng = np.random.default_rng(args.seed)
    k = args.batch
    p, n = random_grasps(rng, k, 3)
    best, out = _both(force_closure, (p, n, 0.5), args.repeat)
    _row("batch exact force closure, m = 3, M/s", "M/s", 20, k, best, out)
    fc = out["numpy"]
    ps, ns = p[fc], n[fc]
    best, out = _both(epsilon, (ps, ns, 0.5), args.repeat)
    _row("epsilon (L1) of force-closure grasps, m = 3, M/s", "M/s", 5, len(ps), best, out)
    best, out = _both(lambda a, b: epsilon(a, b, 0.5, norm="linf"), (ps, ns), args.repeat)
    _row("epsilon_linf of force-closure grasps, m = 3, M/s", "M/s", 5, len(ps), best, out)
    nn = 200
    th = np.linspace(0, 2 * np.pi, nn, endpoint=False)
    table = prepare(np.c_[2 * np.cos(th), np.sin(th)], -np.c_[np.cos(th) / 2, np.sin(th) * 2], 0.5)
    idx = np.array(list(combinations(range(nn), 3)), dtype=np.int64)
    best, out = _both(force_closure_indices, (table, idx), args.repeat)
    _row(f"indexed search kernel, m = 3, N = {nn}, M/s", "M/s", 50, len(idx), best, out)
    sel = idx[out["numpy"]]
    ones = np.ones(len(sel), dtype=bool)
    best, out = _both(lambda s: epsilon_indices(table, s, verdicts=ones), (sel,), 1)
    _row(f"epsilon_indices (L1), m = 3, N = {nn}, M/s", "M/s", 5, len(sel), best, out)
    _plan_row(args)
    if args.database_parts:
        _database_row(args)
    print()
    print("numpy and numba: the same run, alternating; equal results: verdicts equal, margins")
    print("equal bit for bit, plans: the same top 10 with the same epsilon bits.")


def _plan_row(args):
    cmd = [sys.executable, str(HERE / "bench_closure.py"), "--one-plan"]
    cmd += ["--plan-count", str(args.plan_count)]
    got = {kk: json.loads(_subprocess(kk, cmd).strip().splitlines()[-1]) for kk in KERNELS}
    best = {kk: got[kk]["seconds"] for kk in KERNELS}
    same = int(all(got["numpy"][x] == got["numba"][x] for x in ("top", "eps")))
    out = {kk: np.array([same if kk == "numba" else 1]) for kk in KERNELS}
    what = f"prune=False search, gear N = {args.plan_count}, m = 4, one core, s"
    _row(what, "s", 5, 1, best, out, higher=False)


def _database_row(args):
    cmd = [sys.executable, str(HERE / "bench_database.py"), "--parts", str(args.database_parts)]
    cmd += ["--workers", "1"]
    rate = {}
    for kk in KERNELS:
        text = _subprocess(kk, cmd)
        rate[kk] = float(re.search(r"workers 1: ([0-9.]+) parts/s", text).group(1))
    what = f"database grid, {args.database_parts} parts, one worker, parts/s"
    print(
        f"| {what} | {rate['numpy']:.2f} | {rate['numba']:.2f} | "
        f"{rate['numba'] / rate['numpy']:.1f}x | >= 5 parts/s | "
        f"{_verdict(5, rate['numba'])} | (not compared) |"
    )
