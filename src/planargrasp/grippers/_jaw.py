"""Parallel-jaw planning: close two flat jaws along an axis; the contacts are what they touch.

Seen from above, a :class:`~planargrasp.grippers.ParallelJaw` is two pads of width ``w`` facing
each other across the part, closing along the axis ``u = (cos theta, sin theta)``, both at the
lateral offset ``t`` along ``v = (-sin theta, cos theta)``. Each pad sweeps the band
``t - w/2 <= v <= t + w/2``; jaw A, coming from ``-u``, first touches the part where ``u`` is
least over the band, jaw B where it is greatest, and the opening is the difference. A pad
that meets a vertex, or lies on a straight edge perpendicular to ``u`` (a line contact), pushes
along its own normal; a line contact's wrench cone is exactly that of two point contacts at the
ends of the contact segment, whatever the pressure distribution, so the exact kernel decides
closure and margins with no discretisation. A pad's corner (or a knife edge, ``w = 0``) that
meets a sloped edge pushes along that edge's normal. Every grasp is therefore four point
contacts: the two ends of each jaw's contact (the same point twice for a point contact).

Everything the pad sweeps on its way in lies behind the first touch, so the band is free of the
part between the open jaws and the contacts by construction; each returned grasp is checked
again with shapely (the swept rectangles, with ``finger_thickness``, meet the part only on
their faces).

The search: ``theta`` over a grid of step ``theta_step`` degrees on ``[0, 180)`` (a jaw pair is
the same at ``theta + 180``) and over the normals of the part's straight edges (where a pad lies
flat: with two parallel edges, the antipodal directions), so the result does not depend on the
grid's phase there; ``t`` over ``offsets`` positions across the part and, for every edge flat to
the jaws, the pad centred on it and aligned with either end (the best placement of a pad on an
edge is rarely a sampled one).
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
        ``min_opening <= opening <= max_opening``.
    """

    points: np.ndarray
    normals: np.ndarray
    edges: np.ndarray
    theta: np.ndarray
    offset: np.ndarray
    center: np.ndarray
    opening: np.ndarray
    fits: np.ndarray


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


def _pad_contacts(uP, uQ, vP, vQ, a, b, tol, side, mask=None):
    """First touch of a pad sweeping the bands ``[a, b] (T,)`` along ``side * u``.

    The edges' coordinates are ``(E,)`` (one frame for every band) or ``(E, T)`` (a frame per
    band); ``mask (E, T)`` leaves edges out band by band. Returns per band: the face position
    ``u*`` (T,), the contact ends ``v_lo, v_hi`` (T,), the edge of each end (T,), and whether
    the contact is a pad corner on an edge interior (T,). ``side = +1``: least ``u`` (jaw A);
    ``-1``: greatest ``u`` (jaw B).
    """
    uP, uQ, vP, vQ = (x[:, None] if x.ndim == 1 else x for x in (uP, uQ, vP, vQ))
    dv = vQ - vP
    flat = np.abs(dv) <= 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        sa = (a[None, :] - vP) / dv
        sb = (b[None, :] - vP) / dv
    s0 = np.where(flat, 0.0, np.maximum(0.0, np.minimum(sa, sb)))
    s1 = np.where(flat, 1.0, np.minimum(1.0, np.maximum(sa, sb)))
    inside = (vP >= a[None, :]) & (vP <= b[None, :])
    valid = np.where(flat, inside, s0 <= s1)
    if mask is not None:
        valid &= mask
    du = uQ - uP
    u0 = side * (uP + s0 * du)
    u1 = side * (uP + s1 * du)
    v0 = vP + s0 * dv
    v1 = vP + s1 * dv
    big = np.inf
    u0 = np.where(valid, u0, big)
    u1 = np.where(valid, u1, big)
    best = np.minimum(u0, u1).min(axis=0)  # (T,)
    at0 = u0 <= best[None, :] + tol
    at1 = u1 <= best[None, :] + tol
    vlo = np.minimum(np.where(at0, v0, big), np.where(at1, v1, big))
    vhi = np.maximum(np.where(at0, v0, -big), np.where(at1, v1, -big))
    e_lo = vlo.argmin(axis=0)
    e_hi = vhi.argmax(axis=0)
    cols = np.arange(len(a))
    lo, hi = vlo[e_lo, cols], vhi[e_hi, cols]
    # a single point strictly inside its edge (a clipped end): a pad corner, or a knife edge
    s_at = np.where(at0[e_lo, cols], s0[e_lo, cols], s1[e_lo, cols])
    corner = (hi - lo <= tol) & (s_at > 1e-12) & (s_at < 1 - 1e-12)
    return side * best, lo, hi, e_lo, e_hi, corner


def jaw_candidates(
    shape: Shape, jaw: ParallelJaw, *, theta_step: float = 1.0, offsets: int = 64
) -> JawCandidates:
    """Every jaw placement of the search (see the module notes), with its four contacts.

    Parameters
    ----------
    shape : Shape
        One connected part.
    jaw : ParallelJaw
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
    p, q, n, ring, _, _ = boundary_edges(shape)
    size = shape.size
    # only the exterior can be touched first (holes lie inside it, band by band)
    outer = ring == 0
    p_o, q_o, n_o, e_o = p[outer], q[outer], n[outer], np.flatnonzero(outer)
    tol = GEOM_RTOL * size
    w = jaw.pad_width
    out = {k: [] for k in ("points", "normals", "edges", "theta", "offset", "center", "open")}
    for th in _directions(p_o, q_o, size, theta_step):
        c, s = math.cos(th), math.sin(th)
        uP, vP = p_o[:, 0] * c + p_o[:, 1] * s, -p_o[:, 0] * s + p_o[:, 1] * c
        uQ, vQ = q_o[:, 0] * c + q_o[:, 1] * s, -q_o[:, 0] * s + q_o[:, 1] * c
        lo_v, hi_v = min(vP.min(), vQ.min()), max(vP.max(), vQ.max())
        k = np.arange(1, offsets + 1) / (offsets + 1)
        t = (lo_v - w / 2) + k * (hi_v - lo_v + w)
        flat = np.abs(uQ - uP) <= tol
        if flat.any():
            vlo, vhi = np.minimum(vP[flat], vQ[flat]), np.maximum(vP[flat], vQ[flat])
            extra = [0.5 * (vlo + vhi)]
            if w > 0:
                extra += [vlo + w / 2, vhi - w / 2]
            t = np.concatenate([t, *extra])
        a, b = t - w / 2, t + w / 2
        # jaw A meets edges facing -u (inward normal towards +u), jaw B those facing +u
        nu = n_o[:, 0] * c + n_o[:, 1] * s
        fa, fb = np.flatnonzero(nu >= 0), np.flatnonzero(nu <= 0)
        ua, alo, ahi, ea_lo, ea_hi, acorner = _pad_contacts(
            uP[fa], uQ[fa], vP[fa], vQ[fa], a, b, tol, 1.0
        )
        ub, blo, bhi, eb_lo, eb_hi, bcorner = _pad_contacts(
            uP[fb], uQ[fb], vP[fb], vQ[fb], a, b, tol, -1.0
        )
        ea_lo, ea_hi, eb_lo, eb_hi = e_o[fa[ea_lo]], e_o[fa[ea_hi]], e_o[fb[eb_lo]], e_o[fb[eb_hi]]
        ok = np.isfinite(ua) & np.isfinite(ub)
        if not ok.any():
            continue
        sel = np.flatnonzero(ok)
        uv = np.stack(
            [
                np.stack([ua[sel], alo[sel]], -1),
                np.stack([ua[sel], ahi[sel]], -1),
                np.stack([ub[sel], blo[sel]], -1),
                np.stack([ub[sel], bhi[sel]], -1),
            ],
            1,
        )  # (K, 4, 2) in the jaw frame
        rot = np.array([[c, -s], [s, c]])
        pts = uv @ rot.T
        face = np.array([c, s])
        nrm = np.empty_like(pts)
        nrm[:, :2] = face
        nrm[:, 2:] = -face
        ends = np.stack([ea_lo[sel], ea_hi[sel], eb_lo[sel], eb_hi[sel]], 1)
        for j, corner in ((0, acorner), (1, acorner), (2, bcorner), (3, bcorner)):
            cs = corner[sel]
            nrm[cs, j] = n[ends[cs, j]]
        mid = np.stack([(ua[sel] + ub[sel]) / 2, t[sel]], -1) @ rot.T
        out["points"].append(pts)
        out["normals"].append(nrm)
        out["edges"].append(ends)
        out["theta"].append(np.full(len(sel), th))
        out["offset"].append(t[sel])
        out["center"].append(mid)
        out["open"].append(ub[sel] - ua[sel])
    if not out["points"]:
        z = np.zeros((0, 4, 2))
        return JawCandidates(z, z, np.zeros((0, 4), int), *(np.zeros(0),) * 2,
                             np.zeros((0, 2)), np.zeros(0), np.zeros(0, bool))  # fmt: skip
    opening = np.concatenate(out["open"])
    fits = (opening >= jaw.min_opening - tol) & (opening <= jaw.max_opening + tol)
    return JawCandidates(
        points=np.concatenate(out["points"]),
        normals=np.concatenate(out["normals"]),
        edges=np.concatenate(out["edges"]),
        theta=np.concatenate(out["theta"]),
        offset=np.concatenate(out["offset"]),
        center=np.concatenate(out["center"]),
        opening=opening,
        fits=fits,
    )


def jaw_contacts(shape: Shape, jaw: ParallelJaw, theta, offset, *, chunk: int = 1024):
    """Where the pads of jaws closing at ``theta (K,)``, lateral ``offset (K,)``, touch the part.

    The batch form of the contacts of :func:`jaw_candidates` (the same first-touch rule, one
    closing axis per placement): jaw A's two contact ends then jaw B's, each a point, its
    inward normal and its edge.

    Parameters
    ----------
    shape : Shape
    jaw : ParallelJaw
    theta, offset : (K,) float
        Closing angle (radians) and lateral offset ``t`` (along ``(-sin theta, cos theta)``).
    chunk : int, default 1024
        Placements per vectorised step (the work is ``(E, chunk)`` arrays).

    Returns
    -------
    points, normals : (K, 4, 2) float
    edges : (K, 4) int
    opening : (K,) float
    touched : (K,) bool
        Both pads meet the part (else the other fields of that row are undefined).
    """
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    offset = np.broadcast_to(np.asarray(offset, dtype=float), theta.shape)
    p, q, n, ring, _, _ = boundary_edges(shape)
    outer = np.flatnonzero(ring == 0)
    p_o, q_o, n_o = p[outer], q[outer], n[outer]
    tol = GEOM_RTOL * shape.size
    half = jaw.pad_width / 2
    k_all = len(theta)
    points, normals = np.zeros((k_all, 4, 2)), np.zeros((k_all, 4, 2))
    edges, opening = np.zeros((k_all, 4), dtype=np.int64), np.zeros(k_all)
    touched = np.zeros(k_all, dtype=bool)
    for lo in range(0, k_all, chunk):
        th, t = theta[lo : lo + chunk], offset[lo : lo + chunk]
        c, s = np.cos(th)[None], np.sin(th)[None]
        uP, vP = p_o[:, :1] * c + p_o[:, 1:] * s, -p_o[:, :1] * s + p_o[:, 1:] * c
        uQ, vQ = q_o[:, :1] * c + q_o[:, 1:] * s, -q_o[:, :1] * s + q_o[:, 1:] * c
        nu = n_o[:, :1] * c + n_o[:, 1:] * s
        a, b = t - half, t + half
        ua, alo, ahi, ea_lo, ea_hi, acorner = _pad_contacts(uP, uQ, vP, vQ, a, b, tol, 1.0,
                                                            nu >= 0)  # fmt: skip
        ub, blo, bhi, eb_lo, eb_hi, bcorner = _pad_contacts(uP, uQ, vP, vQ, a, b, tol, -1.0,
                                                            nu <= 0)  # fmt: skip
        uv = np.stack([np.stack([ua, alo], -1), np.stack([ua, ahi], -1),
                       np.stack([ub, blo], -1), np.stack([ub, bhi], -1)], 1)  # fmt: skip
        c, s = c[0], s[0]
        with np.errstate(invalid="ignore"):  # a pad that meets nothing: inf (undefined row)
            pts = np.stack([uv[..., 0] * c[:, None] - uv[..., 1] * s[:, None],
                            uv[..., 0] * s[:, None] + uv[..., 1] * c[:, None]], -1)  # fmt: skip
        with np.errstate(invalid="ignore"):
            width = ub - ua
        face = np.stack([c, s], -1)
        nrm = np.concatenate([np.repeat(face[:, None], 2, 1), np.repeat(-face[:, None], 2, 1)], 1)
        ends = outer[np.stack([ea_lo, ea_hi, eb_lo, eb_hi], 1)]
        corner = np.stack([acorner, acorner, bcorner, bcorner], 1)
        nrm = np.where(corner[..., None], n[ends], nrm)
        sl = slice(lo, lo + len(th))
        points[sl], normals[sl], edges[sl] = pts, nrm, ends
        opening[sl] = width
        touched[sl] = np.isfinite(ua) & np.isfinite(ub)
    return points, normals, edges, opening, touched


def jaw_polygons(
    jaw: ParallelJaw, center, theta, opening, *, swept: bool, size: float, draw: bool = False
):
    """Return the two jaws' footprints (or their sweeps) as a ``(2,)`` array of polygons.

    Jaw A (on the ``-u`` side), then jaw B. ``swept``: from the open position
    (``max_opening`` apart) to the faces ``opening`` apart; else the jaws ``opening`` apart.
    A knife edge (``pad_width = 0``) or a jaw without thickness is ``1e-3 * size`` wide or
    thick (``draw``: at least 2 % and 4 % of the size, to be seen).
    """
    c, s = math.cos(theta), math.sin(theta)
    u = np.array([c, s])
    v = np.array([-s, c])
    half_w = max(jaw.pad_width, (0.02 if draw else 1e-3) * size) / 2
    back = max(jaw.finger_thickness, (0.04 if draw else 1e-3) * size)
    polys = []
    for side in (-1.0, 1.0):
        face = np.asarray(center) + side * (opening / 2) * u
        far = np.asarray(center) + side * (max(jaw.max_opening, opening) / 2) * u if swept else face
        rear = far + side * back * u
        ring = [face + half_w * v, rear + half_w * v, rear - half_w * v, face - half_w * v]
        polys.append(shapely.Polygon(ring))
    return np.array(polys, dtype=object)


def jaw_sweep_clear(shape: Shape, jaw: ParallelJaw, center, theta, opening) -> bool:
    """Check with shapely that both jaws, swept from the open width to contact, spare the part.

    The swept region of a jaw is its face (``pad_width`` wide; a knife edge is a line) from
    the open position back by ``finger_thickness``, moved to the contact. It may only touch
    the part: an intersection of area below ``1e-9 size^2`` (of length below ``1e-9 size``
    for a knife edge).
    """
    size = shape.size
    c, s = math.cos(theta), math.sin(theta)
    u, v = np.array([c, s]), np.array([-s, c])
    half = jaw.pad_width / 2
    ok = True
    for side in (-1.0, 1.0):
        face = np.asarray(center) + side * (opening / 2) * u
        rear = np.asarray(center) + side * (max(jaw.max_opening, opening) / 2
                                            + jaw.finger_thickness) * u  # fmt: skip
        if half > 0:
            geom = shapely.Polygon([face + half * v, rear + half * v, rear - half * v,
                                    face - half * v])  # fmt: skip
            ok &= shapely.area(shapely.intersection(geom, shape.geometry)) <= 1e-9 * size**2
        else:
            geom = shapely.LineString([face, rear])
            ok &= shapely.length(shapely.intersection(geom, shape.geometry)) <= 1e-9 * size
    return bool(ok)
