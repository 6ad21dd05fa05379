"""The results of a grasp search: :class:`Grasps`, :class:`SearchStats`, :class:`Plan`.

Frozen carriers with read-only arrays. Their JSON form (schema :data:`SCHEMA`) is the one
record format of :mod:`planargrasp._records`, shared with the grasp database and its exports.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from planargrasp import _records, closure
from planargrasp._arrays import FrozenMap, readonly
from planargrasp._version import __version__
from planargrasp.contacts import Contacts
from planargrasp.errors import InputError, PlanarGraspError
from planargrasp.params import PlanParams, RunOptions
from planargrasp.refine import Refined
from planargrasp.shape import Shape

__all__ = ["CONVENTIONS", "SCHEMA", "Distribution", "Grasps", "Histogram", "Plan", "SearchStats"]

#: Version of the JSON layout written by :meth:`Plan.to_json` (``/1`` files are still read).
SCHEMA = _records.PLAN_SCHEMA

#: The conventions every output states (see the README, "Conventions").
CONVENTIONS = FrozenMap(_records.CONVENTIONS)


@dataclass(frozen=True, eq=False, repr=False)
class Grasps:
    """A batch of G grasps of m fingers, best first.

    Parameters
    ----------
    indices : (G, m) int
        Contact indices into the plan's :class:`~planargrasp.Contacts` (sorted rows).
    points : (G, m, 2) float
    normals : (G, m, 2) float
        Unit inward normals.
    epsilon : (G,) float
        Ferrari-Canny L1 margin.
    epsilon_linf : (G,) float
        Ferrari-Canny L-infinity (Minkowski-sum) margin.
    min_friction : (G,) float
        Smallest friction coefficient at which the grasp is force-closure.
    force_closure : (G,) bool, optional
        The exact test's verdict at the plan's mu (default: ``epsilon > 0``). Every grasp of
        an exact plan is force-closure; ``method="paper"`` can return grasps that are not.
    tip_centers : (G, m, 2) float, optional
        The pose for a fingertip hand (a plan with a :class:`~planargrasp.Fingertips`
        gripper): the centre of each fingertip, ``p - r n``. None without a gripper.
    jaw_center : (G, 2) float, optional
        The pose for a parallel jaw: the gripper's centre (midway between the jaw faces).
    jaw_theta : (G,) float, optional
        The closing axis angle in radians, in ``[0, pi)``.
    jaw_opening : (G,) float, optional
        The distance between the jaw faces at contact.
    regions : (G, m, 2) float, optional
        Certified contact regions (``plan(..., regions=True)``): each finger's arc-length
        interval ``[lo, hi]`` on its ring (:func:`planargrasp.robust.contact_regions`).
    tolerance : (G,) float, optional
        The certified common half-width of the regions.
    pfc : (G,) float, optional
        Probability of force closure under the plan's noise model (``plan(..., pfc=S)``).
    pfc_ci : (G, 2) float, optional
        Its Wilson 95 % interval.
    required_force : (G,) float, optional
        With a task (``plan(..., task=Task(...))``): the least per-finger force in N that
        holds it (:func:`planargrasp.tasks.task_answers`; top-down, the upper end of its
        bracket), inf where no force does.
    required_low : (G,) float, optional
        The lower end of the bracket (equal to ``required_force`` in the plane).
    holds : (G,) bool, optional
        ``required_force <= max_force`` of the gripper (only with a force limit).
    task_margin : (G,) float, optional
        ``max_force / required_force`` (NaN without a force limit).
    max_payload : (G,) float, optional
        The largest mass (kg) held at the force limit (NaN without one).
    contact_forces : (G, m, 3) float, optional
        The contact forces (normal, in-plane friction along ``t = (-n_y, n_x)``, vertical
        friction) in N that hold the worst task load at the required force.
    """

    indices: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    epsilon: np.ndarray
    epsilon_linf: np.ndarray
    min_friction: np.ndarray
    force_closure: np.ndarray | None = None
    tip_centers: np.ndarray | None = None
    jaw_center: np.ndarray | None = None
    jaw_theta: np.ndarray | None = None
    jaw_opening: np.ndarray | None = None
    regions: np.ndarray | None = None
    tolerance: np.ndarray | None = None
    pfc: np.ndarray | None = None
    pfc_ci: np.ndarray | None = None
    required_force: np.ndarray | None = None
    required_low: np.ndarray | None = None
    holds: np.ndarray | None = None
    task_margin: np.ndarray | None = None
    max_payload: np.ndarray | None = None
    contact_forces: np.ndarray | None = None

    def __post_init__(self):
        for name in ("points", "normals", "epsilon", "epsilon_linf", "min_friction"):
            object.__setattr__(self, name, readonly(getattr(self, name), float))
        object.__setattr__(self, "indices", readonly(self.indices, np.int64))
        verdict = self.epsilon > 0 if self.force_closure is None else self.force_closure
        object.__setattr__(self, "force_closure", readonly(verdict, bool))
        if self.tip_centers is not None:
            tips = readonly(np.asarray(self.tip_centers, dtype=float).reshape(self.points.shape),
                            float)  # fmt: skip
            object.__setattr__(self, "tip_centers", tips)
        for name in ("jaw_center", "jaw_theta", "jaw_opening", "regions", "tolerance", "pfc",
                     "pfc_ci", "required_force", "required_low", "task_margin", "max_payload",
                     "contact_forces"):  # fmt: skip
            if getattr(self, name) is not None:
                object.__setattr__(self, name, readonly(getattr(self, name), float))
        if self.holds is not None:
            object.__setattr__(self, "holds", readonly(self.holds, bool))
        g = len(self.indices)
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is not None and len(value) != g:
                raise InputError(f"{f.name}: expected {g} rows like indices")

    def __len__(self) -> int:
        return len(self.indices)

    def __repr__(self) -> str:
        """Return a one-line summary (the arrays are in the fields)."""
        if not len(self):
            return "Grasps(none)"
        m = self.indices.shape[1]
        return (
            f"Grasps({len(self)} of {m} finger{'s' * (m != 1)}, epsilon "
            f"{self.epsilon.max():.4g} .. {self.epsilon.min():.4g})"
        )

    def __getitem__(self, item) -> Grasps:
        """Return the grasps ``item`` selects (an int gives a batch of one)."""
        if isinstance(item, int | np.integer):
            item = slice(int(item), int(item) + 1 if item != -1 else None)
        return Grasps(
            **{
                f.name: None if (v := getattr(self, f.name)) is None else v[item]
                for f in dataclasses.fields(self)
            }
        )


@dataclass(frozen=True)
class SearchStats:
    """What a search did.

    Parameters
    ----------
    candidates : int
        Contact sets considered (``total_sets``, or ``budget`` when sampled).
    total_sets : int
        C(N', m) over the N' usable contacts.
    sampled : bool
        Whether ``budget`` sampling was used.
    separated_out : int
        Sets removed by ``min_separation``.
    force_closure : int
        Sets that passed the force-closure test.
    usable_contacts : int
        Contacts left after ``check_access``.
    contacts : int
        Contacts sampled.
    returned : int
        Grasps returned.
    seconds : float
        Wall-clock time of the search.
    notes : tuple of str
        What a user should know about the outcome, in words: filters that removed most of
        the work, and why no grasp was found when none was.
    gripper_out : int
        Sets removed because the gripper's fingertips would overlap or exceed its span.
    partial : bool
        The search stopped early (``time_limit``, or Ctrl-C): ``candidates`` counts the sets
        tested, and the grasps are the best of those.
    tested : int
        Sets decided by the force-closure test. With pruning (``plan(prune=True)``, the
        default) the sets whose bound could not reach the top are skipped untested for four
        or more fingers, and ``force_closure`` counts the force-closure sets among the tested
        ones; it is the exact count when ``pruned`` is 0 or ``fc_counted`` is True.
    pruned : int
        Sets skipped because an upper bound of their epsilon was below the top's threshold.
    scored : int
        Sets whose epsilon was computed.
    fc_counted : bool
        Whether ``force_closure`` counts every force-closure set (every set was tested).
    workers : int
        Processes the search ran in.
    """

    candidates: int
    total_sets: int
    sampled: bool
    separated_out: int
    force_closure: int
    usable_contacts: int
    contacts: int
    returned: int
    seconds: float
    notes: tuple[str, ...] = ()
    gripper_out: int = 0
    partial: bool = False
    tested: int = 0
    pruned: int = 0
    scored: int = 0
    fc_counted: bool = True
    workers: int = 1

    def __post_init__(self):
        object.__setattr__(self, "notes", tuple(str(n) for n in self.notes))

    def to_json(self) -> dict:
        """Return the stats as a JSON-ready dict."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}  # all flat
        out["notes"] = list(self.notes)
        return out

    @classmethod
    def from_json(cls, data: Mapping) -> SearchStats:
        """Read the dict :meth:`to_json` writes (older records have no ``notes``)."""
        return cls(**{f.name: data[f.name] for f in dataclasses.fields(cls) if f.name in data})


@dataclass(frozen=True, eq=False)
class Histogram:
    """Exact counts over every force-closure grasp of a search, in bounded memory.

    Parameters
    ----------
    edges : (B + 1,) float
        Fixed, equal bins of epsilon over ``[0, E]`` (``E`` bounds every epsilon).
    counts : (B,) int
        Force-closure grasps per bin.
    usage : (N,) int
        How many force-closure grasps use each contact.
    total : int
        Force-closure grasps counted (``counts.sum()``).
    """

    edges: np.ndarray
    counts: np.ndarray
    usage: np.ndarray
    total: int

    def __post_init__(self):
        object.__setattr__(self, "edges", readonly(self.edges, float))
        object.__setattr__(self, "counts", readonly(self.counts, np.int64))
        object.__setattr__(self, "usage", readonly(self.usage, np.int64))
        object.__setattr__(self, "total", int(self.total))


@dataclass(frozen=True, eq=False)
class Distribution:
    """A seeded uniform sample of a search's force-closure grasps, for distributions.

    Parameters
    ----------
    indices : (S, m) int
        Contact sets, in enumeration order.
    epsilon : (S,) float
    min_friction : (S,) float
    total : int
        Force-closure grasps it was drawn from (``S == total`` when every one is in it).
    """

    indices: np.ndarray
    epsilon: np.ndarray
    min_friction: np.ndarray
    total: int

    def __post_init__(self):
        object.__setattr__(self, "indices", readonly(self.indices, np.int64))
        object.__setattr__(self, "epsilon", readonly(self.epsilon, float))
        object.__setattr__(self, "min_friction", readonly(self.min_friction, float))

    @property
    def sampled(self) -> bool:
        """bool : Whether this is a strict sample (fewer grasps than ``total``)."""
        return len(self.indices) < self.total


@dataclass(frozen=True, eq=False, repr=False)
class Plan:
    """The result of :func:`planargrasp.plan`: contacts, the top grasps, and how they were found.

    Parameters
    ----------
    contacts : Contacts
        The N contacts the search used.
    grasps : Grasps
        The top G grasps, best first.
    params : PlanParams
        The parameters of the search.
    stats : SearchStats
        What the search did.
    center : (2,) float
        Torque reference point (the area centroid for a shape).
    torque_scale : float
        Torque scale rho (for a shape: the largest distance from the centroid to the outline).
    conventions : mapping
        The conventions of the numbers (see :data:`CONVENTIONS`), read-only.
    shape : Shape or None
        The part, when the plan was made from one.
    fc_indices : (F, m) int, optional
        Every force-closure contact set the search found (not only the top G), with
        ``plan(..., keep_all=True)``; not written to JSON.
    fc_epsilon : (F,) float, optional
        The epsilon (L1) of each of them.
    histogram : Histogram, optional
        Exact epsilon counts in fixed bins and per-contact usage over every force-closure
        set, when every one was scored (``prune=False``, or ``distribution=``).
    refined : Refined, optional
        With ``params.refine``: the top grasps refined continuously along the outline
        (:class:`planargrasp.refine.Refined`), best first, each with its discrete rank and
        its gain.
    fc_min_friction : (F,) float, optional
        Their least friction, when ``rank_by="min_friction"`` computed it for all of them.
    distribution : Distribution, optional
        A seeded sample of the force-closure grasps with their least friction, when
        ``plan(..., distribution=S)`` asked for one (the report does).
    version : str
        The planargrasp version that computed it.
    usable : (N,) bool, optional
        Which contacts the search could use (the gripper, ``holes`` and ``check_access``
        filters); None when every contact was usable.
    run : RunOptions
        The execution options it ran with (``prune``, ``keep_all``, ``distribution`` change
        what else it holds; ``time_limit`` may have stopped it).
    """

    contacts: Contacts
    grasps: Grasps
    params: PlanParams
    stats: SearchStats
    center: np.ndarray
    torque_scale: float
    conventions: Mapping[str, str] = CONVENTIONS
    shape: Shape | None = None
    fc_indices: np.ndarray | None = field(default=None, repr=False)
    fc_epsilon: np.ndarray | None = field(default=None, repr=False)
    fc_min_friction: np.ndarray | None = field(default=None, repr=False)
    distribution: Distribution | None = field(default=None, repr=False)
    histogram: Histogram | None = field(default=None, repr=False)
    refined: Refined | None = field(default=None, repr=False)
    version: str = __version__
    usable: np.ndarray | None = field(default=None, repr=False)
    run: RunOptions = field(default_factory=RunOptions, repr=False)

    def __post_init__(self):
        if not isinstance(self.run, RunOptions):
            raise InputError(f"run: expected a RunOptions, got {type(self.run).__name__}")
        if self.usable is not None:
            object.__setattr__(self, "usable", readonly(self.usable, bool))
        object.__setattr__(self, "center", readonly(self.center, float))
        object.__setattr__(self, "torque_scale", float(self.torque_scale))
        if not isinstance(self.conventions, FrozenMap):
            object.__setattr__(self, "conventions", FrozenMap(self.conventions))

    def to_json(self) -> dict:
        """Return the whole plan as a JSON-ready dict (schema :data:`SCHEMA`)."""
        return _records.plan_record(self)

    def poses(self, part_pose, *, grasp_height: float, **options):
        """Return the robot's poses of the grasps (:func:`planargrasp.poses.grasp_poses`).

        ``part_pose`` is a :class:`~planargrasp.poses.PartPose`, a 4 x 4 transform of the
        drawing's frame in the world (metres), or ``(x, y, yaw_deg[, surface_z])``; the other
        options (``tcp_offset``, ``approach_distance``, ``retreat_distance``,
        ``yaw_reference_deg``, ``scale``, ``face_down``) are those of ``grasp_poses`` and
        :class:`~planargrasp.poses.PartPose`.

        Examples
        --------
        >>> import planargrasp as pg
        >>> sq = pg.load([(-50, -20), (50, -20), (50, 20), (-50, 20)], source_units="mm")
        >>> plan = pg.plan(sq, gripper=pg.ParallelJaw(max_opening=60), fingers=2, top=1)
        >>> poses = plan.poses((0.5, 0.2, 0.0, 0.75), grasp_height=0.01)
        >>> np.round(poses.tcp[0, :3, 3], 9).tolist(), float(poses.opening[0])
        ([0.5, 0.2, 0.76], 0.04)
        """
        from planargrasp.poses import PartPose, grasp_poses

        face_down = options.pop("face_down", False)
        if isinstance(part_pose, PartPose):
            if face_down:
                raise InputError("face_down: give it in the PartPose (it is part of the pose)")
            pose = part_pose
        elif np.shape(part_pose) == (4, 4):
            pose = PartPose(np.asarray(part_pose, dtype=float), face_down)
        elif len(part_pose) in (3, 4):
            x, y, yaw, *z = part_pose
            pose = PartPose.on_surface(x, y, yaw, surface_z=z[0] if z else 0.0,
                                       face_down=face_down)  # fmt: skip
        else:
            raise InputError(
                f"part_pose: expected a PartPose, a 4 x 4 transform or (x, y, yaw_deg[, z]), "
                f"got {part_pose!r}"
            )
        return grasp_poses(self, pose, grasp_height=grasp_height, **options)

    def __repr__(self) -> str:
        """Return a one-line summary (``_repr_html_`` gives notebooks the table)."""
        p, st = self.params, self.stats
        name = self.shape.name if self.shape is not None else "contacts"
        best = f", best epsilon {self.grasps.epsilon[0]:.4g}" if len(self.grasps) else ""
        return (
            f"Plan({name}: {p.fingers} finger{'s' * (p.fingers != 1)}, mu {p.mu:g}, "
            f"{st.contacts} contacts, {st.force_closure:,} of {st.candidates:,} sets "
            f"force-closure, {len(self.grasps)} grasps{best})"
        )

    def _repr_html_(self) -> str:
        """Return the summary, the notes and the table of grasps, for notebooks."""
        import html

        g = self.grasps
        unit = (self.shape.units if self.shape is not None else None) or "file units"
        rows = "".join(
            f"<tr><td>{k + 1}</td><td>{' '.join(map(str, g.indices[k]))}</td>"
            f"<td>{g.epsilon[k]:.4g}</td><td>{g.epsilon_linf[k]:.4g}</td>"
            f"<td>{g.min_friction[k]:.4g}</td><td>"
            + " ".join(f"({x:.4g}, {y:.4g})" for x, y in g.points[k])
            + "</td></tr>"
            for k in range(len(g))
        )
        notes = "".join(f"<li>{html.escape(n)}</li>" for n in self.stats.notes)
        table = (
            "<table><tr><th>rank</th><th>contacts</th><th>epsilon</th><th>eps_linf</th>"
            f"<th>min_mu</th><th>points ({html.escape(unit)})</th></tr>{rows}</table>"
            if len(g)
            else "<p>no force-closure grasp found</p>"
        )
        return f"<p>{html.escape(repr(self))}</p>" + (f"<ul>{notes}</ul>" if notes else "") + table

    def plot(self, k: int = 0, **options):
        """Draw grasp ``k`` (0 is the best) and return the Figure (a notebook displays it).

        Parameters
        ----------
        k : int, default 0
        **options
            For :func:`planargrasp.plotting.plot_grasp` (``legend``, ``cone_length``, ...).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from planargrasp import plotting

        return plotting.plot_grasp(self, k, **options)

    def score(self, points, normals) -> dict[str, np.ndarray]:
        """Return the margins of any grasps in this plan's frame (its mu, centre, torque scale).

        Parameters
        ----------
        points : (..., m, 2) float
        normals : (..., m, 2) float
            Inward normals.

        Returns
        -------
        dict of str to (...) array
            ``force_closure``, ``epsilon``, ``epsilon_linf``, ``min_friction``: what the plan
            reports for its own grasps, so that the numbers compare.
        """
        kw = {"center": self.center, "torque_scale": self.torque_scale}
        mu = self.params.mu
        return {
            "force_closure": closure.force_closure(points, normals, mu),
            "epsilon": closure.epsilon(points, normals, mu, norm="l1", **kw),
            "epsilon_linf": closure.epsilon(points, normals, mu, norm="linf", **kw),
            "min_friction": closure.min_friction(points, normals),
        }

    @classmethod
    def from_json(cls, data) -> Plan:
        """Read a plan written by :meth:`to_json` (a dict, a JSON string or a path).

        Files of the earlier schema ``planargrasp.plan/1`` are read too.
        """
        if isinstance(data, str | os.PathLike) and not str(data).lstrip().startswith("{"):
            path = Path(data)
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError) as exc:
                raise PlanarGraspError(f"{path}: cannot read a plan ({exc})") from None
        elif isinstance(data, str):
            try:
                data = json.loads(data)
            except json.JSONDecodeError as exc:
                raise InputError(f"data: not JSON ({exc})") from None
        fields = _records.plan_fields(data)
        fields["grasps"] = Grasps(**fields["grasps"])
        if fields.get("refined") is not None:
            fields["refined"] = Refined.from_json(fields["refined"])
        fields["stats"] = SearchStats.from_json(fields["stats"])
        fields["run"] = RunOptions.from_json(fields.get("run"))
        return cls(**fields)
