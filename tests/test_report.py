"""Tests of the plan report: one sheet per part, the appendix, identical bytes, PNG pages, the
text of jaw and fingertip reports, and the glyph parts that ``--part all`` skips."""

import re

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import shapely  # noqa: E402
from shapely.geometry import Point, Polygon, box  # noqa: E402

import planargrasp as pg  # noqa: E402
from planargrasp import report  # noqa: E402
from planargrasp.cli import main  # noqa: E402
from planargrasp.errors import InputError  # noqa: E402
from planargrasp.report import GALLERY_PER_PAGE, page_count, write_report  # noqa: E402
from planargrasp.shape import split_parts, text_parts  # noqa: E402
from planargrasp.tasks import Task  # noqa: E402

PAGE = re.compile(rb"/Type\s*/Page(?![a-zA-Z])")

#: What a point-finger report says and a jaw report must not.
POINT_FINGER_PHRASES = ("sampled contacts", "64 contacts", "fingers", "{'", "'type'")


def _pages(data: bytes) -> int:
    return len(PAGE.findall(data))


def _texts(fig) -> str:
    """Return every text a figure draws: its texts, its axes' titles, texts and legends."""
    out = [t.get_text() for t in fig.texts]
    if getattr(fig, "_suptitle", None) is not None:
        out.append(fig._suptitle.get_text())  # noqa: SLF001
    for ax in fig.axes:
        out += [ax.get_title(), ax.get_xlabel(), ax.get_ylabel()]
        out += [t.get_text() for t in ax.texts]
        if ax.get_legend() is not None:
            out += [t.get_text() for t in ax.get_legend().get_texts()]
    for sub in getattr(fig, "subfigs", []):
        out.append(_texts(sub))
    return "\n".join(out)


def _report_text(plan, **kw) -> list[str]:
    """Return the text of every page of a plan's report (the figures, not rendered)."""
    kw = {"top": None, "full": False, "axes": 20, "rng": 0, "fc": (None, None, None), **kw}
    return [_texts(fig) for fig in report._pages(plan, **kw)]  # noqa: SLF001


@pytest.fixture(scope="module")
def jaw_task_plan():
    """The flange held by a parallel jaw, with a task (a required force per grasp)."""
    jaw = pg.ParallelJaw(150, pad_width=10, max_force=20)
    return pg.plan(pg.load("shapes/flange.dxf"), fingers=2, mu=0.5, top=4, gripper=jaw,
                   task=Task(mass=0.2, gravity="down"))  # fmt: skip


@pytest.fixture(scope="module")
def tips_plan_flange():
    """The flange held by three round fingertips."""
    return pg.plan(pg.load("shapes/flange.dxf"), fingers=3, mu=0.5, top=3, count=24,
                   gripper=pg.Fingertips(radius=2))  # fmt: skip


def test_the_default_report_is_one_sheet_per_part_with_the_same_bytes(small_plan, tmp_path):
    a, b = tmp_path / "a.pdf", tmp_path / "b.pdf"
    assert write_report(small_plan, a) == [a]
    write_report(small_plan, b)
    data = a.read_bytes()
    assert data.startswith(b"%PDF") and b"CreationDate" not in data
    assert _pages(data) == page_count(len(small_plan.grasps)) == 1
    assert data == b.read_bytes()
    two = tmp_path / "two.pdf"
    write_report([small_plan, small_plan], two)  # a sheet of two parts: one page each
    assert _pages(two.read_bytes()) == 2


# a page of the appendix costs about 1 s: the default run writes the 5 pages of the best grasp
@pytest.mark.parametrize(
    ("top", "pages"), [(1, 5), pytest.param(None, 7, id="all", marks=pytest.mark.slow)]
)
def test_full_adds_the_appendix(small_plan, tmp_path, top, pages):
    path = tmp_path / "full.pdf"
    write_report(small_plan, path, top=top, full=True)
    assert _pages(path.read_bytes()) == page_count(top or len(small_plan.grasps), full=True)
    assert page_count(top or len(small_plan.grasps), full=True) == pages


def test_png_pages_are_numbered(small_plan, tmp_path):
    out = write_report(small_plan, tmp_path / "rep.pdf", format="png", top=1, dpi=30)
    assert [p.name for p in out] == ["rep-01.png"]
    out = write_report(small_plan, tmp_path / "all.pdf", format="png", top=1, dpi=30, full=True)
    count = page_count(1, full=True)
    assert [p.name for p in out] == [f"all-{i:02d}.png" for i in range(1, count + 1)]
    assert all(p.read_bytes().startswith(b"\x89PNG") for p in out)


def test_report_with_no_grasp_and_with_all_force_closure_arrays(small_plan, tmp_path):
    path = tmp_path / "none.pdf"
    write_report(small_plan, path, top=0)
    assert _pages(path.read_bytes()) == page_count(0) == 1
    rng = np.random.default_rng(0)
    m = small_plan.grasps.indices.shape[1]
    idx = np.sort(rng.choice(len(small_plan.contacts), size=(40, m)), axis=1)
    arrays = {"fc_epsilon": rng.random(40), "fc_min_friction": rng.random(40), "fc_indices": idx}
    with pytest.raises(InputError, match="full=True"):  # they draw the appendix only
        write_report(small_plan, tmp_path / "x.pdf", **arrays)
    path = tmp_path / "all.pdf"
    write_report(small_plan, path, top=0, full=True, **arrays)
    assert _pages(path.read_bytes()) == page_count(0, full=True) == 4


def test_page_count_grows_by_gallery_pages():
    assert page_count(GALLERY_PER_PAGE) == 1
    assert page_count(GALLERY_PER_PAGE, full=True) == 1 + 1 + 1 + GALLERY_PER_PAGE + 1
    assert page_count(GALLERY_PER_PAGE + 1, full=True) == 1 + 1 + 2 + GALLERY_PER_PAGE + 1 + 1


@pytest.mark.parametrize(("kwargs", "match"), [({"format": "svg"}, "format"), ({"top": -1}, "top")])
def test_report_refuses_bad_options(small_plan, tmp_path, kwargs, match):
    with pytest.raises(InputError, match=match):
        write_report(small_plan, tmp_path / "x.pdf", **kwargs)


def test_a_report_with_a_task_says_the_forces(jaw_task_plan, tmp_path):
    # the PDF's text streams are compressed; the page text is checked through matplotlib's
    # figure of the grasp page instead (what the PDF draws)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.27, 11.69))
    report._grasp_page(jaw_task_plan, fig, 0, count=20, rng=np.random.default_rng(0))  # noqa: SLF001
    text = _texts(fig)
    assert "task: required force" in text and "N per finger (certified" in text
    assert "max force 20 N: holds" in text and "contact forces at the worst load" in text
    assert len(write_report(jaw_task_plan, tmp_path / "r.pdf")) == 1


def test_the_sheet_table_has_the_jaw_pose_and_the_required_force(jaw_task_plan):
    g = jaw_task_plan.grasps
    head, table = report.sheet_lines(jaw_task_plan)
    assert table[1].split() == [
        "rank",
        "epsilon",
        "eps_linf",
        "least",
        "mu",
        "force",
        "N",
        "holds",
        "centre",
        "x",
        "centre",
        "y",
        "angle",
        "deg",
        "opening",
    ]
    for k, row in enumerate(table[2:]):
        cells = row.split()
        assert cells[0] == str(k + 1) and cells[1] == f"{g.epsilon[k]:.4g}"
        f = g.required_force[k]
        assert cells[4] == (f"{f:.3g}" if np.isfinite(f) else "never")
        assert cells[5] == ("yes" if g.holds[k] else "no")
        assert cells[6:] == [
            f"{g.jaw_center[k, 0]:.4g}",
            f"{g.jaw_center[k, 1]:.4g}",
            f"{np.degrees(g.jaw_theta[k]):.4g}",
            f"{g.jaw_opening[k]:.4g}",
        ]
    assert len(table) == 2 + len(g)
    assert any(line.startswith("task     mass 0.2 kg, gravity down") for line in head)


def test_the_sheet_table_has_the_fingertip_centres_or_the_contacts(tips_plan_flange, small_plan):
    g = tips_plan_flange.grasps
    _, table = report.sheet_lines(tips_plan_flange)
    assert "tip 1 (x, y)" in table[1] and "tip 3 (x, y)" in table[1]
    assert f"({g.tip_centers[0, 2, 0]:.4g}, {g.tip_centers[0, 2, 1]:.4g})" in table[2]
    _, table = report.sheet_lines(small_plan)
    p = small_plan.grasps.points
    assert "contact 3 (x, y)" in table[1]
    assert table[2].endswith(f"({p[0, 2, 0]:.4g}, {p[0, 2, 1]:.4g})")


def test_a_jaw_report_says_jaw_and_never_point_fingers(jaw_task_plan):
    pages = _report_text(jaw_task_plan, full=True)
    assert len(pages) == page_count(len(jaw_task_plan.grasps), full=True)
    line = "parallel jaw opening up to 150 mm, pads 10 mm wide, at most 20 N per jaw"
    whole = "\n".join(pages)
    assert line in whole.replace("\n         ", " ")  # the sheet wraps it
    for k, text in enumerate(pages):
        for phrase in POINT_FINGER_PHRASES:
            assert phrase not in text, (k, phrase)
    assert "jaw contact ends" in pages[3]  # the grasp page's legends
    # the distributions page lists 4 grasps' few values instead of drawing 3-bar histograms
    assert "distinct values" in pages[-1]


def test_a_fingertip_report_says_its_fingertips(tips_plan_flange):
    pages = _report_text(tips_plan_flange, full=True)
    assert "3 fingertips of radius 2 mm" in pages[0]
    assert "radius 2 mm" in pages[1] and "{'" not in "\n".join(pages)
    assert "24 sampled contacts" in pages[1]  # fingertips do sample contacts


def test_a_histogram_needs_five_distinct_values():
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    assert report._few_values(ax, [0.5, 0.5, 0.25, 0.25000001, 0.125], "ε")  # noqa: SLF001
    assert "3 distinct values" in ax.texts[0].get_text() and not ax.axison
    ax = Figure().add_subplot()
    assert not report._few_values(ax, [0.1, 0.2, 0.3, 0.4, 0.5], "ε")  # noqa: SLF001
    assert not ax.texts


def test_gripper_text_reads_as_a_line():
    assert report.gripper_text(pg.ParallelJaw(80, min_opening=5, internal=True)) == (
        "parallel jaw opening 5 to 80 (internal: opens inside a gap), knife-edge pads"
    )
    assert report.gripper_text(pg.Fingertips(radius=3, min_spacing=10, max_force=5), "in") == (
        "fingertips of radius 3 in, centres at least 10 in apart, at most 5 N per finger"
    )
    assert report.gripper_text(None) == "point fingers"


# --------------------------------------------------------------------------------------------
# text drawn as outlines: parts made of glyphs


def _glyphs(text, x, y, size):
    """Return ``text`` as outlines (even-odd filled), as a drawing's converted text is."""
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import TextPath

    path = TextPath((x, y), text, size=size, prop=FontProperties(family="DejaVu Sans"))
    geom = Polygon()
    for ring in path.to_polygons():
        if len(ring) >= 4:
            geom = geom.symmetric_difference(Polygon(ring).buffer(0))
    return geom


FOUR = [
    box(0, 0, 40, 25).difference(Point(20, 12.5).buffer(5)),
    Polygon([(50, 0), (80, 0), (80, 10), (60, 10), (60, 30), (50, 30)]),
    Point(105, 15).buffer(14).difference(Point(105, 15).buffer(4)),
    Polygon([(130, 0), (160, 0), (145, 28)]),
]


@pytest.fixture(scope="module")
def glyph_sheet(tmp_path_factory):
    """A sheet of 4 parts and a calibration label drawn as glyph outlines, as WKT."""
    path = tmp_path_factory.mktemp("sheet") / "sheet.wkt"
    label = _glyphs("100.0mm, burn:0.10mm", 0, 40, 6)
    path.write_text(shapely.unary_union([*FOUR, label]).wkt)
    return path


def test_glyph_outlines_are_text_and_parts_in_a_row_are_not(glyph_sheet):
    parts = split_parts(pg.load(glyph_sheet))
    flags = text_parts(parts)
    assert len(parts) > 4 + 12 and flags == (False,) * 4 + (True,) * (len(parts) - 4)
    assert {round(p.area, 6) for p, f in zip(parts, flags, strict=True) if not f} == {
        round(q.area, 6) for q in FOUR
    }
    # identical small parts side by side (washers) are parts, not letters
    washers = [Point(10 * i, 50).buffer(4).difference(Point(10 * i, 50).buffer(1.5))
               for i in range(6)]  # fmt: skip
    parts = split_parts(pg.load(shapely.MultiPolygon([*FOUR, *washers])))
    assert text_parts(parts) == (False,) * 10
    # a row of different parts that are not small next to the sheet are parts too
    row = [box(12 * i, 50, 12 * i + 10, 60 + 2 * i) for i in range(5)]
    parts = split_parts(pg.load(shapely.MultiPolygon([FOUR[3], *row])))
    assert text_parts(parts) == (False,) * 6
    assert text_parts(parts[:3]) == (False,) * 3  # fewer than 4 pieces: never text


def test_part_all_skips_a_glyph_label_and_plans_it_when_asked(glyph_sheet, tmp_path, capsys):
    out = tmp_path / "sheet.pdf"
    args = ["report", str(glyph_sheet), "--count", "12", "--top", "3", "--out", str(out)]
    assert main([*args, "--part", "all"]) == 0
    err = capsys.readouterr().err
    n = len(split_parts(pg.load(glyph_sheet)))
    assert f"skipping {n - 4} of the {n} parts of sheet (#4, #5," in err
    assert "look like text drawn as outlines" in err and "give --part 4 to plan one" in err
    assert _pages(out.read_bytes()) == 4  # one sheet per part, none for the label
    assert main([*args, "--part", "4"]) == 0  # asked for: planned and reported
    assert "skipping" not in capsys.readouterr().err
    assert _pages(out.read_bytes()) == 1


def test_cli_full_writes_the_appendix_and_refuses_html(tmp_path, capsys):
    out = tmp_path / "r.pdf"
    shape = "shapes/square.geojson"
    assert main(["report", shape, "--count", "8", "--top", "1", "--full", "--out", str(out)]) == 0
    data = out.read_bytes()
    assert _pages(data) == page_count(1, full=True)
    assert main(["report", shape, "--full", "--out", str(tmp_path / "r.html")]) == 1
    assert "--full: the appendix is for PDF and PNG reports" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["r.pdf", "r.png", "r.html"])
def test_a_report_into_a_missing_folder_is_refused_naming_it(tips_plan_flange, tmp_path, name):
    missing = tmp_path / "no-such-folder"
    with pytest.raises(InputError, match=f"the folder {re.escape(str(missing))} does not exist"):
        write_report(tips_plan_flange, missing / name)
    assert not missing.exists()


def test_report_command_refuses_a_missing_folder_before_planning(tmp_path, capsys):
    from helpers import bundled, run_cli

    out = tmp_path / "nowhere" / "r.pdf"
    assert run_cli(["report", bundled("square.geojson"), "--out", out]) == 1
    got = capsys.readouterr()
    assert got.out == "" and f"the folder {out.parent} does not exist" in got.err
