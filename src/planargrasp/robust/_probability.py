"""The probability of force closure under a noise model, by Monte Carlo decided exactly."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from planargrasp import closure
from planargrasp._checks import (
    as_rng,
    friction,
    integer,
    sigma,
)
from planargrasp._tolerances import friction_probability
from planargrasp.errors import InputError
from planargrasp.robust._outline import Outline, boundary_position
from planargrasp.shape import Shape

#: The normal quantile of a two-sided 95 % interval.
Z95 = 1.959963984540054


def wilson(k, n, z: float = Z95):
    """Wilson score interval ``(low, high)`` for ``k`` successes of ``n`` trials (arrays).

    Examples
    --------
    >>> [round(float(v), 4) for v in wilson(25, 25)]
    [0.8668, 1.0]
    """
    k = np.asarray(k, dtype=float)
    n = np.asarray(n, dtype=float)
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    low = np.where(k <= 0, 0.0, np.clip(mid - half, 0.0, 1.0))  # exact ends, not rounded
    high = np.where(k >= n, 1.0, np.clip(mid + half, 0.0, 1.0))
    return low, high


@dataclass(frozen=True, eq=False)
class Probability:
    """A Monte Carlo probability of force closure with its 95 % Wilson interval.

    Attributes
    ----------
    value : (G,) float
        Share of the samples that are force-closure.
    low, high : (G,) float
        The Wilson 95 % interval.
    samples : (G,) int
        Samples drawn per grasp.
    model : dict
        The noise model (``slip``, ``normal_deg``, ``mu``, ``mu_sigma``, ``mu_dist``).

    Unpacks as ``p, low, high`` (for one grasp: floats).
    """

    value: np.ndarray
    low: np.ndarray
    high: np.ndarray
    samples: np.ndarray
    model: dict

    def __iter__(self):
        one = self.value.shape == (1,)
        for x in (self.value, self.low, self.high):
            yield float(x[0]) if one else x

    def record(self, k: int = 0) -> dict:
        """Return grasp ``k``'s JSON record: value, interval, samples and model."""
        return {"value": float(self.value[k]), "ci": [float(self.low[k]), float(self.high[k])],
                "samples": int(self.samples[k]), "model": dict(self.model)}  # fmt: skip


def sample_friction(rng, mu, sigma, dist, shape):
    """Draw friction coefficients about ``mu``, truncated at 0 (negative draws are redrawn).

    Parameters
    ----------
    rng : numpy.random.Generator
    mu : float
        The centre.
    sigma : float
        Standard deviation (0: every draw is ``mu``).
    dist : {"normal", "uniform"}
    shape : int or tuple of int
        The shape of the draws.

    Returns
    -------
    ndarray
        Non-negative friction coefficients (the probability of closure's and the jaw's).
    """
    if sigma == 0:
        return np.full(shape, mu)

    def draw(size):
        if dist == "normal":
            return rng.normal(mu, sigma, size)
        half = sigma * math.sqrt(3.0)
        return rng.uniform(mu - half, mu + half, size)

    out = draw(shape)
    for _ in range(64):
        bad = out < 0
        if not bad.any():
            break
        out[bad] = draw(int(bad.sum()))
    return np.maximum(out, 0.0)


_OLD_NOISE_NAMES = {"slip": "slip_sigma", "normal": "normal_sigma", "pose": "pose_sigma"}


def _renamed(old_names, slip_sigma, normal_sigma, pose_sigma):
    """Take the pre-0.5 keywords (with a warning), refuse unknown ones and duplicates."""
    unknown = sorted(set(old_names) - set(_OLD_NOISE_NAMES))
    if unknown:
        raise InputError(f"{', '.join(unknown)}: unknown option(s) of closure_probability")
    now = {"slip_sigma": slip_sigma, "normal_sigma": normal_sigma, "pose_sigma": pose_sigma}
    for old, value in old_names.items():
        new = _OLD_NOISE_NAMES[old]
        if now[new] not in (0.0, None):
            raise InputError(f"{old} and {new}: give {new} only ({old} is its old name)")
        warnings.warn(f"closure_probability({old}=...) is now {new}=...; the old name goes in "
                      "0.6", DeprecationWarning, stacklevel=3)  # fmt: skip
        now[new] = value
    return now["slip_sigma"], now["normal_sigma"], now["pose_sigma"]


def noise_model(slip_sigma, normal_sigma, mu, mu_sigma, mu_dist, pose_sigma) -> dict:
    """Return the record of a noise model, in :class:`~planargrasp.params.PlanParams`'s words.

    The keys are the options' names (``slip_sigma``, ``normal_sigma`` in degrees, ``mu``,
    ``mu_sigma``, ``mu_dist``, ``pose_sigma``), the same in :func:`closure_probability`, in a
    plan's parameters and in every record.
    """
    pose = None if pose_sigma is None else [float(v) for v in pose_sigma]
    return {"slip_sigma": float(slip_sigma), "normal_sigma": float(normal_sigma),
            "mu": float(mu), "mu_sigma": float(mu_sigma), "mu_dist": mu_dist,
            "pose_sigma": pose}  # fmt: skip


def closure_probability(
    shape: Shape,
    points,
    mu: float,
    *,
    slip_sigma: float = 0.0,
    normal_sigma: float = 0.0,
    mu_sigma: float = 0.0,
    mu_dist: str = "normal",
    pose_sigma=None,
    samples: int = 10_000,
    width: float | None = None,
    rng=None,
    validate: bool = True,
    **old_names,
) -> Probability:
    """Probability of force closure of grasps under a noise model, by Monte Carlo.

    The model, each sample drawn independently: with ``pose_sigma``, the part first lies
    displaced by a small rigid motion (normal ``x, y`` shifts and a rotation about its
    centroid) while each finger still comes in along its planned line (from one part size
    outside the planned contact, along the planned normal), and touches where that line first
    enters the part (a finger that meets nothing misses: not force-closure); then every
    contact slips along the outline by a normal arc length of standard deviation
    ``slip_sigma`` (the point and its normal then follow the outline, around corners too), its
    normal is then rotated by a normal angle of standard deviation ``normal_sigma`` degrees,
    and the friction coefficient is drawn about ``mu`` (``mu_dist`` normal or uniform,
    standard deviation ``mu_sigma``, truncated at 0). Every sample is decided by the exact
    kernel. The options have the names of :class:`~planargrasp.params.PlanParams`
    (``plan(..., pfc=SAMPLES, slip_sigma=...)`` runs this model); before 0.5 they were
    ``slip``, ``normal`` and ``pose``, still accepted with a ``DeprecationWarning``.

    Parameters
    ----------
    shape : Shape
        The part; the contacts must lie on its outline.
    points : (m, 2) or (G, m, 2) float
        One grasp or a batch.
    mu : float
    slip_sigma : float, default 0
        Standard deviation of the slip along the outline (shape units).
    normal_sigma : float, default 0
        Standard deviation of the normal error, in degrees.
    mu_sigma : float, default 0
    mu_dist : {"normal", "uniform"}
    pose_sigma : (3,) float, optional
        Standard deviations of the part's pose error: ``x``, ``y`` (shape units) and the
        rotation in degrees.
    samples : int, default 10000
        Samples per grasp (the most, with ``width``).
    width : float, optional
        Stop early, in batches of 1,000, once the 95 % interval is narrower than this.
    rng : {numpy.random.Generator, int, None}, optional
        The random source (``None`` is the fixed seed 0, so two identical calls give identical
        answers; a Generator is one stream shared across calls).
    validate : bool, default True
        ``False`` trusts ``mu`` (a caller that validated it, as :func:`planargrasp.plan` does).

    Returns
    -------
    Probability
        ``p, low, high = closure_probability(...)`` for one grasp.

    Notes
    -----
    With friction noise alone (or no noise) the probability is exactly ``1 - F(min_friction)``
    (:func:`friction_probability` for the normal law, the uniform one
    likewise), and that is what is returned, with an interval of width 0 and ``samples`` 0;
    sampling that model agrees with it within its interval (tested).

    Examples
    --------
    >>> import planargrasp as pg
    >>> sq = pg.load([(-1, -1), (1, -1), (1, 1), (-1, 1)])
    >>> p, lo, hi = closure_probability(sq, [[0, -1], [0, 1]], 0.5, slip_sigma=0.2, rng=0)
    >>> 0.9 < lo < p < hi <= 1
    True
    """
    p = np.asarray(points, dtype=float)
    if p.ndim == 2:
        p = p[None]
    if p.ndim != 3 or p.shape[2] != 2:
        raise InputError(f"points: expected shape (m, 2) or (G, m, 2), got {np.shape(points)}")
    slip_sigma, normal_sigma, pose_sigma = _renamed(old_names, slip_sigma, normal_sigma, pose_sigma)
    if validate:
        mu = friction("mu", mu)
    slip, normal, mu_sigma = (
        sigma("slip_sigma", slip_sigma),
        sigma("normal_sigma", normal_sigma),
        sigma("mu_sigma", mu_sigma),
    )
    _options(mu_dist, samples, width)
    pose = _pose(pose_sigma)
    gen = as_rng(rng)
    g, m = p.shape[:2]
    if not slip and not normal and pose is None:
        return _friction_only(shape, p, mu, mu_sigma, mu_dist)
    hits, drawn = _monte_carlo(shape, p, mu, slip, normal, mu_sigma, mu_dist, pose, samples,
                               width, gen)  # fmt: skip
    low, high = wilson(hits, drawn)
    model = noise_model(slip, normal, mu, mu_sigma, mu_dist, pose)
    return Probability(value=hits / drawn, low=low, high=high, samples=drawn, model=model)


def _monte_carlo(shape, p, mu, slip, normal, mu_sigma, mu_dist, pose, samples, width, gen):
    """Return ``(hits, drawn) (G,)``: samples of grasps ``p (G, m, 2)`` that are force-closure."""
    g, m = p.shape[:2]
    ring, s0 = boundary_position(shape, p.reshape(-1, 2))
    ring, s0 = ring.reshape(g, m), s0.reshape(g, m)
    outline = Outline(shape, 180.0, 0.0)
    hits = np.zeros(g, dtype=np.int64)
    drawn = np.zeros(g, dtype=np.int64)
    step = 1000 if width is not None else samples
    live = np.arange(g)
    while live.size:
        k = int(min(step, samples - drawn[live].max()))
        s = np.broadcast_to(s0[live, None, :], (live.size, k, m)).copy()
        rr = np.broadcast_to(ring[live, None, :], s.shape).copy()
        missed = np.zeros((live.size, k), dtype=bool)
        if pose is not None:
            rr, s, missed = _pose_contacts(shape, outline, p[live], pose, k, gen)
        if slip:
            s = s + gen.normal(0.0, slip, s.shape)
        pts, nrm = _noisy_contacts(outline, rr, s, normal, gen)
        mus = sample_friction(gen, mu, mu_sigma, mu_dist, (live.size, k))
        fc = closure.force_closure(
            pts.reshape(-1, m, 2), nrm.reshape(-1, m, 2), mus.ravel(), validate=False
        )
        hits[live] += (fc.reshape(live.size, k) & ~missed).sum(1)
        drawn[live] += k
        lo, hi = wilson(hits[live], drawn[live])
        done = drawn[live] >= samples
        if width is not None:
            done |= (hi - lo) <= width
        live = live[~done]
    return hits, drawn


def _options(mu_dist, samples, width):
    """Check the sampling options of :func:`closure_probability`."""
    if mu_dist not in ("normal", "uniform"):
        raise InputError(f"mu_dist: expected 'normal' or 'uniform', got {mu_dist!r}")
    integer("samples", samples)
    if width is not None and not (math.isfinite(width) and 0 < width <= 1):
        raise InputError(f"width: expected an interval width in (0, 1], got {width!r}")


def _pose(pose):
    """Check ``pose_sigma``: three standard deviations, or None (also for all zeros)."""
    if pose is None:
        return None
    try:
        pose = tuple(float(v) for v in pose)
    except (TypeError, ValueError):
        raise InputError(f"pose_sigma: expected three standard deviations, got {pose!r}") from None
    if len(pose) != 3:
        raise InputError(
            f"pose_sigma: expected three standard deviations (x, y, deg), got {pose!r}"
        )
    pose = tuple(sigma("pose_sigma", v) for v in pose)
    return pose if any(pose) else None


def _noisy_contacts(outline, rings, s, normal, gen):
    """Return the points and normals at arc lengths ``s`` of ``rings``, normals with noise."""
    pts = np.empty(s.shape + (2,))
    nrm = np.empty(s.shape + (2,))
    for r in np.unique(rings):
        sel = rings == r
        _, pts[sel], nrm[sel] = outline.locate(int(r), s[sel])
    if normal:
        a = np.radians(gen.normal(0.0, normal, s.shape))
        c, sn = np.cos(a), np.sin(a)
        nrm = np.stack([c * nrm[..., 0] - sn * nrm[..., 1],
                        sn * nrm[..., 0] + c * nrm[..., 1]], -1)  # fmt: skip
    return pts, nrm


def _friction_only(shape, points, mu, mu_sigma, mu_dist):
    """Return the exact probability of closure when only the friction is uncertain."""
    g, m = points.shape[:2]
    ring, s0 = boundary_position(shape, points.reshape(-1, 2))
    outline = Outline(shape, 180.0, 0.0)
    nrm = np.empty((g * m, 2))
    pts = np.empty((g * m, 2))
    for r in np.unique(ring):
        sel = ring == r
        _, pts[sel], nrm[sel] = outline.locate(int(r), s0[sel])
    if mu_sigma == 0:  # no noise at all: the exact verdict
        value = closure.force_closure(
            pts.reshape(g, m, 2), nrm.reshape(g, m, 2), mu, validate=False
        )
        value = value.astype(float)
        least = None
    else:
        least = closure.min_friction(pts.reshape(g, m, 2), nrm.reshape(g, m, 2))
    if least is None:
        pass
    elif mu_dist == "normal":
        value = friction_probability(least, mu, mu_sigma)
    else:
        half = mu_sigma * math.sqrt(3.0)
        lo, hi = max(0.0, mu - half), mu + half
        value = np.clip((hi - least) / (hi - lo), 0.0, 1.0)
    value = np.asarray(value, dtype=float)
    model = {**noise_model(0.0, 0.0, mu, mu_sigma, mu_dist, None), "exact": True}
    return Probability(value=value, low=value.copy(), high=value.copy(),
                       samples=np.zeros(g, dtype=np.int64), model=model)  # fmt: skip


def _pose_contacts(shape, outline, points, pose, k, gen):
    """Where fingers coming in along their planned lines touch a displaced part.

    ``points (G, m, 2)`` planned contacts; returns ring ``(G, k, m)``, arc length
    ``(G, k, m)`` and ``missed (G, k)`` (some finger met nothing).
    """
    g, m = points.shape[:2]
    sx, sy, sth = pose
    c = shape.centroid
    dx = gen.normal(0.0, sx, (g, k)) if sx else np.zeros((g, k))
    dy = gen.normal(0.0, sy, (g, k)) if sy else np.zeros((g, k))
    th = np.radians(gen.normal(0.0, sth, (g, k))) if sth else np.zeros((g, k))
    ring0, s0 = boundary_position(shape, points.reshape(-1, 2))
    _, _, n0 = zip(*(outline.locate(int(r), s) for r, s in zip(ring0, s0, strict=True)),
                   strict=True)  # fmt: skip
    n0 = np.array(n0).reshape(g, m, 2)
    start = points - shape.size * n0  # world frame, well outside the planned part
    # into the displaced part's frame: x_part = R(-th) (x_world - c - d) + c
    cos, sin = np.cos(th)[..., None], np.sin(th)[..., None]
    o = start[:, None] - c - np.stack([dx, dy], -1)[:, :, None, :]
    o = np.stack([cos * o[..., 0] + sin * o[..., 1], -sin * o[..., 0] + cos * o[..., 1]], -1) + c
    dr = np.broadcast_to(n0[:, None], o.shape)
    dr = np.stack([cos * dr[..., 0] + sin * dr[..., 1], -sin * dr[..., 0] + cos * dr[..., 1]], -1)
    # first edge each ray enters the material through, cast against the few edges near its
    # planned contact (exact: see _ray_hits)
    best_t, best_r, best_s = _ray_hits(outline, o, dr, points, shape.size)
    missed = ~np.isfinite(best_t).reshape(g, k, m)
    best_s = np.where(missed, 0.0, best_s)
    return best_r, best_s, missed.any(-1)


def _edges(outline):
    """Every outline edge: start ``(E, 2)``, vector, inward normal, ring, start arc, length."""
    a = np.concatenate([xy[:-1] for xy in outline.rings])
    e = np.concatenate([np.diff(xy, axis=0) for xy in outline.rings])
    ring = np.concatenate([np.full(len(xy) - 1, r) for r, xy in enumerate(outline.rings)])
    c0 = np.concatenate([c[:-1] for c in outline.cum])
    ln = np.concatenate([np.diff(c) for c in outline.cum])
    return a, e, np.stack([-e[:, 1], e[:, 0]], 1), ring, c0, ln


def _cast(edges, o, d, idx):
    """First entering hit of rays ``o + t d (R, 2)`` on edges ``idx``: ``t`` (inf: none), edge.

    Ties go to the lowest edge index (``idx`` ascending), as a scan of the rings in order.
    """
    a, e, nrm = edges[0][idx], edges[1][idx], edges[2][idx]
    t_best = np.full(len(o), np.inf)
    j_best = np.zeros(len(o), dtype=np.int64)
    u_best = np.zeros(len(o))
    step = max(1, 2_000_000 // max(len(idx), 1))
    for lo in range(0, len(o), step):
        oo, dd = o[lo : lo + step, None, :], d[lo : lo + step, None, :]
        den = dd[..., 0] * e[None, :, 1] - dd[..., 1] * e[None, :, 0]
        w = a[None] - oo
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / den
            u = (w[..., 0] * dd[..., 1] - w[..., 1] * dd[..., 0]) / den
        entering = (dd[..., 0] * nrm[None, :, 0] + dd[..., 1] * nrm[None, :, 1]) > 0
        ok = entering & (t >= 0) & (u >= 0) & (u <= 1) & np.isfinite(t)
        t = np.where(ok, t, np.inf)
        j = t.argmin(1)
        rows = np.arange(len(j))
        t_best[lo : lo + len(j)] = t[rows, j]
        u_best[lo : lo + len(j)] = u[rows, j]
        j_best[lo : lo + len(j)] = idx[j] if len(idx) else 0
    return t_best, j_best, u_best


def _ray_hits(outline, o, d, points, size):
    """First entering hit of the rays ``o + t d (G, k, m, 2)`` aimed at ``points (G, m, 2)``.

    Per planned contact, in bundles of rays of close directions, the rays are cast first
    against the edges near the contact (an upper bound ``T`` of each ray's hit), then against
    the edges whose box, in the frame of the bundle, meets the box of the rays' segments up to
    ``T``: any edge a ray enters before ``T`` crosses its segment, so the answer is the scan
    of every edge's (rays without a hit near the contact are cast against every edge).
    Returns ``t``, ring and arc length ``(G, k, m)``.
    """
    edges = _edges(outline)
    a, e, _, ring, c0, ln = edges
    b = a + e
    lo_e, hi_e = np.minimum(a, b), np.maximum(a, b)
    g, k, m = o.shape[:3]
    t_out = np.full((g, k, m), np.inf)
    j_out = np.zeros((g, k, m), dtype=np.int64)
    u_out = np.zeros((g, k, m))
    everything = np.arange(len(a))
    for gi in range(g):
        for fi in range(m):
            oo, dd, p = o[gi, :, fi], d[gi, :, fi], points[gi, fi]
            lateral = np.abs(dd[:, 0] * (p[1] - oo[:, 1]) - dd[:, 1] * (p[0] - oo[:, 0]))
            near = np.flatnonzero(np.hypot(*(p - np.clip(p, lo_e, hi_e)).T)
                                  <= 1.5 * float(lateral.max()) + 0.002 * size)  # fmt: skip
            if len(near) > len(a) // 4:  # a wide bundle: as cheap to scan every edge
                hit = _cast(edges, oo, dd, everything)
            else:
                t_near = _cast(edges, oo, dd, near)[0]
                order = np.argsort(np.arctan2(dd[:, 1], dd[:, 0]), kind="stable")
                hit = (np.full(k, np.inf), np.zeros(k, dtype=np.int64), np.zeros(k))
                for sel in np.array_split(order, max(1, k // _BUNDLE)):
                    part = _bundle_hits(edges, b, oo[sel], dd[sel], t_near[sel], size)
                    for whole, piece in zip(hit, part, strict=True):
                        whole[sel] = piece
            t_out[gi, :, fi], j_out[gi, :, fi], u_out[gi, :, fi] = hit
    arc = c0[j_out] + np.clip(u_out, 0, 1) * ln[j_out]
    return t_out, ring[j_out], arc


#: Rays per bundle of :func:`_ray_hits` (sorted by direction: a narrow box each).
_BUNDLE = 125


def _bundle_hits(edges, b, oo, dd, t_near, size):
    """:func:`_cast` of a bundle of rays, given each one's hit ``t_near`` on the near edges."""
    a = edges[0]
    bound = np.isfinite(t_near)
    t, j, u = np.full(len(oo), np.inf), np.zeros(len(oo), dtype=np.int64), np.zeros(len(oo))
    if bound.any():
        ends = np.concatenate([oo[bound], oo[bound] + t_near[bound, None] * dd[bound]])
        axis = dd[bound].mean(0)
        axis = axis / np.hypot(*axis)
        frame = np.array([axis, [-axis[1], axis[0]]])
        lo_box, hi_box = (ends @ frame.T).min(0), (ends @ frame.T).max(0)
        ea, eb = a @ frame.T, b @ frame.T
        slack = 1e-9 * size
        meets = np.all((np.minimum(ea, eb) <= hi_box + slack)
                       & (np.maximum(ea, eb) >= lo_box - slack), axis=1)  # fmt: skip
        t[bound], j[bound], u[bound] = _cast(edges, oo[bound], dd[bound], np.flatnonzero(meets))
    if (~bound).any():
        t[~bound], j[~bound], u[~bound] = _cast(edges, oo[~bound], dd[~bound],
                                                np.arange(len(a)))  # fmt: skip
    return t, j, u
