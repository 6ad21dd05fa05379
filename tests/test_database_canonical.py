"""Plan each distinct part once (canonical forms, aliases) and the compact grasp store."""

import json
import shutil
import sqlite3

import numpy as np
import pytest
import shapely
from helpers import ROOT, SHAPES, run_cli
from shapely.geometry import Polygon

import planargrasp as pg
from planargrasp.database import GraspDatabase, _alias, _canonical, _packed
from planargrasp.errors import InputError

V05 = ROOT / "tests" / "data" / "v0.5-schema2"

L_SHAPE = [(0, 0), (10, 0), (10, 4), (3, 4), (3, 10), (0, 10)]


def moved(points, deg, shift=(0.0, 0.0), mirror=False):
    """The points turned by ``deg`` about the origin (mirrored in x first), then shifted."""
    p = np.array(points, dtype=float)
    if mirror:
        p[:, 0] *= -1
    a = np.radians(deg)
    r = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return (p @ r.T + shift).tolist()


def _oriented(geometry):
    return shapely.orient_polygons(geometry)


def _copy(geometry, deg, shift, mirror=False):
    def move(xy):
        return np.asarray(moved(xy, deg, shift, mirror))

    return _oriented(shapely.transform(geometry, move))


def _notched(offsets):
    """A 14 x 14 square with two 0.5 x 0.5 notches per edge at ``offsets`` from the edge's
    middle, the same on every edge (4-fold symmetric: isotropic inertia)."""
    square = shapely.box(-7, -7, 7, 7)
    cuts = [shapely.box(u - 0.25, 6.5, u + 0.25, 7) for u in offsets]
    notch = shapely.union_all(cuts)
    for k in range(4):
        square = square.difference(shapely.affinity.rotate(notch, 90 * k, origin=(0, 0)))
    return _oriented(square)


SHAPES_TO_COPY = {
    "l-shape": Polygon(L_SHAPE),
    "square": shapely.box(0, 0, 4, 4),
    "hexagon": Polygon([(np.cos(t), np.sin(t)) for t in np.arange(6) * np.pi / 3]),
    "disc": shapely.Point(0, 0).buffer(5, 16),
    "triangle": Polygon([(0, 0), (1, 0), (0.3, 0.8)]),
    "plate": Polygon([(0, 0), (10, 0), (10, 6), (0, 6)], [[(2, 2), (2, 4), (4, 4), (4, 2)]]),
}


@pytest.mark.parametrize("name", sorted(SHAPES_TO_COPY))
@pytest.mark.parametrize("mirror", [False, True])
def test_moved_and_turned_copies_are_equal_with_their_transform(name, mirror):
    geometry = _oriented(SHAPES_TO_COPY[name])
    stored = _canonical.canonical(geometry, mirror=mirror)
    for deg in (0.0, 17.0, 90.0, 123.456, 180.0, 301.0):
        for flip in (False, True):
            copy = _copy(geometry, deg, (250.0, -31.5), flip)
            found = _canonical.match(_canonical.canonical(copy, mirror=mirror), stored,
                                     mirror=mirror)  # fmt: skip
            chiral = name in ("l-shape", "triangle")  # no mirror symmetry of its own
            if flip and chiral and not mirror:
                assert found is None, (deg, flip)
                continue
            assert found is not None, (deg, flip)
            a, t = found
            assert np.allclose(a.T @ a, np.eye(2), atol=1e-12)
            assert (np.linalg.det(a) < 0) == (flip and chiral)
            # the transform maps the stored outline onto the copy
            mapped = shapely.transform(geometry, lambda xy, a=a, t=t: xy @ a.T + t)
            assert shapely.hausdorff_distance(mapped, copy) < 1e-9 * stored.radius


def test_parts_sharing_area_perimeter_and_inertia_are_not_merged():
    # Two notches per edge at offsets (3, 4) and (0, 5) from the edge's middle: 3^2 + 4^2 =
    # 0^2 + 5^2, so the same area, perimeter and (isotropic) second moments.
    a, b = _notched((3.0, 4.0)), _notched((0.0, 5.0))
    fa, fb = _canonical.canonical(a), _canonical.canonical(b)
    assert fa.bucket == fb.bucket
    assert np.allclose(fa.invariants, fb.invariants, rtol=1e-12)
    assert a.symmetric_difference(b).area > 0.5  # different shapes
    for mirror in (False, True):
        assert _canonical.match(fb, fa, mirror=mirror) is None
        assert _canonical.match(_canonical.canonical(_copy(a, 33.0, (5, 5))), fa,
                                mirror=mirror) is not None  # fmt: skip


def test_principal_axes_agree_with_lapack():
    rng = np.random.default_rng(3)
    cases = [rng.normal(size=3) for _ in range(300)] + [
        np.array(v, dtype=float) for v in ((1, 1, 0), (2, 1, 0), (1, 2, 0), (1, 1, 1e-12),
                                           (5, 5, -3), (0, 0, 0), (1e-300, 2e-300, 0))
    ]  # fmt: skip
    for xx, yy, xy in cases:
        lam, axis = _canonical._principal({"xx": xx, "yy": yy, "xy": xy})
        mat = np.array([[xx, xy], [xy, yy]])
        ref = np.linalg.eigvalsh(mat)
        scale = max(abs(ref).max(), 1e-300)
        assert np.allclose(lam, ref, rtol=0, atol=1e-12 * scale)
        assert abs(np.hypot(*axis) - 1) < 1e-12
        # an eigenvector of the largest moment: M a = lambda_max a
        assert np.allclose(mat @ axis, lam[1] * axis, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("name", sorted(SHAPES_TO_COPY))
def test_third_moments_in_a_frame_equal_the_integrals_of_the_turned_outline(name):
    geometry = _oriented(SHAPES_TO_COPY[name])
    form = _canonical.canonical(geometry)
    for deg, mirror in ((0.0, False), (33.0, False), (250.0, False), (71.0, True)):
        a = np.radians(deg)
        frame = np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
        if mirror:
            frame = np.diag([1.0, -1.0]) @ frame
        # direct: Green's theorem on the outline's edges mapped into the frame
        e0, e1 = form.edges[0] @ frame.T, form.edges[1] @ frame.T
        (x, y), (x1, y1) = e0.T, e1.T
        cr = x * y1 - x1 * y
        direct = ((cr * (x + x1) * (x * x + x1 * x1)).sum() / 20,
                  (cr * (y + y1) * (y * y + y1 * y1)).sum() / 20)  # fmt: skip
        got = _canonical._third(form.moments, frame)
        scale = abs(form.moments["a"]) * form.radius**3
        assert np.allclose(got, direct, rtol=0, atol=1e-12 * scale), (deg, mirror)


def test_the_closed_form_fit_is_the_least_squares_rotation():
    rng = np.random.default_rng(11)
    fitted = 0
    for _ in range(50):
        q = rng.normal(size=(12, 2))
        a = rng.uniform(-0.02, 0.02)  # match() fits after the coarse turn: a small one left
        r = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        p = q @ r.T + rng.normal(scale=1e-3, size=q.shape)
        near, got = _canonical._fit(p, q)
        if got is None:  # not one to one: no rotation
            assert len(set(near.tolist())) < len(q)
            continue
        u, _, vt = np.linalg.svd(p[near].T @ q)  # Kabsch
        if np.linalg.det(u @ vt) < 0:
            u[:, -1] *= -1
        assert np.allclose(got, u @ vt, atol=1e-12)
        fitted += 1
    assert fitted >= 40


def _match_by_shapely(monkeypatch, new, stored, mirror):
    """``match`` deciding every pair by shapely's Hausdorff distance alone (no vertex bound)."""
    with monkeypatch.context() as mp:
        mp.setattr(_canonical, "_vertex_bound", lambda *a: np.inf)
        return _canonical.match(new, stored, mirror=mirror)


@pytest.mark.parametrize("name", sorted(SHAPES_TO_COPY))
def test_the_vertex_bound_is_an_upper_bound_and_decides_as_the_outlines_do(name, monkeypatch):
    # Copies with every vertex moved by noise from far below to far above the tolerance: the
    # quick vertex bound accepts only what the outline comparison accepts, and it is never
    # below the distance of the outlines densely sampled.
    geometry = _oriented(SHAPES_TO_COPY[name])
    stored = _canonical.canonical(geometry, mirror=True)
    rng = np.random.default_rng(7)
    limit = _canonical.TOLERANCE * stored.radius
    decided = set()
    for noise in (0.0, 0.05, 0.3, 0.6, 0.9, 1.5, 3.0, 30.0):
        for trial in range(6):
            phase = rng.uniform(0, 100, 2)

            def jitter(xy, noise=noise, phase=phase):  # a function of the point: rings stay closed
                a = np.sin(xy @ [12.9898, 78.233] + phase[0]) * 43758.5453
                b = np.sin(xy @ [39.3468, 11.135] + phase[1]) * 24634.6345
                return xy + np.stack([a % 2 - 1, b % 2 - 1], axis=1) * noise * limit

            copy = _copy(shapely.transform(geometry, jitter), 77.0 * trial, (40.0, -3.0),
                         trial % 2 == 1)  # fmt: skip
            new = _canonical.canonical(copy, mirror=True)
            fast = _canonical.match(new, stored, mirror=True)
            slow = _match_by_shapely(monkeypatch, new, stored, True)
            assert (fast is None) == (slow is None), (noise, trial)
            decided.add(fast is None)
            if fast is None:
                continue
            a, t = fast
            q = _canonical._centred_vertices(stored)
            p = _canonical._centred_vertices(new)
            near, _ = _canonical._fit(p, q @ a.T)
            bound = _canonical._vertex_bound(new, stored, near, q @ a.T, p)
            mapped = shapely.transform(geometry, lambda xy, a=a, t=t: xy @ a.T + t)
            dense = shapely.hausdorff_distance(mapped.boundary, copy.boundary, densify=0.01)
            assert dense <= bound * (1 + 1e-9) + 1e-12 * stored.radius
    assert decided == {True, False}  # both outcomes were met


def test_the_vertex_bound_refuses_a_correspondence_that_breaks_an_edge():
    square = _canonical.canonical(_oriented(shapely.box(0, 0, 4, 4)))
    p = _canonical._centred_vertices(square)
    swapped = np.array([0, 2, 1, 3])  # vertices 1 and 2 exchanged: edge (0, 1) -> (0, 2)
    assert _canonical._vertex_bound(square, square, swapped, p[swapped], p) == np.inf
    same = np.arange(4)
    assert _canonical._vertex_bound(square, square, same, p, p) == 0.0


def test_a_part_and_its_mirror_are_merged_only_with_mirror_equal():
    part = pg.load(L_SHAPE, name="L")
    mirror = pg.load(moved(L_SHAPE, 0, mirror=True), name="L-mirror")
    for equal, planned in ((False, 2), (True, 1)):
        with GraspDatabase(":memory:") as db:
            s = db.build([part, mirror], fingers=2, count=12, workers=1, progress=False,
                         mirror_equal=equal)  # fmt: skip
        assert (s.distinct, s.planned_parts, s.aliases) == (2, planned, 2 - planned)
        assert f"planned {planned} of 2 ({2 - planned} aliases)" in str(s)


def _catalogue():
    """An L-shape, two moved and turned copies, a mirrored one, a square and a turned square."""
    return [
        pg.load(L_SHAPE, name="L"),
        pg.load(moved(L_SHAPE, 0, (40, 7)), name="L-moved"),
        pg.load(moved(L_SHAPE, 123.456, (-12.25, 3)), name="L-turned"),
        pg.load(moved(L_SHAPE, 30, (5, 5), mirror=True), name="L-mirror"),
        pg.load([(0, 0), (6, 0), (6, 6), (0, 6)], name="sq"),
        pg.load(moved([(0, 0), (6, 0), (6, 6), (0, 6)], 45, (100, 100)), name="sq-turned"),
    ]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    path = tmp_path_factory.mktemp("canon") / "g.sqlite"
    with GraspDatabase(path) as db:
        summary = db.build(_catalogue(), fingers=(2, 3), mu=(0.0, 0.5), count=16, workers=1,
                           progress=False)  # fmt: skip
    return path, summary


def test_the_summary_says_planned_n_of_m(built):
    _, s = built
    assert (s.parts, s.distinct, s.planned_parts, s.aliases) == (6, 6, 3, 3)
    assert "planned 3 of 6 (3 aliases)" in str(s)
    assert s.computed == 3 * 4  # only the planned parts were planned
    with GraspDatabase(built[0], readonly=True) as db:
        by_name = {p["name"]: p for p in db.parts()}
        assert by_name["L-turned"]["alias_of"] == "L" and by_name["sq-turned"]["alias_of"] == "sq"
        assert by_name["L-mirror"]["alias_of"] is None
        t = by_name["L-turned"]["transform"]
        assert t["mirror"] is False and t["rotation_deg"] == pytest.approx(123.456)
        assert db.stats()["aliases"] == 3
        assert by_name["L-turned"]["grasps"] == by_name["L"]["grasps"] > 0


@pytest.mark.parametrize("fingers", [2, 3])
@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_an_alias_top_is_the_planned_grasps_mapped_with_the_same_verdicts(built, fingers, mu):
    with GraspDatabase(built[0], readonly=True) as db:
        for name, base in (("L-moved", "L"), ("L-turned", "L"), ("sq-turned", "sq")):
            planned = db.top(base, fingers=fingers, mu=mu)
            alias = db.top(name, fingers=fingers, mu=mu)
            t = db.part(name)["transform"]
            a, shift = np.array(t["matrix"]), np.array(t["translation"])
            g, h = planned.grasps, alias.grasps
            assert len(h) == len(g) and np.array_equal(h.indices, g.indices)
            assert np.allclose(h.points, g.points @ a.T + shift, atol=1e-12 * 200)
            assert np.allclose(h.normals, g.normals @ a.T, atol=1e-15 * 4)
            # the exact kernel on the mapped grasps: the planned verdicts, the same margins
            kw = {"center": alias.center, "torque_scale": alias.torque_scale}
            exact = pg.force_closure(h.points, h.normals, mu, **kw)
            assert np.array_equal(exact, g.force_closure) and np.array_equal(exact, h.force_closure)
            assert np.allclose(pg.epsilon(h.points, h.normals, mu, **kw), g.epsilon, atol=1e-12)
            assert np.allclose(h.epsilon, g.epsilon) and np.allclose(h.min_friction, g.min_friction)
            # mapped points lie on the alias's outline, and the contacts are its own
            on = shapely.distance(alias.shape.geometry.boundary, shapely.points(h.points))
            assert on.max(initial=0.0) < 1e-9
            assert len(h) > 0 or mu == 0
            assert np.allclose(alias.contacts.points[h.indices], h.points, atol=0)
            assert np.allclose(alias.center, alias.shape.centroid, atol=1e-12)
            assert alias.torque_scale == pytest.approx(alias.shape.radius, rel=1e-12)
            assert alias.shape.name == name


def test_a_mirrored_alias_keeps_the_verdicts(tmp_path):
    parts = [pg.load(L_SHAPE, name="L"), pg.load(moved(L_SHAPE, 71, (3, 9), mirror=True),
                                               name="M")]  # fmt: skip
    with GraspDatabase(tmp_path / "m.sqlite") as db:
        s = db.build(parts, fingers=3, mu=0.4, count=16, workers=1, progress=False,
                     mirror_equal=True)  # fmt: skip
        assert s.aliases == 1
        g, h = db.top("L").grasps, db.top("M").grasps
        assert db.part("M")["transform"]["mirror"] is True
        kw = {"center": db.top("M").center, "torque_scale": db.top("M").torque_scale}
        assert np.array_equal(pg.force_closure(h.points, h.normals, 0.4, **kw), g.force_closure)
        assert np.allclose(pg.epsilon(h.points, h.normals, 0.4, **kw), g.epsilon, atol=1e-12)
        assert np.allclose(pg.min_friction(h.points, h.normals), g.min_friction, atol=1e-12)


def test_a_changed_verdict_of_a_mapped_grasp_is_decided_again():
    # A marginal grasp whose stored verdict a rounding of its mapped coordinates would flip:
    # the mapping decides it again with the exact kernel and recomputes its margins.
    part = pg.load(L_SHAPE, name="L")
    plan = pg.plan(part, fingers=3, mu=0.5, count=16)
    record = json.loads(json.dumps(plan.to_json()))
    record["grasps"][0]["force_closure"] = False  # as if the mapped grasp were not closed
    record["grasps"][0]["epsilon"] = 0.0
    ident = _alias.transform_record(np.eye(2), np.zeros(2))
    out = _alias.map_record(record, ident, part, plan.params)
    assert out["grasps"][0]["force_closure"] is True
    assert out["grasps"][0]["epsilon"] == pytest.approx(float(plan.grasps.epsilon[0]))
    assert out["grasps"][1:] == record["grasps"][1:] or all(
        a["force_closure"] == b["force_closure"]
        for a, b in zip(out["grasps"][1:], record["grasps"][1:], strict=True)
    )


def test_an_alias_is_planned_itself_for_a_parameter_set_that_does_not_map():
    params = pg.PlanParams(fingers=3, count=12, regions=True)
    assert not _alias.mappable(params) and _alias.mappable(pg.PlanParams())
    parts = [pg.load(L_SHAPE, name="L"), pg.load(moved(L_SHAPE, 40, (1, 2)), name="T")]
    with GraspDatabase(":memory:") as db:
        s = db.build(parts, params, workers=1, progress=False)
        assert s.aliases == 1 and s.computed == 2
        assert db.top("T").to_json()["grasps"] == pg.plan(parts[1], params).to_json()["grasps"]


def test_no_aliases_plans_every_part_and_mirror_equal_needs_aliases(built):
    with GraspDatabase(":memory:") as db:
        s = db.build(_catalogue()[:3], fingers=2, count=12, workers=1, progress=False,
                     aliases=False)  # fmt: skip
        assert (s.planned_parts, s.aliases, s.computed) == (3, 0, 3)
        with pytest.raises(InputError, match="mirror_equal"):
            db.build(_catalogue()[:1], fingers=2, aliases=False, mirror_equal=True)
        with pytest.raises(InputError, match="aliases"):
            db.build(_catalogue()[:1], fingers=2, aliases="yes")


def test_rows_and_exports_have_the_aliases_grasps(built, tmp_path):
    with GraspDatabase(built[0], readonly=True) as db:
        rows = db.rows()
        names = {r["part"] for r in rows}
        assert {"L-moved", "L-turned", "sq-turned"} <= names
        mapped = [r for r in rows if r["part"] == "L-turned" and r["params"]["fingers"] == 3
                  and r["params"]["mu"] == 0.5]  # fmt: skip
        top = db.top("L-turned", fingers=3, mu=0.5)
        assert [r["points"] for r in mapped] == top.grasps.points.tolist()
        assert db.export(tmp_path / "all.json") == len(rows) == sum(p["grasps"] for p in db.parts())


def test_cli_build_says_planned_and_parts_lists_aliases(tmp_path, capsys):
    files = []
    for k, (deg, flip) in enumerate(((0, False), (64, False), (10, True))):
        path = tmp_path / f"p{k}.wkt"
        path.write_text(shapely.to_wkt(Polygon(moved(L_SHAPE, deg, (k, 2 * k), flip))))
        files.append(path)
    db = tmp_path / "g.sqlite"
    argv = ["db", "build", db, *files, "--fingers", 2, "--count", 12, "--workers", 1,
            "--no-progress"]  # fmt: skip
    assert run_cli([*argv, "--mirror-equal"]) == 0
    assert "planned 1 of 3 (2 aliases)" in capsys.readouterr().out
    assert run_cli(["db", "parts", db]) == 0
    out = capsys.readouterr().out
    assert "alias of p0: turned 64 deg)" in out and "mirrored)" in out
    assert run_cli(["db", "top", db, "--shape", "p2"]) == 0
    assert capsys.readouterr().out.strip()


# -- the compact store --------------------------------------------------------------------


def _record(part, **kw):
    return json.loads(json.dumps(pg.plan(part, **kw).to_json()))


@pytest.mark.parametrize(
    "kw",
    [
        {"fingers": 3, "count": 24},
        {"fingers": 2, "count": 24, "mu": 0.0},
        {"fingers": 3, "count": 12, "refine": True},
        {"fingers": 2, "gripper": pg.ParallelJaw(max_opening=80)},
        {"fingers": 3, "count": 12, "gripper": pg.Fingertips(radius=1.0)},
    ],
    ids=["point", "frictionless", "refined", "jaw", "fingertips"],
)
def test_packed_grasps_and_contacts_come_back_bit_for_bit(kw):
    record = _record(pg.load(SHAPES / "plate-with-hole.wkt"), **kw)
    digest, blob = _packed.pack_contacts(record["contacts"])
    assert _packed.unpack_contacts(blob) == record["contacts"]
    assert _packed.pack_contacts(_packed.unpack_contacts(blob))[0] == digest
    mu = record["params"]["mu"]
    data = _packed.pack_grasps(record["grasps"], record["contacts"], mu, {"k": [1]})
    result, grasps = _packed.unpack_grasps(data, record["contacts"], mu)
    assert result == {"k": [1]} and grasps == record["grasps"]


def test_three_finger_grasps_take_at_most_120_bytes_each(tmp_path):
    # The grasp store proper: the packed columns of every result (ids, indices, verdicts,
    # margins; points and normals are the result's float64 contact set at the indices).
    parts = [pg.load(SHAPES / name) for name in ("l-shape.wkt", "plate-with-hole.wkt",
                                                 "star.wkt", "gear.svg")]  # fmt: skip
    with GraspDatabase(tmp_path / "g.sqlite") as db:
        db.build(parts, fingers=3, mu=(0.3, 0.6), count=32, workers=1, progress=False)
        con = sqlite3.connect(tmp_path / "g.sqlite")
        n, data = con.execute("SELECT sum(n_grasps), sum(length(data)) FROM results").fetchone()
        sets = con.execute("SELECT count(*) FROM contact_sets").fetchone()[0]
        con.close()
    assert n >= 60 and data / n <= 120
    assert sets == len(parts)  # one contact set per part, shared by both mu


def test_a_schema_2_database_is_read_without_writing_and_migrated_on_request(tmp_path, capsys):
    fixture = V05 / "schema2.sqlite"
    assert fixture.stat().st_size < 200_000
    want = json.loads((V05 / "top_lshape.json").read_text())
    want["shape"]["loader"] = {}  # a file before 0.6 does not say how its parts were read
    path = tmp_path / "old.sqlite"
    shutil.copy(fixture, path)
    before = path.read_bytes()
    with GraspDatabase(path, readonly=True) as db:
        got = db.top("l-shape", fingers=3, mu=0.5, count=16, top=4).to_json()
        rows, stats = db.rows(), db.stats()
    assert got == want
    assert path.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == [
        "old.sqlite"]  # fmt: skip
    assert run_cli(["db", "stats", path]) == 0 and path.read_bytes() == before
    capsys.readouterr()
    assert run_cli(["db", "migrate", path]) == 0
    assert "migrated from schema 2 to schema 3" in capsys.readouterr().out
    con = sqlite3.connect(path)
    assert con.execute("PRAGMA user_version").fetchone()[0] == 3
    con.close()
    with GraspDatabase(path, readonly=True) as db:
        assert db.top("l-shape", fingers=3, mu=0.5, count=16, top=4).to_json() == want
        assert db.rows() == rows
        assert db.stats()["grasps"] == stats["grasps"] == 24
    assert run_cli(["db", "migrate", path]) == 0
    assert "schema 3 already" in capsys.readouterr().out


# -- db diff ------------------------------------------------------------------------------


def test_diff_lists_the_results_whose_top_grasps_differ(tmp_path, capsys):
    square = pg.load([(0, 0), (6, 0), (6, 6), (0, 6)], name="sq")
    ell = pg.load(L_SHAPE, name="L")
    a, b = tmp_path / "a.sqlite", tmp_path / "b.sqlite"
    with GraspDatabase(a) as da:
        da.build([square, ell], fingers=(2, 3), mu=0.5, count=12, workers=1, progress=False)
    with GraspDatabase(b) as db:
        db.build([square, ell], fingers=(2, 3), mu=0.5, count=12, workers=1, progress=False)
    with GraspDatabase(a, readonly=True) as da, GraspDatabase(b, readonly=True) as db:
        assert da.diff(db) == []
    assert run_cli(["db", "diff", a, b]) == 0
    assert "0 result(s) differ" in capsys.readouterr().out
    # B's L-shape result of 3 fingers changed (its best grasp's margin), and B has one more set
    con = sqlite3.connect(b)
    (pid,) = con.execute("SELECT part_id FROM parts WHERE name = 'L'").fetchone()
    (psid,) = con.execute("SELECT paramset_id FROM paramsets WHERE fingers = 3").fetchone()
    cid, data = con.execute(
        "SELECT contacts_id, data FROM results WHERE part_id = ? AND paramset_id = ?",
        (pid, psid),
    ).fetchone()
    contacts = _packed.unpack_contacts(
        con.execute("SELECT data FROM contact_sets WHERE contacts_id = ?", (cid,)).fetchone()[0]
    )
    result, grasps = _packed.unpack_grasps(data, contacts, 0.5)
    grasps[0]["epsilon"] *= 1.01
    con.execute(
        "UPDATE results SET data = ? WHERE part_id = ? AND paramset_id = ?",
        (_packed.pack_grasps(grasps, contacts, 0.5, result), pid, psid),
    )
    con.commit()
    con.close()
    with GraspDatabase(b) as db:
        db.build([square], fingers=3, mu=0.7, count=12, workers=1, progress=False)
    with GraspDatabase(a, readonly=True) as da, GraspDatabase(b, readonly=True) as db:
        rows = da.diff(db)
        assert [(r["part"], r["fingers"], r["mu"], r["status"]) for r in rows] == [
            ("L", 3, 0.5, "differ"), ("sq", 3, 0.7, "only in B")]  # fmt: skip
        assert rows[0]["detail"].startswith("rank 1: epsilon")
        assert da.diff(db, rtol=0.1)[0]["status"] == "only in B"
        with pytest.raises(InputError, match="rtol"):
            da.diff(db, rtol=-1)
    assert run_cli(["db", "diff", a, b]) == 1
    out = capsys.readouterr().out
    assert "L (" in out and "differ: rank 1: epsilon" in out and "2 result(s) differ" in out


def test_an_alias_of_a_jaw_plan_has_the_poses_mapped(tmp_path):
    rect = [(0, 0), (30, 0), (30, 12), (0, 12)]
    parts = [pg.load(rect, name="r"), pg.load(moved(rect, 25, (7, -3)), name="r-turned")]
    params = pg.PlanParams(fingers=2, gripper=pg.ParallelJaw(max_opening=80), top=3)
    with GraspDatabase(tmp_path / "j.sqlite") as db:
        assert db.build(parts, params, workers=1, progress=False).aliases == 1
        g, h = db.top("r").grasps, db.top("r-turned").grasps
        t = db.part("r-turned")["transform"]
    a, shift = np.array(t["matrix"]), np.array(t["translation"])
    assert len(h) == len(g) > 0
    assert np.allclose(h.jaw_center, g.jaw_center @ a.T + shift, atol=1e-9)
    assert np.allclose(h.jaw_opening, g.jaw_opening)
    u = np.c_[np.cos(g.jaw_theta), np.sin(g.jaw_theta)] @ a.T
    assert np.allclose(np.c_[np.cos(h.jaw_theta), np.sin(h.jaw_theta)], u, atol=1e-12)
    assert np.allclose(h.points, g.points @ a.T + shift, atol=1e-9)
