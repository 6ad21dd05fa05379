"""Certified boxes of jaw placements: every placement both slid and turned holds.

A box ``[s_lo, s_hi] x [delta_lo, delta_hi]`` of the pads' lateral offset and closing angle
about a planned jaw grasp is certified when at **every** placement inside (the jaws turned by
``delta`` about the planned centre and slid by ``s`` along the turned pads, as the intervals
of :mod:`planargrasp.grippers._jaw_walk` move them) the grasp holds, with the intervals'
predicate (:meth:`_Context.holds`: the kernel's contacts, with its touch tolerance, on the
planned edges, force-closure).

Why finitely many placements decide a box
-----------------------------------------
With ``tau = tan(delta / 2)`` each point the kernel can take as a contact end is a
*candidate*: a vertex, ``(u, v) = (X, Y) / H``, or a band point (a band line
``v = +-w / 2 + s`` across an edge), ``u = N / M``, ``v = c``; every numerator is a polynomial
in ``tau`` of degree at most **one** in ``s`` and every denominator is free of ``s``. Every
decision the kernel takes at a placement compares such quantities, exactly or against a
fixed tolerance, and so is the sign of a polynomial ``P = A(tau) + s B(tau)`` (a *curve* of
the family):

* a vertex against a band line, ``v_a - v_b`` and ``u_a - u_b`` of two candidates, each
  against ``0`` and ``+-tol`` (``tol = GEOM_RTOL * size``: which edges meet the band, which
  pieces merge, which candidates the pad touches, which is the least and the greatest end,
  whether a contact is a pad corner, ``hi - lo <= tol``), and ``u_a - u_b`` against the
  opening's limits ``+- tol``;
* a candidate's ``u`` against the jaw's fixed lines (descent faces, finger backs, reach)
  ``+- tol``; an edge facing the pad (``n_u``) or lying level (``Y_Q - Y_P``);
* a band point's edge parameter against ``1e-12`` and ``1 - 1e-12`` (a pad corner is a
  clipped end strictly inside its edge);
* a band point on an edge next to a planned one against the distance ``1e-8 size +- 2 tol``
  from their shared vertex (``_on_planned``); a placement whose end lies within ``3 tol`` of
  that distance counts as failing, and a part with another feature within ``2e-8 size`` of a
  planned edge is not certified;
* for the contacts met (each end the first candidate's ``u`` and its own ``v``, with the pad's
  normal or its edge's), the determinants of every three cone-edge wrenches, linear in ``s``
  (only the torques hold ``s``), of degree at most 24 in ``tau``.

Every candidate is taken: no decision is left out because of the state it belongs to (the
review counterexample of the first box, a placement where both band lines pass within the
tolerance of two diagonal corners, lies in the thin cells between the curves ``P = 0`` and
``P = +-tol`` of two candidates, which that box had not in its family). Pairs that cannot
meet their constant anywhere in the box (bounds of each candidate's ``u`` and ``v`` over the
box's angles, exact for a vertex, an edge's hull for a band point) are left out.

In the strip ``s_lo <= s <= s_hi`` a curve is the graph ``s = -A / B``. Over a tau-interval
with no root of ``A + s_lo B`` or ``A + s_hi B`` (a curve crossing a side) and no root of
``A_i B_j - A_j B_i`` with its crossing ``s`` in the strip (two curves crossing), for **every**
pair of curves, the curves are disjoint graphs over the whole interval, so every cell of the
arrangement meets every line ``tau = const`` of the interval. On a cell all decisions keep
their signs, so the kernel takes the same candidates with the same normals and the verdict is
constant. Lines are tested at every critical tau and one between each two: on a line each
curve's root ``s = -A / B`` and one placement between each two are decided by the kernel.
The determinants of the contacts met at the tested placements join the family and the lines
are tested again, until no new contact is met.

Floating point: the curves are evaluated in floating point at Chebyshev nodes in ``tau`` (64:
the crossings' resultants have degree at most 48) and their roots are those of the Chebyshev
interpolants (near-real roots count, which only adds lines): a cell narrower than the roots'
rounding (about ``1e-12`` of the box) could be missed, the same caveat as the intervals'. The
kernel breaks a tie between two copies of one vertex (its two edges) by their rounded ``v``.

A band point on an edge level with the band line (``M = 0``: the line runs along the edge) is
``0 / 0`` and no candidate when the contacts are read back; the kernel's end there is another
candidate (the edge's end, a vertex), which is read (none: refused, as before). The first box
read the ``NaN`` as a candidate of every end, found none, and refused every box about a
placement whose pad end sits at an edge's end with its band line along the next edge at the
planned angle (the L's top grasps), whatever its size.

The box is searched among the boxes whose four sides (``-s_lo``, ``s_hi``, ``-d_lo``,
``d_hi``) are those of the intervals' product halved up to :data:`SHRINKS` times, or ``0`` (a
one-sided box): the largest first, relative to the product, that holds none of the failing
placements met so far. Each box is first sampled with the kernel (a grid, and where a band line
passes a vertex, :func:`_sampled_failure`); a failing sample is a failing placement and the box
is not certified. A box with no failing sample is certified (:func:`box_holds`); if not, the
placement that failed or could not be read (its witness) joins the failing ones. Sampling
only rejects: every box returned is certified. After :data:`MAX_TRIES` certifications, or when
no box holds no failing placement, the box is the planned placement alone. A box with more
than :data:`MAX_CURVES` live curves (a finely flattened curve under the pads) is not tried: it
and every box containing it are dropped.
``min_epsilon`` is not carried over (its polynomials are of degree 4 in ``s``): refused.
"""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np
import shapely

from planargrasp.grippers._jaw import GEOM_RTOL, jaw_contacts
from planargrasp.grippers._jaw_walk import _Walk

#: How many times the box's half-widths are halved before it is given up (planned alone).
SHRINKS = 6

#: How many boxes are certified (after their samples hold) before the search gives up.
MAX_TRIES = 8

#: Live curves past which a box is not tried (the pairwise crossings grow as their square).
MAX_CURVES = 2500

#: Chebyshev nodes in ``tau`` (a crossing's resultant has degree at most 48 in ``tau``).
_NODES = 64

#: Where the kernel counts a contact end on a planned edge (``_Context._on_planned``).
_ON_EDGE = 1e-8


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
        for part in np.array_split(idx, len(idx) // 4000 + 1):
            comp = np.stack([cheb.chebcompanion(coef[: d + 1, t]) for t in part])
            roots = np.linalg.eigvals(comp)
            for t, r in zip(part.tolist(), roots, strict=True):
                r = r[np.abs(r.imag) <= 1e-6 * (1 + np.abs(r.real))].real  # near-real: a cut
                out[t] = r[(r > -1) & (r < 1)]
    return out


def _lin(p):
    """Return the coefficients of ``s^0`` and ``s^1`` of polynomials ``(..., n)`` in ``s``."""
    p = np.asarray(p, dtype=float)
    if p.shape[-1] > 2 and np.abs(p[..., 2:]).max(initial=0.0) > 0:
        raise AssertionError("a box polynomial of degree above 1 in s")
    p = np.concatenate([p, np.zeros(p.shape[:-1] + (max(0, 2 - p.shape[-1]),))], -1)
    return p[..., 0], p[..., 1]


def _rot_range(w, d_lo, d_hi):
    """Return the ranges ``(lo, hi)`` of ``u`` and of ``v`` of points ``w (V, 2)`` turned.

    Turned by ``-delta`` for ``delta`` in ``[d_lo, d_hi]`` (``u = wx cos + wy sin``,
    ``v = -wx sin + wy cos``), exactly: at the ends or where the sinusoid peaks.
    """
    r = np.hypot(w[:, 0], w[:, 1])
    out = []
    for phase in (np.arctan2(w[:, 1], w[:, 0]), np.arctan2(w[:, 1], w[:, 0]) - np.pi / 2):
        # u = r cos(delta - phase), v = r cos(delta - phase_v): extremes at ends or at k pi
        vals = [r * np.cos(d - phase) for d in (d_lo, d_hi)]
        lo, hi = np.minimum(*vals), np.maximum(*vals)
        for k in range(-3, 4):
            at = phase + k * np.pi
            inside = (at >= d_lo) & (at <= d_hi)
            lo = np.where(inside & (k % 2 == 1), -r, lo)
            hi = np.where(inside & (k % 2 == 0), r, hi)
        out.append((lo, hi))
    return out


class _Curves:
    """The box's family: which candidates and pairs, and their ``A + s B`` at any tau."""

    def __init__(self, ctx, s_lo, s_hi, d_lo, d_hi):
        self.ctx, self.s_lo, self.s_hi, self.d_lo, self.d_hi = ctx, s_lo, s_hi, d_lo, d_hi
        self.witness = None  # a failing or refused placement (s, delta), once one is met
        self.edges = _box_edges(ctx, max(-s_lo, s_hi))
        ep, eq = self.edges
        tol = GEOM_RTOL * ctx.size
        self.tol, self.refused = tol, False
        verts = np.unique(np.concatenate([ep, eq]))
        (ulo, uhi), (vlo, vhi) = _rot_range(ctx.w, d_lo, d_hi)
        pad = 1e-9 * ctx.size + 1e-12
        ulo, uhi, vlo, vhi = ulo - pad, uhi + pad, vlo - pad, vhi + pad
        half = ctx.half
        bands = [(-half + s_lo, -half + s_hi), (half + s_lo, half + s_hi)]
        # candidates: vertices near the band, band points where an edge can cross a line
        band_lo, band_hi = bands[0][0] - 2 * tol, bands[1][1] + 2 * tol
        self.cv = verts[(vhi[verts] >= band_lo) & (vlo[verts] <= band_hi)]
        cb = []
        e_vlo = np.minimum(vlo[ep], vlo[eq])
        e_vhi = np.maximum(vhi[ep], vhi[eq])
        for i, (c0, c1) in enumerate(bands):
            hit = np.flatnonzero((e_vhi >= c0 - tol) & (e_vlo <= c1 + tol))
            cb += [(int(e), i) for e in hit]
        self.cb = np.array(cb, dtype=int).reshape(-1, 2)
        nc = len(self.cv) + len(self.cb)
        # bounds of each candidate's u and v over the box
        e_ulo, e_uhi = np.minimum(ulo[ep], ulo[eq]), np.maximum(uhi[ep], uhi[eq])
        self.u_lo = np.concatenate([ulo[self.cv], e_ulo[self.cb[:, 0]]])
        self.u_hi = np.concatenate([uhi[self.cv], e_uhi[self.cb[:, 0]]])
        band = np.array(bands)
        self.v_lo = np.concatenate([vlo[self.cv], band[self.cb[:, 1], 0]])
        self.v_hi = np.concatenate([vhi[self.cv], band[self.cb[:, 1], 1]])
        jaw = ctx.jaw
        du = [0.0, tol, -tol]
        for lim in (ctx.least, jaw.max_opening):
            du += [lim, lim + tol, lim - tol, -lim, -lim + tol, -lim - tol]
        ia, ib = np.triu_indices(nc, 1)
        self.upairs = self._pairs(ia, ib, np.array(du), self.u_lo, self.u_hi)
        nv = len(self.cv)
        vert = np.arange(nc) < nv
        keep = vert[ia] | vert[ib]  # two band lines are w apart, whatever the placement
        self.vpairs = self._pairs(ia[keep], ib[keep], np.array([0.0, tol, -tol]),
                                  self.v_lo, self.v_hi)  # fmt: skip
        marks = np.array([k + d for k in ctx.marks for d in (0.0, tol, -tol)])
        a, m = np.nonzero((self.u_hi[:, None] >= marks) & (self.u_lo[:, None] <= marks))
        self.marks = (a, marks[m])
        self._on_planned_curves()
        self.configs = []  # the contacts met: their determinants join the family

    @staticmethod
    def _pairs(ia, ib, deltas, lo, hi):
        """Return ``(a, b, delta)`` of the pairs where ``x_a - x_b = delta`` can hold."""
        d_lo, d_hi = lo[ia] - hi[ib], hi[ia] - lo[ib]
        k, j = np.nonzero((d_hi[:, None] >= deltas[None]) & (d_lo[:, None] <= deltas[None]))
        return ia[k], ib[k], deltas[j]

    def _on_planned_curves(self):
        """Note the edge parameters where a band point leaves the planned edges' reach.

        Band points on an edge next to a planned one: their distance from the shared vertex
        against ``1e-8 size +- 2 tol``; another feature that close to a planned edge refuses
        the box (see the module notes).
        """
        ctx, (ep, eq) = self.ctx, self.edges
        d_on = _ON_EDGE * ctx.size
        planned = set(np.concatenate(ctx.planned).tolist())
        out = []
        pw = ctx.p
        for e in range(len(ep)):
            P, Q = int(ep[e]), int(eq[e])
            a, b = pw[P], pw[Q]
            ln = float(np.hypot(*(b - a)))
            for p in planned:
                if p == P:  # the same edge
                    continue
                pa, pb = pw[int(ctx.ep[p])], pw[int(ctx.eq[p])]
                shared = [x for x, y in ((0, a), (1, b)) if np.allclose(y, pa, 0, 0) or
                          np.allclose(y, pb, 0, 0)]  # fmt: skip
                if not shared:
                    if _seg_dist(a, b, pa, pb) <= 2 * d_on:
                        self.refused = True
                    continue
                dp = (pb - pa) / np.hypot(*(pb - pa))
                de = (b - a) / ln
                sin = abs(dp[0] * de[1] - dp[1] * de[0])
                for end in shared:
                    for kappa in {1.0, max(sin, 1e-300)}:
                        for d in (d_on - 2 * self.tol, d_on + 2 * self.tol):
                            sig = d / (ln * kappa)
                            if sig < 1:
                                out.append((e, 1 - sig if end else sig))
        self.params = out  # (edge, sigma): the band points at that edge parameter

    def evaluate(self, tau):
        """Return ``A, B (T,)`` of every curve at ``tau``, and each curve's size."""
        ctx = self.ctx
        w = _Walk(ctx, 1.0, 0.0, t0=float(tau), edges=self.edges)
        H = float(w.H[0])
        cv, cb = self.cv, self.cb
        un0 = np.concatenate([w.X[cv, 0], _lin(w.N[cb[:, 0], cb[:, 1]])[0]])
        un1 = np.concatenate([np.zeros(len(cv)), _lin(w.N[cb[:, 0], cb[:, 1]])[1]])
        ud = np.concatenate([np.full(len(cv), H), _lin(w.M[cb[:, 0], cb[:, 1]])[0]])
        c0, c1 = _lin(w.c)
        vn0 = np.concatenate([w.Y[cv, 0], c0[cb[:, 1]]])
        vn1 = np.concatenate([np.zeros(len(cv)), c1[cb[:, 1]]])
        vd = np.concatenate([np.full(len(cv), H), np.ones(len(cb))])
        self._cand = (un0, un1, ud, vn0, vn1, vd)
        As, Bs = [], []
        for (a, b, d), (n0, n1, dd) in ((self.upairs, (un0, un1, ud)),
                                        (self.vpairs, (vn0, vn1, vd))):  # fmt: skip
            As.append(n0[a] * dd[b] - n0[b] * dd[a] - d * dd[a] * dd[b])
            Bs.append(n1[a] * dd[b] - n1[b] * dd[a])
        a, k = self.marks
        As.append(un0[a] - k * ud[a])
        Bs.append(un1[a])
        nx, dd = _lin(w.NX)[0], _lin(w.D)[0]
        As += [nx, dd]
        Bs += [np.zeros(len(nx)), np.zeros(len(dd))]
        # band points' edge parameters: (c H - Y_P) - sigma D, at both band lines
        sig = [(e, x) for e in range(len(w.ep)) for x in (1e-12, 1 - 1e-12)] + self.params
        if sig:
            e, x = np.array([q[0] for q in sig]), np.array([q[1] for q in sig])
            yp = w.Y[w.ep[e], 0]
            for i in (0, 1):
                As.append(c0[i] * H - yp - x * dd[e])
                Bs.append(np.full(len(e), c1[i] * H))
        group = [np.full(sum(len(a) for a in As), -1)]
        if self.configs:
            a, b, g = self._determinants(w, self.configs)
            As.append(a)
            Bs.append(b)
            group.append(g)
        self.group = np.concatenate(group)
        return np.concatenate(As), np.concatenate(Bs)

    def _determinants(self, w, configs):
        """Return ``A, B`` of the determinants of every three cone-edge wrenches of contacts.

        Also the contact of each determinant.

        Each contact: per end ``(side, first, end, normal)``, candidates by index and the
        normal as ``-1`` (the pad's) or an edge of the part (its normal).
        """
        un0, un1, ud, vn0, vn1, vd = self._cand
        mu = self.ctx.mu
        pos = {int(e): k for k, e in enumerate(self.edges[0])}
        nxa, nya = _lin(w.NX)[0], _lin(w.NY)[0]
        As, Bs, gs = [], [], []
        by_len = {}
        for k, cfg in enumerate(configs):
            by_len.setdefault(len(cfg), []).append(k)
        for ks in by_len.values():
            c = np.array([configs[k] for k in ks], dtype=float)  # (K, n, 4)
            side, f, e, kind = c[..., 0], c[..., 1].astype(int), c[..., 2].astype(int), c[..., 3]
            ki = np.array([[pos.get(int(q), 0) for q in row] for row in kind], dtype=int)
            nx = np.where(kind < 0, side, nxa[ki])
            ny = np.where(kind < 0, 0.0, nya[ki])
            rows = []
            for sg in (1.0, -1.0):
                fx, fy = nx - sg * mu * ny, ny + sg * mu * nx
                g = ud[f] * vd[e]
                rows.append(
                    np.stack(
                        [
                            fx * g,
                            fy * g,
                            un0[f] * fy * vd[e] - vn0[e] * fx * ud[f],
                            un1[f] * fy * vd[e] - vn1[e] * fx * ud[f],
                        ],
                        -1,
                    )
                )
            rows = np.concatenate(rows, 1)  # (K, 2n, 4)
            if rows.shape[1] < 3:
                continue
            tri = np.array(list(combinations(range(rows.shape[1]), 3)))
            i, j, q = tri.T

            def cr(p, r, rows=rows):
                return rows[:, p, 0] * rows[:, r, 1] - rows[:, p, 1] * rows[:, r, 0]

            for col, out in ((2, As), (3, Bs)):
                out.append((rows[:, i, col] * cr(j, q) + rows[:, j, col] * cr(q, i)
                            + rows[:, q, col] * cr(i, j)).ravel())  # fmt: skip
            gs.append(np.repeat(ks, len(tri)))
        if not As:
            return np.zeros(0), np.zeros(0), np.zeros(0, dtype=int)
        return np.concatenate(As), np.concatenate(Bs), np.concatenate(gs)

    def contacts(self, tau, s, pts, nrm, edges):
        """Return the contacts ``cfg`` met at the placements ``s`` on the line ``tau``.

        Each end is read back as candidates: its jaw's first (``u`` equal to the end's, to
        within rounding: every such candidate is taken), its own (``v`` equal, ``u`` within the
        touch tolerance), and its normal (the pad's, or its edge's).
        """
        ctx = self.ctx
        un0, un1, ud, vn0, vn1, vd = self._cand
        th = ctx.theta + 2 * math.atan(tau)
        u = np.array([math.cos(th), math.sin(th)])
        v = np.array([-math.sin(th), math.cos(th)])
        tol, eps = self.tol, 1e-11 * ctx.size
        rows = np.flatnonzero(~np.isnan(pts[:, 0, 0]))
        if not len(rows) or not len(un0):
            return set()
        s = s[rows]
        with np.errstate(divide="ignore", invalid="ignore"):  # a level edge: no band point
            cu = (un0[None] + s[:, None] * un1[None]) / ud[None]  # (R, C)
            cv = (vn0[None] + s[:, None] * vn1[None]) / vd[None]
        rel = pts[rows] - ctx.center
        pu, pv = rel @ u, rel @ v  # (R, 4)
        du = np.abs(cu[:, None] - pu[..., None])  # (R, 4, C)
        du[np.isnan(du)] = np.inf  # a level edge's band point (0 / 0) is no candidate
        first = du <= du.min(-1, keepdims=True) + eps
        dv = np.where(du <= tol * (1 + 1e-6) + eps, np.abs(cv[:, None] - pv[..., None]), np.inf)
        src = np.isfinite(dv) & (dv <= dv.min(-1, keepdims=True) + eps)
        face = np.stack([ctx.sides[j // 2] * u for j in range(4)])  # (4, 2)
        pad = np.abs(nrm[rows] - face[None]).max(-1) <= 1e-12  # (R, 4)
        kind = np.where(pad, -1, edges[rows])
        ep = set(self.edges[0].tolist())
        p = pts[rows]
        same = np.stack([(p[:, 0] == p[:, 1]).all(-1) & (nrm[rows, 0] == nrm[rows, 1]).all(-1),
                         (p[:, 2] == p[:, 3]).all(-1) & (nrm[rows, 2] == nrm[rows, 3]).all(-1)],
                        -1)  # fmt: skip
        bits = np.concatenate([first[:, [0, 2]].reshape(len(rows), -1),
                               src.reshape(len(rows), -1), same], 1)  # fmt: skip
        key = np.concatenate(
            [np.packbits(bits, axis=1), np.ascontiguousarray(kind, dtype=np.int64).view(np.uint8)],
            1,
        )
        # one reading per distinct key (the masks and the normals' edges, bit for bit)
        _, pick = np.unique(key, axis=0, return_index=True)
        out = set()
        for r in pick.tolist():
            if not (first[r, 0].any() and first[r, 2].any() and src[r].any(-1).all()) or any(
                kind[r, j] >= 0 and int(kind[r, j]) not in ep for j in range(4)
            ):
                self.refused = True  # a contact that is no candidate: not certified
                self.witness = (float(s[r]), 2 * math.atan(tau))
                return out
            combos = [()]
            for jaw, (j0, j1) in enumerate(((0, 1), (2, 3))):
                side = ctx.sides[jaw]
                fs = np.flatnonzero(first[r, j0]).tolist()
                lo = np.flatnonzero(src[r, j0]).tolist()
                hi = [None] if same[r, jaw] else np.flatnonzero(src[r, j1]).tolist()
                combos = [c + ((side, f, e, int(kind[r, j0])),)
                          + (() if h is None else ((side, f, h, int(kind[r, j1])),))
                          for c in combos for f in fs for e in lo for h in hi]  # fmt: skip
            if len(combos) > 64:
                self.refused = True  # too many readings of one contact: not certified
                self.witness = (float(s[r]), 2 * math.atan(tau))
                return out
            out.update(combos)
        return out


def _seg_dist(a, b, c, d):
    """Return the distance between the segments ``ab`` and ``cd``."""
    return float(shapely.LineString([a, b]).distance(shapely.LineString([c, d])))


def _near_threshold(ctx, pts):
    """Return whether a contact end of each placement is near the on-edge distance.

    Within ``3 tol`` of the distance at which the kernel stops counting it on a planned edge
    (such a placement counts as failing).
    """
    d_on, tol = _ON_EDGE * ctx.size, GEOM_RTOL * ctx.size
    out = np.zeros(len(pts), dtype=bool)
    for dist in ctx.planned_distances(pts):
        with np.errstate(invalid="ignore"):
            out |= (np.abs(dist - d_on) <= 3 * tol).any(-1)
    return out


def _lines(ctx, fam, taus):
    """Test the lines ``taus`` of the box, all together.

    On each line every curve's root and one placement between each two are decided. Returns
    whether all hold and the contacts met; a failing placement is kept as ``fam.witness``.
    """
    per, ts, ss = [], [], []
    for tau in taus:
        A, B = fam.evaluate(tau)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = -A / B
        r = r[np.isfinite(r) & (r > fam.s_lo) & (r < fam.s_hi)]
        s = np.unique(np.concatenate([[fam.s_lo, fam.s_hi], r]))
        s = np.sort(np.concatenate([s, 0.5 * (s[:-1] + s[1:])]))
        per.append((tau, s, fam._cand))
        ts.append(np.full(len(s), tau))
        ss.append(s)
    tau, s = np.concatenate(ts), np.concatenate(ss)
    th = ctx.theta + 2 * np.arctan(tau)
    v = np.stack([-np.sin(th), np.cos(th)], -1)
    u = np.stack([np.cos(th), np.sin(th)], -1)
    off, along = v @ ctx.center + s, u @ ctx.center
    bad = ~ctx.holds(th, off, along)
    if not bad.any():
        pts, nrm, edges, _, _ = jaw_contacts(ctx.shape, ctx.jaw, th, off, along)
        bad = _near_threshold(ctx, pts)
    if bad.any():
        fam.witness = _nearest(fam, s[bad], th[bad] - ctx.theta)
        return False, set()
    met, k = set(), 0
    for tau, s, cand in per:
        fam._cand = cand
        sl = slice(k, k + len(s))
        met |= fam.contacts(tau, s, pts[sl], nrm[sl], edges[sl])
        k += len(s)
    return not fam.refused, met


def _nearest(fam, s, d):
    """Return the placement ``(s, delta)`` nearest the planned one, scaled by the box's sides."""
    ws = max(fam.s_hi - fam.s_lo, 1e-300)
    wd = max(fam.d_hi - fam.d_lo, 1e-300)
    k = int(np.argmin(np.maximum(np.abs(s) / ws, np.abs(d) / wd)))
    return float(s[k]), float(d[k])


def _zones(fam, sides, roots, x, bins):
    """Return per curve the bins of ``(-1, 1)`` where it can meet the strip ``(T, bins)``.

    A curve meets the strip at ``tau`` iff its side values there differ in sign (or one is
    zero): between two side roots that sign is that of any node between them.
    """
    n = sides[0].shape[1]
    out = np.zeros((n, bins), dtype=bool)
    edges = np.linspace(-1, 1, bins + 1)
    prod = sides[0] * sides[1]  # (L, T)
    for k in range(n):
        r = np.sort(np.concatenate([roots[0][k], roots[1][k]]))
        cuts = np.concatenate([[-1.0], r, [1.0]])
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            inside = (x > a) & (x < b)
            if inside.any() and (prod[inside, k] > 0).all():
                continue  # the sign is that of its nodes: the curve stays out
            lo = max(np.searchsorted(edges, a, "right") - 2, 0)
            hi = min(np.searchsorted(edges, b, "left") + 1, bins)
            out[k, lo:hi] = True
        for q in r:  # a side root: the curve reaches the side there
            j = min(max(np.searchsorted(edges, q) - 1, 0), bins - 1)
            out[k, max(j - 1, 0) : j + 2] = True
    return out


def _critical(fam, A, B, x):
    """Return the critical ``x`` (Chebyshev) of the family given at the nodes.

    The sides' roots of the curves that meet the box, and the crossings in the strip of every
    two of them that can cross there (both meet the strip at that tau, :func:`_zones`); a
    contact's determinants are paired with the curves of the decisions and with each other,
    not with another contact's (that contact is met only where the decisions' signs differ).
    """
    s_lo, s_hi = fam.s_lo, fam.s_hi
    size = (np.abs(A) + max(abs(s_lo), abs(s_hi)) * np.abs(B)).max(0)
    sides = [A + s * B for s in (s_lo, s_hi)]
    roots = [_cheb_each(v, size, x) for v in sides]
    tiny = [(np.abs(v) <= 1e-10 * size).any(0) for v in sides]
    has = np.array([len(a) > 0 or len(b) > 0 for a, b in zip(*roots, strict=True)], dtype=bool)
    active = (size > 0) & (has | tiny[0] | tiny[1]
                           | (np.sign(sides[0]) != np.sign(sides[1])).any(0))  # fmt: skip
    idx = np.flatnonzero(active)
    crit = [np.concatenate([np.zeros(0)] + [roots[0][k] for k in idx] + [roots[1][k] for k in idx])]
    if len(idx) > MAX_CURVES:
        return None
    A, B, group = A[:, idx], B[:, idx], fam.group[idx]
    zone = _zones(fam, [sd[:, idx] for sd in sides], [[r[k] for k in idx] for r in roots], x, 256)
    for k in np.flatnonzero(tiny[0][idx] | tiny[1][idx]):
        zone[k] = True
    inv = np.linalg.inv(np.polynomial.chebyshev.chebvander(x, len(x) - 1))
    cA, cB = inv @ A, inv @ B
    meet = (zone.astype(np.float32) @ zone.T.astype(np.float32)) > 0
    same = (group[:, None] == group[None]) | (group[:, None] < 0) | (group[None] < 0)
    i, j = np.nonzero(np.triu(meet & same, 1))
    margin = 1e-6 * (s_hi - s_lo) + 1e-9 * fam.ctx.size
    for c in np.array_split(np.arange(len(i)), len(i) // 20000 + 1) if len(i) else ():
        t1, t2 = A[:, i[c]] * B[:, j[c]], A[:, j[c]] * B[:, i[c]]
        res = _cheb_each(t1 - t2, (np.abs(t1) + np.abs(t2)).max(0), x)
        pk = np.concatenate([np.full(len(r), k) for k, r in enumerate(res)]).astype(int)
        if not len(pk):
            continue
        xr = np.concatenate(res)
        T = np.polynomial.chebyshev.chebvander(xr, len(x) - 1)
        ii, jj = i[c][pk], j[c][pk]
        a = [(T * cA[:, k].T).sum(1) for k in (ii, jj)]
        b = [(T * cB[:, k].T).sum(1) for k in (ii, jj)]
        use = np.abs(b[0]) >= np.abs(b[1])
        with np.errstate(divide="ignore", invalid="ignore"):
            s = -np.where(use, a[0], a[1]) / np.where(use, b[0], b[1])
        keep = ~np.isfinite(s) | ((s >= s_lo - margin) & (s <= s_hi + margin))
        crit.append(xr[keep])
    return np.concatenate(crit)


def box_holds(ctx, s_lo, s_hi, d_lo, d_hi):
    """Return whether every placement of the box holds (see the module notes)."""
    return _box_check(ctx, s_lo, s_hi, d_lo, d_hi)[0]


def _box_check(ctx, s_lo, s_hi, d_lo, d_hi):
    """Return whether every placement of the box holds and, if not, a witness or None.

    The witness ``(s, delta)`` is a placement of the box that fails or that the family could
    not read (its contacts are no candidates); None when the box is refused before any line.
    """
    fam = _Curves(ctx, s_lo, s_hi, d_lo, d_hi)
    if fam.refused:
        return False, None
    t_lo, t_hi = math.tan(d_lo / 2), math.tan(d_hi / 2)
    x = np.cos(np.pi * (np.arange(_NODES) + 0.5) / _NODES)
    taus = t_lo + 0.5 * (x + 1) * (t_hi - t_lo)
    seen = set()
    while True:
        if t_hi > t_lo:
            vals = [fam.evaluate(t) for t in taus]
            A, B = np.stack([v[0] for v in vals]), np.stack([v[1] for v in vals])
            cx = _critical(fam, A, B, x)
            if cx is None:
                return False, None
            crit = np.unique(np.clip(t_lo + 0.5 * (cx + 1) * (t_hi - t_lo), t_lo, t_hi))
            crit = np.unique(np.concatenate([[t_lo, t_hi], crit]))
            lines = np.unique(np.concatenate([crit, 0.5 * (crit[:-1] + crit[1:])]))
        else:
            lines = np.array([t_lo])
        ok, met = _lines(ctx, fam, lines.tolist())
        if not ok:
            return False, fam.witness
        new = met - seen
        if not new:
            return True, None
        seen |= new
        fam.configs = sorted(seen)


def _sampled_failure(ctx, sides, n=17):
    """Return a failing placement ``(s, delta)`` among samples of the box, or None.

    An ``n x n`` grid and, at the grid's angles, the placements where a band line passes a
    vertex near the band and from ``1e-3`` to ``3`` touch tolerances either side, decided by the
    kernel: a cheap rejection before the curves (never an acceptance).
    """
    s_lo, s_hi, d_lo, d_hi = -sides[0], sides[1], -sides[2], sides[3]
    s, d = (a.ravel() for a in np.meshgrid(np.linspace(s_lo, s_hi, n), np.linspace(d_lo, d_hi, n)))
    dd = np.linspace(d_lo, d_hi, n)
    tol = GEOM_RTOL * ctx.size
    _, (vlo, vhi) = _rot_range(ctx.w, d_lo, d_hi)
    near = (vhi >= -ctx.half + s_lo - 2 * tol) & (vlo <= ctx.half + s_hi + 2 * tol)
    wx, wy = ctx.w[near, 0, None], ctx.w[near, 1, None]
    vv = (-wx * np.sin(dd) + wy * np.cos(dd)).ravel()  # each vertex's v at each angle
    ks = [0.0] + [sg * 10.0**e for sg in (-1, 1) for e in np.arange(-3, 0.6, 0.5)]
    cross = [vv - line + k * tol for line in (-ctx.half, ctx.half) for k in ks]
    s = np.concatenate([s, *cross])
    d = np.concatenate([d, *[np.tile(dd, int(near.sum()))] * len(cross)])
    keep = (s >= s_lo) & (s <= s_hi)
    s, d = s[keep], d[keep]
    th = ctx.theta + d
    v = np.stack([-np.sin(th), np.cos(th)], -1)
    u = np.stack([np.cos(th), np.sin(th)], -1)
    bad = ~ctx.holds(th, v @ ctx.center + s, u @ ctx.center)
    if not bad.any():
        return None
    k = np.flatnonzero(bad)
    w = [max(sides[0] + sides[1], 1e-300), max(sides[2] + sides[3], 1e-300)]
    j = k[np.argmin(np.maximum(np.abs(s[k]) / w[0], np.abs(d[k]) / w[1]))]
    return float(s[j]), float(d[j])


def _ladder(full):
    """Return every box of the search ``(N, 4)``: each side ``full[i] / 2**k`` or 0.

    The sides are ``(-s_lo, s_hi, -d_lo, d_hi)``, ``k`` up to :data:`SHRINKS`; with each box's
    size relative to the intervals' product (a side 0 still counts: a one-sided box).
    """
    steps = np.r_[0.5 ** np.arange(SHRINKS + 1), 0.0]
    grid = np.stack(np.meshgrid(*[f * steps for f in full], indexing="ij"), -1).reshape(-1, 4)
    ws = (grid[:, 0] + grid[:, 1]) / max(full[0] + full[1], 1e-300)
    wd = (grid[:, 2] + grid[:, 3]) / max(full[2] + full[3], 1e-300)
    return grid, (ws + 1e-3) * (wd + 1e-3)


def certified_box(ctx, offset, angle):
    """Return the certified box ``((s_lo, s_hi), (d_lo, d_hi))`` within the intervals given.

    The boxes tried are those of :func:`_ladder` (each side of the intervals' product halved
    up to :data:`SHRINKS` times, or 0), the largest first that contains no failing placement
    known so far. Each is sampled (:func:`_sampled_failure`) and, if no sample fails,
    certified (:func:`box_holds`); a failing sample or the certification's witness joins the
    failing placements (a box refused without one is dropped with every box containing it).
    After :data:`MAX_TRIES` certifications, or when no box but the planned placement is left,
    the planned placement alone.
    """
    full = [-offset[0], offset[1], -angle[0], angle[1]]
    boxes, size = _ladder(full)
    alive = size > size.min() * (1 + 1e-12)  # not the planned placement alone
    tries = 0
    for _ in range(len(boxes)):
        if tries >= MAX_TRIES or not alive.any():
            break
        b = boxes[np.flatnonzero(alive)[np.argmax(size[alive])]]
        witness = _sampled_failure(ctx, b)
        if witness is None:
            tries += 1
            ok, witness = _box_check(ctx, -b[0], b[1], -b[2], b[3])
            if ok:
                return (-float(b[0]), float(b[1])), (-float(b[2]), float(b[3]))
        if witness is None:  # refused before any line: so is every box containing it
            alive &= ~(boxes >= b).all(1)
            continue
        sw = min(max(witness[0], -b[0]), b[1])  # in the box (its angle went through tan)
        dw = min(max(witness[1], -b[2]), b[3])
        alive &= ~((-boxes[:, 0] <= sw) & (sw <= boxes[:, 1]) & (-boxes[:, 2] <= dw)
                   & (dw <= boxes[:, 3]))  # fmt: skip
    return (0.0, 0.0), (0.0, 0.0)
