"""A shared contact set: :class:`ContactTable`, :func:`prepare` and the indexed verdicts."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planargrasp._checks import as_center, as_contacts, as_mu, as_scale
from planargrasp.closure._batch import _as_chunk, _as_method, _decide_batch, _local_frame
from planargrasp.closure._codes import (
    _Batched,
    _combine,
    _has_zero,
    _pair_part,
    _settled,
    _structure,
    _triple_code,
    _triple_part,
)
from planargrasp.closure._exact import IntWrenches
from planargrasp.closure._kernel import coded_states, index_check, indexed_states, triple_codes
from planargrasp.closure._wrenches import (
    _U8,
    CHUNK,
    Method,
    _bits,
    _contact_wrenches,
    _dot,
    _note_exact,
    _quiet,
)
from planargrasp.errors import InputError

#: Largest contact count for which the triple table (N^3 uint32) is built on demand.
TRIPLE_TABLE_MAX_N = 200


@dataclass(frozen=True, eq=False)
class ContactTable:
    """Precomputed one-contact and pair-of-contacts data for a shared contact set.

    Built by :func:`prepare`; read by :func:`force_closure_indices` and
    :func:`epsilon_indices`. Arrays are read-only.

    Attributes
    ----------
    points, normals : (N, 2) float
        The contacts (normals as given, not normalised).
    mu : float
        Friction coefficient.
    center : (2,) float
        Reference point of the torques.
    torque_scale : float
        Torque scale.
    wrench : (7, N) float
        Primitive wrench components ``f1x, f1y, t1, f2x, f2y, t2, M`` (normals as given), in
        the frame the verdicts use (centred on the contacts; verdicts never depend on it).
    unit_wrench : (7, N) float
        The same with unit normals (for the margins).
    pair_code : (N * N,) uint16
        Determinant signs of each ordered contact pair (see ``_pair_part``).
    pair_u : (12, N * N) float
        Cross products ``w_ia x w_jb`` of each ordered contact pair.
    pair_tol : (N * N,) float
        Tolerance factor of each pair.
    """

    points: np.ndarray
    normals: np.ndarray
    mu: float
    center: np.ndarray
    torque_scale: float
    wrench: np.ndarray
    unit_wrench: np.ndarray
    pair_code: np.ndarray
    pair_u: np.ndarray
    pair_tol: np.ndarray
    _cache: dict

    @property
    def size(self) -> int:
        """Number of contacts ``N``."""
        return self.points.shape[0]


def _rows_to_w(a):
    """``(7, ...)`` component rows to the ``(w1, w2, M)`` tuple used by the decision."""
    return ((a[0], a[1], a[2]), (a[3], a[4], a[5]), a[6])


def _readonly(a):
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


#: Peak bytes of :func:`prepare` per ordered pair of contacts (the table's 106 and the
#: temporaries of building it; measured: 955 MB for N = 2000).
PREPARE_BYTES_PER_PAIR = 240

#: The most memory a :func:`prepare` may take at its peak (a search refuses more up front).
PREPARE_MEMORY_LIMIT = 4 * 2**30


def prepare_bytes(n: int) -> int:
    """Return the peak memory :func:`prepare` takes for ``n`` contacts, in bytes."""
    return PREPARE_BYTES_PER_PAIR * int(n) * int(n)


@_quiet
def prepare(
    points, normals, mu, *, center=(0.0, 0.0), torque_scale=1.0, validate: bool = True
) -> ContactTable:
    """Precompute the per-contact and per-pair data of a shared contact set.

    Parameters
    ----------
    points : (N, 2) float
        Contact points.
    normals : (N, 2) float
        Inward normals, any positive length.
    mu : float
        Friction coefficient, ``>= 0``.
    center : (2,) float
        Reference point of the torques.
    torque_scale : float
        Torque scale ``rho > 0``.
    validate : bool, default True
        Check the arguments. ``False`` trusts them, for callers that hold validated carriers
        (a :class:`~planargrasp.Contacts` and a :class:`~planargrasp.params.PlanParams`):
        ``(N, 2)`` finite float arrays with non-zero normals, a finite ``mu >= 0``, a finite
        centre and ``torque_scale > 0``.

    Returns
    -------
    ContactTable
        O(N^2) memory: 2 + 8 + 96 bytes per ordered pair of contacts.

    Examples
    --------
    >>> t = prepare([[1, 0], [-1, 0], [0, 1]], [[-1, 0], [1, 0], [0, -1]], 0.5)
    >>> force_closure_indices(t, [[0, 1], [0, 2]])
    array([ True, False])
    """
    if validate:
        p, n = as_contacts(points, normals)
        if p.ndim != 2:
            raise InputError(f"points: expected shape (N, 2), got {p.shape}")
        mu_f = float(as_mu(mu, ()))
        c = as_center(center)
        rho = as_scale(torque_scale)
    else:
        p, n = np.asarray(points, dtype=float), np.asarray(normals, dtype=float)
        mu_f, c, rho = float(mu), np.asarray(center, dtype=float), float(torque_scale)
    # the verdicts' wrenches in a frame of their own (see _local_frame)
    cv, rv = _local_frame(p[None]) if len(p) else ((c,), (rho,))
    cv, rv = cv[0], rv[0]
    w1, w2, mg = _contact_wrenches(p[:, 0], p[:, 1], n[:, 0], n[:, 1], mu_f, cv[0], cv[1], rv)
    wrench = np.stack([*w1, *w2, mg])
    nu = n / np.hypot(n[:, 0], n[:, 1])[:, None]
    u1, u2, ug = _contact_wrenches(p[:, 0], p[:, 1], nu[:, 0], nu[:, 1], mu_f, c[0], c[1], rho)
    unit = np.stack([*u1, *u2, ug])
    wi = _rows_to_w(wrench[:, :, None])
    wj = _rows_to_w(wrench[:, None, :])
    ints = IntWrenches(p, n, mu_f)
    ar = np.arange(len(p), dtype=np.int64)
    code, u, tij = _pair_part(wi, wj, (ints, ar[:, None], ar[None, :]), frictionless=mu_f == 0)
    _note_exact(ints)
    big = len(p) * len(p)
    pair_u = np.empty((12, big))
    for a in range(2):
        for b in range(2):
            for x in range(3):
                pair_u[3 * (2 * a + b) + x] = np.broadcast_to(u[a][b][x], code.shape).ravel()
    return ContactTable(
        points=_readonly(p),
        normals=_readonly(n),
        mu=mu_f,
        center=_readonly(c),
        torque_scale=rho,
        wrench=_readonly(wrench),
        unit_wrench=_readonly(unit),
        pair_code=_readonly(code.ravel()),
        pair_u=_readonly(pair_u),
        pair_tol=_readonly(np.broadcast_to(tij, code.shape).ravel()),
        _cache={"ints": ints},
    )


def _u_from_rows(r):
    return [[(r[0], r[1], r[2]), (r[3], r[4], r[5])], [(r[6], r[7], r[8]), (r[9], r[10], r[11])]]


@_quiet
def _triple_table(table):
    """Dense ``(N^3,)`` uint32 triple codes (built once, on demand, for small N).

    Returns ``(codes, unknown)``: the filter's signs, and the unknown codes of the entries
    ever read (``i <= j <= k``: candidate rows are sorted), or None when every sign is known.
    Unknown signs are settled per candidate by :func:`_indexed_verdicts` (most candidates
    need none of them) and computed exactly only for the rest.
    """
    got = table._cache.get("triple")
    if got is None:
        got = triple_codes(table)  # compiled: the same codes
        if got is not None:
            for a in got:
                if a is not None:
                    a.setflags(write=False)
            table._cache["triple"] = got
            return got
        nn = table.size
        codes = np.empty(nn * nn * nn, dtype=np.uint32)
        unknown = None
        wk = _rows_to_w(table.wrench[:, None, :])
        rj = np.arange(nn, dtype=np.int64)[:, None]
        rk = np.arange(nn, dtype=np.int64)[None, :]
        for i in range(nn):
            rows = table.pair_u[:, i * nn : (i + 1) * nn, None]
            t = table.pair_tol[i * nn : (i + 1) * nn, None] * wk[2]
            u = _u_from_rows(rows)
            d = [[[_bits(_dot(u[a][b], w), t) for w in wk[:2]] for b in range(2)] for a in range(2)]
            block = slice(i * nn * nn, (i + 1) * nn * nn)
            codes[block] = _triple_code(d).ravel()
            if not any(_has_zero(x) for y in d for z in y for x in z):
                continue
            keep = ((rj >= i) & (rk >= rj)).view(_U8) * _U8(3)
            z = [[[(x == 0).view(_U8) * keep for x in col] for col in row] for row in d]
            if unknown is None:
                unknown = np.zeros(nn * nn * nn, dtype=np.uint32)
            unknown[block] = _triple_code(z).ravel()
        codes.setflags(write=False)
        if unknown is not None:
            unknown.setflags(write=False)
        got = table._cache["triple"] = (codes, unknown)
    return got


def _as_indices(table, indices, validate=True):
    if not validate:  # a caller's own candidates: integers in range, sorted within rows
        return np.asarray(indices, dtype=np.int64)
    try:
        idx = np.asarray(indices)
    except (TypeError, ValueError):
        raise InputError("indices: cannot be read as an integer array") from None
    if idx.ndim != 2 or (idx.size and not np.issubdtype(idx.dtype, np.integer)):
        raise InputError(f"indices: expected an integer array of shape (K, m), got {idx.shape}")
    if idx.size and idx.dtype == np.int64:  # one compiled pass when the compiled kernel is in use
        state = index_check(np.ascontiguousarray(idx), table.size)
        if state == 0:
            return idx
        if state == 1:
            return np.sort(idx, axis=1)
    if idx.size and (idx.min() < 0 or idx.max() >= table.size):
        raise InputError(f"indices: values must lie in [0, {table.size}), the contact count")
    idx = np.asarray(idx, dtype=np.int64)
    if idx.shape[1] > 1 and not (idx[:, 1:] >= idx[:, :-1]).all():
        idx = np.sort(idx, axis=1)
    return idx


@_quiet
def _indexed_verdicts(table, idx, use_triples):
    k, m = idx.shape
    nn = table.size
    pairs, triples, pidx = _structure(m)
    if m < 2:
        return np.zeros(k, dtype=bool)
    pc = np.empty((len(pairs), k), dtype=np.uint16)
    lin = {}
    for n_, (p, q) in enumerate(pairs):
        lin[(p, q)] = idx[:, p] * nn + idx[:, q]
        pc[n_] = table.pair_code[lin[(p, q)]]
    tc = np.empty((len(triples), k), dtype=np.uint32)
    tu = np.zeros_like(tc)
    if use_triples:
        tt, tt_unknown = _triple_table(table)
        some = False
        for n_, (p, q, r) in enumerate(triples):
            at = lin[(p, q)] * nn + idx[:, r]
            tc[n_] = tt[at]
            if tt_unknown is not None:
                tu[n_] = tt_unknown[at]
                some = True
        if not some or not tu.any():
            return _combine(m, pc, tc)
    # the triple parts per candidate, in the two passes of _decide_chunk (the pair codes of
    # the table are exact already)
    elif not _indexed_triples(table, idx, lin, tc, unknown=tu):
        return _combine(m, pc, tc)
    out, false = _settled(m, (pc, tc), (np.zeros_like(pc), tu))
    todo = np.flatnonzero(~out & ~false)
    if todo.size:
        ints = table._cache["ints"]
        lin_t = {pq: v[todo] for pq, v in lin.items()}
        tc_t = np.empty((len(triples), todo.size), np.uint32)
        batch = _Batched(ints)
        _indexed_triples(table, idx[todo], lin_t, tc_t, ints=batch)
        batch.resolve()
        _indexed_triples(table, idx[todo], lin_t, tc_t, ints=batch)
        out[todo] = _combine(m, pc[:, todo], tc_t)
        _note_exact(ints)
    return out


def _indexed_triples(table, idx, lin, tc, *, unknown=None, ints=None):
    """Fill the triple codes ``tc (T, K)`` of candidates ``idx`` from the pair tables.

    With ``unknown (T, K)``: fill it with the unknown codes and return whether any sign is
    unknown; with ``ints``: decide unknown signs exactly.
    """
    _, triples, _ = _structure(idx.shape[1])
    some = False
    for n_, (p, q, r) in enumerate(triples):
        rows = np.take(table.pair_u, lin[(p, q)], axis=1)
        t = table.pair_tol[lin[(p, q)]]
        wk = _rows_to_w(np.take(table.wrench, idx[:, r], axis=1))
        ex = None if ints is None else (ints, idx[:, p], idx[:, q], idx[:, r])
        got = _triple_part(_u_from_rows(rows), t, wk, ex, unknown is not None)
        if unknown is None:
            tc[n_] = got
            continue
        tc[n_] = got[0]
        if got[1] is not None:
            unknown[n_] = got[1]
            some = True
    return some


def force_closure_indices(
    table: ContactTable,
    indices,
    *,
    method: Method = "exact",
    chunk: int = CHUNK,
    validate: bool = True,
):
    """Force closure of contact subsets of a shared contact set.

    Parameters
    ----------
    table : ContactTable
        From :func:`prepare`.
    indices : (K, m) int
        Contact indices of each candidate (sorted within each row before use).
    method : {"exact", "paper", "lp"}
        As in :func:`force_closure`; only ``"exact"`` uses the precomputed pair tables.
    chunk : int
        Candidates evaluated at once (memory bound).
    validate : bool, default True
        ``False`` trusts ``indices``: integers in ``[0, N)``, already sorted within each row
        (a search's own candidates, checked when they were made).

    Returns
    -------
    (K,) bool
        The same as ``force_closure(points[s], normals[s], mu, method=method,
        center=..., torque_scale=...)`` with ``s`` the row-sorted indices.
    """
    _as_method(method)
    chunk = _as_chunk(chunk)
    idx = _as_indices(table, indices, validate)
    k, m = idx.shape
    if method != "exact":
        mu_f = np.full(k, table.mu)
        return _decide_batch(
            table.points[idx], table.normals[idx], mu_f, table.center, table.torque_scale,
            method, chunk,
        )  # fmt: skip
    use_triples = m >= 4 and table.size <= TRIPLE_TABLE_MAX_N
    out = np.zeros(k, dtype=bool)
    for s in range(0, k, chunk):
        out[s : s + chunk] = _indexed_chunk(table, idx[s : s + chunk], use_triples)
    return out


def _indexed_chunk(table, idx, use_triples):
    """Verdicts of one chunk: the compiled filter first, when in use, then the numpy path.

    With the triple table (m >= 4, small N) the codes of a candidate's triples are read from
    it (compiled when in use: ``_kernel.coded_states``), faster than evaluating the triple
    determinants again.
    """
    if use_triples:  # compiled, the same codes and rule; else the numpy path reads them
        state = coded_states(table, idx, _triple_table(table))
    else:
        state = indexed_states(table, idx) if idx.shape[1] >= 2 else None
    if state is None:
        return _indexed_verdicts(table, idx, use_triples)
    out = state == 1
    todo = np.flatnonzero(state == 2)
    if todo.size:  # few: the exact fallback (and, without the triple table, the filter again)
        out[todo] = _indexed_verdicts(table, idx[todo], use_triples)
    return out
