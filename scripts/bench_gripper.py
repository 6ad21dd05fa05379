"""Benchmark the fingertip gripper: contact accessibility, and whole plans with a gripper.

Run on one core, e.g.:
    OMP_NUM_THREADS=1 python scripts/bench_gripper.py

Part 1: which of 1,000 contacts a round fingertip can touch (``gripper.touchable``: one
vectorised shapely distance per contact to the part) and which it can approach
(``gripper.body_clear``: the finger's capsule), next to the baseline measured in the same run:
per contact, the fingertip disk as a buffered polygon intersected with the part (what a
straightforward shapely script does), on a sample, extrapolated. The two must agree.

Part 2: ``plan`` on the bundled parts with and without a fingertip gripper (best of 3).

Part 3: ``plan`` with a parallel jaw (1 degree closing-angle grid plus the flats' normals, 64
lateral offsets per angle), next to the point-finger plan of the same part in the same run.

Part 4: the extras of a jaw plan (top 3), each next to the plain jaw plan of the same part in
the same run: ``Plan.poses`` (the robot poses of the grasps), ``regions=True`` (certified
offset and angle intervals) and ``pfc=2000`` with ``pose_sigma=(1, 1, 2)`` (the probability of
closure under the part's pose error); on the bundled parts and on a U (a jaw straddling a leg)
and a slotted plate (internal jaws), where the jaws come down in a gap.
"""

from __future__ import annotations

import argparse
import time
from functools import partial
from pathlib import Path

import numpy as np
import shapely
from _bench import add_docs_table_option, run_main

import planargrasp as pg
from planargrasp.grippers import (
    TOUCH_RTOL,
    Fingertips,
    ParallelJaw,
    body_clear,
    tip_centers,
    touchable,
)

ROOT = Path(__file__).resolve().parents[1]


def best(fn, repeat=3):
    out, t_best = None, np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        t_best = min(t_best, time.perf_counter() - t)
    return t_best, out


def baseline(region, points, normals, r, tol):
    """Per contact: buffer the centre into a disk polygon (radius less the same tolerance),
    intersect it with the part."""
    out = np.zeros(len(points), dtype=bool)
    for q, c in enumerate(tip_centers(points, normals, r)):
        disk = shapely.Point(c).buffer(r - tol, quad_segs=64)
        out[q] = disk.intersection(region).area == 0
    return out


def part1(args):
    print("## fingertip accessibility for 1,000 contacts")
    print()
    print(
        "| shape | edges | radius | touchable s | body (capsule) s | usable | "
        "baseline s (extrapolated) | speed-up | agree |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, r in (("gear.svg", 3.0), ("flange.dxf", 5.0), ("icon-nut-fill.svg", 0.5)):
        shape = pg.load(ROOT / "shapes" / name, part="largest")
        c = pg.sample_contacts(shape, count=1000)
        region = shape.geometry
        size = shape.size
        t_touch, ok = best(partial(touchable, region, c.points, c.normals, r, size=size))
        length = 0.1 * size
        t_body, _ = best(partial(body_clear, region, c.points, c.normals, r, length, size=size))
        k = args.samples
        t = time.perf_counter()
        ref = baseline(region, c.points[:k], c.normals[:k], r, TOUCH_RTOL * size)
        t_base = (time.perf_counter() - t) * len(c) / k
        edges = sum(len(p.exterior.coords) - 1 + sum(len(i.coords) - 1 for i in p.interiors)
                    for p in shape.parts)  # fmt: skip
        print(
            f"| {name} | {edges} | {r:g} | {t_touch:.4f} | {t_body:.4f} | {int(ok.sum())} | "
            f"{t_base:.3f} | {t_base / t_touch:.0f}x | {bool((ref == ok[:k]).all())} |",
            flush=True,
        )
    print()


def part2(args):
    print("## plans with and without a fingertip gripper (3 fingers, default sampling)")
    print()
    print(
        "| shape | gripper | contacts | usable | sets tested | spread removed | FC | "
        "seconds | best epsilon |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, grip in (
        ("gear.svg", Fingertips(3.0, max_span=70.0)),
        ("flange.dxf", Fingertips(5.0, max_span=120.0)),
        ("plate-with-hole.wkt", Fingertips(2.0)),
    ):
        path = ROOT / "shapes" / name
        for g in (None, grip):
            t, res = best(partial(pg.plan, path, fingers=3, gripper=g), args.repeat)
            st = res.stats
            label = "none" if g is None else f"r = {g.radius:g}, span {g.max_span:g}"
            eps = f"{res.grasps.epsilon[0]:.4f}" if len(res.grasps) else "-"
            print(
                f"| {name} | {label} | {st.contacts} | {st.usable_contacts} | "
                f"{st.candidates:,} | {st.gripper_out:,} | {st.force_closure:,} | {t:.3f} | "
                f"{eps} |",
                flush=True,
            )
    print()


def part3(args):
    print("## parallel jaw plans (max opening 80, pad width 10 and knife edges)")
    print()
    print(
        "| shape | pad width | placements | angles | fit | FC | seconds | point fingers s "
        "(same run) | best epsilon | opening |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in ("flange.dxf", "gear.svg", "l-shape.wkt"):
        path = ROOT / "shapes" / name
        t_pt, _ = best(partial(pg.plan, path, fingers=2), args.repeat)
        for w in (10.0, 0.0):
            jaw = ParallelJaw(80.0, pad_width=w)
            t, res = best(partial(pg.plan, path, fingers=2, gripper=jaw), args.repeat)
            st, g = res.stats, res.grasps
            angles = st.notes[0].split(" over ")[1].split(" closing")[0]
            print(
                f"| {name} | {w:g} | {st.candidates:,} | {angles} | {st.usable_contacts:,} | "
                f"{st.force_closure:,} | {t:.3f} | {t_pt:.3f} | {g.epsilon[0]:.4f} | "
                f"{g.jaw_opening[0]:.4g} |",
                flush=True,
            )
    print()


#: Part 4's cases: a jaw plan placed outside the part, in a gap, and internally.
U_SHAPE = [(0, 0), (60, 0), (60, 70), (48, 70), (48, 30), (12, 30), (12, 70), (0, 70)]
SLOT_PLATE = "POLYGON ((0 0, 80 0, 80 50, 0 50, 0 0), (20 21, 60 21, 60 29, 20 29, 20 21))"


def part4(args):
    print("## the extras of a jaw plan (top 3), next to the plain jaw plan of the same run")
    print()
    print(
        "| shape | jaw | plain plan s | + poses s | + regions s | + pfc 2000 s | "
        "tolerance (best) | pfc (best) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    cases = (
        ("flange.dxf", pg.load(ROOT / "shapes" / "flange.dxf"), ParallelJaw(80.0, pad_width=10)),
        ("l-shape.wkt", pg.load(ROOT / "shapes" / "l-shape.wkt"), ParallelJaw(80.0, pad_width=10)),
        ("U (in the gap)", pg.load(U_SHAPE), ParallelJaw(25.0, pad_width=4, finger_thickness=2)),
        ("slotted plate (internal)", pg.load(shapely.from_wkt(SLOT_PLATE)),
         ParallelJaw(20.0, pad_width=10.0, finger_thickness=2.0, internal=True)),
    )  # fmt: skip
    for name, shape, jaw in cases:
        plan = partial(pg.plan, shape, fingers=2, gripper=jaw, top=3)
        t_plain, res = best(plan, args.repeat)
        poses = partial(res.poses, (0.0, 0.0, 0.0), grasp_height=0.0, scale=0.001)
        t_poses, _ = best(poses, args.repeat)
        t_reg, reg = best(partial(plan, regions=True), 1)
        t_pfc, pfc = best(partial(plan, pfc=2000, pose_sigma=(1.0, 1.0, 2.0)), 1)
        kind = "internal, " if jaw.internal else ""
        label = f"{kind}opening {jaw.max_opening:g}, pad {jaw.pad_width:g}"
        tol = f"{reg.grasps.tolerance[0]:.4g}" if len(reg.grasps) else "-"
        value = f"{pfc.grasps.pfc[0]:.3f}" if len(pfc.grasps) else "-"
        print(
            f"| {name} | {label} | {t_plain:.3f} | {t_poses:.4f} | {t_reg - t_plain:.3f} | "
            f"{t_pfc - t_plain:.3f} | {tol} | {value} |",
            flush=True,
        )
    print()
    print("(+ regions and + pfc: the plan with the extra, less the plain plan of the same run.)")
    print()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=200, help="baseline contacts timed")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", type=int, choices=(1, 2, 3, 4), help="run one part only")
    add_docs_table_option(ap)
    args = ap.parse_args()
    for k, part in enumerate((part1, part2, part3, part4), 1):
        if args.only in (None, k):
            part(args)


if __name__ == "__main__":
    run_main(main)
