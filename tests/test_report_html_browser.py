"""Tests of the HTML report in a real browser: headless Chromium driven by Playwright.

Every test loads the page from a ``file://`` URL, as a user opens a report they were sent. The
module is skipped, with the reason, when Playwright is not installed or no Chromium is found
(``/usr/bin/chromium``, ``chromium`` or ``chromium-browser`` on ``PATH``, or the executable named
by ``PLANARGRASP_CHROMIUM``); with ``PLANARGRASP_REQUIRE_BROWSER=1`` (``.ci/run`` sets it) a
missing browser is a failure instead. One browser serves the module; each test has its own
context (offline, no state shared).
"""

import json
import os
import shutil
import struct
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import SHAPES, run_cli

import planargrasp as pg
from planargrasp.report_html import write_html_report

try:
    from playwright.sync_api import sync_playwright
except ImportError:  # the ``browser`` extra is not installed
    sync_playwright = None

#: Chromium as root in a container: no sandbox, no GPU, and none of its own network traffic
#: (without the background-networking flags it opens connections of its own).
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]  # fmt: skip

MU, COUNT, TOP = 0.5, 32, 10


def chromium_executable():
    """Return the Chromium to drive (``PLANARGRASP_CHROMIUM`` first), or None."""
    named = os.environ.get("PLANARGRASP_CHROMIUM")
    if named:
        found = shutil.which(named)
        if found is None:
            pytest.fail(f"PLANARGRASP_CHROMIUM={named!r} is not an executable", pytrace=False)
        return found
    for name in ("chromium", "chromium-browser", "/usr/bin/chromium"):
        found = shutil.which(name)
        if found:
            return found
    return None


def _missing(reason):
    if os.environ.get("PLANARGRASP_REQUIRE_BROWSER") == "1":
        pytest.fail(f"PLANARGRASP_REQUIRE_BROWSER=1 but {reason}", pytrace=False)
    pytest.skip(reason)


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium for the module."""
    if sync_playwright is None:
        _missing("Playwright is not installed (python -m pip install '.[browser]')")
    exe = chromium_executable()
    if exe is None:
        _missing("no Chromium found (apt-get install chromium, or set PLANARGRASP_CHROMIUM)")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def gear_plan():
    """The bundled gear: 32 contacts, three fingers, mu = 0.5, the best 10 grasps."""
    return pg.plan(pg.load(SHAPES / "gear.svg"), fingers=3, mu=MU, count=COUNT, top=TOP)


@pytest.fixture(scope="module")
def gear_page(gear_plan, tmp_path_factory):
    """``planargrasp report shapes/gear.svg ... --out gear.html``; its ``file://`` URL.

    The page is the command line's, and it is the page of ``gear_plan`` (the same bytes), so
    the tests compare what the browser shows with that plan's arrays and records.
    """
    folder = tmp_path_factory.mktemp("html")
    path = folder / "gear.html"
    argv = ["report", SHAPES / "gear.svg", "--fingers", "3", "--mu", MU, "--count", COUNT,
            "--top", TOP, "--out", path]  # fmt: skip
    assert run_cli(argv) == 0
    (same,) = write_html_report(gear_plan, folder / "same.html")
    assert path.read_bytes() == same.read_bytes()
    return path.resolve().as_uri()


class Watch:
    """A page in an offline context that records console messages, errors and requests."""

    def __init__(self, browser, url, **options):
        self.context = browser.new_context(offline=True, viewport={"width": 1200, "height": 900},
                                           **options)  # fmt: skip
        self.url, self.messages, self.requests = url, [], []
        self.context.route("**/*", self._route)
        self.page = self.context.new_page()
        self.page.on("console", lambda m: self.messages.append(f"{m.type}: {m.text}"))
        self.page.on("pageerror", lambda e: self.messages.append(f"pageerror: {e}"))
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.goto(url)

    def _route(self, route):
        if route.request.url == self.url:
            route.continue_()
        else:  # fail it, and the test sees it in ``requests``
            route.abort()

    def others(self):
        """Return every request other than the page's own file."""
        return [u for u in self.requests if u != self.url]

    def close(self):
        self.context.close()


@pytest.fixture
def watch(browser, gear_page):
    w = Watch(browser, gear_page)
    yield w
    w.close()


def _column(page, key):
    """Return the ranks of the visible rows, in order, and the ``data-v`` of column ``key``."""
    return page.evaluate("""key => {
        const t = document.getElementById("p1-table");
        const i = [...t.tHead.rows[0].cells].findIndex(th => th.dataset.key === key);
        return [...t.tBodies[0].rows].filter(r => !r.hidden)
            .map(r => [+r.dataset.rank, r.cells[i].dataset.v]);
    }""", key)  # fmt: skip


def _wait_text(page, selector, ok, timeout=10.0):
    """Wait until the element's text satisfies ``ok``, polled from here.

    Not ``page.wait_for_function``: its polling evaluates a string in the page, which the
    report's Content-Security-Policy (no ``unsafe-eval``) rightly refuses.
    """
    end = time.monotonic() + timeout
    while not ok(page.locator(selector).inner_text()):
        assert time.monotonic() < end, f"{selector}: {page.locator(selector).inner_text()!r}"
        page.wait_for_timeout(20)


def test_the_page_loads_with_no_console_message_and_no_request(watch):
    page = watch.page
    assert page.title() == "planargrasp report: gear"
    assert watch.messages == []
    assert watch.requests == [watch.url]  # the file itself, nothing else
    assert page.locator("#p1-table tbody tr").count() == TOP
    assert page.locator("#p1-filters").is_visible()  # the script ran and showed the filters
    assert page.locator("#p1-status").inner_text() == f"{TOP} of {TOP} grasps shown"


def test_the_watch_sees_a_request_and_a_console_error(browser, tmp_path):
    """The two checks above can fail: a page that asks for an image and logs an error."""
    path = tmp_path / "bad.html"
    path.write_text('<!DOCTYPE html><img src="http://example.invalid/x.png">'
                    '<script>console.error("boom")</script>', encoding="utf-8")  # fmt: skip
    w = Watch(browser, path.resolve().as_uri())
    try:
        assert w.others() == ["http://example.invalid/x.png"]
        assert "error: boom" in w.messages
    finally:
        w.close()


@pytest.mark.parametrize("key", ["epsilon", "epsilon_linf", "min_friction", "contacts"])
def test_clicking_a_header_sorts_by_it_then_reverses(watch, gear_plan, key):
    g = gear_plan.grasps
    if key == "contacts":  # text: the zero-padded indices
        values = [" ".join(f"{i:06d}" for i in g.indices[k]) for k in range(TOP)]
        up = sorted(range(TOP), key=lambda k: (values[k], k))
        down = sorted(range(TOP), key=lambda k: (tuple(-ord(c) for c in values[k]), k))
    else:
        values = [float(v) for v in getattr(g, key)[:TOP]]
        up = sorted(range(TOP), key=lambda k: (values[k], k))
        down = sorted(range(TOP), key=lambda k: (-values[k], k))
    head = watch.page.locator(f'#p1-table th[data-key="{key}"]')
    head.click()
    assert head.get_attribute("aria-sort") == "ascending"
    assert [r for r, _ in _column(watch.page, key)] == [k + 1 for k in up]
    head.click()
    assert head.get_attribute("aria-sort") == "descending"
    assert [r for r, _ in _column(watch.page, key)] == [k + 1 for k in down]
    assert watch.messages == []


def test_the_friction_filter_hides_the_grasps_that_need_more(watch, gear_plan):
    least = gear_plan.grasps.min_friction[:TOP]
    mu = float(np.median(least))  # some grasps hold at it, some need more
    holds = [k + 1 for k in range(TOP) if least[k] < mu]
    assert 0 < len(holds) < TOP
    page = watch.page
    page.fill("#p1-mu", repr(mu))
    assert [r for r, _ in _column(page, "rank")] == holds
    off = page.eval_on_selector_all("#p1-svg g.grasp.off", "gs => gs.map(g => +g.dataset.rank)")
    assert sorted(off) == [r for r in range(1, TOP + 1) if r not in holds]
    assert page.locator("#p1-status").inner_text() == f"{len(holds)} of {TOP} grasps shown"
    page.click("#p1-filters button[type=reset]")
    _wait_text(page, "#p1-status", lambda t: t.startswith("10 "))
    assert len(_column(page, "rank")) == TOP


def test_a_margin_threshold_hides_the_grasps_below_it(watch, gear_plan):
    eps = gear_plan.grasps.epsilon_linf[:TOP]
    t = float(np.median(eps))
    keep = [k + 1 for k in range(TOP) if eps[k] >= t]
    watch.page.fill('#p1-filters input[data-key="epsilon_linf"]', repr(t))
    assert [r for r, _ in _column(watch.page, "rank")] == keep


def _visible_finger(page, rank):
    """Return the screen point of one of grasp ``rank``'s fingers that is on top, or None."""
    return page.evaluate("""rank => {
        const g = document.getElementById("p1-g" + rank);
        for (const c of g.querySelectorAll("circle.finger")) {
            const b = c.getBoundingClientRect(), x = b.x + b.width / 2, y = b.y + b.height / 2;
            if (g.contains(document.elementFromPoint(x, y))) return [x, y];
        }
        return null;
    }""", rank)  # fmt: skip


def _marked(page, cls):
    """Return the ranks of the grasps in the picture and of the rows with class ``cls``."""
    ranks = "es => es.map(e => +e.dataset.rank)"
    return (
        page.eval_on_selector_all(f"#p1-svg g.grasp.{cls}", ranks),
        page.eval_on_selector_all(f"#p1-table tr.{cls}", ranks),
    )


def test_hovering_a_row_highlights_its_grasp_and_shows_its_numbers(watch, gear_plan):
    page, rank = watch.page, 4
    assert _marked(page, "hl") == ([], [])
    page.hover(f"#p1-r{rank} td:nth-child(3)")
    assert _marked(page, "hl") == ([rank], [rank])
    opacity = page.eval_on_selector(f"#p1-g{rank}", "g => getComputedStyle(g).opacity")
    faint = page.eval_on_selector("#p1-g5", "g => getComputedStyle(g).opacity")
    assert (float(opacity), float(faint)) == (1.0, pytest.approx(0.16))
    tip = page.locator("#p1-tip")
    assert tip.is_visible()
    x, y = gear_plan.grasps.points[rank - 1][0]
    assert tip.inner_text().startswith(f"grasp #{rank}, force-closure\nfinger 1: (")
    assert f"{x:.5g}"[:4] in tip.inner_text() and f"{y:.5g}"[:4] in tip.inner_text()
    page.mouse.move(1, 1)
    assert _marked(page, "hl") == ([], []) and not tip.is_visible()


def test_hovering_a_grasp_in_the_picture_highlights_its_row(watch):
    page = watch.page
    for rank in range(2, TOP + 1):  # the first grasp with a finger drawn on top
        point = _visible_finger(page, rank)
        if point is not None:
            break
    assert point is not None
    page.mouse.move(*point)
    assert _marked(page, "hl") == ([rank], [rank])


def _grasps_on_top(page, count):
    """Return ``count`` ranks (after the best) with a finger drawn on top, and their points."""
    found = []
    for rank in range(2, TOP + 1):
        point = _visible_finger(page, rank)
        if point is not None:
            found.append((rank, point))
        if len(found) == count:
            return found
    raise AssertionError(f"fewer than {count} grasps with a finger on top")


def test_leaving_a_grasp_in_the_picture_clears_its_highlight_and_tooltip(watch):
    """Entering one grasp after another marks one at a time; leaving the picture none."""
    page, tip = watch.page, watch.page.locator("#p1-tip")
    found = _grasps_on_top(page, 3)
    for rank, point in found:
        page.mouse.move(1, 1)
        assert _marked(page, "hl") == ([], []) and not tip.is_visible()
        page.mouse.move(*point)
        assert _marked(page, "hl") == ([rank], [rank])
        assert tip.is_visible() and tip.inner_text().startswith(f"grasp #{rank},")
        assert page.get_attribute("#p1-top-hl", "href") == f"#p1-g{rank}"  # drawn on top
    page.mouse.move(1, 1)
    assert page.get_attribute("#p1-top-hl", "href") is None
    assert _marked(page, "hl") == ([], []) and not tip.is_visible()
    assert watch.messages == []


def test_clicking_a_grasp_in_the_picture_selects_it_and_copy_copies_it(
    browser, gear_page, gear_plan
):
    w = Watch(browser, gear_page, permissions=["clipboard-read", "clipboard-write"])
    try:
        page = w.page
        (rank, point), (other, there) = _grasps_on_top(page, 2)
        page.mouse.click(*point)
        assert _marked(page, "sel") == ([rank], [rank])
        assert page.locator("#p1-detail").inner_text().startswith(f"grasp #{rank},")
        page.mouse.click(*there)  # another grasp: it is selected instead
        assert _marked(page, "sel") == ([other], [other])
        page.click("#p1-copy")
        _wait_text(page, "#p1-copied", lambda t: t != "")
        assert json.loads(page.evaluate("navigator.clipboard.readText()")) == _record(
            gear_plan, other
        )
        page.mouse.click(*_visible_finger(page, other))  # again (the page scrolled): unselected
        assert _marked(page, "sel") == ([], []) and page.locator("#p1-copy").is_disabled()
        assert w.messages == []
    finally:
        w.close()


def test_clicking_a_row_selects_its_grasp(watch):
    page = watch.page
    page.click("#p1-r3 td:nth-child(2)")
    assert _marked(page, "sel") == ([3], [3])
    assert page.locator("#p1-detail").inner_text().startswith("grasp #3,")
    page.click("#p1-r7 td:nth-child(2)")
    assert _marked(page, "sel") == ([7], [7])
    page.click("#p1-r7 td:nth-child(2)")  # again: unselected
    assert _marked(page, "sel") == ([], [])
    assert page.locator("#p1-copy").is_disabled()


def _record(plan, rank):
    """Grasp ``rank``'s record from ``Plan.to_json()``, as JSON reads it back."""
    return json.loads(json.dumps(plan.to_json()["grasps"][rank - 1], allow_nan=False))


def test_copy_puts_the_grasps_record_on_the_clipboard(browser, gear_page, gear_plan):
    w = Watch(browser, gear_page, permissions=["clipboard-read", "clipboard-write"])
    try:
        page = w.page
        page.click("#p1-r2 td:nth-child(2)")
        page.click("#p1-copy")
        _wait_text(page, "#p1-copied", lambda t: t != "")
        assert page.locator("#p1-copied").inner_text() == "copied"
        text = page.evaluate("navigator.clipboard.readText()")
        assert json.loads(text) == _record(gear_plan, 2)
        assert w.messages == []
    finally:
        w.close()


#: Before the page's script: no ``navigator.clipboard``, and a ``copy`` listener that keeps
#: what the fallback (a selected textarea and ``execCommand("copy")``) copies.
NO_CLIPBOARD = """
Object.defineProperty(Navigator.prototype, "clipboard", {get: () => undefined});
window.__copied = [];
document.addEventListener("copy", e => window.__copied.push(e.target.value));
"""


def test_copy_without_the_clipboard_api_uses_the_fallback(browser, gear_page, gear_plan):
    w = Watch(browser, "about:blank")
    try:
        page = w.page
        page.add_init_script(NO_CLIPBOARD)
        w.url = gear_page
        page.goto(gear_page)
        assert page.evaluate("navigator.clipboard") is None
        page.click("#p1-r5 td:nth-child(2)")
        page.click("#p1-copy")
        copied = page.evaluate("window.__copied")
        assert len(copied) == 1 and json.loads(copied[0]) == _record(gear_plan, 5)
        assert page.locator("#p1-copied").inner_text() == "copied"
    finally:
        w.close()


def test_without_javascript_the_picture_and_the_table_are_there(browser, gear_page):
    w = Watch(browser, gear_page, java_script_enabled=False)
    try:
        page = w.page
        assert page.locator("#p1-svg").is_visible()
        assert page.locator("#p1-svg g.grasp").count() == TOP
        assert page.locator("#p1-table tbody tr").count() == TOP
        assert page.locator("#p1-r1").is_visible() and page.locator("#p1-r10").is_visible()
        assert not page.locator("#p1-filters").is_visible()  # it needs the script
        assert not page.locator("#p1-copy").is_visible()
        page.click("#p1-r6 a")  # the rank links to its grasp, which the style highlights
        opacity = page.eval_on_selector("#p1-g6", "g => getComputedStyle(g).opacity")
        assert float(opacity) == 1.0
        assert w.others() == [] and w.messages == []
    finally:
        w.close()


def _png_size(path: Path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def _share(image, rgb):
    """Return the share of the image's pixels within 3 levels of colour ``rgb`` (0-255)."""
    pixels = np.round(image[..., :3] * 255)
    return float(np.mean(np.all(np.abs(pixels - rgb) <= 3, axis=-1)))


def test_a_screenshot_of_the_page_and_of_its_picture(watch, tmp_path):
    import matplotlib.image as mpimg

    page = watch.page
    page.hover("#p1-r2 td:nth-child(3)")
    full, svg = tmp_path / "report.png", tmp_path / "picture.png"
    page.screenshot(path=full, full_page=True)
    width, height = _png_size(full)
    assert width == 1200 and height >= page.evaluate("document.body.scrollHeight")
    box = page.locator("#p1-svg").bounding_box()
    page.locator("#p1-svg").screenshot(path=svg)
    w, h = _png_size(svg)  # the box is fractional: the image is a pixel either way
    assert abs(w - box["width"]) <= 1 and abs(h - box["height"]) <= 1
    picture, whole = mpimg.imread(svg), mpimg.imread(full)
    assert _share(picture, (0xDB, 0xEA, 0xFE)) > 0.05  # the part's fill
    assert _share(picture, (0xDC, 0x26, 0x26)) > 0  # fingers drawn strongly: red
    assert _share(whole, (0xFE, 0xF3, 0xC7)) > 0  # the hovered row's background


def test_two_plans_on_one_page_work_apart(browser, gear_plan, tmp_path):
    bar = pg.load([(-50, -20), (50, -20), (50, 20), (-50, 20)], source_units="mm", name="bar")
    jaw = pg.plan(bar, gripper=pg.ParallelJaw(max_opening=60, pad_width=8), fingers=2, top=4)
    (path,) = write_html_report([gear_plan, jaw], tmp_path / "two.html")
    w = Watch(browser, path.resolve().as_uri())
    try:
        page = w.page
        assert page.locator("section.plan").count() == 2 and w.messages == []
        for _ in range(2):  # descending
            page.click('#p2-table th[data-key="jaw_opening"]')
        opening = [float(v) for v in jaw.grasps.jaw_opening]
        down = sorted(range(len(opening)), key=lambda k: (-opening[k], k))
        ranks = "rs => rs.map(r => +r.dataset.rank)"
        assert down != sorted(down)  # the clicks change the order
        assert page.eval_on_selector_all("#p2-table tbody tr", ranks) == [k + 1 for k in down]
        assert [r for r, _ in _column(page, "rank")] == list(range(1, TOP + 1))  # p1 unsorted
        assert not page.locator("#p2-g2 path.jaw-open").is_visible()
        page.hover("#p2-r2 td:nth-child(3)")
        assert page.eval_on_selector_all(".hl", "es => es.map(e => e.id)") == ["p2-g2", "p2-r2"]
        # the open jaws (dashed) come with the highlight, of this grasp only
        assert page.locator("#p2-g2 path.jaw-open").is_visible()
        assert not page.locator("#p2-g3 path.jaw-open").is_visible()
    finally:
        w.close()


def test_the_compare_view_draws_every_plan_at_one_scale(browser, gear_plan, tmp_path):
    """Side by side, a millimetre is as long in every panel: the same rendered px per unit."""
    jaw = pg.plan(gear_plan.shape, fingers=2, gripper=pg.ParallelJaw(150.0, pad_width=10.0),
                  mu=MU, top=3)  # fmt: skip
    two = pg.plan(gear_plan.shape, fingers=2, mu=0.8, count=COUNT, top=3)
    (path,) = write_html_report([gear_plan, jaw, two], tmp_path / "c.html", compare=True)
    w = Watch(browser, path.resolve().as_uri())
    try:
        panels = w.page.evaluate("""() => [...document.querySelectorAll("svg.panel")].map(s => {
            const b = s.getBoundingClientRect(), v = s.viewBox.baseVal;
            return [b.width / v.width, b.height / v.height, v.x, v.y, v.width, v.height];
        })""")
        assert w.messages == [] and w.others() == []
    finally:
        w.close()
    assert len(panels) == 3
    scales = [min(p[0], p[1]) for p in panels]  # px per part unit (the viewBox is fitted)
    assert max(scales) - min(scales) <= 1e-9 * max(scales)
    assert len({tuple(p[2:]) for p in panels}) == 1  # and the same stretch of the plane


def _site(tmp_path):
    folder = tmp_path / "parts"
    folder.mkdir()
    for name in ("gear.svg", "l-shape.wkt", "plate-with-hole.wkt"):
        shutil.copy(SHAPES / name, folder / name)
    db, site = tmp_path / "g.sqlite", tmp_path / "site"
    assert run_cli(["db", "build", db, *sorted(folder.iterdir()), "--source-units", "mm",
                    "--fingers", 3, "--mu", 0.3, 0.8, "--count", 16, "--top", 3,
                    "--workers", 1, "--no-progress"]) == 0  # fmt: skip
    assert run_cli(["db", "report", db, "--out", site]) == 0
    return site


def test_the_database_index_sorts_filters_and_links(browser, tmp_path):
    site = _site(tmp_path)
    w = Watch(browser, (site / "index.html").resolve().as_uri())
    try:
        page = w.page
        names = lambda: page.eval_on_selector_all(  # noqa: E731
            "#index-table tbody tr:not([hidden])", "rs => rs.map(r => r.cells[1].dataset.v)"
        )
        assert w.messages == [] and w.others() == []
        assert sorted(names()) == ["gear", "l-shape", "plate-with-hole"]
        head = page.locator('#index-table th[data-key="area"]')
        head.click()
        areas = page.eval_on_selector_all("#index-table tbody tr",
                                          "rs => rs.map(r => +r.cells[3].dataset.v)")  # fmt: skip
        assert areas == sorted(areas)
        page.fill("#index-filter", "pl")
        assert names() == ["plate-with-hole"]
        page.fill("#index-filter", "")
        best = page.eval_on_selector_all("#index-table tbody tr",
                                         "rs => rs.map(r => +r.cells[4].dataset.v)")  # fmt: skip
        cut = sorted(best)[1]
        page.fill("#index-min", repr(cut))  # a best margin at least this, in any set
        assert len(names()) >= 2
        page.fill("#index-min", "")
        href = page.locator("#index-table a", has_text="l-shape").first.get_attribute("href")
        assert w.messages == []
    finally:
        w.close()
    # the link is relative and opens the part's own page from the file system
    assert href.startswith("parts/") and (site / href).is_file()
    w = Watch(browser, (site / href).resolve().as_uri())
    try:
        assert w.messages == [] and w.others() == []
        assert w.page.locator("table.grasps").count() == 2  # one section per parameter set
        back = w.page.locator("a", has_text="every part").first.get_attribute("href")
        assert (site / href).parent.joinpath(back).resolve() == (site / "index.html").resolve()
    finally:
        w.close()


def _shown(page, selector):
    """Return the ids of the elements ``selector`` that are shown (none of them hidden)."""
    return page.eval_on_selector_all(selector, "es => es.filter(e => !e.hidden).map(e => e.id)")


def test_the_fingers_and_gripper_filter_hides_the_other_plans(browser, gear_plan, tmp_path):
    """Compare view: the panels, the table's rows and the sections of the other plans."""
    jaw = pg.plan(gear_plan.shape, fingers=2, gripper=pg.ParallelJaw(150.0, pad_width=10.0),
                  mu=MU, top=3)  # fmt: skip
    two = pg.plan(gear_plan.shape, fingers=2, mu=0.8, count=COUNT, top=3)
    plans = [gear_plan, jaw, two]  # 3 fingers and points, 2 and a jaw, 2 and points
    (path,) = write_html_report(plans, tmp_path / "c.html", compare=True)
    w = Watch(browser, path.resolve().as_uri())
    try:
        page = w.page
        every = (["c1-panel", "c2-panel", "c3-panel"], ["c1-row", "c2-row", "c3-row"],
                 ["p1-plan", "p2-plan", "p3-plan"])  # fmt: skip
        seen = lambda: (_shown(page, "figure.panel"), _shown(page, "#compare-table tbody tr"),  # noqa: E731
                        _shown(page, "section.plan"))  # fmt: skip
        assert seen() == every
        hands = page.eval_on_selector_all("#plans-gripper option", "os => os.map(o => o.value)")
        assert hands == ["", jaw.params.gripper.describe("mm"), "points"]
        page.select_option("#plans-fingers", "2")
        assert seen() == tuple(e[1:] for e in every)
        assert page.locator("#plans-count").inner_text() == "2 of 3 plans shown"
        page.select_option("#plans-gripper", "points")
        assert seen() == tuple(e[2:] for e in every)
        page.select_option("#plans-fingers", "3")
        assert seen() == tuple(e[:1] for e in every)
        page.select_option("#plans-gripper", hands[1])  # no jaw plan of three fingers
        assert seen() == ([], [], [])
        assert page.locator("#plans-count").inner_text() == "0 of 3 plans shown"
        page.select_option("#plans-fingers", "")
        page.select_option("#plans-gripper", "")
        assert seen() == every
        assert w.messages == [] and w.others() == []
    finally:
        w.close()


def test_the_database_filters_its_parameter_sets_by_fingers(browser, tmp_path):
    """The index hides the other sets' columns; a part's page the other sets' sections."""
    folder = tmp_path / "parts"
    folder.mkdir()
    for name in ("l-shape.wkt", "plate-with-hole.wkt"):
        shutil.copy(SHAPES / name, folder / name)
    db, site = tmp_path / "g.sqlite", tmp_path / "site"
    assert run_cli(["db", "build", db, *sorted(folder.iterdir()), "--source-units", "mm",
                    "--fingers", 2, 3, "--mu", 0.5, "--count", 12, "--top", 2,
                    "--workers", 1, "--no-progress"]) == 0  # fmt: skip
    assert run_cli(["db", "report", db, "--out", site]) == 0
    w = Watch(browser, (site / "index.html").resolve().as_uri())
    cells = """k => [...document.querySelectorAll("#index-table tr")].map(r =>
        [...r.cells].filter(c => !c.hidden).length)"""
    try:
        page = w.page
        keys = "hs => hs.filter(h => !h.hidden).map(h => h.dataset.key)"
        assert page.eval_on_selector_all("#index-table th", keys) == [
            "thumb",
            "name",
            "units",
            "area",
            "set-1",
            "set-2",
            "status",
        ]
        page.select_option("#plans-fingers", "3")
        assert page.eval_on_selector_all("#index-table th", keys) == [
            "thumb",
            "name",
            "units",
            "area",
            "set-2",
            "status",
        ]
        assert set(page.evaluate(cells, 0)) == {6}  # every row lost the same column
        assert page.locator("#plans-count").inner_text() == "1 of 2 parameter sets shown"
        # a best margin at least: of the sets shown only
        best3 = page.eval_on_selector_all("#index-table tbody tr",
                                          "rs => rs.map(r => +r.cells[5].dataset.v)")  # fmt: skip
        page.fill("#index-min", repr(max(best3) + 1e-9))
        assert page.locator("#index-count").inner_text() == "0 of 2 parts shown"
        assert w.messages == []
    finally:
        w.close()
    w = Watch(browser, (site / "parts" / "l-shape.html").resolve().as_uri())
    try:
        page = w.page
        assert _shown(page, "section.plan") == ["p1-plan", "p2-plan"]
        page.select_option("#plans-fingers", "3")
        assert _shown(page, "section.plan") == ["p2-plan"]
        assert page.locator("#p2-plan h1").inner_text().startswith("l-shape: parameter set 2")
        assert w.messages == [] and w.others() == []
    finally:
        w.close()


def test_a_jaw_region_shows_with_its_grasp_and_in_the_tooltip(browser, tmp_path):
    import re

    bar = pg.load([(-50, -20), (50, -20), (50, 20), (-50, 20)], source_units="mm", name="bar")
    plan = pg.plan(bar, gripper=pg.ParallelJaw(max_opening=60, pad_width=8), fingers=2, top=3,
                   regions=True)  # fmt: skip
    (path,) = write_html_report(plan, tmp_path / "r.html")
    w = Watch(browser, path.resolve().as_uri())
    try:
        page = w.page
        assert not page.locator("#p1-g2 path.jaw-band").is_visible()
        page.hover("#p1-r2 td:nth-child(3)")
        assert page.locator("#p1-g2 path.jaw-band").is_visible()
        assert page.locator("#p1-g2 path.jaw-ray").is_visible()
        assert not page.locator("#p1-g3 path.jaw-band").is_visible()
        line = [s for s in page.locator("#p1-tip").inner_text().split("\n")
                if s.startswith("certified offsets ")]  # fmt: skip
        got = re.fullmatch(r"certified offsets (\S+) to (\S+) mm, angles (\S+) to (\S+) deg",
                           line[0])  # fmt: skip
        region = plan.to_json()["grasps"][1]["jaw_region"]
        want = [*region["offset"], *region["angle_deg"]]
        assert [float(x) for x in got.groups()] == pytest.approx(want, rel=1e-4, abs=1e-9)
        page.mouse.move(1, 1)
        assert not page.locator("#p1-g2 path.jaw-band").is_visible()
        assert w.messages == []
    finally:
        w.close()
