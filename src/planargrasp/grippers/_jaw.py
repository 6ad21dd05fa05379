"""Parallel-jaw planning: close two flat jaws along an axis; the contacts are what they touch.

Seen from above, a :class:`~planargrasp.grippers.ParallelJaw` is two pads of width ``w`` facing
each other, closing along the axis ``u = (cos theta, sin theta)``, both at the lateral offset
``t`` along ``v = (-sin theta, cos theta)``. Each pad covers the band
``t - w/2 <= v <= t + w/2``. Along the band the part occupies a few intervals of ``u``
(computed exactly: the clipped edges' ranges, and the gaps between them that lie inside the
part), separated by free gaps (a notch, the space between two legs, a slot, a hole).

External grasps (the default): the jaws come down ``max_opening`` apart, centred on the grasp,
wherever both jaws (face and ``finger_thickness`` behind it) lie in free gaps, and close until
they touch: jaw A, coming from ``-u``, touches the lowest end of an interval, jaw B the highest
end of the same or a later one, and the opening is the difference. The outermost pair of
every band (the part's outer extent) is always a placement; a pair inside it is one when its
opening fits and the descent is clear, so a jaw can straddle a leg of a U or hold the rim
between an outer edge and a hole. Internal grasps (``ParallelJaw.internal``): the jaws come
down closed (:attr:`~planargrasp.grippers.ParallelJaw.descent_opening`) into a gap bounded on
both sides and open until they touch its walls; the contacts' normals are still the part's
inward normals there (pointing away from the gap, into the material). Either way the closing
or opening path lies in the free gap, so the band is clear between the descent position and
the contacts by construction; each returned grasp is checked again with shapely
(:func:`jaw_sweep_clear`: the swept rectangles meet the part only on their faces).

A pad that meets a vertex, or lies on a straight edge perpendicular to ``u`` (a line contact),
pushes along its own normal; a line contact's wrench cone is exactly that of two point
contacts at the ends of the contact segment, whatever the pressure distribution, so the exact
kernel decides closure and margins with no discretisation. A pad's corner (or a knife edge,
``w = 0``) that meets a sloped edge pushes along that edge's normal. Every grasp is therefore
four point contacts: the two ends of each jaw's contact (the same point twice for a point
contact).

The search: ``theta`` over a grid of step ``theta_step`` degrees on ``[0, 180)`` (a jaw pair is
the same at ``theta + 180``) and over the normals of the part's straight edges, holes'
included (where a pad lies flat: with two parallel edges, the antipodal directions), so the
result does not depend on the grid's phase there; ``t`` over ``offsets`` positions across the
part and, for every edge flat to the jaws, the pad centred on it and aligned with either end
(the best placement of a pad on an edge is rarely a sampled one). Bands are closed: an edge
lying exactly along a band's side counts as occupying it, which can only drop a placement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from planargrasp.contacts import boundary_rings
from planargrasp.grippers._models import ParallelJaw
from planargrasp.shape import Shape

#: Edges at least this fraction of the part's size long are "flats" whose normal is tried as a
#: closing direction.
FLAT_FRACTION = 0.02

#: Positions of the pads' ties and flats are compared to this fraction of the part's size.
GEOM_RTOL = 1e-9

#: Closing angles are searched together, as many as make this many (angle, edge) pairs.
CHUNK_EDGES = 40_000


@dataclass(frozen=True, eq=False)
class JawCandidates:
    """Every jaw placement tried, as four point contacts each.

    Attributes
    ----------
    points, normals : (K, 4, 2) float
        Jaw A's contact ends, then jaw B's (unit inward normals).
    edges : (K, 4) int
        The boundary edge (index into the concatenated rings) each contact lies on.
    theta : (K,) float
        Closing axis angle in radians, in ``[0, pi)``.
    offset : (K,) float
        Lateral offset ``t`` of the pads.
    center : (K, 2) float
        The gripper's centre: midway between the two jaw faces, on the pads' centre line.
    opening : (K,) float
        Distance between the jaw faces at contact.
    fits : (K,) bool
        ``min_opening <= opening <= max_opening`` (internal grasps: at least the closed jaws'
        width, :attr:`ParallelJaw.descent_opening`).
    internal : (K,) bool
        An internal grasp: the jaws opened outwards onto the walls of a gap of the part (their
        contacts' normals still point into the material, away from the gap).
    """

    points: np.ndarray
    normals: np.ndarray
    edges: np.ndarray
    theta: np.ndarray
    offset: np.ndarray
    center: np.ndarray
    opening: np.ndarray
    fits: np.ndarray
    internal: np.ndarray


def boundary_edges(shape: Shape):
    """Edge start and end points ``(E, 2)``, inward unit normals ``(E, 2)``, ring, arc start."""
    ps, qs, rings, starts, lengths = [], [], [], [], []
    for r, xy in enumerate(boundary_rings(shape)):
        d = np.diff(xy, axis=0)
        ln = np.hypot(d[:, 0], d[:, 1])
        ps.append(xy[:-1])
        qs.append(xy[1:])
        rings.append(np.full(len(d), r))
        starts.append(np.concatenate([[0.0], np.cumsum(ln)[:-1]]))
        lengths.append(ln.sum())
    p, q = np.concatenate(ps), np.concatenate(qs)
    d = q - p
    ln = np.hypot(d[:, 0], d[:, 1])
    n = np.stack([-d[:, 1], d[:, 0]], 1) / ln[:, None]
    return p, q, n, np.concatenate(rings), np.concatenate(starts), np.array(lengths)


def _directions(p, q, size, step_deg):
    """Return the closing angles in ``[0, pi)``: the grid and the normals of the flats."""
    grid = np.arange(0.0, 180.0, step_deg) * (math.pi / 180.0)
    d = q - p
    long = np.hypot(d[:, 0], d[:, 1]) >= FLAT_FRACTION * size
    normal = np.mod(np.arctan2(d[long, 0], -d[long, 1]), math.pi)  # angle of (d_y, -d_x)
    th = np.sort(np.concatenate([grid, normal]))
    keep = np.ones(len(th), dtype=bool)
    keep[1:] = np.diff(th) > 1e-12
    return th[keep]


def _bands(uP, uQ, vP, vQ, w, offsets, tol):
    """Return the bands of angles ``(A,)`` (rows of the ``(A, E)`` edge coordinates).

    Per angle (see the module notes): ``offsets`` positions across the part, then for every
    edge flat to the jaws the pad centred on it, then aligned with its low, then its high end.
    Returns each band's angle (B,) and offset ``t`` (B,), angle by angle.
    """
    na = len(uP)
    lo_v = np.minimum(vP.min(axis=1), vQ.min(axis=1))
    hi_v = np.maximum(vP.max(axis=1), vQ.max(axis=1))
    k = np.arange(1, offsets + 1) / (offsets + 1)
    grid = (lo_v[:, None] - w / 2) + k[None, :] * (hi_v - lo_v + w)[:, None]
    ang, t, group = [np.repeat(np.arange(na), offsets)], [grid.ravel()], [np.zeros(grid.size)]
    fa, fe = np.nonzero(np.abs(uQ - uP) <= tol)  # angle-major, edges in order
    vlo, vhi = np.minimum(vP[fa, fe], vQ[fa, fe]), np.maximum(vP[fa, fe], vQ[fa, fe])
    extra = [0.5 * (vlo + vhi)] + ([vlo + w / 2, vhi - w / 2] if w > 0 else [])
    for g, x in enumerate(extra, 1):
        ang.append(fa)
        t.append(x)
        group.append(np.full(len(x), g))
    ang, t, group = np.concatenate(ang), np.concatenate(t), np.concatenate(group)
    order = np.lexsort((group, ang))  # stable: within a group, the order above
    return ang[order], t[order]


def _clip(uP, uQ, vP, vQ, nu, ang, a, b, size):
    """Clip the edges to the closed bands ``a <= v <= b`` (B,) of their angle that they meet.

    ``uP`` ... ``nu`` are ``(A, E)``: the edges' ends in each angle's jaw frame and their
    inward normals' ``u`` component. Returns a dict of ``(P,)`` arrays, one entry per piece
    (an edge inside a band), ordered by band: ``band``, ``edge``, ``nu``, the edge parameters
    ``s0 <= s1`` of the piece, and its ends ``(u0, v0)``, ``(u1, v1)``; and ``first``
    ``(B + 1,)``, where each band's pieces start. Only the bands near an edge's ``v`` range are
    looked at (found by one sorted search with a margin, then tested exactly).
    """
    na, ne = uP.shape
    order = np.lexsort((a, ang))
    base = min(a.min(), (vP.min() if ne else 0.0) - (b - a).max()) - 1.0
    span = max(a.max(), vP.max() if ne else 0.0, vQ.max() if ne else 0.0) - base + 1.0
    margin = 1e-6 * size + 1e-9 * span
    key = ang[order] * span + (a[order] - base)
    vmin, vmax = np.minimum(vP, vQ).ravel(), np.maximum(vP, vQ).ravel()
    row = np.repeat(np.arange(na), ne) * span - base
    k0 = np.searchsorted(key, row + vmin - (b - a).max() - margin, "left")
    count = np.maximum(np.searchsorted(key, row + vmax + margin, "right") - k0, 0)
    flat_edge = np.repeat(np.arange(na * ne), count)  # index into the (A, E) arrays
    at = np.arange(len(flat_edge)) - np.repeat(np.cumsum(count) - count, count)
    band = order[np.repeat(k0, count) + at]
    a, b = a[band], b[band]
    vp, vq = vP.ravel()[flat_edge], vQ.ravel()[flat_edge]
    dv = vq - vp
    flat = np.abs(dv) <= 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        sa, sb = (a - vp) / dv, (b - vp) / dv
    s0 = np.where(flat, 0.0, np.maximum(0.0, np.minimum(sa, sb)))
    s1 = np.where(flat, 1.0, np.minimum(1.0, np.maximum(sa, sb)))
    valid = np.where(flat, (vp >= a) & (vp <= b), s0 <= s1)
    keep = np.flatnonzero(valid)
    keep = keep[np.argsort(band[keep], kind="stable")]
    flat_edge, band, s0, s1, vp, dv = (x[keep] for x in (flat_edge, band, s0, s1, vp, dv))
    up = uP.ravel()[flat_edge]
    du = uQ.ravel()[flat_edge] - up
    return {
        "band": band, "edge": flat_edge % max(ne, 1), "nu": nu.ravel()[flat_edge],
        "s0": s0, "s1": s1, "u0": up + s0 * du, "u1": up + s1 * du,
        "v0": vp + s0 * dv, "v1": vp + s1 * dv,
        "first": np.searchsorted(band, np.arange(len(ang) + 1), "left"),
    }  # fmt: skip


def _occupied(clip, t, cs, geometry, tol):
    """Where along ``u`` each band meets the part: its occupied intervals, exactly.

    A position ``u`` is occupied when the band's cross-section there (the segment across the
    band, a point for a knife edge) meets the part. That happens where a clipped edge lies
    (the union of their ``u`` ranges), or between two such ranges where the cross-section
    lies wholly inside the part (one point test per gap: no edge crosses the gap, so the whole
    gap is in or out). Gaps of at most ``tol`` are closed. ``cs`` (B, 2): each band's
    ``cos theta, sin theta``.

    Returns the intervals ``lo, hi`` (I,) and their band (I,), band by band in increasing
    ``u``.
    """
    band = clip["band"]
    if not len(band):
        return np.zeros(0), np.zeros(0), np.zeros(0, np.int64)
    lo = np.minimum(clip["u0"], clip["u1"])
    hi = np.maximum(clip["u0"], clip["u1"])
    # by band, then lo: the bands shifted apart along one key (a tie within rounding changes
    # no union); then the running greatest hi within each band the same way
    m = float(lo.min()) if len(lo) else 0.0
    span = float(hi.max()) - m + 1.0 if len(lo) else 1.0
    order = np.argsort(band * span + (lo - m))
    band, lo, hi = band[order], lo[order], hi[order]
    reach = np.maximum.accumulate(hi - m + band * span) - band * span + m
    new = np.ones(len(lo), dtype=bool)
    new[1:] = (band[1:] != band[:-1]) | (lo[1:] > reach[:-1] + tol)
    starts = np.flatnonzero(new)
    ilo = np.minimum.reduceat(lo, starts) if len(starts) else lo[:0]  # exact, whatever order
    ihi = np.maximum.reduceat(hi, starts) if len(starts) else hi[:0]
    band = band[starts]
    # a gap between two ranges of a band lies wholly inside the part or wholly outside it
    g = np.flatnonzero(band[1:] == band[:-1])
    um, vm, (c, s) = (ihi[g] + ilo[g + 1]) / 2, t[band[g]], cs[band[g]].T
    inside = shapely.contains_xy(geometry, um * c - vm * s, um * s + vm * c)
    cont = np.zeros(len(band), dtype=bool)
    cont[g[inside] + 1] = True
    first = np.flatnonzero(~cont)
    last = np.append(first[1:] - 1, len(band) - 1)
    return ilo[first], ihi[last], band[first]


def _placements(lo, hi, band, jaw: ParallelJaw, tol):
    """Propose the placements of each band: ``(i, j)`` (P,) the intervals the jaws would touch.

    External (jaw A touches interval ``i`` from below, jaw B interval ``j >= i`` from above):
    every pair in a band; internal (the jaws open in the gap between intervals ``i`` and
    ``j = i + 1``): every gap bounded on both sides. Each proposal comes down centred on its
    pair (:func:`_descents`), which decides what it touches.
    """
    n = len(lo)
    if jaw.internal:
        i = np.flatnonzero(band[1:] == band[:-1]) if n else np.zeros(0, np.int64)
        return i, i + 1
    first = np.flatnonzero(np.r_[True, band[1:] != band[:-1]]) if n else np.zeros(0, np.int64)
    count = np.diff(np.append(first, n))
    tail = np.repeat(first + count - 1, count)
    span = int(count.max(initial=1))
    i = np.repeat(np.arange(n), span)
    j = i + np.tile(np.arange(span), n)
    keep = j <= np.repeat(tail, span)
    return i[keep], j[keep]


def _descents(lo, hi, band, qband, mid, jaw: ParallelJaw, tol):
    """Apply the placement rule: what jaws coming down at ``mid`` (Q,) in bands ``qband`` touch.

    ``mid`` is the jaws' centre along the closing axis (``u``). External jaws come down with
    their faces at ``mid -/+ max_opening / 2`` and ``finger_thickness`` behind them, and close:
    jaw A touches the first interval ``i`` at or above its face, jaw B the last ``j`` at or
    below its own. Internal ones come down closed, faces at ``mid -/+ descent_opening / 2``,
    and open: jaw A touches the last interval ``i`` at or below its face, jaw B the first ``j``
    above its own, each at most ``max_opening / 2`` from ``mid``. A placement fails (``ok``
    False) when a descent footprint overlaps the part (by more than ``tol``: a collision on
    the way down) or a jaw meets nothing. Returns ``i, j`` (Q,) (indices into the intervals,
    meaningful where ok) and ``ok`` (Q,).
    """
    n, q = len(lo), len(mid)
    if not n or not q:
        return np.zeros(q, np.int64), np.zeros(q, np.int64), np.zeros(q, dtype=bool)
    first = np.searchsorted(band, np.arange(int(max(band.max(), qband.max(initial=0))) + 2))
    start, count = first[qband], first[qband + 1] - first[qband]
    span = int(count.max(initial=1))
    at = start[:, None] + np.arange(span)[None, :]  # (Q, span): the band's intervals
    real = np.arange(span)[None, :] < count[:, None]
    at = np.where(real, at, 0)
    L = np.where(real, lo[at], np.inf)
    H = np.where(real, hi[at], np.inf)
    m = np.asarray(mid, dtype=float)[:, None]
    big = np.iinfo(np.int64).max
    if jaw.internal:
        d, reach = jaw.descent_opening / 2, jaw.max_opening / 2
        hit = real & (L < m + d - tol) & (H > m - d + tol)
        below = real & (H <= m - d + tol)
        above = real & (L >= m + d - tol)
        ia = np.where(below, np.arange(span)[None, :], -1).max(1)
        jb = np.where(above, np.arange(span)[None, :], big).min(1)
        ok = ~hit.any(1) & (ia >= 0) & (jb < span)
        ia, jb = np.clip(ia, 0, span - 1), np.clip(jb, 0, span - 1)
        rows = np.arange(q)
        ok &= (H[rows, ia] >= m[:, 0] - reach - tol) & (L[rows, jb] <= m[:, 0] + reach + tol)
    else:
        h, f = jaw.max_opening / 2, jaw.finger_thickness
        a0, b0 = m - h, m + h
        hit = real & (((L < a0 - tol) & (H > a0 - f + tol)) | ((H > b0 + tol) & (L < b0 + f - tol)))
        ia = np.where(real & (L >= a0 - tol), np.arange(span)[None, :], big).min(1)
        jb = np.where(real & (H <= b0 + tol), np.arange(span)[None, :], -1).max(1)
        ok = ~hit.any(1) & (ia < span) & (jb >= 0) & (ia <= jb)
        ia, jb = np.clip(ia, 0, span - 1), np.clip(jb, 0, span - 1)
    return start + ia, start + jb, ok


def _touch(clip, facing, cols, target, side, tol):
    """Where a pad over bands ``cols`` (C,) touches the ``facing`` pieces (P,) at ``target`` (C,).

    ``side = +1``: the pad comes from below (the pieces' least ``u`` there); ``-1`` from
    above. Returns per placement the contact ends ``v_lo, v_hi`` (C,), the edge of each end
    (the lowest-numbered edge on a tie), whether the contact is a pad corner on an edge
    interior (a single point strictly inside its edge: a clipped end), and whether any edge
    is touched there.
    """
    first = clip["first"]
    count = first[cols + 1] - first[cols]
    cand = np.repeat(np.arange(len(cols)), count)
    row = np.repeat(first[cols], count) + np.arange(len(cand)) - np.repeat(
        np.cumsum(count) - count, count)  # fmt: skip
    edge = clip["edge"][row]
    near = facing[row]
    at0 = near & (np.abs(side * (clip["u0"][row] - target[cand])) <= tol)
    at1 = near & (np.abs(side * (clip["u1"][row] - target[cand])) <= tol)
    hit = np.flatnonzero(at0 | at1)
    cand, row, edge, at0, at1 = cand[hit], row[hit], edge[hit], at0[hit], at1[hit]
    v0, v1 = clip["v0"][row], clip["v1"][row]
    big = np.inf
    vlo = np.minimum(np.where(at0, v0, big), np.where(at1, v1, big))
    vhi = np.maximum(np.where(at0, v0, -big), np.where(at1, v1, -big))
    k = len(cols)
    lo, hi = np.full(k, big), np.full(k, -big)
    e_lo, e_hi = np.zeros(k, np.int64), np.zeros(k, np.int64)
    s_at = np.zeros(k)
    for key, out_v, out_e, vals in ((vlo, lo, e_lo, vlo), (-vhi, hi, e_hi, vhi)):
        o = np.lexsort((edge, key, cand))  # per placement: least key, then lowest edge
        head = o[np.r_[True, cand[o][1:] != cand[o][:-1]]] if len(o) else o
        out_v[cand[head]] = vals[head]
        out_e[cand[head]] = edge[head]
        if out_v is lo:
            s_at[cand[head]] = np.where(at0[head], clip["s0"][row[head]],
                                        clip["s1"][row[head]])  # fmt: skip
    corner = (hi - lo <= tol) & (s_at > 1e-12) & (s_at < 1 - 1e-12)
    return lo, hi, e_lo, e_hi, corner, np.isfinite(lo)


def _frames(th, p, q, n):
    """Return the edges in the jaw frame of each angle ``th (A,)``: ``uP, uQ, vP, vQ, nu``."""
    cos = np.array([math.cos(x) for x in th])[:, None]
    sin = np.array([math.sin(x) for x in th])[:, None]
    uP, vP = p[:, 0] * cos + p[:, 1] * sin, -p[:, 0] * sin + p[:, 1] * cos  # (A, E)
    uQ, vQ = q[:, 0] * cos + q[:, 1] * sin, -q[:, 0] * sin + q[:, 1] * cos
    nu = n[:, 0] * cos + n[:, 1] * sin
    return (uP, uQ, vP, vQ, nu), np.concatenate([cos, sin], 1)


def _contacts(clip, lo, hi, i, j, cols, t, cs, n, jaw, tol):
    """Return the four contacts of placements touching intervals ``i, j`` (C,) of bands ``cols``.

    Returns the :class:`JawCandidates` geometry fields of each (``points``, ``normals``,
    ``edges``, ``center``, ``opening``) and ``touched`` (C,): both pads meet an edge there.
    """
    up, down = clip["nu"] >= 0, clip["nu"] <= 0
    if jaw.internal:  # jaw A opens towards -u onto interval i's top, jaw B onto j's bottom
        ua, ub = hi[i], lo[j]
        ta = _touch(clip, down, cols, ua, -1.0, tol)
        tb = _touch(clip, up, cols, ub, 1.0, tol)
    else:  # a jaw face moving towards +u meets edges facing -u (inward normal towards +u)
        ua, ub = lo[i], hi[j]
        ta = _touch(clip, up, cols, ua, 1.0, tol)
        tb = _touch(clip, down, cols, ub, -1.0, tol)
    alo, ahi, ea_lo, ea_hi, acorner = ta[:5]
    blo, bhi, eb_lo, eb_hi, bcorner = tb[:5]
    tt, (c, s) = t[cols], cs[cols].T
    u = np.stack([ua, ua, ub, ub], 1)
    v = np.stack([alo, ahi, blo, bhi], 1)
    with np.errstate(invalid="ignore"):  # a pad that touches nothing: an undefined row
        pts = np.stack([u * c[:, None] - v * s[:, None], u * s[:, None] + v * c[:, None]], -1)
    face = np.stack([c, s], -1) * (-1.0 if jaw.internal else 1.0)
    nrm = np.stack([face, face, -face, -face], 1)
    ends = np.stack([ea_lo, ea_hi, eb_lo, eb_hi], 1)
    for col, corner in ((0, acorner), (1, acorner), (2, bcorner), (3, bcorner)):
        nrm[corner, col] = n[ends[corner, col]]
    mid = (ua + ub) / 2
    return {
        "points": pts,
        "normals": nrm,
        "edges": ends,
        "center": np.stack([mid * c - tt * s, mid * s + tt * c], -1),
        "opening": ub - ua,
    }, ta[5] & tb[5]


def _chunk_candidates(th, p, q, n, shape, jaw, offsets, tol):
    """Every placement at the closing angles ``th`` (A,): the :class:`JawCandidates` fields.

    The proposals of :func:`_placements`, each decided by :func:`_descents` from its centre;
    an external band's outermost pair (the part's extent) is kept even when the jaws cannot
    come down there (too wide: it reports the part's width), never as fitting.
    """
    (uP, uQ, vP, vQ, nu), cs_a = _frames(th, p, q, n)
    w = jaw.pad_width
    ang, t = _bands(uP, uQ, vP, vQ, w, offsets, tol)
    clip = _clip(uP, uQ, vP, vQ, nu, ang, t - w / 2, t + w / 2, shape.size)
    cs = cs_a[ang]
    lo, hi, band = _occupied(clip, t, cs, shape.geometry, tol)
    i, j = _placements(lo, hi, band, jaw, tol)
    mid = (hi[i] + lo[j]) / 2 if jaw.internal else (lo[i] + hi[j]) / 2
    di, dj, down = _descents(lo, hi, band, band[i], mid, jaw, tol)
    down &= (di == i) & (dj == j)  # what the jaws coming down there touch is the pair itself
    if jaw.internal:
        keep = np.ones(len(i), dtype=bool)
    else:
        first = np.r_[True, band[1:] != band[:-1]] if len(band) else np.zeros(0, bool)
        last = np.r_[band[1:] != band[:-1], True] if len(band) else np.zeros(0, bool)
        keep = down | (first[i] & last[j])
    i, j, down = i[keep], j[keep], down[keep]
    out, touched = _contacts(clip, lo, hi, i, j, band[i], t, cs, n, jaw, tol)
    out = {k: x[touched] for k, x in out.items()}
    cols = band[i][touched]
    out["theta"], out["offset"] = np.asarray(th)[ang[cols]], t[cols]
    out["descends"] = down[touched]
    return out


def jaw_candidates(
    shape: Shape, jaw: ParallelJaw, *, theta_step: float = 1.0, offsets: int = 64
) -> JawCandidates:
    """Every jaw placement of the search (see the module notes), with its four contacts.

    Parameters
    ----------
    shape : Shape
        One connected part.
    jaw : ParallelJaw
        Its ``internal`` field chooses internal grasps (the jaws open inside the part's gaps).
    theta_step : float, default 1
        Grid step of the closing angle in degrees (the flats' normals are always tried).
    offsets : int, default 64
        Lateral positions of the pads per angle (plus the positions that fit a pad to a flat).

    Returns
    -------
    JawCandidates

    Examples
    --------
    >>> import planargrasp as pg
    >>> box = pg.load([(0, 0), (40, 0), (40, 20), (0, 20)])
    >>> c = jaw_candidates(box, ParallelJaw(30, pad_width=10), offsets=4)
    >>> bool(c.fits.any()), float(c.opening[c.fits].min())
    (True, 20.0)
    """
    p, q, n, _, _, _ = boundary_edges(shape)
    tol = GEOM_RTOL * shape.size
    shapely.prepare(shape.geometry)
    th = _directions(p, q, shape.size, theta_step)
    step = max(1, CHUNK_EDGES // max(len(p), 1))  # angles at a time: bounded memory
    got = [_chunk_candidates(th[k : k + step], p, q, n, shape, jaw, offsets, tol)
           for k in range(0, len(th), step)]  # fmt: skip
    keys = ("points", "normals", "edges", "theta", "offset", "center", "opening", "descends")
    empty = {"points": np.zeros((0, 4, 2)), "normals": np.zeros((0, 4, 2)),
             "edges": np.zeros((0, 4), np.int64), "theta": np.zeros(0), "offset": np.zeros(0),
             "center": np.zeros((0, 2)), "opening": np.zeros(0),
             "descends": np.zeros(0, bool)}  # fmt: skip
    out = {k: np.concatenate([empty[k]] + [g[k] for g in got]) for k in keys}
    opening, down = out["opening"], out.pop("descends")
    least = jaw.descent_opening if jaw.internal else jaw.min_opening
    fits = down & (opening >= least - tol) & (opening <= jaw.max_opening + tol)
    return JawCandidates(**out, fits=fits, internal=np.full(len(opening), jaw.internal))


def jaw_contacts(shape: Shape, jaw: ParallelJaw, theta, offset, along, *, chunk=None):
    """Return what the jaws of the placements ``(theta, offset, along)`` (K,) touch, as planned.

    A placement is a closing angle ``theta`` (radians), the pads' lateral offset ``offset``
    (along ``(-sin theta, cos theta)``) and where the jaws come down along the closing axis:
    ``along = u . centre``, the jaws' centre there. The jaws come down at that centre
    (external: ``max_opening`` apart; internal: closed) and close (open) until they touch,
    by the one rule the search uses (:func:`_descents`), so at a planned grasp's
    ``jaw_theta``, offset and centre this gives back its contacts exactly. A placement
    fails (``touched`` False) when a jaw meets nothing within its reach, or when a jaw's
    descent footprint overlaps the part (a collision on the way down).

    Parameters
    ----------
    shape : Shape
    jaw : ParallelJaw
    theta, offset, along : (K,) float
    chunk : int, optional
        Placements per vectorised step (the work is ``(chunk, E)`` arrays); by default as
        many as make about :data:`CHUNK_EDGES` times 5 (placement, edge) pairs.

    Returns
    -------
    points, normals : (K, 4, 2) float
        Jaw A's two contact ends, then jaw B's (unit inward normals).
    edges : (K, 4) int
    opening : (K,) float
    touched : (K,) bool
        The jaws come down clear and both pads meet the part (else the other fields of that
        row are undefined).
    """
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    offset = np.broadcast_to(np.asarray(offset, dtype=float), theta.shape)
    along = np.broadcast_to(np.asarray(along, dtype=float), theta.shape)
    p, q, n, _, _, _ = boundary_edges(shape)
    tol = GEOM_RTOL * shape.size
    shapely.prepare(shape.geometry)
    w = jaw.pad_width
    k_all = len(theta)
    points, normals = np.full((k_all, 4, 2), np.nan), np.zeros((k_all, 4, 2))
    edges, opening = np.zeros((k_all, 4), dtype=np.int64), np.full(k_all, np.nan)
    touched = np.zeros(k_all, dtype=bool)
    step = chunk or max(1, 5 * CHUNK_EDGES // max(len(p), 1))
    for k0 in range(0, k_all, step):
        th, t = theta[k0 : k0 + step], offset[k0 : k0 + step]
        frame, cs = _frames(th, p, q, n)
        ang = np.arange(len(th))  # a band per placement, each in its own frame
        clip = _clip(*frame[:4], frame[4], ang, t - w / 2, t + w / 2, shape.size)
        lo, hi, band = _occupied(clip, t, cs, shape.geometry, tol)
        i, j, ok = _descents(lo, hi, band, ang, along[k0 : k0 + step], jaw, tol)
        sel = np.flatnonzero(ok)
        got, hit = _contacts(clip, lo, hi, i[sel], j[sel], sel, t, cs, n, jaw, tol)
        rows = k0 + sel[hit]
        points[rows], normals[rows] = got["points"][hit], got["normals"][hit]
        edges[rows], opening[rows] = got["edges"][hit], got["opening"][hit]
        touched[rows] = True
    return points, normals, edges, opening, touched


def _pad_spans(jaw: ParallelJaw, opening, swept: bool, back: float):
    """Return each jaw's extent ``(lo, hi)`` along ``u`` from the centre: jaw A's, then B's.

    External: the face at ``opening / 2`` and the back ``back`` behind it, or with ``swept``
    from the open position ``max_opening`` apart. Internal: the back towards the centre, or
    with ``swept`` from the closed jaws' width (:attr:`ParallelJaw.descent_opening`).
    """
    h = opening / 2
    if jaw.internal:
        start = min(jaw.descent_opening, opening) / 2 if swept else h
        return (-h, -start + back), (start - back, h)
    far = max(jaw.max_opening, opening) / 2 if swept else h
    return (-far - back, -h), (h, far + back)


def jaw_polygons(
    jaw: ParallelJaw, center, theta, opening, *, swept: bool, size: float, draw: bool = False
):
    """Return the two jaws' footprints (or their sweeps) as a ``(2,)`` array of polygons.

    Jaw A (on the ``-u`` side), then jaw B. ``swept``: from the descent position (external
    grasps: ``max_opening`` apart; internal ones: closed, see
    :attr:`ParallelJaw.descent_opening`) to the faces ``opening`` apart; else the jaws
    ``opening`` apart. A knife edge (``pad_width = 0``) or a jaw without thickness is
    ``1e-3 * size`` wide or thick (``draw``: at least 2 % and 4 % of the size, to be seen).
    """
    c, s = math.cos(theta), math.sin(theta)
    u = np.array([c, s])
    v = np.array([-s, c])
    half_w = max(jaw.pad_width, (0.02 if draw else 1e-3) * size) / 2
    back = max(jaw.finger_thickness, (0.04 if draw else 1e-3) * size)
    polys = []
    for lo, hi in _pad_spans(jaw, opening, swept, back):
        a, b = np.asarray(center) + lo * u, np.asarray(center) + hi * u
        polys.append(shapely.Polygon([a + half_w * v, b + half_w * v, b - half_w * v,
                                      a - half_w * v]))  # fmt: skip
    return np.array(polys, dtype=object)


def jaw_sweep_clear(shape: Shape, jaw: ParallelJaw, center, theta, opening) -> bool:
    """Check with shapely that both jaws, from their descent position to contact, spare the part.

    The region of a jaw is its face (``pad_width`` wide; a knife edge is a line) and
    ``finger_thickness`` behind it, swept from where the jaw comes down (external grasps:
    ``max_opening`` apart, about the grasp's centre; internal ones: the closed jaws, see
    :attr:`ParallelJaw.descent_opening`) to the contact, so the descent footprint is checked
    too. It may only touch the part: an intersection of area below ``1e-9 size^2`` (of length
    below ``1e-9 size`` for a knife edge).
    """
    size = shape.size
    c, s = math.cos(theta), math.sin(theta)
    u, v = np.array([c, s]), np.array([-s, c])
    half = jaw.pad_width / 2
    ok = True
    for lo, hi in _pad_spans(jaw, opening, True, jaw.finger_thickness):
        a, b = np.asarray(center) + lo * u, np.asarray(center) + hi * u
        if half > 0:
            geom = shapely.Polygon([a + half * v, b + half * v, b - half * v, a - half * v])
            ok &= shapely.area(shapely.intersection(geom, shape.geometry)) <= 1e-9 * size**2
        else:
            geom = shapely.LineString([a, b])
            ok &= shapely.length(shapely.intersection(geom, shape.geometry)) <= 1e-9 * size
    return bool(ok)
