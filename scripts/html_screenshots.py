"""Write the README's screenshots of the HTML pages, rendered in headless Chromium.

    python scripts/html_screenshots.py   # docs/figures/report_html.png, report_compare.png,
                                         # report_db.png

The report page is ``planargrasp report shapes/gear.svg --fingers 3 --mu 0.5 --count 64 --top
10 --out gear.html``, opened from its file in an offline context, with grasp 3 selected (its
row and its drawing highlighted) and the pointer on one of its fingers (the tooltip). The
compare view is the same command with ``--compare 'fingers=2 mu=0.8'`` and a parallel jaw
(``docs/figures/report_compare.png``: its panels, its filter and its table). When
this tree has ``planargrasp db report``, the index page of a small database of the bundled
shapes (two parameter sets: 2 and 3 fingers) is shot too (``docs/figures/report_db.png``);
otherwise that page is skipped with a message. Needs Playwright (``python -m pip install
".[browser]"``) and a system Chromium.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import tempfile
from pathlib import Path

from _browser import chromium

from planargrasp.cli import main as cli

ROOT = Path(__file__).resolve().parent.parent
REPORT = ["report", "shapes/gear.svg", "--fingers", "3", "--mu", "0.5", "--count", "64",
          "--top", "10"]  # fmt: skip
COMPARE = ["--compare", "fingers=2 mu=0.8",
           "--compare", "~count fingers=2 gripper=jaw max-opening=70 pad-width=6"]  # fmt: skip
DB_SHAPES = ["shapes/gear.svg", "shapes/flange.dxf", "shapes/l-shape.wkt"]


def run(args: list[str]) -> int:
    """Run the command line quietly from the repository's root; return its exit status."""
    out = io.StringIO()
    cwd = os.getcwd()
    os.chdir(ROOT)  # so the page names its source as ``shapes/gear.svg``
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            return cli(args)
    except SystemExit as e:
        return int(e.code or 0)
    finally:
        os.chdir(cwd)


def shoot_report(browser, html: Path, png: Path, rank: int = 3) -> None:
    """Screenshot the picture, the filters and the table of ``html`` with grasp ``rank`` shown."""
    # tall enough that nothing scrolls: the boxes below are then page coordinates
    context = browser.new_context(offline=True, viewport={"width": 1100, "height": 2000})
    page = context.new_page()
    page.goto(html.resolve().as_uri())
    page.click(f"#p1-r{rank} td:nth-child(2)")
    point = page.evaluate("""rank => {
        const g = document.getElementById("p1-g" + rank), on = [];
        for (const c of g.querySelectorAll("circle.finger")) {
            const b = c.getBoundingClientRect(), x = b.x + b.width / 2, y = b.y + b.height / 2;
            if (g.contains(document.elementFromPoint(x, y))) on.push([x, y]);
        }
        on.sort((a, b) => a[0] - b[0]);
        return on.length ? on[0] : null;  // the leftmost: the tooltip opens to its right
    }""", rank)  # fmt: skip
    if point is not None:
        page.mouse.move(*point)
    top = page.locator("#p1-svg").bounding_box()
    bottom = page.locator("#p1-table").bounding_box()
    y0 = top["y"] - 8
    clip = {"x": 0, "y": y0, "width": 1100, "height": bottom["y"] + bottom["height"] + 8 - y0}
    page.screenshot(path=png, clip=clip)
    context.close()


def shoot_compare(browser, html: Path, png: Path) -> None:
    """Screenshot the compare section of ``html``: the panels, the filter and the table."""
    context = browser.new_context(offline=True, viewport={"width": 1100, "height": 2000})
    page = context.new_page()
    page.goto(html.resolve().as_uri())
    page.locator("#compare").screenshot(path=png)
    context.close()


def has_db_report() -> bool:
    """Return whether this tree's command line has ``planargrasp db report``."""
    return run(["db", "report", "--help"]) == 0


def shoot_db(browser, folder: Path, png: Path) -> None:
    """Build a small database of the bundled shapes, write its site, screenshot its index."""
    db, site = folder / "grasps.sqlite", folder / "site"
    build = ["db", "build", str(db), *DB_SHAPES, "--fingers", "2", "3", "--mu", "0.5",
             "--count", "32", "--top", "3", "--no-progress"]  # fmt: skip
    for args in (build, ["db", "report", str(db), "--out", str(site)]):
        if run(args) != 0:
            print(f"skipped the database page: planargrasp {' '.join(args)} failed")
            return
    context = browser.new_context(offline=True, viewport={"width": 1100, "height": 300})
    page = context.new_page()
    page.goto((site / "index.html").resolve().as_uri())
    page.screenshot(path=png, full_page=True)  # as tall as the page
    context.close()
    print(f"wrote {png}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures",
                    help="the folder of the PNG files (default docs/figures)")  # fmt: skip
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp, chromium() as browser:
        html = Path(tmp) / "gear.html"
        if run([*REPORT, "--out", str(html)]) != 0:
            raise SystemExit("planargrasp report failed")
        png = args.out / "report_html.png"
        shoot_report(browser, html, png)
        print(f"wrote {png}")
        both = Path(tmp) / "compare.html"
        if run([*REPORT, *COMPARE, "--out", str(both)]) != 0:
            raise SystemExit("planargrasp report --compare failed")
        png = args.out / "report_compare.png"
        shoot_compare(browser, both, png)
        print(f"wrote {png}")
        if has_db_report():
            shoot_db(browser, Path(tmp), args.out / "report_db.png")
        else:
            print("skipped the database page: this tree has no `planargrasp db report`")


if __name__ == "__main__":
    main()
