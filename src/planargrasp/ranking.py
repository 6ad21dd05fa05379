"""The ranking stage: order force-closure grasps by margin and pick a diverse top k."""

from __future__ import annotations

from typing import Literal

import numpy as np

from planargrasp.contacts import Contacts, boundary_distance

__all__ = ["RankBy", "RANK_KEYS", "rank_order", "select_diverse", "drop_images"]

RankBy = Literal["epsilon", "epsilon_linf", "min_friction", "tolerance", "pfc"]

#: For each ranking: the margins it sorts by, in priority order, and whether larger is better.
#: ``tolerance`` (the certified contact-region half-width) and ``pfc`` (the Monte Carlo
#: probability of closure) break their ties by epsilon.
RANK_KEYS: dict[str, tuple[tuple[str, bool], ...]] = {
    "epsilon": (("epsilon", True), ("epsilon_linf", True), ("min_friction", False)),
    "epsilon_linf": (("epsilon_linf", True), ("epsilon", True), ("min_friction", False)),
    "min_friction": (("min_friction", False), ("epsilon", True), ("epsilon_linf", True)),
    "tolerance": (("tolerance", True), ("epsilon", True), ("epsilon_linf", True)),
    "pfc": (("pfc", True), ("epsilon", True), ("epsilon_linf", True)),
}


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
        A permutation, best first. Exact ties on every margin go to the lexicographically
        smaller contact set, so the order never depends on chunking or enumeration order.
    """
    keys = [indices[:, j] for j in range(indices.shape[1] - 1, -1, -1)]
    for name, larger_better in reversed(RANK_KEYS[rank_by]):
        if name in margins:
            value = np.asarray(margins[name], dtype=float)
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
        if len(images):
            d = np.hypot(*(p[None, :, None, :] - images[:, None, :, :]).transpose(3, 0, 1, 2))
            hausdorff = np.maximum(d.min(axis=2).max(axis=1), d.min(axis=1).max(axis=1))
            if (hausdorff <= tolerance).any():
                continue
        kept.append(int(pos))
        q = points[indices[pos]]
        new = np.einsum("sij,mj->smi", transforms[:, :, :2], q) + transforms[:, None, :, 2]
        images = np.concatenate([images, new])
    return np.array(kept, dtype=np.int64)
