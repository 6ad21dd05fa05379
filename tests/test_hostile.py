"""Hostile and damaged inputs: a clear PlanarGraspError (or the right answer), never a crash,
a hang, unbounded memory or a silently different part. Inputs are generated, not stored."""

import json
import sqlite3
import struct
import warnings

import numpy as np
import pytest
from helpers import bundled, run_cli

import planargrasp as pg
from planargrasp import closure
from planargrasp.database import GraspDatabase
from planargrasp.errors import (
    DatabaseError,
    GeometryError,
    InputError,
    PlanarGraspError,
    PlanarGraspWarning,
    ShapeLoadError,
)

SVG = '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" ' \
      'width="40mm" height="10mm" viewBox="0 0 40 10">{}</svg>'  # fmt: skip
SQUARE = "POLYGON ((0 0, 4 0, 4 4, 0 4, 0 0))"


def write(folder, name, text):
    path = folder / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


# -- nesting and expansion -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("gc.wkt", "GEOMETRYCOLLECTION (" * 30000 + "POINT (0 0)" + ")" * 30000),
        ("deep.geojson", '{"type": "Polygon", "coordinates": ' + "[" * 5000 + "]" * 5000 + "}"),
    ],
)
def test_deep_nesting_is_refused_before_the_parser(tmp_path, name, text):
    with pytest.raises(ShapeLoadError, match="nested .* deep"):
        pg.load(write(tmp_path, name, text))


def test_brackets_inside_json_strings_do_not_count(tmp_path):
    text = json.dumps({"type": "Feature", "properties": {"note": "(" * 500},
                       "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1],
                                                                        [0, 0]]]}})  # fmt: skip
    assert pg.load(write(tmp_path, "ok.geojson", text)).area == 0.5


def _use_bomb(levels):
    body = '<rect id="l0" width="1" height="1"/>'
    for k in range(1, levels):
        body += (f'<g id="l{k}"><use xlink:href="#l{k - 1}"/>'
                 f'<use xlink:href="#l{k - 1}" x="1"/></g>')  # fmt: skip
    return SVG.format(f"<defs>{body}</defs><use xlink:href='#l{levels - 1}'/>")


def test_svg_use_expansion_is_capped(tmp_path):
    path = write(tmp_path, "bomb.svg", _use_bomb(23))  # 2**22 copies from a 2 KB file
    assert path.stat().st_size < 3000
    with pytest.raises(ShapeLoadError, match="expands to more than 200,000 elements"):
        pg.load(path)
    assert pg.load(write(tmp_path, "fine.svg", _use_bomb(4))).area > 0  # 8 copies: fine


def test_svg_use_cycles_and_depth_are_refused(tmp_path):
    cyclic = SVG.format('<g id="a"><use xlink:href="#a"/><rect width="1" height="1"/></g>')
    with pytest.raises(ShapeLoadError, match="refers to itself"):
        pg.load(write(tmp_path, "cycle.svg", cyclic))
    deep = SVG.format("<g>" * 1000 + '<rect width="1" height="1"/>' + "</g>" * 1000)
    with pytest.raises(ShapeLoadError, match="nested more than 200 deep"):
        pg.load(write(tmp_path, "deep.svg", deep))


def _dxf(tmp_path, name, build):
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    build(doc)
    path = tmp_path / name
    doc.saveas(path)
    return path


def test_dxf_block_expansion_is_capped(tmp_path):
    def self_insert(doc):
        b = doc.blocks.new("B")
        b.add_lwpolyline([(0, 0), (1, 0), (1, 1)], close=True)
        b.add_blockref("B", (2, 0))
        b.add_blockref("B", (0, 2))
        doc.modelspace().add_blockref("B", (0, 0))

    def chain(doc):
        prev = doc.blocks.new("B0")
        prev.add_lwpolyline([(0, 0), (1, 0), (1, 1)], close=True)
        for k in range(1, 14):  # 4**13 copies
            b = doc.blocks.new(f"B{k}")
            for j in range(4):
                b.add_blockref(f"B{k - 1}", (j * 2.0**k, 0))
        doc.modelspace().add_blockref("B13", (0, 0))

    def minsert(doc):
        b = doc.blocks.new("B")
        b.add_lwpolyline([(0, 0), (1, 0), (1, 1)], close=True)
        ref = doc.modelspace().add_blockref("B", (0, 0))
        ref.grid(size=(30000, 30000), spacing=(2, 2))

    for name, build in (("self.dxf", self_insert), ("chain.dxf", chain), ("minsert.dxf", minsert)):
        path = _dxf(tmp_path, name, build)
        assert path.stat().st_size < 50_000
        with pytest.raises(ShapeLoadError, match="the drawing expands"):
            pg.load(path)


# -- memory bounded by the work asked for --------------------------------------------------


def test_contact_counts_are_bounded():
    gear = pg.load(bundled("gear.svg"))
    with pytest.raises(InputError, match=r"count: 1,000,000,000 contacts would need 56 GB"):
        pg.sample_contacts(gear, count=10**9)
    with pytest.raises(InputError, match=r"spacing: 1e-12 .* contacts"):
        pg.sample_contacts(gear, spacing=1e-12)
    for bad in (float("nan"), float("inf"), 2.5, "3", True):
        with pytest.raises(InputError, match="count"):
            pg.sample_contacts(gear, count=bad)


def test_a_sampled_search_tables_only_the_contacts_it_uses():
    gear = pg.load(bundled("gear.svg"))
    result = pg.plan(gear, fingers=2, count=6000, budget=300, top=3)
    assert result.stats.sampled and result.stats.candidates == 300
    # The same sets scored by the batch functions (no table): the same verdicts and margins.
    c, g = result.contacts, result.grasps
    kw = {"center": result.center, "torque_scale": result.torque_scale}
    np.testing.assert_array_equal(g.epsilon, pg.epsilon(g.points, g.normals, 0.5, **kw))
    with pytest.raises(InputError, match=r"count: a search over 6,000 contacts needs 8.64 GB"):
        pg.plan(gear, fingers=2, count=6000)
    assert closure.prepare_bytes(6000) > closure.PREPARE_MEMORY_LIMIT
    assert len(c) == 6000


# -- coordinates ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("z.wkt", "POLYGON Z ((0 0 5, 4 0 5, 4 4 6, 0 4 5, 0 0 5))"),
        (
            "alt.geojson",
            json.dumps(
                {
                    "type": "Polygon",
                    "coordinates": [[[0, 0, 10], [4, 0, 10], [4, 4, 10], [0, 4, 10], [0, 0, 10]]],
                }
            ),
        ),  # fmt: skip
    ],
)
def test_3d_coordinates_drop_z_and_say_so(tmp_path, name, text):
    with pytest.warns(PlanarGraspWarning, match="z values are dropped"):
        shape = pg.load(write(tmp_path, name, text))
    assert shape.area == 16.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlanarGraspWarning)
        assert len(pg.plan(write(tmp_path, name, text), count=12).grasps) > 0
    assert run_cli(["sample", write(tmp_path, name, text), "--count", 4]) == 0


@pytest.mark.parametrize(
    "text",
    [
        "POLYGON ((0 0, 1e200 0, 1e200 1e200, 0 1e200, 0 0))",
        "POLYGON ((0 0, 1e-300 0, 1e-300 1e-300, 0 1e-300, 0 0))",
    ],
)
def test_coordinates_beyond_double_precision_are_refused(tmp_path, text):
    with pytest.raises(GeometryError, match="planargrasp reads"):
        pg.load(write(tmp_path, "huge.wkt", text))


@pytest.mark.parametrize(
    "root",
    ['width="1e308in" height="1e308in" viewBox="0 0 1 1"',
     'width="1mm" height="1mm" viewBox="0 0 1e-320 1e-320"'],
)  # fmt: skip
def test_svg_scales_that_overflow_are_refused(tmp_path, root):
    text = f'<svg xmlns="http://www.w3.org/2000/svg" {root}><rect width="1" height="1"/></svg>'
    with pytest.raises(PlanarGraspError):
        pg.load(write(tmp_path, "scale.svg", text))


# -- silently different parts --------------------------------------------------------------


def test_negative_svg_sizes_are_not_drawn(tmp_path):
    for shape in ('<rect width="-5" height="5"/>', '<circle r="-3"/>', '<ellipse rx="-2" ry="1"/>'):
        body = shape + '<rect x="10" width="3" height="3"/>'
        loaded = pg.load(write(tmp_path, "neg.svg", SVG.format(body)))
        assert loaded.area == 9.0 and len(loaded.parts) == 1


# -- escaping exceptions -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "content"),
    [
        ("type.geojson", '{"type": "Banana", "coordinates": []}'),
        (
            "big.geojson",
            '{"type": "Polygon", "coordinates": [[[0, 0], ['
            + "9" * 400
            + ", 0], [1, 1], [0, 0]]]}",
        ),  # fmt: skip
        ("bin.dxf", b"AutoCAD Binary DXF\r\n\x1a\x00" + struct.pack("<h", 0) + b"SEC"),
        (
            "lat.stl",
            b"solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n"
            b"   vertex 1 0 0\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid t \xe9\n",
        ),  # fmt: skip
    ],
)
def test_malformed_files_give_one_clear_error(tmp_path, name, content):
    path = write(tmp_path, name, content)
    try:
        shape = pg.load(path)
    except PlanarGraspError as exc:
        assert str(path) in str(exc)
    else:  # the right answer: a Latin-1 byte in an ASCII STL is still a triangle
        assert name == "lat.stl" and shape.area == 0.5


def test_svg_stroke_extremes(tmp_path):
    body = '<path d="M0 0 L10 0 L10 5 Z" fill="none" stroke="black" stroke-width="{}" ' \
           'stroke-miterlimit="{}"/>'  # fmt: skip
    for width, limit in (("1e308", "4"), ("1", "nan")):
        path = write(tmp_path, "s.svg", SVG.format(body.format(width, limit)))
        try:
            pg.load(path, stroke=True)
        except PlanarGraspError as exc:
            assert str(path) in str(exc)


def test_dxf_extremes(tmp_path):
    def tiny(doc):
        doc.modelspace().add_lwpolyline([(0, 0), (1e-300, 0), (1e-300, 1e-300), (0, 1e-300)],
                                        close=True)  # fmt: skip

    def huge_insert(doc):
        b = doc.blocks.new("B")
        b.add_lwpolyline([(0, 0), (1, 0), (1, 1), (0, 1)], close=True)
        doc.modelspace().add_blockref("B", (0, 0), dxfattribs={"xscale": 1e300, "yscale": 1e300})

    for name, build in (("tiny.dxf", tiny), ("huge.dxf", huge_insert)):
        with pytest.raises(PlanarGraspError):
            pg.load(_dxf(tmp_path, name, build))
    square = _dxf(tmp_path, "sq.dxf", lambda d: d.modelspace().add_lwpolyline(
        [(0, 0), (1, 0), (1, 1), (0, 1)], close=True))  # fmt: skip
    with pytest.raises(InputError, match="layer: expected a layer name"):
        pg.load(square, layer=5)


def test_api_arguments_of_the_wrong_type():
    square = [(0, 0), (4, 0), (4, 4), (0, 4)]
    for kwargs in ({"count": float("nan")}, {"spacing": "1"}, {"rank_by": ["epsilon"]},
                   {"rng": "seed"}, {"mu": None}, {"fingers": "3"}):  # fmt: skip
        with pytest.raises(InputError):
            pg.plan(square, **kwargs)
    for bad in ("{not json", '{"schema": "planargrasp.plan/2"}', "[]", '{"schema": 5}'):
        with pytest.raises(PlanarGraspError):
            pg.Plan.from_json(bad)


def test_a_long_file_name_is_a_load_error(tmp_path):
    with pytest.raises(ShapeLoadError, match="cannot open|no such file"):
        pg.load(tmp_path / ("x" * 300 + ".wkt"))


# -- damaged databases ---------------------------------------------------------------------


@pytest.fixture
def database(tmp_path):
    path = tmp_path / "g.sqlite"
    parts = [write(tmp_path, f"p{k}.wkt", SQUARE.replace("4", str(4 + k))) for k in range(3)]
    with GraspDatabase(path) as db:
        db.build(parts, fingers=2, mu=0.5, count=8, workers=1, progress=False)
    return path, parts


_DAMAGE_SQL = {
    "record": ["UPDATE results SET data = substr(data, 1, 20)"],
    "drop": ["PRAGMA foreign_keys = OFF", "DROP TABLE contact_sets"],
    "rename": ["ALTER TABLE results RENAME COLUMN data TO dat"],
}


def _damage(path, how):
    if how in _DAMAGE_SQL:
        con = sqlite3.connect(path)
        for statement in _DAMAGE_SQL[how]:
            con.execute(statement)
        con.commit()
        con.close()
    elif how == "page":  # zero the first page of the results table
        con = sqlite3.connect(path)
        root = con.execute("SELECT rootpage FROM sqlite_master WHERE name = 'results'").fetchone()
        size = con.execute("PRAGMA page_size").fetchone()[0]
        con.close()
        data = bytearray(path.read_bytes())
        data[(root[0] - 1) * size : root[0] * size] = bytes(size)
        path.write_bytes(bytes(data))


@pytest.mark.parametrize("how", ["record", "drop", "rename", "page"])
def test_damage_found_after_open_is_one_database_error(database, how, capsys):
    path, parts = database
    con = sqlite3.connect(path)
    con.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    con.execute("PRAGMA journal_mode = DELETE")
    con.close()
    _damage(path, how)
    failures = 0
    for argv in (["top", path, "--shape", "p0"], ["stats", path], ["export", path, "-o", "-"],
                 ["parts", path]):  # fmt: skip
        rc = run_cli(["db", *argv])
        err = capsys.readouterr().err
        assert rc in (0, 1) and "Traceback" not in err
        if rc == 1:
            failures += 1
            assert err.count("\n") == 1 and str(path) in err
    assert failures >= 1
    before = path.read_bytes()
    rc = run_cli(["db", "build", path, *parts, "--count", 8, "--fingers", 2, "--workers", 1])
    err = capsys.readouterr().err
    assert rc in (0, 1) and "Traceback" not in err
    if how == "page":  # SQLite sees the damage: the build refuses before writing anything
        assert rc == 1 and "damaged" in err and path.read_bytes() == before


def test_a_zero_byte_file_is_not_a_database_and_stays_zero_bytes(tmp_path, capsys):
    path = tmp_path / "empty.sqlite"
    path.write_bytes(b"")
    for sub in ("stats", "parts", "export"):
        assert run_cli(["db", sub, path]) == 1
        assert "not a planargrasp database" in capsys.readouterr().err
    with pytest.raises(DatabaseError, match="not a planargrasp database"):
        GraspDatabase(path, readonly=True)
    assert path.read_bytes() == b""


def test_a_damaged_outline_is_refused_not_replaced_by_a_hole(tmp_path):
    """Two damaged vertex codes leave the plate's polyline with two vertices: recover mode
    keeps it, the hole is all that encloses anything, and that would be a different part."""
    path = _dxf(tmp_path, "plate.dxf", lambda d: (
        d.modelspace().add_lwpolyline([(0, 0), (10, 0), (10, 10), (0, 10)], close=True),
        d.modelspace().add_lwpolyline([(4, 4), (5, 4), (5, 5), (4, 5)], close=True),
    ))  # fmt: skip
    assert pg.load(path).area == 99.0
    lines = path.read_text().split("\n")
    start = lines.index("LWPOLYLINE")
    codes = [i for i in range(start, start + 80) if lines[i].strip() == "10"][:2]
    for i in codes:
        lines[i] = "1X"
    damaged = write(tmp_path, "damaged.dxf", "\n".join(lines))
    with pytest.raises(GeometryError, match="encloses nothing .* reaches beyond the part"):
        pg.load(damaged)
    # A degenerate closed entity inside the part is only reported.
    inside = _dxf(tmp_path, "inside.dxf", lambda d: (
        d.modelspace().add_lwpolyline([(0, 0), (10, 0), (10, 10), (0, 10)], close=True),
        d.modelspace().add_lwpolyline([(4, 4), (5, 4)], close=True),
    ))  # fmt: skip
    with pytest.warns(PlanarGraspWarning, match="1 closed entity enclose nothing"):
        assert pg.load(inside).area == 100.0
