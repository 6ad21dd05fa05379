"""In the plane: the least per-finger force that holds a task set, in closed form.

With per-finger normal force at most 1, the wrenches a grasp can apply form the Minkowski sum
``Z = sum_j conv({0} u {w_jk})`` over fingers ``j`` of their primitive wrenches ``w_jk``
(the cone edges ``n +- mu t`` of the finger's contacts, unit normal component: a finger's
normal force is the sum of its coefficients). A grasp holds the task set T with per-finger
force F iff ``-T`` lies in ``F Z``; the least such F is

    F = max over facets n of Z of  h_T(-n) / h_Z(n),

(``h`` the support functions), with a facet through the origin (``h_Z(n) = 0``, a grasp that
is not force-closure) making F infinite where ``h_T(-n) > 0``. Every facet normal of a
Minkowski sum of polytopes in R^3 is the cross product of two edge directions of the summands,
so the candidates ``e x e'`` over all pairs of summand edges (both signs) contain every facet;
the others are valid inequalities too (``n . x <= h_Z(n)`` holds on Z for every n), so the
maximum over all candidates is the maximum over the facets. Exact up to rounding (a few ulps
relative to the wrenches); a grasp whose wrenches do not span R^3 goes to the LP.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

#: A support ``h_Z(n)`` (unit n) at most this fraction of the wrenches' size is a facet
#: through the origin (rounding of an exact zero), and a task support within this fraction
#: of the task's size is on the facet.
ZERO_RTOL = 1e-11

#: Below this ratio of the generators' singular values the wrenches do not span R^3.
RANK_RTOL = 1e-10

CHUNK = 2048


def primitive_wrenches(points, normals, mu, center, scale):
    """Cone-edge wrenches ``(G, C, 2, 3)``: force ``n +- mu t`` (unit n), torque in N m per N.

    ``t = (-n_y, n_x)``; edge 0 is ``n + mu t``; torque ``r x f`` about ``center`` with ``r``
    in metres (``scale`` metres per unit).
    """
    p = np.asarray(points, dtype=float)
    n = np.asarray(normals, dtype=float)
    n = n / np.hypot(n[..., 0], n[..., 1])[..., None]
    t = np.stack([-n[..., 1], n[..., 0]], -1)
    r = (p - np.asarray(center, dtype=float)) * scale
    out = np.empty(p.shape[:-1] + (2, 3))
    for e, sgn in enumerate((1.0, -1.0)):
        f = n + sgn * mu * t
        out[..., e, :2] = f
        out[..., e, 2] = r[..., 0] * f[..., 1] - r[..., 1] * f[..., 0]
    return out


def finger_generators(wrenches, groups):
    """``[(G, k_j, 3)]``: the primitive wrenches of each finger's contacts."""
    return [wrenches[:, list(g)].reshape(len(wrenches), -1, 3) for g in groups]


def candidate_normals(gens):
    """Return unit candidate facet normals ``(G, N, 3)`` (both signs) and where they are live."""
    edges = []
    for g in gens:
        pts = np.concatenate([np.zeros((len(g), 1, 3)), g], axis=1)
        i, j = np.triu_indices(pts.shape[1], 1)
        edges.append(pts[:, j] - pts[:, i])
    e = np.concatenate(edges, axis=1)
    a, b = np.array(list(combinations(range(e.shape[1]), 2))).T
    u = np.cross(e[:, a], e[:, b])
    nu = np.linalg.norm(u, axis=-1)
    scale = np.linalg.norm(e[:, a], axis=-1) * np.linalg.norm(e[:, b], axis=-1)
    live = nu > 1e-12 * np.maximum(scale, 1e-300)
    u = u / np.where(live, nu, 1.0)[..., None]
    return np.concatenate([u, -u], axis=1), np.concatenate([live, live], axis=1)


def zonotope_support(n, gens):
    """``h_Z(n) = sum_j max(0, max_k n . w_jk)`` for ``n (G, N, 3)``."""
    out = 0.0
    for g in gens:
        out = out + np.maximum(np.einsum("gnx,gkx->gnk", n, g).max(-1), 0.0)
    return out


def spans_space(gens):
    """``(G,) bool``: the primitive wrenches span R^3 (else Z is flat: use the LP)."""
    allg = np.concatenate(gens, axis=1)
    if allg.shape[1] < 3:
        return np.zeros(len(allg), dtype=bool)
    s = np.linalg.svd(allg, compute_uv=False)
    return s[:, 2] > RANK_RTOL * s[:, 0]


def planar_bounds(gens, tset):
    """Per candidate normal: ``(h_Z(n), h_loads(-n), h_per_kg(-n), live, tolZ, n)``."""
    n, live = candidate_normals(gens)
    hz = zonotope_support(n, gens)
    hl, hm = tset.support_parts(-n)
    size = max(float(np.abs(np.concatenate(gens, axis=1)).max(initial=0.0)), 1e-300)
    return hz, hl, hm, live, ZERO_RTOL * size, n


def required_planar(gens, tset, mass=None, bounds=None):
    """Least per-finger force ``(G,)`` holding the in-plane task set (inf: it cannot).

    Returns ``(force, worst_normal_index, normals)``; ``mass`` overrides the task's;
    ``bounds`` are :func:`planar_bounds` of the same grasps, when already computed.
    """
    hz, hl, hm, live, tol_z, n = planar_bounds(gens, tset) if bounds is None else bounds
    m = tset.mass if mass is None else mass
    ht = hl + m * hm
    tol_t = ZERO_RTOL * np.maximum(np.abs(ht).max(-1, keepdims=True), 1e-300)
    flat = hz <= tol_z
    blocked = (flat & (ht > tol_t) & live).any(-1)
    ratio = np.where(live & ~flat, ht / np.where(flat, 1.0, hz), -np.inf)
    worst = np.argmax(ratio, axis=-1)
    force = np.maximum(ratio[np.arange(len(ratio)), worst], 0.0)
    return np.where(blocked, np.inf, force), worst, n


def payload_planar(gens, tset, max_force, bounds=None):
    """Largest mass (kg) whose mass-scaled loads, with the fixed loads, hold at ``max_force``.

    Each candidate n gives ``h_loads(-n) + s h_per_kg(-n) <= F h_Z(n)``: a bound on ``s``
    from above or below; 0 where no mass holds, inf where the mass does not matter.
    """
    hz, hl, hm, live, tol_z, _ = planar_bounds(gens, tset) if bounds is None else bounds
    flat = hz <= tol_z
    c = np.where(flat, 0.0, max_force * hz) - hl
    tol = ZERO_RTOL * np.maximum(np.abs(hl).max(-1, keepdims=True) + np.abs(hm).max(
        -1, keepdims=True) * max(tset.mass, 1.0), 1e-300)  # fmt: skip
    b = np.where(np.abs(hm) <= tol, 0.0, hm)
    up = np.where(live & (b > 0), c / np.where(b > 0, b, 1.0), np.inf).min(-1)
    low = np.where(live & (b < 0), c / np.where(b < 0, b, 1.0), -np.inf).max(-1)
    bad = (live & (b == 0) & (c < -tol)).any(-1)
    ok = ~bad & (np.maximum(low, 0.0) <= up)
    return np.where(ok, up, 0.0)


def lp_required(gens6, finger, wrenches, *, payload=None, tight=True):
    """Least per-finger force holding every wrench of ``wrenches (V, D)``: one HiGHS LP.

    ``gens6 (K, D)`` are the generators, ``finger (K,)`` the finger of each. Returns
    ``(F, a (V, K))``, ``(inf, None)`` when infeasible. With ``payload=(max_force,
    per_kg (V, D))`` it returns instead the largest ``s >= 0`` such that every
    ``wrenches[v] + s per_kg[v]`` is held at ``max_force`` (0 when none).
    """
    from scipy.optimize import linprog
    from scipy.sparse import csr_matrix, eye, hstack, kron

    gens6 = np.asarray(gens6, dtype=float)
    k, d = gens6.shape
    v = len(wrenches)
    fingers = np.unique(finger)
    s_mat = csr_matrix((np.ones(k), (np.searchsorted(fingers, finger), np.arange(k))),
                       shape=(len(fingers), k))  # fmt: skip
    a_eq = kron(eye(v, format="csr"), csr_matrix(gens6.T), format="csr")
    a_ub = kron(eye(v, format="csr"), s_mat, format="csr")
    col = csr_matrix(np.ones((a_ub.shape[0], 1)))
    opts = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10} \
        if tight else {}  # fmt: skip
    if payload is None:
        res = linprog(np.r_[np.zeros(k * v), 1.0], A_ub=hstack([a_ub, -col]),
                      b_ub=np.zeros(a_ub.shape[0]), A_eq=hstack([a_eq, csr_matrix((v * d, 1))]),
                      b_eq=-np.asarray(wrenches, dtype=float).ravel(), bounds=(0, None),
                      method="highs", options=opts)  # fmt: skip
        if res.status != 0:
            return np.inf, None
        return float(res.x[-1]), res.x[:-1].reshape(v, k)
    fmax, per_kg = payload
    res = linprog(np.r_[np.zeros(k * v), -1.0], A_ub=hstack([a_ub, csr_matrix((a_ub.shape[0], 1))]),
                  b_ub=np.full(a_ub.shape[0], float(fmax)),
                  A_eq=hstack([a_eq, csr_matrix(np.asarray(per_kg, dtype=float).reshape(-1, 1))]),
                  b_eq=-np.asarray(wrenches, dtype=float).ravel(), bounds=(0, None),
                  method="highs", options=opts)  # fmt: skip
    if res.status == 3:
        return np.inf, None
    return (float(res.x[-1]), None) if res.status == 0 else (0.0, None)
