"""Exports robots load: ROS 2 ``moveit_msgs/msg/Grasp`` fields and plain pose files.

Each file holds a conventions block (:data:`planargrasp.poses.POSE_CONVENTIONS`, the frame,
the planner's version and the plan's parameter key) and one entry per grasp. A MoveIt grasp
has exactly the message's fields, plus the key ``"planargrasp"`` for what the message has no
field for (margins, tolerance, probability of closure, contacts); a ROS 2 node removes that
key and fills a real message::

    import json
    from moveit_msgs.msg import Grasp
    from rosidl_runtime_py.set_message import set_message_fields

    grasps = []
    for fields in json.load(open("grasps.json"))["grasps"]:
        fields.pop("planargrasp")
        msg = Grasp()
        set_message_fields(msg, fields)
        grasps.append(msg)
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from planargrasp import _records
from planargrasp._rotations import quaternions
from planargrasp._version import __version__
from planargrasp.errors import InputError

__all__ = ["EXPORT_FORMATS", "graspnet_rows", "moveit_grasps", "plan_export", "poses_csv"]

#: The export formats of ``planargrasp plan --export FORMAT FILE``.
EXPORT_FORMATS = ("moveit", "poses", "poses-csv", "graspnet")


def _header(frame_id):
    return {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id}


def _pose(m, q):
    return {
        "position": dict(zip("xyz", map(float, m[:3, 3]), strict=True)),
        "orientation": dict(zip("xyzw", map(float, q), strict=True)),
    }


def _posture(joint_names, positions):
    return {
        "header": _header(""),
        "joint_names": list(joint_names),
        "points": [
            {
                "positions": [float(v) for v in positions],
                "velocities": [],
                "accelerations": [],
                "effort": [],
                "time_from_start": {"sec": 1, "nanosec": 0},
            }
        ],
    }


def _translation(frame_id, vector, distance):
    return {
        "direction": {
            "header": _header(frame_id),
            "vector": dict(zip("xyz", map(float, vector), strict=True)),
        },
        "desired_distance": float(distance),
        "min_distance": float(distance) / 2,
    }


def _positions(given, default, g, joints, name):
    if given is None:
        return default
    a = np.asarray(given, dtype=float)
    a = np.broadcast_to(a, (g, a.shape[-1])) if a.ndim == 1 else a
    if a.shape != (g, len(joints)):
        raise InputError(
            f"{name}: expected {len(joints)} joint positions per grasp, got shape {np.shape(given)}"
        )
    return a


def moveit_grasps(
    poses,
    *,
    frame_id="world",
    joint_names=(),
    open_positions=None,
    closed_positions=None,
    quality=None,
    extras=None,
    max_contact_force=None,
) -> dict:
    """Return ``{"conventions", "grasps"}``: ROS 2 ``moveit_msgs/msg/Grasp`` fields per grasp.

    Parameters
    ----------
    poses : GraspPoses
        The grasps' poses (:meth:`planargrasp.Plan.poses`).
    frame_id : str
        The frame of every pose (the world frame of the part pose).
    joint_names : sequence of str
        The hand's joints (the postures' ``joint_names``).
    open_positions, closed_positions : (G, J) float or (J,) float, optional
        Joint positions of the pre-grasp and grasp postures (default: for one prismatic
        joint, half the opening of a jaw before the grasp, ``max_opening`` or for internal
        grasps the closed jaws, and at the grasp).
    quality : (G,) float, optional
        ``grasp_quality`` (default 0.0).
    extras : list of dict, optional
        Per grasp, what goes under ``"planargrasp"`` besides the poses' own facts.
    max_contact_force : (G,) float, optional
        MoveIt's ``max_contact_force`` in N (default 0.0, which disables it; a plan with a
        task gives the force each grasp needs, else the gripper's ``max_force``).
    """
    if not isinstance(frame_id, str) or not frame_id:
        raise InputError(f"frame_id: expected a frame name, got {frame_id!r}")
    joints = [str(j) for j in joint_names]
    g = len(poses)
    if poses.opening is not None and len(joints) <= 1:
        # one prismatic finger joint: half the opening, before the grasp (the jaw's max; for
        # internal grasps, the closed jaws) and at the grasp
        conv = poses.conventions
        wide = float(conv.get("descent_opening", conv.get("max_opening", 0.0)) or 0.0)
        open_default = np.full((g, len(joints)), wide / 2)
        closed_default = (poses.opening / 2)[:, None][:, : len(joints)]
    else:
        open_default = closed_default = np.zeros((g, len(joints)))
    opened = _positions(open_positions, open_default, g, joints, "open_positions")
    closed = _positions(closed_positions, closed_default, g, joints, "closed_positions")
    q_link = quaternions(poses.link)
    approach = [0.0, 0.0, 1.0]  # along the tool's own z, in the tool frame
    grasps = []
    for k in range(g):
        extra = {
            "rank": k + 1,
            "tcp": poses.tcp[k].tolist(),
            "flipped": bool(poses.flipped[k]),
            "fingers": poses.fingers[k].tolist(),
        }
        if poses.opening is not None:
            extra["opening"] = float(poses.opening[k])
        if extras is not None:
            extra.update(extras[k])
        grasps.append(
            {
                "id": f"grasp_{k + 1}",
                "pre_grasp_posture": _posture(joints, opened[k]),
                "grasp_posture": _posture(joints, closed[k]),
                "grasp_pose": {
                    "header": _header(frame_id),
                    "pose": _pose(poses.link[k], q_link[k]),
                },
                "grasp_quality": 0.0 if quality is None else float(quality[k]),
                "pre_grasp_approach": _translation(
                    "tool", approach, poses.conventions["approach_distance"]
                ),
                "post_grasp_retreat": _translation(
                    frame_id, [0.0, 0.0, 1.0], poses.conventions["retreat_distance"]
                ),
                "post_place_retreat": _translation(
                    "tool", [0.0, 0.0, -1.0], poses.conventions["retreat_distance"]
                ),
                "max_contact_force": 0.0
                if max_contact_force is None
                else float(max_contact_force[k]),
                "allowed_touch_objects": [],
                "planargrasp": extra,
            }
        )
    conventions = {
        **poses.conventions,
        "frame_id": frame_id,
        "planargrasp": __version__,
        "pre_grasp_approach_frame": "tool (its z axis is the approach)",
    }
    return {"schema": "planargrasp.moveit/1", "conventions": conventions, "grasps": grasps}


def graspnet_rows(poses, score, *, pad_width: float = 0.0, object_id: int = -1) -> np.ndarray:
    """Return the parallel-jaw grasps as graspnetAPI ``GraspGroup`` rows ``(G, 17)``.

    Columns ``score, width, height, depth, R (9, row-major), t (3), object_id``, metres.
    GraspNet's gripper frame has x = approach, y = closing and z along the fingers' height,
    so ``R = [tool z, tool y, -tool x]`` (columns; right-handed). ``t`` is the TCP; the
    fingers reach ``depth`` beyond it along the approach, and ``depth`` is the grasp height,
    so they end on the surface; ``height`` is the pad width (the pads' extent across the
    closing plane, along tool x), ``width`` the opening. ``GraspGroup().from_npy(path)``
    reads the file :func:`plan_export` writes.

    Parameters
    ----------
    poses : GraspPoses
        Of a parallel-jaw plan.
    score : (G,) float
        The grasp score column (the plan's epsilon in the command-line export).
    pad_width : float, default 0
        The jaw's pad width, metres.
    object_id : int, default -1
    """
    if poses.opening is None:
        raise InputError("graspnet: a parallel-jaw format; this plan is not for a parallel jaw")
    g = len(poses)
    tcp = poses.tcp
    r = np.stack([tcp[:, :3, 2], tcp[:, :3, 1], -tcp[:, :3, 0]], axis=-1)  # columns
    rows = np.empty((g, 17))
    rows[:, 0] = np.asarray(score, dtype=float)
    rows[:, 1] = poses.opening
    rows[:, 2] = float(pad_width)
    rows[:, 3] = float(poses.conventions["grasp_height"])
    rows[:, 4:13] = r.reshape(g, 9)
    rows[:, 13:16] = tcp[:, :3, 3]
    rows[:, 16] = object_id
    return rows


def poses_csv(poses) -> str:
    """Return one CSV row per grasp: rank, TCP position (m), quaternion (x y z w), opening."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(
        ["rank", "x", "y", "z", "qx", "qy", "qz", "qw", "opening", "flipped", "wrist_yaw_deg"]
    )
    q = quaternions(poses.tcp)
    for k in range(len(poses)):
        opening = "" if poses.opening is None else repr(float(poses.opening[k]))
        w.writerow(
            [
                k + 1,
                *map(repr, map(float, poses.tcp[k, :3, 3])),
                *map(repr, map(float, q[k])),
                opening,
                int(poses.flipped[k]),
                repr(math.degrees(poses.wrist_yaw[k])),
            ]
        )
    return out.getvalue()


def plan_export(plan, poses, fmt: str, *, joint_names=(), frame_id="world"):
    """Return one export of a plan's poses: JSON or CSV text, or GraspNet rows (an array)."""
    import json

    if fmt not in EXPORT_FORMATS:
        raise InputError(f"format: expected one of {', '.join(EXPORT_FORMATS)}, got {fmt!r}")
    if fmt == "poses-csv":
        return poses_csv(poses)
    if fmt == "graspnet":
        jaw = plan.params.gripper
        pad = float(getattr(jaw, "pad_width", 0.0)) * poses.conventions["metres_per_unit"]
        return graspnet_rows(poses, plan.grasps.epsilon, pad_width=pad)
    key = {"params_key": plan.params.key}
    if fmt == "poses":
        data = poses.to_json()
        data["conventions"].update(frame_id=frame_id, planargrasp=__version__, **key)
        return json.dumps(data, indent=1) + "\n"
    g = plan.grasps
    extras = [
        {
            "epsilon": float(g.epsilon[k]),
            "epsilon_linf": float(g.epsilon_linf[k]),
            "min_friction": float(g.min_friction[k]),
            **_robust_extras(g, k),
        }
        for k in range(len(g))
    ]
    data = moveit_grasps(
        poses,
        frame_id=frame_id,
        joint_names=joint_names,
        quality=np.asarray(g.epsilon, dtype=float),
        extras=extras,
        max_contact_force=_contact_force(plan),
    )
    data["conventions"].update(key)
    return json.dumps(data, indent=1) + "\n"


def _robust_extras(g, k: int) -> dict:
    """Grasp ``k``'s tolerance, certified region and probability of closure, when planned."""
    out = {}
    if g.tolerance is not None:
        out["tolerance"] = float(g.tolerance[k])
        if g.jaw_center is not None:
            out["jaw_region"] = _records.jaw_region_record(g.regions[k])
    if g.pfc is not None:
        out["pfc"] = float(g.pfc[k])
        out["pfc_ci"] = [float(v) for v in g.pfc_ci[k]]
    if g.required_force is not None:
        out["task"] = _records.task_record(g, k)
    return out


def _contact_force(plan) -> np.ndarray:
    """MoveIt's ``max_contact_force`` per grasp (N; 0 disables it).

    With a task: the force the grasp needs to hold it (finite), capped by nothing; else the
    gripper's ``max_force`` when it has one; else 0.
    """
    g = plan.grasps
    limit = getattr(plan.params.gripper, "max_force", None)
    out = np.full(len(g), 0.0 if limit is None else float(limit))
    if g.required_force is not None:
        req = np.asarray(g.required_force, dtype=float)
        out = np.where(np.isfinite(req), req, out)
    return out
