"""The batch test: :func:`force_closure` over any batch of contact sets, in chunks."""

from __future__ import annotations

import numpy as np

from planargrasp._checks import as_center, as_contacts, as_mu, as_scale, integer
from planargrasp.closure._codes import _decide_chunk
from planargrasp.closure._exact import IntWrenches
from planargrasp.closure._kernel import batch_states
from planargrasp.closure._lp import _lp_one
from planargrasp.closure._paper import _paper_chunk
from planargrasp.closure._wrenches import (
    CHUNK,
    Method,
    _contact_wrenches,
    _in_range,
    _note_exact,
    _quiet,
)
from planargrasp.errors import InputError


def _validated(points, normals, mu, center, torque_scale):
    """Check the batch arguments once; return ``p, n, mu_b, c, rho, batch, m``."""
    p, n = as_contacts(points, normals)
    batch = p.shape[:-2]
    return p, n, as_mu(mu, batch), as_center(center), as_scale(torque_scale), batch, p.shape[-2]


def _trusted(points, normals, mu, center, torque_scale):
    """:func:`_validated` without the checks, for callers whose inputs are validated."""
    p, n = np.asarray(points, dtype=float), np.asarray(normals, dtype=float)
    batch = p.shape[:-2]
    mu_b = np.broadcast_to(np.asarray(mu, dtype=float), batch)
    return p, n, mu_b, np.asarray(center, dtype=float), float(torque_scale), batch, p.shape[-2]


def _flat(points, normals, mu, center, torque_scale, validate=True):
    get = _validated if validate else _trusted
    p, n, mu_b, c, rho, batch, m = get(points, normals, mu, center, torque_scale)
    k = int(np.prod(batch, dtype=np.int64))
    return p.reshape(k, m, 2), n.reshape(k, m, 2), mu_b.reshape(k), c, rho, batch, m


def _chunk_wrenches(p, n, mu, c, rho):
    """Component arrays ``w[p] = (w1, w2, M)`` of shape (K,) for a chunk ``(K, m, 2)``.

    ``c``: the reference point ``(2,)``, or one per grasp ``(K, 2)``; ``None`` (with ``rho``
    ``None``): a frame near each grasp (see :func:`_local_frame`).
    """
    pt = np.ascontiguousarray(p.transpose(1, 2, 0))
    nt = np.ascontiguousarray(n.transpose(1, 2, 0))
    if c is None:
        r = pt - pt[0]  # lever arms about the first contact
        ar = np.abs(r)
        rho = ar.reshape(-1, ar.shape[-1]).max(axis=0) if pt.shape[2] else np.ones(0)
        rho = np.where(_in_range(rho), rho, 1.0)
        return [
            _contact_wrenches(None, None, nt[q, 0], nt[q, 1], mu, None, None, rho,
                              (r[q, 0], r[q, 1], ar[q, 0], ar[q, 1]))
            for q in range(p.shape[1])
        ]  # fmt: skip
    cx, cy = (c[0], c[1]) if c.ndim == 1 else (c[:, 0], c[:, 1])
    return [
        _contact_wrenches(pt[q, 0], pt[q, 1], nt[q, 0], nt[q, 1], mu, cx, cy, rho)
        for q in range(p.shape[1])
    ]


def force_closure(
    points,
    normals,
    mu,
    *,
    method: Method = "exact",
    center=(0.0, 0.0),
    torque_scale=1.0,
    chunk: int = CHUNK,
    validate: bool = True,
):
    """Decide force closure of a batch of planar grasps.

    Parameters
    ----------
    points : (..., m, 2) float
        Contact points, any batch shape, ``m >= 1``.
    normals : (..., m, 2) float
        Inward contact normals (the direction a finger pushes), any positive length.
    mu : float or (...) float
        Coulomb friction coefficient(s), ``>= 0``, broadcastable to the batch shape.
    method : {"exact", "paper", "lp"}
        ``"exact"``: the corrected central-axis test (exact on every input, see Notes).
        ``"paper"``: eq. (23) of Bounab et al. as printed, torques tested about the
        ``4 C(m, 2)`` intersections of edge lines of two different contacts (eq. 22); it
        accepts grasps that are not force-closure. ``"lp"``: a scipy HiGHS linear program per
        candidate (slow; a reference).
    center : (2,) float
        Reference point of the torques (does not change the verdict).
    torque_scale : float
        Torque scale ``rho > 0`` (does not change the verdict).
    chunk : int
        Candidates evaluated at once; memory is bounded by it whatever the batch size.
    validate : bool, default True
        ``False`` trusts the arguments (finite, non-zero normals, ``mu >= 0``): for stages
        whose inputs were validated once already.

    Returns
    -------
    (...) bool
        True where the grasp is (strictly) force-closure. Degenerate grasps (``m = 1``,
        coincident or collinear contacts, ``mu = 0``, marginal grasps) get a verdict, never
        an exception.

    Raises
    ------
    InputError
        On malformed, non-finite or negative arguments (the message names the argument).

    Notes
    -----
    The exact test: the ``2 m`` primitive wrenches positively span R^3 iff one determinant
    ``det(w_a, w_b, w_c)`` is non-zero and, for every pair ``(a, b)``, the determinants
    against the other wrenches are all zero or take both strict signs. For edges of two
    different contacts this is the torque test about the intersection of their edge lines
    (``det(w_a, w_b, w_c) = (f_a x f_b) ((p_c - B) x f_c)``); for the two edges of one contact
    it is the torque test about the contact point, which eq. (22) leaves out. Eq. (23-1) and
    (23-2) are evaluated literally on the edges ``n +- mu t`` (positive multiples of the
    paper's unit edges, so the inequalities are equivalent); (23-3) is the strict two-sign
    test of the torques about each ``B_k``, decided with the same determinant signs.

    References
    ----------
    B. Bounab, D. Sidobre, A. Zaatri, "On computing multi-finger force-closure grasps of 2D
    objects", eq. (22)-(23).

    Examples
    --------
    >>> force_closure([[1, 0], [-1, 0]], [[-1, 0], [1, 0]], 0.5)
    array(True)
    >>> force_closure([[1, 0], [-1, 0]], [[-1, 0], [1, 0]], 0.0)
    array(False)
    """
    _as_method(method)
    chunk = _as_chunk(chunk)
    p, n, mu_f, c, rho, batch, m = _flat(points, normals, mu, center, torque_scale, validate)
    return _decide_batch(p, n, mu_f, c, rho, method, chunk).reshape(batch)


def _as_method(method):
    if method not in ("exact", "paper", "lp"):
        raise InputError(f"method: expected 'exact', 'paper' or 'lp', got {method!r}")
    return method


@_quiet
def _decide_batch(p, n, mu_f, c, rho, method, chunk):
    """Verdicts of ``(K, m, 2)`` contacts with per-candidate ``mu_f (K,)``, chunk by chunk."""
    k, m = p.shape[:2]
    out = np.zeros(k, dtype=bool)
    for s in range(0, k, chunk):
        e = min(k, s + chunk)
        if method == "lp":
            for q in range(s, e):
                out[q] = _lp_one(_wrench_matrix(p[q], n[q], mu_f[q], c, rho))
            continue
        cs = c if c.ndim == 1 else c[s:e]
        out[s:e] = _verdict_chunk(p[s:e], n[s:e], mu_f[s:e], method, cs, rho)
    return out


def _local_frame(p):
    """Return a reference point ``(K, 2)`` and torque scale ``(K,)`` near each grasp ``p``.

    Verdicts do not depend on the frame, but the floating-point filter is sharpest in one
    centred on the grasp with torques of the size of forces (far from the origin, torques about
    it are large and cancel, and the filter would leave most signs to the exact fallback).
    """
    c = p[:, 0]  # the first contact (any point near the grasp will do)
    rho = np.zeros(p.shape[0])
    for q in range(1, p.shape[1]):
        d = p[:, q] - c
        np.maximum(rho, np.maximum(np.abs(d[:, 0]), np.abs(d[:, 1])), out=rho)
    rho = np.where(_in_range(rho) & (rho > 0), rho, 1.0)
    return c, rho


def _verdict_chunk(p, n, mu, method, c, rho):
    """Exact (or paper) verdicts of one chunk ``(K, m, 2)``, ``mu (K,)``.

    On the compiled kernel the float filter runs compiled and only the grasps it leaves
    undecided take the numpy path (whose exact fallback decides them): the same verdicts.
    """
    if method == "exact" and p.shape[1] >= 2:
        state = batch_states(p, n, mu)
        if state is not None:
            out = state == 1
            todo = np.flatnonzero(state == 2)
            if todo.size:
                out[todo] = _numpy_chunk(p[todo], n[todo], mu[todo], method)
            return out
    return _numpy_chunk(p, n, mu, method)


def _numpy_chunk(p, n, mu, method):
    """:func:`_verdict_chunk` on the numpy kernel."""
    m = p.shape[1]
    w = _chunk_wrenches(p, n, mu, None, None)  # a frame near each grasp
    ints = IntWrenches(p, n, mu, group=m)
    if method == "exact":
        out = _decide_chunk(w, m, ints, mu == 0)
    else:
        out = _paper_chunk(w, m, ints)
    _note_exact(ints)
    return out


def _as_chunk(chunk):
    return integer("chunk", chunk)


def _wrench_matrix(p, n, mu, c, rho):
    """Primitive wrenches ``(2 m, 3)`` of one grasp ``p, n (m, 2)``."""
    w1, w2, _ = _contact_wrenches(p[:, 0], p[:, 1], n[:, 0], n[:, 1], mu, c[0], c[1], rho)
    return np.stack([np.stack(w1, -1), np.stack(w2, -1)], 1).reshape(-1, 3)
