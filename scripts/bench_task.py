"""Benchmark the task answers: per-grasp cost next to the plain plan and an LP baseline.

Run on one core, e.g.:
    OMP_NUM_THREADS=1 python scripts/bench_task.py

Part 1 (in the plane): the required force of G random 3-finger grasps against a task set
(gravity in the plane, an acceleration disc, an angular-acceleration interval), by the closed
form of ``planargrasp.tasks`` (vectorised), next to the baseline measured in the same run:
the same task set replaced by 32-gons around its discs and one HiGHS LP per vertex of their
hull (``scipy.optimize.linprog``), on a sample of the grasps, extrapolated. The closed form
must lie between the LPs over polygons inside and around the set.

Part 2 (top down): the bracketed answer of one jaw grasp (two LPs with polygonal cones) with
and without an acceleration, next to the plain jaw plan of the same part in the same run.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

import planargrasp as pg
from planargrasp.tasks import Task, resolve, task_answers


def _lp(points, normals, mu, wrench):
    m = len(points)
    n = normals / np.linalg.norm(normals, axis=1)[:, None]
    t = np.c_[-n[:, 1], n[:, 0]]
    cols = []
    for i in range(m):
        for s in (1, -1):
            f = n[i] + s * mu * t[i]
            cols.append([f[0], f[1], points[i, 0] * f[1] - points[i, 1] * f[0]])
    a_ub = np.zeros((m, 2 * m + 1))
    for i in range(m):
        a_ub[i, 2 * i : 2 * i + 2] = 1
        a_ub[i, -1] = -1
    res = linprog(np.r_[np.zeros(2 * m), 1], A_ub=a_ub, b_ub=np.zeros(m),
                  A_eq=np.c_[np.array(cols).T, np.zeros(3)], b_eq=-np.asarray(wrench),
                  bounds=(0, None), method="highs")  # fmt: skip
    return res.x[-1] if res.status == 0 else np.inf


def _lp_task(points, normals, mu, ts, outer):
    vl, vm = ts.vertices(32, outer=outer)
    every = (vl[:, None] + ts.mass * vm[None]).reshape(-1, 3)
    hull = every[ConvexHull(every).vertices]
    return max(_lp((points - ts.center) * ts.scale, normals, mu, w) for w in hull)


def part1(grasps, sample):
    shape = pg.load("shapes/flange.dxf")
    c = pg.sample_contacts(shape, count=64)
    rng = np.random.default_rng(0)
    idx = np.sort(np.array([rng.choice(64, 3, replace=False) for _ in range(grasps)]), axis=1)
    pts, nrm = c.points[idx], c.normals[idx]
    ts = resolve(Task(mass=0.2, gravity=(0, -1), accel=2.0, angular_accel=20.0), shape)
    t0 = time.perf_counter()
    ans = task_answers(pts, nrm, 0.5, ts, forces=False)
    t_cf = time.perf_counter() - t0
    t0 = time.perf_counter()
    checked = agree = 0
    for q in range(sample):
        low = _lp_task(pts[q], nrm[q], 0.5, ts, False)
        high = _lp_task(pts[q], nrm[q], 0.5, ts, True)
        f = ans.required_force[q]
        checked += 1
        inside = low * (1 - 1e-9) <= f <= high * (1 + 1e-9)
        agree += bool((np.isinf(f) and np.isinf(low)) or inside)
    t_lp = (time.perf_counter() - t0) / sample
    print(f"in the plane: {grasps} grasps, closed form {t_cf / grasps * 1e6:.1f} us/grasp "
          f"(all at once); LP baseline over the 32-gon hull {t_lp * 1e3:.1f} ms/grasp "
          f"({sample} grasps): {t_lp / (t_cf / grasps):.0f} x; "
          f"{agree}/{checked} closed forms between the LPs")  # fmt: skip


def part2():
    shape = pg.load("shapes/flange.dxf")
    jaw = pg.ParallelJaw(150, pad_width=10, max_force=20)
    t0 = time.perf_counter()
    plan = pg.plan(shape, fingers=2, mu=0.5, top=5, gripper=jaw)
    t_plan = time.perf_counter() - t0
    g = plan.grasps
    pads = [(0, 1), (2, 3)]
    cases = (("weight", Task(mass=0.2, gravity="down")),
             ("weight + accel 2 m/s^2", Task(mass=0.2, gravity="down", accel=2.0)))  # fmt: skip
    for label, task in cases:
        ts = resolve(task, shape)
        t0 = time.perf_counter()
        ans = task_answers(g.points[:1], g.normals[:1], 0.5, ts, groups=pads, max_force=20.0)
        t = time.perf_counter() - t0
        width = (ans.required_force[0] - ans.required_low[0]) / ans.required_force[0]
        print(
            f"top down, {label}: {t:.3f} s per jaw grasp (bracket {width * 100:.3f} %, "
            f"required {ans.required_force[0]:.4g} N); the plain jaw plan: {t_plan:.3f} s"
        )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grasps", type=int, default=20000)
    ap.add_argument("--sample", type=int, default=20)
    args = ap.parse_args(argv)
    part1(args.grasps, args.sample)
    part2()


if __name__ == "__main__":
    main()
