"""Force closure of planar point-contact grasps with Coulomb friction: exact tests and margins.

Conventions (see ``shared/notes/force-closure.md``): contact ``i`` has point ``p_i`` and inward
normal ``n_i`` (any positive length), tangent ``t_i = (-n_y, n_x)``, friction-cone edges
``f_i1 = n_i + mu t_i`` and ``f_i2 = n_i - mu t_i``; the primitive wrench of an edge is
``(f_x, f_y, ((p - c) x f) / rho)`` with reference point ``c`` (``center``) and torque scale
``rho`` (``torque_scale``). A grasp is force-closure (strictly) when the ``2 m`` primitive
wrenches positively span R^3; a marginal grasp (origin on the hull boundary) is not.

The exact decision works on the signs of the 3x3 determinants ``det(w_a, w_b, w_c)`` of the
primitive wrenches: the grasp is force-closure iff some determinant is non-zero (rank 3) and,
for every pair ``(a, b)``, the determinants ``det(w_a, w_b, w_c)`` over the other wrenches ``c``
are either all zero or take both strict signs. Each pair of edges from two contacts is one
central-axis test point of the paper (the intersection of the two edge lines, where the torque
of the plane spanned by the two wrenches vanishes); the pairs of edges of one contact are the
contact points themselves. A determinant counts as zero when its magnitude is below
``64 eps`` times the product of the magnitudes of its three wrenches, so integer and dyadic
inputs are decided exactly.

The decision is split into parts that depend on one contact, on a pair of contacts and on a
triple of contacts, so that a grasp search over one shared contact set (:func:`prepare`,
:func:`force_closure_indices`, :func:`epsilon_indices`) computes each part once; the batch
functions evaluate the same parts per candidate, with the same arithmetic, so the verdicts are
bit-identical.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from typing import Literal

import numpy as np

from planargrasp.errors import InputError

__all__ = [
    "ContactTable",
    "epsilon",
    "epsilon_indices",
    "force_closure",
    "force_closure_indices",
    "min_friction",
    "prepare",
    "resists",
]

#: Relative tolerance of a determinant (times the product of the wrench magnitudes).
DET_RTOL = 64.0 * np.finfo(float).eps

#: Default number of candidates evaluated at once (memory is O(chunk) whatever the batch).
CHUNK = 16384

Method = Literal["exact", "paper", "lp"]
Norm = Literal["l1", "linf"]


# --------------------------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------------------------


def _as_contacts(points, normals):
    """Validate ``points`` and ``normals`` and return them as float arrays ``(..., m, 2)``."""
    try:
        p = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"points: cannot be read as a float array ({exc})") from None
    try:
        n = np.asarray(normals, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"normals: cannot be read as a float array ({exc})") from None
    for name, a in (("points", p), ("normals", n)):
        if a.ndim < 2 or a.shape[-1] != 2:
            raise InputError(f"{name}: expected shape (..., m, 2), got {a.shape}")
        if a.shape[-2] < 1:
            raise InputError(f"{name}: need at least one contact (m >= 1), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise InputError(f"{name}: contains NaN or infinite values")
    if p.shape != n.shape:
        raise InputError(f"points and normals: shapes differ, {p.shape} and {n.shape}")
    if n.size and np.any((n[..., 0] == 0) & (n[..., 1] == 0)):
        raise InputError("normals: contains a zero vector (a contact needs a direction)")
    return p, n


def _as_mu(mu, batch_shape, name="mu"):
    try:
        m = np.asarray(mu, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: cannot be read as a float ({exc})") from None
    if not np.all(np.isfinite(m)) or np.any(m < 0):
        raise InputError(f"{name}: must be finite and >= 0, got {mu!r}")
    try:
        return np.broadcast_to(m, batch_shape)
    except ValueError:
        raise InputError(
            f"{name}: shape {m.shape} does not broadcast to the batch shape {batch_shape}"
        ) from None


def _as_center(center):
    try:
        c = np.asarray(center, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"center: cannot be read as a float pair ({exc})") from None
    if c.shape != (2,) or not np.all(np.isfinite(c)):
        raise InputError(f"center: expected two finite numbers, got {center!r}")
    return c


def _as_scale(torque_scale):
    try:
        r = float(torque_scale)
    except (TypeError, ValueError):
        raise InputError(
            f"torque_scale: expected a positive number, got {torque_scale!r}"
        ) from None
    if not np.isfinite(r) or r <= 0:
        raise InputError(f"torque_scale: expected a finite number > 0, got {torque_scale!r}")
    return r


# --------------------------------------------------------------------------------------------
# per-contact data: primitive wrenches as component arrays
# --------------------------------------------------------------------------------------------


def _contact_wrenches(px, py, nx, ny, mu, cx, cy, rho):
    """Primitive wrenches of contacts given as component arrays (any common shape).

    Returns ``((w1x, w1y, w1t), (w2x, w2y, w2t), M)`` where ``M`` is the largest absolute
    component of the two wrenches (the magnitude used by the determinant tolerance).
    """
    tx, ty = -ny, nx
    f1x, f1y = nx + mu * tx, ny + mu * ty
    f2x, f2y = nx - mu * tx, ny - mu * ty
    rx, ry = px - cx, py - cy
    t1 = (rx * f1y - ry * f1x) / rho
    t2 = (rx * f2y - ry * f2x) / rho
    mag = np.maximum.reduce(
        [np.abs(f1x), np.abs(f1y), np.abs(t1), np.abs(f2x), np.abs(f2y), np.abs(t2)]
    )
    return (f1x, f1y, t1), (f2x, f2y, t2), mag


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(u, w):
    return u[0] * w[0] + u[1] * w[1] + u[2] * w[2]


_U8 = np.uint8


def _bits(d, tol):
    """Sign of ``d`` as two bits: 1 if ``d > tol``, 2 if ``d < -tol``, 0 if ``|d| <= tol``."""
    return (d > tol).view(_U8) | ((d < -tol).view(_U8) << _U8(1))


def _swap(b):
    """Flip the sign encoded by :func:`_bits` (swap the two bits)."""
    return ((b & _U8(1)) << _U8(1)) | (b >> _U8(1))


# --------------------------------------------------------------------------------------------
# the shared decision: pair parts, triple parts, combination
# --------------------------------------------------------------------------------------------


def _pair_part(wi, wj):
    """Compute the determinant signs that depend on the two contacts ``i < j`` only.

    ``wi = (wi1, wi2, Mi)`` as returned by :func:`_contact_wrenches`. Returns ``code``
    (uint16: bits 0-7 the four cross pairs ``(i_a, j_b)`` against the other edge of ``i`` and
    of ``j``, bits 8-9 the self pair of ``i`` against ``j``'s edges, bits 10-11 the self pair
    of ``j`` against ``i``'s edges), the four cross products ``u[a][b] = w_ia x w_jb`` and the
    tolerance factor ``64 eps Mi Mj``.
    """
    wi1, wi2, mi = wi
    wj1, wj2, mj = wj
    tij = DET_RTOL * mi * mj
    ui = _cross(wi1, wi2)
    ti = tij * mi
    tj = tij * mj
    a1 = _bits(_dot(ui, wj1), ti)  # det(i1, i2, j1)
    a2 = _bits(_dot(ui, wj2), ti)  # det(i1, i2, j2)
    u = [[_cross(wi1, wj1), _cross(wi1, wj2)], [_cross(wi2, wj1), _cross(wi2, wj2)]]
    b1 = _bits(_dot(u[0][0], wj2), tj)  # det(i1, j1, j2)
    b2 = _bits(_dot(u[1][0], wj2), tj)  # det(i2, j1, j2)
    a = (a1, a2)
    b = (b1, b2)
    code = np.zeros(np.shape(a1), dtype=np.uint16)
    for ia in range(2):
        for jb in range(2):
            # pair (i_a, j_b): det(i_a, j_b, i_other) = (-1 if a == 0 else +1) * A_b,
            # det(i_a, j_b, j_other) = (+1 if b == 0 else -1) * B_a
            fa = _swap(a[jb]) if ia == 0 else a[jb]
            fb = b[ia] if jb == 0 else _swap(b[ia])
            code |= (fa | fb).astype(np.uint16) << np.uint16(2 * (2 * ia + jb))
    code |= (a1 | a2).astype(np.uint16) << np.uint16(8)
    code |= (b1 | b2).astype(np.uint16) << np.uint16(10)
    return code, u, tij


def _triple_part(u, tij, wk):
    """Compute the determinant signs of three contacts ``i < j < k`` (three views, uint32).

    Bits 0-7: pairs ``(i_a, j_b)`` against ``k``'s edges; bits 8-15: pairs ``(i_a, k_c)``
    against ``j``'s edges; bits 16-23: pairs ``(j_b, k_c)`` against ``i``'s edges.
    """
    wk1, wk2, mk = wk
    t = tij * mk
    d = [[[_bits(_dot(u[ia][jb], w), t) for w in (wk1, wk2)] for jb in range(2)] for ia in range(2)]
    out = np.zeros(np.shape(d[0][0][0]), dtype=np.uint32)
    for x in range(2):
        for y in range(2):
            vij = d[x][y][0] | d[x][y][1]  # det(i_x, j_y, k_c)
            vik = _swap(d[x][0][y] | d[x][1][y])  # det(i_x, k_y, j_b) = -D(x, b, y)
            vjk = d[0][x][y] | d[1][x][y]  # det(j_x, k_y, i_a) = +D(a, x, y)
            s = 2 * (2 * x + y)
            out |= vij.astype(np.uint32) << np.uint32(s)
            out |= vik.astype(np.uint32) << np.uint32(8 + s)
            out |= vjk.astype(np.uint32) << np.uint32(16 + s)
    return out


def _structure(m):
    """Index structure of position pairs and triples for ``m`` fingers."""
    pairs = list(combinations(range(m), 2))
    triples = list(combinations(range(m), 3))
    pidx = {pq: n for n, pq in enumerate(pairs)}
    return pairs, triples, pidx


_M55 = np.uint16(0x55)


def _combine(m, pair_codes, triple_codes, *, alive=None):
    """Verdict from the pair codes ``(P, K)`` uint16 and triple codes ``(T, K)`` uint32."""
    pairs, triples, pidx = _structure(m)
    k = pair_codes.shape[1] if pair_codes.ndim == 2 else 0
    if m < 2 or k == 0:
        return np.zeros(k, dtype=bool)
    masks = [pair_codes[n] & np.uint16(0xFF) for n in range(len(pairs))]
    for n, (p, q, r) in enumerate(triples):
        c = triple_codes[n]
        masks[pidx[(p, q)]] |= (c & np.uint32(0xFF)).astype(np.uint16)
        masks[pidx[(p, r)]] |= ((c >> np.uint32(8)) & np.uint32(0xFF)).astype(np.uint16)
        masks[pidx[(q, r)]] |= ((c >> np.uint32(16)) & np.uint32(0xFF)).astype(np.uint16)
    selfm = [np.zeros(k, dtype=np.uint16) for _ in range(m)]
    for n, (p, q) in enumerate(pairs):
        c = pair_codes[n]
        selfm[p] |= (c >> np.uint16(8)) & np.uint16(3)
        selfm[q] |= (c >> np.uint16(10)) & np.uint16(3)
    bad = np.zeros(k, dtype=np.uint16)
    anyb = np.zeros(k, dtype=np.uint16)
    for mk in masks:
        bad |= (mk ^ (mk >> np.uint16(1))) & _M55
        anyb |= mk
    for s in selfm:
        bad |= (s ^ (s >> np.uint16(1))) & np.uint16(1)
        anyb |= s
    return (bad == 0) & (anyb != 0)


def _decide_chunk(w, m):
    """Exact verdicts of one chunk; ``w[p] = (w1, w2, M)`` component arrays of shape (K,)."""
    pairs, triples, pidx = _structure(m)
    k = np.shape(w[0][2])[0]
    if m < 2:
        return np.zeros(k, dtype=bool)
    pc = np.empty((len(pairs), k), dtype=np.uint16)
    us, ts = [], []
    for n, (p, q) in enumerate(pairs):
        pc[n], u, t = _pair_part(w[p], w[q])
        us.append(u)
        ts.append(t)
    tc = np.empty((len(triples), k), dtype=np.uint32)
    for n, (p, q, r) in enumerate(triples):
        nn = pidx[(p, q)]
        tc[n] = _triple_part(us[nn], ts[nn], w[r])
    return _combine(m, pc, tc)


# --------------------------------------------------------------------------------------------
# the paper's test, eq. (23)
# --------------------------------------------------------------------------------------------


def _both_signs_literal(vals):
    """Eq. (23-1)/(23-2) literally: ``|sum x| < sum |x|`` over the edge components."""
    s = vals[0].copy()
    a = np.abs(vals[0])
    for v in vals[1:]:
        s += v
        a += np.abs(v)
    return np.abs(s) < a


def _paper_chunk(w, m):
    """Eq. (23) of the paper on one chunk (see :func:`force_closure`)."""
    k = np.shape(w[0][2])[0]
    fx = [w[p][e][0] for p in range(m) for e in range(2)]
    fy = [w[p][e][1] for p in range(m) for e in range(2)]
    ok = _both_signs_literal(fx) & _both_signs_literal(fy)
    for p, q in combinations(range(m), 2):
        _, u, tij = _pair_part(w[p], w[q])
        wi = (w[p][0], w[p][1])
        wj = (w[q][0], w[q][1])
        for ia in range(2):
            for jb in range(2):
                uu = u[ia][jb]
                # B_k exists when the two edge lines are not parallel: f_ia x f_jb != 0
                fa, fb = wi[ia], wj[jb]
                mag = np.abs(fa[0] * fb[1]) + np.abs(fa[1] * fb[0])
                has_b = np.abs(uu[2]) > DET_RTOL * mag
                pos = np.zeros(k, dtype=bool)
                neg = np.zeros(k, dtype=bool)
                for r in range(m):
                    for e in range(2):
                        if (r, e) in ((p, ia), (q, jb)):
                            continue
                        d = _dot(uu, w[r][e])
                        t = tij * w[r][2]
                        # torque of edge (r, e) about B_k has the sign of d / (f_ia x f_jb)
                        pos |= d > t
                        neg |= d < -t
                ok &= ~has_b | (pos & neg)
    return ok


# --------------------------------------------------------------------------------------------
# the LP method (slow reference)
# --------------------------------------------------------------------------------------------


def _lp_one(wr):
    """Strict positive span of the rows of ``wr (n, 3)`` by a HiGHS linear program."""
    from scipy.optimize import linprog

    n = wr.shape[0]
    norms = np.linalg.norm(wr, axis=1)
    wr = wr / norms[:, None]
    if n < 4 or np.linalg.matrix_rank(wr, tol=1e-9) < 3:
        return False
    # maximise t subject to sum l_k w_k = 0, sum l_k = 1, l_k >= t, t <= 1
    c = np.zeros(n + 1)
    c[-1] = -1.0
    a_eq = np.zeros((4, n + 1))
    a_eq[:3, :n] = wr.T
    a_eq[3, :n] = 1.0
    b_eq = np.array([0.0, 0.0, 0.0, 1.0])
    a_ub = np.hstack([-np.eye(n), np.ones((n, 1))])
    b_ub = np.zeros(n)
    res = linprog(
        c,
        A_ub=a_ub,
        b_ub=b_ub,
        A_eq=a_eq,
        b_eq=b_eq,
        bounds=[(0, None)] * n + [(None, 1.0)],
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    return bool(res.status == 0 and -res.fun > 1e-7 / n)


# --------------------------------------------------------------------------------------------
# chunked driver for batch functions
# --------------------------------------------------------------------------------------------


def _flat(points, normals, mu, center, torque_scale):
    p, n = _as_contacts(points, normals)
    batch = p.shape[:-2]
    m = p.shape[-2]
    mu_b = _as_mu(mu, batch)
    c = _as_center(center)
    rho = _as_scale(torque_scale)
    k = int(np.prod(batch, dtype=np.int64))
    return p.reshape(k, m, 2), n.reshape(k, m, 2), mu_b.reshape(k), c, rho, batch, m


def _chunk_wrenches(p, n, mu, c, rho):
    """Component arrays ``w[p] = (w1, w2, M)`` of shape (K,) for a chunk ``(K, m, 2)``."""
    pt = np.ascontiguousarray(p.transpose(1, 2, 0))
    nt = np.ascontiguousarray(n.transpose(1, 2, 0))
    return [
        _contact_wrenches(pt[q, 0], pt[q, 1], nt[q, 0], nt[q, 1], mu, c[0], c[1], rho)
        for q in range(p.shape[1])
    ]


def force_closure(
    points,
    normals,
    mu,
    *,
    method: Method = "exact",
    center=(0.0, 0.0),
    torque_scale=1.0,
    chunk: int = CHUNK,
):
    """Decide force closure of a batch of planar grasps.

    Parameters
    ----------
    points : (..., m, 2) float
        Contact points, any batch shape, ``m >= 1``.
    normals : (..., m, 2) float
        Inward contact normals (the direction a finger pushes), any positive length.
    mu : float or (...) float
        Coulomb friction coefficient(s), ``>= 0``, broadcastable to the batch shape.
    method : {"exact", "paper", "lp"}
        ``"exact"``: the corrected central-axis test (exact on every input, see Notes).
        ``"paper"``: eq. (23) of Bounab et al. as printed, torques tested about the
        ``4 C(m, 2)`` intersections of edge lines of two different contacts (eq. 22); it
        accepts grasps that are not force-closure. ``"lp"``: a scipy HiGHS linear program per
        candidate (slow; a reference).
    center : (2,) float
        Reference point of the torques (does not change the verdict).
    torque_scale : float
        Torque scale ``rho > 0`` (does not change the verdict).
    chunk : int
        Candidates evaluated at once; memory is bounded by it whatever the batch size.

    Returns
    -------
    (...) bool
        True where the grasp is (strictly) force-closure. Degenerate grasps (``m = 1``,
        coincident or collinear contacts, ``mu = 0``, marginal grasps) get a verdict, never
        an exception.

    Raises
    ------
    InputError
        On malformed, non-finite or negative arguments (the message names the argument).

    Notes
    -----
    The exact test: the ``2 m`` primitive wrenches positively span R^3 iff one determinant
    ``det(w_a, w_b, w_c)`` is non-zero and, for every pair ``(a, b)``, the determinants
    against the other wrenches are all zero or take both strict signs. For edges of two
    different contacts this is the torque test about the intersection of their edge lines
    (``det(w_a, w_b, w_c) = (f_a x f_b) ((p_c - B) x f_c)``); for the two edges of one contact
    it is the torque test about the contact point, which eq. (22) leaves out. Eq. (23-1) and
    (23-2) are evaluated literally on the edges ``n +- mu t`` (positive multiples of the
    paper's unit edges, so the inequalities are equivalent); (23-3) is the strict two-sign
    test of the torques about each ``B_k``, decided with the same determinant signs.

    References
    ----------
    B. Bounab, D. Sidobre, A. Zaatri, "On computing multi-finger force-closure grasps of 2D
    objects", eq. (22)-(23).

    Examples
    --------
    >>> force_closure([[1, 0], [-1, 0]], [[-1, 0], [1, 0]], 0.5)
    array(True)
    >>> force_closure([[1, 0], [-1, 0]], [[-1, 0], [1, 0]], 0.0)
    array(False)
    """
    if method not in ("exact", "paper", "lp"):
        raise InputError(f"method: expected 'exact', 'paper' or 'lp', got {method!r}")
    chunk = _as_chunk(chunk)
    p, n, mu_f, c, rho, batch, m = _flat(points, normals, mu, center, torque_scale)
    k = p.shape[0]
    out = np.zeros(k, dtype=bool)
    for s in range(0, k, chunk):
        e = min(k, s + chunk)
        if method == "lp":
            for q in range(s, e):
                out[q] = _lp_one(_wrench_matrix(p[q], n[q], mu_f[q], c, rho))
            continue
        w = _chunk_wrenches(p[s:e], n[s:e], mu_f[s:e], c, rho)
        out[s:e] = _decide_chunk(w, m) if method == "exact" else _paper_chunk(w, m)
    return out.reshape(batch)


def _as_chunk(chunk):
    if not isinstance(chunk, int | np.integer) or chunk < 1:
        raise InputError(f"chunk: expected a positive integer, got {chunk!r}")
    return int(chunk)


def _wrench_matrix(p, n, mu, c, rho):
    """Primitive wrenches ``(2 m, 3)`` of one grasp ``p, n (m, 2)``."""
    w1, w2, _ = _contact_wrenches(p[:, 0], p[:, 1], n[:, 0], n[:, 1], mu, c[0], c[1], rho)
    return np.stack([np.stack(w1, -1), np.stack(w2, -1)], 1).reshape(-1, 3)


# --------------------------------------------------------------------------------------------
# epsilon (Ferrari-Canny)
# --------------------------------------------------------------------------------------------


def _unit_chunk_wrenches(p, n, mu, c, rho):
    ln = np.hypot(n[..., 0], n[..., 1])
    return _chunk_wrenches(p, n / ln[..., None], mu, c, rho)


def _eps_l1_chunk(w, m):
    """Ferrari-Canny L1 value ``min_facets dist(0, facet)`` for one chunk (FC not checked).

    Every plane through three primitive wrenches is a candidate; a plane is a facet when no
    wrench lies beyond it (within a tolerance relative to the magnitudes), and epsilon is the
    least distance from the origin to a facet plane.
    """
    ws = [w[p][e] for p in range(m) for e in range(2)]
    mags = [w[p][2] for p in range(m) for e in range(2)]
    k = np.shape(ws[0][0])[0]
    best = np.full(k, np.inf)
    n = len(ws)
    for a, b, cc in combinations(range(n), 3):
        wa, wb, wc = ws[a], ws[b], ws[cc]
        e1 = (wb[0] - wa[0], wb[1] - wa[1], wb[2] - wa[2])
        e2 = (wc[0] - wa[0], wc[1] - wa[1], wc[2] - wa[2])
        u = _cross(e1, e2)
        d = _dot(u, wa)
        sg = np.where(d < 0, -1.0, 1.0)
        d = d * sg
        nu = np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
        mg = np.maximum(np.maximum(mags[a], mags[b]), mags[cc])
        facet = nu > 0
        for x in range(n):
            if x in (a, b, cc):
                continue
            tol = DET_RTOL * nu * np.maximum(mg, mags[x])
            facet &= _dot(u, ws[x]) * sg <= d + tol
        val = np.where(facet, d / np.where(nu > 0, nu, 1.0), np.inf)
        np.minimum(best, val, out=best)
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


def _select(x, sel):
    """Restrict one contact's component arrays ``(w1, w2, M)`` to the candidates ``sel``."""
    return (tuple(c[sel] for c in x[0]), tuple(c[sel] for c in x[1]), x[2][sel])


def _epsilon_chunk(w, m, norm, fc):
    """Margins of one chunk: ``w`` unit-normal wrenches, ``fc`` the exact verdicts."""
    out = np.zeros(fc.shape[0])
    if not fc.any():
        return out
    if fc.all():
        ws = w
    else:
        ws = [_select(x, fc) for x in w]
    val = _eps_l1_chunk(ws, m) if norm == "l1" else _eps_linf_chunk(ws, m)
    out[fc] = np.where(np.isfinite(val), val, 0.0)
    return out


def epsilon(
    points,
    normals,
    mu,
    *,
    center=(0.0, 0.0),
    torque_scale=1.0,
    norm: Norm = "l1",
    chunk: int = CHUNK,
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

    Returns
    -------
    (...) float
        The margin; 0 exactly where :func:`force_closure` (on the same, unnormalised
        contacts) says False.

    Notes
    -----
    Edges ``n +- mu t`` have a unit normal component. Scaling the points by ``s`` about
    ``center`` together with ``torque_scale`` leaves epsilon unchanged; scaling the points
    alone by ``s`` changes the torques by ``s``. For ``"l1"`` every plane through three
    primitive wrenches with no wrench beyond it is a facet; for ``"linf"`` the facet normals of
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
    p, n, mu_f, c, rho, batch, m = _flat(points, normals, mu, center, torque_scale)
    k = p.shape[0]
    out = np.zeros(k)
    for s in range(0, k, chunk):
        e = min(k, s + chunk)
        fc = _decide_chunk(_chunk_wrenches(p[s:e], n[s:e], mu_f[s:e], c, rho), m)
        w = _unit_chunk_wrenches(p[s:e], n[s:e], mu_f[s:e], c, rho)
        out[s:e] = _epsilon_chunk(w, m, norm, fc)
    return out.reshape(batch)


# --------------------------------------------------------------------------------------------
# the indexed kernel for a grasp search over one shared contact set
# --------------------------------------------------------------------------------------------

#: Largest contact count for which the triple table (N^3 uint32) is built on demand.
TRIPLE_TABLE_MAX_N = 160


@dataclass(frozen=True, eq=False)
class ContactTable:
    """Precomputed one-contact and pair-of-contacts data for a shared contact set.

    Built by :func:`prepare`; read by :func:`force_closure_indices` and
    :func:`epsilon_indices`. Arrays are read-only.

    Attributes
    ----------
    points, normals : (N, 2) float
        The contacts (normals as given, not normalised).
    mu : float
        Friction coefficient.
    center : (2,) float
        Reference point of the torques.
    torque_scale : float
        Torque scale.
    wrench : (7, N) float
        Primitive wrench components ``f1x, f1y, t1, f2x, f2y, t2, M`` (normals as given).
    unit_wrench : (7, N) float
        The same with unit normals (for the margins).
    pair_code : (N * N,) uint16
        Determinant signs of each ordered contact pair (see ``_pair_part``).
    pair_u : (12, N * N) float
        Cross products ``w_ia x w_jb`` of each ordered contact pair.
    pair_tol : (N * N,) float
        Tolerance factor of each pair.
    """

    points: np.ndarray
    normals: np.ndarray
    mu: float
    center: np.ndarray
    torque_scale: float
    wrench: np.ndarray
    unit_wrench: np.ndarray
    pair_code: np.ndarray
    pair_u: np.ndarray
    pair_tol: np.ndarray
    _cache: dict

    @property
    def size(self) -> int:
        """Number of contacts ``N``."""
        return self.points.shape[0]


def _rows_to_w(a):
    """``(7, ...)`` component rows to the ``(w1, w2, M)`` tuple used by the decision."""
    return ((a[0], a[1], a[2]), (a[3], a[4], a[5]), a[6])


def _readonly(a):
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def prepare(points, normals, mu, *, center=(0.0, 0.0), torque_scale=1.0) -> ContactTable:
    """Precompute the per-contact and per-pair data of a shared contact set.

    Parameters
    ----------
    points : (N, 2) float
        Contact points.
    normals : (N, 2) float
        Inward normals, any positive length.
    mu : float
        Friction coefficient, ``>= 0``.
    center : (2,) float
        Reference point of the torques.
    torque_scale : float
        Torque scale ``rho > 0``.

    Returns
    -------
    ContactTable
        O(N^2) memory: 2 + 8 + 96 bytes per ordered pair of contacts.

    Examples
    --------
    >>> t = prepare([[1, 0], [-1, 0], [0, 1]], [[-1, 0], [1, 0], [0, -1]], 0.5)
    >>> force_closure_indices(t, [[0, 1], [0, 2]])
    array([ True, False])
    """
    p, n = _as_contacts(points, normals)
    if p.ndim != 2:
        raise InputError(f"points: expected shape (N, 2), got {p.shape}")
    mu_f = float(_as_mu(mu, ()))
    c = _as_center(center)
    rho = _as_scale(torque_scale)
    w1, w2, mg = _contact_wrenches(p[:, 0], p[:, 1], n[:, 0], n[:, 1], mu_f, c[0], c[1], rho)
    wrench = np.stack([*w1, *w2, mg])
    nu = n / np.hypot(n[:, 0], n[:, 1])[:, None]
    u1, u2, ug = _contact_wrenches(p[:, 0], p[:, 1], nu[:, 0], nu[:, 1], mu_f, c[0], c[1], rho)
    unit = np.stack([*u1, *u2, ug])
    wi = _rows_to_w(wrench[:, :, None])
    wj = _rows_to_w(wrench[:, None, :])
    code, u, tij = _pair_part(wi, wj)
    big = len(p) * len(p)
    pair_u = np.empty((12, big))
    for a in range(2):
        for b in range(2):
            for x in range(3):
                pair_u[3 * (2 * a + b) + x] = np.broadcast_to(u[a][b][x], code.shape).ravel()
    return ContactTable(
        points=_readonly(p),
        normals=_readonly(n),
        mu=mu_f,
        center=_readonly(c),
        torque_scale=rho,
        wrench=_readonly(wrench),
        unit_wrench=_readonly(unit),
        pair_code=_readonly(code.ravel()),
        pair_u=_readonly(pair_u),
        pair_tol=_readonly(np.broadcast_to(tij, code.shape).ravel()),
        _cache={},
    )


def _u_from_rows(r):
    return [[(r[0], r[1], r[2]), (r[3], r[4], r[5])], [(r[6], r[7], r[8]), (r[9], r[10], r[11])]]


def _triple_table(table):
    """Dense ``(N^3,)`` uint32 triple codes (built once, on demand, for small N)."""
    got = table._cache.get("triple")
    if got is None:
        nn = table.size
        got = np.empty(nn * nn * nn, dtype=np.uint32)
        wk = _rows_to_w(table.wrench[:, None, :])
        for i in range(nn):
            rows = table.pair_u[:, i * nn : (i + 1) * nn, None]
            t = table.pair_tol[i * nn : (i + 1) * nn, None]
            got[i * nn * nn : (i + 1) * nn * nn] = _triple_part(_u_from_rows(rows), t, wk).ravel()
        got.setflags(write=False)
        table._cache["triple"] = got
    return got


def _as_indices(table, indices):
    try:
        idx = np.asarray(indices)
    except (TypeError, ValueError):
        raise InputError("indices: cannot be read as an integer array") from None
    if idx.ndim != 2 or (idx.size and not np.issubdtype(idx.dtype, np.integer)):
        raise InputError(f"indices: expected an integer array of shape (K, m), got {idx.shape}")
    if idx.size and (idx.min() < 0 or idx.max() >= table.size):
        raise InputError(f"indices: values must lie in [0, {table.size}), the contact count")
    return np.sort(idx.astype(np.int64), axis=1)


def _indexed_verdicts(table, idx, use_triples):
    k, m = idx.shape
    nn = table.size
    pairs, triples, pidx = _structure(m)
    if m < 2:
        return np.zeros(k, dtype=bool)
    pc = np.empty((len(pairs), k), dtype=np.uint16)
    lin = {}
    for n_, (p, q) in enumerate(pairs):
        lin[(p, q)] = idx[:, p] * nn + idx[:, q]
        pc[n_] = table.pair_code[lin[(p, q)]]
    tc = np.empty((len(triples), k), dtype=np.uint32)
    if use_triples:
        tt = _triple_table(table)
        for n_, (p, q, r) in enumerate(triples):
            tc[n_] = tt[lin[(p, q)] * nn + idx[:, r]]
    else:
        for n_, (p, q, r) in enumerate(triples):
            rows = np.take(table.pair_u, lin[(p, q)], axis=1)
            t = table.pair_tol[lin[(p, q)]]
            wk = _rows_to_w(np.take(table.wrench, idx[:, r], axis=1))
            tc[n_] = _triple_part(_u_from_rows(rows), t, wk)
    return _combine(m, pc, tc)


def force_closure_indices(table: ContactTable, indices, *, chunk: int = CHUNK):
    """Exact force closure of contact subsets of a shared contact set.

    Parameters
    ----------
    table : ContactTable
        From :func:`prepare`.
    indices : (K, m) int
        Contact indices of each candidate (sorted within each row before use).
    chunk : int
        Candidates evaluated at once (memory bound).

    Returns
    -------
    (K,) bool
        Bit-identical to ``force_closure(points[s], normals[s], mu, center=...,
        torque_scale=...)`` with ``s`` the row-sorted indices.
    """
    chunk = _as_chunk(chunk)
    idx = _as_indices(table, indices)
    k, m = idx.shape
    use_triples = m >= 4 and table.size <= TRIPLE_TABLE_MAX_N
    out = np.zeros(k, dtype=bool)
    for s in range(0, k, chunk):
        out[s : s + chunk] = _indexed_verdicts(table, idx[s : s + chunk], use_triples)
    return out


def epsilon_indices(
    table: ContactTable, indices, *, norm: Norm = "l1", verdicts=None, chunk: int = CHUNK
):
    """Ferrari-Canny margins of contact subsets of a shared contact set.

    Parameters
    ----------
    table : ContactTable
        From :func:`prepare`.
    indices : (K, m) int
        Contact indices of each candidate (sorted within each row before use).
    norm : {"l1", "linf"}
        As in :func:`epsilon`.
    verdicts : (K,) bool, optional
        The result of :func:`force_closure_indices` on the same indices, to skip recomputing it.
    chunk : int
        Candidates evaluated at once.

    Returns
    -------
    (K,) float
        Bit-identical to :func:`epsilon` on the same (row-sorted) contacts.
    """
    if norm not in ("l1", "linf"):
        raise InputError(f"norm: expected 'l1' or 'linf', got {norm!r}")
    chunk = _as_chunk(chunk)
    idx = _as_indices(table, indices)
    k, m = idx.shape
    if verdicts is None:
        fc_all = force_closure_indices(table, idx, chunk=chunk)
    else:
        fc_all = np.asarray(verdicts, dtype=bool)
        if fc_all.shape != (k,):
            raise InputError(f"verdicts: expected shape ({k},), got {fc_all.shape}")
    out = np.zeros(k)
    sel = np.flatnonzero(fc_all)
    for s in range(0, sel.size, chunk):
        rows = sel[s : s + chunk]
        sub = idx[rows]
        w = [_rows_to_w(np.take(table.unit_wrench, sub[:, q], axis=1)) for q in range(m)]
        out[rows] = _epsilon_chunk(w, m, norm, np.ones(rows.size, dtype=bool))
    return out


# --------------------------------------------------------------------------------------------
# min_friction: the critical friction coefficient, from the roots of the determinants in mu
# --------------------------------------------------------------------------------------------


def _det3(a, b, c):
    """Compute the determinants of stacked 3-vectors ``(..., 3)``."""
    return (
        a[..., 0] * (b[..., 1] * c[..., 2] - b[..., 2] * c[..., 1])
        - a[..., 1] * (b[..., 0] * c[..., 2] - b[..., 2] * c[..., 0])
        + a[..., 2] * (b[..., 0] * c[..., 1] - b[..., 1] * c[..., 0])
    )


def _poly_roots(coef):
    """Positive real roots of ``c0 + c1 x + c2 x^2 + c3 x^3`` (rows of ``coef (R, 4)``).

    Returns a list (one array per row) of roots; leading coefficients below ``1e-12`` of the
    largest are treated as zero (they are exact zeros on integer inputs).
    """
    scale = np.abs(coef).max(1)
    out = [np.empty(0)] * coef.shape[0]
    live = scale > 0
    c = np.where(live[:, None], coef / np.where(live, scale, 1.0)[:, None], 0.0)
    small = np.abs(c) <= 1e-12
    deg = np.where(~small[:, 3], 3, np.where(~small[:, 2], 2, np.where(~small[:, 1], 1, 0)))
    deg[~live] = 0
    for d in (1, 2, 3):
        rows = np.flatnonzero(deg == d)
        if rows.size == 0:
            continue
        cc = c[rows, : d + 1]
        comp = np.zeros((rows.size, d, d))
        comp[:, 0, :] = -cc[:, d - 1 :: -1] / cc[:, d : d + 1]
        if d > 1:
            comp[:, np.arange(1, d), np.arange(d - 1)] = 1.0
        ev = np.linalg.eigvals(comp)
        for n_, r in enumerate(rows):
            z = ev[n_]
            z = z.real[np.abs(z.imag) <= 1e-7 * (1 + np.abs(z.real))]
            z = z[z > 0]
            for _ in range(3):  # Newton polish on the original polynomial
                pv = np.polyval(cc[n_, ::-1], z)
                dv = np.polyval(np.polyder(cc[n_, ::-1]), z)
                ok = dv != 0
                z = np.where(ok, z - pv / np.where(ok, dv, 1.0), z)
            out[r] = z[z > 0]
    return out


def min_friction(points, normals):
    """Smallest friction coefficient at which each grasp is force-closure.

    Parameters
    ----------
    points : (..., m, 2) float
        Contact points.
    normals : (..., m, 2) float
        Inward normals, any positive length.

    Returns
    -------
    (...) float
        ``inf{mu >= 0 : force_closure(points, normals, mu)}``: 0 for frictionless form closure
        (and for grasps that are force-closure for every ``mu > 0``), ``inf`` when no friction
        suffices.

    Notes
    -----
    Force closure is monotone in ``mu`` (the cones only grow) and its exact verdict depends
    only on the signs of the determinants ``det(w_a, w_b, w_c)``, each a polynomial of degree
    at most 3 in ``mu`` (the wrench of edge ``n +- mu t`` is affine in ``mu``). The critical
    values are the positive real roots of those polynomials (companion-matrix eigenvalues,
    Newton-polished); the verdict is evaluated with the exact test between consecutive roots
    and the infimum is the left end of the first force-closure interval. On float inputs the
    exact test resolves friction angles down to about ``1e-7`` (effects of order ``mu^2`` fall
    below the determinant tolerance), so a grasp that is force-closure for every ``mu > 0`` may
    return a value within rounding of 0 rather than 0.

    Examples
    --------
    >>> float(min_friction([[1, 0], [0, 1]], [[-1, 0], [0, -1]]))
    1.0
    """
    p, n = _as_contacts(points, normals)
    batch = p.shape[:-2]
    m = p.shape[-2]
    k = int(np.prod(batch, dtype=np.int64))
    p = p.reshape(k, m, 2)
    n = n.reshape(k, m, 2)
    out = np.full(k, np.inf)
    if m < 2 or k == 0:
        return out.reshape(batch)
    p = p - p.mean(axis=1, keepdims=True)
    t = np.stack([-n[..., 1], n[..., 0]], -1)
    a_w = np.concatenate([n, (p[..., 0] * n[..., 1] - p[..., 1] * n[..., 0])[..., None]], -1)
    b_w = np.concatenate([t, (p[..., 0] * t[..., 1] - p[..., 1] * t[..., 0])[..., None]], -1)
    a_w = np.repeat(a_w, 2, axis=1)  # (k, 2m, 3), edge order (i, +), (i, -)
    b_w = np.repeat(b_w, 2, axis=1) * np.tile([1.0, -1.0], m)[None, :, None]
    trip = np.array(list(combinations(range(2 * m), 3)))
    x, y, z = a_w[:, trip[:, 0]], a_w[:, trip[:, 1]], a_w[:, trip[:, 2]]
    bx, by, bz = b_w[:, trip[:, 0]], b_w[:, trip[:, 1]], b_w[:, trip[:, 2]]
    coef = np.stack(
        [
            _det3(x, y, z),
            _det3(bx, y, z) + _det3(x, by, z) + _det3(x, y, bz),
            _det3(bx, by, z) + _det3(bx, y, bz) + _det3(x, by, bz),
            _det3(bx, by, bz),
        ],
        -1,
    )  # (k, T, 4)
    roots = _poly_roots(coef.reshape(-1, 4))
    at0 = force_closure(p, n, 0.0)
    out[at0] = 0.0
    for q in np.flatnonzero(~at0):
        r = np.unique(np.concatenate(roots[q * len(trip) : (q + 1) * len(trip)] + [[0.0]]))
        tests = np.concatenate([(r[:-1] + r[1:]) / 2, [2 * r[-1] + 1]])
        shape = (tests.size, m, 2)
        fc = force_closure(np.broadcast_to(p[q], shape), np.broadcast_to(n[q], shape), tests)
        hit = np.flatnonzero(fc)
        if hit.size:
            out[q] = r[hit[0]]
    return out.reshape(batch)


# --------------------------------------------------------------------------------------------
# resists: Proposition 1 (equilibrium against a given external wrench)
# --------------------------------------------------------------------------------------------


def _in_cone(w, v):
    """Is ``v (3,)`` in the closed convex cone of the rows of ``w (n, 3)``? Exact up to tol."""
    mags = np.abs(w).max(1)
    vm = max(np.abs(v).max(), np.finfo(float).tiny)
    n = w.shape[0]
    if not np.any(v):
        return True
    best = None
    rank3 = False
    facets = []
    for a, b in combinations(range(n), 2):
        u = np.cross(w[a], w[b])
        tol_u = DET_RTOL * mags[a] * mags[b]
        if np.abs(u).max() <= tol_u:
            continue
        if best is None or np.abs(u).max() / (mags[a] * mags[b]) > best[0]:
            best = (np.abs(u).max() / (mags[a] * mags[b]), u, tol_u)
        d = w @ u
        tol = tol_u * mags
        pos, neg = np.any(d > tol), np.any(d < -tol)
        rank3 |= pos or neg
        facets.append((u, tol_u, pos, neg))
    if rank3:
        for u, tol_u, pos, neg in facets:
            if pos and neg:
                continue
            s = -1.0 if neg else 1.0
            if not (pos or neg):
                continue
            if s * float(u @ v) < -tol_u * vm:
                return False
        return True
    if best is not None:  # rank 2: a planar cone in the plane with normal u
        _, u, tol_u = best
        if abs(float(u @ v)) > tol_u * vm:
            return False
        um = np.abs(u).max()
        for c in range(n):
            g = np.cross(u, w[c])
            d = w @ g
            tol = DET_RTOL * um * mags[c] * mags
            pos, neg = np.any(d > tol), np.any(d < -tol)
            if pos and neg:
                continue
            tv = DET_RTOL * um * mags[c] * vm
            gv = float(g @ v)
            if (not neg and gv < -tv) or (not pos and gv > tv):
                return False
        return True
    # rank 1: every wrench is a multiple of w[0]
    if np.abs(np.cross(w[0], v)).max() > DET_RTOL * mags[0] * vm:
        return False
    d = w @ w[0]
    return bool(np.any(d < 0) or float(v @ w[0]) >= 0)


def resists(points, normals, mu, wrench, *, center=(0.0, 0.0), torque_scale=1.0):
    """Decide whether cone forces can balance an external wrench (Proposition 1).

    Parameters
    ----------
    points : (..., m, 2) float
        Contact points.
    normals : (..., m, 2) float
        Inward normals, any positive length.
    mu : float or (...) float
        Friction coefficient(s).
    wrench : (3,) or (..., 3) float
        External wrench ``(F_x, F_y, tau)`` applied to the object, torque about ``center``
        divided by ``torque_scale`` (for example gravity at the centroid); broadcast against
        the batch shape.
    center : (2,) float
        Reference point of the torques.
    torque_scale : float
        Torque scale.

    Returns
    -------
    (...) bool
        True where non-negative edge forces ``a_ij`` exist with
        ``sum a_ij w_ij = -wrench`` (equilibrium, eq. 12), decided exactly from determinant
        signs (Farkas: ``-wrench`` is in the cone iff no facet normal of the cone separates
        it). A force-closure grasp resists every wrench.

    Examples
    --------
    >>> resists([[1, 0], [-1, 0]], [[-1, 0], [1, 0]], 0.0, [0, -1, 0])
    array(False)
    """
    p, n = _as_contacts(points, normals)
    batch = p.shape[:-2]
    m = p.shape[-2]
    mu_b = _as_mu(mu, batch)
    c = _as_center(center)
    rho = _as_scale(torque_scale)
    try:
        wr = np.asarray(wrench, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"wrench: cannot be read as a float array ({exc})") from None
    if wr.ndim < 1 or wr.shape[-1] != 3 or not np.all(np.isfinite(wr)):
        raise InputError(f"wrench: expected finite values of shape (..., 3), got {wr.shape}")
    try:
        full = np.broadcast_shapes(batch, wr.shape[:-1])
    except ValueError:
        raise InputError(
            f"wrench: shape {wr.shape} does not broadcast to the batch shape {batch}"
        ) from None
    pb = np.broadcast_to(p, full + (m, 2)).reshape(-1, m, 2)
    nb = np.broadcast_to(n, full + (m, 2)).reshape(-1, m, 2)
    mb = np.broadcast_to(mu_b, full).reshape(-1)
    vb = np.broadcast_to(wr, full + (3,)).reshape(-1, 3)
    out = np.array(
        [_in_cone(_wrench_matrix(pb[q], nb[q], mb[q], c, rho), -vb[q]) for q in range(len(pb))],
        dtype=bool,
    )
    return out.reshape(full)
