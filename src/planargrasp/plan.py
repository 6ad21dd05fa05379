"""Compose the stages: shape -> contacts -> candidates -> closure -> ranking -> a Plan."""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import shapely

from planargrasp import candidates, closure, ranking
from planargrasp._arrays import readonly
from planargrasp._version import __version__
from planargrasp.contacts import Contacts, sample_contacts
from planargrasp.errors import InputError, PlanarGraspError
from planargrasp.shape import Shape, load, require_single_part

__all__ = ["Grasps", "Plan", "plan", "CONVENTIONS", "SCHEMA"]

#: Version of the JSON layout written by :meth:`Plan.to_json`.
SCHEMA = "planargrasp.plan/1"

#: The conventions every output states (see the README, "Conventions").
CONVENTIONS = MappingProxyType(
    {
        "normals": "unit, pointing into the material (the direction a finger pushes)",
        "tangent": "t = rot90(n) = (-n_y, n_x)",
        "cone_edges": "f = n +- mu t (unit normal component)",
        "wrench": "w = (f_x, f_y, ((p - center) x f) / torque_scale)",
        "force_closure": "strict: the origin is interior to the convex hull of the 2m "
        "primitive wrenches (marginal grasps are not force-closure)",
        "epsilon": "Ferrari-Canny L1: distance from the origin to the nearest facet of the hull "
        "of the primitive wrenches; 0 if not force-closure",
        "epsilon_linf": "the same on the Minkowski sum over contacts of {0, f_i1, f_i2}",
        "min_friction": "infimum of mu at which the contacts are force-closure (inf if never)",
        "orientation": "exteriors counter-clockwise, holes clockwise, y axis up",
        "s": "arc length along the contact's ring from its first vertex, in the ring's direction",
    }
)

_MARGINS = ("epsilon", "epsilon_linf", "min_friction")


@dataclass(frozen=True, eq=False)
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
    """

    indices: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    epsilon: np.ndarray
    epsilon_linf: np.ndarray
    min_friction: np.ndarray

    def __post_init__(self):
        for name in ("points", "normals", "epsilon", "epsilon_linf", "min_friction"):
            object.__setattr__(self, name, readonly(getattr(self, name), float))
        object.__setattr__(self, "indices", readonly(self.indices, np.int64))

    def __len__(self) -> int:
        return len(self.indices)

    def __getitem__(self, item) -> Grasps:
        """Return the grasps ``item`` selects (an int gives a batch of one)."""
        if isinstance(item, int | np.integer):
            item = slice(int(item), int(item) + 1 if item != -1 else None)
        return Grasps(
            **{
                name: getattr(self, name)[item]
                for name in ("indices", "points", "normals", *_MARGINS)
            }
        )


@dataclass(frozen=True, eq=False)
class Plan:
    """The result of :func:`plan`: contacts, the top grasps, and how they were found.

    Parameters
    ----------
    contacts : Contacts
        The N contacts the search used.
    grasps : Grasps
        The top G grasps, best first.
    center : (2,) float
        Torque reference point (the area centroid for a shape).
    torque_scale : float
        Torque scale rho (for a shape: the largest distance from the centroid to the outline).
    stats : mapping
        ``candidates`` (contact sets considered), ``force_closure`` (how many passed),
        ``seconds``, ``total_sets`` (C(N', m) over the N' usable contacts), ``sampled``
        (whether ``budget`` sampling was used), ``separated_out``, ``usable_contacts``.
    params : mapping
        The parameters of the search.
    conventions : mapping
        The conventions of the numbers (see :data:`CONVENTIONS`).
    shape : Shape or None
        The part, when the plan was made from one.
    fc_indices : (F, m) int, optional
        Every force-closure contact set the search found (not only the top G), for
        distributions; not written to JSON.
    fc_epsilon : (F,) float, optional
        The epsilon (L1) of each of them.
    fc_min_friction : (F,) float, optional
        Their least friction, when ``rank_by="min_friction"`` computed it.
    """

    contacts: Contacts
    grasps: Grasps
    center: np.ndarray
    torque_scale: float
    stats: dict[str, Any] = field(default_factory=dict)
    params: dict[str, Any] = field(default_factory=dict)
    conventions: dict[str, str] = field(default_factory=lambda: dict(CONVENTIONS))
    shape: Shape | None = None
    fc_indices: np.ndarray | None = field(default=None, repr=False)
    fc_epsilon: np.ndarray | None = field(default=None, repr=False)
    fc_min_friction: np.ndarray | None = field(default=None, repr=False)

    def to_json(self) -> dict:
        """Return the whole plan as a JSON-ready dict (schema :data:`SCHEMA`)."""
        c = self.contacts
        g = self.grasps
        out = {
            "schema": SCHEMA,
            "planargrasp": __version__,
            "conventions": dict(self.conventions),
            "params": _jsonable(self.params),
            "stats": _jsonable(self.stats),
            "center": self.center.tolist(),
            "torque_scale": self.torque_scale,
            "shape": None if self.shape is None else shape_json(self.shape),
            "contacts": contacts_json(c),
            "grasps": [
                {
                    "rank": k + 1,
                    "indices": g.indices[k].tolist(),
                    "points": g.points[k].tolist(),
                    "normals": g.normals[k].tolist(),
                    **{name: _num(getattr(g, name)[k]) for name in _MARGINS},
                }
                for k in range(len(g))
            ],
        }
        return out

    @classmethod
    def from_json(cls, data) -> Plan:
        """Read a plan written by :meth:`to_json` (a dict, a JSON string or a path)."""
        if isinstance(data, str | os.PathLike) and not str(data).lstrip().startswith("{"):
            path = Path(data)
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError) as exc:
                raise PlanarGraspError(f"{path}: cannot read a plan ({exc})") from None
        elif isinstance(data, str):
            data = json.loads(data)
        if not isinstance(data, dict) or data.get("schema") != SCHEMA:
            got = data.get("schema") if isinstance(data, dict) else type(data).__name__
            raise InputError(f"data: expected a plan with schema {SCHEMA!r}, got {got!r}")
        c = data["contacts"]
        contacts = Contacts(
            points=np.asarray(c["points"], dtype=float).reshape(-1, 2),
            normals=np.asarray(c["normals"], dtype=float).reshape(-1, 2),
            **{
                k: None if c.get(k) is None else np.asarray(c[k])
                for k in ("s", "ring", "edge", "ring_length")
            },
        )
        rows = data["grasps"]
        m = int(data["params"]["fingers"])
        grasps = Grasps(
            indices=np.asarray([r["indices"] for r in rows], dtype=np.int64).reshape(-1, m),
            points=np.asarray([r["points"] for r in rows], dtype=float).reshape(-1, m, 2),
            normals=np.asarray([r["normals"] for r in rows], dtype=float).reshape(-1, m, 2),
            **{name: np.asarray([float(r[name]) for r in rows], dtype=float) for name in _MARGINS},
        )
        shape = None
        if data.get("shape"):
            s = data["shape"]
            shape = Shape(
                geometry=shapely.from_wkt(s["wkt"]),
                name=s["name"],
                source=s["source"],
                units=s["units"],
                mm_per_unit=s["mm_per_unit"],
            )
        return cls(
            contacts=contacts,
            grasps=grasps,
            center=readonly(data["center"], float),
            torque_scale=float(data["torque_scale"]),
            stats=dict(data["stats"]),
            params=dict(data["params"]),
            conventions=dict(data["conventions"]),
            shape=shape,
        )


def shape_json(shape: Shape) -> dict:
    """Return a shape's identity and outline (exact WKT) as a JSON-ready dict."""
    return {
        "name": shape.name,
        "source": shape.source,
        "units": shape.units,
        "mm_per_unit": shape.mm_per_unit,
        "key": shape.key,
        "wkt": shapely.to_wkt(shape.geometry, rounding_precision=-1),
    }


def contacts_json(contacts: Contacts) -> dict:
    """Return contacts as a JSON-ready dict (``None`` for positions they do not have)."""
    return {
        name: None if getattr(contacts, name) is None else getattr(contacts, name).tolist()
        for name in ("points", "normals", "s", "ring", "edge", "ring_length")
    }


def _num(x):
    x = float(x)
    return x if math.isfinite(x) else ("inf" if x > 0 else "-inf" if x < 0 else "nan")


def _jsonable(d):
    out = {}
    for k, v in d.items():
        if isinstance(v, np.ndarray):
            v = v.tolist()
        elif isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, float) and not math.isfinite(v):
            v = _num(v)
        out[k] = v
    return out


def plan(
    source,
    *,
    fingers: int = 3,
    mu: float = 0.5,
    count: int | None = None,
    spacing: float | None = None,
    top: int = 10,
    rank_by: ranking.RankBy = "epsilon",
    method: closure.Method = "exact",
    center=None,
    torque_scale: float | None = None,
    min_separation: float = 0.0,
    diversity: float = 0.0,
    check_access: bool = False,
    approach_length: float | None = None,
    budget: int | None = None,
    rng=None,
    chunk: int = 65536,
    corner_angle: float = 15.0,
    corner_clearance: float | None = None,
    progress: bool | None = False,
) -> Plan:
    """Find the best force-closure grasps of a part.

    Parameters
    ----------
    source : Shape, str, os.PathLike or Contacts
        A part (a path is read with :func:`planargrasp.load`; it must be one connected part)
        or explicit contacts (then ``center`` defaults to (0, 0) and ``torque_scale`` to 1).
    fingers : int, default 3
        Fingers m per grasp, 1 to 8 (search cost grows like C(N, m)).
    mu : float, default 0.5
        Coulomb friction coefficient (``tan`` of the friction angle).
    count, spacing : optional
        Contact sampling (see :func:`planargrasp.sample_contacts`); ignored for Contacts.
    top : int, default 10
        How many grasps to return.
    rank_by : {"epsilon", "epsilon_linf", "min_friction"}
        Ranking margin: larger epsilon first, or smaller min_friction first. Ties go to the
        lexicographically smaller contact set.
    method : {"exact", "paper", "lp"}
        Force-closure test (see :func:`planargrasp.force_closure`). ``"paper"`` reproduces the
        paper's eq. (23) as printed, which accepts grasps that are not force-closure (their
        margins are then 0).
    center : (2,) array_like, optional
        Torque reference point; default the shape's area centroid.
    torque_scale : float, optional
        Torque scale; default the largest distance from the centroid to the outline.
    min_separation : float, default 0
        Finger width: no two contact points of a grasp closer than this straight-line
        (Euclidean) distance.
    diversity : float, default 0
        No two returned grasps whose contacts all lie within this distance of each other along
        the boundary (see :func:`planargrasp.ranking.select_diverse`).
    check_access : bool, default False
        Drop contacts that a finger cannot reach: the approach segment from ``p`` back along
        ``-normal`` over ``approach_length`` must not meet the part anywhere but at ``p``.
    approach_length : float, optional
        Length of that segment; default 10 % of the bounding-box diagonal.
    budget : int, optional
        When C(N, m) exceeds it, test a uniform random sample of ``budget`` contact sets
        (seeded by ``rng``); the stats say so.
    rng : {numpy.random.Generator, int, None}
        Randomness for ``budget`` sampling (default seed 0, so plans are reproducible).
    chunk : int, default 65536
        Contact sets per block; memory is bounded by it, results do not depend on it.
    corner_angle, corner_clearance : optional
        Contact sampling near corners (see :func:`planargrasp.sample_contacts`).
    progress : bool or None, default False
        A tqdm progress bar on stderr; ``None`` shows it only when stderr is a terminal.

    Returns
    -------
    Plan
    """
    t0 = time.perf_counter()
    fingers = _positive_int("fingers", fingers, upper=8)
    top = _positive_int("top", top)
    chunk = _positive_int("chunk", chunk)
    if not (isinstance(mu, int | float | np.floating) and math.isfinite(mu) and mu >= 0):
        raise InputError(f"mu: expected a finite friction coefficient >= 0, got {mu!r}")
    if rank_by not in ranking.RANK_KEYS:
        raise InputError(f"rank_by: expected one of {sorted(ranking.RANK_KEYS)}, got {rank_by!r}")
    if method not in ("exact", "paper", "lp"):
        raise InputError(f"method: expected 'exact', 'paper' or 'lp', got {method!r}")
    for name, value in (("min_separation", min_separation), ("diversity", diversity)):
        if not (math.isfinite(value) and value >= 0):
            raise InputError(f"{name}: expected a length >= 0, got {value!r}")
    if budget is not None:
        budget = _positive_int("budget", budget)

    shape = None
    if isinstance(source, Contacts):
        contacts = source
        if check_access:
            raise InputError("check_access: needs a shape, but source is a Contacts")
        ref = np.zeros(2) if center is None else np.asarray(center, dtype=float)
        rho = 1.0 if torque_scale is None else float(torque_scale)
    else:
        shape = source if isinstance(source, Shape) else load(source)
        require_single_part(shape)
        contacts = sample_contacts(
            shape,
            count=count,
            spacing=spacing,
            corner_angle=corner_angle,
            corner_clearance=corner_clearance,
        )
        ref = shape.centroid if center is None else np.asarray(center, dtype=float)
        rho = shape.radius if torque_scale is None else float(torque_scale)
    if ref.shape != (2,) or not np.isfinite(ref).all():
        raise InputError(f"center: expected 2 finite coordinates, got {center!r}")
    if not (math.isfinite(rho) and rho > 0):
        raise InputError(f"torque_scale: expected a positive length, got {torque_scale!r}")

    usable = np.arange(len(contacts), dtype=np.int32)  # int32 keeps F x m index lists small
    if check_access:
        length = 0.1 * shape.size if approach_length is None else float(approach_length)
        usable = np.flatnonzero(reachable(shape, contacts, length)).astype(np.int32)
    n_use = len(usable)
    total = candidates.count_combinations(n_use, fingers)
    sampled = budget is not None and total > budget
    generator = np.random.default_rng(0 if rng is None else rng)

    points, normals = contacts.points, contacts.normals
    table = closure.prepare(points, normals, mu, center=ref, torque_scale=rho)
    if sampled:
        sets = candidates.sample_combinations(n_use, fingers, budget, generator)
        blocks = (sets[i : i + chunk] for i in range(0, len(sets), chunk))
        considered = budget
    else:
        blocks = candidates.iter_combinations(n_use, fingers, chunk=chunk)
        considered = total

    found_idx, found_eps = [], []
    separated_out = 0
    bar = _progress(progress, considered)
    for block in blocks:
        idx = usable[block] if check_access else block
        if min_separation > 0:
            keep = candidates.separated(points, idx, min_separation)
            separated_out += int(len(idx) - keep.sum())
            idx = idx[keep]
        if method == "exact":
            fc = closure.force_closure_indices(table, idx)
        else:
            fc = closure.force_closure(
                points[idx], normals[idx], mu, method=method, center=ref, torque_scale=rho
            )
        idx = idx[fc]
        found_idx.append(idx)
        found_eps.append(
            closure.epsilon_indices(table, idx, norm="l1", verdicts=_known(method, len(idx)))
        )
        if bar is not None:
            bar.update(len(block))
    if bar is not None:
        bar.close()

    fc_idx = np.concatenate(found_idx) if found_idx else np.zeros((0, fingers), np.int32)
    fc_eps = np.concatenate(found_eps) if found_eps else np.zeros(0)
    fc_minf = None
    margins = {"epsilon": fc_eps}
    # Rank only as deep as needed: the top k, or more while diversity filtering needs them.
    limit = top if diversity <= 0 else max(8 * top, 256)
    while True:
        if rank_by == "min_friction":
            # Score only a pool that provably holds the `limit` grasps of least friction.
            pool = _least_friction_pool(points, normals, ref, rho, fc_idx, mu, limit)
            pool_minf = closure.min_friction(points[fc_idx[pool]], normals[fc_idx[pool]])
            order = pool[
                ranking.rank_order(fc_idx[pool], {"min_friction": pool_minf}, rank_by, limit=limit)
            ]
            complete = len(pool) == len(fc_idx)
            if complete:
                fc_minf = pool_minf
        elif rank_by == "epsilon_linf":
            pool, pool_linf = _linf_pool(table, fc_idx, fc_eps, limit, method)
            order = pool[
                ranking.rank_order(fc_idx[pool], {"epsilon_linf": pool_linf}, rank_by, limit=limit)
            ]
            complete = len(pool) == len(fc_idx)
        else:
            order = ranking.rank_order(fc_idx, margins, rank_by, limit=limit)
            complete = len(order) == len(fc_idx)
        chosen = ranking.select_diverse(fc_idx, order, contacts, top, diversity)
        if len(chosen) == top or complete:
            break
        limit *= 4
    best = fc_idx[chosen]
    gp, gn = points[best], normals[best]
    grasps = Grasps(
        indices=best,
        points=gp,
        normals=gn,
        epsilon=closure.epsilon(gp, gn, mu, center=ref, torque_scale=rho, norm="l1"),
        epsilon_linf=closure.epsilon(gp, gn, mu, center=ref, torque_scale=rho, norm="linf"),
        min_friction=closure.min_friction(gp, gn),
    )
    stats = {
        "candidates": int(considered),
        "total_sets": int(total),
        "sampled": bool(sampled),
        "separated_out": int(separated_out),
        "force_closure": int(len(fc_idx)),
        "usable_contacts": int(n_use),
        "contacts": int(len(contacts)),
        "returned": int(len(grasps)),
        "seconds": time.perf_counter() - t0,
    }
    params = {
        "fingers": fingers,
        "mu": float(mu),
        "friction_angle_deg": math.degrees(math.atan(mu)),
        "count": len(contacts),
        "spacing": spacing,
        "top": top,
        "rank_by": rank_by,
        "method": method,
        "min_separation": min_separation,
        "diversity": diversity,
        "check_access": check_access,
        "budget": budget,
        "chunk": chunk,
        "corner_angle": corner_angle,
        "corner_clearance": corner_clearance,
    }
    return Plan(
        contacts=contacts,
        grasps=grasps,
        center=readonly(ref, float),
        torque_scale=float(rho),
        stats=stats,
        params=params,
        shape=shape,
        fc_indices=readonly(fc_idx, np.int32, copy=False),
        fc_epsilon=readonly(fc_eps, float, copy=False),
        fc_min_friction=None if fc_minf is None else readonly(fc_minf, float),
    )


def _known(method, k):
    """Verdicts already decided by the exact test (all True), so epsilon need not redo them."""
    return np.ones(k, dtype=bool) if method == "exact" else None


def _linf_pool(table, fc_idx, fc_eps, want, method):
    """Return a pool holding the ``want`` grasps of largest epsilon_linf, and their margins.

    For a force-closure grasp ``epsilon <= epsilon_linf <= m * epsilon``: the Minkowski sum of
    the triangles ``{0, w_i1, w_i2}`` contains the hull of the wrenches and lies inside ``m``
    times it. So once the ``T`` grasps of largest epsilon are scored, no other grasp can beat
    the ``want``-th best epsilon_linf among them if ``m`` times the next epsilon is below it.

    Returns
    -------
    pool : (P,) int
        Positions into ``fc_idx``.
    linf : (P,) float
        Their epsilon_linf.
    """
    m = fc_idx.shape[1]
    size = max(4 * want, 1024)
    linf = np.zeros(0)
    while True:
        # The top ``size + 1`` by epsilon; the pool scored so far is a prefix of it.
        pool = ranking.rank_order(fc_idx, {"epsilon": fc_eps}, "epsilon", limit=size + 1)
        last = len(pool) <= size
        nxt = None if last else fc_eps[pool[-1]]
        pool = pool if last else pool[:-1]
        new = pool[len(linf) :]
        linf = np.concatenate(
            [
                linf,
                closure.epsilon_indices(
                    table, fc_idx[new], norm="linf", verdicts=_known(method, len(new))
                ),
            ]
        )
        if last:
            return pool, linf
        kth = np.partition(linf, len(linf) - want)[len(linf) - want]
        if m * nxt * (1 + 1e-9) < kth:
            return pool, linf
        size *= 4


def _least_friction_pool(points, normals, center, rho, fc_idx, mu, want):
    """Positions into ``fc_idx`` of a pool that holds its ``want`` grasps of least friction.

    Force closure only grows with mu, so the grasps still force-closure at ``mu' < mu`` are
    exactly those whose least friction is below ``mu'``, and every grasp left out has a larger
    one than every grasp kept. Halve ``mu'`` while at least ``2 * want`` grasps stay (at most
    30 times), testing each trial with the exact kernel (millions of sets per second) instead
    of computing the least friction of all of them (tens of thousands per second).
    """
    pool = np.arange(len(fc_idx))
    trial = float(mu)
    for _ in range(30):
        if len(pool) <= 2 * want:
            break
        trial /= 2.0
        table = closure.prepare(points, normals, trial, center=center, torque_scale=rho)
        ok = closure.force_closure_indices(table, fc_idx[pool])
        if ok.sum() < 2 * want:
            break
        pool = pool[ok]
    return pool


def reachable(shape: Shape, contacts: Contacts, length: float) -> np.ndarray:
    """Tell which contacts a finger can reach from outside along the normal.

    Parameters
    ----------
    shape : Shape
    contacts : Contacts
        ``N`` contacts on the shape's boundary.
    length : float
        Approach length: the finger travels from ``p - length * n`` to ``p``.

    Returns
    -------
    (N,) bool
        True where that segment meets the part only at its end ``p``.

    Notes
    -----
    The segment is tested from ``p - 1e-7 * size * n`` outward, so touching the boundary at
    the contact itself does not count as blocked; any other contact with the part (its
    interior or its boundary: a hole's opposite wall, a concavity's far side) blocks it.
    """
    if not (math.isfinite(length) and length > 0):
        raise InputError(f"approach_length: expected a positive length, got {length!r}")
    eps = 1e-7 * shape.size
    p, n = contacts.points, contacts.normals
    segments = shapely.linestrings(np.stack([p - eps * n, p - length * n], axis=1))
    shapely.prepare(shape.geometry)
    return ~shapely.intersects(shape.geometry, segments)


def _positive_int(name, value, upper=None):
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise InputError(f"{name}: expected a positive integer, got {value!r}")
    if upper is not None and value > upper:
        raise InputError(f"{name}: expected at most {upper}, got {value!r}")
    return int(value)


def _progress(progress, total):
    if progress is False:
        return None
    from tqdm import tqdm

    return tqdm(
        total=total,
        unit="sets",
        unit_scale=True,
        disable=None if progress is None else not progress,
        leave=False,
    )
