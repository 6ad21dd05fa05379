import numpy as np
import pytest
import shapely
from helpers import bundled

import planargrasp as pg
from planargrasp.errors import InputError


def _check_on_boundary_and_inward(shape, contacts):
    size = shape.size
    boundary = shape.geometry.boundary
    d = shapely.distance(shapely.points(contacts.points), boundary)
    assert np.all(d <= 1e-9 * size)
    np.testing.assert_allclose(np.hypot(*contacts.normals.T), 1.0, rtol=0, atol=1e-12)
    inside = shapely.contains_xy(
        shape.geometry, *(contacts.points + 1e-6 * size * contacts.normals).T
    )
    outside = shapely.contains_xy(
        shape.geometry, *(contacts.points - 1e-6 * size * contacts.normals).T
    )
    assert inside.all()
    assert not outside.any()


def test_every_bundled_shape_samples(shape_file):
    shape = pg.load(shape_file)
    contacts = pg.sample_contacts(shape, count=97)
    assert len(contacts) == 97
    _check_on_boundary_and_inward(shape, contacts)
    again = pg.sample_contacts(shape, count=97)
    np.testing.assert_array_equal(contacts.points, again.points)


def test_square_exact_positions(square_ring):
    shape = pg.load(square_ring)
    c = pg.sample_contacts(shape, count=8, corner_clearance=0)
    np.testing.assert_allclose(
        c.points, [[0.5, 0], [1.5, 0], [2, 0.5], [2, 1.5], [1.5, 2], [0.5, 2], [0, 1.5], [0, 0.5]]
    )
    np.testing.assert_allclose(
        c.normals, [[0, 1]] * 2 + [[-1, 0]] * 2 + [[0, -1]] * 2 + [[1, 0]] * 2
    )
    np.testing.assert_allclose(c.s, [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5])
    np.testing.assert_array_equal(c.edge, [0, 0, 1, 1, 2, 2, 3, 3])
    np.testing.assert_array_equal(c.ring_length, [8.0])


def test_holes_are_sampled_with_normals_into_material():
    shape = pg.load(
        shapely.from_wkt("POLYGON ((0 0, 4 0, 4 4, 0 4, 0 0), (1 1, 3 1, 3 3, 1 3, 1 1))")
    )
    c = pg.sample_contacts(shape, count=48, corner_clearance=0)
    assert set(c.ring.tolist()) == {0, 1}
    # Exterior length 16, hole 8: samples in proportion.
    assert (c.ring == 0).sum() == 32 and (c.ring == 1).sum() == 16
    hole = c.ring == 1
    to_center = np.array([2.0, 2.0]) - c.points[hole]
    assert np.all((to_center * c.normals[hole]).sum(axis=1) < 0)  # pushes away from hole
    _check_on_boundary_and_inward(shape, c)


def test_corner_clearance_keeps_samples_off_corners():
    shape = pg.load(bundled("l-shape.wkt"))
    clearance = 1.5
    c = pg.sample_contacts(shape, count=200, corner_clearance=clearance)
    corners = np.asarray(shape.geometry.exterior.coords)[:-1]
    d = np.hypot(*(c.points[:, None, :] - corners[None]).transpose(2, 0, 1))
    assert d.min() > clearance - 1e-9
    assert len(c) == 200
    _check_on_boundary_and_inward(shape, c)


def test_flattened_curve_vertices_are_not_corners():
    shape = pg.load(bundled("disk.wkt"))
    c = pg.sample_contacts(shape, count=64, corner_clearance=5.0)
    gaps = np.diff(np.concatenate([c.s, [c.s[0] + c.ring_length[0]]]))
    np.testing.assert_allclose(gaps, gaps.mean(), rtol=1e-12)
    radial = c.points / np.hypot(*c.points.T)[:, None]
    cos = -(radial * c.normals).sum(axis=1)
    # The edge normal is within half a chord angle (pi / 256) of the true normal.
    assert np.arccos(np.clip(cos, -1, 1)).max() <= np.pi / 256 * (1 + 1e-6)


def test_spacing_gives_the_smallest_count():
    shape = pg.load([(0, 0), (2, 0), (2, 2), (0, 2)])
    c = pg.sample_contacts(shape, spacing=0.5, corner_clearance=0)
    assert len(c) == 16
    c = pg.sample_contacts(shape, spacing=0.49, corner_clearance=0)
    assert len(c) == 17


def test_default_count():
    assert len(pg.sample_contacts(pg.load(bundled("triangle.wkt")))) == 64


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"count": 4, "spacing": 1.0}, "count and spacing"),
        ({"count": 0}, "count"),
        ({"count": 2.5}, "count"),
        ({"spacing": -1.0}, "spacing"),
        ({"corner_clearance": -1.0}, "corner_clearance"),
        ({"corner_clearance": 10.0}, "corner_clearance.*leaves no boundary"),
        ({"corner_angle": 200.0}, "corner_angle"),
    ],
)
def test_bad_sampling_arguments(kwargs, match, square_ring):
    with pytest.raises(InputError, match=match):
        pg.sample_contacts(pg.load(square_ring), **kwargs)


def test_sample_requires_a_shape():
    with pytest.raises(InputError, match="shape"):
        pg.sample_contacts([(0, 0), (1, 0), (0, 1)])


def test_contacts_built_directly_are_validated_and_read_only():
    c = pg.Contacts(points=[[0, 0], [1, 0]], normals=[[0, 2], [0, -3]])
    np.testing.assert_allclose(c.normals, [[0, 1], [0, -1]])
    with pytest.raises(ValueError, match="read-only"):
        c.points[0, 0] = 5
    np.testing.assert_allclose(pg.boundary_distance(c, 0, 1), 1.0)
    with pytest.raises(InputError, match="normals: expected shape"):
        pg.Contacts(points=[[0, 0]], normals=[[0, 1], [1, 0]])
    with pytest.raises(InputError, match="zero-length normal at index 1"):
        pg.Contacts(points=[[0, 0], [1, 1]], normals=[[0, 1], [0, 0]])
    with pytest.raises(InputError, match="non-finite"):
        pg.Contacts(points=[[np.nan, 0]], normals=[[0, 1]])


def test_boundary_distance_wraps_and_separates_rings():
    shape = pg.load(
        shapely.from_wkt("POLYGON ((0 0, 4 0, 4 4, 0 4, 0 0), (1 1, 3 1, 3 3, 1 3, 1 1))")
    )
    c = pg.sample_contacts(shape, count=48, corner_clearance=0)
    first, last = 0, int(np.flatnonzero(c.ring == 0)[-1])
    assert pg.boundary_distance(c, first, last) == pytest.approx(0.5)
    assert np.isinf(pg.boundary_distance(c, 0, 47))
