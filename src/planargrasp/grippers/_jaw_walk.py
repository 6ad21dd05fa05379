"""The walk that certifies one interval of jaw placements (for ``_jaw_regions``).

A jaw grasp is a closing axis (angle ``theta``) and a lateral offset of the pads. Its region is
two intervals about the planned placement, each with the other held: of the pads' lateral
offset ``s`` (the pads slid sideways, the axis fixed, the jaws coming down at the same place
along it) and of the closing angle ``delta`` (the jaws turned about their centre, the offset
fixed), such that at **every** placement inside, the jaws come down clear of the part where
they were planned to (outside it, in a notch or slot, or closed inside a hole: the placement
rule of :func:`~planargrasp.grippers.jaw_contacts`), both pads touch the part on the edges they
touched as planned (a contact end may run up to, and stop on, a vertex of its edge), the
opening fits the jaw, and the grasp is force-closure.

Why finitely many placements decide an interval
-----------------------------------------------
Move along one interval with a parameter ``lam`` in ``[0, 1]``: ``s = a lam`` (offset) or
``tan(delta / 2) = b lam`` (angle). In the jaws' frame the part turns by ``-delta``: with
``H = 1 + tau^2``, ``C = 1 - tau^2``, ``S = 2 tau`` every vertex is ``(X, Y) / H`` with
``X, Y`` polynomials in ``lam`` (degree 2; 1 for the offset), the pads' band lines are
``v = c(lam)`` (degree 1), and every quantity of the first touch is a ratio of polynomials:
a vertex's ``u = X / H``; where a band line crosses an edge ``PQ``,
``u = (X_P (Y_Q - c H) + X_Q (c H - Y_P)) / (H (Y_Q - Y_P))``; an edge's normal
``(C n_x + S n_y, -S n_x + C n_y) / H``. The touch of each pad is decided by the signs of
finitely many polynomials: a vertex against a band line (``Y - c H``), an edge facing the pad
or not, an edge parallel to the closing axis (``Y_Q - Y_P``), a vertex or band point against
the fixed lines ``u = k`` of the jaw frame where a jaw's descent face, finger back or reach
lie (``X - k H``, ``N - k M``: which candidates a jaw can reach, and whether a descent
footprint overlaps the part), which candidate lies first (the numerator of
``u_k - u_first``), and the opening against the jaw's limits. Every ring counts (a jaw may
come down in a hole); edges beyond the jaws' reach along the whole interval are left out.
Between their real roots the pads touch the same points of the same kind, each moving along its
polynomial path; and then the grasp's cone-edge
wrenches, each scaled by a positive polynomial (``H``, or ``H^2 |Y_Q - Y_P|``), are polynomial
rows ``(f_x, f_y, tau_z)``. Force closure (the origin interior to their hull) is decided by the
signs of the determinants of every three of them (the chirotope of the wrench configuration:
positive spanning is one of its properties), each a polynomial of ``lam``. So between two
consecutive roots of all these polynomials nothing can change: the verdict there is that of
any one placement. The interval is certified by deciding, with the exact kernel on the actual
contacts (:func:`~planargrasp.grippers.jaw_contacts`), every root and one placement between
each two: walking out from the planned placement, the region stops at the last placement
decided before the first failure. The polynomials are built exactly (numpy coefficient
arithmetic) and their roots are found in floating point: a change of verdict confined to a
stretch narrower than the roots' rounding (about ``1e-12`` of the interval) could be missed.

With ``min_epsilon`` every placement must also keep ``epsilon >= min_epsilon``: between the
roots of the polynomials that fix which triples of wrenches are facets of their hull and how
far each facet's plane passes from the origin against ``min_epsilon`` (``_Walk._epsilon_roots``)
the comparison cannot change either, so the same walk certifies it.

The intervals are each with the other held: a box of both together is certified by
:mod:`._jaw_box` (``jaw_regions(..., box=True)``; docs/guarantees.md, "A box of both
together"), which builds its curves from this module's polynomials at fixed angles
(``_Walk(..., t0=)``).

The walk runs up to the part's size in offset and ``MAX_ANGLE`` degrees each way in angle.
On a flattened curve the pads change vertices at every edge, so the region there is the run of
the one edge or vertex they touched (certified, smaller than the true curve would allow).
"""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np

from planargrasp import closure
from planargrasp.grippers._jaw import GEOM_RTOL, boundary_edges, jaw_contacts
from planargrasp.grippers._jaw_plan import _distinct

# -- polynomials: coefficient arrays (..., n), lowest degree first ------------------------------


def _mul(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    shape = np.broadcast_shapes(a.shape[:-1], b.shape[:-1])
    out = np.zeros(shape + (a.shape[-1] + b.shape[-1] - 1,))
    for i in range(a.shape[-1]):
        out[..., i : i + b.shape[-1]] += a[..., i : i + 1] * b
    return out


def _add(a, b, sign=1.0):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = max(a.shape[-1], b.shape[-1])
    out = np.zeros(np.broadcast_shapes(a.shape[:-1], b.shape[:-1]) + (n,))
    out[..., : a.shape[-1]] += a
    out[..., : b.shape[-1]] += sign * b
    return out


def _at(p, lam):
    """Evaluate polynomials ``p (..., n)`` at every ``lam (L,)``: ``(L, ...)`` (Horner)."""
    p = np.asarray(p, dtype=float)
    lam = np.asarray(lam, dtype=float).reshape((-1,) + (1,) * (p.ndim - 1))
    out = np.zeros(lam.shape[:1] + p.shape[:-1])
    for k in range(p.shape[-1] - 1, -1, -1):
        out = out * lam + p[..., k]
    return out


def _roots(polys, lo, hi):
    """Return the real roots in ``(lo, hi)`` of every polynomial row (zero rows skipped).

    Batched by degree: the eigenvalues of the rows' companion matrices.
    """
    polys = np.asarray(polys, dtype=float)
    polys = polys.reshape(-1, polys.shape[-1])
    scale = np.abs(polys).max(-1, keepdims=True)
    live = np.abs(polys) > 1e-13 * np.where(scale > 0, scale, 1.0)
    deg = np.where(live.any(-1), polys.shape[-1] - 1 - np.argmax(live[:, ::-1], -1), 0)
    out = [np.zeros(0)]
    for d in np.unique(deg[deg > 0]).tolist():
        rows = polys[deg == d, : d + 1]
        comp = np.zeros((len(rows), d, d))
        comp[:, 0, :] = -rows[:, d - 1 :: -1] / rows[:, d : d + 1]
        comp[:, np.arange(1, d), np.arange(d - 1)] = 1.0
        r = np.linalg.eigvals(comp).ravel()
        r = r[np.abs(r.imag) <= 1e-9 * (1 + np.abs(r.real))].real
        out.append(r[(r > lo) & (r < hi)])
    return np.unique(np.concatenate(out))


def _cheb_roots(values, size, x):
    """Return the real roots in ``(0, 1)`` of functions given at Chebyshev nodes.

    ``values (L, T)`` of ``T`` polynomials of degree below ``L`` at the nodes ``x (L,)`` of
    ``(-1, 1)`` (``lam = (x + 1) / 2``); ``size (L, T)`` bounds the magnitude of the terms each
    value was summed from: a function within rounding of zero at every node is identically
    zero (it has no sign to change) and is left out.
    """
    cheb = np.polynomial.chebyshev
    live = (np.abs(values) > 1e-10 * size).any(0)
    if not live.any():
        return np.zeros(0)
    coef = np.linalg.solve(cheb.chebvander(x, len(x) - 1), values[:, live])  # (L, T')
    out = [np.zeros(0)]
    for c in coef.T:
        big = np.abs(c) > 1e-14 * np.abs(c).max()
        c = c[: int(np.flatnonzero(big)[-1]) + 1]
        if len(c) < 2:
            continue
        r = cheb.chebroots(c)
        r = r[np.abs(r.imag) <= 1e-6 * (1 + np.abs(r.real))].real  # near-real: a cut
        out.append(0.5 * (r[(r > -1) & (r < 1)] + 1))
    return np.unique(np.concatenate(out))


# -- one interval -------------------------------------------------------------------------


class _Walk:
    """The polynomials of one interval: ``s = a lam``, ``tan(delta / 2) = t0 + b lam``."""

    def __init__(self, ctx, a, b, t0=0.0, edges=None):
        self.ctx, self.a, self.b, self.t0 = ctx, a, b, t0
        self.ep, self.eq = self._near(ctx, a, b) if edges is None else edges
        self.live = np.unique(np.concatenate([self.ep, self.eq]))  # the vertices of those edges
        self._order, self._first, self._det = {}, {}, {}
        tau = np.array([t0, b])  # a line of the box (t0 != 0) gives its own edges
        self.H = _add([1.0], _mul(tau, tau))
        C, S = _add([1.0], _mul(tau, tau), -1.0), 2 * tau
        wx, wy = ctx.w[:, :1], ctx.w[:, 1:]
        self.X, self.Y = _add(C * wx, S * wy), _add(-S * wx, C * wy)  # (V, 3)
        gx, gy = ctx.g
        self.XG, self.YG = _add(C * gx, S * gy), _add(-S * gx, C * gy)  # the torque reference
        nx, ny = ctx.nf[self.ep, :1], ctx.nf[self.ep, 1:]
        self.NX, self.NY = _add(C * nx, S * ny), _add(-S * nx, C * ny)  # (E, 3)
        half = ctx.half
        self.c = np.array([[-half, a], [half, a]])  # band lines lo, hi
        self.cH = _mul(self.c, self.H)  # (2, n)
        P, Q = self.ep, self.eq
        self.D = _add(self.Y[Q], self.Y[P], -1.0)  # (E, 3)
        # band-point candidates (E, 2): u = N / M
        self.N = np.stack([_add(_mul(self.X[P], _add(self.Y[Q], self.cH[i], -1.0)),
                                _mul(self.X[Q], _add(self.cH[i], self.Y[P], -1.0)))
                           for i in (0, 1)], 1)  # fmt: skip
        self.M = np.broadcast_to(_mul(self.H, self.D)[:, None], self.N.shape[:-1] + (5,))

    @staticmethod
    def _near(ctx, a, b):
        """Return the edges (start, end vertices) that can matter anywhere along the interval.

        Nothing farther than ``R = max_opening / 2 + finger_thickness`` from the centre along
        the closing axis is touched or met on the way down: sliding the pads (``b = 0``) keeps
        the frame, so an edge whose ``u`` range misses ``[-R, R]`` never matters; turning them
        (``a = 0``) keeps the band about the centre, so one farther from the centre than
        ``hypot(R, w / 2)`` never does. Leaving them out changes no verdict (those are
        decided on the whole part, :meth:`_Context.holds`) and no root that could.
        """
        P, Q, w = ctx.ep, ctx.eq, ctx.w
        reach = ctx.jaw.max_opening / 2 + ctx.jaw.finger_thickness + 1e-6 * ctx.size
        if b == 0:
            u0, u1 = w[P, 0], w[Q, 0]
            keep = (np.minimum(u0, u1) <= reach) & (np.maximum(u0, u1) >= -reach)
        else:
            d = w[Q] - w[P]
            s = np.clip(-(w[P] * d).sum(-1) / np.maximum((d * d).sum(-1), 1e-300), 0.0, 1.0)
            keep = np.hypot(*(w[P] + s[:, None] * d).T) <= math.hypot(reach, ctx.half)
        return P[keep], Q[keep]

    def structure_events(self):
        """Roots of the polynomials whose signs fix which candidates exist.

        Besides the band lines, a vertex or band point crossing a fixed line ``u = k`` of the
        jaw frame: a jaw's descent face, the back of its finger, its reach
        (:attr:`_Context.marks`), where the candidates a jaw can touch and the descent
        footprints' overlap with the part change.
        """
        return np.concatenate([_roots(p, 0, 1) for p in self.structure_polys()])

    def structure_polys(self):
        """Return the polynomials of :meth:`structure_events`, a list of arrays ``(..., n)``."""
        live = self.live
        lines = _add(self.Y[live, None], self.cH[None], -1.0)  # vertex against band line
        k = np.asarray(self.ctx.marks)[:, None, None]
        at_v = _add(self.X[live][None], k * self.H[None, None], -1.0)
        at_b = _add(self.N[None], k[..., None] * self.M[None], -1.0)
        return [lines, self.NX, self.D, at_v, at_b]

    def candidates(self, lam):
        """Return per jaw side the valid candidates at every ``lam (L,)``.

        Each side: the vertex mask ``(L, V)``, the band-point mask ``(L, E, 2)``, and their
        ``u`` and ``v``.
        """
        ctx = self.ctx
        lam = np.asarray(lam, dtype=float)
        H = _at(self.H, lam)[:, None]
        X, Y = _at(self.X, lam) / H, _at(self.Y, lam) / H  # (L, V)
        c = _at(self.c, lam)  # (L, 2)
        nx = _at(self.NX, lam)  # (L, E)
        inside = (Y >= c[:, :1]) & (Y <= c[:, 1:])
        P, Q = self.ep, self.eq
        with np.errstate(divide="ignore", invalid="ignore"):
            uband = _at(self.N, lam) / _at(self.M, lam)  # (L, E, 2)
        cross = (Y[:, P, None] - c[:, None]) * (Y[:, Q, None] - c[:, None]) <= 0
        cross &= np.isfinite(uband)
        out, tol = [], GEOM_RTOL * ctx.size
        reach = ctx.jaw.max_opening / 2 + tol
        for side, start in zip(ctx.sides, ctx.starts, strict=True):
            face = side * nx >= 0
            vface = np.zeros(X.shape, dtype=bool)
            vface[:, P] = face  # the starts (and the ends) of the edges are distinct
            vface[:, Q] |= face
            vert = inside & vface & (side * (X - start) >= -tol) & (np.abs(X) <= reach)
            with np.errstate(invalid="ignore"):
                band = cross & face[..., None] & (side * (uband - start) >= -tol)
                band &= np.abs(uband) <= reach
            out.append((vert, band, X, Y, uband, np.broadcast_to(c[:, None], band.shape)))
        return out

    def num_den(self, cand):
        """Return the numerator and denominator polynomials of a candidate's ``u``."""
        kind, k, i = cand
        if kind == "v":
            return self.X[k], self.H
        return self.N[k, i], self.M[k, i]

    def touch(self, lam):
        """Return per ``lam (L,)`` the first touches: None if a jaw meets no candidate.

        Else per side the first candidate and the contact ends (lo, hi), each
        ``(kind, index, band line)``.
        """
        tol = GEOM_RTOL * self.ctx.size
        sides, self.valid = [], []
        for side, (vert, band, X, Y, ub, cb) in zip(self.ctx.sides, self.candidates(lam),
                                                    strict=True):  # fmt: skip
            ok = np.concatenate([vert, band.reshape(len(band), -1)], 1)
            self.valid.append(ok)  # (L, V + 2 E): the candidates valid at each lam
            u = np.where(ok, side * np.concatenate([X, ub.reshape(len(ub), -1)], 1), np.inf)
            v = np.concatenate([Y, cb.reshape(len(cb), -1)], 1)
            best = u.min(1, initial=np.inf)
            tied = ok & (u <= best[:, None] + tol)
            lo = np.where(tied, v, np.inf).argmin(1)
            hi = np.where(tied, v, -np.inf).argmax(1)
            sides.append((np.isfinite(best), u.argmin(1), lo, hi))
        nv = len(self.X)

        def ident(k):
            k = int(k)
            return ("v", k, 0) if k < nv else ("e", (k - nv) // 2, (k - nv) % 2)

        out = []
        for r in range(len(lam)):
            if not all(s[0][r] for s in sides):
                out.append(None)
                continue
            out.append([(ident(s[1][r]), (ident(s[2][r]), ident(s[3][r]))) for s in sides])
        return out

    def order_events(self, touches, stop):
        """Return the roots in ``(0, 1)`` of ``u_k - u_first`` and the opening's, per piece.

        The pieces ``k < stop`` of the last :meth:`touch`; the opening is against the jaw's
        limits.

        For each side's first candidate, ``k`` runs over every candidate valid in any piece
        where it is first (a superset of those valid in each piece, which is what changes the
        first touch there); cached by the firsts.
        """
        nv = len(self.X)
        union = {}
        for r in range(stop):
            for j, (first, _) in enumerate(touches[r]):
                m = union.get((j, first))
                union[j, first] = self.valid[j][r] if m is None else m | self.valid[j][r]
        for (j, first), m in union.items():
            dv, db = self.order_polys(first, np.flatnonzero(m[:nv]), np.flatnonzero(m[nv:]))
            self._first[j, first] = np.concatenate([_roots(dv, 0, 1), _roots(db, 0, 1)])
        return [self._pair([t[0] for t in touches[r]]) for r in range(stop)]

    def order_polys(self, first, vk, bk):
        """Return ``u_k - u_first``'s numerators against the vertices ``vk`` and band points ``bk``.

        ``bk`` indexes the band points flattened ``(E * 2)``.
        """
        nf, mf = self.num_den(first)
        dv = _add(_mul(self.X[vk], mf), _mul(nf, self.H), -1.0)
        db = _add(_mul(self.N.reshape(-1, self.N.shape[-1])[bk], mf),
                  _mul(nf, self.M.reshape(-1, self.M.shape[-1])[bk]), -1.0)  # fmt: skip
        return dv, db

    def opening_polys(self, firsts):
        """Return the polynomials of the opening of both sides' firsts against the jaw's limits."""
        (na, ma), (nb, mb) = (self.num_den(f) for f in firsts)
        gap = _add(_mul(nb, ma), _mul(na, mb), -1.0)
        return np.stack([_add(gap, k * _mul(ma, mb), -1.0)
                         for k in (self.ctx.least, self.ctx.jaw.max_opening)])  # fmt: skip

    def _pair(self, firsts):
        """Return the order roots of both sides' firsts and the opening's, on ``(0, 1)``."""
        key = tuple(firsts)
        if key not in self._order:
            found = [self._first[j, f] for j, f in enumerate(firsts)]
            found.append(_roots(self.opening_polys(firsts), 0, 1))
            self._order[key] = np.unique(np.concatenate(found))
        return self._order[key]

    def wrench_rows(self, touch):
        """Return the contact ends' cone-edge wrenches, each scaled by a positive polynomial."""
        mu, rows = self.ctx.mu, []
        for side, (_, ends) in zip(self.ctx.sides, touch, strict=True):
            for cand in dict.fromkeys(ends):  # a point contact once
                kind, k, i = cand[:3]
                for sg in (1.0, -1.0):
                    if kind == "v":
                        fx, fy = side, sg * mu * side  # the face normal (side, 0) and its tangent
                        rows.append([fx * self.H, fy * self.H,
                                     _add(self.X[k] * fy, self.Y[k] * fx, -1.0)])  # fmt: skip
                        continue
                    nx, ny = self.NX[k], self.NY[k]
                    Fx, Fy = _add(nx, ny * (-sg * mu)), _add(ny, nx * (sg * mu))
                    HD = _mul(self.H, self.D[k])
                    rows.append([_mul(Fx, HD), _mul(Fy, HD),
                                 _add(_mul(self.N[k, i], Fy), _mul(_mul(self.c[i], Fx), HD),
                                      -1.0)])  # fmt: skip
        return rows

    def determinant_events(self, touch):
        """Return the roots in ``(0, 1)`` of the determinants of every three wrench rows.

        Cached by the contact ends.
        """
        key = tuple(t[1] for t in touch)
        if key not in self._det:
            roots = self._determinant_roots(touch)
            if self.ctx.min_eps > 0:
                roots = np.concatenate([roots, self._epsilon_roots(touch)])
            self._det[key] = roots
        return self._det[key]

    def epsilon_rows(self, touch):
        """Return the contact ends' cone-edge wrenches as :func:`planargrasp.epsilon` takes them.

        About the torque reference, torques divided by its scale: ``rows (n, 3)`` and
        ``scales (n,)`` of polynomials with every wrench ``w = row / scale`` (a scale's sign is
        constant on a piece: it is one of ``H``, ``H^2 D``, times ``H``).
        """
        mu, rho, rows, scales = self.ctx.mu, self.ctx.rho, [], []
        for side, (_, ends) in zip(self.ctx.sides, touch, strict=True):
            for cand in dict.fromkeys(ends):  # a point contact once
                kind, k, i = cand[:3]
                for sg in (1.0, -1.0):
                    if kind == "v":
                        fx, fy = side * self.H, (sg * mu * side) * self.H
                        tq = _add(self.X[k] * (sg * mu * side), self.Y[k] * side, -1.0)
                        h = self.H
                    else:
                        nx, ny = self.NX[k], self.NY[k]
                        HD = _mul(self.H, self.D[k])
                        Fx, Fy = _add(nx, ny * (-sg * mu)), _add(ny, nx * (sg * mu))
                        fx, fy = _mul(Fx, HD), _mul(Fy, HD)
                        tq = _add(_mul(self.N[k, i], Fy), _mul(_mul(self.c[i], Fx), HD), -1.0)
                        h = _mul(self.H, HD)
                    # about the reference g = (XG, YG) / H: tau - g x f, over H h
                    shift = _add(_mul(self.XG, fy), _mul(self.YG, fx), -1.0)
                    tq = _add(_mul(self.H, tq), shift, -1.0) / rho
                    rows.append([_mul(self.H, fx), _mul(self.H, fy), tq])
                    scales.append(_mul(self.H, h))
        return rows, scales

    def _epsilon_roots(self, touch):
        """Return the roots in ``(0, 1)`` that fix whether ``epsilon >= min_epsilon``.

        Epsilon is the distance from the origin to the nearest facet of the wrenches' hull.
        Which triples are facets changes only where four wrenches become coplanar (the
        determinant of ``[w_a, 1], ..., [w_d, 1]``), and a facet's distance
        ``|det(w_i, w_j, w_k)| / |(w_j - w_i) x (w_k - w_i)|`` crosses ``min_epsilon`` only
        where ``det(W_i, W_j, W_k)^2 h_i^2 - e^2 |(h_i W_j - h_j W_i) x (h_i W_k - h_k W_i)|^2``
        (``w = W / h``) is zero; between the roots of all of them the comparison is that of
        any one placement. They are of high degree on the angle interval (up to 64): each is
        evaluated at Chebyshev nodes from its low-degree factors and its roots are those of
        its Chebyshev interpolant (the colleague matrix), better conditioned than expanded
        monomial coefficients.
        """
        rows, scales = self.epsilon_rows(touch)
        n = len(rows)
        if n < 3:
            return np.zeros(0)
        dr = max(len(x) for r in rows for x in r) - 1
        dh = max(len(h) for h in scales) - 1
        deg = max(6 * dr + 2 * dh, 4 * (dr + dh), 3 * dr + dh, 1)
        x = np.cos(np.pi * (np.arange(deg + 1) + 0.5) / (deg + 1))  # Chebyshev nodes in (-1, 1)
        lam = 0.5 * (x + 1)
        W = np.stack([np.stack([_at(c, lam) for c in r], -1) for r in rows], 1)  # (L, n, 3)
        h = np.stack([_at(c, lam) for c in scales], 1)  # (L, n)
        tri = np.array(list(combinations(range(n), 3)))
        i, j, k = tri.T
        det = np.einsum("lti,lti->lt", W[:, i], np.cross(W[:, j], W[:, k]))
        A = h[:, i, None] * W[:, j] - h[:, j, None] * W[:, i]
        B = h[:, i, None] * W[:, k] - h[:, k, None] * W[:, i]
        e2 = self.ctx.min_eps**2
        cr = (np.cross(A, B) ** 2).sum(-1)
        f = det**2 * h[:, i] ** 2 - e2 * cr
        norm = np.linalg.norm(W, axis=-1)
        size = (norm[:, i] * norm[:, j] * norm[:, k] * np.abs(h[:, i])) ** 2
        size = size + e2 * (np.linalg.norm(A, axis=-1) * np.linalg.norm(B, axis=-1)) ** 2
        funcs, sizes = [f], [size]
        if n >= 4:
            quad = np.array(list(combinations(range(n), 4)))
            Wh = np.concatenate([W, h[..., None]], -1)  # (L, n, 4)
            funcs.append(np.linalg.det(Wh[:, quad]))
            sizes.append(np.prod(np.linalg.norm(Wh, axis=-1)[:, quad], -1))
        return _cheb_roots(np.concatenate(funcs, 1), np.concatenate(sizes, 1), x)

    def _determinant_roots(self, touch):
        det = self.determinant_polys(touch)
        return np.zeros(0) if det is None else _roots(det, 0, 1)

    def determinant_polys(self, touch):
        """Return the determinants ``(T, n)`` of every three wrench rows (None under three)."""
        rows = self.wrench_rows(touch)
        if len(rows) < 3:
            return None
        width = max(len(x) for r in rows for x in r)
        w = np.zeros((len(rows), 3, width))
        for k, r in enumerate(rows):
            for j, x in enumerate(r):
                w[k, j, : len(x)] = x
        idx = np.array(list(combinations(range(len(rows)), 3)))
        r1, r2, r3 = w[idx[:, 0]], w[idx[:, 1]], w[idx[:, 2]]

        def minor(i, j):
            return _add(_mul(r2[:, i], r3[:, j]), _mul(r2[:, j], r3[:, i]), -1.0)

        det = _add(_mul(r1[:, 0], minor(1, 2)), _mul(r1[:, 1], minor(0, 2)), -1.0)
        return _add(det, _mul(r1[:, 2], minor(0, 1)))

    def placements(self, lam):
        """World placements at ``lam (K,)``: closing angles, lateral offsets, descent centres.

        The jaws come down at the planned centre slid by the offset along the pads: along the
        closing axis, at ``u . centre``.
        """
        delta = 2 * np.arctan(self.t0 + self.b * lam)
        th = self.ctx.theta + delta
        v = np.stack([-np.sin(th), np.cos(th)], -1)
        u = np.stack([np.cos(th), np.sin(th)], -1)
        return th, v @ self.ctx.center + self.a * lam, u @ self.ctx.center


def _walk(ctx, a, b):
    """Return the certified extent ``lam*`` in ``[0, 1]`` of one interval (see the notes).

    The roots of the polynomials that fix the candidates cut ``[0, 1]``; in each piece the
    first touches fix the roots of the order polynomials, and in each of those pieces the
    contacts fix the determinants' roots. Every root and one placement between each two are
    decided by the exact kernel, in order, in batches; the walk stops where a jaw meets
    nothing or at the first failure.
    """
    return _walk_on(ctx, _Walk(ctx, a, b))


def _walk_on(ctx, w):
    """Return the certified extent ``lam*`` of the interval of the walk ``w`` (:func:`_walk`)."""
    cuts = np.unique(np.concatenate([[0.0, 1.0], w.structure_events()]))
    for b0 in range(0, len(cuts) - 1, _BLOCK):  # a block of pieces at a time, in order
        part = cuts[b0 : b0 + _BLOCK + 1]
        got, end = _decide_pieces(ctx, w, part)
        if got is not None:
            return got
        if end < part[-1]:
            return end
    return 1.0


#: Pieces of an interval decided together (bounded memory; the walk stops at a failure).
_BLOCK = 256


def _decide_pieces(ctx, w, cuts):
    """Decide the pieces between ``cuts`` in order.

    Returns ``(extent, None)`` at a failure, else ``(None, end)``, where ``end`` is where a
    jaw stops meeting the part (or the last cut).
    """
    touches = w.touch(0.5 * (cuts[:-1] + cuts[1:]))
    stop = next((k for k, t in enumerate(touches) if t is None), len(cuts) - 1)
    crit = [cuts[: stop + 1]]
    for k, r in enumerate(w.order_events(touches, stop)):
        crit.append(r[(r > cuts[k]) & (r < cuts[k + 1])])
    crit = np.unique(np.concatenate(crit))
    touches = w.touch(0.5 * (crit[:-1] + crit[1:]))
    cut = next((k for k, t in enumerate(touches) if t is None), len(crit) - 1)
    more = [crit[: cut + 1]]
    for k in range(cut):
        r = w.determinant_events(touches[k])
        more.append(r[(r > crit[k]) & (r < crit[k + 1])])
    crit = np.unique(np.concatenate(more))
    test = np.sort(np.concatenate([crit, 0.5 * (crit[:-1] + crit[1:])]))
    ok = ctx.holds(*w.placements(test))  # every root and one placement between each two
    if not ok.all():
        f = int(np.argmin(ok))
        if f == 0:
            return float(test[0]), None
        if f % 2:  # a placement between two roots: that whole stretch fails
            return float(test[f - 1]), None
        # a root: the stretch before it holds (its placement did), up to the root; the end is
        # decided too (the pads' touch tolerance can move a jump a hair early)
        return _last_holding(ctx, w, test[f - 1], test[f]), None
    return None, float(crit[-1])


def _last_holding(ctx, w, inside, root):
    """Return the end of a stretch that holds from ``inside`` to just before ``root``, decided."""
    x = root - max(1e-9 * (root - inside), 1e-7)
    for _ in range(40):
        if x > inside and ctx.holds(*w.placements(np.array([x])))[0]:
            return float(x)
        x = root - 8 * (root - x)
    return float(inside)


class _Context:
    """One grasp's data for its walks: the part in the planned jaw frame, the planned edges."""

    def __init__(self, shape, jaw, center, theta, mu, planned, min_eps=0.0, ref=None, rho=1.0):
        p, q, n, ring, _, _ = boundary_edges(shape)
        self.min_eps, self.rho = float(min_eps), float(rho)
        self.ref = np.zeros(2) if ref is None else np.asarray(ref, dtype=float)
        outer = np.arange(len(p))  # every ring: a jaw may come down in a hole or a slot
        self.shape, self.jaw, self.mu, self.size = shape, jaw, mu, shape.size
        # jaw A first: the direction each jaw moves in (+1: towards +u), where it starts
        self.sides = (-1.0, 1.0) if jaw.internal else (1.0, -1.0)
        h0, reach, f = jaw.descent_opening / 2, jaw.max_opening / 2, jaw.finger_thickness
        self.starts = (-h0, h0)
        self.least = jaw.descent_opening if jaw.internal else jaw.min_opening
        self.marks = sorted({x for k in (h0, reach, reach + f, max(h0 - f, 0.0)) for x in (k, -k)})
        self.center, self.theta = np.asarray(center, dtype=float), float(theta)
        self.half = jaw.pad_width / 2
        u0 = np.array([math.cos(theta), math.sin(theta)])
        v0 = np.array([-math.sin(theta), math.cos(theta)])
        self.p, self.q = p[outer], q[outer]
        rel = self.p - self.center
        self.w = np.stack([rel @ u0, rel @ v0], -1)  # vertices (V = E on a closed ring)
        self.g = ((self.ref - self.center) @ u0, (self.ref - self.center) @ v0)
        self.nf = np.stack([n[outer] @ u0, n[outer] @ v0], -1)
        e = len(outer)
        last = np.r_[ring[1:] != ring[:-1], True]  # the last edge of each ring closes it
        head = np.flatnonzero(np.r_[True, ring[1:] != ring[:-1]])
        self.ep = np.arange(e)
        self.eq = np.where(last, head[np.searchsorted(head, self.ep, "right") - 1], self.ep + 1)
        self.planned = [self._edges_at(planned[j]) for j in (0, 1)]

    def _edges_at(self, points):
        """Return the edges (closed segments) through any of ``points (k, 2)``."""
        d = self.q - self.p
        rel = points[:, None] - self.p[None]
        s = np.clip((rel * d).sum(-1) / (d * d).sum(-1), 0.0, 1.0)
        dist = np.hypot(*(rel - s[..., None] * d).transpose(2, 0, 1))
        return np.flatnonzero((dist <= 1e-8 * self.size).any(0))

    def planned_distances(self, pts):
        """Return, per jaw, each contact end's distance ``(K, 2)`` to its nearest planned edge."""
        out = []
        for j, cols in ((0, [0, 1]), (1, [2, 3])):
            e = self.planned[j]
            d = (self.q - self.p)[e]
            rel = pts[:, cols, None] - self.p[e][None, None]
            s = np.clip((rel * d).sum(-1) / (d * d).sum(-1), 0.0, 1.0)
            out.append(np.linalg.norm(rel - s[..., None] * d, axis=-1).min(-1))
        return out

    def _on_planned(self, pts):
        """Whether every contact end of each placement lies on one of its jaw's planned edges."""
        ok = np.ones(len(pts), dtype=bool)
        for dist in self.planned_distances(pts):
            ok &= (dist <= 1e-8 * self.size).all(-1)
        return ok

    def holds(self, theta, offset, along):
        """Return the exact verdicts ``(K,)`` of the placements.

        The jaws come down clear, both pads touch the planned edges, the opening fits, and
        the grasp is force-closure (with ``epsilon >= min_epsilon``).
        """
        jaw, tol = self.jaw, GEOM_RTOL * self.size
        pts, nrm, _, opening, touched = jaw_contacts(self.shape, jaw, theta, offset, along)
        with np.errstate(invalid="ignore"):
            ok = touched & (opening <= jaw.max_opening + tol) & (opening >= self.least - tol)
        if ok.any():
            ok[ok] &= self._on_planned(pts[ok])
        if ok.any():
            ok[ok] &= _distinct(closure.force_closure, pts[ok], nrm[ok], self.mu, validate=False)
        if self.min_eps > 0 and ok.any():
            eps = _distinct(closure.epsilon, pts[ok], nrm[ok], self.mu, center=self.ref,
                            torque_scale=self.rho, validate=False)  # fmt: skip
            ok[ok] &= eps >= self.min_eps
        return ok
