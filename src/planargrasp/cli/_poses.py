"""The robot-pose flags shared by ``plan``, ``db top`` and ``db export``: one definition.

:func:`add_pose_options` adds the ``robot poses`` group to a parser; :func:`pose_request`
reads it back into one :class:`PoseRequest` (or None without ``--export``), refusing a pose
flag without ``--export`` and every flag value it can check without a part; the request's
:meth:`~PoseRequest.check` refuses, before any planning, what needs the part and the hand
(a part without a unit, a yaw reference or GraspNet for a hand that is not a jaw);
:meth:`~PoseRequest.write` writes one plan's export.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from planargrasp.cli import _options as options
from planargrasp.errors import InputError

#: The robot-pose flags, each with its option of :meth:`planargrasp.Plan.poses` (None: not one).
POSE_FLAGS = {"part_pose": None, "surface_z": None, "grasp_height": "grasp_height",
              "tcp_offset": "tcp_offset", "approach_distance": "approach_distance",
              "retreat_distance": "retreat_distance", "yaw_reference": "yaw_reference_deg",
              "face_down": "face_down", "frame_id": None, "joint_names": None,
              "part_poses": None}  # fmt: skip

#: The file suffix of each export format (one file per plan in ``db export``).
SUFFIXES = {"moveit": ".json", "poses": ".json", "poses-csv": ".csv", "graspnet": ".npy"}


def add_pose_options(p, *, out: str = "OUT", out_help: str = "", per_part: bool = False) -> None:
    """Add the ``robot poses`` group: where the part lies, and the export of the gripper's poses.

    Parameters
    ----------
    p : argparse.ArgumentParser
    out : str
        The metavar of the export's destination.
    out_help : str
        What the destination is, appended to the help of ``--export``.
    per_part : bool
        Also ``--part-poses FILE``: each part's own pose (``db export``, many parts).
    """
    g = p.add_argument_group(
        "robot poses",
        "the gripper's poses in the world, in metres (see planargrasp.poses for the frames: "
        "tool z = approach, y = closing, x = y cross z; quaternions x y z w)",
    )
    g.add_argument("--export", nargs=2, metavar=("FORMAT", out),
                   help="write the grasps' poses: FORMAT moveit (ROS 2 moveit_msgs/Grasp "
                   "fields, JSON), poses (4 x 4s and quaternions, JSON), poses-csv, or "
                   "graspnet (a jaw's GraspGroup rows, .npy)" + out_help)  # fmt: skip
    g.add_argument("--part-pose", nargs=3, type=float, metavar=("X", "Y", "YAW"),
                   help="the part's drawing frame on the surface: x, y in metres, yaw in "
                   "degrees (default 0 0 0)")  # fmt: skip
    if per_part:
        g.add_argument("--part-poses", metavar="FILE",
                       help="each part's pose: a CSV with columns part,x,y,yaw[,surface_z] or a "
                       "JSON object {part: [x, y, yaw] or [x, y, yaw, surface_z]} (metres, "
                       "degrees; part = a name or key as `db parts` lists them); a part it does "
                       "not list lies at --part-pose, which must then be given")  # fmt: skip
    g.add_argument("--surface-z", type=float, metavar="Z", help="the surface height, metres")
    g.add_argument("--grasp-height", type=float, metavar="H",
                   help="the tool centre point's height above the surface, metres (needed "
                   "with --export)")  # fmt: skip
    g.add_argument(
        "--tcp-offset",
        type=float,
        metavar="D",
        help="from the tool centre point back to the link the robot moves, metres",
    )
    g.add_argument(
        "--approach-distance",
        type=float,
        metavar="D",
        help="pre-grasp distance along the approach, metres (default 0.1)",
    )
    g.add_argument(
        "--retreat-distance",
        type=float,
        metavar="D",
        help="lift after the grasp, metres (default 0.1)",
    )
    g.add_argument("--yaw-reference", type=float, metavar="DEG",
                   help="a jaw grasp takes theta or theta + 180 deg, whichever turns the tool's "
                   "x axis nearest this world yaw (default 0: the world x axis)")  # fmt: skip
    g.add_argument(
        "--face-down",
        action="store_true",
        help="the part lies flipped (its drawing seen from below: mirrored)",
    )
    g.add_argument("--frame-id", metavar="FRAME", help="the world frame's name (default world)")
    g.add_argument(
        "--joint-names",
        nargs="+",
        metavar="JOINT",
        help="the hand's joints, for the MoveIt postures",
    )


@dataclass(frozen=True)
class PoseRequest:
    """The export the pose flags ask for: format, destination and :meth:`Plan.poses` options."""

    fmt: str
    out: str
    part_pose: tuple
    grasp_height: float
    options: dict = field(default_factory=dict)
    frame_id: str = "world"
    joint_names: tuple = ()

    def check(self, shape, gripper, where: str = "") -> None:
        """Refuse, before any planning, an export this part and this hand cannot have.

        Parameters
        ----------
        shape : Shape
        gripper : Fingertips, ParallelJaw or None
            The hand of the plan (``PlanParams.gripper``).
        where : str
            How to give the part its unit, for the message (default: ``--source-units``).
        """
        from planargrasp.poses import PartPose, check_poses

        if self.fmt == "graspnet" and getattr(gripper, "kind", None) != "parallel_jaw":
            raise InputError(
                "--export graspnet: a parallel-jaw format (GraspGroup rows); this plan is not "
                "for a parallel jaw (--gripper jaw)"
            )
        x, y, yaw, z = self.part_pose
        PartPose.on_surface(x, y, yaw, surface_z=z)
        kw = {k: v for k, v in self.options.items() if k != "face_down"}
        try:
            check_poses(shape, gripper, grasp_height=self.grasp_height, **kw)
        except InputError as exc:
            if shape.mm_per_unit is None and "states no unit" in str(exc):
                how = where or "load it with --source-units UNIT"
                raise InputError(
                    f"--export: {shape.name}: its drawing states no unit, so its size in "
                    f"metres is unknown; {how}"
                ) from None
            raise InputError(_flagged(exc)) from None

    def write(self, plan, out=None) -> str | None:
        """Write the export of one plan to ``out`` (default the request's); return what to say."""
        from planargrasp.exports import plan_export

        out = self.out if out is None else out
        request = dict(self.options)
        poses = plan.poses(self.part_pose, grasp_height=self.grasp_height, **request)
        text = plan_export(plan, poses, self.fmt, joint_names=self.joint_names,
                           frame_id=self.frame_id)  # fmt: skip
        if not isinstance(text, str):  # GraspNet rows: an .npy file
            return _write_npy(out, text)
        return options.write_text(out, text, "--export")


def _flagged(exc) -> str:
    """``grasp_height: ...`` as ``--grasp-height: ...`` (the flag, not the option)."""
    name, sep, rest = str(exc).partition(": ")
    flags = {v: k for k, v in POSE_FLAGS.items() if v is not None}
    if sep and name in flags:
        return f"--{flags[name].replace('_', '-')}: {rest}"
    return f"--export: {exc}"


def pose_request(args, *, stdout: bool = True) -> PoseRequest | None:
    """Return the export the pose flags ask for (None without ``--export``).

    Refuses a pose flag without ``--export``, an unknown format, a missing ``--grasp-height``
    and a GraspNet destination that is not an ``.npy`` file, all before any work.

    Parameters
    ----------
    args : argparse.Namespace
    stdout : bool
        Whether the destination may be ``-`` (standard output).
    """
    given = [k for k in POSE_FLAGS if getattr(args, k, None) not in (None, False)]
    if args.export is None:
        if given:
            flag = "--" + given[0].replace("_", "-")
            raise InputError(f"{flag}: applies only with --export FORMAT OUT (the robot's poses)")
        return None
    from planargrasp.exports import EXPORT_FORMATS

    fmt, out = args.export
    if fmt not in EXPORT_FORMATS:
        raise InputError(f"--export: expected a format of {', '.join(EXPORT_FORMATS)}, got {fmt!r}")
    if args.grasp_height is None:
        raise InputError("--grasp-height: needed with --export (the tool's height above the "
                         "surface, metres)")  # fmt: skip
    if out == "-" and (fmt == "graspnet" or not stdout):
        what = "an .npy file" if fmt == "graspnet" else "a folder"
        raise InputError(f"--export {fmt}: {what}, not stdout")
    if stdout and fmt == "graspnet" and Path(out).suffix != ".npy":
        raise InputError(f"--export graspnet: {out}: expected a .npy file name")
    x, y, yaw = args.part_pose or (0.0, 0.0, 0.0)
    kw = {
        v: getattr(args, k)
        for k, v in POSE_FLAGS.items()
        if v is not None and v != "grasp_height" and getattr(args, k) not in (None, False)
    }
    return PoseRequest(fmt, out, (x, y, yaw, args.surface_z or 0.0), args.grasp_height, kw,
                       args.frame_id or "world", tuple(args.joint_names or ()))  # fmt: skip


def read_part_poses(path, surface_z: float) -> dict:
    """Read ``--part-poses FILE``: ``{part name or key: (x, y, yaw, surface_z)}``.

    Parameters
    ----------
    path : str
        A ``.csv`` (header ``part,x,y,yaw`` and optionally ``surface_z``) or ``.json`` file.
    surface_z : float
        The surface height of the entries that give none (``--surface-z``, default 0).

    Returns
    -------
    dict
    """
    import csv
    import json
    import math

    flag = f"--part-poses {path}"
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{flag}: cannot read it ({exc})") from None
    entries = []
    if Path(path).suffix.lower() == ".json":
        try:
            data = json.loads(text)
        except ValueError as exc:
            raise InputError(f"{flag}: not JSON ({exc})") from None
        if not isinstance(data, dict):
            raise InputError(f"{flag}: expected an object {{part: [x, y, yaw]}}")
        entries = [(str(k), v, k) for k, v in data.items()]
    else:
        rows = list(csv.DictReader(text.splitlines()))
        cols = set(rows[0]) if rows else set()
        if not {"part", "x", "y", "yaw"} <= cols:
            raise InputError(f"{flag}: expected the columns part,x,y,yaw[,surface_z]")
        for k, r in enumerate(rows, 2):
            vals = [r["x"], r["y"], r["yaw"]] + ([r["surface_z"]] if r.get("surface_z") else [])
            entries.append((r["part"], vals, f"line {k}"))
    out = {}
    for name, vals, where in entries:
        try:
            nums = [float(v) for v in vals]
        except (TypeError, ValueError):
            nums = []
        if len(nums) not in (3, 4) or not all(math.isfinite(v) for v in nums):
            raise InputError(f"{flag}: {where}: expected x, y, yaw[, surface_z] as numbers, "
                             f"got {vals!r}")  # fmt: skip
        if name in out:
            raise InputError(f"{flag}: part {name!r} is listed twice")
        out[name] = (*nums[:3], nums[3] if len(nums) == 4 else surface_z)
    return out


def _write_npy(path, rows):
    """Write GraspNet rows as ``.npy`` (whole, through a temporary file); return the line."""
    import numpy as np

    out = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(dir=out.parent if str(out.parent) else ".", suffix=".npy")
        with os.fdopen(fd, "wb") as f:
            np.save(f, rows)
        os.replace(tmp, out)
    except OSError as exc:
        raise InputError(f"--export: cannot write {out} ({exc})") from None
    return f"wrote {out}"
