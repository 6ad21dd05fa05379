"""Slow, independent references for the force-closure tests (one grasp at a time).

- :func:`fc_fraction`: exact rational decision (``fractions.Fraction``) by brute-force facet
  enumeration of the convex hull of the primitive wrenches: the origin is strictly inside iff
  the hull is 3-dimensional and the origin lies strictly on the inner side of every plane
  through three wrenches that has all wrenches on one closed side.
- :func:`fc_lp`: four HiGHS feasibility programs: the closed cone of the wrenches is R^3 iff it
  contains the four vectors ``e_x, e_y, e_z, -(1, 1, 1)``.
- :func:`epsilon_hull`: Ferrari-Canny L1 from ``scipy.spatial.ConvexHull``.
- :func:`epsilon_linf_hull`: the L-infinity variant from the hull of the Minkowski sum.
"""

from __future__ import annotations

from fractions import Fraction
from itertools import combinations

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull


def wrenches_exact(points, normals, mu, center=(0, 0), torque_scale=1):
    """Primitive wrenches as tuples of Fractions (normals not normalised)."""
    mu = Fraction(mu)
    cx, cy = (Fraction(v) for v in center)
    rho = Fraction(torque_scale)
    out = []
    for (px, py), (nx, ny) in zip(points, normals, strict=True):
        px, py, nx, ny = (Fraction(v) for v in (px, py, nx, ny))
        tx, ty = -ny, nx
        for s in (1, -1):
            fx, fy = nx + s * mu * tx, ny + s * mu * ty
            out.append((fx, fy, ((px - cx) * fy - (py - cy) * fx) / rho))
    return out


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def fc_fraction(points, normals, mu, center=(0, 0), torque_scale=1):
    """Exact strict force closure of one grasp (integer/rational inputs)."""
    w = wrenches_exact(points, normals, mu, center, torque_scale)
    full = False
    for a, b, c in combinations(range(len(w)), 3):
        u = _cross(_sub(w[b], w[a]), _sub(w[c], w[a]))
        if u == (0, 0, 0):
            continue
        vals = [_dot(u, _sub(x, w[a])) for x in w]
        if any(v != 0 for v in vals):
            full = True
        if all(v >= 0 for v in vals) or all(v <= 0 for v in vals):
            side = 1 if any(v > 0 for v in vals) else -1 if any(v < 0 for v in vals) else 0
            origin = -_dot(u, w[a])
            if side == 0 or not (origin * side > 0):
                return False
    return full


def paper_fraction(points, normals, mu):
    """Eq. (23) of Bounab et al. in exact rational arithmetic (the mathematics, not floats).

    The X and Y components of the ``2 m`` cone edges take both strict signs, and about every
    intersection point ``B`` of an edge line of one contact with a non-parallel edge line of
    another, the torques ``(p_r - B) x f_r`` of the other edges take both strict signs (the
    two edges through ``B`` have torque exactly zero and are left out).
    """
    w = wrenches_exact(points, normals, mu)
    pts = [tuple(Fraction(v) for v in p) for p in points for _ in range(2)]
    f = [(x[0], x[1]) for x in w]
    for comp in range(2):
        if not (any(v[comp] > 0 for v in f) and any(v[comp] < 0 for v in f)):
            return False
    n = len(f)
    for a in range(n):
        for b in range(n):
            if a // 2 >= b // 2:
                continue
            den = f[a][0] * f[b][1] - f[a][1] * f[b][0]
            if den == 0:
                continue  # parallel edge lines: no test point (the case eq. 22 misses)
            # B = p_a + s f_a with (p_b - p_a) x f_b = s (f_a x f_b)
            dx, dy = pts[b][0] - pts[a][0], pts[b][1] - pts[a][1]
            s = (dx * f[b][1] - dy * f[b][0]) / den
            bx, by = pts[a][0] + s * f[a][0], pts[a][1] + s * f[a][1]
            tq = [
                (pts[r][0] - bx) * f[r][1] - (pts[r][1] - by) * f[r][0]
                for r in range(n)
                if r not in (a, b)
            ]
            if not (any(t > 0 for t in tq) and any(t < 0 for t in tq)):
                return False
    return True


def resists_fraction(points, normals, mu, wrench, center=(0, 0), torque_scale=1):
    """Exact equilibrium test: is ``-wrench`` a non-negative combination of the wrenches?

    Fourier-Motzkin-free brute force: ``-wrench`` is in the closed cone of the generators
    iff it is ``0`` or lies in the cone of some linearly independent subset of at most three
    of them (Caratheodory), each decided by solving the small system exactly.
    """
    w = wrenches_exact(points, normals, mu, center, torque_scale)
    v = tuple(-Fraction(x) for x in wrench)
    if not any(v):
        return True
    for r in (1, 2, 3):
        for sub in combinations(w, r):
            lam = _solve_nonneg(sub, v)
            if lam is not None:
                return True
    return False


def _solve_nonneg(gens, v):
    """Non-negative ``lam`` with ``sum lam_i g_i = v`` for independent ``gens``, else None."""
    r = len(gens)
    # least-squares-free: pick r independent rows of the 3 x r system and check the rest
    for rows in combinations(range(3), r):
        a = [[gens[j][i] for j in range(r)] for i in rows]
        b = [v[i] for i in rows]
        sol = _gauss(a, b)
        if sol is None:
            continue
        if all(sum(gens[j][i] * sol[j] for j in range(r)) == v[i] for i in range(3)):
            return sol if all(x >= 0 for x in sol) else None
        return None
    return None


def _gauss(a, b):
    """Exact solution of the square system ``a x = b`` (Fractions), None when singular."""
    n = len(a)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for c in range(n):
        piv = next((r for r in range(c, n) if m[r][c] != 0), None)
        if piv is None:
            return None
        m[c], m[piv] = m[piv], m[c]
        for r in range(n):
            if r != c and m[r][c] != 0:
                k = m[r][c] / m[c][c]
                m[r] = [x - k * y for x, y in zip(m[r], m[c], strict=True)]
    return [m[i][n] / m[i][i] for i in range(n)]


def wrenches_float(points, normals, mu, center=(0.0, 0.0), torque_scale=1.0, unit=True):
    """Primitive wrenches ``(2 m, 3)`` as floats; normals normalised when ``unit``."""
    p = np.asarray(points, float)
    n = np.asarray(normals, float)
    if unit:
        n = n / np.linalg.norm(n, axis=1, keepdims=True)
    t = np.stack([-n[:, 1], n[:, 0]], 1)
    rows = []
    for i in range(len(p)):
        for s in (1.0, -1.0):
            f = n[i] + s * mu * t[i]
            r = p[i] - np.asarray(center, float)
            rows.append([f[0], f[1], (r[0] * f[1] - r[1] * f[0]) / torque_scale])
    return np.array(rows)


def fc_lp(points, normals, mu, center=(0.0, 0.0), torque_scale=1.0):
    """Force closure by four HiGHS feasibility programs (cone contains a positive basis)."""
    w = wrenches_float(points, normals, mu, center, torque_scale)
    w = w / np.linalg.norm(w, axis=1, keepdims=True)
    n = w.shape[0]
    for v in ([1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [-1.0, -1.0, -1.0]):
        res = linprog(
            np.zeros(n),
            A_eq=w.T,
            b_eq=np.array(v),
            bounds=[(0, None)] * n,
            method="highs",
            options={"primal_feasibility_tolerance": 1e-9},
        )
        if res.status != 0:
            return False
    return True


def _rank3(w):
    return w.shape[0] >= 4 and np.linalg.matrix_rank(w - w.mean(0), tol=1e-9) == 3


def epsilon_hull(points, normals, mu, center=(0.0, 0.0), torque_scale=1.0):
    """Ferrari-Canny L1 from scipy ConvexHull (0 when the origin is not strictly inside)."""
    w = wrenches_float(points, normals, mu, center, torque_scale)
    if not _rank3(w):
        return 0.0
    eq = ConvexHull(w).equations
    d = -eq[:, 3]
    return float(d.min()) if d.min() > 0 else 0.0


def epsilon_linf_hull(points, normals, mu, center=(0.0, 0.0), torque_scale=1.0):
    """L-infinity variant: the hull of all sums of one point of each ``{0, w_i1, w_i2}``."""
    w = wrenches_float(points, normals, mu, center, torque_scale).reshape(-1, 2, 3)
    opts = [np.zeros(3)]
    sums = np.zeros((1, 3))
    for i in range(w.shape[0]):
        opts = np.stack([np.zeros(3), w[i, 0], w[i, 1]])
        sums = (sums[:, None, :] + opts[None, :, :]).reshape(-1, 3)
    if not _rank3(sums):
        return 0.0
    eq = ConvexHull(sums).equations
    d = -eq[:, 3]
    return float(d.min()) if d.min() > 0 else 0.0


def min_friction_scan(points, normals):
    """Least friction coefficient of one grasp by a linear scan (slow reference).

    The candidate values are the positive real roots (``numpy.roots``) of every determinant
    ``det(w_a, w_b, w_c)`` as a polynomial in ``mu``; the verdict of
    :func:`planargrasp.force_closure` is evaluated at the midpoint of every interval between
    consecutive candidates (and past the last), and the result is the left end of the first
    force-closure interval.
    """
    from planargrasp import force_closure

    p = np.asarray(points, float)
    n = np.asarray(normals, float)
    p = p - p.mean(0)
    if force_closure(p, n, 0.0):
        return 0.0
    t = np.stack([-n[:, 1], n[:, 0]], 1)
    a = np.column_stack([n, p[:, 0] * n[:, 1] - p[:, 1] * n[:, 0]])
    b = np.column_stack([t, p[:, 0] * t[:, 1] - p[:, 1] * t[:, 0]])
    edges = [(a[i], s * b[i]) for i in range(len(p)) for s in (1.0, -1.0)]
    cand = [0.0]
    for (x0, x1), (y0, y1), (z0, z1) in combinations(edges, 3):
        # det(x0 + mu x1, y0 + mu y1, z0 + mu z1), coefficients by sampling at 4 points
        mus = np.array([0.0, 1.0, -1.0, 2.0])
        vals = [np.linalg.det(np.stack([x0 + u * x1, y0 + u * y1, z0 + u * z1])) for u in mus]
        coef = np.polyfit(mus, vals, 3)
        scale = np.abs(coef).max()
        if scale == 0:
            continue
        coef = np.where(np.abs(coef) <= 1e-12 * scale, 0.0, coef)
        r = np.roots(np.trim_zeros(coef, "f")) if np.any(coef) else np.empty(0)
        r = r.real[np.abs(r.imag) <= 1e-7 * (1 + np.abs(r.real))]
        cand.extend(r[r > 0].tolist())
    c = np.unique(cand)
    tests = np.concatenate([(c[:-1] + c[1:]) / 2, [2 * c[-1] + 1]])
    for left, mu in zip(c, tests, strict=True):
        if force_closure(p, n, mu):
            return float(left)
    return float("inf")


def min_friction_fraction_bracket(points, normals, lo, hi):
    """True when the grasp is not FC at ``lo`` and is FC at ``hi`` (exact)."""
    return (not fc_fraction(points, normals, lo)) and fc_fraction(points, normals, hi)


__all__ = [
    "epsilon_hull",
    "epsilon_linf_hull",
    "fc_fraction",
    "fc_lp",
    "min_friction_fraction_bracket",
    "min_friction_scan",
    "paper_fraction",
    "resists_fraction",
    "wrenches_exact",
    "wrenches_float",
]
