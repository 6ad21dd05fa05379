"""A float-tolerance force-closure test in the manner of planargrasp 0.2 (a baseline only).

The package's kernel decides every determinant sign exactly (a rigorous float filter and an
integer fallback); 0.2 compared each determinant with a tolerance relative to the wrenches'
magnitudes and could be wrong on near-degenerate grasps. 0.2's tuned code left the kernel in
0.5; this is a plain reimplementation of the same rule, for the benchmarks' count of verdicts
a tolerance gets wrong (its speed is not 0.2's). Nothing in ``src/`` uses it.
"""

from itertools import combinations

import numpy as np

RTOL = 64.0 * np.finfo(float).eps


def tolerance_force_closure(points, normals, mu):
    """Force closure of ``(K, m, 2)`` grasps by float determinants with a relative tolerance."""
    p = np.asarray(points, dtype=float)
    n = np.asarray(normals, dtype=float)
    t = np.stack([-n[..., 1], n[..., 0]], -1)
    edges = np.concatenate([n + mu * t, n - mu * t], axis=-2)  # (K, 2m, 2)
    lever = np.concatenate([p, p], axis=-2)
    torque = lever[..., 0] * edges[..., 1] - lever[..., 1] * edges[..., 0]
    w = np.concatenate([edges, torque[..., None]], -1)  # (K, 2m, 3)
    mag = np.abs(w).max(-1)  # (K, 2m)
    k, e = w.shape[:2]
    ok = np.ones(k, dtype=bool)
    rank3 = np.zeros(k, dtype=bool)
    for a, b in combinations(range(e), 2):
        u = np.cross(w[:, a], w[:, b])  # (K, 3)
        d = np.einsum("kj,kcj->kc", u, w)  # (K, 2m)
        tol = RTOL * (mag[:, a] * mag[:, b])[:, None] * mag
        pos = (d > tol).any(1)
        neg = (d < -tol).any(1)
        rank3 |= pos | neg
        ok &= pos == neg
    return ok & rank3
