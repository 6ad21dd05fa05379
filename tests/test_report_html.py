"""Tests of the HTML report: self-contained, the same bytes, small, its table and its picture."""

import json
import math
import re
import warnings
from html.parser import HTMLParser

import numpy as np
import pytest
from helpers import SHAPES, bundled, run_cli

import planargrasp as pg
from planargrasp.errors import InputError
from planargrasp.report import report_format, write_report
from planargrasp.report_html import html_report, write_html_report
from planargrasp.report_html._svg import Numbers, nice_length
from planargrasp.report_html._table import value_text
from planargrasp.tasks import Task

SVG_NS = 'xmlns="http://www.w3.org/2000/svg"'  # a namespace name, not a request

#: What would make a browser ask the network for something.
REQUESTS = ("http://", "https://", "//cdn", "<link", 'src="http', "src=", "@import", "url(",
            "fetch(", "XMLHttpRequest", "<iframe", "<img")  # fmt: skip


def _polygon(n=400):
    """A wavy 400-vertex outline, 100 mm across."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    r = 50 + 6 * np.sin(7 * t) + 2 * np.cos(13 * t)
    return pg.load(np.c_[r * np.cos(t), r * np.sin(t)], name="wavy-400", source_units="mm")


@pytest.fixture(scope="module")
def big_plan():
    """50 grasps of a 400-vertex part."""
    shape = _polygon()
    assert len(shape.parts[0].exterior.coords) - 1 == 400
    plan = pg.plan(shape, fingers=3, mu=0.5, count=40, top=50)
    assert len(plan.grasps) == 50
    return plan


@pytest.fixture(scope="module")
def jaw_plan():
    sq = pg.load([(-50, -20), (50, -20), (50, 20), (-50, 20)], source_units="mm", name="bar")
    return pg.plan(sq, gripper=pg.ParallelJaw(max_opening=60, pad_width=8), fingers=2, top=4)


@pytest.fixture(scope="module")
def tips_plan():
    """Fingertips, certified regions, a probability of closure and a task."""
    task = Task(mass=0.1, gravity=(0, -1))
    return pg.plan(pg.load(bundled("flange.dxf")), fingers=3, mu=0.5, count=20, top=4,
                   gripper=pg.Fingertips(2.0), regions=True, pfc=50, task=task)  # fmt: skip


class _Page(HTMLParser):
    """The table's header keys and its rows (``data-v`` and text of each cell)."""

    def __init__(self):
        super().__init__()
        self.keys, self.rows, self.groups, self.cell = [], [], [], None
        self.scripts = 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "th" and "data-key" in a:
            self.keys.append(a["data-key"])
        elif tag == "tr" and a.get("data-rank"):
            self.rows.append([])
        elif tag == "td" and self.rows and "data-v" in a:
            self.cell = [a["data-v"], ""]
            self.rows[-1].append(self.cell)
        elif tag == "g" and "grasp" in a.get("class", "").split():
            self.groups.append((a["id"], a["data-rank"]))
        elif tag == "script":
            self.scripts += 1

    def handle_endtag(self, tag):
        if tag == "td":
            self.cell = None

    def handle_data(self, data):
        if self.cell is not None:
            self.cell[1] += data


def _parse(text):
    page = _Page()
    page.feed(text)
    return page


def _table(page):
    return [dict(zip(page.keys, row, strict=True)) for row in page.rows]


@pytest.mark.parametrize("name", ["small_plan", "big_plan", "jaw_plan", "tips_plan"])
def test_the_page_asks_the_network_for_nothing(name, request):
    text = html_report(request.getfixturevalue(name))
    assert text.count(SVG_NS) == 1
    rest = text.replace(SVG_NS, "")
    assert [r for r in REQUESTS if r in rest] == []
    assert "Content-Security-Policy" in text and "default-src 'none'" in text


def test_two_writes_give_the_same_bytes_and_leave_no_temporary_file(tips_plan, tmp_path):
    a, b = tmp_path / "a.html", tmp_path / "b.html"
    assert write_html_report(tips_plan, a) == [a]
    write_report(tips_plan, b)  # the same writer, chosen by the suffix
    assert a.read_bytes() == b.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.html", "b.html"]


def test_50_grasps_of_a_400_vertex_part_stay_under_300_kb(big_plan, tmp_path):
    (path,) = write_html_report(big_plan, tmp_path / "big.html")
    size = path.stat().st_size
    print(f"HTML report, 50 grasps of a 400-vertex part: {size} bytes")
    assert size <= 300_000
    page = _parse(path.read_text(encoding="utf-8"))
    assert len(page.rows) == len(page.groups) == 50


def test_the_table_has_a_row_per_grasp_with_its_numbers(tips_plan):
    g = tips_plan.grasps
    page = _parse(html_report(tips_plan))
    assert {"rank", "epsilon", "epsilon_linf", "min_friction", "tolerance", "pfc",
            "required_force", "normal_tolerance"} <= set(page.keys)  # fmt: skip
    rows = _table(page)
    assert len(rows) == len(g)
    for k, row in enumerate(rows):
        assert row["rank"] == [str(k + 1), str(k + 1)]
        assert row["contacts"][1] == " ".join(map(str, g.indices[k]))
        assert row["contacts"][0] == " ".join(f"{i:06d}" for i in g.indices[k])  # sorts as text
        for key in ("epsilon", "epsilon_linf", "min_friction", "tolerance", "pfc",
                    "required_force"):  # fmt: skip
            assert float(row[key][0]) == getattr(g, key)[k]  # exact: repr round-trips
        assert row["epsilon"][1] == f"{g.epsilon[k]:.4g}"


def test_least_friction_reads_0_plus_as_the_command_line_prints_it(jaw_plan):
    rows = _table(_parse(html_report(jaw_plan)))
    assert rows, "the bar has jaw grasps"
    assert rows[0]["min_friction"] == ["0.0", "0+"]  # parallel faces: any friction > 0
    assert {"jaw_x", "jaw_y", "jaw_theta", "jaw_opening"} <= set(rows[0])
    assert float(rows[0]["jaw_opening"][0]) == jaw_plan.grasps.jaw_opening[0]


def test_the_picture_has_a_group_per_grasp_and_draws_the_gripper(jaw_plan, tips_plan):
    for plan, what, per in ((jaw_plan, 'class="jaw"', 2), (tips_plan, 'class="tip"', 3)):
        text = html_report(plan, top=3)
        page = _parse(text)
        assert page.groups == [(f"p1-g{k}", str(k)) for k in (1, 2, 3)]
        assert text.count(what) == 3 * per
        assert text.count('class="cone"') == 3
    assert 'class="region"' in html_report(tips_plan)
    svg = re.search(r"<svg[^>]*>", html_report(jaw_plan)).group(0)
    assert 'viewBox="' in svg
    assert 'transform="matrix(1 0 0 -1 0 0)"' in html_report(jaw_plan)  # y up


def _rings(d):
    """The closed rings of a path ``M x,y L x,y ... Z``, as arrays of points."""
    return [np.array([[float(v) for v in q.split(",")] for q in ring.split("L")])
            for ring in re.findall(r"M([^MZ]+)Z", d)]  # fmt: skip


@pytest.mark.parametrize("internal", [False, True])
def test_the_open_jaws_are_drawn_where_they_come_down(jaw_plan, internal):
    """Dashed pads, ``descent_opening`` apart about the jaw's centre, across its axis."""
    plan = jaw_plan
    if internal:
        import shapely

        ring = pg.load(shapely.Polygon([(-50, -20), (50, -20), (50, 20), (-50, 20)],
                                       [[(-30, -10), (30, -10), (30, 10), (-30, 10)]]),
                       source_units="mm", name="ring")  # fmt: skip
        grip = pg.ParallelJaw(max_opening=50, min_opening=4, pad_width=6, internal=True,
                              finger_thickness=3)  # fmt: skip
        # one way to hold the ring from inside: its placements, slid along the hole's walls
        plan = pg.plan(ring, gripper=grip, fingers=2, top=3, all_placements=True)
    g, grip, size = plan.grasps, plan.params.gripper, plan.shape.size
    assert len(g) >= 2
    text = html_report(plan)
    assert text.count('class="jaw-open"') == len(g)
    width = grip.max_opening if not internal else max(grip.min_opening, 2 * grip.finger_thickness)
    half_w = max(grip.pad_width, 0.02 * size) / 2  # drawn at least 2 % of the size wide
    back = max(grip.finger_thickness, 0.04 * size)  # and 4 % thick
    for k in range(len(g)):
        group = re.search(rf'<g class="grasp[^"]*" id="p1-g{k + 1}".*?</g>', text).group(0)
        d = re.search(r'<path class="jaw-open" d="([^"]+)"', group).group(1)
        th = g.jaw_theta[k]
        u, v = np.array([np.cos(th), np.sin(th)]), np.array([-np.sin(th), np.cos(th)])
        h = width / 2
        want = []
        # jaw A's face at -h, B's at +h; the backs outwards (internal: towards the centre)
        spans = ((-h, -h + back), (h - back, h)) if internal else ((-h - back, -h), (h, h + back))
        for lo, hi in spans:
            a, b = g.jaw_center[k] + lo * u, g.jaw_center[k] + hi * u
            want.append(np.array([a + half_w * v, b + half_w * v, b - half_w * v, a - half_w * v]))
        got = _rings(d)
        assert len(got) == 2
        for w_ring, g_ring in zip(want, got, strict=True):
            np.testing.assert_allclose(g_ring, w_ring, atol=1e-4 * size)
    legend = re.search(r'<p class="legend">(.*?)</p>', text).group(1)
    assert ("where they come down, closed" if internal else "where they come down, open") in legend


def test_a_jaw_region_is_drawn_from_its_record():
    """The band: the pads' centre line slid over the offsets; the lines: turned to the angles."""
    bar = pg.load([(-50, -20), (50, -20), (50, 20), (-50, 20)], source_units="mm", name="bar")
    plan = pg.plan(bar, gripper=pg.ParallelJaw(max_opening=60, pad_width=8), fingers=2, top=3,
                   regions=True)  # fmt: skip
    text, size = html_report(plan), bar.size
    records = plan.to_json()["grasps"]
    assert len(records) == 3 and all(r["jaw_region"]["offset"] for r in records)
    for k, r in enumerate(records):
        group = re.search(rf'<g class="grasp[^"]*" id="p1-g{k + 1}".*?</g>', text).group(0)
        c, th = np.array(r["jaw"]["center"]), math.radians(r["jaw"]["theta_deg"])
        h = r["jaw"]["opening"] / 2
        u, v = np.array([math.cos(th), math.sin(th)]), np.array([-math.sin(th), math.cos(th)])
        lo, hi = r["jaw_region"]["offset"]
        band = np.array([c - h * u + lo * v, c + h * u + lo * v, c + h * u + hi * v,
                         c - h * u + hi * v])  # fmt: skip
        (got,) = _rings(re.search(r'<path class="jaw-band" d="([^"]+)"', group).group(1))
        np.testing.assert_allclose(got, band, atol=1e-4 * size)
        d = re.search(r'<path class="jaw-ray" d="([^"]+)"', group).group(1)
        ends = np.array([[float(x) for x in q.split(",")] for q in re.split("[ML]", d)[1:]])
        want = []
        for a in r["jaw_region"]["angle_deg"]:
            w = np.array([math.cos(th + math.radians(a)), math.sin(th + math.radians(a))])
            want += [c - h * w, c + h * w]
        np.testing.assert_allclose(ends, np.array(want), atol=1e-4 * size)


def test_the_data_are_the_plans_grasp_records(tips_plan):
    text = html_report(tips_plan, top=2)
    data = json.loads(re.search(r'<script type="application/json" id="p1-data">(.*?)</script>',
                                text, re.S).group(1))  # fmt: skip
    assert data["grasps"] == json.loads(json.dumps(tips_plan.to_json()["grasps"][:2]))
    assert data["unit"] == "mm" and data["mm_per_unit"] == 1.0


def test_strings_from_files_are_escaped():
    name = "<script>alert(1)</script>&"
    plan = pg.plan(pg.load([(0, 0), (4, 0), (4, 4), (0, 4)], name=name), count=12, top=2)
    text = html_report(plan)
    assert name not in text
    assert "&lt;script&gt;alert(1)&lt;/script&gt;&amp;" in text
    assert _parse(text).scripts == 2  # the data and the script, nothing else


def test_no_grasp_gives_a_complete_page(small_plan):
    page = _parse(html_report(small_plan, top=0))
    assert page.rows == [] and page.groups == []
    assert "no force-closure grasp found" in html_report(small_plan, top=0)


def test_a_list_of_plans_gives_a_section_each(small_plan, jaw_plan):
    text = html_report([small_plan, jaw_plan], top=1)
    assert [i for i, _ in _parse(text).groups] == ["p1-g1", "p2-g1"]


def test_the_format_comes_from_the_suffix():
    assert report_format("r.html") == report_format("R.HTM") == "html"
    assert report_format("r.out", "html") == "html"


def test_numbers_are_stable_text():
    assert value_text(float("nan")) == "NaN" and value_text(-math.inf) == "-Infinity"
    f = Numbers(0.05)
    assert (f(0.0123456), f(-1e-9)) == ("0.012346", "0")
    assert nice_length(49.2) == 5.0 and nice_length(1000) == 200.0


def test_cli_writes_the_html_report(tmp_path, capsys):
    out = tmp_path / "r.html"
    argv = ["report", SHAPES / "gear.svg", "--fingers", "3", "--mu", "0.5", "--count", "32",
            "--top", "5", "--out", out]  # fmt: skip
    assert run_cli(argv) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    page = _parse(out.read_text(encoding="utf-8"))
    assert len(page.rows) == len(page.groups) == 5
    assert run_cli(["report", SHAPES / "gear.svg", "--count", "12", "--top", "1", "--out",
                    tmp_path / "r.page", "--format", "html"]) == 0  # fmt: skip
    assert (tmp_path / "r.page").read_bytes().startswith(b"<!DOCTYPE html>")


def test_the_script_is_small_and_asks_for_nothing():
    from planargrasp.report_html._script import SCRIPT, STYLE

    assert len(SCRIPT.encode()) < 8 * 1024  # docs/figures.md: "under 8 KB"
    assert [r for r in REQUESTS if r in SCRIPT + STYLE] == []


def test_every_element_the_script_looks_up_is_on_the_page(tips_plan):
    from planargrasp.report_html._script import SCRIPT

    text = html_report(tips_plan)
    wanted = set(re.findall(r'byId\("([a-z-]+)"\)', SCRIPT))
    assert {"data", "table", "tip", "detail", "copy", "filters", "status", "mu"} <= wanted
    assert [w for w in sorted(wanted) if f'id="p1-{w}"' not in text] == []
    keys = set(re.findall(r'data-key="([a-z_]+)" data-op=', text))
    assert keys and keys <= set(_parse(text).keys)  # every threshold names a column


# -- parity: every number the page shows is the plan's record at the shown precision ----------


class _Numbers(HTMLParser):
    """The facts (``dt``/``dd`` pairs of the first list) and the table of the first section."""

    def __init__(self):
        super().__init__()
        self.facts, self.keys, self.rows, self._at, self._dt = {}, [], [], None, None
        self._lists = 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "dl":
            self._lists += 1
        if tag in ("dt", "dd") and self._lists == 1:
            self._at = [tag, ""]
        elif tag == "th" and "data-key" in a and not self.rows:
            self.keys.append(a["data-key"])
        elif tag == "tr" and a.get("data-rank"):
            self.rows.append({})
        elif tag == "td" and self.rows and "data-v" in a:
            self._at = ["td", "", a["data-v"]]

    def handle_endtag(self, tag):
        if self._at is None or tag != self._at[0]:
            return
        if tag == "dt":
            self._dt = self._at[1]
        elif tag == "dd":
            self.facts[self._dt] = self._at[1]
        else:
            self.rows[-1][self.keys[len(self.rows[-1])]] = (self._at[1], self._at[2])
        self._at = None

    def handle_data(self, data):
        if self._at is not None:
            self._at[1] += data


def _shown(x, spec=".4g"):
    """A record value as the page prints it (``nan`` and ``inf`` by name)."""
    x = float(x)
    return "nan" if math.isnan(x) else "inf" if math.isinf(x) else format(x, spec)


def _expected(record, k, key):
    """Grasp ``k``'s cell ``key`` from the record: ``(shown text, exact value)``."""
    g = record["grasps"][k]
    task = g.get("task") or {}
    jaw = g.get("jaw") or {}
    exact = {
        "rank": k + 1, "epsilon": g["epsilon"], "epsilon_linf": g["epsilon_linf"],
        "min_friction": g["min_friction"], "normal_tolerance": g.get("normal_tolerance_deg"),
        "tolerance": g.get("tolerance"), "pfc": (g.get("pfc") or {}).get("value"),
        "jaw_x": (jaw.get("center") or [None])[0], "jaw_y": (jaw.get("center") or [0, None])[1],
        "jaw_theta": jaw.get("theta_deg"), "jaw_opening": jaw.get("opening"),
        "required_force": task.get("required_force_n"), "task_margin": task.get("task_margin"),
    }  # fmt: skip
    spec = {"normal_tolerance": ".3g", "pfc": ".3f", "task_margin": ".3g"}.get(key, ".4g")
    if key == "rank":
        return str(k + 1), float(k + 1)
    if key == "contacts":
        return " ".join(map(str, g["indices"])), None
    if key == "holds":
        return ("yes" if task["holds"] else "no"), float(bool(task["holds"]))
    if key in ("jaw_offsets", "jaw_angles"):  # an interval: [lo, hi], sorted by its width
        lo_hi = g["jaw_region"]["offset" if key == "jaw_offsets" else "angle_deg"]
        if lo_hi is None:
            return "-", math.nan
        return f"[{_shown(lo_hi[0])}, {_shown(lo_hi[1])}]", lo_hi[1] - lo_hi[0]
    value = exact[key]
    return _shown(value, spec), float(value)


def _parity(page_text, record):
    """Compare every number of the page's facts and table with the ``plan --json`` record."""
    page = _Numbers()
    page.feed(page_text)
    st, unit = record["stats"], record["shape"]["units"] or "units"
    assert page.facts["contact sets"] == f"{st['candidates']:,}"
    assert page.facts["force-closure sets"] == f"{st['force_closure']:,}"
    assert page.facts["contacts"] == f"{st['contacts']} ({st['usable_contacts']} usable)"
    center = [c + 0.0 for c in record["center"]]  # -0.0 printed as 0
    assert page.facts["torque reference"] == "({:.6g}, {:.6g}) {}".format(*center, unit)
    assert page.facts["torque scale rho"] == f"{record['torque_scale']:.6g} {unit}"
    assert page.facts["fingers"] == str(record["params"]["fingers"])
    assert page.facts["top"] == str(record["params"]["top"])
    assert len(page.rows) == len(record["grasps"]) > 0
    known = {"rank", "contacts", "epsilon", "epsilon_linf", "min_friction", "normal_tolerance",
             "tolerance", "pfc", "jaw_x", "jaw_y", "jaw_theta", "jaw_opening", "required_force",
             "task_margin", "holds", "jaw_offsets", "jaw_angles"}  # fmt: skip
    assert set(page.keys) <= known, "a new column: compare it with the record here"
    for k, row in enumerate(page.rows):
        assert set(row) == set(page.keys)
        for key, (text, value) in row.items():
            want_text, want_value = _expected(record, k, key)
            if key == "min_friction" and text == "0+":
                want_text = "0+" if want_value == 0 else want_text
            assert text == want_text, (k, key)
            if want_value is not None:  # the exact value too (repr round-trips)
                got = float(value.replace("Infinity", "inf"))
                assert got == want_value or (math.isnan(got) and math.isnan(want_value)), (k, key)
    return page


@pytest.mark.parametrize("options", [
    ["flange.dxf", "--fingers", "3", "--count", "16", "--top", "4", "--finger-radius", "2",
     "--regions", "--pfc", "20", "--mass", "0.1", "--gravity", "0,-1", "--max-force", "50"],
    ["l-shape.wkt", "--gripper", "jaw", "--max-opening", "80", "--top", "5"],
    ["l-shape.wkt", "--gripper", "jaw", "--max-opening", "80", "--top", "4", "--regions"],
])  # fmt: skip
def test_every_number_shown_is_the_plan_json_record(options, tmp_path, capsys):
    shape, rest = bundled(options[0]), options[1:]
    assert run_cli(["plan", shape, *rest, "--json", tmp_path / "r.json"]) == 0
    assert run_cli(["report", shape, *rest, "--out", tmp_path / "r.html"]) == 0
    capsys.readouterr()
    record = json.loads((tmp_path / "r.json").read_text(encoding="utf-8"))
    page = _parity((tmp_path / "r.html").read_text(encoding="utf-8"), record)
    wanted = {"tolerance", "pfc", "required_force", "task_margin", "holds"} if "--pfc" in rest \
        else {"jaw_x", "jaw_y", "jaw_theta", "jaw_opening"}  # fmt: skip
    if "--regions" in rest and "--gripper" in rest:
        wanted |= {"tolerance", "jaw_offsets", "jaw_angles"}
    assert wanted <= set(page.keys)


def test_the_parity_check_fails_on_a_wrong_number(small_plan):
    record = json.loads(json.dumps(small_plan.to_json()))
    _parity(html_report(small_plan), record)
    record["grasps"][1]["epsilon"] *= 1.001
    with pytest.raises(AssertionError):
        _parity(html_report(small_plan), record)


# -- compare: two to four plans of one part, side by side at one scale ------------------------


def _view_boxes(text):
    return re.findall(r'<svg [^>]*class="([^"]*)" id="([^"]*)" viewBox="([^"]*)"', text)


def test_compare_draws_every_plan_in_the_same_view_box(jaw_plan):
    bar = jaw_plan.shape
    others = [pg.plan(bar, fingers=3, mu=0.5, count=16, top=4),
              pg.plan(bar, fingers=2, mu=0.2, count=16, top=4)]  # fmt: skip
    alone = {tuple(_view_boxes(html_report(p))[0][2].split()) for p in [jaw_plan, *others]}
    assert len(alone) > 1, "the plans' own pictures differ: the test would not show anything"
    text = html_report([jaw_plan, *others], compare=True)
    boxes = _view_boxes(text)
    assert [(c, i) for c, i, _ in boxes] == [
        ("picture panel", "c1-svg"), ("picture panel", "c2-svg"), ("picture panel", "c3-svg"),
        ("picture", "p1-svg"), ("picture", "p2-svg"), ("picture", "p3-svg")]  # fmt: skip
    assert len({v for _, _, v in boxes}) == 1  # one view box: one scale on screen
    x0, y0, w, h = map(float, boxes[0][2].split())
    for box in alone:  # the shared window holds every plan's own picture
        a, b, c, d = map(float, box)
        assert x0 <= a and y0 <= b and a + c <= x0 + w + 1e-9 and b + d <= y0 + h + 1e-9
    assert 'class="panels n3"' in text and text.count('<figure class="panel"') == 3
    assert len(re.findall(r'<tr id="c\d-row"', text)) == 3
    assert [r for r in REQUESTS if r in text.replace(SVG_NS, "")] == []
    assert text == html_report([jaw_plan, *others], compare=True)  # the same bytes


def test_compare_labels_say_what_differs(jaw_plan, small_plan):
    from planargrasp.report_html import plan_labels

    a = pg.plan(small_plan.shape, fingers=3, mu=0.3, count=16, top=3)
    b = pg.plan(small_plan.shape, fingers=2, mu=0.8, count=16, top=3)
    assert plan_labels([a, b]) == ["fingers=3 mu=0.3", "fingers=2 mu=0.8"]
    assert plan_labels([a, a]) == ["the same parameters"] * 2


def test_compare_refuses_other_parts_units_and_counts(jaw_plan, small_plan):
    inches = pg.plan(pg.load([(-50, -20), (50, -20), (50, 20), (-50, 20)], source_units="in",
                             name="bar"), fingers=2, count=12, top=2)  # fmt: skip
    with pytest.raises(InputError, match=r"plans\[1\]: a plan of part 'square'"):
        html_report([jaw_plan, small_plan], compare=True)
    with pytest.raises(InputError, match=r"plans\[1\]: part 'bar' in in .* not in mm"):
        html_report([jaw_plan, inches], compare=True)
    with pytest.raises(InputError, match="two to four plans"):
        html_report([jaw_plan], compare=True)
    with pytest.raises(InputError, match="side by side, got 5"):
        html_report([jaw_plan] * 5, compare=True)


def test_cli_compare_from_options_and_from_a_record(tmp_path, capsys):
    gear, out = bundled("gear.svg"), tmp_path / "c.html"
    base = ["--count", "16", "--top", "3", "--mu", "0.5"]
    assert run_cli(["plan", gear, *base, "--fingers", "2", "--json", tmp_path / "two.json"]) == 0
    assert run_cli(["report", gear, *base, "--compare", "mu=0.3", "--compare",
                    tmp_path / "two.json", "--compare", "~count gripper=jaw max-opening=60",
                    "--out", out]) == 0  # fmt: skip
    said = capsys.readouterr().out
    assert "== plan 1 of 4: fingers=3 mu=0.5 sampling=16 contacts gripper=points" in said
    assert f"wrote {out}" in said
    text = out.read_text(encoding="utf-8")
    assert len({v for _, _, v in _view_boxes(text)}) == 1 and text.count("c4-svg") == 1
    rows = re.findall(r'<tr id="c(\d)-row" data-plan="p\d-"[^>]*><td data-v="\d">.*?</td>'
                      r'<td data-v="([^"]*)">', text)  # fmt: skip
    assert [r[0] for r in rows] == ["1", "2", "3", "4"]
    assert "mu=0.3" in rows[1][1] and "fingers=2" in rows[2][1] and "parallel jaw" in rows[3][1]
    record = json.loads((tmp_path / "two.json").read_text(encoding="utf-8"))
    data = json.loads(re.search(r'id="p3-data">(.*?)</script>', text).group(1))
    assert data["grasps"] == record["grasps"]  # the record's plan, as it was written


def test_cli_compare_refusals_name_the_option_or_the_file(tmp_path, capsys):
    gear, star = bundled("gear.svg"), bundled("star.wkt")
    assert run_cli(["plan", star, "--count", "12", "--json", tmp_path / "star.json"]) == 0
    (tmp_path / "sheet.json").write_text('{"schema": "x", "plans": [{}, {}]}')
    base = ["report", gear, "--count", "12", "--top", "2"]
    cases = [
        (["--compare", tmp_path / "star.json", "--out", tmp_path / "c.html"],
         f"--compare {tmp_path / 'star.json'}: a plan of part 'star'"),
        (["--compare", "mu=0.3", "--out", tmp_path / "c.pdf"],
         "--compare: only for an HTML report (--out REPORT.html), not pdf"),
        (["--compare", "mu=0.3", "--out", tmp_path / "c.png"], "not png"),
        (["--compare", "source-units=in", "--out", tmp_path / "c.html"],
         "--compare source-units=in: part 'gear' in in (mm per unit 25.4), not in mm"),
        (["--compare", "out=x.html", "--out", tmp_path / "c.html"], "--out is not a plan option"),
        (["--compare", "mu=-1", "--out", tmp_path / "c.html"], "--compare 'mu=-1': --mu:"),
        (["--compare", tmp_path / "sheet.json", "--out", tmp_path / "c.html"], "2 plans"),
        (["--compare", tmp_path / "none.json", "--out", tmp_path / "c.html"], "cannot read"),
        (["--compare", "mu=0.1", "--compare", "mu=0.2", "--compare", "mu=0.3", "--compare",
          "mu=0.4", "--out", tmp_path / "c.html"], "at most 3"),
    ]  # fmt: skip
    capsys.readouterr()
    for extra, message in cases:
        with warnings.catch_warnings():  # --source-units in: "the file says mm"
            warnings.simplefilter("ignore")
            assert run_cli([*base, *extra]) == 1, extra
        assert message in capsys.readouterr().err, extra
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sheet.json", "star.json"]


def test_one_plan_says_its_fingers_and_gripper_and_has_no_plan_filter(small_plan, jaw_plan):
    from planargrasp.report_html._script import PLANS_SCRIPT

    for plan, hand in ((small_plan, "points"), (jaw_plan, jaw_plan.params.gripper.describe())):
        text = html_report(plan)
        page = _Numbers()
        page.feed(text)
        assert page.facts["fingers"] == str(plan.params.fingers)
        assert page.facts["gripper"] == hand
        assert 'id="plans-filter"' not in text and PLANS_SCRIPT not in text
    same = html_report([small_plan, small_plan])  # two plans, nothing to choose: text
    assert 'id="plans-filter"' not in same
    said = re.sub("<[^>]+>", "", re.search(r'<p class="plans">.*?</p>', same).group(0))
    assert said == f"fingers: {small_plan.params.fingers} (every one); gripper: points (every one)"
    assert PLANS_SCRIPT not in same
    both = html_report([small_plan, jaw_plan])
    assert both.count('id="plans-filter"') == 1 and PLANS_SCRIPT in both
    assert re.findall(r'<section class="plan"[^>]* data-fingers="(\d+)" data-gripper="([^"]*)"',
                      both) == [(str(small_plan.params.fingers), "points"),
                                ("2", jaw_plan.params.gripper.describe("mm"))]  # fmt: skip


def test_a_point_like_region_is_one_dot(tips_plan):
    """A region of no length is drawn as one point (a dot), not as 24 copies of it."""
    import dataclasses

    g = tips_plan.grasps
    regions = g.regions.copy()
    regions[0, :, 1] = regions[0, :, 0]  # grasp 1: every region a point
    plan = dataclasses.replace(tips_plan, grasps=dataclasses.replace(g, regions=regions))
    text = html_report(plan)
    first = re.search(r'<g class="grasp best" id="p1-g1".*?</g>', text).group(0)
    dots = re.findall(r'<path class="region" d="([^"]+)"', first)
    assert len(dots) == int(np.sum(~np.isnan(regions[0, :, 0]))) > 0
    assert all(re.fullmatch(r"M-?[\d.]+,-?[\d.]+h0", d) for d in dots)
    second = re.search(r'<g class="grasp" id="p1-g2".*?</g>', text).group(0)
    lines = re.findall(r'<path class="region" d="([^"]+)"', second)
    assert lines and all("L" in d for d in lines)  # the others are still polylines


def test_the_facts_say_the_task_in_words_as_the_command_line(tmp_path, capsys):
    args = [bundled("flange.dxf"), "--fingers", "3", "--count", "12", "--top", "2", "--mass",
            "0.1", "--gravity", "0,-1", "--accel", "2", "--safety", "1.5"]  # fmt: skip
    assert run_cli(["plan", *args]) == 0
    line = [s for s in capsys.readouterr().out.splitlines() if s.startswith("task: ")]
    assert len(line) == 1
    words = line[0].removeprefix("task: ").split("; ")[0]
    assert run_cli(["report", *args, "--out", tmp_path / "r.html"]) == 0
    page = _Numbers()
    page.feed((tmp_path / "r.html").read_text(encoding="utf-8"))
    assert page.facts["task"] == words
    assert words.startswith("mass 0.1 kg, gravity along (0, -1), accel 2 m/s^2")
    assert "{" not in page.facts["task"]


def test_the_torque_reference_prints_minus_zero_as_zero():
    sq = pg.load([(-2, -1), (2, -1), (2, 1), (-2, 1)], name="centred")
    plan = pg.plan(sq, count=12, top=1, center=(-0.0, 0.5))
    assert math.copysign(1.0, plan.center[0]) < 0  # the plan keeps -0.0
    page = _Numbers()
    page.feed(html_report(plan))
    assert page.facts["torque reference"] == "(0, 0.5) units"
