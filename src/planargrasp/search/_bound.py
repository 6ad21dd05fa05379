"""The pruned walk: bounds on epsilon from the kernel's own plane values."""

from __future__ import annotations

import math

import numpy as np

from planargrasp import candidates, closure
from planargrasp.search._keepers import TopKeeper, set_keys


class PrunedSearch:
    """Contact sets of ``m`` of the table's contacts whose epsilon bound reaches a threshold.

    Parameters
    ----------
    table : ContactTable
        The kernel's table (:func:`planargrasp.closure.prepare`).
    m : int
        Fingers, ``>= 2``.
    block : int, optional
        Contacts per block of the group bounds (default: about ``N / 32``, at least 8).

    Notes
    -----
    :meth:`walk` yields candidate blocks; the caller decides them, shows the force-closure
    ones to a :class:`TopKeeper` and the walk reads the keeper's threshold as it goes. See the
    module docstring for why nothing skipped can be in the top.
    """

    def __init__(self, table, m: int, *, block: int | None = None):
        self.table = table
        self.m = m
        n = self.n = table.size
        tabs = self.tabs = closure.plane_tables(table, m)
        self.rows = tabs.pair
        self.ok = self.rows is not None and m >= 2 and n >= m
        if not self.ok:
            return
        self.own = tabs.pair_own
        self.reach_table = tabs.pair_reach
        self.ue = table.unit_wrench
        self.block = block or max(8, -(-n // 16))
        self.nb = -(-n // self.block)
        self.bm = self.suf = None
        self._comb = {}
        self.pruned = 0  # contact sets skipped by a bound

    def _block_tables(self):
        """Block maxima of every contact's reach on every pair plane (float32, rounded up)."""
        n, b, nb = self.n, self.block, self.nb
        npair = len(self.own)
        bm = np.empty((npair, nb, 4), dtype=np.float32)
        step = max(1, (1 << 16) // (4 * n))
        pad = nb * b - n
        for s in range(0, npair, step):
            r = self.rows[s : s + step]
            if self.reach_table is not None:
                reach = self.reach_table[s * n : (s + len(r)) * n].reshape(len(r), n, 4)
            else:
                reach = np.empty((len(r), n, 4))
                self.tabs.reach_block(r, reach)
            if pad:
                reach = np.concatenate([reach, np.full((len(r), pad, 4), -np.inf)], axis=1)
            bm[s : s + step] = _up32(reach.reshape(len(r), nb, b, 4).max(axis=2))
        self.bm = bm
        # suffix maxima over blocks: a bound for every contact from a block on
        self.suf = np.maximum.accumulate(bm[:, ::-1], axis=1)[:, ::-1].copy()

    def reaches(self, idx, thr):
        """Tell which sets ``idx (K, m)`` (sorted, distinct) have a bound ``>= thr``.

        The bound is ``min_p v_p(S)`` over the pair planes of each set, the kernel's own
        values: a set it rejects has an epsilon below ``thr``.
        """
        keep = np.ones(len(idx), dtype=bool)
        if thr <= 0 or not self.ok or idx.shape[1] < 2:
            return keep
        got = self.tabs.bound_keep(idx, thr)  # compiled, the same values
        if got is not None:
            self.pruned += len(idx) - int(got.sum())
            return got
        sel = np.arange(len(idx))
        m = idx.shape[1]
        for a in range(m):
            for b in range(a + 1, m):
                rows = idx[sel]
                pp = closure.PlaneTables.pair_id(rows[:, a], rows[:, b])
                val = self.own[pp]
                # a plane whose own value reaches thr cannot prune: only the others get reach
                low = np.flatnonzero(_min4(val) < thr)
                val, pp, rows = val[low], pp[low], rows[low]
                for o in range(m):
                    if o != a and o != b:
                        val = np.maximum(val, self._reach(pp, rows[:, o]))
                out = low[_min4(val) < thr]
                sel = np.delete(sel, out)
        keep[:] = False
        keep[sel] = True
        self.pruned += len(idx) - len(sel)
        return keep

    # -- plane values -----------------------------------------------------------------------

    def _reach(self, pid, c):
        """Reach values ``(K, 4)`` of contacts ``c (K,)`` on the planes of pairs ``pid (K,)``."""
        return self.tabs.reach(pid, c)

    def _below(self, lo, cnt, r):
        """Full sets under skipped children ``c`` in ``[lo, lo + cnt)`` needing ``r - 1`` more.

        ``sum_c C(n - 1 - c, r - 1) = C(n - lo, r) - C(n - lo - cnt, r)`` (hockey stick).
        """
        if not len(lo):
            return 0
        comb = self._comb.get(r)
        if comb is None:
            comb = self._comb[r] = np.array([math.comb(x, r) for x in range(self.n + 1)],
                                            dtype=np.float64)  # fmt: skip
        return int(round(float((comb[self.n - lo] - comb[self.n - lo - cnt]).sum())))

    # -- the walk ---------------------------------------------------------------------------

    def walk(self, keeper: TopKeeper, first=None, chunk: int = 65536):
        """Yield blocks ``(K, m)`` int64 of sorted contact sets whose bound reaches the threshold.

        Parameters
        ----------
        keeper : TopKeeper
            Its ``threshold`` is read before every step.
        first : sequence of int, optional
            Only the sets whose first contact is one of these (a worker's share).
        chunk : int
            Most sets per block.
        """
        n, m = self.n, self.m
        if self.bm is None:
            self._block_tables()
        firsts = range(n - m + 1) if first is None else first
        for i in firsts:
            q = np.array([[i]], dtype=np.int64)
            v = np.zeros((1, 0))
            pid = np.zeros((1, 0), dtype=np.int64)
            yield from self._level(q, v, pid, keeper, chunk)

    def _level(self, q, v, pid, keeper, chunk):
        """Extend prefixes ``q (K, t)`` (pair-plane values ``v (K, 4 P)``, pair ids ``pid``)."""
        n, m = self.n, self.m
        t = q.shape[1]
        final = t + 1 == m
        hi = n - (m - t - 1)  # the next contact lies in [last + 1, hi)
        last = q[:, -1]
        b = self.block
        thr = keeper.threshold
        # children per (prefix, block), then the blocks whose group bound reaches thr
        blo = (last + 1) // b
        nb = self.nb
        kk, bb = np.nonzero(np.arange(nb)[None, :] >= blo[:, None])
        lo = np.maximum(last[kk] + 1, bb * b)
        up = np.minimum(hi, (bb + 1) * b)
        cnt = up - lo
        live = cnt > 0
        kk, bb, lo, cnt = kk[live], bb[live], lo[live], cnt[live]
        if pid.shape[1] and thr > 0:
            tab = self.bm if final else self.suf
            g = np.full(len(kk), np.inf)
            for p in range(pid.shape[1]):
                val = np.maximum(v[kk, 4 * p : 4 * p + 4], tab[pid[kk, p], bb])
                np.minimum(g, _min4(val), out=g)
            ok = ~(g < thr)  # a NaN bound prunes nothing
            self.pruned += self._below(lo[~ok], cnt[~ok], m - t)
            kk, lo, cnt = kk[ok], lo[ok], cnt[ok]
        if not len(kk):
            return
        # expand in pieces of at most `chunk` children
        ends = np.cumsum(cnt)
        start = 0
        while start < len(kk):
            base = ends[start - 1] if start else 0
            stop = max(start + 1, int(np.searchsorted(ends, base + chunk, side="right")))
            sk, sl, sc = kk[start:stop], lo[start:stop], cnt[start:stop]
            start = stop
            par = np.repeat(sk, sc)
            off = np.arange(len(par)) - np.repeat(np.cumsum(sc) - sc, sc)
            c = np.repeat(sl, sc) + off
            if final:
                cq = self._final(q, v, pid, par, c, keeper.threshold)
                if len(cq):
                    yield cq
            else:
                cq, cv, cp = self._children(q, v, pid, par, c)
                yield from self._level(cq, cv, cp, keeper, chunk)

    def _final(self, q, v, pid, par, c, thr):
        """Return the full sets ``q[par] + [c]`` whose bound over every pair plane reaches thr.

        The pairs are tried one at a time, each on the sets the previous ones left.
        """
        t = q.shape[1]
        if thr <= 0:
            return np.concatenate([q[par], c[:, None]], axis=1)
        k0 = len(c)
        if closure.kernel_name() == "numba":  # compiled: every pair of each set at once
            cq = np.concatenate([q[par], c[:, None]], axis=1)
            keep = self.tabs.bound_keep(cq, thr)
            if keep is not None:
                self.pruned += k0 - int(keep.sum())
                return cq[keep]
        for p in range(pid.shape[1]):  # the parent's pairs with the reach of c
            pp = pid[par, p]
            val = _min4(np.maximum(v[par, 4 * p : 4 * p + 4], self._reach(pp, c)))
            keep = ~(val < thr)
            par, c = par[keep], c[keep]
        cq = np.concatenate([q[par], c[:, None]], axis=1)
        for a in range(t):  # the new pairs (q_a, c) with the other members
            pp = closure.PlaneTables.pair_id(cq[:, a], c)
            val = self.own[pp]
            low = np.flatnonzero(_min4(val) < thr)  # only these planes can prune
            val, pp, rows = val[low], pp[low], cq[low]
            for o in range(t):
                if o != a:
                    val = np.maximum(val, self._reach(pp, rows[:, o]))
            keep = np.ones(len(cq), dtype=bool)
            keep[low[_min4(val) < thr]] = False
            cq, c = cq[keep], c[keep]
        self.pruned += k0 - len(cq)
        return cq

    def _children(self, q, v, pid, par, c):
        """Prefixes ``q[par] + [c]`` with their pair-plane values and pair ids."""
        t = q.shape[1]
        cq = np.concatenate([q[par], c[:, None]], axis=1)
        cols_v, cols_p = [], []
        for p in range(pid.shape[1]):  # the parent's pairs gain the reach of c
            pp = pid[par, p]
            cols_v.append(np.maximum(v[par, 4 * p : 4 * p + 4], self._reach(pp, c)))
            cols_p.append(pp)
        for a in range(t):  # the new pairs (q_a, c) with the other members of the parent
            pp = closure.PlaneTables.pair_id(cq[:, a], c)
            val = self.own[pp]
            for o in range(t):
                if o != a:
                    val = np.maximum(val, self._reach(pp, cq[:, o]))
            cols_v.append(val)
            cols_p.append(pp)
        return cq, np.concatenate(cols_v, axis=1), np.stack(cols_p, axis=1)


def _min4(x: np.ndarray) -> np.ndarray:
    """Least of the four columns of ``x (K, 4)`` (faster than a reduction over a short axis)."""
    return np.minimum(np.minimum(x[:, 0], x[:, 1]), np.minimum(x[:, 2], x[:, 3]))


def _up32(x: np.ndarray) -> np.ndarray:
    """Round ``x`` to float32 upwards (an upper bound stays an upper bound)."""
    y = x.astype(np.float32)
    return np.where(y < x, np.nextafter(y, np.float32(np.inf)), y)


def seed_threshold(table, m, want, score, *, samples=20_000, rounds=3, rng=0,
                   return_sets=False):  # fmt: skip
    """Return a lower bound on the ``want``-th largest epsilon over all ``m``-sets.

    Scores a seeded random sample of sets, then improves its best ``min(want, 16)`` by
    replacing one finger at a time with every other contact (a few rounds of local search).
    Every set scored is a real candidate, so the ``want``-th largest epsilon among them can
    only be below the true one: a valid starting threshold for :class:`TopKeeper`.

    ``score(idx (K, m) sorted distinct) -> (idx', eps)`` decides the sets the way the search
    does (its filters, its kernel) and returns the force-closure ones with their epsilon.
    With ``return_sets=True`` returns ``(threshold, idx, eps)``: also the distinct sets scored.
    """
    n = table.size
    total = candidates.count_combinations(n, m)
    gen = np.random.default_rng(rng)
    sets = candidates.sample_combinations(n, m, min(samples, total), gen).astype(np.int64)
    idx, eps = score(sets)
    seen_idx, seen_eps = [idx], [eps]
    best = idx[np.argsort(-eps, kind="stable")[: min(want, 16)]]
    for _ in range(rounds):
        if not len(best):
            break
        trial = np.repeat(best, m * n, axis=0).reshape(len(best), m, n, m)
        trial[:, np.arange(m), :, np.arange(m)] = np.arange(n)[None, None, :]
        trial = np.sort(trial.reshape(-1, m), axis=1)
        trial = trial[(np.diff(trial, axis=1) > 0).all(axis=1)]
        idx, eps = score(trial)
        seen_idx.append(idx)
        seen_eps.append(eps)
        best = idx[np.argsort(-eps, kind="stable")[: min(want, 16)]]
    idx = np.concatenate(seen_idx)
    eps = np.concatenate(seen_eps)
    if not len(idx):
        return (0.0, idx, eps) if return_sets else 0.0
    _, first = np.unique(set_keys(idx, n), return_index=True)
    idx, eps = idx[first], eps[first]
    kth = 0.0 if len(eps) < want else float(np.partition(eps, len(eps) - want)[len(eps) - want])
    return (kth, idx, eps) if return_sets else kth
