"""Certified regions of parallel-jaw grasps: the lateral offsets and closing angles that hold.

A jaw grasp is a closing axis (angle ``theta``) and a lateral offset of the pads. Its region is
two intervals about the planned placement, each with the other held: of the pads' lateral
offset ``s`` (the pads slid sideways, the axis fixed) and of the closing angle ``delta`` (the
jaws turned about their centre, the offset fixed), such that at **every** placement inside,
both pads touch the part on the edges they touched as planned (a contact end may run up to,
and stop on, a vertex of its edge), the opening fits the jaw, and the grasp is force-closure.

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
or not, an edge parallel to the closing axis (``Y_Q - Y_P``), and which candidate lies first
(the numerator of ``u_k - u_first``). Between their real roots the pads touch the same points
of the same kind, each moving along its polynomial path; and then the grasp's cone-edge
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

The walk runs up to the part's size in offset and :data:`MAX_ANGLE` degrees each way in angle.
On a flattened curve the pads change vertices at every edge, so the region there is the run of
the one edge or vertex they touched (certified, smaller than the true curve would allow).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from planargrasp import closure
from planargrasp.grippers._jaw import GEOM_RTOL, boundary_edges, jaw_contacts
from planargrasp.grippers._jaw_plan import _distinct

#: The angle interval is searched up to this many degrees each way of the planned axis.
MAX_ANGLE = 30.0


@dataclass(frozen=True, eq=False)
class JawRegion:
    """The certified region of one parallel-jaw grasp (see the module notes).

    Attributes
    ----------
    offset_lo, offset_hi : float
        The lateral offsets of the pads, relative to the planned one (shape units, along
        ``(-sin theta, cos theta)``), from ``offset_lo <= 0`` to ``offset_hi >= 0``, the axis
        held. NaN when the grasp is not force-closure.
    angle_lo, angle_hi : float
        The closing angles relative to the planned one (radians, the jaws turned about their
        centre), the offset held. NaN when the grasp is not force-closure.
    force_closure : bool
        The exact verdict of the planned placement.
    """

    offset_lo: float
    offset_hi: float
    angle_lo: float
    angle_hi: float
    force_closure: bool

    @property
    def tolerance(self) -> float:
        """float : The certified half-width of the offset interval (0 if not force-closure)."""
        if not self.force_closure:
            return 0.0
        return float(min(-self.offset_lo, self.offset_hi))

    def to_json(self) -> dict:
        """Return ``{"offset": [lo, hi], "angle_deg": [lo, hi]}`` (None if not force-closure)."""
        if not self.force_closure:
            return {"offset": None, "angle_deg": None}
        return {
            "offset": [float(self.offset_lo), float(self.offset_hi)],
            "angle_deg": [math.degrees(self.angle_lo), math.degrees(self.angle_hi)],
        }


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


def _value(p, lam):
    """Evaluate polynomials ``p (..., n)`` at ``lam`` (scalar)."""
    return np.polynomial.polynomial.polyval(lam, np.moveaxis(p, -1, 0))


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


# -- one interval -------------------------------------------------------------------------


class _Walk:
    """The polynomials of one interval: ``s = a lam``, ``tan(delta / 2) = b lam``."""

    def __init__(self, ctx, a, b):
        self.ctx, self.a, self.b = ctx, a, b
        tau = np.array([0.0, b])
        self.H = _add([1.0], _mul(tau, tau))
        C, S = _add([1.0], _mul(tau, tau), -1.0), 2 * tau
        wx, wy = ctx.w[:, :1], ctx.w[:, 1:]
        self.X, self.Y = _add(C * wx, S * wy), _add(-S * wx, C * wy)  # (V, 3)
        nx, ny = ctx.nf[:, :1], ctx.nf[:, 1:]
        self.NX, self.NY = _add(C * nx, S * ny), _add(-S * nx, C * ny)  # (E, 3)
        half = ctx.half
        self.c = np.array([[-half, a], [half, a]])  # band lines lo, hi
        self.cH = _mul(self.c, self.H)  # (2, n)
        P, Q = ctx.ep, ctx.eq
        self.D = _add(self.Y[Q], self.Y[P], -1.0)  # (E, 3)
        # band-point candidates (E, 2): u = N / M
        self.N = np.stack([_add(_mul(self.X[P], _add(self.Y[Q], self.cH[i], -1.0)),
                                _mul(self.X[Q], _add(self.cH[i], self.Y[P], -1.0)))
                           for i in (0, 1)], 1)  # fmt: skip
        self.M = np.broadcast_to(_mul(self.H, self.D)[:, None], self.N.shape[:-1] + (5,))

    def structure_events(self):
        """Roots of the polynomials whose signs fix which candidates exist."""
        lines = _add(self.Y[:, None], self.cH[None], -1.0)  # vertex against band line
        return np.concatenate([_roots(lines, 0, 1), _roots(self.NX, 0, 1), _roots(self.D, 0, 1)])

    def candidates(self, lam):
        """Return per jaw side the valid candidates at ``lam``.

        Each side: the vertex mask ``(V,)``, the band-point mask ``(E, 2)``, and their ``u``
        and ``v``.
        """
        ctx = self.ctx
        H = _value(self.H, lam)
        X, Y = _value(self.X, lam) / H, _value(self.Y, lam) / H
        c = _value(self.c, lam)
        nx = _value(self.NX, lam)
        inside = (Y >= c[0]) & (Y <= c[1])
        P, Q = ctx.ep, ctx.eq
        with np.errstate(divide="ignore", invalid="ignore"):
            uband = _value(self.N, lam) / _value(self.M, lam)  # (E, 2)
        cross = ((Y[P][:, None] - c[None]) * (Y[Q][:, None] - c[None]) <= 0) & np.isfinite(uband)
        out = []
        for side in (1.0, -1.0):
            face = side * nx >= 0
            vert = inside & (np.bincount(P, face, len(X)) + np.bincount(Q, face, len(X)) > 0)
            band = cross & face[:, None]
            out.append((vert, band, X, Y, uband, np.broadcast_to(c, band.shape)))
        return out

    def num_den(self, cand):
        """Return the numerator and denominator polynomials of a candidate's ``u``."""
        kind, k, i = cand
        if kind == "v":
            return self.X[k], self.H
        return self.N[k, i], self.M[k, i]

    def touch(self, lam):
        """Per side: the first candidate, the valid ones, and the contact ends (lo, hi)."""
        tol = GEOM_RTOL * self.ctx.size
        out = []
        for side, (vert, band, X, Y, ub, cb) in zip((1.0, -1.0), self.candidates(lam),
                                                    strict=True):  # fmt: skip
            if not (vert.any() or band.any()):
                return None
            ids = [("v", int(k), 0) for k in np.flatnonzero(vert)]
            ids += [("e", int(e), int(i)) for e, i in zip(*np.nonzero(band), strict=True)]
            u = side * np.concatenate([X[vert], ub[band]])
            v = np.concatenate([Y[vert], cb[band]])
            tied = np.flatnonzero(u <= u.min() + tol)
            ends = (ids[tied[np.argmin(v[tied])]], ids[tied[np.argmax(v[tied])]])
            out.append((ids[int(np.argmin(u))], (vert, band), ends))
        return out

    def order_events(self, touch, lo, hi):
        """Roots in ``(lo, hi)`` of ``u_k - u_first`` for every valid candidate, both sides."""
        found = []
        for first, (vert, band), _ in touch:
            nf, mf = self.num_den(first)
            dv = _add(_mul(self.X[vert], mf), _mul(nf, self.H), -1.0)
            db = _add(_mul(self.N[band], mf), _mul(nf, self.M[band]), -1.0)
            found += [_roots(dv, lo, hi), _roots(db, lo, hi)]
        return np.concatenate(found)

    def wrench_rows(self, touch):
        """Return the contact ends' cone-edge wrenches, each scaled by a positive polynomial."""
        mu, rows = self.ctx.mu, []
        for side, (_, _, ends) in zip((1.0, -1.0), touch, strict=True):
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

    def determinant_events(self, touch, lo, hi):
        """Roots in ``(lo, hi)`` of the determinants of every three wrench rows."""
        rows = self.wrench_rows(touch)
        if len(rows) < 3:
            return np.zeros(0)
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
        det = _add(det, _mul(r1[:, 2], minor(0, 1)))
        return _roots(det, lo, hi)

    def placements(self, lam):
        """World closing angles and lateral offsets at ``lam (K,)``."""
        delta = 2 * np.arctan(self.b * lam)
        th = self.ctx.theta + delta
        v = np.stack([-np.sin(th), np.cos(th)], -1)
        return th, v @ self.ctx.center + self.a * lam


def _walk(ctx, a, b):
    """Return the certified extent ``lam*`` in ``[0, 1]`` of one interval (see the notes)."""
    w = _Walk(ctx, a, b)
    cuts = np.unique(np.concatenate([[0.0, 1.0], w.structure_events()]))
    good = 0.0
    for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
        t = w.touch(0.5 * (lo + hi))
        if t is None:
            return good
        sub = np.unique(np.concatenate([[lo, hi], w.order_events(t, lo, hi)]))
        crit = [np.zeros(0)]
        for slo, shi in zip(sub[:-1], sub[1:], strict=True):
            ts = w.touch(0.5 * (slo + shi))
            if ts is None:
                crit.append([slo])
                break
            crit.append([slo, shi])
            crit.append(w.determinant_events(ts, slo, shi))
        crit = np.unique(np.concatenate(crit))
        test = np.sort(np.concatenate([crit, 0.5 * (crit[:-1] + crit[1:])]))
        ok = ctx.holds(*w.placements(test))  # one batch: every root and one between each two
        if not ok.all():
            f = int(np.argmin(ok))
            if f == 0:
                return good
            if f % 2:  # a placement between two roots: that whole stretch fails
                return float(test[f - 1])
            # a root: the stretch before it holds (its placement did), up to the root; the
            # end is decided too (the pads' touch tolerance can move a jump a hair early)
            return _last_holding(ctx, w, test[f - 1], test[f])
        if crit[-1] < hi:
            return float(crit[-1])
        good = float(hi)
    return good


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

    def __init__(self, shape, jaw, center, theta, mu, planned):
        p, q, n, ring, _, _ = boundary_edges(shape)
        outer = np.flatnonzero(ring == 0)
        self.shape, self.jaw, self.mu, self.size = shape, jaw, mu, shape.size
        self.center, self.theta = np.asarray(center, dtype=float), float(theta)
        self.half = jaw.pad_width / 2
        u0 = np.array([math.cos(theta), math.sin(theta)])
        v0 = np.array([-math.sin(theta), math.cos(theta)])
        self.p, self.q = p[outer], q[outer]
        rel = self.p - self.center
        self.w = np.stack([rel @ u0, rel @ v0], -1)  # vertices (V = E on a closed ring)
        self.nf = np.stack([n[outer] @ u0, n[outer] @ v0], -1)
        e = len(outer)
        self.ep, self.eq = np.arange(e), (np.arange(e) + 1) % e
        self.planned = [self._edges_at(planned[j]) for j in (0, 1)]

    def _edges_at(self, points):
        """Return the outer edges (closed segments) through any of ``points (k, 2)``."""
        d = self.q - self.p
        rel = points[:, None] - self.p[None]
        s = np.clip((rel * d).sum(-1) / (d * d).sum(-1), 0.0, 1.0)
        dist = np.hypot(*(rel - s[..., None] * d).transpose(2, 0, 1))
        return np.flatnonzero((dist <= 1e-8 * self.size).any(0))

    def _on_planned(self, pts):
        """Whether every contact end of each placement lies on one of its jaw's planned edges."""
        ok = np.ones(len(pts), dtype=bool)
        for j, cols in ((0, [0, 1]), (1, [2, 3])):
            e = self.planned[j]
            d = (self.q - self.p)[e]
            rel = pts[:, cols, None] - self.p[e][None, None]
            s = np.clip((rel * d).sum(-1) / (d * d).sum(-1), 0.0, 1.0)
            dist = np.linalg.norm(rel - s[..., None] * d, axis=-1)
            ok &= (dist <= 1e-8 * self.size).any(-1).all(-1)
        return ok

    def holds(self, theta, offset):
        """Exact verdicts ``(K,)``: both pads touch the planned edges, fit, force closure."""
        jaw, tol = self.jaw, GEOM_RTOL * self.size
        pts, nrm, _, opening, touched = jaw_contacts(self.shape, jaw, theta, offset)
        ok = touched & (opening <= jaw.max_opening + tol) & (opening >= jaw.min_opening - tol)
        if ok.any():
            ok[ok] &= self._on_planned(pts[ok])
        if ok.any():
            ok[ok] &= _distinct(closure.force_closure, pts[ok], nrm[ok], self.mu, validate=False)
        return ok


def jaw_regions(shape, jaw, center, theta, mu, *, max_angle: float = MAX_ANGLE) -> list:
    """Certified regions of parallel-jaw grasps (see the module notes).

    Parameters
    ----------
    shape : Shape
    jaw : ParallelJaw
    center : (G, 2) float
        The planned jaw centres.
    theta : (G,) float
        The planned closing angles (radians).
    mu : float
    max_angle : float, default 30
        How far, in degrees, the angle interval is searched each way.

    Returns
    -------
    list of JawRegion

    Examples
    --------
    A box held across its 20-wide faces by 10-wide pads: the pads slide until their ends reach
    the faces' ends (15 either way), whatever the friction.

    >>> import planargrasp as pg
    >>> from planargrasp.grippers import ParallelJaw
    >>> box = pg.load([(-20, -10), (20, -10), (20, 10), (-20, 10)])
    >>> r = jaw_regions(box, ParallelJaw(30, pad_width=10), [[0, 0]], [math.pi / 2], 0.5)[0]
    >>> round(r.offset_lo, 6), round(r.offset_hi, 6)
    (-15.0, 15.0)
    """
    center = np.asarray(center, dtype=float).reshape(-1, 2)
    theta = np.asarray(theta, dtype=float).reshape(-1)
    v = np.stack([-np.sin(theta), np.cos(theta)], -1)
    pts, nrm, _, _, touched = jaw_contacts(shape, jaw, theta, (v * center).sum(-1))
    b = math.tan(math.radians(max_angle) / 2)
    out = []
    for k in range(len(theta)):
        ctx = _Context(shape, jaw, center[k], theta[k], mu, (pts[k, :2], pts[k, 2:]))
        if not (touched[k] and ctx.holds(theta[k : k + 1], v[k : k + 1] @ center[k])[0]):
            nan = math.nan
            out.append(JawRegion(nan, nan, nan, nan, False))
            continue
        reach = shape.size
        lo, hi = (-reach * _walk(ctx, -reach, 0.0), reach * _walk(ctx, reach, 0.0))
        a_lo = -2 * math.atan(b * _walk(ctx, 0.0, -b))
        a_hi = 2 * math.atan(b * _walk(ctx, 0.0, b))
        out.append(JawRegion(lo, hi, a_lo, a_hi, True))
    return out
