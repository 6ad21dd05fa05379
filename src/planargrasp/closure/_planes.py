"""The L1 margin planes of a shared contact set (:class:`PlaneTables`) and indexed margins."""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cache
from itertools import combinations

import numpy as np

from planargrasp.closure._batch import _as_chunk
from planargrasp.closure._epsilon import (
    MIN_MARGIN,
    ORIENT_RTOL,
    _epsilon_chunk,
    _plane_arrays,
    _plane_indices,
    _plane_set,
    _plane_value,
    _positive,
    _support,
    _value,
)
from planargrasp.closure._kernel import (
    compiled_margin_tables,
    contact_reach,
    indexed_margins,
    pair_bounds,
    tabled_l1,
)
from planargrasp.closure._table import ContactTable, _as_indices, _rows_to_w, force_closure_indices
from planargrasp.closure._wrenches import _WORK, CHUNK, Norm, _quiet
from planargrasp.errors import InputError

#: Largest size in bytes of one margin table of :func:`epsilon_indices` (pair planes against
#: every contact, triple planes, triple planes against every contact); a table that would be
#: larger is not built and its part is computed per candidate instead.
EPS_TABLE_BYTES = 256 * 2**20

#: Below this many contact pairs the epsilon tables are always built (they cost little); above
#: it only when a call's candidates touch at least an eighth of the pairs (a sampled search
#: over many contacts scores a few sets, and building tables for all pairs would dominate).
EPS_TABLE_MIN_PAIRS = 200_000


@dataclass(frozen=True, eq=False)
class PlaneTables:
    """The L1 margin planes of every contact pair and triple of a :class:`ContactTable`.

    Built once per table and finger-count class by :func:`plane_tables` (cached in the
    table); read by :func:`epsilon_indices` and by the pruned search
    (:mod:`planargrasp.search`), whose bounds must be the kernel's own numbers. Every array
    is read-only; a table that would exceed :data:`EPS_TABLE_BYTES` is ``None`` (its part is
    then computed per candidate).

    A plane of a contact pair ``i < j`` (index :meth:`pair_id`) is spanned by three of the
    pair's four primitive wrenches; a plane of a triple ``i < j < k`` by one wrench of each.
    Each plane is stored as its oriented normal ``su`` (3 components), its L1 length ``nu``
    and its own value ``max_w (su . w) / nu`` over the wrenches of its contacts. The value
    of the plane for a larger contact set is ``max(own, reach)`` over the other contacts'
    reaches ``max(su . w_c1, su . w_c2) / nu``; the kernel's epsilon of a set is the least
    value over its planes.

    Attributes
    ----------
    contacts : int
        Contacts ``N`` of the table.
    unit_wrench : (7, N) float
        The table's unit primitive wrenches (``f1x, f1y, t1, f2x, f2y, t2, M``).
    c2, c3 : (N,) int
        ``C(j, 2)`` and ``C(k, 3)``: pair ``i < j`` has index ``i + c2[j]``, triple
        ``i < j < k`` index ``i + c2[j] + c3[k]`` (colexicographic).
    pair : (P, 20) float or None
        Per pair, its 4 planes as columns ``su_x (4), su_y (4), su_t (4), nu (4), own (4)``.
    pair_own : (P, 4) float or None
        The own values (columns 16-19 of ``pair``, contiguous).
    pair_amb : (P, 4) bool or None
        Planes within rounding of the origin (``ORIENT_RTOL``), whose other orientation is
        evaluated too.
    pair_amb_any : (P,) bool or None
        Pairs with such a plane (``None`` when there is none).
    pair_reach : (P * N, 4) float or None
        Reach of every contact on every pair plane (row ``pair * N + contact``; ``m >= 4``).
    triple : (T * 40,) float or None
        Per triple, its 8 planes as ``pair`` (flattened rows of 40; ``m >= 4``).
    triple_own : (T, 8) float or None
    triple_amb : (T, 8) bool or None
    triple_amb_any : (T,) bool or None
    triple_reach : (T * N * 8,) float or None
        Reach of every contact on every triple plane.
    triple_bound : (T * N,) float32 or None
        ``min_s max(own_s, reach_s)`` of each (triple, other contact), rounded down: a lower
        bound of the triple's planes given one more contact.
    """

    contacts: int
    unit_wrench: np.ndarray
    c2: np.ndarray
    c3: np.ndarray
    pair: np.ndarray | None = None
    pair_own: np.ndarray | None = None
    pair_amb: np.ndarray | None = None
    pair_amb_any: np.ndarray | None = None
    pair_reach: np.ndarray | None = None
    triple: np.ndarray | None = None
    triple_own: np.ndarray | None = None
    triple_amb: np.ndarray | None = None
    triple_amb_any: np.ndarray | None = None
    triple_reach: np.ndarray | None = None
    triple_bound: np.ndarray | None = None

    @classmethod
    def empty(cls, n: int, unit_wrench) -> PlaneTables:
        """Tables of ``n`` contacts with no plane table built (every part per candidate)."""
        ar = np.arange(n, dtype=np.int64)
        c2, c3 = ar * (ar - 1) // 2, ar * (ar - 1) * (ar - 2) // 6
        for a in (c2, c3):
            a.setflags(write=False)
        return cls(n, unit_wrench, c2, c3)

    @staticmethod
    def pair_id(i, j):
        """Index of the contact pair ``i < j`` (colexicographic; arrays broadcast)."""
        return _pair_id(i, j)

    def reach(self, pid, c):
        """Reach values ``(K, 4)`` of contacts ``c (K,)`` on the planes of pairs ``pid (K,)``."""
        if self.pair_reach is not None:
            return self.pair_reach[pid * self.contacts + c]
        g = self.pair[pid]
        su = (g[:, 0:4], g[:, 4:8], g[:, 8:12])
        w = tuple(x[c, None] for x in self.unit_wrench[:6])
        return _reach(su, g[:, 12:16], w)

    def bound_keep(self, idx, thr):
        """Which sets ``idx (K, m)`` (sorted, distinct) have a pair-plane bound ``>= thr``.

        The bound of the pruned search: the least over the set's pairs of the least of
        their four plane values over the set. Computed compiled when the compiled kernel is
        in use (:func:`planargrasp.closure._kernel.pair_bounds`: the same plane values);
        None on the numpy kernel, whose search computes it from its prefixes instead.
        """
        return pair_bounds(self, idx, thr)

    def reach_block(self, rows, out):
        """Reach of every contact on the pair planes ``rows (B, 20)``: ``out (B, N, 4)``."""
        su = tuple(np.ascontiguousarray(rows[:, x * 4 : (x + 1) * 4]) for x in range(3))
        _contact_reach(su, np.ascontiguousarray(rows[:, 12:16]), self.unit_wrench, out)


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
    """``max(su.w_c1, su.w_c2) / nu`` for planes ``(B, S)`` and every contact: ``out (B, C, S)``.

    Compiled when the compiled kernel takes it (:func:`planargrasp.closure._kernel.contact_reach`:
    the same floats).
    """
    if not contact_reach(su, nu, ue, out):
        _contact_reach_numpy(su, nu, ue, out)


def _contact_reach_numpy(su, nu, ue, out):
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
    whole = tuple(rows[:, x * s : (x + 1) * s] for x in range(4))
    if contact_reach(whole[:3], whole[3], ue, out):  # the whole table in one compiled pass
        return out.reshape(nb * nn, s)
    step = max(1, (1 << 14) // (s * nn))
    for b in range(0, nb, step):
        r = rows[b : b + step]
        su = tuple(np.ascontiguousarray(r[:, x * s : (x + 1) * s]) for x in range(3))
        _contact_reach_numpy(su, np.ascontiguousarray(r[:, 3 * s : 4 * s]), ue, out[b : b + step])
    return out.reshape(nb * nn, s)


def plane_tables(table: ContactTable, m: int) -> PlaneTables:
    """Return the :class:`PlaneTables` of a table for ``m``-finger sets (cached in the table).

    Pair and triple tables with the other contacts' reach are built for ``m >= 4`` only
    (``m = 3`` candidates are the triples themselves); a table over :data:`EPS_TABLE_BYTES`
    is left out (``None``), and so are the triple tables when the compiled kernel computes
    the margins (:func:`~planargrasp.closure._kernel.compiled_margin_tables`: it reads the
    pair rows only).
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
    if m >= 4 and ntri * 320 <= EPS_TABLE_BYTES and not compiled_margin_tables(m):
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
        v.setflags(write=False)
    got = replace(PlaneTables.empty(nn, ue), **got)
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
        # few candidates over many contacts: their own planes, no shared tables
        tabs = PlaneTables.empty(nn, table.unit_wrench)
    else:
        tabs = plane_tables(table, m)
    if m >= 4:  # compiled: from the tables, or every plane of the gathered wrenches
        got = tabled_l1(tabs, idx, ORIENT_RTOL)
        if got is None and tabs.pair is None:
            got = indexed_margins(table.unit_wrench, idx, "l1", _plane_arrays(m), ORIENT_RTOL,
                                  MIN_MARGIN)  # fmt: skip
        if got is not None:
            return got
    ue = table.unit_wrench
    best = np.full(k, np.inf)
    cols = None if tabs.pair_reach is not None and tabs.triple is not None else _columns(ue, idx)
    we = None
    pair_rows = tabs.pair
    if pair_rows is not None:
        pids = idx[:, pp[:, 0]] + tabs.c2[idx[:, pp[:, 1]]]  # (K, P)
    reach = tabs.pair_reach
    if reach is not None:
        v = np.take(tabs.pair_own, pids.ravel(), axis=0).reshape(k, -1)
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
    if tabs.pair_amb_any is not None and pair_rows is not None:
        kk, pq = np.nonzero(tabs.pair_amb_any[pids])  # (candidate, pair) with such a plane
        if kk.size:
            pid = pids[kk, pq]
            fk, sl = np.nonzero(tabs.pair_amb[pid])
            kk, g = kk[fk], pair_rows[pid[fk]]
            at = np.arange(len(kk))
            su = (g[at, sl], g[at, 4 + sl], g[at, 8 + sl])
            _flipped(best, kk, su, g[at, 12 + sl], ue, idx)
    if m >= 3:
        if tabs.triple is not None:
            tids = pids[:, t_pair] + tabs.c3[idx[:, tp[:, 2]]]  # (K, T)
            _triple_planes_pruned(tabs, idx, tids, best)
            if tabs.triple_amb_any is not None:
                kk, tq = np.nonzero(tabs.triple_amb_any[tids])
                if kk.size:
                    tid = tids[kk, tq]
                    fk, sl = np.nonzero(tabs.triple_amb[tid])
                    kk, base = kk[fk], tid[fk] * 40 + sl
                    rows = tabs.triple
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
    nn = tabs.contacts
    nt = tids.shape[1]
    bound = tabs.triple_bound
    if bound is not None and m > 3:
        _triple_groups_pruned(tabs, idx, tids, best)
        return
    own = np.take(tabs.triple_own, tids.ravel(), axis=0)  # (K * T, 8)
    flat = np.flatnonzero(own.reshape(k, nt * 8) < best[:, None])
    if not flat.size:
        return
    ct, s = flat >> 3, flat & 7  # (candidate, triple) index and plane
    val = own.reshape(-1)[flat]
    other = idx[:, _group_positions(m)[4]].reshape(k * nt, m - 3)  # (K * T, m - 3)
    reach = tabs.triple_reach
    if reach is not None:
        rows = (tids.reshape(-1, 1) * nn + other) * 8  # (K * T, m - 3) row starts
        rows = np.take(rows, ct, axis=0)
        for o in range(m - 3):
            np.maximum(val, reach[rows[:, o] + s], out=val)
    else:
        planes = tabs.triple
        base = tids.reshape(-1)[ct] * 40 + s
        su = (planes[base], planes[base + 8], planes[base + 16])
        nu = planes[base + 24]
        ue = tabs.unit_wrench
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
    nn = tabs.contacts
    nt = tids.shape[1]
    other = idx[:, _group_positions(m)[4]]  # (K, T, m - 3)
    rows = tids[:, :, None] * nn + other  # rows of the (T * N, 8) tables
    bound = tabs.triple_bound
    lb = bound[rows[:, :, 0]]
    for o in range(1, m - 3):
        np.maximum(lb, bound[rows[:, :, o]], out=lb)
    ct = np.flatnonzero(lb < best[:, None])
    if not ct.size:
        return
    reach = tabs.triple_reach.reshape(-1, 8)
    v = np.take(tabs.triple_own, tids.reshape(-1)[ct], axis=0)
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


def _compiled_rows(table, idx, good, out):
    """L1 margins of the rows ``good`` into ``out`` on the compiled kernel; False on numpy.

    For ``m <= 3`` the compiled plain computation on the gathered unit wrenches beats the
    plane tables (the same floats: the tables hold the plain path's numbers).
    """
    rows = np.flatnonzero(good)
    m = idx.shape[1]
    for b in range(0, max(rows.size, 1), CHUNK):
        sub = idx[rows[b : b + CHUNK]]  # gathered compiled (the same floats)
        got = indexed_margins(table.unit_wrench, sub, "l1", _plane_arrays(m), ORIENT_RTOL,
                              MIN_MARGIN)  # fmt: skip
        if got is None:
            return False
        out[rows[b : b + CHUNK]] = got
    return True


@_quiet
def epsilon_indices(
    table: ContactTable,
    indices,
    *,
    norm: Norm = "l1",
    verdicts=None,
    chunk: int = CHUNK,
    validate: bool = True,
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
    validate : bool, default True
        ``False`` trusts ``indices`` as :func:`force_closure_indices` does.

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
    idx = _as_indices(table, indices, validate)
    k, m = idx.shape
    if verdicts is None:
        fc_all = force_closure_indices(table, idx, chunk=chunk, validate=False)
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
        if m <= 3 and _compiled_rows(table, idx, good, out):
            good = np.zeros(k, dtype=bool)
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
