"""The kernel selector and the compiled float filter (planargrasp.closure._kernel, _numba, _unroll).

The compiled kernels must give the numpy path's verdicts on every input, and the count of
exact signs must agree too (the same filter, the same undecided grasps). Tests that need numba
skip with a reason when it is absent; the selector's tests run either way.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from itertools import combinations

import numpy as np
import pytest
from reference import fc_fraction
from test_exact import adversarial, stacked

from planargrasp.closure import (
    KERNEL_ENV,
    MIN_MARGIN,
    _kernel,
    _table,
    compiled_calls,
    epsilon,
    epsilon_indices,
    exact_sign_count,
    force_closure,
    force_closure_indices,
    kernel_info,
    kernel_name,
    prepare,
    score_batch,
)
from planargrasp.errors import InputError, KernelError

HAVE_NUMBA = importlib.util.find_spec("numba") is not None
needs_numba = pytest.mark.skipif(
    not HAVE_NUMBA, reason="numba is not installed (pip install '.[fast]')"
)


def both(monkeypatch, fn, *args, **kw):
    """``fn(*args)`` on the numba and the numpy kernel, with the exact signs each computed."""
    out = []
    for name in ("numba", "numpy"):
        monkeypatch.setenv(KERNEL_ENV, name)
        before = exact_sign_count()
        out.append((fn(*args, **kw), exact_sign_count() - before))
    monkeypatch.delenv(KERNEL_ENV)
    return out


# ------------------------------------------------------------------------------ the selector


def test_the_environment_picks_the_kernel(monkeypatch):
    monkeypatch.setenv(KERNEL_ENV, "numpy")
    assert kernel_name() == "numpy" and kernel_info() == "numpy"
    monkeypatch.setenv(KERNEL_ENV, "cuda")
    with pytest.raises(KernelError, match="PLANARGRASP_KERNEL"):
        kernel_name()
    monkeypatch.setattr(_kernel, "_numba_version", lambda: None)  # as without numba
    monkeypatch.setenv(KERNEL_ENV, "numba")
    with pytest.raises(KernelError, match=r"pip install 'planargrasp\[fast\]'"):
        kernel_name()
    monkeypatch.delenv(KERNEL_ENV)
    assert kernel_name() == "numpy"


def test_a_bad_kernel_is_a_clear_error_of_the_verdict(monkeypatch):
    monkeypatch.setenv(KERNEL_ENV, "fortran")
    with pytest.raises(KernelError, match="'fortran'"):
        force_closure([[1, 0], [-1, 0]], [[-1, 0], [1, 0]], 0.5)


@pytest.mark.parametrize("env", ["numpy", ""])
def test_version_names_the_kernel(env):
    proc = subprocess.run(
        [sys.executable, "-m", "planargrasp.cli", "--version"],
        capture_output=True, text=True, check=True,
        env={**__import__("os").environ, KERNEL_ENV: env},
    )  # fmt: skip
    want = "(kernel: numba " if env == "" and HAVE_NUMBA else "(kernel: numpy)"
    assert proc.stdout.startswith("planargrasp ") and want in proc.stdout, proc.stdout


def test_numpy_kernel_never_calls_the_compiled_one(monkeypatch):
    monkeypatch.setenv(KERNEL_ENV, "numpy")
    before = compiled_calls()
    force_closure(np.zeros((5, 3, 2)) + np.arange(3)[:, None], np.ones((5, 3, 2)), 0.5)
    assert compiled_calls() == before


@needs_numba
def test_the_compiled_path_is_used_when_numba_is_present(monkeypatch):
    monkeypatch.delenv(KERNEL_ENV, raising=False)
    assert kernel_name() == "numba" and kernel_info().startswith("numba ")
    rng = np.random.default_rng(0)
    # a small plan stays on numpy (loading numba would cost more than it saves) ...
    monkeypatch.setattr(_kernel, "_SEEN", [0])
    before = compiled_calls()
    force_closure(rng.normal(size=(50, 3, 2)), rng.normal(size=(50, 3, 2)), 0.5)
    assert compiled_calls() == before and _kernel._SEEN[0] == 50
    # ... and past AUTO_AFTER grasps every verdict's filter at m = 2, 3 runs compiled, while
    # the looped kernels of larger m (slower than numpy) wait for PLANARGRASP_KERNEL=numba
    monkeypatch.setattr(_kernel, "AUTO_AFTER", 50)
    for m in (2, 3, 4, 5):
        before = compiled_calls()
        force_closure(rng.normal(size=(50, m, 2)), rng.normal(size=(50, m, 2)), 0.5)
        assert compiled_calls() == before + (m in _kernel.AUTO_FINGERS), m
    monkeypatch.setenv(KERNEL_ENV, "numba")
    before = compiled_calls()
    force_closure(rng.normal(size=(50, 5, 2)), rng.normal(size=(50, 5, 2)), 0.5)
    assert compiled_calls() == before + 1
    monkeypatch.delenv(KERNEL_ENV)
    t = prepare(rng.normal(size=(9, 2)), rng.normal(size=(9, 2)), 0.5)
    for m in (2, 3):  # m >= 4 on small tables reads the numpy path's triple table
        before = compiled_calls()
        force_closure_indices(t, np.array(list(combinations(range(9), m))))
        assert compiled_calls() == before + 1, m


# ----------------------------------------------------------- the same verdicts, bit for bit


def degenerate(rng, k, m):
    """Grasps on an integer grid (exact zeros), collinear, coincident, parallel, mu = 0."""
    p = rng.integers(-2, 3, (k, m, 2)).astype(float)
    n = rng.integers(-1, 2, (k, m, 2)).astype(float)
    n[(n == 0).all(-1)] = [1.0, 0.0]
    mu = rng.choice([0.0, 0.5, 1.0, 2.0], k)
    third = k // 3
    p[:third, :, 1] = 0.0  # collinear contacts
    n[third : 2 * third] = n[third : 2 * third, :1]  # parallel (or opposite) normals
    p[2 * third :: 2, 1] = p[2 * third :: 2, 0]  # coincident contacts
    return p, n, mu


def scaled(rng, p):
    """The same grasps moved far away, shrunk below and blown above the filter's safe range."""
    s = rng.choice([1.0, 1e6, 2.0**-120, 2.0**110, 1e-300], (len(p), 1, 1))
    return p * s + rng.choice([0.0, 1e7, -(2.0**45)], (len(p), 1, 1))


SIZES = {2: 50000, 3: 40000, 4: 6000, 5: 2000, 6: 800}


@needs_numba
@pytest.mark.parametrize("m", [2, 3, 4, 5, 6])
def test_batch_verdicts_and_exact_counts_equal_the_numpy_path(monkeypatch, m):
    rng = np.random.default_rng(40 + m)
    k = SIZES[m]
    sets = {
        "random": (rng.normal(size=(k, m, 2)), rng.normal(size=(k, m, 2)), rng.uniform(0, 2, k)),
        "degenerate": degenerate(rng, k // 8, m),
    }
    p, n, mu = degenerate(rng, k // 16, m)
    sets["scaled"] = (scaled(rng, p), n * rng.choice([1.0, 1e-200, 1e200]), mu)
    for name, (p, n, mu) in sets.items():
        (got, c_numba), (want, c_numpy) = both(monkeypatch, force_closure, p, n, mu)
        assert np.array_equal(got, want), (name, np.flatnonzero(got != want)[:5])
        assert c_numba == c_numpy, name
        assert 0 < want.sum() < len(want) or name == "scaled", name


@needs_numba
def test_the_counts_of_both_kernels_add_up_to_the_settled_states(monkeypatch):
    """The filter's settled states agree with the exact verdicts; only state 2 is left over."""
    monkeypatch.setenv(KERNEL_ENV, "numba")
    rng = np.random.default_rng(3)
    p, n, mu = degenerate(rng, 3000, 3)
    state = _kernel.batch_states(p, n, mu)
    exact = force_closure(p, n, mu)
    assert set(np.unique(state)) <= {0, 1, 2}
    assert (exact[state == 1]).all() and not exact[state == 0].any()
    assert (state == 2).any()  # integer grids have exact zeros the filter cannot settle


@needs_numba
@pytest.mark.parametrize("m", [2, 3, 4])
def test_compiled_verdicts_match_the_rational_reference(monkeypatch, m):
    rng = np.random.default_rng(900 + m)
    cases = [adversarial(rng, m) for _ in range({2: 150, 3: 100, 4: 40}[m])]
    p, n, mu = stacked(cases)
    monkeypatch.setenv(KERNEL_ENV, "numba")
    got = force_closure(p, n, mu)
    want = [fc_fraction(c[0].tolist(), c[1].tolist(), float(c[2])) for c in cases]
    assert got.tolist() == want


def _outlines(kind, count):
    if kind == "ellipse":
        a = np.linspace(0, 2 * np.pi, count, endpoint=False)
        return np.c_[2 * np.cos(a), np.sin(a)], -np.c_[np.cos(a) / 2, np.sin(a)]
    s = np.linspace(-1.0, 1.0, count // 4, endpoint=False)
    one = np.ones_like(s)
    p = np.r_[np.c_[s, -one], np.c_[one, s], np.c_[-s, one], np.c_[-one, -s]]
    n = np.repeat([[0.0, 1.0], [-1.0, 0.0], [0.0, -1.0], [1.0, 0.0]], count // 4, axis=0)
    return p, n


@needs_numba
@pytest.mark.parametrize("kind", ["ellipse", "square"])
@pytest.mark.parametrize("mu", [0.0, 0.3, 1.0])
@pytest.mark.parametrize("triples", [False, True])
def test_indexed_verdicts_equal_the_numpy_path(monkeypatch, kind, mu, triples):
    """The compiled indexed test, bit for bit, with and without the triple code table.

    Without it the compiled kernels evaluate the triple determinants at every m; with it
    (m >= 4) they read the codes (``_numba.coded_states``), unknown signs included (the
    square's collinear contacts).
    """
    monkeypatch.setattr(_table, "TRIPLE_TABLE_MAX_N", 1000 if triples else 0)
    p, n = _outlines(kind, 24)
    rng = np.random.default_rng(5)
    for m in (2, 3, 4, 5, 6) if triples else (2, 3, 4, 5):
        idx = np.array(list(combinations(range(24), m)))
        idx = np.r_[idx[rng.permutation(len(idx))[:2000]], rng.integers(0, 24, (300, m))]
        t = prepare(p, n, mu)
        (got, c_numba), (want, c_numpy) = both(monkeypatch, force_closure_indices, t, idx)
        assert np.array_equal(got, want), (m, np.flatnonzero(got != want)[:5])
        assert c_numba == c_numpy, m
        s = np.sort(idx, axis=1)
        assert np.array_equal(got, force_closure(p[s], n[s], mu)), m
        if triples and m >= 4:  # the codes were read compiled
            monkeypatch.setenv(KERNEL_ENV, "numba")
            before = compiled_calls()
            force_closure_indices(prepare(p, n, mu), idx)
            assert compiled_calls() > before and "triple" in t._cache, m
            monkeypatch.delenv(KERNEL_ENV)


def random_grasps(rng, k, m):
    """Contacts near an ellipse with noisy inward normals (a good share force-closure)."""
    ang = rng.uniform(0, 2 * np.pi, (k, m))
    pts = np.stack([2 * np.cos(ang), np.sin(ang)], -1)
    nrm = -np.stack([np.cos(ang) / 2, np.sin(ang)], -1) + 0.3 * rng.normal(size=(k, m, 2))
    return pts, nrm


def same_bits(a, b):
    """The two float arrays are equal bit for bit (the sign of a zero and NaNs included)."""
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


def margin_sets(rng, k, m):
    """Grasps for the margins: random, degenerate, far away or tiny, huge friction."""
    p, n, mu = degenerate(rng, k // 2, m)
    out = {
        "random": (rng.normal(size=(k, m, 2)), rng.normal(size=(k, m, 2)), rng.uniform(0, 2, k)),
        "degenerate": (p, n, mu),
        # contacts near an ellipse: a third to three quarters force-closure
        "ellipse": (*random_grasps(rng, k, m), rng.choice([0.0, 0.2, 0.5, 1.0], k)),
    }
    # out of the vectorised loops' range (torques above BOUNDED, overflow to inf) and tiny:
    # few, their verdicts are exact integer work
    few = 600 // m
    q, nn, mq = (x[:few] for x in out["ellipse"])
    s = rng.choice([1.0, 1e-150, 2.0**-120, 1e120, 1e200, 1e300], (few, 1, 1))
    out["scaled"] = (q * s + rng.choice([0.0, 1e7, -(2.0**45)], (few, 1, 1)), nn, mq)
    out["huge mu"] = (q, nn, rng.choice([0.5, 1e50, 1e120, 1e200], few))
    return out


@needs_numba
@pytest.mark.parametrize("m", [2, 3, 4, 5, 6])
@pytest.mark.parametrize("norm", ["l1", "linf"])
def test_margins_are_the_numpy_paths_bit_for_bit(monkeypatch, m, norm):
    """epsilon (and score_batch) on both kernels: the same floats, bit for bit."""
    rng = np.random.default_rng(70 + m)
    k = {2: 6000, 3: 4000, 4: 2000, 5: 800, 6: 400}[m]
    for name, (p, n, mu) in margin_sets(rng, k, m).items():
        frames = [((0.0, 0.0), 1.0)] + ([((0.3, -2.0), 3.5)] if name == "ellipse" else [])
        for c, rho in frames:
            kw = {"center": c, "torque_scale": rho, "norm": norm}
            (got, _), (want, _) = both(monkeypatch, epsilon, p, n, mu, **kw)
            bad = np.flatnonzero(got.view(np.int64) != want.view(np.int64))
            assert same_bits(got, want), (name, c, bad[:5], got[bad[:5]], want[bad[:5]])
            assert (want > 0).any() or name in ("scaled", "degenerate"), name
    # the search's scoring: verdicts and L1 margins in one pass
    p, n = random_grasps(rng, k, m)
    (got, _), (want, _) = both(monkeypatch, score_batch, p, n, 0.5, np.zeros(2), 2.0)
    assert np.array_equal(got[0], want[0]) and same_bits(got[1], want[1])


@needs_numba
def test_the_compiled_margins_handle_what_numpy_maps_to_the_least_margin(monkeypatch):
    """Overflowing torques (NaN planes on numpy) and marginal grasps: MIN_MARGIN on both."""
    p = np.array([[[1e300, 0.0], [-1e300, 0.0], [0.0, 1e300]], [[1, 0], [-1, 0], [0, 1]]])
    n = np.array([[[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0]]] * 2)
    for norm in ("l1", "linf"):
        (got, _), (want, _) = both(monkeypatch, epsilon, p, n, 0.5, norm=norm)
        assert same_bits(got, want) and want[0] == MIN_MARGIN and want[1] > 0.1, norm


@needs_numba
def test_the_compiled_margins_are_used_when_numba_is_present(monkeypatch):
    monkeypatch.setenv(KERNEL_ENV, "numba")
    rng = np.random.default_rng(9)
    p, n = random_grasps(rng, 500, 3)
    for norm in ("l1", "linf"):
        before = compiled_calls()
        epsilon(p, n, 0.5, norm=norm)
        # the verdicts' filter, the wrenches and the margins
        assert compiled_calls() == before + 3, norm
    t = prepare(*_outlines("ellipse", 16), 0.5)
    idx = np.array(list(combinations(range(16), 3)))
    fc = force_closure_indices(t, idx)
    before = compiled_calls()
    epsilon_indices(t, idx, norm="linf", verdicts=fc)
    assert compiled_calls() == before + 1
    monkeypatch.setenv(KERNEL_ENV, "numpy")
    before = compiled_calls()
    epsilon(p, n, 0.5)
    epsilon_indices(t, idx, norm="linf", verdicts=fc)
    assert compiled_calls() == before


@needs_numba
@pytest.mark.parametrize("norm", ["l1", "linf"])
def test_indexed_margins_are_the_numpy_paths_bit_for_bit(monkeypatch, norm):
    rng = np.random.default_rng(12)
    for kind, mu in (("ellipse", 0.5), ("square", 0.3), ("square", 0.0)):
        p, n = _outlines(kind, 24)
        t = prepare(p, n, mu, center=(0.1, 0.2), torque_scale=1.5)
        for m in (2, 3, 4):
            idx = np.array(list(combinations(range(24), m)))
            idx = np.r_[idx[rng.permutation(len(idx))[:1500]], rng.integers(0, 24, (200, m))]
            (got, _), (want, _) = both(monkeypatch, epsilon_indices, t, idx, norm=norm)
            assert same_bits(got, want), (kind, mu, m)
            s = np.sort(idx, axis=1)
            plain = epsilon(p[s], n[s], mu, center=(0.1, 0.2), torque_scale=1.5, norm=norm)
            assert same_bits(got, plain), (kind, mu, m)


@needs_numba
@pytest.mark.parametrize("limit", [None, 300_000, 100_000])
def test_the_compiled_table_margins_are_the_numpy_paths(monkeypatch, limit):
    """m >= 4 L1 margins from the plane tables (``eps_l1_tabled``), bit for bit.

    The compiled margins read the pair rows only (no triple rows are built for them) and
    compute the triple planes, pruned by their own triple bound table. ``limit``: the table
    budget, so that the pair reach table is built (None, 300000: the pruned search reads
    it), or neither it nor the bound table (100000: pruned by each plane's distance only).
    """
    from planargrasp.closure import _planes

    if limit is not None:
        monkeypatch.setattr(_planes, "EPS_TABLE_BYTES", limit)
    if limit == 100_000:
        monkeypatch.setattr(_kernel, "TRIPLE_BOUND_BYTES", 0)
    rng = np.random.default_rng(31)
    cases = (("ellipse", 0.5), ("square", 0.3), ("square", 0.0), ("ellipse", 1e40))
    for kind, mu in cases:
        p, n = _outlines(kind, 24)
        for m in (4, 5):
            t = prepare(p, n, mu, center=(0.1, 0.2), torque_scale=1.5)
            idx = np.array(list(combinations(range(24), m)))
            # in order (runs sharing their first m - 1 contacts: the prefix planes reused),
            # shuffled (a new prefix at almost every set), and with repeated contacts
            start = int(rng.integers(len(idx) - 1500))
            idx = np.r_[idx[start : start + 1500], idx[rng.permutation(len(idx))[:1500]],
                        rng.integers(0, 24, (200, m))]  # fmt: skip
            monkeypatch.setenv(KERNEL_ENV, "numba")
            before = compiled_calls()
            got = epsilon_indices(t, idx)
            assert compiled_calls() > before, (kind, mu, m)
            tabs = _planes.plane_tables(t, m)
            assert tabs.triple is None and tabs.pair is not None
            assert (tabs.pair_reach is None) == (limit == 100_000)
            assert (tabs in _kernel._BOUNDS) == (limit != 100_000 and mu < 1), (kind, mu, m)
            monkeypatch.setenv(KERNEL_ENV, "numpy")
            want = epsilon_indices(t, idx)
            assert same_bits(got, want), (kind, mu, m, np.flatnonzero(got != want)[:5])
            s = np.sort(idx, axis=1)
            plain = epsilon(p[s], n[s], mu, center=(0.1, 0.2), torque_scale=1.5)
            assert same_bits(got, plain), (kind, mu, m)
            assert (got > MIN_MARGIN).any() and (mu > 1 or not got.all()), (kind, mu, m)


def test_the_linf_normals_of_the_compiled_kernel_are_the_numpy_paths():
    """The candidate normals' edge offsets (``_kernel._linf_normals``) follow _eps_linf_chunk."""
    for m in (2, 3, 4):
        ci, cj = _kernel._linf_normals(m)
        edge = [(q, e) for q in range(m) for e in range(3)]  # offset 9 q + 3 e
        want = [((q, 0), (q, 1)) for q in range(m)]
        want += [((p, i), (q, j)) for p, q in combinations(range(m), 2)
                 for i in range(3) for j in range(3)]  # fmt: skip
        got = [(edge[i // 3], edge[j // 3]) for i, j in zip(ci, cj, strict=True)]
        assert got == want and len(got) == m + 9 * m * (m - 1) // 2


@needs_numba
def test_the_unrolled_kernels_equal_the_looped_one():
    """The generated kernels (m = 2..4) against the looped kernel on the same grasps."""
    from planargrasp.closure import _numba, _unroll

    rng = np.random.default_rng(11)
    for m in _unroll.UNROLLED:
        p, n, mu = degenerate(rng, 4000, m)
        p = np.r_[p, rng.normal(size=(4000, m, 2))]
        n = np.r_[n, rng.normal(size=(4000, m, 2))]
        mu = np.r_[mu, rng.uniform(0, 1, 4000)]
        got = np.empty(len(p), np.int8)
        _unroll.unrolled("batch", m)(p, n, mu, got)
        tab = _kernel._tables(m)
        want = np.empty(len(p), np.int8)
        _numba.batch_states(p, n, mu, tab["tol_c"], tab["same"], tab["slot_t"], tab["slot_f"],
                            want)  # fmt: skip
        assert np.array_equal(got, want), m


@needs_numba
@pytest.mark.parametrize("norm", ["l1", "linf"])
def test_the_unrolled_margins_equal_the_looped_kernels(monkeypatch, norm):
    """eps_l1_<m>, eps_linf_<m> (m = 2, 3) against the block loops, bit for bit, and in use."""
    from planargrasp.closure import _numba_margin, _unroll
    from planargrasp.closure._epsilon import ORIENT_RTOL, _plane_arrays
    from planargrasp.closure._numba_margin import BOUNDED

    rng = np.random.default_rng(21)
    for m in _unroll.UNROLLED_MARGINS:
        for name, (p, n, mu) in margin_sets(rng, 3000, m).items():
            w = np.empty((6 * m, len(p)))
            sel = np.arange(len(p), dtype=np.int64)
            _numba_margin.unit_wrenches(p, n, mu.astype(float), 0.0, 0.0, 1.0, sel, w)
            want, got = np.empty(len(p)), np.empty(len(p))
            if norm == "l1":
                a, b, c = (np.ascontiguousarray(x, dtype=np.int64) for x in _plane_arrays(m))
                _numba_margin.eps_l1(w, a, b, c, ORIENT_RTOL, MIN_MARGIN, want)
                redo = np.empty(len(p), dtype=bool)
                _unroll.unrolled("eps_l1", m)(w, ORIENT_RTOL, MIN_MARGIN, BOUNDED, got, redo)
                rows = np.flatnonzero(redo)
                _numba_margin.redo_l1(w, rows, a, b, c, ORIENT_RTOL, MIN_MARGIN, got)
            else:
                ci, cj = _kernel._linf_normals(m)
                _numba_margin.eps_linf(w, ci, cj, MIN_MARGIN, want)
                redo = np.empty(len(p), dtype=bool)
                _unroll.unrolled("eps_linf", m)(w, MIN_MARGIN, BOUNDED, got, redo)
                rows = np.flatnonzero(redo)
                _numba_margin.redo_linf(w, rows, ci, cj, MIN_MARGIN, got)
            assert same_bits(got, want), (m, name)
            assert (want > MIN_MARGIN).any() or name in ("scaled", "degenerate", "random")
    # epsilon at m = 3 runs the unrolled kernel
    monkeypatch.setenv(KERNEL_ENV, "numba")
    used = []
    real = _kernel._unrolled

    def counted(kind, m):
        used.append((kind, m))
        return real(kind, m)

    monkeypatch.setattr(_kernel, "_unrolled", counted)
    p, n = random_grasps(rng, 500, 3)
    epsilon(p, n, 0.5, norm=norm)
    assert (f"eps_{norm}", 3) in used


@needs_numba
def test_the_compiled_index_check_agrees_with_numpy(monkeypatch):
    """force_closure_indices' compiled check of the indices: the same answers and errors."""
    monkeypatch.setenv(KERNEL_ENV, "numba")
    p, n = _outlines("ellipse", 12)
    t = prepare(p, n, 0.5)
    rows = np.array(list(combinations(range(12), 3)), dtype=np.int64)
    assert _kernel.index_check(rows, 12) == 0
    shuffled = rows[:, ::-1].copy()  # every row unsorted
    assert _kernel.index_check(shuffled, 12) == 1
    assert _kernel.index_check(np.r_[rows, [[0, 1, 12]]], 12) == 2
    assert _kernel.index_check(np.r_[rows, [[-1, 1, 2]]], 12) == 2
    want = force_closure_indices(t, rows)
    assert np.array_equal(force_closure_indices(t, shuffled), want)
    for bad in ([[0, 1, 12]], [[-1, 1, 2]]):
        with pytest.raises(InputError, match="indices"):
            force_closure_indices(t, np.array(bad, dtype=np.int64))
    monkeypatch.setenv(KERNEL_ENV, "numpy")
    assert _kernel.index_check(rows, 12) is None
    assert np.array_equal(force_closure_indices(t, shuffled), want)


@needs_numba
def test_the_compiled_reach_tables_equal_the_numpy_ones(monkeypatch):
    """The m >= 4 margins' reach tables (plane supports over every contact), bit for bit."""
    from planargrasp.closure import _planes

    rng = np.random.default_rng(31)
    b, s, c = 50, 8, 40
    su = tuple(rng.normal(size=(b, s)) for _ in range(3))
    nu = np.abs(rng.normal(size=(b, s)))
    ue = rng.normal(size=(7, c))
    su[0][0, :3] = (np.nan, np.inf, 0.0)  # NaN and inf propagate as np.maximum does
    nu[1, :2] = (0.0, np.inf)
    ue[:, 0] = 0.0
    ue[4, 1] = -np.inf
    want = np.empty((b, c, s))
    with np.errstate(all="ignore"):  # inf * 0 (the planner's callers are quiet too)
        _planes._contact_reach_numpy(su, nu, ue, want)
    monkeypatch.setenv(KERNEL_ENV, "numba")
    got = np.empty((b, c, s))
    before = compiled_calls()
    _planes._contact_reach(su, nu, ue, got)
    assert compiled_calls() == before + 1
    assert same_bits(got, want)
    # and the whole tables of a contact set, through plane_tables (with the triple reach
    # tables, which only the numpy margins read)
    monkeypatch.setattr(_planes, "compiled_margin_tables", lambda m: False)
    p, n = _outlines("ellipse", 14)
    tables = {}
    for kernel in ("numpy", "numba"):
        monkeypatch.setenv(KERNEL_ENV, kernel)
        tables[kernel] = _planes.plane_tables(prepare(p, n, 0.5), 4)
    for name in ("pair_reach", "triple_reach", "triple_bound"):
        a, b = getattr(tables["numba"], name), getattr(tables["numpy"], name)
        assert a.dtype == b.dtype and np.array_equal(a.view(np.uint8), b.view(np.uint8)), name


@needs_numba
@pytest.mark.parametrize("m", [3, 4, 5])
def test_the_compiled_pair_bounds_keep_the_sets_numpy_keeps(monkeypatch, m):
    """The pruned search's bound (``PlaneTables.bound_keep``) against its numpy form."""
    from planargrasp.search import PrunedSearch

    rng = np.random.default_rng(70 + m)
    for kind, mu in (("ellipse", 0.5), ("square", 0.3), ("ellipse", 0.1)):
        p, n = _outlines(kind, 24)
        t = prepare(p, n, mu, center=(0.1, 0.2), torque_scale=1.5)
        idx = np.array(list(combinations(range(24), m)))
        idx = idx[rng.permutation(len(idx))[:3000]]
        eps = epsilon_indices(t, idx)
        assert (eps > 0).any(), (kind, mu, m)
        for thr in np.quantile(eps[eps > 0], [0.1, 0.5, 0.9]):
            got = {}
            for kernel in ("numpy", "numba"):
                monkeypatch.setenv(KERNEL_ENV, kernel)
                search = PrunedSearch(t, m)
                before = compiled_calls()
                got[kernel] = (search.reaches(idx, thr), search.pruned)
                assert (compiled_calls() > before) == (kernel == "numba"), (kind, m)
            assert np.array_equal(got["numba"][0], got["numpy"][0]), (kind, mu, m, thr)
            assert got["numba"][1] == got["numpy"][1] > 0, (kind, mu, m, thr)
            assert got["numba"][0][eps >= thr].all()  # a bound: nothing at thr is pruned


@needs_numba
@pytest.mark.parametrize("kind", ["ellipse", "square", "random"])
@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_the_compiled_triple_code_table_is_the_numpy_one(monkeypatch, kind, mu):
    """``_kernel.triple_codes`` gives ``_table._triple_table``'s arrays, bit for bit."""
    if kind == "random":
        rng = np.random.default_rng(8)
        p, n = rng.normal(size=(20, 2)), rng.normal(size=(20, 2))
    else:
        p, n = _outlines(kind, 20)
    got = {}
    for kernel in ("numpy", "numba"):
        monkeypatch.setenv(KERNEL_ENV, kernel)
        t = prepare(p, n, mu, center=(0.1, 0.2), torque_scale=1.5)
        before = compiled_calls()
        got[kernel] = _table._triple_table(t)
        assert (compiled_calls() > before) == (kernel == "numba")
    (a, ua), (b, ub) = got["numba"], got["numpy"]
    assert a.dtype == b.dtype == np.uint32 and np.array_equal(a, b)
    # signs in doubt everywhere (a contact repeated in an entry: its own edges' zero
    # cross product), and exact zeros of the symmetric contacts
    assert ua is not None and ub is not None
    assert ua.dtype == ub.dtype and np.array_equal(ua, ub) and ua.any()
