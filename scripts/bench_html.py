"""Benchmark the HTML report in headless Chromium: its size and its time to first paint.

The page is the report of 50 grasps of a 400-vertex part (the wavy outline of
``tests/test_report_html.py``, three fingers, mu = 0.5, 40 contacts), and the bundled gear's
report (10 grasps) as a small one. Each page is opened from its file in a fresh offline
context, ``--runs`` times (interleaved, after one warm-up opening); the first contentful
paint (``performance.getEntriesByType('paint')``) and the load event (navigation timing) are
in ms from the navigation's start. Baselines in the same run and the same browser: a
one-paragraph page, and the same report with JavaScript disabled (what the script costs).

    python scripts/bench_html.py            # 7 runs each
    python scripts/bench_html.py --runs 15
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from _bench import add_docs_table_option, run_main
from _browser import chromium

import planargrasp as pg
from planargrasp.report_html import PartEntry, index_html, write_html_report

ROOT = Path(__file__).resolve().parent.parent

TIMES = """() => {
    const paint = performance.getEntriesByType("paint")
        .find(e => e.name === "first-contentful-paint");
    const nav = performance.getEntriesByType("navigation")[0];
    return paint && nav.loadEventEnd > 0 ? [paint.startTime, nav.loadEventEnd] : null;
}"""


def wavy_400():
    """The 400-vertex outline of the size test, 100 mm across."""
    t = np.linspace(0.0, 2 * np.pi, 400, endpoint=False)
    r = 50 + 6 * np.sin(7 * t) + 2 * np.cos(13 * t)
    return pg.load(np.c_[r * np.cos(t), r * np.sin(t)], name="wavy-400", source_units="mm")


def index_500(path: Path) -> Path:
    """Write the index page of 500 parts (400-vertex outlines, 4 parameter sets) to ``path``.

    The entries are made up (planning 500 parts is the database benchmark's job): what the
    page costs depends on its rows, thumbnails and margins, not on where they came from.
    """
    rng = np.random.default_rng(0)
    shape = wavy_400()
    paramsets = [{"paramset_id": k, "fingers": 2 + k % 2,
                  "options": f"fingers={2 + k % 2} mu=0.{k + 2}"} for k in range(1, 5)]  # fmt: skip
    entries = []
    for k in range(500):
        failed = {3: "InputError: a plan that failed"} if k % 50 == 0 else {}
        margins = {j: float(rng.uniform(0, 0.6)) for j in (1, 2, 4)} | (
            {} if failed else {3: float("nan")}
        )
        entries.append(PartEntry(f"part-{k:03d}", f"{k:032x}", "mm", shape.area,
                                 f"parts/part-{k:03d}.html", shape,
                                 rng.uniform(-50, 50, (3, 2)), margins, failed))  # fmt: skip
    path.write_text(index_html(entries, paramsets, title="500 parts"), encoding="utf-8")
    return path


def opened(browser, path: Path, js: bool = True):
    """Open ``path`` in a fresh context; return its (first contentful paint, load end), ms."""
    context = browser.new_context(offline=True, java_script_enabled=js,
                                  viewport={"width": 1200, "height": 900})  # fmt: skip
    page = context.new_page()
    page.goto(path.resolve().as_uri())
    deadline = time.monotonic() + 30
    # page.evaluate works with the page's script disabled too (wait_for_function timed out)
    while (times := page.evaluate(TIMES)) is None:
        if time.monotonic() > deadline:
            raise SystemExit(f"no first contentful paint of {path.name} in 30 s")
        time.sleep(0.02)
    context.close()
    return times


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7, help="openings per page (default 7)")
    add_docs_table_option(ap)
    args = ap.parse_args()
    if args.runs < 1:
        ap.error("--runs must be at least 1")
    big = pg.plan(wavy_400(), fingers=3, mu=0.5, count=40, top=50)
    gear = pg.plan(pg.load(ROOT / "shapes" / "gear.svg"), fingers=3, mu=0.5, count=64, top=10)
    assert len(big.grasps) == 50 and len(big.shape.parts[0].exterior.coords) == 401
    with tempfile.TemporaryDirectory() as tmp, chromium() as browser:
        tmp = Path(tmp)
        blank = tmp / "blank.html"
        blank.write_text("<!DOCTYPE html><html><body><p>planargrasp</p></body></html>\n",
                         encoding="utf-8")  # fmt: skip
        (big_html,) = write_html_report(big, tmp / "wavy-400.html")
        (gear_html,) = write_html_report(gear, tmp / "gear.html")
        cases = [
            ("one-paragraph page (baseline)", blank, True),
            ("50 grasps, 400 vertices, no JavaScript (baseline)", big_html, False),
            ("50 grasps, 400 vertices", big_html, True),
            ("gear, 10 grasps", gear_html, True),
            ("database index, 500 parts (db report)", index_500(tmp / "index.html"), True),
        ]
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
        print(f"## HTML report in headless Chromium {browser.version}, {args.runs} runs each "
              f"(load average {load:.1f} on {os.cpu_count()} CPUs at the start)")  # fmt: skip
        print("| page | size [bytes] | first contentful paint [ms] median (min) "
              "| load end [ms] median (min) |")  # fmt: skip
        print("|---|---:|---:|---:|")
        for _, path, js in cases:  # a first opening of each, not counted (warm-up)
            opened(browser, path, js)
        runs = {name: [] for name, _, _ in cases}
        for _ in range(args.runs):  # interleaved: a change of the machine's load hits all
            for name, path, js in cases:
                runs[name].append(opened(browser, path, js))
        for name, path, _ in cases:
            fcp, load = ([r[i] for r in runs[name]] for i in (0, 1))
            ms = [f"{statistics.median(x):.0f} ({min(x):.0f})" for x in (fcp, load)]
            print(f"| {name} | {path.stat().st_size:,} | {ms[0]} | {ms[1]} |")


if __name__ == "__main__":
    run_main(main)
