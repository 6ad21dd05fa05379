"""Tests of the SVG loader (planargrasp.io._svg.read_svg) against known areas and containment."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import shapely
from helpers import ROOT, SHAPES
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import planargrasp as pg
from planargrasp.errors import (
    GeometryError,
    InputError,
    NoRegionError,
    PlanarGraspWarning,
    ShapeLoadError,
)
from planargrasp.io._svg import CHORD_TOLERANCE, read_svg

DATA = ROOT / "tests" / "data" / "svg"
HEAD = '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"'


def write(tmp_path, body, attrs='viewBox="0 0 100 100"', name="drawing.svg"):
    path = tmp_path / name
    path.write_text(f"{HEAD} {attrs}>{body}</svg>")
    return path


def load(tmp_path, body, attrs='viewBox="0 0 100 100"', **options):
    geometry, _unit, _mm = read_svg(write(tmp_path, body, attrs), **options)
    assert geometry.is_valid
    return geometry


def chord_tolerance(geometry):
    minx, miny, maxx, maxy = geometry.bounds
    return CHORD_TOLERANCE * math.hypot(maxx - minx, maxy - miny)


def assert_area(geometry, area, tol=None):
    """Area within what chords of the stated tolerance can lose or gain."""
    slack = geometry.length * (chord_tolerance(geometry) if tol is None else tol)
    assert abs(geometry.area - area) <= slack, (geometry.area, area, slack)


def holes(geometry):
    return sum(len(p.interiors) for p in getattr(geometry, "geoms", [geometry]))


def bezier(points, t):
    """Dense evaluation of a Bézier curve of any degree, for reference areas."""
    points = np.asarray(points, dtype=float)
    n = len(points) - 1
    coefficients = np.array([math.comb(n, k) for k in range(n + 1)])
    t = t[:, None]
    basis = coefficients * t ** np.arange(n + 1) * (1 - t) ** (n - np.arange(n + 1))
    return basis @ points


def shoelace(points):
    x, y = points[:, 0], points[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


# ---------------------------------------------------------------- units


@pytest.mark.parametrize(
    ("attrs", "ppi", "unit", "mm_per_unit"),
    [
        ('width="100mm" height="100mm" viewBox="0 0 50 50"', 96.0, "mm", 2.0),
        ('width="10cm" height="5cm" viewBox="0 0 100 50"', 96.0, "cm", 1.0),
        ('width="2in" height="2in" viewBox="0 0 10 10"', 96.0, "in", 5.08),
        ('width="72pt" height="72pt" viewBox="0 0 72 72"', 96.0, "pt", 25.4 / 72),
        ('width="96" height="96" viewBox="0 0 48 48"', 96.0, "px", 2 * 25.4 / 96),
        ('width="96px" height="96px" viewBox="0 0 48 48"', 72.0, "px", 2 * 25.4 / 72),
        ('viewBox="0 0 10 10"', 96.0, "px", 25.4 / 96),
        ('viewBox="0 0 10 10"', 72.0, "px", 25.4 / 72),
        ("", 96.0, "px", 25.4 / 96),
        ('width="100%" height="100%" viewBox="0 0 10 10"', 96.0, "px", 25.4 / 96),
        # no viewBox: one user unit is one px whatever the physical size
        ('width="50mm" height="50mm"', 96.0, "mm", 25.4 / 96),
        # different scales in x and y: meet takes the smaller one
        ('width="100mm" height="50mm" viewBox="0 0 10 10"', 96.0, "mm", 5.0),
        (
            'width="100mm" height="50mm" viewBox="0 0 10 10" preserveAspectRatio="xMidYMid slice"',
            96.0,
            "mm",
            10.0,
        ),  # fmt: skip
    ],
)
def test_units(tmp_path, attrs, ppi, unit, mm_per_unit):
    path = write(tmp_path, '<rect x="1" y="1" width="2" height="3"/>', attrs)
    geometry, declared, mm = read_svg(path, ppi=ppi)
    assert declared == unit
    assert_allclose(mm, mm_per_unit, rtol=1e-12)
    # the geometry stays in user units whatever the physical size
    assert_allclose(geometry.bounds, (1, -4, 3, -1), atol=1e-9)


def test_viewbox_origin_is_kept_and_y_flipped(tmp_path):
    body = '<rect x="12" y="25" width="4" height="2"/>'
    geometry = load(tmp_path, body, 'width="40mm" height="40mm" viewBox="10 20 20 20"')
    assert_allclose(geometry.bounds, (12, -27, 16, -25), atol=1e-9)
    assert geometry.area == pytest.approx(8.0)


# ---------------------------------------------------------------- path commands


def test_lines_with_relative_and_axis_commands(tmp_path):
    geometry = load(tmp_path, '<path d="M10 10 h30 v20 H10 z m50 0 l10 0 l0 10 l-10 0 Z"/>')
    assert geometry.area == pytest.approx(30 * 20 + 100)
    assert len(geometry.geoms) == 2


def test_quadratic_bezier(tmp_path):
    # parabola with apex at half the control height: area 2/3 * base * 5
    geometry = load(tmp_path, '<path d="M0 0 Q 5 10 10 0 Z"/>')
    assert_area(geometry, 2 / 3 * 10 * 5)


def test_quadratic_smooth_pair_is_two_lobes(tmp_path):
    geometry = load(tmp_path, '<path d="M0 50 Q 5 40 10 50 T 20 50 Z"/>')
    # two lobes of area 2/3 * 10 * 5 each, on either side of the chord
    assert_area(geometry, 2 * (2 / 3 * 10 * 5))


def test_cubic_bezier_area(tmp_path):
    controls = [(0, 0), (0, 30), (40, 30), (40, 0)]
    d = "M0 0 C 0 30 40 30 40 0 Z"
    geometry = load(tmp_path, f'<path d="{d}"/>')
    reference = shoelace(bezier(controls, np.linspace(0, 1, 200_001)))
    assert_area(geometry, reference)
    assert geometry.area < reference  # chords lie inside a convex curve


def test_smooth_cubic_shorthand(tmp_path):
    # S reflects the previous control point: a symmetric S-curve closed by its chord
    geometry = load(tmp_path, '<path d="M0 50 C 0 30 20 30 20 50 S 40 70 40 50 Z"/>')
    first = shoelace(bezier([(0, 50), (0, 30), (20, 30), (20, 50)], np.linspace(0, 1, 100_001)))
    assert_area(geometry, 2 * first)


@pytest.mark.parametrize(
    ("d", "area"),
    [
        ("M0 50 A 25 25 0 0 1 50 50 Z", math.pi * 25**2 / 2),  # half disk
        ("M0 50 A 25 25 0 0 0 50 50 Z", math.pi * 25**2 / 2),  # the other half
        ("M0 50 A 1 1 0 0 1 50 50 Z", math.pi * 25**2 / 2),  # radii too small: scaled up
        # a full ellipse 30 x 15 turned by 30 degrees, from two arcs
        (
            f"M{50 + 30 * math.cos(math.pi / 6)} {50 + 30 * math.sin(math.pi / 6)} "
            f"A 30 15 30 1 1 {50 - 30 * math.cos(math.pi / 6)} {50 - 30 * math.sin(math.pi / 6)} "
            f"A 30 15 30 1 1 {50 + 30 * math.cos(math.pi / 6)} {50 + 30 * math.sin(math.pi / 6)} Z",
            math.pi * 30 * 15,
        ),
        # large-arc flag: three quarters of a disk plus the triangle to the centre
        ("M50 25 A 25 25 0 1 1 25 50 L 50 50 Z", 0.75 * math.pi * 25**2),
    ],
)
def test_elliptical_arcs(tmp_path, d, area):
    assert_area(load(tmp_path, f'<path d="{d}"/>'), area)


def test_rotated_ellipse_arc_extent(tmp_path):
    # ellipse 30 x 10 turned by 90 degrees: tall, not wide
    geometry = load(tmp_path, '<path d="M50 20 A 30 10 90 1 1 50 80 A 30 10 90 1 1 50 20 Z"/>')
    minx, miny, maxx, maxy = geometry.bounds
    assert_allclose([maxx - minx, maxy - miny], [20, 60], rtol=1e-3)


# ---------------------------------------------------------------- basic shapes


def test_rect_and_rounded_rect(tmp_path):
    assert load(tmp_path, '<rect x="5" y="5" width="40" height="20"/>').area == pytest.approx(800)
    rounded = load(tmp_path, '<rect x="5" y="5" width="40" height="20" rx="5"/>')
    assert_area(rounded, 800 - (4 - math.pi) * 25)
    elliptic = load(tmp_path, '<rect x="5" y="5" width="40" height="20" rx="8" ry="4"/>')
    assert_area(elliptic, 800 - (4 - math.pi) * 8 * 4)
    # a rounded corner cuts the corner point off
    assert not rounded.covers(shapely.Point(5.2, -5.2))
    assert rounded.contains(shapely.Point(6.5, -6.5))


def test_circle_area_and_chord_tolerance(tmp_path):
    radius, cx, cy = 30.0, 50.0, 40.0
    geometry = load(tmp_path, f'<circle cx="{cx}" cy="{cy}" r="{radius}"/>')
    tol = chord_tolerance(geometry)
    ring = np.asarray(geometry.exterior.coords)
    distance = np.hypot(ring[:, 0] - cx, ring[:, 1] + cy)
    assert_allclose(distance, radius, atol=1e-5)  # vertices on the circle (snap grid)
    middles = (ring[1:] + ring[:-1]) / 2
    sagitta = radius - np.hypot(middles[:, 0] - cx, middles[:, 1] + cy)
    assert sagitta.max() <= tol
    assert sagitta.max() > tol / 10  # and not wastefully fine
    assert abs(geometry.area - math.pi * radius**2) <= 2 * math.pi * radius * tol


def test_ellipse(tmp_path):
    geometry = load(tmp_path, '<ellipse cx="50" cy="50" rx="40" ry="10"/>')
    assert_area(geometry, math.pi * 400)
    assert_allclose(geometry.bounds, (10, -60, 90, -40), atol=1e-6)


def test_polygon_and_polyline_are_filled(tmp_path):
    assert load(tmp_path, '<polygon points="0,0 10,0 10,10"/>').area == pytest.approx(50)
    # a polyline is open, but fills as if closed
    assert load(tmp_path, '<polyline points="0 0 10 0 10 10 0 10"/>').area == pytest.approx(100)


# ---------------------------------------------------------------- transforms and references


def test_nested_group_transforms(tmp_path):
    body = (
        '<g transform="translate(50 50)"><g transform="rotate(90)">'
        '<g transform="scale(2 1)"><rect x="0" y="0" width="10" height="5"/></g></g></g>'
    )
    geometry = load(tmp_path, body)
    # scale: 20 x 5; rotate 90: x' = -y, y' = x; translate (50, 50); flip y
    assert_allclose(geometry.bounds, (45, -70, 50, -50), atol=1e-9)
    assert geometry.area == pytest.approx(100)


def test_skew_preserves_area_and_shears(tmp_path):
    geometry = load(tmp_path, '<g transform="skewX(45)"><rect width="10" height="10"/></g>')
    assert geometry.area == pytest.approx(100)
    corners = {tuple(np.round(c, 9)) for c in geometry.exterior.coords}
    assert corners == {(0, 0), (10, 0), (20, -10), (10, -10)}


def test_non_uniform_scale_makes_circle_an_ellipse(tmp_path):
    geometry = load(tmp_path, '<circle r="10" transform="translate(50 50) scale(3 1)"/>')
    assert_area(geometry, math.pi * 300)
    assert_allclose(geometry.bounds, (20, -60, 80, -40), atol=1e-6)


def test_matrix_transform(tmp_path):
    geometry = load(tmp_path, '<rect width="10" height="10" transform="matrix(1 0.5 0 2 5 5)"/>')
    assert geometry.area == pytest.approx(200)  # |det| = 2


@settings(max_examples=25, deadline=None)
@given(
    a=st.floats(0.2, 5),
    b=st.floats(-3, 3),
    c=st.floats(-3, 3),
    d=st.floats(0.2, 5),
    e=st.floats(-50, 50),
    f=st.floats(-50, 50),
)
def test_affine_scales_area_by_determinant(tmp_path_factory, a, b, c, d, e, f):
    det = a * d - b * c
    if abs(det) < 0.05:
        return
    tmp_path = tmp_path_factory.mktemp("affine")
    body = f'<circle cx="3" cy="4" r="5" transform="matrix({a} {b} {c} {d} {e} {f})"/>'
    geometry = load(tmp_path, body, page=False)  # the transform may move it off the page
    assert_area(geometry, abs(det) * math.pi * 25)


def test_use_references_defs_and_symbols(tmp_path):
    body = (
        '<defs><rect id="r" width="10" height="5"/></defs>'
        '<symbol id="s"><circle r="4"/></symbol>'
        '<use href="#r" x="10" y="10"/><use xlink:href="#r" x="40" y="10"/>'
        '<use href="#s" x="80" y="80"/>'
    )
    geometry = load(tmp_path, body)
    assert_area(geometry, 100 + math.pi * 16)
    assert geometry.contains(shapely.Point(15, -12))
    assert geometry.contains(shapely.Point(45, -12))
    assert geometry.contains(shapely.Point(80, -80))
    assert not geometry.contains(shapely.Point(5, -2))  # the defs original is not drawn
    assert not geometry.intersects(shapely.Point(0, 0))  # nor the symbol in place


def test_use_with_transform(tmp_path):
    body = '<defs><rect id="r" width="10" height="5"/></defs><use href="#r" transform="scale(2)"/>'
    assert load(tmp_path, body).area == pytest.approx(200)


def test_clip_mask_pattern_marker_content_not_drawn(tmp_path):
    body = (
        '<clipPath id="c"><rect width="100" height="100"/></clipPath>'
        '<mask id="m"><rect width="100" height="100" fill="white"/></mask>'
        '<pattern id="p" width="10" height="10"><rect width="100" height="100"/></pattern>'
        '<marker id="k"><rect width="100" height="100"/></marker>'
        '<rect x="10" y="10" width="5" height="5"/>'
    )
    assert load(tmp_path, body).area == pytest.approx(25)


# ---------------------------------------------------------------- fill rules


SQUARE_CW = "M10 10 H90 V90 H10 Z"
INNER_CW = "M30 30 H70 V70 H30 Z"
INNER_CCW = "M30 30 V70 H70 V30 Z"


@pytest.mark.parametrize(
    ("d", "rule", "area"),
    [
        (f"{SQUARE_CW} {INNER_CW}", "nonzero", 6400),  # same direction: not a hole
        (f"{SQUARE_CW} {INNER_CW}", "evenodd", 6400 - 1600),
        (f"{SQUARE_CW} {INNER_CCW}", "nonzero", 6400 - 1600),
        (f"{SQUARE_CW} {INNER_CCW}", "evenodd", 6400 - 1600),
    ],
)
def test_fill_rule_donut(tmp_path, d, rule, area):
    geometry = load(tmp_path, f'<path fill-rule="{rule}" d="{d}"/>')
    assert geometry.area == pytest.approx(area)
    assert holes(geometry) == (1 if area < 6400 else 0)


def test_fill_rule_is_inherited_and_per_element(tmp_path):
    body = (
        f'<g fill-rule="evenodd"><path d="{SQUARE_CW} {INNER_CW}"/></g>'
        f'<path transform="translate(100 0)" d="{SQUARE_CW} {INNER_CW}"/>'
    )
    geometry = load(tmp_path, body, 'viewBox="0 0 200 100"')
    assert geometry.area == pytest.approx(4800 + 6400)
    assert not geometry.contains(shapely.Point(50, -50))
    assert geometry.contains(shapely.Point(150, -50))


def test_fill_rule_in_style_attribute(tmp_path):
    geometry = load(tmp_path, f'<path style="fill-rule:evenodd" d="{SQUARE_CW} {INNER_CW}"/>')
    assert geometry.area == pytest.approx(4800)


def test_pentagram_centre(tmp_path):
    points = [
        (50 + 40 * math.sin(2 * math.pi * k * 2 / 5), 50 - 40 * math.cos(2 * math.pi * k * 2 / 5))
        for k in range(5)
    ]
    d = "M" + " L".join(f"{x} {y}" for x, y in points) + " Z"
    nonzero = load(tmp_path, f'<path d="{d}"/>')
    evenodd = load(tmp_path, f'<path fill-rule="evenodd" d="{d}"/>')
    assert nonzero.contains(shapely.Point(50, -50))
    assert not evenodd.contains(shapely.Point(50, -50))
    assert nonzero.area > evenodd.area > 0


def test_bow_tie_keeps_both_lobes(tmp_path):
    # a self-crossing outline: both triangles are filled (buffer(0) would drop one)
    geometry = load(tmp_path, '<path d="M0 0 L40 40 L40 0 L0 40 Z"/>')
    assert geometry.area == pytest.approx(800)
    assert geometry.contains(shapely.Point(5, -20))
    assert geometry.contains(shapely.Point(35, -20))


def test_open_subpaths_are_filled_implicitly_closed(tmp_path):
    geometry = load(tmp_path, '<path d="M0 0 L10 0 L10 10 M20 0 L30 0 L30 10 L20 10"/>')
    assert geometry.area == pytest.approx(50 + 100)


def test_union_of_overlapping_elements(tmp_path):
    body = '<rect width="20" height="20"/><rect x="10" y="10" width="20" height="20"/>'
    geometry = load(tmp_path, body)
    assert geometry.geom_type == "Polygon"
    assert geometry.area == pytest.approx(700)


# ---------------------------------------------------------------- visibility, fill none, strokes


def test_hidden_and_transparent_elements_are_not_drawn(tmp_path):
    body = (
        '<rect width="10" height="10"/>'
        '<rect x="20" width="10" height="10" display="none"/>'
        '<g style="display:none"><rect x="40" width="10" height="10"/></g>'
        '<rect x="60" width="10" height="10" visibility="hidden"/>'
        '<g visibility="hidden"><rect x="80" width="5" height="5" visibility="visible"/></g>'
        '<rect x="20" y="40" width="10" height="10" fill-opacity="0"/>'
    )
    geometry = load(tmp_path, body)
    assert geometry.area == pytest.approx(100 + 25)


def test_fill_none_is_skipped_by_default(tmp_path):
    body = (
        '<rect width="10" height="10"/>'
        '<path d="M20 20 L40 20" fill="none" stroke="black" stroke-width="2"/>'
    )
    assert load(tmp_path, body).area == pytest.approx(100)


@pytest.mark.parametrize(
    ("attrs", "area"),
    [
        ('stroke-width="2"', 20 * 2),  # butt caps by default
        ('stroke-width="2" stroke-linecap="square"', 22 * 2),
        ('stroke-width="2" stroke-linecap="round"', 20 * 2 + math.pi),
        ('stroke-width="2" transform="translate(30 30) scale(2)"', 40 * 4),
        # non-uniform scale: the stroke is thickened across the line, not along it
        ('stroke-width="2" transform="translate(30 30) scale(1 3)"', 20 * 6),
    ],
)
def test_stroke_true_thickens_centre_lines(tmp_path, attrs, area):
    body = f'<path d="M10 10 L30 10" fill="none" stroke="black" {attrs}/>'
    geometry = load(tmp_path, body, stroke=True)
    assert geometry.area == pytest.approx(area, rel=1e-3)


def test_stroke_of_closed_outline_and_mitre_joins(tmp_path):
    body = '<rect x="10" y="10" width="10" height="10" fill="none" stroke="red" stroke-width="2"/>'
    geometry = load(tmp_path, body, stroke=True)
    assert geometry.area == pytest.approx(12 * 12 - 8 * 8)
    assert holes(geometry) == 1


def test_stroke_width_override(tmp_path):
    body = '<path d="M10 10 L30 10" fill="none" stroke="black" stroke-width="8"/>'
    assert load(tmp_path, body, stroke=1.5).area == pytest.approx(20 * 1.5)
    # an unfilled element without a stroke is thickened too when a width is given
    body = '<path d="M10 10 L30 10" fill="none"/>'
    assert load(tmp_path, body, stroke=1.0).area == pytest.approx(20)


def test_stroke_of_filled_element_only_on_request(tmp_path):
    body = '<rect x="10" y="10" width="10" height="10" stroke="black" stroke-width="2"/>'
    assert load(tmp_path, body).area == pytest.approx(100)
    assert load(tmp_path, body, stroke=True).area == pytest.approx(144)


# ---------------------------------------------------------------- bad input


def test_missing_file(tmp_path):
    with pytest.raises(ShapeLoadError, match="nowhere.svg.*cannot read"):
        read_svg(tmp_path / "nowhere.svg")


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("", "empty"),
        ("   \n", "empty"),
        ("<svg xmlns='http://www.w3.org/2000/svg'><rect", "malformed XML"),
        ("this is not xml", "malformed XML"),
        ("<html><body/></html>", "not an SVG document"),
    ],
)
def test_unreadable_content(tmp_path, content, match):
    path = tmp_path / "bad.svg"
    path.write_text(content)
    with pytest.raises(ShapeLoadError, match=f"bad.svg.*{match}"):
        read_svg(path)


def test_only_strokes_suggests_stroke_true(tmp_path):
    path = write(tmp_path, '<path d="M0 0 L10 10" fill="none" stroke="black"/>', name="lines.svg")
    with pytest.raises(NoRegionError, match="lines.svg.*stroke=True"):
        read_svg(path)


def test_unpainted_lines_suggest_a_stroke_width(tmp_path):
    path = write(tmp_path, '<path d="M0 0 L10 10" fill="none"/>', name="bare.svg")
    with pytest.raises(NoRegionError, match="bare.svg.*stroke=<width>"):
        read_svg(path, stroke=True)
    # corners snapped to the grid: within SNAP_FRACTION of the size
    thick = read_svg(path, stroke=2.0, page=False)[0]  # the stroke's ends cross the page edge
    assert thick.area == pytest.approx(2 * math.hypot(10, 10), rel=1e-5)


def test_no_shape_at_all(tmp_path):
    path = write(tmp_path, '<defs><rect id="r" width="1" height="1"/></defs>', name="nothing.svg")
    with pytest.raises(NoRegionError, match="nothing.svg"):
        read_svg(path)


def test_zero_area_fill(tmp_path):
    path = write(tmp_path, '<path d="M0 0 L10 10"/><line x1="0" y1="0" x2="5" y2="0"/>')
    with pytest.raises(NoRegionError, match="drawing.svg.*no area"):
        read_svg(path)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"stroke": -1.0}, "stroke"),
        ({"stroke": "yes"}, "stroke"),
        ({"stroke": float("nan")}, "stroke"),
        ({"ppi": 0}, "ppi"),
        ({"ppi": float("inf")}, "ppi"),
    ],
)
def test_bad_options(tmp_path, options, match):
    path = write(tmp_path, '<rect width="1" height="1"/>')
    with pytest.raises(InputError, match=match):
        read_svg(path, **options)


# ---------------------------------------------------------------- real files


@pytest.mark.parametrize(
    ("name", "parts", "hole_count", "empty_point", "material_point"),
    [
        ("gear-fill.svg", 1, 1, (8, -8), (8, -3.5)),
        ("nut-fill.svg", 1, 1, (8, -8), (2, -8)),
        # a ring with the digit inside its hole; the digit has its own hole
        ("0-circle.svg", 2, 2, (8, -8), (8, -0.5)),
        # the small jaw is a separate part; the knurl and the hanging hole are holes
        ("wrench-adjustable.svg", 2, 2, (3, -13), (3, -15.2)),
        # fill-rule evenodd cuts the board out of the frame
        ("easel3.svg", 1, 1, (8, -6), (8, -1.5)),
    ],
)
def test_real_icons(name, parts, hole_count, empty_point, material_point):
    geometry, unit, mm_per_unit = read_svg(DATA / name)
    assert geometry.is_valid and geometry.area > 0
    assert (unit, mm_per_unit) == ("px", pytest.approx(25.4 / 96))
    minx, miny, maxx, maxy = geometry.bounds
    assert 0 <= minx and maxx <= 16 and -16 <= miny and maxy <= 0
    assert len(getattr(geometry, "geoms", [geometry])) == parts
    assert holes(geometry) == hole_count
    assert not geometry.intersects(shapely.Point(empty_point))
    assert geometry.contains(shapely.Point(material_point))


def test_evenodd_icon_differs_from_nonzero(tmp_path):
    text = (DATA / "easel3.svg").read_text().replace("evenodd", "nonzero")
    (tmp_path / "nonzero.svg").write_text(text)
    evenodd, _, _ = read_svg(DATA / "easel3.svg")
    nonzero, _, _ = read_svg(tmp_path / "nonzero.svg")
    assert nonzero.contains(shapely.Point(8, -6))
    assert nonzero.area > 2 * evenodd.area


def test_bundled_gear():
    geometry, unit, mm_per_unit = read_svg(SHAPES / "gear.svg")
    assert geometry.geom_type == "Polygon" and geometry.is_valid
    assert (unit, mm_per_unit) == ("mm", 1.0)
    assert len(geometry.interiors) == 5  # bore and four lightening holes
    assert not geometry.intersects(shapely.Point(30, -30))  # bore centre
    holes_by_area = sorted((shapely.Polygon(r) for r in geometry.interiors), key=lambda p: p.area)
    # four lightening holes drawn as cubic-Bézier circles (coordinates rounded to 0.001)
    assert_allclose([h.area for h in holes_by_area[:4]], math.pi * 3.5**2, rtol=2e-3)
    # the bore drawn with two arcs: exact up to the chord tolerance of the whole drawing
    assert_area(holes_by_area[4], math.pi * 6**2, tol=chord_tolerance(geometry))
    minx, miny, maxx, maxy = geometry.bounds
    assert 2 * 20 < maxx - minx <= 2 * 25 + 1e-6  # between root and tip diameter


# -- stroke-only drawings (laser cutters, Inkscape, boxes.py) -------------------------------

CUT = 'fill="none" stroke="#000" stroke-width="0.1"'
SHEET = (
    # a plate with a hole and an island in the hole, a separate gear-like part, drawn the way
    # laser-cutter tools draw them: unfilled closed strokes (paths closed with Z or ending
    # where they start, a rect, a circle)
    f'<path d="M 5 5 H 45 V 45 H 5 Z" {CUT}/>'
    f'<rect x="15" y="15" width="20" height="20" {CUT}/>'
    f'<path d="M 20 20 L 30 20 L 30 30 L 20 30 L 20 20" {CUT}/>'
    f'<circle cx="75" cy="25" r="15" {CUT}/>'
    f'<circle cx="75" cy="25" r="3" {CUT}/>'
)


def test_a_stroke_only_sheet_reads_as_parts_and_holes(tmp_path):
    path = write(tmp_path, SHEET, name="sheet.svg")
    with pytest.warns(PlanarGraspWarning, match="reading its closed stroked paths as outlines"):
        geometry, _unit, _mm = read_svg(path)
    parts = sorted(getattr(geometry, "geoms", [geometry]), key=lambda g: -g.area)
    assert len(parts) == 3  # the plate, the island in its hole, the disk
    plate = next(p for p in parts if p.bounds[0] == 5)
    assert plate.area == pytest.approx(40**2 - 20**2) and len(plate.interiors) == 1
    disk = next(p for p in parts if p.bounds[0] > 50)
    assert len(disk.interiors) == 1
    assert disk.area == pytest.approx(math.pi * (15**2 - 3**2), rel=1e-3)
    island = next(p for p in parts if p.bounds[0] == 20)
    assert island.area == pytest.approx(100)


def test_outlines_on_request_and_off(tmp_path):
    path = write(tmp_path, SHEET, name="sheet.svg")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # on request: no warning
        forced = read_svg(path, outlines=True)[0]
    assert forced.area > 0
    with pytest.raises(NoRegionError, match="stroke=True"):
        read_svg(path, outlines=False)
    # A filled drawing keeps the fill semantics; outlines=True reads its closed paths instead.
    mixed = write(tmp_path, '<rect width="10" height="10"/>' + SHEET, name="mixed.svg")
    assert read_svg(mixed)[0].area == pytest.approx(100)


def test_the_cli_reads_outlines_and_can_refuse(tmp_path, capsys):
    from helpers import run_cli

    path = write(tmp_path, SHEET, name="sheet.svg")
    assert run_cli(["sample", path, "--part", "largest", "--count", 8]) == 0
    captured = capsys.readouterr()
    assert "as outlines" in captured.err and "1 part, 1 hole" in captured.out
    assert run_cli(["sample", path, "--no-outlines"]) == 1
    assert run_cli(["sample", path, "--outlines", "--part", "0", "--count", 8]) == 0


# -- the page: what a renderer shows -------------------------------------------------------


def test_off_page_elements_are_left_out_and_said(tmp_path):
    # cut outlines on a 100 x 100 page, and filled shapes far off it (no renderer shows them)
    body = SHEET + '<rect x="300" y="10" width="50" height="50"/><circle cx="500" cy="0" r="9"/>'
    path = write(tmp_path, body, name="offpage.svg")
    with pytest.warns(PlanarGraspWarning) as record:
        geometry, _u, _mm = read_svg(path)
    said = " ".join(str(w.message) for w in record)
    assert "2 of 7 elements lie wholly off the page" in said and "as outlines" in said
    assert geometry.bounds[2] <= 100 and geometry.area == pytest.approx(
        40**2 - 20**2 + 100 + math.pi * (15**2 - 3**2), rel=1e-3
    )
    whole = read_svg(path, page=False)[0]
    assert whole.bounds[2] > 300 and whole.area == pytest.approx(50 * 50 + math.pi * 81, rel=1e-3)


def test_a_shape_across_the_page_edge_is_clipped_to_it(tmp_path):
    path = write(tmp_path, '<rect x="80" y="10" width="40" height="20"/>', name="edge.svg")
    with pytest.warns(PlanarGraspWarning, match="50 % of the drawn area lies outside the page"):
        geometry, _u, _mm = read_svg(path)
    assert geometry.area == pytest.approx(20 * 20)
    assert read_svg(path, page=False)[0].area == pytest.approx(40 * 20)
    inside = write(tmp_path, '<rect x="10" y="10" width="40" height="20"/>', name="in.svg")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert read_svg(inside)[0].area == pytest.approx(800)  # on the page: no word, no change


@pytest.mark.parametrize(
    ("body", "bad"),
    [('<polygon points="nan,nan 4,0 4,4 0,4"/>', "'nan'"),
     ('<polygon id="p7" points="0,0 4,0 4,4 0,1e400"/>', "'1e400'"),
     ('<polyline points="0,0 inf,0 4,4"/>', "'inf'"),
     ('<path d="M 0 0 L NaN 3 L 4 4 Z"/>', "'NaN'"),
     ('<rect width="-inf" height="4"/>', "'-inf'")],
)  # fmt: skip
def test_a_coordinate_that_is_not_finite_is_refused_naming_the_element(tmp_path, body, bad):
    """svgelements drops a NaN point: the polygon would load as a triangle of area 8."""
    with pytest.raises(ShapeLoadError) as exc:
        load(tmp_path, body)
    message = str(exc.value)
    tag = body.split()[0]
    assert tag in message and bad in message and "not a finite number" in message
    if "p7" in body:
        assert 'id="p7"' in message


# -- outlines not closed by Z (boxes.py): returning to the start, open sides meeting ------------

BOX = 'fill="none" stroke="#000" stroke-width="0.2"'


def parts_of(geometry):
    return sorted(getattr(geometry, "geoms", [geometry]), key=lambda g: (g.bounds[0], g.bounds[1]))


def same_region(geometry, expected, tol=1e-9):
    """The loaded region equals ``expected`` (y already flipped) up to ``tol`` of its area."""
    assert shapely.symmetric_difference(geometry, expected).area <= tol * expected.area, (
        geometry.area,
        expected.area,
    )


def flip(geometry):
    return shapely.affinity.scale(geometry, 1.0, -1.0, origin=(0, 0))


def test_subpaths_returning_to_their_start_without_z_close(tmp_path):
    # as boxes.py draws them: a plate that ends 0.04 from its start (under the 0.2 stroke: a
    # renderer shows it closed), a D-shaped hole whose flat side passes 0.1 from the arc's start
    body = (
        f'<path d="M 10.04 10 H 60 V 50 H 10 V 10.01" {BOX}/>'
        f'<path d="M 30 20 A 10 10 0 0 0 30 40 V 20.1" {BOX}/>'
    )
    with pytest.warns(PlanarGraspWarning, match="as outlines"):
        geometry = load(tmp_path, body)
    plate = shapely.box(10, 10, 60, 50)
    d_hole = shapely.Point(30, 30).buffer(10, quad_segs=256).intersection(shapely.box(0, 0, 30, 99))
    expected = flip(plate.difference(d_hole))
    assert isinstance(geometry, shapely.Polygon) and len(geometry.interiors) == 1
    same_region(geometry, expected, tol=1e-3)  # the arc's chords against a 1024-gon


def test_open_sides_meeting_end_to_end_chain_into_a_piece(tmp_path):
    # a rectangle drawn as four open sides, in mixed directions, as one path with four
    # subpaths and as four separate elements (a path, lines, a polyline), plus a hole drawn
    # the same way
    one_path = f'<path d="M 10 10 L 40 10 M 10 30 L 40 30 M 10 10 L 10 30 M 40 30 L 40 10" {BOX}/>'
    elements = (
        f'<path d="M 60 10 H 90" {BOX}/>'
        f'<line x1="90" y1="40" x2="90" y2="10" {BOX}/>'
        f'<polyline points="90,40 75,40 60,40" {BOX}/>'
        f'<line x1="60" y1="10" x2="60" y2="40" {BOX}/>'
        f'<path d="M 70 20 H 80 M 80 30 V 20 M 70 30 H 80 M 70 20 V 30" {BOX}/>'
    )
    with pytest.warns(PlanarGraspWarning, match="as outlines"):
        geometry = load(tmp_path, one_path + elements)
    expected = flip(
        shapely.union_all(
            [shapely.box(10, 10, 40, 30), shapely.box(60, 10, 90, 40).difference(
                shapely.box(70, 20, 80, 30))]
        )
    )  # fmt: skip
    assert len(parts_of(geometry)) == 2 and holes(geometry) == 1
    same_region(geometry, expected)
    # before: no subpath was closed, so nothing was read as an outline
    assert geometry.area == pytest.approx(30 * 20 + 30 * 30 - 10 * 10)


PUZZLE = (
    # a 100 x 10 calibration square (1000 units^2), closed with Z, and its label
    f'<path d="M 10 110 H 110 V 100 H 10 V 110 Z" {BOX}/>'
    '<text x="60" y="102" font-size="6" fill="red">100.0mm, burn:0.10mm</text>'
    # a jigsaw-like piece: four open sides (two with a round tab) meeting end to end
    f'<path d="M 10 10 H 20 A 5 5 0 0 1 30 10 H 40" {BOX}/>'
    f'<path d="M 40 10 V 40" {BOX}/>'
    f'<path d="M 10 40 H 40" {BOX}/>'
    f'<path d="M 10 40 V 30 A 5 5 0 0 0 10 20 V 10" {BOX}/>'
    # a piece that returns to its start without Z, with a round hole that does the same
    f'<path d="M 60 10 H 90 V 40 H 60 V 10.03 M 75 20 A 5 5 0 0 1 75 30 A 5 5 0 0 1 75 20" {BOX}/>'
    # an open cut that frees nothing (a fractal-puzzle curve, as boxes.py JigsawPuzzle draws)
    f'<path d="M 10 60 H 20 V 70 H 30 V 60 H 40 V 70 H 50" {BOX}/>'
)


def test_a_puzzle_sheet_loads_its_pieces_not_only_the_calibration_square(tmp_path):
    path = write(tmp_path, PUZZLE, attrs='viewBox="0 0 120 120"', name="puzzle.svg")
    with pytest.warns(PlanarGraspWarning, match="as outlines"):
        geometry, _u, _mm = read_svg(path)
    tab = shapely.Point(25, 10).buffer(5, quad_segs=256).intersection(shapely.box(0, 0, 99, 10))
    notch = shapely.Point(10, 25).buffer(5, quad_segs=256).intersection(shapely.box(10, 0, 99, 99))
    jigsaw = shapely.box(10, 10, 40, 40).union(tab).difference(notch)
    ring = shapely.box(60, 10, 90, 40).difference(shapely.Point(75, 25).buffer(5, quad_segs=256))
    square = shapely.box(10, 100, 110, 110)
    parts = parts_of(geometry)
    assert len(parts) == 3  # the two pieces and the square; the open cut encloses nothing
    assert max(p.area for p in parts) == pytest.approx(1000)
    same_region(geometry, flip(shapely.union_all([jigsaw, ring, square])), tol=1e-3)
    # through load: three parts, largest first, with the pieces' areas
    with pytest.warns(PlanarGraspWarning, match="as outlines"):
        sheet = pg.load(path)
    assert_allclose([p.area for p in sheet.parts], [1000, jigsaw.area, ring.area], rtol=1e-3)


def test_ends_that_nearly_meet_are_reported_as_for_dxf(tmp_path):
    # a plate, and a small bracket whose last side stops 0.5 short of its start (over the
    # 0.2 stroke, under 1 % of the drawing): it is left out, and the warning says how to close it
    body = f'<rect x="10" y="10" width="60" height="60" {BOX}/>' + (
        f'<path d="M 80 10 H 90 V 20 H 80 V 10.5" {BOX}/>'
    )
    path = write(tmp_path, body, name="near.svg")
    with pytest.warns(PlanarGraspWarning) as record:
        geometry, _u, _mm = read_svg(path)
    said = " ".join(str(w.message) for w in record)
    assert "2 subpath ends nearly meet (gaps up to 0.5 drawing units" in said
    assert "join_tolerance= (--join-tolerance) above the gap closes it" in said
    assert geometry.area == pytest.approx(3600)
    with pytest.warns(PlanarGraspWarning, match="as outlines"):
        joined = read_svg(path, join_tolerance=0.6)[0]
    assert joined.area == pytest.approx(3600 + 100)


def test_an_outline_left_open_around_its_holes_is_refused(tmp_path):
    # the plate's outline stops short while its hole closes: what is left would be the hole
    body = f'<path d="M 10 10 H 70 V 70 H 10 V 10.5" {BOX}/><circle cx="40" cy="40" r="5" {BOX}/>'
    with pytest.raises(GeometryError, match="an outline does not close"):
        load(tmp_path, body)
    # nothing closes at all: the error says the gap, not only "stroke=True"
    with pytest.raises(NoRegionError, match=r"gaps up to 0.5 user units.*join_tolerance=0.75"):
        load(tmp_path, f'<path d="M 10 10 H 70 V 70 H 10 V 10.5" {BOX}/>')


def test_the_join_tolerance_option(tmp_path):
    # the boxes.py gap (0.04) is under the 0.2 stroke: closed by default, open with the
    # DXF-like 1e-4 of the size given explicitly (and then reported)
    body = f'<path d="M 10.04 10 H 60 V 50 H 10 V 10" {BOX}/>'
    path = write(tmp_path, body, name="gap.svg")
    # the end is joined to the start: the polygon of the drawn vertices
    area = shapely.Polygon([(10.04, 10), (60, 10), (60, 50), (10, 50)]).area
    with pytest.warns(PlanarGraspWarning, match="as outlines"):
        assert read_svg(path)[0].area == pytest.approx(area)
    with pytest.raises(NoRegionError, match="subpath ends nearly meet"):
        read_svg(path, join_tolerance=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert read_svg(path, outlines=True, join_tolerance=0.05)[0].area == pytest.approx(area)
    # it applies to outlines only: refused with stroke=, for a filled drawing, outlines=False
    filled = write(tmp_path, '<rect width="10" height="10"/>', name="filled.svg")
    for where, options in ((path, {"stroke": True}), (filled, {}), (path, {"outlines": False})):
        with pytest.raises(InputError, match="join_tolerance: applies to SVG outlines only"):
            read_svg(where, join_tolerance=0.1, **options)
    with pytest.raises(InputError, match="join_tolerance: expected a length"):
        pg.load(path, join_tolerance=-1)
    with pytest.warns(PlanarGraspWarning, match="as outlines"):
        assert pg.load(path, join_tolerance=0.1).area == pytest.approx(area)


def test_the_cli_join_tolerance_applies_to_svg(tmp_path, capsys):
    from helpers import run_cli

    path = write(tmp_path, f'<path d="M 10.04 10 H 60 V 50 H 10 V 10" {BOX}/>', name="gap.svg")
    assert run_cli(["sample", path, "--join-tolerance", "0.01", "--count", 8]) == 1
    assert "subpath ends nearly meet" in capsys.readouterr().err
    assert run_cli(["sample", path, "--join-tolerance", "0.1", "--count", 8]) == 0


def test_z_closed_outlines_load_exactly_as_before(tmp_path):
    # a sheet drawn only with Z-closed paths (and exact returns): the same polygons, vertex
    # for vertex, whatever the join tolerance
    body = (
        f'<path d="M 5 5 H 45 V 45 H 5 Z M 15 15 H 35 V 35 H 15 Z" {CUT}/>'
        f'<path d="M 55 5 L 95 5 L 75 40 Z" {CUT}/>'
        f'<path d="M 20 60 H 40 V 80 H 20 V 60" {CUT}/>'
    )
    path = write(tmp_path, body, name="closed.svg")
    expected = flip(
        shapely.MultiPolygon(
            [
                shapely.box(5, 5, 45, 45).difference(shapely.box(15, 15, 35, 35)),
                shapely.Polygon([(55, 5), (95, 5), (75, 40)]),
                shapely.box(20, 60, 40, 80),
            ]
        )
    )
    for options in ({}, {"join_tolerance": 0.0}, {"join_tolerance": 1.0}):
        with pytest.warns(PlanarGraspWarning, match="as outlines"):
            geometry = read_svg(path, **options)[0]
        assert shapely.equals(shapely.normalize(geometry), shapely.normalize(expected))


def test_pieces_that_share_cuts_are_separate_parts(tmp_path):
    # a 3 x 3 puzzle: a frame and four cuts across it (open subpaths, mixed directions), and
    # the calibration square; a renderer shows nine pieces separated by the 0.2 strokes, and
    # a laser frees nine: each is its own part, the kerf split between neighbours
    body = (
        f'<path d="M 10 110 H 110 V 100 H 10 V 110 Z" {BOX}/>'
        f'<path d="M 10 10 H 100 V 90 H 10 Z" {BOX}/>'
        f'<path d="M 40 10 V 90 M 70 90 V 10 M 10 36 H 100 M 100 63 H 10" {BOX}/>'
    )
    path = write(tmp_path, body, attrs='viewBox="0 0 120 120"', name="grid.svg")
    with pytest.warns(PlanarGraspWarning, match="as outlines"):
        geometry, _u, _mm = read_svg(path)
    xs, ys, half = [10, 40, 70, 100], [10, 36, 63, 90], 0.1
    pieces = [
        shapely.box(
            xs[i] + half * (i > 0), ys[j] + half * (j > 0),
            xs[i + 1] - half * (i < 2), ys[j + 1] - half * (j < 2),
        )
        for i in range(3) for j in range(3)
    ]  # fmt: skip
    expected = flip(shapely.union_all([*pieces, shapely.box(10, 100, 110, 110)]))
    assert len(parts_of(geometry)) == 10
    same_region(geometry, expected, tol=1e-6)
    # the centre piece is a piece, not a hole (it is in no loop's hole)
    assert geometry.contains(shapely.Point(55, -50))
