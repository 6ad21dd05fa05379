"""Try to break the certified jaw box: random notched boxes, random small boxes, dense sampling.

Usage: ``python scripts/break_jaw_box.py SEED SECONDS``. Each trial is a 30-50 by 15-25 box
with a notch in its right face (half of them one in the left face too), a pad width, a
friction and a planned centre drawn at random, and a box of placements drawn about a random
offset and angle (where band lines sweep past corners). The box is decided
(``_jaw_box.box_holds``), then a 60 x 60 grid over it and up to 2000 placements within a few
touch tolerances of a band line passing a vertex are checked with the independent ``holds``
of tests/test_gripper_robust.py. A certified box with a failing sample is printed as a
counterexample; each line says whether the box was certified and whether the samples hold.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import planargrasp as pg  # noqa: E402
from planargrasp.grippers import ParallelJaw  # noqa: E402
from planargrasp.grippers._jaw_box import box_holds  # noqa: E402


def trial(rng):
    """One random part, grasp and box: ``(certified, samples hold, seconds, details)``."""
    from test_gripper_robust import holds
    from test_jaw_box import context, grid, near_corner_crossings

    W, Hh = rng.uniform(30, 50), rng.uniform(15, 25)
    y0, dep, wid = rng.uniform(-Hh / 2 + 2, Hh / 2 - 4), rng.uniform(0.2, 3), rng.uniform(0.3, 2)
    poly = [(-W / 2, -Hh / 2), (W / 2, -Hh / 2), (W / 2, y0), (W / 2 - dep, y0 + wid / 2),
            (W / 2, y0 + wid), (W / 2, Hh / 2), (-W / 2, Hh / 2)]  # fmt: skip
    if rng.random() < 0.5:  # a notch in the left face too
        y1 = rng.uniform(-Hh / 2 + 2, Hh / 2 - 4)
        poly += [(-W / 2, y1 + wid), (-W / 2 + dep, y1 + wid / 2), (-W / 2, y1)]
    shape = pg.load(poly)
    jaw = ParallelJaw(W + 10, pad_width=rng.uniform(4, Hh - 2))
    c, mu = np.array([0.0, rng.uniform(-2, 2)]), rng.uniform(0.3, 0.8)
    ctx, planned = context(shape, jaw, c, 0.0, mu)
    if not holds(shape, jaw, mu, planned, c, 0.0, [0.0], [0.0])[0]:
        return None
    s_c, d_c = rng.uniform(-2, 2), rng.uniform(-0.3, 0.3)
    box = ((s_c - rng.uniform(0.01, 0.5), s_c + rng.uniform(0.01, 0.5)),
           (d_c - rng.uniform(0.001, 0.05), d_c + rng.uniform(0.001, 0.05)))  # fmt: skip
    t = time.perf_counter()
    ok = box_holds(ctx, *box[0], *box[1])
    sec = time.perf_counter() - t
    s, d = grid(box)
    s2, d2 = near_corner_crossings(ctx, box, rng, 2000)
    s, d = np.r_[s, s2], np.r_[d, d2]
    got = holds(shape, jaw, mu, planned, c, 0.0, s, d)
    bad = np.flatnonzero(~got)
    return ok, bool(got.all()), sec, (poly, jaw, c.tolist(), mu, box, s[bad[:1]], d[bad[:1]])


def main() -> None:
    """Run trials until the time is up; print one line each."""
    rng = np.random.default_rng(int(sys.argv[1]))
    t_end, n, broken = time.time() + float(sys.argv[2]), 0, 0
    while time.time() < t_end:
        got = trial(rng)
        if got is None:
            continue
        ok, fine, sec, details = got
        n += 1
        print(n, "certified" if ok else "refused", "samples hold" if fine else "samples fail",
              f"{sec:.1f} s", flush=True)  # fmt: skip
        if ok and not fine:
            broken += 1
            print("COUNTEREXAMPLE", *details, flush=True)
    print(f"{n} boxes, {broken} certified with a failing sample")


if __name__ == "__main__":
    main()
