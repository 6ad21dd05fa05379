"""Tests of the figures: every bundled shape draws without warnings, regions match the maths."""

import functools

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from helpers import SHAPE_FILES, SHAPES, sampled  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Polygon as MplPolygon  # noqa: E402

from planargrasp import (
    plan,  # noqa: E402
    plotting,  # noqa: E402
)
from planargrasp import wrenchspace as ws  # noqa: E402
from planargrasp.errors import InputError  # noqa: E402
from planargrasp.shape import load  # noqa: E402


def _figure_of(artists):
    return artists[0].axes.figure


@functools.cache
def _shape_and_plan(path):
    """A bundled shape's largest part and a small plan of it, shared by the tests below."""
    shape = load(path, part="largest")
    return shape, plan(shape, fingers=3, mu=0.4, count=18, top=2)


def _rings(shape):
    return sum(1 + len(poly.interiors) for poly in shape.parts)


def test_every_bundled_shape_draws(shape_file):
    """Each bundled outline draws (warnings are errors): its rings, contacts, a grasp, usage."""
    from matplotlib.path import Path as MplPath

    shape, result = _shape_and_plan(shape_file)
    artists = plotting.plot_contacts(shape, result.contacts)
    ax = artists[0].axes
    # the part patch: one closed sub-path per ring, holes included, all in view
    codes = artists[0].get_path().codes
    assert (codes == MplPath.MOVETO).sum() == (codes == MplPath.CLOSEPOLY).sum() == _rings(shape)
    x0, y0, x1, y1 = shape.geometry.bounds
    (u0, u1), (v0, v1) = ax.get_xlim(), ax.get_ylim()
    assert u0 <= x0 and x1 <= u1 and v0 <= y0 and y1 <= v1
    markers = next(a for a in artists if a.get_label() == "18 contacts")
    np.testing.assert_allclose(markers.get_offsets(), result.contacts.points)
    if len(result.grasps):
        drawn = plotting.plot_grasp(result, 0).grasp_artists
        fingers = next(a for a in drawn if a.get_label() == "3 fingers")
        np.testing.assert_allclose(np.column_stack(fingers.get_data()), result.grasps.points[0])
    # each contact coloured by how many grasps use it; a start marker on every ring
    idx = result.grasps.indices
    usage = plotting.plot_usage_on_shape(shape, result.contacts, idx)
    np.testing.assert_array_equal(usage[1].get_array(), np.bincount(idx.ravel(), minlength=18))
    starts = [a for a in usage if hasattr(a, "get_text") and a.get_text().startswith(" ")]
    assert len(starts) == _rings(shape)


@pytest.mark.parametrize(
    "name", sampled([p.name for p in SHAPE_FILES], 3, seed=5, ids=[p.name for p in SHAPE_FILES])
)
def test_a_bundled_shape_renders(name, tmp_path):
    """A grasp of the shape rendered to PNG (0.5 s each: three shapes by default, all if slow)."""
    import matplotlib.image as mpimg

    shape, result = _shape_and_plan(SHAPES / name)
    drawn = plotting.plot_grasp(result, 0) if len(result.grasps) else None
    ax = drawn.axes[0] if drawn else plotting.plot_contacts(shape, result.contacts)[0].axes
    path = tmp_path / "figure.png"
    plotting.save_figure(ax, path, dpi=30, tight=False)
    height, width = mpimg.imread(path).shape[:2]
    assert (height, width) == tuple(round(v) for v in ax.figure.get_size_inches()[::-1] * 30)


def test_the_gallery_draws_one_panel_per_grasp(small_plan, tmp_path):
    fig = Figure(figsize=(6, 6))
    axes = plotting.plot_gallery(small_plan, fig=fig, ncols=2)
    assert len(axes) == len(small_plan.grasps) == 3
    assert [a.get_title().split()[0] for a in axes] == ["#1", "#2", "#3"]
    assert [a.axison for a in fig.axes] == [True, True, True, False]  # the spare cell is off
    fig.savefig(tmp_path / "gallery.png", dpi=30)
    empty = plotting.plot_gallery(small_plan, start=3)
    assert empty == []


def test_plot_grasp_draws_fingers_cones_and_margins(small_plan):
    fig = plotting.plot_grasp(small_plan, 0)
    artists, ax = fig.grasp_artists, fig.axes[0]
    legend = ax.get_legend()
    texts = [t.get_text() for t in legend.get_texts()]
    assert any("ε (L1 margin)" in t for t in texts)
    assert any("3 fingers" in t for t in texts)
    assert any("16 sampled contacts" in t for t in texts)
    fingers = [a for a in artists if getattr(a, "get_label", lambda: "")() == "3 fingers"][0]
    np.testing.assert_allclose(np.column_stack(fingers.get_data()), small_plan.grasps.points[0])
    # the cones: one wedge per finger, apex at the contact
    cones = [a for a in artists if "friction cone" in str(a.get_label())][0]
    for path, p in zip(cones.get_paths(), small_plan.grasps.points[0], strict=True):
        np.testing.assert_allclose(path.vertices[0], p)
    assert ax.get_xlabel() == "x [unit not given]"


@pytest.mark.parametrize("k", [3, -4, 1.0, True])
def test_plot_grasp_refuses_a_missing_rank(small_plan, k):
    with pytest.raises(InputError, match="k"):
        plotting.plot_grasp(small_plan, k)


def test_central_axes_shade_the_exact_regions():
    # three fingers all pushing up: no force down, and torque regions on both sides
    p = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    n = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]])
    view = (-3.0, -3.0, 5.0, 3.0)
    artists = plotting.draw_central_axes(None, p, n, 0.1, view=view, count=40)
    polys = [a for a in artists if isinstance(a, MplPolygon)]
    assert len(polys) == 2
    for poly, sense in zip(polys, ("positive", "negative"), strict=True):
        np.testing.assert_allclose(
            poly.get_xy()[:-1], ws.torque_region(p, n, 0.1, view, sense=sense)
        )
    ax = artists[0].axes
    assert ax.get_title().startswith("not force-closure")
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("can only point between" in t for t in texts)


def test_central_axes_of_a_force_closure_grasp_have_no_region(small_plan):
    artists = plotting.plot_central_axes(small_plan, 0, count=30)
    assert not [a for a in artists if isinstance(a, MplPolygon)]
    assert artists[0].axes.get_title().startswith("force-closure")


def test_histograms_and_usage_take_plain_arrays():
    rng = np.random.default_rng(0)
    ax = plotting.plot_epsilon_histogram(rng.random(50), marks=[0.5, 0.6])[0][0].axes
    assert "ε" in ax.get_xlabel()
    arts = plotting.plot_min_friction_histogram([0.1, 0.2, np.inf], mu=0.3)
    assert "μ" in arts[0][0].axes.get_xlabel()
    arts = plotting.plot_epsilon_histogram([])
    assert arts[0].get_text() == "no values"


def test_usage_counts_each_contact(small_plan):
    idx = np.array([[0, 1, 2], [0, 3, 5]])
    bars = plotting.plot_contact_usage(small_plan.contacts, idx)[-1]
    heights = np.array([b.get_height() for b in bars])
    expected = np.zeros(16)
    expected[[0, 1, 2, 3, 5]] = [2, 1, 1, 1, 1]
    np.testing.assert_array_equal(heights, expected)
    with pytest.raises(InputError, match="indices"):
        plotting.plot_contact_usage(small_plan.contacts, [[0, 1, 16]])


@pytest.mark.parametrize("suffix", ["png", "svg", "pdf"])
def test_save_figure_writes_identical_bytes(small_plan, tmp_path, suffix):
    outs = []
    for i in range(2):
        ax = plotting.plot_grasp(small_plan, 0).axes[0]
        path = tmp_path / f"g{i}.{suffix}"
        plotting.save_figure(ax, path, dpi=50)
        outs.append(path.read_bytes())
    assert outs[0] == outs[1] and len(outs[0]) > 1000


def test_figures_mark_the_torque_reference_and_number_the_contacts(small_plan):
    artists = plotting.plot_contacts(small_plan.shape, small_plan.contacts)
    labels = [a.get_label() for a in artists]
    assert "centroid (torque ref.)" in labels
    numbers = sorted(int(a.get_text()) for a in artists if hasattr(a, "get_text"))
    assert numbers == list(range(len(small_plan.contacts)))
    grasp = plotting.plot_grasp(small_plan, 0).grasp_artists
    ref = next(a for a in grasp if a.get_label() == "torque reference")
    np.testing.assert_allclose(ref.get_offsets()[0], small_plan.center)


def test_saved_figures_keep_the_legend_outside_the_axes(small_plan, tmp_path):
    """bbox_inches='tight' by default: the saved image grows to hold the outside legend."""
    import matplotlib.image as mpimg

    ax = plotting.plot_grasp(small_plan, 0).axes[0]
    fig = ax.figure
    fig.canvas.draw()
    legend = ax.get_legend().get_window_extent()
    path = tmp_path / "g.png"
    plotting.save_figure(ax, path, dpi=100)
    height, width = mpimg.imread(path).shape[:2]
    assert legend.x1 > fig.bbox.width  # drawn past the figure's right edge ...
    assert width >= ax.bbox.width + legend.width  # ... and still in the saved image


def test_the_gallery_uses_the_page_for_few_grasps(small_plan):
    from planargrasp import report

    fig = report._figure()
    report._gallery_page(small_plan, fig, 0, 3)
    drawn = [a for a in fig.axes if a.axison]
    assert len(drawn) == 3
    widths = {round(a.get_position().width, 3) for a in drawn}
    assert min(widths) > 0.35  # two columns, not three


def test_report_first_page_lists_what_matters(small_plan):
    from planargrasp import _records, report

    lines = dict(_records.parameter_lines(small_plan.params))
    assert lines["sampling"] == "16 contacts" and "spacing" not in lines
    assert "center" not in lines and "chunk" not in lines
    table = report._top_table(small_plan)
    assert table[0] == "Top grasps (3 of 3)" and len(table) == 2 + 3


def test_plot_grasp_draws_the_task_loads_and_contact_forces():
    from planargrasp.tasks import Load, Task

    shape = load(str(SHAPES / "flange.dxf"))
    task = Task(mass=0.2, gravity=(0, -1), accel=1.0, loads=[Load((30, 20), (0, -3), cone=15)])
    result = plan(shape, fingers=3, mu=0.5, count=24, top=1, task=task)
    ax = plotting.plot_grasp(result, 0).axes[0]
    labels = ax.get_legend_handles_labels()[1]
    assert any(t.startswith("contact forces (largest") for t in labels)
    assert "weight 1.96 N" in labels and "1 external load(s)" in labels
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith("required force:") and "N per finger" in t for t in texts)


def test_plot_grasp_returns_the_figure_and_still_indexes_as_its_artists(small_plan):
    """A notebook cell ending in plot_grasp(...) displays it; 0.5's ``[0].axes`` still works."""
    from matplotlib.figure import Figure

    fig = plotting.plot_grasp(small_plan, 0)
    assert isinstance(fig, Figure) and fig.axes[0].get_legend() is not None
    with pytest.warns(FutureWarning, match="returns the Figure"):
        assert fig[0].axes is fig.axes[0]
    mine = Figure().add_subplot()
    assert plotting.plot_grasp(small_plan, 0, mine) is mine.figure
    assert small_plan.plot(0).axes[0].get_title() == fig.axes[0].get_title()
