"""The parallel-jaw planner: decide every jaw placement exactly, keep the best distinct ones."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planargrasp import closure
from planargrasp._checks import CORNER_ANGLE
from planargrasp.contacts import Contacts
from planargrasp.grippers._jaw import (
    FLAT_FRACTION,
    boundary_edges,
    jaw_candidates,
    jaw_sweep_clear,
)
from planargrasp.ranking import hausdorff_to, scored_until_settled, tie_key
from planargrasp.shape import symmetries

#: With ``drop_symmetric``, a jaw grasp whose contact ends lie within this fraction of the part's
#: size of an image of a better one under the part's symmetries is left out (the placements
#: are on a grid of angles and offsets, so an image is found to about that).
SYMMETRY_RTOL = 0.01


@dataclass(frozen=True, eq=False)
class JawPlan:
    """What :func:`plan_jaw` found: the chosen placements as 4-contact grasps, and why.

    Attributes
    ----------
    contacts : Contacts
        The ``4 G`` contacts of the chosen placements (the two ends of each jaw's contact).
    points, normals : (G, 4, 2) float
    epsilon, epsilon_linf, min_friction : (G,) float
    force_closure : (G,) bool
    center, theta, opening : (G, 2), (G,), (G,) float
        The jaw pose of each grasp (centre, closing angle in radians, opening).
    placements, fitting, force_closure_count : int
        Placements tried, those whose opening fits, those force-closure.
    notes : tuple of str
    """

    contacts: Contacts
    points: np.ndarray
    normals: np.ndarray
    epsilon: np.ndarray
    epsilon_linf: np.ndarray
    min_friction: np.ndarray
    force_closure: np.ndarray
    center: np.ndarray
    theta: np.ndarray
    opening: np.ndarray
    placements: int
    fitting: int
    force_closure_count: int
    notes: tuple


def plan_jaw(shape, p, ref, rho, score=None, ceiling=None) -> JawPlan:
    """Plan for a parallel jaw: close the jaws over every placement (see :func:`jaw_candidates`).

    The placements whose opening fits are decided by the exact kernel at ``mu``; the top ones
    by the ranking margin (then the smaller opening, the smaller angle and offset) that the
    swept jaws leave clear of the part are returned, each distinct contact geometry once.

    Parameters
    ----------
    shape : Shape
    p : PlanParams
        The plan's parameters (``p.gripper`` a :class:`ParallelJaw`).
    ref : (2,) float
        Torque reference point.
    rho : float
        Torque scale.
    score : callable, optional
        ``score(center (K, 2), theta (K,), points=, normals=) -> (K,)``, higher first
        (NaN: leave the placement out): with it the best
        ``max(4 top, 40)`` placements by epsilon are ranked by their score (ties: epsilon)
        and the top kept (``rank_by`` ``"tolerance"`` or ``"pfc"``). A score with a
        ``bound(points, normals) -> (K,)`` attribute (an upper bound of the score, higher
        first) also pools the fitting placements that are not force-closure, by that bound
        (``rank_by="task"``: a grasp that is not force-closure may hold a task).
    ceiling : float, optional
        The largest value ``score`` can take (a probability's 1): the pool is then scored in
        its epsilon order only as far as its top needs (:func:`ranking.scored_until_settled`;
        the score of a placement must not depend on the others scored with it).
    """
    jaw = p.gripper
    cand = jaw_candidates(shape, jaw)
    fit = np.flatnonzero(cand.fits)
    pts, nrm = cand.points[fit], cand.normals[fit]
    kw = {"center": ref, "torque_scale": rho}
    fc = np.asarray(_distinct(closure.force_closure, pts, nrm, p.mu, method=p.method), bool)
    ok = fit[fc]
    ways = _ways(shape, p, cand, ok)
    eps = _distinct(closure.epsilon, cand.points[ok], cand.normals[ok], p.mu, **kw)
    bound = getattr(score, "bound", None)
    if score is None:
        chosen, blocked = _choose(shape, p, cand, ok, eps, kw)
    elif bound is not None:  # the force-closure pool, and the others pooled by the bound
        pool = p.replace(rank_by="epsilon", top=max(4 * p.top, 40))
        c_fc, b_fc = _choose(shape, pool, cand, ok, eps, kw)
        rest = fit[~fc]
        c_rest, b_rest = _choose(shape, pool, cand, rest, bound(cand.points[rest],
                                 cand.normals[rest]), kw)  # fmt: skip
        ok = np.concatenate([ok[c_fc], rest[c_rest]])
        eps = np.concatenate([eps[c_fc], np.zeros(len(c_rest))])  # not force-closure: 0
        chosen, blocked = np.arange(len(ok)), b_fc + b_rest
    else:
        pool = p.replace(rank_by="epsilon", top=max(4 * p.top, 40))
        chosen, blocked = _choose(shape, pool, cand, ok, eps, kw)
    if score is not None:
        sel = ok[chosen]

        def scores(k):
            return np.asarray(score(cand.center[sel[k]], cand.theta[sel[k]],
                                    points=cand.points[sel[k]], normals=cand.normals[sel[k]]),
                              dtype=float)  # fmt: skip

        if ceiling is None:
            key = scores(np.arange(len(sel)))
        else:  # scored in the pool's epsilon order only as far as the top needs
            key, n = scored_until_settled(scores, eps[chosen], p.top, ceiling)
            chosen, key = chosen[:n], key[:n]
        order = np.lexsort((-eps[chosen], -key))
        chosen = chosen[order[~np.isnan(key[order])]][: p.top]  # NaN: a placement left out
    best = ok[chosen]
    g_pts, g_nrm = cand.points[best], cand.normals[best]
    return JawPlan(
        contacts=_contacts(shape, cand, best),
        points=g_pts,
        normals=g_nrm,
        epsilon=eps[chosen],
        epsilon_linf=_distinct(closure.epsilon, g_pts, g_nrm, p.mu, norm="linf", **kw),
        min_friction=_distinct(closure.min_friction, g_pts, g_nrm),
        force_closure=_distinct(closure.force_closure, g_pts, g_nrm, p.mu),
        center=cand.center[best],
        theta=cand.theta[best],
        opening=cand.opening[best],
        placements=int(len(cand.theta)),
        fitting=int(len(fit)),
        force_closure_count=int(len(ok)),
        notes=_notes(p, cand, fit, ok, pts, nrm, blocked) + ways,
    )


def _choose(shape, p, cand, ok, eps, kw):
    """Return the positions in ``ok`` of the top placements the jaws can sweep to.

    Ranked by the margin (epsilon and epsilon_linf to 12 digits, :func:`ranking.tie_key`),
    then the next margin (epsilon_linf after epsilon, epsilon after the others), then the
    smaller opening, angle and offset. By default one per way of holding the part: the
    placements whose jaws push on the same features (:func:`contact_features`) are one
    grasp, its best placement (``all_placements`` keeps every placement, each distinct contact
    geometry once). With ``drop_symmetric`` a grasp that is an image of a better one under
    the part's symmetries (:func:`planargrasp.shape.symmetries`) is left out too.
    """
    if p.rank_by == "epsilon":
        key = -tie_key(eps)
        # ties (mirror images on a symmetric part) by epsilon_linf, as for point fingers
        _, inv, counts = np.unique(key, return_inverse=True, return_counts=True)
        tied = counts[inv.ravel()] > 1
        second = np.zeros(len(ok))
        second[tied] = -tie_key(
            _distinct(
                closure.epsilon,
                cand.points[ok[tied]],
                cand.normals[ok[tied]],
                p.mu,
                norm="linf",
                **kw,
            )
        )
    elif p.rank_by == "epsilon_linf":
        key = -tie_key(_distinct(closure.epsilon, cand.points[ok], cand.normals[ok], p.mu,
                                 norm="linf", **kw))  # fmt: skip
        second = -tie_key(eps)
    else:
        key = _distinct(closure.min_friction, cand.points[ok], cand.normals[ok])
        second = -tie_key(eps)
    order = np.lexsort((cand.offset[ok], cand.theta[ok], cand.opening[ok], second, key))
    group = np.arange(len(order))  # every placement its own group
    if not p.all_placements:
        order, group = _one_per_group(shape, cand, ok, order, CORNER_ANGLE)
    size = shape.size
    turns = symmetries(shape) if p.drop_symmetric else np.zeros((0, 2, 3))
    images = np.zeros((0, 4, 2))  # the chosen grasps' images under the part's symmetries
    chosen, seen, taken, blocked = [], set(), set(), 0
    for q, g in zip(order.tolist(), group.tolist(), strict=True):
        geom = tuple(np.round(cand.points[ok[q]].ravel() / (1e-9 * size)).astype(np.int64))
        if geom in seen or g in taken:
            continue
        seen.add(geom)
        i = ok[q]
        if len(images) and (hausdorff_to(cand.points[i], images) <= SYMMETRY_RTOL * size).any():
            continue
        if not jaw_sweep_clear(shape, p.gripper, cand.center[i], cand.theta[i], cand.opening[i]):
            blocked += 1
            continue
        chosen.append(q)
        taken.add(g)
        if len(turns):
            new = np.einsum("sij,mj->smi", turns[:, :, :2], cand.points[i]) + turns[:, None, :, 2]
            images = np.concatenate([images, new])
        if len(chosen) == p.top:
            break
    return np.asarray(chosen, dtype=np.int64), blocked


def _one_per_group(shape, cand, ok, order, corner_angle):
    """Return ``order`` (positions in ``ok``, best first) and each placement's group.

    A group is the placements whose jaws push on the same features of the part, whatever
    their closing axis and offset: the same pads slid along the same faces, or turned on
    them, are one way to hold the part. A contact's feature is the real corner it sits on
    (a vertex turning by more than ``corner_angle`` degrees), else the run of the outline
    between two real corners that holds it (a straight face, or a whole flattened curve:
    a disk has one). The caller keeps the first of each group that the jaws can sweep to,
    its best placement by the ranking margin (margins are taken about the centroid, so that
    is the centred one on a symmetric part).
    """
    feat = contact_features(shape, cand.points[ok], cand.normals[ok], cand.edges[ok],
                            corner_angle)  # fmt: skip
    pads = np.sort(feat.reshape(-1, 2, 2), axis=2)  # each jaw's features, its two ends
    flat = pads.reshape(-1, 4)
    swap = (flat[:, 0] > flat[:, 2]) | ((flat[:, 0] == flat[:, 2]) & (flat[:, 1] > flat[:, 3]))
    pair = np.where(swap[:, None], flat[:, [2, 3, 0, 1]], flat)
    key = np.column_stack([pair, cand.internal[ok].astype(np.int64)])
    _, group = np.unique(key, axis=0, return_inverse=True)
    return order, group.ravel()[order]


def contact_features(shape, points, normals, edges, corner_angle):
    """Return the feature each jaw contact touches: a real corner, a flat face, or a curve.

    The outline is cut at its real corners (vertices turning by more than ``corner_angle``
    degrees) and where a flat (an edge at least :data:`FLAT_FRACTION` of the part's size, as
    the jaw's closing angles take them) meets a curve (a run of shorter edges) or another
    flat. A contact at a real corner touches that corner; any other contact touches the piece
    of outline that holds its edge: a flat face, or a curve (a flattened fillet, a disk's
    whole circle). A contact at a vertex that pushes along the normal of an edge there (a pad
    flat on a face, slid to its end) touches that edge's piece; one at a vertex that is no
    real corner touches the flat there (a pad turned on a face's end where a fillet begins),
    else the edge whose normal is nearer its own.

    Parameters
    ----------
    shape : Shape
    points, normals : (..., 2) float
        Contact points on the outline and their inward normals.
    edges : (...) int
        Their boundary edges (indices into :func:`boundary_edges`).
    corner_angle : float
        Turning angle in degrees above which a vertex is a real corner.

    Returns
    -------
    (...) int
        ``v`` for a contact within ``1e-9`` of the part's size of real-corner vertex ``v``
        (the start of edge ``v``), ``E + r`` for one on piece ``r`` (numbered over all rings).
    """
    p, q, n, rings, _, _ = boundary_edges(shape)
    n_edges = len(p)
    first = np.flatnonzero(np.r_[True, rings[1:] != rings[:-1]])
    last = np.r_[first[1:], n_edges] - 1
    prev = np.arange(n_edges) - 1
    prev[first] = last
    d, d_in = q - p, (q - p)[prev]
    turn = np.abs(np.arctan2(d_in[:, 0] * d[:, 1] - d_in[:, 1] * d[:, 0],
                             (d_in * d).sum(axis=1)))  # fmt: skip
    corner = turn > np.radians(corner_angle)
    flat = np.hypot(d[:, 0], d[:, 1]) >= FLAT_FRACTION * shape.size
    cut = corner | (flat != flat[prev]) | (flat & flat[prev] & (turn > 1e-9))
    nxt = np.arange(n_edges) + 1
    nxt[last] = first
    # pieces: a new one starts at every cut; a ring's edges before its first cut belong to
    # its last piece (it wraps round), a ring with no cut (a disk) is one piece
    run = np.zeros(n_edges, dtype=np.int64)
    for a, b in zip(first, last, strict=True):
        local = np.cumsum(cut[a : b + 1])
        local[local == 0] = local[-1]  # before the first cut: the ring's last piece
        run[a : b + 1] = rings[a] * (n_edges + 1) + local
    run = np.unique(run, return_inverse=True)[1].ravel()
    e = np.asarray(edges)
    pts, nrm = np.asarray(points, dtype=float), np.asarray(normals, dtype=float)
    tol = 1e-9 * shape.size
    at_start = np.hypot(*np.moveaxis(pts - p[e], -1, 0)) <= tol
    at_end = ~at_start & (np.hypot(*np.moveaxis(pts - q[e], -1, 0)) <= tol)
    other = np.where(at_start, prev[e], nxt[e])  # the other edge at the vertex touched
    vertex = np.where(at_start, e, nxt[e])

    def along(k):  # the pad pushes along edge k's normal: it is flat on that edge
        return np.abs(nrm - n[k]).max(axis=-1) <= 1e-9

    at_vertex = at_start | at_end
    # at a vertex that is no real corner (a flat's end running into a fillet, say) the
    # contact is on the flat there, or on the edge whose normal is nearer its own
    nearer = (nrm * n[other]).sum(-1) > (nrm * n[e]).sum(-1)
    side = np.where(flat[e] != flat[other], np.where(flat[other], other, e),
                    np.where(nearer, other, e))  # fmt: skip
    out = np.where(at_vertex, n_edges + run[side], n_edges + run[e])
    out = np.where(at_vertex & corner[vertex], vertex, out)
    out = np.where(at_vertex & along(other) & ~along(e), n_edges + run[other], out)
    return np.where(along(e), n_edges + run[e], out)


def _ways(shape, p, cand, ok):
    """Say so when the force-closure placements hold the part in fewer ways than ``top``."""
    if p.all_placements or not len(ok):
        return ()
    n = int(_one_per_group(shape, cand, ok, np.arange(len(ok)), CORNER_ANGLE)[1].max()) + 1
    if n >= p.top:
        return ()
    ways = "all one way" if n == 1 else f"{n} distinct ways"
    return (
        f"the {len(ok):,} force-closure placements are {ways} to hold the part: placements "
        "whose jaws push on the same faces, curves or corners (slid or turned on them) are "
        "one grasp, its best placement (all_placements keeps every placement)",
    )


def _contacts(shape, cand, best):
    """Return the contacts of the chosen placements, with their arc positions on the outline."""
    p_all, _, _, rings, starts, lengths = boundary_edges(shape)
    e = cand.edges[best].reshape(-1)
    flat_pts = cand.points[best].reshape(-1, 2)
    s_arc = starts[e] + np.hypot(*(flat_pts - p_all[e]).T)
    return Contacts(points=flat_pts, normals=cand.normals[best].reshape(-1, 2), s=s_arc,
                    ring=rings[e], edge=e, ring_length=lengths)  # fmt: skip


def _notes(p, cand, fit, ok, pts, nrm, blocked):
    """Say what was tried and, when nothing was found, what it would take."""
    jaw = p.gripper
    notes = [
        f"parallel jaw (max opening {jaw.max_opening:g}, pad width {jaw.pad_width:g}): "
        f"{len(cand.theta):,} placements over {len(np.unique(cand.theta))} closing angles; "
        "the contacts are where the jaws touch (the contact sampling options do not apply)",
        "internal grasps: the jaws come down closed into a hole, slot or notch and open onto "
        "its walls"
        if jaw.internal
        else "external grasps: the jaws come down open wherever "
        "both are clear of the part (outside it, or in a notch, slot or hole) and close",
    ]
    if not len(fit) and len(cand.opening):
        i = int(np.argmin(cand.opening))
        notes.append(
            f"no jaw opening fits: the narrowest width of the part found is "
            f"{cand.opening[i]:.4g} (closing at {np.degrees(cand.theta[i]):.3g} deg), "
            f"max_opening is {jaw.max_opening:g}"
        )
    elif len(fit) and not len(ok):
        least = _distinct(closure.min_friction, pts, nrm).min(initial=np.inf)
        notes.append(f"no placement that fits is force-closure at mu = {p.mu:g} (the least "
                     f"friction any of them needs is {least:.4g})")  # fmt: skip
    if not len(ok) and (~cand.fits).any():
        wide = np.flatnonzero(~cand.fits)
        fc_wide = wide[_distinct(closure.force_closure, cand.points[wide], cand.normals[wide],
                                 p.mu, method=p.method)]  # fmt: skip
        if fc_wide.size:
            i = fc_wide[np.argmin(cand.opening[fc_wide])]
            notes.append(
                f"the narrowest force-closure placement needs an opening of "
                f"{cand.opening[i]:.4g} (closing at {np.degrees(cand.theta[i]):.3g} deg); "
                f"the jaw opens {jaw.min_opening:g} to {jaw.max_opening:g}"
            )
    if blocked:
        notes.append(f"{blocked} placements dropped: the swept jaws would cut the part")
    return tuple(notes)


def _distinct(fn, points, normals, *args, **kwargs):
    """``fn`` on jaw grasps ``(K, 4, 2)`` with each point contact counted once.

    A jaw that touches at a point has its two contact ends equal; the grasp is the same with
    the copy left out (a repeated wrench changes no hull), and leaving it out spares the exact
    kernel the zero determinants of identical wrenches.
    """
    k = len(points)
    a_pt = (points[:, 0] == points[:, 1]).all(-1) & (normals[:, 0] == normals[:, 1]).all(-1)
    b_pt = (points[:, 2] == points[:, 3]).all(-1) & (normals[:, 2] == normals[:, 3]).all(-1)
    out = None
    for a in (False, True):
        for b in (False, True):
            sel = np.flatnonzero((a_pt == a) & (b_pt == b))
            if not sel.size:
                continue
            cols = [0] + ([] if a else [1]) + [2] + ([] if b else [3])
            got = fn(points[sel][:, cols], normals[sel][:, cols], *args, **kwargs)
            if out is None:
                out = np.empty(k, dtype=np.asarray(got).dtype)
            out[sel] = got
    return np.zeros(k) if out is None else out
