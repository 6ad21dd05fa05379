"""The compiled margins (numba; imported only when the kernel is used): L1 and L-infinity epsilon.

Each kernel computes, grasp by grasp, the values of :mod:`planargrasp.closure._epsilon`
(``_chunk_wrenches``, ``_eps_l1_chunk``, ``_eps_linf_chunk``, ``_positive``) with the same
floating-point operations in the same order, compiled **without** ``fastmath`` (no
reassociation, no fused multiply-add): every plane value is the numpy path's bit for bit. The
maxima and minima propagate NaN as ``np.maximum`` and ``np.minimum`` do (:func:`_max`,
:func:`_min`), and the order in which they are taken cannot change their value except for the
sign of a zero, which :func:`_positive` maps to ``MIN_MARGIN`` either way: the margins are the
numpy path's bit for bit. ``tests/test_kernel.py`` checks that on random and degenerate grasps.

Layout: the wrenches of ``K`` grasps are one array ``w (6 m, K)``, row ``3 e + x`` component ``x``
of edge wrench ``e`` (``2 q + 0`` and ``2 q + 1`` for contact ``q``), so that the loops over
grasps are contiguous and vectorise. A grasp whose wrench components all lie within
:data:`BOUNDED` in absolute value takes the vectorised loops, where no intermediate value can
overflow (every edge difference stays below ``2**101``, a normal component below ``2**203``, a
dot product below ``2**306``) and so none is NaN, and plain comparisons give the maxima and
minima of numpy; any other grasp is computed again by the scalar loops that propagate NaN as
numpy does. One specialisation each: float64 C arrays, int64 index arrays; compiled with
``error_model="numpy"`` (a division by zero gives inf or NaN as in numpy, not an exception).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Wrench components up to this size take the vectorised loops (see the module).
BOUNDED = 2.0**100

#: Slack and floor of the squared bound test of :func:`eps_l1_tabled`.
_SLACK = 1.0 + 2.0**-40
_TINY = 2.0**-300
_TINY_UU = 2.0**-400

#: Grasps per block of the vectorised loops (their values stay in the first cache levels).
_BLOCK = 256

_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}


@njit(inline="always", **_JIT)
def _max(a, b):
    """``np.maximum(a, b)`` on scalars: NaN if either is NaN."""
    return a if (a >= b or a != a) else b


@njit(inline="always", **_JIT)
def _min(a, b):
    """``np.minimum(a, b)`` on scalars: NaN if either is NaN."""
    return a if (a <= b or a != a) else b


@njit(inline="always", **_JIT)
def _positive(v, least):
    """``_epsilon._positive`` on a scalar (``least``: ``MIN_MARGIN``)."""
    return v if (np.isfinite(v) and v > least) else least


@njit(**_JIT)
def unit_wrenches(p, n, mu, cx, cy, rho, sel, w):
    """Wrenches ``w (6 m, S)`` of the grasps ``sel (S,)`` of ``p, n (K, m, 2)``, ``mu (K,)``.

    ``n``: the normals, made unit as numpy's ``n / np.hypot(n[..., 0], n[..., 1])`` does
    (``math.hypot`` and ``np.hypot`` both call the C library's ``hypot``: the same bits); the
    operations of ``_contact_wrenches`` about the reference point ``(cx, cy)`` with torque
    scale ``rho``.
    """
    m = p.shape[1]
    for s in range(sel.shape[0]):
        g = sel[s]
        mv = mu[g]
        for q in range(m):
            h = math.hypot(n[g, q, 0], n[g, q, 1])
            nx, ny = n[g, q, 0] / h, n[g, q, 1] / h
            tx, ty = -ny, nx
            f1x, f1y = nx + mv * tx, ny + mv * ty
            f2x, f2y = nx - mv * tx, ny - mv * ty
            rx, ry = p[g, q, 0] - cx, p[g, q, 1] - cy
            r = 6 * q
            w[r, s], w[r + 1, s] = f1x, f1y
            w[r + 2, s] = (rx * f1y - ry * f1x) / rho
            w[r + 3, s], w[r + 4, s] = f2x, f2y
            w[r + 5, s] = (rx * f2y - ry * f2x) / rho


@njit(**_JIT)
def contact_reach(s0, s1, s2, nu, ue, out):
    """``out (B, C, S)``: ``max(s.w_c1, s.w_c2) / nu`` of planes ``s0, s1, s2, nu (B, S)``.

    For every contact ``c`` of the unit wrench rows ``ue (6, C)``, with the operations of
    ``_planes._contact_reach`` in its order and ``np.maximum``'s NaN (:func:`_max`).
    """
    nb, ns = s0.shape
    for b in range(nb):
        for c in range(ue.shape[1]):
            w0, w1, w2 = ue[0, c], ue[1, c], ue[2, c]
            w3, w4, w5 = ue[3, c], ue[4, c], ue[5, c]
            for s in range(ns):
                d1 = s0[b, s] * w0 + s1[b, s] * w1 + s2[b, s] * w2
                d2 = s0[b, s] * w3 + s1[b, s] * w4 + s2[b, s] * w5
                out[b, c, s] = _max(d1, d2) / nu[b, s]


@njit(**_JIT)
def index_state(idx, n):
    """0: every index of ``idx (K, m)`` in ``[0, n)`` and rows sorted; 1: unsorted; 2: out."""
    state = 0
    for g in range(idx.shape[0]):
        prev = -1
        for q in range(idx.shape[1]):
            v = idx[g, q]
            if v < 0 or v >= n:
                return 2
            if v < prev:
                state = 1
            prev = v
    return state


@njit(**_JIT)
def gather_wrenches(uw, idx, w):
    """``w (6 m, K)``: the unit wrench rows ``uw (6, N)`` of the contacts ``idx (K, m)``."""
    m = idx.shape[1]
    for q in range(m):
        for x in range(6):
            row = 6 * q + x
            for g in range(idx.shape[0]):
                w[row, g] = uw[x, idx[g, q]]


@njit(**_JIT)
def _bounded(w, g0, nb, ok):
    """``ok[i]``: every wrench component of grasp ``g0 + i`` is within :data:`BOUNDED`."""
    for i in range(nb):
        ok[i] = True
    for r in range(w.shape[0]):
        for i in range(nb):
            ok[i] &= abs(w[r, g0 + i]) <= BOUNDED  # NaN: False


@njit(inline="always", **_JIT)
def _support(w, g, nw, s0, s1, s2):
    """``max_x s.w_x`` over the ``nw`` wrenches of grasp ``g`` (``_epsilon._support``)."""
    mx = s0 * w[0, g] + s1 * w[1, g] + s2 * w[2, g]
    for x in range(1, nw):
        mx = _max(mx, s0 * w[3 * x, g] + s1 * w[3 * x + 1, g] + s2 * w[3 * x + 2, g])
    return mx


@njit(inline="always", **_JIT)
def _plane(w, g, ia, ib, ic):
    """Return the plane of wrench rows ``ia, ib, ic`` of grasp ``g`` (``_plane_set``'s steps).

    Returns its normal oriented away from the origin's side ``s0, s1, s2``, its length, the
    orientation value ``side`` and the scale of the ORIENT_RTOL test.
    """
    wa0, wa1, wa2 = w[ia, g], w[ia + 1, g], w[ia + 2, g]
    e10, e11, e12 = w[ib, g] - wa0, w[ib + 1, g] - wa1, w[ib + 2, g] - wa2
    e20, e21, e22 = w[ic, g] - wa0, w[ic + 1, g] - wa1, w[ic + 2, g] - wa2
    u0 = e11 * e22 - e12 * e21
    u1 = e12 * e20 - e10 * e22
    u2 = e10 * e21 - e11 * e20
    side = u0 * wa0 + u1 * wa1 + u2 * wa2
    sg = math.copysign(1.0, side)
    nu = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    scale = (abs(e10) + abs(e11) + abs(e12)) * (abs(e20) + abs(e21) + abs(e22))
    scale = scale * (abs(wa0) + abs(wa1) + abs(wa2))
    return u0 * sg, u1 * sg, u2 * sg, nu, side, scale


@njit(**_JIT)
def _l1_one(w, g, a, b, c, orient_rtol):
    """Return the L1 value of grasp ``g`` before ``_positive``, NaN as numpy (the scalar loops)."""
    nw = w.shape[0] // 3
    best = np.inf
    for s in range(a.shape[0]):
        s0, s1, s2, nu, side, scale = _plane(w, g, 3 * a[s], 3 * b[s], 3 * c[s])
        if not nu > 0:  # a degenerate plane: value inf (NaN lengths too, as numpy's)
            continue
        v = _support(w, g, nw, s0, s1, s2) / nu
        if abs(side) <= orient_rtol * scale:  # either orientation (ORIENT_RTOL)
            v = _min(v, _support(w, g, nw, -s0, -s1, -s2) / nu)
        best = _min(best, v)
    return best


@njit(**_JIT)
def eps_l1(w, a, b, c, orient_rtol, least, out):
    """L1 margins of the force-closure grasps with wrenches ``w (6 m, K)`` into ``out (K,)``.

    ``a, b, c (S,)``: the wrench triples of the planes (``_epsilon._plane_indices``); the
    operations of ``_plane_set`` and ``_plane_value`` (``orient_rtol``: ``ORIENT_RTOL``), then
    ``_positive`` (``least``: ``MIN_MARGIN``). The support of the other orientation,
    ``max_x (-s).w_x``, is ``-min_x s.w_x`` (rounding is symmetric; a zero's sign aside).
    Each step loops over a block of grasps innermost (vectorised).
    """
    nw, k = w.shape[0] // 3, w.shape[1]
    best = np.empty(_BLOCK)
    pl = np.empty((6, _BLOCK))  # per grasp: the normal, its length, max and min of s.w
    ok = np.empty(_BLOCK, np.bool_)
    for g0 in range(0, k, _BLOCK):
        nb = min(_BLOCK, k - g0)
        best[:] = np.inf
        for s in range(a.shape[0]):
            ia, ib, ic = 3 * a[s], 3 * b[s], 3 * c[s]
            for i in range(nb):
                g = g0 + i
                s0, s1, s2, nu, side, scale = _plane(w, g, ia, ib, ic)
                d = s0 * w[0, g] + s1 * w[1, g] + s2 * w[2, g]
                pl[0, i], pl[1, i], pl[2, i] = s0, s1, s2
                # the length, negative where the plane may face either way (ORIENT_RTOL)
                pl[3, i] = -nu if abs(side) <= orient_rtol * scale else nu
                pl[4, i] = d
                pl[5, i] = d
            for x in range(1, nw):
                r = 3 * x
                for i in range(nb):
                    g = g0 + i
                    d = pl[0, i] * w[r, g] + pl[1, i] * w[r + 1, g] + pl[2, i] * w[r + 2, g]
                    pl[4, i] = d if d > pl[4, i] else pl[4, i]
                    pl[5, i] = d if d < pl[5, i] else pl[5, i]
            for i in range(nb):
                nu = abs(pl[3, i])
                v = pl[4, i] / nu
                vn = -pl[5, i] / nu
                v = vn if (pl[3, i] < 0 and vn < v) else v
                v = v if nu > 0 else np.inf
                best[i] = v if v < best[i] else best[i]
        _bounded(w, g0, nb, ok)
        for i in range(nb):
            v = best[i] if ok[i] else _l1_one(w, g0 + i, a, b, c, orient_rtol)
            out[g0 + i] = _positive(v, least)


@njit(**_JIT)
def redo_l1(w, rows, a, b, c, orient_rtol, least, out):
    """Compute the L1 margins of the grasps ``rows`` outside :data:`BOUNDED` (scalar loops).

    The unrolled kernels (``_unroll.eps_l1_<m>``) mark them; NaN propagates as in numpy.
    """
    for g in rows:
        out[g] = _positive(_l1_one(w, g, a, b, c, orient_rtol), least)


@njit(**_JIT)
def redo_linf(w, rows, ci, cj, least, out):
    """Compute the L-infinity margins of the grasps ``rows`` outside :data:`BOUNDED`."""
    one = np.empty(9 * (w.shape[0] // 6))
    for g in rows:
        out[g] = _positive(_linf_one(w, g, ci, cj, one), least)


@njit(inline="always", **_JIT)
def _linf_value(w, g, m, u0, u1, u2):
    """``min(h+, h-) / |u|`` of one candidate normal (``_eps_linf_chunk``), inf if ``u = 0``."""
    nu = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    if not nu > 0:
        return np.inf
    hp = 0.0
    hn = 0.0
    for q in range(m):
        r = 6 * q
        d1 = u0 * w[r, g] + u1 * w[r + 1, g] + u2 * w[r + 2, g]
        d2 = u0 * w[r + 3, g] + u1 * w[r + 4, g] + u2 * w[r + 5, g]
        hp += _max(_max(d1, d2), 0.0)
        hn += _max(_max(-d1, -d2), 0.0)
    return _min(hp, hn) / nu


@njit(**_JIT)
def _edge_rows(w, g, m, ed):
    """``ed (3 m * 3,)``: contact ``q``'s edges ``w_1, w_2, w_2 - w_1`` at ``9 q + 3 j``."""
    for q in range(m):
        for x in range(3):
            ed[9 * q + x] = w[6 * q + x, g]
            ed[9 * q + 3 + x] = w[6 * q + 3 + x, g]
            ed[9 * q + 6 + x] = w[6 * q + 3 + x, g] - w[6 * q + x, g]


@njit(**_JIT)
def _linf_one(w, g, ci, cj, ed):
    """Return the L-infinity value of grasp ``g`` before ``_positive`` (NaN as numpy)."""
    m = w.shape[0] // 6
    _edge_rows(w, g, m, ed)
    best = np.inf
    for s in range(ci.shape[0]):
        i, j = ci[s], cj[s]
        a0, a1, a2 = ed[i], ed[i + 1], ed[i + 2]
        b0, b1, b2 = ed[j], ed[j + 1], ed[j + 2]
        v = _linf_value(w, g, m, a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)
        best = _min(best, v)
    return best


@njit(**_JIT)
def eps_linf(w, ci, cj, least, out):
    """L-infinity margins of the force-closure grasps with wrenches ``w (6 m, K)``.

    The candidate normals of ``_eps_linf_chunk``, in its order, as pairs of edge vectors
    ``ci, cj (S,)`` (offsets ``9 q + 3 j`` of :func:`_edge_rows`): each contact's
    ``w_1 x w_2``, and the cross products of an edge (``w_1``, ``w_2``, ``w_2 - w_1``) of one
    contact with one of another.
    """
    m, k = w.shape[0] // 6, w.shape[1]
    best = np.empty(_BLOCK)
    ok = np.empty(_BLOCK, np.bool_)
    ed = np.empty((9 * m, _BLOCK))
    one = np.empty(9 * m)
    for g0 in range(0, k, _BLOCK):
        nb = min(_BLOCK, k - g0)
        best[:] = np.inf
        for q in range(m):
            for x in range(3):
                for i in range(nb):
                    a, b = w[6 * q + x, g0 + i], w[6 * q + 3 + x, g0 + i]
                    ed[9 * q + x, i] = a
                    ed[9 * q + 3 + x, i] = b
                    ed[9 * q + 6 + x, i] = b - a
        for s in range(ci.shape[0]):
            ii, jj = ci[s], cj[s]
            for i in range(nb):
                g = g0 + i
                a0, a1, a2 = ed[ii, i], ed[ii + 1, i], ed[ii + 2, i]
                b0, b1, b2 = ed[jj, i], ed[jj + 1, i], ed[jj + 2, i]
                u0 = a1 * b2 - a2 * b1
                u1 = a2 * b0 - a0 * b2
                u2 = a0 * b1 - a1 * b0
                nu = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
                hp = 0.0
                hn = 0.0
                for q in range(m):
                    r = 6 * q
                    d1 = u0 * w[r, g] + u1 * w[r + 1, g] + u2 * w[r + 2, g]
                    d2 = u0 * w[r + 3, g] + u1 * w[r + 4, g] + u2 * w[r + 5, g]
                    d = d1 if d1 > d2 else d2
                    hp += d if d > 0.0 else 0.0
                    d = -d1 if -d1 > -d2 else -d2
                    hn += d if d > 0.0 else 0.0
                v = (hp if hp < hn else hn) / nu
                v = v if nu > 0 else np.inf
                best[i] = v if v < best[i] else best[i]
        _bounded(w, g0, nb, ok)
        for i in range(nb):
            v = best[i] if ok[i] else _linf_one(w, g0 + i, ci, cj, one)
            out[g0 + i] = _positive(v, least)


@njit(inline="always", **_JIT)
def _flip_value(ue, idx, g, m, s0, s1, s2, nu):
    """Value of the plane ``-s`` over the wrenches of the first ``m`` contacts of candidate ``g``.

    ``_planes._flipped``'s operations (``m``: all of them, or a prefix's).
    """
    v = 0.0
    for q in range(m):
        c = idx[g, q]
        for e in (0, 3):
            d = (-s0) * ue[e, c] + (-s1) * ue[e + 1, c] + (-s2) * ue[e + 2, c]
            v = d if (q == 0 and e == 0) else _max(v, d)
    return v / nu


@njit(inline="always", **_JIT)
def _reach_one(ue, c, s0, s1, s2, nu):
    """``max(s.w_c1, s.w_c2) / nu`` (``_planes._reach``)."""
    d1 = s0 * ue[0, c] + s1 * ue[1, c] + s2 * ue[2, c]
    d2 = s0 * ue[3, c] + s1 * ue[4, c] + s2 * ue[5, c]
    return _max(d1, d2) / nu


@njit(**_JIT)
def eps_l1_tabled(idx, nn, c2, ue, pair, pair_amb, p_any, tbound, toff, flags, orient_rtol,
                  out):  # fmt: skip
    """Raw L1 values (before ``_positive``) of the force-closure sets ``idx (K, m)``, m >= 4.

    The values of ``_planes._eps_l1_indexed``: the pair planes from the pair rows
    ``pair (P, 20)`` and ``pair_amb (P, 4)`` (``p_any``: the pairs with a plane that may face
    either way, whose other side is taken too; ``flags[0]``: present), the other contacts'
    reach from their unit wrenches ``ue (6, N)``; the triple planes computed from the unit
    wrenches as ``_plane`` does. The sets of a search come in runs that share their first
    ``m - 1`` contacts (the last runs fastest): the planes of that prefix, with their values
    over it, are computed once per run (:func:`_prefix_planes`), and each set adds its last
    contact's reach.

    A plane's value is at least its value over fewer contacts (its own value, its value
    over the prefix) and, for a plane through ``w_a``, at least ``|side| / nu`` (the support
    includes ``s.w_a = |side|`` exactly): a plane whose bound is not below the current least
    value cannot lower it and is skipped. ``tbound (T, 8)`` with its row offsets
    ``toff (N * N,)`` (``flags[1]``: present; see :func:`triple_bounds`) gives the own values
    of the triple planes. That needs every value free of NaN: the caller passes only tables
    whose unit wrenches lie within :data:`BOUNDED` (no product overflows), so the least
    value is the one of the plain path bit for bit.

    The bound ``|side| / nu`` is tested without the root: ``side**2 >= best**2 uu S`` with
    ``uu`` the computed ``|u|**2`` and ``S = 1 + 2**-40`` (:data:`_SLACK`) implies, after the
    few roundings of each side, ``|side| / sqrt(uu) > best (1 + 2**-42)``, hence a computed
    ``|side| / nu >= best``; it is used only for ``best > 2**-300`` and ``uu > 2**-400``
    (:data:`_TINY`, :data:`_TINY_UU`: the right side is then a normal number, and so is the
    left one when the test holds; the wrenches within ``BOUNDED`` keep both finite), and the
    test failing only means the plane is computed.
    """
    k, m = idx.shape[0], idx.shape[1]
    has_pamb, has_bounds = flags[0] != 0, flags[1] != 0
    last = m - 1
    cache = np.empty((2 * last * (last - 1) + 4 * last * (last - 1) * (last - 2) // 3, 7))
    wl = np.empty(6 * m)
    nc = 0
    for g in range(k):
        fresh = g == 0
        for q in range(last):
            fresh = fresh or idx[g, q] != idx[g - 1, q]
        if fresh:  # a new prefix (the first m - 1 contacts): its planes over it, once
            _fill_wrenches(wl, ue, idx, g, range(last))
            nc = _prefix_planes(idx, g, c2, ue, pair, pair_amb, has_pamb, wl, orient_rtol, cache)
        _fill_wrenches(wl, ue, idx, g, range(last, m))
        best = _cached_planes(cache, nc, ue, idx[g, last], np.inf)
        best = _last_pairs(idx, g, c2, ue, pair, pair_amb, p_any, has_pamb, best)
        for p in range(last):
            for q in range(p + 1, last):
                at = toff[idx[g, p] * nn + idx[g, q]] + idx[g, last] if has_bounds else -1
                best = _triple_fly(wl, m, (p, q, last), tbound, at, orient_rtol, best)
        out[g] = best


@njit(inline="always", **_JIT)
def _fill_wrenches(wl, ue, idx, g, positions):
    """Copy the unit wrenches of ``idx[g, q]`` for ``q`` in ``positions`` into ``wl``."""
    for q in positions:
        for e in range(2):
            for x in range(3):
                wl[3 * (2 * q + e) + x] = ue[3 * e + x, idx[g, q]]


@njit(inline="always", **_JIT)
def _keep_plane(cache, n, s0, s1, s2, nu, v, vneg, amb):
    """Store one prefix plane in row ``n`` of ``cache``; return ``n + 1``."""
    cache[n, 0], cache[n, 1], cache[n, 2], cache[n, 3] = s0, s1, s2, nu
    cache[n, 4], cache[n, 5], cache[n, 6] = v, vneg, 1.0 if amb else 0.0
    return n + 1


@njit(**_JIT)
def _prefix_planes(idx, g, c2, ue, pair, pair_amb, has_pamb, wl, orient_rtol, cache):
    """Fill ``cache`` with the planes of set ``g``'s prefix (its first ``m - 1`` contacts).

    Per plane: its normal and length, its value over the prefix (``max(own, reach of the
    other prefix contacts)`` for a pair plane, the support over the prefix's wrenches ``wl``
    over ``nu`` for a triple plane), the other side's value over the prefix and whether that
    side counts (a plane that may face either way). With the last contact's reach, each is
    the plane's value over the whole set: the same floats (a maximum of the same values).
    Returns the number of planes.
    """
    m = idx.shape[1]
    last = m - 1
    n = 0
    for p in range(last):
        for q in range(p + 1, last):
            pid = idx[g, p] + c2[idx[g, q]]
            for s in range(4):
                s0, s1, s2, nu = pair[pid, s], pair[pid, 4 + s], pair[pid, 8 + s], pair[pid, 12 + s]
                v = pair[pid, 16 + s]
                for r in range(last):
                    if r != p and r != q:
                        v = _max(v, _reach_one(ue, idx[g, r], s0, s1, s2, nu))
                amb = has_pamb and pair_amb[pid, s]
                vneg = _flip_value(ue, idx, g, last, s0, s1, s2, nu) if amb else np.inf
                n = _keep_plane(cache, n, s0, s1, s2, nu, v, vneg, amb)
    for p in range(last):
        for q in range(p + 1, last):
            for r in range(q + 1, last):
                for a in range(2):
                    for b in range(2):
                        for cc in range(2):
                            ia, ib, ic = 3 * (2 * p + a), 3 * (2 * q + b), 3 * (2 * r + cc)
                            s0, s1, s2, uu, side, scale = _plane_local(wl, ia, ib, ic)
                            nu = math.sqrt(uu)
                            v, vneg, amb = np.inf, np.inf, False  # a degenerate plane: no value
                            if nu > 0:
                                v = _support_local(wl, 2 * last, s0, s1, s2) / nu
                                amb = abs(side) <= orient_rtol * scale
                                if amb:
                                    vneg = _support_local(wl, 2 * last, -s0, -s1, -s2) / nu
                            n = _keep_plane(cache, n, s0, s1, s2, nu, v, vneg, amb)
    return n


@njit(inline="always", **_JIT)
def _cached_planes(cache, nc, ue, c, best):
    """Lower ``best`` by the prefix planes of ``cache`` completed with contact ``c``."""
    for j in range(nc):
        s0, s1, s2, nu = cache[j, 0], cache[j, 1], cache[j, 2], cache[j, 3]
        v = cache[j, 4]
        if v < best:  # else the plane cannot lower best
            best = _min(best, _max(v, _reach_one(ue, c, s0, s1, s2, nu)))
        if cache[j, 6] != 0.0:
            best = _min(best, _max(cache[j, 5], _reach_one(ue, c, -s0, -s1, -s2, nu)))
    return best


@njit(inline="always", **_JIT)
def _last_pairs(idx, g, c2, ue, pair, pair_amb, p_any, has_pamb, best):
    """Lower ``best`` by the planes of the pairs of set ``g``'s last contact."""
    m = idx.shape[1]
    last = m - 1
    for p in range(last):
        pid = idx[g, p] + c2[idx[g, last]]
        for s in range(4):
            v = pair[pid, 16 + s]
            if v < best:
                s0, s1, s2, nu = pair[pid, s], pair[pid, 4 + s], pair[pid, 8 + s], pair[pid, 12 + s]
                for r in range(last):
                    if r != p:
                        v = _max(v, _reach_one(ue, idx[g, r], s0, s1, s2, nu))
                best = _min(best, v)
        if has_pamb and p_any[pid]:
            for s in range(4):
                if pair_amb[pid, s]:
                    s0, s1, s2, nu = (
                        pair[pid, s],
                        pair[pid, 4 + s],
                        pair[pid, 8 + s],
                        pair[pid, 12 + s],
                    )
                    best = _min(best, _flip_value(ue, idx, g, m, s0, s1, s2, nu))
    return best


@njit(inline="always", **_JIT)
def _triple_fly(wl, m, pqr, tbound, at, orient_rtol, best):
    """Lower ``best`` by the planes of the positions ``pqr``, computed from the wrenches ``wl``.

    ``at``: the triple's row of the bound table (``-1``: none); see :func:`eps_l1_tabled`.
    """
    p, q, r = pqr
    nw = 2 * m
    for a in range(2):
        for b in range(2):
            for cc in range(2):
                if at >= 0 and tbound[at, 4 * a + 2 * b + cc] >= best:
                    continue
                ia, ib, ic = 3 * (2 * p + a), 3 * (2 * q + b), 3 * (2 * r + cc)
                s0, s1, s2, uu, side, scale = _plane_local(wl, ia, ib, ic)
                amb = abs(side) <= orient_rtol * scale
                # |side| / nu >= best for sure (squares: no root; see eps_l1_tabled)
                if (not amb and best > _TINY and uu > _TINY_UU
                        and side * side >= best * best * uu * _SLACK):  # fmt: skip
                    continue
                nu = math.sqrt(uu)
                if not nu > 0:
                    continue
                v = _support_local(wl, nw, s0, s1, s2) / nu
                if amb:
                    v = _min(v, _support_local(wl, nw, -s0, -s1, -s2) / nu)
                best = _min(best, v)
    return best


@njit(inline="always", **_JIT)
def _plane_local(wl, ia, ib, ic):
    """:func:`_plane` on one grasp's wrenches ``wl (3 E,)``, the squared length for ``nu``."""
    wa0, wa1, wa2 = wl[ia], wl[ia + 1], wl[ia + 2]
    e10, e11, e12 = wl[ib] - wa0, wl[ib + 1] - wa1, wl[ib + 2] - wa2
    e20, e21, e22 = wl[ic] - wa0, wl[ic + 1] - wa1, wl[ic + 2] - wa2
    u0 = e11 * e22 - e12 * e21
    u1 = e12 * e20 - e10 * e22
    u2 = e10 * e21 - e11 * e20
    side = u0 * wa0 + u1 * wa1 + u2 * wa2
    sg = math.copysign(1.0, side)
    uu = u0 * u0 + u1 * u1 + u2 * u2
    scale = (abs(e10) + abs(e11) + abs(e12)) * (abs(e20) + abs(e21) + abs(e22))
    scale = scale * (abs(wa0) + abs(wa1) + abs(wa2))
    return u0 * sg, u1 * sg, u2 * sg, uu, side, scale


@njit(inline="always", **_JIT)
def _support_local(wl, nw, s0, s1, s2):
    """:func:`_support` on one grasp's wrenches ``wl (3 E,)``."""
    mx = s0 * wl[0] + s1 * wl[1] + s2 * wl[2]
    for x in range(1, nw):
        mx = _max(mx, s0 * wl[3 * x] + s1 * wl[3 * x + 1] + s2 * wl[3 * x + 2])
    return mx


@njit(**_JIT)
def triple_bounds(ue, orient_rtol, toff, out):
    """``out (T, 8)``: a lower bound of each plane of every contact triple.

    Rows in lexicographic order of the triples ``i < j < k`` (row ``toff[i * N + j] + k``,
    ``toff`` filled here), so that the sets of a search, whose last contact runs fastest,
    read neighbouring rows. The bound is the plane's own value, its support over the
    triple's six wrenches over ``nu``, with the operations of :func:`eps_l1_tabled` (so at
    most the value it computes over more wrenches); ``-inf`` for a plane that may face
    either way (its value is the least over both sides: not bounded by one), ``inf`` for a
    degenerate one (never a value).
    """
    nn = ue.shape[1]
    wl = np.empty(18)
    row = 0
    for i in range(nn):
        for j in range(i + 1, nn):
            toff[i * nn + j] = row - (j + 1)
            for kk in range(j + 1, nn):
                for q, c in enumerate((i, j, kk)):
                    for e in range(2):
                        for x in range(3):
                            wl[3 * (2 * q + e) + x] = ue[3 * e + x, c]
                for a in range(2):
                    for b in range(2):
                        for cc in range(2):
                            s0, s1, s2, uu, side, scale = _plane_local(
                                wl, 3 * a, 3 * (2 + b), 3 * (4 + cc)
                            )
                            nu = math.sqrt(uu)
                            v = np.inf
                            if nu > 0:
                                v = _support_local(wl, 6, s0, s1, s2) / nu
                                if abs(side) <= orient_rtol * scale:
                                    v = -np.inf
                            out[row, 4 * a + 2 * b + cc] = v
                row += 1


@njit(**_JIT)
def pair_bound_keep(idx, c2, pair, ue, thr, keep):
    """``keep[g]``: the pair-plane bound of set ``idx[g]`` reaches ``thr`` (the pruned search).

    The bound of a set is the least, over its contact pairs, of the least of the pair's four
    plane values over the set (``max(own, reach of every other contact)``, the reach from
    the pair rows ``pair (P, 20)`` and the unit wrenches ``ue (6, N)`` as
    :func:`_reach_one`); a pair whose four values hold a NaN bounds nothing, as
    ``np.minimum`` makes it in the numpy search (``search/_bound.py``).
    """
    k, m = idx.shape[0], idx.shape[1]
    for g in range(k):
        ok = True
        for p in range(m):
            for q in range(p + 1, m):
                pid = idx[g, p] + c2[idx[g, q]]
                own = pair[pid, 16]
                for s in range(1, 4):
                    own = _min(own, pair[pid, 16 + s])
                if not own < thr:  # no plane below thr (or a NaN): this pair cannot prune
                    continue
                least = np.inf
                for s in range(4):
                    v = pair[pid, 16 + s]
                    s0, s1, s2, nu = (
                        pair[pid, s],
                        pair[pid, 4 + s],
                        pair[pid, 8 + s],
                        pair[pid, 12 + s],
                    )
                    for r in range(m):
                        if r != p and r != q:
                            v = _max(v, _reach_one(ue, idx[g, r], s0, s1, s2, nu))
                    least = v if s == 0 else _min(least, v)
                if least < thr:
                    ok = False
                    break
            if not ok:
                break
        keep[g] = ok
