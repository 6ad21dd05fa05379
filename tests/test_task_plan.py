"""Plans with a task: ranking and filtering by it, the records, the exports and the CLI."""

import json
from itertools import combinations

import numpy as np
import pytest
from helpers import bundled, run_cli

import planargrasp as pg
from planargrasp import closure
from planargrasp.errors import InputError
from planargrasp.tasks import Load, Task, resolve, task_answers

FLANGE = bundled("flange.dxf")
HANG = Task(mass=0.1, gravity=(0, -1), accel=1.0, loads=[Load((10, 0), (0.5, 0), cone=30)])


def _brute(shape, contacts, mu, task, m=3):
    """Every m-set, its exact epsilon (0 where not force-closure) and required force."""
    idx = np.array(list(combinations(range(len(contacts.points)), m)))
    pts, nrm = contacts.points[idx], contacts.normals[idx]
    fc = closure.force_closure(pts, nrm, mu)
    eps = np.zeros(len(idx))
    eps[fc] = closure.epsilon(pts[fc], nrm[fc], mu, center=shape.centroid,
                              torque_scale=shape.radius)  # fmt: skip
    req = task_answers(pts, nrm, mu, resolve(task, shape), forces=False).required_force
    return idx, eps, req, fc


def test_rank_by_task_is_the_exact_best_of_every_contact_set():
    shape = pg.load(FLANGE)
    plan = pg.plan(shape, fingers=3, mu=0.5, count=20, top=6, task=HANG, rank_by="task")
    idx, eps, req, fc = _brute(shape, plan.contacts, 0.5, HANG)
    order = np.lexsort((-eps, req))[:6]
    assert plan.grasps.required_force == pytest.approx(req[order], rel=1e-12)
    assert (plan.grasps.indices == idx[order]).all()
    assert (plan.grasps.force_closure == fc[order]).all()
    assert plan.grasps.required_force[0] < req[np.argmax(eps)]  # not the epsilon ranking


def test_a_grasp_that_is_not_force_closure_is_ranked_when_it_holds_best(capsys):
    # a plate held in a vertical plane: three fingers under it carry its weight with no
    # friction at all (at least m g / 3 each, more where they are not placed evenly about the
    # centre of mass), which no force-closure grasp matches
    shape = pg.load([(-50, -20), (50, -20), (50, 20), (-50, 20)], source_units="mm")
    task = Task(mass=0.3, gravity=(0, -1))
    plan = pg.plan(shape, fingers=3, mu=0.4, count=24, top=3, task=task, rank_by="task")
    g = plan.grasps
    assert not g.force_closure[0]
    assert (g.normals[0] == [0.0, 1.0]).all()  # all three on the bottom edge, pushing up
    assert g.required_force[0] >= 0.3 * 9.80665 / 3 * (1 - 1e-12)
    _, _, req, fc = _brute(shape, plan.contacts, 0.4, task)
    assert g.required_force[0] == pytest.approx(req.min(), rel=1e-12)
    assert req.min() < req[fc].min()
    from planargrasp.cli._print import print_plan

    print_plan(plan)
    assert "(not force-closure)" in capsys.readouterr().out


def test_holds_keeps_the_epsilon_ranking_of_the_grasps_that_hold():
    shape = pg.load(FLANGE)
    tips = pg.Fingertips(0.5, max_force=1.0)
    plan = pg.plan(shape, fingers=3, mu=0.5, count=20, top=5, task=HANG, gripper=tips,
                   holds=True)  # fmt: skip
    assert plan.grasps.holds.all() and (plan.grasps.required_force <= 1.0).all()
    every = pg.plan(shape, fingers=3, mu=0.5, count=20, top=10_000, task=HANG, gripper=tips)
    held = every.grasps.required_force <= 1.0
    assert 0 < held.sum() < len(held)  # the filter has something to drop
    assert (plan.grasps.indices == every.grasps.indices[held][:5]).all()


def test_a_task_alone_leaves_the_search_as_it_was():
    shape = pg.load(FLANGE)
    plain = pg.plan(shape, fingers=3, mu=0.5, count=32, top=5)
    with_task = pg.plan(shape, fingers=3, mu=0.5, count=32, top=5, task=HANG)
    assert (plain.grasps.indices == with_task.grasps.indices).all()
    ans = task_answers(plain.grasps.points, plain.grasps.normals, 0.5, HANG, shape=shape)
    assert with_task.grasps.required_force == pytest.approx(ans.required_force, rel=1e-12)
    assert with_task.params.key != plain.params.key  # the task is part of the identity


def test_a_part_with_no_unit_is_refused_before_the_search(monkeypatch):
    from planargrasp import planner

    monkeypatch.setattr(planner, "_search", lambda *a, **k: pytest.fail("searched"))
    with pytest.raises(InputError, match="no unit.*source_units"):
        pg.plan(pg.load(bundled("plate-with-hole.wkt")), fingers=3, task=HANG)


def test_jaw_top_down_answers_and_ranking():
    shape = pg.load(FLANGE)
    jaw = pg.ParallelJaw(150, pad_width=10, max_force=20)
    task = Task(mass=0.2, gravity="down")
    # across the outer circle is the only way this jaw holds the flange: every placement of it
    # (all_placements), turned about the centre, ranked by the force it needs
    plan = pg.plan(shape, fingers=2, mu=0.5, top=4, gripper=jaw, task=task, rank_by="task",
                   all_placements=True)  # fmt: skip
    g = plan.grasps
    assert len(g) == 4 and (g.required_force[:-1] <= g.required_force[1:]).all()
    again = task_answers(g.points, g.normals, 0.5, task, shape=shape, groups=[(0, 1), (2, 3)],
                         max_force=20)  # fmt: skip
    assert g.required_force == pytest.approx(again.required_force)
    # the weight needs at least W / (2 mu) from two pads (the exact force, so the bracket's
    # upper end); the bracket is narrower than 0.5 %
    w = 0.2 * 9.80665
    assert (g.required_force >= w / (2 * 0.5) * (1 - 1e-9)).all()
    fin = np.isfinite(g.required_force)
    assert fin[:2].all()
    assert (g.required_force[fin] - g.required_low[fin] < 0.005 * g.required_force[fin]).all()
    assert g.holds[0] and g.max_payload[0] == pytest.approx(g.task_margin[0] * 0.2, rel=1e-6)


def test_records_and_moveit_export_carry_the_answers(tmp_path):
    shape = pg.load(FLANGE)
    jaw = pg.ParallelJaw(150, pad_width=10, max_force=20)
    task = Task(mass=0.2, gravity="down")
    plan = pg.plan(shape, fingers=2, mu=0.5, top=2, gripper=jaw, task=task)
    back = pg.Plan.from_json(plan.to_json())
    assert back.params.task == plan.params.task and back.params.gripper.max_force == 20
    for name in ("required_force", "required_low", "task_margin", "max_payload",
                 "contact_forces"):  # fmt: skip
        assert np.array_equal(getattr(back.grasps, name), getattr(plan.grasps, name),
                              equal_nan=True)  # fmt: skip
    assert (back.grasps.holds == plan.grasps.holds).all()
    out = tmp_path / "m.json"
    assert run_cli(["plan", FLANGE, "--gripper", "jaw", "--max-opening", "150", "--pad-width", "10",
                    "--max-force", "20", "--mass", "0.2", "--gravity", "down", "--top", "2",
                    "--export", "moveit", out, "--part-pose", "0.5", "0.2", "0",
                    "--grasp-height", "0.005"]) == 0  # fmt: skip
    m = json.loads(out.read_text())
    for k, grasp in enumerate(m["grasps"]):
        req = plan.grasps.required_force[k]
        assert grasp["max_contact_force"] == (req if np.isfinite(req) else 20.0)
        assert grasp["planargrasp"]["task"]["holds"] == bool(plan.grasps.holds[k])


def test_cli_done_when(capsys):
    base = ["plan", FLANGE, "--gripper", "jaw", "--max-opening", "150", "--pad-width", "10",
            "--max-force", "20", "--gravity", "down", "--accel", "2", "--rank-by", "task",
            "--top", "3"]  # fmt: skip
    assert run_cli([*base, "--mass", "0.2"]) == 0
    out = capsys.readouterr().out
    assert "req N" in out and "margin" in out and " yes " in out
    assert "certified to 0.5 %" in out
    assert run_cli([*base, "--mass", "50"]) == 0
    out = capsys.readouterr().out
    assert "none of these grasps holds the task at 20 N per finger: the best of them needs" in out


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--cone", "10"], "--cone: applies to --load"),
        (["--mass", "1", "--gravity", "down", "--max-force", "5"], "--max-force: a force limit"),
        (["--rank-by", "task"], "--rank-by: 'task' needs a task"),
        (["--mass", "1", "--gravity", "0,-1", "--holds"], "--holds: needs a task and a gripper"),
        (["--mass", "-1", "--gravity", "down"], "--mass: expected a number > 0"),
        (["--mass", "1", "--gravity", "sideways"], "--gravity: expected 'down' or GX,GY"),
        (["--gravity", "down"], "--mass: gravity and accelerations need the part's mass"),
        (["--load", "0", "0", "0", "0"], None),
    ],
)
def test_cli_task_flags_refuse_bad_input(extra, match, capsys):
    code = run_cli(["plan", FLANGE, "--fingers", "3", "--count", "12", *extra])
    err = capsys.readouterr().err
    if match is None:  # a zero load is a load of nothing: accepted, needs no force
        assert code == 0
    else:
        assert code != 0 and match in err, err
