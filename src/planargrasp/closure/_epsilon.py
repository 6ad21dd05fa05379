"""Margins of force-closure grasps: the Ferrari-Canny L1 and L-infinity epsilon."""

from __future__ import annotations

from functools import cache
from itertools import combinations

import numpy as np

from planargrasp.closure._batch import (
    _as_chunk,
    _chunk_wrenches,
    _decide_batch,
    _flat,
    _verdict_chunk,
)
from planargrasp.closure._kernel import batch_margins, wrench_margins
from planargrasp.closure._wrenches import _WORK, CHUNK, Norm, _cross, _dot, _quiet, _select
from planargrasp.errors import InputError

# plane geometry shared by the plain and the table paths of epsilon (L1)


def _edge_arrays(w):
    """Per-position wrench tuples ``w[p] = (w1, w2, M)`` to component arrays ``(2 m, K)``."""
    return tuple(np.stack([w[p][e][x] for p in range(len(w)) for e in range(2)]) for x in range(3))


#: A plane through three wrenches whose computed ``u . w_a`` is within this factor of
#: ``|e1|_1 |e2|_1 |w_a|_1`` (``e1, e2`` its two edge vectors) may be oriented either way:
#: the rounding of ``u = e1 x e2`` and of the dot product (a few roundings, each at most
#: ``eps`` relative to those magnitudes) can flip a sign that small. Such a plane passes
#: within rounding of the origin: a grasp that is force-closure only by a hair, whose nearest
#: facet is that plane; its value is then taken over both orientations (each is at least
#: epsilon, and the facet's outward one equals it).
ORIENT_RTOL = 64.0 * np.finfo(float).eps


def _plane_set(we, a, b, c):
    """Oriented planes through the edge wrenches ``a[s], b[s], c[s]`` of ``we = (wx, wy, wt)``.

    ``we`` holds component arrays ``(E, K)``; ``a, b, c`` are index arrays ``(S,)``. Returns the
    normal ``su = +-(w_b - w_a) x (w_c - w_a)`` oriented so that ``su.w_a >= 0`` (away from
    the origin; either way when it is 0), its length ``nu`` (1 where it is zero),
    ``live = |u| > 0`` and ``amb``, the live planes whose orientation rounding could flip
    (:data:`ORIENT_RTOL`), all ``(S, K)``.
    """
    wa = tuple(x[a] for x in we)
    wb = tuple(x[b] for x in we)
    wc = tuple(x[c] for x in we)
    e1 = (wb[0] - wa[0], wb[1] - wa[1], wb[2] - wa[2])
    e2 = (wc[0] - wa[0], wc[1] - wa[1], wc[2] - wa[2])
    u = _cross(e1, e2)
    side = _dot(u, wa)
    sg = np.copysign(1.0, side)
    su = (u[0] * sg, u[1] * sg, u[2] * sg)
    nu = np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    live = nu > 0
    scale = _l1(e1) * _l1(e2) * _l1(wa)
    amb = live & (np.abs(side) <= ORIENT_RTOL * scale)
    return su, np.where(live, nu, 1.0), live, amb


def _l1(v):
    return np.abs(v[0]) + np.abs(v[1]) + np.abs(v[2])


def _support(su, we, cols):
    """``max_{x in cols} su.w_x`` for planes ``su (S, K)`` and edge wrenches ``we (E, K)``."""
    out = None
    for x in cols:
        w0, w1, w2 = (c[x] for c in we)
        d = su[0] * w0 + su[1] * w1 + su[2] * w2
        out = d if out is None else np.maximum(out, d)
    return out


def _value(mx, nu, live):
    """Plane value ``mx / nu`` (a support value over the unit normal), ``inf`` if degenerate."""
    return np.where(live, mx / nu, np.inf)


def _plane_value(su, nu, live, amb, we, cols):
    """Plane values over the wrenches ``cols``; both orientations where ``amb`` (see above)."""
    v = _value(_support(su, we, cols), nu, live)
    if amb.any():
        neg = (-su[0], -su[1], -su[2])
        v = np.where(amb, np.minimum(v, _value(_support(neg, we, cols), nu, live)), v)
    return v


@cache
def _plane_indices(m):
    """Edge-index triples ``(a, b, c)`` of every plane through three of ``2 m`` edge wrenches.

    Returns ``(pairs, triples)``: for each contact pair ``(p, q)`` the four planes through
    three of their edges, and for each contact triple ``(p, q, r)`` the eight through one edge
    of each, as ``(contacts, a, b, c)`` with ``a < b < c`` in the flat edge order ``2 p + e``.
    """
    pairs = []
    for p, q in combinations(range(m), 2):
        e = (2 * p, 2 * p + 1, 2 * q, 2 * q + 1)
        abc = [(e[0], e[1], e[2]), (e[0], e[1], e[3]), (e[0], e[2], e[3]), (e[1], e[2], e[3])]
        pairs.append(((p, q), *(np.array(v) for v in zip(*abc, strict=True))))
    triples = []
    for p, q, r in combinations(range(m), 3):
        abc = [
            (2 * p + x, 2 * q + y, 2 * r + z) for x in range(2) for y in range(2) for z in range(2)
        ]
        triples.append(((p, q, r), *(np.array(v) for v in zip(*abc, strict=True))))
    return pairs, triples


@cache
def _plane_arrays(m):
    """Return the wrench triples ``(a, b, c)`` of every plane, pairs then triples."""
    pairs, triples = _plane_indices(m)
    return tuple(np.concatenate([g[x] for g in pairs + triples]) for x in (1, 2, 3))


def _eps_l1_chunk(w, m):
    """Ferrari-Canny L1 value of one chunk of force-closure grasps.

    The origin is interior to the hull of the primitive wrenches, so for every plane through
    three of them, with unit normal ``u`` oriented away from the origin, the support value
    ``h(u) = max_x u.w_x`` is at least epsilon, with equality for the nearest facet: epsilon is
    the least support value over all such planes (degenerate planes skipped), and no facet test
    is needed.
    """
    we = _edge_arrays(w)
    k = we[0].shape[1]
    best = np.full(k, np.inf)
    a, b, c = _plane_arrays(m)
    step = max(64, _WORK // a.size)
    for s in range(0, k, step):
        ws = tuple(x[:, s : s + step] for x in we)
        su, nu, live, amb = _plane_set(ws, a, b, c)
        v = _plane_value(su, nu, live, amb, ws, range(2 * m))
        best[s : s + step] = v.min(axis=0)
    return best


def _eps_linf_chunk(w, m):
    """L-infinity margin: ``min_u sum_i max(0, u.w_i1, u.w_i2)`` over candidate facet normals."""
    k = np.shape(w[0][2])[0]
    cands = []
    for p in range(m):
        cands.append(_cross(w[p][0], w[p][1]))
    edges = []
    for p in range(m):
        w1, w2 = w[p][0], w[p][1]
        edges.append([w1, w2, (w2[0] - w1[0], w2[1] - w1[1], w2[2] - w1[2])])
    for p, q in combinations(range(m), 2):
        for e1 in edges[p]:
            for e2 in edges[q]:
                cands.append(_cross(e1, e2))
    best = np.full(k, np.inf)
    for u in cands:
        nu = np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
        ok = nu > 0
        hp = np.zeros(k)
        hn = np.zeros(k)
        for p in range(m):
            d1 = _dot(u, w[p][0])
            d2 = _dot(u, w[p][1])
            hp += np.maximum(np.maximum(d1, d2), 0.0)
            hn += np.maximum(np.maximum(-d1, -d2), 0.0)
        val = np.where(ok, np.minimum(hp, hn) / np.where(ok, nu, 1.0), np.inf)
        np.minimum(best, val, out=best)
    return best


def _epsilon_chunk(w, m, norm, fc):
    """Margins of one chunk: ``w`` unit-normal wrenches, ``fc`` the exact verdicts.

    On the compiled kernel the margins of the force-closure grasps are computed compiled
    (the same values, see :mod:`planargrasp.closure._numba_margin`).
    """
    out = np.zeros(fc.shape[0])
    if not fc.any():
        return out
    if fc.all():
        ws = w
    else:
        ws = [_select(x, fc) for x in w]
    got = None
    if m >= 2:
        got = wrench_margins(_wrench_stack(ws), norm, _plane_arrays(m), ORIENT_RTOL, MIN_MARGIN)
    if got is None:
        got = _positive(_eps_l1_chunk(ws, m) if norm == "l1" else _eps_linf_chunk(ws, m))
    out[fc] = got
    return out


def _wrench_stack(w):
    """Per-position wrench tuples ``w[p] = (w1, w2, M)`` to rows ``(6 m, K)``."""
    return np.stack([np.broadcast_to(x, np.shape(w[0][2])) for p in w for e in p[:2] for x in e])


def _chunk_margins(p, n, mu, c, rho, m, norm, fc):
    """Margins of one chunk of validated contacts ``(K, m, 2)`` with exact verdicts ``fc``.

    On the compiled kernel the unit normals (the same bits: the C library's ``hypot``),
    wrenches and margins of the force-closure grasps are computed compiled.
    """
    out = np.zeros(fc.shape[0])
    if not fc.any():
        return out
    if m >= 2:
        sel = np.flatnonzero(fc)
        got = batch_margins(p, n, mu, c, rho, sel, norm, _plane_arrays(m), ORIENT_RTOL,
                            MIN_MARGIN)  # fmt: skip
        if got is not None:
            out[sel] = got
            return out
    nu = n / np.hypot(n[..., 0], n[..., 1])[..., None]
    ws = [_select(x, fc) for x in _chunk_wrenches(p, nu, mu, c, rho)]
    out[fc] = _positive(_eps_l1_chunk(ws, m) if norm == "l1" else _eps_linf_chunk(ws, m))
    return out


#: The margin reported for a force-closure grasp whose floating-point margin rounds to zero or
#: below (the verdict is exact; the margin is only as accurate as floating point).
MIN_MARGIN = np.finfo(float).tiny


def _positive(val):
    """Margins of force-closure grasps: at least :data:`MIN_MARGIN` (never 0 or negative)."""
    return np.where(np.isfinite(val) & (val > MIN_MARGIN), val, MIN_MARGIN)


@_quiet
def epsilon(
    points,
    normals,
    mu,
    *,
    center=(0.0, 0.0),
    torque_scale=1.0,
    norm: Norm = "l1",
    chunk: int = CHUNK,
    validate: bool = True,
):
    """Ferrari-Canny margin of a batch of planar grasps.

    Parameters
    ----------
    points : (..., m, 2) float
        Contact points.
    normals : (..., m, 2) float
        Inward normals, any positive length (they are normalised first).
    mu : float or (...) float
        Friction coefficient(s), ``>= 0``.
    center : (2,) float
        Reference point ``c`` of the torques.
    torque_scale : float
        Torque scale ``rho > 0``: torques are divided by it.
    norm : {"l1", "linf"}
        ``"l1"``: distance from the origin to the nearest facet of the convex hull of the
        ``2 m`` primitive wrenches. ``"linf"``: the same for the Minkowski sum over contacts of
        ``{0, w_i1, w_i2}``.
    chunk : int
        Candidates evaluated at once.
    validate : bool, default True
        ``False`` trusts the arguments (finite, non-zero normals, ``mu >= 0``): for stages
        whose inputs were validated once already.

    Returns
    -------
    (...) float
        The margin; 0 exactly where :func:`force_closure` (on the same, unnormalised
        contacts) says False.

    Notes
    -----
    Edges ``n +- mu t`` have a unit normal component. Scaling the points by ``s`` about
    ``center`` together with ``torque_scale`` leaves epsilon unchanged; scaling the points
    alone by ``s`` changes the torques by ``s``. For ``"l1"``: the origin is interior, so for
    every plane through three primitive wrenches, with unit normal ``u`` oriented away from the
    origin, the support value ``max_x u.w_x`` is at least epsilon, with equality for the
    nearest facet; epsilon is the least support value over all such planes (degenerate planes
    skipped), with no facet test. For ``"linf"`` the facet normals of
    the Minkowski sum are among the triangle normals ``w_i1 x w_i2`` and the cross products of
    an edge of one triangle with an edge of another, and the margin is the least support value
    ``sum_i max(0, u.w_i1, u.w_i2)`` over those unit normals.

    Examples
    --------
    >>> r = 2.0
    >>> e = epsilon([[r, 0], [-r, 0]], [[-1, 0], [1, 0]], 0.5, torque_scale=r)
    >>> bool(abs(e - 0.5 / np.sqrt(0.25 + 2)) < 1e-12)
    True
    """
    if norm not in ("l1", "linf"):
        raise InputError(f"norm: expected 'l1' or 'linf', got {norm!r}")
    chunk = _as_chunk(chunk)
    p, n, mu_f, c, rho, batch, m = _flat(points, normals, mu, center, torque_scale, validate)
    k = p.shape[0]
    out = np.zeros(k)
    for s in range(0, k, chunk):
        e = min(k, s + chunk)
        fc = _verdict_chunk(p[s:e], n[s:e], mu_f[s:e], "exact", c, rho)
        out[s:e] = _chunk_margins(p[s:e], n[s:e], mu_f[s:e], c, rho, m, norm, fc)
    return out.reshape(batch)


def score_batch(p, n, mu, c, rho, method="exact", chunk=CHUNK):
    """Verdicts ``(K,)`` by ``method`` and L1 epsilon ``(K,)`` of validated contacts.

    For a search with no shared table: the same numbers as :func:`force_closure` and
    :func:`epsilon` (one exact verdict pass serves both when ``method`` is exact), without
    checking the inputs again.

    Parameters
    ----------
    p, n : (K, m, 2) float
        Points and normals, already validated (finite, non-zero normals).
    mu : float
        Friction coefficient.
    c : (2,) float
        Torque reference point.
    rho : float
        Torque scale.
    method : {"exact", "paper", "lp"}
        The verdicts' method (the margins are the exact test's).
    chunk : int
        Candidates evaluated at once.

    Returns
    -------
    verdict : (K,) bool
    eps : (K,) float
    """
    k, m = p.shape[:2]
    c = np.asarray(c, dtype=float)
    mu_f = np.full(k, float(mu))
    verdict = np.zeros(k, dtype=bool)
    eps = np.zeros(k)
    for s in range(0, k, chunk):
        e = min(k, s + chunk)
        fc = _verdict_chunk(p[s:e], n[s:e], mu_f[s:e], "exact", c, rho)
        verdict[s:e] = fc if method == "exact" else _decide_batch(
            p[s:e], n[s:e], mu_f[s:e], c, rho, method, chunk)  # fmt: skip
        eps[s:e] = _chunk_margins(p[s:e], n[s:e], mu_f[s:e], c, rho, m, "l1", fc)
    return verdict, eps
