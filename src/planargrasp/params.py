"""The search parameters: one frozen, validated carrier for every option of a grasp search.

:class:`PlanParams` is what :func:`planargrasp.plan` runs, what a :class:`~planargrasp.Plan`
records, what the command line builds from its flags and what a grasp database stores and
compares. Every option is declared once, here, as a field with its default, its check and its
command-line flag (field metadata read by :mod:`planargrasp.cli._options`).

Adding an option means adding a field here (default, ``_check`` entry, ``cli`` metadata) and
reading it in the stage that uses it; the CLI flag, JSON, database identity and records follow.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

import numpy as np

from planargrasp._checks import CORNER_ANGLE, angle, friction, integer, is_int, is_real, shown
from planargrasp.closure import Method
from planargrasp.contacts import DEFAULT_COUNT
from planargrasp.errors import InputError
from planargrasp.grippers import Fingertips, ParallelJaw, gripper_from_json
from planargrasp.ranking import RankBy
from planargrasp.tasks import Task

Holes = Literal["include", "exclude"]

__all__ = ["MAX_FINGERS", "PlanParams", "RunOptions"]

#: Largest finger count a search accepts (its cost grows like C(N, m)).
MAX_FINGERS = 8


def _cli(flag, help, *, group="grasp search", metavar=None, database=True, **extra):
    """Field metadata for the command line: flag, help text, argparse group and extras.

    ``database=False`` marks an option that is not a parameter of a grasp database (a
    per-part choice such as the torque reference).
    """
    return {"cli": {"flag": flag, "help": help, "group": group, "metavar": metavar, **extra},
            "database": database}  # fmt: skip


class _Default(float):
    """A default value that knows it was not given (so ``mu`` with ``mu_range`` can be refused)."""


_DEFAULT_MU = _Default(0.5)


def _opt(default, flag, help, **kw):
    return field(default=default, metadata=_cli(flag, help, **kw))


@dataclass(frozen=True, repr=False)
class PlanParams:
    """Every option of a grasp search, validated once.

    Lengths are in the shape's units. Build one directly, from keywords
    (``plan(shape, fingers=3, mu=0.4)`` builds one), with :meth:`replace`, or from its JSON form
    (:meth:`from_json`).

    Parameters
    ----------
    fingers : int, default 3
        Fingers m per grasp, 1 to 8.
    mu : float, default 0.5
        Coulomb friction coefficient, finite and ``>= 0`` (``tan`` of the friction angle).
    mu_range : (2,) float, optional
        The friction is known only to lie in ``[lo, hi]``: ``mu`` becomes ``lo`` (closure
        only grows with friction, so a grasp force-closure at ``lo`` is so over the range),
        and the records also give the margins at ``hi``. It overrides ``mu``.
    mu_sigma : float, optional
        Standard deviation of the friction coefficient (normal about ``mu``, truncated at 0):
        records then give each grasp's probability of closure over it, ``pfc_friction``
        (:func:`planargrasp.robust.friction_probability`, exact).
    count : int, optional
        Contacts sampled evenly by arc length (default 64 when ``spacing`` is not given).
    spacing : float, optional
        Largest arc-length gap between contacts instead of a count (refused with ``count``).
    corner_angle : float, default 15
        Turning angle in degrees above which a vertex is a corner.
    corner_clearance : float, optional
        No contact within this arc length of a corner (default 0.5 % of the bounding-box
        diagonal).
    top : int, default 10
        How many grasps to return.
    rank_by : {"epsilon", "epsilon_linf", "min_friction", "tolerance"}
        Ranking margin. ``"tolerance"``: the certified contact-region half-width
        (:func:`planargrasp.robust.contact_regions`), over the best ``max(4 top, 40)`` grasps
        by epsilon, ties broken by epsilon.
    method : {"exact", "paper", "lp"}
        Force-closure test.
    min_separation : float, default 0
        No two contact points of a grasp closer than this (straight line).
    diversity : float, default 0
        No two returned grasps whose contacts all lie within this distance along the boundary.
    plane_diversity : float, default 0
        No two returned grasps whose contacts all lie within this distance of each other in
        the plane (a Hausdorff distance, straight line), where ``diversity`` measures along
        the boundary.
    drop_symmetric : bool, default False
        Leave out grasps that are images of a better one under a rotation symmetry of the
        part (:func:`planargrasp.shape.symmetries`): an image lands within one mean contact
        spacing of the better grasp's contacts (:func:`planargrasp.ranking.drop_images`); for
        a parallel jaw, within 1 % of the part's size of its contact ends.
    distinct : bool, default False
        Point fingers and fingertips: of the grasps whose contacts lie on the same edges of
        the outline (each finger on the same edge, or rolling on the same corner), return
        only the best; the others are the same grasp slid along its edges. Off by default:
        the top stays the exact top of the sampled sets, as stored databases and earlier
        versions give it. A parallel jaw groups its placements already (``all_placements``).
    all_placements : bool, default False
        A parallel jaw only. By default the placements whose pads push on the same features
        (flat faces, curves between them, real corners), whatever their closing axis and
        offset, are one grasp, its best placement (the same pads slid or turned on the same
        faces are one way to hold the part; a disk has one); ``True`` returns every placement.
    refine : bool, default False
        Also slide the fingers of the top grasps (and of distinct clusters of good grasps)
        continuously along the outline to raise the ranking margin, keeping the corner
        clearance, ``min_separation`` and the gripper's constraints
        (:func:`planargrasp.refine.refine_grasps`); the result is :attr:`Plan.refined`, each
        refined grasp decided again by the exact test, with its discrete rank and its gain.
    pfc : int, optional
        Give every grasp returned its probability of force closure from this many samples
        (:func:`planargrasp.robust.closure_probability`: slip along the outline of standard
        deviation ``slip_sigma``, normal error ``normal_sigma`` degrees, friction ``mu_sigma``;
        seeded by ``seed``), with a Wilson 95 % interval. ``rank_by="pfc"`` ranks by it over
        the best ``max(4 top, 40)`` grasps by epsilon.
    slip_sigma, normal_sigma : float, default 0
        The noise model of ``pfc``.
    pose_sigma : (3,) float, optional
        Also the part's pose error for ``pfc``: standard deviations of ``x``, ``y`` and the
        rotation in degrees (the fingers come in along their planned lines).
    regions : bool, default False
        Give every grasp returned its certified contact regions and tolerance
        (:func:`planargrasp.robust.contact_regions`).
    holes : {"include", "exclude"}, default "include"
        ``"exclude"``: no finger on a hole's boundary (for users who never grasp from inside
        holes), whatever the gripper.
    gripper : Fingertips or ParallelJaw, optional
        The hand. :class:`~planargrasp.Fingertips`: contacts its fingertip disks cannot touch
        without cutting the part are dropped, convex corners get rolling contacts, fingertips
        keep their spacing and span, and every grasp gets its pose (``tip_centers``).
        :class:`~planargrasp.ParallelJaw` (with ``fingers=2``): grasps are found by closing the
        jaws (:mod:`planargrasp.jaw`; the contact sampling options do not apply) and every
        grasp gets its pose (``jaw_center``, ``jaw_theta``, ``jaw_opening``). None: ideal
        point fingers.
    check_access : bool, default False
        Drop contacts a finger cannot reach along the normal from outside (with a fingertip
        gripper: the finger's body, a capsule of the fingertip radius).
    approach_length : float, optional
        Approach segment length for ``check_access`` (default 10 % of the bounding-box
        diagonal).
    budget : int, optional
        Test a seeded uniform sample of this many contact sets when there are more.
    seed : int, default 0
        Seed of that sample.
    center : (2,) float, optional
        Torque reference point (default: the part's area centroid, or (0, 0) for contacts).
    torque_scale : float, optional
        Torque scale (default: the largest centroid-to-outline distance, or 1 for contacts).

    Notes
    -----
    ``count`` is filled in (64) when neither ``count`` nor ``spacing`` is given, so two
    parameter sets that search the same way compare equal and have the same :attr:`key`.
    The key hashes only the options that differ from their defaults, so adding an option with
    a default that keeps today's behaviour keeps every stored key valid.

    Examples
    --------
    >>> p = PlanParams(fingers=2, mu=0.3)
    >>> p.count, p.top
    (64, 10)
    >>> p == PlanParams.from_json(p.to_json())
    True
    >>> PlanParams(mu=-1)
    Traceback (most recent call last):
    ...
    planargrasp.errors.InputError: mu: expected a finite friction coefficient >= 0, got -1
    """

    fingers: int = _opt(3, "--fingers", "fingers per grasp, 1 to 8 (default 3)", metavar="M",
                        grid=True)  # fmt: skip
    mu: float = _opt(_DEFAULT_MU, "--mu", "Coulomb friction coefficient (default 0.5)",
                     metavar="MU", grid=True)  # fmt: skip
    mu_range: tuple[float, float] | None = _opt(
        None, "--mu-range",
        "friction known only to lie in [LO, HI]: every grasp returned is force-closure over "
        "the whole range (the search runs at LO), margins are reported at both ends",
        metavar=("LO", "HI"), nargs=2, exclusive="friction",
    )  # fmt: skip
    mu_sigma: float | None = _opt(
        None, "--mu-sigma",
        "standard deviation of the friction coefficient: every grasp record gets its "
        "probability of closure over it (exact: 1 - F(least friction))", metavar="S",
    )  # fmt: skip
    count: int | None = _opt(None, "--count", "number of contacts (default 64)",
                             group="contact sampling", exclusive="sampling")  # fmt: skip
    spacing: float | None = _opt(
        None, "--spacing", "largest arc-length gap between contacts (shape units)",
        group="contact sampling", exclusive="sampling", metavar="D",
    )  # fmt: skip
    corner_angle: float = _opt(
        CORNER_ANGLE, "--corner-angle",
        "turning angle in degrees above which a vertex is a corner (default 15)",
        group="contact sampling", metavar="DEG",
    )  # fmt: skip
    corner_clearance: float | None = _opt(
        None, "--corner-clearance",
        "no contact within this arc length (shape units) of a corner "
        "(default 0.5%% of the bounding-box diagonal)",
        group="contact sampling", metavar="D",
    )  # fmt: skip
    top: int = _opt(10, "--top", "how many grasps to keep (default 10)", metavar="K")
    rank_by: RankBy = _opt(
        "epsilon", "--rank-by", "ranking margin (default epsilon, the L1 Ferrari-Canny margin)"
    )
    method: Method = _opt(
        "exact", "--method",
        "force-closure test: exact (default), the paper's eq. (23) as printed (not exact), "
        "or a linear program (slow reference)",
    )  # fmt: skip
    min_separation: float = _opt(
        0.0, "--min-separation",
        "no two contacts of a grasp closer than D (straight line, shape units)", metavar="D",
    )  # fmt: skip
    diversity: float = _opt(
        0.0, "--diversity",
        "no two returned grasps whose contacts all lie within D of each other along the "
        "boundary (shape units)", metavar="D",
    )  # fmt: skip
    plane_diversity: float = _opt(
        0.0, "--plane-diversity",
        "no two returned grasps whose contacts all lie within D of each other in the plane "
        "(straight line, shape units)", metavar="D",
    )  # fmt: skip
    drop_symmetric: bool = _opt(
        False, "--drop-symmetric",
        "leave out grasps that are images of a better one under a rotation symmetry of the "
        "part (found from the outline; images within one contact spacing count)",
    )  # fmt: skip
    distinct: bool = _opt(
        False, "--distinct",
        "point fingers and fingertips: one grasp per set of edges, its best (grasps whose "
        "contacts lie on the same edges are one grasp slid along them); off by default, so "
        "the top is the exact top of the sampled sets (a jaw groups its placements already)",
    )  # fmt: skip
    all_placements: bool = _opt(
        False, "--all-placements",
        "a parallel jaw: return every placement, not one per way of holding the part (the "
        "placements that push on the same faces, curves or corners, slid or turned, are one "
        "grasp by default)",
    )  # fmt: skip
    refine: bool = _opt(
        False, "--refine",
        "also refine the top grasps continuously along the outline (each finger slides on its "
        "edge, corner clearance kept) and print them with their gain",
    )  # fmt: skip
    holes: Holes = _opt(
        "include", "--exterior-only",
        "never touch a hole's boundary (only the outer outline)", const="exclude",
    )  # fmt: skip
    gripper: Fingertips | ParallelJaw | None = _opt(
        None, "--gripper", "the hand (see the gripper flags)", group="gripper", custom=True,
    )  # fmt: skip
    pfc: int | None = _opt(
        None, "--pfc",
        "probability of force closure of every grasp returned, from this many Monte Carlo "
        "samples of the noise model (--slip-sigma, --normal-sigma, --mu-sigma), each decided "
        "by the exact kernel, with a Wilson 95%% interval", metavar="SAMPLES",
    )  # fmt: skip
    slip_sigma: float = _opt(
        0.0, "--slip-sigma",
        "for --pfc: standard deviation of each contact's slip along the outline (shape units)",
        metavar="S",
    )  # fmt: skip
    normal_sigma: float = _opt(
        0.0, "--normal-sigma",
        "for --pfc: standard deviation of each contact normal's error, in degrees",
        metavar="DEG",
    )  # fmt: skip
    pose_sigma: tuple[float, float, float] | None = _opt(
        None, "--pose-sigma",
        "for --pfc: standard deviations of the part's pose error, x and y (shape units) and "
        "the rotation in degrees; the fingers come in along their planned lines",
        metavar=("SX", "SY", "DEG"), nargs=3,
    )  # fmt: skip
    regions: bool = _opt(
        False, "--regions",
        "certified contact regions for every grasp returned: an arc-length interval per "
        "finger inside which every placement is force-closure, and the common half-width "
        "(tolerance, shape units)",
    )  # fmt: skip
    check_access: bool = _opt(
        False, "--check-access", "drop contacts a finger cannot reach along the normal from "
        "outside (with --finger-radius: the finger's body, a capsule of that radius)",
    )  # fmt: skip
    approach_length: float | None = _opt(
        None, "--approach-length",
        "approach segment length for --check-access (shape units; default 10%% of the "
        "bounding-box diagonal)", metavar="L",
    )  # fmt: skip
    budget: int | None = _opt(
        None, "--budget",
        "test a seeded uniform sample of this many contact sets when there are more",
        metavar="K",
    )  # fmt: skip
    seed: int = _opt(0, "--seed", "seed for --budget sampling (default 0)")
    center: tuple[float, float] | None = _opt(
        None, "--center", "torque reference point (shape units; default the area centroid)",
        metavar=("X", "Y"), nargs=2, database=False,
    )  # fmt: skip
    torque_scale: float | None = _opt(
        None, "--torque-scale",
        "torque scale (shape units; default the largest centroid-to-outline distance)",
        metavar="RHO", database=False,
    )  # fmt: skip

    task: Task | None = _opt(
        None, "--mass", "the task the grasps must hold (see the task flags)", group="task",
        custom=True,
    )  # fmt: skip
    holds: bool = _opt(
        False, "--holds", "return only grasps that hold the task within the gripper's "
        "--max-force", group="task", custom=True,
    )  # fmt: skip

    def __post_init__(self):
        mu_given = type(self.mu) is not _Default
        for f in dataclasses.fields(self):
            value = _CHECKS[f.name](f.name, getattr(self, f.name))
            object.__setattr__(self, f.name, value)
        if self.count is not None and self.spacing is not None:
            raise InputError("count and spacing: give one or the other, not both")
        if self.mu_range is not None:
            lo, hi = self.mu_range
            if not (is_real(lo) and is_real(hi) and 0 <= lo <= hi):
                raise InputError(f"mu_range: expected 0 <= LO <= HI, got {shown(self.mu_range)}")
            if mu_given and self.mu != lo:
                raise InputError(
                    f"mu and mu_range: give one or the other (mu={shown(self.mu)} with "
                    f"mu_range={shown(self.mu_range)}); with a range the search runs at its low end"
                )
            object.__setattr__(self, "mu", float(lo))
        elif not mu_given:  # stays the unset default through replace()
            object.__setattr__(self, "mu", _DEFAULT_MU)
        if isinstance(self.gripper, ParallelJaw) and self.fingers != 2:
            raise InputError(
                f"fingers: a parallel jaw grasps with 2 fingers, got fingers={self.fingers}; "
                "pass fingers=2"
            )
        if self.rank_by == "task" and self.task is None:
            raise InputError("rank_by: 'task' needs a task (task=Task(...); --mass ...)")
        if self.holds and (self.task is None or getattr(self.gripper, "max_force", None) is None):
            raise InputError("holds: needs a task and a gripper with max_force (--max-force)")
        if self.count is None and self.spacing is None:
            object.__setattr__(self, "count", DEFAULT_COUNT)
        if self.count is not None and self.count < self.fingers:
            raise InputError(
                f"count: {self.count} contacts cannot make a {self.fingers}-finger grasp; "
                f"give at least {self.fingers}"
            )

    def refuse_inapplicable(self) -> None:
        """Refuse the options this plan would not use, naming the first (never ignore one).

        A parallel jaw plans placements, not sampled contacts: the contact sampling, the
        per-set filters and refinement do not apply to it; its certified regions and
        probability of closure are the jaw's own (offsets and angles; the part's pose error),
        and the contact noise of point fingers (``slip_sigma``, ``normal_sigma``: a pad's
        contact cannot slip along its face) does not apply. The noise of the probability of
        closure (``slip_sigma``, ``normal_sigma``, ``pose_sigma``) applies only with ``pfc``.

        Raises
        ------
        InputError
            ``"name: does not apply ..."`` for the first such option.

        Examples
        --------
        >>> PlanParams(slip_sigma=0.5).refuse_inapplicable()  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        planargrasp.errors.InputError: slip_sigma: applies only with pfc=SAMPLES (...); ...
        """
        if self.pfc is None:
            for name in ("slip_sigma", "normal_sigma", "pose_sigma"):
                if getattr(self, name) not in (0.0, None):
                    raise InputError(
                        f"{name}: applies only with pfc=SAMPLES (the probability of closure); "
                        "give pfc or leave it out"
                    )
        if not isinstance(self.gripper, ParallelJaw):
            if self.all_placements:
                raise InputError(
                    "all_placements: applies only to a parallel jaw (its placements on one "
                    "pair of faces); leave it out"
                )
            if self.distinct and (self.refine or self.rank_by in ("tolerance", "pfc")):
                raise InputError(
                    f"distinct: not with {'refine' if self.refine else 'rank_by=' + self.rank_by}"
                    " (it keeps the best of each set of edges by the sampled ranking); leave one "
                    "out"
                )
            return
        if self.distinct:
            raise InputError(
                "distinct: does not apply to a parallel jaw (its placements on the same edges "
                "are one grasp already; all_placements returns every one); leave it out"
            )
        for name in ("slip_sigma", "normal_sigma"):
            if getattr(self, name) not in (0.0, None):
                raise InputError(
                    f"{name}: does not apply to a parallel jaw (a pad touches where its face "
                    "meets the part: the contact cannot slip along the face or tilt its normal "
                    "by itself); model the jaw's uncertainty with pose_sigma"
                )
        for name, unused in _JAW_UNUSED.items():
            if unused(self):
                raise InputError(
                    f"{name}: does not apply to a parallel jaw (it plans jaw placements, not "
                    "sampled contacts); leave it out"
                )

    def __repr__(self) -> str:
        """Return ``fingers``, ``mu`` and the options that differ from their defaults."""
        shown = [
            f"{f.name}={getattr(self, f.name)!r}"
            for f in dataclasses.fields(self)
            if f.name in ("fingers", "mu") or getattr(self, f.name) != f.default
        ]
        return f"PlanParams({', '.join(shown)})"

    # -- derived ---------------------------------------------------------------------------

    @property
    def friction_angle(self) -> float:
        """float : The friction angle ``atan(mu)`` in degrees."""
        return math.degrees(math.atan(self.mu))

    # -- changing and serialising ------------------------------------------------------------

    @classmethod
    def from_options(cls, **options: Any) -> PlanParams:
        """Build from keywords, naming an unknown one (validated once, like the constructor).

        Raises
        ------
        InputError
            An unknown option name (the message lists the known ones).
        """
        _known_names(options)
        return cls(**options)

    def replace(self, **changes: Any) -> PlanParams:
        """Return a copy with some options changed (validated again).

        Raises
        ------
        InputError
            An unknown option name (the message lists the known ones).
        """
        _known_names(changes)
        if "count" in changes and changes["count"] is not None and "spacing" not in changes:
            changes["spacing"] = None
        if "spacing" in changes and changes["spacing"] is not None and "count" not in changes:
            changes["count"] = None
        return dataclasses.replace(self, **changes)

    def to_json(self) -> dict[str, Any]:
        """Return every option as a JSON-ready dict (field order, JSON types)."""
        return {name: _json_value(getattr(self, name)) for name in _FIELDS}

    @classmethod
    def from_json(cls, data) -> PlanParams:
        """Read the form :meth:`to_json` writes; a missing option takes its default.

        Parameters
        ----------
        data : dict or str
            The dict, or its JSON text.
        """
        if isinstance(data, str):
            data = json.loads(data)
        if not isinstance(data, dict):
            raise InputError(f"params: expected a JSON object, got {type(data).__name__}")
        values = dict(data)
        for name in ("center", "mu_range", "pose_sigma"):
            if values.get(name) is not None:
                values[name] = tuple(values[name])
        unknown = set(values) - set(_FIELDS)
        if unknown:
            raise InputError(
                f"params: unknown search option(s) {', '.join(sorted(unknown))} "
                "(written by a newer planargrasp?)"
            )
        return cls(**values)

    def identity(self) -> str:
        """Return the canonical JSON of the options that differ from their defaults.

        Two parameter sets that search the same way have the same identity.
        """
        default = _DEFAULT.to_json()
        changed = {k: v for k, v in self.to_json().items() if v != default[k]}
        return json.dumps(changed, sort_keys=True, separators=(",", ":"))

    @property
    def key(self) -> str:
        """str : A stable 32-hex-digit hash of :meth:`identity`."""
        return hashlib.sha256(self.identity().encode()).hexdigest()[:32]

    @classmethod
    def database_fields(cls) -> tuple[str, ...]:
        """Return the names of the options a grasp database takes (all but per-part ones)."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.metadata.get("database", True))


def _json_value(value):
    if isinstance(value, tuple):
        return list(value)
    if isinstance(value, Fingertips | ParallelJaw | Task):
        return value.to_json()
    return value


#: The options a parallel-jaw plan does not use, each with the test of "was it set".
_JAW_UNUSED = {
    "spacing": lambda p: p.spacing is not None,
    "count": lambda p: p.count not in (None, DEFAULT_COUNT),
    "corner_angle": lambda p: p.corner_angle != CORNER_ANGLE,
    "corner_clearance": lambda p: p.corner_clearance is not None,
    "min_separation": lambda p: p.min_separation > 0,
    "diversity": lambda p: p.diversity > 0,
    "plane_diversity": lambda p: p.plane_diversity > 0,
    "refine": lambda p: p.refine,
    "holes": lambda p: p.holes != "include",
    "check_access": lambda p: p.check_access,
    "approach_length": lambda p: p.approach_length is not None,
    "budget": lambda p: p.budget is not None,
}


def _known_names(options) -> None:
    unknown = set(options) - set(_FIELDS)
    if unknown:
        raise InputError(
            f"{', '.join(sorted(unknown))}: unknown search option(s); expected some of "
            f"{', '.join(_FIELDS)}"
        )


@dataclass(frozen=True)
class RunOptions:
    """How a plan runs: the execution options of :func:`planargrasp.plan`, validated once.

    They never change which grasps are found or their margins; ``distribution``,
    ``keep_all`` and ``prune`` change what else the :class:`~planargrasp.results.Plan`
    holds (a sample, every force-closure set, exact histograms), and ``time_limit`` may stop
    the search early (``stats.partial``), so every plan records them (``Plan.run``, the
    record's ``"run"``).

    Parameters
    ----------
    chunk : int, default 65536
        Contact sets per block (memory bound; results do not depend on it).
    progress : bool or None, default False
        Progress lines on stderr; ``None``: only when stderr is a terminal.
    distribution : int, default 0
        Keep a seeded uniform sample of at most this many force-closure grasps.
    time_limit : float, optional
        Stop testing contact sets after this many seconds.
    prune : bool, default True
        Skip the sets whose epsilon bound cannot reach the top (same grasps).
    keep_all : bool, default False
        Also keep every force-closure set and its epsilon.
    workers : int, optional
        Processes to search in (default: every core for large searches).

    Examples
    --------
    >>> RunOptions(prune=False).to_json()["prune"]
    False
    >>> RunOptions(chunk=0)
    Traceback (most recent call last):
    ...
    planargrasp.errors.InputError: chunk: expected a positive integer, got 0
    """

    chunk: int = 65536
    progress: bool | None = False
    distribution: int = 0
    time_limit: float | None = None
    prune: bool = True
    keep_all: bool = False
    workers: int | None = None

    def __post_init__(self):
        object.__setattr__(self, "chunk", integer("chunk", self.chunk))
        object.__setattr__(self, "distribution", integer("distribution", self.distribution, 0))
        if self.workers is not None:
            object.__setattr__(self, "workers", integer("workers", self.workers))
        t = self.time_limit
        if t is not None:
            if not (is_real(t) and math.isfinite(t) and t > 0):
                raise InputError(f"time_limit: expected a finite number of seconds > 0, got {t!r}")
            object.__setattr__(self, "time_limit", float(t))
        for name in ("prune", "keep_all"):
            value = getattr(self, name)
            if not isinstance(value, bool | np.bool_):
                raise InputError(f"{name}: expected True or False, got {value!r}")
            object.__setattr__(self, name, bool(value))
        if self.progress is not None and not isinstance(self.progress, bool | np.bool_):
            raise InputError(f"progress: expected True, False or None, got {self.progress!r}")

    def to_json(self) -> dict[str, Any]:
        """Return the options as a JSON object."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}  # all flat

    @classmethod
    def from_json(cls, data) -> RunOptions:
        """Build the options from their JSON form (missing keys take their defaults)."""
        if data is None:
            return cls()
        if not isinstance(data, dict) or set(data) - {f.name for f in dataclasses.fields(cls)}:
            raise InputError(f"run: expected the JSON form of RunOptions, got {data!r}")
        return cls(**data)


# --------------------------------------------------------------------------------------------
# checks (one per field: the value, converted to its canonical type, or an InputError)
# --------------------------------------------------------------------------------------------


def _positive_int(upper=None, optional=False):
    def check(name, value):
        if value is None and optional:
            return None
        value = integer(name, value)
        if upper is not None and value > upper:
            raise InputError(f"{name}: expected at most {upper}, got {value!r}")
        return int(value)

    return check


def _length(positive=False, optional=False):
    def check(name, value):
        if value is None and optional:
            return None
        ok = is_real(value) and math.isfinite(value) and (value > 0 if positive else value >= 0)
        if not ok:
            what = "a positive finite length" if positive else "a finite length >= 0"
            raise InputError(f"{name}: expected {what}, got {value!r}")
        return float(value)

    return check


def _pair_of_mu(name, value):
    try:
        pair = tuple(value)
    except TypeError:
        raise InputError(f"{name}: expected two friction coefficients, got {value!r}") from None
    if len(pair) != 2:
        raise InputError(f"{name}: expected two friction coefficients LO HI, got {value!r}")
    return (friction(name, pair[0]), friction(name, pair[1]))


def _choice(kind):
    options = get_args(kind)

    def check(name, value):
        if value not in options:
            raise InputError(
                f"{name}: expected one of {', '.join(map(repr, options))}, got {value!r}"
            )
        return str(value)

    return check


def _flag(name, value):
    if not isinstance(value, bool | np.bool_):
        raise InputError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


def _seed(name, value):
    if not is_int(value) or value < 0:
        raise InputError(f"{name}: expected an integer seed >= 0, got {value!r}")
    return int(value)


def _point(name, value):
    if value is None:
        return None
    try:
        xy = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected 2 finite coordinates, got {value!r}") from None
    if len(xy) != 2 or not all(map(math.isfinite, xy)):
        raise InputError(f"{name}: expected 2 finite coordinates, got {shown(value)}")
    return xy


def _triple(name, value):
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected three standard deviations, got {value!r}") from None
    if len(out) != 3 or not all(math.isfinite(v) and v >= 0 for v in out):
        raise InputError(
            f"{name}: expected three finite standard deviations >= 0, got {shown(value)}"
        )
    return out


def _gripper(name, value):
    if value is None or isinstance(value, Fingertips | ParallelJaw):
        return value
    if isinstance(value, dict):
        return gripper_from_json(value, where=name)
    raise InputError(
        f"{name}: expected a planargrasp.Fingertips or ParallelJaw (or its JSON form), got "
        f"{type(value).__name__}"
    )


def _task(name, value):
    if value is None or isinstance(value, Task):
        return value
    if isinstance(value, dict):
        return Task.from_json(value)
    raise InputError(f"{name}: expected a planargrasp.Task (or its JSON form), got {value!r}")


_CHECKS = {
    "fingers": _positive_int(upper=MAX_FINGERS),
    "mu": friction,
    "mu_range": lambda name, value: None if value is None else _pair_of_mu(name, value),
    "mu_sigma": _length(optional=True),
    "count": _positive_int(optional=True),
    "spacing": _length(positive=True, optional=True),
    "corner_angle": angle,
    "corner_clearance": _length(optional=True),
    "top": _positive_int(),
    "rank_by": _choice(RankBy),
    "method": _choice(Method),
    "min_separation": _length(),
    "diversity": _length(),
    "pfc": _positive_int(optional=True),
    "slip_sigma": _length(),
    "normal_sigma": _length(),
    "pose_sigma": lambda name, value: None if value is None else _triple(name, value),
    "regions": _flag,
    "holes": _choice(Holes),
    "gripper": _gripper,
    "check_access": _flag,
    "drop_symmetric": _flag,
    "distinct": _flag,
    "all_placements": _flag,
    "refine": _flag,
    "plane_diversity": _length(),
    "approach_length": _length(positive=True, optional=True),
    "budget": _positive_int(optional=True),
    "seed": _seed,
    "center": _point,
    "torque_scale": _length(positive=True, optional=True),
    "task": _task,
    "holds": _flag,
}

_FIELDS = tuple(f.name for f in dataclasses.fields(PlanParams))
assert set(_CHECKS) == set(_FIELDS), "every PlanParams field needs a check"  # noqa: S101
_DEFAULT = PlanParams()
