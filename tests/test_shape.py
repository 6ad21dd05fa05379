import dataclasses
import json

import numpy as np
import pytest
import shapely
from helpers import bundled
from shapely.geometry import MultiPolygon, Polygon

import planargrasp as pg
from planargrasp.errors import (
    GeometryError,
    InputError,
    MultiplePartsError,
    NoRegionError,
    PlanarGraspError,
    SelfIntersectionError,
    ShapeLoadError,
    UnknownFormatError,
)
from planargrasp.shape import require_single_part

DONUT_WKT = "POLYGON ((0 0, 4 0, 4 4, 0 4, 0 0), (1 1, 3 1, 3 3, 1 3, 1 1))"


def _oriented(geom):
    for p in getattr(geom, "geoms", [geom]):
        assert p.exterior.is_ccw
        for hole in p.interiors:
            assert not hole.is_ccw


def test_every_bundled_shape_loads(shape_file):
    shape = pg.load(shape_file)
    assert shape.geometry.is_valid and shape.area > 0
    assert isinstance(shape.geometry, Polygon | MultiPolygon)
    _oriented(shape.geometry)
    assert shape.name == shape_file.stem and shape.source == str(shape_file)


def test_array_source_is_oriented_ccw(square_ring):
    shape = pg.load(square_ring[::-1], name="sq")
    assert shape.geometry.exterior.is_ccw and shape.area == 4.0 and shape.name == "sq"


def test_geometry_source_holes_become_clockwise():
    donut = shapely.from_wkt(DONUT_WKT)  # hole given counter-clockwise here
    assert donut.interiors[0].is_ccw
    shape = pg.load(donut)
    _oriented(shape.geometry)
    assert shape.area == 12.0


@pytest.mark.parametrize(
    "payload",
    [
        {"type": "Polygon", "coordinates": [[[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]]},
        {
            "type": "Feature",
            "properties": {},
            "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [4, 0], [4, 4], [0, 4]]]},
        },
        {
            "type": "FeatureCollection",
            "features": [
                {
                    "type": "Feature",
                    "properties": {},
                    "geometry": {
                        "type": "Polygon",
                        "coordinates": [[[0, 0], [4, 0], [4, 2], [0, 2]]],
                    },
                },
                {
                    "type": "Feature",
                    "properties": {},
                    "geometry": {
                        "type": "Polygon",
                        "coordinates": [[[0, 2], [4, 2], [4, 4], [0, 4]]],
                    },
                },
            ],
        },
    ],
    ids=["Polygon", "Feature", "FeatureCollection-union"],
)
def test_geojson_variants(tmp_path, payload):
    path = tmp_path / "part.geojson"
    path.write_text(json.dumps(payload))
    shape = pg.load(path)
    assert shape.area == pytest.approx(16.0)
    assert isinstance(shape.geometry, Polygon)


def test_geojson_multipolygon_and_part_selection(tmp_path):
    feats = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "id": "small",
                "properties": {},
                "geometry": {
                    "type": "Polygon",
                    "coordinates": [[[10, 0], [11, 0], [11, 1], [10, 1]]],
                },
            },
            {
                "type": "Feature",
                "properties": {"name": "big"},
                "geometry": {
                    "type": "MultiPolygon",
                    "coordinates": [[[[0, 0], [3, 0], [3, 3], [0, 3]]]],
                },
            },
        ],
    }
    path = tmp_path / "two.json"
    path.write_text(json.dumps(feats))
    both = pg.load(path)
    assert isinstance(both.geometry, MultiPolygon) and len(both.parts) == 2
    assert [p.area for p in both.parts] == [9.0, 1.0]
    assert pg.load(path, part="largest").area == 9.0
    assert pg.load(path, part=1).area == 1.0
    assert pg.load(path, part=-1).area == 1.0
    assert pg.load(path, part="small").area == 1.0
    assert pg.load(path, part="big").area == 9.0
    with pytest.raises(MultiplePartsError, match="index 2 out of range"):
        pg.load(path, part=2)
    with pytest.raises(MultiplePartsError, match="no part with id 'nope'"):
        pg.load(path, part="nope")
    with pytest.raises(MultiplePartsError, match="2 disjoint parts"):
        require_single_part(both)
    assert require_single_part(pg.load(path, part=0)).area == 9.0


def test_wkt_with_hole(tmp_path):
    path = tmp_path / "donut.wkt"
    path.write_text(DONUT_WKT)
    shape = pg.load(path)
    assert shape.area == 12.0 and len(shape.geometry.interiors) == 1
    _oriented(shape.geometry)


def test_key_is_content_only(square_ring):
    a = pg.load(square_ring, name="a")
    b = pg.load(square_ring[1:] + square_ring[:1], name="b")  # other start vertex
    c = pg.load(square_ring[::-1])  # other orientation
    assert a.key == b.key == c.key
    moved = pg.load([(x + 1e-3, y) for x, y in square_ring])
    assert moved.key != a.key
    assert len(a.key) == 32


def test_shape_is_immutable(square_ring):
    shape = pg.load(square_ring)
    with pytest.raises(dataclasses.FrozenInstanceError):
        shape.name = "other"


def test_shape_properties(square_ring):
    shape = pg.load(square_ring)
    np.testing.assert_allclose(shape.centroid, [1.0, 1.0])
    assert shape.radius == pytest.approx(np.sqrt(2))
    assert shape.size == pytest.approx(np.sqrt(8))
    assert shape.bounds == (0.0, 0.0, 2.0, 2.0)


def test_reload_a_shape_selects_part():
    two = pg.load(
        MultiPolygon([Polygon([(0, 0), (1, 0), (1, 1)]), Polygon([(5, 0), (9, 0), (9, 4)])])
    )
    assert pg.load(two, part="largest").area == 8.0


# --- bad input -----------------------------------------------------------------------------


def test_missing_file(tmp_path):
    with pytest.raises(ShapeLoadError, match="no such file") as info:
        pg.load(tmp_path / "missing.wkt")
    assert str(tmp_path / "missing.wkt") in str(info.value)


@pytest.mark.parametrize("suffix", [".wkt", ".geojson", ".svg", ".dxf", ".stl"])
def test_empty_file(tmp_path, suffix):
    path = tmp_path / f"empty{suffix}"
    path.write_text("")
    with pytest.raises(ShapeLoadError, match="empty") as info:
        pg.load(path)
    assert path.name in str(info.value)


def test_unknown_format(tmp_path):
    path = tmp_path / "part.xyz"
    path.write_text("0 0\n1 0\n")
    with pytest.raises(UnknownFormatError, match=r"unknown format '\.xyz'"):
        pg.load(path)


def test_format_override(tmp_path):
    path = tmp_path / "part.txt"
    path.write_text(DONUT_WKT)
    assert pg.load(path, format="wkt").area == 12.0


@pytest.mark.parametrize(
    ("suffix", "text", "match"),
    [
        (".wkt", "POLYGON ((0 0, 1 0", "not valid WKT"),
        (".geojson", "{not json", "not valid JSON"),
        (".geojson", "[1, 2, 3]", "not GeoJSON"),
        (".geojson", '{"type": "Polygon", "coordinates": 7}', "malformed GeoJSON"),
        (".geojson", '{"type": "FeatureCollection", "features": []}', "no geometry"),
    ],
)
def test_malformed_text_files(tmp_path, suffix, text, match):
    path = tmp_path / f"bad{suffix}"
    path.write_text(text)
    with pytest.raises(ShapeLoadError, match=match):
        pg.load(path)


def test_unreadable_bytes(tmp_path):
    path = tmp_path / "binary.wkt"
    path.write_bytes(b"\xff\xfe\x00\x81garbage")
    with pytest.raises(ShapeLoadError, match="cannot read"):
        pg.load(path)


def test_open_lines_are_not_a_region(tmp_path):
    path = tmp_path / "line.wkt"
    path.write_text("LINESTRING (0 0, 1 0, 1 1)")
    with pytest.raises(NoRegionError, match="no closed region.*LineString"):
        pg.load(path)


def test_self_intersection_refused_then_repaired_without_losing_area():
    bowtie = [(0, 0), (2, 2), (2, 0), (0, 2)]
    with pytest.raises(SelfIntersectionError, match="repair=True"):
        pg.load(bowtie)
    fixed = pg.load(bowtie, repair=True)
    assert fixed.geometry.is_valid
    assert fixed.area == pytest.approx(2.0)  # both triangles kept (buffer(0) keeps one)
    assert len(fixed.parts) == 2
    _oriented(fixed.geometry)


@pytest.mark.parametrize("ring", [[(0, 0), (1, 1), (2, 2)], [(0, 0), (1, 0), (1, 0), (0, 0)]])
def test_zero_area(ring):
    with pytest.raises(NoRegionError):
        pg.load(ring, repair=True)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite(bad):
    with pytest.raises(GeometryError, match="non-finite"):
        pg.load([(0, 0), (1, 0), (bad, 1)])
    with np.errstate(invalid="ignore"):
        poly = Polygon([(0, 0), (1, 0), (bad, 1)])
    with pytest.raises(GeometryError, match="non-finite"):
        pg.load(poly)


def test_bad_arguments(square_ring, tmp_path):
    with pytest.raises(InputError, match=r"\(V, 2\)"):
        pg.load(np.zeros((4, 3)))
    with pytest.raises(InputError, match="source"):
        pg.load(object())
    with pytest.raises(NoRegionError, match="at least 3 vertices"):
        pg.load([(0, 0), (1, 1)])
    with pytest.raises(InputError, match="units"):
        pg.load(square_ring, units="furlong")
    with pytest.raises(InputError, match="does not say its unit.*--source-units"):
        pg.load(square_ring, units="mm")
    path = tmp_path / "sq.wkt"
    path.write_text("POLYGON ((0 0, 1 0, 1 1, 0 0))")
    with pytest.raises(InputError, match="unknown option.*stroke"):
        pg.load(path, stroke=True)
    with pytest.raises(InputError, match="part"):
        pg.load(square_ring, part=1.5)


def test_errors_share_a_base_and_valueerror():
    for cls in (
        ShapeLoadError,
        GeometryError,
        NoRegionError,
        SelfIntersectionError,
        MultiplePartsError,
        UnknownFormatError,
        InputError,
    ):
        assert issubclass(cls, PlanarGraspError) and issubclass(cls, ValueError)


# --- readers through the public load ---------------------------------------------------------


def test_svg_units_are_recorded_and_converted():
    gear = pg.load(bundled("gear.svg"))
    assert gear.units == "mm" and gear.mm_per_unit == pytest.approx(1.0)
    inches = pg.load(bundled("gear.svg"), units="in")
    assert inches.units == "in"
    assert inches.area == pytest.approx(gear.area / 25.4**2)
    icon = pg.load(bundled("icon-nut-fill.svg"))
    assert icon.units == "px" and icon.mm_per_unit == pytest.approx(25.4 / 96)


def test_svg_stroke_option_through_load(tmp_path):
    path = tmp_path / "stroke.svg"
    path.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="20" height="20">'
        '<path d="M 2 10 L 18 10" fill="none" stroke="black" stroke-width="2"/></svg>'
    )
    with pytest.raises(NoRegionError, match="stroke"):
        pg.load(path)
    thick = pg.load(path, stroke=True)
    assert thick.area == pytest.approx(16 * 2, rel=0.2)


def test_dxf_units_and_layer_through_load():
    flange = pg.load(bundled("flange.dxf"))
    assert flange.units == "mm" and len(flange.geometry.interiors) == 6
    assert pg.load(bundled("flange.dxf"), units="cm").area == pytest.approx(flange.area / 100)


def test_mesh_silhouette_and_section_through_load():
    top = pg.load(bundled("bracket.stl"))
    cut = pg.load(bundled("bracket.stl"), height=3.0)
    assert top.units is None and len(top.geometry.interiors) == 2
    assert cut.area == pytest.approx(top.area, rel=1e-6)
    side = pg.load(bundled("bracket.stl"), axis="x")
    assert side.area < top.area
    with pytest.raises(InputError, match="unknown option"):
        pg.load(bundled("bracket.stl"), layer="0")


def test_default_units_apply_only_to_files_that_declare_none():
    import warnings

    declared = pg.load(bundled("flange.dxf"), default_units="in")
    assert declared.units == "mm"  # the file's $INSUNITS wins
    bare = pg.load(bundled("plate-with-hole.wkt"), default_units="in")
    assert bare.units == "in" and bare.mm_per_unit == 25.4
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # default_units never warns
        pg.load(bundled("gear.svg"), default_units="in")
    with pytest.warns(UserWarning, match="the file says its unit is mm, read as in"):
        forced = pg.load(bundled("flange.dxf"), source_units="in")
    assert forced.units == "in"
    with pytest.raises(InputError, match="default_units: give source_units .* not both"):
        pg.load(bundled("flange.dxf"), source_units="mm", default_units="mm")


def test_cli_mixed_batch_units_and_the_gripper_warning(capsys):
    from helpers import run_cli

    args = ["plan", bundled("plate-with-hole.wkt"), "--fingers", "3", "--count", "12", "--top", "1"]
    assert run_cli([*args, "--default-units", "mm"]) == 0
    assert "lengths in mm" in capsys.readouterr().out
    assert run_cli([*args, "--finger-radius", "1"]) == 0
    assert "has no unit, so the gripper's sizes" in capsys.readouterr().err


def test_tiny_holes_are_filled_with_one_warning_and_kept_on_request():
    """Burn-correction loops (holes of a few thousandths of a mm^2) and slivers are not
    features: filled by default, saying how many; a small real hole stays."""
    import warnings

    import shapely

    outer = [(0, 0), (100, 0), (100, 100), (0, 100)]
    loop = [(10, 10), (10.02, 10), (10.02, 10.02)]  # 2e-4 mm^2
    m2 = [(50, 50), (51.5, 50), (51.5, 51.5), (50, 51.5)]  # 2.25 mm^2: a real hole
    sliver = [(20, 20), (60, 20), (60, 20.001), (20, 20.001)]  # 1 um wide
    part = shapely.Polygon(outer, [loop, m2, sliver])
    with pytest.warns(pg.errors.PlanarGraspWarning, match="2 tiny hole") as said:
        shape = pg.load(part)
    assert len(said) == 1
    assert len(shape.geometry.interiors) == 1 and shape.area == pytest.approx(1e4 - 2.25)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        kept = pg.load(part, keep_tiny_holes=True)
        assert len(kept.geometry.interiors) == 3 and kept.loader["keep_tiny_holes"] is True
        assert len(pg.load(shapely.Polygon(outer, [m2])).geometry.interiors) == 1  # nothing said
    with pytest.raises(InputError, match="keep_tiny_holes"):
        pg.load(part, keep_tiny_holes="yes")


def test_the_record_says_which_part_of_which_file_read_how(tmp_path):
    sheet = tmp_path / "sheet.wkt"
    sheet.write_text("MULTIPOLYGON (((0 0, 4 0, 4 4, 0 4, 0 0)), ((9 0, 10 0, 10 1, 9 1, 9 0)))")
    one = pg.load(sheet, part=1)
    assert one.name == "sheet#1" and one.area == 1.0
    assert dict(one.loader) == {"format": "wkt", "options": {}, "part": 1}
    assert pg.load(sheet, part=1, name="tab").name == "tab"  # a name given wins
    assert pg.load(sheet, part="largest").name == "sheet"
    parts = pg.shape.split_parts(pg.load(sheet))
    assert [p.loader["part"] for p in parts] == [0, 1] and parts[1].name == "sheet#1"
    mesh_like = pg.io.reading_options("part.stl", None, {"height": 2.0})
    assert mesh_like == {"format": "mesh", "options": {"axis": "z", "height": 2.0}}
