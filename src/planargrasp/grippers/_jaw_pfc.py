"""The probability of closure of parallel-jaw grasps under the part's pose error.

The model: the part lies displaced by a small rigid motion (normal ``x, y`` shifts and a rotation
about its centroid, standard deviations ``pose_sigma``, as
:func:`planargrasp.robust.closure_probability` draws them); the jaws do not move: they come down
where they were planned (same centre, closing axis and lateral offset in the world; external
jaws ``max_opening`` apart, internal ones closed) and close (open) until both pads touch. Seen
from the part, the jaws are moved by the inverse motion; what they touch is decided for every
sample at once by the planner's own placement rule (:func:`~planargrasp.grippers.jaw_contacts`
from the planned descent position), and every sample is decided by the exact kernel. A sample
misses (is not force-closure) when the descent footprint of a jaw now overlaps the displaced
part (a collision on the way down: the part has moved under a finger), when a pad meets
nothing within the jaw's reach, when the opening does not fit, or when the contacts are not
force-closure.

A pad's contact is where its face touches: it cannot slip along the face independently of the
part, and its normal is the face's (or the edge's, for a pad corner), so the contact noise of
point fingers (``slip_sigma``, ``normal_sigma``) has no meaning here; the friction noise
(``mu_sigma``) applies as for point fingers.
"""

from __future__ import annotations

import math

import numpy as np

from planargrasp import closure
from planargrasp.grippers._jaw import GEOM_RTOL, jaw_contacts
from planargrasp.grippers._jaw_plan import _distinct
from planargrasp.robust import (
    Probability,
    friction_probability,
    noise_model,
    sample_friction,
    wilson,
)


def displaced_jaws(shape, center, theta, dx, dy, dyaw):
    """Return the planned jaw seen from the displaced part: closing angle and lateral offset.

    The part moved by ``x -> R(dyaw) (x - c) + c + (dx, dy)`` (``c`` its centroid, ``dyaw`` in
    radians); in the part's own frame the jaw at ``center (2,)`` or ``(K, 2)``, ``theta`` is at
    the angle ``theta - dyaw`` with its centre at ``R(-dyaw) (center - c - d) + c``. Returns the
    angles
    ``(K,)``, the lateral offsets ``(K,)`` and the centres' positions along the closing axis
    ``(K,)`` (``u . centre``, where the open jaws are centred).
    """
    c = np.asarray(shape.centroid, dtype=float)
    rel = np.asarray(center, dtype=float) - c
    ox, oy = rel[..., 0] - dx, rel[..., 1] - dy
    cs, sn = np.cos(dyaw), np.sin(dyaw)
    cx, cy = cs * ox + sn * oy + c[0], -sn * ox + cs * oy + c[1]
    th = theta - dyaw
    u_x, u_y = np.cos(th), np.sin(th)
    return th, -u_y * cx + u_x * cy, u_x * cx + u_y * cy


def _decide(points, normals, mus):
    """Exact force closure of jaw grasps ``(K, 4, 2)``, each at its own friction ``mus (K,)``."""
    out = np.zeros(len(points), dtype=bool)
    if (mus == mus[0]).all():
        return _distinct(closure.force_closure, points, normals, float(mus[0]), validate=False)
    # a friction per sample: group by the point contacts as _distinct does, slicing mu
    a_pt = (points[:, 0] == points[:, 1]).all(-1) & (normals[:, 0] == normals[:, 1]).all(-1)
    b_pt = (points[:, 2] == points[:, 3]).all(-1) & (normals[:, 2] == normals[:, 3]).all(-1)
    for a in (False, True):
        for b in (False, True):
            sel = np.flatnonzero((a_pt == a) & (b_pt == b))
            if sel.size:
                cols = [0] + ([] if a else [1]) + [2] + ([] if b else [3])
                out[sel] = closure.force_closure(points[sel][:, cols], normals[sel][:, cols],
                                                 mus[sel], validate=False)  # fmt: skip
    return out


def jaw_probability(shape, jaw, center, theta, mu, *, pose_sigma, mu_sigma=0.0,
                    mu_dist="normal", samples=10_000, rng=None) -> Probability:  # fmt: skip
    """Probability of force closure of parallel-jaw grasps under the part's pose error.

    See the module notes for the model. The options are trusted (checked once by
    :class:`~planargrasp.params.PlanParams`).

    Parameters
    ----------
    shape : Shape
    jaw : ParallelJaw
    center : (G, 2) float
        The planned jaw centres.
    theta : (G,) float
        The planned closing angles (radians).
    mu : float
    pose_sigma : (3,) float or None
        Standard deviations of the part's ``x``, ``y`` (shape units) and rotation (degrees).
        None: no pose error; the probability is then exact over the friction alone
        (``1 - F(min_friction)``), with ``samples`` 0.
    mu_sigma : float, default 0
    mu_dist : {"normal", "uniform"}
    samples : int, default 10000
        Samples per grasp.
    rng : numpy.random.Generator
        The random source (the samples of grasp ``k`` are drawn after those of ``k - 1``).

    Returns
    -------
    Probability
    """
    center = np.asarray(center, dtype=float).reshape(-1, 2)
    theta = np.asarray(theta, dtype=float).reshape(-1)
    g = len(theta)
    if pose_sigma is None or not any(pose_sigma):
        return _friction_only(shape, jaw, center, theta, mu, mu_sigma, mu_dist)
    sx, sy, sth = (float(v) for v in pose_sigma)
    hits = np.zeros(g, dtype=np.int64)
    tol = GEOM_RTOL * shape.size
    least = jaw.descent_opening if jaw.internal else jaw.min_opening
    for k in range(g):
        dx = rng.normal(0.0, sx, samples) if sx else np.zeros(samples)
        dy = rng.normal(0.0, sy, samples) if sy else np.zeros(samples)
        dyaw = np.radians(rng.normal(0.0, sth, samples)) if sth else np.zeros(samples)
        mus = sample_friction(rng, mu, mu_sigma, mu_dist, samples)
        th, t, mid = displaced_jaws(shape, center[k], theta[k], dx, dy, dyaw)
        pts, nrm, _, opening, touched = jaw_contacts(shape, jaw, th, t, mid)
        with np.errstate(invalid="ignore"):
            ok = touched & (opening <= jaw.max_opening + tol) & (opening >= least - tol)
        sel = np.flatnonzero(ok)
        if sel.size:
            hits[k] = int(_decide(pts[sel], nrm[sel], mus[sel]).sum())
    drawn = np.full(g, samples, dtype=np.int64)
    low, high = wilson(hits, drawn)
    model = noise_model(0.0, 0.0, mu, mu_sigma, mu_dist, pose_sigma)
    return Probability(value=hits / drawn, low=low, high=high, samples=drawn, model=model)


def _friction_only(shape, jaw, center, theta, mu, mu_sigma, mu_dist):
    """Return the exact probability of closure of the planned jaw grasps over the friction alone."""
    th, t, mid = displaced_jaws(shape, center, theta, 0.0, 0.0, 0.0)
    pts, nrm, _, _, _ = jaw_contacts(shape, jaw, th, t, mid)
    if mu_sigma == 0:
        value = _distinct(closure.force_closure, pts, nrm, mu, validate=False).astype(float)
    else:
        least = _distinct(closure.min_friction, pts, nrm)
        if mu_dist == "normal":
            value = np.asarray(friction_probability(least, mu, mu_sigma), dtype=float)
        else:
            half = mu_sigma * math.sqrt(3.0)
            lo, hi = max(0.0, mu - half), mu + half
            value = np.clip((hi - least) / (hi - lo), 0.0, 1.0)
    model = {**noise_model(0.0, 0.0, mu, mu_sigma, mu_dist, None), "exact": True}
    return Probability(value=value, low=value.copy(), high=value.copy(),
                       samples=np.zeros(len(value), dtype=np.int64), model=model)  # fmt: skip
