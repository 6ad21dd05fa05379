"""planargrasp: exact force-closure grasp synthesis for 2D part outlines.

The pipeline, one module per stage: :mod:`~planargrasp.shape` (load, validate) ->
:mod:`~planargrasp.contacts` (sample points and inward normals) ->
:mod:`~planargrasp.candidates` (m-finger contact sets, in chunks) ->
:mod:`~planargrasp.closure` (exact test, margins) -> :mod:`~planargrasp.ranking` (top grasps),
with the hand's limits from :mod:`~planargrasp.grippers` and what it must hold from
:mod:`~planargrasp.tasks`,
composed by :mod:`~planargrasp.planner` with the options of :mod:`~planargrasp.params`, giving
the carriers of :mod:`~planargrasp.results`; then plots, reports and databases.
"""

from planargrasp import errors
from planargrasp._version import __version__
from planargrasp.closure import epsilon, force_closure, min_friction, resists
from planargrasp.contacts import Contacts, boundary_distance, sample_contacts
from planargrasp.errors import PlanarGraspError
from planargrasp.grippers import Fingertips, ParallelJaw, load_gripper
from planargrasp.params import PlanParams, RunOptions
from planargrasp.planner import plan
from planargrasp.poses import GraspPoses, PartPose, grasp_poses
from planargrasp.results import Grasps, Plan, SearchStats
from planargrasp.robust import closure_probability, contact_regions
from planargrasp.shape import Shape, load
from planargrasp.tasks import Load, Task, task_answers

__all__ = [
    "Contacts",
    "Fingertips",
    "GraspPoses",
    "Grasps",
    "Load",
    "ParallelJaw",
    "PartPose",
    "Plan",
    "PlanParams",
    "PlanarGraspError",
    "RunOptions",
    "SearchStats",
    "Shape",
    "Task",
    "__version__",
    "boundary_distance",
    "closure_probability",
    "contact_regions",
    "epsilon",
    "errors",
    "force_closure",
    "grasp_poses",
    "load",
    "load_gripper",
    "min_friction",
    "plan",
    "resists",
    "sample_contacts",
    "task_answers",
]
