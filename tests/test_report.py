"""Tests of the plan report: page count, identical bytes, PNG pages."""

import re

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from planargrasp.errors import InputError  # noqa: E402
from planargrasp.report import GALLERY_PER_PAGE, page_count, write_report  # noqa: E402

PAGE = re.compile(rb"/Type\s*/Page(?![a-zA-Z])")


# a page costs about 1 s: the default run writes twice the 4 pages of the best grasp (its
# central-axes page samples with a generator), the slow run twice all 6 pages
@pytest.mark.parametrize(
    ("top", "pages"), [(1, 4), pytest.param(None, 6, id="all", marks=pytest.mark.slow)]
)
def test_pdf_has_the_expected_pages_and_the_same_bytes(small_plan, tmp_path, top, pages):
    a, b = tmp_path / "a.pdf", tmp_path / "b.pdf"
    assert write_report(small_plan, a, top=top) == [a]
    write_report(small_plan, b, top=top)
    data = a.read_bytes()
    assert data.startswith(b"%PDF")
    assert len(PAGE.findall(data)) == page_count(top or len(small_plan.grasps)) == pages
    assert data == b.read_bytes()
    assert b"CreationDate" not in data


def test_png_pages_are_numbered(small_plan, tmp_path):
    out = write_report(small_plan, tmp_path / "rep.pdf", format="png", top=1, dpi=30)
    assert [p.name for p in out] == [f"rep-{i:02d}.png" for i in range(1, page_count(1) + 1)]
    assert all(p.read_bytes().startswith(b"\x89PNG") for p in out)


def test_report_with_no_grasp_and_with_all_force_closure_arrays(small_plan, tmp_path):
    path = tmp_path / "none.pdf"
    write_report(small_plan, path, top=0)
    assert len(PAGE.findall(path.read_bytes())) == page_count(0) == 3
    rng = np.random.default_rng(0)
    m = small_plan.grasps.indices.shape[1]
    idx = np.sort(rng.choice(len(small_plan.contacts), size=(40, m)), axis=1)
    path = tmp_path / "all.pdf"
    write_report(
        small_plan,
        path,
        top=1,
        fc_epsilon=rng.random(40),
        fc_min_friction=rng.random(40),
        fc_indices=idx,
    )
    assert len(PAGE.findall(path.read_bytes())) == page_count(1)


def test_page_count_grows_by_gallery_pages():
    assert page_count(GALLERY_PER_PAGE) == 1 + 1 + GALLERY_PER_PAGE + 1
    assert page_count(GALLERY_PER_PAGE + 1) == 1 + 2 + GALLERY_PER_PAGE + 1 + 1


@pytest.mark.parametrize(("kwargs", "match"), [({"format": "svg"}, "format"), ({"top": -1}, "top")])
def test_report_refuses_bad_options(small_plan, tmp_path, kwargs, match):
    with pytest.raises(InputError, match=match):
        write_report(small_plan, tmp_path / "x.pdf", **kwargs)


def test_a_report_with_a_task_says_the_forces(tmp_path):
    # the PDF's text streams are compressed; the page text is checked through matplotlib's
    # figure of the grasp page instead (what the PDF draws)
    from matplotlib.figure import Figure

    import planargrasp as pg
    from planargrasp import report
    from planargrasp.tasks import Task

    shape = pg.load("shapes/flange.dxf")
    jaw = pg.ParallelJaw(150, pad_width=10, max_force=20)
    task = Task(mass=0.2, gravity="down")
    plan = pg.plan(shape, fingers=2, mu=0.5, top=1, gripper=jaw, task=task)
    fig = Figure(figsize=(8.27, 11.69))
    report._grasp_page(plan, fig, 0, count=20, rng=np.random.default_rng(0))  # noqa: SLF001
    text = "\n".join(t.get_text() for sub in fig.subfigs for t in sub.texts)
    assert "task: required force" in text and "N per finger (certified" in text
    assert "max force 20 N: holds" in text and "contact forces at the worst load" in text
    assert len(write_report(plan, tmp_path / "r.pdf")) == 1


@pytest.mark.parametrize("name", ["r.pdf", "r.png", "r.html"])
def test_a_report_into_a_missing_folder_is_refused_naming_it(small_plan, tmp_path, name):
    missing = tmp_path / "no-such-folder"
    with pytest.raises(InputError, match=f"the folder {re.escape(str(missing))} does not exist"):
        write_report(small_plan, missing / name)
    assert not missing.exists()


def test_report_command_refuses_a_missing_folder_before_planning(tmp_path, capsys):
    from helpers import bundled, run_cli

    out = tmp_path / "nowhere" / "r.pdf"
    assert run_cli(["report", bundled("square.geojson"), "--out", out]) == 1
    got = capsys.readouterr()
    assert got.out == "" and f"the folder {out.parent} does not exist" in got.err
