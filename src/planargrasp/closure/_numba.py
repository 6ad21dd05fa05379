"""The compiled float filter of the exact test (numba; imported only when the kernel is used).

Each kernel evaluates the same determinants as the numpy path, with the same floating-point
operations in the same order and the same rigorous error bound (:data:`DET_RTOL`), compiled
**without** ``fastmath`` (the bound assumes IEEE rounding of every operation, no reassociation).
It returns one state per grasp: 0 (the known signs settle "not force-closure"), 1 (they settle
"force-closure") or 2 (undecided: some sign the bound cannot separate from zero matters). The
caller sends the undecided grasps to the numpy path, whose exact integer fallback decides them,
so the verdicts are those of the numpy path bit for bit.

Sign bookkeeping: wrench ``2 q + e`` is edge ``e`` of position ``q``. A slot (a pair of wrenches
``a < b``) collects the signs of ``det(w_a, w_b, w_x)`` over the other wrenches ``x``; slot
``(a, b)`` is bit ``b`` of ``pos[a]``, ``neg[a]`` and ``unk[a]`` (``2 m <= 64``). A determinant
``d = det(w_a, w_b, w_c)``, ``a < b < c``, is seen as ``+d`` by slot ``(a, b)``, ``-d`` by
``(a, c)`` and ``+d`` by ``(b, c)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from planargrasp.closure._wrenches import _SAFE_HI, _SAFE_LO, DET_RTOL


@njit(cache=True, nogil=True, inline="always")
def _code(d, tol, exempt):
    """Sign code of a determinant: 1 positive, 2 negative, 4 unknown, 0 known zero."""
    hi = d > tol
    lo = d < -tol
    return np.int64(hi) | (np.int64(lo) << 1) | (np.int64(not (hi or lo or exempt)) << 2)


@njit(cache=True, nogil=True, inline="always")
def _slots_state(dc, init, slot_t, slot_f):
    """Return 0 / 1 / 2 (settled false, settled true, undecided) from the determinant codes.

    Slot ``s`` collects ``init[s]`` and the codes ``dc[slot_t[s, x]]``, swapped (positive and
    negative exchanged) where ``slot_f[s, x]`` is 1. A slot with one known sign and no unknown
    fails the grasp; one with an unknown and not both signs leaves it undecided.
    """
    bad = 0
    opn = 0
    anyb = 0
    for s in range(slot_t.shape[0]):
        acc = init[s]
        for x in range(slot_t.shape[1]):
            c = dc[slot_t[s, x]]
            f = slot_f[s, x]
            sw = ((c & 1) << 1) | ((c >> 1) & 1) | (c & 4)
            acc |= c + (sw - c) * f
        one = (acc ^ (acc >> 1)) & 1
        both = acc & (acc >> 1) & 1
        unk = (acc >> 2) & 1
        bad |= one & (1 - unk)
        opn |= unk & (1 - both)
        anyb |= acc & 3
    if bad != 0:
        return 0
    if opn != 0:
        return 2
    return 1 if anyb != 0 else 0


@njit(cache=True, nogil=True, inline="always")
def _grasp_wrenches(p, n, muv, g, m, w, mag):
    """Fill ``w (2 m, 3)`` and ``mag (m,)`` for grasp ``g``, in the frame of its first contact.

    The operations of :func:`~planargrasp.closure._batch._chunk_wrenches` (``c = None``).
    """
    x0, y0 = p[g, 0, 0], p[g, 0, 1]
    rho = 0.0
    for q in range(m):
        ax = abs(p[g, q, 0] - x0)
        ay = abs(p[g, q, 1] - y0)
        if ax > rho or ax != ax:
            rho = ax
        if ay > rho or ay != ay:
            rho = ay
    if not (rho >= _SAFE_LO and rho <= _SAFE_HI):
        rho = 1.0
    for q in range(m):
        nx, ny = n[g, q, 0], n[g, q, 1]
        rx, ry = p[g, q, 0] - x0, p[g, q, 1] - y0
        tx, ty = -ny, nx
        f1x, f1y = nx + muv * tx, ny + muv * ty
        f2x, f2y = nx - muv * tx, ny - muv * ty
        w[2 * q, 0], w[2 * q, 1] = f1x, f1y
        w[2 * q, 2] = (rx * f1y - ry * f1x) / rho
        w[2 * q + 1, 0], w[2 * q + 1, 1] = f2x, f2y
        w[2 * q + 1, 2] = (rx * f2y - ry * f2x) / rho
        anx, any_ = abs(nx), abs(ny)
        fxa, fya = anx + muv * any_, any_ + muv * anx
        tm = (abs(rx) * fya + abs(ry) * fxa) / rho
        mg = fxa if fxa >= fya else fya
        if fxa != fxa or fya != fya:
            mg = np.nan
        if tm > mg or tm != tm:
            mg = tm
        mag[q] = mg if (mg >= _SAFE_LO and mg <= _SAFE_HI) else np.inf


@njit(cache=True, nogil=True, inline="always")
def _batch_dets(w, mag, tol_c, nw, dv, tv):
    """Put every ``det(w_a, w_b, w_c)``, ``a < b < c``, of a grasp in ``dv``, its bound in ``tv``.

    Numbered in the order of these loops; the bound is the numpy path's product
    ``(DET_RTOL M_i M_j) M_x`` of the contacts ``tol_c[t]``.
    """
    t = 0
    for a in range(nw):
        for b in range(a + 1, nw):
            u0 = w[a, 1] * w[b, 2] - w[a, 2] * w[b, 1]
            u1 = w[a, 2] * w[b, 0] - w[a, 0] * w[b, 2]
            u2 = w[a, 0] * w[b, 1] - w[a, 1] * w[b, 0]
            for c in range(b + 1, nw):
                tv[t] = DET_RTOL * mag[tol_c[t, 0]] * mag[tol_c[t, 1]] * mag[tol_c[t, 2]]
                dv[t] = u0 * w[c, 0] + u1 * w[c, 1] + u2 * w[c, 2]
                t += 1


@njit(cache=True, nogil=True, inline="always")
def _triple_dets(idx, g, nn, pair_rows, pair_tol, wrench, dv, tv):
    """Put the triple determinants of candidate ``g`` in ``dv``, their bounds in ``tv``.

    For each position triple ``p < q < r``, the cross products of pair ``(p, q)``'s edges
    (the table's ``pair_rows``, ``pair_u.T``) against ``r``'s two edges, as
    ``_table._indexed_triples`` computes them: ``tri_at`` order of ``_kernel._tables``.
    """
    m = idx.shape[1]
    tt = 0
    for p in range(m):
        for q in range(p + 1, m):
            ij = idx[g, p] * nn + idx[g, q]
            for r in range(q + 1, m):
                kk = idx[g, r]
                _eight_dets(pair_rows, ij, wrench, kk, dv, tt)
                tv[tt : tt + 8] = pair_tol[ij] * wrench[6, kk]
                tt += 8


@njit(cache=True, nogil=True, inline="always")
def _eight_dets(pair_rows, ij, wrench, kk, dv, at):
    """Put ``det(i_a, j_b, k_c)`` of pair ``ij = i * N + j`` and contact ``kk`` in ``dv[at:]``.

    Entry ``at + 4 a + 2 b + c``: the cross product of the pair's edges ``a, b`` (the
    table's ``pair_rows``) dotted with edge ``c`` of ``kk``, as ``_table._indexed_triples``.
    """
    for a in range(2):
        for b in range(2):
            o = 3 * (2 * a + b)
            u0, u1, u2 = pair_rows[ij, o], pair_rows[ij, o + 1], pair_rows[ij, o + 2]
            for c in range(2):
                e = 3 * c
                d = u0 * wrench[e, kk] + u1 * wrench[e + 1, kk]
                dv[at + 4 * a + 2 * b + c] = d + u2 * wrench[e + 2, kk]


@njit(cache=True, nogil=True)
def batch_states(p, n, mu, tol_c, same, slot_t, slot_f, out):
    """Filter states (see the module) of grasps ``p, n (K, m, 2)``, ``mu (K,)`` into ``out``.

    ``tol_c (T, 3)``: the contacts whose magnitudes make the bound of determinant ``t``, in
    the order of the numpy path's products; ``same (T,)``: 1 where two of its wrenches are
    edges of one contact (exactly zero when ``mu = 0``); ``slot_t, slot_f``: see
    :func:`_slots_state`. Determinants are numbered in the order of the loops below.
    """
    k, m = p.shape[0], p.shape[1]
    nw = 2 * m
    w = np.empty((nw, 3))
    mag = np.empty(m)
    nd = tol_c.shape[0]
    dc = np.empty(nd, np.int64)
    dv, tv = np.empty(nd), np.empty(nd)
    init = np.zeros(slot_t.shape[0], np.int64)
    for g in range(k):
        muv = mu[g]
        frictionless = muv == 0.0
        _grasp_wrenches(p, n, muv, g, m, w, mag)
        _batch_dets(w, mag, tol_c, nw, dv, tv)
        for t in range(nd):
            dc[t] = _code(dv[t], tv[t], frictionless and same[t] != 0)
        out[g] = _slots_state(dc, init, slot_t, slot_f)


@njit(cache=True, nogil=True)
def indexed_states(idx, nn, pair_code, pair_rows, pair_tol, wrench, tabs, out):
    """Filter states of the candidates ``idx (K, m)`` (sorted rows) of a contact table.

    The pair codes of the table are exact and go into the slots as they are; the triple
    determinants are evaluated from the table's cross products ``pair_rows`` (``pair_u.T``)
    and wrenches (:func:`_triple_dets`). ``tabs = (ndet, slot_t, slot_f, pair_slot,
    tri_at)``: the number of determinants, ``pair_slot (P, 6)`` the slots of the bits of
    each position pair's code (four cross pairs, two self pairs), ``tri_at`` the number of
    each triple determinant in the order of :func:`_triple_dets`.
    """
    ndet, slot_t, slot_f, pair_slot, tri_at = tabs
    k, m = idx.shape[0], idx.shape[1]
    dc = np.zeros(ndet, np.int64)
    dv, tv = np.empty(tri_at.shape[0]), np.empty(tri_at.shape[0])
    init = np.empty(slot_t.shape[0], np.int64)
    for g in range(k):
        init[:] = 0
        pn = 0
        for p in range(m):
            for q in range(p + 1, m):
                code = np.int64(pair_code[idx[g, p] * nn + idx[g, q]])
                for z in range(6):
                    init[pair_slot[pn, z]] |= (code >> (2 * z)) & 3
                pn += 1
        _triple_dets(idx, g, nn, pair_rows, pair_tol, wrench, dv, tv)
        for tt in range(tri_at.shape[0]):
            dc[tri_at[tt]] = _code(dv[tt], tv[tt], False)
        out[g] = _slots_state(dc, init, slot_t, slot_f)


@njit(cache=True, nogil=True, inline="always")
def _mask_state(sp, sn, su):
    """Return the state of :func:`_slots_state` from the slot bit masks (bit ``s``: slot ``s``)."""
    bad = (sp ^ sn) & ~su
    opn = su & ~(sp & sn)
    if bad != 0:
        return 0
    if opn != 0:
        return 2
    return 1 if (sp | sn) != 0 else 0


@njit(cache=True, nogil=True)
def batch_states_masked(p, n, mu, tol_c, same, msame, mswap, out):
    """:func:`batch_states` with the slots as bits of three integers (``C(2 m, 2) <= 63``).

    ``msame[t]`` has the bits of the slots that see determinant ``t`` with its sign,
    ``mswap[t]`` the bit of the one that sees it swapped; the same determinants with the
    same operations as :func:`batch_states`, so the same states, without the slot loop.
    """
    k, m = p.shape[0], p.shape[1]
    nw = 2 * m
    w = np.empty((nw, 3))
    mag = np.empty(m)
    nd = tol_c.shape[0]
    dv, tv = np.empty(nd), np.empty(nd)
    for g in range(k):
        muv = mu[g]
        free = np.int64(0) if muv == 0.0 else np.int64(-1)  # frictionless: exempt same-contact
        _grasp_wrenches(p, n, muv, g, m, w, mag)
        _batch_dets(w, mag, tol_c, nw, dv, tv)
        sp = np.int64(0)
        sn = np.int64(0)
        su = np.int64(0)
        for t in range(nd):
            hi = -np.int64(dv[t] > tv[t])
            lo = -np.int64(dv[t] < -tv[t])
            ms, mw = msame[t], mswap[t]
            sp |= (hi & ms) | (lo & mw)
            sn |= (lo & ms) | (hi & mw)
            unk = ~(hi | lo)
            if same[t] != 0:
                unk &= free
            su |= unk & (ms | mw)
        out[g] = _mask_state(sp, sn, su)


@njit(cache=True, nogil=True)
def indexed_states_masked(idx, nn, pair_code, pair_rows, pair_tol, wrench, tabs, out):
    """:func:`indexed_states` with the slots as bits of three integers (``C(2 m, 2) <= 63``).

    ``pair_rows = pair_u.T`` (each pair's cross products in one row); ``tabs = (pair_slot,
    tri_same, tri_swap)``: the slots of each position pair's code bits and the slot masks of
    each triple determinant (see :func:`batch_states_masked`), in the order of the loops.
    """
    pair_slot, tri_same, tri_swap = tabs
    k, m = idx.shape[0], idx.shape[1]
    dv, tv = np.empty(tri_same.shape[0]), np.empty(tri_same.shape[0])
    for g in range(k):
        sp = np.int64(0)
        sn = np.int64(0)
        pn = 0
        for p in range(m):
            for q in range(p + 1, m):
                code = np.int64(pair_code[idx[g, p] * nn + idx[g, q]])
                for z in range(6):
                    sl = pair_slot[pn, z]
                    sp |= ((code >> (2 * z)) & 1) << sl
                    sn |= ((code >> (2 * z + 1)) & 1) << sl
                pn += 1
        _triple_dets(idx, g, nn, pair_rows, pair_tol, wrench, dv, tv)
        su = np.int64(0)
        for tt in range(tri_same.shape[0]):
            hi = -np.int64(dv[tt] > tv[tt])
            lo = -np.int64(dv[tt] < -tv[tt])
            ms, mw = tri_same[tt], tri_swap[tt]
            sp |= (hi & ms) | (lo & mw)
            sn |= (lo & ms) | (hi & mw)
            su |= ~(hi | lo) & (ms | mw)
        out[g] = _mask_state(sp, sn, su)


@njit(cache=True, nogil=True)
def coded_states(idx, nn, pair_code, tt, tu, has_tu, out):
    """Filter states of the candidates ``idx (K, m)`` from the pair and triple code tables.

    ``pair_code (N * N,)`` uint16 and ``tt (N**3,)`` uint32 (``_table._triple_table``) with,
    when ``has_tu``, the unknown codes ``tu`` in the same layout: the slot masks of
    ``_codes._slot_masks`` and the rule of ``_codes._settled``, per candidate. 0: settled not
    force-closure, 1: settled force-closure, 2: undecided (some unknown sign matters).
    """
    k, m = idx.shape[0], idx.shape[1]
    if m == 4:
        _coded_states_4(idx, nn, pair_code, tt, tu, has_tu, out)
        return
    npair = m * (m - 1) // 2
    mk = np.zeros(npair + m, np.int64)
    uk = np.zeros(npair + m, np.int64)
    pid = np.zeros((m, m), np.int64)
    n = 0
    for p in range(m):
        for q in range(p + 1, m):
            pid[p, q] = n
            n += 1
    for g in range(k):
        mk[:] = 0
        uk[:] = 0
        for p in range(m):
            for q in range(p + 1, m):
                c = np.int64(pair_code[idx[g, p] * nn + idx[g, q]])
                mk[pid[p, q]] = c & 0xFF
                mk[npair + p] |= (c >> 8) & 3
                mk[npair + q] |= (c >> 10) & 3
        for p in range(m):
            for q in range(p + 1, m):
                ij = (idx[g, p] * nn + idx[g, q]) * nn
                for r in range(q + 1, m):
                    at = ij + idx[g, r]
                    c = np.int64(tt[at])
                    mk[pid[p, q]] |= c & 0xFF
                    mk[pid[p, r]] |= (c >> 8) & 0xFF
                    mk[pid[q, r]] |= (c >> 16) & 0xFF
                    if has_tu:
                        c = np.int64(tu[at])
                        uk[pid[p, q]] |= c & 0xFF
                        uk[pid[p, r]] |= (c >> 8) & 0xFF
                        uk[pid[q, r]] |= (c >> 16) & 0xFF
        bad = 0
        opn = 0
        anyb = 0
        for s in range(npair + m):
            a = mk[s]
            one = (a ^ (a >> 1)) & 0x55
            both = a & (a >> 1) & 0x55
            hu = uk[s] & 0x55
            bad |= one & ~hu
            opn |= hu & ~both
            anyb |= a
        out[g] = 0 if bad != 0 else (2 if opn != 0 else (1 if anyb != 0 else 0))


@njit(cache=True, nogil=True, inline="always")
def _pack3(c, s1, s2, s3):
    """Return the three 8-bit slot masks of a triple code, shifted to their pairs' bytes."""
    return ((c & 0xFF) << s1) | (((c >> 8) & 0xFF) << s2) | (((c >> 16) & 0xFF) << s3)


@njit(cache=True, nogil=True)
def _coded_states_4(idx, nn, pair_code, tt, tu, has_tu, out):
    """:func:`coded_states` for m = 4, every mask one byte of one integer.

    Pair ``n`` (of 01, 02, 03, 12, 13, 23) is byte ``n``; the self masks of the four
    positions are bits 48-55, two each: the same slots and rule, a few integer operations.
    """
    low = np.int64(0x55555555555555)  # bit 0 of every 2-bit slot, bits 0-55
    for g in range(idx.shape[0]):
        i0, i1, i2, i3 = idx[g, 0], idx[g, 1], idx[g, 2], idx[g, 3]
        a = np.int64(0)
        r = 0
        for i, j in ((i0, i1), (i0, i2), (i0, i3), (i1, i2), (i1, i3), (i2, i3)):
            c = np.int64(pair_code[i * nn + j])
            a |= (c & 0xFF) << (8 * r)
            r += 1
        # self masks: each pair code's bits 8-9 (its first contact), 10-11 (its second)
        c01 = np.int64(pair_code[i0 * nn + i1])
        c02 = np.int64(pair_code[i0 * nn + i2])
        c13 = np.int64(pair_code[i1 * nn + i3])
        c23 = np.int64(pair_code[i2 * nn + i3])
        c03 = np.int64(pair_code[i0 * nn + i3])
        c12 = np.int64(pair_code[i1 * nn + i2])
        s0 = ((c01 >> 8) | (c02 >> 8) | (c03 >> 8)) & 3
        s1 = ((c01 >> 10) | (c12 >> 8) | (c13 >> 8)) & 3
        s2 = ((c02 >> 10) | (c12 >> 10) | (c23 >> 8)) & 3
        s3 = ((c03 >> 10) | (c13 >> 10) | (c23 >> 10)) & 3
        a |= (s0 << 48) | (s1 << 50) | (s2 << 52) | (s3 << 54)
        # triples 012, 013, 023, 123: their pairs (pq, pr, qr) are bytes
        t012 = ((i0 * nn + i1) * nn) + i2
        t013 = ((i0 * nn + i1) * nn) + i3
        t023 = ((i0 * nn + i2) * nn) + i3
        t123 = ((i1 * nn + i2) * nn) + i3
        a |= _pack3(np.int64(tt[t012]), 0, 8, 24)
        a |= _pack3(np.int64(tt[t013]), 0, 16, 32)
        a |= _pack3(np.int64(tt[t023]), 8, 16, 40)
        a |= _pack3(np.int64(tt[t123]), 24, 32, 40)
        u = np.int64(0)
        if has_tu:
            u |= _pack3(np.int64(tu[t012]), 0, 8, 24)
            u |= _pack3(np.int64(tu[t013]), 0, 16, 32)
            u |= _pack3(np.int64(tu[t023]), 8, 16, 40)
            u |= _pack3(np.int64(tu[t123]), 24, 32, 40)
        one = (a ^ (a >> 1)) & low
        both = a & (a >> 1) & low
        hu = u & low
        if one & ~hu:
            out[g] = 0
        elif hu & ~both:
            out[g] = 2
        else:
            out[g] = 1 if a != 0 else 0


@njit(cache=True, nogil=True, inline="always")
def _swap2(b):
    """Flip a 2-bit sign code (``_wrenches._swap``)."""
    return ((b & 1) << 1) | (b >> 1)


@njit(cache=True, nogil=True)
def triple_codes(pair_rows, pair_tol, wrench, codes, unknown, some):
    """Fill the triple code table (``_table._triple_table``) compiled.

    ``some[0]``: whether some sign is unknown (``|d| <= tol``) anywhere.

    ``codes (N**3,)`` uint32: entry ``(i * N + j) * N + k`` holds the signs of the eight
    determinants of pair ``(i, j)``'s cross products ``pair_rows (N * N, 12)`` against
    ``k``'s wrenches, assembled as ``_codes._triple_code``; ``unknown`` the same layout,
    both bits of every unknown sign, for ``i <= j <= k`` (the entries a sorted candidate
    reads), zero elsewhere. The determinants are ``_indexed_triples``'s, with the same
    operations and bound (``pair_tol[i * N + j] * M_k``).
    """
    nn = wrench.shape[1]
    anyzero = False
    d = np.empty(8, np.int64)
    dv = np.empty(8)
    for i in range(nn):
        for j in range(nn):
            ij = i * nn + j
            tij = pair_tol[ij]
            for k in range(nn):
                t = tij * wrench[6, k]
                _eight_dets(pair_rows, ij, wrench, k, dv, 0)
                n0 = 0
                for x in range(8):
                    bits = np.int64(dv[x] > t) | (np.int64(dv[x] < -t) << 1)
                    d[x] = bits
                    n0 += bits == 0
                code = np.int64(0)
                for x in range(2):
                    for y in range(2):
                        s = 2 * (2 * x + y)
                        vij = d[4 * x + 2 * y] | d[4 * x + 2 * y + 1]
                        vik = _swap2(d[4 * x + y] | d[4 * x + 2 + y])
                        vjk = d[2 * x + y] | d[4 + 2 * x + y]
                        code |= (vij << s) | (vik << (8 + s)) | (vjk << (16 + s))
                at = ij * nn + k
                codes[at] = code
                unk = np.int64(0)
                if n0 and i <= j <= k:
                    for x in range(2):
                        for y in range(2):
                            s = 2 * (2 * x + y)
                            zij = (d[4 * x + 2 * y] == 0) | (d[4 * x + 2 * y + 1] == 0)
                            zik = (d[4 * x + y] == 0) | (d[4 * x + 2 + y] == 0)
                            zjk = (d[2 * x + y] == 0) | (d[4 + 2 * x + y] == 0)
                            unk |= (np.int64(zij) * 3) << s
                            unk |= (np.int64(zik) * 3) << (8 + s)
                            unk |= (np.int64(zjk) * 3) << (16 + s)
                unknown[at] = unk
                anyzero |= n0 > 0
    some[0] = anyzero
