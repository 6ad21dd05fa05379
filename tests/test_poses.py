"""Robot poses of a plan (planargrasp.poses) and the files robots load (planargrasp.exports)."""

import json
import math

import numpy as np
import pytest
from helpers import run_cli

import planargrasp as pg
from planargrasp.closure import epsilon, force_closure
from planargrasp.errors import InputError
from planargrasp.poses import PartPose, quaternions

# A 100 x 40 mm rectangle centred on its drawing's origin.
RECT = [(-50, -20), (50, -20), (50, 20), (-50, 20)]
C30, S30 = math.cos(math.radians(30)), math.sin(math.radians(30))
C15, S15 = math.cos(math.radians(15)), math.sin(math.radians(15))


@pytest.fixture(scope="module")
def jaw_plan():
    rect = pg.load(RECT, source_units="mm")
    return pg.plan(rect, gripper=pg.ParallelJaw(max_opening=60, pad_width=10), fingers=2, top=1)


def test_golden_jaw_grasp_across_the_width(jaw_plan):
    """The rectangle at world (0.5 m, 0.2 m, 30 deg) on a surface at z = 0.75 m.

    Derivation. The best jaw grasp closes across the 40 mm width: centre (0, 0), axis theta =
    90 deg (u = (0, 1) in the drawing), opening 40 mm. In the world the axis is R(30) u =
    (-sin 30, cos 30, 0); the approach is z = (0, 0, -1); x = y cross z = (-cos 30, -sin 30, 0),
    a wrist yaw of -150 deg. The same grasp at theta + 180 deg has y = (sin 30, -cos 30, 0) and
    x = (cos 30, sin 30, 0), yaw 30 deg: nearer the reference 0, so it is returned, flipped.
    R = [x y z] = [[c30, s30, 0], [s30, -c30, 0], [0, 0, -1]] is the half turn about
    (cos 15, sin 15, 0): quaternion (x y z w) = (cos 15, sin 15, 0, 0). The TCP is at the jaw
    centre, (0.5, 0.2), 10 mm above the surface: z = 0.76; the link 50 mm back along tool z
    (up): z = 0.81; the pre-grasp 0.1 m back along the approach and the retreat 0.1 m up:
    z = 0.86 both.
    """
    g = jaw_plan.grasps
    assert np.allclose(g.jaw_center[0], [0, 0]) and math.isclose(g.jaw_theta[0], math.pi / 2)
    poses = jaw_plan.poses((0.5, 0.2, 30.0, 0.75), grasp_height=0.01, tcp_offset=0.05)
    expect = np.array([[C30, S30, 0, 0.5], [S30, -C30, 0, 0.2], [0, 0, -1, 0.76], [0, 0, 0, 1]])
    np.testing.assert_allclose(poses.tcp[0], expect, atol=1e-12)
    np.testing.assert_allclose(poses.link[0][:3, 3], [0.5, 0.2, 0.81], atol=1e-12)
    np.testing.assert_allclose(poses.pre_grasp[0][:3, 3], [0.5, 0.2, 0.86], atol=1e-12)
    np.testing.assert_allclose(poses.retreat[0][:3, 3], [0.5, 0.2, 0.86], atol=1e-12)
    np.testing.assert_allclose(quaternions(poses.tcp[0]), [C15, S15, 0, 0], atol=1e-12)
    assert poses.flipped[0] and math.isclose(math.degrees(poses.wrist_yaw[0]), 30.0)
    assert math.isclose(poses.opening[0], 0.04)
    # MoveIt: the link's pose, the quaternion x y z w, metres
    msg = poses.to_moveit(joint_names=["finger_joint"])["grasps"][0]
    pose = msg["grasp_pose"]["pose"]
    assert [pose["position"][k] for k in "xyz"] == pytest.approx([0.5, 0.2, 0.81], abs=1e-12)
    assert [pose["orientation"][k] for k in "xyzw"] == pytest.approx([C15, S15, 0, 0], abs=1e-12)
    assert msg["grasp_posture"]["points"][0]["positions"] == pytest.approx([0.02])  # half of 40
    assert msg["pre_grasp_posture"]["points"][0]["positions"] == pytest.approx([0.03])  # of 60


def test_the_yaw_reference_picks_theta_or_theta_plus_180(jaw_plan):
    near = jaw_plan.poses((0.5, 0.2, 30.0, 0.75), grasp_height=0.01, yaw_reference_deg=-150)
    assert not near.flipped[0] and math.isclose(math.degrees(near.wrist_yaw[0]), -150.0)
    far = jaw_plan.poses((0.5, 0.2, 30.0, 0.75), grasp_height=0.01)
    # the same grasp: same origin and approach, closing axis reversed
    np.testing.assert_allclose(near.tcp[0][:3, 3], far.tcp[0][:3, 3])
    np.testing.assert_allclose(near.tcp[0][:3, 2], far.tcp[0][:3, 2])
    np.testing.assert_allclose(near.tcp[0][:3, 1], -far.tcp[0][:3, 1], atol=1e-15)
    for t in (near.tcp[0], far.tcp[0]):  # right-handed, orthonormal
        r = t[:3, :3]
        assert np.allclose(r.T @ r, np.eye(3)) and math.isclose(np.linalg.det(r), 1.0)


def test_a_4x4_part_pose_and_the_xyyaw_form_agree(jaw_plan):
    m = PartPose.on_surface(0.5, 0.2, 30.0, surface_z=0.75).matrix
    a = jaw_plan.poses(np.asarray(m), grasp_height=0.01)
    b = jaw_plan.poses((0.5, 0.2, 30.0, 0.75), grasp_height=0.01)
    np.testing.assert_array_equal(a.tcp, b.tcp)
    with pytest.raises(InputError, match="rotation"):
        PartPose(np.diag([1.0, 1.0, -1.0, 1.0]))  # a mirror is face_down, not a pose


def test_face_down_mirrors_the_outline_and_keeps_every_grasp():
    """A part lying flipped: contacts mirrored (y -> -y), closure and margins unchanged."""
    part = pg.load("shapes/l-shape.wkt", source_units="mm")
    plan = pg.plan(part, fingers=3, count=30, top=5)
    g = plan.grasps
    up = plan.poses((0, 0, 0), grasp_height=0.0)
    down = plan.poses((0, 0, 0), grasp_height=0.0, face_down=True)
    np.testing.assert_allclose(down.fingers[..., 0], up.fingers[..., 0])
    np.testing.assert_allclose(down.fingers[..., 1], -up.fingers[..., 1])
    mirror = np.array([1.0, -1.0])
    p, n = g.points * mirror, g.normals * mirror
    assert force_closure(p, n, 0.5).all()  # the exact kernel on the mirrored grasps
    kw = {"center": plan.center * mirror, "torque_scale": plan.torque_scale}
    np.testing.assert_allclose(epsilon(p, n, 0.5, **kw), g.epsilon, rtol=1e-12)


def test_fingertip_poses_lift_every_centre_the_same():
    part = pg.load("shapes/plate-with-hole.wkt", source_units="mm")
    hand = pg.Fingertips(radius=2.0)
    plan = pg.plan(part, fingers=3, count=40, top=3, gripper=hand)
    poses = plan.poses((1.0, -0.5, 90.0, 0.2), grasp_height=0.004)
    tips = plan.grasps.tip_centers / 1000.0  # mm to m, then turned by 90 deg and moved
    expect = np.stack([1.0 - tips[..., 1], -0.5 + tips[..., 0], np.full(tips.shape[:2], 0.204)], -1)
    np.testing.assert_allclose(poses.fingers, expect, atol=1e-12)
    np.testing.assert_allclose(poses.tcp[:, :3, 3], expect.mean(axis=1), atol=1e-12)
    assert poses.opening is None and not poses.flipped.any()
    x_first = poses.fingers[:, 0] - poses.tcp[:, :3, 3]
    assert (np.einsum("gi,gi->g", x_first, poses.tcp[:, :3, 0]) > 0).all()  # x towards finger 1


def test_units_are_required_for_metres():
    bare = pg.load(RECT)  # no unit stated
    plan = pg.plan(bare, fingers=2, count=12, top=1)
    with pytest.raises(InputError, match="states no unit"):
        plan.poses((0, 0, 0), grasp_height=0.0)
    ok = plan.poses((0, 0, 0), grasp_height=0.0, scale=0.001)
    mm = pg.plan(pg.load(RECT, source_units="mm"), fingers=2, count=12, top=1)
    np.testing.assert_allclose(ok.tcp, mm.poses((0, 0, 0), grasp_height=0.0).tcp)
    with pytest.raises(InputError, match="leave scale out"):
        mm.poses((0, 0, 0), grasp_height=0.0, scale=0.0254)
    inch = pg.plan(pg.load(RECT, source_units="inch"), fingers=2, count=12, top=1)
    assert math.isclose(inch.poses((0, 0, 0), grasp_height=0.0).conventions["metres_per_unit"],
                        0.0254)  # fmt: skip


# The ROS 2 message definitions (moveit_msgs/msg/Grasp and the messages it holds), as types.
F64, F32, STR, I32, U32 = float, float, str, int, int
TIME = {"sec": I32, "nanosec": U32}
HEADER = {"stamp": TIME, "frame_id": STR}
VECTOR3 = {"x": F64, "y": F64, "z": F64}
POINT = {"positions": [F64], "velocities": [F64], "accelerations": [F64], "effort": [F64],
         "time_from_start": TIME}  # fmt: skip
TRAJECTORY = {"header": HEADER, "joint_names": [STR], "points": [POINT]}
QUATERNION = {"x": F64, "y": F64, "z": F64, "w": F64}
POSE_STAMPED = {"header": HEADER, "pose": {"position": VECTOR3, "orientation": QUATERNION}}
TRANSLATION = {"direction": {"header": HEADER, "vector": VECTOR3}, "desired_distance": F32,
               "min_distance": F32}  # fmt: skip
GRASP = {"id": STR, "pre_grasp_posture": TRAJECTORY, "grasp_posture": TRAJECTORY,
         "grasp_pose": POSE_STAMPED, "grasp_quality": F64, "pre_grasp_approach": TRANSLATION,
         "post_grasp_retreat": TRANSLATION, "post_place_retreat": TRANSLATION,
         "max_contact_force": F32, "allowed_touch_objects": [STR]}  # fmt: skip


def _matches(value, spec, where="grasp"):
    if isinstance(spec, dict):
        assert isinstance(value, dict) and set(value) == set(spec), (where, sorted(value))
        for k, sub in spec.items():
            _matches(value[k], sub, f"{where}.{k}")
    elif isinstance(spec, list):
        assert isinstance(value, list), where
        for i, v in enumerate(value):
            _matches(v, spec[0], f"{where}[{i}]")
    else:
        assert type(value) is spec, (where, type(value).__name__, spec.__name__)


def test_moveit_export_has_exactly_the_message_fields(jaw_plan, tmp_path):
    out = tmp_path / "g.json"
    rect = tmp_path / "rect.wkt"
    rect.write_text("POLYGON ((-50 -20, 50 -20, 50 20, -50 20, -50 -20))")
    argv = ["plan", rect, "--source-units", "mm", "--gripper", "jaw", "--max-opening", 60,
            "--pad-width", 10, "--top", 3, "--part-pose", 0.5, 0.2, 30, "--surface-z", 0.75,
            "--grasp-height", 0.01, "--tcp-offset", 0.05, "--export", "moveit", out,
            "--joint-names", "finger_joint"]  # fmt: skip
    assert run_cli(argv) == 0
    data = json.loads(out.read_text())
    assert data["conventions"]["quaternion_order"] == "x y z w"
    assert data["conventions"]["params_key"] and data["conventions"]["frame_id"] == "world"
    assert len(data["grasps"]) == 3
    for fields in data["grasps"]:
        extra = fields.pop("planargrasp")  # what a ROS node removes before set_message_fields
        _matches(fields, GRASP)
        assert extra["rank"] >= 1 and extra["epsilon"] > 0
    first = data["grasps"][0]["grasp_pose"]["pose"]["position"]
    assert [first[k] for k in "xyz"] == pytest.approx([0.5, 0.2, 0.81], abs=1e-12)


def test_pose_files_and_their_refusals(tmp_path):
    rect = tmp_path / "rect.wkt"
    rect.write_text("POLYGON ((-50 -20, 50 -20, 50 20, -50 20, -50 -20))")
    base = [
        "plan",
        rect,
        "--source-units",
        "mm",
        "--gripper",
        "jaw",
        "--max-opening",
        60,
        "--top",
        2,
        "--all-placements",
    ]  # fmt: skip (one way to hold it: two placements)
    assert run_cli([*base, "--grasp-height", 0.01]) == 1  # a pose flag without --export
    assert run_cli([*base, "--export", "moveit", tmp_path / "x.json"]) == 1  # no grasp height
    assert run_cli([*base, "--export", "urdf", tmp_path / "x.json", "--grasp-height", 0]) == 1
    assert not (tmp_path / "x.json").exists()
    csv_out, js = tmp_path / "p.csv", tmp_path / "p.json"
    assert run_cli([*base, "--grasp-height", 0.01, "--export", "poses-csv", csv_out]) == 0
    assert run_cli([*base, "--grasp-height", 0.01, "--export", "poses", js]) == 0
    rows = csv_out.read_text().splitlines()
    assert rows[0].startswith("rank,x,y,z,qx,qy,qz,qw,opening") and len(rows) == 3
    grasp = json.loads(js.read_text())["grasps"][0]
    m = np.array(grasp["tcp"]["matrix"])
    assert grasp["tcp"]["position"] == m[:3, 3].tolist() and math.isclose(grasp["opening"], 0.04)


def test_quaternions_rebuild_their_rotations():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(200, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    x, y, z, w = q.T
    r = np.stack([  # the rotation of a unit quaternion (x y z w), written out
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], 1)  # fmt: skip
    got = quaternions(r)
    same = np.abs(np.einsum("gi,gi->g", got, q))  # q and -q are the same rotation
    np.testing.assert_allclose(same, 1.0, atol=1e-9)


def test_every_file_says_metres_and_the_drawing_unit(jaw_plan):
    conv = jaw_plan.poses((0, 0, 0), grasp_height=0.0).to_json()["conventions"]
    assert conv["units"].startswith("metres") and conv["drawing_units"] == "mm"
    assert conv["metres_per_unit"] == 0.001 and conv["max_opening"] == pytest.approx(0.06)


def test_least_friction_zero_is_shown_as_needing_some(tmp_path, capsys):
    """Jaws on parallel faces close at every mu > 0, not at 0: printed 0+, stored as 0."""
    rect = tmp_path / "rect.wkt"
    rect.write_text("POLYGON ((-50 -20, 50 -20, 50 20, -50 20, -50 -20))")
    assert run_cli(["plan", rect, "--gripper", "jaw", "--max-opening", 60, "--top", 1]) == 0
    row = capsys.readouterr().out.splitlines()[-1]
    assert row.split("]")[1].split()[2] == "0+"  # epsilon, eps_linf, min_mu
    plan = pg.plan(pg.load(RECT), gripper=pg.ParallelJaw(max_opening=60), fingers=2, top=1)
    assert plan.grasps.min_friction[0] == 0 and plan.to_json()["grasps"][0]["min_friction"] == 0
    # four frictionless fingers on a square close at mu = 0 itself: printed 0
    square = pg.load([(0, 0), (40, 0), (40, 40), (0, 40)])
    four = pg.plan(square, fingers=4, mu=0.0, count=8, top=1)
    from planargrasp._records import least_friction_text

    g = four.grasps
    assert least_friction_text(g.min_friction[0], g.points[0], g.normals[0]) == "0"


def test_golden_graspnet_row(jaw_plan, tmp_path):
    """GraspNet's frame: x = approach, y = closing, z = -tool x (right-handed).

    With the golden grasp's tool axes x = (c30, s30, 0), y = (s30, -c30, 0), z = (0, 0, -1),
    R = [z, y, -x] = [[0, s30, -c30], [0, -c30, -s30], [-1, 0, 0]]; t is the TCP (0.5, 0.2,
    0.76); width the opening 0.04 m; height the 10 mm pad; depth the grasp height 0.01 m (the
    fingers end on the surface); score the grasp's epsilon; object id -1.
    """
    from planargrasp.exports import graspnet_rows

    poses = jaw_plan.poses((0.5, 0.2, 30.0, 0.75), grasp_height=0.01)
    row = graspnet_rows(poses, jaw_plan.grasps.epsilon, pad_width=0.01)[0]
    r = [[0, S30, -C30], [0, -C30, -S30], [-1, 0, 0]]
    expect = [jaw_plan.grasps.epsilon[0], 0.04, 0.01, 0.01, *np.ravel(r), 0.5, 0.2, 0.76, -1]
    np.testing.assert_allclose(row, expect, atol=1e-12)
    assert math.isclose(np.linalg.det(np.reshape(row[4:13], (3, 3))), 1.0)
    rect = tmp_path / "rect.wkt"
    rect.write_text("POLYGON ((-50 -20, 50 -20, 50 20, -50 20, -50 -20))")
    out = tmp_path / "g.npy"
    argv = ["plan", rect, "--source-units", "mm", "--gripper", "jaw", "--max-opening", 60,
            "--pad-width", 10, "--top", 1, "--part-pose", 0.5, 0.2, 30, "--surface-z", 0.75,
            "--grasp-height", 0.01, "--export", "graspnet", out]  # fmt: skip
    assert run_cli(argv) == 0
    np.testing.assert_allclose(np.load(out)[0], expect, atol=1e-12)
    points = pg.plan(pg.load(RECT, source_units="mm"), fingers=3, count=12, top=1)
    with pytest.raises(InputError, match="parallel-jaw format"):
        graspnet_rows(points.poses((0, 0, 0), grasp_height=0.0), points.grasps.epsilon)


def test_the_grasp_picture_says_0_plus(jaw_plan):
    fig = jaw_plan.plot(0)
    texts = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts]
    assert "least μ for closure = 0+" in texts


def test_the_yaw_reference_is_refused_for_other_hands():
    plan = pg.plan(pg.load(RECT, source_units="mm"), fingers=3, count=12, top=1)
    with pytest.raises(InputError, match="applies only to a parallel jaw"):
        plan.poses((0, 0, 0), grasp_height=0.0, yaw_reference_deg=45)
    assert len(plan.poses((0, 0, 0), grasp_height=0.0, face_down=True, tcp_offset=0.1)) == 1


def test_plan_refuses_an_export_it_cannot_make_before_planning(tmp_path, monkeypatch, capsys):
    """A unitless part, GraspNet for point fingers, a bad length: refused, the search never run."""
    import planargrasp.planner

    def never(*args, **kwargs):
        raise AssertionError("planned before refusing")

    monkeypatch.setattr(planargrasp.planner, "plan", never)
    rect = tmp_path / "rect.wkt"
    rect.write_text("POLYGON ((-50 -20, 50 -20, 50 20, -50 20, -50 -20))")
    out = tmp_path / "x.npy"
    cases = {
        "states no unit": [rect, "--export", "poses", out],
        "parallel-jaw format": [rect, "--source-units", "mm", "--export", "graspnet", out],
        "--approach-distance: expected": [rect, "--source-units", "mm", "--export", "poses",
                                          out, "--approach-distance", -1],
        "--yaw-reference": [rect, "--source-units", "mm", "--export", "poses", out,
                            "--yaw-reference", 5],
        "expected a .npy file": [rect, "--source-units", "mm", "--gripper", "jaw",
                                 "--max-opening", 60, "--export", "graspnet", tmp_path / "x.csv"],
    }  # fmt: skip
    for said, argv in cases.items():
        assert run_cli(["plan", *argv, "--grasp-height", 0.01]) == 1
        err = capsys.readouterr().err
        assert said in err and err.count("\n") == 1, (said, err)
    assert not out.exists()
