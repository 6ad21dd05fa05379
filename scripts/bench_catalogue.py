"""Benchmark a catalogue build: glyph outlines with known moved, turned and mirrored copies.

The catalogue: the outlines of the glyphs of every font matplotlib ships (letters, digits,
punctuation; the largest piece of each), kept only when they are certainly different parts
(no other kept glyph has the same area, perimeter and vertex count, which a rigid motion or a
mirror image keeps), then copies of randomly chosen ones, each translated, turned by a random
angle and translated, or mirrored, turned and translated. With ``mirror_equal`` every copy is
an alias, so the build must plan exactly the distinct glyphs and store every copy as an alias.

Prints: parts planned and aliases against the known numbers, parts/s on 1 and 2 workers (all
parts, and planned parts), the build's own overhead (its wall time minus the time inside
``plan()``, serial build, as a share of the planning time), the bytes per grasp, ``db top``
latency (median and 99th percentile over 1,000 queries of random parts, in process),
``db stats`` time, the same two on a copy
of the database repeated under new names to ``--scale-to`` grasps (default 1,000,000: the
query path of a catalogue that size), and the extrapolation to 100,000 parts on 16 cores.

    python scripts/bench_catalogue.py                    # 5,000 parts, 1,000 distinct
    python scripts/bench_catalogue.py --parts 600 --workers 1
"""

from __future__ import annotations

import argparse
import math
import shutil
import sqlite3
import string
import tempfile
import time
from pathlib import Path

import matplotlib
import numpy as np
import shapely
from _bench import add_docs_table_option, run_main
from bench_database import store_bytes
from matplotlib.font_manager import FontProperties
from matplotlib.textpath import TextPath
from shapely import affinity
from shapely.geometry import Polygon

from planargrasp import load
from planargrasp.database import GraspDatabase

CHARS = string.ascii_letters + string.digits + "#&@%?!$"


def glyph_regions():
    """Yield ``(name, polygon)``: the largest piece of every glyph of every bundled font."""
    root = Path(matplotlib.get_data_path()) / "fonts" / "ttf"
    for font in sorted(root.glob("*.ttf")):
        prop = FontProperties(fname=font)
        for ch in CHARS:
            try:
                rings = TextPath((0, 0), ch, size=100, prop=prop).to_polygons()
            except Exception:  # a font without the glyph
                continue
            rings = [r for r in rings if len(r) >= 4]
            if not rings:
                continue
            region = Polygon()
            for ring in rings:  # even-odd fill: holes are rings inside rings
                region = region.symmetric_difference(shapely.make_valid(Polygon(ring)))
            if region.is_empty:
                continue
            if region.geom_type != "Polygon":
                region = max(getattr(region, "geoms", [region]), key=lambda g: g.area)
            if region.geom_type == "Polygon" and region.area > 1.0:
                yield f"{font.stem}-{ord(ch):04x}", shapely.normalize(region)


def distinct_glyphs(n):
    """Up to ``n`` glyph polygons, pairwise certainly different (area, perimeter, vertices)."""
    seen, kept = set(), []
    for name, region in glyph_regions():
        loaded = load(region, name=name, repair=True)
        geom = loaded.geometry
        vertices = len(geom.exterior.coords) + sum(len(r.coords) for r in geom.interiors)
        key = (round(geom.area, 3), round(geom.length, 3), vertices)
        if key in seen:
            continue
        seen.add(key)
        kept.append(loaded)
        if len(kept) == n:
            break
    return kept


def copies(base, n, rng):
    """``n`` copies of random parts of ``base``: a third moved, a third turned, a third mirrored."""
    out, kinds = [], {"moved": 0, "turned": 0, "mirrored": 0}
    for i in range(n):
        src = base[int(rng.integers(len(base)))]
        g = src.geometry
        kind = ("moved", "turned", "mirrored")[i % 3]
        if kind == "mirrored":
            g = affinity.scale(g, xfact=-1.0, yfact=1.0, origin=(0, 0))
        if kind != "moved":
            g = affinity.rotate(g, float(rng.uniform(0, 360)), origin=(0, 0))
        g = affinity.translate(g, *rng.uniform(-1000, 1000, size=2))
        kinds[kind] += 1
        out.append(load(g, name=f"copy{i:05d}-{kind}-of-{src.name}"))
    return out, kinds


def build(parts, args, workers, path):
    """Build the catalogue into ``path``; return the summary, the plan() seconds and the
    driver's CPU seconds (this process: with workers, what the one writer itself does)."""
    cpu = time.process_time()
    with GraspDatabase(path) as db:
        s = db.build(parts, fingers=args.fingers, mu=args.mu, count=args.count, top=args.top,
                     workers=workers, mirror_equal=True, progress=False)  # fmt: skip
        cpu = time.process_time() - cpu
        search = sum(p["seconds"] for p in db.stats()["paramsets"])
    return s, search, cpu


def query_latency(path, names, args, rng, n=1000):
    """Seconds of ``n`` ``db.top`` queries of random parts, and of one ``db.stats``."""
    times = []
    with GraspDatabase(path, readonly=True) as db:
        db.top(names[0], fingers=args.fingers[0], mu=args.mu[0])  # warm the connection
        for _ in range(n):
            name = names[int(rng.integers(len(names)))]
            m = args.fingers[int(rng.integers(len(args.fingers)))]
            mu = args.mu[int(rng.integers(len(args.mu)))]
            t = time.perf_counter()
            db.top(name, fingers=m, mu=mu)
            times.append(time.perf_counter() - t)
        t = time.perf_counter()
        db.stats()
        stats = time.perf_counter() - t
    return np.array(times), stats


def scale_copy(path, out, grasps):
    """Copy the database at ``path`` to ``out`` and repeat its parts until it holds at least
    ``grasps`` grasps; return the names of every part in it and its grasp count.

    Each repetition ``c`` stores every part again under the key and name suffixed ``~c``,
    the planned ones with their results (the same packed grasp rows), the aliases as aliases
    of the repeated planned part: a synthetic database of the size asked for, with the same
    share of aliases, queried through the same code as a built one.
    """
    shutil.copyfile(path, out)
    con = sqlite3.connect(out)
    with con:
        have = con.execute("SELECT sum(n_grasps) FROM results WHERE status = 'ok'").fetchone()[0]
        k = con.execute("SELECT max(part_id) + 1 FROM parts").fetchone()[0]
        cols = ("status, error, message, n_grasps, candidates, force_closure, seconds, "
                "contacts_id, data, created")  # fmt: skip
        for c in range(1, math.ceil(grasps / have)):
            con.execute(
                "INSERT INTO parts (part_id, key, name, source, units, mm_per_unit, outline, "
                "alias_of, transform, bucket, loader) SELECT part_id + ?, key || ?, name || ?, "
                "source, units, mm_per_unit, outline, alias_of + ?, transform, bucket, loader "
                "FROM parts WHERE part_id < ?", (c * k, f"~{c}", f"~{c}", c * k, k)
            )  # fmt: skip
            con.execute(
                "INSERT INTO part_sources (part_id, name, source) SELECT part_id + ?, name || ?, "
                "source FROM part_sources WHERE part_id < ?", (c * k, f"~{c}", k)
            )  # fmt: skip
            con.execute(
                f"INSERT INTO results (part_id, paramset_id, {cols}) SELECT part_id + ?, "
                f"paramset_id, {cols} FROM results WHERE part_id < ?", (c * k, k)
            )  # fmt: skip
        total = con.execute("SELECT sum(n_grasps) FROM results WHERE status = 'ok'").fetchone()[0]
        names = [r[0] for r in con.execute("SELECT name FROM parts")]
    con.execute("PRAGMA journal_mode=DELETE")
    con.close()
    return names, int(total)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", type=int, default=5000, help="parts, copies included")
    ap.add_argument("--copies", type=float, default=0.8, help="share of the parts that are copies")
    ap.add_argument("--count", type=int, default=32)
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--fingers", type=int, nargs="+", default=[2, 3])
    ap.add_argument("--mu", type=float, nargs="+", default=[0.5])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scale-to", type=int, default=1_000_000, metavar="GRASPS",
                    help="also time db top and db stats on a copy repeated to this many "
                         "grasps (0: not)")  # fmt: skip
    add_docs_table_option(ap)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)

    t0 = time.perf_counter()
    n_copies = int(round(args.parts * args.copies))
    base = distinct_glyphs(args.parts - n_copies)
    n_copies = args.parts - len(base)  # fewer distinct glyphs than asked: more copies
    extra, kinds = copies(base, n_copies, rng)
    parts = base + extra
    print(
        f"catalogue: {len(parts)} parts = {len(base)} distinct glyph outlines (every font "
        f"matplotlib ships) + {n_copies} copies ({kinds['moved']} moved, {kinds['turned']} "
        f"turned, {kinds['mirrored']} mirrored), made in {time.perf_counter() - t0:.1f} s"
    )
    grid = len(args.fingers) * len(args.mu)
    print(f"grid: N = {args.count}, fingers {args.fingers}, mu {args.mu}, top {args.top}: "
          f"{grid} parameter sets; mirror_equal on")  # fmt: skip
    rates, ceiling = {}, None
    with tempfile.TemporaryDirectory() as tmp:
        for workers in args.workers:
            path = Path(tmp) / f"catalogue-{workers}.sqlite"
            s, search, driver = build(parts, args, workers, path)
            known = (s.distinct - s.aliases, s.aliases) == (len(base), n_copies)
            ok = "equal" if known else "DIFFER"
            rates[workers] = (s.parts / s.seconds, (s.distinct - s.aliases) / s.seconds)
            line = (
                f"workers {workers}: planned {s.distinct - s.aliases} of {s.distinct} "
                f"({s.aliases} aliases; known: {len(base)} planned, {n_copies} aliases: {ok}); "
                f"{s.seconds:.1f} s, {rates[workers][0]:.2f} parts/s "
                f"({rates[workers][1]:.2f} planned parts/s); {s.grasps_stored} grasps, "
                f"{s.plan_failures} plan failures"
            )
            if workers == 1:
                over = s.seconds - search
                line += (f"; overhead (load, canonical form, write: wall - plan()) {over:.2f} s "
                         f"= {100 * over / search:.1f} % of the planning time ({search:.1f} s; "
                         f"target 5 %), {100 * over / s.seconds:.1f} % of the build")  # fmt: skip
            if workers > 1:  # the one writer's own work bounds any number of workers
                ceiling = s.parts / driver
                line += (
                    f"; the driver (load, canonical form, write) used {driver:.1f} s of "
                    f"CPU: at most {ceiling:.0f} parts/s with any number of workers"
                )
            print(line)
            if workers == args.workers[0]:
                n, data, contacts = store_bytes(path)
                size = path.stat().st_size
                print(f"store: {n} grasps, grasp columns {data / n:.1f} B/grasp, contact sets "
                      f"{contacts / n:.1f} B/grasp, whole file {size / n:.0f} B/grasp "
                      f"({size / 1e6:.1f} MB)")  # fmt: skip
                names = [p.name for p in parts]
                lat, stats = query_latency(path, names, args, rng)
                print(f"db top (in process, 1,000 random parts and sets): median "
                      f"{1e3 * np.median(lat):.2f} ms, 99th percentile "
                      f"{1e3 * np.percentile(lat, 99):.2f} ms; "
                      f"db stats {1e3 * stats:.0f} ms")  # fmt: skip
                if args.scale_to:
                    big = Path(tmp) / "scaled.sqlite"
                    all_names, total = scale_copy(path, big, args.scale_to)
                    lat, stats = query_latency(big, all_names, args, rng)
                    med, p99 = 1e3 * np.median(lat), 1e3 * np.percentile(lat, 99)
                    print(f"db top on {total:,} grasps ({len(all_names):,} parts: the "
                          "catalogue repeated under new names, aliases included): median "
                          f"{med:.2f} ms, 99th percentile {p99:.2f} ms; db stats "
                          f"{1e3 * stats:.0f} ms")  # fmt: skip
                    big.unlink()
    w = min(rates)
    one, distinct = rates[w][0] / w, rates[w][1] / w
    rate = 16 * one if ceiling is None else min(16 * one, ceiling)
    bound = "" if ceiling is None else f", at most the driver's {ceiling:.0f} parts/s"
    print(f"extrapolation: 100,000 parts of this mix on 16 cores at {one:.2f} parts/s per core "
          f"(the {w}-worker rate, linear scaling assumed{bound}): {100_000 / rate / 3600:.2f} h; "
          f"100,000 distinct parts (no copies) at {distinct:.2f} planned parts/s per core: "
          f"{100_000 / (16 * distinct) / 3600:.2f} h")  # fmt: skip


if __name__ == "__main__":
    run_main(main)
