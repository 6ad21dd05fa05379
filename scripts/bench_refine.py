"""Benchmark continuous refinement: 64 contacts refined against 256 contacts searched exhaustively.

Run on the project's machine class, e.g.:
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python scripts/bench_refine.py

For every bundled shape, ``plan(count=64, refine=True)`` (the search, then its top grasps and
one start per other combination of outline runs refined along the outline) against
``plan(count=256)`` (the baseline, measured in the same run): the best epsilon of each and the
whole time of each (best of ``--repeat``, one process, ``workers=1``).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from _bench import add_docs_table_option, run_main

ROOT = Path(__file__).resolve().parents[1]
SHAPES = ["gear.svg", "ellipse.geojson", "square.geojson", "hexagon.geojson", "star.wkt",
          "l-shape.wkt", "triangle.wkt", "plate-with-hole.wkt", "thin-bar.wkt", "disk.wkt",
          "flange.dxf", "bracket.stl", "icon-nut-fill.svg"]  # fmt: skip


def timed(fn, repeat):
    best, out = None, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t
        best = dt if best is None else min(best, dt)
    return out, best


def main():
    import planargrasp as pg

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fingers", type=int, default=3)
    ap.add_argument("--mu", type=float, default=0.5)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--coarse", type=int, default=64)
    ap.add_argument("--fine", type=int, default=256)
    add_docs_table_option(ap)
    args = ap.parse_args()
    m, mu = args.fingers, args.mu
    print(f"{m} fingers, mu = {mu}, top 5, best of {args.repeat}, workers=1, "
          f"load average {os.getloadavg()[0]:.2f}")  # fmt: skip
    print()
    print(f"| shape | refined from {args.coarse}: best epsilon | its discrete best | gain | "
          f"from discrete rank | s | exhaustive {args.fine}: best epsilon | s | "
          f"refined >= exhaustive | faster |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    wins = faster = 0
    for name in SHAPES:
        shape = pg.load(ROOT / "shapes" / name)
        kw = {"fingers": m, "mu": mu, "top": 5, "workers": 1}
        ref, t_ref = timed(lambda: pg.plan(shape, count=args.coarse, refine=True, **kw),  # noqa: B023
                           args.repeat)  # fmt: skip
        ex, t_ex = timed(lambda: pg.plan(shape, count=args.fine, **kw), args.repeat)  # noqa: B023
        r = ref.refined
        best = float(r.epsilon[0]) if len(r) else 0.0
        top = float(ex.grasps.epsilon[0]) if len(ex.grasps) else 0.0
        win = best >= top
        wins += win
        faster += t_ref < t_ex
        rank = "-" if not len(r) else (f"#{r.rank[0] + 1}" if r.rank[0] >= 0 else "other")
        disc = float(ref.grasps.epsilon[0]) if len(ref.grasps) else 0.0
        gain = float(r.gain[0]) if len(r) else 0.0
        print(f"| {name} | {best:.4f} | {disc:.4f} | {gain:+.4f} | {rank} | {t_ref:.2f} | "
              f"{top:.4f} | {t_ex:.2f} | {'yes' if win else 'no'} | "
              f"{'yes' if t_ref < t_ex else 'no'} |", flush=True)  # fmt: skip
    print()
    print(
        f"refined from {args.coarse} at least matches exhaustive {args.fine} on {wins} of "
        f"{len(SHAPES)} shapes; faster on {faster} of {len(SHAPES)}"
    )


if __name__ == "__main__":
    run_main(main)
