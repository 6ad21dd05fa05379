"""Sharded builds (planargrasp.database._shards): Parquet shards, the manifest, merge, reading.

Every answer of a sharded build, merged or read from its folder, is compared with a plain
SQLite build of the same inputs (itself checked against ``planargrasp.plan`` in
tests/test_database.py, and here once more).
"""

import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from helpers import SHAPES, run_cli

from planargrasp import plan
from planargrasp.database import DatabaseError, GraspDatabase, _shards
from planargrasp.errors import InputError, PlanarGraspWarning

pytest.importorskip("pyarrow", reason="shards are Parquet files (the parquet extra)")

COUNT = 16
GRID = {"fingers": (2, 3), "mu": (0.3, 0.6)}
SHAPE_FILES = sorted(SHAPES.glob("*.wkt"))  # six bundled parts
TASKS = len(SHAPE_FILES) * 4


def comparable(db):
    """Every stored grasp row, and every stored plan's record less its timing."""
    plans = []
    for part, psid, params in db.results():
        record = db.stored(part, psid).to_json()
        record["stats"].pop("seconds")
        plans.append((part["key"], params.identity(), record))
    plans.sort(key=lambda r: r[:2])
    return db.rows(), plans


def failures(db):
    info = db.stats()
    return (
        sorted((f["source"], f["error"]) for f in info["load_failures"]),
        sorted((f["key"], f["fingers"], f["mu"], f["error"]) for f in info["plan_failures"]),
    )


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """A plain serial build of the bundled WKT parts over GRID."""
    path = tmp_path_factory.mktemp("ref") / "ref.sqlite"
    with GraspDatabase(path) as db:
        summary = db.build(SHAPE_FILES, workers=1, count=COUNT, progress=False, **GRID)
        assert summary.computed == TASKS and summary.failures == 0
        yield path, comparable(db)


def _build(db, folder, sources=SHAPE_FILES, **kw):
    kw = {"workers": 1, "count": COUNT, "progress": False, "shard_size": 3, **GRID, **kw}
    with GraspDatabase(db) as g:
        return g.build(sources, shards=folder, **kw)


def _manifest(folder):
    return json.loads((folder / "manifest.json").read_text())


def _results(db):
    with GraspDatabase(db, readonly=True) as g:
        return g._con.execute("SELECT count(*) FROM results").fetchone()[0]


# -- a sharded build, merged or read as it is, gives the plain build's answers -------------


def test_sharded_build_then_merge_equals_a_plain_build(reference, tmp_path):
    db, folder = tmp_path / "index.sqlite", tmp_path / "shards"
    s = _build(db, folder)
    assert (s.computed, s.skipped, s.failures, s.shards) == (TASKS, 0, 0, TASKS // 3)
    assert "shards written 8" in str(s)
    # The results are in the shards, not in the index (it has the parts and parameter sets).
    assert _results(db) == 0
    m = _manifest(folder)
    assert m["planargrasp"] and len(m["paramsets"]) == 4 and m["parts"]["rows"] == 6
    assert sum(e["rows"] for e in m["shards"].values()) == TASKS
    listed = {f"{n}.parquet" for n in m["shards"]} | {f"{m['parts']['name']}.parquet"}
    assert {p.name for p in folder.glob("*.parquet")} == listed
    with GraspDatabase(folder, readonly=True) as read:  # the folder read as it is
        direct = comparable(read)
        assert direct == reference[1]
        # and independently of any database: the same record as planargrasp.plan
        for path in SHAPE_FILES[:2]:
            got = read.top(path.stem, fingers=3, mu=0.6, count=COUNT).to_json()
            want = plan(path, fingers=3, mu=0.6, count=COUNT).to_json()
            got["stats"].pop("seconds"), want["stats"].pop("seconds")
            assert got == want
    with GraspDatabase(db) as g:
        assert g.merge(folder) == {"shards": 8, "parts": 6, "paramsets": 4, "results": TASKS,
                                   "already": 0}  # fmt: skip
        assert comparable(g) == reference[1]
        again = g.merge(folder)  # idempotent
        assert (again["results"], again["already"]) == (0, TASKS)
        assert comparable(g) == reference[1] and g.integrity_check() == "ok"
    with GraspDatabase(tmp_path / "fresh.sqlite") as fresh:  # any database, by content keys
        fresh.merge(folder)
        assert comparable(fresh) == reference[1]
    # The same command again plans nothing; the folder is unchanged.
    resumed = _build(db, folder)
    assert (resumed.computed, resumed.skipped, resumed.shards) == (0, TASKS, 0)
    assert _manifest(folder)["shards"] == m["shards"]


def test_cli_sharded_build_merge_and_queries_read_either(reference, tmp_path, capsys):
    db, folder, plain = tmp_path / "i.sqlite", tmp_path / "S", tmp_path / "plain.sqlite"
    grid = ["--fingers", "2", "3", "--mu", "0.3", "0.6", "--count", COUNT, "--no-progress"]
    # A process pool: its workers write the shards.
    assert run_cli(["db", "build", db, *SHAPE_FILES, *grid, "--shards", folder,
                    "--shard-size", 5, "--workers", 2]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert f"results {TASKS} new + 0 already stored" in out and "shards written 5" in out
    assert f"planargrasp db merge {db} {folder}" in out
    writers = {e["writer"] for e in _manifest(folder)["shards"].values()}
    assert f"{socket.gethostname()}:{os.getpid()}" not in writers
    assert run_cli(["db", "build", plain, *SHAPE_FILES, *grid, "--workers", 1]) == 0
    capsys.readouterr()

    def answers(source):
        said = []
        for argv in (["top", source, "--shape", "star", "--fingers", 3, "--mu", 0.6],
                     ["top", source, "--shape", "l-shape", "--fingers", 2, "--mu", 0.3, "--json"],
                     ["parts", source], ["export", source, "--format", "json"],
                     ["export", source, "--format", "csv", "--fingers", 3]):  # fmt: skip
            assert run_cli(["db", *argv]) == 0
            said.append(capsys.readouterr().out)
        said[1] = json.loads(said[1])
        said[1]["stats"].pop("seconds")
        return said

    from_folder = answers(folder)
    assert run_cli(["db", "merge", db, folder]) == 0
    assert f"{TASKS} result(s) new, 0 already held" in capsys.readouterr().out
    assert answers(db) == from_folder == answers(plain)
    assert run_cli(["db", "stats", folder]) == 0
    assert f"{TASKS} result(s)" in capsys.readouterr().out
    # An option that does not apply is refused by name.
    assert run_cli(["db", "build", db, *SHAPE_FILES, *grid, "--shard-size", 2]) == 1
    assert "--shard-size: applies to --shards" in capsys.readouterr().err


def test_adding_parts_and_parameter_sets_plans_only_what_is_missing(reference, tmp_path):
    db, folder = tmp_path / "i.sqlite", tmp_path / "S"
    first = _build(db, folder, SHAPE_FILES[:4], fingers=2)
    assert first.computed == 8
    more = _build(db, folder)
    assert (more.computed, more.skipped) == (TASKS - 8, 8)
    assert len(_manifest(folder)["paramsets"]) == 4
    with GraspDatabase(folder, readonly=True) as read:
        assert comparable(read) == reference[1]
    # Results merged into the index are not planned again into the folder either.
    with GraspDatabase(db) as g:
        g.merge(folder)
    other = tmp_path / "S2"
    assert (_build(db, other).computed, _manifest(other)["shards"]) == (0, {})


def test_failures_are_rows_and_merge_as_a_plain_build_records_them(tmp_path):
    bad = tmp_path / "bowtie.wkt"
    bad.write_text("POLYGON((0 0, 1 1, 1 0, 0 1, 0 0))")
    saw = tmp_path / "saw.wkt"  # loads, but every edge is within the corner clearance
    saw.write_text("POLYGON((0 0, 0.5 0, 0.5 0.5, 0 0.5, 0 0))")
    sources = [SHAPE_FILES[0], bad, tmp_path / "missing.wkt", saw, SHAPE_FILES[1]]
    kw = {"workers": 1, "fingers": 3, "mu": 0.5, "count": COUNT, "corner_clearance": 0.3,
          "progress": False}  # fmt: skip
    with GraspDatabase(tmp_path / "plain.sqlite") as plain:
        want = plain.build(sources, **kw)
        expected = failures(plain), comparable(plain)
    s = _build(tmp_path / "i.sqlite", tmp_path / "S", sources, **kw)
    assert (s.computed, s.load_failures, s.plan_failures) == (want.computed, 2, 1)
    assert sum(e["failed"] for e in _manifest(tmp_path / "S")["shards"].values()) == 1
    with GraspDatabase(tmp_path / "S", readonly=True) as read:
        assert (failures(read), comparable(read)) == expected
    with GraspDatabase(tmp_path / "i.sqlite") as g:
        g.merge(tmp_path / "S")
        assert (failures(g), comparable(g)) == expected
    # Failures are not planned again unless asked.
    again = _build(tmp_path / "i.sqlite", tmp_path / "S", sources, **kw)
    assert (again.computed, again.plan_failures) == (0, 1)


def test_a_task_that_kills_its_worker_is_a_failed_row_and_its_shard_mates_go_on(
    reference, tmp_path, monkeypatch
):
    """A shard whose worker died runs again one task per shard; the killer fails alone."""
    from planargrasp.database._build import WorkerDied

    real = _shards.shard_task
    victim = SHAPE_FILES[2].stem

    def dying(job):  # what the pool returns when the process running the job dies
        if any(t["name"] == victim for t in job["tasks"]):
            return WorkerDied("the worker process died (a segmentation fault)")
        return real(job)

    monkeypatch.setattr(_shards, "shard_task", dying)
    s = _build(tmp_path / "i.sqlite", tmp_path / "S")
    assert (s.computed, s.plan_failures, s.lost) == (TASKS, 4, 0)
    with GraspDatabase(tmp_path / "S", readonly=True) as read:
        fails = read.stats()["plan_failures"]
        assert {(f["part"], f["error"]) for f in fails} == {(victim, "WorkerDied")}
        rows, plans = comparable(read)
    key = next(p for p in reference[1][1] if p[2]["shape"]["name"] == victim)[0]
    assert rows == [r for r in reference[1][0] if r["part"] != victim]
    assert plans == [p for p in reference[1][1] if p[0] != key]


# -- kill -9, damaged shards, identity --------------------------------------------------------

SLOW_CLI = textwrap.dedent(
    """
    import sys, time
    from planargrasp import planner
    from planargrasp.cli import main

    real = planner.plan
    def slow(*args, **kwargs):  # make the build last long enough to be killed mid-way
        time.sleep(float(sys.argv[1]))
        return real(*args, **kwargs)
    planner.plan = slow
    sys.exit(main(sys.argv[2:]))
    """
)


@pytest.mark.skipif(os.name != "posix", reason="uses a POSIX signal")
def test_kill_9_during_a_sharded_build_then_the_same_command(reference, tmp_path, capsys):
    db, folder = tmp_path / "i.sqlite", tmp_path / "S"
    argv = ["db", "build", db, *SHAPE_FILES, "--fingers", 2, 3, "--mu", 0.3, 0.6,
            "--count", COUNT, "--shards", folder, "--shard-size", 2, "--workers", 1,
            "--no-progress"]  # fmt: skip
    script = tmp_path / "slow_cli.py"
    script.write_text(SLOW_CLI)
    for delay in (0.1, 0.4, 1.0):  # longer if the build finished before the kill
        proc = subprocess.Popen([sys.executable, str(script), str(delay), *map(str, argv)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                start_new_session=True)  # fmt: skip
        deadline = time.monotonic() + 60
        while proc.poll() is None and time.monotonic() < deadline:
            if (folder / "manifest.json").exists() and len(_manifest(folder)["shards"]) >= 2:
                break
            time.sleep(0.01)
        os.killpg(proc.pid, signal.SIGKILL)  # the driver and any process it started
        proc.communicate()
        if proc.returncode == -signal.SIGKILL:
            break
    assert proc.returncode == -signal.SIGKILL, "the build finished before every kill"
    landed = sum(e["rows"] for e in _manifest(folder)["shards"].values())
    assert 4 <= landed < TASKS
    # A shard a killed worker wrote but the manifest never listed is not a result.
    orphan = folder / "shard-0123456789abcdef.parquet"
    orphan.write_bytes(b"half a shard")
    assert run_cli(argv) == 0  # the same command
    out = capsys.readouterr().out
    assert f"results {TASKS - landed} new + {landed} already stored" in out
    assert not orphan.exists() and not list(folder.glob(".*.tmp"))
    assert run_cli(["db", "merge", db, folder]) == 0
    with GraspDatabase(db, readonly=True) as g:
        assert g.integrity_check() == "ok"
        assert comparable(g) == reference[1]


@pytest.mark.parametrize("damage", ["truncate", "flip", "delete"])
def test_a_damaged_shard_is_never_merged_and_is_planned_again(damage, reference, tmp_path):
    db, folder = tmp_path / "i.sqlite", tmp_path / "S"
    _build(db, folder)
    name, entry = next(iter(_manifest(folder)["shards"].items()))
    shard = folder / f"{name}.parquet"
    data = shard.read_bytes()
    if damage == "truncate":
        shard.write_bytes(data[: len(data) // 2])
    elif damage == "flip":
        middle = len(data) // 2
        shard.write_bytes(data[:middle] + bytes([data[middle] ^ 1]) + data[middle + 1 :])
    else:
        shard.unlink()
    target = tmp_path / "merged.sqlite"
    with GraspDatabase(target) as g:
        with pytest.raises(DatabaseError, match=f"{name}.parquet: missing or damaged"):
            g.merge(folder)
    assert _results(target) == 0  # nothing at all was merged
    with pytest.raises(DatabaseError, match="missing or damaged"):
        GraspDatabase(folder, readonly=True)
    with pytest.warns(PlanarGraspWarning, match=f"1 shard.*{name}.*planned again"):
        redo = _build(db, folder)
    assert (redo.computed, redo.skipped) == (entry["rows"], TASKS - entry["rows"])
    assert name not in _manifest(folder)["shards"] and not shard.exists()
    with GraspDatabase(target) as g:
        g.merge(folder)
        assert comparable(g) == reference[1]


def test_merge_and_build_refuse_another_identity(tmp_path):
    db, folder = tmp_path / "i.sqlite", tmp_path / "S"
    _build(db, folder, SHAPE_FILES[:1], fingers=2, mu=0.5)
    good = (folder / "manifest.json").read_text()

    def edited(change):
        m = json.loads(good)
        change(m)
        (folder / "manifest.json").write_text(json.dumps(m))

    # A parameter set whose params are not its key's.
    edited(lambda m: m["paramsets"][0]["params"].update(count=COUNT + 1))
    with GraspDatabase(tmp_path / "a.sqlite") as g:
        with pytest.raises(DatabaseError, match="is not the identity of its params"):
            g.merge(folder)
    # The same key with other conventions than the database holds.
    edited(lambda m: m["conventions"].update(normals="pointing out"))
    with GraspDatabase(db) as g:
        with pytest.raises(DatabaseError, match="other params or conventions"):
            g.merge(folder)
    # Another planargrasp's folder: a build refuses to add to it.
    edited(lambda m: m.update(planargrasp="0.0.1"))
    with pytest.raises(DatabaseError, match="shards of planargrasp 0.0.1"):
        _build(db, folder, SHAPE_FILES[:1], fingers=2, mu=0.5)
    edited(lambda m: m.update(version=99))
    with pytest.raises(DatabaseError, match="shard format 99"):
        GraspDatabase(folder, readonly=True)
    (folder / "manifest.json").write_text(good)
    with GraspDatabase(tmp_path / "a.sqlite") as g:
        with pytest.raises(DatabaseError, match="not a shard folder"):
            g.merge(tmp_path)
    with pytest.raises(DatabaseError, match="opened read-only, or merged"):
        GraspDatabase(folder)
    with GraspDatabase(db) as g:
        with pytest.raises(InputError, match="shard_size: applies to shards"):
            g.build(SHAPE_FILES[:1], shard_size=2)
    # One build per folder at a time.
    with _shards.ShardFolder(folder, 2):
        with pytest.raises(DatabaseError, match="another build is writing"):
            _build(db, folder, SHAPE_FILES[:1], fingers=2, mu=0.5)


# -- a Dask cluster of real processes ---------------------------------------------------------


def _dask(*args):
    exe = Path(sys.executable).parent / "dask"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "dask"]


def test_dask_scheduler_and_two_worker_processes_write_the_shards(reference, tmp_path, capsys):
    """``dask scheduler`` and two ``dask worker`` processes on localhost, started here."""
    pytest.importorskip("distributed", reason="needs Dask distributed (the dist extra)")
    from distributed import Client

    t_start = time.perf_counter()
    sched_file = tmp_path / "scheduler.json"
    common = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL,
              "start_new_session": True, "cwd": tmp_path}  # fmt: skip
    procs = [subprocess.Popen([*_dask(), "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--dashboard-address", "127.0.0.1:0", "--scheduler-file",
                               str(sched_file)], **common)]  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            assert procs[0].poll() is None, "dask scheduler exited"
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        for k in range(2):
            procs.append(subprocess.Popen(
                [*_dask(), "worker", address, "--nthreads", "1", "--nworkers", "1",
                 "--no-dashboard", "--local-directory", str(tmp_path / f"w{k}"),
                 "--name", f"w{k}"], **common))  # fmt: skip
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
            pids = set(client.run(os.getpid).values())
        db, folder = tmp_path / "i.sqlite", tmp_path / "S"
        t0 = time.perf_counter()
        assert run_cli(["db", "build", db, *SHAPE_FILES, "--fingers", 2, 3, "--mu", 0.3, 0.6,
                        "--count", COUNT, "--shards", folder, "--shard-size", 3,
                        "--scheduler", address, "--no-progress"]) == 0  # fmt: skip
        said = capsys.readouterr().out
        with capsys.disabled():
            print(f"\nsharded build on the cluster: {time.perf_counter() - t0:.2f} s, "
                  f"cluster start {t0 - t_start:.2f} s")  # fmt: skip
        assert f"results {TASKS} new" in said
        writers = {int(e["writer"].rsplit(":", 1)[1])
                   for e in _manifest(folder)["shards"].values()}  # fmt: skip
        assert writers <= pids and os.getpid() not in writers  # the workers wrote them
        assert run_cli(["db", "merge", db, folder]) == 0
        with GraspDatabase(db, readonly=True) as g:
            assert comparable(g) == reference[1]
    finally:
        for p in reversed(procs):
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        for p in reversed(procs):
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
