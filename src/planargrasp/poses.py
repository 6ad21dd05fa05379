"""From a plan to a robot: the gripper's poses in the world frame, in metres.

Conventions (the same in every export, stated in :data:`POSE_CONVENTIONS`; REP-103 style):

- Lengths in **metres**, angles in radians in matrices and messages (degrees only in the
  arguments named ``*_deg``), quaternions in the order **x y z w**.
- The **part frame** is the drawing's own frame (its origin and axes, the drawing's units
  turned into metres), lying in the xy plane of the part pose: ``part_pose`` is the 4 x 4
  transform ``T_world_part``, or ``(x, y, yaw_deg)`` on a surface at height ``surface_z``.
  With ``face_down`` the part lies flipped, its drawing seen from below: the outline is
  mirrored across the part frame's x axis (``y -> -y``), not rotated. A mirror keeps force
  closure and every margin (the torques change sign together), so the plan's grasps hold.
- The **tool frame** (the tool centre point, TCP) of a grasp: origin between the fingers at
  ``grasp_height`` above the surface; **z = approach** (top-down: the world's -z), **y =
  closing** (a parallel jaw's axis, jaw A towards jaw B), **x = y cross z**.
- A parallel jaw at ``theta`` and at ``theta + 180 deg`` is the same grasp. Of the two, the
  pose whose tool x axis has the world yaw nearest ``yaw_reference_deg`` is returned
  (``flipped`` says when that is ``theta + 180 deg``). This is the wrist flip that half of the
  grasps of other planners need.
- Fingertip and point-finger hands: the TCP is at the centroid of the fingertip centres (of
  the contacts for point fingers), z the approach, x towards the first finger; every finger's
  position in the world is given (the same lift for all: no inverse kinematics).
- ``pre_grasp``: the TCP moved back along its approach by ``approach_distance``;
  ``retreat``: the TCP lifted along the world's +z by ``retreat_distance``. ``link``: the pose
  of the link the robot moves (MoveIt's ``grasp_pose``), the TCP moved back along its z by
  ``tcp_offset``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planargrasp._arrays import readonly
from planargrasp._checks import is_real
from planargrasp._rotations import quaternions
from planargrasp.errors import InputError
from planargrasp.exports import moveit_grasps

__all__ = [
    "POSE_CONVENTIONS",
    "GraspPoses",
    "PartPose",
    "check_poses",
    "grasp_poses",
    "quaternions",
]

#: The conventions of every pose and export, written into each file.
POSE_CONVENTIONS = {
    "units": "metres; radians in matrices and messages",
    "quaternion_order": "x y z w",
    "part_frame": "the drawing's frame in metres; face_down mirrors y",
    "tool_frame": "z = approach (top-down: world -z), y = closing (jaw A to jaw B), x = y cross z",
    "tcp": "between the fingers at grasp_height above the surface",
    "jaw_yaw_rule": "theta or theta + 180 deg, whichever puts tool x nearest yaw_reference",
    "pre_grasp": "TCP moved back along its approach by approach_distance",
    "retreat": "TCP lifted along world +z by retreat_distance",
    "link": "TCP moved back along tool z by tcp_offset (MoveIt's grasp_pose)",
}


@dataclass(frozen=True, eq=False)
class PartPose:
    """Where a part lies: ``T_world_part (4, 4)`` in metres, and whether it lies face down.

    Build it with :meth:`on_surface` or from a 4 x 4 transform.

    Examples
    --------
    >>> pose = PartPose.on_surface(0.5, 0.2, 90.0, surface_z=0.75)
    >>> np.round(pose.matrix @ [0.1, 0.0, 0.0, 1.0], 12).tolist()
    [0.5, 0.3, 0.75, 1.0]
    """

    matrix: np.ndarray
    face_down: bool = False

    def __post_init__(self):
        try:
            m = np.asarray(self.matrix, dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                f"part_pose: expected a 4 x 4 transform, got {self.matrix!r}"
            ) from None
        if m.shape != (4, 4) or not np.isfinite(m).all():
            raise InputError(f"part_pose: expected a finite 4 x 4 transform, got shape {m.shape}")
        r = m[:3, :3]
        if not (
            np.allclose(r.T @ r, np.eye(3), atol=1e-9)
            and np.allclose(m[3], [0, 0, 0, 1])
            and np.linalg.det(r) > 0
        ):
            raise InputError("part_pose: the rotation part must be a rotation (orthonormal, det 1)")
        if not isinstance(self.face_down, bool | np.bool_):
            raise InputError(f"face_down: expected True or False, got {self.face_down!r}")
        object.__setattr__(self, "matrix", readonly(m, float))
        object.__setattr__(self, "face_down", bool(self.face_down))

    @classmethod
    def on_surface(
        cls,
        x: float,
        y: float,
        yaw_deg: float = 0.0,
        *,
        surface_z: float = 0.0,
        face_down: bool = False,
    ) -> PartPose:
        """Return the pose of a part at ``(x, y)`` metres, turned by ``yaw_deg`` about +z."""
        for name, v in (("x", x), ("y", y), ("yaw_deg", yaw_deg), ("surface_z", surface_z)):
            if not (is_real(v) and math.isfinite(v)):
                raise InputError(f"part_pose: {name} must be a finite number, got {v!r}")
        a = math.radians(yaw_deg)
        c, s = math.cos(a), math.sin(a)
        m = np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, surface_z], [0, 0, 0, 1]], float)
        return cls(m, face_down)


@dataclass(frozen=True, eq=False)
class GraspPoses:
    """The robot's poses of a plan's grasps (see the module's conventions).

    Attributes
    ----------
    tcp, pre_grasp, retreat, link : (G, 4, 4) float
        World transforms of the tool frame at the grasp, before it, after it, and of the link
        the robot moves.
    fingers : (G, m, 3) float
        Every finger's position in the world (fingertip centres, jaw contacts or contacts).
    opening : (G,) float or None
        A parallel jaw's opening in metres.
    flipped : (G,) bool
        Whether a jaw grasp is returned at ``theta + 180 deg`` (the yaw rule).
    wrist_yaw : (G,) float
        World yaw of the tool x axis, radians.
    conventions : dict
        :data:`POSE_CONVENTIONS` and the arguments that made these poses.
    """

    tcp: np.ndarray
    pre_grasp: np.ndarray
    retreat: np.ndarray
    link: np.ndarray
    fingers: np.ndarray
    opening: np.ndarray | None
    flipped: np.ndarray
    wrist_yaw: np.ndarray
    conventions: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.tcp)

    def to_json(self) -> dict:
        """Return the poses as JSON: per grasp the 4 x 4s and position + quaternion (x y z w)."""
        q = {k: quaternions(getattr(self, k)) for k in ("tcp", "pre_grasp", "retreat", "link")}
        grasps = []
        for g in range(len(self)):
            rec = {
                "rank": g + 1,
                "flipped": bool(self.flipped[g]),
                "wrist_yaw_deg": math.degrees(float(self.wrist_yaw[g])),
                "fingers": self.fingers[g].tolist(),
            }
            if self.opening is not None:
                rec["opening"] = float(self.opening[g])
            for k in q:
                m = getattr(self, k)[g]
                rec[k] = {
                    "matrix": m.tolist(),
                    "position": m[:3, 3].tolist(),
                    "orientation": q[k][g].tolist(),
                }
            grasps.append(rec)
        return {
            "schema": "planargrasp.poses/1",
            "conventions": dict(self.conventions),
            "grasps": grasps,
        }

    def to_moveit(self, **options) -> dict:
        """Return ``{"conventions", "grasps"}``: ROS 2 ``moveit_msgs/msg/Grasp`` fields per grasp.

        Each grasp holds exactly the message's fields, plus the key ``"planargrasp"`` with what
        the message has no field for (remove it, then ``set_message_fields(Grasp(), grasp)``).
        The options (``frame_id``, ``joint_names``, ``open_positions``, ``closed_positions``,
        ``quality``, ``extras``) are those of :func:`planargrasp.exports.moveit_grasps`.
        """
        return moveit_grasps(self, **options)


def grasp_poses(
    plan,
    part_pose: PartPose,
    *,
    grasp_height: float,
    tcp_offset: float = 0.0,
    approach_distance: float = 0.1,
    retreat_distance: float = 0.1,
    yaw_reference_deg: float = 0.0,
    scale: float | None = None,
) -> GraspPoses:
    """Return the top-down poses of a plan's grasps in the world (see the module notes).

    Parameters
    ----------
    plan : Plan
        A plan of a shape (its units give the scale to metres).
    part_pose : PartPose
        Where the part lies (its drawing frame in the world, and which face is down).
    grasp_height : float
        Height of the TCP above the surface, metres (for example half the part's thickness).
    tcp_offset : float, default 0
        From the TCP back along the approach to the link the robot moves, metres.
    approach_distance, retreat_distance : float, default 0.1
        Metres of the pre-grasp approach and of the lift after the grasp.
    yaw_reference_deg : float, default 0
        A jaw grasp takes the one of theta, theta + 180 deg whose tool x axis is nearest this
        world yaw.
    scale : float, optional
        Metres per drawing unit, for a part whose units are unknown (else refused).
    """
    if not isinstance(part_pose, PartPose):
        raise InputError(f"part_pose: expected a PartPose, got {type(part_pose).__name__}")
    if plan.shape is None:
        raise InputError("plan: poses need a plan of a shape (its units give metres)")
    k = check_poses(
        plan.shape,
        plan.params.gripper if plan.grasps.jaw_center is not None else None,
        grasp_height=grasp_height,
        tcp_offset=tcp_offset,
        approach_distance=approach_distance,
        retreat_distance=retreat_distance,
        yaw_reference_deg=yaw_reference_deg,
        scale=scale,
    )
    g = plan.grasps
    mirror = np.array([1.0, -1.0 if part_pose.face_down else 1.0])
    t = part_pose.matrix
    z_tool = -t[:3, 2]  # approach: down, into the part's plane

    def world(xy):  # drawing coordinates (..., 2) -> world points (..., 3) at grasp height
        p = np.concatenate([xy * mirror * k, np.full(xy.shape[:-1] + (1,), grasp_height)], -1)
        return p @ t[:3, :3].T + t[:3, 3]

    def direction(v):  # drawing directions (..., 2) -> world directions (..., 3)
        d = np.concatenate([v * mirror, np.zeros(v.shape[:-1] + (1,))], -1) @ t[:3, :3].T
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    if g.jaw_center is not None:
        centre = world(np.asarray(g.jaw_center, dtype=float))
        u = np.stack([np.cos(g.jaw_theta), np.sin(g.jaw_theta)], -1)
        y_tool = direction(u)
        fingers = world(g.points.reshape(len(g), -1, 2))
        opening = np.asarray(g.jaw_opening, dtype=float) * k
    else:
        tips = g.points if g.tip_centers is None else g.tip_centers
        fingers = world(np.asarray(tips, dtype=float))
        centre = fingers.mean(axis=1) if len(g) else np.zeros((0, 3))
        to_first = fingers[:, 0] - centre if len(g) else np.zeros((0, 3))
        to_first -= (to_first @ z_tool)[:, None] * z_tool  # in the plane of the tool's x, y
        x_first = _unit_or(to_first, direction(np.array([1.0, 0.0]))[None])
        y_tool = np.cross(z_tool, x_first)
        opening = None
    flipped = np.zeros(len(g), dtype=bool)
    x_tool = np.cross(y_tool, z_tool)
    if g.jaw_center is not None:  # theta or theta + 180 deg: tool x nearest the reference yaw
        ref = math.radians(yaw_reference_deg)
        yaw = np.arctan2(x_tool[:, 1], x_tool[:, 0])
        flipped = np.abs(_wrap(yaw - ref)) > np.abs(_wrap(yaw + np.pi - ref))
        y_tool = np.where(flipped[:, None], -y_tool, y_tool)
        x_tool = np.cross(y_tool, z_tool)
    tcp = _frames(x_tool, y_tool, np.broadcast_to(z_tool, x_tool.shape), centre)
    return GraspPoses(
        tcp=readonly(tcp, float),
        pre_grasp=readonly(_moved(tcp, -approach_distance * z_tool), float),
        retreat=readonly(_moved(tcp, retreat_distance * t[:3, 2]), float),
        link=readonly(_moved(tcp, -tcp_offset * tcp[:, :3, 2]), float),
        fingers=readonly(fingers, float),
        opening=None if opening is None else readonly(opening, float),
        flipped=readonly(flipped, bool),
        wrist_yaw=readonly(np.arctan2(x_tool[:, 1], x_tool[:, 0]), float),
        conventions={
            **POSE_CONVENTIONS,
            "part_pose": t.tolist(),
            "face_down": part_pose.face_down,
            "grasp_height": float(grasp_height),
            "tcp_offset": float(tcp_offset),
            "approach_distance": float(approach_distance),
            "retreat_distance": float(retreat_distance),
            "yaw_reference_deg": float(yaw_reference_deg),
            "metres_per_unit": k,
            "drawing_units": plan.shape.units,
            "max_opening": _max_opening(plan, k),
            "descent_opening": _max_opening(plan, k, "descent_opening"),
        },
    )


def check_poses(
    shape,
    gripper=None,
    *,
    grasp_height: float,
    tcp_offset: float = 0.0,
    approach_distance: float = 0.1,
    retreat_distance: float = 0.1,
    yaw_reference_deg: float = 0.0,
    scale: float | None = None,
) -> float:
    """Refuse pose options that cannot give poses, before any planning; return metres per unit.

    :func:`grasp_poses` makes the same checks, so a caller that checks first (the command
    line, before it plans) refuses exactly what ``grasp_poses`` would refuse afterwards.

    Parameters
    ----------
    shape : Shape
        The part (its units give the scale to metres).
    gripper : Fingertips or ParallelJaw, optional
        The hand of the plan; ``yaw_reference_deg`` needs a parallel jaw.
    grasp_height, tcp_offset, approach_distance, retreat_distance, yaw_reference_deg, scale
        As in :func:`grasp_poses`.

    Returns
    -------
    float
        Metres per drawing unit.

    Raises
    ------
    InputError
        A bad number, a unitless part without ``scale``, a contradicting ``scale``, or a yaw
        reference for a hand that has no wrist flip.
    """
    for name, v, low in (
        ("grasp_height", grasp_height, -math.inf),
        ("tcp_offset", tcp_offset, 0),
        ("approach_distance", approach_distance, 0),
        ("retreat_distance", retreat_distance, 0),
        ("yaw_reference_deg", yaw_reference_deg, -math.inf),
    ):
        if not (is_real(v) and math.isfinite(v) and v >= low):
            what = "a finite number" if low == -math.inf else "a finite length >= 0"
            raise InputError(f"{name}: expected {what} (metres or degrees), got {v!r}")
    k = _metres_per_unit(shape, scale)
    if getattr(gripper, "kind", None) != "parallel_jaw" and yaw_reference_deg != 0:
        raise InputError(
            "yaw_reference_deg (--yaw-reference): applies only to a parallel jaw (it chooses "
            "theta or theta + 180 deg); leave it out"
        )
    return k


def _metres_per_unit(shape, scale) -> float:
    if scale is not None:
        if not (is_real(scale) and math.isfinite(scale) and scale > 0):
            raise InputError(f"scale: expected metres per drawing unit > 0, got {scale!r}")
        if shape.mm_per_unit is not None and not math.isclose(scale, shape.mm_per_unit / 1000):
            raise InputError(
                f"scale: {scale:g} m per unit, but {shape.name} is in {shape.units} "
                f"({shape.mm_per_unit / 1000:g} m per unit); leave scale out"
            )
        return float(scale)
    if shape.mm_per_unit is None:
        raise InputError(
            f"{shape.name}: its drawing states no unit, so its size in metres is unknown; load "
            "it with source_units= (--source-units) or give scale= (metres per unit)"
        )
    return shape.mm_per_unit / 1000.0


def _max_opening(plan, k, name="max_opening"):
    """Return a parallel jaw's largest opening (or another of its widths) in metres.

    None for other hands. ``descent_opening``: its opening before the grasp (``max_opening``,
    or the closed jaws for internal grasps).
    """
    width = getattr(plan.params.gripper, name, None)
    return None if width is None else float(width) * k


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def _unit_or(v, fallback):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > 1e-12, v / np.where(n > 0, n, 1), fallback)


def _frames(x, y, z, origin):
    out = np.zeros((len(x), 4, 4))
    out[:, :3, 0], out[:, :3, 1], out[:, :3, 2], out[:, :3, 3] = x, y, z, origin
    out[:, 3, 3] = 1.0
    return out


def _moved(frames, offset):
    out = np.array(frames)
    out[:, :3, 3] += offset
    return out
