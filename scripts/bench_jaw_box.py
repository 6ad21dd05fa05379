"""Time the certified jaw box (``jaw_regions(..., box=True)``) against the intervals alone.

Usage: ``python scripts/bench_jaw_box.py [--shapes l-shape.wkt u-shape flange.dxf] [--top 3]``.
For each of the plan's top jaw grasps it prints the seconds of the two intervals (the baseline, same
run), of the intervals and the box, their ratio, and the box found.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import planargrasp as pg
from planargrasp.grippers import ParallelJaw, jaw_regions

SHAPES = Path(__file__).resolve().parents[1] / "shapes"
JAWS = {
    "flange.dxf": ParallelJaw(150.0, pad_width=10.0),
    "l-shape.wkt": ParallelJaw(80.0, pad_width=10.0),
    "u-shape": ParallelJaw(25.0, pad_width=4.0, finger_thickness=2.0),
}
#: A U: two 12 wide legs 36 apart on a 60 x 30 base (a jaw opening 25 straddles a leg).
U_SHAPE = [(0, 0), (60, 0), (60, 70), (48, 70), (48, 30), (12, 30), (12, 70), (0, 70)]


def main() -> None:
    """Print the timings of every grasp of every shape asked for."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shapes", nargs="+", default=["l-shape.wkt", "u-shape", "flange.dxf"],
                    choices=JAWS)  # fmt: skip
    ap.add_argument("--top", type=int, default=3)
    args = ap.parse_args()
    print(f"{'shape':12} {'grasp':>5} {'1D s':>8} {'box s':>8} {'ratio':>6}  box")
    for name in args.shapes:
        shape = pg.load(U_SHAPE) if name == "u-shape" else pg.load(SHAPES / name, part="largest")
        jaw = JAWS[name]
        g = pg.plan(shape, fingers=2, gripper=jaw, mu=0.5, top=args.top).grasps
        for k in range(len(g)):
            where = (g.jaw_center[k : k + 1], g.jaw_theta[k : k + 1], 0.5)
            t = time.perf_counter()
            jaw_regions(shape, jaw, *where)
            base = time.perf_counter() - t
            t = time.perf_counter()
            r = jaw_regions(shape, jaw, *where, box=True)[0]
            boxed = time.perf_counter() - t
            box = (
                f"offset [{r.box_offset[0]:.4g}, {r.box_offset[1]:.4g}] angle "
                f"[{math.degrees(r.box_angle[0]):.4g}, {math.degrees(r.box_angle[1]):.4g}] deg"
            )
            row = f"{name:12} {k:5d} {base:8.2f} {boxed:8.2f} {boxed / base:6.1f}  {box}"
            print(row, flush=True)


if __name__ == "__main__":
    main()
