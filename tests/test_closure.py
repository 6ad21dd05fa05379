"""Tests of planargrasp.closure against exact references, closed forms and invariances."""

from __future__ import annotations

from fractions import Fraction
from itertools import combinations

import numpy as np
import pytest
from helpers import SHARES
from helpers import share as share_of
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import epsilon_hull, epsilon_linf_hull, fc_fraction, fc_lp, min_friction_scan

from planargrasp.closure import (
    epsilon,
    epsilon_indices,
    force_closure,
    force_closure_indices,
    min_friction,
    prepare,
    resists,
)
from planargrasp.errors import InputError

# dyadic friction coefficients: the cone edges n +- mu t of integer normals are exact floats
MUS = [0, Fraction(1, 4), Fraction(1, 2), Fraction(3, 4), 1, 2, 8, 64]


def integer_case(rng, m):
    """A random integer grasp, degenerate with high probability."""
    kind = int(rng.integers(0, 6))
    pts = rng.integers(-3, 4, (m, 2))
    nrm = rng.integers(-3, 4, (m, 2))
    nrm[(nrm == 0).all(1)] = [1, 0]
    if kind == 1:  # collinear contacts
        pts[:, 1] = pts[:, 0] * int(rng.integers(-1, 2))
    elif kind == 2 and m > 1:  # coincident contacts
        pts[1] = pts[0]
        if rng.random() < 0.5:
            nrm[1] = nrm[0]
    elif kind == 3 and m > 1:  # antiparallel normals
        nrm[1] = -nrm[0] * int(rng.integers(1, 3))
    elif kind == 4:  # axis-aligned normals: parallel edges
        nrm = np.array([[1, 0], [-1, 0], [0, 1], [0, -1]])[rng.integers(0, 4, m)]
    mu = MUS[int(rng.integers(len(MUS)))]
    return pts, nrm, mu


@pytest.fixture(scope="module")
def integer_cases():
    rng = np.random.default_rng(20240611)
    cases = []
    for m in range(1, 7):
        for _ in range({1: 100, 2: 400, 3: 400, 4: 400, 5: 250, 6: 120}[m]):
            cases.append(integer_case(rng, m))
    return cases


def _by_size(cases):
    """``{m: (points, normals, mu, cases)}``: the cases batched by their number of contacts."""
    by_m = {}
    for c in cases:
        by_m.setdefault(len(c[0]), []).append(c)
    return {
        m: (np.array([c[0] for c in cs], float), np.array([c[1] for c in cs], float),
            np.array([float(c[2]) for c in cs]), cs)
        for m, cs in sorted(by_m.items())
    }  # fmt: skip


@pytest.mark.parametrize(*SHARES)
def test_exact_matches_fraction_reference(integer_cases, share):
    # the rational reference costs 8 ms a case: 400 of the 1670 by default, the rest if slow
    cases = share_of(integer_cases, share, 400, seed=59)
    n_fc = 0
    for m, (pts, nrm, mu, cs) in _by_size(cases).items():
        got = force_closure(pts, nrm, mu)
        ref = np.array([fc_fraction(c[0].tolist(), c[1].tolist(), c[2]) for c in cs])
        assert np.array_equal(got, ref), f"m={m}: {np.flatnonzero(got != ref)[:5]}"
        n_fc += int(ref.sum())
    assert 0.2 * len(cases) < n_fc < 0.8 * len(cases)


def test_exact_matches_fraction_with_center_and_scale(integer_cases):
    cases = [c for c in integer_cases if len(c[0]) in (2, 3, 4)][::3]
    for pts, nrm, mu in cases:
        got = bool(force_closure(pts, nrm, float(mu), center=(0.5, -2.0), torque_scale=3.0))
        assert got == fc_fraction(pts.tolist(), nrm.tolist(), mu, (Fraction(1, 2), -2), 3)


def test_lp_methods_agree(integer_cases):
    cases = integer_cases[::12]
    for pts, nrm, mu in cases:
        exact = bool(force_closure(pts, nrm, float(mu)))
        assert bool(force_closure(pts, nrm, float(mu), method="lp")) == exact
        if len(pts) >= 2:
            assert fc_lp(pts, nrm, float(mu)) == exact


def test_float_cases_match_lp():
    rng = np.random.default_rng(5)
    for m in (2, 3, 4, 5):
        pts = rng.normal(size=(60, m, 2))
        nrm = rng.normal(size=(60, m, 2))
        mu = rng.uniform(0, 1.2, 60)
        got = force_closure(pts, nrm, mu)
        ref = np.array([fc_lp(pts[i], nrm[i], mu[i]) for i in range(60)])
        assert np.array_equal(got, ref)


def test_paper_never_rejects_fc_and_falsely_accepts(integer_cases):
    false_accepts = 0
    for m, (pts, nrm, mu, cs) in _by_size(integer_cases[::2]).items():
        if m < 2:
            continue
        exact = force_closure(pts, nrm, mu)
        paper = force_closure(pts, nrm, mu, method="paper")
        assert paper[exact].all(), [cs[i] for i in np.flatnonzero(exact & ~paper)]
        for i in np.flatnonzero(paper & ~exact):
            false_accepts += 1
            assert not fc_fraction(cs[i][0].tolist(), cs[i][1].tolist(), cs[i][2])
    assert false_accepts > 0


def test_paper_gap_example():
    # edges (1, -2) and (-2, 1) pass (23-1) and (23-2) but never push along (1, 1)
    pts = np.array([[0.0, 0.0], [1.0, 1.0]])
    nrm = np.array([[1.0, -2.0], [-2.0, 1.0]])
    assert not force_closure(pts, nrm, 0.0)
    assert not force_closure(pts, nrm, 0.0, method="lp")


# ---------------------------------------------------------------- closed forms of the note


@pytest.mark.parametrize("mu", [0.0, 0.01, 0.5, 1.0, 3.0, 100.0])
@pytest.mark.parametrize("r", [0.5, 1.0, 4.0])
def test_antipodal_pair(mu, r):
    pts = [[r, 0.0], [-r, 0.0]]
    nrm = [[-1.0, 0.0], [1.0, 0.0]]
    assert bool(force_closure(pts, nrm, mu)) == (mu > 0)
    e = epsilon(pts, nrm, mu, torque_scale=r)
    np.testing.assert_allclose(e, mu / np.sqrt(mu * mu + 2.0), rtol=1e-12, atol=0)


def test_pinwheel():
    pts = [[-1, -0.5], [1, 0.5], [-0.5, -1], [0.5, 1]]
    nrm = [[1, 0], [-1, 0], [0, 1], [0, -1]]
    assert force_closure(pts, nrm, 0.0)
    np.testing.assert_allclose(epsilon(pts, nrm, 0.0), np.sqrt(2) / 4, rtol=1e-12)
    assert min_friction(pts, nrm) == 0.0


@pytest.mark.parametrize("mu", [0.5, 0.999, 1.0, 1.001, 2.0])
def test_adjacent_midpoints(mu):
    pts = [[1.0, 0.0], [0.0, 1.0]]
    nrm = [[-1.0, 0.0], [0.0, -1.0]]
    assert bool(force_closure(pts, nrm, mu)) == (mu > 1)
    assert bool(force_closure(pts, nrm, mu, method="lp")) == (mu > 1)


def test_adjacent_midpoints_min_friction():
    np.testing.assert_allclose(min_friction([[1, 0], [0, 1]], [[-1, 0], [0, -1]]), 1.0)


@pytest.mark.parametrize("m", [1, 2, 3, 4, 6, 9])
def test_disk_never_frictionless(m):
    th = np.linspace(0, 2 * np.pi, m, endpoint=False) + 0.3
    pts = np.stack([np.cos(th), np.sin(th)], 1)
    assert not force_closure(pts, -pts, 0.0)
    # evenly spaced normals through the centre: force-closure for every mu > 0, so the
    # infimum is 0 (up to rounding) although mu = 0 itself fails
    v = float(min_friction(pts, -pts))
    if m >= 2:
        assert 0 <= v < 1e-9
        assert force_closure(pts, -pts, 1e-3)
    else:
        assert v == np.inf


def test_frictionless_needs_four_contacts():
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(3000, 3, 2))
    nrm = rng.normal(size=(3000, 3, 2))
    assert not force_closure(pts, nrm, 0.0).any()
    pts4 = rng.normal(size=(3000, 4, 2))
    nrm4 = rng.normal(size=(3000, 4, 2))
    assert force_closure(pts4, nrm4, 0.0).any()


# ---------------------------------------------------------------- degenerate and batch edges


def test_degenerate_verdicts():
    assert not force_closure([[0, 0]], [[1, 0]], 5.0)  # one contact
    same = [[1, 0], [1, 0], [1, 0]]
    assert not force_closure(same, [[-1, 0]] * 3, 1.0)  # coincident contacts
    assert not force_closure([[0, 0], [1, 0], [2, 0]], [[0, 1], [0, -1], [0, 1]], 0.0)
    assert force_closure([[1, 0], [-1, 0]], [[-1, 0], [1, 0]], 1e12)  # huge mu
    # marginal: three antipodal-free contacts whose hull has the origin on a facet
    assert not force_closure([[1, 0], [-1, 0]], [[-1, 0], [1, 0]], 0.0)


def test_batch_shapes_and_broadcast():
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(4, 5, 3, 2))
    nrm = rng.normal(size=(4, 5, 3, 2))
    mu = rng.uniform(0, 1, (4, 1))
    out = force_closure(pts, nrm, mu)
    assert out.shape == (4, 5)
    flat = force_closure(pts.reshape(-1, 3, 2), nrm.reshape(-1, 3, 2), np.repeat(mu, 5, 1).ravel())
    assert np.array_equal(out.ravel(), flat)
    assert force_closure(np.zeros((0, 3, 2)), np.ones((0, 3, 2)), 0.5).shape == (0,)
    assert epsilon(np.zeros((0, 3, 2)), np.ones((0, 3, 2)), 0.5).shape == (0,)
    e = epsilon(pts, nrm, mu)
    assert e.shape == (4, 5) and np.all((e > 0) == out)


def test_chunk_independence():
    rng = np.random.default_rng(2)
    pts = rng.normal(size=(1000, 4, 2))
    nrm = rng.normal(size=(1000, 4, 2))
    a = force_closure(pts, nrm, 0.4, chunk=7)
    b = force_closure(pts, nrm, 0.4)
    assert np.array_equal(a, b)
    assert np.array_equal(epsilon(pts, nrm, 0.4, chunk=13), epsilon(pts, nrm, 0.4))


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"points": np.zeros((3, 3))}, "points"),
        ({"normals": np.zeros((2, 3, 2))}, "normals"),
        ({"normals": [[1.0, 0.0], [0.0, 0.0]]}, "normals"),
        ({"points": [[np.nan, 0.0], [1.0, 0.0]]}, "points"),
        ({"mu": -0.1}, "mu"),
        ({"mu": np.inf}, "mu"),
        ({"mu": [0.1, 0.2, 0.3]}, "mu"),
        ({"center": (0.0,)}, "center"),
        ({"torque_scale": 0.0}, "torque_scale"),
        ({"method": "nope"}, "method"),
    ],
)
def test_input_errors(kwargs, word):
    args = {"points": [[1.0, 0.0], [-1.0, 0.0]], "normals": [[-1.0, 0.0], [1.0, 0.0]], "mu": 0.5}
    args.update(kwargs)
    with pytest.raises(InputError, match=word):
        force_closure(args.pop("points"), args.pop("normals"), args.pop("mu"), **args)


def test_epsilon_input_errors():
    with pytest.raises(InputError, match="norm"):
        epsilon([[1, 0], [-1, 0]], [[-1, 0], [1, 0]], 0.5, norm="l2")


# ---------------------------------------------------------------- epsilon against the hull


def test_epsilon_matches_convex_hull():
    rng = np.random.default_rng(11)
    n_fc = 0
    for m in (2, 3, 4, 5):
        pts = rng.normal(size=(150, m, 2))
        nrm = rng.normal(size=(150, m, 2))
        mu = rng.uniform(0.05, 1.5, 150)
        c = (0.3, -0.2)
        e1 = epsilon(pts, nrm, mu, center=c, torque_scale=1.7)
        ei = epsilon(pts, nrm, mu, center=c, torque_scale=1.7, norm="linf")
        for i in range(150):
            r1 = epsilon_hull(pts[i], nrm[i], mu[i], c, 1.7)
            ri = epsilon_linf_hull(pts[i], nrm[i], mu[i], c, 1.7)
            assert abs(e1[i] - r1) <= 1e-9 * max(1.0, r1)
            assert abs(ei[i] - ri) <= 1e-9 * max(1.0, ri)
            n_fc += r1 > 0
    assert n_fc > 100


def test_epsilon_coplanar_and_duplicates():
    # duplicated contacts and mu = 0 give coplanar/coincident wrenches
    pts = np.array([[-1, -0.5], [1, 0.5], [-0.5, -1], [0.5, 1], [1, 0.5]])
    nrm = np.array([[1, 0], [-1, 0], [0, 1], [0, -1], [-1, 0]])
    np.testing.assert_allclose(epsilon(pts, nrm, 0.0), np.sqrt(2) / 4, rtol=1e-12)
    sq = np.array([[1, 0], [-1, 0], [0, 1], [0, -1]], float)
    e = float(epsilon(sq, -sq, 0.5))
    assert abs(e - epsilon_hull(sq, -sq, 0.5)) < 1e-12 and e > 0


# ---------------------------------------------------------------- property tests

ints = st.integers(-4, 4)
contact = st.tuples(ints, ints, ints, ints).filter(lambda c: c[2] != 0 or c[3] != 0)
grasp = st.lists(contact, min_size=1, max_size=5)
dyadic = st.sampled_from([0.0, 0.25, 0.5, 0.75, 1.0, 2.0])


def split(g):
    a = np.array(g, float)
    return a[:, :2], a[:, 2:]


@settings(max_examples=150, deadline=None)
@given(grasp, dyadic, st.integers(0, 3), st.tuples(ints, ints), st.integers(1, 3), st.randoms())
def test_verdict_invariances(g, mu, quarter, shift, scale, rnd):
    pts, nrm = split(g)
    base = bool(force_closure(pts, nrm, mu))
    rot = np.linalg.matrix_power(np.array([[0.0, -1.0], [1.0, 0.0]]), quarter)
    order = list(range(len(g)))
    rnd.shuffle(order)
    p2 = (pts @ rot.T) * scale + np.array(shift)
    n2 = (nrm @ rot.T) * rnd.choice([1, 2])
    assert bool(force_closure(p2[order], n2[order], mu)) == base
    assert bool(force_closure(pts * [-1, 1], nrm * [-1, 1], mu)) == base  # mirror


@settings(max_examples=80, deadline=None)
@given(
    st.integers(2, 5),
    st.integers(0, 2**32 - 1),
    st.floats(0, 2 * np.pi),
    st.floats(0.2, 5.0),
)
def test_epsilon_invariances(m, seed, angle, s):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(m, 2))
    nrm = rng.normal(size=(m, 2))
    mu = float(rng.uniform(0.1, 1.0))
    c = rng.normal(size=2)
    e = float(epsilon(pts, nrm, mu, center=c, torque_scale=1.3))
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    pr = (pts - c) @ rot.T + c
    nr = nrm @ rot.T
    order = rng.permutation(m)
    er = float(epsilon(pr[order], nr[order], mu, center=c, torque_scale=1.3))
    es = float(epsilon((pts - c) * s + c, nrm, mu, center=c, torque_scale=1.3 * s))
    for other in (er, es):
        if e > 1e-6:
            assert abs(other - e) <= 1e-9 * max(1.0, e)
        else:
            assert other < 1e-5
    for norm in ("linf",):
        a = float(epsilon(pts, nrm, mu, center=c, torque_scale=1.3, norm=norm))
        b = float(epsilon(pr[order], nr[order], mu, center=c, torque_scale=1.3, norm=norm))
        assert abs(a - b) <= 1e-9 * max(1.0, a) or a < 1e-6


# ---------------------------------------------------------------- indexed kernel


def ellipse(n, a=2.0, b=1.0):
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    pts = np.stack([a * np.cos(th), b * np.sin(th)], 1)
    nrm = -np.stack([np.cos(th) / a, np.sin(th) / b], 1)
    return pts, nrm


@pytest.mark.parametrize(
    "m, share",
    [*(pytest.param(m, "rest", id=f"{m}") for m in range(1, 6)),  # "rest" of no sample: all
     pytest.param(6, "sample", id="6-sample"),
     pytest.param(6, "rest", id="6-rest", marks=pytest.mark.slow)],
)  # fmt: skip
@pytest.mark.parametrize("mu", [0.0, 0.3, 1.0])
def test_indexed_kernel_bit_identical(m, share, mu):
    pts, nrm = ellipse(24)
    pts = np.round(pts * 4) / 4  # coarse grid: exact zeros occur
    table = prepare(pts, nrm, mu, center=(0.1, -0.2), torque_scale=2.0)
    idx = np.array(list(combinations(range(24), m)))[::7]
    # every seventh subset; of the 19,228 six-finger ones 3,000 by default, the rest if slow
    idx = share_of(idx, share, 3000 if m == 6 else 0, seed=m)
    got = force_closure_indices(table, idx, chunk=500)
    ref = force_closure(pts[idx], nrm[idx], mu, center=(0.1, -0.2), torque_scale=2.0)
    assert np.array_equal(got, ref)
    for norm in ("l1", "linf"):
        e = epsilon_indices(table, idx, norm=norm, verdicts=got, chunk=333)
        er = epsilon(pts[idx], nrm[idx], mu, center=(0.1, -0.2), torque_scale=2.0, norm=norm)
        assert np.array_equal(e, er)


@pytest.mark.parametrize("m", [2, 3, 4])
@pytest.mark.parametrize("method", ["exact", "paper"])
def test_few_candidates_over_many_contacts_stay_bit_identical(m, method):
    """Past EPS_TABLE_MIN_PAIRS a few candidates skip the shared tables: same numbers."""
    from planargrasp import closure

    n = 700  # 244,650 pairs
    assert n * (n - 1) // 2 > closure.EPS_TABLE_MIN_PAIRS
    pts, nrm = ellipse(n)
    table = prepare(pts, nrm, 0.5, center=(0.1, -0.2), torque_scale=2.0)
    rng = np.random.default_rng(m)
    idx = np.sort(np.stack([rng.choice(n, m, replace=False) for _ in range(300)]), axis=1)
    got = force_closure_indices(table, idx, method=method)
    ref = force_closure(pts[idx], nrm[idx], 0.5, method=method, center=(0.1, -0.2),
                        torque_scale=2.0)  # fmt: skip
    assert np.array_equal(got, ref) and got.any()
    for norm in ("l1", "linf"):
        e = epsilon_indices(table, idx, norm=norm)
        er = epsilon(pts[idx], nrm[idx], 0.5, center=(0.1, -0.2), torque_scale=2.0, norm=norm)
        assert np.array_equal(e, er)
    assert ("l1", m >= 4) not in table._cache  # the tables were not built


def test_indexed_kernel_unsorted_and_repeated_indices():
    pts, nrm = ellipse(10)
    table = prepare(pts, nrm, 0.4)
    idx = np.array([[3, 1, 7], [2, 2, 5], [9, 0, 4], [4, 4, 4]])
    got = force_closure_indices(table, idx)
    s = np.sort(idx, 1)
    assert np.array_equal(got, force_closure(pts[s], nrm[s], 0.4))
    with pytest.raises(InputError, match="indices"):
        force_closure_indices(table, [[0, 10]])


@pytest.mark.parametrize("m", [2, 3, 4])
def test_trusted_indices_give_the_checked_answers(m):
    # validate=False (a search's own sorted, in-range sets) skips the checks, not the work
    pts, nrm = ellipse(14)
    table = prepare(pts, nrm, 0.4, center=(0.2, -0.1), torque_scale=1.7)
    idx = np.array(list(combinations(range(14), m)))
    fc = force_closure_indices(table, idx)
    assert 0 < fc.sum() < len(idx)
    assert np.array_equal(force_closure_indices(table, idx, validate=False), fc)
    for norm in ("l1", "linf"):
        want = epsilon_indices(table, idx, norm=norm)
        got = epsilon_indices(table, idx, norm=norm, validate=False)
        assert np.array_equal(got.view(np.int64), want.view(np.int64)), norm


# ---------------------------------------------------------------- min_friction and resists


def test_min_friction_against_fraction():
    rng = np.random.default_rng(8)
    checked = 0
    for _ in range(120):
        m = int(rng.integers(2, 5))
        pts = rng.integers(-3, 4, (m, 2))
        nrm = rng.integers(-3, 4, (m, 2))
        nrm[(nrm == 0).all(1)] = [0, 1]
        v = float(min_friction(pts, nrm))
        if np.isinf(v):
            assert not fc_fraction(pts.tolist(), nrm.tolist(), 10**6)
            continue
        hi = Fraction(v) * (1 + Fraction(1, 10**6)) + Fraction(1, 10**9)
        assert fc_fraction(pts.tolist(), nrm.tolist(), hi)
        if v > 0:
            lo = Fraction(v) * (1 - Fraction(1, 10**6))
            assert not fc_fraction(pts.tolist(), nrm.tolist(), lo)
            checked += 1
    assert checked > 10


def test_min_friction_batch():
    pts, nrm = ellipse(12)
    idx = np.array(list(combinations(range(12), 3)))
    v = min_friction(pts[idx], nrm[idx])
    assert v.shape == (len(idx),)
    fin = np.isfinite(v)
    assert fin.any()
    assert force_closure(pts[idx][fin], nrm[idx][fin], v[fin] * (1 + 1e-6) + 1e-6).all()
    assert not force_closure(pts[idx][fin], nrm[idx][fin], v[fin] * (1 - 1e-6)).any()


def test_resists():
    pts = [[1.0, 0.0], [-1.0, 0.0]]
    nrm = [[-1.0, 0.0], [1.0, 0.0]]
    # frictionless squeeze: balances pure x-forces and nothing with a y component
    assert resists(pts, nrm, 0.0, [1.0, 0.0, 0.0])
    assert resists(pts, nrm, 0.0, [0.0, 0.0, 0.0])
    assert not resists(pts, nrm, 0.0, [0.0, -1.0, 0.0])
    assert resists(pts, nrm, 0.5, [0.0, -1.0, 0.0])  # FC: anything
    out = resists(pts, nrm, 0.0, np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]))
    assert out.tolist() == [True, False, False]


def test_resists_matches_lp():
    from reference import wrenches_float
    from scipy.optimize import linprog

    rng = np.random.default_rng(4)
    for _ in range(150):
        m = int(rng.integers(1, 4))
        pts = rng.integers(-2, 3, (m, 2)).astype(float)
        nrm = rng.integers(-2, 3, (m, 2)).astype(float)
        nrm[(nrm == 0).all(1)] = [1, 0]
        mu = float(rng.choice([0.0, 0.5, 1.0]))
        g = rng.integers(-1, 2, 3).astype(float)
        w = wrenches_float(pts, nrm, mu, unit=False)
        res = linprog(np.zeros(len(w)), A_eq=w.T, b_eq=-g, bounds=[(0, None)] * len(w))
        assert bool(resists(pts, nrm, mu, g)) == (res.status == 0), (pts, nrm, mu, g)


# ---------------------------------------------------------------- epsilon tables (indexed L1)


def grid_contacts(n, seed):
    """Contacts near an ellipse on a coarse grid, with repeated points and normals."""
    rng = np.random.default_rng(seed)
    pts, nrm = ellipse(n)
    pts = np.round(pts * 2) / 2
    nrm = np.round(nrm * 2) / 2
    nrm[(nrm == 0).all(1)] = [1.0, 0.0]
    dup = rng.choice(n, n // 4, replace=False)
    pts[dup[1:]] = pts[dup[:-1]]  # coincident contacts at distinct indices
    nrm[dup[1:]] = nrm[dup[:-1]]
    return pts, nrm


# table caps (bytes) and the tables they leave for 12 and 14 contacts when m >= 4
CAPS = {
    None: {"pair", "pair_reach", "triple", "triple_reach"},
    150_000: {"pair", "pair_reach", "triple"},
    45_000: {"pair", "pair_reach"},
    15_000: {"pair"},
    0: set(),
}


@pytest.mark.parametrize("cap", list(CAPS))
@pytest.mark.parametrize("m", [2, 3, 4, 5, 6])
def test_epsilon_tables_match_plain_path(monkeypatch, cap, m):
    import planargrasp.closure as closure
    from planargrasp.closure import _planes  # the cap is read where the tables are built

    if cap is not None:
        monkeypatch.setattr(_planes, "EPS_TABLE_BYTES", cap)
    built = closure.plane_tables(prepare(*ellipse(12), 0.5), max(m, 4))
    # the compiled margins read no triple table: none is built for them
    compiled = _planes.compiled_margin_tables(max(m, 4))
    want = CAPS[cap] - ({"triple", "triple_reach"} if compiled else set())
    assert want == {k for k in CAPS[None] if getattr(built, k) is not None}
    for n, (pts, nrm), mu in (
        (14, ellipse(14), 0.4),
        (14, grid_contacts(14, m), 0.5),
        (12, grid_contacts(12, 7 + m), 0.0),
    ):
        table = prepare(pts, nrm, mu, center=(0.2, -0.1), torque_scale=1.5)
        idx = np.array(list(combinations(range(n), m)))[:: max(1, comb_count(n, m) // 400)]
        fc = force_closure_indices(table, idx)
        got = epsilon_indices(table, idx, verdicts=fc)
        ref = epsilon(pts[idx], nrm[idx], mu, center=(0.2, -0.1), torque_scale=1.5)
        assert np.array_equal(got, ref)
        assert np.array_equal(got > 0, fc)


def comb_count(n, m):
    from math import comb

    return comb(n, m)


def test_epsilon_tables_repeated_indices_use_plain_path():
    pts, nrm = ellipse(9)
    table = prepare(pts, nrm, 0.6)
    idx = np.array([[0, 3, 6, 6], [1, 4, 7, 2], [2, 2, 5, 8], [0, 3, 5, 7]])
    got = epsilon_indices(table, idx)
    s = np.sort(idx, 1)
    assert np.array_equal(got, epsilon(pts[s], nrm[s], 0.6))


@pytest.mark.parametrize("m", [5, 6])
def test_epsilon_matches_convex_hull_many_fingers(m):
    rng = np.random.default_rng(40 + m)
    pts = rng.normal(size=(60, m, 2))
    nrm = rng.normal(size=(60, m, 2))
    mu = rng.uniform(0.05, 1.0, 60)
    e = epsilon(pts, nrm, mu, center=(0.1, 0.2), torque_scale=1.1)
    for i in range(60):
        r = epsilon_hull(pts[i], nrm[i], mu[i], (0.1, 0.2), 1.1)
        assert abs(e[i] - r) <= 1e-9 * max(1.0, r)


def test_epsilon_degenerate_planes():
    # mu = 0 and collinear / coincident contacts make many wrench triples collinear
    pts = np.array([[-1, -0.5], [1, 0.5], [-0.5, -1], [0.5, 1], [-1, -0.5], [1, 0.5]])
    nrm = np.array([[1, 0], [-1, 0], [0, 1], [0, -1], [1, 0], [-1, 0]], float)
    for m in (4, 5, 6):
        np.testing.assert_allclose(epsilon(pts[:m], nrm[:m], 0.0), np.sqrt(2) / 4, rtol=1e-12)
    line = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    assert epsilon(line, [[0, 1], [0, -1], [0, 1]], 0.0) == 0.0


@pytest.mark.parametrize("m", [2, 3, 4])
@pytest.mark.parametrize(*SHARES)
def test_min_friction_matches_scan(m, share):
    # contacts of a smooth part and of a coarse grid (exact zeros, repeated contacts); the
    # scan costs up to 40 ms a grasp: 20 of the 60 sampled grasps by default, 40 more if slow
    rng = np.random.default_rng(60 + m)
    for pts, nrm in (ellipse(16), grid_contacts(16, m)):
        idx = np.array(list(combinations(range(16), m)))
        idx = idx[rng.choice(len(idx), min(len(idx), 60), replace=False)]
        idx = share_of(idx, share, 20, seed=m)
        got = min_friction(pts[idx], nrm[idx])
        for q, v in zip(idx, got, strict=True):
            ref = min_friction_scan(pts[q], nrm[q])
            if np.isinf(ref) or np.isinf(v):
                assert v == ref
            elif ref > 1e-6:
                assert abs(v - ref) <= 1e-9 * ref, (q, v, ref)
            else:
                assert v < 1e-6


def test_min_friction_chunks_and_shapes():
    pts, nrm = ellipse(10)
    idx = np.array(list(combinations(range(10), 3)))
    a = min_friction(pts[idx], nrm[idx])
    b = min_friction(pts[idx], nrm[idx], chunk=7)
    assert np.array_equal(a, b)
    assert min_friction(pts[idx].reshape(4, 30, 3, 2), nrm[idx].reshape(4, 30, 3, 2)).shape == (
        4,
        30,
    )
    assert min_friction(np.zeros((0, 3, 2)), np.ones((0, 3, 2))).shape == (0,)


def test_min_friction_close_roots_regression():
    # two roots 1e-15 apart: a test point between them sits on a determinant's zero, where the
    # exact test says "not force-closure" inside a force-closure interval
    th = np.linspace(0, 2 * np.pi, 40, endpoint=False)[[1, 33, 39]]
    pts = np.stack([2 * np.cos(th), np.sin(th)], 1)
    nrm = -np.stack([np.cos(th) / 2, np.sin(th) * 2], 1)
    ref = min_friction_scan(pts, nrm)
    assert abs(float(min_friction(pts, nrm)) - ref) <= 1e-9 * ref
    assert force_closure(pts, nrm, ref * (1 + 1e-7))
    assert not force_closure(pts, nrm, ref * (1 - 1e-7))


# ---------------------------------------------------------------- normal tolerance


def _rotate(n, angles):
    c, s = np.cos(angles), np.sin(angles)
    return np.stack([c * n[..., 0] - s * n[..., 1], s * n[..., 0] + c * n[..., 1]], axis=-1)


@pytest.mark.parametrize("m", [2, 3, 4])
def test_normal_tolerance_is_certified_by_dense_sampling(m):
    """Every rotation of the normals below the tolerance keeps closure (exact kernel)."""
    from planargrasp.robust import normal_tolerance

    rng = np.random.default_rng(10 + m)
    pts, nrm = ellipse(40)
    sets = np.array(list(combinations(range(40), m)))[::3]
    mu = 0.6
    fc = force_closure(pts[sets], nrm[sets], mu)
    sets = sets[fc][:60]
    tol = np.radians(normal_tolerance(min_friction(pts[sets], nrm[sets]), mu))
    assert (tol > 0).all()
    for _ in range(200):
        # each normal its own angle and sense, the extremes (just under the bound) included
        frac = rng.choice([-1.0, -0.999999, -0.5, 0.0, 0.5, 0.999999, 1.0], size=(len(sets), m))
        frac = np.where(np.abs(frac) == 1.0, rng.uniform(-1, 1, frac.shape), frac)
        angles = frac * tol[:, None]
        assert force_closure(pts[sets], _rotate(nrm[sets], angles), mu).all()


def test_normal_tolerance_is_tight_for_antipodal_fingers():
    from planargrasp.robust import normal_tolerance

    p = np.array([[-1.0, 0.0], [1.0, 0.0]])
    n = np.array([[1.0, 0.0], [-1.0, 0.0]])
    mu = 0.4
    tol = np.radians(normal_tolerance(min_friction(p, n), mu))
    assert tol == pytest.approx(np.arctan(mu))
    assert force_closure(p, _rotate(n, np.full(2, tol * 0.999)), mu)
    assert not force_closure(p, _rotate(n, np.full(2, tol * 1.001)), mu)
    assert normal_tolerance(0.5, 0.3) == 0.0 and normal_tolerance(np.inf, 0.3) == 0.0


def test_friction_probability_matches_monte_carlo_with_the_exact_kernel():
    """1 - F(min_friction) against sampled frictions decided one by one (Wilson 99.9 %)."""
    from planargrasp.robust import friction_probability

    rng = np.random.default_rng(7)
    pts, nrm = ellipse(30)
    sets = np.array(list(combinations(range(30), 3)))[::37][:12]
    mf = min_friction(pts[sets], nrm[sets])
    mu, sigma, n = 0.2, 0.15, 4000
    p = friction_probability(mf, mu, sigma)
    draws = rng.normal(mu, sigma, size=4 * n)
    draws = draws[draws >= 0][:n]  # the truncated normal
    z = 3.29
    for k, row in enumerate(sets):
        many_p = np.broadcast_to(pts[row], (n, 3, 2))
        many_n = np.broadcast_to(nrm[row], (n, 3, 2))
        fc = force_closure(many_p, many_n, draws)
        phat = fc.mean()
        centre = (phat + z * z / (2 * n)) / (1 + z * z / n)
        half = z * np.sqrt(phat * (1 - phat) / n + z * z / (4 * n * n)) / (1 + z * z / n)
        assert centre - half - 1e-9 <= p[k] <= centre + half + 1e-9, (k, p[k], phat)
    assert friction_probability(0.1, 0.2, 0.0) == 1.0 and friction_probability(0.3, 0.2, 0) == 0
    assert float(friction_probability(0.0, 0.2, 0.1)) == 1.0


def test_epsilon_of_a_grasp_closed_by_a_hair_is_not_the_far_side():
    # Three fingers on a square at arc positions 1.19, 4.21, 6.15 (two on parallel sides):
    # exactly force-closure (rational reference), but two hull facets pass within rounding of
    # the origin. A plane through the origin may be oriented either way; taken the wrong way
    # its support value was the far side of the hull (0.344) instead of the margin (~0).
    from reference import epsilon_hull, fc_fraction

    import planargrasp as pg
    from planargrasp.robust import boundary_point

    sq = pg.load([(-1, -1), (1, -1), (1, 1), (-1, 1)])
    side = np.arange(0.05, 2 - 0.05 + 1e-12, 0.02)
    pos = np.concatenate([k * 2 + side for k in range(4)])[[57, 200, 293]]
    p, n = boundary_point(sq, np.zeros(3, int), pos)
    kw = {"center": sq.centroid, "torque_scale": sq.radius}
    assert fc_fraction(p, n, 0.3, sq.centroid, sq.radius)
    assert epsilon_hull(p, n, 0.3, sq.centroid, sq.radius) < 1e-12
    assert 0 < pg.epsilon(p, n, 0.3, **kw) < 1e-12
    table = pg.closure.prepare(p, n, 0.3, **kw)
    assert 0 < pg.closure.epsilon_indices(table, [[0, 1, 2]])[0] < 1e-12


def test_the_old_closure_names_warn_and_keep_their_old_argument_order():
    import planargrasp.closure as closure
    from planargrasp import robust

    with pytest.warns(DeprecationWarning, match="least friction first"):
        old = closure.normal_tolerance(1.0, 0.0)  # (mu, min_friction), as in 0.4
    assert float(old) == float(robust.normal_tolerance(0.0, 1.0)) == 45.0
    with pytest.warns(DeprecationWarning, match="robust.friction_probability"):
        assert closure.friction_probability is robust.friction_probability
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        closure.nothing  # noqa: B018
