"""Certified boxes of jaw placements: every placement both slid and turned holds.

A box ``[s_lo, s_hi] x [delta_lo, delta_hi]`` of the pads' lateral offset and closing angle
about a planned jaw grasp is certified when at **every** placement inside (the jaws turned by
``delta`` about the planned centre and slid by ``s`` along the turned pads, as the intervals of
:mod:`planargrasp.grippers._jaw_regions` move them) the grasp holds, with the same predicate
(:meth:`_Context.holds`).

Why finitely many lines decide a box
------------------------------------
With ``tau = tan(delta / 2)`` every polynomial whose sign decides the interval walk (the
structure of the candidates, the order of the candidates against a first touch, the opening,
the determinants of three wrench rows) is a polynomial ``P(s, tau)`` of degree at most **one**
in ``s``: the band lines ``v = +-w / 2 + s`` are linear in ``s``, the rotation involves ``tau``
only, a band point's ``u`` is linear in ``s`` over a denominator free of it, and in a wrench
row only the torque depends on ``s`` (linearly), so a determinant of three rows is linear in
it too. Its degree in ``tau`` is at most 18 (a determinant: three rows of degree 6).

So a zero curve of ``P = A(tau) + s B(tau)`` in the strip ``s_lo <= s <= s_hi`` is the graph
``s = -A / B`` over the taus where it is inside. Over a tau-interval containing no root of
``A + s_lo B`` or ``A + s_hi B`` (a curve crossing a side of the box, or the whole line
``P(., tau) = 0``) and no root of ``A_i B_j - A_j B_i`` with its crossing ``s`` in the strip
(two curves crossing), the curves in the strip are disjoint continuous graphs over the whole
interval: the cells of constant signs of the family (the regions between consecutive curves,
and the curves) each meet every line ``tau = const`` of the interval. The verdict is constant
on a cell when the family holds the polynomials of the first touches and contacts met there,
so the box holds when the interval walk over all of ``[s_lo, s_hi]`` holds at every critical
tau, at one tau between each two, and at the box's ends.

Which firsts and contacts occur is found as the walk goes: the family starts with the
structure polynomials (of every edge within reach of the box); the lines are walked, every
first touch and contact met at a decided placement of a line is noted, their order, opening
and determinant polynomials join the family, the critical taus are recomputed, and the new
lines walked, until no line meets a new one. Every cell of the final family meets a walked
line, where its touch was noted, so its verdict is that of the line's placement there.

Not every pair matters. At a placement the verdict hangs on the structure, the order against
each side's first, the opening of that pair of firsts and the determinants of its contacts
(its *groups*, :class:`_Family`); curves that never matter at one placement together are not
paired (where they cross, both cross the curve between their regions, which matters to each),
and a line contact is touched only on its tie curve (its two ends level, a curve of the
family), so its determinants are paired with that curve alone. A side or crossing root counts
only where the touch at that point (:meth:`_Walk.touch`) makes its curves matter: elsewhere
the curve bounds no cell of the state there, and where it starts to, it crosses a curve that
bounds that state's region, whose root counts.

A polynomial whose sign is constant on the box (both side functions free of roots in the
tau-interval, with the same sign) has no curve inside and is left out before the pairs are
formed. The polynomials' coefficients in ``s`` are evaluated at Chebyshev nodes in ``tau``
(exactly, as the interval walk builds them at a fixed angle); each side function and each
pair's resultant (degree at most 36) is rooted through its Chebyshev interpolant, as
:func:`_cheb_roots` does. The roots are floating point (near-real roots count, which only adds
lines): a crossing confined to a stretch narrower than their rounding could be missed, and a
line contact is taken on its tie curve exactly (the kernel takes ends level within its touch
tolerance, a band of about ``1e-9`` of the part's size about the curve).

The box is searched from the product of the two intervals, both half-widths halved towards
the planned placement up to :data:`SHRINKS` times until it is certified; failing that it is
the planned placement alone. ``min_epsilon`` is not carried over (its polynomials are of
degree 4 in ``s``, whose curves fold): a box with a margin is refused.
"""

from __future__ import annotations

import math

import numpy as np

from planargrasp.grippers._jaw_regions import _Walk, _walk_on

#: How many times the box's half-widths are halved before it is given up (planned alone).
SHRINKS = 6

#: Chebyshev nodes in ``tau``: the resultants of two polynomials of the family (each of
#: degree at most 18 in ``tau``) have degree at most 36.
_NODES = 40


def _box_edges(ctx, s_max):
    """Return the edges within reach of every placement of a box with ``|s| <= s_max``."""
    P, Q, w = ctx.ep, ctx.eq, ctx.w
    reach = ctx.jaw.max_opening / 2 + ctx.jaw.finger_thickness + 1e-6 * ctx.size
    d = w[Q] - w[P]
    s = np.clip(-(w[P] * d).sum(-1) / np.maximum((d * d).sum(-1), 1e-300), 0.0, 1.0)
    near = np.hypot(*(w[P] + s[:, None] * d).T) <= math.hypot(reach, ctx.half + s_max)
    return P[near], Q[near]


def _cheb_each(values, size, x):
    """Return per column the real roots in ``(-1, 1)`` of functions given at Chebyshev nodes.

    ``values (L, T)`` at the nodes ``x (L,)``; a function within rounding of zero at every
    node (``size (T,)`` bounds its terms) has no roots (it is identically zero).
    """
    cheb = np.polynomial.chebyshev
    n = values.shape[1]
    out = [np.zeros(0)] * n
    if n == 0:
        return out
    live = (np.abs(values) > 1e-10 * size).any(0)
    coef = np.linalg.solve(cheb.chebvander(x, len(x) - 1), values)  # (L, T)
    big = np.abs(coef) > 1e-14 * np.abs(coef).max(0)
    deg = np.where(big.any(0), len(x) - 1 - np.argmax(big[::-1], 0), 0)
    for d in np.unique(deg[live & (deg > 0)]).tolist():
        idx = np.flatnonzero(live & (deg == d))
        comp = np.stack([cheb.chebcompanion(coef[: d + 1, t]) for t in idx])
        roots = np.linalg.eigvals(comp)
        for t, r in zip(idx.tolist(), roots, strict=True):
            r = r[np.abs(r.imag) <= 1e-6 * (1 + np.abs(r.real))].real  # near-real: a cut
            out[t] = r[(r > -1) & (r < 1)]
    return out


class _Family:
    """The polynomials ``P = A(tau) + s B(tau)`` of one box, at Chebyshev nodes in tau.

    Each polynomial belongs to a group: the structure ``("s",)``, the order against a side's
    first ``("o", side, first)``, the opening of a pair of firsts ``("p", firsts)``, the
    determinants of a contact ``("d", ends)``, the tie curve of a line contact ``("t", ends)``.
    """

    def __init__(self, ctx, s_lo, s_hi, t_lo, t_hi):
        self.ctx, self.s_lo, self.s_hi, self.t_lo, self.t_hi = ctx, s_lo, s_hi, t_lo, t_hi
        self.edges = _box_edges(ctx, max(-s_lo, s_hi))
        if t_hi - t_lo <= 1e-12:
            return
        self.x = np.cos(np.pi * (np.arange(_NODES) + 0.5) / _NODES)
        self.walks = [_Walk(ctx, 1.0, 0.0, t0=t, edges=self.edges) for t in self.tau(self.x)]
        self.A = np.zeros((_NODES, 0))
        self.B = np.zeros((_NODES, 0))
        self.group = np.zeros(0, dtype=int)
        self.groups = {}  # key -> id
        self.done = np.zeros((0, 0), dtype=bool)  # the pairs whose crossings are in
        self._cheb = np.linalg.inv(np.polynomial.chebyshev.chebvander(self.x, _NODES - 1))
        self.crit = []  # critical taus
        self.firsts, self.pairs, self.touches = set(), set(), {}  # touches: ends -> firsts
        self._added = set()
        self._add([w.structure_polys() for w in self.walks], ("s",))
        self._crossings()

    def tau(self, x):
        """Map Chebyshev ``x`` in ``(-1, 1)`` to tau."""
        return self.t_lo + 0.5 * (np.asarray(x) + 1) * (self.t_hi - self.t_lo)

    def note(self, seen):
        """Note the first touches ``seen`` on a line; return whether any is new."""
        size = (len(self.firsts), len(self.pairs), sum(len(v) for v in self.touches.values()))
        for touch in seen:
            firsts = tuple(t[0] for t in touch)
            ends = tuple(t[1] for t in touch)
            self.firsts.update(enumerate(firsts))
            self.pairs.add(firsts)
            self.touches.setdefault(ends, set()).add(firsts)
        return size != (len(self.firsts), len(self.pairs),
                        sum(len(v) for v in self.touches.values()))  # fmt: skip

    def grow(self):
        """Add the polynomials of the firsts and contacts noted since the last call; cut."""
        keys = [("o", *f) for f in self.firsts] + [("p", p) for p in self.pairs]
        keys += [(k, e) for e in self.touches for k in "dt"]
        for key in sorted(keys, key=repr):  # a fixed order (the roots' rounding)
            if key in self._added:
                continue
            per_node = []
            for w in self.walks:
                if key[0] == "o":
                    polys = list(w.order_polys(key[2], w.live, np.arange(2 * len(w.ep))))
                elif key[0] == "p":
                    polys = [w.opening_polys(key[1])]
                elif key[0] == "d":
                    ends = key[1]
                    d = w.determinant_polys([(None, e) for e in ends])
                    polys = [] if d is None else [d]
                else:  # a line contact's ends lie level: its tie curve
                    polys = []
                    for lo, hi in key[1]:
                        if lo != hi:
                            one = np.array([hi[1] if hi[0] == "v" else 2 * hi[1] + hi[2]])
                            none = np.zeros(0, dtype=int)
                            polys += w.order_polys(lo, *((one, none) if hi[0] == "v"
                                                         else (none, one)))  # fmt: skip
                per_node.append(polys)
            self._add(per_node, key)
        self._crossings()

    def _add(self, per_node, key):
        """Add polynomials given per node (lists of arrays ``(..., n)``, in ``s``) as a group.

        Those whose sign is constant on the box are left out; the roots of the others on the
        box's sides are critical.
        """
        self._added.add(key)
        if not per_node[0]:
            return
        for p in per_node[0]:  # linear in s (the notes): nothing beyond the first power
            if p.shape[-1] > 2 and np.abs(p[..., 2:]).max(initial=0.0) > 0:
                raise AssertionError("a box polynomial of degree above 1 in s")
        P = np.stack([np.concatenate([np.pad(p.reshape(-1, p.shape[-1]),
                                             ((0, 0), (0, max(0, 2 - p.shape[-1]))))[:, :2]
                                      for p in polys]) for polys in per_node])  # fmt: skip
        if not P.shape[1]:
            return
        A, B = P[..., 0], P[..., 1]
        keep = (np.abs(A) + np.abs(B)).max(0) > 0  # identically zero: no sign to change
        A, B = A[:, keep], B[:, keep]
        sides = [A + s * B for s in (self.s_lo, self.s_hi)]
        size = (np.abs(A) + max(-self.s_lo, self.s_hi) * np.abs(B)).max(0)
        roots = [_cheb_each(v, size, self.x) for v in sides]
        tiny = [(np.abs(v) <= 1e-10 * size).any(0) for v in sides]
        active = np.array([len(a) or len(b) for a, b in zip(*roots, strict=True)], dtype=bool)
        active |= tiny[0] | tiny[1] | (np.sign(sides[0]) != np.sign(sides[1])).any(0)
        gid = self.groups.setdefault(key, len(self.groups))
        for side, rs in zip((self.s_lo, self.s_hi), roots, strict=True):
            x = np.concatenate([np.zeros(0), *rs])
            if len(x):
                x = x[self._matters(x, np.full(len(x), side), [gid] * len(x))]
                self.crit.extend(self.tau(x).tolist())
        n = int(active.sum())
        self.A = np.concatenate([self.A, A[:, active]], 1)
        self.B = np.concatenate([self.B, B[:, active]], 1)
        self.group = np.concatenate([self.group, np.full(n, gid)])
        done = np.zeros((len(self.group),) * 2, dtype=bool)
        done[: len(self.done), : len(self.done)] = self.done
        self.done = done

    def _meet(self):
        """Return which groups' curves can bound a cell together ``(g, g)`` (the notes)."""
        keys = sorted(self.groups, key=self.groups.get)
        firsts = {e: f for e, f in self.touches.items()}

        def firsts_of(key):  # the pairs of firsts where the group's polynomials matter
            if key[0] == "o":
                return {p for p in self.pairs if p[key[1]] == key[2]}
            if key[0] == "p":
                return {key[1]}
            return firsts.get(key[1], set())

        def line(key):
            return key[0] == "d" and any(lo != hi for lo, hi in key[1])

        out = np.zeros((len(keys),) * 2, dtype=bool)
        for a, ka in enumerate(keys):
            for b, kb in enumerate(keys):
                if ka[0] == "s" or kb[0] == "s" or ka == kb:
                    out[a, b] = not (line(ka) or line(kb))
                elif line(ka) or line(kb):  # touched on its tie curve only
                    out[a, b] = ({ka[0], kb[0]} == {"d", "t"} and ka[1] == kb[1])
                elif ka[0] == kb[0] == "d" or ka[0] == kb[0] == "p":
                    out[a, b] = False  # two contacts, two pairs of firsts: never both
                else:
                    out[a, b] = bool(firsts_of(ka) & firsts_of(kb))
        return out

    def _crossings(self):
        """Add the taus where two curves that can bound a cell together cross in the strip.

        A line contact is touched only on its tie curve (its two ends level, a curve of the
        family): its determinants are paired with that curve only (where they cross another
        curve on it, that curve crosses the tie curve there too). Curves that never matter at
        one placement together are not paired: where they cross, each crosses a curve
        between their regions too.
        """
        meet = self._meet()
        i, j = np.triu_indices(len(self.group), 1)
        keep = meet[self.group[i], self.group[j]] & ~self.done[i, j]
        i, j = i[keep], j[keep]
        self.done[i, j] = True
        if not len(i):
            return
        coefA, coefB = self._cheb @ self.A, self._cheb @ self.B
        for c in np.array_split(np.arange(len(i)), len(i) // 20000 + 1):
            t1, t2 = self.A[:, i[c]] * self.B[:, j[c]], self.A[:, j[c]] * self.B[:, i[c]]
            res = _cheb_each(t1 - t2, (np.abs(t1) + np.abs(t2)).max(0), self.x)
            pk = np.concatenate([np.full(len(r), k) for k, r in enumerate(res)]).astype(int)
            if not len(pk):
                continue
            x = np.concatenate(res)
            T = np.polynomial.chebyshev.chebvander(x, _NODES - 1)  # (R, L)
            ii, jj = i[c][pk], j[c][pk]
            a = [(T * coefA[:, k].T).sum(1) for k in (ii, jj)]
            b = [(T * coefB[:, k].T).sum(1) for k in (ii, jj)]
            use = np.abs(b[0]) >= np.abs(b[1])
            with np.errstate(divide="ignore", invalid="ignore"):
                s = -np.where(use, a[0], a[1]) / np.where(use, b[0], b[1])
            margin = 1e-6 * (self.s_hi - self.s_lo) + 1e-9
            inside = ~np.isfinite(s) | ((s >= self.s_lo - margin) & (s <= self.s_hi + margin))
            k = np.flatnonzero(inside & np.isfinite(s))  # a curve along tau: kept as it is
            both = list(zip(self.group[ii[k]].tolist(), self.group[jj[k]].tolist(), strict=True))
            inside[k] = self._matters(x[k], np.clip(s[k], self.s_lo, self.s_hi), both)
            self.crit.extend(self.tau(x[inside]).tolist())

    def _matters(self, x, s, groups):
        """Return whether the groups' curves meeting at each ``(s, tau(x))`` matter there.

        They do where the placement's first touches and contacts make them: the structure
        always, the order against each side's first, the opening of the pair, the contacts'
        determinants and tie curve (:meth:`_Walk.touch` at the point). A curve entering the box
        or crossing another where it does not matter bounds no cell (where it starts to, it
        crosses a curve bounding the region where it does).
        """
        keep = np.ones(len(x), dtype=bool)
        cache = {}
        taus = self.tau(x)
        for k, (t, sv, g) in enumerate(zip(taus.tolist(), s.tolist(), groups, strict=True)):
            g = {g} if isinstance(g, int) else set(g)
            if g <= {self.groups[("s",)]}:
                continue
            if (t, sv) not in cache:
                w = _Walk(self.ctx, sv, 0.0, t0=t, edges=self.edges)
                touch = w.touch(np.ones(1))[0]
                if touch is None:
                    cache[t, sv] = None
                else:
                    (fa, ea), (fb, eb) = touch
                    keys = [("s",), ("o", 0, fa), ("o", 1, fb), ("p", (fa, fb)),
                            ("d", (ea, eb)), ("t", (ea, eb))]  # fmt: skip
                    cache[t, sv] = {self.groups[q] for q in keys if q in self.groups}
            have = cache[t, sv]
            keep[k] = have is None or g <= have
        return keep


def _line(ctx, fam, t):
    """Walk the line ``tau = t`` of the box both ways from ``s = 0``: whether all of it holds.

    Returns ``(holds, seen)``, the first touches met at its decided placements.
    """
    seen = []
    for a in (fam.s_hi, fam.s_lo):
        w = _Walk(ctx, a, 0.0, t0=t, edges=fam.edges)
        w.seen = seen
        if _walk_on(ctx, w) < 1.0:
            return False, seen
    return True, seen


def box_holds(ctx, s_lo, s_hi, d_lo, d_hi):
    """Return whether every placement of the box holds (see the module notes)."""
    if s_hi - s_lo <= 0:  # the angle interval at the planned offset: certified by its walk
        return True
    fam = _Family(ctx, s_lo, s_hi, math.tan(d_lo / 2), math.tan(d_hi / 2))
    if fam.t_hi - fam.t_lo <= 1e-12:  # one angle: its lines
        return all(_line(ctx, fam, t)[0] for t in {fam.t_lo, fam.t_hi})
    walked = []
    while True:
        crit = np.unique(np.clip([fam.t_lo, fam.t_hi, *fam.crit], fam.t_lo, fam.t_hi))
        crit = crit[np.r_[True, np.diff(crit) > 1e-11 * (fam.t_hi - fam.t_lo)]]  # rounding
        lines = set(crit.tolist())
        done = np.sort(np.asarray(walked, dtype=float))
        for lo, hi in zip(crit[:-1], crit[1:], strict=True):  # one line between each two
            inner = done[(done > lo) & (done < hi)]
            lines.add(float(inner[0]) if len(inner) else 0.5 * (lo + hi))
        new = False
        for t in sorted(lines - set(walked)):
            ok, seen = _line(ctx, fam, t)
            walked.append(t)
            if not ok:
                return False
            new |= fam.note(seen)
        if not new:
            return True
        fam.grow()


def certified_box(ctx, offset, angle):
    """Return the certified box ``((s_lo, s_hi), (d_lo, d_hi))`` within the intervals given.

    Starts from their product and halves both half-widths towards the planned placement until
    :func:`box_holds`; after :data:`SHRINKS` halvings, the planned placement alone.
    """
    (s_lo, s_hi), (d_lo, d_hi) = offset, angle
    for k in range(SHRINKS + 1):
        f = 0.5**k
        if box_holds(ctx, f * s_lo, f * s_hi, f * d_lo, f * d_hi):
            return (f * s_lo, f * s_hi), (f * d_lo, f * d_hi)
    return (0.0, 0.0), (0.0, 0.0)
