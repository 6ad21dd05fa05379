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
contact points themselves.

Every verdict is the exact answer for the floating-point numbers given (points, normals, mu;
``center`` and ``torque_scale`` never matter), decided the way robust geometry libraries do it.
Each determinant is first evaluated in floating point, in a frame near the grasp, with a
rigorous forward error bound (:func:`_det_bits`: ``64 eps`` times the product of the three
wrenches' absolute-value polynomials bounds the rounding error of the whole chain from the
inputs); where the bound does not separate the value from zero the sign is unknown. A grasp
whose verdict the known signs settle needs nothing more (a pair of wrenches with both signs
known is satisfied whatever its unknown signs are; one with a single known sign and nothing
unknown fails the grasp); for the rest, the unknown signs are recomputed exactly in integer
arithmetic from the raw doubles (:mod:`planargrasp._exact`), in the frame of the origin. On
curved outlines the fallback almost never runs; on polygons it proves the exact zeros of
parallel edges and concurrent edge lines. :func:`exact_sign_count` counts it.

The decision is split into parts that depend on one contact, on a pair of contacts and on a
triple of contacts, so that a grasp search over one shared contact set (:func:`prepare`,
:func:`force_closure_indices`, :func:`epsilon_indices`) computes each part once; the batch
functions evaluate the same parts per candidate. The verdicts are the same because they are
exact; the margins are bit-identical because they use the same arithmetic.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cache, wraps
from itertools import combinations
from typing import Literal

import numpy as np

from planargrasp._exact import IntWrenches
from planargrasp.errors import InputError

__all__ = [
    "ContactTable",
    "epsilon",
    "exact_sign_count",
    "epsilon_indices",
    "force_closure",
    "force_closure_indices",
    "friction_probability",
    "min_friction",
    "normal_tolerance",
    "prepare",
    "resists",
]

#: Error bound of a floating-point determinant, relative to the product of the three wrenches'
#: magnitudes ``M`` (see :func:`_contact_wrenches`). Proof sketch: every operation rounds with
#: relative error at most ``u = eps / 2``; the determinant ``(w_a x w_b) . w_c`` of wrenches
#: computed from the inputs passes through at most 15 roundings on any path (2 for a force
#: component, 6 for a torque, 4 more for a cross product, 3 for the dot product), so its error
#: is at most ``gamma_15 = 15 u / (1 - 15 u)`` times the absolute-value polynomial, which is at
#: most ``6 Ma Mb Mc``: ``90 u (1 + 1e-14)`` in all, below ``64 eps = 128 u`` with room for the
#: rounding of the bound itself. Inputs in the safe range (``_SAFE_LO``) never underflow or
#: overflow on the way.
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


def _contact_wrenches(px, py, nx, ny, mu, cx, cy, rho, lever=None):
    """Primitive wrenches of contacts given as component arrays (any common shape).

    Returns ``((w1x, w1y, w1t), (w2x, w2y, w2t), M)`` where ``M`` bounds the absolute-value
    polynomial of every component (``|n_x| + mu |n_y|``, ``|n_y| + mu |n_x|`` and
    ``(|r_x| (|n_y| + mu |n_x|) + |r_y| (|n_x| + mu |n_y|)) / rho``), the magnitude of the
    determinant error bound (see :func:`_det_bits`). ``M`` is ``inf`` for a contact outside
    the filter's safe range (``_SAFE_LO``), so that its signs are always computed exactly.
    ``lever = (rx, ry, |rx|, |ry|)``: the lever arms ``p - c``, computed by the caller.
    """
    tx, ty = -ny, nx
    f1x, f1y = nx + mu * tx, ny + mu * ty
    f2x, f2y = nx - mu * tx, ny - mu * ty
    if lever is None:
        rx, ry = px - cx, py - cy
        arx = ary = None
    else:
        rx, ry, arx, ary = lever
    t1 = (rx * f1y - ry * f1x) / rho
    t2 = (rx * f2y - ry * f2x) / rho
    if not _FILTER[0]:  # the tolerance of versions up to 0.2 (kept for the benchmarks)
        mag = np.maximum.reduce(
            [np.abs(f1x), np.abs(f1y), np.abs(t1), np.abs(f2x), np.abs(f2y), np.abs(t2)]
        )
        return (f1x, f1y, t1), (f2x, f2y, t2), mag
    ax, ay = np.abs(nx), np.abs(ny)
    if arx is None:
        arx, ary = np.abs(rx), np.abs(ry)
    fxa, fya = ax + mu * ay, ay + mu * ax
    mag = np.maximum(np.maximum(fxa, fya), (arx * fya + ary * fxa) / rho)
    if not (_all_in_range(mag) and _all_in_range(rho)):
        mag = np.where(_in_range(mag) & _in_range(rho), mag, np.inf)
    return (f1x, f1y, t1), (f2x, f2y, t2), mag


#: The filter trusts a contact whose magnitude ``M`` (see :func:`_contact_wrenches`) and torque
#: scale lie in ``[2**-100, 2**100]``: every intermediate value of a determinant is then below
#: ``M**3 rho**2 <= 2**500`` (no overflow), and an underflow anywhere (an absolute error of at
#: most ``2**-1075`` per operation, carried through at most two more factors of size ``M`` or
#: ``1 / rho``) stays far below the bound's slack of ``38 u Ma Mb Mc >= 2**-350``. Other
#: contacts are decided exactly throughout.
_SAFE_LO, _SAFE_HI = 2.0**-100, 2.0**100

#: ``[True]``: the exact path (filter and fallback); ``[False]``: the tolerance of versions up
#: to 0.2, for the benchmarks' same-run baseline only (``_set_filter``).
_FILTER = [True]


#: Exact signs computed by the fallback since the module was imported (``exact_sign_count``).
_EXACT_COUNT = [0]


def _note_exact(ints):
    _EXACT_COUNT[0] += ints.count
    ints.count = 0


def exact_sign_count() -> int:
    """Return how many signs the exact fallback has computed since import (a diagnostic).

    Every determinant sign is first evaluated in floating point with a rigorous error bound;
    only signs the bound cannot separate from zero (exact zeros of marginal and symmetric
    configurations, near-degenerate ones, contacts outside the filter's safe range) are
    recomputed exactly. The benchmarks print this count.

    Examples
    --------
    >>> before = exact_sign_count()
    >>> _ = force_closure([[1, 0], [0, 1]], [[-1, 0], [0, -1]], 1.0)  # exactly marginal
    >>> exact_sign_count() > before
    True
    """
    return _EXACT_COUNT[0]


def _set_filter(enabled: bool) -> None:
    """Select the exact path (True, the default) or the old tolerance path (benchmarks)."""
    _FILTER[0] = bool(enabled)


def _quiet(fn):
    """Run a kernel with floating-point overflow ignored.

    A non-finite determinant or bound is never trusted: the filter leaves it unsure and the
    exact fallback decides it.
    """

    @wraps(fn)
    def run(*args, **kwargs):
        with np.errstate(over="ignore", invalid="ignore"):
            return fn(*args, **kwargs)

    return run


def _in_range(a):
    """Where the positive values ``a`` lie in the filter's safe range (False for nan)."""
    return (a >= _SAFE_LO) & (a <= _SAFE_HI)


def _all_in_range(a):
    """Return whether all the positive values ``a`` lie in the filter's safe range."""
    a = np.asarray(a)
    return a.size == 0 or bool(a.min() >= _SAFE_LO and a.max() <= _SAFE_HI)


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(u, w):
    return u[0] * w[0] + u[1] * w[1] + u[2] * w[2]


_U8 = np.uint8


def _bits(d, tol):
    """Sign of ``d`` as two bits: 1 if ``d > tol``, 2 if ``d < -tol``, 0 if ``|d| <= tol``."""
    return (d > tol).view(_U8) | ((d < -tol).view(_U8) << _U8(1))


def _det_bits(d, tol, ex, edges):
    """Sign bits (as :func:`_bits`) of a determinant, exact where the filter is not sure.

    ``d`` is the floating-point value of ``det(w_a, w_b, w_c)`` and ``tol`` its error bound;
    where ``|d| <= tol`` the sign is recomputed exactly. ``ex = (ints, ra, rb, rc[, keep])``:
    the :class:`~planargrasp._exact.IntWrenches` of the rows, the row of each wrench
    (arrays broadcastable to the shape of ``d``) and optionally a mask of the entries that
    are ever read (the others keep their filter bits); ``edges = (ea, eb, ec)``. Without
    ``ex`` the bits are the filter's (zero where unsure).
    """
    b = _bits(d, tol)
    if ex is None or not _FILTER[0]:
        return b
    unc = b == 0
    if len(ex) > 4:
        unc &= ex[4]
    if not unc.any():
        return b
    if b.shape != unc.shape:
        b = np.array(np.broadcast_to(b, unc.shape))
    at = np.nonzero(unc)
    rows = [(r if np.shape(r) == unc.shape else np.broadcast_to(r, unc.shape))[at] for r in ex[1:4]]
    sg = ex[0].det_sign(rows[0], edges[0], rows[1], edges[1], rows[2], edges[2])
    b[at] = (sg > 0).view(_U8) | ((sg < 0).view(_U8) << _U8(1))
    return b


def _swap(b):
    """Flip the sign encoded by :func:`_bits` (swap the two bits)."""
    return ((b & _U8(1)) << _U8(1)) | (b >> _U8(1))


# --------------------------------------------------------------------------------------------
# the shared decision: pair parts, triple parts, combination
# --------------------------------------------------------------------------------------------


def _code_masks():
    """Return the pair-code bits set by each strict sign of ``A_b`` and ``B_a``.

    ``A_b = det(i1, i2, j_b)`` and ``B_a = det(i_a, j1, j2)`` (see :func:`_pair_part`).

    Pair ``(i_a, j_b)`` (bits ``2 (2 a + b)``, low bit "positive") sees
    ``det(i_a, j_b, i_other) = -A_b`` for ``a = 0`` and ``+A_b`` for ``a = 1``, and
    ``det(i_a, j_b, j_other) = +B_a`` for ``b = 0`` and ``-B_a`` for ``b = 1``; the self pair
    of ``i`` (bits 8-9) sees every ``A_b``, that of ``j`` (bits 10-11) every ``B_a``.
    """
    pos, neg = [0, 0, 0, 0], [0, 0, 0, 0]
    for a in range(2):
        for b in range(2):
            s = 2 * (2 * a + b)
            # the sign of A_b as seen by pair (a, b)
            (pos if a == 1 else neg)[b] |= 1 << s
            (neg if a == 1 else pos)[b] |= 1 << (s + 1)
            # the sign of B_a as seen by pair (a, b)
            (pos if b == 0 else neg)[2 + a] |= 1 << s
            (neg if b == 0 else pos)[2 + a] |= 1 << (s + 1)
    for b in range(2):
        pos[b] |= 1 << 8
        neg[b] |= 1 << 9
        pos[2 + b] |= 1 << 10
        neg[2 + b] |= 1 << 11
    return tuple(np.uint16(v) for v in pos), tuple(np.uint16(v) for v in neg)


_CODE_POS, _CODE_NEG = _code_masks()


def _pair_part(wi, wj, ex=None, track=None, frictionless=None):
    """Compute the determinant signs that depend on the two contacts ``i < j`` only.

    ``wi = (wi1, wi2, Mi)`` as returned by :func:`_contact_wrenches`. Returns ``code``
    (uint16: bits 0-7 the four cross pairs ``(i_a, j_b)`` against the other edge of ``i`` and
    of ``j``, bits 8-9 the self pair of ``i`` against ``j``'s edges, bits 10-11 the self pair
    of ``j`` against ``i``'s edges), the four cross products ``u[a][b] = w_ia x w_jb`` and the
    error-bound factor ``64 eps Mi Mj``. ``ex = (ints, ri, rj)`` gives the exact fallback
    (the rows of ``i`` and ``j``, see :func:`_det_bits`). ``track=True`` returns a fourth
    value: ``None`` when every sign is known, else the code with both bits set for each
    unknown sign (the filter was not sure and ``ex`` is not given). ``frictionless``: a bool
    array (or scalar) true where ``mu = 0``; there the two edges of a contact are one and the
    same vector, so all four determinants are exactly zero and need no fallback.
    """
    wi1, wi2, mi = wi
    wj1, wj2, mj = wj
    tij = DET_RTOL * mi * mj
    ui = _cross(wi1, wi2)
    ti = tij * mi
    tj = tij * mj
    u = [[_cross(wi1, wj1), _cross(wi1, wj2)], [_cross(wi2, wj1), _cross(wi2, wj2)]]
    known = None if frictionless is None or not np.any(frictionless) else ~np.asarray(frictionless)
    if ex is not None:
        ints, ri, rj = ex[:3]
        keep = ex[3] if len(ex) > 3 else None
        if known is not None:
            keep = known if keep is None else keep & known
        rest = () if keep is None else (keep,)
        ea = (ints, ri, ri, rj, *rest)
        eb = (ints, ri, rj, rj, *rest)
    else:
        ea = eb = None
    dets = (
        (_dot(ui, wj1), ti, 0, ea, (0, 1, 0)),  # A_1 = det(i1, i2, j1)
        (_dot(ui, wj2), ti, 1, ea, (0, 1, 1)),  # A_2 = det(i1, i2, j2)
        (_dot(u[0][0], wj2), tj, 2, eb, (0, 0, 1)),  # B_1 = det(i1, j1, j2)
        (_dot(u[1][0], wj2), tj, 3, eb, (1, 0, 1)),  # B_2 = det(i2, j1, j2)
    )
    code = None
    bits = []
    for d, t, n, e, edges in dets:
        b = _det_bits(d, t, e, edges)
        c = (b & _U8(1)) * _CODE_POS[n] | (b >> _U8(1)) * _CODE_NEG[n]
        code = c if code is None else np.bitwise_or(code, c, out=code)
        bits.append(b)
    if not track:
        return code, u, tij
    unknown = None
    if any(_has_zero(b) for b in bits):
        unknown = np.zeros(code.shape, dtype=np.uint16)
        for n, b in enumerate(bits):
            unknown |= (b == 0).view(_U8) * (_CODE_POS[n] | _CODE_NEG[n])
        if known is not None:
            unknown *= known.astype(np.uint16)
            if not unknown.any():
                unknown = None
    return code, u, tij, unknown


def _has_zero(b):
    """Return whether the sign-bit array ``b`` (values 0, 1, 2) holds a zero (unknown sign)."""
    return b.size > 0 and int(b.min()) == 0


def _triple_part(u, tij, wk, ex=None, track=None):
    """Compute the determinant signs of three contacts ``i < j < k`` (three views, uint32).

    Bits 0-7: pairs ``(i_a, j_b)`` against ``k``'s edges; bits 8-15: pairs ``(i_a, k_c)``
    against ``j``'s edges; bits 16-23: pairs ``(j_b, k_c)`` against ``i``'s edges.
    ``ex = (ints, ri, rj, rk[, keep])`` gives the exact fallback (see :func:`_det_bits`);
    ``track`` as in :func:`_pair_part` (then returns ``(code, unknown code or None)``).
    """
    wk1, wk2, mk = wk
    t = tij * mk
    d = [
        [[_det_bits(_dot(u[ia][jb], w), t, ex, (ia, jb, kc)) for kc, w in enumerate((wk1, wk2))]
         for jb in range(2)]
        for ia in range(2)
    ]  # fmt: skip
    out = _triple_code(d)
    if not track:
        return out
    unknown = None
    if any(_has_zero(b) for row in d for col in row for b in col):
        z = [[[(b == 0).view(_U8) * _U8(3) for b in col] for col in row] for row in d]
        unknown = _triple_code(z)
    return out, unknown


def _triple_code(d):
    """Assemble the triple code from the bits ``d[ia][jb][kc]`` of ``det(i_ia, j_jb, k_kc)``."""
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


def _slot_masks(m, pair_codes, triple_codes):
    """Per position pair an 8-bit mask (uint16), per position a 2-bit self mask."""
    pairs, triples, pidx = _structure(m)
    k = pair_codes.shape[1]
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
    # a self mask is one slot (bits 0-1), like each of the four slots of a pair mask
    return masks + selfm


def _combine(m, pair_codes, triple_codes):
    """Verdict from the pair codes ``(P, K)`` uint16 and triple codes ``(T, K)`` uint32.

    Each slot (a pair of wrenches) collects the signs of its determinants against the other
    wrenches: force closure iff no slot is one-sided and some sign is non-zero.
    """
    k = pair_codes.shape[1] if pair_codes.ndim == 2 else 0
    if m < 2 or k == 0:
        return np.zeros(k, dtype=bool)
    bad = np.zeros(k, dtype=np.uint16)
    anyb = np.zeros(k, dtype=np.uint16)
    for mk in _slot_masks(m, pair_codes, triple_codes):
        bad |= (mk ^ (mk >> np.uint16(1))) & _M55
        anyb |= mk
    return (bad == 0) & (anyb != 0)


def _settled(m, codes, unknown):
    """Which verdicts the known signs settle whatever the unknown ones are.

    ``codes = (pair, triple)`` with unknown signs as zero bits, ``unknown`` the same layout
    with both bits set for each unknown sign. A slot with both signs known is good, one with
    exactly one known sign and no unknown is bad; the verdict is settled True when every
    slot is good or has no unknown and some known sign is non-zero, settled False when some
    slot is bad. Returns ``(true, false)`` bool arrays ``(K,)``.
    """
    k = codes[0].shape[1]
    bad = np.zeros(k, dtype=np.uint16)
    open_ = np.zeros(k, dtype=np.uint16)
    anyb = np.zeros(k, dtype=np.uint16)
    known = _slot_masks(m, *codes)
    unk = _slot_masks(m, *unknown)
    for mk, uk in zip(known, unk, strict=True):
        one = (mk ^ (mk >> np.uint16(1))) & _M55
        both = mk & (mk >> np.uint16(1)) & _M55
        has_u = uk & _M55
        bad |= one & ~has_u
        open_ |= has_u & ~both
        anyb |= mk
    false = bad != 0
    return (~false) & (open_ == 0) & (anyb != 0), false


def _chunk_codes(w, m, rows=None, ints=None, track=False, frictionless=None):
    """Pair and triple codes of one chunk (see :func:`_pair_part`, :func:`_triple_part`).

    ``rows[p]``: the :class:`~planargrasp._exact.IntWrenches` row of position ``p`` of each
    grasp, for the exact fallback (``ints``). Returns ``(pc, tc, unknown)``: with ``track``,
    ``unknown = (pair, triple)`` unknown codes, or ``None`` when every sign is known.
    """
    pairs, triples, pidx = _structure(m)
    k = np.shape(w[0][2])[0]
    pc = np.empty((len(pairs), k), dtype=np.uint16)
    tc = np.empty((len(triples), k), dtype=np.uint32)
    pu, tu = {}, {}
    us, ts = [], []
    for n, (p, q) in enumerate(pairs):
        ex = None if rows is None else (ints, rows[p], rows[q])
        got = _pair_part(w[p], w[q], ex, track, frictionless)
        pc[n], u, t = got[:3]
        if track and got[3] is not None:
            pu[n] = got[3]
        us.append(u)
        ts.append(t)
    for n, (p, q, r) in enumerate(triples):
        nn = pidx[(p, q)]
        ex = None if rows is None else (ints, rows[p], rows[q], rows[r])
        got = _triple_part(us[nn], ts[nn], w[r], ex, track)
        if track:
            tc[n] = got[0]
            if got[1] is not None:
                tu[n] = got[1]
        else:
            tc[n] = got
    if not (pu or tu):
        return pc, tc, None
    pcu = np.zeros_like(pc)
    tcu = np.zeros_like(tc)
    for n, v in pu.items():
        pcu[n] = v
    for n, v in tu.items():
        tcu[n] = v
    return pc, tc, (pcu, tcu)


def _decide_chunk(w, m, ints=None, frictionless=None):
    """Exact verdicts of one chunk; ``w[p] = (w1, w2, M)`` component arrays of shape (K,).

    ``ints``: the :class:`~planargrasp._exact.IntWrenches` of the chunk's ``K m`` contact
    rows (grasp-major), for the exact fallback; without it the filter's signs are used.

    Two passes: the filter on every grasp, noting the signs it cannot decide; then, for the
    grasps whose verdict the known signs do not settle (a pair of wrenches with both signs
    known needs no more, one with a single known sign and nothing unknown fails the grasp),
    every unknown sign computed exactly.
    """
    k = np.shape(w[0][2])[0]
    if m < 2:
        return np.zeros(k, dtype=bool)
    if ints is None or not _FILTER[0]:
        pc, tc, _ = _chunk_codes(w, m)
        return _combine(m, pc, tc)
    pc, tc, unk = _chunk_codes(w, m, track=True, frictionless=frictionless)
    if unk is None:
        return _combine(m, pc, tc)
    out, false = _settled(m, (pc, tc), unk)
    todo = np.flatnonzero(~out & ~false)
    if todo.size:
        rows = [todo * m + q for q in range(m)]
        ws = [_select(x, todo) for x in w]
        fl = None if frictionless is None else np.broadcast_to(frictionless, (k,))[todo]
        batch = _Batched(ints)
        _chunk_codes(ws, m, rows, batch, frictionless=fl)  # collect the unknown signs
        batch.resolve()  # all of them in one exact computation
        pc, tc, _ = _chunk_codes(ws, m, rows, batch, frictionless=fl)  # signs filled in
        out[todo] = _combine(m, pc, tc)
    return out


class _Batched:
    """Stands in for an :class:`~planargrasp._exact.IntWrenches` over two identical runs.

    The first run records every exact sign asked for (answering 0), :meth:`resolve` computes
    them all in one call (the fixed cost of exact arithmetic is per call), and the second run
    gets them back in the same order.
    """

    def __init__(self, ints):
        self.ints = ints
        self.asked = []
        self.answers = None

    def det_sign(self, ra, ea, rb, eb, rc, ec):
        if self.answers is None:
            self.asked.append((ra, ea, rb, eb, rc, ec))
            return np.zeros(len(ra), dtype=np.int8)
        return self.answers.pop()

    def resolve(self):
        sizes = [len(a[0]) for a in self.asked]
        cols = [
            np.concatenate([np.full(n, a[c], dtype=np.int64) if np.ndim(a[c]) == 0 else a[c]
                            for a, n in zip(self.asked, sizes, strict=True)])
            if sizes else np.zeros(0, np.int64)
            for c in range(6)
        ]  # fmt: skip
        signs = self.ints.det_sign(*cols)
        self.answers = np.split(signs, np.cumsum(sizes)[:-1])[::-1] if sizes else []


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


def _exact_bits(v, tol, exact):
    """Sign bits of values ``v (K,)`` with error bound ``tol``; ``exact(sel)`` decides the rest.

    ``exact`` maps the positions where ``|v| <= tol`` to their exact signs (int8); ``None``
    keeps the filter's bits (zero where unsure).
    """
    b = _bits(v, tol)
    if exact is None or not _FILTER[0]:
        return b
    sel = np.flatnonzero(b == 0)
    if sel.size:
        sg = exact(sel)
        b[sel] = (sg > 0).view(_U8) | ((sg < 0).view(_U8) << _U8(1))
    return b


#: Error bound of a cone-edge force component ``n_x -+ mu n_y`` (two roundings), times ``M``.
_FORCE_RTOL = 4.0 * np.finfo(float).eps


@_quiet
def _paper_chunk(w, m, ints=None):
    """Eq. (23) of the paper on one chunk (see :func:`force_closure`), signs decided exactly."""
    k = np.shape(w[0][2])[0]
    rows = [np.arange(k, dtype=np.int64) * m + q for q in range(m)] if ints is not None else None

    if _FILTER[0]:
        ok = np.ones(k, dtype=bool)
        for comp in range(2):
            pos = np.zeros(k, dtype=bool)
            neg = np.zeros(k, dtype=bool)
            for p in range(m):
                for e in range(2):
                    ex = None
                    if ints is not None:
                        ex = lambda sel, p=p, e=e, c=comp: ints.force_sign(rows[p][sel], e, c)  # noqa: E731
                    b = _exact_bits(w[p][e][comp], _FORCE_RTOL * w[p][2], ex)
                    pos |= (b & _U8(1)).view(bool)
                    neg |= (b >> _U8(1)).view(bool)
            ok &= pos & neg
    else:
        fx = [w[p][e][0] for p in range(m) for e in range(2)]
        fy = [w[p][e][1] for p in range(m) for e in range(2)]
        ok = _both_signs_literal(fx) & _both_signs_literal(fy)
    for p, q in combinations(range(m), 2):
        _, u, tij = _pair_part(w[p], w[q])
        for ia in range(2):
            for jb in range(2):
                uu = u[ia][jb]
                # B_k exists when the two edge lines are not parallel: f_ia x f_jb != 0
                if _FILTER[0]:
                    ex = None
                    if ints is not None:
                        ex = lambda sel, a=ia, b=jb, rp=rows[p], rq=rows[q]: (  # noqa: E731
                            ints.force_cross_sign(rp[sel], a, rq[sel], b)
                        )
                    has_b = _exact_bits(uu[2], tij, ex) != 0
                else:
                    fa, fb = w[p][ia], w[q][jb]
                    mag = np.abs(fa[0] * fb[1]) + np.abs(fa[1] * fb[0])
                    has_b = np.abs(uu[2]) > DET_RTOL * mag
                pos = np.zeros(k, dtype=bool)
                neg = np.zeros(k, dtype=bool)
                for r in range(m):
                    for e in range(2):
                        if (r, e) in ((p, ia), (q, jb)):
                            continue
                        # torque of edge (r, e) about B_k has the sign of d / (f_ia x f_jb)
                        ex = None if rows is None else (ints, rows[p], rows[q], rows[r])
                        b = _det_bits(_dot(uu, w[r][e]), tij * w[r][2], ex, (ia, jb, e))
                        pos |= (b & _U8(1)).view(bool)
                        neg |= (b >> _U8(1)).view(bool)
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


def _validated(points, normals, mu, center, torque_scale):
    """Check the batch arguments once; return ``p, n, mu_b, c, rho, batch, m``."""
    p, n = _as_contacts(points, normals)
    batch = p.shape[:-2]
    return p, n, _as_mu(mu, batch), _as_center(center), _as_scale(torque_scale), batch, p.shape[-2]


def _flat(points, normals, mu, center, torque_scale):
    p, n, mu_b, c, rho, batch, m = _validated(points, normals, mu, center, torque_scale)
    k = int(np.prod(batch, dtype=np.int64))
    return p.reshape(k, m, 2), n.reshape(k, m, 2), mu_b.reshape(k), c, rho, batch, m


def _chunk_wrenches(p, n, mu, c, rho):
    """Component arrays ``w[p] = (w1, w2, M)`` of shape (K,) for a chunk ``(K, m, 2)``.

    ``c``: the reference point ``(2,)``, or one per grasp ``(K, 2)``; ``None`` (with ``rho``
    ``None``): a frame near each grasp (see :func:`_local_frame`).
    """
    pt = np.ascontiguousarray(p.transpose(1, 2, 0))
    nt = np.ascontiguousarray(n.transpose(1, 2, 0))
    if c is None:
        r = pt - pt[0]  # lever arms about the first contact
        ar = np.abs(r)
        rho = ar.reshape(-1, ar.shape[-1]).max(axis=0) if pt.shape[2] else np.ones(0)
        rho = np.where(_in_range(rho), rho, 1.0)
        return [
            _contact_wrenches(None, None, nt[q, 0], nt[q, 1], mu, None, None, rho,
                              (r[q, 0], r[q, 1], ar[q, 0], ar[q, 1]))
            for q in range(p.shape[1])
        ]  # fmt: skip
    cx, cy = (c[0], c[1]) if c.ndim == 1 else (c[:, 0], c[:, 1])
    return [
        _contact_wrenches(pt[q, 0], pt[q, 1], nt[q, 0], nt[q, 1], mu, cx, cy, rho)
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
    _as_method(method)
    chunk = _as_chunk(chunk)
    p, n, mu_f, c, rho, batch, m = _flat(points, normals, mu, center, torque_scale)
    return _decide_batch(p, n, mu_f, c, rho, method, chunk).reshape(batch)


def _as_method(method):
    if method not in ("exact", "paper", "lp"):
        raise InputError(f"method: expected 'exact', 'paper' or 'lp', got {method!r}")
    return method


@_quiet
def _decide_batch(p, n, mu_f, c, rho, method, chunk):
    """Verdicts of ``(K, m, 2)`` contacts with per-candidate ``mu_f (K,)``, chunk by chunk."""
    k, m = p.shape[:2]
    out = np.zeros(k, dtype=bool)
    for s in range(0, k, chunk):
        e = min(k, s + chunk)
        if method == "lp":
            for q in range(s, e):
                out[q] = _lp_one(_wrench_matrix(p[q], n[q], mu_f[q], c, rho))
            continue
        cs = c if c.ndim == 1 else c[s:e]
        out[s:e] = _verdict_chunk(p[s:e], n[s:e], mu_f[s:e], method, cs, rho)
    return out


def _local_frame(p):
    """Return a reference point ``(K, 2)`` and torque scale ``(K,)`` near each grasp ``p``.

    Verdicts do not depend on the frame, but the floating-point filter is sharpest in one
    centred on the grasp with torques of the size of forces (far from the origin, torques about
    it are large and cancel, and the filter would leave most signs to the exact fallback).
    """
    c = p[:, 0]  # the first contact (any point near the grasp will do)
    rho = np.zeros(p.shape[0])
    for q in range(1, p.shape[1]):
        d = p[:, q] - c
        np.maximum(rho, np.maximum(np.abs(d[:, 0]), np.abs(d[:, 1])), out=rho)
    rho = np.where(_in_range(rho) & (rho > 0), rho, 1.0)
    return c, rho


def _verdict_chunk(p, n, mu, method, c, rho):
    """Exact (or paper) verdicts of one chunk ``(K, m, 2)``, ``mu (K,)``."""
    m = p.shape[1]
    if _FILTER[0]:
        c = rho = None  # a frame near each grasp
    w = _chunk_wrenches(p, n, mu, c, rho)
    ints = IntWrenches(p, n, mu, group=m)
    if method == "exact":
        out = _decide_chunk(w, m, ints, mu == 0)
    else:
        out = _paper_chunk(w, m, ints)
    _note_exact(ints)
    return out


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


# plane geometry shared by the plain and the table paths of epsilon (L1)

#: Elements per working array of the margin kernels (small blocks stay in cache and avoid the
#: page faults of large temporaries).
_WORK = 16384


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
    pairs, triples = _plane_indices(m)
    a, b, c = (np.concatenate([g[x] for g in pairs + triples]) for x in (1, 2, 3))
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
    out[fc] = _positive(val)
    return out


#: The margin reported for a force-closure grasp whose floating-point margin rounds to zero or
#: below (the verdict is exact; the margin is only as accurate as floating point).
MIN_MARGIN = np.finfo(float).tiny


def _positive(val):
    """Margins of force-closure grasps: at least :data:`MIN_MARGIN` (never 0 or negative)."""
    if not _FILTER[0]:
        return np.where(np.isfinite(val), val, 0.0)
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
    p, n, mu_f, c, rho, batch, m = _flat(points, normals, mu, center, torque_scale)
    k = p.shape[0]
    out = np.zeros(k)
    for s in range(0, k, chunk):
        e = min(k, s + chunk)
        fc = _verdict_chunk(p[s:e], n[s:e], mu_f[s:e], "exact", c, rho)
        w = _unit_chunk_wrenches(p[s:e], n[s:e], mu_f[s:e], c, rho)
        out[s:e] = _epsilon_chunk(w, m, norm, fc)
    return out.reshape(batch)


def _score_batch(p, n, mu, c, rho, method="exact", chunk=CHUNK):
    """Verdicts ``(K,)`` by ``method`` and L1 epsilon of validated contacts ``(K, m, 2)``.

    For a search with no shared table: the same numbers as :func:`force_closure` and
    :func:`epsilon` (one exact verdict pass serves both when ``method`` is exact).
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
        w = _unit_chunk_wrenches(p[s:e], n[s:e], mu_f[s:e], c, rho)
        eps[s:e] = _epsilon_chunk(w, m, "l1", fc)
    return verdict, eps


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
        Primitive wrench components ``f1x, f1y, t1, f2x, f2y, t2, M`` (normals as given), in
        the frame the verdicts use (centred on the contacts; verdicts never depend on it).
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


#: Peak bytes of :func:`prepare` per ordered pair of contacts (the table's 106 and the
#: temporaries of building it; measured: 955 MB for N = 2000).
PREPARE_BYTES_PER_PAIR = 240

#: The most memory a :func:`prepare` may take at its peak (a search refuses more up front).
PREPARE_MEMORY_LIMIT = 4 * 2**30


def prepare_bytes(n: int) -> int:
    """Return the peak memory :func:`prepare` takes for ``n`` contacts, in bytes."""
    return PREPARE_BYTES_PER_PAIR * int(n) * int(n)


@_quiet
def prepare(
    points, normals, mu, *, center=(0.0, 0.0), torque_scale=1.0, validate: bool = True
) -> ContactTable:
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
    validate : bool, default True
        Check the arguments. ``False`` trusts them, for callers that hold validated carriers
        (a :class:`~planargrasp.Contacts` and a :class:`~planargrasp.params.PlanParams`):
        ``(N, 2)`` finite float arrays with non-zero normals, a finite ``mu >= 0``, a finite
        centre and ``torque_scale > 0``.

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
    if validate:
        p, n = _as_contacts(points, normals)
        if p.ndim != 2:
            raise InputError(f"points: expected shape (N, 2), got {p.shape}")
        mu_f = float(_as_mu(mu, ()))
        c = _as_center(center)
        rho = _as_scale(torque_scale)
    else:
        p, n = np.asarray(points, dtype=float), np.asarray(normals, dtype=float)
        mu_f, c, rho = float(mu), np.asarray(center, dtype=float), float(torque_scale)
    # the verdicts' wrenches in a frame of their own (see _local_frame)
    cv, rv = _local_frame(p[None]) if _FILTER[0] and len(p) else ((c,), (rho,))
    cv, rv = cv[0], rv[0]
    w1, w2, mg = _contact_wrenches(p[:, 0], p[:, 1], n[:, 0], n[:, 1], mu_f, cv[0], cv[1], rv)
    wrench = np.stack([*w1, *w2, mg])
    nu = n / np.hypot(n[:, 0], n[:, 1])[:, None]
    u1, u2, ug = _contact_wrenches(p[:, 0], p[:, 1], nu[:, 0], nu[:, 1], mu_f, c[0], c[1], rho)
    unit = np.stack([*u1, *u2, ug])
    wi = _rows_to_w(wrench[:, :, None])
    wj = _rows_to_w(wrench[:, None, :])
    ints = IntWrenches(p, n, mu_f)
    ar = np.arange(len(p), dtype=np.int64)
    code, u, tij = _pair_part(wi, wj, (ints, ar[:, None], ar[None, :]), frictionless=mu_f == 0)
    _note_exact(ints)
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
        _cache={"ints": ints},
    )


def _u_from_rows(r):
    return [[(r[0], r[1], r[2]), (r[3], r[4], r[5])], [(r[6], r[7], r[8]), (r[9], r[10], r[11])]]


@_quiet
def _triple_table(table):
    """Dense ``(N^3,)`` uint32 triple codes (built once, on demand, for small N).

    Returns ``(codes, unknown)``: the filter's signs, and the unknown codes of the entries
    ever read (``i <= j <= k``: candidate rows are sorted), or None when every sign is known.
    Unknown signs are settled per candidate by :func:`_indexed_verdicts` (most candidates
    need none of them) and computed exactly only for the rest.
    """
    got = table._cache.get("triple")
    if got is None:
        nn = table.size
        codes = np.empty(nn * nn * nn, dtype=np.uint32)
        unknown = None
        wk = _rows_to_w(table.wrench[:, None, :])
        rj = np.arange(nn, dtype=np.int64)[:, None]
        rk = np.arange(nn, dtype=np.int64)[None, :]
        for i in range(nn):
            rows = table.pair_u[:, i * nn : (i + 1) * nn, None]
            t = table.pair_tol[i * nn : (i + 1) * nn, None] * wk[2]
            u = _u_from_rows(rows)
            d = [[[_bits(_dot(u[a][b], w), t) for w in wk[:2]] for b in range(2)] for a in range(2)]
            block = slice(i * nn * nn, (i + 1) * nn * nn)
            codes[block] = _triple_code(d).ravel()
            if not _FILTER[0] or not any(_has_zero(x) for y in d for z in y for x in z):
                continue
            keep = ((rj >= i) & (rk >= rj)).view(_U8) * _U8(3)
            z = [[[(x == 0).view(_U8) * keep for x in col] for col in row] for row in d]
            if unknown is None:
                unknown = np.zeros(nn * nn * nn, dtype=np.uint32)
            unknown[block] = _triple_code(z).ravel()
        codes.setflags(write=False)
        if unknown is not None:
            unknown.setflags(write=False)
        got = table._cache["triple"] = (codes, unknown)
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
    idx = np.asarray(idx, dtype=np.int64)
    if idx.shape[1] > 1 and not (idx[:, 1:] >= idx[:, :-1]).all():
        idx = np.sort(idx, axis=1)
    return idx


@_quiet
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
    filt = _FILTER[0]
    tu = np.zeros_like(tc) if filt else None
    if use_triples:
        tt, tt_unknown = _triple_table(table)
        some = False
        for n_, (p, q, r) in enumerate(triples):
            at = lin[(p, q)] * nn + idx[:, r]
            tc[n_] = tt[at]
            if tt_unknown is not None:
                tu[n_] = tt_unknown[at]
                some = True
        if not some or not tu.any():
            return _combine(m, pc, tc)
    # the triple parts per candidate, in the two passes of _decide_chunk (the pair codes of
    # the table are exact already)
    elif not _indexed_triples(table, idx, lin, tc, unknown=tu):
        return _combine(m, pc, tc)
    out, false = _settled(m, (pc, tc), (np.zeros_like(pc), tu))
    todo = np.flatnonzero(~out & ~false)
    if todo.size:
        ints = table._cache["ints"]
        lin_t = {pq: v[todo] for pq, v in lin.items()}
        tc_t = np.empty((len(triples), todo.size), np.uint32)
        batch = _Batched(ints)
        _indexed_triples(table, idx[todo], lin_t, tc_t, ints=batch)
        batch.resolve()
        _indexed_triples(table, idx[todo], lin_t, tc_t, ints=batch)
        out[todo] = _combine(m, pc[:, todo], tc_t)
        _note_exact(ints)
    return out


def _indexed_triples(table, idx, lin, tc, *, unknown=None, ints=None):
    """Fill the triple codes ``tc (T, K)`` of candidates ``idx`` from the pair tables.

    With ``unknown (T, K)``: fill it with the unknown codes and return whether any sign is
    unknown; with ``ints``: decide unknown signs exactly.
    """
    _, triples, _ = _structure(idx.shape[1])
    some = False
    for n_, (p, q, r) in enumerate(triples):
        rows = np.take(table.pair_u, lin[(p, q)], axis=1)
        t = table.pair_tol[lin[(p, q)]]
        wk = _rows_to_w(np.take(table.wrench, idx[:, r], axis=1))
        ex = None if ints is None else (ints, idx[:, p], idx[:, q], idx[:, r])
        got = _triple_part(_u_from_rows(rows), t, wk, ex, unknown is not None)
        if unknown is None:
            tc[n_] = got
            continue
        tc[n_] = got[0]
        if got[1] is not None:
            unknown[n_] = got[1]
            some = True
    return some


#: Largest size in bytes of one margin table of :func:`epsilon_indices` (pair planes against
#: every contact, triple planes, triple planes against every contact); a table that would be
#: larger is not built and its part is computed per candidate instead.
EPS_TABLE_BYTES = 256 * 2**20

#: Below this many contact pairs the epsilon tables are always built (they cost little); above
#: it only when a call's candidates touch at least an eighth of the pairs (a sampled search
#: over many contacts scores a few sets, and building tables for all pairs would dominate).
EPS_TABLE_MIN_PAIRS = 200_000


def _pair_id(i, j):
    """Index of the contact pair ``i < j`` (colexicographic)."""
    return i + j * (j - 1) // 2


def _triple_id(i, j, k):
    """Index of the contact triple ``i < j < k`` (colexicographic)."""
    return i + j * (j - 1) // 2 + k * (k - 1) * (k - 2) // 6


def _colex_pairs(n):
    j = np.repeat(np.arange(n, dtype=np.int64), np.arange(n))
    i = np.arange(j.size, dtype=np.int64) - j * (j - 1) // 2
    return i, j


def _contact_reach(su, nu, ue, out):
    """``max(su.w_c1, su.w_c2) / nu`` for planes ``(B, S)`` and every contact: ``out (B, C, S)``."""
    su = tuple(x[:, None, :] for x in su)
    w = tuple(x[None, :, None] for x in ue)
    d1 = su[0] * w[0] + su[1] * w[1] + su[2] * w[2]
    d2 = su[0] * w[3] + su[1] * w[4] + su[2] * w[5]
    np.maximum(d1, d2, out=d1)
    np.divide(d1, nu[:, None, :], out=out)


def _plane_rows(su, nu, own):
    """Plane data ``(S, B)`` as rows ``(B, 5 S)``: normal components, lengths, own values."""
    return np.concatenate([su[0].T, su[1].T, su[2].T, nu.T, own.T], axis=1)


def _reach_table(rows, s, ue):
    """Per (plane group, contact) reach values ``(B * N, s)`` of plane rows ``(B, 5 s)``."""
    nb, nn = rows.shape[0], ue.shape[1]
    out = np.empty((nb, nn, s))
    step = max(1, (1 << 14) // (s * nn))
    for b in range(0, nb, step):
        r = rows[b : b + step]
        su = tuple(np.ascontiguousarray(r[:, x * s : (x + 1) * s]) for x in range(3))
        _contact_reach(su, np.ascontiguousarray(r[:, 3 * s : 4 * s]), ue, out[b : b + step])
    return out.reshape(nb * nn, s)


def _l1_tables(table, m):
    """Plane data of every contact pair and triple for :func:`epsilon_indices` (cached).

    ``pair (P, 20)`` and ``triple (T, 40)`` hold, per contact pair ``i < j`` and triple
    ``i < j < k`` (colexicographic index), the oriented normals, lengths and own values of
    their 4 and 8 planes; ``pair_reach (P * N, 4)`` and ``triple_reach (T * N, 8)`` the reach
    of every contact on them. Tables over :data:`EPS_TABLE_BYTES` are left out; pair and
    triple tables are built for ``m >= 4`` only (``m = 3`` candidates are the triples).
    """
    key = ("l1", m >= 4)
    got = table._cache.get(key)
    if got is not None:
        return got
    nn = table.size
    ue = table.unit_wrench
    ii, jj = _colex_pairs(nn)
    pairs3, triples3 = _plane_indices(3)
    got = {}
    npair = ii.size
    if npair * 160 <= EPS_TABLE_BYTES:
        we = tuple(np.stack([ue[x][ii], ue[x + 3][ii], ue[x][jj], ue[x + 3][jj]]) for x in range(3))
        _, a, b, c = pairs3[0]
        su, nu, live, amb = _plane_set(we, a, b, c)
        # C order: np.take along axis 0 of a non-contiguous table copies all of it first
        got["pair"] = np.ascontiguousarray(
            _plane_rows(su, nu, _value(_support(su, we, range(4)), nu, live))
        )
        # planes that may face either way: a candidate on one is computed plainly
        got["pair_amb"] = np.ascontiguousarray(amb.T)
        if amb.any():
            got["pair_amb_any"] = got["pair_amb"].any(axis=1)
        got["pair_own"] = np.ascontiguousarray(got["pair"][:, 16:])
        if m >= 4 and npair * nn * 32 <= EPS_TABLE_BYTES:
            got["pair_reach"] = _reach_table(got["pair"], 4, ue)
    ntri = npair * (nn - 2) // 3 if nn >= 3 else 0
    if m >= 4 and ntri * 320 <= EPS_TABLE_BYTES:
        rows = np.empty((ntri, 40))
        tri_amb = np.empty((ntri, 8), dtype=bool)
        _, a, b, c = triples3[0]
        start = 0
        for k in range(2, nn):
            cnt = k * (k - 1) // 2
            ti, tj = ii[:cnt], jj[:cnt]
            we = tuple(
                np.stack(
                    [ue[x][ti], ue[x + 3][ti], ue[x][tj], ue[x + 3][tj]]
                    + [np.full(cnt, ue[x][k]), np.full(cnt, ue[x + 3][k])]
                )
                for x in range(3)
            )
            su, nu, live, amb = _plane_set(we, a, b, c)
            rows[start : start + cnt] = _plane_rows(
                su, nu, _value(_support(su, we, range(6)), nu, live)
            )
            tri_amb[start : start + cnt] = amb.T
            start += cnt
        got["triple"] = rows.reshape(-1)
        got["triple_own"] = np.ascontiguousarray(rows[:, 32:])
        got["triple_amb"] = tri_amb
        if tri_amb.any():
            got["triple_amb_any"] = tri_amb.any(axis=1)
        if ntri * nn * 64 <= EPS_TABLE_BYTES:
            reach = _reach_table(rows, 8, ue)  # (T * N, 8)
            got["triple_reach"] = reach.reshape(-1)
            # lower bound of a triple's planes given one more contact: min_s max(own, reach)
            # (rounded down to float32: a smaller table, and still a lower bound)
            bound = np.empty(reach.shape[0], dtype=np.float32)
            step = 1 << 12
            for b in range(0, reach.shape[0], step):
                sl = slice(b, b + step)
                own = got["triple_own"][np.arange(sl.start, min(sl.stop, reach.shape[0])) // nn]
                exact = _row_min(np.maximum(own, reach[sl]))
                low = exact.astype(np.float32)
                bound[sl] = np.where(low > exact, np.nextafter(low, np.float32(-np.inf)), low)
            got["triple_bound"] = bound
    for v in got.values():
        if isinstance(v, np.ndarray):
            v.setflags(write=False)
    got["contacts"] = nn
    ar = np.arange(nn, dtype=np.int64)
    got["c2"] = ar * (ar - 1) // 2
    got["c3"] = ar * (ar - 1) * (ar - 2) // 6
    got["unit_wrench"] = ue
    table._cache[key] = got
    return got


def _row_min(v):
    """Least value of each row of ``v (K, S)`` (a loop over the columns: fast for small S)."""
    out = v[:, 0].copy()
    _min_cols(v[:, 1:], out)
    return out


def _min_cols(v, out):
    """``out = min(out, min over the columns of v (K, S))``, column by column."""
    for s in range(v.shape[1]):
        np.minimum(out, v[:, s], out=out)


@cache
def _group_positions(m):
    """Position structure of the plane groups of ``m`` fingers.

    Returns ``(pairs, pair_others, triples, triple_pair, triple_others)``: the position pairs
    ``(P, 2)``, the positions outside each pair ``(P, m - 2)``, the position triples ``(T, 3)``,
    the index of each triple's first two positions among the pairs ``(T,)`` and the positions
    outside each triple ``(T, m - 3)``.
    """
    pairs = list(combinations(range(m), 2))
    triples = list(combinations(range(m), 3))
    out = (
        np.array(pairs, dtype=np.int64).reshape(-1, 2),
        np.array([[r for r in range(m) if r not in g] for g in pairs], np.int64).reshape(
            len(pairs), m - 2
        ),
        np.array(triples, dtype=np.int64).reshape(-1, 3),
        np.array([pairs.index(g[:2]) for g in triples], dtype=np.int64),
        np.array([[r for r in range(m) if r not in g] for g in triples], np.int64).reshape(
            len(triples), max(m - 3, 0)
        ),
    )
    for a in out:
        a.setflags(write=False)
    return out


def _eps_l1_indexed(table, idx):
    """:func:`_eps_l1_chunk` for force-closure rows ``idx (K, m)`` of distinct sorted contacts.

    Every value is computed with the same floating-point operations as the plain path (the
    tables hold the same numbers), and the minimum over the planes is exact, so the result
    is bit-identical.
    """
    k, m = idx.shape
    nn = table.size
    pp, p_oth, tp, t_pair, _ = _group_positions(m)
    npair = nn * (nn - 1) // 2
    if (
        ("l1", m >= 4) not in table._cache
        and npair > EPS_TABLE_MIN_PAIRS
        and 8 * k * len(pp) < npair
    ):
        tabs = {}  # few candidates over many contacts: their own planes, no shared tables
    else:
        tabs = _l1_tables(table, m)
    ue = table.unit_wrench
    best = np.full(k, np.inf)
    cols = None if "pair_reach" in tabs and "triple" in tabs else _columns(ue, idx)
    we = None
    pair_rows = tabs.get("pair")
    if pair_rows is not None:
        pids = idx[:, pp[:, 0]] + tabs["c2"][idx[:, pp[:, 1]]]  # (K, P)
    reach = tabs.get("pair_reach")
    if reach is not None:
        v = np.take(tabs["pair_own"], pids.ravel(), axis=0).reshape(k, -1)
        base = pids * nn
        for o in range(m - 2):
            r = np.take(reach, (base + idx[:, p_oth[:, o]]).ravel(), axis=0)
            np.maximum(v, r.reshape(k, -1), out=v)
        _min_cols(v, best)
    else:
        for n_ in range(len(pp)):
            if pair_rows is None:  # no table: the planes from the gathered wrenches
                if we is None:
                    we = _gathered_edges(cols, m)
                sub = _plane_indices(m)[0][n_]
                su, nu, live, amb = _plane_set(we, *sub[1:])
                _min_cols(_plane_value(su, nu, live, amb, we, range(2 * m)).T, best)
                continue
            g = np.take(pair_rows, pids[:, n_], axis=0)
            su = tuple(g[:, x * 4 : (x + 1) * 4] for x in range(3))
            nu = g[:, 12:16]
            v = g[:, 16:]
            for r in p_oth[n_].tolist():
                v = np.maximum(v, _reach(su, nu, cols[r]))
            _min_cols(v, best)
    # table planes that may face either way (ORIENT_RTOL): their other orientation too
    if tabs.get("pair_amb_any") is not None and pair_rows is not None:
        kk, pq = np.nonzero(tabs["pair_amb_any"][pids])  # (candidate, pair) with such a plane
        if kk.size:
            pid = pids[kk, pq]
            fk, sl = np.nonzero(tabs["pair_amb"][pid])
            kk, g = kk[fk], pair_rows[pid[fk]]
            at = np.arange(len(kk))
            su = (g[at, sl], g[at, 4 + sl], g[at, 8 + sl])
            _flipped(best, kk, su, g[at, 12 + sl], ue, idx)
    if m >= 3:
        if "triple" in tabs:
            tids = pids[:, t_pair] + tabs["c3"][idx[:, tp[:, 2]]]  # (K, T)
            _triple_planes_pruned(tabs, idx, tids, best)
            if tabs.get("triple_amb_any") is not None:
                kk, tq = np.nonzero(tabs["triple_amb_any"][tids])
                if kk.size:
                    tid = tids[kk, tq]
                    fk, sl = np.nonzero(tabs["triple_amb"][tid])
                    kk, base = kk[fk], tid[fk] * 40 + sl
                    rows = tabs["triple"]
                    su = (rows[base], rows[base + 8], rows[base + 16])
                    _flipped(best, kk, su, rows[base + 24], ue, idx)
        else:
            if we is None:
                we = _gathered_edges(cols, m)
            for sub in _plane_indices(m)[1]:
                su, nu, live, amb = _plane_set(we, *sub[1:])
                _min_cols(_plane_value(su, nu, live, amb, we, range(2 * m)).T, best)
    return best


def _flipped(best, kk, su, nu, ue, idx):
    """Lower ``best`` by the other orientation of planes ``su (F,)`` of candidates ``kk (F,)``.

    The value of the plane with normal ``-su`` over every wrench of the candidate, with the
    plain path's operations (so the result is the same as :func:`_plane_value`'s).
    """
    rows = idx[kk]
    v = None
    for q in range(rows.shape[1]):
        for e in (0, 3):
            w0, w1, w2 = ue[e][rows[:, q]], ue[e + 1][rows[:, q]], ue[e + 2][rows[:, q]]
            d = (-su[0]) * w0 + (-su[1]) * w1 + (-su[2]) * w2
            v = d if v is None else np.maximum(v, d)
    np.minimum.at(best, kk, v / nu)


def _columns(ue, idx):
    """Gather the unit wrench components ``(K, 1)`` of each position of ``idx (K, m)``."""
    return [tuple(ue[x][idx[:, q], None] for x in range(6)) for q in range(idx.shape[1])]


def _gathered_edges(cols, m):
    """Edge component arrays ``(2 m, K)`` from per-position gathered columns."""
    return tuple(
        np.stack([cols[q][x + 3 * e][:, 0] for q in range(m) for e in range(2)]) for x in range(3)
    )


def _triple_planes_pruned(tabs, idx, tids, best):
    """Lower ``best (K,)`` by the triple planes of the candidates ``idx (K, m)`` (in place).

    ``tids (K, T)`` are the contact-triple indices of the position triples. A plane's value is
    at least its own value (the support over the wrenches of its three contacts), so only the
    planes whose own value is below the current ``best`` (from the pair planes) are completed
    with the other contacts; the others cannot lower the minimum.
    """
    k, m = idx.shape
    nn = tabs["contacts"]
    nt = tids.shape[1]
    bound = tabs.get("triple_bound")
    if bound is not None and m > 3:
        _triple_groups_pruned(tabs, idx, tids, best)
        return
    own = np.take(tabs["triple_own"], tids.ravel(), axis=0)  # (K * T, 8)
    flat = np.flatnonzero(own.reshape(k, nt * 8) < best[:, None])
    if not flat.size:
        return
    ct, s = flat >> 3, flat & 7  # (candidate, triple) index and plane
    val = own.reshape(-1)[flat]
    other = idx[:, _group_positions(m)[4]].reshape(k * nt, m - 3)  # (K * T, m - 3)
    reach = tabs.get("triple_reach")
    if reach is not None:
        rows = (tids.reshape(-1, 1) * nn + other) * 8  # (K * T, m - 3) row starts
        rows = np.take(rows, ct, axis=0)
        for o in range(m - 3):
            np.maximum(val, reach[rows[:, o] + s], out=val)
    else:
        planes = tabs["triple"]
        base = tids.reshape(-1)[ct] * 40 + s
        su = (planes[base], planes[base + 8], planes[base + 16])
        nu = planes[base + 24]
        ue = tabs["unit_wrench"]
        other = np.take(other, ct, axis=0)
        for o in range(m - 3):
            np.maximum(val, _reach(su, nu, ue[:, other[:, o]]), out=val)
    _lower_sorted(best, ct // nt, val)


def _triple_groups_pruned(tabs, idx, tids, best):
    """:func:`_triple_planes_pruned` with the per-(triple, contact) bound table.

    The value of a triple's group (the least of its eight planes) is at least
    ``bound[t, k] = min_s max(own_s, reach_k,s)`` for each other contact ``k``; only the groups
    whose largest bound is below ``best`` are evaluated, in full, from the reach table.
    """
    k, m = idx.shape
    nn = tabs["contacts"]
    nt = tids.shape[1]
    other = idx[:, _group_positions(m)[4]]  # (K, T, m - 3)
    rows = tids[:, :, None] * nn + other  # rows of the (T * N, 8) tables
    bound = tabs["triple_bound"]
    lb = bound[rows[:, :, 0]]
    for o in range(1, m - 3):
        np.maximum(lb, bound[rows[:, :, o]], out=lb)
    ct = np.flatnonzero(lb < best[:, None])
    if not ct.size:
        return
    reach = tabs["triple_reach"].reshape(-1, 8)
    v = np.take(tabs["triple_own"], tids.reshape(-1)[ct], axis=0)
    rows = rows.reshape(k * nt, m - 3)[ct]
    for o in range(m - 3):
        np.maximum(v, np.take(reach, rows[:, o], axis=0), out=v)
    _lower_sorted(best, ct // nt, _row_min(v))


def _lower_sorted(best, cand, val):
    """``best[c] = min(best[c], val[cand == c])`` for sorted ``cand`` (in place)."""
    start = np.flatnonzero(np.concatenate([[True], cand[1:] != cand[:-1]]))
    c = cand[start]
    best[c] = np.minimum(best[c], np.minimum.reduceat(val, start))


def _reach(su, nu, w):
    """``max(su.w1, su.w2) / nu`` for planes ``(K, S)`` and one contact's components ``(K, 1)``."""
    d1 = su[0] * w[0] + su[1] * w[1] + su[2] * w[2]
    d2 = su[0] * w[3] + su[1] * w[4] + su[2] * w[5]
    return np.maximum(d1, d2) / nu


def force_closure_indices(
    table: ContactTable, indices, *, method: Method = "exact", chunk: int = CHUNK
):
    """Force closure of contact subsets of a shared contact set.

    Parameters
    ----------
    table : ContactTable
        From :func:`prepare`.
    indices : (K, m) int
        Contact indices of each candidate (sorted within each row before use).
    method : {"exact", "paper", "lp"}
        As in :func:`force_closure`; only ``"exact"`` uses the precomputed pair tables.
    chunk : int
        Candidates evaluated at once (memory bound).

    Returns
    -------
    (K,) bool
        The same as ``force_closure(points[s], normals[s], mu, method=method,
        center=..., torque_scale=...)`` with ``s`` the row-sorted indices.
    """
    _as_method(method)
    chunk = _as_chunk(chunk)
    idx = _as_indices(table, indices)
    k, m = idx.shape
    if method != "exact":
        mu_f = np.full(k, table.mu)
        return _decide_batch(
            table.points[idx], table.normals[idx], mu_f, table.center, table.torque_scale,
            method, chunk,
        )  # fmt: skip
    use_triples = m >= 4 and table.size <= TRIPLE_TABLE_MAX_N
    out = np.zeros(k, dtype=bool)
    for s in range(0, k, chunk):
        out[s : s + chunk] = _indexed_verdicts(table, idx[s : s + chunk], use_triples)
    return out


@_quiet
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

    Notes
    -----
    For ``"l1"`` the planes through three wrenches of two contacts (four per contact pair) and
    of three contacts (eight per triple) are computed once per pair and per triple of the
    shared contact set, with their support over their own wrenches and, for ``m >= 4``, over
    every other contact (tables built on first use, cached in the table, each at most
    :data:`EPS_TABLE_BYTES`; a part whose table would be larger is computed per candidate).
    Per candidate the pair planes give an upper bound; triple planes (or whole triple groups)
    whose lower bound is not below it are skipped, which cannot change the minimum. Rows with
    a repeated contact take the plain path.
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
    if norm == "l1" and m >= 2:
        # rows of distinct contacts go through the tables, the others the plain path
        distinct = np.ones(k, dtype=bool)
        for q in range(1, m):
            distinct &= idx[:, q] > idx[:, q - 1]
        good = fc_all & distinct
        step = _WORK // 8
        if good.all():
            for b in range(0, k, step):
                out[b : b + step] = _positive(_eps_l1_indexed(table, idx[b : b + step]))
            return out
        good = np.flatnonzero(good)
        for b in range(0, good.size, step):
            out[good[b : b + step]] = _positive(_eps_l1_indexed(table, idx[good[b : b + step]]))
        fc_all = fc_all & ~distinct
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
    """Candidate positive real roots of ``c0 + c1 x + c2 x^2 + c3 x^3`` (rows of ``coef (R, 4)``).

    Returns ``(R, 3)`` roots (``inf`` where there is none). Coefficients below ``1e-12`` of
    the largest are treated as zero (they are exact zeros on integer inputs); cubics are solved
    in closed form (trigonometric or Cardano), the real part of a nearly real complex pair is
    kept too (an extra candidate only splits an interval), and every root is polished by three
    Newton steps on the original polynomial.
    """
    r = coef.shape[0]
    scale = np.abs(coef).max(1)
    live = scale > 0
    c = coef / np.where(live, scale, 1.0)[:, None]
    c = np.where(np.abs(c) <= 1e-12, 0.0, c)
    out = np.full((r, 3), np.nan)
    c0, c1, c2, c3 = c.T
    with np.errstate(all="ignore"):
        # linear and quadratic
        lin = live & (c3 == 0) & (c2 == 0) & (c1 != 0)
        out[:, 0] = np.where(lin, -c0 / c1, out[:, 0])
        quad = live & (c3 == 0) & (c2 != 0)
        disc = c1 * c1 - 4 * c2 * c0
        sq = np.sqrt(np.maximum(disc, 0.0))
        qq = -0.5 * (c1 + np.copysign(sq, c1))
        near = disc >= -1e-7 * (c1 * c1 + np.abs(4 * c2 * c0))
        x1 = qq / c2
        x2 = np.where(qq != 0, c0 / qq, x1)
        out[:, 0] = np.where(quad & near, x1, out[:, 0])
        out[:, 1] = np.where(quad & near, x2, out[:, 1])
        # cubic: x^3 + a x^2 + b x + d
        cub = live & (c3 != 0)
        a, b, d = c2 / c3, c1 / c3, c0 / c3
        q = (a * a - 3 * b) / 9
        rr = (2 * a * a * a - 9 * a * b + 27 * d) / 54
        q3 = q * q * q
        three = cub & (rr * rr < q3)
        th = np.arccos(np.clip(rr / np.sqrt(np.where(three, q3, 1.0)), -1.0, 1.0))
        sqq = -2 * np.sqrt(np.maximum(q, 0.0))
        for n_ in range(3):
            xt = sqq * np.cos((th + 2 * np.pi * n_) / 3) - a / 3
            out[:, n_] = np.where(three, xt, out[:, n_])
        one = cub & ~three
        big = -np.copysign(np.cbrt(np.abs(rr) + np.sqrt(np.maximum(rr * rr - q3, 0.0))), rr)
        small = np.where(big != 0, q / np.where(big != 0, big, 1.0), 0.0)
        out[:, 0] = np.where(one, big + small - a / 3, out[:, 0])
        # the complex pair -(A + B) / 2 - a / 3 +- i sqrt(3) / 2 (A - B), kept when nearly real
        re = -(big + small) / 2 - a / 3
        im = np.sqrt(3) / 2 * np.abs(big - small)
        out[:, 1] = np.where(one & (im <= 1e-7 * (1 + np.abs(re))), re, out[:, 1])
        for _ in range(3):  # Newton polish on the original polynomial
            pv = ((c3[:, None] * out + c2[:, None]) * out + c1[:, None]) * out + c0[:, None]
            dv = (3 * c3[:, None] * out + 2 * c2[:, None]) * out + c1[:, None]
            step = np.where(np.isfinite(dv) & (dv != 0), pv / dv, 0.0)
            out = np.where(np.isfinite(step), out - step, out)
    return np.where(np.isfinite(out) & (out > 0), out, np.inf)


def _friction_coefficients(p, n):
    """Coefficients ``(K, T, 4)`` in ``mu`` of the determinants of all edge-wrench triples."""
    m = p.shape[1]
    t = np.stack([-n[..., 1], n[..., 0]], -1)
    a_w = np.concatenate([n, (p[..., 0] * n[..., 1] - p[..., 1] * n[..., 0])[..., None]], -1)
    b_w = np.concatenate([t, (p[..., 0] * t[..., 1] - p[..., 1] * t[..., 0])[..., None]], -1)
    a_w = np.repeat(a_w, 2, axis=1)  # (k, 2m, 3), edge order (i, +), (i, -)
    b_w = np.repeat(b_w, 2, axis=1) * np.tile([1.0, -1.0], m)[None, :, None]
    trip = np.array(list(combinations(range(2 * m), 3)))
    x, y, z = a_w[:, trip[:, 0]], a_w[:, trip[:, 1]], a_w[:, trip[:, 2]]
    bx, by, bz = b_w[:, trip[:, 0]], b_w[:, trip[:, 1]], b_w[:, trip[:, 2]]
    return np.stack(
        [
            _det3(x, y, z),
            _det3(bx, y, z) + _det3(x, by, z) + _det3(x, y, bz),
            _det3(bx, by, z) + _det3(bx, y, bz) + _det3(x, by, bz),
            _det3(bx, by, bz),
        ],
        -1,
    )


def normal_tolerance(mu, min_friction):
    """Certified normal-error tolerance of grasps, in degrees: ``atan(mu) - atan(mu_min)``.

    Parameters
    ----------
    mu : float or (...) float
        The friction coefficient the grasps are used at.
    min_friction : (...) float
        Their least friction (:func:`min_friction`).

    Returns
    -------
    (...) float
        Rotating every contact normal by any angle below this (each its own angle and sense)
        keeps the grasp force-closure, positions unchanged; ``0`` where the grasp is not
        force-closure at ``mu`` (``min_friction >= mu``).

    Notes
    -----
    Closure at ``mu`` holds for every friction above the least one, and it depends on the
    friction cones only through their union: bigger cones keep it. The cone of half-angle
    ``atan(mu)`` about a normal rotated by ``delta`` contains the cone of half-angle
    ``atan(mu) - |delta|`` about the original normal. So if every ``|delta_i| < atan(mu) -
    atan(mu_min)``, each rotated cone contains a cone of half-angle above ``atan(mu_min)``
    about its own normal, and those are force-closure. The bound is tight: two antipodal
    fingers, both normals rotated the same way by ``atan(mu)`` or more, have no cone
    containing the line between them and lose closure (tested, with the exact kernel, against
    dense sampling of rotations).

    Examples
    --------
    >>> float(normal_tolerance(1.0, 0.0)), float(normal_tolerance(0.5, 0.7))
    (45.0, 0.0)
    """
    mu = np.asarray(mu, dtype=float)
    mf = np.asarray(min_friction, dtype=float)
    with np.errstate(invalid="ignore"):
        tol = np.degrees(np.arctan(mu) - np.arctan(mf))
    return np.where(np.isfinite(tol) & (mf < mu), np.maximum(tol, 0.0), 0.0)


def friction_probability(min_friction, mu, sigma):
    """Probability of force closure when only the friction is uncertain, in closed form.

    Parameters
    ----------
    min_friction : (...) float
        Least friction of the grasps (:func:`min_friction`).
    mu : float
        Mean of the friction coefficient.
    sigma : float
        Its standard deviation; the coefficient is normal, truncated to ``mu >= 0``.

    Returns
    -------
    (...) float
        ``P(mu' > min_friction | mu' >= 0)``: closure holds exactly for every friction above
        the least one, so this is ``1 - F(min_friction)`` for the truncated normal ``F``, no
        sampling. ``sigma = 0`` gives 1 where ``min_friction < mu`` and 0 elsewhere.

    Examples
    --------
    >>> round(float(friction_probability(0.5, 0.5, 0.1)), 6)  # half the mass above the mean
    0.5
    >>> float(friction_probability(0.9, 0.5, 0.0))  # no spread: above the mean, never
    0.0
    """
    from scipy.special import ndtr

    mf = np.asarray(min_friction, dtype=float)
    if sigma == 0:
        return (mf < mu).astype(float)
    above = ndtr((mu - mf) / sigma)  # P(mu' > mf) for the untruncated normal
    kept = ndtr(mu / sigma)  # P(mu' >= 0)
    return np.where(mf <= 0, 1.0, np.minimum(above / kept, 1.0))


def min_friction(points, normals, *, chunk: int = 4096):
    """Smallest friction coefficient at which each grasp is force-closure.

    Parameters
    ----------
    points : (..., m, 2) float
        Contact points.
    normals : (..., m, 2) float
        Inward normals, any positive length.
    chunk : int
        Grasps evaluated at once (memory bound).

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
    values are the positive real roots of those polynomials (closed form, Newton-polished,
    merged when closer than ``1e-8`` relative, so that no test point lies next to a root);
    with ``0 = b_0 < b_1 < ... < b_n`` those values, the verdict is constant on each open
    interval, and the result is the left end ``b_i`` of the first interval whose midpoint
    (``2 b_n + 1`` for the last) is force-closure, found by a bisection over ``i`` that
    evaluates the exact test on all grasps at once (about ``log2(3 C(2 m, 3))`` rounds). Every
    verdict in it is exact (0 is returned exactly when the grasp is frictionless form
    closure); the breakpoints are floating-point roots, so a positive result is within
    rounding of the true threshold, and a grasp that is force-closure for every ``mu > 0``
    may return a value within rounding of 0 rather than 0.

    Examples
    --------
    >>> float(min_friction([[1, 0], [0, 1]], [[-1, 0], [0, -1]]))
    1.0
    """
    chunk = _as_chunk(chunk)
    p, n = _as_contacts(points, normals)
    batch = p.shape[:-2]
    m = p.shape[-2]
    k = int(np.prod(batch, dtype=np.int64))
    p = p.reshape(k, m, 2)
    n = n.reshape(k, m, 2)
    out = np.full(k, np.inf)
    if m < 2 or k == 0:
        return out.reshape(batch)
    for s in range(0, k, chunk):
        out[s : s + chunk] = _min_friction_chunk(p[s : s + chunk], n[s : s + chunk])
    return out.reshape(batch)


def _verdicts_at(p, n, c, mu):
    """Exact verdicts of validated ``(K, m, 2)`` contacts at ``mu`` (scalar or ``(K,)``).

    ``c (K, 2)``: each grasp's reference point (the frame of the tolerance path; the exact
    path works in a frame of its own near each grasp).
    """
    mu_f = np.broadcast_to(np.asarray(mu, dtype=float), p.shape[:1])
    return _decide_batch(p, n, mu_f, c, 1.0, "exact", CHUNK)


@_quiet
def _min_friction_chunk(p, n):
    k = p.shape[0]
    out = np.full(k, np.inf)
    c = p.mean(axis=1)
    at0 = _verdicts_at(p, n, c, 0.0)
    out[at0] = 0.0
    rest = np.flatnonzero(~at0)
    if not rest.size:
        return out
    # the polynomials in mu only propose breakpoints: centred points keep them accurate
    pv, n, c = p[rest], n[rest], c[rest]
    p = pv - c[:, None, :]
    ntrip = len(_plane_indices(p.shape[1])[0]) * 4 + len(_plane_indices(p.shape[1])[1]) * 8
    step = max(1, _WORK // ntrip)  # grasps per block of polynomials (small temporaries)
    roots = np.empty((rest.size, 3 * ntrip))
    for s in range(0, rest.size, step):
        coef = _friction_coefficients(p[s : s + step], n[s : s + step])
        roots[s : s + step] = _poly_roots(coef.reshape(-1, 4)).reshape(-1, 3 * ntrip)
    b = np.sort(np.concatenate([np.zeros((rest.size, 1)), roots], axis=1), axis=1)
    # merge breakpoints closer than 1e-8 (relative): no test point falls next to a root, where
    # a determinant is within its tolerance of zero
    with np.errstate(invalid="ignore"):  # inf - inf past the last root
        close = np.diff(b, axis=1) <= 1e-8 * b[:, :-1] + 1e-12
    if close.any():
        b[:, 1:][close] = np.inf
        b.sort(axis=1)
    cnt = np.isfinite(b).sum(1) - 1  # index of the largest breakpoint b_n
    rows = np.arange(rest.size)
    last = b[rows, cnt]
    nxt = np.concatenate([b[:, 1:], np.full((rest.size, 1), np.inf)], axis=1)
    tests = np.where(np.isfinite(nxt), (b + nxt) / 2, np.inf)
    tests[rows, cnt] = 2 * last + 1
    ok = _verdicts_at(pv, n, c, tests[rows, cnt])
    lo = np.zeros(rest.size, dtype=np.int64)
    hi = cnt.copy()
    act = np.flatnonzero(ok & (lo < hi))
    while act.size:
        mid = (lo[act] + hi[act]) // 2
        fc = _verdicts_at(pv[act], n[act], c[act], tests[act, mid])
        hi[act] = np.where(fc, mid, hi[act])
        lo[act] = np.where(fc, lo[act], mid + 1)
        act = act[lo[act] < hi[act]]
    out[rest[ok]] = b[rows[ok], lo[ok]]
    return out


# --------------------------------------------------------------------------------------------
# resists: Proposition 1 (equilibrium against a given external wrench)
# --------------------------------------------------------------------------------------------


def _icross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _idot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _in_cone(w, v):
    """Is ``v`` in the closed convex cone of the vectors ``w``? Exact (integers, Fractions).

    ``w``: ``n`` 3-tuples of Python integers; ``v``: a 3-tuple of Fractions. Farkas: ``v`` is
    in the cone iff no plane through two generators with every generator on one closed side
    has ``v`` strictly on the other (rank 3); in rank 2 and 1 the same inside the span.
    """
    if not any(v):
        return True
    facets = []
    plane = None
    rank3 = False
    for a, b in combinations(range(len(w)), 2):
        u = _icross(w[a], w[b])
        if not any(u):
            continue
        plane = u if plane is None else plane
        d = [_idot(u, x) for x in w]
        pos, neg = any(x > 0 for x in d), any(x < 0 for x in d)
        rank3 |= pos or neg
        facets.append((u, pos, neg))
    if rank3:
        for u, pos, neg in facets:
            if pos == neg:  # both sides (not a facet) or all in the plane (impossible)
                continue
            if (1 if pos else -1) * _idot(u, v) < 0:
                return False
        return True
    if plane is not None:  # rank 2: a planar cone in the plane with normal ``plane``
        if _idot(plane, v) != 0:
            return False
        for c in range(len(w)):
            g = _icross(plane, w[c])
            d = [_idot(g, x) for x in w]
            pos, neg = any(x > 0 for x in d), any(x < 0 for x in d)
            if pos and neg:
                continue
            gv = _idot(g, v)
            if (not neg and gv < 0) or (not pos and gv > 0):
                return False
        return True
    # rank 1 (or 0): every generator is a multiple of one of them
    base = next((x for x in w if any(x)), None)
    if base is None or any(_icross(base, v)):
        return False
    return any(_idot(x, base) < 0 for x in w) or _idot(v, base) >= 0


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
    p, n, mu_b, c, rho, batch, m = _validated(points, normals, mu, center, torque_scale)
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
    ints = IntWrenches(pb, nb, mb, group=m)
    fc, fr = Fraction(float(c[0])), Fraction(float(c[1]))
    rr = Fraction(rho)
    out = np.zeros(len(pb), dtype=bool)
    for q in range(len(pb)):
        wq = ints.rows(np.arange(q * m, (q + 1) * m))
        gens = [tuple(wq[i, e]) for i in range(m) for e in range(2)]
        fx, fy, tau = (Fraction(float(x)) for x in -vb[q])
        # the wrench in the frame of the origin (unit torque scale), like the generators
        out[q] = _in_cone(gens, (fx, fy, rr * tau + fc * fy - fr * fx))
    return out.reshape(full)
