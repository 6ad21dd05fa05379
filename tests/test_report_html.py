"""Tests of the HTML report: self-contained, the same bytes, small, its table and its picture."""

import json
import math
import re
from html.parser import HTMLParser

import numpy as np
import pytest
from helpers import SHAPES, bundled, run_cli

import planargrasp as pg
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
