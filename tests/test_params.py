"""PlanParams: one carrier of every search option, validated once, with a stable identity."""

import dataclasses
import hashlib
import json
import math

import numpy as np
import pytest

import planargrasp as pg
from planargrasp.errors import InputError
from planargrasp.params import PlanParams

FIELDS = [f.name for f in dataclasses.fields(PlanParams)]


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("fingers", 0), ("fingers", 9), ("fingers", 2.0), ("fingers", True),
        ("mu", -0.1), ("mu", math.nan), ("mu", math.inf), ("mu", "0.5"),
        ("count", 0), ("count", 2.5), ("spacing", 0.0), ("spacing", -1.0),
        ("corner_angle", 180.0), ("corner_angle", -1.0), ("corner_clearance", -1.0),
        ("top", 0), ("rank_by", "area"), ("method", "guess"),
        ("min_separation", -1.0), ("diversity", math.nan), ("check_access", 1),
        ("approach_length", 0.0), ("budget", 0), ("seed", -1), ("seed", 1.5),
        ("center", (0.0,)), ("center", (0.0, math.nan)), ("center", "xy"),
        ("torque_scale", 0.0),
    ],
)  # fmt: skip
def test_every_bad_value_is_refused_by_name(name, value):
    with pytest.raises(InputError, match=rf"^{name}: expected"):
        PlanParams(**{name: value})


def test_every_field_is_checked_and_has_a_flag():
    flags = [f.metadata["cli"]["flag"] for f in dataclasses.fields(PlanParams)]
    assert len(set(flags)) == len(flags) == len(FIELDS)
    assert all(f.metadata["cli"]["help"] for f in dataclasses.fields(PlanParams))
    for name in FIELDS:  # an unchecked field would take any value
        with pytest.raises(InputError):
            PlanParams(**{name: object()})


def test_canonical_values_and_equality():
    p = PlanParams(fingers=np.int64(2), mu=1, center=[1, 2])
    assert (p.fingers, p.mu, p.center) == (2, 1.0, (1.0, 2.0))
    assert type(p.fingers) is int and type(p.mu) is float
    # No count and no spacing means the default count: the same search, the same key.
    assert PlanParams() == PlanParams(count=64) and PlanParams().key == PlanParams(count=64).key
    assert PlanParams(spacing=2.0).count is None
    with pytest.raises(InputError, match="count and spacing"):
        PlanParams(count=8, spacing=2.0)
    # replace switches between count and spacing instead of refusing.
    assert PlanParams(count=8).replace(spacing=2.0) == PlanParams(spacing=2.0)
    assert PlanParams(spacing=2.0).replace(count=8) == PlanParams(count=8)
    with pytest.raises(InputError, match="unknown search option"):
        PlanParams().replace(cuont=8)
    assert math.isclose(PlanParams(mu=1.0).friction_angle, 45.0)


@pytest.mark.parametrize(
    "params",
    [
        PlanParams(),
        PlanParams(fingers=4, mu=0.2, spacing=1.5, rank_by="min_friction", top=3, seed=7),
        PlanParams(center=(1.5, -2.0), torque_scale=3.0, check_access=True, budget=100),
    ],
)
def test_json_round_trip_and_stable_key(params):
    data = params.to_json()
    assert list(data) == FIELDS
    assert PlanParams.from_json(data) == params
    assert PlanParams.from_json(json.dumps(data)) == params
    assert PlanParams.from_json(json.loads(json.dumps(data))).key == params.key


def test_key_hashes_only_what_differs_from_the_defaults():
    # Stable across releases: a stored key must not change when an option is added later
    # with a default that keeps today's behaviour (the value is sha256 of the identity text).
    assert PlanParams().identity() == "{}"
    p = PlanParams(fingers=2, mu=0.3, count=16)
    assert p.identity() == '{"count":16,"fingers":2,"mu":0.3}'
    assert p.key == hashlib.sha256(p.identity().encode()).hexdigest()[:32]
    assert p.key == "736b7e638349fb26b6bb2ab3c7574474"  # pinned: stored databases rely on it
    assert p.key != PlanParams(fingers=2, mu=0.3, count=17).key
    # A record that lacks an option (written before it existed) reads with its default.
    older = {k: v for k, v in p.to_json().items() if k != "diversity"}
    assert PlanParams.from_json(older) == p
    with pytest.raises(InputError, match="unknown search option"):
        PlanParams.from_json({**p.to_json(), "teleport": True})


def test_plan_defaults_are_the_params_defaults():
    square = pg.load([(0, 0), (1, 0), (1, 1), (0, 1)])
    assert pg.plan(square).params == PlanParams()
    assert PlanParams.database_fields() == tuple(
        n for n in FIELDS if n not in ("center", "torque_scale")
    )


#: A non-default value of every search option a parallel jaw does not use (issue 22, item 5).
_SEARCH_OPTIONS = {
    "spacing": 1.0, "count": 50, "corner_angle": 10.0, "corner_clearance": 0.5,
    "min_separation": 1.0, "diversity": 0.5, "plane_diversity": 0.5, "drop_symmetric": True,
    "refine": True, "holes": "exclude", "check_access": True, "approach_length": 5.0,
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(_SEARCH_OPTIONS))
@pytest.mark.parametrize("hand", ["points", "fingertips", "jaw"])
def test_every_search_option_is_used_or_refused_by_name(name, hand):
    """The matrix of the search options against the hands: a parallel jaw refuses each by
    name; point fingers and fingertips accept each (they sample contacts and use it)."""
    from planargrasp.grippers import Fingertips, ParallelJaw
    from planargrasp.params import _JAW_UNUSED

    # the table names every option the matrix covers but drop_symmetric, which a jaw uses
    assert (name in _JAW_UNUSED) == (name != "drop_symmetric")
    gripper = {"points": None, "fingertips": Fingertips(1.0), "jaw": ParallelJaw(30.0)}[hand]
    p = PlanParams(fingers=2, gripper=gripper, **{name: _SEARCH_OPTIONS[name]})
    if hand == "jaw" and name in _JAW_UNUSED:
        with pytest.raises(InputError, match=rf"^{name}: does not apply to a parallel jaw"):
            p.refuse_inapplicable()
    else:
        p.refuse_inapplicable()
        assert getattr(p, name) == _SEARCH_OPTIONS[name]


# a comb with a slot 6 wide and 40 deep (a finger cannot reach its walls along their normals),
# and one with a slot 36 wide (it can, with the default approach length, not with 40)
_SLOT = [(0, 0), (60, 0), (60, 70), (33, 70), (33, 30), (27, 30), (27, 70), (0, 70)]
_WIDE_SLOT = [(0, 0), (60, 0), (60, 70), (48, 70), (48, 30), (12, 30), (12, 70), (0, 70)]

#: Per option: the part it is tried on, the base options and its value (each must change the
#: answer of point fingers and fingertips; a jaw refuses it, above).
_CHANGES = {
    "spacing": ("l-shape.wkt", {}, 4.0),
    "count": ("l-shape.wkt", {}, 18),
    "corner_angle": ("l-shape.wkt", {}, 120.0),
    "corner_clearance": ("l-shape.wkt", {}, 3.0),
    "min_separation": ("l-shape.wkt", {}, lambda shape: 0.5 * shape.size),
    "diversity": ("l-shape.wkt", {}, 8.0),
    "plane_diversity": ("l-shape.wkt", {}, lambda shape: 0.15 * shape.size),
    "drop_symmetric": ("square.geojson", {}, True),
    "refine": ("l-shape.wkt", {}, True),
    "holes": ("plate-with-hole.wkt", {}, "exclude"),
    "check_access": (_SLOT, {}, True),
    "approach_length": (_WIDE_SLOT, {"check_access": True}, 40.0),
    "budget": ("l-shape.wkt", {}, 200),
}


def _answer(plan):
    """What a user sees of a plan: the contacts, the grasps, the refined ones, the sampling."""
    g = plan.grasps
    refined = None if plan.refined is None else plan.refined.points.round(9).tobytes()
    usable = None if plan.usable is None else np.asarray(plan.usable).tobytes()
    return (plan.contacts.points.round(9).tobytes(), usable, g.points.round(9).tobytes(),
            refined, plan.stats.sampled)  # fmt: skip


@pytest.mark.parametrize("name", sorted(_CHANGES))
@pytest.mark.parametrize("hand", ["points", "fingertips"])
def test_every_search_option_changes_the_answer_of_the_hands_that_use_it(name, hand):
    from helpers import SHAPES

    from planargrasp.grippers import Fingertips

    part, base, value = _CHANGES[name]
    shape = pg.load(SHAPES / part if isinstance(part, str) else part)
    value = value(shape) if callable(value) else value
    base = {"fingers": 3, "top": 5, "count": 30, **base}
    if name in ("count", "spacing"):
        base.pop("count")
    if hand == "fingertips":
        # fingertips that fit the narrow slot (2 across), elsewhere 5 % of the part's size
        base["gripper"] = Fingertips(1.0 if part is _SLOT else 0.05 * shape.size)
    plain = pg.plan(shape, **({"count": 30} if name == "spacing" else {}), **base)
    changed = pg.plan(shape, **base, **{name: value})
    assert _answer(plain) != _answer(changed), name
