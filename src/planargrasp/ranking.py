"""The ranking stage: order force-closure grasps by margin and pick a diverse top k."""

from __future__ import annotations

from typing import Literal

import numpy as np

from planargrasp import closure
from planargrasp.contacts import Contacts, boundary_distance
from planargrasp.errors import InputError

__all__ = [
    "RANK_KEYS",
    "TIE_DIGITS",
    "TIE_SLACK",
    "by_epsilon",
    "NeedMore",
    "RankBy",
    "drop_images",
    "hausdorff_to",
    "known_verdicts",
    "least_friction_pool",
    "limit_for",
    "linf_pool",
    "rank",
    "rank_order",
    "scored_until_settled",
    "select_diverse",
    "tie_key",
    "want_for",
]

RankBy = Literal["epsilon", "epsilon_linf", "min_friction", "tolerance", "pfc", "task"]

#: For each ranking: the margins it sorts by, in priority order, and whether larger is better
#: (epsilon and epsilon_linf compared to :data:`TIE_DIGITS` digits, :func:`tie_key`).
#: ``tolerance`` (the certified contact-region half-width) and ``pfc`` (the Monte Carlo
#: probability of closure) break their ties by epsilon, as ``task`` (the least per-finger
#: force that holds the task, smaller first) does.
RANK_KEYS: dict[str, tuple[tuple[str, bool], ...]] = {
    "epsilon": (("epsilon", True), ("epsilon_linf", True), ("min_friction", False)),
    "epsilon_linf": (("epsilon_linf", True), ("epsilon", True), ("min_friction", False)),
    "min_friction": (("min_friction", False), ("epsilon", True), ("epsilon_linf", True)),
    "tolerance": (("tolerance", True), ("epsilon", True), ("epsilon_linf", True)),
    "pfc": (("pfc", True), ("epsilon", True), ("epsilon_linf", True)),
    "task": (("required_force", False), ("epsilon", True), ("epsilon_linf", True)),
}


#: Significant digits to which epsilon and epsilon_linf are compared when ranking: the mirror
#: images of one grasp on a symmetric part have the same margins mathematically but differ in
#: their last bits, and a plan must not order them by rounding noise (the next margin decides).
TIE_DIGITS = 12

#: Relative slack that keeps every set tied with the ``want``-th best at :data:`TIE_DIGITS`
#: (a rounding step of 12 digits is at most ``1e-11`` of the value): a search that drops sets
#: below a threshold drops only those below ``threshold * (1 - TIE_SLACK)``.
TIE_SLACK = 2e-11

#: The margins compared to :data:`TIE_DIGITS` digits.
_TIED = ("epsilon", "epsilon_linf")


def tie_key(values) -> np.ndarray:
    """Return ``values`` rounded to :data:`TIE_DIGITS` significant digits (the ranking's key).

    Parameters
    ----------
    values : array_like of float
        Margins (zeros, infinities and NaN are returned unchanged).

    Returns
    -------
    ndarray of float
        Equal for values that agree to 12 significant digits (up to a rounding boundary).

    Examples
    --------
    >>> x = 0.3277725240566236
    >>> bool(tie_key(x) == tie_key(np.nextafter(x, 0))), bool(tie_key(x) == tie_key(0.3277))
    (True, False)
    """
    v = np.array(values, dtype=float)
    nz = np.isfinite(v) & (v != 0)
    if nz.any():
        scale = 10.0 ** (TIE_DIGITS - 1 - np.floor(np.log10(np.abs(v[nz]))))
        v[nz] = np.round(v[nz] * scale) / scale
    return v


def rank_order(
    indices: np.ndarray,
    margins: dict[str, np.ndarray],
    rank_by: RankBy,
    *,
    limit: int | None = None,
) -> np.ndarray:
    """Order grasps best first, deterministically.

    Parameters
    ----------
    indices : (F, m) int
        Contact sets (sorted rows).
    margins : dict of str to (F,) float
        Available margins among ``epsilon``, ``epsilon_linf`` and ``min_friction``; the
        ``rank_by`` one is required, the others break ties when present.
    rank_by : {"epsilon", "epsilon_linf", "min_friction"}
        Larger epsilon is better; smaller min_friction is better.
    limit : int, optional
        Return only the first ``limit`` positions of the order (the same ones the full order
        starts with), found by a partition on the main margin first: far cheaper than sorting
        millions of grasps to keep ten.

    Returns
    -------
    (F,) or (limit,) int
        A permutation, best first. epsilon and epsilon_linf are compared to
        :data:`TIE_DIGITS` significant digits (:func:`tie_key`); ties on every margin go to
        the lexicographically smaller contact set, so the order never depends on chunking,
        enumeration order or rounding noise.
    """
    keys = [indices[:, j] for j in range(indices.shape[1] - 1, -1, -1)]
    for name, larger_better in reversed(RANK_KEYS[rank_by]):
        if name in margins:
            value = np.asarray(margins[name], dtype=float)
            if name in _TIED:
                value = tie_key(value)
            keys.append(-value if larger_better else value)
    main = keys[-1]
    if limit is None or limit >= len(main):
        return np.lexsort(keys)
    if limit <= 0:
        return np.zeros(0, dtype=np.int64)
    # Everything at least as good as the limit-th best main key (ties included), then sort.
    threshold = np.partition(main, limit - 1)[limit - 1]
    sel = np.flatnonzero(main <= threshold)
    return sel[np.lexsort([k[sel] for k in keys])][:limit]


def scored_until_settled(score, epsilon, top: int, ceiling: float = 1.0):
    """Score a pool, best epsilon first, only as far as its top by that score needs.

    The pool is ranked by the score (larger first, NaN: left out), ties by epsilon (larger
    first). It is scored in batches of ``top``, in its own order: descending epsilon to
    :func:`tie_key` digits. Once ``top`` scored values equal ``ceiling``, the largest value
    the score can take (a probability's 1), and the last of those in pool order has an
    epsilon strictly above the next unscored one's, no grasp left unscored can enter the
    top: at best it equals the ceiling and loses the tie. The rest stays unscored. Each
    grasp's score must not depend on which others are scored with it.

    Parameters
    ----------
    score : callable
        ``score(positions (k,) int) -> (k,) float``, the pool's scores at those positions.
    epsilon : (n,) float
        The pool's epsilon, in pool order (non-increasing to :func:`tie_key` digits).
    top : int
    ceiling : float, default 1.0

    Returns
    -------
    (n,) float
        The scores, NaN where not scored (a NaN from ``score`` too: left out).
    int
        How many were scored (a prefix of the pool).

    Examples
    --------
    >>> values = np.array([1.0, 0.9, 1.0, 1.0, 0.5])
    >>> got, n = scored_until_settled(lambda k: values[k], np.array([5.0, 4, 3, 2, 1]), 2)
    >>> n, got.tolist()[:n]
    (4, [1.0, 0.9, 1.0, 1.0])
    """
    eps = tie_key(np.asarray(epsilon, dtype=float))
    n, step = len(eps), max(int(top), 1)
    out = np.full(n, np.nan)
    done = 0
    while done < n:
        nxt = min(n, done + step)
        out[done:nxt] = np.asarray(score(np.arange(done, nxt)), dtype=float)
        done = nxt
        at_ceiling = np.flatnonzero(out[:done] == ceiling)
        if done < n and len(at_ceiling) >= top and eps[at_ceiling[top - 1]] > eps[done]:
            break
    return out, done


def select_diverse(
    indices: np.ndarray, order: np.ndarray, contacts: Contacts, top: int, diversity: float
) -> np.ndarray:
    """Pick up to ``top`` grasps in ``order``, skipping near-copies of grasps already picked.

    Parameters
    ----------
    indices : (F, m) int
        Contact sets.
    order : (F,) int
        Ranking, best first (from :func:`rank_order`).
    contacts : Contacts
        The contacts the indices refer to (for distances along the boundary).
    top : int
        Most grasps to return.
    diversity : float
        Two grasps are near-copies when every contact of each lies within ``diversity`` (along
        the boundary) of some contact of the other: their Hausdorff distance along the boundary
        is at most ``diversity``. ``0`` keeps only exact duplicates apart, i.e. no filtering.

    Returns
    -------
    (G,) int
        Positions into ``indices``, best first, ``G <= top``.
    """
    if diversity <= 0:
        return order[:top]
    picked: list[int] = []
    chosen = np.zeros((0, indices.shape[1]), dtype=indices.dtype)
    for pos in order:
        if len(picked) == top:
            break
        row = indices[pos]
        if len(chosen):
            # d[g, a, b]: distance from contact a of the candidate to contact b of grasp g.
            d = boundary_distance(contacts, row[None, :, None], chosen[:, None, :])
            forward = d.min(axis=2).max(axis=1)
            backward = d.min(axis=1).max(axis=1)
            if np.any(np.maximum(forward, backward) <= diversity):
                continue
        picked.append(int(pos))
        chosen = np.vstack([chosen, row])
    return np.array(picked, dtype=np.int64)


def edge_labels(contacts: Contacts) -> np.ndarray:
    """Label each contact by where it pushes: its ring and edge, and its normal or corner.

    Contacts sampled on one straight edge (one ring, one edge, one normal) share a label; a
    convex corner's rolling contacts (one vertex, one contact per normal of its cone, all at
    the same point) share one too: a fingertip rolled around the corner is the same grasp.

    Returns
    -------
    (N,) int
    """
    if contacts.edge is None or contacts.ring is None:
        raise InputError("distinct: needs the contacts' edges (Contacts with ring and edge)")
    ring, points = contacts.ring, contacts.points
    at = np.column_stack([ring, points])
    _, where, count = np.unique(at, axis=0, return_inverse=True, return_counts=True)
    corner = count[where.reshape(-1)] > 1  # several contacts at one point: a corner's cone
    rest = np.where(corner[:, None], points, np.round(contacts.normals, 9) + 0.0)  # -0.0 is 0.0
    key = np.column_stack([ring, contacts.edge, corner, rest])
    return np.unique(key, axis=0, return_inverse=True)[1].reshape(-1)


def drop_same_edges(indices: np.ndarray, order: np.ndarray, contacts: Contacts) -> np.ndarray:
    """Leave out, in ``order``, every grasp whose contacts lie on the edges of a better one.

    Two grasps are on the same edges when their contacts, as multisets, have the same
    :func:`edge_labels`: the same fingers slid along the same edges. Only the first of each
    group in ``order`` stays, so on any prefix of a ranking this keeps exactly the grasps the
    whole ranking keeps in that prefix.

    Parameters
    ----------
    indices : (F, m) int
        Contact sets.
    order : (P,) int
        Positions into ``indices``, best first.
    contacts : Contacts
        With ``ring`` and ``edge``.

    Returns
    -------
    (Q,) int
        The positions of ``order`` kept, in its order.
    """
    if len(order) == 0:
        return order
    keys = np.sort(edge_labels(contacts)[indices[order]], axis=1)
    first = np.unique(keys, axis=0, return_index=True)[1]
    return order[np.sort(first)]


def hausdorff_to(points: np.ndarray, images: np.ndarray) -> np.ndarray:
    """Return the planar Hausdorff distance of ``points (m, 2)`` to each of ``images (S, k, 2)``.

    Every point lies within it of a point of the image, and every point of the image within
    it of a point.

    Examples
    --------
    >>> pts = np.array([[0.0, 0], [1, 0]])
    >>> hausdorff_to(pts, np.array([[[1.0, 0], [0, 0]], [[0, 2], [1, 0]]]))
    array([0., 2.])
    """
    d = np.hypot(*(points[None, :, None, :] - images[:, None, :, :]).transpose(3, 0, 1, 2))
    return np.maximum(d.min(axis=2).max(axis=1), d.min(axis=1).max(axis=1))


def drop_images(
    indices: np.ndarray, order: np.ndarray, points: np.ndarray, transforms, tolerance: float
) -> np.ndarray:
    """Leave out, in ``order``, every grasp that is an image of a better one kept.

    Parameters
    ----------
    indices : (F, m) int
        Contact sets.
    order : (P,) int
        Ranking, best first (a prefix of it is enough).
    points : (N, 2) float
        The contact points the indices refer to.
    transforms : (S, 2, 3) float
        Maps ``x -> A x + b`` (a part's symmetries; include the identity to also drop grasps
        that are near copies of a kept one in the plane).
    tolerance : float
        Grasp ``g`` is an image of grasp ``h`` under ``T`` when every contact of ``T(g)`` lies
        within ``tolerance`` of a contact of ``h`` and back (a Hausdorff distance in the plane).

    Returns
    -------
    (G,) int
        The positions of ``order`` that are kept, best first.

    Examples
    --------
    >>> pts = np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]])
    >>> half_turn = np.array([[[-1.0, 0, 0], [0, -1, 0]]])
    >>> drop_images(np.array([[0, 2], [1, 3], [0, 1]]), np.arange(3), pts, half_turn, 1e-9)
    array([0, 2])
    """
    transforms = np.asarray(transforms, dtype=float).reshape(-1, 2, 3)
    if not len(transforms):
        return np.asarray(order, dtype=np.int64)
    kept: list[int] = []
    images = np.zeros((0, indices.shape[1], 2))  # every transform of every kept grasp
    for pos in np.asarray(order):
        p = points[indices[pos]]  # (m, 2)
        if len(images) and (hausdorff_to(p, images) <= tolerance).any():
            continue
        kept.append(int(pos))
        q = points[indices[pos]]
        new = np.einsum("sij,mj->smi", transforms[:, :, :2], q) + transforms[:, None, :, 2]
        images = np.concatenate([images, new])
    return np.array(kept, dtype=np.int64)


# --------------------------------------------------------------------------------------------
# pools: rank a search's kept sets as deep as the ranking needs, and prove it
# --------------------------------------------------------------------------------------------


class NeedMore(Exception):
    """The sets kept do not prove the ranking: search again keeping more."""


def limit_for(p, filtered):
    """How many of the best the ranking orders before its filters (it may ask for more)."""
    base = max(4 * p.top, 40) if p.rank_by in ("tolerance", "pfc") else p.top
    return max(8 * base, 256) if filtered else base


def want_for(p, filtered):
    """How many of the best by epsilon the ranking needs exactly (it may ask for more)."""
    limit = limit_for(p, filtered)
    if p.rank_by == "epsilon_linf":
        return max(4 * limit, 1024) + 1
    return limit


def known_verdicts(method, k):
    """Verdicts already decided by the exact test (all True), so epsilon need not redo them."""
    return np.ones(k, dtype=bool) if method == "exact" else None


def rank(p, table, contacts, fc_idx, fc_eps, images=(), rest=None):
    """Positions into ``fc_idx`` of the top grasps, and the margins scored on the way.

    ``rest``: when the search left sets out, every one of them has an epsilon below it
    (None: ``fc_idx`` holds every force-closure set). Raises :class:`NeedMore` when the sets
    kept cannot prove the top.

    Returns
    -------
    chosen : (G,) int
    scored : dict
        ``{"epsilon_linf": (F,)}`` or ``{"min_friction": (F,)}`` when the ranking computed
        that margin (NaN where it did not need to), else empty.
    complete : bool
        Whether ``scored`` covers every force-closure grasp.
    """
    points, normals = contacts.points, contacts.normals
    # Rank only as deep as needed: the top k, or more while the filters need them.
    filtered = p.diversity > 0 or bool(images) or p.distinct
    limit = max(8 * p.top, 256) if filtered else p.top
    while True:
        if p.rank_by == "min_friction":
            # Score only a pool that provably holds the `limit` grasps of least friction.
            pool = least_friction_pool(table, fc_idx, limit)
            values = closure.min_friction(points[fc_idx[pool]], normals[fc_idx[pool]])
        elif p.rank_by == "epsilon_linf":
            pool, values = linf_pool(table, fc_idx, fc_eps, limit, p.method, rest)
        else:
            pool, values = None, None
        if pool is None:
            order = by_epsilon(table, fc_idx, fc_eps, limit, p.method)
            complete = len(order) == len(fc_idx)
        else:
            sub = rank_order(fc_idx[pool], {p.rank_by: values}, p.rank_by, limit=limit)
            order = pool[sub]
            complete = len(pool) == len(fc_idx)
        if p.distinct:  # one grasp per set of edges: the first of each in the ranking
            order = drop_same_edges(fc_idx, order, contacts)
        for transforms, tolerance in images:  # near copies in the plane, symmetric images
            order = drop_images(fc_idx, order, points, transforms, tolerance)
        chosen = select_diverse(fc_idx, order, contacts, p.top, p.diversity)
        if len(chosen) == p.top:
            break
        if complete:
            if rest is not None:
                raise NeedMore
            break
        limit *= 4
    if pool is None:
        return chosen, {}, False
    full = np.full(len(fc_idx), np.nan)
    full[pool] = values
    return chosen, {p.rank_by: full}, len(pool) == len(fc_idx)


def by_epsilon(table, fc_idx, fc_eps, limit, method):
    """Positions into ``fc_idx`` of the ``limit`` best by epsilon, ties by epsilon_linf.

    Epsilon is compared to :data:`TIE_DIGITS` digits (:func:`tie_key`); the epsilon_linf of
    the sets tied with another one of the top (the group at the boundary included) is
    computed to order them, then the contact sets decide. A search that kept every set within
    :data:`TIE_SLACK` of its threshold holds every member of the boundary group.
    """
    order = rank_order(fc_idx, {"epsilon": fc_eps}, "epsilon", limit=limit)
    if not len(order):
        return order
    key = tie_key(fc_eps)
    sel = np.flatnonzero(key >= key[order[-1]])  # the top and everything tied with it
    _, inv, counts = np.unique(key[sel], return_inverse=True, return_counts=True)
    tied = counts[inv] > 1
    if not tied.any():
        return order
    linf = np.zeros(len(sel))  # a set tied with no other keeps its place whatever this is
    linf[tied] = closure.epsilon_indices(
        table, fc_idx[sel[tied]], norm="linf", verdicts=known_verdicts(method, int(tied.sum()))
    )
    margins = {"epsilon": fc_eps[sel], "epsilon_linf": linf}
    return sel[rank_order(fc_idx[sel], margins, "epsilon", limit=limit)]


def linf_pool(table, fc_idx, fc_eps, want, method, rest=None):
    """Return a pool holding the ``want`` grasps of largest epsilon_linf, and their margins.

    For a force-closure grasp ``epsilon <= epsilon_linf <= m * epsilon``: the Minkowski sum of
    the triangles ``{0, w_i1, w_i2}`` contains the hull of the wrenches and lies inside ``m``
    times it. So once the ``T`` grasps of largest epsilon are scored, no other grasp can beat
    the ``want``-th best epsilon_linf among them if ``m`` times the next epsilon is below it.
    ``rest`` bounds the epsilon of the sets the search left out (see :func:`rank`): with it,
    the whole pool must beat ``m * rest`` too, else :class:`NeedMore`.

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
        pool = rank_order(fc_idx, {"epsilon": fc_eps}, "epsilon", limit=size + 1)
        last = len(pool) <= size
        nxt = None if last else fc_eps[pool[-1]]
        pool = pool if last else pool[:-1]
        new = pool[len(linf) :]
        linf = np.concatenate(
            [
                linf,
                closure.epsilon_indices(
                    table, fc_idx[new], norm="linf", verdicts=known_verdicts(method, len(new))
                ),
            ]
        )
        if last and rest is None:
            return pool, linf
        if last and len(linf) < want:
            raise NeedMore
        kth = np.partition(linf, len(linf) - want)[len(linf) - want]
        if last:
            if m * rest * (1 + 1e-9) < kth:
                return pool, linf
            raise NeedMore
        if m * nxt * (1 + 1e-9) < kth:
            return pool, linf
        size *= 4


def least_friction_pool(table, fc_idx, want):
    """Positions into ``fc_idx`` of a pool that holds its ``want`` grasps of least friction.

    Force closure only grows with mu, so the grasps still force-closure at ``mu' < mu`` are
    exactly those whose least friction is below ``mu'``, and every grasp left out has a larger
    one than every grasp kept. Halve ``mu'`` while at least ``2 * want`` grasps stay (at most
    30 times), testing each trial with the exact kernel (millions of sets per second) instead
    of computing the least friction of all of them (tens of thousands per second).
    """
    pool = np.arange(len(fc_idx))
    trial = table.mu
    for _ in range(30):
        if len(pool) <= 2 * want:
            break
        trial /= 2.0
        half = closure.prepare(
            table.points,
            table.normals,
            trial,
            center=table.center,
            torque_scale=table.torque_scale,
            validate=False,
        )
        ok = closure.force_closure_indices(half, fc_idx[pool])
        if ok.sum() < 2 * want:
            break
        pool = pool[ok]
    return pool
