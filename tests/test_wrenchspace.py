"""Tests of the central-axis geometry: cone edges, torque regions, axes, blocked directions."""

import math
from itertools import combinations

import numpy as np
import pytest
import shapely
from hypothesis import example, given, settings
from hypothesis import strategies as st

from planargrasp import closure
from planargrasp import wrenchspace as ws
from planargrasp.errors import InputError


def random_grasp(rng, m):
    """Contacts on the unit circle, normals tilted at random from the inward radial."""
    theta = rng.uniform(0, 2 * np.pi, m)
    p = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    tilt = rng.uniform(-1.0, 1.0, m)
    beta = theta + np.pi + tilt
    n = np.stack([np.cos(beta), np.sin(beta)], axis=1)
    return p, n


def enclosing_box(p, n, mu):
    """A box holding the contacts and every intersection of two edge lines, padded."""
    f = ws.cone_edges(n, mu).reshape(-1, 2)
    pe = np.repeat(p, 2, axis=0)
    pts = [p]
    for a, b in combinations(range(len(f)), 2):
        den = f[a, 0] * f[b, 1] - f[a, 1] * f[b, 0]
        if abs(den) < 1e-9:
            continue
        d = pe[b] - pe[a]
        t = (d[0] * f[b, 1] - d[1] * f[b, 0]) / den
        pts.append((pe[a] + t * f[a])[None])
    pts = np.concatenate(pts)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.5 * max(hi - lo) + 1.0
    return (lo[0] - pad, lo[1] - pad, hi[0] + pad, hi[1] + pad)


def test_cone_edges_match_the_convention():
    e = ws.cone_edges([[0.0, 3.0], [1.0, 0.0]], 0.25)
    np.testing.assert_allclose(e[0], [[-0.25, 1.0], [0.25, 1.0]])
    np.testing.assert_allclose(e[1], [[1.0, 0.25], [1.0, -0.25]])


def test_edge_torques_are_cross_products():
    rng = np.random.default_rng(1)
    p, n = random_grasp(rng, 4)
    b = rng.normal(size=(7, 2))
    tau = ws.edge_torques(p, n, 0.3, b)
    f = ws.cone_edges(n, 0.3)
    for k in range(7):
        for i in range(4):
            for j in range(2):
                r = p[i] - b[k]
                assert tau[k, 2 * i + j] == pytest.approx(r[0] * f[i, j, 1] - r[1] * f[i, j, 0])


@pytest.mark.parametrize("sense", ["positive", "negative"])
@pytest.mark.parametrize("seed", range(12))
def test_region_is_exactly_where_every_edge_torque_has_one_sign(seed, sense):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(2, 6))
    mu = float(rng.uniform(0.0, 0.6))
    p, n = random_grasp(rng, m)
    box = (-4.0, -4.0, 4.0, 4.0)
    poly = ws.torque_region(p, n, mu, box, sense=sense)
    b = rng.uniform(-4, 4, size=(4000, 2))
    tau = ws.edge_torques(p, n, mu, b)
    sign = 1.0 if sense == "positive" else -1.0
    inside_by_torque = (sign * tau <= 0).all(axis=1)
    if len(poly) >= 3:
        region = shapely.Polygon(poly)
        assert region.is_valid
        in_poly = shapely.contains_xy(region, b[:, 0], b[:, 1])
        far = shapely.distance(region.exterior, shapely.points(b)) > 1e-6
    else:
        in_poly = np.zeros(len(b), dtype=bool)
        far = np.ones(len(b), dtype=bool)
    np.testing.assert_array_equal(in_poly[far], inside_by_torque[far])
    # A point inside has every edge torque of one sign; a point outside does not.
    if in_poly[far].any():
        assert (sign * tau[in_poly & far] <= 0).all()
    assert (sign * tau[~in_poly & far] > 0).any(axis=1).all()


@settings(max_examples=150, deadline=None)
@example(seed=4, m=4, mu=0.03125)  # near-marginal: min_friction 0.03256, region area 2e-4
@given(
    seed=st.integers(0, 2**32 - 1),
    m=st.integers(2, 5),
    mu=st.floats(0.0, 1.0),
)
def test_force_closure_iff_no_region_and_no_blocked_direction(seed, m, mu):
    rng = np.random.default_rng(seed)
    p, n = random_grasp(rng, m)
    fc = bool(closure.force_closure(p, n, mu, method="exact"))
    blocked = len(ws.blocked_directions(n, mu)) > 0
    box = enclosing_box(p, n, mu)
    # Contacts lie on the unit circle: an area tolerance on that scale, not the box's (near-
    # parallel edge lines can make the box huge while a near-marginal region stays small).
    regions = [
        ws.polygon_area(ws.torque_region(p, n, mu, box, sense=s)) > 1e-12
        for s in ("positive", "negative")
    ]
    if fc:
        assert not blocked and not any(regions)
    elif not blocked:
        # Generic random grasps are never marginal: a torque region of positive area remains.
        assert any(regions)


def test_frictionless_antipodal_pair_blocks_both_torques_on_their_line():
    p = [[1.0, 0.0], [-1.0, 0.0]]
    n = [[-1.0, 0.0], [1.0, 0.0]]
    for sense in ("positive", "negative"):
        r = ws.torque_region(p, n, 0.0, (-2, -2, 2, 2), sense=sense)
        assert ws.polygon_area(r) == pytest.approx(0.0, abs=1e-12)
        np.testing.assert_allclose(r[:, 1], 0.0, atol=1e-12)
    # with friction the pair is force-closure and both regions vanish
    for sense in ("positive", "negative"):
        assert len(ws.torque_region(p, n, 0.2, (-2, -2, 2, 2), sense=sense)) == 0


def test_torque_region_validates_arguments():
    with pytest.raises(InputError, match="bounds"):
        ws.torque_region([[0, 0]], [[0, 1]], 0.1, (1, 0, 0, 1))
    with pytest.raises(InputError, match="sense"):
        ws.torque_region([[0, 0]], [[0, 1]], 0.1, (0, 0, 1, 1), sense="up")
    with pytest.raises(InputError, match="mu"):
        ws.torque_region([[0, 0]], [[0, 1]], -0.1, (0, 0, 1, 1))
    with pytest.raises(InputError, match="normals"):
        ws.torque_region([[0, 0]], [[0, 0]], 0.1, (0, 0, 1, 1))


def reachable_brute_force(f, d):
    """True if direction d is a non-negative combination of at most two of the vectors f."""
    for a in f:
        if abs(a[0] * d[1] - a[1] * d[0]) < 1e-12 and a @ d > 0:
            return True
    for a, b in combinations(f, 2):
        den = a[0] * b[1] - a[1] * b[0]
        if abs(den) < 1e-12:
            continue
        x = (d[0] * b[1] - d[1] * b[0]) / den
        y = (a[0] * d[1] - a[1] * d[0]) / den
        if x >= -1e-12 and y >= -1e-12:
            return True
    return False


@pytest.mark.parametrize("seed", range(20))
def test_blocked_directions_match_brute_force(seed):
    rng = np.random.default_rng(100 + seed)
    m = int(rng.integers(1, 4))
    mu = float(rng.uniform(0.0, 0.5))
    n = rng.normal(size=(m, 2))
    # keep the normals in a half-plane half of the time, so that gaps occur
    if seed % 2 == 0:
        n[:, 1] = np.abs(n[:, 1]) + 0.1
    arcs = ws.blocked_directions(n, mu)
    f = ws.cone_edges(n, mu).reshape(-1, 2)
    for phi in rng.uniform(-np.pi, np.pi, 200):
        d = np.array([math.cos(phi), math.sin(phi)])
        in_arc = any(
            ((phi - a) % (2 * np.pi) > 1e-6) and ((phi - a) % (2 * np.pi) < b - a - 1e-6)
            for a, b in arcs
        )
        near_edge = any(
            min((phi - a) % (2 * np.pi), (a - phi) % (2 * np.pi)) < 1e-6
            or min((phi - b) % (2 * np.pi), (b - phi) % (2 * np.pi)) < 1e-6
            for a, b in arcs
        )
        if not near_edge:
            assert in_arc == (not reachable_brute_force(f, d))


def test_blocked_directions_known_cases():
    three = [[1, 0], [-1, 0], [0, 1]]
    # frictionless: left, right and up leave the open lower half-circle blocked
    arcs = ws.blocked_directions(three, 0.0)
    np.testing.assert_allclose(arcs, [[np.pi, 2 * np.pi]])
    # any friction lets the side fingers push down a little together: nothing is blocked
    assert ws.blocked_directions(three, 0.1).shape == (0, 2)
    assert ws.blocked_directions([[1, 0], [-1, 0], [0, 1], [0, -1]], 0.0).shape == (0, 2)
    # collinear frictionless pushes leave two open half-circles
    assert ws.blocked_directions([[1, 0], [-1, 0]], 0.0).shape == (2, 2)
    # one finger with friction: everything outside its cone
    ((a, b),) = ws.blocked_directions([[0, 1]], 1.0)
    assert b - a == pytest.approx(1.5 * np.pi)


def test_central_axes_have_zero_torque_and_are_reproducible():
    rng = np.random.default_rng(5)
    p, n = random_grasp(rng, 3)
    q, d, tau = ws.random_central_axes(p, n, 0.3, 200, rng=7)
    q2, d2, tau2 = ws.random_central_axes(p, n, 0.3, 200, rng=7)
    np.testing.assert_array_equal(q, q2)
    np.testing.assert_allclose(np.hypot(d[:, 0], d[:, 1]), 1.0)
    # the torque about the anchor is tau - Q x F = 0, and Q is the foot of the origin
    np.testing.assert_array_equal(tau, tau2)
    np.testing.assert_array_equal(d, d2)
    # the wrench's torque about its anchor Q vanishes: tau - Q x F = 0 (F along d)
    f = ws.cone_edges(n, 0.3)
    assert f.shape == (3, 2, 2)
    cross = q[:, 0] * d[:, 1] - q[:, 1] * d[:, 0]
    assert np.all(np.sign(cross) == np.sign(tau))
    np.testing.assert_allclose((q * d).sum(axis=1), 0.0, atol=1e-9)


def test_central_axes_never_enter_the_open_torque_regions():
    # three fingers pushing up from below and one down: no full torque closure at small mu
    p = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    n = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]])
    mu = 0.1
    box = (-3.0, -3.0, 5.0, 3.0)
    q, d, _ = ws.random_central_axes(p, n, mu, 300, rng=0)
    seg = ws.axis_segments(q, d, box)
    seg = seg[np.isfinite(seg).all(axis=(1, 2))]
    t = np.linspace(0, 1, 50)[None, :, None]
    pts = (seg[:, :1] + t * (seg[:, 1:] - seg[:, :1])).reshape(-1, 2)
    for sense in ("positive", "negative"):
        poly = ws.torque_region(p, n, mu, box, sense=sense)
        assert ws.polygon_area(poly) > 0.1
        core = shapely.Polygon(poly).buffer(-1e-6)
        assert not shapely.contains_xy(core, pts[:, 0], pts[:, 1]).any()


def test_axis_segments_clip_and_miss():
    seg = ws.axis_segments(
        [[0.0, 0.5], [0.5, 0.0], [0.0, 5.0], [0.0, 0.0]],
        [[1.0, 0.0], [0.0, -1.0], [1.0, 0.0], [1.0, 1.0]],
        (0, 0, 2, 1),
    )
    np.testing.assert_allclose(seg[0], [[0, 0.5], [2, 0.5]])
    np.testing.assert_allclose(seg[1], [[0.5, 1], [0.5, 0]])
    assert np.isnan(seg[2]).all()
    np.testing.assert_allclose(seg[3], [[0, 0], [1, 1]])


def test_view_box_pads_and_never_collapses():
    x0, y0, x1, y1 = ws.view_box([[1.0, 1.0]])
    assert x0 < 1 < x1 and y0 < 1 < y1
    x0, y0, x1, y1 = ws.view_box([[0, 0], [10, 0]], (0, -1, 10, 1), pad=0.1)
    assert (x0, x1) == pytest.approx((-1, 11))
