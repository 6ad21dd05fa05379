"""Tests of the DXF reader: every entity kind, blocks, loose pieces, units, bad files."""

import math
import subprocess
import sys

import ezdxf
import numpy as np
import pytest
import shapely
from helpers import ROOT, SHAPES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from shapely import affinity

import planargrasp as pg
from planargrasp.errors import GeometryError, NoRegionError, PlanarGraspWarning, ShapeLoadError
from planargrasp.io._dxf import CHORD_TOLERANCE, MAX_ARC_STEP_DEG, read_dxf
from planargrasp.io._regions import region_from_lines
from planargrasp.io._units import INSUNITS


def new_doc(units=4):
    doc = ezdxf.new("R2010")
    if units is None:
        del doc.header["$INSUNITS"]
    else:
        doc.header["$INSUNITS"] = units
    return doc, doc.modelspace()


def save(doc, tmp_path, name="part.dxf"):
    path = tmp_path / name
    doc.saveas(path)
    return path


def holes(geometry):
    return sum(len(p.interiors) for p in getattr(geometry, "geoms", [geometry]))


def parts(geometry):
    return len(getattr(geometry, "geoms", [geometry]))


def area_tol(geometry, size):
    """Area error allowed by the chord tolerance: the boundary may move in by tol * size."""
    return 2 * CHORD_TOLERANCE * size * geometry.length


def load(doc, tmp_path, **kw):
    geometry, _, _ = read_dxf(save(doc, tmp_path), **kw)
    assert geometry.is_valid
    assert geometry.geom_type in ("Polygon", "MultiPolygon")
    return geometry


# --- entity kinds ---------------------------------------------------------------------------


def test_closed_lwpolyline_rectangle(tmp_path):
    doc, msp = new_doc()
    msp.add_lwpolyline([(1, 2), (41, 2), (41, 22), (1, 22)], close=True)
    g = load(doc, tmp_path)
    assert g.geom_type == "Polygon"
    assert_allclose(g.area, 800.0, rtol=1e-12)
    assert holes(g) == 0
    assert_allclose(g.bounds, (1, 2, 41, 22), atol=1e-9)


@pytest.mark.parametrize("direction", [1, -1])
def test_lwpolyline_bulges_are_arcs(tmp_path, direction):
    # a stadium: 10 x 4 rectangle with semicircular ends of radius 2, drawn either way round
    pts = [(0, 0, 0), (10, 0, 1), (10, 4, 0), (0, 4, 1)]
    if direction < 0:
        # reversed traversal: same segments backwards, bulges negated and shifted
        pts = [(0, 4, 0), (10, 4, -1), (10, 0, 0), (0, 0, -1)]
    doc, msp = new_doc()
    msp.add_lwpolyline(pts, format="xyb", close=True)
    g = load(doc, tmp_path)
    size = math.hypot(14, 4)
    assert_allclose(g.area, 40 + math.pi * 4, atol=area_tol(g, size))
    assert g.area < 40 + math.pi * 4  # chords lie inside convex arcs
    assert_allclose(g.bounds, (-2, 0, 12, 4), atol=CHORD_TOLERANCE * size)


def test_open_lwpolyline_closing_point_off_by_rounding(tmp_path):
    doc, msp = new_doc()
    msp.add_lwpolyline([(0, 0), (3, 0), (3, 3), (0, 3), (1e-15, -1e-15)], close=False)
    g = load(doc, tmp_path)
    assert_allclose(g.area, 9.0, rtol=1e-9)


def test_polyline2d_with_bulge_and_polyline3d(tmp_path):
    doc, msp = new_doc()
    # half disk of radius 5 from a 2D POLYLINE: chord along x, bulge -1 (clockwise, above)
    msp.add_polyline2d([(-5, 0, 0), (5, 0, 1)], format="xyb", close=True)
    # a closed 3D polyline triangle far to the right (projected on XY)
    msp.add_polyline3d([(20, 0, 1), (26, 0, 2), (20, 4, 3)], close=True)
    g = load(doc, tmp_path)
    assert parts(g) == 2
    assert_allclose(g.area, math.pi * 25 / 2 + 12, rtol=1e-4)


def test_loose_lines_form_a_loop(tmp_path):
    doc, msp = new_doc()
    corners = [(0, 0), (10, 0), (10, 10), (0, 10)]
    # each side drawn as two pieces, in scrambled order and direction
    pieces = []
    for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
        m = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
        pieces += [(m, a), (m, b)]
    for a, b in pieces[::3] + pieces[1::3] + pieces[2::3]:
        msp.add_line(a, b)
    g = load(doc, tmp_path)
    assert_allclose(g.area, 100.0, rtol=1e-12)


def test_loose_lines_and_arcs_with_tiny_gaps(tmp_path):
    doc, msp = new_doc()
    eps = 1e-9
    # a D shape: a diameter line and a half-circle arc whose ends miss by eps
    msp.add_line((-3, 0), (3 + eps, eps))
    msp.add_arc((0, 0), 3, 0, 180)
    # a hole made of four quarter arcs
    for k in range(4):
        msp.add_arc((0, 1.5), 0.5, 90 * k, 90 * (k + 1))
    g = load(doc, tmp_path)
    assert holes(g) == 1
    assert_allclose(g.area, math.pi * 9 / 2 - math.pi * 0.25, rtol=1e-4)


def test_circle_area_and_flattening_tolerance(tmp_path):
    doc, msp = new_doc()
    msp.add_circle((5, -3), 7)
    g = load(doc, tmp_path)
    assert_allclose(g.area, math.pi * 49, rtol=1e-4)
    xy = np.asarray(g.exterior.coords)
    r = np.hypot(xy[:, 0] - 5, xy[:, 1] + 3)
    assert_allclose(r, 7.0, atol=1e-6)  # vertices lie on the true circle
    steps = np.diff(np.unwrap(np.arctan2(xy[:, 1] + 3, xy[:, 0] - 5)))
    assert np.abs(steps).max() <= math.radians(MAX_ARC_STEP_DEG) + 1e-9
    # sagitta of the longest chord within the stated tolerance
    sagitta = 7 * (1 - np.cos(np.abs(steps).max() / 2))
    assert sagitta <= CHORD_TOLERANCE * 14 * math.sqrt(2) * 1.01


def test_mirrored_circle_extrusion(tmp_path):
    doc, msp = new_doc()
    # OCS with extrusion -z: OCS x maps to WCS -x
    msp.add_circle((5, 2), 1, dxfattribs={"extrusion": (0, 0, -1)})
    g = load(doc, tmp_path)
    assert_allclose(g.centroid.coords[0], (-5, 2), atol=1e-6)


def test_full_and_partial_ellipse(tmp_path):
    doc, msp = new_doc()
    msp.add_ellipse((0, 0), major_axis=(4, 0), ratio=0.5)  # 4 x 2 semi-axes
    # right half of an ellipse, closed by a line on its minor axis
    msp.add_ellipse((20, 0), major_axis=(0, 3), ratio=1 / 3, start_param=0, end_param=math.pi)
    msp.add_line((20, 3), (20, -3))
    g = load(doc, tmp_path)
    assert parts(g) == 2
    full, half = sorted(g.geoms, key=lambda p: p.centroid.x)
    size = math.hypot(*np.subtract(g.bounds[2:], g.bounds[:2]))
    assert_allclose(full.area, math.pi * 8, atol=area_tol(full, size))
    assert_allclose(half.area, math.pi * 3 * 1 / 2, atol=area_tol(half, size))
    assert half.bounds[0] < 20 - 0.99  # the half bulges to -x (start 0 at +y, going ccw)


def test_spline_from_control_points(tmp_path):
    doc, msp = new_doc()
    # clamped quadratic with 3 control points = quadratic Bezier, apex height 1
    msp.add_open_spline([(0, 0), (1, 2), (2, 0)], degree=2)
    msp.add_line((2, 0), (0, 0))
    g = load(doc, tmp_path)
    assert_allclose(g.area, 4 / 3, atol=area_tol(g, math.hypot(2, 1)))


def test_spline_from_fit_points_only(tmp_path):
    doc, msp = new_doc()
    t = np.linspace(0, math.pi, 13)
    spline = msp.add_spline(np.column_stack([10 * np.cos(t), 10 * np.sin(t)]).tolist())
    assert spline.control_point_count() == 0  # the case trimesh's reader crashes on
    msp.add_line((-10, 0), (10, 0))
    g = load(doc, tmp_path)
    assert_allclose(g.area, math.pi * 50, rtol=1e-3)


def test_closed_periodic_spline(tmp_path):
    doc, msp = new_doc()
    t = np.linspace(0, 2 * math.pi, 8, endpoint=False)
    msp.add_spline().set_closed(np.column_stack([5 * np.cos(t), 3 * np.sin(t), 0 * t]).tolist())
    g = load(doc, tmp_path)
    # the uniform periodic cubic B-spline of the 8 control points, evaluated independently
    ctrl = np.column_stack([5 * np.cos(t), 3 * np.sin(t)])
    u = np.linspace(0, 1, 200, endpoint=False)[:, None]
    basis = [(1 - u) ** 3, 3 * u**3 - 6 * u**2 + 4, -3 * u**3 + 3 * u**2 + 3 * u + 1, u**3]
    fine = np.concatenate(
        [sum(b * ctrl[(i + k) % 8] for k, b in enumerate(basis)) / 6 for i in range(8)]
    )
    expected = shapely.Polygon(fine)
    assert expected.is_valid
    assert_allclose(g.area, expected.area, atol=area_tol(g, 10 * math.sqrt(2)))
    assert g.symmetric_difference(expected).area < 1e-3


def test_binary_dxf(tmp_path):
    doc, msp = new_doc()
    msp.add_circle((0, 0), 2)
    path = tmp_path / "binary.dxf"
    doc.saveas(path, fmt="bin")
    assert path.read_bytes().startswith(b"AutoCAD Binary DXF")
    g, unit, _ = read_dxf(path)
    assert_allclose(g.area, 4 * math.pi, rtol=1e-4)
    assert unit == "mm"


def test_hatch_polyline_paths_with_hole(tmp_path):
    doc, msp = new_doc()
    hatch = msp.add_hatch()
    hatch.paths.add_polyline_path([(0, 0), (10, 0), (10, 10), (0, 10)])
    hatch.paths.add_polyline_path([(3, 3, 0), (7, 3, 1), (7, 7, 0), (3, 7, 1)])
    g = load(doc, tmp_path)
    assert holes(g) == 1
    # the hole is a 4 x 4 square with two outward semicircles of radius 2
    assert_allclose(g.area, 100 - (16 + math.pi * 4), atol=area_tol(g, math.hypot(10, 10)))


def test_hatch_edge_path_lines_arcs_ellipse_spline(tmp_path):
    doc, msp = new_doc()
    hatch = msp.add_hatch()
    edges = hatch.paths.add_edge_path()
    # clockwise loop: top line right-to-left is drawn last; right side is a cw half circle
    edges.add_line((0, 0), (0, 4))
    edges.add_line((0, 4), (6, 4))
    edges.add_arc((6, 2), radius=2, start_angle=-90, end_angle=90, ccw=False)
    edges.add_line((6, 0), (0, 0))
    hatch2 = msp.add_hatch()
    e2 = hatch2.paths.add_edge_path()
    e2.add_ellipse((20, 0), major_axis=(3, 0), ratio=0.5, start_angle=0, end_angle=180)
    e2.add_spline(control_points=[(17, 0), (20, -2), (23, 0)], degree=2)
    g = load(doc, tmp_path)
    assert parts(g) == 2
    d, lens = sorted(g.geoms, key=lambda p: p.centroid.x)
    size = math.hypot(*np.subtract(g.bounds[2:], g.bounds[:2]))
    assert_allclose(d.area, 24 + math.pi * 2, atol=area_tol(d, size))
    assert_allclose(lens.area, math.pi * 4.5 / 2 + 4, atol=area_tol(lens, size))


def test_hatch_over_its_outline_adds_nothing(tmp_path):
    doc, msp = new_doc()
    msp.add_circle((0, 0), 5)
    msp.add_circle((0, 0), 2)
    hatch = msp.add_hatch()
    e = hatch.paths.add_edge_path()
    e.add_arc((0, 0), 5)
    e2 = hatch.paths.add_edge_path()
    e2.add_arc((0, 0), 2)
    g = load(doc, tmp_path)
    assert holes(g) == 1
    assert_allclose(g.area, math.pi * 21, rtol=1e-4)


# --- nesting -------------------------------------------------------------------------------


def square(msp, c, h):
    msp.add_lwpolyline([(c - h, -h), (c + h, -h), (c + h, h), (c - h, h)], close=True)


def test_even_odd_nesting_hole_and_island(tmp_path):
    doc, msp = new_doc()
    for h in (10, 6, 3):
        square(msp, 0, h)
    g = load(doc, tmp_path)
    assert parts(g) == 2
    assert holes(g) == 1
    assert_allclose(g.area, 400 - 144 + 36)


def test_crossing_loops_even_odd(tmp_path):
    doc, msp = new_doc()
    square(msp, 0, 2)
    msp.add_lwpolyline([(0, -1), (4, -1), (4, 3), (0, 3)], close=True)  # overlap 2 x 3
    g = load(doc, tmp_path)
    assert_allclose(g.area, 16 + 16 - 2 * 6)
    assert holes(g) == 0 and parts(g) == 2  # two L shapes touching at corners


def test_centre_line_does_not_split_region(tmp_path):
    doc, msp = new_doc()
    square(msp, 0, 5)
    msp.add_circle((0, 0), 2)
    msp.add_line((-8, 0), (8, 0))  # crosses outline and hole, sticking out both sides
    msp.add_line((0, -5), (0, 5))  # touches the outline at both ends
    g = load(doc, tmp_path)
    assert holes(g) == 1
    assert_allclose(g.area, 100 - math.pi * 4, rtol=1e-4)


def test_duplicated_outline_counts_once(tmp_path):
    doc, msp = new_doc()
    square(msp, 0, 5)
    square(msp, 0, 5)
    for a, b in [((-5, -5), (5, -5)), ((5, -5), (5, 5))]:
        msp.add_line(a, b)
    g = load(doc, tmp_path)
    assert_allclose(g.area, 100)


def test_region_from_lines_directly():
    ring = np.array([(0, 0), (4, 0), (4, 4), (0, 4), (0, 0)], float)
    g = region_from_lines([ring, ring[1:3] * 0.5 + 1])  # plus a dangling segment inside
    assert_allclose(g.area, 16)
    assert region_from_lines([]).is_empty
    assert region_from_lines([ring[:3]]).is_empty  # open


# --- blocks --------------------------------------------------------------------------------


def test_block_insert_with_scale_rotation_and_offset(tmp_path):
    doc, msp = new_doc()
    block = doc.blocks.new("PLATE")
    block.add_lwpolyline([(0, 0), (4, 0), (4, 2), (0, 2)], close=True)
    block.add_circle((1, 1), 0.5)
    msp.add_blockref("PLATE", (100, 50), dxfattribs={"xscale": 2, "yscale": 3, "rotation": 30})
    g = load(doc, tmp_path)
    assert holes(g) == 1
    assert_allclose(g.area, 6 * (8 - math.pi * 0.25), rtol=1e-4)
    expected = affinity.rotate(
        affinity.scale(shapely.box(0, 0, 4, 2), 2, 3, origin=(0, 0)), 30, origin=(0, 0)
    )
    expected = affinity.translate(expected, 100, 50)
    assert_allclose(shapely.Polygon(g.exterior).symmetric_difference(expected).area, 0, atol=1e-6)
    # the hole is an ellipse now (non-uniform scale): semi-axes 1 and 1.5
    hole = shapely.Polygon(g.interiors[0])
    assert_allclose(hole.area, math.pi * 1.5 * 1.0, rtol=1e-4)


def test_nested_blocks_and_layer_inheritance(tmp_path):
    doc, msp = new_doc()
    doc.layers.add("PART")
    doc.layers.add("NOTES")
    inner = doc.blocks.new("HOLE")
    inner.add_circle((0, 0), 1)  # layer 0: takes the layer of the reference
    outer = doc.blocks.new("PLATE")
    outer.add_lwpolyline([(-5, -5), (5, -5), (5, 5), (-5, 5)], close=True)
    outer.add_blockref("HOLE", (2, 0))
    outer.add_blockref("HOLE", (-2, 0))
    msp.add_blockref("PLATE", (0, 0), dxfattribs={"layer": "PART"})
    msp.add_circle((50, 0), 3, dxfattribs={"layer": "NOTES"})
    g = load(doc, tmp_path, layer="PART")
    assert holes(g) == 2
    assert_allclose(g.area, 100 - 2 * math.pi, rtol=1e-4)
    both = load(doc, tmp_path, layer=["part", "notes"])
    assert parts(both) == 2
    assert parts(load(doc, tmp_path)) == 2


def test_minsert_array(tmp_path):
    doc, msp = new_doc()
    block = doc.blocks.new("SQ")
    block.add_lwpolyline([(0, 0), (1, 0), (1, 1), (0, 1)], close=True)
    ref = msp.add_blockref("SQ", (0, 0))
    ref.grid(size=(2, 3), spacing=(2, 2))
    g = load(doc, tmp_path)
    assert parts(g) == 6
    assert_allclose(g.area, 6)


def test_unknown_layer_is_refused(tmp_path):
    doc, msp = new_doc()
    square(msp, 0, 1)
    with pytest.raises(ShapeLoadError, match="OUTLINE.*layers in the drawing: 0"):
        read_dxf(save(doc, tmp_path), layer="OUTLINE")


# --- units ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("code", "name", "mm"),
    [(1, "in", 25.4), (2, "ft", 304.8), (4, "mm", 1.0), (5, "cm", 10.0), (6, "m", 1000.0)],
)
def test_units_from_insunits(tmp_path, code, name, mm):
    doc, msp = new_doc(code)
    square(msp, 0, 1)
    _, unit, per = read_dxf(save(doc, tmp_path))
    assert (unit, per) == (name, mm)
    assert INSUNITS[code] == (name, mm)


@pytest.mark.parametrize("code", [0, None, 99])
def test_units_unknown(tmp_path, code):
    doc, msp = new_doc(code)
    square(msp, 0, 1)
    _, unit, per = read_dxf(save(doc, tmp_path))
    assert unit is None and per is None


# --- damaged and bad files -----------------------------------------------------------------


def test_damaged_dxf_opened_by_recover(tmp_path):
    # an R12-style file with only an ENTITIES section and no EOF marker
    text = (
        "  0\nSECTION\n  2\nENTITIES\n"
        + "".join(
            f"  0\nLINE\n  8\n0\n 10\n{a[0]}\n 20\n{a[1]}\n 11\n{b[0]}\n 21\n{b[1]}\n"
            for a, b in [((0, 0), (5, 0)), ((5, 0), (5, 2)), ((5, 2), (0, 2)), ((0, 2), (0, 0))]
        )
        + "  0\nENDSEC\n"
    )
    path = tmp_path / "damaged.dxf"
    path.write_text(text)
    with pytest.raises(ezdxf.DXFStructureError):
        ezdxf.readfile(path)  # the strict reader refuses it
    g, unit, _ = read_dxf(path)
    assert_allclose(g.area, 10)
    assert unit is None


def write(tmp_path, name, data):
    path = tmp_path / name
    (path.write_bytes if isinstance(data, bytes) else path.write_text)(data)
    return path


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda d: d / "missing.dxf", "no such file"),
        (lambda d: d, "directory"),
        (lambda d: write(d, "empty.dxf", ""), "empty"),
        (lambda d: write(d, "notes.dxf", "this is a text file\nnot a drawing\n"), "not a readable"),
        (
            lambda d: write(d, "noise.dxf", np.random.default_rng(7).bytes(4000)),
            "not a readable",
        ),
    ],
    ids=["missing", "directory", "empty", "text", "binary-noise"],
)
def test_unreadable_files(tmp_path, make, match):
    path = make(tmp_path)
    with pytest.raises(ShapeLoadError, match=match) as info:
        read_dxf(path)
    assert str(path) in str(info.value)
    assert not isinstance(info.value, NoRegionError)


def test_drawing_without_entities(tmp_path):
    doc, _ = new_doc()
    with pytest.raises(ShapeLoadError, match="no entities") as info:
        read_dxf(save(doc, tmp_path))
    assert not isinstance(info.value, NoRegionError)


def test_only_text_is_no_region(tmp_path):
    doc, msp = new_doc()
    msp.add_text("hello")
    msp.add_point((1, 1))
    with pytest.raises(NoRegionError, match="POINT, TEXT"):
        read_dxf(save(doc, tmp_path))


def test_open_lines_only_is_no_region(tmp_path):
    doc, msp = new_doc()
    msp.add_lwpolyline([(0, 0), (4, 0), (4, 4), (0, 4)], close=False)  # three sides
    msp.add_line((10, 0), (12, 3))
    msp.add_arc((20, 0), 2, 0, 270)
    with pytest.raises(NoRegionError, match="open lines") as info:
        read_dxf(save(doc, tmp_path))
    assert "part.dxf" in str(info.value)


def test_zero_area_loop_is_no_region(tmp_path):
    doc, msp = new_doc()
    msp.add_lwpolyline([(0, 0), (4, 0), (8, 0)], close=True)  # collinear: zero area
    with pytest.raises(NoRegionError):
        read_dxf(save(doc, tmp_path))


def test_bad_layer_argument(tmp_path):
    doc, msp = new_doc()
    square(msp, 0, 1)
    with pytest.raises(ValueError, match="layer"):
        read_dxf(save(doc, tmp_path), layer=[])


def test_geometry_error_is_a_shape_load_error():
    assert issubclass(GeometryError, ShapeLoadError)


# --- properties ----------------------------------------------------------------------------


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    w=st.floats(1.0, 1e4),
    aspect=st.floats(0.2, 5.0),
    r_frac=st.floats(0.05, 0.4),
    angle=st.floats(0, 360),
    pieces=st.integers(1, 5),
    noise=st.floats(0, 1e-8),
)
def test_plate_with_hole_from_loose_pieces(tmp_path, w, aspect, r_frac, angle, pieces, noise):
    # a w x h plate drawn as a chain of loose lines (ends jittered by noise * size), with a
    # circular hole; rotated through a block reference
    h = w * aspect
    r = r_frac * min(w, h)
    doc, msp = new_doc()
    block = doc.blocks.new("P")
    corners = np.array([(0, 0), (w, 0), (w, h), (0, h), (0, 0)], float)
    size = math.hypot(w, h)
    rng = np.random.default_rng(0)
    for a, b in zip(corners[:-1], corners[1:], strict=True):
        ts = np.linspace(0, 1, pieces + 1)
        pts = a + ts[:, None] * (b - a)
        for p, q in zip(pts[:-1], pts[1:], strict=True):
            jitter = rng.uniform(-1, 1, (2, 2)) * noise * size
            block.add_line(tuple(p + jitter[0]), tuple(q + jitter[1]))
    block.add_circle((w / 2, h / 2), r)
    msp.add_blockref("P", (0, 0), dxfattribs={"rotation": angle})
    g, _, _ = read_dxf(save(doc, tmp_path, f"p{pieces}.dxf"))
    assert g.is_valid and holes(g) == 1
    assert_allclose(g.area, w * h - math.pi * r * r, atol=area_tol(g, size))


# --- the bundled part and its generator ----------------------------------------------------

FLANGE = SHAPES / "flange.dxf"


def flange_area():
    corners = 4 * (1 - math.pi / 4) * 8.0**2
    holes = math.pi * 13.0**2 + 4 * math.pi * 4.25**2
    slot = 20 * 8 + math.pi * 4.0**2
    return 120 * 70 - corners - holes - slot


def test_bundled_flange():
    g, unit, mm = read_dxf(FLANGE)
    assert g.is_valid and g.geom_type == "Polygon"
    assert (unit, mm) == ("mm", 1.0)
    assert holes(g) == 6  # bore, four bolt holes, slot: centre lines and notes change nothing
    assert_allclose(g.bounds, (-60, -35, 60, 35), atol=1e-9)
    assert_allclose(g.area, flange_area(), atol=area_tol(g, math.hypot(120, 90)))
    outline, _, _ = read_dxf(FLANGE, layer="OUTLINE")
    assert holes(outline) == 0
    assert_allclose(outline.area, 120 * 70 - 4 * (1 - math.pi / 4) * 64, rtol=1e-4)
    with pytest.raises(NoRegionError, match="open lines"):
        read_dxf(FLANGE, layer="CENTER")


@pytest.mark.slow  # two runs of scripts/make_cad_shapes.py, 2-5 s each
def test_generator_is_deterministic(tmp_path):
    script = ROOT / "scripts" / "make_cad_shapes.py"
    outs = [tmp_path / "a", tmp_path / "b"]
    # two independent runs, side by side (2 s each, mostly imports)
    procs = [
        subprocess.Popen(
            [sys.executable, str(script), "--out", str(out)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        for out in outs
    ]
    for proc in procs:
        _, err = proc.communicate()
        assert proc.returncode == 0, err.decode()
    for name in ("flange.dxf", "bracket.stl"):
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes()
    regenerated, _, _ = read_dxf(outs[0] / "flange.dxf")
    bundled, _, _ = read_dxf(FLANGE)
    assert regenerated.symmetric_difference(bundled).area < 1e-9


def _open_plate(tmp_path, gap, name):
    """A 516-unit plate whose outline is an open polyline with ends ``gap`` apart, and 3 holes."""
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    msp = doc.modelspace()
    msp.add_lwpolyline([(gap, 0), (516, 0), (516, 300), (0, 300), (0, 0)], close=False)
    for x in (100, 250, 400):
        msp.add_lwpolyline([(x, 100), (x + 20, 100), (x + 20, 120), (x, 120)], close=True)
    path = tmp_path / name
    doc.saveas(path)
    return path


def test_cad_noise_gaps_close_and_near_gaps_are_reported(tmp_path):
    import warnings

    # 0.6 um on a 516-unit drawing (1.2e-6 of the size): CAD noise, the plate loads.
    plate = pg.load(_open_plate(tmp_path, 6e-4, "noise.dxf"))
    assert plate.area == pytest.approx(516 * 300 - 3 * 400) and len(plate.parts) == 1
    # A gap of 0.5 units (8e-4 of the size) is over the default tolerance: the outline is left
    # out, which is said, and join_tolerance closes it.
    path = _open_plate(tmp_path, 0.5, "gap.dxf")
    with pytest.raises(GeometryError, match="an outline does not close .* up to 0.5 .* refusing"):
        pg.load(path)  # its holes alone would be a confidently wrong part
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        closed = pg.load(path, join_tolerance=0.6)
    assert len(closed.parts) == 1 and len(closed.geometry.interiors) == 3
    with pytest.raises(pg.errors.InputError, match="join_tolerance"):
        pg.load(path, join_tolerance=-1)


def test_a_bad_block_reference_is_left_out_and_named(tmp_path, monkeypatch):
    """One INSERT that cannot be expanded no longer refuses the sheet: the others load."""
    ezdxf = pytest.importorskip("ezdxf")
    from ezdxf.entities import Insert

    doc = ezdxf.new()
    for name in ("GOOD", "BAD"):
        doc.blocks.new(name).add_lwpolyline([(0, 0), (10, 0), (10, 10), (0, 10)], close=True)
    msp = doc.modelspace()
    msp.add_blockref("GOOD", (0, 0))
    msp.add_blockref("BAD", (20, 0), dxfattribs={"zscale": 0})
    path = tmp_path / "sheet.dxf"
    doc.saveas(path)
    real = Insert.virtual_entities

    def broken(self, *args, **kwargs):
        if self.dxf.name == "BAD":
            raise ZeroDivisionError("float division by zero")
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Insert, "virtual_entities", broken)
    with pytest.warns(PlanarGraspWarning, match="1 block reference.*'BAD'.*float division"):
        shape = pg.load(path)
    assert shape.area == 100.0 and shape.bounds[2] == 10.0
    monkeypatch.setattr(Insert, "virtual_entities", real)
    assert pg.load(path).area == 200.0  # a z scale of 0 is moot for planar content


def test_a_hole_that_does_not_close_is_reported(tmp_path):
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (516, 0), (516, 300), (0, 300)], close=True)
    msp.add_lwpolyline([(100.5, 100), (120, 100), (120, 120), (100, 120), (100, 100)])
    path = tmp_path / "slot.dxf"
    doc.saveas(path)
    with pytest.warns(PlanarGraspWarning, match=r"2 curve ends nearly meet \(gaps up to 0.5 "):
        plate = pg.load(path)
    assert plate.area == 516 * 300  # the open hole is left out, and that is said
    assert len(pg.load(path, join_tolerance=0.6).geometry.interiors) == 1


def test_fill_outer_gives_the_silhouette(tmp_path):
    plate = pg.load(SHAPES / "plate-with-hole.wkt")
    outer = pg.load(SHAPES / "plate-with-hole.wkt", fill="outer")
    assert len(plate.geometry.interiors) == 1 and len(outer.geometry.interiors) == 0
    assert outer.area == pytest.approx(shapely_area(plate.geometry.exterior))
    with pytest.raises(pg.errors.InputError, match="fill"):
        pg.load(SHAPES / "plate-with-hole.wkt", fill="inner")


def shapely_area(ring):
    import shapely

    return shapely.Polygon(ring).area


def test_open_lines_that_close_nothing_do_not_split_or_flip_the_part(tmp_path):
    """Leader lines crossing a plate close a cell that even-odd made a hole: they are ignored
    (they close nothing: the area the linework encloses is the same without them), and named."""
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (100, 0), (100, 60), (0, 60)], close=True,
                       dxfattribs={"layer": "CUT"})  # fmt: skip
    msp.add_circle((75, 30), 10, dxfattribs={"layer": "CUT"})
    for a, b in (((-10, 10), (60, 10)), ((20, 5), (40, 40)), ((50, 5), (30, 40))):
        msp.add_line(a, b, dxfattribs={"layer": "NOTES"})
    msp.add_line((110, 45), (75, 30), dxfattribs={"layer": "NOTES"})  # a leader into the hole
    msp.add_line((50, -10), (50, 70), dxfattribs={"layer": "CENTER"})  # changes nothing alone
    path = tmp_path / "leaders.dxf"
    doc.saveas(path)
    with pytest.warns(PlanarGraspWarning, match=r"open line\(s\) that close nothing .* ignored "
                      r".*'NOTES'"):  # fmt: skip
        part = pg.load(path)
    cut = pg.load(path, layer="CUT")
    assert len(part.parts) == 1 and len(part.geometry.interiors) == 1
    # the same part (the circle is flattened for a slightly larger drawing: 1e-5 of the area)
    assert part.geometry.symmetric_difference(cut.geometry).area < 2e-5 * cut.area
    assert part.area > 5600  # the triangle of leaders is material, not a hole


def test_lines_that_enclose_area_are_kept(tmp_path):
    """A rectangle drawn as four lines overshooting at the corners: every end is free, but the
    lines enclose the rectangle, so they stay (and nothing is said)."""
    import warnings

    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    msp = doc.modelspace()
    for a, b in (((-2, 0), (52, 0)), ((50, -2), (50, 32)), ((52, 30), (-2, 30)),
                 ((0, 32), (0, -2))):  # fmt: skip
        msp.add_line(a, b)
    path = tmp_path / "overshoot.dxf"
    doc.saveas(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PlanarGraspWarning)
        part = pg.load(path)
    assert part.area == pytest.approx(1500.0)


def test_centre_and_hidden_lines_are_never_part_edges(tmp_path):
    import warnings

    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new(setup=True)  # the standard linetypes
    doc.layers.add("AXES", linetype="CENTER")
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (100, 0), (100, 60), (0, 60)], close=True)
    for a, b in (((-10, 10), (60, 10)), ((20, 5), (40, 40)), ((50, 5), (30, 40))):
        msp.add_line(a, b, dxfattribs={"layer": "AXES"})  # would close a cell: ignored
    msp.add_line((-5, 30), (105, 30), dxfattribs={"linetype": "HIDDEN"})
    path = tmp_path / "axes.dxf"
    doc.saveas(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert pg.load(path).area == 6000


def test_extension_lines_near_the_part_are_not_a_lost_outline(tmp_path):
    """Open lines that nearly meet but close nothing bigger (hand-drawn dimension extension
    lines beyond the part) are reported, never refused."""
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (100, 0), (100, 60), (0, 60)], close=True)
    msp.add_line((101, 0), (130, 0))  # extension lines, out to the right
    msp.add_line((101, 60), (130, 60))
    msp.add_line((130.5, 0), (130.5, 60))  # the dimension line, 0.5 short of both
    path = tmp_path / "dims.dxf"
    doc.saveas(path)
    with pytest.warns(PlanarGraspWarning, match="nearly meet"):
        assert pg.load(path).area == 6000  # joined, the gaps would close no larger outline


def test_a_drawing_of_many_parts_lists_its_layers(tmp_path):
    """The fix for a drawing of a part, its guides and its texts is --layer: say the layers."""
    import ezdxf

    import planargrasp as pg
    from planargrasp.errors import MultiplePartsError

    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    for k in range(3):
        msp.add_lwpolyline([(50 * k, 0), (50 * k + 40, 0), (50 * k + 40, 20), (50 * k, 20)],
                           close=True, dxfattribs={"layer": "gear"})  # fmt: skip
    for k in range(4):
        msp.add_circle((30 * k + 5, 60), 3, dxfattribs={"layer": "gear_guides"})
    path = tmp_path / "sheet.dxf"
    doc.saveas(path)
    with pytest.raises(MultiplePartsError) as err:
        pg.plan(pg.load(path), fingers=3, mu=0.5, count=16)
    said = str(err.value)
    assert "7 disjoint parts" in said and "--part all" in said
    assert "'gear_guides' (4 curves), 'gear' (3 curves)" in said and "--layer NAME" in said
    one = pg.load(path, layer="gear", part=0)  # what the message says to do
    assert one.area == 800
    single = tmp_path / "one.dxf"
    doc2 = ezdxf.new()
    for k in range(2):
        doc2.modelspace().add_circle((30 * k, 0), 3)
    doc2.saveas(single)
    with pytest.raises(MultiplePartsError) as err:
        pg.plan(pg.load(single), fingers=3, mu=0.5, count=16)
    assert "layers" not in str(err.value)  # one layer: nothing to choose


def test_a_file_of_too_many_entities_is_refused_before_parsing(tmp_path, monkeypatch):
    """The record count is read from the text (a file of a million LINEs: refused at once)."""
    from planargrasp.io import _dxf

    doc, msp = new_doc()
    for k in range(40):  # a square of 40 short lines
        a, b = k % 10, k // 10
        corners = [(0, 0), (10, 0), (10, 10), (0, 10), (0, 0)]
        (x0, y0), (x1, y1) = corners[b], corners[b + 1]
        msp.add_line((x0 + (x1 - x0) * a / 10, y0 + (y1 - y0) * a / 10),
                     (x0 + (x1 - x0) * (a + 1) / 10, y0 + (y1 - y0) * (a + 1) / 10))  # fmt: skip
    path = save(doc, tmp_path)
    geometry, _, _ = read_dxf(path)
    assert geometry.area == pytest.approx(100.0)
    monkeypatch.setattr(_dxf, "MAX_DXF_ENTITIES", 30)
    with pytest.raises(ShapeLoadError, match="more than 30 entities; planargrasp reads at most"):
        read_dxf(path)
