import csv
import json
import math
import os
import re
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import V010, bundled, run_cli

import planargrasp as pg
from planargrasp import plan
from planargrasp.database import (
    SCHEMA_VERSION,
    DatabaseError,
    GraspDatabase,
    SchemaVersionError,
    _packed,
    read_export,
)
from planargrasp.errors import InputError
from planargrasp.params import PlanParams
from planargrasp.shape import load

COUNT = 16
GRID = {"fingers": (2, 3), "mu": (0.3, 0.6)}


def _star_wkt(rng, k):
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    radii = rng.uniform(0.6, 1.4, k) * rng.uniform(5, 50)
    xy = np.c_[radii * np.cos(angles), radii * np.sin(angles)]
    xy = np.vstack([xy, xy[:1]])
    return "POLYGON((" + ", ".join(f"{x!r} {y!r}" for x, y in xy.tolist()) + "))"


def write_parts(folder, n, seed=0):
    """n star-shaped polygons (simple by construction) as WKT files."""
    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for i in range(n):
        path = folder / f"part{i:03d}.wkt"
        path.write_text(_star_wkt(rng, int(rng.integers(5, 12))))
        paths.append(path)
    return paths


def comparable(db):
    """Every stored grasp plus the per-result records, less their timing."""
    stats = []
    for part, psid, params in db.results():
        record = db.stored(part, psid).to_json()
        record["stats"].pop("seconds")
        stats.append((part["key"], params.identity(), params.fingers, params.mu, record))
    stats.sort(key=lambda r: r[:4])
    return db.rows(), stats


def untimed(record):
    """A plan record without its timing (the one field two equal searches differ in)."""
    out = json.loads(json.dumps(record))
    out["stats"].pop("seconds")
    return out


@pytest.fixture(scope="module")
def parts(tmp_path_factory):
    return write_parts(tmp_path_factory.mktemp("parts"), 6)


@pytest.fixture(scope="module")
def reference(parts, tmp_path_factory):
    """An uninterrupted serial build of ``parts`` over GRID."""
    path = tmp_path_factory.mktemp("ref") / "ref.sqlite"
    with GraspDatabase(path) as db:
        summary = db.build(parts, workers=1, count=COUNT, **GRID)
        assert summary.computed == len(parts) * 4 and summary.failures == 0
        yield path, comparable(db)


# -- building and querying ----------------------------------------------------------------


def test_top_equals_plan(parts, reference):
    with GraspDatabase(reference[0], readonly=True) as db:
        found = 0
        for path in parts[:3]:
            for fingers in GRID["fingers"]:
                for mu in GRID["mu"]:
                    want = plan(path, fingers=fingers, mu=mu, count=COUNT).to_json()
                    got = db.top(path.stem, fingers=fingers, mu=mu, count=COUNT).to_json()
                    # The same record, field by field (all but the search's wall time).
                    assert set(got) == set(want)
                    for key in want:
                        assert untimed(got)[key] == untimed(want)[key], key
                    found += len(got["grasps"])
                    # With every option given as one PlanParams: the same again.
                    params = PlanParams(fingers=fingers, mu=mu, count=COUNT)
                    assert untimed(db.top(path.stem, params).to_json()) == untimed(want)
            # By file (content key) and with a limit: the first K in the same order.
            short = db.top(str(path), fingers=3, mu=0.6, count=COUNT, limit=3).to_json()
            assert short["grasps"] == want["grasps"][:3]
            # A smaller --top is answered from the stored top 10, like plan(top=4).
            four = plan(path, fingers=3, mu=0.6, count=COUNT, top=4).to_json()
            got = db.top(path.stem, fingers=3, mu=0.6, count=COUNT, top=4).to_json()
            assert untimed(got) == untimed(four)
        assert found > 30


def test_top_errors_name_the_problem(parts, reference):
    with GraspDatabase(reference[0], readonly=True) as db:
        with pytest.raises(DatabaseError, match="no part 'nope'"):
            db.top("nope", fingers=3, mu=0.3, count=COUNT)
        with pytest.raises(DatabaseError, match="no parameter set fingers=4"):
            db.top(parts[0].stem, fingers=4, mu=0.3, count=COUNT)
        with pytest.raises(DatabaseError, match="stored: .*count=16"):
            db.top(parts[0].stem, fingers=3, mu=0.3, count=64)  # built with count=16
        # Options not given match any stored value: the one stored set answers.
        assert db.top(parts[0].stem, fingers=3, mu=0.3).params.count == COUNT
        with pytest.raises(DatabaseError, match="4 stored parameter sets match.*fingers, mu"):
            db.top(parts[0].stem)
        with pytest.raises(InputError, match="limit"):
            db.top(parts[0].stem, fingers=3, mu=0.3, count=COUNT, limit=0)
        with pytest.raises(InputError, match="center"):
            db.top(parts[0].stem, fingers=3, mu=0.3, center=(0, 0))
        with pytest.raises(DatabaseError, match="read-only"):
            db.build(parts[:1])
    with pytest.raises(DatabaseError, match="no such database"):
        GraspDatabase(reference[0].with_name("missing.sqlite"), create=False)
    with pytest.raises(DatabaseError, match="no such database"):
        GraspDatabase(reference[0].with_name("missing.sqlite"), readonly=True)


def test_identical_run_does_nothing(parts, reference, tmp_path):
    path = tmp_path / "g.sqlite"
    with GraspDatabase(path) as db:
        db.build(parts[:3], workers=1, count=COUNT, **GRID)
        # A larger run does only the missing parts, an identical one does nothing.
        more = db.build(parts, workers=1, count=COUNT, **GRID)
        assert (more.computed, more.skipped) == (12, 12)
        again = db.build(parts, workers=1, count=COUNT, **GRID)
        assert (again.computed, again.skipped, again.grasps_stored) == (0, 24, 0)
        assert comparable(db) == reference[1]
        assert db.integrity_check() == "ok"
        mode = db._con.execute("PRAGMA journal_mode").fetchone()[0]
        assert mode == "wal" and db.schema_version == SCHEMA_VERSION


def test_process_pool_gives_the_same_rows(parts, reference, tmp_path):
    with GraspDatabase(tmp_path / "g.sqlite") as db:
        summary = db.build(parts, workers=2, count=COUNT, **GRID)
        assert summary.computed == 24 and summary.failures == 0
        assert comparable(db) == reference[1]


def test_failing_parts_are_recorded_and_the_build_goes_on(parts, tmp_path):
    bad = tmp_path / "bowtie.wkt"
    bad.write_text("POLYGON((0 0, 1 1, 1 0, 0 1, 0 0))")
    saw = tmp_path / "saw.wkt"  # loads, but every edge is within the corner clearance
    saw.write_text("POLYGON((0 0, 0.5 0, 0.5 0.5, 0 0.5, 0 0))")
    two = tmp_path / "two.wkt"  # a sheet of two parts: stored as two#0 and two#1
    two.write_text("MULTIPOLYGON(((0 0, 10 0, 10 10, 0 10, 0 0)), ((30 0, 50 0, 50 10, 30 10, "
                   "30 0)))")  # fmt: skip
    sources = [parts[0], bad, tmp_path / "missing.wkt", saw, parts[1], two]
    with GraspDatabase(tmp_path / "g.sqlite") as db:
        s = db.build(sources, workers=1, fingers=3, mu=0.5, count=COUNT, corner_clearance=0.3)
        assert (s.computed, s.load_failures, s.plan_failures, s.failures) == (5, 2, 1, 3)
        assert "failures 3 (2 load, 1 plan)" in str(s)
        info = db.stats()
        loads = {Path(f["source"]).name: f for f in info["load_failures"]}
        assert loads["bowtie.wkt"]["error"] == "SelfIntersectionError"
        assert "no such file" in loads["missing.wkt"]["message"]
        (failed,) = info["plan_failures"]
        assert failed["part"] == "saw" and "corner_clearance" in failed["message"]
        with pytest.raises(DatabaseError, match="failed: InputError"):
            db.top("saw", fingers=3, mu=0.5, count=COUNT)
        # The sheet's parts are parts of their own, largest first.
        assert db.top("two#0", fingers=3).shape.area == 200.0
        assert db.top("two#1", fingers=3).shape.area == 100.0
        sources = [parts[0], bad, tmp_path / "missing.wkt", saw, parts[1], two]
        # Failures are results: not retried, still counted, until asked.
        kw = {"workers": 1, "fingers": 3, "mu": 0.5, "count": COUNT, "corner_clearance": 0.3}
        again = db.build(sources, **kw)
        assert (again.computed, again.failures) == (0, 3)
        retry = db.build(sources, retry_failed=True, **kw)
        assert (retry.computed, retry.plan_failures) == (1, 1)
        # The fixed file is no longer a failure.
        bad.write_text("POLYGON((0 0, 2 0, 2 1, 0 1, 0 0))")
        fixed = db.build(sources, **kw)
        assert (fixed.computed, fixed.load_failures) == (1, 1)
        assert len(db.stats()["load_failures"]) == 1


def test_cli_build_top_stats_export(parts, tmp_path, capsys):
    db = str(tmp_path / "g.sqlite")
    bad = tmp_path / "bowtie.wkt"
    bad.write_text("POLYGON((0 0, 1 1, 1 0, 0 1, 0 0))")
    shapes = [*map(str, parts[:2])]
    argv = ["db", "build", db, *shapes, "--count", COUNT, "--workers", "1"]
    assert run_cli([*argv, "--fingers", "2", "3", "--mu", "0.3", "0.6"]) == 0
    out = capsys.readouterr().out
    assert "inputs 2, parameter sets 4" in out and "failures 0" in out
    assert run_cli(["db", "build", db, *shapes, bad, "--count", COUNT, "--friction-angle", 20]) == 1
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "1 failure(s)" in captured.err

    top = ["db", "top", db, "--shape", parts[0].stem, "--fingers", "3", "--mu", "0.6"]
    assert run_cli([*top, "--count", COUNT, "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    want = plan(parts[0], fingers=3, mu=0.6, count=COUNT).to_json()
    assert untimed(got) == untimed(want)
    assert run_cli([*top, "--limit", "2"]) == 0  # --count not given: matches the stored 16
    assert capsys.readouterr().out.count("\n") == 4  # title, header, 2 grasps
    assert run_cli([*top, "--count", "64"]) == 1  # count 64 was not built
    err = capsys.readouterr().err
    assert "no parameter set" in err and "count=16" in err and err.count("\n") == 1
    assert run_cli([*top, "--count", "0"]) == 1
    assert "--count: expected a positive integer" in capsys.readouterr().err

    assert run_cli(["db", "stats", db, "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["parts"] == 2 and len(info["paramsets"]) == 5
    assert run_cli(["db", "stats", db]) == 0
    assert "fingers=3 mu=0.6 count=16" in capsys.readouterr().out
    assert run_cli(["db", "export", db, "--format", "csv", "-o", tmp_path / "g.csv"]) == 0
    assert len(read_export(tmp_path / "g.csv")) == info["grasps"]
    assert run_cli(["db", "build", parts[0]]) == 2  # no shape after the database
    assert run_cli(["db", "stats", tmp_path / "none.sqlite"]) == 1
    assert not (tmp_path / "none.sqlite").exists()  # a read-only command creates nothing
    assert run_cli(["db", "build", db, *shapes, "--fric", "0.5"]) == 2  # no abbreviations
    capsys.readouterr()
    assert run_cli(["db", "build", "--help"]) == 0
    help_text = capsys.readouterr().out
    assert "--fingers M [M ...]" in help_text and "--scheduler ADDRESS" in help_text
    for flag in ("--layer", "--stroke", "--axis", "--height", "--input-format", "--part"):
        assert flag in help_text
    assert not re.search(r"--center(?![-\w])", help_text)  # not a database parameter


def test_cli_build_takes_the_loading_flags(tmp_path, capsys):
    """db build loads like plan: here a DXF layer, so the part is the one on that layer."""
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (10, 0), (10, 10), (0, 10)], close=True, dxfattribs={"layer": "A"})
    msp.add_lwpolyline([(20, 0), (50, 0), (50, 5), (20, 5)], close=True, dxfattribs={"layer": "B"})
    path = tmp_path / "two-layers.dxf"
    doc.saveas(path)
    db = tmp_path / "g.sqlite"
    assert run_cli(["db", "build", db, path, "--layer", "B", "--count", 12, "--workers", 1]) == 0
    assert run_cli(["db", "top", db, "--shape", path, "--layer", "B", "--json"]) == 0
    got = json.loads(capsys.readouterr().out.split("\n", 1)[1])
    want = plan(load(path, layer="B"), count=12).to_json()
    assert got["shape"]["key"] == want["shape"]["key"] and got["grasps"] == want["grasps"]


def test_build_refuses_bad_arguments(parts, tmp_path):
    with GraspDatabase(tmp_path / "g.sqlite") as db:
        with pytest.raises(InputError, match="center"):
            db.build(parts, center=(0, 0))
        with pytest.raises(InputError, match="fingers"):
            db.build(parts, fingers=(2, 9))
        with pytest.raises(InputError, match="mu"):
            db.build(parts, mu=-1.0)
        with pytest.raises(InputError, match="workers"):
            db.build(parts, workers=0)
        with pytest.raises(InputError, match="unknown search option"):
            db.build(parts, cuont=3)


# -- schema --------------------------------------------------------------------------------


def test_schema_version_mismatch_is_a_clear_error(tmp_path):
    path = tmp_path / "g.sqlite"
    GraspDatabase(path).close()
    con = sqlite3.connect(path)
    con.execute("PRAGMA user_version = 99")
    con.close()
    with pytest.raises(SchemaVersionError) as exc:
        GraspDatabase(path)
    message = str(exc.value)
    assert str(path) in message and "99" in message and f"version {SCHEMA_VERSION}" in message
    assert run_cli(["db", "stats", str(path)]) == 1


def test_foreign_sqlite_file_is_refused(tmp_path):
    path = tmp_path / "other.sqlite"
    con = sqlite3.connect(path)
    con.execute("CREATE TABLE t (x)")
    con.close()
    with pytest.raises(DatabaseError, match="not a planargrasp database"):
        GraspDatabase(path)
    (tmp_path / "text.sqlite").write_text("hello, this is not SQLite at all" * 10)
    with pytest.raises(DatabaseError, match="text.sqlite"):
        GraspDatabase(tmp_path / "text.sqlite")


# -- exports -------------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", ["csv", "json", "parquet"])
def test_export_round_trips(fmt, reference, tmp_path):
    if fmt == "parquet":
        pytest.importorskip("pyarrow", reason="parquet export needs pyarrow")
    out = tmp_path / f"g.{fmt}"
    with GraspDatabase(reference[0], readonly=True) as db:
        n = db.export(out)
        rows = db.rows()
    assert n == len(rows) > 0
    assert read_export(out) == rows


# -- crashes and concurrency ---------------------------------------------------------------

BUILDER = textwrap.dedent(
    """
    import json, sys, time
    from planargrasp import planner as module
    from planargrasp.database import GraspDatabase

    real = module.plan
    def slow(*args, **kwargs):  # make the build last long enough to be interrupted
        time.sleep({delay})
        return real(*args, **kwargs)
    module.plan = slow

    db, parts = sys.argv[1], sys.argv[2:]
    with GraspDatabase(db) as g:
        s = g.build(parts, workers=1, progress=False, count={count},
                    fingers={fingers}, mu={mu})
    print(json.dumps({{"computed": s.computed, "skipped": s.skipped,
                      "failures": s.failures}}))
    """
)


def _builder(tmp_path, db, parts, delay):
    script = tmp_path / "builder.py"
    script.write_text(
        BUILDER.format(delay=delay, count=COUNT, fingers=GRID["fingers"], mu=GRID["mu"])
    )
    return subprocess.Popen(
        [sys.executable, str(script), str(db), *map(str, parts)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _stored(db):
    if not db.exists():
        return 0
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)
        try:
            return con.execute("SELECT count(*) FROM results").fetchone()[0]
        finally:
            con.close()
    except sqlite3.OperationalError:  # schema not created yet
        return 0


def test_kill_9_then_resume(parts, reference, tmp_path):
    db = tmp_path / "g.sqlite"
    proc = _builder(tmp_path, db, parts, delay=0.15)
    deadline = time.monotonic() + 30
    while _stored(db) < 4 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.communicate()
    assert proc.returncode == -signal.SIGKILL, "the builder finished before it was killed"
    before = _stored(db)
    assert 4 <= before < 24
    with GraspDatabase(db) as g:
        assert g.integrity_check() == "ok"
        # Only whole results: every stored result has all its grasps.
        counts = g._con.execute("SELECT n_grasps, data FROM results").fetchall()
        assert all(n == _packed.unpack(data)[1]["n"] for n, data in counts)
        resumed = g.build(parts, workers=1, count=COUNT, **GRID)
        assert (resumed.computed, resumed.skipped) == (24 - before, before)
        assert g.integrity_check() == "ok"
        assert comparable(g) == reference[1]


def test_two_concurrent_builders(parts, reference, tmp_path):
    db = tmp_path / "g.sqlite"
    procs = [_builder(tmp_path, db, parts, delay=0.02) for _ in range(2)]
    outputs = [p.communicate(timeout=120) for p in procs]
    for p, (_, err) in zip(procs, outputs, strict=True):
        assert p.returncode == 0, err
    summaries = [json.loads(out) for out, _ in outputs]
    assert sum(s["computed"] for s in summaries) == 24  # each result stored exactly once
    assert all(s["failures"] == 0 for s in summaries)
    with GraspDatabase(db) as g:
        assert g.integrity_check() == "ok"
        assert comparable(g) == reference[1]


def test_dask_cluster_gives_the_same_rows(parts, reference, tmp_path):
    distributed = pytest.importorskip("distributed", reason="needs the dist extra (dask)")
    with (
        distributed.LocalCluster(
            n_workers=1,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
        ) as cluster,
        GraspDatabase(tmp_path / "g.sqlite") as db,
    ):
        summary = db.build(parts, scheduler=cluster.scheduler_address, count=COUNT, **GRID)
        assert summary.computed == 24 and summary.failures == 0
        assert comparable(db) == reference[1]


def test_missing_scheduler_is_a_clear_error(parts, tmp_path, monkeypatch):
    pytest.importorskip("distributed", reason="needs the dist extra (dask)")
    monkeypatch.setattr("planargrasp.database._build._CONNECT_TIMEOUT", "1s")
    with GraspDatabase(tmp_path / "g.sqlite") as db:
        with pytest.raises(DatabaseError, match="tcp://127.0.0.1:9"):
            db.build(parts[:1], scheduler="tcp://127.0.0.1:9", count=COUNT)


@pytest.mark.skipif(os.name != "posix", reason="uses a POSIX signal")
def test_ctrl_c_keeps_whole_results(parts, tmp_path):
    db = tmp_path / "g.sqlite"
    proc = _builder(tmp_path, db, parts, delay=0.15)
    deadline = time.monotonic() + 30
    while _stored(db) < 2 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    proc.communicate()
    assert proc.returncode != 0
    with GraspDatabase(db) as g:
        assert g.integrity_check() == "ok"
        assert 2 <= g.stats()["results"] < 24


# -- databases written by planargrasp 0.1.0 (schema 1) --------------------------------------


def _fingerprint(path):
    return path.read_bytes(), sorted(p.name for p in path.parent.iterdir())


def test_schema_1_database_is_read_without_writing(tmp_path):
    """Read-only: the 0.1.0 file is migrated in memory, never on disk, and answers as before."""
    path = tmp_path / "old.sqlite"
    path.write_bytes((V010 / "schema1.sqlite").read_bytes())
    before = _fingerprint(path)
    old = json.loads((V010 / "top_lshape.json").read_text())
    with GraspDatabase(path, readonly=True) as db:
        assert db.schema_version == SCHEMA_VERSION
        got = db.top("l-shape", fingers=3, mu=0.5, count=16, top=4).to_json()
        info = db.stats()
    for key in ("indices", "points", "normals", "epsilon", "epsilon_linf", "min_friction"):
        assert [g[key] for g in got["grasps"]] == [g[key] for g in old["grasps"]], key
    assert got["contacts"] == old["contacts"] and got["center"] == old["center"]
    new = {
        "notes": [],
        "gripper_out": 0,
        "partial": False,
        "tested": 0,
        "pruned": 0,
        "scored": 0,
        "fc_counted": True,
        "workers": 1,
    }  # fields added since: defaults
    assert got["stats"] == {**old["stats"], **new}
    assert got["planargrasp"] == "0.1.0"
    assert (info["parts"], info["results"], info["grasps"]) == (4, 12, 24)
    assert len(info["load_failures"]) == 1 and len(info["plan_failures"]) == 4
    for argv in (["stats", path], ["top", path, "--shape", "l-shape", "--fingers", 3, "--mu", 0.5],
                 ["export", path, "-o", "-"]):  # fmt: skip
        assert run_cli(["db", *argv]) == 0
    assert _fingerprint(path) == before


def test_schema_1_database_is_migrated_in_place_by_a_writer(tmp_path):
    path = tmp_path / "old.sqlite"
    path.write_bytes((V010 / "schema1.sqlite").read_bytes())
    with GraspDatabase(path, readonly=True) as db:
        read_only = db.rows(), db.stats()["paramsets"]
    with GraspDatabase(path) as db:
        assert db.schema_version == SCHEMA_VERSION and db.integrity_check() == "ok"
        assert db.rows() == read_only[0] and db.stats()["paramsets"] == read_only[1]
        rows = db._con.execute("SELECT sum(n_grasps) FROM results").fetchone()[0]
        assert rows == 24 == len(db.rows())
        with pytest.raises(DatabaseError, match="failed: MultiplePartsError"):
            db.top("two", fingers=2, mu=0.5)
    con = sqlite3.connect(path)
    assert con.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    columns = [r[1] for r in con.execute("PRAGMA table_info(results)")]
    assert "data" in columns and "record" not in columns
    assert not con.execute("SELECT * FROM sqlite_master WHERE name = 'grasps'").fetchall()
    con.close()


def test_a_failed_migration_leaves_the_file_as_it_was(tmp_path, monkeypatch):
    from planargrasp.database import _schema

    path = tmp_path / "old.sqlite"
    path.write_bytes((V010 / "schema1.sqlite").read_bytes())

    def broken(con):
        con.execute("DROP TABLE grasps")
        raise RuntimeError("disk on fire")

    monkeypatch.setitem(_schema.MIGRATIONS, 1, (2, broken))
    with pytest.raises(RuntimeError, match="disk on fire"):
        GraspDatabase(path)
    con = sqlite3.connect(path)
    assert con.execute("PRAGMA user_version").fetchone()[0] == 1
    assert con.execute("SELECT count(*) FROM grasps").fetchone()[0] == 24
    con.close()


def test_queries_by_friction_angle_mu_at_most_and_parts(parts, tmp_path, capsys):
    db = tmp_path / "g.sqlite"
    argv = ["db", "build", db, *parts[:2], "--count", COUNT, "--workers", 1, "--no-progress"]
    assert run_cli([*argv, "--friction-angle", 20, 30]) == 0
    capsys.readouterr()
    top = ["db", "top", db, "--shape", parts[0].stem, "--json"]
    # tan(20 deg) computed again matches the stored mu (within 1e-9, not bit for bit).
    assert run_cli([*top, "--friction-angle", 20]) == 0
    got = json.loads(capsys.readouterr().out)
    assert math.isclose(got["params"]["mu"], math.tan(math.radians(20)), rel_tol=1e-15)
    # The largest stored mu not above 0.5 is tan(20 deg) = 0.364; above 0.58, tan(30 deg).
    for at_most, angle in ((0.5, 20), (0.6, 30)):
        assert run_cli([*top, "--mu-at-most", at_most]) == 0
        got = json.loads(capsys.readouterr().out)
        assert math.isclose(got["params"]["mu"], math.tan(math.radians(angle)))
    assert run_cli([*top, "--mu-at-most", 0.1]) == 1
    assert "no parameter set" in capsys.readouterr().err
    assert run_cli([*top, "--mu-at-most", 0.5, "--mu", 0.3]) == 1
    assert "mu, mu_at_most: give one" in capsys.readouterr().err
    assert run_cli(["db", "parts", db, "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [p["name"] for p in listed] == sorted(p.stem for p in parts[:2])
    assert all(p["results"] == 2 and p["source"].endswith(".wkt") for p in listed)
    assert run_cli(["db", "parts", db]) == 0
    assert parts[0].stem in capsys.readouterr().out


def test_a_query_never_creates_a_database(tmp_path):
    path = tmp_path / "missing.sqlite"
    db = GraspDatabase(path)  # may be built later, but a query on it is an error
    with pytest.raises(DatabaseError, match="no such database"):
        db.top("x", fingers=3, mu=0.5)
    with pytest.raises(DatabaseError, match="no such database"):
        db.stats()
    db.close()
    assert not path.exists()


def test_csv_export_has_flat_finger_columns(reference, tmp_path):
    out = tmp_path / "g.csv"
    with GraspDatabase(reference[0], readonly=True) as db:
        db.export(out)
    rows = list(csv.DictReader(out.read_text().splitlines()))
    two = next(r for r in rows if r["fingers"] == "2")
    three = next(r for r in rows if r["fingers"] == "3")
    assert two["x1"] != "" and two["x2"] == "" and three["x2"] != ""
    assert float(three["nx0"]) ** 2 + float(three["ny0"]) ** 2 == pytest.approx(1.0)
    assert json.loads(three["params"])["count"] == COUNT


@pytest.mark.skipif(os.name != "posix", reason="uses a POSIX signal")
def test_a_task_that_crashes_its_worker_is_its_own_failure():
    """The pool runs the tasks in flight at a crash again, each alone; the rest go on."""
    from helpers import crash_on

    from planargrasp.database._build import WorkerDied, _run_pool

    tasks = ["a", "b", "crash", "c", "raise", "d", "e", "f"]
    got = dict(_run_pool(tasks, 2, crash_on))
    assert sorted(got) == sorted(tasks)
    assert isinstance(got["crash"], WorkerDied) and "segmentation fault" in str(got["crash"])
    assert isinstance(got["raise"], ValueError)
    assert all(got[t] == t.upper() for t in "abcdef")


@pytest.mark.parametrize("hand", ["jaw", "fingertips"])
@pytest.mark.parametrize("fmt", ["csv", "json", "parquet"])
def test_export_of_a_database_built_with_a_gripper(hand, fmt, tmp_path):
    """The gripper's pose is typed in Parquet (a struct, a list of points), read back whole."""
    if fmt == "parquet":
        pa = pytest.importorskip("pyarrow", reason="parquet export needs pyarrow")
    gripper = pg.ParallelJaw(max_opening=80) if hand == "jaw" else pg.Fingertips(radius=1.0)
    fingers = 2 if hand == "jaw" else 3
    params = pg.PlanParams(fingers=fingers, gripper=gripper, top=3,
                           **({} if hand == "jaw" else {"count": 24}))  # fmt: skip
    out = tmp_path / f"g.{fmt}"
    with GraspDatabase(tmp_path / "g.sqlite") as db:
        db.build([bundled("square.geojson")], params, workers=1)
        n = db.export(out)
        rows = db.rows()
    # a jaw holds the square in two ways (across either pair of faces)
    assert n == len(rows) == (2 if hand == "jaw" else 3)
    back = read_export(out)
    if fmt == "csv":  # the flat columns: the pose is in the per-finger columns
        assert len(back) == n
        return
    assert back == rows
    key = "jaw" if hand == "jaw" else "fingertips"
    assert all(r[key] is not None for r in back)
    if fmt == "parquet":
        import pyarrow.parquet as pq

        field = pq.read_table(out).schema.field(key)
        expect = pa.types.is_struct if hand == "jaw" else pa.types.is_list
        assert expect(field.type)


@pytest.mark.parametrize("fmt", ["csv", "json", "parquet"])
def test_export_of_a_database_built_with_a_task(fmt, tmp_path):
    """The task answers are typed columns of every export format, read back as stored."""
    if fmt == "parquet":
        pytest.importorskip("pyarrow", reason="parquet export needs pyarrow")
    from planargrasp.tasks import Task

    part = tmp_path / "rect.wkt"
    part.write_text("POLYGON ((-50 -20, 50 -20, 50 20, -50 20, -50 -20))")
    jaw = pg.ParallelJaw(max_opening=80, pad_width=10, max_force=20)
    params = pg.PlanParams(fingers=2, gripper=jaw, top=3, task=Task(mass=0.2, gravity="down"))
    out = tmp_path / f"g.{fmt}"
    with GraspDatabase(tmp_path / "g.sqlite") as db:
        db.build([pg.load(part, source_units="mm")], params, workers=1)
        assert db.export(out) == 3
        rows = db.rows()
    plan = pg.plan(pg.load(part, source_units="mm"), params)
    back = read_export(out)
    for r, b in zip(rows, back, strict=True):
        assert b["required_force_n"] == r["required_force_n"] and b["holds"] == r["holds"]
        assert b["max_payload_kg"] == r["max_payload_kg"]
    want = plan.grasps.required_force
    assert [r["required_force_n"] for r in rows] == pytest.approx(want, rel=1e-12)
    assert [r["holds"] for r in rows] == plan.grasps.holds.tolist() and rows[0]["holds"]


def test_db_export_takes_the_format_from_the_suffix(tmp_path, capsys):
    with GraspDatabase(tmp_path / "g.sqlite") as db:
        db.build([bundled("square.geojson")], pg.PlanParams(fingers=2, count=8, top=2), workers=1)
    assert run_cli(["db", "export", tmp_path / "g.sqlite", "-o", tmp_path / "x.json"]) == 0
    assert len(read_export(tmp_path / "x.json")) == 2  # JSON, not CSV in a .json file


# -- robot poses from the database (the pose flags of plan, shared by db top and db export) --

_RECT = "POLYGON ((-50 -20, 50 -20, 50 20, -50 20, -50 -20))"
_L = "POLYGON ((0 0, 60 0, 60 20, 20 20, 20 50, 0 50, 0 0))"
_POSE = ["--part-pose", 0.5, 0.2, 30, "--surface-z", 0.75, "--grasp-height", 0.01,
         "--tcp-offset", 0.05, "--joint-names", "finger_joint"]  # fmt: skip
_HANDS = {"jaw": ["--gripper", "jaw", "--max-opening", 80, "--top", 4],
          "points": ["--fingers", 3, "--count", 16, "--top", 4]}  # fmt: skip


def _same_export(a, b, fmt):
    if fmt == "graspnet":
        assert np.array_equal(np.load(a), np.load(b))
    else:
        assert a.read_bytes() == b.read_bytes()


@pytest.fixture(scope="module")
def pose_db(tmp_path_factory):
    """Two parts in mm, each planned with a jaw and with three point fingers."""
    folder = tmp_path_factory.mktemp("posedb")
    (folder / "rect.wkt").write_text(_RECT)
    (folder / "ell.wkt").write_text(_L)
    db = folder / "g.sqlite"
    for hand in _HANDS.values():
        argv = ["db", "build", db, folder / "rect.wkt", folder / "ell.wkt", "--source-units",
                "mm", "--workers", 1, "--no-progress", *hand]  # fmt: skip
        assert run_cli(argv) == 0
    return folder, db


@pytest.mark.parametrize(
    ("hand", "fmt"),
    [("jaw", "moveit"), ("jaw", "poses"), ("jaw", "poses-csv"), ("jaw", "graspnet"),
     ("points", "moveit"), ("points", "poses-csv")],
)  # fmt: skip
def test_db_top_exports_the_file_plan_exports(pose_db, hand, fmt, tmp_path, capsys):
    """The same flags, the same part and parameters: the same bytes as `plan --export`."""
    folder, db = pose_db
    suffix = {"graspnet": ".npy", "poses-csv": ".csv"}.get(fmt, ".json")
    planned, stored = tmp_path / f"plan{suffix}", tmp_path / f"top{suffix}"
    argv = ["plan", folder / "rect.wkt", "--source-units", "mm", *_HANDS[hand], *_POSE]
    assert run_cli([*argv, "--export", fmt, planned]) == 0
    top = ["db", "top", db, "--shape", "rect", *_HANDS[hand], *_POSE]
    assert run_cli([*top, "--export", fmt, stored]) == 0
    _same_export(planned, stored, fmt)
    assert f"wrote {stored}" in capsys.readouterr().out


def test_db_top_export_to_stdout_prints_the_table_on_stderr(pose_db, capsys):
    folder, db = pose_db
    top = ["db", "top", db, "--shape", "ell", *_HANDS["jaw"], *_POSE]
    assert run_cli([*top, "--export", "poses-csv", "-"]) == 0
    got = capsys.readouterr()
    assert got.out.startswith("rank,x,y,z,") and len(got.out.splitlines()) == 5
    assert got.err.startswith("ell: 4 grasp(s)")
    assert run_cli([*top, "--export", "poses-csv", "-", "--json"]) == 1
    assert "only one of them can go to stdout" in capsys.readouterr().err


def test_db_export_writes_every_stored_plan_as_plan_would(pose_db, tmp_path, capsys):
    folder, db = pose_db
    out = tmp_path / "poses"
    assert run_cli(["db", "export", db, "--export", "moveit", out, *_POSE]) == 0
    assert capsys.readouterr().out == f"wrote 4 file(s) to {out}\n"
    with GraspDatabase(db, readonly=True) as g:
        results = g.results()
    names = sorted(f"{part['name']}-{psid}.json" for part, psid, _ in results)
    assert sorted(p.name for p in out.iterdir()) == names and len(names) == 4
    for part, psid, params in results:
        hand = "jaw" if params.gripper is not None else "points"
        one = tmp_path / f"{part['name']}-{psid}.json"
        argv = ["plan", folder / f"{part['name']}.wkt", "--source-units", "mm", *_HANDS[hand],
                *_POSE, "--export", "moveit", one]  # fmt: skip
        assert run_cli(argv) == 0
        _same_export(one, out / one.name, "moveit")


def test_db_pose_exports_refuse_before_writing(pose_db, tmp_path, capsys):
    folder, db = pose_db
    out = tmp_path / "none"
    export = ["db", "export", db, "--grasp-height", 0.01]
    # GraspNet is a jaw's format: the point-finger plans are refused, and nothing is written
    assert run_cli([*export, "--export", "graspnet", out]) == 1
    assert "parallel-jaw format" in capsys.readouterr().err and not out.exists()
    assert run_cli([*export, "--yaw-reference", 10, "--export", "poses", out]) == 1
    assert "--yaw-reference" in capsys.readouterr().err and not out.exists()
    assert run_cli([*export, "--export", "poses", "-"]) == 1  # a folder, not stdout
    assert run_cli([*export, "--export", "poses", out, "-o", tmp_path / "x.csv"]) == 1
    assert "-o/--output" in capsys.readouterr().err and not out.exists()
    assert run_cli(["db", "export", db, "--grasp-height", 0.01]) == 1  # no --export
    assert "applies only with --export" in capsys.readouterr().err
    assert run_cli(["db", "top", db, "--shape", "rect", "--face-down"]) == 1
    assert "--face-down: applies only with --export" in capsys.readouterr().err
    assert run_cli(["db", "export", db, "-o", tmp_path / "rows.csv"]) == 0  # the rows: csv
    # 4 point-finger grasps of each part; a jaw holds the L in 4 ways, the rectangle in one
    assert len(read_export(tmp_path / "rows.csv")) == 4 + 4 + 4 + 1

    unitless = tmp_path / "u.sqlite"
    assert run_cli(["db", "build", unitless, folder / "rect.wkt", "--workers", 1, "--count", 12,
                    "--no-progress"]) == 0  # fmt: skip
    capsys.readouterr()
    for argv in (["db", "export", unitless, "--export", "poses", out],
                 ["db", "top", unitless, "--shape", "rect", "--export", "poses", out]):  # fmt: skip
        assert run_cli([*argv, "--grasp-height", 0.01]) == 1
        err = capsys.readouterr().err
        assert "states no unit" in err and "--source-units" in err and not out.exists()


def test_db_export_selects_parts_and_parameter_sets(pose_db, tmp_path, capsys):
    """--shape, --fingers, --mu, --params keep only those rows (and refuse what is not there)."""
    folder, db = pose_db
    with GraspDatabase(db, readonly=True) as g:
        every = g.rows()
        jaw_set = next(psid for _, psid, p in g.results() if p.gripper is not None)
        assert len(g.results(shapes=["rect"])) == 2 and len(g.results(fingers=3)) == 2
        with pytest.raises(InputError, match="fingers 5"):
            g.results(fingers=5)
        with pytest.raises(InputError, match="mu 0.45"):
            g.export(tmp_path / "x.csv", mu=0.45)
        with pytest.raises(InputError, match="shapes"):
            g.results(shapes="rect")  # a list of parts, not one name
    out = tmp_path / "sel.csv"
    argv = ["db", "export", db, "-o", out]
    assert run_cli([*argv, "--shape", "ell", "--fingers", 3]) == 0
    rows = read_export(out)
    want = [r for r in every if r["part"] == "ell" and r["params"]["fingers"] == 3]
    assert len(rows) == len(want) == 4 and {r["part"] for r in rows} == {"ell"}
    assert [r["rank"] for r in rows] == [r["rank"] for r in want]
    assert run_cli([*argv, "--params", jaw_set]) == 0
    assert {r["paramset_id"] for r in read_export(out)} == {jaw_set}
    assert run_cli([*argv, "--shape", "nope"]) == 1
    assert "nope" in capsys.readouterr().err
    assert run_cli([*argv, "--params", 99]) == 1
    assert "99" in capsys.readouterr().err


def test_db_export_puts_each_part_at_its_own_pose(pose_db, tmp_path, capsys):
    """--part-poses FILE: each part's file is what `plan --export` writes at that part's pose."""
    folder, db = pose_db
    table = tmp_path / "poses.csv"
    table.write_text("part,x,y,yaw,surface_z\nrect,0.5,0.2,30,0.75\nell,-0.3,0.4,-45,0.8\n")
    out = tmp_path / "each"
    flags = ["--grasp-height", 0.01, "--tcp-offset", 0.05, "--joint-names", "finger_joint"]
    assert run_cli(["db", "export", db, "--export", "moveit", out, "--part-poses", table,
                    "--fingers", 2, *flags]) == 0  # fmt: skip
    capsys.readouterr()
    for name, pose in (("rect", [0.5, 0.2, 30, "--surface-z", 0.75]),
                       ("ell", [-0.3, 0.4, -45, "--surface-z", 0.8])):  # fmt: skip
        (got,) = out.glob(f"{name}-*.json")
        one = tmp_path / f"{name}.json"
        argv = ["plan", folder / f"{name}.wkt", "--source-units", "mm", *_HANDS["jaw"],
                "--part-pose", *pose, *flags, "--export", "moveit", one]  # fmt: skip
        assert run_cli(argv) == 0
        _same_export(one, got, "moveit")
    # a part the table leaves out needs --part-pose; a table naming an unknown part is refused
    short = tmp_path / "short.json"
    short.write_text('{"rect": [0.5, 0.2, 30]}')
    again = ["db", "export", db, "--export", "poses", tmp_path / "x", *flags]
    assert run_cli([*again, "--part-poses", short]) == 1
    assert "no pose for" in capsys.readouterr().err and not (tmp_path / "x").exists()
    assert run_cli([*again, "--part-poses", short, "--part-pose", 0, 0, 0]) == 0
    capsys.readouterr()
    bad = tmp_path / "bad.json"
    for text, said in (('{"nope": [0, 0, 0]}', "no stored part 'nope'"),
                       ('{"rect": [0, "a", 0]}', "expected x, y, yaw"),
                       ("[1, 2]", "expected an object")):  # fmt: skip
        bad.write_text(text)
        assert run_cli([*again, "--part-poses", bad]) == 1
        assert said in capsys.readouterr().err
    assert run_cli(["db", "export", db, "--part-poses", short, "-o", tmp_path / "r.csv"]) == 1
    assert "applies only with --export" in capsys.readouterr().err


_OPTIONAL = {  # every optional answer a database row can carry, for each hand
    "points": {"fingers": 3, "count": 16, "pfc": 32, "regions": True, "refine": True},
    "fingertips": {"fingers": 3, "count": 16, "pfc": 32, "regions": True,
                   "gripper": pg.Fingertips(radius=1.0)},
    "jaw": {"fingers": 2, "pfc": 32, "regions": True,
            "gripper": pg.ParallelJaw(max_opening=80, pad_width=10, max_force=20)},
}  # fmt: skip


@pytest.fixture(scope="module")
def optional_db(tmp_path_factory):
    """A database of one part planned with every hand, each with PFC, regions and a task."""
    from planargrasp.tasks import Task

    tmp = tmp_path_factory.mktemp("optional")
    part = tmp / "rect.wkt"
    part.write_text("POLYGON ((-50 -20, 50 -20, 50 20, -50 20, -50 -20))")
    path = tmp / "g.sqlite"
    with GraspDatabase(path) as db:
        for kw in _OPTIONAL.values():
            task = Task(mass=0.2, gravity="down") if "refine" not in kw else None
            params = pg.PlanParams(top=3, task=task, **kw)
            db.build([pg.load(part, source_units="mm")], params, workers=1, progress=False)
    return path


@pytest.mark.parametrize("fmt", ["csv", "json", "parquet"])
def test_every_optional_answer_is_exported_and_read_back(optional_db, fmt, tmp_path):
    """PFC, regions, the jaw's region, the task and the hand's pose: each format, read back."""
    pa = pytest.importorskip("pyarrow", reason="parquet export needs pyarrow")
    pd = pytest.importorskip("pandas", reason="the export is read back with pandas")
    out = tmp_path / f"g.{fmt}"
    with GraspDatabase(optional_db, readonly=True) as db:
        assert db.export(out) == 9
        rows = db.rows()
    same = json.dumps(read_export(out), sort_keys=True) == json.dumps(rows, sort_keys=True)
    assert same  # exact, NaN (a fingertip task's) included
    assert all(r["pfc"] is not None and r["tolerance"] is not None for r in rows)
    assert sum(r["regions"] is not None for r in rows) == 6
    assert sum(r["jaw_region"] is not None for r in rows) == 3
    assert sum(r["required_force_n"] is not None for r in rows) == 6
    if fmt == "parquet":
        import pyarrow.parquet as pq

        table = pq.read_table(out)
        assert pa.types.is_struct(table.schema.field("jaw_region").type)
        assert table.schema.field("pfc").type == pa.float64()
        frame = pd.read_parquet(out)
        jaw = frame[frame["jaw_x"].notna()]
        assert len(jaw) == 3 and jaw["jaw_opening"].dtype == "float64"
        assert jaw["jaw_x"].tolist() == [r["jaw"]["center"][0] for r in rows if r["jaw"]]
    elif fmt == "csv":
        frame = pd.read_csv(out)
        assert frame["pfc"].tolist() == [r["pfc"] for r in rows]
        assert frame["jaw_opening"].notna().sum() == 3
    else:
        frame = pd.DataFrame(json.loads(out.read_text())["grasps"])
        assert frame["pfc"].tolist() == [r["pfc"] for r in rows]


def test_a_bug_is_not_called_damage(reference, monkeypatch):
    """A TypeError inside an export is raised as itself; only SQLite's reports are damage."""
    from planargrasp.database import _export

    def broken(*args):
        raise TypeError("a bug")

    monkeypatch.setattr(_export, "write", broken)
    with GraspDatabase(reference[0], readonly=True) as db, pytest.raises(TypeError, match="a bug"):
        db.export("x.csv")


@pytest.mark.parametrize("fmt", ["moveit", "poses", "poses-csv", "graspnet"])
def test_pose_exports_of_a_database_with_every_hand_and_answer(optional_db, fmt, tmp_path,
                                                                 capsys):  # fmt: skip
    """``db export --export`` writes one pose file per stored plan, whatever it carries."""
    out = tmp_path / "poses"
    argv = ["db", "export", optional_db, "--export", fmt, out, *_POSE]
    rc = run_cli(argv)
    got = capsys.readouterr()
    if fmt == "graspnet":  # a jaw-only format: refused, naming the plan, before writing
        assert rc == 1 and "parallel-jaw format" in got.err and not out.exists()
        return
    assert rc == 0, got.err
    assert got.out == f"wrote 3 file(s) to {out}\n" and len(list(out.iterdir())) == 3


def test_db_top_messages_read_as_options_and_point_to_db_parts(tmp_path, capsys):
    """No Python dict nor float noise; an unknown part points to `db parts`; a sheet's file
    given without --part says how to pick one of its parts."""
    sheet = tmp_path / "sheet.wkt"
    sheet.write_text("MULTIPOLYGON (((0 0, 10 0, 10 10, 0 10, 0 0)), "
                     "((20 0, 26 0, 26 6, 20 6, 20 0)))")  # fmt: skip
    part = tmp_path / "rect.wkt"
    part.write_text(_RECT)
    db = tmp_path / "g.sqlite"
    for argv in ([sheet, "--fingers", 2, "--count", 8], [part, *_HANDS["jaw"]]):
        assert run_cli(["db", "build", db, *argv, "--top", 2, "--workers", 1, "--no-progress"]) == 0
    capsys.readouterr()
    assert run_cli(["db", "top", db, "--shape", "nothere"]) == 1
    assert capsys.readouterr().err.endswith(
        "no part 'nothere' (see `planargrasp db parts` for the stored parts)\n")  # fmt: skip
    assert run_cli(["db", "top", db, "--shape", sheet, "--fingers", 2]) == 1
    err = capsys.readouterr().err
    assert "is a sheet of parts, stored one by one (sheet#0, sheet#1); give --part K" in err
    assert run_cli(["db", "top", db, "--shape", sheet, "--part", 1, "--fingers", 2]) == 1
    err = capsys.readouterr().err  # the two stored sets, told apart by their options
    assert (
        "match fingers=2: count=8 gripper=none; count=64 gripper=(parallel jaw opening up "
        "to 80, knife-edge pads)"
    ) in err
    assert run_cli(["db", "top", db, "--shape", "rect", "--friction-angle", 20]) == 1
    err = capsys.readouterr().err
    assert "mu=0.36397 " in err and "gripper=(parallel jaw opening up to 80, knife-edge" in err
    assert "{" not in err and "'" not in err


def test_db_build_skips_text_drawn_as_outlines(tmp_path, capsys):
    """A sheet's label (glyphs side by side, small next to the part) is not stored as parts."""
    import shapely

    word = [shapely.box(10 + 5 * i, 70, 13 + 5 * i, 74 + 2 * (i % 2)) for i in range(5)]
    sheet = tmp_path / "sheet.wkt"
    sheet.write_text(shapely.MultiPolygon([shapely.box(0, 0, 100, 60), *word]).wkt)
    db = tmp_path / "g.sqlite"
    argv = ["db", "build", db, sheet, "--source-units", "mm", "--fingers", 2, "--count", 12,
            "--workers", 1, "--no-progress"]  # fmt: skip
    assert run_cli(argv) == 0
    err = capsys.readouterr().err
    assert "skipped 5 of its 6 parts (#1, #2, #3, #4, #5): they look like text" in err
    with GraspDatabase(db, readonly=True) as g:
        assert [p["name"] for p in g.parts()] == ["sheet#0"]
        assert g.parts()[0]["area"] == pytest.approx(6000)
    # asked for by index, a glyph is stored
    assert run_cli([*argv, "--part", 1]) == 0
    with GraspDatabase(db, readonly=True) as g:
        assert len(g.parts()) == 2
