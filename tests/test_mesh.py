"""Tests of the mesh reader: silhouettes, cross-sections, the projection frame, bad files."""

import math
import re

import numpy as np
import pytest
import shapely
import trimesh
from helpers import SHAPES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from shapely import affinity

from planargrasp.errors import InputError, NoRegionError, ShapeLoadError
from planargrasp.io._mesh import projection_frame, read_mesh, silhouette


def extrude(polygon, z0, z1):
    """A closed, outward-wound prism over a shapely polygon (holes allowed)."""
    polygon = shapely.orient_polygons(polygon)
    rings = [np.asarray(polygon.exterior.coords)[:-1]]
    rings += [np.asarray(r.coords)[:-1] for r in polygon.interiors]
    flat = np.concatenate(rings)
    index = {tuple(p): i for i, p in enumerate(flat)}
    n = len(flat)
    vertices = np.vstack(
        [np.column_stack([flat, np.full(n, z0)]), np.column_stack([flat, np.full(n, z1)])]
    )
    faces = []
    start = 0
    for ring in rings:
        k = len(ring)
        for i in range(k):
            a, b = start + i, start + (i + 1) % k
            faces += [(a, b, b + n), (a, b + n, a + n)]
        start += k
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(polygon))
    for t in tris:
        c = np.asarray(shapely.orient_polygons(t).exterior.coords)[:3]
        i, j, k = (index[tuple(p)] for p in c)
        faces += [(i + n, j + n, k + n), (k, j, i)]
    return trimesh.Trimesh(vertices=vertices, faces=np.array(faces), process=False)


def export(mesh, tmp_path, name="part.stl"):
    path = tmp_path / name
    mesh.export(path)
    return path


def holes(geometry):
    return sum(len(p.interiors) for p in getattr(geometry, "geoms", [geometry]))


def test_extrude_helper_is_closed():
    mesh = extrude(shapely.box(0, 0, 2, 1).difference(shapely.box(0.5, 0.25, 1, 0.75)), 0, 1)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    assert_allclose(mesh.volume, 2 - 0.25)


# --- the frame -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("axis", "u", "v"),
    [("z", (1, 0, 0), (0, 1, 0)), ("x", (0, 1, 0), (0, 0, 1)), ("Y", (0, 0, 1), (1, 0, 0))],
)
def test_named_frames(axis, u, v):
    frame = projection_frame(axis)
    assert_allclose(frame[0], u)
    assert_allclose(frame[1], v)


@given(
    st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3).filter(
        lambda d: np.linalg.norm(d) > 1e-3
    )
)
def test_frame_is_right_handed_orthonormal(d):
    frame = projection_frame(d)
    assert_allclose(frame @ frame.T, np.eye(3), atol=1e-12)
    assert_allclose(np.cross(frame[0], frame[1]), frame[2], atol=1e-12)
    assert_allclose(frame[2], np.asarray(d) / np.linalg.norm(d), atol=1e-12)


@pytest.mark.parametrize("axis", ["w", "", (0, 0, 0), (1, 2), (1, np.nan, 0), "xy", None])
def test_bad_axis(axis):
    with pytest.raises(InputError, match="axis"):
        projection_frame(axis)


# --- silhouettes ---------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".stl", ".obj", ".ply"])
@pytest.mark.parametrize(
    ("axis", "area", "bounds"),
    [
        ("z", 8.0, (8, 19, 12, 21)),
        ("x", 2.0, (19, 29.5, 21, 30.5)),
        ("y", 4.0, (29.5, 8, 30.5, 12)),
        ((0, 0, -1), 8.0, (8, -21, 12, -19)),
    ],
)
def test_box_silhouette(tmp_path, suffix, axis, area, bounds):
    box = trimesh.creation.box(extents=(4, 2, 1))
    box.apply_translation((10, 20, 30))
    g, unit, mm = read_mesh(export(box, tmp_path, "box" + suffix), axis=axis)
    assert g.is_valid and g.geom_type == "Polygon"
    assert_allclose(g.area, area, rtol=1e-9)
    assert_allclose(g.bounds, bounds, atol=1e-9)
    assert unit is None and mm is None


@pytest.mark.parametrize(
    ("axis", "area"), [((1, 1, 0), math.sqrt(2)), ((1, 1, 1), math.sqrt(3)), ((0, 2, 0), 1.0)]
)
def test_cube_silhouette_along_a_vector(tmp_path, axis, area):
    g, _, _ = read_mesh(export(trimesh.creation.box(), tmp_path), axis=axis)
    assert_allclose(g.area, area, rtol=1e-9)


def test_washer_silhouette_keeps_its_hole(tmp_path):
    n = 64
    washer = trimesh.creation.annulus(r_min=1, r_max=2, height=0.5, sections=n)
    path = export(washer, tmp_path)
    g, _, _ = read_mesh(path)
    assert g.geom_type == "Polygon" and holes(g) == 1
    polygon_area = n / 2 * math.sin(2 * math.pi / n)  # of a unit-radius regular n-gon
    assert_allclose(g.area, polygon_area * (4 - 1), rtol=1e-6)  # STL stores float32
    side, _, _ = read_mesh(path, axis="y")  # from the side: a 4 x 0.5 rectangle
    assert holes(side) == 0
    assert_allclose(side.area, 2.0, rtol=1e-9)


def l_shape():
    return shapely.box(0, 0, 4, 1).union(shapely.box(0, 0, 1, 3))


def l_prism_along_x(angle_deg):
    """An L in the (y, z) plane extruded along x, then rotated about x."""
    prism = extrude(l_shape(), 0, 3)  # the L in (x, y), extruded along z
    # map (x, y, z) -> (z, x, y): the L lands in (y, z), the extrusion along x
    prism.apply_transform(np.array([[0, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]]))
    prism.apply_transform(
        trimesh.transformations.rotation_matrix(math.radians(angle_deg), (1, 0, 0))
    )
    return prism


@pytest.mark.parametrize("angle", [0.0, 25.0, 90.0, 200.0])
def test_tilted_l_along_x(tmp_path, angle):
    g, _, _ = read_mesh(export(l_prism_along_x(angle), tmp_path), axis="x")
    expected = affinity.rotate(l_shape(), angle, origin=(0, 0))
    assert_allclose(g.area, 6.0, rtol=1e-6)
    assert_allclose(g.symmetric_difference(expected).area, 0, atol=1e-5)  # STL stores float32
    # seen from the other side the L is mirrored
    mirrored, _, _ = read_mesh(export(l_prism_along_x(angle), tmp_path), axis=(-1, 0, 0))
    assert_allclose(mirrored.area, 6.0, rtol=1e-6)
    assert mirrored.symmetric_difference(expected).area > 1.0 or angle % 90 == 0


def test_open_sheet_and_triangle_soup(tmp_path):
    sheet = trimesh.Trimesh(
        vertices=[(0, 0, 0), (2, 0, 0), (2, 2, 0), (0, 2, 0)], faces=[(0, 1, 2), (0, 2, 3)]
    )
    path = export(sheet, tmp_path)
    g, _, _ = read_mesh(path)
    assert_allclose(g.area, 4.0)
    with pytest.raises(NoRegionError, match="edge-on"):
        read_mesh(path, axis="x")


def test_overlapping_bodies_union(tmp_path):
    a = trimesh.creation.box(extents=(2, 2, 1))
    b = trimesh.creation.box(extents=(2, 2, 1))
    b.apply_translation((1, 1, 0.25))
    g, _, _ = read_mesh(export(trimesh.util.concatenate([a, b]), tmp_path))
    assert_allclose(g.area, 7.0, rtol=1e-9)


def test_silhouette_of_arrays_directly():
    frame = projection_frame("z")
    verts = np.array([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)], float)
    faces = np.array([(0, 2, 1), (0, 1, 3), (1, 2, 3), (0, 3, 2)])
    assert_allclose(silhouette(verts, faces, frame).area, 0.5)


@settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(angle=st.floats(0, 360), shift=st.floats(-100, 100), scale=st.floats(0.01, 100))
def test_silhouette_follows_rotation_about_the_axis(angle, shift, scale):
    # a rotated, scaled, shifted L prism projects to the rotated, scaled, shifted L
    prism = extrude(l_shape(), -1, 2)
    matrix = trimesh.transformations.rotation_matrix(math.radians(angle), (0, 0, 1))
    # transform the vertices directly (trimesh skips transforms close to the identity)
    vertices = (prism.vertices @ matrix[:3, :3].T) * scale + (shift, -shift, 3 * shift)
    g = silhouette(vertices, prism.faces, projection_frame("z"))
    rot = matrix[:2, :2]
    expected = shapely.transform(l_shape(), lambda xy: (xy @ rot.T) * scale + (shift, -shift))
    assert_allclose(g.area, 6 * scale**2, rtol=1e-9)
    assert g.symmetric_difference(expected).area <= 1e-9 * scale**2


# --- cross-sections ------------------------------------------------------------------------


@pytest.mark.parametrize("height", [-2.0, 0.0, 1.3, 2.4])
def test_cylinder_cross_section(tmp_path, height):
    n, r = 128, 2.0
    cyl = trimesh.creation.cylinder(radius=r, height=5, sections=n)
    g, _, _ = read_mesh(export(cyl, tmp_path, "cyl.ply"), height=height)
    assert g.geom_type == "Polygon" and holes(g) == 0
    assert_allclose(g.area, n / 2 * math.sin(2 * math.pi / n) * r * r, rtol=1e-6)  # float32
    assert_allclose(g.area, math.pi * r * r, rtol=1e-3)


def test_cylinder_section_along_x(tmp_path):
    cyl = trimesh.creation.cylinder(radius=2, height=5, sections=64)
    g, _, _ = read_mesh(export(cyl, tmp_path), axis="x", height=0.0)
    # the plane x = 0 through the axis: a rectangle 4 wide (y) and 5 tall (z)
    assert_allclose(g.bounds, (-2, -2.5, 2, 2.5), atol=1e-9)
    assert_allclose(g.area, 20.0, rtol=1e-9)


def test_washer_cross_section_has_hole(tmp_path):
    washer = trimesh.creation.annulus(r_min=1, r_max=2, height=1, sections=48)
    g, _, _ = read_mesh(export(washer, tmp_path, "washer.obj"), height=0.1)
    assert holes(g) == 1
    assert_allclose(g.area, 48 / 2 * math.sin(2 * math.pi / 48) * 3, rtol=1e-9)


def test_section_at_a_flat_face_is_that_face(tmp_path):
    path = export(trimesh.creation.box(extents=(2, 3, 1)), tmp_path)
    for h in (0.5, -0.5, 0.25):
        g, _, _ = read_mesh(path, height=h)
        assert_allclose(g.area, 6.0, rtol=1e-9)


def test_section_of_l_prism(tmp_path):
    path = export(l_prism_along_x(0.0), tmp_path)
    g, _, _ = read_mesh(path, axis="x", height=1.5)
    assert_allclose(g.symmetric_difference(l_shape()).area, 0, atol=1e-9)


@pytest.mark.parametrize("height", [2.5000001, -10.0, 1e9])
def test_plane_that_misses(tmp_path, height):
    path = export(trimesh.creation.cylinder(radius=1, height=5), tmp_path)
    with pytest.raises(NoRegionError, match=re.escape(f"height {height:g}") + ".*misses") as info:
        read_mesh(path, height=height)
    assert "part.stl" in str(info.value)


@pytest.mark.parametrize("height", ["abc", float("nan"), float("inf"), [1.0]])
def test_bad_height(tmp_path, height):
    path = export(trimesh.creation.box(), tmp_path)
    with pytest.raises(InputError, match="height"):
        read_mesh(path, height=height)


# --- bad files -----------------------------------------------------------------------------


def write(tmp_path, name, data):
    path = tmp_path / name
    (path.write_bytes if isinstance(data, bytes) else path.write_text)(data)
    return path


NAN_STL = """solid t
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 1 0 0
vertex nan 1 0
endloop
endfacet
endsolid t
"""

POINT_CLOUD_PLY = """ply
format ascii 1.0
element vertex 3
property float x
property float y
property float z
end_header
0 0 0
1 0 0
0 1 0
"""


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda d: d / "missing.stl", "no such file"),
        (lambda d: d, "directory"),
        (lambda d: write(d, "empty.stl", ""), "empty"),
        (lambda d: write(d, "empty_solid.stl", "solid x\nendsolid x\n"), "no triangles"),
        (lambda d: write(d, "notes.obj", "hello, this is text\n"), "no triangles"),
        (lambda d: write(d, "verts.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"), "no triangles"),
        (lambda d: write(d, "cloud.ply", POINT_CLOUD_PLY), "no triangles"),
        (lambda d: write(d, "nan.stl", NAN_STL), "non-finite"),
        # random bytes decode as (non-UTF-8) text, which holds no triangles
        (
            lambda d: write(d, "noise.stl", np.random.default_rng(3).bytes(3000)),
            "not a readable|no triangles",
        ),  # fmt: skip
        (lambda d: write(d, "noise.ply", np.random.default_rng(4).bytes(3000)), "not a readable"),
    ],
    ids=[
        "missing",
        "directory",
        "empty",
        "empty-solid",
        "text",
        "vertices-only",
        "point-cloud",
        "nan",
        "noise-stl",
        "noise-ply",
    ],
)
def test_unreadable_files(tmp_path, make, match):
    path = make(tmp_path)
    with pytest.raises(ShapeLoadError, match=match) as info:
        read_mesh(path)
    assert str(path) in str(info.value)
    assert not isinstance(info.value, NoRegionError)


BRACKET = SHAPES / "bracket.stl"


def test_bundled_bracket():
    assert BRACKET.stat().st_size < 200_000
    g, _, _ = read_mesh(BRACKET)
    assert g.is_valid and g.geom_type == "Polygon" and holes(g) == 2
    assert_allclose(g.bounds, (0, 0, 80, 60), atol=1e-4)
    # L of legs 80 and 60, 20 wide: five 5 mm convex roundings, one 6 mm fillet, two 8 mm holes
    rounding = 1 - math.pi / 4
    expected = 80 * 20 + 20 * 40 - 5 * rounding * 25 + rounding * 36 - 2 * math.pi * 16
    assert_allclose(g.area, expected, atol=1.0)  # the arcs are polygons with 8 or 12 sides
    assert g.convex_hull.area > 1.5 * g.area  # non-convex
    section, _, _ = read_mesh(BRACKET, height=3.0)
    assert section.symmetric_difference(g).area < 1e-4
