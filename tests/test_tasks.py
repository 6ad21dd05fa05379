"""planargrasp.tasks: closed forms, the LP (HiGHS) and an SOCP (Clarabel) as references."""

import math

import numpy as np
import pytest
from scipy.optimize import linprog

import planargrasp as pg
from planargrasp import closure
from planargrasp.errors import InputError
from planargrasp.tasks import Load, Task, resolve, task_answers

G = 9.80665
# A jaw on the two long faces of a 100 x 40 mm rectangle centred at the origin, the closing
# axis along x: each pad touches its face along its whole 20 mm (two contact ends per pad).
JAW_PTS = np.array([[[-0.05, -0.01], [-0.05, 0.01], [0.05, -0.01], [0.05, 0.01]]])
JAW_NRM = np.array([[[1.0, 0], [1, 0], [-1, 0], [-1, 0]]])
PADS = [(0, 1), (2, 3)]


def _answers(task, mu=0.5, **kw):
    kw.setdefault("groups", PADS)
    return task_answers(JAW_PTS, JAW_NRM, mu, task, scale=1.0, **kw)


def test_top_down_jaw_closed_form():
    # Two pads, centre of mass on the axis: by symmetry each pad carries half the weight by
    # vertical friction, f_z = m g / 2 <= mu F, so F = m g / (2 mu); the bracket holds it.
    ans = _answers(Task(mass=0.2, gravity="down", center_of_mass=(0, 0)), max_force=20.0)
    exact = 0.2 * G / (2 * 0.5)
    assert ans.required_low[0] <= exact * (1 + 1e-9)
    assert ans.required_force[0] >= exact * (1 - 1e-9)
    assert (ans.required_force[0] - ans.required_low[0]) / ans.required_force[0] <= 0.005
    assert ans.holds[0] and ans.top_down
    # at 20 N per pad the mass held is 2 mu F / g (the upper model: a mass surely held)
    assert ans.max_payload[0] == pytest.approx(2 * 0.5 * 20 / G, rel=5e-3)
    assert ans.max_payload[0] <= 2 * 0.5 * 20 / G * (1 + 1e-9)


def test_top_down_with_in_plane_load_along_the_faces():
    # An extra load P along the faces (y) through the centre of mass: each pad's friction
    # is (P / 2, m g / 2) in its (t, z) plane, |.| <= mu F: F = sqrt(P^2 + (m g)^2) / (2 mu).
    task = Task(mass=0.2, gravity="down", center_of_mass=(0, 0), loads=[Load((0, 0), (0, 3))])
    ans = _answers(task)
    exact = math.hypot(3.0, 0.2 * G) / (2 * 0.5)
    assert ans.required_low[0] <= exact <= ans.required_force[0]
    assert (ans.required_force[0] - ans.required_low[0]) / ans.required_force[0] <= 0.005


def test_vertical_plane_gravity_along_the_faces():
    # Held in a vertical plane, gravity along the faces: in-plane friction m g / 2 per pad.
    ans = _answers(Task(mass=0.2, gravity=(0, -1), center_of_mass=(0, 0)), max_force=20.0)
    assert ans.required_force[0] == pytest.approx(0.2 * G / (2 * 0.5), rel=1e-12)
    assert ans.required_low[0] == ans.required_force[0]
    assert not ans.top_down
    assert ans.task_margin[0] == pytest.approx(20 / ans.required_force[0])
    # the forces: each pad pushes m g / (2 mu) and carries m g / 2 upward (the tangent of
    # pad A is t = (0, 1), of pad B t = (0, -1))
    f = ans.forces[0]
    assert f[:, 0].reshape(2, 2).sum(1) == pytest.approx([1.96133, 1.96133], rel=1e-9)
    assert (f[0:2, 1].sum(), f[2:4, 1].sum()) == pytest.approx((0.980665, -0.980665), rel=1e-9)


def _lp(points, normals, mu, wrench):
    """Least max-finger normal force by HiGHS, written out independently of the package."""
    m = len(points)
    n = normals / np.linalg.norm(normals, axis=1)[:, None]
    t = np.c_[-n[:, 1], n[:, 0]]
    cols = []
    for i in range(m):
        for s in (1, -1):
            f = n[i] + s * mu * t[i]
            cols.append([f[0], f[1], points[i, 0] * f[1] - points[i, 1] * f[0]])
    a_eq = np.c_[np.array(cols).T, np.zeros(3)]
    a_ub = np.zeros((m, 2 * m + 1))
    for i in range(m):
        a_ub[i, 2 * i : 2 * i + 2] = 1
        a_ub[i, -1] = -1
    res = linprog(np.r_[np.zeros(2 * m), 1], A_ub=a_ub, b_ub=np.zeros(m), A_eq=a_eq,
                  b_eq=-np.asarray(wrench), bounds=(0, None), method="highs")  # fmt: skip
    return res.x[-1] if res.status == 0 else math.inf


def test_in_plane_required_force_equals_the_lp_on_random_grasps():
    rng = np.random.default_rng(7)
    fc_count = inf_count = 0
    for _ in range(1000):
        m = int(rng.integers(2, 6))
        mu = float(rng.uniform(0.1, 1.0))
        ang = rng.uniform(0, 2 * np.pi, m)
        pts = np.c_[np.cos(ang), np.sin(ang)] * rng.uniform(0.5, 1.5, (m, 1))
        nang = ang + np.pi + rng.normal(0, 0.6, m)
        nrm = np.c_[np.cos(nang), np.sin(nang)]
        w = rng.normal(size=3)
        # one load whose torque about the origin is w[2]: r x F = w2 with r = w2 (F_y, -F_x) / F^2
        f = w[:2]
        r = np.array([f[1], -f[0]]) * w[2] / (f @ f)
        task = Task(loads=[Load(tuple(r), tuple(f))], center_of_mass=(0, 0))
        got = task_answers(pts, nrm, mu, task, scale=1.0, forces=False).required_force[0]
        want = _lp(pts, nrm, mu, w)
        fc_count += bool(closure.force_closure(pts, nrm, mu))
        if math.isinf(want):
            inf_count += 1
            assert math.isinf(got)
        else:
            assert got == pytest.approx(want, rel=1e-9, abs=1e-12)
    assert fc_count > 300 and inf_count > 100  # both kinds are covered


def test_a_grasp_that_is_not_force_closure_can_hold_a_task():
    # One finger under the centre of mass in a vertical plane: it holds the weight alone.
    hang = Task(mass=1.0, gravity=(0, -1), center_of_mass=(0, 0))
    ans = task_answers([[[0.0, -0.01]]], [[[0.0, 1.0]]], 0.3, hang, scale=1.0)
    assert not closure.force_closure([[0.0, -0.01]], [[0.0, 1.0]], 0.3)
    assert ans.required_force[0] == pytest.approx(G)
    # ... but not a push sideways beyond its friction
    side = Task(mass=1.0, gravity=(1, -1), center_of_mass=(0, 0))
    assert math.isinf(task_answers([[[0.0, -0.01]]], [[[0.0, 1.0]]], 0.3, side,
                                   scale=1.0).required_force[0])  # fmt: skip


def _polygon_task_lp(points, normals, mu, tset, k, outer):
    """The task set replaced by k-gons: the LP over their vertices (the largest force)."""
    from scipy.spatial import ConvexHull

    vl, vm = tset.vertices(k, outer=outer)
    every = (vl[:, None] + tset.mass * vm[None]).reshape(-1, 3)
    hull = every[ConvexHull(every).vertices]  # a convex function is largest at a vertex
    return max(_lp((points - tset.center) * tset.scale, normals, mu, w) for w in hull)


def test_disc_and_torque_sets_lie_between_polygon_lps():
    # accelerations make a disc of forces and an interval of torques: the closed form lies
    # between the LPs over polygons inside and around them
    shape = pg.load("shapes/plate-with-hole.wkt")
    rng = np.random.default_rng(3)
    c = pg.sample_contacts(shape, count=24)
    task = Task(mass=0.3, gravity=(0.3, -1), accel=4.0, angular_accel=30.0,
                loads=[Load(tuple(shape.centroid + 5), (2.0, 1.0), cone=20)])  # fmt: skip
    tset = resolve(task, shape, scale=1.0)
    done = 0
    while done < 6:
        idx = np.sort(rng.choice(len(c.points), 3, replace=False))
        pts, nrm = c.points[idx], c.normals[idx]
        got = task_answers(pts, nrm, 0.6, tset, forces=False).required_force[0]
        if not math.isfinite(got):
            continue
        low = _polygon_task_lp(pts, nrm, 0.6, tset, 32, False)
        high = _polygon_task_lp(pts, nrm, 0.6, tset, 32, True)
        assert low * (1 - 1e-9) <= got <= high * (1 + 1e-9)
        assert high - low <= 0.02 * high
        done += 1


def _socp(points, normals, mu, tset, wrench6):
    """Least per-finger force of a top-down pick by Clarabel (second-order cones)."""
    clarabel = pytest.importorskip("clarabel")
    from scipy import sparse

    c = len(points)
    n = normals / np.linalg.norm(normals, axis=1)[:, None]
    t = np.c_[-n[:, 1], n[:, 0]]
    r = (points - tset.center) * tset.scale
    # variables: (f_n, f_t, f_z) per contact, then F
    a_eq = np.zeros((6, 3 * c + 1))
    for i in range(c):
        for j, d in enumerate((n[i], t[i])):
            a_eq[0, 3 * i + j], a_eq[1, 3 * i + j] = d
            a_eq[2, 3 * i + j] = r[i, 0] * d[1] - r[i, 1] * d[0]
        a_eq[3, 3 * i + 2], a_eq[4, 3 * i + 2], a_eq[5, 3 * i + 2] = 1, r[i, 1], -r[i, 0]
    rows = [a_eq]
    b = [-np.asarray(wrench6)]
    cones = [clarabel.ZeroConeT(6)]
    lim = np.zeros((2, 3 * c + 1))  # f_n of each pad - F <= 0
    for f, grp in enumerate(PADS[: c // 2] if c == 4 else [(i,) for i in range(c)]):
        for i in grp:
            lim[f, 3 * i] = 1
        lim[f, -1] = -1
    lim = lim[: len(PADS) if c == 4 else c]
    rows.append(lim)
    b.append(np.zeros(len(lim)))
    cones.append(clarabel.NonnegativeConeT(len(lim)))
    for i in range(c):  # (mu f_n, f_t, f_z) in the second-order cone: s = b - A x
        s = np.zeros((3, 3 * c + 1))
        s[0, 3 * i], s[1, 3 * i + 1], s[2, 3 * i + 2] = -mu, -1, -1
        rows.append(s)
        b.append(np.zeros(3))
        cones.append(clarabel.SecondOrderConeT(3))
    a = sparse.csc_matrix(np.vstack(rows))
    q = np.zeros(3 * c + 1)
    q[-1] = 1
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-10
    sol = clarabel.DefaultSolver(sparse.csc_matrix((3 * c + 1, 3 * c + 1)), q, a,
                                 np.concatenate(b), cones, settings).solve()  # fmt: skip
    return sol.x[-1]


def test_top_down_bracket_holds_the_socp_answer():
    # jaws on random pairs of faces of a bracket-like shape, a point load: the SOCP lies in
    # the bracket of the two polygonal-cone LPs
    rng = np.random.default_rng(11)
    for _ in range(8):
        y = rng.uniform(-0.015, 0.005, 2)
        pts = np.array([[[-0.05, y[0]], [-0.05, y[0] + 0.01], [0.05, y[1]], [0.05, y[1] + 0.01]]])
        tilt = rng.normal(0, 0.1, 2)
        nrm = np.array([[[1, tilt[0]], [1, tilt[0]], [-1, tilt[1]], [-1, tilt[1]]]])
        task = Task(mass=float(rng.uniform(0.05, 0.5)), gravity="down",
                    center_of_mass=(float(rng.uniform(-0.01, 0.01)), 0.0),
                    loads=[Load((0.0, 0.0), tuple(rng.normal(0, 1, 2)))])  # fmt: skip
        tset = resolve(task, None, scale=1.0)
        ans = task_answers(pts, nrm, 0.5, tset, groups=PADS, forces=False)
        w6 = np.r_[tset.fixed_load, -tset.weight, 0, 0]
        exact = _socp(pts[0], nrm[0], 0.5, tset, w6)
        assert ans.required_low[0] * (1 - 1e-6) <= exact <= ans.required_force[0] * (1 + 1e-6)
        assert (ans.required_force[0] - ans.required_low[0]) <= 0.005 * ans.required_force[0]


def test_payload_is_the_mass_at_the_force_limit():
    shape = pg.load("shapes/plate-with-hole.wkt")
    c = pg.sample_contacts(shape, count=16)
    idx = np.array([0, 5, 10])
    task = Task(mass=0.2, gravity=(0, -1), accel=3.0, loads=[Load(tuple(shape.centroid), (1, 0))])
    ans = task_answers(
        c.points[idx], c.normals[idx], 0.5, task, shape=shape, scale=1e-3, max_force=40.0
    )
    heavy = Task(mass=float(ans.max_payload[0]), gravity=(0, -1), accel=3.0,
                 loads=[Load(tuple(shape.centroid), (1, 0))])  # fmt: skip
    again = task_answers(c.points[idx], c.normals[idx], 0.5, heavy, shape=shape, scale=1e-3)
    assert again.required_force[0] == pytest.approx(40.0, rel=1e-9)


def test_units_and_density():
    shape = pg.load("shapes/plate-with-hole.wkt")  # no unit
    with pytest.raises(InputError, match="no unit"):
        resolve(Task(mass=1.0, gravity="down"), shape)
    mm = pg.load("shapes/flange.dxf")
    ts = resolve(Task(density=2700.0, thickness=3.0, gravity="down"), mm)
    area_m2 = mm.area * 1e-6
    assert ts.mass == pytest.approx(2700 * area_m2 * 3e-3)
    # the polar moment of a rectangle about its centre: (b^2 + h^2) / 12 per kg
    rect = pg.load(_rect(100, 40), source_units="mm")
    assert resolve(Task(mass=1.0, angular_accel=1.0), rect).inertia_per_kg == pytest.approx(
        (0.1**2 + 0.04**2) / 12, rel=1e-12
    )


def _rect(w, h):
    from shapely.geometry import box

    return box(-w / 2, -h / 2, w / 2, h / 2)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"gravity": "down"}, "mass"),
        ({"mass": -1, "gravity": "down"}, "mass"),
        ({"mass": 1, "density": 2, "thickness": 1, "gravity": "down"}, "mass"),
        ({"density": 2, "gravity": "down"}, "density"),
        ({"mass": 1, "gravity": "up"}, "gravity"),
        ({"mass": 1, "gravity": (0, 0)}, "gravity"),
        ({"mass": 1, "gravity": "down", "safety": 0.5}, "safety"),
        ({"mass": 1}, "nothing to hold"),
    ],
)
def test_task_refuses_bad_input(kwargs, match):
    with pytest.raises(InputError, match=match):
        Task(**kwargs)


def test_load_refuses_a_full_cone():
    with pytest.raises(InputError, match="cone"):
        Load((0, 0), (1, 0), cone=180)


def test_task_json_round_trip():
    t = Task(mass=0.2, gravity="down", accel=2, angular_accel=1.5, safety=1.5,
             loads=[Load((1, 2), (0, -3), cone=15)], center_of_mass=(1, 1))  # fmt: skip
    assert Task.from_json(t.to_json()) == t
    with pytest.raises(InputError, match="unknown field"):
        Task.from_json({**t.to_json(), "masss": 1})


def test_safety_scales_the_required_force():
    base = _answers(Task(mass=0.2, gravity=(0, -1), center_of_mass=(0, 0)))
    safe = _answers(Task(mass=0.2, gravity=(0, -1), center_of_mass=(0, 0), safety=2.0))
    assert safe.required_force[0] == pytest.approx(2 * base.required_force[0], rel=1e-12)


def test_lower_bounds_never_exceed_the_answer_top_down():
    # the cheap bounds order the search: each is at most the exact force, so at most the
    # bracket's upper end; two point pads on a line that misses the centre of mass: no
    # force holds the part (it turns about that line) and the bound says so without an LP
    from planargrasp.tasks import lower_bounds

    rng = np.random.default_rng(5)
    pts = rng.uniform(-0.05, 0.05, (12, 4, 2))
    pts[:, 1] = pts[:, 0]  # point pads: each pad's two ends at one point
    pts[:, 3] = pts[:, 2]
    nrm = np.concatenate(
        [
            -pts[:, :2] / np.linalg.norm(pts[:, :2], axis=-1, keepdims=True),
            -pts[:, 2:] / np.linalg.norm(pts[:, 2:], axis=-1, keepdims=True),
        ],
        1,
    )
    ts = resolve(Task(mass=0.3, gravity="down", center_of_mass=(0.001, 0.002)), None, scale=1.0)
    lows = lower_bounds(pts, nrm, 0.6, ts, PADS)
    ans = task_answers(pts, nrm, 0.6, ts, groups=PADS, forces=False)
    assert np.isinf(lows).all() and np.isinf(ans.required_force).all()  # lines miss the com
    pts2 = np.concatenate([pts[:, :2], -pts[:, :2]], 1)  # opposite points: the line hits it
    nrm2 = np.concatenate([nrm[:, :2], -nrm[:, :2]], 1)
    ts0 = resolve(Task(mass=0.3, gravity="down", center_of_mass=(0, 0)), None, scale=1.0)
    lows = lower_bounds(pts2, nrm2, 0.6, ts0, PADS)
    ans = task_answers(pts2, nrm2, 0.6, ts0, groups=PADS, forces=False)
    fin = np.isfinite(ans.required_force)
    assert fin.any() and (lows <= ans.required_force * (1 + 1e-9)).all()
