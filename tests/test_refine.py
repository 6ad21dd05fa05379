"""The refinement stage: oracles, dense sampling, constraints kept, exact verdicts."""

import numpy as np
import pytest
from helpers import bundled, run_cli, sampled
from reference import epsilon_hull, fc_fraction

import planargrasp as pg
from planargrasp import grippers, plotting
from planargrasp.closure import epsilon_indices, prepare
from planargrasp.errors import InputError
from planargrasp.refine import refine_grasps
from planargrasp.robust import Outline, boundary_point


def dense_best(shape, m, mu, positions):
    """Best epsilon over every m-subset of ``positions`` arc lengths on the outer ring.

    On the indexed kernel (:func:`~planargrasp.closure.prepare` + ``epsilon_indices``), which
    is bit-identical to :func:`planargrasp.epsilon` on the same contacts and much faster.
    """
    s = np.asarray(positions, dtype=float)
    pts, nrm = boundary_point(shape, np.zeros(len(s), int), s)
    table = prepare(pts, nrm, mu, center=shape.centroid, torque_scale=shape.radius)
    best = 0.0
    for idx in pg.candidates.iter_combinations(len(s), m, chunk=200_000):
        best = max(best, float(epsilon_indices(table, idx).max()))
    return best


def test_the_dense_oracle_is_the_batch_epsilon():
    """The indexed kernel the oracle uses gives the batch path's margins, bit for bit."""
    sq = pg.load([(-1, -1), (1, -1), (1, 1), (-1, 1)])
    s = np.linspace(0.05, 7.95, 40)
    pts, nrm = boundary_point(sq, np.zeros(len(s), int), s)
    idx = np.concatenate(list(pg.candidates.iter_combinations(len(s), 3, chunk=10_000)))
    table = prepare(pts, nrm, 0.3, center=sq.centroid, torque_scale=sq.radius)
    want = pg.epsilon(pts[idx], nrm[idx], 0.3, center=sq.centroid, torque_scale=sq.radius)
    assert (want > 0).any()
    np.testing.assert_array_equal(epsilon_indices(table, idx), want)
    assert dense_best(sq, 3, 0.3, s) == want.max()


def test_a_disk_never_beats_mu_and_reaches_the_dense_best():
    # On a disk every primitive wrench's torque is +-mu R / rho = +-mu: epsilon <= mu.
    disk = pg.load(bundled("disk.wkt"))
    res = pg.plan(disk, fingers=3, mu=0.4, count=24, top=4, refine=True)
    r = res.refined
    assert len(r) and (r.epsilon <= 0.4 + 1e-12).all() and (r.value > 0).all()
    assert r.value[0] >= res.grasps.epsilon[0]
    ring_length = float(res.contacts.ring_length[0])
    best = dense_best(disk, 3, 0.4, np.linspace(0, ring_length, 120, endpoint=False))
    assert r.value[0] >= best - 1e-4  # 24 contacts refined beat 120 sampled densely


@pytest.mark.parametrize("step", [0.06, pytest.param(0.02, marks=pytest.mark.slow)])
def test_a_square_refines_to_its_dense_best(step):
    # step 0.06: 128 positions, 341 k sets; step 0.02 (slow): 384 positions, 9.3 M sets
    sq = pg.load([(-1, -1), (1, -1), (1, 1), (-1, 1)])
    clearance = 0.05
    res = pg.plan(sq, fingers=3, mu=0.3, count=12, top=3, refine=True, corner_clearance=clearance)
    # dense sampling at ``step`` along the free part of each side
    side = np.arange(clearance, 2 - clearance + 1e-12, step)
    positions = np.concatenate([k * 2 + side for k in range(4)])
    best = dense_best(sq, 3, 0.3, positions)
    assert res.refined.value[0] >= best - 1e-9
    # from a poor start on three sides, the pattern search climbs to the same optimum
    p, n = boundary_point(sq, np.zeros(3, int), np.array([1.5, 4.2, 5.2]))
    r = refine_grasps(sq, p[None], 0.3, corner_clearance=clearance)
    assert r.start_value[0] < best - 0.05 and r.value[0] >= best - 1e-9


# 1.3-1.9 s each (refinement): two shapes by default, the other two if slow
@pytest.mark.parametrize(
    "shape", sampled(["gear.svg", "l-shape.wkt", "star.wkt", "plate-with-hole.wkt"], 2, seed=4)
)
def test_refined_grasps_keep_the_constraints_and_are_exact(shape):
    s = pg.load(bundled(shape))
    sep = 0.1 * s.size
    res = pg.plan(s, fingers=3, mu=0.5, count=40, top=5, refine=True, min_separation=sep)
    r = res.refined
    assert len(r) and r.force_closure.all()
    clearance = 0.005 * s.size
    out = Outline(s, 15.0, clearance)
    for k in range(len(r)):
        for i in range(3):  # never closer to a real corner than the clearance
            cs = out.corners[r.ring[k, i]]
            if len(cs):
                L = out.length[r.ring[k, i]]
                d = np.abs(np.mod(r.s[k, i] - cs + L / 2, L) - L / 2)
                assert d.min() >= clearance - 1e-9
        d = np.hypot(*(r.points[k][:, None] - r.points[k][None]).transpose(2, 0, 1))
        assert d[np.triu_indices(3, 1)].min() >= sep - 1e-9
        # exact verdict (rational arithmetic) and the margin (ConvexHull) of each refined grasp
        assert fc_fraction(r.points[k], r.normals[k], 0.5, res.center, res.torque_scale)
        hull = epsilon_hull(r.points[k], r.normals[k], 0.5, res.center, res.torque_scale)
        assert abs(hull - r.epsilon[k]) < 1e-9
    assert (r.gain >= 0).all()
    again = pg.Plan.from_json(res.to_json()).refined
    np.testing.assert_array_equal(again.points, r.points)
    np.testing.assert_array_equal(again.rank, r.rank)


def test_fingertips_stay_touchable_and_inside_the_span():
    gear = pg.load(bundled("gear.svg"))
    hand = pg.Fingertips(radius=1.0, max_span=40.0)
    res = pg.plan(gear, fingers=3, mu=0.5, count=40, top=3, gripper=hand, refine=True)
    r = res.refined
    assert len(r)
    ok = grippers.touchable(gear.geometry, r.points.reshape(-1, 2), r.normals.reshape(-1, 2),
                              1.0, size=gear.size)  # fmt: skip
    assert ok.all()
    assert grippers.spread_ok(r.points - 1.0 * r.normals, hand).all()


# min_friction: 2-9 s in refine_grasps although these grasps start at least friction 0
@pytest.mark.parametrize(
    "measure", ["epsilon_linf", pytest.param("min_friction", marks=pytest.mark.slow)]
)
def test_other_measures(measure):
    res = pg.plan(bundled("l-shape.wkt"), fingers=3, mu=0.6, count=30, top=2,
                  rank_by=measure, refine=True)  # fmt: skip
    assert res.refined.measure == measure and (res.refined.gain >= 0).all()


def test_bad_input_and_cli(capsys):
    sq = pg.load([(-1, -1), (1, -1), (1, 1), (-1, 1)])
    with pytest.raises(InputError, match="measure"):
        refine_grasps(sq, [[[0, -1.0], [0, 1.0]]], 0.3, measure="fastest")
    with pytest.raises(InputError, match="points"):
        refine_grasps(sq, [[0, -1.0], [0, 1.0]], 0.3)
    contacts = pg.sample_contacts(sq, count=8)
    with pytest.raises(InputError, match="refine"):
        pg.plan(contacts, fingers=2, refine=True)
    assert run_cli(["plan", bundled("square.geojson"), "--fingers", "2", "--refine"]) == 0
    assert "refined continuously" in capsys.readouterr().out


def test_the_picture_marks_the_refined_grasp():
    import matplotlib

    matplotlib.use("Agg")
    res = pg.plan(bundled("l-shape.wkt"), fingers=3, mu=0.5, count=30, top=2, refine=True)
    ax = plotting.plot_grasp(res, 0).axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith("refined: ε = ") for t in labels)
    assert any(t.startswith("ε (L1 margin)") for t in labels)  # the margins stay in it
