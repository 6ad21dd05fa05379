"""The user's side, through the command line and the API as a user calls them.

Friction that cannot be misread, units, outcomes that are explained, outputs a robot program
can trust, notebooks, wording.
"""

import csv
import itertools
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
from helpers import bundled, run_cli

import planargrasp as pg
from planargrasp.report import page_count

INCH_PLATE = "POLYGON ((0 0, 4 0, 4 2, 0 2, 0 0), (1 0.5, 1.5 0.5, 1.5 1.5, 1 1.5, 1 0.5))"


@pytest.fixture
def inch_plate(tmp_path):
    path = tmp_path / "plate.wkt"
    path.write_text(INCH_PLATE)
    return path


# -- friction ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("flags", "hint"),
    [
        (["--mu", "30"], "did you mean --friction-angle 30?"),
        (["--friction-angle", "0.5"], "did you mean --mu 0.5?"),
        (["--mu", "0.5"], None),
        (["--friction-angle", "30"], None),
        (["--friction-angle", "0"], None),  # deliberately frictionless
    ],
)
def test_friction_that_looks_like_the_other_kind_is_warned(flags, hint, capsys):
    assert run_cli(["plan", bundled("square.geojson"), "--count", 8, "--fingers", 2, *flags]) == 0
    err = capsys.readouterr().err
    assert (hint in err) if hint else err == ""


def test_db_build_warns_on_each_grid_value(tmp_path, capsys):
    argv = ["db", "build", tmp_path / "g.sqlite", bundled("square.geojson"), "--count", 8,
            "--fingers", 2, "--mu", "0.5", "20", "--workers", 1, "--no-progress"]  # fmt: skip
    assert run_cli(argv) == 0
    err = capsys.readouterr().err
    assert "--mu 20" in err and "--mu 0.5" not in err


# -- units ---------------------------------------------------------------------------------


def test_a_unitless_part_planned_in_millimetres(inch_plate, tmp_path, capsys):
    out = tmp_path / "p.json"
    argv = ["plan", inch_plate, "--source-units", "Inch", "--units", "MM", "--count", 20]
    assert run_cli([*argv, "--json", out]) == 0
    text = capsys.readouterr().out
    assert "lengths in mm" in text.splitlines()[0]
    data = json.loads(out.read_text())
    assert data["shape"]["units"] == "mm" and data["shape"]["mm_per_unit"] == 1.0
    xy = np.array([p for g in data["grasps"] for p in g["points"]])
    assert xy[:, 0].max() <= 101.6 + 1e-9 and xy[:, 0].max() > 50  # 4 in = 101.6 mm
    # Without a source unit there is nothing to convert from, and the error says what to do.
    assert run_cli(["plan", inch_plate, "--units", "mm"]) == 1
    assert "--source-units" in capsys.readouterr().err
    assert run_cli(["plan", inch_plate, "--units", "furlong"]) == 1
    assert "units: expected a length unit" in capsys.readouterr().err


def test_load_accepts_unit_aliases_in_any_case():
    square = [(0, 0), (1, 0), (1, 1), (0, 1)]
    shape = pg.load(square, source_units="INCHES", units="Millimetre")
    assert shape.units == "mm" and math.isclose(shape.area, 25.4**2)
    assert pg.load(square, source_units="in").units == "in"
    dxf_like = pg.load(square, source_units="ft", units="in")
    assert math.isclose(dxf_like.size, 12 * math.sqrt(2))


def test_every_length_option_says_its_unit(capsys):
    assert run_cli(["plan", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for flag in ("--spacing", "--corner-clearance", "--min-separation", "--diversity",
                 "--approach-length", "--center", "--torque-scale", "--height"):  # fmt: skip
        # the help entry (after the usage line); "--center" is not "--center-of-mass"
        part = re.split(re.escape(flag) + r"(?![-\w])", text, maxsplit=2)[-1][:160]
        assert "shape units" in part, flag


def test_filters_that_remove_the_work_are_named(inch_plate, capsys):
    argv = ["plan", inch_plate, "--source-units", "in", "--count", 20]
    assert run_cli([*argv, "--corner-clearance", 1.2, "--min-separation", 2]) == 0
    out = capsys.readouterr().out
    assert "note: no contact on 1 hole(s)" in out and "--corner-clearance" in out
    assert "note: min_separation 2 (--min-separation) removed 1,140 of 1,140" in out
    assert run_cli([*argv, "--corner-clearance", 5]) == 1
    assert capsys.readouterr().err.startswith("planargrasp: error: --corner-clearance: 5 leaves")


# -- outcomes that are explained -----------------------------------------------------------


@pytest.mark.parametrize(
    ("flags", "note"),
    [
        (["--mu", "0"], "without friction (mu = 0) force closure needs at least 4 fingers"),
        (["--fingers", "1"], "one finger cannot hold a part"),
        (["--friction-angle", "1"], "the least friction any of these contact sets needs is"),
    ],
)
def test_why_no_grasp_was_found(flags, note, capsys):
    assert run_cli(["plan", bundled("star.wkt"), "--count", 16, *flags]) == 0
    out = capsys.readouterr().out
    assert note in out and "no force-closure grasp found" in out


def test_the_least_friction_note_is_the_true_least_friction():
    result = pg.plan(bundled("star.wkt"), count=12, mu=0.01)
    c = result.contacts
    sets = np.array(list(itertools.combinations(range(12), 3)))
    least = pg.min_friction(c.points[sets], c.normals[sets]).min()
    assert result.stats.force_closure == 0 and least > 0.01
    assert f"mu = {least:.4g}" in result.stats.notes[-1]


def test_fewer_contacts_than_fingers_is_an_error(capsys):
    assert run_cli(["plan", bundled("star.wkt"), "--count", 3, "--fingers", 4]) == 1
    assert "--count: 3 contacts cannot make a 4-finger grasp" in capsys.readouterr().err
    contacts = pg.Contacts(points=[[0, 0], [1, 0]], normals=[[1, 0], [-1, 0]])
    with pytest.raises(pg.errors.InputError, match="2 contacts cannot make a 3-finger"):
        pg.plan(contacts)


def test_no_grasp_exits_0_with_or_without_plot(tmp_path, capsys):
    argv = ["plan", bundled("star.wkt"), "--count", 12, "--mu", "0"]
    assert run_cli(argv) == 0
    assert run_cli([*argv, "--plot", tmp_path / "none"]) == 0
    assert f"wrote {tmp_path / 'none.png'}" in capsys.readouterr().out
    assert (tmp_path / "none.png").read_bytes()[:4] == b"\x89PNG"


def test_report_with_no_grasp_is_complete(tmp_path, capsys):
    out = tmp_path / "r.pdf"
    assert run_cli(["report", bundled("star.wkt"), "--count", 12, "--mu", "0", "--out", out]) == 0
    data = out.read_bytes()
    assert len(re.findall(rb"/Type\s*/Page(?![a-zA-Z])", data)) == page_count(0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.pdf"]  # no temporary left


def test_a_failing_report_leaves_no_file(tmp_path, monkeypatch):
    from planargrasp import report

    def broken(*args, **kwargs):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(report, "_sheet_page", broken)
    plan = pg.plan(bundled("star.wkt"), count=12, top=2)
    with pytest.raises(RuntimeError):
        report.write_report(plan, tmp_path / "r.pdf")
    with pytest.raises(RuntimeError):
        report.write_report(plan, tmp_path / "r.png")
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_in_db_build_says_the_results_are_kept(tmp_path, monkeypatch, capsys):
    from planargrasp.database import GraspDatabase

    def interrupted(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(GraspDatabase, "build", interrupted)
    db = tmp_path / "g.sqlite"
    assert run_cli(["db", "build", db, bundled("star.wkt")]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "saved in" in err and "run the same command again" in err


# -- outputs -------------------------------------------------------------------------------


def test_json_and_csv_to_stdout(capsys):
    assert run_cli(["plan", bundled("star.wkt"), "--count", 12, "--top", 2, "--json", "-"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["schema"] == "planargrasp.plan/2"
    assert "contact sets" in captured.err  # the table goes to stderr then
    assert run_cli(["plan", bundled("star.wkt"), "--count", 12, "--top", 2, "--csv", "-"]) == 0
    rows = list(csv.DictReader(capsys.readouterr().out.splitlines()))
    assert len(rows) == 2 and rows[0]["part"] == "star" and rows[0]["fingers"] == "3"
    assert rows[0]["units"] == "" and float(rows[0]["mu"]) == 0.5


def test_report_and_plot_formats_follow_the_suffix(tmp_path, capsys):
    argv = ["report", bundled("square.geojson"), "--count", 8, "--fingers", 2, "--top", 1]
    assert run_cli([*argv, "--out", tmp_path / "r.png"]) == 0
    pngs = sorted(tmp_path.glob("r-*.png"))
    assert len(pngs) == page_count(1) and all(p.read_bytes()[:4] == b"\x89PNG" for p in pngs)
    assert not (tmp_path / "r.png").exists()
    assert run_cli([*argv, "--out", tmp_path / "r.txt"]) == 1
    assert "name it .pdf, .png or .html" in capsys.readouterr().err
    assert run_cli(["plan", bundled("square.geojson"), "--plot", tmp_path / "x.xyz"]) == 1
    err = capsys.readouterr().err
    assert "unknown figure format '.xyz'" in err and "contact sets" not in err  # before work


def test_unwritable_output_names_the_file(capsys):
    assert run_cli(["plan", bundled("square.geojson"), "--count", 8, "--json", "/dev/full"]) == 1
    assert "--json /dev/full: cannot write (No space left on device)" in capsys.readouterr().err


def test_score_uses_the_plans_frame():
    plan = pg.plan(bundled("l-shape.wkt"), count=20, top=5)
    g = plan.grasps
    scored = plan.score(g.points, g.normals)
    for name in ("epsilon", "epsilon_linf", "min_friction", "force_closure"):
        np.testing.assert_array_equal(scored[name], getattr(g, name))
    # The batch function without the plan's frame gives other numbers: that is why.
    assert not np.array_equal(pg.epsilon(g.points, g.normals, plan.params.mu), g.epsilon)


# -- notebooks -----------------------------------------------------------------------------


def test_reprs_are_summaries_and_a_plan_draws_itself():
    plan = pg.plan(bundled("gear.svg"), count=32, top=4)
    for obj in (plan, plan.grasps, plan.shape, plan.contacts, plan.params, plan.stats):
        assert len(repr(obj)) < 400 and "array(" not in repr(obj)
    assert repr(plan).startswith("Plan(gear: 3 fingers, mu 0.5, 32 contacts")
    assert repr(plan.shape).startswith("Shape('gear': 1 part, 5 holes")
    html = plan._repr_html_()
    assert html.count("<tr>") == 1 + 4 and "points (mm)" in html
    assert plan.shape._repr_svg_().startswith("<svg")
    fig = plan.plot(1)
    from matplotlib.figure import Figure

    assert isinstance(fig, Figure) and fig.axes[0].get_title().startswith("gear: grasp #2")
    empty = pg.plan(bundled("star.wkt"), count=8, mu=0.0)
    assert "no force-closure grasp found" in empty._repr_html_()
    assert repr(empty.grasps) == "Grasps(none)"


# -- wording -------------------------------------------------------------------------------


def test_wording(tmp_path, capsys):
    assert run_cli(["sample", tmp_path]) == 1
    assert "a directory, not a part file" in capsys.readouterr().err
    assert run_cli(["plan", bundled("star.wkt"), "--fingers", 1, "--count", 4]) == 0
    assert "1 finger," in capsys.readouterr().out
    bar = tmp_path / "bar.wkt"
    bar.write_text("POLYGON ((-1 -1, 1 -1, 1 1, -1 1, -1 -1))")
    assert run_cli(["sample", bar, "--count", 8, "--corner-clearance", 0]) == 0
    assert "-0.0000" not in capsys.readouterr().out
    out = tmp_path / "c.json"
    assert run_cli(["sample", bar, "--count", 8, "--json", out]) == 0
    assert json.loads(out.read_text())["schema"] == "planargrasp.contacts/1"
    two = tmp_path / "two.wkt"
    two.write_text("MULTIPOLYGON (((0 0, 1 0, 1 1, 0 1, 0 0)), ((3 0, 4 0, 4 1, 3 1, 3 0)))")
    capsys.readouterr()
    assert run_cli(["plan", two]) == 1
    assert "--part largest" in capsys.readouterr().err


def test_a_closed_pipe_ends_quietly():
    proc = subprocess.run(
        f"{sys.executable} -m planargrasp.cli sample {bundled('ellipse.geojson')} --count 5000"
        " | head -n 1",
        shell=True,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.stdout.startswith("ellipse:") and proc.stderr == ""


def test_a_slow_load_says_so(monkeypatch, capsys):
    """On a terminal, in one line (a pipe or a log gets none: tests/test_cli.py)."""
    from planargrasp.cli import _commands

    monkeypatch.setattr(_commands, "SLOW_LOAD_SECONDS", 0.0)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert run_cli(["sample", bundled("gear.svg"), "--count", 4]) == 0
    err = capsys.readouterr().err
    assert err.startswith("planargrasp: loading ") and "gear.svg ..." in err
    assert err.count("loading") == 1


SHEET = ("MULTIPOLYGON (((0 0, 20 0, 20 10, 0 10, 0 0)), ((30 0, 40 0, 40 10, 30 10, 30 0)), "
         "((50 0, 52 0, 52 2, 50 2, 50 0)))")  # fmt: skip


def test_part_all_plans_every_part_of_a_sheet(tmp_path, capsys):
    sheet = tmp_path / "sheet.wkt"
    sheet.write_text(SHEET)
    out, table = tmp_path / "p.json", tmp_path / "p.csv"
    argv = ["plan", sheet, "--part", "all", "--count", 12, "--top", 2]
    assert run_cli([*argv, "--json", out, "--csv", table, "--plot", tmp_path / "best.png"]) == 0
    text = capsys.readouterr().out
    assert text.count("== part ") == 3 and "sheet#2, area 4" in text
    data = json.loads(out.read_text())
    assert data["schema"] == "planargrasp.plans/1"
    assert [p["shape"]["name"] for p in data["plans"]] == ["sheet#0", "sheet#1", "sheet#2"]
    rows = list(csv.DictReader(table.read_text().splitlines()))
    assert {r["part"] for r in rows} == {"sheet#0", "sheet#1", "sheet#2"} and len(rows) == 6
    plots = sorted(p.name for p in tmp_path.glob("best-*.png"))
    assert plots == [f"best-{k}.png" for k in range(3)]
    # one part of the sheet, by index: the same plan as the split one
    assert run_cli(["plan", sheet, "--part", "1", "--count", 12, "--top", 2, "--json", out]) == 0
    one = json.loads(out.read_text())
    assert one["grasps"] == data["plans"][1]["grasps"]


@pytest.mark.slow  # three report sheets, 3-6 s
def test_part_all_reports_every_part_of_a_sheet(tmp_path):
    sheet = tmp_path / "sheet.wkt"
    sheet.write_text(SHEET)
    pdf = tmp_path / "r.pdf"
    assert run_cli(["report", sheet, "--part", "all", "--count", 12, "--top", 1, "--out", pdf]) == 0
    pages = len(re.findall(rb"/Type\s*/Page(?![a-zA-Z])", pdf.read_bytes()))
    assert pages == 3 * page_count(1)
