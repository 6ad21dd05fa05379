"""Benchmark `GraspDatabase.build` on glyph outlines of the fonts that ship with matplotlib.

Builds a fresh database for each worker count and prints parts per second, the share of the
build's wall time the driver spent writing SQLite, and the time inside plan() (the search).
Then the bytes per grasp of the store (the packed grasp columns, the shared contact sets, the
whole file) next to the same plans written in the schema-2 layout of planargrasp 0.5 (one
JSON record per grasp, the whole plan record per result), written here as a baseline.

    python scripts/bench_database.py                      # 200 glyphs, N=64, m=2..4, 2 mu
    python scripts/bench_database.py --parts 40 --fingers 3 --workers 1
"""

from __future__ import annotations

import argparse
import json
import sqlite3
import string
import tempfile
import time
from pathlib import Path

import matplotlib
import shapely
from _bench import add_docs_table_option, run_main
from matplotlib.font_manager import FontProperties
from matplotlib.textpath import TextPath
from shapely.geometry import Polygon

from planargrasp import load
from planargrasp.database import GraspDatabase

FONTS = ["DejaVuSans.ttf", "DejaVuSerif.ttf", "DejaVuSans-Bold.ttf", "STIXGeneral.ttf"]
CHARS = string.ascii_letters + string.digits + "#&@%?!$"


def glyph_shapes(n):
    """Return up to n glyph outlines (the largest piece of each glyph) and a skip count."""
    root = Path(matplotlib.get_data_path()) / "fonts" / "ttf"
    shapes, several = [], 0
    for font in FONTS:
        prop = FontProperties(fname=root / font)
        for ch in CHARS:
            if len(shapes) == n:
                return shapes, several
            rings = TextPath((0, 0), ch, size=100, prop=prop).to_polygons()
            rings = [r for r in rings if len(r) >= 4]
            if not rings:
                continue
            # Even-odd fill: holes are rings inside rings; TrueType rings come clockwise,
            # load() orients them.
            region = Polygon()
            for ring in rings:
                region = region.symmetric_difference(shapely.make_valid(Polygon(ring)))
            name = f"{Path(font).stem}-{ord(ch):04x}"
            shape = load(region, name=name, part="largest", repair=True)
            several += len(getattr(region, "geoms", [region])) > 1
            shapes.append(shape)
    return shapes, several


#: The schema-2 tables that held results and grasps (planargrasp 0.2 to 0.5), for the baseline.
OLD_LAYOUT = """
CREATE TABLE results (part_id INTEGER, paramset_id INTEGER, status TEXT, error TEXT,
    message TEXT, n_grasps INTEGER, candidates INTEGER, force_closure INTEGER, seconds REAL,
    record TEXT, created REAL, PRIMARY KEY (part_id, paramset_id)) WITHOUT ROWID;
CREATE TABLE grasps (part_id INTEGER, paramset_id INTEGER, rank INTEGER, epsilon REAL,
    epsilon_linf REAL, min_friction REAL, record TEXT,
    PRIMARY KEY (part_id, paramset_id, rank)) WITHOUT ROWID;
CREATE INDEX grasps_paramset_epsilon ON grasps (paramset_id, epsilon DESC);
"""


def old_layout_bytes(db, path):
    """Bytes of the results and grasps of ``db`` written in the schema-2 layout."""
    con = sqlite3.connect(path)
    con.executescript(OLD_LAYOUT)
    dumps = lambda v: json.dumps(v, sort_keys=True, separators=(",", ":"))  # noqa: E731
    pids = {}
    for part, psid, _ in db.results():
        record = db.stored(part, psid).to_json()
        pid = pids.setdefault(part["key"], len(pids) + 1)
        grasps = record.pop("grasps")
        record.pop("shape")
        st = record["stats"]
        con.execute(
            "INSERT INTO results VALUES (?, ?, 'ok', NULL, NULL, ?, ?, ?, ?, ?, 0)",
            (
                pid,
                psid,
                len(grasps),
                st["candidates"],
                st["force_closure"],
                st["seconds"],
                dumps(record),
            ),
        )
        con.executemany(
            "INSERT INTO grasps VALUES (?, ?, ?, ?, ?, ?, ?)",
            [
                (
                    pid,
                    psid,
                    g["rank"],
                    *(float(g[k]) for k in ("epsilon", "epsilon_linf", "min_friction")),
                    dumps(g),
                )
                for g in grasps
            ],
        )
    con.commit()
    con.execute("VACUUM")
    con.close()
    return Path(path).stat().st_size


def store_bytes(path):
    """``(grasps, grasp columns bytes, contact sets bytes)`` of a database."""
    con = sqlite3.connect(path)
    n, data = con.execute(
        "SELECT sum(n_grasps), sum(length(data)) FROM results WHERE status = 'ok'"
    ).fetchone()
    contacts = con.execute("SELECT coalesce(sum(length(data)), 0) FROM contact_sets").fetchone()
    con.close()
    return n, data, contacts[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", type=int, default=200)
    ap.add_argument("--count", type=int, default=64)
    ap.add_argument("--fingers", type=int, nargs="+", default=[2, 3, 4])
    ap.add_argument("--mu", type=float, nargs="+", default=[0.3, 0.6])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    add_docs_table_option(ap)
    args = ap.parse_args()

    t0 = time.perf_counter()
    shapes, several = glyph_shapes(args.parts)
    print(
        f"{len(shapes)} glyph outlines from {', '.join(FONTS)} in "
        f"{time.perf_counter() - t0:.2f} s ({several} with several pieces: kept the largest)"
    )
    print(
        f"N = {args.count}, fingers {args.fingers}, mu {args.mu}: "
        f"{len(shapes) * len(args.fingers) * len(args.mu)} plans per build"
    )
    for workers in args.workers:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "bench.sqlite"
            with GraspDatabase(path) as db:
                s = db.build(
                    shapes,
                    fingers=args.fingers,
                    mu=args.mu,
                    count=args.count,
                    workers=workers,
                    progress=False,
                )
                info = db.stats()
                search = sum(p["seconds"] for p in info["paramsets"])
                per_m = {
                    m: sum(p["seconds"] for p in info["paramsets"] if p["fingers"] == m)
                    for m in args.fingers
                }
            size = path.stat().st_size  # closed: the WAL is checkpointed into the file
            again = time.perf_counter()
            with GraspDatabase(path) as db:
                rerun = db.build(
                    shapes, fingers=args.fingers, mu=args.mu, count=args.count, progress=False
                )
            size = path.stat().st_size  # closed: the WAL is checkpointed into the file
            again = time.perf_counter() - again
            if workers == args.workers[0]:
                with GraspDatabase(path, readonly=True) as db:
                    old = old_layout_bytes(db, Path(tmp) / "schema2-layout.sqlite")
                n, data, contacts = store_bytes(path)
        print(
            f"workers {workers}: {s.parts / s.seconds:.2f} parts/s "
            f"({s.seconds:.1f} s, {s.computed} results, {s.grasps_stored} grasps, "
            f"{s.failures} failures); writing {s.write_seconds:.3f} s = "
            f"{100 * s.write_seconds / s.seconds:.2f} % of the build; plan() CPU "
            f"{search:.1f} s ("
            + ", ".join(f"m={m}: {t:.1f} s" for m, t in per_m.items())
            + f"); database {size / 1e6:.1f} MB; identical re-run {again:.2f} s, "
            f"{rerun.computed} new"
        )
        if workers == args.workers[0] and n:
            print(
                f"bytes per grasp ({n} grasps, fingers {args.fingers}): before (schema-2 "
                f"layout, JSON per grasp) {old / n:.0f} B (file {old / 1e6:.2f} MB); after: "
                f"grasp columns {data / n:.1f} B, contact sets {contacts / n:.1f} B, "
                f"whole file {size / n:.0f} B ({size / 1e6:.2f} MB)"
            )


if __name__ == "__main__":
    run_main(main)
