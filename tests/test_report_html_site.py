"""Tests of ``planargrasp db report``: the index of a database's parts and a page per part."""

import json
import math
import re
import threading
import urllib.request
from html.parser import HTMLParser

import numpy as np
import pytest
from helpers import SHAPES, run_cli

import planargrasp as pg
from planargrasp.database import GraspDatabase
from planargrasp.report_html import PartEntry, index_html, site_server, write_site
from planargrasp.report_html._site import page_names, thumbnail_svg

SVG_NS = 'xmlns="http://www.w3.org/2000/svg"'
REQUESTS = ("http://", "https://", "//cdn", "<link", "src=", "@import", "url(", "fetch(",
            "XMLHttpRequest", "<iframe", "<img")  # fmt: skip
GRID = {"fingers": [2, 3], "mu": 0.5, "count": 12, "corner_clearance": 0.3}


@pytest.fixture(scope="module")
def database(tmp_path_factory):
    """Two parts that plan, one that fails to plan (saw), one file that fails to load."""
    folder = tmp_path_factory.mktemp("db")
    (folder / "saw.wkt").write_text("POLYGON((0 0, 0.5 0, 0.5 0.5, 0 0.5, 0 0))")
    (folder / "bowtie.wkt").write_text("POLYGON((0 0, 1 1, 1 0, 0 1, 0 0))")
    sources = [SHAPES / "l-shape.wkt", SHAPES / "square.geojson", folder / "saw.wkt",
               folder / "bowtie.wkt"]  # fmt: skip
    with GraspDatabase(folder / "g.sqlite") as db:
        summary = db.build(sources, workers=1, progress=False, **GRID)
    assert (summary.load_failures, summary.plan_failures) == (1, 2)
    return folder / "g.sqlite"


def _files(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}  # fmt: skip


class _Index(HTMLParser):
    """The index's header keys and rows: ``data-key``, ``data-failed``, cells, links."""

    def __init__(self):
        super().__init__()
        self.keys, self.rows, self.links, self._td = [], [], [], None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "th" and "data-key" in a:
            self.keys.append(a["data-key"])
        elif tag == "tr" and "data-key" in a:
            self.rows.append({"key": a["data-key"], "failed": a["data-failed"], "cells": []})
        elif tag == "td" and self.rows:
            self._td = [a.get("data-v"), "", a.get("class")]
            self.rows[-1]["cells"].append(self._td)
        elif tag == "a" and "href" in a:
            self.links.append(a["href"])

    def handle_endtag(self, tag):
        if tag == "td":
            self._td = None

    def handle_data(self, data):
        if self._td is not None:
            self._td[1] += data


def _index(text):
    page = _Index()
    page.feed(text)
    return page, [dict(zip(page.keys, r["cells"], strict=True)) | r for r in page.rows]


def test_db_report_writes_an_index_and_a_page_per_part(database, tmp_path, capsys):
    before = _files(database.parent)
    out = tmp_path / "site"
    assert run_cli(["db", "report", database, "--out", out]) == 0
    assert f"wrote 4 page(s) to {out}" in capsys.readouterr().out
    after = _files(database.parent)
    # read-only: not a byte of the database written, and no file left next to it (the build
    # left the file in rollback-journal mode, so the reader keeps no log or index beside it)
    assert after == before
    assert not [k for k in after if k.endswith(("-wal", "-shm"))]
    assert sorted(_files(out)) == ["index.html", "parts/l-shape.html", "parts/saw.html",
                                   "parts/square.html"]  # fmt: skip
    text = (out / "index.html").read_text(encoding="utf-8")
    assert [r for r in REQUESTS if r in text.replace(SVG_NS, "")] == []
    page, rows = _index(text)
    assert page.keys == ["thumb", "name", "units", "area", "set-1", "set-2", "status"]
    by_name = {r["name"][1]: r for r in rows}
    assert list(by_name) == ["l-shape", "saw", "square", "bowtie.wkt"]
    with GraspDatabase(database, readonly=True) as db:
        for name in ("l-shape", "square"):
            row = by_name[name]
            assert row["failed"] == "0" and row["status"][1] == "ok"
            for k, m in ((1, 2), (2, 3)):
                best = db.top(name, fingers=m).grasps.epsilon[0]
                assert float(row[f"set-{k}"][0]) == best  # exact
                assert row[f"set-{k}"][1] == f"{best:.4g}"
            assert float(row["area"][0]) == db.top(name, fingers=2).shape.area
    saw = by_name["saw"]
    assert saw["failed"] == "1" and saw["status"][1] == "failed (2)"
    assert saw["set-1"][1:] == ["failed", "failed"] and "corner_clearance" in text
    load = by_name["bowtie.wkt"]
    assert load["failed"] == "1" and "SelfIntersectionError" in text
    for link in page.links:  # relative links to pages that exist
        assert not link.startswith(("/", "http")) and (out / link.partition("#")[0]).is_file()
    assert "parts/l-shape.html#p2-plan" in page.links


def test_a_part_page_has_a_section_per_stored_parameter_set(database, tmp_path):
    with GraspDatabase(database, readonly=True) as db:
        write_site(db, tmp_path)
        stored = [db.stored(part, psid) for part, psid, _ in db.results()
                  if part["name"] == "square"]  # fmt: skip
    text = (tmp_path / "parts" / "square.html").read_text(encoding="utf-8")
    assert len(stored) == 2 and text.count('<section class="plan"') == 2
    for k, plan in enumerate(stored, 1):
        data = json.loads(re.search(rf'id="p{k}-data">(.*?)</script>', text).group(1))
        assert data["grasps"] == json.loads(json.dumps(plan.to_json()["grasps"]))
        assert f"square: parameter set {k} (fingers={k + 1}" in text
    assert 'href="../index.html"' in text
    saw = (tmp_path / "parts" / "saw.html").read_text(encoding="utf-8")
    assert saw.count('<section class="plan"') == 0 and saw.count("<li>set ") == 2


def test_the_site_has_the_same_bytes_and_replaces_an_old_one(database, tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    (b / "parts").mkdir(parents=True)
    (b / "index.html").write_text("old")
    (b / "parts" / "square.html").write_text("old")
    for out in (a, b):
        assert run_cli(["db", "report", database, "--out", out]) == 0
    assert _files(a) == _files(b)  # the same bytes; the old files replaced; no temporary file
    assert not [p for p in b.rglob("*") if p.name.startswith(".")]


def test_a_smaller_database_leaves_no_stale_page_and_spares_other_files(database, tmp_path, capsys):
    out = tmp_path / "site"
    assert run_cli(["db", "report", database, "--out", out]) == 0
    assert sorted(_files(out)) == ["index.html", "parts/l-shape.html", "parts/saw.html",
                                   "parts/square.html"]  # fmt: skip
    mine = {"parts/notes.html": b"<!DOCTYPE html><p>my notes</p>",  # not a part page
            "parts/readme.txt": b"kept",
            "parts/copy of square.html": (out / "parts" / "square.html").read_bytes(),
            "parts/sub/square.html": b"kept"}  # fmt: skip
    for name, data in mine.items():
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_bytes(data)
    small = tmp_path / "small.sqlite"
    with GraspDatabase(small) as db:
        db.build([SHAPES / "square.geojson"], workers=1, progress=False, **GRID)
    assert run_cli(["db", "report", small, "--out", out]) == 0
    files = _files(out)
    # the pages of l-shape and saw are gone: the new index does not link them
    assert sorted(files) == sorted(["index.html", "parts/square.html", *mine])
    assert all(files[name] == data for name, data in mine.items())
    _, rows = _index(files["index.html"].decode("utf-8"))
    assert [r["name"][1] for r in rows] == ["square"]
    again = tmp_path / "again"
    assert run_cli(["db", "report", small, "--out", again]) == 0
    assert {k: v for k, v in files.items() if k not in mine} == _files(again)


def test_db_report_refusals(database, tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    cases = [
        (["db", "report", database, "--out", tmp_path / "file"], "a file, not a folder", 1),
        (["db", "report", database, "--out", tmp_path / "s", "--port", "8001"],
         "--port: the port of --serve", 1),
        (["db", "report", tmp_path / "none.sqlite", "--out", tmp_path / "s"], "none.sqlite", 1),
    ]  # fmt: skip
    capsys.readouterr()
    for argv, message, code in cases:
        assert run_cli(argv) == code, argv
        assert message in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]
    assert (tmp_path / "file").read_text() == "x"


def test_the_server_serves_the_site(database, tmp_path):
    with GraspDatabase(database, readonly=True) as db:
        write_site(db, tmp_path)
    server = site_server(tmp_path, 0)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        host, port = server.server_address
        assert host == "127.0.0.1" and port > 0
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/parts/square.html") as r:
            assert r.read() == (tmp_path / "parts" / "square.html").read_bytes()
    finally:
        server.shutdown()
        server.server_close()
        thread.join()
    with pytest.raises(pg.errors.InputError, match="port: expected 0 to 65535"):
        site_server(tmp_path, 70000)


def _wavy(n=400, seed=0):
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    r = 50 + 6 * np.sin(7 * t + seed) + 2 * np.cos(13 * t)
    return pg.load(np.c_[r * np.cos(t), r * np.sin(t)], name=f"wavy-{seed}", source_units="mm")


def test_the_index_of_500_parts_stays_under_2_mb():
    shapes = [_wavy(seed=k % 7) for k in range(7)]  # 400 vertices each
    paramsets = [{"paramset_id": k, "options": f"fingers={2 + k % 2} mu=0.{k + 2}",
                  "fingers": 2 + k % 2} for k in range(1, 5)]  # fmt: skip
    rng = np.random.default_rng(0)
    entries = []
    for k in range(500):
        shape = shapes[k % 7]
        failed = {3: "InputError: " + "x" * 80} if k % 50 == 0 else {}
        margins = {j: float(rng.uniform(0, 0.6)) for j in (1, 2, 4)} | (
            {} if failed else {3: math.nan}
        )
        entries.append(PartEntry(f"part-{k:03d}-with-a-longish-name", f"{k:032x}", "mm",
                                 shape.area, f"parts/part-{k:03d}.html", shape,
                                 rng.uniform(-50, 50, (3, 2)), margins, failed))  # fmt: skip
    text = index_html(entries, paramsets, title="five hundred")
    size = len(text.encode("utf-8"))
    print(f"index of 500 parts (400-vertex outlines, 4 parameter sets): {size} bytes")
    assert size < 2_000_000
    page, rows = _index(text)
    assert len(rows) == 500 and sum(r["failed"] == "1" for r in rows) == 10
    assert text == index_html(entries, paramsets, title="five hundred")


def test_a_thumbnail_is_tiny_and_keeps_holes():
    shape = pg.load(SHAPES / "gear.svg")
    svg = thumbnail_svg(shape, [(0, 0), (10, 10)])
    assert len(svg) < 2500 and svg.count("<circle") == 2 and svg.count("Z") == 6  # 5 holes
    assert not re.search(r"\d\.\d", svg)  # integer coordinates
    assert thumbnail_svg(None) == ('<svg class="thumb" viewBox="0 0 100 100" '
                                   'aria-hidden="true"></svg>')  # fmt: skip


def test_page_names_are_safe_and_distinct():
    parts = [{"name": "Gear", "key": "a" * 32}, {"name": "gear", "key": "b" * 32},
             {"name": "../x y", "key": "c" * 32}, {"name": "", "key": "d" * 32}]  # fmt: skip
    assert page_names(parts) == ["parts/Gear-aaaaaaaaaaaa.html", "parts/gear-bbbbbbbbbbbb.html",
                                 "parts/_x_y.html", "parts/part.html"]  # fmt: skip
