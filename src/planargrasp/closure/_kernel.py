"""Which kernel runs the float filter: compiled with numba when it is installed, else numpy.

``PLANARGRASP_KERNEL=numpy`` forces the numpy path; ``PLANARGRASP_KERNEL=numba`` requires numba
(an error when it is missing); unset or empty: numba when importable. The compiled kernels only
replace the float filter (see :mod:`planargrasp.closure._numba`): the grasps it leaves
undecided go to the numpy path and its exact fallback, so the verdicts never depend on the
kernel. numba is imported on the first verdict, not with the package.
"""

from __future__ import annotations

import functools
import importlib.util
import os
import sys
import threading
import time
import weakref
from itertools import combinations

import numpy as np

from planargrasp.errors import KernelError

#: The environment variable that picks the kernel.
KERNEL_ENV = "PLANARGRASP_KERNEL"

#: Calls of the compiled kernels since import (``compiled_calls``), and the grasps they decided.
_CALLS = [0, 0]

#: Largest contact count whose pair table the compiled indexed kernels copy row-wise (96 bytes
#: a pair: 96 MB at N = 1000); above it the numpy path decides.
_ROWS_MAX_N = 1000

#: With numba installed and ``PLANARGRASP_KERNEL`` unset, the compiled kernels take over once
#: the process has decided this many grasps on the numpy path: loading numba and its cached
#: kernels costs about a second, more than numpy spends on a small plan (the README's gear:
#: 41,664 sets). ``PLANARGRASP_KERNEL=numba`` uses them from the first grasp.
AUTO_AFTER = 1 << 21

#: The finger counts the compiled kernels take over by themselves (``PLANARGRASP_KERNEL``
#: unset), those measured faster than numpy (``python scripts/bench_kernel.py``: the batch
#: test 4.7, 6.9, 1.3 and 1.4 times numpy at m = 2..5; ``python scripts/bench_closure.py
#: --kernel both``: the ``prune=False`` search at m = 4 5.8 times, the database grid 3.7
#: times). Larger m keep numpy unless ``PLANARGRASP_KERNEL=numba``.
AUTO_FINGERS = (2, 3, 4, 5)

#: Largest finger count of the masked looped kernels (``_numba.batch_states_masked``,
#: ``indexed_states_masked``): their ``C(2 m, 2)`` slots are bits of one int64. Larger m
#: (to 32) take the slot-looped kernels.
MASKED_MAX_M = 5

#: Grasps decided on the numpy path while below :data:`AUTO_AFTER`.
_SEEN = [0]

#: Seconds a first call may take before a progress line says that numba is compiling.
_COMPILE_NOTE_AFTER = 1.0


@functools.cache
def _numba_version():
    try:
        if importlib.util.find_spec("numba") is None:
            return None
    except (ImportError, ValueError):  # a numba module that is blocked or half-installed
        return None
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("numba")
    except PackageNotFoundError:  # pragma: no cover - an unpackaged numba
        return "unknown"


def kernel_name() -> str:
    """Return the kernel in use, ``"numba"`` or ``"numpy"`` (read from the environment).

    Returns
    -------
    str
        ``"numba"`` when numba is installed and ``PLANARGRASP_KERNEL`` is not ``numpy``.

    Raises
    ------
    KernelError
        When ``PLANARGRASP_KERNEL`` is not ``numba``, ``numpy`` or empty, or is ``numba`` and
        numba is not installed.
    """
    want = os.environ.get(KERNEL_ENV, "").strip().lower()
    if want not in ("", "numba", "numpy"):
        raise KernelError(f"{KERNEL_ENV}: expected 'numba' or 'numpy', got {want!r}")
    if want == "numpy":
        return "numpy"
    if _numba_version() is None:
        if want == "numba":
            raise KernelError(
                f"{KERNEL_ENV}=numba but numba is not installed: pip install 'planargrasp[fast]'"
            )
        return "numpy"
    return "numba"


def kernel_info() -> str:
    """Return the kernel in use with its version, e.g. ``"numba 0.61.0"`` or ``"numpy"``.

    Returns
    -------
    str
        What ``planargrasp --version`` prints in brackets.
    """
    name = kernel_name()
    return f"numba {_numba_version()}" if name == "numba" else "numpy"


def compiled_calls() -> int:
    """Return how many times a compiled kernel has run since import (a diagnostic).

    Returns
    -------
    int
        Zero on the numpy kernel; tests use it to check the compiled path is taken.
    """
    return _CALLS[0]


@functools.cache
def _module():
    from planargrasp.closure import _numba

    return _numba


def _unrolled(kind, m):
    """Return the unrolled kernel for ``m`` (see ``_unroll``), or None when it has none."""
    from planargrasp.closure import _unroll

    have = _unroll.UNROLLED_MARGINS if kind.startswith("eps_") else _unroll.UNROLLED
    return _unroll.unrolled(kind, m) if m in have else None


_WARM = set()


def _first_call(fn, args):
    """Run a compiled kernel, saying so on stderr when its first call compiles for long."""

    def say():
        sys.stderr.write(
            "planargrasp: loading the numba kernel (compiled on first use, then cached)...\n"
        )
        sys.stderr.flush()

    note = threading.Timer(_COMPILE_NOTE_AFTER, say)
    note.daemon = True
    note.start()
    start = time.perf_counter()
    try:
        fn(*args)
    finally:
        note.cancel()
    _WARM.add(fn)
    return time.perf_counter() - start


def _run(fn, args):
    if fn not in _WARM:
        _first_call(fn, args)
    else:
        fn(*args)
    _CALLS[0] += 1


@functools.cache
def _tables(m):
    """Index tables of the compiled kernels for ``m`` positions (see ``_numba``)."""
    nw = 2 * m
    dets = list(combinations(range(nw), 3))
    number = {d: t for t, d in enumerate(dets)}
    tol_c, same = [], []
    for a, b, c in dets:
        ca, cb, cc = a // 2, b // 2, c // 2
        # the products of the numpy path: (DET_RTOL M_i M_j) M_x with (i, j) a contact pair
        tol_c.append((ca, cc, ca) if ca == cb else (ca, cb, cb) if cb == cc else (ca, cb, cc))
        same.append(int(ca == cb or cb == cc))
    slots = list(combinations(range(nw), 2))
    slot_no = {s: n for n, s in enumerate(slots)}
    slot_t = [[number[tuple(sorted((a, b, x)))] for x in range(nw) if x not in (a, b)]
              for a, b in slots]  # fmt: skip
    slot_f = [[int(a < x < b) for x in range(nw) if x not in (a, b)] for a, b in slots]
    pair_slot = [
        [slot_no[(2 * p + a, 2 * q + b)] for a in range(2) for b in range(2)]
        + [slot_no[(2 * p, 2 * p + 1)], slot_no[(2 * q, 2 * q + 1)]]
        for p, q in combinations(range(m), 2)
    ]
    tri_at = [
        number[(2 * p + a, 2 * q + b, 2 * r + c)]
        for p, q, r in combinations(range(m), 3)
        for a in range(2)
        for b in range(2)
        for c in range(2)
    ]
    # the slot bit masks of each determinant (the masked kernels; meaningful for m <= 5)
    bit = [(1 << s) if s < 63 else 0 for s in range(len(slots))]
    msame = [bit[slot_no[(a, b)]] | bit[slot_no[(b, c)]] for a, b, c in dets]
    mswap = [bit[slot_no[(a, c)]] for a, b, c in dets]
    i64 = functools.partial(np.array, dtype=np.int64)

    def shaped(a):
        return a.reshape(len(slots), max(nw - 2, 0))

    return {
        "tol_c": i64(tol_c).reshape(-1, 3),
        "same": i64(same),
        "slot_t": shaped(i64(slot_t)),
        "slot_f": shaped(i64(slot_f)),
        "pair_slot": i64(pair_slot).reshape(-1, 6),
        "tri_at": i64(tri_at),
        "msame": i64(msame),
        "mswap": i64(mswap),
        "tri_same": i64([msame[t] for t in tri_at]),
        "tri_swap": i64([mswap[t] for t in tri_at]),
    }


def _forced() -> bool:
    """Whether ``PLANARGRASP_KERNEL=numba`` asks for the compiled kernels everywhere."""
    return os.environ.get(KERNEL_ENV, "").strip().lower() == "numba"


def _compiled(count: int, m: int) -> bool:
    """Whether ``count`` more grasps of ``m`` contacts go to the compiled kernel.

    Forced by ``PLANARGRASP_KERNEL=numba``; else only for :data:`AUTO_FINGERS` once the
    process has decided :data:`AUTO_AFTER` grasps on numpy.
    """
    if kernel_name() != "numba":
        return False
    if _forced():
        return True
    if m not in AUTO_FINGERS:
        return False
    if _SEEN[0] >= AUTO_AFTER:
        return True
    _SEEN[0] += count
    return False


def compiled_margin_tables(m: int) -> bool:
    """Whether the ``m >= 4`` L1 margins run compiled from the plane tables (:func:`tabled_l1`).

    They read the pair rows only (and a triple bound table of their own), so the plane
    tables then leave out the triple rows and the triple reach and bound tables, which only
    the numpy path reads (it still computes every margin without them, as for a table over
    its budget). True when forced, or for :data:`AUTO_FINGERS` once the compiled kernels
    have taken over (past :data:`AUTO_AFTER` grasps): a plan before that keeps its tables.
    """
    if m < 4 or kernel_name() != "numba":
        return False
    return _forced() or (m in AUTO_FINGERS and _SEEN[0] >= AUTO_AFTER)


def contact_reach(su, nu, ue, out) -> bool:
    """Fill the reach values of ``_planes._contact_reach`` compiled; False on the numpy kernel.

    Used for tables of at least :data:`AUTO_AFTER` values (the pair and triple reach tables of
    the ``m >= 4`` margins, built once per contact set), or any with
    ``PLANARGRASP_KERNEL=numba``.
    """
    if kernel_name() != "numba" or not (_forced() or out.size >= AUTO_AFTER):
        return False
    rows = tuple(np.ascontiguousarray(x, dtype=np.float64) for x in (*su, nu))
    ue6 = np.ascontiguousarray(ue[:6], dtype=np.float64)
    _run(_margin_module().contact_reach, (*rows, ue6, out))
    return True


def index_check(idx, n):
    """Check the index rows ``idx (K, m)`` int64 against ``n`` contacts in one compiled pass.

    Returns None when the compiled kernel is not loaded (the numpy checks run), else 0 (in
    range, sorted within rows), 1 (in range, some row unsorted) or 2 (out of range: the numpy
    checks say which).
    """
    if kernel_name() != "numba" or not (_forced() or _SEEN[0] >= AUTO_AFTER):
        return None
    return int(_margin_module().index_state(idx, n))


def batch_states(p, n, mu):
    """Filter states of grasps ``p, n (K, m, 2)``, ``mu (K,)``, or None on the numpy kernel.

    0: not force-closure, 1: force-closure, 2: undecided (the exact path decides).
    """
    if p.shape[1] > 32 or not _compiled(p.shape[0], p.shape[1]):
        return None
    m = p.shape[1]
    out = np.empty(p.shape[0], dtype=np.int8)
    arrays = tuple(np.ascontiguousarray(x, dtype=np.float64) for x in (p, n, mu))
    unrolled = _unrolled("batch", m)
    if unrolled is not None:
        _run(unrolled, (*arrays, out))
        return out
    tab = _tables(m)
    if m <= MASKED_MAX_M:
        tabs = tuple(tab[x] for x in ("tol_c", "same", "msame", "mswap"))
        _run(_module().batch_states_masked, (*arrays, *tabs, out))
        return out
    tabs = tuple(tab[x] for x in ("tol_c", "same", "slot_t", "slot_f"))
    _run(_module().batch_states, (*arrays, *tabs, out))
    return out


def indexed_states(table, idx):
    """Filter states of the sorted candidates ``idx (K, m)`` of a ``ContactTable``, or None."""
    if idx.shape[1] > 32 or not _compiled(idx.shape[0], idx.shape[1]):
        return None
    out = np.empty(idx.shape[0], dtype=np.int8)
    m = idx.shape[1]
    if table.size > _ROWS_MAX_N:
        return None
    common = (np.ascontiguousarray(idx, dtype=np.int64), np.int64(table.size))
    tables = (table.pair_code, _pair_rows(table), table.pair_tol, table.wrench)
    unrolled = _unrolled("indexed", m)
    tab = _tables(m)
    if unrolled is not None:
        _run(unrolled, (*common, *tables, out))
    elif m <= MASKED_MAX_M:
        tabs = tuple(tab[x] for x in ("pair_slot", "tri_same", "tri_swap"))
        _run(_module().indexed_states_masked, (*common, *tables, tabs, out))
    else:
        tabs = (len(tab["same"]), *(tab[x] for x in ("slot_t", "slot_f", "pair_slot", "tri_at")))
        _run(_module().indexed_states, (*common, *tables, tabs, out))
    return out


def _pair_rows(table):
    """Return the pair cross products as rows ``(N * N, 12)`` (``pair_u.T``, cached).

    Each pair's 12 values in one place (two cache lines) for the compiled indexed kernels.
    """
    rows = table._cache.get("pair_rows")
    if rows is None:
        rows = table._cache["pair_rows"] = np.ascontiguousarray(table.pair_u.T)
    return rows


def triple_codes(table):
    """Return the table's triple codes and unknown codes built compiled, or None (numpy).

    ``_numba.triple_codes``: the determinants and the code layout of
    ``_table._triple_table``, so the same two arrays (``unknown`` None when every sign is
    known). Taken whenever the compiled kernel is loaded (``PLANARGRASP_KERNEL=numba``, or
    once :data:`AUTO_AFTER` grasps were decided): the table costs ``N**3`` entries.
    """
    if kernel_name() != "numba" or not (_forced() or _SEEN[0] >= AUTO_AFTER):
        return None
    nn = table.size
    codes = np.empty(nn**3, dtype=np.uint32)
    unknown = np.empty(nn**3, dtype=np.uint32)
    some = np.zeros(1, dtype=np.bool_)
    args = (_pair_rows(table), table.pair_tol, np.ascontiguousarray(table.wrench), codes,
            unknown, some)  # fmt: skip
    _run(_module().triple_codes, args)
    return codes, (unknown if some[0] else None)


def coded_states(table, idx, codes):
    """Filter states of ``idx (K, m)`` from the table's pair and triple codes, or None.

    ``codes = (tt, tu)``: ``_table._triple_table``'s codes and unknown codes (or None);
    compiled ``_numba.coded_states``, the rule of the numpy path's ``_codes._settled``.
    """
    if not _compiled(idx.shape[0], idx.shape[1]):
        return None
    tt, tu = codes
    out = np.empty(idx.shape[0], dtype=np.int8)
    args = (np.ascontiguousarray(idx, dtype=np.int64), np.int64(table.size), table.pair_code,
            tt, tt if tu is None else tu, tu is not None, out)  # fmt: skip
    _run(_module().coded_states, args)
    return out


@functools.cache
def _margin_module():
    from planargrasp.closure import _numba_margin

    return _numba_margin


def wrench_margins(w, norm, planes, orient_rtol, least):
    """Margins ``(K,)`` of force-closure grasps with wrenches ``w (6 m, K)``, or None.

    Row ``3 e + x`` of ``w`` is component ``x`` of edge wrench ``e`` (``2 q`` and ``2 q + 1``
    for contact ``q``).

    ``norm``: ``"l1"`` (``planes = (a, b, c)``, the wrench triples of the planes) or
    ``"linf"``; ``orient_rtol`` and ``least``: ``ORIENT_RTOL`` and ``MIN_MARGIN`` of the numpy
    path. None on the numpy kernel (the caller computes them there).
    """
    if w.shape[0] < 12 or not _compiled(w.shape[1], w.shape[0] // 6):
        return None
    return _margins(np.ascontiguousarray(w, dtype=np.float64), norm, planes, orient_rtol, least)


def indexed_margins(unit_wrench, idx, norm, planes, orient_rtol, least):
    """Margins ``(K,)`` of force-closure sets ``idx (K, m)`` of a table's contacts, or None.

    ``unit_wrench (>= 6, N)``: the table's unit wrench rows; gathered compiled into the
    layout of :func:`wrench_margins` (a copy: the same floats), then as there.
    """
    m = idx.shape[1]
    if m < 2 or not _compiled(idx.shape[0], m):
        return None
    w = np.empty((6 * m, idx.shape[0]))
    uw = np.ascontiguousarray(unit_wrench[:6], dtype=np.float64)
    _run(_margin_module().gather_wrenches, (uw, np.ascontiguousarray(idx, dtype=np.int64), w))
    return _margins(w, norm, planes, orient_rtol, least)


def tabled_l1(tabs, idx, orient_rtol):
    """Raw L1 values (before ``_positive``) of the sets ``idx (K, m)``, ``m >= 4``, or None.

    ``tabs``: the ``PlaneTables`` of their contact table, with its pair table. The values of
    ``_planes._eps_l1_indexed``, compiled (``_numba_margin.eps_l1_tabled``: the pair rows,
    the triple planes computed, pruned by the triple bound table of :func:`_triple_bounds`
    when it fits). None on the numpy kernel, without a pair table, or when a unit wrench
    lies outside ``BOUNDED`` (the numpy path then computes them).
    """
    m = idx.shape[1]
    if m < 4 or tabs.pair is None or not _compiled(idx.shape[0], m):
        return None
    mod = _margin_module()
    ue = np.ascontiguousarray(tabs.unit_wrench[:6], dtype=np.float64)
    if not np.all(np.abs(ue) <= mod.BOUNDED):
        return None
    p_any = tabs.pair_amb_any
    got = _triple_bounds(tabs, ue, mod, orient_rtol)
    flags = np.array([p_any is not None, got is not None], dtype=np.int64)
    p_any = np.zeros(1, dtype=bool) if p_any is None else p_any
    tbound, toff = (np.empty((1, 8)), np.zeros(1, dtype=np.int64)) if got is None else got
    out = np.empty(idx.shape[0])
    rows = np.ascontiguousarray(idx, dtype=np.int64)
    args = (rows, np.int64(tabs.contacts), tabs.c2, ue, tabs.pair, tabs.pair_amb, p_any,
            tbound, toff, flags, float(orient_rtol), out)  # fmt: skip
    _run(mod.eps_l1_tabled, args)
    return out


def pair_bounds(tabs, idx, thr):
    """Which sets ``idx (K, m)`` have a pair-plane bound ``>= thr``, or None (numpy kernel).

    ``tabs``: the ``PlaneTables`` of their contact table, with its pair rows; the bound of
    the pruned search (``search/_bound.py``), compiled (``_numba_margin.pair_bound_keep``):
    the same plane values, so the same sets kept.
    """
    m = idx.shape[1]
    if m < 2 or tabs.pair is None or not _compiled(idx.shape[0], m):
        return None
    keep = np.empty(idx.shape[0], dtype=np.bool_)
    ue = np.ascontiguousarray(tabs.unit_wrench[:6], dtype=np.float64)
    args = (np.ascontiguousarray(idx, dtype=np.int64), tabs.c2, tabs.pair, ue, float(thr), keep)
    _run(_margin_module().pair_bound_keep, args)
    return keep


#: Largest triple bound table of the compiled m >= 4 margins (``_triple_bounds``), in bytes.
TRIPLE_BOUND_BYTES = 256 * 2**20

#: The triple bound tables built, by plane tables (weak keys: freed with them).
_BOUNDS = weakref.WeakKeyDictionary()


def _triple_bounds(tabs, ue, mod, orient_rtol):
    """Return ``(bounds (T, 8), offsets (N * N,))`` of every triple plane, or None.

    ``_numba_margin.triple_bounds``, built compiled once per plane tables (cached while they
    live) when they are within :data:`TRIPLE_BOUND_BYTES` (64 bytes a triple).
    """
    got = _BOUNDS.get(tabs)
    if got is not None:
        return got
    nn = tabs.contacts
    ntri = nn * (nn - 1) * (nn - 2) // 6
    if ntri == 0 or ntri * 64 > TRIPLE_BOUND_BYTES:
        return None
    out = np.empty((ntri, 8))
    toff = np.zeros(nn * nn, dtype=np.int64)
    _run(mod.triple_bounds, (ue, float(orient_rtol), toff, out))
    for a in (out, toff):
        a.setflags(write=False)
    got = _BOUNDS[tabs] = (out, toff)
    return got


def _margins(w, norm, planes, orient_rtol, least):
    out = np.empty(w.shape[1])
    if norm == "l1":
        a, b, c = (np.ascontiguousarray(x, dtype=np.int64) for x in planes)
        unrolled = _unrolled("eps_l1", w.shape[0] // 6)
        if unrolled is not None:  # m = 2, 3: every plane in straight-line code
            rtol = float(orient_rtol)
            _run_unrolled(unrolled, _margin_module().redo_l1, w, (rtol, float(least)),
                          (a, b, c, rtol, float(least)), out)  # fmt: skip
        else:
            _run(_margin_module().eps_l1, (w, a, b, c, float(orient_rtol), float(least), out))
    else:
        normals = _linf_normals(w.shape[0] // 6)
        unrolled = _unrolled("eps_linf", w.shape[0] // 6)
        if unrolled is not None:
            _run_unrolled(unrolled, _margin_module().redo_linf, w, (float(least),),
                          (*normals, float(least)), out)  # fmt: skip
        else:
            _run(_margin_module().eps_linf, (w, *normals, float(least), out))
    return out


def _run_unrolled(kernel, redo, w, head, tail, out):
    """Run an unrolled margin kernel, then ``redo`` (the scalar loops) on the grasps it marks.

    ``kernel(w, *head, bound, out, marks)`` marks the grasps outside ``BOUNDED``;
    ``redo(w, rows, *tail, out)`` computes them again.
    """
    marks = np.empty(w.shape[1], dtype=np.bool_)
    _run(kernel, (w, *head, float(_margin_module().BOUNDED), out, marks))
    rows = np.flatnonzero(marks)
    if rows.size:
        redo(w, rows, *tail, out)


@functools.cache
def _linf_normals(m):
    """Return the L-infinity margin's candidate normals as pairs of edge offsets.

    Edge ``j`` (``w_1``, ``w_2``, ``w_2 - w_1``) of contact ``q`` is at offset ``9 q + 3 j``:
    each contact's ``w_1 x w_2``, then edge ``i`` of ``p`` times edge ``j`` of ``q > p``.
    """
    pairs = [(9 * q, 9 * q + 3) for q in range(m)]
    for p, q in combinations(range(m), 2):
        pairs += [(9 * p + 3 * i, 9 * q + 3 * j) for i in range(3) for j in range(3)]
    return tuple(np.array(x, dtype=np.int64) for x in zip(*pairs, strict=True))


def batch_margins(p, n, mu, c, rho, sel, norm, planes, orient_rtol, least):
    """Margins ``(S,)`` of the force-closure grasps ``sel`` of a chunk, or None (numpy kernel).

    ``p, n (K, m, 2)``: points and normals (any positive length: made unit compiled, as the
    numpy path does), ``mu (K,)``, ``c (2,)``, ``rho`` a float; the wrenches are computed
    compiled with the operations of ``_contact_wrenches``, then as :func:`wrench_margins`.
    """
    if c.ndim != 1 or p.shape[1] < 2 or not _compiled(sel.size, p.shape[1]):
        return None
    w = np.empty((6 * p.shape[1], sel.size))
    arrays = tuple(np.ascontiguousarray(x, dtype=np.float64) for x in (p, n, mu))
    cx, cy = float(c[0]), float(c[1])
    rows = np.ascontiguousarray(sel, dtype=np.int64)
    _run(_margin_module().unit_wrenches, (*arrays, cx, cy, float(rho), rows, w))
    return _margins(w, norm, planes, orient_rtol, least)
